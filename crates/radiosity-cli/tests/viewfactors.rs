//! Integration tests of `radiosity viewfactors` and `radiosity heat`, run as the binary:
//! physics checks, not snapshots.
//!
//! * The unit cube against the closed forms for parallel and perpendicular unit squares
//!   (Howell C-11, C-14), in every matrix format, with its error file.
//! * NumPy and SciPy themselves read every format of a 1×1×2 box (skipped without them,
//!   unless `RADIOSITY_REQUIRE_PYTHON=1`, as CI sets it).
//! * Additivity: a cube split into k×k quads per wall, grouped by wall (`--groups`) or
//!   split by `--max-face-size`, gives the same wall-to-wall factors.
//! * The Cornell box (open at the front): light → floor with and without occlusion,
//!   occluded ≤ unoccluded, reciprocity, row sums below 1, the rows CSV.
//! * `--enforce closure`: a warning on an open mesh, row sums 1 and reciprocity after it
//!   on closed ones (one with sampled visibility, which leaves real closure errors).
//! * Results do not depend on `--threads`.
//! * Bad input fails cleanly: non-zero exit, one `error:` line naming the problem, and no
//!   output file left behind.
//! * `radiosity heat` against the gray-body exchange in a black enclosure, an adiabatic
//!   (re-radiating) face against its two-unknown hand solution, TOML and CSV conditions
//!   giving the same file, per-group output, bad conditions.
//!
//! Every test runs the binary in its own fresh directory under the system temp dir
//! (removed at the end; kept, and named on stderr, when the test fails).

mod common;
use common::matrix::Dense;
use common::*;
use std::f64::consts::PI;
use std::fs;
use std::path::Path;

/// Howell's tabulated values (10 digits) for unit squares.
const HOWELL_OPPOSITE: f64 = 0.1998248957;
const HOWELL_ADJACENT: f64 = 0.2000437761;

/// Stefan–Boltzmann constant, W/(m² K⁴) (CODATA 2018, exact in SI).
const SIGMA: f64 = 5.670374419e-8;

// ---------------------------------------------------------------------------------------
// Helpers: matrices, CSV, JSON
// ---------------------------------------------------------------------------------------

/// A matrix file written by the binary, read back by its extension.
fn read_matrix(path: &Path) -> Dense {
    let bytes = fs::read(path).unwrap_or_else(|e| panic!("read {}: {e}", path.display()));
    let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("");
    let text = || String::from_utf8(bytes.clone()).expect("a text matrix is UTF-8");
    let m = match ext {
        "npy" => matrix::read_npy(&bytes),
        "npz" => matrix::read_npz(&bytes),
        "csv" => matrix::read_csv(&text()),
        "mtx" => matrix::read_mtx(&text()),
        _ => panic!("{}: not a matrix file", path.display()),
    }
    .unwrap_or_else(|e| panic!("read {} back: {e}", path.display()));
    assert_eq!(m.values.len(), m.rows * m.cols, "{}", path.display());
    assert_eq!(m.rows, m.cols, "{}: not square", path.display());
    m
}

fn at(m: &Dense, i: usize, j: usize) -> f64 {
    m.values[i * m.cols + j]
}

fn row_sum(m: &Dense, i: usize) -> f64 {
    m.values[i * m.cols..(i + 1) * m.cols].iter().sum()
}

/// Largest |a − b| over all entries (same shape required).
fn max_diff(a: &Dense, b: &Dense) -> f64 {
    assert_eq!((a.rows, a.cols), (b.rows, b.cols), "shapes differ");
    a.values
        .iter()
        .zip(&b.values)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

/// Largest |1 − row sum|.
fn closure_error(m: &Dense) -> f64 {
    (0..m.rows)
        .map(|i| (1.0 - row_sum(m, i)).abs())
        .fold(0.0, f64::max)
}

/// Largest |A_i F_ij − A_j F_ji| (m²).
fn reciprocity_error(m: &Dense, areas: &[f64]) -> f64 {
    assert_eq!(areas.len(), m.rows);
    let mut worst = 0.0f64;
    for i in 0..m.rows {
        for j in 0..m.rows {
            worst = worst.max((areas[i] * at(m, i, j) - areas[j] * at(m, j, i)).abs());
        }
    }
    worst
}

/// Group a face matrix: F_GH = Σ_{i∈G} A_i Σ_{j∈H} F_ij / A_G, groups in `names` order.
fn group_matrix(m: &Dense, areas: &[f64], group: &[String], names: &[&str]) -> Dense {
    let g = names.len();
    let idx: Vec<usize> = group
        .iter()
        .map(|s| {
            names
                .iter()
                .position(|n| n == s)
                .unwrap_or_else(|| panic!("group {s} not in {names:?}"))
        })
        .collect();
    let mut v = vec![0.0; g * g];
    let mut area = vec![0.0; g];
    for i in 0..m.rows {
        area[idx[i]] += areas[i];
        for j in 0..m.cols {
            v[idx[i] * g + idx[j]] += areas[i] * at(m, i, j);
        }
    }
    for (r, a) in area.iter().enumerate() {
        for x in &mut v[r * g..(r + 1) * g] {
            *x /= a;
        }
    }
    Dense {
        rows: g,
        cols: g,
        values: v,
    }
}

/// One column of a CSV table, by header name.
fn column<'a>(table: &'a (Vec<String>, Vec<Vec<String>>), name: &str) -> Vec<&'a str> {
    let k = table
        .0
        .iter()
        .position(|h| h == name)
        .unwrap_or_else(|| panic!("no column {name} in {:?}", table.0));
    table.1.iter().map(|r| r[k].as_str()).collect()
}

fn numbers(col: &[&str]) -> Vec<f64> {
    col.iter()
        .map(|s| {
            s.parse::<f64>()
                .unwrap_or_else(|_| panic!("{s:?} is not a number"))
        })
        .collect()
}

fn num(v: &serde_json::Value, key: &str) -> f64 {
    v[key]
        .as_f64()
        .unwrap_or_else(|| panic!("{key} should be a number, is {}", v[key]))
}

// ---------------------------------------------------------------------------------------
// Helpers: meshes and closed forms
// ---------------------------------------------------------------------------------------

/// Names of the cube's walls, in the order they are written: z = 0, z = 1, x = 0, x = 1,
/// y = 0, y = 1.
const WALLS: [&str; 6] = ["floor", "ceiling", "x0", "x1", "y0", "y1"];

/// Wall index of the wall opposite wall `w`.
fn opposite(w: usize) -> usize {
    w ^ 1
}

/// A polygon mesh written as OBJ: vertices, then per object an `o` line and its faces.
struct Mesh {
    vertices: Vec<[f64; 3]>,
    /// Objects: name and faces (0-based vertex indices).
    objects: Vec<(String, Vec<Vec<usize>>)>,
}

