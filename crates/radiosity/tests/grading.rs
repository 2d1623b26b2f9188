//! The mesh's grading by the direct light (`scene::grading`): finer elements where the
//! emitters' light changes fast, along the direction it changes, and the uniform mesh
//! elsewhere.

mod common;

use radiosity::geometry::{Mesh, MeshSettings};
use radiosity::{Rgb, Vec3};

/// A 1.5 m × 4 m wall in the plane x = 0 (facing +x) above an upward light strip 4 cm from
/// it at the wall's foot (0.5 m), longer than the wall (so that the light changes with
/// height, not along the wall), and a 2 m × 4 m wall 50 m away (facing −x), where the
/// light is all but uniform.
fn cove_wall() -> radiosity::scene::Scene {
    let white = Rgb::splat(0.7);
    common::quads(&[
        (
            [
                Vec3::new(0.0, 0.5, 0.0),
                Vec3::new(0.0, 2.0, 0.0),
                Vec3::new(0.0, 2.0, 4.0),
                Vec3::new(0.0, 0.5, 4.0),
            ],
            white,
            Rgb::ZERO,
        ),
        (
            [
                Vec3::new(0.04, 0.5, -4.0),
                Vec3::new(0.04, 0.5, 8.0),
                Vec3::new(0.14, 0.5, 8.0),
                Vec3::new(0.14, 0.5, -4.0),
            ],
            Rgb::ZERO,
            Rgb::splat(10.0),
        ),
        (
            [
                Vec3::new(50.0, 0.0, 0.0),
                Vec3::new(50.0, 0.0, 4.0),
                Vec3::new(50.0, 2.0, 4.0),
                Vec3::new(50.0, 2.0, 0.0),
            ],
            white,
            Rgb::ZERO,
        ),
    ])
}

/// Mean extent along y and along z of the elements of the faces whose x is near `x`, m.
fn element_extents(mesh: &Mesh, scene: &radiosity::scene::Scene, x: f64) -> (f64, f64, usize) {
    let g = scene.geometry();
    let (mut ey, mut ez, mut n) = (0.0, 0.0, 0usize);
    for e in 0..mesh.len() {
        let f = mesh.element_face[e];
        let (p, _) = g.face_points(f);
        if (p[0].x - x).abs() > 1e-9 || g.faces[f.index()].normal.x.abs() < 0.5 {
            continue;
        }
        let (pts, m) = mesh.element_points(radiosity::geometry::ElementId(e as u32));
        let ys = pts[..m].iter().map(|p| p.y);
        let zs = pts[..m].iter().map(|p| p.z);
        ey += ys.clone().fold(f64::MIN, f64::max) - ys.fold(f64::MAX, f64::min);
        ez += zs.clone().fold(f64::MIN, f64::max) - zs.fold(f64::MAX, f64::min);
        n += 1;
    }
    (ey / n as f64, ez / n as f64, n)
}

#[test]
fn a_wall_beside_a_light_strip_is_graded_along_the_fall_off_and_a_far_wall_is_not() {
    let scene = cove_wall();
    let mesh = Mesh::build(scene.geometry(), MeshSettings::MaxElementSize(0.25)).unwrap();
    let (near_y, near_z, near_n) = element_extents(&mesh, &scene, 0.0);
    let (far_y, far_z, far_n) = element_extents(&mesh, &scene, 50.0);
    // The far wall keeps the uniform 0.25 m grid: 8 × 16 elements.
    assert_eq!(far_n, 8 * 16, "far wall elements");
    assert!((far_y - 0.25).abs() < 1e-9 && (far_z - 0.25).abs() < 1e-9);
    // Beside the strip, the light falls off with height: the elements are refined along y
    // (at most 3×, the cap), and not along the wall, where the light hardly changes.
    assert!(
        (near_y - 0.25 / 3.0).abs() < 1e-9,
        "near wall: element height {near_y} m, expected 0.25/3"
    );
    assert!(
        (near_z - 0.25).abs() < 1e-9,
        "near wall: element length {near_z} m"
    );
    assert_eq!(near_n, 18 * 16);
}

#[test]
fn a_target_count_sets_the_uniform_size_and_the_grading_adds_to_it() {
    let scene = cove_wall();
    let graded = Mesh::build(scene.geometry(), MeshSettings::TargetElements(272)).unwrap();
    // Without the light the scene meshes as 6 × 16 + 8 × 16 + 48 = 272 at 0.25 m (the
    // near wall, the far wall, the 12 m strip); the grading triples the near wall's rows.
    assert_eq!(graded.len(), 18 * 16 + 8 * 16 + 48);
}
