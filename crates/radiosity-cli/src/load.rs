//! Reading scenes from files: by extension, into the scene description and the options a
//! scene file may carry.

use anyhow::{bail, Context, Result};
use radiosity::scene::{presets, SceneDesc};
use radiosity_io::scene_file::FileOptions;
use std::cell::RefCell;
use std::path::{Path, PathBuf};

const SUPPORTED: &str = ".obj (with .mtl), .gltf/.glb, .xml (Mitsuba 3), .toml";

/// Whether a command uses the scene's materials: view factors and heat exchange use only
/// its geometry, and are not told about faces that have none.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Materials {
    Used,
    Ignored,
}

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

/// The folder a scene may not reach outside of: that of the scene file named on the
/// command line (for a `.toml` scene, also that of the meshes it lists). The loaders
/// resolve every reference to a path relative to it by the text (`radiosity_io::paths`);
/// [`Root::read`] then follows symbolic links and refuses a file that lies outside.
struct Root {
    /// The folder as the user named it (empty: the working directory).
    dir: PathBuf,
    allow_outside: bool,
    /// The first read refused because its file lies outside the root: loaders that take
    /// an unreadable file as a warning (an MTL library, a texture) must still fail.
    refused: RefCell<Option<String>>,
}

impl Root {
    fn of(scene: &Path, allow_outside: bool) -> Root {
        Root {
            dir: scene.parent().map(Path::to_path_buf).unwrap_or_default(),
            allow_outside,
            refused: RefCell::new(None),
        }
    }

    /// Read the file at `path` (relative to the root, as the loaders resolve it) that
    /// `referrer` refers to. Unless outside paths are allowed, the file, its symbolic
    /// links followed, must lie inside the root, its symbolic links followed too. Every
    /// loader's read callback is this; the loaders turn the message into their own
    /// located error or warning.
    fn read(&self, referrer: &str, path: &str) -> std::result::Result<Vec<u8>, String> {
        let p = self.dir.join(path);
        let cannot = |e: std::io::Error| format!("cannot read {}: {e}", p.display());
        if self.allow_outside {
            return std::fs::read(&p).map_err(cannot);
        }
        let real = std::fs::canonicalize(&p).map_err(cannot)?;
        let root_dir = if self.dir.as_os_str().is_empty() {
            Path::new(".")
        } else {
            &self.dir
        };
        let root = std::fs::canonicalize(root_dir).map_err(|e| {
            format!(
                "cannot resolve the scene's folder {}: {e}",
                root_dir.display()
            )
        })?;
        if !real.starts_with(&root) {
            let message = format!(
                "{referrer} refers to {}, which a symbolic link takes to {}, outside the \
                 scene's folder {}; pass --allow-outside-paths to allow it",
                p.display(),
                real.display(),
                root.display()
            );
            self.refused
                .borrow_mut()
                .get_or_insert_with(|| message.clone());
            return Err(message);
        }
        std::fs::read(&real).map_err(cannot)
    }

    /// What a loader returned, failed if one of its reads was refused even where the
    /// loader went on without the file.
    fn check<T>(&self, loaded: Result<T>) -> Result<T> {
        match (loaded, self.refused.borrow_mut().take()) {
            (Ok(_), Some(refusal)) => Err(anyhow::Error::msg(refusal)),
            (loaded, _) => loaded,
        }
    }
}

