//! Incremental displacement profiles between two states of a finished run (the seed's Fig. 2):
//! Δu(x) = u(x; B) − u(x; A) sampled along horizontal lines y = const (and vertical lines
//! x = const), interpolated inside the cell that holds each point (see
//! [`crate::results::field_sampler`]) so the jump across the interface is kept. The states A, B
//! are chosen by [`crate::results::states`].
//!
//! Points exactly on the interface line are sampled twice, once in a cell of each face
//! (`side` = minus / plus); any other point is labelled by the side of the line it lies on.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use crate::atomic_file::write_atomic;
use crate::error::{Error, Result};
use crate::output::chart::{Chart, Mark, Series};
use crate::results::field_sampler::{Sampler, Side};
use crate::results::run_dir::RunDir;
use crate::results::states::{choose, increment, ChosenState};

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
    // A point on the interface gives a minus and a plus row; where the plus face is at −x
    // (s < 0) the pair is put plus first, so a horizontal polyline jumps there in the direction
    // of increasing x. Only the two rows of one point are swapped: each face's rows stay in
    // order along the line.
    if let Some((_, s)) = sampler.interface {
        if s < 0.0 {
            for w in 0..out.len().saturating_sub(1) {
                let (a, b) = (&out[w], &out[w + 1]);
                if a.x == b.x && a.y == b.y && a.side == Side::Minus && b.side == Side::Plus {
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
    if run.is_particle_run() {
        return crate::results::particle_run::run_profile(&run, run_dir, out, o);
    }
    let a = choose(&run, o.from.parse()?, &o.from)?;
    let b = choose(&run, o.to.parse()?, &o.to)?;
    let inc = increment(&a, &b)?;
    let sampler = Sampler::new(&inc.field_b.mesh)?;
    let yrange = o.yrange.unwrap_or_else(|| {
        inc.field_b
            .mesh
            .nodes
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
                (a.min(p[1]), b.max(p[1]))
            })
    });
    let lines = o
        .horizontal
        .iter()
        .map(|&y| Line::Horizontal(y))
        .chain(o.vertical.iter().map(|&x| Line::Vertical(x)));
    let mut files = ProfileFiles::default();
    let mut report_lines = Vec::new();
    let states = states_label(&a, &b);
    for line in lines {
        let (lo, hi) = match line {
            Line::Horizontal(_) => o.xrange,
            Line::Vertical(_) => yrange,
        };
        let pts = sample_line(&sampler, &inc.du, line, lo, hi, o.spacing);
        if pts.is_empty() {
            return Err(Error::input(format!(
                "line {}: no point of it lies inside the mesh",
                line.tag()
            )));
        }
        let tag = line.tag();
        files.add_line(out, line, &pts, &states, None);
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
    files.write(out, report)
}

/// `A (step 2, 900.0 N) → B (step 3, 1000.0 N)`: the two states of a profile, for its figures.
pub(crate) fn states_label(a: &ChosenState, b: &ChosenState) -> String {
    let step = |c: &ChosenState| c.step.map_or("-".into(), |s| s.to_string());
    format!(
        "{} (step {}, {:.1} N) → {} (step {}, {:.1} N)",
        a.spec,
        step(a),
        a.load_n,
        b.spec,
        step(b),
        b.load_n
    )
}

/// The files of `fpz profile`: per line `profile_<tag>.csv` and `profile_<tag>.svg`, all
/// lines' rows in `profiles.csv` (a leading `line` column), and `profile.json`.
#[derive(Default)]
pub(crate) struct ProfileFiles {
    files: Vec<(PathBuf, String)>,
    combined: String,
}

impl ProfileFiles {
    /// Adds the files of one line (in `out`) and its rows of `profiles.csv`; `crack`, a located
    /// jump (x_s, J, s in mm), is drawn on the figure.
    pub(crate) fn add_line(
        &mut self,
        out: &Path,
        line: Line,
        pts: &[ProfilePoint],
        states: &str,
        crack: Option<[f64; 3]>,
    ) {
        let tag = line.tag();
        let all = csv(pts, Some(&tag));
        self.combined.push_str(if self.combined.is_empty() {
            &all
        } else {
            all.split_once('\n').map_or("", |(_, r)| r)
        });
        self.files
            .push((out.join(format!("profile_{tag}.csv")), csv(pts, None)));
        self.files.push((
            out.join(format!("profile_{tag}.svg")),
            figure(line, pts, states, crack),
        ));
    }

    /// Writes the files, `profiles.csv` and `profile.json` into `out`, every file through the
    /// atomic writer; returns the report.
    pub(crate) fn write(
        mut self,
        out: &Path,
        report: serde_json::Value,
    ) -> Result<serde_json::Value> {
        self.files.push((out.join("profiles.csv"), self.combined));
        self.files.push((
            out.join("profile.json"),
            serde_json::to_string_pretty(&report).expect("json"),
        ));
        std::fs::create_dir_all(out).map_err(|e| Error::io(out, e))?;
        for (p, text) in self.files {
            write_atomic(&p, text.as_bytes())?;
        }
        Ok(report)
    }
}

/// The SVG of one line's profile, Δu_x in µm along it; `states` names the two states; a
/// located jump `crack` (x_s, J, s in mm) is a dashed vertical line at x_s over the profile's
/// range.
fn figure(line: Line, pts: &[ProfilePoint], states: &str, crack: Option<[f64; 3]>) -> String {
    let (along, label, axis): (Vec<[f64; 2]>, String, &str) = match line {
        Line::Horizontal(y) => (
            pts.iter().map(|p| [p.x, 1e3 * p.dux]).collect(),
            format!("Δu_x along y = {y} mm"),
            "x (mm)",
        ),
        Line::Vertical(x) => (
            pts.iter().map(|p| [p.y, 1e3 * p.dux]).collect(),
            format!("Δu_x along x = {x} mm"),
            "y (mm)",
        ),
    };
    let mut chart = Chart::new(format!("{label}: {states}"), axis, "Δu_x (µm)");
    chart.series = vertical_series(&line, pts).unwrap_or_else(|| vec![Series::line("fpz", along)]);
    if let Some([x, jump, se]) = crack {
        let (lo, hi) = pts
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
                (a.min(1e3 * p.dux), b.max(1e3 * p.dux))
            });
        chart.series.push(
            Series::line(
                format!(
                    "jump at x = {x:.2} mm: {:.1} ± {:.1} µm",
                    1e3 * jump,
                    1e3 * se
                ),
                [[x, lo], [x, hi]],
            )
            .mark(Mark::DashedLine),
        );
    }
    chart.svg()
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
