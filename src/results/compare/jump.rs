//! The measured jump of a profile v(x) across a crack: straight-line fits of the two sides
//! extrapolated to the split, at a given split ([`measured_jump`]) or at the split near the
//! centre line where the crack crosses the line ([`located_jump`]).
//!
//! # The jump at a split x_s
//!
//! On each side the points with 0 < |x − x_s| ≤ b (the jump band) are fitted by
//! v ≈ α + β (x − x_s) (least squares; with one distinct x on a side, the mean and β = 0). The
//! jump is J = α_R − α_L: both sides extrapolated to x_s, so the elastic strain across the band
//! does not count as opening. Its standard error is s² = s²_α,R + s²_α,L, with
//! s²_α = σ̂² (1/n + s̄²/S_ss) of each side's fit (σ̂² = RSS/(n − 2), s̄ the mean of x − x_s,
//! S_ss = Σ (s − s̄)²). The difference of the two sides' means is reported too.
//!
//! # Locating the split
//!
//! A crack need not cross the line at the centre line x_c: a particle crack wanders by a disk
//! or two, a real one by its grains. Fitted from x_c, such a step falls inside one side's band
//! and reads as a slope, not a jump. The crack is looked for within a window |x_s − x_c| ≤ w:
//!
//! 1. The scan set: the points with 0 < |x − x_c| ≤ w + b (fixed, so the residuals of all
//!    splits are sums over the same points; a point on x_c is left out as above).
//! 2. The candidates: every gap between consecutive distinct x of the set, split at x_c for the
//!    gap that holds x_c and at the gap's midpoint otherwise, with the split within w of x_c and
//!    two distinct x at least on each side. Each side of a candidate spans at least b.
//! 3. The least-squares split: each side of the set fitted by a straight line, the split with the
//!    smallest RSS_L + RSS_R (ties: the one nearest x_c). This is the maximum-likelihood change
//!    point of a two-line model with Gaussian noise.
//! 4. The test: a best split exists in any profile, and without a step its jump is the largest
//!    of K noisy ones. So a split off x_c is kept only if its scan jump stands out of the noise
//!    for the whole family of candidates: |t| ≥ t_K, with t = J_scan / s_scan from the scan's
//!    two fits (pooled σ̂² = (RSS_L + RSS_R)/(n − 4) over the n points of the set) and
//!    t_K the upper α/(2K) quantile of Student's t with n − 4 degrees of freedom, α = 0.05
//!    (Bonferroni over the K candidates: conservative, as the candidates' jumps are
//!    correlated). Otherwise the split is x_c.
//!
//! The jump, its standard error and the means are then those at the split x_s (the fits of the
//! band b about x_s, as above). The standard error is conditional on x_s: the choice of x_s from
//! the data is not in it. For a step well above the noise the choice is one gap (the position is
//! known to ± half a gap) and the conditional error is the error; near the threshold t_K the kept
//! jump is biased away from zero (it was kept for being large). The jump at x_c is reported
//! beside it, and with w = 0 the located jump is the jump at x_c.

use serde_json::{json, Value};

/// A jump across a split: J = α_R − α_L, its standard error s and the difference of the
/// sides' means (mm).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Jump {
    pub jump: f64,
    pub std_error: f64,
    pub means: f64,
}

/// The located jump (see the module docs).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct LocatedJump {
    /// The split x_s (mm): the crack's position on the line, x_c if no step off it was kept.
    pub x: f64,
    /// The centre line x_c (mm).
    pub centre_x: f64,
    /// The jump at x_s.
    pub at: Jump,
    /// The jump at the centre line x_c.
    pub centre: Jump,
    /// The scan: the number of candidates K, the best split, its t and the bound t_K.
    pub candidates: usize,
    pub best_x: f64,
    pub best_t: f64,
    pub threshold: f64,
}

impl LocatedJump {
    /// Whether the split is off the centre line.
    pub fn off_centre(&self) -> bool {
        self.x != self.centre_x
    }
}

/// A straight-line fit v ≈ α + β s and the standard error of α.
fn line_fit(s: &[f64], v: &[f64]) -> Option<(f64, f64, f64)> {
    let n = s.len();
    if n == 0 {
        return None;
    }
    let ms = s.iter().sum::<f64>() / n as f64;
    let mv = v.iter().sum::<f64>() / n as f64;
    let sss: f64 = s.iter().map(|a| (a - ms).powi(2)).sum();
    if n < 2 || sss <= 1e-24 * (1.0 + ms * ms) {
        // One value has no scatter to estimate: the error is unknown (NaN), not zero.
        let var = if n > 1 {
            v.iter().map(|a| (a - mv).powi(2)).sum::<f64>() / (n - 1) as f64
        } else {
            f64::NAN
        };
        return Some((mv, 0.0, (var / n as f64).sqrt()));
    }
    let beta = s
        .iter()
        .zip(v)
        .map(|(a, b)| (a - ms) * (b - mv))
        .sum::<f64>()
        / sss;
    let alpha = mv - beta * ms;
    let se = if n > 2 {
        let res: f64 = s
            .iter()
            .zip(v)
            .map(|(a, b)| (b - alpha - beta * a).powi(2))
            .sum();
        let sigma2 = res / (n - 2) as f64;
        (sigma2 * (1.0 / n as f64 + ms * ms / sss)).sqrt()
    } else {
        // A line through two points leaves no residual to estimate the noise from.
        f64::NAN
    };
    Some((alpha, beta, se))
}

