//! TEST GOAL
//!   The fast rows of the extremes matrix (issue 8): fpz either converges to the answer an
//!   independent source predicts or stops with a clean, named failure.
//!   * ν = 0.499 plane strain: plain Q4 locks (its radial displacement of a pressurised thick
//!     cylinder is far below Lamé's), the B-bar Q4 (`formulation = "q4bbar"`) does not; B-bar
//!     passes the patch test and keeps the rigid-body modes.
//!   * Penalty factor 1e1 … 1e6 on a coarse CN5-1 (Lobatto): the peak load changes by less
//!     than 0.5 % (the stiffer penalties converge to the rigid cohesive limit), and
//!     summary.json reports `solver.condition_estimate` growing ∝ the penalty.
//!   * Brittle end (l_ch = 0.01 H): CMOD control either traces the curve or stops with a
//!     message naming dissipation/arc-length control; load control stops at the peak with a
//!     message naming a control that can pass it.
//!   * Ductile end (l_ch = 100 H, dissipation control): the peak rises above the reference
//!     but stays below the rigid-plastic limit load of the ligament.
//!   * Tiny (1e-6 mm) and huge (0.05 mm ≈ 2 × the CMOD at peak) first CMOD steps reproduce the
//!     reference peak; a huge load step (λ = 10, 10 kN) is cut back until it converges and
//!     stops at the peak with a message naming a control that can pass it.
//!   * Geometry edge cases of the generator: zero-width notch (refused with a clear message),
//!     no notch (the crack starts at the bottom face), coarse centre-line elements (a warning
//!     with the numbers in summary.json `warnings`).
//!
//! SETUP
//!   Lamé: quarter annulus a = 10 ≤ r ≤ b = 20 mm, 16 (θ) × 8 (r) quads, symmetry supports
//!   u_y = 0 on θ = 0 and u_x = 0 on θ = 90°, pressure p = 1 MPa on the inner arc (consistent
//!   nodal forces on the chords), E = 1000 MPa, t = 1, plane strain; assembled densely here
//!   from `fpz::element::continuum::stiffness` so the element is the only thing under test.
//!   CN5-1: the generator with h_min = 2 mm, h_max = 8 mm (≈ 2 k dofs), linear law
//!   f_t = 2 MPa, G_F = 52 N/m, CMOD control, stop at 50 % of the peak (post-peak detail is
//!   not what these rows check).
//!
//! REFERENCES
//!   Lamé (plane strain, internal pressure p): u_r(r) = (1+ν) p a² / (E (b² − a²)) ·
//!   [(1 − 2ν) r + b²/r] (Timoshenko & Goodier, Theory of Elasticity, §28).
//!   Hughes, "Generalization of selective integration procedures to anisotropic and nonlinear
//!   media", IJNME 15 (1980): the B-bar method; Q4 volumetric locking.
//!   Penalty limit: with K_n → ∞ the intrinsic law tends to the rigid-plastic-free (initially
//!   rigid) one; the peak's sensitivity is O(E/(K_n h)) (Turon et al., EFM 74 (2007)), so
//!   K_n = 100 E/h and 1e6 E/h differ by ≲ 1 %·(1/100) relative — the 0.5 % band holds.
//!   Hillerborg: l_ch = E G_F / f_t².
//!   Rigid-plastic limit of the cohesive ligament (tractions ≤ f_t over the ligament depth
//!   d = H − a, compression concentrated at the top): M = f_t B d² / 2, P = 4 M / S
//!   = 2 f_t B d² / S (2933 N for CN5-1 notched, 3285 N un-notched) — an upper bound of every
//!   cohesive peak with that f_t.

use fpz::element::continuum::{point_results, stiffness, Formulation};
use fpz::material::elastic::{Elastic, Plane};
use fpz::scene::Scene;
use serde_json::Value;

mod common;
use common::cn5_1::{cn5_1_scene, Cn5_1Scene};
use common::scratch::scratch_dir;

// ---------------------------------------------------------------- Lamé thick cylinder

