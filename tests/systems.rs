//! TEST GOAL: `fpz systems` reports, per line, each system's jump ± s and class and the RMS
//! differences FE − DIC and BPM − DIC, and each system's verdict, with the numbers a hand
//! computation gives; bad input is refused with exit 2, naming the path, writing nothing.
//!
//! SETUP: the FE run is the coarse cohesive CN5-1 run (h_min = 2, every step written); the
//! BPM run is synthetic (written by fpz's particle writer): 6 400 disks on a jittered 0.5 mm
//! grid over |x| < 20, 0 < y < 40, whose halves turn by ∓φ_k about the hinge (0, H = 40) plus a
//! translation t_k (loads 500, 900, 1000, 800 N: 0.9pre is step 2, the peak step 3), with a
//! summary giving the bond's openings δ_0 = 2 µm, δ_c = 20 µm and a peak crack state. The
//! DIC data are two tables (states A, B) on the FE mesh's nodes of four node rows near the
//! seed's lines, 0 < |x| ≤ 10: state k is the BPM's analytic field u_k plus a known
//! perturbation e (zero in A; in B ε c_i on u_x, c_i ∈ {−1, −0.6, …, 1} a fixed sequence).
//!
//! REFERENCES (computed here, by hand, from the inputs):
//! * the BPM's binned profile is exact for a field affine on each half and its interpolation
//!   at the DIC points too, so BPM − DIC at a point is −Δe: RMS = √(mean (ε c_i)²);
//! * the FE increment at a DIC point on a node is that node's Δu (read from the step files), so
//!   RMS(FE − DIC) = √(mean (Δu_k,node + Δe − Δu_FE,node)²);
//! * the DIC jump and opening: least-squares lines of each side over 0 < |x| ≤ b, their
//!   intercepts' difference and standard error √(s²_αL + s²_αR), s²_α = σ̂² (1/n + s̄²/S_ss),
//!   written out below on its own;
//! * the BPM jump 2 (sin φ_B − sin φ_A)(H − y), its opening 2 sin φ_B (H − y) (closed form);
//! * the verdict z = (δ − δ_c)/s from those numbers.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

use fpz::results::measured::ImportOptions;
use fpz::results::run_dir::RunDir;
use fpz::results::states::{choose, increment};
use fpz::results::systems::{run_systems, SystemsOptions};

mod common;
use common::cn5_1::builtin_cn5_1_coarse;
use common::particle_run::write_particle_steps;
use common::scratch::scratch_dir;

const H: f64 = 40.0;
const PHI: [f64; 4] = [1.0e-4, 3.0e-4, 4.0e-4, 6.0e-4];
const LOADS: [f64; 4] = [500.0, 900.0, 1000.0, 800.0];
const SEED_LINES: [f64; 4] = [3.9, 8.7, 15.9, 30.3];
/// The bond's openings (mm) in the BPM summary.
const BOND_D0: f64 = 0.002;
const BOND_DC: f64 = 0.02;
/// The DIC perturbation's amplitude (mm) and the jump band (mm).
const EPS: f64 = 1.0e-4;
const BAND: f64 = 6.0;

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

/// The FE run, shared by the tests of this binary.
fn fe_run() -> &'static Path {
    static RUN: OnceLock<PathBuf> = OnceLock::new();
    RUN.get_or_init(|| {
        let dir = scratch_dir("fe");
        let text = builtin_cn5_1_coarse() + "\n[output]\nvtk_every = 1\n";
        let scene = fpz::scene::Scene::parse(&text, "coarse", Path::new(".")).unwrap();
        assert!(fpz::run::run(&scene, &dir, 2).unwrap().failed.is_none());
        dir
    })
}

/// The synthetic BPM run (see the module docs).
fn bpm_run(name: &str) -> PathBuf {
    let dir = scratch_dir(name);
    write_particle_steps(&dir, 20261224, 4, u);
    let mut curve = String::from("step,load_N,cmod_mm\n");
    for (k, load) in LOADS.iter().enumerate() {
        curve.push_str(&format!(
            "{},{load:e},{:e}\n",
            k + 1,
            2.0 * PHI[k].sin() * H
        ));
    }
    std::fs::write(dir.join("curve.csv"), curve).unwrap();
    let summary = format!(
        r#"{{"law": {{"strength_opening_mm": {BOND_D0}, "critical_opening_mm": {BOND_DC}}},
            "peak": {{"load_N": 1000.0, "cmod_mm": {}, "step": 3, "traction_free_length_mm": 4.5,
                      "process_zone_length_mm": 12.0, "cohesionless_crack": true}}}}"#,
        2.0 * PHI[2].sin() * H
    );
    std::fs::write(dir.join("summary.json"), summary).unwrap();
    dir
}

