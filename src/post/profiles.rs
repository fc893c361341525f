//! Incremental displacement profiles between two states of a finished run (the seed's Fig. 2):
//! Δu(x) = u(x; B) − u(x; A) sampled along horizontal lines y = const (and vertical lines
//! x = const), interpolated inside the cell that holds each point (see
//! [`crate::post::field_sampler`]) so the jump across the interface is kept.
//!
//! States: `zero` (u = 0), `peak`, `<f>pre` / `<f>post` (the step with fields whose load is
//! closest to f × peak load on the branch before / after the peak, peak included), `step:N`, and
//! `final` (the last step with fields; for a linear run its one solution). No interpolation
//! between steps: the chosen step and its load are reported.
//!
//! Points exactly on the interface line are sampled twice, once in a cell of each face
//! (`side` = minus / plus); any other point is labelled by the side of the line it lies on.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use crate::error::{Error, Result};
use crate::output::atomic::write_atomic;
use crate::output::chart::{Chart, Series};
use crate::post::field_sampler::{Sampler, Side};
use crate::post::run_dir::{RunDir, StepField};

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
    /// load / peak load (None without a curve).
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
    let closest = |rows: Vec<&&crate::post::run_dir::CurveRow>, target: f64| {
        rows.into_iter()
            .min_by(|a, b| {
                (a.load_n.abs() - target)
                    .abs()
                    .total_cmp(&(b.load_n.abs() - target).abs())
            })
            .map(|r| (*r).clone())
    };
    let p = peak.load_n.abs();
    let row = match spec {
        StateSpec::Zero => unreachable!(),
        StateSpec::Peak => closest(with_fields.iter().collect(), p).filter(|r| r.step == peak.step),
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

/// A sampling line.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub enum Line {
    /// y = const, x over a range.
    Horizontal(f64),
    /// x = const, y over a range.
    Vertical(f64),
}

impl Line {
    /// `y3.9` / `x0`: the tag in file names.
    pub fn tag(&self) -> String {
        match self {
            Line::Horizontal(y) => format!("y{y}"),
            Line::Vertical(x) => format!("x{x}"),
        }
    }
}

/// Parses `y=3.9,8.7` (or `x=…`, or bare numbers for the axis `axis`) into values.
pub fn parse_values(text: &str, axis: char) -> Result<Vec<f64>> {
    let body = text
        .trim()
        .strip_prefix(&format!("{axis}="))
        .unwrap_or(text.trim());
    body.split(',')
        .map(|v| {
            v.trim()
                .parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| {
                    Error::input(format!(
                        "`{text}`: `{v}` is not a number (expected {axis}=a,b,…)"
                    ))
                })
        })
        .collect()
}

/// One sample of a profile.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct ProfilePoint {
    pub x: f64,
    pub y: f64,
    pub dux: f64,
    pub duy: f64,
    pub side: Side,
}

/// Samples Δu along `line` over [lo, hi] every `spacing` mm (the interface line is added for
/// horizontal lines crossing it). Points outside the mesh (the notch) are skipped.
pub fn sample_line(
    sampler: &Sampler,
    du: &[[f64; 2]],
    line: Line,
    lo: f64,
    hi: f64,
    spacing: f64,
) -> Vec<ProfilePoint> {
    let n = ((hi - lo) / spacing + 1e-9).floor() as usize;
    let mut ts: Vec<f64> = (0..=n).map(|k| lo + k as f64 * spacing).collect();
    if let (Line::Horizontal(_), Some((xc, _))) = (line, sampler.interface) {
        if xc >= lo && xc <= hi && !ts.iter().any(|&t| sampler.on_interface(t)) {
            ts.push(xc);
            ts.sort_by(f64::total_cmp);
        }
    }
    let mut out = Vec::new();
    for t in ts {
        let p = match line {
            Line::Horizontal(y) => [t, y],
            Line::Vertical(x) => [x, t],
        };
        let sides: Vec<Side> = if sampler.interface.is_none() {
            vec![Side::None]
        } else if sampler.on_interface(p[0]) {
            vec![Side::Minus, Side::Plus]
        } else {
            vec![sampler.side_of(p[0])]
        };
        for side in sides {
            let cell_side = if sampler.interface.is_none() {
                Side::None
            } else {
                side
            };
            if let Some(v) = sampler.sample(du, p, cell_side) {
                out.push(ProfilePoint {
                    x: p[0],
                    y: p[1],
                    dux: v[0],
                    duy: v[1],
                    side,
                });
            }
        }
    }
    // Minus before plus at the interface along a horizontal line, so the polyline jumps there
    // in the direction of increasing x.
    if let Some((_, s)) = sampler.interface {
        if s < 0.0 {
            for w in 0..out.len().saturating_sub(1) {
                if out[w].x == out[w + 1].x && out[w].side == Side::Minus {
                    out.swap(w, w + 1);
                }
            }
        }
    }
    out
}

