//! TEST GOAL
//!   Linear elastic three-point bending through the whole library path (scene TOML →
//!   `Scene::parse` → `fpz::run::run` → `outcome.summary`), checked against closed-form beam
//!   and fracture-mechanics references, never against numbers fpz printed before:
//!   1. slender unnotched beam: `deflection_na_mm` vs Timoshenko beam theory with shear;
//!      the load-point deflection grows under refinement (point-load/point-support log
//!      singularity) while `deflection_na_mm` converges;
//!   2. notched beam S/W = 4: `cmod_mm` vs Tada's CMOD formula for α = a/W = 0.1 … 0.5, on a
//!      true zero-width crack (within 2 %) and on fpz's generated slot of width 0.5 (whose
//!      excess compliance is shown to be a notch-width effect, ∝ w);
//!   3. statics (reactions sum to P, split equally) and convergence of T3 and Q4 towards the
//!      QM6 neutral-axis deflection;
//!   4. readers: the generated CN5-1 beam written as Gmsh 4.1 ASCII and binary and read back,
//!      solved from the file and from the generator (identical results), and the written
//!      `fields.vtu` read back by `fpz::mesh::vtk::read`.
//!
//! MESH
//!   The built-in generator (`[mesh.beam]`): structured tensor-product grid, origin at
//!   mid-span on the bottom face, y-lines uniform ≤ h_min through H/2 (and a), x-lines h_min
//!   at the centre line growing by `growth` up to h_max.
//!   1, 3: H = 10, S = 160, L = 170, B = 1, notch_length = notch_width = 0 (no notch),
//!         uniform square cells (growth 1, h_max = h_min), h = 1, 0.5, 0.25 (QM6, Q4, T3).
//!   2:    W = H = 50, S = 200, L = 220, B = 1, a = αW, h_min = 0.25, growth 1.1,
//!         h_max = 2.5; (i) crack: the generator's unnotched grid with the nodes on x = 0,
//!         y < a duplicated for the cells on the right (built in the test, written as .msh);
//!         (ii) slot: the generator's notch, width w = 0.5 (and 0.25 at α = 0.3).
//!   4:    CN5-1 (H = 62.46, S = 146.8, L = 160, a = 3.44, w = 2) with h_min = 2.
//!
//! BCs
//!   Pin at the node (−S/2, 0) (u_x = u_y = 0), roller at (S/2, 0) (u_y = 0), point load
//!   −P ŷ at the node (0, H). E = 7000 MPa, ν = 0.25, plane stress, quads QM6 unless stated.
//!
//! REFERENCES
//!   * S. P. Timoshenko, J. M. Gere, Mechanics of Materials (simply supported beam, central
//!     load: δ_b = P S³/(48 E I)); shear deflection of a Timoshenko beam δ_s = P S/(4 κ G A),
//!     G = E/(2(1+ν)), A = B H, I = B H³/12.
//!   * G. R. Cowper, "The shear coefficient in Timoshenko's beam theory", J. Appl. Mech. 33
//!     (1966) 335–340: κ = 10(1+ν)/(12+11ν) for a rectangle. The κ used is Cowper's (see
//!     `slender_beam_deflection_na_vs_timoshenko`).
//!   * S. P. Timoshenko, J. N. Goodier, Theory of Elasticity, 3rd ed., §38 (2D elasticity
//!     solution of a beam under a concentrated load, after Kármán and Seewald: the mid-span
//!     deflection has the form δ_b [1 + c₂ (H/S)² + c₃ (H/S)³], c₂ a little below beam
//!     theory's 2(1+ν)/κ, c₃ < 0 from the local load zone) — used to explain, not to assert.
//!   * A. Flamant (1892), point force on a half-plane: the displacement under the force
//!     grows as (2P/(πE)) ln(1/r), hence the load-point deflection ∝ ln(1/h) under refinement.
//!   * H. Tada, P. C. Paris, G. R. Irwin, The Stress Analysis of Cracks Handbook, 3rd ed.
//!     (2000), single-edge-notched bend specimen S/W = 4: CMOD = 4 σ a V₁(α)/E',
//!     σ = 6M/(BW²) = 3PS/(2BW²), V₁(α) = 0.76 − 2.28α + 3.87α² − 2.04α³ + 0.66/(1−α)²
//!     (stated accuracy 1 % for any α); plane stress E' = E.

