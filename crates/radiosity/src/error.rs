//! The library's one error type.

use std::fmt;

/// Where in a source file something was found: a file name and a 1-based line.
#[derive(Clone, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct SourceLoc {
    /// The file (as the user named it), or a preset's name such as `<cornell_box>`.
    pub file: String,
    /// 1-based line number, or 0 where the format has no lines.
    pub line: u32,
}

impl fmt::Display for SourceLoc {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.line > 0 {
            write!(f, "{}:{}", self.file, self.line)
        } else {
            write!(f, "{}", self.file)
        }
    }
}

/// What went wrong.
#[derive(Clone, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum ErrorKind {
    /// A file could not be parsed (syntax, unknown keyword arguments, bad numbers).
    Parse,
    /// The scene is well formed but not valid for radiosity (degenerate faces, NaN
    /// coordinates, reflectance outside [0, 1], no emitter, overlapping surfaces...).
    InvalidScene,
    /// A setting is out of range (zero image size, negative tolerance...).
    InvalidConfig,
    /// The requested work would not fit the memory budget.
    MemoryBudget,
    /// A referenced thing (material, element, camera) does not exist.
    NotFound,
    /// Saved data does not match the scene it is used with, or is corrupt.
    Mismatch,
    /// Reading or writing a stream failed (only from I/O layers; the core does no I/O).
    Io,
}

/// The library's error: a kind, a message, and where in the input it applies.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub struct Error {
    /// What kind of failure this is.
    pub kind: ErrorKind,
    /// Human-readable explanation, complete without the location.
    pub message: String,
    /// Where in the input the problem is, when known.
    pub location: Option<SourceLoc>,
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match &self.location {
            Some(loc) => write!(f, "{loc}: {}", self.message),
            None => write!(f, "{}", self.message),
        }
    }
}

impl Error {
    /// A new error without a location.
    pub fn new(kind: ErrorKind, message: impl Into<String>) -> Error {
        Error {
            kind,
            message: message.into(),
            location: None,
        }
    }
    /// A new error at a source location.
    pub fn at(kind: ErrorKind, location: SourceLoc, message: impl Into<String>) -> Error {
        Error {
            kind,
            message: message.into(),
            location: Some(location),
        }
    }
}

/// The library's result type.
pub type Result<T, E = Error> = std::result::Result<T, E>;
