//! Solves with J = A₀ + V D Vᵀ, a fixed SPD matrix A₀ = L Lᵀ (L given) changed along a few
//! sparse directions V = [v_1 … v_k], by the Sherman–Morrison–Woodbury identity:
//!   J⁻¹B = Y − Z (I + D VᵀZ)⁻¹ D VᵀY,   Y = A₀⁻¹B,   Z = A₀⁻¹V,
//! with the columns of Z computed once per direction and kept.
//!
//! For the condensed interface: A₀ = S + K_e (the elastic interface), and only the softening,
//! contact or broken points change their tangent. With Lobatto points a point's tangent acts
//! on the jump of its node pair only, so its directions are v = e_plus − e_minus (x and y):
//! k = 2 per changed point (the cost of a solve grows like k³), while n is the whole interface.

use faer::linalg::solvers::Solve;
use faer::linalg::triangular_solve::{
    solve_lower_triangular_in_place, solve_upper_triangular_in_place,
};
use faer::{Mat, MatMut, Par};
use std::collections::HashMap;

/// A direction of the change: v = e_i − e_j, or v = e_i when j is [`NONE`].
pub type Direction = (usize, usize);
pub const NONE: usize = usize::MAX;

/// P: the directions a change Δ uses, sorted, once each.
pub fn directions(delta: &[(Direction, Direction, f64)]) -> Vec<Direction> {
    let mut p: Vec<Direction> = delta.iter().flat_map(|&(u, v, _)| [u, v]).collect();
    p.sort_unstable();
    p.dedup();
    p
}

/// vᵀx.
fn along(v: Direction, x: &[f64]) -> f64 {
    if v.1 == NONE {
        x[v.0]
    } else {
        x[v.0] - x[v.1]
    }
}

/// A₀⁻¹b known by the caller, column by column, as y + Σ γ Z_v over directions v of Δ
/// (Z_v = A₀⁻¹v): e.g. A₀⁻¹(A₀w + Vγ) = w + Zγ.
pub struct Known {
    pub y: Mat<f64>,
    /// (direction, column of b, γ)
    pub gamma: Vec<(Direction, usize, f64)>,
}

pub struct LowRank {
    /// Lower-triangular L with A₀ = L Lᵀ.
    l: Mat<f64>,
    n: usize,
    /// A₀⁻¹v for every direction v that has been used.
    columns: HashMap<Direction, Vec<f64>>,
}

impl LowRank {
    pub fn new(l: Mat<f64>) -> Self {
        LowRank {
            n: l.nrows(),
            l,
            columns: HashMap::new(),
        }
    }

    /// b ← A₀⁻¹ b = L⁻ᵀ L⁻¹ b (blocks of many columns on all threads).
    fn solve_a0(&self, mut b: MatMut<'_, f64>) {
        let par = if b.ncols() > 8 {
            faer::get_global_parallelism()
        } else {
            Par::Seq
        };
        solve_lower_triangular_in_place(self.l.as_ref(), b.as_mut(), par);
        solve_upper_triangular_in_place(self.l.transpose(), b, par);
    }

    /// y = A₀ x = L (Lᵀ x), by columns of L (contiguous).
    pub fn apply_a0(&self, x: &[f64], y: &mut [f64]) {
        let n = self.n;
        // t_j = Σ_{i≥j} L_ij x_i
        let t: Vec<f64> = (0..n)
            .map(|j| {
                let col = &self.l.col_as_slice(j)[j..];
                col.iter().zip(&x[j..]).map(|(l, x)| l * x).sum()
            })
            .collect();
        // y = Σ_j t_j L_{·j}
        y.iter_mut().for_each(|v| *v = 0.0);
        for (j, &tj) in t.iter().enumerate() {
            let col = &self.l.col_as_slice(j)[j..];
            for (yi, l) in y[j..].iter_mut().zip(col) {
                *yi += tj * l;
            }
        }
    }

