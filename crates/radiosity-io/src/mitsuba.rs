//! Mitsuba 3 XML scene reader — the diffuse subset — producing a [`SceneDesc`].
//!
//! Mitsuba scenes have no length unit; they are read as metres (`metres_per_unit = 1`).
//!
//! # What is read
//!
//! * `<scene version="...">`; a version below 2 (Mitsuba 0.x) has its camelCase parameter
//!   names (`toWorld`, `fovAxis`...) converted to snake_case, as Mitsuba 3's upgrade does,
//!   with a warning that other differences of the old format are not handled.
//! * `<default name="x" value="..."/>` (the first definition of a name wins) and `$x` in any
//!   later attribute value. A `$name` that no earlier `<default>` defines is an error.
//! * `<include filename="..."/>`: the named file's `<scene>` children are read in place.
//!   Include recursion is an error naming the chain; includes nest at most 16 deep and a
//!   scene reads at most 1024 of them.
//! * `id` attributes and `<ref id="..."/>` (the object must be defined before the reference).
//! * Shapes, each becoming one [`ObjectDesc`] named by its `id`, or `type_N` where `N`
//!   counts the shapes of that type from 0 (`rectangle_0`, `sphere_1`...):
//!   - `rectangle`: the square [-1, 1]² in z = 0, normal +z, one quad;
//!   - `cube`: [-1, 1]³, six quads with outward normals;
//!   - `disk`: the unit disk in z = 0, normal +z, a fan of
//!     [`MitsubaOptions::disk_segments`] triangles (default 32) around its centre;
//!   - `sphere`: `center`/`radius` and/or `to_world`; a UV sphere inscribed in the true one,
//!     with [`MitsubaOptions::sphere_segments`] segments around (default 32) and half as
//!     many rings (default 16): triangles at the poles, planar quads elsewhere, closed,
//!     outward normals;
//!   - `obj` (through [`crate::obj::parse_obj`], with its MTL materials unless the shape has a
//!     bsdf, which then replaces them) and `ply` (ASCII, binary little- and big-endian;
//!     `vertex` `x y z` and `face` `vertex_indices`, polygons kept whole);
//!   - `shapegroup` (not drawn itself) and `instance` (its `to_world` applied to copies of the
//!     group's shapes, named `instance/shape`).
//!
//!   `to_world` and `flip_normals` apply to all of them. The analytic shapes (rectangle, cube,
//!   disk, sphere) keep Mitsuba's transformed normal under a mirroring transform (their
//!   winding is reversed when the transform's determinant is negative); mesh files keep
//!   their winding, as Mitsuba's face normals do.
//! * Transforms (`translate`, `rotate`, `scale`, `matrix` (row-major, 16 or 9 numbers, the
//!   affine part is used), `lookat`) compose in document order: each later one
//!   left-multiplies, as in Mitsuba.
//! * BSDFs: `diffuse` (`reflectance` as `<rgb>`, `<srgb>`, `<float>`, `<spectrum>` with one
//!   value, or a texture) and `twosided` (→ [`MaterialDesc::two_sided`]). Every other plugin
//!   gives a [`Warning`] naming it and saying what replaced it: the diffuse part where there
//!   is one (`plastic`/`roughplastic`: `diffuse_reflectance`; `principled`: `base_color ×
//!   (1 − metallic) × (1 − spec_trans)`; `blendbsdf`: the blend of its two bsdfs; `mask`,
//!   `bumpmap`, `normalmap`: their nested bsdf), otherwise a reflectance of 0.5 grey.
//!   A shape without a bsdf gets Mitsuba's default, diffuse 0.5 grey (material `default`).
//! * Textures are replaced by their average, with a warning: `bitmap` (PNG or EXR read
//!   through the `read` callback; 8- and 16-bit images are decoded from sRGB unless
//!   `raw="true"`; unreadable images give 0.5 grey), `checkerboard` (the mean of `color0`
//!   and `color1`); other textures 0.5 grey. `<spectrum>` given as `wavelength:value` pairs
//!   is replaced by the mean of its values, with a warning.
//! * `<emitter type="area">` inside a shape: its `radiance` (default 1) becomes the emission
//!   of the shape's material, in W/(m² sr). Such a material is named `bsdf@shape`. All other
//!   emitters are dropped with a warning (radiosity needs emitting surfaces).
//! * `<sensor type="perspective">` (and `thinlens`, as a pinhole, with a warning) → a
//!   [`CameraDesc`] named by its `id` or `perspective_N`: `fov` with `fov_axis` (`x`
//!   (default), `y`, `diagonal`, `smaller`, `larger`) or `focal_length` (default `50mm`) is
//!   converted to the horizontal field of view using the film's `width`/`height` (default
//!   768 × 576); eye = `to_world`·(0, 0, 0), target = eye + `to_world`·(0, 0, 1) (Mitsuba
//!   cameras look along +z), up = `to_world`·(0, 1, 0). Other sensors are dropped with a
//!   warning.
//! * `integrator`, `sampler`, `film` and `rfilter` have no meaning for radiosity and are
//!   ignored silently; participating media, unknown elements and parameters that are read
//!   but not used give warnings.
//!
//! # Files and paths
//!
//! Files named by `include`, `obj`, `ply`, bitmap textures and OBJ `mtllib` lines are read
//! with the `read` callback, given a path relative to the root (the scene file's folder, or
//! the folder of the `.toml` scene that lists it: [`MitsubaOptions::dir`]): the name as
//! written, joined to the folder of the file that names it (as Mitsuba's resolver does, the
//! scene file's folder is tried next when that fails) and resolved by
//! [`crate::paths::resolve`]: `.` and `..` resolved, `/` as the separator (`\` is accepted
//! as one too). Absolute paths and paths that climb out of the root through `..` are errors
//! unless [`MitsubaOptions::allow_outside_paths`] is set. Messages name such files joined to
//! the folder of the scene file, as the OBJ reader does for MTL files.
//!
//! # Errors
//!
//! Every [`Error`] is [`ErrorKind::Parse`] with `location: Some(SourceLoc { file, line })`,
//! `line ≥ 1`, at the element concerned (or where the XML stops being well formed): malformed
//! XML or UTF-8, wrong value types or counts, unknown ids, missing required attributes,
//! unreadable included or mesh files, include recursion, paths outside the scene folder.
//! Every warning has a location too. Nothing here panics on any input.

use crate::messages::quote;
use crate::paths;
use crate::ply::parse_ply;
use quick_xml::encoding::Decoder;
use quick_xml::events::{BytesStart, Event};
use quick_xml::Reader;
use radiosity::geometry::polygon;
use radiosity::scene::{
    CameraDesc, FaceDesc, MaterialDesc, ObjectDesc, SceneDesc, Specular, Warning,
};
use radiosity::{Error, ErrorKind, Result, Rgb, SourceLoc, Vec3};
use std::collections::HashMap;
use std::path::Path;

/// Options for [`parse_mitsuba`]: sphere and disk tessellation, and whether referenced files
/// may lie outside the scene folder.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct MitsubaOptions {
    /// Segments around a `sphere` (meridians); it has half as many rings (latitude bands).
    /// Default 32, so 16 rings; clamped to 3..=4096 (and at least 2 rings).
    pub sphere_segments: u32,
    /// Triangles in the fan of a `disk`. Default 32; clamped to 3..=4096.
    pub disk_segments: u32,
    /// Let referenced files lie outside the root (absolute paths, or `..` climbing above
    /// it). Default false: such paths are errors.
    pub allow_outside_paths: bool,
    /// The scene file's folder relative to the root the scene may not leave (the folder of
    /// the scene file the user named; see [`crate::paths`]), `/`-separated. Default empty:
    /// the XML file is the scene file itself.
    pub dir: String,
}

impl Default for MitsubaOptions {
    fn default() -> Self {
        MitsubaOptions {
            sphere_segments: 32,
            disk_segments: 32,
            allow_outside_paths: false,
            dir: String::new(),
        }
    }
}

/// Parse a Mitsuba 3 XML scene (the diffuse subset described in the [module](self) docs).
///
/// `file` is the scene's name used in messages (its folder is the scene folder). `read(path)`
/// returns the bytes of a file referenced by `include`, `obj`, `ply`, a bitmap texture or an
/// OBJ `mtllib`, with `path` relative to the scene folder (see the module docs), or
/// `Err(message)` when it cannot be read.
///
/// The result has `metres_per_unit = 1`; values are not range-checked here (that is done by
/// `Scene::build`, which reports the stored [`SourceLoc`]s).
///
/// # Errors
///
/// [`ErrorKind::Parse`] at the offending `file:line`, for malformed XML, wrong value types,
/// unknown ids, missing files, include recursion, or paths that leave the scene folder
/// without [`MitsubaOptions::allow_outside_paths`].
pub fn parse_mitsuba(
    bytes: &[u8],
    file: &str,
    options: &MitsubaOptions,
    read: &mut dyn FnMut(&str) -> Result<Vec<u8>, String>,
) -> Result<SceneDesc> {
    let mut loader = Loader {
        options,
        read,
        scene_file: file.to_owned(),
        files: vec![SourceFile {
            display: file.to_owned(),
            dir: options.dir.clone(),
            old_names: false,
        }],
        params: HashMap::new(),
        ids: HashMap::new(),
        bsdfs: Vec::new(),
        default_bsdf: None,
        plain_materials: HashMap::new(),
        groups: Vec::new(),
        counters: HashMap::new(),
        include_stack: Vec::new(),
        includes: 0,
        desc: SceneDesc {
            metres_per_unit: 1.0,
            ..SceneDesc::default()
        },
    };
    let root = parse_xml(bytes, file, 0)?;
    loader.scene_root(&root)?;
    let name = Path::new(file)
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| file.to_owned());
    // The scene as its includes would name it, relative to the root.
    let name = paths::resolve(&options.dir, &name, true).unwrap_or(name);
    loader.include_stack.push(name);
    loader.scene_children(&root)?;
    Ok(loader.desc)
}

const MAX_XML_DEPTH: usize = 128;
const MAX_INCLUDE_DEPTH: usize = 16;
const MAX_INCLUDES: usize = 1024;
const MAX_SEGMENTS: u32 = 4096;
const DEFAULT_FILM: (u32, u32) = (768, 576);
const GREY: f64 = 0.5;

/// Tags of elements that hold one named value.
const VALUE_TAGS: &[&str] = &[
    "float",
    "integer",
    "boolean",
    "string",
    "point",
    "vector",
    "rgb",
    "srgb",
    "spectrum",
    "blackbody",
    "transform",
];

/// Tags of nested plugin objects.
const OBJECT_TAGS: &[&str] = &[
    "bsdf",
    "texture",
    "emitter",
    "shape",
    "sensor",
    "film",
    "sampler",
    "rfilter",
    "integrator",
    "medium",
    "phase",
    "volume",
];

// ---------------------------------------------------------------------------------------
// XML: a small owned tree with line numbers.

/// One XML element.
#[derive(Clone, Debug)]
struct Elem {
    tag: String,
    attrs: Vec<(String, String)>,
    children: Vec<Elem>,
    /// 1-based line of its `<`.
    line: u32,
    /// Index into [`Loader::files`].
    src: usize,
}

/// Offsets of the newlines of a file, to turn byte offsets into lines.
struct Lines(Vec<usize>);

impl Lines {
    fn new(bytes: &[u8]) -> Lines {
        Lines(
            bytes
                .iter()
                .enumerate()
                .filter(|(_, &b)| b == b'\n')
                .map(|(i, _)| i)
                .collect(),
        )
    }
    fn line(&self, pos: usize) -> u32 {
        u32::try_from(self.0.partition_point(|&nl| nl < pos) + 1).unwrap_or(u32::MAX)
    }
}

fn parse_xml(bytes: &[u8], display: &str, src: usize) -> Result<Elem> {
    let bytes = bytes
        .strip_prefix(b"\xEF\xBB\xBF".as_slice())
        .unwrap_or(bytes);
    let lines = Lines::new(bytes);
    let at = |pos: usize| loc(display, lines.line(pos));
    let text = std::str::from_utf8(bytes)
        .map_err(|e| parse_error(at(e.valid_up_to()), "the file is not valid UTF-8"))?;
    let mut reader = Reader::from_str(text);
    let decoder = reader.decoder();
    let mut stack: Vec<Elem> = Vec::new();
    let mut root: Option<Elem> = None;
    loop {
        let start = usize::try_from(reader.buffer_position()).unwrap_or(usize::MAX);
        let event = match reader.read_event() {
            Ok(event) => event,
            Err(err) => {
                let pos = usize::try_from(reader.error_position()).unwrap_or(usize::MAX);
                return Err(parse_error(at(pos), format!("malformed XML: {err}")));
            }
        };
        match event {
            Event::Start(e) => {
                if stack.len() >= MAX_XML_DEPTH {
                    return Err(parse_error(
                        at(start),
                        format!("elements are nested more than {MAX_XML_DEPTH} deep"),
                    ));
                }
                stack.push(element(&e, decoder, lines.line(start), src, display)?);
            }
            Event::Empty(e) => {
                let elem = element(&e, decoder, lines.line(start), src, display)?;
                attach(&mut stack, &mut root, elem, display)?;
            }
            Event::End(_) => match stack.pop() {
                Some(done) => attach(&mut stack, &mut root, done, display)?,
                None => {
                    return Err(parse_error(
                        at(start),
                        "malformed XML: a closing tag without an opening tag",
                    ))
                }
            },
            Event::Eof => break,
            _ => {}
        }
    }
    if let Some(open) = stack.last() {
        return Err(parse_error(
            loc(display, open.line),
            format!("malformed XML: element <{}> is not closed", open.tag),
        ));
    }
    root.ok_or_else(|| parse_error(loc(display, 1), "no root element: expected <scene>"))
}

fn element(
    e: &BytesStart<'_>,
    decoder: Decoder,
    line: u32,
    src: usize,
    display: &str,
) -> Result<Elem> {
    let tag = String::from_utf8_lossy(e.name().as_ref()).into_owned();
    let mut attrs = Vec::new();
    for attr in e.attributes() {
        let attr = attr.map_err(|err| {
            parse_error(
                loc(display, line),
                format!("malformed XML: bad attribute in <{tag}>: {err}"),
            )
        })?;
        let key = String::from_utf8_lossy(attr.key.as_ref()).into_owned();
        let value = attr
            .decode_and_unescape_value(decoder)
            .map_err(|err| {
                parse_error(
                    loc(display, line),
                    format!("malformed XML: bad value of attribute '{key}' in <{tag}>: {err}"),
                )
            })?
            .into_owned();
        attrs.push((key, value));
    }
    Ok(Elem {
        tag,
        attrs,
        children: Vec::new(),
        line,
        src,
    })
}

