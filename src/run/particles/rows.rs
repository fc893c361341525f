//! One recorded row of a particle run ([`Sample`]) and the table rows made of it:
//!
//! * `curve.csv` — the FE run's columns and number format ([`crate::run::curve`]): `step` is
//!   the row's index, `load_N` the pin's contact force, `deflection_mm` the pin's
//!   displacement (the supports are fixed), `external_work_J` the work of the pin and the
//!   supports, `dissipated_J` bond softening + friction, `newton_iterations` the integrator
//!   steps since the previous row (a particle run's unit of work, as Newton iterations are an
//!   FE run's);
//! * `crack_state.csv` — the FE columns ([`crate::run::tables`]), lengths from the bonds;
//! * `quasi_static.csv` — the evidence that the run is quasi-static: kinetic and stored
//!   energy and their ratio, the pin force against the sum of the support reactions and
//!   their ratio, the unbalanced-force ratio, the damping work, bonds broken and softening.
//!
//! Every value is the whole specimen's (per unit thickness × B); energies in J in files.

use crate::post::crack_state::CrackState;
use crate::scene::particles::ParticleControl;
use crate::scene::Control;
use crate::solver::path::StepRecord;
use std::fmt::Write;

/// A recorded row (N, mm, s, N·mm; the whole specimen).
#[derive(Clone, Debug, Default)]
pub struct Sample {
    /// Index of the row (0: the unloaded specimen).
    pub step: usize,
    /// Integrator steps of the loading so far, and since the previous row.
    pub integrator_step: usize,
    pub steps_in_row: usize,
    /// Simulated time (s).
    pub time: f64,
    /// The pin's contact force (N, > 0 pushing down) and its displacement (mm, > 0 down).
    pub load: f64,
    pub pin_displacement: f64,
    /// The supports' contact forces (N, > 0 pushing up).
    pub reactions: [f64; 2],
    pub cmod: f64,
    pub kinetic: f64,
    pub stored: f64,
    pub dissipated_softening: f64,
    pub dissipated_friction: f64,
    pub damping_work: f64,
    pub external_work: f64,
    /// Bonds broken so far, tensile and shear.
    pub bonds_broken: [usize; 2],
    /// Bonds past their strength, not yet broken.
    pub bonds_softening: usize,
    /// Σ|unbalanced force| / Σ|contact force|.
    pub unbalanced_force_ratio: f64,
    /// The crack state of the bonds.
    pub crack: CrackState,
}

impl Sample {
    /// Bond softening + friction (N·mm).
    pub fn dissipated(&self) -> f64 {
        self.dissipated_softening + self.dissipated_friction
    }

    /// (R_1 + R_2) / P; None at zero load.
    pub fn reaction_ratio(&self) -> Option<f64> {
        let sum = self.reactions[0] + self.reactions[1];
        (self.load != 0.0).then(|| sum / self.load)
    }

    /// K / W_e; None without stored energy.
    pub fn kinetic_to_stored(&self) -> Option<f64> {
        (self.stored > 0.0).then(|| self.kinetic / self.stored)
    }

    /// The row as the FE recorder's step record (λ in newtons: a load scale of 1).
    pub fn step_record(&self, control: ParticleControl) -> StepRecord {
        StepRecord {
            step: self.step,
            lambda: self.load,
            cmod: Some(self.cmod),
            deflection: Some(self.pin_displacement),
            external_work: self.external_work,
            elastic_energy: self.stored,
            dissipated: self.dissipated(),
            iterations: self.steps_in_row,
            control: match control {
                ParticleControl::Cmod => Control::Cmod,
                ParticleControl::Pin => Control::Displacement,
            },
        }
    }
}

/// The header of `quasi_static.csv`.
pub const QUASI_STATIC_HEADER: &str = "step,integrator_step,time_s,load_N,reaction_sum_N,reaction_ratio,kinetic_J,stored_J,kinetic_to_stored,unbalanced_force_ratio,damping_work_J,bonds_broken_tensile,bonds_broken_shear,bonds_softening\n";

/// One `quasi_static.csv` row.
pub fn quasi_static_row(s: &Sample, out: &mut String) {
    let opt = |v: Option<f64>| v.map_or(String::new(), |v| format!("{v:.6e}"));
    let _ = writeln!(
        out,
        "{},{},{:.9e},{:.9e},{:.9e},{},{:.9e},{:.9e},{},{:.6e},{:.9e},{},{},{}",
        s.step,
        s.integrator_step,
        s.time,
        s.load,
        s.reactions[0] + s.reactions[1],
        opt(s.reaction_ratio()),
        1e-3 * s.kinetic,
        1e-3 * s.stored,
        opt(s.kinetic_to_stored()),
        s.unbalanced_force_ratio,
        1e-3 * s.damping_work,
        s.bonds_broken[0],
        s.bonds_broken[1],
        s.bonds_softening
    );
}
