//! What a node brings: its transform (composed with its parents'), its mesh's primitives
//! as faces, and its camera.

use super::loader::{loc, mesh_label, node_label, non_empty, parse_error, Loader, Once};
use super::{json, MAX_FACES, MAX_VERTICES};
use crate::messages::show;
use json::accessor::{ComponentType, Type as AccessorType};
use json::mesh::{Mode, Semantic};
use json::validation::Checked;
use radiosity::scene::{CameraDesc, FaceDesc, ObjectDesc};
use radiosity::{Result, Vec3};

/// An affine transform: columns `x`, `y`, `z` (the linear part) and translation `t`.
#[derive(Clone, Copy, Debug)]
pub(super) struct Affine {
    pub(super) x: Vec3,
    pub(super) y: Vec3,
    pub(super) z: Vec3,
    pub(super) t: Vec3,
}

impl Affine {
    pub(super) const IDENTITY: Affine = Affine {
        x: Vec3::X,
        y: Vec3::Y,
        z: Vec3::Z,
        t: Vec3::ZERO,
    };

    pub(super) fn vector(&self, v: Vec3) -> Vec3 {
        self.x * v.x + self.y * v.y + self.z * v.z
    }

    pub(super) fn point(&self, p: Vec3) -> Vec3 {
        self.vector(p) + self.t
    }

    /// `self · o`: `o` applied first.
    pub(super) fn then_local(&self, o: &Affine) -> Affine {
        Affine {
            x: self.vector(o.x),
            y: self.vector(o.y),
            z: self.vector(o.z),
            t: self.point(o.t),
        }
    }

    pub(super) fn determinant(&self) -> f64 {
        self.x.dot(self.y.cross(self.z))
    }

    pub(super) fn is_finite(&self) -> bool {
        self.x.is_finite() && self.y.is_finite() && self.z.is_finite() && self.t.is_finite()
    }
}

pub(super) fn vec3_f32(v: [f32; 3]) -> Vec3 {
    Vec3::new(f64::from(v[0]), f64::from(v[1]), f64::from(v[2]))
}

/// A node's local transform: its `matrix`, else translation · rotation · scale.
pub(super) fn node_transform(node: &json::Node, index: usize, file: &str) -> Result<Affine> {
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

impl<'a> Loader<'a, '_> {
    pub(super) fn mesh_instance(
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
    pub(super) fn is_degenerate(&self, t: [u32; 3]) -> bool {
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
    pub(super) fn vertices(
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

    pub(super) fn camera(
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
            film_px: None,
        });
        Ok(())
    }
}

/// Turns an index list into triangles; also returns how many trailing indices were unused.
pub(super) fn assemble(mode: Mode, indices: &[u32]) -> (Vec<[u32; 3]>, usize) {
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
