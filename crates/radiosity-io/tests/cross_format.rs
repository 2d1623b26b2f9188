//! Cross-format test: the Cornell box written as OBJ + MTL, glTF, Mitsuba XML and the TOML
//! scene file, all carrying the same triangles in metres with the same materials, must give
//! the same solution: the same face and element counts, and radiosity within 1e-5 relative
//! in the area-weighted L2 norm.
//!
//! Every file is generated here from `radiosity::scene::presets::cornell_box_desc()`
//! (millimetres): positions are converted to metres (× 0.001, as `Scene::build` does) and
//! every face is fan-triangulated (0-k-k+1; all Cornell faces are quads) so that every
//! format carries exactly the same triangles, in the same order (object by object, as in
//! the preset), with the same materials.
//!
//! What a format cannot say exactly, and what is done about it:
//!
//! * glTF stores positions as f32; the other formats get the exact metre coordinates
//!   (written as the shortest decimal that reads back as the same f64, so they carry
//!   bit-identical positions). The rounding moves glTF vertices by at most 3.3e-8 m
//!   (measured: 2.0e-8 m), which changes the radiosity by about 6e-8 relative, far inside
//!   the tolerance, so rounding the other formats' coordinates through f32 as well is not
//!   needed. [`F32_COORDINATES`] switches it on (then all four carry bit-identical
//!   coordinates and every element matches the OBJ's to 1e-9 m); without it, glTF
//!   elements are matched to the OBJ's within 1e-9 m plus the largest vertex offset.
//! * glTF colours are f32 too: `baseColorFactor`, `emissiveFactor` and `emissiveStrength`.
//!   Reflectances and radiance therefore differ from the exact decimal values of the other
//!   formats by about 1e-7 relative; this is part of what the 1e-5 tolerance covers.
//! * glTF's `emissiveFactor` must lie in [0, 1]: the light's radiance L is written as
//!   `emissiveFactor = L / max(L)` with `KHR_materials_emissive_strength.emissiveStrength =
//!   max(L)`, which the loader multiplies back into L (in f64, from the two f32 values).
//! * glTF's `metallicFactor` defaults to 1; it is set to 0 so the materials are plain
//!   diffuse (the loader ignores it but warns).
//! * Mitsuba gives each shape one bsdf: every object is one `obj` shape (its OBJ text
//!   generated here, read through the callback) with a `diffuse` bsdf referenced by id, and
//!   the light shape has an `area` emitter whose `radiance` is L.
//! * The TOML scene file has one `[[mesh]]` per object; its OBJ files use an MTL library of
//!   placeholder materials (0.5 grey, no emission) and the file's `[[material]]` entries set
//!   every reflectance and the light's `emission`, so the values come from the TOML file.

use radiosity::formfactor::Method;
use radiosity::geometry::MeshSettings;
use radiosity::pipeline::{self, Config, Outcome, Silent};
use radiosity::scene::presets::{cornell_box_desc, CORNELL_LIGHT_RADIANCE};
use radiosity::scene::{Scene, SceneDesc};
use radiosity::solve::StopCriteria;
use radiosity::{Rgb, Vec3};
use radiosity_io::gltf::parse_gltf;
use radiosity_io::mitsuba::{parse_mitsuba, MitsubaOptions};
use radiosity_io::obj::parse_obj;
use radiosity_io::scene_file::parse_scene_file;
use serde_json::json;
use std::collections::HashMap;
use std::fmt::Write as _;
use std::time::{Duration, Instant};

/// Round every coordinate through f32 in all four formats (glTF cannot do otherwise), so
/// that the four descriptions carry bit-identical positions. Off: only glTF is rounded,
/// which is what a real f32 glTF export of the same scene does.
const F32_COORDINATES: bool = false;

/// Radiosity must agree to this, relative, in the area-weighted L2 norm.
const RADIOSITY_TOLERANCE: f64 = 1e-5;

/// Elements of different formats are the same element when their centroids are this close
/// (plus the largest offset between the two descriptions' vertices, 0 but for f32 glTF).
const CENTROID_TOLERANCE_M: f64 = 1e-9;

// ---------------------------------------------------------------------------------------
// The model every file is written from.

struct Material {
    name: String,
    reflectance: Rgb,
    emission: Rgb,
}

struct Object {
    name: String,
    /// Index into `Model::materials`; every face of a Cornell object has the same one.
    material: usize,
    /// The object's own vertices, metres, in first-use order.
    positions: Vec<Vec3>,
    /// Triangles, indices into `positions`, counter-clockwise from the front.
    triangles: Vec<[u32; 3]>,
}

