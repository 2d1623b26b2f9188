//! `radiosity.FormFactors`: a form factor matrix computed once (`form_factors`) and
//! handed to `solve(..., precomputed=ff)` for every variant of a scene that meshes the
//! same way ([`radiosity::pipeline::prepare`], [`radiosity::pipeline::solve_with`]).

use crate::config::{solve_config, SolveArgs};
use crate::errors;
use crate::scene::PyScene;
use crate::work::{self, Pool};
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyTuple};
use radiosity::formfactor::FormFactorMatrix;
use radiosity::pipeline::{self, FormFactorKey, Prepared};
use std::sync::Arc;

/// A form factor matrix F and the key of the mesh and method it was computed for.
///
/// Made by `radiosity.form_factors(scene, ...)`; `radiosity.solve(variant, ...,
/// precomputed=ff)` uses it instead of computing F again, and gives bit for bit what
/// `solve` without it gives, provided the variant meshes to the same elements: its
/// `form_factor_key(variant, ...)` equals `ff.key` (otherwise `solve` raises
/// `RadiosityError`). Reflectance and emission do not enter F, but they grade the default
/// mesh (faces beside bright light get more elements), so a variant can mesh
/// differently; the key, a fingerprint of the mesh actually built, decides.
///
/// Pickles (the matrix as 4-byte floats: n² × 4 bytes), for sending to other processes.
#[pyclass(name = "FormFactors", module = "radiosity", frozen)]
pub struct PyFormFactors {
    pub prepared: Arc<Prepared>,
}

#[pymethods]
impl PyFormFactors {
    /// The key of the mesh and method: `"ELEMENTS-FINGERPRINT"`, as `form_factor_key`
    /// gives it.
    #[getter]
    fn key(&self) -> String {
        self.prepared.key().to_string()
    }

    /// Number of elements: F is elements × elements.
    #[getter]
    fn elements(&self) -> usize {
        self.prepared.key().elements
    }

    /// F itself: an (n, n) float32 array (a copy), `F[i, j]` the fraction of the power
    /// leaving element i that reaches element j directly.
    #[getter]
    fn matrix<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let m = self.prepared.matrix();
        let n = m.len();
        let flat: Vec<f32> = (0..n).flat_map(|i| m.row(i).iter().copied()).collect();
        let a = numpy::PyArray1::from_vec(py, flat);
        a.call_method1("reshape", ((n, n),))
    }

    fn __repr__(&self) -> String {
        format!(
            "<radiosity.FormFactors: {} elements, key {}>",
            self.prepared.key().elements,
            self.prepared.key()
        )
    }

    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        let key = self.prepared.key();
        let m = self.prepared.matrix();
        let mut bytes = Vec::with_capacity(m.len() * m.len() * 4);
        for i in 0..m.len() {
            for x in m.row(i) {
                bytes.extend_from_slice(&x.to_le_bytes());
            }
        }
        let f = py
            .import("radiosity._radiosity")?
            .getattr("_form_factors_from_state")?;
        let args = (key.elements, key.fingerprint, PyBytes::new(py, &bytes)).into_pyobject(py)?;
        PyTuple::new(py, [f, args.into_any()])
    }
}

/// Unpickle form factors (see `FormFactors.__reduce__`).
#[pyfunction]
pub fn _form_factors_from_state(
    elements: usize,
    fingerprint: u64,
    matrix: &[u8],
) -> PyResult<PyFormFactors> {
    let bad =
        || errors::message("not pickled radiosity form factors: the matrix has the wrong size");
    if Some(matrix.len())
        != elements
            .checked_mul(elements)
            .and_then(|x| x.checked_mul(4))
    {
        return Err(bad());
    }
    let data: Vec<f32> = matrix
        .chunks_exact(4)
        .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
        .collect();
    let m = FormFactorMatrix::from_rows(elements, data).map_err(errors::lib)?;
    let key = FormFactorKey {
        elements,
        fingerprint,
    };
    Ok(PyFormFactors {
        prepared: Arc::new(Prepared::new(key, m).map_err(errors::lib)?),
    })
}

/// Run `work` on the engine's thread with the config that `solve` would use for `args`
/// (`solve`'s arguments, so that one dict of settings serves `solve`, `form_factors` and
/// `form_factor_key`; the solver's own, such as `tolerance`, are checked and otherwise
/// unused).
fn with_config<T: Send + 'static>(
    py: Python<'_>,
    scene: &PyScene,
    threads: Option<i64>,
    args: SolveArgs,
    work: impl FnOnce(&radiosity::scene::Scene, &pipeline::Config, &work::Watch) -> radiosity::Result<T>
        + Send
        + 'static,
) -> PyResult<T> {
    let pool = Pool::new(threads)?;
    let data = scene.data.clone();
    work::run(py, pool, None, move |watch| {
        let config = solve_config(&args, &data.scene, &data.options)?;
        work(&data.scene, &config, watch).map_err(errors::lib)
    })
}

