//! [`crate::pipeline::solve_on`] with more than one rank: the uniform solvers on each
//! rank's own rows of F. Meshing, the BVH, the luminaires' direct light, the energy
//! balance and the self-check are replicated (every rank computes them whole: they cost
//! little beside the n² form factors); the stages mirror [`crate::pipeline::solve`].

use super::{gather_f64, Communicator, LocalRows, Partition};
use crate::accel::Bvh;
use crate::error::{Error, ErrorKind, Result};
use crate::formfactor::{FormFactor, FormFactorStats, Method};
use crate::geometry::{Mesh, MeshSettings};
use crate::pipeline::{
    add_direct, form_factor_method, group_outcomes, group_systems, sum_solutions, timed, Config,
    Observer, Outcome, Phase,
};
use crate::scene::Scene;
use crate::solve::{energy_balance, run, SolverKind, System};

/// Whether `solver`'s work is split over ranks (the Neumann series runs replicated:
/// every rank solves the whole scene). The hierarchical solver splits its link factors
/// only (its tree and links are replicated; see
/// [`crate::solve::hierarchical::Hierarchical::step_on`]).
pub fn distributes(solver: SolverKind) -> bool {
    matches!(
        solver,
        SolverKind::Jacobi
            | SolverKind::GaussSeidel
            | SolverKind::Progressive
            | SolverKind::Hierarchical
    )
}

/// The estimated cost of each element's row: one hemicube (or one ray-cast row over every
/// element) each, the same for every element.
fn row_costs(mesh: &Mesh) -> Vec<f64> {
    vec![1.0; mesh.len()]
}

pub(crate) fn solve(
    scene: &Scene,
    config: &Config,
    obs: &dyn Observer,
    comm: &dyn Communicator,
) -> Result<Outcome> {
    let mut timings = Vec::new();
    let settings: MeshSettings = config.mesh_settings(scene);
    let mesh = timed(obs, &mut timings, Phase::Mesh, None, || {
        Mesh::build(scene.geometry(), settings)
    })?;
    let n = mesh.len();
    let partition = Partition::morton(&mesh.element_centroid, &row_costs(&mesh), comm.size());
    let owned = partition.owned(comm.rank());
    // The largest block decides: every rank must refuse alike.
    let largest = partition.counts(1).into_iter().max().unwrap_or(0);
    if LocalRows::bytes(largest, n) > config.memory_budget as u128 {
        if config.solver == SolverKind::Progressive {
            // Rows computed as shot, on every rank: replicated; the row sums after it are
            // split over the ranks.
            obs.note(
                Phase::FormFactors,
                &format!(
                    "the form factor rows of {n} elements over {} ranks exceed the memory budget \
                     per rank: progressive refinement computes rows as it shoots, replicated on \
                     every rank (more ranks are no faster), and the row sums after it are split \
                     over the ranks",
                    comm.size()
                ),
            );
            return crate::pipeline::solve_inner(scene, config, obs, None, comm);
        }
        return Err(Error::new(
            ErrorKind::MemoryBudget,
            format!(
                "{n} elements over {} ranks need {:.3e} GiB of form factor rows on the \
                 largest rank, more than the memory budget of {:.3e} GiB per rank, and the {} \
                 solver needs them stored: use more ranks, --solver hierarchical, fewer \
                 elements, or a larger --memory-budget",
                comm.size(),
                LocalRows::bytes(largest, n) as f64 / (1u64 << 30) as f64,
                config.memory_budget as f64 / (1u64 << 30) as f64,
                config.solver.name()
            ),
        ));
    }
    let mut system = System::new(scene, &mesh);
    let (bvh, tri_face) = timed(obs, &mut timings, Phase::Bvh, None, || {
        let (tris, face) = scene.triangles();
        (Bvh::build(&tris), face)
    });
    let shadows = crate::photometry::direct::Shadows {
        bvh: &bvh,
        tri_face: &tri_face,
    };
    let group_names = scene.light_groups();
    let (groups, direct) = group_systems(scene, &mesh, shadows, obs, &mut timings, &mut system);
    let method = form_factor_method(scene, &mesh, &bvh, &tri_face, config.form_factors)?;
    let ff: &dyn FormFactor = method.as_ref();
    let adv = |d: usize| obs.advance(Phase::FormFactors, d as u64);
    let rows = timed(
        obs,
        &mut timings,
        Phase::FormFactors,
        Some(owned.len() as u64),
        || LocalRows::compute(ff, owned, n, &adv),
    );
    let (group_solutions, history) = timed(
        obs,
        &mut timings,
        Phase::Solve,
        config.stop.max_iterations.map(|m| m as u64),
        || {
            let mut solutions = Vec::with_capacity(groups.len());
            let mut history = Vec::new();
            for (sys, _) in &groups {
                let mut solver: Box<dyn crate::solve::Solver> = match config.solver {
                    SolverKind::GaussSeidel => Box::new(
                        super::gauss_seidel::BlockGaussSeidel::new(sys, &rows, &partition, comm),
                    ),
                    SolverKind::Progressive => {
                        Box::new(super::progressive::DistributedProgressive::new(
                            sys, &rows, &partition, comm,
                        ))
                    }
                    _ => Box::new(super::jacobi::DistributedJacobi::new(
                        sys, &rows, &partition, comm,
                    )),
                };
                history.extend(run(solver.as_mut(), config.stop, |p| obs.step(p)));
                solutions.push(solver.solution());
            }
            (solutions, history)
        },
    );
    let solution = sum_solutions(group_solutions.iter().map(|s| (s, 1.0)), n);
    let row_sums = gather_f64(comm, &partition, &rows.row_sums());
    // Reciprocity needs both F_ij and F_ji, which live on different ranks: not measured.
    let stats = FormFactorStats::from_row_sums(&row_sums, &system.area);
    drop(rows);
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
        &bvh,
        &tri_face,
    );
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
        matrix_stored: true,
        timings,
        matrix: None,
        hierarchy: None,
        groups,
    })
}
