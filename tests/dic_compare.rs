//! TEST GOAL: `fpz compare` reads `fpz dic` output directly, end to end through the binary:
//!   `fpz solve` → `fpz dic synth --from-run` → `fpz dic --mm-per-px --origin-mm` → `fpz compare
//!   --measured DIC=dic.csv` (the CSV's `x_mm … v_mm` columns, model frame, its masked rows with
//!   `nan` displacements skipped). At the rendered step the difference DIC − model is the DIC
//!   noise; a wrong step and a field scaled by 1.1 are detected; the measured crack opening
//!   matches the model's.
//!
//! SETUP: the cohesive CN5-1 beam at h_min = 2 mm, h_max = 8 mm (every step written; step 24 is
//!   post-peak, CMOD 46.5 µm). Camera 400 × 300 px at 0.03 mm/px centred on (0, 9) mm (x from −6
//!   to 6 mm, y from 4.5 to 13.5 mm: above the notch, the crack x = 0 runs through the image), 5 px
//!   speckles, 1 % noise, 8 bit. DIC: 31 px subsets, 10 px step, mask: the 33 px wide strip
//!   around the crack (columns 183–216) so no accepted subset straddles the crack (the grid points
//!   there are `masked`). Compare: zero → step:N, `--rigid`, every measured row a line.
//!
//! REFERENCES: σ, the DIC noise std per point, predicted from the reference image: the RMS over
//!   the accepted points of `RefSubset::noise_std` (Gauss–Newton error propagation of 1 % image
//!   noise through each 31 px subset, σ √(2 max([H⁻¹]_uu, [H⁻¹]_vv)); ≈ 7.6 mpx here). The model
//!   field is the one the renderer used, so at the right step RMS(DIC − model) ≈ σ (bound 1.3 σ).
//!   Wrong step (20, 28 instead of 24): the two crack faces move relative to each other by the
//!   change of the opening (≈ 6 µm ≈ 200 mpx); one rigid motion cannot absorb that, so RMS ≥ 4 σ.
//!   Scaled field (×1.1): the non-rigid part (opening ≈ 1 px) grows 10 %, RMS ≥ 3 σ, and the
//!   measured openings are 1.1 × the model's (mean ratio within 0.03). Opening at the right step:
//!   the measured opening of each line against the same line fits applied to the model's own
//!   values at the accepted points (so the estimator's bias cancels), with σ_jump the std of a
//!   side's straight-line fit extrapolated to the crack (var = σ² aᵀρa, ρ the pixels shared by
//!   neighbouring subsets, both sides added): worst ≤ 4.5 σ_jump, RMS ≤ 1.6 σ_jump,
//!   |mean| ≤ σ_jump.

use std::path::{Path, PathBuf};
use std::process::Command;

use std::fmt::Write as _;

use fpz::dic::image_io::{write_grey, GreyImage};
use fpz::results::field_sampler::Sampler;
use fpz::results::measured::columns::Unit;
use fpz::results::measured::table::read_str;
use fpz::results::measured::{load, ImportOptions};
use serde_json::Value;

mod common;
use common::cn5_1::builtin_cn5_1_coarse;
use common::scratch::scratch_dir;

const FPZ: &str = env!("CARGO_BIN_EXE_fpz");
const MM_PER_PX: f64 = 0.03;
const W: usize = 400;
const H: usize = 300;
const CENTRE: [f64; 2] = [0.0, 9.0];
/// Image noise: 1 % of the 8-bit range, as `fpz dic synth --noise 0.01` renders it.
const NOISE: f64 = 0.01;
const STEP: usize = 24;

