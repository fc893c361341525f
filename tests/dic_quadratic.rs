// TEST GOAL: the quadratic subset shape function (issue 16) recovers a quadratic displacement
//   field exactly (to interpolation accuracy) where the affine shape shows its known bias; its
//   second derivatives are the imposed ones; the predicted noise (quality gate, `fpz compare`
//   weights) grows by the analytic factor.
// SETUP: 240 × 240 px 16-bit noise-free synthetic images (5 px speckles, 0.015 spots/px²),
//   rendered at exactly back-mapped positions; field about the centre c = (120, 120):
//   u = ½ u_xx d_x² + u_xy d_x d_y + ½ u_yy d_y² (likewise v), d = X − c, with u_xx = 1e-3, u_xy = 2e-4,
//   u_yy = 0, v_xx = 0, v_xy = 3e-4, v_yy = −8e-4 (≤ 10 px displacement, ≤ 15 % strain at the
//   corners).
//   31 px subsets, 10 px step, the default propagation.
// REFERENCES:
//   * the field itself at the grid points (renderer ground truth, Lagrangian);
//   * the affine shape's bias, analytic for uniform texture: a subset fit of
//     u(c + ξ) = u + ∇u·ξ + ½ ξᵀ∇∇u ξ by an affine warp returns at its centre
//     u + ½ u_xx ⟨ξ²⟩ + u_xy ⟨ξη⟩ + ½ u_yy ⟨η²⟩ with ⟨ξ²⟩ = ⟨η²⟩ = h(h+1)/3 = 80 px² (h = 15)
//     and ⟨ξη⟩ = 0 over the square: +40 mpx on u, −32 mpx on v. The speckle's gradient weights
//     make it vary by a few % between subsets;
//   * the noise factor of the second-order fit, √(7/2) ≈ 1.87 for uniform texture (centre
//     variance of a least-squares fit in the Legendre basis {1, P₂(ξ), P₂(η)} over the square
//     against {1}: (¼ + 2·¼·5/4) / ¼).

use fpz::dic::bspline::{BSpline, NodeGradients};
use fpz::dic::icgn::RefSubset;
use fpz::dic::propagate::{correlate_splines, DicField, DicSettings};
use fpz::dic::render::{pattern_for, render, Camera};
use fpz::dic::shape_function::ShapeFunction;
use fpz::dic::speckle::SpeckleSpec;
use fpz::dic::synth_field::{AnalyticField, DisplacementField};

const N: usize = 240;
const U2: [f64; 3] = [1e-3, 2e-4, 0.0];
const V2: [f64; 3] = [0.0, 3e-4, -8e-4];

fn field() -> AnalyticField {
    AnalyticField::Quadratic {
        centre: [120.0, 120.0],
        u: U2,
        v: V2,
    }
}

fn images() -> (fpz::dic::image_io::GreyImage, fpz::dic::image_io::GreyImage) {
    let mut cam = Camera::new(N, N);
    cam.bits = 16;
    let pat = pattern_for(&cam, &SpeckleSpec::default(), 20.0);
    let f = render(&pat, None, &cam);
    let g = render(&pat, Some(&field()), &cam);
    (f, g)
}

/// Per accepted point: (x, y, error u, error v, p).
fn errors(r: &DicField) -> Vec<(f64, f64, f64, f64, [f64; 12])> {
    let fld = field();
    r.accepted()
        .map(|p| {
            let t = fld.displacement([p.x, p.y]);
            (p.x, p.y, p.p[0] - t[0], p.p[3] - t[1], p.p)
        })
        .collect()
}

fn mean(v: impl Iterator<Item = f64>) -> f64 {
    let (s, n) = v.fold((0.0, 0usize), |(s, n), x| (s + x, n + 1));
    s / n as f64
}

