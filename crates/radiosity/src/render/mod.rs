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

/// What one sample of a view sees, for [`render_scalar_samples`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Sample {
    /// The background, the back of a one-sided face or a hidden face: no value.
    Background,
    /// The front of a face that emits nothing, and the value interpolated there.
    Surface(f64),
    /// The front of an emitting face, and the value interpolated there.
    Emitter(f64),
}

impl Sample {
    /// The value seen, if any.
    pub fn value(self) -> Option<f64> {
        match self {
            Sample::Background => None,
            Sample::Surface(v) | Sample::Emitter(v) => Some(v),
        }
    }
}

/// A scalar view kept sample by sample (`samples × samples` per pixel), so that what a
/// pixel's samples see can be mapped one by one (a false-colour pixel on an emitter's
/// edge is then a mix of the two colours, not the colour of the mean value).
#[derive(Clone, Debug, PartialEq)]
pub struct ScalarSamples {
    /// Columns.
    pub width: usize,
    /// Rows.
    pub height: usize,
    /// Samples per pixel axis.
    pub samples: usize,
    /// Pixel by pixel (row-major, row 0 at the top), each pixel's `samples²` samples in
    /// a row.
    pub data: Vec<Sample>,
}

impl ScalarSamples {
    /// The samples of pixel (x, y).
    pub fn pixel(&self, x: usize, y: usize) -> &[Sample] {
        let n = self.samples * self.samples;
        let k = (y * self.width + x) * n;
        &self.data[k..k + n]
    }

    /// The values of the samples that see a surface that emits nothing: what a default
    /// colour range or exposure is made from, so that a light does not squeeze the rest
    /// of the view into one end of the scale.
    pub fn surface_values(&self) -> Vec<f64> {
        self.data
            .iter()
            .filter_map(|s| match s {
                Sample::Surface(v) => Some(*v),
                _ => None,
            })
            .collect()
    }

    /// Per pixel, the mean over the samples that see a face and their fraction: what
    /// [`render_scalar`] gives for the same view.
    pub fn to_image(&self) -> ScalarImage {
        let n = (self.samples * self.samples).max(1);
        let (values, coverage) = self
            .data
            .chunks(n)
            .map(|px| {
                let (mut acc, mut hits) = (0.0, 0u32);
                for v in px.iter().filter_map(|s| s.value()) {
                    acc += v;
                    hits += 1;
                }
                if hits > 0 {
                    (acc / hits as f64, hits as f64 / n as f64)
                } else {
                    (0.0, 0.0)
                }
            })
            .unzip();
        ScalarImage {
            width: self.width,
            height: self.height,
            values,
            coverage,
        }
    }
}

/// Rasterize the view of `camera` as [`render_scalar`] does, but keep every sample and
/// whether it lies on an emitter: `emitting_faces[f]` says whether face f emits (one
/// entry per face of `geometry`; faces past its end count as not emitting).
pub fn render_scalar_samples(
    geometry: &Geometry,
    mesh: &Mesh,
    vertex_values: &[f64],
    emitting_faces: &[bool],
    camera: &Camera,
    settings: &RenderSettings,
) -> ScalarSamples {
    let ids = SampleIds::rasterize(geometry, camera, settings);
    let n = settings.samples * settings.samples;
    let mut data = vec![Sample::Background; settings.width * settings.height * n];
    let row = |(y, out): (usize, &mut [Sample])| {
        for (x, px) in out.chunks_mut(n).enumerate() {
            ids.for_each_sample(x, y, |j, hit| {
                if let Some((face, p)) = hit {
                    let v = interpolate(mesh, vertex_values, face, p);
                    px[j] = if emitting_faces.get(face.index()).copied().unwrap_or(false) {
                        Sample::Emitter(v)
                    } else {
                        Sample::Surface(v)
                    };
                }
            });
        }
    };
    for_rows(&mut data, settings.width * n, row);
    ScalarSamples {
        width: settings.width,
        height: settings.height,
        samples: settings.samples,
        data,
    }
}

/// Per pixel of the view of `camera`: whether every one of its samples sees the front of
/// a face that emits nothing — the pixels an automatic exposure is measured on
/// ([`tonemap::auto_exposure`]), leaving out the lights, their edges and the background.
/// `emitting_faces` as for [`render_scalar_samples`].
pub fn surface_pixels(
    geometry: &Geometry,
    emitting_faces: &[bool],
    camera: &Camera,
    settings: &RenderSettings,
) -> Vec<bool> {
    let ids = SampleIds::rasterize(geometry, camera, settings);
    let mut out = vec![false; settings.width * settings.height];
    let row = |(y, out): (usize, &mut [bool])| {
        for (x, px) in out.iter_mut().enumerate() {
            let mut all = true;
            ids.for_each_sample(x, y, |_, hit| {
                all &= hit
                    .is_some_and(|(f, _)| !emitting_faces.get(f.index()).copied().unwrap_or(false));
            });
            *px = all;
        }
    };
    for_rows(&mut out, settings.width, row);
    out
}

