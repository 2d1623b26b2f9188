//! Tests of the glTF reader.

use super::loader::{loc, Names};
use super::nodes::vec3_f32;
use super::uri::{decode_base64, decode_data_uri, relative_path};
use super::*;
use crate::texture::srgb_to_linear;
use radiosity::scene::{FaceDesc, Warning};
use radiosity::{Error, ErrorKind, Rgb, SourceLoc, Vec3};
use serde_json::{json, Value};

fn b64(bytes: &[u8]) -> String {
    const ALPHABET: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut out = String::new();
    for chunk in bytes.chunks(3) {
        let b = [
            chunk[0],
            *chunk.get(1).unwrap_or(&0),
            *chunk.get(2).unwrap_or(&0),
        ];
        let n = (u32::from(b[0]) << 16) | (u32::from(b[1]) << 8) | u32::from(b[2]);
        for i in 0..4 {
            if i <= chunk.len() {
                out.push(ALPHABET[(n >> (18 - 6 * i)) as usize & 63] as char);
            } else {
                out.push('=');
            }
        }
    }
    out
}

fn data_uri(bytes: &[u8]) -> String {
    format!("data:application/octet-stream;base64,{}", b64(bytes))
}

/// A binary glTF container around `json` and an optional BIN chunk.
fn glb(json: &[u8], bin: Option<&[u8]>) -> Vec<u8> {
    let mut json = json.to_vec();
    while !json.len().is_multiple_of(4) {
        json.push(b' ');
    }
    let mut body = Vec::new();
    body.extend((json.len() as u32).to_le_bytes());
    body.extend(b"JSON");
    body.extend(&json);
    if let Some(bin) = bin {
        let mut bin = bin.to_vec();
        while bin.len() % 4 != 0 {
            bin.push(0);
        }
        body.extend((bin.len() as u32).to_le_bytes());
        body.extend(b"BIN\0");
        body.extend(&bin);
    }
    let mut out = Vec::new();
    out.extend(b"glTF");
    out.extend(2u32.to_le_bytes());
    out.extend((12 + body.len() as u32).to_le_bytes());
    out.extend(body);
    out
}

/// The binary data of a test file: one buffer, with its views and accessors.
#[derive(Default)]
struct Bin {
    data: Vec<u8>,
    views: Vec<Value>,
    accessors: Vec<Value>,
}

impl Bin {
    fn view(&mut self, bytes: &[u8]) -> usize {
        while !self.data.len().is_multiple_of(4) {
            self.data.push(0);
        }
        let offset = self.data.len();
        self.data.extend(bytes);
        self.views
            .push(json!({"buffer": 0, "byteOffset": offset, "byteLength": bytes.len()}));
        self.views.len() - 1
    }
    fn accessor(&mut self, bytes: &[u8], count: usize, ty: &str, component: u32) -> usize {
        let view = self.view(bytes);
        self.accessors.push(json!({
            "bufferView": view, "componentType": component, "count": count, "type": ty
        }));
        self.accessors.len() - 1
    }
    fn vec3(&mut self, points: &[[f32; 3]]) -> usize {
        let bytes: Vec<u8> = points
            .iter()
            .flatten()
            .flat_map(|v| v.to_le_bytes())
            .collect();
        self.accessor(&bytes, points.len(), "VEC3", 5126)
    }
    fn u16s(&mut self, indices: &[u16]) -> usize {
        let bytes: Vec<u8> = indices.iter().flat_map(|v| v.to_le_bytes()).collect();
        self.accessor(&bytes, indices.len(), "SCALAR", 5123)
    }
    fn u32s(&mut self, indices: &[u32]) -> usize {
        let bytes: Vec<u8> = indices.iter().flat_map(|v| v.to_le_bytes()).collect();
        self.accessor(&bytes, indices.len(), "SCALAR", 5125)
    }
    fn set_views(&self, doc: &mut Value) {
        doc["bufferViews"] = Value::Array(self.views.clone());
        doc["accessors"] = Value::Array(self.accessors.clone());
    }
    /// Puts the buffer in `doc` as a base64 data: URI.
    fn embed(&self, doc: &mut Value) {
        self.set_views(doc);
        doc["buffers"] = json!([{"byteLength": self.data.len(), "uri": data_uri(&self.data)}]);
    }
    /// A .glb of `doc` with the buffer in its BIN chunk.
    fn glb(&self, doc: &mut Value) -> Vec<u8> {
        self.set_views(doc);
        doc["buffers"] = json!([{"byteLength": self.data.len()}]);
        glb(&serde_json::to_vec(doc).unwrap(), Some(&self.data))
    }
}

fn no_files(name: &str) -> Result<Vec<u8>, String> {
    Err(format!("no such file: {name}"))
}

fn parse_named(doc: &Value, file: &str) -> Result<SceneDesc> {
    parse_gltf(
        &serde_json::to_vec_pretty(doc).unwrap(),
        file,
        &mut no_files,
    )
}

fn parse(doc: &Value) -> Result<SceneDesc> {
    parse_named(doc, "test.gltf")
}

/// Expects a parse error at `test.gltf` (line 0) mentioning `needle`.
fn expect_error(result: Result<SceneDesc>, needle: &str) -> Error {
    let err = result.expect_err("expected an error");
    assert_eq!(err.kind, ErrorKind::Parse, "{err}");
    assert_eq!(err.location, Some(loc("test.gltf")), "{err}");
    assert!(
        err.message.contains(needle),
        "{err:?} should mention {needle:?}"
    );
    err
}

fn warnings_with<'d>(desc: &'d SceneDesc, needle: &str) -> Vec<&'d Warning> {
    desc.warnings
        .iter()
        .filter(|w| w.message.contains(needle))
        .collect()
}

fn face_points(desc: &SceneDesc, face: &FaceDesc) -> Vec<Vec3> {
    face.vertices
        .iter()
        .map(|&v| desc.positions[v as usize])
        .collect()
}

/// Newell's normal (twice the vector area) of a face.
fn newell(desc: &SceneDesc, face: &FaceDesc) -> Vec3 {
    let p = face_points(desc, face);
    let mut n = Vec3::ZERO;
    for i in 0..p.len() {
        let (a, b) = (p[i], p[(i + 1) % p.len()]);
        n += Vec3::new(
            (a.y - b.y) * (a.z + b.z),
            (a.z - b.z) * (a.x + b.x),
            (a.x - b.x) * (a.y + b.y),
        );
    }
    n
}

fn assert_close(a: Vec3, b: Vec3) {
    assert!((a - b).length() < 1e-6, "{a} != {b}");
}

fn assert_rgb(a: Rgb, b: [f64; 3]) {
    assert!(
        a.0.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-6),
        "{a:?} != {b:?}"
    );
}

