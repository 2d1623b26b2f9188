//! Ray-cast form factors, in the style of Wallace, Elmquist & Haines (1989): sample points
//! over the areas of both elements, with occlusion tested by rays through the BVH.
//!
//! For a pair (a, b), each of `samples = m²` points x_k on a (an m × m Gauss–Legendre
//! rule over the element, weights w_k) contributes the exact unoccluded factor from x_k
//! to b (Lambert's contour formula, b clipped to x_k's hemisphere); the sum is multiplied
//! by the pair's visible fraction V_ab, from rays between stratified points of both
//! elements, each weighted by the point-to-point kernel `cos θ_a cos θ_b / r²`, in
//! batches of `samples` until its standard error is below [`VISIBILITY_ERROR`] (at most
//! [`VISIBILITY_MAX_RAYS`]; none where nothing lies in the box around both):
//!
//! `F_ab ≈ Σ_k w_k F(dA(x_k) → A_b) · V_ab`,
//!
//! exact when b is wholly visible or wholly hidden. Unoccluded pairs are thus computed
//! by a high-order quadrature of an exact kernel (which stays bounded for adjacent
//! elements), and only partial occlusion is estimated stochastically, to a stated error.
//! Each unordered pair is estimated once, seeded by (seed, a, b), by integrating over the
//! **smaller** of the two elements (so that the factor divided by the smaller area, the
//! larger of the two directions, is integrated directly and not magnified by an area
//! ratio: a small element beside a large one would otherwise get row sums of several),
//! and the other direction follows by reciprocity: `A_a F_ab = A_b F_ba` holds exactly,
//! and the result does not depend on the number of threads. With
//! [`RayCast::with_near_field`], pairs close against their size get the exact
//! area-to-area factor instead ([`super::nearfield`]).
//!
//! Parameters: `samples` — rays per element pair, a perfect square m² (1..=1024,
//! default 16); `seed` — jitter seed.

use super::analytic::point_to_polygon;
use super::FormFactor;
use crate::accel::Bvh;
use crate::error::{Error, ErrorKind, Result};
use crate::geometry::polygon::clip_to_halfspace;
use crate::geometry::{ElementId, Mesh};
use crate::math::{mix64, Vec3};
use crate::viewfactor::pair::{Poly, Visibility};
use crate::viewfactor::VisibilityOptions;

/// Standard error of a pair's sampled visible fraction at which its rays stop.
pub const VISIBILITY_ERROR: f64 = 0.01;
/// Most visibility rays per pair.
pub const VISIBILITY_MAX_RAYS: usize = 256;

/// Ray-cast form factors over a mesh.
pub struct RayCast<'a> {
    mesh: &'a Mesh,
    near: Option<super::nearfield::NearField<'a>>,
    visibility: Visibility<'a>,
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
            visibility: Visibility {
                bvh,
                tri_face,
                polys: &[],
                options: VisibilityOptions {
                    strata,
                    min_batches: 2,
                    max_samples: VISIBILITY_MAX_RAYS.max(samples),
                    target_error: VISIBILITY_ERROR,
                },
                seed,
            },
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

    /// `F_ab ≈ Σ_k w_k F(x_k → b) · V_ab` over `count` weighted points `point(k)` of
    /// element a, with V_ab the kernel-weighted visible fraction of the pair.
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
        let mut clipped = Vec::with_capacity(8);
        // The unoccluded factor by the exact kernel at every point.
        let mut unoccluded = 0.0;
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
            if f > 0.0 {
                unoccluded += f;
            }
        }
        if !(unoccluded > 0.0) {
            return 0.0;
        }
        // Times the kernel-weighted visible fraction, sampled in batches of `samples`
        // ray pairs until its standard error is below VISIBILITY_ERROR (none where nothing
        // lies in the box around both elements).
        let (qa, qb) = (Poly::new(&pa[..ka]), Poly::new(&pb[..kb]));
        let key = mix64(self.seed ^ ((a as u64) << 32) ^ b as u64);
        let (v, _, _) = self
            .visibility
            .between(&qa, fa.index(), &qb, fb.index(), key);
        unoccluded * v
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
    fn row_as_stored(&self, i: ElementId, out: &mut [f32]) {
        // The upper part as `row_upper`, the lower one as `FormFactorMatrix::compute`
        // fills it from the upper triangle: the stored f32 of F_ji times A_j / A_i.
        let area = &self.mesh.element_area;
        let i = i.index();
        for (j, o) in out.iter_mut().enumerate() {
            *o = match j.cmp(&i) {
                std::cmp::Ordering::Equal => 0.0,
                std::cmp::Ordering::Greater => self.pair(i, j) as f32,
                std::cmp::Ordering::Less => {
                    ((self.pair(j, i) as f32) as f64 * area[j] / area[i]) as f32
                }
            };
        }
    }
}
