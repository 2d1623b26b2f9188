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
//! with the `read` callback, given a path relative to the scene folder: the name as written,
//! joined to the folder of the file that names it (as Mitsuba's resolver does, the scene
//! folder itself is tried next when that fails), with `.` and `..` resolved and `/` as the
//! separator (`\` is accepted as one too). Absolute paths and paths that climb out of the
//! scene folder through `..` are errors unless [`MitsubaOptions::allow_outside_paths`] is
//! set; then absolute paths are passed on as written. Messages name such files joined to the
//! folder of the scene file, as the OBJ reader does for MTL files.
//!
//! # Errors
//!
//! Every [`Error`] is [`ErrorKind::Parse`] with `location: Some(SourceLoc { file, line })`,
//! `line ≥ 1`, at the element concerned (or where the XML stops being well formed): malformed
//! XML or UTF-8, wrong value types or counts, unknown ids, missing required attributes,
//! unreadable included or mesh files, include recursion, paths outside the scene folder.
//! Every warning has a location too. Nothing here panics on any input.

use quick_xml::encoding::Decoder;
use quick_xml::events::{BytesStart, Event};
use quick_xml::Reader;
use radiosity::geometry::polygon;
use radiosity::scene::{CameraDesc, FaceDesc, MaterialDesc, ObjectDesc, SceneDesc, Warning};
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
    /// Let referenced files lie outside the scene folder (absolute paths, or `..` climbing
    /// above it). Default false: such paths are errors.
    pub allow_outside_paths: bool,
}

