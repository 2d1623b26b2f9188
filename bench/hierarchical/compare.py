#!/usr/bin/env python3
"""Benchmark of the hierarchical solver (issue 5): one Markdown report.

* `builtin:interior:DETAIL` (the generated furnished room) at the default threshold:
  leaves, clusters, links, time, peak memory, reciprocity/residual check; with --fine, again at a 4x
  finer threshold, and the power per object of the two compared.
* The Cornell box: the uniform hemicube solution at --reference-elements as the reference,
  then the hierarchical solver (and the uniform one) at the sizes given, each with its
  worst power per object and channel against the reference.

Every figure comes from the binary's own JSON summary (`solve --json`, keys in
docs/output.md): `timing.total_seconds`, `timing.peak_rss_bytes`, `hierarchy.*`,
`radiosity_power_by_object_w`. Needs only the Python standard library.

    cargo build --release -p radiosity-cli
    python3 bench/hierarchical/compare.py --fine --out results.md
"""

import argparse
import json
import os
import platform
import subprocess
import sys
import tempfile
import time


def run(binary, args, workdir, name, threads):
    out = os.path.join(workdir, name + ".json")
    env = dict(os.environ)
    if threads:
        env["RAYON_NUM_THREADS"] = str(threads)
    cmd = [binary, "solve", *args, "--json", out]
    print("$ " + " ".join(cmd), file=sys.stderr, flush=True)
    t = time.time()
    p = subprocess.run(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    if p.returncode != 0:
        sys.exit(f"{' '.join(cmd)} failed ({p.returncode}):\n{p.stderr[-4000:]}")
    with open(out) as f:
        j = json.load(f)
    j["_wall"] = time.time() - t
    j["_cmd"] = " ".join(["radiosity", "solve", *args])
    return j


def worst(a, b):
    """Worst relative difference of power per object and channel; (value, object, count > 2 %)."""
    pa, pb = a["radiosity_power_by_object_w"], b["radiosity_power_by_object_w"]
    rows = []
    for name in sorted(pb):
        d = max(abs(x / y - 1.0) for x, y in zip(pa[name], pb[name]) if y > 0)
        rows.append((d, name))
    rows.sort(reverse=True)
    return rows[0][0], rows[0][1], sum(1 for d, _ in rows if d > 0.02), len(rows), rows


def gib(b):
    return f"{b / 2**30:.2f} GiB" if b >= 2**30 else f"{b / 2**20:.0f} MiB"


def row(j, ref=None):
    h = j.get("hierarchy") or {}
    ff = j["form_factors"]
    cells = [
        f"`{j['_cmd']}`",
        f"{h['leaves']:,}" if h else f"{j['elements']:,}",
        f"{h['clusters']:,}" if h else "–",
        f"{h['links']:,}" if h else f"({j['elements'] ** 2:,})",
        f"{j['timing']['total_seconds']:.1f} s",
        gib(j["timing"]["peak_rss_bytes"] or 0),
        f"{j['reciprocity_residual_check']:.1e}",
        f"{ff['row_sum_area_weighted_mean']:.4f}",
    ]
    if ref is not None:
        w, name, _, _, _ = worst(j, ref)
        cells.append(f"{100 * w:.2f} % ({name})")
    return "| " + " | ".join(cells) + " |"


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--binary", default="target/release/radiosity")
    ap.add_argument("--detail", type=int, default=8, help="builtin:interior:DETAIL (8: 282 836 triangles)")
    ap.add_argument("--fine", action="store_true", help="also solve the interior at a 4x finer threshold (≈ 20 min here)")
    ap.add_argument("--cornell", default="4000,8000,16000,100000,400000", help="hierarchical --elements sizes for the Cornell box ('' for none)")
    ap.add_argument("--uniform", default="4000,8000", help="uniform hemicube (Jacobi) --elements sizes for the Cornell box, to compare at equal accuracy ('' for none)")
    ap.add_argument("--reference-elements", type=int, default=16000, help="uniform hemicube reference for the Cornell box")
    ap.add_argument("--threads", type=int, default=0)
    ap.add_argument("--workdir", default=None)
    ap.add_argument("--out", default=None)
    a = ap.parse_args()
    work = a.workdir or tempfile.mkdtemp(prefix="hr-bench-")
    os.makedirs(work, exist_ok=True)

    lines = [
        f"# Hierarchical radiosity benchmark ({time.strftime('%Y-%m-%d %H:%M')})",
        "",
        f"- machine: {platform.machine()}, {os.cpu_count()} cores; threads: {a.threads or 'all'}",
        f"- binary: `{a.binary}`; figures from its `--json` summary (time = whole process, peak = max RSS)",
        "",
    ]
    head = "| command | leaves | clusters | links | time | peak | recip./residual check | row sum (area-weighted) |"
    sep = "|---|---:|---:|---:|---:|---:|---:|---:|"

    if a.detail > 0:
        scene = f"builtin:interior:{a.detail}"
        d = run(a.binary, [scene, "--solver", "hierarchical"], work, "interior", a.threads)
        lines += [f"## `{scene}`", "", head, sep, row(d)]
        if a.fine:
            eps = d["hierarchy"]["threshold_w_m2"] / 4
            q = run(a.binary, [scene, "--solver", "hierarchical", "--hr-threshold", f"{eps:.6g}"], work, "interior-fine", a.threads)
            lines.append(row(q))
            w, name, n2, n, rows = worst(d, q)
            lines += [
                "",
                f"Power per object, default against the 4× finer threshold: worst {100 * w:.2f} % ({name}), "
                f"{n - n2} of {n} objects within 2 %. Worst five: "
                + ", ".join(f"{o} {100 * x:.2f} %" for x, o in rows[:5])
                + f". Not delivered by F (W, G): {d['undelivered_w'][1]:.3f} against {q['undelivered_w'][1]:.3f}.",
            ]
        lines.append("")

    sizes = [int(s) for s in a.cornell.split(",") if s.strip()]
    if sizes:
        ref = run(a.binary, ["builtin:cornell", "--solver", "jacobi", "--elements", str(a.reference_elements), "--tolerance", "1e-6"], work, "cornell-ref", a.threads)
        lines += [
            f"## Cornell box (reference: uniform hemicube, {a.reference_elements} elements)",
            "",
            head + " worst power per object |",
            sep + "---:|",
            row(ref) + " reference |",
        ]
        for n in [int(s) for s in a.uniform.split(",") if s.strip()]:
            j = run(a.binary, ["builtin:cornell", "--solver", "jacobi", "--elements", str(n), "--tolerance", "1e-6"], work, f"cornell-u{n}", a.threads)
            lines.append(row(j, ref))
        for n in sizes:
            j = run(a.binary, ["builtin:cornell", "--solver", "hierarchical", "--elements", str(n), "--tolerance", "1e-6"], work, f"cornell-h{n}", a.threads)
            lines.append(row(j, ref))
        lines.append("")

    text = "\n".join(lines)
    print(text)
    if a.out:
        with open(a.out, "w") as f:
            f.write(text + "\n")


if __name__ == "__main__":
    main()
