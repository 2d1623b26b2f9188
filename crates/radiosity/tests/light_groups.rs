//! Light groups: one solve per group on a shared mesh, combined by linearity.
//!
//! The pipeline's total is the sum of its groups by construction (that identity is no
//! test of physics and is checked only as bookkeeping); what could fail is checked
//! against independent solves: the groups' sum against one solve of all lights in one
//! group, and a dimmed combination against a solve of the scene whose light was dimmed
//! in its description.

mod common;

use common::{isotropic, Builder};
use radiosity::photometry::luminaire::LuminousOpening;
use radiosity::pipeline::{combine, solve, Config, Outcome, Silent};
use radiosity::scene::{Dimming, LuminaireDesc, Scene, SceneDesc};
use radiosity::solve::StopCriteria;
use radiosity::{geometry::MeshSettings, Rgb, Vec3};
use std::sync::Arc;

/// A 4 × 3 × 3 m room of reflectance 0.6 with a box on the floor, a ceiling panel
/// (material 1, group "panel") and a luminaire near a wall (group "lum").
fn room() -> SceneDesc {
    let mut b = Builder::new();
    let walls = b.material(Rgb::splat(0.6), Rgb::ZERO);
    let panel = b.material(Rgb::splat(0.5), Rgb::new(3.0, 2.5, 2.0));
    let grey = b.material(Rgb::new(0.3, 0.4, 0.5), Rgb::ZERO);
    b.room(walls, Vec3::new(4.0, 3.0, 3.0));
    b.panel_down(panel, Vec3::new(1.0, 2.99, 1.5), 0.3);
    b.cuboid(grey, Vec3::new(2.0, 0.0, 1.0), Vec3::new(2.8, 0.7, 1.8));
    let mut d = b.desc();
    d.material_light_groups.insert(panel, "panel".into());
    let mut l = LuminaireDesc::new(
        Arc::new(isotropic(2000.0, LuminousOpening::POINT)),
        Vec3::new(3.5, 2.0, 1.5),
    );
    l.group = "lum".into();
    d.luminaires.push(l);
    d
}

fn config() -> Config {
    Config {
        mesh: MeshSettings::MaxElementSize(0.5),
        stop: StopCriteria::new(1e-8, None).unwrap(),
        ..Config::default()
    }
}

fn run(desc: &SceneDesc) -> (Scene, Outcome) {
    let scene = Scene::build(desc).expect("valid scene");
    let out = solve(&scene, &config(), &Silent).expect("solves");
    (scene, out)
}

/// The largest difference of radiosity and irradiance, relative to the largest value.
fn max_rel_diff(a: &radiosity::solve::Solution, b: &radiosity::solve::Solution) -> f64 {
    let scale = a
        .radiosity
        .iter()
        .chain(&a.irradiance)
        .map(|c| c.max_channel())
        .fold(0.0, f64::max);
    let d = a
        .radiosity
        .iter()
        .zip(&b.radiosity)
        .chain(a.irradiance.iter().zip(&b.irradiance))
        .map(|(x, y)| (*x - *y).0.iter().map(|c| c.abs()).fold(0.0, f64::max))
        .fold(0.0, f64::max);
    d / scale
}

/// Two groups solved apart add up to the solve of all lights as one group (linearity of
/// `B = E + ρ F B` with the luminaires' first bounce in E), and each group alone lights
/// the room (neither solution is zero).
#[test]
fn the_groups_add_up_to_one_solve_of_all_lights() {
    let desc = room();
    let (scene, out) = run(&desc);
    assert_eq!(scene.light_groups(), ["panel", "lum"]);
    assert_eq!(out.groups.len(), 2);
    // Bookkeeping (by construction): the total is the sum of the groups.
    let sum = combine(&out.groups, &Dimming::none()).unwrap();
    assert!(max_rel_diff(&out.solution, &sum) < 1e-12);
    for g in &out.groups {
        let lit: f64 = g.solution.irradiance.iter().map(|h| h.max_channel()).sum();
        assert!(lit > 0.0, "group {} lights nothing", g.name);
    }
    // Physics: one solve with every light in one group.
    let mut one = desc.clone();
    one.material_light_groups.clear();
    one.luminaires[0].group = String::new();
    let (scene1, out1) = run(&one);
    assert_eq!(scene1.light_groups(), ["default"]);
    assert_eq!(out1.groups.len(), 1);
    let d = max_rel_diff(&out1.solution, &out.solution);
    eprintln!("groups' sum against one solve: {d:.2e} of the largest value");
    assert!(d < 1e-5, "{d}");
}

