//! Path following: steps of a control parameter, each a Newton corrector under one constraint,
//! committed on convergence or cut back on failure. Step sizes adapt: grow ×1.5 after an easy
//! step (≤ 4 iterations), shrink ×0.7 after a hard one (> 10), halve on failure, bounded by
//! [min_step, max_step]. A rejected step leaves no trace: histories are committed only here.

use crate::checkpoint::Cursor;
use crate::error::{Error, Result};
use crate::model::Model;
use crate::scene::Solver;
use crate::scene::{AnalysisSpec, Component, Control};
use crate::solver::condensed::{self, Condensed};
use crate::solver::linear::SparseSolver;
use crate::solver::newton::{correct, Constraint, Functional, Outcome, State, Workspace};
use std::borrow::Cow;
use std::sync::Arc;

/// The correctors: Newton on the condensed interface when it fits, the full sparse Newton
/// otherwise and for arc-length steps (created when first needed). States of condensed steps
/// are pending (interface dofs only) until [`Corrector::whole`] recovers them.
pub struct Corrector {
    condensed: Option<Box<Condensed>>,
    /// The reference load q as a functional (qᵀu: the work).
    q: Functional,
    full: Option<Box<Workspace>>,
    threads: usize,
}

impl Corrector {
    /// The corrector `spec.solver` asks for (auto: condensed when it fits and the control is
    /// not arc length; it falls back to the full one if the condensation cannot be built).
    pub fn new(model: &Model, spec: &AnalysisSpec, threads: usize) -> Result<Self> {
        let condense = match spec.solver {
            Solver::Full => false,
            Solver::Condensed => {
                if spec.control == Control::ArcLength {
                    return Err(Error::input(
                        "analysis.solver = \"condensed\" does not support control = \"arc_length\" (use \"dissipation\", or solver = \"full\")",
                    ));
                }
                true
            }
            Solver::Auto => spec.control != Control::ArcLength && condensed::fits(model),
        };
        let condensed = match condense {
            true => match Condensed::new(model, threads) {
                Ok(c) => Some(Box::new(c)),
                Err(_) if spec.solver == Solver::Auto => None,
                Err(e) => return Err(e),
            },
            false => None,
        };
        Ok(Corrector {
            q: condensed
                .as_ref()
                .map_or_else(|| model.q.clone().into(), |c| c.load().clone()),
            condensed,
            full: None,
            threads,
        })
    }

    /// K₀ = K_bulk + K_e and its factorization, when the condensed solver made one (once).
    pub fn take_factored_k0(&mut self) -> Option<(Arc<SparseSolver>, Vec<f64>)> {
        self.condensed.as_mut()?.take_factored_k0()
    }

    /// "condensed" or "full".
    pub fn kind(&self) -> &'static str {
        if self.condensed.is_some() {
            "condensed"
        } else {
            "full"
        }
    }

    fn correct(
        &mut self,
        model: &Model,
        c: &State,
        constraint: &Constraint,
        spec: &AnalysisSpec,
    ) -> Result<Outcome> {
        let (tol, it) = (spec.tolerance, spec.max_iterations);
        match (&mut self.condensed, constraint) {
            (Some(cs), Constraint::Linear { .. }) => cs.correct(model, c, constraint, tol, it),
            _ => {
                let c = self.whole(model, c)?;
                if self.full.is_none() {
                    self.full = Some(Box::new(Workspace::new(model, self.threads)?));
                }
                let ws = self.full.as_mut().expect("just created");
                correct(model, ws, &c, constraint, tol, it)
            }
        }
    }

    /// The state with its whole field: itself, or a copy recovered by one sparse solve when
    /// it is pending.
    pub fn whole<'a>(&self, model: &Model, s: &'a State) -> Result<Cow<'a, State>> {
        match (&self.condensed, &s.pending) {
            (Some(cs), Some(_)) => {
                let mut w = s.clone();
                cs.recover(model, &mut w)?;
                Ok(Cow::Owned(w))
            }
            _ => Ok(Cow::Borrowed(s)),
        }
    }

    /// ℓᵀu (reduced to the interface for a pending state).
    fn functional(&mut self, l: &Functional, s: &State) -> Result<f64> {
        match &mut self.condensed {
            Some(cs) => cs.functional(l, s),
            None => Ok(dot(l, &s.u)),
        }
    }

    /// [`elastic_energy`], also of a pending state.
    fn elastic_energy(&mut self, model: &Model, s: &State) -> Result<f64> {
        match (&mut self.condensed, &s.pending) {
            (Some(cs), Some(_)) => Ok(cs.bulk_energy(s)? + s.stored_interface),
            _ => Ok(elastic_energy(model, s)),
        }
    }

    /// CMOD and load-point deflection of a state (`grad`: their gradients, for pending states).
    fn probes(
        &mut self,
        model: &Model,
        s: &State,
        grad: &[Option<Functional>; 2],
        u_full: &mut [f64],
    ) -> Result<[Option<f64>; 2]> {
        if s.pending.is_none() {
            model.expand(&s.u, u_full);
            return Ok([model.cmod(u_full), model.deflection(u_full)]);
        }
        let mut v = [None, None];
        for (v, g) in v.iter_mut().zip(grad) {
            if let Some(g) = g {
                *v = Some(self.functional(g, s)?);
            }
        }
        Ok(v)
    }

    /// Δu from `previous` to `committed` (both made whole).
    fn increment(
        &self,
        model: &Model,
        committed: &State,
        previous: &Option<State>,
    ) -> Result<Option<Vec<f64>>> {
        let Some(p) = previous else {
            return Ok(None);
        };
        let (a, b) = (self.whole(model, committed)?, self.whole(model, p)?);
        Ok(Some(a.u.iter().zip(&b.u).map(|(x, y)| x - y).collect()))
    }
}

