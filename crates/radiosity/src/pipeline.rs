//! The whole solve in one call: mesh → form factors → solve → energy balance, with
//! progress reported through an [`Observer`] and time per phase measured.
//!
//! This is what the command line and other front ends call; each piece is also usable on
//! its own ([`crate::geometry::Mesh`], [`crate::formfactor`], [`crate::solve`]).

use crate::accel::Bvh;
use crate::error::{Error, ErrorKind, Result};
use crate::formfactor::hemicube::Hemicube;
use crate::formfactor::nearfield::NearField;
use crate::formfactor::raycast::RayCast;
use crate::formfactor::{FormFactor, FormFactorMatrix, FormFactorStats, Method};
use crate::geometry::{ElementId, Mesh, MeshSettings};
use crate::math::Rgb;
use crate::scene::Scene;
use crate::solve::{
    energy_balance, make_solver, run, EnergyBalance, Progress, Solution, SolverKind, StopCriteria,
    System, Transport,
};
use std::time::{Duration, Instant};

mod reuse;
pub use reuse::{form_factor_key, prepare, FormFactorKey, Prepared};

/// Everything that decides a solve. Defaults are those of the command line.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Config {
    /// Meshing (default: about 4000 elements).
    pub mesh: MeshSettings,
    /// Form factor method (default: 2 × 2 rotated hemicubes of resolution 64 per element,
    /// near field k = [`crate::formfactor::nearfield::DEFAULT_K`]).
    pub form_factors: Method,
    /// Solver (default: Jacobi; the command line picks [`default_solver`] when none is
    /// asked for).
    pub solver: SolverKind,
    /// Stopping rule (default: tolerance 1e-4 of emitted power; at most 10 000 sweeps,
    /// or 1000 × elements shots for progressive refinement).
    pub stop: StopCriteria,
    /// Memory the dense form factor matrix may use, bytes (default 4 GiB). Above it,
    /// progressive refinement computes rows as it shoots; other solvers refuse.
    pub memory_budget: u64,
    /// Hierarchical solver: refinement threshold, W/m² of radiosity error per link
    /// (`None`: [`crate::solve::hierarchical::DEFAULT_THRESHOLD`] × the mean emitted
    /// exitance).
    pub hierarchical_threshold: Option<f64>,
}

/// Default memory budget for the form factor matrix: 4 GiB.
pub const DEFAULT_MEMORY_BUDGET: u64 = 4 << 30;

impl Default for Config {
    fn default() -> Self {
        Config {
            mesh: MeshSettings::TargetElements(crate::defaults::ELEMENTS),
            form_factors: Method::Hemicube {
                resolution: crate::defaults::HEMICUBE_RESOLUTION,
                points: crate::defaults::HEMICUBES_PER_AXIS,
                near_field: crate::formfactor::nearfield::DEFAULT_K,
            },
            solver: SolverKind::Jacobi,
            stop: StopCriteria {
                tolerance: crate::defaults::TOLERANCE,
                max_iterations: None,
            },
            memory_budget: DEFAULT_MEMORY_BUDGET,
            hierarchical_threshold: None,
        }
    }
}

impl Config {
    /// The meshing a solve of `scene` uses: [`Config::mesh`], except that the
    /// hierarchical solver, whose leaves are no finer than the output mesh's elements,
    /// takes a target count as elements of the size that would tile the scene's area that
    /// many times (a scene of more faces than that still gets its large faces split).
    /// What a saved solution must record for `Mesh::build(scene.geometry(), settings)` to
    /// rebuild the solve's elements.
    pub fn mesh_settings(&self, scene: &Scene) -> MeshSettings {
        match (self.solver, self.mesh) {
            (SolverKind::Hierarchical, MeshSettings::TargetElements(n)) if n > 0 => {
                let area: f64 = scene.geometry().faces.iter().map(|f| f.area).sum();
                MeshSettings::MaxElementSize((area / n as f64).sqrt())
            }
            (_, m) => m,
        }
    }

    /// How the form factors of this solve are computed, by name: the method's
    /// (`hemicube`, `raycast`), or `links` for the hierarchical solver, which has no F
    /// (each link carries its own factor).
    pub fn form_factor_name(&self) -> &'static str {
        match self.solver {
            SolverKind::Hierarchical => "links",
            _ => self.form_factors.name(),
        }
    }
}

