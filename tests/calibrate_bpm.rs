//! TEST GOAL
//!   `calibrate_bpm` recovers known micro-parameters from the macro-properties they give on
//!   the same packing: the lab tests run at known (K_n, K_s/K_n, n_b[, s_b/n_b]) give the
//!   targets, the fit starts elsewhere, and it returns the known parameters within the
//!   parameter error its own convergence tolerance implies, |δ ln q| ≤ Σ_i |(S⁻¹)_ji| tol
//!   (S the fit's sensitivity matrix restricted to the targets × the fitted parameters, tol
//!   the largest relative error of a target it accepts). The homogeneity the fit rests on,
//!   σ_t(λK_n, r, λn_b, β) = λ σ_t, holds on the packing. Bad input through the binary: a
//!   clear error naming the key or file, exit code 2, nothing written.
//!
//! SETUP
//!   A 150-disk cell (radii 0.3–0.4 mm, seed 3) packed to 3 MPa (no bond softens when the
//!   bonded sample is released: docs/BPM.md "Bonds at genesis"), a 10 × 20 mm sample of
//!   about 400 disks, grips 3 r_max deep, window the central half. The lab rates faster than
//!   the command's defaults (tension 1e-7, compression 1e-6 nominal strain per step): the
//!   truth and the fit share them, so the recovery does not depend on the rate.
//!   Truth: K_n = 1e4 MPa, K_s/K_n = 0.4, n_b = 4 N/mm, s_b/n_b = 8, K_n/K_np = 200, μ = 0.5.
//!
//! REFERENCES
//!   The law's homogeneity of degree one (docs/BPM.md, "Calibration"): with Δt ∝ 1/√K_n the
//!   lab runs are the same in step units, so stresses scale with (K_n, n_b) together.

use fpz::bpm::contact::ContactLaw;
use fpz::bpm::genesis::{pack_cell, CellSpec};
use fpz::bpm::lab::LabSample;
use fpz::bpm::specimen::RectangleSpec;
use fpz::calibrate_bpm::fit::FitSettings;
use fpz::calibrate_bpm::lab_runs::{LabRuns, LabSettings};
use fpz::calibrate_bpm::micro::{Micro, Parameter};
use fpz::calibrate_bpm::target::{Property, Targets};
use fpz::calibrate_bpm::{calibrate_sample, Calibration};
use std::path::Path;
use std::process::{Command, Output};
use std::time::Instant;

mod common;
use common::scratch::scratch_dir;

const RHO: f64 = 2.65e-9;

fn sample() -> LabSample {
    let t = Instant::now();
    let law = ContactLaw::new(1e4, 4e3, 4.0, 32.0, 50.0, 0.0).unwrap();
    let cell = pack_cell(
        &CellSpec {
            count: 150,
            r_min: 0.3,
            r_max: 0.4,
            seed: 3,
            pressure: 3.0,
            tolerance: 0.05,
            density: RHO,
            max_steps: 2_000_000,
        },
        &law,
    )
    .unwrap();
    let s = LabSample::packed(
        &cell,
        &RectangleSpec {
            width: 10.0,
            height: 20.0,
            gap_tolerance: 1e-4,
            min_contacts: 2,
            density: RHO,
            thickness: 1.0,
        },
    )
    .unwrap();
    println!(
        "cell {} steps; sample {:.2} × {:.2} mm, {} disks ({:.1} s)",
        cell.steps,
        s.width,
        s.height,
        s.particles.len(),
        t.elapsed().as_secs_f64()
    );
    s
}

fn settings() -> LabSettings {
    let mut s = LabSettings::standard(0.4);
    s.tension.strain_per_step = 1e-7;
    s.compression.strain_per_step = 1e-6;
    s
}

fn truth() -> Micro {
    Micro {
        kn: 1e4,
        ks_ratio: 0.4,
        nb: 4.0,
        sb_ratio: 8.0,
        knp_ratio: 200.0,
        friction: 0.5,
    }
}

fn law(m: &Micro) -> ContactLaw {
    m.law().unwrap()
}

/// The targets the lab gives at `m`.
fn measured_targets(sample: &LabSample, m: &Micro, keys: &[Property]) -> Targets {
    let mut runs = LabRuns::new(sample.clone(), settings(), |_: &_| {});
    let v = runs.properties(m, keys).unwrap();
    let mut t = Targets::default();
    for &p in keys {
        t.values[p.index()] = v[p.index()];
    }
    println!(
        "targets {:?} ({} runs, {:.1} s)",
        t.values,
        runs.runs.len(),
        runs.seconds()
    );
    t
}

