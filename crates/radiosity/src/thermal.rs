//! Radiative heat exchange in a gray, diffuse enclosure: net fluxes, powers and
//! temperatures from view factors and one boundary condition per face.
//!
//! # Physics
//!
//! Every face i is **gray and diffuse** with emissivity `ε_i ∈ (0, 1]` (dimensionless):
//! it absorbs the fraction `ε_i` of what falls on it (absorptivity = emissivity) and
//! reflects `1 − ε_i` diffusely. Its radiosity `J_i` (W/m², everything leaving it:
//! emitted plus reflected) satisfies
//!
//! ```text
//! J_i = ε_i σ T_i⁴ + (1 − ε_i) G_i
//! G_i = Σ_j F_ij J_j + (1 − Σ_j F_ij) σ T_amb⁴
//! ```
//!
//! where `G_i` (W/m²) is the irradiance, `F_ij` the view factors
//! ([`ViewFactors`]) and `σ` the [`STEFAN_BOLTZMANN`] constant. The part of the
//! hemisphere a row does not cover (`1 − Σ_j F_ij`) sees the **ambient**: black
//! surroundings at `T_amb` (K); with no ambient given, `T_amb = 0 K`. The net radiative
//! flux is `q_i = J_i − G_i` (W/m², positive = net emitted, i.e. the face loses heat by
//! radiation) and the net power `Q_i = A_i q_i` (W).
//!
//! Each face has exactly one [`Condition`]:
//!
//! * a **temperature** `T_i` (K): its row is `J_i − (1 − ε_i) Σ_j F_ij J_j =
//!   ε_i σ T_i⁴ + (1 − ε_i)(1 − Σ_j F_ij) σ T_amb⁴`, and afterwards
//!   `q_i = ε_i (σ T_i⁴ − G_i)` (equal to `J_i − G_i`, without the cancellation);
//! * a **net flux** `q_i` (W/m²): its row is `J_i − Σ_j F_ij J_j = q_i +
//!   (1 − Σ_j F_ij) σ T_amb⁴`, and afterwards `σ T_i⁴ = J_i + q_i (1 − ε_i)/ε_i`
//!   (`σ T_i⁴ = J_i` for a black face);
//! * **adiabatic** (re-radiating): a net flux of zero, so `T_i` follows from `σT_i⁴ = J_i`
//!   whatever its emissivity.
//!
//! The linear system `(I − M) J = b`, with `M_ij = (1 − ε_i) F_ij` on temperature rows
//! and `F_ij` on flux rows, is solved by restarted GMRES with a Jacobi (diagonal) right
//! preconditioner on the sparse rows: O(nnz) per iteration, no dense matrix. It is
//! non-symmetric, and close to singular when most faces are adiabatic, which GMRES
//! handles where plain Jacobi or Gauss–Seidel sweeps crawl. With the `parallel` feature
//! the matrix-vector products run over rows in parallel; every row and every reduction is
//! summed in a fixed order, so results do not depend on the thread count.
//!
//! **Energy balance.** With reciprocal view factors (`A_i F_ij = A_j F_ji`),
//! `Σ_i Q_i = Σ_i A_i (1 − Σ_j F_ij)(J_i − σ T_amb⁴)`, the power that leaves through the
//! openings to the ambient ([`HeatSolution::power_to_ambient`], 0 in a closed enclosure).
//!
//! **Well-posedness.** Something must fix the radiosity level: a face with a temperature,
//! or an opening to the ambient (a row sum below 1). A closed enclosure (row sums 1
//! within [`CLOSURE_TOLERANCE`] plus the rows' estimated view factor errors) in which no
//! face has a temperature is undetermined: the prescribed fluxes would have to balance
//! (`Σ A_i q_i = 0`) and even then `J` is known only up to a constant. [`solve`] refuses
//! it, per group of faces that see each other, rather than return an arbitrary answer.
//!
//! ```
//! use radiosity::thermal::{solve, Condition, FaceCondition, STEFAN_BOLTZMANN};
//! use radiosity::viewfactor::ViewFactors;
//!
//! // Two large parallel plates, 1 m² each, that see only each other.
//! let vf = ViewFactors::from_csr(
//!     vec![1.0, 1.0], vec![0, 1, 2], vec![1, 0], vec![1.0, 1.0], vec![0.0, 0.0],
//! )?;
//! let faces = [
//!     FaceCondition { emissivity: 0.5, condition: Condition::Temperature(500.0) },
//!     FaceCondition { emissivity: 0.8, condition: Condition::Temperature(300.0) },
//! ];
//! let s = solve(&vf, &faces, None, 1e-12)?;
//! let q = STEFAN_BOLTZMANN * (500f64.powi(4) - 300f64.powi(4)) / (1.0 / 0.5 + 1.0 / 0.8 - 1.0);
//! assert!((s.net_flux[0] - q).abs() < 1e-9 * q);
//! assert!((s.net_power[0] + s.net_power[1]).abs() < 1e-9 * q);
//! # Ok::<(), radiosity::Error>(())
//! ```

use crate::error::{Error, ErrorKind, Result};
use crate::viewfactor::ViewFactors;

/// The Stefan–Boltzmann constant σ, W/(m² K⁴) (CODATA 2018, exact in the SI since 2019).
pub const STEFAN_BOLTZMANN: f64 = 5.670374419e-8;

/// How far below 1 a row sum `Σ_j F_ij` may be for the face to count as closed (no
/// opening to the ambient), dimensionless; the row's estimated view factor errors are
/// added to it. Also how far above 1 a row sum may be before it is refused.
pub const CLOSURE_TOLERANCE: f64 = 1e-6;

/// GMRES restart length (Krylov vectors kept), at most the number of faces.
const RESTART: usize = 40;

