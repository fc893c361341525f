//! TEST GOAL
//!   `fpz study`: (1) the Richardson extrapolation recovers the order and the limit of
//!   synthetic sequences f(h) = f∞ + C h^p (equal and unequal refinement ratios) and falls
//!   back to the finest value when the order is outside (0.5, 4) or the differences change
//!   sign; (2) the post-peak curve RMS and the Pareto front on synthetic data with known
//!   answers; (3) a study of real CN5-1 runs (QM6, Lobatto, scene step) on h_min = 4, 2, 1 mm
//!   gives a peak-load error that decreases with refinement; (4) `--emit-jobs`, running the
//!   emitted commands with sh, and `--merge` reproduce the direct study's table (every column
//!   but the timings, memory and Pareto flags, which depend on the machine's load);
//!   (5) bad input exits 2 and writes nothing.
//!
//! SETUP
//!   The built-in CN5-1 scene (Berea sandstone, linear softening f_t = 2 MPa, G_F = 52 N/m,
//!   CMOD control to 20 % post-peak) edited by the study: h_min = 4, 2, 1 mm (≤ 7 k dofs,
//!   each run < 1 s). The binary is CARGO_BIN_EXE_fpz, each test in its own temp directory.
//!
//! REFERENCES
//!   Richardson, L. F. (1911), Phil. Trans. R. Soc. A 210; Roache, P. J. (1998),
//!   "Verification and Validation in Computational Science and Engineering", ch. 5 (observed
//!   order from three grids, p = ln((f₁−f₂)/(f₂−f₃)) / ln r). Synthetic values are exact:
//!   f = 10 + 3 h² on h = 0.8, 0.4, 0.2 → p = 2, f∞ = 10. Curve RMS of a curve shifted by a
//!   constant d is |d| (RMS of a constant). The Pareto front of a hand-made point set is
//!   read off by eye (listed in the test). Convergence of the peak load under h-refinement
//!   with a consistent (QM6, Lobatto) discretisation: the cohesive crack's peak load is
//!   mesh-objective (Hillerborg et al. 1976), so the error against the converged value falls.

use fpz::study::metrics::curve_rms;
use fpz::study::pareto::front;
use fpz::study::recommend::parse_target;
use fpz::study::richardson::extrapolate;
use std::path::Path;
use std::process::{Command, Output};

mod common;
use common::scratch::scratch_dir;

const FPZ: &str = env!("CARGO_BIN_EXE_fpz");

fn fpz(cwd: &Path, args: &[&str]) -> Output {
    let o = Command::new(FPZ)
        .args(args)
        .current_dir(cwd)
        .output()
        .expect("fpz runs");
    o
}

