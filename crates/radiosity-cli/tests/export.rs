//! Integration tests of `radiosity export`: the built-in Cornell box as binary glTF and
//! PLY, read back byte by byte (the GLB container, its accessors and the PLY header), the
//! light's baked radiosity against its emission, a saved solution exported again, and bad
//! input failing cleanly; and the render command's other issue-6 outputs (`--tone-map`,
//! `.hdr`).

mod common;
use common::*;
use radiosity::scene::presets::CORNELL_LIGHT_RADIANCE;
use std::f64::consts::PI;

fn u32_at(b: &[u8], at: usize) -> u32 {
    u32::from_le_bytes(b[at..at + 4].try_into().unwrap())
}

fn f32_at(b: &[u8], at: usize) -> f32 {
    f32::from_le_bytes(b[at..at + 4].try_into().unwrap())
}

/// A GLB file taken apart: its JSON, and accessors read as float triples or u32 scalars.
struct Glb {
    json: serde_json::Value,
    bin: Vec<u8>,
}

impl Glb {
    fn parse(bytes: &[u8]) -> Glb {
        assert_eq!(&bytes[..4], b"glTF");
        assert_eq!(u32_at(bytes, 4), 2, "GLB version");
        assert_eq!(u32_at(bytes, 8) as usize, bytes.len(), "GLB length");
        let json_len = u32_at(bytes, 12) as usize;
        assert_eq!(&bytes[16..20], b"JSON");
        assert_eq!(json_len % 4, 0, "JSON chunk alignment");
        let at = 20 + json_len;
        let bin_len = u32_at(bytes, at) as usize;
        assert_eq!(&bytes[at + 4..at + 8], b"BIN\0");
        assert_eq!(at + 8 + bin_len, bytes.len());
        let json: serde_json::Value =
            serde_json::from_slice(&bytes[20..at]).expect("GLB JSON chunk");
        assert_eq!(json["asset"]["version"], "2.0");
        assert_eq!(json["buffers"][0]["byteLength"], bin_len);
        Glb {
            json,
            bin: bytes[at + 8..].to_vec(),
        }
    }

    fn primitive(&self) -> &serde_json::Value {
        &self.json["meshes"][0]["primitives"][0]
    }

    /// The accessor's bytes, its count and its JSON.
    fn accessor(&self, index: &serde_json::Value) -> (&[u8], usize, &serde_json::Value) {
        let acc = &self.json["accessors"][index.as_u64().unwrap() as usize];
        let view = &self.json["bufferViews"][acc["bufferView"].as_u64().unwrap() as usize];
        let off = view["byteOffset"].as_u64().unwrap_or(0) as usize
            + acc["byteOffset"].as_u64().unwrap_or(0) as usize;
        let len = view["byteLength"].as_u64().unwrap() as usize;
        let count = acc["count"].as_u64().unwrap() as usize;
        (&self.bin[off..off + len], count, acc)
    }

    fn vec3(&self, attribute: &str) -> Vec<[f32; 3]> {
        let (b, count, acc) = self.accessor(&self.primitive()["attributes"][attribute]);
        assert_eq!(acc["componentType"], 5126, "{attribute} is float");
        assert_eq!(acc["type"], "VEC3");
        assert_eq!(b.len(), 12 * count);
        (0..count)
            .map(|i| [0, 1, 2].map(|k| f32_at(b, 12 * i + 4 * k)))
            .collect()
    }

    fn indices(&self) -> Vec<u32> {
        let (b, count, acc) = self.accessor(&self.primitive()["indices"]);
        assert_eq!(acc["componentType"], 5125, "u32 indices");
        (0..count).map(|i| u32_at(b, 4 * i)).collect()
    }
}

/// Inside the light's rectangle in the ceiling plane (m), not on its rim.
fn inside_light(p: [f64; 3]) -> bool {
    (p[1] - 0.5488).abs() < 1e-6
        && p[0] > 0.213 + 1e-6
        && p[0] < 0.343 - 1e-6
        && p[2] > 0.227 + 1e-6
        && p[2] < 0.332 - 1e-6
}

