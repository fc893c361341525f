//! Energies of the path following (N·mm): the recoverable energy of a state, and the energy
//! balance of a step — trapezoidal external work against the change of stored plus dissipated
//! energy, whose excess reveals a jump across a snap-back.

use crate::error::Result;
use crate::model::assembly::mat_vec;
use crate::model::Model;
use crate::solver::corrector::Corrector;
use crate::solver::dot;
use crate::solver::newton::State;
use crate::solver::path::StepRecord;

/// ½ uᵀ K_bulk u + uᵀ f_d + interface stored energy (N·mm): the recoverable energy of a
/// whole state.
pub fn elastic_energy(model: &Model, s: &State) -> f64 {
    let mut ku = vec![0.0; s.u.len()];
    mat_vec(&model.pattern, &model.k_bulk, &s.u, &mut ku);
    0.5 * dot(&s.u, &ku) + dot(&s.u, &model.f_prescribed) + s.stored_interface
}

/// The energies of a converged step from the committed state (recorded as `rec`) to `s`.
pub struct StepEnergy {
    /// External work so far: W = W₀ + ½(λ₀ + λ)(qᵀu − qᵀu₀) (trapezoidal).
    pub work: f64,
    /// Recoverable energy at `s`.
    pub elastic: f64,
    /// Energy dissipated by this step, ΔD.
    pub dissipated: f64,
    /// ΔW − ΔE − ΔD.
    pub imbalance: f64,
}

impl StepEnergy {
    pub fn of(
        corrector: &mut dyn Corrector,
        model: &Model,
        committed: &State,
        rec: &StepRecord,
        s: &State,
    ) -> Result<Self> {
        let q = corrector.load().clone();
        let work = rec.external_work
            + 0.5
                * (committed.lambda + s.lambda)
                * (corrector.functional(&q, s)? - corrector.functional(&q, committed)?);
        let elastic = corrector.elastic_energy(model, s)?;
        let dissipated = s.dissipated - committed.dissipated;
        let imbalance = (work - rec.external_work) - (elastic - rec.elastic_energy) - dissipated;
        Ok(StepEnergy {
            work,
            elastic,
            dissipated,
            imbalance,
        })
    }

    /// Whether the step jumped across a snap-back. Such a jump creates energy: the
    /// trapezoidal work exceeds the change of stored plus dissipated energy by the area the
    /// skipped branch encloses. A smooth step's imbalance is the trapezoid's O(Δ³) error
    /// instead.
    pub fn jumped(&self) -> bool {
        self.imbalance > 0.1 * self.dissipated && self.imbalance > 1e-3 * self.work.abs()
    }
}
