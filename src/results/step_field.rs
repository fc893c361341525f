//! One state of a finished run read from its `.vtu` (a step of a path-following run, or the
//! `fields.vtu` of a linear one): the mesh (interface cells come back as zero-area quads
//! `[m0, m1, p1, p0]`), the point array `displacement` and the interface cell arrays, all from
//! one parse by the VTK reader ([`crate::mesh::vtk`]).

use std::collections::BTreeMap;
use std::path::Path;

use crate::error::{Error, Result};
use crate::mesh::vtk::arrays::VtkArrays;
use crate::mesh::vtk::file::VtkFile;
use crate::mesh::vtk::to_mesh::to_mesh;
use crate::mesh::Mesh;

/// One state of a run: mesh, nodal displacement and the interface cell data.
#[derive(Clone, Debug)]
pub struct StepField {
    pub mesh: Mesh,
    /// (u_x, u_y) per node, mm.
    pub displacement: Vec<[f64; 2]>,
    /// Cell arrays (1 component) by name, e.g. `opening`, `traction_n`, `interface_state`.
    pub cell_scalars: BTreeMap<String, Vec<f64>>,
}

impl StepField {
    /// Reads a `.vtu` written by fpz: the mesh and the point array `displacement`.
    pub fn read(path: &Path) -> Result<Self> {
        let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
        let vtk = VtkFile::parse(path, &bytes)?;
        let mesh = to_mesh(path, &vtk)?;
        let arrays = VtkArrays::of(path, &vtk)?;
        let d = arrays.point_array(&["displacement"]).ok_or_else(|| {
            Error::input(format!("{}: no point array `displacement`", path.display()))
        })?;
        if d.components < 2 || d.values.len() != d.components * mesh.nodes.len() {
            return Err(Error::input(format!(
                "{}: point array `displacement` does not hold one vector per node",
                path.display()
            )));
        }
        let displacement = d
            .values
            .chunks_exact(d.components)
            .map(|c| [c[0], c[1]])
            .collect();
        let cell_scalars = arrays
            .cell
            .iter()
            .filter(|a| a.components == 1 && a.values.len() == mesh.cells.len())
            .map(|a| (a.name.clone(), a.values.clone()))
            .collect();
        Ok(StepField {
            mesh,
            displacement,
            cell_scalars,
        })
    }
}
