//! Emitters outside shapes (dropped with a warning) and sensors: perspective cameras with
//! their field of view converted to the horizontal one of the film.

use super::loader::{Def, Loader};
use super::properties::{is_nested, num};
use super::transform::Mat4;
use super::xml::Elem;
use super::DEFAULT_FILM;
use crate::messages::quote;
use radiosity::scene::CameraDesc;
use radiosity::{Result, Vec3};

impl Loader<'_> {
    pub(super) fn top_emitter(&mut self, e: &Elem) -> Result<()> {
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

    pub(super) fn film(&mut self, e: &Elem) -> Result<(u32, u32)> {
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

    pub(super) fn sensor(&mut self, e: &Elem) -> Result<()> {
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
            film_px: Some([width, height]),
        });
        Ok(())
    }
}
