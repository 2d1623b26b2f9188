//! Built-in scenes.

use super::desc::{CameraDesc, FaceDesc, MaterialDesc, ObjectDesc, SceneDesc};
use super::Scene;
use crate::error::SourceLoc;
use crate::math::{Rgb, Vec3};

/// Diffuse reflectance of the Cornell box's white surfaces, linear RGB.
///
/// The three reflectances and the light's radiance are those of Mitsuba 3's
/// `cornell_box()` preset, which converts the measured spectral data of the Cornell Box
/// (Cornell University Program of Computer Graphics) to linear sRGB.
pub const CORNELL_WHITE: Rgb = Rgb::new(0.885809, 0.698859, 0.666422);
/// Reflectance of the green wall (x = 0; on the right of the camera's image).
pub const CORNELL_GREEN: Rgb = Rgb::new(0.105421, 0.37798, 0.076425);
/// Reflectance of the red wall (x ≈ 556 mm; on the left of the camera's image).
pub const CORNELL_RED: Rgb = Rgb::new(0.570068, 0.0430135, 0.0443706);
/// Emitted radiance of the light, W/(m² sr).
pub const CORNELL_LIGHT_RADIANCE: Rgb = Rgb::new(18.387, 13.9873, 6.75357);

/// The Cornell box as a scene description, in metres (metres_per_unit = 1, as every
/// length a user gives a built-in scene).
///
/// Geometry from the Cornell Box data, given there in millimetres and converted (y up,
/// open at the front, camera at (0.278, 0.273, −0.8) m looking along +z, 35 mm lens on
/// 25 mm film). Comments below give the data's millimetres. The light lies in the
/// ceiling plane at y = 548.8 and its rectangle is cut out of the ceiling, which is
/// therefore eight quads around it sharing vertices. The slightly non-planar red wall
/// (3.2 mm) is split into two triangles 0-1-2 / 0-2-3 when the scene is built.
pub fn cornell_box_desc() -> SceneDesc {
    let mut d = SceneDesc {
        metres_per_unit: 0.001,
        ..Default::default()
    };
    let loc = |line: u32| SourceLoc {
        file: "<cornell_box>".into(),
        line,
    };
    let mat = |name: &str, r: Rgb, e: Rgb, line| MaterialDesc {
        name: name.into(),
        reflectance: r,
        emission: e,
        two_sided: false,
        source: loc(line),
        specular: Default::default(),
    };
    d.materials = vec![
        mat("white", CORNELL_WHITE, Rgb::ZERO, 1),
        mat("red", CORNELL_RED, Rgb::ZERO, 2),
        mat("green", CORNELL_GREEN, Rgb::ZERO, 3),
        mat("light", CORNELL_WHITE, CORNELL_LIGHT_RADIANCE, 4),
    ];
    let mut face_no = 0u32;
    let mut add = |d: &mut SceneDesc, name: &str, material: u32, quads: &[[[f64; 3]; 4]]| {
        let mut faces = Vec::new();
        for q in quads {
            let mut vs = Vec::new();
            for p in q {
                let pos = Vec3::from_array(*p);
                let id = match d.positions.iter().position(|&x| x == pos) {
                    Some(i) => i,
                    None => {
                        d.positions.push(pos);
                        d.positions.len() - 1
                    }
                };
                vs.push(id as u32);
            }
            face_no += 1;
            faces.push(FaceDesc {
                vertices: vs,
                material,
                source: loc(face_no),
            });
        }
        d.objects.push(ObjectDesc {
            name: name.into(),
            faces,
        });
    };
    add(
        &mut d,
        "floor",
        0,
        &[[
            [552.8, 0.0, 0.0],
            [0.0, 0.0, 0.0],
            [0.0, 0.0, 559.2],
            [549.6, 0.0, 559.2],
        ]],
    );
    // Ceiling with the light's rectangle cut out: a 3×3 grid of quads minus the centre.
    let xs = [556.0, 343.0, 213.0, 0.0];
    let zs = [0.0, 227.0, 332.0, 559.2];
    let y = 548.8;
    let mut ceiling = Vec::new();
    for i in 0..3 {
        for j in 0..3 {
            if i == 1 && j == 1 {
                continue;
            }
            let (x0, x1, z0, z1) = (xs[i], xs[i + 1], zs[j], zs[j + 1]);
            ceiling.push([[x0, y, z0], [x0, y, z1], [x1, y, z1], [x1, y, z0]]);
        }
    }
    add(&mut d, "ceiling", 0, &ceiling);
    add(
        &mut d,
        "light",
        3,
        &[[
            [343.0, y, 227.0],
            [343.0, y, 332.0],
            [213.0, y, 332.0],
            [213.0, y, 227.0],
        ]],
    );
    add(
        &mut d,
        "back_wall",
        0,
        &[[
            [549.6, 0.0, 559.2],
            [0.0, 0.0, 559.2],
            [0.0, 548.8, 559.2],
            [556.0, 548.8, 559.2],
        ]],
    );
    add(
        &mut d,
        "green_wall",
        2,
        &[[
            [0.0, 0.0, 559.2],
            [0.0, 0.0, 0.0],
            [0.0, 548.8, 0.0],
            [0.0, 548.8, 559.2],
        ]],
    );
    add(
        &mut d,
        "red_wall",
        1,
        &[[
            [552.8, 0.0, 0.0],
            [549.6, 0.0, 559.2],
            [556.0, 548.8, 559.2],
            [556.0, 548.8, 0.0],
        ]],
    );
    add(
        &mut d,
        "short_block",
        0,
        &[
            [
                [130.0, 165.0, 65.0],
                [82.0, 165.0, 225.0],
                [240.0, 165.0, 272.0],
                [290.0, 165.0, 114.0],
            ],
            [
                [290.0, 0.0, 114.0],
                [290.0, 165.0, 114.0],
                [240.0, 165.0, 272.0],
                [240.0, 0.0, 272.0],
            ],
            [
                [130.0, 0.0, 65.0],
                [130.0, 165.0, 65.0],
                [290.0, 165.0, 114.0],
                [290.0, 0.0, 114.0],
            ],
            [
                [82.0, 0.0, 225.0],
                [82.0, 165.0, 225.0],
                [130.0, 165.0, 65.0],
                [130.0, 0.0, 65.0],
            ],
            [
                [240.0, 0.0, 272.0],
                [240.0, 165.0, 272.0],
                [82.0, 165.0, 225.0],
                [82.0, 0.0, 225.0],
            ],
        ],
    );
    add(
        &mut d,
        "tall_block",
        0,
        &[
            [
                [423.0, 330.0, 247.0],
                [265.0, 330.0, 296.0],
                [314.0, 330.0, 456.0],
                [472.0, 330.0, 406.0],
            ],
            [
                [423.0, 0.0, 247.0],
                [423.0, 330.0, 247.0],
                [472.0, 330.0, 406.0],
                [472.0, 0.0, 406.0],
            ],
            [
                [472.0, 0.0, 406.0],
                [472.0, 330.0, 406.0],
                [314.0, 330.0, 456.0],
                [314.0, 0.0, 456.0],
            ],
            [
                [314.0, 0.0, 456.0],
                [314.0, 330.0, 456.0],
                [265.0, 330.0, 296.0],
                [265.0, 0.0, 296.0],
            ],
            [
                [265.0, 0.0, 296.0],
                [265.0, 330.0, 296.0],
                [423.0, 330.0, 247.0],
                [423.0, 0.0, 247.0],
            ],
        ],
    );
    d.cameras.push(CameraDesc {
        name: "cornell".into(),
        eye: Vec3::new(278.0, 273.0, -800.0),
        target: Vec3::new(278.0, 273.0, 0.0),
        up: Vec3::Y,
        // 35 mm focal length on 25 mm film: 2 atan(12.5 / 35) ≈ 39.31°.
        fov_degrees: 2.0 * (12.5f64 / 35.0).atan().to_degrees(),
        film_px: None,
    });
    // The data are in millimetres; every length a user gives a built-in scene is in
    // metres, as the engine's.
    let s = d.metres_per_unit;
    for p in &mut d.positions {
        *p *= s;
    }
    for c in &mut d.cameras {
        c.eye *= s;
        c.target *= s;
    }
    d.metres_per_unit = 1.0;
    d
}

