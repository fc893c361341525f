//! The corrector interface: Newton iterations from a committed state under one path
//! constraint g(Δu, Δλ) = 0, and what the path loop asks of the states they return.
//!
//! Two implementations: the full sparse Newton ([`FullNewton`], src/solver/newton.rs) and the
//! Newton on the condensed interface ([`Condensed`], src/solver/condensed/), whose states
//! are *pending* (interface dofs only) until [`Corrector::whole`] recovers their field, and
//! which runs arc-length steps on a full Newton of its own.

use crate::error::{Error, Result};
use crate::model::Model;
use crate::scene::{AnalysisSpec, Control, SolverChoice};
use crate::solver::condensed::{self, Condensed};
use crate::solver::linear::SparseSolver;
use crate::solver::newton::{Constraint, FullNewton, Functional, Outcome, State};
use std::borrow::Cow;
use std::sync::Arc;

pub trait Corrector {
    /// "full" or "condensed".
    fn kind(&self) -> &'static str;

    /// Unknowns of the condensed interface (0 for the full Newton).
    fn interface_unknowns(&self) -> usize;

    /// The reference load q as a functional (qᵀu: the work).
    fn load(&self) -> &Functional;

    /// Get ready to evaluate these functionals at every step (the condensed Newton reduces
    /// them to the interface in one block solve).
    fn prepare(&mut self, funcs: &[&Functional]) -> Result<()>;

    /// Newton iterations from the committed state `c` (whole or pending) under `constraint`,
    /// to the relative residual `tol` in at most `max_iterations`.
    fn correct(
        &mut self,
        model: &Model,
        c: &State,
        constraint: &Constraint,
        tol: f64,
        max_iterations: usize,
    ) -> Result<Outcome>;

    /// The state with its whole field: itself, or a copy recovered by one sparse solve when
    /// it is pending.
    fn whole<'a>(&self, model: &Model, s: &'a State) -> Result<Cow<'a, State>>;

    /// ℓᵀu (reduced to the interface for a pending state).
    fn functional(&mut self, l: &Functional, s: &State) -> Result<f64>;

    /// The recoverable energy ½ uᵀK_bulk u + uᵀf_d + interface stored energy (N·mm), also of
    /// a pending state.
    fn elastic_energy(&mut self, model: &Model, s: &State) -> Result<f64>;

    /// K₀ = K_bulk + K_e and its factorization, when the corrector made one (once), for the
    /// condition estimate.
    fn take_factored_k0(&mut self) -> Option<(Arc<SparseSolver>, Vec<f64>)>;

    /// Δu from `previous` to `committed` (both made whole); None without a previous state.
    fn increment(
        &self,
        model: &Model,
        committed: &State,
        previous: Option<&State>,
    ) -> Result<Option<Vec<f64>>> {
        let Some(p) = previous else {
            return Ok(None);
        };
        let (a, b) = (self.whole(model, committed)?, self.whole(model, p)?);
        Ok(Some(a.u.iter().zip(&b.u).map(|(x, y)| x - y).collect()))
    }
}

/// The corrector `spec.solver` asks for (auto: condensed when it fits and the control is not
/// arc length; it falls back to the full one if the condensation cannot be built).
pub fn select(model: &Model, spec: &AnalysisSpec, threads: usize) -> Result<Box<dyn Corrector>> {
    let condense = match spec.solver {
        SolverChoice::Full => false,
        SolverChoice::Condensed => {
            if spec.control == Control::ArcLength {
                return Err(Error::input(
                    "analysis.solver = \"condensed\" does not support control = \"arc_length\" (use \"dissipation\", or solver = \"full\")",
                ));
            }
            true
        }
        SolverChoice::Auto => spec.control != Control::ArcLength && condensed::fits(model),
    };
    if condense {
        match Condensed::new(model, threads) {
            Ok(c) => return Ok(Box::new(c)),
            Err(_) if spec.solver == SolverChoice::Auto => {}
            Err(e) => return Err(e),
        }
    }
    Ok(Box::new(FullNewton::new(model, threads)))
}
