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

use crate::messages::show;
use ::gltf::json;
use json::accessor::{ComponentType, Type as AccessorType};
use json::mesh::{Mode, Semantic};
use json::validation::Checked;
use radiosity::scene::{CameraDesc, FaceDesc, MaterialDesc, ObjectDesc, SceneDesc, Warning};
use radiosity::{Error, ErrorKind, Result, Rgb, SourceLoc, Vec3};
use std::borrow::Cow;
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
/// cannot be read or that declare more than [`MAX_BUFFER_BYTES`], URIs that escape the
/// scene folder, and Draco- or meshopt-compressed files.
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

// ---------------------------------------------------------------------------------------
// Container: GLB chunks or plain JSON.

/// The JSON text and optional BIN chunk of a file.
struct Container<'a> {
    json: &'a [u8],
    bin: Option<&'a [u8]>,
    is_glb: bool,
}

/// Splits a `.glb` into its chunks, or returns JSON as it is (less a UTF-8 byte-order mark).
fn split_container<'a>(bytes: &'a [u8], file: &str) -> Result<Container<'a>> {
    if bytes.starts_with(b"glTF") {
        return split_glb(bytes, file);
    }
    let named_glb = file.to_ascii_lowercase().ends_with(".glb");
    if named_glb {
        let magic = bytes.get(..4).unwrap_or(bytes);
        return Err(parse_error(
            file,
            format!(
                "not a binary glTF file: it starts with {} where a .glb file starts with \
                 the magic \"glTF\"",
                show_bytes(magic)
            ),
        ));
    }
    let json = bytes.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(bytes);
    Ok(Container {
        json,
        bin: None,
        is_glb: false,
    })
}

fn read_u32(bytes: &[u8], at: usize) -> Option<u32> {
    let b: [u8; 4] = bytes.get(at..at.checked_add(4)?)?.try_into().ok()?;
    Some(u32::from_le_bytes(b))
}

fn split_glb<'a>(bytes: &'a [u8], file: &str) -> Result<Container<'a>> {
    let truncated = |what: String| parse_error(file, format!("truncated .glb file: {what}"));
    let (Some(version), Some(length)) = (read_u32(bytes, 4), read_u32(bytes, 8)) else {
        return Err(truncated(format!(
            "the 12-byte header is incomplete ({} bytes)",
            bytes.len()
        )));
    };
    if version != 2 {
        return Err(parse_error(
            file,
            format!("binary glTF version {version} is not supported (only version 2)"),
        ));
    }
    let length = length as usize;
    let Some(bytes) = bytes.get(..length) else {
        return Err(truncated(format!(
            "the header declares {length} bytes but the file has only {}",
            bytes.len()
        )));
    };
    let mut pos = 12usize;
    let mut json: Option<&[u8]> = None;
    let mut bin: Option<&[u8]> = None;
    while pos < bytes.len() {
        let (Some(chunk_len), Some(kind)) = (read_u32(bytes, pos), bytes.get(pos + 4..pos + 8))
        else {
            return Err(truncated(format!(
                "chunk header at byte {pos} is incomplete"
            )));
        };
        let start = pos + 8;
        let Some(data) = start
            .checked_add(chunk_len as usize)
            .and_then(|end| bytes.get(start..end))
        else {
            return Err(truncated(format!(
                "chunk {} at byte {pos} declares {chunk_len} bytes but only {} follow",
                show_bytes(kind),
                bytes.len() - start
            )));
        };
        if json.is_none() {
            if kind != b"JSON" {
                return Err(parse_error(
                    file,
                    format!(
                        "the first chunk of a .glb file must be JSON, found {}",
                        show_bytes(kind)
                    ),
                ));
            }
            json = Some(data);
        } else if kind == b"BIN\0" && bin.is_none() {
            bin = Some(data);
        }
        // Other chunk types are skipped, as the specification requires.
        pos = start + data.len();
    }
    let Some(json) = json else {
        return Err(truncated("it has no JSON chunk".to_owned()));
    };
    // JSON chunks are padded with spaces; some writers pad with NULs instead.
    let end = json.iter().rposition(|&b| b != 0).map_or(0, |i| i + 1);
    Ok(Container {
        json: json.get(..end).unwrap_or(json),
        bin,
        is_glb: true,
    })
}

// ---------------------------------------------------------------------------------------
// Up-front JSON checks.

/// The extension lists, read before the full document so that compression gives our error.
#[derive(serde::Deserialize)]
struct ExtensionLists {
    #[serde(default, rename = "extensionsUsed")]
    used: Vec<String>,
    #[serde(default, rename = "extensionsRequired")]
    required: Vec<String>,
}

/// Rejects compressed files; returns the required extensions that are not supported.
fn check_extensions(json_text: &[u8], file: &str, is_glb: bool) -> Result<Vec<String>> {
    let lists: ExtensionLists =
        serde_json::from_slice(json_text).map_err(|e| json_error(&e, file, is_glb))?;
    for (name, what) in COMPRESSION_EXTENSIONS {
        let required = lists.required.iter().any(|e| e == name);
        if required || lists.used.iter().any(|e| e == name) {
            return Err(parse_error(
                file,
                format!(
                    "this file {} {name} ({what}), which is not supported: re-export the \
                     model uncompressed (turn off mesh compression in the exporter, or \
                     decompress it with a tool such as `gltf-transform copy`)",
                    if required { "requires" } else { "uses" }
                ),
            ));
        }
    }
    let mut unsupported: Vec<String> = Vec::new();
    for e in &lists.required {
        if !SUPPORTED_EXTENSIONS.contains(&e.as_str()) && !unsupported.contains(e) {
            unsupported.push(e.clone());
        }
    }
    Ok(unsupported)
}

fn json_error(e: &serde_json::Error, file: &str, is_glb: bool) -> Error {
    if is_glb {
        parse_error(file, format!("invalid glTF JSON in the JSON chunk: {e}"))
    } else {
        Error::at(
            ErrorKind::Parse,
            SourceLoc {
                file: file.to_owned(),
                line: u32::try_from(e.line()).unwrap_or(u32::MAX),
            },
            format!("invalid glTF JSON: {e}"),
        )
    }
}

