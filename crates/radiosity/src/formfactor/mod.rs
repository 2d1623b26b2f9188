//! Form factors: the fraction `F_ij` of the energy leaving element i that arrives at
//! element j directly (with occlusion). Dimensionless, `0 ≤ F_ij ≤ 1`.
//!
//! The contract, [`FormFactor`], computes one row at a time. Implementations:
//! [`hemicube::Hemicube`] and [`raycast::RayCast`]; [`analytic`] holds the exact
//! unoccluded point-to-polygon factor and textbook closed forms.
//!
//! Two properties are checked after every pass ([`FormFactorStats`]): reciprocity
//! `A_i F_ij = A_j F_ji` and row sums `Σ_j F_ij ≤ 1` (= 1 for an element inside a closed
//! scene).

pub mod analytic;
pub mod contour;
pub mod hemicube;
pub mod nearfield;
pub mod raycast;

use crate::error::{Error, ErrorKind, Result};
use crate::geometry::ElementId;

/// One row of the form factor matrix at a time.
pub trait FormFactor: Sync {
    /// Write `F_ij` for every element j into `out` (length = number of elements),
    /// overwriting it. Must be deterministic: the same row for the same inputs.
    fn row(&self, i: ElementId, out: &mut [f32]);

    /// For methods that estimate each unordered pair once and get the other direction
    /// by reciprocity: the element areas (m²) for that. A full matrix is then computed
    /// from the upper triangle only ([`FormFactor::row_upper`]), half the work.
    fn reciprocal_areas(&self) -> Option<&[f64]> {
        None
    }

    /// `F_ij` for `j > i` only (the rest of `out` is left as it is). Used when
    /// [`FormFactor::reciprocal_areas`] is `Some`.
    fn row_upper(&self, i: ElementId, out: &mut [f32]) {
        let mut full = vec![0.0; out.len()];
        self.row(i, &mut full);
        let k = i.index() + 1;
        out[k..].copy_from_slice(&full[k..]);
    }

    /// Row i exactly as [`FormFactorMatrix::compute`] stores it, computed alone (a
    /// distributed solve computes each rank's rows this way and must get the single
    /// process's numbers bit for bit). The default is [`FormFactor::row`], right for
    /// methods without [`FormFactor::reciprocal_areas`]; those with it must override this.
    fn row_as_stored(&self, i: ElementId, out: &mut [f32]) {
        self.row(i, out);
    }
}

/// Which method computes form factors, with its parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Method {
    /// Hemicube item buffers; `resolution` pixels across the top face (even; default
    /// 64); `points × points` hemicubes per element at Gauss points (default 2); pairs
    /// closer than `near_field` × the sum of their radii get the exact area-to-area
    /// factor with sampled visibility instead of pixels (default
    /// [`nearfield::DEFAULT_K`]; 0 = off).
    Hemicube {
        /// Pixels across the top face.
        resolution: usize,
        /// Hemicubes per element along each axis (1 = one at the centroid).
        points: usize,
        /// Near-field distance factor k (0 turns it off).
        near_field: f64,
    },
    /// Ray casting; `samples` stratified sample pairs per element pair (default 16), seed
    /// for the sample jitter (default 1); pairs closer than `near_field` × the sum of
    /// their radii get the exact area-to-area factor with sampled visibility (default
    /// [`nearfield::DEFAULT_K`]; 0 = off).
    RayCast {
        /// Sample points per element pair.
        samples: usize,
        /// Seed of the jitter; the result depends on it and not on the thread count.
        seed: u64,
        /// Near-field distance factor k (0 turns it off).
        near_field: f64,
    },
}

impl Method {
    /// Short name (`hemicube`, `raycast`).
    pub fn name(&self) -> &'static str {
        match self {
            Method::Hemicube { .. } => "hemicube",
            Method::RayCast { .. } => "raycast",
        }
    }
}

/// A dense form factor matrix, row-major, `f32`.
#[derive(Clone, Debug, PartialEq)]
pub struct FormFactorMatrix {
    n: usize,
    data: Vec<f32>,
}

