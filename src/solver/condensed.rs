//! The condensed interface solver: the bulk is linear elastic, so the structure is factored
//! once and condensed onto the interface dofs I; every Newton iteration is then a small dense
//! solve on I, and the whole field is recovered only where it is asked for.
//!
//! Split the free dofs into the interface dofs I and the rest B, and add the elastic
//! (undamaged) interface tangent K_e to the bulk stiffness: K₀ = K_bulk + K_e, SPD whenever
//! the supported, uncracked beam is. Its LLᵀ with I ordered last,
//!   K₀ = [K_BB K_BI; K_IB K_II + K_e] = L Lᵀ,   L = [L_BB 0; L_IB L_II],
//! costs about one ordinary factorization (I separates the beam), and its trailing block is
//! the Cholesky factor of the condensed elastic stiffness
//!   A₀ = L_II L_IIᵀ = S + K_e,   S = K_II − K_IB K_BB⁻¹ K_BI.
//! Writing the cohesive forces as f_coh = K_e u_I + g(u_I) (g ≠ 0 only where a point left the
//! elastic state), equilibrium K_bulk u + f_coh = λ q is K₀ u = λ q − g, so
//!   u = K₀⁻¹(λ q − g),   and on I:   A₀ u_I + g(u_I) = λ q̃,   q̃ = A₀ x_I,  x = K₀⁻¹ q.
//! A linear functional of the whole field (CMOD, qᵀu, a deflection) reduces exactly:
//!   ℓᵀu = ℓ̃ᵀu_I + ℓ_λ λ,   ℓ̃ = A₀ y_I,  y = K₀⁻¹ ℓ,   ℓ_λ = ℓᵀx − ℓ̃ᵀx_I,
//! so every linear path constraint keeps its form, and the energies need no field:
//!   ½ uᵀK_bulk u = ½ (λ qᵀu − f_cohᵀu_I)   at equilibrium.
//! The bordered Newton system on (u_I, λ)
//!   [A₀ + (K_coh − K_e)  −q̃ ] [δu_I]     [r_I]
//!   [c̃ᵀ                  c_λ] [δλ]   = −[g_c]
//! is solved by two solves with A₀ changed on the softening points only (`low_rank.rs`).
//! This is Petersson's influence method, exact for the FE model.

use crate::dofs::FIXED;
use crate::element::cohesive::InterfaceRule;
use crate::error::{Error, Result};
use crate::model::Model;
use crate::solver::condition;
use crate::solver::linear::{SparseSolver, Structure};
use crate::solver::low_rank::{directions, Direction, Known, LowRank, NONE};
use crate::solver::newton::{converged, step_energy, Constraint, Functional, Outcome, State};
use faer::sparse::SparseColMatRef;
use faer::Mat;
use std::sync::Arc;

/// A functional ℓ reduced to the interface, cached by identity and by direction (ℓ by its
/// non-zeros).
struct Reduced {
    key: Functional,
    non_zeros: Vec<(usize, f64)>,
    tilde: Vec<f64>,
    lambda: f64,
}

