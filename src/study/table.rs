//! The study table: every run's values and errors against the reference, the Pareto flags and
//! the recommendation; written as `study.csv` and `study.json`.

use super::ladder::{RunSpec, Series, REFERENCE};
use super::metrics::{curve_rms, RunData};
use super::pareto::front;
use super::recommend::{cheapest, Recommendation};
use super::richardson::{extrapolate, Estimate};
use crate::atomic_file::write_atomic;
use crate::error::{Error, Result};
use serde::Serialize;
use serde_json::json;
use std::fmt::Write;
use std::path::Path;

/// The reference values of the study.
#[derive(Clone, Debug, Serialize)]
pub struct Reference {
    pub series: String,
    pub h_min_mm: Vec<f64>,
    pub peak_load_n: Estimate,
    pub cmod_at_peak_mm: Estimate,
    pub traction_free_mm: Estimate,
    /// The run whose curve is the reference curve (the finest of the reference series).
    pub curve_run: String,
}

#[derive(Clone, Debug, Serialize)]
pub struct Row {
    pub id: String,
    pub spec: RunSpec,
    pub free_dofs: u64,
    pub steps: u64,
    pub newton_iterations: u64,
    pub solver: String,
    pub status: String,
    pub peak_load_n: f64,
    pub cmod_at_peak_mm: f64,
    pub traction_free_mm: f64,
    pub peak_load_err: f64,
    pub cmod_at_peak_err: f64,
    pub curve_rms: Option<f64>,
    pub traction_free_err_mm: f64,
    /// Incremental-profile RMS: always None (`post::profiles` needs VTK fields; runs write none).
    pub profile_rms: Option<f64>,
    pub wall_s: Option<f64>,
    pub cpu_s: Option<f64>,
    pub peak_mem_mb: Option<f64>,
    pub pareto_peak: bool,
    pub pareto_curve: bool,
}

#[derive(Clone, Debug, Serialize)]
pub struct Table {
    pub reference: Reference,
    pub rows: Vec<Row>,
    pub recommendations: Vec<Recommendation>,
    pub notes: Vec<String>,
}

/// Build the table from the runs (any order; sorted here by series then h, coarse first).
pub fn build(mut runs: Vec<RunData>, target: f64) -> Result<Table> {
    runs.retain(|r| r.peak_load_n.is_finite());
    if runs.is_empty() {
        return Err(Error::input(
            "no finished study run with a peak load to build the table from",
        ));
    }
    sort_runs(&mut runs);
    let (reference, finest) = reference(&runs);
    let mut rows: Vec<Row> = runs.iter().map(|r| row(r, &reference, finest)).collect();
    mark_pareto_fronts(&mut rows, &reference);
    let recommendations = recommendations(&rows, target);
    let notes = notes(&reference);
    Ok(Table {
        reference,
        rows,
        recommendations,
        notes,
    })
}

/// The table's run order: series in the order of the default ladder (series outside it first),
/// ties by series name, and within a series from the coarsest h_min to the finest.
fn sort_runs(runs: &mut [RunData]) {
    let order = |s: &Series| super::ladder::default_series().iter().position(|x| x == s);
    runs.sort_by(|a, b| {
        (order(&a.spec.series), a.spec.series.name())
            .cmp(&(order(&b.spec.series), b.spec.series.name()))
            .then(b.spec.h_min.total_cmp(&a.spec.h_min))
    });
}

/// The reference series: `REFERENCE` when present with ≥ 1 run, else the series with the most
/// mesh sizes.
fn reference_series(runs: &[RunData]) -> Series {
    let count = |s: Series| runs.iter().filter(|r| r.spec.series == s).count();
    if count(REFERENCE) > 0 {
        return REFERENCE;
    }
    runs.iter()
        .map(|r| r.spec.series)
        .max_by_key(|&s| count(s))
        .expect("runs is not empty")
}

