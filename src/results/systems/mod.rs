//! `fpz systems`: three systems of one specimen side by side — a cohesive FE run, a bonded
//! particle model (BPM) run and DIC data — and each one's answer to the seed's question: is
//! there a cohesionless (traction-free) crack at peak, and how sure is it.
//!
//! 1. The inputs ([`inputs`]): each run's states are picked on its own curve by load fraction
//!    of its own peak (default 0.9pre → peak, as `fpz compare`); the DIC source is a table
//!    (an increment) or two (`A,B`: the states, whose B − A is the increment and whose B gives
//!    the opening), read into the model frame as `fpz compare` reads it.
//! 2. Per line ([`lines`]): the jump of Δu_x across the crack with its standard error, the
//!    opening at the later state and the Lin et al. class (elastic / softening / cohesionless,
//!    [`crate::results::compare`]) of every system, each classed with its own law (FE: the
//!    cohesive law's δ_0 = f_t/K_n and δ_c; BPM: the normal bond's opening at its strength and
//!    its critical opening; DIC: against both), and RMS(FE − DIC), RMS(BPM − DIC) at the DIC
//!    points.
//! 3. The verdicts ([`verdict`]): FE from its exact crack state at the peak step; the BPM and
//!    DIC from the opening δ ± s at the lowest line against δ_c, z = (δ − δ_c)/s (the BPM's
//!    exact broken-bond state reported beside it; DIC judged against both δ_c).
//! 4. The page ([`page`]): the panels ([`panels`]) of Δu_x along each line with the three
//!    systems, the load–CMOD curves, the tables of the metrics, the crack states and the
//!    verdicts; `OUT/comparison.json` holds the numbers.
//!
//! Nothing is written unless every input reads and every number is formed.

pub mod bpm_at_points;
pub mod inputs;
pub mod lines;
pub mod page;
pub mod panels;
pub mod verdict;

use std::path::{Path, PathBuf};

use serde_json::{json, Value};

use crate::atomic_file::write_atomic;
use crate::error::{Error, Result};
use crate::results::compare::source::{compare_source, Model};
use crate::results::compare::CompareOptions;
use crate::results::field_sampler::Sampler;
use crate::results::measured::ImportOptions;
use crate::results::particle_run::DEFAULT_LINES;
use crate::results::run_dir::RunDir;
use inputs::Inputs;
use lines::{line_metrics, LineData, LineInputs};

/// Options of `fpz systems`.
#[derive(Clone, Debug)]
pub struct SystemsOptions {
    pub fe: PathBuf,
    pub bpm: PathBuf,
    /// `[LABEL=]FILE` (an increment) or `[LABEL=]A,B` (two states).
    pub dic: String,
    /// DIC's load–CMOD record (CSV with `load_N`, `cmod_mm`).
    pub dic_curve: Option<PathBuf>,
    pub from: String,
    pub to: String,
    /// Line heights (mm; empty: [`DEFAULT_LINES`]).
    pub lines: Vec<f64>,
    pub import: ImportOptions,
    /// Remove the least-squares rigid motion of DIC − FE and of DIC − BPM.
    pub rigid: bool,
    /// Half-height of a line's band of DIC points (None: half the DIC row spacing).
    pub line_tol: Option<f64>,
    /// The DIC jump band (mm); the BPM's is max(this, 3 bins).
    pub jump_band: f64,
    pub xrange: Option<(f64, f64)>,
}

