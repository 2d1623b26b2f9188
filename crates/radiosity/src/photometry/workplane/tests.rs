use super::*;
use crate::error::SourceLoc;
use crate::geometry::{FaceId, MeshSettings};
use crate::math::PI;
use crate::scene::{FaceDesc, MaterialDesc, ObjectDesc, SceneDesc};

/// Howell B-3: from a differential area to a parallel a × b rectangle at distance c, the
/// normal through one corner.
fn corner(a: f64, b: f64, c: f64) -> f64 {
    let (x, y) = (a / c, b / c);
    let (sx, sy) = ((1.0 + x * x).sqrt(), (1.0 + y * y).sqrt());
    (x / sx * (y / sx).atan() + y / sy * (x / sy).atan()) / (2.0 * PI)
}

/// The factor from (px, py, 0), facing +z, to the rectangle [x0, x1] × [y0, y1] at
/// height c, facing down: corner factors superposed (odd in each signed offset).
fn to_rectangle(px: f64, py: f64, [x0, x1, y0, y1]: [f64; 4], c: f64) -> f64 {
    let g = |a: f64, b: f64| a.signum() * b.signum() * corner(a.abs(), b.abs(), c);
    g(x1 - px, y1 - py) - g(x0 - px, y1 - py) - g(x1 - px, y0 - py) + g(x0 - px, y0 - py)
}

/// Horizontal squares: `(x0, x1, y0, y1, z, facing_down, radiance)`; metres.
fn squares(quads: &[([f64; 4], f64, bool, f64)]) -> Scene {
    let mut d = SceneDesc {
        metres_per_unit: 1.0,
        ..Default::default()
    };
    for (k, &([x0, x1, y0, y1], z, down, radiance)) in quads.iter().enumerate() {
        let base = d.positions.len() as u32;
        let mut corners = vec![
            Vec3::new(x0, y0, z),
            Vec3::new(x1, y0, z),
            Vec3::new(x1, y1, z),
            Vec3::new(x0, y1, z),
        ];
        if down {
            corners.reverse();
        }
        d.positions.extend(corners);
        d.materials.push(MaterialDesc {
            name: format!("m{k}"),
            reflectance: Rgb::splat(0.5),
            emission: Rgb::splat(radiance),
            two_sided: false,
            specular: Default::default(),
            source: SourceLoc::default(),
        });
        d.objects.push(ObjectDesc {
            name: format!("o{k}"),
            faces: vec![FaceDesc {
                vertices: (base..base + 4).collect(),
                material: k as u32,
                source: SourceLoc::default(),
            }],
        });
    }
    Scene::build(&d).unwrap()
}

