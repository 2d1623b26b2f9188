//! Thermal boundary conditions for [`radiosity::thermal::solve`], from a TOML or a CSV
//! file: per group (OBJ `o`/`g` name) or per face, an emissivity and one of a temperature
//! (K), a net flux (W/m², positive = net emitted) or adiabatic; optionally a default and
//! the ambient temperature (K). The formats, with examples, are in `docs/heat.md`.
//!
//! Parsing checks every value and names the file and line of each error; [`resolve`]
//! then gives every face of a mesh exactly one condition (face rows over group rows over
//! the default).

use std::collections::HashMap;

use crate::messages::line_of;
use radiosity::thermal::{Condition, FaceCondition};
use radiosity::{Error, ErrorKind, SourceLoc};
use serde::Deserialize;
use toml::Spanned;

/// Which faces a row applies to.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Target {
    /// Every face of the mesh group (object) of this name.
    Group(String),
    /// These face indices, 0-based, as in the view factor matrix.
    Faces(Vec<u32>),
    /// Every face no group or face row names.
    Default,
}

/// One entry of a condition file: the faces it applies to and their condition.
#[derive(Clone, Debug, PartialEq)]
pub struct ConditionRow {
    /// The faces.
    pub target: Target,
    /// Their emissivity (dimensionless, in (0, 1]) and temperature (K), net flux (W/m²)
    /// or adiabatic condition.
    pub condition: FaceCondition,
    /// Where the entry is (its `[[surface]]`/`[default]` header, or its CSV line).
    pub source: SourceLoc,
}

