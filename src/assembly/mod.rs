//! Assembly: K = Σ_e Lₑᵀ Kₑ Lₑ (Lₑ the gather from the global dofs to a cell's local dofs,
//! in [`cell_dofs`] order), scattered through the slots of one free-dof [`Pattern`].

mod pattern;

pub use pattern::{mat_vec, Pattern};

/// Global dofs of a cell in local order [n0x, n0y, n1x, n1y, …].
pub fn cell_dofs(nodes: &[usize]) -> impl Iterator<Item = usize> + '_ {
    nodes.iter().flat_map(|&n| [2 * n, 2 * n + 1])
}
