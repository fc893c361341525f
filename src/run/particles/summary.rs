//! `summary.json` of a particle run: typed records, the FE run's `peak` and `final` records
//! (`crate::run::summary`: the same keys, so every reader of FE summaries reads these), the
//! energy ledger of the particles, genesis, the law, the quasi-static evidence.
//!
//! Fields are declared in the order their keys are written (sorted, as serde_json's maps).

use super::plan::Plan;
use super::rows::Sample;
use crate::bpm::specimen::GenesisReport;
use crate::bpm::static_step::StaticStats;
use crate::output::report::csv_columns;
use crate::run::summary::{FinalSummary, PeakSummary};
use crate::scene::particles::ParticleSolverKind;
use crate::scene::particles::{ParticleControl, ParticleScene};
use serde::Serialize;

/// The summary of a particle run.
#[derive(Serialize)]
pub struct ParticleSummary {
    pub analysis: &'static str,
    pub control: ParticleControl,
    /// At the last recorded row (the whole specimen's, J).
    pub energy: Option<ParticleEnergy>,
    /// A failed run's live state when it stopped, past its last recorded row (None for a run
    /// that completed).
    pub failed_at: Option<FailedState>,
    #[serde(rename = "final")]
    pub last: Option<FinalSummary>,
    pub genesis: GenesisSummary,
    pub law: ParticleLawSummary,
    pub peak: Option<PeakSummary>,
    pub quasi_static: Option<QuasiStaticSummary>,
    pub solver: ParticleSolver,
    /// "completed: …" or "failed: …".
    pub status: String,
    pub title: String,
    pub warnings: Vec<String>,
}

/// Where a failed run stood when it stopped: not a recorded row (it did not converge as
/// one), but the disks' live state. For the static step it is where the disks came to rest
/// after its last settling by explicit dynamics (`bpm::static_step`), so a load below the
/// peak says the load fell after the last row: the peak before it stands.
#[derive(Serialize)]
pub struct FailedState {
    pub cmod_mm: f64,
    #[serde(rename = "load_N")]
    pub load_n: f64,
    pub unbalanced_force_ratio: f64,
}

impl FailedState {
    pub fn of(s: &crate::bpm::beam_test::BeamState) -> Self {
        FailedState {
            cmod_mm: s.cmod,
            load_n: s.load,
            unbalanced_force_ratio: s.unbalanced_force_ratio,
        }
    }
}

/// The energy ledger: W_ext = W_e + K + D_softening + D_friction + W_damping (+ the balance
/// error); `dissipated_J` = softening + friction, as `curve.csv`;
/// `fracture_energy_of_ligament_J` as FE's, the dissipation of a fully separated ligament: the
/// bonds across it (x = 0 above the notch) × ½ n_b δ_c (the area under the bond law) × B.
#[derive(Serialize)]
pub struct ParticleEnergy {
    #[serde(rename = "balance_error_J")]
    pub balance_error_j: f64,
    #[serde(rename = "damping_J")]
    pub damping_j: f64,
    #[serde(rename = "dissipated_J")]
    pub dissipated_j: f64,
    #[serde(rename = "elastic_J")]
    pub elastic_j: f64,
    #[serde(rename = "external_work_J")]
    pub external_work_j: f64,
    #[serde(rename = "fracture_energy_of_ligament_J")]
    pub fracture_energy_of_ligament_j: f64,
    #[serde(rename = "friction_J")]
    pub friction_j: f64,
    #[serde(rename = "kinetic_J")]
    pub kinetic_j: f64,
    #[serde(rename = "softening_J")]
    pub softening_j: f64,
}

impl ParticleEnergy {
    /// `ligament_j`: the ligament's fracture energy (J).
    pub fn of(s: &Sample, ligament_j: f64) -> Self {
        let kj = 1e-3;
        ParticleEnergy {
            fracture_energy_of_ligament_j: ligament_j,
            external_work_j: kj * s.external_work,
            elastic_j: kj * s.stored,
            kinetic_j: kj * s.kinetic,
            softening_j: kj * s.dissipated_softening,
            friction_j: kj * s.dissipated_friction,
            dissipated_j: kj * s.dissipated(),
            damping_j: kj * s.damping_work,
            balance_error_j: kj
                * (s.external_work - s.stored - s.kinetic - s.dissipated() - s.damping_work),
        }
    }
}

/// What genesis made.
#[derive(Clone, Debug, Default, Serialize)]
pub struct GenesisSummary {
    pub bonds: usize,
    pub cell_particles: usize,
    #[serde(rename = "cell_pressure_MPa")]
    pub cell_pressure_mpa: f64,
    pub cell_steps: usize,
    pub coordination: f64,
    pub floaters: usize,
    /// Bonds across the ligament (x = 0 above the notch).
    pub ligament_bonds: usize,
    pub particles: usize,
    /// The prediction `fpz check` gives (porosity and coordination assumed).
    pub predicted_particles: f64,
    pub porosity: f64,
    pub touching: usize,
}

