//! Solving one scene on several processes (ranks) that exchange data through a
//! [`Communicator`]: the library never depends on MPI; a front end implements the trait
//! over it (the command line's `mpi` feature does, over rsmpi), [`Single`] is the one
//! process, and [`threads::run_ranks`] runs several ranks as threads of one process (for
//! tests).
//!
//! **Scheme.** Every rank loads the scene and builds the mesh and the BVH (replicated).
//! The receivers are split by [`Partition::morton`]: the elements in Morton order of their
//! centroids, cut into one contiguous, spatially coherent block per rank of equal
//! estimated cost. A rank computes the form factor rows of the elements it owns
//! ([`LocalRows`]) and gathers into them only:
//!
//! * Jacobi ([`jacobi::DistributedJacobi`]): one all-gather of b per sweep. Each element's
//!   update reads only the previous iterate and its row is computed as the single
//!   process computes it, so b is bit for bit the single process's at every sweep and
//!   any rank count; the residual is summed by every rank over all elements in element
//!   order, so every rank count stops at the same sweep.
//! * Gauss–Seidel ([`gauss_seidel::BlockGaussSeidel`]): Gauss–Seidel inside a rank, block
//!   Jacobi between ranks (the group-iterative scheme of Funkhouser 1996 and Meneveaux &
//!   Bouatouch 1999); agrees with the single process within the tolerance.
//! * Progressive refinement ([`progressive::DistributedProgressive`]): the shooter is
//!   chosen by an all-gather of every rank's best candidate (largest unshot power, ties
//!   to the lowest element id), and each rank updates the receivers it owns.
//!
//! [`crate::pipeline::solve_on`] runs the whole solve this way.

pub mod gauss_seidel;
pub mod jacobi;
pub(crate) mod pipeline;
pub use pipeline::distributes;
pub mod progressive;
pub mod threads;

use crate::formfactor::FormFactor;
use crate::geometry::ElementId;
use crate::math::{Rgb, Vec3};

/// What the distributed solvers need from the processes they run on. Every method is
/// collective: all ranks call it, in the same order, or the run hangs.
pub trait Communicator {
    /// This process's rank, `0..size()`.
    fn rank(&self) -> usize;
    /// Number of ranks.
    fn size(&self) -> usize;
    /// Every rank's `local` concatenated in rank order into `out`, where rank r's block
    /// has `counts[r]` values (`out.len()` is their sum; `counts[rank()]` is
    /// `local.len()`).
    fn all_gather_into(&self, local: &[f64], counts: &[usize], out: &mut [f64]);
    /// Wait until every rank has come here.
    fn barrier(&self);
    /// Bytes this rank has sent so far (its blocks times the ranks they went to).
    fn bytes_sent(&self) -> u64 {
        0
    }

    /// [`Communicator::all_gather_into`] for blocks whose lengths the ranks do not know
    /// yet: the lengths are gathered first.
    fn all_gather(&self, local: &[f64]) -> Vec<f64> {
        let ones = vec![1; self.size()];
        let mut lens = vec![0.0; self.size()];
        self.all_gather_into(&[local.len() as f64], &ones, &mut lens);
        let counts: Vec<usize> = lens.iter().map(|&l| l as usize).collect();
        let mut out = vec![0.0; counts.iter().sum()];
        self.all_gather_into(local, &counts, &mut out);
        out
    }
    /// The element-wise sum over the ranks of `x` (all ranks pass the same length),
    /// added in rank order.
    fn all_reduce_sum(&self, x: &mut [f64]) {
        let all = self.all_gather(x);
        let len = x.len();
        for (k, v) in x.iter_mut().enumerate() {
            *v = (0..self.size()).map(|r| all[r * len + k]).sum();
        }
    }
    /// The largest `value` over the ranks with its `index`; of equal values, the lowest
    /// index wins.
    fn all_reduce_max_loc(&self, value: f64, index: u64) -> (f64, u64) {
        let all = self.all_gather(&[value, index as f64]);
        let mut best = (f64::NEG_INFINITY, u64::MAX);
        for p in all.chunks_exact(2) {
            let (v, i) = (p[0], p[1] as u64);
            if v > best.0 || (v == best.0 && i < best.1) {
                best = (v, i);
            }
        }
        best
    }
    /// Rank `root`'s `data` on every rank (the others' `data` is replaced).
    fn broadcast(&self, root: usize, data: &mut Vec<f64>) {
        let mine: &[f64] = if self.rank() == root { data } else { &[] };
        let all = self.all_gather(mine);
        *data = all;
    }
}

