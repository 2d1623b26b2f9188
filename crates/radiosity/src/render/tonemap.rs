//! From linear radiance to display values.

use super::Image;

/// The sRGB transfer function (IEC 61966-2-1) of a linear value in [0, 1].
pub fn srgb_encode(linear: f64) -> f64 {
    let x = linear.clamp(0.0, 1.0);
    if x <= 0.0031308 {
        12.92 * x
    } else {
        1.055 * x.powf(1.0 / 2.4) - 0.055
    }
}

/// 8-bit sRGB pixels (RGB, row-major): radiance × 2^exposure_ev, clamped to [0, 1], then
/// sRGB-encoded. At 0 EV a radiance of 1 W/(m² sr) is white.
pub fn to_srgb8(image: &Image, exposure_ev: f64) -> Vec<u8> {
    let scale = exposure_ev.exp2();
    let mut out = Vec::with_capacity(image.pixels.len() * 3);
    for p in &image.pixels {
        for c in 0..3 {
            out.push((srgb_encode(p.0[c] * scale) * 255.0 + 0.5).floor() as u8);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn srgb_end_points_and_mid_grey() {
        assert_eq!(srgb_encode(0.0), 0.0);
        assert!((srgb_encode(1.0) - 1.0).abs() < 1e-12);
        // 18% grey encodes to about 46% (118/255).
        assert!((srgb_encode(0.18) * 255.0 - 117.8).abs() < 0.5);
    }
}
