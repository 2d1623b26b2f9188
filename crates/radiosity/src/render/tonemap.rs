//! From linear radiance to display values.
//!
//! A display value is made in three steps: the radiance (W/(m² sr)) is scaled by the
//! exposure, `x = L × 2^EV` (dimensionless; at 0 EV a radiance of 1 W/(m² sr) gives
//! x = 1), a [`ToneMap`] curve maps `x ≥ 0` into [0, 1] (linear display value), and
//! [`srgb_encode`] applies the sRGB transfer function.
//!
//! # Automatic exposure
//!
//! [`auto_exposure`] picks the EV from the image itself, after Reinhard et al. 2002
//! (their eq. 1–2): the log-average luminance `L̄ = exp(mean ln(δ + Y))` over the
//! pixels that see a surface which emits nothing (lights, their edges and the
//! background are left out), Y the Rec. 709 luminance of the radiance and
//! `δ = 1e-4 × the largest Y` (so that a black pixel does not make it −∞, and scaling
//! every radiance by k scales L̄ by k); then `2^EV = key / L̄` with the key 0.18, so that
//! a pixel at L̄ is exposed to x = 0.18 (mid grey, 118 of 255 in sRGB through
//! [`ToneMap::Clamp`]). The EV is rounded to a tenth, so that the printed value given
//! back as a fixed exposure reproduces the image.

use super::Image;
use crate::error::{Error, ErrorKind, Result};
use std::fmt;
use std::str::FromStr;

/// The sRGB transfer function (IEC 61966-2-1) of a linear value in [0, 1].
pub fn srgb_encode(linear: f64) -> f64 {
    let x = linear.clamp(0.0, 1.0);
    if x <= 0.0031308 {
        12.92 * x
    } else {
        1.055 * x.powf(1.0 / 2.4) - 0.055
    }
}

/// The 8-bit code of a linear value: [`srgb_encode`], × 255, rounded to nearest.
pub fn srgb8(linear: f64) -> u8 {
    (srgb_encode(linear) * 255.0 + 0.5).floor() as u8
}

/// A tone curve from exposed linear values `x = L × 2^EV` (dimensionless, ≥ 0) to linear
/// display values in [0, 1]. Every curve is applied to each RGB channel on its own.
///
/// Per channel rather than on luminance: per-channel curves keep every channel inside
/// [0, 1] without a second clip (scaling RGB by a luminance curve pushes saturated
/// colours such as a bright pure red above 1 again), and a very bright coloured source
/// goes to white as it does on film. The price is a hue shift towards white in
/// highlights, which is the usual look of an over-exposed light.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum ToneMap {
    /// `min(x, 1)`: linear up to x = 1, then clipped. Exact values, no compression.
    #[default]
    Clamp,
    /// `x / (1 + x)`: the simple global operator of Reinhard, Stark, Shirley & Ferwerda,
    /// "Photographic tone reproduction for digital images", SIGGRAPH 2002 (their eq. 3).
    /// Never reaches 1, so nothing clips; it halves x = 1 to 0.5 (about −1 EV at
    /// mid-tones), so raise the exposure to compensate.
    Reinhard,
    /// The filmic ACES fit of K. Narkowicz, "ACES Filmic Tone Mapping Curve" (blog post,
    /// 2016): `x (2.51 x + 0.03) / (x (2.43 x + 0.59) + 0.14)`, clipped to [0, 1]. A toe
    /// that darkens shadows slightly, a shoulder that compresses highlights; it reaches 1
    /// at x ≈ 7.24 (about +2.9 EV above x = 1). Applied as published, with no pre-scale.
    Filmic,
}

impl ToneMap {
    /// Every tone map, in the order their names are listed.
    pub const ALL: [ToneMap; 3] = [ToneMap::Clamp, ToneMap::Reinhard, ToneMap::Filmic];

    /// The name used on the command line and by [`FromStr`]: `clamp`, `reinhard`, `filmic`.
    pub fn name(self) -> &'static str {
        match self {
            ToneMap::Clamp => "clamp",
            ToneMap::Reinhard => "reinhard",
            ToneMap::Filmic => "filmic",
        }
    }

    /// The curve at an exposed linear value `x` (dimensionless): a linear display value
    /// in [0, 1]. Negative values and NaN give 0; non-decreasing in x; 0 maps to 0.
    pub fn apply(self, x: f64) -> f64 {
        // `max` returns the other operand for NaN, so NaN becomes 0 here.
        let x = x.max(0.0);
        match self {
            ToneMap::Clamp => x.min(1.0),
            ToneMap::Reinhard => {
                if x.is_infinite() {
                    1.0
                } else {
                    x / (1.0 + x)
                }
            }
            ToneMap::Filmic => {
                // The curve exceeds 1 from x ≈ 7.24 on (its limit is 2.51 / 2.43); the
                // published fit clips it ("saturate"). Clip the input too, so that
                // infinity gives 1 rather than inf / inf.
                const WHITE: f64 = 8.0;
                let x = x.min(WHITE);
                let y = x * (2.51 * x + 0.03) / (x * (2.43 * x + 0.59) + 0.14);
                y.clamp(0.0, 1.0)
            }
        }
    }
}

