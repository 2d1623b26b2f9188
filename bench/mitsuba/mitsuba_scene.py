"""Mitsuba 3's Cornell box, taken from Mitsuba's own API, and its path-traced reference.

Used by compare.py; can be run alone:

    python3 bench/mitsuba/mitsuba_scene.py export out/cornell.xml
    python3 bench/mitsuba/mitsuba_scene.py reference out/ --spp 32768 --chunk 2048

The scene is `mi.cornell_box()` with two changes that the comparison asks for: the path
tracer's `max_depth` is -1 (unbounded; the preset's 8 is about 1 % dark) and the film's
reconstruction filter is `box` (a pixel is the average over its own square, as ours is).

The XML is written from the dictionary itself: every `to_world` is written as the 4×4
matrix Mitsuba holds (`Transform.matrix`), every reflectance and radiance as the RGB
value in the dictionary, so nothing is re-typed by hand.
"""

import argparse
import os
import sys
import time

import numpy as np


def setup():
    if "DRJIT_LIBLLVM_PATH" not in os.environ:
        for p in (
            "/usr/lib/x86_64-linux-gnu/libLLVM.so.19.1",
            "/usr/lib/llvm-19/lib/libLLVM.so",
            "/usr/lib/x86_64-linux-gnu/libLLVM-19.so",
        ):
            if os.path.exists(p):
                os.environ["DRJIT_LIBLLVM_PATH"] = p
                break
    import mitsuba as mi

    mi.set_variant("llvm_ad_rgb")
    return mi


def scene_dict(mi):
    d = mi.cornell_box()
    d["integrator"]["max_depth"] = -1
    d["sensor"]["film"]["rfilter"] = {"type": "box"}
    return d


def _matrix(t):
    m = np.array(t.matrix, dtype=np.float64).reshape(4, 4)
    return " ".join(repr(float(x)) for x in m.flatten())


def _rgb(name, v):
    v = v["value"]
    return f'<rgb name="{name}" value="{v[0]!r}, {v[1]!r}, {v[2]!r}"/>'


def to_xml(mi, d):
    """Mitsuba XML for the diffuse Cornell box dictionary (the subset it uses)."""
    out = ['<scene version="3.0.0">']
    s = d["sensor"]
    film = s["film"]
    out.append(
        f'  <sensor type="{s["type"]}" id="camera">\n'
        f'    <string name="fov_axis" value="{s["fov_axis"]}"/>\n'
        f'    <float name="fov" value="{float(s["fov"])!r}"/>\n'
        f'    <transform name="to_world"><matrix value="{_matrix(s["to_world"])}"/></transform>\n'
        f'    <film type="hdrfilm"><integer name="width" value="{film["width"]}"/>'
        f'<integer name="height" value="{film["height"]}"/></film>\n'
        "  </sensor>"
    )
    for key, v in d.items():
        if isinstance(v, dict) and v.get("type") == "diffuse":
            out.append(f'  <bsdf type="diffuse" id="{key}">{_rgb("reflectance", v["reflectance"])}</bsdf>')
    for key, v in d.items():
        if not isinstance(v, dict) or v.get("type") not in ("rectangle", "cube"):
            continue
        body = [f'<transform name="to_world"><matrix value="{_matrix(v["to_world"])}"/></transform>']
        b = v.get("bsdf")
        if b is not None:
            assert b["type"] == "ref", b
            body.append(f'<ref id="{b["id"]}"/>')
        e = v.get("emitter")
        if e is not None:
            assert e["type"] == "area", e
            body.append(f'<emitter type="area">{_rgb("radiance", e["radiance"])}</emitter>')
        out.append(f'  <shape type="{v["type"]}" id="{key}">' + "".join(body) + "</shape>")
    out.append("</scene>")
    return "\n".join(out) + "\n"


def render(mi, scene, spp, seed):
    """One Mitsuba render: (linear RGB image as float64 array H×W×3, wall seconds)."""
    t = time.perf_counter()
    img = mi.render(scene, spp=spp, seed=seed)
    a = np.array(img, dtype=np.float64)[..., :3]
    return a, time.perf_counter() - t


def reference(mi, out_dir, spp, chunk):
    """Two independent halves of `spp` samples per pixel, each the mean of chunks of
    `chunk` samples with distinct seeds (the halves' seeds never overlap). Chunks already
    on disk are reused, so an interrupted run resumes. Returns (half_a, half_b)."""
    os.makedirs(out_dir, exist_ok=True)
    scene = mi.load_dict(scene_dict(mi))
    n = spp // chunk
    assert n % 2 == 0 and n * chunk == spp, "spp must be an even multiple of chunk"
    halves = [[], []]
    for k in range(n):
        path = os.path.join(out_dir, f"ref_{chunk}_{k:03d}.npy")
        if os.path.exists(path):
            a = np.load(path)
        else:
            a, t = render(mi, scene, chunk, seed=1000 + k)
            np.save(path, a)
            print(f"reference chunk {k + 1}/{n}: {chunk} spp in {t:.1f} s", file=sys.stderr)
        halves[k % 2].append(a)
    return np.mean(halves[0], axis=0), np.mean(halves[1], axis=0)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="cmd", required=True)
    e = sub.add_parser("export")
    e.add_argument("xml")
    r = sub.add_parser("reference")
    r.add_argument("out_dir")
    r.add_argument("--spp", type=int, default=32768)
    r.add_argument("--chunk", type=int, default=2048)
    args = ap.parse_args()
    mi = setup()
    if args.cmd == "export":
        with open(args.xml, "w") as f:
            f.write(to_xml(mi, scene_dict(mi)))
    else:
        a, b = reference(mi, args.out_dir, args.spp, args.chunk)
        ref = 0.5 * (a + b)
        noise = np.sqrt(np.mean((a - b) ** 2) / 4.0) / ref.mean()
        print(f"reference mean {ref.mean():.6f}, its own relative RMS noise {noise:.3e}")


if __name__ == "__main__":
    main()