impl Mesh {
    /// The closed unit cube (m), each wall split into k×k quads, normals into the box
    /// (counter-clockwise seen from inside), vertices shared, one object per wall
    /// ([`WALLS`]); faces wall after wall, each wall's quads row after row.
    fn cube(k: usize) -> Mesh {
        let mut index = std::collections::HashMap::new();
        let mut vertices = Vec::new();
        let mut objects = Vec::new();
        for (w, name) in WALLS.iter().enumerate() {
            let (axis, side) = (w / 2, w % 2);
            let walls = [2, 0, 1]; // floor/ceiling: z, then x, then y
            let a = walls[axis];
            // (u, v, normal axis) right-handed: e_u × e_v = +e_a.
            let (u, v) = ((a + 1) % 3, (a + 2) % 3);
            let mut faces = Vec::new();
            for r in 0..k {
                for c in 0..k {
                    let mut quad = [(c, r), (c + 1, r), (c + 1, r + 1), (c, r + 1)];
                    if side == 1 {
                        // The far wall faces −e_a: wind the other way.
                        quad = [quad[0], quad[3], quad[2], quad[1]];
                    }
                    let ids = quad
                        .iter()
                        .map(|&(cu, cv)| {
                            let mut p = [0usize; 3];
                            p[a] = side * k;
                            p[u] = cu;
                            p[v] = cv;
                            *index.entry(p).or_insert_with(|| {
                                vertices.push(p.map(|x| x as f64 / k as f64));
                                vertices.len() - 1
                            })
                        })
                        .collect();
                    faces.push(ids);
                }
            }
            objects.push((name.to_string(), faces));
        }
        Mesh { vertices, objects }
    }

    fn add_vertex(&mut self, p: [f64; 3]) -> usize {
        self.vertices.push(p);
        self.vertices.len() - 1
    }

    fn obj(&self) -> String {
        let mut s = String::new();
        for p in &self.vertices {
            s.push_str(&format!("v {} {} {}\n", p[0], p[1], p[2]));
        }
        for (name, faces) in &self.objects {
            s.push_str(&format!("o {name}\n"));
            for f in faces {
                let ids: Vec<String> = f.iter().map(|i| (i + 1).to_string()).collect();
                s.push_str(&format!("f {}\n", ids.join(" ")));
            }
        }
        s
    }

    /// The 1-based line of face `face` of object `object` in [`Mesh::obj`].
    fn face_line(&self, object: usize, face: usize) -> usize {
        let before: usize = self.objects[..object].iter().map(|o| 1 + o.1.len()).sum();
        self.vertices.len() + before + 1 + face + 1
    }
}

/// View factor between two directly opposed parallel rectangles a × b at distance c
/// (Howell C-11).
fn f_parallel(a: f64, b: f64, c: f64) -> f64 {
    let (x, y) = (a / c, b / c);
    let (x2, y2) = (x * x, y * y);
    2.0 / (PI * x * y)
        * ((((1.0 + x2) * (1.0 + y2)) / (1.0 + x2 + y2)).sqrt().ln()
            + x * (1.0 + y2).sqrt() * (x / (1.0 + y2).sqrt()).atan()
            + y * (1.0 + x2).sqrt() * (y / (1.0 + x2).sqrt()).atan()
            - x * x.atan()
            - y * y.atan())
}

/// View factor from a rectangle w × l to a perpendicular rectangle h × l sharing the
/// edge of length l (Howell C-14).
fn f_perpendicular(w: f64, h: f64, l: f64) -> f64 {
    let (w, h) = (w / l, h / l);
    let (w2, h2) = (w * w, h * h);
    let s = w2 + h2;
    let log = 0.25
        * ((((1.0 + w2) * (1.0 + h2)) / (1.0 + s)).ln()
            + w2 * ((w2 * (1.0 + s)) / ((1.0 + w2) * s)).ln()
            + h2 * ((h2 * (1.0 + s)) / ((1.0 + h2) * s)).ln());
    (w * (1.0 / w).atan() + h * (1.0 / h).atan() - s.sqrt() * (1.0 / s.sqrt()).atan() + log)
        / (PI * w)
}

/// The exact 6 × 6 wall-to-wall matrix of the unit cube, walls in [`WALLS`] order.
fn cube_exact() -> Dense {
    let (opp, adj) = (f_parallel(1.0, 1.0, 1.0), f_perpendicular(1.0, 1.0, 1.0));
    let mut values = vec![0.0; 36];
    for i in 0..6 {
        for j in 0..6 {
            values[i * 6 + j] = if i == j {
                0.0
            } else if j == opposite(i) {
                opp
            } else {
                adj
            };
        }
    }
    Dense {
        rows: 6,
        cols: 6,
        values,
    }
}

/// Write the k×k cube as `name` and return the mesh.
fn write_cube(dir: &TempDir, name: &str, k: usize) -> Mesh {
    let m = Mesh::cube(k);
    dir.write(name, m.obj());
    m
}

// ---------------------------------------------------------------------------------------
// 1. The unit cube in every format, and its errors
// ---------------------------------------------------------------------------------------

#[test]
fn closed_forms_match_howell() {
    // The references the other tests use, against the tabulated values.
    assert!((f_parallel(1.0, 1.0, 1.0) - HOWELL_OPPOSITE).abs() < 1e-10);
    assert!((f_perpendicular(1.0, 1.0, 1.0) - HOWELL_ADJACENT).abs() < 1e-10);
    // And the closed forms are consistent: a cube wall sees the other five, nothing else.
    let sum = f_parallel(1.0, 1.0, 1.0) + 4.0 * f_perpendicular(1.0, 1.0, 1.0);
    assert!((sum - 1.0).abs() < 1e-14, "{sum}");
    // Non-square cases, by reciprocity of the perpendicular pair: A_1 F_12 = A_2 F_21.
    let (w, h, l) = (0.7, 1.9, 1.3);
    let a = w * l * f_perpendicular(w, h, l);
    let b = h * l * f_perpendicular(h, w, l);
    assert!((a - b).abs() < 1e-14, "{a} {b}");
}