/// `A = 0.5` combines to what a solve of the scene with A's lights at half gives, for an
/// emitting surface's group and for a luminaire's; `Scene::dimmed` scales the same lights.
#[test]
fn a_dimmed_group_equals_a_solve_with_that_light_dimmed() {
    let desc = room();
    let (scene, out) = run(&desc);
    // The panel at half: its radiance halved in the description.
    let mut d = Dimming::none();
    d.set("panel", 0.5).unwrap();
    let combined = combine(&out.groups, &d).unwrap();
    let mut half = desc.clone();
    let panel = *desc.material_light_groups.keys().next().unwrap() as usize;
    half.materials[panel].emission *= 0.5;
    let (_, out_half) = run(&half);
    let diff = max_rel_diff(&out_half.solution, &combined);
    eprintln!("panel = 0.5 against a solve at half radiance: {diff:.2e}");
    assert!(diff < 1e-5, "{diff}");
    let dimmed = scene.dimmed(&d);
    assert_eq!(
        dimmed.materials()[panel].emission,
        desc.materials[panel].emission * 0.5
    );
    // The luminaire off and the panel at 2: the panel's group alone, doubled.
    let d = Dimming::parse("lum=0,panel=2").unwrap();
    let combined = combine(&out.groups, &d).unwrap();
    let mut panel_only = desc.clone();
    panel_only.luminaires.clear();
    panel_only.materials[panel].emission *= 2.0;
    let (_, out_p) = run(&panel_only);
    let diff = max_rel_diff(&out_p.solution, &combined);
    eprintln!("lum = 0, panel = 2 against a solve of the panel at twice: {diff:.2e}");
    assert!(diff < 1e-5, "{diff}");
    assert_eq!(scene.dimmed(&d).luminaires()[0].multiplier, 0.0);
    // A group the scene lacks is an error naming it.
    let e = combine(&out.groups, &Dimming::parse("window=0.5").unwrap()).unwrap_err();
    assert!(e.to_string().contains("'window'"), "{e}");
}

/// A scene's description serialises its luminaires with their photometry and its light
/// groups (what a saved solution and a pickled scene carry), and builds the same scene.
#[test]
fn luminaires_and_groups_survive_serialisation() {
    let desc = room();
    let bytes = serde_json::to_vec(&desc).unwrap();
    let back: SceneDesc = serde_json::from_slice(&bytes).unwrap();
    assert_eq!(back, desc);
    let scene = Scene::build(&back).unwrap();
    assert_eq!(scene.light_groups(), ["panel", "lum"]);
    assert!((scene.luminaire_flux_lm() - 2000.0).abs() < 1e-9);
}

/// Issue 16: light groups on several ranks. Jacobi over 2 and 3 ranks (threads standing in
/// for MPI's) solves each group on the ranks' own rows and gives every rank the single
/// process's groups and total bit for bit, in the same order.
#[test]
fn light_groups_on_several_ranks_are_the_single_process_groups() {
    use radiosity::distribute::threads::run_ranks;
    let scene = Scene::build(&room()).expect("valid scene");
    let cfg = Config {
        stop: StopCriteria::new(1e-6, None).unwrap(),
        ..config()
    };
    let one = solve(&scene, &cfg, &Silent).expect("solves");
    assert_eq!(one.groups.len(), 2, "two light groups");
    for ranks in [2, 3] {
        let outs = run_ranks(ranks, |c| {
            radiosity::pipeline::solve_on(&scene, &cfg, &Silent, c).expect("solves")
        });
        for (r, o) in outs.iter().enumerate() {
            assert_eq!(o.groups.len(), one.groups.len());
            for (g, h) in o.groups.iter().zip(&one.groups) {
                assert_eq!(g.name, h.name);
                assert!(
                    g.solution == h.solution,
                    "group {} differs on {ranks} ranks, rank {r}",
                    g.name
                );
            }
            assert!(o.solution == one.solution, "{ranks} ranks, rank {r}");
        }
    }
}
