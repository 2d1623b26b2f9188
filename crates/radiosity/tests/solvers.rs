//! Physics of the solvers: the furnace, agreement with a direct solve, the Neumann series,
//! closure (the self-check), emitted power, progress reporting, the memory budget and determinism
//! across thread counts.

mod common;
use common::*;
use radiosity::formfactor::{FormFactorMatrix, Method};
use radiosity::geometry::{Mesh, MeshSettings};
use radiosity::math::PI;
use radiosity::pipeline::{self, Config, Outcome, Silent};
use radiosity::scene::presets::CORNELL_LIGHT_RADIANCE;
use radiosity::scene::{cornell_box, Scene};
use radiosity::solve::jacobi::Jacobi;
use radiosity::solve::progressive::Progressive;
use radiosity::solve::series::NeumannSeries;
use radiosity::solve::{
    make_solver, multiply, run, Progress, Solution, Solver, SolverKind, StopCriteria, System,
    Transport,
};
use radiosity::{ErrorKind, Rgb};
use std::time::Instant;

/// The pipeline's default form factor method (a hemicube variant; every parameter at
/// its default, which includes the near field at `nearfield::DEFAULT_K`).
fn hemicube() -> Method {
    let m = Config::default().form_factors;
    assert!(
        matches!(m, Method::Hemicube { .. }),
        "default method: {m:?}"
    );
    m
}
/// The default hemicube with a wider near field (k = 3 instead of the default 1.5), so
/// that more pairs take the exact area-to-area factor.
fn hemicube_with_near_field() -> Method {
    let mut m = hemicube();
    if let Method::Hemicube { near_field, .. } = &mut m {
        *near_field = 3.0;
    }
    m
}
const RAYCAST_16: Method = Method::RayCast {
    samples: 16,
    seed: 1,
    near_field: radiosity::formfactor::nearfield::DEFAULT_K,
};
const ALL_SOLVERS: [SolverKind; 4] = [
    SolverKind::Jacobi,
    SolverKind::GaussSeidel,
    SolverKind::Series,
    SolverKind::Progressive,
];

/// A label of a method and its parameters, for the printed reports.
fn label(method: Method) -> String {
    format!("{method:?}")
}

fn stop(tolerance: f64, max_iterations: usize) -> StopCriteria {
    StopCriteria::new(tolerance, Some(max_iterations)).unwrap()
}

/// Run a solver from scratch until `stop`; the solution and the residual history.
fn solve_with(
    kind: SolverKind,
    system: &System,
    transport: Transport<'_>,
    stop: StopCriteria,
) -> (Solution, Vec<Progress>) {
    let mut s = make_solver(kind, system, transport).unwrap();
    let history = run(s.as_mut(), stop, |_| {});
    (s.solution(), history)
}

fn final_residual(history: &[Progress]) -> f64 {
    history.last().map_or(f64::NAN, |p| p.residual)
}

/// Solve `(I − diag(ρ_c) K) b_c = e_c` per channel by Gaussian elimination with partial
/// pivoting in f64, where `k(i, j)` is the transport from j to i (`F_ij` for the gathering
/// system).
fn dense_solve_with(system: &System, k: impl Fn(usize, usize) -> f64) -> Vec<Rgb> {
    let n = system.len();
    let mut out = vec![Rgb::ZERO; n];
    for c in 0..3 {
        let mut a = vec![0.0f64; n * n];
        for i in 0..n {
            let rho = system.reflectance[i].0[c];
            for j in 0..n {
                a[i * n + j] = -rho * k(i, j);
            }
            a[i * n + i] += 1.0;
        }
        let a0 = a.clone();
        let mut x: Vec<f64> = system.emission.iter().map(|e| e.0[c]).collect();
        for k in 0..n {
            let p = (k..n)
                .max_by(|&r, &s| a[r * n + k].abs().total_cmp(&a[s * n + k].abs()))
                .unwrap();
            if p != k {
                for j in 0..n {
                    a.swap(k * n + j, p * n + j);
                }
                x.swap(k, p);
            }
            let piv = a[k * n + k];
            assert!(piv.abs() > 1e-12, "singular system at column {k}");
            let (upper, lower) = a.split_at_mut((k + 1) * n);
            let krow = &upper[k * n..];
            for i in k + 1..n {
                let row = &mut lower[(i - k - 1) * n..(i - k) * n];
                let m = row[k] / piv;
                if m != 0.0 {
                    for j in k..n {
                        row[j] -= m * krow[j];
                    }
                    x[i] -= m * x[k];
                }
            }
        }
        for k in (0..n).rev() {
            let mut s = x[k];
            for j in k + 1..n {
                s -= a[k * n + j] * x[j];
            }
            x[k] = s / a[k * n + k];
        }
        // Check the direct solve itself: the residual of the original system.
        let mut worst = 0.0f64;
        for i in 0..n {
            let ax: f64 = (0..n).map(|j| a0[i * n + j] * x[j]).sum();
            worst = worst.max((ax - system.emission[i].0[c]).abs());
        }
        let emax = system.emission.iter().map(|e| e.0[c]).fold(0.0, f64::max);
        assert!(
            worst <= 1e-12 * emax,
            "direct solve residual {worst} (channel {c})"
        );
        for i in 0..n {
            out[i].0[c] = x[i];
        }
    }
    out
}

