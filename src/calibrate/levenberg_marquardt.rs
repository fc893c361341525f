//! Levenberg–Marquardt least squares with a forward-difference Jacobian, for a handful of
//! parameters and an expensive residual (each evaluation is a full path-following run).
//!
//! Minimizes S(x) = ½ ‖r(x)‖². Each iteration: J_ij ≈ (r_i(x + h e_j) − r_i(x)) / h (n extra
//! evaluations), then the damped normal equations (JᵀJ + μ diag(JᵀJ)) δ = −Jᵀr. A step that
//! lowers S is accepted and μ shrinks (÷3); otherwise μ grows (×4) and the step is retried with
//! the same Jacobian (at most `max_retries` times). A step longer than `max_step` in any
//! component is scaled down to it (a trust region: where two parameters are nearly
//! indistinguishable, JᵀJ is nearly singular and the undamped step can be huge). Stops when
//! the accepted step is below `tol_x` in every component, when S falls below `tol_cost`, or
//! after `max_iterations` Jacobians.

use crate::error::{Error, Result};

#[derive(Clone, Copy, Debug)]
pub struct Settings {
    /// Finite-difference step in x (for log-parameters: ln 1.01 ≈ a 1 % change).
    pub h: f64,
    pub max_iterations: usize,
    pub tol_x: f64,
    pub tol_cost: f64,
    /// Damped steps tried per Jacobian before x is taken as a minimum within the noise.
    pub max_retries: usize,
    /// The largest step in any component of x (for log-parameters: 0.5 is a factor 1.65).
    pub max_step: f64,
}

#[derive(Clone, Debug)]
pub struct Fit {
    pub x: Vec<f64>,
    pub residual: Vec<f64>,
    /// S = ½ ‖r‖² at x.
    pub cost: f64,
    pub iterations: usize,
    pub evaluations: usize,
    pub converged: bool,
}

fn cost(r: &[f64]) -> f64 {
    0.5 * r.iter().map(|v| v * v).sum::<f64>()
}

/// Solve the small dense system A δ = b (Gaussian elimination, partial pivoting).
fn solve(mut a: Vec<Vec<f64>>, mut b: Vec<f64>) -> Option<Vec<f64>> {
    let n = b.len();
    for k in 0..n {
        let p = (k..n).max_by(|&i, &j| a[i][k].abs().total_cmp(&a[j][k].abs()))?;
        if a[p][k].abs() < 1e-300 {
            return None;
        }
        a.swap(k, p);
        b.swap(k, p);
        for i in k + 1..n {
            let f = a[i][k] / a[k][k];
            let (top, bottom) = a.split_at_mut(i);
            for (x, y) in bottom[0][k..].iter_mut().zip(&top[k][k..]) {
                *x -= f * y;
            }
            b[i] -= f * b[k];
        }
    }
    let mut x = vec![0.0; n];
    for k in (0..n).rev() {
        let s: f64 = (k + 1..n).map(|j| a[k][j] * x[j]).sum();
        x[k] = (b[k] - s) / a[k][k];
    }
    Some(x)
}

/// Minimize ½‖r(x)‖² from x0.
pub fn minimize(
    x0: &[f64],
    settings: Settings,
    mut residual: impl FnMut(&[f64]) -> Result<Vec<f64>>,
) -> Result<Fit> {
    let n = x0.len();
    let mut x = x0.to_vec();
    let mut r = residual(&x)?;
    let mut evaluations = 1;
    let mut s = cost(&r);
    let mut mu = 1e-3;
    let mut iterations = 0;
    let mut converged = s <= settings.tol_cost;
    while !converged && iterations < settings.max_iterations {
        iterations += 1;
        // Forward-difference Jacobian, column by column.
        let mut jac = vec![vec![0.0; n]; r.len()];
        for j in 0..n {
            let mut xp = x.clone();
            xp[j] += settings.h;
            let rp = residual(&xp)?;
            evaluations += 1;
            if rp.len() != r.len() {
                return Err(Error::Numerical(
                    "calibrate: residual length changed between runs".into(),
                ));
            }
            for i in 0..r.len() {
                jac[i][j] = (rp[i] - r[i]) / settings.h;
            }
        }
        let mut jtj = vec![vec![0.0; n]; n];
        let mut jtr = vec![0.0; n];
        for (row, ri) in jac.iter().zip(&r) {
            for a in 0..n {
                jtr[a] += row[a] * ri;
                for b in 0..n {
                    jtj[a][b] += row[a] * row[b];
                }
            }
        }
        // Damped steps until one lowers the cost (or none does: a minimum within the noise).
        // Each refusal damps more (μ × 4) and halves the trust region.
        let mut accepted = false;
        let mut radius = settings.max_step;
        for _ in 0..settings.max_retries {
            let mut a = jtj.clone();
            for (k, row) in a.iter_mut().enumerate() {
                row[k] += mu * jtj[k][k].max(1e-12);
            }
            let Some(mut delta) = solve(a, jtr.iter().map(|v| -v).collect()) else {
                mu *= 4.0;
                continue;
            };
            let longest = delta.iter().fold(0.0f64, |m, d| m.max(d.abs()));
            if longest > radius {
                delta.iter_mut().for_each(|d| *d *= radius / longest);
            }
            let small = delta.iter().all(|d| d.abs() < settings.tol_x);
            let xt: Vec<f64> = x.iter().zip(&delta).map(|(a, d)| a + d).collect();
            let rt = residual(&xt)?;
            evaluations += 1;
            let st = cost(&rt);
            if st < s {
                (x, r, s) = (xt, rt, st);
                mu = (mu / 3.0).max(1e-9);
                accepted = true;
                converged = small || s <= settings.tol_cost;
                break;
            }
            if small {
                break;
            }
            mu *= 4.0;
            radius = 0.5 * radius.min(longest);
        }
        if !accepted {
            // No descent left along any damped step: x is a minimum to within the noise.
            converged = true;
        }
    }
    Ok(Fit {
        x,
        residual: r,
        cost: s,
        iterations,
        evaluations,
        converged,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fits_an_exponential_decay() {
        // y = a exp(−b t) with a = 3, b = 0.7, sampled exactly: LM must find (ln a, ln b).
        let t: Vec<f64> = (0..12).map(|k| 0.25 * k as f64).collect();
        let y: Vec<f64> = t.iter().map(|t| 3.0 * (-0.7 * t).exp()).collect();
        let set = Settings {
            h: 1e-6,
            max_iterations: 50,
            tol_x: 1e-10,
            tol_cost: 1e-24,
            max_retries: 30,
            max_step: 10.0,
        };
        let fit = minimize(&[0.0, 0.0], set, |x| {
            let (a, b) = (x[0].exp(), x[1].exp());
            Ok(t.iter()
                .zip(&y)
                .map(|(t, y)| a * (-b * t).exp() - y)
                .collect())
        })
        .unwrap();
        assert!((fit.x[0].exp() - 3.0).abs() < 1e-6, "{:?}", fit);
        assert!((fit.x[1].exp() - 0.7).abs() < 1e-6, "{:?}", fit);
    }
}
