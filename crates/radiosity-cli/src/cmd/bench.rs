//! `radiosity bench`: the scaling table (time and peak heap per phase against element
//! count, per form factor method and solver) and BVH ray throughput.
//!
//! Timings are wall-clock on whatever machine runs it; compare ratios and trends, not
//! absolute numbers from a shared machine.

use crate::args::{BenchArgs, BenchKind, SolverArg};
use crate::progress::{human_bytes, Reporter};
use anyhow::Result;
use radiosity::accel::{Bvh, Ray};
use radiosity::formfactor::Method;
use radiosity::geometry::MeshSettings;
use radiosity::math::SplitMix64;
use radiosity::pipeline::{self, Config};
use radiosity::render::{render, RenderSettings};
use radiosity::solve::StopCriteria;
use radiosity::Vec3;
use std::time::Instant;

pub fn run(args: &BenchArgs) -> Result<()> {
    match args.kind {
        BenchKind::Pipeline => pipeline_table(args),
        BenchKind::Rays => rays(args),
    }
}

/// The sizes of the quick table and of the --full one.
pub const QUICK_SIZES: [usize; 2] = [1000, 4000];
pub const FULL_SIZES: [usize; 3] = [1000, 4000, 16000];
/// The largest ray-cast size of the quick table and of the --full one.
pub const QUICK_RAYCAST_MAX: usize = 1000;
pub const FULL_RAYCAST_MAX: usize = 16000;

/// The solvers of the quick table and of the --full one.
pub const QUICK_SOLVERS: [SolverArg; 1] = [SolverArg::Jacobi];
pub const FULL_SOLVERS: [SolverArg; 2] = [SolverArg::Jacobi, SolverArg::Progressive];

/// The sizes, ray-casting limit and solvers a run uses: the flags if given, else the
/// quick or (--full) the long table's.
fn table_sizes(args: &BenchArgs) -> (Vec<usize>, usize, Vec<SolverArg>) {
    let sizes = args.sizes.clone().unwrap_or_else(|| {
        if args.full {
            FULL_SIZES.to_vec()
        } else {
            QUICK_SIZES.to_vec()
        }
    });
    let raycast_max = args.raycast_max.unwrap_or(if args.full {
        FULL_RAYCAST_MAX
    } else {
        QUICK_RAYCAST_MAX
    });
    let solvers = args.solvers.clone().unwrap_or_else(|| {
        if args.full {
            FULL_SOLVERS.to_vec()
        } else {
            QUICK_SOLVERS.to_vec()
        }
    });
    (sizes, raycast_max, solvers)
}

fn pipeline_table(args: &BenchArgs) -> Result<()> {
    let scene = radiosity::scene::cornell_box();
    let (sizes, raycast_max, solvers) = table_sizes(args);
    let budget = crate::config::memory_budget_bytes(args.memory_budget)?;
    println!(
        "Cornell box, {} threads, memory budget {}, tolerance {:.0e}, {} table{}",
        rayon::current_num_threads(),
        human_bytes(budget),
        args.tolerance,
        if args.full { "the full" } else { "the quick" },
        if args.full {
            ""
        } else {
            " (--full: up to 16 000 elements, ray casting and the progressive solver too; about 7 minutes)"
        }
    );
    println!(
        "| elements | form factors | solver | F stored | mesh+bvh s | form factors s | solve s | steps | row sums s | render {0}² s | total s | peak heap | balance error |",
        args.render
    );
    println!("|---:|---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
    for &n in &sizes {
        for &m in &args.methods {
            let method = match m {
                crate::args::FormFactorArg::Hemicube => Config::default().form_factors,
                crate::args::FormFactorArg::Raycast => Method::RayCast {
                    samples: 16,
                    seed: 1,
                    near_field: radiosity::formfactor::nearfield::DEFAULT_K,
                },
            };
            if matches!(method, Method::RayCast { .. }) && n > raycast_max {
                println!("| {n} | raycast | – | – | skipped: above --raycast-max {raycast_max} (n² pairs) | | | | | | | | |");
                continue;
            }
            for &s in &solvers {
                let solver = crate::config::solver_kind(s);
                let fits = radiosity::formfactor::FormFactorMatrix::bytes(n) <= budget as u128;
                if !fits && solver.needs_matrix() {
                    println!(
                        "| {n} | {} | {} | – | refused: dense F needs {} | | | | | | | | |",
                        method.name(),
                        solver.name(),
                        human_bytes(radiosity::formfactor::FormFactorMatrix::bytes(n) as u64)
                    );
                    continue;
                }
                let config = Config {
                    mesh: MeshSettings::TargetElements(n),
                    form_factors: method,
                    solver,
                    stop: StopCriteria::new(args.tolerance, None)?,
                    memory_budget: budget,
                    hierarchical_threshold: None,
                };
                crate::alloc::reset_peak();
                let rep = Reporter::new(true);
                let start = Instant::now();
                let o = pipeline::solve(&scene, &config, &rep)?;
                let mut render_s = 0.0;
                if args.render > 0 {
                    let t = Instant::now();
                    let verts = o.mesh.vertex_values(&o.solution.radiosity);
                    let settings = RenderSettings::new(args.render, args.render, 3)?;
                    let _img = render(
                        scene.geometry(),
                        &o.mesh,
                        &verts,
                        &scene.cameras()[0],
                        &settings,
                    );
                    render_s = t.elapsed().as_secs_f64();
                }
                let total = start.elapsed().as_secs_f64();
                let phase = |name: &str| -> f64 {
                    rep.phases()
                        .iter()
                        .filter(|p| p.name == name)
                        .map(|p| p.seconds)
                        .sum()
                };
                let peak = rep
                    .phases()
                    .iter()
                    .map(|p| p.peak_heap_bytes)
                    .max()
                    .unwrap_or(0);
                println!(
                    "| {} | {} | {} | {} | {:.2} | {:.2} | {:.2} | {} | {:.2} | {:.2} | {:.2} | {} | {:.1e} |",
                    o.mesh.len(),
                    method.name(),
                    solver.name(),
                    if o.matrix_stored { "yes" } else { "no" },
                    phase("mesh") + phase("bvh") + 0.0,
                    phase("form_factors") + 0.0,
                    phase("solve") + 0.0,
                    o.history.len(),
                    phase("row_sums") + 0.0,
                    render_s,
                    total,
                    human_bytes(peak),
                    o.energy.check_error
                );
            }
        }
    }
    Ok(())
}

/// Reproducible random points and directions.
struct Rng(SplitMix64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0.next_f64()
    }
    fn direction(&mut self) -> Vec3 {
        let z = 2.0 * self.next() - 1.0;
        let phi = std::f64::consts::TAU * self.next();
        let r = (1.0 - z * z).max(0.0).sqrt();
        Vec3::new(r * phi.cos(), r * phi.sin(), z)
    }
}

