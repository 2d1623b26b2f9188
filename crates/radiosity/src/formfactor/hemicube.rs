//! Hemicube form factors (Cohen & Greenberg 1985).
//!
//! For element i, a unit hemicube is centred at the element's centroid: a full top face
//! and four half side faces, each a `resolution`-wide pixel grid. Every face of the scene
//! is clipped to the element's front half-space and scan-converted with a depth buffer
//! into the five faces' item buffers; each pixel then names the nearest face, and the
//! element it sees is found from the hit point's position in that face's grid. Pixels
//! add their *delta form factor* to that element's F_ij.
//!
//! Delta form factors are exact per pixel: the closed-form factor from the hemicube
//! centre to the pixel's rectangle (not the midpoint approximation), so over the whole
//! hemicube they sum to 1 up to rounding, and they are never renormalised.
//!
//! Pixels that see the back of a one-sided face, or nothing at all, add to no element:
//! that energy is absorbed by the back side or leaves the scene, and the row sum
//! `Σ_j F_ij` falls below 1 by exactly that amount.
//!
//! **Near field.** A hemicube measures from a few points of the element; for elements
//! close to each other (across a corner, a wall centimetres from a light) the factor
//! varies strongly over the receiver and the point estimate is biased, which shows up as
//! a reciprocity error and as more power absorbed than emitted. With
//! [`Hemicube::with_near_field`], pairs whose centroids are closer than `k` times the sum
//! of the elements' radii get the exact area-to-area factor with sampled visibility
//! ([`super::nearfield`]) in both directions, so they are reciprocal. The row keeps the
//! hemicube's total (the exact delta form factors of every front face its pixels saw: 1
//! in a closed scene, minus what sees backs), and the far elements share what the near
//! ones leave (their pixel estimates are scaled by one factor per row, close to 1); the
//! row sum therefore never exceeds the hemicube's, which never exceeds 1.
//!
//! Parameters: `resolution` — pixels across the top face (even, 2..=4096; typical
//! 64–256; the cost per row grows as resolution²); near-field factor `k` (typical 3).

use super::analytic::point_to_polygon;
use super::FormFactor;
use crate::accel::raster::{clip_near, rasterize_convex, Viewport};
use crate::error::{Error, ErrorKind, Result};
use crate::geometry::polygon::{basis, clip_to_halfspace};
use crate::geometry::{ElementId, FaceId, Geometry, Mesh};
use crate::math::Vec3;

/// Hemicube form factors over a mesh.
pub struct Hemicube<'a> {
    geometry: &'a Geometry,
    mesh: &'a Mesh,
    resolution: usize,
    top: Vec<f64>,
    side: Vec<f64>,
    near: f64,
    near_field: Option<NearField<'a>>,
    points: usize,
    gauss: Vec<(f64, f64)>,
}

struct NearField<'a> {
    pairs: super::nearfield::NearField<'a>,
    /// CSR lists: the near elements of element i are `list[start[i]..start[i + 1]]`
    /// (sorted; the relation is symmetric, so j is in i's list exactly when i is in j's).
    start: Vec<u32>,
    list: Vec<u32>,
    /// `A_i F_ij` of each near pair, computed by whichever of its two rows asks first and
    /// kept in the slot of the smaller element's list, so that the other row reuses it:
    /// the exact integral and its visibility rays are the near field's whole cost, and
    /// every pair would otherwise be integrated twice. The value does not depend on which
    /// row computes it, so the matrix does not depend on the thread count. A row that
    /// finds its pair being computed by another thread waits for it; the computation runs
    /// no rayon task, so no thread can be handed a job that waits on its own slot.
    area_factor: Vec<std::sync::OnceLock<f64>>,
}

impl NearField<'_> {
    /// `A_i F_ij` (m²) of the near pair (i, j), j in i's list.
    fn area_factor(&self, i: usize, j: usize) -> f64 {
        let (a, b) = (i.min(j), i.max(j));
        let row = &self.list[self.start[a] as usize..self.start[a + 1] as usize];
        match row.binary_search(&(b as u32)) {
            Ok(k) => *self.area_factor[self.start[a] as usize + k]
                .get_or_init(|| self.pairs.area_factor(a, b)),
            // Not reached for a symmetric relation; computing it is still right.
            Err(_) => self.pairs.area_factor(a, b),
        }
    }
}