/// One process: every collective is the identity.
pub struct Single;

impl Communicator for Single {
    fn rank(&self) -> usize {
        0
    }
    fn size(&self) -> usize {
        1
    }
    fn all_gather_into(&self, local: &[f64], _counts: &[usize], out: &mut [f64]) {
        out.copy_from_slice(local);
    }
    fn barrier(&self) {}
}

/// Which rank owns which elements: `order` lists every element once, rank r owning
/// `order[start[r]..start[r + 1]]` (in that order, which is also the order of its blocks
/// in every all-gather).
#[derive(Clone, Debug, PartialEq)]
pub struct Partition {
    /// Element indices in Morton order of their centroids (ties by index).
    pub order: Vec<u32>,
    /// `size + 1` offsets into `order`.
    pub start: Vec<usize>,
}

/// The Morton code of `p` in the box `lo..hi`: 21 bits per axis, interleaved. Clamped to
/// the last cell on the box's upper faces (where `p · 2^21` would wrap to 0).
fn morton(p: Vec3, lo: Vec3, hi: Vec3) -> u64 {
    let cell = |x: f64, a: f64, b: f64| -> u64 {
        let t = if b > a { (x - a) / (b - a) } else { 0.0 };
        ((t * (1u64 << 21) as f64) as u64).min((1 << 21) - 1)
    };
    let spread = |v: u64| {
        let mut x = v & 0x1f_ffff;
        x = (x | (x << 32)) & 0x1f_0000_0000_ffff;
        x = (x | (x << 16)) & 0x1f_0000_ff00_00ff;
        x = (x | (x << 8)) & 0x100f_00f0_0f00_f00f;
        x = (x | (x << 4)) & 0x10c3_0c30_c30c_30c3;
        x = (x | (x << 2)) & 0x1249_2492_4924_9249;
        x
    };
    spread(cell(p.x, lo.x, hi.x))
        | spread(cell(p.y, lo.y, hi.y)) << 1
        | spread(cell(p.z, lo.z, hi.z)) << 2
}

impl Partition {
    /// The elements (by their centroids) in Morton order, cut into `ranks` contiguous
    /// blocks of about equal total `cost` (one estimate per element, ≥ 0): block r holds
    /// the elements whose cost prefix starts in `[r C / ranks, (r + 1) C / ranks)`, C the
    /// total. The result depends only on the centroids, costs and rank count.
    pub fn morton(centroids: &[Vec3], cost: &[f64], ranks: usize) -> Partition {
        let ranks = ranks.max(1);
        let n = centroids.len();
        let (mut lo, mut hi) = (Vec3::splat(f64::INFINITY), Vec3::splat(f64::NEG_INFINITY));
        for c in centroids {
            lo = lo.min(*c);
            hi = hi.max(*c);
        }
        let mut keyed: Vec<(u64, u32)> = centroids
            .iter()
            .enumerate()
            .map(|(i, c)| (morton(*c, lo, hi), i as u32))
            .collect();
        keyed.sort_unstable();
        let order: Vec<u32> = keyed.into_iter().map(|(_, i)| i).collect();
        let total: f64 = order.iter().map(|&i| cost[i as usize].max(0.0)).sum();
        let mut start = vec![0; ranks + 1];
        start[ranks] = n;
        let mut prefix = 0.0;
        let mut r = 1;
        for (k, &i) in order.iter().enumerate() {
            while r < ranks && prefix >= total * r as f64 / ranks as f64 && total > 0.0 {
                start[r] = k;
                r += 1;
            }
            prefix += cost[i as usize].max(0.0);
        }
        while r < ranks {
            start[r] = if total > 0.0 { n } else { n * r / ranks };
            r += 1;
        }
        Partition { order, start }
    }
    /// Number of ranks.
    pub fn ranks(&self) -> usize {
        self.start.len() - 1
    }
    /// The elements rank r owns, in its order.
    pub fn owned(&self, r: usize) -> &[u32] {
        &self.order[self.start[r]..self.start[r + 1]]
    }
    /// Every rank's count of owned elements times `per` (the counts of an all-gather of
    /// `per` values per element).
    pub fn counts(&self, per: usize) -> Vec<usize> {
        self.start.windows(2).map(|w| (w[1] - w[0]) * per).collect()
    }
}

