//! Baked meshes ([`radiosity::render::bake::BakedMesh`]) as files for other tools: binary
//! PLY and binary glTF 2.0 (`.glb`).
//!
//! Both hold, per vertex, the position in metres, a display colour, and the radiosity in
//! W/m² unscaled; the triangles wind counter-clockwise seen from the front of their
//! surface. Coordinates are the scene's own, unchanged: glTF specifies metres and +Y up,
//! and the scenes read here are in metres with whatever up axis their file used (the
//! built-in Cornell box and most OBJ and glTF scenes are +Y up already; a +Z-up scene will
//! lie on its side in a glTF viewer). [`encode`] produces the whole file in memory, so a
//! caller can write it only once everything has succeeded.

use radiosity::render::bake::BakedMesh;
use radiosity::{Error, ErrorKind, Result};
use std::path::Path;

/// The mesh export formats.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum MeshFormat {
    /// Binary glTF 2.0: see [`write_glb`].
    Glb,
    /// Binary little-endian PLY: see [`write_ply`].
    Ply,
}

impl MeshFormat {
    /// The format for a file name, by its extension (case-insensitive `.glb` or `.ply`).
    ///
    /// Errors ([`ErrorKind::InvalidConfig`]): no extension, or any other extension; the
    /// message names it and the supported ones.
    pub fn from_path(path: &Path) -> Result<MeshFormat> {
        let supported = "supported mesh formats are .glb (binary glTF) and .ply";
        let Some(ext) = path.extension() else {
            return Err(Error::new(
                ErrorKind::InvalidConfig,
                format!("mesh file {} has no extension; {supported}", path.display()),
            ));
        };
        let ext = ext.to_string_lossy();
        if ext.eq_ignore_ascii_case("glb") {
            Ok(MeshFormat::Glb)
        } else if ext.eq_ignore_ascii_case("ply") {
            Ok(MeshFormat::Ply)
        } else {
            let hint = if ext.eq_ignore_ascii_case("gltf") {
                " (JSON .gltf is not written: use .glb, the same content in one file)"
            } else {
                ""
            };
            Err(Error::new(
                ErrorKind::InvalidConfig,
                format!(
                    "unsupported mesh extension .{ext} (of {}); {supported}{hint}",
                    path.display()
                ),
            ))
        }
    }

    /// The usual file extension, without the dot (`"glb"`, `"ply"`).
    pub fn extension(self) -> &'static str {
        match self {
            MeshFormat::Glb => "glb",
            MeshFormat::Ply => "ply",
        }
    }
}

/// Encode `mesh` as a complete file in memory.
///
/// Errors: as [`write_glb`] and [`write_ply`].
pub fn encode(mesh: &BakedMesh, format: MeshFormat) -> Result<Vec<u8>> {
    match format {
        MeshFormat::Glb => write_glb(mesh),
        MeshFormat::Ply => write_ply(mesh),
    }
}

/// Checks shared by both writers: matching array lengths, at least one triangle, indices
/// in range, and every value representable as a finite `f32`.
fn check(mesh: &BakedMesh) -> Result<()> {
    let n = mesh.positions.len();
    if mesh.radiosity.len() != n || mesh.colour.len() != n {
        return Err(Error::new(
            ErrorKind::Mismatch,
            format!(
                "{n} vertex positions but {} radiosity values and {} colours",
                mesh.radiosity.len(),
                mesh.colour.len()
            ),
        ));
    }
    if mesh.triangles.is_empty() {
        return Err(Error::new(
            ErrorKind::InvalidConfig,
            "the mesh has no triangles to export",
        ));
    }
    if let Some(t) = mesh
        .triangles
        .iter()
        .find(|t| t.iter().any(|&v| v as usize >= n))
    {
        return Err(Error::new(
            ErrorKind::Mismatch,
            format!("triangle {t:?} refers to a vertex beyond the {n} vertices"),
        ));
    }
    let fits = |x: f64| x.is_finite() && x.abs() <= f32::MAX as f64;
    if let Some(i) = (0..n).find(|&i| {
        !(mesh.positions[i].to_array().into_iter().all(fits)
            && mesh.radiosity[i].0.into_iter().all(fits)
            && mesh.colour[i]
                .0
                .into_iter()
                .all(|c| (0.0..=1.0).contains(&c)))
    }) {
        return Err(Error::new(
            ErrorKind::InvalidConfig,
            format!(
                "vertex {i} cannot be exported: position {:?} m, radiosity {:?} W/m², colour \
                 {:?} (32-bit floats, colours in [0, 1])",
                mesh.positions[i].to_array(),
                mesh.radiosity[i].0,
                mesh.colour[i].0
            ),
        ));
    }
    Ok(())
}

