//! View factor matrices written to files — dense CSV and NPY, sparse Matrix Market and
//! SciPy NPZ — and read back.
//!
//! The writers take a borrowed compressed-row matrix ([`CsrRef`]) built from plain slices,
//! so this module does not depend on the engine's own matrix type. Every writer checks the
//! whole matrix first (structure, finite values) and writes nothing if it is bad, then
//! streams the file (the dense formats one row at a time, never the whole dense matrix in
//! memory).
//!
//! | Format | Kind | Contents |
//! |---|---|---|
//! | `.csv` | dense | `rows` lines of `cols` comma-separated numbers, absent entries `0`; purely numeric, read by `numpy.loadtxt(path, delimiter=",")` |
//! | `.npy` | dense | NumPy format 1.0, dtype `<f8`, C order, shape `(rows, cols)`, read by `numpy.load` |
//! | `.mtx` | sparse | Matrix Market `coordinate real general`, 1-based `i j value` lines in row order, read by `scipy.io.mmread` |
//! | `.npz` | sparse | what `scipy.sparse.save_npz(path, csr, compressed=False)` writes, read by `scipy.sparse.load_npz` |
//!
//! Numbers in the text formats are written in the shortest form that reads back to the
//! same `f64`, bit for bit: plain decimals (`0.1`, `1`, `123.5`) for magnitudes in
//! [1e-5, 1e16), exponent form (`1e-300`, `2.5e20`) otherwise.
//!
//! The NPZ writer supports ZIP64: entries of 4 GiB or more, and archives whose entries or
//! central directory start at or beyond 4 GiB, get ZIP64 extra fields and end records.
//!
//! The readers ([`read_csv`], [`read_npy`], [`read_mtx`], [`read_npz`]) read back the
//! files written here (into a [`Dense`] matrix, for tests and checks on small matrices).
//! They are not general NumPy or Matrix Market parsers, but they reject anything else —
//! truncated or corrupted files included — with an error message, and never panic.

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
/// Exact for NPY and NPZ. For CSV, absent entries count 1 byte, stored entries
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
        MatrixFormat::Npy => cells
            .saturating_mul(8)
            .saturating_add(npy_header("<f8", &[m.rows, m.cols]).len() as u128),
        MatrixFormat::Mtx => {
            let size_line = format!("{} {} {}\n", m.rows, m.cols, m.data.len()).len() as u128;
            let line = decimal_digits(m.rows) + decimal_digits(m.cols) + 3 + TEXT_VALUE_BYTES;
            MTX_BANNER.len() as u128 + size_line + nnz * line
        }
        MatrixFormat::Npz => match npz_entries(m) {
            Ok(entries) => npz_layout(&entries, false).total as u128,
            // Only for shapes that do not fit NumPy's int64; nothing would be written.
            Err(_) => u128::MAX,
        },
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
/// malformed (see [`CsrRef`]), or the shape does not fit NPZ's int64; and
/// [`io::ErrorKind::InvalidData`], naming the (row, column), for a value that is NaN or
/// infinite. After that, any error of `w`.
pub fn write_matrix<W: Write>(
    w: W,
    format: MatrixFormat,
    m: &CsrRef,
    comment: &[String],
) -> io::Result<()> {
    validate(m)?;
    // Build the NPZ entries (the index conversions) before writing anything too.
    let npz = match format {
        MatrixFormat::Npz => Some(npz_entries(m)?),
        _ => None,
    };
    let mut w = io::BufWriter::with_capacity(1 << 16, w);
    match format {
        MatrixFormat::Csv => write_csv(&mut w, m)?,
        MatrixFormat::Npy => write_npy(&mut w, m)?,
        MatrixFormat::Mtx => write_mtx(&mut w, m, comment)?,
        MatrixFormat::Npz => write_zip(&mut w, &npz.unwrap_or_default(), false)?,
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

fn write_csv(w: &mut impl Write, m: &CsrRef) -> io::Result<()> {
    let mut line = String::with_capacity(TEXT_CHUNK + 64);
    for r in 0..m.rows {
        let (mut k, end) = (m.indptr[r], m.indptr[r + 1]);
        for c in 0..m.cols {
            if c > 0 {
                line.push(',');
            }
            if k < end && m.indices[k] as usize == c {
                push_number(&mut line, m.data[k]);
                k += 1;
            } else {
                line.push('0');
            }
            if line.len() >= TEXT_CHUNK {
                w.write_all(line.as_bytes())?;
                line.clear();
            }
        }
        line.push('\n');
        w.write_all(line.as_bytes())?;
        line.clear();
    }
    Ok(())
}

/// Columns of a dense NPY row written at a time.
const NPY_BLOCK: usize = 8192;

fn write_npy(w: &mut impl Write, m: &CsrRef) -> io::Result<()> {
    w.write_all(&npy_header("<f8", &[m.rows, m.cols]))?;
    let mut block = vec![0u8; NPY_BLOCK.min(m.cols) * 8];
    for r in 0..m.rows {
        let (mut k, end) = (m.indptr[r], m.indptr[r + 1]);
        let mut c0 = 0;
        while c0 < m.cols {
            let n = NPY_BLOCK.min(m.cols - c0);
            let buf = &mut block[..n * 8];
            buf.fill(0);
            while k < end && (m.indices[k] as usize) < c0 + n {
                let at = (m.indices[k] as usize - c0) * 8;
                buf[at..at + 8].copy_from_slice(&m.data[k].to_le_bytes());
                k += 1;
            }
            w.write_all(buf)?;
            c0 += n;
        }
    }
    Ok(())
}

const MTX_BANNER: &str = "%%MatrixMarket matrix coordinate real general\n";

fn write_mtx(w: &mut impl Write, m: &CsrRef, comment: &[String]) -> io::Result<()> {
    let mut text = String::with_capacity(TEXT_CHUNK + 128);
    text.push_str(MTX_BANNER);
    for line in comment.iter().flat_map(|c| c.lines()) {
        let line = line.trim_end();
        if line.is_empty() {
            text.push_str("%\n");
        } else {
            let _ = writeln!(text, "% {line}");
        }
    }
    let _ = writeln!(text, "{} {} {}", m.rows, m.cols, m.data.len());
    for r in 0..m.rows {
        for k in m.indptr[r]..m.indptr[r + 1] {
            let _ = write!(text, "{} {} ", r + 1, m.indices[k] as u64 + 1);
            push_number(&mut text, m.data[k]);
            text.push('\n');
            if text.len() >= TEXT_CHUNK {
                w.write_all(text.as_bytes())?;
                text.clear();
            }
        }
    }
    w.write_all(text.as_bytes())
}

/// NumPy format 1.0 header for a C-order array, exactly as `numpy.save` writes it: the
/// dict with sorted keys, spare spaces for the first axis to grow to 21 digits, and space
/// padding up to a `\n` that makes the whole header a multiple of 64 bytes.
fn npy_header(descr: &str, shape: &[usize]) -> Vec<u8> {
    let shape_text = match shape {
        [] => "()".to_string(),
        [n] => format!("({n},)"),
        _ => {
            let parts: Vec<String> = shape.iter().map(|n| n.to_string()).collect();
            format!("({})", parts.join(", "))
        }
    };
    let mut dict =
        format!("{{'descr': '{descr}', 'fortran_order': False, 'shape': {shape_text}, }}");
    if let Some(first) = shape.first() {
        let digits = first.to_string().len();
        dict.push_str(&" ".repeat(21usize.saturating_sub(digits)));
    }
    // Magic (6), version (2), header length (2), dict, padding, newline.
    let unpadded = 10 + dict.len() + 1;
    let pad = 64 - unpadded % 64;
    let header_len = dict.len() + pad + 1;
    let mut out = Vec::with_capacity(10 + header_len);
    out.extend_from_slice(b"\x93NUMPY\x01\x00");
    // At most two axes are written here, so the header is a few hundred bytes.
    out.extend_from_slice(&(header_len as u16).to_le_bytes());
    out.extend_from_slice(dict.as_bytes());
    out.resize(out.len() + pad, b' ');
    out.push(b'\n');
    out
}

/// The payload of one NPZ entry after its NPY header.
enum Body<'a> {
    /// Column indices as int32.
    U32AsI32(&'a [u32]),
    /// Column indices as int64.
    U32AsI64(&'a [u32]),
    /// Row offsets as int32.
    UsizeAsI32(&'a [usize]),
    /// Row offsets as int64.
    UsizeAsI64(&'a [usize]),
    /// float64 values.
    F64(&'a [f64]),
    /// Literal bytes.
    Bytes(Vec<u8>),
}

impl Body<'_> {
    fn len(&self) -> u64 {
        match self {
            Body::U32AsI32(v) => v.len() as u64 * 4,
            Body::U32AsI64(v) => v.len() as u64 * 8,
            Body::UsizeAsI32(v) => v.len() as u64 * 4,
            Body::UsizeAsI64(v) => v.len() as u64 * 8,
            Body::F64(v) => v.len() as u64 * 8,
            Body::Bytes(v) => v.len() as u64,
        }
    }

    /// Hand the little-endian bytes to `f`, a chunk at a time.
    fn emit(&self, f: &mut dyn FnMut(&[u8]) -> io::Result<()>) -> io::Result<()> {
        const CHUNK: usize = 4096;
        let mut buf = Vec::with_capacity(CHUNK * 8);
        macro_rules! chunked {
            ($v:expr, $conv:expr) => {
                for chunk in $v.chunks(CHUNK) {
                    buf.clear();
                    for &x in chunk {
                        buf.extend_from_slice(&$conv(x).to_le_bytes());
                    }
                    f(&buf)?;
                }
            };
        }
        // The conversions cannot truncate: npz_entries picks int32 only when every value
        // fits, and usize/u32 values fit int64.
        match self {
            Body::U32AsI32(v) => chunked!(v, |x: u32| x as i32),
            Body::U32AsI64(v) => chunked!(v, |x: u32| x as i64),
            Body::UsizeAsI32(v) => chunked!(v, |x: usize| x as i32),
            Body::UsizeAsI64(v) => chunked!(v, |x: usize| x as i64),
            Body::F64(v) => chunked!(v, |x: f64| x),
            Body::Bytes(v) => f(v)?,
        }
        Ok(())
    }
}

/// One file of the ZIP archive: name, NPY header, payload.
struct NpzEntry<'a> {
    name: &'static str,
    header: Vec<u8>,
    body: Body<'a>,
}

impl NpzEntry<'_> {
    fn size(&self) -> u64 {
        self.header.len() as u64 + self.body.len()
    }

    fn crc(&self) -> u32 {
        let mut h = crc32fast::Hasher::new();
        h.update(&self.header);
        // Feeding a hasher cannot fail.
        let _ = self.body.emit(&mut |b| {
            h.update(b);
            Ok(())
        });
        h.finalize()
    }
}

/// The five arrays of `scipy.sparse.save_npz` for a CSR matrix, in its order.
fn npz_entries<'a>(m: &CsrRef<'a>) -> io::Result<Vec<NpzEntry<'a>>> {
    let nnz = m.data.len();
    let (rows, cols) = match (i64::try_from(m.rows), i64::try_from(m.cols)) {
        (Ok(r), Ok(c)) => (r, c),
        _ => {
            return Err(io::Error::new(
                io::ErrorKind::InvalidInput,
                format!(
                    "matrix shape {} x {} does not fit the int64 shape of an npz file",
                    m.rows, m.cols
                ),
            ))
        }
    };
    // SciPy's rule: int32 indices when the largest index and the entry count fit.
    let small = i32::MAX as usize;
    let (indices, indices_descr) = if m.cols <= small + 1 && nnz <= small {
        (Body::U32AsI32(m.indices), "<i4")
    } else {
        (Body::U32AsI64(m.indices), "<i8")
    };
    let (indptr, indptr_descr) = if nnz <= small {
        (Body::UsizeAsI32(m.indptr), "<i4")
    } else {
        (Body::UsizeAsI64(m.indptr), "<i8")
    };
    let shape_bytes: Vec<u8> = [rows, cols].iter().flat_map(|x| x.to_le_bytes()).collect();
    Ok(vec![
        NpzEntry {
            name: "indices.npy",
            header: npy_header(indices_descr, &[nnz]),
            body: indices,
        },
        NpzEntry {
            name: "indptr.npy",
            header: npy_header(indptr_descr, &[m.indptr.len()]),
            body: indptr,
        },
        NpzEntry {
            name: "format.npy",
            header: npy_header("|S3", &[]),
            body: Body::Bytes(b"csr".to_vec()),
        },
        NpzEntry {
            name: "shape.npy",
            header: npy_header("<i8", &[2]),
            body: Body::Bytes(shape_bytes),
        },
        NpzEntry {
            name: "data.npy",
            header: npy_header("<f8", &[nnz]),
            body: Body::F64(m.data),
        },
    ])
}

const LOCAL_SIG: u32 = 0x0403_4b50;
const CENTRAL_SIG: u32 = 0x0201_4b50;
const EOCD_SIG: u32 = 0x0605_4b50;
const EOCD64_SIG: u32 = 0x0606_4b50;
const LOCATOR_SIG: u32 = 0x0706_4b50;
/// A 32-bit ZIP field at or above this value is moved to the ZIP64 extra field.
const U32_MARK: u64 = 0xFFFF_FFFF;
/// MS-DOS date of 1980-01-01 (time 00:00:00), the earliest ZIP can hold.
const DOS_DATE: u16 = (1 << 5) | 1;

/// Where each entry and the central directory go.
struct ZipLayout {
    /// Offset of each local header, bytes.
    offsets: Vec<u64>,
    /// Whether each entry's sizes need ZIP64.
    big: Vec<bool>,
    /// Whether each entry's local header offset needs ZIP64.
    offset64: Vec<bool>,
    central_offset: u64,
    central_size: u64,
    /// Whether the end records need ZIP64.
    end64: bool,
    /// Size of the whole archive, bytes.
    total: u64,
}

/// Lay out stored entries given as (name length, size), bytes. With `force_zip64`, every
/// field that can go in ZIP64 records does (to test that path on small archives).
fn zip_layout(entries: &[(usize, u64)], force_zip64: bool) -> ZipLayout {
    let (mut offsets, mut big, mut offset64) = (Vec::new(), Vec::new(), Vec::new());
    let mut at = 0u64;
    let mut central_size = 0u64;
    for &(name_len, size) in entries {
        let b = force_zip64 || size >= U32_MARK;
        let o = force_zip64 || at >= U32_MARK;
        offsets.push(at);
        big.push(b);
        offset64.push(o);
        at += 30 + name_len as u64 + if b { 20 } else { 0 } + size;
        let extra = 8 * (2 * b as u64 + o as u64);
        central_size += 46 + name_len as u64 + if extra > 0 { 4 + extra } else { 0 };
    }
    let central_offset = at;
    let end64 = force_zip64
        || central_offset >= U32_MARK
        || central_size >= U32_MARK
        || entries.len() >= 0xFFFF;
    let total = central_offset + central_size + if end64 { 56 + 20 } else { 0 } + 22;
    ZipLayout {
        offsets,
        big,
        offset64,
        central_offset,
        central_size,
        end64,
        total,
    }
}

fn npz_layout(entries: &[NpzEntry], force_zip64: bool) -> ZipLayout {
    let sizes: Vec<(usize, u64)> = entries.iter().map(|e| (e.name.len(), e.size())).collect();
    zip_layout(&sizes, force_zip64)
}

fn put16(out: &mut Vec<u8>, x: u16) {
    out.extend_from_slice(&x.to_le_bytes());
}

fn put32(out: &mut Vec<u8>, x: u32) {
    out.extend_from_slice(&x.to_le_bytes());
}

fn put64(out: &mut Vec<u8>, x: u64) {
    out.extend_from_slice(&x.to_le_bytes());
}

/// A ZIP field of 32 bits, or the ZIP64 marker.
fn field32(x: u64, zip64: bool) -> u32 {
    if zip64 {
        U32_MARK as u32
    } else {
        x as u32
    }
}

/// Write a ZIP archive of stored (uncompressed) entries, with sizes and CRCs computed up
/// front so that `w` need not seek.
fn write_zip(w: &mut impl Write, entries: &[NpzEntry], force_zip64: bool) -> io::Result<()> {
    let layout = npz_layout(entries, force_zip64);
    let crcs: Vec<u32> = entries.iter().map(NpzEntry::crc).collect();
    let version = |zip64: bool| if zip64 { 45u16 } else { 20u16 };
    for (i, e) in entries.iter().enumerate() {
        let (size, big) = (e.size(), layout.big[i]);
        let mut h = Vec::with_capacity(64);
        put32(&mut h, LOCAL_SIG);
        put16(&mut h, version(big));
        put16(&mut h, 0); // flags
        put16(&mut h, 0); // stored
        put16(&mut h, 0); // time
        put16(&mut h, DOS_DATE);
        put32(&mut h, crcs[i]);
        put32(&mut h, field32(size, big));
        put32(&mut h, field32(size, big));
        put16(&mut h, e.name.len() as u16);
        put16(&mut h, if big { 20 } else { 0 });
        h.extend_from_slice(e.name.as_bytes());
        if big {
            put16(&mut h, 1);
            put16(&mut h, 16);
            put64(&mut h, size);
            put64(&mut h, size);
        }
        w.write_all(&h)?;
        w.write_all(&e.header)?;
        e.body.emit(&mut |b| w.write_all(b))?;
    }
    let mut c = Vec::new();
    for (i, e) in entries.iter().enumerate() {
        let (size, big, offset) = (e.size(), layout.big[i], layout.offsets[i]);
        let offset64 = layout.offset64[i];
        let mut extra = Vec::new();
        if big {
            put64(&mut extra, size);
            put64(&mut extra, size);
        }
        if offset64 {
            put64(&mut extra, offset);
        }
        put32(&mut c, CENTRAL_SIG);
        put16(&mut c, (3 << 8) | version(big || offset64)); // made by: Unix
        put16(&mut c, version(big || offset64));
        put16(&mut c, 0); // flags
        put16(&mut c, 0); // stored
        put16(&mut c, 0); // time
        put16(&mut c, DOS_DATE);
        put32(&mut c, crcs[i]);
        put32(&mut c, field32(size, big));
        put32(&mut c, field32(size, big));
        put16(&mut c, e.name.len() as u16);
        put16(
            &mut c,
            if extra.is_empty() {
                0
            } else {
                4 + extra.len() as u16
            },
        );
        put16(&mut c, 0); // comment length
        put16(&mut c, 0); // disk number
        put16(&mut c, 0); // internal attributes
        put32(&mut c, 0o100644 << 16); // external attributes: regular file, rw-r--r--
        put32(&mut c, field32(offset, offset64));
        c.extend_from_slice(e.name.as_bytes());
        if !extra.is_empty() {
            put16(&mut c, 1);
            put16(&mut c, extra.len() as u16);
            c.extend_from_slice(&extra);
        }
    }
    debug_assert_eq!(c.len() as u64, layout.central_size);
    let count = entries.len() as u64;
    if layout.end64 {
        let record_offset = layout.central_offset + layout.central_size;
        put32(&mut c, EOCD64_SIG);
        put64(&mut c, 44); // size of the rest of this record
        put16(&mut c, (3 << 8) | 45);
        put16(&mut c, 45);
        put32(&mut c, 0); // this disk
        put32(&mut c, 0); // disk of the central directory
        put64(&mut c, count);
        put64(&mut c, count);
        put64(&mut c, layout.central_size);
        put64(&mut c, layout.central_offset);
        put32(&mut c, LOCATOR_SIG);
        put32(&mut c, 0); // disk of the ZIP64 end record
        put64(&mut c, record_offset);
        put32(&mut c, 1); // number of disks
    }
    let end64 = layout.end64;
    let count16 = if end64 || count >= 0xFFFF {
        0xFFFF
    } else {
        count as u16
    };
    put32(&mut c, EOCD_SIG);
    put16(&mut c, 0); // this disk
    put16(&mut c, 0); // disk of the central directory
    put16(&mut c, count16);
    put16(&mut c, count16);
    put32(&mut c, field32(layout.central_size, end64));
    put32(&mut c, field32(layout.central_offset, end64));
    put16(&mut c, 0); // comment length
    w.write_all(&c)
}

// ---------------------------------------------------------------------------------------
// Readers
// ---------------------------------------------------------------------------------------

/// A dense matrix read back.
#[derive(Clone, Debug, PartialEq)]
pub struct Dense {
    /// Number of rows.
    pub rows: usize,
    /// Number of columns.
    pub cols: usize,
    /// The `rows × cols` values, row after row.
    pub values: Vec<f64>,
}

/// Largest `rows × cols` that [`read_mtx`] and [`read_npz`] expand to a dense matrix
/// (2^28 values, 2 GiB): their files can name a huge shape in a few bytes.
pub const MAX_DENSE_READ: usize = 1 << 28;

fn dense_zeros(rows: usize, cols: usize) -> Result<Vec<f64>, String> {
    match rows.checked_mul(cols) {
        Some(n) if n <= MAX_DENSE_READ => Ok(vec![0.0; n]),
        _ => Err(format!(
            "matrix of {rows} x {cols} is too large to read back as a dense matrix"
        )),
    }
}

/// Read a dense CSV file as written by [`write_matrix`]: lines of comma-separated finite
/// numbers, all lines the same length, each ending in a newline (LF or CRLF).
///
/// An empty line is a row with no columns; empty text is a 0 × 0 matrix (so a matrix
/// with no rows reads back with no columns either).
///
/// # Errors
///
/// A message, naming the line, for a missing final newline (a truncated file), a field
/// that is not a finite number, or rows of different lengths.
pub fn read_csv(text: &str) -> Result<Dense, String> {
    if !text.is_empty() && !text.ends_with('\n') {
        return Err("CSV does not end with a newline (truncated?)".to_string());
    }
    let mut cols = None;
    let mut rows = 0;
    let mut values = Vec::new();
    for (n, line) in text.lines().enumerate() {
        let before = values.len();
        if !line.trim().is_empty() {
            for field in line.split(',') {
                values
                    .push(parse_finite(field.trim()).map_err(|e| format!("line {}: {e}", n + 1))?);
            }
        }
        let k = values.len() - before;
        match cols {
            None => cols = Some(k),
            Some(c) if c != k => {
                return Err(format!("line {}: {k} values, but line 1 has {c}", n + 1));
            }
            Some(_) => {}
        }
        rows += 1;
    }
    Ok(Dense {
        rows,
        cols: cols.unwrap_or(0),
        values,
    })
}

fn parse_finite(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(x) if x.is_finite() => Ok(x),
        Ok(_) => Err(format!("value {s:?} is not finite")),
        Err(_) => Err(format!("{s:?} is not a number")),
    }
}