fn ok(o: &Output) {
    assert!(
        o.status.success(),
        "fpz failed: {}\n{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
}

#[test]
fn richardson_recovers_order_and_limit_of_synthetic_sequences() {
    // Equal ratio r = 2: f = 10 + 3 h², h = 0.8, 0.4, 0.2 (plus a coarser point, ignored).
    let f = |h: f64| 10.0 + 3.0 * h * h;
    let pts: Vec<(f64, f64)> = [1.6, 0.8, 0.4, 0.2].iter().map(|&h| (h, f(h))).collect();
    let e = extrapolate(&pts).unwrap();
    assert_eq!(e.method, "richardson");
    assert!((e.order.unwrap() - 2.0).abs() < 1e-9, "{e:?}");
    assert!((e.value - 10.0).abs() < 1e-9, "{e:?}");
    // Unequal ratios: f = −4 + 0.7 h^1.5 on h = 1, 0.6, 0.25 (bisection branch).
    let g = |h: f64| -4.0 + 0.7 * h.powf(1.5);
    let pts: Vec<(f64, f64)> = [0.25, 1.0, 0.6].iter().map(|&h| (h, g(h))).collect();
    let e = extrapolate(&pts).unwrap();
    assert!((e.order.unwrap() - 1.5).abs() < 1e-8, "{e:?}");
    assert!((e.value + 4.0).abs() < 1e-8, "{e:?}");
    // Order 5 is outside (0.5, 4): the finest value, the order still reported.
    let k = |h: f64| 1.0 + h.powi(5);
    let pts: Vec<(f64, f64)> = [0.8, 0.4, 0.2].iter().map(|&h| (h, k(h))).collect();
    let e = extrapolate(&pts).unwrap();
    assert_eq!(e.value, k(0.2));
    assert!((e.order.unwrap() - 5.0).abs() < 1e-9);
    assert!(e.method.starts_with("finest run"), "{e:?}");
    // Oscillating differences: no order, the finest value.
    let e = extrapolate(&[(4.0, 1.0), (2.0, 2.0), (1.0, 1.5)]).unwrap();
    assert_eq!((e.value, e.order), (1.5, None));
    // Two sizes: the finest value.
    let e = extrapolate(&[(2.0, 3.0), (1.0, 2.0)]).unwrap();
    assert_eq!((e.value, e.order), (2.0, None));
}

#[test]
fn curve_rms_pareto_front_and_target_on_known_data() {
    // Reference P = 1000 (1 − c) on c ∈ [0, 1], peak (0, 1000); the run is shifted by +5 N
    // and sampled on other CMOD values (exact under linear interpolation).
    let reference: Vec<(f64, f64)> = (0..=10)
        .map(|i| (0.1 * i as f64, 1000.0 * (1.0 - 0.1 * i as f64)))
        .collect();
    let run: Vec<(f64, f64)> = (0..=7)
        .map(|i| {
            let c = i as f64 / 7.0 * 0.9;
            (c, 1000.0 * (1.0 - c) + 5.0)
        })
        .collect();
    let r = curve_rms(&run, &reference, (0.0, 1000.0)).unwrap();
    assert!((r - 5e-3).abs() < 1e-12, "{r}");
    // (time, error): 0 and 2 and 4 are on the front; 1 is dominated by 0, 3 by 2, 5 is NaN.
    let pts = [
        (1.0, 0.1),
        (2.0, 0.2),
        (3.0, 0.01),
        (4.0, 0.01),
        (10.0, 0.001),
        (0.5, f64::NAN),
    ];
    assert_eq!(front(&pts), vec![0, 2, 4]);
    assert_eq!(parse_target("1%").unwrap(), 0.01);
    assert_eq!(parse_target("0.005").unwrap(), 0.005);
    assert!(parse_target("150%").is_err() && parse_target("abc").is_err());
}

fn json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

#[test]
fn qm6_peak_load_error_decreases_with_refinement() {
    let d = scratch_dir("qm6");
    let o = fpz(
        &d,
        &[
            "study",
            "--series",
            "qm6-lobatto-s1",
            "--h",
            "4,2,1",
            "-o",
            "out",
        ],
    );
    ok(&o);
    let j = json(&d.join("out/study.json"));
    let runs = j["runs"].as_array().unwrap();
    let errs: Vec<(f64, f64)> = runs
        .iter()
        .map(|r| {
            (
                r["spec"]["h_min"].as_f64().unwrap(),
                r["peak_load_err"].as_f64().unwrap().abs(),
            )
        })
        .collect();
    assert_eq!(
        errs.iter().map(|e| e.0).collect::<Vec<_>>(),
        [4.0, 2.0, 1.0]
    );
    assert!(
        errs[0].1 > errs[1].1 && errs[1].1 > errs[2].1,
        "peak-load errors do not decrease: {errs:?}"
    );
    // Every run reports its own time and memory (child process), and the files exist.
    for r in runs {
        assert!(r["wall_s"].as_f64().unwrap() > 0.0);
        assert!(r["peak_mem_mb"].as_f64().unwrap() > 1.0);
        assert_eq!(r["solver"], "condensed");
    }
    for f in ["study.csv", "study.svg", "scenes/qm6-lobatto-s1-h1.toml"] {
        assert!(d.join("out").join(f).is_file(), "{f}");
    }
    let _ = std::fs::remove_dir_all(&d);
}

/// The CSV rows without the machine-dependent columns (wall_s, cpu_s, peak_mem_MB,
/// pareto_peak, pareto_curve).
fn stable_columns(csv: &str) -> Vec<String> {
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let skip = [
        "wall_s",
        "cpu_s",
        "peak_mem_MB",
        "pareto_peak",
        "pareto_curve",
    ];
    let keep: Vec<usize> = (0..header.len())
        .filter(|&i| !skip.contains(&header[i]))
        .collect();
    csv.lines()
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            keep.iter().map(|&i| f[i]).collect::<Vec<_>>().join(",")
        })
        .collect()
}

