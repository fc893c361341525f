//! The opening profile along a known crack line, from one-sided regions on either side.
//!
//! A square subset that straddles a displacement discontinuity measures a blend of the two
//! sides. Here, at each station `P` on the line segment `a → b` (`t = (b − a)/|b − a|`,
//! `n = (−t_y, t_x)`, signed distance `d = (X − a)·n`), the plus side is the band of pixels with
//! `gap ≤ d ≤ gap + depth` and `|(X − P)·t| ≤ along/2`, the minus side its mirror image
//! (`−gap − depth ≤ d ≤ −gap`); pixels nearer than `gap` to the line are dropped, pixels outside
//! the image too (a station at the image edge uses what is left). Each side is refined by IC-GN
//! with its own parameters of the settings' shape function (centre `c`, the pixel nearest to
//! `P`), and its displacement is extrapolated to `P`: `u±(P) = u± + ∇u± · (P − c)` (affine;
//! quadratic: `+ ½ δᵀ ∇∇u± δ`, `δ = P − c`). The jump is `⟦u⟧ = u⁺(P) − u⁻(P)`; the
//! opening is `⟦u⟧·n`, the sliding `⟦u⟧·t`.
//!
//! # Noise and what limits it
//!
//! With independent image noise of std σ (both images), Gauss–Newton error propagation gives
//! `Var(opening) = 2σ² Σ± eᵀ H±⁻¹ e` with `e = (n_x, n_x δx, n_x δy, n_y, n_y δx, n_y δy)`
//! (quadratic: and `(n_x ½δx², n_x δx δy, n_x ½δy², n_y ½δx², …)`), `δ = P − c` ([`Station::noise_gain`] is its square root per unit σ; for a linear model with
//! Gaussian noise this is the Cramér–Rao bound of an unbiased estimate from these pixels). In one
//! dimension, for a band `d ∈ [g, g + D]` with uniform texture and `N` pixels per side, it is
//! `σ_u² (2 + 24 (g + D/2)² / D²)` with `σ_u²` the per-side translation variance `∝ 1/N`: the
//! normal strain ∂u_n/∂n, unknown on each side, multiplies the extrapolation distance, and
//! costs a factor ≈ 2.2 in std against faces known to translate rigidly. Fitting both sides
//! jointly with a shared displacement gradient does not help for regions symmetric about the
//! line (the shared slope is the mean of the two one-sided slopes; measured: ≤ 7 % lower std);
//! only more pixels do (std ∝ 1/√(along · depth)). The defaults (61 px along, 61 px deep, 4 px
//! gap) give ≈ 1.2 mpx for the rounding noise of 8-bit images and ≈ 11 mpx at 1 % noise with
//! 5 px speckles; the gap of 4 px keeps the cubic B-spline of the current image, whose
//! prefilter spreads the discontinuity at the line over a few pixels (weights 0.27^k), from
//! biasing the nearest pixels (measured on a rigidly opening crack, 16-bit: ≤ 0.5 mpx with a
//! 4 px gap, 2.8 mpx with 2 px, 8.5 mpx with 1 px).
//!
//! Within about 1.5 region depths of a crack tip the displacement field on each side is no
//! longer affine over the region and the extrapolation is biased; [`projected_profile`] gives,
//! for a known displacement field, the opening this measurement returns without noise (its
//! Gauss–Newton projection), to tell that bias from noise.

use crate::dic::bspline::BSpline;
use crate::dic::icgn::RefSubset;
use crate::dic::propagate::DicField;
use crate::dic::quality::{QualityGate, Status};
use crate::dic::shape_function::{recentre, Params, ShapeFunction};
use crate::dic::synth_field::DisplacementField;

/// A straight line segment in image coordinates (px).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CrackLine {
    pub a: [f64; 2],
    pub b: [f64; 2],
}

impl CrackLine {
    /// Unit tangent t and normal n = (−t_y, t_x).
    pub fn frame(&self) -> ([f64; 2], [f64; 2]) {
        let (dx, dy) = (self.b[0] - self.a[0], self.b[1] - self.a[1]);
        let l = (dx * dx + dy * dy).sqrt();
        let t = [dx / l, dy / l];
        (t, [-t[1], t[0]])
    }
    pub fn length(&self) -> f64 {
        ((self.b[0] - self.a[0]).powi(2) + (self.b[1] - self.a[1]).powi(2)).sqrt()
    }
}

