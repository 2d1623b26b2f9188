//! NPY (dense) and NPZ (SciPy CSR): the arrays encoded by the `npyz` crate, the archive
//! written by the `zip` crate.

use super::CsrRef;
use npyz::{DType, NpyWriter, TypeStr, WriteOptions, WriterBuilder};
use std::io::{self, Write};
use zip::write::SimpleFileOptions;

/// The dtype named by a NumPy type string such as `<f8`.
fn dtype(descr: &str) -> io::Result<DType> {
    descr.parse::<TypeStr>().map(DType::Plain).map_err(|e| {
        io::Error::new(
            io::ErrorKind::InvalidInput,
            format!("NumPy dtype {descr:?}: {e}"),
        )
    })
}

/// Length, bytes, of the NPY header `npyz` writes for an array of `descr` and `shape`.
fn header_len(descr: &str, shape: &[u64]) -> io::Result<u64> {
    let header = WriteOptions::new_header_only()
        .dtype(dtype(descr)?)
        .shape(shape)
        .writer(Vec::new())
        .write_header_only()?;
    Ok(header.len() as u64)
}

/// Write the NPY header for a C-order array, ready for its elements.
fn begin<T: npyz::Serialize + ?Sized, W: Write>(
    w: W,
    descr: &str,
    shape: &[u64],
) -> io::Result<NpyWriter<T, W>> {
    WriteOptions::<T>::new()
        .dtype(dtype(descr)?)
        .shape(shape)
        .writer(w)
        .begin_nd()
}

/// Size, bytes, of the dense NPY file of `m` (`u128::MAX` for a shape NPY cannot hold).
pub(super) fn npy_bytes(m: &CsrRef) -> u128 {
    let cells = m.rows as u128 * m.cols as u128;
    // npyz multiplies the shape out in u64: keep to shapes where that cannot overflow.
    if cells > u64::MAX as u128 {
        return u128::MAX;
    }
    match header_len("<f8", &[m.rows as u64, m.cols as u64]) {
        Ok(header) => cells.saturating_mul(8).saturating_add(header.into()),
        Err(_) => u128::MAX,
    }
}

/// Columns of a dense NPY row written at a time.
const NPY_BLOCK: usize = 8192;

/// Write `m` (already validated) as a dense `<f8` NPY array: the header by `npyz`, then
/// the rows as blocks of little-endian bytes, which is all the data of a C-order `<f8`
/// array is. (Pushing the elements through `npyz` one by one, as the NPZ arrays are, took
/// 2.4 times as long for a 6000 × 6000 matrix, and a dense file may be gigabytes.)
pub(super) fn write_npy(w: &mut impl Write, m: &CsrRef) -> io::Result<()> {
    let w = WriteOptions::new_header_only()
        .dtype(dtype("<f8")?)
        .shape(&[m.rows as u64, m.cols as u64])
        .writer(w)
        .write_header_only()?;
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

/// What one array of the NPZ archive holds.
#[derive(Clone, Copy, Debug)]
enum Values<'a> {
    /// Column indices, as int64 when `wide`, else int32.
    Indices(&'a [u32], bool),
    /// Row offsets, as int64 when `wide`, else int32.
    Indptr(&'a [usize], bool),
    /// The byte string `b"csr"`, a 0-D array.
    Format,
    /// (rows, columns) as int64.
    Shape([i64; 2]),
    /// The stored values, float64.
    Data(&'a [f64]),
}

/// One array of the NPZ archive: its file name and contents.
#[derive(Debug)]
pub(super) struct NpzArray<'a> {
    /// File name in the archive, such as `indices.npy`.
    pub(super) name: &'static str,
    values: Values<'a>,
}

impl NpzArray<'_> {
    /// The NumPy type string of the elements.
    pub(super) fn descr(&self) -> &'static str {
        match self.values {
            Values::Indices(_, true) | Values::Indptr(_, true) | Values::Shape(_) => "<i8",
            Values::Indices(_, false) | Values::Indptr(_, false) => "<i4",
            Values::Format => "|S3",
            Values::Data(_) => "<f8",
        }
    }

    /// The shape: 0-D for the format string, 1-D for the others.
    pub(super) fn shape(&self) -> Vec<u64> {
        match self.values {
            Values::Indices(v, _) => vec![v.len() as u64],
            Values::Indptr(v, _) => vec![v.len() as u64],
            Values::Format => vec![],
            Values::Shape(_) => vec![2],
            Values::Data(v) => vec![v.len() as u64],
        }
    }

    /// Size of the whole NPY file, header included, bytes.
    pub(super) fn bytes(&self) -> io::Result<u64> {
        let item: u64 = match self.descr() {
            "<i4" => 4,
            "|S3" => 3,
            _ => 8,
        };
        let count: u64 = self.shape().iter().product();
        Ok(header_len(self.descr(), &self.shape())? + item * count)
    }

    /// Write the NPY file to `w`.
    fn write(&self, w: impl Write) -> io::Result<()> {
        // The narrowing casts cannot truncate: `npz_arrays` picks int32 only when every
        // value fits, and u32 and usize values fit int64.
        match self.values {
            Values::Indices(v, true) => self.put(w, v.iter().map(|&x| i64::from(x))),
            Values::Indices(v, false) => self.put(w, v.iter().map(|&x| x as i32)),
            Values::Indptr(v, true) => self.put(w, v.iter().map(|&x| x as i64)),
            Values::Indptr(v, false) => self.put(w, v.iter().map(|&x| x as i32)),
            Values::Format => {
                // A byte string is unsized in npyz: `[u8]` with the `|S3` dtype.
                let mut out = begin::<[u8], _>(w, self.descr(), &self.shape())?;
                out.push(b"csr")?;
                out.finish()
            }
            Values::Shape(s) => self.put(w, s),
            Values::Data(v) => self.put(w, v.iter().copied()),
        }
    }

    fn put<T: npyz::Serialize>(
        &self,
        w: impl Write,
        values: impl IntoIterator<Item = T>,
    ) -> io::Result<()> {
        let mut out = begin::<T, _>(w, self.descr(), &self.shape())?;
        for x in values {
            out.push(&x)?;
        }
        out.finish()
    }
}

