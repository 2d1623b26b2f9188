#!/usr/bin/env python3
"""View factor benchmark: `radiosity viewfactors` against pyviewfactor 1.1, same meshes, same run.

    python3 bench/viewfactors/compare.py --sizes 8,16,32 --out results.md

Scenes (k = faces per wall edge, so every face is a (1/k m)² square):

* ``cube``  a closed unit cube (1 m), each wall split into k×k quads, N = 6k², normals
  into the box. Exact answer known for k = 1; every row must sum to 1.
* ``block`` the same cube with an axis-aligned box standing on the floor
  (x, z in [k//4, k-k//4]/k, height (k//2)/k, outward normals, floor cells under it
  removed): a closed enclosure with occlusion, rows must still sum to 1 (k >= 4).
* ``cornell`` our built-in Cornell box (``radiosity viewfactors`` with no mesh), ours
  only, at each ``--max-face-size`` in ``--cornell-sizes`` (m). It is open at the
  front, so its rows sum to less than 1.

Conventions: every matrix here is ``F[i, j]`` = fraction of the energy leaving face i
that reaches face j (rows sum to 1 in a closed enclosure). pyviewfactor returns
``F[i, j] = F(j -> i)``; the worker transposes it before saving, so ``F_pvf.npy`` is in
the same convention as ours. OBJ face i (in file order) = PolyData cell i = row i.

Timings: wall clock of the matrix computation. pyviewfactor runs in a fresh subprocess
per size: import, a Numba JIT warm-up on a tiny mesh of the same kind (reported apart),
then the timed ``compute_viewfactor_matrix`` call (mesh building excluded). Ours is
timed as the whole ``radiosity viewfactors`` process (load, compute, write .npy). Peak
memory is the child's ``ru_maxrss`` from ``os.wait4`` (the per-child value of
``getrusage(RUSAGE_CHILDREN)``), so it includes the interpreter, pyvista/VTK and Numba.

Only numpy is needed by this script itself; the pyviewfactor side needs pyviewfactor
(which pulls pyvista, numba, scipy). Anything missing is reported and skipped.
"""

import argparse
import datetime
import json
import math
import os
import platform
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
REPO = HERE.parent.parent

# Unit cube, k = 1: closed forms (Howell's catalogue C-11 and C-14 with all sides = 1).
def exact_parallel_unit_squares():
    X = Y = 1.0
    return 2.0 / (math.pi * X * Y) * (
        math.log(math.sqrt((1 + X * X) * (1 + Y * Y) / (1 + X * X + Y * Y)))
        + X * math.sqrt(1 + Y * Y) * math.atan(X / math.sqrt(1 + Y * Y))
        + Y * math.sqrt(1 + X * X) * math.atan(Y / math.sqrt(1 + X * X))
        - X * math.atan(X) - Y * math.atan(Y))


def exact_perpendicular_unit_squares():
    H = W = 1.0
    h2, w2 = H * H, W * W
    a = (1 + w2) * (1 + h2) / (1 + w2 + h2)
    b = (w2 * (1 + w2 + h2) / ((1 + w2) * (w2 + h2))) ** w2
    c = (h2 * (1 + h2 + w2) / ((1 + h2) * (h2 + w2))) ** h2
    return 1.0 / (math.pi * W) * (
        W * math.atan(1 / W) + H * math.atan(1 / H)
        - math.sqrt(h2 + w2) * math.atan(1 / math.sqrt(h2 + w2))
        + 0.25 * math.log(a * b * c))


# ---------------------------------------------------------------------------------------
# Meshes. Vertices live on an integer grid (units of 1/k m) so shared corners are shared
# exactly; coordinates are written as i/k.

AXES = "xyz"


