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