/// One converged step as the recorder sees it.
#[derive(Clone, Debug, serde::Serialize)]
pub struct StepRecord {
    pub step: usize,
    pub lambda: f64,
    pub cmod: Option<f64>,
    pub deflection: Option<f64>,
    /// N·mm
    pub external_work: f64,
    pub elastic_energy: f64,
    pub dissipated: f64,
    pub iterations: usize,
    /// The control in force for this step (dissipation control starts as CMOD control).
    pub control: Control,
}

/// How a run ended.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub enum Status {
    /// A stop criterion was met (load below the fraction of the peak, max CMOD, max steps).
    Completed(String),
    /// A numerical failure; the message says why and what to do.
    Failed(String),
}

pub struct RunStats {
    /// "full" or "condensed".
    pub solver: &'static str,
    /// Interface unknowns of the condensed solver (0 for the full one).
    pub interface_unknowns: usize,
    pub steps: usize,
    pub newton_iterations: usize,
    pub cutbacks: usize,
    pub status: Status,
    /// The stepper's cursor after the last converged step of this call (None if none converged).
    pub cursor: Option<Cursor>,
}

/// The stepper's scalars after a converged step: a [`Cursor`] without its states.
struct Position {
    rec: StepRecord,
    control: Control,
    step_size: f64,
    min_step: f64,
    max_step: f64,
    peak: f64,
    steps: usize,
    newton_iterations: usize,
    cutbacks: usize,
}