/// The fit's sensitivity matrix restricted to the targets (rows) × the fitted parameters.
fn square_sensitivity(c: &Calibration) -> (Vec<Property>, nalgebra::DMatrix<f64>) {
    let props: Vec<Property> = Property::ALL
        .into_iter()
        .filter(|&p| c.targets.get(p).is_some())
        .collect();
    let params = &c.fitted.fitted;
    let n = props.len();
    assert_eq!(n, params.len(), "square system");
    let s = nalgebra::DMatrix::from_fn(n, n, |i, j| {
        c.sensitivity
            .iter()
            .find(|e| e.property == props[i] && e.parameter == params[j])
            .expect("entry")
            .value
    });
    (props, s)
}

/// The lab's own noise ε_i of each target: the largest departure of ln M_i from the straight
/// line of slope S_ij when one fitted parameter moves by ±1 % about the truth (at a scale
/// below the fit's 5 % difference step the lab is not smooth: a bond fails or not).
fn lab_noise(c: &Calibration, sample: &LabSample, truth: &Micro) -> Vec<f64> {
    let (props, s) = square_sensitivity(c);
    let mut runs = LabRuns::new(sample.clone(), settings(), |_: &_| {});
    let at = runs.properties(truth, &props).unwrap();
    let mut noise = vec![0.0f64; props.len()];
    for (j, &q) in c.fitted.fitted.iter().enumerate() {
        for d in [0.01, -0.01] {
            let v = runs
                .properties(&truth.with(q, truth.get(q) * f64::exp(d)), &props)
                .unwrap();
            for (i, p) in props.iter().enumerate() {
                let dev = (v[p.index()].unwrap() / at[p.index()].unwrap()).ln() - s[(i, j)] * d;
                noise[i] = noise[i].max(dev.abs());
            }
        }
    }
    println!("lab noise of {props:?}: {noise:?}");
    noise
}

/// |δ ln q_j| ≤ Σ_i |(S⁻¹)_ji| (tol + ε_i): the fit stops within tol of each target, and the
/// lab's noise ε_i adds to what a target can tell.
fn check_recovery(c: &Calibration, sample: &LabSample, truth: &Micro, tol: f64) {
    println!("{}", c.table());
    let (_, s) = square_sensitivity(c);
    let inv = s.try_inverse().expect("S invertible");
    let noise = lab_noise(c, sample, truth);
    for (j, &q) in c.fitted.fitted.iter().enumerate() {
        let bound: f64 = (0..noise.len())
            .map(|i| inv[(j, i)].abs() * (tol + noise[i]))
            .sum();
        let err = (c.fitted.micro.get(q) / truth.get(q)).ln();
        println!(
            "{}: fitted {:.5}, truth {:.5}, |δ ln q| = {:.2e} ≤ {bound:.2e}",
            q.key(),
            c.fitted.micro.get(q),
            truth.get(q),
            err.abs()
        );
        assert!(err.abs() <= bound, "{}: {err:.3e} > {bound:.3e}", q.key());
    }
    assert!(c.reached_all());
}

/// Calibrates from `start` to the properties the truth gives for `keys` on the test sample,
/// and checks the recovery (`check_recovery`).
fn recover(keys: &[Property], start: impl Fn(Micro) -> Micro) -> Calibration {
    let t = Instant::now();
    let sample = sample();
    let truth = truth();
    let targets = measured_targets(&sample, &truth, keys);
    let fit = FitSettings {
        tolerance: 2e-3,
        ..FitSettings::default()
    };
    let c = calibrate_sample(
        sample.clone(),
        settings(),
        &law(&start(truth)),
        &targets,
        &fit,
        &mut |_| {},
    )
    .unwrap();
    check_recovery(&c, &sample, &truth, fit.tolerance);
    println!("{:.1} s", t.elapsed().as_secs_f64());
    c
}

#[test]
fn the_fit_recovers_known_stiffnesses_and_normal_strength() {
    let keys = [Property::E, Property::Nu, Property::SigmaT];
    recover(&keys, |truth| Micro {
        kn: 1.4e4,
        ks_ratio: 0.25,
        nb: 2.5,
        ..truth
    });
}

#[test]
fn the_fit_recovers_known_bond_strengths_from_tension_and_compression() {
    let c = recover(&[Property::SigmaT, Property::Ucs], |truth| Micro {
        nb: 3.0,
        sb_ratio: 12.0,
        ..truth
    });
    assert_eq!(c.fitted.fitted, vec![Parameter::Nb, Parameter::SbRatio]);
}

