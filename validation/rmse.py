"""Relative RMSE of our images against the committed references (reference noise removed).

    python3 validation/rmse.py DIR [NAMES...]     # reads DIR/<name>.exr

RMSE = sqrt(mean over pixels and channels of (x − ref)² − var_ref) / mean(ref), with
var_ref the reference's own noise variance from validation/references/<name>.json.
"""
import json
import os
import sys

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)


def rel_rmse(x, ref, var):
    d2 = float(np.mean((x - ref) ** 2)) - var
    return np.sqrt(max(d2, 0.0)) / float(ref.mean())


def load_ref(mi, name):
    import reference as r

    ref = r.read_exr(mi, os.path.join(HERE, "references", f"{name}.exr"))
    meta = json.load(open(os.path.join(HERE, "references", f"{name}.json")))
    return ref, meta


def main():
    import reference as r

    d = sys.argv[1]
    names = sys.argv[2:] or sorted(n[:-5] for n in os.listdir(os.path.join(HERE, "references")) if n.endswith(".json"))
    mi = r.setup()
    for n in names:
        p = os.path.join(d, n + ".exr")
        if not os.path.exists(p):
            continue
        ref, meta = load_ref(mi, n)
        x = r.read_exr(mi, p)
        e = rel_rmse(x, ref, meta["noise_variance"])
        print(f"{n:>11}: {100 * e:6.2f} %  (mean ratio {x.mean() / ref.mean():.4f}; reference noise {100 * meta['noise_relative_rms']:.2f} %)")


if __name__ == "__main__":
    main()