/// One station of the opening profile.
#[derive(Clone, Copy, Debug)]
pub struct Station {
    /// Arc length from `a` (px).
    pub s: f64,
    pub x: f64,
    pub y: f64,
    /// Displacement of the plus and minus side at the station, extrapolated to the line.
    pub u_plus: [f64; 2],
    pub u_minus: [f64; 2],
    /// ⟦u⟧·n and ⟦u⟧·t (px).
    pub opening: f64,
    pub sliding: f64,
    /// Predicted standard deviation of `opening` per unit image noise std (px per grey level):
    /// `√(2 Σ± eᵀ H±⁻¹ e)` with `e` the opening's sensitivity to each half's parameters.
    pub noise_gain: f64,
    /// The lower of the two halves' ZNCC.
    pub zncc: f64,
    pub status: Status,
}

/// Settings of the profile measurement.
#[derive(Clone, Debug)]
pub struct SplitSettings {
    /// Length of each half subset along the line (px).
    pub along: f64,
    /// Extent of each half subset normal to the line, beyond the gap (px).
    pub depth: f64,
    /// Station spacing along the line (px).
    pub spacing: f64,
    /// Pixels nearer than this to the line are excluded (px).
    pub gap: f64,
    pub gate: QualityGate,
    pub tol: f64,
    /// The shape function of each side's fit.
    pub shape: ShapeFunction,
}

impl Default for SplitSettings {
    fn default() -> Self {
        SplitSettings {
            along: 61.0,
            depth: 61.0,
            spacing: 10.0,
            gap: 4.0,
            gate: QualityGate::default(),
            tol: 1e-5,
            shape: ShapeFunction::Affine,
        }
    }
}

/// The accepted grid point of `field` nearest to `p` on the given side of the line (for the
/// initial guess), or zero displacement.
fn guess_from(field: Option<&DicField>, line: &CrackLine, p: [f64; 2], side: f64) -> Params {
    let (_, n) = line.frame();
    let mut best: Option<(f64, Params)> = None;
    if let Some(f) = field {
        for q in f.accepted() {
            let d = (q.x - line.a[0]) * n[0] + (q.y - line.a[1]) * n[1];
            if d * side <= 0.0 {
                continue;
            }
            let r2 = (q.x - p[0]).powi(2) + (q.y - p[1]).powi(2);
            if best.is_none_or(|b| r2 < b.0) {
                best = Some((r2, ShapeFunction::translation(q.p[0], q.p[3])));
            }
        }
    }
    best.map_or([0.0; 12], |b| b.1)
}

/// The station positions along `line`.
fn stations(line: &CrackLine, s: &SplitSettings) -> Vec<(f64, [f64; 2])> {
    let (t, _) = line.frame();
    let count = (line.length() / s.spacing).floor() as usize + 1;
    (0..count)
        .map(|k| {
            let sk = k as f64 * s.spacing;
            (sk, [line.a[0] + t[0] * sk, line.a[1] + t[1] * sk])
        })
        .collect()
}

/// One side of a station: the reference region and the sensitivities of the opening and the
/// sliding to its parameters (`u(P)·n`, `u(P)·t` with `u(P)` the shape function at `P − c`).
struct SideRegion {
    sub: RefSubset,
    e_open: Params,
    e_slide: Params,
}