impl fmt::Display for ToneMap {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for ToneMap {
    type Err = Error;

    /// A tone map by its [`ToneMap::name`] (case-insensitive, surrounding blanks ignored).
    ///
    /// Errors ([`ErrorKind::InvalidConfig`]): any other name; the message lists the valid
    /// ones.
    fn from_str(s: &str) -> Result<ToneMap> {
        let t = s.trim();
        ToneMap::ALL
            .into_iter()
            .find(|m| m.name().eq_ignore_ascii_case(t))
            .ok_or_else(|| {
                let names: Vec<&str> = ToneMap::ALL.iter().map(|m| m.name()).collect();
                Error::new(
                    ErrorKind::InvalidConfig,
                    format!(
                        "unknown tone map '{s}'; valid tone maps are {}",
                        names.join(", ")
                    ),
                )
            })
    }
}

/// The key of [`auto_exposure`]: the exposed value of a pixel at the log-average
/// luminance (Reinhard et al.'s "normal" key, 0.18).
pub const AUTO_EXPOSURE_KEY: f64 = 0.18;

/// An exposure chosen by [`auto_exposure`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AutoExposure {
    /// The exposure in EV (stops), rounded to 0.1; 0 when no pixel was measured.
    pub ev: f64,
    /// The log-average luminance it was made from, W/(m² sr) (Rec. 709 Y of the
    /// radiance); 0 when no pixel was measured.
    pub log_average: f64,
    /// How many pixels were measured (0: nothing lit to measure, and `ev` is 0).
    pub pixels: usize,
}

/// The exposure that puts the log-average luminance of the `measured` pixels at
/// [`AUTO_EXPOSURE_KEY`] (see the module docs). `measured` holds one flag per pixel
/// (e.g. [`super::surface_pixels`]); `None` measures every pixel. Pixels that are not
/// finite are left out. When no measured pixel has a luminance above 0 the result is
/// 0 EV with `pixels` 0, so that a black image stays black rather than being scaled by
/// an arbitrary factor.
pub fn auto_exposure(image: &Image, measured: Option<&[bool]>) -> AutoExposure {
    let lum: Vec<f64> = image
        .pixels
        .iter()
        .enumerate()
        .filter(|(k, _)| measured.is_none_or(|m| m.get(*k).copied().unwrap_or(false)))
        .map(|(_, p)| p.luminance().max(0.0))
        .filter(|y| y.is_finite())
        .collect();
    let top = lum.iter().copied().fold(0.0, f64::max);
    if lum.is_empty() || !(top > 0.0) {
        return AutoExposure {
            ev: 0.0,
            log_average: 0.0,
            pixels: 0,
        };
    }
    let delta = 1e-4 * top;
    let mean_ln = lum.iter().map(|&y| (delta + y).ln()).sum::<f64>() / lum.len() as f64;
    let log_average = mean_ln.exp();
    let ev = ((AUTO_EXPOSURE_KEY / log_average).log2() * 10.0).round() / 10.0;
    AutoExposure {
        // Rounding can give −0.0; print it as +0.
        ev: if ev == 0.0 { 0.0 } else { ev },
        log_average,
        pixels: lum.len(),
    }
}

/// 8-bit sRGB pixels (RGB, row-major): radiance × 2^exposure_ev, clamped to [0, 1], then
/// sRGB-encoded. At 0 EV a radiance of 1 W/(m² sr) is white. The same as
/// [`to_srgb8_with`] with [`ToneMap::Clamp`].
pub fn to_srgb8(image: &Image, exposure_ev: f64) -> Vec<u8> {
    to_srgb8_with(image, exposure_ev, ToneMap::Clamp)
}

