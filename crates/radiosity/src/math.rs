//! Small value types and the units they carry.
//!
//! Geometry is `f64` throughout ([`Vec3`] is glam's `DVec3`), in **metres** once a scene
//! has been built. Colours are linear RGB triples ([`Rgb`]); what a triple *means* (a
//! reflectance in 0..1, a radiance in W/(m² sr), a radiosity in W/m²) is stated by the
//! field that holds it, never by the type.

use serde::{Deserialize, Serialize};
use std::ops::{Add, AddAssign, Div, Mul, MulAssign, Sub};

/// A point or direction in 3D, in metres for points (after scene build).
pub type Vec3 = glam::DVec3;

/// π as `f64`.
pub const PI: f64 = std::f64::consts::PI;

/// A linear RGB triple. The unit depends on the quantity (documented where it is stored).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Rgb(pub [f64; 3]);

impl Rgb {
    /// Black / zero.
    pub const ZERO: Rgb = Rgb([0.0; 3]);
    /// All channels one.
    pub const ONE: Rgb = Rgb([1.0; 3]);

    /// A triple from its three channels.
    pub const fn new(r: f64, g: f64, b: f64) -> Rgb {
        Rgb([r, g, b])
    }
    /// The same value in all three channels.
    pub const fn splat(v: f64) -> Rgb {
        Rgb([v; 3])
    }
    /// Largest channel.
    pub fn max_channel(self) -> f64 {
        self.0[0].max(self.0[1]).max(self.0[2])
    }
    /// Smallest channel.
    pub fn min_channel(self) -> f64 {
        self.0[0].min(self.0[1]).min(self.0[2])
    }
    /// Sum of the channels.
    pub fn sum(self) -> f64 {
        self.0[0] + self.0[1] + self.0[2]
    }
    /// True when every channel is finite.
    pub fn is_finite(self) -> bool {
        self.0.iter().all(|c| c.is_finite())
    }
    /// True when every channel is exactly zero.
    pub fn is_zero(self) -> bool {
        self.0 == [0.0; 3]
    }
    /// Channel-wise product.
    pub fn mul_rgb(self, o: Rgb) -> Rgb {
        Rgb([self.0[0] * o.0[0], self.0[1] * o.0[1], self.0[2] * o.0[2]])
    }
    /// Channel-wise absolute value.
    pub fn abs(self) -> Rgb {
        Rgb(self.0.map(f64::abs))
    }
    /// Channel-wise map.
    pub fn map(self, f: impl Fn(f64) -> f64) -> Rgb {
        Rgb(self.0.map(f))
    }
    /// Luminance weight of an RGB triple (Rec. 709 / sRGB primaries, Y row).
    pub fn luminance(self) -> f64 {
        0.2126 * self.0[0] + 0.7152 * self.0[1] + 0.0722 * self.0[2]
    }
}

impl Add for Rgb {
    type Output = Rgb;
    fn add(self, o: Rgb) -> Rgb {
        Rgb([self.0[0] + o.0[0], self.0[1] + o.0[1], self.0[2] + o.0[2]])
    }
}
impl AddAssign for Rgb {
    fn add_assign(&mut self, o: Rgb) {
        *self = *self + o;
    }
}
impl Sub for Rgb {
    type Output = Rgb;
    fn sub(self, o: Rgb) -> Rgb {
        Rgb([self.0[0] - o.0[0], self.0[1] - o.0[1], self.0[2] - o.0[2]])
    }
}
impl Mul<f64> for Rgb {
    type Output = Rgb;
    fn mul(self, s: f64) -> Rgb {
        Rgb(self.0.map(|c| c * s))
    }
}
impl MulAssign<f64> for Rgb {
    fn mul_assign(&mut self, s: f64) {
        *self = *self * s;
    }
}
impl Div<f64> for Rgb {
    type Output = Rgb;
    fn div(self, s: f64) -> Rgb {
        Rgb(self.0.map(|c| c / s))
    }
}

/// SplitMix64 (Steele, Lea & Flood 2014): a tiny, fast, well-mixed generator for
/// reproducible jitter and test data, seeded explicitly. Not for cryptography.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SplitMix64(pub u64);