pub struct Condensed {
    /// LLᵀ of K₀ = K_bulk + K_e, interface dofs last, and K₀ until the condition estimate
    /// has used it.
    solver: Arc<SparseSolver>,
    k0: Option<Vec<f64>>,
    /// Free-dof index of each interface unknown, and each interface cell's 8 dofs as
    /// positions in I (NONE where not in I).
    dofs: Vec<usize>,
    positions: Vec<[usize; 8]>,
    /// The reference load q, x = K₀⁻¹ q (whole field), its interface part x_I, q̃ = A₀ x_I.
    q: Functional,
    x_q: Vec<f64>,
    x_i: Vec<f64>,
    q_tilde: Vec<f64>,
    reduced: Vec<Reduced>,
    /// The elastic tangent of every interface cell (K_e by cells).
    k_elastic: Vec<[[f64; 8]; 8]>,
    /// Solves with A₀ + (K_coh − K_e), A₀ = L_II L_IIᵀ.
    low_rank: LowRank,
    // Work arrays (only their interface entries are used).
    u_free: Vec<f64>,
    f_free: Vec<f64>,
    u_full: Vec<f64>,
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

impl Condensed {
    /// Factor K₀ with the interface last and take A₀'s factor from it.
    pub fn new(model: &Model, threads: usize) -> Result<Self> {
        let n = model.dofs.n_free;
        // K₀ = K_bulk + K_e: the interface tangents at zero jump and no damage.
        let mut k_elastic = vec![[[0.0; 8]; 8]; model.interfaces.len()];
        let values = condition::initial_tangent(model, |i, k| k_elastic[i] = *k);
        // I: the free dofs the interface acts on (a dof whose K_e row is zero, as u_y on the
        // symmetry line of a half model, where the sliding u⁺ − u⁻ vanishes identically, is
        // left to the bulk).
        let mut is_i = vec![false; n];
        for (ic, ke) in model.interfaces.iter().zip(&k_elastic) {
            let scale = ke.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
            let cell_dofs = crate::assembly::cell_dofs(&model.mesh.cells[ic.cell].nodes);
            for (a, d) in cell_dofs.into_iter().enumerate() {
                let e = model.dofs.eq[d];
                if e != FIXED && ke[a].iter().any(|v| v.abs() > 1e-14 * scale) {
                    is_i[e] = true;
                }
            }
        }
        let dofs: Vec<usize> = (0..n).filter(|&e| is_i[e]).collect();
        let mut local = vec![NONE; n];
        for (k, &e) in dofs.iter().enumerate() {
            local[e] = k;
        }
        let ni = dofs.len();
        let pattern = model.pattern.symbolic.as_ref();
        let mut solver = SparseSolver::with_last(pattern, threads, &dofs)?;
        solver.factor(SparseColMatRef::new(pattern, &values), Structure::Spd)?;
        let l = solver
            .trailing_factor(ni)
            .ok_or_else(|| Error::Numerical("no LLᵀ factor of the elastic structure".into()))?;
        let low_rank = LowRank::new(l);
        let mut x_q = model.q.clone();
        solver.solve_in_place(&mut x_q, 1)?;
        let mut q_tilde = vec![0.0; ni];
        let x_i: Vec<f64> = dofs.iter().map(|&e| x_q[e]).collect();
        low_rank.apply_a0(&x_i, &mut q_tilde);
        // q itself reduces to (q̃, qᵀx − q̃ᵀx_I) without a further solve.
        let q: Functional = model.q.clone().into();
        let reduced = vec![Reduced {
            non_zeros: non_zeros(&q),
            tilde: q_tilde.clone(),
            lambda: dot(&q, &x_q) - dot(&q_tilde, &x_i),
            key: q.clone(),
        }];
        let positions = (0..model.interfaces.len())
            .map(|i| cell_positions(model, &local, i))
            .collect();
        Ok(Condensed {
            solver: Arc::new(solver),
            k0: Some(values),
            dofs,
            positions,
            x_q,
            x_i,
            q_tilde,
            reduced,
            q,
            k_elastic,
            low_rank,
            u_free: vec![0.0; n],
            f_free: vec![0.0; n],
            u_full: vec![0.0; model.dofs.n_total()],
        })
    }

    /// K₀ and its factorization, for the condition estimate (once; K₀ is then released).
    pub fn take_factored_k0(&mut self) -> Option<(Arc<SparseSolver>, Vec<f64>)> {
        Some((self.solver.clone(), self.k0.take()?))
    }

    pub fn interface_unknowns(&self) -> usize {
        self.dofs.len()
    }

    fn interface_part(&self, u: &[f64]) -> Vec<f64> {
        self.dofs.iter().map(|&e| u[e]).collect()
    }

