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
//!
//! Files: this one (the factorization, recovery of the field, energies, the [`Corrector`]),
//! `reduce.rs` (linear functionals reduced to the interface), `iteration.rs` (the Newton
//! iterations on the interface).

mod iteration;
mod reduce;

use crate::dofs::FIXED;
use crate::error::{Error, Result};
use crate::model::Model;
use crate::solver::condition;
use crate::solver::corrector::Corrector;
use crate::solver::dot;
use crate::solver::energy::elastic_energy;
use crate::solver::linear::{SparseSolver, Structure};
use crate::solver::low_rank::{LowRank, NONE};
use crate::solver::newton::{Constraint, FullNewton, Functional, Outcome, State};
use faer::sparse::SparseColMatRef;
use reduce::{non_zeros, Reduced};
use std::borrow::Cow;
use std::sync::Arc;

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
    /// The corrector of arc-length steps (the condensation keeps linear constraints only).
    full: FullNewton,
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
            let cell_dofs = crate::model::assembly::cell_dofs(&model.mesh.cells[ic.cell].nodes);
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
            q: q.clone(),
            k_elastic,
            low_rank,
            u_free: vec![0.0; n],
            f_free: vec![0.0; n],
            u_full: vec![0.0; model.dofs.n_total()],
            full: FullNewton::with_load(q, threads),
        })
    }

    fn interface_part(&self, u: &[f64]) -> Vec<f64> {
        self.dofs.iter().map(|&e| u[e]).collect()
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

    /// ½ uᵀK_bulk u of a pending state: ½ (λ qᵀu − f_cohᵀu_I), f_coh = K_e u_I + g.
    fn bulk_energy(&mut self, s: &State) -> Result<f64> {
        let g = s.pending.as_ref().expect("a pending state");
        let u_i = self.interface_part(&s.u);
        let mut f_coh = vec![0.0; u_i.len()];
        self.k_e_times(&u_i, &mut f_coh);
        f_coh.iter_mut().zip(g).for_each(|(f, g)| *f += g);
        let qu = self.value_of(&self.q.clone(), s)?;
        Ok(0.5 * (s.lambda * qu - dot(&f_coh, &u_i)))
    }

    /// The whole field of a pending state: u = K₀⁻¹(λ q − g), keeping the interface dofs the
    /// Newton iterations converged to.
    fn recover(&self, model: &Model, s: &mut State) -> Result<()> {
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
}

impl Corrector for Condensed {
    fn kind(&self) -> &'static str {
        "condensed"
    }

    fn interface_unknowns(&self) -> usize {
        self.dofs.len()
    }

    /// The reference load q (its reduction is cached).
    fn load(&self) -> &Functional {
        &self.q
    }

    /// Reduce the functionals not yet cached, by one block solve.
    fn prepare(&mut self, funcs: &[&Functional]) -> Result<()> {
        self.reduce_all(funcs)
    }

    /// Linear constraints on the interface; arc-length steps on the full Newton, from the
    /// committed state made whole.
    fn correct(
        &mut self,
        model: &Model,
        c: &State,
        constraint: &Constraint,
        tol: f64,
        max_iterations: usize,
    ) -> Result<Outcome> {
        match constraint {
            Constraint::Linear { c: cv, c_lambda, s } => {
                self.correct_linear(model, c, (cv, *c_lambda, *s), tol, max_iterations)
            }
            Constraint::Arc { .. } => {
                let c = self.whole(model, c)?;
                self.full
                    .correct(model, &c, constraint, tol, max_iterations)
            }
        }
    }

    fn whole<'a>(&self, model: &Model, s: &'a State) -> Result<Cow<'a, State>> {
        if s.pending.is_none() {
            return Ok(Cow::Borrowed(s));
        }
        let mut w = s.clone();
        self.recover(model, &mut w)?;
        Ok(Cow::Owned(w))
    }

    fn functional(&mut self, l: &Functional, s: &State) -> Result<f64> {
        self.value_of(l, s)
    }

    fn elastic_energy(&mut self, model: &Model, s: &State) -> Result<f64> {
        match s.pending {
            Some(_) => Ok(self.bulk_energy(s)? + s.stored_interface),
            None => Ok(elastic_energy(model, s)),
        }
    }

    /// K₀ and its factorization, for the condition estimate (once; K₀ is then released).
    fn take_factored_k0(&mut self) -> Option<(Arc<SparseSolver>, Vec<f64>)> {
        Some((self.solver.clone(), self.k0.take()?))
    }
}

/// Positions in I of an interface cell's 8 dofs (NONE for fixed ones).
fn cell_positions(model: &Model, local: &[usize], i: usize) -> [usize; 8] {
    let nodes = &model.mesh.cells[model.interfaces[i].cell].nodes;
    let mut loc = [NONE; 8];
    for (slot, d) in loc.iter_mut().zip(crate::model::assembly::cell_dofs(nodes)) {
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
