//! One Newton–Raphson corrector with a path constraint, in a bordered system.
//!
//! Unknowns: the step increments Δu (free dofs) and Δλ from the committed state (u₀, λ₀).
//! Equations: r(u₀+Δu, λ₀+Δλ) = f_int − λ q = 0 and g(Δu, Δλ) = 0. Each iteration solves
//!   [K_t  −q] [δu]     [r]
//!   [cᵀ   c_λ] [δλ] = −[g]
//! by two solves with one factorization: K_t a = q, K_t b = −r, δu = b + δλ a, and
//! δλ = −(g + cᵀb)/(cᵀa + c_λ) for a linear constraint (Crisfield's quadratic for arc length).

use crate::cohesive::History;
use crate::error::{Error, Result};
use crate::model::assembly::mat_vec;
use crate::model::Model;
use crate::solver::corrector::Corrector;
use crate::solver::dot;
use crate::solver::energy::elastic_energy;
use crate::solver::linear::{SparseSolver, Structure};
use std::borrow::Cow;
use std::sync::Arc;

/// A linear functional of the free dofs, ℓ·u (shared, so a solver can cache what it derives
/// from it by identity).
pub type Functional = std::sync::Arc<[f64]>;

/// The path constraint g(Δu, Δλ) = 0 of one step.
#[derive(Clone, Debug)]
pub enum Constraint {
    /// g = c·Δu + c_λ Δλ − s. Load control: c = 0, c_λ = 1; CMOD / displacement control:
    /// c = ∂CMOD/∂u, c_λ = 0; dissipation control: c = ½λ₀q, c_λ = −½qᵀu₀, s = Δτ.
    Linear {
        c: Functional,
        c_lambda: f64,
        s: f64,
    },
    /// Crisfield's cylindrical arc length ‖Δu‖ = Δl; `previous` is the last step's Δu (picks
    /// the forward root).
    Arc { dl: f64, previous: Option<Vec<f64>> },
}

/// A converged (or committed) state.
#[derive(Clone, Debug)]
pub struct State {
    /// Free-dof displacements.
    pub u: Vec<f64>,
    pub lambda: f64,
    pub history: Vec<[History; 2]>,
    /// Dissipated energy (N·mm) and recoverable interface energy (N·mm) at this state.
    pub dissipated: f64,
    pub stored_interface: f64,
    /// Set by the condensed corrector, which solves for the interface dofs only: then only the
    /// interface entries of `u` are current, and this holds the interface forces
    /// g = f_coh − K_e u_I from which the whole field is recovered (one sparse solve,
    /// [`Corrector::whole`]). None: `u` is whole.
    pub pending: Option<Vec<f64>>,
}

pub struct Outcome {
    pub state: State,
    pub iterations: usize,
}

/// Everything reused across iterations and steps (no allocation per iteration).
struct Workspace {
    solver: SparseSolver,
    values: Vec<f64>,
    u_full: Vec<f64>,
    f: Vec<f64>,
    r: Vec<f64>,
    rhs: Vec<f64>,
}

impl Workspace {
    fn new(model: &Model, threads: usize) -> Result<Self> {
        let n = model.dofs.n_free;
        Ok(Workspace {
            solver: SparseSolver::new(model.pattern.symbolic.as_ref(), threads)?,
            values: vec![0.0; model.pattern.nnz()],
            u_full: vec![0.0; model.dofs.n_total()],
            f: vec![0.0; n],
            r: vec![0.0; n],
            rhs: vec![0.0; 2 * n],
        })
    }

    /// Factor the tangent in `values` and solve K_t [a b] = [q −r] into `rhs`.
    fn solve_bordered(&mut self, model: &Model, symmetric: bool) -> Result<()> {
        let n = model.dofs.n_free;
        let structure = if symmetric {
            Structure::Symmetric
        } else {
            Structure::General
        };
        self.solver
            .factor(model.pattern.matrix(&self.values), structure)?;
        self.rhs[..n].copy_from_slice(&model.q);
        for i in 0..n {
            self.rhs[n + i] = -self.r[i];
        }
        self.solver.solve_in_place(&mut self.rhs, 2)
    }
}

/// The failure of a corrector that used up its iterations (the path loop then cuts back).
pub fn not_converged(max_iterations: usize) -> Error {
    Error::Numerical(format!(
        "Newton did not converge in {max_iterations} iterations"
    ))
}

/// The convergence test of every corrector: after at least one correction, the residual is
/// small relative to the load (or internal force) scale, and the energy of the last correction
/// |δuᵀr| is small relative to the largest of the step (after a single correction only the
/// residual is checked).
pub fn converged(
    it: usize,
    res: f64,
    reference: f64,
    last_energy: f64,
    energy0: f64,
    tol: f64,
) -> bool {
    it > 0 && res <= tol * reference && (it == 1 || last_energy <= tol * energy0.max(1e-300))
}