const A: f64 = 10.0;
const B_OUT: f64 = 20.0;
const P: f64 = 1.0;
const EM: f64 = 1000.0;
const NT: usize = 16;
const NR: usize = 8;

fn lame_ur(r: f64, nu: f64) -> f64 {
    (1.0 + nu) * P * A * A / (EM * (B_OUT * B_OUT - A * A))
        * ((1.0 - 2.0 * nu) * r + B_OUT * B_OUT / r)
}

/// Solves the quarter annulus with one formulation; returns the mean u_r on the inner arc.
fn cylinder_inner_ur(form: Formulation, nu: f64) -> f64 {
    let node = |i: usize, j: usize| j * (NR + 1) + i; // i radial, j angular
    let nn = (NR + 1) * (NT + 1);
    let mut x = vec![[0.0; 2]; nn];
    for j in 0..=NT {
        let th = std::f64::consts::FRAC_PI_2 * j as f64 / NT as f64;
        for i in 0..=NR {
            let r = A + (B_OUT - A) * i as f64 / NR as f64;
            x[node(i, j)] = [r * th.cos(), r * th.sin()];
        }
    }
    let n = 2 * nn;
    let mut k = vec![0.0; n * n];
    let mat = Elastic::new(EM, nu, Plane::Strain).unwrap();
    for j in 0..NT {
        for i in 0..NR {
            // counter-clockwise in (r, θ), hence in (x, y)
            let c = [
                node(i, j),
                node(i + 1, j),
                node(i + 1, j + 1),
                node(i, j + 1),
            ];
            let coords: Vec<[f64; 2]> = c.iter().map(|&m| x[m]).collect();
            let ke = stiffness(form, &coords, &mat, 1.0).unwrap();
            for a in 0..8 {
                for b in 0..8 {
                    k[(2 * c[a / 2] + a % 2) * n + 2 * c[b / 2] + b % 2] += ke.get(a, b);
                }
            }
        }
    }
    // Pressure on the inner chords: p ℓ n̂, n̂ the chord normal pointing into the material.
    let mut f = vec![0.0; n];
    for j in 0..NT {
        let (p0, p1) = (x[node(0, j)], x[node(0, j + 1)]);
        let (dx, dy) = (p1[0] - p0[0], p1[1] - p0[1]);
        // chord runs counter-clockwise; (dy, −dx) points away from the centre
        for m in [node(0, j), node(0, j + 1)] {
            f[2 * m] += 0.5 * P * dy;
            f[2 * m + 1] += 0.5 * P * -dx;
        }
    }
    let mut fixed = Vec::new();
    for i in 0..=NR {
        fixed.push(2 * node(i, 0) + 1); // θ = 0: u_y = 0
        fixed.push(2 * node(i, NT)); // θ = 90°: u_x = 0
    }
    for &d in &fixed {
        for m in 0..n {
            k[d * n + m] = 0.0;
            k[m * n + d] = 0.0;
        }
        k[d * n + d] = 1.0;
        f[d] = 0.0;
    }
    let u = dense_solve(k, f, n);
    let ur: f64 = (0..=NT)
        .map(|j| {
            let p = x[node(0, j)];
            (u[2 * node(0, j)] * p[0] + u[2 * node(0, j) + 1] * p[1]) / A
        })
        .sum();
    ur / (NT + 1) as f64
}

/// Gaussian elimination with partial pivoting (n ≈ 300).
fn dense_solve(mut k: Vec<f64>, mut f: Vec<f64>, n: usize) -> Vec<f64> {
    for c in 0..n {
        let p = (c..n)
            .max_by(|&a, &b| k[a * n + c].abs().total_cmp(&k[b * n + c].abs()))
            .unwrap();
        if p != c {
            for m in 0..n {
                k.swap(c * n + m, p * n + m);
            }
            f.swap(c, p);
        }
        for r in c + 1..n {
            let l = k[r * n + c] / k[c * n + c];
            if l != 0.0 {
                for m in c..n {
                    k[r * n + m] -= l * k[c * n + m];
                }
                f[r] -= l * f[c];
            }
        }
    }
    let mut u = vec![0.0; n];
    for r in (0..n).rev() {
        let s: f64 = (r + 1..n).map(|m| k[r * n + m] * u[m]).sum();
        u[r] = (f[r] - s) / k[r * n + r];
    }
    u
}

