//! Python exceptions: the library's errors become `RadiosityError` (a `ValueError`) with
//! the message the command line prints; bad arguments are `ValueError`s that name the
//! argument; files that are not there are `FileNotFoundError` (any other failure to read
//! one is the matching `OSError`).

use pyo3::exceptions::{PyOSError, PyUserWarning, PyValueError};
use pyo3::prelude::*;
use std::fmt::Display;

pyo3::create_exception!(
    radiosity,
    RadiosityError,
    PyValueError,
    "Bad input to the engine: a scene file that does not parse, a scene that is not valid \
     for radiosity, a setting out of range. The message is the command line's, with the \
     file and line where there is one."
);

pyo3::create_exception!(
    radiosity,
    RadiosityWarning,
    PyUserWarning,
    "Something in the input the engine worked around (an ignored keyword, a clamped \
     reflectance, a split polygon); the scene's `warnings` lists them too."
);

/// A library error as `RadiosityError`, its message as the command line shows it.
pub fn lib(e: radiosity::Error) -> PyErr {
    RadiosityError::new_err(e.to_string())
}

/// `RadiosityError` with this message.
pub fn message(m: impl Into<String>) -> PyErr {
    RadiosityError::new_err(m.into())
}

/// A `ValueError` about the argument `name`: "name: what is wrong".
pub fn argument(name: &str, what: impl Display) -> PyErr {
    PyValueError::new_err(format!("{name}: {what}"))
}

/// An `OSError` for `path` from an I/O error: `FileNotFoundError` when the file is not
/// there, `PermissionError` when it may not be read, and so on (Python picks the subclass
/// from the error number).
pub fn io(path: &std::path::Path, e: &std::io::Error) -> PyErr {
    let errno = e.raw_os_error().unwrap_or(match e.kind() {
        std::io::ErrorKind::NotFound => 2,
        std::io::ErrorKind::PermissionDenied => 13,
        _ => 5,
    });
    let text = match e.kind() {
        std::io::ErrorKind::NotFound => "No such file or directory".to_string(),
        _ => e.to_string(),
    };
    PyOSError::new_err((errno, text, path.display().to_string()))
}
