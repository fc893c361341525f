// TEST GOAL: the star benchmark's scorer and the spatial resolution of both shape functions
//   (issue 16): on a star the crest-line amplitude ratio falls to 90 % and 50 % at the periods a
//   least-squares subset fit predicts, the quadratic shape resolving ≈ 3× shorter periods than
//   the affine one, at the noise the Gauss–Newton propagation predicts for each.
// SETUP: the left 1200 px of the DIC Challenge 2.0 star geometry (period P(x) = 10 + 290 x /
//   3999 px, so 10 → 97 px here; v = 0.5 cos(2π (y − 80)/P(x)) px), 161 px high, 8-bit, 5 px
//   speckles, 0.5 % noise (σ = 1.275 grey levels), two independent noise realisations of both
//   images; 41 px subsets, 10 px step, a grid row on the crest.
// REFERENCES:
//   * the predicted crest ratio of a subset fit for uniform texture (`star::predicted_ratio`:
//     the mean of the cosine over the subset for the affine shape, the centre of a parabola
//     fit for the quadratic one), a linear (small-displacement) prediction: for m = 41 px
//     P₅₀ = 67.9 px affine, P₉₀ = 52.9 px and P₅₀ = 32.1 px quadratic, measured within 10 %;
//     the mean ratio over P ≥ 75 px within ± 0.03. (Below P ≈ 30 px, i.e. 6 speckle sizes,
//     the measured ratio falls under the linear prediction: the unmodelled displacement within
//     a subset is no longer small against the speckle, and the pattern barely encodes such
//     short waves; this is why 41 px subsets are used here, whose crossings lie above it);
//   * the noise: from the two realisations (bias cancels), against the RMS over the same
//     points of the Gauss–Newton error propagation of σ through each subset
//     (`RefSubset::variance_factor`): within 20 % (≈ 500 points per shape; rows of overlapping subsets are correlated, so the sample std's
//     own scatter is ≈ 5 %), and their ratio near √3.5 (uniform texture, see
//     `shape_function`).

use fpz::dic::bspline::{BSpline, NodeGradients};
use fpz::dic::icgn::RefSubset;
use fpz::dic::propagate::{correlate_splines, DicField, DicSettings};
use fpz::dic::quality::Status;
use fpz::dic::render::{pattern_for, render, Camera};
use fpz::dic::shape_function::ShapeFunction;
use fpz::dic::speckle::SpeckleSpec;
use fpz::dic::star::{
    crest_aligned_y0, crest_ratio, noise_from_pair, period_at, predicted_period_at, predicted_ratio,
};
use fpz::dic::synth_field::AnalyticField;

const SIGMA: f64 = 1.275;
const SUBSET: usize = 41;

fn star() -> AnalyticField {
    AnalyticField::Star {
        amplitude: 0.5,
        period_start: 10.0,
        period_end: 300.0,
        width: 4000.0,
        y_crest: 80.0,
    }
}

