//! Validation of raw flags into library configuration.

use crate::args::{CameraArgs, FormFactorArg, SolveOptions, SolverArg};
use anyhow::{bail, Result};
use clap::ValueEnum;
use radiosity::defaults;
use radiosity::formfactor::Method;
use radiosity::geometry::MeshSettings;
use radiosity::pipeline::Config;
use radiosity::scene::{Camera, Scene};
use radiosity::solve::{SolverKind, StopCriteria};
use radiosity::Vec3;
use radiosity_io::scene_file::FileOptions;

pub fn solver_kind(s: SolverArg) -> SolverKind {
    match s {
        SolverArg::Jacobi => SolverKind::Jacobi,
        SolverArg::GaussSeidel => SolverKind::GaussSeidel,
        SolverArg::Series => SolverKind::Series,
        SolverArg::Progressive => SolverKind::Progressive,
        SolverArg::Hierarchical => SolverKind::Hierarchical,
    }
}

fn parse_enum<T: ValueEnum>(s: &str, what: &str) -> Result<T> {
    T::from_str(s, true).map_err(|_| {
        let names: Vec<String> = T::value_variants()
            .iter()
            .filter_map(|v| v.to_possible_value().map(|p| p.get_name().to_string()))
            .collect();
        anyhow::anyhow!(
            "scene file: unknown {what} '{s}'; expected one of {}",
            names.join(", ")
        )
    })
}

pub fn method(o: &SolveOptions, file: &FileOptions) -> Result<Method> {
    let near_field = o
        .near_field
        .unwrap_or(radiosity::formfactor::nearfield::DEFAULT_K);
    if !(near_field.is_finite() && near_field >= 0.0) {
        bail!("--near-field must be a finite number ≥ 0 (0 turns it off), got {near_field}");
    }
    let kind = match (o.form_factors, &file.form_factors) {
        (Some(k), _) => k,
        (None, Some(s)) => parse_enum::<FormFactorArg>(s, "form factor method")?,
        (None, None) => FormFactorArg::Hemicube,
    };
    Ok(match kind {
        FormFactorArg::Hemicube => Method::Hemicube {
            resolution: o
                .hemicube_res
                .or(file.hemicube_res)
                .unwrap_or(defaults::HEMICUBE_RESOLUTION),
            points: o
                .hemicubes_per_axis
                .or(file.hemicubes_per_axis)
                .unwrap_or(defaults::HEMICUBES_PER_AXIS),
            near_field,
        },
        FormFactorArg::Raycast => Method::RayCast {
            samples: o
                .rays_per_pair
                .or(file.rays_per_pair)
                .unwrap_or(defaults::RAYS_PER_PAIR),
            seed: o.seed.or(file.seed).unwrap_or(defaults::SEED),
            near_field,
        },
    })
}

pub fn memory_budget_bytes(gib: f64) -> Result<u64> {
    if !(gib.is_finite() && gib > 0.0) {
        bail!("--memory-budget must be a positive number of GiB, got {gib}");
    }
    Ok((gib * (1u64 << 30) as f64).min(u64::MAX as f64) as u64)
}

/// The library configuration: flags first, then the scene file's options, then the
/// defaults. Flag lengths are in the scene's unit; the file's are in metres.
pub fn solve_config(o: &SolveOptions, metres_per_unit: f64, file: &FileOptions) -> Result<Config> {
    let mesh = match (
        o.max_element_size,
        o.elements,
        file.max_element_size_m,
        file.elements,
    ) {
        (Some(h), _, _, _) => {
            if !(h.is_finite() && h > 0.0) {
                bail!("--max-element-size must be a positive length, got {h}");
            }
            MeshSettings::MaxElementSize(h * metres_per_unit)
        }
        (None, Some(0), _, _) => bail!("--elements must be at least 1"),
        (None, Some(n), _, _) => MeshSettings::TargetElements(n),
        (None, None, Some(h), _) => MeshSettings::MaxElementSize(h),
        (None, None, None, Some(n)) => MeshSettings::TargetElements(n),
        (None, None, None, None) => MeshSettings::TargetElements(defaults::ELEMENTS),
    };
    let solver = match (o.solver, &file.solver) {
        (Some(s), _) => solver_kind(s),
        (None, Some(s)) => solver_kind(parse_enum::<SolverArg>(s, "solver")?),
        (None, None) => SolverKind::Jacobi,
    };
    let max_iterations = o.max_iterations.or(file.max_iterations);
    if max_iterations == Some(0) {
        bail!("--max-iterations must be at least 1");
    }
    let tolerance = o
        .tolerance
        .or(file.tolerance)
        .unwrap_or(defaults::TOLERANCE);
    Ok(Config {
        mesh,
        form_factors: method(o, file)?,
        solver,
        stop: StopCriteria::new(tolerance, max_iterations)?,
        memory_budget: memory_budget_bytes(
            o.memory_budget
                .or(file.memory_budget_gib)
                .unwrap_or(defaults::MEMORY_BUDGET_GIB),
        )?,
        hierarchical_threshold: match o.hr_threshold {
            Some(t) if !(t.is_finite() && t > 0.0) => {
                bail!("--hr-threshold must be a positive radiosity in W/m², got {t}")
            }
            t => t,
        },
    })
}

/// The camera: the scene's first camera (or one framing the scene from −z,
/// [`defaults::camera`]), with any
/// flag overriding its part. Flags are in the scene's unit.
pub fn camera(scene: &Scene, c: &CameraArgs, metres_per_unit: f64) -> Result<Camera> {
    let chosen = match &c.camera {
        Some(name) => match scene.cameras().iter().find(|cam| &cam.name == name) {
            Some(cam) => Some(cam),
            None => {
                let names: Vec<&str> = scene.cameras().iter().map(|c| c.name.as_str()).collect();
                bail!(
                    "--camera {name}: the scene has no camera of that name (it has: {})",
                    if names.is_empty() {
                        "none".to_string()
                    } else {
                        names.join(", ")
                    }
                );
            }
        },
        None => scene.cameras().first(),
    };
    let base = match chosen {
        Some(cam) => cam.clone(),
        None => defaults::camera(scene)?,
    };
    let v = |a: [f64; 3]| Vec3::from_array(a) * metres_per_unit;
    let eye = c.eye.map(v).unwrap_or(base.eye);
    let target = c.target.map(v).unwrap_or(eye + base.forward);
    let up = c.up.map(Vec3::from_array).unwrap_or(base.up);
    let fov = c.fov.unwrap_or(base.fov_degrees);
    let mut cam = Camera::look_at(eye, target, up, fov)?;
    // The film (image size) stays the scene camera's, whatever the flags moved.
    cam.film_px = base.film_px;
    // Name the view actually used: the scene's camera, or what the flags made of it.
    let changed = [
        c.eye.is_some().then_some("--eye"),
        c.target.is_some().then_some("--target"),
        c.up.is_some().then_some("--up"),
        c.fov.is_some().then_some("--fov"),
    ]
    .into_iter()
    .flatten()
    .collect::<Vec<_>>();
    cam.name = if changed.is_empty() {
        base.name
    } else {
        format!("{} with {}", base.name, changed.join(", "))
    };
    Ok(cam)
}