fn check_version(root: &json::Root, file: &str) -> Result<()> {
    let major = |v: &str| v.split('.').next().map(str::trim).map(str::to_owned);
    let version = &root.asset.version;
    if major(version).as_deref() != Some("2") {
        return Err(parse_error(
            file,
            format!("glTF version {} is not supported (only 2.x)", show(version)),
        ));
    }
    if let Some(min) = &root.asset.min_version {
        if min.trim() != "2.0" {
            return Err(parse_error(
                file,
                format!(
                    "the file needs glTF {} (minVersion), only 2.0 is supported",
                    show(min)
                ),
            ));
        }
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------
// Transforms.

/// An affine transform: columns `x`, `y`, `z` (the linear part) and translation `t`.
#[derive(Clone, Copy, Debug)]
struct Affine {
    x: Vec3,
    y: Vec3,
    z: Vec3,
    t: Vec3,
}

impl Affine {
    const IDENTITY: Affine = Affine {
        x: Vec3::X,
        y: Vec3::Y,
        z: Vec3::Z,
        t: Vec3::ZERO,
    };

    fn vector(&self, v: Vec3) -> Vec3 {
        self.x * v.x + self.y * v.y + self.z * v.z
    }

    fn point(&self, p: Vec3) -> Vec3 {
        self.vector(p) + self.t
    }

    /// `self · o`: `o` applied first.
    fn then_local(&self, o: &Affine) -> Affine {
        Affine {
            x: self.vector(o.x),
            y: self.vector(o.y),
            z: self.vector(o.z),
            t: self.point(o.t),
        }
    }

    fn determinant(&self) -> f64 {
        self.x.dot(self.y.cross(self.z))
    }

    fn is_finite(&self) -> bool {
        self.x.is_finite() && self.y.is_finite() && self.z.is_finite() && self.t.is_finite()
    }
}

fn vec3_f32(v: [f32; 3]) -> Vec3 {
    Vec3::new(f64::from(v[0]), f64::from(v[1]), f64::from(v[2]))
}

/// A node's local transform: its `matrix`, else translation · rotation · scale.
fn node_transform(node: &json::Node, index: usize, file: &str) -> Result<Affine> {
    let bad =
        |what: &str| parse_error(file, format!("node {} has {what}", node_label(node, index)));
    if let Some(m) = node.matrix {
        if m.iter().any(|v| !v.is_finite()) {
            return Err(bad("a non-finite number in its matrix"));
        }
        let col = |c: usize| vec3_f32([m[4 * c], m[4 * c + 1], m[4 * c + 2]]);
        return Ok(Affine {
            x: col(0),
            y: col(1),
            z: col(2),
            t: col(3),
        });
    }
    let t = node.translation.map_or(Vec3::ZERO, vec3_f32);
    let s = node.scale.map_or(Vec3::ONE, vec3_f32);
    let [qx, qy, qz, qw] = node
        .rotation
        .map_or([0.0, 0.0, 0.0, 1.0], |r| r.0)
        .map(f64::from);
    if !(t.is_finite() && s.is_finite() && [qx, qy, qz, qw].iter().all(|v| v.is_finite())) {
        return Err(bad("a non-finite translation, rotation or scale"));
    }
    let norm = (qx * qx + qy * qy + qz * qz + qw * qw).sqrt();
    if !(norm > 1e-12 && norm.is_finite()) {
        return Err(bad("a zero rotation quaternion"));
    }
    let (x, y, z, w) = (qx / norm, qy / norm, qz / norm, qw / norm);
    let rx = Vec3::new(
        1.0 - 2.0 * (y * y + z * z),
        2.0 * (x * y + w * z),
        2.0 * (x * z - w * y),
    );
    let ry = Vec3::new(
        2.0 * (x * y - w * z),
        1.0 - 2.0 * (x * x + z * z),
        2.0 * (y * z + w * x),
    );
    let rz = Vec3::new(
        2.0 * (x * z + w * y),
        2.0 * (y * z - w * x),
        1.0 - 2.0 * (x * x + y * y),
    );
    Ok(Affine {
        x: rx * s.x,
        y: ry * s.y,
        z: rz * s.z,
        t,
    })
}

// ---------------------------------------------------------------------------------------
// The loader.

/// Unique names: the first use of a name is kept, later ones get `.2`, `.3`...
#[derive(Default)]
struct Names {
    taken: HashSet<String>,
    next_suffix: HashMap<String, u64>,
}

impl Names {
    fn unique(&mut self, base: &str) -> String {
        if self.taken.insert(base.to_owned()) {
            return base.to_owned();
        }
        let next = self.next_suffix.entry(base.to_owned()).or_insert(2);
        loop {
            let candidate = format!("{base}.{next}");
            *next += 1;
            if self.taken.insert(candidate.clone()) {
                return candidate;
            }
        }
    }
}

/// Where a buffer's or image's bytes come from.
enum UriSource {
    /// Decoded from a `data:` URI.
    Data(Vec<u8>),
    /// A relative path, for `read`.
    File(String),
}

/// How to read the elements of an accessor or sparse block from a buffer view.
#[derive(Clone, Copy)]
struct Layout {
    /// Byte offset of the first element within the view.
    offset: u64,
    /// Number of elements.
    count: u64,
    component: ComponentType,
    /// Components per element.
    multiplicity: usize,
    normalized: bool,
    /// Use the view's `byteStride` (accessor data); otherwise elements are tightly packed.
    strided: bool,
}

/// One-time warnings.
#[derive(Clone, Copy, PartialEq, Eq, Hash)]
enum Once {
    DefaultMaterial,
    Emission,
    Metallic,
    Skin,
    Morph,
    NonAffine,
    EmissiveTexture,
}

struct Loader<'a, 'r> {
    root: &'a json::Root,
    file: &'a str,
    bin: Option<&'a [u8]>,
    /// The file's folder, and whether URIs may leave the root.
    options: &'a GltfOptions,
    read: &'r mut dyn FnMut(&str) -> Result<Vec<u8>, String>,
    /// Loaded buffers, each truncated to its `byteLength`.
    buffers: Vec<Option<Cow<'a, [u8]>>>,
    desc: SceneDesc,
    /// glTF material index → index in `desc.materials`.
    materials: HashMap<usize, u32>,
    default_material: Option<u32>,
    /// Image index → its average linear colour (`None`: could not be decoded, warned).
    textures: HashMap<usize, Option<Rgb>>,
    object_names: Names,
    camera_names: Names,
    /// (node, POSITION accessor) → index of its first vertex in `desc.positions`.
    vertex_cache: HashMap<(usize, usize), (u32, usize)>,
    warned: HashSet<Once>,
    /// Degenerate triangles dropped.
    degenerate: usize,
    /// Faces in `desc.objects`.
    face_count: usize,
}

impl<'a> Loader<'a, '_> {
    fn error(&self, message: impl Into<String>) -> Error {
        parse_error(self.file, message)
    }

    fn warn(&mut self, message: impl Into<String>) {
        self.desc.warnings.push(Warning {
            message: message.into(),
            location: Some(loc(self.file)),
        });
    }

    fn warn_once(&mut self, key: Once, message: impl Into<String>) {
        if self.warned.insert(key) {
            self.warn(message);
        }
    }

    // ---- Scene graph.

    fn traverse(&mut self) -> Result<()> {
        let root = self.root;
        // Absurd sizes are rejected up front, used or not.
        for (index, buffer) in root.buffers.iter().enumerate() {
            let declared = buffer.byte_length.0;
            if declared > MAX_BUFFER_BYTES {
                return Err(self.error(format!(
                    "buffer {index} declares {declared} bytes; buffers of more than \
                     {MAX_BUFFER_BYTES} bytes are not supported"
                )));
            }
        }
        let roots: Vec<usize> = match root.scene {
            Some(scene) => {
                let Some(s) = root.scenes.get(scene.value()) else {
                    return Err(self.error(format!(
                        "the default scene {} does not exist (the file has {} scenes)",
                        scene.value(),
                        root.scenes.len()
                    )));
                };
                s.nodes.iter().map(|n| n.value()).collect()
            }
            None => {
                let mut is_child = vec![false; root.nodes.len()];
                for node in &root.nodes {
                    for child in node.children.iter().flatten() {
                        if let Some(flag) = is_child.get_mut(child.value()) {
                            *flag = true;
                        }
                    }
                }
                (0..root.nodes.len())
                    .filter(|&i| !is_child.get(i).copied().unwrap_or(true))
                    .collect()
            }
        };
        let mut visited = vec![false; root.nodes.len()];
        let mut stack: Vec<(usize, Affine)> =
            roots.iter().rev().map(|&n| (n, Affine::IDENTITY)).collect();
        while let Some((index, parent)) = stack.pop() {
            let Some(node) = root.nodes.get(index) else {
                return Err(self.error(format!(
                    "node {index} does not exist (the file has {} nodes)",
                    root.nodes.len()
                )));
            };
            match visited.get_mut(index) {
                Some(seen) if !*seen => *seen = true,
                _ => {
                    return Err(self.error(format!(
                        "node {} is reached more than once: glTF node hierarchies must be \
                         trees (each node has at most one parent, no cycles)",
                        node_label(node, index)
                    )))
                }
            }
            if let Some(m) = node.matrix {
                if [m[3], m[7], m[11], m[15]] != [0.0, 0.0, 0.0, 1.0] {
                    self.warn_once(
                        Once::NonAffine,
                        format!(
                            "node {} has a projective matrix; its last row is ignored",
                            node_label(node, index)
                        ),
                    );
                }
            }
            let world = parent.then_local(&node_transform(node, index, self.file)?);
            if !world.is_finite() {
                return Err(self.error(format!(
                    "node {}: the composed transform overflows",
                    node_label(node, index)
                )));
            }
            if node.skin.is_some() {
                self.warn_once(
                    Once::Skin,
                    "skinning is ignored: skinned meshes are placed by their node transform \
                     in their rest pose",
                );
            }
            if let Some(mesh) = node.mesh {
                self.mesh_instance(index, node, mesh.value(), &world)?;
            }
            if let Some(camera) = node.camera {
                self.camera(index, node, camera.value(), &world)?;
            }
            for child in node.children.iter().flatten().rev() {
                stack.push((child.value(), world));
            }
        }
        Ok(())
    }

    fn mesh_instance(
        &mut self,
        node_index: usize,
        node: &json::Node,
        mesh_index: usize,
        world: &Affine,
    ) -> Result<()> {
        let root = self.root;
        let Some(mesh) = root.meshes.get(mesh_index) else {
            return Err(self.error(format!(
                "node {} refers to mesh {mesh_index}, which does not exist (the file has {} \
                 meshes)",
                node_label(node, node_index),
                root.meshes.len()
            )));
        };
        let base_name = non_empty(&node.name)
            .or_else(|| non_empty(&mesh.name))
            .map_or_else(|| format!("node{node_index}"), str::to_owned);
        let mirrored = world.determinant() < 0.0;
        let mut faces: Vec<FaceDesc> = Vec::new();
        for (pi, primitive) in mesh.primitives.iter().enumerate() {
            let what = format!("{} primitive {pi}", mesh_label(mesh, mesh_index));
            let mode = match primitive.mode {
                Checked::Valid(mode) => mode,
                Checked::Invalid => {
                    return Err(self.error(format!("{what} has an invalid mode")));
                }
            };
            let mode_name = match mode {
                Mode::Triangles | Mode::TriangleStrip | Mode::TriangleFan => None,
                Mode::Points => Some("POINTS"),
                Mode::Lines => Some("LINES"),
                Mode::LineLoop => Some("LINE_LOOP"),
                Mode::LineStrip => Some("LINE_STRIP"),
            };
            if let Some(name) = mode_name {
                return Err(self.error(format!(
                    "{what} uses mode {name}; only triangles are supported"
                )));
            }
            if primitive.targets.as_ref().is_some_and(|t| !t.is_empty()) {
                self.warn_once(
                    Once::Morph,
                    "morph targets are ignored: meshes are read in their base shape",
                );
            }
            let Some(position) = primitive
                .attributes
                .get(&Checked::Valid(Semantic::Positions))
            else {
                return Err(self.error(format!("{what} has no POSITION attribute")));
            };
            let (base, count) = self.vertices(node_index, position.value(), world, &what)?;
            let indices: Vec<u32> = match primitive.indices {
                Some(accessor) => {
                    let values = self.read_accessor(
                        accessor.value(),
                        &format!("{what} indices"),
                        AccessorType::Scalar,
                        &[ComponentType::U8, ComponentType::U16, ComponentType::U32],
                        false,
                    )?;
                    let mut out = Vec::with_capacity(values.len());
                    for v in values {
                        // Integer components convert to f64 exactly.
                        let i = v as u64;
                        if i >= count as u64 {
                            return Err(self.error(format!(
                                "{what}: vertex index {i} is out of range (its POSITION \
                                 accessor has {count} vertices)"
                            )));
                        }
                        out.push(i as u32);
                    }
                    out
                }
                None => (0..count as u32).collect(),
            };
            let (triangles, leftover) = assemble(mode, &indices);
            if leftover > 0 {
                self.warn(format!(
                    "{what}: {} indices is not a multiple of 3; the last {leftover} are \
                     ignored",
                    indices.len()
                ));
            }
            if self.face_count + faces.len() + triangles.len() > MAX_FACES {
                return Err(self.error(format!(
                    "the scene is too large: more than {MAX_FACES} triangles"
                )));
            }
            let material = self.material(primitive.material.map(|m| m.value()), &what)?;
            faces.reserve(triangles.len());
            for [a, b, c] in triangles {
                let [a, b, c] = [a, b, c].map(|i| base + i);
                if a == b || b == c || a == c || self.is_degenerate([a, b, c]) {
                    self.degenerate += 1;
                    continue;
                }
                let vertices = if mirrored {
                    vec![a, c, b]
                } else {
                    vec![a, b, c]
                };
                faces.push(FaceDesc {
                    vertices,
                    material,
                    source: loc(self.file),
                });
            }
        }
        if !faces.is_empty() {
            self.face_count += faces.len();
            let name = self.object_names.unique(&base_name);
            self.desc.objects.push(ObjectDesc { name, faces });
        }
        Ok(())
    }

    /// True when a triangle would be rejected by `Scene::build` as degenerate.
    fn is_degenerate(&self, t: [u32; 3]) -> bool {
        let p = |i: u32| self.desc.positions.get(i as usize).copied();
        let (Some(a), Some(b), Some(c)) = (p(t[0]), p(t[1]), p(t[2])) else {
            return true;
        };
        let size = a.distance(b).max(a.distance(c));
        let area = 0.5 * (b - a).cross(c - a).length();
        area.is_nan() || area <= 1e-12 * size * size || size == 0.0
    }

    /// The world-space vertices of a POSITION accessor under a node: the index of the first
    /// in `desc.positions`, and their count.
    fn vertices(
        &mut self,
        node_index: usize,
        accessor: usize,
        world: &Affine,
        what: &str,
    ) -> Result<(u32, usize)> {
        if let Some(&cached) = self.vertex_cache.get(&(node_index, accessor)) {
            return Ok(cached);
        }
        let values = self.read_accessor(
            accessor,
            &format!("{what} POSITION"),
            AccessorType::Vec3,
            &[
                ComponentType::F32,
                ComponentType::I8,
                ComponentType::U8,
                ComponentType::I16,
                ComponentType::U16,
                ComponentType::U32,
            ],
            true,
        )?;
        let count = values.len() / 3;
        let start = self.desc.positions.len();
        if start + count > MAX_VERTICES {
            return Err(self.error(format!(
                "the scene is too large: more than {MAX_VERTICES} vertices"
            )));
        }
        self.desc.positions.reserve(count);
        for xyz in values.chunks_exact(3) {
            let p = Vec3::new(xyz[0], xyz[1], xyz[2]);
            if !p.is_finite() {
                return Err(self.error(format!(
                    "{what}: accessor {accessor} holds a non-finite position {p}"
                )));
            }
            let q = world.point(p);
            if !q.is_finite() {
                return Err(self.error(format!(
                    "{what}: position {p} overflows when transformed to world space"
                )));
            }
            self.desc.positions.push(q);
        }
        let entry = (start as u32, count);
        self.vertex_cache.insert((node_index, accessor), entry);
        Ok(entry)
    }

    fn camera(
        &mut self,
        node_index: usize,
        node: &json::Node,
        camera_index: usize,
        world: &Affine,
    ) -> Result<()> {
        let root = self.root;
        let Some(camera) = root.cameras.get(camera_index) else {
            return Err(self.error(format!(
                "node {} refers to camera {camera_index}, which does not exist (the file \
                 has {} cameras)",
                node_label(node, node_index),
                root.cameras.len()
            )));
        };
        let label = match non_empty(&camera.name) {
            Some(name) => show(name),
            None => camera_index.to_string(),
        };
        let Some(perspective) = camera.perspective.as_ref() else {
            self.warn(format!(
                "camera {label} is not a perspective camera; it is ignored"
            ));
            return Ok(());
        };
        let yfov = f64::from(perspective.yfov);
        if !(yfov > 0.0 && yfov < std::f64::consts::PI) {
            self.warn(format!(
                "camera {label} has yfov {yfov}, outside (0, π) radians; it is ignored"
            ));
            return Ok(());
        }
        let aspect = match perspective.aspect_ratio.map(f64::from) {
            Some(a) if a.is_finite() && a > 0.0 => a,
            other => {
                self.warn(format!(
                    "camera {label} has {}; assuming 1 (horizontal field of view = vertical)",
                    match other {
                        Some(a) => format!("an invalid aspectRatio {a}"),
                        None => "no aspectRatio".to_owned(),
                    }
                ));
                1.0
            }
        };
        let fov_degrees = (2.0 * ((yfov / 2.0).tan() * aspect).atan()).to_degrees();
        let eye = world.point(Vec3::ZERO);
        let forward = world.vector(Vec3::NEG_Z);
        let up = world.vector(Vec3::Y);
        let (fl, ul) = (forward.length(), up.length());
        if !(fl > 0.0 && ul > 0.0 && fl.is_finite() && ul.is_finite())
            || forward.cross(up).length() <= 1e-9 * fl * ul
        {
            self.warn(format!(
                "camera {label} at node {}: its transform collapses the view direction; it \
                 is ignored",
                node_label(node, node_index)
            ));
            return Ok(());
        }
        let base = non_empty(&camera.name)
            .or_else(|| non_empty(&node.name))
            .map_or_else(|| format!("camera{camera_index}"), str::to_owned);
        let name = self.camera_names.unique(&base);
        self.desc.cameras.push(CameraDesc {
            name,
            eye,
            target: eye + forward / fl,
            up: up / ul,
            fov_degrees,
        });
        Ok(())
    }

    // ---- Materials.

    fn material(&mut self, index: Option<usize>, what: &str) -> Result<u32> {
        let Some(index) = index else {
            if let Some(m) = self.default_material {
                return Ok(m);
            }
            self.warn_once(
                Once::DefaultMaterial,
                format!(
                    "primitives without a material use the default material \
                     ({DEFAULT_REFLECTANCE} grey)"
                ),
            );
            let m = self.push_material(MaterialDesc {
                name: DEFAULT_MATERIAL_NAME.to_owned(),
                reflectance: Rgb::splat(DEFAULT_REFLECTANCE),
                emission: Rgb::ZERO,
                two_sided: false,
                source: loc(self.file),
                specular: Default::default(),
            })?;
            self.default_material = Some(m);
            return Ok(m);
        };
        if let Some(&m) = self.materials.get(&index) {
            return Ok(m);
        }
        let root = self.root;
        let Some(material) = root.materials.get(index) else {
            return Err(self.error(format!(
                "{what} refers to material {index}, which does not exist (the file has {} \
                 materials)",
                root.materials.len()
            )));
        };
        let name =
            non_empty(&material.name).map_or_else(|| format!("material{index}"), str::to_owned);
        let label = show(&name);
        let pbr = &material.pbr_metallic_roughness;
        let [r, g, b, _alpha] = pbr.base_color_factor.0.map(f64::from);
        let mut reflectance = Rgb::new(r, g, b);
        let emissive = vec3_f32(material.emissive_factor.0);
        let strength = material
            .extensions
            .as_ref()
            .and_then(|e| e.emissive_strength.as_ref())
            .map_or(1.0, |s| f64::from(s.emissive_strength.0));
        let mut emission = Rgb::new(emissive.x, emissive.y, emissive.z) * strength;
        let check = |value: Rgb, field: &str| {
            if value.is_finite() && value.min_channel() >= 0.0 {
                Ok(())
            } else {
                Err(parse_error(
                    self.file,
                    format!(
                        "material {label}: {field} ({}, {}, {}) must be finite and not \
                         negative",
                        value.0[0], value.0[1], value.0[2]
                    ),
                ))
            }
        };
        check(reflectance, "baseColorFactor")?;
        check(emission, "emissiveFactor × emissiveStrength")?;
        if let Some(info) = &pbr.base_color_texture {
            if let Some(average) =
                self.texture_average(info.index.value(), &label, "baseColorTexture")?
            {
                reflectance = reflectance.mul_rgb(average);
            }
        }
        if let Some(info) = &material.emissive_texture {
            if !emission.is_zero() {
                if let Some(average) =
                    self.texture_average(info.index.value(), &label, "emissiveTexture")?
                {
                    emission = emission.mul_rgb(average);
                    self.warn_once(
                        Once::EmissiveTexture,
                        "emissive textures are averaged: each material emits uniformly",
                    );
                }
            }
        }
        if !emission.is_zero() {
            self.warn_once(
                Once::Emission,
                format!(
                    "glTF emission has no physical unit: emissiveFactor × \
                     KHR_materials_emissive_strength is read directly as emitted radiance in \
                     W/(m² sr) per channel (material {label} emits ({}, {}, {}) W/(m² sr)); \
                     scale the emissive strength to set real light levels",
                    emission.0[0], emission.0[1], emission.0[2]
                ),
            );
        }
        if pbr.metallic_factor.0 > 0.0 {
            self.warn_once(
                Once::Metallic,
                format!(
                    "material {label} is metallic (metallicFactor {}); metallic and \
                     roughness are ignored and materials are treated as diffuse with their \
                     base colour",
                    pbr.metallic_factor.0
                ),
            );
        }
        let m = self.push_material(MaterialDesc {
            name,
            reflectance,
            emission,
            two_sided: material.double_sided,
            source: loc(self.file),
            specular: Default::default(),
        })?;
        self.materials.insert(index, m);
        Ok(m)
    }

    fn push_material(&mut self, m: MaterialDesc) -> Result<u32> {
        let index = u32::try_from(self.desc.materials.len())
            .map_err(|_| self.error("too many materials"))?;
        self.desc.materials.push(m);
        Ok(index)
    }

    /// The average linear colour of a texture's image, or `None` (with a warning) when it
    /// cannot be read or decoded.
    fn texture_average(
        &mut self,
        texture_index: usize,
        material: &str,
        slot: &str,
    ) -> Result<Option<Rgb>> {
        let root = self.root;
        let Some(texture) = root.textures.get(texture_index) else {
            return Err(self.error(format!(
                "material {material}: {slot} refers to texture {texture_index}, which does \
                 not exist (the file has {} textures)",
                root.textures.len()
            )));
        };
        let image_index = texture.source.value();
        if let Some(&cached) = self.textures.get(&image_index) {
            return Ok(cached);
        }
        let Some(image) = root.images.get(image_index) else {
            return Err(self.error(format!(
                "texture {texture_index} refers to image {image_index}, which does not exist \
                 (the file has {} images)",
                root.images.len()
            )));
        };
        let label = match non_empty(&image.name).or(image
            .uri
            .as_deref()
            .filter(|u| !u.get(..5).is_some_and(|s| s.eq_ignore_ascii_case("data:"))))
        {
            Some(name) => format!("image {image_index} {}", show(name)),
            None => format!("image {image_index}"),
        };
        let bytes: Result<Vec<u8>, String> = match (&image.uri, image.buffer_view) {
            (Some(uri), _) => match self.resolve_uri(uri, &label)? {
                UriSource::Data(data) => Ok(data),
                UriSource::File(path) => (self.read)(&path),
            },
            (None, Some(view)) => Ok(self.view(view.value(), &label)?.0.to_vec()),
            (None, None) => Err("it has neither a uri nor a bufferView".to_owned()),
        };
        let average = match bytes {
            Err(reason) => Err(format!("cannot be read: {reason}")),
            Ok(bytes) => {
                if let Some(format) = crate::texture::format_of(&bytes) {
                    crate::texture::average_linear(&bytes, false).map_err(|e| {
                        format!("is not a readable {}: {e}", crate::texture::name_of(format))
                    })
                } else {
                    let mime = image.mime_type.as_ref().map(|m| m.0.as_str());
                    Err(format!(
                        "is not a PNG, JPEG or EXR{}",
                        mime.map_or(String::new(), |m| format!(" (its type is {})", show(m)))
                    ))
                }
            }
        };
        let result = match average {
            Ok(rgb) => Some(rgb),
            Err(reason) => {
                self.warn(format!(
                    "material {material}: {slot} {label} {reason}; the material uses its \
                     factor alone"
                ));
                None
            }
        };
        self.textures.insert(image_index, result);
        Ok(result)
    }

    // ---- Data.

    /// Where a URI's bytes come from: decoded `data:` or a checked relative path.
    fn resolve_uri(&self, uri: &str, what: &str) -> Result<UriSource> {
        if uri
            .get(..5)
            .is_some_and(|s| s.eq_ignore_ascii_case("data:"))
        {
            return decode_data_uri(uri)
                .map(UriSource::Data)
                .map_err(|e| self.error(format!("{what}: invalid data: URI: {e}")));
        }
        relative_path(uri, self.options)
            .map(UriSource::File)
            .map_err(|e| self.error(format!("{what}: uri {}: {e}", show(uri))))
    }

    /// A buffer's bytes, loaded on first use, truncated to its `byteLength`.
    fn buffer(&mut self, index: usize) -> Result<&[u8]> {
        let root = self.root;
        let Some(buffer) = root.buffers.get(index) else {
            return Err(self.error(format!(
                "buffer {index} does not exist (the file has {} buffers)",
                root.buffers.len()
            )));
        };
        let declared = buffer.byte_length.0;
        let label = match non_empty(&buffer.name) {
            Some(name) => format!("buffer {index} {}", show(name)),
            None => format!("buffer {index}"),
        };
        if declared > MAX_BUFFER_BYTES {
            return Err(self.error(format!(
                "{label} declares {declared} bytes; buffers of more than {MAX_BUFFER_BYTES} \
                 bytes are not supported"
            )));
        }
        let loaded = self.buffers.get(index).is_some_and(Option::is_some);
        if !loaded {
            let data: Cow<'a, [u8]> = match &buffer.uri {
                None => match self.bin {
                    Some(bin) if index == 0 => Cow::Borrowed(bin),
                    _ => {
                        return Err(self.error(format!(
                            "{label} has no uri{}",
                            if self.bin.is_some() {
                                " (only buffer 0 may refer to the BIN chunk)"
                            } else {
                                " and the file has no BIN chunk"
                            }
                        )))
                    }
                },
                Some(uri) => match self.resolve_uri(uri, &label)? {
                    UriSource::Data(data) => Cow::Owned(data),
                    UriSource::File(path) => match (self.read)(&path) {
                        Ok(data) => Cow::Owned(data),
                        Err(reason) => {
                            return Err(self.error(format!(
                                "cannot read {label} from {}: {reason}",
                                show(&path)
                            )))
                        }
                    },
                },
            };
            if (data.len() as u64) < declared {
                return Err(self.error(format!(
                    "{label} declares {declared} bytes but its data has only {}",
                    data.len()
                )));
            }
            if let Some(slot) = self.buffers.get_mut(index) {
                *slot = Some(data);
            }
        }
        let data = self.buffers.get(index).and_then(Option::as_deref);
        Ok(data
            .and_then(|d| d.get(..declared as usize))
            .unwrap_or_default())
    }

    /// A buffer view's bytes and its `byteStride`, checked against its buffer.
    fn view(&mut self, index: usize, what: &str) -> Result<(&[u8], Option<usize>)> {
        let root = self.root;
        let file = self.file;
        let Some(view) = root.buffer_views.get(index) else {
            return Err(self.error(format!(
                "{what} refers to buffer view {index}, which does not exist (the file has {} \
                 buffer views)",
                root.buffer_views.len()
            )));
        };
        let offset = view.byte_offset.map_or(0, |o| o.0);
        let length = view.byte_length.0;
        let buffer_index = view.buffer.value();
        let data = self.buffer(buffer_index)?;
        let range = offset
            .checked_add(length)
            .filter(|&end| end <= data.len() as u64)
            .and_then(|end| data.get(offset as usize..end as usize));
        match range {
            Some(bytes) => Ok((bytes, view.byte_stride.map(|s| s.0))),
            None => Err(parse_error(
                file,
                format!(
                    "buffer view {index} (offset {offset}, length {length}) lies outside \
                     buffer {buffer_index} ({} bytes)",
                    data.len()
                ),
            )),
        }
    }

    /// The components of an accessor, flattened (`count × multiplicity` values), converted
    /// to f64 (normalized integers mapped to [0, 1] or [−1, 1] when `allow_normalized`).
    fn read_accessor(
        &mut self,
        index: usize,
        what: &str,
        expected: AccessorType,
        components: &[ComponentType],
        allow_normalized: bool,
    ) -> Result<Vec<f64>> {
        let root = self.root;
        let Some(accessor) = root.accessors.get(index) else {
            return Err(self.error(format!(
                "{what} refers to accessor {index}, which does not exist (the file has {} \
                 accessors)",
                root.accessors.len()
            )));
        };
        let label = format!("accessor {index} ({what})");
        let Checked::Valid(ty) = accessor.type_ else {
            return Err(self.error(format!("{label} has an invalid type")));
        };
        if ty != expected {
            return Err(self.error(format!(
                "{label} has type {}, expected {}",
                type_name(ty),
                type_name(expected)
            )));
        }
        let component = match accessor.component_type {
            Checked::Valid(c) if components.contains(&c.0) => c.0,
            Checked::Valid(c) => {
                return Err(self.error(format!(
                    "{label} has component type {}, which is not allowed here",
                    component_name(c.0)
                )))
            }
            Checked::Invalid => {
                return Err(self.error(format!("{label} has an invalid component type")))
            }
        };
        let layout = Layout {
            offset: accessor.byte_offset.map_or(0, |o| o.0),
            count: accessor.count.0,
            component,
            multiplicity: ty.multiplicity(),
            normalized: allow_normalized && accessor.normalized,
            strided: true,
        };
        let mut values = match accessor.buffer_view {
            Some(view) => self.read_elements(view.value(), layout, &label)?,
            None => {
                if layout.count > MAX_UNBACKED_ELEMENTS {
                    return Err(self.error(format!(
                        "{label} declares {} elements without a buffer view; at most \
                         {MAX_UNBACKED_ELEMENTS} are supported",
                        layout.count
                    )));
                }
                vec![0.0; layout.count as usize * layout.multiplicity]
            }
        };
        if let Some(sparse) = &accessor.sparse {
            let count = sparse.count.0;
            if count > layout.count {
                return Err(self.error(format!(
                    "{label}: its sparse count {count} exceeds its count {}",
                    layout.count
                )));
            }
            let index_component = match sparse.indices.component_type {
                Checked::Valid(c) => c.0,
                Checked::Invalid => {
                    return Err(self.error(format!(
                        "{label}: its sparse indices have an invalid component type"
                    )))
                }
            };
            let indices = self.read_elements(
                sparse.indices.buffer_view.value(),
                Layout {
                    offset: sparse.indices.byte_offset.0,
                    count,
                    component: index_component,
                    multiplicity: 1,
                    normalized: false,
                    strided: false,
                },
                &format!("{label} sparse indices"),
            )?;
            let replacements = self.read_elements(
                sparse.values.buffer_view.value(),
                Layout {
                    offset: sparse.values.byte_offset.0,
                    count,
                    strided: false,
                    ..layout
                },
                &format!("{label} sparse values"),
            )?;
            let m = layout.multiplicity;
            for (i, &target) in indices.iter().enumerate() {
                let target = target as usize;
                let slot = target
                    .checked_mul(m)
                    .and_then(|start| values.get_mut(start..start.checked_add(m)?));
                let new = replacements.get(i * m..(i + 1) * m);
                match (slot, new) {
                    (Some(slot), Some(new)) => slot.copy_from_slice(new),
                    _ => {
                        return Err(self.error(format!(
                            "{label}: sparse index {target} is out of range (count {})",
                            layout.count
                        )))
                    }
                }
            }
        }
        Ok(values)
    }

    /// Reads `layout.count` elements from a buffer view, every range checked first.
    fn read_elements(&mut self, view_index: usize, layout: Layout, what: &str) -> Result<Vec<f64>> {
        let file = self.file;
        let size = component_size(layout.component);
        let element = size * layout.multiplicity;
        let (data, view_stride) = self.view(view_index, what)?;
        let stride = match view_stride {
            Some(s) if layout.strided => s,
            _ => element,
        };
        if stride < element {
            return Err(parse_error(
                file,
                format!(
                    "{what}: buffer view {view_index} has byteStride {stride}, less than the \
                     {element}-byte element"
                ),
            ));
        }
        if layout.count == 0 {
            return Ok(Vec::new());
        }
        let needed = (layout.count - 1)
            .checked_mul(stride as u64)
            .and_then(|n| n.checked_add(element as u64))
            .and_then(|n| n.checked_add(layout.offset));
        if needed.is_none_or(|n| n > data.len() as u64) {
            return Err(parse_error(
                file,
                format!(
                    "{what}: {} elements of {element} bytes (stride {stride}) at offset {} do \
                     not fit in buffer view {view_index} ({} bytes)",
                    layout.count,
                    layout.offset,
                    data.len()
                ),
            ));
        }
        let count = layout.count as usize;
        let mut values = Vec::with_capacity(count * layout.multiplicity);
        for i in 0..count {
            let at = layout.offset as usize + i * stride;
            for c in 0..layout.multiplicity {
                let Some(v) = component(data, at + c * size, layout.component, layout.normalized)
                else {
                    return Err(parse_error(file, format!("{what}: data out of range")));
                };
                values.push(v);
            }
        }
        Ok(values)
    }
}

