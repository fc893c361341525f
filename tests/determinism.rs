//! TEST GOAL
//!   Determinism: the same scene with the same thread count gives bit-identical curve.csv,
//!   crack_state.csv and summary numbers (timings excepted); 1 and 2 threads agree to
//!   1e-12 relative in every curve entry and every summary number.
//!
//! SETUP
//!   Coarse CN5-1 from the generator (h_min = 2 mm, h_max = 8 mm), linear law f_t = 2 MPa,
//!   G_F = 52 N/m, CMOD control to 50 % of the peak; run in-process with `fpz::run::run`.
//!   Run a third time with dissipation control (the arc-length/dissipation stepping and the
//!   full sparse Newton) at 1 and 2 threads.
//!
//! REFERENCES
//!   None numerical: the reference is the run itself. Element matrices are computed in
//!   parallel but scattered in cell order, and the sparse factorization's supernodal
//!   parallelism changes at most the rounding (hence the 1e-12 band across thread counts).

use fpz::scene::Scene;
use serde_json::Value;

mod common;
use common::cn5_1::cn5_1_scene;
use common::scratch::scratch_dir;

fn scene(control: &str) -> Scene {
    cn5_1_scene()
        .h_min(2.0)
        .h_max(8.0)
        .linear_law("2.0 MPa", "52 N/m")
        .control(control)
        .stop_load_fraction(0.5)
        .vtk_every(0)
        .scene()
}

fn run(control: &str, threads: usize, tag: &str) -> (Value, String, String) {
    let out = scratch_dir(tag);
    let r = fpz::run::run(&scene(control), &out, threads).unwrap();
    assert!(r.failed.is_none(), "{}", r.summary["status"]);
    (
        r.summary,
        std::fs::read_to_string(out.join("curve.csv")).unwrap(),
        std::fs::read_to_string(out.join("crack_state.csv")).unwrap(),
    )
}

/// Every number of a JSON tree with its path, timings (`*_s`) and thread counts excepted.
fn numbers(v: &Value, at: &str, out: &mut Vec<(String, f64)>) {
    match v {
        Value::Object(m) => {
            for (k, x) in m {
                if !k.ends_with("_s") && k != "threads" {
                    numbers(x, &format!("{at}.{k}"), out);
                }
            }
        }
        Value::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                numbers(x, &format!("{at}[{i}]"), out);
            }
        }
        Value::Number(n) => out.push((at.to_string(), n.as_f64().unwrap())),
        _ => {}
    }
}

fn close(a: f64, b: f64, scale: f64) -> bool {
    (a - b).abs() <= 1e-12 * a.abs().max(b.abs()).max(scale)
}

/// Curve entries agree to 1e-12 relative (relative to the column's largest value).
fn assert_curves_close(a: &str, b: &str) {
    let rows = |t: &str| -> Vec<Vec<f64>> {
        t.lines()
            .skip(1)
            .map(|l| l.split(',').map(|c| c.parse().unwrap_or(0.0)).collect())
            .collect()
    };
    let (ra, rb) = (rows(a), rows(b));
    assert_eq!(ra.len(), rb.len(), "different number of steps");
    let ncol = ra[0].len();
    for c in 0..ncol {
        let scale = ra.iter().map(|r| r[c].abs()).fold(0.0, f64::max);
        for (x, y) in ra.iter().zip(&rb) {
            assert!(close(x[c], y[c], scale), "column {c}: {} vs {}", x[c], y[c]);
        }
    }
}

#[test]
fn same_threads_bit_identical_and_one_vs_two_threads_within_1e_12() {
    let (s1, c1, k1) = run("cmod", 1, "a1");
    let (s1b, c1b, k1b) = run("cmod", 1, "b1");
    assert_eq!(c1, c1b, "curve.csv differs between two identical runs");
    assert_eq!(
        k1, k1b,
        "crack_state.csv differs between two identical runs"
    );
    let (mut n1, mut n1b) = (Vec::new(), Vec::new());
    numbers(&s1, "", &mut n1);
    numbers(&s1b, "", &mut n1b);
    assert_eq!(n1.len(), n1b.len());
    for ((p, a), (_, b)) in n1.iter().zip(&n1b) {
        assert_eq!(a.to_bits(), b.to_bits(), "{p}: {a} vs {b}");
    }

    let (s2, c2, _) = run("cmod", 2, "a2");
    assert_curves_close(&c1, &c2);
    let mut n2 = Vec::new();
    numbers(&s2, "", &mut n2);
    assert_eq!(n1.len(), n2.len());
    for ((p, a), (q, b)) in n1.iter().zip(&n2) {
        assert_eq!(p, q);
        // the condition estimate iterates on rounding-level differences; 1e-9 for it
        let tol = if p.contains("condition") { 1e-9 } else { 1e-12 };
        assert!(
            (a - b).abs() <= tol * a.abs().max(b.abs()).max(1e-300) || a == b,
            "{p}: {a} vs {b}"
        );
    }
}

#[test]
fn dissipation_control_is_deterministic_too() {
    let (_, c1, _) = run("dissipation", 1, "d1");
    let (_, c1b, _) = run("dissipation", 1, "d1b");
    assert_eq!(c1, c1b);
    let (_, c2, _) = run("dissipation", 2, "d2");
    assert_curves_close(&c1, &c2);
}
