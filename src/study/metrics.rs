//! What a study reads from one run directory (`summary.json`, `curve.csv`, `measure.json`)
//! and the errors of a run against the reference.
//!
//! Errors (the reference: Richardson estimates of peak load, CMOD at peak and traction-free
//! length at peak over the reference series; the reference curve is the finest run of the
//! reference series, since a whole curve has no pointwise extrapolation at equal CMOD):
//! - peak load, CMOD at peak: (value − ref)/ref, signed, relative;
//! - post-peak curve: RMS over N equally spaced CMOD values c ∈ [c_peak,ref, min(c_end,run,
//!   c_end,ref)] of (P_run(c) − P_ref(c)), both curves linearly interpolated in CMOD, divided by
//!   the reference peak load;
//! - traction-free length at peak: value − ref in mm (absolute: the CN5-1 answer is 0).

use super::execute::{ChildCost, COST_FILE};
use super::ladder::RunSpec;
use super::scene_edit::id_from_title;
use crate::error::{Error, Result};
use serde_json::Value;
use std::path::{Path, PathBuf};

/// Points of the post-peak RMS.
pub const CURVE_SAMPLES: usize = 200;

/// One finished run as read back from its directory.
#[derive(Clone, Debug)]
pub struct RunData {
    pub spec: RunSpec,
    pub dir: PathBuf,
    pub free_dofs: u64,
    pub steps: u64,
    pub newton_iterations: u64,
    pub solver: String,
    pub status: String,
    pub peak_load_n: f64,
    pub cmod_at_peak_mm: f64,
    pub traction_free_mm: f64,
    /// (CMOD mm, load N) per converged step.
    pub curve: Vec<(f64, f64)>,
    pub cost: Option<ChildCost>,
}

fn num(v: &Value, path: &[&str]) -> Option<f64> {
    let mut v = v;
    for k in path {
        v = v.get(k)?;
    }
    v.as_f64()
}

/// Read a run directory; `Ok(None)` when it holds no study run (no summary, or an untagged
/// title).
pub fn read_run(dir: &Path) -> Result<Option<RunData>> {
    let sp = dir.join("summary.json");
    if !sp.is_file() {
        return Ok(None);
    }
    let text = std::fs::read_to_string(&sp).map_err(|e| Error::io(&sp, e))?;
    let s: Value =
        serde_json::from_str(&text).map_err(|e| Error::parse(&sp, e.line(), e.to_string()))?;
    let title = s.get("title").and_then(Value::as_str).unwrap_or("");
    let Some(spec) = id_from_title(title).and_then(RunSpec::parse_id) else {
        return Ok(None);
    };
    let bad = |what: &str| Error::input(format!("{}: no {what}", sp.display()));
    let peak_load_n = num(&s, &["peak", "load_N"]).ok_or_else(|| bad("peak.load_N"))?;
    let cmod_at_peak_mm = num(&s, &["peak", "cmod_mm"]).ok_or_else(|| bad("peak.cmod_mm"))?;
    let traction_free_mm = num(&s, &["peak", "traction_free_length_mm"]).unwrap_or(f64::NAN);
    let cp = dir.join("curve.csv");
    let ctext = std::fs::read_to_string(&cp).map_err(|e| Error::io(&cp, e))?;
    let mut curve = Vec::new();
    for (n, line) in ctext.lines().enumerate().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        let (Some(p), Some(c)) = (f.get(1), f.get(2)) else {
            return Err(Error::parse(&cp, n + 1, "expected step,load_N,cmod_mm,…"));
        };
        let (Ok(p), Ok(c)) = (p.parse::<f64>(), c.parse::<f64>()) else {
            return Err(Error::parse(
                &cp,
                n + 1,
                "load_N and cmod_mm must be numbers",
            ));
        };
        curve.push((c, p.abs()));
    }
    let mp = dir.join(COST_FILE);
    let cost = if mp.is_file() {
        let t = std::fs::read_to_string(&mp).map_err(|e| Error::io(&mp, e))?;
        Some(serde_json::from_str(&t).map_err(|e| Error::parse(&mp, e.line(), e.to_string()))?)
    } else {
        None
    };
    let u = |p: &[&str]| num(&s, p).unwrap_or(0.0) as u64;
    Ok(Some(RunData {
        spec,
        dir: dir.to_path_buf(),
        free_dofs: u(&["mesh", "free_dofs"]),
        steps: u(&["solver", "steps"]),
        newton_iterations: u(&["solver", "newton_iterations"]),
        solver: s["solver"]["kind"].as_str().unwrap_or("").to_string(),
        status: s["status"].as_str().unwrap_or("").to_string(),
        peak_load_n,
        cmod_at_peak_mm,
        traction_free_mm,
        curve,
        cost,
    }))
}

/// Linear interpolation of a curve sorted by increasing CMOD (clamped at the ends).
pub fn interpolate(curve: &[(f64, f64)], c: f64) -> f64 {
    let k = curve.partition_point(|p| p.0 < c);
    if k == 0 {
        return curve[0].1;
    }
    if k == curve.len() {
        return curve[k - 1].1;
    }
    let (a, b) = (curve[k - 1], curve[k]);
    if b.0 == a.0 {
        return b.1;
    }
    a.1 + (b.1 - a.1) * (c - a.0) / (b.0 - a.0)
}

/// The curve with CMOD made strictly increasing (a CMOD-controlled curve already is; a
/// repeated CMOD keeps its last load).
fn monotone(curve: &[(f64, f64)]) -> Vec<(f64, f64)> {
    let mut v: Vec<(f64, f64)> = Vec::with_capacity(curve.len());
    for &p in curve {
        match v.last() {
            Some(l) if p.0 <= l.0 => {
                if p.0 == l.0 {
                    *v.last_mut().expect("non-empty") = p;
                }
            }
            _ => v.push(p),
        }
    }
    v
}

/// Post-peak RMS of P_run − P_ref over the common CMOD range from the reference peak on,
/// relative to the reference peak load. None when the ranges do not overlap.
pub fn curve_rms(
    run: &[(f64, f64)],
    reference: &[(f64, f64)],
    ref_peak: (f64, f64),
) -> Option<f64> {
    let (a, b) = (monotone(run), monotone(reference));
    let (&ra, &rb) = (a.last()?, b.last()?);
    let lo = ref_peak.0.max(a[0].0).max(b[0].0);
    let hi = ra.0.min(rb.0);
    if hi.partial_cmp(&lo) != Some(std::cmp::Ordering::Greater) {
        return None;
    }
    let n = CURVE_SAMPLES;
    let sum: f64 = (0..n)
        .map(|i| {
            let c = lo + (hi - lo) * i as f64 / (n - 1) as f64;
            let d = interpolate(&a, c) - interpolate(&b, c);
            d * d
        })
        .sum();
    Some((sum / n as f64).sqrt() / ref_peak.1)
}
