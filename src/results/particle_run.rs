//! Profiles and comparisons of a finished bonded particle model (BPM) run: its particle steps
//! (`steps/particles_NNNNN.vtu`, written by [`crate::output::particles_vtu`]) read as a
//! displacement field sampled like DIC data.
//!
//! # States
//!
//! The states are named and picked as for an FE run ([`crate::results::states`]: `peak`,
//! `0.9pre`, `step:N`, … from the run's `curve.csv`, among the steps with a particle file). The
//! increment of a disk is Δu = u(B) − u(A), u = x − x₀ (the file's `displacement`), at its
//! reference centre x₀ = point − displacement.
//!
//! # A line's profile from the disks
//!
//! For the line y = y_L the disks with |y₀ − y_L| ≤ h (band half-width h = r_max, the largest
//! radius of the file) are binned in x₀ with bins of width w = max(2 r_max, spacing), their
//! edges aligned at the centre line x_c = 0, so no bin holds disks of both halves. A bin holds
//! about one disk, so the value at the bin centre (x_k, y_L) is the bin's mean moved to the
//! centre and onto the line with the side's mean gradient:
//!
//!   Δu(x_k, y_L) = ū_k − b (x̄_k − x_k) − g (ȳ_k − y_L),
//!
//! where (b, g) = ∂Δu/∂(x, y) is fitted once per half and line by least squares on the
//! deviations from the bin means, Σ_i [Δu_i − ū_k(i) − b (x_i − x̄_k(i)) − g (y_i − ȳ_k(i))]²
//! (a 2 × 2 system; b = g = 0 if it is singular, i.e. every bin holds one disk). The value is
//! exact for a field affine on each half (a rigid motion of each half, a uniform strain). Vertical
//! lines x = x_L are binned the same way along y (bins from the range's start), each half of
//! the band on its own side of x_c.
//!
//! The jump of Δu_x is taken from the binned points of a horizontal line as for DIC data
//! ([`crate::results::compare::jump`]): straight-line fits of each side over
//! 0 < |x − x_s| ≤ the jump band b, extrapolated to the split x_s, where x_s is where the crack
//! crosses the line — the least-squares split between two bin centres within a window w of the
//! centre line, kept if its step stands out of the noise, else x_c. A particle crack wanders by
//! a disk or two, so its step need not lie on the bin edge at x_c. `fpz profile` uses
//! b = w = max(2 mm, 3 bins); `fpz compare … --measured BPM=RUN` b = w = its `--jump-band`.

use std::collections::BTreeMap;
use std::path::Path;

use crate::error::{Error, Result};
use crate::mesh::vtk::arrays::read_arrays;
use crate::results::compare::jump::{jump_report, located_jump, LocatedJump};
use crate::results::compare::CompareOptions;
use crate::results::field_sampler::Side;
use crate::results::measured::MeasuredField;
use crate::results::profiles::{states_label, Line, ProfileFiles, ProfileOptions, ProfilePoint};
use crate::results::run_dir::RunDir;
use crate::results::states::{choose, ChosenState};

/// The seed's four lines (mm above the bottom face).
pub const DEFAULT_LINES: [f64; 4] = [3.9, 8.7, 15.9, 30.3];

/// The centre line of a BPM beam (mid-span).
const CENTRE_X: f64 = 0.0;

/// The jump of a line's profile, as `profile.json` states it.
const JUMP_DEFINITION: &str = "Δu_x(right) − Δu_x(left) across the crack at x = jump_x_mm: straight-line fits of the binned points of each side over 0 < |x − jump_x_mm| ≤ jump_band_mm, extrapolated to jump_x_mm; jump_x_mm is the least-squares split between bin centres within jump_window_mm of x = 0, kept if its t beats the Bonferroni bound of the candidate splits (jump_scan), else x = 0 (jump_at_centre_*: the jump at x = 0)";

/// One state of a BPM run: the disks' reference centres, displacements, radii and rotations
/// (rad, counter-clockwise; None if the file has no `rotation` array).
#[derive(Clone, Debug)]
pub struct ParticleStep {
    pub reference: Vec<[f64; 2]>,
    pub displacement: Vec<[f64; 2]>,
    pub radius: Vec<f64>,
    pub rotation: Option<Vec<f64>>,
}