/// The reference energy of a step for [`converged`]: the largest correction energy |δuᵀr| or
/// load-increment work |δλ qᵀδu| of its iterations so far. (The first iteration starts from
/// equilibrium, so its |δuᵀr| is round-off; the work of the load increment is the step's
/// energy scale.)
pub fn step_energy(energy0: f64, correction: f64, load_work: f64) -> f64 {
    energy0.max(correction.abs()).max(load_work.abs())
}

/// The full sparse Newton as a [`Corrector`]: every state it returns is whole. Its
/// workspace (symbolic analysis, work arrays) is created when the first step needs it.
pub struct FullNewton {
    /// The reference load q as a functional (qᵀu: the work).
    q: Functional,
    workspace: Option<Box<Workspace>>,
    threads: usize,
}

impl FullNewton {
    pub fn new(model: &Model, threads: usize) -> Self {
        Self::with_load(model.q.clone().into(), threads)
    }

    /// A full Newton whose reference load is `q` (shared with the caller's caches).
    pub fn with_load(q: Functional, threads: usize) -> Self {
        FullNewton {
            q,
            workspace: None,
            threads,
        }
    }
}

impl Corrector for FullNewton {
    fn kind(&self) -> &'static str {
        "full"
    }

    fn interface_unknowns(&self) -> usize {
        0
    }

    fn load(&self) -> &Functional {
        &self.q
    }

    fn prepare(&mut self, _funcs: &[&Functional]) -> Result<()> {
        Ok(())
    }

    fn correct(
        &mut self,
        model: &Model,
        c: &State,
        constraint: &Constraint,
        tol: f64,
        max_iterations: usize,
    ) -> Result<Outcome> {
        if self.workspace.is_none() {
            self.workspace = Some(Box::new(Workspace::new(model, self.threads)?));
        }
        let ws = self.workspace.as_mut().expect("just created");
        correct(model, ws, c, constraint, tol, max_iterations)
    }

    fn whole<'a>(&self, _model: &Model, s: &'a State) -> Result<Cow<'a, State>> {
        Ok(Cow::Borrowed(s))
    }

    fn functional(&mut self, l: &Functional, s: &State) -> Result<f64> {
        Ok(dot(l, &s.u))
    }

    fn elastic_energy(&mut self, model: &Model, s: &State) -> Result<f64> {
        Ok(elastic_energy(model, s))
    }

    fn take_factored_k0(&mut self) -> Option<(Arc<SparseSolver>, Vec<f64>)> {
        None
    }
}

/// Newton iterations from the committed state `c` under `constraint`.
fn correct(
    model: &Model,
    ws: &mut Workspace,
    c: &State,
    constraint: &Constraint,
    tol: f64,
    max_iterations: usize,
) -> Result<Outcome> {
    let n = model.dofs.n_free;
    let mut du = vec![0.0; n];
    let mut dlambda = 0.0;
    let mut u = c.u.clone();
    let q_norm = dot(&model.q, &model.q).sqrt();
    let mut energy0: f64 = 0.0;
    let mut last_energy = f64::INFINITY;
    for it in 0..=max_iterations {
        let lambda = c.lambda + dlambda;
        // f_int = K_bulk u + f_d + f_coh(u); tangent values = K_bulk + K_coh.
        model.dofs.expand(&u, &mut ws.u_full);
        mat_vec(&model.pattern, &model.k_bulk, &u, &mut ws.f);
        for (f, fd) in ws.f.iter_mut().zip(&model.f_prescribed) {
            *f += fd;
        }
        let f_bulk_norm = dot(&ws.f, &ws.f).sqrt();
        ws.values.copy_from_slice(&model.k_bulk);
        let values = &mut ws.values;
        let mut scatter = |i: usize, k: &[[f64; 8]; 8]| {
            let flat: [f64; 64] = std::array::from_fn(|j| k[j / 8][j % 8]);
            model
                .pattern
                .scatter(values, model.interfaces[i].cell, &flat);
        };
        let sums = model.cohesive(&ws.u_full, &c.history, &mut ws.f, Some(&mut scatter));
        for i in 0..n {
            ws.r[i] = ws.f[i] - lambda * model.q[i];
        }
        let res = dot(&ws.r, &ws.r).sqrt();
        if !res.is_finite() {
            return Err(Error::Numerical(format!(
                "residual is not finite at iteration {it}"
            )));
        }
        let reference = (lambda.abs() * q_norm).max(1e-3 * f_bulk_norm).max(1e-300);
        if converged(it, res, reference, last_energy, energy0, tol) {
            return Ok(Outcome {
                state: State {
                    u,
                    lambda,
                    history: sums.trial,
                    dissipated: sums.dissipated,
                    stored_interface: sums.stored,
                    pending: None,
                },
                iterations: it,
            });
        }
        if it == max_iterations {
            break;
        }
        ws.solve_bordered(model, sums.symmetric)?;
        let (a, b) = ws.rhs.split_at(n);
        let dl = match constraint {
            Constraint::Linear { c: cv, c_lambda, s } => {
                linear_load_step(cv, *c_lambda, *s, &du, dlambda, a, b)?
            }
            Constraint::Arc { dl, previous } => {
                let trial = Trial {
                    c,
                    u: &u,
                    du: &du,
                    dlambda,
                    a,
                    b,
                };
                arc_length_load_step(model, &mut ws.u_full, &trial, *dl, previous.as_ref(), it)?
            }
        };
        let (mut energy, mut load_work) = (0.0, 0.0);
        for i in 0..n {
            let d = b[i] + dl * a[i];
            energy += d * ws.r[i];
            load_work += d * model.q[i];
            du[i] += d;
            u[i] += d;
        }
        dlambda += dl;
        last_energy = energy.abs();
        energy0 = step_energy(energy0, last_energy, dl * load_work);
    }
    Err(not_converged(max_iterations))
}

