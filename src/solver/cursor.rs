//! Where the path following stands after a converged step: everything it needs to go on from
//! there. A run resumed from a cursor reproduces the uninterrupted run bit for bit
//! (src/run/checkpoint.rs stores one).

use crate::model::Model;
use crate::scene::{AnalysisSpec, Control};
use crate::solver::control;
use crate::solver::newton::State;
use crate::solver::path::StepRecord;
use crate::solver::step_size::StepSize;

#[derive(Clone, Debug)]
pub struct Cursor {
    pub committed: State,
    /// The committed state before the last step (the arc-length direction is their Δu).
    pub previous: Option<State>,
    /// The record of the committed step.
    pub rec: StepRecord,
    /// Control in force for the next step, and its step size.
    pub control: Control,
    pub step: StepSize,
    /// Largest |λ| so far.
    pub peak: f64,
    pub steps: usize,
    pub newton_iterations: usize,
    pub cutbacks: usize,
}

impl Cursor {
    /// The unloaded state u = 0, λ = 0 (step 0), before the first step.
    pub fn start(model: &Model, spec: &AnalysisSpec) -> Self {
        let control = control::first(spec.control);
        let step = StepSize::first(spec, control::default_step(model, control));
        Cursor {
            committed: State {
                u: vec![0.0; model.dofs.n_free],
                lambda: 0.0,
                history: vec![Default::default(); model.interfaces.len()],
                dissipated: 0.0,
                stored_interface: 0.0,
                pending: None,
            },
            previous: None,
            rec: StepRecord {
                step: 0,
                lambda: 0.0,
                cmod: model.cmod(&vec![0.0; model.dofs.n_total()]),
                deflection: Some(0.0),
                external_work: 0.0,
                elastic_energy: 0.0,
                dissipated: 0.0,
                iterations: 0,
                control,
            },
            control,
            step,
            peak: 0.0,
            steps: 0,
            newton_iterations: 0,
            cutbacks: 0,
        }
    }
}
