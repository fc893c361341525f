//! TEST GOAL: `fpz compare` maps measured points into the model frame, removes a rigid-body
//! motion by least squares and reports the difference: a measured file made from fpz's own
//! increment plus a known rigid motion is recovered (motion to 1e-6, residual RMS ~ 0), and with
//! Gaussian noise of known σ added the RMS equals σ within 10 %.
//!
//! SETUP: the cohesive CN5-1 run at h_min = 2 (h_max = 8, every step written), increment
//! 0.9pre → peak. "Measured" points: the mesh nodes with 0 < |x| ≤ 10, 3 ≤ y ≤ 40; their values
//! the model increment + t + ω × x (t = (3e-3, −2e-3) mm, ω = 2e-4 rad) (+ noise, σ = 1e-4 mm per
//! component, a seeded LCG with Box–Muller), written in pixels (0.03 mm/px) with an origin offset
//! and the image y axis pointing down, so the frame mapping is exercised too.
//!
//! REFERENCES: the synthetic ground truth (t, ω, σ). The least-squares fit of the 3 rigid
//! parameters to N points leaves the residual RMS of white noise at σ √(1 − 3/(2N)) ≈ σ.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use fpz::results::compare::{run_compare, CompareOptions};
use fpz::results::field_sampler::Sampler;
use fpz::results::measured::columns::Unit;
use fpz::results::measured::ImportOptions;
use fpz::results::run_dir::RunDir;
use fpz::results::states::{choose, increment};

mod common;
use common::cn5_1::builtin_cn5_1_coarse;
use common::particle_run::Lcg;
use common::scratch::scratch_dir;

const T: [f64; 2] = [3.0e-3, -2.0e-3];
const OMEGA: f64 = 2.0e-4;
const PX: f64 = 0.03;
const ORIGIN: [f64; 2] = [400.0, 1500.0]; // model origin in image pixels

fn coarse_run() -> PathBuf {
    let dir = scratch_dir("coarse_run");
    let text = builtin_cn5_1_coarse() + "\n[output]\nvtk_every = 1\n";
    let scene = fpz::scene::Scene::parse(&text, "coarse", std::path::Path::new(".")).unwrap();
    let outcome = fpz::run::run(&scene, &dir, 2).unwrap();
    assert!(outcome.failed.is_none());
    dir
}

/// Writes the measured file (pixels, y down) with noise σ; returns its path and point count.
fn measured_file(run: &Path, sigma: f64, name: &str) -> (PathBuf, usize) {
    let rd = RunDir::open(run).unwrap();
    let a = choose(&rd, "0.9pre".parse().unwrap(), "0.9pre").unwrap();
    let b = choose(&rd, "peak".parse().unwrap(), "peak").unwrap();
    let inc = increment(&a, &b).unwrap();
    let sampler = Sampler::new(&inc.field_b.mesh).unwrap();
    let mut rng = Lcg(20260213);
    let mut s = String::from("x [px], y [px], u [px], v [px]\n");
    let mut n = 0;
    for p in &inc.field_b.mesh.nodes {
        if !(p[0].abs() > 1e-9 && p[0].abs() <= 10.0 && p[1] >= 3.0 && p[1] <= 40.0) {
            continue;
        }
        let m = sampler.sample(&inc.du, *p, sampler.side_of(p[0])).unwrap();
        let u = m[0] + T[0] - OMEGA * p[1] + sigma * rng.normal();
        let v = m[1] + T[1] + OMEGA * p[0] + sigma * rng.normal();
        // Image frame: X = x/px + X0, Y = Y0 − y/px; u_img = u/px, v_img = −v/px.
        let _ = writeln!(
            s,
            "{:e}, {:e}, {:e}, {:e}",
            p[0] / PX + ORIGIN[0],
            ORIGIN[1] - p[1] / PX,
            u / PX,
            -v / PX
        );
        n += 1;
    }
    let path = run.join(name);
    std::fs::write(&path, s).unwrap();
    (path, n)
}

fn options(file: &Path) -> CompareOptions {
    CompareOptions {
        from: "0.9pre".into(),
        to: "peak".into(),
        sources: vec![format!("DIC={}", file.display())],
        import: ImportOptions {
            px_size: Some(PX),
            origin: ORIGIN,
            flip_y: true,
            unit: Unit::Mm,
        },
        rigid: true,
        lines: None,
        line_tol: None,
        jump_band: 2.0,
        xrange: None,
    }
}

