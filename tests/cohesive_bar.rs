//! TEST GOAL
//!   The whole path-following chain (scene → model → interface insertion → Newton with a path
//!   constraint → curve.csv / summary) on the one problem with a closed-form answer: a bar in
//!   uniaxial tension with one cohesive crack. Checked: every converged point lies on the
//!   analytic load–displacement curve, the dissipated energy at full separation is G_F × area,
//!   snap-back is traced by dissipation and arc-length control and is *reported* (not jumped
//!   over) by displacement and load control, and load control stops at the peak with a message
//!   that names another control.
//!
//! MESH
//!   Strip L × H = L × 10 mm, thickness B = 1 mm, Q4 cells of 10 × 5 mm (NX columns × 2 rows),
//!   built in code and written with `fpz::mesh::gmsh::write`. Groups: node sets `left_end`
//!   (x = 0), `left_pin` (0, 0) and `right_pin` (L, 0) (kept, unused); edge groups `right_end`
//!   (x = L, the load and the measured end displacement) and `crack` (x = L/2, the interface
//!   curve: 2 cells, 3 node pairs); cell block `bulk`. L = 100 (no snap-back), 700 (mild
//!   snap-back, u drops 3 µm) and 2000 mm (strong: u falls from 0.200 to ≈ 0.07 mm). E = 30000 MPa, ν = 0, plane stress: with ν = 0 the
//!   stress is uniaxial and uniform and Q4/QM6 represent it exactly.
//!
//! BCs
//!   u_x = 0 on `left_end`; u_y = 0 on every node (support on the cell block `bulk`). With
//!   ν = 0 this costs no stress and makes the problem exactly 1D: with only two y pins the
//!   right half can rotate about its pin once the crack softens (the pin reaction balances
//!   the moment of a non-uniform crack traction) and the run bifurcated at full separation.
//!   Reference load q: fx = +1 N on the edge group `right_end` (consistent nodal forces of a
//!   uniform traction, so σ = λ / (H B) exactly). CMOD measure = mean u_x of `right_end` −
//!   mean u_x of `left_end` = the end displacement u.
//!   Law: linear softening, f_t = 3 MPa, G_F = 0.1 N/mm, K_n = 1e6 MPa/mm, Lobatto.
//!
//! REFERENCES
//!   Closed form of the series system bar + cohesive crack (e.g. Bažant & Planas 1998,
//!   "Fracture and size effect", ch. 7; Carpinteri 1989 snap-back of the cohesive bar):
//!     δ_0 = f_t / K_n, δ_c = 2 G_F / f_t,
//!     elastic branch   u = σ L / E + σ / K_n                          (σ ≤ f_t)
//!     softening branch u = σ L / E + δ_c (1 − σ/f_t) + σ / K_n        (0 ≤ σ ≤ f_t),
//!   snap-back iff du/dσ < 0 on the softening branch: L/E + 1/K_n < δ_c / f_t, i.e.
//!   L > E (δ_c/f_t − 1/K_n) ≈ 666.7 mm here. Dissipated energy per unit area at opening κ on
//!   the softening branch (secant unloading): D = Φ(κ) − ½ σ κ with
//!   Φ(κ) = ½ f_t δ_0 + ½ (f_t + σ)(κ − δ_0) (area under the triangle law), → G_F at κ = δ_c.
//!   External work W = A (½ σ² L/E + Φ(κ)) on a monotone path.

use fpz::mesh::{Cell, CellKind, Groups, Mesh};
use fpz::run::{run, RunOutcome};
use fpz::scene::Scene;
use std::path::{Path, PathBuf};

mod common;
use common::scratch::scratch_dir;

const E: f64 = 30000.0;
const FT: f64 = 3.0;
const GF: f64 = 0.1;
const KN: f64 = 1.0e6;
const H: f64 = 10.0;
const B: f64 = 1.0;
const AREA: f64 = H * B;
const DC: f64 = 2.0 * GF / FT;
const D0: f64 = FT / KN;
const DX: f64 = 10.0;
const NY: usize = 2;

