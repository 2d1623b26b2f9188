//! Materials: reflectance from the base colour (times its texture's average), emission,
//! two-sidedness, and the default material.

use super::buffers::UriSource;
use super::loader::{loc, non_empty, parse_error, Loader, Once};
use super::nodes::vec3_f32;
use super::{DEFAULT_MATERIAL_NAME, DEFAULT_REFLECTANCE};
use crate::messages::show;
use radiosity::scene::MaterialDesc;
use radiosity::{Result, Rgb};

impl<'a> Loader<'a, '_> {
    pub(super) fn material(&mut self, index: Option<usize>, what: &str) -> Result<u32> {
        let Some(index) = index else {
            if let Some(m) = self.default_material {
                return Ok(m);
            }
            self.warn_once(
                Once::DefaultMaterial,
                format!(
                    "primitives without a material use the default material \
                     ({DEFAULT_REFLECTANCE} grey)"
                ),
            );
            let m = self.push_material(MaterialDesc {
                name: DEFAULT_MATERIAL_NAME.to_owned(),
                reflectance: Rgb::splat(DEFAULT_REFLECTANCE),
                emission: Rgb::ZERO,
                two_sided: false,
                source: loc(self.file),
                specular: Default::default(),
            })?;
            self.default_material = Some(m);
            return Ok(m);
        };
        if let Some(&m) = self.materials.get(&index) {
            return Ok(m);
        }
        let root = self.root;
        let Some(material) = root.materials.get(index) else {
            return Err(self.error(format!(
                "{what} refers to material {index}, which does not exist (the file has {} \
                 materials)",
                root.materials.len()
            )));
        };
        let name =
            non_empty(&material.name).map_or_else(|| format!("material{index}"), str::to_owned);
        let label = show(&name);
        let pbr = &material.pbr_metallic_roughness;
        let [r, g, b, _alpha] = pbr.base_color_factor.0.map(f64::from);
        let mut reflectance = Rgb::new(r, g, b);
        let emissive = vec3_f32(material.emissive_factor.0);
        let strength = material
            .extensions
            .as_ref()
            .and_then(|e| e.emissive_strength.as_ref())
            .map_or(1.0, |s| f64::from(s.emissive_strength.0));
        let mut emission = Rgb::new(emissive.x, emissive.y, emissive.z) * strength;
        let check = |value: Rgb, field: &str| {
            if value.is_finite() && value.min_channel() >= 0.0 {
                Ok(())
            } else {
                Err(parse_error(
                    self.file,
                    format!(
                        "material {label}: {field} ({}, {}, {}) must be finite and not \
                         negative",
                        value.0[0], value.0[1], value.0[2]
                    ),
                ))
            }
        };
        check(reflectance, "baseColorFactor")?;
        check(emission, "emissiveFactor × emissiveStrength")?;
        if let Some(info) = &pbr.base_color_texture {
            if let Some(average) =
                self.texture_average(info.index.value(), &label, "baseColorTexture")?
            {
                reflectance = reflectance.mul_rgb(average);
            }
        }
        if let Some(info) = &material.emissive_texture {
            if !emission.is_zero() {
                if let Some(average) =
                    self.texture_average(info.index.value(), &label, "emissiveTexture")?
                {
                    emission = emission.mul_rgb(average);
                    self.warn_once(
                        Once::EmissiveTexture,
                        "emissive textures are averaged: each material emits uniformly",
                    );
                }
            }
        }
        if !emission.is_zero() {
            self.warn_once(
                Once::Emission,
                format!(
                    "glTF emission has no physical unit: emissiveFactor × \
                     KHR_materials_emissive_strength is read directly as emitted radiance in \
                     W/(m² sr) per channel (material {label} emits ({}, {}, {}) W/(m² sr)); \
                     scale the emissive strength to set real light levels",
                    emission.0[0], emission.0[1], emission.0[2]
                ),
            );
        }
        if pbr.metallic_factor.0 > 0.0 {
            self.warn_once(
                Once::Metallic,
                format!(
                    "material {label} is metallic (metallicFactor {}); metallic and \
                     roughness are ignored and materials are treated as diffuse with their \
                     base colour",
                    pbr.metallic_factor.0
                ),
            );
        }
        let m = self.push_material(MaterialDesc {
            name,
            reflectance,
            emission,
            two_sided: material.double_sided,
            source: loc(self.file),
            specular: Default::default(),
        })?;
        self.materials.insert(index, m);
        Ok(m)
    }

    pub(super) fn push_material(&mut self, m: MaterialDesc) -> Result<u32> {
        let index = u32::try_from(self.desc.materials.len())
            .map_err(|_| self.error("too many materials"))?;
        self.desc.materials.push(m);
        Ok(index)
    }

    /// The average linear colour of a texture's image, or `None` (with a warning) when it
    /// cannot be read or decoded.
    pub(super) fn texture_average(
        &mut self,
        texture_index: usize,
        material: &str,
        slot: &str,
    ) -> Result<Option<Rgb>> {
        let root = self.root;
        let Some(texture) = root.textures.get(texture_index) else {
            return Err(self.error(format!(
                "material {material}: {slot} refers to texture {texture_index}, which does \
                 not exist (the file has {} textures)",
                root.textures.len()
            )));
        };
        let image_index = texture.source.value();
        if let Some(&cached) = self.textures.get(&image_index) {
            return Ok(cached);
        }
        let Some(image) = root.images.get(image_index) else {
            return Err(self.error(format!(
                "texture {texture_index} refers to image {image_index}, which does not exist \
                 (the file has {} images)",
                root.images.len()
            )));
        };
        let label = match non_empty(&image.name).or(image
            .uri
            .as_deref()
            .filter(|u| !u.get(..5).is_some_and(|s| s.eq_ignore_ascii_case("data:"))))
        {
            Some(name) => format!("image {image_index} {}", show(name)),
            None => format!("image {image_index}"),
        };
        let bytes: Result<Vec<u8>, String> = match (&image.uri, image.buffer_view) {
            (Some(uri), _) => match self.resolve_uri(uri, &label)? {
                UriSource::Data(data) => Ok(data),
                UriSource::File(path) => (self.read)(&path),
            },
            (None, Some(view)) => Ok(self.view(view.value(), &label)?.0.to_vec()),
            (None, None) => Err("it has neither a uri nor a bufferView".to_owned()),
        };
        let average = match bytes {
            Err(reason) => Err(format!("cannot be read: {reason}")),
            Ok(bytes) => {
                if let Some(format) = crate::texture::format_of(&bytes) {
                    crate::texture::average_linear(&bytes, false).map_err(|e| {
                        format!("is not a readable {}: {e}", crate::texture::name_of(format))
                    })
                } else {
                    let mime = image.mime_type.as_ref().map(|m| m.0.as_str());
                    Err(format!(
                        "is not a PNG, JPEG or EXR{}",
                        mime.map_or(String::new(), |m| format!(" (its type is {})", show(m)))
                    ))
                }
            }
        };
        let result = match average {
            Ok(rgb) => Some(rgb),
            Err(reason) => {
                self.warn(format!(
                    "material {material}: {slot} {label} {reason}; the material uses its \
                     factor alone"
                ));
                None
            }
        };
        self.textures.insert(image_index, result);
        Ok(result)
    }
}
