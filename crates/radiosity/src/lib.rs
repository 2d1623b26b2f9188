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
//! use radiosity::geometry::MeshSettings;
//! use radiosity::pipeline::{solve, Config, Silent};
//!
//! let scene = radiosity::scene::cornell_box();
//! let config = Config {
//!     mesh: MeshSettings::TargetElements(200),
//!     ..Config::default()
//! };
//! let out = solve(&scene, &config, &Silent)?;
//! assert!((out.energy.emitted.0[0] - 0.7885).abs() < 1e-4); // W, red channel
//! // The physics self-check: the box is open at the front, and by rays independent of the
//! // form factors over 20 % of the light leaves through it; the form factors deliver
//! // what the rays see to within 1 % of the emitted power, and no row exceeds 1.
//! let c = &out.self_check;
//! assert!(!c.closed && c.escaped_fraction_by_rays[0] > 0.2);
//! assert!(c.closure_error.iter().all(|e| e.abs() < 1e-2));
//! assert!(c.row_sum_max <= 1.0 + 1e-6);
//! // Radiosity is never negative.
//! assert!(out.solution.radiosity.iter().all(|b| b.min_channel() >= 0.0));
//! # Ok::<(), radiosity::Error>(())
//! ```
#![deny(missing_docs)]
// `!(x > y)` is used on purpose: it is true for NaN, which must be rejected too.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod accel;
pub mod defaults;
pub mod distribute;
pub mod error;
pub mod formfactor;
pub mod geometry;
pub mod math;
pub mod photometry;
pub mod pipeline;
pub mod render;
pub mod scene;
pub mod selfcheck;
pub mod solve;
pub mod thermal;
pub mod viewfactor;

pub use error::{Error, ErrorKind, Result, SourceLoc};
pub use math::{Rgb, Vec3};
