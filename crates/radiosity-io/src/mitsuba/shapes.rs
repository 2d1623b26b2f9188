//! Shapes: the built-in ones (rectangle, cube, disk, sphere) in their local frames, mesh
//! files (OBJ through [`crate::obj`], PLY through [`crate::ply`]), shape groups and
//! instances, each appended to the scene as an object.

use super::loader::{loc, Def, Loader};
use super::properties::{is_bsdf, is_nested, num, Child, Props};
use super::transform::Mat4;
use super::xml::Elem;
use super::MAX_SEGMENTS;
use crate::messages::quote;
use crate::paths;
use crate::ply::parse_ply;
use radiosity::scene::{FaceDesc, ObjectDesc};
use radiosity::{Result, Rgb, Vec3};
use std::collections::HashMap;

pub(super) type Polys = (Vec<Vec3>, Vec<Vec<u32>>);

pub(super) fn rectangle() -> Polys {
    (
        vec![
            Vec3::new(-1.0, -1.0, 0.0),
            Vec3::new(1.0, -1.0, 0.0),
            Vec3::new(1.0, 1.0, 0.0),
            Vec3::new(-1.0, 1.0, 0.0),
        ],
        vec![vec![0, 1, 2, 3]],
    )
}

pub(super) fn cube() -> Polys {
    // Vertex i has x = +1 when bit 0 is set, y = +1 for bit 1, z = +1 for bit 2.
    let positions = (0..8u32)
        .map(|i| {
            let s = |bit: u32| if i & bit != 0 { 1.0 } else { -1.0 };
            Vec3::new(s(1), s(2), s(4))
        })
        .collect();
    let faces = vec![
        vec![4, 5, 7, 6], // +z
        vec![0, 2, 3, 1], // -z
        vec![1, 3, 7, 5], // +x
        vec![0, 4, 6, 2], // -x
        vec![2, 6, 7, 3], // +y
        vec![0, 1, 5, 4], // -y
    ];
    (positions, faces)
}

pub(super) fn disk(segments: u32) -> Polys {
    let n = segments.clamp(3, MAX_SEGMENTS);
    let mut positions = vec![Vec3::ZERO];
    positions.extend((0..n).map(|j| {
        let (s, c) = (std::f64::consts::TAU * f64::from(j) / f64::from(n)).sin_cos();
        Vec3::new(c, s, 0.0)
    }));
    let faces = (0..n).map(|j| vec![0, 1 + j, 1 + (j + 1) % n]).collect();
    (positions, faces)
}

pub(super) fn sphere(segments: u32) -> Polys {
    let n = segments.clamp(3, MAX_SEGMENTS);
    let rings = (n / 2).max(2);
    let mut positions = vec![Vec3::Z];
    for i in 1..rings {
        let (st, ct) = (std::f64::consts::PI * f64::from(i) / f64::from(rings)).sin_cos();
        for j in 0..n {
            let (sp, cp) = (std::f64::consts::TAU * f64::from(j) / f64::from(n)).sin_cos();
            positions.push(Vec3::new(st * cp, st * sp, ct));
        }
    }
    let bottom = positions.len() as u32;
    positions.push(-Vec3::Z);
    let at = |ring: u32, j: u32| 1 + (ring - 1) * n + j % n;
    let mut faces = Vec::with_capacity((n * rings) as usize);
    for j in 0..n {
        faces.push(vec![0, at(1, j), at(1, j + 1)]);
    }
    for i in 1..rings - 1 {
        for j in 0..n {
            faces.push(vec![at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1)]);
        }
    }
    for j in 0..n {
        faces.push(vec![bottom, at(rings - 1, j + 1), at(rings - 1, j)]);
    }
    (positions, faces)
}

/// One shape's polygons, before they are appended to the scene.
#[derive(Clone, Debug)]
pub(super) struct Mesh {
    pub(super) name: String,
    pub(super) positions: Vec<Vec3>,
    pub(super) faces: Vec<FaceDesc>,
    /// Analytic shapes keep Mitsuba's transformed normal under mirroring transforms.
    pub(super) keeps_normals: bool,
}

