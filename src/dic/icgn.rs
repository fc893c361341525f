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

use std::cell::RefCell;
use std::sync::Arc;

use nalgebra::{Matrix6, Vector6};

use crate::dic::bspline::{BSpline, NodeGradients};

/// A prepared reference subset.
#[derive(Clone, Debug)]
pub struct RefSubset {
    /// Centre `c` (a pixel centre).
    pub centre: [f64; 2],
    /// Integer offsets ξ of the subset's pixels (shared between subsets of one shape).
    pub offsets: Arc<[[f64; 2]]>,
    /// f − f̄ at each pixel.
    pub f: Vec<f64>,
    /// Δf = √Σ(f − f̄)².
    pub norm_f: f64,
    /// RMS gradient √(Σ|∇f|²/n), grey levels per px.
    pub rms_gradient: f64,
    /// Largest |ξ| component (for the convergence norm).
    pub half: f64,
    /// Bounding box of the offsets `[min, max]`.
    bounds: [[f64; 2]; 2],
    /// J per pixel, component-major: component `a` of pixel `k` at `jac[a n + k]` (the
    /// lane-wise pass reads four pixels of one component at once).
    jac: Vec<f64>,
    /// ξ and η of the offsets as separate arrays (for lane-wise loads).
    xi: Vec<f64>,
    eta: Vec<f64>,
    /// Σ J and Σ J (f − f̄): with them one pass over the warped subset gives the update.
    sum_j: [f64; 6],
    sum_jf: [f64; 6],
    /// Σ (f − f̄) (zero up to rounding).
    sum_f: f64,
    hinv: Option<Matrix6<f64>>,
}

