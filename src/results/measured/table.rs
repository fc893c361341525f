//! Delimited text tables of measured points: a CSV with a header naming the columns, or a
//! plain table without header in the column order `x y u v [exx eyy exy]` (DICe, ncorr and VIC
//! exports). Separators: comma, semicolon, tab or runs of whitespace (the first data or header
//! line decides). Blank lines and lines starting with `#`, `%`, `*` or `//` are comments.
//!
//! A `status` column (fpz dic's CSV) keeps only the rows whose status is `ok` (or `0`); the
//! others (flagged points, displacements `nan`) are skipped and counted in
//! [`RawField::skipped`]. fpz dic's CSV (a header with `zncc` and `status`) has its `x, y, u, v`
//! in pixels; with a calibration its `x_mm, y_mm, u_mm, v_mm` (the model frame) are read
//! instead.
//!
//! Every value of a kept row must be a finite number: a non-numeric cell, NaN or Inf, a short row, or a
//! header without x, y, u or v is an error naming the file, the line and the column.

use std::path::Path;

use super::columns::{classify, Role, Unit};
use super::RawField;
use crate::error::{Error, Result};

#[derive(Clone, Copy, PartialEq)]
enum Sep {
    Comma,
    Semicolon,
    Tab,
    Space,
}

fn split(line: &str, sep: Sep) -> Vec<&str> {
    let cells: Vec<&str> = match sep {
        Sep::Comma => line.split(',').map(str::trim).collect(),
        Sep::Semicolon => line.split(';').map(str::trim).collect(),
        Sep::Tab => line.split('\t').map(str::trim).collect(),
        Sep::Space => line.split_whitespace().collect(),
    };
    // A trailing separator leaves one empty cell: drop it.
    match cells.split_last() {
        Some((last, rest)) if last.is_empty() && !rest.is_empty() => rest.to_vec(),
        _ => cells,
    }
}

fn is_comment(line: &str) -> bool {
    let t = line.trim_start();
    t.is_empty()
        || t.starts_with('#')
        || t.starts_with('%')
        || t.starts_with('*')
        || t.starts_with("//")
}

/// Reads a measured table (see the module docs).
pub fn read(path: &Path) -> Result<RawField> {
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    let text = String::from_utf8(bytes).map_err(|e| {
        Error::input(format!(
            "{}: not a text file (invalid UTF-8 at byte {})",
            path.display(),
            e.utf8_error().valid_up_to()
        ))
    })?;
    read_str(path, &text)
}

/// As [`read`], from text in memory (`path` names the file in errors).
pub fn read_str(path: &Path, text: &str) -> Result<RawField> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let mut lines = text
        .lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l))
        .filter(|(_, l)| !is_comment(l));
    let Some((first_no, first)) = lines.next() else {
        return Err(Error::input(format!(
            "{}: no data (empty file)",
            path.display()
        )));
    };
    let sep = if first.contains(',') {
        Sep::Comma
    } else if first.contains(';') {
        Sep::Semicolon
    } else if first.contains('\t') {
        Sep::Tab
    } else {
        Sep::Space
    };
    let cells = split(first, sep);
    let header = cells.iter().any(|c| c.parse::<f64>().is_err());
    let layout = if header {
        header_layout(path, first_no, &cells)?
    } else {
        plain_layout(path, first_no, &cells)?
    };
    let data = std::iter::once((first_no, first))
        .filter(|_| !header)
        .chain(lines);
    read_rows(path, sep, &layout, data)
}

/// The roles of `Layout::col`, in order.
const ROLES: [Role; 7] = [
    Role::X,
    Role::Y,
    Role::U,
    Role::V,
    Role::Exx,
    Role::Eyy,
    Role::Exy,
];

/// Where a table's values are: the column of each of [`ROLES`], the column names, the declared
/// units and the `status` column.
struct Layout {
    col: [Option<usize>; 7],
    names: Vec<String>,
    coord_unit: Option<Unit>,
    disp_unit: Option<Unit>,
    status_col: Option<usize>,
    /// The `std` column and its declared unit.
    std_col: Option<(usize, Option<Unit>)>,
}

