//! Checkpoints of a path-following run: `OUT/checkpoint.bin`, rewritten atomically after
//! every converged step, holds everything needed to continue exactly where the run stood —
//! the stepper's [`Cursor`] (state u, λ, histories, energies, step size and bounds, control,
//! counters, peak so far, the state before the last step) and the recorder's [`Recorded`] outputs
//! (curve.csv and crack_state.csv text, the .pvd entries, the peak step with its state).
//!
//! Format (little endian, compact, exact): the magic `FPZCKPT2`, then a sequence of fields;
//! every f64 is stored as its IEEE-754 bits, so a resumed run starts from bit-identical
//! numbers and reproduces the uninterrupted run's curve rows. Lengths are u64 and are checked
//! against the bytes that remain before anything is allocated: a truncated or corrupted file
//! is a clean error, never a panic or a huge allocation.

use crate::atomic_file;
use crate::cohesive::History;
use crate::error::{Error, Result};
use crate::post::crack_state::CrackState;
use crate::run::binary::{Reader, Writer};
use crate::scene::Control;
use crate::solver::cursor::Cursor;
use crate::solver::newton::State;
use crate::solver::path::StepRecord;
use crate::solver::step_size::StepSize;
use std::path::{Path, PathBuf};

const MAGIC: &[u8; 8] = b"FPZCKPT2";
/// File name inside the output directory.
pub const FILE: &str = "checkpoint.bin";

/// What the recorder (src/run/recorder.rs) has written so far.
#[derive(Clone, Debug, Default)]
pub struct Recorded {
    pub curve_csv: String,
    pub crack_csv: String,
    pub pvd: Vec<(f64, String)>,
    /// The peak step, its crack state and its state (for the peak's fields at the end).
    pub peak: Option<(StepRecord, CrackState, State)>,
    /// Crack state of the last converged step.
    pub last_crack: CrackState,
}

/// A whole checkpoint, with the model sizes it belongs to.
#[derive(Clone, Debug)]
pub struct Checkpoint {
    pub free_dofs: usize,
    pub interface_cells: usize,
    pub cursor: Cursor,
    pub recorded: Recorded,
}

pub fn path(out: &Path) -> PathBuf {
    out.join(FILE)
}

// ------------------------------------------------------------------ encoding

impl Writer {
    fn control(&mut self, c: Control) {
        self.u64(control_code(c));
    }
    fn state(&mut self, s: &State) {
        self.vec(&s.u);
        self.f64(s.lambda);
        self.u64(s.history.len() as u64);
        for h in s.history.iter().flatten() {
            self.f64(h.kappa);
            self.f64(h.slip);
            self.f64(h.friction_work);
        }
        self.f64(s.dissipated);
        self.f64(s.stored_interface);
        self.u64(s.pending.is_some() as u64);
        self.vec(s.pending.as_deref().unwrap_or(&[]));
    }
    fn rec(&mut self, r: &StepRecord) {
        self.u64(r.step as u64);
        self.f64(r.lambda);
        self.opt_f64(r.cmod);
        self.opt_f64(r.deflection);
        self.f64(r.external_work);
        self.f64(r.elastic_energy);
        self.f64(r.dissipated);
        self.u64(r.iterations as u64);
        self.control(r.control);
    }
}

fn control_code(c: Control) -> u64 {
    match c {
        Control::Load => 0,
        Control::Cmod => 1,
        Control::Displacement => 2,
        Control::ArcLength => 3,
        Control::Dissipation => 4,
    }
}

/// Encodes a checkpoint.
pub fn encode(ck: &Checkpoint) -> Vec<u8> {
    let mut w = Writer(MAGIC.to_vec());
    w.u64(ck.free_dofs as u64);
    w.u64(ck.interface_cells as u64);
    let c = &ck.cursor;
    w.state(&c.committed);
    w.rec(&c.rec);
    w.control(c.control);
    for v in [c.step.size, c.step.min, c.step.max, c.peak] {
        w.f64(v);
    }
    w.u64(c.previous.is_some() as u64);
    if let Some(p) = &c.previous {
        w.state(p);
    }
    for v in [c.steps, c.newton_iterations, c.cutbacks] {
        w.u64(v as u64);
    }
    let r = &ck.recorded;
    w.str(&r.curve_csv);
    w.str(&r.crack_csv);
    w.u64(r.pvd.len() as u64);
    for (t, name) in &r.pvd {
        w.f64(*t);
        w.str(name);
    }
    w.u64(r.peak.is_some() as u64);
    if let Some((rec, cs, st)) = &r.peak {
        w.rec(rec);
        w.crack(cs);
        w.state(st);
    }
    w.crack(&r.last_crack);
    w.0
}