/// The most elements whose dense form factor matrix fits [`DEFAULT_MEMORY_BUDGET`]: at the
/// default budget, larger meshes are solved hierarchically ([`default_solver`]).
pub const HIERARCHICAL_ABOVE_ELEMENTS: usize = 32_768;

/// Scenes of more input faces than this are solved hierarchically when no solver is
/// asked for, whatever their mesh: their near fields and n² rows make the uniform solve
/// far slower (`builtin:interior`, 22 918 faces, 29 052 elements: hierarchical 253 s; the
/// hemicube with Jacobi had not finished its form factors after 1 500 s).
pub const HIERARCHICAL_ABOVE_FACES: usize = 10_000;

/// The solver for a scene when none is asked for: [`SolverKind::Jacobi`] on the stored
/// matrix while the dense form factor matrix of its mesh (by `mesh`) fits
/// `memory_budget` (bytes) and the scene has at most [`HIERARCHICAL_ABOVE_FACES`] faces,
/// [`SolverKind::Hierarchical`] otherwise — except for scenes of more than one light
/// group, which that solver does not solve apart yet: Jacobi where the matrix fits,
/// [`SolverKind::Progressive`] (rows computed as it shoots) where it does not.
///
/// Accuracy decides where time allows: the uniform solve is the reference (exact
/// reciprocity, row sums at most one, closed scenes closed) and a finer mesh never makes
/// it worse, while the hierarchical solver's links lose power in closed scenes and credit
/// leaves with more than they see (validation/README.md: two_rooms at 16 000 elements,
/// 1.53 % off the path tracer in 68 s uniform against 5.05 % in 95 s hierarchical, row
/// sums up to 1.37 and 4.7e-3 of the power lost). It was the default above 10 000
/// elements, where it is faster on the Cornell box (16 000 elements: 3.6 s against 16 s).
pub fn default_solver(scene: &Scene, mesh: MeshSettings, memory_budget: u64) -> Result<SolverKind> {
    let fits = |n: usize| FormFactorMatrix::bytes(n) <= memory_budget as u128;
    // A mesh has at least one element per face, and about the target count: scenes of
    // many faces or large targets need no meshing to decide (the solve meshes anyway).
    let faces = scene.geometry().faces.len();
    // What the hierarchical solver does not take yet: light groups solved apart. Such
    // scenes get Jacobi on the stored matrix where it fits and progressive refinement
    // (rows as it shoots) where it does not.
    let uniform_only = scene.light_groups().len() > 1;
    let large = if uniform_only {
        SolverKind::Progressive
    } else {
        SolverKind::Hierarchical
    };
    if faces > HIERARCHICAL_ABOVE_FACES && !uniform_only {
        return Ok(SolverKind::Hierarchical);
    }
    let lower = match mesh {
        MeshSettings::TargetElements(n) => n.max(faces),
        _ => faces,
    };
    let n = if fits(lower) {
        Mesh::build(scene.geometry(), mesh)?.len()
    } else {
        lower
    };
    Ok(if fits(n) { SolverKind::Jacobi } else { large })
}

/// Phases of a solve.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Phase {
    /// Subdividing faces into elements.
    Mesh,
    /// Building the BVH (ray casting only).
    Bvh,
    /// Computing (and storing) the form factor matrix.
    FormFactors,
    /// Iterating the solver.
    Solve,
    /// Row sums without a stored matrix (for the energy balance).
    RowSums,
    /// View factors between faces ([`crate::viewfactor::compute`]); work counted in pairs.
    ViewFactors,
    /// The luminaires' direct light on the elements (only for scenes with luminaires).
    Direct,
}

impl Phase {
    /// Name for reports.
    pub fn name(self) -> &'static str {
        match self {
            Phase::Mesh => "mesh",
            Phase::Bvh => "bvh",
            Phase::FormFactors => "form_factors",
            Phase::Solve => "solve",
            Phase::RowSums => "row_sums",
            Phase::ViewFactors => "view_factors",
            Phase::Direct => "direct",
        }
    }
}