/// Read a Matrix Market file as written by [`write_matrix`] into a dense matrix: the
/// banner `%%MatrixMarket matrix coordinate real general` (keywords in any letter case),
/// `%` comment lines, the line `rows cols entries`, then that many 1-based
/// `row column value` lines in any order, and a final newline. Absent entries are 0.
///
/// # Errors
///
/// A message, naming the line, for a missing or different banner, a missing size line,
/// malformed or out-of-range entries, a value that is not finite, an entry given twice,
/// fewer or more entries than announced, a missing final newline (a truncated file), or
/// a shape above [`MAX_DENSE_READ`] values.
pub fn read_mtx(text: &str) -> Result<Dense, String> {
    if !text.ends_with('\n') {
        return Err("Matrix Market file does not end with a newline (truncated?)".to_string());
    }
    let mut lines = text.lines().enumerate().map(|(n, l)| (n + 1, l));
    let banner: Vec<String> = match lines.next() {
        Some((_, l)) => l.split_whitespace().map(str::to_ascii_lowercase).collect(),
        None => Vec::new(),
    };
    if banner != ["%%matrixmarket", "matrix", "coordinate", "real", "general"] {
        return Err(
            "line 1: expected \"%%MatrixMarket matrix coordinate real general\"".to_string(),
        );
    }
    let (size_line, size) = loop {
        match lines.next() {
            None => return Err("Matrix Market file has no size line".to_string()),
            Some((_, l)) if l.trim().is_empty() || l.starts_with('%') => continue,
            Some((n, l)) => break (n, l),
        }
    };
    let numbers: Vec<Option<usize>> = size.split_whitespace().map(|t| t.parse().ok()).collect();
    let (rows, cols, nnz) = match numbers[..] {
        [Some(r), Some(c), Some(k)] => (r, c, k),
        _ => {
            return Err(format!(
                "line {size_line}: expected \"rows columns entries\", found {size:?}"
            ))
        }
    };
    let mut values = dense_zeros(rows, cols)?;
    let mut seen = vec![false; values.len()];
    let mut count = 0usize;
    for (n, l) in lines {
        let fields: Vec<&str> = l.split_whitespace().collect();
        if fields.is_empty() {
            continue;
        }
        let bad = |what: &str| Err(format!("line {n}: {what}, found {l:?}"));
        if fields.len() != 3 {
            return bad("expected \"row column value\"");
        }
        let (i, j) = match (fields[0].parse::<usize>(), fields[1].parse::<usize>()) {
            (Ok(i), Ok(j)) if (1..=rows).contains(&i) && (1..=cols).contains(&j) => (i, j),
            _ => {
                return bad(&format!(
                    "row and column must be in 1..={rows} and 1..={cols}"
                ))
            }
        };
        let x = parse_finite(fields[2]).map_err(|e| format!("line {n}: {e}"))?;
        if count == nnz {
            return Err(format!("line {n}: more than the {nnz} entries announced"));
        }
        let at = (i - 1) * cols + (j - 1);
        if seen[at] {
            return bad(&format!("entry ({i}, {j}) given twice"));
        }
        seen[at] = true;
        values[at] = x;
        count += 1;
    }
    if count != nnz {
        return Err(format!(
            "Matrix Market file has {count} entries, but line {size_line} announces {nnz}"
        ));
    }
    Ok(Dense { rows, cols, values })
}