#[test]
fn rigid_motion_and_noise_are_recovered() {
    let run = coarse_run();

    // Noise-free: the rigid motion comes back, the residual vanishes.
    let (file, n) = measured_file(&run, 0.0, "clean.csv");
    assert!(n > 100, "{n} points");
    let r = run_compare(&run, &run.join("cmp_clean"), &options(&file)).unwrap();
    let src = &r["sources"][0];
    assert_eq!(src["points_outside_mesh"].as_u64(), Some(0));
    let rm = &src["rigid_motion"];
    let (tx, ty, om) = (
        rm["tx_mm"].as_f64().unwrap(),
        rm["ty_mm"].as_f64().unwrap(),
        rm["omega_rad"].as_f64().unwrap(),
    );
    assert!(
        (tx - T[0]).abs() < 1e-6 && (ty - T[1]).abs() < 1e-6,
        "{tx} {ty}"
    );
    assert!((om - OMEGA).abs() < 1e-6 / 40.0, "{om}"); // ω·|x| ≤ 1e-6 mm over the field
    let all = &src["all_points"];
    assert!(all["rms_dux_mm"].as_f64().unwrap() < 1e-9, "{all}");
    assert!(all["rms_duy_mm"].as_f64().unwrap() < 1e-9, "{all}");
    assert!(run.join("cmp_clean/compare.json").exists());
    // The comparison also gets its self-contained page: one inline figure per line, no network.
    let html = std::fs::read_to_string(run.join("cmp_clean/report.html")).unwrap();
    let n_lines = r["figures"].as_array().unwrap().len();
    assert_eq!(html.matches("<svg").count(), n_lines);
    assert!(!html.contains("http://") && !html.contains("https://"));
    assert!(!r["figures"].as_array().unwrap().is_empty());

    // Without --rigid the difference is the rigid motion itself: RMS of u_x ≥ |t_x|/2.
    let mut o = options(&file);
    o.rigid = false;
    let r0 = run_compare(&run, &run.join("cmp_norigid"), &o).unwrap();
    assert!(
        r0["sources"][0]["all_points"]["rms_dux_mm"]
            .as_f64()
            .unwrap()
            > 0.5 * T[0]
    );

    // Noisy: σ per component comes back as the RMS within 10 %.
    let sigma = 1e-4;
    let (file, _) = measured_file(&run, sigma, "noisy.csv");
    let r = run_compare(&run, &run.join("cmp_noisy"), &options(&file)).unwrap();
    let all = &r["sources"][0]["all_points"];
    for c in ["rms_dux_mm", "rms_duy_mm"] {
        let v = all[c].as_f64().unwrap();
        assert!((v / sigma - 1.0).abs() < 0.1, "{c} = {v}");
    }
    let rm = &r["sources"][0]["rigid_motion"];
    assert!((rm["tx_mm"].as_f64().unwrap() - T[0]).abs() < 5.0 * sigma);
    let _ = std::fs::remove_dir_all(&run);
}

// The located jump (fpz::results::compare::jump::located_jump) on synthetic profiles.
//
// SETUP: points every H_X = 0.25 mm at x = ±0.125, ±0.375, … over |x| < 6 mm (no point on
// x = 0), v = a line on each side of the true step x_true (different slopes) + Gaussian noise
// σ = 2 µm (seeded); jump band b = 2 mm, window w = 2 mm; 300 seeds per case.
//
// REFERENCES: least squares. A side fit over the n points s_i = x_i − x_s of the band has
// Var α = σ² (1/n + s̄²/S_ss), so the jump at the split has the predicted standard error
// s_pred = σ √(lev_L + lev_R), from the design alone. The true jump at the reported split x_s is
// that of the two true lines there, (a_R + b_R x_s) − (a_L + b_L x_s). The split is a gap
// midpoint, so a step inside the gap (x_k, x_k+1) is found at (x_k + x_k+1)/2. Without a step
// the family-wise test keeps a split off x = 0 in at most α = 5 % of the profiles (Bonferroni).

use fpz::results::compare::jump::{located_jump, measured_jump};

const H_X: f64 = 0.25;
const SIGMA: f64 = 2.0e-3;
const BAND: f64 = 2.0;

fn profile_xs() -> Vec<f64> {
    (0..48).map(|k| -6.0 + H_X * (k as f64 + 0.5)).collect()
}

/// v(x): a_L + b_L x left of x_true, a_R + b_R x right of it, + noise.
fn profile(xs: &[f64], x_true: f64, left: [f64; 2], right: [f64; 2], rng: &mut Lcg) -> Vec<f64> {
    xs.iter()
        .map(|&x| {
            let [a, b] = if x < x_true { left } else { right };
            a + b * x + SIGMA * rng.normal()
        })
        .collect()
}

