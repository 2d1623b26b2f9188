//! The validation suite (validation/README.md): every scene rendered by `radiosity render`
//! at its defaults, 128 × 128, against a converged Mitsuba 3 reference committed beside it.
//!
//! For each scene of `validation/thresholds.json` the test renders
//! `validation/scenes/<name>/scene.xml` to EXR (linear radiance, W/(m² sr)), reads
//! `validation/references/<name>.exr` and its noise variance from
//! `validation/references/<name>.json` (estimated from two independent halves of the
//! reference's samples), and computes the relative RMSE over all pixels and channels with
//! the reference's own noise removed in quadrature:
//! `sqrt(max(0, mean((x − ref)²) − var_ref)) / mean(ref)`. It fails when that exceeds the
//! scene's committed threshold (under `relative_rmse`). Scenes listed under
//! `benchmark_only` (the 35 000-face furnished room, a 4-minute solve on two cores) are
//! left to the benchmark: the same numbers for every scene, with our time and Mitsuba's
//! time to the same error measured side by side, come from `python3 validation/compare.py`.

mod common;

use common::{ok, TempDir};
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../validation")
}

fn read_exr(path: &Path) -> radiosity::render::Image {
    let bytes = std::fs::read(path).unwrap_or_else(|e| panic!("read {}: {e}", path.display()));
    radiosity_io::image::read_exr(&bytes).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// Relative RMSE of `x` against `reference` with the reference's noise variance removed.
fn rel_rmse(x: &radiosity::render::Image, reference: &radiosity::render::Image, var: f64) -> f64 {
    assert_eq!((x.width, x.height), (reference.width, reference.height));
    let (mut d2, mut sum) = (0.0, 0.0);
    for (a, b) in x.pixels.iter().zip(&reference.pixels) {
        for c in 0..3 {
            d2 += (a.0[c] - b.0[c]).powi(2);
            sum += b.0[c];
        }
    }
    let n = (3 * x.pixels.len()) as f64;
    (d2 / n - var).max(0.0).sqrt() / (sum / n)
}

#[test]
fn every_validation_scene_is_within_its_threshold_of_the_path_traced_reference() {
    let root = root();
    let thresholds: serde_json::Value = serde_json::from_slice(
        &std::fs::read(root.join("thresholds.json")).expect("validation/thresholds.json"),
    )
    .expect("thresholds.json is JSON");
    let thresholds = thresholds["relative_rmse"]
        .as_object()
        .expect("thresholds.json: relative_rmse");
    assert!(thresholds.len() >= 7, "the suite has at least seven scenes");
    let dir = TempDir::new("validation");
    let mut failures = Vec::new();
    for (name, limit) in thresholds {
        let limit = limit.as_f64().expect("a threshold is a number");
        let meta: serde_json::Value = serde_json::from_slice(
            &std::fs::read(root.join("references").join(format!("{name}.json")))
                .unwrap_or_else(|e| panic!("the reference of {name}: {e}")),
        )
        .expect("reference JSON");
        let var = meta["noise_variance"].as_f64().expect("noise_variance");
        let scene = root.join("scenes").join(name).join("scene.xml");
        let out = dir.join(&format!("{name}.exr"));
        let t = std::time::Instant::now();
        ok(
            &dir,
            &[
                "render",
                scene.to_str().unwrap(),
                "-o",
                out.to_str().unwrap(),
                "--width",
                "128",
                "--height",
                "128",
            ],
        );
        let seconds = t.elapsed().as_secs_f64();
        let x = read_exr(&out);
        let reference = read_exr(&root.join("references").join(format!("{name}.exr")));
        let e = rel_rmse(&x, &reference, var);
        eprintln!(
            "{name:>11}: relative RMSE {:.2} % (threshold {:.2} %; reference noise {:.2} %), {seconds:.1} s",
            100.0 * e,
            100.0 * limit,
            100.0 * var.sqrt() / (reference.pixels.iter().map(|p| p.sum()).sum::<f64>()
                / (3 * reference.pixels.len()) as f64)
        );
        if e.is_nan() || e > limit {
            failures.push(format!(
                "{name}: {:.2} % > {:.2} %",
                100.0 * e,
                100.0 * limit
            ));
        }
    }
    assert!(failures.is_empty(), "{failures:?}");
}