/// The direct solution of the gathering system `(I − diag(ρ) F) b = e`.
fn dense_solve(system: &System, f: &FormFactorMatrix) -> Vec<Rgb> {
    assert_eq!(f.len(), system.len());
    dense_solve_with(system, |i, j| f.get(i, j) as f64)
}

/// The direct solution of the system progressive refinement solves, which takes
/// reciprocity for granted: i receives `F_ji A_j / A_i` of what j shoots. The same as the
/// gathering system exactly when `A_i F_ij = A_j F_ji`.
fn dense_solve_shooting(system: &System, f: &FormFactorMatrix) -> Vec<Rgb> {
    assert_eq!(f.len(), system.len());
    let a = &system.area;
    dense_solve_with(system, |i, j| f.get(j, i) as f64 * a[j] / a[i])
}

// ---------------------------------------------------------------------------------------
// 1. Furnace
// ---------------------------------------------------------------------------------------

/// The furnace: a closed cube, ρ = 0.5 everywhere, emitted exitance e = 1 W/m²
/// everywhere (radiance 1/π), 0.25 m elements (96); its mesh, system and F.
fn furnace_scene(method: Method) -> (Scene, Mesh, System, FormFactorMatrix) {
    let scene = closed_cube(1.0, Rgb::splat(FURNACE_RHO), Rgb::splat(1.0 / PI));
    let (mesh, system, f) = pipeline_matrix(&scene, FURNACE_MESH, method);
    assert_eq!(mesh.len(), 96);
    for e in &system.emission {
        assert!((*e - Rgb::ONE).abs().max_channel() < 1e-12, "e = {e:?}");
    }
    (scene, mesh, system, f)
}
const FURNACE_RHO: f64 = 0.5;
const FURNACE_MESH: MeshSettings = MeshSettings::MaxElementSize(0.25);

/// Solve the furnace with each named solver and check B = e / (1 − ρ) = 2 W/m² at every
/// element within 0.5 %, after converging to 1e-8.
fn furnace(method: Method, progressive: bool) {
    let t0 = Instant::now();
    let (scene, mesh, system, f) = furnace_scene(method);
    let expected = 1.0 / (1.0 - FURNACE_RHO);
    eprintln!("furnace {}: {:?}", label(method), f.stats(&system.area));
    let st = stop(1e-8, 1_000_000);
    let mut runs: Vec<(&str, Solution, Vec<Progress>)> = Vec::new();
    if progressive {
        let (sol, hist) = solve_with(SolverKind::Progressive, &system, Transport::Matrix(&f), st);
        runs.push(("progressive/matrix", sol, hist));
        // Rows computed as they are shot (no stored matrix), as the pipeline does it.
        let config = Config {
            mesh: FURNACE_MESH,
            form_factors: method,
            solver: SolverKind::Progressive,
            stop: st,
            memory_budget: 0,
            hierarchical_threshold: None,
        };
        let out = pipeline::solve(&scene, &config, &Silent).unwrap();
        assert!(!out.matrix_stored);
        assert_eq!(out.system, system);
        runs.push(("progressive/rows", out.solution, out.history));
    } else {
        for kind in [
            SolverKind::Jacobi,
            SolverKind::GaussSeidel,
            SolverKind::Series,
        ] {
            let (sol, hist) = solve_with(kind, &system, Transport::Matrix(&f), st);
            runs.push((kind.name(), sol, hist));
        }
    }
    let mut failures = Vec::new();
    for (name, sol, hist) in runs {
        let res = final_residual(&hist);
        let worst = sol
            .radiosity
            .iter()
            .map(|b| ((*b - Rgb::splat(expected)).abs().max_channel()) / expected)
            .fold(0.0, f64::max);
        let mean = system.power(&sol.radiosity).0[0] / mesh.total_area();
        eprintln!(
            "furnace {} {name}: {} steps, residual {res:.3e}, mean B {mean:.6}, \
             max |B − 2|/2 = {worst:.3e}",
            label(method),
            hist.len()
        );
        assert!(res < 1e-8, "{name}: not converged, residual {res}");
        if worst >= 5e-3 {
            failures.push(format!(
                "{name}: max |B − 2|/2 = {worst:.4e}, mean B {mean:.6}"
            ));
        }
    }
    eprintln!("furnace {} took {:?}", label(method), t0.elapsed());
    assert!(
        failures.is_empty(),
        "{} furnace not uniform: {failures:?}",
        label(method)
    );
}

