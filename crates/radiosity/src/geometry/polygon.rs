//! Small polygon utilities: Newell normals, planarity, convexity, triangulation, clipping.

use crate::math::Vec3;

/// Newell's vector: normal times twice the area, for any (even non-planar) polygon.
pub fn newell(points: &[Vec3]) -> Vec3 {
    let n = points.len();
    let mut v = Vec3::ZERO;
    for i in 0..n {
        let a = points[i];
        let b = points[(i + 1) % n];
        v += a.cross(b);
    }
    v
}

/// Area of a planar polygon (half the length of its Newell vector).
pub fn area(points: &[Vec3]) -> f64 {
    0.5 * newell(points).length()
}

/// Centroid of a planar polygon (area-weighted over a triangle fan).
pub fn centroid(points: &[Vec3]) -> Vec3 {
    let mut c = Vec3::ZERO;
    let mut a_sum = 0.0;
    for k in 1..points.len() - 1 {
        let a = 0.5
            * (points[k] - points[0])
                .cross(points[k + 1] - points[0])
                .length();
        c += (points[0] + points[k] + points[k + 1]) * (a / 3.0);
        a_sum += a;
    }
    if a_sum > 0.0 {
        c / a_sum
    } else {
        points.iter().copied().sum::<Vec3>() / points.len() as f64
    }
}

/// The point of a triangle or quad at unit-square coordinates `(u, v)`: uniform in area
/// for a triangle (square-root warp), bilinear for a quad (uniform for a parallelogram,
/// close to it for the near-parallelograms of a mesh).
pub fn point_at(points: &[Vec3], u: f64, v: f64) -> Vec3 {
    let p = points;
    if p.len() == 3 {
        let su = u.sqrt();
        p[0] * (1.0 - su) + p[1] * (su * (1.0 - v)) + p[2] * (su * v)
    } else {
        p[0] * ((1.0 - u) * (1.0 - v))
            + p[1] * (u * (1.0 - v))
            + p[2] * (u * v)
            + p[3] * ((1.0 - u) * v)
    }
}

/// Largest distance of a vertex from the plane through the centroid with the Newell
/// normal, in the points' unit.
pub fn planarity_error(points: &[Vec3]) -> f64 {
    let n = newell(points);
    let len = n.length();
    if len == 0.0 {
        return 0.0;
    }
    let n = n / len;
    let c = points.iter().copied().sum::<Vec3>() / points.len() as f64;
    points
        .iter()
        .map(|p| (*p - c).dot(n).abs())
        .fold(0.0, f64::max)
}

/// True when the planar polygon is strictly convex with respect to `normal` (every turn
/// goes the same way and no three consecutive vertices are collinear).
pub fn is_strictly_convex(points: &[Vec3], normal: Vec3, eps: f64) -> bool {
    let n = points.len();
    (0..n).all(|i| {
        let a = points[i];
        let b = points[(i + 1) % n];
        let c = points[(i + 2) % n];
        (b - a).cross(c - b).dot(normal) > eps
    })
}

/// Triangulate a simple planar polygon (convex or not) by ear clipping in the plane
/// perpendicular to `normal`. Returns index triples into `points`, counter-clockwise
/// about `normal`; zero-area ears are dropped. Falls back to a fan if no ear is found
/// (a self-intersecting input).
pub fn triangulate(points: &[Vec3], normal: Vec3) -> Vec<[usize; 3]> {
    let n = points.len();
    let mut out = Vec::with_capacity(n.saturating_sub(2));
    if n < 3 {
        return out;
    }
    let (u, v) = basis(normal);
    let p2: Vec<(f64, f64)> = points.iter().map(|p| (p.dot(u), p.dot(v))).collect();
    let cross = |a: (f64, f64), b: (f64, f64), c: (f64, f64)| {
        (b.0 - a.0) * (c.1 - a.1) - (b.1 - a.1) * (c.0 - a.0)
    };
    let scale = p2
        .iter()
        .map(|p| p.0.abs().max(p.1.abs()))
        .fold(0.0, f64::max)
        .max(f64::MIN_POSITIVE);
    let eps = 1e-14 * scale * scale;
    let mut idx: Vec<usize> = (0..n).collect();
    let mut guard = 0;
    while idx.len() > 3 && guard < 4 * n * n {
        guard += 1;
        let m = idx.len();
        let mut clipped = false;
        for k in 0..m {
            let (ia, ib, ic) = (idx[(k + m - 1) % m], idx[k], idx[(k + 1) % m]);
            let (a, b, c) = (p2[ia], p2[ib], p2[ic]);
            let turn = cross(a, b, c);
            if turn.abs() <= eps {
                // Collinear vertex: drop it, it adds no area.
                idx.remove(k);
                clipped = true;
                break;
            }
            if turn < 0.0 {
                continue; // reflex
            }
            let inside = idx.iter().any(|&j| {
                if j == ia || j == ib || j == ic {
                    return false;
                }
                let p = p2[j];
                cross(a, b, p) >= 0.0 && cross(b, c, p) >= 0.0 && cross(c, a, p) >= 0.0
            });
            if inside {
                continue;
            }
            out.push([ia, ib, ic]);
            idx.remove(k);
            clipped = true;
            break;
        }
        if !clipped {
            // Not a simple polygon: fan what is left.
            for k in 1..idx.len() - 1 {
                out.push([idx[0], idx[k], idx[k + 1]]);
            }
            return out;
        }
    }
    if idx.len() == 3 && cross(p2[idx[0]], p2[idx[1]], p2[idx[2]]).abs() > eps {
        out.push([idx[0], idx[1], idx[2]]);
    }
    out
}

