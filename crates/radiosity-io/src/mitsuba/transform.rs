//! Transforms: 4 × 4 matrices and the `<transform>` element (translate, rotate, scale,
//! matrix, lookat, composed in document order).

use super::loader::Loader;
use super::xml::Elem;
use crate::messages::quote;
use radiosity::geometry::polygon;
use radiosity::{Result, Vec3};

/// A 4 × 4 matrix, row-major (`m[row][column]`), acting on column vectors.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Mat4([[f64; 4]; 4]);

impl Mat4 {
    pub(super) const IDENTITY: Mat4 = Mat4([
        [1.0, 0.0, 0.0, 0.0],
        [0.0, 1.0, 0.0, 0.0],
        [0.0, 0.0, 1.0, 0.0],
        [0.0, 0.0, 0.0, 1.0],
    ]);

    /// `self · o`: `o` applies first.
    pub(super) fn mul(&self, o: &Mat4) -> Mat4 {
        Mat4(std::array::from_fn(|i| {
            std::array::from_fn(|j| (0..4).map(|k| self.0[i][k] * o.0[k][j]).sum())
        }))
    }
    pub(super) fn point(&self, p: Vec3) -> Vec3 {
        self.vector(p) + Vec3::new(self.0[0][3], self.0[1][3], self.0[2][3])
    }
    pub(super) fn vector(&self, v: Vec3) -> Vec3 {
        let m = &self.0;
        Vec3::new(
            m[0][0] * v.x + m[0][1] * v.y + m[0][2] * v.z,
            m[1][0] * v.x + m[1][1] * v.y + m[1][2] * v.z,
            m[2][0] * v.x + m[2][1] * v.y + m[2][2] * v.z,
        )
    }
    /// Determinant of the linear (3 × 3) part.
    pub(super) fn det3(&self) -> f64 {
        let c = |j: usize| Vec3::new(self.0[0][j], self.0[1][j], self.0[2][j]);
        c(0).dot(c(1).cross(c(2)))
    }
    pub(super) fn columns(x: Vec3, y: Vec3, z: Vec3, t: Vec3) -> Mat4 {
        Mat4([
            [x.x, y.x, z.x, t.x],
            [x.y, y.y, z.y, t.y],
            [x.z, y.z, z.z, t.z],
            [0.0, 0.0, 0.0, 1.0],
        ])
    }
    pub(super) fn translate(t: Vec3) -> Mat4 {
        Mat4::columns(Vec3::X, Vec3::Y, Vec3::Z, t)
    }
    pub(super) fn scale(s: Vec3) -> Mat4 {
        Mat4::columns(Vec3::X * s.x, Vec3::Y * s.y, Vec3::Z * s.z, Vec3::ZERO)
    }
    /// Right-handed rotation about the unit `axis` by `degrees`.
    pub(super) fn rotate(axis: Vec3, degrees: f64) -> Mat4 {
        let (s, c) = degrees.to_radians().sin_cos();
        let t = 1.0 - c;
        let Vec3 { x, y, z } = axis;
        Mat4([
            [t * x * x + c, t * x * y - s * z, t * x * z + s * y, 0.0],
            [t * x * y + s * z, t * y * y + c, t * y * z - s * x, 0.0],
            [t * x * z - s * y, t * y * z + s * x, t * z * z + c, 0.0],
            [0.0, 0.0, 0.0, 1.0],
        ])
    }
}

impl Loader<'_> {
    pub(super) fn transform(&mut self, t: &Elem) -> Result<Mat4> {
        let mut m = Mat4::IDENTITY;
        for c in &t.children {
            let step = match c.tag.as_str() {
                "translate" => Mat4::translate(self.xyz(c, 0.0)?),
                "scale" => {
                    let s = match self.attr(c, "value")? {
                        Some(text) => match self.numbers(c, &text)?.as_slice() {
                            [s] => Vec3::splat(*s),
                            [x, y, z] => Vec3::new(*x, *y, *z),
                            _ => {
                                return Err(self.error(
                                    c,
                                    format!(
                                        "<scale> value must be 1 or 3 numbers, found {}",
                                        quote(&text)
                                    ),
                                ))
                            }
                        },
                        None => self.xyz(c, 1.0)?,
                    };
                    Mat4::scale(s)
                }
                "rotate" => {
                    let axis = self.xyz(c, 0.0)?;
                    let angle = self.float_attr(c, "angle")?.unwrap_or(0.0);
                    let len = axis.length();
                    if !(len > 0.0 && len.is_finite()) {
                        return Err(
                            self.error(c, "<rotate> needs a non-zero axis (x, y, z or value)")
                        );
                    }
                    Mat4::rotate(axis / len, angle)
                }
                "matrix" => {
                    let text = self.required(c, "value")?;
                    match self.numbers(c, &text)?.as_slice() {
                        v if v.len() == 16 => {
                            let m = Mat4(std::array::from_fn(|i| {
                                std::array::from_fn(|j| v[4 * i + j])
                            }));
                            if m.0[3] != [0.0, 0.0, 0.0, 1.0] {
                                self.warn(
                                    c,
                                    "the bottom row of <matrix> is not 0 0 0 1: its projective \
                                     part is ignored",
                                );
                            }
                            m
                        }
                        v if v.len() == 9 => Mat4(std::array::from_fn(|i| {
                            std::array::from_fn(|j| {
                                if i < 3 && j < 3 {
                                    v[3 * i + j]
                                } else if i == j {
                                    1.0
                                } else {
                                    0.0
                                }
                            })
                        })),
                        v => {
                            return Err(self.error(
                                c,
                                format!(
                                    "<matrix> value must be 16 (or 9) numbers, found {}",
                                    v.len()
                                ),
                            ))
                        }
                    }
                }
                "lookat" => self.lookat(c)?,
                other => {
                    return Err(self.error(
                        c,
                        format!(
                            "unknown element <{other}> in <transform>: expected translate, \
                             rotate, scale, matrix or lookat"
                        ),
                    ))
                }
            };
            m = step.mul(&m);
        }
        Ok(m)
    }

    pub(super) fn lookat(&self, c: &Elem) -> Result<Mat4> {
        let need = |k: &str| -> Result<Vec3> {
            self.vec3_attr(c, k)?
                .ok_or_else(|| self.error(c, format!("<lookat> needs an '{k}' attribute")))
        };
        let origin = need("origin")?;
        let target = need("target")?;
        let dir = target - origin;
        let len = dir.length();
        if !(len > 0.0 && len.is_finite()) {
            return Err(self.error(c, "<lookat>: origin and target must differ"));
        }
        let dir = dir / len;
        let up = match self.vec3_attr(c, "up")? {
            Some(up) => up,
            None => polygon::basis(dir).0,
        };
        let left = up.cross(dir);
        let l = left.length();
        if !(l > 1e-12 * up.length()) || !l.is_finite() {
            return Err(self.error(
                c,
                "<lookat>: 'up' is zero or parallel to the viewing direction",
            ));
        }
        let left = left / l;
        Ok(Mat4::columns(left, dir.cross(left), dir, origin))
    }
}