use fpz::mesh::generate::{three_point_bending, BeamSpec};
use fpz::mesh::{gmsh, vtk};
use fpz::scene::Scene;
use serde_json::Value;
use std::path::Path;
use std::time::Instant;

mod common;
use common::cn5_1::cn5_1_scene;
use common::scratch::scratch_dir;

const E: f64 = 7000.0;
const NU: f64 = 0.25;

/// Geometry and mesh of a generated beam (mm).
#[derive(Clone, Copy)]
struct Beam {
    h: f64,
    s: f64,
    l: f64,
    a: f64,
    w: f64,
    h_min: f64,
    h_max: f64,
    growth: f64,
}

/// The slender unnotched beam of tests 1 and 3 with uniform square cells of size h.
fn slender(h: f64) -> Beam {
    Beam {
        h: 10.0,
        s: 160.0,
        l: 170.0,
        a: 0.0,
        w: 0.0,
        h_min: h,
        h_max: h,
        growth: 1.0,
    }
}

/// The scene text: generated beam, pin–roller supports, point load P at (0, H), B = 1.
fn scene_text(b: &Beam, kind: &str, formulation: &str, p: f64) -> String {
    format!(
        r#"
title = "elastic beam test"
thickness = 1.0

[mesh.beam]
height = {h}
span = {s}
length = {l}
notch_length = {a}
notch_width = {w}
h_min = {h_min}
h_max = {h_max}
growth = {growth}
kind = "{kind}"

[[material]]
group = "bulk"
E = {E:?}
nu = {NU:?}
plane = "stress"
formulation = "{formulation}"

[[support]]
group = "support_left"
x = 0.0
y = 0.0

[[support]]
group = "support_right"
y = 0.0

[[load]]
group = "load"
fy = {fy:?}

[analysis]
control = "load"
"#,
        h = b.h,
        s = b.s,
        l = b.l,
        a = b.a,
        w = b.w,
        h_min = b.h_min,
        h_max = b.h_max,
        growth = b.growth,
        fy = -p,
    )
}

fn solve_text(text: &str, base: &Path, out: &Path) -> Value {
    let scene = Scene::parse(text, "test", base).expect("scene parses");
    let outcome = fpz::run::run(&scene, out, 2).expect("run succeeds");
    assert!(outcome.failed.is_none());
    outcome.summary
}

fn num(v: &Value, key: &str) -> f64 {
    v[key]
        .as_f64()
        .unwrap_or_else(|| panic!("summary has no number '{key}': {v}"))
}

/// Timoshenko beam, simply supported, central load: δ = P S³/(48 E I) + P S/(4 κ G A).
fn timoshenko(p: f64, s: f64, h: f64, b: f64, kappa: f64) -> (f64, f64) {
    let i = b * h.powi(3) / 12.0;
    let g = E / (2.0 * (1.0 + NU));
    let bending = p * s.powi(3) / (48.0 * E * i);
    let shear = p * s / (4.0 * kappa * g * b * h);
    (bending, shear)
}

fn cowper() -> f64 {
    10.0 * (1.0 + NU) / (12.0 + 11.0 * NU)
}

