//! Scenes: the format-neutral description ([`desc`]), validation into an immutable
//! [`Scene`], and presets such as [`presets::cornell_box`].

pub mod desc;
pub use desc::*;
