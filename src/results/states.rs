//! The states of a finished run a user names — `zero` (u = 0), `peak`, `<f>pre` / `<f>post`
//! (the step with fields whose load is closest to f × the peak load on the branch before /
//! after the peak step, the peak step included), `step:N`, and `final` (the last step with
//! fields; for a linear run its one solution) — and the increment Δu = u(B) − u(A) between two
//! of them.
//!
//! The peak load of `<f>pre` / `<f>post` and of `fraction_of_peak` is the peak between steps
//! ([`RunDir::interpolated_peak`]: the vertex of the parabola through the peak row and its
//! neighbours, the peak step's load where the curve gives none), not the peak step's load, so
//! that f × peak depends less on where the steps fell; the peak step's `fraction_of_peak` is
//! then at most 1 (below 1 where the parabola was used). The chosen state itself is always a stored step, and its load is that
//! step's: no field is interpolated between steps.

use std::path::PathBuf;

use crate::error::{Error, Result};
use crate::results::run_dir::{CurveRow, RunDir};
use crate::results::step_field::StepField;

/// How a state of the run is named on the command line.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum StateSpec {
    Zero,
    Peak,
    Final,
    /// Fraction of the peak load before the peak.
    Pre(f64),
    /// Fraction of the peak load after the peak.
    Post(f64),
    Step(usize),
}

impl std::str::FromStr for StateSpec {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        let t = s.trim().to_ascii_lowercase();
        let bad = || {
            Error::input(format!(
                "state `{s}`: expected zero, peak, final, <fraction>pre, <fraction>post or step:N \
                 (e.g. 0.9pre, 0.8post, step:12)"
            ))
        };
        let frac = |f: &str| {
            f.parse::<f64>()
                .ok()
                .filter(|v| v.is_finite() && *v >= 0.0 && *v <= 1.0)
                .ok_or_else(bad)
        };
        Ok(match t.as_str() {
            "zero" | "0" => StateSpec::Zero,
            "peak" => StateSpec::Peak,
            "final" | "last" => StateSpec::Final,
            _ => {
                if let Some(n) = t.strip_prefix("step:") {
                    StateSpec::Step(n.parse().map_err(|_| bad())?)
                } else if let Some(f) = t.strip_suffix("pre") {
                    StateSpec::Pre(frac(f)?)
                } else if let Some(f) = t.strip_suffix("post") {
                    StateSpec::Post(frac(f)?)
                } else {
                    return Err(bad());
                }
            }
        })
    }
}

/// The state a [`StateSpec`] picked.
#[derive(Clone, Debug, serde::Serialize)]
pub struct ChosenState {
    pub spec: String,
    /// The step (None for `zero` and for a linear run's solution).
    pub step: Option<usize>,
    pub load_n: f64,
    /// load / the peak load between steps (None without a curve).
    pub fraction_of_peak: Option<f64>,
    #[serde(skip)]
    pub file: Option<PathBuf>,
}

/// Picks the state `spec` names among the steps of `run` that have fields.
pub fn choose(run: &RunDir, spec: StateSpec, text: &str) -> Result<ChosenState> {
    let zero = ChosenState {
        spec: text.to_string(),
        step: None,
        load_n: 0.0,
        fraction_of_peak: Some(0.0),
        file: None,
    };
    if spec == StateSpec::Zero {
        return Ok(zero);
    }
    if run.curve.is_empty() {
        let Some(f) = &run.linear_field else {
            return Err(Error::input(format!(
                "{}: the run has no curve.csv, cannot choose state `{text}`",
                run.path.display()
            )));
        };
        return match spec {
            StateSpec::Final | StateSpec::Peak => Ok(ChosenState {
                load_n: run
                    .summary
                    .get("load_N")
                    .and_then(|v| v.as_f64())
                    .unwrap_or(0.0),
                fraction_of_peak: None,
                file: Some(f.clone()),
                ..zero
            }),
            _ => Err(Error::input(format!(
                "{}: a linear run has one state (`final`); `{text}` does not exist",
                run.path.display()
            ))),
        };
    }
    let peak = run.peak().expect("curve is not empty").clone();
    let with_fields: Vec<_> = run
        .curve
        .iter()
        .filter(|r| run.step_files.contains_key(&r.step))
        .collect();
    if with_fields.is_empty() {
        return Err(Error::input(format!(
            "{}: no step of curve.csv has a steps/step_*.vtu",
            run.path.display()
        )));
    }
    let closest = |rows: Vec<&&CurveRow>, target: f64| {
        rows.into_iter()
            .min_by(|a, b| {
                (a.load_n.abs() - target)
                    .abs()
                    .total_cmp(&(b.load_n.abs() - target).abs())
            })
            .map(|r| (*r).clone())
    };
    // The peak load the fractions refer to: the peak between steps (≥ the peak step's load).
    let p = run
        .interpolated_peak()
        .map_or(peak.load_n.abs(), |i| i.load_n);
    let row = match spec {
        StateSpec::Zero => unreachable!(),
        StateSpec::Peak => with_fields
            .iter()
            .find(|r| r.step == peak.step)
            .map(|r| (*r).clone()),
        StateSpec::Final => with_fields.last().map(|r| (*r).clone()),
        StateSpec::Step(n) => with_fields
            .iter()
            .find(|r| r.step == n)
            .map(|r| (*r).clone()),
        StateSpec::Pre(f) => closest(
            with_fields.iter().filter(|r| r.step <= peak.step).collect(),
            f * p,
        ),
        StateSpec::Post(f) => closest(
            with_fields.iter().filter(|r| r.step >= peak.step).collect(),
            f * p,
        ),
    };
    let row = row.ok_or_else(|| {
        Error::input(format!(
            "{}: state `{text}`: no such step with fields (steps with fields: {})",
            run.path.display(),
            with_fields
                .iter()
                .map(|r| r.step.to_string())
                .collect::<Vec<_>>()
                .join(", ")
        ))
    })?;
    Ok(ChosenState {
        spec: text.to_string(),
        step: Some(row.step),
        load_n: row.load_n.abs(),
        fraction_of_peak: Some(row.load_n.abs() / p),
        file: run.step_files.get(&row.step).cloned(),
    })
}

/// The increment between two chosen states: the mesh and Δu per node (u(B) − u(A)), and the
/// field of state B itself.
pub struct Increment {
    pub field_b: StepField,
    pub du: Vec<[f64; 2]>,
}

/// Reads the two states and forms Δu = u(B) − u(A). Fails if the meshes differ.
pub fn increment(a: &ChosenState, b: &ChosenState) -> Result<Increment> {
    let read = |c: &ChosenState| c.file.as_deref().map(StepField::read).transpose();
    let (fa, fb) = (read(a)?, read(b)?);
    let Some(fb) = fb.or_else(|| {
        fa.clone().map(|mut f| {
            f.displacement.iter_mut().for_each(|u| *u = [0.0, 0.0]);
            f
        })
    }) else {
        return Err(Error::input("both states are `zero`: no field to sample"));
    };
    let du = match &fa {
        None => fb.displacement.clone(),
        Some(fa) => {
            if fa.mesh.nodes != fb.mesh.nodes {
                return Err(Error::input(format!(
                    "states `{}` and `{}` are on different meshes",
                    a.spec, b.spec
                )));
            }
            fb.displacement
                .iter()
                .zip(&fa.displacement)
                .map(|(ub, ua)| [ub[0] - ua[0], ub[1] - ua[1]])
                .collect()
        }
    };
    Ok(Increment { field_b: fb, du })
}