    /// ℓ reduced to (ℓ̃, ℓ_λ), cached by direction (ℓ = α ℓ_cached reuses the solve: ℓ has
    /// as many non-zeros as ℓ_cached and matches α ℓ_cached on them).
    fn reduce(&mut self, func: &Functional) -> Result<(Vec<f64>, f64)> {
        if let Some(r) = self
            .reduced
            .iter()
            .find(|r| Functional::ptr_eq(&r.key, func))
        {
            return Ok((r.tilde.clone(), r.lambda));
        }
        let l: &[f64] = func;
        let (mut imax, mut nnz) = (0, 0);
        for (i, &v) in l.iter().enumerate() {
            if v != 0.0 {
                nnz += 1;
                if v.abs() > l[imax].abs() {
                    imax = i;
                }
            }
        }
        if nnz == 0 {
            return Ok((vec![0.0; self.dofs.len()], 0.0));
        }
        let tol = 1e-14 * l[imax].abs();
        for r in &self.reduced {
            if r.non_zeros.len() != nnz {
                continue;
            }
            let Ok(at) = r.non_zeros.binary_search_by_key(&imax, |&(i, _)| i) else {
                continue;
            };
            let alpha = l[imax] / r.non_zeros[at].1;
            if r.non_zeros
                .iter()
                .all(|&(i, v)| (l[i] - alpha * v).abs() <= tol)
            {
                return Ok((
                    r.tilde.iter().map(|v| alpha * v).collect(),
                    alpha * r.lambda,
                ));
            }
        }
        self.prepare(&[func])?;
        let r = self.reduced.last().expect("just reduced");
        Ok((r.tilde.clone(), r.lambda))
    }

    /// Reduce the functionals not yet cached, by one block solve:
    ///   ℓ̃ = A₀ y_I, y = K₀⁻¹ℓ;  ℓ_λ = ℓᵀx − ℓ̃ᵀx_I.
    pub fn prepare(&mut self, funcs: &[&Functional]) -> Result<()> {
        let new: Vec<&Functional> = funcs
            .iter()
            .copied()
            .filter(|f| !self.reduced.iter().any(|r| Functional::ptr_eq(&r.key, f)))
            .collect();
        if new.is_empty() {
            return Ok(());
        }
        let n = self.x_q.len();
        let mut y: Vec<f64> = new.iter().flat_map(|f| f.iter().copied()).collect();
        self.solver.solve_in_place(&mut y, new.len())?;
        for (k, func) in new.into_iter().enumerate() {
            let mut tilde = vec![0.0; self.dofs.len()];
            self.low_rank
                .apply_a0(&self.interface_part(&y[k * n..(k + 1) * n]), &mut tilde);
            let lambda = dot(func, &self.x_q) - dot(&tilde, &self.x_i);
            self.reduced.push(Reduced {
                key: func.clone(),
                non_zeros: non_zeros(func),
                tilde,
                lambda,
            });
        }
        Ok(())
    }

    /// ℓᵀu of a state, whole or not.
    pub fn functional(&mut self, l: &Functional, s: &State) -> Result<f64> {
        if s.pending.is_none() {
            return Ok(dot(l, &s.u));
        }
        let (tilde, lambda) = self.reduce(l)?;
        Ok(dot(&tilde, &self.interface_part(&s.u)) + lambda * s.lambda)
    }

    /// K_e u_I (cell by cell).
    fn k_e_times(&self, u_i: &[f64], out: &mut [f64]) {
        out.iter_mut().for_each(|v| *v = 0.0);
        for (ke, loc) in self.k_elastic.iter().zip(&self.positions) {
            for a in 0..8 {
                if loc[a] == NONE {
                    continue;
                }
                for b in 0..8 {
                    if loc[b] != NONE {
                        out[loc[a]] += ke[a][b] * u_i[loc[b]];
                    }
                }
            }
        }
    }

    /// The reference load q as a functional (its reduction is cached).
    pub fn load(&self) -> &Functional {
        &self.q
    }