/// The boundary condition of one face.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Condition {
    /// A prescribed temperature, K (finite, ≥ 0).
    Temperature(f64),
    /// A prescribed net radiative flux, W/m² (finite; positive = net emitted, the face
    /// loses that much per square metre by radiation; negative = net absorbed).
    NetFlux(f64),
    /// No net radiative flux (re-radiating, insulated face): `NetFlux(0.0)`.
    Adiabatic,
}

/// A face's radiative property and its boundary condition.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FaceCondition {
    /// Hemispherical total emissivity ε, dimensionless, in (0, 1]; the face is gray
    /// (absorptivity = ε) and diffuse (reflectance 1 − ε).
    pub emissivity: f64,
    /// The face's one condition: a temperature, a net flux or adiabatic.
    pub condition: Condition,
}

/// The solved enclosure, one entry per face in view factor order.
#[derive(Clone, Debug, PartialEq)]
pub struct HeatSolution {
    /// Radiosity `J_i`, W/m²: emitted plus reflected.
    pub radiosity: Vec<f64>,
    /// Irradiance `G_i`, W/m²: arriving from the other faces and the ambient.
    pub irradiance: Vec<f64>,
    /// Net radiative flux `q_i = J_i − G_i`, W/m² (positive = net emitted). Faces with a
    /// prescribed flux report the prescribed value.
    pub net_flux: Vec<f64>,
    /// Net radiative power `Q_i = A_i q_i`, W.
    pub net_power: Vec<f64>,
    /// Temperature `T_i`, K: the prescribed one, or the one the flux condition implies.
    pub temperature: Vec<f64>,
    /// Power leaving through the openings to the ambient,
    /// `Σ_i A_i (1 − Σ_j F_ij)(J_i − σ T_amb⁴)`, W; 0 in a closed enclosure. Equal to
    /// `Σ_i Q_i` (energy balance) for reciprocal view factors.
    pub power_to_ambient: f64,
    /// GMRES iterations (matrix-vector products) taken.
    pub iterations: usize,
    /// Achieved relative residual `‖b − (I − M) J‖ / ‖b‖`, dimensionless.
    pub residual: f64,
}

fn invalid(message: String) -> Error {
    Error::new(ErrorKind::InvalidConfig, message)
}

