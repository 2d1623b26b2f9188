//! One pair of faces: the unoccluded factor with error control, and sampled visibility.

use crate::accel::{Bvh, Ray};
use crate::formfactor::contour::{self, AreaFactor};
use crate::geometry::polygon::{area, centroid, newell};
use crate::geometry::quadrature::gauss_legendre;
use crate::math::{mix64, SplitMix64, Vec3, PI};

/// Highest order of the area rules (n × n points per face).
pub(crate) const MAX_ORDER: usize = 6;

/// A face as the pair evaluator sees it.
#[derive(Clone, Debug)]
pub(crate) struct Poly {
    pub pts: [Vec3; 4],
    pub len: usize,
    pub normal: Vec3,
    pub area: f64,
    pub centroid: Vec3,
    /// Largest distance of a vertex from the centroid, m.
    pub radius: f64,
    /// Largest |coordinate|, m (for relative epsilons).
    pub scale: f64,
}

impl Poly {
    pub fn new(points: &[Vec3]) -> Poly {
        let mut pts = [Vec3::ZERO; 4];
        pts[..points.len()].copy_from_slice(points);
        let c = centroid(points);
        Poly {
            pts,
            len: points.len(),
            normal: newell(points).normalize_or_zero(),
            area: area(points),
            centroid: c,
            radius: points.iter().map(|p| (*p - c).length()).fold(0.0, f64::max),
            scale: points
                .iter()
                .map(|p| p.abs().max_element())
                .fold(0.0, f64::max),
        }
    }
    pub fn points(&self) -> &[Vec3] {
        &self.pts[..self.len]
    }
    /// The point at parameters (u, v) in [0, 1]² and the Jacobian (m² per unit square):
    /// bilinear for a quadrilateral, collapsed (Duffy) for a triangle.
    #[inline]
    pub fn map(&self, u: f64, v: f64) -> (Vec3, f64) {
        let p = &self.pts;
        if self.len == 3 {
            let x = p[0] + (p[1] - p[0]) * u + (p[2] - p[1]) * (u * v);
            (x, u * 2.0 * self.area)
        } else {
            let x = p[0] * ((1.0 - u) * (1.0 - v))
                + p[1] * (u * (1.0 - v))
                + p[2] * (u * v)
                + p[3] * ((1.0 - u) * v);
            let du = (p[1] - p[0]) * (1.0 - v) + (p[2] - p[3]) * v;
            let dv = (p[3] - p[0]) * (1.0 - u) + (p[2] - p[1]) * u;
            (x, du.cross(dv).length())
        }
    }
}

/// Gauss rules of orders 1..=MAX_ORDER for every face, stored flat and by coordinate
/// (so that the kernel loops vectorise): order n of face f is entries `f n² .. (f+1) n²`
/// of `rules[n]`.
pub(crate) struct Rules {
    rules: Vec<Soa>,
}

#[derive(Default)]
struct Soa {
    x: Vec<f64>,
    y: Vec<f64>,
    z: Vec<f64>,
    w: Vec<f64>,
}

/// One face's rule of one order.
pub(crate) struct Rule<'a> {
    x: &'a [f64],
    y: &'a [f64],
    z: &'a [f64],
    w: &'a [f64],
}

impl Rules {
    pub fn new(polys: &[Poly]) -> Rules {
        let mut rules = vec![Soa::default()];
        for n in 1..=MAX_ORDER {
            let g = gauss_legendre(n);
            let mut r = Soa::default();
            for p in polys {
                for &(u, wu) in &g {
                    for &(v, wv) in &g {
                        let (x, j) = p.map(u, v);
                        r.x.push(x.x);
                        r.y.push(x.y);
                        r.z.push(x.z);
                        r.w.push(wu * wv * j);
                    }
                }
            }
            rules.push(r);
        }
        Rules { rules }
    }
    #[inline]
    pub fn rule(&self, face: usize, n: usize) -> Rule<'_> {
        let k = n * n;
        let r = &self.rules[n];
        let s = face * k..(face + 1) * k;
        Rule {
            x: &r.x[s.clone()],
            y: &r.y[s.clone()],
            z: &r.z[s.clone()],
            w: &r.w[s],
        }
    }
}

/// The most points a rule has.
const MAX_POINTS: usize = MAX_ORDER * MAX_ORDER;

/// `∫∫ cos θ_p cos θ_q / (π r²)` by the product of two area rules, m². Uses AVX2 and FMA
/// where the processor has them (the same sums in the same order, so the same result up
/// to the fused roundings).
#[inline]
pub(crate) fn product_rule(rp: Rule, np: Vec3, rq: Rule, nq: Vec3) -> f64 {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")
        {
            // SAFETY: the features were detected at run time.
            return unsafe { product_rule_avx2(rp, np, rq, nq) };
        }
    }
    product_rule_generic(rp, np, rq, nq)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn product_rule_avx2(rp: Rule, np: Vec3, rq: Rule, nq: Vec3) -> f64 {
    product_rule_generic(rp, np, rq, nq)
}

