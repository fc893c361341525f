//! `fpz compare`: a run's incremental displacement field against measured fields (DIC, BPM).
//!
//! 1. The measured points are mapped into the model frame ([`crate::measured`]).
//! 2. The model increment Δu = u(B) − u(A) is sampled at every measured point inside its cell
//!    ([`crate::post::field_sampler`]); a point exactly on the interface line takes the mean of
//!    the two faces. Points outside the mesh (the notch, off the specimen) are left out and
//!    counted.
//! 3. With `rigid`, the rigid-body motion of the difference d_i = m_i − Δu_model(x_i) is removed
//!    by least squares, u_rigid(x) = t + ω × x = (t_x − ω y, t_y + ω x) (small rotation ω about
//!    the model origin), over all points of the source: min Σ |d_i − u_rigid(x_i)|². The fitted
//!    (t_x, t_y, ω) is reported, and the measured values used from then on are m_i − u_rigid(x_i).
//! 4. Per line (points with |y − y_line| ≤ tol; or every distinct measured row): RMS and largest
//!    |difference| of Δu_x and Δu_y; the jump across the centre line x = x_c and the class of
//!    the line (below).
//!
//! # The jump across the centre line
//!
//! Measured: on each side, the points of the line with 0 < |x − x_c| ≤ `jump_band` are fitted
//! by a straight line Δu_x ≈ α + β (x − x_c) (least squares; with one distinct x on a side, the
//! mean, β = 0). The jump is α_right − α_left: both sides extrapolated to x_c, so the elastic
//! strain across the band does not count as opening. Its standard error s comes from the fits'
//! residuals, s² = s²_α,right + s²_α,left. The plain difference of the two sides' means is
//! reported too (`jump_means_mm`). Model: exact, Δu_x(right face) − Δu_x(left face) at
//! (x_c, y_line) from the two faces' own nodes.
//!
//! # The class of a line (after Lin et al., Eng. Fract. Mech. 2019)
//!
//! With δ the normal opening at the line's height in state B, δ_0 = f_t / K_n the opening at
//! which the cohesive law starts to soften, and δ_c the critical opening (traction zero):
//! * `elastic` — elastic tension, no displacement jump: δ ≤ δ_0 (measured: δ ≤ max(δ_0, 3 s),
//!   i.e. no jump distinguishable from the noise);
//! * `softening` — inside the cohesive (process) zone: a jump but traction still transmitted,
//!   δ_0 < δ < δ_c;
//! * `cohesionless` — a traction-free crack: δ ≥ δ_c.
//!
//! The model's δ is the exact opening of the two faces at state B, u_x(right) − u_x(left); its
//! traction is the interface cell's `traction_n` at that height. The measured δ is the jump of
//! state B's total displacement when the source gives two states (DIC reports displacements
//! from the unloaded reference image); for an increment-only source, the jump of the increment
//! — a lower bound of the opening at B while the crack opens monotonically (`opening_from`
//! says which).

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use nalgebra::{Matrix3, Vector3};
use serde_json::{json, Value};

use crate::error::{Error, Result};
use crate::measured::{self, ImportOptions, MeasuredField};
use crate::output::atomic::write_atomic;
use crate::output::chart::{Chart, Series, PALETTE};
use crate::post::field_sampler::{Sampler, Side};
use crate::post::profiles::{choose, increment, sample_line, Line};
use crate::post::run_dir::RunDir;

/// Options of `fpz compare`.
#[derive(Clone, Debug)]
pub struct CompareOptions {
    pub from: String,
    pub to: String,
    /// `[LABEL=]FILE` or `[LABEL=]A,B` per source.
    pub sources: Vec<String>,
    pub import: ImportOptions,
    pub rigid: bool,
    /// Line heights (None: every distinct measured row).
    pub lines: Option<Vec<f64>>,
    /// Half-height of a line's band (None: half the median spacing of the measured rows).
    pub line_tol: Option<f64>,
    /// Half-width of the band on each side of the centre line used for the measured jump, mm.
    pub jump_band: f64,
    /// Only points with x in this range.
    pub xrange: Option<(f64, f64)>,
}