fn fpz(cwd: &Path, args: &[&str]) -> String {
    let o = Command::new(FPZ)
        .args(args)
        .current_dir(cwd)
        .output()
        .expect("fpz runs");
    assert!(
        o.status.success(),
        "fpz {args:?}: exit {:?}\n{}",
        o.status.code(),
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn origin_mm() -> String {
    // The model point of pixel (0, 0): the image centre is ((W−1)/2, (H−1)/2).
    let ox = CENTRE[0] - MM_PER_PX * 0.5 * (W as f64 - 1.0);
    let oy = CENTRE[1] + MM_PER_PX * 0.5 * (H as f64 - 1.0);
    format!("{ox},{oy}")
}

/// Renders step `step` of `run` (displacements × `scale`) and correlates it: returns the CSV.
fn measure(d: &Path, step: usize, scale: f64, tag: &str) -> PathBuf {
    let (r, c, csv) = (
        format!("{tag}_r.png"),
        format!("{tag}_c.png"),
        format!("{tag}.csv"),
    );
    let centre = format!("{},{}", CENTRE[0], CENTRE[1]);
    fpz(
        d,
        &[
            "dic",
            "synth",
            "--from-run",
            "run",
            "--step",
            &step.to_string(),
            "--scale",
            &scale.to_string(),
            "--mm-per-px",
            &MM_PER_PX.to_string(),
            "--centre-mm",
            &centre,
            "--width",
            &W.to_string(),
            "--height",
            &H.to_string(),
            "--noise",
            &NOISE.to_string(),
            "--ref",
            &r,
            "--cur",
            &c,
        ],
    );
    fpz(
        d,
        &[
            "dic",
            &r,
            &c,
            "--mask",
            "mask.png",
            "--mm-per-px",
            &MM_PER_PX.to_string(),
            "--origin-mm",
            &origin_mm(),
            "-o",
            &csv,
        ],
    );
    d.join(csv)
}

/// The model's displacement at step `step` at the accepted points of a DIC CSV, as a CSV in
/// the model frame (what a perfect measurement on the same points would report).
fn model_at_points(d: &Path, csv: &Path, step: usize) -> PathBuf {
    let field = fpz::dic::run_field::read_step(&d.join("run"), step).unwrap();
    let sampler = Sampler::new(&field.mesh).unwrap();
    let mut s = String::from("x_mm,y_mm,u_mm,v_mm\n");
    for p in csv_points(csv) {
        let u = sampler
            .sample(&field.displacement, p, sampler.side_of(p[0]))
            .unwrap();
        let _ = writeln!(s, "{:e},{:e},{:e},{:e}", p[0], p[1], u[0], u[1]);
    }
    let path = d.join(format!("model_step{step}.csv"));
    std::fs::write(&path, s).unwrap();
    path
}

/// `fpz compare run --measured DIC=csv [--measured MODEL=model] --from zero --to step:N --rigid`.
fn compare(d: &Path, csv: &Path, model: Option<&Path>, step: usize, tag: &str) -> Value {
    let out = format!("cmp_{tag}");
    let mut sources = vec![format!("DIC={}", csv.display())];
    if let Some(m) = model {
        sources.push(format!("MODEL={}", m.display()));
    }
    let mut args: Vec<&str> = vec!["compare", "run"];
    for s in &sources {
        args.extend(["--measured", s]);
    }
    let to = format!("step:{step}");
    args.extend(["--from", "zero", "--to", &to, "--rigid", "-o", &out]);
    fpz(d, &args);
    serde_json::from_str(&std::fs::read_to_string(d.join(out).join("compare.json")).unwrap())
        .unwrap()
}

/// The predicted DIC noise std (px) at the accepted points of a DIC CSV: the RMS of each
/// 31 px reference subset's `noise_std` for the rendered image noise.
fn predicted_sigma_px(reference: &Path, csv: &Path) -> f64 {
    use fpz::dic::bspline::{BSpline, NodeGradients};
    let f = fpz::dic::image_io::read_grey(reference).unwrap();
    let nodes = NodeGradients::new(&BSpline::new(&f));
    let text = std::fs::read_to_string(csv).unwrap();
    let var: Vec<f64> = text
        .lines()
        .skip(1)
        .filter(|l| l.ends_with(",ok"))
        .map(|l| {
            let c: Vec<usize> = l.split(',').take(2).map(|v| v.parse().unwrap()).collect();
            let sub = fpz::dic::icgn::RefSubset::square_nodes(
                &nodes,
                [c[0], c[1]],
                15,
                fpz::dic::shape_function::ShapeFunction::Affine,
            )
            .unwrap();
            sub.noise_std(NOISE * f.max_value).powi(2)
        })
        .collect();
    (var.iter().sum::<f64>() / var.len() as f64).sqrt()
}

/// The (x_mm, y_mm) of the accepted points of a DIC CSV.
fn csv_points(csv: &Path) -> Vec<[f64; 2]> {
    let text = std::fs::read_to_string(csv).unwrap();
    let head: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    let col = |n: &str| head.iter().position(|h| *h == n).unwrap();
    let (cx, cy) = (col("x_mm"), col("y_mm"));
    text.lines()
        .skip(1)
        .filter(|l| l.ends_with(",ok"))
        .map(|l| {
            let c: Vec<&str> = l.split(',').collect();
            [c[cx].parse().unwrap(), c[cy].parse().unwrap()]
        })
        .collect()
}

/// (RMS of Δu_x, of Δu_y) over all points of source `k`, in px.
fn rms_px(r: &Value, k: usize) -> [f64; 2] {
    let a = &r["sources"][k]["all_points"];
    [
        a["rms_dux_mm"].as_f64().unwrap() / MM_PER_PX,
        a["rms_duy_mm"].as_f64().unwrap() / MM_PER_PX,
    ]
}

/// Per line of source `k`: (y, measured opening, its standard error, model opening), mm.
fn openings(r: &Value, k: usize) -> Vec<[f64; 4]> {
    r["sources"][k]["lines"]
        .as_array()
        .unwrap()
        .iter()
        .filter_map(|l| {
            Some([
                l["y_mm"].as_f64()?,
                l["measured"]["jump_dux_mm"].as_f64()?,
                l["measured"]["jump_std_error_mm"].as_f64()?,
                l["model"]["jump_dux_mm"].as_f64()?,
            ])
        })
        .collect()
}

#[test]
fn compare_reads_fpz_dic_output_and_detects_wrong_steps() {
    let d = scratch_dir("compare");
    let scene = builtin_cn5_1_coarse() + "\n[output]\nvtk_every = 1\n";
    std::fs::write(d.join("coarse.toml"), scene).unwrap();
    fpz(&d, &["solve", "coarse.toml", "-o", "run"]);
    assert!(d.join(format!("run/steps/step_{STEP:05}.vtu")).is_file());

    // The mask: zero on the strip around the crack (image column of x = 0: 199.5).
    let mut mask = GreyImage::filled(W, H, 255.0, 255.0);
    for j in 0..H {
        for i in 183..=216 {
            mask.data[j * W + i] = 0.0;
        }
    }
    write_grey(&d.join("mask.png"), &mask, 8).unwrap();

    let csv = measure(&d, STEP, 1.0, "true");
    let text = std::fs::read_to_string(&csv).unwrap();
    let rows = text.lines().count() - 1;
    let masked = text.lines().filter(|l| l.ends_with(",masked")).count();
    let ok = text.lines().filter(|l| l.ends_with(",ok")).count();
    assert!(masked >= 100, "{masked} masked rows"); // 4 grid columns × 27 rows
    assert!(ok > 800, "{ok} of {rows} accepted");
    assert!(text.contains("nan"), "masked rows carry nan displacements");

    // The .vtu beside the CSV (nodes and displacements in mm, `status` point data) imports to
    // the same points and values.
    let o = ImportOptions::default();
    let (from_csv, from_vtu) = (
        load(&csv.display().to_string(), &o).unwrap(),
        load(&csv.with_extension("vtu").display().to_string(), &o).unwrap(),
    );
    assert_eq!(from_csv.xy.len(), ok);
    assert_eq!(from_vtu.xy.len(), ok);
    for i in 0..ok {
        for c in 0..2 {
            assert!((from_csv.xy[i][c] - from_vtu.xy[i][c]).abs() < 1e-9);
            assert!((from_csv.du[i][c] - from_vtu.du[i][c]).abs() < 1e-12);
        }
    }

    // Right step: only the DIC noise remains. MODEL: the model's own values at the accepted
    // points, so the jump estimator's bias on this field (line fits across the element edge at
    // x = ±1 mm) is known.
    let sigma = predicted_sigma_px(&d.join("true_r.png"), &csv);
    let model = model_at_points(&d, &csv, STEP);
    let r = compare(&d, &csv, Some(&model), STEP, "right");
    let src = &r["sources"][0];
    assert_eq!(
        src["points"].as_u64(),
        Some(ok as u64),
        "flagged rows skipped"
    );
    assert_eq!(src["points_outside_mesh"].as_u64(), Some(0));
    let exact = rms_px(&r, 1);
    assert!(exact[0] < 1e-9 && exact[1] < 1e-9, "frame: {exact:?}");
    let right = rms_px(&r, 0);
    println!(
        "step {STEP}: RMS(DIC − model) = {:.2}, {:.2} mpx (σ = {:.1} mpx), rigid motion {}",
        1e3 * right[0],
        1e3 * right[1],
        1e3 * sigma,
        src["rigid_motion"]
    );
    assert!(right[0] <= 1.3 * sigma && right[1] <= 1.3 * sigma);
    let (open, open_model) = (openings(&r, 0), openings(&r, 1));
    assert_eq!(open.len(), open_model.len());
    assert!(open.len() >= 25, "{} lines with an opening", open.len());
    // Predicted std of a measured opening: each side's straight-line fit over the points
    // 0 < |x| ≤ 2 mm (the jump band) extrapolated to x = 0, α = Σ a_k u_k with the least-squares
    // weights a_k = 1/n − x̄ (x_k − x̄)/Sxx, so var α = σ² Σ_kl a_k a_l ρ_kl. Neighbouring points
    // share pixels of their 31 px subsets: ρ_kl = max(0, 1 − |x_k − x_l| / 31 px), the shared
    // fraction (points of a row differ in x only). The two sides share none (the masked strip
    // is 33 px wide); their variances add.
    let row_y = open[open.len() / 2][0];
    let xs: Vec<f64> = csv_points(&csv)
        .into_iter()
        .filter(|p| (p[1] - row_y).abs() < 1e-9 && p[0].abs() <= 2.0)
        .map(|p| p[0])
        .collect();
    let side_var = |x: Vec<f64>| {
        let n = x.len() as f64;
        let m = x.iter().sum::<f64>() / n;
        let sxx = x.iter().map(|v| (v - m).powi(2)).sum::<f64>();
        let a: Vec<f64> = x.iter().map(|v| 1.0 / n - m * (v - m) / sxx).collect();
        let rho = |d_mm: f64| (1.0 - d_mm.abs() / (31.0 * MM_PER_PX)).max(0.0);
        let mut var = 0.0;
        for (ak, xk) in a.iter().zip(&x) {
            for (al, xl) in a.iter().zip(&x) {
                var += ak * al * rho(xk - xl);
            }
        }
        var
    };
    let sigma_jump = sigma
        * MM_PER_PX
        * (side_var(xs.iter().copied().filter(|&x| x > 0.0).collect())
            + side_var(xs.iter().copied().filter(|&x| x < 0.0).collect()))
        .sqrt();
    let mut err = Vec::new();
    for (&[y, m, s, model], &[_, fit, _, _]) in open.iter().zip(&open_model) {
        println!(
            "y = {y:.3} mm: opening {:.2} ± {:.2} µm, same fit on the model {:.2} µm, model \
             faces {:.2} µm",
            1e3 * m,
            1e3 * s,
            1e3 * fit,
            1e3 * model
        );
        err.push(m - fit);
    }
    let worst = err.iter().fold(0.0f64, |a, e| a.max(e.abs()));
    let mean = err.iter().sum::<f64>() / err.len() as f64;
    let rms = (err.iter().map(|e| e * e).sum::<f64>() / err.len() as f64).sqrt();
    println!(
        "opening error: worst {:.2}, rms {:.2}, mean {:.3} µm; predicted std {:.2} µm ({} points \
         in the band)",
        1e3 * worst,
        1e3 * rms,
        1e3 * mean,
        1e3 * sigma_jump,
        xs.len()
    );
    assert!(worst <= 4.5 * sigma_jump && rms <= 1.6 * sigma_jump);
    assert!(mean.abs() <= sigma_jump);

    // Wrong steps: the change of the opening is not a rigid motion.
    for wrong in [20, 28] {
        let rw = rms_px(&compare(&d, &csv, None, wrong, &format!("step{wrong}")), 0);
        println!(
            "model step {wrong}: RMS {:.1}, {:.1} mpx",
            1e3 * rw[0],
            1e3 * rw[1]
        );
        assert!(rw[0].max(rw[1]) >= 4.0 * sigma);
    }

    // A field scaled by 1.1 against the true model step.
    let scaled = measure(&d, STEP, 1.1, "scaled");
    let model = model_at_points(&d, &scaled, STEP);
    let rs = compare(&d, &scaled, Some(&model), STEP, "scaled");
    let s = rms_px(&rs, 0);
    println!("scaled ×1.1: RMS {:.1}, {:.1} mpx", 1e3 * s[0], 1e3 * s[1]);
    assert!(s[0].max(s[1]) >= 3.0 * sigma);
    let ratios: Vec<f64> = openings(&rs, 0)
        .iter()
        .zip(openings(&rs, 1))
        .map(|(m, f)| m[1] / f[1])
        .collect();
    let mean = ratios.iter().sum::<f64>() / ratios.len() as f64;
    println!("scaled ×1.1: mean measured / model opening {mean:.4}");
    assert!((mean - 1.1).abs() <= 0.03);
    std::fs::remove_dir_all(&d).unwrap();
}

/// fpz dic's CSV without a calibration: `x, y, u, v` are pixels (not the default mm); flagged
/// rows (`nan`) are skipped and counted; with a calibration the mm columns are read.
#[test]
fn fpz_dic_csv_columns() {
    let p = Path::new("dic.csv");
    let plain = "x,y,u,v,dudx,dudy,dvdx,dvdy,zncc,iterations,status\n\
                 15,15,0.5,-1.25,0,0,0,0,0.99,3,ok\n\
                 25,15,nan,nan,nan,nan,nan,nan,0.2,0,low_correlation\n\
                 35,15,0.75,-1,0,0,0,0,0.99,3,ok\n";
    let r = read_str(p, plain).unwrap();
    assert_eq!(r.coord_unit, Some(Unit::Px));
    assert_eq!(r.disp_unit, Some(Unit::Px));
    assert_eq!(r.xy, vec![[15.0, 15.0], [35.0, 15.0]]);
    assert_eq!(r.uv, vec![[0.5, -1.25], [0.75, -1.0]]);
    assert_eq!(r.line, vec![2, 4]);
    assert_eq!(r.skipped, 1);
    let cal = "x,y,u,v,x_mm,y_mm,u_mm,v_mm,dudx,dudy,dvdx,dvdy,zncc,iterations,status\n\
               15,15,0.5,-1.25,-5.5,13,0.015,0.0375,0,0,0,0,0.99,3,ok\n\
               25,15,nan,nan,-5.2,13,nan,nan,nan,nan,nan,nan,0,0,masked\n";
    let r = read_str(p, cal).unwrap();
    assert_eq!(r.coord_unit, Some(Unit::Mm));
    assert_eq!(r.disp_unit, Some(Unit::Mm));
    assert_eq!(r.xy, vec![[-5.5, 13.0]]);
    assert_eq!(r.uv, vec![[0.015, 0.0375]]);
    // Every row flagged: an error that says so.
    let none = "x,y,u,v,zncc,status\n1,2,nan,nan,0,masked\n";
    let e = read_str(p, none).unwrap_err().to_string();
    assert!(e.contains("status"), "{e}");
    // Two columns of one role in the same unit stay an error.
    let e = read_str(p, "x,y,u,v,x\n1,2,3,4,5\n")
        .unwrap_err()
        .to_string();
    assert!(e.contains("a second `x` column"), "{e}");
}