#[test]
fn unit_cube_matches_closed_forms_in_every_format() {
    let dir = TempDir::new("cube1");
    write_cube(&dir, "cube.obj", 1);
    let run = ok(
        &dir,
        &[
            "viewfactors",
            "cube.obj",
            "-o",
            "F.npy",
            "--errors",
            "E.npy",
        ],
    );
    run.assert_stderr_has("no visibility needed");
    let f = read_matrix(&dir.join("F.npy"));
    assert_eq!((f.rows, f.cols), (6, 6));
    let exact = cube_exact();
    for i in 0..6 {
        assert_eq!(at(&f, i, i), 0.0, "F_{i}{i}");
        assert!(
            (row_sum(&f, i) - 1.0).abs() < 1e-9,
            "row {i} sums to {}",
            row_sum(&f, i)
        );
        for j in 0..6 {
            if i == j {
                continue;
            }
            let howell = if j == opposite(i) {
                HOWELL_OPPOSITE
            } else {
                HOWELL_ADJACENT
            };
            assert!(
                (at(&f, i, j) - howell).abs() < 1e-9,
                "F_{i}{j} = {} vs Howell {howell}",
                at(&f, i, j)
            );
        }
    }
    // The estimated errors: same shape, non-negative, and bounds on the true error.
    let e = read_matrix(&dir.join("E.npy"));
    assert_eq!((e.rows, e.cols), (6, 6));
    for i in 0..6 {
        for j in 0..6 {
            let err = at(&e, i, j);
            let actual = (at(&f, i, j) - at(&exact, i, j)).abs();
            assert!(err >= 0.0 && err.is_finite(), "E_{i}{j} = {err}");
            // 1e-16: the closed form's own rounding.
            assert!(
                err + 1e-16 >= actual,
                "E_{i}{j} = {err:e} < |F − exact| = {actual:e}"
            );
        }
    }
    // The same matrix in every format, bit for bit; the error file in another format too.
    for (out, err) in [("F.csv", "E.mtx"), ("F.mtx", "E.npz"), ("F.npz", "E.csv")] {
        ok(
            &dir,
            &["viewfactors", "cube.obj", "-o", out, "--errors", err],
        );
        let g = read_matrix(&dir.join(out));
        assert_eq!((g.rows, g.cols), (6, 6), "{out}");
        for (k, (a, b)) in f.values.iter().zip(&g.values).enumerate() {
            assert_eq!(a.to_bits(), b.to_bits(), "{out}: entry {k}: {a} vs {b}");
        }
        let g = read_matrix(&dir.join(err));
        for (k, (a, b)) in e.values.iter().zip(&g.values).enumerate() {
            assert_eq!(a.to_bits(), b.to_bits(), "{err}: entry {k}: {a} vs {b}");
        }
    }
}

/// The exact 6 × 6 wall-to-wall matrix of the 1 × 1 × 2 box (the unit cube stretched to
/// height 2), walls in [`WALLS`] order: floor and ceiling are 1 × 1, the sides 1 × 2.
fn tall_box_exact() -> Dense {
    let end = |w: usize| w < 2;
    let mut values = vec![0.0; 36];
    for i in 0..6 {
        for j in 0..6 {
            values[i * 6 + j] = if i == j {
                0.0
            } else if j == opposite(i) && end(i) {
                f_parallel(1.0, 1.0, 2.0)
            } else if j == opposite(i) {
                f_parallel(1.0, 2.0, 1.0)
            } else if end(i) {
                // End to side: they share an edge of length 1; the end reaches 1 from
                // it, the side 2 (and the other way round below).
                f_perpendicular(1.0, 2.0, 1.0)
            } else if end(j) {
                f_perpendicular(2.0, 1.0, 1.0)
            } else {
                // Two sides share the long edge, of length 2.
                f_perpendicular(1.0, 1.0, 2.0)
            };
        }
    }
    Dense {
        rows: 6,
        cols: 6,
        values,
    }
}

/// NumPy and SciPy themselves read the four files of the 1 × 1 × 2 box: `numpy.load`
/// (NPY), `scipy.sparse.load_npz` (NPZ), `scipy.io.mmread` (MTX) and `numpy.loadtxt`
/// (CSV) each give the matrix the Rust reader sees (bit for bit for NPY and CSV), with
/// the closed forms to 1e-9, row sums 1 and reciprocity A_i F_ij = A_j F_ji with the
/// areas of the rows file. Passes with a note on stderr where python3, NumPy or SciPy is
/// missing, unless `RADIOSITY_REQUIRE_PYTHON=1`.
#[test]
fn numpy_and_scipy_read_every_matrix_format() {
    let dir = TempDir::new("numpy-scipy");
    let mut tall = Mesh::cube(1);
    for p in &mut tall.vertices {
        p[2] *= 2.0;
    }
    dir.write("box.obj", tall.obj());
    ok(
        &dir,
        &[
            "viewfactors",
            "box.obj",
            "-o",
            "F.npy",
            "--rows",
            "rows.csv",
        ],
    );
    for out in ["F.npz", "F.mtx", "F.csv"] {
        ok(&dir, &["viewfactors", "box.obj", "-o", out]);
    }
    // The Rust side of the comparison, checked here too.
    let f = read_matrix(&dir.join("F.npy"));
    let exact = tall_box_exact();
    assert!(max_diff(&f, &exact) < 1e-9, "{f:?}\nvs\n{exact:?}");
    let bits = |m: &Dense| {
        let b: Vec<String> = m.values.iter().map(|x| x.to_bits().to_string()).collect();
        b.join(",")
    };
    let script = r#"
import sys
import numpy as np, scipy.sparse as sp, scipy.io as sio
d, rust, exact = sys.argv[1], sys.argv[2], sys.argv[3]
floats = lambda s: np.array([int(b) for b in s.split(',')], dtype=np.uint64).view(np.float64).reshape(6, 6)
rust, exact = floats(rust), floats(exact)
npy = np.load(d + '/F.npy')
assert npy.dtype == np.float64 and npy.shape == (6, 6) and npy.flags.c_contiguous, (npy.dtype, npy.shape)
npz = sp.load_npz(d + '/F.npz')
assert npz.format == 'csr' and npz.shape == (6, 6) and npz.dtype == np.float64, (npz.format, npz.shape)
mtx = sio.mmread(d + '/F.mtx')
assert sp.issparse(mtx) and mtx.shape == (6, 6), (type(mtx), mtx.shape)
assert npz.nnz == mtx.nnz >= np.count_nonzero(rust), (npz.nnz, mtx.nnz)
csv = np.loadtxt(d + '/F.csv', delimiter=',')
assert csv.shape == (6, 6), csv.shape
area = np.loadtxt(d + '/rows.csv', delimiter=',', skiprows=1, usecols=3)
assert np.array_equal(area, [1, 1, 2, 2, 2, 2]), area
for name, m, same_bits in [('npy', npy, True), ('npz', npz.toarray(), False), ('mtx', mtx.toarray(), False), ('csv', csv, True)]:
    if same_bits:
        assert np.array_equal(m.view(np.uint64), rust.view(np.uint64)), (name, m - rust)
    else:
        assert np.array_equal(m, rust), (name, m - rust)
    assert np.abs(m - exact).max() < 1e-9, (name, m - exact)
    assert np.abs(m.sum(axis=1) - 1).max() < 1e-9, (name, m.sum(axis=1))
    flux = area[:, None] * m
    assert np.abs(flux - flux.T).max() < 1e-9, (name, flux - flux.T)
"#;
    let d = dir.path.to_str().expect("a UTF-8 temp path");
    if python(script, &[d, &bits(&f), &bits(&exact)]) {
        eprintln!("NumPy and SciPy read F.npy, F.npz, F.mtx and F.csv");
    }
}

// ---------------------------------------------------------------------------------------
// 2. Groups: additivity, "(other)", the report
// ---------------------------------------------------------------------------------------