#[test]
fn emit_jobs_then_merge_reproduces_the_direct_table() {
    let d = scratch_dir("emit");
    let args = ["--series", "qm6-lobatto-s1,t3-lobatto-s1", "--h", "4,2"];
    let mut direct = vec!["study", "-o", "direct"];
    direct.extend(args);
    ok(&fpz(&d, &direct));
    let mut emit = vec!["study", "--emit-jobs", "sweep/jobs.txt"];
    emit.extend(args);
    ok(&fpz(&d, &emit));
    let jobs = std::fs::read_to_string(d.join("sweep/jobs.txt")).unwrap();
    assert_eq!(jobs.lines().count(), 4);
    // Self-contained: run each line from another directory.
    let elsewhere = scratch_dir("emit-elsewhere");
    for line in jobs.lines() {
        let o = Command::new("sh")
            .arg("-c")
            .arg(line)
            .current_dir(&elsewhere)
            .output()
            .unwrap();
        ok(&o);
    }
    ok(&fpz(
        &d,
        &["study", "--merge", "sweep/runs", "-o", "merged"],
    ));
    let a = std::fs::read_to_string(d.join("direct/study.csv")).unwrap();
    let b = std::fs::read_to_string(d.join("merged/study.csv")).unwrap();
    assert_eq!(stable_columns(&a), stable_columns(&b));
    assert_eq!(a.lines().count(), 5);
    let (ja, jb) = (
        json(&d.join("direct/study.json")),
        json(&d.join("merged/study.json")),
    );
    assert_eq!(ja["reference"], jb["reference"]);
    let _ = std::fs::remove_dir_all(&d);
    let _ = std::fs::remove_dir_all(&elsewhere);
}

#[test]
fn bad_input_exits_2_and_writes_nothing() {
    let d = scratch_dir("bad");
    std::fs::write(
        d.join("file_mesh.toml"),
        "thickness = 1.0\n[mesh.file]\npath = \"beam.msh\"\n[[material]]\ngroup = \"bulk\"\nE = 1000.0\nnu = 0.2\n",
    )
    .unwrap();
    std::fs::create_dir_all(d.join("empty")).unwrap();
    for args in [
        vec!["study", "file_mesh.toml", "-o", "o1"],
        vec!["study", "--target", "150%", "-o", "o2"],
        vec!["study", "--h", "2,-1", "-o", "o3"],
        vec!["study", "--series", "qm7-lobatto-s1", "-o", "o4"],
        vec!["study", "--merge", "empty", "-o", "o5"],
        vec!["study", "builtin:nope", "-o", "o6"],
    ] {
        let o = fpz(&d, &args);
        assert_eq!(
            o.status.code(),
            Some(2),
            "{args:?}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains("fpz: error:"), "{args:?}: {err}");
        let out = args[args.len() - 1];
        assert!(!d.join(out).exists(), "{args:?} wrote {out}");
    }
    let _ = std::fs::remove_dir_all(&d);
}