/// A parsed condition file.
#[derive(Clone, Debug, PartialEq)]
pub struct HeatSpec {
    /// The file the spec was read from (as the caller named it), for messages.
    pub file: String,
    /// Temperature of the black surroundings seen through openings, K (`None`: 0 K).
    pub ambient_temperature: Option<f64>,
    /// The entries, in file order.
    pub rows: Vec<ConditionRow>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Root {
    ambient_temperature: Option<Spanned<f64>>,
    default: Option<Spanned<Entry>>,
    #[serde(default)]
    surface: Vec<Spanned<Entry>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Entry {
    group: Option<Spanned<String>>,
    faces: Option<Spanned<Vec<u32>>>,
    emissivity: Spanned<f64>,
    temperature: Option<Spanned<f64>>,
    flux: Option<Spanned<f64>>,
    adiabatic: Option<Spanned<bool>>,
}

fn parse_error(file: &str, line: u32, message: impl Into<String>) -> Error {
    Error::at(
        ErrorKind::Parse,
        SourceLoc {
            file: file.to_string(),
            line,
        },
        message,
    )
}

fn check_emissivity(e: f64) -> Result<f64, String> {
    if e > 0.0 && e <= 1.0 {
        Ok(e)
    } else {
        Err(format!("emissivity must be in (0, 1], got {e}"))
    }
}

fn check_temperature(what: &str, t: f64) -> Result<f64, String> {
    if t >= 0.0 && t.is_finite() {
        Ok(t)
    } else {
        Err(format!("{what} must be finite and ≥ 0 K, got {t}"))
    }
}

fn check_flux(q: f64) -> Result<f64, String> {
    if q.is_finite() {
        Ok(q)
    } else {
        Err(format!("flux must be a finite number of W/m², got {q}"))
    }
}

const EXACTLY_ONE: &str =
    "needs exactly one of temperature (K), flux (W/m², positive = net emitted) or adiabatic = true";

/// Parse the TOML form (see `docs/heat.md`). `file` names the text in messages.
pub fn parse_heat_toml(text: &str, file: &str) -> radiosity::Result<HeatSpec> {
    let root: Root = toml::from_str(text).map_err(|e| {
        let line = e
            .span()
            .map(|s| line_of(text.as_bytes(), s.start))
            .unwrap_or(1);
        parse_error(file, line, e.message().trim_end().to_string())
    })?;
    let at = |offset: usize| line_of(text.as_bytes(), offset);
    let ambient_temperature = match &root.ambient_temperature {
        None => None,
        Some(t) => Some(
            check_temperature("ambient_temperature", *t.get_ref())
                .map_err(|m| parse_error(file, at(t.span().start), m))?,
        ),
    };
    let mut rows = Vec::new();
    let entries = root
        .default
        .iter()
        .map(|d| (true, d))
        .chain(root.surface.iter().map(|s| (false, s)));
    for (is_default, spanned) in entries {
        let line = at(spanned.span().start);
        let e = spanned.get_ref();
        let err =
            |offset: Option<usize>, m: String| parse_error(file, offset.map(at).unwrap_or(line), m);
        let target = match (is_default, &e.group, &e.faces) {
            (true, None, None) => Target::Default,
            (true, g, f) => {
                let offset = g.as_ref().map(|g| g.span().start);
                let offset = offset.or(f.as_ref().map(|f| f.span().start));
                return Err(err(
                    offset,
                    "[default] applies to every face no [[surface]] names: it takes no group \
                     or faces"
                        .into(),
                ));
            }
            (false, Some(g), None) => {
                if g.get_ref().is_empty() {
                    return Err(err(Some(g.span().start), "group name is empty".into()));
                }
                Target::Group(g.get_ref().clone())
            }
            (false, None, Some(f)) => {
                let mut list = f.get_ref().clone();
                if list.is_empty() {
                    return Err(err(Some(f.span().start), "faces = [] names no face".into()));
                }
                list.sort_unstable();
                list.dedup();
                Target::Faces(list)
            }
            (false, Some(_), Some(f)) => {
                return Err(err(
                    Some(f.span().start),
                    "a [[surface]] takes a group or faces, not both".into(),
                ))
            }
            (false, None, None) => {
                return Err(err(
                    None,
                    "a [[surface]] needs group = \"name\" or faces = [indices]".into(),
                ))
            }
        };
        let emissivity = check_emissivity(*e.emissivity.get_ref())
            .map_err(|m| err(Some(e.emissivity.span().start), m))?;
        let adiabatic = e.adiabatic.as_ref().filter(|a| *a.get_ref());
        let given =
            e.temperature.is_some() as u8 + e.flux.is_some() as u8 + adiabatic.is_some() as u8;
        if given != 1 {
            let what = if is_default {
                "[default]"
            } else {
                "a [[surface]]"
            };
            let more = if given > 1 { ", not several" } else { "" };
            return Err(err(None, format!("{what} {EXACTLY_ONE}{more}")));
        }
        let condition = if let Some(t) = &e.temperature {
            Condition::Temperature(
                check_temperature("temperature", *t.get_ref())
                    .map_err(|m| err(Some(t.span().start), m))?,
            )
        } else if let Some(q) = &e.flux {
            Condition::NetFlux(check_flux(*q.get_ref()).map_err(|m| err(Some(q.span().start), m))?)
        } else {
            Condition::Adiabatic
        };
        rows.push(ConditionRow {
            target,
            condition: FaceCondition {
                emissivity,
                condition,
            },
            source: SourceLoc {
                file: file.to_string(),
                line,
            },
        });
    }
    Ok(HeatSpec {
        file: file.to_string(),
        ambient_temperature,
        rows,
    })
}

/// The CSV header line, required before any row.
pub const CSV_HEADER: &str = "target,emissivity,condition,value";

/// Parse the CSV form (see `docs/heat.md`). `file` names the text in messages.
pub fn parse_heat_csv(text: &str, file: &str) -> radiosity::Result<HeatSpec> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let mut header = false;
    let mut ambient: Option<(f64, u32)> = None;
    let mut default_line: Option<u32> = None;
    let mut rows = Vec::new();
    for (k, raw) in text.split('\n').enumerate() {
        let line = k as u32 + 1;
        let l = raw.trim();
        if l.is_empty() || l.starts_with('#') {
            continue;
        }
        let err = |m: String| parse_error(file, line, m);
        let fields: Vec<&str> = l.split(',').map(str::trim).collect();
        if !header {
            let names: Vec<&str> = CSV_HEADER.split(',').collect();
            let same = fields.len() == names.len()
                && fields
                    .iter()
                    .zip(&names)
                    .all(|(a, b)| a.eq_ignore_ascii_case(b));
            if !same {
                return Err(err(format!(
                    "expected the header line `{CSV_HEADER}` first, got `{}`",
                    shorten(l)
                )));
            }
            header = true;
            continue;
        }
        if fields.len() != 4 {
            return Err(err(format!(
                "expected 4 columns ({CSV_HEADER}), found {}",
                fields.len()
            )));
        }
        let (target, eps, cond, value) = (fields[0], fields[1], fields[2], fields[3]);
        let number = |what: &str, s: &str| -> radiosity::Result<f64> {
            s.parse::<f64>().map_err(|_| {
                err(if s.is_empty() {
                    format!("{what} is missing")
                } else {
                    format!("{what} '{}' is not a number", shorten(s))
                })
            })
        };
        if target.eq_ignore_ascii_case("ambient") {
            if !eps.is_empty() {
                return Err(err(
                    "the ambient row takes no emissivity (the surroundings are black): leave \
                     the column empty"
                        .into(),
                ));
            }
            if cond != "temperature" {
                return Err(err(format!(
                    "the ambient row's condition must be temperature, got '{}'",
                    shorten(cond)
                )));
            }
            let t = number("the ambient temperature", value)?;
            let t = check_temperature("the ambient temperature", t).map_err(err)?;
            if let Some((_, first)) = ambient {
                return Err(err(format!(
                    "the ambient temperature is given twice: lines {first} and {line}"
                )));
            }
            ambient = Some((t, line));
            continue;
        }
        let target = if target == "*" {
            if let Some(first) = default_line {
                return Err(err(format!(
                    "two default (*) rows: lines {first} and {line}"
                )));
            }
            default_line = Some(line);
            Target::Default
        } else if let Some(n) = strip_prefix_ignore_case(target, "face:") {
            let n = n.trim();
            let index = n.parse::<u32>().map_err(|_| {
                err(format!(
                    "face:N needs a face index (a whole number ≥ 0), got '{}'",
                    shorten(n)
                ))
            })?;
            Target::Faces(vec![index])
        } else {
            let name = strip_prefix_ignore_case(target, "group:")
                .map(str::trim)
                .unwrap_or(target);
            if name.is_empty() {
                return Err(err("the target (group name, face:N or *) is empty".into()));
            }
            Target::Group(name.to_string())
        };
        let emissivity = check_emissivity(number("emissivity", eps)?).map_err(err)?;
        let condition = match cond {
            "temperature" => Condition::Temperature(
                check_temperature("temperature", number("the temperature (K)", value)?)
                    .map_err(err)?,
            ),
            "flux" => {
                Condition::NetFlux(check_flux(number("the flux (W/m²)", value)?).map_err(err)?)
            }
            "adiabatic" => {
                if !value.is_empty() {
                    return Err(err(format!(
                        "adiabatic takes no value (leave the column empty), got '{}'",
                        shorten(value)
                    )));
                }
                Condition::Adiabatic
            }
            other => {
                return Err(err(format!(
                    "unknown condition '{}': expected temperature, flux or adiabatic",
                    shorten(other)
                )))
            }
        };
        rows.push(ConditionRow {
            target,
            condition: FaceCondition {
                emissivity,
                condition,
            },
            source: SourceLoc {
                file: file.to_string(),
                line,
            },
        });
    }
    if !header {
        return Err(parse_error(
            file,
            1,
            format!("the file has no header line `{CSV_HEADER}`"),
        ));
    }
    Ok(HeatSpec {
        file: file.to_string(),
        ambient_temperature: ambient.map(|(t, _)| t),
        rows,
    })
}

fn strip_prefix_ignore_case<'a>(s: &'a str, prefix: &str) -> Option<&'a str> {
    let head = s.get(..prefix.len())?;
    if head.eq_ignore_ascii_case(prefix) {
        s.get(prefix.len()..)
    } else {
        None
    }
}

