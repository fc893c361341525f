//! Running the study's solves: each run is a child process of the fpz executable
//! (`fpz solve SCENE -o DIR --threads 1`), so wall time and peak memory belong to that run
//! alone. The child is reaped with `wait4(2)`, whose `rusage` gives the child's peak resident
//! set (`ru_maxrss`, KiB on Linux) and its CPU time — exact, no sampling. Runs go in parallel
//! over `jobs` worker threads pulling from one queue (one core per run).
//!
//! Each run leaves `DIR/measure.json` (`wall_s`, `cpu_s`, `peak_rss_kb`, `exit_code`) next to
//! the solve's own `summary.json` and `curve.csv`; `--merge` reads exactly these files, so a
//! study run here and one run through `--emit-jobs` build the same table.

use crate::atomic_file::write_atomic;
use crate::error::{Error, Result};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::Instant;

/// What the parent measured of one child solve.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct ChildCost {
    pub wall_s: f64,
    /// User + system CPU time of the child.
    pub cpu_s: f64,
    /// Peak resident set of the child (KiB), `None` where the OS does not report it.
    pub peak_rss_kb: Option<u64>,
    /// Exit code of the child (0 ok, 1 failed run, 2 bad input, −1 killed by a signal).
    pub exit_code: i32,
}

pub const COST_FILE: &str = "measure.json";

/// Run `exe solve scene -o out --threads 1`, measuring it; stderr goes to `out/solve.log`.
/// Writes `out/measure.json`.
pub fn solve_measured(exe: &Path, scene: &Path, out: &Path) -> Result<ChildCost> {
    std::fs::create_dir_all(out).map_err(|e| Error::io(out, e))?;
    // A stale result of an earlier attempt must not pass for this run's.
    for f in ["summary.json", "curve.csv", COST_FILE] {
        let p = out.join(f);
        if p.exists() {
            std::fs::remove_file(&p).map_err(|e| Error::io(&p, e))?;
        }
    }
    let log_path = out.join("solve.log");
    let log = std::fs::File::create(&log_path).map_err(|e| Error::io(&log_path, e))?;
    let t0 = Instant::now();
    let child = Command::new(exe)
        .arg("solve")
        .arg(scene)
        .arg("-o")
        .arg(out)
        .arg("--threads")
        .arg("1")
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(log)
        .spawn()
        .map_err(|e| Error::io(exe, e))?;
    let (exit_code, cpu_s, peak_rss_kb) = wait_with_rusage(child)?;
    let m = ChildCost {
        wall_s: t0.elapsed().as_secs_f64(),
        cpu_s,
        peak_rss_kb,
        exit_code,
    };
    let text = serde_json::to_string_pretty(&m).expect("measure serializes");
    write_atomic(&out.join(COST_FILE), text.as_bytes())?;
    Ok(m)
}

/// Reap the child with `wait4`: (exit code, CPU seconds, peak RSS in KiB).
#[cfg(target_os = "linux")]
fn wait_with_rusage(child: std::process::Child) -> Result<(i32, f64, Option<u64>)> {
    let pid = child.id() as libc::pid_t;
    // The Child is not waited on through std: wait4 reaps it here (dropping a Child neither
    // kills nor waits).
    std::mem::forget(child);
    let mut status: libc::c_int = 0;
    // SAFETY: rusage is plain data, zero is a valid bit pattern; wait4 writes both outputs.
    let mut ru: libc::rusage = unsafe { std::mem::zeroed() };
    loop {
        // SAFETY: pid is our own child; the pointers are valid for the call.
        let r = unsafe { libc::wait4(pid, &mut status, 0, &mut ru) };
        if r == pid {
            break;
        }
        let err = std::io::Error::last_os_error();
        if err.kind() != std::io::ErrorKind::Interrupted {
            return Err(Error::Numerical(format!("wait4 on child {pid}: {err}")));
        }
    }
    let code = if libc::WIFEXITED(status) {
        libc::WEXITSTATUS(status)
    } else {
        -1
    };
    let t = |tv: libc::timeval| tv.tv_sec as f64 + 1e-6 * tv.tv_usec as f64;
    let cpu = t(ru.ru_utime) + t(ru.ru_stime);
    Ok((code, cpu, Some(ru.ru_maxrss as u64)))
}

#[cfg(not(target_os = "linux"))]
fn wait_with_rusage(mut child: std::process::Child) -> Result<(i32, f64, Option<u64>)> {
    let st = child
        .wait()
        .map_err(|e| Error::Numerical(format!("waiting for a child solve: {e}")))?;
    Ok((st.code().unwrap_or(-1), f64::NAN, None))
}

/// One queued solve: its scene and output directory.
pub struct Job {
    pub scene: PathBuf,
    pub out: PathBuf,
}

/// Run every job on `jobs` worker threads; `report(i, &result)` is called as each finishes.
/// Returns the measures in job order.
pub fn run_parallel(
    exe: &Path,
    list: &[Job],
    jobs: usize,
    report: impl Fn(usize, &Result<ChildCost>) + Sync,
) -> Vec<Result<ChildCost>> {
    let next = AtomicUsize::new(0);
    let results: Mutex<Vec<Option<Result<ChildCost>>>> =
        Mutex::new((0..list.len()).map(|_| None).collect());
    std::thread::scope(|s| {
        for _ in 0..jobs.clamp(1, list.len().max(1)) {
            s.spawn(|| loop {
                let i = next.fetch_add(1, Ordering::SeqCst);
                let Some(job) = list.get(i) else { break };
                let r = solve_measured(exe, &job.scene, &job.out);
                report(i, &r);
                results.lock().expect("no worker panics")[i] = Some(r);
            });
        }
    });
    results
        .into_inner()
        .expect("no worker panics")
        .into_iter()
        .map(|r| r.expect("every job ran"))
        .collect()
}