struct Model {
    materials: Vec<Material>,
    objects: Vec<Object>,
}

impl Model {
    /// The Cornell box preset in metres, fan-triangulated.
    fn cornell() -> Model {
        let d = cornell_box_desc();
        let scale = d.metres_per_unit;
        assert_eq!(scale, 1.0, "the preset is in metres");
        let materials = d
            .materials
            .iter()
            .map(|m| {
                assert!(!m.two_sided, "every format here writes one-sided materials");
                Material {
                    name: m.name.clone(),
                    reflectance: m.reflectance,
                    emission: m.emission,
                }
            })
            .collect();
        let metres = |p: Vec3| {
            // Exactly what `Scene::build` computes from the preset.
            let q = p * scale;
            if F32_COORDINATES {
                Vec3::new(q.x as f32 as f64, q.y as f32 as f64, q.z as f32 as f64)
            } else {
                q
            }
        };
        let mut objects = Vec::new();
        for o in &d.objects {
            let material = o.faces[0].material as usize;
            let mut local: HashMap<u32, u32> = HashMap::new();
            let mut positions = Vec::new();
            let mut triangles = Vec::new();
            for f in &o.faces {
                assert_eq!(f.material as usize, material, "one material per object");
                let ids: Vec<u32> = f
                    .vertices
                    .iter()
                    .map(|&v| {
                        *local.entry(v).or_insert_with(|| {
                            positions.push(metres(d.positions[v as usize]));
                            positions.len() as u32 - 1
                        })
                    })
                    .collect();
                for k in 1..ids.len() - 1 {
                    triangles.push([ids[0], ids[k], ids[k + 1]]);
                }
            }
            objects.push(Object {
                name: o.name.clone(),
                material,
                positions,
                triangles,
            });
        }
        Model { materials, objects }
    }

    fn triangle_count(&self) -> usize {
        self.objects.iter().map(|o| o.triangles.len()).sum()
    }

    fn light_area(&self) -> f64 {
        let mut area = 0.0;
        for o in &self.objects {
            if self.materials[o.material].emission.is_zero() {
                continue;
            }
            for t in &o.triangles {
                let [a, b, c] = t.map(|i| o.positions[i as usize]);
                area += 0.5 * (b - a).cross(c - a).length();
            }
        }
        area
    }
}

/// A number as the shortest decimal that reads back as the same f64 (always with a `.` or
/// an exponent, so TOML reads it as a float).
fn num(x: f64) -> String {
    format!("{x:?}")
}

fn rgb_words(c: Rgb) -> String {
    format!("{} {} {}", num(c.0[0]), num(c.0[1]), num(c.0[2]))
}

/// OBJ text for some objects: `v` lines per object, then its faces (1-based, global).
/// `usemtl` and `mtllib` lines only when `mtllib` is given.
fn obj_text(model: &Model, objects: &[&Object], mtllib: Option<&str>) -> String {
    let mut s = String::from("# Cornell box, metres, generated by tests/cross_format.rs\n");
    if let Some(lib) = mtllib {
        writeln!(s, "mtllib {lib}").unwrap();
    }
    let mut base = 1;
    for o in objects {
        writeln!(s, "o {}", o.name).unwrap();
        if mtllib.is_some() {
            writeln!(s, "usemtl {}", model.materials[o.material].name).unwrap();
        }
        for p in &o.positions {
            writeln!(s, "v {} {} {}", num(p.x), num(p.y), num(p.z)).unwrap();
        }
        for t in &o.triangles {
            writeln!(s, "f {} {} {}", t[0] + base, t[1] + base, t[2] + base).unwrap();
        }
        base += o.positions.len() as u32;
    }
    s
}

// ---------------------------------------------------------------------------------------
// 1. OBJ + MTL.

fn write_mtl(model: &Model) -> String {
    let mut s = String::new();
    for m in &model.materials {
        writeln!(s, "newmtl {}", m.name).unwrap();
        writeln!(s, "Kd {}", rgb_words(m.reflectance)).unwrap();
        if !m.emission.is_zero() {
            writeln!(s, "Ke {}", rgb_words(m.emission)).unwrap();
        }
    }
    s
}

