//! Textures as radiosity uses them: one reflectance per surface, so a texture becomes the
//! mean linear colour of its texels. Shared by the glTF and Mitsuba readers.

use radiosity::Rgb;

/// Largest allocation a texture decode may make, bytes.
pub const MAX_TEXTURE_ALLOC: u64 = 256 << 20;

/// sRGB transfer function, decoding: an encoded value in [0, 1] → linear.
pub fn srgb_to_linear(c: f64) -> f64 {
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

/// The image formats a texture may be in, by its first bytes.
pub fn format_of(bytes: &[u8]) -> Option<::image::ImageFormat> {
    if bytes.starts_with(b"\x89PNG\r\n\x1a\n") {
        Some(::image::ImageFormat::Png)
    } else if bytes.starts_with(b"\xFF\xD8\xFF") {
        Some(::image::ImageFormat::Jpeg)
    } else if bytes.starts_with(&[0x76, 0x2f, 0x31, 0x01]) {
        Some(::image::ImageFormat::OpenExr)
    } else {
        None
    }
}

/// The name of a texture format for messages.
pub fn name_of(format: ::image::ImageFormat) -> &'static str {
    match format {
        ::image::ImageFormat::Png => "PNG",
        ::image::ImageFormat::Jpeg => "JPEG",
        ::image::ImageFormat::OpenExr => "EXR",
        _ => "image",
    }
}

/// The mean linear RGB of a PNG, JPEG or EXR image (alpha ignored). 8- and 16-bit texels
/// are sRGB-encoded unless `raw` (Mitsuba's `raw`: the values are linear already); float
/// texels (EXR) are linear. Decoding may allocate at most [`MAX_TEXTURE_ALLOC`].
pub fn average_linear(bytes: &[u8], raw: bool) -> Result<Rgb, String> {
    use ::image::DynamicImage;
    let format = format_of(bytes).ok_or("it is not a PNG, JPEG or EXR image")?;
    let mut reader = ::image::ImageReader::with_format(std::io::Cursor::new(bytes), format);
    let mut limits = ::image::Limits::default();
    limits.max_alloc = Some(MAX_TEXTURE_ALLOC);
    reader.limits(limits);
    let image = reader.decode().map_err(|e| e.to_string())?;
    let texels = u64::from(image.width()) * u64::from(image.height());
    if texels == 0 {
        return Err("it has no texels".to_owned());
    }
    let mut sum = [0.0f64; 3];
    match image {
        DynamicImage::ImageLuma8(_)
        | DynamicImage::ImageLumaA8(_)
        | DynamicImage::ImageRgb8(_)
        | DynamicImage::ImageRgba8(_) => {
            let table: Vec<f64> = (0..=255u8)
                .map(|v| {
                    let v = f64::from(v) / 255.0;
                    if raw {
                        v
                    } else {
                        srgb_to_linear(v)
                    }
                })
                .collect();
            for texel in image.to_rgb8().pixels() {
                for (s, &v) in sum.iter_mut().zip(texel.0.iter()) {
                    *s += table[usize::from(v)];
                }
            }
        }
        DynamicImage::ImageRgb32F(_) | DynamicImage::ImageRgba32F(_) => {
            for texel in image.to_rgb32f().pixels() {
                for (s, &v) in sum.iter_mut().zip(texel.0.iter()) {
                    *s += f64::from(v);
                }
            }
        }
        _ => {
            for texel in image.to_rgb32f().pixels() {
                for (s, &v) in sum.iter_mut().zip(texel.0.iter()) {
                    let v = f64::from(v).clamp(0.0, 1.0);
                    *s += if raw { v } else { srgb_to_linear(v) };
                }
            }
        }
    }
    Ok(Rgb(sum) / texels as f64)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn encode(format: ::image::ImageFormat, rgb: [u8; 3]) -> Vec<u8> {
        let img = ::image::RgbImage::from_pixel(4, 4, ::image::Rgb(rgb));
        let mut out = std::io::Cursor::new(Vec::new());
        img.write_to(&mut out, format).unwrap();
        out.into_inner()
    }

    #[test]
    fn png_and_jpeg_average_to_the_same_linear_colour() {
        // sRGB 128 is 0.2158605 linear; a flat JPEG decodes to within a level or two.
        let g = srgb_to_linear(128.0 / 255.0);
        assert!((g - 0.2158605).abs() < 1e-6);
        let png = average_linear(&encode(::image::ImageFormat::Png, [128; 3]), false).unwrap();
        let jpeg = average_linear(&encode(::image::ImageFormat::Jpeg, [128; 3]), false).unwrap();
        for c in 0..3 {
            assert!((png.0[c] - g).abs() < 1e-9, "{png:?}");
            assert!((jpeg.0[c] - g).abs() < 0.01, "{jpeg:?}");
        }
        // Raw texels are taken as linear.
        let raw = average_linear(&encode(::image::ImageFormat::Png, [128; 3]), true).unwrap();
        assert!((raw.0[0] - 128.0 / 255.0).abs() < 1e-9);
        assert!(average_linear(b"GIF89a", false).is_err());
    }
}