/// Exact delta form factors of a hemicube of the given resolution: the top face
/// (`resolution²` pixels, row-major) and one side face (`resolution × resolution/2`,
/// rows from the base plane upwards; all four sides are the same by symmetry).
pub fn delta_form_factors(resolution: usize) -> (Vec<f64>, Vec<f64>) {
    let n = resolution;
    let h = n / 2;
    let d = 2.0 / n as f64;
    let mut top = vec![0.0; n * n];
    for j in 0..n {
        for i in 0..n {
            let (x0, y0) = (-1.0 + i as f64 * d, -1.0 + j as f64 * d);
            let (x1, y1) = (x0 + d, y0 + d);
            top[j * n + i] = point_to_polygon(
                Vec3::ZERO,
                Vec3::Z,
                &[
                    Vec3::new(x0, y0, 1.0),
                    Vec3::new(x1, y0, 1.0),
                    Vec3::new(x1, y1, 1.0),
                    Vec3::new(x0, y1, 1.0),
                ],
            );
        }
    }
    let mut side = vec![0.0; n * h];
    for j in 0..h {
        for i in 0..n {
            let (a0, b0) = (-1.0 + i as f64 * d, j as f64 * d);
            let (a1, b1) = (a0 + d, b0 + d);
            side[j * n + i] = point_to_polygon(
                Vec3::ZERO,
                Vec3::Z,
                &[
                    Vec3::new(1.0, a0, b0),
                    Vec3::new(1.0, a1, b0),
                    Vec3::new(1.0, a1, b1),
                    Vec3::new(1.0, a0, b1),
                ],
            );
        }
    }
    (top, side)
}

/// Frame coordinates (x, y, z) → view coordinates (a, b, depth) of the five hemicube faces.
#[inline]
fn to_view(view: usize, p: Vec3) -> Vec3 {
    match view {
        0 => p,
        1 => Vec3::new(p.y, p.z, p.x),
        2 => Vec3::new(-p.y, p.z, -p.x),
        3 => Vec3::new(-p.x, p.z, p.y),
        _ => Vec3::new(p.x, p.z, -p.y),
    }
}
/// Whether a convex polygon in view coordinates lies wholly outside one of the planes
/// that bound a view's pixels, `|x| ≤ z` and `y ≤ z` (and `−y ≤ z` for the top view; a
/// side view's `y ≥ 0` holds already, its points being clipped to the hemicube's upper
/// half): then it covers no pixel centre, and rasterizing it would write nothing. Most
/// faces of a large scene fall in one or two of the five views; this skips the others'
/// clipping and set-up.
#[inline]
fn outside_frustum(poly: &[Vec3], top: bool) -> bool {
    let all = |f: &dyn Fn(&Vec3) -> bool| poly.iter().all(f);
    all(&|p| p.x > p.z)
        || all(&|p| -p.x > p.z)
        || all(&|p| p.y > p.z)
        || (top && all(&|p| -p.y > p.z))
}

/// Inverse of [`to_view`].
#[cfg(test)]
#[inline]
fn from_view(view: usize, q: Vec3) -> Vec3 {
    match view {
        0 => q,
        1 => Vec3::new(q.z, q.x, q.y),
        2 => Vec3::new(-q.z, -q.x, q.y),
        3 => Vec3::new(-q.x, q.z, q.y),
        _ => Vec3::new(q.x, -q.z, q.y),
    }
}

impl<'a> Hemicube<'a> {
    /// Hemicube form factors at the given resolution (even, 2..=4096).
    pub fn new(geometry: &'a Geometry, mesh: &'a Mesh, resolution: usize) -> Result<Self> {
        if !(2..=4096).contains(&resolution) || !resolution.is_multiple_of(2) {
            return Err(Error::new(
                ErrorKind::InvalidConfig,
                format!(
                    "hemicube resolution must be an even number from 2 to 4096, got {resolution}"
                ),
            ));
        }
        let (top, side) = delta_form_factors(resolution);
        Ok(Hemicube {
            geometry,
            mesh,
            resolution,
            top,
            side,
            near: 1e-9 * geometry.bounds().diagonal().max(1e-300),
            near_field: None,
            points: 1,
            gauss: vec![(0.5, 1.0)],
        })
    }

