//! GMRES with right preconditioning (Saad & Schultz 1986; Saad 2003, Algorithm 9.5), for an
//! unsymmetric system A x = b whose symmetric part is already factored: with M that factor,
//! the Krylov space is that of A M⁻¹, and x = M⁻¹ y. Where A − M has rank m (the sliding
//! contacts' coupling of a lattice tangent), A M⁻¹ = I + (A − M) M⁻¹ and GMRES converges in at
//! most m + 1 iterations in exact arithmetic — a few solves with M instead of an LU of A.
//!
//! Arnoldi by modified Gram–Schmidt, the small least-squares problem by Givens rotations;
//! restarted every `restart` iterations (the basis is `restart` vectors of length n).

use super::csr::dot;
use crate::error::{Error, Result};
use faer::sparse::SparseColMatRef;

/// y = A x for a CSC matrix (every stored entry, both triangles).
pub fn multiply(a: SparseColMatRef<'_, usize, f64>, x: &[f64], y: &mut [f64]) {
    y.iter_mut().for_each(|v| *v = 0.0);
    let (pointers, rows, values) = (a.symbolic().col_ptr(), a.symbolic().row_idx(), a.val());
    for (j, &xj) in x.iter().enumerate() {
        for k in pointers[j]..pointers[j + 1] {
            y[rows[k]] += values[k] * xj;
        }
    }
}

/// A restart cycle must reduce the residual below this fraction of its start.
const STAGNATION: f64 = 0.5;

/// What a converged solve took.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Solved {
    pub iterations: usize,
    /// ‖b − A x‖ / ‖b‖ at the end.
    pub relative_residual: f64,
}

/// When a solve stops.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Settings {
    /// Converged at ‖b − A x‖ ≤ tolerance ‖b‖.
    pub tolerance: f64,
    /// A solve that stagnates (a restart cycle that does not halve the residual) is returned
    /// as it is when its residual is at most accept ‖b‖ (the accuracy rounding leaves in an
    /// ill-conditioned system).
    pub accept: f64,
    /// The basis' length between restarts, and the most iterations in all.
    pub restart: usize,
    pub max_iterations: usize,
}

/// Solve A x = b for x (from x = 0) as `settings` say; `a(x, y)` sets y = A x, `precondition`
/// applies M⁻¹ in place. A solve that neither converges nor stagnates at an accepted residual
/// within `max_iterations` is a numerical error.
pub fn solve(
    a: impl Fn(&[f64], &mut [f64]),
    precondition: impl Fn(&mut [f64]) -> Result<()>,
    b: &[f64],
    x: &mut [f64],
    settings: Settings,
) -> Result<Solved> {
    let Settings {
        tolerance,
        accept,
        restart,
        max_iterations,
    } = settings;
    let n = b.len();
    x.iter_mut().for_each(|v| *v = 0.0);
    let norm_b = norm(b);
    if norm_b == 0.0 {
        return Ok(Solved {
            iterations: 0,
            relative_residual: 0.0,
        });
    }
    let m = restart.max(1);
    let mut basis: Vec<Vec<f64>> = Vec::with_capacity(m + 1);
    // H (m+1) × m by columns, the Givens rotations (c, s) and g = ‖r₀‖ Qᵀ e₁.
    let mut h = vec![vec![0.0; m + 1]; m];
    let mut rotations = vec![(0.0, 0.0); m];
    let mut g = vec![0.0; m + 1];
    let mut r = b.to_vec();
    let mut w = vec![0.0; n];
    let mut z = vec![0.0; n];
    let mut iterations = 0;
    let mut previous_beta: Option<f64> = None;
    loop {
        // r = b − A x.
        a(x, &mut w);
        r.iter_mut()
            .zip(b)
            .zip(&w)
            .for_each(|((r, b), w)| *r = b - w);
        let beta = norm(&r);
        if beta <= tolerance * norm_b {
            return Ok(Solved {
                iterations,
                relative_residual: beta / norm_b,
            });
        }
        // A restart cycle that did not halve the residual has stagnated (rounding: the true
        // residual of an ill-conditioned system stops near ε κ; measured at 1e-10 on a
        // 1.4 M-unknown lattice tangent).
        let stagnated = previous_beta.is_some_and(|p| beta > STAGNATION * p);
        previous_beta = Some(beta);
        if stagnated && beta <= accept * norm_b {
            return Ok(Solved {
                iterations,
                relative_residual: beta / norm_b,
            });
        }
        if iterations >= max_iterations || stagnated {
            return Err(Error::Numerical(format!(
                "GMRES: relative residual {:.2e} after {iterations} iterations (tolerance {tolerance:.1e})",
                beta / norm_b
            )));
        }
        basis.clear();
        basis.push(r.iter().map(|v| v / beta).collect());
        g.iter_mut().for_each(|v| *v = 0.0);
        g[0] = beta;
        let mut k = 0;
        while k < m && iterations < max_iterations {
            // w = A M⁻¹ v_k, orthogonalized against v_0 … v_k.
            z.copy_from_slice(&basis[k]);
            precondition(&mut z)?;
            a(&z, &mut w);
            for (i, v) in basis.iter().enumerate() {
                let hik = dot(&w, v);
                h[k][i] = hik;
                w.iter_mut().zip(v).for_each(|(w, v)| *w -= hik * v);
            }
            let next = norm(&w);
            h[k][k + 1] = next;
            // The earlier rotations on the new column, then the one that zeroes h_{k+1,k}.
            for (i, &(c, s)) in rotations.iter().enumerate().take(k) {
                let (a0, a1) = (h[k][i], h[k][i + 1]);
                h[k][i] = c * a0 + s * a1;
                h[k][i + 1] = -s * a0 + c * a1;
            }
            let d = h[k][k].hypot(h[k][k + 1]);
            let (c, s) = if d == 0.0 {
                (1.0, 0.0)
            } else {
                (h[k][k] / d, h[k][k + 1] / d)
            };
            rotations[k] = (c, s);
            h[k][k] = d;
            h[k][k + 1] = 0.0;
            g[k + 1] = -s * g[k];
            g[k] *= c;
            k += 1;
            iterations += 1;
            if g[k].abs() <= tolerance * norm_b || next == 0.0 {
                break;
            }
            basis.push(w.iter().map(|v| v / next).collect());
        }
        let y = back_substitute(&h, &g, k);
        // x += M⁻¹ V y.
        z.iter_mut().for_each(|v| *v = 0.0);
        for (v, yi) in basis.iter().zip(&y) {
            z.iter_mut().zip(v).for_each(|(z, v)| *z += yi * v);
        }
        precondition(&mut z)?;
        x.iter_mut().zip(&z).for_each(|(x, z)| *x += z);
    }
}

