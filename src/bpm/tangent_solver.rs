//! The linear solves of the static step's Newton iterations (`static_step`): K x = r for the
//! lattice tangent K, by one of two backends.
//!
//! **Direct** (faer's sparse factorizations). K is factored by LLᵀ while no bond softens,
//! LDLᵀ once one does; where contacts slide, K is unsymmetric, and its symmetric part
//! (`Matrix::SymmetricTangent`, K without the sliding coupling) is factored instead and K
//! solved by GMRES preconditioned with it (`sparse::gmres`: K − K_sym has the rank of the
//! sliding contacts, so a few iterations; an LU of K took 7× an LDLᵀ on the scaled CN5-1).
//! LU remains the fallback.
//!
//! **Multigrid** (`sparse::amg`). The smoothed-aggregation hierarchy of K, with the
//! rigid motions of the disks and bodies as its near-null space
//! (`StaticLattice::rigid_motions`), built when Newton refactors, preconditions GMRES on
//! each iteration's own K (so Newton is not a modified Newton here: the hierarchy lags, the
//! operator does not). It holds a quarter of the matrix's bytes (245 MB for the 1.36 M
//! unknowns of the seed's beam, whose Cholesky factor would hold several GB). K is applied by
//! rows where it is symmetric (in parallel), by columns where contacts slide. A solve that
//! does not converge is a numerical failure (the increment is halved).

use super::static_lattice::{Evaluation, StaticLattice, TestParts};
use super::static_step::StaticStats;
use crate::error::{Error, Result};
use crate::sparse::amg::{Amg, Summary};
use crate::sparse::{gmres, Method, SparseSolver, Structure};

/// GMRES on the factored symmetric part: the unsymmetric K is factored by LU instead when
/// it does not converge in 60 iterations. A solve that stagnates by rounding is accepted up
/// to 1e-6, as a direct solve is: Newton's own test decides convergence. Measured on the
/// seed's beam: the LDLᵀ of K_sym solves K_sym x = b itself only to a relative residual of
/// 2.6e-7 (its softening bonds make it indefinite and ill-conditioned), where GMRES on K
/// stagnated too (2.6e-7 after 9–11 iterations); at an acceptance of 1e-11 every one of those
/// solves fell to an LU of 3–5 s (30 in the first four increments; 1 at 1e-6).
const DIRECT_GMRES: gmres::Settings = gmres::Settings {
    tolerance: 1e-11,
    accept: 1e-6,
    restart: 30,
    max_iterations: 60,
};
/// GMRES on the multigrid preconditioner. Newton's own test, on the unbalanced-force ratio,
/// decides convergence, so an inexact correction costs at most an iteration more; a solve
/// that stagnates by rounding (between 1e-8 and 1e-6 on the scaled CN5-1's lattice tangents)
/// is accepted up to 1e-6. The basis is 30 vectors (330 MB on the seed's beam); with 20 the
/// small beam of the tests had an increment halved where the direct backend had none.
const MULTIGRID_GMRES: gmres::Settings = gmres::Settings {
    tolerance: 1e-8,
    accept: 1e-6,
    restart: 30,
    max_iterations: 300,
};

/// Which backend solves K x = r.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Deserialize, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum LinearSolverKind {
    /// Direct below [`AUTO_MULTIGRID`] unknowns, multigrid above.
    #[default]
    Auto,
    Direct,
    Multigrid,
}

/// `Auto` takes the multigrid backend from this many unknowns.
pub const AUTO_MULTIGRID: usize = 500_000;

pub struct TangentSolver {
    backend: Backend,
}

enum Backend {
    Direct {
        factor: SparseSolver,
        /// K's values while `factor` holds its symmetric part (solves by GMRES).
        unsymmetric: Option<Vec<f64>>,
    },
    /// The hierarchy of K_sym at the last `factor`; each solve is with the iteration's own K.
    Multigrid { hierarchy: Option<Amg> },
}

