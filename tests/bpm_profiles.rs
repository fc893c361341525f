//! TEST GOAL: `fpz profile` and `fpz compare FE_RUN --measured BPM=BPM_RUN` read a bonded
//! particle model run directory as they read an FE one: the states picked by load fraction on
//! its curve, Δu_x along the lines from the disks in a band around each line binned in x, the
//! jump across x = 0 from side fits.
//!
//! SETUP: a synthetic BPM run written by fpz's particle writer: 6 400 disks (radii 0.3–0.4 mm)
//! on a jittered 0.5 mm grid over |x| < 20, 0 < y < 40 mm; in step k the left half turns by −φ_k
//! and the right half by +φ_k about the hinge (0, H = 40) (exact finite rotations), plus a
//! common translation t_k; curve.csv (the FE columns) with loads 500, 900, 1000, 800 N, so
//! 0.9pre is step 2 and the peak step 3. For compare, the coarse CN5-1 FE run.
//!
//! The off-centre crack: a run whose disks all turn by φ_k about (0, H) (the same rotation on
//! both sides) and those right of x_s = −1.6 mm move by a further (δ_k, 0) — a crack at x_s
//! opening by δ_k. No disk lies within 0.05 mm of x_s (the grid's columns are at −1.75 ± 0.1
//! and −1.25 ± 0.1), and x_s is within 0.04 mm of the bin edge −2 w = −4 r_max, so every bin
//! holds disks of one side of the crack.
//!
//! REFERENCES: the analytic field. Each half moves rigidly, u = (R(±φ) − I)(x − p) + t, affine
//! in x, so the binned values at the bin centres are exact, and the jump of Δu_x at x = 0 on
//! the line y is 2 (sin φ_B − sin φ_A)(H − y); the opening at state B is 2 sin φ_B (H − y).
//! With the off-centre crack the field is affine on each side of x_s with the same gradient,
//! so the bins are exact again, the least-squares split is the bin edge between the crack's
//! two bins (−2 w, the midpoint of their centres), and the jump there is δ_B − δ_A.

use std::path::{Path, PathBuf};

use fpz::results::compare::{run_compare, CompareOptions};
use fpz::results::measured::ImportOptions;
use fpz::results::profiles::{run_profile, ProfileOptions};

mod common;
use common::cn5_1::builtin_cn5_1_coarse;
use common::particle_run::write_particle_steps;
use common::scratch::scratch_dir;

const H: f64 = 40.0;
const PHI: [f64; 4] = [1.0e-4, 3.0e-4, 4.0e-4, 6.0e-4];
const LOADS: [f64; 4] = [500.0, 900.0, 1000.0, 800.0];
const LINES: [f64; 4] = [3.9, 8.7, 15.9, 30.3];

/// u of a reference point in step k (0-based): the half's rotation about (0, H) plus t_k.
fn u(k: usize, p: [f64; 2]) -> [f64; 2] {
    let phi = if p[0] < 0.0 { -PHI[k] } else { PHI[k] };
    let (s, c) = phi.sin_cos();
    let d = [p[0], p[1] - H];
    let t = [1.0e-3 * (k + 1) as f64, -2.0e-3 * (k + 1) as f64];
    [
        (c - 1.0) * d[0] - s * d[1] + t[0],
        s * d[0] + (c - 1.0) * d[1] + t[1],
    ]
}

/// The off-centre crack: x_s and the openings δ_k (mm).
const CRACK_X: f64 = -1.6;
const DELTA: [f64; 4] = [2.0e-3, 6.0e-3, 9.0e-3, 1.4e-2];

/// u of a reference point in step k with the crack at x_s: one rotation about (0, H), t_k,
/// and (δ_k, 0) right of x_s.
fn u_off_centre(k: usize, p: [f64; 2]) -> [f64; 2] {
    let (s, c) = PHI[k].sin_cos();
    let d = [p[0], p[1] - H];
    let open = if p[0] > CRACK_X { DELTA[k] } else { 0.0 };
    [
        (c - 1.0) * d[0] - s * d[1] + 1.0e-3 * (k + 1) as f64 + open,
        s * d[0] + (c - 1.0) * d[1] - 2.0e-3 * (k + 1) as f64,
    ]
}

