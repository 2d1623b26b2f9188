//! Image output: 8-bit sRGB PNG (tone mapped) and linear float32 OpenEXR (radiance).
//!
//! Both encoders take a [`radiosity::render::Image`] of linear radiance in W/(m² sr),
//! row 0 at the top. [`encode`] produces a whole file in memory, so that a caller can
//! write it only once everything has succeeded (no partial files on error).

use radiosity::render::Image;
use radiosity::{Error, ErrorKind, Result, Rgb};
use std::io::{Cursor, Seek, Write};
use std::path::Path;

/// The output image formats.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ImageFormat {
    /// 8-bit sRGB RGB PNG, tone mapped by [`radiosity::render::tonemap::to_srgb8`].
    Png,
    /// Linear RGB float32 OpenEXR of the radiance, W/(m² sr).
    Exr,
}

impl ImageFormat {
    /// The format for a file name, by its extension (case-insensitive `.png` or `.exr`).
    ///
    /// Errors ([`ErrorKind::InvalidConfig`]): no extension, or any other extension; the
    /// message names it and the supported ones.
    pub fn from_path(path: &Path) -> Result<ImageFormat> {
        let Some(ext) = path.extension() else {
            return Err(Error::new(
                ErrorKind::InvalidConfig,
                format!(
                    "image file {} has no extension; supported image formats are .png and .exr",
                    path.display()
                ),
            ));
        };
        let ext = ext.to_string_lossy();
        if ext.eq_ignore_ascii_case("png") {
            Ok(ImageFormat::Png)
        } else if ext.eq_ignore_ascii_case("exr") {
            Ok(ImageFormat::Exr)
        } else {
            Err(Error::new(
                ErrorKind::InvalidConfig,
                format!(
                    "unsupported image extension .{ext} (of {}); supported image formats are \
                     .png and .exr",
                    path.display()
                ),
            ))
        }
    }

    /// The usual file extension, without the dot (`"png"`, `"exr"`).
    pub fn extension(self) -> &'static str {
        match self {
            ImageFormat::Png => "png",
            ImageFormat::Exr => "exr",
        }
    }
}

/// Encode `image` as a complete file in memory. `exposure_ev` applies to PNG only (the
/// EXR holds the radiance unscaled) but must be finite for both.
///
/// Errors: as [`write_png`] and [`write_exr`].
pub fn encode(image: &Image, format: ImageFormat, exposure_ev: f64) -> Result<Vec<u8>> {
    check_exposure(exposure_ev)?;
    let mut out = Cursor::new(Vec::new());
    match format {
        ImageFormat::Png => write_png(image, exposure_ev, &mut out)?,
        ImageFormat::Exr => write_exr(image, &mut out)?,
    }
    Ok(out.into_inner())
}

/// Write an 8-bit sRGB RGB PNG: radiance × 2^`exposure_ev`, clamped to [0, 1], sRGB
/// encoded (at 0 EV a radiance of 1 W/(m² sr) is white).
///
/// Errors: a non-finite exposure or an image with no pixels or with more than 2³² − 1
/// pixels a side ([`ErrorKind::InvalidConfig`]); a pixel count that is not
/// `width × height` ([`ErrorKind::Mismatch`]); encoding or writing failures
/// ([`ErrorKind::Io`]).
pub fn write_png(image: &Image, exposure_ev: f64, out: &mut impl Write) -> Result<()> {
    check_exposure(exposure_ev)?;
    let (w, h) = check_image(image)?;
    let bytes = radiosity::render::tonemap::to_srgb8(image, exposure_ev);
    use image::ImageEncoder;
    image::codecs::png::PngEncoder::new(out)
        .write_image(&bytes, w, h, image::ExtendedColorType::Rgb8)
        .map_err(|e| io_error("PNG", e))
}

/// Write a linear RGB float32 OpenEXR of the radiance, W/(m² sr) (values are rounded to
/// the nearest `f32`).
///
/// Errors: an image with no pixels or with more than 2³² − 1 pixels a side
/// ([`ErrorKind::InvalidConfig`]); a pixel count that is not `width × height`
/// ([`ErrorKind::Mismatch`]); encoding or writing failures ([`ErrorKind::Io`]).
pub fn write_exr(image: &Image, out: &mut (impl Write + Seek)) -> Result<()> {
    let (w, h) = check_image(image)?;
    let mut floats = Vec::with_capacity(image.pixels.len() * 3);
    for p in &image.pixels {
        floats.extend(p.0.iter().map(|&c| c as f32));
    }
    let bytes: Vec<u8> = floats.iter().flat_map(|f| f.to_ne_bytes()).collect();
    use image::ImageEncoder;
    image::codecs::openexr::OpenExrEncoder::new(out)
        .write_image(&bytes, w, h, image::ExtendedColorType::Rgb32F)
        .map_err(|e| io_error("OpenEXR", e))
}

