//! The half model's mirror and the maps between the free unknowns and full vectors it enters.
//!
//! On a symmetry plane (`[interface] symmetry = true`) only one half is meshed; the plus face
//! of every interface cell is the image of its minus face, u⁺ = M u⁻ with M = I − 2 n nᵀ the
//! reflection about the plane. The plus copies are fixed in the dof map and filled in from
//! their twins; each interface cell is folded onto its minus face and carries half the energy.

use super::Model;
use crate::dofs::FIXED;
use crate::element::interface_cell::InterfaceEval;
use crate::model::assembly::cell_dofs;

/// Reflection about a line with unit normal n: M = I − 2 n nᵀ.
pub(crate) fn mirror(n: [f64; 2]) -> [[f64; 2]; 2] {
    [
        [1.0 - 2.0 * n[0] * n[0], -2.0 * n[0] * n[1]],
        [-2.0 * n[1] * n[0], 1.0 - 2.0 * n[1] * n[1]],
    ]
}

/// Fold an interface evaluation onto the minus face of a half model with u⁺ = M u⁻:
/// Π_half = ½ Π(u⁻, M u⁻), so f⁻ = ½ Tᵀ f and K⁻⁻ = ½ Tᵀ K T with u_e = T u⁻,
/// T = [I; blockdiag(M, M)]; the dissipation is halved too.
pub(crate) fn fold_mirror(ev: &mut InterfaceEval, m: [[f64; 2]; 2]) {
    let mut t = [[0.0; 4]; 8];
    for (k, row) in t.iter_mut().enumerate().take(4) {
        row[k] = 1.0;
    }
    for node in 0..2 {
        for i in 0..2 {
            for j in 0..2 {
                t[4 + 2 * node + i][2 * node + j] = m[i][j];
            }
        }
    }
    let (f, k) = (ev.force, ev.stiffness);
    let mut f_new = [0.0; 8];
    let mut k_new = [[0.0; 8]; 8];
    for a in 0..4 {
        f_new[a] = 0.5 * (0..8).map(|r| t[r][a] * f[r]).sum::<f64>();
        for b in 0..4 {
            let mut s = 0.0;
            for r in 0..8 {
                for c in 0..8 {
                    s += t[r][a] * k[r][c] * t[c][b];
                }
            }
            k_new[a][b] = 0.5 * s;
        }
    }
    ev.force = f_new;
    ev.stiffness = k_new;
    ev.dissipated *= 0.5;
}

impl Model {
    /// Element dof values of an interface cell from the full displacement vector (on a
    /// symmetry plane the plus face is the mirror image of the minus face).
    pub fn interface_dofs(&self, i: usize, u_full: &[f64]) -> [f64; 8] {
        let nodes = &self.mesh.cells[self.interfaces[i].cell].nodes;
        let mut ue = [0.0; 8];
        for (k, d) in cell_dofs(nodes).enumerate() {
            ue[k] = u_full[d];
        }
        if self.symmetry {
            let m = mirror(self.interfaces[i].geometry.normal);
            for k in 0..2 {
                let (x, y) = (ue[2 * k], ue[2 * k + 1]);
                ue[4 + 2 * k] = m[0][0] * x + m[0][1] * y;
                ue[5 + 2 * k] = m[1][0] * x + m[1][1] * y;
            }
        }
        ue
    }

    /// The full displacement vector, with mirrored plus faces on a symmetry plane.
    pub fn expand(&self, u: &[f64], u_full: &mut [f64]) {
        self.dofs.expand(u, u_full);
        self.mirror_plus_faces(u_full);
    }

    /// On a half model, the plus face of every interface cell is the mirror image of its minus
    /// face: u⁺ = M u⁻.
    fn mirror_plus_faces(&self, u_full: &mut [f64]) {
        if !self.symmetry {
            return;
        }
        for ic in &self.interfaces {
            let m = mirror(ic.geometry.normal);
            let n = &self.mesh.cells[ic.cell].nodes;
            for k in 0..2 {
                let (x, y) = (u_full[2 * n[k]], u_full[2 * n[k] + 1]);
                u_full[2 * n[2 + k]] = m[0][0] * x + m[0][1] * y;
                u_full[2 * n[2 + k] + 1] = m[1][0] * x + m[1][1] * y;
            }
        }
    }

    /// [`Model::expand`] on the nodes of the interface cells only (all that `cohesive`
    /// reads), for solvers whose unknowns are the interface dofs.
    pub fn expand_interface(&self, u: &[f64], u_full: &mut [f64]) {
        for ic in &self.interfaces {
            for d in cell_dofs(&self.mesh.cells[ic.cell].nodes) {
                let e = self.dofs.eq[d];
                u_full[d] = if e == FIXED {
                    self.dofs.prescribed[d]
                } else {
                    u[e]
                };
            }
        }
        self.mirror_plus_faces(u_full);
    }

    /// The gradient g on the free dofs of the linear functional Σ w·u_full[2·node + comp]
    /// over `terms` (node, comp, w), so that gᵀu = the functional of `expand(u)` when the
    /// prescribed values are zero; a mirrored node of a half model counts through its partner
    /// (u⁺ = M u⁻).
    pub fn functional_gradient(&self, terms: &[(usize, usize, f64)]) -> Vec<f64> {
        let mut partner = std::collections::HashMap::new();
        if self.symmetry {
            for ic in &self.interfaces {
                let n = &self.mesh.cells[ic.cell].nodes;
                for k in 0..2 {
                    partner.insert(n[2 + k], (n[k], mirror(ic.geometry.normal)));
                }
            }
        }
        let mut g = vec![0.0; self.dofs.n_free];
        let mut add = |node: usize, comp: usize, w: f64| {
            let e = self.dofs.eq[2 * node + comp];
            if e != FIXED {
                g[e] += w;
            }
        };
        for &(node, comp, w) in terms {
            match partner.get(&node) {
                Some(&(p, m)) => (0..2).for_each(|c| add(p, c, w * m[comp][c])),
                None => add(node, comp, w),
            }
        }
        g
    }
}