/// The exact increment between steps a and b at a point of the given side.
fn du(a: usize, b: usize, p: [f64; 2], right: bool) -> [f64; 2] {
    let q = [
        if right {
            p[0].max(1e-300)
        } else {
            p[0].min(-1e-300)
        },
        p[1],
    ];
    let (ua, ub) = (u(a, q), u(b, q));
    [ub[0] - ua[0], ub[1] - ua[1]]
}

fn bpm_run(name: &str, u: fn(usize, [f64; 2]) -> [f64; 2]) -> PathBuf {
    let dir = scratch_dir(name);
    write_particle_steps(&dir, 20261223, 4, u);
    let mut curve = String::from(
        "step,load_N,cmod_mm,deflection_mm,external_work_J,dissipated_J,newton_iterations\n",
    );
    for (k, load) in LOADS.iter().enumerate() {
        let cmod = 2.0 * PHI[k].sin() * H;
        curve.push_str(&format!("{},{load:e},{cmod:e},,0,0,0\n", k + 1));
    }
    std::fs::write(dir.join("curve.csv"), curve).unwrap();
    std::fs::write(dir.join("summary.json"), "{}\n").unwrap();
    dir
}

fn rows(path: &Path) -> Vec<(f64, f64, f64, f64, String)> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .skip(1)
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            let n = |i: usize| f[i].parse::<f64>().unwrap();
            (n(0), n(1), n(2), n(3), f[4].to_string())
        })
        .collect()
}

#[test]
fn profile_of_a_particle_run_recovers_the_rigid_halves() {
    let run = bpm_run("profile_run", u);
    let out = run.join("profiles");
    let o = ProfileOptions {
        from: "0.9pre".into(),
        to: "peak".into(),
        horizontal: LINES.to_vec(),
        vertical: vec![5.0],
        xrange: (-10.0, 10.0),
        yrange: None,
        spacing: 0.25,
    };
    let r = run_profile(&run, &out, &o).unwrap();
    assert_eq!(r["from"]["step"].as_u64(), Some(2));
    assert_eq!(r["to"]["step"].as_u64(), Some(3));
    let bin = r["binning"]["bin_mm"].as_f64().unwrap();
    let band = r["binning"]["band_half_width_mm"].as_f64().unwrap();
    assert!(
        band > 0.39 && band <= 0.4 && bin == 2.0 * band,
        "{band} {bin}"
    );
    let scale = 2.0 * PHI[3] * H;
    for (i, &y) in LINES.iter().enumerate() {
        let pts = rows(&out.join(format!("profile_y{y}.csv")));
        // Bins of width 2 r_max edged at x = 0 over [−10, 10], nearly all occupied.
        assert!(pts.len() as f64 >= 0.9 * 20.0 / bin, "{} points", pts.len());
        for (x, yy, dux, duy, side) in &pts {
            assert_eq!(*yy, y);
            let k = x / bin - 0.5;
            assert!((k - k.round()).abs() < 1e-9, "x = {x} is not a bin centre");
            assert_eq!(side, if *x < 0.0 { "minus" } else { "plus" });
            let e = du(1, 2, [*x, y], *x > 0.0);
            assert!(
                (dux - e[0]).abs() < 1e-12 * scale && (duy - e[1]).abs() < 1e-12 * scale,
                "y = {y}, x = {x}: ({dux}, {duy}) vs {e:?}"
            );
        }
        let jump = r["lines"][i]["jump_dux_mm"].as_f64().unwrap();
        // The crack is the centre line: the best split is the bin edge at x = 0.
        assert_eq!(r["lines"][i]["jump_x_mm"].as_f64(), Some(0.0));
        assert_eq!(r["lines"][i]["jump_off_centre"].as_bool(), Some(false));
        let exact = 2.0 * (PHI[2].sin() - PHI[1].sin()) * (H - y);
        assert!(
            (jump - exact).abs() < 1e-12 * scale,
            "y = {y}: {jump} vs {exact}"
        );
    }
    // The vertical line x = 5 (right half): bins along y.
    let pts = rows(&out.join("profile_x5.csv"));
    assert!(pts.len() > 40);
    for (x, y, dux, _, side) in &pts {
        assert_eq!((*x, side.as_str()), (5.0, "plus"));
        let e = du(1, 2, [5.0, *y], true);
        assert!(
            (dux - e[0]).abs() < 1e-12 * scale,
            "y = {y}: {dux} vs {}",
            e[0]
        );
    }
    assert!(out.join("profile_y3.9.svg").exists() && out.join("profiles.csv").exists());

    // A BPM run is compared as a measured source, not as the model.
    let o = CompareOptions {
        from: "0.9pre".into(),
        to: "peak".into(),
        sources: vec![format!("BPM={}", run.display())],
        import: ImportOptions::default(),
        rigid: false,
        lines: None,
        line_tol: None,
        jump_band: 2.0,
        xrange: None,
    };
    let e = run_compare(&run, &run.join("cmp"), &o).unwrap_err();
    assert!(e.to_string().contains("--measured BPM="), "{e}");
}