/// At most 40 characters of user text, for messages.
fn shorten(s: &str) -> String {
    let mut out: String = s.chars().take(40).collect();
    if out.len() < s.len() {
        out.push('…');
    }
    out
}

/// One condition per face. `face_groups[i]` is face i's group (object) name, for faces in
/// view factor order.
///
/// Precedence: face rows over group rows over the default. Errors: two rows naming the
/// same face at the same precedence (naming both lines); a group or face index that
/// matches nothing (listing the available group names, at most 20); faces left without
/// any condition when there is no default (how many, and the first few).
pub fn resolve(spec: &HeatSpec, face_groups: &[&str]) -> radiosity::Result<Vec<FaceCondition>> {
    let n = face_groups.len();
    let mut groups: HashMap<&str, Vec<usize>> = HashMap::new();
    for (i, g) in face_groups.iter().enumerate() {
        groups.entry(g).or_default().push(i);
    }
    let mut by_face: Vec<Option<usize>> = vec![None; n];
    let mut by_group: Vec<Option<usize>> = vec![None; n];
    let mut default: Option<usize> = None;
    let twice = |i: usize, first: usize, second: usize, level: &str| {
        let (a, b) = (&spec.rows[first].source, &spec.rows[second].source);
        Error::at(
            ErrorKind::InvalidConfig,
            b.clone(),
            format!(
                "face {i} (group '{}') gets two {level} conditions, from {a} and {b}",
                face_groups[i]
            ),
        )
    };
    for (r, row) in spec.rows.iter().enumerate() {
        match &row.target {
            Target::Default => {
                if let Some(d) = default {
                    return Err(Error::at(
                        ErrorKind::InvalidConfig,
                        row.source.clone(),
                        format!(
                            "two defaults, from {} and {}",
                            spec.rows[d].source, row.source
                        ),
                    ));
                }
                default = Some(r);
            }
            Target::Group(name) => {
                let Some(faces) = groups.get(name.as_str()) else {
                    return Err(Error::at(
                        ErrorKind::NotFound,
                        row.source.clone(),
                        format!(
                            "no group named '{name}' in the mesh (it has: {})",
                            group_list(face_groups)
                        ),
                    ));
                };
                for &i in faces {
                    if let Some(first) = by_group[i] {
                        return Err(twice(i, first, r, "group"));
                    }
                    by_group[i] = Some(r);
                }
            }
            Target::Faces(list) => {
                if list.is_empty() {
                    return Err(Error::at(
                        ErrorKind::InvalidConfig,
                        row.source.clone(),
                        "the entry names no face",
                    ));
                }
                for &f in list {
                    let i = f as usize;
                    if i >= n {
                        return Err(Error::at(
                            ErrorKind::NotFound,
                            row.source.clone(),
                            format!(
                                "face {f} does not exist: the mesh has {n} faces (0 to {})",
                                n as i64 - 1
                            ),
                        ));
                    }
                    match by_face[i] {
                        Some(first) if first != r => return Err(twice(i, first, r, "face")),
                        _ => by_face[i] = Some(r),
                    }
                }
            }
        }
    }
    let mut missing = Vec::new();
    let out: Vec<FaceCondition> = (0..n)
        .map(|i| {
            let r = by_face[i].or(by_group[i]).or(default);
            if r.is_none() {
                missing.push(i);
            }
            r.map(|r| spec.rows[r].condition).unwrap_or(FaceCondition {
                emissivity: 1.0,
                condition: Condition::Adiabatic,
            })
        })
        .collect();
    if !missing.is_empty() {
        let first: Vec<String> = missing.iter().take(8).map(|i| i.to_string()).collect();
        let mut names: Vec<&str> = missing.iter().map(|&i| face_groups[i]).collect();
        names.sort_unstable();
        names.dedup();
        return Err(Error::at(
            ErrorKind::InvalidConfig,
            SourceLoc {
                file: spec.file.clone(),
                line: 0,
            },
            format!(
                "{} of {n} faces have no condition and there is no default: faces {}{} (in \
                 groups {}); name them, or add a default ([default] in TOML, a `*` row in CSV)",
                missing.len(),
                first.join(", "),
                if missing.len() > 8 { ", …" } else { "" },
                quoted_list(&names)
            ),
        ));
    }
    Ok(out)
}