#[test]
fn split_cube_grouped_by_wall_equals_the_unit_cube() {
    let dir = TempDir::new("cube3-groups");
    write_cube(&dir, "cube1.obj", 1);
    write_cube(&dir, "cube3.obj", 3);
    ok(&dir, &["viewfactors", "cube1.obj", "-o", "F1.npy"]);
    let f1 = read_matrix(&dir.join("F1.npy"));

    ok(
        &dir,
        &[
            "viewfactors",
            "cube3.obj",
            "-o",
            "G.npy",
            "--groups",
            "all",
            "--report",
            "R.json",
            "--rows",
            "rows.csv",
        ],
    );
    let g = read_matrix(&dir.join("G.npy"));
    assert_eq!((g.rows, g.cols), (6, 6));
    let d = max_diff(&g, &f1);
    assert!(
        d < 1e-9,
        "grouped 3×3 cube differs from the unit cube by {d:e}"
    );
    assert!(max_diff(&g, &cube_exact()) < 1e-9);

    let r = read_json(&dir.join("R.json"));
    assert_eq!(r["rows"], 6);
    assert_eq!(r["grouped"], true);
    let names: Vec<&str> = r["names"]
        .as_array()
        .expect("names")
        .iter()
        .map(|v| v.as_str().expect("a name"))
        .collect();
    assert_eq!(names, WALLS);
    let areas: Vec<f64> = r["areas_m2"]
        .as_array()
        .expect("areas_m2")
        .iter()
        .map(|v| v.as_f64().expect("an area"))
        .collect();
    assert_eq!(areas.len(), 6);
    for a in &areas {
        assert!((a - 1.0).abs() < 1e-12, "wall area {a}");
    }
    assert!(
        num(&r, "closure_error_max") < 1e-9,
        "{}",
        r["closure_error_max"]
    );
    assert!(
        num(&r, "reciprocity_error") < 1e-12,
        "{}",
        r["reciprocity_error"]
    );
    assert!(num(&r, "row_sum_min") > 1.0 - 1e-9 && num(&r, "row_sum_max") < 1.0 + 1e-9);
    // The report's closure agrees with the matrix written.
    assert!((closure_error(&g) - num(&r, "closure_error_max")).abs() < 1e-12);
    // 54 faces: 1431 pairs, of which the coplanar ones on each wall (6 × C(9,2)) are 0.
    assert_eq!(r["pairs"], 54 * 53 / 2);
    assert!(r["zero_pairs"].as_u64().expect("zero_pairs") >= 6 * 36);
    // Rows CSV of groups: the group names, no input face, areas 1.
    let rows = read_csv(&dir.join("rows.csv"));
    assert_eq!(column(&rows, "group"), WALLS);
    assert!(column(&rows, "input_face").iter().all(|s| s.is_empty()));

    // Two groups listed: the rest goes to "(other)", rows still sum to 1.
    ok(
        &dir,
        &[
            "viewfactors",
            "cube3.obj",
            "-o",
            "H.csv",
            "--groups",
            "floor,ceiling",
            "--report",
            "R2.json",
        ],
    );
    let h = read_matrix(&dir.join("H.csv"));
    assert_eq!((h.rows, h.cols), (3, 3));
    for i in 0..3 {
        assert!(
            (row_sum(&h, i) - 1.0).abs() < 1e-9,
            "row {i}: {}",
            row_sum(&h, i)
        );
    }
    let r2 = read_json(&dir.join("R2.json"));
    assert_eq!(
        r2["names"],
        serde_json::json!(["floor", "ceiling", "(other)"])
    );
    let a2 = r2["areas_m2"].as_array().expect("areas");
    assert!(
        (a2[2].as_f64().unwrap() - 4.0).abs() < 1e-12,
        "(other) area {}",
        a2[2]
    );
    // Exact grouped values: floor → ceiling F_opp, floor → four side walls 4 F_adj,
    // side walls → floor F_adj (reciprocity, A = 4), side walls → themselves F_opp + 2 F_adj.
    let (opp, adj) = (f_parallel(1.0, 1.0, 1.0), f_perpendicular(1.0, 1.0, 1.0));
    let expect = [
        [0.0, opp, 4.0 * adj],
        [opp, 0.0, 4.0 * adj],
        [adj, adj, opp + 2.0 * adj],
    ];
    for (i, row) in expect.iter().enumerate() {
        for (j, &x) in row.iter().enumerate() {
            assert!(
                (at(&h, i, j) - x).abs() < 1e-9,
                "grouped F_{i}{j} = {} vs {x}",
                at(&h, i, j)
            );
        }
    }
}

// ---------------------------------------------------------------------------------------
// 3. The Cornell box: occlusion, openness, rows CSV
// ---------------------------------------------------------------------------------------

/// The rows CSV's groups, areas and row sums.
struct Rows {
    group: Vec<String>,
    area: Vec<f64>,
    row_sum: Vec<f64>,
    row_sum_error: Vec<f64>,
    input_face: Vec<String>,
}

fn read_rows(path: &Path) -> Rows {
    let t = read_csv(path);
    assert_eq!(
        t.0,
        [
            "index",
            "group",
            "input_face",
            "area_m2",
            "row_sum",
            "row_sum_error"
        ]
    );
    let index = numbers(&column(&t, "index"));
    assert!(index.iter().enumerate().all(|(i, &x)| x == i as f64));
    Rows {
        group: column(&t, "group").iter().map(|s| s.to_string()).collect(),
        area: numbers(&column(&t, "area_m2")),
        row_sum: numbers(&column(&t, "row_sum")),
        row_sum_error: numbers(&column(&t, "row_sum_error")),
        input_face: column(&t, "input_face")
            .iter()
            .map(|s| s.to_string())
            .collect(),
    }
}

fn only(rows: &Rows, group: &str) -> usize {
    let i: Vec<usize> = (0..rows.group.len())
        .filter(|&i| rows.group[i] == group)
        .collect();
    assert_eq!(i.len(), 1, "{group}: rows {i:?}");
    i[0]
}

/// Σ_j∈group F_ij.
fn to_group(f: &Dense, rows: &Rows, i: usize, group: &str) -> f64 {
    let cols: Vec<usize> = (0..rows.group.len())
        .filter(|&j| rows.group[j] == group)
        .collect();
    assert!(!cols.is_empty(), "no {group} rows");
    cols.iter().map(|&j| at(f, i, j)).sum()
}

