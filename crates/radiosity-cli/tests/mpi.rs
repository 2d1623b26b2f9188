//! The `radiosity` binary under `mpirun` (built with `--features mpi`): distributed
//! solves give the single process's answers, rank 0 alone prints and writes, and a rank
//! that dies ends the run without output. OpenMPI on this one machine, loopback only,
//! allowed to run as root (CI does), oversubscribed (3 ranks on 2 cores).
//!
//! Run with `cargo test --workspace --features radiosity-cli/mpi --test mpi` after
//! `scripts/mpi-setup.sh`.

#![cfg(feature = "mpi")]

mod common;

use common::{radiosity, read_csv, Run, TempDir, BIN};
use std::process::Command;

/// The small Cornell box every test solves: about 400 elements, coarse hemicubes, one
/// thread per rank (so that 3 ranks on 2 cores stay quick).
const SCENE: &[&str] = &[
    "builtin:cornell",
    "--elements",
    "400",
    "--hemicube-res",
    "32",
    "--hemicubes-per-axis",
    "1",
    "--threads",
    "1",
];

/// `mpirun -np N radiosity ARGS` in `dir`, with what OpenMPI needs as root on loopback.
fn mpirun(dir: &TempDir, np: usize, args: &[&str], env: &[(&str, &str)]) -> Run {
    let mut cmd = Command::new("mpirun");
    cmd.args([
        "--oversubscribe",
        "--bind-to",
        "none",
        "-np",
        &np.to_string(),
        BIN,
    ])
    .args(args)
    .current_dir(&dir.path)
    .env_remove("RAYON_NUM_THREADS")
    .env("OMPI_ALLOW_RUN_AS_ROOT", "1")
    .env("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1")
    .env("OMPI_MCA_btl", "self,vader")
    .env("OMPI_MCA_btl_vader_single_copy_mechanism", "none")
    .env("OMPI_MCA_oob_tcp_if_include", "lo")
    .env("OMPI_MCA_btl_tcp_if_include", "lo")
    .env("OMPI_MCA_rmaps_base_oversubscribe", "1");
    for (k, v) in env {
        cmd.env(k, v);
    }
    let out = cmd
        .output()
        .expect("start mpirun (scripts/mpi-setup.sh installs it)");
    Run {
        status: out.status,
        stdout: String::from_utf8_lossy(&out.stdout).into_owned(),
        stderr: String::from_utf8_lossy(&out.stderr).into_owned(),
        args: std::iter::once(format!("(mpirun -np {np})"))
            .chain(args.iter().map(|s| s.to_string()))
            .collect(),
    }
}

