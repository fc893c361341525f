//! The recorder of a particle run: what becomes of every recorded row. Its rows go to
//! `curve.csv`, `crack_state.csv` (the FE run's columns), `quasi_static.csv` and
//! `breakage.csv`; its fields (every `output.vtk_every` rows, and the peak and the last row)
//! to `steps/particles_NNNNN.vtu` and `steps/bonds_NNNNN.vtu` listed in `fields.pvd` and
//! `bonds.pvd` (`output::particles_vtu`); it keeps the peak (and locates it between the
//! curve's rows at the end), shows progress and writes
//! `checkpoint.bin` (at most once a second while running, and the newest at the end).
//!
//! The checkpoint of every row is encoded when the row is recorded (an O(N) copy, small
//! beside the integrator steps between two rows), so the newest *good* row can always be
//! saved — also when the next chunk of steps fails.

use super::checkpoint::{self, Checkpoint, Recorded};
use super::rows::{quasi_static_row, Sample, QUASI_STATIC_HEADER};
use super::summary::GenesisSummary;
use crate::bpm::crack_state::BrokenBond;
use crate::error::Result;
use crate::output::breakage_table::{breakage_row, BREAKAGE_HEADER};
use crate::output::particles_vtu::{bond_file, particle_file, write_collections};
use crate::post::peak_between_steps::PeakBetweenSteps;
use crate::run::curve;
use crate::run::progress::Progress;
use crate::run::tables::{crack_state_row, Table, CRACK_STATE_HEADER};
use crate::scene::particles::ParticleControl;
use std::path::Path;
use std::time::Instant;

/// Seconds between checkpoints while a run goes on.
const CHECKPOINT_EVERY_S: f64 = 1.0;

/// The live state of a run, as the recorder needs it.
pub trait Snapshot {
    /// Write the particle and bond fields of the current state for row `step` under `out`
    /// (`broken`: every bond broken so far).
    fn write_fields(&self, out: &Path, step: usize, broken: &[BrokenBond]) -> Result<()>;
    /// The bending test's checkpoint of the current state.
    fn checkpoint(&self) -> Result<Vec<u8>>;
}

pub struct Recorder<'a> {
    out: &'a Path,
    control: ParticleControl,
    vtk_every: usize,
    fingerprint: String,
    genesis: GenesisSummary,
    curve: Table,
    crack: Table,
    quasi_static: Table,
    breakage: Table,
    outputs: Vec<usize>,
    broken: Vec<BrokenBond>,
    peak: Option<Sample>,
    last: Option<Sample>,
    peak_only_fields: Option<usize>,
    progress: Progress,
    last_checkpoint: Option<Instant>,
    /// The checkpoint of the newest row, when it is not yet on disk.
    unsaved: Option<Vec<u8>>,
}

/// What the recorder kept for the summary.
pub struct Recording {
    pub peak: Option<Sample>,
    /// The peak between steps of the curve's rows.
    pub interpolated: Option<PeakBetweenSteps>,
    pub last: Option<Sample>,
    pub quasi_static_csv: String,
}

impl<'a> Recorder<'a> {
    /// A recorder writing into `out`; resuming, it goes on from the checkpoint's outputs.
    pub fn new(
        out: &'a Path,
        control: ParticleControl,
        vtk_every: usize,
        fingerprint: String,
        genesis: GenesisSummary,
        resumed: Option<Recorded>,
    ) -> Self {
        let r = resumed.unwrap_or_else(|| Recorded {
            curve_csv: curve::HEADER.to_string(),
            crack_csv: CRACK_STATE_HEADER.to_string(),
            quasi_static_csv: QUASI_STATIC_HEADER.to_string(),
            breakage_csv: BREAKAGE_HEADER.to_string(),
            ..Recorded::default()
        });
        Recorder {
            out,
            control,
            vtk_every,
            fingerprint,
            genesis,
            curve: Table::new(out.join("curve.csv"), r.curve_csv),
            crack: Table::new(out.join("crack_state.csv"), r.crack_csv),
            quasi_static: Table::new(out.join("quasi_static.csv"), r.quasi_static_csv),
            breakage: Table::new(out.join("breakage.csv"), r.breakage_csv),
            outputs: r.outputs,
            broken: r.broken,
            peak: r.peak,
            last: r.last,
            peak_only_fields: r.peak_only_fields,
            progress: Progress::new(),
            last_checkpoint: None,
            unsaved: None,
        }
    }

    /// The last recorded row (None before the first).
    pub fn last(&self) -> Option<&Sample> {
        self.last.as_ref()
    }

    /// The peak row so far.
    pub fn peak(&self) -> Option<&Sample> {
        self.peak.as_ref()
    }

    /// Every bond broken up to the last recorded row.
    pub fn broken(&self) -> &[BrokenBond] {
        &self.broken
    }