/// The five arrays of `scipy.sparse.save_npz` for the CSR matrix `m`, in its order.
///
/// # Errors
///
/// [`io::ErrorKind::InvalidInput`] for a shape that does not fit NumPy's int64.
pub(super) fn npz_arrays<'a>(m: &CsrRef<'a>) -> io::Result<[NpzArray<'a>; 5]> {
    let (Ok(rows), Ok(cols)) = (i64::try_from(m.rows), i64::try_from(m.cols)) else {
        return Err(io::Error::new(
            io::ErrorKind::InvalidInput,
            format!(
                "matrix shape {} x {} does not fit the int64 shape of an npz file",
                m.rows, m.cols
            ),
        ));
    };
    // SciPy's rule: int32 indices when the largest index and the entry count fit.
    let small = i32::MAX as usize;
    let nnz = m.data.len();
    let wide_indices = !(m.cols <= small + 1 && nnz <= small);
    let wide_indptr = nnz > small;
    let array = |name, values| NpzArray { name, values };
    Ok([
        array("indices.npy", Values::Indices(m.indices, wide_indices)),
        array("indptr.npy", Values::Indptr(m.indptr, wide_indptr)),
        array("format.npy", Values::Format),
        array("shape.npy", Values::Shape([rows, cols])),
        array("data.npy", Values::Data(m.data)),
    ])
}

/// Most bytes the ZIP records of one stored entry take besides its name (twice) and data,
/// as the `zip` crate writes them in streaming mode: local header 30 and its ZIP64 field
/// 20, data descriptor 24 at most, central header 46 and its ZIP64 field 28 at most.
const ZIP_ENTRY_RECORDS_MAX: u64 = 30 + 20 + 24 + 46 + 28;

/// Most bytes of the records that end a ZIP archive: the end of central directory (22),
/// with the ZIP64 end record (56) and its locator (20).
const ZIP_END_RECORDS_MAX: u64 = 22 + 56 + 20;

/// An upper bound, bytes, of the NPZ file of `m`: the arrays exactly, their ZIP records at
/// most (`u128::MAX` for a shape NPZ cannot hold).
pub(super) fn npz_bytes_bound(m: &CsrRef) -> u128 {
    let Ok(arrays) = npz_arrays(m) else {
        return u128::MAX;
    };
    let mut total = ZIP_END_RECORDS_MAX as u128;
    for a in &arrays {
        let Ok(bytes) = a.bytes() else {
            return u128::MAX;
        };
        total += (bytes + ZIP_ENTRY_RECORDS_MAX + 2 * a.name.len() as u64) as u128;
    }
    total
}

/// Write `m` (already validated) as an NPZ archive of stored entries. Entries of 4 GiB or
/// more get ZIP64 sizes; with `force_zip64`, every entry does (to test readers on them).
pub(super) fn write_npz(w: &mut impl Write, m: &CsrRef, force_zip64: bool) -> io::Result<()> {
    let arrays = npz_arrays(m)?;
    let mut zip = zip::ZipWriter::new_stream(w);
    for a in &arrays {
        let options = SimpleFileOptions::default()
            .compression_method(zip::CompressionMethod::Stored)
            // A fixed date (1980-01-01, ZIP's earliest) and mode: the same matrix gives
            // the same bytes.
            .last_modified_time(zip::DateTime::DEFAULT)
            .unix_permissions(0o644)
            .large_file(force_zip64 || a.bytes()? >= zip::ZIP64_BYTES_THR);
        zip.start_file(a.name, options)?;
        // The zip writer checksums every write it is given: hand it large blocks.
        let mut block = io::BufWriter::with_capacity(1 << 16, &mut zip);
        a.write(&mut block)?;
        block.flush()?;
    }
    zip.finish()?;
    Ok(())
}
