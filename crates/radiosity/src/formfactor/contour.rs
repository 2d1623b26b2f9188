//! Exact unoccluded polygon-to-polygon form factors by the contour (Stokes) integral.
//!
//! For planar polygons P and Q whose points all see each other (each lies in front of the
//! other's plane), Stokes' theorem turns the double area integral of the kernel
//! `cos θ_p cos θ_q / (π r²)` into a double line integral over the two boundaries
//! (Sparrow 1963; Schröder & Hanrahan 1993 give the closed form):
//!
//! `A_P F_PQ = (1 / 2π) Σ_a Σ_b (ê_a · ê_b) ∫_a ∫_b ln r ds dt`   (m²)
//!
//! over the edges a of P and b of Q, both wound counter-clockwise about their own normals.
//! The inner integral along b is done in closed form; the outer one along a by adaptive
//! Gauss–Legendre quadrature, split where the integrand is not smooth (the points of a
//! nearest to b's ends and to b's line). Collinear edge pairs — a shared edge, or edges
//! on one line — have a closed form for the whole double integral, so no geometry is
//! moved by an epsilon. Terms that are constant along an edge cancel around a closed
//! contour (`Σ_b ê_b L_b = 0`); they are dropped, and `ln r` is taken relative to the
//! distance between the centroids, which keeps the sum small for distant pairs.
//!
//! Pairs that are not fully in front of each other are clipped first (each polygon to the
//! front half-space of the other's plane); coplanar pairs give 0.

use crate::geometry::polygon::{area, centroid, clip_to_halfspace, newell};
use crate::math::{Vec3, PI};

/// A form factor with its estimated quadrature error.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AreaFactor {
    /// `A_P F_PQ = A_Q F_QP`, m².
    pub value: f64,
    /// Estimated absolute error of `value`, m².
    pub error: f64,
}

/// Gauss–Legendre nodes and weights on [0, 1], order 8.
const GL8: [(f64, f64); 8] = gl8();

const fn gl8() -> [(f64, f64); 8] {
    // Nodes ±x_k and weights w_k on [−1, 1] (Abramowitz & Stegun 25.4), mapped to [0, 1].
    const X: [f64; 4] = [
        0.183_434_642_495_649_8,
        0.525_532_409_916_329,
        0.796_666_477_413_626_7,
        0.960_289_856_497_536_3,
    ];
    const W: [f64; 4] = [
        0.362_683_783_378_362,
        0.313_706_645_877_887_3,
        0.222_381_034_453_374_5,
        0.101_228_536_290_376_3,
    ];
    let mut out = [(0.0, 0.0); 8];
    let mut k = 0;
    while k < 4 {
        out[2 * k] = (0.5 - 0.5 * X[k], 0.5 * W[k]);
        out[2 * k + 1] = (0.5 + 0.5 * X[k], 0.5 * W[k]);
        k += 1;
    }
    out
}

