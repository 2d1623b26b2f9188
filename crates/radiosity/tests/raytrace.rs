//! The ray tracer over a solution: radiance units, exact emitter coverage, the final
//! gather's direct term against a closed form, the furnace, and determinism.

mod common;

use common::{closed_cube, quads, specular_quads};
use radiosity::geometry::{Mesh, MeshSettings};
use radiosity::render::raytrace::{GatherSettings, Shading, TraceSettings, Tracer};
use radiosity::render::{render, RenderSettings};
use radiosity::scene::{cornell_box, Camera, Scene};
use radiosity::solve::Solution;
use radiosity::{Rgb, Vec3};
use std::f64::consts::PI;

fn uniform(mesh: &Mesh, b: Rgb, h: Rgb) -> Solution {
    Solution {
        radiosity: vec![b; mesh.len()],
        irradiance: vec![h; mesh.len()],
    }
}

fn gather() -> Shading {
    Shading::FinalGather(GatherSettings::default())
}

fn settings(w: usize, h: usize, samples: usize, shading: Shading) -> TraceSettings {
    TraceSettings::new(RenderSettings::new(w, h, samples).unwrap(), 16, shading).unwrap()
}

#[test]
fn traced_pixels_hold_b_over_pi_with_no_cracks_inside_the_cornell_box() {
    let scene = cornell_box();
    let mesh = Mesh::build(scene.geometry(), MeshSettings::TargetElements(500)).unwrap();
    let sol = uniform(&mesh, Rgb::ONE, Rgb::ZERO);
    let tracer = Tracer::new(&scene, &mesh, &sol, Shading::Smooth).unwrap();
    // Looking into corners and across the light's edges: every pixel, edge pixels
    // included, is a weighted mean whose weights sum to 1.
    for (eye, target) in [
        (Vec3::new(0.15, 0.4, 0.15), Vec3::new(0.0, 0.5488, 0.5592)),
        (Vec3::new(0.3, 0.5, 0.28), Vec3::new(0.278, 0.5488, 0.28)),
    ] {
        let cam = Camera::look_at(eye, target, Vec3::Y, 70.0).unwrap();
        let img = tracer.render(&cam, &settings(64, 48, 2, Shading::Smooth));
        for (k, p) in img.pixels.iter().enumerate() {
            assert!(
                (p.0[1] - 1.0 / PI).abs() < 1e-9,
                "pixel {k} looking at {target}: {p:?}"
            );
        }
    }
}

#[test]
fn an_emitter_is_covered_exactly_by_its_projected_area() {
    // A tilted quad seen against nothing: the image sum is its projected area in
    // pixels times its radiance, to rounding, however its edges cut the pixels.
    let q = [
        Vec3::new(-0.31, -0.22, 0.0),
        Vec3::new(0.27, -0.35, 0.05),
        Vec3::new(0.36, 0.29, 0.1),
        Vec3::new(-0.18, 0.33, 0.02),
    ];
    let scene = quads(&[(q, Rgb::splat(0.5), Rgb::splat(1.0))]);
    let mesh = Mesh::build(scene.geometry(), MeshSettings::TargetElements(4)).unwrap();
    let sol = uniform(&mesh, Rgb::splat(PI), Rgb::ZERO);
    let tracer = Tracer::new(&scene, &mesh, &sol, Shading::Smooth).unwrap();
    let cam = Camera::look_at(
        Vec3::new(0.1, 0.05, 2.0),
        Vec3::new(0.0, 0.0, 0.0),
        Vec3::Y,
        30.0,
    )
    .unwrap();
    let (w, h) = (37, 29);
    let img = tracer.render(&cam, &settings(w, h, 1, Shading::Smooth));
    let sum: f64 = img.pixels.iter().map(|p| p.0[0]).sum();
    // The projected polygon in pixel units.
    let tx = (cam.fov_degrees.to_radians() / 2.0).tan();
    let ty = tx * h as f64 / w as f64;
    let proj: Vec<[f64; 2]> = q
        .iter()
        .map(|&p| {
            let d = p - cam.eye;
            let (x, y, z) = (d.dot(cam.right), d.dot(cam.up), d.dot(cam.forward));
            [
                (x / z + tx) / (2.0 * tx) * w as f64,
                (ty - y / z) / (2.0 * ty) * h as f64,
            ]
        })
        .collect();
    let area: f64 = (0..4)
        .map(|i| {
            let (a, b) = (proj[i], proj[(i + 1) % 4]);
            a[0] * b[1] - a[1] * b[0]
        })
        .sum::<f64>()
        .abs()
        / 2.0;
    assert!(area > 50.0, "the quad covers {area} pixels");
    assert!(
        (sum - area).abs() < 1e-9 * area,
        "image sum {sum} vs projected area {area} pixels"
    );
}