#[test]
fn furnace_gathering_solvers_give_e_over_one_minus_rho_hemicube() {
    furnace(hemicube(), false);
}

#[test]
fn furnace_gathering_solvers_give_e_over_one_minus_rho_hemicube_with_near_field() {
    furnace(hemicube_with_near_field(), false);
}

#[test]
fn furnace_gathering_solvers_give_e_over_one_minus_rho_raycast() {
    furnace(RAYCAST_16, false);
}

#[test]
fn furnace_progressive_gives_e_over_one_minus_rho_hemicube() {
    furnace(hemicube(), true);
}

/// Without a stored matrix, progressive refinement takes `A_i F_ij = A_j F_ji` for
/// granted (it turns the shooter's row into the column it needs), and a hemicube's F,
/// measured from points of the shooter, is not reciprocal.
#[test]
fn furnace_progressive_gives_e_over_one_minus_rho_hemicube_with_near_field() {
    furnace(hemicube_with_near_field(), true);
}

#[test]
fn furnace_progressive_gives_e_over_one_minus_rho_raycast() {
    furnace(RAYCAST_16, true);
}

// ---------------------------------------------------------------------------------------
// 2. All solvers agree with each other and with a direct solve
// ---------------------------------------------------------------------------------------

/// Every solver on one stored F of the Cornell box (~500 elements), to 1e-8; the
/// radiosities, and the direct solutions of the gathering and shooting systems.
/// Each solver's radiosity, by solver.
type PerSolver = Vec<(SolverKind, Vec<Rgb>)>;

fn cornell_all_solvers(method: Method) -> (System, PerSolver, Vec<Rgb>, Vec<Rgb>) {
    let t0 = Instant::now();
    let scene = cornell_box();
    let (mesh, system, f) = pipeline_matrix(&scene, MeshSettings::TargetElements(500), method);
    let t_ff = t0.elapsed();
    let direct = dense_solve(&system, &f);
    let shooting = dense_solve_shooting(&system, &f);
    let t_direct = t0.elapsed() - t_ff;
    eprintln!(
        "{} n={}: {:?}; gathering vs shooting system solutions differ by {:.3e}",
        label(method),
        mesh.len(),
        f.stats(&system.area),
        rel_l2(&system.area, &shooting, &direct)
    );
    let mut results = Vec::new();
    for kind in ALL_SOLVERS {
        let max = if kind == SolverKind::Progressive {
            200_000
        } else {
            100_000
        };
        let (sol, hist) = solve_with(kind, &system, Transport::Matrix(&f), stop(1e-8, max));
        let res = final_residual(&hist);
        eprintln!(
            "{} {}: {} steps, residual {res:.3e}, rel L2 vs direct {:.3e}, vs shooting {:.3e}",
            label(method),
            kind.name(),
            hist.len(),
            rel_l2(&system.area, &sol.radiosity, &direct),
            rel_l2(&system.area, &sol.radiosity, &shooting)
        );
        assert!(
            res < 1e-8,
            "{}: residual {res} after {} steps",
            kind.name(),
            hist.len()
        );
        results.push((kind, sol.radiosity));
    }
    eprintln!(
        "{}: F {t_ff:?}, direct solves {t_direct:?}, total {:?}",
        label(method),
        t0.elapsed()
    );
    (system, results, direct, shooting)
}

fn assert_all_agree(method: Method) {
    let (system, results, direct, _) = cornell_all_solvers(method);
    for (kind, b) in &results {
        let err = rel_l2(&system.area, b, &direct);
        assert!(err < 1e-6, "{}: rel L2 vs direct {err}", kind.name());
    }
    for (ka, a) in &results {
        for (kb, b) in &results {
            let d = rel_l2(&system.area, a, b);
            assert!(d < 1e-6, "{} vs {}: {d}", ka.name(), kb.name());
        }
    }
}

#[test]
fn all_solvers_agree_with_a_direct_solve_on_the_cornell_box_hemicube() {
    assert_all_agree(hemicube());
}

#[test]
fn all_solvers_agree_with_a_direct_solve_on_the_cornell_box_raycast() {
    assert_all_agree(RAYCAST_16);
}

// ---------------------------------------------------------------------------------------
// 3. Neumann series terms and Jacobi partial sums
// ---------------------------------------------------------------------------------------

