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
use common::scratch::scratch_dir;

const T: [f64; 2] = [3.0e-3, -2.0e-3];
const OMEGA: f64 = 2.0e-4;
const PX: f64 = 0.03;
const ORIGIN: [f64; 2] = [400.0, 1500.0]; // model origin in image pixels

/// Uniform (0, 1) from a 64-bit LCG (Knuth's MMIX constants).
struct Lcg(u64);
impl Lcg {
    fn uniform(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((self.0 >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }
    /// Standard normal by Box–Muller.
    fn normal(&mut self) -> f64 {
        let (u1, u2) = (self.uniform(), self.uniform());
        (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
    }
}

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