/// A 1 m square emitter facing down at height 1 over a large floor of reflectance 0.5.
fn lamp_over_floor(with_blocker: bool) -> Scene {
    let lamp = [
        Vec3::new(0.0, 1.0, 0.0),
        Vec3::new(1.0, 1.0, 0.0),
        Vec3::new(1.0, 1.0, 1.0),
        Vec3::new(0.0, 1.0, 1.0),
    ];
    let floor = [
        Vec3::new(-3.0, 0.0, -3.0),
        Vec3::new(-3.0, 0.0, 3.0),
        Vec3::new(3.0, 0.0, 3.0),
        Vec3::new(3.0, 0.0, -3.0),
    ];
    let mut list = vec![
        (lamp, Rgb::ZERO, Rgb::new(1.0, 2.0, 3.0)),
        (floor, Rgb::splat(0.5), Rgb::ZERO),
    ];
    if with_blocker {
        // Black, facing down, between the floor's origin and the whole lamp.
        list.push((
            [
                Vec3::new(-0.5, 0.8, -0.5),
                Vec3::new(1.5, 0.8, -0.5),
                Vec3::new(1.5, 0.8, 1.5),
                Vec3::new(-0.5, 0.8, 1.5),
            ],
            Rgb::ZERO,
            Rgb::ZERO,
        ));
    }
    quads(&list)
}

/// Radiance of the centre pixel of a view of the floor's origin, from a camera below the
/// lamp, with a solution in which the floor reflects nothing back to the lamp (B − E = 0
/// on the lamp), so the floor's light is the lamp's direct light only.
fn floor_origin_radiance(scene: &Scene) -> Rgb {
    let mesh = Mesh::build(scene.geometry(), MeshSettings::TargetElements(300)).unwrap();
    let mut b = Vec::with_capacity(mesh.len());
    for &f in &mesh.element_face {
        b.push(scene.face_emission(f)); // exitance, W/m²
    }
    let sol = Solution {
        radiosity: b,
        irradiance: vec![Rgb::ZERO; mesh.len()],
    };
    let tracer = Tracer::new(scene, &mesh, &sol, gather()).unwrap();
    let cam = Camera::look_at(
        Vec3::new(-1.0, 0.5, -1.2),
        Vec3::new(0.0, 0.0, 0.0),
        Vec3::Y,
        20.0,
    )
    .unwrap();
    let img = tracer.render(&cam, &settings(9, 9, 1, gather()));
    img.get(4, 4)
}

#[test]
fn final_gather_direct_light_matches_howell_b3_under_a_corner() {
    // Howell B-3: from a point under the corner of a 1 × 1 square at distance 1 the form
    // factor is 0.1385316060; the floor's radiance is ρ M F / π with M = π L_e.
    let l = floor_origin_radiance(&lamp_over_floor(false));
    let f = 0.1385316060;
    for (c, le) in [1.0, 2.0, 3.0].into_iter().enumerate() {
        let expected = 0.5 * (PI * le) * f / PI;
        assert!(
            (l.0[c] - expected).abs() < 1e-9 * expected,
            "channel {c}: {} vs {expected}",
            l.0[c]
        );
    }
}

#[test]
fn final_gather_shadow_rays_see_a_blocker() {
    let l = floor_origin_radiance(&lamp_over_floor(true));
    assert_eq!(l, Rgb::ZERO, "the blocker hides the whole lamp");
}