/// The fitted rigid-body motion t + ω × x.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct Rigid {
    pub tx_mm: f64,
    pub ty_mm: f64,
    pub omega_rad: f64,
}

impl Rigid {
    pub fn at(&self, p: [f64; 2]) -> [f64; 2] {
        [
            self.tx_mm - self.omega_rad * p[1],
            self.ty_mm + self.omega_rad * p[0],
        ]
    }
}

/// Least-squares rigid motion of the vectors `d` at the points `x`:
/// normal equations Σ Aᵢᵀ Aᵢ p = Σ Aᵢᵀ dᵢ with Aᵢ = [[1, 0, −y], [0, 1, x]], p = (t_x, t_y, ω).
pub fn fit_rigid(x: &[[f64; 2]], d: &[[f64; 2]]) -> Result<Rigid> {
    let mut n = Matrix3::<f64>::zeros();
    let mut r = Vector3::<f64>::zeros();
    for (p, v) in x.iter().zip(d) {
        let ax = Vector3::new(1.0, 0.0, -p[1]);
        let ay = Vector3::new(0.0, 1.0, p[0]);
        n += ax * ax.transpose() + ay * ay.transpose();
        r += ax * v[0] + ay * v[1];
    }
    let sol = n.lu().solve(&r).filter(|s| s.iter().all(|v| v.is_finite()));
    let Some(s) = sol.filter(|_| x.len() >= 2) else {
        return Err(Error::input(
            "--rigid: too few distinct measured points to fit a rigid motion",
        ));
    };
    Ok(Rigid {
        tx_mm: s[0],
        ty_mm: s[1],
        omega_rad: s[2],
    })
}

/// A straight-line fit v ≈ α + β s and the standard error of α.
fn line_fit(s: &[f64], v: &[f64]) -> Option<(f64, f64, f64)> {
    let n = s.len();
    if n == 0 {
        return None;
    }
    let ms = s.iter().sum::<f64>() / n as f64;
    let mv = v.iter().sum::<f64>() / n as f64;
    let sss: f64 = s.iter().map(|a| (a - ms).powi(2)).sum();
    if n < 2 || sss <= 1e-24 * (1.0 + ms * ms) {
        let var = if n > 1 {
            v.iter().map(|a| (a - mv).powi(2)).sum::<f64>() / (n - 1) as f64
        } else {
            0.0
        };
        return Some((mv, 0.0, (var / n as f64).sqrt()));
    }
    let beta = s
        .iter()
        .zip(v)
        .map(|(a, b)| (a - ms) * (b - mv))
        .sum::<f64>()
        / sss;
    let alpha = mv - beta * ms;
    let se = if n > 2 {
        let res: f64 = s
            .iter()
            .zip(v)
            .map(|(a, b)| (b - alpha - beta * a).powi(2))
            .sum();
        let sigma2 = res / (n - 2) as f64;
        (sigma2 * (1.0 / n as f64 + ms * ms / sss)).sqrt()
    } else {
        0.0
    };
    Some((alpha, beta, se))
}

/// The measured jump of `v` across x = xc: (jump by line fits, its standard error, jump of the
/// means), from the points with 0 < |x − xc| ≤ band.
fn measured_jump(xs: &[f64], v: &[f64], xc: f64, band: f64) -> Option<(f64, f64, f64)> {
    let side = |right: bool| -> (Vec<f64>, Vec<f64>) {
        xs.iter()
            .zip(v)
            .filter(|(x, _)| {
                let d = *x - xc;
                d.abs() <= band && d != 0.0 && (d > 0.0) == right
            })
            .map(|(x, v)| (x - xc, *v))
            .unzip()
    };
    let (sl, vl) = side(false);
    let (sr, vr) = side(true);
    let (al, _, el) = line_fit(&sl, &vl)?;
    let (ar, _, er) = line_fit(&sr, &vr)?;
    let mean = |a: &[f64]| a.iter().sum::<f64>() / a.len() as f64;
    Some((ar - al, (el * el + er * er).sqrt(), mean(&vr) - mean(&vl)))
}

