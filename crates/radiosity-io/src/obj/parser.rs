//! The OBJ statements: vertices, faces, objects and groups, `usemtl` and `mtllib`.

use super::lines::{loc, rest_of_line};
use super::mtl::parse_mtl;
use super::{ObjOptions, DEFAULT_MATERIAL_NAME, DEFAULT_REFLECTANCE};
use crate::messages::{parse_error, show, warning};
use crate::paths;
use radiosity::scene::{FaceDesc, MaterialDesc, ObjectDesc, SceneDesc};
use radiosity::{Result, Rgb, SourceLoc, Vec3};
use std::collections::{HashMap, HashSet};
use std::path::Path;
use std::str::SplitWhitespace;

/// Which material the next face gets.
#[derive(Clone, Copy)]
enum MaterialState {
    /// No `usemtl` yet: the default material, with a one-time warning.
    Unset,
    /// The last `usemtl` named an unknown material: the default material.
    Fallback,
    /// A material index.
    Known(u32),
}

/// The state of one OBJ file being read, line by line.
pub(super) struct ObjParser<'a> {
    file: &'a str,
    options: &'a ObjOptions,
    desc: SceneDesc,
    /// The object faces are added to; pushed to `desc.objects` when the next starts.
    current: ObjectDesc,
    material: MaterialState,
    default_material: Option<u32>,
    no_material_warned: bool,
    extra_coordinates_warned: bool,
    /// Material name → index, the later definition winning.
    names: HashMap<String, u32>,
    /// `mtllib` libraries already loaded, by resolved path (each is read once).
    libraries: HashSet<String>,
}

impl<'a> ObjParser<'a> {
    /// A parser for the OBJ `file` (its name in messages), read as `options` say.
    pub(super) fn new(file: &'a str, options: &'a ObjOptions, metres_per_unit: f64) -> Self {
        let first_object = Path::new(file)
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .filter(|s| !s.is_empty())
            .unwrap_or_else(|| DEFAULT_MATERIAL_NAME.to_owned());
        ObjParser {
            file,
            options,
            desc: SceneDesc {
                metres_per_unit,
                ..SceneDesc::default()
            },
            current: ObjectDesc {
                name: first_object,
                faces: Vec::new(),
            },
            material: MaterialState::Unset,
            default_material: None,
            no_material_warned: false,
            extra_coordinates_warned: false,
            names: HashMap::new(),
            libraries: HashSet::new(),
        }
    }

    fn at(&self, line: u32) -> SourceLoc {
        loc(self.file, line)
    }

    fn warn(&mut self, line: u32, message: impl Into<String>) {
        let w = warning(self.at(line), message);
        self.desc.warnings.push(w);
    }

    pub(super) fn line(
        &mut self,
        text: &str,
        line: u32,
        read_mtl: &mut dyn FnMut(&str) -> Result<Vec<u8>, String>,
    ) -> Result<()> {
        let mut tokens = text.split_whitespace();
        let Some(keyword) = tokens.next() else {
            return Ok(());
        };
        match keyword {
            "v" => self.vertex(tokens, line),
            "f" => self.face(tokens, line),
            "vt" | "vn" | "s" => Ok(()),
            "o" | "g" => {
                let name = rest_of_line(text, keyword).to_owned();
                let done = std::mem::replace(
                    &mut self.current,
                    ObjectDesc {
                        name,
                        faces: Vec::new(),
                    },
                );
                if !done.faces.is_empty() {
                    self.desc.objects.push(done);
                }
                Ok(())
            }
            "usemtl" => {
                let name = rest_of_line(text, keyword);
                if name.is_empty() {
                    return Err(parse_error(
                        self.at(line),
                        "expected a material name after 'usemtl'",
                    ));
                }
                self.material = match self.names.get(name) {
                    Some(&index) => MaterialState::Known(index),
                    None => {
                        self.warn(
                            line,
                            format!(
                                "unknown material {} (not defined in any loaded material \
                                 library); using the default material",
                                show(name)
                            ),
                        );
                        MaterialState::Fallback
                    }
                };
                Ok(())
            }
            "mtllib" => self.mtllib(tokens, line, read_mtl),
            "l" => {
                self.warn(line, "line element ('l') ignored: only faces are used");
                Ok(())
            }
            "p" => {
                self.warn(line, "point element ('p') ignored: only faces are used");
                Ok(())
            }
            other => {
                self.warn(line, format!("unknown keyword {} ignored", show(other)));
                Ok(())
            }
        }
    }

