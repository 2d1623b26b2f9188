//! Scenes built in code for the physics tests.
#![allow(dead_code)]

use radiosity::geometry::{FaceId, Mesh, MeshSettings};
use radiosity::scene::{FaceDesc, MaterialDesc, ObjectDesc, Scene, SceneDesc, Specular};
use radiosity::{Rgb, SourceLoc, Vec3};

/// A scene of quads, each its own object, with one material per quad: (corners,
/// reflectance, emitted radiance in W/(m² sr)).
pub fn quads(quads: &[([Vec3; 4], Rgb, Rgb)]) -> Scene {
    let list: Vec<_> = quads
        .iter()
        .map(|&(q, r, e)| (q, r, e, Specular::None))
        .collect();
    specular_quads(&list)
}

/// [`quads`] whose materials also have a specular part.
pub fn specular_quads(quads: &[([Vec3; 4], Rgb, Rgb, Specular)]) -> Scene {
    let mut d = SceneDesc {
        metres_per_unit: 1.0,
        ..Default::default()
    };
    for (k, (q, refl, emit, spec)) in quads.iter().enumerate() {
        let base = d.positions.len() as u32;
        d.positions.extend_from_slice(q);
        d.materials.push(MaterialDesc {
            name: format!("m{k}"),
            reflectance: *refl,
            emission: *emit,
            two_sided: false,
            source: SourceLoc::default(),
            specular: *spec,
        });
        d.objects.push(ObjectDesc {
            name: format!("quad{k}"),
            faces: vec![FaceDesc {
                vertices: vec![base, base + 1, base + 2, base + 3],
                material: k as u32,
                source: SourceLoc {
                    file: "test".into(),
                    line: k as u32 + 1,
                },
            }],
        });
    }
    Scene::build(&d).expect("valid test scene")
}

/// Two unit squares facing each other at distance `c` (Howell C-11 with a = b = 1).
pub fn parallel_squares(c: f64) -> Scene {
    let e = Rgb::splat(1.0);
    quads(&[
        (
            [
                Vec3::new(0.0, 0.0, 0.0),
                Vec3::new(1.0, 0.0, 0.0),
                Vec3::new(1.0, 1.0, 0.0),
                Vec3::new(0.0, 1.0, 0.0),
            ],
            Rgb::splat(0.5),
            e,
        ),
        (
            [
                Vec3::new(0.0, 0.0, c),
                Vec3::new(0.0, 1.0, c),
                Vec3::new(1.0, 1.0, c),
                Vec3::new(1.0, 0.0, c),
            ],
            Rgb::splat(0.5),
            Rgb::ZERO,
        ),
    ])
}

/// Two unit squares at right angles sharing an edge (Howell C-14 with l = w = h = 1).
pub fn perpendicular_squares() -> Scene {
    quads(&[
        (
            [
                Vec3::new(0.0, 0.0, 0.0),
                Vec3::new(1.0, 0.0, 0.0),
                Vec3::new(1.0, 1.0, 0.0),
                Vec3::new(0.0, 1.0, 0.0),
            ],
            Rgb::splat(0.5),
            Rgb::splat(1.0),
        ),
        (
            [
                Vec3::new(0.0, 0.0, 0.0),
                Vec3::new(0.0, 0.0, 1.0),
                Vec3::new(1.0, 0.0, 1.0),
                Vec3::new(1.0, 0.0, 0.0),
            ],
            Rgb::splat(0.5),
            Rgb::ZERO,
        ),
    ])
}