    /// ½ uᵀK_bulk u of a pending state: ½ (λ qᵀu − f_cohᵀu_I), f_coh = K_e u_I + g.
    pub fn bulk_energy(&mut self, s: &State) -> Result<f64> {
        let g = s.pending.as_ref().expect("a pending state");
        let u_i = self.interface_part(&s.u);
        let mut f_coh = vec![0.0; u_i.len()];
        self.k_e_times(&u_i, &mut f_coh);
        f_coh.iter_mut().zip(g).for_each(|(f, g)| *f += g);
        let qu = self.functional(&self.q.clone(), s)?;
        Ok(0.5 * (s.lambda * qu - dot(&f_coh, &u_i)))
    }

    /// The whole field of a pending state: u = K₀⁻¹(λ q − g), keeping the interface dofs the
    /// Newton iterations converged to.
    pub fn recover(&self, model: &Model, s: &mut State) -> Result<()> {
        let Some(g) = s.pending.take() else {
            return Ok(());
        };
        let mut u: Vec<f64> = model.q.iter().map(|q| s.lambda * q).collect();
        for (k, &e) in self.dofs.iter().enumerate() {
            u[e] -= g[k];
        }
        self.solver.solve_in_place(&mut u, 1)?;
        for &e in &self.dofs {
            u[e] = s.u[e];
        }
        s.u = u;
        Ok(())
    }

    /// Newton iterations on (u_I, λ) from the committed state `c` (whole or pending).
    pub fn correct(
        &mut self,
        model: &Model,
        c: &State,
        constraint: &Constraint,
        tol: f64,
        max_iterations: usize,
    ) -> Result<Outcome> {
        let Constraint::Linear { c: cv, c_lambda, s } = constraint else {
            return Err(Error::Numerical(
                "the condensed solver handles linear path constraints; arc length runs on the full solver".into(),
            ));
        };
        let (c_tilde, c_lam) = self.reduce(cv)?;
        let ni = self.dofs.len();
        let u0 = self.interface_part(&c.u);
        // g_c = c̃ᵀΔu_I + (ℓ_λ + c_λ) Δλ − s
        let c_l = c_lam + c_lambda;
        let mut u_i = u0.clone();
        let mut dlambda = 0.0;
        let mut energy0: f64 = 0.0;
        let mut last_energy = f64::INFINITY;
        let (mut r, mut f_coh, mut v, mut keu, mut g) = (
            vec![0.0; ni],
            vec![0.0; ni],
            vec![0.0; ni],
            vec![0.0; ni],
            vec![0.0; ni],
        );
        let x_i = &self.x_i;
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
                let ke = &k_elastic[i];
                let mut dk = [[0.0; 8]; 8];
                for a in 0..8 {
                    for b in 0..8 {
                        dk[a][b] = k[a][b] - ke[a][b];
                    }
                }
                let scale = ke.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
                tangent_change(&dk, &positions[i], lobatto, scale, &mut delta);
            };
            let sums = model.cohesive(&self.u_full, &c.history, &mut self.f_free, Some(&mut add));
            for (k, &e) in self.dofs.iter().enumerate() {
                f_coh[k] = self.f_free[e];
            }
            // r_I = S u_I + f_coh − λ q̃ = A₀ (u_I − λ x_I) + g,  g = f_coh − K_e u_I (the
            // second form keeps round-off at the size of the forces, not of A₀ u_I).
            self.k_e_times(&u_i, &mut keu);
            for k in 0..ni {
                v[k] = u_i[k] - lambda * x_i[k];
            }
            self.low_rank.apply_a0(&v, &mut r);
            let mut su_norm2 = 0.0;
            for k in 0..ni {
                g[k] = f_coh[k] - keu[k];
                // S u_I = r + λ q̃ − f_coh (for the residual's reference scale only)
                let su = r[k] + g[k] + lambda * self.q_tilde[k] - f_coh[k];
                su_norm2 += su * su;
                r[k] += g[k];
            }
            let res = dot(&r, &r).sqrt();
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
                        pending: Some(g.clone()),
                    },
                    iterations: it,
                });
            }
            if it == max_iterations {
                break;
            }
            for k in 0..ni {
                rhs[(k, 0)] = self.q_tilde[k];
                rhs[(k, 1)] = -r[k];
            }
            // A₀⁻¹q̃ = x_I, and A₀⁻¹(−r) = −(v + A₀⁻¹g) = −(v + Zγ) when g = Vγ on the jump
            // directions of Δ (g vanishes at the elastic points): no triangular solves.
            let known = known_inverse(&delta, &g, x_i, &v);
            if !self.low_rank.solve(&delta, &mut rhs, known.as_ref()) {
                return Err(Error::Numerical("the condensed tangent is singular".into()));
            }
            let mut g = c_l * dlambda - s;
            let (mut ca, mut cb) = (0.0, 0.0);
            for k in 0..ni {
                g += c_tilde[k] * (u_i[k] - u0[k]);
                ca += c_tilde[k] * rhs[(k, 0)];
                cb += c_tilde[k] * rhs[(k, 1)];
            }
            let denom = ca + c_l;
            if denom.abs() < 1e-300 {
                return Err(Error::Numerical(
                    "the path constraint does not control the load factor".into(),
                ));
            }
            let dl = -(g + cb) / denom;
            let (mut energy, mut load_work) = (0.0, 0.0);
            for k in 0..ni {
                let d = rhs[(k, 1)] + dl * rhs[(k, 0)];
                energy += d * r[k];
                load_work += d * self.q_tilde[k];
                u_i[k] += d;
            }
            dlambda += dl;
            last_energy = energy.abs();
            energy0 = step_energy(energy0, last_energy, dl * load_work);
        }
        Err(Error::Numerical(format!(
            "Newton did not converge in {max_iterations} iterations"
        )))
    }
}

