//! Wavefront OBJ + MTL reader, producing a [`SceneDesc`].
//!
//! Only what radiosity needs is read: vertex positions (`v`), polygons (`f`, kept with all
//! their vertices, not triangulated), objects (`o`/`g`), and diffuse materials from MTL
//! files (`Kd` reflectance, `Ke` emitted radiance in W/(m² sr), and the non-standard
//! `two_sided 1|0`). Everything else is ignored, with a [`Warning`] wherever ignoring it
//! could change the picture (unknown keywords, lines and points, ambient `Ka`, specular `Ks`).
//!
//! Syntax:
//!
//! * `#` starts a comment that runs to the end of the physical line, anywhere on the line.
//! * A line whose last non-blank character (before any comment) is `\` continues on the
//!   next line; the joined line is reported at the line where it starts.
//! * Lines may end in LF or CRLF; a UTF-8 byte-order mark at the start is skipped; any
//!   other byte sequence that is not UTF-8 is a parse error at its line.
//! * OBJ keywords are case-sensitive (as written by every exporter); MTL keys are not.
//!
//! Every [`Error`] has `location: Some(SourceLoc { file, line })` with `line ≥ 1`, and
//! every warning has a location too. Nothing here panics on any input.
//!
//! The reader's parts: [`parse_obj`] and its options here, the OBJ statements in
//! `parser.rs`, MTL libraries in `mtl.rs` ([`parse_mtl`]), logical lines (comments,
//! continuations) in `lines.rs`.

mod lines;
mod mtl;
mod parser;
#[cfg(test)]
mod tests;

pub use mtl::parse_mtl;

use lines::LineReader;
use parser::ObjParser;
use radiosity::scene::SceneDesc;
use radiosity::Result;

/// Name of the material given to faces with no (or an unknown) `usemtl`.
pub const DEFAULT_MATERIAL_NAME: &str = "default";

/// Reflectance (grey) of the default material, and of MTL materials without `Kd`.
pub const DEFAULT_REFLECTANCE: f64 = 0.5;

/// How [`parse_obj_with`] reads an OBJ: where it sits, and what its caller uses.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct ObjOptions {
    /// The OBJ's folder relative to the root the scene may not leave (the folder of the
    /// scene file the user named; see [`crate::paths`]), `/`-separated; empty when the OBJ
    /// is the scene file itself.
    pub dir: String,
    /// Let `mtllib` paths leave the root (absolute, or `..` above it).
    pub allow_outside_paths: bool,
    /// The caller ignores materials (view factors, heat exchange): faces before any
    /// `usemtl` are not warned about (they still get the default material).
    pub materials_ignored: bool,
}

/// Parse an OBJ file that is the scene file itself: [`parse_obj_with`] with the default
/// [`ObjOptions`] (`mtllib` paths resolved from the OBJ's folder and kept inside it).
pub fn parse_obj(
    bytes: &[u8],
    file: &str,
    metres_per_unit: f64,
    read_mtl: &mut dyn FnMut(&str) -> Result<Vec<u8>, String>,
) -> Result<SceneDesc> {
    parse_obj_with(
        bytes,
        file,
        metres_per_unit,
        &ObjOptions::default(),
        read_mtl,
    )
}

/// Parse an OBJ file.
///
/// `file` is the name used in messages; `metres_per_unit` is stored in the [`SceneDesc`]
/// (the caller picks it from `--units mm|cm|m`).
///
/// `read_mtl(path)` is called once for each distinct `mtllib` library, with its name
/// resolved by [`crate::paths::resolve`] from [`ObjOptions::dir`] (so relative to the
/// root), and returns the MTL file's bytes, or `Err(message)` if it cannot be read. A
/// library that cannot be read gives a [`Warning`] at the `mtllib` line with the reason,
/// and faces that then name unknown materials fall back to the default material. Messages
/// about the MTL file name it by [`crate::paths::display_name`]: its path joined to the
/// root as `file` shows it.
///
/// Faces before any `usemtl`, or after a `usemtl` naming a material no loaded library
/// defines, use a material named `"default"` with reflectance 0.5 grey and no emission; it
/// is appended to the materials only if some face uses it.
///
/// All materials of the loaded libraries are kept (in file order), used or not; objects
/// without faces are dropped. Values are not range-checked here: that is done by
/// `Scene::build`, which reports the [`SourceLoc`]s stored in the description.
///
/// # Errors
///
/// [`ErrorKind::Parse`] at the offending `file:line` (or MTL `file:line`) for malformed
/// input: bad or non-finite numbers, fewer than 3 coordinates, vertex index 0 or out of
/// range, faces with fewer than 3 vertices, bytes that are not UTF-8, MTL keys before
/// `newmtl`, an `mtllib` path outside the root without
/// [`ObjOptions::allow_outside_paths`].
pub fn parse_obj_with(
    bytes: &[u8],
    file: &str,
    metres_per_unit: f64,
    options: &ObjOptions,
    read_mtl: &mut dyn FnMut(&str) -> Result<Vec<u8>, String>,
) -> Result<SceneDesc> {
    let mut parser = ObjParser::new(file, options, metres_per_unit);
    let mut reader = LineReader::new(bytes, file);
    let mut text = String::new();
    while let Some(line) = reader.next_line(&mut text)? {
        parser.line(&text, line, read_mtl)?;
    }
    Ok(parser.finish())
}
