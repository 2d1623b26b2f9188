//! Solvers of the radiosity system `b_i = e_i + ρ_i Σ_j F_ij b_j` (per RGB channel).
//!
//! * [`jacobi::Jacobi`] — gathering sweeps on the previous iterate (parallel,
//!   deterministic).
//! * [`gauss_seidel::GaussSeidel`] — gathering sweeps in place (sequential).
//! * [`series::NeumannSeries`] — `b = e + (ρF)e + (ρF)²e + …`, one bounce per step, each
//!   bounce's term exposed (started from `b = e`, Jacobi computes exactly these partial
//!   sums).
//! * [`progressive::Progressive`] — progressive refinement (Southwell shooting): the
//!   element with the most unshot power shoots it; works on a stored matrix or on rows
//!   computed when needed, so F never has to be stored.
//!
//! Every solver exposes [`Solver::step`], returning [`Progress`], and keeps its state in
//! its own arrays (never on the geometry). The caller decides when to stop, redraw or
//! checkpoint; [`run`] is the usual loop.
//!
//! **Residual**: `Σ_i A_i |e_i + ρ_i (F b)_i − b_i| / Σ_i A_i e_i`, a fraction of the
//! emitted power, the largest over the channels. Progressive refinement reports its
//! unshot power `Σ_i A_i Δb_i / Σ_i A_i e_i` the same way.

pub mod gauss_seidel;
pub mod hierarchical;
pub mod jacobi;
pub mod progressive;
pub mod series;

use crate::error::{Error, ErrorKind, Result};
use crate::formfactor::{FormFactor, FormFactorMatrix};
use crate::geometry::{ElementId, Mesh};
use crate::math::Rgb;
use crate::scene::Scene;

/// The per-element data of the linear system.
#[derive(Clone, Debug, PartialEq)]
pub struct System {
    /// Element areas, m².
    pub area: Vec<f64>,
    /// Element reflectance ρ, 0..1 per channel.
    pub reflectance: Vec<Rgb>,
    /// Emitted exitance e (π × emitted radiance), W/m² per channel.
    pub emission: Vec<Rgb>,
}

impl System {
    /// The system of a meshed scene.
    pub fn new(scene: &Scene, mesh: &Mesh) -> System {
        System {
            area: mesh.element_area.clone(),
            reflectance: mesh
                .element_face
                .iter()
                .map(|&f| scene.face_reflectance(f))
                .collect(),
            emission: mesh
                .element_face
                .iter()
                .map(|&f| scene.face_emission(f))
                .collect(),
        }
    }
    /// Number of elements.
    pub fn len(&self) -> usize {
        self.area.len()
    }
    /// True when there are no elements.
    pub fn is_empty(&self) -> bool {
        self.area.is_empty()
    }
    /// Emitted power `Σ A_i e_i`, W per channel.
    pub fn emitted_power(&self) -> Rgb {
        self.power(&self.emission)
    }
    /// `Σ A_i x_i` for per-element values x in W/m²: a power in W.
    pub fn power(&self, x: &[Rgb]) -> Rgb {
        let mut p = Rgb::ZERO;
        for (a, v) in self.area.iter().zip(x) {
            p += *v * *a;
        }
        p
    }
    /// `Σ A_i |x_i|` as a fraction of the emitted power, largest channel.
    pub fn fraction_of_emitted(&self, x: &[Rgb]) -> f64 {
        let mut p = Rgb::ZERO;
        for (a, v) in self.area.iter().zip(x) {
            p += v.abs() * *a;
        }
        let e = self.emitted_power();
        (0..3)
            .map(|c| if e.0[c] > 0.0 { p.0[c] / e.0[c] } else { 0.0 })
            .fold(0.0, f64::max)
    }
}

/// How a solver gets at F: a stored matrix, or rows computed on demand.
#[derive(Clone, Copy)]
pub enum Transport<'a> {
    /// A stored dense matrix.
    Matrix(&'a FormFactorMatrix),
    /// Rows computed when needed (only progressive refinement accepts this).
    Rows(&'a dyn FormFactor),
    /// A stored matrix transposed in place: its row i is column i of F (`F_ji` for all
    /// j), what shooting from i needs, read contiguously (only progressive refinement).
    Transposed(&'a FormFactorMatrix),
}

impl Transport<'_> {
    /// Row i of F into `out`.
    pub fn row_into(&self, i: usize, out: &mut Vec<f32>, n: usize) {
        match self {
            Transport::Matrix(m) => {
                out.clear();
                out.extend_from_slice(m.row(i));
            }
            Transport::Rows(ff) => {
                out.resize(n, 0.0);
                ff.row(ElementId(i as u32), out);
            }
            Transport::Transposed(t) => {
                // Row i of the transpose is column i of F: transpose back.
                out.clear();
                out.extend((0..n).map(|j| t.get(j, i)));
            }
        }
    }
}

/// `Σ_j row_j b_j`, summed in order (f64 accumulation).
#[inline]
pub(crate) fn row_dot(row: &[f32], b: &[Rgb]) -> Rgb {
    let mut acc = [0.0f64; 3];
    for (fij, bj) in row.iter().zip(b) {
        let w = *fij as f64;
        acc[0] += w * bj.0[0];
        acc[1] += w * bj.0[1];
        acc[2] += w * bj.0[2];
    }
    Rgb(acc)
}

/// `g = F b` on a stored matrix: parallel over rows, each row summed in order, so the
/// result does not depend on the number of threads.
pub fn multiply(f: &FormFactorMatrix, b: &[Rgb], g: &mut [Rgb]) {
    let row = |(i, gi): (usize, &mut Rgb)| *gi = row_dot(f.row(i), b);
    #[cfg(feature = "parallel")]
    {
        use rayon::prelude::*;
        g.par_iter_mut().enumerate().for_each(row);
    }
    #[cfg(not(feature = "parallel"))]
    g.iter_mut().enumerate().for_each(row);
}

/// What one step achieved.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Progress {
    /// Steps taken so far (sweeps, bounces or shots).
    pub iteration: usize,
    /// Residual (or unshot power) after this step, as a fraction of emitted power.
    pub residual: f64,
}

