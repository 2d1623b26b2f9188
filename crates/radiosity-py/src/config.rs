//! Solve settings from keyword arguments: an argument given, else the scene file's
//! option, else the default (`radiosity::defaults`), in the same order and with the same
//! checks as the command line's `crates/radiosity-cli/src/config.rs`, whose flags these
//! arguments mirror. Lengths are in metres.

use crate::errors::argument;
use pyo3::prelude::*;
use radiosity::defaults;
use radiosity::formfactor::Method;
use radiosity::geometry::MeshSettings;
use radiosity::pipeline::{self, Config};
use radiosity::scene::Scene;
use radiosity::solve::{SolverKind, StopCriteria};
use radiosity_io::scene_file::FileOptions;

/// The solve arguments of `solve` and `Solver`, each `None` when left out.
#[derive(Clone, Debug, Default)]
pub struct SolveArgs {
    pub elements: Option<i64>,
    pub max_element_size: Option<f64>,
    pub form_factors: Option<String>,
    pub hemicube_res: Option<i64>,
    pub hemicubes_per_axis: Option<i64>,
    pub near_field: Option<f64>,
    pub rays_per_pair: Option<i64>,
    pub seed: Option<u64>,
    pub solver: Option<String>,
    pub tolerance: Option<f64>,
    pub max_iterations: Option<i64>,
    pub memory_budget: Option<f64>,
    pub hr_threshold: Option<f64>,
}

const FORM_FACTORS: [(&str, bool); 2] = [("hemicube", true), ("raycast", false)];

const SOLVERS: [(&str, SolverKind); 5] = [
    ("jacobi", SolverKind::Jacobi),
    ("gauss-seidel", SolverKind::GaussSeidel),
    ("series", SolverKind::Series),
    ("progressive", SolverKind::Progressive),
    ("hierarchical", SolverKind::Hierarchical),
];

/// A solver by its command-line name (case-insensitive, `_` for `-` accepted).
fn solver_kind(name: &str, what: &str) -> PyResult<SolverKind> {
    let n = name.to_ascii_lowercase().replace('_', "-");
    SOLVERS
        .iter()
        .find(|(s, _)| *s == n)
        .map(|(_, k)| *k)
        .ok_or_else(|| {
            let names: Vec<&str> = SOLVERS.iter().map(|(s, _)| *s).collect();
            argument(
                what,
                format!(
                    "unknown solver '{name}'; expected one of {}",
                    names.join(", ")
                ),
            )
        })
}

/// True for the hemicube, false for ray casting.
fn is_hemicube(name: &str, what: &str) -> PyResult<bool> {
    let n = name.to_ascii_lowercase();
    FORM_FACTORS
        .iter()
        .find(|(s, _)| *s == n)
        .map(|(_, h)| *h)
        .ok_or_else(|| {
            argument(
                what,
                format!("unknown form factor method '{name}'; expected one of hemicube, raycast"),
            )
        })
}

/// A count argument: a whole number ≥ 1.
fn count(name: &str, v: Option<i64>) -> PyResult<Option<usize>> {
    match v {
        None => Ok(None),
        Some(n) if n >= 1 => Ok(Some(n as usize)),
        Some(n) => Err(argument(name, format!("must be at least 1, got {n}"))),
    }
}

/// The library configuration of `a` for `scene`, whose file set `file`; the solver is
/// [`pipeline::default_solver`]'s when neither names one.
pub fn solve_config(a: &SolveArgs, scene: &Scene, file: &FileOptions) -> PyResult<Config> {
    let elements = count("elements", a.elements)?;
    let mesh = match (
        a.max_element_size,
        elements,
        file.max_element_size_m,
        file.elements,
    ) {
        (Some(_), Some(_), _, _) => {
            return Err(argument(
                "max_element_size",
                "give max_element_size or elements, not both",
            ))
        }
        (Some(h), None, _, _) => {
            if !(h.is_finite() && h > 0.0) {
                return Err(argument(
                    "max_element_size",
                    format!("must be a positive length in metres, got {h}"),
                ));
            }
            MeshSettings::MaxElementSize(h)
        }
        (None, Some(n), _, _) => MeshSettings::TargetElements(n),
        (None, None, Some(h), _) => MeshSettings::MaxElementSize(h),
        (None, None, None, Some(n)) => MeshSettings::TargetElements(n),
        (None, None, None, None) => MeshSettings::TargetElements(defaults::ELEMENTS),
    };
    let near_field = a
        .near_field
        .unwrap_or(radiosity::formfactor::nearfield::DEFAULT_K);
    if !(near_field.is_finite() && near_field >= 0.0) {
        return Err(argument(
            "near_field",
            format!("must be a finite number ≥ 0 (0 turns it off), got {near_field}"),
        ));
    }
    let hemicube = match (&a.form_factors, &file.form_factors) {
        (Some(k), _) => is_hemicube(k, "form_factors")?,
        (None, Some(k)) => is_hemicube(k, "the scene file's form_factors")?,
        (None, None) => matches!(Config::default().form_factors, Method::Hemicube { .. }),
    };
    let form_factors = if hemicube {
        Method::Hemicube {
            resolution: count("hemicube_res", a.hemicube_res)?
                .or(file.hemicube_res)
                .unwrap_or(defaults::HEMICUBE_RESOLUTION),
            points: count("hemicubes_per_axis", a.hemicubes_per_axis)?
                .or(file.hemicubes_per_axis)
                .unwrap_or(defaults::HEMICUBES_PER_AXIS),
            near_field,
        }
    } else {
        Method::RayCast {
            samples: count("rays_per_pair", a.rays_per_pair)?
                .or(file.rays_per_pair)
                .unwrap_or(defaults::RAYS_PER_PAIR),
            seed: a.seed.or(file.seed).unwrap_or(defaults::SEED),
            near_field,
        }
    };
    let max_iterations = count("max_iterations", a.max_iterations)?.or(file.max_iterations);
    let tolerance = a
        .tolerance
        .or(file.tolerance)
        .unwrap_or(defaults::TOLERANCE);
    if !(tolerance.is_finite() && tolerance > 0.0) {
        return Err(argument(
            "tolerance",
            format!("must be a positive fraction of the emitted power, got {tolerance}"),
        ));
    }
    let gib = a
        .memory_budget
        .or(file.memory_budget_gib)
        .unwrap_or(defaults::MEMORY_BUDGET_GIB);
    if !(gib.is_finite() && gib > 0.0) {
        return Err(argument(
            "memory_budget",
            format!("must be a positive number of GiB, got {gib}"),
        ));
    }
    let memory_budget = (gib * (1u64 << 30) as f64).min(u64::MAX as f64) as u64;
    if let Some(t) = a.hr_threshold {
        if !(t.is_finite() && t > 0.0) {
            return Err(argument(
                "hr_threshold",
                format!("must be a positive radiosity in W/m², got {t}"),
            ));
        }
    }
    let solver = match (&a.solver, &file.solver) {
        (Some(s), _) => solver_kind(s, "solver")?,
        (None, Some(s)) => solver_kind(s, "the scene file's solver")?,
        (None, None) => {
            pipeline::default_solver(scene, mesh, memory_budget).map_err(crate::errors::lib)?
        }
    };
    Ok(Config {
        mesh,
        form_factors,
        solver,
        stop: StopCriteria::new(tolerance, max_iterations).map_err(crate::errors::lib)?,
        memory_budget,
        hierarchical_threshold: a.hr_threshold,
    })
}
