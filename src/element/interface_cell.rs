//! The 4-node zero-thickness cohesive interface element (small strain, reference geometry).
//!
//! Nodes `[m0, m1, p0, p1]`: m0 → m1 on the minus face, p_i the twin of m_i on the plus face.
//! Element dofs u_e = [u_m0x, u_m0y, u_m1x, u_m1y, u_p0x, u_p0y, u_p1x, u_p1y].
//!
//! * Mid-surface x̄_i = ½ (x_mi + x_pi); L = |x̄_1 − x̄_0|; e_t = (x̄_1 − x̄_0)/L;
//!   e_n = (−e_t,y, e_t,x), pointing from the minus to the plus face.
//! * Jump at ξ ∈ [−1, 1]: ⟦u⟧ = Σ_i N_i(ξ) (u_pi − u_mi), N_0 = (1 − ξ)/2, N_1 = (1 + ξ)/2;
//!   local jump δ = (δ_n, δ_t) = (e_n·⟦u⟧, e_t·⟦u⟧) = B u_e, B is 2×8.
//! * f_e = b ∫ Bᵀ t dΓ, K_e = b ∫ Bᵀ (∂t/∂δ) B dΓ, dΓ = (L/2) dξ, b the thickness (mm).
//!   Dissipated energy (N·mm) = b Σ_q w_q (L/2) D_q.
//! * Rules: Lobatto (2-point Newton–Cotes at ξ = ±1, the default: each point sits on a node
//!   pair, so the tangent couples no two node pairs and a high penalty gives no traction
//!   oscillations) and Gauss (ξ = ±1/√3, exact for the quadratic integrands of the elastic
//!   range, but couples the node pairs).

use crate::cohesive::{CohesiveLaw, History, PointState};
use serde::Deserialize;

/// Integration rule along the interface.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum InterfaceRule {
    /// 2-point Newton–Cotes (trapezoid) at the node pairs, ξ = ±1.
    #[default]
    Lobatto,
    /// 2-point Gauss, ξ = ±1/√3.
    Gauss,
}

const LOBATTO_POINTS: [(f64, f64); 2] = [(-1.0, 1.0), (1.0, 1.0)];
/// 1/√3.
const GAUSS_XI: f64 = 0.577_350_269_189_625_8;
const GAUSS_POINTS: [(f64, f64); 2] = [(-GAUSS_XI, 1.0), (GAUSS_XI, 1.0)];

/// (ξ, weight) of the rule; the weights add up to 2.
pub fn integration_points(rule: InterfaceRule) -> &'static [(f64, f64)] {
    match rule {
        InterfaceRule::Lobatto => &LOBATTO_POINTS,
        InterfaceRule::Gauss => &GAUSS_POINTS,
    }
}

/// The mid-surface geometry of one element.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct InterfaceGeometry {
    /// L (mm).
    pub length: f64,
    /// e_n, from the minus to the plus face.
    pub normal: [f64; 2],
    /// e_t, from node pair 0 to node pair 1.
    pub tangent: [f64; 2],
    /// x̄_0, x̄_1 (mm).
    pub midpoint: [[f64; 2]; 2],
}

impl InterfaceGeometry {
    /// From the reference coordinates of `[m0, m1, p0, p1]`; an element of zero length
    /// (or with non-finite coordinates) is an error.
    pub fn new(coords: &[[f64; 2]; 4]) -> Result<Self, String> {
        if coords.iter().flatten().any(|c| !c.is_finite()) {
            return Err(format!(
                "interface element has a non-finite coordinate: {coords:?}"
            ));
        }
        let mid = |i: usize| {
            [
                0.5 * (coords[i][0] + coords[i + 2][0]),
                0.5 * (coords[i][1] + coords[i + 2][1]),
            ]
        };
        let midpoint = [mid(0), mid(1)];
        let d = [
            midpoint[1][0] - midpoint[0][0],
            midpoint[1][1] - midpoint[0][1],
        ];
        let length = d[0].hypot(d[1]);
        let scale = coords
            .iter()
            .flatten()
            .fold(0.0_f64, |m, c| m.max(c.abs()))
            .max(f64::MIN_POSITIVE);
        if length <= 1e-12 * scale {
            return Err(format!(
                "interface element has zero length (node pairs coincide): {coords:?}"
            ));
        }
        let tangent = [d[0] / length, d[1] / length];
        let normal = [-tangent[1], tangent[0]];
        Ok(InterfaceGeometry {
            length,
            normal,
            tangent,
            midpoint,
        })
    }

    /// A global vector in local components (n·v, t·v).
    pub fn to_local(&self, v: [f64; 2]) -> [f64; 2] {
        [
            self.normal[0] * v[0] + self.normal[1] * v[1],
            self.tangent[0] * v[0] + self.tangent[1] * v[1],
        ]
    }