/// Parse one mesh file (OBJ, glTF, Mitsuba XML) from its `bytes`: `path` is where they
/// were read, `dir` its folder relative to the root; `metres_per_unit` from the caller.
fn mesh_file(
    root: &Root,
    path: &Path,
    bytes: &[u8],
    dir: &str,
    metres_per_unit: f64,
    materials: Materials,
) -> Result<SceneDesc> {
    let name = path.display().to_string();
    let mut read = |rel: &str| root.read(&name, rel);
    let allow_outside_paths = root.allow_outside;
    let loaded = match extension(path).as_str() {
        "obj" => {
            let options = radiosity_io::obj::ObjOptions {
                dir: dir.to_owned(),
                allow_outside_paths,
                materials_ignored: materials == Materials::Ignored,
            };
            Ok(radiosity_io::obj::parse_obj_with(
                bytes,
                &name,
                metres_per_unit,
                &options,
                &mut read,
            )?)
        }
        "gltf" | "glb" => {
            let options = radiosity_io::gltf::GltfOptions {
                dir: dir.to_owned(),
                allow_outside_paths,
            };
            let mut d = radiosity_io::gltf::parse_gltf_with(bytes, &name, &options, &mut read)?;
            // glTF is in metres; a scene file's `units` (or --units) still scales it.
            d.metres_per_unit = metres_per_unit;
            Ok(d)
        }
        "xml" => {
            let options = radiosity_io::mitsuba::MitsubaOptions {
                allow_outside_paths,
                dir: dir.to_owned(),
                ..Default::default()
            };
            let mut d = radiosity_io::mitsuba::parse_mitsuba(bytes, &name, &options, &mut read)?;
            d.metres_per_unit = metres_per_unit;
            Ok(d)
        }
        "" => bail!("{name}: the file has no extension; supported: {SUPPORTED}"),
        other => bail!("{name}: unsupported scene format '.{other}'; supported: {SUPPORTED}"),
    };
    root.check(loaded)
}

/// The scene description: the file given, or the built-in Cornell box.
/// A built-in scene by name: `cornell`, or `interior[:DETAIL]` (the generated furnished
/// room, DETAIL 1..=64, default 1: about 35 000 triangles per unit of detail).
fn builtin(name: &str) -> Result<SceneDesc> {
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
            _ => bail!("builtin:interior:{d}: the detail must be a whole number from 1 to 64"),
        },
        _ => bail!(
            "unknown built-in scene builtin:{name} (there are builtin:cornell and \
             builtin:interior[:DETAIL])"
        ),
    }
}

/// Load a scene. `convention` turns the photometric values of a scene file's lights (lm,
/// cd/m²) into RGB: the one the results will be reported in, so that they read back.
pub fn scene(
    path: Option<&Path>,
    metres_per_unit: f64,
    allow_outside_paths: bool,
    materials: Materials,
    convention: &radiosity::photometry::Convention,
) -> Result<Loaded> {
    let Some(path) = path else {
        return Ok(Loaded {
            desc: presets::cornell_box_desc(),
            options: FileOptions::default(),
        });
    };
    if let Some(name) = path.to_str().and_then(|s| s.strip_prefix("builtin:")) {
        return Ok(Loaded {
            desc: builtin(name)?,
            options: FileOptions::default(),
        });
    }
    let root = Root::of(path, allow_outside_paths);
    let name = path.display().to_string();
    if extension(path) != "toml" {
        let bytes = std::fs::read(path).with_context(|| format!("cannot read {name}"))?;
        return Ok(Loaded {
            desc: mesh_file(&root, path, &bytes, "", metres_per_unit, materials)?,
            options: FileOptions::default(),
        });
    }
    let bytes = std::fs::read(path).with_context(|| format!("cannot read scene file {name}"))?;
    let mut load_mesh = |rel: &str, scale: f64| -> radiosity::Result<SceneDesc> {
        let dir = radiosity_io::paths::parent_dir(rel);
        root.read(&name, rel)
            .map_err(anyhow::Error::msg)
            .and_then(|bytes| mesh_file(&root, &root.dir.join(rel), &bytes, dir, scale, materials))
            .map_err(|e| radiosity::Error::new(radiosity::ErrorKind::Parse, format!("{e:#}")))
    };
    let f = radiosity_io::scene_file::parse_scene_file(
        &bytes,
        &name,
        allow_outside_paths,
        convention,
        &mut load_mesh,
    )?;
    Ok(Loaded {
        desc: f.desc,
        options: f.options,
    })
}
