//! Solvers: the path following and its correctors. Nothing here writes files; the path loop
//! hands every converged state to a caller-supplied recorder.
//!
//! - `path`: the path loop (predict, correct, commit or cut back, stop rules) and what it
//!   reports (`StepRecord`, `Status`, `RunStats`); `cursor`: where the loop stands after a
//!   converged step (what a resume needs).
//! - `control`: the control → path-constraint mapping and the phases of dissipation control;
//!   `step_size`: the step-size rules; `energy`: the energy balance of a step.
//! - `corrector`: the corrector interface, implemented by `newton` (full sparse Newton) and
//!   `condensed` (Newton on the condensed interface, with `low_rank`).
//! - `linear`: the sparse factorizations (`crate::sparse`, shared with the BPM's static step);
//!   `condition`: the condition estimate of K₀.

pub mod condensed;
pub mod condition;
pub mod control;
pub mod corrector;
pub mod cursor;
pub mod energy;
pub use crate::sparse as linear;
pub mod low_rank;
pub mod newton;
pub mod path;
pub mod step_size;

/// aᵀb, summed in index order.
pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}
