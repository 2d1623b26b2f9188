//! Ray-traced images over a radiosity solution, with an optional final gather.
//!
//! Primary rays go through the scene's BVH; what they hit is shaded from the
//! view-independent solution. Pixels hold **radiance** in W/(m² sr), as
//! [`render`](super::render) does, so the two renderers are interchangeable.
//!
//! # Shading
//!
//! * [`Shading::Smooth`]: the radiosity B (W/m²) interpolated from the mesh vertices at the
//!   hit point, radiance B/π — what the rasterizer shows, by rays.
//! * [`Shading::FinalGather`]: one bounce gathered per shading point from the solution
//!   (Reichert 1992; Lischinski et al. 1993), `L = (E + ρ H(x)) / π` with the irradiance
//!   `H(x)` (W/m²) split in two:
//!   - *direct*, from every emitting face g: `M_g F(x → g) V(x, g)`, with `M_g = π L_e`
//!     the emitted exitance, `F` the exact unoccluded point-to-polygon factor (Lambert's
//!     formula, the polygon first clipped to the point's hemisphere) and `V` the visible
//!     fraction of g, from shadow rays to stratified points on g, each weighted by the
//!     point-to-point kernel (so `V` is exact when g is wholly visible or wholly hidden);
//!     plus the luminaires' shadowed direct illuminance at x itself
//!     ([`crate::photometry::direct::illuminance_lux`], in W/m² as the solve takes it);
//!   - *indirect*, the light reflected by the scene: either by cosine-weighted stratified
//!     rays into the solution (each hit contributing `B − E` there), or, with zero rays,
//!     interpolated from values gathered at the mesh vertices: a hemicube at every vertex
//!     (deterministic, free of noise), or in scenes of more than
//!     [`GATHER_HEMICUBE_FACES`] faces [`GATHER_RAYS`] rays from each vertex when a pixel
//!     first needs it, and where an element's vertex values spread by more than
//!     a tenth (`INDIRECT_SPREAD`), as many rays from the shading point itself.
//!
//!   Shadows and the light's falloff are then resolved per pixel, not per element.
//!
//! # Anti-aliasing
//!
//! A box filter over each pixel, as a path tracer's box reconstruction filter: every pixel
//! first traces `samples × samples` rays on a regular grid. Where they all hit one face,
//! the pixel is shaded once, at the mean of their hit points (for smooth fields the pixel
//! mean to second order). Otherwise (an edge) it traces `edge_samples × edge_samples`
//! rays and shades each face it sees once, weighted by the fraction of rays that hit it.
//! Emitting faces seen from the front are covered **analytically**: the area of their
//! projection inside the pixel, times the fraction of the rays aimed inside it that reach
//! them (1 when nothing is in front), since their edges carry the largest contrast of an
//! image. Pixels cut by an emitter's projected edge always take the edge path.
//!
//! Deterministic: jitter comes from a hash of the pixel and sample index, so the image is
//! the same whatever the thread count.

use super::{Image, RenderSettings};
use crate::accel::{Bvh, Ray};
use crate::error::{Error, ErrorKind, Result};
use crate::geometry::polygon::{basis, clip_to_halfspace, point_at};
use crate::geometry::{FaceId, Mesh};
use crate::math::{mix64, Rgb, Vec3, PI};
use crate::scene::{Camera, Scene, Specular};
use crate::solve::Solution;

/// How hit points are shaded.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Shading {
    /// Radiosity interpolated from the mesh vertices, radiance B/π.
    Smooth,
    /// One bounce gathered per shading point (see the module documentation).
    FinalGather(GatherSettings),
}

/// Sample counts of the final gather.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GatherSettings {
    /// Shadow rays per emitting face, per axis of a stratified grid on the face
    /// (`k × k` rays). 1..=32, typical 8 (4 leaves grain in penumbrae: on the `cove`
    /// validation scene 4 gives 2.3 % relative RMSE where 8 and 16 give 2.0 %).
    pub shadow_samples: usize,
    /// Indirect rays per axis of a stratified cosine-weighted grid over the hemisphere
    /// (`k × k` rays); 0 interpolates the solution's indirect irradiance instead (no noise).
    /// 0..=64, typical 0 or 8.
    pub indirect_samples: usize,
    /// With no indirect rays: pixels across the top of the hemicube that gathers the
    /// indirect irradiance at every mesh vertex (even, 2..=4096, typical 64).
    pub hemicube_resolution: usize,
}

impl Default for GatherSettings {
    fn default() -> Self {
        GatherSettings {
            shadow_samples: 8,
            indirect_samples: 0,
            hemicube_resolution: 64,
        }
    }
}

/// Settings of a traced image.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TraceSettings {
    /// Size and base anti-aliasing: `samples × samples` rays per pixel.
    pub image: RenderSettings,
    /// Rays per axis in pixels that see more than one face (`k × k` rays). 1..=64,
    /// typical 16.
    pub edge_samples: usize,
    /// Shading of hit points.
    pub shading: Shading,
}

impl TraceSettings {
    /// Checked settings.
    pub fn new(image: RenderSettings, edge_samples: usize, shading: Shading) -> Result<Self> {
        if !(1..=64).contains(&edge_samples) {
            return Err(Error::new(
                ErrorKind::InvalidConfig,
                format!("edge samples per pixel axis must be 1 to 64, got {edge_samples}"),
            ));
        }
        if let Shading::FinalGather(g) = shading {
            if !(1..=32).contains(&g.shadow_samples) {
                return Err(Error::new(
                    ErrorKind::InvalidConfig,
                    format!(
                        "shadow samples per axis must be 1 to 32, got {}",
                        g.shadow_samples
                    ),
                ));
            }
            if g.indirect_samples > 64 {
                return Err(Error::new(
                    ErrorKind::InvalidConfig,
                    format!(
                        "indirect samples per axis must be 0 to 64, got {}",
                        g.indirect_samples
                    ),
                ));
            }
        }
        Ok(TraceSettings {
            image,
            edge_samples,
            shading,
        })
    }
}