/// Receives progress. Methods may be called from worker threads.
pub trait Observer: Sync {
    /// A phase begins; `total` is its amount of work (rows, steps) when known.
    fn begin(&self, _phase: Phase, _total: Option<u64>) {}
    /// Work done so far in the current phase.
    fn advance(&self, _phase: Phase, _done: u64) {}
    /// A solver step finished.
    fn step(&self, _progress: &Progress) {}
    /// A line about the work in progress (the hierarchical solver's refinement passes:
    /// leaves, links).
    fn note(&self, _phase: Phase, _text: &str) {}
    /// A phase ended after `elapsed`.
    fn end(&self, _phase: Phase, _elapsed: Duration) {}
}

/// An observer that ignores everything.
pub struct Silent;
impl Observer for Silent {}

/// The result of [`solve`].
pub struct Outcome {
    /// The elements.
    pub mesh: Mesh,
    /// Areas, reflectances and emission per element.
    pub system: System,
    /// Radiosity and irradiance per element.
    pub solution: Solution,
    /// Reciprocity and row sums of F.
    pub form_factor_stats: FormFactorStats,
    /// Row sums `Σ_j F_ij` per element.
    pub row_sums: Vec<f64>,
    /// The reciprocity/residual check of the power accounting (an identity of the solve,
    /// not a physics check: see [`EnergyBalance`]).
    pub energy: EnergyBalance,
    /// The physics self-check: escaped and back-face fractions measured by rays, closure,
    /// row sums, reciprocity, hidden area ([`crate::selfcheck`]).
    pub self_check: crate::selfcheck::SelfCheck,
    /// Residual after each step.
    pub history: Vec<Progress>,
    /// Whether F was stored (false: rows computed as shot).
    pub matrix_stored: bool,
    /// Wall time per phase, in order.
    pub timings: Vec<(Phase, Duration)>,
    /// The form factor matrix, when it was stored.
    pub matrix: Option<FormFactorMatrix>,
    /// The hierarchical solver's elements and links (that solver only).
    pub hierarchy: Option<HierarchyStats>,
    /// One solution per light group ([`Scene::light_groups`], in that order), each
    /// solved for its group's lights alone on the same mesh; [`Outcome::solution`] is
    /// their sum. [`combine`] weighs them by a [`crate::scene::Dimming`].
    pub groups: Vec<GroupSolution>,
}

/// The solution for one light group's lights alone.
#[derive(Clone, Debug, PartialEq)]
pub struct GroupSolution {
    /// The group's name.
    pub name: String,
    /// Radiosity and irradiance (the group's direct light from luminaires included).
    pub solution: Solution,
}

/// `Σ_g f_g S_g` over `(S_g, f_g)`, for `n` elements.
pub(crate) fn sum_solutions<'a>(
    parts: impl Iterator<Item = (&'a Solution, f64)>,
    n: usize,
) -> Solution {
    let mut out = Solution {
        radiosity: vec![crate::math::Rgb::ZERO; n],
        irradiance: vec![crate::math::Rgb::ZERO; n],
    };
    for (s, f) in parts {
        if f == 0.0 {
            continue;
        }
        for i in 0..n {
            out.radiosity[i] += s.radiosity[i] * f;
            out.irradiance[i] += s.irradiance[i] * f;
        }
    }
    out
}

/// The solution with each light group at its factor in `dimming`: `Σ_g f_g S_g` (by
/// linearity, what a solve with those lights would give, within the solver's tolerance).
///
/// # Errors
///
/// [`ErrorKind::InvalidConfig`] when `dimming` names a group that `groups` lacks.
pub fn combine(groups: &[GroupSolution], dimming: &crate::scene::Dimming) -> Result<Solution> {
    let names: Vec<String> = groups.iter().map(|g| g.name.clone()).collect();
    dimming.check(&names)?;
    let n = groups.first().map_or(0, |g| g.solution.radiosity.len());
    if let Some(g) = groups
        .iter()
        .find(|g| g.solution.radiosity.len() != n || g.solution.irradiance.len() != n)
    {
        return Err(Error::new(
            ErrorKind::Mismatch,
            format!(
                "light group '{}' has values for another number of elements",
                g.name
            ),
        ));
    }
    Ok(sum_solutions(
        groups
            .iter()
            .map(|g| (&g.solution, dimming.factor(&g.name))),
        n,
    ))
}