/// The class of a line from its opening δ (see the module docs).
pub fn classify(opening: f64, delta_0: f64, delta_c: f64, noise: f64) -> &'static str {
    if opening <= delta_0.max(noise) {
        "elastic"
    } else if opening < delta_c {
        "softening"
    } else {
        "cohesionless"
    }
}

/// Groups of point indices by line: (line y, indices).
fn group_lines(
    xy: &[[f64; 2]],
    keep: &[usize],
    lines: Option<&[f64]>,
    tol: Option<f64>,
) -> Vec<(f64, Vec<usize>)> {
    let mut ys: Vec<f64> = keep.iter().map(|&i| xy[i][1]).collect();
    ys.sort_by(f64::total_cmp);
    let size = ys.iter().fold(1.0f64, |m, y| m.max(y.abs()));
    let mut rows: Vec<f64> = Vec::new();
    for y in ys {
        if rows.last().is_none_or(|r| y - r > 1e-6 * size) {
            rows.push(y);
        }
    }
    let mut gaps: Vec<f64> = rows.windows(2).map(|w| w[1] - w[0]).collect();
    gaps.sort_by(f64::total_cmp);
    let median_gap = gaps.get(gaps.len() / 2).copied().unwrap_or(0.0);
    match lines {
        None => {
            let t = tol.unwrap_or(1e-6 * size);
            rows.iter()
                .map(|&r| {
                    let idx = keep
                        .iter()
                        .copied()
                        .filter(|&i| (xy[i][1] - r).abs() <= t)
                        .collect();
                    (r, idx)
                })
                .collect()
        }
        Some(ls) => {
            let t = tol.unwrap_or(0.5 * median_gap).max(1e-6 * size);
            ls.iter()
                .map(|&y| {
                    let idx = keep
                        .iter()
                        .copied()
                        .filter(|&i| (xy[i][1] - y).abs() <= t)
                        .collect();
                    (y, idx)
                })
                .collect()
        }
    }
}

