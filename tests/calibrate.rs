//! TEST GOAL
//!   `fpz calibrate` (library: `fpz::calibrate::calibrate`):
//!   1. from a load–CMOD curve that fpz itself produced with known f_t and G_F (the synthetic
//!      truth), the fit recovers both within 1 %, starting from other values;
//!   2. from the peak load alone it says that one number cannot fix two parameters, states the
//!      assumption it used (the scene's characteristic length l_ch = E G_F / f_t², or a fixed
//!      G_F), honours it exactly, and the fitted law reproduces the target peak within 0.5 %
//!      in an independent ordinary run (`fpz::run::run`, adaptive steps, not the calibrator's
//!      uniform-step forward model);
//!   3. bad input (no target, a malformed --fix, a curve without the needed columns or with a
//!      NaN) is a clear input error.
//!
//! SETUP
//!   CN5-1 geometry (H = 62.46, S = 146.8, B = 30.9, a = 3.44, notch width 2 mm), E = 7 GPa,
//!   ν = 0.25, plane stress, the built-in generator on a coarse mesh (h_min = 2, h_max = 8 mm),
//!   linear softening law, CMOD control, no VTK output. Truth: f_t = 2.3 MPa, G_F = 60 N/m;
//!   start of the fit: the scene's f_t = 2.0 MPa, G_F = 52 N/m.
//!
//! REFERENCES
//!   * Synthetic truth: the "measured" curve is an fpz run with known parameters (curve.csv);
//!     a least-squares fit on the same model must return those parameters.
//!   * Identifiability: the peak load P_max = f_t B H Φ(H/l_ch, …) is one equation for two
//!     unknowns (Hillerborg, Modéer & Petersson 1976; Bažant & Planas 1998, ch. 7); fixing
//!     l_ch leaves P_max ∝ f_t.

use fpz::calibrate::assumption::Assumption;
use fpz::calibrate::target::parse_curve;
use fpz::calibrate::{calibrate, Options, Target};
use fpz::scene::Scene;
use std::path::Path;

mod common;
use common::cn5_1::{builtin_cn5_1_coarse, with_law};
use common::scratch::scratch_dir;

fn scene(ft: f64, gf_n_per_m: f64) -> Scene {
    let law = format!("{{ type = \"linear\", ft = \"{ft} MPa\", gf = \"{gf_n_per_m} N/m\" }}");
    let text = with_law(&builtin_cn5_1_coarse(), &law) + "\n[output]\nvtk_every = 0\n";
    assert!(text.contains("h_min = \"2 mm\"") && text.contains(&format!("{ft} MPa")));
    Scene::parse(&text, "test", Path::new(".")).unwrap()
}

fn options(target: Target, fix: Option<Assumption>) -> Options {
    Options {
        target,
        laws: vec!["linear".into()],
        fix,
        step: None,
        max_iterations: 12,
        threads: 2,
        free_young: false,
    }
}

/// The peak load of an ordinary fpz run of the scene (N).
fn run_peak(scene: &Scene, name: &str) -> f64 {
    let out = scratch_dir(name);
    let o = fpz::run::run(scene, &out, 2).unwrap();
    let p = o.summary["peak"]["load_N"].as_f64().unwrap();
    let _ = std::fs::remove_dir_all(&out);
    p
}

