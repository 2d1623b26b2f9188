//! Form factors computed once and reused: `solve_with` must give exactly what `solve`
//! gives, and must refuse a matrix made for another mesh.

use radiosity::error::ErrorKind;
use radiosity::geometry::MeshSettings;
use radiosity::pipeline::{
    form_factor_key, prepare, solve, solve_with, Config, Outcome, Prepared, Silent,
};
use radiosity::scene::{presets::cornell_box_desc, Scene};
use radiosity::solve::SolverKind;
use radiosity::Rgb;

fn config(elements: usize, solver: SolverKind) -> Config {
    Config {
        mesh: MeshSettings::TargetElements(elements),
        solver,
        ..Config::default()
    }
}

/// The Cornell box with the material `name`'s reflectance set to `rho`.
fn repainted(name: &str, rho: Rgb) -> Scene {
    let mut d = cornell_box_desc();
    for m in d.materials.iter_mut().filter(|m| m.name == name) {
        m.reflectance = rho;
    }
    Scene::build(&d).expect("valid variant")
}

fn same(a: &Outcome, b: &Outcome) {
    assert_eq!(a.solution, b.solution);
    assert_eq!(a.matrix, b.matrix);
    assert_eq!(a.history, b.history);
    assert_eq!(a.row_sums, b.row_sums);
}

/// The matrix of the base scene, reused for a variant that meshes alike, gives that
/// variant's own solve bit for bit: with Jacobi, and with progressive refinement (which
/// transposes the matrix it is given and back).
#[test]
fn shared_form_factors_give_the_plain_solve() {
    let base = Scene::build(&cornell_box_desc()).unwrap();
    // The light's own reflectance does not grade the mesh (emitting faces are not
    // graded, and an emitter's light on others does not depend on it): same mesh.
    let variant = repainted("light", Rgb::new(0.3, 0.3, 0.3));
    for solver in [SolverKind::Jacobi, SolverKind::Progressive] {
        let cfg = config(150, solver);
        let p = prepare(&base, &cfg, &Silent).unwrap();
        assert_eq!(p.key(), form_factor_key(&base, &cfg).unwrap());
        assert_eq!(form_factor_key(&variant, &cfg).unwrap(), p.key());
        let plain = solve(&variant, &cfg, &Silent).unwrap();
        let reused = solve_with(&variant, &cfg, &Silent, p.clone()).unwrap();
        same(&plain, &reused);
        assert_eq!(plain.matrix.as_ref(), Some(p.matrix()));
    }
}

/// A matrix for another mesh (another element count) is refused with a mismatch, and
/// so is the hierarchical solver, which has no matrix.
#[test]
fn form_factors_of_another_mesh_are_refused() {
    let base = Scene::build(&cornell_box_desc()).unwrap();
    let p = prepare(&base, &config(60, SolverKind::Jacobi), &Silent).unwrap();
    let e = solve_with(&base, &config(150, SolverKind::Jacobi), &Silent, p.clone())
        .err()
        .expect("a mismatch");
    assert_eq!(e.kind, ErrorKind::Mismatch, "{e}");
    assert!(e.message.contains("another mesh"), "{e}");
    let e = solve_with(
        &base,
        &config(60, SolverKind::Hierarchical),
        &Silent,
        p.clone(),
    )
    .err()
    .expect("no matrix to share");
    assert_eq!(e.kind, ErrorKind::InvalidConfig, "{e}");
    let m = p.into_matrix();
    let wrong = radiosity::pipeline::FormFactorKey {
        elements: m.len() + 1,
        fingerprint: 0,
    };
    assert_eq!(
        Prepared::new(wrong, m).unwrap_err().kind,
        ErrorKind::Mismatch
    );
}