    /// Overwrites `b` (n × m) with J⁻¹b, J = A₀ + Δ, Δ = Σ d v_a v_bᵀ given as (v_a, v_b, d)
    /// entries (repeats add up). Returns false when the result is not finite (J singular).
    /// With `known`, Y = A₀⁻¹b is taken from it instead of two triangular solves.
    pub fn solve(
        &mut self,
        delta: &[(Direction, Direction, f64)],
        b: &mut Mat<f64>,
        known: Option<&Known>,
    ) -> bool {
        let m = b.ncols();
        let p = directions(delta);
        let k = p.len();
        if known.is_none() {
            self.solve_a0(b.as_mut());
        }
        if k == 0 {
            if let Some(kn) = known {
                b.copy_from(&kn.y);
            }
            return b.col_iter().all(|c| c.iter().all(|v| v.is_finite()));
        }
        let index: HashMap<Direction, usize> = p.iter().enumerate().map(|(a, &d)| (d, a)).collect();
        let mut d = Mat::<f64>::zeros(k, k);
        for &(u, v, x) in delta {
            d[(index[&u], index[&v])] += x;
        }
        // A₀⁻¹v for the new directions, in one block solve (one pass over L for all).
        let new: Vec<Direction> = p
            .iter()
            .copied()
            .filter(|d| !self.columns.contains_key(d))
            .collect();
        if !new.is_empty() {
            let mut e = Mat::<f64>::zeros(self.n, new.len());
            for (c, &(i, j)) in new.iter().enumerate() {
                e[(i, c)] = 1.0;
                if j != NONE {
                    e[(j, c)] = -1.0;
                }
            }
            self.solve_a0(e.as_mut());
            for (c, &dir) in new.iter().enumerate() {
                self.columns.insert(dir, e.col_as_slice(c).to_vec());
            }
        }
        if let Some(kn) = known {
            // Y = y + Σ γ Z_v
            b.copy_from(&kn.y);
            for &(dir, col, gamma) in &kn.gamma {
                let z = &self.columns[&dir];
                for (bi, zi) in b.col_as_slice_mut(col).iter_mut().zip(z) {
                    *bi += gamma * zi;
                }
            }
        }
        let z: Vec<&Vec<f64>> = p.iter().map(|dir| &self.columns[dir]).collect();
        // G = VᵀZ (k × k), VᵀY (k × m)
        let mut g = Mat::<f64>::zeros(k, k);
        for (j, zj) in z.iter().enumerate() {
            for (c, &v) in p.iter().enumerate() {
                g[(c, j)] = along(v, zj);
            }
        }
        let mut vy = Mat::<f64>::zeros(k, m);
        for col in 0..m {
            let y = b.col_as_slice(col);
            for (c, &v) in p.iter().enumerate() {
                vy[(c, col)] = along(v, y);
            }
        }
        // M = I + D G,  R = D VᵀY
        let mut mm = Mat::<f64>::identity(k, k);
        let mut rr = Mat::<f64>::zeros(k, m);
        for c in 0..k {
            for a in 0..k {
                let dac = d[(a, c)];
                if dac == 0.0 {
                    continue;
                }
                for j in 0..k {
                    mm[(a, j)] += dac * g[(c, j)];
                }
                for col in 0..m {
                    rr[(a, col)] += dac * vy[(c, col)];
                }
            }
        }
        let lu = mm.as_ref().partial_piv_lu();
        lu.solve_in_place(rr.as_mut());
        // b ← Y − Z W
        for (j, zj) in z.iter().enumerate() {
            for col in 0..m {
                let w = rr[(j, col)];
                if w != 0.0 {
                    for (bi, zr) in b.col_as_slice_mut(col).iter_mut().zip(zj.iter()) {
                        *bi -= w * zr;
                    }
                }
            }
        }
        b.col_iter().all(|c| c.iter().all(|v| v.is_finite()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// TEST GOAL: the Woodbury solve with jump directions e_i − e_j and unit directions e_i
    /// equals a direct solve of J = A₀ + Σ d v_a v_bᵀ (also an unsymmetric change).
    /// REFERENCE: faer dense LU of J assembled entry by entry.
    #[test]
    fn woodbury_matches_the_direct_solve() {
        let n = 10;
        let a0 = Mat::<f64>::from_fn(n, n, |i, j| {
            if i == j {
                6.0 + i as f64
            } else {
                1.0 / (1.0 + (i as f64 - j as f64).abs())
            }
        });
        let l = a0.as_ref().llt(faer::Side::Lower).unwrap().L().to_owned();
        let mut lr = LowRank::new(l);
        let delta = vec![
            ((7, 2), (7, 2), -3.5),
            ((7, 2), (8, 3), 0.7),
            ((8, 3), (7, 2), 0.4),
            ((8, 3), (8, 3), -1.2),
            ((5, NONE), (5, NONE), 2.0),
            ((7, 2), (5, NONE), 0.3),
        ];
        let mut j = a0.clone();
        let v = |d: Direction| {
            let mut x = vec![0.0; n];
            x[d.0] = 1.0;
            if d.1 != NONE {
                x[d.1] = -1.0;
            }
            x
        };
        for &(a, b, d) in &delta {
            let (va, vb) = (v(a), v(b));
            for r in 0..n {
                for c in 0..n {
                    j[(r, c)] += d * va[r] * vb[c];
                }
            }
        }
        let b = Mat::<f64>::from_fn(n, 2, |i, c| {
            (i as f64 + 1.0) * if c == 0 { 1.0 } else { -0.5 }
        });
        let mut x = b.clone();
        for _ in 0..2 {
            // twice: the second solve reuses the kept columns of Z
            x.copy_from(&b);
            assert!(lr.solve(&delta, &mut x, None));
        }
        let reference = j.partial_piv_lu().solve(&b);
        for r in 0..n {
            for c in 0..2 {
                assert!((x[(r, c)] - reference[(r, c)]).abs() <= 1e-12, "({r}, {c})");
            }
        }
        // A₀ x by the factor
        let xs: Vec<f64> = (0..n).map(|i| i as f64 - 3.0).collect();
        let mut y = vec![0.0; n];
        lr.apply_a0(&xs, &mut y);
        for r in 0..n {
            let e: f64 = (0..n).map(|c| a0[(r, c)] * xs[c]).sum();
            assert!((y[r] - e).abs() <= 1e-12 * e.abs().max(1.0));
        }
    }
}
