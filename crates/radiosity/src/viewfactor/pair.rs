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

/// The n × n rule of one polygon on the stack (for polygons not in a [`Rules`] list).
struct LocalRule {
    x: [f64; MAX_POINTS],
    y: [f64; MAX_POINTS],
    z: [f64; MAX_POINTS],
    w: [f64; MAX_POINTS],
    len: usize,
}

impl LocalRule {
    fn of(p: &Poly, n: usize) -> LocalRule {
        static TABLE: std::sync::OnceLock<Vec<Vec<(f64, f64)>>> = std::sync::OnceLock::new();
        let table = TABLE.get_or_init(|| (0..=MAX_ORDER).map(gauss_legendre).collect());
        let mut r = LocalRule {
            x: [0.0; MAX_POINTS],
            y: [0.0; MAX_POINTS],
            z: [0.0; MAX_POINTS],
            w: [0.0; MAX_POINTS],
            len: n * n,
        };
        let mut k = 0;
        for &(u, wu) in &table[n] {
            for &(v, wv) in &table[n] {
                let (x, j) = p.map(u, v);
                r.x[k] = x.x;
                r.y[k] = x.y;
                r.z[k] = x.z;
                r.w[k] = wu * wv * j;
                k += 1;
            }
        }
        r
    }
    fn rule(&self) -> Rule<'_> {
        Rule {
            x: &self.x[..self.len],
            y: &self.y[..self.len],
            z: &self.z[..self.len],
            w: &self.w[..self.len],
        }
    }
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
            let mut r = Soa::default();
            for p in polys {
                let l = LocalRule::of(p, n);
                r.x.extend_from_slice(&l.x[..l.len]);
                r.y.extend_from_slice(&l.y[..l.len]);
                r.z.extend_from_slice(&l.z[..l.len]);
                r.w.extend_from_slice(&l.w[..l.len]);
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
    // The generic loop written out in 4-lane registers: q's points padded to a multiple
    // of 4 (zero weight, far away), `n_p · y` and `n_q · y` once per pair, partial sums
    // per lane weighted by p's weights and reduced once as (l0 + l1) + (l2 + l3), like
    // the generic code.
    use std::arch::x86_64::*;
    const L: usize = 4;
    const PADDED: usize = MAX_POINTS.div_ceil(L) * L;
    #[repr(C, align(32))]
    struct Lanes([f64; PADDED]);
    let m = rq.w.len();
    let chunks = m.div_ceil(L);
    let mut qx = Lanes([0.0; PADDED]);
    let mut qy = Lanes([0.0; PADDED]);
    let mut qz = Lanes([0.0; PADDED]);
    let mut qw = Lanes([0.0; PADDED]);
    let mut ay = Lanes([0.0; PADDED]);
    let mut by = Lanes([0.0; PADDED]);
    for j in 0..chunks * L {
        let (x, y, z, w) = if j < m {
            (rq.x[j], rq.y[j], rq.z[j], rq.w[j])
        } else {
            (1e30, 1e30, 1e30, 0.0)
        };
        qx.0[j] = x;
        qy.0[j] = y;
        qz.0[j] = z;
        qw.0[j] = w;
        ay.0[j] = np.x * x + np.y * y + np.z * z;
        by.0[j] = nq.x * x + nq.y * y + nq.z * z;
    }
    let mut total = _mm256_setzero_pd();
    for i in 0..rp.w.len() {
        let (x, y, z) = (rp.x[i], rp.y[i], rp.z[i]);
        let ax = _mm256_set1_pd(np.x * x + np.y * y + np.z * z);
        let bx = _mm256_set1_pd(nq.x * x + nq.y * y + nq.z * z);
        let (vx, vy, vz) = (_mm256_set1_pd(x), _mm256_set1_pd(y), _mm256_set1_pd(z));
        let mut acc = _mm256_setzero_pd();
        for c in 0..chunks {
            let o = c * L;
            // SAFETY: o + 4 <= chunks * 4 <= PADDED, and the arrays are 32-byte aligned.
            let dx = _mm256_sub_pd(_mm256_load_pd(qx.0.as_ptr().add(o)), vx);
            let dy = _mm256_sub_pd(_mm256_load_pd(qy.0.as_ptr().add(o)), vy);
            let dz = _mm256_sub_pd(_mm256_load_pd(qz.0.as_ptr().add(o)), vz);
            let r2 = _mm256_fmadd_pd(dz, dz, _mm256_fmadd_pd(dy, dy, _mm256_mul_pd(dx, dx)));
            let a = _mm256_sub_pd(_mm256_load_pd(ay.0.as_ptr().add(o)), ax);
            let b = _mm256_sub_pd(_mm256_load_pd(by.0.as_ptr().add(o)), bx);
            let num = _mm256_mul_pd(_mm256_load_pd(qw.0.as_ptr().add(o)), _mm256_mul_pd(a, b));
            acc = _mm256_add_pd(acc, _mm256_div_pd(num, _mm256_mul_pd(r2, r2)));
        }
        total = _mm256_fmadd_pd(_mm256_set1_pd(rp.w[i]), acc, total);
    }
    let mut lanes = [0.0; L];
    _mm256_storeu_pd(lanes.as_mut_ptr(), total);
    -((lanes[0] + lanes[1]) + (lanes[2] + lanes[3])) / PI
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
    let mut total = [0.0; L];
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
        for l in 0..L {
            total[l] += rp.w[i] * acc[l];
        }
    }
    -((total[0] + total[1]) + (total[2] + total[3])) / PI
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
        evaluate(p, q, self.tolerance, 1e-3 * self.tolerance, |n| {
            product_rule(
                self.rules.rule(i, n),
                p.normal,
                self.rules.rule(j, n),
                q.normal,
            )
        })
    }
}