/// `fpz compare`: writes `OUT/compare.json` and `OUT/compare_y<y>.svg` per line.
pub fn run_compare(run_dir: &Path, out: &Path, o: &CompareOptions) -> Result<Value> {
    if o.sources.is_empty() {
        return Err(Error::input("compare needs at least one --measured FILE"));
    }
    if !(o.jump_band.is_finite() && o.jump_band > 0.0) {
        return Err(Error::input("--jump-band: must be a positive length (mm)"));
    }
    let run = RunDir::open(run_dir)?;
    let a = choose(&run, o.from.parse()?, &o.from)?;
    let b = choose(&run, o.to.parse()?, &o.to)?;
    let inc = increment(&a, &b)?;
    let sampler = Sampler::new(&inc.field_b.mesh)?;
    let (xc, plus_sign) = sampler.interface.unwrap_or((0.0, 1.0));
    let (delta_c, delta_0) = match run.law() {
        Some((dc, ft, kn)) => (dc, ft / kn),
        None => (f64::INFINITY, f64::INFINITY),
    };
    let sources: Vec<MeasuredField> = o
        .sources
        .iter()
        .map(|s| measured::load(s, &o.import))
        .collect::<Result<_>>()?;

    // Model quantities at a height y: the increment's jump, the opening and traction at B.
    let model_at = |y: f64| -> Value {
        let face = |f: &[[f64; 2]], s: Side| sampler.sample(f, [xc, y], s);
        let jump = |f: &[[f64; 2]]| match (face(f, Side::Plus), face(f, Side::Minus)) {
            (Some(p), Some(m)) => Some(plus_sign * (p[0] - m[0])),
            _ => None,
        };
        let opening = jump(&inc.field_b.displacement);
        let cell = sampler.interface_at(y);
        let scalar =
            |name: &str| cell.and_then(|(c, ..)| inc.field_b.cell_scalars.get(name).map(|v| v[c]));
        json!({
            "jump_dux_mm": jump(&inc.du),
            "opening_at_to_mm": opening,
            "traction_n_MPa": scalar("traction_n"),
            "interface_state": scalar("interface_state"),
            "class": opening.map(|d| classify(d, delta_0, delta_c, 0.0)),
        })
    };

    let mut source_reports = Vec::new();
    // Per line: the overlay series of every source.
    let mut overlays: std::collections::BTreeMap<String, (f64, Vec<Series>)> = Default::default();
    for (si, src) in sources.iter().enumerate() {
        // Model at the measured points.
        let mut model = vec![[f64::NAN; 2]; src.xy.len()];
        let mut keep = Vec::new();
        for (i, &p) in src.xy.iter().enumerate() {
            if let Some((lo, hi)) = o.xrange {
                if p[0] < lo || p[0] > hi {
                    continue;
                }
            }
            let v = if sampler.on_interface(p[0]) {
                match (
                    sampler.sample(&inc.du, p, Side::Minus),
                    sampler.sample(&inc.du, p, Side::Plus),
                ) {
                    (Some(m), Some(q)) => Some([0.5 * (m[0] + q[0]), 0.5 * (m[1] + q[1])]),
                    (m, q) => m.or(q),
                }
            } else {
                sampler.sample(&inc.du, p, sampler.side_of(p[0]))
            };
            if let Some(v) = v {
                model[i] = v;
                keep.push(i);
            }
        }
        if keep.is_empty() {
            return Err(Error::input(format!(
                "source `{}`: no measured point lies inside the model's mesh (check --origin, \
                 --px-size, --flip-y)",
                src.label
            )));
        }
        let diff = |i: usize| [src.du[i][0] - model[i][0], src.du[i][1] - model[i][1]];
        let rigid = if o.rigid {
            let xs: Vec<[f64; 2]> = keep.iter().map(|&i| src.xy[i]).collect();
            let ds: Vec<[f64; 2]> = keep.iter().map(|&i| diff(i)).collect();
            fit_rigid(&xs, &ds)?
        } else {
            Rigid::default()
        };
        // Measured values with the rigid motion removed.
        let corrected: Vec<[f64; 2]> = src
            .xy
            .iter()
            .zip(&src.du)
            .map(|(&p, u)| {
                let r = rigid.at(p);
                [u[0] - r[0], u[1] - r[1]]
            })
            .collect();
        let stats = |idx: &[usize]| {
            let n = idx.len().max(1) as f64;
            let d: Vec<[f64; 2]> = idx
                .iter()
                .map(|&i| [corrected[i][0] - model[i][0], corrected[i][1] - model[i][1]])
                .collect();
            json!({
                "points": idx.len(),
                "rms_dux_mm": (d.iter().map(|v| v[0] * v[0]).sum::<f64>() / n).sqrt(),
                "rms_duy_mm": (d.iter().map(|v| v[1] * v[1]).sum::<f64>() / n).sqrt(),
                "max_abs_dux_mm": d.iter().fold(0.0f64, |m, v| m.max(v[0].abs())),
                "max_abs_duy_mm": d.iter().fold(0.0f64, |m, v| m.max(v[1].abs())),
            })
        };
        let groups = group_lines(&src.xy, &keep, o.lines.as_deref(), o.line_tol);
        let mut line_reports = Vec::new();
        for (y, idx) in &groups {
            let xs: Vec<f64> = idx.iter().map(|&i| src.xy[i][0]).collect();
            let vx: Vec<f64> = idx.iter().map(|&i| corrected[i][0]).collect();
            let jump = measured_jump(&xs, &vx, xc, o.jump_band);
            let (opening, opening_from) = match &src.total_b {
                Some(t) => {
                    let tx: Vec<f64> = idx.iter().map(|&i| t[i][0]).collect();
                    (
                        measured_jump(&xs, &tx, xc, o.jump_band),
                        "total displacement of the later state",
                    )
                }
                None => (jump, "increment (a lower bound of the opening)"),
            };
            let class = opening.map(|(d, s, _)| classify(d, delta_0, delta_c, 3.0 * s));
            let mut st = stats(idx);
            st["y_mm"] = json!(y);
            st["measured"] = json!({
                "jump_dux_mm": jump.map(|j| j.0),
                "jump_std_error_mm": jump.map(|j| j.1),
                "jump_means_mm": jump.map(|j| j.2),
                "opening_mm": opening.map(|j| j.0),
                "opening_from": opening_from,
                "class": class,
            });
            st["model"] = model_at(*y);
            line_reports.push(st);
            let key = format!("{y}");
            let entry = overlays.entry(key).or_insert_with(|| (*y, Vec::new()));
            let mut pts: Vec<[f64; 2]> = idx
                .iter()
                .map(|&i| [src.xy[i][0], 1e3 * corrected[i][0]])
                .collect();
            pts.sort_by(|p, q| p[0].total_cmp(&q[0]));
            entry.1.push(
                Series::points(src.label.clone(), pts).colour(PALETTE[(si + 1) % PALETTE.len()]),
            );
        }
        let all = stats(&keep);
        source_reports.push(json!({
            "label": src.label,
            "files": src.files,
            "points": src.xy.len(),
            "points_outside_mesh": src.xy.len() - keep.len(),
            "rigid_motion_removed": o.rigid,
            "rigid_motion": rigid,
            "all_points": all,
            "lines": line_reports,
        }));
    }

    // Figures: the model profile along each line and every source's points.
    let mut files: Vec<(PathBuf, String)> = Vec::new();
    let mut figures = Vec::new();
    let mut page_figures: Vec<(String, String)> = Vec::new();
    for (y, mut series) in overlays.into_values() {
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for s in &series {
            for p in &s.points {
                lo = lo.min(p[0]);
                hi = hi.max(p[0]);
            }
        }
        if lo.partial_cmp(&hi) != Some(std::cmp::Ordering::Less) {
            (lo, hi) = (lo - 1.0, lo + 1.0);
        }
        let spacing = ((hi - lo) / 400.0).max(1e-6);
        let prof = sample_line(&sampler, &inc.du, Line::Horizontal(y), lo, hi, spacing);
        series.insert(
            0,
            Series::line("fpz model", prof.iter().map(|p| [p.x, 1e3 * p.dux])),
        );
        let name = format!("compare_y{y}.svg");
        let mut chart = Chart::new(
            format!(
                "Δu_x along y = {y} mm: {} → {} ({:.0} N → {:.0} N)",
                a.spec, b.spec, a.load_n, b.load_n
            ),
            "x (mm)",
            "Δu_x (µm)",
        );
        chart.series = series;
        let svg = chart.svg();
        page_figures.push((
            svg.clone(),
            format!("Δu_x along y = {y} mm: model and measured sources"),
        ));
        files.push((out.join(&name), svg));
        figures.push(name);
    }
    let report = json!({
        "run": run_dir.display().to_string(),
        "from": a,
        "to": b,
        "interface_x_mm": sampler.interface.map(|i| i.0),
        "law": { "delta_0_mm": delta_0.is_finite().then_some(delta_0),
                 "delta_c_mm": delta_c.is_finite().then_some(delta_c) },
        "jump_band_mm": o.jump_band,
        "definitions": {
            "difference": "measured (rigid motion removed) − model, at the measured points",
            "jump": "Δu_x(right) − Δu_x(left) at the centre line; measured: side line fits over 0 < |x − x_c| ≤ jump_band extrapolated to x_c",
            "class": "elastic: δ ≤ max(δ_0, 3 s); softening: δ_0 < δ < δ_c; cohesionless: δ ≥ δ_c (δ opening at the later state, s its standard error)",
        },
        "sources": source_reports,
        "figures": figures,
    });
    let mut text = serde_json::to_string_pretty(&report).expect("json");
    let _ = writeln!(text);
    files.push((out.join("compare.json"), text));
    std::fs::create_dir_all(out).map_err(|e| Error::io(out, e))?;
    for (p, t) in files {
        write_atomic(&p, t.as_bytes())?;
    }
    // OUT/report.html: the overlays and the metrics on one self-contained page.
    crate::output::report::write_compare_report(
        out,
        &format!("fpz compare: {}", run_dir.display()),
        &report,
        &page_figures,
    )?;
    Ok(report)
}
