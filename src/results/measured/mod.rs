//! Measured displacement fields (DIC, BPM): reading, units, the model frame, increments.
//!
//! Formats (one reader per file): [`table`] — delimited text, either a CSV with a header naming
//! the columns (see [`columns`]) or a headerless plain table `x y u v [exx eyy exy]` as DICe,
//! ncorr and VIC exports write (comma, semicolon, tab or whitespace separated); [`vtu`] — VTK
//! point data (`.vtu`, `.vtk`, `.vtp`) with a `displacement` / `u` / `U` vector array.
//!
//! Units: a header may name the unit (`x [px]`, `u_mm`); otherwise `ImportOptions::unit`
//! (default mm). Pixels need `px_size` (mm/px; the seed: 0.030). Into the model frame:
//! x_m = s (x − X0), y_m = ±s (y − Y0), u_m = s_u u, v_m = ±s_u v, with s, s_u the mm per unit
//! of the coordinate and displacement columns, (X0, Y0) = `origin` (where the model origin,
//! mid-span on the bottom face, lies in the file's coordinates and units), and − with `flip_y`
//! (image rows grow downwards).
//!
//! A source is one file holding an increment, or two files `A,B` holding two states on the same
//! points (fpz forms B − A and keeps B's total displacement for the crack classification). Two
//! states with as many points pair row by row; with different numbers (a DIC run leaves out the
//! points it flags, in each state its own) they pair by position, a point of one state only is
//! left out and counted as `unpaired`, and at least half the points of each must pair.

pub mod columns;
pub mod table;
pub mod vtu;

use std::path::{Path, PathBuf};

use crate::error::{Error, Result};
use columns::Unit;

/// What a reader returns, still in the file's units and frame.
#[derive(Clone, Debug, Default)]
pub struct RawField {
    pub xy: Vec<[f64; 2]>,
    pub uv: Vec<[f64; 2]>,
    pub strain: Option<Vec<[f64; 3]>>,
    /// Units the file declares for coordinates and displacements (None: not declared).
    pub coord_unit: Option<Unit>,
    pub disp_unit: Option<Unit>,
    /// The predicted standard deviation of a displacement component per point, and its unit
    /// (a `std` column; NaN where not given).
    pub std: Option<Vec<f64>>,
    pub std_unit: Option<Unit>,
    /// The source line of every point (0 for formats without lines).
    pub line: Vec<usize>,
    /// Points the file flags as not valid (a `status` other than ok), left out.
    pub skipped: usize,
}

/// How to read and map measured files.
#[derive(Clone, Debug)]
pub struct ImportOptions {
    /// mm per pixel.
    pub px_size: Option<f64>,
    /// The model origin in the file's coordinates (file units).
    pub origin: [f64; 2],
    pub flip_y: bool,
    /// Unit of undeclared columns.
    pub unit: Unit,
}

impl Default for ImportOptions {
    fn default() -> Self {
        ImportOptions {
            px_size: None,
            origin: [0.0, 0.0],
            flip_y: false,
            unit: Unit::Mm,
        }
    }
}

/// A measured source in the model frame (mm).
#[derive(Clone, Debug, serde::Serialize)]
pub struct MeasuredField {
    pub label: String,
    pub files: Vec<String>,
    pub xy: Vec<[f64; 2]>,
    /// The displacement increment per point.
    pub du: Vec<[f64; 2]>,
    /// The total displacement of the later state (two-state sources only).
    #[serde(skip)]
    pub total_b: Option<Vec<[f64; 2]>>,
    /// The predicted standard deviation of each component of `du` (mm), where the files give
    /// one (`std`; two states: √(s_A² + s_B²)).
    #[serde(skip)]
    pub std: Option<Vec<f64>>,
    /// Points of a two-state source present in one state only (left out).
    pub unpaired: usize,
}