/// CSV text `x_mm,y_mm,dux_mm,duy_mm,side` (with a leading `line` column if `line` is given).
pub fn csv(points: &[ProfilePoint], line: Option<&str>) -> String {
    let mut s = String::new();
    if line.is_some() {
        s.push_str("line,");
    }
    s.push_str("x_mm,y_mm,dux_mm,duy_mm,side\n");
    for p in points {
        if let Some(l) = line {
            let _ = write!(s, "{l},");
        }
        let _ = writeln!(
            s,
            "{:e},{:e},{:e},{:e},{}",
            p.x,
            p.y,
            p.dux,
            p.duy,
            p.side.name()
        );
    }
    s
}

/// Options of `fpz profile`.
pub struct ProfileOptions {
    pub from: String,
    pub to: String,
    pub horizontal: Vec<f64>,
    pub vertical: Vec<f64>,
    /// x range of horizontal lines.
    pub xrange: (f64, f64),
    /// y range of vertical lines (None: the mesh's).
    pub yrange: Option<(f64, f64)>,
    pub spacing: f64,
}

/// `fpz profile`: writes `OUT/profile_<tag>.csv`, `OUT/profile_<tag>.svg` per line,
/// `OUT/profiles.csv` and `OUT/profile.json`; returns the JSON report.
pub fn run_profile(run_dir: &Path, out: &Path, o: &ProfileOptions) -> Result<serde_json::Value> {
    if !(o.spacing.is_finite() && o.spacing > 0.0) {
        return Err(Error::input(format!(
            "--spacing {}: must be a positive length (mm)",
            o.spacing
        )));
    }
    if o.xrange.0.partial_cmp(&o.xrange.1) != Some(std::cmp::Ordering::Less) {
        return Err(Error::input("--xrange: expected lo,hi with lo < hi"));
    }
    let run = RunDir::open(run_dir)?;
    let a = choose(&run, o.from.parse()?, &o.from)?;
    let b = choose(&run, o.to.parse()?, &o.to)?;
    let inc = increment(&a, &b)?;
    let sampler = Sampler::new(&inc.field_b.mesh)?;
    let (ylo, yhi) = o.yrange.unwrap_or_else(|| {
        inc.field_b
            .mesh
            .nodes
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
                (a.min(p[1]), b.max(p[1]))
            })
    });
    let lines: Vec<Line> = o
        .horizontal
        .iter()
        .map(|&y| Line::Horizontal(y))
        .chain(o.vertical.iter().map(|&x| Line::Vertical(x)))
        .collect();
    let mut files: Vec<(PathBuf, String)> = Vec::new();
    let mut combined = String::new();
    let mut report_lines = Vec::new();
    let states = format!(
        "{} (step {}, {:.1} N) → {} (step {}, {:.1} N)",
        a.spec,
        a.step.map_or("-".into(), |s| s.to_string()),
        a.load_n,
        b.spec,
        b.step.map_or("-".into(), |s| s.to_string()),
        b.load_n
    );
    for line in &lines {
        let pts = match *line {
            Line::Horizontal(_) => {
                sample_line(&sampler, &inc.du, *line, o.xrange.0, o.xrange.1, o.spacing)
            }
            Line::Vertical(_) => sample_line(&sampler, &inc.du, *line, ylo, yhi, o.spacing),
        };
        if pts.is_empty() {
            return Err(Error::input(format!(
                "line {}: no point of it lies inside the mesh",
                line.tag()
            )));
        }
        let tag = line.tag();
        let body = csv(&pts, None);
        let all = csv(&pts, Some(&tag));
        combined.push_str(if combined.is_empty() {
            &all
        } else {
            all.split_once('\n').map_or("", |(_, r)| r)
        });
        files.push((out.join(format!("profile_{tag}.csv")), body));
        let (xs, label): (Vec<[f64; 2]>, String) = match line {
            Line::Horizontal(y) => (
                pts.iter().map(|p| [p.x, 1e3 * p.dux]).collect(),
                format!("Δu_x along y = {y} mm"),
            ),
            Line::Vertical(x) => (
                pts.iter().map(|p| [p.y, 1e3 * p.dux]).collect(),
                format!("Δu_x along x = {x} mm"),
            ),
        };
        let series = vertical_series(line, &pts).unwrap_or_else(|| vec![Series::line("fpz", xs)]);
        let mut chart = Chart::new(
            format!("{label}: {states}"),
            if matches!(line, Line::Horizontal(_)) {
                "x (mm)"
            } else {
                "y (mm)"
            },
            "Δu_x (µm)",
        );
        chart.series = series;
        let svg = chart.svg();
        files.push((out.join(format!("profile_{tag}.svg")), svg));
        let jump = sampler.interface.and_then(|(_, s)| centre_jump(&pts, s));
        report_lines.push(serde_json::json!({
            "line": line,
            "points": pts.len(),
            "jump_dux_mm": jump,
            "jump_definition": "Δu_x(right face) − Δu_x(left face) at the interface",
            "csv": format!("profile_{tag}.csv"),
            "svg": format!("profile_{tag}.svg"),
        }));
    }
    let report = serde_json::json!({
        "run": run_dir.display().to_string(),
        "from": a,
        "to": b,
        "lines": report_lines,
    });
    files.push((out.join("profiles.csv"), combined));
    files.push((
        out.join("profile.json"),
        serde_json::to_string_pretty(&report).expect("json"),
    ));
    std::fs::create_dir_all(out).map_err(|e| Error::io(out, e))?;
    for (p, text) in files {
        write_atomic(&p, text.as_bytes())?;
    }
    Ok(report)
}

