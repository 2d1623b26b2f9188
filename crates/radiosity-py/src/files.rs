//! Reading scene files, as the command line does (`crates/radiosity-cli/src/load.rs`):
//! the file's bytes go to `radiosity-io`'s parsers, which read the files it refers to
//! through callbacks, relative to its folder.
//!
//! This duplicates the command line's small file-reading layer (the library and
//! `radiosity-io` touch no files, and the binary's module is not a library); the messages
//! name Python's arguments where the command line names its flags. The lexical path rule
//! is the shared one (`radiosity_io::paths`); the command line's check that symbolic
//! links stay inside the scene's folder is not made here yet: the two readers should
//! become one shared module.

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

/// Parse one mesh file by its extension; `metres_per_unit` from the caller. `root` is
/// the folder of the scene file the user named, `dir` this file's folder relative to it:
/// the loaders resolve every file a scene names to a root-relative path by
/// `radiosity_io::paths::resolve`, the one lexical rule. `named`: the user named this
/// file (a missing one is `FileNotFoundError`), rather than a scene file.
fn mesh_file(
    path: &Path,
    root: &Path,
    dir: &str,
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
    let mut read = |rel: &str| read_beside(root, rel);
    let desc = match extension(path).as_str() {
        "obj" => {
            let options = radiosity_io::obj::ObjOptions {
                dir: dir.to_owned(),
                allow_outside_paths,
                ..Default::default()
            };
            radiosity_io::obj::parse_obj_with(&bytes, &name, metres_per_unit, &options, &mut read)
        }
        "gltf" | "glb" => {
            let options = radiosity_io::gltf::GltfOptions {
                dir: dir.to_owned(),
                allow_outside_paths,
            };
            radiosity_io::gltf::parse_gltf_with(&bytes, &name, &options, &mut read).map(|mut d| {
                // glTF is in metres; a scene file's `units` (or `units=`) still scales it.
                d.metres_per_unit = metres_per_unit;
                d
            })
        }
        "xml" => {
            let options = radiosity_io::mitsuba::MitsubaOptions {
                allow_outside_paths,
                dir: dir.to_owned(),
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
    let root = path.parent().map(Path::to_path_buf).unwrap_or_default();
    if extension(path) != "toml" {
        return Ok(Loaded {
            desc: mesh_file(path, &root, "", metres_per_unit, allow_outside_paths, true)?,
            options: FileOptions::default(),
        });
    }
    let name = path.display().to_string();
    let bytes = read_named(path)?;
    let mut load_mesh = |rel: &str, scale: f64| -> radiosity::Result<SceneDesc> {
        let dir = radiosity_io::paths::parent_dir(rel);
        mesh_file(
            &root.join(rel),
            &root,
            dir,
            scale,
            allow_outside_paths,
            false,
        )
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