/// The distinct group names, sorted, at most 20.
fn group_list(face_groups: &[&str]) -> String {
    let mut names: Vec<&str> = face_groups.to_vec();
    names.sort_unstable();
    names.dedup();
    if names.is_empty() {
        return "no faces".into();
    }
    quoted_list(&names)
}

fn quoted_list(names: &[&str]) -> String {
    let mut s: Vec<String> = names.iter().take(20).map(|n| format!("'{n}'")).collect();
    if names.len() > 20 {
        s.push(format!("… and {} more", names.len() - 20));
    }
    s.join(", ")
}

#[cfg(test)]
mod tests {
    use super::*;

    const TOML: &str = r#"# heat test
ambient_temperature = 293.15

[default]
emissivity = 0.9
adiabatic = true

[[surface]]
group = "heater"
emissivity = 0.85
temperature = 600.0

[[surface]]
faces = [4, 1]
emissivity = 0.5
flux = -120.5

[[surface]]
group = "lid"
emissivity = 1
temperature = 300
"#;

    const CSV: &str = "# heat test\r
target,emissivity,condition,value\r
ambient,,temperature,293.15\r
\r
*, 0.9, adiabatic,\r
heater,0.85,temperature,600\r
face:4,0.5,flux,-120.5\r
face:1,0.5,flux,-120.5\r
group:lid,1,temperature,300\r
";