const FLOOR: [[f32; 3]; 4] = [
    [0.0, 0.0, 0.0],
    [1.0, 0.0, 0.0],
    [1.0, 0.0, -1.0],
    [0.0, 0.0, -1.0],
];
/// Counter-clockwise seen from above.
const FLOOR_TRIANGLES: [u16; 6] = [0, 1, 2, 0, 2, 3];
const LAMP: [[f32; 3]; 4] = [
    [0.25, 2.0, -0.25],
    [0.75, 2.0, -0.25],
    [0.75, 2.0, -0.75],
    [0.25, 2.0, -0.75],
];
/// Counter-clockwise seen from below.
const LAMP_TRIANGLES: [u32; 6] = [0, 2, 1, 0, 3, 2];

#[test]
fn the_default_white_base_colour_loads_clamped_with_a_warning() {
    // A material without pbrMetallicRoughness has glTF's default baseColorFactor of 1.
    let (bin, mut doc) = room();
    doc["materials"][0] = json!({"name": "floor"});
    let desc = parse_gltf(&bin.glb(&mut doc), "test.glb", &mut no_files).unwrap();
    assert_rgb(desc.materials[0].reflectance, [1.0, 1.0, 1.0]);
    let scene = radiosity::scene::Scene::build(&desc).expect("white is clamped, not refused");
    let w = scene
        .warnings()
        .iter()
        .find(|w| w.message.contains("clamped to at most 0.95"))
        .expect("a clamp warning");
    assert!(w.message.contains("'floor'"), "{}", w.message);
    let floor = (0..scene.geometry().faces.len())
        .map(|f| scene.face_reflectance(radiosity::geometry::FaceId(f as u32)))
        .find(|r| r.0[0] > 0.5)
        .unwrap();
    assert_rgb(floor, [0.95, 0.95, 0.95]);
}

/// A floor and an emitting quad above it, facing down.
fn room() -> (Bin, Value) {
    let mut bin = Bin::default();
    let floor_p = bin.vec3(&FLOOR);
    let floor_i = bin.u16s(&FLOOR_TRIANGLES);
    let lamp_p = bin.vec3(&LAMP);
    let lamp_i = bin.u32s(&LAMP_TRIANGLES);
    let doc = json!({
        "asset": {"version": "2.0", "generator": "test"},
        "extensionsUsed": ["KHR_materials_emissive_strength"],
        "scene": 0,
        "scenes": [{"nodes": [0, 1]}],
        "nodes": [{"name": "floor", "mesh": 0}, {"name": "lamp", "mesh": 1}],
        "meshes": [
            {"name": "floor_mesh", "primitives": [
                {"attributes": {"POSITION": floor_p}, "indices": floor_i, "material": 0}]},
            {"primitives": [
                {"attributes": {"POSITION": lamp_p}, "indices": lamp_i, "material": 1}]}
        ],
        "materials": [
            {"name": "floor",
             "pbrMetallicRoughness": {"baseColorFactor": [0.8, 0.6, 0.4, 1.0],
                                      "metallicFactor": 0.0}},
            {"name": "lamp",
             "pbrMetallicRoughness": {"baseColorFactor": [0.1, 0.1, 0.1, 1.0],
                                      "metallicFactor": 0.0},
             "emissiveFactor": [1.0, 0.5, 0.25],
             "doubleSided": true,
             "extensions": {"KHR_materials_emissive_strength": {"emissiveStrength": 10.0}}}
        ]
    });
    (bin, doc)
}

fn room_gltf() -> Value {
    let (bin, mut doc) = room();
    bin.embed(&mut doc);
    doc
}

#[test]
fn emitting_quad_and_floor() {
    let desc = parse(&room_gltf()).unwrap();
    assert_eq!(desc.metres_per_unit, 1.0);
    assert_eq!(desc.positions.len(), 8);
    for (p, q) in desc.positions.iter().zip(FLOOR.iter().chain(LAMP.iter())) {
        assert_close(*p, vec3_f32(*q));
    }
    let names: Vec<&str> = desc.objects.iter().map(|o| o.name.as_str()).collect();
    assert_eq!(names, ["floor", "lamp"]);
    let faces: Vec<Vec<u32>> = desc
        .objects
        .iter()
        .flat_map(|o| o.faces.iter().map(|f| f.vertices.clone()))
        .collect();
    assert_eq!(faces, [[0, 1, 2], [0, 2, 3], [4, 6, 5], [4, 7, 6]]);
    for f in &desc.objects[0].faces {
        assert_eq!(f.material, 0);
        assert!(newell(&desc, f).normalize().abs_diff_eq(Vec3::Y, 1e-9));
        assert_eq!(f.source, loc("test.gltf"));
    }
    for f in &desc.objects[1].faces {
        assert_eq!(f.material, 1);
        assert!(newell(&desc, f).normalize().abs_diff_eq(Vec3::NEG_Y, 1e-9));
    }
    let [floor, lamp] = &desc.materials[..] else {
        panic!("two materials expected: {:?}", desc.materials)
    };
    assert_eq!(floor.name, "floor");
    assert_rgb(floor.reflectance, [0.8, 0.6, 0.4]);
    assert!(floor.emission.is_zero());
    assert!(!floor.two_sided);
    assert_eq!(lamp.name, "lamp");
    assert_rgb(lamp.reflectance, [0.1, 0.1, 0.1]);
    assert_eq!(lamp.emission, Rgb::new(10.0, 5.0, 2.5));
    assert!(lamp.two_sided);
    // One warning: how emission is read.
    assert_eq!(desc.warnings.len(), 1, "{:?}", desc.warnings);
    let w = &desc.warnings[0];
    assert!(w.message.contains("W/(m² sr)"), "{w}");
    assert_eq!(w.location, Some(loc("test.gltf")));
    assert!(desc.cameras.is_empty());
    // The description is a valid scene.
    radiosity::scene::Scene::build(&desc).unwrap();
}

#[test]
fn glb_round_trip() {
    let (bin, mut doc) = room();
    let from_glb = parse_gltf(&bin.glb(&mut doc), "room.glb", &mut no_files).unwrap();
    let (bin, mut doc) = room();
    bin.embed(&mut doc);
    let from_json = parse_named(&doc, "room.glb").unwrap_err();
    assert!(from_json.message.contains("magic"), "{from_json}");
    let from_json = parse_named(&doc, "room.gltf").unwrap();
    assert_eq!(from_glb.positions, from_json.positions);
    assert_eq!(from_glb.objects.len(), from_json.objects.len());
    for (a, b) in from_glb.objects.iter().zip(&from_json.objects) {
        assert_eq!(a.name, b.name);
        let va: Vec<_> = a.faces.iter().map(|f| (&f.vertices, f.material)).collect();
        let vb: Vec<_> = b.faces.iter().map(|f| (&f.vertices, f.material)).collect();
        assert_eq!(va, vb);
    }
    for (a, b) in from_glb.materials.iter().zip(&from_json.materials) {
        assert_eq!(
            (&a.name, a.reflectance, a.emission, a.two_sided),
            (&b.name, b.reflectance, b.emission, b.two_sided)
        );
    }
    assert_eq!(from_glb.materials.len(), 2);
    assert_eq!(from_glb.objects[0].faces[0].source, loc("room.glb"));
    // Content decides: a .glb under another name still loads.
    let (bin, mut doc) = room();
    let desc = parse_gltf(&bin.glb(&mut doc), "scene.bin", &mut no_files).unwrap();
    assert_eq!(desc.positions, from_json.positions);
}

