//! Rendering: watertightness at element T-junctions, radiance units, orientation.

use radiosity::geometry::{Mesh, MeshSettings};
use radiosity::render::{render, RenderSettings};
use radiosity::scene::{cornell_box, Camera};
use radiosity::{Rgb, Vec3};

/// Render with a constant radiosity of 1 W/m² on every element.
fn constant_render(mesh: &Mesh, camera: &Camera, size: usize) -> radiosity::render::Image {
    let scene = cornell_box();
    let verts = mesh.vertex_values(&vec![Rgb::ONE; mesh.len()]);
    render(
        scene.geometry(),
        mesh,
        &verts,
        camera,
        &RenderSettings::new(size, size, 2).unwrap(),
    )
}

#[test]
fn a_view_from_inside_the_cornell_box_has_no_cracks() {
    // Every face subdivides differently (element edges of different surfaces meet in
    // T-junctions along the box's edges); looking into a corner from inside, every
    // sample must land on a front face: no background, no back face.
    let scene = cornell_box();
    for settings in [
        MeshSettings::TargetElements(777),
        MeshSettings::MaxElementSize(0.037),
    ] {
        let mesh = Mesh::build(scene.geometry(), settings).unwrap();
        for (eye, target) in [
            (Vec3::new(0.15, 0.4, 0.15), Vec3::new(0.0, 0.5488, 0.5592)),
            (Vec3::new(0.2, 0.45, 0.2), Vec3::new(0.556, 0.5488, 0.5592)),
            (Vec3::new(0.3, 0.5, 0.28), Vec3::new(0.278, 0.5488, 0.28)), // the light's edges
        ] {
            let cam = Camera::look_at(eye, target, Vec3::Y, 70.0).unwrap();
            let img = constant_render(&mesh, &cam, 160);
            let expected = 1.0 / std::f64::consts::PI;
            for (k, p) in img.pixels.iter().enumerate() {
                assert!(
                    (p.0[0] - expected).abs() < 1e-9,
                    "pixel {k} of a view towards {target}: {p:?} (a crack or a back face)"
                );
            }
        }
    }
}

#[test]
fn pixels_hold_radiance_b_over_pi_and_the_red_wall_is_on_the_left() {
    let scene = cornell_box();
    let mesh = Mesh::build(scene.geometry(), MeshSettings::TargetElements(300)).unwrap();
    // Radiosity = reflectance, so the image shows each wall's colour.
    let b: Vec<Rgb> = mesh
        .element_face
        .iter()
        .map(|&f| scene.face_reflectance(f))
        .collect();
    let verts = mesh.vertex_values(&b);
    let img = render(
        scene.geometry(),
        &mesh,
        &verts,
        &scene.cameras()[0],
        &RenderSettings::new(100, 100, 1).unwrap(),
    );
    let red = radiosity::scene::presets::CORNELL_RED;
    let green = radiosity::scene::presets::CORNELL_GREEN;
    let left = img.get(3, 50);
    let right = img.get(96, 50);
    for c in 0..3 {
        assert!(
            (left.0[c] - red.0[c] / std::f64::consts::PI).abs() < 1e-9,
            "{left:?}"
        );
        assert!(
            (right.0[c] - green.0[c] / std::f64::consts::PI).abs() < 1e-9,
            "{right:?}"
        );
    }
}
