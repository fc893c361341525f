//! A particle run: a particle scene (`scene::particles`) end to end — genesis (a packed cell,
//! the beam filled with its mirror copies, `bpm::genesis`, `bpm::specimen`), the three-point
//! bending test (`bpm::beam_test`) advanced in chunks of `output.record_every` integrator
//! steps, each chunk a recorded row, and the same outputs as an FE run: `curve.csv` and
//! `crack_state.csv` (the FE columns), `summary.json` (the FE `peak.*` and `final.*` keys,
//! `energy.*`), `fields.pvd` with the particle and bond `.vtu` of `steps/`, `report.html`;
//! and the particle run's own `quasi_static.csv` and `breakage.csv`.
//!
//! **Quasi-static or nothing.** Near the peak — once a bond has started to soften, every row
//! whose load is at least [`summary::NEAR_PEAK`] of the peak so far — a row is written only
//! when the test's check passes (`bpm::beam_test::check_quasi_static`: the pin force against
//! the sum of the support reactions within `analysis.max_force_imbalance`, the kinetic over
//! the stored energy within `analysis.max_kinetic_ratio`). A row that fails it, or an unstable
//! step, stops the run as a numerical failure (`status` "failed: …", exit code 1); the last
//! good row, its checkpoint and its tables are kept.
//!
//! **Stop rules** (checked after every row): the load below `stop_load_fraction` of the peak
//! after the peak (a row after the peak row, with bonds broken), `max_cmod`, `max_steps`
//! integrator steps. `resume` continues from `checkpoint.bin` with the scene's (possibly
//! raised) stop rules and gives the rows of the uninterrupted run.
//!
//! Files: `plan.rs` (scene → typed BPM inputs, predictions), `rows.rs` (a row and its table
//! rows), `recorder.rs`, `checkpoint.rs`, `summary.rs`.

mod plan;

pub use plan::{plan, Estimate, Plan};

use super::RunOutcome;
use crate::error::{Error, Result};
use crate::scene::particles::ParticleScene;
use std::path::Path;

/// Run a particle scene (the loading driver is not part of this revision).
pub fn run(scene: &ParticleScene, _out: &Path, _threads: usize) -> Result<RunOutcome> {
    plan(scene)?;
    Err(Error::input(format!(
        "{}: particle scenes are checked (`fpz check`) but not yet run",
        scene.origin
    )))
}

/// Resume a particle run (see [`run`]).
pub fn resume(scene: &ParticleScene, out: &Path, threads: usize) -> Result<RunOutcome> {
    run(scene, out, threads)
}
