//! The Neumann series `b = e + (ρF) e + (ρF)² e + …`, one bounce per step.
//!
//! After k steps, `b` is the sum of the first k + 1 terms and [`NeumannSeries::term`] is
//! the k-th term: the light that has bounced exactly k times (W/m²), so a caller can show
//! an image per bounce. The residual of the partial sum `S_k` is exactly the next term,
//! `e + ρF S_k − S_k = (ρF)^{k+1} e`.

use super::{multiply, Progress, Solution, Solver, System};
use crate::formfactor::FormFactorMatrix;
use crate::math::Rgb;

/// The Neumann series on a stored matrix.
pub struct NeumannSeries<'a> {
    system: &'a System,
    f: &'a FormFactorMatrix,
    b: Vec<Rgb>,
    term: Vec<Rgb>,
    next: Vec<Rgb>,
    g: Vec<Rgb>,
    bounce: usize,
    residual: f64,
}

impl<'a> NeumannSeries<'a> {
    /// Start with the zeroth term, `b = e`.
    pub fn new(system: &'a System, f: &'a FormFactorMatrix) -> Self {
        let b = system.emission.clone();
        let n = b.len();
        let mut s = NeumannSeries {
            system,
            f,
            term: b.clone(),
            b,
            next: vec![Rgb::ZERO; n],
            g: vec![Rgb::ZERO; n],
            bounce: 0,
            residual: 0.0,
        };
        s.advance_next();
        s
    }

    fn advance_next(&mut self) {
        multiply(self.f, &self.term, &mut self.g);
        for i in 0..self.next.len() {
            self.next[i] = self.system.reflectance[i].mul_rgb(self.g[i]);
        }
        self.residual = self.system.fraction_of_emitted(&self.next);
    }

    /// The number of bounces summed so far.
    pub fn bounce(&self) -> usize {
        self.bounce
    }
    /// The latest term: radiosity of light that bounced exactly [`Self::bounce`] times, W/m².
    pub fn term(&self) -> &[Rgb] {
        &self.term
    }
}

impl Solver for NeumannSeries<'_> {
    fn step(&mut self) -> Progress {
        std::mem::swap(&mut self.term, &mut self.next);
        for (b, t) in self.b.iter_mut().zip(&self.term) {
            *b += *t;
        }
        self.bounce += 1;
        self.advance_next();
        Progress {
            iteration: self.bounce,
            residual: self.residual,
        }
    }
    fn radiosity(&self) -> &[Rgb] {
        &self.b
    }
    fn solution(&self) -> Solution {
        let mut g = vec![Rgb::ZERO; self.b.len()];
        multiply(self.f, &self.b, &mut g);
        Solution {
            radiosity: self.b.clone(),
            irradiance: g,
        }
    }
    fn residual(&self) -> f64 {
        self.residual
    }
}