/// `A_p F_pq` (m²) between two polygons with its estimated error, the area rules made on
/// the fly (for polygons that are not faces of a prepared list), with the contour
/// integral's own relative tolerance for close pairs.
pub(crate) fn unoccluded_with(
    p: &Poly,
    q: &Poly,
    tolerance: f64,
    contour_tolerance: f64,
) -> (AreaFactor, PairKind) {
    evaluate(p, q, tolerance, contour_tolerance, |n| {
        let (rp, rq) = (LocalRule::of(p, n), LocalRule::of(q, n));
        product_rule(rp.rule(), p.normal, rq.rule(), q.normal)
    })
}

/// `A_p F_pq` (m²) by the n × n-point product rule alone, no error control: a cheap
/// value for pairs whose accuracy matters little (never below 0). Both polygons must be
/// wholly in front of each other's plane.
pub(crate) fn area_rule(p: &Poly, q: &Poly, n: usize) -> f64 {
    let n = n.clamp(1, MAX_ORDER);
    let (rp, rq) = (LocalRule::of(p, n), LocalRule::of(q, n));
    product_rule(rp.rule(), p.normal, rq.rule(), q.normal).max(0.0)
}

/// The error-controlled evaluation of one pair; `product(n)` is the n × n-point product
/// rule's value.
fn evaluate(
    p: &Poly,
    q: &Poly,
    tolerance: f64,
    contour_tolerance: f64,
    product: impl Fn(usize) -> f64,
) -> (AreaFactor, PairKind) {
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
    let contour = || {
        (
            contour::polygon_to_polygon(p.points(), q.points(), contour_tolerance),
            PairKind::Contour,
        )
    };
    if sq == Side::Straddles || sp == Side::Straddles || !(ratio < CONTOUR_RATIO) {
        return contour();
    }
    let mut n = start_order(ratio);
    let mut prev = product(n - 1);
    loop {
        let cur = product(n);
        let diff = (cur - prev).abs();
        if diff <= tolerance * cur.abs() {
            // The change between orders, but never less than what was asked for.
            return (
                AreaFactor {
                    value: cur.max(0.0),
                    error: diff.max(tolerance * cur.abs()),
                },
                PairKind::Area(n as u8),
            );
        }
        if n == MAX_ORDER {
            return contour();
        }
        prev = cur;
        n += 1;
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
        let key = mix64(((i as u64) << 32) | j as u64);
        self.between(&self.polys[i], i, &self.polys[j], j, key)
    }

    /// [`Visibility::fraction`] between two polygons lying on faces `i` and `j` (whose
    /// triangles cannot block), seeded by `key`.
    pub fn between(&self, p: &Poly, i: usize, q: &Poly, j: usize, key: u64) -> (f64, f64, usize) {
        let skip = |t: u32| {
            let f = self.tri_face[t as usize] as usize;
            f == i || f == j
        };
        // Nothing in the box around both faces that could meet a ray between them:
        // nothing can block (exactly visible). The box is shrunk by a hair so that
        // neighbours in the faces' planes do not count.
        let mut b = crate::math::Aabb::EMPTY;
        for &v in p.points().iter().chain(q.points()) {
            b.grow(v);
        }
        let hair = 1e-9 * b.diagonal();
        b.min += Vec3::splat(hair);
        b.max -= Vec3::splat(hair);
        // Past SEPARATION_BUDGET candidates the rays decide: in a large scene a box full
        // of separated triangles costs more to scan than the rays it might save.
        let examined = std::cell::Cell::new(0usize);
        let may_block = |t: u32, tri: [Vec3; 3]| {
            if skip(t) {
                return false;
            }
            examined.set(examined.get() + 1);
            examined.get() > SEPARATION_BUDGET || !separated(&tri, p, q, hair)
        };
        if !self.bvh.any_overlapping_where(b, may_block) {
            return (1.0, 0.0, 0);
        }
        let o = &self.options;
        let m = o.strata;
        let per_batch = m * m;
        let mut rng = SplitMix64(mix64(self.seed ^ key));
        let (mut sum_wv, mut sum_w) = (0.0, 0.0);
        let mut batches = BatchSums::default();
        // The permutation on the stack for up to 8 × 8 strata (no allocation per pair).
        let mut perm_small = [0usize; 64];
        let mut perm_large: Vec<usize> = Vec::new();
        let perm: &mut [usize] = if per_batch <= perm_small.len() {
            &mut perm_small[..per_batch]
        } else {
            perm_large.resize(per_batch, 0);
            &mut perm_large
        };
        for (k, p) in perm.iter_mut().enumerate() {
            *p = k;
        }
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
            batches.add(bw, bwv);
            sum_w += bw;
            sum_wv += bwv;
            let done = batches.count * per_batch;
            if batches.count >= o.min_batches.max(2) {
                let (frac, err) = batches.error(sum_w, sum_wv);
                if err <= o.target_error || done >= o.max_samples {
                    return (frac, err, rays);
                }
            }
        }
    }
}