/// Test 1. κ: Cowper's 10(1+ν)/(12+11ν) = 0.8475 (ν = 0.25) is derived from the 2D/3D
/// elasticity solution of a beam under a transverse load averaged over the section, which
/// is what a plane-stress continuum computes; 5/6 (the energy-equivalent value for a
/// parabolic shear distribution) differs by 1.7 % in the shear term, which is 1.2 % of the
/// total here, i.e. 0.02 % of δ — both are within the tolerance, Cowper's is the consistent
/// choice.
#[test]
fn slender_beam_deflection_na_vs_timoshenko() {
    let t0 = Instant::now();
    let p = 1000.0;
    let out = scratch_dir("slender");
    let (bend, shear_c) = timoshenko(p, 160.0, 10.0, 1.0, cowper());
    let (_, shear_56) = timoshenko(p, 160.0, 10.0, 1.0, 5.0 / 6.0);
    let reference = bend + shear_c;
    let reference_56 = bend + shear_56;
    let mut na = Vec::new();
    let mut lp = Vec::new();
    for h in [1.0, 0.5, 0.25] {
        let s = solve_text(
            &scene_text(&slender(h), "q4", "qm6", p),
            Path::new("."),
            &out,
        );
        let (d_na, d_lp) = (num(&s, "deflection_na_mm"), num(&s, "deflection_mm"));
        println!(
            "h = {h}: deflection_na = {d_na:.6e} (rel. err. vs Timoshenko/Cowper {:+.4} %, \
             vs κ = 5/6 {:+.4} %), load-point deflection = {d_lp:.6e}",
            100.0 * (d_na / reference - 1.0),
            100.0 * (d_na / reference_56 - 1.0),
        );
        na.push(d_na);
        lp.push(d_lp);
    }
    println!(
        "reference: bending {bend:.6e} + shear {shear_c:.6e} (κ = {:.4}) = {reference:.6e}; \
         shear with κ = 5/6: {shear_56:.6e}",
        cowper()
    );
    let fine = *na.last().unwrap();
    let err = (fine / reference - 1.0).abs();
    assert!(
        err < 5e-3,
        "deflection_na {fine} vs Timoshenko {reference}: {:.3} % > 0.5 %",
        100.0 * err
    );
    // deflection_na converges: successive changes shrink and are already small.
    let (c1, c2) = ((na[1] - na[0]).abs(), (na[2] - na[1]).abs());
    assert!(
        c2 < c1 && c2 < 1e-3 * fine,
        "deflection_na does not converge: {na:?}"
    );
    // The load-point deflection relative to the supports grows on every refinement, by
    // roughly the same amount per halving of h (the ln(1/h) terms of the two point forces:
    // Flamant's half-plane solution gives an indentation ∝ (P/(πE)) ln(1/h) per contact).
    let (g1, g2) = (lp[1] - lp[0], lp[2] - lp[1]);
    assert!(
        g1 > 0.0 && g2 > 0.0,
        "load-point deflection does not grow: {lp:?}"
    );
    let flamant = 2.0 * p / (std::f64::consts::PI * E) * 2f64.ln();
    println!(
        "load-point deflection increments per halving: {g1:.4e}, {g2:.4e}; \
         order of magnitude of 2 contacts × (2P/(πE')) ln 2 = {:.4e}",
        2.0 * flamant
    );
    assert!(
        (g2 / g1 - 1.0).abs() < 0.3,
        "not a logarithmic growth: increments {g1}, {g2}"
    );
    // What is left (−0.10 %) is the reference's: beam theory is not the 2D elasticity
    // solution of a short stretch of beam under a point load. Measured with a second span
    // S/H = 8 (h = 0.5): fitting δ_FE/δ_b − 1 = c₂ (H/S)² + c₃ (H/S)³ through both spans gives
    // c₂ ≈ 2.77 against Timoshenko's 2(1+ν)/κ = 2.95 (Cowper; 3.00 for κ = 5/6) and c₃ ≈ −1.2
    // (Timoshenko: 0) — the form of the elasticity solution, Timoshenko & Goodier §38. The
    // discrepancy grows as the beam gets shorter (−0.50 % at S/H = 8).
    let short = Beam {
        s: 80.0,
        l: 90.0,
        ..slender(0.5)
    };
    let d8 = num(
        &solve_text(&scene_text(&short, "q4", "qm6", p), Path::new("."), &out),
        "deflection_na_mm",
    );
    let (b8, s8) = timoshenko(p, 80.0, 10.0, 1.0, cowper());
    let (err16, err8) = (na[1] / reference - 1.0, d8 / (b8 + s8) - 1.0);
    let (r16, r8) = (na[1] / bend - 1.0, d8 / b8 - 1.0);
    // r = c2 x² + c3 x³ at x = 1/16 and 1/8
    let (x16, x8): (f64, f64) = (1.0 / 16.0, 1.0 / 8.0);
    let c3 = (r8 / (x8 * x8) - r16 / (x16 * x16)) / (x8 - x16);
    let c2 = r16 / (x16 * x16) - c3 * x16;
    println!(
        "h = 0.5: rel. err. vs Timoshenko S/H = 16: {:+.3} %, S/H = 8: {:+.3} %; fit \
         δ/δ_b − 1 = {c2:.3} (H/S)² + {c3:.3} (H/S)³; Timoshenko 2(1+ν)/κ = {:.3}",
        100.0 * err16,
        100.0 * err8,
        2.0 * (1.0 + NU) / cowper()
    );
    assert!(
        err8 < err16 && err16 < 0.0,
        "the beam-theory discrepancy does not grow for the shorter beam: {err16} {err8}"
    );
    println!("slender beam: {:.2} s", t0.elapsed().as_secs_f64());
}