/// The strip mesh (see MESH) of length `len`, written to `dir/bar.msh`.
fn write_bar(dir: &Path, len: f64) {
    let nx = (len / DX).round() as usize;
    assert_eq!(nx % 2, 0, "the crack must sit on a grid line");
    let id = |i: usize, j: usize| i * (NY + 1) + j;
    let mut nodes = Vec::new();
    for i in 0..=nx {
        for j in 0..=NY {
            nodes.push([len * i as f64 / nx as f64, H * j as f64 / NY as f64]);
        }
    }
    let mut cells = Vec::new();
    for i in 0..nx {
        for j in 0..NY {
            cells.push(Cell {
                kind: CellKind::Quad4,
                nodes: vec![id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1)],
            });
        }
    }
    let mut groups = Groups::default();
    groups
        .nodes
        .insert("left_end".into(), (0..=NY).map(|j| id(0, j)).collect());
    groups.nodes.insert("left_pin".into(), vec![id(0, 0)]);
    groups.nodes.insert("right_pin".into(), vec![id(nx, 0)]);
    let column_edges =
        |i: usize| -> Vec<[usize; 2]> { (0..NY).map(|j| [id(i, j), id(i, j + 1)]).collect() };
    groups.edges.insert("right_end".into(), column_edges(nx));
    groups.edges.insert("crack".into(), column_edges(nx / 2));
    groups
        .cells
        .insert("bulk".into(), (0..cells.len()).collect());
    let mesh = Mesh {
        nodes,
        cells,
        groups,
    };
    fpz::mesh::gmsh::write(&dir.join("bar.msh"), &mesh).unwrap();
}

/// The scene text for a bar under `control`, with extra `[analysis]` lines.
fn scene_text(control: &str, analysis_extra: &str) -> String {
    format!(
        r#"
title = "cohesive bar"
thickness = {B}
[mesh.file]
path = "bar.msh"
[[material]]
group = "bulk"
E = {E}
nu = 0.0
plane = "stress"
[[support]]
group = "left_end"
x = 0.0
[[support]]
group = "bulk"
y = 0.0
[[load]]
group = "right_end"
fx = 1.0
[interface]
curve = "crack"
integration = "lobatto"
law = {{ type = "linear", ft = "{FT} MPa", gf = "{GF} N/mm", penalty = "{KN} MPa/mm" }}
[measure]
cmod = ["left_end", "right_end"]
[output]
vtk_every = 0
[analysis]
control = "{control}"
{analysis_extra}
[analysis.displacement]
group = "right_end"
component = "x"
"#
    )
}

struct Curve {
    /// (step, σ in MPa, end displacement u in mm, W in N·mm, D in N·mm)
    rows: Vec<(usize, f64, f64, f64, f64)>,
}

impl Curve {
    fn read(out: &Path) -> Curve {
        let text = std::fs::read_to_string(out.join("curve.csv")).unwrap();
        let mut lines = text.lines();
        assert_eq!(
            lines.next().unwrap(),
            "step,load_N,cmod_mm,deflection_mm,external_work_J,dissipated_J,newton_iterations"
        );
        let rows = lines
            .map(|l| {
                let f: Vec<&str> = l.split(',').collect();
                let num = |k: usize| f[k].parse::<f64>().unwrap();
                (
                    f[0].parse().unwrap(),
                    num(1) / AREA,
                    num(2),
                    1e3 * num(4),
                    1e3 * num(5),
                )
            })
            .collect();
        Curve { rows }
    }
    fn peak_index(&self) -> usize {
        (0..self.rows.len())
            .max_by(|&a, &b| self.rows[a].1.total_cmp(&self.rows[b].1))
            .unwrap()
    }
}