/// Decode an OpenEXR file (RGB or RGBA; alpha is ignored) into linear [`Rgb`] pixels,
/// row 0 at the top.
///
/// Errors ([`ErrorKind::Io`]): the bytes are not a readable OpenEXR image.
pub fn read_exr(bytes: &[u8]) -> Result<Image> {
    let img = image::load_from_memory_with_format(bytes, image::ImageFormat::OpenExr)
        .map_err(|e| Error::new(ErrorKind::Io, format!("cannot read OpenEXR image: {e}")))?
        .into_rgb32f();
    let (width, height) = (img.width() as usize, img.height() as usize);
    let pixels = img
        .pixels()
        .map(|p| Rgb::new(p.0[0] as f64, p.0[1] as f64, p.0[2] as f64))
        .collect();
    Ok(Image {
        width,
        height,
        pixels,
    })
}

fn check_exposure(exposure_ev: f64) -> Result<()> {
    if exposure_ev.is_finite() {
        Ok(())
    } else {
        Err(Error::new(
            ErrorKind::InvalidConfig,
            format!("exposure must be a finite number of stops (EV), got {exposure_ev}"),
        ))
    }
}

/// Width and height as `u32`, after checking the image is non-empty and consistent.
fn check_image(image: &Image) -> Result<(u32, u32)> {
    if image.width == 0 || image.height == 0 {
        return Err(Error::new(
            ErrorKind::InvalidConfig,
            format!(
                "cannot write an image of {}×{} pixels",
                image.width, image.height
            ),
        ));
    }
    let (Ok(w), Ok(h)) = (u32::try_from(image.width), u32::try_from(image.height)) else {
        return Err(Error::new(
            ErrorKind::InvalidConfig,
            format!(
                "image of {}×{} pixels is too large to write",
                image.width, image.height
            ),
        ));
    };
    if image.width.checked_mul(image.height) != Some(image.pixels.len()) {
        return Err(Error::new(
            ErrorKind::Mismatch,
            format!(
                "image of {}×{} pixels holds {} pixels",
                image.width,
                image.height,
                image.pixels.len()
            ),
        ));
    }
    Ok((w, h))
}

fn io_error(format: &str, e: image::ImageError) -> Error {
    Error::new(ErrorKind::Io, format!("cannot write {format} image: {e}"))
}

#[cfg(test)]
mod tests {
    use super::*;
    use radiosity::render::tonemap::srgb_encode;

    fn gradient(width: usize, height: usize) -> Image {
        let mut pixels = Vec::new();
        for y in 0..height {
            for x in 0..width {
                pixels.push(Rgb::new(
                    x as f64 / width as f64 * 3.7,
                    y as f64 / height as f64 * 0.01,
                    1e3 * (x + y) as f64 + 0.123,
                ));
            }
        }
        Image {
            width,
            height,
            pixels,
        }
    }

    fn srgb8(v: f64) -> u8 {
        (srgb_encode(v) * 255.0 + 0.5).floor() as u8
    }

    #[test]
    fn exr_round_trips_within_f32_precision() {
        let img = gradient(7, 5);
        let bytes = encode(&img, ImageFormat::Exr, 0.0).unwrap();
        assert!(bytes.starts_with(&[0x76, 0x2f, 0x31, 0x01]), "EXR magic");
        let back = read_exr(&bytes).unwrap();
        assert_eq!((back.width, back.height), (7, 5));
        for (a, b) in img.pixels.iter().zip(&back.pixels) {
            for c in 0..3 {
                let tol = a.0[c].abs() * 1e-7 + 1e-30;
                assert!((a.0[c] - b.0[c]).abs() <= tol, "{a:?} vs {b:?}");
            }
        }
        // Row 0 stays at the top.
        assert_eq!(back.get(6, 0).0[0], (6.0 / 7.0 * 3.7f64) as f32 as f64);
        assert_eq!(back.get(0, 4).0[1], (4.0 / 5.0 * 0.01f64) as f32 as f64);
    }

    #[test]
    fn write_exr_to_a_seekable_writer() {
        let img = gradient(3, 2);
        let mut cur = Cursor::new(Vec::new());
        write_exr(&img, &mut cur).unwrap();
        assert_eq!(
            cur.into_inner(),
            encode(&img, ImageFormat::Exr, 5.0).unwrap()
        );
    }