    /// Faces 0-1 heater, 2-4 wall, 5 lid, 6 wall.
    const GROUPS: [&str; 7] = ["heater", "heater", "wall", "wall", "wall", "lid", "wall"];

    fn toml_err(text: &str) -> Error {
        parse_heat_toml(text, "h.toml").unwrap_err()
    }
    fn csv_err(text: &str) -> Error {
        parse_heat_csv(text, "h.csv").unwrap_err()
    }
    fn line(e: &Error) -> u32 {
        e.location.as_ref().expect("a location").line
    }

    fn fc(emissivity: f64, condition: Condition) -> FaceCondition {
        FaceCondition {
            emissivity,
            condition,
        }
    }

    #[test]
    fn toml_and_csv_give_the_same_conditions() {
        let t = parse_heat_toml(TOML, "h.toml").unwrap();
        let c = parse_heat_csv(CSV, "h.csv").unwrap();
        assert_eq!(t.ambient_temperature, Some(293.15));
        assert_eq!(c.ambient_temperature, Some(293.15));
        assert_eq!(t.rows[0].target, Target::Default);
        assert_eq!(t.rows[0].source.line, 4);
        assert_eq!(t.rows[2].target, Target::Faces(vec![1, 4]));
        assert_eq!(t.rows[2].source.line, 13);
        assert_eq!(c.rows[3].source.line, 8);
        let a = resolve(&t, &GROUPS).unwrap();
        let b = resolve(&c, &GROUPS).unwrap();
        assert_eq!(a, b);
        // Face rows beat the heater group (face 1) and the wall group (face 4).
        let heater = fc(0.85, Condition::Temperature(600.0));
        let sink = fc(0.5, Condition::NetFlux(-120.5));
        let wall = fc(0.9, Condition::Adiabatic);
        let lid = fc(1.0, Condition::Temperature(300.0));
        assert_eq!(a, vec![heater, sink, wall, wall, sink, lid, wall]);
    }