#[test]
fn node_transforms_compose() {
    let mut bin = Bin::default();
    let p = bin.vec3(&[[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]);
    let h = std::f32::consts::FRAC_1_SQRT_2;
    let mut doc = json!({
        "asset": {"version": "2.0"},
        // No default scene: all root nodes (0, 2, 3) are loaded.
        "nodes": [
            {"name": "parent", "translation": [10.0, 0.0, 0.0], "children": [1]},
            {"name": "child", "mesh": 0, "translation": [1.0, 2.0, 3.0],
             "rotation": [0.0, 0.0, h, h], "scale": [2.0, 2.0, 2.0]},
            {"mesh": 0, "matrix": [3.0, 0.0, 0.0, 0.0, 0.0, 3.0, 0.0, 0.0,
                                   0.0, 0.0, 3.0, 0.0, 0.0, 0.0, 5.0, 1.0]},
            {"mesh": 0},
            {"mesh": 1}
        ],
        "meshes": [
            {"name": "tri", "primitives": [{"attributes": {"POSITION": p}}]},
            {"primitives": [{"attributes": {"POSITION": p}}]}
        ]
    });
    bin.embed(&mut doc);
    let desc = parse(&doc).unwrap();
    let names: Vec<&str> = desc.objects.iter().map(|o| o.name.as_str()).collect();
    assert_eq!(names, ["child", "tri", "tri.2", "node4"]);
    let points = |i: usize| face_points(&desc, &desc.objects[i].faces[0]);
    let child = points(0);
    assert_close(child[0], Vec3::new(11.0, 4.0, 3.0));
    assert_close(child[1], Vec3::new(9.0, 2.0, 3.0));
    assert_close(child[2], Vec3::new(11.0, 2.0, 5.0));
    let scaled = points(1);
    assert_close(scaled[0], Vec3::new(3.0, 0.0, 5.0));
    assert_close(scaled[1], Vec3::new(0.0, 3.0, 5.0));
    assert_close(scaled[2], Vec3::new(0.0, 0.0, 8.0));
    assert_close(points(2)[0], Vec3::X);
    // The primitives had no material: one default material, one warning.
    assert_eq!(desc.materials.len(), 1);
    assert_eq!(desc.materials[0].name, DEFAULT_MATERIAL_NAME);
    assert_eq!(desc.materials[0].reflectance, Rgb::splat(0.5));
    assert!(desc
        .objects
        .iter()
        .all(|o| o.faces.iter().all(|f| f.material == 0)));
    assert_eq!(warnings_with(&desc, "default material").len(), 1);
    assert_eq!(desc.warnings.len(), 1, "{:?}", desc.warnings);
}

/// The floor under a node with `scale`, the first face's Newell normal and vertices.
fn floor_scaled(scale: [f32; 3]) -> (Vec3, Vec<u32>, SceneDesc) {
    let (bin, mut doc) = room();
    doc["nodes"][0]["scale"] = json!(scale);
    bin.embed(&mut doc);
    let desc = parse(&doc).unwrap();
    let face = &desc.objects[0].faces[0];
    (newell(&desc, face).normalize(), face.vertices.clone(), desc)
}

#[test]
fn negative_determinant_flips_winding() {
    let (n, v, _) = floor_scaled([1.0, 1.0, 1.0]);
    assert_close(n, Vec3::Y);
    assert_eq!(v, [0, 1, 2]);
    // A mirror: positions mirrored, winding reversed, so the front still faces up.
    let (n, v, desc) = floor_scaled([-1.0, 1.0, 1.0]);
    assert_close(n, Vec3::Y);
    assert_eq!(v, [0, 2, 1]);
    assert_close(desc.positions[1], Vec3::new(-1.0, 0.0, 0.0));
    // Two negative scales are a rotation by 180° about z: no flip, the floor faces down.
    let (n, v, _) = floor_scaled([-1.0, -1.0, 1.0]);
    assert_close(n, Vec3::NEG_Y);
    assert_eq!(v, [0, 1, 2]);
}

#[test]
fn strips_and_fans() {
    let mut bin = Bin::default();
    let quad = [
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [1.0, 1.0, 0.0],
    ];
    let strip = bin.vec3(&quad);
    let fan = bin.vec3(&[
        [0.0, 0.0, 1.0],
        [1.0, 0.0, 1.0],
        [1.0, 1.0, 1.0],
        [0.0, 1.0, 1.0],
    ]);
    // A strip whose last triangle repeats an index (a degenerate join), and a triangle
    // list with a stray fourth index.
    let joined = bin.u16s(&[0, 1, 2, 3, 3]);
    let stray = bin.u16s(&[0, 1, 2, 3]);
    let mut doc = json!({
        "asset": {"version": "2.0"},
        "scenes": [{"nodes": [0]}],
        "scene": 0,
        "nodes": [{"mesh": 0}],
        "meshes": [{"primitives": [
            {"attributes": {"POSITION": strip}, "mode": 5},
            {"attributes": {"POSITION": fan}, "mode": 6},
            {"attributes": {"POSITION": strip}, "mode": 5, "indices": joined},
            {"attributes": {"POSITION": strip}, "mode": 4, "indices": stray}
        ]}]
    });
    bin.embed(&mut doc);
    let desc = parse(&doc).unwrap();
    assert_eq!(desc.objects.len(), 1);
    assert_eq!(desc.objects[0].name, "node0");
    let faces: Vec<Vec<u32>> = desc.objects[0]
        .faces
        .iter()
        .map(|f| f.vertices.clone())
        .collect();
    // The strip's vertices (0..4) are shared by the primitives that use its accessor.
    assert_eq!(desc.positions.len(), 8);
    assert_eq!(
        faces,
        [
            [0, 1, 2],
            [2, 1, 3],
            [5, 6, 4],
            [6, 7, 4],
            [0, 1, 2],
            [2, 1, 3],
            [0, 1, 2]
        ]
    );
    for f in &desc.objects[0].faces {
        assert_close(newell(&desc, f).normalize(), Vec3::Z);
    }
    assert_eq!(warnings_with(&desc, "not a multiple of 3").len(), 1);
    assert_eq!(warnings_with(&desc, "degenerate").len(), 1);
}

#[test]
fn cameras_become_camera_descs() {
    let h = std::f32::consts::FRAC_1_SQRT_2;
    let doc = json!({
        "asset": {"version": "2.0"},
        "scene": 0,
        "scenes": [{"nodes": [0, 1, 2]}],
        "nodes": [
            {"name": "front", "camera": 0, "translation": [0.0, 1.0, 5.0]},
            // Turned 90° about +y: looks along −x.
            {"name": "side", "camera": 1, "translation": [1.0, 1.0, 1.0],
             "rotation": [0.0, h, 0.0, h]},
            {"camera": 2}
        ],
        "cameras": [
            {"name": "main", "type": "perspective",
             "perspective": {"yfov": 0.8, "aspectRatio": 1.5, "znear": 0.1}},
            {"type": "perspective", "perspective": {"yfov": 0.5, "znear": 0.1}},
            {"type": "orthographic",
             "orthographic": {"xmag": 1.0, "ymag": 1.0, "znear": 0.1, "zfar": 10.0}}
        ]
    });
    let desc = parse(&doc).unwrap();
    assert_eq!(desc.cameras.len(), 2, "{:?}", desc.cameras);
    let main = &desc.cameras[0];
    assert_eq!(main.name, "main");
    assert_close(main.eye, Vec3::new(0.0, 1.0, 5.0));
    assert_close(main.target, Vec3::new(0.0, 1.0, 4.0));
    assert_close(main.up, Vec3::Y);
    let yfov = f64::from(0.8f32);
    let expected = (2.0 * ((yfov / 2.0).tan() * 1.5).atan()).to_degrees();
    assert!((main.fov_degrees - expected).abs() < 1e-9);
    assert!(main.fov_degrees > yfov.to_degrees());
    let side = &desc.cameras[1];
    assert_eq!(side.name, "side");
    assert_close(side.eye, Vec3::ONE);
    assert_close(side.target, Vec3::new(0.0, 1.0, 1.0));
    assert_close(side.up, Vec3::Y);
    assert!((side.fov_degrees - f64::from(0.5f32).to_degrees()).abs() < 1e-9);
    assert_eq!(warnings_with(&desc, "no aspectRatio; assuming 1").len(), 1);
    assert_eq!(warnings_with(&desc, "not a perspective camera").len(), 1);
    assert_eq!(desc.warnings.len(), 2, "{:?}", desc.warnings);
    // A camera through a parent transform.
    let doc = json!({
        "asset": {"version": "2.0"},
        "nodes": [{"translation": [0.0, 0.0, 2.0], "scale": [3.0, 3.0, 3.0],
                   "children": [1]},
                  {"camera": 0, "translation": [1.0, 0.0, 0.0]}],
        "cameras": [{"type": "perspective",
                     "perspective": {"yfov": 1.0, "aspectRatio": 1.0, "znear": 0.1}}]
    });
    let desc = parse(&doc).unwrap();
    let c = &desc.cameras[0];
    assert_eq!(c.name, "camera0");
    assert_close(c.eye, Vec3::new(3.0, 0.0, 2.0));
    assert_close(c.target, Vec3::new(3.0, 0.0, 1.0));
    assert!((c.fov_degrees - 1f64.to_degrees()).abs() < 1e-9);
}

/// The room with its floor primitive in `mode`.
fn room_with_mode(mode: u32, mesh_name: Option<&str>) -> Value {
    let mut doc = room_gltf();
    doc["meshes"][0]["primitives"][0]["mode"] = json!(mode);
    match mesh_name {
        Some(name) => doc["meshes"][0]["name"] = json!(name),
        None => {
            doc["meshes"][0].as_object_mut().unwrap().remove("name");
        }
    }
    doc
}

#[test]
fn non_triangle_modes_are_errors() {
    expect_error(
        parse(&room_with_mode(1, Some("x"))),
        "mesh 'x' primitive 0 uses mode LINES; only triangles are supported",
    );
    expect_error(
        parse(&room_with_mode(0, None)),
        "mesh 0 primitive 0 uses mode POINTS; only triangles are supported",
    );
    expect_error(parse(&room_with_mode(2, None)), "LINE_LOOP");
    expect_error(parse(&room_with_mode(3, None)), "LINE_STRIP");
    expect_error(parse(&room_with_mode(9, None)), "invalid mode");
}

#[test]
fn compressed_files_are_rejected() {
    let mut doc = room_gltf();
    doc["extensionsUsed"] = json!(["KHR_draco_mesh_compression"]);
    doc["extensionsRequired"] = json!(["KHR_draco_mesh_compression"]);
    let err = expect_error(parse(&doc), "requires KHR_draco_mesh_compression");
    assert!(err.message.contains("re-export"), "{err}");
    let mut doc = room_gltf();
    doc["extensionsUsed"] = json!(["EXT_meshopt_compression"]);
    let err = expect_error(parse(&doc), "uses EXT_meshopt_compression");
    assert!(err.message.contains("uncompressed"), "{err}");
    // Also inside a .glb, and before anything else about the file is looked at.
    let glb_bytes = glb(
        br#"{"asset":{"version":"2.0"},"extensionsRequired":["KHR_draco_mesh_compression"],
            "meshes":[{"primitives":[{"attributes":{},"extensions":
            {"KHR_draco_mesh_compression":{"bufferView":7,"attributes":{}}}}]}]}"#,
        None,
    );
    let err = parse_gltf(&glb_bytes, "test.glb", &mut no_files).unwrap_err();
    assert!(err.message.contains("Draco"), "{err}");
    // Other unsupported required extensions: a warning.
    let mut doc = room_gltf();
    doc["extensionsRequired"] = json!(["EXT_unknown_thing", "KHR_mesh_quantization"]);
    let desc = parse(&doc).unwrap();
    assert_eq!(
        warnings_with(
            &desc,
            "required extension 'EXT_unknown_thing' is not supported"
        )
        .len(),
        1,
        "{:?}",
        desc.warnings
    );
}

