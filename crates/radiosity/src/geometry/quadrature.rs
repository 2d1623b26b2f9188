//! Quadrature rules.

/// Gauss–Legendre nodes and weights of order m on [0, 1] (weights sum to 1), by Newton's
/// method on the Legendre polynomial P_m.
pub fn gauss_legendre(m: usize) -> Vec<(f64, f64)> {
    let mut out = Vec::with_capacity(m);
    for i in 0..m {
        let mut x = (std::f64::consts::PI * (i as f64 + 0.75) / (m as f64 + 0.5)).cos();
        let mut dp = 1.0;
        for _ in 0..100 {
            let (mut p0, mut p1) = (1.0, x);
            for k in 2..=m {
                let p2 = ((2 * k - 1) as f64 * x * p1 - (k - 1) as f64 * p0) / k as f64;
                p0 = p1;
                p1 = p2;
            }
            let pm = if m == 0 {
                1.0
            } else if m == 1 {
                x
            } else {
                p1
            };
            let pm1 = if m == 1 { 1.0 } else { p0 };
            dp = m as f64 * (x * pm - pm1) / (x * x - 1.0);
            let dx = pm / dp;
            x -= dx;
            if dx.abs() < 1e-15 {
                break;
            }
        }
        let w = 2.0 / ((1.0 - x * x) * dp * dp);
        out.push((0.5 * (1.0 - x), 0.5 * w));
    }
    out.sort_by(|a, b| a.0.total_cmp(&b.0));
    out
}

#[cfg(test)]
mod tests {
    use super::gauss_legendre;

    #[test]
    fn gauss_legendre_integrates_polynomials_exactly() {
        for m in 1..=12 {
            let g = gauss_legendre(m);
            let wsum: f64 = g.iter().map(|p| p.1).sum();
            assert!((wsum - 1.0).abs() < 1e-13, "m = {m}");
            // Exact up to degree 2m − 1 on [0, 1]: ∫ x^d = 1/(d+1).
            let d = 2 * m - 1;
            let q: f64 = g.iter().map(|&(x, w)| w * x.powi(d as i32)).sum();
            assert!((q - 1.0 / (d as f64 + 1.0)).abs() < 1e-12, "m = {m}: {q}");
        }
    }
}
