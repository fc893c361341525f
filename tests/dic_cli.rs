// TEST GOAL: the `fpz dic` command line end to end: `fpz dic synth` writes an image pair whose
//   translation `fpz dic` recovers from its CSV (image convention, Lagrangian u), the `.vtu` is
//   written beside the CSV, and bad input (missing image, unknown extension, mismatched sizes,
//   an unknown `--shape`, an image too small for the subset) exits with code 2 and writes
//   nothing.
// SETUP: 240 × 200 px 8-bit images, 5 px speckles, noise-free, translation (0.3, −1.2) px;
//   31 px subsets, 10 px step.
// REFERENCES: the imposed translation (renderer ground truth); bias bound 1 mpx + 3 × the
//   noise-free scatter (≈ 1 mpx, see tests/dic_translation.rs) / √n → 2 mpx.

use std::path::PathBuf;
use std::process::Command;

mod common;
use common::scratch::scratch_dir;

fn fpz(args: &[&str], cwd: &PathBuf) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_fpz"))
        .args(args)
        .current_dir(cwd)
        .output()
        .unwrap()
}

#[test]
fn synth_then_correlate_recovers_the_translation() {
    let d = scratch_dir("ok");
    let o = fpz(
        &[
            "dic",
            "synth",
            "--width",
            "240",
            "--height",
            "200",
            "--translate",
            "0.3,-1.2",
            "--ref",
            "r.png",
            "--cur",
            "c.png",
        ],
        &d,
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let o = fpz(&["dic", "r.png", "c.png", "-o", "f.csv"], &d);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(d.join("f.vtu").is_file());
    let text = std::fs::read_to_string(d.join("f.csv")).unwrap();
    let mut lines = text.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(&head[..4], &["x", "y", "u", "v"]);
    let st = head.iter().position(|h| *h == "status").unwrap();
    let (mut su, mut sv, mut n) = (0.0, 0.0, 0);
    for l in lines {
        let c: Vec<&str> = l.split(',').collect();
        if c[st] == "ok" {
            su += c[2].parse::<f64>().unwrap();
            sv += c[3].parse::<f64>().unwrap();
            n += 1;
        }
    }
    assert!(n > 200, "{n} accepted points");
    let (mu, mv) = (su / n as f64, sv / n as f64);
    println!("mean u {mu:.5} (0.3), mean v {mv:.5} (−1.2) over {n} points");
    assert!((mu - 0.3).abs() <= 2e-3 && (mv + 1.2).abs() <= 2e-3);
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn bad_input_exits_2_and_writes_nothing() {
    let d = scratch_dir("bad");
    let o = fpz(&["dic", "nope.png", "alsonope.png", "-o", "f.csv"], &d);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("nope.png"));
    let o = fpz(
        &[
            "dic", "synth", "--width", "40", "--height", "40", "--ref", "a.png", "--cur", "b.jpg",
        ],
        &d,
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("b.jpg"));
    // Two images of different sizes.
    for (name, w) in [("a.png", "60"), ("b.png", "64")] {
        let o = fpz(
            &[
                "dic", "synth", "--width", w, "--height", "60", "--ref", name, "--cur", "tmp.png",
            ],
            &d,
        );
        assert!(o.status.success());
    }
    let o = fpz(&["dic", "a.png", "b.png", "-o", "f.csv"], &d);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("b.png"));
    let mut names: Vec<String> = std::fs::read_dir(&d)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(names, ["a.png", "b.png", "tmp.png"]);
    std::fs::remove_dir_all(&d).unwrap();
}

/// A bad `--shape` name and an image too small for the subset: a clear error naming the
/// option / the sizes, exit code 2, nothing written.
#[test]
fn bad_shape_and_too_small_image_exit_2_and_write_nothing() {
    let d = scratch_dir("shape");
    let o = fpz(
        &[
            "dic", "synth", "--width", "60", "--height", "60", "--ref", "r.png", "--cur", "c.png",
        ],
        &d,
    );
    assert!(o.status.success());
    let o = fpz(
        &["dic", "r.png", "c.png", "--shape", "cubic", "-o", "f.csv"],
        &d,
    );
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("--shape") && err.contains("cubic"), "{err}");
    // 60 × 60 px images and 61 px subsets.
    let o = fpz(
        &["dic", "r.png", "c.png", "--subset", "61", "-o", "f.csv"],
        &d,
    );
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("61 px") && err.contains("60 × 60 px"), "{err}");
    let mut names: Vec<String> = std::fs::read_dir(&d)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(names, ["c.png", "r.png"]);
    std::fs::remove_dir_all(&d).unwrap();
}

/// The `std` column predicts the scatter of the measured displacement: two images of a still
/// specimen with 1 % noise (independent in each image), 31 px subsets on a 31 px grid (no
/// shared pixels): the RMS of the predicted std and the measured std of u and v agree within
/// 10 % (the sample std of n ≈ 300 values is itself uncertain by 1/√(2n) ≈ 4 %).
#[test]
fn the_predicted_std_matches_the_scatter_of_a_still_pair() {
    let d = scratch_dir("still");
    let o = fpz(
        &[
            "dic", "synth", "--width", "600", "--height", "500", "--noise", "0.01", "--ref",
            "a.png", "--cur", "b.png",
        ],
        &d,
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let o = fpz(
        &[
            "dic",
            "a.png",
            "b.png",
            "--subset",
            "31",
            "--step",
            "31",
            "-o",
            "still.csv",
        ],
        &d,
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = std::fs::read_to_string(d.join("still.csv")).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |n: &str| header.iter().position(|h| *h == n).unwrap();
    let (iu, iv, is, ist) = (col("u"), col("v"), col("std"), col("status"));
    let (mut u, mut v, mut s) = (Vec::new(), Vec::new(), Vec::new());
    for l in lines {
        let f: Vec<&str> = l.split(',').collect();
        if f[ist] == "ok" {
            u.push(f[iu].parse::<f64>().unwrap());
            v.push(f[iv].parse::<f64>().unwrap());
            s.push(f[is].parse::<f64>().unwrap());
        }
    }
    let sd = |a: &[f64]| {
        let m = a.iter().sum::<f64>() / a.len() as f64;
        (a.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (a.len() - 1) as f64).sqrt()
    };
    let measured = (0.5 * (sd(&u).powi(2) + sd(&v).powi(2))).sqrt();
    let predicted = (s.iter().map(|x| x * x).sum::<f64>() / s.len() as f64).sqrt();
    assert!(u.len() > 250, "{} points", u.len());
    assert!(
        (predicted / measured - 1.0).abs() < 0.1,
        "predicted {predicted} px, measured {measured} px"
    );
}
