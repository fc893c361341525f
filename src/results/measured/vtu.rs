//! Measured points from VTK files (`.vtu`, `.vtp`, legacy `.vtk`): the points are the
//! measurement positions, the first point array named `displacement`, `u` or `U` (any case; 2
//! or 3 components) holds (u, v). Strains are not read. Units are not declared in VTK files:
//! `ImportOptions::unit` applies. A point array `status` (fpz dic's `.vtu`: 0 = ok) keeps only
//! the points with status 0; the others are skipped and counted. A non-finite value of a kept
//! point is an error naming the point.

use std::path::Path;

use super::RawField;
use crate::error::{Error, Result};
use crate::mesh::vtk::arrays::read_arrays;

/// Reads a measured VTK file (see the module docs).
pub fn read(path: &Path) -> Result<RawField> {
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    let a = read_arrays(path, &bytes)?;
    let file = path.display();
    let d = a.point_array(&["displacement", "u"]).ok_or_else(|| {
        Error::input(format!(
            "{file}: no point array `displacement` or `u` (found: {})",
            a.point
                .iter()
                .map(|x| x.name.as_str())
                .collect::<Vec<_>>()
                .join(", ")
        ))
    })?;
    if d.components < 2 {
        return Err(Error::input(format!(
            "{file}: point array `{}` has {} component(s), expected a vector",
            d.name, d.components
        )));
    }
    let status = a
        .point_array(&["status"])
        .filter(|s| s.components == 1 && s.values.len() == a.points.len());
    let mut out = RawField::default();
    for (i, (p, u)) in a
        .points
        .iter()
        .zip(d.values.chunks_exact(d.components))
        .enumerate()
    {
        if status.is_some_and(|s| s.values[i] != 0.0) {
            out.skipped += 1;
            continue;
        }
        if !(p[0].is_finite() && p[1].is_finite() && u[0].is_finite() && u[1].is_finite()) {
            return Err(Error::input(format!(
                "{file}: point {i}: non-finite coordinate or `{}` value",
                d.name
            )));
        }
        out.xy.push([p[0], p[1]]);
        out.uv.push([u[0], u[1]]);
        out.line.push(0);
    }
    if out.xy.is_empty() {
        return Err(Error::input(format!(
            "{file}: no points{}",
            if out.skipped > 0 {
                format!(" with status 0 (all {} flagged)", out.skipped)
            } else {
                String::new()
            }
        )));
    }
    Ok(out)
}
