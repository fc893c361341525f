//! Inverse-compositional Gauss–Newton (IC-GN) sub-pixel refinement with an affine subset shape
//! function (Baker & Matthews 2004; Pan, Li & Tong 2013).
//!
//! A reference subset: pixels `X = c + ξ` (`ξ` integer offsets from the centre `c`). The affine
//! warp with `p = (u, u_x, u_y, v, v_x, v_y)` is
//!
//! ```text
//! W(ξ; p) = [1+u_x  u_y  u; v_x  1+v_y  v] · (ξ, η, 1)ᵀ,   current position x = c + W(ξ; p)
//! ```
//!
//! The criterion is the zero-normalised SSD
//! `C(p) = Σ [ (f(c + W(ξ; Δp)) − f̄)/Δf − (g(c + W(ξ; p)) − ḡ)/Δg ]²`, with `Δf = √Σ(f − f̄)²`.
//! Linearising in Δp around 0 (the reference side, hence the Hessian is computed once):
//!
//! ```text
//! Δp = −H⁻¹ Σ Jᵀ [ (f − f̄) − (Δf/Δg)(g − ḡ) ],   J = ∇f · ∂W/∂p = (f_x, f_x ξ, f_x η, f_y, f_y ξ, f_y η)
//! H = Σ Jᵀ J,    update  W(p) ← W(p) ∘ W(Δp)⁻¹
//! ```
//!
//! `f`, `∇f` come from the reference B-spline at the (integer) pixels; `g` from the current
//! image's B-spline at the warped positions. Converged when
//! `√(Δu² + Δv² + h²(Δu_x² + Δu_y² + Δv_x² + Δv_y²)) < tol` (h the half subset size).
//! Reported correlation: ZNCC = 1 − C/2.
//!
//! The once-per-subset sums (H, Σ J, Σ J (f − f̄)) are taken in `subset_sums`; each iteration
//! is one pass over the warped subset (Σ g, Σ g², Σ (f − f̄) g, Σ J g) in `warped_sums`, on
//! x86-64 with AVX2 + FMA with the four-point B-spline evaluation of `bspline_avx2`.

use std::cell::RefCell;
use std::sync::Arc;

use nalgebra::{Matrix6, Vector6};

use crate::dic::bspline::{BSpline, NodeGradients};
use crate::dic::subset_sums::{subset_sums, Pixels};
use crate::dic::warped_sums::warped_sums;

/// A subset shape: its integer offsets and what the loops over a subset need of them, shared
/// by all subsets of that shape.
#[derive(Debug)]
struct Shape {
    offsets: Arc<[[f64; 2]]>,
    /// ξ and η of the offsets as separate arrays (for lane-wise loads).
    xi: Vec<f64>,
    eta: Vec<f64>,
    /// Bounding box of the offsets `[min, max]`.
    bounds: [[f64; 2]; 2],
    /// Runs of offsets in consecutive columns of one row: `(first index, ξ, η, length)`; the
    /// node data of a run is one contiguous slice of the image.
    runs: Vec<(usize, i64, i64, usize)>,
}

impl Shape {
    /// `None` with fewer than 6 pixels (an affine warp has 6 parameters).
    fn new(offsets: Arc<[[f64; 2]]>) -> Option<Self> {
        if offsets.len() < 6 {
            return None;
        }
        let mut bounds = [[f64::INFINITY; 2], [f64::NEG_INFINITY; 2]];
        let mut runs: Vec<(usize, i64, i64, usize)> = Vec::new();
        for (k, o) in offsets.iter().enumerate() {
            for a in 0..2 {
                bounds[0][a] = bounds[0][a].min(o[a]);
                bounds[1][a] = bounds[1][a].max(o[a]);
            }
            let (i, j) = (o[0] as i64, o[1] as i64);
            match runs.last_mut() {
                Some((_, i0, j0, len)) if *j0 == j && *i0 + *len as i64 == i => *len += 1,
                _ => runs.push((k, i, j, 1)),
            }
        }
        Some(Shape {
            xi: offsets.iter().map(|o| o[0]).collect(),
            eta: offsets.iter().map(|o| o[1]).collect(),
            offsets,
            bounds,
            runs,
        })
    }