#[test]
fn neumann_terms_are_powers_of_rho_f_and_jacobi_gives_the_partial_sums() {
    let t0 = Instant::now();
    let scene = cornell_box();
    let (_, system, f) = pipeline_matrix(&scene, MeshSettings::TargetElements(300), hemicube());
    let n = system.len();
    let mut series = NeumannSeries::new(&system, &f);
    let mut jacobi = Jacobi::new(&system, &f);
    assert_eq!(series.bounce(), 0);
    assert_eq!(series.term(), &system.emission[..]);
    assert_eq!(series.radiosity(), &system.emission[..]);
    // By hand: t_0 = e, t_k = ρ ⊙ (F t_{k−1}); S_k = t_0 + … + t_k.
    let mut term = system.emission.clone();
    let mut sum = system.emission.clone();
    let mut g = vec![Rgb::ZERO; n];
    for k in 1..=8 {
        multiply(&f, &term, &mut g);
        for i in 0..n {
            term[i] = system.reflectance[i].mul_rgb(g[i]);
            sum[i] += term[i];
        }
        let ps = series.step();
        let pj = jacobi.step();
        assert_eq!(ps.iteration, k);
        assert_eq!(pj.iteration, k);
        assert_eq!(series.bounce(), k);
        let e_term = rel_l2(&system.area, series.term(), &term);
        let e_sum = rel_l2(&system.area, series.radiosity(), &sum);
        let e_jac = rel_l2(&system.area, jacobi.radiosity(), series.radiosity());
        // Residual of S_k is the next term, (ρF)^{k+1} e: both solvers report it.
        let mut next = vec![Rgb::ZERO; n];
        multiply(&f, &term, &mut g);
        for i in 0..n {
            next[i] = system.reflectance[i].mul_rgb(g[i]);
        }
        let expected_res = system.fraction_of_emitted(&next);
        eprintln!(
            "bounce {k}: |term| {:.4e} W, term err {e_term:.2e}, sum err {e_sum:.2e}, \
             jacobi vs series {e_jac:.2e}, residual series {:.6e} jacobi {:.6e} expected {:.6e}",
            system.power(&term).sum(),
            ps.residual,
            pj.residual,
            expected_res
        );
        assert!(e_term < 1e-12, "term {k}: {e_term}");
        assert!(e_sum < 1e-12, "sum {k}: {e_sum}");
        assert!(e_jac < 1e-12, "jacobi {k}: {e_jac}");
        assert!((ps.residual - expected_res).abs() <= 1e-12 * expected_res);
        assert!((pj.residual - expected_res).abs() <= 1e-9 * expected_res);
    }
    eprintln!("neumann test took {:?}", t0.elapsed());
}

// ---------------------------------------------------------------------------------------
// 4. Closure (the self-check), not the energy balance
// ---------------------------------------------------------------------------------------
//
// emitted − absorbed − escaped, with "escaped" taken from F's own row sums, is an identity
// of the solve (the residual for a reciprocal F, a signed reciprocity error for the
// hemicube): a wrong F passes it. The self-check measures what escapes by rays instead,
// independently of F, and compares (crates/radiosity/tests/contacts.rs shows it failing
// on every row × 0.99, which the old balance passes).

#[test]
fn the_default_solve_closes_on_the_cornell_box() {
    let config = Config::default();
    let out = pipeline::solve(&cornell_box(), &config, &Silent).unwrap();
    let c = &out.self_check;
    eprintln!(
        "defaults: n={}, {} sweeps, residual {:.3e}, self-check {c:?}",
        out.mesh.len(),
        out.history.len(),
        final_residual(&out.history),
    );
    assert!(out.matrix_stored);
    assert!(final_residual(&out.history) < config.stop.tolerance);
    assert_closes("defaults", c, radiosity::selfcheck::CLOSURE_LIMIT);
    assert!(
        c.row_sum_max <= radiosity::selfcheck::ROW_SUM_LIMIT_EXACT,
        "{c:?}"
    );
    assert!(c.warnings.is_empty(), "{:?}", c.warnings);
}