/// Tada's V₁(α) for S/W = 4.
fn tada_v1(alpha: f64) -> f64 {
    0.76 - 2.28 * alpha + 3.87 * alpha.powi(2) - 2.04 * alpha.powi(3) + 0.66 / (1.0 - alpha).powi(2)
}

fn notched(alpha: f64, w: f64, h_min: f64) -> Beam {
    Beam {
        h: 50.0,
        s: 200.0,
        l: 220.0,
        a: alpha * 50.0,
        w,
        h_min,
        h_max: 2.5,
        growth: 1.1,
    }
}

/// The S/W = 4 beam with a true zero-width crack 0 ≤ y < a on x = 0: the generator's
/// unnotched grid (w = 0), with every node on x = 0, y < a duplicated for the cells on the
/// right (x > 0); the crack tip node (0, a) stays shared. `notch_mouth_left` is the original
/// node (0, 0), `notch_mouth_right` its twin. Written as Gmsh 4.1 to `path`.
fn cracked_beam_file(alpha: f64, h_min: f64, path: &Path) {
    let b = notched(alpha, 0.0, h_min);
    let mut mesh = three_point_bending(&BeamSpec {
        height: b.h,
        span: b.s,
        length: b.l,
        notch_length: b.a,
        notch_width: 0.0,
        h_min: b.h_min,
        h_max: b.h_max,
        growth: b.growth,
        ..BeamSpec::cn5_1()
    })
    .unwrap();
    let mut twin = vec![usize::MAX; mesh.nodes.len()];
    for (k, t) in twin.iter_mut().enumerate() {
        let [x, y] = mesh.nodes[k];
        if x.abs() < 1e-9 && y < b.a - 1e-9 {
            *t = mesh.nodes.len();
            mesh.nodes.push([0.0, y]);
        }
    }
    assert!(twin.iter().any(|&t| t != usize::MAX), "no crack nodes");
    let nodes = mesh.nodes.clone();
    for cell in &mut mesh.cells {
        let xc: f64 = cell.nodes.iter().map(|&n| nodes[n][0]).sum::<f64>();
        if xc > 0.0 {
            for n in &mut cell.nodes {
                if twin[*n] != usize::MAX {
                    *n = twin[*n];
                }
            }
        }
    }
    for edges in mesh.groups.edges.values_mut() {
        for e in edges.iter_mut() {
            if nodes[e[0]][0] + nodes[e[1]][0] > 0.0 {
                for n in e.iter_mut() {
                    if twin[*n] != usize::MAX {
                        *n = twin[*n];
                    }
                }
            }
        }
    }
    let mouth = mesh.groups.nodes["notch_mouth_left"][0];
    assert_eq!(nodes[mouth], [0.0, 0.0]);
    mesh.groups
        .nodes
        .insert("notch_mouth_right".into(), vec![twin[mouth]]);
    fpz::mesh::check(&mesh).unwrap();
    gmsh::write(path, &mesh).unwrap();
}