    /// Local components (n, t) as a global vector n e_n + t e_t.
    pub fn to_global(&self, local: [f64; 2]) -> [f64; 2] {
        [
            local[0] * self.normal[0] + local[1] * self.tangent[0],
            local[0] * self.normal[1] + local[1] * self.tangent[1],
        ]
    }
}

/// N_0(ξ), N_1(ξ).
pub fn shape_functions(xi: f64) -> [f64; 2] {
    [0.5 * (1.0 - xi), 0.5 * (1.0 + xi)]
}

/// B at ξ: row 0 gives δ_n, row 1 gives δ_t from u_e.
pub fn b_matrix(geom: &InterfaceGeometry, xi: f64) -> [[f64; 8]; 2] {
    let n = shape_functions(xi);
    let mut b = [[0.0; 8]; 2];
    for (row, dir) in [geom.normal, geom.tangent].iter().enumerate() {
        for i in 0..2 {
            for c in 0..2 {
                b[row][2 * i + c] = -n[i] * dir[c]; // minus face node m_i
                b[row][4 + 2 * i + c] = n[i] * dir[c]; // plus face node p_i
            }
        }
    }
    b
}

/// δ = (δ_n, δ_t) at ξ (mm). Computed as e·Σ N_i (u_pi − u_mi), which equals B u_e but
/// takes the face difference first, so a common motion of both faces cancels exactly.
pub fn local_jump(geom: &InterfaceGeometry, xi: f64, u_e: &[f64; 8]) -> [f64; 2] {
    let n = shape_functions(xi);
    let mut jump = [0.0; 2];
    for (c, j) in jump.iter_mut().enumerate() {
        *j = n[0] * (u_e[4 + c] - u_e[c]) + n[1] * (u_e[6 + c] - u_e[2 + c]);
    }
    geom.to_local(jump)
}

/// One integration point's result.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PointEval {
    /// ξ of the point.
    pub xi: f64,
    /// δ = (δ_n, δ_t) (mm).
    pub jump: [f64; 2],
    /// t = (t_n, t_t) (MPa).
    pub traction: [f64; 2],
    /// ∂t/∂δ (MPa/mm).
    pub tangent: [[f64; 2]; 2],
    pub state: PointState,
    /// Trial history, to be committed when the step converges.
    pub history: History,
    /// Dissipated energy per unit area at this point (N/mm).
    pub dissipated: f64,
}

/// The element's force, tangent and point results.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct InterfaceEval {
    /// f_e (N), in the order of u_e.
    pub force: [f64; 8],
    /// K_e = ∂f_e/∂u_e (N/mm); unsymmetric once damage grows under mixed mode.
    pub stiffness: [[f64; 8]; 8],
    pub points: [PointEval; 2],
    /// b Σ_q w_q (L/2) D_q (N·mm).
    pub dissipated: f64,
}

/// Evaluate the element at u_e with the committed histories of its two points
/// (in the order of `integration_points(rule)`); `thickness` b in mm.
pub fn evaluate(
    geom: &InterfaceGeometry,
    rule: InterfaceRule,
    law: &dyn CohesiveLaw,
    u_e: &[f64; 8],
    committed: &[History; 2],
    thickness: f64,
) -> InterfaceEval {
    let mut force = [0.0; 8];
    let mut stiffness = [[0.0; 8]; 8];
    let mut dissipated = 0.0;
    let rule_points = integration_points(rule);
    let points: [PointEval; 2] = std::array::from_fn(|q| {
        let (xi, weight) = rule_points[q];
        let b = b_matrix(geom, xi);
        let jump = local_jump(geom, xi, u_e);
        let response = law.eval(jump, &committed[q]);
        let factor = weight * 0.5 * geom.length * thickness;
        // (∂t/∂δ) B, row by row: db[r][j] = Σ_k (∂t_r/∂δ_k) B[k][j].
        let mut db = [[0.0; 8]; 2];
        for (db_row, d_row) in db.iter_mut().zip(response.tangent.iter()) {
            for (j, v) in db_row.iter_mut().enumerate() {
                *v = d_row[0] * b[0][j] + d_row[1] * b[1][j];
            }
        }
        for i in 0..8 {
            force[i] += factor * (b[0][i] * response.traction[0] + b[1][i] * response.traction[1]);
            for j in 0..8 {
                stiffness[i][j] += factor * (b[0][i] * db[0][j] + b[1][i] * db[1][j]);
            }
        }
        dissipated += factor * response.dissipated;
        PointEval {
            xi,
            jump,
            traction: response.traction,
            tangent: response.tangent,
            state: law.state(jump, &response.history),
            history: response.history,
            dissipated: response.dissipated,
        }
    });
    InterfaceEval {
        force,
        stiffness,
        points,
        dissipated,
    }
}