/// Every solver on one form factor method at ~1000 elements: converged, and closing as
/// well as the method's F does (the solvers must not add to its closure error).
fn closure_all_solvers(method: Method, limit: f64) {
    let t0 = Instant::now();
    let scene = cornell_box();
    let (mesh, system, f) = pipeline_matrix(&scene, MeshSettings::TargetElements(1000), method);
    let t_ff = t0.elapsed();
    let sums = f.row_sums();
    let st = f.stats(&system.area);
    eprintln!("{} n={}: {st:?}, F in {t_ff:?}", label(method), mesh.len());
    let exact = matches!(method, Method::Hemicube { .. });
    let (tris, tri_face) = scene.triangles();
    let bvh = radiosity::accel::Bvh::build(&tris);
    let defaults = Config::default().stop;
    for kind in ALL_SOLVERS {
        let max = if kind == SolverKind::Progressive {
            1000 * mesh.len()
        } else {
            10_000
        };
        let (sol, hist) = solve_with(
            kind,
            &system,
            Transport::Matrix(&f),
            stop(defaults.tolerance, max),
        );
        // The self-check of this solution (no stored reciprocity error).
        let c =
            radiosity::selfcheck::check(&scene, &mesh, &sol, &sums, None, exact, &bvh, &tri_face);
        eprintln!(
            "closure {} {}: {} steps, residual {:.3e}, closure error {:?} (noise {:.1e}), \
             row sums ≤ {:.6}",
            label(method),
            kind.name(),
            hist.len(),
            final_residual(&hist),
            c.closure_error,
            c.probe_noise,
            c.row_sum_max
        );
        assert!(final_residual(&hist) < defaults.tolerance);
        assert_closes(&format!("{} {}", label(method), kind.name()), &c, limit);
        let row_limit = if exact {
            radiosity::selfcheck::ROW_SUM_LIMIT_EXACT
        } else {
            radiosity::selfcheck::ROW_SUM_LIMIT
        };
        assert!(c.row_sum_max <= row_limit, "{c:?}");
    }
    eprintln!("closure {} took {:?}", label(method), t0.elapsed());
}

#[test]
fn every_solver_closes_hemicube() {
    closure_all_solvers(hemicube(), radiosity::selfcheck::CLOSURE_LIMIT);
}

#[test]
fn every_solver_closes_hemicube_with_near_field() {
    closure_all_solvers(
        hemicube_with_near_field(),
        radiosity::selfcheck::CLOSURE_LIMIT,
    );
}

#[test]
fn every_solver_closes_raycast() {
    closure_all_solvers(RAYCAST_16, radiosity::selfcheck::CLOSURE_LIMIT);
}

// ---------------------------------------------------------------------------------------
// 5. Emitted power
// ---------------------------------------------------------------------------------------

#[test]
fn emitted_power_is_pi_radiance_times_light_area() {
    let config = Config {
        mesh: MeshSettings::TargetElements(300),
        ..Config::default()
    };
    let out = pipeline::solve(&cornell_box(), &config, &Silent).unwrap();
    let p = out.system.emitted_power();
    let light_area = 0.130 * 0.105;
    for c in 0..3 {
        let exact = PI * CORNELL_LIGHT_RADIANCE.0[c] * light_area;
        let rel = (p.0[c] - exact).abs() / exact;
        eprintln!(
            "emitted power channel {c}: {} W, exact {exact} W, rel {rel:.2e}",
            p.0[c]
        );
        assert!(rel < 1e-9, "channel {c}: {} vs {exact}", p.0[c]);
    }
    assert_eq!(out.energy.emitted, p);
}

// ---------------------------------------------------------------------------------------
// 6. Progress
// ---------------------------------------------------------------------------------------

#[test]
fn jacobi_residual_history_is_reported_every_step_and_decreases() {
    let scene = closed_cube(1.0, Rgb::splat(0.5), Rgb::splat(1.0 / PI));
    let (_, system, f) = pipeline_matrix(&scene, FURNACE_MESH, hemicube());
    let tol = 1e-8;
    let mut solver = make_solver(SolverKind::Jacobi, &system, Transport::Matrix(&f)).unwrap();
    let initial = solver.residual();
    let mut seen = Vec::new();
    let hist = run(solver.as_mut(), stop(tol, 1000), |p| seen.push(*p));
    eprintln!(
        "jacobi furnace: initial residual {initial:.3e}, history {:?}",
        hist.iter().map(|p| p.residual).collect::<Vec<_>>()
    );
    assert!(!hist.is_empty());
    assert_eq!(seen, hist, "on_step must see every step");
    for (k, p) in hist.iter().enumerate() {
        assert_eq!(p.iteration, k + 1);
    }
    let mut prev = initial;
    for p in &hist {
        assert!(p.residual < prev, "residual rose: {prev} → {}", p.residual);
        prev = p.residual;
    }
    for p in &hist[..hist.len() - 1] {
        assert!(
            p.residual >= tol,
            "should have stopped at step {}",
            p.iteration
        );
    }
    assert!(final_residual(&hist) < tol);
    assert_eq!(solver.residual(), final_residual(&hist));
    // Already converged: no step is taken.
    assert!(run(solver.as_mut(), stop(tol, 1000), |_| {}).is_empty());
}

