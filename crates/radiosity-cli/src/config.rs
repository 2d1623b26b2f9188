//! Validation of raw flags into library configuration.

use crate::args::{CameraArgs, FormFactorArg, SolveOptions, SolverArg};
use anyhow::{bail, Result};
use radiosity::formfactor::Method;
use radiosity::geometry::MeshSettings;
use radiosity::pipeline::Config;
use radiosity::scene::{Camera, Scene};
use radiosity::solve::{SolverKind, StopCriteria};
use radiosity::Vec3;

pub const DEFAULT_ELEMENTS: usize = 4000;

pub fn solver_kind(s: SolverArg) -> SolverKind {
    match s {
        SolverArg::Jacobi => SolverKind::Jacobi,
        SolverArg::GaussSeidel => SolverKind::GaussSeidel,
        SolverArg::Series => SolverKind::Series,
        SolverArg::Progressive => SolverKind::Progressive,
    }
}

pub fn method(o: &SolveOptions) -> Result<Method> {
    if !(o.near_field.is_finite() && o.near_field >= 0.0) {
        bail!(
            "--near-field must be a finite number ≥ 0 (0 turns it off), got {}",
            o.near_field
        );
    }
    Ok(match o.form_factors {
        FormFactorArg::Hemicube => Method::Hemicube {
            resolution: o.hemicube_res,
            points: o.hemicubes_per_axis,
            near_field: o.near_field,
        },
        FormFactorArg::Raycast => Method::RayCast {
            samples: o.rays_per_pair,
            seed: o.seed,
        },
    })
}

pub fn memory_budget_bytes(gib: f64) -> Result<u64> {
    if !(gib.is_finite() && gib > 0.0) {
        bail!("--memory-budget must be a positive number of GiB, got {gib}");
    }
    Ok((gib * (1u64 << 30) as f64).min(u64::MAX as f64) as u64)
}

/// The library configuration from the flags; lengths are in the scene's unit.
pub fn solve_config(o: &SolveOptions, metres_per_unit: f64) -> Result<Config> {
    let mesh = match (o.max_element_size, o.elements) {
        (Some(h), _) => {
            if !(h.is_finite() && h > 0.0) {
                bail!("--max-element-size must be a positive length, got {h}");
            }
            MeshSettings::MaxElementSize(h * metres_per_unit)
        }
        (None, Some(0)) => bail!("--elements must be at least 1"),
        (None, Some(n)) => MeshSettings::TargetElements(n),
        (None, None) => MeshSettings::TargetElements(DEFAULT_ELEMENTS),
    };
    let solver = solver_kind(o.solver);
    if o.max_iterations == Some(0) {
        bail!("--max-iterations must be at least 1");
    }
    let max_iterations = o.max_iterations;
    Ok(Config {
        mesh,
        form_factors: method(o)?,
        solver,
        stop: StopCriteria::new(o.tolerance, max_iterations)?,
        memory_budget: memory_budget_bytes(o.memory_budget)?,
    })
}

/// The camera: the scene's first camera (or one framing the scene from −z), with any
/// flag overriding its part. Flags are in the scene's unit.
pub fn camera(scene: &Scene, c: &CameraArgs, metres_per_unit: f64) -> Result<Camera> {
    let base = match scene.cameras().first() {
        Some(cam) => cam.clone(),
        None => {
            let b = scene.bounds();
            let centre = b.center();
            let ext = b.extent();
            let fov: f64 = 40.0;
            let dist = 0.5 * ext.x.max(ext.y) / (fov.to_radians() * 0.5).tan() + 0.5 * ext.z;
            Camera::look_at(centre - Vec3::Z * dist * 1.1, centre, Vec3::Y, fov)?
        }
    };
    let v = |a: [f64; 3]| Vec3::from_array(a) * metres_per_unit;
    let eye = c.eye.map(v).unwrap_or(base.eye);
    let target = c.target.map(v).unwrap_or(eye + base.forward);
    let up = c.up.map(Vec3::from_array).unwrap_or(base.up);
    let fov = c.fov.unwrap_or(base.fov_degrees);
    let mut cam = Camera::look_at(eye, target, up, fov)?;
    cam.name = base.name;
    Ok(cam)
}
