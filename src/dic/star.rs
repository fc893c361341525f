//! The star benchmark's scorer (DIC Challenge 2.0, Reu et al., Exp. Mech. 2022): spatial
//! resolution and noise of a measured field of the star ([`AnalyticField::Star`]).
//!
//! * **Amplitude ratio.** On the crest line (the grid row at `Y = y_crest`, where the truth is
//!   `v = A` at every X) each accepted point gives `r = v / A` at the local period `P(X)`.
//! * **Spatial resolution.** `P₉₀` (`P₅₀`): the ratio smoothed by a centred running median of
//!   5 crest points (fewer at the ends) (±20 px along x at a 10 px step, so one wild point cannot move a crossing); then,
//!   scanning from the longest period towards the shortest, the period where it first falls
//!   below 0.9 (0.5), linearly interpolated between the two crest points around the crossing
//!   (the ratio of a subset fit falls monotonically towards short periods until it first
//!   reaches zero).
//! * **Noise.** Two measurements of the same star with independent image noise (both images of
//!   each pair): their difference cancels the bias, so the noise std is
//!   `σ = std(v_a − v_b) / √2` over every point accepted in both with `P(X) ≥ period_min`.
//!
//! The prediction for uniform texture ([`predicted_ratio`]): the star varies along Y only (its
//! X variation is slow), so a subset's least-squares fit of the field `A cos(2π η / P)` about the
//! crest is the 1-D fit over `η = −h…h`: the affine shape returns the mean, the Dirichlet kernel
//! `sin(π m / P) / (m sin(π / P))` (m = 2h + 1); the quadratic one the centre of the parabola
//! fit (a Savitzky–Golay filter of order 2). The IC-GN fit weights each pixel by `f_y²`, which
//! for random speckle is uniform on average.

use crate::dic::propagate::DicField;
use crate::dic::quality::Status;
use crate::dic::shape_function::ShapeFunction;
use crate::dic::synth_field::AnalyticField;
use crate::error::{Error, Result};

/// The crest-line response: `(period, ratio)` per accepted crest point, by increasing x.
pub fn crest_ratio(field: &DicField, star: &AnalyticField) -> Result<Vec<(f64, f64)>> {
    let AnalyticField::Star {
        amplitude, y_crest, ..
    } = *star
    else {
        return Err(Error::input("star score: the field is not a star"));
    };
    let row = field
        .points
        .iter()
        .position(|p| (p.y - y_crest).abs() < 1e-9)
        .ok_or_else(|| {
            Error::input(format!(
                "star score: no grid row on the crest y = {y_crest} (align the grid with --roi)"
            ))
        })?
        / field.nx;
    Ok(field.points[row * field.nx..(row + 1) * field.nx]
        .iter()
        .filter(|p| p.status == Status::Ok)
        .map(|p| (star.star_period(p.x).expect("a star"), p.p[3] / amplitude))
        .collect())
}

/// The period where the crest ratio (smoothed by a running median of 5 points), scanned from
/// the longest period down, first falls below `level` (linear interpolation between the two
/// points around the crossing); `None` if it never does or starts below.
pub fn period_at(ratio: &[(f64, f64)], level: f64) -> Option<f64> {
    let mut sorted: Vec<(f64, f64)> = ratio.to_vec();
    sorted.sort_by(|a, b| b.0.total_cmp(&a.0));
    let pts: Vec<(f64, f64)> = (0..sorted.len())
        .map(|k| {
            // A centred window, narrower at the ends.
            let r = 2.min(k).min(sorted.len() - 1 - k);
            let mut w: Vec<f64> = sorted[k - r..=k + r].iter().map(|p| p.1).collect();
            w.sort_by(f64::total_cmp);
            (sorted[k].0, w[w.len() / 2])
        })
        .collect();
    if pts.first().is_none_or(|p| p.1 < level) {
        return None;
    }
    pts.windows(2).find_map(|w| {
        let ((p1, r1), (p0, r0)) = (w[0], w[1]);
        (r0 < level).then(|| p0 + (level - r0) / (r1 - r0) * (p1 - p0))
    })
}