#[test]
fn progressive_display_radiosity_is_closer_to_the_solution_than_radiosity() {
    let scene = cornell_box();
    let (_, system, f) = pipeline_matrix(&scene, MeshSettings::TargetElements(300), hemicube());
    // What progressive refinement converges to on this F (see the hemicube tests above).
    let mut reference = Progressive::new(&system, Transport::Matrix(&f));
    let hist = run(&mut reference, stop(1e-10, 1_000_000), |_| {});
    assert!(final_residual(&hist) < 1e-10);
    let converged = reference.radiosity().to_vec();
    let mut p = Progressive::new(&system, Transport::Matrix(&f));
    let mut shots = 0;
    for checkpoint in [1usize, 2, 5, 10, 20, 50, 100] {
        while shots < checkpoint {
            p.step();
            shots += 1;
        }
        let plain = rel_l2(&system.area, p.radiosity(), &converged);
        let display = rel_l2(&system.area, &p.display_radiosity(), &converged);
        eprintln!(
            "progressive after {shots} shots (unshot {:.3e}): radiosity err {plain:.4e}, \
             display err {display:.4e}",
            p.residual()
        );
        assert!(
            display < plain,
            "after {shots} shots: display {display} ≥ plain {plain}"
        );
    }
}

// ---------------------------------------------------------------------------------------
// 7. Memory budget
// ---------------------------------------------------------------------------------------

/// With a budget one byte short of the matrix, gathering solvers refuse with
/// `MemoryBudget` (pointing at progressive refinement), and progressive refinement
/// computes rows as it shoots and reaches the same solution as with the matrix stored.
fn memory_budget(method: Method) {
    let t0 = Instant::now();
    let scene = cornell_box();
    let settings = MeshSettings::TargetElements(300);
    let mesh = Mesh::build(scene.geometry(), settings).unwrap();
    let n = mesh.len();
    let need = FormFactorMatrix::bytes(n) as u64;
    let base = Config {
        mesh: settings,
        form_factors: method,
        // The pipeline's default tolerance; both runs shoot in the same order, so what is
        // compared is the transport (rows computed as shot versus the stored matrix).
        stop: stop(1e-4, 1_000_000),
        ..Config::default()
    };
    let small = need - 1;
    for kind in [
        SolverKind::Jacobi,
        SolverKind::GaussSeidel,
        SolverKind::Series,
    ] {
        let err = pipeline::solve(
            &scene,
            &Config {
                solver: kind,
                memory_budget: small,
                ..base
            },
            &Silent,
        )
        .err()
        .expect("a gathering solver must refuse a matrix over the budget");
        eprintln!("{}: {err}", kind.name());
        assert_eq!(err.kind, ErrorKind::MemoryBudget);
        assert!(err.message.contains("progressive"), "{}", err.message);
    }
    let rows = pipeline::solve(
        &scene,
        &Config {
            solver: SolverKind::Progressive,
            memory_budget: small,
            ..base
        },
        &Silent,
    )
    .unwrap();
    let stored = pipeline::solve(
        &scene,
        &Config {
            solver: SolverKind::Progressive,
            memory_budget: need,
            ..base
        },
        &Silent,
    )
    .unwrap();
    assert!(!rows.matrix_stored);
    assert!(stored.matrix_stored, "a budget of exactly n²·4 bytes fits");
    assert_eq!(rows.mesh.len(), n);
    let d = rel_l2(
        &rows.system.area,
        &rows.solution.radiosity,
        &stored.solution.radiosity,
    );
    let dh = rel_l2(
        &rows.system.area,
        &rows.solution.irradiance,
        &stored.solution.irradiance,
    );
    let ds = rows
        .row_sums
        .iter()
        .zip(&stored.row_sums)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    // Where the difference comes from: the two systems differ by F's non-reciprocity.
    let f = stored.matrix.as_ref().expect("stored");
    let gathering = dense_solve(&rows.system, f);
    let shooting = dense_solve_shooting(&rows.system, f);
    eprintln!(
        "{} n={n}: reciprocity error {:.3e}; rows {} shots, stored {} shots; radiosity diff \
         {d:.3e}, irradiance diff {dh:.3e}, row sum diff {ds:.3e}; rows vs direct gathering \
         {:.3e}, vs direct shooting {:.3e}; stored vs direct gathering {:.3e}; energy error \
         rows {:.3e} stored {:.3e}; {:?}",
        label(method),
        f.reciprocity_error(&rows.system.area),
        rows.history.len(),
        stored.history.len(),
        rel_l2(&rows.system.area, &rows.solution.radiosity, &gathering),
        rel_l2(&rows.system.area, &rows.solution.radiosity, &shooting),
        rel_l2(&rows.system.area, &stored.solution.radiosity, &gathering),
        rows.energy.check_error,
        stored.energy.check_error,
        t0.elapsed()
    );
    assert!(final_residual(&rows.history) < 1e-4);
    assert!(final_residual(&stored.history) < 1e-4);
    assert!(ds < 1e-6, "row sums differ by {ds}");
    // Each run solves its own system: shooting rows (with reciprocity) and the stored
    // matrix (its columns) — the same system exactly when F is reciprocal.
    let vs_shooting = rel_l2(&rows.system.area, &rows.solution.radiosity, &shooting);
    let vs_gathering = rel_l2(&rows.system.area, &stored.solution.radiosity, &gathering);
    assert!(
        vs_shooting < 1e-3,
        "rows vs direct shooting solve {vs_shooting}"
    );
    assert!(
        vs_gathering < 1e-3,
        "stored vs direct gathering solve {vs_gathering}"
    );
    if f.reciprocity_error(&rows.system.area) < 1e-6 {
        assert!(d < 1e-6, "radiosity differs by {d}");
        assert!(dh < 1e-6, "irradiance differs by {dh}");
    } else {
        // Not reciprocal (the hemicube): the two systems differ by about the reciprocity
        // error of F, aggregated; they must still agree to within a percent.
        assert!(d < 1e-2, "radiosity differs by {d}");
    }
}

