//! Jacobi iteration: `b ← e + ρ F b`, all elements from the previous iterate.
//!
//! Started from `b = e`, the k-th iterate is the Neumann partial sum of k bounces. Each
//! step is one parallel matrix–vector product; the residual reported is exactly that of
//! the new iterate (the product computed for it is reused by the next step).

use super::{GatherState, Progress, Solution, Solver, System};
use crate::formfactor::FormFactorMatrix;
use crate::math::Rgb;

/// Jacobi iteration on a stored matrix.
pub struct Jacobi<'a>(GatherState<'a>);

impl<'a> Jacobi<'a> {
    /// Start from `b = e`.
    pub fn new(system: &'a System, f: &'a FormFactorMatrix) -> Self {
        Jacobi(GatherState::new(system, f))
    }
}

impl Solver for Jacobi<'_> {
    fn step(&mut self) -> Progress {
        let st = &mut self.0;
        let s = st.system;
        for i in 0..st.b.len() {
            st.b[i] = s.emission[i] + s.reflectance[i].mul_rgb(st.g[i]);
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