    /// Record one row: its table rows (`breakages`: the bonds broken since the previous row,
    /// each with its integrator step; `breakage.csv` gives them the row's load and CMOD), its
    /// fields when due, its checkpoint.
    pub fn record(
        &mut self,
        sample: Sample,
        breakages: &[(usize, BrokenBond)],
        state: &dyn Snapshot,
    ) -> Result<()> {
        let rec = sample.step_record(self.control);
        curve::row(&rec, 1.0, 1.0, self.curve.rows());
        crack_state_row(&rec, 1.0, &sample.crack, self.crack.rows());
        quasi_static_row(&sample, self.quasi_static.rows());
        for (step, bond) in breakages {
            breakage_row(
                *step,
                bond,
                sample.load,
                Some(sample.cmod),
                self.breakage.rows(),
            );
            self.broken.push(*bond);
        }
        let is_peak = self
            .peak
            .as_ref()
            .is_none_or(|p| sample.load.abs() > p.load.abs());
        // Fields from the first step on (row 0 is the specimen before any force evaluation).
        let fields = self.vtk_every > 0 && sample.integrator_step > 0;
        let on_cadence = fields && sample.step.is_multiple_of(self.vtk_every);
        if on_cadence || (fields && is_peak) {
            self.write_fields(state, sample.step)?;
        }
        if is_peak {
            // The previous peak's fields, written only because it was the peak, go.
            if let Some(old) = self.peak_only_fields.take() {
                self.remove_fields(old)?;
            }
            if fields && !on_cadence {
                self.peak_only_fields = Some(sample.step);
            }
            self.peak = Some(sample.clone());
        }
        for table in [
            &mut self.curve,
            &mut self.crack,
            &mut self.quasi_static,
            &mut self.breakage,
        ] {
            table.write()?;
        }
        self.progress.step(sample.step, sample.load, sample.cmod);
        self.last = Some(sample);
        let bytes = checkpoint::encode(&Checkpoint {
            fingerprint: self.fingerprint.clone(),
            genesis: self.genesis.clone(),
            recorded: self.recorded(),
            test: state.checkpoint()?,
        });
        let due = self
            .last_checkpoint
            .is_none_or(|t| t.elapsed().as_secs_f64() >= CHECKPOINT_EVERY_S);
        if due {
            checkpoint::write(self.out, &bytes)?;
            self.last_checkpoint = Some(Instant::now());
            self.unsaved = None;
        } else {
            self.unsaved = Some(bytes);
        }
        Ok(())
    }

    /// After the run: the newest checkpoint, and the fields of the last row when the run
    /// `completed` (a failed run's live state is past its last good row: its checkpoint keeps
    /// that row).
    pub fn finish(mut self, state: &dyn Snapshot, completed: bool) -> Result<Recording> {
        if let Some(bytes) = self.unsaved.take() {
            checkpoint::write(self.out, &bytes)?;
        }
        self.progress.finish();
        if let (true, true, Some(last)) = (completed, self.vtk_every > 0, &self.last) {
            let step = last.step;
            if last.integrator_step > 0 && !self.outputs.contains(&step) {
                self.write_fields(state, step)?;
            }
        }
        let interpolated = (self.peak.as_ref()).and_then(|p| {
            curve::peak_between_steps(self.curve.text(), &p.step_record(self.control), 1.0)
        });
        Ok(Recording {
            interpolated,
            peak: self.peak,
            last: self.last,
            quasi_static_csv: self.quasi_static.text().to_string(),
        })
    }

    fn recorded(&self) -> Recorded {
        Recorded {
            curve_csv: self.curve.text().to_string(),
            crack_csv: self.crack.text().to_string(),
            quasi_static_csv: self.quasi_static.text().to_string(),
            breakage_csv: self.breakage.text().to_string(),
            outputs: self.outputs.clone(),
            broken: self.broken.clone(),
            peak: self.peak.clone(),
            last: self.last.clone(),
            peak_only_fields: self.peak_only_fields,
        }
    }

    /// The fields of row `step`, listed in `fields.pvd` and `bonds.pvd`.
    fn write_fields(&mut self, state: &dyn Snapshot, step: usize) -> Result<()> {
        state.write_fields(self.out, step, &self.broken)?;
        self.outputs.push(step);
        self.outputs.sort_unstable();
        self.outputs.dedup();
        self.write_collections()
    }

    /// Remove the fields of row `step` (files and .pvd entries).
    fn remove_fields(&mut self, step: usize) -> Result<()> {
        for name in [particle_file(step), bond_file(step)] {
            let _ = std::fs::remove_file(self.out.join(name));
        }
        self.outputs.retain(|&s| s != step);
        self.write_collections()
    }

    /// `fields.pvd` and `bonds.pvd`, the row index as the time step (as FE runs do).
    fn write_collections(&self) -> Result<()> {
        let steps: Vec<(f64, usize)> = self.outputs.iter().map(|&s| (s as f64, s)).collect();
        write_collections(self.out, &steps)
    }
}