/// A scene on a mesh file (absolute path), pin–roller, load P at `load`, B = 1.
fn file_scene(path: &Path, p: f64) -> String {
    format!(
        r#"
thickness = 1.0
[mesh.file]
path = "{}"
[[material]]
group = "bulk"
E = {E:?}
nu = {NU:?}
[[support]]
group = "support_left"
x = 0.0
y = 0.0
[[support]]
group = "support_right"
y = 0.0
[[load]]
group = "load"
fy = {:?}
[analysis]
control = "load"
"#,
        path.display(),
        -p
    )
}

fn tada_cmod(alpha: f64, p: f64) -> f64 {
    let (w, s, b) = (50.0, 200.0, 1.0);
    let sigma = 3.0 * p * s / (2.0 * b * w * w);
    4.0 * sigma * alpha * w * tada_v1(alpha) / E
}

/// Test 2: a true crack (zero width) against Tada, α = 0.1 … 0.5, within 2 %.
#[test]
fn cracked_beam_cmod_vs_tada() {
    let t0 = Instant::now();
    let out = scratch_dir("tada_crack");
    let p = 1000.0;
    let mut worst: f64 = 0.0;
    for alpha in [0.1, 0.2, 0.3, 0.4, 0.5] {
        let reference = tada_cmod(alpha, p);
        let file = out.join(format!("crack_{alpha}.msh"));
        cracked_beam_file(alpha, 0.25, &file);
        let cmod = num(&solve_text(&file_scene(&file, p), &out, &out), "cmod_mm");
        let err = cmod / reference - 1.0;
        println!(
            "α = {alpha}: crack CMOD/P = {:.6e} mm/N, Tada {:.6e}; rel. err. {:+.3} %",
            cmod / p,
            reference / p,
            100.0 * err
        );
        worst = worst.max(err.abs());
        assert!(
            err.abs() < 0.02,
            "α = {alpha}: CMOD {cmod} vs Tada {reference}: {:.3} % > 2 %",
            100.0 * err
        );
    }
    println!(
        "Tada (crack): worst {:.3} %, {:.2} s",
        100.0 * worst,
        t0.elapsed().as_secs_f64()
    );
}

