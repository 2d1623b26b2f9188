//! Least-squares corrections that make a view factor matrix reciprocal and closed.
//!
//! Work in `S_ij = A_i F_ij` (m²), which reciprocity makes symmetric.
//!
//! * **Reciprocity**: `S' = (S + Sᵀ) / 2`, the nearest symmetric matrix in the least-squares
//!   sense.
//! * **Closure** (for a closed enclosure): the symmetric `S'` nearest to `S` in the
//!   weighted least-squares sense `Σ_{i<j} (S'_ij − S_ij)² / S_ij`, subject to
//!   `Σ_j S'_ij = A_i` for every face. Its Lagrange conditions give
//!   `S'_ij = S_ij (1 + λ_i + λ_j)` with `(D + S) λ = A − S·1`, `D = diag(S·1)`, a
//!   symmetric positive semi-definite system solved by conjugate gradients in O(nnz) per
//!   iteration. The weights keep every zero entry zero (no new links between faces that
//!   cannot see each other) and spread the correction in proportion to each entry, as
//!   View3D's enclosure adjustment does in spirit. Entries the correction would drive
//!   negative are set to 0 and the system is solved again (rarely needed: only when a
//!   matrix is far from closed). Closure implies reciprocity; it is applied first.

use super::ViewFactors;
use crate::error::{Error, ErrorKind, Result};

/// How much a correction changed the matrix.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Change {
    /// Largest `|F'_ij − F_ij|`.
    pub max_abs: f64,
    /// Largest `|F'_ij − F_ij| / F_ij` over stored entries.
    pub max_rel: f64,
    /// `‖F' − F‖ / ‖F‖` (Frobenius norms).
    pub frobenius_rel: f64,
    /// Largest `|1 − Σ_j F_ij|` before.
    pub closure_before: f64,
    /// Largest `|1 − Σ_j F_ij|` after.
    pub closure_after: f64,
    /// Entries set to 0 because the correction made them negative.
    pub clamped: usize,
    /// Conjugate-gradient iterations (closure only).
    pub iterations: usize,
}

impl ViewFactors {
    fn closure_error(&self) -> f64 {
        (0..self.len())
            .map(|i| (1.0 - self.row_sum(i)).abs())
            .fold(0.0, f64::max)
    }

    /// The transpose's pattern: for each stored entry k = (i, j), the position of (j, i),
    /// or `usize::MAX` when it is not stored.
    fn mirror(&self) -> Vec<usize> {
        let n = self.len();
        let mut out = vec![usize::MAX; self.nnz()];
        for i in 0..n {
            for k in self.indptr[i]..self.indptr[i + 1] {
                let j = self.indices[k] as usize;
                let (cols, _) = self.row(j);
                if let Ok(m) = cols.binary_search(&(i as u32)) {
                    out[k] = self.indptr[j] + m;
                }
            }
        }
        out
    }

    /// Make `A_i F_ij = A_j F_ji` exactly by averaging the two sides (an entry stored on
    /// one side only is added, halved, to the other side's pattern).
    pub fn enforce_reciprocity(&mut self) -> Change {
        let closure_before = self.closure_error();
        // Add the missing mirror entries first, so that both sides exist.
        let mirror = self.mirror();
        if mirror.contains(&usize::MAX) {
            let n = self.len();
            let mut rows: Vec<Vec<(u32, f64, f32)>> = (0..n)
                .map(|i| {
                    let (c, v) = self.row(i);
                    c.iter()
                        .zip(v)
                        .zip(self.row_errors(i))
                        .map(|((&j, &f), &e)| (j, f, e))
                        .collect()
                })
                .collect();
            for i in 0..n {
                for k in self.indptr[i]..self.indptr[i + 1] {
                    if mirror[k] == usize::MAX {
                        rows[self.indices[k] as usize].push((i as u32, 0.0, 0.0));
                    }
                }
            }
            let old = self.clone();
            *self = rows_to_csr(old.areas.clone(), rows);
            return self.symmetrize(&old, closure_before);
        }
        let old = self.clone();
        self.symmetrize(&old, closure_before)
    }

    fn symmetrize(&mut self, old: &ViewFactors, closure_before: f64) -> Change {
        let mirror = self.mirror();
        let n = self.len();
        let mut new = self.values.clone();
        let mut new_err = self.errors.clone();
        for i in 0..n {
            for k in self.indptr[i]..self.indptr[i + 1] {
                let j = self.indices[k] as usize;
                let m = mirror[k];
                let s = 0.5 * (self.areas[i] * self.values[k] + self.areas[j] * self.values[m]);
                new[k] = (s / self.areas[i]).min(1.0);
                let e = 0.5
                    * (self.areas[i] * self.errors[k] as f64
                        + self.areas[j] * self.errors[m] as f64);
                new_err[k] = (e / self.areas[i]) as f32;
            }
        }
        self.values = new;
        self.errors = new_err;
        let mut ch = change(old, self);
        ch.closure_before = closure_before;
        ch.closure_after = self.closure_error();
        ch
    }