#[test]
fn cornell_box_exports_as_glb_with_the_light_at_its_emission_plus_reflection() {
    let dir = TempDir::new("export-glb");
    ok(&dir, &["export", "--elements", "200", "-o", "box.glb"]).assert_stderr_has("wrote box.glb");
    let glb = Glb::parse(&dir.read("box.glb"));
    assert!(glb.json["extensionsUsed"]
        .as_array()
        .unwrap()
        .iter()
        .any(|e| e == "KHR_materials_unlit"));
    let pos = glb.vec3("POSITION");
    let colour = glb.vec3("COLOR_0");
    let rad = glb.vec3("_RADIOSITY");
    let idx = glb.indices();
    let n = pos.len();
    assert!(n > 200 && colour.len() == n && rad.len() == n);
    assert_eq!(idx.len() % 3, 0);
    assert!(idx.iter().all(|&i| (i as usize) < n));
    // POSITION's min and max: the box, 0..0.556 × 0..0.5488 × 0..0.5592 m.
    let (_, _, acc) = glb.accessor(&glb.primitive()["attributes"]["POSITION"]);
    for k in 0..3 {
        let lo = pos.iter().map(|p| p[k]).fold(f32::INFINITY, f32::min);
        let hi = pos.iter().map(|p| p[k]).fold(f32::NEG_INFINITY, f32::max);
        assert_eq!(acc["min"][k].as_f64().unwrap() as f32, lo);
        assert_eq!(acc["max"][k].as_f64().unwrap() as f32, hi);
        assert!(lo.abs() < 1e-6, "{lo}");
        assert!(hi > 0.54 && hi < 0.56, "{hi}");
    }
    // Radiosity is never negative; the colours are clamped radiance at 0 EV.
    for (c, b) in colour.iter().zip(&rad) {
        for k in 0..3 {
            assert!(b[k] >= 0.0);
            let want = (b[k] as f64 / PI).clamp(0.0, 1.0);
            assert!((c[k] as f64 - want).abs() < 1e-6, "{c:?} vs {b:?}");
        }
    }
    // The light's triangles (centroid inside its rectangle): every vertex has at least the
    // emitted exitance π L_e, plus what the light reflects (reflectance < 1 of an
    // irradiance well below its own exitance), and is white at 0 EV.
    let emitted = CORNELL_LIGHT_RADIANCE.0.map(|l| PI * l);
    let mut light_vertices = 0;
    for t in idx.chunks(3) {
        let c = [0, 1, 2].map(|k| t.iter().map(|&v| pos[v as usize][k] as f64).sum::<f64>() / 3.0);
        if !inside_light(c) {
            continue;
        }
        for &v in t {
            light_vertices += 1;
            let b = rad[v as usize];
            for k in 0..3 {
                assert!(
                    b[k] as f64 >= emitted[k] * (1.0 - 1e-6),
                    "{b:?} vs {emitted:?}"
                );
                assert!((b[k] as f64) < emitted[k] * 1.2, "{b:?} vs {emitted:?}");
                assert_eq!(colour[v as usize][k], 1.0);
            }
        }
    }
    assert!(light_vertices >= 6, "{light_vertices} light vertices");
    // Somewhere the reflected part is visible: the light's values are not all π L_e.
    assert!(rad.iter().any(|b| b[0] as f64 > emitted[0] * (1.0 + 1e-4)));
}

#[test]
fn a_saved_solution_exports_to_the_same_values_as_ply() {
    let dir = TempDir::new("export-ply");
    ok(&dir, &["solve", "--elements", "150", "--save", "a.sol"]);
    ok(&dir, &["export", "--elements", "150", "-o", "direct.glb"]);
    ok(
        &dir,
        &[
            "export",
            "--solution",
            "a.sol",
            "--exposure",
            "-2",
            "-o",
            "saved.ply",
        ],
    )
    .assert_stderr_has("wrote saved.ply");
    let glb = Glb::parse(&dir.read("direct.glb"));
    let (pos, rad, idx) = (glb.vec3("POSITION"), glb.vec3("_RADIOSITY"), glb.indices());
    let ply = dir.read("saved.ply");
    let end = b"end_header\n";
    let at = ply.windows(end.len()).position(|w| w == end).unwrap() + end.len();
    let header = std::str::from_utf8(&ply[..at]).unwrap();
    assert!(header.starts_with("ply\nformat binary_little_endian 1.0\n"));
    assert!(header.contains(&format!("element vertex {}\n", pos.len())));
    assert!(header.contains(&format!("element face {}\n", idx.len() / 3)));
    assert!(
        header.contains("W/m^2") && header.contains("EV = -2"),
        "{header}"
    );
    assert_eq!(ply.len(), at + 27 * pos.len() + 13 * idx.len() / 3);
    for (i, (p, b)) in pos.iter().zip(&rad).enumerate() {
        let o = at + 27 * i;
        assert_eq!([0, 4, 8].map(|k| f32_at(&ply, o + k)), *p);
        assert_eq!([15, 19, 23].map(|k| f32_at(&ply, o + k)), *b);
        // sRGB 8-bit of clamp(B/π × 2^−2).
        for k in 0..3 {
            let lin = (b[k] as f64 / PI * 0.25).clamp(0.0, 1.0);
            let srgb = if lin <= 0.0031308 {
                12.92 * lin
            } else {
                1.055 * lin.powf(1.0 / 2.4) - 0.055
            };
            let want = (srgb * 255.0 + 0.5).floor();
            assert!((ply[o + 12 + k] as f64 - want).abs() <= 1.0, "vertex {i}");
        }
    }
    let faces = at + 27 * pos.len();
    for (j, t) in idx.chunks(3).enumerate() {
        let o = faces + 13 * j;
        assert_eq!(ply[o], 3);
        assert_eq!([1, 5, 9].map(|k| u32_at(&ply, o + k)), t);
    }
}

