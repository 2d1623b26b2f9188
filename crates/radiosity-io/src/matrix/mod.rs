//! View factor matrices written to files: dense CSV and NPY, sparse Matrix Market and
//! SciPy NPZ.
//!
//! The writers take a borrowed compressed-row matrix ([`CsrRef`]) built from plain slices,
//! so this module does not depend on the engine's own matrix type. Every writer checks the
//! whole matrix first (structure, finite values) and writes nothing if it is bad, then
//! streams the file: the dense formats one row at a time, never the whole dense matrix in
//! memory, and the sparse ones straight from the slices, never a copy of them.
//!
//! | Format | Kind | Contents |
//! |---|---|---|
//! | `.csv` | dense | `rows` lines of `cols` comma-separated numbers, absent entries `0`; purely numeric, read by `numpy.loadtxt(path, delimiter=",")` |
//! | `.npy` | dense | NumPy format 1.0, dtype `<f8`, C order, shape `(rows, cols)`, read by `numpy.load` |
//! | `.mtx` | sparse | Matrix Market `coordinate real general`, 1-based `i j value` lines in row order, read by `scipy.io.mmread` |
//! | `.npz` | sparse | the five arrays `scipy.sparse.save_npz(path, csr, compressed=False)` stores, read by `scipy.sparse.load_npz` |
//!
//! Who writes what:
//!
//! * NPY headers (version, dtype, shape, padding) are written by the `npyz` crate. The
//!   NPZ arrays are encoded by it too, element by element; the dense NPY's data, which is
//!   only the values' little-endian bytes row after row, goes out a row at a time, more
//!   than twice as fast.
//! * The NPZ archive is written by the `zip` crate: stored entries (no compression), in
//!   streaming mode, so the target need not be seekable (sizes and CRCs follow each entry in
//!   a data descriptor, as ZIP allows). An entry of 4 GiB or more is started with
//!   `large_file(true)`, which gives it ZIP64 sizes; the crate adds ZIP64 offsets and end
//!   records by itself once the archive passes 4 GiB.
//! * CSV and Matrix Market are written here: both are a few lines of text formatting, and
//!   no crate fits better. A CSV crate would add quoting that purely numeric fields never
//!   need, and the Matrix Market writers found (`sprs`, `nalgebra-sparse`) want their own
//!   matrix type with a heavy dependency tree, cannot write our comment lines, and print
//!   `f64` without exponents (`1e-300` as 300 zeros).
//!
//! Numbers in the text formats are written in the shortest form that reads back to the
//! same `f64`, bit for bit: plain decimals (`0.1`, `1`, `123.5`) for magnitudes in
//! [1e-5, 1e16), exponent form (`1e-300`, `2.5e20`) otherwise.
//!
//! Nothing here reads matrices back: the tests read the files with `npyz` and `zip`, and
//! check them with NumPy and SciPy themselves.

mod csv;
mod mtx;
mod numpy;
#[cfg(test)]
mod tests;

use std::fmt::Write as _;
use std::io::{self, Write};
use std::path::Path;

/// A borrowed sparse matrix in compressed rows (CSR).
///
/// Row `r` holds the entries `k` in `indptr[r]..indptr[r + 1]`: column `indices[k]`, value
/// `data[k]`. The writers require `indptr.len() == rows + 1`, `indptr[0] == 0`, `indptr`
/// non-decreasing up to `indptr[rows] == indices.len() == data.len()`, column indices
/// `< cols` and strictly increasing within each row, and finite values.
///
/// For view factors, entry (i, j) is `F_ij` (dimensionless): the fraction of the energy
/// leaving face i that arrives at face j.
#[derive(Clone, Copy, Debug)]
pub struct CsrRef<'a> {
    /// Number of rows.
    pub rows: usize,
    /// Number of columns.
    pub cols: usize,
    /// Row starts: `rows + 1` offsets into `indices` and `data`.
    pub indptr: &'a [usize],
    /// Column index of each stored entry.
    pub indices: &'a [u32],
    /// Value of each stored entry.
    pub data: &'a [f64],
}