#[test]
fn memory_budget_refuses_gathering_and_progressive_computes_rows_hemicube() {
    memory_budget(hemicube());
}

#[test]
fn memory_budget_refuses_gathering_and_progressive_computes_rows_raycast() {
    memory_budget(RAYCAST_16);
}

// ---------------------------------------------------------------------------------------
// 8. Thread-count determinism
// ---------------------------------------------------------------------------------------

fn solve_on_threads(threads: usize, scene: &Scene, config: &Config) -> Outcome {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
        .install(|| pipeline::solve(scene, config, &Silent).unwrap())
}

fn bits(v: &[Rgb]) -> Vec<[u64; 3]> {
    v.iter().map(|x| x.0.map(f64::to_bits)).collect()
}

#[test]
fn results_do_not_depend_on_the_thread_count() {
    let t0 = Instant::now();
    let scene = cornell_box();
    let base = Config {
        mesh: MeshSettings::TargetElements(300),
        ..Config::default()
    };
    let configs = [
        Config {
            form_factors: hemicube(),
            solver: SolverKind::Jacobi,
            ..base
        },
        Config {
            form_factors: RAYCAST_16,
            solver: SolverKind::GaussSeidel,
            ..base
        },
        Config {
            form_factors: RAYCAST_16,
            solver: SolverKind::Series,
            ..base
        },
        Config {
            form_factors: hemicube(),
            solver: SolverKind::Progressive,
            memory_budget: 0,
            // Enough shots to exercise the row path; convergence is not the point here.
            stop: stop(1e-4, 500),
            ..base
        },
    ];
    for config in &configs {
        let one = solve_on_threads(1, &scene, config);
        let two = solve_on_threads(2, &scene, config);
        let same_b = bits(&one.solution.radiosity) == bits(&two.solution.radiosity);
        let same_h = bits(&one.solution.irradiance) == bits(&two.solution.irradiance);
        let same_s = one
            .row_sums
            .iter()
            .map(|x| x.to_bits())
            .eq(two.row_sums.iter().map(|x| x.to_bits()));
        eprintln!(
            "{} {} (matrix stored {}): n={}, {} steps; identical radiosity {same_b}, \
             irradiance {same_h}, row sums {same_s}",
            label(config.form_factors),
            config.solver.name(),
            one.matrix_stored,
            one.mesh.len(),
            one.history.len()
        );
        assert!(same_b, "radiosity differs between 1 and 2 threads");
        assert!(same_h, "irradiance differs between 1 and 2 threads");
        assert!(same_s, "row sums differ between 1 and 2 threads");
        assert_eq!(one.history, two.history);
    }
    eprintln!("determinism test took {:?}", t0.elapsed());
}

// ---------------------------------------------------------------------------------------
// Found while writing the above
// ---------------------------------------------------------------------------------------

/// Regression: `Config::default()` once capped every solver at 1000 steps, so progressive
/// refinement stopped after 1000 shots, unconverged, without saying so. The default limit
/// is now the solver's own (1000 shots per element for progressive refinement).
#[test]
fn pipeline_default_stop_lets_progressive_converge() {
    let config = Config {
        mesh: MeshSettings::TargetElements(300),
        form_factors: hemicube(),
        solver: SolverKind::Progressive,
        ..Config::default()
    };
    let out = pipeline::solve(&cornell_box(), &config, &Silent).unwrap();
    let res = final_residual(&out.history);
    eprintln!(
        "progressive, default stop, n={}: {} shots, unshot {res:.3e} (tolerance {:.0e})",
        out.mesh.len(),
        out.history.len(),
        config.stop.tolerance
    );
    assert!(
        res < config.stop.tolerance,
        "stopped after {} shots with {res} of the power unshot",
        out.history.len()
    );
}

