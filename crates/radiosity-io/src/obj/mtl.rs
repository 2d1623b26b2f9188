//! MTL material libraries: `newmtl`, `Kd`, `Ke`, `two_sided`, and what `illum`, `Ks` and
//! `Ni` make of a material (a mirror or glass for the ray tracer).

use super::lines::{loc, rest_of_line, LineReader};
use super::DEFAULT_REFLECTANCE;
use crate::messages::{parse_error, show, warning};
use radiosity::scene::{MaterialDesc, Specular, Warning};
use radiosity::{Result, Rgb, SourceLoc};
use std::str::SplitWhitespace;

/// Parse an MTL file, appending its materials to `materials` and its warnings to `warnings`.
///
/// `file` is the name used in messages and stored in each material's `source`. A material
/// name already present in `materials` gives a warning; both are kept, and a caller that
/// maps names to materials should let the later one win. Materials without `Kd` get
/// reflectance 0.5 grey, with a warning.
///
/// # Errors
///
/// [`ErrorKind::Parse`] at `file:line` for a key before any `newmtl`, a `newmtl` without a
/// name, values that are not finite numbers, wrong value counts, or bytes that are not UTF-8.
/// On error, `materials` and `warnings` may already hold what was read before the bad line.
pub fn parse_mtl(
    bytes: &[u8],
    file: &str,
    materials: &mut Vec<MaterialDesc>,
    warnings: &mut Vec<Warning>,
) -> Result<()> {
    let mut reader = LineReader::new(bytes, file);
    let mut text = String::new();
    let mut current: Option<MtlMaterial> = None;
    while let Some(line) = reader.next_line(&mut text)? {
        let mut tokens = text.split_whitespace();
        let Some(key) = tokens.next() else {
            continue;
        };
        let at = || loc(file, line);
        let lower = key.to_ascii_lowercase();
        if lower == "newmtl" {
            if let Some(done) = current.take() {
                done.finish(materials, warnings);
            }
            let name = rest_of_line(&text, key);
            if name.is_empty() {
                return Err(parse_error(at(), "expected a material name after 'newmtl'"));
            }
            if let Some(earlier) = materials.iter().rev().find(|m| m.name == name) {
                warnings.push(warning(
                    at(),
                    format!(
                        "material {} is defined again (first at {}); the later definition is \
                         used by 'usemtl' lines that follow it",
                        show(name),
                        earlier.source
                    ),
                ));
            }
            current = Some(MtlMaterial {
                desc: MaterialDesc {
                    name: name.to_owned(),
                    reflectance: Rgb::splat(DEFAULT_REFLECTANCE),
                    emission: Rgb::ZERO,
                    two_sided: false,
                    source: at(),
                    specular: Default::default(),
                },
                has_kd: false,
                ks: None,
                ni: None,
                illum: None,
            });
            continue;
        }
        let Some(m) = current.as_mut() else {
            return Err(parse_error(
                at(),
                format!(
                    "{} before any 'newmtl': expected 'newmtl name' first",
                    show(key)
                ),
            ));
        };
        match lower.as_str() {
            "kd" => {
                m.desc.reflectance = colour(tokens, key, at)?;
                m.has_kd = true;
            }
            "ke" => m.desc.emission = colour(tokens, key, at)?,
            "ka" => {
                if !colour(tokens, key, at)?.is_zero() {
                    warnings.push(warning(
                        at(),
                        format!(
                            "material {}: Ka (ambient colour) is not emission and is ignored; \
                             give emitted radiance in W/(m² sr) with 'Ke r g b'",
                            show(&m.desc.name)
                        ),
                    ));
                }
            }
            "ks" => {
                let ks = colour(tokens, key, at)?;
                if !ks.is_zero() && m.ks.is_none() {
                    m.ks = Some((ks, at()));
                }
            }
            "ni" => m.ni = Some(number(tokens, key, at)?),
            "illum" => m.illum = Some(number(tokens, key, at)? as i64),
            "two_sided" | "twosided" => m.desc.two_sided = flag(rest_of_line(&text, key), key, at)?,
            "ns" | "d" | "tr" | "tf" | "sharpness" | "bump" | "disp" | "decal" | "refl" => {}
            k if k.starts_with("map_") => {}
            _ => warnings.push(warning(
                at(),
                format!("unknown material key {} ignored", show(key)),
            )),
        }
    }
    if let Some(done) = current.take() {
        done.finish(materials, warnings);
    }
    Ok(())
}

/// A material being read from an MTL file.
struct MtlMaterial {
    desc: MaterialDesc,
    has_kd: bool,
    /// The first non-zero Ks and where it was.
    ks: Option<(Rgb, SourceLoc)>,
    /// Ni, the index of refraction.
    ni: Option<f64>,
    /// The illumination model.
    illum: Option<i64>,
}

