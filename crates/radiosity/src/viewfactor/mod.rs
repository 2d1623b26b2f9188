//! View factors between the faces of a scene, as a product for radiative heat transfer:
//! exact unoccluded factors (contour integrals and error-controlled area quadrature),
//! partial occlusion by sampled visibility, every entry with an estimated error, a report
//! of reciprocity and closure, and a documented least-squares correction.
//!
//! View factor `F_ij` (dimensionless, 0..1): the fraction of the diffuse energy leaving
//! face i that reaches face j directly. Reciprocity: `A_i F_ij = A_j F_ji` (m²). In a
//! closed enclosure each row sums to 1.

use crate::error::{Error, ErrorKind, Result};

/// A sparse view factor matrix in compressed rows (CSR), with an error per entry.
///
/// Row i holds the faces j with `F_ij > 0`, in increasing j. Entries not stored are zero
/// (coplanar faces, faces behind each other, fully blocked pairs).
#[derive(Clone, Debug, PartialEq)]
pub struct ViewFactors {
    areas: Vec<f64>,
    indptr: Vec<usize>,
    indices: Vec<u32>,
    values: Vec<f64>,
    errors: Vec<f32>,
}

impl ViewFactors {
    /// Build from compressed rows, checked: `areas` (m², > 0, one per face),
    /// `indptr` (length n + 1, non-decreasing, from 0 to the entry count), `indices`
    /// (strictly increasing within a row, < n), `values` (`F_ij`, finite, in [0, 1]) and
    /// `errors` (estimated absolute error of each `F_ij`, ≥ 0).
    pub fn from_csr(
        areas: Vec<f64>,
        indptr: Vec<usize>,
        indices: Vec<u32>,
        values: Vec<f64>,
        errors: Vec<f32>,
    ) -> Result<ViewFactors> {
        let n = areas.len();
        let bad = |m: String| Err(Error::new(ErrorKind::InvalidConfig, m));
        if indptr.len() != n + 1 || indptr[0] != 0 || indptr[n] != indices.len() {
            return bad(format!(
                "view factor rows: indptr must have {} entries from 0 to {}",
                n + 1,
                indices.len()
            ));
        }
        if values.len() != indices.len() || errors.len() != indices.len() {
            return bad("view factor rows: indices, values and errors differ in length".into());
        }
        if let Some(i) = areas.iter().position(|a| !(*a > 0.0) || !a.is_finite()) {
            return bad(format!("face {i}: area {} m² must be positive", areas[i]));
        }
        for i in 0..n {
            if indptr[i] > indptr[i + 1] {
                return bad(format!("view factor rows: indptr decreases at row {i}"));
            }
            let cols = &indices[indptr[i]..indptr[i + 1]];
            if cols.windows(2).any(|w| w[0] >= w[1]) || cols.iter().any(|&j| j as usize >= n) {
                return bad(format!(
                    "view factor row {i}: column indices must increase and be below {n}"
                ));
            }
        }
        if let Some(k) = values
            .iter()
            .position(|v| !(*v >= 0.0 && *v <= 1.0 + 1e-9))
        {
            return bad(format!("view factor entry {k}: {} is outside [0, 1]", values[k]));
        }
        if let Some(k) = errors.iter().position(|e| !(*e >= 0.0) || !e.is_finite()) {
            return bad(format!("view factor entry {k}: error {} must be ≥ 0", errors[k]));
        }
        Ok(ViewFactors {
            areas,
            indptr,
            indices,
            values,
            errors,
        })
    }

    /// Number of faces (rows and columns).
    pub fn len(&self) -> usize {
        self.areas.len()
    }
    /// True when there are no faces.
    pub fn is_empty(&self) -> bool {
        self.areas.is_empty()
    }
    /// Face areas, m².
    pub fn areas(&self) -> &[f64] {
        &self.areas
    }
    /// Number of stored (non-zero) entries.
    pub fn nnz(&self) -> usize {
        self.indices.len()
    }
    /// Row i: the columns j with `F_ij > 0` (increasing) and the values `F_ij`.
    pub fn row(&self, i: usize) -> (&[u32], &[f64]) {
        let r = self.indptr[i]..self.indptr[i + 1];
        (&self.indices[r.clone()], &self.values[r])
    }
    /// Estimated absolute errors of row i's entries, aligned with [`ViewFactors::row`].
    pub fn row_errors(&self, i: usize) -> &[f32] {
        &self.errors[self.indptr[i]..self.indptr[i + 1]]
    }
    /// `F_ij` (0 where not stored).
    pub fn get(&self, i: usize, j: usize) -> f64 {
        let (cols, vals) = self.row(i);
        match cols.binary_search(&(j as u32)) {
            Ok(k) => vals[k],
            Err(_) => 0.0,
        }
    }
    /// Estimated absolute error of `F_ij` (0 where not stored).
    pub fn error(&self, i: usize, j: usize) -> f64 {
        let (cols, _) = self.row(i);
        match cols.binary_search(&(j as u32)) {
            Ok(k) => self.row_errors(i)[k] as f64,
            Err(_) => 0.0,
        }
    }
    /// `Σ_j F_ij`: 1 for a face inside a closed enclosure, less where energy escapes.
    pub fn row_sum(&self, i: usize) -> f64 {
        self.row(i).1.iter().sum()
    }
    /// The compressed rows: `(indptr, indices, values, errors)`.
    pub fn csr(&self) -> (&[usize], &[u32], &[f64], &[f32]) {
        (&self.indptr, &self.indices, &self.values, &self.errors)
    }
}