/// The measured jump of `v` across x = xc: (jump by line fits, its standard error, jump of the
/// means), from the points with 0 < |x − xc| ≤ band.
pub fn measured_jump(xs: &[f64], v: &[f64], xc: f64, band: f64) -> Option<(f64, f64, f64)> {
    let side = |right: bool| -> (Vec<f64>, Vec<f64>) {
        xs.iter()
            .zip(v)
            .filter(|(x, _)| {
                let d = *x - xc;
                d.abs() <= band && d != 0.0 && (d > 0.0) == right
            })
            .map(|(x, v)| (x - xc, *v))
            .unzip()
    };
    let (sl, vl) = side(false);
    let (sr, vr) = side(true);
    let (al, _, el) = line_fit(&sl, &vl)?;
    let (ar, _, er) = line_fit(&sr, &vr)?;
    let mean = |a: &[f64]| a.iter().sum::<f64>() / a.len() as f64;
    Some((ar - al, (el * el + er * er).sqrt(), mean(&vr) - mean(&vl)))
}

/// One side of a scan split: the fit's α at the split, its RSS and its leverage
/// 1/n + s̄²/S_ss (s²_α = σ̂² × leverage).
struct SideFit {
    alpha: f64,
    rss: f64,
    leverage: f64,
}

/// The least-squares line through (s, v) (s = x − x_s; at least two distinct s).
fn side_fit(pts: &[(f64, f64)], split: f64) -> SideFit {
    let n = pts.len() as f64;
    let ms = pts.iter().map(|p| p.0 - split).sum::<f64>() / n;
    let mv = pts.iter().map(|p| p.1).sum::<f64>() / n;
    let sss: f64 = pts.iter().map(|p| (p.0 - split - ms).powi(2)).sum();
    let beta = pts
        .iter()
        .map(|p| (p.0 - split - ms) * (p.1 - mv))
        .sum::<f64>()
        / sss;
    let alpha = mv - beta * ms;
    let rss = pts
        .iter()
        .map(|p| (p.1 - alpha - beta * (p.0 - split)).powi(2))
        .sum();
    SideFit {
        alpha,
        rss,
        leverage: 1.0 / n + ms * ms / sss,
    }
}

/// The upper-tail standard normal quantile z with P(Z > z) = p, 0 < p ≤ ½ (Abramowitz &
/// Stegun 26.2.23, |error| < 4.5e-4).
fn normal_upper_quantile(p: f64) -> f64 {
    let t = (-2.0 * p.ln()).sqrt();
    t - (2.515517 + 0.802853 * t + 0.010328 * t * t)
        / (1.0 + 1.432788 * t + 0.189269 * t * t + 0.001308 * t * t * t)
}

/// The upper-tail quantile of Student's t with ν degrees of freedom, P(T > t) = p: the
/// Cornish–Fisher expansion about the normal quantile z (Abramowitz & Stegun 26.7.5, to ν⁻⁴).
fn t_upper_quantile(p: f64, nu: f64) -> f64 {
    let z = normal_upper_quantile(p);
    let z2 = z * z;
    let g1 = (z2 + 1.0) * z / 4.0;
    let g2 = ((5.0 * z2 + 16.0) * z2 + 3.0) * z / 96.0;
    let g3 = (((3.0 * z2 + 19.0) * z2 + 17.0) * z2 - 15.0) * z / 384.0;
    let g4 = ((((79.0 * z2 + 776.0) * z2 + 1482.0) * z2 - 1920.0) * z2 - 945.0) * z / 92160.0;
    z + g1 / nu + g2 / nu.powi(2) + g3 / nu.powi(3) + g4 / nu.powi(4)
}

/// The family-wise level of the test of a split off the centre line.
pub const LOCATE_ALPHA: f64 = 0.05;