#[test]
fn strengths_scale_with_the_stiffnesses_and_strengths_together() {
    let sample = sample();
    let m = truth();
    let doubled = Micro {
        kn: 2.0 * m.kn,
        nb: 2.0 * m.nb,
        ..m
    };
    let mut runs = LabRuns::new(sample, settings(), |_: &_| {});
    let keys = [Property::SigmaT, Property::Ucs];
    let a = runs.properties(&m, &keys).unwrap();
    let b = runs.properties(&doubled, &keys).unwrap();
    for p in keys {
        let ratio = b[p.index()].unwrap() / a[p.index()].unwrap();
        println!(
            "{}: {:?} → {:?}, ratio {ratio:.6}",
            p.key(),
            a[p.index()],
            b[p.index()]
        );
        assert!(
            (ratio / 2.0 - 1.0).abs() < 1e-3,
            "{}: ratio {ratio}",
            p.key()
        );
    }
}

const FPZ: &str = env!("CARGO_BIN_EXE_fpz");

fn fpz(cwd: &Path, args: &[&str]) -> Output {
    Command::new(FPZ)
        .args(args)
        .current_dir(cwd)
        .output()
        .expect("fpz runs")
}

fn show(o: &Output) -> String {
    format!(
        "exit {:?}\n--- stdout\n{}\n--- stderr\n{}",
        o.status.code(),
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

/// A directory with the small particle scene (`p.toml`) and an FE scene (`fe.toml`).
fn scenes(name: &str) -> std::path::PathBuf {
    let d = scratch_dir(name);
    let scene = common::particle_scene::small_particle_beam("2 mm/s", None, 0);
    std::fs::write(d.join("p.toml"), scene).unwrap();
    std::fs::write(d.join("fe.toml"), common::cn5_1::cn5_1_scene().toml()).unwrap();
    d
}

#[test]
fn bad_input_is_an_error_naming_the_key_with_exit_code_2_and_nothing_written() {
    let d = scenes("bad_input");
    let cases: [(&[&str], &str); 9] = [
        (
            &["p.toml", "--target", "e=7GPa,youngs=3"],
            "unknown target 'youngs'",
        ),
        (
            &["p.toml", "--target", "e=7 furlongs"],
            "e: \"7 furlongs\": unknown unit",
        ),
        (
            &["p.toml", "--target", "nu=0.25,nu=0.3"],
            "nu is given twice",
        ),
        (
            &["p.toml", "--target", "nu=1.2"],
            "nu = 1.2 is out of range",
        ),
        (
            &["p.toml", "--target", "sigma_t=-3MPa"],
            "sigma_t = -3 is out of range",
        ),
        (
            &["p.toml", "--target", "peak=-1N"],
            "peak = -1 is out of range",
        ),
        (
            &["p.toml", "--target", "e=7GPa", "--sample", "40by80"],
            "--sample: '40by80'",
        ),
        (
            &["p.toml", "--target", "e=7GPa", "--sample", "2x80"],
            "--sample: 2 × 80 mm is too small",
        ),
        (
            &["fe.toml", "--target", "e=7GPa"],
            "fe.toml: not a particle scene",
        ),
    ];
    for (args, needle) in cases {
        let mut a = vec!["calibrate-bpm"];
        a.extend_from_slice(args);
        a.extend_from_slice(&["-o", "out"]);
        let o = fpz(&d, &a);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", show(&o));
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(
            err.contains(needle),
            "{args:?}: expected '{needle}' in {}",
            show(&o)
        );
        assert!(!d.join("out").exists(), "{args:?}: out/ was written");
    }
}

/// The scene's `[particles.law]` replaced by `law`.
fn with_law(scene: &str, law: &str) -> String {
    let start = scene.find("[particles.law]").expect("a law table");
    let end = scene[start..]
        .find("\n[analysis]")
        .expect("analysis after the law")
        + start;
    format!("{}{law}{}", &scene[..start], &scene[end..])
}

#[test]
fn the_command_writes_the_fit_and_a_law_table_the_scene_accepts() {
    let d = scenes("elastic_fit");
    let o = fpz(
        &d,
        &[
            "calibrate-bpm",
            "p.toml",
            "--target",
            "e=6GPa,nu=0.3",
            "--sample",
            "10x20",
            "-o",
            "out",
        ],
    );
    assert_eq!(o.status.code(), Some(0), "{}", show(&o));
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("out/calibration.json")).unwrap())
            .unwrap();
    println!(
        "{}",
        serde_json::to_string_pretty(&json["properties"]).unwrap()
    );
    for p in json["properties"].as_array().unwrap() {
        if p["target"].is_number() {
            assert!(p["relative_error"].as_f64().unwrap().abs() <= 5e-3, "{p}");
        }
    }
    assert_eq!(
        json["fitted_parameters"],
        serde_json::json!(["ks/kn", "kn"])
    );
    assert_eq!(
        json["lab_runs"].as_u64().unwrap() as usize,
        json["runs"].as_array().unwrap().len()
    );
    // The law table, pasted into the scene, is the fitted law (to its 5 digits).
    let snippet = std::fs::read_to_string(d.join("out/particles_law.toml")).unwrap();
    assert_eq!(snippet, String::from_utf8_lossy(&o.stdout));
    let scene = std::fs::read_to_string(d.join("p.toml")).unwrap();
    let pasted = with_law(&scene, &snippet);
    let parsed = fpz::scene::particles::ParticleScene::parse(&pasted, "pasted").unwrap();
    let law = &parsed.particles.law;
    let fitted = &json["fitted"];
    for (got, key) in [
        (law.kn.0, "kn_mpa"),
        (law.ks.0, "ks_mpa"),
        (law.nb.0, "nb_n_per_mm"),
    ] {
        let want = fitted[key].as_f64().unwrap();
        assert!((got / want - 1.0).abs() < 1e-4, "{key}: {got} vs {want}");
    }
    // The genesis line it names, added to [particles.genesis], packs with the scene's own K_n
    // (the packing the fit was made on), while the law carries the fitted K_n.
    let original = fpz::scene::particles::ParticleScene::parse(&scene, "p").unwrap();
    let kg = json["genesis_stiffness_mpa"].as_f64().unwrap();
    assert_eq!(kg, original.particles.law.kn.0);
    let line = snippet
        .lines()
        .find_map(|l| l.strip_prefix("#   "))
        .expect("the genesis line");
    let pasted = pasted.replacen(
        "[particles.genesis]",
        &format!("[particles.genesis]\n{line}"),
        1,
    );
    let parsed = fpz::scene::particles::ParticleScene::parse(&pasted, "pasted").unwrap();
    let plan = fpz::run::particles::plan(&parsed).unwrap();
    assert!((plan.genesis_law.kn() / kg - 1.0).abs() < 1e-6);
    assert!((plan.law.kn() / fitted["kn_mpa"].as_f64().unwrap() - 1.0).abs() < 1e-4);
    let ratio = plan.genesis_law.ks() / plan.genesis_law.kn();
    assert!((ratio / (plan.law.ks() / plan.law.kn()) - 1.0).abs() < 1e-12);
}

