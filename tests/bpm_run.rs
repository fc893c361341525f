//! TEST GOAL
//!   `fpz solve` on a particle scene runs genesis and the three-point bending test through
//!   fpz's run machinery (src/run/particles/) and writes what an FE run writes, with the FE
//!   layout: `curve.csv` and `crack_state.csv` with the FE headers, `summary.json` with the FE
//!   `peak.*` and `final.*` keys and `energy.*`, `fields.pvd` (and `bonds.pvd`) listing
//!   particle and bond `.vtu` files that exist, `report.html`; and the particle run's own
//!   `quasi_static.csv` and `breakage.csv`. A run stopped at `max_steps` and resumed
//!   (`--resume`, the scene's `max_steps` raised) gives the uninterrupted run's tables byte for
//!   byte. A run loaded absurdly fast is refused as not quasi-static (exit 1, `status`
//!   "failed: … not quasi-static …", the good rows and the checkpoint kept). A missing or
//!   foreign checkpoint is an input error (exit 2). The schedule keys of `[analysis]` are
//!   printed by `fpz check` and refused when bad (exit 2, naming the key); a run with a fast
//!   stage interrupted before its switch and resumed gives the uninterrupted rows and
//!   `schedule.csv`.
//!
//! SETUP
//!   A 24 × 12 mm beam (span 20 mm, notch 2 × 3.44 mm), radii 0.3–0.4 mm from a 150-disk cell
//!   packed to 10 MPa (about 470 disks; floaters are disks with fewer than 2 contacts), the shipped law (K_n = 10 GPa, K_s = 2.5 GPa,
//!   n_b = 0.5 N/mm, s_b = 5 N/mm, K_np = 50 MPa, μ = 0.5), CMOD control, rows every 100
//!   integrator steps.
//!
//! REFERENCES
//!   Stereology for the bonds across the ligament (a line crosses (bonds per area) × 2 d̄/π
//!   bonds per unit length in an isotropic packing); the FE run's headers (`fpz::run::curve::HEADER`, README "Outputs"); the energy balance of
//!   the leapfrog scheme, W_ext = W_e + K + D_softening + D_friction + W_damping up to its
//!   O(Δt) error (src/bpm/beam_test.rs); the uninterrupted run as the reference of the resumed
//!   one (bit-exact checkpoints, src/run/particles/checkpoint.rs).

use serde_json::Value;
use std::path::Path;
use std::process::{Command, Output};

mod common;
use common::particle_scene::small_particle_beam;
use common::scratch::scratch_dir;

const FPZ: &str = env!("CARGO_BIN_EXE_fpz");

fn fpz(cwd: &Path, args: &[&str]) -> Output {
    Command::new(FPZ)
        .args(args)
        .current_dir(cwd)
        .output()
        .expect("fpz runs")
}

/// The small scene of SETUP with the given rate, integrator-step limit and .vtu cadence.
fn scene(rate: &str, max_steps: usize, vtk_every: usize) -> String {
    small_particle_beam(rate, Some(max_steps), vtk_every)
}