    fn len(&self) -> usize {
        self.offsets.len()
    }

    /// True if every pixel of the shape centred at `c` lies in a `width × height` image (the
    /// bounding box does).
    fn fits(&self, c: [f64; 2], width: usize, height: usize) -> bool {
        let [lo, hi] = self.bounds;
        c[0] + lo[0] >= 0.0
            && c[1] + lo[1] >= 0.0
            && c[0] + hi[0] <= (width - 1) as f64
            && c[1] + hi[1] <= (height - 1) as f64
    }
}

/// A prepared reference subset.
#[derive(Clone, Debug)]
pub struct RefSubset {
    /// Centre `c` (a pixel centre).
    pub centre: [f64; 2],
    /// f − f̄ at each pixel.
    pub f: Vec<f64>,
    /// Δf = √Σ(f − f̄)².
    pub norm_f: f64,
    /// RMS gradient √(Σ|∇f|²/n), grey levels per px.
    pub rms_gradient: f64,
    /// Largest |ξ| component (for the convergence norm).
    pub half: f64,
    shape: Arc<Shape>,
    /// ∂f/∂x and ∂f/∂y at each pixel; J = (f_x, f_x ξ, f_x η, f_y, f_y ξ, f_y η) is formed
    /// from them where needed.
    gx: Vec<f64>,
    gy: Vec<f64>,
    /// Σ J and Σ J (f − f̄): with them one pass over the warped subset gives the update.
    sum_j: [f64; 6],
    sum_jf: [f64; 6],
    /// Σ (f − f̄) (zero up to rounding).
    sum_f: f64,
    hinv: Option<Matrix6<f64>>,
}

/// The outcome of one refinement.
#[derive(Clone, Copy, Debug)]
pub struct IcgnResult {
    pub p: [f64; 6],
    pub zncc: f64,
    pub iterations: usize,
    pub converged: bool,
    /// False if the warped subset left the current image.
    pub inside: bool,
}

impl RefSubset {
    /// The subset at pixel `centre` with the given integer offsets; `None` if a pixel lies
    /// outside the reference image.
    pub fn new(
        f: &BSpline,
        centre: [usize; 2],
        offsets: impl Into<Arc<[[f64; 2]]>>,
    ) -> Option<Self> {
        let shape = Arc::new(Shape::new(offsets.into())?);
        let c = [centre[0] as f64, centre[1] as f64];
        if !shape.fits(c, f.width, f.height) {
            return None;
        }
        let n = shape.len();
        let (mut v, mut gx, mut gy) = (
            Vec::with_capacity(n),
            Vec::with_capacity(n),
            Vec::with_capacity(n),
        );
        for o in shape.offsets.iter() {
            let (fv, g) = f.value_gradient(c[0] + o[0], c[1] + o[1]);
            v.push(fv);
            gx.push(g[0]);
            gy.push(g[1]);
        }
        Some(Self::finish(c, shape, v, gx, gy))
    }

    /// As [`RefSubset::new`], from precomputed pixel values and gradients.
    pub fn from_nodes(
        g: &NodeGradients,
        centre: [usize; 2],
        offsets: impl Into<Arc<[[f64; 2]]>>,
    ) -> Option<Self> {
        Self::from_shape(g, centre, Arc::new(Shape::new(offsets.into())?))
    }

    /// [`RefSubset::from_nodes`] of a prepared shape: the node data is copied run by run.
    fn from_shape(g: &NodeGradients, centre: [usize; 2], shape: Arc<Shape>) -> Option<Self> {
        let c = [centre[0] as f64, centre[1] as f64];
        if !shape.fits(c, g.width, g.height) {
            return None;
        }
        let n = shape.len();
        let (mut v, mut gx, mut gy) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        for &(k, i, j, len) in &shape.runs {
            let start = (centre[1] as i64 + j) as usize * g.width + (centre[0] as i64 + i) as usize;
            v[k..k + len].copy_from_slice(&g.value[start..start + len]);
            gx[k..k + len].copy_from_slice(&g.gx[start..start + len]);
            gy[k..k + len].copy_from_slice(&g.gy[start..start + len]);
        }
        Some(Self::finish(c, shape, v, gx, gy))
    }