/// All-gather one colour per owned element into the full per-element vector `full`:
/// `local[k]` is the value of `partition.owned(rank)[k]`.
pub fn gather_rgb(
    comm: &dyn Communicator,
    partition: &Partition,
    local: &[Rgb],
    full: &mut [Rgb],
    scratch: &mut Vec<f64>,
) {
    let flat: Vec<f64> = local.iter().flat_map(|v| v.0).collect();
    scratch.resize(partition.order.len() * 3, 0.0);
    comm.all_gather_into(&flat, &partition.counts(3), scratch);
    for (k, &e) in partition.order.iter().enumerate() {
        full[e as usize] = Rgb([scratch[3 * k], scratch[3 * k + 1], scratch[3 * k + 2]]);
    }
}

/// The whole solution from every rank's radiosity `b` (already whole on each rank) and
/// its own receivers' irradiance `g_owned`: a collective, every rank must call it.
pub(crate) fn gathered_solution(
    comm: &dyn Communicator,
    partition: &Partition,
    b: &[Rgb],
    g_owned: &[Rgb],
) -> crate::solve::Solution {
    let mut irradiance = vec![Rgb::ZERO; b.len()];
    let mut scratch = Vec::new();
    gather_rgb(comm, partition, g_owned, &mut irradiance, &mut scratch);
    crate::solve::Solution {
        radiosity: b.to_vec(),
        irradiance,
    }
}

/// All-gather one value per owned element into a per-element vector.
pub fn gather_f64(comm: &dyn Communicator, partition: &Partition, local: &[f64]) -> Vec<f64> {
    let mut flat = vec![0.0; partition.order.len()];
    comm.all_gather_into(local, &partition.counts(1), &mut flat);
    let mut full = vec![0.0; flat.len()];
    for (k, &e) in partition.order.iter().enumerate() {
        full[e as usize] = flat[k];
    }
    full
}

/// The form factor rows of the elements one rank owns, each exactly as
/// [`crate::formfactor::FormFactorMatrix::compute`] would store it
/// ([`FormFactor::row_as_stored`]).
pub struct LocalRows {
    /// The elements whose rows these are, in the rank's order.
    pub elements: Vec<u32>,
    n: usize,
    data: Vec<f32>,
}

impl LocalRows {
    /// Bytes the rows of `rows` elements of an `n`-element mesh need.
    pub fn bytes(rows: usize, n: usize) -> u128 {
        rows as u128 * n as u128 * 4
    }
    /// Compute the rows of `elements` (of an `n`-element mesh) with `ff`;
    /// `progress(rows_done)` after every row, from worker threads.
    pub fn compute(
        ff: &dyn FormFactor,
        elements: &[u32],
        n: usize,
        progress: &(dyn Fn(usize) + Sync),
    ) -> LocalRows {
        let mut data = vec![0.0f32; elements.len() * n];
        crate::formfactor::fill_rows(
            &mut data,
            n,
            |k, row| ff.row_as_stored(ElementId(elements[k]), row),
            progress,
        );
        LocalRows {
            elements: elements.to_vec(),
            n,
            data,
        }
    }
    /// Row k (of element `elements[k]`): `F_ij` for all j.
    pub fn row(&self, k: usize) -> &[f32] {
        &self.data[k * self.n..(k + 1) * self.n]
    }
    /// Number of rows.
    pub fn len(&self) -> usize {
        self.elements.len()
    }
    /// True when this rank owns no element.
    pub fn is_empty(&self) -> bool {
        self.elements.is_empty()
    }
    /// `Σ_j F_ij` per row, summed in order as [`crate::formfactor::FormFactorMatrix::row_sums`].
    pub fn row_sums(&self) -> Vec<f64> {
        (0..self.len())
            .map(|k| self.row(k).iter().map(|&x| x as f64).sum())
            .collect()
    }
    /// `g_k = Σ_j F_ij b_j` for every local row (parallel over rows, each summed in order,
    /// bit for bit [`crate::solve::multiply`]'s value for that row).
    pub fn multiply(&self, b: &[Rgb], g: &mut [Rgb]) {
        let row = |(k, gk): (usize, &mut Rgb)| *gk = crate::solve::row_dot(self.row(k), b);
        #[cfg(feature = "parallel")]
        {
            use rayon::prelude::*;
            g.par_iter_mut().enumerate().for_each(row);
        }
        #[cfg(not(feature = "parallel"))]
        g.iter_mut().enumerate().for_each(row);
    }
}

#[cfg(test)]
mod tests;
