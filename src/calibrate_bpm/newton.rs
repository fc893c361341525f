//! Newton's method on a small square system y(x) = y* in logarithms (x = ln of parameters,
//! y = ln of macro-properties), inside a box lo ≤ x ≤ hi:
//!
//! * the Jacobian J_ij = ∂y_i/∂x_j by forward differences at the start, (y(x + h e_j) − y(x))/h
//!   (−h at the upper bound), then Broyden's update after each step s = x' − x:
//!   J ← J + (Δy − J s) sᵀ / (sᵀ s), Δy = y(x') − y(x) (one evaluation per iteration);
//! * the step s = −J⁻¹ (y − y*), scaled so that max_j |s_j| ≤ [`MAX_STEP`] (a factor e per
//!   iteration at most), then clipped to the box;
//! * converged when max_i |y_i − y*_i| ≤ tol (a relative error tol of every property);
//! * unreachable when x_j sits on a bound and the step pushes it further out: the lab has been
//!   run at the bound and the linearization says y* lies beyond it.

use crate::error::{Error, Result};
use nalgebra::{DMatrix, DVector};

/// The largest change of one log-parameter per iteration.
pub const MAX_STEP: f64 = 1.0;

/// What to solve.
#[derive(Clone, Debug)]
pub struct Problem {
    pub x0: Vec<f64>,
    pub lower: Vec<f64>,
    pub upper: Vec<f64>,
    pub goal: Vec<f64>,
    /// Convergence: max_i |y_i − y*_i| ≤ tolerance.
    pub tolerance: f64,
    /// The finite-difference step h in x.
    pub step: f64,
    pub max_iterations: usize,
}

/// How a solve ended.
#[derive(Clone, Debug, PartialEq)]
pub enum Outcome {
    /// At x the residual is within the tolerance, after `iterations` Newton steps.
    Converged {
        x: Vec<f64>,
        y: Vec<f64>,
        iterations: usize,
    },
    /// Parameter `index` is at a bound with the goal beyond it; y is the value there.
    Unreachable {
        index: usize,
        x: Vec<f64>,
        y: Vec<f64>,
    },
}

fn converged(y: &[f64], goal: &[f64], tol: f64) -> bool {
    y.iter().zip(goal).all(|(a, b)| (a - b).abs() <= tol)
}

/// J by forward differences at x (y = f(x)).
pub fn jacobian(
    f: &mut dyn FnMut(&[f64]) -> Result<Vec<f64>>,
    x: &[f64],
    y: &[f64],
    upper: &[f64],
    h: f64,
) -> Result<DMatrix<f64>> {
    let n = x.len();
    let mut j = DMatrix::zeros(y.len(), n);
    for k in 0..n {
        let dh = if x[k] + h > upper[k] { -h } else { h };
        let mut xk = x.to_vec();
        xk[k] += dh;
        let yk = f(&xk)?;
        for i in 0..y.len() {
            j[(i, k)] = (yk[i] - y[i]) / dh;
        }
    }
    Ok(j)
}

/// Solve `f(x) = goal` (see the module documentation).
pub fn solve(p: &Problem, f: &mut dyn FnMut(&[f64]) -> Result<Vec<f64>>) -> Result<Outcome> {
    let n = p.x0.len();
    let clip = |x: &mut [f64]| {
        for ((v, lo), hi) in x.iter_mut().zip(&p.lower).zip(&p.upper) {
            *v = v.clamp(*lo, *hi);
        }
    };
    let mut x = p.x0.clone();
    clip(&mut x);
    let mut y = f(&x)?;
    if converged(&y, &p.goal, p.tolerance) {
        return Ok(Outcome::Converged {
            x,
            y,
            iterations: 0,
        });
    }
    let mut jac = jacobian(f, &x, &y, &p.upper, p.step)?;
    for iteration in 1..=p.max_iterations {
        let r = DVector::from_iterator(n, y.iter().zip(&p.goal).map(|(a, b)| a - b));
        let mut s = jac.clone().lu().solve(&(-r)).ok_or_else(|| {
            Error::Numerical(format!(
                "calibrate-bpm: the Jacobian is singular at x = {x:?} (J = {jac})"
            ))
        })?;
        let longest = s.amax();
        if longest > MAX_STEP {
            s *= MAX_STEP / longest;
        }
        for k in 0..n {
            let out = (x[k] >= p.upper[k] && s[k] > 0.0) || (x[k] <= p.lower[k] && s[k] < 0.0);
            if out {
                return Ok(Outcome::Unreachable { index: k, x, y });
            }
        }
        let mut x_new: Vec<f64> = (0..n).map(|k| x[k] + s[k]).collect();
        clip(&mut x_new);
        let y_new = f(&x_new)?;
        if converged(&y_new, &p.goal, p.tolerance) {
            return Ok(Outcome::Converged {
                x: x_new,
                y: y_new,
                iterations: iteration,
            });
        }
        let s = DVector::from_iterator(n, (0..n).map(|k| x_new[k] - x[k]));
        let dy = DVector::from_iterator(n, (0..n).map(|i| y_new[i] - y[i]));
        let ss = s.dot(&s);
        if ss > 0.0 {
            let u = dy - &jac * &s;
            jac += u * s.transpose() / ss;
        }
        x = x_new;
        y = y_new;
    }
    Err(Error::Numerical(format!(
        "calibrate-bpm: no convergence in {} iterations (last x = {x:?}, residual {:?})",
        p.max_iterations,
        y.iter()
            .zip(&p.goal)
            .map(|(a, b)| a - b)
            .collect::<Vec<_>>()
    )))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn problem(x0: Vec<f64>, goal: Vec<f64>, bound: f64) -> Problem {
        let n = x0.len();
        Problem {
            x0,
            lower: vec![-bound; n],
            upper: vec![bound; n],
            goal,
            tolerance: 1e-10,
            step: 1e-3,
            max_iterations: 30,
        }
    }

    /// y = (x₀ + 0.3 x₁ + 0.1 x₀², x₁ − 0.2 x₀) at the root x = (0.5, −0.25) is the goal.
    #[test]
    fn finds_the_root_of_a_mildly_nonlinear_system() {
        let f = |x: &[f64]| vec![x[0] + 0.3 * x[1] + 0.1 * x[0] * x[0], x[1] - 0.2 * x[0]];
        let root = [0.5, -0.25];
        let p = problem(vec![0.0, 0.0], f(&root), 5.0);
        let mut calls = 0;
        let out = solve(&p, &mut |x| {
            calls += 1;
            Ok(f(x))
        })
        .unwrap();
        let Outcome::Converged { x, iterations, .. } = out else {
            panic!("{out:?}")
        };
        assert!(
            (x[0] - root[0]).abs() < 1e-8 && (x[1] - root[1]).abs() < 1e-8,
            "{x:?}"
        );
        // One evaluation at the start, two for the Jacobian, one per iteration.
        assert_eq!(calls, 3 + iterations);
    }

    /// y = x inside [−1, 1] with the goal 2 beyond the bound: unreachable at the bound.
    #[test]
    fn a_goal_beyond_the_bound_is_unreachable_at_the_bound() {
        let p = problem(vec![0.0], vec![2.0], 1.0);
        let out = solve(&p, &mut |x| Ok(x.to_vec())).unwrap();
        assert_eq!(
            out,
            Outcome::Unreachable {
                index: 0,
                x: vec![1.0],
                y: vec![1.0]
            }
        );
    }
}