impl GenesisSummary {
    pub fn of(
        plan: &Plan,
        report: &GenesisReport,
        cell: (f64, usize),
        ligament_bonds: usize,
    ) -> Self {
        let (cell_pressure, cell_steps) = cell;
        GenesisSummary {
            ligament_bonds,
            particles: report.particles,
            bonds: report.bonds,
            touching: report.touching,
            floaters: report.floaters,
            porosity: report.porosity,
            coordination: report.coordination,
            cell_particles: plan.cell.count,
            cell_pressure_mpa: cell_pressure,
            cell_steps,
            predicted_particles: plan.estimate.particles,
        }
    }
}

/// The contact law per unit thickness, with its openings.
#[derive(Serialize)]
pub struct ParticleLawSummary {
    pub critical_opening_mm: f64,
    pub friction: f64,
    #[serde(rename = "kn_MPa")]
    pub kn_mpa: f64,
    #[serde(rename = "knp_MPa")]
    pub knp_mpa: f64,
    #[serde(rename = "ks_MPa")]
    pub ks_mpa: f64,
    #[serde(rename = "nb_N_per_mm")]
    pub nb_n_per_mm: f64,
    #[serde(rename = "sb_N_per_mm")]
    pub sb_n_per_mm: f64,
    pub strength_opening_mm: f64,
}

impl ParticleLawSummary {
    pub fn of(scene: &ParticleScene, plan: &Plan) -> Self {
        let l = &scene.particles.law;
        ParticleLawSummary {
            kn_mpa: l.kn.0,
            ks_mpa: l.ks.0,
            nb_n_per_mm: l.nb.0,
            sb_n_per_mm: l.sb.0,
            knp_mpa: l.knp.0,
            friction: l.friction,
            strength_opening_mm: plan.estimate.strength_opening_mm,
            critical_opening_mm: plan.estimate.critical_opening_mm,
        }
    }
}

/// The quasi-static evidence: at the peak, and the worst over the rows with a load of at least
/// [`NEAR_PEAK`] of the peak.
#[derive(Serialize)]
pub struct QuasiStaticSummary {
    pub kinetic_to_stored_at_peak: Option<f64>,
    pub max_kinetic_to_stored_near_peak: Option<f64>,
    /// max |(R_1 + R_2)/P − 1| near the peak.
    pub max_reaction_error_near_peak: Option<f64>,
    pub reaction_ratio_at_peak: Option<f64>,
    pub unbalanced_force_ratio_at_peak: f64,
}

/// "Near the peak": loads of at least this fraction of the peak load.
pub const NEAR_PEAK: f64 = 0.9;

impl QuasiStaticSummary {
    /// From the peak row and the `quasi_static.csv` text.
    pub fn of(peak: &Sample, quasi_static_csv: &str) -> Self {
        let cols = csv_columns(
            quasi_static_csv,
            &["load_N", "reaction_ratio", "kinetic_to_stored"],
        );
        let near = |k: usize, f: &dyn Fn(f64) -> f64| {
            cols[0]
                .iter()
                .zip(&cols[k])
                .filter(|(p, v)| **p >= NEAR_PEAK * peak.load && v.is_finite())
                .map(|(_, v)| f(*v))
                .fold(None, |m: Option<f64>, v| Some(m.map_or(v, |m| m.max(v))))
        };
        QuasiStaticSummary {
            kinetic_to_stored_at_peak: peak.kinetic_to_stored(),
            reaction_ratio_at_peak: peak.reaction_ratio(),
            unbalanced_force_ratio_at_peak: peak.unbalanced_force_ratio,
            max_reaction_error_near_peak: near(1, &|r| (r - 1.0).abs()),
            max_kinetic_to_stored_near_peak: near(2, &|r| r),
        }
    }
}

/// The integration and its cost.
#[derive(Serialize)]
pub struct ParticleSolver {
    /// Seconds: genesis (packing the cell and filling the beam), the loading, everything.
    pub genesis_s: f64,
    pub integrator_steps: usize,
    pub loading_s: f64,
    /// Particles × integrator steps of the loading per second of `loading_s`.
    pub particle_steps_per_s: f64,
    pub rows: usize,
    pub threads: usize,
    #[serde(rename = "time_step_s")]
    pub time_step_s: f64,
    pub wall_s: f64,
    /// "explicit" or "static".
    pub method: ParticleSolverKind,
    /// The static increments' costs (solver = "static"): increments, Newton iterations,
    /// factorizations, halvings, symbolic analyses, seconds factoring and assembling.
    #[serde(rename = "static", skip_serializing_if = "Option::is_none")]
    pub static_steps: Option<StaticStats>,
    /// The static step's linear solves: "direct" or "multigrid" (with the last hierarchy's
    /// unknowns per level, operator complexity and bytes).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub linear_solver: Option<crate::bpm::static_step::LinearBackend>,
    /// The condensed far field (analysis.far_field_band): the live, layer and far disks,
    /// each side's dense A, and the seconds the condensation took (`far_field.json`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub far_field: Option<crate::bpm::condensed_beam::CondensationReport>,
}