#[test]
fn plain_q4_locks_at_nu_0499_and_bbar_does_not() {
    let exact = lame_ur(A, 0.499);
    let q4 = cylinder_inner_ur(Formulation::Q4, 0.499);
    let bbar = cylinder_inner_ur(Formulation::Q4bbar, 0.499);
    let (e_q4, e_bbar) = ((q4 - exact) / exact, (bbar - exact) / exact);
    eprintln!(
        "Lamé u_r(a) = {exact:.6e}; Q4 {q4:.6e} ({e_q4:+.3e}); B-bar {bbar:.6e} ({e_bbar:+.3e})"
    );
    assert!(
        e_q4 < -0.10,
        "plain Q4 should lock (u_r too small by > 10 %), error {e_q4:.3e}"
    );
    assert!(e_bbar.abs() < 0.01, "B-bar Q4 error {e_bbar:.3e} ≥ 1 %");
    // At a compressible ν both are accurate: the B-bar change is only for the incompressible limit.
    for form in [Formulation::Q4, Formulation::Q4bbar] {
        let e = (cylinder_inner_ur(form, 0.25) - lame_ur(A, 0.25)) / lame_ur(A, 0.25);
        assert!(e.abs() < 0.01, "{form:?} at ν = 0.25: error {e:.3e}");
    }
}

#[test]
fn bbar_passes_the_patch_test_and_keeps_rigid_body_modes() {
    // A distorted quad; a linear field u = (a0 + a1 x + a2 y, b0 + b1 x + b2 y).
    let coords = [[0.1, -0.2], [2.3, 0.1], [2.0, 1.9], [-0.3, 1.4]];
    let mat = Elastic::new(EM, 0.499, Plane::Strain).unwrap();
    let (a, b) = ([0.01, 2e-3, -1e-3], [-0.02, 5e-4, 3e-3]);
    let ue: Vec<f64> = coords
        .iter()
        .flat_map(|p| {
            [
                a[0] + a[1] * p[0] + a[2] * p[1],
                b[0] + b[1] * p[0] + b[2] * p[1],
            ]
        })
        .collect();
    let exact = [a[1], b[2], a[2] + b[1]];
    for pt in point_results(Formulation::Q4bbar, &coords, &ue, &mat).unwrap() {
        for (got, want) in pt.strain.iter().zip(exact) {
            assert!((got - want).abs() < 1e-14, "{:?}", pt.strain);
        }
    }
    let k = stiffness(Formulation::Q4bbar, &coords, &mat, 2.0).unwrap();
    let kmax = k.k.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    // rigid modes: two translations and the rotation (−y, x)
    let modes: [Vec<f64>; 3] = [
        coords.iter().flat_map(|_| [1.0, 0.0]).collect(),
        coords.iter().flat_map(|_| [0.0, 1.0]).collect(),
        coords.iter().flat_map(|p| [-p[1], p[0]]).collect(),
    ];
    for m in &modes {
        for r in 0..8 {
            let s: f64 = (0..8).map(|c| k.get(r, c) * m[c]).sum();
            assert!(s.abs() < 1e-12 * kmax, "rigid mode force {s}");
        }
    }
    for r in 0..8 {
        for c in 0..8 {
            assert_eq!(k.get(r, c), k.get(c, r));
        }
    }
    // An inverted cell is refused with the plain Q4's message.
    let cw = [coords[0], coords[3], coords[2], coords[1]];
    let e = stiffness(Formulation::Q4bbar, &cw, &mat, 1.0).unwrap_err();
    assert!(e.contains("negative Jacobian"), "{e}");
}

// ---------------------------------------------------------------- CN5-1 rows

const H: f64 = 62.46;
const E_ROCK: f64 = 7000.0;
const FT: f64 = 2.0;