#[test]
fn cornell_box_light_to_floor_with_and_without_occlusion() {
    let dir = TempDir::new("cornell");
    let run = ok(&dir, &["viewfactors", "-o", "F.mtx", "--rows", "rows.csv"]);
    run.assert_stderr_has("visibility sampled");
    ok(
        &dir,
        &[
            "viewfactors",
            "-o",
            "U.mtx",
            "--rows",
            "urows.csv",
            "--occlusion",
            "never",
        ],
    );
    let f = read_matrix(&dir.join("F.mtx"));
    let u = read_matrix(&dir.join("U.mtx"));
    let rows = read_rows(&dir.join("rows.csv"));
    let n = f.rows;
    assert_eq!(rows.group.len(), n);
    assert_eq!(u.rows, n);

    let light = only(&rows, "light");
    let occluded = to_group(&f, &rows, light, "floor");
    let unoccluded = to_group(&u, &rows, light, "floor");
    eprintln!("Cornell box F(light → floor): {occluded} occluded, {unoccluded} unoccluded");
    assert!(
        (occluded - 0.1232).abs() < 0.003,
        "occluded F(light → floor) = {occluded}"
    );
    assert!(
        (unoccluded - 0.241536).abs() < 1e-5,
        "unoccluded F(light → floor) = {unoccluded}"
    );

    // Occlusion only removes energy, and it does remove some.
    let mut reduced = 0;
    for i in 0..n {
        for j in 0..n {
            let (a, b) = (at(&f, i, j), at(&u, i, j));
            assert!(
                a >= 0.0 && a <= b + 1e-12,
                "F_{i}{j}: occluded {a} > unoccluded {b}"
            );
            if a < b - 1e-6 {
                reduced += 1;
            }
        }
    }
    assert!(reduced > 0, "no entry was reduced by occlusion");
    // Reciprocity holds after occlusion too.
    let rec = reciprocity_error(&f, &rows.area);
    assert!(rec < 1e-12, "reciprocity error {rec:e} m²");

    // Open at the front: nothing sums above 1, and the box's own walls (which all see
    // the opening) well below it.
    for i in 0..n {
        let s = row_sum(&f, i);
        assert!(s <= 1.0 + 1e-9, "row {i} ({}) sums to {s}", rows.group[i]);
        if [
            "floor",
            "ceiling",
            "light",
            "back_wall",
            "green_wall",
            "red_wall",
        ]
        .contains(&rows.group[i].as_str())
        {
            assert!(s < 0.95, "row {i} ({}) sums to {s}", rows.group[i]);
        }
        // The rows CSV agrees with the matrix.
        assert!(
            (rows.row_sum[i] - s).abs() < 1e-12,
            "row {i}: rows.csv {} vs matrix {s}",
            rows.row_sum[i]
        );
        assert!(rows.row_sum_error[i] >= 0.0);
        assert_eq!(
            rows.input_face[i],
            i.to_string(),
            "no subdivision: face = row"
        );
    }
    let floor_area: f64 = (0..n)
        .filter(|&i| rows.group[i] == "floor")
        .map(|i| rows.area[i])
        .sum();
    assert!(
        (floor_area - 0.308231).abs() < 1e-6,
        "floor area {floor_area}"
    );
    // The unoccluded rows agree with the occluded ones on structure.
    let urows = read_rows(&dir.join("urows.csv"));
    assert_eq!(urows.group, rows.group);
    assert_eq!(urows.area, rows.area);
}

// ---------------------------------------------------------------------------------------
// 4. --enforce closure
// ---------------------------------------------------------------------------------------

/// Areas of the rows, from a report.
fn report_areas(path: &Path) -> Vec<f64> {
    read_json(path)["areas_m2"]
        .as_array()
        .expect("areas_m2")
        .iter()
        .map(|v| v.as_f64().expect("an area"))
        .collect()
}

#[test]
fn enforce_closure_warns_on_an_open_mesh() {
    let dir = TempDir::new("enforce-open");
    let run = ok(
        &dir,
        &[
            "viewfactors",
            "-o",
            "F.npy",
            "--enforce",
            "closure",
            "--report",
            "R.json",
        ],
    );
    run.assert_stderr_has("open");
    assert!(
        run.warning_lines().iter().any(|w| w.contains("looks open")),
        "{}",
        run.describe()
    );
    let f = read_matrix(&dir.join("F.npy"));
    let c = closure_error(&f);
    assert!(c < 1e-9, "closure after --enforce closure: {c:e}");
    assert!(f.values.iter().all(|&x| x >= 0.0));
    let rec = reciprocity_error(&f, &report_areas(&dir.join("R.json")));
    assert!(
        rec < 1e-12,
        "reciprocity after --enforce closure: {rec:e} m²"
    );
}

#[test]
fn enforce_closure_on_closed_meshes() {
    let dir = TempDir::new("enforce-closed");
    write_cube(&dir, "cube2.obj", 2);
    let common = ["viewfactors", "cube2.obj", "--tolerance", "1e-3"];
    ok(&dir, &[&common[..], &["-o", "P.npy"]].concat());
    let run = ok(
        &dir,
        &[&common[..], &["-o", "F.npy", "--enforce", "closure"]].concat(),
    );
    run.assert_stderr_lacks("looks open");
    run.assert_stderr_has("enforced closure");
    let p = read_matrix(&dir.join("P.npy"));
    let f = read_matrix(&dir.join("F.npy"));
    assert_eq!((f.rows, f.cols), (24, 24));
    let c = closure_error(&f);
    assert!(c < 1e-10, "closure {c:e}");
    // All areas are 1/4 m²: reciprocity means a symmetric F.
    let mut asym = 0.0f64;
    for i in 0..24 {
        for j in 0..24 {
            asym = asym.max((at(&f, i, j) - at(&f, j, i)).abs());
        }
    }
    assert!(asym < 1e-12, "|F_ij − F_ji| up to {asym:e}");
    // The correction is small where the matrix was right already.
    let d = max_diff(&f, &p);
    assert!(d < 1e-9, "enforcing closure changed an entry by {d:e}");

    // A closed enclosure with sampled visibility: a two-sided plate floating in the cube.
    // Its sampled rows do not sum to 1; enforcing closure makes them, keeping
    // reciprocity.
    let mut m = Mesh::cube(2);
    let q =
        [[0.3, 0.3], [0.7, 0.3], [0.7, 0.7], [0.3, 0.7]].map(|[x, y]| m.add_vertex([x, y, 0.5]));
    m.objects.push((
        "plate".into(),
        vec![vec![q[0], q[1], q[2], q[3]], vec![q[0], q[3], q[2], q[1]]],
    ));
    dir.write("plate.obj", m.obj());
    let base = ["viewfactors", "plate.obj", "--report"];
    let run = ok(&dir, &[&base[..], &["R0.json", "-o", "Q0.npy"]].concat());
    run.assert_stderr_has("visibility sampled");
    let run = ok(
        &dir,
        &[
            &base[..],
            &["R1.json", "-o", "Q1.npy", "--enforce", "closure"],
        ]
        .concat(),
    );
    run.assert_stderr_lacks("looks open");
    let q0 = read_matrix(&dir.join("Q0.npy"));
    let q1 = read_matrix(&dir.join("Q1.npy"));
    let areas = report_areas(&dir.join("R1.json"));
    assert_eq!(q1.rows, 26);
    let before = closure_error(&q0);
    let after = closure_error(&q1);
    eprintln!("plate in cube: closure error {before:e} sampled, {after:e} enforced");
    assert!(
        before > 1e-5,
        "sampled rows should not close exactly: {before:e}"
    );
    assert!(before < 0.02, "{before:e}");
    assert!(after < 1e-10, "closure after enforcing {after:e}");
    let rec = reciprocity_error(&q1, &areas);
    assert!(rec < 1e-12, "reciprocity after enforcing: {rec:e} m²");
    assert!(q1.values.iter().all(|&x| x >= 0.0));
    let d = max_diff(&q0, &q1);
    assert!(d < 0.01, "the correction moved an entry by {d}");
    // The summary says the error estimates predate the correction and what it changed;
    // the report carries the change (its largest entry change is the one measured here).
    run.assert_stderr_has("estimated before --enforce closure");
    let r1: serde_json::Value =
        serde_json::from_slice(&dir.read("R1.json")).expect("the report is JSON");
    assert_eq!(r1["errors_are_before_enforce"], true);
    assert_eq!(r1["enforced"]["correction"], "closure");
    let max_change = r1["enforced"]["max_abs_change"].as_f64().unwrap();
    assert!(
        (max_change - d).abs() <= 1e-9 + 1e-6 * d,
        "{max_change} vs {d}"
    );
    assert!(r1["enforced"]["closure_error_after"].as_f64().unwrap() < 1e-10);
    let r0: serde_json::Value =
        serde_json::from_slice(&dir.read("R0.json")).expect("the report is JSON");
    assert!(r0["enforced"].is_null() && r0["errors_are_before_enforce"] == false);
}

