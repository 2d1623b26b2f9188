//! Closed-form form factors: the exact point-to-polygon factor (Lambert's contour
//! formula) and textbook reference configurations (Howell's catalogue).

use crate::math::{Vec3, PI};

/// Form factor from a differential area at `x` with unit normal `n` to a planar polygon,
/// unoccluded, by Lambert's formula `F = |Σ_k θ_k (n · ĝ_k)| / 2π`, where θ_k is the angle
/// the edge k subtends at `x` and ĝ_k the unit normal of the plane through `x` and the edge.
///
/// The polygon must lie entirely on the front side of the plane through `x`
/// (`n · (p − x) ≥ 0`); clip it first otherwise
/// ([`clip_to_halfspace`](crate::geometry::polygon::clip_to_halfspace)). Either winding
/// gives the same (non-negative) result. Exact up to rounding, and bounded (≤ 1) even
/// when `x` touches the polygon.
pub fn point_to_polygon(x: Vec3, n: Vec3, polygon: &[Vec3]) -> f64 {
    let k = polygon.len();
    if k < 3 {
        return 0.0;
    }
    let mut sum = 0.0;
    let mut prev = polygon[k - 1] - x;
    for &p in polygon {
        let cur = p - x;
        let c = prev.cross(cur);
        let cl = c.length();
        if cl > 0.0 {
            // θ = atan2(|a × b|, a · b) is accurate at small and large angles.
            let theta = cl.atan2(prev.dot(cur));
            sum += theta * n.dot(c) / cl;
        }
        prev = cur;
    }
    sum.abs() / (2.0 * PI)
}

/// Howell C-11: between two directly opposed, parallel, equal rectangles of sides `a` and
/// `b` at distance `c` (all in one length unit).
pub fn parallel_rectangles(a: f64, b: f64, c: f64) -> f64 {
    let x = a / c;
    let y = b / c;
    let x1 = (1.0 + x * x).sqrt();
    let y1 = (1.0 + y * y).sqrt();
    (2.0 / (PI * x * y))
        * (((1.0 + x * x) * (1.0 + y * y) / (1.0 + x * x + y * y))
            .sqrt()
            .ln()
            + x * y1 * (x / y1).atan()
            + y * x1 * (y / x1).atan()
            - x * x.atan()
            - y * y.atan())
}

/// Howell C-14: from a rectangle of sides `l` (the common edge) × `w` to a perpendicular
/// rectangle of sides `l` × `h` sharing the edge of length `l`.
pub fn perpendicular_rectangles(l: f64, w: f64, h: f64) -> f64 {
    let hh = h / l;
    let ww = w / l;
    let h2 = hh * hh;
    let w2 = ww * ww;
    let s = (h2 + w2).sqrt();
    let a = (1.0 + w2) * (1.0 + h2) / (1.0 + w2 + h2);
    let b = w2 * (1.0 + w2 + h2) / ((1.0 + w2) * (w2 + h2));
    let c = h2 * (1.0 + h2 + w2) / ((1.0 + h2) * (h2 + w2));
    (1.0 / (PI * ww))
        * (ww * (1.0 / ww).atan() + hh * (1.0 / hh).atan() - s * (1.0 / s).atan()
            + 0.25 * (a.ln() + w2 * b.ln() + h2 * c.ln()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn howell_references() {
        assert!((parallel_rectangles(1.0, 1.0, 1.0) - 0.1998248957).abs() < 1e-9);
        assert!((parallel_rectangles(2.0, 1.0, 1.0) - 0.285875).abs() < 1e-6);
        assert!((perpendicular_rectangles(1.0, 1.0, 1.0) - 0.2000437761).abs() < 1e-9);
        assert!((perpendicular_rectangles(1.0, 1.0, 2.0) - 0.232853).abs() < 1e-6);
    }

    #[test]
    fn point_to_rectangle_through_its_corner_matches_howell_b3() {
        // Differential element to a parallel 1×1 rectangle at height 1, above one corner.
        let sq = [
            Vec3::new(0.0, 0.0, 1.0),
            Vec3::new(1.0, 0.0, 1.0),
            Vec3::new(1.0, 1.0, 1.0),
            Vec3::new(0.0, 1.0, 1.0),
        ];
        let f = point_to_polygon(Vec3::ZERO, Vec3::Z, &sq);
        assert!((f - 0.1385316060).abs() < 1e-9, "{f}");
        // Reversed winding: same value.
        let mut r = sq;
        r.reverse();
        assert!((point_to_polygon(Vec3::ZERO, Vec3::Z, &r) - f).abs() < 1e-15);
    }

    #[test]
    fn a_huge_parallel_plane_approaches_one() {
        let s = 1e6;
        let sq = [
            Vec3::new(-s, -s, 1.0),
            Vec3::new(s, -s, 1.0),
            Vec3::new(s, s, 1.0),
            Vec3::new(-s, s, 1.0),
        ];
        assert!((point_to_polygon(Vec3::ZERO, Vec3::Z, &sq) - 1.0).abs() < 1e-5);
    }
}
