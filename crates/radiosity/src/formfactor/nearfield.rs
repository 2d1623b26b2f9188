//! Exact form factors for element pairs in each other's near field, for every method.
//!
//! Point-sampled methods err most where two elements are close against their size (a
//! wall a few centimetres from a light, elements meeting at a corner): the kernel
//! `cos θ cos θ' / (π r²)` varies strongly over the receiver, and a hemicube or a Gauss
//! rule at a few points misses it. A pair whose centroids are closer than
//! `k (r_i + r_j)` (r: the largest centroid-to-corner distance of an element) is instead
//! integrated exactly over both areas — the contour integral of the view factor module
//! (Stokes' theorem, exact up to its adaptive quadrature), or its error-controlled area
//! rule where the pair is less close — times the visible fraction, sampled with
//! kernel-weighted rays between stratified points of both elements until its standard
//! error is below [`VISIBILITY_ERROR`] (a pair that nothing can block needs no ray).
//!
//! The value is `A_i F_ij = A_j F_ji` (m²), computed once per unordered pair in a fixed
//! order and seeded by the pair, so both directions get the same number bit for bit and
//! reciprocity holds exactly for near pairs whatever the thread count.

use crate::accel::Bvh;
use crate::geometry::{ElementId, Mesh};
use crate::math::{mix64, Vec3};
use crate::viewfactor::pair::{unoccluded_with, Poly, Visibility};
use crate::viewfactor::VisibilityOptions;

/// Relative accuracy asked of a near pair's unoccluded factor: the hemicube's own far
/// field is no better (its rows carry pixel errors of about 1e-3), and the visible
/// fraction multiplied in is sampled to [`VISIBILITY_ERROR`]. At 1e-5 the contour
/// integrals were the largest cost of `validation/scenes/curved` (1 509 small faces,
/// 34 649 near pairs that see each other): 1e-3 took its form factors from 3.47 to
/// 2.96 s, and no validation scene's relative RMSE moved in its second decimal.
pub const NEAR_TOLERANCE: f64 = 1e-3;
/// Standard error of a near pair's sampled visible fraction at which sampling stops.
pub const VISIBILITY_ERROR: f64 = 0.01;
/// Most visibility rays per near pair.
pub const VISIBILITY_MAX_RAYS: usize = 256;
/// The default near-field distance factor k (pairs closer than k × the sum of their
/// radii): chosen on the validation suite (validation/README.md).
pub const DEFAULT_K: f64 = 1.5;

/// Near pairs of a mesh and their exact factors.
pub struct NearField<'a> {
    mesh: &'a Mesh,
    visibility: Visibility<'a>,
    radius: Vec<f64>,
    k: f64,
}

impl<'a> NearField<'a> {
    /// Near pairs of `mesh` closer than `k (r_i + r_j)`, with visibility through `bvh`
    /// (built over the scene's triangles, `tri_face[t]` the face of triangle t) seeded by
    /// `seed`.
    pub fn new(mesh: &'a Mesh, bvh: &'a Bvh, tri_face: &'a [u32], k: f64, seed: u64) -> Self {
        let radius = (0..mesh.len())
            .map(|e| {
                let (p, m) = mesh.element_points(ElementId(e as u32));
                let c = mesh.element_centroid[e];
                p[..m].iter().map(|q| q.distance(c)).fold(0.0, f64::max)
            })
            .collect();
        NearField {
            mesh,
            visibility: Visibility {
                bvh,
                tri_face,
                polys: &[],
                options: VisibilityOptions {
                    strata: 4,
                    min_batches: 2,
                    max_samples: VISIBILITY_MAX_RAYS,
                    target_error: VISIBILITY_ERROR,
                },
                seed,
            },
            radius,
            k,
        }
    }

    /// The distance factor k.
    pub fn k(&self) -> f64 {
        self.k
    }

    /// Whether elements i and j (of different faces) are a near pair.
    #[inline]
    pub fn is_near(&self, i: usize, j: usize) -> bool {
        let m = self.mesh;
        i != j
            && m.element_face[i] != m.element_face[j]
            && m.element_centroid[i].distance(m.element_centroid[j])
                < self.k * (self.radius[i] + self.radius[j])
    }

    fn poly(&self, e: usize) -> Poly {
        let (p, m) = self.mesh.element_points(ElementId(e as u32));
        Poly::new(&p[..m])
    }

    /// `A_i F_ij = A_j F_ji` (m²) with occlusion, the same value for (i, j) and (j, i).
    pub fn area_factor(&self, i: usize, j: usize) -> f64 {
        let (a, b) = (i.min(j), i.max(j));
        if a == b || self.mesh.element_face[a] == self.mesh.element_face[b] {
            return 0.0;
        }
        let (pa, pb) = (self.poly(a), self.poly(b));
        let (af, _) = unoccluded_with(&pa, &pb, NEAR_TOLERANCE, NEAR_TOLERANCE);
        if !(af.value > 0.0) {
            return 0.0;
        }
        let (fa, fb) = (
            self.mesh.element_face[a].index(),
            self.mesh.element_face[b].index(),
        );
        let key = mix64(((a as u64) << 32) ^ b as u64 ^ 0xA5A5_5A5A_0F0F_F0F0);
        let (v, _, _) = self.visibility.between(&pa, fa, &pb, fb, key);
        af.value * v
    }

    /// For every element, the elements it is a near pair with, as CSR lists (sorted):
    /// the near elements of i are `list[start[i]..start[i + 1]]`. Found with a uniform
    /// grid over the centroids.
    pub fn pairs(&self) -> (Vec<u32>, Vec<u32>) {
        let mesh = self.mesh;
        let n = mesh.len();
        let r_max = self.radius.iter().copied().fold(0.0, f64::max);
        let mut sorted = self.radius.clone();
        sorted.sort_by(|a, b| a.total_cmp(b));
        let r_med = sorted.get(n / 2).copied().unwrap_or(r_max).max(1e-12);
        let cell = 2.0 * self.k * r_med;
        let key = |p: Vec3| {
            (
                (p.x / cell).floor() as i64,
                (p.y / cell).floor() as i64,
                (p.z / cell).floor() as i64,
            )
        };
        let mut grid: std::collections::HashMap<(i64, i64, i64), Vec<u32>> = Default::default();
        for e in 0..n {
            grid.entry(key(mesh.element_centroid[e]))
                .or_default()
                .push(e as u32);
        }
        let mut start = Vec::with_capacity(n + 1);
        let mut list = Vec::new();
        start.push(0);
        for i in 0..n {
            let c = mesh.element_centroid[i];
            let reach = self.k * (self.radius[i] + r_max);
            let span = (reach / cell).ceil() as i64;
            let (kx, ky, kz) = key(c);
            let first = list.len();
            for dx in -span..=span {
                for dy in -span..=span {
                    for dz in -span..=span {
                        if let Some(cands) = grid.get(&(kx + dx, ky + dy, kz + dz)) {
                            for &j in cands {
                                if self.is_near(i, j as usize) {
                                    list.push(j);
                                }
                            }
                        }
                    }
                }
            }
            list[first..].sort_unstable();
            start.push(list.len() as u32);
        }
        (start, list)
    }
}
