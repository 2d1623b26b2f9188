//! # radiosity
//!
//! Diffuse global illumination by the radiosity method:
//! `b_i = e_i + ρ_i Σ_j F_ij b_j` over flat elements — radiosity `b` and emitted exitance
//! `e` in W/m², reflectance `ρ` in 0..1, form factors `F_ij` dimensionless.
//!
//! The pipeline: a format-neutral [`scene::SceneDesc`] is validated into a
//! [`scene::Scene`] (metres), subdivided into a [`geometry::Mesh`], form factors are
//! computed by a [`formfactor::FormFactor`] method, a [`solve::Solver`] steps to a
//! [`solve::Solution`], and [`render::render`] makes an image in radiance (W/(m² sr)).
//! [`pipeline::solve`] runs the middle of it in one call:
//!
//! ```
//! use radiosity::formfactor::Method;
//! use radiosity::geometry::MeshSettings;
//! use radiosity::pipeline::{solve, Config, Silent};
//!
//! let scene = radiosity::scene::cornell_box();
//! let config = Config {
//!     mesh: MeshSettings::TargetElements(200),
//!     form_factors: Method::Hemicube { resolution: 32, points: 1, near_field: 0.0 },
//!     ..Config::default()
//! };
//! let out = solve(&scene, &config, &Silent)?;
//! // Where the light's 0.79 W (red channel) went: absorbed or out through the open front.
//! let e = out.energy;
//! assert!((e.emitted.0[0] - 0.7885).abs() < 1e-4);
//! assert!(e.relative_error < 1e-2);
//! // Radiosity is never negative.
//! assert!(out.solution.radiosity.iter().all(|b| b.min_channel() >= 0.0));
//! # Ok::<(), radiosity::Error>(())
//! ```
#![deny(missing_docs)]
// `!(x > y)` is used on purpose: it is true for NaN, which must be rejected too.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod accel;
pub mod error;
pub mod formfactor;
pub mod geometry;
pub mod math;
pub mod photometry;
pub mod pipeline;
pub mod render;
pub mod scene;
pub mod solve;
pub mod thermal;
pub mod viewfactor;

pub use error::{Error, ErrorKind, Result, SourceLoc};
pub use math::{Rgb, Vec3};