/// Append `v` as three little-endian 32-bit floats (both writers' vertex data).
pub(crate) fn push_f32s(out: &mut Vec<u8>, v: [f64; 3]) {
    for x in v {
        out.extend_from_slice(&(x as f32).to_le_bytes());
    }
}

/// Write a binary little-endian PLY (`format binary_little_endian 1.0`): element `vertex`
/// with `float x y z` (m), `uchar red green blue` (the display colour sRGB-encoded to
/// 8 bits) and `float radiosity_r radiosity_g radiosity_b` (W/m², unscaled); element
/// `face` with `list uchar uint vertex_indices` (triangles, counter-clockwise from the
/// front). `comment` lines state the units and the colours' exposure.
///
/// Errors: arrays of different lengths or indices out of range ([`ErrorKind::Mismatch`]);
/// no triangles, or a value that is not a finite `f32` or a colour outside [0, 1]
/// ([`ErrorKind::InvalidConfig`]).
pub fn write_ply(mesh: &BakedMesh) -> Result<Vec<u8>> {
    check(mesh)?;
    Ok(crate::ply::write_baked(mesh))
}

/// Write a binary glTF 2.0 file (`.glb`; Khronos glTF 2.0 specification, "GLB File
/// Format"): one scene, one node, one mesh of one triangle primitive with
///
/// * `POSITION`: float VEC3, m, with the accessor `min` and `max` the specification
///   requires (those of the stored 32-bit values);
/// * `COLOR_0`: float VEC3, the display colour, linear RGB in [0, 1] at the mesh's
///   exposure (glTF vertex colours are linear);
/// * `_RADIOSITY`: float VEC3, the radiosity in W/m², unscaled (an application-specific
///   attribute, which viewers ignore);
/// * `indices`: unsigned int (32-bit);
///
/// and a material with `KHR_materials_unlit` (listed in `extensionsUsed`), so that viewers
/// show the baked colours as they are rather than lighting them again; its metallic-
/// roughness fallback is white, non-metallic and rough. `asset.extras` records the units
/// and the exposure. Chunks are 4-byte aligned (the JSON padded with spaces).
///
/// Errors: as [`write_ply`], and a file of 4 GiB or more ([`ErrorKind::InvalidConfig`]).
pub fn write_glb(mesh: &BakedMesh) -> Result<Vec<u8>> {
    check(mesh)?;
    crate::gltf::write::write_baked(mesh)
}

#[cfg(test)]
mod tests {
    use super::*;
    use radiosity::geometry::{Mesh, MeshSettings};
    use radiosity::math::Vec3;
    use radiosity::math::PI;
    use radiosity::render::bake::bake;
    use radiosity::render::tonemap::srgb8;
    use radiosity::Rgb;

    /// The Cornell box at about 200 elements with a made-up radiosity field (W/m²) that
    /// spans several orders of magnitude, baked at `ev`.
    fn cornell(ev: f64) -> BakedMesh {
        let scene = radiosity::scene::cornell_box();
        let mesh = Mesh::build(scene.geometry(), MeshSettings::TargetElements(200)).unwrap();
        let b: Vec<Rgb> = (0..mesh.len())
            .map(|e| {
                let c = mesh.element_centroid[e];
                Rgb::new(c.x * 10.0, 0.01 + c.y, 50.0 * (e % 5) as f64)
            })
            .collect();
        bake(scene.geometry(), &mesh, &b, ev).unwrap()
    }

    fn f32s(v: [f64; 3]) -> [f32; 3] {
        v.map(|x| x as f32)
    }

    fn u32_at(b: &[u8], at: usize) -> u32 {
        u32::from_le_bytes(b[at..at + 4].try_into().unwrap())
    }

