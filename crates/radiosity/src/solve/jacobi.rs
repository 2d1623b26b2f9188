//! Jacobi iteration: `b ← e + ρ F b`, all elements from the previous iterate.
//!
//! Started from `b = e`, the k-th iterate is the Neumann partial sum of k bounces. Each
//! step is one parallel matrix–vector product; the residual reported is exactly that of
//! the new iterate (the product computed for it is reused by the next step).

use super::{multiply, residual_of, Progress, Solution, Solver, System};
use crate::formfactor::FormFactorMatrix;
use crate::math::Rgb;

/// Jacobi iteration on a stored matrix.
pub struct Jacobi<'a> {
    system: &'a System,
    f: &'a FormFactorMatrix,
    b: Vec<Rgb>,
    g: Vec<Rgb>,
    iteration: usize,
    residual: f64,
}

impl<'a> Jacobi<'a> {
    /// Start from `b = e`.
    pub fn new(system: &'a System, f: &'a FormFactorMatrix) -> Self {
        let b = system.emission.clone();
        let mut g = vec![Rgb::ZERO; b.len()];
        multiply(f, &b, &mut g);
        let residual = residual_of(system, &b, &g);
        Jacobi {
            system,
            f,
            b,
            g,
            iteration: 0,
            residual,
        }
    }
}

impl Solver for Jacobi<'_> {
    fn step(&mut self) -> Progress {
        let s = self.system;
        for i in 0..self.b.len() {
            self.b[i] = s.emission[i] + s.reflectance[i].mul_rgb(self.g[i]);
        }
        multiply(self.f, &self.b, &mut self.g);
        self.residual = residual_of(s, &self.b, &self.g);
        self.iteration += 1;
        Progress {
            iteration: self.iteration,
            residual: self.residual,
        }
    }
    fn radiosity(&self) -> &[Rgb] {
        &self.b
    }
    fn solution(&self) -> Solution {
        Solution {
            radiosity: self.b.clone(),
            irradiance: self.g.clone(),
        }
    }
    fn residual(&self) -> f64 {
        self.residual
    }
}