/// δλ under a linear constraint g = cᵀΔu + c_λ Δλ − s, from the two solves
/// K_t a = q, K_t b = −r:  δλ = −(g + cᵀb)/(cᵀa + c_λ).
fn linear_load_step(
    cv: &[f64],
    c_lambda: f64,
    s: f64,
    du: &[f64],
    dlambda: f64,
    a: &[f64],
    b: &[f64],
) -> Result<f64> {
    let g = dot(cv, du) + c_lambda * dlambda - s;
    let denom = dot(cv, a) + c_lambda;
    if denom.abs() < 1e-300 {
        return Err(Error::Numerical(
            "the path constraint does not control the load factor (cᵀa + c_λ = 0)".into(),
        ));
    }
    Ok(-(g + dot(cv, b)) / denom)
}

/// One iteration's data for the arc-length root: the committed state `c`, the iterate u and
/// its step increments (Δu, Δλ), and the solves K_t a = q, K_t b = −r.
struct Trial<'a> {
    c: &'a State,
    u: &'a [f64],
    du: &'a [f64],
    dlambda: f64,
    a: &'a [f64],
    b: &'a [f64],
}

/// δλ under Crisfield's cylindrical arc length ‖Δu + b + δλ a‖² = Δl²: a root of
/// α δλ² + β δλ + γ = 0, the forward one (or, after the first iteration, the one with the
/// clearly smaller residual). `u_full` is work space.
fn arc_length_load_step(
    model: &Model,
    u_full: &mut [f64],
    t: &Trial,
    dl: f64,
    previous: Option<&Vec<f64>>,
    it: usize,
) -> Result<f64> {
    let (n, a, b, du, u, c, dlambda) = (t.u.len(), t.a, t.b, t.du, t.u, t.c, t.dlambda);
    // ‖Δu + b + δλ a‖² = Δl²  →  α δλ² + β δλ + γ = 0
    let w: Vec<f64> = du.iter().zip(b).map(|(x, y)| x + y).collect();
    let (al, be, ga) = (dot(a, a), 2.0 * dot(a, &w), dot(&w, &w) - dl * dl);
    let disc = be * be - 4.0 * al * ga;
    if disc < 0.0 {
        return Err(Error::Numerical(
            "arc-length constraint has no real root (step too large)".into(),
        ));
    }
    let roots = [
        (-be + disc.sqrt()) / (2.0 * al),
        (-be - disc.sqrt()) / (2.0 * al),
    ];
    // Forward root: the new Δu closest in direction to the previous increment
    // (or to the current one after the first iteration; λ increasing at the start).
    let score = |r: f64| -> f64 {
        let dir = if it > 0 {
            Some(du)
        } else {
            previous.map(|p| p.as_slice())
        };
        match dir {
            Some(p) => w
                .iter()
                .zip(a)
                .zip(p)
                .map(|((wi, ai), pi)| (wi + r * ai) * pi)
                .sum(),
            None => r,
        }
    };
    // After the first iteration prefer the root with the clearly smaller residual:
    // at a sharp snap-back corner the direction rule picks the closing branch.
    let by_residual = if it > 0 {
        let mut residual_at = |root: f64| -> f64 {
            let trial: Vec<f64> = (0..n).map(|i| u[i] + b[i] + root * a[i]).collect();
            model.expand(&trial, u_full);
            let mut f = vec![0.0; n];
            mat_vec(&model.pattern, &model.k_bulk, &trial, &mut f);
            model.cohesive(u_full, &c.history, &mut f, None);
            let lam = c.lambda + dlambda + root;
            (0..n)
                .map(|i| (f[i] + model.f_prescribed[i] - lam * model.q[i]).powi(2))
                .sum::<f64>()
        };
        let (r0, r1) = (residual_at(roots[0]), residual_at(roots[1]));
        if r0 < 0.25 * r1 {
            Some(roots[0])
        } else if r1 < 0.25 * r0 {
            Some(roots[1])
        } else {
            None
        }
    } else {
        None
    };
    Ok(
        by_residual.unwrap_or(if score(roots[0]) >= score(roots[1]) {
            roots[0]
        } else {
            roots[1]
        }),
    )
}