/// The layout a header line declares (line `first_no`, split into `cells`).
fn header_layout(path: &Path, first_no: usize, cells: &[&str]) -> Result<Layout> {
    let mut col = [None::<usize>; 7];
    let mut names: Vec<String> = Vec::new();
    let mut status_col = None;
    let mut std_col: Option<(usize, Option<Unit>)> = None;
    // Declared unit of every column.
    let mut units: Vec<Option<Unit>> = Vec::new();
    for (j, c) in cells.iter().enumerate() {
        let (role, unit) = classify(c).map_err(|u| {
            Error::parse(
                path,
                first_no,
                format!(
                    "column {} (`{c}`): unknown unit `{u}` (known: mm, px, m, um)",
                    j + 1
                ),
            )
        })?;
        names.push(c.trim().to_string());
        units.push(unit);
        if role == Role::Status {
            status_col = Some(j);
            continue;
        }
        if role == Role::Std {
            // A calibrated export's std_mm beside its std in px: the mm column is read.
            if std_col.is_none_or(|(_, u)| u != Some(Unit::Mm)) {
                std_col = Some((j, unit));
            }
            continue;
        }
        let Some(r) = ROLES.iter().position(|&r| r == role) else {
            continue;
        };
        match col[r] {
            None => col[r] = Some(j),
            // A calibrated export: the mm column beside one in other units wins.
            Some(k) if (units[k] == Some(Unit::Mm)) != (unit == Some(Unit::Mm)) => {
                if unit == Some(Unit::Mm) {
                    col[r] = Some(j);
                }
            }
            Some(_) => {
                return Err(Error::parse(
                    path,
                    first_no,
                    format!(
                        "column {} (`{c}`): a second `{}` column",
                        j + 1,
                        role.name()
                    ),
                ))
            }
        }
    }
    for r in 0..4 {
        if col[r].is_none() {
            return Err(Error::parse(
                path,
                first_no,
                format!(
                    "header lacks a `{}` column (found: {}); expected columns x, y, u, v",
                    ROLES[r].name(),
                    names.join(", ")
                ),
            ));
        }
    }
    let mut layout = Layout {
        col,
        names,
        coord_unit: None,
        disp_unit: None,
        status_col,
        std_col,
    };
    declared_units(path, first_no, &units, &mut layout)?;
    Ok(layout)
}

/// The units of the coordinate and the displacement columns (the two of each kind must agree).
/// fpz dic's own CSV (`zncc` and `status` columns): its undeclared x, y, u, v are pixels.
fn declared_units(
    path: &Path,
    first_no: usize,
    units: &[Option<Unit>],
    layout: &mut Layout,
) -> Result<()> {
    let names = &layout.names;
    let fpz_dic =
        layout.status_col.is_some() && names.iter().any(|n| n.eq_ignore_ascii_case("zncc"));
    if let Some((_, unit)) = layout.std_col.as_mut() {
        *unit = unit.or(fpz_dic.then_some(Unit::Px));
    }
    for (r, j) in layout.col.iter().take(4).enumerate() {
        let j = j.expect("checked");
        let unit = units[j].or(fpz_dic.then_some(Unit::Px));
        let slot = if r < 2 {
            &mut layout.coord_unit
        } else {
            &mut layout.disp_unit
        };
        if let Some(u) = unit {
            match *slot {
                Some(prev) if prev != u => {
                    return Err(Error::parse(
                        path,
                        first_no,
                        format!(
                        "column {} (`{}`): unit {u:?} differs from the other {} column's {prev:?}",
                        j + 1,
                        names[j],
                        if r < 2 { "coordinate" } else { "displacement" }
                    ),
                    ))
                }
                _ => *slot = Some(u),
            }
        }
    }
    Ok(())
}