fn png(width: u32, height: u32, rgb: &[u8]) -> Vec<u8> {
    use ::image::ImageEncoder;
    let mut out = Vec::new();
    ::image::codecs::png::PngEncoder::new(&mut out)
        .write_image(rgb, width, height, ::image::ExtendedColorType::Rgb8)
        .unwrap();
    out
}

/// The room with a base-colour texture on the floor, its image given by `image`.
fn textured_room(image: Value) -> Value {
    let mut doc = room_gltf();
    doc["images"] = json!([image]);
    doc["textures"] = json!([{"source": 0}]);
    doc["materials"][0]["pbrMetallicRoughness"]["baseColorTexture"] = json!({"index": 0});
    doc
}

#[test]
fn base_colour_textures_are_averaged_in_linear_light() {
    // Red and black: the linear average is (0.5, 0, 0), times the factor.
    let texture = png(2, 1, &[255, 0, 0, 0, 0, 0]);
    let desc = parse(&textured_room(json!({"uri": format!(
        "data:image/png;base64,{}",
        b64(&texture)
    )})))
    .unwrap();
    assert_rgb(desc.materials[0].reflectance, [0.4, 0.0, 0.0]);
    assert_eq!(desc.warnings.len(), 1, "{:?}", desc.warnings);
    // sRGB 128 is 0.2158605 linear.
    let grey = png(1, 1, &[128, 128, 128]);
    let (mut bin, mut doc) = room();
    let view = bin.view(&grey);
    doc["images"] = json!([{"bufferView": view, "mimeType": "image/png"}]);
    doc["textures"] = json!([{"source": 0}]);
    doc["materials"][0]["pbrMetallicRoughness"]["baseColorTexture"] = json!({"index": 0});
    doc["materials"][0]["pbrMetallicRoughness"]["baseColorFactor"] = json!([1, 1, 0.5, 1]);
    let desc = parse_gltf(&bin.glb(&mut doc), "test.glb", &mut no_files).unwrap();
    let g = srgb_to_linear(128.0 / 255.0);
    assert!((g - 0.2158605).abs() < 1e-6);
    assert_rgb(desc.materials[0].reflectance, [g, g, g * 0.5]);
    // An external PNG, read through `read`.
    let mut read = |name: &str| {
        if name == "tex/wood grain.png" {
            Ok(png(1, 1, &[255, 255, 255]))
        } else {
            Err(format!("no such file: {name}"))
        }
    };
    let doc = textured_room(json!({"uri": "tex/wood%20grain.png"}));
    let desc = parse_gltf(&serde_json::to_vec(&doc).unwrap(), "test.gltf", &mut read).unwrap();
    assert_rgb(desc.materials[0].reflectance, [0.8, 0.6, 0.4]);
}