fn rays(args: &BenchArgs) -> Result<()> {
    use rayon::prelude::*;
    let scene = radiosity::scene::cornell_box();
    let (tris, _) = scene.triangles();
    let t = Instant::now();
    let bvh = Bvh::build(&tris);
    let build = t.elapsed();
    let b = scene.bounds();
    let n = args.rays;
    let mut rng = Rng(SplitMix64(7));
    // Incoherent rays: uniform origins inside the box, uniform directions; occlusion
    // rays between two uniform interior points.
    let rays: Vec<(Ray, Vec3)> = (0..n)
        .map(|_| {
            let mut p = || {
                Vec3::new(
                    b.min.x + (b.max.x - b.min.x) * rng.next(),
                    b.min.y + (b.max.y - b.min.y) * rng.next(),
                    b.min.z + (b.max.z - b.min.z) * rng.next(),
                )
            };
            let o = p();
            let q = p();
            (Ray::new(o, rng.direction()), q - o)
        })
        .collect();
    let stats: (u64, u64, u64) = rays
        .iter()
        .take(100_000)
        .map(|(r, _)| {
            let (h, s) = bvh.closest_hit_stats(r, 0.0, f64::INFINITY);
            (
                s.primitive_tests as u64,
                s.nodes_visited as u64,
                h.is_some() as u64,
            )
        })
        .fold((0, 0, 0), |a, b| (a.0 + b.0, a.1 + b.1, a.2 + b.2));
    let sample = rays.len().min(100_000) as f64;
    println!(
        "Cornell box BVH: {} triangles, built in {:.3} ms; per closest-hit ray: {:.2} triangle tests, {:.2} node tests, {:.1} % hit",
        bvh.len(),
        build.as_secs_f64() * 1e3,
        stats.0 as f64 / sample,
        stats.1 as f64 / sample,
        100.0 * stats.2 as f64 / sample
    );
    for threads in [1, rayon::current_num_threads()] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()?;
        let (closest, occl) = pool.install(|| {
            let t = Instant::now();
            let hits: usize = rays
                .par_iter()
                .filter(|(r, _)| bvh.closest_hit(r, 0.0, f64::INFINITY, |_| false).is_some())
                .count();
            let closest = n as f64 / t.elapsed().as_secs_f64();
            let t = Instant::now();
            let blocked: usize = rays
                .par_iter()
                .filter(|(r, d)| bvh.occluded(&Ray::new(r.origin, *d), 1e-9, 1.0 - 1e-9, |_| false))
                .count();
            let occl = n as f64 / t.elapsed().as_secs_f64();
            std::hint::black_box((hits, blocked));
            (closest, occl)
        });
        println!(
            "{threads} thread(s): closest hit {:.2} M rays/s, occlusion {:.2} M rays/s ({n} incoherent rays)",
            closest / 1e6,
            occl / 1e6
        );
    }
    Ok(())
}
