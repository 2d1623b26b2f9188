//! Reading scene files, as the command line does (`crates/radiosity-cli/src/load.rs`):
//! the file's bytes go to `radiosity-io`'s parsers, which read the files it refers to
//! through callbacks, relative to its folder.
//!
//! This duplicates the command line's small file-reading layer (the library and
//! `radiosity-io` touch no files, and the binary's module is not a library); the messages
//! name Python's arguments where the command line names its flags. The two should become
//! one shared reader once the command line's path policy settles.

use crate::errors;
use pyo3::prelude::*;
use radiosity::scene::{presets, SceneDesc};
use radiosity_io::scene_file::FileOptions;
use std::path::Path;

const SUPPORTED: &str = ".obj (with .mtl), .gltf/.glb, .xml (Mitsuba 3), .toml";

/// A loaded description and the options its file set.
pub struct Loaded {
    pub desc: SceneDesc,
    pub options: FileOptions,
}

fn extension(path: &Path) -> String {
    path.extension()
        .and_then(|e| e.to_str())
        .map(|e| e.to_ascii_lowercase())
        .unwrap_or_default()
}

/// A file referenced by a scene file, relative to the scene's folder; the loaders turn
/// the message into their own located error.
fn read_beside(dir: &Path, rel: &str) -> Result<Vec<u8>, String> {
    let p = dir.join(rel);
    std::fs::read(&p).map_err(|e| format!("cannot read {}: {e}", p.display()))
}

/// Why loading failed: the file the user named could not be read (an `OSError` such as
/// `FileNotFoundError`), or anything else (`RadiosityError`, the message as the command
/// line words it).
pub enum LoadError {
    Named(std::path::PathBuf, std::io::Error),
    Message(String),
}

impl From<radiosity::Error> for LoadError {
    fn from(e: radiosity::Error) -> LoadError {
        LoadError::Message(e.to_string())
    }
}

impl LoadError {
    /// The message alone (for an error inside a scene file, which names the mesh).
    fn text(self) -> String {
        match self {
            LoadError::Named(p, e) => format!("cannot read {}: {e}", p.display()),
            LoadError::Message(m) => m,
        }
    }
}

impl From<LoadError> for PyErr {
    fn from(e: LoadError) -> PyErr {
        match e {
            LoadError::Named(p, e) => errors::io(&p, &e),
            LoadError::Message(m) => errors::message(m),
        }
    }
}

/// The bytes of the file the user named.
fn read_named(path: &Path) -> Result<Vec<u8>, LoadError> {
    std::fs::read(path).map_err(|e| LoadError::Named(path.to_path_buf(), e))
}

fn outside(rel: &str) -> String {
    format!("'{rel}' leaves the scene's folder (pass allow_outside_paths=True to allow it)")
}

/// Parse one mesh file by its extension; `metres_per_unit` from the caller. `named`: the
/// user named this file (a missing one is `FileNotFoundError`), rather than a scene file.
fn mesh_file(
    path: &Path,
    metres_per_unit: f64,
    allow_outside_paths: bool,
    named: bool,
) -> Result<SceneDesc, LoadError> {
    let name = path.display().to_string();
    let bytes = if named {
        read_named(path)?
    } else {
        std::fs::read(path).map_err(|e| LoadError::Message(format!("cannot read {name}: {e}")))?
    };
    let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
    let desc = match extension(path).as_str() {
        "obj" => {
            let mut read_mtl = |mtl: &str| -> Result<Vec<u8>, String> {
                if !allow_outside_paths && !radiosity_io::scene_file::path_stays_inside(mtl) {
                    return Err(outside(mtl));
                }
                read_beside(&dir, mtl)
            };
            radiosity_io::obj::parse_obj(&bytes, &name, metres_per_unit, &mut read_mtl)
        }
        "gltf" | "glb" => {
            let mut read = |uri: &str| read_beside(&dir, uri);
            radiosity_io::gltf::parse_gltf_with(&bytes, &name, allow_outside_paths, &mut read).map(
                |mut d| {
                    // glTF is in metres; a scene file's `units` (or `units=`) still scales it.
                    d.metres_per_unit = metres_per_unit;
                    d
                },
            )
        }
        "xml" => {
            let mut read = |rel: &str| read_beside(&dir, rel);
            let options = radiosity_io::mitsuba::MitsubaOptions {
                allow_outside_paths,
                ..Default::default()
            };
            radiosity_io::mitsuba::parse_mitsuba(&bytes, &name, &options, &mut read).map(|mut d| {
                d.metres_per_unit = metres_per_unit;
                d
            })
        }
        "" => {
            return Err(LoadError::Message(format!(
                "{name}: the file has no extension; supported: {SUPPORTED}"
            )))
        }
        other => {
            return Err(LoadError::Message(format!(
                "{name}: unsupported scene format '.{other}'; supported: {SUPPORTED}"
            )))
        }
    };
    Ok(desc?)
}

/// A built-in scene by name: `cornell`, or `interior[:DETAIL]` (DETAIL 1..=64).
pub fn builtin(name: &str) -> Result<SceneDesc, LoadError> {
    use radiosity::scene::generated::interior_desc;
    let (base, arg) = match name.split_once(':') {
        Some((b, a)) => (b, Some(a)),
        None => (name, None),
    };
    match (base, arg) {
        ("cornell", None) => Ok(presets::cornell_box_desc()),
        ("interior", None) => Ok(interior_desc(1)),
        ("interior", Some(d)) => match d.parse::<usize>() {
            Ok(d) if (1..=64).contains(&d) => Ok(interior_desc(d)),
            _ => Err(LoadError::Message(format!(
                "builtin:interior:{d}: the detail must be a whole number from 1 to 64"
            ))),
        },
        _ => Err(LoadError::Message(format!(
            "unknown built-in scene builtin:{name} (there are builtin:cornell and \
             builtin:interior[:DETAIL])"
        ))),
    }
}

/// Load a scene file, or a built-in scene (`builtin:NAME`). Lights given in lm or cd/m²
/// are converted by Radiance's convention, as the command line's solve does.
pub fn scene(
    path: &str,
    metres_per_unit: f64,
    allow_outside_paths: bool,
) -> Result<Loaded, LoadError> {
    if let Some(name) = path.strip_prefix("builtin:") {
        return Ok(Loaded {
            desc: builtin(name)?,
            options: FileOptions::default(),
        });
    }
    let path = Path::new(path);
    if extension(path) != "toml" {
        return Ok(Loaded {
            desc: mesh_file(path, metres_per_unit, allow_outside_paths, true)?,
            options: FileOptions::default(),
        });
    }
    let name = path.display().to_string();
    let bytes = read_named(path)?;
    let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
    let mut load_mesh = |rel: &str, scale: f64| -> radiosity::Result<SceneDesc> {
        mesh_file(&dir.join(rel), scale, allow_outside_paths, false)
            .map_err(|e| radiosity::Error::new(radiosity::ErrorKind::Parse, e.text()))
    };
    let f = radiosity_io::scene_file::parse_scene_file(
        &bytes,
        &name,
        allow_outside_paths,
        &radiosity::photometry::Convention::RADIANCE,
        &mut load_mesh,
    )?;
    Ok(Loaded {
        desc: f.desc,
        options: f.options,
    })
}