    #[test]
    fn glb_reads_back_with_the_gltf_crate() {
        let baked = cornell(-1.0);
        let bytes = encode(&baked, MeshFormat::Glb).unwrap();
        // GLB container: header, JSON chunk, BIN chunk, lengths and 4-byte alignment.
        assert_eq!(&bytes[..4], b"glTF");
        assert_eq!(u32_at(&bytes, 4), 2);
        assert_eq!(u32_at(&bytes, 8) as usize, bytes.len());
        let json_len = u32_at(&bytes, 12) as usize;
        assert_eq!(&bytes[16..20], b"JSON");
        assert_eq!(json_len % 4, 0);
        let bin_at = 20 + json_len;
        let bin_len = u32_at(&bytes, bin_at) as usize;
        assert_eq!(&bytes[bin_at + 4..bin_at + 8], b"BIN\0");
        assert_eq!(bin_len % 4, 0);
        assert_eq!(bin_at + 8 + bin_len, bytes.len());
        let json: serde_json::Value = serde_json::from_slice(&bytes[20..bin_at]).unwrap();
        assert_eq!(json["buffers"][0]["byteLength"], bin_len);
        assert!(json["materials"][0]["extensions"]["KHR_materials_unlit"].is_object());
        assert_eq!(json["asset"]["extras"]["exposure_ev"], -1.0);

        let gltf = gltf::Gltf::from_slice(&bytes).unwrap();
        let asset = &gltf.as_json().asset;
        assert_eq!(asset.version, "2.0");
        assert!(asset.generator.as_ref().unwrap().starts_with("radiosity "));
        assert!(gltf.extensions_used().any(|e| e == "KHR_materials_unlit"));
        assert_eq!(gltf.scenes().count(), 1);
        assert_eq!(gltf.nodes().count(), 1);
        let meshes: Vec<_> = gltf.meshes().collect();
        assert_eq!(meshes.len(), 1);
        let prims: Vec<_> = meshes[0].primitives().collect();
        assert_eq!(prims.len(), 1);
        let prim = &prims[0];
        assert_eq!(prim.mode(), gltf::mesh::Mode::Triangles);
        let blob = gltf.blob.as_deref().unwrap();
        let reader = prim.reader(|_| Some(blob));

        let n = baked.positions.len();
        let pos: Vec<[f32; 3]> = reader.read_positions().unwrap().collect();
        assert_eq!(pos.len(), n);
        for (p, q) in pos.iter().zip(&baked.positions) {
            assert_eq!(*p, f32s(q.to_array()));
        }
        // Accessor min/max: exactly those of the stored values, and the scene's box.
        let acc = prim.get(&gltf::Semantic::Positions).unwrap();
        let (min, max) = (acc.min().unwrap(), acc.max().unwrap());
        let bounds = baked.bounds();
        for k in 0..3 {
            let lo = pos.iter().map(|p| p[k]).fold(f32::INFINITY, f32::min);
            let hi = pos.iter().map(|p| p[k]).fold(f32::NEG_INFINITY, f32::max);
            assert_eq!(min[k].as_f64().unwrap() as f32, lo);
            assert_eq!(max[k].as_f64().unwrap() as f32, hi);
            assert_eq!(lo, bounds.min.to_array()[k] as f32);
            assert_eq!(hi, bounds.max.to_array()[k] as f32);
        }
        let colours: Vec<[f32; 3]> = reader.read_colors(0).unwrap().into_rgb_f32().collect();
        assert_eq!(colours.len(), n);
        for (c, want) in colours.iter().zip(&baked.colour) {
            assert!(c.iter().all(|x| (0.0..=1.0).contains(x)), "{c:?}");
            assert_eq!(*c, f32s(want.0));
        }
        // Some colours are clipped at 1 and some are not: the range is really used.
        assert!(colours.iter().any(|c| c[2] == 1.0));
        assert!(colours.iter().any(|c| c[1] > 0.0 && c[1] < 1.0));
        let acc = prim
            .get(&gltf::Semantic::Extras("RADIOSITY".into()))
            .expect("a _RADIOSITY attribute");
        assert_eq!(acc.data_type(), gltf::accessor::DataType::F32);
        assert_eq!(acc.dimensions(), gltf::accessor::Dimensions::Vec3);
        let rad: Vec<[f32; 3]> = gltf::accessor::Iter::new(acc, |_| Some(blob))
            .unwrap()
            .collect();
        assert_eq!(rad.len(), n);
        for (r, want) in rad.iter().zip(&baked.radiosity) {
            assert_eq!(*r, f32s(want.0));
        }
        // COLOR_0 is the exposed radiance of _RADIOSITY, clamped: −1 EV halves B/π.
        for (c, r) in colours.iter().zip(&rad) {
            for k in 0..3 {
                let want = (r[k] as f64 / PI * 0.5).clamp(0.0, 1.0);
                assert!((c[k] as f64 - want).abs() < 1e-6);
            }
        }
        let idx: Vec<u32> = reader.read_indices().unwrap().into_u32().collect();
        let want: Vec<u32> = baked.triangles.iter().flatten().copied().collect();
        assert_eq!(idx, want);
    }