/// 8-bit sRGB pixels (RGB, row-major): each channel of the radiance (W/(m² sr)) ×
/// 2^exposure_ev through `tone_map`, then sRGB-encoded and rounded to nearest.
pub fn to_srgb8_with(image: &Image, exposure_ev: f64, tone_map: ToneMap) -> Vec<u8> {
    let scale = exposure_ev.exp2();
    let mut out = Vec::with_capacity(image.pixels.len() * 3);
    for p in &image.pixels {
        for c in 0..3 {
            out.push(srgb8(tone_map.apply(p.0[c] * scale)));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Rgb;

    #[test]
    fn srgb_end_points_and_mid_grey() {
        assert_eq!(srgb_encode(0.0), 0.0);
        assert!((srgb_encode(1.0) - 1.0).abs() < 1e-12);
        // 18% grey encodes to about 46% (118/255).
        assert!((srgb_encode(0.18) * 255.0 - 117.8).abs() < 0.5);
        assert_eq!(srgb8(0.18), 118);
    }

    /// Exposed values from 1e-6 to 1e6, geometrically spaced, plus 0.
    fn samples() -> Vec<f64> {
        let mut xs = vec![0.0];
        xs.extend((0..=240).map(|k| 10f64.powf(-6.0 + k as f64 * 0.05)));
        xs
    }

    #[test]
    fn every_curve_is_monotone_from_zero_into_the_unit_interval() {
        for tm in ToneMap::ALL {
            assert_eq!(tm.apply(0.0), 0.0, "{tm}");
            let ys: Vec<f64> = samples().iter().map(|&x| tm.apply(x)).collect();
            for w in ys.windows(2) {
                assert!(w[1] >= w[0], "{tm} decreases: {} then {}", w[0], w[1]);
            }
            assert!(ys.iter().all(|y| (0.0..=1.0).contains(y)), "{tm}");
            // Strictly increasing while the curve is below 1 (no flat stretch but clipping).
            for (x, w) in samples().windows(2).zip(ys.windows(2)) {
                if w[1] < 1.0 {
                    assert!(w[1] > w[0], "{tm} flat between x = {} and {}", x[0], x[1]);
                }
            }
            // Out-of-range inputs.
            for bad in [-1.0, -1e300, f64::NAN, f64::NEG_INFINITY] {
                assert_eq!(tm.apply(bad), 0.0, "{tm} at {bad}");
            }
            assert_eq!(tm.apply(f64::INFINITY), 1.0, "{tm}");
            // Near zero every curve is close to linear in x (slope 1 for clamp and
            // Reinhard; 0.03 / 0.14 for the filmic toe).
            let slope = tm.apply(1e-9) / 1e-9;
            let want = if tm == ToneMap::Filmic {
                0.03 / 0.14
            } else {
                1.0
            };
            assert!((slope - want).abs() < 1e-6 * want.max(1.0), "{tm}: {slope}");
        }
    }

    #[test]
    fn reinhard_and_filmic_compress_large_values_instead_of_clipping_at_one() {
        // Clamp clips everything above 1; the others still separate 1 from 4.
        assert_eq!(ToneMap::Clamp.apply(1.0), 1.0);
        assert_eq!(ToneMap::Clamp.apply(4.0), 1.0);
        for tm in [ToneMap::Reinhard, ToneMap::Filmic] {
            assert!(tm.apply(1.0) < tm.apply(4.0), "{tm}");
            assert!(tm.apply(4.0) < 1.0, "{tm}");
        }
        // Reinhard: x / (1 + x) exactly, below 1 for every finite x, → 1 as x → ∞.
        assert_eq!(ToneMap::Reinhard.apply(1.0), 0.5);
        assert_eq!(ToneMap::Reinhard.apply(3.0), 0.75);
        assert!(ToneMap::Reinhard.apply(1e6) < 1.0);
        assert!(1.0 - ToneMap::Reinhard.apply(1e6) < 2e-6);
        // Filmic: the published values (x = 1 → 0.80, 0.18 → 0.27) and white from ≈ 7.24
        // on (the positive root of 0.08 x² − 0.56 x − 0.14).
        let f = ToneMap::Filmic;
        assert!((f.apply(1.0) - 2.54 / 3.16).abs() < 1e-15);
        assert!((f.apply(0.18) - 0.2669).abs() < 1e-3, "{}", f.apply(0.18));
        let white = (0.56 + (0.56f64 * 0.56 + 4.0 * 0.08 * 0.14).sqrt()) / 0.16;
        assert!((white - 7.2417).abs() < 1e-3);
        assert!(f.apply(white * 0.999) < 1.0);
        assert_eq!(f.apply(white * 1.001), 1.0);
        assert_eq!(f.apply(1e30), 1.0);
    }

    #[test]
    fn clamp_is_the_old_behaviour() {
        let values = [0.0, 1e-4, 0.0031308, 0.18, 0.5, 0.999, 1.0, 1.5, 1e9];
        let img = Image {
            width: values.len(),
            height: 1,
            pixels: values
                .iter()
                .map(|&v| Rgb::new(v, v * 0.25, v * 4.0))
                .collect(),
        };
        for ev in [-2.0, 0.0, 0.5, 3.0] {
            let old: Vec<u8> = img
                .pixels
                .iter()
                .flat_map(|p| p.0)
                .map(|c| (srgb_encode(c * f64::exp2(ev)) * 255.0 + 0.5).floor() as u8)
                .collect();
            assert_eq!(to_srgb8(&img, ev), old, "{ev} EV");
            assert_eq!(to_srgb8_with(&img, ev, ToneMap::Clamp), old, "{ev} EV");
        }
        // The other curves differ from it, and keep a huge radiance below white only
        // where the curve itself does (Reinhard's 1 − 1e-9 rounds to 255).
        let r = to_srgb8_with(&img, 0.0, ToneMap::Reinhard);
        assert_eq!(r[3 * 6], srgb8(0.5)); // x = 1 → 0.5
        assert_ne!(r, to_srgb8(&img, 0.0));
    }

    fn grey(values: &[f64]) -> Image {
        Image {
            width: values.len(),
            height: 1,
            pixels: values.iter().map(|&v| Rgb::new(v, v, v)).collect(),
        }
    }

    /// A uniform image of luminance 0.045 needs +2 EV to reach the key 0.18, and the EV
    /// follows a scaling of the radiance exactly (−3 EV for 8 times brighter).
    #[test]
    fn auto_exposure_puts_the_log_average_at_the_key() {
        let a = auto_exposure(&grey(&[0.045; 16]), None);
        assert_eq!(a.pixels, 16);
        assert!(
            (a.log_average - 0.045 * (1.0 + 1e-4)).abs() < 1e-12,
            "{a:?}"
        );
        assert_eq!(a.ev, 2.0);
        // A geometric spread: the log-average is the geometric mean (δ aside).
        let b = auto_exposure(&grey(&[0.01, 0.1, 1.0]), None);
        assert!((b.log_average / 0.1 - 1.0).abs() < 5e-3, "{b:?}");
        assert_eq!(b.ev, (1.8f64.log2() * 10.0).round() / 10.0);
        let values: Vec<f64> = (1..=50).map(|k| 0.003 * k as f64).collect();
        let base = auto_exposure(&grey(&values), None);
        let bright: Vec<f64> = values.iter().map(|v| v * 8.0).collect();
        let b8 = auto_exposure(&grey(&bright), None);
        assert!((b8.log_average / base.log_average - 8.0).abs() < 1e-9);
        assert!((b8.ev - (base.ev - 3.0)).abs() < 1e-9, "{b8:?} vs {base:?}");
        // Rounded to a tenth of a stop.
        assert_eq!((base.ev * 10.0).round(), base.ev * 10.0);
    }

    /// Pixels not flagged (a light, the background) do not move the exposure; with
    /// nothing lit to measure the exposure is 0 EV, not a division by zero.
    #[test]
    fn auto_exposure_measures_only_the_flagged_pixels() {
        let img = grey(&[0.045, 0.045, 500.0, 0.0]);
        let mask = [true, true, false, false];
        let a = auto_exposure(&img, Some(&mask));
        assert_eq!((a.ev, a.pixels), (2.0, 2));
        // Measuring the light too drags the exposure far down.
        assert!(auto_exposure(&img, None).ev < a.ev - 2.0);
        for dark in [grey(&[0.0; 4]), grey(&[f64::NAN, 0.0, 0.0, 0.0])] {
            let z = auto_exposure(&dark, None);
            assert_eq!((z.ev, z.pixels, z.log_average), (0.0, 0, 0.0));
        }
        let none = auto_exposure(&img, Some(&[false; 4]));
        assert_eq!((none.ev, none.pixels), (0.0, 0));
        // Exposed at the chosen EV, a uniform image is mid grey (118 of 255).
        let g = grey(&[0.045; 4]);
        let ev = auto_exposure(&g, None).ev;
        assert_eq!(to_srgb8(&g, ev)[0], srgb8(0.18));
        assert_eq!(to_srgb8(&g, ev)[0], 118);
    }

    #[test]
    fn names_parse_and_unknown_names_list_the_valid_ones() {
        for tm in ToneMap::ALL {
            assert_eq!(tm.name().parse::<ToneMap>().unwrap(), tm);
            assert_eq!(
                tm.to_string().to_uppercase().parse::<ToneMap>().unwrap(),
                tm
            );
        }
        assert_eq!(" Filmic ".parse::<ToneMap>().unwrap(), ToneMap::Filmic);
        assert_eq!(ToneMap::default(), ToneMap::Clamp);
        for bad in ["aces", "", "reinhard2"] {
            let e = bad.parse::<ToneMap>().unwrap_err();
            assert_eq!(e.kind, ErrorKind::InvalidConfig);
            assert!(e.message.contains(&format!("'{bad}'")), "{}", e.message);
            for name in ["clamp", "reinhard", "filmic"] {
                assert!(e.message.contains(name), "{}", e.message);
            }
        }
    }
}
