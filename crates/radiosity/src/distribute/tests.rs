use super::threads::run_ranks;
use super::*;
use crate::formfactor::Method;
use crate::geometry::MeshSettings;
use crate::pipeline::{self, Config, Silent};
use crate::scene::presets::cornell_box;
use crate::solve::{SolverKind, StopCriteria};

fn config(solver: SolverKind, form_factors: Method, elements: usize) -> Config {
    Config {
        mesh: MeshSettings::TargetElements(elements),
        form_factors,
        solver,
        stop: StopCriteria {
            tolerance: 1e-4,
            max_iterations: None,
        },
        ..Config::default()
    }
}

fn hemicube() -> Method {
    Method::Hemicube {
        resolution: 32,
        points: 1,
        near_field: crate::formfactor::nearfield::DEFAULT_K,
    }
}

fn raycast() -> Method {
    Method::RayCast {
        samples: 4,
        seed: 7,
        near_field: crate::formfactor::nearfield::DEFAULT_K,
    }
}

/// The partition lists every element once, in blocks of equal cost (± one element), and
/// keeps spatial neighbours together: the blocks' bounding boxes of a row of points along
/// x do not overlap.
#[test]
fn morton_partition_covers_every_element_once_in_balanced_coherent_blocks() {
    let pts: Vec<Vec3> = (0..101).map(|i| Vec3::new(i as f64, 0.0, 0.0)).collect();
    for ranks in 1..=4 {
        let p = Partition::morton(&pts, &vec![1.0; pts.len()], ranks);
        let mut seen = p.order.clone();
        seen.sort_unstable();
        assert_eq!(seen, (0..101).collect::<Vec<u32>>());
        let counts = p.counts(1);
        let (lo, hi) = (counts.iter().min().unwrap(), counts.iter().max().unwrap());
        assert!(hi - lo <= 1, "{ranks} ranks: counts {counts:?}");
        for r in 1..ranks {
            let prev_max = p.owned(r - 1).iter().max().unwrap();
            let this_min = p.owned(r).iter().min().unwrap();
            assert!(prev_max < this_min, "{ranks} ranks: blocks interleave");
        }
    }
    // Costs count, not elements: one heavy element gets a block to itself.
    let mut cost = vec![1.0; 101];
    cost[0] = 100.0;
    let p = Partition::morton(&pts, &cost, 2);
    assert_eq!(p.owned(0), &[0]);
}

/// Centroids on the upper faces of the bounds keep their place in Morton order (the code
/// is clamped to the last cell instead of wrapping to 0, the bug found in obvhs).
#[test]
fn morton_codes_of_points_on_the_upper_bound_do_not_wrap() {
    let (lo, hi) = (Vec3::ZERO, Vec3::ONE);
    assert!(morton(Vec3::ONE, lo, hi) > morton(Vec3::splat(0.99), lo, hi));
    assert_eq!(morton(Vec3::ONE, lo, hi), (1u64 << 63) - 1);
}

/// The collectives of the in-process ranks: gather in rank order, sum, max with the
/// lowest index on ties, broadcast.
#[test]
fn thread_ranks_gather_reduce_and_broadcast() {
    let out = run_ranks(3, |c| {
        let r = c.rank() as f64;
        let gathered = c.all_gather(&vec![r; c.rank() + 1]);
        let mut s = [r, 1.0];
        c.all_reduce_sum(&mut s);
        let best =
            c.all_reduce_max_loc(if c.rank() == 0 { 1.0 } else { 2.0 }, 10 - c.rank() as u64);
        let mut b = if c.rank() == 1 {
            vec![4.0, 5.0]
        } else {
            vec![]
        };
        c.broadcast(1, &mut b);
        (gathered, s, best, b, c.bytes_sent())
    });
    for (rank, (g, s, best, b, sent)) in out.into_iter().enumerate() {
        assert_eq!(g, vec![0.0, 1.0, 1.0, 2.0, 2.0, 2.0]);
        assert_eq!(s, [3.0, 3.0]);
        assert_eq!(best, (2.0, 8));
        assert_eq!(b, vec![4.0, 5.0]);
        assert!(sent > 0, "rank {rank} counted no bytes");
    }
}

/// Jacobi over 2 and 3 ranks gives the single process's radiosity and irradiance bit for
/// bit, and stops at the same sweep with the same residuals, for the hemicube and for ray
/// casting (whose rows are completed by reciprocity in the single process).
#[test]
fn distributed_jacobi_is_bit_identical_to_the_single_process_at_any_rank_count() {
    let scene = cornell_box();
    for method in [hemicube(), raycast()] {
        let cfg = config(SolverKind::Jacobi, method, 300);
        let one = pipeline::solve(&scene, &cfg, &Silent).unwrap();
        assert!(one.history.len() > 3);
        for ranks in [2, 3] {
            let outs = run_ranks(ranks, |c| {
                pipeline::solve_on(&scene, &cfg, &Silent, c).unwrap()
            });
            for (r, o) in outs.iter().enumerate() {
                assert_eq!(
                    o.solution,
                    one.solution,
                    "{} on {ranks} ranks, rank {r}",
                    method.name()
                );
                assert_eq!(o.history, one.history, "{} on {ranks} ranks", method.name());
                assert_eq!(o.row_sums, one.row_sums);
            }
        }
    }
}