#[test]
fn recovers_ft_and_gf_from_a_curve_fpz_produced() {
    let (ft, gf) = (2.3, 60.0);
    let out = scratch_dir("truth");
    fpz::run::run(&scene(ft, gf), &out, 2).unwrap();
    let text = std::fs::read_to_string(out.join("curve.csv")).unwrap();
    let measured = parse_curve(&text, "curve.csv").unwrap();
    let _ = std::fs::remove_dir_all(&out);
    let target = Target {
        peak_n: None,
        curve: Some((measured, "curve.csv".into())),
        ..Default::default()
    };
    let mut o = options(target, None);
    o.step = Some(0.002); // uniform CMOD steps of the forward runs (mm)
    let cal = calibrate(&scene(2.0, 52.0), &o).unwrap();
    let b = cal.best();
    assert_eq!(cal.assumption, Assumption::None);
    assert!((b.ft_mpa / ft - 1.0).abs() < 0.01, "f_t = {}", b.ft_mpa);
    assert!(
        (1e3 * b.gf_n_per_mm / gf - 1.0).abs() < 0.01,
        "G_F = {}",
        b.gf_n_per_mm
    );
    // The fitted curve matches the measured one to well below 1 % of the peak.
    assert!(b.rms_n < 0.01 * b.peak.1, "RMS {}", b.rms_n);
    assert!(cal.runs < 40, "{} model runs", cal.runs);
}

#[test]
fn peak_alone_states_the_assumption_and_reproduces_the_target() {
    let target_peak = 1400.0;
    let start = scene(2.0, 52.0);
    let target = Target {
        peak_n: Some(target_peak),
        ..Default::default()
    };
    let cal = calibrate(&start, &options(target.clone(), None)).unwrap();
    assert!(
        cal.notes
            .iter()
            .any(|n| n.contains("cannot fix two parameters")),
        "{:?}",
        cal.notes
    );
    assert_eq!(cal.assumption, Assumption::CharacteristicLength);
    assert!(cal.assumption_text.contains("characteristic length"));
    let b = cal.best();
    // l_ch = E G_F / f_t² kept: 7000 · 0.052 / 2² = 91 mm.
    assert!((b.lch_mm - 7000.0 * 0.052 / 4.0).abs() < 1e-9 * b.lch_mm);
    let p = run_peak(&scene(b.ft_mpa, 1e3 * b.gf_n_per_mm), "lch");
    assert!((p / target_peak - 1.0).abs() < 0.005, "peak {p} N");

    // --fix gf=0.052: G_F stays, f_t moves.
    let fix = Assumption::parse("gf=52 N/m").unwrap();
    let cal = calibrate(&start, &options(target, Some(fix))).unwrap();
    let b = cal.best();
    assert!((b.gf_n_per_mm / 0.052 - 1.0).abs() < 1e-12);
    assert!(cal.assumption_text.contains("G_F fixed"));
    let p = run_peak(&scene(b.ft_mpa, 52.0), "gf");
    assert!((p / target_peak - 1.0).abs() < 0.005, "peak {p} N");
}

#[test]
fn bad_input_is_a_clear_error() {
    let s = scene(2.0, 52.0);
    let e = calibrate(&s, &options(Target::default(), None))
        .err()
        .unwrap();
    assert_eq!(e.exit_code(), 2);
    assert!(e.to_string().contains("--target-peak"), "{e}");
    for bad in ["gf", "gf=-1", "kn=3", "ft=abc"] {
        let e = Assumption::parse(bad).err().unwrap();
        assert_eq!(e.exit_code(), 2, "{bad}");
        assert!(e.to_string().contains("--fix"), "{bad}: {e}");
    }
    assert_eq!(
        Assumption::parse("gf=0.052").unwrap(),
        Assumption::Gf(0.052)
    );
    let e = parse_curve("load,cmod\n1,2\n2,3\n3,4\n", "m.csv")
        .err()
        .unwrap();
    assert!(e.to_string().contains("missing column 'load_N'"), "{e}");
    let e = parse_curve("load_N,cmod_mm\n1,0\nNaN,0.1\n3,0.2\n", "m.csv")
        .err()
        .unwrap();
    assert!(e.to_string().contains("m.csv:3"), "{e}");
    let mut o = options(
        Target {
            peak_n: Some(1473.0),
            ..Default::default()
        },
        None,
    );
    o.laws = vec!["cubic".into()];
    let e = calibrate(&s, &o).err().unwrap();
    assert!(e.to_string().contains("unknown law shape 'cubic'"), "{e}");
}
