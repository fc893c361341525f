//! Sweeps larger than one machine: `--emit-jobs FILE` writes the run scenes into
//! `scenes/` next to FILE and one self-contained shell command per line into FILE,
//!   'fpz' study --exec 'DIR/scenes/ID.toml' -o 'DIR/runs/ID'
//! (absolute paths; `--exec` is the same measured child solve a direct study makes), for
//! `parallel < FILE` or a Slurm array (`sed -n "${SLURM_ARRAY_TASK_ID}p" FILE | sh`).
//! `--merge DIR...` finds the run directories (DIR itself, its children, or its
//! grandchildren holding a study run's `summary.json`) and builds the table.

use super::execute::Job;
use super::ladder::RunSpec;
use super::metrics::{read_run, RunData};
use crate::atomic_file::write_atomic;
use crate::error::{Error, Result};
use std::path::{Path, PathBuf};

/// Quote for POSIX sh: '…' with every ' written as '\''.
pub fn sh_quote(s: &str) -> String {
    format!("'{}'", s.replace('\'', r"'\''"))
}

/// Write each run's scene to `scenes_dir/ID.toml`; the job's output is `runs_dir/ID`.
pub fn write_scenes(
    runs: &[(RunSpec, String)],
    scenes_dir: &Path,
    runs_dir: &Path,
) -> Result<Vec<Job>> {
    std::fs::create_dir_all(scenes_dir).map_err(|e| Error::io(scenes_dir, e))?;
    runs.iter()
        .map(|(spec, text)| {
            let scene = scenes_dir.join(format!("{}.toml", spec.id()));
            write_atomic(&scene, text.as_bytes())?;
            Ok(Job {
                scene,
                out: runs_dir.join(spec.id()),
            })
        })
        .collect()
}

fn absolute(p: &Path) -> Result<PathBuf> {
    std::path::absolute(p).map_err(|e| Error::io(p, e))
}

/// `--emit-jobs FILE`: scenes into FILE's directory `scenes/`, outputs to be in `runs/`.
pub fn emit(exe: &Path, file: &Path, runs: &[(RunSpec, String)]) -> Result<usize> {
    let file = absolute(file)?;
    let dir = file.parent().unwrap_or(Path::new("/")).to_path_buf();
    let jobs = write_scenes(runs, &dir.join("scenes"), &dir.join("runs"))?;
    let exe = exe.display().to_string();
    let mut text = String::new();
    for j in &jobs {
        text.push_str(&format!(
            "{} study --exec {} -o {}\n",
            sh_quote(&exe),
            sh_quote(&j.scene.display().to_string()),
            sh_quote(&j.out.display().to_string())
        ));
    }
    write_atomic(&file, text.as_bytes())?;
    Ok(jobs.len())
}

/// Directories under `dir` (itself, children, grandchildren) that hold a `summary.json`.
fn candidates(dir: &Path, depth: usize, out: &mut Vec<PathBuf>) -> Result<()> {
    if dir.join("summary.json").is_file() {
        out.push(dir.to_path_buf());
        return Ok(());
    }
    if depth == 0 {
        return Ok(());
    }
    let rd = std::fs::read_dir(dir).map_err(|e| Error::io(dir, e))?;
    let mut subs: Vec<PathBuf> = rd
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.is_dir())
        .collect();
    subs.sort();
    for s in subs {
        candidates(&s, depth - 1, out)?;
    }
    Ok(())
}

/// Read every study run found under `dirs`; a run id found twice is an error.
pub fn collect(dirs: &[PathBuf]) -> Result<Vec<RunData>> {
    let mut found = Vec::new();
    for d in dirs {
        if !d.is_dir() {
            return Err(Error::input(format!(
                "--merge: {} is not a directory",
                d.display()
            )));
        }
        candidates(d, 2, &mut found)?;
    }
    let mut runs: Vec<RunData> = Vec::new();
    for d in found {
        if let Some(r) = read_run(&d)? {
            if let Some(o) = runs.iter().find(|o| o.spec.id() == r.spec.id()) {
                return Err(Error::input(format!(
                    "--merge: run {} appears twice ({} and {})",
                    r.spec.id(),
                    o.dir.display(),
                    d.display()
                )));
            }
            runs.push(r);
        }
    }
    if runs.is_empty() {
        return Err(Error::input(format!(
            "--merge: no study run (a summary.json titled by fpz study) under {}",
            dirs.iter()
                .map(|d| d.display().to_string())
                .collect::<Vec<_>>()
                .join(", ")
        )));
    }
    Ok(runs)
}