fn u_elastic(len: f64, s: f64) -> f64 {
    s * len / E + s / KN
}
fn u_softening(len: f64, s: f64) -> f64 {
    s * len / E + DC * (1.0 - s / FT) + s / KN
}
/// Opening κ of the crack on the softening branch at stress σ.
fn kappa_softening(s: f64) -> f64 {
    DC * (1.0 - s / FT) + s / KN
}
/// Dissipation per unit area D = Φ(κ) − ½ σ κ (softening branch).
fn dissipation_per_area(s: f64) -> f64 {
    let k = kappa_softening(s);
    let phi = 0.5 * FT * D0 + 0.5 * (FT + s) * (k - D0);
    phi - 0.5 * s * k
}
/// External work on a monotone path ending on the softening branch at stress σ.
fn work_softening(len: f64, s: f64) -> f64 {
    let k = kappa_softening(s);
    AREA * (0.5 * s * s * len / E + 0.5 * FT * D0 + 0.5 * (FT + s) * (k - D0))
}

/// Every point before the peak on the elastic branch, every point after it on the softening
/// branch, the peak on either; returns the largest relative error |u − u_analytic| / u_ref.
fn max_curve_error(c: &Curve, len: f64) -> f64 {
    let ip = c.peak_index();
    let u_ref = u_elastic(len, FT).max(DC);
    let mut worst = 0.0f64;
    for (k, &(_, s, u, _, _)) in c.rows.iter().enumerate() {
        let e_el = (u - u_elastic(len, s)).abs() / u_ref;
        let e_so = (u - u_softening(len, s)).abs() / u_ref;
        let e = match k.cmp(&ip) {
            std::cmp::Ordering::Less => e_el,
            std::cmp::Ordering::Greater => e_so,
            std::cmp::Ordering::Equal => e_el.min(e_so),
        };
        worst = worst.max(e);
    }
    worst
}

fn solve(name: &str, len: f64, control: &str, extra: &str) -> (RunOutcome, Curve, PathBuf) {
    let dir = scratch_dir(name);
    write_bar(&dir, len);
    let scene = Scene::parse(&scene_text(control, extra), name, &dir).unwrap();
    let out = dir.join("out");
    let t = std::time::Instant::now();
    let outcome = run(&scene, &out, 2).unwrap();
    let curve = Curve::read(&out);
    eprintln!(
        "{name}: {} rows, {:.2} s, status {}",
        curve.rows.len(),
        t.elapsed().as_secs_f64(),
        outcome.summary["status"]
    );
    (outcome, curve, out)
}

/// L = 100 mm < E δ_c / f_t = 666.7 mm: no snap-back, displacement control to full separation.
#[test]
fn displacement_control_follows_the_analytic_curve_and_dissipates_gf_area() {
    let len = 100.0;
    let (outcome, c, _) = solve(
        "disp",
        len,
        "displacement",
        "step = 0.002\nmax_step = 0.004\nstop_load_fraction = 0.001",
    );
    assert!(outcome.failed.is_none(), "{:?}", outcome.failed);
    let err = max_curve_error(&c, len);
    eprintln!("disp: max relative distance to the analytic curve {err:.3e}");
    assert!(err < 1e-6, "max relative error {err:.3e}");
    // The peak is f_t (the last elastic point or the first softening point are within a step).
    let ip = c.peak_index();
    assert!(ip > 0 && ip + 1 < c.rows.len());
    let s_peak = c.rows[ip].1;
    assert!(s_peak <= FT * (1.0 + 1e-8), "σ_peak = {s_peak}");
    // Displacement increases monotonically (no snap-back at this length).
    assert!(c.rows.windows(2).all(|w| w[1].2 > w[0].2));
    // Full separation: the last load is below 0.1 % of the peak.
    let &(_, s_end, _, w_end, d_end) = c.rows.last().unwrap();
    assert!(s_end < 1e-3 * s_peak, "σ_end = {s_end}");
    let d_exact = AREA * dissipation_per_area(s_end.max(0.0));
    eprintln!(
        "disp: D_end = {d_end:.9} N·mm, analytic D(σ_end) = {d_exact:.9}, G_F A = {}",
        GF * AREA
    );
    assert!((d_end - d_exact).abs() < 1e-6 * GF * AREA);
    assert!(
        (d_end / (GF * AREA) - 1.0).abs() < 1e-3,
        "D/(G_F A) = {}",
        d_end / (GF * AREA)
    );
    // External work: the analytic W minus the trapezoid rule's error. The rule is exact on
    // each straight branch; its only error is the step that crosses the corner C = (u(f_t), f_t)
    // of the curve: it misses the triangle between the chord and C. Corrected for that, the
    // recorded W must match to round-off.
    let w_exact = work_softening(len, s_end.max(0.0));
    let k = c.rows.iter().position(|r| r.4 > 0.0).unwrap();
    let (p, q) = (c.rows[k - 1], c.rows[k]);
    let corner = (u_elastic(len, FT), FT);
    let trap = |a: (f64, f64), b: (f64, f64)| 0.5 * (a.1 + b.1) * (b.0 - a.0) * AREA;
    let missed = trap((p.2, p.1), corner) + trap(corner, (q.2, q.1)) - trap((p.2, p.1), (q.2, q.1));
    eprintln!(
        "disp: W = {w_end:.9} N·mm, analytic {w_exact:.9}, corner step {k} misses {missed:.3e}"
    );
    assert!(missed >= 0.0);
    assert!(
        (w_end - (w_exact - missed)).abs() < 1e-6 * w_exact,
        "W = {w_end}, analytic {w_exact} − corner {missed}"
    );
    let e = &outcome.summary["energy"];
    assert!((e["dissipated_J"].as_f64().unwrap() * 1e3 - d_end).abs() < 1e-9 * d_end);
}