#[inline(always)]
fn product_rule_generic(rp: Rule, np: Vec3, rq: Rule, nq: Vec3) -> f64 {
    // q's points in lanes of 4 (padded with zero weights far away), with n_p · y and
    // n_q · y once per pair; four partial sums in a fixed order, so the loop vectorises
    // and the result does not depend on anything but the inputs.
    const L: usize = 4;
    const PADDED: usize = MAX_POINTS.div_ceil(L) * L;
    let m = rq.w.len();
    let chunks = m.div_ceil(L);
    let mut qx = [1e30; PADDED];
    let mut qy = [1e30; PADDED];
    let mut qz = [1e30; PADDED];
    let mut qw = [0.0; PADDED];
    qx[..m].copy_from_slice(rq.x);
    qy[..m].copy_from_slice(rq.y);
    qz[..m].copy_from_slice(rq.z);
    qw[..m].copy_from_slice(rq.w);
    let mut ay = [0.0; PADDED];
    let mut by = [0.0; PADDED];
    for j in 0..chunks * L {
        ay[j] = np.x * qx[j] + np.y * qy[j] + np.z * qz[j];
        by[j] = nq.x * qx[j] + nq.y * qy[j] + nq.z * qz[j];
    }
    let mut s = 0.0;
    for i in 0..rp.w.len() {
        let (x, y, z) = (rp.x[i], rp.y[i], rp.z[i]);
        let ax = np.x * x + np.y * y + np.z * z;
        let bx = nq.x * x + nq.y * y + nq.z * z;
        let mut acc = [0.0; L];
        for c in 0..chunks {
            for l in 0..L {
                let j = c * L + l;
                let dx = qx[j] - x;
                let dy = qy[j] - y;
                let dz = qz[j] - z;
                let r2 = dx * dx + dy * dy + dz * dz;
                acc[l] += qw[j] * ((ay[j] - ax) * (by[j] - bx)) / (r2 * r2);
            }
        }
        s += rp.w[i] * ((acc[0] + acc[1]) + (acc[2] + acc[3]));
    }
    -s / PI
}

/// Unoccluded pairs: the contour integral near, area quadrature of rising order far.
pub(crate) struct Unoccluded<'a> {
    pub polys: &'a [Poly],
    pub rules: &'a Rules,
    /// Relative accuracy asked of each entry.
    pub tolerance: f64,
}

/// Pairs whose `(R_p + R_q) / d` exceeds this always get the contour integral.
const CONTOUR_RATIO: f64 = 0.6;

/// Which side of a plane a polygon lies.
#[derive(PartialEq, Eq)]
enum Side {
    Front,
    Straddles,
    Away,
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
        _ => Side::Away,
    }
}

impl Unoccluded<'_> {
    /// `A_i F_ij` (m²) with its estimated error, and how it was computed.
    pub fn pair(&self, i: usize, j: usize) -> (AreaFactor, PairKind) {
        let (p, q) = (&self.polys[i], &self.polys[j]);
        let eps = 1e-12 * p.scale.max(q.scale).max(f64::MIN_POSITIVE);
        let sq = side(q.points(), p.centroid, p.normal, eps);
        let sp = side(p.points(), q.centroid, q.normal, eps);
        if sq == Side::Away || sp == Side::Away {
            return (
                AreaFactor {
                    value: 0.0,
                    error: 0.0,
                },
                PairKind::Zero,
            );
        }
        let d = (q.centroid - p.centroid).length();
        let ratio = (p.radius + q.radius) / d;
        if sq == Side::Straddles || sp == Side::Straddles || !(ratio < CONTOUR_RATIO) {
            return (
                contour::polygon_to_polygon(p.points(), q.points(), 1e-3 * self.tolerance),
                PairKind::Contour,
            );
        }
        let mut n = start_order(ratio);
        let mut prev = product_rule(
            self.rules.rule(i, n - 1),
            p.normal,
            self.rules.rule(j, n - 1),
            q.normal,
        );
        loop {
            let cur = product_rule(
                self.rules.rule(i, n),
                p.normal,
                self.rules.rule(j, n),
                q.normal,
            );
            let diff = (cur - prev).abs();
            if diff <= self.tolerance * cur.abs() {
                // The change between orders, but never less than what was asked for.
                return (
                    AreaFactor {
                        value: cur.max(0.0),
                        error: diff.max(self.tolerance * cur.abs()),
                    },
                    PairKind::Area(n as u8),
                );
            }
            if n == MAX_ORDER {
                return (
                    contour::polygon_to_polygon(p.points(), q.points(), 1e-3 * self.tolerance),
                    PairKind::Contour,
                );
            }
            prev = cur;
            n += 1;
        }
    }
}