/// The perturbation sequence c_i ∈ [−1, 1].
fn c(i: usize) -> f64 {
    ((i * 7) % 11) as f64 / 5.0 - 1.0
}

/// A DIC point: position, Δu_FE at its node, and the two states' u.
struct DicPoint {
    p: [f64; 2],
    fe_du: [f64; 2],
    a: [f64; 2],
    b: [f64; 2],
}

/// The DIC points (FE nodes of the node rows nearest the seed's lines, 0 < |x| ≤ 10), the
/// rows' y, and the FE increment's jump |Δu_x(face 1) − Δu_x(face 2)| at (0, y) per row.
fn dic_points(fe: &Path) -> (Vec<DicPoint>, Vec<f64>, Vec<Option<f64>>) {
    let rd = RunDir::open(fe).unwrap();
    let a = choose(&rd, "0.9pre".parse().unwrap(), "0.9pre").unwrap();
    let b = choose(&rd, "peak".parse().unwrap(), "peak").unwrap();
    let inc = increment(&a, &b).unwrap();
    let nodes = &inc.field_b.mesh.nodes;
    let mut rows: Vec<f64> = Vec::new();
    for &t in &SEED_LINES {
        let y = nodes
            .iter()
            .filter(|p| p[0].abs() <= 10.0 && p[0] != 0.0)
            .map(|p| p[1])
            .min_by(|p, q| (p - t).abs().total_cmp(&(q - t).abs()))
            .unwrap();
        rows.push(y);
    }
    let mut pts = Vec::new();
    for (k, p) in nodes.iter().enumerate() {
        if p[0] != 0.0 && p[0].abs() <= 10.0 && rows.contains(&p[1]) {
            let i = pts.len();
            let ua = u(1, *p);
            let ub = u(2, *p);
            pts.push(DicPoint {
                p: *p,
                fe_du: inc.du[k],
                a: ua,
                b: [ub[0] + EPS * c(i), ub[1]],
            });
        }
    }
    let fe_jumps = rows
        .iter()
        .map(|&y| {
            let faces: Vec<usize> = (0..nodes.len())
                .filter(|&k| nodes[k][0] == 0.0 && nodes[k][1] == y)
                .collect();
            (faces.len() == 2).then(|| (inc.du[faces[0]][0] - inc.du[faces[1]][0]).abs())
        })
        .collect();
    (pts, rows, fe_jumps)
}

fn write_dic(dir: &Path, pts: &[DicPoint]) -> (PathBuf, PathBuf) {
    let table = |f: &dyn Fn(&DicPoint) -> [f64; 2]| {
        let mut s = String::from("x,y,u,v\n");
        for d in pts {
            let v = f(d);
            s.push_str(&format!(
                "{:e},{:e},{:e},{:e}\n",
                d.p[0], d.p[1], v[0], v[1]
            ));
        }
        s
    };
    let (a, b) = (dir.join("dic_a.csv"), dir.join("dic_b.csv"));
    std::fs::write(&a, table(&|d| d.a)).unwrap();
    std::fs::write(&b, table(&|d| d.b)).unwrap();
    (a, b)
}

/// Least-squares line v ≈ α + β s: (α, s_α) with s²_α = σ̂² (1/n + s̄²/S_ss), σ̂² = RSS/(n − 2).
fn ols_intercept(s: &[f64], v: &[f64]) -> (f64, f64) {
    let n = s.len() as f64;
    let ms = s.iter().sum::<f64>() / n;
    let mv = v.iter().sum::<f64>() / n;
    let sss: f64 = s.iter().map(|x| (x - ms) * (x - ms)).sum();
    let beta: f64 = s
        .iter()
        .zip(v)
        .map(|(x, y)| (x - ms) * (y - mv))
        .sum::<f64>()
        / sss;
    let alpha = mv - beta * ms;
    let rss: f64 = s
        .iter()
        .zip(v)
        .map(|(x, y)| (y - alpha - beta * x).powi(2))
        .sum();
    (alpha, (rss / (n - 2.0) * (1.0 / n + ms * ms / sss)).sqrt())
}

