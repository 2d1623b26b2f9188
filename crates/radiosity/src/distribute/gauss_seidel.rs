//! Gauss–Seidel inside a rank, block Jacobi between ranks (the group-iterative scheme of
//! Funkhouser 1996 and Meneveaux & Bouatouch 1999): each rank sweeps the elements it owns
//! in its order, in place, reading the other ranks' elements as they were after the last
//! exchange; then one all-gather of the owned values per sweep. The residual of the new
//! iterate is then measured as the single process measures it, each rank summing its own
//! rows' terms; those sums are added in rank order, so the sweep it stops at may differ
//! from the single process's, and the answer agrees with it within the tolerance.

use super::{gather_rgb, gathered_solution, Communicator, LocalRows, Partition};
use crate::math::Rgb;
use crate::solve::{row_dot, Progress, Solution, Solver, System};

/// Block Gauss–Seidel on each rank's own rows.
pub struct BlockGaussSeidel<'a> {
    system: &'a System,
    rows: &'a LocalRows,
    partition: &'a Partition,
    comm: &'a dyn Communicator,
    b: Vec<Rgb>,
    /// `F b` for the owned rows.
    g: Vec<Rgb>,
    iteration: usize,
    residual: f64,
    scratch: Vec<f64>,
}

impl<'a> BlockGaussSeidel<'a> {
    /// Start from `b = e` (collective).
    pub fn new(
        system: &'a System,
        rows: &'a LocalRows,
        partition: &'a Partition,
        comm: &'a dyn Communicator,
    ) -> Self {
        let mut s = BlockGaussSeidel {
            system,
            rows,
            partition,
            comm,
            b: system.emission.clone(),
            g: vec![Rgb::ZERO; rows.len()],
            iteration: 0,
            residual: 0.0,
            scratch: Vec::new(),
        };
        s.measure();
        s
    }

    /// `g = F b` on the own rows and the residual of b, summed over the ranks.
    fn measure(&mut self) {
        let s = self.system;
        self.rows.multiply(&self.b, &mut self.g);
        let mut p = [0.0; 3];
        for (&i, g) in self.rows.elements.iter().zip(&self.g) {
            let i = i as usize;
            let r = (s.emission[i] + s.reflectance[i].mul_rgb(*g) - self.b[i]).abs() * s.area[i];
            for c in 0..3 {
                p[c] += r.0[c];
            }
        }
        // Three sums from every rank, added in rank order (one collective).
        let size = self.comm.size();
        let mut all = vec![0.0; 3 * size];
        self.comm.all_gather_into(&p, &vec![3; size], &mut all);
        let p: [f64; 3] = std::array::from_fn(|c| (0..size).map(|r| all[3 * r + c]).sum());
        let e = s.emitted_power();
        self.residual = (0..3)
            .map(|c| if e.0[c] > 0.0 { p[c] / e.0[c] } else { 0.0 })
            .fold(0.0, f64::max);
    }
}

impl Solver for BlockGaussSeidel<'_> {
    fn step(&mut self) -> Progress {
        let s = self.system;
        let mut local = Vec::with_capacity(self.rows.len());
        for k in 0..self.rows.len() {
            let i = self.rows.elements[k] as usize;
            let gathered = row_dot(self.rows.row(k), &self.b);
            self.b[i] = s.emission[i] + s.reflectance[i].mul_rgb(gathered);
            local.push(self.b[i]);
        }
        gather_rgb(
            self.comm,
            self.partition,
            &local,
            &mut self.b,
            &mut self.scratch,
        );
        self.measure();
        self.iteration += 1;
        Progress {
            iteration: self.iteration,
            residual: self.residual,
        }
    }
    fn radiosity(&self) -> &[Rgb] {
        &self.b
    }
    /// Collective: every rank must call it.
    fn solution(&self) -> Solution {
        gathered_solution(self.comm, self.partition, &self.b, &self.g)
    }
    fn residual(&self) -> f64 {
        self.residual
    }
}
