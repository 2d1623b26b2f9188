//! Matrix files the binary writes, read back for the tests: NPY and NPZ with the `npyz`
//! and `zip` crates, CSV and Matrix Market with a few lines of parsing. Each reader checks
//! what it relies on (dtypes, shapes, counts, ranges) and says what it found otherwise.

use std::io::{Cursor, Read};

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

/// An NPY array with `dims` axes of dtype `descr` in C order: its shape and elements.
fn npy<T: npyz::Deserialize>(
    bytes: impl Read,
    descr: &str,
    dims: usize,
) -> Result<(Vec<u64>, Vec<T>), String> {
    let npy = npyz::NpyFile::new(bytes).map_err(|e| format!("NPY header: {e}"))?;
    let (found, shape) = (npy.dtype().descr(), npy.shape().to_vec());
    if found != format!("'{descr}'") || shape.len() != dims || npy.order() != npyz::Order::C {
        return Err(format!(
            "expected a {dims}-D C-order '{descr}' array, found {found} of shape {shape:?} in {:?} order",
            npy.order()
        ));
    }
    let values = npy.into_vec().map_err(|e| format!("NPY data: {e}"))?;
    Ok((shape, values))
}

/// A dense `<f8` NPY file.
pub fn read_npy(bytes: &[u8]) -> Result<Dense, String> {
    let (shape, values) = npy::<f64>(bytes, "<f8", 2)?;
    Ok(Dense {
        rows: shape[0] as usize,
        cols: shape[1] as usize,
        values,
    })
}

/// 1-D int32 or int64 array as usize values.
fn indices(bytes: &[u8]) -> Result<Vec<usize>, String> {
    let descr = npyz::NpyFile::new(bytes)
        .map_err(|e| e.to_string())?
        .dtype()
        .descr();
    let ints: Vec<i64> = if descr == "'<i4'" {
        npy::<i32>(bytes, "<i4", 1)?
            .1
            .into_iter()
            .map(i64::from)
            .collect()
    } else {
        npy::<i64>(bytes, "<i8", 1)?.1
    };
    ints.into_iter()
        .map(|x| usize::try_from(x).map_err(|_| format!("negative index {x}")))
        .collect()
}

/// A SciPy CSR NPZ archive (stored entries, CRCs checked by the `zip` crate), expanded to a
/// dense matrix.
pub fn read_npz(bytes: &[u8]) -> Result<Dense, String> {
    let mut zip = zip::ZipArchive::new(Cursor::new(bytes)).map_err(|e| format!("ZIP: {e}"))?;
    let mut entry = |name: &str| -> Result<Vec<u8>, String> {
        let mut f = zip.by_name(name).map_err(|e| format!("{name}: {e}"))?;
        let mut b = Vec::new();
        f.read_to_end(&mut b).map_err(|e| format!("{name}: {e}"))?;
        Ok(b)
    };
    let (_, format) = npy::<Vec<u8>>(&entry("format.npy")?[..], "|S3", 0)?;
    if format != [b"csr".to_vec()] {
        return Err(format!("format.npy holds {format:?}, not b\"csr\""));
    }
    let (_, shape) = npy::<i64>(&entry("shape.npy")?[..], "<i8", 1)?;
    let [rows, cols] = shape[..] else {
        return Err(format!("shape.npy holds {shape:?}"));
    };
    let (rows, cols) = (rows as usize, cols as usize);
    let indptr = indices(&entry("indptr.npy")?)?;
    let indices = indices(&entry("indices.npy")?)?;
    let (_, data) = npy::<f64>(&entry("data.npy")?[..], "<f8", 1)?;
    if indptr.len() != rows + 1 || indptr[rows] != data.len() || indices.len() != data.len() {
        return Err(format!(
            "{} row offsets ending at {:?}, {} indices, {} values for {rows} rows",
            indptr.len(),
            indptr.last(),
            indices.len(),
            data.len()
        ));
    }
    let mut values = vec![0.0; rows * cols];
    for r in 0..rows {
        for k in indptr[r]..indptr[r + 1] {
            if indices[k] >= cols {
                return Err(format!("column {} in row {r} of {cols}", indices[k]));
            }
            values[r * cols + indices[k]] = data[k];
        }
    }
    Ok(Dense { rows, cols, values })
}

fn number(s: &str, line: usize) -> Result<f64, String> {
    s.trim()
        .parse()
        .map_err(|_| format!("line {line}: {s:?} is not a number"))
}

/// A dense CSV file: lines of comma-separated numbers, all the same length.
pub fn read_csv(text: &str) -> Result<Dense, String> {
    let mut values = Vec::new();
    let mut cols = None;
    let mut rows = 0;
    for (n, line) in text.lines().enumerate() {
        let before = values.len();
        for field in line.split(',').filter(|_| !line.is_empty()) {
            values.push(number(field, n + 1)?);
        }
        let k = values.len() - before;
        if *cols.get_or_insert(k) != k {
            return Err(format!("line {}: {k} values, line 1 has {cols:?}", n + 1));
        }
        rows += 1;
    }
    Ok(Dense {
        rows,
        cols: cols.unwrap_or(0),
        values,
    })
}

/// A Matrix Market `coordinate real general` file, expanded to a dense matrix.
pub fn read_mtx(text: &str) -> Result<Dense, String> {
    let mut lines = text.lines().enumerate().map(|(n, l)| (n + 1, l));
    match lines.next() {
        Some((_, "%%MatrixMarket matrix coordinate real general")) => {}
        other => return Err(format!("banner: {other:?}")),
    }
    let mut lines = lines.filter(|(_, l)| !l.starts_with('%'));
    let (n, size) = lines.next().ok_or("no size line")?;
    let size: Vec<usize> = size
        .split_whitespace()
        .map(|x| x.parse().map_err(|_| format!("line {n}: size {x:?}")))
        .collect::<Result<_, _>>()?;
    let [rows, cols, nnz] = size[..] else {
        return Err(format!("line {n}: size line {size:?}"));
    };
    let mut values = vec![0.0; rows * cols];
    let mut count = 0;
    for (n, l) in lines {
        let f: Vec<&str> = l.split_whitespace().collect();
        let [Ok(i), Ok(j)] = [0, 1].map(|k| {
            f.get(k)
                .map_or(Err(()), |s| s.parse::<usize>().map_err(|_| ()))
        }) else {
            return Err(format!("line {n}: {l:?}"));
        };
        if f.len() != 3 {
            return Err(format!("line {n}: {l:?} is not \"row column value\""));
        }
        if !(1..=rows).contains(&i) || !(1..=cols).contains(&j) {
            return Err(format!(
                "line {n}: entry ({i}, {j}) outside {rows} x {cols}"
            ));
        }
        values[(i - 1) * cols + j - 1] = number(f[2], n)?;
        count += 1;
    }
    if count != nnz {
        return Err(format!("{count} entries, the size line says {nnz}"));
    }
    Ok(Dense { rows, cols, values })
}
