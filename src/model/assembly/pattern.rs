//! The sparsity pattern of the free-dof matrix, built once from the cell connectivity; every
//! cell gets the list of value slots its local matrix scatters into, so assembling is a
//! scatter-add with no search and no allocation.

use super::cell_dofs;
use crate::dofs::{DofMap, FIXED};
use crate::mesh::Mesh;
use faer::sparse::{SparseColMatRef, SymbolicSparseColMat};

const NO_SLOT: u32 = u32::MAX;

/// The free-dof sparsity pattern (both triangles, sorted rows) and the scatter slots.
pub struct Pattern {
    pub symbolic: SymbolicSparseColMat<usize>,
    slots: Vec<u32>,
    offsets: Vec<usize>,
}

impl Pattern {
    pub fn new(mesh: &Mesh, dofs: &DofMap) -> Self {
        // Node adjacency through cells (including the node itself), sorted.
        let n_nodes = mesh.nodes.len();
        let mut adj: Vec<Vec<u32>> = vec![Vec::new(); n_nodes];
        for cell in &mesh.cells {
            for &a in &cell.nodes {
                adj[a].extend(cell.nodes.iter().map(|&b| b as u32));
            }
        }
        for list in adj.iter_mut() {
            list.sort_unstable();
            list.dedup();
        }
        // Columns in equation order: equations are numbered node by node, so the rows of
        // each column come out sorted.
        let n = dofs.n_free;
        let mut col_ptr = Vec::with_capacity(n + 1);
        let mut row_idx = Vec::new();
        col_ptr.push(0);
        for (d, &e) in dofs.eq.iter().enumerate() {
            if e == FIXED {
                continue;
            }
            for &m in &adj[d / 2] {
                for comp in 0..2 {
                    let r = dofs.eq[2 * m as usize + comp];
                    if r != FIXED {
                        row_idx.push(r);
                    }
                }
            }
            col_ptr.push(row_idx.len());
        }
        drop(adj);
        let symbolic = SymbolicSparseColMat::new_checked(n, n, col_ptr, None, row_idx);
        // Slots: position of (row = eq(dof_i), col = eq(dof_j)) in the value array.
        let (cp, ri) = (symbolic.col_ptr(), symbolic.row_idx());
        let mut offsets = Vec::with_capacity(mesh.cells.len() + 1);
        let mut slots = Vec::new();
        offsets.push(0);
        for cell in &mesh.cells {
            let local: Vec<usize> = cell_dofs(&cell.nodes).map(|d| dofs.eq[d]).collect();
            for &ei in &local {
                for &ej in &local {
                    if ei == FIXED || ej == FIXED {
                        slots.push(NO_SLOT);
                        continue;
                    }
                    let col = &ri[cp[ej]..cp[ej + 1]];
                    let k = col
                        .binary_search(&ei)
                        .expect("pattern holds every cell pair");
                    slots.push((cp[ej] + k) as u32);
                }
            }
            offsets.push(slots.len());
        }
        Pattern {
            symbolic,
            slots,
            offsets,
        }
    }

    pub fn nnz(&self) -> usize {
        self.symbolic.row_idx().len()
    }

    pub fn n(&self) -> usize {
        self.symbolic.nrows()
    }

    /// values[slot] += Kₑ[i][j] for the free pairs of cell `c`; `ke` is row-major n × n.
    #[inline]
    pub fn scatter(&self, values: &mut [f64], c: usize, ke: &[f64]) {
        let slots = &self.slots[self.offsets[c]..self.offsets[c + 1]];
        debug_assert_eq!(slots.len(), ke.len());
        for (&s, &k) in slots.iter().zip(ke) {
            if s != NO_SLOT {
                values[s as usize] += k;
            }
        }
    }

    pub fn matrix<'a>(&'a self, values: &'a [f64]) -> SparseColMatRef<'a, usize, f64> {
        SparseColMatRef::new(self.symbolic.as_ref(), values)
    }
}

/// y = A x for a pattern matrix (both triangles stored).
pub fn mat_vec(pattern: &Pattern, values: &[f64], x: &[f64], y: &mut [f64]) {
    let (cp, ri) = (pattern.symbolic.col_ptr(), pattern.symbolic.row_idx());
    y.iter_mut().for_each(|v| *v = 0.0);
    for j in 0..pattern.n() {
        let xj = x[j];
        if xj == 0.0 {
            continue;
        }
        for k in cp[j]..cp[j + 1] {
            y[ri[k]] += values[k] * xj;
        }
    }
}