    /// The subset from the pixel values `f` and gradients `(gx, gy)` (in the order of the
    /// shape's offsets).
    fn finish(c: [f64; 2], shape: Arc<Shape>, mut f: Vec<f64>, gx: Vec<f64>, gy: Vec<f64>) -> Self {
        let n = shape.len();
        let mean = f.iter().sum::<f64>() / n as f64;
        let s = subset_sums(
            &Pixels {
                xi: &shape.xi,
                eta: &shape.eta,
                gx: &gx,
                gy: &gy,
            },
            &mut f,
            mean,
        );
        let mom = s.moments;
        let norm_f = s.sum_f2.sqrt();
        let rms_gradient = ((mom[0][0] + mom[2][0]) / n as f64).sqrt();
        // J index a → (gradient component, monomial of {1, ξ, η}); H[a][b] = M[P][μ] with
        // P = f_(a) f_(b) and μ the product of the two monomials.
        const GA: [usize; 6] = [0, 0, 0, 1, 1, 1];
        const MA: [usize; 6] = [0, 1, 2, 0, 1, 2];
        const MONO: [[usize; 3]; 3] = [[0, 1, 2], [1, 3, 4], [2, 4, 5]];
        let h = Matrix6::<f64>::from_fn(|a, b| mom[GA[a] + GA[b]][MONO[MA[a]][MA[b]]]);
        let [lo, hi] = shape.bounds;
        let half = lo
            .iter()
            .chain(&hi)
            .map(|v| v.abs())
            .fold(0.0, f64::max)
            .max(1.0);
        RefSubset {
            centre: c,
            f,
            norm_f,
            rms_gradient,
            half,
            shape,
            gx,
            gy,
            sum_j: s.sum_j,
            sum_jf: s.sum_jf,
            sum_f: s.sum_f,
            hinv: h.try_inverse(),
        }
    }

    /// Integer offsets ξ of the subset's pixels (shared between subsets of one shape).
    pub fn offsets(&self) -> &[[f64; 2]] {
        &self.shape.offsets
    }

    /// Runs of pixels in consecutive columns of one row, `(first index, ξ, η, length)`, in
    /// the order of `offsets`: pixels `k..k + length` are at `ξ..ξ + length` in row `η`.
    pub fn runs(&self) -> &[(usize, i64, i64, usize)] {
        &self.shape.runs
    }

    /// Bounding box of the offsets `[min, max]`.
    pub fn bounds(&self) -> [[f64; 2]; 2] {
        self.shape.bounds
    }

    /// `eᵀ H⁻¹ e`: with independent noise of std σ in both images, the variance of the linear
    /// combination `e · p` of the refined parameters is `2 σ² eᵀ H⁻¹ e` (Gauss–Newton error
    /// propagation, the factor 2 for the noise of both images). NaN if H is singular.
    pub fn variance_factor(&self, e: &[f64; 6]) -> f64 {
        match &self.hinv {
            Some(h) => {
                let v = Vector6::from_column_slice(e);
                (v.transpose() * h * v)[(0, 0)]
            }
            None => f64::NAN,
        }
    }

    /// The Gauss–Newton projection of a small displacement field onto the affine warp: the
    /// parameters `H⁻¹ Σ J (∇f · u(c + ξ))` that IC-GN converges to, to first order in `u`, for
    /// a current image `g(x) = f(X)`, `x = X + u(X)`, without noise or interpolation error.
    /// `None` if H is singular.
    pub fn project(&self, u: impl Fn([f64; 2]) -> [f64; 2]) -> Option<[f64; 6]> {
        let hinv = self.hinv?;
        let mut b = Vector6::<f64>::zeros();
        for (k, o) in self.offsets().iter().enumerate() {
            let d = u([self.centre[0] + o[0], self.centre[1] + o[1]]);
            let j = self.jacobian(k);
            let s = j[0] * d[0] + j[3] * d[1];
            for a in 0..6 {
                b[a] += j[a] * s;
            }
        }
        let p = hinv * b;
        Some([p[0], p[1], p[2], p[3], p[4], p[5]])
    }