fn with_scene<'a>(head: &[&'a str], tail: &[&'a str]) -> Vec<&'a str> {
    let mut v = head.to_vec();
    v.extend_from_slice(SCENE);
    v.extend_from_slice(tail);
    v
}

/// Jacobi: `solve --csv` under `mpirun -np 2` and `-np 3` is byte for byte the plain
/// single-process run's (which the feature build runs without mpirun, as before); each
/// rank prints its progress lines, rank 0 alone the summary and the "wrote" line, and
/// the summary reports the same sweep count.
#[test]
fn jacobi_csv_is_byte_identical_at_two_and_three_ranks() {
    let dir = TempDir::new("mpi-jacobi");
    let plain = radiosity(
        &dir,
        &with_scene(&["solve"], &["--solver", "jacobi", "--csv", "one.csv"]),
    );
    plain.assert_ok();
    plain.assert_stderr_lacks("rank 0/");
    let one = dir.read("one.csv");
    assert!(one.len() > 10_000, "{} bytes", one.len());
    let sweeps = |r: &Run| {
        r.stderr
            .lines()
            .find(|l| l.starts_with("solver jacobi:"))
            .map(|l| l.split(',').next().unwrap().to_string())
            .unwrap_or_else(|| panic!("no solver line:\n{}", r.describe()))
    };
    for np in [2, 3] {
        let name = format!("np{np}.csv");
        let run = mpirun(
            &dir,
            np,
            &with_scene(&["solve"], &["--solver", "jacobi", "--csv", &name]),
            &[],
        );
        run.assert_ok();
        for r in 0..np {
            run.assert_stderr_has(&format!("rank {r}/{np}: form_factors started"));
            run.assert_stderr_has(&format!("rank {r}/{np}: solve done"));
        }
        assert_eq!(
            run.stderr.matches("wrote ").count(),
            1,
            "{}",
            run.describe()
        );
        assert_eq!(
            run.stderr.matches("scene: ").count(),
            1,
            "{}",
            run.describe()
        );
        assert_eq!(sweeps(&run), sweeps(&plain));
        assert!(
            dir.read(&name) == one,
            "-np {np}: the CSV differs from the single run's"
        );
    }
}

/// The largest difference of radiosity between two CSVs, relative to the brightest
/// radiosity of the first.
fn radiosity_difference(a: &std::path::Path, b: &std::path::Path) -> f64 {
    let (ha, ra) = read_csv(a);
    let (_, rb) = read_csv(b);
    assert_eq!(ra.len(), rb.len());
    let cols: Vec<usize> = (0..ha.len())
        .filter(|&k| ha[k].starts_with("radiosity_"))
        .collect();
    assert_eq!(cols.len(), 3, "{ha:?}");
    let num = |s: &str| s.parse::<f64>().unwrap();
    let peak = ra
        .iter()
        .flat_map(|r| cols.iter().map(|&c| num(&r[c])))
        .fold(0.0, f64::max);
    let diff = ra
        .iter()
        .zip(&rb)
        .flat_map(|(x, y)| cols.iter().map(move |&c| (num(&x[c]) - num(&y[c])).abs()))
        .fold(0.0, f64::max);
    diff / peak
}

/// Gauss–Seidel (block Jacobi between ranks) and progressive refinement (shooter chosen
/// across ranks) under `mpirun -np 2` agree with the single process within a few times
/// the solver tolerance, where one sweep or shot alone is far off; the hierarchical
/// solver, whose link factors are split over the ranks (its tree and sweeps replicated),
/// gives the single process's CSV exactly under `-np 2` and `-np 3`.
#[test]
fn gauss_seidel_progressive_and_hierarchical_agree_with_one_process() {
    let dir = TempDir::new("mpi-agree");
    for solver in ["gauss-seidel", "progressive"] {
        let one = format!("{solver}-one.csv");
        let two = format!("{solver}-two.csv");
        let rough = format!("{solver}-rough.csv");
        radiosity(
            &dir,
            &with_scene(&["solve"], &["--solver", solver, "--csv", &one]),
        )
        .assert_ok();
        radiosity(
            &dir,
            &with_scene(
                &["solve"],
                &["--solver", solver, "--max-iterations", "1", "--csv", &rough],
            ),
        )
        .assert_ok();
        mpirun(
            &dir,
            2,
            &with_scene(&["solve"], &["--solver", solver, "--csv", &two]),
            &[],
        )
        .assert_ok();
        let d = radiosity_difference(&dir.join(&one), &dir.join(&two));
        assert!(d < 1e-3, "{solver}: {d:.3e}");
        let far = radiosity_difference(&dir.join(&one), &dir.join(&rough));
        assert!(far > 1e-2, "{solver}: one step is already {far:.3e} off");
    }
    let args = |csv: &'static str| {
        vec![
            "solve",
            "builtin:cornell",
            "--solver",
            "hierarchical",
            "--elements",
            "300",
            "--threads",
            "1",
            "--csv",
            csv,
        ]
    };
    radiosity(&dir, &args("h-one.csv")).assert_ok();
    mpirun(&dir, 2, &args("h-two.csv"), &[]).assert_ok();
    mpirun(&dir, 3, &args("h-three.csv"), &[]).assert_ok();
    assert!(dir.read("h-one.csv") == dir.read("h-two.csv"));
    assert!(dir.read("h-one.csv") == dir.read("h-three.csv"));
}

