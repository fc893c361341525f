//! Spectral condition-number estimate of the initial tangent K₀ = K_bulk + K_coh(⟦u⟧ = 0)
//! (the stiffest state: every cohesive point on its penalty branch), for the summary
//! (`solver.condition_estimate`).
//!
//! Math: K₀ is symmetric positive definite (supports remove the rigid-body modes), so
//! κ₂(K₀) = λ_max / λ_min. λ_max by power iteration x ← K₀x/‖K₀x‖ (Rayleigh quotient
//! xᵀK₀x, cheap products); λ_min by subspace iteration on K₀⁻¹ with a block of `BLOCK`
//! vectors on one factorization (a block solve costs about one single solve: the factor is read once).
//! Both estimates approach their eigenvalue from inside the spectrum (λ_max from below,
//! λ_min from above), so the ratio is a lower bound of κ₂ that is typically within a small
//! factor; deterministic start vectors. The ratio of the extreme diagonal entries
//! max K_ii / min K_ii is reported alongside (a cheaper, cruder indicator of the penalty's
//! scale).

use crate::error::Result;
use crate::model::assembly::Pattern;
use crate::model::Model;
use crate::solver::linear::{SparseSolver, Structure};

/// What [`estimate`] measures.
#[derive(Clone, Copy, Debug, serde::Serialize)]
pub struct ConditionEstimate {
    /// λ_max / λ_min of K₀ from power / inverse subspace iteration (a lower bound of κ₂).
    pub condition_estimate: f64,
    pub lambda_max: f64,
    pub lambda_min: f64,
    /// max K_ii / min K_ii over the free dofs.
    pub diagonal_ratio: f64,
    /// Power iterations for λ_max.
    pub iterations: usize,
    /// Block solves (subspace iteration, `BLOCK` vectors) for λ_min.
    pub inverse_block_solves: usize,
}

fn norm(x: &[f64]) -> f64 {
    x.iter().map(|v| v * v).sum::<f64>().sqrt()
}

/// The values of K₀ = K_bulk + K_coh(⟦u⟧ = 0) on the model's pattern; `each` also receives
/// every interface cell's 8×8 tangent.
pub fn initial_tangent(model: &Model, mut each: impl FnMut(usize, &[[f64; 8]; 8])) -> Vec<f64> {
    let mut values = model.k_bulk.clone();
    let u_full = vec![0.0; model.dofs.n_total()];
    let history = vec![Default::default(); model.interfaces.len()];
    let mut f = vec![0.0; model.dofs.n_free];
    let mut scatter = |i: usize, k: &[[f64; 8]; 8]| {
        each(i, k);
        let flat: [f64; 64] = std::array::from_fn(|j| k[j / 8][j % 8]);
        model
            .pattern
            .scatter(&mut values, model.interfaces[i].cell, &flat);
    };
    model.cohesive(&u_full, &history, &mut f, Some(&mut scatter));
    values
}

/// Estimate κ₂(K₀); costs one factorization and 2 × `iterations` products / solves.
pub fn estimate(model: &Model, threads: usize, iterations: usize) -> Result<ConditionEstimate> {
    let values = initial_tangent(model, |_, _| {});
    let mut solver = SparseSolver::new(model.pattern.symbolic.as_ref(), threads)?;
    solver.factor(model.pattern.matrix(&values), Structure::Symmetric)?;
    estimate_factored(&model.pattern, &values, &solver, iterations)
}