/// A parsed NPY array: header fields and the raw little-endian data.
struct Npy<'a> {
    descr: String,
    fortran_order: bool,
    shape: Vec<usize>,
    data: &'a [u8],
}

fn slice_at(b: &[u8], at: usize, len: usize) -> Result<&[u8], String> {
    at.checked_add(len)
        .and_then(|end| b.get(at..end))
        .ok_or_else(|| format!("unexpected end of data at byte {at}"))
}

fn u16_at(b: &[u8], at: usize) -> Result<u16, String> {
    let s = slice_at(b, at, 2)?;
    Ok(u16::from_le_bytes([s[0], s[1]]))
}

fn u32_at(b: &[u8], at: usize) -> Result<u32, String> {
    let s = slice_at(b, at, 4)?;
    Ok(u32::from_le_bytes([s[0], s[1], s[2], s[3]]))
}

fn u64_at(b: &[u8], at: usize) -> Result<u64, String> {
    let s = slice_at(b, at, 8)?;
    let mut a = [0u8; 8];
    a.copy_from_slice(s);
    Ok(u64::from_le_bytes(a))
}

/// Bytes per element of the dtypes written here.
fn itemsize(descr: &str) -> Option<usize> {
    match descr {
        "<f8" | "<i8" => Some(8),
        "<i4" => Some(4),
        _ => descr.strip_prefix("|S")?.parse().ok().filter(|&n| n > 0),
    }
}