const NONE: u32 = u32::MAX;
/// Mirror and glass bounces followed per path.
const MAX_DEPTH: usize = 8;
/// A vertex whose hemicube sees the backs of faces over more than this form factor is
/// buried (inside or under an object) and not used for interpolation.
const MAX_BACK: f64 = 0.25;
/// Key of a ray that hits the back of a one-sided face (black).
const BACK: u32 = u32::MAX - 1;
/// Scenes of more faces than this gather the indirect irradiance at vertices by rays
/// ([`GATHER_RAYS`] each, when a pixel first needs the vertex) instead of by a hemicube
/// at every vertex up front, whose cost grows with the number of faces (on the curved
/// validation scene, 1 509 faces: render 8.7 s -> 1.4 s, relative RMSE 1.04 -> 1.09 %).
pub const GATHER_HEMICUBE_FACES: usize = 1000;
/// Rays per vertex of the ray gather (a square).
pub const GATHER_RAYS: usize = 256;
/// Rays per axis of the ray gather's stratified grid.
const GATHER_SIDE: usize = GATHER_RAYS.isqrt();
/// Relative spread of the unoccluded direct irradiance over a pixel's hit points beyond
/// which its direct term is averaged over the points rather than taken at their mean.
const AREA_SPREAD: f64 = 0.02;
/// With the indirect irradiance gathered at vertices by rays: relative spread of the
/// values at an element's vertices beyond which a shading point gathers its own
/// ([`GATHER_RAYS`] rays) instead of interpolating them. On the curved validation scene
/// (spheres, a torus and a cone on a floor): 1.05 % -> 0.61 % relative RMSE, render
/// 1.40 -> 1.68 s; 0.05: 0.57 %, 2.3 s; 0.2: 0.76 %.
const INDIRECT_SPREAD: f64 = 0.1;
/// At most this many points per face and pixel for that average.
const AREA_POINTS: usize = 25;

/// The final gather's indirect irradiance at mesh vertices.
enum VertexIndirect {
    /// Every vertex's, by hemicubes.
    Eager(Vec<(Rgb, bool)>),
    /// Each vertex's by rays when first needed, from the elements' `B − E` (W/m²).
    Lazy {
        reflected: Vec<Rgb>,
        cache: Vec<std::sync::OnceLock<(Rgb, bool)>>,
    },
}

struct Emitter {
    face: u32,
    points: Vec<Vec3>,
    normal: Vec3,
    /// Emitted exitance M = π L_e, W/m².
    exitance: Rgb,
}

/// A scene and its solution, ready to be traced from any number of cameras.
pub struct Tracer<'a> {
    scene: &'a Scene,
    mesh: &'a Mesh,
    bvh: Bvh,
    tri_face: Vec<u32>,
    /// The other side of a two-sided face, or `NONE`.
    twin: Vec<u32>,
    emitters: Vec<Emitter>,
    /// Radiosity per mesh vertex, W/m².
    vertex_radiosity: Vec<Rgb>,
    /// Indirect irradiance per mesh vertex, W/m² (final gather without indirect rays),
    /// and whether the vertex is valid (not buried under or inside an object): gathered
    /// by hemicubes for all vertices up front, or by rays for each vertex the first time
    /// a pixel needs it (scenes of many faces).
    vertex_indirect: VertexIndirect,
    shading: Shading,
}