    /// Place `m × m` hemicubes per element at Gauss–Legendre points of its area (weighted
    /// by the rule) instead of one at the centroid: the integral over the receiving
    /// element becomes high order instead of the centroid rule, whose O(h²) bias otherwise
    /// shows in reciprocity and in the energy balance. `m` is 1..=8.
    pub fn with_points(mut self, m: usize) -> Result<Self> {
        if !(1..=8).contains(&m) {
            return Err(Error::new(
                ErrorKind::InvalidConfig,
                format!("hemicubes per element axis must be 1 to 8, got {m}"),
            ));
        }
        self.points = m;
        self.gauss = crate::geometry::quadrature::gauss_legendre(m);
        Ok(self)
    }

    /// Integrate near pairs (centroids closer than `k (r_i + r_j)`, `k` from `pairs`)
    /// exactly instead of by pixels; see the module documentation. `k ≤ 0` turns it off.
    pub fn with_near_field(mut self, pairs: super::nearfield::NearField<'a>) -> Self {
        if pairs.k() > 0.0 {
            let (start, list) = pairs.pairs();
            let area_factor = (0..list.len())
                .map(|_| std::sync::OnceLock::new())
                .collect();
            self.near_field = Some(NearField {
                pairs,
                start,
                list,
                area_factor,
            });
        }
        self
    }

    /// Number of element pairs (ordered) integrated in the near field.
    pub fn near_pair_count(&self) -> usize {
        self.near_field.as_ref().map_or(0, |nf| nf.list.len())
    }
    /// Pixels across the top face.
    pub fn resolution(&self) -> usize {
        self.resolution
    }
}

const NONE: u32 = u32::MAX;

/// The hemicube's rotation about the normal for element `e`, sample `k`: a fixed,
/// well-mixed function of (e, k), so that the pixel grids of neighbouring receivers are
/// not aligned with each other and with the scene's edges. Aligned grids make the aliasing
/// of every receiver err the same way, a bias that does not average out (Cohen &
/// Greenberg suggest random rotations for this reason).
fn rotation(e: u64, k: u64) -> f64 {
    let z = crate::math::mix64(
        e.wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ k.wrapping_mul(0xD1B5_4A32_D192_ED03),
    );
    (z >> 11) as f64 * (std::f64::consts::TAU / (1u64 << 53) as f64)
}
const BACK: u32 = 0x8000_0000;

impl FormFactor for Hemicube<'_> {
    fn row(&self, i: ElementId, out: &mut [f32]) {
        out.fill(0.0);
        let m = self.points;
        let points: Vec<(Vec3, f64)> = (0..m * m)
            .map(|k| {
                if m == 1 {
                    (self.mesh.element_centroid[i.index()], 1.0)
                } else {
                    self.mesh
                        .element_gauss_point(i.index(), self.gauss[k % m], self.gauss[k / m])
                }
            })
            .collect();
        // Each hemicube lists what its pixels see; the lists are added to the row in a
        // fixed order, so the row is the same whether the hemicubes ran in parallel
        // (worth it when a row is computed on its own, as progressive refinement does
        // without a stored matrix) or not.
        let see = |(k, &(c, w)): (usize, &(Vec3, f64))| {
            let r = self.resolution;
            let mut seen = Vec::with_capacity(3 * r * r);
            let e = i.index();
            let (nrm, own) = (self.mesh.element_normal[e], self.mesh.element_face[e]);
            self.accumulate(
                nrm,
                own,
                c,
                w,
                rotation(e as u64, k as u64),
                &mut seen,
                &mut 0.0,
            );
            seen
        };
        #[cfg(feature = "parallel")]
        let lists: Vec<Vec<(u32, f32)>> = {
            use rayon::prelude::*;
            points.par_iter().enumerate().map(see).collect()
        };
        #[cfg(not(feature = "parallel"))]
        let lists: Vec<Vec<(u32, f32)>> = points.iter().enumerate().map(see).collect();
        // Summed in f64 and rounded once: the row sum then exceeds the delta form factors'
        // total (≤ 1) by at most half an f32 ulp of it.
        let mut acc = vec![0.0f64; out.len()];
        for list in &lists {
            for &(j, v) in list {
                acc[j as usize] += v as f64;
            }
        }
        if let Some(nf) = &self.near_field {
            let ii = i.index();
            let near = &nf.list[nf.start[ii] as usize..nf.start[ii + 1] as usize];
            if !near.is_empty() {
                let total: f64 = acc.iter().sum();
                let near_pixels: f64 = near.iter().map(|&j| acc[j as usize]).sum();
                let area = self.mesh.element_area[ii];
                let mut near_exact = 0.0;
                for &j in near {
                    let f = nf.area_factor(ii, j as usize) / area;
                    acc[j as usize] = f;
                    near_exact += f;
                }
                // The hemicube's total stays the row's total: the far elements share what
                // the near ones leave (or, should the near ones alone exceed it, get
                // nothing and the near ones are scaled down to it).
                let far = total - near_pixels;
                let (far_scale, near_scale) = if near_exact > total {
                    (
                        0.0,
                        if near_exact > 0.0 {
                            total / near_exact
                        } else {
                            0.0
                        },
                    )
                } else if far > 1e-300 {
                    ((total - near_exact) / far, 1.0)
                } else {
                    (1.0, 1.0)
                };
                let mut k = 0;
                for (j, x) in acc.iter_mut().enumerate() {
                    if k < near.len() && near[k] as usize == j {
                        *x *= near_scale;
                        k += 1;
                    } else {
                        *x *= far_scale;
                    }
                }
            }
        }
        for (o, a) in out.iter_mut().zip(&acc) {
            *o = *a as f32;
        }
    }
}