pub(crate) fn timed<T>(
    obs: &dyn Observer,
    t: &mut Vec<(Phase, Duration)>,
    phase: Phase,
    total: Option<u64>,
    f: impl FnOnce() -> T,
) -> T {
    obs.begin(phase, total);
    let start = Instant::now();
    let out = f();
    let el = start.elapsed();
    obs.end(phase, el);
    t.push((phase, el));
    out
}

/// Mesh, compute form factors, solve and check the energy balance.
///
/// The scene's luminaires shoot first: their direct irradiance on each element
/// ([`crate::photometry::direct::element_irradiance`]) adds `ρ E_direct` to the system's
/// emission (so [`Outcome::system`] holds that source term), and after the solve it is
/// added to [`Solution::irradiance`], which then is the whole irradiance (`B = E + ρ H`
/// with E the faces' own emission). Each light group ([`Scene::light_groups`]) is solved
/// alone on the shared form factors, and [`Outcome::solution`] is the sum of
/// [`Outcome::groups`]. The hierarchical solver refuses more than one group; it
/// integrates the luminaires' direct light over every element it makes.
pub fn solve(scene: &Scene, config: &Config, obs: &dyn Observer) -> Result<Outcome> {
    solve_on(scene, config, obs, &crate::distribute::Single)
}

/// [`solve`] on the ranks of `comm`, each calling it alike: with more than one rank, the
/// form factor rows and the Jacobi, Gauss–Seidel and progressive solves are split over
/// them ([`crate::distribute`]), and so are the hierarchical solver's link factors
/// ([`Hierarchical::step_on`](crate::solve::hierarchical::Hierarchical::step_on): its
/// tree, links and sweeps are replicated); every rank returns the whole outcome. The
/// Neumann series runs replicated (every rank solves the whole scene).
pub fn solve_on(
    scene: &Scene,
    config: &Config,
    obs: &dyn Observer,
    comm: &dyn crate::distribute::Communicator,
) -> Result<Outcome> {
    if comm.size() > 1
        && config.solver != SolverKind::Hierarchical
        && crate::distribute::pipeline::distributes(config.solver)
    {
        return crate::distribute::pipeline::solve(scene, config, obs, comm);
    }
    solve_inner(scene, config, obs, None, comm)
}

/// [`solve`] with form factors computed before ([`prepare`], or a solve's
/// [`Outcome::matrix`] with its key): no [`Phase::FormFactors`], and bit for bit the
/// outcome of [`solve`] (see [`reuse`](self::reuse)'s notes on what may share them).
///
/// # Errors
///
/// Those of [`solve`], and [`ErrorKind::Mismatch`] when `prepared` was computed for
/// another mesh or method than this scene and config give (its [`FormFactorKey`]
/// differs), [`ErrorKind::InvalidConfig`] for the hierarchical solver.
pub fn solve_with(
    scene: &Scene,
    config: &Config,
    obs: &dyn Observer,
    prepared: Prepared,
) -> Result<Outcome> {
    solve_inner(
        scene,
        config,
        obs,
        Some(prepared),
        &crate::distribute::Single,
    )
}