impl<'a> Tracer<'a> {
    /// Prepare to trace `scene` meshed as `mesh` with its `solution` (per element
    /// radiosity and irradiance, W/m²). With [`Shading::FinalGather`] and no indirect
    /// rays this computes the direct irradiance at every element (2 × 2 points each).
    pub fn new(
        scene: &'a Scene,
        mesh: &'a Mesh,
        solution: &Solution,
        shading: Shading,
    ) -> Result<Tracer<'a>> {
        if solution.radiosity.len() != mesh.len() {
            return Err(Error::new(
                ErrorKind::InvalidConfig,
                format!(
                    "solution has {} elements, the mesh {}",
                    solution.radiosity.len(),
                    mesh.len()
                ),
            ));
        }
        let g = scene.geometry();
        let (tris, tri_face) = scene.triangles();
        let bvh = Bvh::build(&tris);
        let nf = g.faces.len();
        let mut twin = vec![NONE; nf];
        for f in 0..nf {
            let fid = FaceId(f as u32);
            if scene.face_is_back_side(fid) && f > 0 {
                twin[f] = (f - 1) as u32;
                twin[f - 1] = f as u32;
            }
        }
        let mut emitters = Vec::new();
        for (f, face) in g.faces.iter().enumerate() {
            let e = scene.face_emission(FaceId(f as u32));
            if !e.is_zero() && !face.hidden {
                emitters.push(Emitter {
                    face: f as u32,
                    points: face
                        .indices()
                        .iter()
                        .map(|&v| g.positions[v as usize])
                        .collect(),
                    normal: face.normal,
                    exitance: e,
                });
            }
        }
        let vertex_radiosity = mesh.vertex_values(&solution.radiosity);
        let mut tracer = Tracer {
            scene,
            mesh,
            bvh,
            tri_face,
            twin,
            emitters,
            vertex_radiosity,
            vertex_indirect: VertexIndirect::Eager(Vec::new()),
            shading,
        };
        if let Shading::FinalGather(gs) = shading {
            if gs.indirect_samples == 0 {
                tracer.vertex_indirect = if g.faces.len() <= GATHER_HEMICUBE_FACES {
                    VertexIndirect::Eager(tracer.vertex_gather(solution, gs.hemicube_resolution)?)
                } else {
                    VertexIndirect::Lazy {
                        reflected: tracer.reflected(solution),
                        cache: (0..mesh.vertices.len())
                            .map(|_| std::sync::OnceLock::new())
                            .collect(),
                    }
                };
            }
        }
        Ok(tracer)
    }

    /// Indirect irradiance at every mesh vertex (W/m²): a hemicube at the vertex gathers
    /// the solution's reflected exitance `B − E` of every element it sees. Exact at the
    /// vertices up to the hemicube's pixels, so interpolating it does not smear shadows
    /// and corners over neighbouring elements as averaging element values would.
    fn vertex_gather(&self, solution: &Solution, resolution: usize) -> Result<Vec<(Rgb, bool)>> {
        let hc = crate::formfactor::hemicube::Hemicube::new(
            self.scene.geometry(),
            self.mesh,
            resolution,
        )?;
        let reflected = self.reflected(solution);
        let nv = self.mesh.vertices.len();
        let one = |v: usize| {
            // A hair inside an element that uses the vertex: at a concave edge the
            // neighbouring face would be seen exactly edge-on from the vertex itself, a
            // value that only the vertex has (the limit from inside the face is what
            // interpolation needs). Where the vertex lies on the line where an object
            // stands on the face, the elements under the object see its inside: the
            // first element whose point is not buried is used.
            let x = self.mesh.vertices[v];
            let mut last = (Rgb::ZERO, false);
            for &e in self.mesh.vertex_element_ids(v) {
                let e = e as usize;
                let (h, back) = hc.gather_at(
                    x + (self.mesh.element_centroid[e] - x) * 1e-4,
                    self.mesh.element_normal[e],
                    self.mesh.element_face[e],
                    v as u64,
                    &reflected,
                );
                last = (h, back <= MAX_BACK);
                if last.1 {
                    break;
                }
            }
            last
        };
        #[cfg(feature = "parallel")]
        let out: Vec<(Rgb, bool)> = {
            use rayon::prelude::*;
            (0..nv).into_par_iter().map(one).collect()
        };
        #[cfg(not(feature = "parallel"))]
        let out: Vec<(Rgb, bool)> = (0..nv).map(one).collect();
        Ok(out)
    }

    /// The reflected exitance `B − E` of every element, W/m².
    fn reflected(&self, solution: &Solution) -> Vec<Rgb> {
        solution
            .radiosity
            .iter()
            .zip(&self.mesh.element_face)
            .map(|(&b, &f)| (b - self.scene.face_emission(f)).map(|c| c.max(0.0)))
            .collect()
    }

    /// The indirect irradiance at mesh vertex `v` (W/m²) and whether it is valid.
    fn vertex_indirect(&self, v: usize) -> (Rgb, bool) {
        match &self.vertex_indirect {
            VertexIndirect::Eager(all) => all[v],
            VertexIndirect::Lazy { reflected, cache } => {
                *cache[v].get_or_init(|| self.vertex_gather_rays(v, reflected))
            }
        }
    }

    /// [`Tracer::vertex_gather`] for one vertex by rays instead of a hemicube: the mean
    /// of `B − E` of the elements that [`GATHER_RAYS`] cosine-weighted, stratified rays
    /// from just inside an element using the vertex hit first (the irradiance, since
    /// `H = ∫ (B/π) cos θ dω`); the vertex is buried where more than [`MAX_BACK`] of them
    /// see backs.
    fn vertex_gather_rays(&self, v: usize, reflected: &[Rgb]) -> (Rgb, bool) {
        let x = self.mesh.vertices[v];
        let side = GATHER_SIDE;
        let mut last = (Rgb::ZERO, false);
        for &e in self.mesh.vertex_element_ids(v) {
            let e = e as usize;
            let f = self.mesh.element_face[e].0;
            let n = self.mesh.element_normal[e];
            let p = x + (self.mesh.element_centroid[e] - x) * 1e-4;
            let (t, b) = basis(n);
            let (mut sum, mut back) = (Rgb::ZERO, 0usize);
            for k in 0..side * side {
                let r = mix64((v as u64) << 20 ^ k as u64 ^ 0x7F4A_7C15);
                let u = ((k % side) as f64 + unit(r)) / side as f64;
                let w = ((k / side) as f64 + unit(mix64(r))) / side as f64;
                let (sr, phi) = (u.sqrt(), 2.0 * PI * w);
                let d = t * (sr * phi.cos()) + b * (sr * phi.sin()) + n * (1.0 - u).max(0.0).sqrt();
                match self.hit(&Ray::new(p, d), f) {
                    (key, y) if key < BACK => {
                        let el = self.mesh.element_at(FaceId(key), y);
                        sum += reflected[el.index()];
                    }
                    (BACK, _) => back += 1,
                    _ => {}
                }
            }
            let k = (side * side) as f64;
            last = (sum / k, back as f64 / k <= MAX_BACK);
            if last.1 {
                break;
            }
        }
        last
    }

    /// Skip rule for rays leaving face `f` (and its twin).
    #[inline]
    fn skips(&self, f: u32, g: u32) -> impl Fn(u32) -> bool + '_ {
        let twin = |x: u32| {
            if x == NONE {
                NONE
            } else {
                self.twin[x as usize]
            }
        };
        let (tf, tg) = (twin(f), twin(g));
        move |p| {
            let h = self.tri_face[p as usize];
            h == f || h == tf || h == g || h == tg
        }
    }

    /// The nearest face a ray hits, the point, and whether the ray sees its front.
    fn hit_any(&self, ray: &Ray, skip_face: u32) -> Option<(u32, Vec3, bool)> {
        let g = self.scene.geometry();
        let skip = self.skips(skip_face, skip_face);
        let h = self.bvh.closest_hit(ray, 0.0, f64::INFINITY, skip)?;
        let f = self.tri_face[h.prim as usize];
        let face = &g.faces[f as usize];
        let p0 = g.positions[face.indices()[0] as usize];
        let dn = ray.direction.dot(face.normal);
        let t = if dn != 0.0 {
            (p0 - ray.origin).dot(face.normal) / dn
        } else {
            0.0
        };
        Some((f, ray.at(t), dn < 0.0))
    }

    /// The face a ray hits and the side it sees: `(key, point)`, key a face id whose
    /// front the ray sees (a two-sided face's twin when it sees the back), [`BACK`] or
    /// [`NONE`].
    fn hit(&self, ray: &Ray, skip_face: u32) -> (u32, Vec3) {
        let (key, p) = match self.hit_any(ray, skip_face) {
            None => (NONE, Vec3::ZERO),
            Some((f, p, true)) => (f, p),
            Some((f, p, false)) if self.twin[f as usize] != NONE => (self.twin[f as usize], p),
            Some((_, p, false)) => (BACK, p),
        };
        if key < BACK && self.scene.geometry().faces[key as usize].hidden {
            return (BACK, p); // no light reaches it
        }
        (key, p)
    }

    /// Radiance arriving along `ray` (W/(m² sr)), following mirrors and glass up to
    /// `MAX_DEPTH` bounces; `throughput` is the product of the specular weights so far
    /// (paths below 1e-4 stop).
    fn trace(&self, ray: &Ray, skip_face: u32, depth: usize, throughput: f64, seed: u64) -> Rgb {
        let Some((f, p, front)) = self.hit_any(ray, skip_face) else {
            return Rgb::ZERO;
        };
        let (face, front) = if !front && self.twin[f as usize] != NONE {
            (self.twin[f as usize], true)
        } else {
            (f, front)
        };
        if self.scene.geometry().faces[face as usize].hidden {
            return Rgb::ZERO; // no light reaches it
        }
        let spec = self.scene.face_specular(FaceId(face));
        let mut out = Rgb::ZERO;
        if front && !matches!(spec, Specular::Dielectric { .. }) {
            out += self.shade(face, p, seed);
        }
        if depth >= MAX_DEPTH || throughput < 1e-4 {
            return out;
        }
        let n = self.scene.geometry().faces[face as usize].normal;
        let d = ray.direction.normalize();
        let next = mix64(seed ^ depth as u64);
        match spec {
            Specular::None => {}
            Specular::Mirror { reflectance } => {
                if front {
                    let w = reflectance.max_channel();
                    let r = d - n * (2.0 * d.dot(n));
                    out += reflectance.mul_rgb(self.trace(
                        &Ray::new(p, r),
                        face,
                        depth + 1,
                        throughput * w,
                        next,
                    ));
                }
            }
            Specular::Dielectric { ior } => {
                // Oriented against the ray; n1 the side the ray comes from.
                let (nn, n1, n2) = if front { (n, 1.0, ior) } else { (-n, ior, 1.0) };
                let cos_i = -d.dot(nn);
                let eta = n1 / n2;
                let sin2_t = eta * eta * (1.0 - cos_i * cos_i).max(0.0);
                let reflect = d + nn * (2.0 * cos_i);
                let fr = if sin2_t >= 1.0 {
                    1.0
                } else {
                    let cos_t = (1.0 - sin2_t).sqrt();
                    let rs = (n1 * cos_i - n2 * cos_t) / (n1 * cos_i + n2 * cos_t);
                    let rp = (n1 * cos_t - n2 * cos_i) / (n1 * cos_t + n2 * cos_i);
                    0.5 * (rs * rs + rp * rp)
                };
                if fr > 0.0 {
                    out += self.trace(
                        &Ray::new(p, reflect),
                        face,
                        depth + 1,
                        throughput * fr,
                        next,
                    ) * fr;
                }
                if fr < 1.0 {
                    let cos_t = (1.0 - sin2_t).sqrt();
                    let t = d * eta + nn * (eta * cos_i - cos_t);
                    out += self.trace(
                        &Ray::new(p, t),
                        face,
                        depth + 1,
                        throughput * (1.0 - fr),
                        mix64(next),
                    ) * (1.0 - fr);
                }
            }
        }
        out
    }

    /// Whether a hit key needs rays traced per sample (mirrors and glass).
    fn is_specular(&self, key: u32) -> bool {
        key < BACK && !self.scene.face_specular(FaceId(key)).is_none()
    }

    /// Radiosity interpolated at point `x` of face `f`, W/m².
    fn radiosity_at(&self, f: u32, x: Vec3) -> Rgb {
        interpolate(self.mesh, &self.vertex_radiosity, f, x)
    }

    /// Direct irradiance at `x` on face `f` from the emitting faces and the luminaires,
    /// W/m², and whether any emitter is partly hidden from `x` (a penumbra, where the
    /// value changes fast).
    fn direct(&self, f: u32, x: Vec3, k: usize, seed: u64) -> (Rgb, bool) {
        let n = self.scene.geometry().faces[f as usize].normal;
        let mut clipped = Vec::with_capacity(8);
        let mut h = Rgb::ZERO;
        if !self.scene.luminaires().is_empty() {
            // Exact at x, with its own shadow rays: the solution's element irradiance
            // (which holds the element's mean direct light) is not used, and the gathered
            // indirect term holds only what surfaces reflect (`B − E`), so nothing counts
            // twice.
            let shadows = crate::photometry::direct::Shadows {
                bvh: &self.bvh,
                tri_face: &self.tri_face,
            };
            h += crate::photometry::direct::irradiance_of_lux(
                crate::photometry::direct::illuminance_lux(
                    self.scene,
                    shadows,
                    x,
                    n,
                    Some(FaceId(f)),
                ),
                self.scene.luminaire_lm_per_w(),
            );
        }
        let mut partial = false;
        for (ei, em) in self.emitters.iter().enumerate() {
            let Some(ff) = self.unoccluded_factor(f, n, x, em, &mut clipped) else {
                continue;
            };
            let points = (0..k * k).map(|s| {
                let (i, j) = (s / k, s % k);
                let r = mix64(seed ^ ((ei as u64) << 40) ^ ((i * k + j) as u64) << 20);
                let u = (i as f64 + unit(r)) / k as f64;
                let v = (j as f64 + unit(mix64(r))) / k as f64;
                point_at(&em.points, u, v)
            });
            let (vis, wsum) =
                self.bvh
                    .weighted_visibility(x, n, em.normal, points, self.skips(f, em.face));
            let v = if wsum > 0.0 { vis / wsum } else { 1.0 };
            partial |= v > 0.0 && v < 1.0;
            h += em.exitance * (ff * v);
        }
        (h, partial)
    }

    /// The exact point-to-polygon factor from `x` (normal `n`) on face `f` to emitter
    /// `em`, ignoring occlusion; `None` where `em` cannot light `x`.
    fn unoccluded_factor(
        &self,
        f: u32,
        n: Vec3,
        x: Vec3,
        em: &Emitter,
        clipped: &mut Vec<Vec3>,
    ) -> Option<f64> {
        if em.face == f || em.face == self.twin[f as usize] {
            return None;
        }
        // Emitters radiate from their front only.
        if (x - em.points[0]).dot(em.normal) <= 0.0 {
            return None;
        }
        clip_to_halfspace(&em.points, x, n, clipped);
        if clipped.len() < 3 {
            return None;
        }
        let ff = crate::formfactor::analytic::point_to_polygon(x, n, clipped);
        (ff > 0.0).then_some(ff)
    }

    /// Unoccluded direct irradiance at `x` on face `f`, summed over channels, W/m².
    fn unoccluded(&self, f: u32, x: Vec3) -> f64 {
        let n = self.scene.geometry().faces[f as usize].normal;
        let mut clipped = Vec::with_capacity(8);
        self.emitters
            .iter()
            .filter_map(|em| {
                self.unoccluded_factor(f, n, x, em, &mut clipped)
                    .map(|ff| em.exitance.sum() * ff)
            })
            .sum()
    }

    /// Indirect irradiance at `x` on face `f`, W/m².
    fn indirect(&self, f: u32, x: Vec3, k: usize, seed: u64) -> Rgb {
        if k == 0 {
            // Interpolate over the valid vertices only: a vertex under an object standing
            // on the face (or above a light hanging just below it) sees the objects' backs,
            // and its value would darken the visible surface around it.
            let loc = self.mesh.locate(FaceId(f), x);
            let (mut sum, mut wsum, mut all) = (Rgb::ZERO, 0.0, Rgb::ZERO);
            let (mut lo, mut hi) = (f64::INFINITY, 0.0f64);
            for k in 0..4 {
                let w = loc.weights[k];
                if w != 0.0 {
                    let (h, valid) = self.vertex_indirect(loc.vertices[k] as usize);
                    all += h * w;
                    if valid {
                        sum += h * w;
                        wsum += w;
                        lo = lo.min(h.sum());
                        hi = hi.max(h.sum());
                    }
                }
            }
            // Gathered by rays, the vertices' values are estimates of GATHER_RAYS rays
            // each: where they disagree, the irradiance is not linear over the element (a
            // concave tessellated surface, a point contact), and as many rays from x
            // itself are no noisier than one vertex and free of the interpolation's bias.
            // (Hemicube values are free of noise, and rays would add it.)
            if wsum > 1e-6
                && matches!(self.vertex_indirect, VertexIndirect::Lazy { .. })
                && hi - lo > INDIRECT_SPREAD * (sum.sum() / wsum)
            {
                return self.indirect(f, x, GATHER_SIDE, seed);
            }
            return if wsum > 1e-6 { sum / wsum } else { all };
        }
        let n = self.scene.geometry().faces[f as usize].normal;
        let (t, b) = basis(n);
        let mut sum = Rgb::ZERO;
        for i in 0..k {
            for j in 0..k {
                let r = mix64(seed ^ 0x5bd1e995 ^ ((i * k + j) as u64) << 24);
                let u = (i as f64 + unit(r)) / k as f64;
                let v = (j as f64 + unit(mix64(r))) / k as f64;
                let (s, phi) = (u.sqrt(), 2.0 * PI * v);
                let d = t * (s * phi.cos()) + b * (s * phi.sin()) + n * (1.0 - u).max(0.0).sqrt();
                let (key, y) = self.hit(&Ray::new(x, d), f);
                if key < BACK {
                    sum += self.radiosity_at(key, y) - self.scene.face_emission(FaceId(key));
                }
            }
        }
        sum / (k * k) as f64
    }

    /// Radiance leaving the front of face `f` at `x`, W/(m² sr).
    fn shade(&self, f: u32, x: Vec3, seed: u64) -> Rgb {
        self.shade_area(f, &[x], seed)
    }

    /// Mean radiance leaving the front of face `f` over the part of a pixel where its
    /// rays hit `points` (all on `f`), W/(m² sr).
    ///
    /// Shaded once at their mean, except for the final gather's direct term where it
    /// changes fast across the pixel: in a penumbra (an emitter partly hidden from the
    /// mean point) or where the unoccluded direct irradiance at the points spreads by more
    /// than [`AREA_SPREAD`] of the pixel's irradiance (beside a light, along the strip a
    /// cove throws on a ceiling). There the direct term is averaged over up to
    /// [`AREA_POINTS`] of the points, as the box filter averages radiance over the pixel.
    /// The indirect term is smooth (interpolated from the mesh) and is taken at the mean.
    fn shade_area(&self, f: u32, points: &[Vec3], seed: u64) -> Rgb {
        let x = points.iter().fold(Vec3::ZERO, |a, &p| a + p) / points.len() as f64;
        match self.shading {
            Shading::Smooth => self.radiosity_at(f, x) / PI,
            Shading::FinalGather(gs) => {
                let rho = self.scene.face_reflectance(FaceId(f));
                let mut h = self.indirect(f, x, gs.indirect_samples, seed);
                if !rho.is_zero() {
                    let (mut direct, partial) = self.direct(f, x, gs.shadow_samples, seed);
                    if points.len() > 1 {
                        let step = points.len().div_ceil(AREA_POINTS);
                        let sample: Vec<Vec3> = points.iter().copied().step_by(step).collect();
                        let refine = partial || {
                            let (mut lo, mut hi) = (f64::INFINITY, 0.0f64);
                            for &p in &sample {
                                let e = self.unoccluded(f, p);
                                lo = lo.min(e);
                                hi = hi.max(e);
                            }
                            hi - lo > AREA_SPREAD * (direct.sum() + h.sum())
                        };
                        if refine {
                            direct = Rgb::ZERO;
                            for (i, &p) in sample.iter().enumerate() {
                                direct += self
                                    .direct(f, p, gs.shadow_samples, mix64(seed ^ (i as u64 + 1)))
                                    .0;
                            }
                            direct = direct / sample.len() as f64;
                        }
                    }
                    h += direct;
                }
                (self.scene.face_emission(FaceId(f)) + rho.mul_rgb(h)) / PI
            }
        }
    }

    /// Radiance for a hit key.
    fn shade_key(&self, key: u32, x: Vec3, seed: u64) -> Rgb {
        if key >= BACK {
            Rgb::ZERO
        } else {
            self.shade(key, x, seed)
        }
    }

    /// Trace the view of `camera`.
    pub fn render(&self, camera: &Camera, settings: &TraceSettings) -> Image {
        self.render_on(camera, settings, &crate::distribute::Single)
    }

    /// [`Tracer::render`] over the ranks of `comm` (collective): each rank traces one
    /// band of rows (rank r rows `h r / N .. h (r + 1) / N`; every pixel is seeded by its
    /// own coordinates), and one all-gather gives every rank the whole image, the same
    /// bits as one process's.
    pub fn render_on(
        &self,
        camera: &Camera,
        settings: &TraceSettings,
        comm: &dyn crate::distribute::Communicator,
    ) -> Image {
        let (w, h) = (settings.image.width, settings.image.height);
        let tx = (camera.fov_degrees.to_radians() * 0.5).tan();
        let ty = tx * h as f64 / w as f64;
        let view = View {
            camera,
            tx,
            ty,
            width: w as f64,
            height: h as f64,
        };
        let projected = self.project_emitters(&view);
        // What the rays through the pixel corners hit (shared by neighbouring pixels):
        // with the grid inside, an edge is missed only by slivers under a third of a pixel.
        let mut corners = vec![NONE; (w + 1) * (h + 1)];
        let corner_row = |(py, out): (usize, &mut [u32])| {
            for (px, o) in out.iter_mut().enumerate() {
                *o = self.hit(&view.ray(px as f64, py as f64), NONE).0;
            }
        };
        #[cfg(feature = "parallel")]
        {
            use rayon::prelude::*;
            corners
                .par_chunks_mut(w + 1)
                .enumerate()
                .for_each(corner_row);
        }
        #[cfg(not(feature = "parallel"))]
        corners.chunks_mut(w + 1).enumerate().for_each(corner_row);
        let corners = &corners;
        let row = |(py, out): (usize, &mut [Rgb])| {
            for (px, o) in out.iter_mut().enumerate() {
                *o = self.pixel(&view, &projected, corners, settings, px, py);
            }
        };
        let (ranks, rank) = (comm.size(), comm.rank());
        let band = |r: usize| h * r / ranks;
        let (y0, y1) = (band(rank), band(rank + 1));
        let mut pixels = vec![Rgb::ZERO; w * (y1 - y0)];
        let row = |(k, out): (usize, &mut [Rgb])| row((y0 + k, out));
        if w > 0 {
            #[cfg(feature = "parallel")]
            {
                use rayon::prelude::*;
                pixels.par_chunks_mut(w).enumerate().for_each(row);
            }
            #[cfg(not(feature = "parallel"))]
            pixels.chunks_mut(w).enumerate().for_each(row);
        }
        if ranks > 1 {
            let local: Vec<f64> = pixels.iter().flat_map(|p| p.0).collect();
            let counts: Vec<usize> = (0..ranks)
                .map(|r| 3 * w * (band(r + 1) - band(r)))
                .collect();
            let mut all = vec![0.0; 3 * w * h];
            comm.all_gather_into(&local, &counts, &mut all);
            pixels = all
                .chunks_exact(3)
                .map(|c| Rgb([c[0], c[1], c[2]]))
                .collect();
        }
        Image {
            width: w,
            height: h,
            pixels,
        }
    }

    /// Front-facing emitters projected to pixel coordinates (x right, y down).
    fn project_emitters(&self, view: &View) -> Vec<Projected> {
        let cam = view.camera;
        let near = 1e-9 * self.scene.bounds().diagonal().max(1e-300);
        let mut out = Vec::new();
        let mut vs = Vec::new();
        let mut clipped = Vec::new();
        for em in &self.emitters {
            if (cam.eye - em.points[0]).dot(em.normal) <= 0.0 {
                continue;
            }
            vs.clear();
            vs.extend(em.points.iter().map(|&p| {
                let d = p - cam.eye;
                Vec3::new(d.dot(cam.right), d.dot(cam.up), d.dot(cam.forward))
            }));
            clip_to_halfspace(&vs, Vec3::new(0.0, 0.0, near), Vec3::Z, &mut clipped);
            if clipped.len() < 3 {
                continue;
            }
            let poly: Vec<[f64; 2]> = clipped
                .iter()
                .map(|p| {
                    [
                        (p.x / p.z + view.tx) / (2.0 * view.tx) * view.width,
                        (view.ty - p.y / p.z) / (2.0 * view.ty) * view.height,
                    ]
                })
                .collect();
            let mut lo = [f64::INFINITY; 2];
            let mut hi = [f64::NEG_INFINITY; 2];
            for p in &poly {
                for c in 0..2 {
                    lo[c] = lo[c].min(p[c]);
                    hi[c] = hi[c].max(p[c]);
                }
            }
            let sign = if area2(&poly) >= 0.0 { 1.0 } else { -1.0 };
            out.push(Projected {
                face: em.face,
                poly,
                lo,
                hi,
                sign,
            });
        }
        out
    }

    fn pixel(
        &self,
        view: &View,
        projected: &[Projected],
        corners: &[u32],
        settings: &TraceSettings,
        px: usize,
        py: usize,
    ) -> Rgb {
        let seed = mix64(((py as u64) << 32) | px as u64);
        // Emitters whose projection meets this pixel, and their exact coverage.
        let mut cover: Vec<(usize, f64)> = Vec::new();
        let mut edge = false;
        for (i, p) in projected.iter().enumerate() {
            if p.hi[0] <= px as f64
                || p.lo[0] >= (px + 1) as f64
                || p.hi[1] <= py as f64
                || p.lo[1] >= (py + 1) as f64
            {
                continue;
            }
            let a = clip_area(&p.poly, px as f64, py as f64);
            if a > 0.0 {
                cover.push((i, a));
                if a < 1.0 - 1e-12 {
                    edge = true;
                }
            }
        }
        let s = settings.image.samples;
        if !edge {
            let mut first = NONE;
            let mut points = Vec::with_capacity(s * s);
            let mut same = true;
            for k in 0..s * s {
                let (sx, sy) = grid_point(px, py, k, s);
                let (key, p) = self.hit(&view.ray(sx, sy), NONE);
                if k == 0 {
                    first = key;
                } else if key != first {
                    same = false;
                    break;
                }
                points.push(p);
            }
            let stride = settings.image.width + 1;
            same &= [
                py * stride + px,
                py * stride + px + 1,
                (py + 1) * stride + px,
                (py + 1) * stride + px + 1,
            ]
            .iter()
            .all(|&c| corners[c] == first);
            if same {
                if self.is_specular(first) {
                    let mut acc = Rgb::ZERO;
                    for k in 0..s * s {
                        let (sx, sy) = grid_point(px, py, k, s);
                        acc += self.trace(&view.ray(sx, sy), NONE, 0, 1.0, mix64(seed ^ k as u64));
                    }
                    return acc / (s * s) as f64;
                }
                return if first >= BACK {
                    Rgb::ZERO
                } else {
                    self.shade_area(first, &points, seed)
                };
            }
        }
        // Edge pixel: finer samples, one shading per face seen.
        let e = settings.edge_samples;
        let mut groups: Vec<(u32, usize, Vec3)> = Vec::new();
        let mut inside = vec![0usize; cover.len()];
        let mut keys = Vec::with_capacity(e * e);
        let mut hits = Vec::with_capacity(e * e);
        for k in 0..e * e {
            let (sx, sy) = grid_point(px, py, k, e);
            for (c, &(i, _)) in cover.iter().enumerate() {
                if projected[i].contains(sx, sy) {
                    inside[c] += 1;
                }
            }
            let (key, p) = self.hit(&view.ray(sx, sy), NONE);
            keys.push(key);
            hits.push(p);
            match groups.iter_mut().find(|g| g.0 == key) {
                Some(g) => {
                    g.1 += 1;
                    g.2 += p;
                }
                None => groups.push((key, 1, p)),
            }
        }
        let mut value = Rgb::ZERO;
        let mut covered = 0.0;
        for (c, &(i, a)) in cover.iter().enumerate() {
            let face = projected[i].face;
            let hits = groups.iter().find(|g| g.0 == face);
            let (w, x) = match hits {
                Some(g) if inside[c] > 0 => (
                    a * (g.1 as f64 / inside[c] as f64).min(1.0),
                    g.2 / g.1 as f64,
                ),
                Some(g) => (a, g.2 / g.1 as f64),
                None if inside[c] == 0 => {
                    // A sliver no sample reached: shade at its centroid, assumed visible.
                    let poly = clip_poly(&projected[i].poly, px as f64, py as f64);
                    let (cx, cy) = centroid(&poly);
                    let (key, p) = self.hit(&view.ray(cx, cy), NONE);
                    if key == face {
                        (a, p)
                    } else {
                        (0.0, Vec3::ZERO)
                    }
                }
                None => (0.0, Vec3::ZERO),
            };
            if w > 0.0 {
                value += self.shade(face, x, seed) * w;
                covered += w;
            }
        }
        let analytic = |key: u32| cover.iter().any(|&(i, _)| projected[i].face == key);
        let rest: usize = groups.iter().filter(|g| !analytic(g.0)).map(|g| g.1).sum();
        let remaining = (1.0 - covered).max(0.0);
        if rest > 0 {
            for g in groups.iter().filter(|g| !analytic(g.0)) {
                let w = remaining * g.1 as f64 / rest as f64;
                let v = if self.is_specular(g.0) {
                    // Mirrors and glass: every sample's own path, averaged.
                    let mut acc = Rgb::ZERO;
                    for (k, _) in keys.iter().enumerate().filter(|(_, &key)| key == g.0) {
                        let (sx, sy) = grid_point(px, py, k, e);
                        let ray = view.ray(sx, sy);
                        acc += self.trace(&ray, NONE, 0, 1.0, mix64(seed ^ k as u64));
                    }
                    acc / g.1 as f64
                } else if g.0 >= BACK {
                    Rgb::ZERO
                } else {
                    let points: Vec<Vec3> = keys
                        .iter()
                        .zip(&hits)
                        .filter(|(&key, _)| key == g.0)
                        .map(|(_, &p)| p)
                        .collect();
                    self.shade_area(g.0, &points, seed)
                };
                value += v * w;
            }
        } else if remaining > 1e-9 {
            // The part outside the emitters was missed by every sample: look for points
            // there on a finer grid (no rays needed to test them) and trace a few.
            let m = 32;
            let outside: Vec<(f64, f64)> = (0..m * m)
                .map(|k| grid_point(px, py, k, m))
                .filter(|&(sx, sy)| !cover.iter().any(|&(i, _)| projected[i].contains(sx, sy)))
                .collect();
            let step = outside.len().div_ceil(16).max(1);
            let mut found: Vec<(u32, usize, Vec3)> = Vec::new();
            let mut n = 0usize;
            for &(sx, sy) in outside.iter().step_by(step) {
                let (key, p) = self.hit(&view.ray(sx, sy), NONE);
                match found.iter_mut().find(|g| g.0 == key) {
                    Some(g) => {
                        g.1 += 1;
                        g.2 += p;
                    }
                    None => found.push((key, 1, p)),
                }
                n += 1;
            }
            // (With none found the rest is under 1/1024 of the pixel and left dark.)
            for g in &found {
                let w = remaining * g.1 as f64 / n as f64;
                value += self.shade_key(g.0, g.2 / g.1 as f64, seed) * w;
            }
        }
        value
    }
}