impl ParticleStep {
    /// Reads a particle `.vtu`: points (current centres) and the point arrays `displacement`
    /// and `radius` (and `rotation` where present).
    pub fn read(path: &Path) -> Result<Self> {
        let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
        let a = read_arrays(path, &bytes)?;
        let n = a.points.len();
        let array = |name: &str, components: usize| {
            let d = a.point_array(&[name]).ok_or_else(|| {
                Error::input(format!("{}: no point array `{name}`", path.display()))
            })?;
            if d.components < components || d.values.len() != d.components * n {
                return Err(Error::input(format!(
                    "{}: point array `{name}` does not hold {components} value(s) per particle",
                    path.display()
                )));
            }
            Ok(d)
        };
        let d = array("displacement", 2)?;
        let displacement: Vec<[f64; 2]> = d
            .values
            .chunks_exact(d.components)
            .map(|c| [c[0], c[1]])
            .collect();
        let radius = array("radius", 1)?.values.clone();
        let rotation = match a.point_array(&["rotation"]) {
            Some(_) => Some(array("rotation", 1)?.values.clone()),
            None => None,
        };
        let reference = a
            .points
            .iter()
            .zip(&displacement)
            .map(|(x, u)| [x[0] - u[0], x[1] - u[1]])
            .collect();
        Ok(ParticleStep {
            reference,
            displacement,
            radius,
            rotation,
        })
    }

    /// The largest radius (mm).
    pub fn max_radius(&self) -> f64 {
        self.radius.iter().fold(0.0, |m, &r| m.max(r))
    }
}

/// The particle states of `run` picked as an FE run's steps are.
pub fn choose_state(run: &RunDir, text: &str) -> Result<ChosenState> {
    let view = RunDir {
        step_files: run.particle_files.clone(),
        ..run.clone()
    };
    choose(&view, text.parse()?, text)
}

/// The increment between two particle states: B's disks, Δu = u(B) − u(A) and u(B).
pub struct ParticleIncrement {
    pub step_b: ParticleStep,
    pub du: Vec<[f64; 2]>,
}

/// Reads the two states (a `zero` state has u = 0) and forms Δu. Fails if they hold
/// different disks.
pub fn particle_increment(a: &ChosenState, b: &ChosenState) -> Result<ParticleIncrement> {
    let read = |c: &ChosenState| c.file.as_deref().map(ParticleStep::read).transpose();
    let (sa, sb) = (read(a)?, read(b)?);
    let Some(sb) = sb.or_else(|| {
        sa.clone().map(|mut s| {
            s.displacement.iter_mut().for_each(|u| *u = [0.0; 2]);
            s
        })
    }) else {
        return Err(Error::input("both states are `zero`: no field to sample"));
    };
    let du = match &sa {
        None => sb.displacement.clone(),
        Some(sa) => {
            let size = sb
                .reference
                .iter()
                .flat_map(|p| [p[0].abs(), p[1].abs()])
                .fold(1.0f64, f64::max);
            let same = sa.reference.len() == sb.reference.len()
                && sa
                    .reference
                    .iter()
                    .zip(&sb.reference)
                    .all(|(p, q)| (p[0] - q[0]).abs() + (p[1] - q[1]).abs() <= 1e-9 * size);
            if !same {
                return Err(Error::input(format!(
                    "states `{}` and `{}` hold different particles (reference centres differ)",
                    a.spec, b.spec
                )));
            }
            sb.displacement
                .iter()
                .zip(&sa.displacement)
                .map(|(ub, ua)| [ub[0] - ua[0], ub[1] - ua[1]])
                .collect()
        }
    };
    Ok(ParticleIncrement { step_b: sb, du })
}

/// How the disks are gathered onto a line: band half-width, bin width (mm).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Binning {
    pub band_mm: f64,
    pub bin_mm: f64,
}