/// Fill `data` (rows of length `n`, row-major) by `row(k, row_k)` for every row k, in
/// parallel behind the `parallel` feature; `progress(rows_done)` after every row, from
/// worker threads. Each row is computed alone, so the result does not depend on the
/// thread count. Shared by the dense matrix and a rank's own rows
/// ([`crate::distribute::LocalRows`]).
pub(crate) fn fill_rows(
    data: &mut [f32],
    n: usize,
    row: impl Fn(usize, &mut [f32]) + Sync,
    progress: &(dyn Fn(usize) + Sync),
) {
    if n == 0 {
        return;
    }
    let done = std::sync::atomic::AtomicUsize::new(0);
    let work = |(k, r): (usize, &mut [f32])| {
        row(k, r);
        let d = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
        progress(d);
    };
    #[cfg(feature = "parallel")]
    {
        use rayon::prelude::*;
        // A panic in a row (or a front end's cancellation unwinding from `progress`)
        // stops the other rows at once rather than after each remaining piece of the
        // split has started.
        data.par_chunks_mut(n)
            .enumerate()
            .panic_fuse()
            .for_each(work);
    }
    #[cfg(not(feature = "parallel"))]
    data.chunks_mut(n).enumerate().for_each(work);
}

impl FormFactorMatrix {
    /// Bytes a dense matrix of `n` elements needs.
    pub fn bytes(n: usize) -> u128 {
        (n as u128) * (n as u128) * 4
    }

    /// Compute every row with `ff`. `progress(rows_done)` is called after every row (from
    /// worker threads), so that a caller can follow the work row by row, or stop it there
    /// by unwinding (a front end's Ctrl-C): the rows not yet started are then skipped.
    /// Fails with [`ErrorKind::MemoryBudget`] when the matrix would need more than
    /// `budget_bytes`.
    pub fn compute(
        ff: &dyn FormFactor,
        n: usize,
        budget_bytes: u128,
        progress: &(dyn Fn(usize) + Sync),
    ) -> Result<FormFactorMatrix> {
        let need = Self::bytes(n);
        if need > budget_bytes {
            return Err(Error::new(
                ErrorKind::MemoryBudget,
                format!(
                    "a dense form factor matrix of {n} elements needs {:.3e} GiB, more than the \
                     memory budget of {:.3e} GiB",
                    need as f64 / (1u64 << 30) as f64,
                    budget_bytes as f64 / (1u64 << 30) as f64
                ),
            ));
        }
        let mut data = vec![0.0f32; n * n];
        let areas = ff.reciprocal_areas();
        fill_rows(
            &mut data,
            n,
            |i, row| {
                if areas.is_some() {
                    ff.row_upper(ElementId(i as u32), row);
                } else {
                    ff.row(ElementId(i as u32), row);
                }
            },
            progress,
        );
        if let Some(a) = areas {
            // Lower triangle by reciprocity: F_ij = F_ji A_j / A_i (tiled for the cache).
            const T: usize = 64;
            for bi in (0..n).step_by(T) {
                for bj in (0..=bi).step_by(T) {
                    for i in bi..(bi + T).min(n) {
                        for j in bj..(bj + T).min(i) {
                            data[i * n + j] = (data[j * n + i] as f64 * a[j] / a[i]) as f32;
                        }
                    }
                }
            }
        }
        Ok(FormFactorMatrix { n, data })
    }

    /// A matrix from row-major data (`data.len() == n²`).
    pub fn from_rows(n: usize, data: Vec<f32>) -> Result<FormFactorMatrix> {
        if data.len() != n * n {
            return Err(Error::new(
                ErrorKind::Mismatch,
                format!("{} values do not make a {n}×{n} matrix", data.len()),
            ));
        }
        Ok(FormFactorMatrix { n, data })
    }

    /// Transpose in place (tiled, so that both the rows and the columns it touches stay
    /// in cache). Afterwards row i holds what was column i: `F_ji` for all j.
    pub fn transpose_in_place(&mut self) {
        let n = self.n;
        const T: usize = 64;
        for bi in (0..n).step_by(T) {
            for bj in (bi..n).step_by(T) {
                for i in bi..(bi + T).min(n) {
                    let j0 = if bi == bj { i + 1 } else { bj };
                    for j in j0..(bj + T).min(n) {
                        self.data.swap(i * n + j, j * n + i);
                    }
                }
            }
        }
    }

