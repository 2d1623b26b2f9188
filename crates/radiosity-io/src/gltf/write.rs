//! The `.glb` writer of [`crate::export::write_glb`]: a baked mesh as one binary glTF
//! 2.0 file.

use crate::export::push_f32s;
use radiosity::render::bake::BakedMesh;
use radiosity::{Error, ErrorKind, Result};

const ARRAY_BUFFER: u32 = 34962;
const ELEMENT_ARRAY_BUFFER: u32 = 34963;
const FLOAT: u32 = 5126;
const UNSIGNED_INT: u32 = 5125;

/// The `.glb` of a baked mesh that [`crate::export::write_glb`] has checked: the layout
/// it documents.
///
/// Errors: a file of 4 GiB or more ([`ErrorKind::InvalidConfig`]).
pub(crate) fn write_baked(mesh: &BakedMesh) -> Result<Vec<u8>> {
    let n = mesh.positions.len();
    let m = mesh.triangles.len();
    let too_large = || {
        Error::new(
            ErrorKind::InvalidConfig,
            format!("{n} vertices and {m} triangles do not fit a .glb file (under 4 GiB)"),
        )
    };
    let vec3_bytes = n.checked_mul(12).ok_or_else(too_large)?;
    let index_bytes = m.checked_mul(12).ok_or_else(too_large)?;
    let bin_len = vec3_bytes
        .checked_mul(3)
        .and_then(|b| b.checked_add(index_bytes))
        .ok_or_else(too_large)?;
    // 12 bytes of header and two chunk headers of 8, plus the JSON (well under 4 KiB).
    if bin_len > u32::MAX as usize - (1 << 16) {
        return Err(too_large());
    }
    let mut bin = Vec::with_capacity(bin_len);
    let (mut lo, mut hi) = ([f32::INFINITY; 3], [f32::NEG_INFINITY; 3]);
    for p in &mesh.positions {
        for (k, x) in p.to_array().into_iter().enumerate() {
            let x = x as f32;
            lo[k] = lo[k].min(x);
            hi[k] = hi[k].max(x);
            bin.extend_from_slice(&x.to_le_bytes());
        }
    }
    for c in &mesh.colour {
        push_f32s(&mut bin, c.0);
    }
    for b in &mesh.radiosity {
        push_f32s(&mut bin, b.0);
    }
    for t in &mesh.triangles {
        for v in t {
            bin.extend_from_slice(&v.to_le_bytes());
        }
    }
    debug_assert_eq!(bin.len(), bin_len);

    let view = |offset: usize, len: usize, target: u32| serde_json::json!({"buffer": 0, "byteOffset": offset, "byteLength": len, "target": target});
    let vec3 = |view: usize| serde_json::json!({"bufferView": view, "componentType": FLOAT, "count": n, "type": "VEC3"});
    let mut position = vec3(0);
    position["min"] = serde_json::json!(lo);
    position["max"] = serde_json::json!(hi);
    let json = serde_json::json!({
        "asset": {
            "version": "2.0",
            "generator": format!("radiosity {}", env!("CARGO_PKG_VERSION")),
            "extras": {
                "units": "POSITION in metres (the scene's own axes); _RADIOSITY in W/m^2, \
                          unscaled; COLOR_0 linear clamp(radiosity / pi * 2^exposure_ev, 0, 1)",
                "exposure_ev": mesh.exposure_ev,
            },
        },
        "extensionsUsed": ["KHR_materials_unlit"],
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": [{"mesh": 0, "name": "radiosity"}],
        "meshes": [{
            "name": "radiosity",
            "primitives": [{
                "attributes": {"POSITION": 0, "COLOR_0": 1, "_RADIOSITY": 2},
                "indices": 3,
                "material": 0,
                "mode": 4,
            }],
        }],
        "materials": [{
            "name": "baked radiosity",
            "pbrMetallicRoughness": {
                "baseColorFactor": [1.0, 1.0, 1.0, 1.0],
                "metallicFactor": 0.0,
                "roughnessFactor": 1.0,
            },
            "extensions": {"KHR_materials_unlit": {}},
        }],
        "buffers": [{"byteLength": bin_len}],
        "bufferViews": [
            view(0, vec3_bytes, ARRAY_BUFFER),
            view(vec3_bytes, vec3_bytes, ARRAY_BUFFER),
            view(2 * vec3_bytes, vec3_bytes, ARRAY_BUFFER),
            view(3 * vec3_bytes, index_bytes, ELEMENT_ARRAY_BUFFER),
        ],
        "accessors": [
            position,
            vec3(1),
            vec3(2),
            {"bufferView": 3, "componentType": UNSIGNED_INT, "count": 3 * m, "type": "SCALAR"},
        ],
    });
    let mut json = serde_json::to_vec(&json)
        .map_err(|e| Error::new(ErrorKind::Io, format!("cannot encode glTF JSON: {e}")))?;
    while json.len() % 4 != 0 {
        json.push(b' ');
    }
    // The binary chunk is a multiple of 4 bytes already (all its values are 4 bytes).
    let total = 12 + 8 + json.len() + 8 + bin.len();
    let total = u32::try_from(total).map_err(|_| too_large())?;
    let mut out = Vec::with_capacity(total as usize);
    out.extend_from_slice(b"glTF");
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&total.to_le_bytes());
    out.extend_from_slice(&(json.len() as u32).to_le_bytes());
    out.extend_from_slice(b"JSON");
    out.extend_from_slice(&json);
    out.extend_from_slice(&(bin.len() as u32).to_le_bytes());
    out.extend_from_slice(b"BIN\0");
    out.extend_from_slice(&bin);
    Ok(out)
}
