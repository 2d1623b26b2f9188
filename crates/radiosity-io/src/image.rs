//! Image output: 8-bit sRGB PNG (tone mapped), and the radiance unscaled as linear
//! float32 OpenEXR or Radiance HDR (RGBE).
//!
//! The encoders take a [`radiosity::render::Image`] of linear radiance in W/(m² sr),
//! row 0 at the top. [`encode`] produces a whole file in memory, so that a caller can
//! write it only once everything has succeeded (no partial files on error).

use radiosity::render::tonemap::ToneMap;
use radiosity::render::Image;
use radiosity::{Error, ErrorKind, Result, Rgb};
use std::io::{Cursor, Seek, Write};
use std::path::Path;

/// The output image formats.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ImageFormat {
    /// 8-bit sRGB RGB PNG, tone mapped by [`radiosity::render::tonemap::to_srgb8_with`].
    Png,
    /// Linear RGB float32 OpenEXR of the radiance, W/(m² sr).
    Exr,
    /// Radiance HDR (`.hdr`, RGBE) of the radiance, W/(m² sr): see [`write_hdr`].
    Hdr,
}

impl ImageFormat {
    /// The format for a file name, by its extension (case-insensitive `.png`, `.exr` or
    /// `.hdr`).
    ///
    /// Errors ([`ErrorKind::InvalidConfig`]): no extension, or any other extension; the
    /// message names it and the supported ones.
    pub fn from_path(path: &Path) -> Result<ImageFormat> {
        let Some(ext) = path.extension() else {
            return Err(Error::new(
                ErrorKind::InvalidConfig,
                format!(
                    "image file {} has no extension; supported image formats are .png, .exr and .hdr",
                    path.display()
                ),
            ));
        };
        let ext = ext.to_string_lossy();
        if ext.eq_ignore_ascii_case("png") {
            Ok(ImageFormat::Png)
        } else if ext.eq_ignore_ascii_case("exr") {
            Ok(ImageFormat::Exr)
        } else if ext.eq_ignore_ascii_case("hdr") {
            Ok(ImageFormat::Hdr)
        } else {
            Err(Error::new(
                ErrorKind::InvalidConfig,
                format!(
                    "unsupported image extension .{ext} (of {}); supported image formats are \
                     .png, .exr and .hdr",
                    path.display()
                ),
            ))
        }
    }

    /// The usual file extension, without the dot (`"png"`, `"exr"`, `"hdr"`).
    pub fn extension(self) -> &'static str {
        match self {
            ImageFormat::Png => "png",
            ImageFormat::Exr => "exr",
            ImageFormat::Hdr => "hdr",
        }
    }
}

/// Encode `image` as a complete file in memory. `exposure_ev` and `tone_map` apply to
/// PNG only (EXR and HDR hold the radiance unscaled), but the exposure must be finite for
/// every format.
///
/// Errors: as [`write_png`], [`write_exr`] and [`write_hdr`].
pub fn encode(
    image: &Image,
    format: ImageFormat,
    exposure_ev: f64,
    tone_map: ToneMap,
) -> Result<Vec<u8>> {
    check_exposure(exposure_ev)?;
    let mut out = Cursor::new(Vec::new());
    match format {
        ImageFormat::Png => write_png(image, exposure_ev, tone_map, &mut out)?,
        ImageFormat::Exr => write_exr(image, &mut out)?,
        ImageFormat::Hdr => write_hdr(image, &mut out)?,
    }
    Ok(out.into_inner())
}