#[test]
fn compare_takes_a_particle_run_as_a_measured_source() {
    let bpm = bpm_run("compare_bpm", u);
    let fe = scratch_dir("compare_fe");
    let text = builtin_cn5_1_coarse() + "\n[output]\nvtk_every = 1\n";
    let scene = fpz::scene::Scene::parse(&text, "coarse", Path::new(".")).unwrap();
    assert!(fpz::run::run(&scene, &fe, 2).unwrap().failed.is_none());
    let o = CompareOptions {
        from: "0.9pre".into(),
        to: "peak".into(),
        sources: vec![format!("BPM={}", bpm.display())],
        import: ImportOptions::default(),
        rigid: false,
        lines: Some(LINES.to_vec()),
        line_tol: None,
        jump_band: 2.0,
        xrange: Some((-10.0, 10.0)),
    };
    let r = run_compare(&fe, &fe.join("cmp"), &o).unwrap();
    let src = &r["sources"][0];
    assert_eq!(src["label"].as_str(), Some("BPM"));
    let scale = 2.0 * PHI[3] * H;
    let lines = src["lines"].as_array().unwrap();
    assert_eq!(lines.len(), 4);
    for (line, &y) in lines.iter().zip(&LINES) {
        assert_eq!(line["y_mm"].as_f64(), Some(y));
        let m = &line["measured"];
        let jump = m["jump_dux_mm"].as_f64().unwrap();
        assert_eq!(m["jump_x_mm"].as_f64(), Some(0.0));
        assert_eq!(m["opening_x_mm"].as_f64(), Some(0.0));
        let exact = 2.0 * (PHI[2].sin() - PHI[1].sin()) * (H - y);
        assert!(
            (jump - exact).abs() < 1e-12 * scale,
            "y = {y}: {jump} vs {exact}"
        );
        let opening = m["opening_mm"].as_f64().unwrap();
        let exact = 2.0 * PHI[2].sin() * (H - y);
        assert!(
            (opening - exact).abs() < 1e-12 * scale,
            "y = {y}: {opening} vs {exact}"
        );
        assert_eq!(
            m["opening_from"].as_str(),
            Some("total displacement of the later state")
        );
    }
    assert!(fe.join("cmp/compare.json").exists() && fe.join("cmp/report.html").exists());
    let _ = std::fs::remove_dir_all(&fe);
}

#[test]
fn profile_finds_a_crack_off_the_centre_line() {
    let run = bpm_run("profile_off_centre", u_off_centre);
    let out = run.join("profiles");
    let o = ProfileOptions {
        from: "0.9pre".into(),
        to: "peak".into(),
        horizontal: LINES.to_vec(),
        vertical: vec![],
        xrange: (-10.0, 10.0),
        yrange: None,
        spacing: 0.25,
    };
    let r = run_profile(&run, &out, &o).unwrap();
    let bin = r["binning"]["bin_mm"].as_f64().unwrap();
    assert_eq!(r["binning"]["jump_window_mm"].as_f64(), Some(3.0 * bin));
    let exact = DELTA[2] - DELTA[1];
    for (i, &y) in LINES.iter().enumerate() {
        let line = &r["lines"][i];
        let x = line["jump_x_mm"].as_f64().unwrap();
        assert!((x + 2.0 * bin).abs() < 1e-12, "y = {y}: the crack at {x}");
        assert_eq!(line["jump_off_centre"].as_bool(), Some(true));
        let jump = line["jump_dux_mm"].as_f64().unwrap();
        assert!(
            (jump - exact).abs() < 1e-10 * exact,
            "y = {y}: {jump} vs {exact}"
        );
        // From x = 0 the step lies in the left band (bin centres −2.5 w, −1.5 w, −0.5 w with
        // 0, J, J: the line α = 17 J/12 at x = 0; right: J flat), so the centre-line jump
        // reads J − 17 J/12 = −5 J/12.
        let centre = line["jump_at_centre_dux_mm"].as_f64().unwrap();
        assert!(
            (centre + 5.0 / 12.0 * exact).abs() < 1e-10 * exact,
            "y = {y}: {centre}"
        );
        // The figure marks the crack.
        let svg = std::fs::read_to_string(out.join(format!("profile_y{y}.svg"))).unwrap();
        let label = format!("jump at x = {x:.2} mm: {:.1} ± ", 1e3 * jump);
        assert!(svg.contains(&label), "y = {y}: no `{label}`");
    }
}