/// A floor element that straddles the plane of a one-sided wall standing on it: only its
/// part in front of the wall sees the wall's front. Ray casting used to count the Gauss
/// points behind the wall too (nothing occludes the back of the receiver itself), making
/// F about twice too large (0.360 against 0.184).
#[test]
fn raycast_counts_only_the_part_of_an_element_in_front_of_the_receiver() {
    use radiosity::formfactor::analytic::point_to_polygon;
    use radiosity::geometry::{ElementId, FaceId};
    use radiosity::Vec3;
    let wx = 0.25;
    let wall = [
        Vec3::new(wx, 0.0, 0.0),
        Vec3::new(wx, 1.0, 0.0),
        Vec3::new(wx, 1.0, 1.0),
        Vec3::new(wx, 0.0, 1.0),
    ]; // facing +x
    let floor = [
        Vec3::new(0.0, 0.0, 0.0),
        Vec3::new(0.0, 0.0, 1.0),
        Vec3::new(1.0, 0.0, 1.0),
        Vec3::new(1.0, 0.0, 0.0),
    ]; // facing +y
    let scene = quads(&[
        (floor, Rgb::splat(0.5), Rgb::splat(1.0)),
        (wall, Rgb::splat(0.5), Rgb::ZERO),
    ]);
    let (mesh, _, f) = pipeline_matrix(&scene, MeshSettings::MaxElementSize(0.5), RAYCAST_16);
    // The floor is split where the wall stands on it: its faces are the pieces, the wall
    // the last face.
    let faces = scene.geometry().faces.len() as u32;
    assert_eq!(faces, 3);
    let on_wall = mesh.face_elements(FaceId(faces - 1));
    for a in (0..faces - 1).flat_map(|f| mesh.face_elements(FaceId(f))) {
        let (p, k) = mesh.element_points(ElementId(a as u32));
        let lo = p[..k]
            .iter()
            .fold(Vec3::splat(f64::INFINITY), |m, q| m.min(*q));
        let hi = p[..k]
            .iter()
            .fold(Vec3::splat(f64::NEG_INFINITY), |m, q| m.max(*q));
        // Midpoint rule over the element, counting only points in front of the wall.
        let g = 400;
        let mut sum = 0.0;
        for i in 0..g {
            for j in 0..g {
                let x = lo.x + (i as f64 + 0.5) / g as f64 * (hi.x - lo.x);
                let z = lo.z + (j as f64 + 0.5) / g as f64 * (hi.z - lo.z);
                if x > wx {
                    sum += point_to_polygon(Vec3::new(x, 0.0, z), Vec3::Y, &wall);
                }
            }
        }
        let exact = sum / (g * g) as f64;
        let got: f64 = on_wall.clone().map(|j| f.get(a, j) as f64).sum();
        eprintln!(
            "floor element {a} x ∈ [{:.2}, {:.2}]: F to the wall {got:.5}, exact {exact:.5}",
            lo.x, hi.x
        );
        assert!(
            (got - exact).abs() <= 0.05 * exact,
            "element {a}: F = {got}, exact {exact}"
        );
    }
}

/// `Σ_j F_ij ≤ 1`: no element can send more than all its energy. Ray casting integrates
/// partly hidden pairs with sampled visibility, so a row may overshoot 1 by its estimation
/// error; issue 12 bounds that at 1.01 for every element (measured: 1.0032 at 606
/// elements, 16 rays per pair). Counting receivers seen from behind gave 1.2–1.25 on the
/// bottom elements of the blocks.
#[test]
fn raycast_row_sums_of_the_cornell_box_do_not_exceed_one() {
    let scene = cornell_box();
    let (mesh, _, f) = pipeline_matrix(&scene, MeshSettings::TargetElements(300), RAYCAST_16);
    let st = f.stats(&mesh.element_area);
    eprintln!("raycast cornell n={}: {st:?}", mesh.len());
    assert!(st.row_sum_max <= 1.01, "{st:?}");
}

/// In a closed box every row of F sums to 1, to 1e-3. Hemicube rows do so by
/// construction (the delta factors cover the whole hemisphere); the near-field pairs take
/// the exact area-to-area factor with sampled visibility instead of the hemicube's point
/// values, which must not move a row's sum off 1 by more than 1e-3, whether few pairs are
/// near (the default k = 1.5) or more (k = 3).
#[test]
fn hemicube_rows_of_a_closed_box_sum_to_one_at_the_default_and_a_wide_near_field() {
    for method in [hemicube(), hemicube_with_near_field()] {
        let (_, _, system, f) = furnace_scene(method);
        let st = f.stats(&system.area);
        eprintln!("{}: {st:?}", label(method));
        assert!(
            (st.row_sum_min - 1.0).abs() < 1e-3,
            "{}: {st:?}",
            label(method)
        );
        assert!(
            (st.row_sum_max - 1.0).abs() < 1e-3,
            "{}: {st:?}",
            label(method)
        );
    }
}