/// The layout of a table without header: `x y u v [exx eyy exy]` by position.
fn plain_layout(path: &Path, first_no: usize, cells: &[&str]) -> Result<Layout> {
    if cells.len() < 4 {
        return Err(Error::parse(
            path,
            first_no,
            format!(
                "{} columns; a table without header needs x y u v [exx eyy exy]",
                cells.len()
            ),
        ));
    }
    let mut col = [None::<usize>; 7];
    for (r, c) in col.iter_mut().enumerate() {
        if r < cells.len() {
            *c = Some(r);
        }
    }
    let mut names: Vec<String> = ["x", "y", "u", "v", "exx", "eyy", "exy"]
        .iter()
        .take(cells.len().min(7))
        .map(|s| s.to_string())
        .collect();
    names.resize(cells.len(), "other".into());
    Ok(Layout {
        col,
        names,
        coord_unit: None,
        disp_unit: None,
        status_col: None,
        std_col: None,
    })
}

/// The points of the data lines (line number, text).
fn read_rows<'a>(
    path: &Path,
    sep: Sep,
    layout: &Layout,
    data: impl Iterator<Item = (usize, &'a str)>,
) -> Result<RawField> {
    let (col, names) = (&layout.col, &layout.names);
    let has_strain = col[4..].iter().all(|c| c.is_some());
    let mut out = RawField {
        coord_unit: layout.coord_unit,
        disp_unit: layout.disp_unit,
        strain: has_strain.then(Vec::new),
        std: layout.std_col.map(|_| Vec::new()),
        std_unit: layout.std_col.and_then(|(_, u)| u),
        ..RawField::default()
    };
    let width = names.len();
    for (ln, line) in data {
        let cells = split(line, sep);
        if let Some(j) = layout.status_col.filter(|&j| j < cells.len()) {
            let st = cells[j].trim_matches('"');
            if !(st.eq_ignore_ascii_case("ok") || st == "0") {
                out.skipped += 1;
                continue;
            }
        }
        if cells.len() < width {
            return Err(Error::parse(
                path,
                ln,
                format!(
                    "{} columns, expected {width} ({}): column {} (`{}`) is missing",
                    cells.len(),
                    names.join(", "),
                    cells.len() + 1,
                    names[cells.len()]
                ),
            ));
        }
        let value = |r: usize| -> Result<f64> {
            let j = col[r].expect("checked");
            let c = cells[j];
            match c.parse::<f64>() {
                Ok(v) if v.is_finite() => Ok(v),
                Ok(v) => Err(Error::parse(
                    path,
                    ln,
                    format!("column {} (`{}`): value {v} is not finite", j + 1, names[j]),
                )),
                Err(_) => Err(Error::parse(
                    path,
                    ln,
                    format!("column {} (`{}`): `{c}` is not a number", j + 1, names[j]),
                )),
            }
        };
        out.xy.push([value(0)?, value(1)?]);
        out.uv.push([value(2)?, value(3)?]);
        if let Some(s) = out.strain.as_mut() {
            s.push([value(4)?, value(5)?, value(6)?]);
        }
        if let (Some(s), Some((j, _))) = (out.std.as_mut(), layout.std_col) {
            s.push(
                cells
                    .get(j)
                    .and_then(|c| c.parse::<f64>().ok())
                    .unwrap_or(f64::NAN),
            );
        }
        out.line.push(ln);
    }
    if out.xy.is_empty() {
        return Err(Error::input(if out.skipped > 0 {
            format!(
                "{}: no usable rows (all {} rows have a `status` other than ok)",
                path.display(),
                out.skipped
            )
        } else {
            format!("{}: a header but no data rows", path.display())
        }));
    }
    Ok(out)
}

/// The unit a user names on the command line (`mm`, `px`, `m`, `um`).
pub fn parse_unit(s: &str) -> Result<Unit> {
    Unit::parse(s).ok_or_else(|| Error::input(format!("unit `{s}`: expected mm, px, m or um")))
}