/// `A_P F_PQ` (m²) between two planar convex polygons, unoccluded, by the contour integral.
/// Vertices counter-clockwise seen from the front. `tolerance` is the relative accuracy
/// asked of the quadrature (typical 1e-12); the result's `error` is its own estimate.
///
/// Handles shared edges and vertices, coplanar pairs (0) and polygons partly behind each
/// other (clipped to the front half-spaces first).
pub fn polygon_to_polygon(p: &[Vec3], q: &[Vec3], tolerance: f64) -> AreaFactor {
    let zero = AreaFactor {
        value: 0.0,
        error: 0.0,
    };
    if p.len() < 3 || q.len() < 3 {
        return zero;
    }
    let np = newell(p).normalize_or_zero();
    let nq = newell(q).normalize_or_zero();
    if np == Vec3::ZERO || nq == Vec3::ZERO {
        return zero;
    }
    let scale = p
        .iter()
        .chain(q.iter())
        .map(|v| v.abs().max_element())
        .fold(0.0, f64::max)
        .max(f64::MIN_POSITIVE);
    let cp = centroid(p);
    let cq = centroid(q);
    // Signed distances of each polygon from the other's plane, with the points on the
    // plane (within rounding) snapped onto it so that a shared edge is not clipped away.
    let eps = 1e-12 * scale;
    let mut pc = Vec::with_capacity(8);
    let mut qc = Vec::with_capacity(8);
    let q_front = side(q, cp, np, eps);
    let p_front = side(p, cq, nq, eps);
    match (q_front, p_front) {
        (Side::Behind, _) | (_, Side::Behind) | (Side::On, _) | (_, Side::On) => return zero,
        _ => {}
    }
    let qq: &[Vec3] = if q_front == Side::Front {
        q
    } else {
        clip_to_halfspace(q, cp, np, &mut qc);
        &qc
    };
    let pp: &[Vec3] = if p_front == Side::Front {
        p
    } else {
        clip_to_halfspace(p, cq, nq, &mut pc);
        &pc
    };
    if pp.len() < 3 || qq.len() < 3 || area(pp) <= 0.0 || area(qq) <= 0.0 {
        return zero;
    }
    let rc = (centroid(pp) - centroid(qq)).length().max(1e-300);
    let ea = edges(pp);
    let eb = edges(qq);
    // The quadrature's absolute tolerance per edge pair, relative to the size of a term.
    let mut sum = 0.0;
    let mut err = 0.0;
    let mut magnitude = 0.0;
    for a in &ea {
        for b in &eb {
            let dot = a.dir.dot(b.dir);
            if dot == 0.0 {
                continue;
            }
            let (v, e) = edge_pair(a, b, rc, tolerance);
            sum += dot * v;
            err += dot.abs() * e;
            magnitude += (dot * v).abs();
        }
    }
    // Rounding can leave a tiny negative value for pairs that barely see each other.
    let value = (sum / (2.0 * PI)).max(0.0);
    let bound = area(pp).min(area(qq));
    AreaFactor {
        value: value.min(bound),
        // The quadrature's estimate plus the rounding of the sum of the terms.
        error: (err + 16.0 * f64::EPSILON * magnitude) / (2.0 * PI),
    }
}

#[derive(Clone, Copy, PartialEq, Eq, Debug)]
enum Side {
    /// Every vertex on or in front of the plane, at least one strictly in front.
    Front,
    /// Some vertices in front, some behind.
    Straddles,
    /// Nothing in front.
    Behind,
    /// Every vertex in the plane (coplanar).
    On,
}

fn side(points: &[Vec3], origin: Vec3, normal: Vec3, eps: f64) -> Side {
    let (mut front, mut behind) = (false, false);
    for &v in points {
        let d = (v - origin).dot(normal);
        if d > eps {
            front = true;
        } else if d < -eps {
            behind = true;
        }
    }
    match (front, behind) {
        (true, false) => Side::Front,
        (true, true) => Side::Straddles,
        (false, true) => Side::Behind,
        (false, false) => Side::On,
    }
}

struct Edge {
    start: Vec3,
    end: Vec3,
    dir: Vec3,
    len: f64,
}

fn edges(poly: &[Vec3]) -> Vec<Edge> {
    let n = poly.len();
    (0..n)
        .filter_map(|k| {
            let start = poly[k];
            let end = poly[(k + 1) % n];
            let d = end - start;
            let len = d.length();
            (len > 0.0).then(|| Edge {
                start,
                end,
                dir: d / len,
                len,
            })
        })
        .collect()
}

/// `∫_a ∫_b ln(r / rc) ds dt`, less the terms that cancel around a closed contour
/// (`−L_a L_b`), and its estimated error.
fn edge_pair(a: &Edge, b: &Edge, rc: f64, tolerance: f64) -> (f64, f64) {
    // Collinear: both ends of a on b's line.
    let off0 = (a.start - b.start).cross(b.dir).length();
    let off1 = (a.end - b.start).cross(b.dir).length();
    let tiny = 1e-13 * (a.len + b.len);
    if off0 <= tiny && off1 <= tiny {
        return (collinear(a, b, rc), 0.0);
    }
    // Split the outer edge where the integrand is not smooth: nearest to b's ends and to
    // b's line.
    let mut cuts = [0.0; 5];
    let mut nc = 0;
    let mut push = |t: f64| {
        if t > 1e-12 && t < 1.0 - 1e-12 {
            cuts[nc] = t;
            nc += 1;
        }
    };
    for end in [b.start, b.end] {
        push((end - a.start).dot(a.dir) / a.len);
    }
    // Closest approach of the two lines.
    let w = a.start - b.start;
    let c = a.dir.dot(b.dir);
    let den = 1.0 - c * c;
    if den > 1e-14 {
        let s = (c * w.dot(b.dir) - w.dot(a.dir)) / den;
        push(s / a.len);
    }
    let cuts = &mut cuts[..nc];
    cuts.sort_by(|x, y| x.total_cmp(y));
    let f = |t: f64| inner(a.start + a.dir * (t * a.len), b, rc);
    let scale = a.len * b.len * (1.0 + ((a.len + b.len) / rc).ln().abs());
    let tol = tolerance * scale;
    let mut total = 0.0;
    let mut err = 0.0;
    let mut lo = 0.0;
    for &hi in cuts.iter().chain(std::iter::once(&1.0)) {
        if hi > lo {
            let whole = gl(&f, lo, hi);
            let (v, e) = adaptive(&f, lo, hi, whole, tol * (hi - lo));
            total += v;
            err += e;
        }
        lo = hi;
    }
    (total * a.len, err * a.len)
}