#[test]
fn an_unreachable_poisson_ratio_is_an_error_naming_nu() {
    let d = scenes("unreachable");
    let o = fpz(
        &d,
        &[
            "calibrate-bpm",
            "p.toml",
            "--target",
            "nu=0.01",
            "--sample",
            "10x20",
            "-o",
            "out",
        ],
    );
    println!("{}", show(&o));
    assert_eq!(o.status.code(), Some(2), "{}", show(&o));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("nu = 0.01 cannot be reached"), "{}", show(&o));
    assert!(err.contains("at the bound ks/kn = 1"), "{}", show(&o));
    assert!(!d.join("out").exists());
}

/// The small static beam of the run tests (seed 1) with the normal bond's softening slope
/// K_np = `knp` (GPa): a few hundred disks, its peak in about 2 s.
fn small_static_beam(knp: &str) -> fpz::scene::particles::ParticleScene {
    let text = common::particle_scene::small_particle_beam("1 mm/s", None, 0)
        .replace("seed = 7\n", "seed = 1\n")
        .replace("knp = \"0.05 GPa\"", &format!("knp = \"{knp} GPa\""))
        .replace(
            "[analysis]\n",
            "[analysis]\nsolver = \"static\"\nstep = \"0.2 um\"\n",
        );
    assert!(text.contains(&format!("knp = \"{knp} GPa\"")) && text.contains("solver"));
    fpz::scene::particles::ParticleScene::parse(&text, "small static beam").unwrap()
}