class MeshBuilder:
    def __init__(self, k):
        self.k = k
        self.vid = {}        # grid point (ints) -> vertex index
        self.verts = []      # grid points
        self.faces = []      # lists of 4 vertex indices
        self.normals = []    # expected unit normal (axis, sign)
        self.objects = []    # (name, first face, face count)

    def _v(self, g):
        g = tuple(int(c) for c in g)
        if g not in self.vid:
            self.vid[g] = len(self.verts)
            self.verts.append(g)
        return self.vid[g]

    def rect(self, name, axis, level, ur, vr, sign, skip=None):
        """Quads of one cell each on the plane coordinate[axis] = level, over the grid
        ranges ur x vr of the next two axes (cyclic), normal = sign * e_axis; vertices
        counter-clockwise seen from the side the normal points to."""
        b, c = (axis + 1) % 3, (axis + 2) % 3   # e_b x e_c = e_axis
        first = len(self.faces)
        for iu in range(ur[0], ur[1]):
            for iv in range(vr[0], vr[1]):
                if skip is not None and skip(iu, iv):
                    continue
                corners = []
                for du, dv in ((0, 0), (1, 0), (1, 1), (0, 1)):
                    g = [0, 0, 0]
                    g[axis], g[b], g[c] = level, iu + du, iv + dv
                    corners.append(g)
                if sign < 0:
                    corners = [corners[0], corners[3], corners[2], corners[1]]
                self.faces.append([self._v(g) for g in corners])
                self.normals.append((axis, sign))
        self.objects.append((name, first, len(self.faces) - first))

    def arrays(self):
        import numpy as np
        pts = np.array(self.verts, dtype=np.float64) / self.k
        faces = np.array(self.faces, dtype=np.int64)
        return pts, faces

    def check(self):
        """Newell normal of every face equals the intended one; areas are 1/k²."""
        import numpy as np
        pts, faces = self.arrays()
        P = pts[faces]                                # (N, 4, 3)
        n = np.cross(P[:, 1] - P[:, 0], P[:, 2] - P[:, 0]) + \
            np.cross(P[:, 2] - P[:, 0], P[:, 3] - P[:, 0])
        area = 0.5 * np.linalg.norm(n, axis=1)
        want = np.zeros_like(n)
        for f, (axis, sign) in enumerate(self.normals):
            want[f, axis] = sign
        assert np.allclose(n / (2 * area[:, None]), want), "face orientation bug"
        assert np.allclose(area, 1.0 / self.k ** 2), "face area bug"
        return area

    def write_obj(self, path, comment):
        k = self.k
        with open(path, "w") as f:
            f.write(f"# {comment}\n# generated by bench/viewfactors/compare.py; "
                    f"length unit m; {len(self.faces)} faces\n")
            for g in self.verts:
                f.write("v %r %r %r\n" % tuple(c / k for c in g))
            for name, first, count in self.objects:
                f.write(f"o {name}\n")
                for face in self.faces[first:first + count]:
                    f.write("f " + " ".join(str(i + 1) for i in face) + "\n")


def cube_mesh(k, block=False):
    m = MeshBuilder(k)
    x, y, z = 0, 1, 2
    full = (0, k)
    i0, i1, h = k // 4, k - k // 4, k // 2
    under = None
    if block:
        # floor is axis y with (u, v) = (z, x)
        under = lambda iz, ix: i0 <= ix < i1 and i0 <= iz < i1
    # axis y: (u, v) = (z, x); axis x: (u, v) = (y, z); axis z: (u, v) = (x, y)
    m.rect("floor", y, 0, full, full, +1, skip=under)
    m.rect("ceiling", y, k, full, full, -1)
    m.rect("x0", x, 0, full, full, +1)
    m.rect("x1", x, k, full, full, -1)
    m.rect("z0", z, 0, full, full, +1)
    m.rect("z1", z, k, full, full, -1)
    if block:
        m.rect("block_top", y, h, (i0, i1), (i0, i1), +1)
        m.rect("block_x0", x, i0, (0, h), (i0, i1), -1)
        m.rect("block_x1", x, i1, (0, h), (i0, i1), +1)
        m.rect("block_z0", z, i0, (i0, i1), (0, h), -1)
        m.rect("block_z1", z, i1, (i0, i1), (0, h), +1)
    return m


def read_obj_faces(path):
    """Faces of an OBJ as vertex coordinates, in file order (to check what we wrote)."""
    import numpy as np
    vs, fs = [], []
    with open(path) as f:
        for line in f:
            t = line.split()
            if not t:
                continue
            if t[0] == "v":
                vs.append([float(c) for c in t[1:4]])
            elif t[0] == "f":
                fs.append([int(c.split("/")[0]) - 1 for c in t[1:]])
    return np.array(vs)[np.array(fs)]


# ---------------------------------------------------------------------------------------
# Subprocesses with their own peak memory.