/// The noise std `std(v_a − v_b)/√2` over the points accepted in both fields with
/// `P(X) ≥ period_min`, and their count.
pub fn noise_from_pair(
    a: &DicField,
    b: &DicField,
    star: &AnalyticField,
    period_min: f64,
) -> (f64, usize) {
    let d: Vec<f64> = a
        .points
        .iter()
        .zip(&b.points)
        .filter(|(p, q)| {
            p.status == Status::Ok
                && q.status == Status::Ok
                && star.star_period(p.x).is_some_and(|per| per >= period_min)
        })
        .map(|(p, q)| p.p[3] - q.p[3])
        .collect();
    let n = d.len();
    if n < 2 {
        return (f64::NAN, n);
    }
    let mean = d.iter().sum::<f64>() / n as f64;
    let var = d.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
    ((0.5 * var).sqrt(), n)
}

/// The crest ratio a least-squares subset fit of side `subset` returns for uniform texture at
/// the period `period` (module docs).
pub fn predicted_ratio(shape: ShapeFunction, subset: usize, period: f64) -> f64 {
    let h = (subset / 2) as i64;
    let k = 2.0 * std::f64::consts::PI / period;
    let (mut n, mut s2, mut s4, mut g0, mut g2) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for e in -h..=h {
        let (e, c) = (e as f64, (k * e as f64).cos());
        n += 1.0;
        s2 += e * e;
        s4 += e * e * e * e;
        g0 += c;
        g2 += e * e * c;
    }
    match shape {
        ShapeFunction::Affine => g0 / n,
        // Fit a + c η² (the odd terms are orthogonal): a = (s4 g0 − s2 g2) / (n s4 − s2²).
        ShapeFunction::Quadratic => (s4 * g0 - s2 * g2) / (n * s4 - s2 * s2),
    }
}

/// The period where [`predicted_ratio`] first falls below `level`, scanning down from
/// `period_max` in steps of 0.01 px.
pub fn predicted_period_at(
    shape: ShapeFunction,
    subset: usize,
    level: f64,
    period_max: f64,
) -> f64 {
    let mut p = period_max;
    while p > 2.0 && predicted_ratio(shape, subset, p) >= level {
        p -= 0.01;
    }
    p
}

/// The y of the first grid row for a region of interest that puts a grid row on `y_crest`
/// with subsets of side `subset` and grid step `step`: `y_crest − step ⌊(y_crest − h)/step⌋`.
pub fn crest_aligned_y0(y_crest: f64, subset: usize, step: usize) -> usize {
    let (yc, h, s) = (y_crest.round() as usize, subset / 2, step);
    yc - s * ((yc - h) / s)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn predicted_resolution_of_the_two_shapes() {
        // The affine (mean) response at P = m is zero (a whole period averages out).
        assert!(predicted_ratio(ShapeFunction::Affine, 31, 31.0).abs() < 1e-12);
        // Both shapes follow long periods.
        for s in [ShapeFunction::Affine, ShapeFunction::Quadratic] {
            assert!((predicted_ratio(s, 31, 1e6) - 1.0).abs() < 1e-6);
        }
        let p90a = predicted_period_at(ShapeFunction::Affine, 31, 0.9, 400.0);
        let p90q = predicted_period_at(ShapeFunction::Quadratic, 31, 0.9, 400.0);
        // Affine: 1 − (π m/P)²/6 ≈ 0.9 → P ≈ π m / √0.6 ≈ 126 px (continuous limit).
        assert!((p90a - 123.7).abs() < 0.5, "{p90a}");
        assert!((p90q - 39.9).abs() < 0.5, "{p90q}");
    }

    #[test]
    fn crossing_is_interpolated_from_the_long_periods_down() {
        // A monotone ratio is its own running median.
        let r = [
            (10.0, 0.0),
            (20.0, 0.4),
            (30.0, 0.6),
            (40.0, 0.95),
            (50.0, 0.99),
        ];
        let p = period_at(&r, 0.5).unwrap();
        assert!((p - 25.0).abs() < 1e-12, "{p}");
        let p = period_at(&r, 0.9).unwrap();
        assert!((p - (30.0 + 0.3 / 0.35 * 10.0)).abs() < 1e-12, "{p}");
        assert!(period_at(&r, 0.999).is_none());
        // One wild point at a long period does not make a crossing.
        let mut r: Vec<(f64, f64)> = (1..=30).map(|k| (10.0 * k as f64, 1.0)).collect();
        for p in r.iter_mut().take(5) {
            p.1 = 0.02 * p.0 / 10.0;
        }
        r[20].1 = 0.3;
        let p = period_at(&r, 0.9).unwrap();
        assert!(p < 60.0, "{p}");
    }
}