/// The plus (`side` = 1) or minus (−1) region of the station at `p`, clipped to the image;
/// `None` if too few pixels remain.
fn side_region(
    fs: &BSpline,
    line: &CrackLine,
    p: [f64; 2],
    side: f64,
    s: &SplitSettings,
) -> Option<SideRegion> {
    let (t, n) = line.frame();
    let c = [p[0].round(), p[1].round()];
    if c[0] < 0.0 || c[1] < 0.0 || c[0] > (fs.width - 1) as f64 || c[1] > (fs.height - 1) as f64 {
        return None;
    }
    let reach = (0.5 * s.along).hypot(s.gap + s.depth).ceil() as i64;
    let mut offs = Vec::new();
    for j in -reach..=reach {
        for i in -reach..=reach {
            let (x, y) = (c[0] + i as f64, c[1] + j as f64);
            if x < 0.0 || y < 0.0 || x > (fs.width - 1) as f64 || y > (fs.height - 1) as f64 {
                continue;
            }
            let d = ((x - line.a[0]) * n[0] + (y - line.a[1]) * n[1]) * side;
            let a = (x - p[0]) * t[0] + (y - p[1]) * t[1];
            if d >= s.gap - 1e-9 && d <= s.gap + s.depth && a.abs() <= 0.5 * s.along {
                offs.push([i as f64, j as f64]);
            }
        }
    }
    let sub = RefSubset::new(fs, [c[0] as usize, c[1] as usize], offs, s.shape)?;
    let d = [p[0] - c[0], p[1] - c[1]];
    Some(SideRegion {
        sub,
        e_open: s.shape.point_sensitivity(n, d),
        e_slide: s.shape.point_sensitivity(t, d),
    })
}

fn dot(a: &Params, b: &Params) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// The opening profile along `line` between the reference (B-spline `fs`) and the current
/// image (`gs`). `field`, a grid result of the same pair, supplies initial guesses.
pub fn opening_profile(
    fs: &BSpline,
    gs: &BSpline,
    max_value: f64,
    line: &CrackLine,
    field: Option<&DicField>,
    s: &SplitSettings,
) -> Vec<Station> {
    let (t, n) = line.frame();
    stations(line, s)
        .into_iter()
        .map(|(sk, p)| {
            let mut st = Station {
                s: sk,
                x: p[0],
                y: p[1],
                u_plus: [f64::NAN; 2],
                u_minus: [f64::NAN; 2],
                opening: f64::NAN,
                sliding: f64::NAN,
                zncc: f64::NAN,
                noise_gain: f64::NAN,
                status: Status::OutOfImage,
            };
            let mut var_gain = 0.0;
            let mut sides = [[f64::NAN; 2]; 2];
            let mut zmin = f64::INFINITY;
            for (si, side) in [1.0, -1.0].into_iter().enumerate() {
                let Some(reg) = side_region(fs, line, p, side, s) else {
                    return st;
                };
                let noise_std = reg.sub.noise_std(0.01 * max_value);
                if noise_std.is_nan() || noise_std > 2.0 * s.gate.max_noise_std {
                    st.status = Status::LowTexture;
                    return st;
                }
                let p0 = guess_from(field, line, p, side);
                let r = reg.sub.refine(gs, p0, s.gate.max_iterations, s.tol);
                if !r.inside {
                    return st;
                }
                if !r.converged {
                    st.status = Status::NotConverged;
                    return st;
                }
                zmin = zmin.min(r.zncc);
                var_gain += 2.0 * reg.sub.variance_factor(&reg.e_open);
                let q = recentre(&r.p, [p[0] - reg.sub.centre[0], p[1] - reg.sub.centre[1]]);
                sides[si] = [q[0], q[3]];
            }
            st.zncc = zmin;
            st.noise_gain = var_gain.sqrt();
            st.u_plus = sides[0];
            st.u_minus = sides[1];
            let jump = [sides[0][0] - sides[1][0], sides[0][1] - sides[1][1]];
            st.opening = jump[0] * n[0] + jump[1] * n[1];
            st.sliding = jump[0] * t[0] + jump[1] * t[1];
            st.status = if zmin >= s.gate.min_zncc {
                Status::Ok
            } else {
                Status::LowCorrelation
            };
            st
        })
        .collect()
}

/// For a known small displacement field `u` (px), the opening and sliding each station of
/// [`opening_profile`] returns without noise and interpolation error: the Gauss–Newton
/// projection of `u` onto each side's warp ([`RefSubset::project`]), extrapolated to the
/// line. The difference from the field's true jump is the bias of the one-sided extrapolation
/// (near a crack tip). `[NaN; 2]` where a station has no usable region.
pub fn projected_profile(
    fs: &BSpline,
    line: &CrackLine,
    s: &SplitSettings,
    u: &dyn DisplacementField,
) -> Vec<[f64; 2]> {
    stations(line, s)
        .into_iter()
        .map(|(_, p)| {
            let mut out = [0.0; 2];
            for side in [1.0, -1.0] {
                let proj = side_region(fs, line, p, side, s)
                    .and_then(|reg| reg.sub.project(|x| u.displacement(x)).map(|q| (reg, q)));
                let Some((reg, q)) = proj else {
                    return [f64::NAN; 2];
                };
                out[0] += side * dot(&reg.e_open, &q);
                out[1] += side * dot(&reg.e_slide, &q);
            }
            out
        })
        .collect()
}