/// `fpz systems`: writes `OUT/comparison.json` and `OUT/report.html`; returns the JSON.
pub fn run_systems(o: &SystemsOptions, out: &Path) -> Result<Value> {
    if !(o.jump_band.is_finite() && o.jump_band > 0.0) {
        return Err(Error::input("--jump-band: must be a positive length (mm)"));
    }
    let lines = if o.lines.is_empty() {
        DEFAULT_LINES.to_vec()
    } else {
        o.lines.clone()
    };
    let co = CompareOptions {
        from: o.from.clone(),
        to: o.to.clone(),
        sources: Vec::new(),
        import: o.import.clone(),
        rigid: o.rigid,
        lines: Some(lines.clone()),
        line_tol: o.line_tol,
        jump_band: o.jump_band,
        xrange: o.xrange,
    };
    let inp = inputs::open(o, &co)?;
    let sampler = Sampler::new(&inp.fe.inc.field_b.mesh)?;
    let (xc, plus_sign) = sampler.interface.unwrap_or((0.0, 1.0));
    let model = Model {
        sampler: &sampler,
        inc: &inp.fe.inc,
        xc,
        plus_sign,
        delta_0: inp.fe.delta_0,
        delta_c: inp.fe.delta_c,
    };
    let (fe_vs_dic, _) = compare_source(&model, &co, 0, &inp.dic)?;
    let bpm_band = o.jump_band.max(3.0 * inp.bpm.binned.binning.bin_mm);
    let li = LineInputs {
        model: &model,
        bpm: &inp.bpm,
        dic: &inp.dic,
        co: &co,
        bpm_band,
    };
    let (line_data, bpm_rigid) = line_metrics(&li, &fe_vs_dic)?;
    let line_reports: Vec<Value> = line_data.iter().map(|l| l.report.clone()).collect();
    let report = json!({
        "fe_run": o.fe.display().to_string(),
        "bpm_run": o.bpm.display().to_string(),
        "lines_mm": lines,
        "jump_band_mm": { "DIC": o.jump_band, "BPM": bpm_band },
        "systems": {
            "FE": fe_system(&inp, &line_data)?,
            "BPM": bpm_system(&inp, &line_data)?,
            "DIC": dic_system(&inp, &fe_vs_dic, &line_data),
        },
        "lines": line_reports,
        "rigid_motion": {
            "removed": o.rigid,
            "dic_minus_fe": fe_vs_dic["rigid_motion"],
            "dic_minus_bpm": bpm_rigid,
        },
        "definitions": definitions(),
    });
    let html = page::html(&report, &inp, (&sampler, &line_data), o.xrange);
    let mut text = serde_json::to_string_pretty(&report).expect("json");
    text.push('\n');
    std::fs::create_dir_all(out).map_err(|e| Error::io(out, e))?;
    write_atomic(&out.join("comparison.json"), text.as_bytes())?;
    write_atomic(&out.join("report.html"), html.as_bytes())?;
    Ok(report)
}

/// What the keys of `comparison.json` mean.
fn definitions() -> Value {
    json!({
        "states": "each run's from/to states picked on its own curve by load fraction of its own peak; DIC's are its files (A,B) or its one increment",
        "jump": "Δu_x(right) − Δu_x(left) across the crack between the two states; FE exact at the centre line (s = 0); BPM and DIC: straight-line fits of each side over 0 < |x − x_s| ≤ the jump band extrapolated to the split x_s (jump_x_mm), s from the fits' residuals",
        "opening": "the same jump of the later state's total displacement (DIC with one increment file: the jump of the increment, a lower bound)",
        "class": "elastic: δ ≤ max(δ_0, 3 s); softening: δ_0 < δ < δ_c; cohesionless: δ ≥ δ_c; FE against its cohesive law, BPM against its normal bond, DIC against both",
        "fe_minus_dic": "DIC (rigid motion removed if asked) − FE increment sampled at the DIC points inside the FE mesh: RMS and largest |difference| of Δu_x, Δu_y (mm)",
        "bpm_minus_dic": "DIC − the BPM's binned profile of the line interpolated at the same DIC points (within each half; up to one bin beyond the end bins)",
        "verdict": "FE: the exact crack state at the peak step (traction-free length > 0). BPM, DIC: the opening δ ± s at the lowest line against δ_c, cohesionless if δ ≥ δ_c, z = (δ − δ_c)/s, sure if |z| ≥ 3",
    })
}

/// `summary.json` `peak` of a run: load, CMOD and the crack state at the peak step.
fn peak_of(run: &RunDir, flag: &str) -> Result<Value> {
    let p = run
        .summary
        .get("peak")
        .filter(|p| p.is_object())
        .ok_or_else(|| {
            Error::input(format!(
                "{flag} {}: summary.json has no `peak` record",
                run.path.display()
            ))
        })?;
    Ok(json!({
        "load_N": p["load_N"],
        "cmod_mm": p["cmod_mm"],
        "step": p["step"],
        "traction_free_length_mm": p["traction_free_length_mm"],
        "process_zone_length_mm": p["process_zone_length_mm"],
        "cohesionless_crack": p["cohesionless_crack"],
    }))
}