// ---------------------------------------------------------------------------------------
// 5. Determinism
// ---------------------------------------------------------------------------------------

#[test]
fn results_do_not_depend_on_threads() {
    let dir = TempDir::new("threads");
    ok(&dir, &["viewfactors", "-o", "T1.npy", "--threads", "1"]);
    ok(&dir, &["viewfactors", "-o", "T2.npy", "--threads", "2"]);
    assert!(
        dir.read("T1.npy") == dir.read("T2.npy"),
        "--threads 1 and 2 differ"
    );
    // The comparison is not vacuous: visibility is sampled, and depends on the seed.
    ok(
        &dir,
        &[
            "viewfactors",
            "-o",
            "S2.npy",
            "--threads",
            "2",
            "--seed",
            "2",
        ],
    );
    assert!(
        dir.read("T1.npy") != dir.read("S2.npy"),
        "seed had no effect"
    );
}

// ---------------------------------------------------------------------------------------
// 6. --max-face-size
// ---------------------------------------------------------------------------------------

#[test]
fn max_face_size_splits_faces_and_sums_back() {
    let dir = TempDir::new("max-face-size");
    write_cube(&dir, "cube.obj", 1);
    ok(&dir, &["viewfactors", "cube.obj", "-o", "F1.npy"]);
    let run = ok(
        &dir,
        &[
            "viewfactors",
            "cube.obj",
            "-o",
            "F.npz",
            "--max-face-size",
            "0.5",
            "--rows",
            "rows.csv",
        ],
    );
    run.assert_stderr_has("24 faces (from 6 input faces)");
    let f1 = read_matrix(&dir.join("F1.npy"));
    let f = read_matrix(&dir.join("F.npz"));
    assert_eq!((f.rows, f.cols), (24, 24));
    let rows = read_rows(&dir.join("rows.csv"));
    assert_eq!(rows.group.len(), 24);
    for (i, g) in rows.group.iter().enumerate() {
        // Each element keeps its wall's name and input face, and is a quarter of it.
        let wall = WALLS.iter().position(|w| w == g).expect("a wall name");
        assert_eq!(rows.input_face[i], wall.to_string(), "row {i}");
        assert!(
            (rows.area[i] - 0.25).abs() < 1e-12,
            "row {i}: area {}",
            rows.area[i]
        );
    }
    for w in WALLS {
        assert_eq!(rows.group.iter().filter(|g| *g == w).count(), 4, "{w}");
    }
    let g = group_matrix(&f, &rows.area, &rows.group, &WALLS);
    let d = max_diff(&g, &f1);
    assert!(
        d < 1e-9,
        "grouped elements differ from the unit cube by {d:e}"
    );
    assert!(closure_error(&f) < 1e-9);
    // Coplanar elements of one wall see nothing of each other.
    for i in 0..24 {
        for j in 0..24 {
            if rows.group[i] == rows.group[j] {
                assert_eq!(at(&f, i, j), 0.0, "F_{i}{j}");
            }
        }
    }
}

// ---------------------------------------------------------------------------------------
// 7. Bad input
// ---------------------------------------------------------------------------------------

