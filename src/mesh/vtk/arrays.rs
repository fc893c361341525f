//! The points and named data arrays of a VTK file, all pieces appended: what a run's step
//! fields (`displacement`, the interface cell arrays) and measured VTK point data are read as.
//!
//! The arrays are the numeric data arrays (not field data) of the first piece; a later piece
//! appends its values to the array of the same name, which must keep its component count.
//! Every array must hold one tuple per point (point data) or cell (cell data) of its piece.

use std::path::Path;

use vtkio::model::Attribute;

use super::file::VtkFile;
use crate::error::{Error, Result};

/// A data array read from a VTK file: name, components per entry, values (row-major).
#[derive(Clone, Debug)]
pub struct Array {
    pub name: String,
    pub components: usize,
    pub values: Vec<f64>,
}

/// Points (x, y, z) and the point and cell data arrays of a VTK file (all pieces appended).
#[derive(Clone, Debug, Default)]
pub struct VtkArrays {
    pub points: Vec<[f64; 3]>,
    pub point: Vec<Array>,
    pub cell: Vec<Array>,
}

impl VtkArrays {
    /// The arrays of a parsed file; `path` names it in errors.
    pub fn of(path: &Path, vtk: &VtkFile) -> Result<VtkArrays> {
        let file = path.display().to_string();
        let mut out = VtkArrays::default();
        for p in &vtk.pieces {
            let base_points = out.points.len();
            let base_cells = out
                .cell
                .first()
                .map_or(0, |a| a.values.len() / a.components.max(1));
            out.points.extend_from_slice(&p.points);
            let n_cells = p.topology.cell_count();
            append_arrays(
                &file,
                &mut out.point,
                &p.point_data,
                p.points.len(),
                base_points,
            )?;
            append_arrays(&file, &mut out.cell, &p.cell_data, n_cells, base_cells)?;
        }
        Ok(out)
    }

    /// The first point array whose name matches one of `names` (case-insensitive).
    pub fn point_array(&self, names: &[&str]) -> Option<&Array> {
        names
            .iter()
            .find_map(|n| self.point.iter().find(|a| a.name.eq_ignore_ascii_case(n)))
    }
}

/// Parses a VTK file's bytes and returns its points and data arrays.
pub fn read_arrays(path: &Path, bytes: &[u8]) -> Result<VtkArrays> {
    VtkArrays::of(path, &VtkFile::parse(path, bytes)?)
}

/// Appends the data arrays of one piece (`n` tuples each) to `into`, whose arrays hold `base`
/// tuples from the earlier pieces.
fn append_arrays(
    file: &str,
    into: &mut Vec<Array>,
    attrs: &[Attribute],
    n: usize,
    base: usize,
) -> Result<()> {
    for a in attrs {
        let Attribute::DataArray(d) = a else { continue };
        let components = d.elem.num_comp() as usize;
        let Some(values) = d.data.cast_into::<f64>() else {
            continue;
        };
        if components == 0 || values.len() != components * n {
            return Err(Error::input(format!(
                "{file}: data array `{}` has {} values, expected {} × {n}",
                d.name,
                values.len(),
                components
            )));
        }
        match into.iter_mut().find(|x| x.name == d.name) {
            Some(x) if x.components == components => x.values.extend(values),
            Some(_) => {
                return Err(Error::input(format!(
                    "{file}: data array `{}` changes its component count between pieces",
                    d.name
                )))
            }
            None if base == 0 => into.push(Array {
                name: d.name.clone(),
                components,
                values,
            }),
            None => {}
        }
    }
    Ok(())
}