#[test]
fn final_gather_furnace_gives_b_over_pi() {
    // Closed cube, E = 1 W/m², ρ = 0.5, B = 2: direct 1 (every face emits, Σ F = 1) plus
    // gathered (B − E) = 1, so L = (1 + 0.5 · 2) / π everywhere.
    let scene = closed_cube(1.0, Rgb::splat(0.5), Rgb::splat(1.0 / PI));
    let mesh = Mesh::build(scene.geometry(), MeshSettings::TargetElements(150)).unwrap();
    let sol = uniform(&mesh, Rgb::splat(2.0), Rgb::splat(2.0));
    let tracer = Tracer::new(&scene, &mesh, &sol, gather()).unwrap();
    let cam = Camera::look_at(
        Vec3::new(0.3, 0.4, 0.2),
        Vec3::new(1.0, 0.0, 1.0),
        Vec3::Y,
        90.0,
    )
    .unwrap();
    let img = tracer.render(&cam, &settings(24, 24, 2, gather()));
    for (k, p) in img.pixels.iter().enumerate() {
        assert!(
            (p.0[0] * PI - 2.0).abs() < 1e-4,
            "pixel {k}: π L = {} (expected 2)",
            p.0[0] * PI
        );
    }
}

#[test]
fn traced_and_rasterized_cornell_box_agree_and_threads_do_not_matter() {
    let scene = cornell_box();
    let config = radiosity::pipeline::Config {
        mesh: MeshSettings::TargetElements(400),
        form_factors: radiosity::formfactor::Method::Hemicube {
            resolution: 32,
            points: 1,
            near_field: 0.0,
        },
        ..Default::default()
    };
    let out = radiosity::pipeline::solve(&scene, &config, &radiosity::pipeline::Silent).unwrap();
    let cam = scene.cameras()[0].clone();
    let rs = RenderSettings::new(96, 96, 3).unwrap();
    let raster = render(
        scene.geometry(),
        &out.mesh,
        &out.mesh.vertex_values(&out.solution.radiosity),
        &cam,
        &rs,
    );
    let smooth = Tracer::new(&scene, &out.mesh, &out.solution, Shading::Smooth)
        .unwrap()
        .render(&cam, &TraceSettings::new(rs, 16, Shading::Smooth).unwrap());
    let mean = |img: &radiosity::render::Image| {
        img.pixels.iter().map(|p| p.sum()).sum::<f64>() / img.pixels.len() as f64
    };
    // Away from edges (where the two anti-alias differently) the pixels agree. The tracer
    // treats a pixel as an edge when a ray through any of its corners hits another face
    // (about one pixel in ten here), the rasterizer only by its 3 × 3 samples.
    let close = raster
        .pixels
        .iter()
        .zip(&smooth.pixels)
        .filter(|(a, b)| (**a - **b).abs().max_channel() <= 0.01 * a.max_channel() + 1e-12)
        .count();
    assert!(
        close as f64 > 0.85 * raster.pixels.len() as f64,
        "only {close} of {} pixels agree within 1 %",
        raster.pixels.len()
    );
    assert!(
        (mean(&smooth) / mean(&raster) - 1.0).abs() < 0.01,
        "means: rasterized {}, traced {}",
        mean(&raster),
        mean(&smooth)
    );
    // The final gather, on one thread and on two: the same bits.
    let ts = TraceSettings::new(rs, 8, gather()).unwrap();
    let run = |threads| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| {
                Tracer::new(&scene, &out.mesh, &out.solution, gather())
                    .unwrap()
                    .render(&cam, &ts)
            })
    };
    let (one, two) = (run(1), run(2));
    assert_eq!(one, two);
    // And it conserves the picture's overall level (the gather re-derives the direct
    // light exactly, the rest comes from the same solution).
    let (m_raster, m_gather) = (mean(&raster), mean(&one));
    assert!(
        (m_gather / m_raster - 1.0).abs() < 0.05,
        "means: rasterized {m_raster}, gathered {m_gather}"
    );
}

