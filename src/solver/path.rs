//! Path following: steps of a control parameter, each a Newton corrector under one constraint
//! (src/solver/control.rs), committed on convergence or cut back on failure; step sizes adapt
//! (src/solver/step_size.rs). A rejected step leaves no trace: histories are committed only
//! here. Every converged state goes to the caller's recorder; nothing here writes files.

use crate::error::{Error, Result};
use crate::model::Model;
use crate::scene::{AnalysisSpec, Control};
use crate::solver::control::{self, Controls};
use crate::solver::corrector::{self, Corrector};
use crate::solver::cursor::Cursor;
use crate::solver::energy::StepEnergy;
use crate::solver::newton::{Functional, Outcome, State};
use crate::solver::step_size::StepSize;
use std::borrow::Cow;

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
    /// The cursor after the last converged step of this call (None if none converged).
    pub cursor: Option<Cursor>,
}

/// A converged state handed to the recorder.
pub struct Converged<'a> {
    pub rec: &'a StepRecord,
    /// The state; pending (interface dofs only) after a condensed step, see [`Self::whole`].
    pub state: &'a State,
    /// The cursor after this step, for a checkpoint; None for step 0 (the unloaded state,
    /// from which a run simply starts again).
    pub cursor: Option<&'a Cursor>,
    model: &'a Model,
    corrector: &'a dyn Corrector,
}

impl Converged<'_> {
    /// The state with its whole field (recovered by one sparse solve when pending).
    pub fn whole(&self) -> Result<Cow<'_, State>> {
        self.corrector.whole(self.model, self.state)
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
    let mut corrector = corrector::select(model, spec, threads)?;
    run_resumable(model, spec, corrector.as_mut(), None, |step| {
        record(step.rec, &*step.whole()?)
    })
}

/// [`run`] with a given corrector, optionally continuing from a cursor (no step-0 record
/// then); `record` receives each converged state as it is (pending or whole). The cursor
/// after the last converged step is returned in [`RunStats::cursor`].
pub fn run_resumable(
    model: &Model,
    spec: &AnalysisSpec,
    corrector: &mut dyn Corrector,
    resume: Option<Cursor>,
    mut record: impl FnMut(&Converged) -> Result<()>,
) -> Result<RunStats> {
    let controls = Controls::new(model, spec)?;
    let probes = Probes::new(model, controls.cmod().cloned());
    // The functionals every step evaluates (a condensed corrector reduces them in one solve).
    let q = corrector.load().clone();
    let [cmod, deflection] = &probes.gradients;
    let every_step: Vec<&Functional> = [Some(&q), cmod.as_ref(), deflection.as_ref()]
        .into_iter()
        .flatten()
        .collect();
    corrector.prepare(&every_step)?;
    let resumed = resume.is_some();
    let at = resume.unwrap_or_else(|| Cursor::start(model, spec));
    let mut stepper = Stepper {
        control: at.control,
        step: at.step,
        cutbacks: at.cutbacks,
        at,
        advanced: false,
        model,
        spec,
        corrector,
        controls,
        probes,
    };
    if !resumed {
        record(&stepper.converged(false))?;
    }
    let status = loop {
        if stepper.at.steps >= spec.max_steps {
            break Status::Completed(format!("reached max_steps = {}", spec.max_steps));
        }
        match stepper.attempt()? {
            Attempt::Retry => continue,
            Attempt::Stop(status) => break status,
            Attempt::Committed => {
                record(&stepper.converged(true))?;
                if let Some(status) = stepper.stop_rule() {
                    break status;
                }
            }
        }
    };
    Ok(RunStats {
        solver: stepper.corrector.kind(),
        interface_unknowns: stepper.corrector.interface_unknowns(),
        steps: stepper.at.steps,
        newton_iterations: stepper.at.newton_iterations,
        cutbacks: stepper.cutbacks,
        status,
        cursor: stepper.advanced.then_some(stepper.at),
    })
}