fn gl(f: &impl Fn(f64) -> f64, lo: f64, hi: f64) -> f64 {
    let h = hi - lo;
    GL8.iter().map(|&(x, w)| w * f(lo + h * x)).sum::<f64>() * h
}

/// Adaptive bisection with 8-point Gauss–Legendre: an interval is accepted when its two
/// halves agree with it within its share of `tol` (or within rounding); at most
/// `MAX_SPLITS` intervals are split per call, so an unreachable tolerance costs bounded
/// time (and shows in the error estimate).
fn adaptive(f: &impl Fn(f64) -> f64, lo: f64, hi: f64, whole: f64, tol: f64) -> (f64, f64) {
    const MAX_SPLITS: usize = 2000;
    let width = hi - lo;
    let mut stack = vec![(lo, hi, whole)];
    let (mut total, mut err) = (0.0, 0.0);
    let mut splits = 0;
    while let Some((a, b, w)) = stack.pop() {
        let mid = 0.5 * (a + b);
        let left = gl(f, a, mid);
        let right = gl(f, mid, b);
        let diff = (left + right - w).abs();
        // Rounding sets a floor below which halving cannot help.
        let floor = 64.0 * f64::EPSILON * (left.abs() + right.abs());
        if diff <= (tol * (b - a) / width).max(floor) || splits >= MAX_SPLITS {
            total += left + right;
            err += diff;
        } else {
            splits += 1;
            stack.push((a, mid, left));
            stack.push((mid, b, right));
        }
    }
    (total, err)
}

/// `∫_b ln(r / rc) dt + L_b` for the point x: with u measured along b from the foot of
/// the perpendicular, `[u ln(r / rc) + h atan(u / h)]` between the ends.
#[inline]
fn inner(x: Vec3, b: &Edge, rc: f64) -> f64 {
    let d0 = x - b.start;
    let tau = d0.dot(b.dir);
    let h = d0.cross(b.dir).length();
    let u0 = -tau;
    let u1 = b.len - tau;
    let r0 = d0.length();
    let r1 = (x - b.end).length();
    let mut v = 0.0;
    if r1 > 0.0 {
        v += u1 * (r1 / rc).ln();
    }
    if r0 > 0.0 {
        v -= u0 * (r0 / rc).ln();
    }
    if h > 0.0 {
        // The angle b subtends at x, in [0, π].
        v += h * (h * b.len).atan2(h * h + u0 * u1);
    }
    v
}

