//! Scan conversion of convex polygons with perspective depth: the visibility query behind
//! hemicube item buffers and image rasterization.
//!
//! Coverage is decided per pixel centre from scanline spans whose end points are computed
//! from each edge in a canonical order, so two polygons that share an edge compute the
//! same crossing and cover every centre on it between them: no cracks.

use crate::math::Vec3;

/// A pixel grid over a window of the image plane `depth = 1`: the centre of pixel
/// `(px, py)` is at `(x0 + (px + 0.5) dx, y0 + (py + 0.5) dy)` (a negative `dy` puts row 0
/// at the top).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Viewport {
    /// Pixels per row.
    pub width: usize,
    /// Rows.
    pub height: usize,
    /// Image-plane x of the left edge of column 0.
    pub x0: f64,
    /// Image-plane y of the first edge of row 0.
    pub y0: f64,
    /// Pixel width in image-plane units (> 0).
    pub dx: f64,
    /// Pixel height in image-plane units (non-zero; negative for top-down rows).
    pub dy: f64,
}

/// Rasterize a convex polygon given in view coordinates `(x, y, depth)` with every
/// `depth > 0` (clip against a near plane first). Calls `f(px, py, w)` for every pixel
/// centre inside the polygon's projection, where `w = 1/depth` of the polygon there.
/// Polygons seen edge-on (plane through the eye) produce nothing.
pub fn rasterize_convex(poly: &[Vec3], vp: &Viewport, mut f: impl FnMut(usize, usize, f64)) {
    let k = poly.len();
    if !(3..=32).contains(&k) {
        return;
    }
    let mut nrm = Vec3::ZERO;
    for i in 0..k {
        nrm += poly[i].cross(poly[(i + 1) % k]);
    }
    let d = nrm.dot(poly[0]);
    let scale = poly.iter().map(|p| p.length_squared()).fold(0.0, f64::max) * nrm.length();
    if !(d.abs() > 1e-14 * scale) {
        return;
    }
    // w(sx, sy) = (n · (sx, sy, 1)) / d
    let (wa, wb, wc) = (nrm.x / d, nrm.y / d, nrm.z / d);
    // Projected vertices in pixel coordinates (centres at integers).
    let mut q = [[0.0f64; 2]; 32];
    let (mut ymin, mut ymax) = (f64::INFINITY, f64::NEG_INFINITY);
    for (i, p) in poly.iter().enumerate() {
        let sx = p.x / p.z;
        let sy = p.y / p.z;
        let px = (sx - vp.x0) / vp.dx - 0.5;
        let py = (sy - vp.y0) / vp.dy - 0.5;
        if !(px.is_finite() && py.is_finite()) {
            return;
        }
        q[i] = [px, py];
        ymin = ymin.min(py);
        ymax = ymax.max(py);
    }
    let row_lo = ymin.ceil().max(0.0);
    let row_hi = ymax.floor().min(vp.height as f64 - 1.0);
    if row_lo > row_hi {
        return;
    }
    // Edges in canonical order (by y, then x) so shared edges compute identical crossings.
    let mut edges = [([0.0f64; 2], [0.0f64; 2]); 32];
    let mut ne = 0;
    for i in 0..k {
        let (a, b) = (q[i], q[(i + 1) % k]);
        if a[1] == b[1] {
            continue; // horizontal: its end points are covered by the neighbouring edges
        }
        let (a, b) = if (a[1], a[0]) <= (b[1], b[0]) {
            (a, b)
        } else {
            (b, a)
        };
        edges[ne] = (a, b);
        ne += 1;
    }
    for row in row_lo as usize..=row_hi as usize {
        let y = row as f64;
        let (mut xl, mut xr) = (f64::INFINITY, f64::NEG_INFINITY);
        for &(a, b) in &edges[..ne] {
            if y < a[1] || y > b[1] {
                continue;
            }
            let x = a[0] + (y - a[1]) * (b[0] - a[0]) / (b[1] - a[1]);
            xl = xl.min(x);
            xr = xr.max(x);
        }
        let c0 = xl.ceil().max(0.0);
        let c1 = xr.floor().min(vp.width as f64 - 1.0);
        if !(c0 <= c1) {
            continue;
        }
        let sy = vp.y0 + (y + 0.5) * vp.dy;
        for col in c0 as usize..=c1 as usize {
            let sx = vp.x0 + (col as f64 + 0.5) * vp.dx;
            f(col, row, wa * sx + wb * sy + wc);
        }
    }
}

/// Clip a polygon in view coordinates to `depth ≥ near` (Sutherland–Hodgman).
pub fn clip_near(poly: &[Vec3], near: f64, out: &mut Vec<Vec3>) {
    crate::geometry::polygon::clip_to_halfspace(poly, Vec3::new(0.0, 0.0, near), Vec3::Z, out);
}

#[cfg(test)]
mod tests {
    use super::*;

    fn vp(n: usize) -> Viewport {
        Viewport {
            width: n,
            height: n,
            x0: -1.0,
            y0: -1.0,
            dx: 2.0 / n as f64,
            dy: 2.0 / n as f64,
        }
    }

    #[test]
    fn two_triangles_sharing_a_diagonal_cover_every_pixel_once_or_twice() {
        let n = 97;
        let mut count = vec![0u8; n * n];
        let a = Vec3::new(-0.9, -0.83, 1.0);
        let b = Vec3::new(0.77, -0.95, 1.0);
        let c = Vec3::new(0.91, 0.88, 1.0);
        let d = Vec3::new(-0.8, 0.71, 1.0);
        rasterize_convex(&[a, b, c], &vp(n), |x, y, _| count[y * n + x] += 1);
        rasterize_convex(&[a, c, d], &vp(n), |x, y, _| count[y * n + x] += 1);
        let mut quad = vec![0u8; n * n];
        rasterize_convex(&[a, b, c, d], &vp(n), |x, y, _| quad[y * n + x] += 1);
        for i in 0..n * n {
            // Everything the quad covers, the two halves cover (no crack on the diagonal).
            assert!(quad[i] == 0 || count[i] >= 1, "crack at pixel {i}");
            assert!(count[i] <= 2);
        }
    }

    #[test]
    fn depth_is_interpolated_perspective_correctly() {
        // A plane z = 2 + x: at the image centre the depth is 2.
        let p = [
            Vec3::new(-1.0, -1.0, 1.0),
            Vec3::new(1.0, -1.0, 3.0),
            Vec3::new(1.0, 1.0, 3.0),
            Vec3::new(-1.0, 1.0, 1.0),
        ];
        let n = 8;
        let mut ws = Vec::new();
        rasterize_convex(&p, &vp(n), |x, y, w| ws.push((x, y, w)));
        assert!(ws.len() > 8);
        for (x, _, w) in ws {
            // Ray through the pixel centre: depth z satisfies z = 2 + sx z.
            let sx = -1.0 + (x as f64 + 0.5) * 2.0 / n as f64;
            let z = 2.0 / (1.0 - sx);
            assert!((w - 1.0 / z).abs() < 1e-12);
        }
    }
}