/// Centre of cell `k` (row-major) of an `n × n` grid over pixel (px, py), in pixel
/// coordinates.
#[inline]
fn grid_point(px: usize, py: usize, k: usize, n: usize) -> (f64, f64) {
    (
        px as f64 + ((k % n) as f64 + 0.5) / n as f64,
        py as f64 + ((k / n) as f64 + 0.5) / n as f64,
    )
}

/// Interpolate per-vertex values at point `x` of face `f`.
fn interpolate(mesh: &Mesh, vertex: &[Rgb], f: u32, x: Vec3) -> Rgb {
    let loc = mesh.locate(FaceId(f), x);
    let mut b = Rgb::ZERO;
    for k in 0..4 {
        if loc.weights[k] != 0.0 {
            b += vertex[loc.vertices[k] as usize] * loc.weights[k];
        }
    }
    b
}

/// A uniform number in [0, 1) from a hash.
#[inline]
fn unit(r: u64) -> f64 {
    (r >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

struct View<'c> {
    camera: &'c Camera,
    tx: f64,
    ty: f64,
    width: f64,
    height: f64,
}

impl View<'_> {
    /// The primary ray through pixel coordinates (x right, y down, pixel units).
    fn ray(&self, x: f64, y: f64) -> Ray {
        let c = self.camera;
        let ix = -self.tx + x * 2.0 * self.tx / self.width;
        let iy = self.ty - y * 2.0 * self.ty / self.height;
        Ray::new(c.eye, c.forward + c.right * ix + c.up * iy)
    }
}