    fn vertex(&mut self, tokens: SplitWhitespace<'_>, line: u32) -> Result<()> {
        let mut xyz = [0.0; 3];
        let mut count = 0usize;
        for token in tokens {
            let Ok(value) = token.parse::<f64>() else {
                let expected = if count < 3 {
                    "expected 3 numbers after 'v'"
                } else {
                    "expected only numbers after 'v'"
                };
                return Err(parse_error(
                    self.at(line),
                    format!("{expected}, found {}", show(token)),
                ));
            };
            if let Some(slot) = xyz.get_mut(count) {
                if !value.is_finite() {
                    return Err(parse_error(
                        self.at(line),
                        format!("vertex coordinate {} is not a finite number", show(token)),
                    ));
                }
                *slot = value;
            }
            count += 1;
        }
        if count < 3 {
            return Err(parse_error(
                self.at(line),
                format!("expected 3 numbers after 'v', found only {count}"),
            ));
        }
        if count > 4 && !self.extra_coordinates_warned {
            self.extra_coordinates_warned = true;
            self.warn(
                line,
                format!(
                    "'v' with {count} numbers: only x y z are used (w and vertex colours are \
                     ignored; further such lines are not reported)"
                ),
            );
        }
        if u32::try_from(self.desc.positions.len()).is_err() {
            return Err(parse_error(
                self.at(line),
                "too many vertices: at most 4294967296 are supported",
            ));
        }
        self.desc.positions.push(Vec3::new(xyz[0], xyz[1], xyz[2]));
        Ok(())
    }

    fn face(&mut self, tokens: SplitWhitespace<'_>, line: u32) -> Result<()> {
        let count = self.desc.positions.len();
        let mut vertices = Vec::new();
        for token in tokens {
            vertices.push(self.face_vertex(token, count, line)?);
        }
        if vertices.len() < 3 {
            return Err(parse_error(
                self.at(line),
                format!("a face needs at least 3 vertices, found {}", vertices.len()),
            ));
        }
        let material = self.face_material(line)?;
        let source = self.at(line);
        self.current.faces.push(FaceDesc {
            vertices,
            material,
            source,
        });
        Ok(())
    }

    /// One `i`, `i/t`, `i//n` or `i/t/n` of a face, resolved to a position index. Texture
    /// and normal indices must be integers but are otherwise ignored.
    fn face_vertex(&self, token: &str, count: usize, line: u32) -> Result<u32> {
        let bad_form = || {
            parse_error(
                self.at(line),
                format!(
                    "expected a face vertex 'i', 'i/t', 'i//n' or 'i/t/n' (integers), found {}",
                    show(token)
                ),
            )
        };
        let mut parts = token.split('/');
        let position = parts.next().unwrap_or("");
        let texture = parts.next();
        let normal = parts.next();
        if parts.next().is_some() {
            return Err(bad_form());
        }
        let form_ok = match (texture, normal) {
            (None, _) => true,
            (Some(t), None) => !t.is_empty(),
            (Some(_), Some(n)) => !n.is_empty(),
        };
        let is_int = |s: &str| s.parse::<i64>().is_ok();
        if !form_ok
            || !texture.is_none_or(|t| t.is_empty() || is_int(t))
            || !normal.is_none_or(is_int)
        {
            return Err(bad_form());
        }
        let Ok(index) = position.parse::<i64>() else {
            return Err(bad_form());
        };
        let resolved = if index > 0 {
            let i = index.unsigned_abs() - 1;
            (i < count as u64).then_some(i)
        } else if index < 0 {
            let back = index.unsigned_abs();
            (back <= count as u64).then(|| count as u64 - back)
        } else {
            return Err(parse_error(
                self.at(line),
                "vertex index 0 in face is invalid: indices start at 1 (negative ones count \
                 back from the last vertex)",
            ));
        };
        match resolved.and_then(|i| u32::try_from(i).ok()) {
            Some(i) => Ok(i),
            None => Err(parse_error(
                self.at(line),
                format!(
                    "vertex index {index} in face is out of range: {count} vertices are \
                     defined before this line"
                ),
            )),
        }
    }