fn parse_npy(bytes: &[u8]) -> Result<Npy<'_>, String> {
    if !bytes.starts_with(b"\x93NUMPY") {
        return Err("not an NPY file (no \\x93NUMPY magic)".to_string());
    }
    let major = *bytes.get(6).ok_or("NPY file truncated in its version")?;
    let (header_len, start) = match major {
        1 => (u16_at(bytes, 8)? as usize, 10),
        2 | 3 => (u32_at(bytes, 8)? as usize, 12),
        _ => return Err(format!("unsupported NPY format version {major}")),
    };
    let header = slice_at(bytes, start, header_len).map_err(|_| "NPY header truncated")?;
    let header = std::str::from_utf8(header).map_err(|_| "NPY header is not text")?;
    if !header.ends_with('\n') {
        return Err("NPY header does not end with a newline".to_string());
    }
    let (descr, fortran_order, shape) = parse_npy_dict(header)?;
    let size = itemsize(&descr).ok_or_else(|| format!("unsupported NPY dtype {descr:?}"))?;
    let expected = shape
        .iter()
        .try_fold(size, |acc, &n| acc.checked_mul(n))
        .ok_or("NPY shape too large")?;
    let data = &bytes[start + header_len..];
    if data.len() != expected {
        return Err(format!(
            "NPY data has {} bytes, but shape {shape:?} of {descr} needs {expected}",
            data.len()
        ));
    }
    Ok(Npy {
        descr,
        fortran_order,
        shape,
        data,
    })
}

/// A cursor over the header dict text.
struct DictParser<'a> {
    s: &'a [u8],
    at: usize,
}

impl DictParser<'_> {
    fn skip_ws(&mut self) {
        while self.s.get(self.at).is_some_and(|c| c.is_ascii_whitespace()) {
            self.at += 1;
        }
    }

    fn peek(&mut self) -> Option<u8> {
        self.skip_ws();
        self.s.get(self.at).copied()
    }

    fn eat(&mut self, c: u8) -> bool {
        if self.peek() == Some(c) {
            self.at += 1;
            true
        } else {
            false
        }
    }

    fn expect(&mut self, c: u8) -> Result<(), String> {
        if self.eat(c) {
            Ok(())
        } else {
            Err(format!(
                "NPY header: expected '{}' at byte {}",
                c as char, self.at
            ))
        }
    }

    fn string(&mut self) -> Result<String, String> {
        let quote = match self.peek() {
            Some(q @ (b'\'' | b'"')) => q,
            _ => return Err(format!("NPY header: expected a string at byte {}", self.at)),
        };
        let start = self.at + 1;
        let len = self.s[start..]
            .iter()
            .position(|&c| c == quote)
            .ok_or("NPY header: unterminated string")?;
        self.at = start + len + 1;
        Ok(String::from_utf8_lossy(&self.s[start..start + len]).into_owned())
    }

    fn word(&mut self) -> &[u8] {
        self.skip_ws();
        let start = self.at;
        while self
            .s
            .get(self.at)
            .is_some_and(|c| c.is_ascii_alphanumeric())
        {
            self.at += 1;
        }
        &self.s[start..self.at]
    }
}

/// Parse `{'descr': ..., 'fortran_order': ..., 'shape': (...), }`.
fn parse_npy_dict(header: &str) -> Result<(String, bool, Vec<usize>), String> {
    let mut p = DictParser {
        s: header.as_bytes(),
        at: 0,
    };
    let (mut descr, mut fortran, mut shape) = (None, None, None);
    p.expect(b'{')?;
    while !p.eat(b'}') {
        let key = p.string()?;
        p.expect(b':')?;
        match key.as_str() {
            "descr" if descr.is_none() => descr = Some(p.string()?),
            "fortran_order" if fortran.is_none() => {
                fortran = Some(match p.word() {
                    b"True" => true,
                    b"False" => false,
                    _ => return Err("NPY header: fortran_order is not True or False".into()),
                })
            }
            "shape" if shape.is_none() => {
                p.expect(b'(')?;
                let mut dims = Vec::new();
                while !p.eat(b')') {
                    let w = p.word();
                    let n = std::str::from_utf8(w)
                        .ok()
                        .filter(|w| w.bytes().all(|c| c.is_ascii_digit()))
                        .and_then(|w| w.parse::<usize>().ok())
                        .ok_or("NPY header: shape is not a tuple of sizes")?;
                    dims.push(n);
                    if !p.eat(b',') {
                        p.expect(b')')?;
                        break;
                    }
                }
                shape = Some(dims);
            }
            _ => return Err(format!("NPY header: unexpected or repeated key {key:?}")),
        }
        if !p.eat(b',') {
            p.expect(b'}')?;
            break;
        }
    }
    if p.peek().is_some() {
        return Err("NPY header: text after the dict".to_string());
    }
    match (descr, fortran, shape) {
        (Some(d), Some(f), Some(s)) => Ok((d, f, s)),
        _ => Err("NPY header lacks descr, fortran_order or shape".to_string()),
    }
}