impl Mesh {
    pub(super) fn transform(&mut self, m: &Mat4) {
        for p in &mut self.positions {
            *p = m.point(*p);
        }
        if self.keeps_normals && m.det3() < 0.0 {
            self.flip();
        }
    }
    pub(super) fn flip(&mut self) {
        for f in &mut self.faces {
            f.vertices.reverse();
        }
    }
}

impl Loader<'_> {
    pub(super) fn emit(&mut self, mesh: Mesh, e: &Elem) -> Result<()> {
        let offset = self.desc.positions.len();
        let Ok(offset32) = u32::try_from(offset) else {
            return Err(self.error(e, "too many vertices in the scene"));
        };
        if offset + mesh.positions.len() > u32::MAX as usize {
            return Err(self.error(e, "too many vertices in the scene"));
        }
        self.desc.positions.extend(mesh.positions);
        let faces = mesh
            .faces
            .into_iter()
            .map(|mut f| {
                f.vertices.iter_mut().for_each(|v| *v += offset32);
                f
            })
            .collect();
        self.desc.objects.push(ObjectDesc {
            name: mesh.name,
            faces,
        });
        Ok(())
    }

    pub(super) fn shape(&mut self, e: &Elem, in_group: bool) -> Result<Vec<Mesh>> {
        let ty = self.required(e, "type")?;
        let n = self.count(&ty);
        let id = self.attr(e, "id")?;
        let name = id.clone().unwrap_or_else(|| format!("{ty}_{n}"));
        match ty.as_str() {
            "shapegroup" => {
                self.shapegroup(e, id, in_group)?;
                return Ok(Vec::new());
            }
            "instance" => {
                let meshes = self.instance(e, &name)?;
                self.register(e, id.as_deref(), Def::Other("shape"))?;
                return Ok(meshes);
            }
            "rectangle" | "cube" | "disk" | "sphere" | "obj" | "ply" => {}
            _ => {
                self.warn(
                    e,
                    format!(
                        "shape type {} is not supported (rectangle, cube, disk, sphere, obj, \
                         ply, shapegroup and instance are); the shape is dropped",
                        quote(&ty)
                    ),
                );
                self.register(e, id.as_deref(), Def::Other("shape"))?;
                return Ok(Vec::new());
            }
        }
        let mut props = self.props(e)?;
        let to_world = props.transform("to_world")?.unwrap_or(Mat4::IDENTITY);
        let flip = props.boolean("flip_normals")?.unwrap_or(false);
        props.ignore(&["face_normals", "flip_tex_coords", "max_smooth_angle"]);
        let bsdf = self.shape_bsdf(&mut props)?;
        let emission = self.shape_emission(&mut props)?;
        if let (Some(_), Some(b)) = (emission, bsdf) {
            if self.bsdfs.get(b).is_some_and(|b| b.two_sided) {
                self.warn(
                    e,
                    "area emitter on a two-sided bsdf: radiosity makes both sides emit, Mitsuba \
                     only the front",
                );
            }
        }
        let mut mesh = match ty.as_str() {
            "obj" => self.obj_mesh(e, &mut props, bsdf, emission, &name)?,
            "ply" => self.ply_mesh(e, &mut props, bsdf, emission, &name)?,
            _ => {
                let (positions, polys, local) = match ty.as_str() {
                    "rectangle" => {
                        let (p, f) = rectangle();
                        (p, f, Mat4::IDENTITY)
                    }
                    "cube" => {
                        let (p, f) = cube();
                        (p, f, Mat4::IDENTITY)
                    }
                    "disk" => {
                        let (p, f) = disk(self.options.disk_segments);
                        (p, f, Mat4::IDENTITY)
                    }
                    _ => {
                        let center = props.vector("center")?.unwrap_or(Vec3::ZERO);
                        let radius = props.float("radius")?.unwrap_or(1.0);
                        if !(radius > 0.0 && radius.is_finite()) {
                            return Err(self.error(
                                e,
                                format!("sphere radius must be positive, got {}", num(radius)),
                            ));
                        }
                        let (p, f) = sphere(self.options.sphere_segments);
                        let local = Mat4::translate(center).mul(&Mat4::scale(Vec3::splat(radius)));
                        (p, f, local)
                    }
                };
                let material = self.material(bsdf, emission, &name, e);
                let source = self.loc(e);
                Mesh {
                    name,
                    positions: positions.into_iter().map(|p| local.point(p)).collect(),
                    faces: polys
                        .into_iter()
                        .map(|vertices| FaceDesc {
                            vertices,
                            material,
                            source: source.clone(),
                        })
                        .collect(),
                    keeps_normals: true,
                }
            }
        };
        mesh.transform(&to_world);
        if flip {
            mesh.flip();
        }
        self.finish(props);
        self.register(e, id.as_deref(), Def::Other("shape"))?;
        if mesh.positions.iter().any(|p| !p.is_finite()) {
            return Err(self.error(e, "the shape's transform gives non-finite coordinates"));
        }
        if mesh.faces.is_empty() {
            let what = self.describe(e);
            self.warn(e, format!("{what} has no faces; dropped"));
            return Ok(Vec::new());
        }
        Ok(vec![mesh])
    }

    pub(super) fn shapegroup(
        &mut self,
        e: &Elem,
        id: Option<String>,
        in_group: bool,
    ) -> Result<()> {
        if in_group {
            return Err(self.error(e, "a shapegroup cannot be nested in another shapegroup"));
        }
        let Some(id) = id else {
            return Err(self.error(e, "a shapegroup needs an id, for instances to refer to it"));
        };
        let mut props = self.props(e)?;
        let shapes = props.take_children(|c| is_nested(c, "shape"));
        let mut meshes = Vec::new();
        for c in shapes {
            meshes.extend(self.shape(c.elem, true)?);
        }
        self.finish(props);
        let g = self.groups.len();
        self.groups.push(meshes);
        self.register(e, Some(&id), Def::Group(g))
    }

    pub(super) fn instance(&mut self, e: &Elem, name: &str) -> Result<Vec<Mesh>> {
        let mut props = self.props(e)?;
        let to_world = props.transform("to_world")?.unwrap_or(Mat4::IDENTITY);
        let groups = props.take_children(|c| matches!(c.reference, Some((_, Def::Group(_)))));
        let g = match groups.as_slice() {
            [Child {
                reference: Some((_, Def::Group(g))),
                ..
            }] => *g,
            [] => {
                return Err(self.error(
                    e,
                    "an instance needs a <ref id=\"...\"/> naming a shapegroup",
                ))
            }
            [_, second, ..] => {
                return Err(self.error(second.elem, "an instance can refer to one shapegroup only"))
            }
            _ => return Err(self.error(e, "an instance needs a shapegroup")),
        };
        self.finish(props);
        let mut out = self.groups.get(g).cloned().unwrap_or_default();
        for m in &mut out {
            m.name = format!("{name}/{}", m.name);
            m.transform(&to_world);
            if m.positions.iter().any(|p| !p.is_finite()) {
                return Err(self.error(e, "the instance's transform gives non-finite coordinates"));
            }
        }
        Ok(out)
    }

    pub(super) fn shape_bsdf(&mut self, props: &mut Props<'_>) -> Result<Option<usize>> {
        let found = props.take_children(is_bsdf);
        if let Some(extra) = found.get(1) {
            return Err(self.error(extra.elem, format!("{} has more than one bsdf", props.kind)));
        }
        match found.first() {
            None => Ok(None),
            Some(Child {
                reference: Some((_, Def::Bsdf(i))),
                ..
            }) => Ok(Some(*i)),
            Some(c) => self.bsdf(c.elem).map(Some),
        }
    }

    pub(super) fn shape_emission(&mut self, props: &mut Props<'_>) -> Result<Option<Rgb>> {
        let found = props.take_children(|c| is_nested(c, "emitter"));
        let mut result = None;
        for c in found {
            let ty = self.required(c.elem, "type")?;
            if ty == "area" {
                if result.is_some() {
                    return Err(self.error(
                        c.elem,
                        format!("{} has more than one area emitter", props.kind),
                    ));
                }
                let mut p = self.props(c.elem)?;
                let radiance = self.colour(&mut p, "radiance", Rgb::ONE)?;
                self.finish(p);
                let id = self.attr(c.elem, "id")?;
                self.register(c.elem, id.as_deref(), Def::Other("emitter"))?;
                result = Some(radiance);
            } else {
                self.warn(
                    c.elem,
                    format!(
                        "emitter {} inside {} is not supported by radiosity (only 'area' \
                         emitters are); it is dropped",
                        quote(&ty),
                        props.kind
                    ),
                );
            }
        }
        Ok(result)
    }

    pub(super) fn mesh_file(
        &mut self,
        e: &Elem,
        props: &mut Props<'_>,
    ) -> Result<(String, Vec<u8>)> {
        let ty = e
            .attrs
            .iter()
            .find(|(k, _)| k == "type")
            .map_or("", |(_, v)| v.as_str());
        let filename = props.string("filename")?.ok_or_else(|| {
            self.error(
                e,
                format!("a shape of type '{ty}' needs <string name=\"filename\" value=\"...\"/>"),
            )
        })?;
        let (path, bytes) = self.read_relative(e, &filename)?;
        let bytes =
            bytes.map_err(|m| self.error(e, format!("cannot read {}: {m}", quote(&path))))?;
        Ok((path, bytes))
    }

    pub(super) fn obj_mesh(
        &mut self,
        e: &Elem,
        props: &mut Props<'_>,
        bsdf: Option<usize>,
        emission: Option<Rgb>,
        name: &str,
    ) -> Result<Mesh> {
        let (path, bytes) = self.mesh_file(e, props)?;
        let display = self.display(&path);
        let options = crate::obj::ObjOptions {
            dir: paths::parent_dir(&path).to_owned(),
            allow_outside_paths: self.options.allow_outside_paths,
            materials_ignored: false,
        };
        let obj = crate::obj::parse_obj_with(&bytes, &display, 1.0, &options, &mut *self.read)?;
        // With a bsdf on the shape, the OBJ's own materials (and what it says about them)
        // are replaced; other warnings (geometry) still apply.
        let replaced = bsdf.is_some();
        self.desc
            .warnings
            .extend(obj.warnings.into_iter().filter(|w| {
                !(replaced
                    && (w.message.contains("no material")
                        || w.message.contains("material library")))
            }));
        let fixed = bsdf.map(|b| self.material(Some(b), emission, name, e));
        let mut mapped: HashMap<u32, u32> = HashMap::new();
        let mut faces = Vec::new();
        for object in obj.objects {
            for mut f in object.faces {
                f.material = match fixed {
                    Some(m) => m,
                    None => match mapped.get(&f.material) {
                        Some(&m) => m,
                        None => {
                            let mut m = obj
                                .materials
                                .get(f.material as usize)
                                .cloned()
                                .unwrap_or_default();
                            if let Some(em) = emission {
                                m.emission = em;
                                m.name = format!("{}@{name}", m.name);
                            }
                            let index = self.desc.materials.len() as u32;
                            self.desc.materials.push(m);
                            mapped.insert(f.material, index);
                            index
                        }
                    },
                };
                faces.push(f);
            }
        }
        Ok(Mesh {
            name: name.to_owned(),
            positions: obj.positions,
            faces,
            keeps_normals: false,
        })
    }

    pub(super) fn ply_mesh(
        &mut self,
        e: &Elem,
        props: &mut Props<'_>,
        bsdf: Option<usize>,
        emission: Option<Rgb>,
        name: &str,
    ) -> Result<Mesh> {
        let (path, bytes) = self.mesh_file(e, props)?;
        let display = self.display(&path);
        let ply = parse_ply(&bytes, &display)?;
        let material = self.material(bsdf, emission, name, e);
        Ok(Mesh {
            name: name.to_owned(),
            positions: ply.positions,
            faces: ply
                .faces
                .into_iter()
                .map(|(vertices, line)| FaceDesc {
                    vertices,
                    material,
                    source: loc(&display, line),
                })
                .collect(),
            keeps_normals: false,
        })
    }
}