/// A matrix file format.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MatrixFormat {
    /// Dense comma-separated values (`.csv`).
    Csv,
    /// Dense NumPy array (`.npy`).
    Npy,
    /// Sparse Matrix Market coordinate file (`.mtx`).
    Mtx,
    /// Sparse SciPy CSR archive (`.npz`).
    Npz,
}

impl MatrixFormat {
    /// The format named by the file extension (`.csv`, `.npy`, `.mtx`, `.npz`, in any
    /// letter case); `None` for any other extension, or none.
    pub fn from_path(p: &Path) -> Option<MatrixFormat> {
        let ext = p.extension()?.to_str()?.to_ascii_lowercase();
        match ext.as_str() {
            "csv" => Some(MatrixFormat::Csv),
            "npy" => Some(MatrixFormat::Npy),
            "mtx" => Some(MatrixFormat::Mtx),
            "npz" => Some(MatrixFormat::Npz),
            _ => None,
        }
    }

    /// True for the sparse formats (MTX and NPZ), whose size grows with the number of
    /// stored entries; false for the dense ones (CSV and NPY), whose size grows with
    /// `rows × cols`.
    pub fn is_sparse(self) -> bool {
        matches!(self, MatrixFormat::Mtx | MatrixFormat::Npz)
    }

    /// Lower-case name, as the file extension: `csv`, `npy`, `mtx` or `npz`.
    pub fn name(self) -> &'static str {
        match self {
            MatrixFormat::Csv => "csv",
            MatrixFormat::Npy => "npy",
            MatrixFormat::Mtx => "mtx",
            MatrixFormat::Npz => "npz",
        }
    }
}

/// Typical length, bytes, of one stored value in the text formats (17 significant digits
/// of a view factor below 1, such as `0.012345678901234567`, are 20 characters).
const TEXT_VALUE_BYTES: u128 = 20;

/// Approximate size, bytes, of the file [`write_matrix`] writes for `m`, so a caller can
/// refuse (say) a 40 GB dense CSV before writing anything.
///
/// Exact for NPY. For NPZ, exact for the five arrays, plus an upper bound for the ZIP
/// records around them (under 150 bytes an entry and 100 at the end, so at most about
/// 850 bytes too many). For CSV, absent entries count 1 byte, stored entries
/// 20 bytes (a typical 17-digit value below 1), plus separators. For MTX, each entry
/// line counts the digits of the largest row and column numbers plus 20 bytes for the
/// value; comment lines are not counted. Only `rows`, `cols` and the entry count
/// (`data.len()`) are used; the matrix is not checked. Saturates at `u64::MAX`.
pub fn estimated_bytes(format: MatrixFormat, m: &CsrRef) -> u64 {
    let rows = m.rows as u128;
    let cols = m.cols as u128;
    let nnz = m.data.len() as u128;
    let cells = rows * cols; // < 2^128
    let total: u128 = match format {
        MatrixFormat::Csv => {
            // Per row: `cols - 1` commas and a newline (just the newline when empty).
            let separators = rows * cols.max(1);
            separators
                .saturating_add(cells.saturating_sub(nnz))
                .saturating_add(nnz * TEXT_VALUE_BYTES)
        }
        MatrixFormat::Npy => numpy::npy_bytes(m),
        MatrixFormat::Mtx => {
            let size_line = format!("{} {} {}\n", m.rows, m.cols, m.data.len()).len() as u128;
            let line = decimal_digits(m.rows) + decimal_digits(m.cols) + 3 + TEXT_VALUE_BYTES;
            mtx::BANNER.len() as u128 + size_line + nnz * line
        }
        MatrixFormat::Npz => numpy::npz_bytes_bound(m),
    };
    u64::try_from(total).unwrap_or(u64::MAX)
}

fn decimal_digits(n: usize) -> u128 {
    n.max(1).ilog10() as u128 + 1
}

