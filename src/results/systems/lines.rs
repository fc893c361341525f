//! Per line: each system's jump of Δu_x across the crack with its standard error, its opening
//! at the later state and its class, and the differences FE − DIC and BPM − DIC.
//!
//! * FE: exact, from the two faces at the centre line ([`Model::at_height`]), s = 0; classed
//!   against the FE law's δ_0, δ_c.
//! * BPM: the binned disks of the line (bin centres, [`crate::results::particle_run`]) read as
//!   measured data ([`measured_line`]: side line fits over the BPM's jump band, the split
//!   located near x = 0); classed against the normal bond's δ_0, δ_c.
//! * DIC: the DIC points of the line inside the FE mesh, the same fits over `--jump-band`;
//!   classed against both laws (`class_vs_fe_law`, `class_vs_bpm_bond`).
//!
//! FE − DIC is `fpz compare`'s difference at the DIC points ([`compare_source`]: the model
//! increment sampled in its cell, with `--rigid` the least-squares rigid motion of DIC − FE
//! removed over all DIC points). BPM − DIC is taken at the same DIC points: the BPM's binned
//! profile of the line evaluated at each DIC x ([`LineProfile`], interpolation within each half),
//! with `--rigid` the rigid motion of DIC − BPM fitted over the DIC points of the lines. Both
//! RMS are over the points where both are defined, RMS(a − b) = √(Σ (a_i − b_i)² / n).
//!
//! [`compare_source`]: crate::results::compare::source::compare_source

use serde_json::{json, Value};

use super::bpm_at_points::LineProfile;
use super::inputs::BpmRun;
use crate::error::Result;
use crate::results::compare::fit::{fit_rigid, Rigid};
use crate::results::compare::source::{group_lines, measured_line, stats, Model, Openings};
use crate::results::compare::CompareOptions;
use crate::results::measured::MeasuredField;

/// The BPM's centre line: its bins are edged at x = 0 (mid-span).
pub const BPM_CENTRE_X: f64 = 0.0;

/// What the per-line metrics are computed from.
pub struct LineInputs<'a> {
    pub model: &'a Model<'a>,
    pub bpm: &'a BpmRun,
    pub dic: &'a MeasuredField,
    /// The options of the DIC comparison (lines, tolerance, jump band, rigid, xrange).
    pub co: &'a CompareOptions,
    /// The BPM's jump band (mm).
    pub bpm_band: f64,
}

/// One line: its height, its DIC points (inside the FE mesh), its BPM bins and the JSON report.
pub struct LineData {
    pub y: f64,
    pub dic: Vec<usize>,
    pub bpm: Vec<usize>,
    pub report: Value,
}

/// The per-line metrics; `fe_vs_dic` is [`compare_source`]'s report of the DIC source against
/// the FE model (its lines in the order of `co.lines`). Returns the lines and the rigid motion
/// removed from DIC − BPM.
///
/// [`compare_source`]: crate::results::compare::source::compare_source
pub fn line_metrics(s: &LineInputs, fe_vs_dic: &Value) -> Result<(Vec<LineData>, Rigid)> {
    let (co, dic) = (s.co, s.dic);
    let lines = co.lines.as_deref().unwrap_or(&[]);
    let (_, keep) = s.model.at_points(dic, co.xrange);
    let dic_groups = group_lines(&dic.xy, &keep, Some(lines), co.line_tol);
    let bf = &s.bpm.binned.field;
    let all: Vec<usize> = (0..bf.xy.len()).collect();
    let bpm_groups = group_lines(&bf.xy, &all, Some(lines), Some(0.0));
    let at = bpm_at_dic(s, &dic_groups, &bpm_groups)?;
    let bpm_laws = Openings {
        xc: BPM_CENTRE_X,
        delta_0: s.bpm.delta_0,
        delta_c: s.bpm.delta_c,
    };
    let bpm_co = CompareOptions {
        jump_band: s.bpm_band,
        ..co.clone()
    };
    let mut out = Vec::new();
    for (k, &y) in lines.iter().enumerate() {
        let fe_line = &fe_vs_dic["lines"][k];
        let (di, bi) = (&dic_groups[k].1, &bpm_groups[k].1);
        let fe_dic = &fe_line["measured"];
        let bpm_dic = measured_line(&bpm_laws, co, dic, &dic.du, di);
        let bpm_own = measured_line(&bpm_laws, &bpm_co, bf, &bf.du, bi);
        let model = &fe_line["model"];
        let empty = di.is_empty();
        let or_null = |v: &Value| if empty { Value::Null } else { v.clone() };
        let fe_minus_dic = json!({
            "points": fe_line["points"],
            "rms_dux_mm": or_null(&fe_line["rms_dux_mm"]),
            "rms_duy_mm": or_null(&fe_line["rms_duy_mm"]),
            "max_abs_dux_mm": or_null(&fe_line["max_abs_dux_mm"]),
            "max_abs_duy_mm": or_null(&fe_line["max_abs_duy_mm"]),
        });
        let mut bpm_json = measured_json(&bpm_own, bi.len(), &[("class", &bpm_own["class"])]);
        bpm_json["opening_band_points"] = json!(band_points(bf, bi, &bpm_own, s.bpm_band));
        let mut dic_json = measured_json(
            fe_dic,
            di.len(),
            &[
                ("class_vs_fe_law", &fe_dic["class"]),
                ("class_vs_bpm_bond", &bpm_dic["class"]),
                ("opening_from", &fe_dic["opening_from"]),
            ],
        );
        dic_json["opening_band_points"] = json!(band_points(dic, di, fe_dic, co.jump_band));
        let mut bpm_minus_dic = stats(&at.corrected, &at.values, &at.covered[k]);
        if at.covered[k].is_empty() {
            // No point to difference: no RMS (not a zero one).
            for key in [
                "rms_dux_mm",
                "rms_duy_mm",
                "max_abs_dux_mm",
                "max_abs_duy_mm",
            ] {
                bpm_minus_dic[key] = Value::Null;
            }
        }
        let report = json!({
            "y_mm": y,
            "FE": {
                "jump_dux_mm": model["jump_dux_mm"],
                "jump_std_error_mm": 0.0,
                "opening_mm": model["opening_at_to_mm"],
                "opening_std_error_mm": 0.0,
                "traction_n_MPa": model["traction_n_MPa"],
                "class": model["class"],
            },
            "BPM": bpm_json,
            "DIC": dic_json,
            "fe_minus_dic": fe_minus_dic,
            "bpm_minus_dic": bpm_minus_dic,
        });
        out.push(LineData {
            y,
            dic: di.clone(),
            bpm: bi.clone(),
            report,
        });
    }
    Ok((out, at.rigid))
}