    #[test]
    fn toml_value_errors_name_their_line() {
        let cases: [(&str, u32, &str); 12] = [
            (
                "[default]\nemissivity = 0\nadiabatic = true\n",
                2,
                "emissivity must be in (0, 1]",
            ),
            (
                "[default]\nemissivity = 1.5\nadiabatic = true\n",
                2,
                "got 1.5",
            ),
            (
                "[default]\nemissivity = nan\nadiabatic = true\n",
                2,
                "emissivity",
            ),
            (
                "\n[[surface]]\ngroup = \"a\"\nemissivity = 0.5\ntemperature = -1\n",
                5,
                "≥ 0 K, got -1",
            ),
            (
                "[[surface]]\ngroup = \"a\"\nemissivity = 0.5\ntemperature = inf\n",
                4,
                "finite",
            ),
            (
                "[[surface]]\ngroup = \"a\"\nemissivity = 0.5\nflux = nan\n",
                4,
                "flux must be",
            ),
            (
                "\n\n[[surface]]\ngroup = \"a\"\nemissivity = 0.5\n",
                3,
                "exactly one of",
            ),
            (
                "[[surface]]\ngroup = \"a\"\nemissivity = 0.5\nflux = 1\nadiabatic = true\n",
                1,
                "not several",
            ),
            (
                "[[surface]]\ngroup = \"a\"\nemissivity = 0.5\nadiabatic = false\n",
                1,
                "exactly one of",
            ),
            (
                "[[surface]]\ngroup = \"a\"\nemisivity = 0.5\nadiabatic = true\n",
                3,
                "emisivity",
            ),
            ("ambient = 3\n", 1, "ambient"),
            (
                "ambient_temperature = -5\n",
                1,
                "ambient_temperature must be",
            ),
        ];
        for (text, l, msg) in cases {
            let e = toml_err(text);
            assert!(e.message.contains(msg), "{text:?}: {e}");
            assert_eq!(line(&e), l, "{text:?}: {e}");
            assert_eq!(e.location.as_ref().unwrap().file, "h.toml");
        }
        let e = toml_err("[[surface]]\nemissivity = 0.5\nadiabatic = true\n");
        assert!(e.message.contains("needs group"), "{e}");
        let e = toml_err(
            "[[surface]]\ngroup = \"a\"\nfaces = [1]\nemissivity = 0.5\nadiabatic = true\n",
        );
        assert!(e.message.contains("not both") && line(&e) == 3, "{e}");
        let e = toml_err("[[surface]]\nfaces = [-1]\nemissivity = 0.5\nadiabatic = true\n");
        assert_eq!(line(&e), 2, "{e}");
        let e = toml_err("[[surface]]\nfaces = []\nemissivity = 0.5\nadiabatic = true\n");
        assert!(e.message.contains("names no face"), "{e}");
        let e = toml_err("[default]\ngroup = \"x\"\nemissivity = 0.5\nadiabatic = true\n");
        assert!(e.message.contains("takes no group") && line(&e) == 2, "{e}");
        let e = toml_err("[[surface]]\ngroup = \"a\"\nadiabatic = true\n");
        assert!(e.message.contains("emissivity"), "{e}");
        let e = toml_err("[[surface]]\ngroup = \"a\"\nemissivity = 0.5\ntemperature = \"hot\"\n");
        assert_eq!(line(&e), 4, "{e}");
        let e = toml_err("[surface\n");
        assert_eq!(line(&e), 1, "{e}");
    }

    #[test]
    fn csv_errors_name_their_line() {
        let h = "target,emissivity,condition,value\n";
        let cases: [(String, u32, &str); 14] = [
            ("target,emissivity,value\n".into(), 1, "expected the header"),
            ("# only a comment\n".into(), 1, "no header"),
            (format!("{h}a,0.5,temperature\n"), 2, "expected 4 columns"),
            (format!("{h}a,0.5,temperature,300,1\n"), 2, "found 5"),
            (
                format!("{h}\n# c\na,0,temperature,300\n"),
                4,
                "emissivity must be in (0, 1]",
            ),
            (format!("{h}a,1.5,temperature,300\n"), 2, "got 1.5"),
            (
                format!("{h}a,NaN,temperature,300\n"),
                2,
                "emissivity must be",
            ),
            (
                format!("{h}a,x,temperature,300\n"),
                2,
                "emissivity 'x' is not a number",
            ),
            (format!("{h}a,0.5,temperature,-1\n"), 2, "≥ 0 K, got -1"),
            (
                format!("{h}a,0.5,temperature,\n"),
                2,
                "temperature (K) is missing",
            ),
            (format!("{h}a,0.5,heat,3\n"), 2, "unknown condition 'heat'"),
            (format!("{h}a,0.5,adiabatic,3\n"), 2, "takes no value"),
            (format!("{h}face:x,0.5,adiabatic,\n"), 2, "face index"),
            (
                format!("{h}*,0.5,adiabatic,\n*,0.5,adiabatic,\n"),
                3,
                "lines 2 and 3",
            ),
        ];
        for (text, l, msg) in &cases {
            let e = csv_err(text);
            assert!(e.message.contains(msg), "{text:?}: {e}");
            assert_eq!(line(&e), *l, "{text:?}: {e}");
            assert_eq!(e.location.as_ref().unwrap().file, "h.csv");
        }
        let e = csv_err(&format!("{h}ambient,0.5,temperature,300\n"));
        assert!(e.message.contains("no emissivity"), "{e}");
        let e = csv_err(&format!("{h}ambient,,flux,300\n"));
        assert!(e.message.contains("must be temperature"), "{e}");
        let e = csv_err(&format!(
            "{h}ambient,,temperature,300\nambient,,temperature,1\n"
        ));
        assert!(e.message.contains("lines 2 and 3"), "{e}");
        let e = csv_err(&format!("{h}a,0.5,flux,inf\n"));
        assert!(e.message.contains("flux must be"), "{e}");
        let e = csv_err(&format!("{h},0.5,flux,1\n"));
        assert!(e.message.contains("empty"), "{e}");
        // A group called "ambient" is written group:ambient.
        let s = parse_heat_csv(&format!("{h}group:ambient,0.5,flux,1\n"), "h.csv").unwrap();
        assert_eq!(s.rows[0].target, Target::Group("ambient".into()));
        assert_eq!(s.ambient_temperature, None);
    }

