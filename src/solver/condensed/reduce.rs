//! Linear functionals of the whole field reduced to the interface (src/solver/condensed):
//!   ℓᵀu = ℓ̃ᵀu_I + ℓ_λ λ,   ℓ̃ = A₀ y_I,  y = K₀⁻¹ ℓ,   ℓ_λ = ℓᵀx − ℓ̃ᵀx_I,
//! cached by identity and by direction.

use super::Condensed;
use crate::error::Result;
use crate::solver::dot;
use crate::solver::newton::{Functional, State};

/// A functional ℓ reduced to the interface, cached by identity and by direction (ℓ by its
/// non-zeros).
pub(super) struct Reduced {
    pub(super) key: Functional,
    pub(super) non_zeros: Vec<(usize, f64)>,
    pub(super) tilde: Vec<f64>,
    pub(super) lambda: f64,
}

impl Condensed {
    /// ℓ reduced to (ℓ̃, ℓ_λ), cached by direction (ℓ = α ℓ_cached reuses the solve: ℓ has
    /// as many non-zeros as ℓ_cached and matches α ℓ_cached on them).
    pub(super) fn reduce(&mut self, func: &Functional) -> Result<(Vec<f64>, f64)> {
        if let Some(r) = self
            .reduced
            .iter()
            .find(|r| Functional::ptr_eq(&r.key, func))
        {
            return Ok((r.tilde.clone(), r.lambda));
        }
        let l: &[f64] = func;
        let (mut imax, mut nnz) = (0, 0);
        for (i, &v) in l.iter().enumerate() {
            if v != 0.0 {
                nnz += 1;
                if v.abs() > l[imax].abs() {
                    imax = i;
                }
            }
        }
        if nnz == 0 {
            return Ok((vec![0.0; self.dofs.len()], 0.0));
        }
        let tol = 1e-14 * l[imax].abs();
        for r in &self.reduced {
            if r.non_zeros.len() != nnz {
                continue;
            }
            let Ok(at) = r.non_zeros.binary_search_by_key(&imax, |&(i, _)| i) else {
                continue;
            };
            let alpha = l[imax] / r.non_zeros[at].1;
            if r.non_zeros
                .iter()
                .all(|&(i, v)| (l[i] - alpha * v).abs() <= tol)
            {
                return Ok((
                    r.tilde.iter().map(|v| alpha * v).collect(),
                    alpha * r.lambda,
                ));
            }
        }
        self.reduce_all(&[func])?;
        let r = self.reduced.last().expect("just reduced");
        Ok((r.tilde.clone(), r.lambda))
    }

    /// Reduce the functionals not yet cached, by one block solve:
    ///   ℓ̃ = A₀ y_I, y = K₀⁻¹ℓ;  ℓ_λ = ℓᵀx − ℓ̃ᵀx_I.
    pub(super) fn reduce_all(&mut self, funcs: &[&Functional]) -> Result<()> {
        let new: Vec<&Functional> = funcs
            .iter()
            .copied()
            .filter(|f| !self.reduced.iter().any(|r| Functional::ptr_eq(&r.key, f)))
            .collect();
        if new.is_empty() {
            return Ok(());
        }
        let n = self.x_q.len();
        let mut y: Vec<f64> = new.iter().flat_map(|f| f.iter().copied()).collect();
        self.solver.solve_in_place(&mut y, new.len())?;
        for (k, func) in new.into_iter().enumerate() {
            let mut tilde = vec![0.0; self.dofs.len()];
            self.low_rank
                .apply_a0(&self.interface_part(&y[k * n..(k + 1) * n]), &mut tilde);
            let lambda = dot(func, &self.x_q) - dot(&tilde, &self.x_i);
            self.reduced.push(Reduced {
                key: func.clone(),
                non_zeros: non_zeros(func),
                tilde,
                lambda,
            });
        }
        Ok(())
    }

    /// ℓᵀu of a state, whole or not.
    pub(super) fn value_of(&mut self, l: &Functional, s: &State) -> Result<f64> {
        if s.pending.is_none() {
            return Ok(dot(l, &s.u));
        }
        let (tilde, lambda) = self.reduce(l)?;
        Ok(dot(&tilde, &self.interface_part(&s.u)) + lambda * s.lambda)
    }
}

/// The non-zero entries (index, value) of a functional.
pub(super) fn non_zeros(l: &[f64]) -> Vec<(usize, f64)> {
    l.iter()
        .enumerate()
        .filter(|(_, &v)| v != 0.0)
        .map(|(i, &v)| (i, v))
        .collect()
}
