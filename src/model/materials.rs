//! Build step 2, materials: each `[[material]]` is a linear-elastic D on a cell block, and
//! every continuum cell becomes a [`BulkCell`] with its formulation and material.

use crate::element::continuum::Formulation;
use crate::error::{Error, Result};
use crate::material::elastic::Elastic;
use crate::mesh::{CellKind, Mesh};
use crate::scene::Scene;

/// A continuum cell with its formulation and material.
#[derive(Clone, Debug)]
pub struct BulkCell {
    pub cell: usize,
    pub form: Formulation,
    pub material: usize,
}

/// The scene's materials (in scene order) and the continuum cells of `mesh` with theirs.
/// Every cell needs exactly one material; triangles are always T3. Interface cells inserted
/// later are appended to the mesh, so the cell indices found here stay valid.
pub(super) fn assign_materials(
    scene: &Scene,
    mesh: &Mesh,
) -> Result<(Vec<Elastic>, Vec<BulkCell>)> {
    let mut material_of = vec![usize::MAX; mesh.cells.len()];
    let mut materials = Vec::new();
    let mut forms = Vec::new();
    for (i, m) in scene.materials.iter().enumerate() {
        let cells = mesh.groups.cells.get(&m.group).ok_or_else(|| {
            Error::input(format!(
                "material {}: unknown cell block '{}'; the mesh's cell blocks: {}",
                i + 1,
                m.group,
                mesh.groups
                    .cells
                    .keys()
                    .cloned()
                    .collect::<Vec<_>>()
                    .join(", ")
            ))
        })?;
        for &c in cells {
            material_of[c] = i;
        }
        materials.push(Elastic::new(m.e.0, m.nu, m.plane).map_err(Error::input)?);
        forms.push(m.formulation);
    }
    if let Some(c) = (0..mesh.cells.len()).find(|&c| material_of[c] == usize::MAX) {
        return Err(Error::input(format!(
            "cell {c} ({}) belongs to no cell block with a [[material]]",
            mesh.cells[c].kind.name()
        )));
    }
    let bulk = mesh
        .cells
        .iter()
        .enumerate()
        .filter(|(_, c)| c.kind != CellKind::Interface4)
        .map(|(i, c)| BulkCell {
            cell: i,
            form: match c.kind {
                CellKind::Tri3 => Formulation::T3,
                _ => forms[material_of[i]],
            },
            material: material_of[i],
        })
        .collect();
    Ok((materials, bulk))
}
