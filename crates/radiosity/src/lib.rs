//! # radiosity
//!
//! Diffuse global illumination by the radiosity method:
//! `b_i = e_i + ρ_i Σ_j F_ij b_j` over flat elements.
#![deny(missing_docs)]
// `!(x > y)` is used on purpose: it is true for NaN, which must be rejected too.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod accel;
pub mod error;
pub mod formfactor;
pub mod geometry;
pub mod math;
pub mod pipeline;
pub mod render;
pub mod scene;
pub mod solve;

pub use error::{Error, ErrorKind, Result, SourceLoc};
pub use math::{Rgb, Vec3};