/// Reads one measured file by its extension (`.vtu`, `.vtk`, `.vtp` → VTK, else a table).
pub fn read_raw(path: &Path) -> Result<RawField> {
    let ext = path
        .extension()
        .map(|e| e.to_string_lossy().to_lowercase())
        .unwrap_or_default();
    match ext.as_str() {
        "vtu" | "vtk" | "vtp" => vtu::read(path),
        _ => table::read(path),
    }
}

/// Converts a raw field to the model frame.
pub fn to_model_frame(path: &Path, raw: &RawField, o: &ImportOptions) -> Result<RawField> {
    let scale = |u: Option<Unit>, what: &str| -> Result<f64> {
        let unit = u.unwrap_or(o.unit);
        match unit.to_mm(o.px_size) {
            Some(s) if s.is_finite() && s > 0.0 => Ok(s),
            Some(s) => Err(Error::input(format!(
                "{}: pixel size {s} mm/px is not a positive length",
                path.display()
            ))),
            None => Err(Error::input(format!(
                "{}: the {what} columns are in pixels; give the pixel size with --px-size \
                 (mm per pixel, e.g. 0.030)",
                path.display()
            ))),
        }
    };
    let s = scale(raw.coord_unit, "coordinate")?;
    let su = scale(raw.disp_unit, "displacement")?;
    let ss = match raw.std {
        Some(_) => scale(raw.std_unit, "std")?,
        None => 1.0,
    };
    let fy = if o.flip_y { -1.0 } else { 1.0 };
    Ok(RawField {
        xy: raw
            .xy
            .iter()
            .map(|p| [s * (p[0] - o.origin[0]), fy * s * (p[1] - o.origin[1])])
            .collect(),
        uv: raw.uv.iter().map(|u| [su * u[0], fy * su * u[1]]).collect(),
        strain: raw.strain.clone(),
        coord_unit: Some(Unit::Mm),
        disp_unit: Some(Unit::Mm),
        std: raw.std.as_ref().map(|v| v.iter().map(|x| ss * x).collect()),
        std_unit: Some(Unit::Mm),
        line: raw.line.clone(),
        skipped: raw.skipped,
    })
}

/// Loads a source given as `[LABEL=]FILE` (an increment) or `[LABEL=]A,B` (two states).
pub fn load(spec: &str, o: &ImportOptions) -> Result<MeasuredField> {
    let (label, files) = match spec.split_once('=') {
        Some((l, f)) if !l.contains(['/', '\\', ',']) => (Some(l.to_string()), f),
        _ => (None, spec),
    };
    let paths: Vec<PathBuf> = files.split(',').map(PathBuf::from).collect();
    if paths.is_empty() || paths.len() > 2 || paths.iter().any(|p| p.as_os_str().is_empty()) {
        return Err(Error::input(format!(
            "--measured `{spec}`: expected FILE or A,B (two states), optionally LABEL=…"
        )));
    }
    let label = label.unwrap_or_else(|| {
        paths[paths.len() - 1]
            .file_stem()
            .map_or("measured".into(), |s| s.to_string_lossy().into_owned())
    });
    let fields: Vec<RawField> = paths
        .iter()
        .map(|p| read_raw(p).and_then(|r| to_model_frame(p, &r, o)))
        .collect::<Result<_>>()?;
    let names = paths.iter().map(|p| p.display().to_string()).collect();
    if fields.len() == 1 {
        let f = fields.into_iter().next().expect("one field");
        return Ok(MeasuredField {
            label,
            files: names,
            xy: f.xy,
            du: f.uv,
            total_b: None,
            std: f.std,
            unpaired: 0,
        });
    }
    let (a, b) = (&fields[0], &fields[1]);
    let pairs = if a.xy.len() == b.xy.len() {
        same_rows(a, b, &paths)?
    } else {
        pair_by_position(a, b)
    };
    if 2 * pairs.len() < a.xy.len().max(b.xy.len()) {
        return Err(Error::input(format!(
            "{} ({} points) and {} ({} points): only {} lie at the same positions; two states \
             must be on the same points (the grid of one DIC run)",
            paths[0].display(),
            a.xy.len(),
            paths[1].display(),
            b.xy.len(),
            pairs.len()
        )));
    }
    Ok(MeasuredField {
        label,
        files: names,
        xy: pairs.iter().map(|&(i, _)| a.xy[i]).collect(),
        du: pairs
            .iter()
            .map(|&(i, j)| [b.uv[j][0] - a.uv[i][0], b.uv[j][1] - a.uv[i][1]])
            .collect(),
        total_b: Some(pairs.iter().map(|&(_, j)| b.uv[j]).collect()),
        std: match (&a.std, &b.std) {
            (Some(sa), Some(sb)) => {
                Some((pairs.iter()).map(|&(i, j)| sa[i].hypot(sb[j])).collect())
            }
            _ => None,
        },
        unpaired: a.xy.len() + b.xy.len() - 2 * pairs.len(),
    })
}