/// σ √(lev_L + lev_R) of the band fits about the split `xs_split`.
fn predicted_se(xs: &[f64], split: f64) -> f64 {
    let lev = |right: bool| {
        let s: Vec<f64> = xs
            .iter()
            .map(|x| x - split)
            .filter(|d| d.abs() <= BAND && *d != 0.0 && (*d > 0.0) == right)
            .collect();
        let n = s.len() as f64;
        let ms = s.iter().sum::<f64>() / n;
        let sss: f64 = s.iter().map(|d| (d - ms).powi(2)).sum();
        1.0 / n + ms * ms / sss
    };
    SIGMA * (lev(false) + lev(true)).sqrt()
}

#[test]
fn located_jump_recovers_an_off_centre_step_and_its_position() {
    let xs = profile_xs();
    let (x_true, left, right) = (-0.8, [1.0e-3, 2.0e-3], [3.3e-2, -1.0e-3]);
    // The gap (−0.875, −0.625) holds x_true: the split is reported at −0.75.
    let split = -0.75;
    let truth = (right[0] + right[1] * split) - (left[0] + left[1] * split);
    let se = predicted_se(&xs, split);
    let mut rng = Lcg(20261224);
    let (mut z, mut z2, mut se_sum) = (0.0, 0.0, 0.0);
    let runs = 300;
    for _ in 0..runs {
        let v = profile(&xs, x_true, left, right, &mut rng);
        let j = located_jump(&xs, &v, 0.0, BAND, 2.0).unwrap();
        assert!(j.off_centre() && (j.x - split).abs() < 1e-12, "x = {}", j.x);
        let e = (j.at.jump - truth) / se;
        assert!(e.abs() < 4.5, "jump {} vs {truth} (se {se})", j.at.jump);
        z += e;
        z2 += e * e;
        se_sum += j.at.std_error;
    }
    let n = runs as f64;
    let (mean, sd) = (z / n, (z2 / n - (z / n).powi(2)).sqrt());
    // Unbiased, with the predicted spread; the reported error estimates it.
    assert!(
        mean.abs() < 3.0 / n.sqrt(),
        "mean (J − J_true)/s_pred = {mean}"
    );
    assert!((sd - 1.0).abs() < 0.15, "sd (J − J_true)/s_pred = {sd}");
    assert!(
        (se_sum / n / se - 1.0).abs() < 0.1,
        "mean reported se {} vs {se}",
        se_sum / n
    );
}

#[test]
fn located_jump_without_a_step_is_consistent_with_zero() {
    let xs = profile_xs();
    let line = [1.0e-3, 2.0e-3];
    let se = predicted_se(&xs, 0.0);
    let mut rng = Lcg(7);
    let runs = 300;
    let (mut off, mut sum) = (0usize, 0.0);
    for _ in 0..runs {
        let v = profile(&xs, 0.0, line, line, &mut rng);
        let j = located_jump(&xs, &v, 0.0, BAND, 2.0).unwrap();
        off += j.off_centre() as usize;
        sum += j.at.jump;
        if !j.off_centre() {
            assert_eq!(j.x, 0.0);
            assert!(j.at.jump.abs() < 4.5 * se, "{} (se {se})", j.at.jump);
        }
    }
    // Binomial(300, ≤ 0.05): at most 15 ± 3.8; the mean jump is 0 within 3 standard errors.
    let n = runs as f64;
    assert!(
        off <= 26,
        "a split off x = 0 kept in {off} of {runs} profiles"
    );
    assert!(
        (sum / n).abs() < 3.0 * 1.2 * se / n.sqrt(),
        "mean jump {}",
        sum / n
    );
}

#[test]
fn located_jump_keeps_a_step_on_the_centre_line() {
    let xs = profile_xs();
    let (left, right) = ([1.0e-3, 2.0e-3], [2.0e-2, 1.0e-3]);
    let truth = right[0] - left[0];
    let se = predicted_se(&xs, 0.0);
    let mut rng = Lcg(11);
    for _ in 0..50 {
        let v = profile(&xs, 0.0, left, right, &mut rng);
        let j = located_jump(&xs, &v, 0.0, BAND, 2.0).unwrap();
        // At x = 0 the located jump is the centre jump, the fits from x = 0.
        let c = measured_jump(&xs, &v, 0.0, BAND).unwrap();
        assert!(!j.off_centre() && j.x == 0.0);
        assert_eq!((j.at.jump, j.at.std_error, j.at.means), c);
        assert_eq!(j.at, j.centre);
        assert!((j.at.jump - truth).abs() < 4.5 * se);
    }
    // With no window the split is the centre line, whatever the data.
    let v = profile(&xs, -0.8, left, right, &mut rng);
    let j = located_jump(&xs, &v, 0.0, BAND, 0.0).unwrap();
    let c = measured_jump(&xs, &v, 0.0, BAND).unwrap();
    assert_eq!((j.x, j.at.jump, j.at.std_error), (0.0, c.0, c.1));
}
