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
//! Parameters: `resolution` — pixels across the top face (even, 2..=4096; typical
//! 64–256; the cost per row grows as resolution²).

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
/// Inverse of [`to_view`].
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
        if resolution < 2 || resolution > 4096 || resolution % 2 != 0 {
            return Err(Error::new(
                ErrorKind::InvalidConfig,
                format!("hemicube resolution must be an even number from 2 to 4096, got {resolution}"),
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
        })
    }
    /// Pixels across the top face.
    pub fn resolution(&self) -> usize {
        self.resolution
    }
}

const NONE: u32 = u32::MAX;

impl FormFactor for Hemicube<'_> {
    fn row(&self, i: ElementId, out: &mut [f32]) {
        out.fill(0.0);
        let n = self.resolution;
        let h = n / 2;
        let c = self.mesh.element_centroid[i.index()];
        let nrm = self.mesh.element_normal[i.index()];
        let own = self.mesh.element_face[i.index()];
        let (u, v) = basis(nrm);
        let d = 2.0 / n as f64;
        let vps = [
            Viewport { width: n, height: n, x0: -1.0, y0: -1.0, dx: d, dy: d },
            Viewport { width: n, height: h, x0: -1.0, y0: 0.0, dx: d, dy: d },
        ];
        // Item buffers: (w = 1/depth, face | back-face flag in the top bit).
        let mut bufs: Vec<Vec<(f64, u32)>> = (0..5)
            .map(|k| vec![(0.0, NONE); if k == 0 { n * n } else { n * h }])
            .collect();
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
            let front = face.normal.dot(c - p0) > 0.0;
            let tag = if front { fi as u32 } else { fi as u32 | 0x8000_0000 };
            let bias = if front { 1.0 } else { 1.0 - 1e-7 };
            for (k, buf) in bufs.iter_mut().enumerate() {
                view.clear();
                view.extend(clipped.iter().map(|&p| to_view(k, p)));
                clip_near(&view, self.near, &mut near);
                if near.len() < 3 {
                    continue;
                }
                let vp = &vps[(k > 0) as usize];
                rasterize_convex(&near, vp, |x, y, w| {
                    let cell = &mut buf[y * vp.width + x];
                    let w = w * bias;
                    if w > cell.0 {
                        *cell = (w, tag);
                    }
                });
            }
        }
        for (k, buf) in bufs.iter().enumerate() {
            let vp = &vps[(k > 0) as usize];
            let dff = if k == 0 { &self.top } else { &self.side };
            for (pix, &(w, tag)) in buf.iter().enumerate() {
                if tag & 0x8000_0000 != 0 {
                    continue; // nothing, or the back of a face
                }
                let (x, y) = (pix % vp.width, pix / vp.width);
                let sa = vp.x0 + (x as f64 + 0.5) * vp.dx;
                let sb = vp.y0 + (y as f64 + 0.5) * vp.dy;
                let f = from_view(k, Vec3::new(sa / w, sb / w, 1.0 / w));
                let world = c + u * f.x + v * f.y + nrm * f.z;
                let loc = self.mesh.locate(FaceId(tag), world);
                out[loc.element.index()] += dff[pix] as f32;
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
