//! TEST GOAL
//!   The CN5-1 fracture run (notched Berea sandstone beam, 3PB, cohesive crack along the
//!   ligament) on a coarse mesh: energy balance at every converged step, total dissipation
//!   bounded by the fracture energy of the ligament and by the traction-free length, peak
//!   load insensitive to the penalty over two decades (Lobatto), the Gauss-rule traction
//!   oscillation at a very high penalty (absent with Lobatto), and a CMOD-controlled run that
//!   passes the peak with a consistent crack-state report.
//!
//! MESH
//!   The built-in generator (`[mesh.beam]`) with CN5-1 geometry (H = 62.46, S = 146.8,
//!   L = 160, a = 3.44, notch width 2, B = 30.9 mm), coarse: h_min = 2, h_max = 8, growth 1.3,
//!   Q4 cells with the QM6 formulation, interface along `ligament` (H − a = 59.02 mm).
//!
//! BCs
//!   Pin at `support_left` (x = y = 0), roller at `support_right` (y = 0), reference load
//!   fy = −1000 N on `load` (0, H). E = 7 GPa, ν = 0.25, plane stress. Law: linear softening
//!   f_t = 3 MPa, G_F = 60 N/m = 0.06 N/mm (δ_c = 0.04 mm), default penalty K_n = pf · E / h.
//!   CMOD control.
//!
//! REFERENCES
//!   * Clapeyron: at equilibrium the recoverable energy (bulk ½uᵀKu plus the interface's
//!     secant energy ½ t·δ) equals ½ P v (P the load, v the load-point deflection, supports
//!     fixed). So W = ½ P v + D along the path, with W = ∫ P dv by the trapezoid rule on
//!     curve.csv (an O(Δ²) quadrature, hence the 1 % band) — no fpz energy enters that check.
//!   * Dissipation per unit area of the linear law with secant unloading:
//!     D(κ) = Φ(κ) − ½ σ(κ) κ, Φ the area under the triangle law; D = G_F once κ ≥ δ_c
//!     (Hillerborg et al. 1976; the law's docs in src/cohesive/common.rs).
//!     Hence G_F B ℓ_free ≤ D ≤ G_F B (H − a), ℓ_free the traction-free length.
//!   * Penalty insensitivity of intrinsic laws once K_n ≫ E/h (Turon et al. 2007) — the
//!     interface compliance f_t/K_n is ≤ 2e-3 δ_c for pf ≥ 10 here.
//!   * Schellekens & de Borst (1993), IJNME 36: Gauss integration of interface elements with a
//!     stiff penalty gives spurious traction oscillations; Newton–Cotes/Lobatto does not.

use fpz::cohesive::CohesiveLaw;
use fpz::element::interface_cell::{evaluate, integration_points};
use fpz::model::Model;
use fpz::scene::Scene;
use fpz::solver::newton::State;
use fpz::solver::path::{self, StepRecord};
use std::path::Path;

mod common;
use common::cn5_1::{cn5_1_scene, Cn5_1Scene};
use common::scratch::scratch_dir;

const GF: f64 = 0.06;
const B: f64 = 30.9;
const H: f64 = 62.46;
const A_NOTCH: f64 = 3.44;

/// The coarse CN5-1 fracture scene of these tests (see MESH, BCs); the steps are the caller's.
fn scene(integration: &str, penalty_factor: f64) -> Cn5_1Scene {
    cn5_1_scene()
        .title("CN5-1 coarse")
        .h_min(2.0)
        .h_max(8.0)
        .growth(1.3)
        .kind("q4")
        .formulation("qm6")
        .linear_law("3.0 MPa", "60 N/m")
        .integration(integration)
        .penalty_factor(penalty_factor)
        .control("cmod")
        .vtk_every(0)
}

/// Rows of curve.csv: (step, load N, cmod mm, deflection mm, W N·mm, D N·mm).
fn read_curve(out: &Path) -> Vec<(usize, f64, f64, f64, f64, f64)> {
    let text = std::fs::read_to_string(out.join("curve.csv")).unwrap();
    text.lines()
        .skip(1)
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            let x = |k: usize| f[k].parse::<f64>().unwrap();
            (
                f[0].parse().unwrap(),
                x(1),
                x(2),
                x(3),
                1e3 * x(4),
                1e3 * x(5),
            )
        })
        .collect()
}

