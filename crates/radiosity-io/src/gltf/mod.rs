//! glTF 2.0 reader (`.gltf` JSON with external or embedded buffers, and binary `.glb`),
//! producing a [`SceneDesc`].
//!
//! # What is read
//!
//! * **Geometry.** The default scene's node hierarchy is traversed (all root nodes, those
//!   no node lists as a child, when the file names no default scene), composing each node's
//!   `matrix` or translation/rotation/scale with its parent's. Every mesh primitive under a
//!   node becomes faces of one [`ObjectDesc`] per node, named after the node, else the mesh,
//!   else `node<N>`; names already taken get a suffix `.2`, `.3`... so object names are
//!   unique. Positions are transformed to world space; a transform with negative
//!   determinant (a mirror) reverses each triangle's vertex order so the front stays
//!   counter-clockwise. Modes `TRIANGLES`, `TRIANGLE_STRIP` and `TRIANGLE_FAN` are read,
//!   indexed or not; any other mode is an error. Triangles that are degenerate (a repeated
//!   index, or an area below 10⁻¹² of their size squared, as `Scene::build` would reject)
//!   are dropped with one warning. glTF units are metres, Y up: `metres_per_unit` is 1 and
//!   no axis is changed. Positions may be floats or, as `KHR_mesh_quantization` allows,
//!   (normalized) integers; sparse accessors are applied. Skins and morph targets are
//!   ignored (the rest pose is used), with a warning.
//! * **Materials** (diffuse only), converted when a primitive first uses them:
//!   reflectance = `baseColorFactor.rgb` × the average linear colour of the
//!   `baseColorTexture` (PNG and JPEG texels are sRGB-decoded before averaging,
//!   [`crate::texture`]; an undecodable or unreadable texture gives a warning and the
//!   factor alone is used); `doubleSided` → [`MaterialDesc::two_sided`]; metallic and roughness are
//!   ignored (one warning when any used material is metallic). Primitives without a
//!   material get a 0.5 grey material named `"default"`, with one warning. Values are not
//!   range-checked here beyond being finite and non-negative: `Scene::build` refuses
//!   reflectances above 1 and clamps those from 0.95 to 1 (glTF's default white
//!   `baseColorFactor` of 1) to 0.95, with a warning.
//! * **Cameras.** Each node with a perspective camera gives a [`CameraDesc`]: the eye is
//!   the node's world position, the target is one unit along the node's world −Z, up is
//!   the node's world +Y. glTF's `yfov` is vertical; the horizontal field of view is
//!   `2·atan(tan(yfov/2)·aspectRatio)`, assuming an aspect ratio of 1 (with a warning)
//!   where none is given. The first camera found is the default. Orthographic cameras
//!   are skipped with a warning.
//!
//! # Emission
//!
//! glTF's `emissiveFactor` is a linear RGB colour with no physical unit (renderers treat
//! it as a relative brightness). We read `emissiveFactor` ×
//! `KHR_materials_emissive_strength.emissiveStrength` (default 1), times the average of
//! the `emissiveTexture` when there is one, **directly as the emitted radiance L_e in
//! W/(m² sr) per channel**: a factor (1, 1, 1) with strength 10 emits 10 W/(m² sr), an
//! exitance of 10π W/m². A file in which any used material emits gets one [`Warning`]
//! saying so, so that users can rescale their lights.
//!
//! # Files and robustness
//!
//! Buffers and images are read from base64 (or percent-encoded) `data:` URIs, from the
//! `.glb` BIN chunk, or through the caller's `read` with the URI's percent-decoded path
//! resolved from the file's folder ([`crate::paths`]: relative to the root, `a/../b`
//! normalised). Other URI schemes, and paths that leave the root (absolute, or `..` above
//! it) unless [`GltfOptions::allow_outside_paths`], are rejected before `read` is called. Every size and offset in the file is checked against the data
//! actually present before anything is allocated for it, buffers may declare at most
//! [`MAX_BUFFER_BYTES`], and scenes may hold at most [`MAX_VERTICES`] vertices and
//! [`MAX_FACES`] faces. Every [`Error`] is [`ErrorKind::Parse`] with
//! `location: Some(SourceLoc { file, line })`, where `line` is the JSON line serde_json
//! reported for JSON syntax and structure errors in a `.gltf` file and 0 otherwise (glTF
//! is not line-oriented); every warning has `line: 0`. Nothing here panics on any input.
//!
//! Files that need `KHR_draco_mesh_compression` or `EXT_meshopt_compression` are
//! rejected with a message asking to re-export them uncompressed; other required
//! extensions that are not supported give a warning and are ignored.
//!
//! # The reader's parts
//!
//! This file: the entry points and limits. `document.rs`: the container (GLB chunks or
//! JSON) and the checks made before loading (version, extensions). `loader.rs`: the
//! loader's state and the walk over the node hierarchy. `nodes.rs`: what a node brings
//! (its transform, its mesh's primitives as faces, its camera). `materials.rs`:
//! materials and texture averages. `buffers.rs`: buffers, buffer views and accessors.
//! `uri.rs`: `data:` URIs and relative paths. `write.rs`: the `.glb` writer of
//! [`crate::export::write_glb`].

mod buffers;
mod document;
mod loader;
mod materials;
mod nodes;
#[cfg(test)]
mod tests;
mod uri;
pub(crate) mod write;

use crate::messages::show;
use ::gltf::json;
use document::{check_extensions, check_version, json_error, split_container};
use loader::{Loader, Names};
use radiosity::scene::SceneDesc;
use radiosity::Result;
use std::collections::{HashMap, HashSet};