impl Position {
    fn cursor(&self, committed: State, previous: Option<State>) -> Cursor {
        Cursor {
            committed,
            rec: self.rec.clone(),
            control: self.control,
            step_size: self.step_size,
            min_step: self.min_step,
            max_step: self.max_step,
            peak: self.peak,
            previous,
            steps: self.steps,
            newton_iterations: self.newton_iterations,
            cutbacks: self.cutbacks,
        }
    }
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// ½ uᵀ K_bulk u + interface stored energy (N·mm): the recoverable energy of a state.
pub fn elastic_energy(model: &Model, s: &State) -> f64 {
    let mut ku = vec![0.0; s.u.len()];
    crate::assembly::mat_vec(&model.pattern, &model.k_bulk, &s.u, &mut ku);
    0.5 * dot(&s.u, &ku) + dot(&s.u, &model.f_prescribed) + s.stored_interface
}

/// (step, min, max) when dissipation control falls back to arc length: the length of the last
/// converged increment, bounded to [1e-4, 4] times it.
fn arc_length_steps(model: &Model, previous_du: &Option<Vec<f64>>) -> (f64, f64, f64) {
    let step = previous_du
        .as_ref()
        .map_or(default_step(model, Control::ArcLength), |d| {
            dot(d, d).sqrt()
        });
    (step, step * 1e-4, step * 4.0)
}

/// Default first step for each control, from the model's scales.
fn default_step(model: &Model, control: Control) -> f64 {
    let h = model.interface_h().unwrap_or(1.0);
    match control {
        Control::Load => 0.05,
        Control::Cmod | Control::Displacement | Control::Dissipation => {
            // about a twentieth of the critical opening, or 1e-3 h
            model
                .law
                .as_ref()
                .map_or(1e-3 * h, |l| (l.critical_opening().min(1e3 * h)) / 20.0)
        }
        Control::ArcLength => 1e-3 * h,
    }
}

/// Run the path-following analysis, calling `record` after every converged step (step 0 is
/// the unloaded state) with the whole state. Never panics on a numerical failure: the status
/// says what happened and everything recorded so far stands.
pub fn run(
    model: &Model,
    spec: &AnalysisSpec,
    threads: usize,
    mut record: impl FnMut(&StepRecord, &State) -> Result<()>,
) -> Result<RunStats> {
    let mut corrector = Corrector::new(model, spec, threads)?;
    run_resumable(model, spec, &mut corrector, None, |r, s, _, c| {
        record(r, &*c.whole(model, s)?)
    })
}

/// [`run`], optionally continuing from a checkpoint's cursor (no step-0 record then); `record`
/// also receives, after each converged step (None for step 0), a maker of the cursor for
/// checkpointing (the states are copied only when it is called), and the corrector, whose
/// [`Corrector::whole`] recovers the field of a pending state. The cursor after the last
/// converged step is returned in [`RunStats::cursor`].
pub fn run_resumable(
    model: &Model,
    spec: &AnalysisSpec,
    corrector: &mut Corrector,
    resume: Option<Cursor>,
    mut record: impl FnMut(&StepRecord, &State, Option<&dyn Fn() -> Cursor>, &Corrector) -> Result<()>,
) -> Result<RunStats> {
    let n = model.dofs.n_free;
    let mut committed = State {
        u: vec![0.0; n],
        lambda: 0.0,
        history: vec![Default::default(); model.interfaces.len()],
        dissipated: 0.0,
        stored_interface: 0.0,
        pending: None,
    };
    let cmod_c: Option<Functional> = model.cmod_gradient().map(Into::into);
    let probe_gradients = [cmod_c.clone(), model.deflection_gradient().map(Into::into)];
    let q = corrector.q.clone();
    if let Some(cs) = corrector.condensed.as_mut() {
        // The functionals every step evaluates, reduced to the interface in one block solve.
        let funcs: Vec<&Functional> = [
            Some(&q),
            probe_gradients[0].as_ref(),
            probe_gradients[1].as_ref(),
        ]
        .into_iter()
        .flatten()
        .collect();
        cs.prepare(&funcs)?;
    }
    let no_c: Functional = vec![0.0; n].into();
    let disp_c = match &spec.displacement {
        Some(d) => {
            let nodes = model.mesh.group_nodes(&d.group).ok_or_else(|| {
                Error::input(format!(
                    "analysis.displacement: unknown group '{}'; the mesh has: {}",
                    d.group,
                    model.mesh.group_names().join(", ")
                ))
            })?;
            let comp = if d.component == Component::X { 0 } else { 1 };
            let mut c = vec![0.0; n];
            for &k in &nodes {
                let e = model.dofs.eq[2 * k + comp];
                if e != crate::dofs::FIXED {
                    c[e] += 1.0 / nodes.len() as f64;
                }
            }
            Some(Functional::from(c))
        }
        None => None,
    };
    if matches!(spec.control, Control::Cmod | Control::Dissipation) && cmod_c.is_none() {
        return Err(Error::input(format!(
            "control = \"{}\" needs the CMOD groups {:?} in the mesh (measure.cmod)",
            if spec.control == Control::Cmod {
                "cmod"
            } else {
                "dissipation"
            },
            ["notch_mouth_left", "notch_mouth_right"]
        )));
    }
    if matches!(spec.control, Control::Cmod | Control::Dissipation)
        && cmod_c.as_ref().is_some_and(|c| c.iter().all(|&v| v == 0.0))
    {
        return Err(Error::input(
            "the CMOD points coincide or are fixed (notch_mouth_left and notch_mouth_right on the same node, e.g. notch_width = 0): the CMOD cannot control the run; give the notch a width > 0, or use control = \"load\", \"displacement\" or \"arc_length\"",
        ));
    }

    let mut control = if spec.control == Control::Dissipation {
        Control::Cmod
    } else {
        spec.control
    };
    let mut step_size = spec.step.unwrap_or_else(|| default_step(model, control));
    let mut min_step = spec.min_step.unwrap_or(step_size * 1e-4);
    let mut max_step = spec.max_step.unwrap_or(step_size * 4.0);
    // A first step outside the bounds starts at the nearer bound (a huge first step would
    // otherwise sample the curve past its peak in one go).
    step_size = step_size.clamp(min_step.min(max_step), max_step);
    // Direction of the control: the CMOD opens, the displacement follows the load.
    let sign = |c: &[f64]| if dot(c, &model.q) < 0.0 { -1.0 } else { 1.0 };

    let mut rec = StepRecord {
        step: 0,
        lambda: 0.0,
        cmod: model.cmod(&vec![0.0; model.dofs.n_total()]),
        deflection: Some(0.0),
        external_work: 0.0,
        elastic_energy: 0.0,
        dissipated: 0.0,
        iterations: 0,
        control,
    };
    if resume.is_none() {
        record(&rec, &committed, None, corrector)?;
    }
    let mut stats = RunStats {
        solver: corrector.kind(),
        interface_unknowns: corrector
            .condensed
            .as_ref()
            .map_or(0, |c| c.interface_unknowns()),
        steps: 0,
        newton_iterations: 0,
        cutbacks: 0,
        status: Status::Completed(String::new()),
        cursor: None,
    };
    let mut position: Option<Position> = None;
    let mut peak = 0.0f64;
    // The committed state before the last step (for the arc-length direction).
    let mut previous: Option<State> = None;
    let mut u_full = vec![0.0; model.dofs.n_total()];
    if let Some(c) = resume {
        (committed, rec, control, peak, previous) =
            (c.committed, c.rec, c.control, c.peak, c.previous);
        (step_size, min_step, max_step) = (c.step_size, c.min_step, c.max_step);
        (stats.steps, stats.newton_iterations, stats.cutbacks) =
            (c.steps, c.newton_iterations, c.cutbacks);
    }
    while stats.steps < spec.max_steps {
        let constraint = match control {
            Control::Load => Constraint::Linear {
                c: no_c.clone(),
                c_lambda: 1.0,
                s: step_size,
            },
            Control::Cmod => {
                let c = cmod_c.clone().expect("checked");
                Constraint::Linear {
                    c,
                    c_lambda: 0.0,
                    s: step_size,
                }
            }
            Control::Displacement => {
                let c = disp_c.clone().expect("checked in scene");
                let s = sign(&c) * step_size;
                Constraint::Linear {
                    c,
                    c_lambda: 0.0,
                    s,
                }
            }
            Control::Dissipation => Constraint::Linear {
                // ΔD = ½(λ₀ qᵀΔu − Δλ qᵀu₀) = Δτ
                c: model.q.iter().map(|q| 0.5 * committed.lambda * q).collect(),
                c_lambda: -0.5 * corrector.functional(&q, &committed)?,
                s: step_size,
            },
            Control::ArcLength => Constraint::Arc {
                dl: step_size,
                previous: corrector.increment(model, &committed, &previous)?,
            },
        };
        match corrector.correct(model, &committed, &constraint, spec) {
            Ok(out) => {
                let s = out.state;
                // Energy balance of the step: trapezoidal work vs. change of stored + dissipated.
                let work = rec.external_work
                    + 0.5
                        * (committed.lambda + s.lambda)
                        * (corrector.functional(&q, &s)? - corrector.functional(&q, &committed)?);
                let elastic = corrector.elastic_energy(model, &s)?;
                let d_step = s.dissipated - committed.dissipated;
                let imbalance =
                    (work - rec.external_work) - (elastic - rec.elastic_energy) - d_step;
                // A jump across a snap-back creates energy: the trapezoidal work exceeds the
                // change of stored plus dissipated energy by the area the skipped branch
                // encloses. A smooth step's imbalance is the trapezoid's O(Δ³) error instead.
                let jumped = imbalance > 0.1 * d_step && imbalance > 1e-3 * work.abs();
                if jumped && control != Control::ArcLength && control != Control::Dissipation {
                    if step_size * 0.5 >= min_step {
                        step_size *= 0.5;
                        stats.cutbacks += 1;
                        continue;
                    }
                    if spec.control == Control::Dissipation {
                        // Still in the CMOD phase of dissipation control: go on by arc length.
                        control = Control::ArcLength;
                        let du = corrector.increment(model, &committed, &previous)?;
                        (step_size, min_step, max_step) = arc_length_steps(model, &du);
                        continue;
                    }
                    let what = match control {
                        Control::Load => "load",
                        Control::Cmod => "CMOD",
                        _ => "displacement",
                    };
                    stats.status = Status::Failed(format!(
                        "snap-back: under {what} control the equilibrium path jumps at step {} (λ = {:.6e}); the energy balance of the step is off by {:.3e} N·mm against {:.3e} N·mm dissipated. {what} control cannot follow a snap-back; use control = \"dissipation\" or \"arc_length\"",
                        stats.steps + 1, committed.lambda, imbalance, d_step
                    ));
                    break;
                }
                stats.steps += 1;
                stats.newton_iterations += out.iterations;
                let [cmod, deflection] =
                    corrector.probes(model, &s, &probe_gradients, &mut u_full)?;
                rec = StepRecord {
                    step: stats.steps,
                    lambda: s.lambda,
                    cmod,
                    deflection,
                    external_work: work,
                    elastic_energy: elastic,
                    dissipated: s.dissipated,
                    iterations: out.iterations,
                    control,
                };
                // Switch to dissipation control once the interface dissipates.
                if spec.control == Control::Dissipation
                    && matches!(control, Control::Cmod | Control::ArcLength)
                    && d_step > 0.0
                {
                    control = Control::Dissipation;
                    step_size = d_step.max(1e-12);
                    min_step = step_size * 1e-4;
                    max_step = spec.max_step.unwrap_or(step_size * 50.0);
                }
                previous = Some(std::mem::replace(&mut committed, s));
                peak = peak.max(committed.lambda.abs());
                if out.iterations <= 4 {
                    step_size = (step_size * 1.5).min(max_step);
                } else if out.iterations > 10 {
                    step_size = (step_size * 0.7).max(min_step);
                }
                let at = Position {
                    rec: rec.clone(),
                    control,
                    step_size,
                    min_step,
                    max_step,
                    peak,
                    steps: stats.steps,
                    newton_iterations: stats.newton_iterations,
                    cutbacks: stats.cutbacks,
                };
                let cursor = || at.cursor(committed.clone(), previous.clone());
                record(&rec, &committed, Some(&cursor), corrector)?;
                position = Some(at);
                // Stop criteria.
                let lam = committed.lambda.abs();
                if peak > 0.0
                    && lam < spec.stop_load_fraction * peak
                    && lam < peak * 0.999
                    && model.law.is_some()
                {
                    stats.status = Status::Completed(format!(
                        "load fell below {} % of the peak",
                        100.0 * spec.stop_load_fraction
                    ));
                    break;
                }
                if let (Some(max), Some(c)) = (spec.max_cmod, rec.cmod) {
                    if c >= max.0 {
                        stats.status = Status::Completed(format!("CMOD reached {} mm", max.0));
                        break;
                    }
                }
            }
            Err(e) => {
                stats.cutbacks += 1;
                if step_size * 0.5 >= min_step {
                    step_size *= 0.5;
                    continue;
                }
                // Dissipation control still in its CMOD phase (damage starts right at a limit
                // point): continue by arc length until the interface dissipates.
                if spec.control == Control::Dissipation && control == Control::Cmod {
                    control = Control::ArcLength;
                    let du = corrector.increment(model, &committed, &previous)?;
                    (step_size, min_step, max_step) = arc_length_steps(model, &du);
                    continue;
                }
                let hint = match control {
                    Control::Load => " — past a limit point load control has no solution; use control = \"cmod\", \"dissipation\" or \"arc_length\"",
                    Control::Cmod | Control::Displacement => " — the load–CMOD curve may snap back here; use control = \"dissipation\" or \"arc_length\"",
                    _ => "",
                };
                stats.status = Status::Failed(format!(
                    "no convergence at step {} (λ = {:.6e}, step size {:.3e} after {} cut-backs): {e}{hint}",
                    stats.steps + 1,
                    committed.lambda,
                    step_size,
                    stats.cutbacks
                ));
                break;
            }
        }
    }
    if stats.steps >= spec.max_steps && stats.status == Status::Completed(String::new()) {
        stats.status = Status::Completed(format!("reached max_steps = {}", spec.max_steps));
    }
    stats.cursor = position.map(|at| at.cursor(committed, previous));
    Ok(stats)
}
