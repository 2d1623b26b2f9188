//! Gauss–Seidel iteration: each `b_i ← e_i + ρ_i Σ_j F_ij b_j` uses the values already
//! updated in this sweep. Sweeps are sequential (in element order), hence deterministic;
//! the residual after a sweep costs one extra parallel product.

use super::{multiply, residual_of, Progress, Solution, Solver, System};
use crate::formfactor::FormFactorMatrix;
use crate::math::Rgb;

/// Gauss–Seidel iteration on a stored matrix.
pub struct GaussSeidel<'a> {
    system: &'a System,
    f: &'a FormFactorMatrix,
    b: Vec<Rgb>,
    g: Vec<Rgb>,
    iteration: usize,
    residual: f64,
}

impl<'a> GaussSeidel<'a> {
    /// Start from `b = e`.
    pub fn new(system: &'a System, f: &'a FormFactorMatrix) -> Self {
        let b = system.emission.clone();
        let mut g = vec![Rgb::ZERO; b.len()];
        multiply(f, &b, &mut g);
        let residual = residual_of(system, &b, &g);
        GaussSeidel {
            system,
            f,
            b,
            g,
            iteration: 0,
            residual,
        }
    }
}

impl Solver for GaussSeidel<'_> {
    fn step(&mut self) -> Progress {
        let s = self.system;
        for i in 0..self.b.len() {
            let r = self.f.row(i);
            let mut acc = [0.0f64; 3];
            for (fij, bj) in r.iter().zip(&self.b) {
                let w = *fij as f64;
                acc[0] += w * bj.0[0];
                acc[1] += w * bj.0[1];
                acc[2] += w * bj.0[2];
            }
            self.b[i] = s.emission[i] + s.reflectance[i].mul_rgb(Rgb(acc));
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