/// The predicted std of the mean opening over the stations `which` (indices into the profile),
/// per unit image noise std (px per grey level), with the covariance of overlapping stations:
/// `√(2 Σ_pixels (Σ_k ±c_k / K)²)`, `c_k` the pixel sensitivities of station k's opening
/// ([`RefSubset::sensitivities`]). NaN if a station has no usable region.
pub fn mean_noise_gain(fs: &BSpline, line: &CrackLine, s: &SplitSettings, which: &[usize]) -> f64 {
    let all = stations(line, s);
    let w = fs.width;
    let mut acc = vec![0.0; w * fs.height];
    let k = which.len() as f64;
    for &i in which {
        let Some(&(_, p)) = all.get(i) else {
            return f64::NAN;
        };
        for side in [1.0, -1.0] {
            let Some(reg) = side_region(fs, line, p, side, s) else {
                return f64::NAN;
            };
            let Some(c) = reg.sub.sensitivities(&reg.e_open) else {
                return f64::NAN;
            };
            for (o, ck) in reg.sub.offsets().iter().zip(c) {
                let (x, y) = (reg.sub.centre[0] + o[0], reg.sub.centre[1] + o[1]);
                acc[y as usize * w + x as usize] += side * ck / k;
            }
        }
    }
    (2.0 * acc.iter().map(|v| v * v).sum::<f64>()).sqrt()
}

/// The crack tip: walking from the station at `a` (the crack mouth) towards `b`, the arc
/// length where the opening first falls below `threshold`, linearly interpolated between the
/// two stations around the crossing. `None` if it never falls below.
pub fn tip_position(stations: &[Station], threshold: f64) -> Option<f64> {
    let ok: Vec<&Station> = stations.iter().filter(|s| s.status == Status::Ok).collect();
    for w in ok.windows(2) {
        let (p, q) = (w[0], w[1]);
        if p.opening >= threshold && q.opening < threshold {
            let f = (p.opening - threshold) / (p.opening - q.opening);
            return Some(p.s + f * (q.s - p.s));
        }
    }
    None
}

/// The crack tip by a least-squares step fit to the whole profile: the opening is modelled as
/// `w̄ R(s)`, `R` the step at the tip seen through a window of length `along` (1 behind the tip,
/// a linear ramp over ±along/2, 0 ahead), and the tip `s_tip` (on a 0.25 px grid along the
/// line) and `w̄` (in closed form) minimise the squared residual over the accepted stations.
/// Unlike a threshold crossing, a single noisy station far from the tip cannot capture it.
/// `None` with fewer than 3 accepted stations or no positive step.
pub fn tip_position_fit(stations: &[Station], along: f64) -> Option<f64> {
    let ok: Vec<(f64, f64)> = stations
        .iter()
        .filter(|s| s.status == Status::Ok && s.opening.is_finite())
        .map(|s| (s.s, s.opening))
        .collect();
    if ok.len() < 3 {
        return None;
    }
    let (lo, hi) = ok
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
            (a.min(p.0), b.max(p.0))
        });
    let ramp = |s: f64, tip: f64| (0.5 + (tip - s) / along.max(1e-9)).clamp(0.0, 1.0);
    let mut best: Option<(f64, f64)> = None;
    let n = ((hi - lo) / 0.25).ceil() as usize;
    for k in 0..=n {
        let tip = lo + 0.25 * k as f64;
        let (mut rr, mut ro, mut oo) = (0.0, 0.0, 0.0);
        for &(s, o) in &ok {
            let r = ramp(s, tip);
            rr += r * r;
            ro += r * o;
            oo += o * o;
        }
        if rr <= 0.0 || ro <= 0.0 {
            continue;
        }
        let res = oo - ro * ro / rr;
        if best.is_none_or(|b| res < b.1) {
            best = Some((tip, res));
        }
    }
    best.map(|b| b.0)
}