# A child's ru_maxrss starts from its parent's peak at fork (Linux keeps the high-water
# mark across exec), and this script holds N×N matrices, so every command runs under a
# small wrapper that forks it and reports its own child's peak on stderr.
_PEAK_MARKER = "@@peak-rss-kib "
_PEAK_WRAPPER = (
    "import os, sys\n"
    "pid = os.fork()\n"
    "if pid == 0:\n"
    "    try:\n"
    "        os.execvp(sys.argv[1], sys.argv[1:])\n"
    "    finally:\n"
    "        os._exit(127)\n"
    "_, st, ru = os.wait4(pid, 0)\n"
    f"sys.stderr.write('\\n{_PEAK_MARKER}%d\\n' % ru.ru_maxrss)\n"
    "sys.exit(os.waitstatus_to_exitcode(st))\n")


def run_measured(cmd, timeout, env=None, cwd=None):
    """Run cmd; return rc, wall_s, peak_mib (the child's ru_maxrss via wait4), output."""
    res = {"cmd": [str(c) for c in cmd], "rc": None, "wall_s": None, "peak_mib": None,
           "stdout": "", "stderr": "", "timed_out": False, "error": None}
    with tempfile.TemporaryFile() as fo, tempfile.TemporaryFile() as fe:
        t0 = time.perf_counter()
        try:
            p = subprocess.Popen([sys.executable, "-S", "-c", _PEAK_WRAPPER] + [str(c) for c in cmd], stdout=fo, stderr=fe, env=env,
                                 cwd=cwd, start_new_session=True)
        except OSError as e:
            res["error"] = f"could not start: {e}"
            return res

        def kill():
            res["timed_out"] = True
            try:
                os.killpg(p.pid, signal.SIGKILL)
            except OSError:
                pass

        timer = threading.Timer(timeout, kill)
        timer.start()
        try:
            while True:
                try:
                    _, status, ru = os.wait4(p.pid, 0)
                    break
                except InterruptedError:
                    continue
        finally:
            timer.cancel()
        res["wall_s"] = time.perf_counter() - t0
        p.returncode = os.waitstatus_to_exitcode(status)   # reaped: Popen must not wait
        res["rc"] = p.returncode
        fo.seek(0)
        fe.seek(0)
        res["stdout"] = fo.read().decode(errors="replace")
        err = fe.read().decode(errors="replace")
        marker = err.rfind(_PEAK_MARKER)
        if marker >= 0:
            res["peak_mib"] = int(err[marker + len(_PEAK_MARKER):].split()[0]) / 1024.0
            err = err[:marker].rstrip("\n")
            err = err + "\n" if err else ""
        else:
            res["peak_mib"] = ru.ru_maxrss / 1024.0        # KiB on Linux
        res["stderr"] = err
    return res


def tail(s, n=15):
    lines = s.strip().splitlines()
    return "\n".join(("    " + l) for l in lines[-n:])


# ---------------------------------------------------------------------------------------
# The pyviewfactor worker (runs in its own process: python3 compare.py --_pvf-worker ...)