/// L = 2000 mm > 666.7 mm: the softening branch snaps back (u falls from 0.2 mm at the peak
/// towards δ_c = 0.067 mm). Dissipation and arc-length control trace it.
fn trace_snap_back(name: &str, len: f64, control: &str, extra: &str) {
    let u_peak = u_elastic(len, FT);
    {
        let (outcome, c, _) = solve(name, len, control, extra);
        assert!(outcome.failed.is_none(), "{name}: {:?}", outcome.failed);
        let err = max_curve_error(&c, len);
        eprintln!("{name}: max relative distance to the analytic curve {err:.3e}");
        assert!(err < 1e-6, "{name}: max relative error {err:.3e}");
        let ip = c.peak_index();
        assert!(ip > 0 && ip + 1 < c.rows.len(), "{name}: peak at {ip}");
        // The sampled peak: the last point before the corner, ≤ f_t (its value depends on the
        // step sizes only; every point is on the analytic curve, checked above).
        let s_peak = c.rows[ip].1;
        assert!(
            s_peak <= FT * (1.0 + 1e-8) && s_peak > 0.8 * FT,
            "{name}: σ_peak = {s_peak}"
        );
        // After the peak the end displacement stays below the analytic peak displacement and
        // decreases with the load (the step across the corner may end at a larger u than the
        // sampled peak point, but still below u(f_t)).
        let post = &c.rows[ip + 1..];
        assert!(
            post.iter().all(|r| r.2 < u_peak),
            "{name}: u beyond u(f_t) after the peak"
        );
        assert!(
            post.windows(2).all(|w| w[1].2 < w[0].2 && w[1].1 < w[0].1),
            "{name}: not a monotone snap-back"
        );
        let &(_, s_end, u_end, _, d_end) = c.rows.last().unwrap();
        assert!(s_end < 0.2 * FT, "{name}: σ_end = {s_end}");
        // Analytic end displacement at σ_end is below the peak displacement by the snap-back.
        let drop = u_peak - u_softening(len, s_end);
        eprintln!(
            "{name}: u_peak = {u_peak:.5} mm, u_end = {u_end:.5} mm (analytic drop {drop:.5})"
        );
        assert!(
            drop > 0.0 && u_end < u_peak - 0.5 * drop,
            "{name}: u_end = {u_end}, u_peak = {u_peak}"
        );
        let d_exact = AREA * dissipation_per_area(s_end);
        assert!(
            (d_end - d_exact).abs() < 1e-6 * GF * AREA,
            "{name}: D = {d_end}, analytic {d_exact}"
        );
    }
}