/// The reference of a non-empty run set and its finest run: f∞ of peak load, CMOD at peak and
/// traction-free length by Richardson extrapolation of (h_min, f) over the reference series
/// ([`extrapolate`]); the reference curve is that of the series' finest run.
fn reference(runs: &[RunData]) -> (Reference, &RunData) {
    let rs = reference_series(runs);
    let refs: Vec<&RunData> = runs.iter().filter(|r| r.spec.series == rs).collect();
    let pts = |f: fn(&RunData) -> f64| -> Vec<(f64, f64)> {
        refs.iter().map(|r| (r.spec.h_min, f(r))).collect()
    };
    let est = |f: fn(&RunData) -> f64| extrapolate(&pts(f)).expect("reference runs exist");
    let finest = *refs
        .iter()
        .min_by(|a, b| a.spec.h_min.total_cmp(&b.spec.h_min))
        .expect("reference runs exist");
    let reference = Reference {
        series: rs.name(),
        h_min_mm: refs.iter().map(|r| r.spec.h_min).collect(),
        peak_load_n: est(|r| r.peak_load_n),
        cmod_at_peak_mm: est(|r| r.cmod_at_peak_mm),
        traction_free_mm: est(|r| r.traction_free_mm),
        curve_run: finest.spec.id(),
    };
    (reference, finest)
}

/// Run `r`'s row: its values, its errors against the reference (peak load and CMOD at peak
/// (value − ref)/ref, traction-free length value − ref in mm, post-peak [`curve_rms`] against
/// the curve of `finest`) and its measured cost; off both Pareto fronts until they are marked.
fn row(r: &RunData, reference: &Reference, finest: &RunData) -> Row {
    let ref_peak = (finest.cmod_at_peak_mm, finest.peak_load_n);
    let m = r.cost.as_ref();
    Row {
        id: r.spec.id(),
        spec: r.spec,
        free_dofs: r.free_dofs,
        steps: r.steps,
        newton_iterations: r.newton_iterations,
        solver: r.solver.clone(),
        status: r.status.clone(),
        peak_load_n: r.peak_load_n,
        cmod_at_peak_mm: r.cmod_at_peak_mm,
        traction_free_mm: r.traction_free_mm,
        peak_load_err: (r.peak_load_n - reference.peak_load_n.value) / reference.peak_load_n.value,
        cmod_at_peak_err: (r.cmod_at_peak_mm - reference.cmod_at_peak_mm.value)
            / reference.cmod_at_peak_mm.value,
        curve_rms: curve_rms(&r.curve, &finest.curve, ref_peak),
        traction_free_err_mm: r.traction_free_mm - reference.traction_free_mm.value,
        profile_rms: None,
        wall_s: m.map(|m| m.wall_s),
        cpu_s: m.map(|m| m.cpu_s).filter(|v| v.is_finite()),
        peak_mem_mb: m.and_then(|m| m.peak_rss_kb).map(|kb| kb as f64 / 1024.0),
        pareto_peak: false,
        pareto_curve: false,
    }
}

/// A row's wall time, NaN when not measured (NaN is never on a front nor recommended).
fn wall(r: &Row) -> f64 {
    r.wall_s.unwrap_or(f64::NAN)
}

/// Mark the rows on the Pareto front of (wall time, |peak load error|) and on that of (wall
/// time, curve RMS). The run that *is* a reference has zero error by construction: it stays
/// off the front (for the peak, only when the peak reference is that run, not Richardson's).
fn mark_pareto_fronts(rows: &mut [Row], reference: &Reference) {
    let curve_ref = reference.curve_run.as_str();
    let peak_ref = (reference.peak_load_n.method != "richardson").then_some(curve_ref);
    for i in pareto_front(rows, peak_ref, |r| r.peak_load_err.abs()) {
        rows[i].pareto_peak = true;
    }
    for i in pareto_front(rows, Some(curve_ref), |r| r.curve_rms.unwrap_or(f64::NAN)) {
        rows[i].pareto_curve = true;
    }
}

/// Indices of the rows on the [`front`] of (wall time, `error`), the row with id `excluded`
/// left off.
fn pareto_front(rows: &[Row], excluded: Option<&str>, error: impl Fn(&Row) -> f64) -> Vec<usize> {
    let points: Vec<(f64, f64)> = rows
        .iter()
        .map(|r| {
            if Some(r.id.as_str()) == excluded {
                (f64::NAN, f64::NAN)
            } else {
                (wall(r), error(r))
            }
        })
        .collect();
    front(&points)
}

