//! Ray-cast form factors, in the style of Wallace, Elmquist & Haines (1989): sample points
//! over the areas of both elements, with occlusion tested by rays through the BVH.
//!
//! For a pair (a, b), each of `samples = m²` points x_k on a (an m × m Gauss–Legendre
//! rule over the element, weights w_k) contributes the exact unoccluded factor from x_k
//! to b (Lambert's contour formula, b clipped to x_k's hemisphere) times the visibility
//! of a stratified, seeded, jittered point y_k on b:
//!
//! `F_ab ≈ Σ_k w_k F(dA(x_k) → A_b) · V(x_k, y_k)`.
//!
//! Unoccluded pairs are thus computed by a high-order quadrature of an exact kernel (which
//! stays bounded for adjacent elements), and only partial occlusion is estimated
//! stochastically. Each unordered pair is estimated once, with a seed derived from
//! (seed, a, b), by integrating over the **smaller** of the two elements (so that the
//! factor divided by the smaller area, the larger of the two directions, is integrated
//! directly and not magnified by an area ratio: a small element beside a large one would
//! otherwise get row sums of several), and the other direction follows by reciprocity:
//! `A_a F_ab = A_b F_ba` holds exactly, and the result does not depend on the number of
//! threads. With [`RayCast::with_near_field`], pairs close against their size get the
//! exact area-to-area factor with sampled visibility instead ([`super::nearfield`]).
//!
//! Parameters: `samples` — rays per element pair, a perfect square m² (1..=1024,
//! default 16); `seed` — jitter seed.

use super::analytic::point_to_polygon;
use super::FormFactor;
use crate::accel::{Bvh, Ray};
use crate::error::{Error, ErrorKind, Result};
use crate::geometry::polygon::clip_to_halfspace;
use crate::geometry::{ElementId, Mesh};
use crate::math::{SplitMix64, Vec3};

/// Ray-cast form factors over a mesh.
pub struct RayCast<'a> {
    mesh: &'a Mesh,
    near: Option<super::nearfield::NearField<'a>>,
    bvh: &'a Bvh,
    tri_face: &'a [u32],
    samples: usize,
    strata: usize,
    seed: u64,
    /// Gauss–Legendre nodes on [0, 1] and weights (summing to 1), m of them.
    gauss: Vec<(f64, f64)>,
}

impl<'a> RayCast<'a> {
    /// Ray casting over `mesh`, with `bvh` built over the triangles of the scene's faces
    /// and `tri_face[t]` the face of triangle t.
    pub fn new(
        mesh: &'a Mesh,
        bvh: &'a Bvh,
        tri_face: &'a [u32],
        samples: usize,
        seed: u64,
    ) -> Result<Self> {
        let strata = (samples as f64).sqrt().round() as usize;
        if !(1..=1024).contains(&samples) || strata * strata != samples {
            return Err(Error::new(
                ErrorKind::InvalidConfig,
                format!(
                    "rays per element pair must be a perfect square from 1 to 1024 \
                     (1, 4, 9, 16, 25, ...), got {samples}"
                ),
            ));
        }
        Ok(RayCast {
            mesh,
            near: None,
            bvh,
            tri_face,
            samples,
            strata,
            seed,
            gauss: crate::geometry::quadrature::gauss_legendre(strata),
        })
    }

    /// Integrate pairs in each other's near field exactly ([`super::nearfield`]).
    pub fn with_near_field(mut self, near: super::nearfield::NearField<'a>) -> Self {
        self.near = (near.k() > 0.0).then_some(near);
        self
    }

    /// Gauss point k of element e and its weight (weights of an element sum to 1).
    fn gauss_point(&self, e: usize, k: usize) -> (Vec3, f64) {
        let m = self.strata;
        self.mesh
            .element_gauss_point(e, self.gauss[k % m], self.gauss[k / m])
    }

    /// A point on element e from unit-square coordinates (uniform in area).
    fn point_on(&self, e: usize, u: f64, v: f64) -> Vec3 {
        // Elements are triangles or planar quads of a bilinear grid, close to
        // parallelograms: bilinear sampling is uniform enough at element scale.
        let (p, k) = self.mesh.element_points(ElementId(e as u32));
        crate::geometry::polygon::point_at(&p[..k], u, v)
    }

    /// Jittered stratified sample k of m² in the unit square (k < m² stratified, beyond
    /// that uniform).
    fn stratum(m: usize, k: usize, rng: &mut SplitMix64) -> (f64, f64) {
        if k >= m * m {
            return (rng.next_f64(), rng.next_f64());
        }
        let (i, j) = (k % m, k / m);
        (
            (i as f64 + rng.next_f64()) / m as f64,
            (j as f64 + rng.next_f64()) / m as f64,
        )
    }

