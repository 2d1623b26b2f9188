//! Light groups from the command line: a scene file whose ceiling panel (`[[light]]
//! group`) and luminaire (`[[luminaire]] group`) are in two groups, solved once and
//! combined with `--dim` by `photometry`, from a saved solution and from a solve.

mod common;

use common::light_groups::write_scene;
use common::{assert_fails_cleanly, ok, read_csv, TempDir};

/// The `illuminance_lux` column of an `--elements-csv` file.
fn illuminance(dir: &TempDir, name: &str) -> Vec<f64> {
    let (header, rows) = read_csv(&dir.join(name));
    let k = header.iter().position(|h| h == "illuminance_lux").unwrap();
    rows.iter().map(|r| r[k].parse().unwrap()).collect()
}

fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

/// `--dim panel=0.5` equals half of the panel's group plus the luminaire's (each alone
/// by `--dim OTHER=0`), from a saved solution and from a solve; it equals, within the
/// solver's tolerance, a solve of the scene with the panel at half its lumens and no
/// groups; a group the scene lacks fails with the scene's groups listed and writes
/// nothing.
#[test]
fn dim_combines_the_saved_groups_as_a_solve_with_the_light_dimmed_would() {
    let dir = TempDir::new("light-groups-dim");
    write_scene(&dir, 1000.0, true);
    ok(&dir, &["solve", "scene.toml", "--save", "s.rsol"]);
    let photometry = |dim: &str, out: &str| {
        ok(
            &dir,
            &[
                "photometry",
                "--solution",
                "s.rsol",
                "--dim",
                dim,
                "--elements-csv",
                out,
            ],
        )
    };
    photometry("lum=0", "panel.csv");
    photometry("panel=0", "lum.csv");
    let run = photometry("panel=0.5", "half.csv");
    run.assert_stderr_has("light groups: panel × 0.5, lum × 1");
    let (panel, lum, half) = (
        illuminance(&dir, "panel.csv"),
        illuminance(&dir, "lum.csv"),
        illuminance(&dir, "half.csv"),
    );
    let peak = half.iter().copied().fold(0.0, f64::max);
    assert!(panel.iter().sum::<f64>() > 0.0 && lum.iter().sum::<f64>() > 0.0);
    let sum: Vec<f64> = panel.iter().zip(&lum).map(|(p, l)| 0.5 * p + l).collect();
    let d = max_abs_diff(&sum, &half);
    assert!(d <= 1e-12 * peak, "combination differs by {d} lx");
    // The same from a solve (the same mesh and form factors: the same numbers).
    ok(
        &dir,
        &[
            "photometry",
            "scene.toml",
            "--dim",
            "panel=0.5",
            "--elements-csv",
            "solved.csv",
        ],
    );
    let d = max_abs_diff(&illuminance(&dir, "solved.csv"), &half);
    assert!(d <= 1e-12 * peak, "from a solve: {d} lx");
    // Independently: the panel at 500 lm, one group.
    let other = TempDir::new("light-groups-dim-one");
    write_scene(&other, 500.0, false);
    ok(
        &other,
        &["photometry", "scene.toml", "--elements-csv", "one.csv"],
    );
    let d = max_abs_diff(&illuminance(&other, "one.csv"), &half);
    eprintln!(
        "--dim panel=0.5 against a solve at 500 lm: {:.2e} of the peak {peak:.1} lx",
        d / peak
    );
    assert!(
        d <= 2e-3 * peak,
        "against a solve at half the lumens: {d} lx"
    );
    // An unknown group.
    let run = assert_fails_cleanly(
        &dir,
        &[
            "photometry",
            "--solution",
            "s.rsol",
            "--dim",
            "window=0.5",
            "--elements-csv",
            "bad.csv",
        ],
        &["'window'", "panel, lum"],
    );
    assert!(!dir.join("bad.csv").exists(), "{}", run.describe());
}

/// Lumens read back as the same lumens under either `--convention`: the luminaire's and
/// the `[[light]]`'s illuminance per element is the same under `radiance` (179 lm/W) and
/// `cie` (683 lm/W), though the watts differ.
#[test]
fn luminaire_lumens_read_back_the_same_under_either_convention() {
    let dir = TempDir::new("light-groups-convention");
    write_scene(&dir, 1000.0, true);
    for (conv, out) in [("radiance", "r.csv"), ("cie", "c.csv")] {
        ok(
            &dir,
            &[
                "photometry",
                "scene.toml",
                "--convention",
                conv,
                "--elements-csv",
                out,
            ],
        );
    }
    let (r, c) = (illuminance(&dir, "r.csv"), illuminance(&dir, "c.csv"));
    let peak = r.iter().copied().fold(0.0, f64::max);
    let d = max_abs_diff(&r, &c);
    assert!(
        d <= 1e-9 * peak,
        "conventions differ by {d} lx (peak {peak})"
    );
}