    fn face_material(&mut self, line: u32) -> Result<u32> {
        match self.material {
            MaterialState::Known(index) => Ok(index),
            MaterialState::Unset => {
                if !self.no_material_warned && !self.options.materials_ignored {
                    self.no_material_warned = true;
                    self.warn(
                        line,
                        format!(
                            "faces before any 'usemtl' have no material; they use the \
                             default material ({DEFAULT_REFLECTANCE} grey)"
                        ),
                    );
                }
                self.default_material(line)
            }
            MaterialState::Fallback => self.default_material(line),
        }
    }

    /// The default material's index, created at its first use.
    fn default_material(&mut self, line: u32) -> Result<u32> {
        if let Some(index) = self.default_material {
            return Ok(index);
        }
        let index = self.material_index(self.desc.materials.len(), line)?;
        let source = self.at(line);
        self.desc.materials.push(MaterialDesc {
            name: DEFAULT_MATERIAL_NAME.to_owned(),
            reflectance: Rgb::splat(DEFAULT_REFLECTANCE),
            emission: Rgb::ZERO,
            two_sided: false,
            source,
            specular: Default::default(),
        });
        self.default_material = Some(index);
        Ok(index)
    }

    fn material_index(&self, index: usize, line: u32) -> Result<u32> {
        u32::try_from(index).map_err(|_| {
            parse_error(
                self.at(line),
                "too many materials: at most 4294967296 are supported",
            )
        })
    }

    fn mtllib(
        &mut self,
        tokens: SplitWhitespace<'_>,
        line: u32,
        read_mtl: &mut dyn FnMut(&str) -> Result<Vec<u8>, String>,
    ) -> Result<()> {
        let mut any = false;
        for name in tokens {
            any = true;
            let path = paths::resolve(&self.options.dir, name, self.options.allow_outside_paths)
                .map_err(|m| parse_error(self.at(line), format!("material library {m}")))?;
            if !self.libraries.insert(path.clone()) {
                continue;
            }
            match read_mtl(&path) {
                Ok(bytes) => {
                    let shown = paths::display_name(self.file, &self.options.dir, &path);
                    let start = self.desc.materials.len();
                    parse_mtl(
                        &bytes,
                        &shown,
                        &mut self.desc.materials,
                        &mut self.desc.warnings,
                    )?;
                    for index in start..self.desc.materials.len() {
                        let i = self.material_index(index, line)?;
                        if let Some(m) = self.desc.materials.get(index) {
                            self.names.insert(m.name.clone(), i);
                        }
                    }
                }
                Err(reason) => self.warn(
                    line,
                    format!(
                        "cannot read material library {}: {reason}; faces using its \
                         materials get the default material",
                        show(name)
                    ),
                ),
            }
        }
        if !any {
            return Err(parse_error(
                self.at(line),
                "expected a file name after 'mtllib'",
            ));
        }
        Ok(())
    }

    pub(super) fn finish(mut self) -> SceneDesc {
        if !self.current.faces.is_empty() {
            self.desc.objects.push(self.current);
        }
        self.desc
    }
}