/// Run the path directly, keeping every record and the states at the peak and at the end.
fn solve(scene: &Scene) -> (Model, Vec<StepRecord>, State, State, String) {
    let model = Model::build(scene, 2).unwrap();
    let mut recs: Vec<StepRecord> = Vec::new();
    let mut peak: Option<State> = None;
    let mut last: Option<State> = None;
    let mut best = -1.0f64;
    let stats = path::run(&model, &scene.analysis, 2, |r, s| {
        if r.lambda.abs() > best {
            best = r.lambda.abs();
            peak = Some(s.clone());
        }
        recs.push(r.clone());
        last = Some(s.clone());
        Ok(())
    })
    .unwrap();
    let status = format!("{:?}", stats.status);
    (model, recs, peak.unwrap(), last.unwrap(), status)
}

/// Dissipation per unit area of the linear law at κ (independent closed form).
fn d_linear(law: &dyn CohesiveLaw, kappa: f64) -> f64 {
    let (ft, kn, dc) = (
        law.strength(),
        law.normal_stiffness(),
        law.critical_opening(),
    );
    let d0 = ft / kn;
    if kappa <= d0 {
        0.0
    } else if kappa >= dc {
        law.fracture_energy()
    } else {
        let s = ft * (dc - kappa) / (dc - d0);
        let phi = 0.5 * ft * d0 + 0.5 * (ft + s) * (kappa - d0);
        phi - 0.5 * s * kappa
    }
}

/// CMOD control to 2 % of the peak: W = ½ P v + D at every step (1 %), the summary's end
/// energies agree with Clapeyron and the trapezoid, and the peak/crack state are consistent.
#[test]
fn cmod_run_energy_balance_and_crack_state() {
    let t = std::time::Instant::now();
    let sc = scene("lobatto", 100.0)
        .step(0.002)
        .stop_load_fraction(0.02)
        .scene();
    let out = scratch_dir("cmod");
    let outcome = fpz::run::run(&sc, &out, 2).unwrap();
    let s = &outcome.summary;
    eprintln!(
        "cmod run: {:.1} s, status {}",
        t.elapsed().as_secs_f64(),
        s["status"]
    );
    assert!(outcome.failed.is_none(), "{:?}", outcome.failed);
    let c = read_curve(&out);
    let mut w = 0.0;
    let mut worst = 0.0f64;
    for k in 1..c.len() {
        let (p0, v0) = (c[k - 1].1.abs(), c[k - 1].3);
        let (p1, v1) = (c[k].1.abs(), c[k].3);
        w += 0.5 * (p0 + p1) * (v1 - v0);
        let (w_fpz, d) = (c[k].4, c[k].5);
        // fpz's own work column is the same trapezoid (q·u = P v here).
        assert!(
            (w - w_fpz).abs() <= 1e-6 * w.max(1e-9),
            "step {k}: W {w} vs {w_fpz}"
        );
        // D ≤ W (W by the trapezoid rule, which underestimates a concave curve: 1 % band).
        assert!(d <= w * (1.0 + 1e-2), "step {k}: D {d} > W {w}");
        let imbalance = (w - 0.5 * p1 * v1 - d).abs() / w;
        worst = worst.max(imbalance);
    }
    eprintln!(
        "cmod run: {} steps, max |W − ½Pv − D| / W = {worst:.3e}",
        c.len() - 1
    );
    assert!(worst < 1e-2, "energy balance off by {worst:.3e} of W");
    // Summary end values against the same independent quantities.
    let last = c.last().unwrap();
    let e = &s["energy"];
    let el = 1e3 * e["elastic_J"].as_f64().unwrap();
    let clap = 0.5 * last.1.abs() * last.3;
    assert!((el - clap).abs() <= 1e-6 * w, "elastic {el} vs ½Pv {clap}");
    assert!((1e3 * e["external_work_J"].as_f64().unwrap() - w).abs() <= 1e-6 * w);
    // Peak passed, load down to < 20 % of the peak.
    let pk = &s["peak"];
    let step = pk["step"].as_u64().unwrap() as usize;
    let p_peak = pk["load_N"].as_f64().unwrap();
    eprintln!(
        "cmod run: peak {p_peak:.1} N at step {step} (CMOD {}), tip {} mm, free {} mm",
        pk["cmod_mm"], pk["crack_tip_mm"], pk["traction_free_length_mm"]
    );
    assert!(step > 0 && step < last.0, "peak step {step} of {}", last.0);
    assert!((c[step].1.abs() - p_peak).abs() <= 1e-6 * p_peak);
    // curve.csv carries 10 significant digits, the summary full precision.
    assert!(c.iter().all(|r| r.1.abs() <= p_peak * (1.0 + 1e-8)));
    assert!(last.1.abs() < 0.2 * p_peak);
    assert_eq!(
        pk["cohesionless_crack"].as_bool().unwrap(),
        pk["traction_free_length_mm"].as_f64().unwrap() > 0.0
    );
}