pub(crate) fn solve_inner(
    scene: &Scene,
    config: &Config,
    obs: &dyn Observer,
    prepared: Option<Prepared>,
    comm: &dyn crate::distribute::Communicator,
) -> Result<Outcome> {
    let mut timings = Vec::new();
    let settings = config.mesh_settings(scene);
    let mesh = timed(obs, &mut timings, Phase::Mesh, None, || {
        Mesh::build(scene.geometry(), settings)
    })?;
    // Form factors given: checked against the mesh just built before anything else.
    let prepared = match prepared {
        Some(p) => Some(reuse::check(scene, config, &mesh, p)?),
        None => None,
    };
    if config.solver == SolverKind::Hierarchical {
        return solve_hierarchical(scene, config, obs, mesh, timings, comm);
    }
    let n = mesh.len();
    let fits = FormFactorMatrix::bytes(n) <= config.memory_budget as u128;
    if !fits && config.solver.needs_matrix() {
        return Err(Error::new(
            ErrorKind::MemoryBudget,
            format!(
                "{n} elements need a {:.3e} GiB form factor matrix, more than the memory budget \
                 of {:.3e} GiB, and the {} solver needs it stored: use --solver hierarchical or \
                 progressive, fewer elements, or a larger --memory-budget",
                FormFactorMatrix::bytes(n) as f64 / (1u64 << 30) as f64,
                config.memory_budget as f64 / (1u64 << 30) as f64,
                config.solver.name()
            ),
        ));
    }
    let mut system = System::new(scene, &mesh);
    let bvh_data = timed(obs, &mut timings, Phase::Bvh, None, || {
        let (tris, face) = scene.triangles();
        (Bvh::build(&tris), face)
    });
    let shadows = crate::photometry::direct::Shadows {
        bvh: &bvh_data.0,
        tri_face: &bvh_data.1,
    };
    let group_names = scene.light_groups();
    let (groups, direct) = group_systems(scene, &mesh, shadows, obs, &mut timings, &mut system);
    let method = form_factor_method(scene, &mesh, &bvh_data.0, &bvh_data.1, config.form_factors)?;
    let ff: &dyn FormFactor = method.as_ref();
    let advance = |phase: Phase| move |d: usize| obs.advance(phase, d as u64);
    let matrix = if let Some(m) = prepared {
        Some(m)
    } else if fits {
        let adv = advance(Phase::FormFactors);
        Some(timed(
            obs,
            &mut timings,
            Phase::FormFactors,
            Some(n as u64),
            || FormFactorMatrix::compute(ff, n, u128::MAX, &adv),
        )?)
    } else {
        None
    };
    // Shooting reads columns: hand it the matrix transposed (rows contiguous), and
    // transpose back afterwards so the outcome holds F itself.
    let mut matrix = matrix;
    let shoot_stored = config.solver == SolverKind::Progressive && matrix.is_some();
    if shoot_stored {
        if let Some(m) = matrix.as_mut() {
            m.transpose_in_place();
        }
    }
    let transport = match &matrix {
        Some(m) if shoot_stored => Transport::Transposed(m),
        Some(m) => Transport::Matrix(m),
        None => Transport::Rows(ff),
    };
    let (group_solutions, history) = timed(
        obs,
        &mut timings,
        Phase::Solve,
        config.stop.max_iterations.map(|m| m as u64),
        || -> Result<_> {
            let mut solutions = Vec::with_capacity(groups.len());
            let mut history = Vec::new();
            for (sys, _) in &groups {
                let mut solver = make_solver(config.solver, sys, transport)?;
                history.extend(run(solver.as_mut(), config.stop, |p| obs.step(p)));
                solutions.push(solver.solution());
            }
            Ok((solutions, history))
        },
    )?;
    let solution = sum_solutions(group_solutions.iter().map(|s| (s, 1.0)), n);
    if shoot_stored {
        if let Some(m) = matrix.as_mut() {
            m.transpose_in_place();
        }
    }
    let (row_sums, stats) = match &matrix {
        Some(m) => (m.row_sums(), m.stats(&system.area)),
        None => {
            let adv = advance(Phase::RowSums);
            let sums = if comm.size() == 1 {
                timed(obs, &mut timings, Phase::RowSums, Some(n as u64), || {
                    row_sums_without_matrix(ff, n, &adv)
                })
            } else {
                // Over several ranks (progressive refinement whose rows exceed the
                // budget: its shots are replicated), each computes the sums of its Morton
                // block's rows, the same values, and one all-gather joins them.
                let partition = crate::distribute::Partition::morton(
                    &mesh.element_centroid,
                    &vec![1.0; n],
                    comm.size(),
                );
                let owned = partition.owned(comm.rank());
                timed(
                    obs,
                    &mut timings,
                    Phase::RowSums,
                    Some(owned.len() as u64),
                    || {
                        let local = row_sums_of(ff, n, owned, &adv);
                        crate::distribute::gather_f64(comm, &partition, &local)
                    },
                )
            };
            let st = FormFactorStats::from_row_sums(&sums, &system.area);
            (sums, st)
        }
    };
    let energy = energy_balance(&system, &solution, &row_sums);
    let (solution, energy) = add_direct(&system, solution, energy, &direct);
    let groups = group_outcomes(group_names, group_solutions, &groups, &solution);
    let self_check = crate::selfcheck::check_with_emission(
        scene,
        &mesh,
        &solution,
        &system.emission,
        &row_sums,
        stats.reciprocity_error,
        matches!(config.form_factors, Method::Hemicube { .. }),
        &bvh_data.0,
        &bvh_data.1,
    );
    // The method borrows the mesh, which the outcome takes.
    drop(method);
    Ok(Outcome {
        mesh,
        system,
        solution,
        form_factor_stats: stats,
        row_sums,
        energy,
        self_check,
        history,
        matrix_stored: matrix.is_some(),
        timings,
        matrix,
        hierarchy: None,
        groups,
    })
}