    /// The sensitivity of `e · p` to the grey level of each subset pixel,
    /// `eᵀ H⁻¹ J_k` (in the order of `offsets`): with independent noise, the covariance of two
    /// such combinations is `2σ²` times the sum of their sensitivities' products over shared
    /// pixels. `None` if H is singular.
    pub fn sensitivities(&self, e: &[f64; 6]) -> Option<Vec<f64>> {
        let hinv = self.hinv?;
        let w = hinv * Vector6::from_column_slice(e);
        Some(
            (0..self.shape.len())
                .map(|k| {
                    let j = self.jacobian(k);
                    (0..6).map(|a| w[a] * j[a]).sum()
                })
                .collect(),
        )
    }

    /// J of pixel `k`: `(f_x, f_x ξ, f_x η, f_y, f_y ξ, f_y η)`.
    fn jacobian(&self, k: usize) -> [f64; 6] {
        let (xi, eta, gx, gy) = (self.shape.xi[k], self.shape.eta[k], self.gx[k], self.gy[k]);
        [gx, gx * xi, gx * eta, gy, gy * xi, gy * eta]
    }

    /// Offsets and gradients of the subset's pixels (in the order of `offsets`).
    pub(crate) fn pixels(&self) -> Pixels<'_> {
        Pixels {
            xi: &self.shape.xi,
            eta: &self.shape.eta,
            gx: &self.gx,
            gy: &self.gy,
        }
    }

    /// The predicted std (px) of the centre displacement (the larger of u and v) for image
    /// noise of std `sigma` grey levels: `σ √(2 max([H⁻¹]_uu, [H⁻¹]_vv))`; infinite if H is
    /// singular.
    pub fn noise_std(&self, sigma: f64) -> f64 {
        let a = self.variance_factor(&[1.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
        let b = self.variance_factor(&[0.0, 0.0, 0.0, 1.0, 0.0, 0.0]);
        let v = a.max(b);
        if v.is_finite() {
            sigma * (2.0 * v).sqrt()
        } else {
            f64::INFINITY
        }
    }

    /// The square subset of side `2 half + 1`, from precomputed pixel gradients.
    pub fn square_nodes(g: &NodeGradients, centre: [usize; 2], half: usize) -> Option<Self> {
        thread_local! {
            static SQUARE: RefCell<Option<(usize, Arc<Shape>)>> = const { RefCell::new(None) };
        }
        let shape = SQUARE.with(|c| {
            let mut c = c.borrow_mut();
            match &*c {
                Some((h, s)) if *h == half => Some(s.clone()),
                _ => {
                    let s = Arc::new(Shape::new(square_offsets(half).into())?);
                    *c = Some((half, s.clone()));
                    Some(s)
                }
            }
        })?;
        Self::from_shape(g, centre, shape)
    }

    /// The square subset of side `2 half + 1`.
    pub fn square(f: &BSpline, centre: [usize; 2], half: usize) -> Option<Self> {
        Self::new(f, centre, square_offsets(half))
    }

    /// IC-GN from the initial guess `p0`.
    pub fn refine(&self, g: &BSpline, p0: [f64; 6], max_iter: usize, tol: f64) -> IcgnResult {
        let mut p = p0;
        let mut out = IcgnResult {
            p,
            zncc: f64::NAN,
            iterations: 0,
            converged: false,
            inside: true,
        };
        let Some(hinv) = self.hinv else {
            return out;
        };
        if self.norm_f <= 0.0 {
            return out;
        }
        let n = self.shape.len() as f64;
        let nf2 = self.norm_f * self.norm_f;
        for it in 1..=max_iter {
            let [u, ux, uy, v, vx, vy] = p;
            // The warp is affine: the subset stays inside if its bounding box's corners do.
            let (cx, cy) = (self.centre[0] + u, self.centre[1] + v);
            let (a11, a12, a21, a22) = (1.0 + ux, uy, vx, 1.0 + vy);
            let warp = |o: &[f64; 2]| (cx + a11 * o[0] + a12 * o[1], cy + a21 * o[0] + a22 * o[1]);
            let [lo, hi] = self.shape.bounds;
            let corners = [
                [lo[0], lo[1]],
                [hi[0], lo[1]],
                [lo[0], hi[1]],
                [hi[0], hi[1]],
            ];
            if !corners.iter().all(|o| {
                let (x, y) = warp(o);
                g.inside(x, y)
            }) {
                out.inside = false;
                out.p = p;
                out.iterations = it;
                return out;
            }
            // One pass: Σg, Σg², Σ f g and Σ J g.
            let s = warped_sums(&self.pixels(), &self.f, g, [cx, cy, a11, a12, a21, a22]);
            let gm = s.sum_g / n;
            let ng2 = s.sum_g2 - s.sum_g * gm;
            if ng2 <= 0.0 || !ng2.is_finite() {
                out.p = p;
                out.iterations = it;
                return out;
            }
            let ratio = self.norm_f / ng2.sqrt();
            // Σ J [(f − f̄) − ratio (g − ḡ)] and the criterion Σ [(f − f̄) − ratio (g − ḡ)]².
            let mut b = Vector6::<f64>::zeros();
            for a in 0..6 {
                b[a] = self.sum_jf[a] - ratio * (s.sum_jg[a] - gm * self.sum_j[a]);
            }
            let sfg_c = s.sum_fg - gm * self.sum_f;
            let c = nf2 - 2.0 * ratio * sfg_c + ratio * ratio * ng2;
            let dp = -(hinv * b);
            p = compose_inverse(p, [dp[0], dp[1], dp[2], dp[3], dp[4], dp[5]]);
            out.zncc = 1.0 - 0.5 * c / (self.norm_f * self.norm_f);
            out.iterations = it;
            let h2 = self.half * self.half;
            let norm = (dp[0] * dp[0]
                + dp[3] * dp[3]
                + h2 * (dp[1] * dp[1] + dp[2] * dp[2] + dp[4] * dp[4] + dp[5] * dp[5]))
                .sqrt();
            if !norm.is_finite() {
                break;
            }
            if norm < tol {
                out.converged = true;
                break;
            }
        }
        out.p = p;
        out
    }
}

/// True if the CPU has AVX2 and FMA (checked once).
#[cfg(target_arch = "x86_64")]
pub(crate) fn avx2() -> bool {
    static HAS: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    *HAS.get_or_init(|| is_x86_feature_detected!("avx2") && is_x86_feature_detected!("fma"))
}

/// The offsets of a square subset of side `2 half + 1`, row by row.
pub fn square_offsets(half: usize) -> Vec<[f64; 2]> {
    let h = half as i64;
    (-h..=h)
        .flat_map(|j| (-h..=h).map(move |i| [i as f64, j as f64]))
        .collect()
}

/// The affine warp `p` re-centred at the offset `d` from its centre: the same displacement
/// field, `u(c + d + ξ) = u + u_x (d_x + ξ) + u_y (d_y + η)` (likewise v).
pub fn recentre(p: [f64; 6], d: [f64; 2]) -> [f64; 6] {
    let [dx, dy] = d;
    [
        p[0] + p[1] * dx + p[2] * dy,
        p[1],
        p[2],
        p[3] + p[4] * dx + p[5] * dy,
        p[4],
        p[5],
    ]
}

/// W(p) ∘ W(Δp)⁻¹ as parameters.
pub fn compose_inverse(p: [f64; 6], dp: [f64; 6]) -> [f64; 6] {
    // W(Δp) = [a b tx; c d ty]; its inverse: M⁻¹ and −M⁻¹ t.
    let (a, b, tx) = (1.0 + dp[1], dp[2], dp[0]);
    let (c, d, ty) = (dp[4], 1.0 + dp[5], dp[3]);
    let det = a * d - b * c;
    let (ia, ib, ic, id) = (d / det, -b / det, -c / det, a / det);
    let (itx, ity) = (-(ia * tx + ib * ty), -(ic * tx + id * ty));
    // W(p) = [A B U; C D V].
    let (pa, pb, pu) = (1.0 + p[1], p[2], p[0]);
    let (pc, pd, pv) = (p[4], 1.0 + p[5], p[3]);
    let na = pa * ia + pb * ic;
    let nb = pa * ib + pb * id;
    let nu = pa * itx + pb * ity + pu;
    let nc = pc * ia + pd * ic;
    let nd = pc * ib + pd * id;
    let nv = pc * itx + pd * ity + pv;
    [nu, na - 1.0, nb, nv, nc, nd - 1.0]
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::dic::image_io::GreyImage;

    /// A deterministic rough test image.
    pub(crate) fn image(w: usize, h: usize) -> GreyImage {
        let mut img = GreyImage::filled(w, h, 0.0, 255.0);
        for (k, v) in img.data.iter_mut().enumerate() {
            let (x, y) = ((k % w) as f64, (k / w) as f64);
            *v = 120.0
                + 60.0 * (0.7 * x + 0.2 * y).sin() * (0.5 * y - 0.3 * x).cos()
                + ((k * 7919) % 31) as f64;
        }
        img
    }

    #[test]
    fn subset_sums_match_direct_sums() {
        let f = image(60, 50);
        let fs = BSpline::new(&f);
        let nodes = NodeGradients::new(&fs);
        // A disc with a hole: rows of several runs and lengths not a multiple of 4.
        let offsets: Vec<[f64; 2]> = (-6i64..=6)
            .flat_map(|j| (-6i64..=6).map(move |i| [i as f64, j as f64]))
            .filter(|o| (4.0..=40.0).contains(&(o[0] * o[0] + o[1] * o[1])))
            .collect();
        let c = [29, 23];
        for sub in [
            RefSubset::from_nodes(&nodes, c, offsets.clone()).expect("nodes"),
            RefSubset::new(&fs, c, offsets.clone()).expect("spline"),
        ] {
            let n = offsets.len() as f64;
            let vals: Vec<(f64, [f64; 2])> = offsets
                .iter()
                .map(|o| fs.value_gradient(c[0] as f64 + o[0], c[1] as f64 + o[1]))
                .collect();
            let mean = vals.iter().map(|v| v.0).sum::<f64>() / n;
            let mut h = Matrix6::<f64>::zeros();
            let (mut sj, mut sjf, mut sf2) = ([0.0; 6], [0.0; 6], 0.0);
            for (k, (o, (v, g))) in offsets.iter().zip(&vals).enumerate() {
                let j = [
                    g[0],
                    g[0] * o[0],
                    g[0] * o[1],
                    g[1],
                    g[1] * o[0],
                    g[1] * o[1],
                ];
                assert!((sub.f[k] - (v - mean)).abs() < 1e-9);
                for a in 0..6 {
                    sj[a] += j[a];
                    sjf[a] += j[a] * (v - mean);
                    for b in 0..6 {
                        h[(a, b)] += j[a] * j[b];
                    }
                }
                sf2 += (v - mean) * (v - mean);
            }
            let close = |a: f64, b: f64, scale: f64| (a - b).abs() <= 1e-10 * scale;
            let hmax = h.abs().max();
            let hs = sub.hinv.expect("H regular").try_inverse().expect("inverse");
            for a in 0..6 {
                assert!(close(
                    sub.sum_j[a],
                    sj[a],
                    1.0 + sj.iter().map(|x| x.abs()).sum::<f64>()
                ));
                assert!(close(
                    sub.sum_jf[a],
                    sjf[a],
                    1.0 + sjf.iter().map(|x| x.abs()).sum::<f64>()
                ));
                for b in 0..6 {
                    assert!((hs[(a, b)] - h[(a, b)]).abs() <= 1e-8 * hmax, "H[{a}][{b}]");
                }
            }
            assert!(close(sub.norm_f, sf2.sqrt(), sf2.sqrt()));
        }
    }
}