/// The result of a solve, per element.
#[derive(Clone, Debug, PartialEq)]
pub struct Solution {
    /// Radiosity b (exitance: emitted + reflected), W/m² per channel.
    pub radiosity: Vec<Rgb>,
    /// Irradiance H gathered from the other elements (`b = e + ρ H`), W/m² per channel.
    pub irradiance: Vec<Rgb>,
}

/// An iterative solver.
pub trait Solver {
    /// Do one unit of work (a sweep, a bounce, a shot) and report the residual after it.
    fn step(&mut self) -> Progress;
    /// The current radiosity, W/m².
    fn radiosity(&self) -> &[Rgb];
    /// The current solution (radiosity and the irradiance consistent with it).
    fn solution(&self) -> Solution;
    /// The residual of the current state (fraction of emitted power).
    fn residual(&self) -> f64;
    /// Step limit when none is given: 10 000 for the gathering solvers (sweeps or
    /// bounces), 1000 shots per element for progressive refinement.
    fn default_max_steps(&self) -> usize {
        10_000
    }
}

/// Which solver.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SolverKind {
    /// [`jacobi::Jacobi`].
    Jacobi,
    /// [`gauss_seidel::GaussSeidel`].
    GaussSeidel,
    /// [`series::NeumannSeries`].
    Series,
    /// [`progressive::Progressive`].
    Progressive,
    /// [`hierarchical::Hierarchical`]: its own elements and links, no form factor
    /// matrix; run by [`crate::pipeline::solve`].
    Hierarchical,
}

impl SolverKind {
    /// The name used on the command line.
    pub fn name(self) -> &'static str {
        match self {
            SolverKind::Jacobi => "jacobi",
            SolverKind::GaussSeidel => "gauss-seidel",
            SolverKind::Series => "series",
            SolverKind::Progressive => "progressive",
            SolverKind::Hierarchical => "hierarchical",
        }
    }
    /// Whether the solver needs the matrix stored.
    pub fn needs_matrix(self) -> bool {
        !matches!(self, SolverKind::Progressive | SolverKind::Hierarchical)
    }
}

/// When to stop.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StopCriteria {
    /// Stop when the residual falls below this fraction of emitted power (default 1e-4).
    pub tolerance: f64,
    /// Stop after this many steps at most (sweeps, bounces or shots); `None` for the
    /// solver's default ([`Solver::default_max_steps`]).
    pub max_iterations: Option<usize>,
}

impl StopCriteria {
    /// Checked criteria.
    pub fn new(tolerance: f64, max_iterations: Option<usize>) -> Result<StopCriteria> {
        if !(tolerance.is_finite() && tolerance > 0.0) {
            return Err(Error::new(
                ErrorKind::InvalidConfig,
                format!("tolerance must be a positive fraction of emitted power, got {tolerance}"),
            ));
        }
        Ok(StopCriteria {
            tolerance,
            max_iterations,
        })
    }
}

/// Build a solver over a transport. Gathering solvers need a stored matrix.
pub fn make_solver<'a>(
    kind: SolverKind,
    system: &'a System,
    transport: Transport<'a>,
) -> Result<Box<dyn Solver + 'a>> {
    let matrix = match transport {
        Transport::Matrix(m) => Some(m),
        Transport::Rows(_) | Transport::Transposed(_) => None,
    };
    let need = |name: &str| {
        matrix.ok_or_else(|| {
            Error::new(
                ErrorKind::MemoryBudget,
                format!(
                    "the {name} solver needs the form factor matrix stored, and it does not fit \
                     the memory budget; use --solver progressive (which computes rows as it \
                     shoots) or raise --memory-budget"
                ),
            )
        })
    };
    Ok(match kind {
        SolverKind::Jacobi => Box::new(jacobi::Jacobi::new(system, need("jacobi")?)),
        SolverKind::GaussSeidel => Box::new(gauss_seidel::GaussSeidel::new(
            system,
            need("gauss-seidel")?,
        )),
        SolverKind::Series => Box::new(series::NeumannSeries::new(system, need("series")?)),
        SolverKind::Progressive => Box::new(progressive::Progressive::new(system, transport)),
        SolverKind::Hierarchical => {
            return Err(Error::new(
                ErrorKind::InvalidConfig,
                "the hierarchical solver builds its own elements and links: run it through \
                 pipeline::solve",
            ))
        }
    })
}