// ---------------------------------------------------------------------------------------
// Helpers.

/// Turns an index list into triangles; also returns how many trailing indices were unused.
fn assemble(mode: Mode, indices: &[u32]) -> (Vec<[u32; 3]>, usize) {
    let n = indices.len();
    let at = |i: usize| indices.get(i).copied().unwrap_or(0);
    match mode {
        Mode::TriangleStrip => {
            let t = (0..n.saturating_sub(2))
                .map(|i| {
                    if i % 2 == 0 {
                        [at(i), at(i + 1), at(i + 2)]
                    } else {
                        [at(i + 1), at(i), at(i + 2)]
                    }
                })
                .collect();
            (t, 0)
        }
        Mode::TriangleFan => {
            let t = (1..n.saturating_sub(1))
                .map(|i| [at(i), at(i + 1), at(0)])
                .collect();
            (t, 0)
        }
        _ => (
            indices
                .chunks_exact(3)
                .map(|c| [c[0], c[1], c[2]])
                .collect(),
            n % 3,
        ),
    }
}

fn component_size(c: ComponentType) -> usize {
    match c {
        ComponentType::I8 | ComponentType::U8 => 1,
        ComponentType::I16 | ComponentType::U16 => 2,
        ComponentType::U32 | ComponentType::F32 => 4,
    }
}

