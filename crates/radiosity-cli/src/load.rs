//! Reading scenes and saved solutions from files.

use anyhow::{bail, Context, Result};
use radiosity::scene::{presets, SceneDesc};
use std::path::Path;

/// The scene description: the file given, or the built-in Cornell box.
pub fn scene_desc(path: Option<&Path>, metres_per_unit: f64) -> Result<SceneDesc> {
    let Some(path) = path else {
        return Ok(presets::cornell_box_desc());
    };
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(|e| e.to_ascii_lowercase())
        .unwrap_or_default();
    let name = path.display().to_string();
    match ext.as_str() {
        "obj" => {
            let bytes =
                std::fs::read(path).with_context(|| format!("cannot read scene file {name}"))?;
            let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
            let mut read_mtl = |mtl: &str| -> std::result::Result<Vec<u8>, String> {
                std::fs::read(dir.join(mtl))
                    .map_err(|e| format!("cannot read {}: {e}", dir.join(mtl).display()))
            };
            Ok(radiosity_io::obj::parse_obj(
                &bytes,
                &name,
                metres_per_unit,
                &mut read_mtl,
            )?)
        }
        "" => bail!("{name}: the scene file has no extension; supported: .obj"),
        other => bail!("{name}: unsupported scene format '.{other}'; supported: .obj (with .mtl)"),
    }
}
