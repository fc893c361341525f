//! TEST GOAL: `fpz profile` samples the incremental field inside the cell holding each point, so
//! (a) a displacement jump across the interface is kept exactly and the field is linear inside
//! cells, (b) at nodes the profile equals the nodal field, and the state picker takes the step
//! whose load is closest to the asked fraction of the peak (between steps) on the asked branch.
//!
//! SETUP: (a) the generated CN5-1 beam at h_min = 2 (Q4 and T3), split along the ligament; a
//! prescribed field u = a + B x (linear) on the minus side and u = a + B x + J on the plus side
//! (the plus-face copies of the crack-line nodes and every node beyond them), written as two
//! `.vtu` steps (state A: u = 0) with a hand-written curve.csv / summary.json. (b) the elastic
//! CN5-1 beam solved by the library (builtin:cn5-1-elastic), profile zero → final at y = H/2.
//!
//! REFERENCES: the synthetic ground truth (a); the nodal field of the solved beam (b): bilinear
//! and linear shape functions interpolate nodal values exactly (N_i(x_j) = δ_ij) and reproduce
//! linear fields exactly.

use std::path::{Path, PathBuf};

use fpz::mesh::generate::{three_point_bending, BeamSpec, GeneratedKind};
use fpz::mesh::interface::insert;
use fpz::mesh::CellKind;
use fpz::output::vtk::{write_vtu, Attribute, Field};
use fpz::results::field_sampler::{Sampler, Side};
use fpz::results::profiles::{run_profile, ProfileOptions};
use fpz::results::run_dir::RunDir;
use fpz::results::states::{choose, StateSpec};
use fpz::results::step_field::StepField;

mod common;
use common::scratch::scratch_dir;

const A: [f64; 2] = [1.0e-3, -2.0e-3];
const B: [[f64; 2]; 2] = [[2.0e-4, -3.0e-4], [-1.0e-4, 5.0e-5]]; // u_i = A_i + B_ij x_j
const J: [f64; 2] = [7.0e-3, -1.5e-3];

fn linear(p: [f64; 2]) -> [f64; 2] {
    [
        A[0] + B[0][0] * p[0] + B[0][1] * p[1],
        A[1] + B[1][0] * p[0] + B[1][1] * p[1],
    ]
}

/// A run directory with step 1 (u = 0, 900 N) and step 2 (the prescribed field, 1000 N);
/// returns it and the sign of x on the plus side.
fn synthetic_run(kind: GeneratedKind, tag: &str) -> (PathBuf, f64) {
    let spec = BeamSpec {
        h_min: 2.0,
        h_max: 8.0,
        kind,
        ..BeamSpec::cn5_1()
    };
    let mut mesh = three_point_bending(&spec).unwrap();
    let split = insert(&mut mesh, "ligament", "interface").unwrap();
    let plus: std::collections::HashSet<usize> = split.pairs.iter().map(|p| p.1).collect();
    // The plus side: where the cells holding plus copies lie.
    let c = mesh
        .cells
        .iter()
        .find(|c| c.kind != CellKind::Interface4 && c.nodes.iter().any(|k| plus.contains(k)))
        .unwrap();
    let cx: f64 = c.nodes.iter().map(|&k| mesh.nodes[k][0]).sum::<f64>();
    let s = cx.signum();
    let u: Vec<[f64; 2]> = (0..mesh.nodes.len())
        .map(|k| {
            let p = mesh.nodes[k];
            let mut v = linear(p);
            if plus.contains(&k) || p[0] * s > 1e-12 {
                v[0] += J[0];
                v[1] += J[1];
            }
            v
        })
        .collect();
    let dir = scratch_dir(tag);
    std::fs::create_dir_all(dir.join("steps")).unwrap();
    let zero = vec![[0.0; 2]; mesh.nodes.len()];
    for (step, field) in [(1, zero), (2, u)] {
        let f = Field::new("displacement", Attribute::Vectors(field));
        write_vtu(
            &dir.join(format!("steps/step_{step:05}.vtu")),
            &mesh,
            &[f],
            &[],
        )
        .unwrap();
    }
    std::fs::write(
        dir.join("curve.csv"),
        "step,load_N,cmod_mm\n1,-900,0.01\n2,-1000,0.02\n",
    )
    .unwrap();
    std::fs::write(dir.join("summary.json"), "{}").unwrap();
    (dir, s)
}

