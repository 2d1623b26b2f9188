"""Our Cornell box against Mitsuba 3's path tracer: relative RMSE and wall time.

    pip install mitsuba numpy        # and LLVM >= 16 for the llvm_ad_rgb variant:
    apt-get install libllvm19        # (found automatically, or set DRJIT_LIBLLVM_PATH)
    cargo build --release -p radiosity-cli
    python3 bench/mitsuba/compare.py [--binary target/release/radiosity] [--spp-list ...]

What it does, in one run on one machine:

1. Exports `mi.cornell_box()` (with `max_depth` -1 and a box filter) to Mitsuba XML from
   Mitsuba's own dictionary (mitsuba_scene.py), which `radiosity` reads as it is.
2. The reference: Mitsuba's path tracer at 32768 samples per pixel as two independent
   halves (cached under bench/mitsuba/out/, resumable). Its own noise is estimated from the
   halves, `var(ref) = mean((a - b)^2) / 4`, and subtracted in quadrature from every RMSE.
3. Ours: `radiosity render cornell.xml -o X.exr --width 256 --height 256 ...` for each
   configuration, timed as a whole process (load, mesh, form factors, solve, render,
   write); best of --repeat runs.
4. Mitsuba at a list of sample counts (fresh seeds, independent of the reference), timing
   `mi.render` only (scene loaded, JIT kernels warm: the best case for Mitsuba), and the
   sample count and time it needs to reach each of our RMSEs (RMSE ∝ 1/√spp, time ∝ spp,
   fitted to the measured points).

RMSE is over all pixels and channels of linear radiance, divided by the reference's mean.
"""

import argparse
import os
import subprocess
import sys
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import mitsuba_scene as ms  # noqa: E402

CONFIGS = {
    # name: flags after `render cornell.xml`
    "raster-2k": "--renderer raster --elements 2000 --samples 3",
    "trace-2k": "--elements 2000 --samples 2",
    "gather-2k": "--final-gather --elements 2000 --hemicubes-per-axis 1 --hemicube-res 32 --samples 2",
    "gather-4k": "--final-gather --elements 4000 --hemicubes-per-axis 1 --hemicube-res 32 --samples 2",
    "gather-8k": "--final-gather --elements 8000 --hemicubes-per-axis 1 --hemicube-res 32 --samples 2",
}


def rel_rmse(x, ref, noise2):
    d2 = np.mean((x - ref) ** 2) - noise2
    return np.sqrt(max(d2, 0.0)) / ref.mean()


def read_exr(mi, path):
    return np.array(mi.Bitmap(path), dtype=np.float64)[..., :3]


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--binary", default=os.path.join(HERE, "..", "..", "target", "release", "radiosity"))
    ap.add_argument("--out", default=os.path.join(HERE, "out"))
    ap.add_argument("--configs", default=",".join(CONFIGS), help="comma-separated names of CONFIGS")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--spp-list", default="256,1024,4096")
    ap.add_argument("--ref-spp", type=int, default=32768)
    args = ap.parse_args()

    mi = ms.setup()
    os.makedirs(args.out, exist_ok=True)
    xml = os.path.join(args.out, "cornell.xml")
    with open(xml, "w") as f:
        f.write(ms.to_xml(mi, ms.scene_dict(mi)))

    a, b = ms.reference(mi, args.out, args.ref_spp, 2048)
    ref = 0.5 * (a + b)
    noise2 = np.mean((a - b) ** 2) / 4.0
    print(f"reference: {args.ref_spp} spp, mean radiance {ref.mean():.6f} W/(m^2 sr), "
          f"its own relative RMS noise {np.sqrt(noise2) / ref.mean():.2e} (subtracted)")

    ours = []
    for name in args.configs.split(","):
        flags = CONFIGS[name].split()
        exr = os.path.join(args.out, f"ours-{name}.exr")
        cmd = [args.binary, "render", xml, "-o", exr, "--width", "256", "--height", "256"] + flags
        best = None
        for _ in range(args.repeat):
            t = time.perf_counter()
            subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
            dt = time.perf_counter() - t
            best = dt if best is None else min(best, dt)
        e = rel_rmse(read_exr(mi, exr), ref, noise2)
        ours.append((name, e, best))
        print(f"ours {name:>10}: RMSE {100 * e:.2f} %, {best:.2f} s   ({' '.join(flags)})", flush=True)

    scene = mi.load_dict(ms.scene_dict(mi))
    ms.render(mi, scene, 4, seed=7)  # compile the kernels once
    pts = []
    for spp in [int(s) for s in args.spp_list.split(",")]:
        times = []
        for rep in range(2):
            img, t = ms.render(mi, scene, spp, seed=90000 + 10 * spp + rep)
            times.append(t)
        e = rel_rmse(img, ref, noise2)
        pts.append((spp, e, min(times)))
        print(f"mitsuba {spp:>6} spp: RMSE {100 * e:.2f} %, {min(times):.2f} s", flush=True)
    # RMSE = c / sqrt(spp), time = k * spp (least squares in the log / linear sense).
    spp = np.array([p[0] for p in pts], dtype=float)
    c = np.exp(np.mean(np.log(np.array([p[1] for p in pts])) + 0.5 * np.log(spp)))
    k = np.sum(np.array([p[2] for p in pts]) * spp) / np.sum(spp * spp)
    print(f"fit: mitsuba RMSE = {c:.3f} / sqrt(spp), time = {k * 1e3:.3f} ms x spp")
    print()
    print("| ours | RMSE | our time | Mitsuba spp for that RMSE | Mitsuba time | ratio |")
    print("|---|---:|---:|---:|---:|---:|")
    for name, e, t in ours:
        need = (c / e) ** 2
        tm = k * need
        print(f"| {name} | {100 * e:.2f} % | {t:.2f} s | {need:.0f} | {tm:.1f} s | {tm / t:.1f}x |")


if __name__ == "__main__":
    main()