struct Projected {
    face: u32,
    poly: Vec<[f64; 2]>,
    lo: [f64; 2],
    hi: [f64; 2],
    /// Orientation of `poly` (+1 counter-clockwise in x-right, y-down coordinates).
    sign: f64,
}

impl Projected {
    fn contains(&self, x: f64, y: f64) -> bool {
        let n = self.poly.len();
        (0..n).all(|i| {
            let a = self.poly[i];
            let b = self.poly[(i + 1) % n];
            ((b[0] - a[0]) * (y - a[1]) - (b[1] - a[1]) * (x - a[0])) * self.sign >= 0.0
        })
    }
}

/// Twice the signed area of a 2D polygon.
fn area2(p: &[[f64; 2]]) -> f64 {
    let n = p.len();
    (0..n)
        .map(|i| {
            let (a, b) = (p[i], p[(i + 1) % n]);
            a[0] * b[1] - a[1] * b[0]
        })
        .sum()
}

/// A convex polygon clipped to the pixel square `[x, x+1] × [y, y+1]`.
fn clip_poly(poly: &[[f64; 2]], x: f64, y: f64) -> Vec<[f64; 2]> {
    let mut cur = poly.to_vec();
    let mut next = Vec::with_capacity(cur.len() + 4);
    // (axis, bound, keep >= bound?)
    for (axis, bound, keep_above) in [
        (0, x, true),
        (0, x + 1.0, false),
        (1, y, true),
        (1, y + 1.0, false),
    ] {
        next.clear();
        let n = cur.len();
        for i in 0..n {
            let a = cur[i];
            let b = cur[(i + 1) % n];
            let da = if keep_above {
                a[axis] - bound
            } else {
                bound - a[axis]
            };
            let db = if keep_above {
                b[axis] - bound
            } else {
                bound - b[axis]
            };
            if da >= 0.0 {
                next.push(a);
            }
            if (da >= 0.0) != (db >= 0.0) {
                let t = da / (da - db);
                next.push([a[0] + (b[0] - a[0]) * t, a[1] + (b[1] - a[1]) * t]);
            }
        }
        std::mem::swap(&mut cur, &mut next);
        if cur.len() < 3 {
            return Vec::new();
        }
    }
    cur
}

/// Area of a convex polygon inside the unit pixel at (x, y), in pixels (0..=1).
fn clip_area(poly: &[[f64; 2]], x: f64, y: f64) -> f64 {
    let c = clip_poly(poly, x, y);
    if c.len() < 3 {
        0.0
    } else {
        (0.5 * area2(&c).abs()).min(1.0)
    }
}

/// Vertex mean of a polygon (inside it, for a convex one).
fn centroid(p: &[[f64; 2]]) -> (f64, f64) {
    let n = p.len().max(1) as f64;
    (
        p.iter().map(|q| q[0]).sum::<f64>() / n,
        p.iter().map(|q| q[1]).sum::<f64>() / n,
    )
}