/// Test 2, the slot: fpz's generated notch of width w = 0.5 (CMOD at the corners x = ±w/2)
/// is more compliant than the crack; the excess is a notch-width effect (∝ w: halving w
/// halves it), not a discretization error, and makes the slot exceed Tada's 2 % band at
/// α = 0.2 … 0.4 (measured +2.5, +2.8, +2.1 % at h_min = 0.125).
#[test]
fn notched_slot_cmod_vs_tada_and_notch_width_effect() {
    let t0 = Instant::now();
    let out = scratch_dir("tada_slot");
    let p = 1000.0;
    // All five α with the slot w = 0.5 at h_min = 0.25: within 3 % of Tada, above it.
    let mut c50 = 0.0;
    for alpha in [0.1, 0.2, 0.3, 0.4, 0.5] {
        let reference = tada_cmod(alpha, p);
        let s = solve_text(
            &scene_text(&notched(alpha, 0.5, 0.25), "q4", "qm6", p),
            Path::new("."),
            &out,
        );
        let cmod = num(&s, "cmod_mm");
        if alpha == 0.3 {
            c50 = cmod;
        }
        let err = cmod / reference - 1.0;
        println!(
            "α = {alpha}: slot w = 0.5, h_min = 0.25: rel. err. vs Tada {:+.3} %",
            100.0 * err
        );
        assert!(
            err > 0.0 && err < 0.03,
            "α = {alpha}: slot error {:.3} %",
            100.0 * err
        );
    }
    // α = 0.3 at h_min = 0.25: slot w = 0.5, w = 0.25 and the crack on the same y grid.
    let alpha = 0.3;
    let reference = tada_cmod(alpha, p);
    let slot = |w: f64| {
        num(
            &solve_text(
                &scene_text(&notched(alpha, w, 0.25), "q4", "qm6", p),
                Path::new("."),
                &out,
            ),
            "cmod_mm",
        )
    };
    let c25 = slot(0.25);
    let file = out.join("crack.msh");
    cracked_beam_file(alpha, 0.25, &file);
    let c0 = num(&solve_text(&file_scene(&file, p), &out, &out), "cmod_mm");
    let (e50, e25, e0) = (
        c50 / reference - 1.0,
        c25 / reference - 1.0,
        c0 / reference - 1.0,
    );
    let ratio = (c50 - c0) / (c25 - c0);
    println!(
        "α = 0.3, h_min = 0.25: rel. err. vs Tada: w = 0.5 {:+.3} %, w = 0.25 {:+.3} %, \
         crack {:+.3} %; excess ratio (w 0.5)/(w 0.25) = {ratio:.3}; {:.2} s",
        100.0 * e50,
        100.0 * e25,
        100.0 * e0,
        t0.elapsed().as_secs_f64()
    );
    assert!(
        c50 > c25 && c25 > c0,
        "CMOD not decreasing with w: {c50} {c25} {c0}"
    );
    assert!(
        (1.6..2.4).contains(&ratio),
        "slot excess not ∝ w: ratio {ratio}"
    );
    assert!(e0.abs() < 0.02, "crack at h_min 0.25: {:.3} %", 100.0 * e0);
}

/// Test 3a: statics.
#[test]
fn reactions_balance_and_split_equally() {
    let out = scratch_dir("reactions");
    let p = 1000.0;
    for (kind, form) in [("q4", "qm6"), ("q4", "q4"), ("t3", "qm6")] {
        let s = solve_text(
            &scene_text(&slender(0.5), kind, form, p),
            Path::new("."),
            &out,
        );
        assert_eq!(num(&s, "load_N"), p);
        let r = &s["reactions_N"];
        let get = |g: &str, c: usize| r[g][c].as_f64().unwrap();
        let (lx, ly) = (get("support_left", 0), get("support_left", 1));
        let (rx, ry) = (get("support_right", 0), get("support_right", 1));
        println!("{kind}/{form}: reactions left ({lx:e}, {ly}), right ({rx:e}, {ry})");
        // ΣF_y = 0: R_left + R_right = P.
        assert!(((ly + ry) / p - 1.0).abs() < 1e-9, "ΣRy = {}", ly + ry);
        // ΣF_x = 0 (the roller carries no x reaction by construction).
        assert!((lx + rx).abs() < 1e-9 * p, "ΣRx = {}", lx + rx);
        // Mirror symmetry of mesh and load about x = 0 (ΣM = 0 about the load point).
        assert!(((ly - ry) / p).abs() < 1e-9, "R_left {ly} ≠ R_right {ry}");
    }
}

