//! Bsdfs reduced to what radiosity keeps (a diffuse reflectance, two-sidedness, a mirror
//! or glass for the ray tracer), with a warning naming what replaced the rest; textures
//! replaced by their average; the materials shapes get.

use super::loader::{Bsdf, Def, Loader, Texture};
use super::properties::{is_bsdf, num, rgb_text, Props};
use super::xml::Elem;
use super::GREY;
use crate::messages::quote;
use radiosity::scene::{MaterialDesc, Specular};
use radiosity::{Error, ErrorKind, Result, Rgb};

impl Loader<'_> {
    pub(super) fn default_bsdf(&mut self, e: &Elem) -> usize {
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
    pub(super) fn material(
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

    pub(super) fn bsdf(&mut self, e: &Elem) -> Result<usize> {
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

    pub(super) fn nested_bsdfs(&mut self, props: &mut Props<'_>) -> Result<Vec<Bsdf>> {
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

    pub(super) fn bsdf_kind(
        &mut self,
        e: &Elem,
        ty: &str,
        name: &str,
    ) -> Result<(Rgb, bool, Specular)> {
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
    pub(super) fn ior(&mut self, props: &mut Props<'_>, name: &str, default: f64) -> Result<f64> {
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

    pub(super) fn texture(&mut self, e: &Elem) -> Result<Texture> {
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
}
