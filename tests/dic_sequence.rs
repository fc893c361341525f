//! TEST GOAL: sequence mode with `--incremental` writes, beside each increment (image k against
//!   image k−1), the accumulated total of every reference material point,
//!   total_k(X) = total_{k−1}(X) + inc_k(x_{k−1}(X)), and that total matches the renderer's
//!   ground truth u_k(X); summing the increments at the fixed grid points instead (ignoring that
//!   the material moved) is measurably wrong.
//!
//! SETUP: four 320 × 240 px 16-bit noise-free images of one speckle pattern (5 px speckles),
//!   rendered by the library at exactly back-mapped positions under
//!   u_k(X) = t_k + E_k (X − c) + (a_k (Y − c_y)², 0), c the image centre, k = 1, 2, 3:
//!   t = (2.0, −1.0), (4.1, −2.2), (6.0, −3.1) px; (ε_xx, ε_yy, ε_xy) = (0.8, −0.4, 0.2) %,
//!   (1.6, −0.7, 0.4) %, (2.4, −1.1, 0.5) %; a_k = 6e-6 k /px. `fpz dic ref i1 i2 i3 -o seq
//!   --incremental`, 31 px subsets, 10 px step.
//!
//! REFERENCES: the analytic u_k (ground truth). Error budget of a total: each link adds its
//!   IC-GN error (noise-free 16-bit: ≈ 1 mpx std as measured — an observed figure, not a
//!   prediction; tests/dic_translation.rs asserts ≤ 2 mpx on 8-bit images) and the affine
//!   subset's bias on the quadratic term (a_k × mean of (Y − Y_c)² over the subset, ≈ 80 a_k ≈
//!   0.5 k mpx); the blend of the corners' affine predictions is exact for the affine part. So
//!   RMS ≤ 3 mpx and |mean| ≤ 2 mpx for every k. The naive sum at fixed grid points misses
//!   ∇inc_k · total_{k−1} ≈ 0.008 × (2–5 px) ≈ 15–40 mpx: its RMS must exceed 3× the accumulated
//!   one's for k = 2, 3. With `--shape quadratic`: RMS and mean bounds × √3.5 (its noise factor),
//!   and the totals' ∂²u/∂y² = 2 a_k (chain rule through the increments) within 4.4e-6 /px
//!   (0.5 mpx at a subset's edge).

use std::path::Path;
use std::process::Command;

use fpz::dic::image_io::write_grey;
use fpz::dic::render::{pattern_for, render, Camera};
use fpz::dic::speckle::SpeckleSpec;
use fpz::dic::synth_field::DisplacementField;

mod common;
use common::scratch::scratch_dir;

const W: usize = 320;
const H: usize = 240;

struct Load {
    t: [f64; 2],
    e: [f64; 3],
    a: f64,
}

impl DisplacementField for Load {
    fn displacement(&self, p: [f64; 2]) -> [f64; 2] {
        let c = [0.5 * (W as f64 - 1.0), 0.5 * (H as f64 - 1.0)];
        let (dx, dy) = (p[0] - c[0], p[1] - c[1]);
        [
            self.t[0] + self.e[0] * dx + self.e[2] * dy + self.a * dy * dy,
            self.t[1] + self.e[2] * dx + self.e[1] * dy,
        ]
    }
}

fn loads() -> [Load; 3] {
    [
        Load {
            t: [2.0, -1.0],
            e: [0.008, -0.004, 0.002],
            a: 6e-6,
        },
        Load {
            t: [4.1, -2.2],
            e: [0.016, -0.007, 0.004],
            a: 12e-6,
        },
        Load {
            t: [6.0, -3.1],
            e: [0.024, -0.011, 0.005],
            a: 18e-6,
        },
    ]
}

/// Rows of a DIC CSV: (x, y, u, v, ok).
fn rows(path: &Path) -> Vec<(f64, f64, f64, f64, bool)> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let st = head.iter().position(|h| *h == "status").unwrap();
    lines
        .map(|l| {
            let c: Vec<&str> = l.split(',').collect();
            let f = |i: usize| c[i].parse::<f64>().unwrap();
            (f(0), f(1), f(2), f(3), c[st] == "ok")
        })
        .collect()
}

#[test]
fn incremental_sequence_accumulates_totals_per_material_point() {
    incremental_sequence("affine", 3e-3, 2e-3);
}

/// The quadratic shape: the totals' second derivatives compose by the chain rule; its noise
/// is √3.5 × the affine one per link (uniform texture, `fpz::dic::shape_function`), while the
/// curvature bias of the affine budget (≤ 1.5 mpx) is gone.
#[test]
fn incremental_sequence_accumulates_totals_quadratic() {
    let k = 3.5f64.sqrt();
    let tot = incremental_sequence("quadratic", 3e-3 * k, 2e-3 * k);
    // ∂²u/∂y² of the total at image k is 2 a_k (u_x has a_k (Y − c_y)²; the other second
    // derivatives vanish): the mean over the accepted totals within 4.4e-6 /px, a curvature
    // that moves a subset's edge (h = 15 px) by ½ · 4.4e-6 · h² ≈ 0.5 mpx, the interpolation
    // accuracy. Each increment adds 1.2e-5: dropping the previous totals' curvature, or
    // adding the increments' without the chain rule's F, would miss by ≥ that much at k = 3 and
    // by ≈ 2 a_k × (F − I)-sized terms respectively (the latter below this resolution).
    for (k, (l, d2)) in loads().iter().zip(tot).enumerate() {
        println!(
            "image {}: mean d2udy2 of the totals {d2:.3e}, exact {:.3e}",
            k + 1,
            2.0 * l.a
        );
        assert!((d2 - 2.0 * l.a).abs() <= 4.4e-6, "image {}: {d2}", k + 1);
    }
}