/// Writes `OUT/checkpoint.bin` atomically.
pub fn write(out: &Path, ck: &Checkpoint) -> Result<()> {
    atomic_file::write_replace(&path(out), &encode(ck))
}

// ------------------------------------------------------------------ decoding

impl Reader<'_> {
    fn control(&mut self) -> Result<Control> {
        Ok(match self.u64()? {
            0 => Control::Load,
            1 => Control::Cmod,
            2 => Control::Displacement,
            3 => Control::ArcLength,
            4 => Control::Dissipation,
            _ => return Err(self.bad("an unknown control code")),
        })
    }
    fn state(&mut self) -> Result<State> {
        let u = self.vec()?;
        let lambda = self.f64()?;
        let n = self.count(48)?;
        let mut history = Vec::with_capacity(n);
        for _ in 0..n {
            let mut pair = [History::default(); 2];
            for h in pair.iter_mut() {
                h.kappa = self.f64()?;
                h.slip = self.f64()?;
                h.friction_work = self.f64()?;
            }
            history.push(pair);
        }
        let (dissipated, stored_interface) = (self.f64()?, self.f64()?);
        let has_pending = self.flag()?;
        let g = self.vec()?;
        Ok(State {
            u,
            lambda,
            history,
            dissipated,
            stored_interface,
            pending: has_pending.then_some(g),
        })
    }
    fn rec(&mut self) -> Result<StepRecord> {
        Ok(StepRecord {
            step: self.usize()?,
            lambda: self.f64()?,
            cmod: self.opt_f64()?,
            deflection: self.opt_f64()?,
            external_work: self.f64()?,
            elastic_energy: self.f64()?,
            dissipated: self.f64()?,
            iterations: self.usize()?,
            control: self.control()?,
        })
    }
}

/// Decodes a checkpoint; every inconsistency is an input error naming the byte offset.
pub fn decode(bytes: &[u8]) -> Result<Checkpoint> {
    if bytes.get(..8) != Some(MAGIC.as_slice()) {
        return Err(Error::input(
            "checkpoint: not an fpz checkpoint (bad magic; expected FPZCKPT2)",
        ));
    }
    let mut r = Reader { b: bytes, at: 8 };
    let free_dofs = r.usize()?;
    let interface_cells = r.usize()?;
    let committed = r.state()?;
    let rec = r.rec()?;
    let control = r.control()?;
    let (step_size, min_step, max_step, peak) = (r.f64()?, r.f64()?, r.f64()?, r.f64()?);
    let previous = if r.flag()? { Some(r.state()?) } else { None };
    let (steps, newton_iterations, cutbacks) = (r.usize()?, r.usize()?, r.usize()?);
    let curve_csv = r.str()?;
    let crack_csv = r.str()?;
    let n = r.count(16)?;
    let mut pvd = Vec::with_capacity(n);
    for _ in 0..n {
        pvd.push((r.f64()?, r.str()?));
    }
    let peak_step = if r.flag()? {
        Some((r.rec()?, r.crack()?, r.state()?))
    } else {
        None
    };
    let last_crack = r.crack()?;
    if r.at != bytes.len() {
        return Err(r.bad("trailing bytes"));
    }
    if committed.u.len() != free_dofs || committed.history.len() != interface_cells {
        return Err(Error::input(format!(
            "checkpoint: the state has {} unknowns and {} interface cells, the header says {free_dofs} and {interface_cells}",
            committed.u.len(),
            committed.history.len()
        )));
    }
    Ok(Checkpoint {
        free_dofs,
        interface_cells,
        cursor: Cursor {
            committed,
            rec,
            control,
            step: StepSize {
                size: step_size,
                min: min_step,
                max: max_step,
            },
            peak,
            previous,
            steps,
            newton_iterations,
            cutbacks,
        },
        recorded: Recorded {
            curve_csv,
            crack_csv,
            pvd,
            peak: peak_step,
            last_crack,
        },
    })
}

/// Reads `OUT/checkpoint.bin` and checks it against the model's sizes.
pub fn read(out: &Path, free_dofs: usize, interface_cells: usize) -> Result<Checkpoint> {
    let p = path(out);
    let bytes = std::fs::read(&p).map_err(|e| {
        Error::input(format!(
            "--resume: cannot read {} ({e}); a run writes it after every converged step",
            p.display()
        ))
    })?;
    let ck = decode(&bytes).map_err(|e| Error::input(format!("{}: {e}", p.display())))?;
    if ck.free_dofs != free_dofs || ck.interface_cells != interface_cells {
        return Err(Error::input(format!(
            "{}: written for a model with {} free dofs and {} interface cells, the scene gives {free_dofs} and {interface_cells} — resume with the scene of the stopped run",
            p.display(),
            ck.free_dofs,
            ck.interface_cells
        )));
    }
    Ok(ck)
}