/// The [`cheapest`] run within `target` for peak load and curve RMS together, then for each
/// alone (a run without a curve RMS never meets a curve criterion).
fn recommendations(rows: &[Row], target: f64) -> Vec<Recommendation> {
    let cand = |f: &dyn Fn(&Row) -> Vec<f64>| -> Vec<(String, f64, Vec<f64>)> {
        rows.iter().map(|r| (r.id.clone(), wall(r), f(r))).collect()
    };
    let rms = |r: &Row| r.curve_rms.unwrap_or(f64::INFINITY);
    vec![
        cheapest(
            "peak load and post-peak curve RMS",
            target,
            &cand(&|r| vec![r.peak_load_err, rms(r)]),
        ),
        cheapest("peak load", target, &cand(&|r| vec![r.peak_load_err])),
        cheapest("post-peak curve RMS", target, &cand(&|r| vec![rms(r)])),
    ]
}

/// How the reference, the curve RMS, the profile RMS and the costs were obtained.
fn notes(reference: &Reference) -> Vec<String> {
    vec![
        format!(
            "reference: Richardson extrapolation over h_min = {:?} mm of series {} (three finest sizes); order outside (0.5, 4) or non-monotone values fall back to the finest run",
            reference.h_min_mm, reference.series
        ),
        format!(
            "curve RMS: against the finest reference run {}, over the common CMOD range from the reference peak on, {} points, relative to the reference peak load",
            reference.curve_run,
            super::metrics::CURVE_SAMPLES
        ),
        "profile_rms: empty — fpz::post::profiles reads its states from written VTK fields, and the study writes none (vtk_every = 0) so that wall time measures the solve".into(),
        "wall_s, cpu_s, peak_mem_mb: of the child process `fpz solve … --threads 1` (wait4 rusage); runs in parallel share the machine".into(),
    ]
}

fn opt(v: Option<f64>, prec: usize) -> String {
    v.map_or(String::new(), |v| format!("{v:.prec$e}"))
}

/// `study.csv`.
pub fn csv(t: &Table) -> String {
    let mut s = String::from(
        "id,element,integration,step_factor,h_min_mm,free_dofs,steps,newton_iterations,solver,peak_load_N,cmod_at_peak_mm,traction_free_mm,peak_load_err,cmod_at_peak_err,curve_rms,traction_free_err_mm,profile_rms,wall_s,cpu_s,peak_mem_MB,pareto_peak,pareto_curve,status\n",
    );
    for r in &t.rows {
        let _ = writeln!(
            s,
            "{},{},{},{},{},{},{},{},{},{:.9e},{:.9e},{:.6e},{:.6e},{:.6e},{},{:.6e},{},{},{},{},{},{},\"{}\"",
            r.id,
            r.spec.series.element.name(),
            r.spec.series.integration.name(),
            r.spec.series.step_factor,
            r.spec.h_min,
            r.free_dofs,
            r.steps,
            r.newton_iterations,
            r.solver,
            r.peak_load_n,
            r.cmod_at_peak_mm,
            r.traction_free_mm,
            r.peak_load_err,
            r.cmod_at_peak_err,
            opt(r.curve_rms, 6),
            r.traction_free_err_mm,
            opt(r.profile_rms, 6),
            opt(r.wall_s, 4),
            opt(r.cpu_s, 4),
            r.peak_mem_mb.map_or(String::new(), |v| format!("{v:.1}")),
            r.pareto_peak,
            r.pareto_curve,
            r.status.replace('"', "'"),
        );
    }
    s
}

/// Write `study.csv`, `study.json` and `study.svg` into `out` (atomically).
pub fn write(out: &Path, t: &Table) -> Result<()> {
    std::fs::create_dir_all(out).map_err(|e| Error::io(out, e))?;
    write_atomic(&out.join("study.csv"), csv(t).as_bytes())?;
    let j = json!({ "reference": t.reference, "runs": t.rows,
                    "recommendations": t.recommendations, "notes": t.notes });
    let text = serde_json::to_string_pretty(&j).expect("table serializes");
    write_atomic(&out.join("study.json"), text.as_bytes())?;
    write_atomic(&out.join("study.svg"), super::plot::svg(t).as_bytes())
}
