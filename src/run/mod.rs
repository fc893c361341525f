//! A whole run: scene → model → solve → outputs in OUT/ (fields, curve, summary).
//!
//! Without an interface the scene is linear: one solve at λ = 1, written to `fields.vtu`.
//! With an interface it is path-following: every converged step goes to `curve.csv` and (per
//! `output.vtk_every`) to `steps/step_NNNN.vtu`, collected in `fields.pvd`. `summary.json` is
//! written last; a failed run still writes it, with `status` saying why, and exits non-zero.
//!
//! Files: `linear.rs` (the linear run), `path_following.rs` (the path-following run),
//! `recorder.rs` (what becomes of each converged state), `tables.rs` (the per-step CSV
//! tables), `summary.rs` (summary.json), `checkpoint.rs` (checkpoint.bin, for `resume`),
//! `progress.rs` (the terminal progress line). A particle scene runs through `particles/`
//! (genesis, the bending test, the same tables, summary keys and report); [`solve`] dispatches
//! on the scene's kind.

mod binary;
pub mod checkpoint;
pub mod curve;
mod linear;
pub mod particles;
mod path_following;
mod progress;
mod recorder;
mod summary;
mod tables;

use crate::error::{Error, Result};
use crate::model::Model;
use crate::scene::{Scene, SceneKind};
use serde_json::Value;
use std::path::Path;
use std::time::Instant;

/// What a run reports back.
pub struct RunOutcome {
    /// The summary (as written to `summary.json`).
    pub summary: Value,
    /// Why the run failed, if it did.
    pub failed: Option<String>,
    /// Warnings for the user (also in the summary's `warnings`); the caller shows them.
    pub warnings: Vec<String>,
}

/// Run (or, with `resume`, continue) a scene of either kind in `out`.
pub fn solve(scene: &SceneKind, out: &Path, threads: usize, resume: bool) -> Result<RunOutcome> {
    match (scene, resume) {
        (SceneKind::Continuum(s), false) => run(s, out, threads),
        (SceneKind::Continuum(s), true) => self::resume(s, out, threads),
        (SceneKind::Particles(s), false) => particles::run(s, out, threads),
        (SceneKind::Particles(s), true) => particles::resume(s, out, threads),
    }
}

/// Run a scene, writing into `out` (created if needed).
pub fn run(scene: &Scene, out: &Path, threads: usize) -> Result<RunOutcome> {
    let t0 = Instant::now();
    // Bad input fails here, before anything is written.
    let model = Model::build(scene, threads)?;
    let existed = out.exists();
    std::fs::create_dir_all(out).map_err(|e| Error::io(out, e))?;
    let t_build = t0.elapsed().as_secs_f64();
    let result = if model.law.is_none() {
        linear::run(scene, &model, out, threads, t0, t_build)
    } else {
        path_following::run(scene, &model, out, threads, t0, t_build, None)
    };
    if result.is_err() && !existed {
        // An error before anything was written (e.g. found by the solver's setup) leaves no
        // empty output directory; `remove_dir` refuses a directory that holds files.
        let _ = std::fs::remove_dir(out);
    }
    result
}

/// Continue a stopped path-following run in `out` from its last converged step
/// (`OUT/checkpoint.bin`, see [`checkpoint`]); the scene must be the stopped run's (its
/// analysis limits, e.g. `max_steps`, may be raised). Nothing is written when the checkpoint
/// is missing or does not fit the scene's model.
pub fn resume(scene: &Scene, out: &Path, threads: usize) -> Result<RunOutcome> {
    let t0 = Instant::now();
    let model = Model::build(scene, threads)?;
    if model.law.is_none() {
        return Err(Error::input(
            "--resume: the scene has no interface; a linear run has nothing to resume",
        ));
    }
    let ck = checkpoint::read(out, model.dofs.n_free, model.interfaces.len())?;
    let t_build = t0.elapsed().as_secs_f64();
    path_following::run(scene, &model, out, threads, t0, t_build, Some(ck))
}

/// |Σ q| over the loaded dofs: the magnitude of the reference load in N.
fn total_load(model: &Model) -> f64 {
    let (fx, fy) = (0..model.mesh.nodes.len()).fold((0.0, 0.0), |(x, y), k| {
        (x + model.q_full[2 * k], y + model.q_full[2 * k + 1])
    });
    (fx * fx + fy * fy).sqrt()
}