fn f64s(data: &[u8]) -> Result<Vec<f64>, String> {
    data.chunks_exact(8)
        .map(|c| {
            let mut a = [0u8; 8];
            a.copy_from_slice(c);
            let x = f64::from_le_bytes(a);
            if x.is_finite() {
                Ok(x)
            } else {
                Err(format!("value {x} is not finite"))
            }
        })
        .collect()
}

/// Read a dense NPY file as written by [`write_matrix`]: a 2-D, C-order array of dtype
/// `<f8` (format version 1.0; 2.0 and 3.0 headers are read too).
///
/// # Errors
///
/// A message for a missing magic, a malformed or truncated header, another dtype, order or
/// number of axes, a data length that does not match the shape (a truncated file), or a
/// value that is not finite.
pub fn read_npy(bytes: &[u8]) -> Result<Dense, String> {
    let a = parse_npy(bytes)?;
    if a.descr != "<f8" || a.fortran_order || a.shape.len() != 2 {
        return Err(format!(
            "expected a 2-D C-order '<f8' array, found {:?} of shape {:?}{}",
            a.descr,
            a.shape,
            if a.fortran_order {
                " in Fortran order"
            } else {
                ""
            }
        ));
    }
    Ok(Dense {
        rows: a.shape[0],
        cols: a.shape[1],
        values: f64s(a.data)?,
    })
}

/// The entries of a ZIP archive of stored files: (name, contents), CRCs checked.
fn read_zip(bytes: &[u8]) -> Result<Vec<(&str, &[u8])>, String> {
    let n = bytes.len();
    if n < 22 {
        return Err("too short for a ZIP archive".to_string());
    }
    let lowest = (n - 22).saturating_sub(0xFFFF);
    let eocd = (lowest..=n - 22)
        .rev()
        .find(|&p| {
            u32_at(bytes, p) == Ok(EOCD_SIG)
                && u16_at(bytes, p + 20).map(usize::from) == Ok(n - p - 22)
        })
        .ok_or("no ZIP end of central directory record (truncated?)")?;
    let mut count = u16_at(bytes, eocd + 10)? as u64;
    let mut central_size = u32_at(bytes, eocd + 12)? as u64;
    let mut central_offset = u32_at(bytes, eocd + 16)? as u64;
    if eocd >= 20 && u32_at(bytes, eocd - 20)? == LOCATOR_SIG {
        let record = usize::try_from(u64_at(bytes, eocd - 12)?).map_err(|e| e.to_string())?;
        if u32_at(bytes, record)? != EOCD64_SIG {
            return Err("ZIP64 end of central directory record missing".to_string());
        }
        count = u64_at(bytes, record + 32)?;
        central_size = u64_at(bytes, record + 40)?;
        central_offset = u64_at(bytes, record + 48)?;
    }
    let to_usize = |x: u64| usize::try_from(x).map_err(|_| "ZIP offset too large".to_string());
    let central = slice_at(bytes, to_usize(central_offset)?, to_usize(central_size)?)
        .map_err(|_| "ZIP central directory lies outside the file")?;
    let mut entries: Vec<(&str, &[u8])> = Vec::new();
    let mut q = 0usize;
    for _ in 0..count {
        if u32_at(central, q)? != CENTRAL_SIG {
            return Err(format!("bad ZIP central directory entry at byte {q}"));
        }
        let flags = u16_at(central, q + 8)?;
        let method = u16_at(central, q + 10)?;
        let crc = u32_at(central, q + 16)?;
        let mut csize = u32_at(central, q + 20)? as u64;
        let mut size = u32_at(central, q + 24)? as u64;
        let name_len = u16_at(central, q + 28)? as usize;
        let extra_len = u16_at(central, q + 30)? as usize;
        let comment_len = u16_at(central, q + 32)? as usize;
        let mut offset = u32_at(central, q + 42)? as u64;
        let name = std::str::from_utf8(slice_at(central, q + 46, name_len)?)
            .map_err(|_| "ZIP entry name is not UTF-8")?;
        let mut extra = slice_at(central, q + 46 + name_len, extra_len)?;
        q += 46 + name_len + extra_len + comment_len;
        while extra.len() >= 4 {
            let (id, len) = (u16_at(extra, 0)?, u16_at(extra, 2)? as usize);
            let data = slice_at(extra, 4, len)?;
            if id == 1 {
                let mut at = 0;
                for field in [&mut size, &mut csize, &mut offset] {
                    if *field == U32_MARK {
                        *field = u64_at(data, at).map_err(|_| "ZIP64 extra field too short")?;
                        at += 8;
                    }
                }
            }
            extra = &extra[4 + len..];
        }
        if flags & 1 != 0 || method != 0 || csize != size {
            return Err(format!("ZIP entry {name:?} is encrypted or compressed"));
        }
        let off = to_usize(offset)?;
        if u32_at(bytes, off)? != LOCAL_SIG {
            return Err(format!("ZIP local header of {name:?} missing"));
        }
        let local_crc = u32_at(bytes, off + 14)?;
        let local_flags = u16_at(bytes, off + 6)?;
        let local_name_len = u16_at(bytes, off + 26)? as usize;
        let local_extra_len = u16_at(bytes, off + 28)? as usize;
        if slice_at(bytes, off + 30, local_name_len)? != name.as_bytes() {
            return Err(format!("ZIP local header of {name:?} names another file"));
        }
        let data = slice_at(
            bytes,
            off + 30 + local_name_len + local_extra_len,
            to_usize(size)?,
        )
        .map_err(|_| format!("ZIP entry {name:?} is truncated"))?;
        if crc32fast::hash(data) != crc || (local_flags & 8 == 0 && local_crc != crc) {
            return Err(format!("ZIP entry {name:?} fails its CRC check"));
        }
        if entries.iter().any(|(n, _)| *n == name) {
            return Err(format!("ZIP archive holds {name:?} twice"));
        }
        entries.push((name, data));
    }
    Ok(entries)
}

/// 1-D integer array (`<i4` or `<i8`) as i64 values.
fn npz_ints(a: &Npy, what: &str) -> Result<Vec<i64>, String> {
    if a.shape.len() != 1 || a.fortran_order {
        return Err(format!("npz {what} is not a 1-D array"));
    }
    match a.descr.as_str() {
        "<i4" => Ok(a
            .data
            .chunks_exact(4)
            .map(|c| i32::from_le_bytes([c[0], c[1], c[2], c[3]]) as i64)
            .collect()),
        "<i8" => Ok(a
            .data
            .chunks_exact(8)
            .map(|c| {
                let mut b = [0u8; 8];
                b.copy_from_slice(c);
                i64::from_le_bytes(b)
            })
            .collect()),
        d => Err(format!(
            "npz {what} has dtype {d:?}, expected '<i4' or '<i8'"
        )),
    }
}