#[test]
fn bad_export_arguments_fail_cleanly() {
    let dir = TempDir::new("export-bad");
    assert_fails_cleanly(
        &dir,
        &["export", "-o", "box.obj"],
        &[".obj", ".glb", ".ply"],
    );
    assert_fails_cleanly(&dir, &["export", "-o", "box.gltf"], &["use .glb"]);
    assert_fails_cleanly(&dir, &["export", "-o", "box"], &["no extension"]);
    assert_fails_cleanly(
        &dir,
        &["export", "-o", "missing/box.glb"],
        &["missing", "does not exist"],
    );
    assert_fails_cleanly(
        &dir,
        &["export", "--exposure", "nan", "-o", "b.glb"],
        &["--exposure"],
    );
    assert_fails_cleanly(&dir, &["export"], &["--output"]);
    assert_fails_cleanly(
        &dir,
        &["export", "--solution", "none.sol", "-o", "b.ply"],
        &["none.sol"],
    );
    dir.write("bad.sol", b"not a solution");
    assert_fails_cleanly(
        &dir,
        &["export", "--solution", "bad.sol", "-o", "b.ply"],
        &["bad.sol"],
    );
    assert_fails_cleanly(
        &dir,
        &[
            "export",
            "builtin:cornell",
            "--solution",
            "bad.sol",
            "-o",
            "b.ply",
        ],
        &["drop the scene argument"],
    );
    assert_fails_cleanly(&dir, &["export", "nope.obj", "-o", "b.glb"], &["nope.obj"]);
    let help = ok(&dir, &["export", "--help"]).stdout.clone();
    for needle in [".glb", ".ply", "W/m²", "EV", "--solution", "metres"] {
        assert!(
            help.contains(needle),
            "export --help lacks {needle}:\n{help}"
        );
    }
}

#[test]
fn render_tone_maps_and_hdr() {
    let dir = TempDir::new("render-tonemap");
    let small = [
        "--elements",
        "100",
        "--width",
        "24",
        "--height",
        "24",
        "--samples",
        "1",
    ];
    let run = |extra: &[&str]| {
        let mut a = vec!["render"];
        a.extend_from_slice(&small);
        a.extend_from_slice(extra);
        ok(&dir, &a)
    };
    run(&["-o", "clamp.png"]);
    run(&["--tone-map", "clamp", "-o", "clamp2.png"]);
    run(&["--tone-map", "reinhard", "-o", "reinhard.png"]);
    run(&["--tone-map", "filmic", "-o", "filmic.png"]).assert_stderr_has("tone map filmic");
    run(&["-o", "radiance.hdr"]).assert_stderr_has("Radiance HDR");
    // Clamp is the default; the curves give other pictures.
    assert_eq!(dir.read("clamp.png"), dir.read("clamp2.png"));
    assert_ne!(dir.read("clamp.png"), dir.read("reinhard.png"));
    assert_ne!(dir.read("clamp.png"), dir.read("filmic.png"));
    let hdr = dir.read("radiance.hdr");
    assert!(hdr.starts_with(b"#?RADIANCE\n"));
    let img = radiosity_io::image::read_hdr(&hdr).unwrap();
    assert_eq!((img.width, img.height), (24, 24));
    // The light is in view: some pixel has its radiance, about 18 W/(m² sr) in red.
    let brightest = img.pixels.iter().map(|p| p.0[0]).fold(0.0, f64::max);
    assert!(brightest > 15.0 && brightest < 22.0, "{brightest}");
    let mut bad = vec!["render"];
    bad.extend_from_slice(&small);
    bad.extend_from_slice(&["--tone-map", "aces", "-o", "x.png"]);
    assert_fails_cleanly(&dir, &bad, &["aces", "clamp", "reinhard", "filmic"]);
    let help = ok(&dir, &["render", "--help"]).stdout.clone();
    assert!(
        help.contains("--tone-map") && help.contains("Reinhard"),
        "{help}"
    );
}