/// A rank that dies mid-run ends the whole run: a non-zero exit, mpirun's message naming
/// the rank, every rank's phase in its progress lines, and no output file (nor a
/// temporary one) left. The test-only RADIOSITY_TEST_ABORT makes rank 1 abort in its
/// first solver sweep: after the sweep's first exchange, so every rank has begun the
/// solve by then and the phase lines are certain (in its form factors, rank 0 or 2 could
/// be killed before printing any).
#[test]
fn a_rank_that_dies_ends_the_run_without_output() {
    let dir = TempDir::new("mpi-fault");
    let run = mpirun(
        &dir,
        3,
        &with_scene(&["solve"], &["--csv", "out.csv", "--json", "out.json"]),
        &[("RADIOSITY_TEST_ABORT", "1:solve")],
    );
    assert!(!run.status.success(), "{}", run.describe());
    run.assert_stderr_has("rank 1/3: aborting in solve");
    run.assert_stderr_has("rank 1 ");
    for r in 0..3 {
        run.assert_stderr_has(&format!("rank {r}/3: form_factors done"));
        run.assert_stderr_has(&format!("rank {r}/3: solve started"));
    }
    assert!(dir.entries().is_empty(), "left {:?}", dir.entries());
}

/// `render` and `export` under `mpirun -np 2`: the solve is distributed, the ray tracer
/// traces a band of rows on each rank, and rank 0 alone writes, the same bytes as the
/// single process writes (the solution and every pixel are the same bit for bit).
#[test]
fn render_and_export_under_mpirun_write_the_single_process_files() {
    let dir = TempDir::new("mpi-render");
    let render = |out: &'static str| {
        with_scene(
            &["render"],
            &[
                "--width",
                "48",
                "--height",
                "36",
                "--samples",
                "1",
                "-o",
                out,
            ],
        )
    };
    let export = |out: &'static str| with_scene(&["export"], &["-o", out]);
    radiosity(&dir, &render("one.png")).assert_ok();
    radiosity(&dir, &export("one.ply")).assert_ok();
    let r = mpirun(&dir, 2, &render("two.png"), &[]);
    r.assert_ok();
    assert_eq!(r.stderr.matches("wrote ").count(), 1, "{}", r.describe());
    mpirun(&dir, 2, &export("two.ply"), &[]).assert_ok();
    assert!(dir.read("one.png") == dir.read("two.png"));
    assert!(dir.read("one.ply") == dir.read("two.ply"));
}

/// Light groups under `mpirun -np 2`: `photometry --dim panel=0.5` of the two-group room
/// (a ceiling panel and an IES luminaire, each its own group) writes the single
/// process's per-element illuminance byte for byte (the distributed Jacobi solves every
/// group on the ranks' rows, and the groups are combined after).
#[test]
fn light_groups_under_mpirun_are_the_single_process_groups() {
    let dir = TempDir::new("mpi-light-groups");
    common::light_groups::write_scene(&dir, 1000.0, true);
    let args = |out: &'static str| {
        [
            "photometry",
            "scene.toml",
            "--solver",
            "jacobi",
            "--dim",
            "panel=0.5",
            "--elements-csv",
            out,
            "--threads",
            "1",
        ]
    };
    let plain = radiosity(&dir, &args("one.csv"));
    plain.assert_ok();
    plain.assert_stderr_has("light groups: panel × 0.5, lum × 1");
    let one = dir.read("one.csv");
    let rows = one.iter().filter(|&&b| b == b'\n').count();
    assert!(rows > 50, "{rows} rows");
    let run = mpirun(&dir, 2, &args("np2.csv"), &[]);
    run.assert_ok();
    run.assert_stderr_has("rank 1/2: solve done");
    assert!(
        dir.read("np2.csv") == one,
        "-np 2: the illuminance CSV differs from the single run's"
    );
}
