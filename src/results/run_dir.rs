//! A finished run directory (what `fpz solve` wrote): the load–CMOD curve, the summary and the
//! list of steps with fields (one step's field: [`crate::results::step_field`]).
//!
//! Layout read here (see `crate::run`):
//! * path-following runs: `curve.csv` (`step, load_N, cmod_mm, …`), `summary.json`,
//!   `steps/step_NNNNN.vtu` (any step may be absent: `output.vtk_every`);
//! * linear runs: `summary.json` and `fields.vtu` (one state, the solution at λ = 1);
//! * bonded particle model runs: `curve.csv`, `summary.json`, `steps/particles_NNNNN.vtu`
//!   (read by [`crate::results::particle_run`]).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use crate::error::{Error, Result};
use crate::post::peak_between_steps::{peak_between_steps, PeakBetweenSteps};

/// One row of `curve.csv`.
#[derive(Clone, Debug, PartialEq)]
pub struct CurveRow {
    pub step: usize,
    pub load_n: f64,
    pub cmod_mm: Option<f64>,
}

/// A finished run: its directory, curve, summary and the steps that have fields.
#[derive(Clone, Debug)]
pub struct RunDir {
    pub path: PathBuf,
    /// Converged steps in order (empty for a linear run).
    pub curve: Vec<CurveRow>,
    pub summary: serde_json::Value,
    /// Step number → its `.vtu` (path-following runs).
    pub step_files: BTreeMap<usize, PathBuf>,
    /// `fields.vtu` of a linear run.
    pub linear_field: Option<PathBuf>,
    /// Step number → its particle `.vtu` (bonded particle model runs).
    pub particle_files: BTreeMap<usize, PathBuf>,
}

impl RunDir {
    /// Opens `path`; fails (naming the file) if `summary.json` is missing or unreadable, or if
    /// the run has neither step fields nor `fields.vtu`.
    pub fn open(path: &Path) -> Result<Self> {
        let summary_path = path.join("summary.json");
        let text = std::fs::read_to_string(&summary_path).map_err(|e| {
            Error::input(format!(
                "{}: not a finished fpz run directory ({}: {e})",
                path.display(),
                summary_path.display()
            ))
        })?;
        let summary: serde_json::Value = serde_json::from_str(&text)
            .map_err(|e| Error::parse(&summary_path, e.line(), format!("not valid JSON: {e}")))?;
        let curve_path = path.join("curve.csv");
        let curve = if curve_path.exists() {
            read_curve(&curve_path)?
        } else {
            Vec::new()
        };
        let mut step_files = BTreeMap::new();
        let mut particle_files = BTreeMap::new();
        let steps = path.join("steps");
        if let Ok(entries) = std::fs::read_dir(&steps) {
            for e in entries.flatten() {
                let name = e.file_name().to_string_lossy().into_owned();
                if let Some(n) = name
                    .strip_prefix("step_")
                    .and_then(|s| s.strip_suffix(".vtu"))
                    .and_then(|s| s.parse::<usize>().ok())
                {
                    step_files.insert(n, e.path());
                } else if let Some(n) = name
                    .strip_prefix("particles_")
                    .and_then(|s| s.strip_suffix(".vtu"))
                    .and_then(|s| s.parse::<usize>().ok())
                {
                    particle_files.insert(n, e.path());
                }
            }
        }
        let linear = path.join("fields.vtu");
        let linear_field = linear.exists().then_some(linear);
        if step_files.is_empty() && linear_field.is_none() && particle_files.is_empty() {
            return Err(Error::input(format!(
                "{}: the run has no displacement fields (no steps/step_*.vtu, no fields.vtu; \
                 was output.vtk_every = 0?)",
                path.display()
            )));
        }
        Ok(RunDir {
            path: path.to_path_buf(),
            curve,
            summary,
            step_files,
            linear_field,
            particle_files,
        })
    }

    /// A bonded particle model run: particle steps and no FE fields.
    pub fn is_particle_run(&self) -> bool {
        self.step_files.is_empty() && self.linear_field.is_none() && !self.particle_files.is_empty()
    }

    /// The peak row of the curve: largest |load|, first one on ties.
    pub fn peak(&self) -> Option<&CurveRow> {
        self.curve
            .iter()
            .fold(None, |best: Option<&CurveRow>, r| match best {
                Some(b) if b.load_n.abs() >= r.load_n.abs() => Some(b),
                _ => Some(r),
            })
    }

    /// The peak between the curve's steps ([`crate::post::peak_between_steps`]): the vertex
    /// of the parabola through the peak row and its neighbours (CMOD the path parameter), or
    /// the peak row where there is none. From `curve.csv`, it is the summary's
    /// `peak.interpolated` to the table's ten digits.
    pub fn interpolated_peak(&self) -> Option<PeakBetweenSteps> {
        let peak = self.peak()?.step;
        let k = self.curve.iter().position(|r| r.step == peak)?;
        let rows: Vec<(f64, f64)> = (self.curve.iter())
            .map(|r| (r.cmod_mm.unwrap_or(f64::NAN), r.load_n.abs()))
            .collect();
        peak_between_steps(&rows, k)
    }

    /// The law's critical opening δ_c, tensile strength f_t and penalty K_n from `summary.json`
    /// (path-following runs), in mm, MPa, MPa/mm.
    pub fn law(&self) -> Option<(f64, f64, f64)> {
        let l = self.summary.get("law")?;
        Some((
            l.get("critical_opening_mm")?.as_f64()?,
            l.get("strength_MPa")?.as_f64()?,
            l.get("penalty_MPa_per_mm")?.as_f64()?,
        ))
    }
}

/// Reads `curve.csv` (header with at least `step` and `load_N`; `cmod_mm` optional).
pub fn read_curve(path: &Path) -> Result<Vec<CurveRow>> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    let mut lines = text.lines();
    let header: Vec<&str> = lines
        .next()
        .ok_or_else(|| Error::parse(path, 1, "empty file, expected a header"))?
        .split(',')
        .map(str::trim)
        .collect();
    let col = |name: &str| header.iter().position(|h| *h == name);
    let (Some(cs), Some(cl)) = (col("step"), col("load_N")) else {
        return Err(Error::parse(
            path,
            1,
            "header lacks the columns `step` and `load_N`",
        ));
    };
    let cc = col("cmod_mm");
    let mut rows = Vec::new();
    for (i, line) in lines.enumerate() {
        let ln = i + 2;
        if line.trim().is_empty() {
            continue;
        }
        let f: Vec<&str> = line.split(',').map(str::trim).collect();
        let get = |c: usize| {
            f.get(c)
                .copied()
                .ok_or_else(|| Error::parse(path, ln, format!("missing column {}", c + 1)))
        };
        let step = get(cs)?
            .parse::<usize>()
            .map_err(|_| Error::parse(path, ln, format!("column {}: not a step number", cs + 1)))?;
        let load_n = get(cl)?
            .parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or_else(|| Error::parse(path, ln, format!("column {}: not a load", cl + 1)))?;
        let cmod_mm = cc
            .and_then(|c| f.get(c))
            .and_then(|s| s.parse::<f64>().ok());
        rows.push(CurveRow {
            step,
            load_n,
            cmod_mm,
        });
    }
    Ok(rows)
}
