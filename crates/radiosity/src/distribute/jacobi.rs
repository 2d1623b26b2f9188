//! Jacobi iteration over ranks: each rank updates the elements it owns from the previous
//! iterate, and one all-gather per sweep gives every rank the new iterate.
//!
//! The single process's sweep k computes `b_k = e + ρ g_(k−1)`, then `g_k = F b_k` and the
//! residual `Σ_i A_i |e_i + ρ_i g_k,i − b_k,i|`, whose terms are `b_(k+1),i − b_k,i` bit
//! for bit. So this solver runs one gather ahead: after sweep k every rank holds the whole
//! `b_k` and the whole `b_(k+1)`, and sums the residual of `b_k` over all elements in
//! element order, as the single process does. Its numbers, and the sweep it stops at, are
//! the single process's at any rank count.

use super::{gather_rgb, gathered_solution, Communicator, LocalRows, Partition};
use crate::math::Rgb;
use crate::solve::{Progress, Solution, Solver, System};

/// Jacobi iteration on each rank's own rows.
pub struct DistributedJacobi<'a> {
    system: &'a System,
    rows: &'a LocalRows,
    partition: &'a Partition,
    comm: &'a dyn Communicator,
    /// The current iterate, every element.
    b: Vec<Rgb>,
    /// The next iterate `e + ρ F b`, every element.
    next: Vec<Rgb>,
    /// `F b` for the owned rows.
    g: Vec<Rgb>,
    iteration: usize,
    residual: f64,
    scratch: Vec<f64>,
}

impl<'a> DistributedJacobi<'a> {
    /// Start from `b = e` (collective: one all-gather).
    pub fn new(
        system: &'a System,
        rows: &'a LocalRows,
        partition: &'a Partition,
        comm: &'a dyn Communicator,
    ) -> Self {
        let n = system.len();
        let mut s = DistributedJacobi {
            system,
            rows,
            partition,
            comm,
            b: system.emission.clone(),
            next: vec![Rgb::ZERO; n],
            g: vec![Rgb::ZERO; rows.len()],
            iteration: 0,
            residual: 0.0,
            scratch: Vec::new(),
        };
        s.advance();
        s
    }

    /// `g = F b` on the own rows, the next iterate gathered from every rank, and the
    /// residual of `b` from the two.
    fn advance(&mut self) {
        let s = self.system;
        self.rows.multiply(&self.b, &mut self.g);
        let local: Vec<Rgb> = self
            .rows
            .elements
            .iter()
            .zip(&self.g)
            .map(|(&i, g)| {
                let i = i as usize;
                s.emission[i] + s.reflectance[i].mul_rgb(*g)
            })
            .collect();
        gather_rgb(
            self.comm,
            self.partition,
            &local,
            &mut self.next,
            &mut self.scratch,
        );
        // e + ρ g − b, element by element as `solve::residual_of` computes it.
        let r: Vec<Rgb> = self
            .next
            .iter()
            .zip(&self.b)
            .map(|(x, b)| *x - *b)
            .collect();
        self.residual = s.fraction_of_emitted(&r);
    }
}

impl Solver for DistributedJacobi<'_> {
    fn step(&mut self) -> Progress {
        std::mem::swap(&mut self.b, &mut self.next);
        self.advance();
        self.iteration += 1;
        Progress {
            iteration: self.iteration,
            residual: self.residual,
        }
    }
    fn radiosity(&self) -> &[Rgb] {
        &self.b
    }
    /// Collective (gathers the irradiance of every rank's rows), unlike the single
    /// process solvers' `solution`: every rank must call it.
    fn solution(&self) -> Solution {
        gathered_solution(self.comm, self.partition, &self.b, &self.g)
    }
    fn residual(&self) -> f64 {
        self.residual
    }
}
