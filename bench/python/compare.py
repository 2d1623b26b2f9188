#!/usr/bin/env python3
"""The Python package against the command line, on the same work: the Cornell box at
4 000 elements, solved, rendered, and solved-then-rendered, best of N runs each, the two
interleaved so that both see the same load. Build both in release mode first:

    cargo build --release -p radiosity-cli
    pip install .                      # maturin's default: the release profile
    python bench/python/compare.py     # --cli PATH, --elements N, --repeat N, --size PX

The command line's times are wall-clock times of the whole process (start, load, work,
writing its output); Python's are those of the calls, plus writing the PNG in the render
rows, as the command line does. Results (seconds) go to stdout as a table and, with
--json FILE, to a file.
"""

import argparse
import json
import os
import pathlib
import subprocess
import sys
import tempfile
import time
import warnings

import radiosity as rad

REPO = pathlib.Path(__file__).resolve().parents[2]


def timed(f):
    t = time.perf_counter()
    f()
    return time.perf_counter() - t


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cli", default=str(REPO / "target" / "release" / "radiosity"))
    ap.add_argument("--elements", type=int, default=4000)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--size", type=int, default=rad.DEFAULTS["width"])
    ap.add_argument("--only", action="append", choices=["solve", "render", "both"],
                    help="run only these rows (solve, render, both = solve + render)")
    ap.add_argument("--json", help="write the results here")
    a = ap.parse_args()
    if not os.access(a.cli, os.X_OK):
        sys.exit(f"no command-line binary at {a.cli}: cargo build --release -p radiosity-cli")
    warnings.simplefilter("ignore", rad.RadiosityWarning)
    scene = rad.cornell_box()
    tmp = pathlib.Path(tempfile.mkdtemp(prefix="radiosity-bench-"))
    saved = tmp / "box.radsol"
    size = ["--width", str(a.size), "--height", str(a.size)]

    def cli(*args):
        subprocess.run([a.cli, *map(str, args)], check=True, capture_output=True)

    def py_solve():
        rad.solve(scene, elements=a.elements)

    def py_render():
        img = rad.render(rad.load_solution(saved), width=a.size, height=a.size)
        (tmp / "py.png").write_bytes(img.to_png())

    def py_solve_render():
        # What `radiosity render` does: a solve with the coarse hemicubes the final gather
        # allows (its RENDER_HEMICUBE_RES and RENDER_HEMICUBES_PER_AXIS), then the image.
        sol = rad.solve(scene, elements=a.elements, hemicube_res=32, hemicubes_per_axis=1)
        img = rad.render(sol, width=a.size, height=a.size)
        (tmp / "py.png").write_bytes(img.to_png())

    cli("solve", "--elements", a.elements, "--save", saved)
    keys = {"solve": "solve", "render (saved solution)": "render", "solve + render": "both"}
    rows = {
        "solve": (
            lambda: cli("solve", "--elements", a.elements, "--json", tmp / "s.json"),
            py_solve,
        ),
        "render (saved solution)": (
            lambda: cli("render", "--solution", saved, "-o", tmp / "c.png", *size),
            py_render,
        ),
        "solve + render": (
            lambda: cli("render", "--elements", a.elements, "-o", tmp / "c.png", *size),
            py_solve_render,
        ),
    }
    results = {}
    for name, (c, p) in rows.items():
        if a.only and keys[name] not in a.only:
            continue
        tc, tp = [], []
        for _ in range(a.repeat):
            tc.append(timed(c))
            tp.append(timed(p))
        results[name] = {"cli": min(tc), "python": min(tp), "cli_all": tc, "python_all": tp}
    print(f"Cornell box, {a.elements} elements, {a.size}² pixels, best of {a.repeat} "
          f"(load {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores)")
    print(f"{'':26s} {'CLI s':>8s} {'Python s':>9s} {'Python/CLI':>11s}")
    for name, r in results.items():
        print(f"{name:26s} {r['cli']:8.3f} {r['python']:9.3f} {r['python'] / r['cli']:11.3f}")
    if a.json:
        pathlib.Path(a.json).write_text(json.dumps(results, indent=2) + "\n")


if __name__ == "__main__":
    main()