/// One system per light group (radiosity is linear in emission), each with its
/// luminaires' direct light as the first bounce, `e_i + ρ_i E_direct,i`, and that direct
/// irradiance (W/m² per element); one group for a scene of one. `system`'s emission
/// becomes the groups' sum, and the sum of their direct irradiance is returned beside
/// them. The direct light is timed as its own phase where the scene has luminaires.
/// Shared by the single-process and the distributed solve.
pub(crate) fn group_systems(
    scene: &Scene,
    mesh: &Mesh,
    shadows: crate::photometry::direct::Shadows<'_>,
    obs: &dyn Observer,
    timings: &mut Vec<(Phase, Duration)>,
    system: &mut System,
) -> (Vec<(System, Vec<Rgb>)>, Vec<Rgb>) {
    let names = scene.light_groups();
    let build = || {
        let with_direct = |s: &Scene| {
            let mut sys = System::new(s, mesh);
            let direct = crate::photometry::direct::element_irradiance(s, mesh, shadows);
            for (i, d) in direct.iter().enumerate() {
                sys.emission[i] += sys.reflectance[i].mul_rgb(*d);
            }
            (sys, direct)
        };
        if names.len() > 1 {
            names
                .iter()
                .map(|g| with_direct(&scene.only_group(g)))
                .collect::<Vec<_>>()
        } else {
            vec![with_direct(scene)]
        }
    };
    let groups = if scene.luminaires().is_empty() {
        build()
    } else {
        timed(obs, timings, Phase::Direct, None, build)
    };
    let n = mesh.len();
    let mut direct = vec![Rgb::ZERO; n];
    system.emission.fill(Rgb::ZERO);
    for (sys, d) in &groups {
        for i in 0..n {
            direct[i] += d[i];
            system.emission[i] += sys.emission[i];
        }
    }
    (groups, direct)
}

/// The outcome's per-group solutions: each group's solve with its direct irradiance
/// added, or, for a scene of one group, the whole `solution` under its name.
pub(crate) fn group_outcomes(
    names: Vec<String>,
    solutions: Vec<Solution>,
    groups: &[(System, Vec<Rgb>)],
    solution: &Solution,
) -> Vec<GroupSolution> {
    if names.len() > 1 {
        names
            .into_iter()
            .zip(solutions)
            .zip(groups)
            .map(|((name, mut solution), (_, d))| {
                for (h, d) in solution.irradiance.iter_mut().zip(d) {
                    *h += *d;
                }
                GroupSolution { name, solution }
            })
            .collect()
    } else {
        names
            .into_iter()
            .map(|name| GroupSolution {
                name,
                solution: solution.clone(),
            })
            .collect()
    }
}