/// The jump of `v` across the crack nearest the centre line `xc`: the split within `window` of
/// it that fits best, kept if its step stands out of the noise (see the module docs), and the
/// jump there from the fits over `band`. None if the jump at `xc` cannot be formed.
pub fn located_jump(xs: &[f64], v: &[f64], xc: f64, band: f64, window: f64) -> Option<LocatedJump> {
    let as_jump = |j: (f64, f64, f64)| Jump {
        jump: j.0,
        std_error: j.1,
        means: j.2,
    };
    let centre = as_jump(measured_jump(xs, v, xc, band)?);
    let mut result = LocatedJump {
        x: xc,
        centre_x: xc,
        at: centre,
        centre,
        candidates: 0,
        best_x: xc,
        best_t: f64::NAN,
        threshold: f64::NAN,
    };
    // The scan set, sorted by x, and its distinct x.
    let mut set: Vec<(f64, f64)> = xs
        .iter()
        .zip(v)
        .filter(|(x, _)| {
            let d = *x - xc;
            d != 0.0 && d.abs() <= window + band
        })
        .map(|(x, v)| (*x, *v))
        .collect();
    set.sort_by(|p, q| p.0.total_cmp(&q.0));
    let n = set.len();
    if window <= 0.0 || n < 5 {
        return Some(result);
    }
    // Start index of each run of equal x.
    let starts: Vec<usize> = (0..n)
        .filter(|&i| i == 0 || set[i].0 != set[i - 1].0)
        .collect();
    // Candidates (split, index of the first right point), nearest x_c first.
    let mut candidates: Vec<(f64, usize)> = (2..starts.len().saturating_sub(1))
        .map(|g| {
            let (lo, hi) = (set[starts[g] - 1].0, set[starts[g]].0);
            let split = if lo < xc && xc < hi {
                xc
            } else {
                0.5 * (lo + hi)
            };
            (split, starts[g])
        })
        .filter(|(split, _)| (split - xc).abs() <= window)
        .collect();
    candidates.sort_by(|a, b| (a.0 - xc).abs().total_cmp(&(b.0 - xc).abs()));
    let dof = (n - 4) as f64;
    let mut best: Option<(f64, f64, f64)> = None; // (rss, split, t)
    for &(split, k) in &candidates {
        let (l, r) = (side_fit(&set[..k], split), side_fit(&set[k..], split));
        let rss = l.rss + r.rss;
        if best.is_none_or(|b| rss < b.0) {
            let j = r.alpha - l.alpha;
            let s = (rss / dof * (l.leverage + r.leverage)).sqrt();
            let t = if s > 0.0 {
                j / s
            } else if j != 0.0 {
                j.signum() * f64::INFINITY
            } else {
                0.0
            };
            best = Some((rss, split, t));
        }
    }
    let Some((_, split, t)) = best else {
        return Some(result);
    };
    let k = candidates.len();
    result.candidates = k;
    result.best_x = split;
    result.best_t = t;
    result.threshold = t_upper_quantile(LOCATE_ALPHA / (2.0 * k as f64), dof);
    if split != xc && t.abs() >= result.threshold {
        if let Some(j) = measured_jump(xs, v, split, band) {
            result.x = split;
            result.at = as_jump(j);
        }
    }
    Some(result)
}

/// The report of a located jump: at the crack (`jump_*`, its position `jump_x_mm`), at the
/// centre line (`jump_at_centre_*`) and the scan (candidates, best split, its t, the bound).
pub fn jump_report(j: Option<&LocatedJump>) -> Value {
    json!({
        "jump_dux_mm": j.map(|j| j.at.jump),
        "jump_std_error_mm": j.map(|j| j.at.std_error),
        "jump_means_mm": j.map(|j| j.at.means),
        "jump_x_mm": j.map(|j| j.x),
        "jump_off_centre": j.map(|j| j.off_centre()),
        "jump_at_centre_dux_mm": j.map(|j| j.centre.jump),
        "jump_at_centre_std_error_mm": j.map(|j| j.centre.std_error),
        "jump_scan": j.map(|j| json!({
            "candidates": j.candidates,
            "best_x_mm": j.best_x,
            "best_t": j.best_t.is_finite().then_some(j.best_t),
            "threshold_t": j.threshold.is_finite().then_some(j.threshold),
        })),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A&S 26.2.23 against tabulated quantiles: z(0.025) = 1.95996, z(0.001) = 3.09023,
    /// z(1e-4) = 3.71902.
    #[test]
    fn normal_quantile_matches_the_table() {
        for (p, z) in [(0.025, 1.959964), (0.001, 3.090232), (1e-4, 3.719016)] {
            assert!((normal_upper_quantile(p) - z).abs() < 4.5e-4, "{p}");
        }
    }

    /// Student's t quantiles from the tables (A&S table 26.10): t(0.025; 10) = 2.228,
    /// t(0.0025; 8) = 3.833, t(0.001; 28) = 3.408, t(0.005; 5) = 4.032.
    #[test]
    fn t_quantile_matches_the_table() {
        for (p, nu, t) in [
            (0.025, 10.0, 2.2281),
            (0.0025, 8.0, 3.8325),
            (0.001, 28.0, 3.4082),
            (0.005, 5.0, 4.0321),
        ] {
            let q = t_upper_quantile(p, nu);
            assert!((q / t - 1.0).abs() < 5e-3, "t({p}; {nu}) = {q} vs {t}");
        }
    }
}