/// Runs the sequence with `--shape shape`, checks the totals against the truth (RMS ≤ `rms_max`,
/// |mean| ≤ `mean_max`) and the naive sum's error; returns per image the mean `d2udy2` of the
/// accepted totals (NaN if the CSV has no such column).
fn incremental_sequence(shape: &str, rms_max: f64, mean_max: f64) -> Vec<f64> {
    let d = scratch_dir(&format!("sequence-{shape}"));
    let mut cam = Camera::new(W, H);
    cam.bits = 16;
    let spec = SpeckleSpec {
        diameter: 5.0,
        density: 0.015,
        seed: 3,
    };
    let pat = pattern_for(&cam, &spec, 30.0);
    write_grey(&d.join("i0.png"), &render(&pat, None, &cam), 16).unwrap();
    let loads = loads();
    for (k, l) in loads.iter().enumerate() {
        let img = render(&pat, Some(l), &cam);
        write_grey(&d.join(format!("i{}.png", k + 1)), &img, 16).unwrap();
    }
    let o = Command::new(env!("CARGO_BIN_EXE_fpz"))
        .args([
            "dic",
            "i0.png",
            "i1.png",
            "i2.png",
            "i3.png",
            "-o",
            "seq",
            "--incremental",
            "--shape",
            shape,
        ])
        .current_dir(&d)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let seq = d.join("seq");
    for k in 0..3 {
        assert!(seq.join(format!("{k:05}_i{}_total.vtu", k + 1)).is_file());
    }
    // The first total is the first increment.
    assert_eq!(
        std::fs::read_to_string(seq.join("00000_i1.csv")).unwrap(),
        std::fs::read_to_string(seq.join("00000_i1_total.csv")).unwrap()
    );

    let mut d2udy2 = Vec::new();
    let mut naive: Vec<[f64; 2]> = Vec::new();
    let mut naive_ok: Vec<bool> = Vec::new();
    for (k, l) in loads.iter().enumerate() {
        let inc = rows(&seq.join(format!("{k:05}_i{}.csv", k + 1)));
        let tot_path = seq.join(format!("{k:05}_i{}_total.csv", k + 1));
        let tot = rows(&tot_path);
        d2udy2.push(column_mean_ok(&tot_path, "d2udy2"));
        assert_eq!(inc.len(), tot.len());
        if naive.is_empty() {
            naive = vec![[0.0; 2]; inc.len()];
            naive_ok = vec![true; inc.len()];
        }
        let (mut e, mut en) = (Vec::new(), Vec::new());
        for (i, (t, r)) in tot.iter().zip(&inc).enumerate() {
            naive[i][0] += r.2;
            naive[i][1] += r.3;
            naive_ok[i] &= r.4;
            let g = l.displacement([t.0, t.1]);
            if t.4 {
                e.push([t.2 - g[0], t.3 - g[1]]);
            }
            if naive_ok[i] {
                en.push([naive[i][0] - g[0], naive[i][1] - g[1]]);
            }
        }
        let stats = |e: &[[f64; 2]]| {
            let n = e.len() as f64;
            let mean = [0, 1].map(|c| e.iter().map(|v| v[c]).sum::<f64>() / n);
            let rms = [0, 1].map(|c| (e.iter().map(|v| v[c] * v[c]).sum::<f64>() / n).sqrt());
            (mean, rms)
        };
        let ((mean, rms), (nmean, nrms)) = (stats(&e), stats(&en));
        println!(
            "image {}: {} of {} totals ok; error mean ({:.2}, {:.2}) rms ({:.2}, {:.2}) mpx; \
             naive sum mean ({:.2}, {:.2}) rms ({:.2}, {:.2}) mpx",
            k + 1,
            e.len(),
            tot.len(),
            1e3 * mean[0],
            1e3 * mean[1],
            1e3 * rms[0],
            1e3 * rms[1],
            1e3 * nmean[0],
            1e3 * nmean[1],
            1e3 * nrms[0],
            1e3 * nrms[1]
        );
        assert!(e.len() as f64 >= 0.8 * tot.len() as f64);
        for c in 0..2 {
            assert!(rms[c] <= rms_max && mean[c].abs() <= mean_max);
        }
        if k > 0 {
            assert!(nrms[0].max(nrms[1]) >= 3.0 * rms[0].max(rms[1]));
        }
    }
    std::fs::remove_dir_all(&d).unwrap();
    d2udy2
}

/// The mean of column `name` over the `ok` rows of a DIC CSV; NaN without that column.
fn column_mean_ok(path: &Path, name: &str) -> f64 {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let st = head.iter().position(|h| *h == "status").unwrap();
    let Some(c) = head.iter().position(|h| *h == name) else {
        return f64::NAN;
    };
    let v: Vec<f64> = lines
        .map(|l| l.split(',').collect::<Vec<_>>())
        .filter(|r| r[st] == "ok")
        .map(|r| r[c].parse::<f64>().unwrap())
        .collect();
    v.iter().sum::<f64>() / v.len() as f64
}
