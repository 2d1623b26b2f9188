//! Python bindings of the radiosity engine: the extension module `radiosity._radiosity`,
//! re-exported by the pure-Python package `radiosity` (`python/radiosity/`).
//!
//! The crate converts types and nothing more: scenes come from `radiosity-io`'s parsers
//! or from numpy arrays as a [`radiosity::scene::SceneDesc`], solves are
//! [`radiosity::pipeline::solve`], images are the library's renderers, view factors are
//! [`radiosity::viewfactor::compute`]. Defaults are [`radiosity::defaults`], the same
//! ones the command line reads. Long work runs off the interpreter ([`work`]): the GIL is
//! released, Ctrl-C stops it, and exceptions raised in a progress callback propagate.

mod arrays;
mod config;
mod errors;
mod files;
mod render;
mod reuse;
mod scene;
mod solution;
mod solver;
mod viewfactors;
mod work;

use pyo3::prelude::*;

/// The defaults of every optional argument, as the command line has them (from the
/// library's `radiosity::defaults` and the types that carry their own).
#[pyfunction]
fn _defaults(py: Python<'_>) -> PyResult<Bound<'_, pyo3::types::PyDict>> {
    use pyo3::types::PyDict;
    use radiosity::defaults as d;
    let gather = radiosity::render::raytrace::GatherSettings::default();
    let vf = radiosity::viewfactor::Options::default();
    let out = PyDict::new(py);
    out.set_item("elements", d::ELEMENTS)?;
    out.set_item(
        "form_factors",
        radiosity::pipeline::Config::default().form_factors.name(),
    )?;
    out.set_item("hemicube_res", d::HEMICUBE_RESOLUTION)?;
    out.set_item("hemicubes_per_axis", d::HEMICUBES_PER_AXIS)?;
    out.set_item("near_field", radiosity::formfactor::nearfield::DEFAULT_K)?;
    out.set_item("rays_per_pair", d::RAYS_PER_PAIR)?;
    out.set_item("seed", d::SEED)?;
    out.set_item("tolerance", d::TOLERANCE)?;
    out.set_item("memory_budget", d::MEMORY_BUDGET_GIB)?;
    out.set_item(
        "hierarchical_above_elements",
        radiosity::pipeline::HIERARCHICAL_ABOVE_ELEMENTS,
    )?;
    out.set_item(
        "hierarchical_above_faces",
        radiosity::pipeline::HIERARCHICAL_ABOVE_FACES,
    )?;
    out.set_item("max_threads", d::MAX_THREADS)?;
    out.set_item("width", d::IMAGE_WIDTH)?;
    out.set_item("height", d::IMAGE_HEIGHT)?;
    out.set_item("samples", d::SAMPLES)?;
    out.set_item("edge_samples", d::EDGE_SAMPLES)?;
    out.set_item("shadow_samples", gather.shadow_samples)?;
    out.set_item("indirect_samples", gather.indirect_samples)?;
    out.set_item("gather_resolution", gather.hemicube_resolution)?;
    // The command line's PNG exposure is automatic: the EV that puts the log-average
    // luminance of the lit surfaces at this key.
    out.set_item("exposure", "auto")?;
    out.set_item(
        "auto_exposure_key",
        radiosity::render::tonemap::AUTO_EXPOSURE_KEY,
    )?;
    out.set_item(
        "tone_map",
        radiosity::render::tonemap::ToneMap::default().name(),
    )?;
    out.set_item("framing_fov", d::FRAMING_FOV_DEGREES)?;
    out.set_item("view_factor_tolerance", vf.tolerance)?;
    out.set_item("visibility_error", vf.visibility.target_error)?;
    out.set_item("max_rays", vf.visibility.max_samples)?;
    out.set_item("view_factor_seed", vf.seed)?;
    Ok(out)
}

#[pymodule]
fn _radiosity(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("RadiosityError", py.get_type::<errors::RadiosityError>())?;
    m.add(
        "RadiosityWarning",
        py.get_type::<errors::RadiosityWarning>(),
    )?;
    m.add_function(wrap_pyfunction!(_defaults, m)?)?;
    m.add_class::<scene::PyScene>()?;
    m.add_function(wrap_pyfunction!(scene::load, m)?)?;
    m.add_function(wrap_pyfunction!(scene::cornell_box, m)?)?;
    m.add_function(wrap_pyfunction!(scene::_scene_from_state, m)?)?;
    m.add_class::<solution::PySolution>()?;
    m.add_function(wrap_pyfunction!(solution::solve, m)?)?;
    m.add_function(wrap_pyfunction!(solution::load_solution, m)?)?;
    m.add_function(wrap_pyfunction!(solution::_solution_from_state, m)?)?;
    m.add_class::<solver::PySolver>()?;
    m.add_class::<solver::PyProgress>()?;
    m.add_function(wrap_pyfunction!(render::render, m)?)?;
    m.add_function(wrap_pyfunction!(render::_png, m)?)?;
    m.add_class::<render::PyExactImage>()?;
    m.add_function(wrap_pyfunction!(viewfactors::view_factors, m)?)?;
    m.add_class::<reuse::PyFormFactors>()?;
    m.add_function(wrap_pyfunction!(reuse::form_factors, m)?)?;
    m.add_function(wrap_pyfunction!(reuse::form_factor_key, m)?)?;
    m.add_function(wrap_pyfunction!(reuse::_form_factors_from_state, m)?)?;
    Ok(())
}
