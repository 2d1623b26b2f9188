"""The validation benchmark: our default render against Mitsuba 3, side by side, in one run.

    cargo build --release -p radiosity-cli
    python3 validation/compare.py [NAMES...] [--binary target/release/radiosity]
                                  [--repeat 3] [--spp-list 16,64,256] [--flags "..."]

For every scene with a committed reference (validation/references/<name>.exr):

1. Ours: `radiosity render validation/scenes/<name>/scene.xml -o X.exr --width 128
   --height 128` with its defaults (plus --flags), timed as a whole process (load, mesh,
   form factors, solve, render, write), best of --repeat; its relative RMSE against the
   reference with the reference's noise removed in quadrature.
2. Mitsuba (`llvm_ad_rgb`, the scene file itself, the same machine and run): `mi.render`
   at each of --spp-list samples per pixel with fresh seeds (scene loaded and kernels
   compiled first: Mitsuba's best case), its RMSE against the same reference the same
   way; RMSE = c / sqrt(spp) and time = k × spp fitted to those points. From the fit:
   the samples and time Mitsuba needs for our RMSE and for 2 %, and the ratio of its time
   to ours.

Prints a Markdown table (the README's) and, with --json FILE, the figures as JSON.
"""

import argparse
import json
import os
import subprocess
import sys
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import reference as r  # noqa: E402
from rmse import load_ref, rel_rmse  # noqa: E402


FLOOR = 0.005


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("names", nargs="*")
    ap.add_argument("--binary", default=os.path.join(HERE, "..", "target", "release", "radiosity"))
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--spp-list", default="16,64,256")
    ap.add_argument("--flags", default="", help="extra flags for our render")
    ap.add_argument("--out", default=os.path.join(HERE, "out", "compare"))
    ap.add_argument("--json", default=None)
    ap.add_argument("--no-mitsuba", action="store_true", help="only our side")
    args = ap.parse_args()
    mi = r.setup()
    os.makedirs(args.out, exist_ok=True)
    names = args.names or sorted(n[:-5] for n in os.listdir(os.path.join(HERE, "references")) if n.endswith(".json"))
    rows = []
    for name in names:
        ref, meta = load_ref(mi, name)
        var = meta["noise_variance"]
        exr = os.path.join(args.out, f"{name}.exr")
        cmd = [args.binary, "render", r.scene_path(name), "-o", exr, "--width", "128", "--height", "128"]
        cmd += args.flags.split()
        best = None
        for _ in range(args.repeat):
            t = time.perf_counter()
            subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
            dt = time.perf_counter() - t
            best = dt if best is None else min(best, dt)
        ours = rel_rmse(r.read_exr(mi, exr), ref, var)
        row = {"scene": name, "ours_rmse": ours, "ours_seconds": best,
               "reference_spp": meta["spp"], "reference_noise": meta["noise_relative_rms"]}
        print(f"{name}: ours {100 * ours:.2f} % in {best:.2f} s", flush=True)
        if not args.no_mitsuba:
            scene = mi.load_file(r.scene_path(name))
            r.render(mi, scene, 4, seed=7)  # compile the kernels
            pts = []
            for spp in [int(s) for s in args.spp_list.split(",")]:
                img, t = r.render(mi, scene, spp, seed=50_000 + spp)
                e = rel_rmse(img, ref, var)
                pts.append((spp, e, t))
                print(f"  mitsuba {spp} spp: {100 * e:.2f} % in {t:.2f} s", flush=True)
            spp = np.array([p[0] for p in pts], dtype=float)
            c = float(np.exp(np.mean(np.log([max(p[1], 1e-9) for p in pts]) + 0.5 * np.log(spp))))
            k = float(np.sum(np.array([p[2] for p in pts]) * spp) / np.sum(spp * spp))
            # Below FLOOR our error is not resolved against the reference's noise: Mitsuba
            # is then timed to FLOOR (a lower bound of its time to our error).
            need = (c / max(ours, FLOOR)) ** 2
            need2 = (c / 0.02) ** 2
            row.update({"mitsuba_points": pts, "mitsuba_c": c, "mitsuba_seconds_per_spp": k,
                        "mitsuba_spp_for_ours": need, "mitsuba_seconds_for_ours": k * need,
                        "mitsuba_spp_for_2pc": need2, "mitsuba_seconds_for_2pc": k * need2,
                        "ratio": k * need / best})
        rows.append(row)
    print()
    if args.no_mitsuba:
        print("| scene | relative RMSE | our time |")
        print("|---|---:|---:|")
        for x in rows:
            print(f"| {x['scene']} | {100 * x['ours_rmse']:.2f} % | {x['ours_seconds']:.2f} s |")
    else:
        print("| scene | relative RMSE | our time | Mitsuba spp for that RMSE | Mitsuba time for it | ratio | Mitsuba time for 2 % |")
        print("|---|---:|---:|---:|---:|---:|---:|")
        for x in rows:
            low = x["ours_rmse"] < FLOOR
            rmse = f"< {100 * FLOOR:.1f} %" if low else f"{100 * x['ours_rmse']:.2f} %"
            more = "> " if low else ""
            print(f"| {x['scene']} | {rmse} | {x['ours_seconds']:.2f} s | "
                  f"{more}{x['mitsuba_spp_for_ours']:.0f} | {more}{x['mitsuba_seconds_for_ours']:.1f} s | "
                  f"{more}{x['ratio']:.1f}x | {x['mitsuba_seconds_for_2pc']:.1f} s |")
    if args.json:
        with open(args.json, "w") as f:
            json.dump(rows, f, indent=2)
            f.write("\n")


if __name__ == "__main__":
    main()
