//! Images of a solution: rasterization with a depth buffer, radiosity interpolated
//! smoothly across each surface, supersampled with a box filter.
//!
//! Pixels hold **radiance** in W/(m² sr): a Lambertian surface of radiosity B has
//! radiance B/π in every direction. The back of a one-sided face is black (it absorbs).
//!
//! The input faces (which share their vertices, so they are watertight) are what is
//! rasterized; each sample finds its element and interpolation weights from its position
//! in the face's subdivision grid ([`Mesh::locate`]), so element T-junctions can neither
//! crack nor leak.

pub mod bake;
pub mod falsecolour;
pub mod raytrace;
pub mod tonemap;

use crate::accel::raster::{clip_near, rasterize_convex, Viewport};
use crate::error::{Error, ErrorKind, Result};
use crate::geometry::{FaceId, Geometry, Mesh};
use crate::math::{Rgb, Vec3, PI};
use crate::scene::Camera;

/// A linear image, row 0 at the top.
#[derive(Clone, Debug, PartialEq)]
pub struct Image {
    /// Columns.
    pub width: usize,
    /// Rows.
    pub height: usize,
    /// Radiance per pixel, W/(m² sr), row-major.
    pub pixels: Vec<Rgb>,
}

impl Image {
    /// Pixel at (x, y).
    pub fn get(&self, x: usize, y: usize) -> Rgb {
        self.pixels[y * self.width + x]
    }
}

/// Image size and anti-aliasing.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RenderSettings {
    /// Width in pixels (≥ 1).
    pub width: usize,
    /// Height in pixels (≥ 1).
    pub height: usize,
    /// Supersampling: `samples × samples` samples per pixel on a regular grid, averaged
    /// (box filter). 1..=16, default 3.
    pub samples: usize,
}

impl RenderSettings {
    /// Checked settings.
    pub fn new(width: usize, height: usize, samples: usize) -> Result<RenderSettings> {
        if width == 0 || height == 0 {
            return Err(Error::new(
                ErrorKind::InvalidConfig,
                format!("image size must be at least 1×1 pixels, got {width}×{height}"),
            ));
        }
        if width > 32768 || height > 32768 {
            return Err(Error::new(
                ErrorKind::InvalidConfig,
                format!("image size {width}×{height} is larger than 32768 pixels a side"),
            ));
        }
        if !(1..=16).contains(&samples) {
            return Err(Error::new(
                ErrorKind::InvalidConfig,
                format!("samples per pixel axis must be 1 to 16, got {samples}"),
            ));
        }
        Ok(RenderSettings {
            width,
            height,
            samples,
        })
    }
}

/// Rasterize the view of `camera` and shade it from per-vertex radiosity (W/m², e.g.
/// [`Mesh::vertex_values`] of the element radiosity).
pub fn render(
    geometry: &Geometry,
    mesh: &Mesh,
    vertex_radiosity: &[Rgb],
    camera: &Camera,
    settings: &RenderSettings,
) -> Image {
    let ss = settings.samples;
    let pixels = shade(geometry, mesh, vertex_radiosity, camera, settings)
        .into_iter()
        .map(|(acc, _)| acc / ((ss * ss) as f64 * PI))
        .collect();
    Image {
        width: settings.width,
        height: settings.height,
        pixels,
    }
}

/// A view of a scalar per-vertex quantity (any unit; e.g. luminance in cd/m² or
/// illuminance in lux), row 0 at the top.
#[derive(Clone, Debug, PartialEq)]
pub struct ScalarImage {
    /// Columns.
    pub width: usize,
    /// Rows.
    pub height: usize,
    /// Per pixel, the mean value over its samples that see the front of a face (in the
    /// unit of the values rendered); 0 where none does.
    pub values: Vec<f64>,
    /// Per pixel, the fraction of its samples that see the front of a face (0..1); the
    /// rest see the background or the back of a one-sided face.
    pub coverage: Vec<f64>,
}

/// Rasterize the view of `camera` as [`render`] does, interpolating a scalar per-vertex
/// value (e.g. [`Mesh::vertex_values`] of per-element luminance) without any conversion.
pub fn render_scalar(
    geometry: &Geometry,
    mesh: &Mesh,
    vertex_values: &[f64],
    camera: &Camera,
    settings: &RenderSettings,
) -> ScalarImage {
    let n = (settings.samples * settings.samples) as f64;
    let (values, coverage) = shade(geometry, mesh, vertex_values, camera, settings)
        .into_iter()
        .map(|(acc, hits)| {
            if hits > 0 {
                (acc / hits as f64, hits as f64 / n)
            } else {
                (0.0, 0.0)
            }
        })
        .unzip();
    ScalarImage {
        width: settings.width,
        height: settings.height,
        values,
        coverage,
    }
}