/// Most triangles examined by [`separated`] for one pair before rays are cast anyway.
const SEPARATION_BUDGET: usize = 16;

/// Whether triangle `tri` cannot meet any ray this module casts between `p` and `q`: a
/// ray leaves a point of p into p's front (`cos θ_p > 0`) and reaches a point of q from
/// q's front (`cos θ_q > 0`), so every point of it strictly between its ends lies in
/// front of both planes and on the segment between the two polygons. A triangle wholly
/// on or behind either plane, or whose own plane has both polygons on one side, is
/// therefore never hit (within `hair`, m): the neighbours of a facet of a convex
/// tessellation all lie behind its plane, and a room's walls have every pair inside on
/// their front. A test on the separating planes of the three (exact; the rays it saves
/// would all have missed).
fn separated(tri: &[Vec3; 3], p: &Poly, q: &Poly, hair: f64) -> bool {
    let behind = |poly: &Poly| {
        tri.iter()
            .all(|&v| (v - poly.centroid).dot(poly.normal) <= hair)
    };
    if behind(p) || behind(q) {
        return true;
    }
    let n = (tri[1] - tri[0]).cross(tri[2] - tri[0]);
    let len = n.length();
    if !(len > 0.0) {
        return false;
    }
    let n = n / len;
    let (mut above, mut below) = (false, false);
    for &v in p.points().iter().chain(q.points()) {
        let d = (v - tri[0]).dot(n);
        above |= d > hair;
        below |= d < -hair;
    }
    !(above && below)
}

/// Running sums over the batches of one pair: enough for the ratio estimate and its
/// standard error without keeping the batches.
#[derive(Default)]
struct BatchSums {
    count: usize,
    /// Σ w², Σ w·wv, Σ wv² over batches.
    ww: f64,
    wv: f64,
    vv: f64,
}

impl BatchSums {
    fn add(&mut self, w: f64, wv: f64) {
        self.count += 1;
        self.ww += w * w;
        self.wv += w * wv;
        self.vv += wv * wv;
    }