fn read(p: &Path) -> String {
    std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// The files `names` of two run directories are byte for byte the same.
fn assert_same_files(a: &Path, b: &Path, names: &[&str]) {
    for name in names {
        assert_eq!(read(&a.join(name)), read(&b.join(name)), "{name}");
    }
}

fn summary(out: &Path) -> Value {
    serde_json::from_str(&read(&out.join("summary.json"))).expect("summary.json parses")
}

/// The summary without wall-clock figures (`*_s` keys and the throughput).
fn without_timings(v: &Value) -> Value {
    match v {
        Value::Object(m) => Value::Object(
            m.iter()
                .filter(|(k, _)| !k.ends_with("_s") && *k != "particle_steps_per_s")
                .map(|(k, v)| (k.clone(), without_timings(v)))
                .collect(),
        ),
        other => other.clone(),
    }
}

/// Rows of a CSV text (without the header) as numbers (blank cells NaN).
fn rows(text: &str) -> Vec<Vec<f64>> {
    text.lines()
        .skip(1)
        .map(|l| {
            l.split(',')
                .map(|c| c.parse().unwrap_or(f64::NAN))
                .collect()
        })
        .collect()
}

/// The files a .pvd lists; each must exist.
fn pvd_files(out: &Path, name: &str) -> Vec<String> {
    let pvd = read(&out.join(name));
    let files: Vec<String> = pvd
        .split("file=\"")
        .skip(1)
        .map(|s| s[..s.find('"').unwrap()].to_string())
        .collect();
    for f in &files {
        assert!(out.join(f).is_file(), "{name} lists a missing {f}");
    }
    files
}

fn solve(dir: &Path, text: &str, out: &str, resume: bool) -> Output {
    std::fs::write(dir.join("scene.toml"), text).unwrap();
    let mut args = vec!["solve", "scene.toml", "-o", out, "--threads", "2"];
    if resume {
        args.push("--resume");
    }
    fpz(dir, &args)
}

/// `solve`, asserting that the run succeeded.
fn solve_ok(dir: &Path, text: &str, out: &str, resume: bool) {
    let o = solve(dir, text, out, resume);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

#[test]
fn a_solve_writes_every_output_with_the_fe_layout() {
    let dir = scratch_dir("outputs");
    let o = solve(&dir, &scene("50 mm/s", 600, 2), "out", false);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    let out = dir.join("out");
    let curve = read(&out.join("curve.csv"));
    assert!(curve.starts_with(fpz::run::curve::HEADER), "{curve}");
    let crack = read(&out.join("crack_state.csv"));
    assert!(
        crack.starts_with("step,load_N,cmod_mm,traction_free_length_mm,process_zone_length_mm,crack_tip_mm,real_crack_tip_mm,crack_tip_y_mm,ctod_mm\n"),
        "{crack}"
    );
    assert!(read(&out.join("quasi_static.csv"))
        .starts_with("step,integrator_step,time_s,load_N,reaction_sum_N,reaction_ratio,"));
    assert!(read(&out.join("breakage.csv")).starts_with("step,particle_i,particle_j,"));
    // Rows 0, 100, …, 600 integrator steps: 7 rows, 100 steps each after row 0.
    let c = rows(&curve);
    assert_eq!(c.len(), 7, "{curve}");
    for (k, r) in c.iter().enumerate() {
        assert_eq!(r[0], k as f64);
        assert_eq!(r[6], if k == 0 { 0.0 } else { 100.0 }, "{curve}");
    }
    // Energy balance at the last row (J): W_ext = W_e + K + D + W_damping, within the
    // leapfrog's bookkeeping error (0.06 % measured here; bpm::beam_test states it).
    let s = summary(&out);
    let e = &s["energy"];
    let f = |k: &str| e[k].as_f64().unwrap_or_else(|| panic!("energy.{k}: {s}"));
    let ledger = f("elastic_J") + f("kinetic_J") + f("dissipated_J") + f("damping_J");
    assert!(f("external_work_J") > 0.0, "{s}");
    assert!(
        (f("external_work_J") - ledger).abs() <= 5e-3 * f("external_work_J"),
        "{s}"
    );
    assert!((f("dissipated_J") - f("softening_J") - f("friction_J")).abs() < 1e-12);
    // The FE summary's peak keys; the peak load is the curve's largest load.
    let peak = &s["peak"];
    for key in [
        "load_N",
        "cmod_mm",
        "deflection_mm",
        "step",
        "traction_free_length_mm",
        "process_zone_length_mm",
        "crack_tip_mm",
        "real_crack_tip_mm",
        "ctod_mm",
        "cohesionless_crack",
    ] {
        assert!(!peak[key].is_null(), "peak.{key}: {s}");
    }
    let max_load = c.iter().map(|r| r[1].abs()).fold(0.0, f64::max);
    // (curve.csv holds 10 significant digits)
    assert!(
        (peak["load_N"].as_f64().unwrap() / max_load - 1.0).abs() < 1e-9,
        "{s}"
    );
    // The peak between steps (src/post/peak_between_steps.rs): the parabola's vertex lies
    // between the neighbours' CMODs, at least as high as the peak row; the fall-back is the
    // peak row itself.
    let i = &peak["interpolated"];
    let method = i["method"].as_str().unwrap_or_else(|| panic!("{s}"));
    let (pk, xk) = (
        peak["load_N"].as_f64().unwrap(),
        peak["cmod_mm"].as_f64().unwrap(),
    );
    let (pi, xi) = (
        i["load_N"].as_f64().unwrap(),
        i["cmod_mm"].as_f64().unwrap(),
    );
    let k = peak["step"].as_u64().unwrap() as usize;
    if method == "parabola" {
        assert!(pi >= pk && c[k - 1][2] < xi && xi < c[k + 1][2], "{s}");
    } else {
        assert!(method.starts_with("step: "), "{s}");
        assert_eq!((pi, xi), (pk, xk), "{s}");
    }
    assert_eq!(s["final"]["step"], 6);
    assert!(s["failed_at"].is_null(), "{s}");
    assert_eq!(s["analysis"], "particles");
    assert!(s["status"]
        .as_str()
        .unwrap()
        .starts_with("completed: reached max_steps = 600"));
    let g = &s["genesis"];
    let n = g["particles"].as_u64().unwrap();
    assert!((200..2000).contains(&n), "{s}");
    // The bonds across the ligament (x = 0, a < y < H) against stereology: a line crosses
    // (bonds per area) × (mean |projection| of a bond on the line's normal, 2 d̄/π) bonds per
    // unit length, bonds per area = (Z/2)(1 − φ)/(π ⟨r²⟩), d̄ = 0.7 mm, ⟨r²⟩ = 0.37/3 mm².
    let (z, phi) = (
        g["coordination"].as_f64().unwrap(),
        g["porosity"].as_f64().unwrap(),
    );
    let per_area = 0.5 * z * (1.0 - phi) / (std::f64::consts::PI * 0.37 / 3.0);
    let expected = per_area * 2.0 * 0.7 / std::f64::consts::PI * (12.0 - 3.44);
    let across = g["ligament_bonds"].as_f64().unwrap();
    assert!(
        (across / expected - 1.0).abs() < 0.5,
        "{across} vs {expected}"
    );
    // … each with ½ n_b δ_c (δ_c = 0.5/1e4 + 0.5/50 mm) per mm of the 10 mm thickness, in J.
    let per_bond = 1e-3 * 10.0 * 0.5 * 0.5 * (0.5 / 1e4 + 0.5 / 50.0);
    let ligament = f("fracture_energy_of_ligament_J");
    assert!((ligament / (across * per_bond) - 1.0).abs() < 1e-12, "{s}");
    // Fields every 2nd row (2, 4, 6; row 0 has none) plus the peak's, each a particle and a
    // bond file, listed in fields.pvd and bonds.pvd.
    let particles = pvd_files(&out, "fields.pvd");
    let bonds = pvd_files(&out, "bonds.pvd");
    assert_eq!(particles.len(), bonds.len());
    for step in [2, 4, 6] {
        assert!(particles.contains(&format!("steps/particles_{step:05}.vtu")));
        assert!(bonds.contains(&format!("steps/bonds_{step:05}.vtu")));
    }
    let peak_step = peak["step"].as_u64().unwrap() as usize;
    if peak_step > 0 {
        assert!(particles.contains(&format!("steps/particles_{peak_step:05}.vtu")));
    }
    let report = read(&out.join("report.html"));
    assert!(report.contains("Peak load") && report.contains("small particle beam"));
    assert!(out.join("checkpoint.bin").is_file());
}

#[test]
fn a_resumed_run_gives_the_uninterrupted_rows() {
    let dir = scratch_dir("resume");
    solve_ok(&dir, &scene("50 mm/s", 800, 3), "whole", false);
    solve_ok(&dir, &scene("50 mm/s", 300, 3), "parts", false);
    assert_eq!(rows(&read(&dir.join("parts/curve.csv"))).len(), 4);
    solve_ok(&dir, &scene("50 mm/s", 800, 3), "parts", true);
    assert_same_files(
        &dir.join("whole"),
        &dir.join("parts"),
        &[
            "curve.csv",
            "crack_state.csv",
            "quasi_static.csv",
            "breakage.csv",
            "fields.pvd",
            "bonds.pvd",
        ],
    );
    assert_eq!(
        without_timings(&summary(&dir.join("whole"))),
        without_timings(&summary(&dir.join("parts")))
    );
}

#[test]
fn an_absurd_rate_is_refused_as_not_quasi_static() {
    let dir = scratch_dir("absurd");
    let o = solve(&dir, &scene("2e4 mm/s", 4000, 0), "out", false);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("not quasi-static"), "{err}");
    let out = dir.join("out");
    let s = summary(&out);
    let status = s["status"].as_str().unwrap();
    assert!(
        status.starts_with("failed: ") && status.contains("not quasi-static"),
        "{status}"
    );
    // The rows written are the good ones, the checkpoint holds the last of them.
    let c = rows(&read(&out.join("curve.csv")));
    assert!(!c.is_empty());
    assert_eq!(s["final"]["step"].as_u64().unwrap() as usize, c.len() - 1);
    assert!(out.join("checkpoint.bin").is_file());
    // The state it stopped in, past the last row, is the one refused: loaded and far from
    // rest (measured 2 125 N at an unbalanced-force ratio of 0.42, against the last row's 0 N).
    let (at, last) = (&s["failed_at"], &s["final"]);
    assert!(
        at["load_N"].as_f64().unwrap() > last["load_N"].as_f64().unwrap() + 1.0,
        "{at}"
    );
    assert!(
        at["unbalanced_force_ratio"].as_f64().unwrap() > 0.01,
        "{at}"
    );
}

#[test]
fn a_peak_reached_in_the_fast_stage_is_refused() {
    // A fast stage whose switch never fires: the load rises, peaks and falls at 1 m/s of CMOD.
    // That peak is not quasi-static (the check skips the fast stage), so the run may not end
    // as completed with it.
    let dir = scratch_dir("fast-peak");
    let text = scene("50 mm/s", 30_000, 0).replace(
        "max_steps",
        "fast_rate = \"1 m/s\"\nswitch_load = \"1000 kN\"\nmax_steps",
    );
    let o = solve(&dir, &text, "out", false);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    let s = summary(&dir.join("out"));
    let status = s["status"].as_str().unwrap();
    assert!(
        status.starts_with("failed: the load peaked at") && status.contains("fast stage"),
        "{status}"
    );
    // The rows show why: the load fell below stop_load_fraction (0.2) of the peak.
    let c = rows(&read(&dir.join("out/curve.csv")));
    let peak = c.iter().map(|r| r[1]).fold(0.0, f64::max);
    assert!(c.last().unwrap()[1] < 0.2 * peak, "{peak} {:?}", c.last());
}

#[test]
fn a_missing_or_foreign_checkpoint_is_an_input_error() {
    let dir = scratch_dir("foreign");
    let o = solve(&dir, &scene("50 mm/s", 200, 0), "none", true);
    assert_eq!(
        o.status.code(),
        Some(2),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(!dir.join("none").exists());
    let o = solve(&dir, &scene("50 mm/s", 200, 0), "run", false);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let before = read(&dir.join("run/curve.csv"));
    let other = scene("50 mm/s", 400, 0).replace("seed = 7", "seed = 8");
    let o = solve(&dir, &other, "run", true);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("another particle model"), "{err}");
    assert_eq!(read(&dir.join("run/curve.csv")), before);
}

#[test]
fn the_schedule_keys_are_checked_and_printed() {
    let dir = scratch_dir("schedule-keys");
    let with = |keys: &str| {
        scene("5 mm/s", 800, 0).replace("max_steps = 800", &format!("max_steps = 800\n{keys}"))
    };
    let check = |text: &str| {
        std::fs::write(dir.join("scene.toml"), text).unwrap();
        fpz(&dir, &["check", "scene.toml"])
    };
    // Printed: the default trigger with a fast rate alone, and each key as given.
    for (keys, printed) in [
        (
            "fast_rate = \"40 mm/s\"",
            "rate: 40 mm/s until the bonds' dissipation > 0.06 of the external work, then 5 mm/s",
        ),
        (
            "fast_rate = \"2.4 m/s\"\nswitch_load = \"0.3 kN\"\npost_peak_rate = \"20 mm/s\"\npost_peak_fraction = 0.8",
            "rate: 2400 mm/s until the load > 300 N, then 5 mm/s; 20 mm/s below 0.8 of the peak",
        ),
        (
            "fast_rate = \"40 mm/s\"\nswitch_tangent = 0.5",
            "until the load–CMOD tangent over τ < 0.5 of the elastic one",
        ),
        ("", "rate: 5 mm/s"),
    ] {
        let o = check(&with(keys));
        let out = String::from_utf8_lossy(&o.stdout);
        assert!(o.status.success(), "{keys}: {}", String::from_utf8_lossy(&o.stderr));
        assert!(out.contains(printed), "{keys}: {out}");
    }
    // Refused, naming the key, exit code 2.
    for (keys, named) in [
        (
            "switch_tangent = 0.5",
            "analysis.switch_tangent needs analysis.fast_rate",
        ),
        (
            "fast_rate = \"1 mm/s\"",
            "analysis.fast_rate must be ≥ analysis.rate",
        ),
        (
            "fast_rate = \"40 mm/s\"\nswitch_tangent = 0.5\nswitch_load = \"3 N\"",
            "analysis.switch_tangent and analysis.switch_load are exclusive",
        ),
        (
            "fast_rate = \"40 mm/s\"\nswitch_dissipation = 1.2",
            "analysis.switch_dissipation must be in (0, 1)",
        ),
        (
            "fast_rate = \"40 mm/s\"\nswitch_load = \"-3 N\"",
            "analysis.switch_load must be > 0",
        ),
        (
            "post_peak_rate = \"0 mm/s\"",
            "analysis.post_peak_rate must be > 0",
        ),
        (
            "post_peak_fraction = 1.5",
            "analysis.post_peak_fraction must be in (0, 1)",
        ),
        // A unit error names the file and the key's line.
        (
            "fast_rate = \"40 furlongs\"",
            "scene.toml:35: \"40 furlongs\": unknown unit",
        ),
        ("elastic_rate_factor = 10", "elastic_rate_factor"),
    ] {
        let o = check(&with(keys));
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{keys}: {err}");
        assert!(err.contains(named), "{keys}: {err}");
    }
}

#[test]
fn a_run_resumed_before_the_switch_gives_the_uninterrupted_rows() {
    let dir = scratch_dir("resume-switch");
    // The switch load: the load the fast rate alone reaches at step 500 (row 5), so that the
    // switch comes between the interruption at step 300 and the end at step 800. Less 1e-6 of
    // it: curve.csv rounds to 10 digits (5e-10 relative, either way), and the load grows by
    // far more than 1e-6 of it per row.
    solve_ok(&dir, &scene("200 mm/s", 800, 0), "probe", false);
    let loads = rows(&read(&dir.join("probe/curve.csv")));
    let target = loads[5][1] * (1.0 - 1e-6);
    let at_most = |steps: usize| {
        scene("50 mm/s", steps, 3).replace(
            "max_steps",
            &format!("fast_rate = \"200 mm/s\"\nswitch_load = \"{target} N\"\nmax_steps"),
        )
    };
    solve_ok(&dir, &at_most(800), "whole", false);
    let schedule = read(&dir.join("whole/schedule.csv"));
    let switched: usize = schedule
        .lines()
        .find_map(|l| l.strip_prefix("nominal,"))
        .and_then(|l| l.split(',').next())
        .and_then(|s| s.parse().ok())
        .unwrap_or_else(|| panic!("no switch: {schedule}"));
    assert!((301..=500).contains(&switched), "switch at step {switched}");
    solve_ok(&dir, &at_most(300), "parts", false);
    assert!(
        !dir.join("parts/schedule.csv").exists(),
        "no switch before step 300"
    );
    solve_ok(&dir, &at_most(800), "parts", true);
    assert_same_files(
        &dir.join("whole"),
        &dir.join("parts"),
        &[
            "curve.csv",
            "quasi_static.csv",
            "breakage.csv",
            "schedule.csv",
        ],
    );
}

/// The small scene with solver = "static": CMOD increments of 0.2 µm, `max_steps` of them,
/// on the packing of seed 1, whose first increment converges at the full step in at most 3
/// iterations (the settling scene below cuts Newton to 3). The small beam's own packing,
/// seed 7, is run statically by
/// `the_seed_7_beam_whose_pin_starts_on_a_single_disk_runs_statically`.
fn static_scene(max_steps: usize) -> String {
    seed_7_static_scene(max_steps).replace("seed = 7\n", "seed = 1\n")
}

/// The small scene with solver = "static", CMOD increments of 0.2 µm, `max_steps` of them.
fn seed_7_static_scene(max_steps: usize) -> String {
    let text = scene("1 mm/s", max_steps, 5);
    assert_eq!(text.matches("[analysis]\n").count(), 1);
    assert_eq!(text.matches("seed = 7\n").count(), 1);
    text.replace(
        "[analysis]\n",
        "[analysis]\nsolver = \"static\"\nstep = \"0.2 um\"\n",
    )
}

/// The small beam of seed 7 statically: its pin, placed at the notch where the face has no
/// valley within reach, rests on the flank of a single proud disk, and the relaxed beam is
/// at the relaxation's unbalanced-force ratio (1e-3), not the static step's (1e-8). The
/// static step seats the pin and starts from there (docs/BPM.md, "The static step"): every
/// increment is then in equilibrium — no kinetic energy, the pin force equal to the support
/// reactions within 1e-4 max(P, 1 N), the bound of the equilibrium tolerance (a disk's mean
/// unbalanced force at most 1e-8 of the mean contact force) — the CMOD opens by the
/// increments the step-size rule commands (the first halved once per cutback, then grown by
/// 1.5 up to the step), no settling is needed, and W = U + D within 1e-3 W.
#[test]
fn the_seed_7_beam_whose_pin_starts_on_a_single_disk_runs_statically() {
    let dir = scratch_dir("static-seed-7");
    solve_ok(&dir, &seed_7_static_scene(30), "out", false);
    let out = dir.join("out");
    let s = summary(&out);
    let st = &s["solver"]["static"];
    assert_eq!(st["increments"], 30, "{s}");
    assert_eq!(st["settles"], 0, "{s}");
    let table = read(&out.join("quasi_static.csv"));
    let header: Vec<&str> = table.lines().next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let (load, sum, kinetic) = (col("load_N"), col("reaction_sum_N"), col("kinetic_J"));
    let at_rest = rows(&table);
    assert_eq!(at_rest.len(), 31);
    for row in at_rest.iter().skip(1) {
        assert_eq!(row[kinetic], 0.0, "{row:?}");
        assert!(
            (row[load] - row[sum]).abs() <= 1e-4 * row[load].abs().max(1.0),
            "{row:?}"
        );
        assert!(row[load] > 0.0, "{row:?}");
    }
    // The commanded increments: every cutback halves the first (the only increment from
    // the relaxed specimen), each easy increment grows the next by 1.5, up to the step.
    let step = 2e-4;
    let cutbacks = st["cutbacks"].as_u64().unwrap() as i32;
    let mut commanded = step / 2f64.powi(cutbacks);
    let curve = rows(&read(&out.join("curve.csv")));
    assert_eq!(curve.len(), 31);
    for w in curve.windows(2) {
        assert!(
            (w[1][2] - w[0][2] - commanded).abs() <= 1e-10,
            "{w:?} {commanded:e}"
        );
        commanded = (1.5 * commanded).min(step);
    }
    let work = s["energy"]["external_work_J"].as_f64().unwrap();
    let error = s["energy"]["balance_error_J"].as_f64().unwrap();
    eprintln!("seed 7 static: W {work:.4e} J, W − U − D {error:.3e} J; {st}");
    assert!(work > 0.0, "{s}");
    assert!(error.abs() <= 1e-3 * work, "{s}");
}

/// solver = "static": every row is an increment in equilibrium (no kinetic energy, the pin
/// force equal to the support reactions within 1e-4 max(P, 1 N), the equilibrium tolerance's
/// bound
/// tests/bpm_static.rs), the CMOD grows by the commanded increments, the summary names the
/// method and counts the increments; stopped at 25 increments and resumed to 60 it gives the
/// uninterrupted run's tables byte for byte.
#[test]
fn a_static_run_steps_in_equilibrium_and_resumes_to_the_uninterrupted_rows() {
    let dir = scratch_dir("static");
    solve_ok(&dir, &static_scene(60), "whole", false);
    let out = dir.join("whole");
    let s = summary(&out);
    assert_eq!(s["solver"]["method"], "static", "{s}");
    assert_eq!(s["solver"]["static"]["increments"], 60, "{s}");
    assert_rows_at_rest(&out);
    // Each row opens the CMOD by the step (no increment was halved in this elastic run;
    // curve.csv has 10 digits).
    assert_eq!(s["solver"]["static"]["cutbacks"], 0, "{s}");
    let curve = rows(&read(&out.join("curve.csv")));
    assert_eq!(curve.len(), 61);
    for w in curve.windows(2) {
        assert!((w[1][2] - w[0][2] - 2e-4).abs() <= 1e-10, "{w:?}");
    }
    solve_ok(&dir, &static_scene(25), "parts", false);
    solve_ok(&dir, &static_scene(60), "parts", true);
    assert_same_files(
        &out,
        &dir.join("parts"),
        &[
            "curve.csv",
            "crack_state.csv",
            "quasi_static.csv",
            "breakage.csv",
            "fields.pvd",
        ],
    );
}

/// Every row of a static run's quasi_static.csv after the first is at rest and in
/// equilibrium: no kinetic energy, the pin force equal to the support reactions within
/// 1e-4 max(P, 1 N), the bound the equilibrium tolerance puts on the beam's net force
/// (tests/bpm_static.rs, REFERENCES 2; measured: up to 1.2e-6 P).
fn assert_rows_at_rest(out: &Path) {
    let table = read(&out.join("quasi_static.csv"));
    let header: Vec<&str> = table.lines().next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let (load, sum, kinetic) = (col("load_N"), col("reaction_sum_N"), col("kinetic_J"));
    for row in rows(&table).iter().skip(1) {
        assert_eq!(row[kinetic], 0.0, "{row:?}");
        assert!(
            (row[load] - row[sum]).abs() <= 1e-4 * row[load].abs().max(1.0),
            "{row:?}"
        );
    }
}

/// The static scene with Newton cut to 3 iterations and no halving: increments that need more
/// settle by explicit dynamics (`BeamTest::settle`) before the static step goes on, up
/// to CMOD `max_cmod` (mm).
fn settling_scene(max_cmod: f64) -> String {
    let text = static_scene(1_000_000);
    text.replace(
        "[analysis]\n",
        &format!(
            "[analysis]\nmin_step = \"0.2 um\"\nmax_iterations = 3\nmax_cmod = \"{max_cmod} mm\"\n"
        ),
    )
}

/// Settlings in a static run: the run goes on past them with every row in equilibrium (the
/// pin force equal to the reactions) and W = U + D + damping, the summary counts them, and a
/// run stopped between them and resumed gives the uninterrupted rows byte for byte.
#[test]
fn a_static_run_settles_where_newton_fails_and_resumes_across_the_settlings() {
    let dir = scratch_dir("settling");
    solve_ok(&dir, &settling_scene(0.006), "whole", false);
    let out = dir.join("whole");
    let s = summary(&out);
    let settles = s["solver"]["static"]["settles"].as_u64().unwrap();
    assert!(settles >= 2, "{s}");
    let damping = s["energy"]["damping_J"].as_f64().unwrap();
    let error = s["energy"]["balance_error_J"].as_f64().unwrap();
    let work = s["energy"]["external_work_J"].as_f64().unwrap();
    eprintln!(
        "{settles} settlings; W {work:.4e} J, damping {damping:.3e} J, error {error:.3e} J; {}",
        s["solver"]["static"]
    );
    assert!(damping > 0.0, "{s}");
    assert!(error.abs() <= 1e-2 * work, "{s}");
    assert_rows_at_rest(&out);
    solve_ok(&dir, &settling_scene(0.003), "parts", false);
    let between = summary(&dir.join("parts"))["solver"]["static"]["settles"]
        .as_u64()
        .unwrap();
    assert!(between > 0 && between < settles, "{between} of {settles}");
    solve_ok(&dir, &settling_scene(0.006), "parts", true);
    assert_same_files(
        &out,
        &dir.join("parts"),
        &["curve.csv", "quasi_static.csv", "breakage.csv"],
    );
}

/// The static scene with the given linear-solver backend.
fn backend_scene(max_steps: usize, backend: &str) -> String {
    static_scene(max_steps).replace(
        "[analysis]\n",
        &format!("[analysis]\nlinear_solver = \"{backend}\"\n"),
    )
}

/// The multigrid backend (GMRES on smoothed aggregation, `bpm::tangent_solver`) finds the
/// equilibria the direct factorization finds: the same CMOD at every row and the load within
/// 1e-6 of it (both to the equilibrium tolerance), every row at rest; the summary names the
/// backend and its hierarchy (two levels or more); stopped and resumed it gives its own
/// uninterrupted rows byte for byte (the hierarchy is rebuilt at every increment).
#[test]
fn the_multigrid_backend_finds_the_direct_equilibria_and_resumes() {
    let dir = scratch_dir("multigrid");
    solve_ok(&dir, &backend_scene(30, "direct"), "direct", false);
    solve_ok(&dir, &backend_scene(30, "multigrid"), "multigrid", false);
    let (direct, multigrid) = (dir.join("direct"), dir.join("multigrid"));
    let s = summary(&multigrid);
    assert_eq!(s["solver"]["linear_solver"]["name"], "multigrid", "{s}");
    let levels = s["solver"]["linear_solver"]["multigrid"]["unknowns"]
        .as_array()
        .unwrap()
        .len();
    assert!(levels >= 2, "{s}");
    assert_eq!(
        summary(&direct)["solver"]["linear_solver"]["name"],
        "direct"
    );
    assert_rows_at_rest(&multigrid);
    let (a, b) = (
        rows(&read(&direct.join("curve.csv"))),
        rows(&read(&multigrid.join("curve.csv"))),
    );
    assert_eq!(a.len(), b.len());
    for (x, y) in a.iter().zip(&b) {
        assert!((x[2] - y[2]).abs() <= 1e-10, "CMOD {x:?} {y:?}");
        assert!(
            (x[1] - y[1]).abs() <= 1e-6 * x[1].abs().max(1.0),
            "load {x:?} {y:?}"
        );
    }
    solve_ok(&dir, &backend_scene(12, "multigrid"), "parts", false);
    solve_ok(&dir, &backend_scene(30, "multigrid"), "parts", true);
    assert_same_files(
        &multigrid,
        &dir.join("parts"),
        &["curve.csv", "crack_state.csv", "quasi_static.csv"],
    );
}
