//! The path-following run (a scene with an interface): the corrector, the condition estimate
//! of K₀ (beside the path following when a second thread is there), the path loop feeding the
//! recorder, and the summary.

use super::checkpoint::Checkpoint;
use super::recorder::{Recorder, Recording};
use super::summary::{
    self, EnergySummary, FinalSummary, LawSummary, MeshSummary, PathSolver, PathSummary,
    PeakSummary,
};
use super::{total_load, RunOutcome};
use crate::error::Result;
use crate::model::Model;
use crate::scene::Scene;
use crate::solver::condition::{estimate, estimate_factored, ConditionEstimate};
use crate::solver::corrector::{self, Corrector};
use crate::solver::linear::SparseSolver;
use crate::solver::path::{self, RunStats, Status};
use std::path::Path;
use std::sync::Arc;
use std::time::Instant;

/// Power / inverse-power iterations of the condition estimate (a lower bound of κ₂; its cost
/// is one extra factorization and 2 × this many products and solves).
const CONDITION_ITERATIONS: usize = 12;

/// Wall times of the run's phases (s), and its start.
struct Timings {
    t0: Instant,
    build_s: f64,
    setup_s: f64,
    path_s: f64,
}

pub(super) fn run(
    scene: &Scene,
    model: &Model,
    out: &Path,
    threads: usize,
    t0: Instant,
    t_build: f64,
    resume: Option<Checkpoint>,
) -> Result<RunOutcome> {
    let load_scale = total_load(model);
    let t_setup = Instant::now();
    let mut corrector = corrector::select(model, &scene.analysis, threads)?;
    let setup_s = t_setup.elapsed().as_secs_f64();
    let condition = Condition::start(corrector.as_mut(), model, threads);
    let (cursor, recorded) = match resume {
        Some(ck) => (Some(ck.cursor), Some(ck.recorded)),
        None => (None, None),
    };
    let resumed = recorded.zip(cursor.as_ref());
    let mut recorder = Recorder::new(model, out, load_scale, scene.output.vtk_every, resumed);
    let (stats, condition, path_s) = std::thread::scope(|scope| {
        let job = match condition {
            Condition::Beside(solver, k0) => {
                let pattern = &model.pattern;
                Ok(scope
                    .spawn(move || estimate_factored(pattern, &k0, &solver, CONDITION_ITERATIONS)))
            }
            Condition::Done(c) => Err(c),
        };
        let t_path = Instant::now();
        let stats = path::run_resumable(model, &scene.analysis, corrector.as_mut(), cursor, |s| {
            recorder.record(s)
        });
        let path_s = t_path.elapsed().as_secs_f64();
        let condition = match job {
            Ok(h) => h.join().ok().and_then(|r| r.ok()),
            Err(c) => c,
        };
        (stats, condition, path_s)
    });
    let stats = stats?;
    let recording = recorder.finish(&stats, corrector.as_ref())?;
    let timings = Timings {
        t0,
        build_s: t_build,
        setup_s,
        path_s,
    };
    let failed = match &stats.status {
        Status::Completed(_) => None,
        Status::Failed(why) => Some(why.clone()),
    };
    let summary = path_summary(
        scene, model, threads, &stats, &recording, condition, &timings,
    );
    let warnings = summary.warnings.clone();
    let summary = summary::write(out, &summary)?;
    crate::output::report::write_run_report(out, &scene.title, &scene.source, &summary)?;
    Ok(RunOutcome {
        summary,
        failed,
        warnings,
    })
}

/// The condition estimate of K₀ (src/solver/condition.rs): on the condensed corrector's
/// factorization of K₀ and, with more than one thread, beside the path following; otherwise
/// first, on its own.
enum Condition {
    Beside(Arc<SparseSolver>, Vec<f64>),
    Done(Option<ConditionEstimate>),
}

impl Condition {
    fn start(corrector: &mut dyn Corrector, model: &Model, threads: usize) -> Self {
        match corrector.take_factored_k0() {
            Some((solver, k0)) if threads > 1 => Condition::Beside(solver, k0),
            Some((solver, k0)) => Condition::Done(
                estimate_factored(&model.pattern, &k0, &solver, CONDITION_ITERATIONS).ok(),
            ),
            None => Condition::Done(estimate(model, threads, CONDITION_ITERATIONS).ok()),
        }
    }
}

fn path_summary(
    scene: &Scene,
    model: &Model,
    threads: usize,
    stats: &RunStats,
    recording: &Recording,
    condition: Option<ConditionEstimate>,
    timings: &Timings,
) -> PathSummary {
    let load_scale = total_load(model);
    // A half model carries half of every energy; reports are for the whole specimen.
    let kj = 1e-3 * if model.symmetry { 2.0 } else { 1.0 };
    let law = model.law.as_deref().expect("path runs have a law");
    let status = match &stats.status {
        Status::Completed(why) => format!("completed: {why}"),
        Status::Failed(why) => format!("failed: {why}"),
    };
    PathSummary {
        title: scene.title.clone(),
        analysis: "path_following",
        status,
        control: scene.analysis.control,
        mesh: MeshSummary::of(model),
        law: LawSummary::of(model, law),
        peak: (recording.peak.as_ref())
            .map(|(r, cs)| PeakSummary::of(r, cs, load_scale, recording.interpolated)),
        energy: (recording.last.as_ref()).map(|r| EnergySummary::of(r, kj, model, law)),
        symmetry_half_model: model.symmetry,
        warnings: summary::under_resolution_warning(model, recording.peak.as_ref().map(|p| &p.1)),
        last: (recording.last.as_ref()).map(|r| FinalSummary::of(r, load_scale)),
        solver: PathSolver {
            kind: stats.solver,
            condition_estimate: condition.map(|c| c.condition_estimate),
            condition,
            interface_unknowns: stats.interface_unknowns,
            steps: stats.steps,
            newton_iterations: stats.newton_iterations,
            cutbacks: stats.cutbacks,
            threads,
            build_s: timings.build_s,
            setup_s: timings.setup_s,
            path_s: timings.path_s,
            wall_s: timings.t0.elapsed().as_secs_f64(),
        },
    }
}