impl TangentSolver {
    /// The solver of `lattice`'s pattern (its symbolic factorization for the direct backend).
    pub fn new(lattice: &StaticLattice, kind: LinearSolverKind, threads: usize) -> Result<Self> {
        let multigrid = match kind {
            LinearSolverKind::Auto => lattice.n >= AUTO_MULTIGRID,
            LinearSolverKind::Direct => false,
            LinearSolverKind::Multigrid => true,
        };
        let backend = if multigrid {
            Backend::Multigrid { hierarchy: None }
        } else {
            Backend::Direct {
                factor: SparseSolver::new(lattice.pattern(), threads)?,
                unsymmetric: None,
            }
        };
        Ok(TangentSolver { backend })
    }

    /// The backend's name in the run summary.
    pub fn name(&self) -> &'static str {
        match self.backend {
            Backend::Direct { .. } => "direct",
            Backend::Multigrid { .. } => "multigrid",
        }
    }

    /// Whether [`TangentSolver::factor`] takes K_sym beside an unsymmetric K (the direct
    /// backend: GMRES on its factor); the multigrid backend builds its hierarchy from K.
    pub fn factors_symmetric_part(&self) -> bool {
        matches!(self.backend, Backend::Direct { .. })
    }

    /// The multigrid hierarchy's levels and size (`None` for the direct backend).
    pub fn hierarchy(&self, lattice: &StaticLattice) -> Option<Summary> {
        match &self.backend {
            Backend::Multigrid { hierarchy: Some(h) } => Some(h.summary(lattice.nnz(), lattice.n)),
            _ => None,
        }
    }

    /// Factor K (`evaluation`), or build its hierarchy; `symmetric` gives K_sym's values when
    /// K is unsymmetric.
    pub fn factor(
        &mut self,
        lattice: &StaticLattice,
        parts: &TestParts<'_>,
        evaluation: &Evaluation,
        symmetric: Option<&[f64]>,
        stats: &mut StaticStats,
    ) -> Result<()> {
        match &mut self.backend {
            Backend::Direct {
                factor,
                unsymmetric,
            } => factor_direct(factor, unsymmetric, lattice, evaluation, symmetric, stats),
            Backend::Multigrid { hierarchy } => {
                // From K read by rows (Kᵀ where contacts slide: K − Kᵀ has the rank of the
                // sliding contacts, and a preconditioner need only be near K⁻¹).
                *hierarchy = None;
                let (nodes, modes) = lattice.rigid_motions(parts.particles, parts.bodies);
                let k = lattice.rows(&evaluation.values);
                *hierarchy = Some(Amg::new(k, nodes, &modes, 3)?);
                Ok(())
            }
        }
    }

    /// x = K⁻¹ x for the K of the last [`TangentSolver::factor`] (`evaluation` that
    /// iteration's: a direct GMRES solve that does not converge refactors K by LU).
    pub fn solve(
        &mut self,
        lattice: &StaticLattice,
        evaluation: &Evaluation,
        x: &mut [f64],
        stats: &mut StaticStats,
    ) -> Result<()> {
        match &mut self.backend {
            Backend::Direct {
                factor,
                unsymmetric,
            } => solve_direct(factor, unsymmetric, lattice, evaluation, x, stats),
            Backend::Multigrid { hierarchy } => {
                let amg = hierarchy
                    .as_ref()
                    .ok_or_else(|| Error::Numerical("solve before the hierarchy".into()))?;
                // K by rows where it is symmetric (in parallel), else by columns; the cycle's
                // finest operator is K read by rows (Kᵀ where contacts slide: a preconditioner
                // need only be near K⁻¹).
                let by_rows = lattice.rows(&evaluation.values);
                let by_columns = lattice.matrix(&evaluation.values);
                let rhs = x.to_vec();
                let solved = gmres::solve(
                    |v, y| {
                        if evaluation.unsymmetric {
                            gmres::multiply(by_columns, v, y)
                        } else {
                            by_rows.multiply(v, y)
                        }
                    },
                    |v| amg.apply(by_rows, v),
                    &rhs,
                    x,
                    MULTIGRID_GMRES,
                )
                .map_err(|e| Error::Numerical(format!("multigrid-preconditioned {e}")))?;
                stats.gmres_iterations += solved.iterations as u64;
                Ok(())
            }
        }
    }
}