impl MtlMaterial {
    fn finish(mut self, materials: &mut Vec<MaterialDesc>, warnings: &mut Vec<Warning>) {
        let name = show(&self.desc.name);
        match self.illum {
            // Reflection with ray tracing on (3), with Fresnel (5): a mirror of Ks.
            Some(3) | Some(5) => {
                let ks = self
                    .ks
                    .as_ref()
                    .map_or(Rgb::ONE, |k| k.0)
                    .map(|c| c.clamp(0.0, 1.0));
                let room = 1.0 - self.desc.reflectance.max_channel();
                let scale = if ks.max_channel() > room {
                    warnings.push(warning(
                        self.desc.source.clone(),
                        format!(
                            "material {name}: Kd + Ks exceeds 1; Ks is scaled down to {:.4} of its value so that the surface does not create energy",
                            room / ks.max_channel()
                        ),
                    ));
                    room / ks.max_channel()
                } else {
                    1.0
                };
                self.desc.specular = Specular::Mirror {
                    reflectance: ks * scale,
                };
            }
            // Glass (4, 6, 7, 9): a smooth dielectric of index Ni.
            Some(4) | Some(6) | Some(7) | Some(9) => {
                let ior = self.ni.filter(|&n| n > 0.0 && n.is_finite()).unwrap_or(1.5);
                warnings.push(warning(
                    self.desc.source.clone(),
                    format!(
                        "material {name}: illum {} is traced as glass of index {ior} by the ray tracer; the radiosity solve sees it as an opaque black surface",
                        self.illum.unwrap_or_default()
                    ),
                ));
                self.desc.reflectance = Rgb::ZERO;
                self.desc.specular = Specular::Dielectric { ior };
            }
            _ => {
                if let Some((_, at)) = &self.ks {
                    warnings.push(warning(
                        at.clone(),
                        format!(
                            "material {name}: specular reflection (Ks) is ignored; the material is treated as diffuse (illum 3 makes it a mirror, 4 or 7 glass)"
                        ),
                    ));
                }
            }
        }
        if !self.has_kd {
            warnings.push(warning(
                self.desc.source.clone(),
                format!(
                    "material {} has no Kd; using reflectance {DEFAULT_REFLECTANCE} grey",
                    show(&self.desc.name)
                ),
            ));
        }
        materials.push(self.desc);
    }
}

/// One finite number after a key (`Ni 1.5`, `illum 3`); extra tokens are an error.
fn number(mut tokens: SplitWhitespace<'_>, key: &str, at: impl Fn() -> SourceLoc) -> Result<f64> {
    let value = match tokens.next().map(|t| (t, t.parse::<f64>())) {
        Some((_, Ok(v))) if v.is_finite() => v,
        Some((t, _)) => {
            return Err(parse_error(
                at(),
                format!("expected a number after {}, found {}", show(key), show(t)),
            ))
        }
        None => {
            return Err(parse_error(
                at(),
                format!("expected a number after {}", show(key)),
            ))
        }
    };
    if let Some(t) = tokens.next() {
        return Err(parse_error(
            at(),
            format!(
                "expected one number after {}, found also {}",
                show(key),
                show(t)
            ),
        ));
    }
    Ok(value)
}

/// `Kd`-style colour: one number (grey) or three, all finite.
fn colour(tokens: SplitWhitespace<'_>, key: &str, at: impl Fn() -> SourceLoc) -> Result<Rgb> {
    let mut values = [0.0; 3];
    let mut count = 0usize;
    for token in tokens {
        let Ok(value) = token.parse::<f64>() else {
            return Err(parse_error(
                at(),
                format!(
                    "expected 1 or 3 numbers after {}, found {}",
                    show(key),
                    show(token)
                ),
            ));
        };
        if !value.is_finite() {
            return Err(parse_error(
                at(),
                format!("{} value {} is not a finite number", show(key), show(token)),
            ));
        }
        if let Some(slot) = values.get_mut(count) {
            *slot = value;
        }
        count += 1;
    }
    match count {
        1 => Ok(Rgb::splat(values[0])),
        3 => Ok(Rgb::new(values[0], values[1], values[2])),
        _ => Err(parse_error(
            at(),
            format!("expected 1 or 3 numbers after {}, found {count}", show(key)),
        )),
    }
}

/// `two_sided`-style flag: `1`/`0` (also `true`/`false`, `on`/`off`); `rest` is the text
/// after the key.
fn flag(rest: &str, key: &str, at: impl Fn() -> SourceLoc) -> Result<bool> {
    match rest.to_ascii_lowercase().as_str() {
        "1" | "true" | "on" => Ok(true),
        "0" | "false" | "off" => Ok(false),
        _ => Err(parse_error(
            at(),
            if rest.is_empty() {
                format!("expected 1 or 0 after {}, found nothing", show(key))
            } else {
                format!("expected 1 or 0 after {}, found {}", show(key), show(rest))
            },
        )),
    }
}