/// The jump α_R − α_L across x = 0 over 0 < |x| ≤ BAND, and its standard error.
fn hand_jump(pts: &[(f64, f64)]) -> (f64, f64) {
    let side = |right: bool| -> (Vec<f64>, Vec<f64>) {
        pts.iter()
            .filter(|(x, _)| x.abs() <= BAND && (*x > 0.0) == right)
            .map(|&(x, v)| (x, v))
            .unzip()
    };
    let ((sl, vl), (sr, vr)) = (side(false), side(true));
    let ((al, el), (ar, er)) = (ols_intercept(&sl, &vl), ols_intercept(&sr, &vr));
    (ar - al, (el * el + er * er).sqrt())
}

fn options(fe: &Path, bpm: &Path, a: &Path, b: &Path, lines: &[f64]) -> SystemsOptions {
    SystemsOptions {
        fe: fe.to_path_buf(),
        bpm: bpm.to_path_buf(),
        dic: format!("{},{}", a.display(), b.display()),
        dic_curve: None,
        from: "0.9pre".into(),
        to: "peak".into(),
        lines: lines.to_vec(),
        import: ImportOptions::default(),
        rigid: false,
        line_tol: Some(1e-6),
        jump_band: BAND,
        xrange: None,
    }
}

fn f(v: &serde_json::Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

#[test]
fn the_comparison_matches_the_hand_computation() {
    let fe = fe_run();
    let bpm = bpm_run("numbers_bpm");
    let work = scratch_dir("numbers");
    let (pts, rows, fe_jumps) = dic_points(fe);
    let (a, b) = write_dic(&work, &pts);
    let out = work.join("out");
    // DIC's load–CMOD record: its peak is the row of the largest load.
    let curve = work.join("dic_curve.csv");
    std::fs::write(&curve, "cmod_mm,load_N\n0.01,100\n0.03,1400\n0.05,900\n").unwrap();
    let mut o = options(fe, &bpm, &a, &b, &rows);
    o.dic_curve = Some(curve);
    let r = run_systems(&o, &out).unwrap();
    let dic_peak = &r["systems"]["DIC"]["peak"];
    assert_eq!(
        (f(&dic_peak["load_N"]), f(&dic_peak["cmod_mm"])),
        (1400.0, 0.03)
    );
    let lines = r["lines"].as_array().unwrap();
    assert_eq!(lines.len(), 4);
    for (k, (line, &y)) in lines.iter().zip(&rows).enumerate() {
        let on: Vec<(usize, &DicPoint)> = pts
            .iter()
            .enumerate()
            .filter(|(_, d)| d.p[1] == y)
            .collect();
        let n = on.len() as f64;
        assert!(on.len() >= 6, "y = {y}: {} DIC points", on.len());
        // BPM − DIC: the BPM is exact, so the difference is the perturbation of B.
        let rms_bpm = (on.iter().map(|(i, _)| (EPS * c(*i)).powi(2)).sum::<f64>() / n).sqrt();
        let got = f(&line["bpm_minus_dic"]["rms_dux_mm"]);
        assert!(
            (got - rms_bpm).abs() < 1e-9 * EPS + 1e-12,
            "y = {y}: {got} vs {rms_bpm}"
        );
        assert_eq!(
            line["bpm_minus_dic"]["points"].as_u64(),
            Some(on.len() as u64)
        );
        // FE − DIC at the nodes.
        let rms_fe = (on
            .iter()
            .map(|(_, d)| (d.b[0] - d.a[0] - d.fe_du[0]).powi(2))
            .sum::<f64>()
            / n)
            .sqrt();
        let got = f(&line["fe_minus_dic"]["rms_dux_mm"]);
        assert!(
            (got / rms_fe - 1.0).abs() < 1e-9,
            "y = {y}: {got} vs {rms_fe}"
        );
        // The DIC jump of the increment and the opening of state B, with their errors.
        let (j, s) = hand_jump(
            &on.iter()
                .map(|(_, d)| (d.p[0], d.b[0] - d.a[0]))
                .collect::<Vec<_>>(),
        );
        let dic = &line["DIC"];
        assert_eq!(dic["jump_x_mm"].as_f64(), Some(0.0), "y = {y}");
        assert!(
            (f(&dic["jump_dux_mm"]) - j).abs() < 1e-12,
            "y = {y}: {dic} vs {j}"
        );
        assert!(
            (f(&dic["jump_std_error_mm"]) / s - 1.0).abs() < 1e-6,
            "{dic} vs {s}"
        );
        let (d, sd) = hand_jump(&on.iter().map(|(_, d)| (d.p[0], d.b[0])).collect::<Vec<_>>());
        assert!((f(&dic["opening_mm"]) - d).abs() < 1e-12);
        assert!((f(&dic["opening_std_error_mm"]) / sd - 1.0).abs() < 1e-6);
        // Classes against the bond: the opening's rule by hand.
        let class = |dl: f64, d0: f64, dc: f64, noise: f64| {
            if dl <= d0.max(noise) {
                "elastic"
            } else if dl < dc {
                "softening"
            } else {
                "cohesionless"
            }
        };
        assert_eq!(
            dic["class_vs_bpm_bond"].as_str(),
            Some(class(d, BOND_D0, BOND_DC, 3.0 * sd))
        );
        // The BPM: closed form, exact (s ~ rounding).
        let bj = 2.0 * (PHI[2].sin() - PHI[1].sin()) * (H - y);
        let bo = 2.0 * PHI[2].sin() * (H - y);
        let bl = &line["BPM"];
        assert!((f(&bl["jump_dux_mm"]) - bj).abs() < 1e-12, "{bl} vs {bj}");
        assert!((f(&bl["opening_mm"]) - bo).abs() < 1e-12, "{bl} vs {bo}");
        assert!(f(&bl["jump_std_error_mm"]) < 1e-12);
        assert_eq!(bl["class"].as_str(), Some(class(bo, BOND_D0, BOND_DC, 0.0)));
        // The FE jump: the difference of the two faces' nodes at (0, y).
        if let Some(fj) = fe_jumps[k] {
            let got = f(&line["FE"]["jump_dux_mm"]);
            assert!(
                (got.abs() - fj).abs() < 1e-12 + 1e-9 * fj,
                "y = {y}: {got} vs {fj}"
            );
        }
        assert_eq!(line["FE"]["jump_std_error_mm"].as_f64(), Some(0.0));
    }
    // The verdicts at the lowest line.
    let low: Vec<(f64, f64)> = pts
        .iter()
        .filter(|d| d.p[1] == rows[0])
        .map(|d| (d.p[0], d.b[0]))
        .collect();
    let (d, s) = hand_jump(&low);
    let sys = &r["systems"];
    for (key, dc) in [
        ("verdict_vs_bpm_bond", BOND_DC),
        ("verdict_vs_fe_law", f(&sys["FE"]["delta_c_mm"])),
    ] {
        let v = &sys["DIC"][key];
        assert!(
            (f(&v["z"]) - (d - dc) / s).abs() < 1e-6 * (1.0 + ((d - dc) / s).abs()),
            "{v}"
        );
        assert_eq!(v["cohesionless"].as_bool(), Some(d >= dc));
        assert_eq!(v["line_y_mm"].as_f64(), Some(rows[0]));
    }
    let bv = &sys["BPM"]["verdict"];
    let bo = 2.0 * PHI[2].sin() * (H - rows[0]);
    assert_eq!(bv["cohesionless"].as_bool(), Some(bo >= BOND_DC));
    assert!(
        bv["z"].is_null(),
        "noise-free BPM: an exact opening, no z: {bv}"
    );
    assert_eq!(sys["BPM"]["delta_c_mm"].as_f64(), Some(BOND_DC));
    assert_eq!(
        sys["BPM"]["model_state"]["cohesionless"].as_bool(),
        Some(true)
    );
    // FE: its summary's peak state, exact.
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(fe.join("summary.json")).unwrap()).unwrap();
    let fv = &sys["FE"]["verdict"];
    assert_eq!(fv["cohesionless"], summary["peak"]["cohesionless_crack"]);
    assert_eq!(sys["FE"]["peak"]["load_N"], summary["peak"]["load_N"]);
    assert_eq!(
        sys["FE"]["delta_c_mm"],
        summary["law"]["critical_opening_mm"]
    );
    // The page: self-contained, four panels and the load–CMOD chart, the verdict table.
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    assert_eq!(html.matches("<svg").count(), 5);
    assert!(!html.contains("http://") && !html.contains("https://") && !html.contains("<script"));
    for y in &rows {
        assert!(
            html.contains(&format!("id=\"panel-y{y}\"")),
            "panel y = {y}"
        );
    }
    assert!(html.contains("id=\"verdicts\"") && html.contains("id=\"crack-state\""));
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("comparison.json")).unwrap())
            .unwrap();
    // The file holds the returned report (floats as written: compare to rounding).
    assert_eq!(json["lines"].as_array().map(Vec::len), Some(4));
    for key in ["verdict_vs_fe_law", "verdict_vs_bpm_bond"] {
        let (a, b) = (&json["systems"]["DIC"][key], &sys["DIC"][key]);
        assert_eq!(a["cohesionless"], b["cohesionless"]);
        assert!((f(&a["z"]) / f(&b["z"]) - 1.0).abs() < 1e-12);
    }
}