fn max_relative_difference(a: &crate::solve::Solution, b: &crate::solve::Solution) -> f64 {
    let peak = b
        .radiosity
        .iter()
        .map(|v| v.0[0].max(v.0[1]).max(v.0[2]))
        .fold(0.0, f64::max);
    a.radiosity
        .iter()
        .zip(&b.radiosity)
        .map(|(x, y)| (0..3).map(|c| (x.0[c] - y.0[c]).abs()).fold(0.0, f64::max))
        .fold(0.0, f64::max)
        / peak
}

/// Block Gauss–Seidel (Gauss–Seidel inside a rank, Jacobi between ranks) and distributed
/// progressive refinement converge to the single process's answer: within a few times the
/// tolerance of the brightest radiosity, while the difference to the unconverged first
/// sweep is far larger.
#[test]
fn distributed_gauss_seidel_and_progressive_agree_with_the_single_process() {
    let scene = cornell_box();
    for solver in [SolverKind::GaussSeidel, SolverKind::Progressive] {
        let cfg = config(solver, hemicube(), 300);
        let one = pipeline::solve(&scene, &cfg, &Silent).unwrap();
        let rough = pipeline::solve(
            &scene,
            &Config {
                stop: StopCriteria {
                    tolerance: 1e-4,
                    max_iterations: Some(1),
                },
                ..cfg
            },
            &Silent,
        )
        .unwrap();
        assert!(max_relative_difference(&rough.solution, &one.solution) > 1e-2);
        for ranks in [2, 3] {
            let outs = run_ranks(ranks, |c| {
                pipeline::solve_on(&scene, &cfg, &Silent, c).unwrap()
            });
            for o in &outs {
                let d = max_relative_difference(&o.solution, &one.solution);
                assert!(d < 1e-3, "{} on {ranks} ranks: {d:.3e}", solver.name());
                assert!(o.history.last().unwrap().residual < 1e-4);
            }
            assert_eq!(outs[0].solution, outs[ranks - 1].solution);
        }
    }
}

/// Progressive refinement whose rows exceed the memory budget per rank computes each
/// shooter's row as it shoots, replicated on every rank, and splits the row sums after it
/// over the ranks: the single process's solution, row sums and history bit for bit, and
/// each rank sent its block of sums.
#[test]
fn progressive_without_stored_rows_splits_its_row_sums_and_matches_the_single_process() {
    let scene = cornell_box();
    let cfg = Config {
        memory_budget: 1 << 10,
        stop: StopCriteria {
            tolerance: 1e-3,
            max_iterations: None,
        },
        ..config(SolverKind::Progressive, hemicube(), 300)
    };
    let one = pipeline::solve(&scene, &cfg, &Silent).unwrap();
    assert!(!one.matrix_stored);
    for ranks in [2, 3] {
        let outs = run_ranks(ranks, |c| {
            let o = pipeline::solve_on(&scene, &cfg, &Silent, c).unwrap();
            (o, c.bytes_sent())
        });
        for (r, (o, sent)) in outs.iter().enumerate() {
            assert_eq!(o.solution, one.solution, "{ranks} ranks, rank {r}");
            assert_eq!(o.row_sums, one.row_sums, "{ranks} ranks, rank {r}");
            assert_eq!(o.history, one.history, "{ranks} ranks, rank {r}");
            assert!(
                *sent > 0,
                "{ranks} ranks, rank {r}: its row sums were not sent"
            );
        }
    }
}

/// The ray tracer's rows over 2 and 3 ranks (7 rows: bands of unequal height, one rank
/// with a single row) give every rank the single process's image bit for bit, with the
/// final gather.
#[test]
fn traced_rows_over_ranks_are_the_single_process_image() {
    use crate::render::raytrace::{GatherSettings, Shading, TraceSettings, Tracer};
    use crate::render::RenderSettings;
    let scene = cornell_box();
    let o = pipeline::solve(
        &scene,
        &config(SolverKind::Jacobi, hemicube(), 200),
        &Silent,
    )
    .unwrap();
    let shading = Shading::FinalGather(GatherSettings::default());
    let tracer = Tracer::new(&scene, &o.mesh, &o.solution, shading).unwrap();
    let cam = crate::scene::Camera::look_at(
        Vec3::new(0.278, 0.273, -0.8),
        Vec3::new(0.278, 0.273, 0.28),
        Vec3::Y,
        40.0,
    )
    .unwrap();
    let ts = TraceSettings::new(RenderSettings::new(9, 7, 1).unwrap(), 16, shading).unwrap();
    let one = tracer.render(&cam, &ts);
    assert!(one.pixels.iter().any(|p| p.sum() > 0.0));
    for ranks in [2, 3] {
        let outs = run_ranks(ranks, |c| (tracer.render_on(&cam, &ts, c), c.bytes_sent()));
        for (r, (img, sent)) in outs.into_iter().enumerate() {
            assert_eq!(img.pixels, one.pixels, "{ranks} ranks, rank {r}");
            // Its own band, 3 values per pixel, to every other rank.
            let rows = 7 * (r + 1) / ranks - 7 * r / ranks;
            assert_eq!(sent, (rows * 9 * 3 * 8 * (ranks - 1)) as u64, "rank {r}");
        }
    }
}
