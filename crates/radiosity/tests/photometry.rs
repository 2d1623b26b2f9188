//! Photometric views: the scalar rasterizer agrees with the radiance one, and a solved
//! Cornell box's luminance in false colour puts the light at the top of the scale and
//! spreads the walls over the rest of it.

use radiosity::formfactor::Method;
use radiosity::geometry::{Mesh, MeshSettings};
use radiosity::photometry::{per_element, Convention};
use radiosity::pipeline::{solve, Config, Silent};
use radiosity::render::falsecolour::{false_colour, ColourScale, Legend, Scale, BACKGROUND};
use radiosity::render::{
    render, render_scalar, render_scalar_samples, surface_pixels, RenderSettings, Sample,
};
use radiosity::scene::cornell_box;
use radiosity::Rgb;
use std::f64::consts::PI;

/// The false colours of the pixels that see walls only, under `scale`.
fn walls_in(img: &radiosity::render::ScalarSamples, scale: &ColourScale) -> Vec<[u8; 3]> {
    let legend = Legend {
        unit: "cd/m²".into(),
    };
    let fc = false_colour(img, scale, &legend).unwrap();
    (0..img.height)
        .flat_map(|y| (0..img.width).map(move |x| (x, y)))
        .filter(|&(x, y)| {
            img.pixel(x, y)
                .iter()
                .all(|s| matches!(s, Sample::Surface(_)))
        })
        .map(|(x, y)| fc.get(x, y))
        .collect()
}

/// The scalar view is the radiance one's red channel × π / coverage.
#[test]
fn the_scalar_view_is_the_radiance_view_without_pi_or_colour() {
    let scene = cornell_box();
    let mesh = Mesh::build(scene.geometry(), MeshSettings::TargetElements(300)).unwrap();
    let b: Vec<Rgb> = mesh
        .element_face
        .iter()
        .map(|&f| scene.face_reflectance(f))
        .collect();
    let red: Vec<f64> = b.iter().map(|c| c.0[0]).collect();
    let settings = RenderSettings::new(64, 48, 3).unwrap();
    let cam = &scene.cameras()[0];
    let rgb = render(
        scene.geometry(),
        &mesh,
        &mesh.vertex_values(&b),
        cam,
        &settings,
    );
    let s = render_scalar(
        scene.geometry(),
        &mesh,
        &mesh.vertex_values(&red),
        cam,
        &settings,
    );
    assert_eq!((s.width, s.height), (64, 48));
    let mut covered = 0;
    for k in 0..s.values.len() {
        // Radiance averages over all samples (background black), the scalar over the
        // covered ones: value × coverage / π is the red radiance.
        let want = rgb.pixels[k].0[0];
        assert!(
            (s.values[k] * s.coverage[k] / PI - want).abs() < 1e-12,
            "pixel {k}"
        );
        assert!((0.0..=1.0).contains(&s.coverage[k]));
        if s.coverage[k] == 1.0 {
            covered += 1;
        }
    }
    assert!(covered > s.values.len() / 2);
    // The red wall, on the left: its reflectance itself, no π.
    let left = s.values[24 * 64 + 2];
    assert!(
        (left - radiosity::scene::presets::CORNELL_RED.0[0]).abs() < 1e-9,
        "{left}"
    );
}