/// Closed form for collinear edges: with x and y the positions along the common line,
/// `∫∫ ln|x − y| dx dy = −[Φ(x − y)]` over the rectangle's corners, `Φ(z) = z² ln|z|/2 −
/// 3z²/4` (Φ'' = ln|z|).
fn collinear(a: &Edge, b: &Edge, rc: f64) -> f64 {
    let phi = |z: f64| {
        if z == 0.0 {
            0.0
        } else {
            0.5 * z * z * z.abs().ln() - 0.75 * z * z
        }
    };
    let s0 = (a.start - b.start).dot(b.dir);
    let s1 = (a.end - b.start).dot(b.dir);
    let (lo, hi) = if s0 <= s1 { (s0, s1) } else { (s1, s0) };
    let l = b.len;
    let exact = -(phi(hi - l) - phi(hi) - phi(lo - l) + phi(lo));
    let la = hi - lo;
    exact + la * l - la * l * rc.ln()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::formfactor::analytic::{parallel_rectangles, perpendicular_rectangles};

    fn rect(o: Vec3, u: Vec3, v: Vec3) -> Vec<Vec3> {
        vec![o, o + u, o + u + v, o + v]
    }

    fn ff(p: &[Vec3], q: &[Vec3]) -> f64 {
        polygon_to_polygon(p, q, 1e-13).value / area(p)
    }

    #[test]
    fn howell_c11_parallel_rectangles() {
        for (a, b, c, want) in [
            (1.0, 1.0, 1.0, 0.1998248957),
            (2.0, 1.0, 1.0, 0.285875),
            (1.0, 1.0, 0.1, 0.826995),
        ] {
            // Bottom faces up (+z), top faces down.
            let p = rect(Vec3::ZERO, Vec3::new(a, 0.0, 0.0), Vec3::new(0.0, b, 0.0));
            let q = rect(
                Vec3::new(0.0, 0.0, c),
                Vec3::new(0.0, b, 0.0),
                Vec3::new(a, 0.0, 0.0),
            );
            let f = ff(&p, &q);
            assert!(
                (f - parallel_rectangles(a, b, c)).abs() < 1e-12,
                "{a} {b} {c}: {f}"
            );
            assert!((f - want).abs() < 1e-6, "{f} vs {want}");
            // Reciprocity is built in: the same value both ways.
            assert!((polygon_to_polygon(&q, &p, 1e-13).value - f * a * b).abs() < 1e-13);
        }
    }

    #[test]
    fn howell_c14_perpendicular_rectangles_with_a_common_edge() {
        for (l, w, h, want) in [(1.0, 1.0, 1.0, 0.2000437761), (1.0, 1.0, 2.0, 0.232853)] {
            // Floor l × w in the xy plane facing +z; wall l × h in the xz plane facing +y.
            let floor = rect(Vec3::ZERO, Vec3::new(l, 0.0, 0.0), Vec3::new(0.0, w, 0.0));
            let wall = rect(Vec3::ZERO, Vec3::new(0.0, 0.0, h), Vec3::new(l, 0.0, 0.0));
            let f = ff(&floor, &wall);
            assert!((f - perpendicular_rectangles(l, w, h)).abs() < 1e-12, "{f}");
            assert!((f - want).abs() < 1e-6, "{f} vs {want}");
        }
        // The other way: 1×2 wall to the 1×1 floor.
        let floor = rect(Vec3::ZERO, Vec3::X, Vec3::Y);
        let wall = rect(Vec3::ZERO, Vec3::new(0.0, 0.0, 2.0), Vec3::X);
        assert!((ff(&wall, &floor) - 0.116426).abs() < 1e-6);
    }

    #[test]
    fn unit_cube_closes_to_1e_minus_12() {
        let opp = ff(
            &rect(Vec3::ZERO, Vec3::X, Vec3::Y),
            &rect(Vec3::Z, Vec3::Y, Vec3::X),
        );
        let adj = ff(
            &rect(Vec3::ZERO, Vec3::X, Vec3::Y),
            &rect(Vec3::ZERO, Vec3::Z, Vec3::X),
        );
        assert!(
            (opp + 4.0 * adj - 1.0).abs() < 1e-12,
            "{}",
            opp + 4.0 * adj - 1.0
        );
    }

    #[test]
    fn coplanar_and_back_to_back_pairs_are_zero() {
        let a = rect(Vec3::ZERO, Vec3::X, Vec3::Y);
        let b = rect(Vec3::X, Vec3::X, Vec3::Y);
        assert_eq!(ff(&a, &b), 0.0);
        let below = rect(Vec3::new(0.0, 0.0, -1.0), Vec3::Y, Vec3::X);
        assert_eq!(ff(&a, &below), 0.0);
    }

    #[test]
    fn a_polygon_partly_behind_is_clipped() {
        // A wall that reaches below the floor plane: only its part above counts, which is
        // Howell C-14 with h = 1.
        let floor = rect(Vec3::ZERO, Vec3::X, Vec3::Y);
        let wall = rect(Vec3::new(0.0, 0.0, -1.0), Vec3::new(0.0, 0.0, 2.0), Vec3::X);
        let f = ff(&floor, &wall);
        assert!(
            (f - perpendicular_rectangles(1.0, 1.0, 1.0)).abs() < 1e-12,
            "{f}"
        );
    }

    #[test]
    fn triangles_sharing_a_vertex_at_an_angle_agree_with_fine_quadrature() {
        // Two triangles sharing only the vertex at the origin; q's plane
        // 0.5x + 0.5y − 0.707z = 0 leans over p (z = 0) and each is in front of the other.
        let p = vec![
            Vec3::ZERO,
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::new(0.3, 0.8, 0.0),
        ];
        let z = |x: f64, y: f64| (x + y) / 2f64.sqrt();
        let q = vec![
            Vec3::ZERO,
            Vec3::new(-0.3, 0.9, z(-0.3, 0.9)),
            Vec3::new(0.6, 0.4, z(0.6, 0.4)),
        ];
        let np = newell(&p).normalize();
        let nq = newell(&q).normalize();
        // Wind q so that p is in front of it (else the pair does not see each other).
        let mut q_front = q.clone();
        if (p[1] - q[0]).dot(nq) < 0.0 {
            q_front.reverse();
        }
        let exact = polygon_to_polygon(&p, &q_front, 1e-13).value;
        let mut sum = 0.0;
        let m = 200;
        let g = crate::geometry::quadrature::gauss_legendre(12);
        // Duffy map over p with a composite rule in u (graded towards the shared vertex).
        for k in 0..m {
            let (u0, u1) = (
                (k as f64 / m as f64).powi(3),
                ((k + 1) as f64 / m as f64).powi(3),
            );
            for &(xu, wu) in &g {
                let u = u0 + (u1 - u0) * xu;
                for &(xv, wv) in &g {
                    let x = p[0] + (p[1] - p[0]) * u + (p[2] - p[1]) * (u * xv);
                    let jac = u * 2.0 * area(&p);
                    let f = crate::formfactor::analytic::point_to_polygon(x, np, &q_front);
                    sum += wu * (u1 - u0) * wv * jac * f;
                }
            }
        }
        assert!(
            (exact - sum).abs() < 1e-9 * sum.max(1e-3),
            "{exact} vs {sum}"
        );
    }

    /// A regular m-gon of the disk's area (radius r) in the plane z = h, wound about ±z.
    fn disk(m: usize, r: f64, h: f64, up: bool) -> Vec<Vec3> {
        let t = 2.0 * PI / m as f64;
        let rho = r * (2.0 * PI / (m as f64 * t.sin())).sqrt();
        let mut v: Vec<Vec3> = (0..m)
            .map(|k| {
                let a = k as f64 * t;
                Vec3::new(rho * a.cos(), rho * a.sin(), h)
            })
            .collect();
        if !up {
            v.reverse();
        }
        v
    }

    #[test]
    fn howell_c41_coaxial_disks_as_fine_polygons() {
        // r1 = r2 = 1 at h = 3: F = (11 − √117) / 2. Equal-area regular m-gons converge to
        // it as 1/m⁴ (measured errors −7.3e-9, −4.6e-10, −2.9e-11 at m = 64, 128, 256), so
        // the tolerance is the polygons' own error at m = 128: 1e-9.
        let want = (11.0 - 117f64.sqrt()) / 2.0;
        let f = |m| ff(&disk(m, 1.0, 0.0, true), &disk(m, 1.0, 3.0, false));
        let (f64_, f128) = (f(64), f(128));
        assert!((f128 - want).abs() < 1e-9, "{f128} vs {want}");
        // And the error falls as the polygons approach the disks (it is theirs, not ours).
        assert!((f64_ - want).abs() > 8.0 * (f128 - want).abs());
    }

    #[test]
    fn howell_b3_differential_element_to_a_rectangle_through_its_corner() {
        // A tiny square centred on the corner point (so first-order variation cancels) below a
        // 1 × 1 rectangle at height 1: F → 0.1385316060 as the square shrinks (measured
        // −9.1e-9 at a side of 1e-3).
        let e = 1e-3;
        let tiny = rect(
            Vec3::new(-e / 2.0, -e / 2.0, 0.0),
            Vec3::new(e, 0.0, 0.0),
            Vec3::new(0.0, e, 0.0),
        );
        let top = rect(Vec3::Z, Vec3::Y, Vec3::X);
        let f = ff(&tiny, &top);
        assert!((f - 0.1385316060).abs() < 1e-6, "{f}");
    }
}