/// Step until the residual is below the tolerance or the iteration limit is reached,
/// calling `on_step` after every step. Returns the residual history.
pub fn run(
    solver: &mut dyn Solver,
    stop: StopCriteria,
    mut on_step: impl FnMut(&Progress),
) -> Vec<Progress> {
    let mut history = Vec::new();
    if solver.residual() < stop.tolerance {
        return history;
    }
    let limit = stop
        .max_iterations
        .unwrap_or_else(|| solver.default_max_steps());
    for _ in 0..limit {
        let p = solver.step();
        on_step(&p);
        history.push(p);
        if p.residual < stop.tolerance {
            break;
        }
    }
    history
}

/// Where the emitted power went, W per channel.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct EnergyBalance {
    /// `Σ A_i e_i`.
    pub emitted: Rgb,
    /// `Σ A_i (1 − ρ_i) H_i`.
    pub absorbed: Rgb,
    /// `Σ A_i b_i (1 − Σ_j F_ij)`: what F delivers to no element (it leaves the scene or
    /// is absorbed by the back of a one-sided face).
    pub undelivered: Rgb,
    /// `max_c |emitted − absorbed − undelivered| / emitted`. **Not a physics check**: it
    /// is an identity of the solve, `Σ_ij B_j (A_j F_ji − A_i F_ij) − Σ_i A_i r_i`, so the
    /// residual for a reciprocal F and a signed reciprocity error for the hemicube; a
    /// wrong but reciprocal F passes it. [`crate::selfcheck`] is the physics check.
    pub check_error: f64,
}

/// The reciprocity/residual check of a solution (see [`EnergyBalance`]), given the row
/// sums of F.
pub fn energy_balance(system: &System, solution: &Solution, row_sums: &[f64]) -> EnergyBalance {
    let mut absorbed = Rgb::ZERO;
    let mut undelivered = Rgb::ZERO;
    for (i, &rs) in row_sums.iter().enumerate().take(system.len()) {
        let a = system.area[i];
        absorbed += (Rgb::ONE - system.reflectance[i]).mul_rgb(solution.irradiance[i]) * a;
        undelivered += solution.radiosity[i] * (a * (1.0 - rs));
    }
    EnergyBalance::new(system.emitted_power(), absorbed, undelivered)
}

impl EnergyBalance {
    /// The balance of these powers (W per channel), with its check error.
    pub fn new(emitted: Rgb, absorbed: Rgb, undelivered: Rgb) -> EnergyBalance {
        let check_error = (0..3)
            .map(|c| {
                if emitted.0[c] > 0.0 {
                    (emitted.0[c] - absorbed.0[c] - undelivered.0[c]).abs() / emitted.0[c]
                } else {
                    0.0
                }
            })
            .fold(0.0, f64::max);
        EnergyBalance {
            emitted,
            absorbed,
            undelivered,
            check_error,
        }
    }
}

/// The state the two gathering sweeps share: the iterate `b`, its gathered irradiance
/// `g = F b`, and the residual of `b`.
pub(crate) struct GatherState<'a> {
    pub(crate) system: &'a System,
    pub(crate) f: &'a FormFactorMatrix,
    pub(crate) b: Vec<Rgb>,
    pub(crate) g: Vec<Rgb>,
    iteration: usize,
    residual: f64,
}

impl<'a> GatherState<'a> {
    /// Start from `b = e`.
    pub(crate) fn new(system: &'a System, f: &'a FormFactorMatrix) -> Self {
        let b = system.emission.clone();
        let mut g = vec![Rgb::ZERO; b.len()];
        multiply(f, &b, &mut g);
        let residual = residual_of(system, &b, &g);
        GatherState {
            system,
            f,
            b,
            g,
            iteration: 0,
            residual,
        }
    }
    /// After a sweep changed `b`: gather `g = F b` for it and measure its residual.
    pub(crate) fn finish_sweep(&mut self) -> Progress {
        multiply(self.f, &self.b, &mut self.g);
        self.residual = residual_of(self.system, &self.b, &self.g);
        self.iteration += 1;
        Progress {
            iteration: self.iteration,
            residual: self.residual,
        }
    }
    pub(crate) fn solution(&self) -> Solution {
        Solution {
            radiosity: self.b.clone(),
            irradiance: self.g.clone(),
        }
    }
    pub(crate) fn residual(&self) -> f64 {
        self.residual
    }
}

/// Residual vector pieces shared by the gathering solvers: `r = e + ρ g − b` where
/// `g = F b`.
pub(crate) fn residual_of(system: &System, b: &[Rgb], g: &[Rgb]) -> f64 {
    let r: Vec<Rgb> = (0..system.len())
        .map(|i| system.emission[i] + system.reflectance[i].mul_rgb(g[i]) - b[i])
        .collect();
    system.fraction_of_emitted(&r)
}
