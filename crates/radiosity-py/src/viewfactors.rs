//! `radiosity.view_factors`: the view factor matrix between the faces of a mesh given
//! as arrays, as `radiosity viewfactors` computes it, as a SciPy sparse array.

use crate::arrays;
use crate::errors as err;
use crate::work::{self, Pool};
use numpy::PyArray1;
use pyo3::prelude::*;
use radiosity::scene::{FaceDesc, MaterialDesc, ObjectDesc, Scene, SceneDesc};
use radiosity::viewfactor::{self, Occlusion, Options, VisibilityOptions};
use radiosity::{Rgb, SourceLoc, Vec3};

/// View factors between the faces of a mesh: `F[i, j]` is the fraction of the diffuse
/// energy leaving face i that reaches face j directly (dimensionless); `A_i F_ij =
/// A_j F_ji`, and each row of a closed enclosure sums to 1. The same computation as
/// `radiosity viewfactors` (exact contour integrals for close pairs, error-controlled
/// quadrature otherwise, sampled visibility where a face can block another).
///
/// Args:
///     vertices: (n, 3) float, positions in metres.
///     faces: (m, 3) or (m, 4) int, vertex indices of triangles or planar convex quads,
///         counter-clockwise seen from the side that radiates.
///     tolerance: Relative accuracy of each unoccluded entry (default 1e-9).
///     occlusion: `"auto"` (default: sample visibility unless no face can block
///         another), `"always"` or `"never"`.
///     visibility_error: Sample a pair's visibility until the standard error of its
///         visible fraction is below this (default 0.005).
///     max_rays: Most rays per pair for visibility (default 1024).
///     seed: Seed of the visibility samples (default 1; results never depend on
///         `threads`).
///     threads: Worker threads, 1 to 1024 (default None: all cores).
///     errors: Also return the estimated absolute error of every entry.
///
/// Returns:
///     scipy.sparse.csr_array: (m, m), rows and columns the faces in input order; with
///     `errors=True`, a tuple (F, E) of two such arrays of the same pattern.
///
/// Raises:
///     ValueError: an array of the wrong shape or dtype, a NaN, an index out of range
///         (the message names the argument).
///     RadiosityError: a degenerate face, a face that is not planar and convex (split it
///         into triangles), inconsistent winding.
#[pyfunction]
#[pyo3(signature = (vertices, faces, tolerance = None, *, occlusion = None,
    visibility_error = None, max_rays = None, seed = None, threads = None, errors = false))]
#[allow(clippy::too_many_arguments)]
pub fn view_factors<'py>(
    py: Python<'py>,
    vertices: &Bound<'py, PyAny>,
    faces: &Bound<'py, PyAny>,
    tolerance: Option<f64>,
    occlusion: Option<String>,
    visibility_error: Option<f64>,
    max_rays: Option<i64>,
    seed: Option<u64>,
    threads: Option<i64>,
    errors: bool,
) -> PyResult<Bound<'py, PyAny>> {
    let positions = arrays::float_rows::<3>(vertices, "vertices", "x, y, z in metres")?;
    let faces = arrays::faces(faces, "faces", positions.len())?;
    let d = Options::default();
    let options = Options {
        tolerance: tolerance.unwrap_or(d.tolerance),
        occlusion: match occlusion.as_deref() {
            None => d.occlusion,
            Some("auto") => Occlusion::Auto,
            Some("always") => Occlusion::Always,
            Some("never") => Occlusion::Never,
            Some(o) => {
                return Err(err::argument(
                    "occlusion",
                    format!("expected 'auto', 'always' or 'never', got '{o}'"),
                ))
            }
        },
        visibility: VisibilityOptions {
            target_error: visibility_error.unwrap_or(d.visibility.target_error),
            max_samples: match max_rays {
                None => d.visibility.max_samples,
                Some(n) if n >= 1 => n as usize,
                Some(n) => {
                    return Err(err::argument(
                        "max_rays",
                        format!("must be at least 1, got {n}"),
                    ))
                }
            },
            ..d.visibility
        },
        seed: seed.unwrap_or(d.seed),
    };
    let m = faces.len();
    let desc = SceneDesc {
        metres_per_unit: 1.0,
        positions: positions.iter().map(|p| Vec3::from_array(*p)).collect(),
        objects: vec![ObjectDesc {
            name: "mesh".into(),
            faces: faces
                .into_iter()
                .enumerate()
                .map(|(i, vertices)| FaceDesc {
                    vertices,
                    material: 0,
                    source: SourceLoc {
                        file: format!("faces[{i}]"),
                        line: 0,
                    },
                })
                .collect(),
        }],
        materials: vec![MaterialDesc {
            name: "surface".into(),
            reflectance: Rgb::new(0.5, 0.5, 0.5),
            source: SourceLoc {
                file: "faces".into(),
                line: 0,
            },
            ..Default::default()
        }],
        ..Default::default()
    };
    let pool = Pool::new(threads)?;
    let vf = work::run(py, pool, None, move |watch| {
        let scene = Scene::build_geometry(&desc).map_err(err::lib)?;
        let g = scene.geometry();
        if g.faces.len() != m
            || (0..m).any(|f| {
                scene.face_input_index(radiosity::geometry::FaceId(f as u32)) as usize != f
            })
        {
            let f = (0..g.faces.len())
                .map(|k| scene.face_input_index(radiosity::geometry::FaceId(k as u32)) as usize)
                .enumerate()
                .find(|(k, f)| k != f)
                .map_or(m.min(g.faces.len()), |(k, _)| k);
            return Err(err::message(format!(
                "faces[{f}] is not a planar convex polygon, so it would be split and the \
                 matrix would no longer be face to face: give it as triangles"
            )));
        }
        let conflicts = viewfactor::orientation_conflicts(g);
        if let Some(&(a, b)) = conflicts.first() {
            return Err(err::message(format!(
                "inconsistent normals: faces defined at {} and {} share an edge but are wound \
                 the same way along it, so one of them faces the other way ({} such pairs). \
                 View factors depend on which side faces where: fix the winding \
                 (counter-clockwise seen from the side that radiates)",
                scene.face_source(a),
                scene.face_source(b),
                conflicts.len()
            )));
        }
        let (vf, _) =
            viewfactor::compute(g, &options, &|_, _| watch.checkpoint()).map_err(err::lib)?;
        Ok(vf)
    })?;
    let (indptr, indices, values, errs) = vf.csr();
    let sparse = py.import("scipy.sparse")?;
    let n = vf.len();
    let make = |data: Bound<'py, PyAny>| -> PyResult<Bound<'py, PyAny>> {
        let parts = (
            data,
            PyArray1::from_vec(py, indices.iter().map(|&j| j as i64).collect()),
            PyArray1::from_vec(py, indptr.iter().map(|&k| k as i64).collect()),
        );
        sparse.call_method1("csr_array", (parts, (n, n)))
    };
    let f = make(PyArray1::from_slice(py, values).into_any())?;
    if !errors {
        return Ok(f);
    }
    let e = make(PyArray1::from_vec(py, errs.iter().map(|&x| x as f64).collect()).into_any())?;
    Ok((f, e).into_pyobject(py)?.into_any())
}