def pvf_worker(argv):
    ap = argparse.ArgumentParser()
    ap.add_argument("--_pvf-worker", action="store_true")
    ap.add_argument("--mesh", required=True)      # .npz with points, faces
    ap.add_argument("--scene", required=True)     # cube | block
    ap.add_argument("--out-npy", required=True)
    ap.add_argument("--out-json", required=True)
    a = ap.parse_args(argv)
    info = {}

    t = time.perf_counter()
    import numpy as np
    import pyvista as pv
    import numba
    import pyviewfactor as pvf
    from pyviewfactor import pvf_viewfactor_computations as vc
    info["import_s"] = time.perf_counter() - t
    info["versions"] = {"pyviewfactor": pvf.__version__, "numba": numba.__version__,
                        "pyvista": pv.__version__, "numpy": np.__version__}
    info["numba_threads"] = numba.config.NUMBA_NUM_THREADS

    # Time the two Numba-parallel kernels inside the call (module globals, so this
    # wraps exactly what compute_viewfactor_matrix calls).
    phase = {"sa30_s": 0.0, "obstruction_s": 0.0, "pairs_integrated": 0}

    def wrap(fn, key):
        def w(*args, **kw):
            t0 = time.perf_counter()
            r = fn(*args, **kw)
            phase[key] += time.perf_counter() - t0
            if key == "sa30_s":
                phase["pairs_integrated"] += len(r)
            return r
        return w
    vc._batch_sa30_parallel = wrap(vc._batch_sa30_parallel, "sa30_s")
    vc._batch_obstruction_bvh = wrap(vc._batch_obstruction_bvh, "obstruction_s")

    def polydata(points, faces):
        cells = np.hstack([np.full((len(faces), 1), faces.shape[1]), faces]).ravel()
        return pv.PolyData(points, cells)

    def matrix(mesh):
        obstacles = [mesh] if a.scene == "block" else None
        return vc.compute_viewfactor_matrix(mesh, obstacles=obstacles)

    # Warm-up on a tiny mesh of the same kind: JIT compilation of every kernel used.
    warm_k = 4 if a.scene == "block" else 1
    wm = cube_mesh(warm_k, block=(a.scene == "block"))
    wpts, wfaces = wm.arrays()
    wmesh = polydata(wpts, wfaces)
    t = time.perf_counter()
    Fw = matrix(wmesh)
    info["jit_warmup_s"] = time.perf_counter() - t
    info["warmup_mesh"] = f"{a.scene} k={warm_k}, N={len(wfaces)}"
    if a.scene == "cube":
        # pvf: F[i, j] = F(j -> i). Face 0 = floor, 1 = ceiling, 2 = x0.
        info["unit_cube"] = {"F_opposite": float(Fw[1, 0]), "F_adjacent": float(Fw[2, 0])}
    for key in phase:
        phase[key] = 0 if key == "pairs_integrated" else 0.0

    d = np.load(a.mesh)
    mesh = polydata(d["points"], d["faces"])
    assert mesh.n_cells == len(d["faces"])
    rss = _rss_mib()
    t = time.perf_counter()
    F = matrix(mesh)
    info["matrix_s"] = time.perf_counter() - t
    info["rss_before_mib"] = rss
    info.update(phase)
    try:
        info["threading_layer"] = numba.threading_layer()
    except Exception:
        info["threading_layer"] = None
    np.save(a.out_npy, np.ascontiguousarray(F.T))   # to F[i, j] = F(i -> j)
    with open(a.out_json, "w") as f:
        json.dump(info, f, indent=1)
    return 0


def _rss_mib():
    try:
        with open("/proc/self/status") as f:
            for line in f:
                if line.startswith("VmRSS:"):
                    return int(line.split()[1]) / 1024.0
    except OSError:
        pass
    return None


# ---------------------------------------------------------------------------------------
# Statistics

def stats(F, areas):
    import numpy as np
    n = F.shape[0]
    rs = F.sum(axis=1)
    out = {"n": n, "row_min": float(rs.min()), "row_max": float(rs.max()),
           "row_err": float(np.abs(1.0 - rs).max()), "recip": None,
           "negatives": int((F < 0).sum())}
    if areas is not None:
        AF = areas[:, None] * F
        den = float(AF.max())
        out["recip"] = float(np.abs(AF - AF.T).max()) / den if den > 0 else 0.0
    return out


def diff(F, Fref, E=None):
    import numpy as np
    d = np.abs(F - Fref)
    m = Fref > 1e-12
    out = {"abs": float(d.max()),
           "rel": float((d[m] / Fref[m]).max()) if m.any() else 0.0,
           "argmax": [int(i) for i in np.unravel_index(int(d.argmax()), d.shape)]}
    if E is not None and E.shape == F.shape:
        out["within_err"] = float((d <= E + 1e-15).mean())
        out["err_max"] = float(E.max())
    return out


# ---------------------------------------------------------------------------------------
# The two sides

def run_pvf(scene, k, npz, work, timeout, env):
    npy, js = work / "F_pvf.npy", work / "pvf.json"
    for p in (npy, js):
        if p.exists():
            p.unlink()
    r = run_measured([sys.executable, str(Path(__file__).resolve()), "--_pvf-worker",
                      "--mesh", npz, "--scene", scene, "--out-npy", npy,
                      "--out-json", js], timeout, env=env)
    if r["rc"] != 0 or not js.exists():
        why = "timed out" if r["timed_out"] else (r["error"] or f"exit status {r['rc']}")
        print(f"  pyviewfactor FAILED ({why}); skipping its columns:\n{tail(r['stderr'])}")
        return None
    info = json.load(open(js))
    info["peak_mib"] = r["peak_mib"]
    info["npy"] = str(npy)
    return info


def ours_available(binary):
    if not binary.exists():
        return f"binary {binary} not found (build: cargo build --release -p radiosity-cli)"
    r = run_measured([binary, "viewfactors", "--help"], 60)
    if r["rc"] != 0:
        msg = (r["stderr"] or r["stdout"]).strip().splitlines()
        return (f"`{binary} viewfactors` is not available (exit {r['rc']}: "
                f"{msg[0] if msg else ''})")
    return None