/// y with R y = g over the first k columns of the rotated H (upper triangular, by columns).
fn back_substitute(h: &[Vec<f64>], g: &[f64], k: usize) -> Vec<f64> {
    let mut y = vec![0.0; k];
    for i in (0..k).rev() {
        let mut s = g[i];
        for (j, yj) in y.iter().enumerate().skip(i + 1) {
            s -= h[j][i] * yj;
        }
        y[i] = s / h[i][i];
    }
    y
}

fn norm(a: &[f64]) -> f64 {
    dot(a, a).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;
    use faer::sparse::{SparseColMat, Triplet};

    /// A tridiagonal SPD M plus a rank-2 unsymmetric part: GMRES preconditioned by M (solved
    /// densely here) reaches 1e-12 in at most 3 iterations, and x solves A x = b.
    #[test]
    fn a_rank_two_update_of_the_preconditioner_converges_in_three_iterations() {
        let n = 40;
        let mut m_entries = Vec::new();
        for i in 0..n {
            m_entries.push(Triplet::new(i, i, 4.0));
            if i + 1 < n {
                m_entries.push(Triplet::new(i, i + 1, -1.0));
                m_entries.push(Triplet::new(i + 1, i, -1.0));
            }
        }
        let mut a_entries = m_entries.clone();
        a_entries.push(Triplet::new(3, 17, 0.7));
        a_entries.push(Triplet::new(25, 8, -1.3));
        let a = SparseColMat::<usize, f64>::try_new_from_triplets(n, n, &a_entries).unwrap();
        let dense_m = {
            let mut d = faer::Mat::<f64>::zeros(n, n);
            for t in &m_entries {
                d[(t.row, t.col)] += t.val;
            }
            d
        };
        let lu = dense_m.partial_piv_lu();
        let precondition = |v: &mut [f64]| -> Result<()> {
            let rhs = faer::Mat::<f64>::from_fn(n, 1, |i, _| v[i]);
            let sol = faer::linalg::solvers::Solve::solve(&lu, &rhs);
            v.iter_mut().enumerate().for_each(|(i, x)| *x = sol[(i, 0)]);
            Ok(())
        };
        let b: Vec<f64> = (0..n).map(|i| (i as f64 * 0.37).sin()).collect();
        let mut x = vec![0.0; n];
        let solved = solve(
            |x, y| multiply(a.as_ref(), x, y),
            precondition,
            &b,
            &mut x,
            Settings {
                tolerance: 1e-12,
                accept: 1e-12,
                restart: 20,
                max_iterations: 20,
            },
        )
        .unwrap();
        assert!(solved.iterations <= 3, "{solved:?}");
        let mut ax = vec![0.0; n];
        multiply(a.as_ref(), &x, &mut ax);
        let error = ax
            .iter()
            .zip(&b)
            .map(|(p, q)| (p - q).abs())
            .fold(0.0, f64::max);
        assert!(error < 1e-11, "max |Ax − b| = {error:e}");
    }
}