/// What became of one attempted step.
enum Attempt {
    /// Converged and committed.
    Committed,
    /// Cut back (or switched control): try again from the same state.
    Retry,
    /// The run cannot go on.
    Stop(Status),
}

/// The stepper: the committed position and the step being tried.
struct Stepper<'a> {
    /// At the last converged step (or where the run started).
    at: Cursor,
    /// The step being tried: control, size and the cut-backs so far; copied into `at` when it
    /// converges, changed by cut-backs and control switches until then.
    control: Control,
    step: StepSize,
    cutbacks: usize,
    /// Whether a step converged in this call.
    advanced: bool,
    model: &'a Model,
    spec: &'a AnalysisSpec,
    corrector: &'a mut dyn Corrector,
    controls: Controls,
    probes: Probes,
}

impl Stepper<'_> {
    /// Correct under the constraint of the control in force, then commit or cut back.
    fn attempt(&mut self) -> Result<Attempt> {
        let (model, spec) = (self.model, self.spec);
        let constraint = self.controls.constraint(
            model,
            self.control,
            self.step.size,
            &self.at,
            self.corrector,
        )?;
        let c = &self.at.committed;
        match self
            .corrector
            .correct(model, c, &constraint, spec.tolerance, spec.max_iterations)
        {
            Ok(out) => {
                let energy = StepEnergy::of(self.corrector, model, c, &self.at.rec, &out.state)?;
                if energy.jumped()
                    && !matches!(self.control, Control::ArcLength | Control::Dissipation)
                {
                    return self.after_jump(&energy);
                }
                self.commit(out, &energy)?;
                Ok(Attempt::Committed)
            }
            Err(e) => self.after_failure(e),
        }
    }

    /// A converged step that jumped a snap-back under a control that cannot follow one:
    /// halve it, else (dissipation control's CMOD phase) go on by arc length, else stop.
    fn after_jump(&mut self, energy: &StepEnergy) -> Result<Attempt> {
        if self.step.halve() {
            self.cutbacks += 1;
            return Ok(Attempt::Retry);
        }
        if control::falls_back_to_arc_length(self.spec.control, self.control) {
            self.switch_to_arc_length()?;
            return Ok(Attempt::Retry);
        }
        let what = match self.control {
            Control::Load => "load",
            Control::Cmod => "CMOD",
            _ => "displacement",
        };
        Ok(Attempt::Stop(Status::Failed(format!(
            "snap-back: under {what} control the equilibrium path jumps at step {} (λ = {:.6e}); the energy balance of the step is off by {:.3e} N·mm against {:.3e} N·mm dissipated. {what} control cannot follow a snap-back; use control = \"dissipation\" or \"arc_length\"",
            self.at.steps + 1, self.at.committed.lambda, energy.imbalance, energy.dissipated
        ))))
    }

    /// A step whose Newton iterations failed: halve it, else (dissipation control's CMOD
    /// phase, damage starting right at a limit point) go on by arc length until the interface
    /// dissipates, else stop.
    fn after_failure(&mut self, e: Error) -> Result<Attempt> {
        self.cutbacks += 1;
        if self.step.halve() {
            return Ok(Attempt::Retry);
        }
        if control::falls_back_to_arc_length(self.spec.control, self.control) {
            self.switch_to_arc_length()?;
            return Ok(Attempt::Retry);
        }
        let hint = match self.control {
            Control::Load => " — past a limit point load control has no solution; use control = \"cmod\", \"dissipation\" or \"arc_length\"",
            Control::Cmod | Control::Displacement => " — the load–CMOD curve may snap back here; use control = \"dissipation\" or \"arc_length\"",
            _ => "",
        };
        Ok(Attempt::Stop(Status::Failed(format!(
            "no convergence at step {} (λ = {:.6e}, step size {:.3e} after {} cut-backs): {e}{hint}",
            self.at.steps + 1,
            self.at.committed.lambda,
            self.step.size,
            self.cutbacks
        ))))
    }

    /// Go on by arc length, from the length of the last converged increment.
    fn switch_to_arc_length(&mut self) -> Result<()> {
        self.control = Control::ArcLength;
        let du =
            self.corrector
                .increment(self.model, &self.at.committed, self.at.previous.as_ref())?;
        let default = control::default_step(self.model, Control::ArcLength);
        self.step = StepSize::arc_length(du.as_deref(), default);
        Ok(())
    }

    /// Commit a converged step: its record, the switch to dissipation control once the
    /// interface dissipates, the peak, the next step size.
    fn commit(&mut self, out: Outcome, energy: &StepEnergy) -> Result<()> {
        let s = out.state;
        self.at.steps += 1;
        self.at.newton_iterations += out.iterations;
        let [cmod, deflection] = self.probes.measure(self.corrector, self.model, &s)?;
        self.at.rec = StepRecord {
            step: self.at.steps,
            lambda: s.lambda,
            cmod,
            deflection,
            external_work: energy.work,
            elastic_energy: energy.elastic,
            dissipated: s.dissipated,
            iterations: out.iterations,
            control: self.control,
        };
        if control::dissipation_takes_over(self.spec.control, self.control, energy.dissipated) {
            self.control = Control::Dissipation;
            self.step = StepSize::dissipation(energy.dissipated, self.spec.max_step);
        }
        self.at.previous = Some(std::mem::replace(&mut self.at.committed, s));
        self.at.peak = self.at.peak.max(self.at.committed.lambda.abs());
        self.step.adapt(out.iterations);
        (self.at.control, self.at.step, self.at.cutbacks) =
            (self.control, self.step, self.cutbacks);
        self.advanced = true;
        Ok(())
    }

    /// The committed state for the recorder (with the cursor after a step, not at step 0).
    fn converged(&self, with_cursor: bool) -> Converged<'_> {
        Converged {
            rec: &self.at.rec,
            state: &self.at.committed,
            cursor: with_cursor.then_some(&self.at),
            model: self.model,
            corrector: &*self.corrector,
        }
    }

    /// The stop rules after a committed step: the load fell below its fraction of the peak
    /// (softening runs), or the CMOD reached its maximum.
    fn stop_rule(&self) -> Option<Status> {
        let spec = self.spec;
        let (lam, peak) = (self.at.committed.lambda.abs(), self.at.peak);
        if peak > 0.0
            && lam < spec.stop_load_fraction * peak
            && lam < peak * 0.999
            && self.model.law.is_some()
        {
            return Some(Status::Completed(format!(
                "load fell below {} % of the peak",
                100.0 * spec.stop_load_fraction
            )));
        }
        if let (Some(max), Some(c)) = (spec.max_cmod, self.at.rec.cmod) {
            if c >= max.0 {
                return Some(Status::Completed(format!("CMOD reached {} mm", max.0)));
            }
        }
        None
    }
}

/// CMOD and load-point deflection of converged states.
struct Probes {
    /// Their gradients (CMOD first), evaluated as functionals on pending states.
    gradients: [Option<Functional>; 2],
    /// Work array: a whole state's field with the prescribed dofs.
    u_full: Vec<f64>,
}

impl Probes {
    fn new(model: &Model, cmod: Option<Functional>) -> Self {
        Probes {
            gradients: [cmod, model.deflection_gradient().map(Into::into)],
            u_full: vec![0.0; model.dofs.n_total()],
        }
    }

    /// From the field of a whole state; by the gradients for a pending one.
    fn measure(
        &mut self,
        corrector: &mut dyn Corrector,
        model: &Model,
        s: &State,
    ) -> Result<[Option<f64>; 2]> {
        if s.pending.is_none() {
            model.expand(&s.u, &mut self.u_full);
            return Ok([model.cmod(&self.u_full), model.deflection(&self.u_full)]);
        }
        let mut v = [None, None];
        for (v, g) in v.iter_mut().zip(&self.gradients) {
            if let Some(g) = g {
                *v = Some(corrector.functional(g, s)?);
            }
        }
        Ok(v)
    }
}
