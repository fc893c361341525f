//! TEST GOAL
//!   Nothing is lost, and a stopped run continues exactly:
//!   * a run stopped after N steps (`max_steps = N`) and resumed (`fpz::run::resume`, the CLI's
//!     `fpz solve SCENE -o OUT --resume`) reproduces the uninterrupted run: identical
//!     curve.csv and crack_state.csv bytes, identical summary numbers apart from timings;
//!   * a run stopped by non-convergence keeps every converged step (curve rows 0 … last),
//!     a readable fields.pvd whose every entry exists, a summary.json whose `status` says
//!     "failed: no convergence …", and exits with code 1;
//!   * a process killed mid-run (std::process::Child::kill) leaves consistent files: curve.csv
//!     parses with consecutive steps, every .vtu listed in fields.pvd exists, and the
//!     checkpoint it left resumes to the uninterrupted curve;
//!   * a missing, truncated or foreign checkpoint is a clean input error (exit 2, nothing
//!     written).
//!
//! SETUP
//!   CN5-1 from the generator, coarse (h_min = 2 mm, h_max = 8 mm, ≈ 2 k dofs), linear law
//!   f_t = 2 MPa, G_F = 52 N/m, CMOD control, stop at 50 % of the peak (≈ 23 steps, ~1 s).
//!
//! REFERENCES
//!   The uninterrupted run of the same scene is the reference: determinism of the stepping
//!   (same arithmetic in the same order from a bit-identical state, see src/run/checkpoint.rs)
//!   makes the resumed rows equal byte for byte.

use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::Command;

mod common;
use common::cn5_1::{cn5_1_scene, Cn5_1Scene};
use common::scratch::scratch_dir;

/// The coarse CN5-1 scene of SETUP, with a .vtu every `vtk_every` steps.
fn coarse_cn5_1(vtk_every: usize) -> Cn5_1Scene {
    cn5_1_scene()
        .title("coarse CN5-1")
        .h_min(2.0)
        .h_max(8.0)
        .linear_law("2.0 MPa", "52 N/m")
        .control("cmod")
        .step(0.001)
        .max_step(0.004)
        .stop_load_fraction(0.5)
        .vtk_every(vtk_every)
}

fn write_scene(dir: &Path, text: &str) -> PathBuf {
    std::fs::create_dir_all(dir).unwrap();
    let p = dir.join("scene.toml");
    std::fs::write(&p, text).unwrap();
    p
}

fn read(p: &Path) -> String {
    std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// The summary without wall-clock timings (`*_s` keys).
fn without_timings(v: &Value) -> Value {
    match v {
        Value::Object(m) => Value::Object(
            m.iter()
                .filter(|(k, _)| !k.ends_with("_s"))
                .map(|(k, v)| (k.clone(), without_timings(v)))
                .collect(),
        ),
        other => other.clone(),
    }
}

/// Every file a .pvd lists exists; returns the number of entries.
fn check_pvd(out: &Path) -> usize {
    let pvd = read(&out.join("fields.pvd"));
    let files: Vec<&str> = pvd
        .split("file=\"")
        .skip(1)
        .map(|s| &s[..s.find('"').unwrap()])
        .collect();
    for f in &files {
        assert!(
            out.join(f).is_file(),
            "fields.pvd lists {f}, which is missing"
        );
    }
    files.len()
}

/// curve.csv parses: a header, then rows with consecutive step numbers from 0 and finite numbers.
fn check_curve(out: &Path) -> usize {
    let text = read(&out.join("curve.csv"));
    let mut lines = text.lines();
    assert!(lines.next().unwrap().starts_with("step"));
    let mut n = 0;
    for (i, l) in lines.enumerate() {
        let cols: Vec<&str> = l.split(',').collect();
        assert_eq!(cols[0].parse::<usize>().unwrap(), i, "row {l}");
        for c in &cols[1..] {
            if !c.is_empty() {
                assert!(c.parse::<f64>().unwrap().is_finite(), "row {l}");
            }
        }
        n += 1;
    }
    n
}

#[test]
fn stopped_at_max_steps_then_resumed_equals_the_uninterrupted_run() {
    let full = coarse_cn5_1(4).scene();
    let a = scratch_dir("uninterrupted");
    let ra = fpz::run::run(&full, &a, 1).unwrap();
    assert!(ra.failed.is_none());
    let steps = ra.summary["solver"]["steps"].as_u64().unwrap();
    assert!(steps > 12, "reference run too short: {steps} steps");

    let b = scratch_dir("stopped");
    let rb = fpz::run::run(&coarse_cn5_1(4).max_steps(7).scene(), &b, 1).unwrap();
    assert!(
        rb.summary["status"]
            .as_str()
            .unwrap()
            .contains("max_steps = 7"),
        "{}",
        rb.summary["status"]
    );
    assert_eq!(check_curve(&b), 8);
    let rc = fpz::run::resume(&full, &b, 1).unwrap();
    assert!(rc.failed.is_none());
    assert_eq!(read(&a.join("curve.csv")), read(&b.join("curve.csv")));
    assert_eq!(
        read(&a.join("crack_state.csv")),
        read(&b.join("crack_state.csv"))
    );
    assert_eq!(without_timings(&ra.summary), without_timings(&rc.summary));
    assert_eq!(read(&a.join("fields.pvd")), read(&b.join("fields.pvd")));
    check_pvd(&b);

    // The CLI: stop at 5, resume to the end.
    let c = scratch_dir("cli");
    let scene5 = write_scene(&c.join("in"), &coarse_cn5_1(4).max_steps(5).toml());
    let scene_full = write_scene(&c.join("in_full"), &coarse_cn5_1(4).toml());
    let out = c.join("out");
    let exe = env!("CARGO_BIN_EXE_fpz");
    let st = Command::new(exe)
        .args([
            "solve",
            scene5.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
        ])
        .args(["--threads", "1"])
        .output()
        .unwrap();
    assert_eq!(st.status.code(), Some(0));
    let st = Command::new(exe)
        .args([
            "solve",
            scene_full.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
        ])
        .args(["--threads", "1", "--resume"])
        .output()
        .unwrap();
    assert_eq!(
        st.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&st.stderr)
    );
    assert_eq!(read(&a.join("curve.csv")), read(&out.join("curve.csv")));
}