    #[test]
    fn resolve_errors() {
        let h = "target,emissivity,condition,value\n";
        let spec = |rows: &str| parse_heat_csv(&format!("{h}{rows}"), "h.csv").unwrap();
        // Two group rows for one group: both lines named.
        let e = resolve(
            &spec("*,0.5,adiabatic,\nwall,0.5,adiabatic,\nlid,1,temperature,3\nwall,0.5,flux,1\n"),
            &GROUPS,
        )
        .unwrap_err();
        assert!(e.message.contains("h.csv:3 and h.csv:5"), "{e}");
        assert!(e.message.contains("face 2 (group 'wall')"), "{e}");
        assert_eq!(line(&e), 5);
        // Two face rows for one face.
        let e = resolve(
            &spec("*,0.5,adiabatic,\nface:6,0.5,adiabatic,\nface:6,0.5,adiabatic,\n"),
            &GROUPS,
        )
        .unwrap_err();
        assert!(
            e.message
                .contains("two face conditions, from h.csv:3 and h.csv:4"),
            "{e}"
        );
        // A face row and a group row for one face are fine (the face row wins).
        let c = resolve(
            &spec("wall,0.5,adiabatic,\nface:6,0.7,adiabatic,\n*,1,temperature,9\n"),
            &GROUPS,
        )
        .unwrap();
        assert_eq!(c[6].emissivity, 0.7);
        assert_eq!(c[5], fc(1.0, Condition::Temperature(9.0)));
        // Unknown group: the available names listed.
        let e = resolve(&spec("walls,0.5,adiabatic,\n"), &GROUPS).unwrap_err();
        assert_eq!(e.kind, ErrorKind::NotFound);
        assert!(e.message.contains("'heater', 'lid', 'wall'"), "{e}");
        assert_eq!(line(&e), 2);
        let many: Vec<String> = (0..30).map(|i| format!("g{i:02}")).collect();
        let many: Vec<&str> = many.iter().map(|s| s.as_str()).collect();
        let e = resolve(&spec("walls,0.5,adiabatic,\n"), &many).unwrap_err();
        assert!(
            e.message.contains("'g19', … and 10 more") && !e.message.contains("g20"),
            "{e}"
        );
        // Face out of range.
        let e = resolve(&spec("face:7,0.5,adiabatic,\n"), &GROUPS).unwrap_err();
        assert!(
            e.message
                .contains("face 7 does not exist: the mesh has 7 faces (0 to 6)"),
            "{e}"
        );
        // Faces left over, no default.
        let e = resolve(&spec("heater,0.5,adiabatic,\n"), &GROUPS).unwrap_err();
        assert!(e.message.contains("5 of 7 faces have no condition"), "{e}");
        assert!(e.message.contains("faces 2, 3, 4, 5, 6"), "{e}");
        assert!(e.message.contains("'lid', 'wall'"), "{e}");
        assert_eq!(e.location.unwrap().file, "h.csv");
        // Two defaults in a spec built by hand.
        let mut s = spec("*,0.5,adiabatic,\n");
        s.rows.push(s.rows[0].clone());
        assert!(resolve(&s, &GROUPS)
            .unwrap_err()
            .message
            .contains("two defaults"));
        // No faces, no rows: nothing to do.
        assert!(resolve(&spec(""), &[]).unwrap().is_empty());
    }