#[test]
fn star_resolution_and_noise_of_both_shapes() {
    let mut cam = Camera::new(1200, 161);
    cam.supersample = 2;
    cam.noise = SIGMA;
    let pat = pattern_for(&cam, &SpeckleSpec::default(), 20.0);
    let field = star();
    let pairs: Vec<_> = [(1, 2), (3, 4)]
        .into_iter()
        .map(|(a, b)| {
            cam.noise_seed = a;
            let f = render(&pat, None, &cam);
            cam.noise_seed = b;
            let g = render(&pat, Some(&field), &cam);
            let (fs, gs) = (BSpline::new(&f), BSpline::new(&g));
            (f, g, fs, gs)
        })
        .collect();
    let nodes = NodeGradients::new(&pairs[0].2);
    let mut sigmas = Vec::new();
    for shape in [ShapeFunction::Affine, ShapeFunction::Quadratic] {
        let s = DicSettings {
            shape,
            subset: SUBSET,
            roi: Some([
                0,
                crest_aligned_y0(80.0, SUBSET, 10),
                usize::MAX,
                usize::MAX,
            ]),
            ..DicSettings::default()
        };
        let fields: Vec<DicField> = pairs
            .iter()
            .map(|(f, g, fs, gs)| correlate_splines(f, g, fs, gs, &s).unwrap())
            .collect();
        let ratio = crest_ratio(&fields[0], &field).unwrap();
        println!("{}: {} crest points accepted", shape.name(), ratio.len());
        assert!(ratio.len() >= 80, "{} crest points", ratio.len());
        // P₅₀ for both shapes, P₉₀ for the quadratic one (the affine P₉₀ = 164 px lies beyond
        // the crop; the mean ratio over the longest periods is compared instead).
        let levels: &[(f64, &str)] = match shape {
            ShapeFunction::Affine => &[(0.5, "P50")],
            ShapeFunction::Quadratic => &[(0.9, "P90"), (0.5, "P50")],
        };
        for &(level, what) in levels {
            let measured = period_at(&ratio, level).expect("a crossing");
            let predicted = predicted_period_at(shape, SUBSET, level, 97.0);
            println!(
                "{}: {what} measured {measured:.1} px, predicted {predicted:.1} px",
                shape.name()
            );
            assert!(
                (measured - predicted).abs() <= 0.1 * predicted,
                "{} {what}: {measured} vs {predicted}",
                shape.name()
            );
        }
        let long: Vec<(f64, f64)> = ratio.iter().copied().filter(|p| p.0 >= 75.0).collect();
        let mean_measured = long.iter().map(|p| p.1).sum::<f64>() / long.len() as f64;
        let mean_predicted = long
            .iter()
            .map(|p| predicted_ratio(shape, SUBSET, p.0))
            .sum::<f64>()
            / long.len() as f64;
        println!(
            "{}: mean ratio at P ≥ 75 px {mean_measured:.3}, predicted {mean_predicted:.3} ({} points)",
            shape.name(),
            long.len()
        );
        assert!(
            (mean_measured - mean_predicted).abs() <= 0.03,
            "{mean_measured}"
        );
        // Noise where both shapes follow the field (P ≥ 60 px: above the quadratic's P₉₀
        // and where the affine fit still returns > 60 %).
        let (sigma, n) = noise_from_pair(&fields[0], &fields[1], &field, 60.0);
        let pred2: Vec<f64> = fields[0]
            .points
            .iter()
            .zip(&fields[1].points)
            .filter(|(p, q)| {
                p.status == Status::Ok
                    && q.status == Status::Ok
                    && field.star_period(p.x).unwrap() >= 60.0
            })
            .map(|(p, _)| {
                let sub = RefSubset::square_nodes(
                    &nodes,
                    [p.x as usize, p.y as usize],
                    SUBSET / 2,
                    shape,
                )
                .unwrap();
                // v only: the star moves vertically.
                let e = ShapeFunction::translation(0.0, 1.0);
                2.0 * SIGMA * SIGMA * sub.variance_factor(&e)
            })
            .collect();
        let predicted = (pred2.iter().sum::<f64>() / pred2.len() as f64).sqrt();
        println!(
            "{}: noise {:.2} mpx measured, {:.2} mpx predicted, {n} points",
            shape.name(),
            sigma * 1e3,
            predicted * 1e3
        );
        assert!(n >= 400, "{n} points for the noise");
        assert!(
            (sigma - predicted).abs() <= 0.2 * predicted,
            "{} noise {sigma} vs {predicted}",
            shape.name()
        );
        sigmas.push(sigma);
    }
    let r = sigmas[1] / sigmas[0];
    println!("noise quadratic / affine: {r:.2} (uniform texture √3.5 = 1.87)");
    assert!((r - 3.5f64.sqrt()).abs() <= 0.2 * 3.5f64.sqrt(), "{r}");
}
