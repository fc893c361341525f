//! `curve.csv`: one row per converged step.
//! Columns: step, load_N, cmod_mm, deflection_mm, external_work_J, dissipated_J,
//! newton_iterations (energies in J = 1000 N·mm).

use crate::output::report::csv_columns;
use crate::post::peak_between_steps::PeakBetweenSteps;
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

/// The peak between steps ([`crate::post::peak_between_steps`]) of a run whose curve.csv
/// text is `curve_csv` and whose step peak is `peak` (`load_scale`: newtons per unit λ). The
/// rows (CMOD, |load|) are read from the text — what a resumed run holds byte for byte, and
/// what a reader of curve.csv computes — except the peak row, taken exact from `peak` (so
/// the fall-back equals the summary's step peak and a vertex is never below it). None when
/// the text has no row of the peak's step.
pub fn peak_between_steps(
    curve_csv: &str,
    peak: &StepRecord,
    load_scale: f64,
) -> Option<PeakBetweenSteps> {
    let cols = csv_columns(curve_csv, &["step", "cmod_mm", "load_N"]);
    let k = cols[0].iter().position(|&s| s == peak.step as f64)?;
    let mut rows: Vec<(f64, f64)> = cols[1]
        .iter()
        .zip(&cols[2])
        .map(|(&x, &p)| (x, p.abs()))
        .collect();
    rows[k] = (
        peak.cmod.unwrap_or(f64::NAN),
        (peak.lambda * load_scale).abs(),
    );
    crate::post::peak_between_steps::peak_between_steps(&rows, k)
}
