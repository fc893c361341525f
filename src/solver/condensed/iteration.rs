//! The Newton iterations of the condensed solver (src/solver/condensed) on (u_I, λ): the
//! bordered system
//!   [A₀ + (K_coh − K_e)  −q̃ ] [δu_I]     [r_I]
//!   [c̃ᵀ                  c_λ] [δλ]   = −[g_c]
//! solved by two solves with A₀ changed on the softening points only (src/solver/low_rank.rs).

use super::Condensed;
use crate::element::interface_cell::InterfaceRule;
use crate::error::{Error, Result};
use crate::model::Model;
use crate::solver::dot;
use crate::solver::low_rank::{directions, Direction, Known, NONE};
use crate::solver::newton::{converged, not_converged, step_energy, Functional, Outcome, State};
use faer::Mat;

impl Condensed {
    /// Newton iterations on (u_I, λ) from the committed state `c` (whole or pending) under
    /// the linear constraint g = cᵀΔu + c_λ Δλ − s.
    pub(super) fn correct_linear(
        &mut self,
        model: &Model,
        c: &State,
        (cv, c_lambda, s): (&Functional, f64, f64),
        tol: f64,
        max_iterations: usize,
    ) -> Result<Outcome> {
        let (c_tilde, c_lam) = self.reduce(cv)?;
        let ni = self.dofs.len();
        let u0 = self.interface_part(&c.u);
        // g_c = c̃ᵀΔu_I + (ℓ_λ + c_λ) Δλ − s
        let constraint = ReducedConstraint {
            c_tilde,
            c_l: c_lam + c_lambda,
            s,
            u0,
        };
        let mut u_i = constraint.u0.clone();
        let mut dlambda = 0.0;
        let mut energy0: f64 = 0.0;
        let mut last_energy = f64::INFINITY;
        let mut w = Residual::new(ni);
        let mut rhs = Mat::<f64>::zeros(ni, 2);
        let mut delta: Vec<(Direction, Direction, f64)> = Vec::new();
        let q_norm = dot(&self.q_tilde, &self.q_tilde).sqrt();
        for it in 0..=max_iterations {
            let lambda = c.lambda + dlambda;
            // f_coh depends on the interface dofs only.
            for (k, &e) in self.dofs.iter().enumerate() {
                self.u_free[e] = u_i[k];
                self.f_free[e] = 0.0;
            }
            model.expand_interface(&self.u_free, &mut self.u_full);
            // The tangent change K_coh − K_e, entry by entry on interface positions: only the
            // points that left the elastic state contribute.
            delta.clear();
            let (k_elastic, positions) = (&self.k_elastic, &self.positions);
            let lobatto = model.rule == InterfaceRule::Lobatto;
            let mut add = |i: usize, k: &[[f64; 8]; 8]| {
                tangent_change(k, &k_elastic[i], &positions[i], lobatto, &mut delta);
            };
            let sums = model.cohesive(&self.u_full, &c.history, &mut self.f_free, Some(&mut add));
            let su_norm2 = self.residual(&u_i, lambda, &mut w);
            let res = dot(&w.r, &w.r).sqrt();
            if !res.is_finite() {
                return Err(Error::Numerical(format!(
                    "residual is not finite at iteration {it}"
                )));
            }
            let reference = (lambda.abs() * q_norm)
                .max(1e-3 * su_norm2.sqrt())
                .max(1e-300);
            if converged(it, res, reference, last_energy, energy0, tol) {
                let mut u = c.u.clone();
                for (k, &e) in self.dofs.iter().enumerate() {
                    u[e] = u_i[k];
                }
                return Ok(Outcome {
                    state: State {
                        u,
                        lambda,
                        history: sums.trial,
                        dissipated: sums.dissipated,
                        stored_interface: sums.stored,
                        pending: Some(w.g.clone()),
                    },
                    iterations: it,
                });
            }
            if it == max_iterations {
                break;
            }
            let dl = self.load_step(&delta, &w, &mut rhs, &constraint, &u_i, dlambda)?;
            let (mut energy, mut load_work) = (0.0, 0.0);
            for k in 0..ni {
                let d = rhs[(k, 1)] + dl * rhs[(k, 0)];
                energy += d * w.r[k];
                load_work += d * self.q_tilde[k];
                u_i[k] += d;
            }
            dlambda += dl;
            last_energy = energy.abs();
            energy0 = step_energy(energy0, last_energy, dl * load_work);
        }
        Err(not_converged(max_iterations))
    }

