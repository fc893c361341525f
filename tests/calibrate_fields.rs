//! TEST GOAL
//!   `fpz calibrate` with measured displacement fields (finite-element model updating):
//!   1. from the increment field of an fpz run with known f_t and G_F (the synthetic truth),
//!      sampled at a grid of points and given Gaussian noise of a known σ, the fit recovers
//!      both within three of its own predicted standard errors, and χ²/(m − n) is near 1 (the
//!      stated noise explains the misfit: no bias from how states are matched);
//!   2. bad input is a clear input error: no noise, a state named by step, points outside the
//!      mesh; through the binary, exit 2 and nothing written.
//!
//! SETUP
//!   CN5-1 on the coarse generated mesh (h_min = 2, h_max = 8 mm), linear law. Truth:
//!   f_t = 2.3 MPa, G_F = 60 N/m, an ordinary run (`fpz::run::run`) at a uniform CMOD step of
//!   1 µm with fields at every step. The measured field: its increment from the stored step
//!   nearest 0.9 of the peak before it to the one nearest 0.95 after it (the states `fpz
//!   compare` picks), read back from the run's VTK files and sampled on 4 lines × 61 points
//!   (x = −30…30 mm, y = 3.9, 8.7, 15.9, 30.3 mm), plus noise σ = 0.5 µm per component from a
//!   seeded generator. The calibration is told the two states' exact load fractions of the
//!   truth's peak between steps (the parabola through its three highest rows, computed here).
//!   Start of the fit: f_t = 2.0 MPa, G_F = 52 N/m; forward runs at 1 µm.
//!
//! REFERENCES
//!   * Synthetic truth with known parameters; the maximum-likelihood estimate of Gaussian data
//!     is unbiased to first order with covariance (JᵀJ)⁻¹ (Press et al., Numerical Recipes,
//!     § 15.6): |x̂ − x| ≤ 3σ holds with probability 0.997 per parameter.
//!   * χ² of m − n degrees of freedom has mean m − n and standard deviation √(2(m − n)).

use fpz::calibrate::fields::{FieldTargets, Noise};
use fpz::calibrate::{calibrate, Options, Target};
use fpz::results::field_sampler::Sampler;
use fpz::results::measured::MeasuredField;
use fpz::results::run_dir::RunDir;
use fpz::results::states::{choose, increment, StateSpec};

mod common;
use common::cn5_1::cn5_1_scene;
use common::scratch::scratch_dir;

const LINES: [f64; 4] = [3.9, 8.7, 15.9, 30.3];
const NOISE_MM: f64 = 5e-4;

fn scene(ft: &str, gf: &str, step: f64, vtk_every: usize) -> fpz::scene::Scene {
    cn5_1_scene()
        .h_min(2.0)
        .h_max(8.0)
        .linear_law(ft, gf)
        .control("cmod")
        .step(step)
        .max_step(step)
        .stop_load_fraction(0.9)
        .vtk_every(vtk_every)
        .scene()
}

/// Standard normal deviates from a seeded xorshift64* generator (Box–Muller).
struct Normal(u64);