#[test]
fn undecodable_textures_warn_and_use_the_factor() {
    let cases = [
        (
            json!({"uri": format!("data:image/jpeg;base64,{}", b64(b"\xFF\xD8\xFF\xE0 jpeg")),
                   "mimeType": "image/jpeg"}),
            "JPEG",
        ),
        (
            json!({"uri": "missing.png"}),
            "cannot be read: no such file: missing.png",
        ),
        (
            json!({"uri": data_uri(b"\x89PNG\r\n\x1a\n not really")}),
            "not a readable PNG",
        ),
        (json!({"uri": data_uri(b"GIF89a")}), "is not a PNG"),
    ];
    for (image, needle) in cases {
        let desc = parse(&textured_room(image)).unwrap();
        assert_rgb(desc.materials[0].reflectance, [0.8, 0.6, 0.4]);
        let w = warnings_with(&desc, needle);
        assert_eq!(w.len(), 1, "{needle}: {:?}", desc.warnings);
        assert!(w[0].message.contains("baseColorTexture"), "{}", w[0]);
    }
    // A texture that escapes the folder is an error, as for buffers.
    expect_error(
        parse(&textured_room(json!({"uri": "../outside.png"}))),
        "outside the scene's folder",
    );
}

#[test]
fn emission_warning_once_and_strength_default() {
    let mut doc = room_gltf();
    // A second emitter without the extension: strength 1.
    doc["materials"][0]["emissiveFactor"] = json!([0.5, 0.5, 0.5]);
    let desc = parse(&doc).unwrap();
    assert_eq!(desc.materials[0].emission, Rgb::splat(0.5));
    assert_eq!(warnings_with(&desc, "W/(m² sr)").len(), 1);
    // Metallic materials: one warning.
    let mut doc = room_gltf();
    doc["materials"][0]["pbrMetallicRoughness"]
        .as_object_mut()
        .unwrap()
        .remove("metallicFactor");
    let desc = parse(&doc).unwrap();
    assert_eq!(warnings_with(&desc, "metallic").len(), 1);
    // Negative values are errors.
    let mut doc = room_gltf();
    doc["materials"][1]["extensions"]["KHR_materials_emissive_strength"]["emissiveStrength"] =
        json!(-1.0);
    expect_error(parse(&doc), "must be finite and not negative");
}

/// Parses with a `read` that serves `files` and records what was asked for.
fn parse_with_files(doc: &Value, files: &[(&str, Vec<u8>)]) -> (Result<SceneDesc>, Vec<String>) {
    let mut asked = Vec::new();
    let mut read = |name: &str| {
        asked.push(name.to_owned());
        files
            .iter()
            .find(|(n, _)| *n == name)
            .map(|(_, b)| b.clone())
            .ok_or_else(|| format!("no such file: {name}"))
    };
    let result = parse_gltf(&serde_json::to_vec(doc).unwrap(), "test.gltf", &mut read);
    (result, asked)
}

#[test]
fn external_buffers() {
    let (bin, mut doc) = room();
    bin.set_views(&mut doc);
    doc["buffers"] = json!([{"byteLength": bin.data.len(), "uri": "data/room%20one.bin"}]);
    let (result, asked) = parse_with_files(&doc, &[("data/room one.bin", bin.data.clone())]);
    assert_eq!(result.unwrap().positions.len(), 8);
    assert_eq!(asked, ["data/room one.bin"]);
    // A '..' that stays inside the folder is resolved before reading.
    doc["buffers"][0]["uri"] = json!("data/x/..\\./room%20one.bin");
    let (result, asked) = parse_with_files(&doc, &[("data/room one.bin", bin.data.clone())]);
    assert_eq!(result.unwrap().positions.len(), 8);
    assert_eq!(asked, ["data/room one.bin"]);
    doc["buffers"][0]["uri"] = json!("data/room%20one.bin");
    // Missing file.
    let (result, _) = parse_with_files(&doc, &[]);
    let err = expect_error(result, "cannot read buffer 0 from 'data/room one.bin'");
    assert!(err.message.contains("no such file"), "{err}");
    // Shorter than declared.
    let (result, _) = parse_with_files(&doc, &[("data/room one.bin", bin.data[..20].to_vec())]);
    expect_error(result, "declares");
    // Absurd size: rejected before anything is read.
    doc["buffers"][0]["byteLength"] = json!(100_000_000_000u64);
    let (result, asked) = parse_with_files(&doc, &[("data/room one.bin", bin.data.clone())]);
    expect_error(result, "declares 100000000000 bytes");
    assert!(asked.is_empty());
    // Escaping or absolute paths: rejected before anything is read.
    for uri in [
        "../room.bin",
        "data/../../room.bin",
        "/abs/room.bin",
        "\\server\\room.bin",
        "C:/room.bin",
        "C:\\room.bin",
        "%2e%2e/room.bin",
        "data\\..\\..\\room.bin",
    ] {
        doc["buffers"][0]["byteLength"] = json!(bin.data.len());
        doc["buffers"][0]["uri"] = json!(uri);
        let (result, asked) = parse_with_files(&doc, &[]);
        expect_error(result, "outside the scene's folder");
        assert!(asked.is_empty(), "{uri}");
    }
    doc["buffers"][0]["uri"] = json!("https://example.com/room.bin");
    let (result, asked) = parse_with_files(&doc, &[]);
    expect_error(result, "only relative file paths and data: URIs");
    assert!(asked.is_empty());
}

