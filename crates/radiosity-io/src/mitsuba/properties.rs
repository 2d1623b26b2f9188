//! A plugin's properties: value elements (`<float>`, `<rgb>`, `<spectrum>`...) parsed
//! into values, the nested objects and references, typed access that marks what was
//! read, and warnings for what was not.

use super::loader::{loc, Def, Loader};
use super::transform::Mat4;
use super::xml::Elem;
use super::{GREY, OBJECT_TAGS, VALUE_TAGS};
use crate::messages::{parse_error, quote, warning};
use radiosity::{Error, Result, Rgb, Vec3};

/// A parsed value element.
#[derive(Clone, Debug)]
pub(super) enum Value {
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
pub(super) struct Prop {
    pub(super) name: String,
    pub(super) tag: String,
    pub(super) value: Value,
    pub(super) line: u32,
    pub(super) used: bool,
}

#[derive(Clone, Debug)]
pub(super) struct Child<'e> {
    pub(super) elem: &'e Elem,
    /// Its `name` attribute.
    pub(super) name: Option<String>,
    /// For `<ref>`: the id and what it names.
    pub(super) reference: Option<(String, Def)>,
    pub(super) used: bool,
}

/// The parameters and nested objects of one plugin element.
pub(super) struct Props<'e> {
    /// `<shape type="...">`, for messages.
    pub(super) kind: String,
    pub(super) file: String,
    pub(super) values: Vec<Prop>,
    pub(super) children: Vec<Child<'e>>,
}

impl<'e> Props<'e> {
    pub(super) fn get(&mut self, name: &str) -> Option<Prop> {
        let p = self.values.iter_mut().find(|p| p.name == name)?;
        p.used = true;
        Some(p.clone())
    }
    pub(super) fn type_error(&self, p: &Prop, expected: &str) -> Error {
        parse_error(
            loc(&self.file, p.line),
            format!(
                "parameter '{}' of {} must be {expected}, not <{}>",
                p.name, self.kind, p.tag
            ),
        )
    }
    pub(super) fn float(&mut self, name: &str) -> Result<Option<f64>> {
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
    pub(super) fn integer(&mut self, name: &str) -> Result<Option<i64>> {
        match self.get(name) {
            None => Ok(None),
            Some(Prop {
                value: Value::Integer(v),
                ..
            }) => Ok(Some(v)),
            Some(p) => Err(self.type_error(&p, "an <integer>")),
        }
    }
    pub(super) fn boolean(&mut self, name: &str) -> Result<Option<bool>> {
        match self.get(name) {
            None => Ok(None),
            Some(Prop {
                value: Value::Boolean(v),
                ..
            }) => Ok(Some(v)),
            Some(p) => Err(self.type_error(&p, "a <boolean>")),
        }
    }
    pub(super) fn string(&mut self, name: &str) -> Result<Option<String>> {
        match self.get(name) {
            None => Ok(None),
            Some(Prop {
                value: Value::Str(v),
                ..
            }) => Ok(Some(v)),
            Some(p) => Err(self.type_error(&p, "a <string>")),
        }
    }
    pub(super) fn vector(&mut self, name: &str) -> Result<Option<Vec3>> {
        match self.get(name) {
            None => Ok(None),
            Some(Prop {
                value: Value::Vector(v),
                ..
            }) => Ok(Some(v)),
            Some(p) => Err(self.type_error(&p, "a <point> or <vector>")),
        }
    }
    pub(super) fn transform(&mut self, name: &str) -> Result<Option<Mat4>> {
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
    pub(super) fn ignore(&mut self, names: &[&str]) {
        for p in &mut self.values {
            if names.contains(&p.name.as_str()) {
                p.used = true;
            }
        }
    }
    /// Mark everything as used (the plugin's warning already covers it).
    pub(super) fn silence(&mut self) {
        self.values.iter_mut().for_each(|p| p.used = true);
        self.children.iter_mut().for_each(|c| c.used = true);
    }
    /// Take the unused children that `f` accepts, marking them used.
    pub(super) fn take_children(&mut self, f: impl Fn(&Child<'e>) -> bool) -> Vec<Child<'e>> {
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

pub(super) fn is_nested(c: &Child<'_>, tag: &str) -> bool {
    c.reference.is_none() && c.elem.tag == tag
}

pub(super) fn is_bsdf(c: &Child<'_>) -> bool {
    match &c.reference {
        Some((_, def)) => matches!(def, Def::Bsdf(_)),
        None => c.elem.tag == "bsdf",
    }
}

impl Loader<'_> {
    pub(super) fn numbers(&self, e: &Elem, text: &str) -> Result<Vec<f64>> {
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
    pub(super) fn float_attr(&self, e: &Elem, key: &str) -> Result<Option<f64>> {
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
    pub(super) fn vec3_attr(&self, e: &Elem, key: &str) -> Result<Option<Vec3>> {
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
    pub(super) fn xyz(&self, e: &Elem, default: f64) -> Result<Vec3> {
        if let Some(v) = self.vec3_attr(e, "value")? {
            return Ok(v);
        }
        let c = |k: &str| -> Result<f64> { Ok(self.float_attr(e, k)?.unwrap_or(default)) };
        Ok(Vec3::new(c("x")?, c("y")?, c("z")?))
    }

    pub(super) fn value(&mut self, c: &Elem) -> Result<Value> {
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

    /// The parameters and nested objects of `e`.
    pub(super) fn props<'e>(&mut self, e: &'e Elem) -> Result<Props<'e>> {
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
    pub(super) fn finish(&mut self, props: Props<'_>) {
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
    pub(super) fn colour(
        &mut self,
        props: &mut Props<'_>,
        name: &str,
        default: Rgb,
    ) -> Result<Rgb> {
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
}

/// A number for messages: at most 4 decimals, trailing zeros dropped.
pub(super) fn num(v: f64) -> String {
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

pub(super) fn rgb_text(c: Rgb) -> String {
    format!("{}, {}, {}", num(c.0[0]), num(c.0[1]), num(c.0[2]))
}

/// Numbers separated by commas and/or whitespace; `None` if any is not a finite number.
pub(super) fn numbers(text: &str) -> Option<Vec<f64>> {
    text.split(|c: char| c == ',' || c.is_whitespace())
        .filter(|t| !t.is_empty())
        .map(|t| t.parse::<f64>().ok().filter(|v| v.is_finite()))
        .collect()
}

pub(super) fn hex_colour(text: &str) -> Option<Rgb> {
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
pub(super) fn snake_case(s: &str) -> String {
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