/// The direct backend's factorization: LLᵀ (no bond softening), LDLᵀ, LU
/// (`SparseSolver::factor`); K_sym factored for GMRES where K is unsymmetric.
fn factor_direct(
    factor: &mut SparseSolver,
    unsymmetric: &mut Option<Vec<f64>>,
    lattice: &StaticLattice,
    evaluation: &Evaluation,
    symmetric: Option<&[f64]>,
    stats: &mut StaticStats,
) -> Result<()> {
    let structure = if evaluation.indefinite {
        Structure::Symmetric
    } else {
        Structure::Spd
    };
    let factor_symmetric = |factor: &mut SparseSolver, values: &[f64]| {
        let k = lattice.matrix(values);
        (factor.factor(k, structure)).or_else(|_| factor.factor(k, Structure::Symmetric))
    };
    *unsymmetric = None;
    match symmetric {
        Some(values) if evaluation.unsymmetric => {
            factor_symmetric(factor, values)?;
            if factor.method() == Some(Method::Lu) {
                // K_sym has a zero pivot: an LU of K then, not GMRES on an LU of K_sym.
                factor_lu(factor, lattice, evaluation)?;
            } else {
                *unsymmetric = Some(evaluation.values.clone());
            }
        }
        _ if evaluation.unsymmetric => factor_lu(factor, lattice, evaluation)?,
        _ => {
            factor_symmetric(factor, &evaluation.values)?;
        }
    }
    if factor.method() == Some(Method::Lu) {
        stats.lu_factorizations += 1;
    }
    Ok(())
}

fn factor_lu(
    factor: &mut SparseSolver,
    lattice: &StaticLattice,
    evaluation: &Evaluation,
) -> Result<()> {
    factor
        .factor(lattice.matrix(&evaluation.values), Structure::General)
        .map(|_| ())
}

/// The direct backend's solve: by the factor, or by GMRES on K preconditioned with the
/// factor of K_sym (an LU of K when GMRES does not converge).
fn solve_direct(
    factor: &mut SparseSolver,
    unsymmetric: &mut Option<Vec<f64>>,
    lattice: &StaticLattice,
    evaluation: &Evaluation,
    x: &mut [f64],
    stats: &mut StaticStats,
) -> Result<()> {
    if let Some(values) = unsymmetric.as_ref() {
        let rhs = x.to_vec();
        let k = lattice.matrix(values);
        let solved = gmres::solve(
            |v, y| gmres::multiply(k, v, y),
            |v| factor.solve_in_place(v, 1),
            &rhs,
            x,
            DIRECT_GMRES,
        );
        match solved {
            Ok(s) => {
                stats.gmres_iterations += s.iterations as u64;
                return Ok(());
            }
            Err(_) => {
                x.copy_from_slice(&rhs);
                *unsymmetric = None;
                factor_lu(factor, lattice, evaluation)?;
                stats.lu_factorizations += 1;
            }
        }
    }
    factor.solve_in_place(x, 1)
}

/// Modified Newton's linear solves of one iteration: with `refactor`, K is factored and
/// b = K⁻¹ q goes to `rhs[n..]`; then a = −K⁻¹ R to `rhs[..n]` (b kept from the last
/// factorization otherwise).
#[allow(clippy::too_many_arguments)]
pub fn solve_bordered(
    lattice: &StaticLattice,
    parts: &TestParts<'_>,
    linear: &mut TangentSolver,
    evaluation: &Evaluation,
    symmetric: Option<&[f64]>,
    residual: &[f64],
    q: &[f64],
    rhs: &mut [f64],
    refactor: bool,
    stats: &mut StaticStats,
) -> Result<()> {
    let n = lattice.n;
    if refactor {
        linear.factor(lattice, parts, evaluation, symmetric, stats)?;
        rhs[n..].copy_from_slice(q);
        linear.solve(lattice, evaluation, &mut rhs[n..], stats)?;
    }
    rhs[..n].iter_mut().zip(residual).for_each(|(a, r)| *a = -r);
    linear.solve(lattice, evaluation, &mut rhs[..n], stats)
}