/// The binned profile of `values` (one vector per disk at `reference`) along `line` over
/// [lo, hi] (see the module docs); points ordered along the line, minus side first where a
/// vertical line's band holds both halves.
pub fn band_profile(
    reference: &[[f64; 2]],
    values: &[[f64; 2]],
    line: Line,
    lo: f64,
    hi: f64,
    binning: Binning,
) -> Vec<ProfilePoint> {
    let Binning { band_mm, bin_mm } = binning;
    // (along, across offset from the line) of each disk, and the bins' origin.
    let (coords, origin): (Vec<[f64; 2]>, f64) = match line {
        Line::Horizontal(y) => (
            reference.iter().map(|p| [p[0], p[1] - y]).collect(),
            CENTRE_X,
        ),
        Line::Vertical(x) => (reference.iter().map(|p| [p[1], p[0] - x]).collect(), lo),
    };
    let side = |k: usize| {
        if reference[k][0] < CENTRE_X {
            Side::Minus
        } else {
            Side::Plus
        }
    };
    // (side, bin) → disks.
    let mut bins: BTreeMap<(u8, i64), Vec<usize>> = BTreeMap::new();
    for (k, c) in coords.iter().enumerate() {
        if c[1].abs() > band_mm || c[0] < lo || c[0] > hi {
            continue;
        }
        let b = ((c[0] - origin) / bin_mm).floor() as i64;
        bins.entry((side(k) as u8, b)).or_default().push(k);
    }
    let mut out = Vec::new();
    for s in [Side::Minus as u8, Side::Plus as u8] {
        let side_bins: Vec<(i64, &Vec<usize>)> = bins
            .iter()
            .filter(|((t, _), _)| *t == s)
            .map(|((_, b), m)| (*b, m))
            .collect();
        let mean = |m: &[usize], f: &dyn Fn(usize) -> f64| {
            m.iter().map(|&k| f(k)).sum::<f64>() / m.len() as f64
        };
        // Within-bin normal equations for (b, g), per component.
        let mut normal = [[0.0f64; 2]; 2];
        let mut rhs = [[0.0f64; 2]; 2];
        for (_, m) in &side_bins {
            let ca = mean(m, &|k| coords[k][0]);
            let cc = mean(m, &|k| coords[k][1]);
            let uv = [mean(m, &|k| values[k][0]), mean(m, &|k| values[k][1])];
            for &k in m.iter() {
                let d = [coords[k][0] - ca, coords[k][1] - cc];
                for r in 0..2 {
                    for c in 0..2 {
                        normal[r][c] += d[r] * d[c];
                    }
                    for comp in 0..2 {
                        rhs[comp][r] += d[r] * (values[k][comp] - uv[comp]);
                    }
                }
            }
        }
        let det = normal[0][0] * normal[1][1] - normal[0][1] * normal[1][0];
        let scale = (normal[0][0] + normal[1][1]).powi(2);
        let gradient = |comp: usize| -> [f64; 2] {
            if det > 1e-10 * scale && scale > 0.0 {
                let r = rhs[comp];
                [
                    (normal[1][1] * r[0] - normal[0][1] * r[1]) / det,
                    (normal[0][0] * r[1] - normal[1][0] * r[0]) / det,
                ]
            } else {
                [0.0, 0.0]
            }
        };
        let grads = [gradient(0), gradient(1)];
        for (b, m) in side_bins {
            let centre = origin + (b as f64 + 0.5) * bin_mm;
            let ca = mean(m, &|k| coords[k][0]);
            let cc = mean(m, &|k| coords[k][1]);
            let value = |comp: usize| {
                let g = grads[comp];
                mean(m, &|k| values[k][comp]) - g[0] * (ca - centre) - g[1] * cc
            };
            let (x, y) = match line {
                Line::Horizontal(y) => (centre, y),
                Line::Vertical(x) => (x, centre),
            };
            out.push(ProfilePoint {
                x,
                y,
                dux: value(0),
                duy: value(1),
                side: if s == Side::Minus as u8 {
                    Side::Minus
                } else {
                    Side::Plus
                },
            });
        }
    }
    let along = |p: &ProfilePoint| match line {
        Line::Horizontal(_) => p.x,
        Line::Vertical(_) => p.y,
    };
    // Stable: at one position the minus point stays first.
    out.sort_by(|p, q| along(p).total_cmp(&along(q)));
    out
}

/// The binning of a run's disks: h = r_max, w = max(2 r_max, `spacing`).
pub fn binning(step: &ParticleStep, spacing: f64) -> Binning {
    let r = step.max_radius();
    Binning {
        band_mm: r,
        bin_mm: (2.0 * r).max(spacing),
    }
}

/// The jump of Δu_x of a horizontal profile across the crack within `window` of the centre
/// line (side fits over `band`; see [`located_jump`]).
pub fn profile_jump(points: &[ProfilePoint], band: f64, window: f64) -> Option<LocatedJump> {
    let xs: Vec<f64> = points.iter().map(|p| p.x).collect();
    let v: Vec<f64> = points.iter().map(|p| p.dux).collect();
    located_jump(&xs, &v, CENTRE_X, band, window)
}

