//! A priori grading of the mesh by the direct light: faces across which the light of the
//! emitters changes fast get more elements along that direction.
//!
//! A uniform mesh spends its elements by area, but the error of a piecewise-constant
//! solution grows with how much the radiosity changes across an element. Where it changes
//! most is known before any solve: beside the emitters, where the direct irradiance falls
//! off over centimetres (the wall behind a cove light, a baffle, the ceiling above it; the
//! walls next to a ceiling panel). For every face this module samples the unoccluded
//! direct radiosity `ρ E_direct` (summed over channels, W/m²) on an
//! [`SAMPLES`] × [`SAMPLES`] grid of its unit square (the parameterisation of
//! [`point_at`]) and measures its total variation along each of the face's two grid
//! directions. Divided by [`STEP`] × the scene's mean emitted exitance, that is the number
//! of segments the light asks for along the direction ([`Geometry::light_steps`]);
//! [`crate::geometry::Mesh::build`] meshes each direction at the larger of that and the
//! uniform count, but at most [`crate::geometry::mesh::MAX_GRADING`] times the uniform
//! count, and keeps the total at the requested number of elements by coarsening the rest.
//!
//! This is the a priori half of adaptive meshing (in the spirit of the light-driven
//! meshes of Heckbert 1992 and Lischinski, Tampieri & Greenberg 1992, without their
//! discontinuity lines): occlusion is ignored, so a face in a shadow may be refined in
//! vain. A target count fixes the uniform mesh and the grading adds to it (up to twice
//! the target in all; see [`crate::geometry::Mesh::build`]): taking the graded elements
//! from the rest of the scene instead made the scenes lit through openings worse.
//!
//! Measured on the validation suite at 4 000 elements (`validation/README.md`): on
//! `cove` the relative RMSE of the default render falls from 4.44 % to 2.78 % (6 191
//! elements; a uniform mesh of 16 000 gives 3.0 %), `two_rooms` from 1.95 % to 1.80 %,
//! the others within 0.1 point. [`STEP`] was chosen on `cove` (0.03 to 0.3 give 2.7 to
//! 3.3 % there); [`crate::geometry::mesh::MAX_GRADING`] likewise (2 to 5: 2.8 to 3.1 %).

use crate::geometry::polygon::{clip_to_halfspace, point_at};
use crate::geometry::{FaceId, Geometry};
use crate::math::Vec3;
use crate::scene::Scene;

/// Samples per direction of a face's unit square.
pub const SAMPLES: usize = 8;

/// The change of direct radiosity, as a fraction of the scene's mean emitted exitance
/// (emitted power over the area of all faces that get elements), that one segment may
/// carry before the light asks for another.
pub const STEP: f64 = 0.1;

/// Faces × emitting faces above which no grading is computed (each pair costs
/// [`SAMPLES`]² exact point-to-polygon factors).
pub const MAX_PAIRS: usize = 2_000_000;

struct Emitter {
    face: usize,
    points: Vec<Vec3>,
    normal: Vec3,
    /// Emitted exitance per channel, W/m².
    exitance: [f64; 3],
}

/// Per face, the segments the direct light asks for along the face's `u` and `v` grid
/// directions (0: none); empty where the scene has no emitters or grading is too costly.
pub(crate) fn light_steps(scene: &Scene) -> Vec<[f64; 2]> {
    let g = scene.geometry();
    let mut emitters = Vec::new();
    let mut emitted = 0.0;
    for (f, face) in g.faces.iter().enumerate() {
        let m = scene.face_emission(FaceId(f as u32));
        if m.is_zero() || face.hidden {
            continue;
        }
        emitted += m.sum() * face.area;
        let (p, k) = g.face_points(FaceId(f as u32));
        emitters.push(Emitter {
            face: f,
            points: p[..k].to_vec(),
            normal: face.normal,
            exitance: m.0,
        });
    }
    let area: f64 = g.faces.iter().filter(|f| !f.hidden).map(|f| f.area).sum();
    if emitters.is_empty()
        || !(emitted > 0.0 && area > 0.0)
        || g.faces.len().saturating_mul(emitters.len()) > MAX_PAIRS
    {
        return Vec::new();
    }
    let unit = STEP * emitted / area;
    let one = |f: usize| face_steps(scene, g, f, &emitters).map(|[a, b]| [a / unit, b / unit]);
    #[cfg(feature = "parallel")]
    let steps: Vec<[f64; 2]> = {
        use rayon::prelude::*;
        (0..g.faces.len())
            .into_par_iter()
            .map(|f| one(f).unwrap_or([0.0; 2]))
            .collect()
    };
    #[cfg(not(feature = "parallel"))]
    let steps: Vec<[f64; 2]> = (0..g.faces.len())
        .map(|f| one(f).unwrap_or([0.0; 2]))
        .collect();
    steps
}

/// Total variation of the unoccluded direct radiosity (W/m², summed over channels) across
/// face `f` along its `u` and `v` directions; `None` for faces that reflect nothing, emit,
/// or get no elements.
fn face_steps(scene: &Scene, g: &Geometry, f: usize, emitters: &[Emitter]) -> Option<[f64; 2]> {
    let face = &g.faces[f];
    let fid = FaceId(f as u32);
    let rho = scene.face_reflectance(fid);
    if face.hidden || rho.max_channel() <= 0.0 || !scene.face_emission(fid).is_zero() {
        return None;
    }
    let (p, k) = g.face_points(fid);
    let pts = &p[..k];
    let n = face.normal;
    let mut clipped = Vec::with_capacity(8);
    let mut b = [[0.0f64; SAMPLES]; SAMPLES];
    for (i, row) in b.iter_mut().enumerate() {
        for (j, value) in row.iter_mut().enumerate() {
            let u = (i as f64 + 0.5) / SAMPLES as f64;
            let v = (j as f64 + 0.5) / SAMPLES as f64;
            let x = point_at(pts, u, v);
            let mut sum = 0.0;
            for em in emitters {
                if em.face == f || (x - em.points[0]).dot(em.normal) <= 0.0 {
                    continue;
                }
                clip_to_halfspace(&em.points, x, n, &mut clipped);
                if clipped.len() < 3 {
                    continue;
                }
                let ff = crate::formfactor::analytic::point_to_polygon(x, n, &clipped);
                sum += ff
                    * (rho.0[0] * em.exitance[0]
                        + rho.0[1] * em.exitance[1]
                        + rho.0[2] * em.exitance[2]);
            }
            *value = sum;
        }
    }
    // Variation over the SAMPLES − 1 gaps between cell centres, scaled to the whole face.
    let scale = SAMPLES as f64 / (SAMPLES - 1) as f64 / SAMPLES as f64;
    let (mut tu, mut tv) = (0.0, 0.0);
    for i in 0..SAMPLES {
        for j in 0..SAMPLES - 1 {
            tu += (b[j + 1][i] - b[j][i]).abs();
            tv += (b[i][j + 1] - b[i][j]).abs();
        }
    }
    Some([tu * scale, tv * scale])
}