/// Mesh a scene and compute its form factor matrix, without solving: what
/// `solve(..., precomputed=...)` reuses for every variant of the scene with the same key
/// (see `FormFactors`).
///
/// Takes `solve`'s arguments (all but `progress`), with its defaults, so that one dict
/// of settings serves both; those of the solver alone (`tolerance`, `max_iterations`,
/// `hr_threshold`) are checked and otherwise unused.
///
/// Returns:
///     FormFactors.
///
/// Raises:
///     RadiosityError: the hierarchical solver is asked for or is the default (it has no
///         matrix), or the matrix exceeds `memory_budget`.
///
/// The GIL is released while the engine works; Ctrl-C stops it (KeyboardInterrupt).
#[pyfunction]
#[pyo3(signature = (scene, elements = None, form_factors = None, solver = None, tolerance = None,
    threads = None, *, max_element_size = None, hemicube_res = None,
    hemicubes_per_axis = None, near_field = None, rays_per_pair = None, seed = None,
    max_iterations = None, memory_budget = None, hr_threshold = None))]
#[allow(clippy::too_many_arguments)]
pub fn form_factors(
    py: Python<'_>,
    scene: &PyScene,
    elements: Option<i64>,
    form_factors: Option<String>,
    solver: Option<String>,
    tolerance: Option<f64>,
    threads: Option<i64>,
    max_element_size: Option<f64>,
    hemicube_res: Option<i64>,
    hemicubes_per_axis: Option<i64>,
    near_field: Option<f64>,
    rays_per_pair: Option<i64>,
    seed: Option<u64>,
    max_iterations: Option<i64>,
    memory_budget: Option<f64>,
    hr_threshold: Option<f64>,
) -> PyResult<PyFormFactors> {
    let args = SolveArgs {
        elements,
        max_element_size,
        form_factors,
        hemicube_res,
        hemicubes_per_axis,
        near_field,
        rays_per_pair,
        seed,
        solver,
        tolerance,
        max_iterations,
        memory_budget,
        hr_threshold,
    };
    let prepared = with_config(py, scene, threads, args, |scene, config, watch| {
        pipeline::prepare(scene, config, watch)
    })?;
    Ok(PyFormFactors {
        prepared: Arc::new(prepared),
    })
}

/// The key of the form factors a solve of `scene` with these settings uses: meshes the
/// scene (quick beside F) and fingerprints the geometry, the elements and the form
/// factor method. Variants with equal keys can share one `form_factors(...)`; the
/// string is `"ELEMENTS-FINGERPRINT"`, the same in every process.
///
/// Takes `solve`'s arguments (all but `progress`), as `form_factors` does.
///
/// Raises:
///     RadiosityError: the hierarchical solver is asked for or is the default.
#[pyfunction]
#[pyo3(signature = (scene, elements = None, form_factors = None, solver = None, tolerance = None,
    threads = None, *, max_element_size = None, hemicube_res = None,
    hemicubes_per_axis = None, near_field = None, rays_per_pair = None, seed = None,
    max_iterations = None, memory_budget = None, hr_threshold = None))]
#[allow(clippy::too_many_arguments)]
pub fn form_factor_key(
    py: Python<'_>,
    scene: &PyScene,
    elements: Option<i64>,
    form_factors: Option<String>,
    solver: Option<String>,
    tolerance: Option<f64>,
    threads: Option<i64>,
    max_element_size: Option<f64>,
    hemicube_res: Option<i64>,
    hemicubes_per_axis: Option<i64>,
    near_field: Option<f64>,
    rays_per_pair: Option<i64>,
    seed: Option<u64>,
    max_iterations: Option<i64>,
    memory_budget: Option<f64>,
    hr_threshold: Option<f64>,
) -> PyResult<String> {
    let args = SolveArgs {
        elements,
        max_element_size,
        form_factors,
        hemicube_res,
        hemicubes_per_axis,
        near_field,
        rays_per_pair,
        seed,
        solver,
        tolerance,
        max_iterations,
        memory_budget,
        hr_threshold,
    };
    with_config(py, scene, threads, args, |scene, config, _| {
        pipeline::form_factor_key(scene, config).map(|k| k.to_string())
    })
}