/// Edits the room (with an embedded buffer) and expects an error mentioning `needle`.
fn expect_room_error(edit: impl FnOnce(&mut Value), needle: &str) {
    let mut doc = room_gltf();
    edit(&mut doc);
    expect_error(parse(&doc), needle);
}

#[test]
fn bad_references_and_ranges_are_errors() {
    expect_room_error(
        |d| d["bufferViews"][0]["byteOffset"] = json!(10_000),
        "buffer view 0 (offset 10000, length 48) lies outside buffer 0",
    );
    expect_room_error(
        |d| d["bufferViews"][0]["byteLength"] = json!(u64::MAX),
        "lies outside buffer 0",
    );
    expect_room_error(
        |d| d["accessors"][0]["count"] = json!(1000),
        "do not fit in buffer view 0",
    );
    expect_room_error(
        |d| d["accessors"][0]["byteOffset"] = json!(u64::MAX - 3),
        "do not fit in buffer view 0",
    );
    expect_room_error(
        |d| d["accessors"][0]["count"] = json!(u64::MAX),
        "do not fit in buffer view 0",
    );
    expect_room_error(
        |d| d["bufferViews"][0]["byteStride"] = json!(4),
        "byteStride 4, less than the 12-byte element",
    );
    expect_room_error(
        |d| d["accessors"][0]["type"] = json!("VEC2"),
        "has type VEC2, expected VEC3",
    );
    expect_room_error(
        |d| d["accessors"][1]["componentType"] = json!(5126),
        "component type FLOAT, which is not allowed here",
    );
    expect_room_error(
        |d| d["meshes"][0]["primitives"][0]["indices"] = json!(99),
        "refers to accessor 99, which does not exist",
    );
    expect_room_error(
        |d| d["meshes"][0]["primitives"][0]["material"] = json!(7),
        "refers to material 7, which does not exist",
    );
    expect_room_error(
        |d| d["nodes"][0]["mesh"] = json!(5),
        "refers to mesh 5, which does not exist",
    );
    expect_room_error(
        |d| d["scenes"][0]["nodes"] = json!([0, 9]),
        "node 9 does not exist",
    );
    expect_room_error(
        |d| d["scene"] = json!(3),
        "the default scene 3 does not exist",
    );
    expect_room_error(
        |d| d["nodes"][1]["children"] = json!([1]),
        "is reached more than once",
    );
    expect_room_error(
        |d| d["scenes"][0]["nodes"] = json!([0, 1, 0]),
        "is reached more than once",
    );
    expect_room_error(
        |d| {
            d["meshes"][0]["primitives"][0]["attributes"]
                .as_object_mut()
                .unwrap()
                .remove("POSITION");
        },
        "has no POSITION attribute",
    );
    expect_room_error(
        |d| d["buffers"][0]["uri"] = json!("data:application/octet-stream;base64,AA*A"),
        "invalid data: URI",
    );
    expect_room_error(|d| d["asset"]["version"] = json!("1.0"), "version '1.0'");
    expect_room_error(
        |d| d["nodes"][0]["rotation"] = json!([0.0, 0.0, 0.0, 0.0]),
        "zero rotation quaternion",
    );
    expect_room_error(
        |d| d["nodes"][0]["scale"] = json!([1e39, 1.0, 1.0]),
        "non-finite",
    );
    expect_room_error(
        |d| {
            d["accessors"][0]
                .as_object_mut()
                .unwrap()
                .remove("bufferView");
            d["accessors"][0]["count"] = json!(1u64 << 40);
        },
        "without a buffer view",
    );
}