#[test]
fn non_convergence_keeps_every_converged_step() {
    // One Newton iteration per step converges on the linear elastic branch only; with no room
    // to cut back (min_step) the run stops at the first softening step.
    let dir = scratch_dir("failed");
    let scene = write_scene(
        &dir.join("in"),
        &coarse_cn5_1(2).max_iterations(1).min_step(0.0005).toml(),
    );
    let out = dir.join("out");
    let st = Command::new(env!("CARGO_BIN_EXE_fpz"))
        .args([
            "solve",
            scene.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
        ])
        .args(["--threads", "1"])
        .output()
        .unwrap();
    assert_eq!(st.status.code(), Some(1), "a failed run exits with 1");
    let err = String::from_utf8_lossy(&st.stderr);
    assert!(err.contains("run failed: no convergence"), "{err}");
    let summary: Value = serde_json::from_str(&read(&out.join("summary.json"))).unwrap();
    let status = summary["status"].as_str().unwrap();
    assert!(
        status.starts_with("failed: no convergence at step"),
        "{status}"
    );
    let steps = summary["solver"]["steps"].as_u64().unwrap() as usize;
    assert!(steps >= 1, "the elastic steps converged");
    // every converged step is in curve.csv (step 0 … steps), its last state has fields
    assert_eq!(check_curve(&out), steps + 1);
    assert!(check_pvd(&out) >= 2);
    assert!(out.join(format!("steps/step_{steps:05}.vtu")).is_file());
    // the checkpoint is the last converged step
    let free = summary["mesh"]["free_dofs"].as_u64().unwrap() as usize;
    let cells = summary["mesh"]["interface_cells"].as_u64().unwrap() as usize;
    let ck = fpz::run::checkpoint::read(&out, free, cells).unwrap();
    assert_eq!(ck.cursor.steps, steps);
}

#[test]
fn killed_mid_run_leaves_consistent_files_that_resume() {
    let dir = scratch_dir("killed");
    // vtk every step: the most file traffic, the likeliest moment to be killed mid-write.
    let scene = write_scene(&dir.join("in"), &coarse_cn5_1(1).toml());
    let out = dir.join("out");
    let mut child = Command::new(env!("CARGO_BIN_EXE_fpz"))
        .args([
            "solve",
            scene.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
        ])
        .args(["--threads", "1"])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    // Wait until a few steps are on disk, then kill.
    let t0 = std::time::Instant::now();
    loop {
        let rows = std::fs::read_to_string(out.join("curve.csv")).map_or(0, |t| t.lines().count());
        if rows >= 6 || t0.elapsed().as_secs() > 15 {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    let rows = check_curve(&out);
    assert!(rows >= 1);
    check_pvd(&out);
    // Resume from what the killed run left and compare with an uninterrupted run.
    let full = coarse_cn5_1(1).scene();
    let r = fpz::run::resume(&full, &out, 1).unwrap();
    assert!(r.failed.is_none());
    let reference = scratch_dir("killed_reference");
    fpz::run::run(&full, &reference, 1).unwrap();
    assert_eq!(
        read(&reference.join("curve.csv")),
        read(&out.join("curve.csv"))
    );
    check_pvd(&out);
}

#[test]
fn bad_checkpoints_are_clean_input_errors() {
    let full = coarse_cn5_1(0).scene();
    // missing
    let none = scratch_dir("missing");
    std::fs::create_dir_all(&none).unwrap();
    let e = fpz::run::resume(&full, &none, 1)
        .err()
        .expect("no checkpoint");
    assert_eq!(e.exit_code(), 2);
    assert!(e.to_string().contains("checkpoint.bin"), "{e}");
    assert!(!none.join("summary.json").exists());

    // a real checkpoint, then truncated at every 97th byte and with its length fields garbled
    let dir = scratch_dir("corrupt");
    fpz::run::run(&coarse_cn5_1(0).max_steps(3).scene(), &dir, 1).unwrap();
    let bytes = std::fs::read(dir.join("checkpoint.bin")).unwrap();
    assert!(fpz::run::checkpoint::decode(&bytes).is_ok());
    for cut in (0..bytes.len()).step_by(97) {
        assert!(
            fpz::run::checkpoint::decode(&bytes[..cut]).is_err(),
            "cut at {cut}"
        );
    }
    // the first vector length (after magic and two sizes) set to u64::MAX: no allocation
    let mut huge = bytes.clone();
    huge[24..32].copy_from_slice(&u64::MAX.to_le_bytes());
    let e = fpz::run::checkpoint::decode(&huge).unwrap_err().to_string();
    assert!(e.contains("exceeds the file"), "{e}");

    // a checkpoint of another model (finer mesh) is refused with both sizes named
    let other = coarse_cn5_1(0).h_min(1.5).scene();
    let e = fpz::run::resume(&other, &dir, 1).err().unwrap().to_string();
    assert!(
        e.contains("resume with the scene of the stopped run"),
        "{e}"
    );
}
