//! The loader's state, the walk over the node hierarchy that drives it, and the small
//! helpers its parts share (located errors and warnings, labels for messages).

use super::nodes::{node_transform, Affine};
use super::{json, GltfOptions, MAX_BUFFER_BYTES};
use crate::messages::show;
use radiosity::scene::{SceneDesc, Warning};
use radiosity::{Error, ErrorKind, Result, Rgb, SourceLoc};
use std::borrow::Cow;
use std::collections::{HashMap, HashSet};

/// Unique names: the first use of a name is kept, later ones get `.2`, `.3`...
#[derive(Default)]
pub(super) struct Names {
    pub(super) taken: HashSet<String>,
    pub(super) next_suffix: HashMap<String, u64>,
}

impl Names {
    pub(super) fn unique(&mut self, base: &str) -> String {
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

/// One-time warnings.
#[derive(Clone, Copy, PartialEq, Eq, Hash)]
pub(super) enum Once {
    DefaultMaterial,
    Emission,
    Metallic,
    Skin,
    Morph,
    NonAffine,
    EmissiveTexture,
}

pub(super) struct Loader<'a, 'r> {
    pub(super) root: &'a json::Root,
    pub(super) file: &'a str,
    pub(super) bin: Option<&'a [u8]>,
    /// The file's folder, and whether URIs may leave the root.
    pub(super) options: &'a GltfOptions,
    pub(super) read: &'r mut dyn FnMut(&str) -> Result<Vec<u8>, String>,
    /// Loaded buffers, each truncated to its `byteLength`.
    pub(super) buffers: Vec<Option<Cow<'a, [u8]>>>,
    pub(super) desc: SceneDesc,
    /// glTF material index → index in `desc.materials`.
    pub(super) materials: HashMap<usize, u32>,
    pub(super) default_material: Option<u32>,
    /// Image index → its average linear colour (`None`: could not be decoded, warned).
    pub(super) textures: HashMap<usize, Option<Rgb>>,
    pub(super) object_names: Names,
    pub(super) camera_names: Names,
    /// (node, POSITION accessor) → index of its first vertex in `desc.positions`.
    pub(super) vertex_cache: HashMap<(usize, usize), (u32, usize)>,
    pub(super) warned: HashSet<Once>,
    /// Degenerate triangles dropped.
    pub(super) degenerate: usize,
    /// Faces in `desc.objects`.
    pub(super) face_count: usize,
}

impl<'a> Loader<'a, '_> {
    pub(super) fn error(&self, message: impl Into<String>) -> Error {
        parse_error(self.file, message)
    }

    pub(super) fn warn(&mut self, message: impl Into<String>) {
        self.desc.warnings.push(Warning {
            message: message.into(),
            location: Some(loc(self.file)),
        });
    }

    pub(super) fn warn_once(&mut self, key: Once, message: impl Into<String>) {
        if self.warned.insert(key) {
            self.warn(message);
        }
    }

    pub(super) fn traverse(&mut self) -> Result<()> {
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
}

pub(super) fn non_empty(name: &Option<String>) -> Option<&str> {
    name.as_deref().filter(|n| !n.is_empty())
}

pub(super) fn node_label(node: &json::Node, index: usize) -> String {
    match non_empty(&node.name) {
        Some(name) => format!("{index} {}", show(name)),
        None => index.to_string(),
    }
}

pub(super) fn mesh_label(mesh: &json::Mesh, index: usize) -> String {
    match non_empty(&mesh.name) {
        Some(name) => format!("mesh {}", show(name)),
        None => format!("mesh {index}"),
    }
}

pub(super) fn loc(file: &str) -> SourceLoc {
    SourceLoc {
        file: file.to_owned(),
        line: 0,
    }
}

pub(super) fn parse_error(file: &str, message: impl Into<String>) -> Error {
    Error::at(ErrorKind::Parse, loc(file), message)
}

/// Raw bytes quoted for a message.
pub(super) fn show_bytes(bytes: &[u8]) -> String {
    format!("\"{}\"", bytes.escape_ascii())
}