impl Normal {
    fn uniform(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        let r = self.0.wrapping_mul(0x2545_F491_4F6C_DD1D);
        ((r >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }
    fn next(&mut self) -> f64 {
        let (u, v) = (self.uniform(), self.uniform());
        (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
    }
}

/// The peak between steps: the vertex of the parabola through the three highest rows.
fn peak_between_steps(rows: &[(f64, f64)]) -> f64 {
    let k = (0..rows.len())
        .max_by(|&a, &b| rows[a].1.total_cmp(&rows[b].1))
        .unwrap();
    let ((x0, y0), (x1, y1), (x2, y2)) = (rows[k - 1], rows[k], rows[k + 1]);
    // y = a x² + b x + c through the three points; the vertex value is c − b²/(4a).
    let d = (x0 - x1) * (x0 - x2) * (x1 - x2);
    let a = (x2 * (y1 - y0) + x1 * (y0 - y2) + x0 * (y2 - y1)) / d;
    let b = (x2 * x2 * (y0 - y1) + x1 * x1 * (y2 - y0) + x0 * x0 * (y1 - y2)) / d;
    let c = (x1 * x2 * (x1 - x2) * y0 + x2 * x0 * (x2 - x0) * y1 + x0 * x1 * (x0 - x1) * y2) / d;
    c - b * b / (4.0 * a)
}

/// The truth run's measured field, the two states' fractions of its peak between steps, and
/// that peak (N).
fn synthetic_field() -> (MeasuredField, f64, f64, f64) {
    let out = scratch_dir("fields-truth");
    fpz::run::run(&scene("2.3 MPa", "60 N/m", 1e-3, 1), &out, 2).unwrap();
    let run = RunDir::open(&out).unwrap();
    let a = choose(&run, StateSpec::Pre(0.9), "0.9pre").unwrap();
    let b = choose(&run, StateSpec::Post(0.95), "0.95post").unwrap();
    let rows: Vec<(f64, f64)> = (run.curve.iter())
        .map(|r| (r.cmod_mm.unwrap(), r.load_n.abs()))
        .collect();
    let peak = peak_between_steps(&rows);
    let inc = increment(&a, &b).unwrap();
    let sampler = Sampler::new(&inc.field_b.mesh).unwrap();
    let mut normal = Normal(0x9E37_79B9_7F4A_7C15);
    let (mut xy, mut du) = (Vec::new(), Vec::new());
    for y in LINES {
        for i in 0..=60 {
            let p = [-30.0 + i as f64, y];
            let w = sampler.point_weights(p).unwrap();
            let v = w.iter().fold([0.0, 0.0], |s, &(k, w)| {
                [s[0] + w * inc.du[k][0], s[1] + w * inc.du[k][1]]
            });
            xy.push(p);
            du.push([
                v[0] + NOISE_MM * normal.next(),
                v[1] + NOISE_MM * normal.next(),
            ]);
        }
    }
    let _ = std::fs::remove_dir_all(&out);
    let field = MeasuredField {
        label: "truth".into(),
        files: vec![],
        xy,
        du,
        total_b: None,
        std: None,
        unpaired: 0,
    };
    (field, a.load_n / peak, b.load_n / peak, peak)
}

fn targets(field: MeasuredField, fa: f64, fb: f64) -> FieldTargets {
    FieldTargets {
        sources: vec![field],
        from: (format!("{fa}pre"), StateSpec::Pre(fa)),
        to: (format!("{fb}post"), StateSpec::Post(fb)),
        noise: Noise::Given(NOISE_MM),
        lines: LINES.to_vec(),
    }
}

fn options(fields: FieldTargets) -> Options {
    Options {
        target: Target {
            fields: Some(fields),
            ..Default::default()
        },
        laws: vec!["linear".into()],
        fix: None,
        step: Some(1e-3),
        max_iterations: 12,
        threads: 2,
        free_young: false,
    }
}

/// The fit's relative errors ln(x̂/x) and standard errors of (f_t, G_F), and ρ.
fn errors(cal: &fpz::calibrate::Calibration) -> ([f64; 2], [f64; 2], f64) {
    let b = cal.best();
    let u = b.fields.as_ref().unwrap().uncertainty.as_ref().unwrap();
    let e = [(b.ft_mpa / 2.3).ln(), (1e3 * b.gf_n_per_mm / 60.0).ln()];
    let se = [u.relative_standard_error[0], u.relative_standard_error[1]];
    eprintln!(
        "f_t = {:.4} MPa ({:+.4}, σ {:.4}), G_F = {:.3} N/m ({:+.4}, σ {:.4}), ρ = {:.3}, \
         χ²/ν = {:.3}, {} runs",
        b.ft_mpa,
        e[0],
        se[0],
        1e3 * b.gf_n_per_mm,
        e[1],
        se[1],
        u.correlation[0][1],
        u.reduced_chi_square,
        cal.runs
    );
    for k in 0..2 {
        assert!(
            e[k].abs() <= 3.0 * se[k],
            "parameter {k} off by {} (σ {})",
            e[k],
            se[k]
        );
    }
    (e, se, u.correlation[0][1])
}

#[test]
fn recovers_ft_and_gf_from_noisy_fields_within_the_predicted_errors() {
    let (field, fa, fb, truth_peak) = synthetic_field();
    assert!(
        (0.85..=0.95).contains(&fa) && (0.9..=1.0).contains(&fb),
        "{fa} {fb}"
    );
    let n_points = field.xy.len();
    let start = scene("2.0 MPa", "52 N/m", 1e-3, 0);
    // Fields alone: within the errors, which say the two are hardly told apart.
    let cal = calibrate(&start, &options(targets(field.clone(), fa, fb))).unwrap();
    let (_, se_fields, rho) = errors(&cal);
    let f = cal.best().fields.as_ref().unwrap();
    let u = f.uncertainty.as_ref().unwrap();
    // χ² of ν = 2 n − 2 degrees of freedom: mean ν, sd √(2ν); 4 sd either side.
    let nu = (2 * n_points - 2) as f64;
    assert_eq!(u.degrees_of_freedom as f64, nu);
    assert!(
        (u.chi_square - nu).abs() < 4.0 * (2.0 * nu).sqrt(),
        "χ² = {} for ν = {nu}",
        u.chi_square
    );
    assert!(rho.abs() >= 0.95 && u.notes.iter().any(|n| n.contains("correlated")));
    assert_eq!(f.sources[0].points, n_points);
    assert_eq!(f.sources[0].lines.len(), 4);
    assert!(
        f.fixed.iter().any(|s| s.contains("E = 7000 MPa")),
        "{:?}",
        f.fixed
    );
    // With the truth's peak (σ_P = 0.5 %) the two are told apart: both errors shrink.
    let mut o = options(targets(field, fa, fb));
    o.target.peak_n = Some(truth_peak);
    o.target.load_noise_n = Some(0.005 * truth_peak);
    let cal = calibrate(&start, &o).unwrap();
    let (_, se_both, _) = errors(&cal);
    assert!(
        se_both[0] < 0.5 * se_fields[0] && se_both[1] < 0.5 * se_fields[1],
        "{se_both:?} against {se_fields:?}"
    );
}

#[test]
fn bad_field_targets_are_clear_input_errors() {
    let field = MeasuredField {
        label: "far".into(),
        files: vec![],
        xy: vec![[500.0, 3.9], [501.0, 3.9], [502.0, 3.9]],
        du: vec![[0.0, 0.0]; 3],
        total_b: None,
        std: None,
        unpaired: 0,
    };
    let s = scene("2.0 MPa", "52 N/m", 1e-3, 0);
    let e = calibrate(&s, &options(targets(field.clone(), 0.9, 0.95)))
        .err()
        .unwrap();
    assert!(
        e.to_string().contains("0 of its 3 points lie inside"),
        "{e}"
    );
    let mut t = targets(field.clone(), 0.9, 0.95);
    t.to = ("step:3".into(), StateSpec::Step(3));
    let e = calibrate(&s, &options(t)).err().unwrap();
    assert!(e.to_string().contains("matched by load fraction"), "{e}");
    let mut t = targets(field.clone(), 0.9, 0.95);
    t.noise = Noise::Predicted;
    let e = calibrate(&s, &options(t)).err().unwrap();
    assert!(e.to_string().contains("has no `std` column"), "{e}");
    let mut t = targets(field, 0.9, 0.95);
    t.noise = Noise::Given(0.0);
    let e = calibrate(&s, &options(t)).err().unwrap();
    assert!(
        e.to_string().contains("--noise must be a positive length"),
        "{e}"
    );
}

#[test]
fn the_binary_refuses_fields_without_noise_and_writes_nothing() {
    let dir = scratch_dir("fields-cli");
    std::fs::write(
        dir.join("dic.csv"),
        "x,y,u,v\n0,3.9,0,0\n1,3.9,0,0\n2,3.9,0,0\n",
    )
    .unwrap();
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_fpz"))
        .current_dir(&dir)
        .args(["calibrate", "--measured", "DIC=dic.csv", "-o", "cal"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("--measured needs --noise"), "{err}");
    assert!(!dir.join("cal").exists());
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_fpz"))
        .current_dir(&dir)
        .args([
            "calibrate",
            "--measured",
            "DIC=dic.csv",
            "--noise",
            "0.5 furlong",
        ])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("--noise") && err.contains("unknown unit"),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