/// Run `row` over the rows of `data` (`width` items each), in parallel when the
/// feature is on.
fn for_rows<T: Send>(data: &mut [T], width: usize, row: impl Fn((usize, &mut [T])) + Sync + Send) {
    #[cfg(feature = "parallel")]
    {
        use rayon::prelude::*;
        data.par_chunks_mut(width).enumerate().for_each(row);
    }
    #[cfg(not(feature = "parallel"))]
    data.chunks_mut(width).enumerate().for_each(row);
}

/// The per-vertex value interpolated at point `p` on `face`.
fn interpolate<T>(mesh: &Mesh, vertex_values: &[T], face: FaceId, p: Vec3) -> T
where
    T: Copy + Default + std::ops::Add<Output = T> + std::ops::Mul<f64, Output = T>,
{
    let loc = mesh.locate(face, p);
    let mut b = T::default();
    for k in 0..4 {
        if loc.weights[k] != 0.0 {
            b = b + vertex_values[loc.vertices[k] as usize] * loc.weights[k];
        }
    }
    b
}

/// The depth buffer of a view at sample resolution: per sample, the nearest face's
/// 1/depth and its index, tagged when the camera sees its back (or it is hidden).
struct SampleIds<'a> {
    camera: &'a Camera,
    vp: Viewport,
    samples: usize,
    buf: Vec<(f64, u32)>,
}

impl<'a> SampleIds<'a> {
    const BACK: u32 = 0x8000_0000;
    const NONE: u32 = u32::MAX;

    fn rasterize(
        geometry: &Geometry,
        camera: &'a Camera,
        settings: &RenderSettings,
    ) -> SampleIds<'a> {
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
        let mut buf: Vec<(f64, u32)> = vec![(0.0, Self::NONE); sw * sh];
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
                (fi as u32 | Self::BACK, 1.0 - 1e-7)
            };
            rasterize_convex(&clipped, &vp, |x, y, w| {
                let cell = &mut buf[y * sw + x];
                let w = w * bias;
                if w > cell.0 {
                    *cell = (w, tag);
                }
            });
        }
        SampleIds {
            camera,
            vp,
            samples: ss,
            buf,
        }
    }

    /// Call `f(j, hit)` for the samples j = 0.. of pixel (x, y), row by row: `hit` is the
    /// face whose front the sample sees and the point seen, or None.
    fn for_each_sample(
        &self,
        x: usize,
        y: usize,
        mut f: impl FnMut(usize, Option<(FaceId, Vec3)>),
    ) {
        let (ss, sw, vp, camera) = (self.samples, self.vp.width, &self.vp, self.camera);
        for sy in 0..ss {
            for sx in 0..ss {
                let (cx, cy) = (x * ss + sx, y * ss + sy);
                let (w, tag) = self.buf[cy * sw + cx];
                let hit = if tag == Self::NONE || tag & Self::BACK != 0 {
                    None
                } else {
                    let ix = vp.x0 + (cx as f64 + 0.5) * vp.dx;
                    let iy = vp.y0 + (cy as f64 + 0.5) * vp.dy;
                    let z = 1.0 / w;
                    let p = camera.eye
                        + camera.right * (ix * z)
                        + camera.up * (iy * z)
                        + camera.forward * z;
                    Some((FaceId(tag), p))
                };
                f(sy * ss + sx, hit);
            }
        }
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
    let ids = SampleIds::rasterize(geometry, camera, settings);
    let shade_row = |(y, out): (usize, &mut [(T, u32)])| {
        for (x, px) in out.iter_mut().enumerate() {
            let mut acc = T::default();
            let mut hits = 0;
            ids.for_each_sample(x, y, |_, hit| {
                if let Some((face, p)) = hit {
                    acc = acc + interpolate(mesh, vertex_values, face, p);
                    hits += 1;
                }
            });
            *px = (acc, hits);
        }
    };
    let mut pixels = vec![(T::default(), 0u32); settings.width * settings.height];
    for_rows(&mut pixels, settings.width, shade_row);
    pixels
}