/// Solve the gray diffuse enclosure for every face's radiosity, flux and temperature.
///
/// `faces[i]` is the condition of view factor row i; `ambient_temperature` (K) is what
/// the openings (`Σ_j F_ij < 1`) see, 0 K when `None`; `tolerance` is the relative
/// residual `‖b − (I − M) J‖ / ‖b‖` to stop at (typically 1e-10; rounding limits it to
/// about 1e-14).
///
/// Errors (never panics): a length mismatch, an emissivity outside (0, 1], a negative or
/// non-finite temperature, a non-finite flux or ambient, a tolerance outside (0, 1), a
/// row sum above 1, an undetermined closed enclosure (see the module notes), a flux
/// condition that would need a negative `T⁴`, or no convergence.
pub fn solve(
    view_factors: &ViewFactors,
    faces: &[FaceCondition],
    ambient_temperature: Option<f64>,
    tolerance: f64,
) -> Result<HeatSolution> {
    let n = view_factors.len();
    if faces.len() != n {
        return Err(invalid(format!(
            "{} face conditions for {n} faces in the view factors",
            faces.len()
        )));
    }
    if !(tolerance > 0.0 && tolerance < 1.0) {
        return Err(invalid(format!(
            "the solver tolerance must be in (0, 1), got {tolerance}"
        )));
    }
    let t_amb = ambient_temperature.unwrap_or(0.0);
    if !(t_amb >= 0.0 && t_amb.is_finite()) {
        return Err(invalid(format!(
            "the ambient temperature must be finite and ≥ 0 K, got {t_amb}"
        )));
    }
    let e_amb = STEFAN_BOLTZMANN * t_amb.powi(4);
    for (i, f) in faces.iter().enumerate() {
        let e = f.emissivity;
        if !(e > 0.0 && e <= 1.0) {
            return Err(invalid(format!(
                "face {i}: emissivity {e} must be in (0, 1]"
            )));
        }
        match f.condition {
            Condition::Temperature(t) if !(t >= 0.0 && t.is_finite()) => {
                return Err(invalid(format!(
                    "face {i}: temperature {t} K must be finite and ≥ 0"
                )));
            }
            Condition::NetFlux(q) if !q.is_finite() => {
                return Err(invalid(format!(
                    "face {i}: net flux {q} W/m² must be finite"
                )));
            }
            _ => {}
        }
    }
    if !e_amb.is_finite() {
        return Err(invalid(format!(
            "the ambient temperature {t_amb} K is too large (σT⁴ overflows)"
        )));
    }

    // Row sums and openings.
    let mut open = vec![0.0; n]; // 1 − Σ_j F_ij
    let mut anchor = vec![false; n];
    for i in 0..n {
        let s = view_factors.row_sum(i);
        let slack = CLOSURE_TOLERANCE
            + view_factors
                .row_errors(i)
                .iter()
                .map(|&e| e as f64)
                .sum::<f64>();
        if s > 1.0 + slack {
            return Err(invalid(format!(
                "view factor row {i} sums to {s}, above 1: the view factors create energy \
                 (correct their closure and reciprocity first)"
            )));
        }
        open[i] = 1.0 - s;
        anchor[i] = open[i] > slack || matches!(faces[i].condition, Condition::Temperature(_));
    }
    check_determined(view_factors, faces, &anchor)?;

    // The system (I − M) J = b: coef[i] scales row i of F.
    let mut coef = vec![0.0; n];
    let mut b = vec![0.0; n];
    for (i, f) in faces.iter().enumerate() {
        let eps = f.emissivity;
        match f.condition {
            Condition::Temperature(t) => {
                coef[i] = 1.0 - eps;
                b[i] = eps * STEFAN_BOLTZMANN * t.powi(4) + (1.0 - eps) * open[i] * e_amb;
            }
            Condition::NetFlux(q) => {
                coef[i] = 1.0;
                b[i] = q + open[i] * e_amb;
            }
            Condition::Adiabatic => {
                coef[i] = 1.0;
                b[i] = open[i] * e_amb;
            }
        }
    }
    if let Some(i) = b.iter().position(|v| !v.is_finite()) {
        return Err(invalid(format!(
            "face {i}: the temperature or flux is too large (σT⁴ overflows)"
        )));
    }
    let system = System {
        vf: view_factors,
        coef,
    };
    // Solve for J / scale so that norms cannot overflow.
    let scale = b.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let (j, iterations, residual) = if scale == 0.0 {
        (vec![0.0; n], 0, 0.0)
    } else {
        let bs: Vec<f64> = b.iter().map(|v| v / scale).collect();
        let diag_inv: Vec<f64> = (0..n)
            .map(|i| {
                let d = 1.0 - system.coef[i] * view_factors.get(i, i);
                if d > 1e-12 {
                    1.0 / d
                } else {
                    1.0
                }
            })
            .collect();
        let max_iterations = (20 * n + 1000).min(100_000);
        let out = gmres(&system, &bs, &diag_inv, tolerance, max_iterations);
        if !(out.residual <= tolerance) {
            return Err(invalid(format!(
                "the radiosity system did not converge: relative residual {:.3e} after {} \
                 iterations (tolerance {tolerance:e}); the enclosure may be nearly \
                 undetermined (closed, with almost no face at a temperature) or the \
                 tolerance below what rounding allows (about 1e-14)",
                out.residual, out.iterations
            )));
        }
        (
            out.x.iter().map(|v| v * scale).collect::<Vec<f64>>(),
            out.iterations,
            out.residual,
        )
    };

    // Irradiance, fluxes, temperatures.
    let areas = view_factors.areas();
    let mut irradiance = vec![0.0; n];
    system.incident(&j, &mut irradiance);
    for i in 0..n {
        irradiance[i] += open[i] * e_amb;
    }
    let mut net_flux = vec![0.0; n];
    let mut temperature = vec![0.0; n];
    let mut emissive = vec![0.0; n]; // σT⁴ of flux rows, W/m²
    let mut level = 0.0f64;
    for (i, f) in faces.iter().enumerate() {
        let eps = f.emissivity;
        match f.condition {
            Condition::Temperature(t) => {
                net_flux[i] = eps * (STEFAN_BOLTZMANN * t.powi(4) - irradiance[i]);
                temperature[i] = t;
            }
            Condition::NetFlux(q) => {
                net_flux[i] = q;
                let extra = q * ((1.0 - eps) / eps);
                emissive[i] = j[i] + extra;
                level = level.max(j[i].abs() + extra.abs());
            }
            Condition::Adiabatic => {
                emissive[i] = j[i];
                level = level.max(j[i].abs());
            }
        }
    }
    let allowed = (1e3 * tolerance + 1e-12) * level;
    for (i, f) in faces.iter().enumerate() {
        if matches!(f.condition, Condition::Temperature(_)) {
            continue;
        }
        let e = emissive[i];
        if e < -allowed || !e.is_finite() {
            return Err(invalid(format!(
                "face {i}: the prescribed net flux {} W/m² cannot be met: it would need \
                 σT⁴ = {e:.6e} W/m² < 0 (the face would have to absorb more than reaches it)",
                net_flux[i]
            )));
        }
        temperature[i] = (e.max(0.0) / STEFAN_BOLTZMANN).sqrt().sqrt();
    }
    let net_power: Vec<f64> = (0..n).map(|i| areas[i] * net_flux[i]).collect();
    let power_to_ambient = (0..n)
        .map(|i| areas[i] * open[i] * (j[i] - e_amb))
        .sum::<f64>();
    Ok(HeatSolution {
        radiosity: j,
        irradiance,
        net_flux,
        net_power,
        temperature,
        power_to_ambient,
        iterations,
        residual,
    })
}

/// Refuse faces whose radiosity level nothing fixes: those that cannot reach a face with
/// a temperature or an opening through the view factor graph (`i → j` where `F_ij > 0`).
fn check_determined(vf: &ViewFactors, faces: &[FaceCondition], anchor: &[bool]) -> Result<()> {
    let n = vf.len();
    // Reverse edges: who sees j.
    let (indptr, indices, values, _) = vf.csr();
    let mut count = vec![0usize; n + 1];
    for (k, &j) in indices.iter().enumerate() {
        if values[k] > 0.0 {
            count[j as usize + 1] += 1;
        }
    }
    for j in 0..n {
        count[j + 1] += count[j];
    }
    let mut seen_by = vec![0u32; count[n]];
    let mut fill = count.clone();
    for i in 0..n {
        for k in indptr[i]..indptr[i + 1] {
            if values[k] > 0.0 {
                let j = indices[k] as usize;
                seen_by[fill[j]] = i as u32;
                fill[j] += 1;
            }
        }
    }
    let mut fixed = anchor.to_vec();
    let mut stack: Vec<usize> = (0..n).filter(|&i| anchor[i]).collect();
    while let Some(j) = stack.pop() {
        for &i in &seen_by[count[j]..count[j + 1]] {
            let i = i as usize;
            if !fixed[i] {
                fixed[i] = true;
                stack.push(i);
            }
        }
    }
    let loose: Vec<usize> = (0..n).filter(|&i| !fixed[i]).collect();
    if loose.is_empty() {
        return Ok(());
    }
    let power: f64 = loose
        .iter()
        .map(|&i| match faces[i].condition {
            Condition::NetFlux(q) => vf.areas()[i] * q,
            _ => 0.0,
        })
        .sum();
    let first: Vec<String> = loose.iter().take(8).map(|i| i.to_string()).collect();
    Err(invalid(format!(
        "the enclosure is undetermined: {} face(s) ({}{}) lie in a closed enclosure (view \
         factor row sums 1) where no face has a temperature, so nothing fixes the radiosity \
         level (their prescribed net powers sum to {power:.6e} W; they would have to sum \
         to 0, and even then J is fixed only up to a constant); give at least one of \
         them a temperature",
        loose.len(),
        first.join(", "),
        if loose.len() > 8 { ", …" } else { "" }
    )))
}