impl SplitMix64 {
    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        mix64(self.0)
    }
    /// A uniform number in [0, 1) with 53 random bits.
    pub fn next_f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }
    /// A number in `0..n` (0 when n is 0); slightly biased for huge n, fine for tests
    /// and jitter.
    pub fn below(&mut self, n: usize) -> usize {
        (self.next_u64() % n.max(1) as u64) as usize
    }
}

/// SplitMix64's finaliser: a bijective, well-mixed hash of 64 bits.
pub fn mix64(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// An axis-aligned bounding box in scene units.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Aabb {
    /// Minimum corner.
    pub min: Vec3,
    /// Maximum corner.
    pub max: Vec3,
}

impl Aabb {
    /// The empty box (min = +inf, max = -inf), the identity of [`Aabb::union`].
    pub const EMPTY: Aabb = Aabb {
        min: Vec3::splat(f64::INFINITY),
        max: Vec3::splat(f64::NEG_INFINITY),
    };
    /// Grow to contain a point.
    pub fn grow(&mut self, p: Vec3) {
        self.min = self.min.min(p);
        self.max = self.max.max(p);
    }
    /// The smallest box containing both.
    pub fn union(self, o: Aabb) -> Aabb {
        Aabb {
            min: self.min.min(o.min),
            max: self.max.max(o.max),
        }
    }
    /// Edge lengths (zero or negative when empty).
    pub fn extent(self) -> Vec3 {
        self.max - self.min
    }
    /// Length of the diagonal (0 for the empty box).
    pub fn diagonal(self) -> f64 {
        let e = self.extent();
        if e.min_element() < 0.0 {
            0.0
        } else {
            e.length()
        }
    }
    /// Centre of the box.
    pub fn center(self) -> Vec3 {
        (self.min + self.max) * 0.5
    }
    /// Surface area (0 for the empty box).
    pub fn surface_area(self) -> f64 {
        let e = self.extent();
        if e.min_element() < 0.0 {
            0.0
        } else {
            2.0 * (e.x * e.y + e.y * e.z + e.z * e.x)
        }
    }
}

/// Photometry: the conversion between radiometric RGB and photometric quantities.
///
/// Defined once here and used everywhere. The convention is Radiance's: an RGB radiance
/// `(R, G, B)` in W/(m² sr) has luminance
/// `179 lm/W × (0.265 R + 0.670 G + 0.065 B)` in cd/m², where 179 lm/W is the luminous
/// efficacy of equal-energy white light.
pub mod photometry {
    use super::Rgb;
    /// Luminous efficacy of equal-energy white, lm/W (Radiance's `WHTEFFICACY`).
    pub const WHITE_EFFICACY_LM_PER_W: f64 = 179.0;
    /// Weights of R, G and B in the luminous quantity (Radiance's primaries).
    pub const RGB_WEIGHTS: [f64; 3] = [0.265, 0.670, 0.065];

    /// Photometric value of a radiometric RGB triple at an efficacy in lm/W:
    /// W → lm, W/m² → lux (lm/m²), W/(m² sr) → cd/m².
    pub fn photometric(rgb: Rgb, efficacy_lm_per_w: f64) -> f64 {
        efficacy_lm_per_w
            * (RGB_WEIGHTS[0] * rgb.0[0] + RGB_WEIGHTS[1] * rgb.0[1] + RGB_WEIGHTS[2] * rgb.0[2])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn equal_energy_white_watt_is_179_lumen() {
        assert!((photometry::photometric(Rgb::ONE, 179.0) - 179.0).abs() < 1e-12);
    }

    #[test]
    fn aabb_union_and_area() {
        let mut b = Aabb::EMPTY;
        assert_eq!(b.surface_area(), 0.0);
        b.grow(Vec3::ZERO);
        b.grow(Vec3::new(1.0, 2.0, 3.0));
        assert_eq!(b.surface_area(), 2.0 * (2.0 + 6.0 + 3.0));
        assert_eq!(b.center(), Vec3::new(0.5, 1.0, 1.5));
    }
}
