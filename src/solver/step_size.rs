//! The step-size rules of the path following: grow ×1.5 after an easy step (≤ 4 Newton
//! iterations), shrink ×0.7 after a hard one (> 10), halve on a failed or jumped step, always
//! within [min, max]; and the sizes a control starts with.

use crate::scene::AnalysisSpec;
use crate::solver::dot;

/// The step of the path parameter and its bounds, in the units of the control in force (mm
/// of CMOD or displacement, load factor, mm of arc length, N·mm of dissipation).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepSize {
    pub size: f64,
    pub min: f64,
    pub max: f64,
}

impl StepSize {
    /// The first step: `spec.step`, else `default`; bounds `spec.min_step` / `spec.max_step`,
    /// else 1e-4 and 4 times it. A first step outside the bounds starts at the nearer bound (a
    /// huge first step would otherwise sample the curve past its peak in one go).
    pub fn first(spec: &AnalysisSpec, default: f64) -> Self {
        let size = spec.step.unwrap_or(default);
        let min = spec.min_step.unwrap_or(size * 1e-4);
        let max = spec.max_step.unwrap_or(size * 4.0);
        StepSize {
            size: size.clamp(min.min(max), max),
            min,
            max,
        }
    }

    /// Arc length taking over from another control: the length ‖Δu‖ of the last converged
    /// increment (`default` without one), bounded to [1e-4, 4] times it.
    pub fn arc_length(last_increment: Option<&[f64]>, default: f64) -> Self {
        let size = last_increment.map_or(default, |d| dot(d, d).sqrt());
        StepSize {
            size,
            min: size * 1e-4,
            max: size * 4.0,
        }
    }

    /// Dissipation control taking over: the energy the first dissipating step dissipated
    /// (at least 1e-12 N·mm), bounded to [1e-4 times it, `max_step` or 50 times it].
    pub fn dissipation(dissipated: f64, max_step: Option<f64>) -> Self {
        let size = dissipated.max(1e-12);
        StepSize {
            size,
            min: size * 1e-4,
            max: max_step.unwrap_or(size * 50.0),
        }
    }

    /// After a converged step of `iterations` Newton iterations: grow ×1.5 if it was easy,
    /// shrink ×0.7 if it was hard.
    pub fn adapt(&mut self, iterations: usize) {
        if iterations <= 4 {
            self.size = (self.size * 1.5).min(self.max);
        } else if iterations > 10 {
            self.size = (self.size * 0.7).max(self.min);
        }
    }

    /// Halve the step when the half is still ≥ min (true); otherwise leave it (false).
    pub fn halve(&mut self) -> bool {
        if self.size * 0.5 >= self.min {
            self.size *= 0.5;
            true
        } else {
            false
        }
    }
}