    /// Number of rows (elements).
    pub fn len(&self) -> usize {
        self.n
    }
    /// True for a 0×0 matrix.
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }
    /// Row i: `F_ij` for all j.
    pub fn row(&self, i: usize) -> &[f32] {
        &self.data[i * self.n..(i + 1) * self.n]
    }
    /// Entry `F_ij`.
    pub fn get(&self, i: usize, j: usize) -> f32 {
        self.data[i * self.n + j]
    }
    /// Row sums `Σ_j F_ij`.
    pub fn row_sums(&self) -> Vec<f64> {
        (0..self.n)
            .map(|i| self.row(i).iter().map(|&x| x as f64).sum())
            .collect()
    }

    /// Reciprocity error `max |A_i F_ij − A_j F_ji| / max A_i F_ij` over all pairs.
    pub fn reciprocity_error(&self, area: &[f64]) -> f64 {
        let n = self.n;
        let per_row = |i: usize| {
            let mut num = 0.0f64;
            let mut den = 0.0f64;
            for j in 0..n {
                let a = area[i] * self.get(i, j) as f64;
                den = den.max(a);
                if j > i {
                    num = num.max((a - area[j] * self.get(j, i) as f64).abs());
                }
            }
            (num, den)
        };
        #[cfg(feature = "parallel")]
        let (num, den) = {
            use rayon::prelude::*;
            (0..n)
                .into_par_iter()
                .map(per_row)
                .reduce(|| (0.0, 0.0), |a, b| (a.0.max(b.0), a.1.max(b.1)))
        };
        #[cfg(not(feature = "parallel"))]
        let (num, den) = (0..n)
            .map(per_row)
            .fold((0.0f64, 0.0f64), |a, b| (a.0.max(b.0), a.1.max(b.1)));
        if den > 0.0 {
            num / den
        } else {
            0.0
        }
    }

    /// Statistics of this matrix.
    pub fn stats(&self, area: &[f64]) -> FormFactorStats {
        let mut s = FormFactorStats::from_row_sums(&self.row_sums(), area);
        s.reciprocity_error = Some(self.reciprocity_error(area));
        s
    }
}

/// Checks of a form factor pass.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct FormFactorStats {
    /// `max |A_i F_ij − A_j F_ji| / max A_i F_ij`; `None` when F was not stored.
    pub reciprocity_error: Option<f64>,
    /// Smallest row sum.
    pub row_sum_min: f64,
    /// Largest row sum (above 1 means the method over-counts).
    pub row_sum_max: f64,
    /// Mean row sum.
    pub row_sum_mean: f64,
    /// Area-weighted mean row sum: the fraction of all emitted energy that reaches some
    /// element directly (1 in a closed scene).
    pub row_sum_area_mean: f64,
}

impl FormFactorStats {
    /// Row-sum statistics (reciprocity unknown).
    pub fn from_row_sums(sums: &[f64], area: &[f64]) -> FormFactorStats {
        let n = sums.len().max(1) as f64;
        let total: f64 = area.iter().sum();
        FormFactorStats {
            reciprocity_error: None,
            row_sum_min: sums.iter().copied().fold(f64::INFINITY, f64::min),
            row_sum_max: sums.iter().copied().fold(f64::NEG_INFINITY, f64::max),
            row_sum_mean: sums.iter().sum::<f64>() / n,
            row_sum_area_mean: sums.iter().zip(area).map(|(s, a)| s * a).sum::<f64>() / total,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn transpose_in_place_of_a_size_that_is_not_a_tile_multiple() {
        let n = 131;
        let data: Vec<f32> = (0..n * n).map(|k| k as f32).collect();
        let mut m = FormFactorMatrix::from_rows(n, data).unwrap();
        m.transpose_in_place();
        for i in 0..n {
            for j in 0..n {
                assert_eq!(m.get(i, j), (j * n + i) as f32);
            }
        }
    }
}
