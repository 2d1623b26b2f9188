//! Tests of the matrix writers. The files are read back with the `npyz` and `zip` crates
//! (NPY, NPZ) and a few lines of parsing (CSV, Matrix Market); the NPZ with ZIP64 records
//! is also read by SciPy where Python has it.

use super::*;
use std::io::{Cursor, Read};
use std::process::Command;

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

/// The NPZ of `m` with ZIP64 sizes on every entry, as entries of 4 GiB get them.
fn zip64_bytes(m: &Csr) -> Vec<u8> {
    let mut out = Vec::new();
    numpy::write_npz(&mut out, &m.as_ref(), true).unwrap();
    out
}

/// A matrix read back: rows, columns, the values row after row.
type Back = (usize, usize, Vec<f64>);

/// An NPY array read by `npyz`: its dtype, shape and order checked, then its elements.
fn npy_array<T: npyz::Deserialize>(
    bytes: impl std::io::Read,
    descr: &str,
    dims: usize,
) -> (Vec<u64>, Vec<T>) {
    let npy = npyz::NpyFile::new(bytes).unwrap();
    assert_eq!(npy.dtype().descr(), format!("'{descr}'"));
    assert_eq!(npy.shape().len(), dims, "{:?}", npy.shape());
    assert_eq!(npy.order(), npyz::Order::C);
    let shape = npy.shape().to_vec();
    (shape, npy.into_vec().unwrap())
}

/// The five arrays of an NPZ archive, read with the `zip` crate (which checks the CRCs) and
/// `npyz`, as a dense matrix.
fn read_npz(bytes: &[u8]) -> Back {
    let mut zip = zip::ZipArchive::new(Cursor::new(bytes)).unwrap();
    let mut entry = |name: &str| {
        let mut f = zip.by_name(name).unwrap();
        assert_eq!(f.compression(), zip::CompressionMethod::Stored, "{name}");
        let mut b = Vec::new();
        f.read_to_end(&mut b).unwrap();
        b
    };
    let (shape, format) = npy_array::<Vec<u8>>(&entry("format.npy")[..], "|S3", 0);
    assert!(shape.is_empty());
    assert_eq!(format, [b"csr".to_vec()]);
    let (_, shape) = npy_array::<i64>(&entry("shape.npy")[..], "<i8", 1);
    let (rows, cols) = (shape[0] as usize, shape[1] as usize);
    let ints = |b: &[u8]| -> Vec<usize> {
        let descr = npyz::NpyFile::new(b).unwrap().dtype().descr();
        if descr == "'<i4'" {
            npy_array::<i32>(b, "<i4", 1)
                .1
                .iter()
                .map(|&x| x as usize)
                .collect()
        } else {
            npy_array::<i64>(b, "<i8", 1)
                .1
                .iter()
                .map(|&x| x as usize)
                .collect()
        }
    };
    let indptr = ints(&entry("indptr.npy"));
    let indices = ints(&entry("indices.npy"));
    let (_, data) = npy_array::<f64>(&entry("data.npy")[..], "<f8", 1);
    assert_eq!(indptr.len(), rows + 1);
    let mut values = vec![0.0; rows * cols];
    for r in 0..rows {
        for k in indptr[r]..indptr[r + 1] {
            values[r * cols + indices[k]] = data[k];
        }
    }
    (rows, cols, values)
}