/// The first order tried for a pair of size-to-distance ratio `(R_p + R_q) / d`.
fn start_order(ratio: f64) -> usize {
    match ratio {
        r if r < 0.08 => 2,
        r if r < 0.2 => 3,
        r if r < 0.35 => 4,
        r if r < 0.5 => 5,
        _ => 6,
    }
}

/// How an entry was computed (for the statistics).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum PairKind {
    /// Facing away or coplanar: exactly 0.
    Zero,
    /// Contour integral.
    Contour,
    /// Area quadrature of this order.
    Area(u8),
}

/// Sampled visibility between two faces.
pub(crate) struct Visibility<'a> {
    pub bvh: &'a Bvh,
    pub tri_face: &'a [u32],
    pub polys: &'a [Poly],
    pub options: super::VisibilityOptions,
    pub seed: u64,
}

impl Visibility<'_> {
    /// The visible fraction V (kernel-weighted, 0..1) of the pair and its standard error,
    /// and the number of rays cast.
    pub fn fraction(&self, i: usize, j: usize) -> (f64, f64, usize) {
        let (p, q) = (&self.polys[i], &self.polys[j]);
        let skip = |t: u32| {
            let f = self.tri_face[t as usize] as usize;
            f == i || f == j
        };
        // Nothing in the box around both faces: nothing can block (exactly visible). The
        // box is shrunk by a hair so that neighbours in the faces' planes do not count.
        let mut b = crate::math::Aabb::EMPTY;
        for &v in p.points().iter().chain(q.points()) {
            b.grow(v);
        }
        let hair = 1e-9 * b.diagonal();
        b.min += Vec3::splat(hair);
        b.max -= Vec3::splat(hair);
        if !self.bvh.any_overlapping(b, skip) {
            return (1.0, 0.0, 0);
        }
        let o = &self.options;
        let m = o.strata;
        let per_batch = m * m;
        let mut rng = SplitMix64(mix64(self.seed ^ mix64(((i as u64) << 32) | j as u64)));
        let (mut sum_wv, mut sum_w) = (0.0, 0.0);
        let mut batches: Vec<(f64, f64)> = Vec::new();
        let mut perm: Vec<usize> = (0..per_batch).collect();
        let mut rays = 0;
        loop {
            // A batch: m × m strata on each face, paired by a random permutation.
            for k in (1..per_batch).rev() {
                perm.swap(k, rng.below(k + 1));
            }
            let (mut bw, mut bwv) = (0.0, 0.0);
            for a in 0..per_batch {
                let b = perm[a];
                let u = ((a / m) as f64 + rng.next_f64()) / m as f64;
                let v = ((a % m) as f64 + rng.next_f64()) / m as f64;
                let s = ((b / m) as f64 + rng.next_f64()) / m as f64;
                let t = ((b % m) as f64 + rng.next_f64()) / m as f64;
                let (x, jx) = p.map(u, v);
                let (y, jy) = q.map(s, t);
                let r = y - x;
                let r2 = r.length_squared();
                let cp = p.normal.dot(r);
                let cq = -q.normal.dot(r);
                if !(cp > 0.0 && cq > 0.0 && r2 > 0.0) {
                    continue;
                }
                let w = jx * jy * cp * cq / (r2 * r2);
                let ray = Ray::new(x, r);
                rays += 1;
                bw += w;
                if !self.bvh.occluded(&ray, 1e-9, 1.0 - 1e-9, skip) {
                    bwv += w;
                }
            }
            batches.push((bw, bwv));
            sum_w += bw;
            sum_wv += bwv;
            let done = batches.len() * per_batch;
            if batches.len() >= o.min_batches.max(2) {
                let (frac, err) = batch_error(&batches, sum_w, sum_wv);
                if err <= o.target_error || done >= o.max_samples {
                    return (frac, err, rays);
                }
            }
        }
    }
}

/// The ratio estimate Σ w v / Σ w over all batches, and its standard error from the
/// spread of the batch ratios (batch means capture the stratification's gain).
fn batch_error(batches: &[(f64, f64)], sum_w: f64, sum_wv: f64) -> (f64, f64) {
    if !(sum_w > 0.0) {
        return (1.0, 0.0);
    }
    let frac = (sum_wv / sum_w).clamp(0.0, 1.0);
    let b = batches.len() as f64;
    let mean_w = sum_w / b;
    // Linearised variance of a ratio estimator: Var(Σ (wv − V w)) / (Σ w)².
    let var: f64 = batches
        .iter()
        .map(|&(w, wv)| {
            let d = (wv - frac * w) / mean_w;
            d * d
        })
        .sum::<f64>()
        / (b - 1.0);
    (frac, (var / b).sqrt())
}
