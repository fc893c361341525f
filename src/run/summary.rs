//! `summary.json`: what a run reports, as typed records serialized by serde.
//!
//! Fields are declared in the order their keys are written: sorted by key (bytewise), the
//! order of serde_json's maps — the summary passes through a [`serde_json::Value`], which is
//! what the caller and the report read.

use crate::atomic_file;
use crate::cohesive::CohesiveLaw;
use crate::error::Result;
use crate::model::Model;
use crate::post::crack_state::CrackState;
use crate::post::peak_between_steps::PeakBetweenSteps;
use crate::scene::Control;
use crate::solver::condition::ConditionEstimate;
use crate::solver::linear::Method;
use crate::solver::path::StepRecord;
use serde::Serialize;
use serde_json::Value;
use std::collections::BTreeMap;
use std::path::Path;

/// The summary of a linear run (one solve at λ = 1).
#[derive(Serialize)]
pub struct LinearSummary {
    pub analysis: &'static str,
    pub cmod_mm: Option<f64>,
    pub deflection_mm: Option<f64>,
    pub deflection_na_mm: Option<f64>,
    pub energy: LinearEnergy,
    #[serde(rename = "load_N")]
    pub load_n: f64,
    pub mesh: MeshSummary,
    /// (R_x, R_y) summed over each reaction group, N.
    #[serde(rename = "reactions_N")]
    pub reactions_n: BTreeMap<String, [f64; 2]>,
    pub solver: LinearSolver,
    pub status: &'static str,
    pub title: String,
}

#[derive(Serialize)]
pub struct LinearEnergy {
    #[serde(rename = "elastic_J")]
    pub elastic_j: f64,
}

#[derive(Serialize)]
pub struct LinearSolver {
    pub build_s: f64,
    pub factor_s: f64,
    pub factor_values: usize,
    pub method: Method,
    pub nnz: usize,
    pub solve_s: f64,
    pub threads: usize,
    pub wall_s: f64,
}

/// The summary of a path-following run.
#[derive(Serialize)]
pub struct PathSummary {
    pub analysis: &'static str,
    pub control: Control,
    /// At the last converged step (the whole specimen's, J).
    pub energy: Option<EnergySummary>,
    #[serde(rename = "final")]
    pub last: Option<FinalSummary>,
    pub law: LawSummary,
    pub mesh: MeshSummary,
    pub peak: Option<PeakSummary>,
    pub solver: PathSolver,
    /// "completed: …" or "failed: …".
    pub status: String,
    pub symmetry_half_model: bool,
    pub title: String,
    pub warnings: Vec<String>,
}

#[derive(Serialize)]
pub struct EnergySummary {
    #[serde(rename = "balance_error_J")]
    pub balance_error_j: f64,
    #[serde(rename = "dissipated_J")]
    pub dissipated_j: f64,
    #[serde(rename = "elastic_J")]
    pub elastic_j: f64,
    #[serde(rename = "external_work_J")]
    pub external_work_j: f64,
    /// G_F × ligament length × thickness: the dissipation of a fully separated ligament.
    #[serde(rename = "fracture_energy_of_ligament_J")]
    pub fracture_energy_of_ligament_j: f64,
}

#[derive(Serialize)]
pub struct FinalSummary {
    pub cmod_mm: Option<f64>,
    #[serde(rename = "load_N")]
    pub load_n: f64,
    pub step: usize,
}

#[derive(Serialize)]
pub struct LawSummary {
    pub critical_opening_mm: f64,
    #[serde(rename = "fracture_energy_N_per_mm")]
    pub fracture_energy_n_per_mm: f64,
    pub integration: String,
    #[serde(rename = "penalty_MPa_per_mm")]
    pub penalty_mpa_per_mm: f64,
    #[serde(rename = "strength_MPa")]
    pub strength_mpa: f64,
}

/// The step of the largest |load| and its crack state, and the peak between steps.
#[derive(Serialize)]
pub struct PeakSummary {
    pub cmod_mm: Option<f64>,
    /// A traction-free crack has formed.
    pub cohesionless_crack: bool,
    pub crack_tip_mm: f64,
    pub crack_tip_xy_mm: [f64; 2],
    pub ctod_mm: f64,
    pub deflection_mm: Option<f64>,
    /// The vertex of the parabola through the peak row and its neighbours of the load–CMOD
    /// curve, or the step peak where it has none (`method` says which and why).
    pub interpolated: Option<PeakBetweenSteps>,
    #[serde(rename = "load_N")]
    pub load_n: f64,
    pub process_zone_length_mm: f64,
    pub real_crack_tip_mm: f64,
    pub step: usize,
    pub traction_free_length_mm: f64,
}

#[derive(Serialize)]
pub struct PathSolver {
    /// Seconds: the model build, then the corrector's setup (condensed: ordering,
    /// factorization, reductions), the path following, and everything.
    pub build_s: f64,
    pub condition: Option<ConditionEstimate>,
    pub condition_estimate: Option<f64>,
    pub cutbacks: usize,
    pub interface_unknowns: usize,
    pub kind: &'static str,
    pub newton_iterations: usize,
    pub path_s: f64,
    pub setup_s: f64,
    pub steps: usize,
    pub threads: usize,
    pub wall_s: f64,
}