/// Write an 8-bit sRGB RGB PNG: each channel of the radiance × 2^`exposure_ev` through
/// `tone_map` (into [0, 1]), then sRGB encoded. With [`ToneMap::Clamp`] at 0 EV a
/// radiance of 1 W/(m² sr) is white.
///
/// Errors: a non-finite exposure or an image with no pixels or with more than 2³² − 1
/// pixels a side ([`ErrorKind::InvalidConfig`]); a pixel count that is not
/// `width × height` ([`ErrorKind::Mismatch`]); encoding or writing failures
/// ([`ErrorKind::Io`]).
pub fn write_png(
    image: &Image,
    exposure_ev: f64,
    tone_map: ToneMap,
    out: &mut impl Write,
) -> Result<()> {
    check_exposure(exposure_ev)?;
    let (w, h) = check_image(image)?;
    let bytes = radiosity::render::tonemap::to_srgb8_with(image, exposure_ev, tone_map);
    write_rgb8_png(&bytes, w, h, out)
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

/// RGBE holds values below 2^127 W/(m² sr) (an exponent byte of at most 255 = 127 + 128).
const RGBE_MAX: f64 = 1.7014118346046923e38; // 2^127

/// The smallest largest-channel value RGBE stores as non-zero, 2^-128 (exponent byte 1).
const RGBE_MIN: f64 = 2.938735877055719e-39; // 2^-128

/// 2^k for an integer k in the normal range of f64, exactly.
fn exp2i(k: i32) -> f64 {
    f64::from_bits(((k + 1023) as u64) << 52)
}

/// One RGBE pixel (Ward, "Real pixels", Graphics Gems II, 1991): with the largest channel
/// v = m × 2^e, m in [0.5, 1), each channel c is stored as ⌊c × 2^(8 − e)⌋ and the
/// exponent as e + 128. Negative channels (which radiance never has) are stored as 0;
/// a pixel whose largest channel is below 2^-128 is stored as zero.
fn rgbe(c: Rgb) -> Option<[u8; 4]> {
    if !c.is_finite() {
        return None;
    }
    let ch = c.0.map(|x| x.max(0.0));
    let v = ch[0].max(ch[1]).max(ch[2]);
    if v < RGBE_MIN {
        return Some([0; 4]);
    }
    if v >= RGBE_MAX {
        return None;
    }
    // v is a normal f64 here: floor(log2 v) from its exponent bits, so e = that + 1.
    let e = ((v.to_bits() >> 52) & 0x7ff) as i32 - 1023 + 1;
    let scale = exp2i(8 - e);
    let byte = |x: f64| (x * scale).floor().min(255.0) as u8;
    Some([byte(ch[0]), byte(ch[1]), byte(ch[2]), (e + 128) as u8])
}

/// Write a Radiance HDR image (`.hdr`; G. Ward, "Real pixels", Graphics Gems II, 1991, and
/// the Radiance file format documentation): the header `#?RADIANCE`,
/// `FORMAT=32-bit_rle_rgbe`, a blank line and the resolution line `-Y height +X width`
/// (rows top to bottom, row 0 first), then uncompressed (flat) RGBE scanlines, 4 bytes
/// a pixel. The pixels are the linear radiance in W/(m² sr), unscaled (no `EXPOSURE`
/// line, which means 1). RGBE keeps about 8 bits per channel relative to the pixel's
/// largest channel: each channel is within 1/256 of that largest channel.
///
/// Flat scanlines are valid in every reader: a flat pixel can never look like the start of
/// a run-length encoded scanline (`2 2` then a byte below 128), because the largest
/// channel's byte is always at least 128.
///
/// Errors: an image with no pixels or with more than 2³² − 1 pixels a side
/// ([`ErrorKind::InvalidConfig`]); a pixel count that is not `width × height`
/// ([`ErrorKind::Mismatch`]); a pixel that is NaN, infinite or 2^127 ≈ 1.7e38 W/(m² sr)
/// or more ([`ErrorKind::InvalidConfig`], naming the pixel); writing failures
/// ([`ErrorKind::Io`]).
pub fn write_hdr(image: &Image, out: &mut impl Write) -> Result<()> {
    let (w, h) = check_image(image)?;
    let mut bytes = format!(
        "#?RADIANCE\n# linear RGB radiance in W/(m2 sr), unscaled\nSOFTWARE=radiosity {}\n\
         FORMAT=32-bit_rle_rgbe\n\n-Y {h} +X {w}\n",
        env!("CARGO_PKG_VERSION")
    )
    .into_bytes();
    bytes.reserve(image.pixels.len() * 4);
    for (i, &p) in image.pixels.iter().enumerate() {
        let Some(px) = rgbe(p) else {
            return Err(Error::new(
                ErrorKind::InvalidConfig,
                format!(
                    "pixel ({}, {}) has radiance {:?} W/(m² sr), which Radiance HDR cannot \
                     store (finite values below 1.7e38 only)",
                    i % image.width,
                    i / image.width,
                    p.0
                ),
            ));
        };
        bytes.extend_from_slice(&px);
    }
    out.write_all(&bytes)
        .map_err(|e| Error::new(ErrorKind::Io, format!("cannot write HDR image: {e}")))
}

/// Decode a Radiance HDR file (RGBE, `-Y H +X W` orientation; flat or run-length encoded
/// scanlines) into linear [`Rgb`] pixels, row 0 at the top. Each channel decodes to the
/// centre of its 1/256 step, `(byte + 0.5) × 2^(exponent − 136)` as Radiance itself does,
/// and a zero exponent to 0; values are divided by the header's `EXPOSURE` (if any).
///
/// Errors ([`ErrorKind::Io`]): not a Radiance file, another pixel format (such as XYZE),
/// another orientation, old-style run-length encoding, or truncated or corrupt data.
pub fn read_hdr(bytes: &[u8]) -> Result<Image> {
    let bad = |m: String| Error::new(ErrorKind::Io, format!("cannot read HDR image: {m}"));
    let mut pos = 0;
    let mut line = || -> Option<&[u8]> {
        let rest = &bytes[pos..];
        let n = rest.iter().position(|&b| b == b'\n')?;
        pos += n + 1;
        Some(&rest[..n])
    };
    let first = line().ok_or_else(|| bad("no header".into()))?;
    if !first.starts_with(b"#?") {
        return Err(bad(
            "it does not start with '#?' (not a Radiance file)".into()
        ));
    }
    let mut exposure = 1.0;
    loop {
        let l = line().ok_or_else(|| bad("the header has no end (blank line)".into()))?;
        if l.is_empty() {
            break;
        }
        let l = String::from_utf8_lossy(l);
        if let Some(f) = l.strip_prefix("FORMAT=") {
            if f.trim() != "32-bit_rle_rgbe" {
                return Err(bad(format!("pixel format {f} is not 32-bit_rle_rgbe")));
            }
        } else if let Some(x) = l.strip_prefix("EXPOSURE=") {
            let x: f64 = x
                .trim()
                .parse()
                .map_err(|_| bad(format!("EXPOSURE={x} is not a number")))?;
            if !(x.is_finite() && x > 0.0) {
                return Err(bad(format!("EXPOSURE={x} is not a positive number")));
            }
            exposure *= x;
        }
    }
    let res = line().ok_or_else(|| bad("no resolution line".into()))?;
    let res = String::from_utf8_lossy(res);
    let t: Vec<&str> = res.split_whitespace().collect();
    let dims = match t.as_slice() {
        ["-Y", h, "+X", w] => h.parse::<usize>().ok().zip(w.parse::<usize>().ok()),
        _ => None,
    };
    let Some((height, width)) = dims.filter(|&(h, w)| h > 0 && w > 0) else {
        return Err(bad(format!(
            "resolution line '{res}' is not '-Y height +X width' (other orientations are \
             not supported)"
        )));
    };
    let data = &bytes[pos..];
    // A scanline takes 4 bytes a pixel flat, or at least 12 bytes run-length encoded
    // (then at most 32767 pixels wide): check before allocating anything of that size.
    let fits = width.checked_mul(height).is_some()
        && (width <= 0x7fff || width <= data.len() / 4)
        && height <= data.len() / 4;
    if !fits {
        return Err(bad(format!(
            "{} bytes of pixels cannot hold {width}×{height} pixels",
            data.len()
        )));
    }
    let mut pixels = Vec::with_capacity((width * height).min(data.len()));
    let mut at = 0;
    let mut row = vec![[0u8; 4]; width];
    let truncated = || bad("the pixel data is truncated or corrupt".into());
    for _ in 0..height {
        let head = data.get(at..at + 4).ok_or_else(truncated)?;
        if (8..=0x7fff).contains(&width) && head[0] == 2 && head[1] == 2 && head[2] & 0x80 == 0 {
            // New-style run-length encoding: the four components one after the other.
            if (head[2] as usize) << 8 | head[3] as usize != width {
                return Err(bad("a scanline's length is not the image width".into()));
            }
            at += 4;
            for c in 0..4 {
                let mut x = 0;
                while x < width {
                    let n = *data.get(at).ok_or_else(truncated)? as usize;
                    at += 1;
                    if n > 128 {
                        let n = n - 128;
                        let v = *data.get(at).ok_or_else(truncated)?;
                        at += 1;
                        if x + n > width {
                            return Err(truncated());
                        }
                        row[x..x + n].iter_mut().for_each(|p| p[c] = v);
                        x += n;
                    } else {
                        if n == 0 || x + n > width {
                            return Err(truncated());
                        }
                        let run = data.get(at..at + n).ok_or_else(truncated)?;
                        at += n;
                        for (p, &v) in row[x..x + n].iter_mut().zip(run) {
                            p[c] = v;
                        }
                        x += n;
                    }
                }
            }
        } else {
            let flat = data.get(at..at + 4 * width).ok_or_else(truncated)?;
            at += 4 * width;
            for (p, b) in row.iter_mut().zip(flat.chunks_exact(4)) {
                if b[..3] == [1, 1, 1] {
                    return Err(bad("old-style run-length encoding is not supported".into()));
                }
                p.copy_from_slice(b);
            }
        }
        pixels.extend(row.iter().map(|p| {
            if p[3] == 0 {
                Rgb::ZERO
            } else {
                let f = exp2i(p[3] as i32 - 136) / exposure;
                Rgb::new(
                    (p[0] as f64 + 0.5) * f,
                    (p[1] as f64 + 0.5) * f,
                    (p[2] as f64 + 0.5) * f,
                )
            }
        }));
    }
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
    let (w, h) = check_size(image.width, image.height)?;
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

/// An image size as `u32` width and height: non-empty and at most 2³² − 1 a side
/// ([`ErrorKind::InvalidConfig`] otherwise).
pub(crate) fn check_size(width: usize, height: usize) -> Result<(u32, u32)> {
    if width == 0 || height == 0 {
        return Err(Error::new(
            ErrorKind::InvalidConfig,
            format!("cannot write an image of {width}×{height} pixels"),
        ));
    }
    let (Ok(w), Ok(h)) = (u32::try_from(width), u32::try_from(height)) else {
        return Err(Error::new(
            ErrorKind::InvalidConfig,
            format!("image of {width}×{height} pixels is too large to write"),
        ));
    };
    Ok((w, h))
}

/// PNG-encode 8-bit RGB bytes (`3 × w × h` of them) into `out`.
pub(crate) fn write_rgb8_png(bytes: &[u8], w: u32, h: u32, out: &mut impl Write) -> Result<()> {
    use image::ImageEncoder;
    image::codecs::png::PngEncoder::new(out)
        .write_image(bytes, w, h, image::ExtendedColorType::Rgb8)
        .map_err(|e| io_error("PNG", e))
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
        let bytes = encode(&img, ImageFormat::Exr, 0.0, ToneMap::Clamp).unwrap();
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
            encode(&img, ImageFormat::Exr, 5.0, ToneMap::Filmic).unwrap()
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
        let bytes = encode(&img, ImageFormat::Png, 0.0, ToneMap::Clamp).unwrap();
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
        let bright = encode(&img, ImageFormat::Png, 1.0, ToneMap::Clamp).unwrap();
        let bright = image::load_from_memory(&bright).unwrap().into_rgb8();
        for (x, &v) in values.iter().enumerate() {
            assert_eq!(bright.get_pixel(x as u32, 1).0, [srgb8(v); 3]);
            assert_eq!(bright.get_pixel(x as u32, 0).0[1], srgb8(v));
        }
        // write_png writes the same bytes as encode.
        let mut direct = Vec::new();
        write_png(&img, 0.0, ToneMap::Clamp, &mut direct).unwrap();
        assert_eq!(direct, bytes);
    }

    #[test]
    fn format_from_extension() {
        for (name, f) in [
            ("a.png", ImageFormat::Png),
            ("dir.x/B.PNG", ImageFormat::Png),
            ("c.exr", ImageFormat::Exr),
            ("d.ExR", ImageFormat::Exr),
            ("e.hdr", ImageFormat::Hdr),
            ("F.HDR", ImageFormat::Hdr),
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
        assert!(e.message.contains(".hdr"), "{}", e.message);
        let e = ImageFormat::from_path(Path::new("out")).unwrap_err();
        assert_eq!(e.kind, ErrorKind::InvalidConfig);
        assert!(e.message.contains("no extension"), "{}", e.message);
    }

    #[test]
    fn bad_exposure_and_bad_images_are_errors() {
        let img = gradient(2, 2);
        for ev in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            for f in [ImageFormat::Png, ImageFormat::Exr, ImageFormat::Hdr] {
                let e = encode(&img, f, ev, ToneMap::Clamp).unwrap_err();
                assert_eq!(e.kind, ErrorKind::InvalidConfig);
            }
            let e = write_png(&img, ev, ToneMap::Clamp, &mut Vec::new()).unwrap_err();
            assert_eq!(e.kind, ErrorKind::InvalidConfig);
            assert!(e.message.contains("exposure"));
        }
        let empty = Image {
            width: 0,
            height: 3,
            pixels: vec![],
        };
        let e = encode(&empty, ImageFormat::Png, 0.0, ToneMap::Clamp).unwrap_err();
        assert_eq!(e.kind, ErrorKind::InvalidConfig);
        let short = Image {
            width: 2,
            height: 2,
            pixels: vec![Rgb::ZERO; 3],
        };
        for f in [ImageFormat::Png, ImageFormat::Exr, ImageFormat::Hdr] {
            let e = encode(&short, f, 0.0, ToneMap::Clamp).unwrap_err();
            assert_eq!(e.kind, ErrorKind::Mismatch);
            let e = encode(&empty, f, 0.0, ToneMap::Clamp).unwrap_err();
            assert_eq!(e.kind, ErrorKind::InvalidConfig);
        }
    }

    #[test]
    fn read_exr_rejects_other_bytes() {
        let png = encode(&gradient(2, 2), ImageFormat::Png, 0.0, ToneMap::Clamp).unwrap();
        for bad in [&b""[..], b"not an image", &png] {
            assert_eq!(read_exr(bad).unwrap_err().kind, ErrorKind::Io);
        }
    }

    #[test]
    fn png_takes_the_tone_map() {
        let img = Image {
            width: 3,
            height: 1,
            pixels: vec![Rgb::splat(1.0), Rgb::splat(3.0), Rgb::new(100.0, 0.0, 0.5)],
        };
        let dec = |tm: ToneMap| {
            let bytes = encode(&img, ImageFormat::Png, 0.0, tm).unwrap();
            image::load_from_memory(&bytes).unwrap().into_rgb8()
        };
        let clamp = dec(ToneMap::Clamp);
        let reinhard = dec(ToneMap::Reinhard);
        let filmic = dec(ToneMap::Filmic);
        // Clamp makes 1 and 3 the same white; Reinhard keeps them apart (0.5 and 0.75).
        assert_eq!(clamp.get_pixel(0, 0).0, [255; 3]);
        assert_eq!(clamp.get_pixel(1, 0).0, [255; 3]);
        assert_eq!(reinhard.get_pixel(0, 0).0, [srgb8(0.5); 3]);
        assert_eq!(reinhard.get_pixel(1, 0).0, [srgb8(0.75); 3]);
        assert_eq!(
            filmic.get_pixel(2, 0).0,
            [255, 0, srgb8(ToneMap::Filmic.apply(0.5))]
        );
        assert!(filmic.get_pixel(0, 0).0[0] < filmic.get_pixel(1, 0).0[0]);
        // EXR and HDR ignore the tone map: the radiance is stored unscaled.
        for f in [ImageFormat::Exr, ImageFormat::Hdr] {
            assert_eq!(
                encode(&img, f, 2.0, ToneMap::Reinhard).unwrap(),
                encode(&img, f, 0.0, ToneMap::Clamp).unwrap()
            );
        }
    }

    /// Every channel within 1/256 of the pixel's largest channel (RGBE's precision).
    fn assert_rgbe_close(a: Rgb, b: Rgb) {
        let tol = a.max_channel() / 256.0;
        for c in 0..3 {
            assert!((a.0[c] - b.0[c]).abs() <= tol, "{a:?} vs {b:?}");
        }
    }

    #[test]
    fn hdr_round_trips_within_rgbe_precision() {
        let img = gradient(7, 5);
        let bytes = encode(&img, ImageFormat::Hdr, 0.0, ToneMap::Clamp).unwrap();
        let text = String::from_utf8_lossy(&bytes);
        assert!(text.starts_with("#?RADIANCE\n"), "{text}");
        let end = "FORMAT=32-bit_rle_rgbe\n\n-Y 5 +X 7\n";
        let header = text.find(end).expect("format, blank line, resolution") + end.len();
        // Flat scanlines: 4 bytes a pixel after the header.
        assert_eq!(bytes.len(), header + 4 * 7 * 5);
        let back = read_hdr(&bytes).unwrap();
        assert_eq!((back.width, back.height), (7, 5));
        for (a, b) in img.pixels.iter().zip(&back.pixels) {
            assert_rgbe_close(*a, *b);
        }
        // Row 0 stays at the top: the blue channel grows along x + y.
        assert!(back.get(6, 0).0[2] > back.get(0, 0).0[2]);
        assert!((back.get(0, 4).0[2] - 4000.123).abs() <= 4000.123 / 256.0);
        let mut direct = Vec::new();
        write_hdr(&img, &mut direct).unwrap();
        assert_eq!(direct, bytes);
    }

    #[test]
    fn hdr_zero_huge_tiny_and_unstorable_values() {
        let values = [
            Rgb::ZERO,
            Rgb::new(1e-40, 1e-41, 0.0), // below 2^-128: stored as zero
            Rgb::new(1e-30, 3e-31, 0.0),
            Rgb::new(1e30, 1.0, 2e29),
            Rgb::splat(1.6e38),
            Rgb::new(-0.25, 0.5, 1.0), // no sign in RGBE: negative becomes 0
            Rgb::new(0.5, 0.5, 0.5),   // exactly a power of two
            Rgb::new(255.0 / 256.0, 1.0, 1.0 - 1e-16),
        ];
        let img = Image {
            width: values.len(),
            height: 1,
            pixels: values.to_vec(),
        };
        let back = read_hdr(&encode(&img, ImageFormat::Hdr, 0.0, ToneMap::Clamp).unwrap())
            .unwrap()
            .pixels;
        assert_eq!(back[0], Rgb::ZERO);
        assert_eq!(back[1], Rgb::ZERO);
        for k in [2, 3, 4, 6, 7] {
            assert_rgbe_close(values[k], back[k]);
            assert!(back[k].0[0] > 0.0);
        }
        assert_rgbe_close(Rgb::new(0.0, 0.5, 1.0), back[5]);
        assert!(back[5].0[0] <= 1.0 / 256.0);
        for bad in [f64::NAN, f64::INFINITY, 1.8e38] {
            let img = Image {
                width: 2,
                height: 1,
                pixels: vec![Rgb::ONE, Rgb::new(1.0, bad, 0.0)],
            };
            let e = encode(&img, ImageFormat::Hdr, 0.0, ToneMap::Clamp).unwrap_err();
            assert_eq!(e.kind, ErrorKind::InvalidConfig);
            assert!(e.message.contains("pixel (1, 0)"), "{}", e.message);
        }
    }

    #[test]
    fn read_hdr_decodes_run_length_scanlines_and_exposure() {
        // 8×1, new-style RLE: red a run of 8 × 128, green 8 literals, blue a run of 4
        // then 4 literals, exponent a run of 8 × 129 (2^(129 − 136) = 1/128).
        let mut f = b"#?RGBE\nEXPOSURE=2\nFORMAT=32-bit_rle_rgbe\n\n-Y 1 +X 8\n".to_vec();
        f.extend([2, 2, 0, 8]);
        f.extend([128 + 8, 128]);
        f.push(8);
        f.extend(0..8u8);
        f.extend([128 + 4, 200, 4, 1, 2, 3, 4]);
        f.extend([128 + 8, 129]);
        let img = read_hdr(&f).unwrap();
        assert_eq!((img.width, img.height), (8, 1));
        for x in 0..8 {
            let p = img.get(x, 0);
            let want = |b: f64| (b + 0.5) / 128.0 / 2.0;
            assert_eq!(p.0[0], want(128.0));
            assert_eq!(p.0[1], want(x as f64));
            assert_eq!(p.0[2], want(if x < 4 { 200.0 } else { x as f64 - 3.0 }));
        }
    }

    #[test]
    fn read_hdr_rejects_other_bytes() {
        let good = encode(&gradient(9, 3), ImageFormat::Hdr, 0.0, ToneMap::Clamp).unwrap();
        let png = encode(&gradient(2, 2), ImageFormat::Png, 0.0, ToneMap::Clamp).unwrap();
        let xyze = String::from_utf8_lossy(&good)
            .replace("32-bit_rle_rgbe", "32-bit_rle_xyze")
            .into_bytes();
        let flipped = String::from_utf8_lossy(&good)
            .replace("-Y 3 +X 9", "+Y 3 +X 9")
            .into_bytes();
        let huge = b"#?RADIANCE\n\n-Y 4000000000 +X 4000000000\n\0\0\0\0".to_vec();
        let bad: [&[u8]; 7] = [
            b"",
            b"not an image",
            &png,
            &good[..good.len() - 1],
            &xyze,
            &flipped,
            &huge,
        ];
        for b in bad {
            let e = read_hdr(b).unwrap_err();
            assert_eq!(e.kind, ErrorKind::Io);
            assert!(
                e.message.starts_with("cannot read HDR image"),
                "{}",
                e.message
            );
        }
    }
}