    #[test]
    fn png_holds_the_expected_srgb_bytes() {
        let values = [0.0, 0.18, 1.0, 2.0];
        let img = Image {
            width: 4,
            height: 2,
            pixels: values
                .iter()
                .map(|&v| Rgb::new(v, v * 0.5, v * 0.25))
                .chain(values.iter().map(|&v| Rgb::splat(v * 0.5)))
                .collect(),
        };
        let bytes = encode(&img, ImageFormat::Png, 0.0).unwrap();
        let dec = image::load_from_memory(&bytes).unwrap();
        assert_eq!(dec.color(), image::ColorType::Rgb8);
        let dec = dec.into_rgb8();
        assert_eq!(dec.dimensions(), (4, 2));
        assert_eq!(dec.get_pixel(0, 0).0, [0, 0, 0]);
        assert_eq!(dec.get_pixel(1, 0).0[0], 118); // 18% grey
        assert_eq!(dec.get_pixel(2, 0).0[0], 255);
        assert_eq!(dec.get_pixel(3, 0).0, [255, 255, srgb8(0.5)]); // clamped
        for (x, &v) in values.iter().enumerate() {
            let p = dec.get_pixel(x as u32, 0).0;
            assert_eq!(p, [srgb8(v), srgb8(v * 0.5), srgb8(v * 0.25)]);
            assert_eq!(dec.get_pixel(x as u32, 1).0, [srgb8(v * 0.5); 3]);
        }
        // +1 EV doubles the linear value before encoding: v/2 at +1 EV encodes as v.
        let bright = encode(&img, ImageFormat::Png, 1.0).unwrap();
        let bright = image::load_from_memory(&bright).unwrap().into_rgb8();
        for (x, &v) in values.iter().enumerate() {
            assert_eq!(bright.get_pixel(x as u32, 1).0, [srgb8(v); 3]);
            assert_eq!(bright.get_pixel(x as u32, 0).0[1], srgb8(v));
        }
        // write_png writes the same bytes as encode.
        let mut direct = Vec::new();
        write_png(&img, 0.0, &mut direct).unwrap();
        assert_eq!(direct, bytes);
    }

    #[test]
    fn format_from_extension() {
        for (name, f) in [
            ("a.png", ImageFormat::Png),
            ("dir.x/B.PNG", ImageFormat::Png),
            ("c.exr", ImageFormat::Exr),
            ("d.ExR", ImageFormat::Exr),
        ] {
            assert_eq!(ImageFormat::from_path(Path::new(name)).unwrap(), f);
            assert_eq!(
                f.extension(),
                name.rsplit('.').next().unwrap().to_lowercase()
            );
        }
        let e = ImageFormat::from_path(Path::new("out.jpg")).unwrap_err();
        assert_eq!(e.kind, ErrorKind::InvalidConfig);
        assert!(e.message.contains(".jpg"), "{}", e.message);
        assert!(e.message.contains(".png") && e.message.contains(".exr"));
        let e = ImageFormat::from_path(Path::new("out")).unwrap_err();
        assert_eq!(e.kind, ErrorKind::InvalidConfig);
        assert!(e.message.contains("no extension"), "{}", e.message);
    }

    #[test]
    fn bad_exposure_and_bad_images_are_errors() {
        let img = gradient(2, 2);
        for ev in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            for f in [ImageFormat::Png, ImageFormat::Exr] {
                let e = encode(&img, f, ev).unwrap_err();
                assert_eq!(e.kind, ErrorKind::InvalidConfig);
            }
            let e = write_png(&img, ev, &mut Vec::new()).unwrap_err();
            assert_eq!(e.kind, ErrorKind::InvalidConfig);
            assert!(e.message.contains("exposure"));
        }
        let empty = Image {
            width: 0,
            height: 3,
            pixels: vec![],
        };
        let e = encode(&empty, ImageFormat::Png, 0.0).unwrap_err();
        assert_eq!(e.kind, ErrorKind::InvalidConfig);
        let short = Image {
            width: 2,
            height: 2,
            pixels: vec![Rgb::ZERO; 3],
        };
        let e = encode(&short, ImageFormat::Exr, 0.0).unwrap_err();
        assert_eq!(e.kind, ErrorKind::Mismatch);
        let e = encode(&short, ImageFormat::Png, 0.0).unwrap_err();
        assert_eq!(e.kind, ErrorKind::Mismatch);
    }

    #[test]
    fn read_exr_rejects_other_bytes() {
        let png = encode(&gradient(2, 2), ImageFormat::Png, 0.0).unwrap();
        for bad in [&b""[..], b"not an image", &png] {
            assert_eq!(read_exr(bad).unwrap_err().kind, ErrorKind::Io);
        }
    }
}