/// Radiance of the centre pixel with the solution B = π × emitted radiance (so an emitter
/// shows its own radiance, everything else black) and smooth shading.
fn centre_pixel(scene: &Scene, eye: Vec3, target: Vec3) -> Rgb {
    let mesh = Mesh::build(scene.geometry(), MeshSettings::TargetElements(20)).unwrap();
    let b: Vec<Rgb> = mesh
        .element_face
        .iter()
        .map(|&f| scene.face_emission(f))
        .collect();
    let sol = Solution {
        irradiance: vec![Rgb::ZERO; b.len()],
        radiosity: b,
    };
    let tracer = Tracer::new(scene, &mesh, &sol, Shading::Smooth).unwrap();
    let cam = Camera::look_at(eye, target, Vec3::Y, 10.0).unwrap();
    tracer
        .render(&cam, &settings(5, 5, 1, Shading::Smooth))
        .get(2, 2)
}

#[test]
fn a_mirror_reflects_its_reflectance_of_what_it_sees() {
    use radiosity::scene::Specular;
    let s = 5.0;
    let scene = specular_quads(&[
        // Mirror floor facing up.
        (
            [
                Vec3::new(-s, 0.0, -s),
                Vec3::new(-s, 0.0, s),
                Vec3::new(s, 0.0, s),
                Vec3::new(s, 0.0, -s),
            ],
            Rgb::ZERO,
            Rgb::ZERO,
            Specular::Mirror {
                reflectance: Rgb::new(0.8, 0.5, 0.25),
            },
        ),
        // An emitting ceiling facing down, radiance 2 W/(m² sr).
        (
            [
                Vec3::new(-s, 1.0, -s),
                Vec3::new(s, 1.0, -s),
                Vec3::new(s, 1.0, s),
                Vec3::new(-s, 1.0, s),
            ],
            Rgb::ZERO,
            Rgb::splat(2.0),
            Specular::None,
        ),
    ]);
    let l = centre_pixel(&scene, Vec3::new(0.0, 0.5, 0.3), Vec3::new(0.0, 0.0, 0.0));
    for (c, r) in [0.8, 0.5, 0.25].into_iter().enumerate() {
        assert!((l.0[c] - 2.0 * r).abs() < 1e-12, "channel {c}: {l:?}");
    }
}

#[test]
fn a_glass_slab_transmits_one_minus_r_over_one_plus_r_at_normal_incidence() {
    use radiosity::scene::Specular;
    // A closed slab of index 1.5 (six one-sided faces, outward normals) between the eye
    // and a lamp: at normal incidence each surface reflects R = ((n − 1)/(n + 1))², and
    // with the reflections inside the slab the transmittance is (1 − R)/(1 + R).
    let glass = Specular::Dielectric { ior: 1.5 };
    let (a, z0, z1) = (2.0, -0.1, 0.1);
    let p = |x: f64, y: f64, z: f64| Vec3::new(x, y, z);
    let mut list = vec![(
        // Lamp at z = -2 facing +z, radiance 1.
        [
            p(-9.0, -9.0, -2.0),
            p(9.0, -9.0, -2.0),
            p(9.0, 9.0, -2.0),
            p(-9.0, 9.0, -2.0),
        ],
        Rgb::ZERO,
        Rgb::ONE,
        Specular::None,
    )];
    for q in [
        [p(-a, -a, z1), p(a, -a, z1), p(a, a, z1), p(-a, a, z1)], // +z
        [p(-a, -a, z0), p(-a, a, z0), p(a, a, z0), p(a, -a, z0)], // -z
        [p(a, -a, z0), p(a, a, z0), p(a, a, z1), p(a, -a, z1)],   // +x
        [p(-a, -a, z0), p(-a, -a, z1), p(-a, a, z1), p(-a, a, z0)], // -x
        [p(-a, a, z0), p(-a, a, z1), p(a, a, z1), p(a, a, z0)],   // +y
        [p(-a, -a, z0), p(a, -a, z0), p(a, -a, z1), p(-a, -a, z1)], // -y
    ] {
        list.push((q, Rgb::ZERO, Rgb::ZERO, glass));
    }
    let scene = specular_quads(&list);
    let l = centre_pixel(&scene, p(0.0, 0.0, 3.0), p(0.0, 0.0, 0.0));
    let r: f64 = (0.5f64 / 2.5).powi(2);
    let expected = (1.0 - r) / (1.0 + r);
    // Paths below 1e-4 of throughput are cut: R⁴ = 2.6e-6 of the light is left out.
    assert!(
        (l.0[0] - expected).abs() < 1e-5,
        "transmitted {} vs {expected}",
        l.0[0]
    );
}

