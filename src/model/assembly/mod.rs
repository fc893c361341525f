//! Assembly: every loop over cells that sums element contributions into global arrays.
//!
//! With Lₑ the gather from the global dofs to a cell's local dofs ([`cell_dofs`] order):
//!   K_bulk = Σ_e Lₑᵀ Kₑ Lₑ                (continuum cells, [`bulk`], once at build),
//!   f_coh  = Σ_e Lₑᵀ fₑ(⟦u⟧; κ)           (interface cells, [`interface`], per state),
//! scattered through the slots of one free-dof [`Pattern`].

pub mod bulk;
pub mod interface;
mod pattern;

pub use pattern::{mat_vec, Pattern};

/// Global dofs of a cell in local order [n0x, n0y, n1x, n1y, …].
pub fn cell_dofs(nodes: &[usize]) -> impl Iterator<Item = usize> + '_ {
    nodes.iter().flat_map(|&n| [2 * n, 2 * n + 1])
}