/// Shared subset offsets.
type Offsets = Arc<[[f64; 2]]>;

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
        Self::build(centre, offsets.into(), |x, y| {
            let (x, y) = (x as f64, y as f64);
            (x <= (f.width - 1) as f64 && y <= (f.height - 1) as f64)
                .then(|| f.value_gradient(x, y))
        })
    }

    /// As [`RefSubset::new`], from precomputed pixel values and gradients.
    pub fn from_nodes(
        g: &NodeGradients,
        centre: [usize; 2],
        offsets: impl Into<Arc<[[f64; 2]]>>,
    ) -> Option<Self> {
        Self::build(centre, offsets.into(), |x, y| {
            (x < g.width && y < g.height).then(|| g.data[y * g.width + x])
        })
    }

    /// The subset from `sample(i, j)` = (f, ∇f) at pixel (i, j), `None` outside the image.
    fn build(
        centre: [usize; 2],
        offsets: Arc<[[f64; 2]]>,
        sample: impl Fn(usize, usize) -> Option<(f64, [f64; 2])>,
    ) -> Option<Self> {
        let c = [centre[0] as f64, centre[1] as f64];
        let n = offsets.len();
        if n < 6 {
            return None;
        }
        // One pass: the values, J (component-major, written directly: the gradients are not
        // kept), the bounding box and the moment sums. H = Σ J Jᵀ has 18 distinct sums:
        // P ∈ {f_x², f_x f_y, f_y²} times the monomials {1, ξ, η, ξ², ξη, η²}. Summed per run
        // of equal η (a row of a square subset) over {1, ξ, ξ²} and then scaled by η, η².
        // Σ J f is summed with the raw values and centred at the end (Σ J (f − f̄) =
        // Σ J f − f̄ Σ J).
        let mut vals = Vec::with_capacity(n);
        let mut jac = vec![0.0; 6 * n];
        let mut mom = [[0.0f64; 6]; 3];
        let mut sum_j = [0.0; 6];
        let mut sum_jf = [0.0; 6];
        let mut run = [[0.0f64; 3]; 3];
        let mut rj = [0.0f64; 4];
        let mut rjf = [0.0f64; 4];
        let mut eta = offsets[0][1];
        let mut sum_v = 0.0;
        let mut sum_g2 = 0.0;
        let mut bounds = [[f64::INFINITY; 2], [f64::NEG_INFINITY; 2]];
        let flush = |eta: f64,
                     run: &mut [[f64; 3]; 3],
                     rj: &mut [f64; 4],
                     rjf: &mut [f64; 4],
                     mom: &mut [[f64; 6]; 3],
                     sum_j: &mut [f64; 6],
                     sum_jf: &mut [f64; 6]| {
            for (m, r) in mom.iter_mut().zip(run.iter()) {
                m[0] += r[0];
                m[1] += r[1];
                m[2] += eta * r[0];
                m[3] += r[2];
                m[4] += eta * r[1];
                m[5] += eta * eta * r[0];
            }
            for (s, r) in [(sum_j, &*rj), (sum_jf, &*rjf)] {
                s[0] += r[0];
                s[1] += r[1];
                s[2] += eta * r[0];
                s[3] += r[2];
                s[4] += r[3];
                s[5] += eta * r[2];
            }
            *run = [[0.0; 3]; 3];
            *rj = [0.0; 4];
            *rjf = [0.0; 4];
        };
        {
            let (j0, rest) = jac.split_at_mut(n);
            let (j1, rest) = rest.split_at_mut(n);
            let (j2, rest) = rest.split_at_mut(n);
            let (j3, rest) = rest.split_at_mut(n);
            let (j4, j5) = rest.split_at_mut(n);
            for (k, o) in offsets.iter().enumerate() {
                let (x, y) = (c[0] + o[0], c[1] + o[1]);
                if x < 0.0 || y < 0.0 {
                    return None;
                }
                let (fv, g) = sample(x as usize, y as usize)?;
                vals.push(fv);
                sum_v += fv;
                if o[1] != eta {
                    flush(
                        eta,
                        &mut run,
                        &mut rj,
                        &mut rjf,
                        &mut mom,
                        &mut sum_j,
                        &mut sum_jf,
                    );
                    eta = o[1];
                }
                for a in 0..2 {
                    bounds[0][a] = bounds[0][a].min(o[a]);
                    bounds[1][a] = bounds[1][a].max(o[a]);
                }
                let (xi, et) = (o[0], o[1]);
                let pr = [g[0] * g[0], g[0] * g[1], g[1] * g[1]];
                sum_g2 += pr[0] + pr[2];
                for (r, p) in run.iter_mut().zip(pr) {
                    r[0] += p;
                    r[1] += p * xi;
                    r[2] += p * xi * xi;
                }
                let q = [g[0], g[0] * xi, g[1], g[1] * xi];
                for m in 0..4 {
                    rj[m] += q[m];
                    rjf[m] += q[m] * fv;
                }
                j0[k] = g[0];
                j1[k] = q[1];
                j2[k] = g[0] * et;
                j3[k] = g[1];
                j4[k] = q[3];
                j5[k] = g[1] * et;
            }
        }
        flush(
            eta,
            &mut run,
            &mut rj,
            &mut rjf,
            &mut mom,
            &mut sum_j,
            &mut sum_jf,
        );
        let mean = sum_v / n as f64;
        for (s, j) in sum_jf.iter_mut().zip(&sum_j) {
            *s -= mean * j;
        }
        let (mut sum_f, mut sum_f2) = (0.0, 0.0);
        for v in &mut vals {
            *v -= mean;
            sum_f += *v;
            sum_f2 += *v * *v;
        }
        let norm_f = sum_f2.sqrt();
        let rms_gradient = (sum_g2 / n as f64).sqrt();
        // J index a → (gradient component, monomial of {1, ξ, η}).
        const GA: [usize; 6] = [0, 0, 0, 1, 1, 1];
        const MA: [usize; 6] = [0, 1, 2, 0, 1, 2];
        const MONO: [[usize; 3]; 3] = [[0, 1, 2], [1, 3, 4], [2, 4, 5]];
        let h = Matrix6::<f64>::from_fn(|a, b| mom[GA[a] + GA[b]][MONO[MA[a]][MA[b]]]);
        let half = bounds[0]
            .iter()
            .chain(&bounds[1])
            .map(|v| v.abs())
            .fold(0.0, f64::max)
            .max(1.0);
        let xi = offsets.iter().map(|o| o[0]).collect();
        let eta = offsets.iter().map(|o| o[1]).collect();
        Some(RefSubset {
            xi,
            eta,
            bounds,
            centre: c,
            offsets,
            f: vals,
            norm_f,
            rms_gradient,
            half,
            jac,
            sum_j,
            sum_jf,
            sum_f,
            hinv: h.try_inverse(),
        })
    }

    /// Bounding box of the offsets `[min, max]`.
    pub fn bounds(&self) -> [[f64; 2]; 2] {
        self.bounds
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
        for (k, o) in self.offsets.iter().enumerate() {
            let d = u([self.centre[0] + o[0], self.centre[1] + o[1]]);
            let s = self.jac[k] * d[0] + self.jac[3 * self.offsets.len() + k] * d[1];
            for a in 0..6 {
                b[a] += self.jac[a * self.offsets.len() + k] * s;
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
            (0..self.offsets.len())
                .map(|k| {
                    (0..6)
                        .map(|a| w[a] * self.jac[a * self.offsets.len() + k])
                        .sum()
                })
                .collect(),
        )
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
            static SQUARE: RefCell<Option<(usize, Offsets)>> = const { RefCell::new(None) };
        }
        let offsets = SQUARE.with(|c| {
            let mut c = c.borrow_mut();
            match &*c {
                Some((h, o)) if *h == half => o.clone(),
                _ => {
                    let o: Arc<[[f64; 2]]> = square_offsets(half).into();
                    *c = Some((half, o.clone()));
                    o
                }
            }
        });
        Self::from_nodes(g, centre, offsets)
    }

    /// The square subset of side `2 half + 1`.
    pub fn square(f: &BSpline, centre: [usize; 2], half: usize) -> Option<Self> {
        let h = half as i64;
        let mut offsets = Vec::with_capacity((2 * half + 1).pow(2));
        for j in -h..=h {
            for i in -h..=h {
                offsets.push([i as f64, j as f64]);
            }
        }
        Self::new(f, centre, offsets)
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
        let n = self.offsets.len() as f64;
        let nf2 = self.norm_f * self.norm_f;
        for it in 1..=max_iter {
            let [u, ux, uy, v, vx, vy] = p;
            // The warp is affine: the subset stays inside if its bounding box's corners do.
            let (cx, cy) = (self.centre[0] + u, self.centre[1] + v);
            let (a11, a12, a21, a22) = (1.0 + ux, uy, vx, 1.0 + vy);
            let warp = |o: &[f64; 2]| (cx + a11 * o[0] + a12 * o[1], cy + a21 * o[0] + a22 * o[1]);
            let [lo, hi] = self.bounds;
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
            let (s1, s2, sfg, sjg) = self.pass(g, [cx, cy, a11, a12, a21, a22]);
            let gm = s1 / n;
            let ng2 = s2 - s1 * gm;
            if ng2 <= 0.0 || !ng2.is_finite() {
                out.p = p;
                out.iterations = it;
                return out;
            }
            let ratio = self.norm_f / ng2.sqrt();
            // Σ J [(f − f̄) − ratio (g − ḡ)] and the criterion Σ [(f − f̄) − ratio (g − ḡ)]².
            let mut b = Vector6::<f64>::zeros();
            for a in 0..6 {
                b[a] = self.sum_jf[a] - ratio * (sjg[a] - gm * self.sum_j[a]);
            }
            let sfg_c = sfg - gm * self.sum_f;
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

impl RefSubset {
    /// Σg, Σg², Σ f g and Σ J g over the subset warped by `w = [cx, cy, a11, a12, a21, a22]`
    /// (`x = cx + a11 ξ + a12 η`, `y = cy + a21 ξ + a22 η`).
    #[inline(always)]
    fn pass(&self, g: &BSpline, w: [f64; 6]) -> (f64, f64, f64, [f64; 6]) {
        #[cfg(target_arch = "x86_64")]
        {
            if avx2() {
                // SAFETY: the CPU supports AVX2 and FMA (checked at run time).
                return unsafe { self.pass_avx2(g, w) };
            }
        }
        self.pass_generic(g, w)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    unsafe fn pass_avx2(&self, g: &BSpline, w: [f64; 6]) -> (f64, f64, f64, [f64; 6]) {
        use std::arch::x86_64::*;
        let [cx, cy, a11, a12, a21, a22] = w;
        let n = self.offsets.len();
        let n4 = n - n % 4;
        let (xi, eta) = (self.xi.as_ptr(), self.eta.as_ptr());
        let (f, jac) = (self.f.as_ptr(), self.jac.as_ptr());
        let (vcx, vcy) = (_mm256_set1_pd(cx), _mm256_set1_pd(cy));
        let (v11, v12, v21, v22) = (
            _mm256_set1_pd(a11),
            _mm256_set1_pd(a12),
            _mm256_set1_pd(a21),
            _mm256_set1_pd(a22),
        );
        // Lane-wise sums: Σg, Σg², Σ f g, Σ J_a g.
        let mut acc = [_mm256_setzero_pd(); 9];
        for k in (0..n4).step_by(4) {
            let (e, h) = (_mm256_loadu_pd(xi.add(k)), _mm256_loadu_pd(eta.add(k)));
            let x = _mm256_fmadd_pd(v11, e, _mm256_fmadd_pd(v12, h, vcx));
            let y = _mm256_fmadd_pd(v21, e, _mm256_fmadd_pd(v22, h, vcy));
            let val = g.value4_avx2(x, y);
            acc[0] = _mm256_add_pd(acc[0], val);
            acc[1] = _mm256_fmadd_pd(val, val, acc[1]);
            acc[2] = _mm256_fmadd_pd(_mm256_loadu_pd(f.add(k)), val, acc[2]);
            for a in 0..6 {
                let j = _mm256_loadu_pd(jac.add(a * n + k));
                acc[3 + a] = _mm256_fmadd_pd(j, val, acc[3 + a]);
            }
        }
        let mut r = [0.0f64; 9];
        for (ri, a) in r.iter_mut().zip(&acc) {
            let mut l = [0.0f64; 4];
            _mm256_storeu_pd(l.as_mut_ptr(), *a);
            *ri = (l[0] + l[1]) + (l[2] + l[3]);
        }
        self.pass_tail(g, w, n4, r)
    }

    #[inline(always)]
    fn pass_generic(&self, g: &BSpline, w: [f64; 6]) -> (f64, f64, f64, [f64; 6]) {
        let [cx, cy, a11, a12, a21, a22] = w;
        // Four pixels per step, accumulated lane-wise; then the remainder one by one.
        let mut acc = [[0.0f64; 4]; 9];
        let n = self.offsets.len();
        let n4 = n - n % 4;
        for k in (0..n4).step_by(4) {
            let o = &self.offsets[k..k + 4];
            let x: [f64; 4] = std::array::from_fn(|l| cx + a11 * o[l][0] + a12 * o[l][1]);
            let y: [f64; 4] = std::array::from_fn(|l| cy + a21 * o[l][0] + a22 * o[l][1]);
            let val = g.value4(x, y);
            let f = &self.f[k..k + 4];
            for l in 0..4 {
                acc[0][l] += val[l];
                acc[1][l] += val[l] * val[l];
                acc[2][l] += f[l] * val[l];
            }
            for (a, row) in acc[3..].iter_mut().enumerate() {
                let j = &self.jac[a * n + k..a * n + k + 4];
                for l in 0..4 {
                    row[l] += j[l] * val[l];
                }
            }
        }
        let mut r = [0.0f64; 9];
        for (ri, a) in r.iter_mut().zip(&acc) {
            *ri = (a[0] + a[1]) + (a[2] + a[3]);
        }
        self.pass_tail(g, w, n4, r)
    }

    /// The pixels `k0..` of the pass one by one, added to the sums `r` (as in
    /// [`RefSubset::pass`]).
    #[inline(always)]
    fn pass_tail(
        &self,
        g: &BSpline,
        w: [f64; 6],
        k0: usize,
        mut r: [f64; 9],
    ) -> (f64, f64, f64, [f64; 6]) {
        let [cx, cy, a11, a12, a21, a22] = w;
        let n = self.offsets.len();
        for k in k0..n {
            let o = self.offsets[k];
            let val = g.value_fast(cx + a11 * o[0] + a12 * o[1], cy + a21 * o[0] + a22 * o[1]);
            r[0] += val;
            r[1] += val * val;
            r[2] += self.f[k] * val;
            for a in 0..6 {
                r[3 + a] += self.jac[a * n + k] * val;
            }
        }
        (r[0], r[1], r[2], [r[3], r[4], r[5], r[6], r[7], r[8]])
    }
}

/// True if the CPU has AVX2 and FMA (checked once).
#[cfg(target_arch = "x86_64")]
fn avx2() -> bool {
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
mod tests {
    use super::*;
    use crate::dic::image_io::GreyImage;

    /// A deterministic rough test image.
    fn image(w: usize, h: usize) -> GreyImage {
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
    fn lane_wise_pass_matches_the_scalar_pass() {
        let (f, g) = (image(60, 50), image(60, 50));
        let (fs, gs) = (BSpline::new(&f), BSpline::new(&g));
        let sub = RefSubset::square(&fs, [30, 25], 7).expect("subset");
        let w = [30.4, 24.7, 1.01, -0.02, 0.015, 0.99];
        let (s1, s2, sfg, sjg) = sub.pass(&gs, w);
        let (t1, t2, tfg, tjg) = sub.pass_generic(&gs, w);
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-10 * (1.0 + a.abs().max(b.abs()));
        assert!(
            close(s1, t1) && close(s2, t2) && close(sfg, tfg),
            "{s1} {t1} {s2} {t2}"
        );
        for (a, b) in sjg.iter().zip(&tjg) {
            assert!(close(*a, *b), "{a} vs {b}");
        }
    }
}