/// On a vertical line on the interface: two series (minus and plus face).
fn vertical_series(line: &Line, pts: &[ProfilePoint]) -> Option<Vec<Series>> {
    let Line::Vertical(_) = line else { return None };
    if !pts.iter().any(|p| p.side == Side::Plus) || !pts.iter().any(|p| p.side == Side::Minus) {
        return None;
    }
    Some(
        [Side::Minus, Side::Plus]
            .iter()
            .map(|&s| {
                Series::line(
                    format!("fpz, {} face", s.name()),
                    pts.iter()
                        .filter(|p| p.side == s)
                        .map(|p| [p.y, 1e3 * p.dux]),
                )
            })
            .collect(),
    )
}

/// The opening increment at the interface point of a profile, if it was sampled twice:
/// Δu_x(right face) − Δu_x(left face), with `plus_sign` the sign of x − x_c on the plus side.
pub fn centre_jump(pts: &[ProfilePoint], plus_sign: f64) -> Option<f64> {
    pts.windows(2).find_map(|w| {
        (w[0].x == w[1].x && w[0].y == w[1].y && w[0].side != w[1].side).then(|| {
            let (m, p) = if w[0].side == Side::Minus {
                (w[0], w[1])
            } else {
                (w[1], w[0])
            };
            plus_sign * (p.dux - m.dux)
        })
    })
}
