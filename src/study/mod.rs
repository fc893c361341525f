//! `fpz study`: the speed–accuracy trade of a fracture scene, measured.
//!
//! The scene (default: built-in CN5-1) is run over a ladder of settings ([`ladder`]), each run
//! a child `fpz solve` measured for wall time and peak memory ([`execute`]), in parallel over
//! `--jobs` cores. The converged peak load, CMOD at peak and traction-free length are
//! estimated by Richardson extrapolation over the h ladder of the reference series
//! ([`richardson`]); every run gets its errors ([`metrics`]), the Pareto front of error
//! against time is marked ([`pareto`]) and plotted ([`plot`]), and the cheapest run within
//! `--target` is recommended ([`recommend`]). Output: OUT/study.csv, study.json, study.svg,
//! OUT/scenes/ID.toml, OUT/runs/ID/. `--emit-jobs` / `--merge` split the same work over
//! machines ([`jobs`]).
//!
//! Entry points: [`plan`] makes every run's scene, [`run`] runs them as child solves of a given
//! fpz executable ([`execute::solve_measured`], the same measured solve an emitted
//! `fpz study --exec` job makes) and writes the table, [`merge`] builds it from finished runs.
//! The command line (`src/cli/study.rs`) parses the options and prints the table.

pub mod execute;
pub mod jobs;
pub mod ladder;
pub mod metrics;
pub mod pareto;
pub mod plot;
pub mod recommend;
pub mod richardson;
pub mod scene_edit;
pub mod table;

use crate::error::Result;
use execute::{ChildCost, Job};
use ladder::{RunSpec, Series};
use std::path::{Path, PathBuf};

/// The scene a study varies: its TOML text, a name for errors and its directory (relative
/// paths in the text are resolved against it).
#[derive(Clone, Debug)]
pub struct BaseScene {
    pub text: String,
    pub origin: String,
    pub dir: PathBuf,
}

/// One run of the ladder: its settings and the TOML text of its scene.
pub type PlannedRun = (RunSpec, String);

/// Every run's scene of the ladder `series` × `h_min_mm` on `base`, each made and checked
/// before anything runs or is written.
pub fn plan(base: &BaseScene, series: &[Series], h_min_mm: &[f64]) -> Result<Vec<PlannedRun>> {
    ladder::runs(series, h_min_mm)
        .into_iter()
        .map(|spec| {
            let text = scene_edit::run_scene_text(&base.text, &base.origin, &base.dir, &spec)?;
            Ok((spec, text))
        })
        .collect()
}

/// Run the planned ladder under `out` (scenes in `out/scenes`, runs in `out/runs`), `jobs`
/// child solves of `exe` at a time; `report(i, &result)` as run `i` finishes. Builds the
/// table against `target` from exactly these runs and writes it into `out`.
pub fn run(
    exe: &Path,
    runs: &[PlannedRun],
    out: &Path,
    jobs: usize,
    target: f64,
    report: impl Fn(usize, &Result<ChildCost>) + Sync,
) -> Result<table::Table> {
    let runs_dir = out.join("runs");
    let list: Vec<Job> = jobs::write_scenes(runs, &out.join("scenes"), &runs_dir)?;
    let results = execute::run_parallel(exe, &list, jobs, report);
    if let Some(e) = results.into_iter().find_map(|r| r.err()) {
        return Err(e);
    }
    // Exactly this ladder's runs (an OUT reused from an earlier study may hold others).
    let mut done_runs = Vec::new();
    for j in &list {
        done_runs.extend(metrics::read_run(&j.out)?);
    }
    write_table(done_runs, target, out)
}

/// `--merge`: build the table against `target` from the runs found under `dirs` and write it
/// into `out`.
pub fn merge(dirs: &[PathBuf], target: f64, out: &Path) -> Result<table::Table> {
    write_table(jobs::collect(dirs)?, target, out)
}

fn write_table(runs: Vec<metrics::RunData>, target: f64, out: &Path) -> Result<table::Table> {
    let t = table::build(runs, target)?;
    table::write(out, &t)?;
    Ok(t)
}
