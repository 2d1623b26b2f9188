//! The loader's state, and what reads the scene in document order: ids and references,
//! `$` parameters, `<default>`, includes, and each element of `<scene>` handed to its
//! part.

use super::properties::snake_case;
use super::shapes::Mesh;
use super::xml::{parse_xml, Elem};
use super::{MitsubaOptions, MAX_INCLUDES, MAX_INCLUDE_DEPTH};
use crate::messages::{parse_error, quote, warning};
use crate::paths;
use radiosity::scene::{SceneDesc, Specular};
use radiosity::{Error, Result, Rgb, SourceLoc};
use std::collections::HashMap;

pub(super) struct SourceFile {
    /// Name used in messages.
    pub(super) display: String,
    /// Folder of the file, relative to the root ([`crate::paths`]; empty for the root).
    pub(super) dir: String,
    /// Mitsuba 0.x names (camelCase) are converted to snake_case.
    pub(super) old_names: bool,
}

/// What an `id` names.
#[derive(Clone, Debug)]
pub(super) enum Def {
    Bsdf(usize),
    Texture(Texture),
    Group(usize),
    Other(&'static str),
}

impl Def {
    pub(super) fn what(&self) -> &'static str {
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
pub(super) struct Texture {
    pub(super) rgb: Rgb,
    /// What was done, for the warning at each use.
    pub(super) note: String,
}

/// A bsdf reduced to what radiosity keeps.
#[derive(Clone, Debug)]
pub(super) struct Bsdf {
    pub(super) name: String,
    pub(super) reflectance: Rgb,
    pub(super) two_sided: bool,
    pub(super) specular: Specular,
    pub(super) source: SourceLoc,
}

pub(super) struct Loader<'a> {
    pub(super) options: &'a MitsubaOptions,
    pub(super) read: &'a mut dyn FnMut(&str) -> Result<Vec<u8>, String>,
    pub(super) scene_file: String,
    pub(super) files: Vec<SourceFile>,
    pub(super) params: HashMap<String, String>,
    pub(super) ids: HashMap<String, (Def, SourceLoc)>,
    pub(super) bsdfs: Vec<Bsdf>,
    pub(super) default_bsdf: Option<usize>,
    /// Non-emitting material of each bsdf.
    pub(super) plain_materials: HashMap<usize, u32>,
    pub(super) groups: Vec<Vec<Mesh>>,
    pub(super) counters: HashMap<String, usize>,
    /// Paths of the files being read, the scene first.
    pub(super) include_stack: Vec<String>,
    pub(super) includes: usize,
    pub(super) desc: SceneDesc,
}

impl Loader<'_> {
    pub(super) fn loc(&self, e: &Elem) -> SourceLoc {
        let file = self.files.get(e.src).map_or("", |f| f.display.as_str());
        loc(file, e.line)
    }
    pub(super) fn error(&self, e: &Elem, message: impl Into<String>) -> Error {
        parse_error(self.loc(e), message)
    }
    pub(super) fn warn(&mut self, e: &Elem, message: impl Into<String>) {
        let location = self.loc(e);
        self.desc.warnings.push(warning(location, message));
    }
    pub(super) fn count(&mut self, ty: &str) -> usize {
        let c = self.counters.entry(ty.to_owned()).or_insert(0);
        *c += 1;
        *c - 1
    }
    pub(super) fn old_names(&self, e: &Elem) -> bool {
        self.files.get(e.src).is_some_and(|f| f.old_names)
    }

    /// An attribute with `$name` substituted.
    pub(super) fn attr(&self, e: &Elem, key: &str) -> Result<Option<String>> {
        match e.attrs.iter().find(|(k, _)| k == key) {
            None => Ok(None),
            Some((_, v)) => self.substitute(v, e).map(Some),
        }
    }
    pub(super) fn required(&self, e: &Elem, key: &str) -> Result<String> {
        self.attr(e, key)?
            .ok_or_else(|| self.error(e, format!("<{}> needs a '{key}' attribute", e.tag)))
    }
    /// The `name` attribute, converted from camelCase for Mitsuba 0.x files.
    pub(super) fn name_attr(&self, e: &Elem) -> Result<Option<String>> {
        let name = self.attr(e, "name")?;
        Ok(if self.old_names(e) {
            name.map(|n| snake_case(&n))
        } else {
            name
        })
    }
    pub(super) fn substitute(&self, v: &str, e: &Elem) -> Result<String> {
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

    pub(super) fn describe(&self, e: &Elem) -> String {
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

    pub(super) fn register(&mut self, e: &Elem, id: Option<&str>, def: Def) -> Result<()> {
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
    pub(super) fn lookup(&self, e: &Elem, id: &str) -> Result<Def> {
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
    pub(super) fn read_relative(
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
    pub(super) fn display(&self, path: &str) -> String {
        paths::display_name(&self.scene_file, &self.options.dir, path)
    }

    pub(super) fn scene_root(&mut self, root: &Elem) -> Result<()> {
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

    pub(super) fn scene_children(&mut self, root: &Elem) -> Result<()> {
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

    pub(super) fn include(&mut self, e: &Elem) -> Result<()> {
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
}

pub(super) fn loc(file: &str, line: u32) -> SourceLoc {
    SourceLoc {
        file: file.to_owned(),
        line: line.max(1),
    }
}