impl Hemicube<'_> {
    /// Irradiance gathered at point `c` of face `own` (front normal `normal`) from
    /// per-element exitance `values` (W/m² per channel): `Σ_j F(c → j) values_j` over the
    /// elements whose front one hemicube at `c` sees (rotated about the normal by a
    /// fixed function of `key`). Faces other than `own` through `c` are seen edge-on and
    /// contribute nothing, so `c` may lie on the face's boundary (a corner vertex).
    ///
    /// Also returns the form factor to the backs of faces seen (0..1): near 1 when `c` is
    /// inside a closed object or under a face lying on it.
    pub fn gather_at(
        &self,
        c: Vec3,
        normal: Vec3,
        own: FaceId,
        key: u64,
        values: &[crate::math::Rgb],
    ) -> (crate::math::Rgb, f64) {
        let mut seen = Vec::with_capacity(3 * self.resolution * self.resolution);
        let mut back = 0.0;
        self.accumulate(normal, own, c, 1.0, rotation(key, 0), &mut seen, &mut back);
        let mut sum = crate::math::Rgb::ZERO;
        for (j, f) in seen {
            sum += values[j as usize] * f as f64;
        }
        (sum, back)
    }

    /// The (element, weight × delta form factor) of every pixel that sees a front face,
    /// in pixel order, from a hemicube at point `c` with normal `nrm` on face `own`;
    /// `back` gains weight × the delta form factors of pixels that see the back of a face.
    #[allow(clippy::too_many_arguments)]
    fn accumulate(
        &self,
        nrm: Vec3,
        own: FaceId,
        c: Vec3,
        weight: f64,
        angle: f64,
        out: &mut Vec<(u32, f32)>,
        back: &mut f64,
    ) {
        let n = self.resolution;
        let h = n / 2;
        let (u0, v0) = basis(nrm);
        let (sin, cos) = angle.sin_cos();
        let (u, v) = (u0 * cos + v0 * sin, v0 * cos - u0 * sin);
        let d = 2.0 / n as f64;
        let vps = [
            Viewport {
                width: n,
                height: n,
                x0: -1.0,
                y0: -1.0,
                dx: d,
                dy: d,
            },
            Viewport {
                width: n,
                height: h,
                x0: -1.0,
                y0: 0.0,
                dx: d,
                dy: d,
            },
        ];
        // Item buffers: (w = 1/depth, index into `maps` | back-face flag in the top bit).
        let mut bufs: Vec<Vec<(f32, u32)>> = (0..5)
            .map(|k| vec![(0.0, NONE); if k == 0 { n * n } else { n * h }])
            .collect();
        // Per (face, view) seen from the front: the map from view coordinates to the
        // face's in-plane coordinates, h = (A · (sa, sb, 1)) / w + h0.
        let mut maps: Vec<(u32, [Vec3; 2], [f64; 2])> = Vec::new();
        let mut frame = Vec::with_capacity(8);
        let mut clipped = Vec::with_capacity(8);
        let mut view = Vec::with_capacity(8);
        let mut near = Vec::with_capacity(8);
        for (fi, face) in self.geometry.faces.iter().enumerate() {
            if fi == own.index() {
                continue;
            }
            frame.clear();
            let mut any_front = false;
            for &vi in face.indices() {
                let p = self.geometry.positions[vi as usize] - c;
                let q = Vec3::new(p.dot(u), p.dot(v), p.dot(nrm));
                any_front |= q.z > 0.0;
                frame.push(q);
            }
            if !any_front {
                continue;
            }
            clip_to_halfspace(&frame, Vec3::ZERO, Vec3::Z, &mut clipped);
            if clipped.len() < 3 {
                continue;
            }
            let p0 = self.geometry.positions[face.indices()[0] as usize];
            // A hidden face has no elements: what reaches it is absorbed, as by a back.
            let front = face.normal.dot(c - p0) > 0.0 && !face.hidden;
            let (origin, au, av) = self.mesh.face_frame(FaceId(fi as u32));
            let au_f = Vec3::new(au.dot(u), au.dot(v), au.dot(nrm));
            let av_f = Vec3::new(av.dot(u), av.dot(v), av.dot(nrm));
            let h0 = [(c - origin).dot(au), (c - origin).dot(av)];
            let bias = if front { 1.0 } else { 1.0 - 1e-6 };
            for (k, buf) in bufs.iter_mut().enumerate() {
                view.clear();
                view.extend(clipped.iter().map(|&p| to_view(k, p)));
                if outside_frustum(&view, k == 0) {
                    continue; // no pixel centre of this view can be covered
                }
                clip_near(&view, self.near, &mut near);
                if near.len() < 3 {
                    continue;
                }
                let tag = if front {
                    maps.push((fi as u32, [to_view(k, au_f), to_view(k, av_f)], h0));
                    (maps.len() - 1) as u32
                } else {
                    BACK
                };
                let vp = &vps[(k > 0) as usize];
                rasterize_convex(&near, vp, |x, y, w| {
                    let cell = &mut buf[y * vp.width + x];
                    let w = (w * bias) as f32;
                    if w > cell.0 {
                        *cell = (w, tag);
                    }
                });
            }
        }
        for (k, buf) in bufs.iter().enumerate() {
            let vp = &vps[(k > 0) as usize];
            let dff = if k == 0 { &self.top } else { &self.side };
            for (y, (row, drow)) in buf
                .chunks_exact(vp.width)
                .zip(dff.chunks_exact(vp.width))
                .enumerate()
            {
                let sb = vp.y0 + (y as f64 + 0.5) * vp.dy;
                for (x, (&(w, tag), &d)) in row.iter().zip(drow).enumerate() {
                    if tag & BACK != 0 {
                        if tag == BACK {
                            *back += weight * d;
                        }
                        continue; // nothing, or the back of a face
                    }
                    let sa = vp.x0 + (x as f64 + 0.5) * vp.dx;
                    let (face, [a, b], h0) = &maps[tag as usize];
                    let iw = 1.0 / w as f64;
                    let hx = (a.x * sa + a.y * sb + a.z) * iw + h0[0];
                    let hy = (b.x * sa + b.y * sb + b.z) * iw + h0[1];
                    out.push((
                        self.mesh.element_at_2d(FaceId(*face), [hx, hy]).0,
                        (weight * d) as f32,
                    ));
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn delta_form_factors_sum_to_one_at_64() {
        let (top, side) = delta_form_factors(64);
        let sum: f64 = top.iter().sum::<f64>() + 4.0 * side.iter().sum::<f64>();
        assert!((sum - 1.0).abs() < 1e-9, "sum = {sum}");
        // Not the midpoint rule: the corner pixel of the top face differs from it.
        let d = 2.0 / 64.0;
        let (x, y) = (-1.0 + d / 2.0, -1.0 + d / 2.0);
        let midpoint = d * d / (std::f64::consts::PI * (x * x + y * y + 1.0f64).powi(2));
        assert!((top[0] - midpoint).abs() > 1e-12);
    }

    #[test]
    fn view_maps_invert() {
        let p = Vec3::new(0.3, -0.7, 0.2);
        for k in 0..5 {
            assert!((from_view(k, to_view(k, p)) - p).length() < 1e-15);
        }
    }
}
