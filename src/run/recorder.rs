//! The recorder of a path-following run: what becomes of every converged state. Its rows go
//! to `curve.csv` and `crack_state.csv`, its fields (every `output.vtk_every` steps) to
//! `steps/step_NNNNN.vtu` listed in `fields.pvd`; it keeps the peak (and locates it between
//! the curve's rows at the end), shows progress and
//! writes `checkpoint.bin` (at most once a second while running, and after the last step).

use super::curve;
use crate::error::{Error, Result};
use crate::model::Model;
use crate::output::vtk;
use crate::post::crack_state::{crack_state, CrackState};
use crate::post::fields::fields;
use crate::post::peak_between_steps::PeakBetweenSteps;
use crate::run::checkpoint::{self, Checkpoint, Recorded};
use crate::run::progress::Progress;
use crate::run::tables::{crack_state_row, Table, CRACK_STATE_HEADER};
use crate::solver::corrector::Corrector;
use crate::solver::cursor::Cursor;
use crate::solver::newton::State;
use crate::solver::path::{Converged, RunStats, StepRecord};
use std::path::Path;
use std::time::Instant;

/// Seconds between checkpoints while a run goes on (the last step is always checkpointed).
const CHECKPOINT_EVERY_S: f64 = 1.0;

pub struct Recorder<'a> {
    model: &'a Model,
    out: &'a Path,
    /// Newtons per unit λ; the whole specimen's energies per the model's (2 for a half model).
    load_scale: f64,
    energy_scale: f64,
    vtk_every: usize,
    curve: Table,
    crack: Table,
    pvd: Vec<(f64, String)>,
    /// The step of the largest |λ|, its crack state and its state.
    peak: Option<(StepRecord, CrackState, State)>,
    /// The last recorded step and its crack state.
    last: Option<(StepRecord, CrackState)>,
    /// The last recorded state where no cursor holds it (step 0, or where a resumed run
    /// started).
    start: Option<State>,
    progress: Progress,
    last_checkpoint: Option<Instant>,
    /// A converged step newer than the last checkpoint.
    unsaved: bool,
}

/// What the recorder kept for the summary.
pub struct Recording {
    pub peak: Option<(StepRecord, CrackState)>,
    /// The peak between steps of the curve's rows.
    pub interpolated: Option<PeakBetweenSteps>,
    pub last: Option<StepRecord>,
}

impl<'a> Recorder<'a> {
    /// A recorder writing into `out`; resuming, it goes on from the checkpoint's outputs and
    /// cursor.
    pub fn new(
        model: &'a Model,
        out: &'a Path,
        load_scale: f64,
        vtk_every: usize,
        resume: Option<(Recorded, &Cursor)>,
    ) -> Self {
        let (curve_text, crack_text, pvd, peak, last, start) = match resume {
            Some((r, cursor)) => (
                r.curve_csv,
                r.crack_csv,
                r.pvd,
                r.peak,
                Some((cursor.rec.clone(), r.last_crack)),
                Some(cursor.committed.clone()),
            ),
            None => (
                curve::HEADER.to_string(),
                CRACK_STATE_HEADER.to_string(),
                Vec::new(),
                None,
                None,
                None,
            ),
        };
        Recorder {
            model,
            out,
            load_scale,
            // A half model carries half of every energy; reports are for the whole specimen.
            energy_scale: if model.symmetry { 2.0 } else { 1.0 },
            vtk_every,
            curve: Table::new(out.join("curve.csv"), curve_text),
            crack: Table::new(out.join("crack_state.csv"), crack_text),
            pvd,
            peak,
            last,
            start,
            progress: Progress::new(),
            last_checkpoint: None,
            unsaved: false,
        }
    }

