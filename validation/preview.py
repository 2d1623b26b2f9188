"""Side-by-side PNG of our image and Mitsuba's for each scene (for looking, not measuring).

    python3 validation/preview.py OURS_DIR MITSUBA_DIR OUT.png [NAMES...]

Reads OURS_DIR/<name>.exr and MITSUBA_DIR/<name>.exr (or <name>-preview.exr), exposes each
pair by the reference's mean, and tiles them: one row per scene, ours on the left.
"""
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import reference as r  # noqa: E402


def tone(a, scale):
    x = np.clip(a * scale, 0, 1)
    return np.where(x <= 0.0031308, 12.92 * x, 1.055 * x ** (1 / 2.4) - 0.055)


def main():
    ours, theirs, out = sys.argv[1:4]
    names = sys.argv[4:] or sorted(n[:-4] for n in os.listdir(ours) if n.endswith(".exr"))
    mi = r.setup()
    rows = []
    for n in names:
        a = r.read_exr(mi, os.path.join(ours, n + ".exr"))
        p = os.path.join(theirs, n + ".exr")
        if not os.path.exists(p):
            p = os.path.join(theirs, n + "-preview.exr")
        b = r.read_exr(mi, p)
        s = 0.35 / max(b.mean(), 1e-9)
        d = np.abs(a - b).mean(axis=2, keepdims=True) * s * 2
        rows.append(np.concatenate([tone(a, s), tone(b, s), np.repeat(np.clip(d, 0, 1), 3, axis=2)], axis=1))
        print(f"{n}: ours mean {a.mean():.5f}, reference mean {b.mean():.5f}, ratio {a.mean() / b.mean():.4f}")
    img = np.concatenate(rows, axis=0)
    mi.Bitmap(img.astype(np.float32), pixel_format=mi.Bitmap.PixelFormat.RGB).convert(
        mi.Bitmap.PixelFormat.RGB, mi.Struct.Type.UInt8, srgb_gamma=False).write(out)


if __name__ == "__main__":
    main()
