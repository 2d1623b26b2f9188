//! Ray queries over a scene: a BVH and visibility tests.

pub mod bvh;
pub use bvh::*;
pub mod raster;
