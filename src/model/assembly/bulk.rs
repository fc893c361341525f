//! The bulk stiffness: the linear continuum cells assembled once, when the model is built.
//!
//! With the dofs split into free (f) and prescribed (d):
//!   K_bulk = Σ_e Lₑᵀ Kₑ Lₑ on the free pairs,
//!   f_d    = Σ_e (Kₑ)_fd u_d, the force of the prescribed values on the free dofs,
//! and the cells that touch a prescribed dof are kept whole for the reactions
//!   R_d = Σ_e (Kₑ uₑ)_d.

use super::{cell_dofs, Pattern};
use crate::dofs::{DofMap, FIXED};
use crate::element::continuum;
use crate::error::{Error, Result};
use crate::material::elastic::Elastic;
use crate::mesh::Mesh;
use crate::model::BulkCell;
use rayon::prelude::*;

/// Element matrices are computed in parallel in chunks of this many cells and scattered in
/// cell order, so the sums do not depend on the thread count.
const CHUNK: usize = 8192;

/// A cell that touches a prescribed dof: its global dofs and its row-major matrix Kₑ.
pub type BoundaryCell = (Vec<usize>, Vec<f64>);

/// What assembling the continuum cells gives.
pub struct BulkStiffness {
    /// K_bulk values in `pattern` order.
    pub k_bulk: Vec<f64>,
    /// Force on the free dofs from the prescribed values, K_fd u_d.
    pub f_prescribed: Vec<f64>,
    /// The cells that touch a prescribed dof, for [`reactions`].
    pub boundary: Vec<BoundaryCell>,
}

/// Assemble the bulk stiffness of `cells` on `threads` threads.
pub fn assemble(
    mesh: &Mesh,
    dofs: &DofMap,
    pattern: &Pattern,
    cells: &[BulkCell],
    materials: &[Elastic],
    thickness: f64,
    threads: usize,
) -> Result<BulkStiffness> {
    let mut out = BulkStiffness {
        k_bulk: vec![0.0; pattern.nnz()],
        f_prescribed: vec![0.0; dofs.n_free],
        boundary: Vec::new(),
    };
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads.max(1))
        .build()
        .map_err(|e| Error::Numerical(format!("thread pool: {e}")))?;
    for chunk in cells.chunks(CHUNK) {
        let mats: Vec<Result<Vec<f64>>> = pool.install(|| {
            chunk
                .par_iter()
                .map(|b| element_matrix(mesh, b, materials, thickness))
                .collect()
        });
        for (b, ke) in chunk.iter().zip(mats) {
            let ke = ke?;
            pattern.scatter(&mut out.k_bulk, b.cell, &ke);
            let gd: Vec<usize> = cell_dofs(&mesh.cells[b.cell].nodes).collect();
            if gd.iter().any(|&d| dofs.eq[d] == FIXED) {
                add_prescribed_force(dofs, &gd, &ke, &mut out.f_prescribed);
                out.boundary.push((gd, ke));
            }
        }
    }
    Ok(out)
}

/// Kₑ of one continuum cell (row-major), or the element's refusal with the cell named.
fn element_matrix(
    mesh: &Mesh,
    b: &BulkCell,
    materials: &[Elastic],
    thickness: f64,
) -> Result<Vec<f64>> {
    let cell = &mesh.cells[b.cell];
    let coords: Vec<[f64; 2]> = cell.nodes.iter().map(|&n| mesh.nodes[n]).collect();
    continuum::stiffness(b.form, &coords, &materials[b.material], thickness)
        .map(|m| m.k)
        .map_err(|e| {
            Error::input(format!(
                "cell {} ({}, nodes {:?}): {e}",
                b.cell,
                cell.kind.name(),
                cell.nodes
            ))
        })
}

/// f_d[eq(i)] += Σ_j (Kₑ)_ij u_d[j] over the free rows i and prescribed columns j of a cell.
fn add_prescribed_force(dofs: &DofMap, gd: &[usize], ke: &[f64], f_prescribed: &mut [f64]) {
    let n = gd.len();
    for (i, &di) in gd.iter().enumerate() {
        let ei = dofs.eq[di];
        if ei == FIXED {
            continue;
        }
        for (j, &dj) in gd.iter().enumerate() {
            if dofs.eq[dj] == FIXED {
                f_prescribed[ei] += ke[i * n + j] * dofs.prescribed[dj];
            }
        }
    }
}

/// Internal forces of the boundary cells at the prescribed dofs: R_d = Σ_e (Kₑ uₑ)_d, on the
/// full dof vector. With no loads on prescribed dofs these are the support reactions.
pub fn reactions(boundary: &[BoundaryCell], dofs: &DofMap, u_full: &[f64]) -> Vec<f64> {
    let mut r = vec![0.0; dofs.n_total()];
    for (gd, ke) in boundary {
        let n = gd.len();
        for (i, &di) in gd.iter().enumerate() {
            if dofs.eq[di] == FIXED {
                r[di] += (0..n).map(|j| ke[i * n + j] * u_full[gd[j]]).sum::<f64>();
            }
        }
    }
    r
}
