"""Relative RMSE of our images against the committed references (reference noise removed).

    python3 validation/rmse.py DIR [NAMES...]     # reads DIR/<name>.exr

RMSE = sqrt(mean over pixels and channels of (x − ref)² − var_ref) / mean(ref), with
var_ref the reference's own noise variance from validation/references/<name>.json.

Each figure comes with the standard error (`±`) that the reference's noise leaves in it,
for noise of uniform variance v = var_ref over n pixels (the three channels counted as
one sample, being nearly fully correlated): mean((x − ref)²) = b² + v carries
sqrt((2 v² + 4 b² v) / n) and the estimate of v itself sqrt(2 / n) v, combined in
quadrature and carried to the RMSE by 1 / (2 b). Path-traced noise is heavier-tailed
than uniform, so this is a floor: on `corridor` the spread over 200 random splits of
the reference's chunks into halves was 0.6 points against 0.39 here.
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


def rel_rmse_stderr(x, ref, var):
    """Standard error of rel_rmse from the reference's noise (module documentation);
    inf where the error is not resolved (at or below the noise)."""
    n = ref.shape[0] * ref.shape[1]
    b2 = float(np.mean((x - ref) ** 2)) - var
    if b2 <= 0.0:
        return float("inf")
    se_d2 = np.sqrt((2.0 * var * var + 4.0 * b2 * var) / n)
    se_var = np.sqrt(2.0 / n) * var
    return float(np.hypot(se_d2, se_var) / (2.0 * np.sqrt(b2)) / float(ref.mean()))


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
        se = rel_rmse_stderr(x, ref, meta["noise_variance"])
        print(f"{n:>11}: {100 * e:6.2f} % ± {100 * se:.2f}  (mean ratio {x.mean() / ref.mean():.4f}; reference noise {100 * meta['noise_relative_rms']:.2f} %)")


if __name__ == "__main__":
    main()