/// `I − M` on the sparse rows.
struct System<'a> {
    vf: &'a ViewFactors,
    /// Row scale of F: `1 − ε_i` on temperature rows, 1 on flux rows.
    coef: Vec<f64>,
}

impl System<'_> {
    /// `out = F x`, each row summed in order (parallel over rows with `parallel`).
    fn incident(&self, x: &[f64], out: &mut [f64]) {
        let row = |(i, o): (usize, &mut f64)| {
            let (cols, vals) = self.vf.row(i);
            let mut s = 0.0;
            for (&j, &f) in cols.iter().zip(vals) {
                s += f * x[j as usize];
            }
            *o = s;
        };
        #[cfg(feature = "parallel")]
        {
            use rayon::prelude::*;
            if out.len() >= 256 {
                out.par_iter_mut().enumerate().for_each(row);
                return;
            }
        }
        out.iter_mut().enumerate().for_each(row);
    }
    /// `out = (I − M) x`.
    fn apply(&self, x: &[f64], out: &mut [f64]) {
        self.incident(x, out);
        for i in 0..out.len() {
            out[i] = x[i] - self.coef[i] * out[i];
        }
    }
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

fn norm(a: &[f64]) -> f64 {
    dot(a, a).sqrt()
}

struct Gmres {
    x: Vec<f64>,
    iterations: usize,
    residual: f64,
}

/// Restarted GMRES with a diagonal right preconditioner: minimises the true residual
/// `‖b − A x‖` over each Krylov space. `b` must be non-zero. Returns the relative
/// residual reached (recomputed from `x`, not the recurrence).
fn gmres(sys: &System, b: &[f64], diag_inv: &[f64], tol: f64, max_iterations: usize) -> Gmres {
    let n = b.len();
    let m = RESTART.min(n).max(1);
    let b_norm = norm(b);
    let mut x = vec![0.0; n];
    let mut r = b.to_vec();
    let mut beta = b_norm;
    let mut iterations = 0;
    let mut stalls = 0;
    let mut basis: Vec<Vec<f64>> = Vec::with_capacity(m + 1);
    let mut z = vec![0.0; n];
    let mut w = vec![0.0; n];
    loop {
        if beta <= tol * b_norm || iterations >= max_iterations || !beta.is_finite() {
            break;
        }
        basis.clear();
        basis.push(r.iter().map(|v| v / beta).collect());
        // Columns of the Hessenberg matrix, rotated to upper triangular as they come.
        let mut h_cols: Vec<Vec<f64>> = Vec::with_capacity(m);
        let mut cs: Vec<f64> = Vec::with_capacity(m);
        let mut sn: Vec<f64> = Vec::with_capacity(m);
        let mut g = vec![0.0; m + 1];
        g[0] = beta;
        for k in 0..m {
            for ((zi, vi), di) in z.iter_mut().zip(&basis[k]).zip(diag_inv) {
                *zi = vi * di;
            }
            sys.apply(&z, &mut w);
            let w_norm0 = norm(&w);
            let mut h = vec![0.0; k + 2];
            // Modified Gram–Schmidt, repeated once when it cancelled much ("twice is
            // enough").
            let mut before = w_norm0;
            for _pass in 0..2 {
                for (j, v) in basis.iter().enumerate() {
                    let d = dot(&w, v);
                    h[j] += d;
                    for (wi, vi) in w.iter_mut().zip(v) {
                        *wi -= d * vi;
                    }
                }
                let after = norm(&w);
                if after > 0.5 * before {
                    break;
                }
                before = after;
            }
            let h_next = norm(&w);
            h[k + 1] = h_next;
            for j in 0..k {
                let t = cs[j] * h[j] + sn[j] * h[j + 1];
                h[j + 1] = -sn[j] * h[j] + cs[j] * h[j + 1];
                h[j] = t;
            }
            let (c, s) = givens(h[k], h[k + 1]);
            h[k] = c * h[k] + s * h[k + 1];
            h[k + 1] = 0.0;
            g[k + 1] = -s * g[k];
            g[k] *= c;
            cs.push(c);
            sn.push(s);
            h_cols.push(h);
            iterations += 1;
            let breakdown = !(h_next > 1e-14 * w_norm0);
            if g[k + 1].abs() <= tol * b_norm || breakdown || iterations >= max_iterations {
                break;
            }
            basis.push(w.iter().map(|v| v / h_next).collect());
        }
        // Back substitution for the Krylov coefficients.
        let k = h_cols.len();
        let mut y = vec![0.0; k];
        for i in (0..k).rev() {
            let mut s = g[i];
            for (jj, col) in h_cols.iter().enumerate().skip(i + 1) {
                s -= col[i] * y[jj];
            }
            let d = h_cols[i][i];
            y[i] = if d != 0.0 { s / d } else { 0.0 };
        }
        for (v, yj) in basis.iter().zip(&y) {
            for ((xi, vi), di) in x.iter_mut().zip(v).zip(diag_inv) {
                *xi += yj * vi * di;
            }
        }
        sys.apply(&x, &mut w);
        for ((ri, bi), wi) in r.iter_mut().zip(b).zip(&w) {
            *ri = bi - wi;
        }
        let new_beta = norm(&r);
        if !(new_beta < beta * (1.0 - 1e-9)) {
            stalls += 1;
            if stalls >= 3 {
                beta = new_beta;
                break;
            }
        } else {
            stalls = 0;
        }
        beta = new_beta;
    }
    Gmres {
        x,
        iterations,
        residual: if beta.is_finite() {
            beta / b_norm
        } else {
            f64::INFINITY
        },
    }
}