def run_ours(binary, args, work, timeout, env):
    F, E, R = work / "F_ours.npy", work / "E_ours.npy", work / "R_ours.json"
    for p in (F, E, R):
        if p.exists():
            p.unlink()
    r = run_measured([binary, "viewfactors", *args, "-o", F, "--errors", E, "--report", R],
                     timeout, env=env, cwd=work)
    r["F"], r["E"], r["R"] = F, E, R
    return r


def matrix_seconds(rep):
    """Our `view_factors` phase (the matrix and its report, no file I/O) from the report."""
    for ph in (rep or {}).get("phases", []):
        if ph.get("name") == "view_factors":
            return ph.get("seconds")
    return None


def load_ours(r, n_expected):
    """(F, E, report, note) from a finished run of ours; F None if unusable."""
    import numpy as np
    note = None
    try:
        F = np.load(r["F"]).astype(np.float64)
    except Exception as e:
        return None, None, None, f"cannot read {r['F']}: {e}"
    if F.ndim != 2 or F.shape[0] != F.shape[1] or \
            (n_expected is not None and F.shape[0] != n_expected):
        return None, None, None, (f"{r['F']} has shape {F.shape}, expected "
                                  f"({n_expected}, {n_expected})")
    E = None
    try:
        E = np.load(r["E"]).astype(np.float64)
        if E.shape != F.shape:
            note = f"E_ours.npy has shape {E.shape}, ignored"
            E = None
    except Exception as e:
        note = f"no usable E_ours.npy ({e})"
    rep = None
    try:
        rep = json.load(open(r["R"]))
    except Exception as e:
        note = (note + "; " if note else "") + f"no usable R_ours.json ({e})"
    return F, E, rep, note


def areas_from_report(rep, n):
    """Per-face areas if the report lists them (any key with 'area', n numbers)."""
    import numpy as np

    def walk(o):
        if isinstance(o, dict):
            for key, v in o.items():
                if "area" in key.lower() and isinstance(v, list) and len(v) == n and \
                        all(isinstance(x, (int, float)) for x in v):
                    return np.array(v, dtype=np.float64)
                got = walk(v)
                if got is not None:
                    return got
        return None
    return walk(rep) if rep is not None else None


def report_scalars(rep, prefix="", out=None):
    out = {} if out is None else out
    if isinstance(rep, dict):
        for key, v in rep.items():
            if isinstance(v, (int, float, str, bool)) and len(out) < 40:
                out[prefix + key] = v
            elif isinstance(v, dict):
                report_scalars(v, prefix + key + ".", out)
    return out


# ---------------------------------------------------------------------------------------
# Output

def fmt(x, spec):
    if x is None:
        return "—"
    if isinstance(x, str):
        return x
    return format(x, spec)


COLS = ["scene", "k", "N", "tool", "pairs", "time s", "matrix s", "pairs/s", "peak MiB",
        "max \\|1 − Σ_j F_ij\\|", "row sum min / max", "reciprocity err",
        "max \\|ΔF\\| vs pvf", "max rel ΔF vs pvf", "pvf time / ours",
        "pvf / ours, matrix only"]


def row(scene, k, tool, n, t, peak, st, dv=None, ratio=None, t_matrix=None,
        ratio_matrix=None):
    pairs = n * (n - 1)
    return [scene, str(k), str(n), tool, str(pairs), fmt(t, ".3f"), fmt(t_matrix, ".3f"),
            fmt(pairs / t if t else None, ".3g"), fmt(peak, ".0f"),
            fmt(st["row_err"] if st else None, ".2e"),
            (f"{st['row_min']:.6f} / {st['row_max']:.6f}" if st else "—"),
            fmt(st["recip"] if st else None, ".1e"),
            fmt(dv["abs"] if dv else None, ".2e"), fmt(dv["rel"] if dv else None, ".2e"),
            fmt(ratio, ".2f"), fmt(ratio_matrix, ".2f")]


def table(rows):
    lines = ["| " + " | ".join(COLS) + " |",
             "|" + "|".join("---" if i < 4 else "---:" for i in range(len(COLS))) + "|"]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(lines)


def parse_list(s, conv):
    return [conv(x) for x in s.split(",") if x.strip()] if s else []


