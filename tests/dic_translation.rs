// TEST GOAL: `fpz dic` measures rigid translations of 0.1, 0.25, 0.5, 2.3 and 7.8 px with
//   bias ≤ 1 mpx and standard deviation ≤ 2 mpx on noise-free images, and standard deviation
//   ≤ 12 mpx with 1 % noise (σ = 2.55 grey levels), with IC-GN (issue 6); the quadratic shape
//   function with the same bias and √3.5 × the scatter bounds (issue 16).
// SETUP: 400 × 300 px 8-bit images rendered by `fpz dic synth`'s renderer: 5 px speckles
//   (Gaussian spots, 1/e diameter 5 px, 0.015 spots/px²), 3 × 3 pixel integration; the deformed
//   image is rendered at exactly back-mapped positions (never by interpolating the reference).
//   Translation (t, 0.6 t); 31 px subsets, 10 px grid step, reliability-guided propagation.
// REFERENCES: the ground truth is the imposed translation. Noise floor from the IC-GN error
//   propagation σ_u ≈ √2 σ / √(Σ f_x²) (Pan 2013 "Bias error reduction of DIC using Gaussian
//   pre-filtering" / Wang et al. 2009): ≈ 4–7 mpx for this pattern at σ = 2.55.

use fpz::dic::propagate::{correlate, DicSettings};
use fpz::dic::render::{pattern_for, render, Camera};
use fpz::dic::shape_function::ShapeFunction;
use fpz::dic::speckle::SpeckleSpec;
use fpz::dic::synth_field::AnalyticField;

/// (mean error u, std u, mean error v, std v, accepted points) for translation (t, 0.6 t).
fn measure(t: f64, noise: f64) -> (f64, f64, f64, f64, usize) {
    measure_with(t, noise, ShapeFunction::Affine)
}

fn measure_with(t: f64, noise: f64, shape: ShapeFunction) -> (f64, f64, f64, f64, usize) {
    let mut cam = Camera::new(400, 300);
    let pat = pattern_for(&cam, &SpeckleSpec::default(), 20.0);
    cam.noise = noise;
    cam.noise_seed = 11;
    let f = render(&pat, None, &cam);
    cam.noise_seed = 12;
    let field = AnalyticField::Translation { u: t, v: 0.6 * t };
    let g = render(&pat, Some(&field), &cam);
    let s = DicSettings {
        shape,
        ..DicSettings::default()
    };
    let r = correlate(&f, &g, &s).unwrap();
    let eu: Vec<f64> = r.accepted().map(|p| p.p[0] - t).collect();
    let ev: Vec<f64> = r.accepted().map(|p| p.p[3] - 0.6 * t).collect();
    let stats = |e: &[f64]| {
        let m = e.iter().sum::<f64>() / e.len() as f64;
        let s = (e.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (e.len() - 1) as f64).sqrt();
        (m, s)
    };
    let (mu, su) = stats(&eu);
    let (mv, sv) = stats(&ev);
    assert!(
        eu.len() * 10 >= r.points.len() * 9,
        "too few accepted points"
    );
    (mu, su, mv, sv, eu.len())
}

#[test]
fn noise_free_translations_bias_and_scatter() {
    for t in [0.1, 0.25, 0.5, 2.3, 7.8] {
        let (mu, su, mv, sv, n) = measure(t, 0.0);
        println!(
            "t = {t}: n = {n}, bias u {:.3} mpx, std u {:.3} mpx, bias v {:.3} mpx, std v {:.3} mpx",
            mu * 1e3,
            su * 1e3,
            mv * 1e3,
            sv * 1e3
        );
        assert!(mu.abs() <= 1e-3 && mv.abs() <= 1e-3, "bias at t = {t}");
        assert!(su <= 2e-3 && sv <= 2e-3, "std at t = {t}");
    }
}

#[test]
fn one_percent_noise_translations_scatter() {
    for t in [0.1, 0.25, 0.5, 2.3, 7.8] {
        let (mu, su, mv, sv, n) = measure(t, 2.55);
        println!(
            "t = {t} (1 % noise): n = {n}, bias u {:.3} mpx, std u {:.3} mpx, bias v {:.3} mpx, std v {:.3} mpx",
            mu * 1e3,
            su * 1e3,
            mv * 1e3,
            sv * 1e3
        );
        assert!(su <= 12e-3 && sv <= 12e-3, "std at t = {t}");
    }
}

/// The quadratic shape on translations: the same bias bound; the scatter bounds of the affine
/// tests times √3.5 (the centre-noise factor of the second-order fit for uniform texture, see
/// `fpz::dic::shape_function`), the rounding noise of 8-bit images being the scatter's source
/// in the noise-free case too.
#[test]
fn quadratic_shape_translations() {
    let k = 3.5f64.sqrt();
    for t in [0.25, 2.3] {
        let (mu, su, mv, sv, n) = measure_with(t, 0.0, ShapeFunction::Quadratic);
        println!(
            "quadratic, t = {t}: n = {n}, bias u {:.3} mpx, std u {:.3} mpx, bias v {:.3} mpx, std v {:.3} mpx",
            mu * 1e3,
            su * 1e3,
            mv * 1e3,
            sv * 1e3
        );
        assert!(mu.abs() <= 1e-3 && mv.abs() <= 1e-3, "bias at t = {t}");
        assert!(su <= 2e-3 * k && sv <= 2e-3 * k, "std at t = {t}");
        let (_, su, _, sv, n) = measure_with(t, 2.55, ShapeFunction::Quadratic);
        println!(
            "quadratic, t = {t} (1 % noise): n = {n}, std u {:.3} mpx, std v {:.3} mpx",
            su * 1e3,
            sv * 1e3
        );
        assert!(su <= 12e-3 * k && sv <= 12e-3 * k, "std at t = {t}");
    }
}
