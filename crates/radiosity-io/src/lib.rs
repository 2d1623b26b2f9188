//! File formats for the radiosity engine: Wavefront OBJ + MTL scene input, with errors and
//! warnings that name the file and line they come from.
#![deny(missing_docs)]

pub mod gltf;
pub mod image;
pub mod mitsuba;
pub mod obj;
pub mod report;
pub mod scene_file;
pub mod solution;