#[test]
fn index_and_value_errors() {
    let mut bin = Bin::default();
    let p = bin.vec3(&[[0.0; 3], [1.0, 0.0, 0.0], [f32::INFINITY, 1.0, 0.0]]);
    let i = bin.u16s(&[0, 1, 7]);
    let q = bin.vec3(&[[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]);
    let mut doc = json!({
        "asset": {"version": "2.0"},
        "nodes": [{"mesh": 0}],
        "meshes": [{"name": "m", "primitives": [
            {"attributes": {"POSITION": q}, "indices": i}]}]
    });
    bin.embed(&mut doc);
    expect_error(
        parse(&doc),
        "mesh 'm' primitive 0: vertex index 7 is out of range (its POSITION accessor has 3 \
         vertices)",
    );
    doc["meshes"][0]["primitives"][0] = json!({"attributes": {"POSITION": p}});
    expect_error(parse(&doc), "non-finite position");
}

#[test]
fn sparse_accessors_and_quantized_positions() {
    let mut bin = Bin::default();
    // Base positions: 3 × VEC3 of normalized u16 (KHR_mesh_quantization).
    let base: Vec<u8> = [0u16, 0, 0, 65535, 0, 0, 0, 0, 0]
        .iter()
        .flat_map(|v| v.to_le_bytes())
        .collect();
    let p = bin.accessor(&base, 3, "VEC3", 5123);
    bin.accessors[p]["normalized"] = json!(true);
    let sparse_indices = bin.view(&[2u8]);
    let sparse_values = bin.view(
        &[0u16, 65535, 0]
            .iter()
            .flat_map(|v| v.to_le_bytes())
            .collect::<Vec<_>>(),
    );
    bin.accessors[p]["sparse"] = json!({
        "count": 1,
        "indices": {"bufferView": sparse_indices, "componentType": 5121},
        "values": {"bufferView": sparse_values}
    });
    let mut doc = json!({
        "asset": {"version": "2.0"},
        "extensionsUsed": ["KHR_mesh_quantization"],
        "extensionsRequired": ["KHR_mesh_quantization"],
        "nodes": [{"mesh": 0}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": p}, "material": 0}]}],
        "materials": [{"pbrMetallicRoughness": {"metallicFactor": 0}}]
    });
    bin.embed(&mut doc);
    let desc = parse(&doc).unwrap();
    assert_eq!(desc.positions, [Vec3::ZERO, Vec3::X, Vec3::Y]);
    assert_eq!(desc.materials[0].name, "material0");
    assert_eq!(desc.warnings, []);
    // A sparse index past the end.
    doc["accessors"][p]["sparse"]["count"] = json!(1);
    bin.data[bin.views[sparse_indices]["byteOffset"].as_u64().unwrap() as usize] = 3;
    bin.embed(&mut doc);
    expect_error(parse(&doc), "sparse index 3 is out of range");
}

#[test]
/// Regression: the `gltf` crate's own GLB reader subtracts the 12-byte header from
/// the declared length without checking it, and panics on a header whose length
/// field is below 12. Our reader checks every length first.
fn glb_whose_declared_length_is_shorter_than_its_header_is_an_error_not_a_panic() {
    let (bin, mut doc) = room();
    let good = bin.glb(&mut doc);
    for declared in [0u32, 1, 11] {
        let mut bad = good.clone();
        bad[8..12].copy_from_slice(&declared.to_le_bytes());
        let err = parse_gltf(&bad, "test.glb", &mut no_files).unwrap_err();
        assert_eq!(err.kind, ErrorKind::Parse, "{err}");
    }
}

#[test]
fn malformed_containers_are_errors() {
    let (bin, mut doc) = room();
    let good = bin.glb(&mut doc);
    parse_gltf(&good, "test.glb", &mut no_files).unwrap();
    for cut in [0, 3, 4, 11, 12, 16, 19, 20, 40, good.len() - 1] {
        let err = parse_gltf(&good[..cut], "test.glb", &mut no_files).unwrap_err();
        assert_eq!(err.kind, ErrorKind::Parse);
        assert_eq!(err.location, Some(loc("test.glb")), "{err}");
    }
    // Wrong magic.
    let mut bad = good.clone();
    bad[..4].copy_from_slice(b"gltf");
    let err = parse_gltf(&bad, "test.glb", &mut no_files).unwrap_err();
    assert!(err.message.contains("magic"), "{err}");
    // Wrong version.
    let mut bad = good.clone();
    bad[4] = 1;
    let err = parse_gltf(&bad, "test.glb", &mut no_files).unwrap_err();
    assert!(err.message.contains("version 1"), "{err}");
    // A chunk longer than the file.
    let mut bad = good.clone();
    bad[12..16].copy_from_slice(&u32::MAX.to_le_bytes());
    let err = parse_gltf(&bad, "test.glb", &mut no_files).unwrap_err();
    assert!(err.message.contains("truncated"), "{err}");
    // A BIN chunk first.
    let mut bad = good.clone();
    bad[16..20].copy_from_slice(b"BIN\0");
    let err = parse_gltf(&bad, "test.glb", &mut no_files).unwrap_err();
    assert!(err.message.contains("must be JSON"), "{err}");
    // A .glb without a BIN chunk whose buffer has no uri.
    let json_only = glb(&serde_json::to_vec(&doc).unwrap(), None);
    let err = parse_gltf(&json_only, "test.glb", &mut no_files).unwrap_err();
    assert!(err.message.contains("no BIN chunk"), "{err}");
    // JSON errors carry serde_json's line in .gltf files.
    let text = "{\n  \"asset\": {\"version\": \"2.0\"},\n  oops\n}\n";
    let err = parse_gltf(text.as_bytes(), "test.gltf", &mut no_files).unwrap_err();
    assert_eq!(err.kind, ErrorKind::Parse);
    assert_eq!(
        err.location,
        Some(SourceLoc {
            file: "test.gltf".into(),
            line: 3
        })
    );
    let text = "{\"asset\": {\"version\": \"2.0\"}, \"nodes\": [{\"mesh\": -1}]}";
    let err = parse_gltf(text.as_bytes(), "test.gltf", &mut no_files).unwrap_err();
    assert_eq!(err.location.as_ref().map(|l| l.line), Some(1), "{err}");
    // Truncated JSON, and not JSON at all.
    let full = serde_json::to_vec_pretty(&room_gltf()).unwrap();
    for cut in [0, 1, 10, full.len() / 2, full.len() - 1] {
        let err = parse_gltf(&full[..cut], "test.gltf", &mut no_files).unwrap_err();
        assert_eq!(err.kind, ErrorKind::Parse);
        assert!(err.location.as_ref().is_some_and(|l| l.file == "test.gltf"));
    }
    let err = parse_gltf(b"\x00\x01binary", "test.gltf", &mut no_files).unwrap_err();
    assert_eq!(err.kind, ErrorKind::Parse);
    // A byte-order mark is accepted.
    let mut with_bom = b"\xEF\xBB\xBF".to_vec();
    with_bom.extend(&full);
    parse_gltf(&with_bom, "test.gltf", &mut no_files).unwrap();
}

#[test]
fn helpers() {
    assert_eq!(decode_base64("aGVsbG8=").unwrap(), b"hello");
    assert_eq!(decode_base64("aGVsbG8").unwrap(), b"hello");
    assert_eq!(decode_base64("aGVs\nbG8h").unwrap(), b"hello!");
    assert!(decode_base64("aGVsbG8=x").is_err());
    assert!(decode_base64("a").is_err());
    for n in 0..20u8 {
        let data: Vec<u8> = (0..n).map(|i| i.wrapping_mul(37)).collect();
        assert_eq!(decode_base64(&b64(&data)).unwrap(), data);
    }
    assert_eq!(decode_data_uri("data:,a%20b").unwrap(), b"a b");
    let inside = GltfOptions::default();
    let outside = GltfOptions {
        allow_outside_paths: true,
        ..GltfOptions::default()
    };
    assert_eq!(relative_path("a/b%20c.bin", &inside).unwrap(), "a/b c.bin");
    assert_eq!(relative_path("a.bin?x#y", &inside).unwrap(), "a.bin");
    assert_eq!(relative_path("..a/b..", &inside).unwrap(), "..a/b..");
    assert_eq!(relative_path("a/%2E%2E/b.bin", &inside).unwrap(), "b.bin");
    // Only with the user's explicit permission may a path leave the folder.
    assert!(relative_path("../x.bin", &inside).is_err());
    assert_eq!(relative_path("../x.bin", &outside).unwrap(), "../x.bin");
    assert!(relative_path("https://x/y.bin", &outside).is_err());
    // From a file in a subfolder of the root, paths are resolved from that folder.
    let sub = GltfOptions {
        dir: "models".into(),
        ..GltfOptions::default()
    };
    assert_eq!(relative_path("../x.bin", &sub).unwrap(), "x.bin");
    assert_eq!(relative_path("t/x.png", &sub).unwrap(), "models/t/x.png");
    assert!(relative_path("../../x.bin", &sub).is_err());
    let mut names = Names::default();
    let got: Vec<String> = ["a", "a", "a.2", "a", "b"]
        .iter()
        .map(|n| names.unique(n))
        .collect();
    assert_eq!(got, ["a", "a.2", "a.2.2", "a.3", "b"]);
}

const TOKENS: &[&str] = &[
    "0",
    "1",
    "-1",
    "2",
    "3",
    "4",
    "5",
    "6",
    "7",
    "255",
    "65535",
    "4294967295",
    "4294967296",
    "18446744073709551615",
    "1e39",
    "-1e39",
    "1e400",
    "0.5",
    "null",
    "true",
    "\"",
    ",",
    ":",
    "[",
    "]",
    "{",
    "}",
    " ",
    "\n",
    "\\",
    "\\u0000",
    "\"uri\"",
    "\"POSITION\"",
    "\"mode\"",
    "\"children\"",
    "\"byteStride\"",
    "\"sparse\"",
    "..",
    "/",
    "%",
    "=",
    "A",
    "data:",
    "glTF",
    "JSON",
    "BIN\0",
    "\u{e9}",
];

fn mutate(rng: &mut radiosity::math::SplitMix64, base: &[u8]) -> Vec<u8> {
    let mut bytes = base.to_vec();
    for _ in 0..1 + rng.below(3) {
        let at = rng.below(bytes.len() + 1);
        match rng.below(7) {
            0 | 1 => {
                if let Some(b) = bytes.get_mut(at) {
                    *b = rng.next_u64() as u8;
                }
            }
            2 => bytes.truncate(at),
            3 | 4 => {
                let token = TOKENS[rng.below(TOKENS.len())].as_bytes();
                bytes.splice(at..at, token.iter().copied());
            }
            5 => {
                let end = (at + rng.below(16)).min(bytes.len());
                bytes.drain(at..end);
            }
            _ => {
                // Overwrite a little-endian u32 (sizes and offsets in a .glb).
                let value: u32 = match rng.below(4) {
                    0 => 0,
                    1 => u32::MAX,
                    2 => rng.below(256) as u32,
                    _ => rng.next_u64() as u32,
                };
                for (i, b) in value.to_le_bytes().into_iter().enumerate() {
                    if let Some(slot) = bytes.get_mut(at + i) {
                        *slot = b;
                    }
                }
            }
        }
    }
    bytes
}

/// A file exercising most features: transforms, a camera, a strip, a texture.
fn fuzz_base() -> (Bin, Value) {
    let (mut bin, mut doc) = room();
    let texture = png(2, 2, &[255, 0, 0, 0, 255, 0, 0, 0, 255, 128, 128, 128]);
    let view = bin.view(&texture);
    let strip = bin.vec3(&[
        [0.0, 1.0, 0.0],
        [1.0, 1.0, 0.0],
        [0.0, 1.5, 0.0],
        [1.0, 1.5, 0.0],
    ]);
    doc["images"] = json!([{"bufferView": view, "mimeType": "image/png"}]);
    doc["textures"] = json!([{"source": 0}]);
    doc["materials"][0]["pbrMetallicRoughness"]["baseColorTexture"] = json!({"index": 0});
    doc["meshes"]
        .as_array_mut()
        .unwrap()
        .push(json!({"name": "wall", "primitives": [
        {"attributes": {"POSITION": strip}, "mode": 5}]}));
    doc["nodes"][0]["children"] = json!([2, 3]);
    doc["nodes"].as_array_mut().unwrap().push(
        json!({"mesh": 2, "translation": [0, 0, -1], "rotation": [0, 0.1, 0, 0.995],
                     "scale": [1, -1, 1]}),
    );
    doc["nodes"]
        .as_array_mut()
        .unwrap()
        .push(json!({"camera": 0, "translation": [0.5, 1, 3]}));
    doc["cameras"] = json!([{"type": "perspective",
                             "perspective": {"yfov": 0.7, "aspectRatio": 1.333, "znear": 0.1}}]);
    (bin, doc)
}

fn check_outcome(result: Result<SceneDesc>, file: &str, max_line: u32) -> bool {
    match result {
        Ok(desc) => {
            for object in &desc.objects {
                assert!(!object.faces.is_empty());
                for face in &object.faces {
                    assert_eq!(face.vertices.len(), 3);
                    assert!(face
                        .vertices
                        .iter()
                        .all(|&v| (v as usize) < desc.positions.len()));
                    assert!((face.material as usize) < desc.materials.len());
                }
            }
            assert!(desc.positions.iter().all(|p| p.is_finite()));
            for c in &desc.cameras {
                assert!(c.fov_degrees > 0.0 && c.fov_degrees <= 180.0, "{c:?}");
                assert!(c.eye.is_finite() && c.target.is_finite() && c.up.is_finite());
            }
            for w in &desc.warnings {
                assert_eq!(w.location, Some(loc(file)), "{w}");
            }
            true
        }
        Err(err) => {
            assert_eq!(err.kind, ErrorKind::Parse, "{err}");
            let l = err.location.as_ref().expect("errors have locations");
            assert_eq!(l.file, file, "{err}");
            assert!(l.line <= max_line, "{err}");
            assert!(!err.message.is_empty());
            false
        }
    }
}

#[test]
fn mutated_input_never_panics() {
    let (bin, mut doc) = fuzz_base();
    let glb_base = bin.glb(&mut doc.clone());
    let mut glb_doc = doc.clone();
    bin.set_views(&mut glb_doc);
    glb_doc["buffers"] = json!([{"byteLength": bin.data.len()}]);
    let glb_json = serde_json::to_vec(&glb_doc).unwrap();
    bin.embed(&mut doc);
    let gltf_base = serde_json::to_vec_pretty(&doc).unwrap();
    // The bases load.
    let desc = parse_gltf(&glb_base, "fuzz.glb", &mut no_files).unwrap();
    assert_eq!(desc.objects.len(), 3);
    assert_eq!(desc.cameras.len(), 1);
    // floor (textured), lamp, and the default material of the wall.
    assert_eq!(desc.materials.len(), 3);
    assert!(warnings_with(&desc, "baseColorTexture").is_empty());
    parse_gltf(&gltf_base, "fuzz.gltf", &mut no_files).unwrap();

    // The .gltf with its buffer in an external file.
    let mut external_doc = glb_doc.clone();
    external_doc["buffers"][0]["uri"] = json!("fuzz.bin");
    let external_json = serde_json::to_vec_pretty(&external_doc).unwrap();

    let mut rng = radiosity::math::SplitMix64(0x61_7446);
    for file in ["fuzz.glb", "fuzz.gltf"] {
        let (mut oks, mut errs) = (0, 0);
        for _ in 0..2500 {
            let mut external = bin.data.clone();
            let bytes = match (file, rng.below(3)) {
                ("fuzz.gltf", 0) => mutate(&mut rng, &gltf_base),
                ("fuzz.gltf", 1) => mutate(&mut rng, &external_json),
                ("fuzz.gltf", _) => {
                    external = mutate(&mut rng, &bin.data);
                    external_json.clone()
                }
                (_, 0) => mutate(&mut rng, &glb_base),
                // Well-framed chunks with mutated contents.
                (_, 1) => glb(&mutate(&mut rng, &glb_json), Some(&bin.data)),
                _ => glb(&glb_json, Some(&mutate(&mut rng, &bin.data))),
            };
            let mut read = |name: &str| {
                if name == "fuzz.bin" {
                    Ok(external.clone())
                } else {
                    Err(format!("no such file: {name}"))
                }
            };
            let lines = bytes.split(|&b| b == b'\n').count() as u32;
            let max_line = if file.ends_with(".glb") { 0 } else { lines };
            let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                parse_gltf(&bytes, file, &mut read)
            }));
            let Ok(result) = result else {
                panic!(
                    "parse_gltf panicked on {file} {:?}",
                    String::from_utf8_lossy(&bytes)
                );
            };
            if check_outcome(result, file, max_line) {
                oks += 1;
            } else {
                errs += 1;
            }
        }
        // The mutations exercise both outcomes.
        assert!(oks > 200 && errs > 200, "{file}: ok {oks}, errors {errs}");
    }
}