/// One component at byte `at` of `data`, little-endian.
fn component(data: &[u8], at: usize, c: ComponentType, normalized: bool) -> Option<f64> {
    fn bytes<const N: usize>(data: &[u8], at: usize) -> Option<[u8; N]> {
        data.get(at..at.checked_add(N)?)?.try_into().ok()
    }
    Some(match c {
        ComponentType::I8 => {
            let v = f64::from(i8::from_le_bytes(bytes(data, at)?));
            if normalized {
                (v / 127.0).max(-1.0)
            } else {
                v
            }
        }
        ComponentType::U8 => {
            let v = f64::from(u8::from_le_bytes(bytes(data, at)?));
            if normalized {
                v / 255.0
            } else {
                v
            }
        }
        ComponentType::I16 => {
            let v = f64::from(i16::from_le_bytes(bytes(data, at)?));
            if normalized {
                (v / 32767.0).max(-1.0)
            } else {
                v
            }
        }
        ComponentType::U16 => {
            let v = f64::from(u16::from_le_bytes(bytes(data, at)?));
            if normalized {
                v / 65535.0
            } else {
                v
            }
        }
        ComponentType::U32 => {
            let v = f64::from(u32::from_le_bytes(bytes(data, at)?));
            if normalized {
                v / 4_294_967_295.0
            } else {
                v
            }
        }
        ComponentType::F32 => f64::from(f32::from_le_bytes(bytes(data, at)?)),
    })
}