/// With `rigid`, a rigid motion t + ω × x added to the DIC state B (no other perturbation) is
/// the least-squares motion of DIC − BPM, recovered to rounding, and BPM − DIC vanishes.
#[test]
fn the_rigid_motion_of_dic_against_the_bpm_is_removed() {
    let fe = fe_run();
    let bpm = bpm_run("rigid_bpm");
    let work = scratch_dir("rigid");
    let (mut pts, rows, _) = dic_points(fe);
    let (t, omega) = ([2.0e-3, -1.0e-3], 3.0e-5);
    for d in &mut pts {
        let ub = u(2, d.p);
        d.b = [ub[0] + t[0] - omega * d.p[1], ub[1] + t[1] + omega * d.p[0]];
    }
    let (a, b) = write_dic(&work, &pts);
    let mut o = options(fe, &bpm, &a, &b, &rows);
    o.rigid = true;
    let r = run_systems(&o, &work.join("out")).unwrap();
    let m = &r["rigid_motion"]["dic_minus_bpm"];
    assert!((f(&m["tx_mm"]) - t[0]).abs() < 1e-12, "{m}");
    assert!((f(&m["ty_mm"]) - t[1]).abs() < 1e-12, "{m}");
    assert!((f(&m["omega_rad"]) - omega).abs() < 1e-13, "{m}");
    for line in r["lines"].as_array().unwrap() {
        assert!(f(&line["bpm_minus_dic"]["rms_dux_mm"]) < 1e-12, "{line}");
        assert!(f(&line["bpm_minus_dic"]["rms_duy_mm"]) < 1e-12, "{line}");
    }
}