/// The BPM at the DIC points.
struct BpmAtDic {
    /// The BPM's Δu at every DIC point (NaN where it is not defined).
    values: Vec<[f64; 2]>,
    /// Per line, the DIC points where it is defined.
    covered: Vec<Vec<usize>>,
    /// The rigid motion of DIC − BPM (zero without `--rigid`).
    rigid: Rigid,
    /// The DIC increment with that motion removed.
    corrected: Vec<[f64; 2]>,
}

/// The BPM's line profiles at the DIC points of each line, and the rigid motion of the
/// difference (see the module docs).
fn bpm_at_dic(
    s: &LineInputs,
    dic_groups: &[(f64, Vec<usize>)],
    bpm_groups: &[(f64, Vec<usize>)],
) -> Result<BpmAtDic> {
    let (co, dic, bf) = (s.co, s.dic, &s.bpm.binned.field);
    // The BPM profile at the DIC points of each line.
    let reach = s.bpm.binned.binning.bin_mm;
    let mut bpm_at = vec![[f64::NAN; 2]; dic.xy.len()];
    let mut covered: Vec<Vec<usize>> = Vec::new();
    for ((_, di), (_, bi)) in dic_groups.iter().zip(bpm_groups) {
        let profile = LineProfile::new(&bf.xy, &bf.du, bi, BPM_CENTRE_X, reach);
        let mut c = Vec::new();
        for &i in di {
            if let Some(v) = profile.at(dic.xy[i][0]) {
                bpm_at[i] = v;
                c.push(i);
            }
        }
        covered.push(c);
    }
    let rigid = if co.rigid {
        let idx: Vec<usize> = covered.iter().flatten().copied().collect();
        let xs: Vec<[f64; 2]> = idx.iter().map(|&i| dic.xy[i]).collect();
        let ds: Vec<[f64; 2]> = idx
            .iter()
            .map(|&i| [dic.du[i][0] - bpm_at[i][0], dic.du[i][1] - bpm_at[i][1]])
            .collect();
        fit_rigid(&xs, &ds)?
    } else {
        Rigid::default()
    };
    let corrected: Vec<[f64; 2]> = dic
        .xy
        .iter()
        .zip(&dic.du)
        .map(|(&p, u)| {
            let r = rigid.at(p);
            [u[0] - r[0], u[1] - r[1]]
        })
        .collect();
    Ok(BpmAtDic {
        values: bpm_at,
        covered,
        rigid,
        corrected,
    })
}

/// A measured system's line: its points, jump ± s, the crack's position, the opening ± s and
/// the `extra` keys.
fn measured_json(m: &Value, points: usize, extra: &[(&str, &Value)]) -> Value {
    let mut v = json!({
        "points": points,
        "jump_dux_mm": m["jump_dux_mm"],
        "jump_std_error_mm": m["jump_std_error_mm"],
        // + 0.0: a centre line at −0.0 reads as 0.
        "jump_x_mm": m["jump_x_mm"].as_f64().map(|x| x + 0.0),
        "opening_mm": m["opening_mm"],
        "opening_std_error_mm": m["opening_std_error_mm"],
    });
    for (k, x) in extra {
        v[*k] = (*x).clone();
    }
    v
}

/// The points `idx` of `f` in the opening's side fits: [left, right] counts of
/// 0 < |x − x_s| ≤ `band` about the opening's split x_s (`opening_x_mm` of `m`).
fn band_points(f: &MeasuredField, idx: &[usize], m: &Value, band: f64) -> Option<[usize; 2]> {
    let xs = m["opening_x_mm"].as_f64()?;
    let mut n = [0, 0];
    for &i in idx {
        let d = f.xy[i][0] - xs;
        if d != 0.0 && d.abs() <= band {
            n[usize::from(d > 0.0)] += 1;
        }
    }
    Some(n)
}