/// Read a sparse NPZ file as written by [`write_matrix`] (the CSR layout of
/// `scipy.sparse.save_npz`, stored without compression) into a dense matrix. Absent
/// entries are 0.
///
/// # Errors
///
/// A message for anything that is not a ZIP archive of stored entries with intact CRCs
/// holding `indices.npy`, `indptr.npy`, `format.npy` (`b"csr"`), `shape.npy` and
/// `data.npy` that describe a valid CSR matrix of finite values, columns unique within
/// each row, of at most [`MAX_DENSE_READ`] values.
pub fn read_npz(bytes: &[u8]) -> Result<Dense, String> {
    let entries = read_zip(bytes)?;
    let get = |name: &str| -> Result<Npy, String> {
        let data = entries
            .iter()
            .find(|(n, _)| *n == name)
            .map(|(_, d)| *d)
            .ok_or_else(|| format!("npz archive lacks {name}"))?;
        parse_npy(data).map_err(|e| format!("{name}: {e}"))
    };
    let format = get("format.npy")?;
    if format.descr != "|S3" || !format.shape.is_empty() || format.data != b"csr" {
        return Err("npz format.npy does not say b\"csr\"".to_string());
    }
    let shape = npz_ints(&get("shape.npy")?, "shape")?;
    let (rows, cols) = match shape[..] {
        [r, c] => match (usize::try_from(r), usize::try_from(c)) {
            (Ok(r), Ok(c)) => (r, c),
            _ => return Err(format!("npz shape {shape:?} is negative")),
        },
        _ => return Err(format!("npz shape {shape:?} does not have 2 entries")),
    };
    let indptr = npz_ints(&get("indptr.npy")?, "indptr")?;
    let indices = npz_ints(&get("indices.npy")?, "indices")?;
    let data = get("data.npy")?;
    if data.descr != "<f8" || data.shape.len() != 1 || data.fortran_order {
        return Err("npz data is not a 1-D '<f8' array".to_string());
    }
    let data = f64s(data.data)?;
    let nnz = data.len();
    if indices.len() != nnz {
        return Err(format!(
            "npz has {} indices but {nnz} values",
            indices.len()
        ));
    }
    if Some(indptr.len()) != rows.checked_add(1)
        || indptr.first() != Some(&0)
        || indptr.last() != Some(&(nnz as i64))
        || indptr.windows(2).any(|w| w[1] < w[0])
    {
        return Err(format!(
            "npz indptr is not {} non-decreasing offsets from 0 to {nnz}",
            rows.saturating_add(1)
        ));
    }
    let mut values = dense_zeros(rows, cols)?;
    let mut seen = vec![false; values.len()];
    for r in 0..rows {
        for k in indptr[r] as usize..indptr[r + 1] as usize {
            let c = usize::try_from(indices[k])
                .ok()
                .filter(|&c| c < cols)
                .ok_or_else(|| format!("npz column index {} out of range", indices[k]))?;
            let at = r * cols + c;
            if seen[at] {
                return Err(format!("npz entry ({r}, {c}) given twice"));
            }
            seen[at] = true;
            values[at] = data[k];
        }
    }
    Ok(Dense { rows, cols, values })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An owned CSR matrix for tests.
    struct Csr {
        rows: usize,
        cols: usize,
        indptr: Vec<usize>,
        indices: Vec<u32>,
        data: Vec<f64>,
    }

    impl Csr {
        fn as_ref(&self) -> CsrRef<'_> {
            CsrRef {
                rows: self.rows,
                cols: self.cols,
                indptr: &self.indptr,
                indices: &self.indices,
                data: &self.data,
            }
        }

        fn dense(&self) -> Vec<f64> {
            let mut d = vec![0.0; self.rows * self.cols];
            for r in 0..self.rows {
                for k in self.indptr[r]..self.indptr[r + 1] {
                    d[r * self.cols + self.indices[k] as usize] = self.data[k];
                }
            }
            d
        }
    }

    /// 5 × 4: empty first and fourth rows, a full row, extreme and awkward values.
    fn irregular() -> Csr {
        Csr {
            rows: 5,
            cols: 4,
            indptr: vec![0, 0, 4, 6, 6, 10],
            indices: vec![0, 1, 2, 3, 0, 3, 0, 1, 2, 3],
            data: vec![
                0.1,
                1e-300,
                1.0 - 1e-16,
                1.0,
                5e-324,
                1.0 / 3.0,
                -0.0,
                123456789.125,
                1e20,
                -2.5e-8,
            ],
        }
    }

    fn write(format: MatrixFormat, m: &Csr, comment: &[String]) -> Vec<u8> {
        let mut out = Vec::new();
        write_matrix(&mut out, format, &m.as_ref(), comment).unwrap();
        out
    }

    fn read(format: MatrixFormat, bytes: &[u8]) -> Result<Dense, String> {
        match format {
            MatrixFormat::Csv => read_csv(std::str::from_utf8(bytes).map_err(|e| e.to_string())?),
            MatrixFormat::Npy => read_npy(bytes),
            MatrixFormat::Mtx => read_mtx(std::str::from_utf8(bytes).map_err(|e| e.to_string())?),
            MatrixFormat::Npz => read_npz(bytes),
        }
    }

    fn bits(v: &[f64]) -> Vec<u64> {
        v.iter().map(|x| x.to_bits()).collect()
    }

    const ALL: [MatrixFormat; 4] = [
        MatrixFormat::Csv,
        MatrixFormat::Npy,
        MatrixFormat::Mtx,
        MatrixFormat::Npz,
    ];

    fn assert_round_trip(format: MatrixFormat, m: &Csr, bytes: &[u8]) {
        let d = read(format, bytes).unwrap_or_else(|e| panic!("{format:?}: {e}"));
        assert_eq!((d.rows, d.cols), (m.rows, m.cols), "{format:?}");
        assert_eq!(bits(&d.values), bits(&m.dense()), "{format:?}");
    }

    #[test]
    fn round_trip_is_bit_identical_in_every_format() {
        let m = irregular();
        for format in ALL {
            let bytes = write(format, &m, &["view factors".to_string()]);
            assert_round_trip(format, &m, &bytes);
        }
    }

    #[test]
    fn round_trip_of_degenerate_shapes() {
        let empty = |rows, cols| Csr {
            rows,
            cols,
            indptr: vec![0; rows + 1],
            indices: vec![],
            data: vec![],
        };
        for (rows, cols) in [(0, 0), (3, 0), (0, 3), (2, 3)] {
            let m = empty(rows, cols);
            for format in ALL {
                if format == MatrixFormat::Csv && rows == 0 && cols > 0 {
                    // No lines: reads back as 0 × 0.
                    continue;
                }
                assert_round_trip(format, &m, &write(format, &m, &[]));
            }
        }
        let one = Csr {
            rows: 1,
            cols: 1,
            indptr: vec![0, 1],
            indices: vec![0],
            data: vec![0.5],
        };
        for format in ALL {
            assert_round_trip(format, &one, &write(format, &one, &[]));
        }
    }

    #[test]
    fn csv_and_mtx_text() {
        let m = Csr {
            rows: 2,
            cols: 3,
            indptr: vec![0, 1, 3],
            indices: vec![1, 0, 2],
            data: vec![0.25, 1.0, 1e-300],
        };
        let csv = String::from_utf8(write(MatrixFormat::Csv, &m, &["ignored".into()])).unwrap();
        assert_eq!(csv, "0,0.25,0\n1,0,1e-300\n");
        let comments = vec!["scene: box.obj".to_string(), "two\nlines".to_string()];
        let mtx = String::from_utf8(write(MatrixFormat::Mtx, &m, &comments)).unwrap();
        assert_eq!(
            mtx,
            "%%MatrixMarket matrix coordinate real general\n% scene: box.obj\n% two\n% lines\n\
             2 3 3\n1 2 0.25\n2 1 1\n2 3 1e-300\n"
        );
    }

    #[test]
    fn npy_header_is_numpy_1_0_and_64_aligned() {
        for (rows, cols) in [(0, 0), (5, 4), (123_456, 7), (1, 1 << 40)] {
            let h = npy_header("<f8", &[rows, cols]);
            assert!(h.starts_with(b"\x93NUMPY\x01\x00"));
            let len = u16::from_le_bytes([h[8], h[9]]) as usize;
            assert_eq!(h.len(), 10 + len);
            assert_eq!(h.len() % 64, 0);
            assert_eq!(h.last(), Some(&b'\n'));
            let text = std::str::from_utf8(&h[10..]).unwrap();
            let want =
                format!("{{'descr': '<f8', 'fortran_order': False, 'shape': ({rows}, {cols}), }}");
            assert!(text.starts_with(&want), "{text:?}");
            assert!(text[want.len()..text.len() - 1].bytes().all(|c| c == b' '));
        }
        let m = irregular();
        let bytes = write(MatrixFormat::Npy, &m, &[]);
        let len = u16::from_le_bytes([bytes[8], bytes[9]]) as usize;
        assert!(bytes.starts_with(b"\x93NUMPY\x01\x00"));
        assert_eq!((10 + len) % 64, 0);
        assert_eq!(bytes.len(), 10 + len + m.rows * m.cols * 8);
        // Exactly what numpy.save writes for a (5, 4) float64 array.
        let numpy = "{'descr': '<f8', 'fortran_order': False, 'shape': (5, 4), }";
        assert_eq!(&bytes[10..10 + numpy.len()], numpy.as_bytes());
        assert_eq!(len, 118);
    }

    /// Check the ZIP structure independently of `read_zip`.
    fn check_zip(bytes: &[u8], zip64: bool) {
        let n = bytes.len();
        let eocd = &bytes[n - 22..];
        assert_eq!(u32::from_le_bytes(eocd[0..4].try_into().unwrap()), EOCD_SIG);
        let entries16 = u16::from_le_bytes([eocd[10], eocd[11]]);
        let (count, cd_size, cd_offset) = if zip64 {
            assert_eq!(entries16, 0xFFFF);
            let loc = &bytes[n - 42..n - 22];
            assert_eq!(
                u32::from_le_bytes(loc[0..4].try_into().unwrap()),
                LOCATOR_SIG
            );
            let rec = u64::from_le_bytes(loc[8..16].try_into().unwrap()) as usize;
            assert_eq!(rec, n - 42 - 56);
            let r = &bytes[rec..rec + 56];
            assert_eq!(u32::from_le_bytes(r[0..4].try_into().unwrap()), EOCD64_SIG);
            let u = |at: usize| u64::from_le_bytes(r[at..at + 8].try_into().unwrap());
            assert_eq!(u(24), u(32));
            (u(32), u(40), u(48))
        } else {
            let u = |at: usize| u32::from_le_bytes(eocd[at..at + 4].try_into().unwrap()) as u64;
            assert_eq!(u16::from_le_bytes([eocd[8], eocd[9]]), entries16);
            (entries16 as u64, u(12), u(16))
        };
        assert_eq!(count, 5, "end of central directory says 5 entries");
        let end_of_cd = if zip64 { n - 42 - 56 } else { n - 22 };
        assert_eq!((cd_offset + cd_size) as usize, end_of_cd);
        let mut q = cd_offset as usize;
        let mut names = Vec::new();
        let mut next_local = 0usize;
        for _ in 0..count {
            let c = &bytes[q..];
            let u16c = |at: usize| u16::from_le_bytes([c[at], c[at + 1]]) as usize;
            let u32c = |at: usize| u32::from_le_bytes(c[at..at + 4].try_into().unwrap());
            assert_eq!(u32c(0), CENTRAL_SIG);
            let (name_len, extra_len) = (u16c(28), u16c(30));
            let name = std::str::from_utf8(&c[46..46 + name_len])
                .unwrap()
                .to_string();
            let mut offset = u32c(42) as u64;
            let mut size = u32c(24) as u64;
            if zip64 {
                assert_eq!(u32c(42), u32::MAX);
                let e = &c[46 + name_len..46 + name_len + extra_len];
                assert_eq!(u16::from_le_bytes([e[0], e[1]]), 1);
                assert_eq!(u16::from_le_bytes([e[2], e[3]]), 24);
                size = u64::from_le_bytes(e[4..12].try_into().unwrap());
                offset = u64::from_le_bytes(e[20..28].try_into().unwrap());
            }
            assert_eq!(offset as usize, next_local, "entries are contiguous");
            let l = &bytes[offset as usize..];
            let u16l = |at: usize| u16::from_le_bytes([l[at], l[at + 1]]) as usize;
            let u32l = |at: usize| u32::from_le_bytes(l[at..at + 4].try_into().unwrap());
            assert_eq!(u32l(0), LOCAL_SIG);
            assert_eq!(u16l(8), 0, "stored, no compression");
            assert_eq!(u16l(6), 0, "no flags, no data descriptor");
            assert_eq!(&l[30..30 + u16l(26)], name.as_bytes());
            let start = 30 + u16l(26) + u16l(28);
            let payload = &l[start..start + size as usize];
            assert_eq!(u32l(14), crc32fast::hash(payload), "local CRC of {name}");
            assert_eq!(u32c(16), crc32fast::hash(payload), "central CRC of {name}");
            assert!(payload.starts_with(b"\x93NUMPY\x01\x00"));
            next_local = offset as usize + start + size as usize;
            names.push(name);
            q += 46 + name_len + extra_len + u16c(32);
        }
        assert_eq!(next_local, cd_offset as usize);
        assert_eq!(
            names,
            [
                "indices.npy",
                "indptr.npy",
                "format.npy",
                "shape.npy",
                "data.npy"
            ]
        );
    }

    fn zip64_bytes(m: &Csr) -> Vec<u8> {
        let mut out = Vec::new();
        write_zip(&mut out, &npz_entries(&m.as_ref()).unwrap(), true).unwrap();
        out
    }

    #[test]
    fn npz_zip_structure() {
        let m = irregular();
        let bytes = write(MatrixFormat::Npz, &m, &[]);
        check_zip(&bytes, false);
        let entries = read_zip(&bytes).unwrap();
        let arrays: Vec<Npy> = entries.iter().map(|(_, d)| parse_npy(d).unwrap()).collect();
        assert_eq!(arrays[0].descr, "<i4");
        assert_eq!(arrays[0].shape, [10]);
        assert_eq!(arrays[1].descr, "<i4");
        assert_eq!(arrays[1].shape, [6]);
        assert_eq!(
            (arrays[2].descr.as_str(), arrays[2].data),
            ("|S3", &b"csr"[..])
        );
        assert!(arrays[2].shape.is_empty());
        assert_eq!(arrays[3].descr, "<i8");
        assert_eq!(npz_ints(&arrays[3], "shape").unwrap(), [5, 4]);
        assert_eq!(arrays[4].descr, "<f8");
        assert_eq!(arrays[4].shape, [10]);
    }

    #[test]
    fn npz_zip64_records_read_back() {
        let m = irregular();
        let bytes = zip64_bytes(&m);
        check_zip(&bytes, true);
        assert_round_trip(MatrixFormat::Npz, &m, &bytes);
        let layout = npz_layout(&npz_entries(&m.as_ref()).unwrap(), true);
        assert_eq!(layout.total as usize, bytes.len());
    }

    #[test]
    fn npz_layout_switches_to_zip64_only_past_4_gib() {
        let m = irregular();
        let layout = npz_layout(&npz_entries(&m.as_ref()).unwrap(), false);
        assert!(!layout.end64);
        assert!(layout.big.iter().chain(&layout.offset64).all(|b| !b));
        // Just under 4 GiB in all: no ZIP64 anywhere.
        let small = zip_layout(&[(11, 1000), (10, (1 << 32) - 2000)], false);
        assert!(!small.end64);
        assert!(small.big.iter().chain(&small.offset64).all(|b| !b));
        // A 5 GiB entry: ZIP64 sizes for it, ZIP64 offsets for the entries after it, and
        // ZIP64 end records because the central directory starts past 4 GiB.
        let big = zip_layout(&[(11, 1000), (8, 5 << 30), (9, 128)], false);
        assert_eq!(big.big, [false, true, false]);
        assert_eq!(big.offset64, [false, false, true]);
        assert!(big.end64);
        assert_eq!(big.offsets[2], 30 + 11 + 1000 + 30 + 8 + 20 + (5 << 30));
        assert_eq!(
            big.central_size,
            (46 + 11) + (46 + 8 + 4 + 16) + (46 + 9 + 4 + 8)
        );
        assert_eq!(
            big.total,
            big.offsets[2] + 30 + 9 + 128 + big.central_size + 56 + 20 + 22
        );
    }

    #[test]
    fn estimated_bytes_exact_for_binary_close_for_text() {
        let m = irregular();
        for format in [MatrixFormat::Npy, MatrixFormat::Npz] {
            let len = write(format, &m, &[]).len() as u64;
            assert_eq!(estimated_bytes(format, &m.as_ref()), len, "{format:?}");
        }
        // Typical view factors: 17 significant digits below 1.
        let n = 30;
        let mut t = Csr {
            rows: n,
            cols: n,
            indptr: vec![0],
            indices: vec![],
            data: vec![],
        };
        let mut x = 0.123456789f64;
        for r in 0..n {
            for c in (r % 3..n).step_by(2) {
                x = (x * 3.7 + 0.011).fract();
                t.indices.push(c as u32);
                t.data.push(x * 0.1);
            }
            t.indptr.push(t.indices.len());
        }
        for format in [MatrixFormat::Csv, MatrixFormat::Mtx] {
            let len = write(format, &t, &[]).len() as f64;
            let est = estimated_bytes(format, &t.as_ref()) as f64;
            assert!(
                (0.75..1.33).contains(&(est / len)),
                "{format:?}: {est} vs {len}"
            );
        }
        // 100 000 × 100 000 dense doubles: 80 GB, without overflow or allocation.
        let huge = CsrRef {
            rows: 100_000,
            cols: 100_000,
            indptr: &[],
            indices: &[],
            data: &[],
        };
        assert!(estimated_bytes(MatrixFormat::Npy, &huge) > 80_000_000_000);
        assert_eq!(estimated_bytes(MatrixFormat::Csv, &huge), 20_000_000_000);
        let absurd = CsrRef {
            rows: usize::MAX,
            cols: usize::MAX,
            ..huge
        };
        assert_eq!(estimated_bytes(MatrixFormat::Npy, &absurd), u64::MAX);
        assert_eq!(estimated_bytes(MatrixFormat::Npz, &absurd), u64::MAX);
    }

    #[test]
    fn non_finite_values_are_refused_before_writing() {
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            let mut m = irregular();
            m.data[5] = bad; // row 2, column 3
            for format in ALL {
                let mut out = Vec::new();
                let e = write_matrix(&mut out, format, &m.as_ref(), &[]).unwrap_err();
                assert_eq!(e.kind(), io::ErrorKind::InvalidData);
                assert!(e.to_string().contains("(row 2, column 3)"), "{e}");
                assert!(out.is_empty(), "{format:?} wrote {} bytes", out.len());
            }
        }
    }

    #[test]
    fn malformed_structure_is_refused_before_writing() {
        let cases: [fn(&mut Csr); 8] = [
            |m| {
                m.indptr.pop();
            },
            |m| m.indptr[0] = 1,
            |m| *m.indptr.last_mut().unwrap() = 9,
            |m| m.indptr[2] = 7,
            |m| m.indices[0] = 4,
            |m| m.indices.swap(0, 1),
            |m| m.indices[1] = 0,
            |m| {
                m.data.pop();
            },
        ];
        for (i, spoil) in cases.iter().enumerate() {
            let mut m = irregular();
            spoil(&mut m);
            for format in ALL {
                let mut out = Vec::new();
                let e = write_matrix(&mut out, format, &m.as_ref(), &[]).unwrap_err();
                assert_eq!(e.kind(), io::ErrorKind::InvalidInput, "case {i}: {e}");
                assert!(out.is_empty());
            }
        }
    }

    #[test]
    fn format_from_path() {
        let f = |p: &str| MatrixFormat::from_path(Path::new(p));
        assert_eq!(f("vf.csv"), Some(MatrixFormat::Csv));
        assert_eq!(f("out/VF.NPY"), Some(MatrixFormat::Npy));
        assert_eq!(f("a.b.Mtx"), Some(MatrixFormat::Mtx));
        assert_eq!(f("/tmp/x.nPz"), Some(MatrixFormat::Npz));
        assert_eq!(f("vf"), None);
        assert_eq!(f("vf.txt"), None);
        assert_eq!(f("vf.npz.gz"), None);
        assert_eq!(f("dir.csv/vf"), None);
        assert_eq!(f(".npy"), None);
        assert_eq!(f(""), None);
        for format in ALL {
            assert_eq!(f(&format!("m.{}", format.name())), Some(format));
        }
        assert!(MatrixFormat::Mtx.is_sparse() && MatrixFormat::Npz.is_sparse());
        assert!(!MatrixFormat::Csv.is_sparse() && !MatrixFormat::Npy.is_sparse());
    }

    #[test]
    fn truncated_files_are_errors_never_panics() {
        let m = irregular();
        let full = m.dense();
        let mut files: Vec<(MatrixFormat, Vec<u8>)> = ALL
            .iter()
            .map(|&f| (f, write(f, &m, &["c".to_string()])))
            .collect();
        files.push((MatrixFormat::Npz, zip64_bytes(&m)));
        for (format, bytes) in &files {
            for len in 0..bytes.len() {
                let cut = &bytes[..len];
                match read(*format, cut) {
                    Err(_) => {}
                    // A CSV cut at a line end is a valid matrix of the first rows.
                    Ok(d) if *format == MatrixFormat::Csv => {
                        assert!(d.rows < m.rows, "len {len}");
                        assert!(d.rows == 0 || d.cols == m.cols, "len {len}");
                        assert_eq!(bits(&d.values), bits(&full[..d.values.len()]));
                    }
                    Ok(_) => panic!("{format:?} cut to {len} of {} bytes read", bytes.len()),
                }
            }
        }
    }

    #[test]
    fn corrupted_files_never_panic() {
        let m = irregular();
        let mut files: Vec<(MatrixFormat, Vec<u8>)> =
            ALL.iter().map(|&f| (f, write(f, &m, &[]))).collect();
        files.push((MatrixFormat::Npz, zip64_bytes(&m)));
        for (format, bytes) in &files {
            for at in 0..bytes.len() {
                for flip in [0x01u8, 0x80, 0xFF] {
                    let mut b = bytes.clone();
                    b[at] ^= flip;
                    let _ = read(*format, &b);
                }
            }
        }
        // Valid as CSV only: 0 x 0 and 1 x 0.
        for garbage in [&b""[..], b"\n"] {
            for format in [MatrixFormat::Npy, MatrixFormat::Mtx, MatrixFormat::Npz] {
                assert!(read(format, garbage).is_err(), "{format:?} {garbage:?}");
            }
        }
        for garbage in [
            &b"\x93NUMPY"[..],
            b"\x93NUMPY\x01\x00\xff\xff{",
            b"PK\x05\x06",
            b"%%MatrixMarket matrix coordinate real general\n3 3 1\n4 1 1\n",
            b"%%MatrixMarket matrix coordinate real general\n99999999 99999999 0\n",
            b"%%MatrixMarket matrix coordinate real general\n1 1 2\n1 1 1\n1 1 2\n",
            b"1,2\n3\n",
            b"1,nan\n",
            b"1,,2\n",
        ] {
            for format in ALL {
                assert!(read(format, garbage).is_err(), "{format:?} {garbage:?}");
            }
        }
    }

    #[test]
    fn npy_header_variants_parse() {
        let ok = |h: &str| {
            let mut b = b"\x93NUMPY\x01\x00".to_vec();
            b.extend_from_slice(&(h.len() as u16).to_le_bytes());
            b.extend_from_slice(h.as_bytes());
            b.extend_from_slice(&1.5f64.to_le_bytes());
            read_npy(&b)
        };
        let d = ok("{\"shape\": (1, 1), 'fortran_order': False, 'descr': '<f8'}  \n").unwrap();
        assert_eq!((d.rows, d.cols, d.values), (1, 1, vec![1.5]));
        assert!(ok("{'descr': '<f8', 'fortran_order': True, 'shape': (1, 1), }\n").is_err());
        assert!(ok("{'descr': '<f4', 'fortran_order': False, 'shape': (1, 1), }\n").is_err());
        assert!(ok("{'descr': '<f8', 'fortran_order': False, 'shape': (1,), }\n").is_err());
        assert!(ok("{'descr': '<f8', 'fortran_order': False, 'shape': (1, -1), }\n").is_err());
        assert!(ok("{'descr': '<f8', 'fortran_order': False, }\n").is_err());
        assert!(ok("{'descr': '<f8', 'fortran_order': False, 'shape': (1, 1), } x\n").is_err());
        assert!(ok("{'descr': '<f8', 'fortran_order': False, 'shape': (1, 1)}").is_err());
    }
}