/// `fpz dic synth --from-run` renders a particle run's states: every pixel moves with the
/// disk its material point lies on. DIC of the rendered images (no noise) recovers the rigid
/// halves' field of each state at grid points clear of the crack, to the accuracy of DIC itself
/// (0.01 px; a 31 px subset averages the disks' piecewise-constant translations, whose mean is
/// the affine field at the subset's centre to first order). Two states rendered in one call
/// share the reference image.
#[test]
fn synthetic_images_of_a_particle_run_show_its_displacement() {
    let run = bpm_run("synth_run", u);
    let (m, w) = (0.05, 300usize);
    let centre = [0.0, 20.0];
    let run_fpz = |args: &[&str]| {
        let o = std::process::Command::new(env!("CARGO_BIN_EXE_fpz"))
            .current_dir(&run)
            .args(args)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    };
    let (mm, ws) = (m.to_string(), w.to_string());
    run_fpz(&[
        "dic",
        "synth",
        "--from-run",
        ".",
        "--step",
        "0.9pre,peak",
        "--mm-per-px",
        &mm,
        "--centre-mm",
        "0,20",
        "--width",
        &ws,
        "--height",
        &ws,
        "--ref",
        "r.png",
        "--cur",
        "pre.png,peak.png",
    ]);
    // The model position of pixel (0, 0)'s centre.
    let half = 0.5 * (w as f64 - 1.0) * m;
    let origin = format!("{},{}", centre[0] - half, centre[1] + half);
    // 0.9pre is the run's step 2 (k = 1), the peak its step 3 (k = 2).
    for (image, k) in [("pre", 1), ("peak", 2)] {
        let (cur, csv) = (format!("{image}.png"), format!("{image}.csv"));
        run_fpz(&[
            "dic",
            "r.png",
            &cur,
            "--subset",
            "31",
            "--step",
            "20",
            "--mm-per-px",
            &mm,
            "--origin-mm",
            &origin,
            "-o",
            &csv,
        ]);
        let text = std::fs::read_to_string(run.join(&csv)).unwrap();
        let mut lines = text.lines();
        let header: Vec<&str> = lines.next().unwrap().split(',').collect();
        let col = |n: &str| header.iter().position(|h| *h == n).unwrap();
        let (ix, iy, iu, iv, is) = (
            col("x_mm"),
            col("y_mm"),
            col("u_mm"),
            col("v_mm"),
            col("status"),
        );
        let mut checked = 0;
        for l in lines {
            let f: Vec<&str> = l.split(',').collect();
            let n = |i: usize| f[i].parse::<f64>().unwrap();
            let (x, y) = (n(ix), n(iy));
            if f[is] != "ok" || x.abs() < 1.5 {
                continue;
            }
            let e = u(k, [x, y]);
            let (du, dv) = ((n(iu) - e[0]) / m, (n(iv) - e[1]) / m);
            assert!(
                du.abs() < 0.01 && dv.abs() < 0.01,
                "{image} ({x}, {y}): DIC ({}, {}) vs {e:?}: error ({du}, {dv}) px",
                n(iu),
                n(iv)
            );
            checked += 1;
        }
        assert!(checked >= 100, "{image}: {checked} points");
    }
}
