//! Gauss–Seidel iteration: each `b_i ← e_i + ρ_i Σ_j F_ij b_j` uses the values already
//! updated in this sweep. Sweeps are sequential (in element order), hence deterministic;
//! the residual after a sweep costs one extra parallel product.

use super::{row_dot, GatherState, Progress, Solution, Solver, System};
use crate::formfactor::FormFactorMatrix;
use crate::math::Rgb;

/// Gauss–Seidel iteration on a stored matrix.
pub struct GaussSeidel<'a>(GatherState<'a>);

impl<'a> GaussSeidel<'a> {
    /// Start from `b = e`.
    pub fn new(system: &'a System, f: &'a FormFactorMatrix) -> Self {
        GaussSeidel(GatherState::new(system, f))
    }
}

impl Solver for GaussSeidel<'_> {
    fn step(&mut self) -> Progress {
        let st = &mut self.0;
        let s = st.system;
        for i in 0..st.b.len() {
            let gathered = row_dot(st.f.row(i), &st.b);
            st.b[i] = s.emission[i] + s.reflectance[i].mul_rgb(gathered);
        }
        st.finish_sweep()
    }
    fn radiosity(&self) -> &[Rgb] {
        &self.0.b
    }
    fn solution(&self) -> Solution {
        self.0.solution()
    }
    fn residual(&self) -> f64 {
        self.0.residual()
    }
}
