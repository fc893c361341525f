//! A static lattice's tangent against central differences of its f_int along a direction:
//! K v beside (f_int(Δ + h v) − f_int(Δ − h v)) / 2h.

use fpz::bpm::static_lattice::{Evaluation, StaticLattice};

/// The evaluations at Δ and Δ ± h v, and K v (K at Δ).
pub struct Directional {
    pub at: Evaluation,
    pub plus: Evaluation,
    pub minus: Evaluation,
    pub kv: Vec<f64>,
}

impl Directional {
    /// The central difference of f_int's equation e.
    pub fn difference(&self, e: usize, h: f64) -> f64 {
        (self.plus.f_int[e] - self.minus.f_int[e]) / (2.0 * h)
    }
}

pub fn directional(
    lattice: &StaticLattice,
    eval: impl Fn(&[f64]) -> Evaluation,
    delta: &[f64],
    v: &[f64],
    h: f64,
) -> Directional {
    let shifted = |sign: f64| -> Vec<f64> {
        (delta.iter().zip(v))
            .map(|(d, v)| d + sign * h * v)
            .collect()
    };
    let at = eval(delta);
    let k = lattice.matrix(&at.values);
    let mut kv = vec![0.0; lattice.n];
    for (j, vj) in v.iter().enumerate() {
        for (i, value) in k.row_idx_of_col(j).zip(k.val_of_col(j)) {
            kv[i] += value * vj;
        }
    }
    Directional {
        plus: eval(&shifted(1.0)),
        minus: eval(&shifted(-1.0)),
        at,
        kv,
    }
}