fn type_name(t: AccessorType) -> &'static str {
    match t {
        AccessorType::Scalar => "SCALAR",
        AccessorType::Vec2 => "VEC2",
        AccessorType::Vec3 => "VEC3",
        AccessorType::Vec4 => "VEC4",
        AccessorType::Mat2 => "MAT2",
        AccessorType::Mat3 => "MAT3",
        AccessorType::Mat4 => "MAT4",
    }
}

fn component_name(c: ComponentType) -> &'static str {
    match c {
        ComponentType::I8 => "BYTE",
        ComponentType::U8 => "UNSIGNED_BYTE",
        ComponentType::I16 => "SHORT",
        ComponentType::U16 => "UNSIGNED_SHORT",
        ComponentType::U32 => "UNSIGNED_INT",
        ComponentType::F32 => "FLOAT",
    }
}

/// Decodes a `data:[<type>][;base64],<data>` URI.
fn decode_data_uri(uri: &str) -> std::result::Result<Vec<u8>, String> {
    let rest = uri.get(5..).unwrap_or_default();
    let Some((header, data)) = rest.split_once(',') else {
        return Err("no ',' separates the header from the data".to_owned());
    };
    if header
        .rsplit(';')
        .next()
        .is_some_and(|p| p.eq_ignore_ascii_case("base64"))
    {
        decode_base64(data)
    } else {
        Ok(percent_decode(data))
    }
}