    /// Make every row sum 1 (and the matrix reciprocal) by the weighted least-squares
    /// correction described in the module. Meant for closed enclosures: an open scene's
    /// missing row sums are real, and forcing them to 1 is wrong.
    pub fn enforce_closure(&mut self) -> Result<Change> {
        let original = self.clone();
        let closure_before = self.closure_error();
        self.enforce_reciprocity();
        let n = self.len();
        let mirror = self.mirror();
        let mut clamped = 0;
        let mut iterations = 0;
        for _round in 0..20 {
            // S_ij and its row sums.
            let s: Vec<f64> = (0..n)
                .flat_map(|i| {
                    let a = self.areas[i];
                    self.values[self.indptr[i]..self.indptr[i + 1]]
                        .iter()
                        .map(move |f| a * f)
                })
                .collect();
            let d: Vec<f64> = (0..n)
                .map(|i| s[self.indptr[i]..self.indptr[i + 1]].iter().sum())
                .collect();
            let rhs: Vec<f64> = (0..n).map(|i| self.areas[i] - d[i]).collect();
            let apply = |x: &[f64], y: &mut [f64]| {
                for i in 0..n {
                    let mut acc = d[i] * x[i];
                    for k in self.indptr[i]..self.indptr[i + 1] {
                        acc += s[k] * x[self.indices[k] as usize];
                    }
                    y[i] = acc;
                }
            };
            let (lambda, it) = conjugate_gradient(apply, &rhs, &d, 1e-14, 10 * n + 100);
            iterations += it;
            let mut negative = 0;
            for i in 0..n {
                for k in self.indptr[i]..self.indptr[i + 1] {
                    let j = self.indices[k] as usize;
                    let v = s[k] * (1.0 + lambda[i] + lambda[j]);
                    if v < 0.0 {
                        negative += 1;
                        self.values[k] = 0.0;
                    } else {
                        self.values[k] = (v / self.areas[i]).min(1.0);
                    }
                }
            }
            // Rounding: keep both sides of each pair identical in S.
            for i in 0..n {
                for k in self.indptr[i]..self.indptr[i + 1] {
                    let j = self.indices[k] as usize;
                    if j > i {
                        let m = mirror[k];
                        let sv =
                            0.5 * (self.areas[i] * self.values[k] + self.areas[j] * self.values[m]);
                        self.values[k] = (sv / self.areas[i]).min(1.0);
                        self.values[m] = (sv / self.areas[j]).min(1.0);
                    }
                }
            }
            clamped += negative;
            if negative == 0 {
                break;
            }
        }
        if self.values.iter().any(|v| !v.is_finite()) {
            *self = original;
            return Err(Error::new(
                ErrorKind::InvalidConfig,
                "the closure correction did not converge (is every face able to see another?)",
            ));
        }
        let mut ch = change(&original, self);
        ch.closure_before = closure_before;
        ch.closure_after = self.closure_error();
        ch.clamped = clamped;
        ch.iterations = iterations;
        Ok(ch)
    }
}

/// The difference between two matrices (the second's pattern contains the first's).
fn change(old: &ViewFactors, new: &ViewFactors) -> Change {
    let (mut max_abs, mut max_rel, mut d2, mut f2) = (0.0f64, 0.0f64, 0.0, 0.0);
    for i in 0..new.len() {
        let (cols, vals) = new.row(i);
        for (&j, &v) in cols.iter().zip(vals) {
            let o = old.get(i, j as usize);
            let d = (v - o).abs();
            max_abs = max_abs.max(d);
            if o > 0.0 {
                max_rel = max_rel.max(d / o);
            }
            d2 += d * d;
            f2 += o * o;
        }
    }
    Change {
        max_abs,
        max_rel,
        frobenius_rel: if f2 > 0.0 { (d2 / f2).sqrt() } else { 0.0 },
        ..Change::default()
    }
}

fn rows_to_csr(areas: Vec<f64>, mut rows: Vec<Vec<(u32, f64, f32)>>) -> ViewFactors {
    let mut indptr = vec![0];
    let (mut indices, mut values, mut errors) = (Vec::new(), Vec::new(), Vec::new());
    for r in &mut rows {
        r.sort_by_key(|e| e.0);
        for &(j, f, e) in r.iter() {
            indices.push(j);
            values.push(f);
            errors.push(e);
        }
        indptr.push(indices.len());
    }
    ViewFactors {
        areas,
        indptr,
        indices,
        values,
        errors,
    }
}

/// Jacobi-preconditioned conjugate gradients for a symmetric positive semi-definite
/// system given by `apply`; stops at a relative residual of `tol`.
fn conjugate_gradient(
    apply: impl Fn(&[f64], &mut [f64]),
    b: &[f64],
    diag: &[f64],
    tol: f64,
    max_iter: usize,
) -> (Vec<f64>, usize) {
    let n = b.len();
    let mut x = vec![0.0; n];
    let bn = b.iter().map(|v| v * v).sum::<f64>().sqrt();
    if bn == 0.0 {
        return (x, 0);
    }
    let pre = |r: &[f64], z: &mut [f64]| {
        for i in 0..n {
            // D + S has diagonal ≥ D (S_ii = 0 for planar faces).
            z[i] = if diag[i] > 0.0 {
                r[i] / (2.0 * diag[i])
            } else {
                r[i]
            };
        }
    };
    let mut r = b.to_vec();
    let mut z = vec![0.0; n];
    pre(&r, &mut z);
    let mut p = z.clone();
    let mut rz: f64 = r.iter().zip(&z).map(|(a, b)| a * b).sum();
    let mut ap = vec![0.0; n];
    for it in 0..max_iter {
        apply(&p, &mut ap);
        let pap: f64 = p.iter().zip(&ap).map(|(a, b)| a * b).sum();
        if !(pap > 0.0) {
            return (x, it);
        }
        let alpha = rz / pap;
        for i in 0..n {
            x[i] += alpha * p[i];
            r[i] -= alpha * ap[i];
        }
        let rn = r.iter().map(|v| v * v).sum::<f64>().sqrt();
        if rn <= tol * bn {
            return (x, it + 1);
        }
        pre(&r, &mut z);
        let rz_new: f64 = r.iter().zip(&z).map(|(a, b)| a * b).sum();
        let beta = rz_new / rz;
        rz = rz_new;
        for i in 0..n {
            p[i] = z[i] + beta * p[i];
        }
    }
    (x, max_iter)
}