    /// The interface residual at u_I from the cohesive forces in `f_free`:
    ///   r_I = S u_I + f_coh − λ q̃ = A₀ (u_I − λ x_I) + g,  g = f_coh − K_e u_I
    /// (the second form keeps round-off at the size of the forces, not of A₀ u_I). Returns
    /// ‖S u_I‖² (the residual's reference scale).
    fn residual(&self, u_i: &[f64], lambda: f64, w: &mut Residual) -> f64 {
        let ni = u_i.len();
        for (k, &e) in self.dofs.iter().enumerate() {
            w.f_coh[k] = self.f_free[e];
        }
        self.k_e_times(u_i, &mut w.keu);
        for ((v, u), x) in w.v.iter_mut().zip(u_i).zip(&self.x_i) {
            *v = u - lambda * x;
        }
        self.low_rank.apply_a0(&w.v, &mut w.r);
        let mut su_norm2 = 0.0;
        for k in 0..ni {
            w.g[k] = w.f_coh[k] - w.keu[k];
            // S u_I = r + λ q̃ − f_coh (for the residual's reference scale only)
            let su = w.r[k] + w.g[k] + lambda * self.q_tilde[k] - w.f_coh[k];
            su_norm2 += su * su;
            w.r[k] += w.g[k];
        }
        su_norm2
    }

    /// The bordered solve of one iteration: `rhs` ← [a, b] = (A₀ + Δ)⁻¹ [q̃, −r], and the
    /// returned δλ = −(g_c + c̃ᵀb)/(c̃ᵀa + c_l).
    fn load_step(
        &mut self,
        delta: &[(Direction, Direction, f64)],
        w: &Residual,
        rhs: &mut Mat<f64>,
        con: &ReducedConstraint,
        u_i: &[f64],
        dlambda: f64,
    ) -> Result<f64> {
        let ni = u_i.len();
        for k in 0..ni {
            rhs[(k, 0)] = self.q_tilde[k];
            rhs[(k, 1)] = -w.r[k];
        }
        // A₀⁻¹q̃ = x_I, and A₀⁻¹(−r) = −(v + A₀⁻¹g) = −(v + Zγ) when g = Vγ on the jump
        // directions of Δ (g vanishes at the elastic points): no triangular solves.
        let known = known_inverse(delta, &w.g, &self.x_i, &w.v);
        if !self.low_rank.solve(delta, rhs, known.as_ref()) {
            return Err(Error::Numerical("the condensed tangent is singular".into()));
        }
        let mut g = con.c_l * dlambda - con.s;
        let (mut ca, mut cb) = (0.0, 0.0);
        for k in 0..ni {
            g += con.c_tilde[k] * (u_i[k] - con.u0[k]);
            ca += con.c_tilde[k] * rhs[(k, 0)];
            cb += con.c_tilde[k] * rhs[(k, 1)];
        }
        let denom = ca + con.c_l;
        if denom.abs() < 1e-300 {
            return Err(Error::Numerical(
                "the path constraint does not control the load factor".into(),
            ));
        }
        Ok(-(g + cb) / denom)
    }
}

/// A linear constraint reduced to the interface: g_c = c̃ᵀ(u_I − u0_I) + c_l Δλ − s.
struct ReducedConstraint {
    c_tilde: Vec<f64>,
    c_l: f64,
    s: f64,
    /// The committed interface dofs.
    u0: Vec<f64>,
}

/// The work vectors of the interface residual (each of the interface's size): r_I, f_coh,
/// v = u_I − λ x_I, K_e u_I and g = f_coh − K_e u_I.
struct Residual {
    r: Vec<f64>,
    f_coh: Vec<f64>,
    v: Vec<f64>,
    keu: Vec<f64>,
    g: Vec<f64>,
}

