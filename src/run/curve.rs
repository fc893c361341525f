//! `curve.csv`: one row per converged step.
//! Columns: step, load_N, cmod_mm, deflection_mm, external_work_J, dissipated_J,
//! newton_iterations (energies in J = 1000 N·mm).

use crate::solver::path::StepRecord;
use std::fmt::Write;

pub const HEADER: &str =
    "step,load_N,cmod_mm,deflection_mm,external_work_J,dissipated_J,newton_iterations\n";

/// One CSV row; `load_scale` turns λ into newtons (the magnitude of the reference load),
/// `energy_scale` the model's energies into the whole specimen's (2 for a half model).
pub fn row(r: &StepRecord, load_scale: f64, energy_scale: f64, out: &mut String) {
    let opt = |v: Option<f64>| v.map_or(String::from(""), |v| format!("{v:.9e}"));
    let _ = writeln!(
        out,
        "{},{:.9e},{},{},{:.9e},{:.9e},{}",
        r.step,
        r.lambda * load_scale,
        opt(r.cmod),
        opt(r.deflection),
        r.external_work * 1e-3 * energy_scale,
        r.dissipated * 1e-3 * energy_scale,
        r.iterations
    );
}