/// Standard or URL-safe base64, padding optional, ASCII whitespace ignored.
fn decode_base64(text: &str) -> std::result::Result<Vec<u8>, String> {
    let mut out = Vec::with_capacity(text.len() / 4 * 3 + 3);
    let mut acc = 0u32;
    let mut bits = 0u32;
    let mut padding = 0usize;
    for (i, ch) in text.bytes().enumerate() {
        let v = match ch {
            b'A'..=b'Z' => ch - b'A',
            b'a'..=b'z' => ch - b'a' + 26,
            b'0'..=b'9' => ch - b'0' + 52,
            b'+' | b'-' => 62,
            b'/' | b'_' => 63,
            b'=' => {
                padding += 1;
                continue;
            }
            b' ' | b'\t' | b'\r' | b'\n' => continue,
            _ => {
                return Err(format!(
                    "byte {} at position {i} is not base64",
                    show_bytes(&[ch])
                ))
            }
        };
        if padding > 0 {
            return Err("base64 data continues after '=' padding".to_owned());
        }
        acc = (acc << 6) | u32::from(v);
        bits += 6;
        if bits >= 8 {
            bits -= 8;
            out.push((acc >> bits) as u8);
            acc &= (1 << bits) - 1;
        }
    }
    if bits >= 6 {
        return Err("base64 data has a dangling character".to_owned());
    }
    Ok(out)
}