    /// The ratio estimate Σ w v / Σ w over all batches, and its standard error from the
    /// spread between batches: the linearised variance of a ratio estimator,
    /// `Var(Σ (wv − V w)) / (Σ w)²`, from the running sums.
    fn error(&self, sum_w: f64, sum_wv: f64) -> (f64, f64) {
        if !(sum_w > 0.0) {
            return (1.0, 0.0);
        }
        let frac = (sum_wv / sum_w).clamp(0.0, 1.0);
        let b = self.count as f64;
        let mean_w = sum_w / b;
        // Σ (wv − f w)² expanded; it cannot be negative but rounding can make it so.
        let ss = (self.vv - 2.0 * frac * self.wv + frac * frac * self.ww).max(0.0);
        let var = ss / (mean_w * mean_w) / (b - 1.0);
        (frac, (var / b).sqrt())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The AVX2 kernel computes the generic loop's sums in the same order: the two agree to
    /// rounding for every order, triangles and quads, near and far.
    #[test]
    fn vector_kernel_matches_the_generic_loop() {
        let quad = |o: Vec3, u: Vec3, v: Vec3| Poly::new(&[o, o + u, o + u + v, o + v]);
        let polys = [
            quad(
                Vec3::ZERO,
                Vec3::new(1.0, 0.0, 0.0),
                Vec3::new(0.0, 0.0, 1.0),
            ),
            quad(
                Vec3::new(0.2, 1.3, 0.1),
                Vec3::new(0.0, 0.0, 0.7),
                Vec3::new(0.9, 0.0, 0.0),
            ),
            Poly::new(&[
                Vec3::new(3.0, 0.5, 0.0),
                Vec3::new(3.0, 0.5, 1.0),
                Vec3::new(3.0, 1.5, 0.2),
            ]),
        ];
        let rules = Rules::new(&polys);
        let mut checked = 0;
        for i in 0..polys.len() {
            for j in 0..polys.len() {
                if i == j {
                    continue;
                }
                for n in 1..=MAX_ORDER {
                    let (rp, rq) = (rules.rule(i, n), rules.rule(j, n));
                    let g = product_rule_generic(
                        rules.rule(i, n),
                        polys[i].normal,
                        rules.rule(j, n),
                        polys[j].normal,
                    );
                    let v = product_rule(rp, polys[i].normal, rq, polys[j].normal);
                    assert!(
                        (v - g).abs() <= 1e-13 * g.abs().max(1e-300),
                        "pair {i}-{j} order {n}: {v} vs {g}"
                    );
                    checked += 1;
                }
            }
        }
        assert_eq!(checked, 6 * MAX_ORDER);
    }

    /// A floor square and a wall square 1 m beyond its edge, with a third triangle in
    /// the box around both: outside their hull (its plane has both on one side) it is
    /// known not to block without a ray, and the answer is exactly 1; across the hull it
    /// is sampled and blocks part of the pair.
    #[test]
    fn a_triangle_outside_the_pair_hull_costs_no_ray_and_one_inside_blocks() {
        let floor = [
            Vec3::new(0.0, 0.0, 0.0),
            Vec3::new(0.0, 0.0, 1.0),
            Vec3::new(1.0, 0.0, 1.0),
            Vec3::new(1.0, 0.0, 0.0),
        ];
        let wall = [
            Vec3::new(2.0, 0.0, 0.0),
            Vec3::new(2.0, 0.0, 1.0),
            Vec3::new(2.0, 1.0, 1.0),
            Vec3::new(2.0, 1.0, 0.0),
        ];
        let (p, q) = (Poly::new(&floor), Poly::new(&wall));
        assert!(
            p.normal.y > 0.99 && q.normal.x < -0.99,
            "{:?} {:?}",
            p.normal,
            q.normal
        );
        // On the plane −x + 2y = 0.4, beyond the hull's upper face −x + 2y = 0.
        let outside = [
            Vec3::new(1.5, 0.95, 0.2),
            Vec3::new(1.3, 0.85, 0.5),
            Vec3::new(1.5, 0.95, 0.8),
        ];
        let across = [
            Vec3::new(1.5, 0.0, 0.2),
            Vec3::new(1.5, 0.5, 0.5),
            Vec3::new(1.5, 0.0, 0.8),
        ];
        let run = |third: [Vec3; 3]| {
            let tris = [
                [floor[0], floor[1], floor[2]],
                [floor[0], floor[2], floor[3]],
                [wall[0], wall[1], wall[2]],
                [wall[0], wall[2], wall[3]],
                third,
            ];
            let bvh = Bvh::build(&tris);
            let tri_face = [0, 0, 1, 1, 2];
            let vis = Visibility {
                bvh: &bvh,
                tri_face: &tri_face,
                polys: &[],
                options: crate::viewfactor::VisibilityOptions::default(),
                seed: 7,
            };
            vis.between(&p, 0, &q, 1, 99)
        };
        let (v, err, rays) = run(outside);
        assert_eq!((v, err, rays), (1.0, 0.0, 0));
        let (v, _, rays) = run(across);
        assert!(
            rays > 0 && v < 0.95 && v > 0.3,
            "blocked fraction {v} by {rays} rays"
        );
    }
}