fn load_obj(model: &Model) -> SceneDesc {
    let all: Vec<&Object> = model.objects.iter().collect();
    let obj = obj_text(model, &all, Some("cornell.mtl"));
    let mtl = write_mtl(model);
    parse_obj(obj.as_bytes(), "cornell.obj", 1.0, &mut |name| {
        assert_eq!(name, "cornell.mtl");
        Ok(mtl.as_bytes().to_vec())
    })
    .expect("the OBJ parses")
}

// ---------------------------------------------------------------------------------------
// 2. glTF, one buffer as a base64 data: URI.

fn base64(bytes: &[u8]) -> String {
    const ALPHABET: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut out = String::with_capacity(bytes.len().div_ceil(3) * 4);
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

fn write_gltf(model: &Model) -> String {
    let mut data: Vec<u8> = Vec::new();
    let mut views = Vec::new();
    let mut accessors = Vec::new();
    let mut meshes = Vec::new();
    let mut nodes = Vec::new();
    for (i, o) in model.objects.iter().enumerate() {
        // Positions: f32 VEC3, with the min/max the specification requires.
        let offset = data.len();
        let mut lo = [f32::INFINITY; 3];
        let mut hi = [f32::NEG_INFINITY; 3];
        for p in &o.positions {
            for (k, v) in p.to_array().into_iter().enumerate() {
                let v = v as f32;
                lo[k] = lo[k].min(v);
                hi[k] = hi[k].max(v);
                data.extend(v.to_le_bytes());
            }
        }
        views.push(json!({"buffer": 0, "byteOffset": offset,
                          "byteLength": data.len() - offset, "target": 34962}));
        accessors.push(json!({"bufferView": views.len() - 1, "componentType": 5126,
                              "count": o.positions.len(), "type": "VEC3",
                              "min": lo, "max": hi}));
        let position = accessors.len() - 1;
        // Indices: u32 SCALAR.
        let offset = data.len();
        for t in &o.triangles {
            for v in t {
                data.extend(v.to_le_bytes());
            }
        }
        views.push(json!({"buffer": 0, "byteOffset": offset,
                          "byteLength": data.len() - offset, "target": 34963}));
        accessors.push(json!({"bufferView": views.len() - 1, "componentType": 5125,
                              "count": 3 * o.triangles.len(), "type": "SCALAR"}));
        let indices = accessors.len() - 1;
        meshes.push(json!({"name": o.name, "primitives": [
            {"attributes": {"POSITION": position}, "indices": indices, "material": o.material}
        ]}));
        nodes.push(json!({"name": o.name, "mesh": i}));
    }
    let materials: Vec<_> = model
        .materials
        .iter()
        .map(|m| {
            let [r, g, b] = m.reflectance.0;
            let mut v = json!({
                "name": m.name,
                "pbrMetallicRoughness": {"baseColorFactor": [r, g, b, 1.0],
                                         "metallicFactor": 0.0}
            });
            if !m.emission.is_zero() {
                // The factor is clamped to [0, 1] by glTF: carry the scale in the strength.
                let strength = m.emission.max_channel();
                v["emissiveFactor"] = json!(m.emission.map(|c| c / strength).0);
                v["extensions"] =
                    json!({"KHR_materials_emissive_strength": {"emissiveStrength": strength}});
            }
            v
        })
        .collect();
    let doc = json!({
        "asset": {"version": "2.0", "generator": "radiosity-io tests/cross_format.rs"},
        "extensionsUsed": ["KHR_materials_emissive_strength"],
        "scene": 0,
        "scenes": [{"nodes": (0..nodes.len()).collect::<Vec<_>>()}],
        "nodes": nodes,
        "meshes": meshes,
        "materials": materials,
        "accessors": accessors,
        "bufferViews": views,
        "buffers": [{"byteLength": data.len(),
                     "uri": format!("data:application/octet-stream;base64,{}", base64(&data))}],
    });
    serde_json::to_string_pretty(&doc).unwrap()
}

fn load_gltf(model: &Model) -> SceneDesc {
    let text = write_gltf(model);
    parse_gltf(text.as_bytes(), "cornell.gltf", &mut |uri| {
        panic!("the glTF file is self-contained, yet {uri:?} was read")
    })
    .expect("the glTF parses")
}

// ---------------------------------------------------------------------------------------
// 3. Mitsuba XML, one `obj` shape per object.

fn mitsuba_files(model: &Model) -> (String, HashMap<String, String>) {
    let mut xml = String::from("<scene version=\"3.0.0\">\n");
    let mut files = HashMap::new();
    for (i, m) in model.materials.iter().enumerate() {
        let [r, g, b] = m.reflectance.0;
        writeln!(
            xml,
            "  <bsdf type=\"diffuse\" id=\"bsdf{i}\">\n    <rgb name=\"reflectance\" \
             value=\"{}, {}, {}\"/>\n  </bsdf>",
            num(r),
            num(g),
            num(b)
        )
        .unwrap();
    }
    for o in &model.objects {
        let path = format!("meshes/{}.obj", o.name);
        files.insert(path.clone(), obj_text(model, &[o], None));
        writeln!(xml, "  <shape type=\"obj\" id=\"{}\">", o.name).unwrap();
        writeln!(xml, "    <string name=\"filename\" value=\"{path}\"/>").unwrap();
        writeln!(xml, "    <ref id=\"bsdf{}\"/>", o.material).unwrap();
        let e = model.materials[o.material].emission;
        if !e.is_zero() {
            writeln!(
                xml,
                "    <emitter type=\"area\">\n      <rgb name=\"radiance\" value=\"{}, {}, \
                 {}\"/>\n    </emitter>",
                num(e.0[0]),
                num(e.0[1]),
                num(e.0[2])
            )
            .unwrap();
        }
        xml.push_str("  </shape>\n");
    }
    xml.push_str("</scene>\n");
    (xml, files)
}

fn load_mitsuba(model: &Model) -> SceneDesc {
    let (xml, files) = mitsuba_files(model);
    parse_mitsuba(
        xml.as_bytes(),
        "cornell.xml",
        &MitsubaOptions::default(),
        &mut |path| {
            files
                .get(path)
                .map(|t| t.as_bytes().to_vec())
                .ok_or_else(|| format!("no such file: {path}"))
        },
    )
    .expect("the Mitsuba scene parses")
}

// ---------------------------------------------------------------------------------------
// 4. TOML scene file, one [[mesh]] per object, materials set by [[material]] overrides.

fn toml_files(model: &Model) -> (String, HashMap<String, String>) {
    let mut toml = String::from("# Cornell box, metres, generated by tests/cross_format.rs\n");
    let mut files = HashMap::new();
    for o in &model.objects {
        let path = format!("meshes/{}.obj", o.name);
        files.insert(path.clone(), obj_text(model, &[o], Some("placeholder.mtl")));
        writeln!(toml, "\n[[mesh]]\nfile = \"{path}\"").unwrap();
    }
    let arr = |c: Rgb| format!("[{}, {}, {}]", num(c.0[0]), num(c.0[1]), num(c.0[2]));
    for m in &model.materials {
        writeln!(
            toml,
            "\n[[material]]\nname = \"{}\"\nreflectance = {}",
            m.name,
            arr(m.reflectance)
        )
        .unwrap();
        if !m.emission.is_zero() {
            writeln!(toml, "emission = {}", arr(m.emission)).unwrap();
        }
    }
    (toml, files)
}

fn placeholder_mtl(model: &Model) -> String {
    let mut s = String::new();
    for m in &model.materials {
        writeln!(s, "newmtl {}\nKd 0.5 0.5 0.5", m.name).unwrap();
    }
    s
}

fn load_toml(model: &Model) -> SceneDesc {
    let (toml, files) = toml_files(model);
    let mtl = placeholder_mtl(model);
    let file = parse_scene_file(
        toml.as_bytes(),
        "cornell.toml",
        false,
        &radiosity::photometry::Convention::RADIANCE,
        &mut |path, scale| {
            assert_eq!(scale, 1.0, "the meshes are in metres");
            let text = files
                .get(path)
                .unwrap_or_else(|| panic!("no such mesh {path:?}"));
            parse_obj(text.as_bytes(), path, scale, &mut |name| {
                assert_eq!(name, "placeholder.mtl");
                Ok(mtl.as_bytes().to_vec())
            })
        },
    )
    .expect("the scene file parses");
    file.desc
}

// ---------------------------------------------------------------------------------------
// Comparison.

/// A description's triangles in order, in metres: (object name, corners, reflectance,
/// emission).
fn triangles(d: &SceneDesc) -> Vec<(String, [Vec3; 3], Rgb, Rgb)> {
    let mut out = Vec::new();
    for o in &d.objects {
        for f in &o.faces {
            assert_eq!(
                f.vertices.len(),
                3,
                "{}: only triangles were written",
                o.name
            );
            let p = |k: usize| d.positions[f.vertices[k] as usize] * d.metres_per_unit;
            let m = &d.materials[f.material as usize];
            out.push((
                o.name.clone(),
                [p(0), p(1), p(2)],
                m.reflectance,
                m.emission,
            ));
        }
    }
    out
}

fn rgb_rel_diff(a: Rgb, b: Rgb) -> f64 {
    (0..3)
        .map(|c| (a.0[c] - b.0[c]).abs() / b.0[c].abs().max(1e-300))
        .filter(|x| x.is_finite())
        .fold(0.0, f64::max)
}

struct Solved {
    format: &'static str,
    scene: Scene,
    outcome: Outcome,
    time: Duration,
}

fn solve(format: &'static str, desc: &SceneDesc) -> Solved {
    let start = Instant::now();
    let scene = Scene::build(desc).unwrap_or_else(|e| panic!("{format}: the scene builds: {e}"));
    let config = Config {
        mesh: MeshSettings::TargetElements(400),
        form_factors: Method::RayCast {
            samples: 4,
            seed: 1,
            near_field: 0.0,
        },
        stop: StopCriteria {
            tolerance: 1e-8,
            max_iterations: None,
        },
        ..Config::default()
    };
    let outcome = pipeline::solve(&scene, &config, &Silent)
        .unwrap_or_else(|e| panic!("{format}: the solve succeeds: {e}"));
    Solved {
        format,
        scene,
        outcome,
        time: start.elapsed(),
    }
}

/// Relative difference of `b`'s radiosity from `a`'s, area-weighted L2 over all elements
/// and channels; element `i` of `a` is element `map[i]` of `b`.
fn relative_l2(a: &Outcome, b: &Outcome, map: &[usize]) -> f64 {
    let (mut num, mut den) = (0.0, 0.0);
    for (i, &j) in map.iter().enumerate() {
        let area = a.system.area[i];
        let (x, y) = (a.solution.radiosity[i], b.solution.radiosity[j]);
        for c in 0..3 {
            num += area * (y.0[c] - x.0[c]).powi(2);
            den += area * x.0[c].powi(2);
        }
    }
    (num / den).sqrt()
}

/// Element `i` of `a` ↔ element `map[i]` of `b`, by centroid (and normal), one to one.
fn match_elements(a: &Outcome, b: &Outcome, tolerance: f64, what: &str) -> (Vec<usize>, bool) {
    let (ma, mb) = (&a.mesh, &b.mesh);
    assert_eq!(ma.len(), mb.len(), "{what}: element counts");
    let same_element = |i: usize, j: usize| {
        ma.element_centroid[i].distance(mb.element_centroid[j]) <= tolerance
            && ma.element_normal[i].dot(mb.element_normal[j]) > 0.999
    };
    if (0..ma.len()).all(|i| same_element(i, i)) {
        return ((0..ma.len()).collect(), true);
    }
    // Not in the same order: find each element's twin (elements are small in number).
    let mut taken = vec![false; mb.len()];
    let mut map = Vec::with_capacity(ma.len());
    for i in 0..ma.len() {
        let found: Vec<usize> = (0..mb.len()).filter(|&j| same_element(i, j)).collect();
        assert_eq!(
            found.len(),
            1,
            "{what}: element {i} (centroid {}) matches {} elements",
            ma.element_centroid[i],
            found.len()
        );
        assert!(
            !taken[found[0]],
            "{what}: element {} matched twice",
            found[0]
        );
        taken[found[0]] = true;
        map.push(found[0]);
    }
    (map, false)
}

#[test]
fn cornell_box_in_four_formats_gives_the_same_solution() {
    let model = Model::cornell();
    let tri_count = model.triangle_count();
    assert_eq!(
        tri_count,
        2 * 23,
        "23 quads of the preset, two triangles each"
    );

    let descs: Vec<(&'static str, SceneDesc)> = vec![
        ("obj", load_obj(&model)),
        ("gltf", load_gltf(&model)),
        ("mitsuba", load_mitsuba(&model)),
        ("toml", load_toml(&model)),
    ];

    // The loaders must have produced the same triangles, in order, with the same materials.
    let reference = triangles(&descs[0].1);
    assert_eq!(reference.len(), tri_count);
    // Per format: the largest distance of a vertex from the OBJ's, m.
    let mut vertex_offset = Vec::new();
    for (format, d) in &descs {
        let tris = triangles(d);
        assert_eq!(tris.len(), tri_count, "{format}: triangle count");
        let (mut max_pos, mut max_refl, mut max_emit) = (0.0f64, 0.0f64, 0.0f64);
        for (k, (t, r)) in tris.iter().zip(&reference).enumerate() {
            assert_eq!(t.0, r.0, "{format}: object of triangle {k}");
            for c in 0..3 {
                max_pos = max_pos.max(t.1[c].distance(r.1[c]));
            }
            max_refl = max_refl.max(rgb_rel_diff(t.2, r.2));
            max_emit = max_emit.max(rgb_rel_diff(t.3, r.3));
            assert_eq!(
                t.3.is_zero(),
                r.3.is_zero(),
                "{format}: emitters of triangle {k}"
            );
        }
        eprintln!(
            "{format:>8}: {} triangles; max vertex offset from OBJ {max_pos:.3e} m, max \
             relative reflectance difference {max_refl:.3e}, emission {max_emit:.3e}; {} \
             warnings",
            tris.len(),
            d.warnings.len()
        );
        for w in &d.warnings {
            eprintln!("          warning: {w}");
        }
        // The text formats read the written f64 back exactly; f32 glTF rounds by at most
        // 0.5592 m × 2^-24 per coordinate.
        let pos_tol = if *format == "gltf" && !F32_COORDINATES {
            1e-7
        } else {
            0.0
        };
        assert!(
            max_pos <= pos_tol,
            "{format}: vertices moved by {max_pos} m"
        );
        // glTF colours are f32: 2^-24 per value, about twice that for factor × strength.
        assert!(
            max_refl <= 1e-7,
            "{format}: reflectance differs by {max_refl}"
        );
        assert!(max_emit <= 2e-7, "{format}: emission differs by {max_emit}");
        vertex_offset.push(max_pos);
    }

    let solved: Vec<Solved> = descs.iter().map(|(f, d)| solve(f, d)).collect();
    let light_area = model.light_area();
    let expected_power = CORNELL_LIGHT_RADIANCE * (std::f64::consts::PI * light_area);
    let base = &solved[0];
    for (s, offset) in solved.iter().zip(&vertex_offset) {
        let o = &s.outcome;
        let faces = s.scene.geometry().faces.len();
        assert_eq!(
            faces,
            base.scene.geometry().faces.len(),
            "{}: face count",
            s.format
        );
        // Every triangle is a face, some split at contacts (the blocks on the floor).
        assert!(
            faces > tri_count,
            "{}: {faces} faces from {tri_count} triangles",
            s.format
        );
        assert_eq!(
            o.mesh.len(),
            base.outcome.mesh.len(),
            "{}: element count",
            s.format
        );
        // Points where the floor is split along the blocks' outlines move by the vertices'
        // offset over the sine of the angle between cut and edge: a few times the offset.
        let (map, in_order) = match_elements(
            &base.outcome,
            o,
            CENTROID_TOLERANCE_M + 20.0 * offset,
            s.format,
        );
        let diff = relative_l2(&base.outcome, o, &map);
        let max_abs = map
            .iter()
            .enumerate()
            .flat_map(|(i, &j)| {
                let (x, y) = (base.outcome.solution.radiosity[i], o.solution.radiosity[j]);
                (0..3).map(move |c| (x.0[c] - y.0[c]).abs())
            })
            .fold(0.0, f64::max);
        let power = s.scene.emitted_power();
        let power_err = rgb_rel_diff(power, expected_power);
        let emitted_err = rgb_rel_diff(o.energy.emitted, expected_power);
        eprintln!(
            "{:>8}: {faces} faces, {} elements ({}), {} steps, solved in {:.3} s; radiosity vs \
             OBJ: {diff:.3e} relative (area-weighted L2), max |Δb| {max_abs:.3e} W/m²; \
             emitted power ({:.6}, {:.6}, {:.6}) W, {power_err:.2e} relative to π L A \
             (energy balance: {emitted_err:.2e}, error {:.2e})",
            s.format,
            o.mesh.len(),
            if in_order {
                "same order"
            } else {
                "matched by centroid"
            },
            o.history.len(),
            s.time.as_secs_f64(),
            power.0[0],
            power.0[1],
            power.0[2],
            o.energy.check_error,
        );
        assert!(
            diff <= RADIOSITY_TOLERANCE,
            "{}: radiosity differs from the OBJ solution by {diff:.3e} (area-weighted L2)",
            s.format
        );
        assert!(
            power_err <= 1e-6 && emitted_err <= 1e-6,
            "{}: emitted power {power:?} (system {:?}), expected π L A = {expected_power:?}",
            s.format,
            o.energy.emitted
        );
    }
}