    fn mutate(rng: &mut radiosity::math::SplitMix64, base: &[u8], tokens: &[&str]) -> Vec<u8> {
        let mut bytes = base.to_vec();
        for _ in 0..1 + rng.below(4) {
            let at = rng.below(bytes.len() + 1);
            match rng.below(6) {
                0 => {
                    if let Some(b) = bytes.get_mut(at) {
                        *b = rng.next_u64() as u8;
                    }
                }
                1 => bytes.truncate(at),
                2 | 3 => {
                    let token = tokens[rng.below(tokens.len())].as_bytes();
                    bytes.splice(at..at, token.iter().copied());
                }
                4 => {
                    let end = (at + rng.below(16)).min(bytes.len());
                    bytes.drain(at..end);
                }
                _ => {
                    // Duplicate a run of lines elsewhere.
                    let end = (at + rng.below(64)).min(bytes.len());
                    let copy = bytes[at..end].to_vec();
                    let to = rng.below(bytes.len() + 1);
                    bytes.splice(to..to, copy);
                }
            }
        }
        bytes
    }

    #[test]
    fn mutated_files_never_panic_and_errors_have_lines() {
        let toml_tokens = [
            "[",
            "]",
            "=",
            "\"",
            "nan",
            "-1e400",
            "\n",
            "[[surface]]\n",
            "[default]\n",
            "faces = [99]\n",
            "flux = 1\n",
            ",",
            "-",
            "0",
            "\u{e9}",
            "#",
        ];
        let csv_tokens = [
            ",",
            "\n",
            "*",
            "face:",
            "group:",
            "ambient",
            "nan",
            "-1",
            "1e999",
            "#",
            "\r",
            "adiabatic",
            "flux",
            "temperature",
            "\u{feff}",
            " ",
        ];
        let mut rng = radiosity::math::SplitMix64(0x4EA7);
        for (name, base, tokens) in [("h.toml", TOML, &toml_tokens), ("h.csv", CSV, &csv_tokens)] {
            let (mut parsed, mut resolved, mut errs) = (0, 0, 0);
            for _ in 0..3000 {
                let bytes = mutate(&mut rng, base.as_bytes(), tokens);
                let text = String::from_utf8_lossy(&bytes);
                let lines = text.split('\n').count() as u32;
                let result = std::panic::catch_unwind(|| {
                    let spec = if name.ends_with(".toml") {
                        parse_heat_toml(&text, name)
                    } else {
                        parse_heat_csv(&text, name)
                    };
                    let conditions = spec.as_ref().ok().map(|s| resolve(s, &GROUPS));
                    (spec, conditions)
                });
                let Ok((spec, conditions)) = result else {
                    panic!("panicked on {name} {text:?}");
                };
                let errors = match (spec, conditions) {
                    (Ok(spec), Some(Ok(c))) => {
                        parsed += 1;
                        resolved += 1;
                        assert_eq!(c.len(), GROUPS.len());
                        assert!(
                            spec.rows
                                .iter()
                                .all(|r| r.condition.emissivity > 0.0
                                    && r.condition.emissivity <= 1.0)
                        );
                        vec![]
                    }
                    (Ok(_), Some(Err(e))) => {
                        parsed += 1;
                        vec![e]
                    }
                    (Err(e), _) => vec![e],
                    (Ok(_), None) => unreachable!(),
                };
                for e in errors {
                    errs += 1;
                    let loc = e.location.expect("every error has a location");
                    assert_eq!(loc.file, name);
                    assert!(loc.line <= lines, "{loc}: {} in {text:?}", e.message);
                }
            }
            eprintln!(
                "{name}: of 3000 mutations {parsed} parsed, {resolved} resolved, {errs} refused"
            );
            assert!(parsed > 100 && resolved > 30 && errs > 100, "{name}");
        }
    }
}