    /// `F_ab` (a < b): exact for a near pair, else estimated from points on the smaller
    /// of the two and converted by reciprocity when that is b.
    fn pair(&self, a: usize, b: usize) -> f64 {
        let area = &self.mesh.element_area;
        if let Some(nf) = &self.near {
            if nf.is_near(a, b) {
                return nf.area_factor(a, b) / area[a];
            }
        }
        if area[b] < area[a] {
            self.pair_at(b, a, self.samples, |k| self.gauss_point(b, k)) * area[b] / area[a]
        } else {
            self.pair_at(a, b, self.samples, |k| self.gauss_point(a, k))
        }
    }

    /// `F_ab ≈ Σ_k w_k F(x_k → b) V(x_k, y_k)` over `count` weighted points `point(k)` of
    /// element a, with y_k stratified on b.
    fn pair_at(
        &self,
        a: usize,
        b: usize,
        count: usize,
        point: impl Fn(usize) -> (Vec3, f64),
    ) -> f64 {
        let m = self.mesh;
        let (fa, fb) = (m.element_face[a], m.element_face[b]);
        if fa == fb {
            return 0.0;
        }
        let (na, nb) = (m.element_normal[a], m.element_normal[b]);
        let (pa, ka) = m.element_points(ElementId(a as u32));
        let (pb, kb) = m.element_points(ElementId(b as u32));
        let (ca, cb) = (m.element_centroid[a], m.element_centroid[b]);
        if pb[..kb]
            .iter()
            .all(|p| (*p - ca).dot(na) <= 0.0 && (*p - pa[0]).dot(na) <= 0.0)
            || pa[..ka]
                .iter()
                .all(|p| (*p - cb).dot(nb) <= 0.0 && (*p - pb[0]).dot(nb) <= 0.0)
        {
            return 0.0;
        }
        let mut rng = SplitMix64(
            self.seed
                ^ (a as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15)
                ^ (b as u64).wrapping_mul(0xC2B2_AE3D_27D4_EB4F),
        );
        let s = count.max(1);
        let my = ((s as f64).sqrt().floor() as usize).max(1);
        // y samples use the strata in a shuffled order so x_k and y_k are not correlated.
        let offset = (rng.next_u64() % s as u64) as usize;
        let mut clipped = Vec::with_capacity(8);
        let mut sum = 0.0;
        let skip = |t: u32| {
            let f = self.tri_face[t as usize];
            f == fa.0 || f == fb.0
        };
        for k in 0..count {
            let (x, w) = point(k);
            if (x - pb[0]).dot(nb) <= 0.0 {
                continue; // x sees only the back of b (b's front faces away from it)
            }
            clip_to_halfspace(&pb[..kb], x, na, &mut clipped);
            if clipped.len() < 3 {
                continue;
            }
            let f = w * point_to_polygon(x, na, &clipped);
            if f <= 0.0 {
                continue;
            }
            let (u2, v2) = Self::stratum(my, (k * 7 + offset) % s, &mut rng);
            let y = self.point_on(b, u2, v2);
            let ray = Ray {
                origin: x,
                direction: y - x,
            };
            if !self.bvh.occluded(&ray, 1e-9, 1.0 - 1e-9, skip) {
                sum += f;
            }
        }
        sum
    }
}

impl RayCast<'_> {
    /// `F_ij` for one pair: estimated once per unordered pair (from the lower-numbered
    /// element), so `A_i F_ij = A_j F_ji` exactly.
    pub fn factor(&self, i: usize, j: usize) -> f64 {
        let area = &self.mesh.element_area;
        if i == j {
            0.0
        } else if i < j {
            self.pair(i, j)
        } else {
            self.pair(j, i) * area[j] / area[i]
        }
    }
}

impl FormFactor for RayCast<'_> {
    fn row(&self, i: ElementId, out: &mut [f32]) {
        for (j, o) in out.iter_mut().enumerate() {
            *o = self.factor(i.index(), j) as f32;
        }
    }
    fn reciprocal_areas(&self) -> Option<&[f64]> {
        Some(&self.mesh.element_area)
    }
    fn row_upper(&self, i: ElementId, out: &mut [f32]) {
        let i = i.index();
        for (j, o) in out.iter_mut().enumerate().skip(i + 1) {
            *o = self.pair(i, j) as f32;
        }
    }
}