/// Radiosity = emitted exitance (nothing reflected), per element.
fn emitted(scene: &Scene, mesh: &Mesh) -> Vec<Rgb> {
    mesh.element_face
        .iter()
        .map(|&f| scene.face_emission(f))
        .collect()
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

const UNIT: [f64; 4] = [0.0, 1.0, 0.0, 1.0];

#[test]
fn closed_form_point_to_parallel_square() {
    assert!((corner(1.0, 1.0, 1.0) - 0.1385316060).abs() < 1e-9);
    // B = π × 2 W/m²; the square meshed into 4 × 4 elements (the factor is additive).
    let scene = squares(&[(UNIT, 1.0, true, 2.0)]);
    for settings in [
        MeshSettings::TargetElements(1),
        MeshSettings::MaxElementSize(0.25),
    ] {
        let mesh = Mesh::build(scene.geometry(), settings).unwrap();
        let b = emitted(&scene, &mesh);
        let probe = IrradianceProbe::new(&scene, &mesh, &b, 4).unwrap();
        let bb = 2.0 * PI;
        for (px, py) in [(0.0, 0.0), (0.5, 0.5), (0.3, 0.8), (1.7, -0.4), (1.0, 0.25)] {
            let e = probe.irradiance(Vec3::new(px, py, 0.0), Vec3::Z);
            let want = bb * to_rectangle(px, py, UNIT, 1.0);
            for c in 0..3 {
                assert!(
                    rel(e.0[c], want) < 1e-6,
                    "({px}, {py}): {} vs {want}",
                    e.0[c]
                );
            }
        }
        // The corner case, to the digits of Howell's table.
        let e = probe.irradiance(Vec3::ZERO, Vec3::Z).0[1] / bb;
        assert!((e - 0.1385316060).abs() < 1e-9, "{e}");
        // Facing away (normal down) or behind the emitter's back: nothing.
        assert_eq!(probe.irradiance(Vec3::ZERO, -Vec3::Z), Rgb::ZERO);
        assert_eq!(
            probe.irradiance(Vec3::new(0.5, 0.5, 2.0), Vec3::Z),
            Rgb::ZERO
        );
        assert_eq!(
            probe.irradiance(Vec3::new(0.5, 0.5, 2.0), -Vec3::Z),
            Rgb::ZERO
        );
    }
}

#[test]
fn a_tilted_point_sees_only_the_part_above_its_tangent_plane() {
    // Normal +x at the square's centre line below it: the tangent plane x = 0.5 splits the
    // square; only x > 0.5 counts. By symmetry that is the factor of a point facing +x
    // to a perpendicular 0.5 × 1 rectangle; check it against Lambert's formula directly.
    let scene = squares(&[(UNIT, 1.0, true, 1.0)]);
    let mesh = Mesh::build(scene.geometry(), MeshSettings::TargetElements(1)).unwrap();
    let b = emitted(&scene, &mesh);
    let probe = IrradianceProbe::new(&scene, &mesh, &b, 2).unwrap();
    let x = Vec3::new(0.5, 0.5, 0.0);
    let half = [
        Vec3::new(0.5, 0.0, 1.0),
        Vec3::new(1.0, 0.0, 1.0),
        Vec3::new(1.0, 1.0, 1.0),
        Vec3::new(0.5, 1.0, 1.0),
    ];
    let want = PI * point_to_polygon(x, Vec3::X, &half);
    let e = probe.irradiance(x, Vec3::X).0[0];
    assert!(want > 0.0 && rel(e, want) < 1e-9, "{e} vs {want}");
}

#[test]
fn a_blocker_removes_its_shadow() {
    // A blocker at half height over [0, 0.25] × [0, 0.5] hides, from the origin, exactly
    // [0, 0.5] × [0, 1] of the emitter.
    let scene = squares(&[
        (UNIT, 1.0, true, 1.0),
        ([0.0, 0.25, 0.0, 0.5], 0.5, false, 0.0),
    ]);
    let bb = PI;
    let visible = bb * (corner(1.0, 1.0, 1.0) - corner(0.5, 1.0, 1.0));
    let open = bb * corner(1.0, 1.0, 1.0);
    // Elements aligned with the shadow's edge are wholly seen or hidden: exact.
    let mesh = Mesh::build(scene.geometry(), MeshSettings::MaxElementSize(0.25)).unwrap();
    let b = emitted(&scene, &mesh);
    let probe = IrradianceProbe::new(&scene, &mesh, &b, 4).unwrap();
    let e = probe.irradiance(Vec3::ZERO, Vec3::Z).0[0];
    assert!(rel(e, visible) < 1e-6, "{e} vs {visible}");
    // One element, half hidden: the sampled fraction, close to the truth.
    let mesh = Mesh::build(scene.geometry(), MeshSettings::TargetElements(2)).unwrap();
    let b = emitted(&scene, &mesh);
    for m in [4, 8] {
        let probe = IrradianceProbe::new(&scene, &mesh, &b, m).unwrap();
        let e = probe.irradiance(Vec3::ZERO, Vec3::Z).0[0];
        eprintln!("m = {m}: sampled {e}, exact {visible}, unoccluded {open}");
        assert!(
            e < open && rel(e, visible) < 0.02,
            "m = {m}: {e} vs {visible}"
        );
    }
    // A point the blocker does not shadow sees everything (the box test is exact).
    let x = Vec3::new(0.9, 0.9, 0.0);
    let e = probe.irradiance(x, Vec3::Z).0[0];
    assert!(rel(e, bb * to_rectangle(0.9, 0.9, UNIT, 1.0)) < 1e-6);
}

#[test]
fn the_grid_layout_and_values() {
    let scene = squares(&[(UNIT, 1.0, true, 1.0)]);
    let mesh = Mesh::build(scene.geometry(), MeshSettings::MaxElementSize(0.5)).unwrap();
    let b = emitted(&scene, &mesh);
    let probe = IrradianceProbe::new(&scene, &mesh, &b, 2).unwrap();
    let c = Convention::CIE_REC709;
    let plane = Workplane {
        up: UpAxis::Z,
        height_m: 0.0,
        spacing_m: Some(0.3),
        area: Some(Rect {
            u_min: -0.5,
            u_max: 1.5,
            v_min: 0.0,
            v_max: 0.6,
        }),
    };
    let g = illuminance_grid(&probe, &plane, &c).unwrap();
    // ⌈2 / 0.3⌉ = 7 cells of 2/7 m; 0.6 / 0.3 is exactly 2 cells.
    assert_eq!((g.nu, g.nv), (7, 2));
    assert!((g.du_m - 2.0 / 7.0).abs() < 1e-15 && (g.dv_m - 0.3).abs() < 1e-15);
    assert_eq!(g.coords(0, 0), (-0.5 + 1.0 / 7.0, 0.15));
    for j in 0..g.nv {
        for i in 0..g.nu {
            let (u, v) = g.coords(i, j);
            assert_eq!(g.position(i, j), Vec3::new(u, v, 0.0));
            let want = 683.0 * PI * to_rectangle(u, v, UNIT, 1.0);
            assert!(rel(g.illuminance_lux[j * g.nu + i], want) < 1e-6);
        }
    }
    assert!(g.min_lux() > 0.0 && g.max_lux() > g.mean_lux() && g.uniformity() < 1.0);
    // The default area is the scene's box; the default spacing EN 12464-1's.
    let g = illuminance_grid(
        &probe,
        &Workplane {
            up: UpAxis::Z,
            height_m: 0.0,
            spacing_m: None,
            area: None,
        },
        &c,
    )
    .unwrap();
    assert_eq!((g.nu, g.nv), (5, 5));
    assert_eq!(g.area.area(), 1.0);
}

#[test]
fn standard_spacing_follows_en_12464() {
    assert!((standard_spacing(1.0, 1.0) - 0.2).abs() < 1e-12);
    assert!((standard_spacing(10.0, 6.0) - 1.0).abs() < 1e-12);
    // Longer side at least twice the shorter: the shorter decides.
    assert!((standard_spacing(100.0, 10.0) - 1.0).abs() < 1e-12);
    assert!((standard_spacing(100.0, 60.0) - 5.0).abs() < 1e-12);
    assert_eq!(standard_spacing(1e6, 1e6), 10.0);
}

#[test]
fn bad_input_is_refused() {
    let scene = squares(&[(UNIT, 1.0, true, 1.0)]);
    let mesh = Mesh::build(scene.geometry(), MeshSettings::TargetElements(4)).unwrap();
    let b = emitted(&scene, &mesh);
    let kind = |r: Result<IrradianceProbe>| r.err().map(|e| e.kind);
    assert_eq!(
        kind(IrradianceProbe::new(&scene, &mesh, &b[1..], 4)),
        Some(ErrorKind::Mismatch)
    );
    assert_eq!(
        kind(IrradianceProbe::new(&scene, &mesh, &b, 0)),
        Some(ErrorKind::InvalidConfig)
    );
    let other = squares(&[(UNIT, 1.0, true, 1.0), (UNIT, 2.0, true, 1.0)]);
    assert_eq!(
        kind(IrradianceProbe::new(&other, &mesh, &b, 4)),
        Some(ErrorKind::Mismatch)
    );
    let probe = IrradianceProbe::new(&scene, &mesh, &b, 4).unwrap();
    let ok = Workplane {
        up: UpAxis::Z,
        height_m: 0.0,
        spacing_m: Some(0.1),
        area: None,
    };
    let rect = |u_min, u_max, v_min, v_max| {
        Some(Rect {
            u_min,
            u_max,
            v_min,
            v_max,
        })
    };
    for (plane, needle) in [
        (
            Workplane {
                spacing_m: Some(0.0),
                ..ok
            },
            "positive",
        ),
        (
            Workplane {
                spacing_m: Some(-1.0),
                ..ok
            },
            "positive",
        ),
        (
            Workplane {
                spacing_m: Some(f64::NAN),
                ..ok
            },
            "positive",
        ),
        (
            Workplane {
                height_m: f64::INFINITY,
                ..ok
            },
            "height",
        ),
        (
            Workplane {
                area: rect(1.0, 1.0, 0.0, 1.0),
                ..ok
            },
            "empty",
        ),
        (
            Workplane {
                area: rect(0.0, 1.0, 2.0, 1.0),
                ..ok
            },
            "empty",
        ),
        (
            Workplane {
                area: rect(0.0, f64::NAN, 0.0, 1.0),
                ..ok
            },
            "finite",
        ),
        (
            Workplane {
                spacing_m: Some(1e-5),
                ..ok
            },
            "more than",
        ),
        // The box of a flat scene has no extent along z: x up leaves (y, z) empty.
        (
            Workplane {
                up: UpAxis::X,
                ..ok
            },
            "empty",
        ),
    ] {
        let e = illuminance_grid(&probe, &plane, &Convention::RADIANCE).unwrap_err();
        assert_eq!(e.kind, ErrorKind::InvalidConfig);
        assert!(e.message.contains(needle), "{needle}: {}", e.message);
    }
}

fn cornell_floor() -> (Scene, crate::pipeline::Outcome, Workplane) {
    use crate::formfactor::Method;
    use crate::pipeline::{solve, Config, Silent};
    let scene = crate::scene::cornell_box();
    let config = Config {
        mesh: MeshSettings::TargetElements(1500),
        form_factors: Method::Hemicube {
            resolution: 64,
            points: 2,
            near_field: 0.0,
        },
        ..Config::default()
    };
    let out = solve(&scene, &config, &Silent).unwrap();
    // The floor's rectangle (its far edge is 549.6 mm long, its near one 552.8 mm).
    let plane = Workplane {
        up: UpAxis::Y,
        height_m: 0.0,
        spacing_m: Some(0.02),
        area: Some(Rect {
            u_min: 0.0,
            u_max: 0.5496,
            v_min: 0.0,
            v_max: 0.5592,
        }),
    };
    (scene, out, plane)
}

/// The grid's mean irradiance on the Cornell floor equals the floor's incident power over
/// its area from the solution, to 0.6 % per channel (measured 0.4 %), on the floor and
/// 0.1 mm above it; the brightest point lies under the light.
#[test]
fn cornell_floor_grid_carries_the_floors_incident_power() {
    let (scene, out, plane) = cornell_floor();
    let mesh = &out.mesh;
    let probe = IrradianceProbe::new(&scene, mesh, &out.solution.radiosity, 4).unwrap();
    let c = Convention::RADIANCE;
    // Exactly on the floor, and 0.1 mm above it.
    let on = illuminance_grid(&probe, &plane, &c).unwrap();
    let above = illuminance_grid(
        &probe,
        &Workplane {
            height_m: 1e-4,
            ..plane
        },
        &c,
    )
    .unwrap();
    assert!(on.irradiance_w_m2.iter().all(|e| e.is_finite()));
    // Mean floor irradiance from the solution: Σ A_i H_i over the floor's elements, over
    // the whole floor's area (the grid also covers its hidden parts under the blocks,
    // where no light arrives).
    let mut power = Rgb::ZERO;
    for e in 0..mesh.len() {
        if scene.face_object_name(mesh.element_face[e]) == "floor" {
            power += out.solution.irradiance[e] * mesh.element_area[e];
        }
    }
    let area: f64 = (0..scene.geometry().faces.len())
        .filter(|&f| scene.face_object_name(FaceId(f as u32)) == "floor")
        .map(|f| scene.geometry().faces[f].area)
        .sum();
    let want = power / area;
    for g in [&on, &above] {
        let n = g.irradiance_w_m2.len() as f64;
        let mean = g.irradiance_w_m2.iter().fold(Rgb::ZERO, |a, &e| a + e) / n;
        eprintln!(
            "floor at {} m: grid mean {:?} W/m², solution {:?} W/m²; {} × {} points",
            g.height_m, mean.0, want.0, g.nu, g.nv
        );
        for ch in 0..3 {
            assert!(
                rel(mean.0[ch], want.0[ch]) < 0.006,
                "channel {ch}: grid {} vs solution {}",
                mean.0[ch],
                want.0[ch]
            );
        }
        assert!((g.mean_lux() - c.photometric(mean)).abs() < 1e-9 * g.mean_lux());
    }
    // 0.1 mm up changes little but the points inside the blocks' footprints.
    let close = on
        .illuminance_lux
        .iter()
        .zip(&above.illuminance_lux)
        .filter(|(a, b)| rel(**a, **b) < 1e-2)
        .count();
    assert!(close as f64 > 0.8 * on.illuminance_lux.len() as f64);
    // Brightest under the light (x 213..343 mm, z 227..332 mm), not near a wall.
    let k = (0..on.illuminance_lux.len())
        .max_by(|&a, &b| on.illuminance_lux[a].total_cmp(&on.illuminance_lux[b]))
        .unwrap();
    let (x, z) = on.coords(k % on.nu, k / on.nu);
    assert!(
        (0.15..0.40).contains(&x) && (0.15..0.45).contains(&z),
        "({x}, {z})"
    );
}

#[test]
fn the_grid_does_not_depend_on_the_thread_count() {
    let (scene, out, plane) = cornell_floor();
    let probe = IrradianceProbe::new(&scene, &out.mesh, &out.solution.radiosity, 3).unwrap();
    let plane = Workplane {
        height_m: 0.25,
        spacing_m: Some(0.05),
        ..plane
    };
    let run = |threads| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| illuminance_grid(&probe, &plane, &Convention::RADIANCE).unwrap())
    };
    assert_eq!(run(1), run(2));
}
