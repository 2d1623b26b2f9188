//! Scenes built in code for the physics tests.
#![allow(dead_code)]

use radiosity::geometry::{FaceId, Mesh, MeshSettings};
use radiosity::scene::{FaceDesc, MaterialDesc, ObjectDesc, Scene, SceneDesc};
use radiosity::{Rgb, SourceLoc, Vec3};

/// A scene of quads, each its own object, with one material per quad.
pub fn quads(quads: &[([Vec3; 4], Rgb, Rgb)]) -> Scene {
    let mut d = SceneDesc {
        metres_per_unit: 1.0,
        ..Default::default()
    };
    for (k, (q, refl, emit)) in quads.iter().enumerate() {
        let base = d.positions.len() as u32;
        d.positions.extend_from_slice(q);
        d.materials.push(MaterialDesc {
            name: format!("m{k}"),
            reflectance: *refl,
            emission: *emit,
            two_sided: false,
            source: SourceLoc::default(),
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
        ([v(0., 0., 0.), v(0., 1., 0.), v(1., 1., 0.), v(1., 0., 0.)], reflectance, radiance), // z=0
        ([v(0., 0., 1.), v(1., 0., 1.), v(1., 1., 1.), v(0., 1., 1.)], reflectance, radiance), // z=1
        ([v(0., 0., 0.), v(1., 0., 0.), v(1., 0., 1.), v(0., 0., 1.)], reflectance, radiance), // y=0
        ([v(0., 1., 0.), v(0., 1., 1.), v(1., 1., 1.), v(1., 1., 0.)], reflectance, radiance), // y=1
        ([v(0., 0., 0.), v(0., 0., 1.), v(0., 1., 1.), v(0., 1., 0.)], reflectance, radiance), // x=0
        ([v(1., 0., 0.), v(1., 1., 0.), v(1., 1., 1.), v(1., 0., 1.)], reflectance, radiance), // x=1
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