fn read(format: MatrixFormat, bytes: &[u8]) -> Back {
    let text = || std::str::from_utf8(bytes).unwrap();
    match format {
        MatrixFormat::Csv => {
            let lines: Vec<&str> = text().lines().collect();
            let values: Vec<f64> = lines
                .iter()
                .filter(|l| !l.is_empty())
                .flat_map(|l| l.split(','))
                .map(|x| x.parse().unwrap())
                .collect();
            let rows = lines.len();
            (rows, values.len().checked_div(rows).unwrap_or(0), values)
        }
        MatrixFormat::Npy => {
            let (shape, values) = npy_array::<f64>(bytes, "<f8", 2);
            (shape[0] as usize, shape[1] as usize, values)
        }
        MatrixFormat::Mtx => {
            let mut lines = text().lines().filter(|l| !l.starts_with('%'));
            let size: Vec<usize> = lines
                .next()
                .unwrap()
                .split(' ')
                .map(|x| x.parse().unwrap())
                .collect();
            let (rows, cols) = (size[0], size[1]);
            let mut values = vec![0.0; rows * cols];
            let mut count = 0;
            for l in lines {
                let f: Vec<&str> = l.split(' ').collect();
                let (i, j): (usize, usize) = (f[0].parse().unwrap(), f[1].parse().unwrap());
                values[(i - 1) * cols + j - 1] = f[2].parse().unwrap();
                count += 1;
            }
            assert_eq!(count, size[2], "entries announced");
            (rows, cols, values)
        }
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
    let (rows, cols, values) = read(format, bytes);
    assert_eq!((rows, cols), (m.rows, m.cols), "{format:?}");
    assert_eq!(bits(&values), bits(&m.dense()), "{format:?}");
}

/// Every format reads back to the same f64 bits, signed zero and subnormal included.
#[test]
fn round_trip_is_bit_identical_in_every_format() {
    let m = irregular();
    for format in ALL {
        let bytes = write(format, &m, &["view factors".to_string()]);
        assert_round_trip(format, &m, &bytes);
    }
}

/// Empty matrices, matrices without rows or columns and a 1 × 1 read back with their shape.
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

/// Rows longer than the dense writers' blocks (NPY: 8192 columns at a time, text: 64 KiB)
/// read back whole, entries on both sides of each block edge included.
#[test]
fn rows_wider_than_a_write_block_round_trip() {
    let cols = 2 * 8192 + 3;
    let at = [0, 8191, 8192, 8193, 16383, 16384, cols - 1];
    let mut m = Csr {
        rows: 2,
        cols,
        indptr: vec![0, at.len(), 2 * at.len()],
        indices: [at, at].concat().iter().map(|&c| c as u32).collect(),
        data: vec![],
    };
    m.data = (0..m.indices.len()).map(|k| 0.1 + k as f64).collect();
    for format in ALL {
        assert_round_trip(format, &m, &write(format, &m, &[]));
    }
}

/// The exact text of CSV and Matrix Market, comments included (and left out of CSV).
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

/// The NPY file is format 1.0 with a header padded to 64 bytes, a C-order `<f8` array of
/// the matrix's shape, and nothing after its `rows × cols` values.
#[test]
fn npy_is_version_1_0_aligned_c_order_f8() {
    let m = irregular();
    let bytes = write(MatrixFormat::Npy, &m, &[]);
    assert!(bytes.starts_with(b"\x93NUMPY\x01\x00"));
    let len = u16::from_le_bytes([bytes[8], bytes[9]]) as usize;
    assert_eq!((10 + len) % 64, 0);
    assert_eq!(bytes[10 + len - 1], b'\n');
    assert_eq!(bytes.len(), 10 + len + m.rows * m.cols * 8);
    let (shape, values) = npy_array::<f64>(&bytes[..], "<f8", 2);
    assert_eq!(shape, [5, 4]);
    assert_eq!(bits(&values), bits(&m.dense()));
}

/// Raw fields of each local header: (name, version needed to extract, whether a ZIP64
/// extra field is there), in archive order.
fn local_headers(bytes: &[u8]) -> Vec<(String, u16, bool)> {
    let mut zip = zip::ZipArchive::new(Cursor::new(bytes)).unwrap();
    (0..zip.len())
        .map(|i| {
            let f = zip.by_index(i).unwrap();
            let h = &bytes[f.header_start() as usize..];
            assert_eq!(&h[..4], b"PK\x03\x04");
            let version = u16::from_le_bytes([h[4], h[5]]);
            let (name_len, extra_len) = (
                u16::from_le_bytes([h[26], h[27]]) as usize,
                u16::from_le_bytes([h[28], h[29]]) as usize,
            );
            let extra = &h[30 + name_len..30 + name_len + extra_len];
            let zip64 = extra.len() >= 2 && extra[..2] == [1, 0];
            (f.name().unwrap().into_owned(), version, zip64)
        })
        .collect()
}

const NPZ_NAMES: [&str; 5] = [
    "indices.npy",
    "indptr.npy",
    "format.npy",
    "shape.npy",
    "data.npy",
];

/// The archive holds SciPy's five arrays in its order, stored, without ZIP64 for a small
/// matrix; int32 indices, int64 shape, float64 data.
#[test]
fn npz_holds_scipys_five_arrays() {
    let m = irregular();
    let bytes = write(MatrixFormat::Npz, &m, &[]);
    let headers = local_headers(&bytes);
    let names: Vec<&str> = headers.iter().map(|h| h.0.as_str()).collect();
    assert_eq!(names, NPZ_NAMES);
    assert!(headers.iter().all(|h| h.1 < 45 && !h.2), "{headers:?}");
    let arrays = numpy::npz_arrays(&m.as_ref()).unwrap();
    let descr: Vec<&str> = arrays.iter().map(|a| a.descr()).collect();
    assert_eq!(descr, ["<i4", "<i4", "|S3", "<i8", "<f8"]);
    let shapes: Vec<Vec<u64>> = arrays.iter().map(|a| a.shape()).collect();
    assert_eq!(shapes, [vec![10], vec![6], vec![], vec![2], vec![10]]);
    assert_round_trip(MatrixFormat::Npz, &m, &bytes);
}

/// Forced ZIP64 (what an entry of 4 GiB or more gets): every entry has a ZIP64 extra
/// field and needs version 4.5, and the archive still reads back bit for bit.
#[test]
fn npz_zip64_entries_read_back() {
    let m = irregular();
    let bytes = zip64_bytes(&m);
    let headers = local_headers(&bytes);
    assert_eq!(headers.len(), 5);
    assert!(headers.iter().all(|h| h.1 >= 45 && h.2), "{headers:?}");
    assert_round_trip(MatrixFormat::Npz, &m, &bytes);
}

/// The same matrix gives the same bytes (no clock in the ZIP records).
#[test]
fn output_is_reproducible() {
    let m = irregular();
    for format in ALL {
        assert_eq!(write(format, &m, &[]), write(format, &m, &[]), "{format:?}");
    }
}

/// Whether `RADIOSITY_REQUIRE_PYTHON=1` demands python3 with NumPy and SciPy.
fn python_required() -> bool {
    std::env::var("RADIOSITY_REQUIRE_PYTHON").is_ok_and(|v| v == "1")
}

/// Run `python3 -c script args…` and assert it succeeds. When python3, NumPy or SciPy is
/// missing, say so on stderr and return false, unless `RADIOSITY_REQUIRE_PYTHON=1`
/// demands them: then fail.
fn python(script: &str, args: &[&str]) -> bool {
    let probe = Command::new("python3")
        .args(["-c", "import numpy, scipy.sparse, scipy.io"])
        .output();
    let missing = match probe {
        Err(e) => Some(format!("python3 cannot be run ({e})")),
        Ok(o) if !o.status.success() => Some(format!(
            "python3 has no NumPy or SciPy ({})",
            String::from_utf8_lossy(&o.stderr)
                .trim()
                .lines()
                .last()
                .unwrap_or("")
        )),
        Ok(_) => None,
    };
    if let Some(why) = missing {
        assert!(!python_required(), "RADIOSITY_REQUIRE_PYTHON=1, but {why}");
        eprintln!("skipped: {why}");
        return false;
    }
    let out = Command::new("python3")
        .arg("-c")
        .arg(script)
        .args(args)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "python3 check failed:\n{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    true
}

/// Python's `zipfile` sees ZIP64 extra fields and version 4.5 on every entry of a forced
/// ZIP64 archive, and `scipy.sparse.load_npz` reads back the same CSR arrays, the values
/// bit for bit (compared as stored: a dense copy would turn the stored -0 into +0).
#[test]
fn scipy_reads_zip64_npz() {
    let m = irregular();
    let path = std::env::temp_dir().join(format!(
        "radiosity-io-zip64-{}-{:?}.npz",
        std::process::id(),
        std::thread::current().id()
    ));
    std::fs::write(&path, zip64_bytes(&m)).unwrap();
    let list = |v: Vec<String>| v.join(",");
    let script = r#"
import sys, zipfile
import numpy as np, scipy.sparse as sp
path, shape, indptr, indices, data = sys.argv[1:]
ints = lambda s: [int(x) for x in s.split(',')]
with zipfile.ZipFile(path) as z:
    infos = z.infolist()
    assert [i.filename for i in infos] == ['indices.npy', 'indptr.npy', 'format.npy', 'shape.npy', 'data.npy'], infos
    for i in infos:
        assert i.compress_type == zipfile.ZIP_STORED, i
        assert i.extract_version >= 45, (i.filename, i.extract_version)
        assert i.extra[:2] == b'\x01\x00', (i.filename, i.extra)
    assert z.testzip() is None
m = sp.load_npz(path)
assert m.format == 'csr' and m.shape == tuple(ints(shape)), (m.format, m.shape)
assert m.indptr.tolist() == ints(indptr), m.indptr
assert m.indices.tolist() == ints(indices), m.indices
assert m.data.dtype == np.float64, m.data.dtype
assert m.data.view(np.uint64).tolist() == ints(data), m.data
"#;
    let ran = python(
        script,
        &[
            path.to_str().unwrap(),
            &format!("{},{}", m.rows, m.cols),
            &list(m.indptr.iter().map(|x| x.to_string()).collect()),
            &list(m.indices.iter().map(|x| x.to_string()).collect()),
            &list(bits(&m.data).iter().map(|x| x.to_string()).collect()),
        ],
    );
    let _ = std::fs::remove_file(&path);
    if ran {
        eprintln!("scipy read the ZIP64 npz");
    }
}

/// NPY is exact; NPZ is an upper bound within the documented margin, with and without
/// ZIP64; CSV and MTX are within a third of the real size for typical view factors; huge
/// shapes neither overflow nor allocate.
#[test]
fn estimated_bytes_exact_for_npy_bound_for_npz_close_for_text() {
    let m = irregular();
    let npy = write(MatrixFormat::Npy, &m, &[]).len() as u64;
    assert_eq!(estimated_bytes(MatrixFormat::Npy, &m.as_ref()), npy);
    let npz_bound = estimated_bytes(MatrixFormat::Npz, &m.as_ref());
    for len in [
        write(MatrixFormat::Npz, &m, &[]).len() as u64,
        zip64_bytes(&m).len() as u64,
    ] {
        assert!(
            (len..len + 850).contains(&npz_bound),
            "{npz_bound} for {len}"
        );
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

/// NaN and infinities are refused, naming the entry, before a byte is written.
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

/// Each way of breaking the compressed rows is an InvalidInput error, nothing written.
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

/// A dense file of 2^64 bytes or more is refused up front (NPY's shape product would
/// overflow), while the sparse formats write the same empty matrix.
#[test]
fn dense_shape_past_2_64_bytes_is_refused() {
    let m = Csr {
        rows: 2,
        cols: usize::MAX / 8,
        indptr: vec![0, 0, 0],
        indices: vec![],
        data: vec![],
    };
    for format in ALL {
        let mut out = Vec::new();
        let res = write_matrix(&mut out, format, &m.as_ref(), &[]);
        if format.is_sparse() {
            res.unwrap();
        } else {
            let e = res.unwrap_err();
            assert_eq!(e.kind(), io::ErrorKind::InvalidInput, "{format:?}: {e}");
            assert!(e.to_string().contains("too large"), "{e}");
            assert!(out.is_empty());
        }
    }
}

/// A writer that takes `left` bytes, then fails.
struct Failing {
    left: usize,
}

impl Write for Failing {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        if self.left == 0 {
            return Err(io::Error::other("disk full"));
        }
        let n = buf.len().min(self.left);
        self.left -= n;
        Ok(n)
    }

    fn flush(&mut self) -> io::Result<()> {
        Ok(())
    }
}

/// A target that fails part way gives its error back, in every format and at every
/// byte, never a panic and never a success.
#[test]
fn write_errors_of_the_target_are_returned() {
    let m = irregular();
    for format in ALL {
        let len = write(format, &m, &["c".into()]).len();
        for left in 0..len {
            let e = write_matrix(Failing { left }, format, &m.as_ref(), &["c".into()])
                .expect_err("a short write must fail");
            assert!(
                e.to_string().contains("disk full"),
                "{format:?} at {left}: {e}"
            );
        }
        write_matrix(Failing { left: len }, format, &m.as_ref(), &["c".into()]).unwrap();
    }
}

/// The format follows the extension, in any case; anything else is none.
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