impl Residual {
    fn new(ni: usize) -> Self {
        Residual {
            r: vec![0.0; ni],
            f_coh: vec![0.0; ni],
            v: vec![0.0; ni],
            keu: vec![0.0; ni],
            g: vec![0.0; ni],
        }
    }
}

/// A cell's tangent change ΔK = K − K_e (8×8, cell dofs [m0, m1, p0, p1]) as entries along
/// directions of I. With Lobatto points ΔK = Σ_p T_pᵀ d_p T_p, T_p the jump u_pp − u_mp of node
/// pair p, so when both faces are free it enters as the 2×2 d_p on the pair's jump directions
/// e_plus − e_minus (rank 2 per pair instead of 4); otherwise dof by dof.
fn tangent_change(
    k: &[[f64; 8]; 8],
    ke: &[[f64; 8]; 8],
    loc: &[usize; 8],
    lobatto: bool,
    out: &mut Vec<(Direction, Direction, f64)>,
) {
    let mut dk = [[0.0; 8]; 8];
    for a in 0..8 {
        for b in 0..8 {
            dk[a][b] = k[a][b] - ke[a][b];
        }
    }
    let scale = ke.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
    let small = 1e-13 * scale;
    // dof a: node a / 2 (0 m0, 1 m1, 2 p0, 3 p1), pair (a / 2) % 2, component a % 2
    let pair_form = lobatto && loc.iter().all(|&l| l != NONE) && {
        (0..8).all(|a| {
            (0..8).all(|b| {
                let (pa, pb) = ((a / 2) % 2, (b / 2) % 2);
                let sign = |x: usize| if x / 2 < 2 { -1.0 } else { 1.0 };
                let expected = if pa == pb {
                    sign(a) * sign(b) * dk[4 + 2 * pa + a % 2][4 + 2 * pa + b % 2]
                } else {
                    0.0
                };
                (dk[a][b] - expected).abs() <= 1e-10 * scale
            })
        })
    };
    if pair_form {
        for p in 0..2 {
            let dir = |c: usize| (loc[4 + 2 * p + c], loc[2 * p + c]);
            for c in 0..2 {
                for c2 in 0..2 {
                    let d = dk[4 + 2 * p + c][4 + 2 * p + c2];
                    if d.abs() > small {
                        out.push((dir(c), dir(c2), d));
                    }
                }
            }
        }
        return;
    }
    for a in 0..8 {
        for b in 0..8 {
            if loc[a] != NONE && loc[b] != NONE && dk[a][b].abs() > small {
                out.push(((loc[a], NONE), (loc[b], NONE), dk[a][b]));
            }
        }
    }
}

/// [`Known`] for the columns [q̃, −r] of the bordered solve, r = A₀v + g: x_I and
/// −(v + Zγ), when every direction of Δ is a pair jump e_i − e_j, no dof is in two of them,
/// and g = Vγ on them (γ_v = g_i) up to round-off elsewhere; None otherwise.
fn known_inverse(
    delta: &[(Direction, Direction, f64)],
    g: &[f64],
    x_i: &[f64],
    v: &[f64],
) -> Option<Known> {
    let dirs = directions(delta);
    let mut rest = g.to_vec();
    let mut used = vec![false; g.len()];
    let mut gamma = Vec::with_capacity(dirs.len());
    for &(i, j) in &dirs {
        if j == NONE || used[i] || used[j] {
            return None;
        }
        (used[i], used[j]) = (true, true);
        let gi = g[i];
        rest[i] -= gi;
        rest[j] += gi;
        gamma.push(((i, j), 1, -gi));
    }
    let scale = g.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    if rest.iter().any(|x| x.abs() > 1e-9 * scale) {
        return None;
    }
    let n = g.len();
    let y = Mat::<f64>::from_fn(n, 2, |r, c| if c == 0 { x_i[r] } else { -v[r] });
    Some(Known { y, gamma })
}