/// At 2 % of the peak: D (recomputed from the κ of every point) equals fpz's D, and
/// G_F B ℓ_free ≤ D ≤ G_F B (H − a).
#[test]
fn final_dissipation_is_bounded_by_the_ligament_fracture_energy() {
    let t = std::time::Instant::now();
    let sc = scene("lobatto", 100.0)
        .step(0.002)
        .stop_load_fraction(0.02)
        .scene();
    let (model, recs, _, last, status) = solve(&sc);
    let law = model.law.as_deref().unwrap();
    let pts = integration_points(model.rule);
    let (mut d, mut free, mut pz, mut lig) = (0.0, 0.0, 0.0, 0.0);
    for (i, ic) in model.interfaces.iter().enumerate() {
        lig += ic.geometry.length;
        for (k, &(_, wq)) in pts.iter().enumerate() {
            let kappa = last.history[i][k].kappa;
            let da = wq * 0.5 * ic.geometry.length * model.thickness;
            d += da * d_linear(law, kappa);
            if kappa >= law.critical_opening() {
                free += wq * 0.5 * ic.geometry.length;
            } else if kappa > law.strength() / law.normal_stiffness() {
                pz += wq * 0.5 * ic.geometry.length;
            }
        }
    }
    let d_fpz = recs.last().unwrap().dissipated;
    let g_lig = GF * B * (H - A_NOTCH);
    eprintln!(
        "final: {:.1} s, {status}, {} steps; ligament {lig:.3} mm, free {free:.2} mm, process zone {pz:.2} mm; D = {d:.3} N·mm (fpz {d_fpz:.3}), D/(G_F B (H−a)) = {:.3}, ℓ_free/(H−a) = {:.3}",
        t.elapsed().as_secs_f64(),
        recs.len() - 1,
        d / g_lig,
        free / (H - A_NOTCH)
    );
    assert!((lig - (H - A_NOTCH)).abs() < 1e-9 * H);
    assert!((d - d_fpz).abs() <= 1e-9 * d, "D {d} vs fpz {d_fpz}");
    assert!(d <= g_lig * (1.0 + 1e-12));
    assert!(d >= GF * B * free * (1.0 - 1e-12));
    assert!(d <= GF * B * (free + pz) * (1.0 + 1e-12));
    // At 2 % of the peak most of the ligament is traction-free.
    assert!(free > 0.5 * (H - A_NOTCH), "ℓ_free = {free}");
}

fn peak_load(integration: &str, pf: f64) -> (f64, Model, State) {
    let sc = scene(integration, pf)
        .step(0.0005)
        .max_step(0.001)
        .stop_load_fraction(0.9)
        .scene();
    let (model, recs, peak, _, status) = solve(&sc);
    let p = recs.iter().map(|r| r.lambda.abs()).fold(0.0, f64::max) * 1000.0;
    eprintln!(
        "{integration} pf = {pf}: peak {p:.2} N ({} steps, {status})",
        recs.len() - 1
    );
    (p, model, peak)
}

/// Peak load with pf = 10, 100, 1000 (Lobatto) within 0.5 %.
#[test]
fn peak_load_is_insensitive_to_the_penalty() {
    let t = std::time::Instant::now();
    let p: Vec<f64> = [10.0, 100.0, 1000.0]
        .iter()
        .map(|&pf| peak_load("lobatto", pf).0)
        .collect();
    let (lo, hi) = (
        p.iter().cloned().fold(f64::MAX, f64::min),
        p.iter().cloned().fold(0.0, f64::max),
    );
    eprintln!(
        "penalty: {p:?}, spread {:.3e}, {:.1} s",
        (hi - lo) / hi,
        t.elapsed().as_secs_f64()
    );
    assert!((hi - lo) / hi < 5e-3, "peaks {p:?}");
}