/// Runs `fpz systems ARGS -o out`; returns (exit code, stderr) and asserts out was not made.
fn refused(args: &[&str], out: &Path) -> (i32, String) {
    let o = Command::new(env!("CARGO_BIN_EXE_fpz"))
        .arg("systems")
        .args(args)
        .arg("-o")
        .arg(out)
        .output()
        .unwrap();
    assert!(!out.exists(), "{} was written", out.display());
    (
        o.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

#[test]
fn bad_inputs_are_refused_naming_the_path() {
    let fe = fe_run();
    let bpm = bpm_run("bad_bpm");
    let work = scratch_dir("bad");
    let (pts, _, _) = dic_points(fe);
    let (a, b) = write_dic(&work, &pts);
    let garbage = work.join("garbage.csv");
    std::fs::write(&garbage, "x,y,u,v\n1,2,three,4\n").unwrap();
    let missing = work.join("no_such_run");
    let dic = format!("{},{}", a.display(), b.display());
    let s = |p: &Path| p.display().to_string();
    // (--fe, --bpm, --dic, --dic-curve) and what the message must name.
    let run = |fe: &Path, bpm: &Path, dic: String, curve: Option<&Path>| {
        let mut v = vec![
            "--fe".into(),
            s(fe),
            "--bpm".into(),
            s(bpm),
            "--dic".into(),
            dic,
        ];
        if let Some(c) = curve {
            v.extend(["--dic-curve".into(), s(c)]);
        }
        v
    };
    let missing_dic = work.join("missing.csv");
    let cases: Vec<(Vec<String>, String)> = vec![
        (
            run(&missing, &bpm, dic.clone(), None),
            format!("--fe: {}", s(&missing)),
        ),
        (run(fe, fe, dic.clone(), None), format!("--bpm {}", s(fe))),
        (
            run(&bpm, &bpm, dic.clone(), None),
            format!("--fe {}", s(&bpm)),
        ),
        (
            run(fe, &bpm, format!("{},{}", s(&a), s(&missing_dic)), None),
            format!("--dic: {}", s(&missing_dic)),
        ),
        (
            run(fe, &bpm, s(&garbage), None),
            format!("--dic: {}", s(&garbage)),
        ),
        (
            run(fe, &bpm, dic.clone(), Some(&garbage)),
            format!("--dic-curve: {}", s(&garbage)),
        ),
    ];
    for (i, (args, names)) in cases.iter().enumerate() {
        let out = work.join(format!("out{i}"));
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let (code, err) = refused(&args, &out);
        assert_eq!(code, 2, "case {i}: {err}");
        assert!(
            err.contains(names.as_str()),
            "case {i}: `{err}` does not name {names}"
        );
    }
}