def main():
    if "--_pvf-worker" in sys.argv:
        return pvf_worker(sys.argv[1:])
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--sizes", default="8,16,32",
                    help="cube sizes k (faces per wall edge, N = 6k²), comma-separated")
    ap.add_argument("--block-sizes", default=None,
                    help="sizes k for the occluded cube-with-block scene (k >= 4); "
                         "default: the --sizes that are >= 4; '' for none")
    ap.add_argument("--cornell-sizes", default="none,0.1,0.05",
                    help="ours on the built-in Cornell box: --max-face-size values in "
                         "m, 'none' = without the flag; '' for none")
    ap.add_argument("--out", default=None, help="write the Markdown report here too")
    ap.add_argument("--binary", default=str(REPO / "target/release/radiosity"),
                    help="our CLI (default: target/release/radiosity of this repository)")
    ap.add_argument("--workdir", default=str(HERE / "work"),
                    help="meshes and matrices go here, one folder per scene and size")
    ap.add_argument("--threads", type=int, default=None,
                    help="threads for both tools (NUMBA_NUM_THREADS, RAYON_NUM_THREADS); "
                         "default: their own default, all cores")
    ap.add_argument("--timeout", type=float, default=3600, help="seconds per run")
    ap.add_argument("--our-tolerances", default="1e-9,1e-6",
                    help="ours is run once per --tolerance value (relative accuracy per entry)")
    ap.add_argument("--skip-pvf", action="store_true")
    ap.add_argument("--skip-ours", action="store_true")
    a = ap.parse_args()

    try:
        import numpy as np
    except ImportError:
        print("compare.py needs numpy: pip install numpy scipy pyviewfactor")
        return 1

    sizes = parse_list(a.sizes, int)
    bsizes = [k for k in sizes if k >= 4] if a.block_sizes is None else \
        parse_list(a.block_sizes, int)
    bad = [k for k in bsizes if k < 4]
    if bad:
        print(f"block scene needs k >= 4; dropping {bad}")
        bsizes = [k for k in bsizes if k >= 4]
    csizes = parse_list(a.cornell_sizes, str)
    work = Path(a.workdir).resolve()
    work.mkdir(parents=True, exist_ok=True)
    binary = Path(a.binary).resolve()

    env = dict(os.environ)
    if a.threads:
        env["NUMBA_NUM_THREADS"] = str(a.threads)
        env["RAYON_NUM_THREADS"] = str(a.threads)

    ours_missing = "skipped (--skip-ours)" if a.skip_ours else ours_available(binary)
    if ours_missing:
        print(f"OURS: {ours_missing}. Our columns are skipped.")

    header = [f"# View factors: radiosity vs pyviewfactor ({datetime.datetime.now():%Y-%m-%d %H:%M})",
              "",
              f"- machine: {platform.machine()}, {os.cpu_count()} cores ({_cpu_model()}), "
              f"threads: {a.threads or 'default (all cores)'}",
              f"- python {platform.python_version()}, " + _versions(),
              f"- ours: `{binary}` " + (f"({ours_missing})" if ours_missing
                                        else f"({_our_version(binary)})"),
              "- F[i, j] = fraction leaving face i that reaches face j; pvf's matrix is "
              "transposed to that. pairs = N(N−1) ordered pairs; pairs/s = pairs / time.",
              "- pvf time = `compute_viewfactor_matrix` call only (its Numba JIT warm-up is "
              "reported apart below); ours = the whole `radiosity viewfactors` process "
              "(load, matrix, report, writing F and its error matrix).",
              "- matrix s = pvf's call; ours: the `view_factors` phase from its report (the "
              "matrix with its checks, no file I/O), the like-for-like comparison.",
              "- peak MiB = the child process's max RSS (Python + VTK + Numba for pvf), "
              "measured under a small forking wrapper so the script's own memory is not "
              "counted.", ""]
    rows, details = [], []

    def scene_runs(scene, k):
        d = work / f"{scene}_k{k}"
        d.mkdir(parents=True, exist_ok=True)
        m = cube_mesh(k, block=(scene == "block"))
        areas = m.check()
        pts, faces = m.arrays()
        obj = d / "box.obj"
        m.write_obj(obj, f"{'cube with block' if scene == 'block' else 'unit cube'}, k={k}")
        npz = d / "mesh.npz"
        np.savez(npz, points=pts, faces=faces)
        P = read_obj_faces(obj)                     # the OBJ is what the arrays say
        assert P.shape == (len(faces), 4, 3) and np.array_equal(P, pts[faces])
        n = len(faces)
        print(f"\n== {scene} k={k}: N={n} faces, {n * (n - 1)} ordered pairs ({obj})")

        pv_info, Fp = None, None
        if not a.skip_pvf:
            pv_info = run_pvf(scene, k, npz, d, a.timeout, env)
        if pv_info:
            Fp = np.load(pv_info["npy"])
            st = stats(Fp, areas)
            t = pv_info["matrix_s"]
            print(f"  pyviewfactor: {t:.3f} s ({n * (n - 1) / t:.4g} pairs/s), JIT warm-up "
                  f"{pv_info['jit_warmup_s']:.2f} s, peak {pv_info['peak_mib']:.0f} MiB, "
                  f"max|1-rowsum| {st['row_err']:.3e}, reciprocity {st['recip']:.1e}")
            rows.append(row(scene, k, "pyviewfactor", n, t, pv_info["peak_mib"], st,
                            t_matrix=pv_info["matrix_s"]))
            det = (f"- {scene} k={k}, pyviewfactor: import {pv_info['import_s']:.2f} s, JIT "
                   f"warm-up {pv_info['jit_warmup_s']:.2f} s ({pv_info['warmup_mesh']}); "
                   f"matrix {t:.3f} s, of which SA-30 kernel {pv_info['sa30_s']:.3f} s over "
                   f"{pv_info['pairs_integrated']} integrated pairs (upper triangle, the "
                   f"rest by reciprocity)")
            if scene == "block":
                det += f", obstruction kernel {pv_info['obstruction_s']:.3f} s"
            det += (f"; RSS before the call {pv_info['rss_before_mib']:.0f} MiB; "
                    f"{pv_info['numba_threads']} Numba threads "
                    f"({pv_info.get('threading_layer')})")
            details.append(det)
            if "unit_cube" in pv_info and not any("unit cube k=1" in x for x in details):
                u = pv_info["unit_cube"]
                eo, ea = exact_parallel_unit_squares(), exact_perpendicular_unit_squares()
                details.append(
                    f"- unit cube k=1 (pvf warm-up): F_opposite {u['F_opposite']:.10f} "
                    f"(exact {eo:.10f}, error {u['F_opposite'] - eo:+.1e}), F_adjacent "
                    f"{u['F_adjacent']:.10f} (exact {ea:.10f}, error "
                    f"{u['F_adjacent'] - ea:+.1e})")

        def our_run(tol):
            r = run_ours(binary, [obj, "--tolerance", tol], d, a.timeout, env)
            if r["rc"] != 0:
                why = "timed out" if r["timed_out"] else (r["error"] or f"exit status {r['rc']}")
                print(f"  OURS FAILED ({why}): {' '.join(r['cmd'])}\n{tail(r['stderr'])}")
                details.append(f"- {scene} k={k}, ours: FAILED ({why})")
                return
            F, E, rep, note = load_ours(r, n)
            if F is None:
                print(f"  OURS: {note}")
                details.append(f"- {scene} k={k}, ours: {note}")
                return
            st = stats(F, areas)
            dv = diff(F, Fp, E) if Fp is not None else None
            ratio = pv_info["matrix_s"] / r["wall_s"] if pv_info else None
            t_matrix = matrix_seconds(rep)
            ratio_m = pv_info["matrix_s"] / t_matrix if pv_info and t_matrix else None
            print(f"  ours: {r['wall_s']:.3f} s ({n * (n - 1) / r['wall_s']:.4g} pairs/s), peak "
                  f"{r['peak_mib']:.0f} MiB, max|1-rowsum| {st['row_err']:.3e}, reciprocity "
                  f"{st['recip']:.1e}" + (f", max|F-Fpvf| {dv['abs']:.2e} (rel {dv['rel']:.2e}), "
                                           f"pvf/ours time {ratio:.2f}" if dv else "") +
                  (f", matrix only {t_matrix:.3f} s (pvf/ours {ratio_m:.2f})" if ratio_m else ""))
            rows.append(row(scene, k, f"ours (tol {tol})", n, r["wall_s"], r["peak_mib"], st, dv,
                            ratio, t_matrix, ratio_m))
            det = f"- {scene} k={k}, ours (tol {tol}): {' '.join(str(c) for c in r['cmd'][1:])}"
            if dv:
                i, j = dv["argmax"]
                det += f"; largest |ΔF| at ({i}, {j}): ours {F[i, j]:.10g}, pvf {Fp[i, j]:.10g}"
                if "within_err" in dv:
                    det += (f"; {100 * dv['within_err']:.2f} % of entries have |ΔF| ≤ our "
                            f"stated error (max stated {dv['err_max']:.1e})")
            if st["negatives"]:
                det += f"; {st['negatives']} NEGATIVE entries"
            if note:
                det += f"; note: {note}"
            sc = report_scalars(rep)
            if sc:
                det += "; report: " + ", ".join(f"{key}={v}" for key, v in list(sc.items())[:12])
            details.append(det)

        if ours_missing:
            return
        for tol in parse_list(a.our_tolerances, str):
            our_run(tol)

    for scene, ks in (("cube", sizes), ("block", bsizes)):
        for k in ks:
            try:
                scene_runs(scene, k)
            except Exception as e:      # keep going: one broken size must not end the run
                print(f"  ERROR in {scene} k={k}: {type(e).__name__}: {e}")
                details.append(f"- {scene} k={k}: ERROR {type(e).__name__}: {e}")

    # Built-in Cornell box, ours only (pyviewfactor has no Cornell box of ours).
    crow = []
    if csizes and not ours_missing:
        for s in csizes:
            d = work / f"cornell_{s}"
            d.mkdir(parents=True, exist_ok=True)
            args = [] if s == "none" else ["--max-face-size", s]
            print(f"\n== built-in Cornell box, {'no --max-face-size' if not args else 'max face size ' + s + ' m'}")
            try:
                r = run_ours(binary, args, d, a.timeout, env)
                if r["rc"] != 0:
                    err = r["stderr"]
                    if args and ("max-face-size" in err or "unexpected argument" in err):
                        print(f"  --max-face-size refused; skipping the subdivided sizes:"
                              f"\n{tail(err, 5)}")
                        details.append("- cornell: `--max-face-size` refused: "
                                       + (err.strip().splitlines() or [""])[0])
                        break
                    why = "timed out" if r["timed_out"] else f"exit status {r['rc']}"
                    print(f"  OURS FAILED ({why})\n{tail(err)}")
                    details.append(f"- cornell {s}: ours FAILED ({why})")
                    continue
                F, E, rep, note = load_ours(r, None)
                if F is None:
                    print(f"  OURS: {note}")
                    continue
                n = F.shape[0]
                st = stats(F, areas_from_report(rep, n))
                print(f"  ours: N={n}, {r['wall_s']:.3f} s, peak {r['peak_mib']:.0f} MiB, row "
                      f"sums {st['row_min']:.6f}..{st['row_max']:.6f} (open box: < 1)")
                crow.append(row("cornell", s if s != "none" else "—", "ours", n, r["wall_s"],
                                r["peak_mib"], st, t_matrix=matrix_seconds(rep)))
                det = f"- cornell {s}: {' '.join(str(c) for c in r['cmd'][1:])}"
                if st["recip"] is None:
                    det += "; reciprocity not computed (no face areas in the report)"
                if note:
                    det += f"; note: {note}"
                details.append(det)
            except Exception as e:
                print(f"  ERROR in cornell {s}: {type(e).__name__}: {e}")

    md = header + ["## Closed unit cube and cube with block (same meshes for both tools)", "",
                   table(rows) if rows else "(no results)", ""]
    if crow:
        md += ["## Built-in Cornell box (ours only; open front, so rows sum to < 1; "
               "k column = --max-face-size in m)", "", table(crow), ""]
    md += ["## Details", ""] + details + [""]
    text = "\n".join(md)
    print("\n" + text)
    if a.out:
        Path(a.out).write_text(text)
        print(f"(written to {a.out})")
    return 0


def _cpu_model():
    try:
        for line in open("/proc/cpuinfo"):
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "?"


def _versions():
    from importlib import metadata
    out = []
    for p in ("numpy", "scipy", "numba", "pyvista", "vtk", "pyviewfactor"):
        try:
            out.append(f"{p} {metadata.version(p)}")
        except metadata.PackageNotFoundError:
            out.append(f"{p} (not installed)")
    return ", ".join(out)


def _our_version(binary):
    r = run_measured([binary, "--version"], 30)
    return r["stdout"].strip() or "version unknown"


if __name__ == "__main__":
    sys.exit(main())