#[test]
fn arc_length_control_traces_the_snap_back() {
    trace_snap_back(
        "snap_arc",
        2000.0,
        "arc_length",
        "stop_load_fraction = 0.05\nmax_step = 0.01",
    );
}

#[test]
fn dissipation_control_traces_the_snap_back() {
    trace_snap_back(
        "snap_dissipation",
        2000.0,
        "dissipation",
        "stop_load_fraction = 0.05\nmax_step = 0.02",
    );
}

#[test]
fn arc_length_control_traces_a_mild_snap_back() {
    trace_snap_back(
        "snap_arc_mild",
        700.0,
        "arc_length",
        "stop_load_fraction = 0.05\nmax_step = 0.01",
    );
}

/// Displacement and load control cannot follow the snap-back: the run must fail with a message
/// that says so (snap-back / use dissipation or arc_length), keeping only points on the curve.
#[test]
fn displacement_and_load_control_report_the_snap_back() {
    let len = 2000.0;
    for (name, control, extra) in [
        ("snap_disp", "displacement", "step = 0.01\nmax_step = 0.02"),
        ("snap_load", "load", "step = 2.0\nmax_step = 2.0"),
    ] {
        let (outcome, c, _) = solve(name, len, control, extra);
        let msg = outcome
            .failed
            .as_deref()
            .unwrap_or_else(|| panic!("{name}: the run did not fail: {}", outcome.summary));
        eprintln!("{name}: {msg}");
        assert!(
            msg.contains("snap-back")
                || msg.contains("snap back")
                || msg.contains("dissipation")
                || msg.contains("arc_length"),
            "{name}: message names neither snap-back nor another control: {msg}"
        );
        // Nothing converged beyond the peak, and every kept point is on the elastic branch.
        let err = max_curve_error(&c, len);
        assert!(err < 1e-6, "{name}: {err:.3e}");
        assert!(c.rows.iter().all(|r| r.1 <= FT * (1.0 + 1e-8)));
        assert!(
            c.rows
                .iter()
                .all(|r| (r.2 - u_elastic(len, r.1)).abs() <= 1e-6 * u_elastic(len, FT)),
            "{name}: a point left the elastic branch (a silent jump)"
        );
        let s_max = c.rows[c.peak_index()].1;
        eprintln!("{name}: last converged σ = {s_max:.6} MPa (f_t = {FT})");
        assert!(s_max > 0.9 * FT, "{name}: stopped early at σ = {s_max}");
    }
}

/// Load control on the short bar (no snap-back): the elastic range is σ L / E (+ σ / K_n),
/// and past the peak there is no solution — the run fails and suggests another control.
#[test]
fn load_control_is_elastic_then_fails_at_the_peak_with_a_hint() {
    let len = 100.0;
    let (outcome, c, _) = solve("load", len, "load", "step = 3.0\nmax_step = 3.0");
    for &(_, s, u, w, d) in &c.rows {
        let u_a = u_elastic(len, s);
        assert!(
            (u - u_a).abs() <= 1e-8 * u_elastic(len, FT),
            "σ = {s}: u = {u}, σ L/E + σ/K_n = {u_a}"
        );
        // Exact work of the linear branch ½ σ u A (the trapezoid is exact on a line).
        assert!((w - 0.5 * s * u * AREA).abs() <= 1e-8 * 0.5 * FT * u_elastic(len, FT) * AREA);
        assert!(d.abs() < 1e-12);
    }
    // The penalty compliance σ/K_n is 3e-6 mm against σ L/E = 1e-2 mm: with it left out the
    // error would be 3e-4 relative, so the 1e-8 check above does see the interface.
    let s_max = c.rows[c.peak_index()].1;
    assert!(
        s_max > 0.8 * FT && s_max <= FT * (1.0 + 1e-10),
        "σ_max = {s_max}"
    );
    let msg = outcome
        .failed
        .as_deref()
        .unwrap_or_else(|| panic!("load control past the peak did not fail"));
    eprintln!("load: {msg}");
    assert!(
        msg.contains("cmod") || msg.contains("dissipation") || msg.contains("arc_length"),
        "no other control suggested: {msg}"
    );
}