#[test]
fn gathered_by_rays_the_indirect_light_at_a_point_contact_follows_each_points_own_gather() {
    // A 4 × 3 × 4 m room lit by a panel facing its ceiling, a sphere of 48 × 24 facets
    // (1 152 faces, more than GATHER_HEMICUBE_FACES: the vertices gather the indirect
    // irradiance by rays) resting on the floor, seen from the side at the contact. The
    // reference is the same render with 64 × 64 indirect rays from every shading point;
    // the direct term is the same in both (the same shadow rays), so the difference is
    // the default's indirect estimate alone, compared over 4 × 4-pixel blocks (mean
    // absolute difference over the mean). Interpolating the vertices' values across the
    // elements where they disagree (the floor around the contact, the sphere's
    // underside) was 1.80 % off; gathering from those points themselves, 1.07 %.
    use radiosity::pipeline::{solve, Config, Silent};
    use radiosity::render::raytrace::GATHER_HEMICUBE_FACES;
    let mut b = common::Builder::new();
    let white = b.material(Rgb::splat(0.7), Rgb::ZERO);
    let red = b.material(Rgb::new(0.7, 0.2, 0.1), Rgb::ZERO);
    let lamp = b.material(Rgb::ZERO, Rgb::splat(10.0));
    b.room(white, Vec3::new(4.0, 3.0, 4.0));
    b.object("room");
    // Facing up: the floor and the sphere see only light that the ceiling reflects.
    b.quad(lamp, Vec3::new(1.7, 2.5, 1.7), Vec3::Z * 0.6, Vec3::X * 0.6);
    b.object("lamp");
    b.sphere(red, Vec3::new(2.0, 0.5, 2.0), 0.5, 48, 24);
    b.object("sphere");
    let scene = b.build();
    assert!(scene.geometry().faces.len() > GATHER_HEMICUBE_FACES);
    let config = Config {
        mesh: MeshSettings::TargetElements(3000),
        ..Config::default()
    };
    let out = solve(&scene, &config, &Silent).expect("solves");
    let cam = Camera::look_at(
        Vec3::new(3.6, 0.4, 2.4),
        Vec3::new(2.0, 0.05, 2.0),
        Vec3::Y,
        40.0,
    )
    .unwrap();
    let image = |indirect_samples: usize| {
        let shading = Shading::FinalGather(GatherSettings {
            indirect_samples,
            ..GatherSettings::default()
        });
        let tracer = Tracer::new(&scene, &out.mesh, &out.solution, shading).unwrap();
        tracer.render(&cam, &settings(32, 32, 1, shading))
    };
    let (ours, reference) = (image(0), image(64));
    // Over 4 × 4-pixel blocks, which average out most of both estimates' noise.
    let block = |img: &radiosity::render::Image, bx: usize, by: usize| {
        let mut s = 0.0;
        for y in 4 * by..4 * by + 4 {
            for x in 4 * bx..4 * bx + 4 {
                s += img.get(x, y).sum();
            }
        }
        s
    };
    let (mut diff, mut sum) = (0.0, 0.0);
    for by in 0..8 {
        for bx in 0..8 {
            diff += (block(&ours, bx, by) - block(&reference, bx, by)).abs();
            sum += block(&reference, bx, by);
        }
    }
    let off = diff / sum;
    println!("mean |default - per-point gather| / mean = {off:.4}");
    assert!(
        off < 0.014,
        "the default's indirect light is {off:.4} off the per-point gather"
    );
}