/// The six inward-facing walls of an axis-aligned cube of side `s`, all with the same
/// reflectance and emitted radiance.
pub fn closed_cube(s: f64, reflectance: Rgb, radiance: Rgb) -> Scene {
    let v = |x: f64, y: f64, z: f64| Vec3::new(x * s, y * s, z * s);
    // Written outward-facing, then reversed.
    let rev = |mut q: [Vec3; 4]| {
        q.reverse();
        q
    };
    let walls: Vec<([Vec3; 4], Rgb, Rgb)> = [
        (
            [v(0., 0., 0.), v(0., 1., 0.), v(1., 1., 0.), v(1., 0., 0.)],
            reflectance,
            radiance,
        ), // z=0
        (
            [v(0., 0., 1.), v(1., 0., 1.), v(1., 1., 1.), v(0., 1., 1.)],
            reflectance,
            radiance,
        ), // z=1
        (
            [v(0., 0., 0.), v(1., 0., 0.), v(1., 0., 1.), v(0., 0., 1.)],
            reflectance,
            radiance,
        ), // y=0
        (
            [v(0., 1., 0.), v(0., 1., 1.), v(1., 1., 1.), v(1., 1., 0.)],
            reflectance,
            radiance,
        ), // y=1
        (
            [v(0., 0., 0.), v(0., 0., 1.), v(0., 1., 1.), v(0., 1., 0.)],
            reflectance,
            radiance,
        ), // x=0
        (
            [v(1., 0., 0.), v(1., 1., 0.), v(1., 1., 1.), v(1., 0., 1.)],
            reflectance,
            radiance,
        ), // x=1
    ]
    .into_iter()
    .map(|(q, r, e)| (rev(q), r, e))
    .collect();
    quads(&walls)
}

/// Area-weighted form factor from the elements of face `a` to those of face `b`.
pub fn face_to_face(mesh: &Mesh, rows: impl Fn(usize) -> Vec<f32>, a: u32, b: u32) -> f64 {
    let ea = mesh.face_elements(FaceId(a));
    let eb = mesh.face_elements(FaceId(b));
    let mut num = 0.0;
    let mut area = 0.0;
    for i in ea {
        let r = rows(i);
        let s: f64 = r[eb.clone()].iter().map(|&x| x as f64).sum();
        num += mesh.element_area[i] * s;
        area += mesh.element_area[i];
    }
    num / area
}

/// A uniform mesh with elements of at most `h` metres.
pub fn mesh(scene: &Scene, h: f64) -> Mesh {
    Mesh::build(scene.geometry(), MeshSettings::MaxElementSize(h)).unwrap()
}

/// The mesh, system and stored form factor matrix that `pipeline::solve` builds for
/// `scene` with these mesh settings and form factor method (no solver step is taken).
pub fn pipeline_matrix(
    scene: &Scene,
    mesh: MeshSettings,
    method: radiosity::formfactor::Method,
) -> (
    Mesh,
    radiosity::solve::System,
    radiosity::formfactor::FormFactorMatrix,
) {
    use radiosity::pipeline::{solve, Config, Silent};
    let config = Config {
        mesh,
        form_factors: method,
        // Any start is below this tolerance: the solver takes no step.
        stop: radiosity::solve::StopCriteria::new(1e300, Some(1)).unwrap(),
        memory_budget: u64::MAX,
        ..Config::default()
    };
    let out = solve(scene, &config, &Silent).expect("valid test configuration");
    assert!(out.history.is_empty());
    let f = out.matrix.expect("the matrix fits an unlimited budget");
    (out.mesh, out.system, f)
}

/// Area-weighted relative L2 difference over all three channels:
/// `sqrt(Σ A_i |x_i − r_i|²) / sqrt(Σ A_i |r_i|²)`.
pub fn rel_l2(area: &[f64], x: &[Rgb], reference: &[Rgb]) -> f64 {
    assert_eq!(x.len(), reference.len());
    assert_eq!(x.len(), area.len());
    let (mut num, mut den) = (0.0, 0.0);
    for ((a, xi), ri) in area.iter().zip(x).zip(reference) {
        for c in 0..3 {
            num += a * (xi.0[c] - ri.0[c]).powi(2);
            den += a * ri.0[c].powi(2);
        }
    }
    (num / den).sqrt()
}