/// [`estimate`] with K₀ (`values` on `pattern`) already factored by `solver`.
pub fn estimate_factored(
    pattern: &Pattern,
    values: &[f64],
    solver: &SparseSolver,
    iterations: usize,
) -> Result<ConditionEstimate> {
    let n = pattern.symbolic.nrows();
    // Diagonal entries (both triangles are stored: the diagonal is where row == column).
    let (cp, ri) = (pattern.symbolic.col_ptr(), pattern.symbolic.row_idx());
    let mut diag = vec![0.0; n];
    for j in 0..n {
        for k in cp[j]..cp[j + 1] {
            if ri[k] == j {
                diag[j] = values[k];
            }
        }
    }
    let (dmin, dmax) = diag.iter().fold((f64::INFINITY, 0.0f64), |(a, b), &d| {
        (a.min(d.abs()), b.max(d.abs()))
    });

    // Deterministic, non-special start vector.
    let start: Vec<f64> = (0..n)
        .map(|i| 1.0 + ((i * 7919) % 101) as f64 / 101.0)
        .collect();
    let s = norm(&start);
    let mut x: Vec<f64> = start.iter().map(|v| v / s).collect();
    let mut y = vec![0.0; n];
    let mut lambda_max = 0.0;
    for _ in 0..iterations {
        crate::model::assembly::mat_vec(pattern, values, &x, &mut y);
        lambda_max = x.iter().zip(&y).map(|(a, b)| a * b).sum::<f64>();
        let ny = norm(&y);
        if ny == 0.0 || !ny.is_finite() {
            break;
        }
        x.iter_mut().zip(&y).for_each(|(a, b)| *a = b / ny);
    }

    // λ_min by subspace iteration on K₀⁻¹ with a block of BLOCK vectors (one block solve per
    // iteration, about the cost of one single solve): Y = K₀⁻¹X, Ritz values of K₀⁻¹ from
    // XᵀY (X orthonormal), X ← orth(Y). Its largest Ritz value μ ≤ 1/λ_min, so 1/μ approaches
    // λ_min from above, the error shrinking like (λ_min/λ_{BLOCK+1})^k instead of
    // (λ_min/λ_2)^k for a single vector.
    let mut x: Vec<f64> = (0..BLOCK)
        .flat_map(|b| (0..n).map(move |i| 1.0 + ((i * 7919 + b * 104_729) % 101) as f64 / 101.0))
        .collect();
    orthonormalize(&mut x, n);
    let mut lambda_min = f64::INFINITY;
    for _ in 0..BLOCK_ITERATIONS {
        let mut y = x.clone();
        solver.solve_in_place(&mut y, BLOCK)?;
        let m = nalgebra::DMatrix::from_fn(BLOCK, BLOCK, |a, b| {
            let (xa, yb) = (&x[a * n..(a + 1) * n], &y[b * n..(b + 1) * n]);
            0.5 * (xa.iter().zip(yb).map(|(p, q)| p * q).sum::<f64>()
                + yb.iter().zip(xa).map(|(p, q)| p * q).sum::<f64>())
        });
        let mu = m.symmetric_eigenvalues().max();
        if mu > 0.0 && mu.is_finite() {
            lambda_min = 1.0 / mu;
        }
        if !orthonormalize(&mut y, n) {
            break;
        }
        x = y;
    }
    Ok(ConditionEstimate {
        condition_estimate: lambda_max / lambda_min,
        lambda_max,
        lambda_min,
        diagonal_ratio: dmax / dmin,
        iterations,
        inverse_block_solves: BLOCK_ITERATIONS,
    })
}

/// Vectors of the block for λ_min, and block solves.
const BLOCK: usize = 2;
const BLOCK_ITERATIONS: usize = 3;

/// Modified Gram–Schmidt on the columns (length n) of `x`; false if they are dependent.
fn orthonormalize(x: &mut [f64], n: usize) -> bool {
    let k = x.len() / n;
    for a in 0..k {
        for b in 0..a {
            let (head, tail) = x.split_at_mut(a * n);
            let (xb, xa) = (&head[b * n..(b + 1) * n], &mut tail[..n]);
            let r: f64 = xa.iter().zip(xb).map(|(p, q)| p * q).sum();
            xa.iter_mut().zip(xb).for_each(|(p, q)| *p -= r * q);
        }
        let xa = &mut x[a * n..(a + 1) * n];
        let nrm = norm(xa);
        if nrm == 0.0 || !nrm.is_finite() {
            return false;
        }
        xa.iter_mut().for_each(|p| *p /= nrm);
    }
    true
}