/// The coarse CN5-1 scene of SETUP (law values in MPa and N/mm) without step sizes.
fn cn5_1_unstepped() -> Cn5_1Scene {
    cn5_1_scene()
        .h_min(2.0)
        .h_max(8.0)
        .notch(3.44, 2.0)
        .linear_law("2.0 MPa", "0.052 N/mm")
        .penalty_factor(100.0)
        .control("cmod")
        .stop_load_fraction(0.5)
        .vtk_every(0)
}

/// The coarse CN5-1 scene with CMOD steps 0.001 mm (first) to 0.004 mm (largest).
fn cn5_1() -> Cn5_1Scene {
    cn5_1_unstepped().step(0.001).max_step(0.004)
}

fn solve(tag: &str, scene: &Scene) -> fpz::run::RunOutcome {
    let out = scratch_dir(tag);
    fpz::run::run(scene, &out, 1).unwrap()
}

fn peak(v: &Value) -> f64 {
    v["peak"]["load_N"].as_f64().unwrap()
}

/// G_F (N/mm, as scene text) for a characteristic length l_ch = E G_F / f_t².
fn gf_for(lch: f64) -> String {
    format!("{} N/mm", lch * FT * FT / E_ROCK)
}

#[test]
fn penalty_1e1_to_1e6_peak_within_half_a_percent_and_condition_reported() {
    let mut rows = Vec::new();
    for pf in ["1e1", "1e2", "1e4", "1e6"] {
        let r = solve(
            &format!("penalty_{pf}"),
            &cn5_1().penalty_factor(pf.parse().unwrap()).scene(),
        );
        assert!(r.failed.is_none(), "penalty {pf}: {}", r.summary["status"]);
        let kappa = r.summary["solver"]["condition_estimate"].as_f64().unwrap();
        rows.push((pf.parse::<f64>().unwrap(), peak(&r.summary), kappa));
    }
    eprintln!("penalty factor, peak N, condition estimate: {rows:?}");
    let stiff = rows.last().unwrap().1;
    for &(pf, p, _) in &rows {
        assert!(
            ((p - stiff) / stiff).abs() < 0.005,
            "penalty {pf}: peak {p} vs {stiff}"
        );
    }
    // The penalty dominates the top of the spectrum: κ ∝ K_n once K_n h ≫ E.
    let ratio = rows[3].2 / rows[1].2;
    assert!((1e3..1e5).contains(&ratio), "κ(1e6)/κ(1e2) = {ratio:e}");
}

#[test]
fn brittle_end_cmod_and_load_control_name_the_control_that_can() {
    let brittle = gf_for(0.01 * H);
    for control in ["cmod", "load"] {
        let mut scene = cn5_1().linear_law("2.0 MPa", &brittle).control(control);
        if control == "load" {
            scene = scene.step(0.1).max_step(0.2);
        }
        let r = solve(&format!("brittle_{control}"), &scene.scene());
        let status = r.summary["status"].as_str().unwrap().to_string();
        eprintln!("brittle {control}: {status}");
        match &r.failed {
            None => assert!(status.starts_with("completed"), "{status}"),
            Some(why) => assert!(
                why.contains("\"dissipation\"") && why.contains("\"arc_length\""),
                "{control}: the failure must name the controls that can trace it: {why}"
            ),
        }
        if control == "load" {
            assert!(r.failed.is_some(), "load control cannot pass the peak");
        }
        // The brittle process zone is far below one 2 mm cell: the under-resolution warning.
        let w = r.summary["warnings"].as_array().unwrap();
        assert!(
            w.iter()
                .any(|w| w.as_str().unwrap().contains("under-resolved")),
            "{w:?}"
        );
    }
}