fn read_csv(path: &Path) -> Vec<(f64, f64, f64, f64, String)> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("x_mm,y_mm,dux_mm,duy_mm,side"));
    lines
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            (
                f[0].parse().unwrap(),
                f[1].parse().unwrap(),
                f[2].parse().unwrap(),
                f[3].parse().unwrap(),
                f[4].to_string(),
            )
        })
        .collect()
}

fn check_synthetic(kind: GeneratedKind, tag: &str) {
    let (dir, s) = synthetic_run(kind, tag);
    let out = dir.join("prof");
    let o = ProfileOptions {
        from: "step:1".into(),
        to: "step:2".into(),
        horizontal: vec![3.9, 8.7, 15.9, 30.3],
        vertical: vec![0.0, 1.3],
        xrange: (-10.0, 10.0),
        yrange: None,
        spacing: 0.3,
    };
    let report = run_profile(&dir, &out, &o).unwrap();
    for tag in ["y3.9", "y8.7", "y15.9", "y30.3", "x0", "x1.3"] {
        let rows = read_csv(&out.join(format!("profile_{tag}.csv")));
        assert!(rows.len() > 30, "{tag}: {} rows", rows.len());
        let mut twice = 0;
        for (x, y, dux, duy, side) in &rows {
            let mut e = linear([*x, *y]);
            let on_line = x.abs() < 1e-12;
            let plus = if on_line { side == "plus" } else { x * s > 0.0 };
            assert_eq!(side, if plus { "plus" } else { "minus" }, "{tag} x={x}");
            if plus {
                e[0] += J[0];
                e[1] += J[1];
            }
            assert!(
                (dux - e[0]).abs() < 1e-12,
                "{tag} ({x},{y}) {side}: {dux} vs {}",
                e[0]
            );
            assert!(
                (duy - e[1]).abs() < 1e-12,
                "{tag} ({x},{y}) {side}: {duy} vs {}",
                e[1]
            );
            twice += on_line as usize;
        }
        if tag.starts_with('y') {
            // The centre point appears twice; the jump between its rows is J exactly.
            assert_eq!(twice, 2, "{tag}");
            let z: Vec<_> = rows.iter().filter(|r| r.0.abs() < 1e-12).collect();
            let (m, p) = if z[0].4 == "minus" {
                (z[0], z[1])
            } else {
                (z[1], z[0])
            };
            assert!(((p.2 - m.2) - J[0]).abs() < 1e-12);
            assert!(((p.3 - m.3) - J[1]).abs() < 1e-12);
        }
        // Each face's points run along the line in order (x along y-lines, y along x-lines), so
        // each face's polyline is drawn once from one end to the other.
        for face in ["minus", "plus"] {
            let along: Vec<f64> = rows
                .iter()
                .filter(|r| r.4 == face)
                .map(|r| if tag.starts_with('y') { r.0 } else { r.1 })
                .collect();
            assert!(
                along.windows(2).all(|w| w[0] < w[1]),
                "{tag} {face}: out of order {along:?}"
            );
        }
        assert!(out.join(format!("profile_{tag}.svg")).exists());
    }
    // The report's jump is the opening Δu_x(right) − Δu_x(left) = −s J_x… with J on the plus side.
    let j = report["lines"][0]["jump_dux_mm"].as_f64().unwrap();
    assert!((j - s * J[0]).abs() < 1e-12, "{j}");
    assert!(out.join("profiles.csv").exists() && out.join("profile.json").exists());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn synthetic_jump_is_kept_exactly_q4() {
    check_synthetic(GeneratedKind::Q4, "q4");
}

#[test]
fn synthetic_jump_is_kept_exactly_t3() {
    check_synthetic(GeneratedKind::T3, "t3");
}

#[test]
fn state_picker_takes_the_closest_step_on_each_branch() {
    let (dir, _) = synthetic_run(GeneratedKind::Q4, "pick");
    // Loads 500, 880, 960, 1000 (peak), 850, 700; fields for every step but 3.
    std::fs::write(
        dir.join("curve.csv"),
        "step,load_N,cmod_mm\n1,-500,0.01\n2,-880,0.02\n3,-960,0.03\n4,-1000,0.04\n5,-850,0.05\n6,-700,0.06\n",
    )
    .unwrap();
    for s in [2, 4, 5, 6] {
        std::fs::copy(
            dir.join("steps/step_00001.vtu"),
            dir.join(format!("steps/step_{s:05}.vtu")),
        )
        .unwrap();
    }
    let run = RunDir::open(&dir).unwrap();
    let pick = |t: &str| {
        choose(&run, t.parse::<StateSpec>().unwrap(), t)
            .unwrap()
            .step
    };
    assert_eq!(pick("0.9pre"), Some(2)); // 880 (960 has no field)
    assert_eq!(pick("peak"), Some(4));
    assert_eq!(pick("0.8post"), Some(5)); // |850 − 800| < |700 − 800|
    assert_eq!(pick("0.7post"), Some(6));
    assert_eq!(pick("step:5"), Some(5));
    assert_eq!(pick("zero"), None);
    assert!(choose(&run, StateSpec::Step(3), "step:3").is_err());
    assert!("0.9sideways".parse::<StateSpec>().is_err());
    assert!("1.5pre".parse::<StateSpec>().is_err());
    // Fractions are of the peak between steps: on rows equally spaced in CMOD the vertex of
    // the parabola through (960, 1000, 850) is P_k + (P_{k+1} − P_{k−1})² / (8 (2P_k − P_{k−1}
    // − P_{k+1})) = 1000 + 110² / 1520 N.
    let between = 1000.0 + 110.0_f64.powi(2) / 1520.0;
    let c = choose(&run, StateSpec::Post(0.8), "0.8post").unwrap();
    assert!((c.fraction_of_peak.unwrap() - 850.0 / between).abs() < 1e-12);
    let c = choose(&run, StateSpec::Peak, "peak").unwrap();
    assert!((c.fraction_of_peak.unwrap() - 1000.0 / between).abs() < 1e-12);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn elastic_beam_profile_matches_nodal_field_at_nodes() {
    let dir = scratch_dir("elastic");
    let scene =
        fpz::scene::Scene::parse(fpz::scene::CN5_1_ELASTIC, "builtin", Path::new(".")).unwrap();
    fpz::run::run(&scene, &dir, 1).unwrap();
    let field = StepField::read(&dir.join("fields.vtu")).unwrap();
    let sampler = Sampler::new(&field.mesh).unwrap();
    assert!(sampler.interface.is_none());
    // Every node within the profile window: the sample equals the nodal value.
    let mut n = 0;
    for (k, p) in field.mesh.nodes.iter().enumerate() {
        if p[0].abs() <= 10.0 && p[1] >= 3.0 && p[1] <= 40.0 {
            let v = sampler.sample(&field.displacement, *p, Side::None).unwrap();
            let u = field.displacement[k];
            assert!(
                (v[0] - u[0]).abs() < 1e-12 && (v[1] - u[1]).abs() < 1e-12,
                "node {k}"
            );
            n += 1;
        }
    }
    assert!(n > 100, "{n} nodes checked");
    // The profile CLI path at y = H/2 (a node row), x = 0 (a node column).
    let h2 = 62.46 / 2.0;
    let o = ProfileOptions {
        from: "zero".into(),
        to: "final".into(),
        horizontal: vec![h2],
        vertical: vec![0.0],
        xrange: (-10.0, 10.0),
        yrange: None,
        spacing: 0.5,
    };
    run_profile(&dir, &dir.join("prof"), &o).unwrap();
    let rows = read_csv(&dir.join(format!("prof/profile_y{h2}.csv")));
    let mut matched = 0;
    for (x, y, dux, duy, side) in rows {
        assert_eq!(side, "none");
        if let Some(k) = field
            .mesh
            .nodes
            .iter()
            .position(|p| (p[0] - x).abs() < 1e-12 && (p[1] - y).abs() < 1e-12)
        {
            let u = field.displacement[k];
            assert!(
                (dux - u[0]).abs() < 1e-12 && (duy - u[1]).abs() < 1e-12,
                "x={x}"
            );
            matched += 1;
        }
    }
    assert!(matched >= 5, "{matched} profile points on nodes");
    let _ = std::fs::remove_dir_all(&dir);
}
