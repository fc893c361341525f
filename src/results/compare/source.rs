//! One measured source against the model: the model increment sampled at every measured point
//! (a point on the centre line takes the mean of the two faces), the rigid motion removed, the
//! RMS and largest differences over all points and per line, and each line's measured and
//! model jump, opening and class (see the module docs of [`super`]).

use serde_json::{json, Value};

use super::fit::{classify, fit_rigid, Rigid};
use super::jump::{jump_report, located_jump};
use super::CompareOptions;
use crate::error::{Error, Result};
use crate::output::chart::{Series, PALETTE};
use crate::results::field_sampler::{Sampler, Side};
use crate::results::measured::MeasuredField;
use crate::results::states::Increment;

/// Loads a source given as `[LABEL=]DIR` (a bonded particle model run directory, read by
/// [`crate::results::particle_run::measured_from_run`]) or as measured files
/// ([`crate::results::measured::load`]).
pub fn load(spec: &str, o: &CompareOptions) -> Result<MeasuredField> {
    let (label, path) = match spec.split_once('=') {
        Some((l, f)) if !l.contains(['/', '\\', ',']) => (Some(l.to_string()), f),
        _ => (None, spec),
    };
    let dir = std::path::Path::new(path);
    if !path.contains(',') && dir.is_dir() {
        let label = label.unwrap_or_else(|| {
            dir.file_name()
                .map_or("BPM".into(), |s| s.to_string_lossy().into_owned())
        });
        return crate::results::particle_run::measured_from_run(label, dir, o);
    }
    crate::results::measured::load(spec, &o.import)
}

/// The centre line x_c and the law's openings a line's measured opening is classified against
/// (δ_0 = f_t / K_n, δ_c; ∞ without a law).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Openings {
    pub xc: f64,
    pub delta_0: f64,
    pub delta_c: f64,
}

/// What every source is compared with: the model increment and the law's openings.
pub struct Model<'a> {
    pub sampler: &'a Sampler<'a>,
    pub inc: &'a Increment,
    /// The centre line x_c and the sign of x − x_c on the plus face.
    pub xc: f64,
    pub plus_sign: f64,
    /// δ_0 = f_t / K_n and δ_c (∞ without a law).
    pub delta_0: f64,
    pub delta_c: f64,
}

impl Model<'_> {
    /// The centre line and the law's openings.
    pub fn openings(&self) -> Openings {
        Openings {
            xc: self.xc,
            delta_0: self.delta_0,
            delta_c: self.delta_c,
        }
    }

    /// Model quantities at a height y: the increment's jump, the opening and traction at B.
    pub fn at_height(&self, y: f64) -> Value {
        let (sampler, inc) = (self.sampler, self.inc);
        let face = |f: &[[f64; 2]], s: Side| sampler.sample(f, [self.xc, y], s);
        let jump = |f: &[[f64; 2]]| match (face(f, Side::Plus), face(f, Side::Minus)) {
            (Some(p), Some(m)) => Some(self.plus_sign * (p[0] - m[0])),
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
            "class": opening.map(|d| classify(d, self.delta_0, self.delta_c, 0.0)),
        })
    }

    /// Δu of the model at each measured point (NaN outside the mesh or `xrange`) and the
    /// indices of the points it covers.
    pub fn at_points(
        &self,
        src: &MeasuredField,
        xrange: Option<(f64, f64)>,
    ) -> (Vec<[f64; 2]>, Vec<usize>) {
        let (sampler, du) = (self.sampler, &self.inc.du);
        let mut model = vec![[f64::NAN; 2]; src.xy.len()];
        let mut keep = Vec::new();
        for (i, &p) in src.xy.iter().enumerate() {
            if let Some((lo, hi)) = xrange {
                if p[0] < lo || p[0] > hi {
                    continue;
                }
            }
            let v = sampler.point_weights(p).map(|w| {
                w.iter().fold([0.0, 0.0], |s, &(k, w)| {
                    [s[0] + w * du[k][0], s[1] + w * du[k][1]]
                })
            });
            if let Some(v) = v {
                model[i] = v;
                keep.push(i);
            }
        }
        (model, keep)
    }
}

/// The report of source number `si` and, per line, its overlay series (y, Δu_x in µm).
pub fn compare_source(
    m: &Model,
    o: &CompareOptions,
    si: usize,
    src: &MeasuredField,
) -> Result<(Value, Vec<(f64, Series)>)> {
    let (model, keep) = m.at_points(src, o.xrange);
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
    let mut line_reports = Vec::new();
    let mut overlays = Vec::new();
    for (y, idx) in &group_lines(&src.xy, &keep, o.lines.as_deref(), o.line_tol) {
        let mut st = stats(&corrected, &model, idx);
        st["y_mm"] = json!(y);
        st["measured"] = measured_line(&m.openings(), o, src, &corrected, idx);
        st["model"] = m.at_height(*y);
        line_reports.push(st);
        let mut pts: Vec<[f64; 2]> = idx
            .iter()
            .map(|&i| [src.xy[i][0], 1e3 * corrected[i][0]])
            .collect();
        pts.sort_by(|p, q| p[0].total_cmp(&q[0]));
        let colour = PALETTE[(si + 1) % PALETTE.len()];
        overlays.push((*y, Series::points(src.label.clone(), pts).colour(colour)));
    }
    let report = json!({
        "label": src.label,
        "files": src.files,
        "points": src.xy.len(),
        "points_outside_mesh": src.xy.len() - keep.len(),
        "rigid_motion_removed": o.rigid,
        "rigid_motion": rigid,
        "all_points": stats(&corrected, &model, &keep),
        "lines": line_reports,
    });
    Ok((report, overlays))
}

/// RMS and largest |difference| (measured − model) of Δu_x and Δu_y over the points `idx`.
pub fn stats(corrected: &[[f64; 2]], model: &[[f64; 2]], idx: &[usize]) -> Value {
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
}

/// The measured jump, opening (with its standard error) and class of the line through the
/// points `idx`, classified against `m`.
pub fn measured_line(
    m: &Openings,
    o: &CompareOptions,
    src: &MeasuredField,
    corrected: &[[f64; 2]],
    idx: &[usize],
) -> Value {
    let xs: Vec<f64> = idx.iter().map(|&i| src.xy[i][0]).collect();
    let vx: Vec<f64> = idx.iter().map(|&i| corrected[i][0]).collect();
    // The crack is looked for within one jump band of the centre line.
    let locate = |v: &[f64]| located_jump(&xs, v, m.xc, o.jump_band, o.jump_band);
    let jump = locate(&vx);
    let (opening, opening_from) = match &src.total_b {
        Some(t) => {
            let tx: Vec<f64> = idx.iter().map(|&i| t[i][0]).collect();
            (locate(&tx), "total displacement of the later state")
        }
        None => (jump, "increment (a lower bound of the opening)"),
    };
    let class = opening.map(|j| classify(j.at.jump, m.delta_0, m.delta_c, 3.0 * j.at.std_error));
    let mut report = jump_report(jump.as_ref());
    report["opening_mm"] = json!(opening.map(|j| j.at.jump));
    report["opening_std_error_mm"] = json!(opening.map(|j| j.at.std_error));
    report["opening_x_mm"] = json!(opening.map(|j| j.x));
    report["opening_from"] = json!(opening_from);
    report["class"] = json!(class);
    report
}

/// Groups of point indices by line: (line y, indices). Without `lines`, every distinct row of
/// `keep`; with them, the points within `tol` of each (default half the median row spacing).
pub fn group_lines(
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