/// The beam's peak block recovers K_np from the peak it gives: the small beam at
/// K_n/K_np = 200 (the truth) peaks at P; calibrated from K_n/K_np = 1e4/70 to `peak = P` alone
/// (the lab blocks hold every other parameter), it returns K_n/K_np within the parameter
/// error its tolerance and the steps of P(ρ_p) imply, |δ ln ρ_p| ≤ (tol + step) / |d ln P/d
/// ln ρ_p|, the slope measured between the truth and the start.
#[test]
fn the_beam_peak_block_recovers_the_softening_slope() {
    let truth = small_static_beam("0.05");
    let dir = scratch_dir("beam-peak-truth");
    let o = fpz::run::particles::run(&truth, &dir, 2).unwrap();
    let peak = |s: &serde_json::Value| s["peak"]["interpolated"]["load_N"].as_f64().unwrap();
    let p_true = peak(&o.summary);
    let start = small_static_beam("0.07");
    let o = fpz::run::particles::run(&start, &dir, 2).unwrap();
    let p_start = peak(&o.summary);
    let _ = std::fs::remove_dir_all(&dir);
    let slope = (p_true / p_start).ln() / (200.0f64 / (1e4 / 70.0)).ln();
    assert!(
        slope > 0.05,
        "d ln P / d ln ρ_p = {slope} ({p_start} → {p_true} N)"
    );
    let opts = fpz::calibrate_bpm::Options {
        targets: Targets::parse(&format!("peak={p_true}N")).unwrap(),
        sample: [8.0, 8.0],
        fit: FitSettings {
            tolerance: 1e-3,
            ..FitSettings::default()
        },
        tension_rate: None,
        compression_rate: None,
    };
    let c = fpz::calibrate_bpm::calibrate(&start, &opts, &mut |_| {}).unwrap();
    let b = c.beam.as_ref().unwrap();
    let err = (b.knp_ratio / 200.0).ln();
    println!(
        "P* = {p_true:.4} N (start {p_start:.4} N, slope {slope:.3}); fitted K_n/K_np = {:.3}, \
         peak {:.4} N, {} beam runs",
        b.knp_ratio,
        b.peak_n,
        b.runs.len()
    );
    assert!(b.converged && (b.peak_n / p_true).ln().abs() <= 1e-3);
    // P(ρ_p) is a staircase rather than a smooth curve: a bond breaking just before or just
    // after the peak moves it by up to 0.3 % between neighbouring ρ_p (measured on this beam:
    // 18.594 N at ρ_p = 202.705, 18.650 N at 202.84). A fit within the tolerance of P* may
    // then sit one step further from the truth: |δ ln ρ_p| ≤ (tol + 3e-3)/|slope|.
    assert!(err.abs() <= (1e-3 + 3e-3) / slope, "K_n/K_np off by {err}");
    assert!((c.fitted.micro.knp_ratio - b.knp_ratio).abs() < 1e-12);
    // The reported sensitivity is that of the runs near the fit: within a factor 2 of the
    // slope between the truth and the start (the peak is a chain of kinks in ρ_p).
    let d = b.d_ln_peak_d_ln_knp_ratio.unwrap();
    assert!(
        d > 0.5 * slope && d < 2.0 * slope,
        "d ln P/d ln ρ_p = {d} against {slope}"
    );
    assert!(c.reached_all());
}

/// A beam run of the peak's block that fails after a good one (the small static beam at
/// K_n/K_np = 125 fails at its start, docs/BPM.md) ends the block unconverged with a note
/// naming the failure; the good run stands as the fit.
#[test]
fn a_failing_beam_run_ends_the_peak_block_with_a_note() {
    let dir = scratch_dir("beam-peak-note");
    let truth = small_static_beam("0.05");
    let o = fpz::run::particles::run(&truth, &dir, 2).unwrap();
    let _ = std::fs::remove_dir_all(&dir);
    let p_true = o.summary["peak"]["interpolated"]["load_N"]
        .as_f64()
        .unwrap();
    // From K_n/K_np = 250 (above the target's 200) the first step halves it: 125.
    let start = small_static_beam("0.04");
    let opts = fpz::calibrate_bpm::Options {
        targets: Targets::parse(&format!("peak={p_true}N")).unwrap(),
        sample: [8.0, 8.0],
        fit: FitSettings::default(),
        tension_rate: None,
        compression_rate: None,
    };
    let c = fpz::calibrate_bpm::calibrate(&start, &opts, &mut |_| {}).unwrap();
    let b = c.beam.as_ref().unwrap();
    assert_eq!(b.runs.len(), 1, "{b:?}");
    assert!((b.knp_ratio - 250.0).abs() < 1e-9 && !b.converged, "{b:?}");
    let note = b.note.as_deref().unwrap_or_default();
    assert!(
        note.starts_with("stopped: ") && note.contains("125"),
        "{note}"
    );
    assert!(!c.reached_all());
}