/// Test 3b: T3 and Q4 converge monotonically towards the QM6 neutral-axis deflection (which
/// test 1 checks against Timoshenko).
#[test]
fn t3_and_q4_converge_to_qm6() {
    let t0 = Instant::now();
    let out = scratch_dir("convergence");
    let p = 1000.0;
    let hs = [1.0, 0.5, 0.25];
    let na = |h: f64, kind: &str, form: &str| {
        num(
            &solve_text(
                &scene_text(&slender(h), kind, form, p),
                Path::new("."),
                &out,
            ),
            "deflection_na_mm",
        )
    };
    let qm6 = na(0.25, "q4", "qm6");
    let (bend, shear) = timoshenko(p, 160.0, 10.0, 1.0, cowper());
    println!("QM6 h = 0.25: {qm6:.6e} (Timoshenko {:.6e})", bend + shear);
    for (kind, form) in [("q4", "q4"), ("t3", "qm6")] {
        let v: Vec<f64> = hs.iter().map(|&h| na(h, kind, form)).collect();
        let e: Vec<f64> = v.iter().map(|d| d / qm6 - 1.0).collect();
        let rates: Vec<f64> = e.windows(2).map(|w| (w[0] / w[1]).log2()).collect();
        println!(
            "{}: deflection_na {v:?}; rel. err. vs QM6 {:?} %; observed orders {rates:?}",
            if kind == "t3" { "T3" } else { "Q4" },
            e.iter().map(|x| 100.0 * x).collect::<Vec<_>>()
        );
        // Displacement-based, too stiff: below the QM6 value, approaching it monotonically.
        assert!(
            e.iter().all(|&x| x < 0.0),
            "{kind}/{form}: not from below: {e:?}"
        );
        assert!(
            e.windows(2).all(|w| w[1].abs() < w[0].abs()),
            "{kind}/{form}: not monotonic: {e:?}"
        );
        // Second order in h for a displacement (Q4 parasitic shear ∝ (h/H)², T3 ∝ h²).
        assert!(
            rates.iter().all(|&r| r > 1.7),
            "{kind}/{form}: observed orders {rates:?} < 1.7"
        );
    }
    println!("convergence: {:.2} s", t0.elapsed().as_secs_f64());
}

/// Test 4: Gmsh writers/readers and the VTK reader around a solve.
#[test]
fn gmsh_round_trip_gives_identical_solution_and_vtu_reads_back() {
    let dir = scratch_dir("readers");
    let spec = BeamSpec {
        h_min: 2.0,
        ..BeamSpec::cn5_1()
    };
    let mesh = three_point_bending(&spec).unwrap();
    let ascii = dir.join("beam.msh");
    let binary = dir.join("beam_bin.msh");
    gmsh::write(&ascii, &mesh).unwrap();
    gmsh::write_binary(&binary, &mesh).unwrap();
    let ra = gmsh::read(&ascii).unwrap();
    let rb = gmsh::read(&binary).unwrap();
    assert_eq!(ra, mesh, "ASCII round trip changed the mesh");
    assert_eq!(rb, mesh, "binary round trip changed the mesh");

    let elastic = cn5_1_scene().control("load");
    let from_gen = elastic.clone().h_min(2.0).toml();
    let s_gen = solve_text(&from_gen, Path::new("."), &dir.join("gen"));
    for (name, file) in [("ascii", "beam.msh"), ("binary", "beam_bin.msh")] {
        // The mesh path is relative to the scene's directory (base_dir = dir).
        let text = elastic.clone().mesh_file(file).toml();
        let s_file = solve_text(&text, &dir, &dir.join(name));
        for key in ["deflection_na_mm", "cmod_mm", "deflection_mm"] {
            let (g, f) = (num(&s_gen, key), num(&s_file, key));
            assert!(
                (f / g - 1.0).abs() < 1e-12,
                "{name}: {key} from file {f} ≠ from generator {g}"
            );
        }
    }
    let vtu = vtk::read(&dir.join("gen").join("fields.vtu")).unwrap();
    assert_eq!(vtu.nodes.len(), mesh.nodes.len());
    assert_eq!(vtu.cells.len(), mesh.cells.len());
    assert_eq!(
        num(&s_gen["mesh"], "nodes") as usize,
        mesh.nodes.len(),
        "summary node count"
    );
    for (p, q) in vtu.nodes.iter().zip(&mesh.nodes) {
        assert!((p[0] - q[0]).abs() < 1e-12 && (p[1] - q[1]).abs() < 1e-12);
    }
}
