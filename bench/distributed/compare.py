#!/usr/bin/env python3
"""Strong scaling of the MPI solve (issue 16): one process, then `mpirun -np N`, per case.

For each run: wall time, every rank's time per phase (form factors, solve) from its
progress lines (`rank r/N: form_factors done in X s`), the bytes each rank sent (counted
by the communicator: `rank r/N: sent B bytes in all, P per solver step`), its peak RSS
(`/proc/self/status` VmHWM, printed on the same line), and whether the CSV is the single
process's byte for byte. The single process's phase times come from its summary lines.
Needs only the Python standard library, `mpirun`, and a feature build:

    scripts/mpi-setup.sh
    cargo build --release -p radiosity-cli --features mpi
    python3 bench/distributed/compare.py --out results.md            # the quick cases
    python3 bench/distributed/compare.py --full --out results.md     # + hierarchical ones

Rank counts above the core count measure contention, not scaling; give `--threads` so
that ranks × threads is the core count (the default: 1 thread per rank).
"""

import argparse
import os
import platform
import re
import resource
import subprocess
import sys
import tempfile
import time

LOG_DIR = None  # --logs: each run's stderr is kept there

MPI_ENV = {
    "OMPI_ALLOW_RUN_AS_ROOT": "1",
    "OMPI_ALLOW_RUN_AS_ROOT_CONFIRM": "1",
    "OMPI_MCA_btl": "self,vader",
    "OMPI_MCA_btl_vader_single_copy_mechanism": "none",
    "OMPI_MCA_oob_tcp_if_include": "lo",
    "OMPI_MCA_btl_tcp_if_include": "lo",
}


def cases(full, elements):
    quick = [
        ("cornell-jacobi", ["builtin:cornell", "--solver", "jacobi", "--elements", str(elements)]),
        (
            "cornell-progressive",
            ["builtin:cornell", "--solver", "progressive", "--elements", str(elements)],
        ),
    ]
    slow = [
        ("interior4-hierarchical", ["builtin:interior:4", "--solver", "hierarchical"]),
        (
            "cornell64k-hierarchical",
            ["builtin:cornell", "--solver", "hierarchical", "--elements", "64000"],
        ),
        # 64 000 elements' F (16 GB) exceeds the default budget: rows computed as shot, and
        # 2 000 of the shots (it would take several per element to converge).
        (
            "cornell64k-progressive-2000-shots",
            [
                "builtin:cornell",
                "--solver",
                "progressive",
                "--elements",
                "64000",
                "--max-iterations",
                "2000",
            ],
        ),
    ]
    return quick + (slow if full else [])