    /// Record one converged state.
    pub fn record(&mut self, step: &Converged) -> Result<()> {
        let (rec, state) = (step.rec, step.state);
        curve::row(rec, self.load_scale, self.energy_scale, self.curve.rows());
        let cs = crack_state(self.model, state);
        let is_peak = self
            .peak
            .as_ref()
            .is_none_or(|(p, _, _)| rec.lambda.abs() > p.lambda.abs());
        if is_peak {
            self.peak = Some((rec.clone(), cs.clone(), state.clone()));
        }
        if self.vtk_every > 0 && rec.step % self.vtk_every == 0 {
            write_fields(
                self.model,
                self.out,
                &mut self.pvd,
                rec.step,
                &*step.whole()?,
            )?;
            vtk::write_pvd(&self.out.join("fields.pvd"), &self.pvd)?;
        }
        crack_state_row(rec, self.load_scale, &cs, self.crack.rows());
        self.curve.write()?;
        self.crack.write()?;
        let load = rec.lambda * self.load_scale;
        self.progress.step(rec.step, load, rec.cmod.unwrap_or(0.0));
        self.last = Some((rec.clone(), cs));
        match step.cursor {
            None => self.start = Some(state.clone()),
            // At most one checkpoint a second while running (each is a rename over the last,
            // which the file system flushes); the newest one is always written at the end.
            Some(cursor) => {
                let due = self
                    .last_checkpoint
                    .is_none_or(|t| t.elapsed().as_secs_f64() >= CHECKPOINT_EVERY_S);
                if due {
                    self.checkpoint(cursor.clone())?;
                    self.last_checkpoint = Some(Instant::now());
                }
                self.unsaved = !due;
            }
        }
        Ok(())
    }

    /// After the run: the last checkpoint, and the fields of the peak and the last state
    /// (always written, whatever the cadence).
    pub fn finish(mut self, stats: &RunStats, corrector: &dyn Corrector) -> Result<Recording> {
        if let (true, Some(c)) = (self.unsaved, &stats.cursor) {
            self.checkpoint(c.clone())?;
        }
        let last_state = stats
            .cursor
            .as_ref()
            .map(|c| &c.committed)
            .or(self.start.as_ref());
        self.progress.finish();
        if self.vtk_every > 0 {
            let last_step = self.last.as_ref().map_or(0, |r| r.0.step);
            for (step, st) in [
                self.peak.as_ref().map(|(r, _, s)| (r.step, s)),
                last_state.map(|s| (last_step, s)),
            ]
            .into_iter()
            .flatten()
            {
                if step % self.vtk_every != 0 {
                    let whole = corrector.whole(self.model, st)?;
                    write_fields(self.model, self.out, &mut self.pvd, step, &whole)?;
                }
            }
            self.pvd.sort_by(|a, b| a.0.total_cmp(&b.0));
            self.pvd.dedup_by(|a, b| a.0 == b.0);
            vtk::write_pvd(&self.out.join("fields.pvd"), &self.pvd)?;
        }
        let interpolated = (self.peak.as_ref())
            .and_then(|(r, _, _)| curve::peak_between_steps(self.curve.text(), r, self.load_scale));
        Ok(Recording {
            interpolated,
            peak: self.peak.map(|(r, cs, _)| (r, cs)),
            last: self.last.map(|(r, _)| r),
        })
    }

    /// Write `checkpoint.bin`: the cursor and what has been recorded so far.
    fn checkpoint(&self, cursor: Cursor) -> Result<()> {
        let recorded = Recorded {
            curve_csv: self.curve.text().to_string(),
            crack_csv: self.crack.text().to_string(),
            pvd: self.pvd.clone(),
            peak: self.peak.clone(),
            last_crack: self.last.as_ref().map(|r| r.1.clone()).unwrap_or_default(),
        };
        let ck = Checkpoint {
            free_dofs: self.model.dofs.n_free,
            interface_cells: self.model.interfaces.len(),
            cursor,
            recorded,
        };
        checkpoint::write(self.out, &ck)
    }
}

/// `steps/step_NNNNN.vtu` of a whole state, listed in `pvd`. The directory is created with the
/// first field, so an input error found by the solver's setup leaves no output behind.
fn write_fields(
    model: &Model,
    out: &Path,
    pvd: &mut Vec<(f64, String)>,
    step: usize,
    state: &State,
) -> Result<()> {
    let name = format!("steps/step_{step:05}.vtu");
    let (pf, cf) = fields(model, state)?;
    let steps_dir = out.join("steps");
    std::fs::create_dir_all(&steps_dir).map_err(|e| Error::io(&steps_dir, e))?;
    vtk::write_vtu(&out.join(&name), &model.mesh, &pf, &cf)?;
    pvd.push((step as f64, name));
    Ok(())
}