/// The Cornell box, built (in metres). See [`cornell_box_desc`].
pub fn cornell_box() -> Scene {
    // The preset is valid by construction; a failure here is a bug, caught by tests.
    Scene::build(&cornell_box_desc()).expect("the Cornell box preset is a valid scene")
}

/// A closed cube of side 1 m with each wall split into `k × k` square quads facing
/// inwards (`6 k²` faces), white (reflectance 0.5), emitting nothing: the benchmark
/// enclosure for view factors. Objects are named for the walls: `z0` (floor), `z1`,
/// `y0`, `y1`, `x0`, `x1`; faces are numbered wall by wall in that order, row by row.
pub fn subdivided_box_desc(k: usize) -> SceneDesc {
    let k = k.max(1);
    let mut d = SceneDesc {
        metres_per_unit: 1.0,
        materials: vec![MaterialDesc {
            name: "white".into(),
            reflectance: Rgb::new(0.5, 0.5, 0.5),
            emission: Rgb::ZERO,
            two_sided: false,
            source: SourceLoc {
                file: "<box>".into(),
                line: 0,
            },
            specular: Default::default(),
        }],
        ..Default::default()
    };
    // (name, origin, u, v) with u × v the inward normal.
    let walls = [
        ("z0", Vec3::ZERO, Vec3::X, Vec3::Y),
        ("z1", Vec3::Z, Vec3::Y, Vec3::X),
        ("y0", Vec3::ZERO, Vec3::Z, Vec3::X),
        ("y1", Vec3::Y, Vec3::X, Vec3::Z),
        ("x0", Vec3::ZERO, Vec3::Y, Vec3::Z),
        ("x1", Vec3::X, Vec3::Z, Vec3::Y),
    ];
    let h = 1.0 / k as f64;
    let mut line = 0;
    for (name, o, u, v) in walls {
        let base = d.positions.len() as u32;
        for b in 0..=k {
            for a in 0..=k {
                d.positions
                    .push(o + u * (a as f64 * h) + v * (b as f64 * h));
            }
        }
        let id = |a: usize, b: usize| base + (b * (k + 1) + a) as u32;
        let mut faces = Vec::with_capacity(k * k);
        for b in 0..k {
            for a in 0..k {
                line += 1;
                faces.push(FaceDesc {
                    vertices: vec![id(a, b), id(a + 1, b), id(a + 1, b + 1), id(a, b + 1)],
                    material: 0,
                    source: SourceLoc {
                        file: "<box>".into(),
                        line,
                    },
                });
            }
        }
        d.objects.push(ObjectDesc {
            name: name.into(),
            faces,
        });
    }
    d
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::FaceId;

    #[test]
    fn cornell_box_builds_with_the_light_cut_out_of_the_ceiling() {
        let s = cornell_box();
        // 1 floor + 8 ceiling + 1 light + back + green + 2 red triangles + 10 block faces
        // as given; the floor is then split where the blocks stand on it.
        let n = s.geometry().faces.len() as u32;
        let floor = (0..n)
            .filter(|&f| s.face_object_name(FaceId(f)) == "floor")
            .count() as u32;
        assert!(floor > 1);
        assert_eq!(n - floor, 23);
        let light = s
            .materials()
            .iter()
            .position(|m| m.name == "light")
            .unwrap();
        let light_area: f64 = (0..n)
            .filter(|&f| s.face_material(FaceId(f)).index() == light)
            .map(|f| s.geometry().faces[f as usize].area)
            .sum();
        assert!((light_area - 0.130 * 0.105).abs() < 1e-12);
        let ceiling: f64 = (0..n)
            .filter(|&f| s.face_object_name(FaceId(f)) == "ceiling")
            .map(|f| s.geometry().faces[f as usize].area)
            .sum();
        assert!((ceiling + light_area - 0.556 * 0.5592).abs() < 1e-12);
        // Ceiling is one surface of 8 quads (shared edges); the red wall one of 2
        // triangles; the floor's visible pieces one surface (those under the blocks, cut
        // off along the contact lines, are hidden surfaces of their own).
        let surf = |name: &str| {
            let mut v: Vec<u32> = (0..n)
                .filter(|&f| s.face_object_name(FaceId(f)) == name)
                .filter(|&f| !s.geometry().faces[f as usize].hidden)
                .map(|f| s.geometry().faces[f as usize].surface.0)
                .collect();
            v.dedup();
            v.len()
        };
        assert_eq!(surf("ceiling"), 1);
        assert_eq!(surf("red_wall"), 1);
        assert_eq!(surf("floor"), 1);
        let p = s.emitted_power();
        assert!((p.0[0] - std::f64::consts::PI * 18.387 * light_area).abs() < 1e-9);
        assert!(s
            .warnings()
            .iter()
            .any(|w| w.message.contains("not planar")));
    }

    #[test]
    fn cornell_camera_has_the_red_wall_on_the_left() {
        let s = cornell_box();
        let cam = &s.cameras()[0];
        // Image right is forward × up = −x; the red wall is at x ≈ 0.556 m.
        assert!((cam.right - Vec3::new(-1.0, 0.0, 0.0)).length() < 1e-12);
        assert!((cam.fov_degrees - 39.3077).abs() < 1e-3);
    }
}