#[derive(Serialize)]
pub struct MeshSummary {
    pub cells: usize,
    pub dofs: usize,
    pub free_dofs: usize,
    pub interface_cells: usize,
    pub interface_h_mm: Option<f64>,
    pub nodes: usize,
}

impl MeshSummary {
    pub fn of(model: &Model) -> Self {
        MeshSummary {
            nodes: model.mesh.nodes.len(),
            cells: model.mesh.cells.len(),
            dofs: model.dofs.n_total(),
            free_dofs: model.dofs.n_free,
            interface_cells: model.interfaces.len(),
            interface_h_mm: model.interface_h(),
        }
    }
}

/// Σ (R_x, R_y) over the nodes of each reaction group, for the field `u_full`.
pub fn reactions(model: &Model, u_full: &[f64]) -> BTreeMap<String, [f64; 2]> {
    let r = model.reactions(u_full);
    let mut m = BTreeMap::new();
    for (name, nodes) in &model.probes.reaction_groups {
        let (rx, ry) = nodes
            .iter()
            .fold((0.0, 0.0), |(x, y), &k| (x + r[2 * k], y + r[2 * k + 1]));
        m.insert(name.clone(), [rx, ry]);
    }
    m
}

impl LawSummary {
    pub fn of(model: &Model, law: &dyn CohesiveLaw) -> Self {
        LawSummary {
            strength_mpa: law.strength(),
            fracture_energy_n_per_mm: law.fracture_energy(),
            critical_opening_mm: law.critical_opening(),
            penalty_mpa_per_mm: law.normal_stiffness(),
            integration: format!("{:?}", model.rule).to_lowercase(),
        }
    }
}

impl PeakSummary {
    /// `load_scale`: newtons per unit λ; `interpolated`: the peak between steps
    /// ([`crate::run::curve::peak_between_steps`]).
    pub fn of(
        r: &StepRecord,
        cs: &CrackState,
        load_scale: f64,
        interpolated: Option<PeakBetweenSteps>,
    ) -> Self {
        PeakSummary {
            interpolated,
            load_n: r.lambda.abs() * load_scale,
            cmod_mm: r.cmod,
            deflection_mm: r.deflection,
            step: r.step,
            traction_free_length_mm: cs.traction_free_length_mm,
            process_zone_length_mm: cs.process_zone_length_mm,
            crack_tip_mm: cs.crack_tip_mm,
            real_crack_tip_mm: cs.real_crack_tip_mm,
            crack_tip_xy_mm: cs.crack_tip_xy,
            ctod_mm: cs.ctod_mm,
            cohesionless_crack: cs.traction_free_length_mm > 0.0,
        }
    }
}

impl EnergySummary {
    /// `kj`: J per N·mm of the model (10⁻³, doubled for a half model).
    pub fn of(r: &StepRecord, kj: f64, model: &Model, law: &dyn CohesiveLaw) -> Self {
        let ligament: f64 = model.interfaces.iter().map(|i| i.geometry.length).sum();
        EnergySummary {
            external_work_j: kj * r.external_work,
            elastic_j: kj * r.elastic_energy,
            dissipated_j: kj * r.dissipated,
            balance_error_j: kj * (r.external_work - r.elastic_energy - r.dissipated),
            fracture_energy_of_ligament_j: 1e-3
                * law.fracture_energy()
                * ligament
                * model.thickness,
        }
    }
}

impl FinalSummary {
    pub fn of(r: &StepRecord, load_scale: f64) -> Self {
        FinalSummary {
            load_n: r.lambda.abs() * load_scale,
            cmod_mm: r.cmod,
            step: r.step,
        }
    }
}

/// Fewer than 3 interface cells across the process zone at the peak: the cohesive stresses are
/// under-resolved (the peak load and the crack state then depend on the mesh). Returns the
/// warning with its numbers (process-zone length, mean interface cell length, their ratio).
pub fn under_resolution_warning(model: &Model, peak: Option<&CrackState>) -> Vec<String> {
    let (Some(cs), Some(h)) = (peak, model.interface_h()) else {
        return Vec::new();
    };
    let cells = cs.process_zone_length_mm / h;
    if cs.process_zone_length_mm <= 0.0 {
        vec![format!(
            "cohesive zone under-resolved: no softening interface point at the peak (process zone 0 of 3 interface cells of {h:.4} mm needed) — the peak is the elastic limit of the first point; refine the mesh along the interface (h well below the process-zone length, of the order of l_ch = E G_F / f_t²)"
        )]
    } else if cells < 3.0 {
        vec![format!(
            "cohesive zone under-resolved: the process zone at the peak is {:.4} mm long, {:.2} interface cells of {:.4} mm (fewer than 3); refine the mesh along the interface (h ≤ {:.4} mm)",
            cs.process_zone_length_mm,
            cells,
            h,
            cs.process_zone_length_mm / 3.0
        )]
    } else {
        Vec::new()
    }
}

/// The summary as a JSON value, written to `OUT/summary.json` (pretty-printed, atomically).
pub fn write(out: &Path, summary: &impl Serialize) -> Result<Value> {
    let value = serde_json::to_value(summary).expect("the summary serializes");
    let text = serde_json::to_string_pretty(&value).expect("summary serializes");
    atomic_file::write_atomic(&out.join("summary.json"), text.as_bytes())?;
    Ok(value)
}