#[test]
fn ductile_end_stays_below_the_plastic_limit() {
    let d = H - 3.44;
    let limit = 2.0 * FT * 30.9 * d * d / 146.8;
    let reference = peak(&solve("ductile_ref", &cn5_1().scene()).summary);
    let r = solve(
        "ductile",
        &cn5_1_unstepped()
            .linear_law("2.0 MPa", &gf_for(100.0 * H))
            .control("dissipation")
            .scene(),
    );
    assert!(r.failed.is_none(), "{}", r.summary["status"]);
    let p = peak(&r.summary);
    eprintln!(
        "l_ch = 100 H: peak {p:.1} N, reference {reference:.1} N, plastic limit {limit:.1} N"
    );
    assert!(p > reference * 1.3 && p < limit, "peak {p}");
}

#[test]
fn tiny_and_huge_first_steps_recover_the_reference_peak() {
    let reference = peak(&solve("steps_ref", &cn5_1().scene()).summary);
    for (tag, step) in [("tiny", 1e-6), ("huge", 0.05)] {
        let r = solve(tag, &cn5_1().step(step).scene());
        assert!(r.failed.is_none(), "{tag}: {}", r.summary["status"]);
        let p = peak(&r.summary);
        assert!(
            ((p - reference) / reference).abs() < 0.005,
            "{tag}: {p} vs {reference}"
        );
    }
    // Load control, λ = 10 (10 kN ≈ 7 × the peak) at once: Newton fails, the step is halved
    // until it converges, the peak is reached and the stop names the controls that can go on.
    let r = solve(
        "huge_load",
        &cn5_1().control("load").step(10.0).max_step(20.0).scene(),
    );
    let why = r.failed.expect("load control stops at the peak");
    assert!(r.summary["solver"]["cutbacks"].as_u64().unwrap() > 3);
    assert!(
        why.contains("\"cmod\"") && why.contains("\"dissipation\""),
        "{why}"
    );
    let p = peak(&r.summary);
    assert!(
        ((p - reference) / reference).abs() < 0.01,
        "load control peak {p} vs {reference}"
    );
}

#[test]
fn notch_edge_cases() {
    // zero-width notch: refused before anything is built
    let s = cn5_1().notch(3.44, 0.0).scene();
    let e = fpz::model::Model::build(&s, 1).err().expect("refused");
    assert_eq!(e.exit_code(), 2);
    assert!(e.to_string().contains("zero-width notch"), "{e}");
    // no notch: the crack starts at the bottom face; the peak rises above the notched one and
    // stays below the un-notched plastic limit 2 f_t B H² / S.
    let notched = peak(&solve("notched", &cn5_1().scene()).summary);
    let r = solve("no_notch", &cn5_1().notch(0.0, 2.0).scene());
    assert!(r.failed.is_none(), "{}", r.summary["status"]);
    let p = peak(&r.summary);
    let limit = 2.0 * FT * 30.9 * H * H / 146.8;
    assert!(
        p > notched && p < limit,
        "no notch {p}, notched {notched}, limit {limit}"
    );
    // the interface runs the full height: its cells cover y = 0 … H
    let h = r.summary["mesh"]["interface_h_mm"].as_f64().unwrap();
    let n = r.summary["mesh"]["interface_cells"].as_u64().unwrap() as f64;
    assert!((n * h - H).abs() < 1e-9, "interface length {}", n * h);
}

/// Cells of aspect ratio 1:50 right next to the ligament: with h_min = 0.5 mm rows, the first
/// graded column beyond the notch width grows by 50× to 25 mm (growth = 50, h_max = 25). The
/// run converges through the peak and the peak stays within 1 % of the well-shaped reference
/// mesh (growth 1.15, h_max = 4 — its own converged value, independent of the stretched mesh).
#[test]
fn aspect_ratio_1_to_50_next_to_the_ligament() {
    let fine = cn5_1().h_min(0.5);
    let reference = solve("aspect_ref", &fine.clone().h_max(4.0).growth(1.15).scene());
    let stretched = solve("aspect_50", &fine.h_max(25.0).growth(50.0).scene());
    assert!(reference.failed.is_none() && stretched.failed.is_none());
    let (p0, p1) = (peak(&reference.summary), peak(&stretched.summary));
    assert!(
        (p1 - p0).abs() <= 0.01 * p0,
        "reference {p0} N, 1:50 cells {p1} N"
    );
}