/// Per pixel: the sum of the per-vertex values interpolated at the samples that see the
/// front of a face, and how many samples did.
fn shade<T>(
    geometry: &Geometry,
    mesh: &Mesh,
    vertex_values: &[T],
    camera: &Camera,
    settings: &RenderSettings,
) -> Vec<(T, u32)>
where
    T: Copy + Default + Send + Sync + std::ops::Add<Output = T> + std::ops::Mul<f64, Output = T>,
{
    let ss = settings.samples;
    let (sw, sh) = (settings.width * ss, settings.height * ss);
    let tx = (camera.fov_degrees.to_radians() * 0.5).tan();
    let ty = tx * settings.height as f64 / settings.width as f64;
    let vp = Viewport {
        width: sw,
        height: sh,
        x0: -tx,
        y0: ty,
        dx: 2.0 * tx / sw as f64,
        dy: -2.0 * ty / sh as f64,
    };
    let near = 1e-6 * geometry.bounds().diagonal().max(1e-300);
    let to_view = |p: Vec3| {
        let d = p - camera.eye;
        Vec3::new(d.dot(camera.right), d.dot(camera.up), d.dot(camera.forward))
    };
    const BACK: u32 = 0x8000_0000;
    let mut buf: Vec<(f64, u32)> = vec![(0.0, u32::MAX); sw * sh];
    let mut view = Vec::with_capacity(8);
    let mut clipped = Vec::with_capacity(8);
    for (fi, face) in geometry.faces.iter().enumerate() {
        view.clear();
        view.extend(
            face.indices()
                .iter()
                .map(|&v| to_view(geometry.positions[v as usize])),
        );
        clip_near(&view, near, &mut clipped);
        if clipped.len() < 3 {
            continue;
        }
        let p0 = geometry.positions[face.indices()[0] as usize];
        let front = face.normal.dot(camera.eye - p0) > 0.0;
        let (tag, bias) = if front && !face.hidden {
            (fi as u32, 1.0)
        } else {
            (fi as u32 | BACK, 1.0 - 1e-7)
        };
        rasterize_convex(&clipped, &vp, |x, y, w| {
            let cell = &mut buf[y * sw + x];
            let w = w * bias;
            if w > cell.0 {
                *cell = (w, tag);
            }
        });
    }
    let shade_row = |(y, out): (usize, &mut [(T, u32)])| {
        for (x, px) in out.iter_mut().enumerate() {
            let mut acc = T::default();
            let mut hits = 0;
            for sy in 0..ss {
                for sx in 0..ss {
                    let (cx, cy) = (x * ss + sx, y * ss + sy);
                    let (w, tag) = buf[cy * sw + cx];
                    if tag == u32::MAX || tag & BACK != 0 {
                        continue;
                    }
                    let ix = vp.x0 + (cx as f64 + 0.5) * vp.dx;
                    let iy = vp.y0 + (cy as f64 + 0.5) * vp.dy;
                    let z = 1.0 / w;
                    let p = camera.eye
                        + camera.right * (ix * z)
                        + camera.up * (iy * z)
                        + camera.forward * z;
                    let loc = mesh.locate(FaceId(tag), p);
                    let mut b = T::default();
                    for k in 0..4 {
                        if loc.weights[k] != 0.0 {
                            b = b + vertex_values[loc.vertices[k] as usize] * loc.weights[k];
                        }
                    }
                    acc = acc + b;
                    hits += 1;
                }
            }
            *px = (acc, hits);
        }
    };
    let mut pixels = vec![(T::default(), 0u32); settings.width * settings.height];
    #[cfg(feature = "parallel")]
    {
        use rayon::prelude::*;
        pixels
            .par_chunks_mut(settings.width)
            .enumerate()
            .for_each(shade_row);
    }
    #[cfg(not(feature = "parallel"))]
    pixels
        .chunks_mut(settings.width)
        .enumerate()
        .for_each(shade_row);
    pixels
}