/// The lowest line with an opening of `system`: (y, δ, s, whether s is estimable — at least
/// [`MIN_SIDE_POINTS`] points on each side of the opening's split within the jump band; a model's
/// exact opening has no band and counts as estimable, s = 0).
fn lowest(lines: &[LineData], system: &str) -> Option<(f64, f64, f64, bool)> {
    lines
        .iter()
        .filter_map(|l| {
            let r = &l.report[system];
            let d = r["opening_mm"].as_f64()?;
            let s = r["opening_std_error_mm"].as_f64().unwrap_or(0.0);
            let estimable = match r["opening_band_points"].as_array() {
                Some(n) => n.iter().all(|c| c.as_u64() >= Some(MIN_SIDE_POINTS)),
                None => true,
            };
            Some((l.y, d, s, estimable))
        })
        .min_by(|a, b| a.0.total_cmp(&b.0))
}

/// Points per side a straight-line fit needs for its residual variance (n − 2 ≥ 1).
pub const MIN_SIDE_POINTS: u64 = 3;

/// The verdict of an opening at the lowest line, or null with the reason.
fn measured_verdict(
    what: &str,
    low: Option<(f64, f64, f64, bool)>,
    delta_c: f64,
    lb: bool,
) -> Value {
    match low {
        Some((y, d, s, true)) => json!(verdict::from_opening(what, y, d, s, delta_c, lb)),
        Some((y, d, _, false)) => json!(verdict::not_estimable(what, y, d, delta_c)),
        None => {
            json!({ "cohesionless": null, "wording": format!("{what}: no opening on any line") })
        }
    }
}

fn fe_system(inp: &Inputs, lines: &[LineData]) -> Result<Value> {
    let fe = &inp.fe;
    let peak = peak_of(&fe.run, "--fe")?;
    let f = |k: &str| peak[k].as_f64().unwrap_or(0.0);
    let low = lowest(lines, "FE").map(|l| (l.0, l.1));
    let v = verdict::from_model_state(
        "FE",
        f("traction_free_length_mm"),
        f("process_zone_length_mm"),
        low,
        fe.delta_c,
    );
    Ok(json!({
        "run": fe.run.path.display().to_string(),
        "from": fe.from,
        "to": fe.to,
        "peak": peak,
        "delta_0_mm": fe.delta_0,
        "delta_c_mm": fe.delta_c,
        "delta_c_source": "the FE cohesive law (summary.json law.critical_opening_mm)",
        "verdict": v,
    }))
}

fn bpm_system(inp: &Inputs, lines: &[LineData]) -> Result<Value> {
    let bpm = &inp.bpm;
    let peak = peak_of(&bpm.run, "--bpm")?;
    let f = |k: &str| peak[k].as_f64().unwrap_or(0.0);
    let low = lowest(lines, "BPM");
    let state = verdict::from_model_state(
        "BPM bonds",
        f("traction_free_length_mm"),
        f("process_zone_length_mm"),
        low.map(|l| (l.0, l.1)),
        bpm.delta_c,
    );
    Ok(json!({
        "run": bpm.run.path.display().to_string(),
        "from": bpm.binned.from,
        "to": bpm.binned.to,
        "peak": peak,
        "binning": bpm.binned.binning,
        "delta_0_mm": bpm.delta_0,
        "delta_c_mm": bpm.delta_c,
        "delta_c_source": "the BPM normal bond's critical opening (summary.json law.critical_opening_mm)",
        "verdict": measured_verdict("BPM against its bond's δ_c", low, bpm.delta_c, false),
        "model_state": state,
    }))
}

fn dic_system(inp: &Inputs, fe_vs_dic: &Value, lines: &[LineData]) -> Value {
    let dic = &inp.dic;
    let low = lowest(lines, "DIC");
    let lb = dic.total_b.is_none();
    let peak = inp.dic_curve.as_ref().and_then(|c| {
        c.iter()
            .max_by(|a, b| a[1].total_cmp(&b[1]))
            .map(|p| json!({ "load_N": p[1], "cmod_mm": p[0] }))
    });
    json!({
        "label": dic.label,
        "files": dic.files,
        "points": dic.xy.len(),
        "unpaired_points": dic.unpaired,
        "points_outside_fe_mesh": fe_vs_dic["points_outside_mesh"],
        "opening_from": if lb { "increment (a lower bound of the opening)" } else { "total displacement of the later state" },
        "peak": peak,
        "delta_c_mm": { "fe_law": inp.fe.delta_c, "bpm_bond": inp.bpm.delta_c },
        "verdict_vs_fe_law": measured_verdict("DIC against the FE law's δ_c", low, inp.fe.delta_c, lb),
        "verdict_vs_bpm_bond": measured_verdict("DIC against the BPM bond's δ_c", low, inp.bpm.delta_c, lb),
    })
}