/// The form factor method `method` over `mesh`, with its near field, as [`solve`] uses
/// it: rows of F on demand, for front ends that step a solver themselves. `bvh` and
/// `tri_face` are [`Bvh::build`] over [`Scene::triangles`] and its face per triangle.
pub fn form_factor_method<'a>(
    scene: &'a Scene,
    mesh: &'a Mesh,
    bvh: &'a Bvh,
    tri_face: &'a [u32],
    method: Method,
) -> Result<Box<dyn FormFactor + 'a>> {
    Ok(match method {
        Method::Hemicube {
            resolution,
            points,
            near_field,
        } => {
            let nf = NearField::new(mesh, bvh, tri_face, near_field, 1);
            Box::new(
                Hemicube::new(scene.geometry(), mesh, resolution)?
                    .with_points(points)?
                    .with_near_field(nf),
            )
        }
        Method::RayCast {
            samples,
            seed,
            near_field,
        } => {
            let nf = NearField::new(mesh, bvh, tri_face, near_field, seed);
            Box::new(RayCast::new(mesh, bvh, tri_face, samples, seed)?.with_near_field(nf))
        }
    })
}

/// The hierarchical solver: its leaves are no finer than the output mesh's elements, and
/// the mesh gets the radiosity of the leaf that holds each element's centroid.
/// Put the luminaires' direct irradiance into a solution of the system whose emission
/// includes its first bounce `ρ E_direct`: `H += E_direct` (so that `B = E + ρ H` with E
/// the surfaces' own emission), and the balance's emitted and absorbed powers both grow by
/// `Σ A (1 − ρ) E_direct` (the direct light absorbed at once; its check error is kept).
pub(crate) fn add_direct(
    system: &System,
    mut solution: Solution,
    energy: EnergyBalance,
    direct: &[crate::math::Rgb],
) -> (Solution, EnergyBalance) {
    let mut absorbed_direct = crate::math::Rgb::ZERO;
    for (i, d) in direct.iter().enumerate() {
        if d.is_zero() {
            continue;
        }
        solution.irradiance[i] += *d;
        absorbed_direct +=
            (crate::math::Rgb::ONE - system.reflectance[i]).mul_rgb(*d) * system.area[i];
    }
    if absorbed_direct.is_zero() {
        return (solution, energy);
    }
    let energy = EnergyBalance {
        emitted: energy.emitted + absorbed_direct,
        absorbed: energy.absorbed + absorbed_direct,
        ..energy
    };
    (solution, energy)
}

fn solve_hierarchical(
    scene: &Scene,
    config: &Config,
    obs: &dyn Observer,
    mesh: Mesh,
    mut timings: Vec<(Phase, Duration)>,
    comm: &dyn crate::distribute::Communicator,
) -> Result<Outcome> {
    use crate::solve::hierarchical::{Hierarchical, HierarchicalConfig};
    let group_names = scene.light_groups();
    if group_names.len() > 1 {
        return Err(Error::new(
            ErrorKind::InvalidConfig,
            format!(
                "the hierarchical solver does not solve light groups apart yet, and the scene \
                 has {} ({}): use --solver jacobi, gauss-seidel, series or progressive",
                group_names.len(),
                group_names.join(", ")
            ),
        ));
    }
    let system = System::new(scene, &mesh);
    let (bvh, tri_face) = timed(obs, &mut timings, Phase::Bvh, None, || {
        let (tris, face) = scene.triangles();
        (Bvh::build(&tris), face)
    });
    // The smallest element: the output mesh's largest element edge.
    let mut min_size: f64 = 0.0;
    for e in 0..mesh.len() {
        let (p, k) = mesh.element_points(ElementId(e as u32));
        for a in 0..k {
            min_size = min_size.max((p[(a + 1) % k] - p[a]).length());
        }
    }
    let mut hc = HierarchicalConfig::for_scene(scene, min_size);
    if let Some(t) = config.hierarchical_threshold {
        hc.threshold = t;
    }
    let max_steps = config.stop.max_iterations.unwrap_or(10_000);
    let (hr, history) = timed(obs, &mut timings, Phase::Solve, None, || -> Result<_> {
        let mut hr = Hierarchical::new_on(scene, hc, &bvh, &tri_face, config.stop.tolerance, comm)?;
        let mut history = Vec::new();
        obs.note(
            Phase::Solve,
            &format!(
                "initial links: {} leaves, {} links, {} clusters",
                hr.leaves(),
                hr.links(),
                hr.clusters()
            ),
        );
        for _ in 0..max_steps {
            let (kind, p) = hr.step_on(comm);
            if kind == crate::solve::hierarchical::StepKind::Refine {
                obs.note(
                    Phase::Solve,
                    &format!(
                        "refinement pass {}: {} leaves, {} links",
                        hr.passes,
                        hr.leaves(),
                        hr.links()
                    ),
                );
            }
            obs.step(&p);
            history.push(p);
            if hr.converged() {
                break;
            }
        }
        let (link_time, computed) = hr.link_time();
        obs.note(
            Phase::Solve,
            &format!(
                "link factors: {:.2} s of the solve on this rank ({computed} of them computed \
                 here, {} kept in all)",
                link_time.as_secs_f64(),
                hr.links()
            ),
        );
        Ok((hr, history))
    })?;
    let rs = hr.row_sums();
    let mut radiosity = Vec::with_capacity(mesh.len());
    let mut irradiance = Vec::with_capacity(mesh.len());
    let mut row_sums = Vec::with_capacity(mesh.len());
    for e in 0..mesh.len() {
        let (b, h, rs) = hr.at(mesh.element_face[e], mesh.element_centroid[e], &rs);
        radiosity.push(b);
        irradiance.push(h);
        row_sums.push(rs);
    }
    let solution = Solution {
        radiosity,
        irradiance,
    };
    let stats = FormFactorStats::from_row_sums(&row_sums, &system.area);
    let energy = hr.energy_balance(&rs);
    let self_check = crate::selfcheck::check(
        scene, &mesh, &solution, &row_sums, None, false, &bvh, &tri_face,
    );
    let groups = group_names
        .into_iter()
        .map(|name| GroupSolution {
            name,
            solution: solution.clone(),
        })
        .collect();
    Ok(Outcome {
        mesh,
        system,
        solution,
        form_factor_stats: stats,
        row_sums,
        energy,
        self_check,
        history,
        matrix_stored: false,
        timings,
        matrix: None,
        groups,
        hierarchy: Some(HierarchyStats {
            nodes: hr.nodes(),
            clusters: hr.clusters(),
            leaves: hr.leaves(),
            links: hr.links(),
            passes: hr.passes,
            memory_bytes: hr.memory_bytes(),
            threshold: hc.threshold,
        }),
    })
}