/// Write the matrix `m` to `w` in `format`.
///
/// `comment` lines are written where the format has room for them: as `% ` lines after the
/// Matrix Market banner (a string holding newlines gives several lines). CSV stays purely
/// numeric, and NPY/NPZ have no place for comments, so they are left out there.
///
/// Output is buffered internally; `w` need not be buffered, and need not be seekable.
///
/// # Errors
///
/// Before anything is written: [`io::ErrorKind::InvalidInput`] if the compressed rows are
/// malformed (see [`CsrRef`]), the shape does not fit NPZ's int64, or a dense file would
/// pass 2^64 bytes; and
/// [`io::ErrorKind::InvalidData`], naming the (row, column), for a value that is NaN or
/// infinite. After that, any error of `w`.
pub fn write_matrix<W: Write>(
    w: W,
    format: MatrixFormat,
    m: &CsrRef,
    comment: &[String],
) -> io::Result<()> {
    validate(m)?;
    // The dense shape, and the NPZ arrays' dtypes and shapes, before anything is written.
    if !format.is_sparse() && (m.rows as u128 * m.cols as u128).saturating_mul(8) > u64::MAX as u128
    {
        return Err(io::Error::new(
            io::ErrorKind::InvalidInput,
            format!(
                "a dense matrix of {} x {} is too large for a {} file",
                m.rows,
                m.cols,
                format.name()
            ),
        ));
    }
    if format == MatrixFormat::Npz {
        numpy::npz_arrays(m)?;
    }
    let mut w = io::BufWriter::with_capacity(1 << 16, w);
    match format {
        MatrixFormat::Csv => csv::write(&mut w, m)?,
        MatrixFormat::Npy => numpy::write_npy(&mut w, m)?,
        MatrixFormat::Mtx => mtx::write(&mut w, m, comment)?,
        MatrixFormat::Npz => numpy::write_npz(&mut w, m, false)?,
    }
    w.flush()
}

/// Check the compressed-row structure and that every value is finite.
fn validate(m: &CsrRef) -> io::Result<()> {
    let invalid = |msg: String| Err(io::Error::new(io::ErrorKind::InvalidInput, msg));
    let nnz = m.data.len();
    if m.indices.len() != nnz {
        return invalid(format!(
            "sparse matrix has {} column indices but {nnz} values",
            m.indices.len()
        ));
    }
    if Some(m.indptr.len()) != m.rows.checked_add(1) {
        return invalid(format!(
            "sparse matrix with {} rows has {} row offsets, expected rows + 1",
            m.rows,
            m.indptr.len()
        ));
    }
    if m.indptr[0] != 0 || m.indptr[m.rows] != nnz {
        return invalid(format!(
            "sparse matrix row offsets run from {} to {}, expected 0 to {nnz}",
            m.indptr[0], m.indptr[m.rows]
        ));
    }
    for r in 0..m.rows {
        let (start, end) = (m.indptr[r], m.indptr[r + 1]);
        if end < start {
            return invalid(format!(
                "sparse matrix row offsets decrease at row {r} ({start} then {end})"
            ));
        }
        let mut previous: Option<u32> = None;
        for k in start..end {
            let c = m.indices[k];
            if c as usize >= m.cols {
                return invalid(format!(
                    "sparse matrix entry in row {r} has column {c}, but there are {} columns",
                    m.cols
                ));
            }
            if previous.is_some_and(|p| p >= c) {
                return invalid(format!(
                    "sparse matrix columns in row {r} are not strictly increasing ({} then {c})",
                    previous.unwrap_or(0)
                ));
            }
            previous = Some(c);
            let x = m.data[k];
            if !x.is_finite() {
                return Err(io::Error::new(
                    io::ErrorKind::InvalidData,
                    format!(
                        "matrix value at (row {r}, column {c}) (0-based) is {x}; \
                         values must be finite"
                    ),
                ));
            }
        }
    }
    Ok(())
}

/// Append `x` in the shortest form that parses back to the same bits.
fn push_number(out: &mut String, x: f64) {
    let a = x.abs();
    // Writing to a String cannot fail.
    let _ = if a == 0.0 || (1e-5..1e16).contains(&a) {
        write!(out, "{x}")
    } else {
        write!(out, "{x:e}")
    };
}

/// Flush a text buffer once it is this long, bytes.
const TEXT_CHUNK: usize = 1 << 16;