fn attach(stack: &mut [Elem], root: &mut Option<Elem>, elem: Elem, display: &str) -> Result<()> {
    if let Some(parent) = stack.last_mut() {
        parent.children.push(elem);
    } else if root.is_some() {
        return Err(parse_error(
            loc(display, elem.line),
            format!(
                "malformed XML: a second root element <{}> (the file must hold one <scene>)",
                elem.tag
            ),
        ));
    } else {
        *root = Some(elem);
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------
// Transforms.

/// A 4 × 4 matrix, row-major (`m[row][column]`), acting on column vectors.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Mat4([[f64; 4]; 4]);

impl Mat4 {
    const IDENTITY: Mat4 = Mat4([
        [1.0, 0.0, 0.0, 0.0],
        [0.0, 1.0, 0.0, 0.0],
        [0.0, 0.0, 1.0, 0.0],
        [0.0, 0.0, 0.0, 1.0],
    ]);

    /// `self · o`: `o` applies first.
    fn mul(&self, o: &Mat4) -> Mat4 {
        Mat4(std::array::from_fn(|i| {
            std::array::from_fn(|j| (0..4).map(|k| self.0[i][k] * o.0[k][j]).sum())
        }))
    }
    fn point(&self, p: Vec3) -> Vec3 {
        self.vector(p) + Vec3::new(self.0[0][3], self.0[1][3], self.0[2][3])
    }
    fn vector(&self, v: Vec3) -> Vec3 {
        let m = &self.0;
        Vec3::new(
            m[0][0] * v.x + m[0][1] * v.y + m[0][2] * v.z,
            m[1][0] * v.x + m[1][1] * v.y + m[1][2] * v.z,
            m[2][0] * v.x + m[2][1] * v.y + m[2][2] * v.z,
        )
    }
    /// Determinant of the linear (3 × 3) part.
    fn det3(&self) -> f64 {
        let c = |j: usize| Vec3::new(self.0[0][j], self.0[1][j], self.0[2][j]);
        c(0).dot(c(1).cross(c(2)))
    }
    fn columns(x: Vec3, y: Vec3, z: Vec3, t: Vec3) -> Mat4 {
        Mat4([
            [x.x, y.x, z.x, t.x],
            [x.y, y.y, z.y, t.y],
            [x.z, y.z, z.z, t.z],
            [0.0, 0.0, 0.0, 1.0],
        ])
    }
    fn translate(t: Vec3) -> Mat4 {
        Mat4::columns(Vec3::X, Vec3::Y, Vec3::Z, t)
    }
    fn scale(s: Vec3) -> Mat4 {
        Mat4::columns(Vec3::X * s.x, Vec3::Y * s.y, Vec3::Z * s.z, Vec3::ZERO)
    }
    /// Right-handed rotation about the unit `axis` by `degrees`.
    fn rotate(axis: Vec3, degrees: f64) -> Mat4 {
        let (s, c) = degrees.to_radians().sin_cos();
        let t = 1.0 - c;
        let Vec3 { x, y, z } = axis;
        Mat4([
            [t * x * x + c, t * x * y - s * z, t * x * z + s * y, 0.0],
            [t * x * y + s * z, t * y * y + c, t * y * z - s * x, 0.0],
            [t * x * z - s * y, t * y * z + s * x, t * z * z + c, 0.0],
            [0.0, 0.0, 0.0, 1.0],
        ])
    }
}

// ---------------------------------------------------------------------------------------
// Geometry of the built-in shapes, in their local frames.

type Polys = (Vec<Vec3>, Vec<Vec<u32>>);

fn rectangle() -> Polys {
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

fn cube() -> Polys {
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

fn disk(segments: u32) -> Polys {
    let n = segments.clamp(3, MAX_SEGMENTS);
    let mut positions = vec![Vec3::ZERO];
    positions.extend((0..n).map(|j| {
        let (s, c) = (std::f64::consts::TAU * f64::from(j) / f64::from(n)).sin_cos();
        Vec3::new(c, s, 0.0)
    }));
    let faces = (0..n).map(|j| vec![0, 1 + j, 1 + (j + 1) % n]).collect();
    (positions, faces)
}

fn sphere(segments: u32) -> Polys {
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
struct Mesh {
    name: String,
    positions: Vec<Vec3>,
    faces: Vec<FaceDesc>,
    /// Analytic shapes keep Mitsuba's transformed normal under mirroring transforms.
    keeps_normals: bool,
}

impl Mesh {
    fn transform(&mut self, m: &Mat4) {
        for p in &mut self.positions {
            *p = m.point(*p);
        }
        if self.keeps_normals && m.det3() < 0.0 {
            self.flip();
        }
    }
    fn flip(&mut self) {
        for f in &mut self.faces {
            f.vertices.reverse();
        }
    }
}

// ---------------------------------------------------------------------------------------
// The loader.

struct SourceFile {
    /// Name used in messages.
    display: String,
    /// Folder of the file, relative to the scene folder (empty for the scene folder).
    dir: String,
    /// Mitsuba 0.x names (camelCase) are converted to snake_case.
    old_names: bool,
}

/// What an `id` names.
#[derive(Clone, Debug)]
enum Def {
    Bsdf(usize),
    Texture(Texture),
    Group(usize),
    Other(&'static str),
}

impl Def {
    fn what(&self) -> &'static str {
        match self {
            Def::Bsdf(_) => "bsdf",
            Def::Texture(_) => "texture",
            Def::Group(_) => "shapegroup",
            Def::Other(what) => what,
        }
    }
}

/// A texture, replaced by one colour.
#[derive(Clone, Debug)]
struct Texture {
    rgb: Rgb,
    /// What was done, for the warning at each use.
    note: String,
}

/// A bsdf reduced to what radiosity keeps.
#[derive(Clone, Debug)]
struct Bsdf {
    name: String,
    reflectance: Rgb,
    two_sided: bool,
    specular: Specular,
    source: SourceLoc,
}

/// A parsed value element.
#[derive(Clone, Debug)]
enum Value {
    Float(f64),
    Integer(i64),
    Boolean(bool),
    Str(String),
    Vector(Vec3),
    /// A colour, with a note when it approximates what the file says.
    Colour(Rgb, Option<String>),
    Transform(Mat4),
}

#[derive(Clone, Debug)]
struct Prop {
    name: String,
    tag: String,
    value: Value,
    line: u32,
    used: bool,
}

#[derive(Clone, Debug)]
struct Child<'e> {
    elem: &'e Elem,
    /// Its `name` attribute.
    name: Option<String>,
    /// For `<ref>`: the id and what it names.
    reference: Option<(String, Def)>,
    used: bool,
}

/// The parameters and nested objects of one plugin element.
struct Props<'e> {
    /// `<shape type="...">`, for messages.
    kind: String,
    file: String,
    values: Vec<Prop>,
    children: Vec<Child<'e>>,
}

impl<'e> Props<'e> {
    fn get(&mut self, name: &str) -> Option<Prop> {
        let p = self.values.iter_mut().find(|p| p.name == name)?;
        p.used = true;
        Some(p.clone())
    }
    fn type_error(&self, p: &Prop, expected: &str) -> Error {
        parse_error(
            loc(&self.file, p.line),
            format!(
                "parameter '{}' of {} must be {expected}, not <{}>",
                p.name, self.kind, p.tag
            ),
        )
    }
    fn float(&mut self, name: &str) -> Result<Option<f64>> {
        match self.get(name) {
            None => Ok(None),
            Some(Prop {
                value: Value::Float(v),
                ..
            }) => Ok(Some(v)),
            Some(Prop {
                value: Value::Integer(v),
                ..
            }) => Ok(Some(v as f64)),
            Some(p) => Err(self.type_error(&p, "a <float>")),
        }
    }
    fn integer(&mut self, name: &str) -> Result<Option<i64>> {
        match self.get(name) {
            None => Ok(None),
            Some(Prop {
                value: Value::Integer(v),
                ..
            }) => Ok(Some(v)),
            Some(p) => Err(self.type_error(&p, "an <integer>")),
        }
    }
    fn boolean(&mut self, name: &str) -> Result<Option<bool>> {
        match self.get(name) {
            None => Ok(None),
            Some(Prop {
                value: Value::Boolean(v),
                ..
            }) => Ok(Some(v)),
            Some(p) => Err(self.type_error(&p, "a <boolean>")),
        }
    }
    fn string(&mut self, name: &str) -> Result<Option<String>> {
        match self.get(name) {
            None => Ok(None),
            Some(Prop {
                value: Value::Str(v),
                ..
            }) => Ok(Some(v)),
            Some(p) => Err(self.type_error(&p, "a <string>")),
        }
    }
    fn vector(&mut self, name: &str) -> Result<Option<Vec3>> {
        match self.get(name) {
            None => Ok(None),
            Some(Prop {
                value: Value::Vector(v),
                ..
            }) => Ok(Some(v)),
            Some(p) => Err(self.type_error(&p, "a <point> or <vector>")),
        }
    }
    fn transform(&mut self, name: &str) -> Result<Option<Mat4>> {
        match self.get(name) {
            None => Ok(None),
            Some(Prop {
                value: Value::Transform(m),
                ..
            }) => Ok(Some(m)),
            Some(p) => Err(self.type_error(&p, "a <transform>")),
        }
    }
    /// Mark these parameters as used without reading them.
    fn ignore(&mut self, names: &[&str]) {
        for p in &mut self.values {
            if names.contains(&p.name.as_str()) {
                p.used = true;
            }
        }
    }
    /// Mark everything as used (the plugin's warning already covers it).
    fn silence(&mut self) {
        self.values.iter_mut().for_each(|p| p.used = true);
        self.children.iter_mut().for_each(|c| c.used = true);
    }
    /// Take the unused children that `f` accepts, marking them used.
    fn take_children(&mut self, f: impl Fn(&Child<'e>) -> bool) -> Vec<Child<'e>> {
        let mut out = Vec::new();
        for c in self.children.iter_mut().filter(|c| !c.used) {
            if f(c) {
                c.used = true;
                out.push(c.clone());
            }
        }
        out
    }
}

fn is_nested(c: &Child<'_>, tag: &str) -> bool {
    c.reference.is_none() && c.elem.tag == tag
}

fn is_bsdf(c: &Child<'_>) -> bool {
    match &c.reference {
        Some((_, def)) => matches!(def, Def::Bsdf(_)),
        None => c.elem.tag == "bsdf",
    }
}

struct Loader<'a> {
    options: &'a MitsubaOptions,
    read: &'a mut dyn FnMut(&str) -> Result<Vec<u8>, String>,
    scene_file: String,
    files: Vec<SourceFile>,
    params: HashMap<String, String>,
    ids: HashMap<String, (Def, SourceLoc)>,
    bsdfs: Vec<Bsdf>,
    default_bsdf: Option<usize>,
    /// Non-emitting material of each bsdf.
    plain_materials: HashMap<usize, u32>,
    groups: Vec<Vec<Mesh>>,
    counters: HashMap<String, usize>,
    /// Paths of the files being read, the scene first.
    include_stack: Vec<String>,
    includes: usize,
    desc: SceneDesc,
}

impl Loader<'_> {
    // --- small helpers ---

    fn loc(&self, e: &Elem) -> SourceLoc {
        let file = self.files.get(e.src).map_or("", |f| f.display.as_str());
        loc(file, e.line)
    }
    fn error(&self, e: &Elem, message: impl Into<String>) -> Error {
        parse_error(self.loc(e), message)
    }
    fn warn(&mut self, e: &Elem, message: impl Into<String>) {
        let location = self.loc(e);
        self.desc.warnings.push(warning(location, message));
    }
    fn count(&mut self, ty: &str) -> usize {
        let c = self.counters.entry(ty.to_owned()).or_insert(0);
        *c += 1;
        *c - 1
    }
    fn old_names(&self, e: &Elem) -> bool {
        self.files.get(e.src).is_some_and(|f| f.old_names)
    }

    /// An attribute with `$name` substituted.
    fn attr(&self, e: &Elem, key: &str) -> Result<Option<String>> {
        match e.attrs.iter().find(|(k, _)| k == key) {
            None => Ok(None),
            Some((_, v)) => self.substitute(v, e).map(Some),
        }
    }
    fn required(&self, e: &Elem, key: &str) -> Result<String> {
        self.attr(e, key)?
            .ok_or_else(|| self.error(e, format!("<{}> needs a '{key}' attribute", e.tag)))
    }
    /// The `name` attribute, converted from camelCase for Mitsuba 0.x files.
    fn name_attr(&self, e: &Elem) -> Result<Option<String>> {
        let name = self.attr(e, "name")?;
        Ok(if self.old_names(e) {
            name.map(|n| snake_case(&n))
        } else {
            name
        })
    }
    fn substitute(&self, v: &str, e: &Elem) -> Result<String> {
        if !v.contains('$') {
            return Ok(v.to_owned());
        }
        let mut out = String::new();
        let mut rest = v;
        while let Some(i) = rest.find('$') {
            out.push_str(&rest[..i]);
            let after = &rest[i + 1..];
            let run = after
                .bytes()
                .take_while(|b| b.is_ascii_alphanumeric() || *b == b'_')
                .count();
            if run == 0 {
                out.push('$');
                rest = after;
                continue;
            }
            match (1..=run)
                .rev()
                .find(|&n| self.params.contains_key(&after[..n]))
            {
                Some(n) => {
                    out.push_str(&self.params[&after[..n]]);
                    rest = &after[n..];
                }
                None => {
                    let name = &after[..run];
                    return Err(self.error(
                        e,
                        format!(
                            "undefined parameter '${name}': no <default name=\"{name}\" \
                             value=\"...\"/> comes before it"
                        ),
                    ));
                }
            }
        }
        out.push_str(rest);
        Ok(out)
    }

    fn describe(&self, e: &Elem) -> String {
        let raw = |k: &str| e.attrs.iter().find(|(key, _)| key == k).map(|(_, v)| v);
        let mut s = format!("<{}", e.tag);
        if let Some(t) = raw("type") {
            s.push_str(&format!(" type={}", quote(t)));
        }
        if let Some(id) = raw("id") {
            s.push_str(&format!(" id={}", quote(id)));
        }
        s.push('>');
        s
    }

    fn register(&mut self, e: &Elem, id: Option<&str>, def: Def) -> Result<()> {
        let Some(id) = id else {
            return Ok(());
        };
        if let Some((_, at)) = self.ids.get(id) {
            return Err(self.error(e, format!("id {} is already used at {at}", quote(id))));
        }
        let here = self.loc(e);
        self.ids.insert(id.to_owned(), (def, here));
        Ok(())
    }
    fn lookup(&self, e: &Elem, id: &str) -> Result<Def> {
        self.ids.get(id).map(|(d, _)| d.clone()).ok_or_else(|| {
            self.error(
                e,
                format!(
                    "unknown id {} in <ref>: no object with this id is defined before this line",
                    quote(id)
                ),
            )
        })
    }

    /// Read a file named in element `e`: relative to the folder of `e`'s file, then (if that
    /// fails) to the scene file's folder. Returns the path used (relative to the root) and
    /// what `read` returned; a path outside the root is an error here unless allowed.
    fn read_relative(
        &mut self,
        e: &Elem,
        given: &str,
    ) -> Result<(String, Result<Vec<u8>, String>)> {
        let allow = self.options.allow_outside_paths;
        let dir = self
            .files
            .get(e.src)
            .map(|f| f.dir.clone())
            .unwrap_or_default();
        let first = paths::resolve(&dir, given, allow).map_err(|m| self.error(e, m))?;
        let mut result = (self.read)(&first);
        let mut path = first;
        if result.is_err() && dir != self.options.dir {
            if let Ok(alt) = paths::resolve(&self.options.dir, given, allow) {
                if alt != path {
                    if let Ok(bytes) = (self.read)(&alt) {
                        result = Ok(bytes);
                        path = alt;
                    }
                }
            }
        }
        Ok((path, result))
    }
    /// How a file is named in messages: joined to the root as the scene file's name shows
    /// it.
    fn display(&self, path: &str) -> String {
        paths::display_name(&self.scene_file, &self.options.dir, path)
    }

    // --- values ---

    fn numbers(&self, e: &Elem, text: &str) -> Result<Vec<f64>> {
        numbers(text).ok_or_else(|| {
            self.error(
                e,
                format!(
                    "<{}>: expected finite numbers, found {}",
                    e.tag,
                    quote(text)
                ),
            )
        })
    }
    fn float_attr(&self, e: &Elem, key: &str) -> Result<Option<f64>> {
        match self.attr(e, key)? {
            None => Ok(None),
            Some(text) => match self.numbers(e, &text)?.as_slice() {
                [v] => Ok(Some(*v)),
                _ => Err(self.error(
                    e,
                    format!(
                        "attribute '{key}' of <{}> must be one number, found {}",
                        e.tag,
                        quote(&text)
                    ),
                )),
            },
        }
    }
    fn vec3_attr(&self, e: &Elem, key: &str) -> Result<Option<Vec3>> {
        match self.attr(e, key)? {
            None => Ok(None),
            Some(text) => match self.numbers(e, &text)?.as_slice() {
                [x, y, z] => Ok(Some(Vec3::new(*x, *y, *z))),
                _ => Err(self.error(
                    e,
                    format!(
                        "attribute '{key}' of <{}> must be three numbers, found {}",
                        e.tag,
                        quote(&text)
                    ),
                )),
            },
        }
    }
    /// `value="x y z"`, or `x`, `y`, `z` attributes defaulting to `default`.
    fn xyz(&self, e: &Elem, default: f64) -> Result<Vec3> {
        if let Some(v) = self.vec3_attr(e, "value")? {
            return Ok(v);
        }
        let c = |k: &str| -> Result<f64> { Ok(self.float_attr(e, k)?.unwrap_or(default)) };
        Ok(Vec3::new(c("x")?, c("y")?, c("z")?))
    }

    fn value(&mut self, c: &Elem) -> Result<Value> {
        let tag = c.tag.as_str();
        match tag {
            "transform" => return self.transform(c).map(Value::Transform),
            "point" | "vector" => return self.xyz(c, 0.0).map(Value::Vector),
            "blackbody" => {
                return Ok(Value::Colour(
                    Rgb::ONE,
                    Some("a blackbody spectrum is not supported; replaced by 1 grey".into()),
                ))
            }
            "spectrum" => {
                if let Some(f) = self.attr(c, "filename")? {
                    return Ok(Value::Colour(
                        Rgb::splat(GREY),
                        Some(format!(
                            "spectrum file {} is not read; replaced by 0.5 grey",
                            quote(&f)
                        )),
                    ));
                }
            }
            _ => {}
        }
        let text = self.required(c, "value")?;
        let bad = |what: &str| {
            self.error(
                c,
                format!("<{tag}> value must be {what}, found {}", quote(&text)),
            )
        };
        Ok(match tag {
            "float" => match self.numbers(c, &text)?.as_slice() {
                [v] => Value::Float(*v),
                _ => return Err(bad("one number")),
            },
            "integer" => Value::Integer(text.trim().parse().map_err(|_| bad("an integer"))?),
            "boolean" => match text.trim().to_ascii_lowercase().as_str() {
                "true" => Value::Boolean(true),
                "false" => Value::Boolean(false),
                _ => return Err(bad("true or false")),
            },
            "string" => Value::Str(text),
            "rgb" | "srgb" => {
                let v = if tag == "srgb" && text.trim().starts_with('#') {
                    hex_colour(text.trim()).ok_or_else(|| bad("#rrggbb or 1 or 3 numbers"))?
                } else {
                    match self.numbers(c, &text)?.as_slice() {
                        [v] => Rgb::splat(*v),
                        [r, g, b] => Rgb::new(*r, *g, *b),
                        _ => return Err(bad("1 or 3 numbers")),
                    }
                };
                Value::Colour(
                    if tag == "srgb" {
                        v.map(crate::texture::srgb_to_linear)
                    } else {
                        v
                    },
                    None,
                )
            }
            _ => {
                // spectrum
                if text.contains(':') {
                    let mut values = Vec::new();
                    for pair in text.split(',').map(str::trim).filter(|p| !p.is_empty()) {
                        let v = pair
                            .split_once(':')
                            .and_then(|(l, v)| {
                                let l: f64 = l.trim().parse().ok()?;
                                let v: f64 = v.trim().parse().ok()?;
                                (l.is_finite() && v.is_finite()).then_some(v)
                            })
                            .ok_or_else(|| bad("one number or wavelength:value pairs"))?;
                        values.push(v);
                    }
                    if values.is_empty() {
                        return Err(bad("one number or wavelength:value pairs"));
                    }
                    let mean = values.iter().sum::<f64>() / values.len() as f64;
                    Value::Colour(
                        Rgb::splat(mean),
                        Some(format!(
                            "a spectrum given as wavelength:value pairs is replaced by the mean \
                             of its values, {}",
                            num(mean)
                        )),
                    )
                } else {
                    match self.numbers(c, &text)?.as_slice() {
                        [v] => Value::Colour(Rgb::splat(*v), None),
                        _ => return Err(bad("one number or wavelength:value pairs")),
                    }
                }
            }
        })
    }

    fn transform(&mut self, t: &Elem) -> Result<Mat4> {
        let mut m = Mat4::IDENTITY;
        for c in &t.children {
            let step = match c.tag.as_str() {
                "translate" => Mat4::translate(self.xyz(c, 0.0)?),
                "scale" => {
                    let s = match self.attr(c, "value")? {
                        Some(text) => match self.numbers(c, &text)?.as_slice() {
                            [s] => Vec3::splat(*s),
                            [x, y, z] => Vec3::new(*x, *y, *z),
                            _ => {
                                return Err(self.error(
                                    c,
                                    format!(
                                        "<scale> value must be 1 or 3 numbers, found {}",
                                        quote(&text)
                                    ),
                                ))
                            }
                        },
                        None => self.xyz(c, 1.0)?,
                    };
                    Mat4::scale(s)
                }
                "rotate" => {
                    let axis = self.xyz(c, 0.0)?;
                    let angle = self.float_attr(c, "angle")?.unwrap_or(0.0);
                    let len = axis.length();
                    if !(len > 0.0 && len.is_finite()) {
                        return Err(
                            self.error(c, "<rotate> needs a non-zero axis (x, y, z or value)")
                        );
                    }
                    Mat4::rotate(axis / len, angle)
                }
                "matrix" => {
                    let text = self.required(c, "value")?;
                    match self.numbers(c, &text)?.as_slice() {
                        v if v.len() == 16 => {
                            let m = Mat4(std::array::from_fn(|i| {
                                std::array::from_fn(|j| v[4 * i + j])
                            }));
                            if m.0[3] != [0.0, 0.0, 0.0, 1.0] {
                                self.warn(
                                    c,
                                    "the bottom row of <matrix> is not 0 0 0 1: its projective \
                                     part is ignored",
                                );
                            }
                            m
                        }
                        v if v.len() == 9 => Mat4(std::array::from_fn(|i| {
                            std::array::from_fn(|j| {
                                if i < 3 && j < 3 {
                                    v[3 * i + j]
                                } else if i == j {
                                    1.0
                                } else {
                                    0.0
                                }
                            })
                        })),
                        v => {
                            return Err(self.error(
                                c,
                                format!(
                                    "<matrix> value must be 16 (or 9) numbers, found {}",
                                    v.len()
                                ),
                            ))
                        }
                    }
                }
                "lookat" => self.lookat(c)?,
                other => {
                    return Err(self.error(
                        c,
                        format!(
                            "unknown element <{other}> in <transform>: expected translate, \
                             rotate, scale, matrix or lookat"
                        ),
                    ))
                }
            };
            m = step.mul(&m);
        }
        Ok(m)
    }

    fn lookat(&self, c: &Elem) -> Result<Mat4> {
        let need = |k: &str| -> Result<Vec3> {
            self.vec3_attr(c, k)?
                .ok_or_else(|| self.error(c, format!("<lookat> needs an '{k}' attribute")))
        };
        let origin = need("origin")?;
        let target = need("target")?;
        let dir = target - origin;
        let len = dir.length();
        if !(len > 0.0 && len.is_finite()) {
            return Err(self.error(c, "<lookat>: origin and target must differ"));
        }
        let dir = dir / len;
        let up = match self.vec3_attr(c, "up")? {
            Some(up) => up,
            None => polygon::basis(dir).0,
        };
        let left = up.cross(dir);
        let l = left.length();
        if !(l > 1e-12 * up.length()) || !l.is_finite() {
            return Err(self.error(
                c,
                "<lookat>: 'up' is zero or parallel to the viewing direction",
            ));
        }
        let left = left / l;
        Ok(Mat4::columns(left, dir.cross(left), dir, origin))
    }

    /// The parameters and nested objects of `e`.
    fn props<'e>(&mut self, e: &'e Elem) -> Result<Props<'e>> {
        let mut props = Props {
            kind: self.describe(e),
            file: self.loc(e).file,
            values: Vec::new(),
            children: Vec::new(),
        };
        for c in &e.children {
            let tag = c.tag.as_str();
            if VALUE_TAGS.contains(&tag) {
                let name = self.name_attr(c)?.ok_or_else(|| {
                    self.error(c, format!("<{tag}> inside {} needs a 'name'", props.kind))
                })?;
                if let Some(p) = props.values.iter().find(|p| p.name == name) {
                    return Err(self.error(
                        c,
                        format!(
                            "parameter {} is given twice in {} (first at line {})",
                            quote(&name),
                            props.kind,
                            p.line
                        ),
                    ));
                }
                let value = self.value(c)?;
                props.values.push(Prop {
                    name,
                    tag: c.tag.clone(),
                    value,
                    line: c.line,
                    used: false,
                });
            } else if tag == "ref" {
                let id = self.required(c, "id")?;
                let def = self.lookup(c, &id)?;
                let name = self.name_attr(c)?;
                props.children.push(Child {
                    elem: c,
                    name,
                    reference: Some((id, def)),
                    used: false,
                });
            } else if OBJECT_TAGS.contains(&tag) {
                let name = self.name_attr(c)?;
                props.children.push(Child {
                    elem: c,
                    name,
                    reference: None,
                    used: false,
                });
            } else {
                let kind = props.kind.clone();
                self.warn(
                    c,
                    format!("unknown element <{tag}> inside {kind} is ignored"),
                );
            }
        }
        Ok(props)
    }

    /// Warn about what was given but not used.
    fn finish(&mut self, props: Props<'_>) {
        for p in props.values.iter().filter(|p| !p.used) {
            self.desc.warnings.push(warning(
                loc(&props.file, p.line),
                format!(
                    "parameter {} of {} is not used by radiosity; ignored",
                    quote(&p.name),
                    props.kind
                ),
            ));
        }
        for c in props.children.iter().filter(|c| !c.used) {
            let what = match &c.reference {
                Some((id, def)) => format!("<ref id={}> (a {})", quote(id), def.what()),
                None => self.describe(c.elem),
            };
            self.warn(
                c.elem,
                format!(
                    "{what} inside {} is not used by radiosity; ignored",
                    props.kind
                ),
            );
        }
    }

    /// A colour parameter: a value, a nested texture or a reference to one.
    fn colour(&mut self, props: &mut Props<'_>, name: &str, default: Rgb) -> Result<Rgb> {
        if let Some(p) = props.get(name) {
            return match &p.value {
                Value::Float(v) => Ok(Rgb::splat(*v)),
                Value::Integer(v) => Ok(Rgb::splat(*v as f64)),
                Value::Colour(rgb, note) => {
                    if let Some(note) = note {
                        self.desc.warnings.push(warning(
                            loc(&props.file, p.line),
                            format!("{} of {}: {note}", quote(name), props.kind),
                        ));
                    }
                    Ok(*rgb)
                }
                _ => {
                    Err(props.type_error(&p, "a colour (<rgb>, <spectrum>, <float> or a texture)"))
                }
            };
        }
        let found = props.take_children(|c| c.name.as_deref() == Some(name));
        let Some(c) = found.first() else {
            return Ok(default);
        };
        let texture = match &c.reference {
            Some((_, Def::Texture(t))) => t.clone(),
            Some((id, def)) => {
                return Err(self.error(
                    c.elem,
                    format!(
                        "{} of {} refers to {}, a {}, not a texture",
                        quote(name),
                        props.kind,
                        quote(id),
                        def.what()
                    ),
                ))
            }
            None if c.elem.tag == "texture" => self.texture(c.elem)?,
            None => {
                return Err(self.error(
                    c.elem,
                    format!(
                        "<{}> cannot be the colour {} of {}",
                        c.elem.tag,
                        quote(name),
                        props.kind
                    ),
                ))
            }
        };
        let message = format!("{} of {}: {}", quote(name), props.kind, texture.note);
        self.warn(c.elem, message);
        Ok(texture.rgb)
    }

    // --- the scene ---

    fn scene_root(&mut self, root: &Elem) -> Result<()> {
        if root.tag != "scene" {
            return Err(self.error(
                root,
                format!("the root element must be <scene>, not <{}>", root.tag),
            ));
        }
        let version = root
            .attrs
            .iter()
            .find(|(k, _)| k == "version")
            .map(|(_, v)| v.clone());
        match version {
            None => self.warn(root, "<scene> has no version attribute; read as Mitsuba 3"),
            Some(v) => {
                let major = v
                    .split('.')
                    .next()
                    .and_then(|m| m.trim().parse::<u32>().ok());
                match major {
                    None => {
                        return Err(self.error(
                            root,
                            format!("scene version {} is not a version number", quote(&v)),
                        ))
                    }
                    Some(m) if m < 2 => {
                        if let Some(f) = self.files.get_mut(root.src) {
                            f.old_names = true;
                        }
                        self.warn(
                            root,
                            format!(
                                "scene version {v} predates Mitsuba 2: camelCase parameter names \
                                 are converted to snake_case; other differences of the old \
                                 format are not handled"
                            ),
                        );
                    }
                    Some(m) if m > 3 => self.warn(
                        root,
                        format!("scene version {v} is newer than Mitsuba 3; read as version 3"),
                    ),
                    Some(_) => {}
                }
            }
        }
        Ok(())
    }

    fn scene_children(&mut self, root: &Elem) -> Result<()> {
        for c in &root.children {
            match c.tag.as_str() {
                "default" => {
                    // Default values are taken as written (no substitution), like Mitsuba.
                    let raw = |k: &str| c.attrs.iter().find(|(key, _)| key == k).map(|(_, v)| v);
                    let (Some(name), Some(value)) = (raw("name"), raw("value")) else {
                        return Err(self.error(c, "<default> needs 'name' and 'value' attributes"));
                    };
                    if name.is_empty()
                        || !name.bytes().all(|b| b.is_ascii_alphanumeric() || b == b'_')
                    {
                        return Err(self.error(
                            c,
                            format!(
                                "<default> name {} must be letters, digits and '_'",
                                quote(name)
                            ),
                        ));
                    }
                    self.params
                        .entry(name.clone())
                        .or_insert_with(|| value.clone());
                }
                "include" => self.include(c)?,
                "shape" => {
                    for mesh in self.shape(c, false)? {
                        self.emit(mesh, c)?;
                    }
                }
                "bsdf" => {
                    if self.attr(c, "id")?.is_none() {
                        self.warn(
                            c,
                            "a top-level <bsdf> without an id cannot be used; ignored",
                        );
                    }
                    self.bsdf(c)?;
                }
                "texture" => {
                    self.texture(c)?;
                }
                "emitter" => self.top_emitter(c)?,
                "sensor" => self.sensor(c)?,
                "integrator" | "sampler" | "film" | "rfilter" => {}
                "medium" | "phase" | "volume" => {
                    let what = self.describe(c);
                    self.warn(
                        c,
                        format!(
                            "{what}: participating media are not supported by radiosity; ignored"
                        ),
                    );
                }
                other => {
                    self.warn(
                        c,
                        format!("unknown element <{other}> in <scene> is ignored"),
                    );
                }
            }
        }
        Ok(())
    }

    fn include(&mut self, e: &Elem) -> Result<()> {
        let filename = self.required(e, "filename")?;
        let (path, bytes) = self.read_relative(e, &filename)?;
        if self.include_stack.contains(&path) {
            let mut chain = self.include_stack.join(" includes ");
            chain.push_str(" includes ");
            chain.push_str(&path);
            return Err(self.error(e, format!("include recursion: {chain}")));
        }
        if self.include_stack.len() > MAX_INCLUDE_DEPTH {
            return Err(self.error(
                e,
                format!("includes are nested more than {MAX_INCLUDE_DEPTH} deep"),
            ));
        }
        self.includes += 1;
        if self.includes > MAX_INCLUDES {
            return Err(self.error(e, format!("more than {MAX_INCLUDES} includes in one scene")));
        }
        let bytes = bytes.map_err(|m| {
            self.error(
                e,
                format!("cannot read included file {}: {m}", quote(&path)),
            )
        })?;
        let display = self.display(&path);
        let src = self.files.len();
        self.files.push(SourceFile {
            display: display.clone(),
            dir: paths::parent_dir(&path).to_owned(),
            old_names: false,
        });
        let root = parse_xml(&bytes, &display, src)?;
        self.scene_root(&root)?;
        self.include_stack.push(path);
        self.scene_children(&root)?;
        self.include_stack.pop();
        Ok(())
    }

    fn emit(&mut self, mesh: Mesh, e: &Elem) -> Result<()> {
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

    // --- shapes ---

    fn shape(&mut self, e: &Elem, in_group: bool) -> Result<Vec<Mesh>> {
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

    fn shapegroup(&mut self, e: &Elem, id: Option<String>, in_group: bool) -> Result<()> {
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

    fn instance(&mut self, e: &Elem, name: &str) -> Result<Vec<Mesh>> {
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

    fn shape_bsdf(&mut self, props: &mut Props<'_>) -> Result<Option<usize>> {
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

    fn shape_emission(&mut self, props: &mut Props<'_>) -> Result<Option<Rgb>> {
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

    fn default_bsdf(&mut self, e: &Elem) -> usize {
        if let Some(b) = self.default_bsdf {
            return b;
        }
        let b = self.bsdfs.len();
        let source = self.loc(e);
        self.bsdfs.push(Bsdf {
            name: "default".into(),
            reflectance: Rgb::splat(GREY),
            two_sided: false,
            specular: Specular::None,
            source,
        });
        self.default_bsdf = Some(b);
        b
    }

    /// The material of a shape with this bsdf (or the default) and emission.
    fn material(
        &mut self,
        bsdf: Option<usize>,
        emission: Option<Rgb>,
        shape: &str,
        e: &Elem,
    ) -> u32 {
        let b = match bsdf {
            Some(b) if b < self.bsdfs.len() => b,
            _ => self.default_bsdf(e),
        };
        if emission.is_none() {
            if let Some(&m) = self.plain_materials.get(&b) {
                return m;
            }
        }
        let bs = self.bsdfs[b].clone();
        let index = self.desc.materials.len() as u32;
        let (name, emission, source) = match emission {
            Some(em) => (format!("{}@{shape}", bs.name), em, self.loc(e)),
            None => {
                self.plain_materials.insert(b, index);
                (bs.name, Rgb::ZERO, bs.source)
            }
        };
        self.desc.materials.push(MaterialDesc {
            name,
            reflectance: bs.reflectance,
            emission,
            two_sided: bs.two_sided,
            specular: bs.specular,
            source,
        });
        index
    }

    fn mesh_file(&mut self, e: &Elem, props: &mut Props<'_>) -> Result<(String, Vec<u8>)> {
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

    fn obj_mesh(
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

    fn ply_mesh(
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

    // --- bsdfs and textures ---

    fn bsdf(&mut self, e: &Elem) -> Result<usize> {
        let ty = self.required(e, "type")?;
        let n = self.count(&ty);
        let id = self.attr(e, "id")?;
        let name = id.clone().unwrap_or_else(|| format!("{ty}_{n}"));
        let (reflectance, two_sided, specular) = self.bsdf_kind(e, &ty, &name)?;
        let index = self.bsdfs.len();
        let source = self.loc(e);
        self.bsdfs.push(Bsdf {
            name,
            reflectance,
            two_sided,
            specular,
            source,
        });
        self.register(e, id.as_deref(), Def::Bsdf(index))?;
        Ok(index)
    }

    fn nested_bsdfs(&mut self, props: &mut Props<'_>) -> Result<Vec<Bsdf>> {
        let mut out = Vec::new();
        for c in props.take_children(is_bsdf) {
            let i = match &c.reference {
                Some((_, Def::Bsdf(i))) => *i,
                _ => self.bsdf(c.elem)?,
            };
            if let Some(b) = self.bsdfs.get(i) {
                out.push(b.clone());
            }
        }
        Ok(out)
    }

    fn bsdf_kind(&mut self, e: &Elem, ty: &str, name: &str) -> Result<(Rgb, bool, Specular)> {
        let mut props = self.props(e)?;
        let what = format!("bsdf {} ({})", quote(ty), quote(name));
        let mut specular = Specular::None;
        let result = match ty {
            "conductor" | "roughconductor" => {
                let r = self.colour(&mut props, "specular_reflectance", Rgb::ONE)?;
                let r = r.map(|c| c.clamp(0.0, 1.0));
                props.silence();
                self.warn(
                    e,
                    format!(
                        "{what} becomes an ideal mirror of specular reflectance {} for the ray tracer (the metal's complex index of refraction{} is not modelled); the radiosity solve sees it as black",
                        rgb_text(r),
                        if ty == "roughconductor" { " and roughness" } else { "" }
                    ),
                );
                specular = Specular::Mirror { reflectance: r };
                (Rgb::ZERO, false)
            }
            "dielectric" | "roughdielectric" | "thindielectric" => {
                let int = self.ior(&mut props, "int_ior", 1.5046)?;
                let ext = self.ior(&mut props, "ext_ior", 1.000277)?;
                props.silence();
                if ty != "dielectric" {
                    self.warn(
                        e,
                        format!(
                            "{what} is traced as a smooth dielectric ({})",
                            if ty == "thindielectric" {
                                "a thin sheet is refracted as a thick interface"
                            } else {
                                "its roughness is ignored"
                            }
                        ),
                    );
                }
                self.warn(
                    e,
                    format!(
                        "{what}: glass is traced by the ray tracer (index of refraction {}); the radiosity solve sees it as an opaque black surface",
                        num(int / ext)
                    ),
                );
                specular = Specular::Dielectric { ior: int / ext };
                (Rgb::ZERO, false)
            }
            "diffuse" => (
                self.colour(&mut props, "reflectance", Rgb::splat(GREY))?,
                false,
            ),
            "twosided" => {
                let inner = self.nested_bsdfs(&mut props)?;
                if let Some(front) = inner.first() {
                    specular = front.specular;
                }
                match inner.as_slice() {
                    [front] => (front.reflectance, true),
                    [front, back] => {
                        if front.reflectance != back.reflectance {
                            self.warn(
                                e,
                                format!(
                                    "{what}: a different back-side bsdf is not supported; the \
                                     front one ({}) is used on both sides",
                                    quote(&front.name)
                                ),
                            );
                        }
                        (front.reflectance, true)
                    }
                    [] => return Err(self.error(e, "a twosided bsdf needs a nested bsdf")),
                    _ => return Err(self.error(e, "a twosided bsdf takes one or two bsdfs")),
                }
            }
            "plastic" | "roughplastic" => {
                let r = self.colour(&mut props, "diffuse_reflectance", Rgb::splat(GREY))?;
                props.silence();
                self.warn(
                    e,
                    format!(
                        "{what} is not supported by radiosity (diffuse only): its diffuse part is \
                         kept (diffuse_reflectance {}), the specular coating is dropped",
                        rgb_text(r)
                    ),
                );
                (r, false)
            }
            "principled" | "principledthin" => {
                let base = self.colour(&mut props, "base_color", Rgb::splat(GREY))?;
                let metallic = self.colour(&mut props, "metallic", Rgb::ZERO)?.sum() / 3.0;
                let trans = self.colour(&mut props, "spec_trans", Rgb::ZERO)?.sum() / 3.0;
                let r = base * ((1.0 - metallic.clamp(0.0, 1.0)) * (1.0 - trans.clamp(0.0, 1.0)));
                props.silence();
                self.warn(
                    e,
                    format!(
                        "{what} is not supported by radiosity (diffuse only): its diffuse part \
                         base_color × (1 − metallic) × (1 − spec_trans) = {} is kept, specular \
                         reflection and transmission are dropped",
                        rgb_text(r)
                    ),
                );
                (r, false)
            }
            "blendbsdf" => {
                let w = self.colour(&mut props, "weight", Rgb::splat(0.5))?.sum() / 3.0;
                let w = w.clamp(0.0, 1.0);
                let inner = self.nested_bsdfs(&mut props)?;
                let [a, b] = inner.as_slice() else {
                    return Err(self.error(e, "a blendbsdf needs exactly two nested bsdfs"));
                };
                let r = a.reflectance * (1.0 - w) + b.reflectance * w;
                let two = a.two_sided || b.two_sided;
                self.warn(
                    e,
                    format!(
                        "{what} is approximated by one diffuse reflectance, the blend of its two \
                         bsdfs' with weight {}: {}",
                        num(w),
                        rgb_text(r)
                    ),
                );
                (r, two)
            }
            "mask" | "bumpmap" | "normalmap" => {
                let inner = self.nested_bsdfs(&mut props)?;
                let [b] = inner.as_slice() else {
                    return Err(self.error(e, format!("a {ty} bsdf needs one nested bsdf")));
                };
                props.silence();
                let dropped = if ty == "mask" {
                    "its opacity is dropped (the surface is opaque)"
                } else {
                    "bump and normal maps have no effect on flat radiosity elements"
                };
                self.warn(
                    e,
                    format!(
                        "{what} is not supported by radiosity: {dropped}; its nested bsdf {} is \
                         used",
                        quote(&b.name)
                    ),
                );
                specular = b.specular;
                (b.reflectance, b.two_sided)
            }
            _ => {
                props.silence();
                self.warn(
                    e,
                    format!(
                        "{what} is not supported by radiosity (diffuse only) and has no diffuse \
                         part: replaced by a diffuse reflectance of 0.5 grey"
                    ),
                );
                (Rgb::splat(GREY), false)
            }
        };
        self.finish(props);
        Ok((result.0, result.1, specular))
    }

    /// An index of refraction given as a number or as one of Mitsuba's named media.
    fn ior(&mut self, props: &mut Props<'_>, name: &str, default: f64) -> Result<f64> {
        if let Ok(Some(v)) = props.float(name) {
            return Ok(v);
        }
        match props.string(name)? {
            None => Ok(default),
            Some(n) => match n.as_str() {
                "vacuum" => Ok(1.0),
                "air" => Ok(1.000277),
                "water" => Ok(1.3330),
                "acrylic glass" => Ok(1.49),
                "bk7" => Ok(1.5046),
                "fused quartz" => Ok(1.458),
                "diamond" => Ok(2.419),
                "polypropylene" => Ok(1.49),
                "sapphire" => Ok(1.77),
                _ => Err(Error::new(
                    ErrorKind::Parse,
                    format!("unknown index of refraction name '{n}' for {name}"),
                )),
            },
        }
    }

    fn texture(&mut self, e: &Elem) -> Result<Texture> {
        let ty = self.required(e, "type")?;
        let id = self.attr(e, "id")?;
        let mut props = self.props(e)?;
        let texture = match ty.as_str() {
            "bitmap" => {
                let filename = props.string("filename")?.ok_or_else(|| {
                    self.error(e, "a bitmap texture needs <string name=\"filename\" .../>")
                })?;
                let raw = props.boolean("raw")?.unwrap_or(false);
                props.ignore(&["filter_type", "wrap_mode", "format", "to_uv"]);
                let (path, bytes) = self.read_relative(e, &filename)?;
                match bytes.and_then(|b| crate::texture::average_linear(&b, raw)) {
                    Ok(rgb) => Texture {
                        rgb,
                        note: format!(
                            "bitmap texture {} is replaced by its average colour ({}): \
                             radiosity has one reflectance per surface",
                            quote(&path),
                            rgb_text(rgb)
                        ),
                    },
                    Err(reason) => Texture {
                        rgb: Rgb::splat(GREY),
                        note: format!(
                            "bitmap texture {} could not be averaged ({reason}); replaced by 0.5 \
                             grey",
                            quote(&path)
                        ),
                    },
                }
            }
            "checkerboard" => {
                let c0 = self.colour(&mut props, "color0", Rgb::splat(0.4))?;
                let c1 = self.colour(&mut props, "color1", Rgb::splat(0.2))?;
                props.ignore(&["to_uv"]);
                let rgb = (c0 + c1) * 0.5;
                Texture {
                    rgb,
                    note: format!(
                        "checkerboard texture is replaced by its average colour ({})",
                        rgb_text(rgb)
                    ),
                }
            }
            _ => {
                props.silence();
                Texture {
                    rgb: Rgb::splat(GREY),
                    note: format!(
                        "texture {} is not supported; replaced by 0.5 grey",
                        quote(&ty)
                    ),
                }
            }
        };
        self.finish(props);
        self.register(e, id.as_deref(), Def::Texture(texture.clone()))?;
        Ok(texture)
    }

    // --- emitters and sensors ---

    fn top_emitter(&mut self, e: &Elem) -> Result<()> {
        let ty = self.required(e, "type")?;
        let id = self.attr(e, "id")?;
        self.register(e, id.as_deref(), Def::Other("emitter"))?;
        let message = if ty == "area" {
            "an area emitter outside a <shape> has no surface to emit from; it is dropped"
                .to_owned()
        } else {
            format!(
                "emitter {} is not supported by radiosity, which needs emitting surfaces (area \
                 emitters inside shapes); it is dropped",
                quote(&ty)
            )
        };
        self.warn(e, message);
        Ok(())
    }

    fn film(&mut self, e: &Elem) -> Result<(u32, u32)> {
        let mut props = self.props(e)?;
        let size = |v: Option<i64>, default: u32, key: &str| -> Result<u32> {
            match v {
                None => Ok(default),
                Some(v) if (1..=1 << 20).contains(&v) => Ok(v as u32),
                Some(v) => Err(self.error(e, format!("film {key} must be 1..=1048576, got {v}"))),
            }
        };
        let width = size(props.integer("width")?, DEFAULT_FILM.0, "width")?;
        let height = size(props.integer("height")?, DEFAULT_FILM.1, "height")?;
        props.silence();
        self.finish(props);
        Ok((width, height))
    }

    fn sensor(&mut self, e: &Elem) -> Result<()> {
        let ty = self.required(e, "type")?;
        let n = self.count(&ty);
        let id = self.attr(e, "id")?;
        self.register(e, id.as_deref(), Def::Other("sensor"))?;
        if ty != "perspective" && ty != "thinlens" {
            self.warn(
                e,
                format!(
                    "sensor {} is not supported (only perspective cameras become views); dropped",
                    quote(&ty)
                ),
            );
            return Ok(());
        }
        let name = id.unwrap_or_else(|| format!("{ty}_{n}"));
        let mut props = self.props(e)?;
        let to_world = props.transform("to_world")?.unwrap_or(Mat4::IDENTITY);
        let films = props.take_children(|c| is_nested(c, "film"));
        let (width, height) = match films.first() {
            Some(c) => self.film(c.elem)?,
            None => DEFAULT_FILM,
        };
        props.take_children(|c| is_nested(c, "sampler"));
        let fov = props.float("fov")?;
        let focal = props.string("focal_length")?;
        let axis = props.string("fov_axis")?;
        let aspect = f64::from(width) / f64::from(height);
        let (fov, axis) = match (fov, focal) {
            (Some(_), Some(_)) => {
                return Err(self.error(e, "give either 'fov' or 'focal_length', not both"))
            }
            (Some(fov), None) => {
                if !(fov > 0.0 && fov < 180.0) {
                    return Err(self.error(
                        e,
                        format!("fov must be between 0 and 180 degrees, got {}", num(fov)),
                    ));
                }
                let axis = axis.unwrap_or_else(|| "x".into()).to_ascii_lowercase();
                let axis = match axis.as_str() {
                    "smaller" if aspect > 1.0 => "y".to_owned(),
                    "smaller" => "x".to_owned(),
                    "larger" if aspect > 1.0 => "x".to_owned(),
                    "larger" => "y".to_owned(),
                    _ => axis,
                };
                (fov, axis)
            }
            (None, focal) => {
                let f = focal.unwrap_or_else(|| "50mm".into());
                let mm = f.trim().strip_suffix("mm").unwrap_or(f.trim());
                let value: f64 = mm
                    .trim()
                    .parse()
                    .ok()
                    .filter(|v: &f64| *v > 0.0 && v.is_finite())
                    .ok_or_else(|| {
                        self.error(
                            e,
                            format!(
                                "focal_length must be a positive length in mm such as \
                                 \"50mm\", got {}",
                                quote(&f)
                            ),
                        )
                    })?;
                let diag = (36.0f64 * 36.0 + 24.0 * 24.0).sqrt();
                (
                    (diag / (2.0 * value)).atan().to_degrees() * 2.0,
                    "diagonal".to_owned(),
                )
            }
        };
        let half = (0.5 * fov).to_radians().tan();
        let horizontal = match axis.as_str() {
            "x" => fov,
            "y" => 2.0 * (half * aspect).atan().to_degrees(),
            "diagonal" => {
                let width = 2.0 * half / (1.0 + 1.0 / (aspect * aspect)).sqrt();
                2.0 * (0.5 * width).atan().to_degrees()
            }
            other => {
                return Err(self.error(
                    e,
                    format!(
                        "fov_axis must be x, y, diagonal, smaller or larger, got {}",
                        quote(other)
                    ),
                ))
            }
        };
        props.ignore(&[
            "near_clip",
            "far_clip",
            "shutter_open",
            "shutter_close",
            "srf",
        ]);
        for key in ["principal_point_offset_x", "principal_point_offset_y"] {
            if props.float(key)?.is_some_and(|v| v != 0.0) {
                self.warn(e, format!("{key} is not supported; the view is centred"));
            }
        }
        if ty == "thinlens" {
            props.ignore(&["aperture_radius", "focus_distance"]);
            self.warn(
                e,
                "thinlens sensor: depth of field is ignored, it is a pinhole view",
            );
        }
        self.finish(props);
        let eye = to_world.point(Vec3::ZERO);
        let dir = to_world.vector(Vec3::Z);
        let up = to_world.vector(Vec3::Y);
        let ok = eye.is_finite()
            && dir.is_finite()
            && up.is_finite()
            && up.cross(dir).length() > 1e-12 * up.length() * dir.length();
        if !ok {
            return Err(self.error(e, "the sensor's to_world transform is degenerate"));
        }
        self.desc.cameras.push(CameraDesc {
            name,
            eye,
            target: eye + dir,
            up,
            fov_degrees: horizontal,
        });
        Ok(())
    }
}

// ---------------------------------------------------------------------------------------
// Small helpers.

fn loc(file: &str, line: u32) -> SourceLoc {
    SourceLoc {
        file: file.to_owned(),
        line: line.max(1),
    }
}

fn parse_error(location: SourceLoc, message: impl Into<String>) -> Error {
    Error::at(ErrorKind::Parse, location, message)
}

fn warning(location: SourceLoc, message: impl Into<String>) -> Warning {
    Warning {
        message: message.into(),
        location: Some(location),
    }
}

/// A number for messages: at most 4 decimals, trailing zeros dropped.
fn num(v: f64) -> String {
    let s = format!("{v:.4}");
    let s = if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_owned()
    } else {
        s
    };
    if s == "-0" {
        "0".into()
    } else {
        s
    }
}

fn rgb_text(c: Rgb) -> String {
    format!("{}, {}, {}", num(c.0[0]), num(c.0[1]), num(c.0[2]))
}

/// Numbers separated by commas and/or whitespace; `None` if any is not a finite number.
fn numbers(text: &str) -> Option<Vec<f64>> {
    text.split(|c: char| c == ',' || c.is_whitespace())
        .filter(|t| !t.is_empty())
        .map(|t| t.parse::<f64>().ok().filter(|v| v.is_finite()))
        .collect()
}

fn hex_colour(text: &str) -> Option<Rgb> {
    let h = text.strip_prefix('#')?;
    if h.len() != 6 || !h.bytes().all(|b| b.is_ascii_hexdigit()) {
        return None;
    }
    let c = |i: usize| {
        u8::from_str_radix(&h[i..i + 2], 16)
            .ok()
            .map(|v| f64::from(v) / 255.0)
    };
    Some(Rgb::new(c(0)?, c(2)?, c(4)?))
}

/// `toWorld` → `to_world`.
fn snake_case(s: &str) -> String {
    let mut out = String::with_capacity(s.len() + 4);
    for c in s.chars() {
        if c.is_ascii_uppercase() {
            out.push('_');
            out.push(c.to_ascii_lowercase());
        } else {
            out.push(c);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use radiosity::geometry::polygon::{centroid, newell};

    const FILE: &str = "scene.xml";

    fn parse_opts(
        xml: &str,
        files: &[(&str, &[u8])],
        options: &MitsubaOptions,
    ) -> Result<SceneDesc> {
        let files: HashMap<String, Vec<u8>> = files
            .iter()
            .map(|(n, b)| (n.to_string(), b.to_vec()))
            .collect();
        let mut read = |p: &str| {
            files
                .get(p)
                .cloned()
                .ok_or_else(|| format!("no file {p:?}"))
        };
        parse_mitsuba(xml.as_bytes(), FILE, options, &mut read)
    }
    fn parse_with(xml: &str, files: &[(&str, &[u8])]) -> Result<SceneDesc> {
        parse_opts(xml, files, &MitsubaOptions::default())
    }
    fn parse(xml: &str) -> Result<SceneDesc> {
        parse_with(xml, &[])
    }
    fn scene(body: &str) -> String {
        format!("<scene version=\"3.0.0\">\n{body}\n</scene>\n")
    }
    fn object<'d>(d: &'d SceneDesc, name: &str) -> &'d ObjectDesc {
        d.objects
            .iter()
            .find(|o| o.name == name)
            .unwrap_or_else(|| {
                panic!(
                    "no object {name:?} in {:?}",
                    d.objects.iter().map(|o| &o.name).collect::<Vec<_>>()
                )
            })
    }
    fn points(d: &SceneDesc, f: &FaceDesc) -> Vec<Vec3> {
        f.vertices
            .iter()
            .map(|&v| d.positions[v as usize])
            .collect()
    }
    fn material<'d>(d: &'d SceneDesc, o: &ObjectDesc) -> &'d MaterialDesc {
        &d.materials[o.faces[0].material as usize]
    }
    fn normal(d: &SceneDesc, f: &FaceDesc) -> Vec3 {
        newell(&points(d, f)).normalize()
    }
    fn near(a: Vec3, b: Vec3) -> bool {
        (a - b).length() < 1e-9
    }
    fn warnings<'d>(d: &'d SceneDesc, needle: &str) -> Vec<&'d Warning> {
        d.warnings
            .iter()
            .filter(|w| w.message.contains(needle))
            .collect()
    }
    fn expect_error(
        xml: &str,
        files: &[(&str, &[u8])],
        file: &str,
        line: u32,
        needle: &str,
    ) -> Error {
        let err = parse_with(xml, files).expect_err("expected an error");
        assert_eq!(err.kind, ErrorKind::Parse, "{err}");
        let l = err.location.clone().expect("errors have locations");
        assert_eq!((l.file.as_str(), l.line), (file, line), "{err}");
        assert!(
            err.message.contains(needle),
            "{err:?} should mention {needle:?}"
        );
        err
    }
    /// Same set of points, in any order.
    fn same_points(got: &[Vec3], want: &[Vec3]) {
        assert_eq!(got.len(), want.len());
        for w in want {
            assert!(got.iter().any(|g| near(*g, *w)), "{w} not in {got:?}");
        }
    }
    fn assert_closed_outward(d: &SceneDesc, o: &ObjectDesc, centre: Vec3) {
        let mut edges: HashMap<(u32, u32), u32> = HashMap::new();
        for f in &o.faces {
            let n = f.vertices.len();
            for k in 0..n {
                *edges
                    .entry((f.vertices[k], f.vertices[(k + 1) % n]))
                    .or_default() += 1;
            }
        }
        for (&(a, b), &count) in &edges {
            assert_eq!(count, 1, "directed edge {a}->{b} used {count} times");
            assert_eq!(
                edges.get(&(b, a)),
                Some(&1),
                "edge {a}-{b} is not shared by two faces"
            );
        }
        for f in &o.faces {
            let p = points(d, f);
            assert!(
                (centroid(&p) - centre).dot(newell(&p)) > 0.0,
                "face {:?} points inward",
                f.vertices
            );
        }
    }

    const CORNELL: &str = r#"<?xml version="1.0" encoding="utf-8"?>
<scene version="3.0.0">
    <default name="white_r" value="0.75"/>
    <bsdf type="twosided" id="white">
        <bsdf type="diffuse">
            <rgb name="reflectance" value="$white_r, 0.7, 0.65"/>
        </bsdf>
    </bsdf>
    <bsdf type="diffuse" id="red">
        <rgb name="reflectance" value="0.6 0.05 0.05"/>
    </bsdf>
    <sensor type="perspective" id="cam">
        <float name="fov" value="40"/>
        <string name="fov_axis" value="x"/>
        <transform name="to_world">
            <lookat origin="0, 1, 3.5" target="0, 1, 0" up="0, 1, 0"/>
        </transform>
        <sampler type="independent"><integer name="sample_count" value="64"/></sampler>
        <film type="hdrfilm">
            <integer name="width" value="512"/>
            <integer name="height" value="384"/>
            <rfilter type="gaussian"/>
        </film>
    </sensor>
    <integrator type="path"><integer name="max_depth" value="8"/></integrator>
    <shape type="rectangle" id="floor">
        <transform name="to_world"><rotate x="1" angle="-90"/></transform>
        <ref id="white"/>
    </shape>
    <shape type="rectangle" id="ceiling">
        <transform name="to_world"><rotate x="1" angle="90"/><translate y="2"/></transform>
        <ref id="white"/>
    </shape>
    <shape type="rectangle" id="back">
        <transform name="to_world"><translate y="1" z="-1"/></transform>
        <ref id="white"/>
    </shape>
    <shape type="rectangle" id="left">
        <transform name="to_world"><rotate y="1" angle="90"/><translate x="-1" y="1"/></transform>
        <ref name="bsdf" id="red"/>
    </shape>
    <shape type="rectangle" id="light">
        <transform name="to_world">
            <scale x="0.25" y="0.2"/>
            <rotate x="1" angle="90"/>
            <translate x="0.1" y="1.99" z="0.05"/>
        </transform>
        <bsdf type="diffuse"><float name="reflectance" value="0.78"/></bsdf>
        <emitter type="area"><rgb name="radiance" value="17, 12, 4"/></emitter>
    </shape>
</scene>
"#;

    #[test]
    fn cornell_box_of_rectangles() {
        let d = parse(CORNELL).unwrap();
        assert!(d.warnings.is_empty(), "{:?}", d.warnings);
        assert_eq!(d.metres_per_unit, 1.0);
        assert_eq!(d.objects.len(), 5);
        assert_eq!(d.objects.iter().map(|o| o.faces.len()).sum::<usize>(), 5);
        assert_eq!(d.positions.len(), 20);

        // Floor: y = 0, facing up; ceiling facing down at y = 2; back wall facing +z.
        let floor = object(&d, "floor");
        assert!(near(normal(&d, &floor.faces[0]), Vec3::Y));
        assert!(points(&d, &floor.faces[0])
            .iter()
            .all(|p| p.y.abs() < 1e-12));
        let ceiling = object(&d, "ceiling");
        assert!(near(normal(&d, &ceiling.faces[0]), -Vec3::Y));
        assert!(points(&d, &ceiling.faces[0])
            .iter()
            .all(|p| (p.y - 2.0).abs() < 1e-12));
        assert!(near(normal(&d, &object(&d, "back").faces[0]), Vec3::Z));
        assert!(near(normal(&d, &object(&d, "left").faces[0]), Vec3::X));

        // Light: scaled, rotated to face down, translated.
        let light = object(&d, "light");
        let corners = points(&d, &light.faces[0]);
        let want: Vec<Vec3> = [(-0.15, -0.15), (0.35, -0.15), (0.35, 0.25), (-0.15, 0.25)]
            .iter()
            .map(|&(x, z)| Vec3::new(x, 1.99, z))
            .collect();
        same_points(&corners, &want);
        assert!(near(normal(&d, &light.faces[0]), -Vec3::Y));
        assert_eq!(
            light.faces[0].source,
            SourceLoc {
                file: FILE.into(),
                line: 42
            }
        );

        // Materials.
        let white = material(&d, floor);
        assert_eq!(white.name, "white");
        assert_eq!(white.reflectance, Rgb::new(0.75, 0.7, 0.65));
        assert!(white.two_sided);
        assert!(white.emission.is_zero());
        assert_eq!(
            floor.faces[0].material, ceiling.faces[0].material,
            "one material per bsdf"
        );
        let red = material(&d, object(&d, "left"));
        assert_eq!(
            (red.reflectance, red.two_sided),
            (Rgb::new(0.6, 0.05, 0.05), false)
        );
        let lamp = material(&d, light);
        assert_eq!(lamp.reflectance, Rgb::splat(0.78));
        assert_eq!(lamp.emission, Rgb::new(17.0, 12.0, 4.0));
        assert!(!lamp.two_sided);
        assert_eq!(lamp.name, "diffuse_2@light");

        // Camera.
        assert_eq!(d.cameras.len(), 1);
        let cam = &d.cameras[0];
        assert_eq!(cam.name, "cam");
        assert!(near(cam.eye, Vec3::new(0.0, 1.0, 3.5)));
        assert!(near(cam.target, Vec3::new(0.0, 1.0, 2.5)));
        assert!(near(cam.up.normalize(), Vec3::Y));
        assert!((cam.fov_degrees - 40.0).abs() < 1e-12);

        // The result is a valid scene.
        let built = radiosity::scene::Scene::build(&d);
        assert!(built.is_ok(), "{:?}", built.err());
    }

    fn camera_with(fov: &str, extra: &str, width: u32, height: u32) -> CameraDesc {
        let xml = scene(&format!(
            "<sensor type=\"perspective\">{fov}{extra}<film type=\"hdrfilm\">\
             <integer name=\"width\" value=\"{width}\"/><integer name=\"height\" value=\"{height}\"/></film></sensor>"
        ));
        let d = parse(&xml).unwrap();
        assert!(d.warnings.is_empty(), "{:?}", d.warnings);
        d.cameras[0].clone()
    }

    #[test]
    fn horizontal_fov_from_each_fov_axis() {
        let fov = "<float name=\"fov\" value=\"30\"/>";
        let axis = |a: &str| format!("<string name=\"fov_axis\" value=\"{a}\"/>");
        let from_vertical =
            |v: f64, aspect: f64| 2.0 * ((0.5 * v).to_radians().tan() * aspect).atan().to_degrees();
        let close = |a: f64, b: f64| assert!((a - b).abs() < 1e-9, "{a} vs {b}");
        close(camera_with(fov, &axis("x"), 1024, 768).fov_degrees, 30.0);
        close(camera_with(fov, "", 1024, 768).fov_degrees, 30.0);
        let y = camera_with(fov, &axis("y"), 1024, 768).fov_degrees;
        close(y, from_vertical(30.0, 4.0 / 3.0));
        assert!(y > 38.0 && y < 40.0, "{y}");
        // smaller/larger pick the shorter/longer side.
        close(camera_with(fov, &axis("smaller"), 1024, 768).fov_degrees, y);
        close(
            camera_with(fov, &axis("larger"), 1024, 768).fov_degrees,
            30.0,
        );
        close(
            camera_with(fov, &axis("smaller"), 768, 1024).fov_degrees,
            30.0,
        );
        close(
            camera_with(fov, &axis("larger"), 768, 1024).fov_degrees,
            from_vertical(30.0, 0.75),
        );
        // Diagonal: the width is 4/5 of a 4:3 diagonal.
        let diag = camera_with(fov, &axis("diagonal"), 800, 600).fov_degrees;
        close(
            (0.5 * diag).to_radians().tan(),
            0.8 * (15.0f64).to_radians().tan(),
        );
        // Default: Mitsuba's 768 × 576 film and a 50 mm focal length (diagonal fov).
        let d = parse(&scene("<sensor type=\"perspective\"/>")).unwrap();
        let expect = 2.0
            * (0.8 * (36.0f64 * 36.0 + 24.0 * 24.0).sqrt() / 100.0)
                .atan()
                .to_degrees();
        close(d.cameras[0].fov_degrees, expect);
        assert_eq!(d.cameras[0].name, "perspective_0");
        assert!(near(d.cameras[0].target, Vec3::Z));
    }

    #[test]
    fn cube_and_sphere_are_closed_with_outward_normals() {
        let d = parse(&scene(
            r#"<shape type="cube" id="c"><transform name="to_world"><scale value="0.5 1 2"/><translate x="3"/></transform></shape>
<shape type="cube" id="mirrored"><transform name="to_world"><scale x="-1"/></transform></shape>
<shape type="sphere" id="s"><point name="center" x="1" y="2" z="3"/><float name="radius" value="0.5"/></shape>
<shape type="sphere" id="e"><transform name="to_world"><scale value="1 2 -3"/><translate value="0, 0, 5"/></transform></shape>
<shape type="disk" id="d"><transform name="to_world"><translate z="7"/></transform></shape>"#,
        ))
        .unwrap();
        let cube = object(&d, "c");
        assert_eq!(cube.faces.len(), 6);
        assert!(cube.faces.iter().all(|f| f.vertices.len() == 4));
        assert_closed_outward(&d, cube, Vec3::new(3.0, 0.0, 0.0));
        assert_closed_outward(&d, object(&d, "mirrored"), Vec3::ZERO);
        let s = object(&d, "s");
        // 32 segments around, 16 rings: 2 caps of 32 triangles and 14 bands of 32 quads.
        assert_eq!(s.faces.len(), 32 * 16);
        assert_eq!(s.faces.iter().filter(|f| f.vertices.len() == 3).count(), 64);
        assert_closed_outward(&d, s, Vec3::new(1.0, 2.0, 3.0));
        for f in &s.faces {
            for p in points(&d, f) {
                assert!(((p - Vec3::new(1.0, 2.0, 3.0)).length() - 0.5).abs() < 1e-12);
            }
            let p = points(&d, f);
            assert!(polygon::planarity_error(&p) < 1e-12, "quads are planar");
        }
        assert_closed_outward(&d, object(&d, "e"), Vec3::new(0.0, 0.0, 5.0));
        let disk = object(&d, "d");
        assert_eq!(disk.faces.len(), 32);
        assert!(disk.faces.iter().all(|f| near(normal(&d, f), Vec3::Z)));
        assert!(
            radiosity::scene::Scene::build(&d).is_err(),
            "no emitter: the builder says so"
        );

        // Tessellation options.
        let options = MitsubaOptions {
            sphere_segments: 8,
            disk_segments: 5,
            ..MitsubaOptions::default()
        };
        let d = parse_opts(
            &scene("<shape type=\"sphere\"/><shape type=\"disk\"/>"),
            &[],
            &options,
        )
        .unwrap();
        assert_eq!(object(&d, "sphere_0").faces.len(), 8 * 4);
        assert_closed_outward(&d, object(&d, "sphere_0"), Vec3::ZERO);
        assert_eq!(object(&d, "disk_0").faces.len(), 5);
    }

    #[test]
    fn transforms_compose_in_document_order() {
        let corner = |t: &str| {
            let d = parse(&scene(&format!(
                "<shape type=\"rectangle\"><transform name=\"to_world\">{t}</transform></shape>"
            )))
            .unwrap();
            // Local corner (1, 1, 0) is vertex 2.
            d.positions[2]
        };
        assert!(near(
            corner("<scale value=\"2\"/><translate x=\"1\"/>"),
            Vec3::new(3.0, 2.0, 0.0)
        ));
        assert!(near(
            corner("<translate x=\"1\"/><scale value=\"2\"/>"),
            Vec3::new(4.0, 2.0, 0.0)
        ));
        assert!(near(
            corner("<rotate z=\"1\" angle=\"90\"/>"),
            Vec3::new(-1.0, 1.0, 0.0)
        ));
        assert!(near(
            corner("<rotate value=\"0 0 2\" angle=\"180\"/>"),
            Vec3::new(-1.0, -1.0, 0.0)
        ));
        assert!(near(
            corner("<matrix value=\"1 0 0 5  0 2 0 0  0 0 1 -1  0 0 0 1\"/>"),
            Vec3::new(6.0, 2.0, -1.0)
        ));
        assert!(near(
            corner("<scale x=\"3\"/><translate value=\"1, 2, 3\"/>"),
            Vec3::new(4.0, 3.0, 3.0)
        ));
        // lookat: the local +z axis points at the target.
        let d = parse(&scene(
            "<shape type=\"rectangle\"><transform name=\"to_world\"><lookat origin=\"1 1 1\" target=\"1 5 1\" up=\"0 0 1\"/></transform></shape>",
        ))
        .unwrap();
        assert!(near(normal(&d, &d.objects[0].faces[0]), Vec3::Y));
        assert!(near(
            centroid(&points(&d, &d.objects[0].faces[0])),
            Vec3::ONE
        ));
    }

    #[test]
    fn flip_normals_and_mirrors() {
        let d = parse(&scene(
            r#"<shape type="rectangle" id="flipped"><boolean name="flip_normals" value="true"/></shape>
<shape type="rectangle" id="mirrored"><transform name="to_world"><scale z="-1" x="-1" y="-1"/></transform></shape>"#,
        ))
        .unwrap();
        assert!(near(normal(&d, &object(&d, "flipped").faces[0]), -Vec3::Z));
        // Mitsuba transforms the normal: a point reflection turns +z into -z.
        assert!(near(normal(&d, &object(&d, "mirrored").faces[0]), -Vec3::Z));
    }

    #[test]
    fn defaults_and_substitution() {
        // The first <default> of a name wins; `$halfway` is not `$half` followed by "way".
        let d = parse(&scene(
            r#"<default name="r" value="0.25"/>
<default name="r" value="0.9"/>
<default name="half" value="0.5"/>
<default name="halfway" value="7"/>
<default name="s" value="rectangle"/>
<bsdf type="diffuse" id="m"><rgb name="reflectance" value="$r, $half, $r"/></bsdf>
<shape type="$s" id="a_$s"><transform name="to_world"><translate x="$half" y="$halfway"/></transform><ref id="m"/></shape>"#,
        ))
        .unwrap();
        let o = object(&d, "a_rectangle");
        assert_eq!(material(&d, o).reflectance, Rgb::new(0.25, 0.5, 0.25));
        assert!(near(
            d.positions[o.faces[0].vertices[2] as usize],
            Vec3::new(1.5, 8.0, 0.0)
        ));

        expect_error(
            &scene("<shape type=\"rectangle\">\n<float name=\"x\" value=\"$nope\"/></shape>"),
            &[],
            FILE,
            3,
            "$nope",
        );
    }

    #[test]
    fn references_and_unknown_ids() {
        let d = parse(&scene(
            r#"<bsdf type="diffuse" id="grey"><spectrum name="reflectance" value="0.3"/></bsdf>
<texture type="checkerboard" id="check"><rgb name="color0" value="0.6"/><rgb name="color1" value="0.2 0.4 0"/></texture>
<bsdf type="diffuse" id="checked"><ref name="reflectance" id="check"/></bsdf>
<shape type="rectangle" id="a"><ref id="grey"/></shape>
<shape type="rectangle" id="b"><ref id="checked"/></shape>"#,
        ))
        .unwrap();
        assert_eq!(material(&d, object(&d, "a")).reflectance, Rgb::splat(0.3));
        let checked = material(&d, object(&d, "b")).reflectance;
        assert!(near(Vec3::from_array(checked.0), Vec3::new(0.4, 0.5, 0.3)));
        let w = warnings(&d, "checkerboard");
        assert_eq!(w.len(), 1, "{:?}", d.warnings);
        assert_eq!(w[0].location.as_ref().unwrap().line, 4);

        let xml = scene("<bsdf type=\"diffuse\" id=\"grey\"/>\n<shape type=\"rectangle\">\n\n  <ref id=\"gray\"/>\n</shape>");
        let err = expect_error(&xml, &[], FILE, 5, "\"gray\"");
        assert!(err.message.contains("unknown id"), "{err}");
        // An id is defined only after its element: no forward references.
        expect_error(
            &scene("<shape type=\"rectangle\"><ref id=\"later\"/></shape>\n<bsdf type=\"diffuse\" id=\"later\"/>"),
            &[],
            FILE,
            2,
            "later",
        );
        expect_error(
            &scene("<bsdf type=\"diffuse\" id=\"x\"/>\n<bsdf type=\"diffuse\" id=\"x\"/>"),
            &[],
            FILE,
            3,
            "already used at scene.xml:2",
        );
    }

    #[test]
    fn includes_are_read_through_the_callback() {
        let inc = b"<scene version=\"3.0.0\">\n  <bsdf type=\"diffuse\" id=\"shared\"><rgb name=\"reflectance\" value=\"0.1 0.2 0.3\"/></bsdf>\n  <shape type=\"obj\"><string name=\"filename\" value=\"quad.obj\"/></shape>\n</scene>\n";
        let obj = b"v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n";
        let xml = scene("<include filename=\"./parts/../parts/inc.xml\"/>\n<shape type=\"cube\"><ref id=\"shared\"/></shape>");
        // quad.obj is looked up next to inc.xml first, then in the scene folder.
        for quad in ["parts/quad.obj", "quad.obj"] {
            let d = parse_with(&xml, &[("parts/inc.xml", inc), (quad, obj)]).unwrap();
            assert_eq!(d.objects.len(), 2);
            assert_eq!(
                material(&d, object(&d, "cube_0")).reflectance,
                Rgb::new(0.1, 0.2, 0.3)
            );
            assert_eq!(
                object(&d, "obj_0").faces[0].source,
                SourceLoc {
                    file: quad.into(),
                    line: 5
                }
            );
        }
        // Errors inside an included file name that file and line.
        let bad = b"<scene version=\"3.0.0\">\n\n  <shape type=\"rectangle\"><ref id=\"none\"/></shape>\n</scene>";
        expect_error(&xml, &[("parts/inc.xml", bad)], "parts/inc.xml", 3, "none");
        // A missing include is an error at the include line.
        expect_error(&xml, &[], FILE, 2, "cannot read included file");
        // Messages name included files relative to the scene file's folder.
        let files: HashMap<&str, &[u8]> = [("parts/inc.xml", bad.as_slice())].into();
        let mut read = |p: &str| {
            files
                .get(p)
                .map(|b| b.to_vec())
                .ok_or_else(|| "missing".to_string())
        };
        let err = parse_mitsuba(
            xml.as_bytes(),
            "scenes/main.xml",
            &MitsubaOptions::default(),
            &mut read,
        )
        .unwrap_err();
        assert_eq!(err.location.unwrap().file, "scenes/parts/inc.xml");
    }

    #[test]
    fn include_recursion_is_an_error_naming_the_chain() {
        let a = b"<scene version=\"3.0.0\">\n  <include filename=\"b.xml\"/>\n</scene>";
        let b = b"<scene version=\"3.0.0\">\n\n  <include filename=\"a.xml\"/>\n</scene>";
        let xml = scene("<include filename=\"a.xml\"/>");
        let err = expect_error(
            &xml,
            &[("a.xml", a), ("b.xml", b)],
            "b.xml",
            3,
            "include recursion",
        );
        assert!(
            err.message
                .contains("scene.xml includes a.xml includes b.xml includes a.xml"),
            "{err}"
        );
        // Including the scene itself.
        expect_error(
            &scene("<include filename=\"scene.xml\"/>"),
            &[],
            FILE,
            2,
            "recursion",
        );
        // The same file twice (not recursive) is fine.
        let leaf = b"<scene version=\"3.0.0\"><shape type=\"rectangle\"/></scene>";
        let d = parse_with(
            &scene("<include filename=\"l.xml\"/><include filename=\"l.xml\"/>"),
            &[("l.xml", leaf)],
        )
        .unwrap();
        assert_eq!(d.objects.len(), 2);
    }

    #[test]
    fn includes_nest_at_most_16_deep() {
        let chain: Vec<(String, Vec<u8>)> = (0..20)
            .map(|i| {
                let body = format!(
                    "<scene version=\"3.0.0\">\n<include filename=\"i{}.xml\"/>\n</scene>",
                    i + 1
                );
                (format!("i{i}.xml"), body.into_bytes())
            })
            .collect();
        let files: Vec<(&str, &[u8])> = chain
            .iter()
            .map(|(n, b)| (n.as_str(), b.as_slice()))
            .collect();
        let err = expect_error(
            &scene("<include filename=\"i0.xml\"/>"),
            &files,
            "i15.xml",
            2,
            "more than 16 deep",
        );
        assert!(err.message.contains("includes"), "{err}");
    }

    #[test]
    fn paths_outside_the_scene_folder_need_the_option() {
        let leaf: &[u8] = b"<scene version=\"3.0.0\"><shape type=\"rectangle\"/></scene>";
        for (path, needle) in [
            ("../up.xml", "'..'"),
            ("/abs/up.xml", "absolute"),
            ("C:\\x.xml", "absolute"),
            ("a/../../up.xml", "'..'"),
        ] {
            let xml = scene(&format!("<include filename=\"{path}\"/>"));
            let err = expect_error(&xml, &[], FILE, 2, needle);
            assert!(err.message.contains("--allow-outside-paths"), "{err}");
            let allowed = MitsubaOptions {
                allow_outside_paths: true,
                ..MitsubaOptions::default()
            };
            // Allowed, the path is still normalised.
            let want = match path {
                "a/../../up.xml" => "../up.xml",
                "C:\\x.xml" => "C:/x.xml",
                _ => path,
            };
            let d = parse_opts(&xml, &[(want, leaf)], &allowed).unwrap();
            assert_eq!(d.objects.len(), 1, "{path}");
        }
    }

    /// A scene in a subfolder of the root (listed by a `.toml` scene) resolves its paths
    /// from its own folder but may reach anywhere inside the root, and no further; its
    /// messages name files as the user sees them.
    #[test]
    fn a_scene_in_a_subfolder_of_the_root_may_reach_the_whole_root() {
        let inc: &[u8] = b"<scene version=\"3.0.0\">\n<shape type=\"obj\"><string name=\"filename\" value=\"quad.obj\"/></shape>\n</scene>";
        let quad: &[u8] = b"v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n";
        let files: HashMap<&str, &[u8]> =
            [("shared/inc.xml", inc), ("rooms/quad.obj", quad)].into();
        let mut asked = Vec::new();
        let mut read = |p: &str| {
            asked.push(p.to_owned());
            files
                .get(p)
                .map(|b| b.to_vec())
                .ok_or_else(|| format!("no file {p:?}"))
        };
        let options = MitsubaOptions {
            dir: "rooms".into(),
            ..MitsubaOptions::default()
        };
        let xml = scene("<include filename=\"../shared/inc.xml\"/>");
        let d = parse_mitsuba(xml.as_bytes(), "top/rooms/scene.xml", &options, &mut read).unwrap();
        // quad.obj: next to inc.xml first, then in the scene file's folder.
        assert_eq!(
            asked,
            ["shared/inc.xml", "shared/quad.obj", "rooms/quad.obj"]
        );
        assert_eq!(
            object(&d, "obj_0").faces[0].source.file,
            "top/rooms/quad.obj"
        );
        // Above the root is outside, even though it is inside the scene file's parent.
        let xml = scene("<include filename=\"../../up.xml\"/>");
        let err = parse_mitsuba(xml.as_bytes(), "top/rooms/scene.xml", &options, &mut |_| {
            Err("unread".into())
        })
        .unwrap_err();
        assert!(err.message.contains("outside the scene's folder"), "{err}");
    }

    #[test]
    fn unsupported_bsdfs_warn_and_substitute() {
        let d = parse(&scene(
            r#"<shape type="rectangle" id="metal"><bsdf type="roughconductor"><string name="material" value="Au"/></bsdf></shape>
<shape type="rectangle" id="plastic"><bsdf type="plastic"><rgb name="diffuse_reflectance" value="0.1, 0.2, 0.3"/></bsdf></shape>
<shape type="rectangle" id="glass"><bsdf type="twosided"><bsdf type="dielectric"/></bsdf></shape>
<shape type="rectangle" id="blend"><bsdf type="blendbsdf"><float name="weight" value="0.25"/>
  <bsdf type="diffuse"><float name="reflectance" value="0.8"/></bsdf><bsdf type="diffuse"><float name="reflectance" value="0.4"/></bsdf></bsdf></shape>
<shape type="rectangle" id="principled"><bsdf type="principled"><rgb name="base_color" value="0.8"/><float name="metallic" value="0.5"/></bsdf></shape>
<shape type="rectangle" id="textured"><bsdf type="diffuse"><texture type="bitmap" name="reflectance"><string name="filename" value="wood.png"/></texture></bsdf></shape>"#,
        ))
        .unwrap();
        let w = warnings(&d, "roughconductor");
        assert_eq!(w.len(), 1, "{:?}", d.warnings);
        assert!(w[0].message.contains("ideal mirror"), "{}", w[0]);
        assert_eq!(w[0].location.as_ref().unwrap().line, 2);
        let metal = material(&d, object(&d, "metal"));
        assert_eq!(metal.reflectance, Rgb::ZERO);
        assert_eq!(
            metal.specular,
            Specular::Mirror {
                reflectance: Rgb::ONE
            }
        );
        assert!(
            warnings(&d, "\"material\"").is_empty(),
            "the plugin warning covers its parameters"
        );

        let w = warnings(&d, "plastic");
        assert_eq!(w.len(), 1, "{:?}", d.warnings);
        assert!(w[0].message.contains("diffuse_reflectance"), "{}", w[0]);
        assert_eq!(
            material(&d, object(&d, "plastic")).reflectance,
            Rgb::new(0.1, 0.2, 0.3)
        );

        assert_eq!(warnings(&d, "dielectric").len(), 1);
        let glass = material(&d, object(&d, "glass"));
        assert!(glass.two_sided);
        assert_eq!(glass.reflectance, Rgb::ZERO);
        let Specular::Dielectric { ior } = glass.specular else {
            panic!("{:?}", glass.specular)
        };
        assert!((ior - 1.5046 / 1.000277).abs() < 1e-12, "{ior}");

        assert_eq!(warnings(&d, "blendbsdf").len(), 1);
        assert!((material(&d, object(&d, "blend")).reflectance.0[0] - 0.7).abs() < 1e-12);
        assert_eq!(warnings(&d, "principled").len(), 1);
        assert!((material(&d, object(&d, "principled")).reflectance.0[1] - 0.4).abs() < 1e-12);

        let w = warnings(&d, "wood.png");
        assert_eq!(w.len(), 1, "{:?}", d.warnings);
        assert!(w[0].message.contains("0.5 grey"), "{}", w[0]);
        assert_eq!(
            material(&d, object(&d, "textured")).reflectance,
            Rgb::splat(0.5)
        );
    }

    #[test]
    fn bitmap_textures_are_averaged() {
        let img = ::image::RgbImage::from_fn(2, 2, |x, _| {
            if x == 0 {
                ::image::Rgb([255, 0, 128])
            } else {
                ::image::Rgb([255, 255, 0])
            }
        });
        let mut png = Vec::new();
        img.write_to(
            &mut std::io::Cursor::new(&mut png),
            ::image::ImageFormat::Png,
        )
        .unwrap();
        let xml = scene(
            r#"<texture type="bitmap" id="t"><string name="filename" value="tex/a.png"/></texture>
<shape type="rectangle"><bsdf type="diffuse"><ref name="reflectance" id="t"/></bsdf></shape>
<texture type="bitmap" id="raw"><string name="filename" value="tex/a.png"/><boolean name="raw" value="true"/></texture>
<shape type="rectangle"><bsdf type="diffuse"><ref name="reflectance" id="raw"/></bsdf></shape>"#,
        );
        let d = parse_with(&xml, &[("tex/a.png", &png)]).unwrap();
        let r = material(&d, &d.objects[0]).reflectance.0;
        assert!(
            (r[0] - 1.0).abs() < 1e-6 && (r[1] - 0.5).abs() < 1e-6,
            "{r:?}"
        );
        assert!(
            (r[2] - 0.5 * crate::texture::srgb_to_linear(128.0 / 255.0)).abs() < 1e-6,
            "{r:?}"
        );
        let r = material(&d, &d.objects[1]).reflectance.0;
        assert!((r[2] - 0.5 * 128.0 / 255.0).abs() < 1e-6, "{r:?}");
        assert_eq!(warnings(&d, "average colour").len(), 2, "{:?}", d.warnings);
    }

    #[test]
    fn other_emitters_and_sensors_warn() {
        let d = parse(&scene(
            r#"<emitter type="point"><point name="position" value="0 1 0"/></emitter>
<emitter type="envmap"><string name="filename" value="sky.exr"/></emitter>
<emitter type="area"/>
<sensor type="orthographic"/>
<medium type="homogeneous"/>
<shape type="rectangle"><emitter type="spot"/><float name="unknown_thing" value="1"/></shape>
<frobnicate/>"#,
        ))
        .unwrap();
        let w = warnings(&d, "\"point\"");
        assert_eq!(w.len(), 1, "{:?}", d.warnings);
        assert!(
            w[0].message.contains("not supported by radiosity") && w[0].message.contains("dropped")
        );
        assert_eq!(w[0].location.as_ref().unwrap().line, 2);
        assert_eq!(warnings(&d, "\"envmap\"").len(), 1);
        assert_eq!(warnings(&d, "outside a <shape>").len(), 1);
        assert_eq!(warnings(&d, "\"orthographic\"").len(), 1);
        assert_eq!(warnings(&d, "participating media").len(), 1);
        assert_eq!(warnings(&d, "\"spot\"").len(), 1);
        assert_eq!(warnings(&d, "\"unknown_thing\"").len(), 1);
        assert_eq!(warnings(&d, "<frobnicate>").len(), 1);
        assert!(d.cameras.is_empty());
        assert!(d.warnings.iter().all(|w| w.location.is_some()));
    }

    fn ply_binary(big: bool) -> Vec<u8> {
        let order = if big { "big" } else { "little" };
        let mut b = format!(
            "ply\nformat binary_{order}_endian 1.0\ncomment made in a test\nelement vertex 4\n\
             property float x\nproperty float y\nproperty double z\nproperty uchar red\n\
             element face 1\nproperty uchar flags\nproperty list uchar int vertex_indices\nend_header\n"
        )
        .into_bytes();
        let f32b = |v: f32| {
            if big {
                v.to_be_bytes()
            } else {
                v.to_le_bytes()
            }
        };
        let f64b = |v: f64| {
            if big {
                v.to_be_bytes()
            } else {
                v.to_le_bytes()
            }
        };
        for (x, y) in [(0.0, 0.0), (2.0, 0.0), (2.0, 1.0), (0.0, 1.0)] {
            b.extend(f32b(x));
            b.extend(f32b(y));
            b.extend(f64b(0.5));
            b.push(200);
        }
        b.push(7);
        b.push(4);
        for i in [0i32, 1, 2, 3] {
            b.extend(if big {
                i.to_be_bytes()
            } else {
                i.to_le_bytes()
            });
        }
        b
    }

    const PLY_ASCII: &str =
        "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\n\
property float z\nelement face 2\nproperty list uchar uint vertex_indices\nend_header\n\
0 0 0\n1 0 0\n1 1 0\n0 1 0\n3 0 1 2\n3 0 2 3\n";

    #[test]
    fn ply_shapes_load() {
        let xml = scene(
            r#"<shape type="ply" id="a"><string name="filename" value="a.ply"/><transform name="to_world"><translate z="1"/></transform></shape>
<shape type="ply" id="le"><string name="filename" value="le.ply"/></shape>
<shape type="ply" id="be"><string name="filename" value="be.ply"/><boolean name="face_normals" value="true"/></shape>"#,
        );
        let le = ply_binary(false);
        let be = ply_binary(true);
        let d = parse_with(
            &xml,
            &[
                ("a.ply", PLY_ASCII.as_bytes()),
                ("le.ply", &le),
                ("be.ply", &be),
            ],
        )
        .unwrap();
        assert!(d.warnings.is_empty(), "{:?}", d.warnings);
        let a = object(&d, "a");
        assert_eq!(a.faces.len(), 2);
        assert_eq!(
            a.faces[1].source,
            SourceLoc {
                file: "a.ply".into(),
                line: 15
            }
        );
        same_points(
            &points(&d, &a.faces[1]),
            &[
                Vec3::new(0.0, 0.0, 1.0),
                Vec3::new(1.0, 1.0, 1.0),
                Vec3::new(0.0, 1.0, 1.0),
            ],
        );
        for name in ["le", "be"] {
            let o = object(&d, name);
            assert_eq!(o.faces.len(), 1);
            let p = points(&d, &o.faces[0]);
            assert_eq!(
                p,
                vec![
                    Vec3::new(0.0, 0.0, 0.5),
                    Vec3::new(2.0, 0.0, 0.5),
                    Vec3::new(2.0, 1.0, 0.5),
                    Vec3::new(0.0, 1.0, 0.5)
                ]
            );
            assert_eq!(material(&d, o).name, "default");
        }
        // Bad PLY files: errors at their line.
        let bad = PLY_ASCII.replace("3 0 2 3", "3 0 2 9");
        expect_error(
            &scene("<shape type=\"ply\"><string name=\"filename\" value=\"a.ply\"/></shape>"),
            &[("a.ply", bad.as_bytes())],
            "a.ply",
            15,
            "vertex 9",
        );
        let bad = PLY_ASCII.replace("1 1 0", "1 x 0");
        expect_error(
            &scene("<shape type=\"ply\"><string name=\"filename\" value=\"a.ply\"/></shape>"),
            &[("a.ply", bad.as_bytes())],
            "a.ply",
            12,
            "\"x\"",
        );
        let mut short = ply_binary(false);
        short.truncate(short.len() - 3);
        expect_error(
            &scene("<shape type=\"ply\"><string name=\"filename\" value=\"a.ply\"/></shape>"),
            &[("a.ply", &short)],
            "a.ply",
            12,
            "past the end of the data",
        );
        let huge = PLY_ASCII.replace("vertex 4", "vertex 99999999999");
        expect_error(
            &scene("<shape type=\"ply\"><string name=\"filename\" value=\"a.ply\"/></shape>"),
            &[("a.ply", huge.as_bytes())],
            "a.ply",
            3,
            "more than the file holds",
        );
    }

    #[test]
    fn obj_shapes_keep_or_replace_materials() {
        let obj = b"mtllib quad.mtl\nusemtl lamp\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3\nusemtl wall\nf 1 3 4\n";
        let mtl = b"newmtl lamp\nKd 0.1 0.1 0.1\nKe 5 5 5\nnewmtl wall\nKd 0.6 0.6 0.6\n";
        let xml = scene(
            r#"<shape type="obj" id="own"><string name="filename" value="m/quad.obj"/></shape>
<shape type="obj" id="replaced"><string name="filename" value="m/quad.obj"/>
  <transform name="to_world"><translate x="5"/></transform>
  <bsdf type="diffuse"><rgb name="reflectance" value="0.2, 0.3, 0.4"/></bsdf>
</shape>
<shape type="obj" id="glowing"><string name="filename" value="m/quad.obj"/><emitter type="area"><rgb name="radiance" value="2"/></emitter></shape>"#,
        );
        let d = parse_with(&xml, &[("m/quad.obj", obj), ("m/quad.mtl", mtl)]).unwrap();
        assert!(d.warnings.is_empty(), "{:?}", d.warnings);
        let own = object(&d, "own");
        assert_eq!(own.faces.len(), 2);
        let m0 = &d.materials[own.faces[0].material as usize];
        let m1 = &d.materials[own.faces[1].material as usize];
        assert_eq!((m0.name.as_str(), m0.emission), ("lamp", Rgb::splat(5.0)));
        assert_eq!(
            (m1.name.as_str(), m1.reflectance),
            ("wall", Rgb::splat(0.6))
        );
        assert_eq!(
            own.faces[0].source,
            SourceLoc {
                file: "m/quad.obj".into(),
                line: 7
            }
        );
        let replaced = object(&d, "replaced");
        assert!(replaced
            .faces
            .iter()
            .all(|f| f.material == replaced.faces[0].material));
        assert_eq!(material(&d, replaced).reflectance, Rgb::new(0.2, 0.3, 0.4));
        assert!(points(&d, &replaced.faces[0]).iter().all(|p| p.x >= 5.0));
        let glowing = object(&d, "glowing");
        assert!(glowing
            .faces
            .iter()
            .all(|f| d.materials[f.material as usize].emission == Rgb::splat(2.0)));
        // OBJ errors keep their own file and line.
        expect_error(
            &xml,
            &[("m/quad.obj", b"v 0 0 0\nf 1 2 3\n"), ("m/quad.mtl", mtl)],
            "m/quad.obj",
            2,
            "",
        );
        expect_error(&xml, &[], FILE, 2, "cannot read \"m/quad.obj\"");
    }

    #[test]
    fn shapegroups_and_instances() {
        let d = parse(&scene(
            r#"<shape type="shapegroup" id="g">
  <shape type="rectangle" id="r"><bsdf type="diffuse"><float name="reflectance" value="0.3"/></bsdf></shape>
  <shape type="cube"><transform name="to_world"><scale value="0.1"/></transform></shape>
</shape>
<shape type="instance" id="i1"><ref id="g"/><transform name="to_world"><translate x="10"/></transform></shape>
<shape type="instance"><ref id="g"/><transform name="to_world"><scale z="-1"/><translate y="-10"/></transform></shape>"#,
        ))
        .unwrap();
        assert!(d.warnings.is_empty(), "{:?}", d.warnings);
        let names: Vec<&str> = d.objects.iter().map(|o| o.name.as_str()).collect();
        assert_eq!(
            names,
            ["i1/r", "i1/cube_0", "instance_1/r", "instance_1/cube_0"]
        );
        assert!(points(&d, &object(&d, "i1/r").faces[0])
            .iter()
            .all(|p| p.x >= 9.0));
        assert_eq!(
            material(&d, object(&d, "i1/r")).reflectance,
            Rgb::splat(0.3)
        );
        assert_closed_outward(
            &d,
            object(&d, "instance_1/cube_0"),
            Vec3::new(0.0, -10.0, 0.0),
        );
        assert!(near(
            normal(&d, &object(&d, "instance_1/r").faces[0]),
            -Vec3::Z
        ));
        expect_error(
            &scene("<shape type=\"instance\"/>"),
            &[],
            FILE,
            2,
            "shapegroup",
        );
    }

    #[test]
    fn malformed_input_and_wrong_types_are_errors_at_their_line() {
        expect_error(
            "<scene version=\"3.0.0\">\n<shape type=\"rectangle\">\n</scene>\n",
            &[],
            FILE,
            3,
            "malformed XML",
        );
        expect_error(
            "<scene version=\"3.0.0\">\n<shape type=\"rectangle\">\n",
            &[],
            FILE,
            2,
            "not closed",
        );
        expect_error(
            "<scene version=\"3.0.0\">\n<shape type=\"rectangle\" a=\"1\" a=\"2\"/></scene>",
            &[],
            FILE,
            2,
            "attribute",
        );
        expect_error(
            "<scene version=\"3.0.0\">\n<float x=\"&bogus;\"/></scene>",
            &[],
            FILE,
            2,
            "malformed XML",
        );
        expect_error(
            "<scene version=\"3.0.0\"/>\n<scene version=\"3.0.0\"/>",
            &[],
            FILE,
            2,
            "second root",
        );
        expect_error("<sceen version=\"3.0.0\"/>", &[], FILE, 1, "<scene>");
        expect_error("", &[], FILE, 1, "no root");
        let mut bytes = b"<scene version=\"3.0.0\">\n<!-- \xff -->\n</scene>".to_vec();
        let err = parse_mitsuba(&bytes, FILE, &MitsubaOptions::default(), &mut |_| {
            Err(String::new())
        })
        .unwrap_err();
        assert_eq!(err.location.unwrap().line, 2);
        bytes.clear();
        let sensor =
            |body: &str| scene(&format!("<sensor type=\"perspective\">\n{body}\n</sensor>"));
        expect_error(
            &sensor("<float name=\"fov\" value=\"wide\"/>"),
            &[],
            FILE,
            3,
            "finite numbers",
        );
        expect_error(
            &sensor("<string name=\"fov\" value=\"40\"/>"),
            &[],
            FILE,
            3,
            "must be a <float>",
        );
        expect_error(
            &sensor("<float name=\"fov\" value=\"40\"/><string name=\"fov_axis\" value=\"z\"/>"),
            &[],
            FILE,
            2,
            "fov_axis",
        );
        expect_error(
            &sensor("<float name=\"fov\" value=\"190\"/>"),
            &[],
            FILE,
            2,
            "fov",
        );
        expect_error(
            &sensor("<float name=\"fov\" value=\"40\"/>\n<float name=\"fov\" value=\"41\"/>"),
            &[],
            FILE,
            4,
            "twice",
        );
        expect_error(
            &scene("<shape type=\"rectangle\">\n<rgb name=\"x\" value=\"1 2\"/></shape>"),
            &[],
            FILE,
            3,
            "1 or 3 numbers",
        );
        expect_error(&scene("<shape type=\"rectangle\">\n<boolean name=\"flip_normals\" value=\"yes\"/></shape>"), &[], FILE, 3, "true or false");
        expect_error(
            &scene(
                "<shape type=\"rectangle\">\n<integer name=\"flip_normals\" value=\"1\"/></shape>",
            ),
            &[],
            FILE,
            3,
            "<boolean>",
        );
        expect_error(&scene("<shape type=\"rectangle\"><transform name=\"to_world\">\n<translate x=\"1 2\"/></transform></shape>"), &[], FILE, 3, "one number");
        expect_error(&scene("<shape type=\"rectangle\"><transform name=\"to_world\">\n<shear/></transform></shape>"), &[], FILE, 3, "<shear>");
        expect_error(&scene("<shape type=\"rectangle\"><transform name=\"to_world\">\n<lookat origin=\"0 0 0\" target=\"0 1 0\" up=\"0 2 0\"/></transform></shape>"), &[], FILE, 3, "parallel");
        expect_error(
            &scene("<shape type=\"sphere\"><float name=\"radius\" value=\"-1\"/></shape>"),
            &[],
            FILE,
            2,
            "radius",
        );
        expect_error(&scene("<shape>\n</shape>"), &[], FILE, 2, "'type'");
    }

    #[test]
    fn old_versions_use_camel_case_names() {
        let d = parse(
            "<scene version=\"0.5.0\">\n<shape type=\"rectangle\"><transform name=\"toWorld\"><translate x=\"2\"/></transform>\
             <boolean name=\"flipNormals\" value=\"true\"/><bsdf type=\"diffuse\"><srgb name=\"reflectance\" value=\"#ff0000\"/></bsdf></shape></scene>",
        )
        .unwrap();
        assert_eq!(warnings(&d, "predates Mitsuba 2").len(), 1);
        assert!(d.positions.iter().all(|p| p.x >= 1.0));
        assert!(near(normal(&d, &d.objects[0].faces[0]), -Vec3::Z));
        assert_eq!(d.materials[0].reflectance, Rgb::new(1.0, 0.0, 0.0));
    }

    // --- fuzzing ---

    const FUZZ_SCENE: &str = r#"<?xml version="1.0"?>
<!-- fuzz base -->
<scene version="3.0.0">
    <default name="w" value="0.7"/>
    <include filename="inc.xml"/>
    <bsdf type="twosided" id="white">
        <bsdf type="diffuse"><rgb name="reflectance" value="$w, $w, 0.6"/></bsdf>
    </bsdf>
    <bsdf type="plastic" id="shiny"><rgb name="diffuse_reflectance" value="0.2 0.3 0.4"/></bsdf>
    <texture type="checkerboard" id="check"/>
    <sensor type="perspective">
        <float name="fov" value="45"/>
        <string name="fov_axis" value="smaller"/>
        <transform name="to_world"><lookat origin="0, 1, 4" target="0, 1, 0" up="0, 1, 0"/></transform>
        <film type="hdrfilm"><integer name="width" value="640"/><integer name="height" value="480"/></film>
    </sensor>
    <shape type="rectangle" id="floor">
        <transform name="to_world"><rotate x="1" angle="-90"/><scale value="2"/></transform>
        <ref id="white"/>
    </shape>
    <shape type="cube">
        <transform name="to_world"><scale x="0.3" y="0.5" z="0.3"/><translate value="0.5 0.5 0"/></transform>
        <bsdf type="diffuse"><ref name="reflectance" id="check"/></bsdf>
    </shape>
    <shape type="sphere"><point name="center" x="-0.5" y="0.3" z="0"/><float name="radius" value="0.3"/><ref id="metal"/></shape>
    <shape type="disk"><transform name="to_world"><translate y="1.99"/></transform>
        <emitter type="area"><spectrum name="radiance" value="400:10, 700:8"/></emitter></shape>
    <shape type="ply"><string name="filename" value="mesh.ply"/><boolean name="flip_normals" value="true"/></shape>
    <shape type="obj"><string name="filename" value="mesh.obj"/><ref id="shiny"/></shape>
    <shape type="shapegroup" id="group"><shape type="rectangle"/></shape>
    <shape type="instance"><ref id="group"/><transform name="to_world"><matrix value="1 0 0 0 0 1 0 0 0 0 1 -1 0 0 0 1"/></transform></shape>
    <emitter type="point"/>
    <integrator type="path"/>
</scene>
"#;
    const FUZZ_INCLUDE: &str = "<scene version=\"3.0.0\">\n  <bsdf type=\"roughconductor\" id=\"metal\"/>\n  <default name=\"w\" value=\"0.1\"/>\n</scene>\n";
    const FUZZ_OBJ: &str = "mtllib mesh.mtl\nusemtl a\nv 0 0 0\nv 1 0 0\nv 1 1 0\nf 1 2 3\n";
    const FUZZ_MTL: &str = "newmtl a\nKd 0.5 0.5 0.5\n";
    const TOKENS: &[&str] = &[
        "<",
        ">",
        "/>",
        "</shape>",
        "\"",
        "=",
        "$w",
        "$",
        "&amp;",
        "&",
        "<shape type=\"cube\">",
        "<ref id=\"white\"/>",
        "<include filename=\"inc.xml\"/>",
        "<include filename=\"scene.xml\"/>",
        "../",
        "/",
        "value=\"1e400\"",
        "-1",
        "0",
        "nan",
        "\n",
        " ",
        "id=\"floor\"",
        "<!--",
        "-->",
        "<![CDATA[",
        "]]>",
        "\u{e9}",
        "name=\"to_world\"",
        "type=\"instance\"",
    ];

    fn mutate(rng: &mut radiosity::math::SplitMix64, base: &[u8]) -> Vec<u8> {
        let below = |rng: &mut radiosity::math::SplitMix64, n: usize| {
            (rng.next_u64() % n.max(1) as u64) as usize
        };
        let mut bytes = base.to_vec();
        for _ in 0..1 + below(rng, 4) {
            let at = below(rng, bytes.len() + 1);
            match below(rng, 6) {
                0 => {
                    if let Some(b) = bytes.get_mut(at) {
                        *b = rng.next_u64() as u8;
                    }
                }
                1 => bytes.truncate(at),
                2 | 3 => {
                    let token = TOKENS[below(rng, TOKENS.len())].as_bytes();
                    bytes.splice(at..at, token.iter().copied());
                }
                4 => {
                    let end = (at + below(rng, 16)).min(bytes.len());
                    bytes.drain(at..end);
                }
                _ => {
                    let end = (at + below(rng, 64)).min(bytes.len());
                    let copy = bytes[at..end].to_vec();
                    let to = below(rng, bytes.len() + 1);
                    bytes.splice(to..to, copy);
                }
            }
        }
        bytes
    }

    #[test]
    fn mutated_input_never_panics_and_errors_have_locations() {
        let base: Vec<(&str, Vec<u8>)> = vec![
            ("inc.xml", FUZZ_INCLUDE.into()),
            ("mesh.ply", PLY_ASCII.into()),
            ("mesh.obj", FUZZ_OBJ.into()),
            ("mesh.mtl", FUZZ_MTL.into()),
        ];
        let d = parse_with(
            FUZZ_SCENE,
            &base
                .iter()
                .map(|(n, b)| (*n, b.as_slice()))
                .collect::<Vec<_>>(),
        )
        .unwrap();
        assert_eq!(d.objects.len(), 7);
        assert_eq!(d.cameras.len(), 1);
        assert!(radiosity::scene::Scene::build(&d).is_ok());

        let mut rng = radiosity::math::SplitMix64(0x0005_EED5);
        let (mut oks, mut errs) = (0, 0);
        for _ in 0..4000 {
            let mut files: HashMap<String, Vec<u8>> = base
                .iter()
                .map(|(n, b)| (n.to_string(), b.clone()))
                .collect();
            let scene_bytes = if rng.next_u64() % 8 == 0 {
                FUZZ_SCENE.as_bytes().to_vec()
            } else {
                mutate(&mut rng, FUZZ_SCENE.as_bytes())
            };
            for (name, bytes) in &base {
                if rng.next_u64() % 6 == 0 {
                    files.insert(name.to_string(), mutate(&mut rng, bytes));
                }
            }
            files.insert(FILE.to_string(), scene_bytes.clone());
            let mut read = |p: &str| files.get(p).cloned().ok_or_else(|| format!("no file {p}"));
            let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                parse_mitsuba(&scene_bytes, FILE, &MitsubaOptions::default(), &mut read)
            }));
            let Ok(result) = result else {
                panic!(
                    "parse_mitsuba panicked on {:?} with files {files:?}",
                    String::from_utf8_lossy(&scene_bytes)
                );
            };
            let lines_in = |file: &str| {
                let bytes = files
                    .get(file)
                    .unwrap_or_else(|| panic!("unexpected file {file:?}"));
                bytes.iter().filter(|&&b| b == b'\n').count() as u32 + 1
            };
            match result {
                Ok(d) => {
                    oks += 1;
                    assert!(d.positions.iter().all(|p| p.is_finite()));
                    for o in &d.objects {
                        for f in &o.faces {
                            assert!(f.vertices.len() >= 3);
                            assert!(f.vertices.iter().all(|&v| (v as usize) < d.positions.len()));
                            assert!((f.material as usize) < d.materials.len());
                        }
                    }
                    for c in &d.cameras {
                        assert!(c.fov_degrees > 0.0 && c.fov_degrees < 180.0, "{c:?}");
                    }
                    for w in &d.warnings {
                        let l = w.location.as_ref().expect("warnings have locations");
                        assert!(l.line >= 1 && l.line <= lines_in(&l.file), "{w}");
                    }
                }
                Err(err) => {
                    errs += 1;
                    assert_eq!(err.kind, ErrorKind::Parse, "{err}");
                    let l = err.location.as_ref().expect("errors have locations");
                    assert!(l.line >= 1 && l.line <= lines_in(&l.file), "{err}");
                    assert!(!err.message.is_empty());
                }
            }
        }
        assert!(oks > 100 && errs > 100, "ok {oks}, errors {errs}");
    }
}