/// `%XX` sequences decoded; malformed ones kept as they are.
fn percent_decode(text: &str) -> Vec<u8> {
    let bytes = text.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while let Some(&b) = bytes.get(i) {
        let hex = |j: usize| bytes.get(j).and_then(|&c| (c as char).to_digit(16));
        if b == b'%' {
            if let (Some(h), Some(l)) = (hex(i + 1), hex(i + 2)) {
                out.push((h * 16 + l) as u8);
                i += 3;
                continue;
            }
        }
        out.push(b);
        i += 1;
    }
    out
}

/// A URI reference as a path relative to the root, percent-decoded and resolved from the
/// file's folder by [`crate::paths::resolve`].
fn relative_path(uri: &str, options: &GltfOptions) -> std::result::Result<String, String> {
    let end = uri.find(['?', '#']).unwrap_or(uri.len());
    let reference = uri.get(..end).unwrap_or(uri);
    if let Some(colon) = reference.find(':') {
        let scheme = reference.get(..colon).unwrap_or_default();
        let is_scheme = scheme.len() > 1
            && scheme.starts_with(|c: char| c.is_ascii_alphabetic())
            && scheme
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || matches!(c, '+' | '-' | '.'));
        if is_scheme {
            return Err(format!(
                "{}: only relative file paths and data: URIs are supported",
                show(scheme)
            ));
        }
    }
    let path = String::from_utf8(percent_decode(reference))
        .map_err(|_| "the decoded path is not UTF-8".to_owned())?;
    crate::paths::resolve(&options.dir, &path, options.allow_outside_paths)
}