/// What the hierarchical solver built.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct HierarchyStats {
    /// Nodes at all levels: elements and clusters.
    pub nodes: usize,
    /// Clusters (1, the flat root, for scenes of up to
    /// [`crate::solve::hierarchical::FLAT_FACES`] faces).
    pub clusters: usize,
    /// Leaf elements.
    pub leaves: usize,
    /// Links.
    pub links: usize,
    /// Refinement passes.
    pub passes: usize,
    /// Memory of elements, links and radiosity arrays, bytes.
    pub memory_bytes: usize,
    /// The refinement threshold used, W/m².
    pub threshold: f64,
}

/// Row sums computed row by row without storing F; `progress(rows_done)` after every row
/// (from worker threads).
pub fn row_sums_without_matrix(
    ff: &dyn FormFactor,
    n: usize,
    progress: &(dyn Fn(usize) + Sync),
) -> Vec<f64> {
    let all: Vec<u32> = (0..n as u32).collect();
    row_sums_of(ff, n, &all, progress)
}

/// [`row_sums_without_matrix`] of the rows `elements` only (in that order).
pub(crate) fn row_sums_of(
    ff: &dyn FormFactor,
    n: usize,
    elements: &[u32],
    progress: &(dyn Fn(usize) + Sync),
) -> Vec<f64> {
    let done = std::sync::atomic::AtomicUsize::new(0);
    let one = |i: u32, row: &mut Vec<f32>| {
        row.resize(n, 0.0);
        ff.row(ElementId(i), row);
        let d = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
        progress(d);
        row.iter().map(|&x| x as f64).sum::<f64>()
    };
    #[cfg(feature = "parallel")]
    {
        use rayon::prelude::*;
        elements
            .par_iter()
            .panic_fuse()
            .map_with(Vec::new(), |row, &i| one(i, row))
            .collect()
    }
    #[cfg(not(feature = "parallel"))]
    {
        let mut row = Vec::new();
        elements.iter().map(|&i| one(i, &mut row)).collect()
    }
}
