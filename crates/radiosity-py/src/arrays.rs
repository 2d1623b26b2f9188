//! numpy arrays in and out. Arrays in are checked for shape, dtype and finite values, and
//! every failure is a `ValueError` that names the argument. Arrays out are built once from
//! the library's vectors and handed out read-only (the library's own copy is what later
//! work uses, so writing to an array could not change it).

use crate::errors::argument;
use numpy::{PyArray1, PyArrayMethods, PyReadonlyArray2};
use pyo3::prelude::*;
use radiosity::{Rgb, Vec3};

/// `obj` as a numpy array, its dtype kind (`'f'`, `'i'`, `'u'`, `'b'`, `'O'`...) and shape.
fn as_array<'py>(
    obj: &Bound<'py, PyAny>,
    name: &str,
) -> PyResult<(Bound<'py, PyAny>, char, Vec<usize>)> {
    let np = obj.py().import("numpy")?;
    let a = np
        .call_method1("asarray", (obj,))
        .map_err(|e| argument(name, format!("not an array of numbers ({e})")))?;
    let kind: String = a.getattr("dtype")?.getattr("kind")?.extract()?;
    let shape: Vec<usize> = a.getattr("shape")?.extract()?;
    Ok((a, kind.chars().next().unwrap_or('?'), shape))
}

fn shape_text(shape: &[usize]) -> String {
    let parts: Vec<String> = shape.iter().map(|d| d.to_string()).collect();
    format!("({})", parts.join(", "))
}

/// An (n, C) array of finite real numbers, as rows. `what` says what the columns are, for
/// the error message ("x, y, z in metres").
pub fn float_rows<const C: usize>(
    obj: &Bound<'_, PyAny>,
    name: &str,
    what: &str,
) -> PyResult<Vec<[f64; C]>> {
    let (a, kind, shape) = as_array(obj, name)?;
    if shape.len() != 2 || shape[1] != C {
        return Err(argument(
            name,
            format!(
                "expected shape (n, {C}) ({what}), got {}",
                shape_text(&shape)
            ),
        ));
    }
    if !matches!(kind, 'f' | 'i' | 'u') {
        let dtype: String = a.getattr("dtype")?.str()?.extract()?;
        return Err(argument(
            name,
            format!("expected real numbers, got dtype {dtype}"),
        ));
    }
    let np = obj.py().import("numpy")?;
    let a = np.call_method1("ascontiguousarray", (a, "float64"))?;
    let ro: PyReadonlyArray2<'_, f64> = a.extract()?;
    let flat = ro.as_slice()?;
    let mut rows = Vec::with_capacity(shape[0]);
    for (i, r) in flat.chunks_exact(C).enumerate() {
        if let Some(k) = r.iter().position(|x| !x.is_finite()) {
            return Err(argument(
                name,
                format!(
                    "row {i}, column {k} is {}: every value must be finite",
                    r[k]
                ),
            ));
        }
        let mut row = [0.0; C];
        row.copy_from_slice(r);
        rows.push(row);
    }
    Ok(rows)
}

/// Faces: an (m, 3) or (m, 4) array of integer vertex indices, each below `vertices`.
pub fn faces(obj: &Bound<'_, PyAny>, name: &str, vertices: usize) -> PyResult<Vec<Vec<u32>>> {
    let (a, kind, shape) = as_array(obj, name)?;
    if shape.len() != 2 || !(shape[1] == 3 || shape[1] == 4) {
        return Err(argument(
            name,
            format!(
                "expected shape (m, 3) or (m, 4) (vertex indices of triangles or quads), got {}",
                shape_text(&shape)
            ),
        ));
    }
    if !matches!(kind, 'i' | 'u') {
        let dtype: String = a.getattr("dtype")?.str()?.extract()?;
        return Err(argument(
            name,
            format!("expected integer vertex indices, got dtype {dtype}"),
        ));
    }
    let np = obj.py().import("numpy")?;
    let a = np.call_method1("ascontiguousarray", (a, "int64"))?;
    let ro: PyReadonlyArray2<'_, i64> = a.extract()?;
    let flat = ro.as_slice()?;
    let k = shape[1];
    let mut out = Vec::with_capacity(shape[0]);
    for (i, r) in flat.chunks_exact(k).enumerate() {
        if let Some(&v) = r.iter().find(|&&v| v < 0 || v as u64 >= vertices as u64) {
            return Err(argument(
                name,
                format!(
                    "row {i} refers to vertex {v}, but there are {vertices} vertices (indices \
                     0 to {})",
                    vertices.saturating_sub(1)
                ),
            ));
        }
        out.push(r.iter().map(|&v| v as u32).collect());
    }
    Ok(out)
}

/// A flat vector as a read-only numpy array of `shape` (the vector becomes the array's
/// memory; no copy).
pub fn readonly<'py>(
    py: Python<'py>,
    data: Vec<f64>,
    shape: &[usize],
) -> PyResult<Bound<'py, PyAny>> {
    let a = PyArray1::from_vec(py, data);
    let a = a.reshape(shape.to_vec())?.into_any();
    a.call_method1("setflags", (false,))?;
    Ok(a)
}

/// Per-element RGB values as a read-only (n, 3) array.
pub fn rgb<'py>(py: Python<'py>, values: &[Rgb]) -> PyResult<Bound<'py, PyAny>> {
    readonly(
        py,
        values.iter().flat_map(|v| v.0).collect(),
        &[values.len(), 3],
    )
}

/// Vectors as a read-only (n, 3) array.
pub fn vec3<'py>(py: Python<'py>, values: &[Vec3]) -> PyResult<Bound<'py, PyAny>> {
    readonly(
        py,
        values.iter().flat_map(|v| v.to_array()).collect(),
        &[values.len(), 3],
    )
}

/// Scalars as a read-only (n,) array.
pub fn scalars<'py>(py: Python<'py>, values: Vec<f64>) -> PyResult<Bound<'py, PyAny>> {
    let n = values.len();
    readonly(py, values, &[n])
}

/// An (h, w, 3) float32 array from an image's pixels.
pub fn image<'py>(
    py: Python<'py>,
    image: &radiosity::render::Image,
) -> PyResult<Bound<'py, PyAny>> {
    let flat: Vec<f32> = image
        .pixels
        .iter()
        .flat_map(|p| p.0.map(|c| c as f32))
        .collect();
    Ok(PyArray1::from_vec(py, flat)
        .reshape([image.height, image.width, 3])?
        .into_any())
}