/// Two states with as many points: row i of `b` must be at the point of row i of `a` (within
/// 10⁻⁹ of the field's size); the rows pair one to one. Else the error names `b`'s line.
fn same_rows(a: &RawField, b: &RawField, paths: &[PathBuf]) -> Result<Vec<(usize, usize)>> {
    let size = extent(a, b);
    for i in 0..a.xy.len() {
        let (p, q) = (a.xy[i], b.xy[i]);
        if (p[0] - q[0]).abs() + (p[1] - q[1]).abs() > 1e-9 * size {
            return Err(Error::parse(
                &paths[1],
                b.line[i],
                format!(
                    "point ({}, {}) differs from the point ({}, {}) of {} at the same row: \
                     two states must list the same points in the same order",
                    q[0],
                    q[1],
                    p[0],
                    p[1],
                    paths[0].display()
                ),
            ));
        }
    }
    Ok((0..a.xy.len()).map(|i| (i, i)).collect())
}

/// The largest |coordinate| of two fields (at least 1).
fn extent(a: &RawField, b: &RawField) -> f64 {
    a.xy.iter()
        .chain(&b.xy)
        .flat_map(|p| [p[0].abs(), p[1].abs()])
        .fold(1.0f64, f64::max)
}

/// Two states with different numbers of points (a DIC run leaves out the points it flags, in
/// each state its own): the points (i of `a`, j of `b`) at the same position, within 10⁻⁹ of
/// the field's size (both states of one grid are mapped by the same arithmetic), in the order
/// of `a`.
fn pair_by_position(a: &RawField, b: &RawField) -> Vec<(usize, usize)> {
    let tol = 1e-9 * extent(a, b);
    let key = |p: [f64; 2]| ((p[0] / tol).round() as i64, (p[1] / tol).round() as i64);
    let at: std::collections::HashMap<(i64, i64), usize> =
        b.xy.iter().enumerate().map(|(j, &q)| (key(q), j)).collect();
    a.xy.iter()
        .enumerate()
        .filter_map(|(i, &p)| at.get(&key(p)).map(|&j| (i, j)))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn raw(xy: &[[f64; 2]]) -> RawField {
        RawField {
            xy: xy.to_vec(),
            uv: xy.iter().map(|p| [p[0], 0.0]).collect(),
            line: vec![0; xy.len()],
            ..RawField::default()
        }
    }

    /// Two states of one grid with points missing (and reordered): the common points pair by
    /// position, in the first state's order.
    #[test]
    fn states_pair_by_position() {
        let a = raw(&[[0.0, 0.0], [1.0, 0.0], [2.0, 0.0], [3.0, 0.0]]);
        let b = raw(&[[3.0, 0.0], [1.0, 0.0], [0.5, 0.0], [0.0, 0.0]]);
        let b = RawField {
            xy: b.xy[..3].to_vec(),
            uv: b.uv[..3].to_vec(),
            line: vec![0; 3],
            ..RawField::default()
        };
        assert_eq!(pair_by_position(&a, &b), vec![(1, 1), (3, 0)]);
        let c = raw(&[[3.0, 0.0], [2.0, 0.0], [0.0, 0.0]]);
        assert_eq!(pair_by_position(&a, &c), vec![(0, 2), (2, 1), (3, 0)]);
    }
}