/// Name of the material given to primitives that have none.
pub const DEFAULT_MATERIAL_NAME: &str = "default";

/// Reflectance (grey) of the default material.
pub const DEFAULT_REFLECTANCE: f64 = 0.5;

/// Largest `byteLength` a buffer may declare (4 GiB); larger ones are rejected before any
/// data is read or allocated.
pub const MAX_BUFFER_BYTES: u64 = 1 << 32;

/// Most vertex positions a glTF scene may produce (after instancing meshes at nodes).
pub const MAX_VERTICES: usize = 1 << 28;

/// Most faces (triangles) a glTF scene may produce (after instancing meshes at nodes).
pub const MAX_FACES: usize = 1 << 28;

/// Most elements an accessor without a buffer view (all zeros, maybe sparse) may declare.
const MAX_UNBACKED_ELEMENTS: u64 = 1 << 24;

/// Extensions that change nothing we read, or that we implement.
const SUPPORTED_EXTENSIONS: &[&str] = &["KHR_materials_emissive_strength", "KHR_mesh_quantization"];

/// Compression extensions whose data we cannot decode.
const COMPRESSION_EXTENSIONS: &[(&str, &str)] = &[
    ("KHR_draco_mesh_compression", "Draco mesh compression"),
    ("EXT_meshopt_compression", "meshopt compression"),
];

/// Parse a `.gltf` (JSON; external buffers and images via `read(uri)`) or `.glb` (binary)
/// file.
///
/// The container is recognised by its content: bytes starting with the GLB magic `glTF`
/// are binary glTF, anything else is JSON, except that a `file` whose name ends in `.glb`
/// must be binary. `file` is the name used in messages and stored in every
/// [`SourceLoc`].
///
/// `read(path)` is called at most once for each external buffer or image a used mesh or
/// material needs, with the URI's percent-decoded relative path (`/`-separated, as written
/// in the file), and returns the file's bytes or `Err(reason)`. An unreadable buffer is an
/// error; an unreadable texture image gives a warning and the material's factor alone.
///
/// See the [module documentation](self) for what is read and how.
///
/// # Errors
///
/// [`ErrorKind::Parse`] at `file` (line 0, or the JSON line serde_json reports) for
/// malformed input: truncated files, a wrong GLB magic or version, invalid JSON or glTF
/// structure, references to objects that do not exist, buffer views or accessors out of
/// range of their data, indices out of range of their vertices, non-finite numbers,
/// primitives that are not triangles, node hierarchies that are not trees, buffers that
/// cannot be read or that declare more than [`MAX_BUFFER_BYTES`], URIs that leave the
/// root ([`crate::paths`]), and Draco- or meshopt-compressed files.
pub fn parse_gltf(
    bytes: &[u8],
    file: &str,
    read: &mut dyn FnMut(&str) -> Result<Vec<u8>, String>,
) -> Result<SceneDesc> {
    parse_gltf_with(bytes, file, &GltfOptions::default(), read)
}

/// Where a glTF file sits, for the paths of its buffers and images.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct GltfOptions {
    /// The file's folder relative to the root the scene may not leave (the folder of the
    /// scene file the user named; see [`crate::paths`]), `/`-separated; empty when the
    /// glTF file is the scene file itself.
    pub dir: String,
    /// Let buffer and image URIs be absolute or climb above the root through `..` (the
    /// user's explicit choice; other URI schemes stay refused).
    pub allow_outside_paths: bool,
}

/// [`parse_gltf`] for a file in [`GltfOptions::dir`]: `read` is given the percent-decoded
/// path of each URI resolved from that folder by [`crate::paths::resolve`] (relative to
/// the root).
pub fn parse_gltf_with(
    bytes: &[u8],
    file: &str,
    options: &GltfOptions,
    read: &mut dyn FnMut(&str) -> Result<Vec<u8>, String>,
) -> Result<SceneDesc> {
    let container = split_container(bytes, file)?;
    let unsupported = check_extensions(container.json, file, container.is_glb)?;
    let root: json::Root = serde_json::from_slice(container.json)
        .map_err(|e| json_error(&e, file, container.is_glb))?;
    check_version(&root, file)?;
    let mut loader = Loader {
        root: &root,
        file,
        bin: container.bin,
        options,
        read,
        buffers: (0..root.buffers.len()).map(|_| None).collect(),
        desc: SceneDesc {
            metres_per_unit: 1.0,
            ..SceneDesc::default()
        },
        materials: HashMap::new(),
        default_material: None,
        textures: HashMap::new(),
        object_names: Names::default(),
        camera_names: Names::default(),
        vertex_cache: HashMap::new(),
        warned: HashSet::new(),
        degenerate: 0,
        face_count: 0,
    };
    if !unsupported.is_empty() {
        loader.warn(format!(
            "required extension{} {} {} not supported and ignored; the scene may not look as \
             intended",
            if unsupported.len() == 1 { "" } else { "s" },
            unsupported
                .iter()
                .map(|e| show(e))
                .collect::<Vec<_>>()
                .join(", "),
            if unsupported.len() == 1 { "is" } else { "are" },
        ));
    }
    loader.traverse()?;
    if loader.degenerate > 0 {
        let n = loader.degenerate;
        loader.warn(format!(
            "{n} degenerate triangle{} (repeated vertices or no area) dropped",
            if n == 1 { "" } else { "s" }
        ));
    }
    Ok(loader.desc)
}