/// A cell's tangent change ΔK (8×8, cell dofs [m0, m1, p0, p1]) as entries along directions
/// of I. With Lobatto points ΔK = Σ_p T_pᵀ d_p T_p, T_p the jump u_pp − u_mp of node pair p,
/// so when both faces are free it enters as the 2×2 d_p on the pair's jump directions
/// e_plus − e_minus (rank 2 per pair instead of 4); otherwise dof by dof.
fn tangent_change(
    dk: &[[f64; 8]; 8],
    loc: &[usize; 8],
    lobatto: bool,
    scale: f64,
    out: &mut Vec<(Direction, Direction, f64)>,
) {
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

/// The non-zero entries (index, value) of a functional.
fn non_zeros(l: &[f64]) -> Vec<(usize, f64)> {
    l.iter()
        .enumerate()
        .filter(|(_, &v)| v != 0.0)
        .map(|(i, &v)| (i, v))
        .collect()
}

/// Positions in I of an interface cell's 8 dofs (NONE for fixed ones).
fn cell_positions(model: &Model, local: &[usize], i: usize) -> [usize; 8] {
    let nodes = &model.mesh.cells[model.interfaces[i].cell].nodes;
    let mut loc = [NONE; 8];
    for (slot, d) in loc.iter_mut().zip(crate::assembly::cell_dofs(nodes)) {
        if model.dofs.eq[d] != FIXED {
            *slot = local[model.dofs.eq[d]];
        }
    }
    loc
}

/// Whether the condensed solver fits a model: a path-following model whose interface is a
/// small part of the unknowns, with no prescribed non-zero displacements.
pub fn fits(model: &Model) -> bool {
    let ni: usize = 8 * model.interfaces.len();
    model.law.is_some()
        && ni <= 8000
        && ni * 10 <= model.dofs.n_free.max(1)
        && model.f_prescribed.iter().all(|&f| f == 0.0)
}