/// t_n at the integration points with κ ≤ δ_0 (elastic part of the ligament), in curve order;
/// a Lobatto point on a node pair shared with the previous cell is taken once.
fn elastic_tractions(model: &Model, state: &State) -> Vec<f64> {
    let law = model.law.as_deref().unwrap();
    let d0 = law.strength() / law.normal_stiffness();
    let mut u_full = vec![0.0; model.dofs.n_total()];
    model.dofs.expand(&state.u, &mut u_full);
    let mut t = Vec::new();
    let (mut s0, mut last_s) = (0.0, f64::NAN);
    for (i, ic) in model.interfaces.iter().enumerate() {
        let ue = model.interface_dofs(i, &u_full);
        let ev = evaluate(
            &ic.geometry,
            model.rule,
            law,
            &ue,
            &state.history[i],
            model.thickness,
        );
        for (k, p) in ev.points.iter().enumerate() {
            let s = s0 + 0.5 * (p.xi + 1.0) * ic.geometry.length;
            let repeat = (s - last_s).abs() < 1e-9;
            last_s = s;
            if !repeat && state.history[i][k].kappa.max(p.history.kappa) <= d0 {
                t.push(p.traction[0]);
            }
        }
        s0 += ic.geometry.length;
    }
    t
}

/// (largest zig-zag amplitude in MPa, number of zig-zags): a zig-zag is a point that is a
/// local extremum of the sequence; its amplitude is the smaller of its two jumps.
fn oscillation(t: &[f64]) -> (f64, usize) {
    let mut amp = 0.0f64;
    let mut flips = 0;
    for w in t.windows(3) {
        let (a, b) = (w[1] - w[0], w[2] - w[1]);
        if a * b < 0.0 {
            flips += 1;
            amp = amp.max(a.abs().min(b.abs()));
        }
    }
    (amp, flips)
}

/// pf = 1e4: Gauss shows the traction oscillation along the elastic ligament, Lobatto not.
#[test]
fn gauss_oscillates_at_high_penalty_lobatto_does_not() {
    let t0 = std::time::Instant::now();
    let mut res = Vec::new();
    for rule in ["lobatto", "gauss"] {
        let (p, model, peak) = peak_load(rule, 1e4);
        let t = elastic_tractions(&model, &peak);
        let (ratio, flips) = oscillation(&t);
        eprintln!(
            "{rule} t_n: {:?}",
            t.iter()
                .map(|x| (x * 1000.0).round() / 1000.0)
                .collect::<Vec<_>>()
        );
        eprintln!(
            "{rule}: peak {p:.1} N, {} elastic points, t_n from {:.3} to {:.3} MPa, largest zig-zag {ratio:.3} MPa, zig-zags = {flips}",
            t.len(),
            t.iter().cloned().fold(f64::MAX, f64::min),
            t.iter().cloned().fold(f64::MIN, f64::max)
        );
        let sign_changes = t.windows(2).filter(|w| w[0] * w[1] < 0.0).count();
        eprintln!("{rule}: t_n changes sign {sign_changes} times along the elastic ligament");
        res.push((ratio, flips, sign_changes));
    }
    eprintln!("{:.1} s", t0.elapsed().as_secs_f64());
    // Measured (coarse mesh, pf = 1e4, at the peak), see the report: the physical profile
    // changes sign once (at the neutral axis) and is smooth except at the point load on the
    // top node pair. Lobatto: 1 sign change, 2 zig-zags (≤ 1.46 MPa) in the last two cells
    // under the load. Gauss: 3 sign changes — a *tensile* 2.35 MPa point between −2.1 and
    // −31.3 MPa in the compressed zone — and 4 zig-zags, the largest 4.47 MPa (1.5 f_t).
    let ((al, fl, sl), (ag, fg, sg)) = (res[0], res[1]);
    assert_eq!(sl, 1, "Lobatto: t_n changes sign {sl} times");
    assert!(
        sg >= 3,
        "Gauss: t_n changes sign {sg} times (expected the spurious tension)"
    );
    assert!(fg > fl, "zig-zags: Gauss {fg}, Lobatto {fl}");
    assert!(
        ag > 2.0 * al,
        "largest zig-zag: Gauss {ag} MPa, Lobatto {al} MPa"
    );
}