/// An orthonormal pair (u, v) perpendicular to the unit vector `n`, with u × v = n.
pub fn basis(n: Vec3) -> (Vec3, Vec3) {
    // Duff et al. 2017, "Building an orthonormal basis, revisited".
    let sign = 1.0f64.copysign(n.z);
    let a = -1.0 / (sign + n.z);
    let b = n.x * n.y * a;
    let u = Vec3::new(1.0 + sign * n.x * n.x * a, sign * b, -sign * n.x);
    let v = Vec3::new(b, sign + n.y * n.y * a, -n.y);
    (u, v)
}

/// Clip a convex polygon to the half-space `dot(normal, p - origin) >= 0`
/// (Sutherland–Hodgman), writing into `out`.
pub fn clip_to_halfspace(points: &[Vec3], origin: Vec3, normal: Vec3, out: &mut Vec<Vec3>) {
    out.clear();
    let n = points.len();
    for i in 0..n {
        let a = points[i];
        let b = points[(i + 1) % n];
        let da = (a - origin).dot(normal);
        let db = (b - origin).dot(normal);
        if da >= 0.0 {
            out.push(a);
        }
        if (da >= 0.0) != (db >= 0.0) {
            let t = da / (da - db);
            out.push(a + (b - a) * t);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn basis_is_orthonormal_and_right_handed() {
        for n in [
            Vec3::X,
            Vec3::Y,
            Vec3::Z,
            -Vec3::Z,
            Vec3::new(1.0, 2.0, -3.0).normalize(),
        ] {
            let (u, v) = basis(n);
            assert!(u.dot(v).abs() < 1e-12 && u.dot(n).abs() < 1e-12);
            assert!((u.cross(v) - n).length() < 1e-12);
        }
    }

    #[test]
    fn ear_clipping_an_l_shape_keeps_its_area() {
        let p: Vec<Vec3> = [
            (0.0, 0.0),
            (2.0, 0.0),
            (2.0, 1.0),
            (1.0, 1.0),
            (1.0, 2.0),
            (0.0, 2.0),
        ]
        .iter()
        .map(|&(x, y)| Vec3::new(x, y, 0.0))
        .collect();
        let tris = triangulate(&p, Vec3::Z);
        assert_eq!(tris.len(), 4);
        let a: f64 = tris
            .iter()
            .map(|t| area(&[p[t[0]], p[t[1]], p[t[2]]]))
            .sum();
        assert!((a - 3.0).abs() < 1e-12);
        for t in &tris {
            assert!(newell(&[p[t[0]], p[t[1]], p[t[2]]]).z > 0.0);
        }
    }

    #[test]
    fn clipping_a_square_in_half() {
        let sq = [
            Vec3::new(0.0, 0.0, 0.0),
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::new(1.0, 1.0, 0.0),
            Vec3::new(0.0, 1.0, 0.0),
        ];
        let mut out = Vec::new();
        clip_to_halfspace(&sq, Vec3::new(0.5, 0.0, 0.0), Vec3::X, &mut out);
        assert!((area(&out) - 0.5).abs() < 1e-12);
    }
}
