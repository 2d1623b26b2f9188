//! Progressive refinement over ranks: every rank keeps the radiosity and unshot radiosity
//! of the receivers it owns and their rows of F (so `F_ji`, what a shot from i gives
//! receiver j, is read from receiver j's own row). Each shot, one all-gather of every
//! rank's best candidate (largest unshot power `A Δb` summed over the channels; of equal
//! powers the lowest element id, as the single process's scan in element order picks)
//! with its unshot radiosity and the rank's total unshot power chooses the shooter on
//! every rank alike; every rank then updates its own receivers.
//!
//! The shots are the single process's (on a stored matrix) one by one; only the total
//! unshot power is added in rank order, so the shot it stops at may differ from the
//! single process's by rounding, within the tolerance.

use super::{gather_rgb, Communicator, LocalRows, Partition};
use crate::math::Rgb;
use crate::solve::{Progress, Solution, Solver, System};

/// Progressive refinement on each rank's own rows.
pub struct DistributedProgressive<'a> {
    system: &'a System,
    rows: &'a LocalRows,
    partition: &'a Partition,
    comm: &'a dyn Communicator,
    /// Radiosity, unshot radiosity and irradiance: valid for the owned elements only.
    b: Vec<Rgb>,
    unshot: Vec<Rgb>,
    irradiance: Vec<Rgb>,
    /// The next shooter and what it shoots.
    next: usize,
    shoot: Rgb,
    shots: usize,
    residual: f64,
}

impl<'a> DistributedProgressive<'a> {
    /// Start with everything unshot: `b = Δb = e` (collective).
    pub fn new(
        system: &'a System,
        rows: &'a LocalRows,
        partition: &'a Partition,
        comm: &'a dyn Communicator,
    ) -> Self {
        let mut s = DistributedProgressive {
            system,
            rows,
            partition,
            comm,
            b: system.emission.clone(),
            unshot: system.emission.clone(),
            irradiance: vec![Rgb::ZERO; system.len()],
            next: 0,
            shoot: Rgb::ZERO,
            shots: 0,
            residual: 0.0,
        };
        s.choose();
        s
    }

    /// Every rank's best owned candidate and unshot total, gathered; the shooter and the
    /// residual from them.
    fn choose(&mut self) {
        let s = self.system;
        let (mut best, mut best_power) = (u32::MAX, -1.0);
        let mut total = Rgb::ZERO;
        for &j in &self.rows.elements {
            let p = self.unshot[j as usize] * s.area[j as usize];
            total += p;
            let ps = p.sum();
            if ps > best_power || (ps == best_power && j < best) {
                best_power = ps;
                best = j;
            }
        }
        let u = if best == u32::MAX {
            Rgb::ZERO
        } else {
            self.unshot[best as usize]
        };
        let mine = [
            best_power,
            best as f64,
            u.0[0],
            u.0[1],
            u.0[2],
            total.0[0],
            total.0[1],
            total.0[2],
        ];
        // Eight values from every rank: one collective per shot.
        let size = self.comm.size();
        let mut all = vec![0.0; 8 * size];
        self.comm.all_gather_into(&mine, &vec![8; size], &mut all);
        let (mut win, mut win_power, mut shoot) = (u32::MAX, -1.0, Rgb::ZERO);
        let mut sum = Rgb::ZERO;
        for c in all.chunks_exact(8) {
            let (p, j) = (c[0], c[1] as u32);
            if j != u32::MAX && (p > win_power || (p == win_power && j < win)) {
                win_power = p;
                win = j;
                shoot = Rgb([c[2], c[3], c[4]]);
            }
            sum += Rgb([c[5], c[6], c[7]]);
        }
        self.next = if win == u32::MAX { 0 } else { win as usize };
        self.shoot = shoot;
        let e = s.emitted_power();
        self.residual = (0..3)
            .map(|c| if e.0[c] > 0.0 { sum.0[c] / e.0[c] } else { 0.0 })
            .fold(0.0, f64::max);
    }
}

impl Solver for DistributedProgressive<'_> {
    fn step(&mut self) -> Progress {
        let s = self.system;
        let (i, shoot) = (self.next, self.shoot);
        self.unshot[i] = Rgb::ZERO;
        for k in 0..self.rows.len() {
            let j = self.rows.elements[k] as usize;
            let f = self.rows.row(k)[i] as f64;
            if f != 0.0 {
                let dh = shoot * f;
                self.irradiance[j] += dh;
                let db = s.reflectance[j].mul_rgb(dh);
                self.b[j] += db;
                self.unshot[j] += db;
            }
        }
        self.choose();
        self.shots += 1;
        Progress {
            iteration: self.shots,
            residual: self.residual,
        }
    }
    fn radiosity(&self) -> &[Rgb] {
        &self.b
    }
    /// Collective: every rank must call it.
    fn solution(&self) -> Solution {
        let own =
            |v: &[Rgb]| -> Vec<Rgb> { self.rows.elements.iter().map(|&j| v[j as usize]).collect() };
        let n = self.system.len();
        let (mut radiosity, mut irradiance) = (vec![Rgb::ZERO; n], vec![Rgb::ZERO; n]);
        let mut scratch = Vec::new();
        gather_rgb(
            self.comm,
            self.partition,
            &own(&self.b),
            &mut radiosity,
            &mut scratch,
        );
        gather_rgb(
            self.comm,
            self.partition,
            &own(&self.irradiance),
            &mut irradiance,
            &mut scratch,
        );
        Solution {
            radiosity,
            irradiance,
        }
    }
    fn residual(&self) -> f64 {
        self.residual
    }
    fn default_max_steps(&self) -> usize {
        self.system.len().saturating_mul(1000).max(10_000)
    }
}
