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
//!
//! # The reader's parts
//!
//! This file: the entry point, its options and limits. `xml.rs`: the XML as a small tree
//! with line numbers. `properties.rs`: the values a plugin is given (floats, colours,
//! spectra, strings...) and the checks that each is read. `transform.rs`: 4 × 4
//! transforms and `<transform>` elements. `loader.rs`: the loader's state, ids and
//! references, `$` parameters, includes and the scene's elements in order. `shapes.rs`:
//! the built-in shapes, mesh files (OBJ, PLY), shape groups and instances. `bsdf.rs`:
//! bsdfs reduced to a diffuse reflectance (or a mirror, or glass), textures, materials.
//! `sensors.rs`: emitters and cameras. The PLY reader is [`crate::ply`]'s.

mod bsdf;
mod loader;
mod properties;
mod sensors;
mod shapes;
#[cfg(test)]
mod tests;
mod transform;
mod xml;

use crate::paths;
use loader::{Loader, SourceFile};
use radiosity::scene::SceneDesc;
use radiosity::Result;
use std::collections::HashMap;
use std::path::Path;
use xml::parse_xml;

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