fn non_empty(name: &Option<String>) -> Option<&str> {
    name.as_deref().filter(|n| !n.is_empty())
}

fn node_label(node: &json::Node, index: usize) -> String {
    match non_empty(&node.name) {
        Some(name) => format!("{index} {}", show(name)),
        None => index.to_string(),
    }
}

fn mesh_label(mesh: &json::Mesh, index: usize) -> String {
    match non_empty(&mesh.name) {
        Some(name) => format!("mesh {}", show(name)),
        None => format!("mesh {index}"),
    }
}

fn loc(file: &str) -> SourceLoc {
    SourceLoc {
        file: file.to_owned(),
        line: 0,
    }
}

fn parse_error(file: &str, message: impl Into<String>) -> Error {
    Error::at(ErrorKind::Parse, loc(file), message)
}

/// Raw bytes quoted for a message.
fn show_bytes(bytes: &[u8]) -> String {
    format!("\"{}\"", bytes.escape_ascii())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::texture::srgb_to_linear;
    use serde_json::{json, Value};

    fn b64(bytes: &[u8]) -> String {
        const ALPHABET: &[u8; 64] =
            b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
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
        while json.len() % 4 != 0 {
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
            while self.data.len() % 4 != 0 {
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
    fn parse_with_files(
        doc: &Value,
        files: &[(&str, Vec<u8>)],
    ) -> (Result<SceneDesc>, Vec<String>) {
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
}