    #[test]
    fn ply_holds_the_values_its_header_describes() {
        let baked = cornell(0.5);
        let bytes = encode(&baked, MeshFormat::Ply).unwrap();
        let end = b"end_header\n";
        let at = bytes
            .windows(end.len())
            .position(|w| w == end)
            .expect("end_header")
            + end.len();
        let header = std::str::from_utf8(&bytes[..at]).unwrap();
        let lines: Vec<&str> = header.lines().collect();
        assert_eq!(lines[0], "ply");
        assert_eq!(lines[1], "format binary_little_endian 1.0");
        let props: Vec<&str> = lines
            .iter()
            .filter(|l| !l.starts_with("comment"))
            .copied()
            .collect();
        let n = baked.positions.len();
        let m = baked.triangles.len();
        assert_eq!(
            props[2..],
            [
                &format!("element vertex {n}")[..],
                "property float x",
                "property float y",
                "property float z",
                "property uchar red",
                "property uchar green",
                "property uchar blue",
                "property float radiosity_r",
                "property float radiosity_g",
                "property float radiosity_b",
                &format!("element face {m}"),
                "property list uchar uint vertex_indices",
                "end_header",
            ]
        );
        assert!(header.contains("W/m^2") && header.contains("metres"));
        assert!(header.contains("EV = +0.5"), "{header}");
        assert_eq!(bytes.len(), at + 27 * n + 13 * m);
        let f = |o: usize| f32::from_le_bytes(bytes[o..o + 4].try_into().unwrap());
        for i in 0..n {
            let o = at + 27 * i;
            assert_eq!(
                [f(o), f(o + 4), f(o + 8)],
                f32s(baked.positions[i].to_array())
            );
            assert_eq!(bytes[o + 12..o + 15], baked.colour[i].0.map(srgb8));
            assert_eq!(
                [f(o + 15), f(o + 19), f(o + 23)],
                f32s(baked.radiosity[i].0)
            );
        }
        let faces = at + 27 * n;
        for (j, t) in baked.triangles.iter().enumerate() {
            let o = faces + 13 * j;
            assert_eq!(bytes[o], 3);
            assert_eq!(
                [
                    u32_at(&bytes, o + 1),
                    u32_at(&bytes, o + 5),
                    u32_at(&bytes, o + 9)
                ],
                *t
            );
        }
    }

    #[test]
    fn format_from_extension() {
        for (name, f) in [
            ("a.glb", MeshFormat::Glb),
            ("B.GLB", MeshFormat::Glb),
            ("c.ply", MeshFormat::Ply),
            ("d/e.Ply", MeshFormat::Ply),
        ] {
            assert_eq!(MeshFormat::from_path(Path::new(name)).unwrap(), f);
            assert_eq!(
                f.extension(),
                name.rsplit('.').next().unwrap().to_lowercase()
            );
        }
        for (name, needle) in [
            ("out.obj", ".obj"),
            ("out.gltf", "use .glb"),
            ("out", "no extension"),
        ] {
            let e = MeshFormat::from_path(Path::new(name)).unwrap_err();
            assert_eq!(e.kind, ErrorKind::InvalidConfig);
            assert!(e.message.contains(needle), "{}", e.message);
            assert!(e.message.contains(".glb") && e.message.contains(".ply"));
        }
    }

    #[test]
    fn meshes_that_cannot_be_written_are_errors() {
        let good = BakedMesh {
            positions: vec![Vec3::ZERO, Vec3::X, Vec3::Y],
            radiosity: vec![Rgb::ONE; 3],
            colour: vec![Rgb::splat(0.5); 3],
            triangles: vec![[0, 1, 2]],
            triangle_element: vec![radiosity::geometry::ElementId(0)],
            exposure_ev: 0.0,
        };
        for f in [MeshFormat::Glb, MeshFormat::Ply] {
            assert!(encode(&good, f).is_ok());
            let mut m = good.clone();
            m.triangles.clear();
            assert_eq!(encode(&m, f).unwrap_err().kind, ErrorKind::InvalidConfig);
            let mut m = good.clone();
            m.triangles[0][2] = 3;
            assert_eq!(encode(&m, f).unwrap_err().kind, ErrorKind::Mismatch);
            let mut m = good.clone();
            m.colour.pop();
            assert_eq!(encode(&m, f).unwrap_err().kind, ErrorKind::Mismatch);
            for bad in [1e39, f64::NAN] {
                let mut m = good.clone();
                m.radiosity[1] = Rgb::new(1.0, bad, 1.0);
                let e = encode(&m, f).unwrap_err();
                assert_eq!(e.kind, ErrorKind::InvalidConfig);
                assert!(e.message.contains("vertex 1"), "{}", e.message);
            }
            let mut m = good.clone();
            m.colour[2] = Rgb::splat(1.5);
            assert_eq!(encode(&m, f).unwrap_err().kind, ErrorKind::InvalidConfig);
        }
    }
}