/// `fpz profile` of a BPM run (the files and the report of an FE run's profile; see
/// [`crate::results::profiles::run_profile`]).
pub fn run_profile(
    run: &RunDir,
    run_dir: &Path,
    out: &Path,
    o: &ProfileOptions,
) -> Result<serde_json::Value> {
    let a = choose_state(run, &o.from)?;
    let b = choose_state(run, &o.to)?;
    let inc = particle_increment(&a, &b)?;
    let bins = binning(&inc.step_b, o.spacing);
    let jump_band = (2.0f64).max(3.0 * bins.bin_mm);
    let yrange = o.yrange.unwrap_or_else(|| {
        inc.step_b
            .reference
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
    let states = states_label(&a, &b);
    let mut files = ProfileFiles::default();
    let mut report_lines = Vec::new();
    for line in lines {
        let (lo, hi) = match line {
            Line::Horizontal(_) => o.xrange,
            Line::Vertical(_) => yrange,
        };
        let pts = band_profile(&inc.step_b.reference, &inc.du, line, lo, hi, bins);
        if pts.is_empty() {
            return Err(Error::input(format!(
                "line {}: no particle lies within {} mm of it",
                line.tag(),
                bins.band_mm
            )));
        }
        let tag = line.tag();
        let jump = match line {
            Line::Horizontal(_) => profile_jump(&pts, jump_band, jump_band),
            Line::Vertical(_) => None,
        };
        let crack = jump.map(|j| [j.x, j.at.jump, j.at.std_error]);
        files.add_line(out, line, &pts, &states, crack);
        let mut entry = match line {
            Line::Horizontal(_) => {
                let mut j = jump_report(jump.as_ref());
                j["jump_definition"] = serde_json::json!(JUMP_DEFINITION);
                j
            }
            Line::Vertical(_) => serde_json::json!({}),
        };
        entry["line"] = serde_json::json!(line);
        entry["points"] = serde_json::json!(pts.len());
        entry["csv"] = serde_json::json!(format!("profile_{tag}.csv"));
        entry["svg"] = serde_json::json!(format!("profile_{tag}.svg"));
        report_lines.push(entry);
    }
    let report = serde_json::json!({
        "run": run_dir.display().to_string(),
        "model": "bonded particle model",
        "from": a,
        "to": b,
        "binning": {
            "band_half_width_mm": bins.band_mm,
            "bin_mm": bins.bin_mm,
            "jump_band_mm": jump_band,
            "jump_window_mm": jump_band,
            "definition": "disks with |y0 − y_line| ≤ band (r_max) binned in x0 (bin max(2 r_max, spacing), edges at x = 0); each bin's mean moved to its centre on the line with the side's fitted gradient",
        },
        "lines": report_lines,
    });
    files.write(out, report)
}

/// A BPM run binned onto the lines: the measured source [`measured_from_run`] makes, the
/// binning used and the two states picked on the run's curve.
pub struct BinnedRun {
    pub field: MeasuredField,
    pub binning: Binning,
    pub from: ChosenState,
    pub to: ChosenState,
}

/// A BPM run directory as a measured source of `fpz compare`: per line (`--lines`, default
/// [`DEFAULT_LINES`]) the binned increment between the states `--from` and `--to` of the BPM
/// run (picked on its own curve) at the bin centres, and the binned total displacement of the
/// later state (for the opening and the class of the line). The BPM run is in the model frame
/// (mm, origin mid-span on the bottom face): the import options do not apply.
pub fn measured_from_run(label: String, dir: &Path, o: &CompareOptions) -> Result<MeasuredField> {
    binned_run(label, dir, o).map(|b| b.field)
}

/// [`measured_from_run`] with its binning and states.
pub fn binned_run(label: String, dir: &Path, o: &CompareOptions) -> Result<BinnedRun> {
    let run = RunDir::open(dir)?;
    if !run.is_particle_run() {
        return Err(Error::input(format!(
            "{}: a run directory given as --measured must be a bonded particle model run \
             (steps/particles_*.vtu)",
            dir.display()
        )));
    }
    let a = choose_state(&run, &o.from)?;
    let b = choose_state(&run, &o.to)?;
    let inc = particle_increment(&a, &b)?;
    let bins = binning(&inc.step_b, 0.0);
    let reference = &inc.step_b.reference;
    let (lo, hi) = o.xrange.unwrap_or_else(|| {
        reference
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
                (a.min(p[0]), b.max(p[0]))
            })
    });
    let lines: Vec<f64> = o.lines.clone().unwrap_or_else(|| DEFAULT_LINES.to_vec());
    let mut field = MeasuredField {
        label,
        files: [&a, &b]
            .iter()
            .map(|s| {
                format!(
                    "{} ({}: step {}, {:.1} N)",
                    s.file
                        .as_ref()
                        .map_or("zero".into(), |f| f.display().to_string()),
                    s.spec,
                    s.step.map_or("-".into(), |n| n.to_string()),
                    s.load_n
                )
            })
            .collect(),
        xy: Vec::new(),
        du: Vec::new(),
        total_b: Some(Vec::new()),
        std: None,
        unpaired: 0,
    };
    for y in lines {
        let line = Line::Horizontal(y);
        let inc_pts = band_profile(reference, &inc.du, line, lo, hi, bins);
        let tot_pts = band_profile(reference, &inc.step_b.displacement, line, lo, hi, bins);
        for (p, t) in inc_pts.iter().zip(&tot_pts) {
            field.xy.push([p.x, p.y]);
            field.du.push([p.dux, p.duy]);
            if let Some(tb) = field.total_b.as_mut() {
                tb.push([t.dux, t.duy]);
            }
        }
    }
    if field.xy.is_empty() {
        return Err(Error::input(format!(
            "{}: no particle lies within {} mm of the lines",
            dir.display(),
            bins.band_mm
        )));
    }
    Ok(BinnedRun {
        field,
        binning: bins,
        from: a,
        to: b,
    })
}