#[test]
fn cornell_luminance_in_false_colour() {
    let scene = cornell_box();
    let config = Config {
        mesh: MeshSettings::TargetElements(400),
        form_factors: Method::Hemicube {
            resolution: 32,
            points: 1,
            near_field: 0.0,
        },
        ..Config::default()
    };
    let out = solve(&scene, &config, &Silent).unwrap();
    let c = Convention::RADIANCE;
    let p = per_element(&out.solution, &c).unwrap();
    let mesh = &out.mesh;
    // Every element: luminance = K Y(B)/π; the light's at least its emitted luminance.
    let le = c.photometric(radiosity::scene::presets::CORNELL_LIGHT_RADIANCE);
    for e in 0..mesh.len() {
        let light = scene.face_object_name(mesh.element_face[e]) == "light";
        assert!(p.luminance_cd_m2[e] >= 0.0 && p.illuminance_lux[e] >= 0.0);
        if light {
            assert!(p.luminance_cd_m2[e] >= le);
            // B = E + ρH (to the solver's tolerance), so L_v = L_e,v + K Y(ρH)/π.
            let refl = radiosity::scene::presets::CORNELL_WHITE.mul_rgb(out.solution.irradiance[e]);
            let want = le + c.photometric(refl) / PI;
            let got = p.luminance_cd_m2[e];
            assert!(
                (got - want).abs() < 1e-4 * want,
                "{got} vs {want} (L_e,v {le})"
            );
        } else {
            assert!(p.luminance_cd_m2[e] < 0.2 * le);
        }
    }
    let settings = RenderSettings::new(96, 96, 2).unwrap();
    let values = mesh.vertex_values(&p.luminance_cd_m2);
    let cam = &scene.cameras()[0];
    let emitters = scene.emitting_faces();
    assert_eq!(
        emitters.iter().filter(|&&e| e).count(),
        1,
        "the light is one face"
    );
    let img = render_scalar_samples(scene.geometry(), mesh, &values, &emitters, cam, &settings);
    // Sample by sample, the same view as the per-pixel one.
    assert_eq!(
        img.to_image(),
        render_scalar(scene.geometry(), mesh, &values, cam, &settings)
    );
    let scale = ColourScale::for_view(&img, Scale::Linear).unwrap();
    // The default range stops below the light's emitted luminance.
    assert!(scale.max < 0.2 * le, "{scale:?} vs the light's {le} cd/m²");
    let fc = false_colour(
        &img,
        &scale,
        &Legend {
            unit: "cd/m²".into(),
        },
    )
    .unwrap();
    // The light (near the top of the view) is at the red end, all of it.
    let light: Vec<(usize, usize)> = (0..96)
        .flat_map(|y| (0..96).map(move |x| (x, y)))
        .filter(|&(x, y)| {
            img.pixel(x, y)
                .iter()
                .all(|s| matches!(s, Sample::Emitter(_)))
        })
        .collect();
    assert!(!light.is_empty());
    for &(x, y) in &light {
        assert!(y < 24 && (30..66).contains(&x), "{x}, {y}");
        assert_eq!(fc.get(x, y), [255, 0, 0]);
    }
    // The walls spread over the scale: not all blue, as they were when the light set
    // the range. The back wall's middle is well above the bottom colour.
    let wall = fc.get(3, 48);
    assert_ne!(wall, BACKGROUND);
    let walls = walls_in(&img, &scale);
    let bluish = walls
        .iter()
        .filter(|c| c[2] > 200 && c[0] < 50 && c[1] < 128)
        .count();
    assert!(
        bluish < walls.len() / 2,
        "{bluish} of {} wall pixels in the bottom eighth of the scale",
        walls.len()
    );
    assert!(
        walls.iter().any(|c| c[0] > 200),
        "some wall in the upper half"
    );
    // With the light in the range (the old default) the same count is most of them.
    let all: Vec<f64> = img.data.iter().filter_map(|s| s.value()).collect();
    let old = ColourScale::from_data(&all, Scale::Linear).unwrap();
    let old_bluish = walls_in(&img, &old)
        .iter()
        .filter(|c| c[2] > 200 && c[0] < 50 && c[1] < 128)
        .count();
    assert!(
        old_bluish > walls.len() * 9 / 10,
        "{old_bluish} of {}",
        walls.len()
    );
    // The exposure mask: the light's pixels are out, most of the walls are in.
    let mask = surface_pixels(scene.geometry(), &emitters, cam, &settings);
    for &(x, y) in &light {
        assert!(!mask[y * 96 + x]);
    }
    assert!(mask.iter().filter(|&&m| m).count() > 96 * 96 * 3 / 4);
}