#[test]
fn bad_viewfactor_input_fails_cleanly() {
    let dir = TempDir::new("bad-vf");
    write_cube(&dir, "cube.obj", 1);
    let extra = [
        "--errors", "E.npy", "--report", "R.json", "--rows", "rows.csv",
    ];
    let with = |args: &[&'static str]| -> Vec<&'static str> { [args, &extra[..]].concat() };

    // Output format and folder.
    assert_fails_cleanly(
        &dir,
        &with(&["viewfactors", "cube.obj", "-o", "F.txt"]),
        &["F.txt", "unknown matrix format"],
    );
    assert_fails_cleanly(
        &dir,
        &[
            "viewfactors",
            "cube.obj",
            "-o",
            "F.npy",
            "--errors",
            "E.txt",
        ],
        &["E.txt", "unknown matrix format"],
    );
    assert_fails_cleanly(
        &dir,
        &with(&["viewfactors", "cube.obj", "-o", "missing/F.npy"]),
        &["missing", "does not exist"],
    );
    assert_fails_cleanly(
        &dir,
        &[
            "viewfactors",
            "cube.obj",
            "-o",
            "F.npy",
            "--report",
            "missing/R.json",
        ],
        &["missing", "does not exist"],
    );
    // Groups: the message lists what exists.
    assert_fails_cleanly(
        &dir,
        &with(&[
            "viewfactors",
            "cube.obj",
            "-o",
            "F.npy",
            "--groups",
            "floor,nosuch",
        ]),
        &["'nosuch'", "'floor'", "'ceiling'", "'y1'"],
    );
    // Flags.
    assert_fails_cleanly(
        &dir,
        &with(&["viewfactors", "cube.obj", "-o", "F.npy", "--tolerance", "0"]),
        &["tolerance"],
    );
    for bad in [
        "--max-face-size=-1",
        "--max-face-size=0",
        "--max-face-size=nan",
    ] {
        assert_fails_cleanly(
            &dir,
            &with(&["viewfactors", "cube.obj", "-o", "F.npy", bad]),
            &["--max-face-size", "positive length"],
        );
    }
    // `--max-face-size -1` (a separate word starting with '-') reaches our own check,
    // which names the flag and the unit.
    assert_fails_cleanly(
        &dir,
        &with(&[
            "viewfactors",
            "cube.obj",
            "-o",
            "F.npy",
            "--max-face-size",
            "-1",
        ]),
        &["--max-face-size -1", "positive length"],
    );

    // One wall wound the wrong way: named by file and line.
    let mut flipped = Mesh::cube(1);
    flipped.objects[3].1[0].reverse(); // x1
    dir.write("flipped.obj", flipped.obj());
    let line = flipped.face_line(3, 0);
    assert_fails_cleanly(
        &dir,
        &with(&["viewfactors", "flipped.obj", "-o", "F.npy"]),
        &["inconsistent normals", &format!("flipped.obj:{line}")],
    );

    // A degenerate triangle (three collinear vertices) in the otherwise good cube.
    let mut degen = Mesh::cube(1);
    let t: Vec<usize> = [0.2, 0.4, 0.6]
        .iter()
        .map(|&x| degen.add_vertex([x, 0.5, 0.5]))
        .collect();
    degen.objects.push(("sliver".into(), vec![t]));
    dir.write("degen.obj", degen.obj());
    let line = degen.face_line(6, 0);
    assert_fails_cleanly(
        &dir,
        &with(&["viewfactors", "degen.obj", "-o", "F.npy"]),
        &["degenerate", &format!("degen.obj:{line}")],
    );
    // A missing mesh file.
    assert_fails_cleanly(
        &dir,
        &with(&["viewfactors", "nosuch.obj", "-o", "F.npy"]),
        &["nosuch.obj"],
    );
}

#[test]
fn non_planar_quads_are_triangulated_with_a_warning() {
    let dir = TempDir::new("non-planar");
    // Pull one corner of the cube out along the diagonal by 5 cm in each coordinate: the
    // three walls meeting there are no longer planar; the mesh stays closed.
    let mut m = Mesh::cube(1);
    let corner = m
        .vertices
        .iter()
        .position(|p| *p == [1.0, 1.0, 1.0])
        .expect("the corner");
    m.vertices[corner] = [1.05, 1.05, 1.05];
    dir.write("bent.obj", m.obj());
    let run = ok(
        &dir,
        &[
            "viewfactors",
            "bent.obj",
            "-o",
            "F.npy",
            "--rows",
            "rows.csv",
        ],
    );
    // Ceiling, x1, y1: objects 1, 3, 5.
    for o in [1, 3, 5] {
        let line = m.face_line(o, 0);
        assert!(
            run.warning_lines()
                .iter()
                .any(|w| w.contains(&format!("bent.obj:{line}"))
                    && w.contains("not planar")
                    && w.contains("split into triangles")),
            "no non-planar warning for bent.obj:{line}:\n{}",
            run.describe()
        );
    }
    let f = read_matrix(&dir.join("F.npy"));
    assert_eq!(f.rows, 9, "three quads split in two");
    let rows = read_rows(&dir.join("rows.csv"));
    for w in ["ceiling", "x1", "y1"] {
        assert_eq!(rows.group.iter().filter(|g| *g == w).count(), 2, "{w}");
    }
    // Still a closed, convex enclosure (the fan's diagonals fold outwards): no visibility
    // sampling, and rows sum to 1.
    run.assert_stderr_has("no visibility needed");
    let c = closure_error(&f);
    assert!(c < 1e-9, "closure {c:e}");
}

// ---------------------------------------------------------------------------------------
// 8. radiosity heat
// ---------------------------------------------------------------------------------------

/// The heat output: per face group, condition, temperature, net flux, net power.
struct Heat {
    group: Vec<String>,
    temperature: Vec<f64>,
    net_flux: Vec<f64>,
    net_power: Vec<f64>,
}

fn read_heat(path: &Path) -> Heat {
    let t = read_csv(path);
    Heat {
        group: column(&t, "group").iter().map(|s| s.to_string()).collect(),
        temperature: numbers(&column(&t, "temperature_K")),
        net_flux: numbers(&column(&t, "net_flux_W_per_m2")),
        net_power: numbers(&column(&t, "net_power_W")),
    }
}

fn assert_balanced(h: &Heat) {
    let total: f64 = h.net_power.iter().sum();
    let largest = h.net_power.iter().fold(0.0f64, |m, q| m.max(q.abs()));
    assert!(largest > 0.0);
    assert!(
        total.abs() <= 1e-9 * largest,
        "Σ net power {total} W, largest {largest} W"
    );
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

/// Issue 13: `viewfactors` and `heat` use only the geometry, so an OBJ without `usemtl`
/// (given alone or listed by a TOML scene) is not warned about having no material; a
/// command that uses materials (`inspect`) still is.
#[test]
fn commands_that_ignore_materials_do_not_warn_about_missing_ones() {
    let dir = TempDir::new("no-material-warning");
    write_cube(&dir, "cube.obj", 1);
    dir.write("cube.toml", "[[mesh]]\nfile = \"cube.obj\"\n");
    dir.write(
        "c.csv",
        "target,emissivity,condition,value\n*,1,temperature,300\nfloor,1,temperature,400\n",
    );
    for scene in ["cube.obj", "cube.toml"] {
        for args in [
            vec!["viewfactors", scene, "-o", "F.csv"],
            vec!["heat", scene, "--conditions", "c.csv", "-o", "T.csv"],
        ] {
            let run = ok(&dir, &args);
            run.assert_stderr_lacks("usemtl");
            run.assert_stderr_lacks("no material");
        }
    }
    let run = radiosity(&dir, &["inspect", "cube.obj"]);
    assert!(
        run.stdout
            .contains("faces before any 'usemtl' have no material"),
        "{}",
        run.describe()
    );
}

#[test]
fn heat_in_the_unit_cube() {
    let dir = TempDir::new("heat");
    write_cube(&dir, "cube.obj", 1);
    dir.write(
        "c.toml",
        "# a hot gray floor in a black cube\n\
         [default]\nemissivity = 1.0\ntemperature = 300.0\n\n\
         [[surface]]\ngroup = \"floor\"\nemissivity = 0.8\ntemperature = 1000.0\n",
    );
    dir.write(
        "c.csv",
        "target,emissivity,condition,value\n*,1,temperature,300\nfloor,0.8,temperature,1000\n",
    );
    ok(
        &dir,
        &[
            "heat",
            "cube.obj",
            "--conditions",
            "c.toml",
            "-o",
            "T.csv",
            "--group-csv",
            "G.csv",
        ],
    );
    ok(
        &dir,
        &["heat", "cube.obj", "--conditions", "c.csv", "-o", "C.csv"],
    );
    assert!(
        dir.read("T.csv") == dir.read("C.csv"),
        "TOML and CSV conditions differ"
    );
    let h = read_heat(&dir.join("T.csv"));
    assert_eq!(h.group, WALLS);
    // Each row says where it lies: the cube's faces are its input faces 0..5, and their
    // centroids are the wall centres (one coordinate 0 or 1, the others 0.5).
    let t = read_csv(&dir.join("T.csv"));
    assert_eq!(
        numbers(&column(&t, "input_face")),
        [0.0, 1.0, 2.0, 3.0, 4.0, 5.0]
    );
    let cx = numbers(&column(&t, "centroid_x_m"));
    let cy = numbers(&column(&t, "centroid_y_m"));
    let cz = numbers(&column(&t, "centroid_z_m"));
    for w in 0..6 {
        let c = [cx[w], cy[w], cz[w]];
        let halves = c.iter().filter(|&&v| (v - 0.5).abs() < 1e-12).count();
        let sides = c
            .iter()
            .filter(|&&v| v.abs() < 1e-12 || (v - 1.0).abs() < 1e-12)
            .count();
        assert_eq!((halves, sides), (2, 1), "face {w} centroid {c:?}");
    }
    // A gray floor seeing only black walls: q = ε σ (T⁴ − T_w⁴).
    let q = 0.8 * SIGMA * (1000f64.powi(4) - 300f64.powi(4));
    assert!(
        rel(h.net_flux[0], q) < 1e-6,
        "floor flux {} vs {q}",
        h.net_flux[0]
    );
    assert!(rel(h.net_power[0], q) < 1e-6, "floor area 1 m²");
    assert_eq!(h.temperature[0], 1000.0);
    // Each black wall absorbs what the floor sends it, net of what it sends back: ¼ each.
    for w in 1..6 {
        assert!(
            rel(h.net_power[w], -q * at(&cube_exact(), 0, w)) < 1e-6,
            "wall {w}"
        );
        assert_eq!(h.temperature[w], 300.0);
    }
    assert_balanced(&h);
    // Per group: six groups of one face each, the same powers.
    let g = read_csv(&dir.join("G.csv"));
    assert_eq!(column(&g, "group"), WALLS);
    let gp = numbers(&column(&g, "net_power_W"));
    let gt = numbers(&column(&g, "mean_temperature_K"));
    for w in 0..6 {
        assert!((gp[w] - h.net_power[w]).abs() <= 1e-9 * q, "group {w}");
        assert!((gt[w] - h.temperature[w]).abs() < 1e-9);
    }

    // An adiabatic ceiling re-radiates what it receives: its temperature lies between, and
    // by hand (two unknowns, J_c = G_c since it is adiabatic, whatever its emissivity):
    //   J_f = ε σ T_f⁴ + (1 − ε) (F_o J_c + c),  J_c = F_o J_f + c,  c = 4 F_a σ T_w⁴.
    dir.write(
        "a.toml",
        "[default]\nemissivity = 1.0\ntemperature = 300.0\n\n\
         [[surface]]\ngroup = \"ceiling\"\nemissivity = 0.5\nadiabatic = true\n\n\
         [[surface]]\ngroup = \"floor\"\nemissivity = 0.8\ntemperature = 1000.0\n",
    );
    ok(
        &dir,
        &[
            "heat",
            "cube.obj",
            "--conditions",
            "a.toml",
            "-o",
            "A.csv",
            "--group-csv",
            "AG.csv",
        ],
    );
    let h = read_heat(&dir.join("A.csv"));
    let tc = h.temperature[1];
    assert!(tc > 300.0 && tc < 1000.0, "adiabatic ceiling at {tc} K");
    assert!(
        h.net_flux[1].abs() < 1e-9 * q,
        "adiabatic flux {}",
        h.net_flux[1]
    );
    let (fo, fa) = (f_parallel(1.0, 1.0, 1.0), f_perpendicular(1.0, 1.0, 1.0));
    let (eps, r) = (0.8, 0.2);
    let c = 4.0 * fa * SIGMA * 300f64.powi(4);
    let jf = (eps * SIGMA * 1000f64.powi(4) + r * c * (fo + 1.0)) / (1.0 - r * fo * fo);
    let jc = fo * jf + c;
    let tc_exact = (jc / SIGMA).powf(0.25);
    let qf = eps / (1.0 - eps) * (SIGMA * 1000f64.powi(4) - jf);
    eprintln!(
        "adiabatic ceiling: {tc} K (by hand {tc_exact} K); floor {} W/m²",
        h.net_flux[0]
    );
    assert!(rel(tc, tc_exact) < 1e-6, "{tc} vs {tc_exact}");
    assert!(rel(h.net_flux[0], qf) < 1e-6, "{} vs {qf}", h.net_flux[0]);
    assert!(
        h.net_flux[0] < q,
        "the re-radiating ceiling returns energy to the floor"
    );
    assert_balanced(&h);
    let g = read_csv(&dir.join("AG.csv"));
    let gt = numbers(&column(&g, "mean_temperature_K"));
    assert!((gt[1] - tc).abs() < 1e-9);
}

#[test]
fn bad_heat_input_fails_cleanly() {
    let dir = TempDir::new("bad-heat");
    write_cube(&dir, "cube.obj", 1);
    let run = |conditions: &str, needles: &[&str]| {
        assert_fails_cleanly(
            &dir,
            &[
                "heat",
                "cube.obj",
                "--conditions",
                conditions,
                "-o",
                "T.csv",
                "--group-csv",
                "G.csv",
            ],
            needles,
        );
    };
    dir.write(
        "e0.toml",
        "[default]\nemissivity = 1.0\ntemperature = 300.0\n\n\
         [[surface]]\ngroup = \"floor\"\nemissivity = 0\ntemperature = 1000.0\n",
    );
    run("e0.toml", &["e0.toml:7", "emissivity", "got 0"]);
    dir.write(
        "e0.csv",
        "target,emissivity,condition,value\n*,1,temperature,300\nfloor,0,temperature,1000\n",
    );
    run("e0.csv", &["e0.csv:3", "emissivity"]);
    dir.write("t.toml", "[default]\nemissivity = 1.0\ntemperature = -5\n");
    run("t.toml", &["t.toml:3", "temperature", "-5"]);
    dir.write(
        "t.csv",
        "target,emissivity,condition,value\n*,1,temperature,-5\n",
    );
    run("t.csv", &["t.csv:2", "-5"]);
    dir.write(
        "g.toml",
        "[default]\nemissivity = 1.0\ntemperature = 300.0\n\n\
         [[surface]]\ngroup = \"nosuch\"\nemissivity = 0.5\nflux = 10.0\n",
    );
    run(
        "g.toml",
        &["g.toml:5", "'nosuch'", "'floor'", "'ceiling'", "'y1'"],
    );
    dir.write(
        "g.csv",
        "target,emissivity,condition,value\n*,1,temperature,300\nnosuch,0.5,flux,10\n",
    );
    run("g.csv", &["g.csv:3", "'nosuch'", "'floor'"]);
    // No default and a face left without a condition.
    dir.write(
        "n.csv",
        "target,emissivity,condition,value\nfloor,0.5,temperature,300\n",
    );
    run("n.csv", &["no condition"]);
    // Bad output folder and bad conditions file extension.
    dir.write("c.txt", "");
    run("c.txt", &["c.txt", ".toml or .csv"]);
    assert_fails_cleanly(
        &dir,
        &[
            "heat",
            "cube.obj",
            "--conditions",
            "g.csv",
            "-o",
            "missing/T.csv",
        ],
        &["missing", "does not exist"],
    );
}

/// `--groups` means group names (in `viewfactors`) and nothing else: `heat` names its
/// per-group output `--group-csv`, and `heat … --groups all` is a usage error (exit 2)
/// that writes no file called `all`.
#[test]
fn heat_groups_flag_is_not_an_output_file() {
    let dir = TempDir::new("heat-groups");
    write_cube(&dir, "cube.obj", 1);
    dir.write(
        "c.toml",
        "[default]\nemissivity = 1.0\ntemperature = 300.0\n",
    );
    let run = radiosity(
        &dir,
        &[
            "heat",
            "cube.obj",
            "--conditions",
            "c.toml",
            "--groups",
            "all",
        ],
    );
    assert_eq!(run.status.code(), Some(2), "{}", run.stderr);
    assert!(run.stderr.contains("--groups"), "{}", run.stderr);
    assert!(!dir.join("all").exists());
}