/// A plane rotation `(c, s)` with `[c s; −s c] [a; b] = [r; 0]`.
fn givens(a: f64, b: f64) -> (f64, f64) {
    if b == 0.0 {
        (1.0, 0.0)
    } else {
        let r = a.hypot(b);
        (a / r, b / r)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::formfactor::analytic::parallel_rectangles;

    const SIGMA: f64 = STEFAN_BOLTZMANN;

    fn t4(t: f64) -> f64 {
        t.powi(4)
    }

    fn temp(eps: f64, t: f64) -> FaceCondition {
        FaceCondition {
            emissivity: eps,
            condition: Condition::Temperature(t),
        }
    }
    fn flux(eps: f64, q: f64) -> FaceCondition {
        FaceCondition {
            emissivity: eps,
            condition: Condition::NetFlux(q),
        }
    }
    fn adiabatic(eps: f64) -> FaceCondition {
        FaceCondition {
            emissivity: eps,
            condition: Condition::Adiabatic,
        }
    }

    fn rel(a: f64, b: f64) -> f64 {
        (a - b).abs() / b.abs()
    }

    /// Dense rows to CSR (zeros dropped).
    fn from_dense(areas: Vec<f64>, f: &[Vec<f64>]) -> ViewFactors {
        let mut indptr = vec![0];
        let (mut idx, mut val) = (Vec::new(), Vec::new());
        for row in f {
            for (j, &v) in row.iter().enumerate() {
                if v > 0.0 {
                    idx.push(j as u32);
                    val.push(v);
                }
            }
            indptr.push(idx.len());
        }
        let errs = vec![0.0; idx.len()];
        ViewFactors::from_csr(areas, indptr, idx, val, errs).unwrap()
    }

    /// The unit cube's six faces; face 2k and 2k+1 are opposite.
    fn cube() -> ViewFactors {
        let f_opp = parallel_rectangles(1.0, 1.0, 1.0);
        assert!((f_opp - 0.1998248957).abs() < 1e-9);
        let f_adj = (1.0 - f_opp) / 4.0;
        let rows: Vec<Vec<f64>> = (0..6)
            .map(|i| {
                (0..6)
                    .map(|j| {
                        if i == j {
                            0.0
                        } else if i / 2 == j / 2 {
                            f_opp
                        } else {
                            f_adj
                        }
                    })
                    .collect()
            })
            .collect();
        from_dense(vec![1.0; 6], &rows)
    }

    fn balance_error(s: &HeatSolution) -> f64 {
        let total: f64 = s.net_power.iter().sum();
        let big = s.net_power.iter().fold(0.0f64, |m, q| m.max(q.abs()));
        (total - s.power_to_ambient).abs() / big
    }

    #[test]
    fn hot_face_in_a_black_cube_loses_eps_sigma_delta_t4() {
        let vf = cube();
        let mut faces = vec![temp(1.0, 300.0); 6];
        faces[0] = temp(0.8, 1000.0);
        let s = solve(&vf, &faces, None, 1e-12).unwrap();
        let expect = 0.8 * SIGMA * (t4(1000.0) - t4(300.0));
        let e = rel(s.net_flux[0], expect);
        eprintln!(
            "cube (a): hot face flux rel error {e:.2e}, {} iterations",
            s.iterations
        );
        assert!(e < 1e-9, "{} vs {expect}", s.net_flux[0]);
        // Everything the hot face loses, the black faces gain.
        assert!(balance_error(&s) < 1e-10);
        assert!(s.power_to_ambient.abs() < 1e-12 * s.net_power[0]);
        assert!(s.residual <= 1e-12);
    }

    #[test]
    fn closed_cube_with_mixed_conditions_balances_energy() {
        let vf = cube();
        let faces = [
            temp(0.8, 1000.0),
            temp(0.5, 300.0),
            temp(0.9, 500.0),
            flux(0.7, 2000.0),
            adiabatic(0.3),
            flux(1.0, -500.0),
        ];
        let s = solve(&vf, &faces, Some(250.0), 1e-12).unwrap();
        let e = balance_error(&s);
        eprintln!(
            "cube (b): energy balance error {e:.2e} of max |Q|, {} iterations",
            s.iterations
        );
        assert!(e < 1e-10, "{e}");
        // The prescribed fluxes come back, and J = q + G holds on flux rows.
        assert_eq!(s.net_flux[3], 2000.0);
        assert_eq!(s.net_flux[4], 0.0);
        for i in 3..6 {
            let q = s.radiosity[i] - s.irradiance[i];
            assert!(
                (q - s.net_flux[i]).abs() < 1e-8 * s.radiosity[0],
                "{i}: {q}"
            );
        }
        // T of flux rows from σT⁴ = J + q (1 − ε)/ε, and J = εσT⁴ + (1 − ε)G everywhere.
        for (i, f) in faces.iter().enumerate() {
            let eps = f.emissivity;
            let j = eps * SIGMA * t4(s.temperature[i]) + (1.0 - eps) * s.irradiance[i];
            assert!(rel(j, s.radiosity[i]) < 1e-10, "{i}");
        }
        // Closed: the ambient plays no part.
        let s2 = solve(&vf, &faces, None, 1e-12).unwrap();
        for i in 0..6 {
            assert!(rel(s2.temperature[i], s.temperature[i]) < 1e-12);
        }
    }

    #[test]
    fn adiabatic_faces_sit_between_the_prescribed_temperatures() {
        let vf = cube();
        let faces = [
            temp(0.8, 1000.0),
            temp(0.5, 300.0),
            temp(0.9, 450.0),
            adiabatic(0.3),
            adiabatic(0.9),
            adiabatic(1.0),
        ];
        let s = solve(&vf, &faces, None, 1e-12).unwrap();
        for i in 3..6 {
            let t = s.temperature[i];
            eprintln!("cube (c): adiabatic face {i} at {t:.3} K");
            assert!(t > 300.0 && t < 1000.0, "face {i}: {t} K");
            assert!(s.net_flux[i] == 0.0);
        }
        assert!(balance_error(&s) < 1e-10);
    }

    #[test]
    fn closed_enclosure_without_a_temperature_is_refused() {
        let vf = cube();
        let faces = vec![adiabatic(0.5); 6];
        let e = solve(&vf, &faces, None, 1e-10).unwrap_err();
        assert!(e.message.contains("undetermined"), "{e}");
        assert_eq!(e.kind, ErrorKind::InvalidConfig);
        // Balanced fluxes are still undetermined; an ambient cannot be seen from a
        // closed cube, so it does not help.
        let mut faces = vec![adiabatic(0.5); 6];
        faces[0] = flux(0.5, 100.0);
        faces[1] = flux(0.5, -100.0);
        let e = solve(&vf, &faces, Some(300.0), 1e-10).unwrap_err();
        assert!(e.message.contains("undetermined"), "{e}");
        assert!(e.message.contains("6 face(s)"), "{e}");
        // One temperature fixes it.
        faces[2] = temp(0.5, 400.0);
        assert!(solve(&vf, &faces, None, 1e-10).is_ok());
    }

    #[test]
    fn a_closed_part_cut_off_from_every_temperature_is_refused() {
        // Faces 0-1 see only each other (at temperatures); faces 2-3 likewise, but both
        // adiabatic: the second pair's level is undetermined.
        let vf = from_dense(
            vec![1.0; 4],
            &[
                vec![0.0, 1.0, 0.0, 0.0],
                vec![1.0, 0.0, 0.0, 0.0],
                vec![0.0, 0.0, 0.0, 1.0],
                vec![0.0, 0.0, 1.0, 0.0],
            ],
        );
        let faces = [
            temp(0.5, 400.0),
            temp(0.5, 300.0),
            adiabatic(0.5),
            adiabatic(0.5),
        ];
        let e = solve(&vf, &faces, None, 1e-10).unwrap_err();
        assert!(e.message.contains("2 face(s) (2, 3)"), "{e}");
    }

    #[test]
    fn parallel_plates_two_surface_formula() {
        let vf = from_dense(vec![1.0, 1.0], &[vec![0.0, 1.0], vec![1.0, 0.0]]);
        let faces = [temp(0.5, 500.0), temp(0.8, 300.0)];
        let s = solve(&vf, &faces, None, 1e-13).unwrap();
        let expect = SIGMA * (t4(500.0) - t4(300.0)) / (1.0 / 0.5 + 1.0 / 0.8 - 1.0);
        let e0 = rel(s.net_flux[0], expect);
        let e1 = rel(-s.net_flux[1], expect);
        eprintln!("parallel plates: rel errors {e0:.2e}, {e1:.2e}");
        assert!(e0 < 1e-10 && e1 < 1e-10);
        // Prescribing the flux on plate 1 gives back its temperature.
        let faces = [flux(0.5, expect), temp(0.8, 300.0)];
        let s = solve(&vf, &faces, None, 1e-13).unwrap();
        let et = rel(s.temperature[0], 500.0);
        eprintln!("parallel plates, flux given: T rel error {et:.2e}");
        assert!(et < 1e-10, "{}", s.temperature[0]);
    }

    #[test]
    fn a_face_that_sees_only_the_ambient() {
        let vf = ViewFactors::from_csr(vec![2.0], vec![0, 0], vec![], vec![], vec![]).unwrap();
        let (t, eps, ta) = (800.0, 0.6, 290.0);
        let s = solve(&vf, &[temp(eps, t)], Some(ta), 1e-12).unwrap();
        let expect = eps * SIGMA * (t4(t) - t4(ta));
        let e = rel(s.net_flux[0], expect);
        eprintln!("open face, temperature: q rel error {e:.2e}");
        assert!(e < 1e-12);
        assert!(rel(s.power_to_ambient, 2.0 * expect) < 1e-12);
        assert!(rel(s.irradiance[0], SIGMA * t4(ta)) < 1e-14);
        // With a prescribed flux: T⁴ = T_a⁴ + q/(εσ).
        let q = 1500.0;
        let s = solve(&vf, &[flux(eps, q)], Some(ta), 1e-12).unwrap();
        let expect = (t4(ta) + q / (eps * SIGMA)).powf(0.25);
        let e = rel(s.temperature[0], expect);
        eprintln!("open face, flux: T rel error {e:.2e}");
        assert!(e < 1e-12, "{} vs {expect}", s.temperature[0]);
        assert!(rel(s.power_to_ambient, 2.0 * q) < 1e-12);
        // No ambient: 0 K surroundings; an adiabatic face then sits at 0 K.
        let s = solve(&vf, &[adiabatic(0.5)], None, 1e-12).unwrap();
        assert_eq!(s.temperature[0], 0.0);
        // Absorbing more than arrives cannot be met.
        let e = solve(&vf, &[flux(0.5, -1000.0)], Some(ta), 1e-12).unwrap_err();
        assert!(e.message.contains("cannot be met"), "{e}");
    }

    #[test]
    fn re_radiating_face_in_a_triangular_duct() {
        // Three faces of a long equilateral duct, equal areas A, F_ij = 1/2 (j ≠ i).
        // Face 3 adiabatic: q3 = 0 ⇒ J3 = G3 = (J1 + J2)/2.
        // Then G1 = (J2 + J3)/2 = (J1 + 3 J2)/4, so q1 = J1 − G1 = 3 (J1 − J2)/4: the
        // space between J1 and J2 has conductance 3/4 per unit area (direct 1/2 plus 1/4
        // through the re-radiator). With J1 = σT1⁴ − q1 (1 − ε1)/ε1 and, as q2 = −q1,
        // J2 = σT2⁴ + q1 (1 − ε2)/ε2:
        //   q1 (4/3 + (1 − ε1)/ε1 + (1 − ε2)/ε2) = σ (T1⁴ − T2⁴)
        //   q1 = σ (T1⁴ − T2⁴) / (1/ε1 + 1/ε2 − 2/3),
        // and σT3⁴ = J3 = (J1 + J2)/2.
        let h = 0.5;
        let vf = from_dense(
            vec![1.0; 3],
            &[vec![0.0, h, h], vec![h, 0.0, h], vec![h, h, 0.0]],
        );
        let (e1, e2, t1, t2) = (0.6, 0.3, 900.0, 400.0);
        let faces = [temp(e1, t1), temp(e2, t2), adiabatic(0.45)];
        let s = solve(&vf, &faces, None, 1e-13).unwrap();
        let q1 = SIGMA * (t4(t1) - t4(t2)) / (1.0 / e1 + 1.0 / e2 - 2.0 / 3.0);
        let j1 = SIGMA * t4(t1) - q1 * (1.0 - e1) / e1;
        let j2 = SIGMA * t4(t2) + q1 * (1.0 - e2) / e2;
        let t3 = ((j1 + j2) / 2.0 / SIGMA).powf(0.25);
        let eq = rel(s.net_flux[0], q1);
        let eq2 = rel(-s.net_flux[1], q1);
        let et = rel(s.temperature[2], t3);
        eprintln!("triangle: q1 {eq:.2e}, q2 {eq2:.2e}, T3 {et:.2e}");
        assert!(eq < 1e-10 && eq2 < 1e-10 && et < 1e-10);
    }

    #[test]
    fn bad_input_is_an_error() {
        let vf = cube();
        let good = vec![temp(0.5, 300.0); 6];
        assert!(solve(&vf, &good, None, 1e-10).is_ok());
        for eps in [0.0, 1.5, f64::NAN, -0.1, f64::INFINITY] {
            let mut f = good.clone();
            f[2].emissivity = eps;
            let e = solve(&vf, &f, None, 1e-10).unwrap_err();
            assert!(e.message.contains("face 2: emissivity"), "{e}");
        }
        for t in [-1.0, f64::NAN, f64::INFINITY] {
            let mut f = good.clone();
            f[4] = temp(0.5, t);
            let e = solve(&vf, &f, None, 1e-10).unwrap_err();
            assert!(e.message.contains("face 4: temperature"), "{e}");
        }
        let mut f = good.clone();
        f[1] = flux(0.5, f64::NAN);
        assert!(solve(&vf, &f, None, 1e-10).is_err());
        let e = solve(&vf, &good[..5], None, 1e-10).unwrap_err();
        assert!(e.message.contains("5 face conditions for 6 faces"), "{e}");
        for tol in [0.0, -1.0, f64::NAN, 1.0] {
            assert!(solve(&vf, &good, None, tol).is_err());
        }
        for ta in [-1.0, f64::NAN, f64::INFINITY, 1e200] {
            assert!(solve(&vf, &good, Some(ta), 1e-10).is_err());
        }
        let mut f = good.clone();
        f[0] = temp(0.5, 1e100);
        assert!(solve(&vf, &f, None, 1e-10).is_err());
        // A row summing above 1 creates energy.
        let vf = from_dense(vec![1.0, 1.0], &[vec![0.0, 1.0], vec![0.7, 0.7]]);
        let e = solve(&vf, &good[..2], None, 1e-10).unwrap_err();
        assert!(e.message.contains("above 1"), "{e}");
        // Empty is fine.
        let vf = ViewFactors::from_csr(vec![], vec![0], vec![], vec![], vec![]).unwrap();
        let s = solve(&vf, &[], None, 1e-10).unwrap();
        assert!(s.radiosity.is_empty() && s.power_to_ambient == 0.0);
    }

    /// A deterministic sparse enclosure: symmetric exchange areas `W_ij = A_i F_ij`
    /// (a ring plus random pairs), `A_i = Σ_j W_ij / (1 − leak_i)`, so rows sum to
    /// `1 − leak_i` and reciprocity holds exactly.
    fn random_enclosure(n: usize, seed: u64, leaky: bool) -> ViewFactors {
        let mut rng = crate::math::SplitMix64(seed);
        let mut w = vec![std::collections::BTreeMap::<usize, f64>::new(); n];
        let add =
            |w: &mut Vec<std::collections::BTreeMap<usize, f64>>, i: usize, j: usize, v: f64| {
                *w[i].entry(j).or_insert(0.0) += v;
                *w[j].entry(i).or_insert(0.0) += v;
            };
        for i in 0..n {
            let v = 0.1 + rng.next_f64();
            add(&mut w, i, (i + 1) % n, v);
            for _ in 0..4 {
                let j = rng.below(n);
                if j != i {
                    let v = rng.next_f64() * rng.next_f64();
                    add(&mut w, i, j, v);
                }
            }
        }
        let mut areas = Vec::new();
        let (mut indptr, mut idx, mut val) = (vec![0], Vec::new(), Vec::new());
        for (i, row) in w.iter().enumerate() {
            let leak = if leaky && i % 17 == 0 { 0.3 } else { 0.0 };
            let a = row.values().sum::<f64>() / (1.0 - leak);
            areas.push(a);
            for (&j, &v) in row {
                idx.push(j as u32);
                val.push(v / a);
            }
            indptr.push(idx.len());
        }
        let errs = vec![0.0; idx.len()];
        ViewFactors::from_csr(areas, indptr, idx, val, errs).unwrap()
    }

    fn mostly_adiabatic(n: usize, seed: u64) -> Vec<FaceCondition> {
        let mut rng = crate::math::SplitMix64(seed);
        (0..n)
            .map(|i| {
                let eps = 0.05 + 0.95 * rng.next_f64();
                match i % 10 {
                    0 => temp(eps, 300.0 + 900.0 * rng.next_f64()),
                    5 => flux(eps, 1000.0 * rng.next_f64()),
                    _ => adiabatic(eps),
                }
            })
            .collect()
    }

    #[test]
    fn large_sparse_mostly_adiabatic_enclosure_converges_and_balances() {
        let n = 200;
        for (leaky, ambient) in [(false, None), (true, Some(300.0))] {
            let vf = random_enclosure(n, 0xC0FFEE, leaky);
            for i in 0..n {
                let expect = if leaky && i % 17 == 0 { 0.7 } else { 1.0 };
                assert!((vf.row_sum(i) - expect).abs() < 1e-12);
            }
            let faces = mostly_adiabatic(n, 7);
            let s = solve(&vf, &faces, ambient, 1e-12).unwrap();
            let e = balance_error(&s);
            eprintln!(
                "random 200 (leaky {leaky}): balance {e:.2e}, residual {:.2e}, {} iterations, \
                 to ambient {:.3e} W",
                s.residual, s.iterations, s.power_to_ambient
            );
            assert!(e < 1e-9, "{e}");
            assert!(s.residual <= 1e-12);
            assert!(s.temperature.iter().all(|t| t.is_finite() && *t >= 0.0));
            let big = s.net_power.iter().fold(0.0f64, |m, q| m.max(q.abs()));
            if leaky {
                assert!(s.power_to_ambient > 0.1 * big);
            } else {
                // Row sums are 1 up to rounding.
                assert!(s.power_to_ambient.abs() < 1e-12 * big);
            }
            // The solution satisfies every row: J = εσT⁴ + (1 − ε)G.
            for (i, f) in faces.iter().enumerate() {
                let eps = f.emissivity;
                let j = eps * SIGMA * t4(s.temperature[i]) + (1.0 - eps) * s.irradiance[i];
                assert!(rel(j, s.radiosity[i]) < 1e-9, "{i}");
            }
        }
    }

    #[test]
    fn nearly_singular_one_temperature_among_a_thousand_adiabatic_faces() {
        // A closed enclosure of 1000 faces of which one has a temperature: I − F is then
        // one face away from singular. Every adiabatic face must come out at exactly
        // that temperature (nothing else exchanges energy).
        let n = 1000;
        let vf = random_enclosure(n, 42, false);
        let mut faces: Vec<FaceCondition> = (0..n)
            .map(|i| adiabatic(0.1 + (i % 9) as f64 * 0.1))
            .collect();
        faces[17] = temp(0.3, 650.0);
        let s = solve(&vf, &faces, None, 1e-12).unwrap();
        let worst = s
            .temperature
            .iter()
            .map(|t| rel(*t, 650.0))
            .fold(0.0, f64::max);
        eprintln!(
            "1 of 1000 at 650 K: worst T rel error {worst:.2e}, {} iterations",
            s.iterations
        );
        assert!(worst < 1e-9, "{worst}");
        assert!(s.net_power[17].abs() < 1e-6 * SIGMA * t4(650.0));
    }

    #[test]
    fn results_do_not_depend_on_the_thread_count() {
        let n = 2000;
        let vf = random_enclosure(n, 3, true);
        let faces = mostly_adiabatic(n, 11);
        let run = |threads| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap()
                .install(|| solve(&vf, &faces, Some(280.0), 1e-11).unwrap())
        };
        let a = run(1);
        let b = run(3);
        assert_eq!(a, b);
    }

    #[test]
    fn random_conditions_never_panic() {
        let vf = cube();
        let mut rng = crate::math::SplitMix64(99);
        let values = [
            0.0,
            -1.0,
            1.0,
            0.5,
            1e-300,
            1e300,
            f64::NAN,
            f64::INFINITY,
            300.0,
            -300.0,
        ];
        for _ in 0..2000 {
            let faces: Vec<FaceCondition> = (0..6)
                .map(|_| {
                    let eps = values[rng.below(values.len())];
                    let v = values[rng.below(values.len())];
                    let condition = match rng.below(3) {
                        0 => Condition::Temperature(v),
                        1 => Condition::NetFlux(v),
                        _ => Condition::Adiabatic,
                    };
                    FaceCondition {
                        emissivity: eps,
                        condition,
                    }
                })
                .collect();
            let amb = [None, Some(0.0), Some(300.0), Some(f64::NAN)][rng.below(4)];
            if let Ok(s) = solve(&vf, &faces, amb, 1e-10) {
                assert!(s.temperature.iter().all(|t| t.is_finite() && *t >= 0.0));
                assert!(s.radiosity.iter().all(|j| j.is_finite()));
            }
        }
    }
}
