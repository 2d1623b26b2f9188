//! Progressive refinement (Cohen, Chen, Wallace & Greenberg 1988): Southwell iteration by
//! shooting.
//!
//! Each step, the element i with the largest unshot power `A_i Δb_i` (summed over the
//! channels) shoots it: every element j receives irradiance `ΔH_j = F_ji Δb_i`, and its
//! radiosity and unshot radiosity grow by `ρ_j ΔH_j`.
//!
//! * With a stored matrix, `F_ji` is read from column i (contiguously when the matrix is
//!   given transposed, [`Transport::Transposed`]): this is exact Southwell relaxation of
//!   the very system the gathering solvers solve, so all solvers agree.
//! * Without one, only row i is computed (a hemicube or ray-cast row from the shooter)
//!   and reciprocity gives the column, `F_ji = F_ij A_i / A_j`. Then F is never stored,
//!   and each shot distributes exactly the energy its row sum lets through. This is the
//!   same system when F is reciprocal (ray casting is, by construction; the hemicube
//!   approximately).
//!
//! The residual reported is the unshot power as a fraction of emitted power. For display
//! before convergence, [`Progressive::display_radiosity`] adds the ambient term (an
//! estimate of the light not yet shot, spread uniformly).

use super::{Progress, Solution, Solver, System, Transport};
use crate::math::Rgb;

/// Progressive refinement over stored or on-demand rows.
pub struct Progressive<'a> {
    system: &'a System,
    transport: Transport<'a>,
    b: Vec<Rgb>,
    unshot: Vec<Rgb>,
    irradiance: Vec<Rgb>,
    row: Vec<f32>,
    next: usize,
    shots: usize,
    residual: f64,
}

impl<'a> Progressive<'a> {
    /// Start with everything unshot: `b = Δb = e`.
    pub fn new(system: &'a System, transport: Transport<'a>) -> Self {
        let b = system.emission.clone();
        let n = b.len();
        let mut s = Progressive {
            system,
            transport,
            unshot: b.clone(),
            b,
            irradiance: vec![Rgb::ZERO; n],
            row: Vec::with_capacity(n),
            next: 0,
            shots: 0,
            residual: 0.0,
        };
        let (best, frac) = s.scan();
        s.next = best;
        s.residual = frac;
        s
    }

    fn scan(&self) -> (usize, f64) {
        let mut best = 0;
        let mut best_power = -1.0;
        let mut total = Rgb::ZERO;
        for (j, u) in self.unshot.iter().enumerate() {
            let p = *u * self.system.area[j];
            total += p;
            if p.sum() > best_power {
                best_power = p.sum();
                best = j;
            }
        }
        (best, self.fraction(total))
    }

    fn fraction(&self, unshot_power: Rgb) -> f64 {
        let e = self.system.emitted_power();
        (0..3)
            .map(|c| {
                if e.0[c] > 0.0 {
                    unshot_power.0[c] / e.0[c]
                } else {
                    0.0
                }
            })
            .fold(0.0, f64::max)
    }

    /// Radiosity for display before convergence, W/m²: `b + ρ × ambient`, where the
    /// ambient term is the unshot power per unit area, scaled by `1/(1 − ρ_avg)` for its
    /// interreflection (ρ_avg the area-weighted mean reflectance).
    pub fn display_radiosity(&self) -> Vec<Rgb> {
        let s = self.system;
        let total_area: f64 = s.area.iter().sum();
        let mut mean_rho = Rgb::ZERO;
        for (a, r) in s.area.iter().zip(&s.reflectance) {
            mean_rho += *r * *a;
        }
        let mean_rho = mean_rho / total_area;
        let unshot = s.power(&self.unshot) / total_area;
        let ambient = Rgb(std::array::from_fn(|c| unshot.0[c] / (1.0 - mean_rho.0[c])));
        self.b
            .iter()
            .zip(&s.reflectance)
            .map(|(b, r)| *b + r.mul_rgb(ambient))
            .collect()
    }

    /// Unshot radiosity Δb per element, W/m².
    pub fn unshot(&self) -> &[Rgb] {
        &self.unshot
    }
}

impl Solver for Progressive<'_> {
    fn step(&mut self) -> Progress {
        let s = self.system;
        let n = self.b.len();
        let i = self.next;
        let shoot = self.unshot[i];
        self.unshot[i] = Rgb::ZERO;
        // self.row[j] = ΔH_j / Δb_i = F_ji.
        match self.transport {
            Transport::Matrix(m) => {
                self.row.clear();
                self.row.extend((0..n).map(|j| m.get(j, i)));
            }
            Transport::Transposed(t) => {
                self.row.clear();
                self.row.extend_from_slice(t.row(i));
            }
            Transport::Rows(_) => {
                self.transport.row_into(i, &mut self.row, n);
                let ai = s.area[i];
                for (j, f) in self.row.iter_mut().enumerate() {
                    *f = (*f as f64 * ai / s.area[j]) as f32;
                }
            }
        }
        let mut best = 0;
        let mut best_power = -1.0;
        let mut total = Rgb::ZERO;
        for j in 0..n {
            let f = self.row[j] as f64;
            if f != 0.0 {
                let dh = shoot * f;
                self.irradiance[j] += dh;
                let db = s.reflectance[j].mul_rgb(dh);
                self.b[j] += db;
                self.unshot[j] += db;
            }
            let p = self.unshot[j] * s.area[j];
            total += p;
            if p.sum() > best_power {
                best_power = p.sum();
                best = j;
            }
        }
        self.next = best;
        self.residual = self.fraction(total);
        self.shots += 1;
        Progress {
            iteration: self.shots,
            residual: self.residual,
        }
    }
    fn radiosity(&self) -> &[Rgb] {
        &self.b
    }
    fn solution(&self) -> Solution {
        Solution {
            radiosity: self.b.clone(),
            irradiance: self.irradiance.clone(),
        }
    }
    fn residual(&self) -> f64 {
        self.residual
    }
    fn default_max_steps(&self) -> usize {
        self.b.len().saturating_mul(1000).max(10_000)
    }
}
