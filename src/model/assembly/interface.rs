//! The interface forces: one pass over the cohesive cells of a model at a trial state,
//!   f_coh = Σ_e Lₑᵀ fₑ,  fₑ = ∫ Bᵀ t(⟦u⟧; κ) B_thk dΓ,
//! each cell's 8×8 tangent Kₑ = ∂fₑ/∂uₑ handed to a sink (the solvers scatter it where their
//! unknowns are), and the trial histories and interface energies summed on the way.

use super::cell_dofs;
use crate::cohesive::History;
use crate::dofs::FIXED;
use crate::element::interface_cell::{self, InterfaceEval};
use crate::model::symmetry::{fold_mirror, mirror};
use crate::model::Model;

/// Receives each interface cell's 8×8 tangent: (index in `Model::interfaces`, matrix).
pub type TangentSink<'a> = dyn FnMut(usize, &[[f64; 8]; 8]) + 'a;

/// What one pass over the interface cells gives.
pub struct CohesiveSums {
    /// Trial histories per interface cell and point.
    pub trial: Vec<[History; 2]>,
    /// Energy dissipated so far (N·mm).
    pub dissipated: f64,
    /// Recoverable (elastic) energy stored in the interface (N·mm).
    pub stored: f64,
    /// Whether every cell tangent was symmetric.
    pub symmetric: bool,
}

/// Cohesive forces of `model` added into `f_free` for the full displacement `u_full` and the
/// committed histories; `tangent`, when given, receives each cell's tangent (see
/// [`Model::cohesive`]).
pub fn cohesive_forces(
    model: &Model,
    u_full: &[f64],
    committed: &[[History; 2]],
    f_free: &mut [f64],
    mut tangent: Option<&mut TangentSink>,
) -> CohesiveSums {
    let mut sums = CohesiveSums {
        trial: Vec::with_capacity(model.interfaces.len()),
        dissipated: 0.0,
        stored: 0.0,
        symmetric: true,
    };
    let Some(law) = model.law.as_deref() else {
        return sums;
    };
    let rule_points = interface_cell::integration_points(model.rule);
    for (i, ic) in model.interfaces.iter().enumerate() {
        let ue = model.interface_dofs(i, u_full);
        let mut ev = interface_cell::evaluate(
            &ic.geometry,
            model.rule,
            law,
            &ue,
            &committed[i],
            model.thickness,
        );
        // On a symmetry plane the meshed half carries half of the interface energy.
        let share = if model.symmetry {
            fold_mirror(&mut ev, mirror(ic.geometry.normal));
            0.5
        } else {
            1.0
        };
        let nodes = &model.mesh.cells[ic.cell].nodes;
        for (k, d) in cell_dofs(nodes).enumerate() {
            let e = model.dofs.eq[d];
            if e != FIXED {
                f_free[e] += ev.force[k];
            }
        }
        if let Some(sink) = tangent.as_deref_mut() {
            if !is_symmetric(&ev.stiffness) {
                sums.symmetric = false;
            }
            sink(i, &ev.stiffness);
        }
        add_stored_energy(
            &mut sums.stored,
            &ev,
            rule_points,
            share,
            ic.geometry.length,
            model.thickness,
        );
        sums.trial
            .push([ev.points[0].history, ev.points[1].history]);
        sums.dissipated += ev.dissipated;
    }
    sums
}

/// |K_ab − K_ba| ≤ 10⁻¹² max|K| for every pair.
fn is_symmetric(k: &[[f64; 8]; 8]) -> bool {
    let kmax = k.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
    !(0..8).any(|a| (0..a).any(|b| (k[a][b] - k[b][a]).abs() > 1e-12 * kmax))
}

/// Recoverable energy of one cell added into `stored` point by point, in the order of the
/// rule: stored += share · ½ t·δ · w_p · L/2 · B (secant unloading; ∫ dΓ = Σ w L/2 B).
fn add_stored_energy(
    stored: &mut f64,
    ev: &InterfaceEval,
    rule_points: &[(f64, f64)],
    share: f64,
    length: f64,
    thickness: f64,
) {
    for (p, &(_, w)) in ev.points.iter().zip(rule_points) {
        let t = p.traction;
        let d = p.jump;
        *stored += share * 0.5 * (t[0] * d[0] + t[1] * d[1]) * w * 0.5 * length * thickness;
    }
}
