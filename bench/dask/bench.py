#!/usr/bin/env python3
"""Dask: jobs per minute with one and with two workers, and the per-task overhead.

    python bench/dask/bench.py                 # --elements N, --variants N, --tasks N

1. Throughput: the same variants of the Cornell box (lamp colours × dimming levels;
   see `variants`) solved by `radiosity.distributed.solve_variants` on a LocalCluster
   of one and of two single-threaded worker processes (`threads=1` per task), bound to
   127.0.0.1, best of --repeat runs each; beside them the serial loop in this process
   (`Variant.solve`, one form factor matrix per variant) and the same loop sharing form
   factors per key (`form_factors` once per key, `solve(..., precomputed=)`).
   Jobs per minute = variants / wall time (cluster start-up not included; every run
   submits new task keys, so nothing is reused from the one before).
2. Overhead: --tasks variants of a trivial scene (a closed box of six quads with a
   lamp, about 50 elements) on one worker, against the same work in this process (one
   `form_factors`, then `solve(..., precomputed=)` per variant): (cluster time − local
   time) / tasks. The cluster's time includes meshing every variant on the client for
   its key, pickling, scheduling and gathering.

Prints a table; --json FILE writes the figures too. Wall-clock figures on a shared
machine: run it on an idle one, and compare only runs of the same build.
"""

import argparse
import json
import time
import warnings

import numpy as np

import radiosity as rad
from radiosity.distributed import plan, solve_variants


def variants(n):
    """n variants: lamp colours (which may regrade the mesh) × dimming levels."""
    colours = [(17.0, 12.0, 4.0), (20.0, 10.0, 4.0), (12.0, 12.0, 12.0), (8.0, 10.0, 16.0)]
    dims = [1.0, 0.5, 0.25, 0.75]
    out = []
    for i in range(n):
        c = colours[i % len(colours)]
        d = dims[(i // len(colours)) % len(dims)]
        out.append(rad.Variant(materials={"light": {"emission": c}}, dim={"default": d}))
    return out


def box_scene():
    """A closed 1 m cube (inward quads) with a small lamp under its ceiling."""
    v = np.array(
        [[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [0, 0, 1], [1, 0, 1], [1, 1, 1], [0, 1, 1]],
        dtype=float,
    )
    faces = np.array(
        [[0, 1, 2, 3], [4, 7, 6, 5], [0, 4, 5, 1], [1, 5, 6, 2], [2, 6, 7, 3], [3, 7, 4, 0]]
    )
    lamp = np.array([[0.4, 0.4, 0.99], [0.6, 0.4, 0.99], [0.6, 0.6, 0.99], [0.4, 0.6, 0.99]])
    verts = np.vstack([v, lamp])
    faces = np.vstack([faces, [[8, 11, 10, 9]]])
    emission = np.zeros((7, 3))
    emission[6] = 10.0
    return rad.Scene.from_arrays(verts, faces, reflectance=(0.5, 0.5, 0.5), emission=emission)


def timed(f):
    t = time.perf_counter()
    out = f()
    return time.perf_counter() - t, out


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--elements", type=int, default=300)
    ap.add_argument("--variants", type=int, default=8)
    ap.add_argument("--tasks", type=int, default=200)
    ap.add_argument("--repeat", type=int, default=2)
    ap.add_argument("--json")
    a = ap.parse_args()
    from distributed import Client, LocalCluster

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", rad.RadiosityWarning)
        scene = rad.cornell_box()
    vs = variants(a.variants)
    rows = {}

    def settings(run):
        # A tolerance a hair apart per run: new task keys, the same work.
        return dict(elements=a.elements, threads=1, tolerance=1e-4 * (1 + 1e-9 * run))

    t_plan, groups = timed(lambda: plan(scene, vs, **settings(0)))
    t, ref = timed(lambda: [v.solve(scene, **settings(0)) for v in vs])
    rows["serial loop, F per variant"] = t

    def shared_loop():
        s = settings(0)
        ffs = {k: rad.form_factors(vs[ix[0]].scene(scene), **s) for k, ix in groups.items()}
        out = [None] * len(vs)
        for k, ix in groups.items():
            for i in ix:
                out[i] = vs[i].finish(rad.solve(vs[i].scene(scene), precomputed=ffs[k], **s))
        return out

    t, shared = timed(shared_loop)
    rows["serial loop, F per key"] = t
    assert all(np.array_equal(x.radiosity, y.radiosity) for x, y in zip(ref, shared))
    run = 1
    for workers in (1, 2):
        with LocalCluster(
            n_workers=workers,
            threads_per_worker=1,
            processes=True,
            host="127.0.0.1",
            dashboard_address=None,
        ) as cluster, Client(cluster) as client:
            best = float("inf")
            for _ in range(a.repeat):
                t, got = timed(lambda: solve_variants(client, scene, vs, **settings(run)))
                run += 1
                best = min(best, t)
                assert all(np.array_equal(x.radiosity, y.radiosity) for x, y in zip(ref, got))
            rows[f"dask, {workers} worker{'s' if workers > 1 else ''}"] = best

    # Per-task overhead on a trivial scene, one worker.
    box = box_scene()
    tiny = dict(elements=24, threads=1)
    tv = [rad.Variant(dim={"default": 1.0 + i * 1e-6}) for i in range(a.tasks)]

    def local_shared():
        ff = rad.form_factors(box, **tiny)
        return [v.finish(rad.solve(box, precomputed=ff, **tiny)) for v in tv]

    t_local, _ = timed(local_shared)
    with LocalCluster(
        n_workers=1, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address=None
    ) as cluster, Client(cluster) as client:
        solve_variants(client, box, tv[:5], **tiny)  # warm the worker's imports
        t_dask, _ = timed(lambda: solve_variants(client, box, tv, **dict(tiny, tolerance=2e-4)))
    overhead = (t_dask - t_local) / a.tasks
    elements = rad.form_factors(scene, **settings(0)).elements
    print(
        f"Cornell box, elements={a.elements} ({elements} elements), {len(vs)} variants, "
        f"{len(groups)} form factor keys"
    )
    print(f"grouping the variants by key on the client (plan): {t_plan:.2f} s")
    print(f"{'':34s} {'wall s':>8s} {'jobs/min':>9s}")
    for k, t in rows.items():
        print(f"{k:34s} {t:8.2f} {60 * len(vs) / t:9.1f}")
    print(
        f"trivial scene ({rad.solve(box, **tiny).elements} elements), {a.tasks} tasks on one "
        f"worker: local {1e3 * t_local / a.tasks:.2f} ms/task, dask "
        f"{1e3 * t_dask / a.tasks:.2f} ms/task, overhead {1e3 * overhead:.2f} ms/task"
    )
    if a.json:
        with open(a.json, "w") as f:
            json.dump(
                {
                    "elements": elements,
                    "variants": len(vs),
                    "keys": len(groups),
                    "plan_seconds": t_plan,
                    "seconds": rows,
                    "jobs_per_minute": {k: 60 * len(vs) / t for k, t in rows.items()},
                    "overhead_ms_per_task": 1e3 * overhead,
                    "local_ms_per_task": 1e3 * t_local / a.tasks,
                },
                f,
                indent=2,
            )


if __name__ == "__main__":
    main()