#[test]
fn quadratic_field_exact_with_quadratic_shape_biased_with_affine() {
    let (f, g) = images();
    let (fs, gs) = (BSpline::new(&f), BSpline::new(&g));
    let run = |shape| {
        let s = DicSettings {
            shape,
            ..DicSettings::default()
        };
        correlate_splines(&f, &g, &fs, &gs, &s).unwrap()
    };
    let (affine, quadratic) = (run(ShapeFunction::Affine), run(ShapeFunction::Quadratic));
    for r in [&affine, &quadratic] {
        assert!(
            r.accepted().count() * 10 >= r.points.len() * 9,
            "{:?}: {} of {} accepted",
            r.shape,
            r.accepted().count(),
            r.points.len()
        );
    }
    // Affine: the analytic bias ½ u_xx h(h+1)/3 (+ ½ u_yy …), on average over the points.
    let m2 = 15.0 * 16.0 / 3.0;
    let (bias_u, bias_v) = (0.5 * (U2[0] + U2[2]) * m2, 0.5 * (V2[0] + V2[2]) * m2);
    let ea = errors(&affine);
    let (mu, mv) = (mean(ea.iter().map(|e| e.2)), mean(ea.iter().map(|e| e.3)));
    println!(
        "affine: mean error u {:.2} mpx (analytic {:.2}), v {:.2} mpx (analytic {:.2}), {} points",
        mu * 1e3,
        bias_u * 1e3,
        mv * 1e3,
        bias_v * 1e3,
        ea.len()
    );
    assert!(
        (mu - bias_u).abs() <= 0.1 * bias_u.abs(),
        "affine u bias {mu}"
    );
    assert!(
        (mv - bias_v).abs() <= 0.1 * bias_v.abs(),
        "affine v bias {mv}"
    );
    // Quadratic: exact to interpolation accuracy at every point, the curvature recovered.
    let eq = errors(&quadratic);
    let worst = eq.iter().map(|e| e.2.hypot(e.3)).fold(0.0, f64::max);
    let rms = mean(eq.iter().map(|e| e.2 * e.2 + e.3 * e.3)).sqrt();
    let (mu, mv) = (mean(eq.iter().map(|e| e.2)), mean(eq.iter().map(|e| e.3)));
    println!(
        "quadratic: mean error u {:.3} mpx, v {:.3} mpx, rms {:.3} mpx, worst {:.3} mpx",
        mu * 1e3,
        mv * 1e3,
        rms * 1e3,
        worst * 1e3
    );
    assert!(
        mu.abs() <= 1e-3 && mv.abs() <= 1e-3,
        "quadratic bias {mu} {mv}"
    );
    assert!(worst <= 5e-3, "quadratic worst error {worst}");
    for (k, truth) in U2.iter().chain(&V2).enumerate() {
        let m = mean(eq.iter().map(|e| e.4[6 + k]));
        println!("second derivative {k}: mean {m:.3e}, imposed {truth:.3e}");
        assert!(
            (m - truth).abs() <= 3e-5,
            "second derivative {k}: {m} vs {truth}"
        );
    }
}

#[test]
fn predicted_noise_grows_by_the_second_order_factor() {
    let (f, _) = images();
    let nodes = NodeGradients::new(&BSpline::new(&f));
    let mut ratios = Vec::new();
    for j in (20..220).step_by(25) {
        for i in (20..220).step_by(25) {
            let a = RefSubset::square_nodes(&nodes, [i, j], 15, ShapeFunction::Affine).unwrap();
            let q = RefSubset::square_nodes(&nodes, [i, j], 15, ShapeFunction::Quadratic).unwrap();
            ratios.push(q.noise_std(1.0) / a.noise_std(1.0));
        }
    }
    let m = mean(ratios.iter().copied());
    println!(
        "noise std quadratic / affine: mean {m:.3} over {} subsets",
        ratios.len()
    );
    assert!((m - 3.5f64.sqrt()).abs() <= 0.1 * 3.5f64.sqrt(), "{m}");
}