impl Default for MitsubaOptions {
    fn default() -> Self {
        MitsubaOptions {
            sphere_segments: 32,
            disk_segments: 32,
            allow_outside_paths: false,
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
            dir: String::new(),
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
    /// fails) to the scene folder. Returns the path used and what `read` returned; a path
    /// outside the scene folder is an error here unless allowed.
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
        let first = resolve_path(&dir, given, allow).map_err(|m| self.error(e, m))?;
        let mut result = (self.read)(&first);
        let mut path = first;
        if result.is_err() && !dir.is_empty() {
            if let Ok(alt) = resolve_path("", given, allow) {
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
    /// How a file is named in messages: joined to the folder of the scene file.
    fn display(&self, path: &str) -> String {
        if is_absolute(path) {
            return path.to_owned();
        }
        match Path::new(&self.scene_file).parent() {
            Some(d) if !d.as_os_str().is_empty() => d.join(path).to_string_lossy().into_owned(),
            _ => path.to_owned(),
        }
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
                        v.map(srgb_to_linear)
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
            dir: parent_dir(&path),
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
        let obj = {
            let obj_dir = parent_dir(&path);
            let allow = self.options.allow_outside_paths;
            let read = &mut *self.read;
            let mut read_mtl = |n: &str| -> Result<Vec<u8>, String> {
                let p = resolve_path(&obj_dir, n, allow)?;
                read(&p)
            };
            crate::obj::parse_obj(&bytes, &display, 1.0, &mut read_mtl)?
        };
        self.desc.warnings.extend(obj.warnings);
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
        let (reflectance, two_sided) = self.bsdf_kind(e, &ty, &name)?;
        let index = self.bsdfs.len();
        let source = self.loc(e);
        self.bsdfs.push(Bsdf {
            name,
            reflectance,
            two_sided,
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

    fn bsdf_kind(&mut self, e: &Elem, ty: &str, name: &str) -> Result<(Rgb, bool)> {
        let mut props = self.props(e)?;
        let what = format!("bsdf {} ({})", quote(ty), quote(name));
        let result = match ty {
            "diffuse" => (
                self.colour(&mut props, "reflectance", Rgb::splat(GREY))?,
                false,
            ),
            "twosided" => {
                let inner = self.nested_bsdfs(&mut props)?;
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
        Ok(result)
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
                match bytes.and_then(|b| image_average(&b, raw)) {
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
// PLY.

/// Vertex positions and polygons (with the line they come from) of a PLY file.
struct PlyMesh {
    positions: Vec<Vec3>,
    faces: Vec<(Vec<u32>, u32)>,
}

#[derive(Clone, Copy, Debug)]
enum Scalar {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    F32,
    F64,
}

impl Scalar {
    fn parse(s: &str) -> Option<Scalar> {
        Some(match s {
            "char" | "int8" => Scalar::I8,
            "uchar" | "uint8" => Scalar::U8,
            "short" | "int16" => Scalar::I16,
            "ushort" | "uint16" => Scalar::U16,
            "int" | "int32" => Scalar::I32,
            "uint" | "uint32" => Scalar::U32,
            "float" | "float32" => Scalar::F32,
            "double" | "float64" => Scalar::F64,
            _ => return None,
        })
    }
    fn size(self) -> usize {
        match self {
            Scalar::I8 | Scalar::U8 => 1,
            Scalar::I16 | Scalar::U16 => 2,
            Scalar::I32 | Scalar::U32 | Scalar::F32 => 4,
            Scalar::F64 => 8,
        }
    }
    fn is_integer(self) -> bool {
        !matches!(self, Scalar::F32 | Scalar::F64)
    }
    /// Decode `b` (exactly `size()` bytes).
    fn decode(self, b: &[u8], big: bool) -> f64 {
        fn arr<const N: usize>(b: &[u8], big: bool) -> [u8; N] {
            let mut a = [0u8; N];
            for (d, s) in a.iter_mut().zip(b) {
                *d = *s;
            }
            if big {
                a.reverse();
            }
            a
        }
        match self {
            Scalar::I8 => f64::from(i8::from_le_bytes(arr(b, big))),
            Scalar::U8 => f64::from(u8::from_le_bytes(arr(b, big))),
            Scalar::I16 => f64::from(i16::from_le_bytes(arr(b, big))),
            Scalar::U16 => f64::from(u16::from_le_bytes(arr(b, big))),
            Scalar::I32 => f64::from(i32::from_le_bytes(arr(b, big))),
            Scalar::U32 => f64::from(u32::from_le_bytes(arr(b, big))),
            Scalar::F32 => f64::from(f32::from_le_bytes(arr(b, big))),
            Scalar::F64 => f64::from_le_bytes(arr(b, big)),
        }
    }
}

struct PlyProperty {
    name: String,
    /// Type of the count of a list property.
    list: Option<Scalar>,
    scalar: Scalar,
}

struct PlyElement {
    name: String,
    count: u64,
    properties: Vec<PlyProperty>,
}

/// The body of a PLY file, ASCII or binary.
enum PlyBody<'b> {
    Ascii {
        bytes: &'b [u8],
        pos: usize,
        line: u32,
    },
    Binary {
        bytes: &'b [u8],
        pos: usize,
        big: bool,
        header_line: u32,
    },
}

impl PlyBody<'_> {
    fn line(&self) -> u32 {
        match self {
            PlyBody::Ascii { line, .. } => *line,
            PlyBody::Binary { header_line, .. } => *header_line,
        }
    }
    fn remaining(&self) -> usize {
        match self {
            PlyBody::Ascii { bytes, pos, .. } | PlyBody::Binary { bytes, pos, .. } => {
                bytes.len().saturating_sub(*pos)
            }
        }
    }
    fn next(&mut self, s: Scalar) -> std::result::Result<f64, String> {
        match self {
            PlyBody::Ascii { bytes, pos, line } => {
                while let Some(&b) = bytes.get(*pos) {
                    if !b.is_ascii_whitespace() {
                        break;
                    }
                    if b == b'\n' {
                        *line = line.saturating_add(1);
                    }
                    *pos += 1;
                }
                let start = *pos;
                while bytes.get(*pos).is_some_and(|b| !b.is_ascii_whitespace()) {
                    *pos += 1;
                }
                if start == *pos {
                    return Err("unexpected end of the file".into());
                }
                let token = String::from_utf8_lossy(&bytes[start..*pos]);
                let v: f64 = token
                    .parse()
                    .ok()
                    .filter(|v: &f64| v.is_finite())
                    .ok_or_else(|| format!("expected a number, found {}", quote(&token)))?;
                if s.is_integer() && v.fract() != 0.0 {
                    return Err(format!("expected an integer, found {}", quote(&token)));
                }
                Ok(v)
            }
            PlyBody::Binary {
                bytes, pos, big, ..
            } => {
                let end = *pos + s.size();
                let Some(b) = bytes.get(*pos..end) else {
                    return Err(format!(
                        "unexpected end of the binary data at byte {}",
                        *pos
                    ));
                };
                *pos = end;
                Ok(s.decode(b, *big))
            }
        }
    }
}

fn parse_ply(bytes: &[u8], file: &str) -> Result<PlyMesh> {
    let err = |line: u32, m: String| parse_error(loc(file, line.max(1)), m);
    let mut pos = 0;
    let mut line = 0u32;
    let mut format: Option<Option<bool>> = None; // None: ascii; Some(big)
    let mut elements: Vec<PlyElement> = Vec::new();
    loop {
        if pos >= bytes.len() {
            return Err(err(line, "PLY header has no 'end_header' line".into()));
        }
        let end = bytes[pos..]
            .iter()
            .position(|&b| b == b'\n')
            .map_or(bytes.len(), |i| pos + i);
        line += 1;
        let raw = &bytes[pos..end];
        pos = (end + 1).min(bytes.len());
        let text = std::str::from_utf8(raw)
            .map_err(|_| err(line, "PLY header line is not text".into()))?
            .trim();
        if line == 1 {
            if text != "ply" {
                return Err(err(
                    line,
                    "not a PLY file: the first line must be 'ply'".into(),
                ));
            }
            continue;
        }
        let mut t = text.split_whitespace();
        match t.next() {
            None | Some("comment") | Some("obj_info") => {}
            Some("format") => {
                format = Some(match t.next() {
                    Some("ascii") => None,
                    Some("binary_little_endian") => Some(false),
                    Some("binary_big_endian") => Some(true),
                    _ => {
                        return Err(err(
                            line,
                            format!("unknown PLY format line {}", quote(text)),
                        ))
                    }
                })
            }
            Some("element") => {
                let (Some(name), Some(count)) = (t.next(), t.next().and_then(|c| c.parse().ok()))
                else {
                    return Err(err(line, format!("bad PLY element line {}", quote(text))));
                };
                elements.push(PlyElement {
                    name: name.to_owned(),
                    count,
                    properties: Vec::new(),
                });
            }
            Some("property") => {
                let bad = || err(line, format!("bad PLY property line {}", quote(text)));
                let Some(element) = elements.last_mut() else {
                    return Err(err(line, "PLY property before any element".into()));
                };
                let property = match t.next() {
                    Some("list") => {
                        let count = t.next().and_then(Scalar::parse).ok_or_else(bad)?;
                        let scalar = t.next().and_then(Scalar::parse).ok_or_else(bad)?;
                        if !count.is_integer() {
                            return Err(bad());
                        }
                        PlyProperty {
                            name: t.next().ok_or_else(bad)?.to_owned(),
                            list: Some(count),
                            scalar,
                        }
                    }
                    ty => PlyProperty {
                        scalar: ty.and_then(Scalar::parse).ok_or_else(bad)?,
                        name: t.next().ok_or_else(bad)?.to_owned(),
                        list: None,
                    },
                };
                element.properties.push(property);
            }
            Some("end_header") => break,
            Some(other) => {
                return Err(err(
                    line,
                    format!("unknown PLY header line {}", quote(other)),
                ))
            }
        }
    }
    let Some(format) = format else {
        return Err(err(line, "PLY header has no 'format' line".into()));
    };
    let header_line = line;
    let body = &bytes[pos..];
    let mut reader = match format {
        None => PlyBody::Ascii {
            bytes: body,
            pos: 0,
            line: header_line + 1,
        },
        Some(big) => PlyBody::Binary {
            bytes: body,
            pos: 0,
            big,
            header_line,
        },
    };
    let Some(vi) = elements.iter().position(|e| e.name == "vertex") else {
        return Err(err(header_line, "PLY file has no 'vertex' element".into()));
    };
    let mut xyz = [0usize; 3];
    for (k, axis) in ["x", "y", "z"].iter().enumerate() {
        xyz[k] = elements[vi]
            .properties
            .iter()
            .position(|p| p.name == *axis && p.list.is_none())
            .ok_or_else(|| {
                err(
                    header_line,
                    format!("PLY vertex element has no '{axis}' property"),
                )
            })?;
    }
    let fi = elements.iter().position(|e| e.name == "face");
    let face_list = match fi {
        Some(fi) => Some(
            elements[fi]
                .properties
                .iter()
                .position(|p| {
                    (p.name == "vertex_indices" || p.name == "vertex_index") && p.list.is_some()
                })
                .ok_or_else(|| {
                    err(
                        header_line,
                        "PLY face element has no 'vertex_indices' list".into(),
                    )
                })?,
        ),
        None => None,
    };
    let mut positions = Vec::new();
    let mut faces = Vec::new();
    for (ei, element) in elements.iter().enumerate() {
        if element.properties.is_empty() {
            continue;
        }
        let min_size: usize = match reader {
            PlyBody::Ascii { .. } => 2 * element.properties.len(),
            PlyBody::Binary { .. } => element
                .properties
                .iter()
                .map(|p| p.list.unwrap_or(p.scalar).size())
                .sum(),
        };
        if element.count > (reader.remaining() / min_size.max(1)) as u64 {
            return Err(err(
                reader.line(),
                format!(
                    "PLY element '{}' claims {} entries, more than the file holds",
                    element.name, element.count
                ),
            ));
        }
        let count = element.count as usize;
        if ei == vi {
            positions.reserve(count);
        } else if Some(ei) == fi {
            faces.reserve(count);
        }
        for i in 0..count {
            let mut point = [0.0; 3];
            let at_line = reader.line();
            for (pi, p) in element.properties.iter().enumerate() {
                let read_err = |r: &PlyBody<'_>, m: String| {
                    err(
                        r.line(),
                        format!("PLY {} {i}, property '{}': {m}", element.name, p.name),
                    )
                };
                match p.list {
                    Some(count_type) => {
                        let n = reader.next(count_type).map_err(|m| read_err(&reader, m))?;
                        if !(n >= 0.0 && n <= (reader.remaining() / p.scalar.size()) as f64) {
                            return Err(read_err(&reader, format!("bad list length {n}")));
                        }
                        let mut items = Vec::with_capacity(n as usize);
                        for _ in 0..n as usize {
                            items.push(reader.next(p.scalar).map_err(|m| read_err(&reader, m))?);
                        }
                        if Some(ei) == fi && Some(pi) == face_list {
                            if items.len() < 3 {
                                return Err(read_err(
                                    &reader,
                                    format!(
                                        "a face needs at least 3 vertices, this one has {}",
                                        items.len()
                                    ),
                                ));
                            }
                            let mut vertices = Vec::with_capacity(items.len());
                            for v in items {
                                if !(v >= 0.0 && v < u32::MAX as f64 && v.fract() == 0.0) {
                                    return Err(read_err(&reader, format!("bad vertex index {v}")));
                                }
                                vertices.push(v as u32);
                            }
                            faces.push((vertices, at_line));
                        }
                    }
                    None => {
                        let v = reader.next(p.scalar).map_err(|m| read_err(&reader, m))?;
                        if ei == vi {
                            if let Some(k) = xyz.iter().position(|&x| x == pi) {
                                if !v.is_finite() {
                                    return Err(read_err(&reader, "non-finite coordinate".into()));
                                }
                                point[k] = v;
                            }
                        }
                    }
                }
            }
            if ei == vi {
                positions.push(Vec3::from_array(point));
            }
        }
    }
    for (vertices, line) in &faces {
        if let Some(v) = vertices.iter().find(|&&v| v as usize >= positions.len()) {
            return Err(err(
                *line,
                format!(
                    "PLY face uses vertex {v}, but there are only {} vertices",
                    positions.len()
                ),
            ));
        }
    }
    Ok(PlyMesh { positions, faces })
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

/// A string for messages: quoted, escaped, at most 60 characters.
fn quote(text: &str) -> String {
    let short: String = text.chars().take(60).collect();
    if short.len() < text.len() {
        format!("{short:?}…")
    } else {
        format!("{short:?}")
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

fn srgb_to_linear(v: f64) -> f64 {
    if v <= 0.04045 {
        v / 12.92
    } else {
        ((v + 0.055) / 1.055).powf(2.4)
    }
}

/// Mean linear colour of a PNG or EXR image.
fn image_average(bytes: &[u8], raw: bool) -> Result<Rgb, String> {
    let img = ::image::load_from_memory(bytes).map_err(|e| e.to_string())?;
    let float = matches!(
        img.color(),
        ::image::ColorType::Rgb32F | ::image::ColorType::Rgba32F
    );
    let rgb = img.to_rgb32f();
    let n = f64::from(rgb.width()) * f64::from(rgb.height());
    if n == 0.0 {
        return Err("the image is empty".into());
    }
    let mut sum = [0.0f64; 3];
    for p in rgb.pixels() {
        for (s, &v) in sum.iter_mut().zip(&p.0) {
            let v = f64::from(v);
            *s += if float || raw { v } else { srgb_to_linear(v) };
        }
    }
    Ok(Rgb(sum.map(|s| s / n)))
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

fn is_absolute(p: &str) -> bool {
    let b = p.as_bytes();
    p.starts_with('/')
        || p.starts_with('\\')
        || (b.len() >= 2 && b[0].is_ascii_alphabetic() && b[1] == b':')
}

/// Folder part of a scene-relative path (`a/b/c.xml` → `a/b`).
fn parent_dir(path: &str) -> String {
    match path.rfind(['/', '\\']) {
        Some(i) => path[..i].to_owned(),
        None => String::new(),
    }
}

/// `given` joined to `dir` (both relative to the scene folder), normalised.
fn resolve_path(dir: &str, given: &str, allow_outside: bool) -> Result<String, String> {
    if given.trim().is_empty() {
        return Err("empty file name".into());
    }
    if is_absolute(given) {
        return if allow_outside {
            Ok(given.to_owned())
        } else {
            Err(format!(
                "{} is an absolute path, outside the scene folder; set the \
                 allow_outside_paths option to allow it",
                quote(given)
            ))
        };
    }
    let mut parts: Vec<&str> = Vec::new();
    let full = if dir.is_empty() {
        given.to_owned()
    } else {
        format!("{dir}/{given}")
    };
    for comp in full.split(['/', '\\']) {
        match comp {
            "" | "." => {}
            ".." => {
                if parts.last().is_some_and(|p| *p != "..") {
                    parts.pop();
                } else if allow_outside {
                    parts.push("..");
                } else {
                    return Err(format!(
                        "{} leaves the scene folder through '..'; set the allow_outside_paths \
                         option to allow it",
                        quote(given)
                    ));
                }
            }
            c => parts.push(c),
        }
    }
    if parts.is_empty() {
        return Err(format!("{} names a folder, not a file", quote(given)));
    }
    Ok(parts.join("/"))
}
