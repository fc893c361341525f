//! The crack state along the interface: traction-free length (fully separated, open points),
//! process-zone length (softening points), and the real and fictitious crack tips.
//!
//! Interface cells are in curve order from the curve's start (for the generated beam: the notch
//! tip). Each integration point stands for its share w·L/2 of its cell; the lengths are sums of
//! those shares, the tips the farthest point of each kind from the start, as arc length along
//! the curve.

use crate::cohesive::PointState;
use crate::element::interface_cell;
use crate::model::Model;
use crate::solver::newton::State;

#[derive(Clone, Debug, Default, serde::Serialize)]
pub struct CrackState {
    /// Length of the interface that is fully separated and open (no traction), mm.
    pub traction_free_length_mm: f64,
    /// Length of the interface that is softening (transmits a reduced traction), mm.
    pub process_zone_length_mm: f64,
    /// Arc length from the curve start to the farthest damaged point (the fictitious tip), mm.
    pub crack_tip_mm: f64,
    /// Arc length to the farthest traction-free point (the real tip; 0 if none), mm.
    pub real_crack_tip_mm: f64,
    /// Coordinates of the fictitious crack tip.
    pub crack_tip_xy: [f64; 2],
    /// Opening at the curve start (the crack-tip opening displacement at the notch tip), mm.
    pub ctod_mm: f64,
}

pub fn crack_state(model: &Model, state: &State) -> CrackState {
    let mut cs = CrackState::default();
    let Some(law) = model.law.as_deref() else {
        return cs;
    };
    let mut u_full = vec![0.0; model.dofs.n_total()];
    model.expand_interface(&state.u, &mut u_full);
    let points = interface_cell::integration_points(model.rule);
    let mut s0 = 0.0; // arc length at the start of the cell
    for (i, ic) in model.interfaces.iter().enumerate() {
        let g = &ic.geometry;
        let ue = model.interface_dofs(i, &u_full);
        let hist = state.history.get(i).copied().unwrap_or_default();
        for (k, &(xi, w)) in points.iter().enumerate() {
            let jump = interface_cell::local_jump(g, xi, &ue);
            let share = w * 0.5 * g.length;
            let s = s0 + 0.5 * (xi + 1.0) * g.length;
            let st = law.state(jump, &hist[k]);
            if i == 0 && k == 0 {
                cs.ctod_mm = jump[0];
            }
            match st {
                PointState::TractionFree => {
                    cs.traction_free_length_mm += share;
                    cs.real_crack_tip_mm = cs.real_crack_tip_mm.max(s);
                }
                PointState::Softening => cs.process_zone_length_mm += share,
                _ => {}
            }
            let damaged = matches!(st, PointState::TractionFree | PointState::Softening)
                || hist[k].kappa > law.strength() / law.normal_stiffness();
            if damaged && s >= cs.crack_tip_mm {
                cs.crack_tip_mm = s;
                let t = 0.5 * (xi + 1.0);
                let (a, b) = (g.midpoint[0], g.midpoint[1]);
                cs.crack_tip_xy = [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])];
            }
        }
        s0 += g.length;
    }
    cs
}