def run(binary, ranks, args, workdir, name, threads):
    csv = os.path.join(workdir, f"{name}-np{ranks}.csv")
    cmd = [binary, "solve", *args, "--threads", str(threads), "--csv", csv]
    if ranks > 1:
        cmd = ["mpirun", "--oversubscribe", "--bind-to", "none", "-np", str(ranks), *cmd]
    env = dict(os.environ, **MPI_ENV)
    env.pop("RAYON_NUM_THREADS", None)
    print("$ " + " ".join(cmd), file=sys.stderr, flush=True)
    t = time.time()
    cpu0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    p = subprocess.run(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    cpu1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    wall = time.time() - t
    if p.returncode != 0:
        sys.exit(f"{' '.join(cmd)} failed ({p.returncode}):\n{p.stderr[-4000:]}")
    err = p.stderr
    if LOG_DIR:
        with open(os.path.join(LOG_DIR, f"{name}-np{ranks}.log"), "w") as f:
            f.write(err)
    # CPU of every rank (and mpirun), reaped by mpirun and then by us.
    cpu = (cpu1.ru_utime - cpu0.ru_utime) + (cpu1.ru_stime - cpu0.ru_stime)
    out = {"wall": wall, "cpu": cpu, "csv": csv, "ranks": {}}
    for m in re.finditer(
        r"^rank (\d+)/\d+: (\w+) done in ([0-9.]+) s(?: \(CPU ([0-9.]+) s\))?", err, re.M
    ):
        r = out["ranks"].setdefault(int(m.group(1)), {})
        r[m.group(2)] = float(m.group(3))
        if m.group(4):
            r[m.group(2) + "_cpu"] = float(m.group(4))
    for m in re.finditer(
        r"^rank (\d+)/\d+: sent (\d+) bytes in all, (\d+) per solver step \((\d+) steps\), "
        r"peak RSS (.+)$",
        err,
        re.M,
    ):
        r = out["ranks"].setdefault(int(m.group(1)), {})
        r["sent"], r["per_step"], r["steps"], r["rss"] = (
            int(m.group(2)),
            int(m.group(3)),
            int(m.group(4)),
            m.group(5),
        )
    # The hierarchical solver's link factors (and their exchange): a note per rank.
    for m in re.finditer(r"^(?:rank (\d+)/\d+: |\s*)link factors: ([0-9.]+) s", err, re.M):
        r = out["ranks"].setdefault(int(m.group(1) or 0), {})
        r["form_factors"] = float(m.group(2))
    if ranks == 1:
        r = out["ranks"].setdefault(0, {})
        for m in re.finditer(r"^\s*(\w+):\s+([0-9.]+) s, peak heap", err, re.M):
            r[m.group(1)] = float(m.group(2))
        m = re.search(r"^solver \S+: (\d+) steps", err, re.M)
        r["steps"] = int(m.group(1)) if m else None
        r["sent"], r["per_step"] = 0, 0
    # Without stored rows, the pass of one row per element for the row sums stands in for
    # the form factors (it computes them all once, storing none).
    for r in out["ranks"].values():
        if "row_sums" in r and "form_factors" not in r:
            r["form_factors"] = r["row_sums"]
            if "row_sums_cpu" in r:
                r["form_factors_cpu"] = r["row_sums_cpu"]
    m = re.search(r"^elements: (\d+)", err, re.M)
    out["elements"] = int(m.group(1)) if m else None
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--binary", default="target/release/radiosity")
    ap.add_argument("--ranks", type=int, default=2, help="the rank count to compare with 1")
    ap.add_argument("--threads", type=int, default=1, help="threads per rank")
    ap.add_argument("--elements", type=int, default=4000, help="Cornell box elements (quick cases)")
    ap.add_argument(
        "--full", action="store_true", help="also the hierarchical and 64 000-element cases"
    )
    ap.add_argument("--only", help="run only the cases whose name contains this")
    ap.add_argument("--skip", help="leave out the cases whose name contains this")
    ap.add_argument("--logs", help="keep each run's stderr in this folder")
    ap.add_argument("--out", help="write the Markdown report here (default: stdout)")
    a = ap.parse_args()
    global LOG_DIR
    LOG_DIR = a.logs
    if LOG_DIR:
        os.makedirs(LOG_DIR, exist_ok=True)
    lines = [
        "# Distributed solve: 1 against %d ranks" % a.ranks,
        "",
        f"{platform.node()}, {os.cpu_count()} cores, {a.threads} thread(s) per rank, "
        f"binary {a.binary}, {time.strftime('%Y-%m-%d %H:%M')}.",
        "",
        "| case | elements | ranks | wall s | CPU s (all) | form factors s (per rank) "
        "| FF CPU s (per rank) | solve s (per rank) | steps | bytes sent per step (per rank) "
        "| peak RSS (per rank) | CSV = 1 rank's |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    with tempfile.TemporaryDirectory() as d:
        for name, args in cases(a.full, a.elements):
            if (a.only and a.only not in name) or (a.skip and a.skip in name):
                continue
            base = None
            for ranks in (1, a.ranks):
                r = run(a.binary, ranks, args, d, name, a.threads)
                if base is None:
                    base = r
                same = open(r["csv"], "rb").read() == open(base["csv"], "rb").read()
                per = [r["ranks"][k] for k in sorted(r["ranks"])]
                col = lambda key, fmt: " / ".join(fmt(p.get(key)) for p in per)
                num = lambda x: "-" if x is None else f"{x:.2f}"
                lines.append(
                    f"| {name} | {r['elements']} | {ranks} | {r['wall']:.1f} | {r['cpu']:.1f} "
                    f"| {col('form_factors', num)} | {col('form_factors_cpu', num)} "
                    f"| {col('solve', num)} "
                    f"| {per[0].get('steps')} | {col('per_step', str)} "
                    f"| {col('rss', str)} | {'yes' if same else 'no'} |"
                )
                print(lines[-1], file=sys.stderr, flush=True)
    lines += [
        "",
        "Wall and CPU time are of the whole command (CPU: every rank's user + system time, and",
        "mpirun's); FF CPU is a rank's process CPU time over its form factor phase (the 1-rank",
        "run prints no rank lines, so its FF CPU is not measured: its FF wall time is close to",
        "it with one thread). Bytes per step are the rank's total divided by its solver steps (the one-off gathers of",
        "row sums and the solution included); the 1-rank RSS is not printed by a plain run.",
        "For the hierarchical solver, form factors are its link factors and their exchange",
        "(a part of its solve: the solve column includes them); its tree, refinement and",
        "sweeps are replicated. Progressive refinement without stored rows shoots replicated",
        "(every rank computes every shooter's row); its form factors column is the pass of",
        "one row per element for the row sums (nothing stored), which is split over the ranks.",
    ]
    text = "\n".join(lines) + "\n"
    if a.out:
        with open(a.out, "w") as f:
            f.write(text)
    print(text)


if __name__ == "__main__":
    main()
