//! Inverse-compositional Gauss–Newton (IC-GN) sub-pixel refinement with an affine or a
//! quadratic subset shape function (Baker & Matthews 2004; Pan, Li & Tong 2013; Gao et al.
//! 2015 for the second order).
//!
//! A reference subset: pixels `X = c + ξ` (`ξ` integer offsets from the centre `c`). The affine
//! warp with `p = (u, u_x, u_y, v, v_x, v_y)` is
//!
//! ```text
//! W(ξ; p) = [1+u_x  u_y  u; v_x  1+v_y  v] · (ξ, η, 1)ᵀ,   current position x = c + W(ξ; p)
//! ```
//!
//! and the quadratic one adds `(½ u_xx ξ² + u_xy ξη + ½ u_yy η², …)` (12 parameters, see
//! [`crate::dic::shape_function`], whose parameter order every `[f64; 12]` here follows; an
//! affine subset keeps the last six at zero). Below, J has 6 or 12 entries accordingly.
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
//! (for the quadratic warp the composition of [`ShapeFunction::compose_inverse`]).
//!
//! `f`, `∇f` come from the reference B-spline at the (integer) pixels; `g` from the current
//! image's B-spline at the warped positions. Converged when
//! `√(Δu² + Δv² + h²(Δu_x² + Δu_y² + Δv_x² + Δv_y²)) < tol` (h the half subset size): every
//! term is a displacement change at the subset's edge. The quadratic shape's second
//! derivatives are not in the norm: at that point their last update moves the edge pixels by
//! far less than their own noise does (measured on the star: the same displacements, 8 % fewer
//! iterations than with `(h²/2)² Σ Δ(second derivatives)²` in the norm).
//! Reported correlation: ZNCC = 1 − C/2.
//!
//! H is assembled from the moments `Σ P ξ^i η^j` (P ∈ {f_x², f_x f_y, f_y²}, i + j ≤ 2 affine,
//! ≤ 4 quadratic). The once-per-subset sums (H, Σ J, Σ J (f − f̄)) are taken in `subset_sums`; each iteration
//! is one pass over the warped subset (Σ g, Σ g², Σ (f − f̄) g, Σ J g) in `warped_sums`, on
//! x86-64 with AVX2 + FMA with the four-point B-spline evaluation of `bspline_avx2`.

use std::cell::RefCell;
use std::sync::Arc;

use nalgebra::{Matrix6, SMatrix, SVector};

use crate::dic::bspline::{BSpline, NodeGradients};
use crate::dic::shape_function::{warp_offset, Params, ShapeFunction};
use crate::dic::subset_sums::{quadratic_sums, subset_sums, Pixels};
use crate::dic::warped_sums::{warped_sums, warped_sums_quadratic};

type Matrix12 = SMatrix<f64, 12, 12>;
type Vector12 = SVector<f64, 12>;

/// A subset's pixel geometry: its integer offsets and what the loops over a subset need of
/// them, shared by all subsets of that geometry.
#[derive(Debug)]
struct Geometry {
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

impl Geometry {
    /// `None` with fewer than 12 pixels (a quadratic warp has 12 parameters).
    fn new(offsets: Arc<[[f64; 2]]>) -> Option<Self> {
        if offsets.len() < 12 {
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
        Some(Geometry {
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
    /// The shape function fitted.
    pub shape_function: ShapeFunction,
    geometry: Arc<Geometry>,
    /// ∂f/∂x and ∂f/∂y at each pixel; J (module docs) is formed from them where needed.
    gx: Vec<f64>,
    gy: Vec<f64>,
    /// Σ J and Σ J (f − f̄) (zero beyond the shape's parameters): with them one pass over the
    /// warped subset gives the update.
    sum_j: Params,
    sum_jf: Params,
    /// Σ (f − f̄) (zero up to rounding).
    sum_f: f64,
    /// H⁻¹ in the leading n × n block (n the shape's parameter count), zero elsewhere.
    hinv: Option<Matrix12>,
}

/// The outcome of one refinement.
#[derive(Clone, Copy, Debug)]
pub struct IcgnResult {
    pub p: Params,
    pub zncc: f64,
    pub iterations: usize,
    pub converged: bool,
    /// False if the warped subset left the current image.
    pub inside: bool,
}

/// Parameter index → (gradient component 0 = f_x / 1 = f_y, monomial exponents (i, j) of
/// ξ^i η^j, coefficient) of J in the order of [`Params`].
const J_TERMS: [(usize, usize, usize, f64); 12] = [
    (0, 0, 0, 1.0),
    (0, 1, 0, 1.0),
    (0, 0, 1, 1.0),
    (1, 0, 0, 1.0),
    (1, 1, 0, 1.0),
    (1, 0, 1, 1.0),
    (0, 2, 0, 0.5),
    (0, 1, 1, 1.0),
    (0, 0, 2, 0.5),
    (1, 2, 0, 0.5),
    (1, 1, 1, 1.0),
    (1, 0, 2, 0.5),
];

impl RefSubset {
    /// The subset at pixel `centre` with the given integer offsets; `None` if a pixel lies
    /// outside the reference image.
    pub fn new(
        f: &BSpline,
        centre: [usize; 2],
        offsets: impl Into<Arc<[[f64; 2]]>>,
        shape_function: ShapeFunction,
    ) -> Option<Self> {
        let geometry = Arc::new(Geometry::new(offsets.into())?);
        let c = [centre[0] as f64, centre[1] as f64];
        if !geometry.fits(c, f.width, f.height) {
            return None;
        }
        let n = geometry.len();
        let (mut v, mut gx, mut gy) = (
            Vec::with_capacity(n),
            Vec::with_capacity(n),
            Vec::with_capacity(n),
        );
        for o in geometry.offsets.iter() {
            let (fv, g) = f.value_gradient(c[0] + o[0], c[1] + o[1]);
            v.push(fv);
            gx.push(g[0]);
            gy.push(g[1]);
        }
        Some(Self::finish(c, geometry, shape_function, v, gx, gy))
    }

    /// As [`RefSubset::new`], from precomputed pixel values and gradients.
    pub fn from_nodes(
        g: &NodeGradients,
        centre: [usize; 2],
        offsets: impl Into<Arc<[[f64; 2]]>>,
        shape_function: ShapeFunction,
    ) -> Option<Self> {
        Self::from_geometry(
            g,
            centre,
            Arc::new(Geometry::new(offsets.into())?),
            shape_function,
        )
    }

    /// [`RefSubset::from_nodes`] of a prepared geometry: the node data is copied run by run.
    fn from_geometry(
        g: &NodeGradients,
        centre: [usize; 2],
        geometry: Arc<Geometry>,
        shape_function: ShapeFunction,
    ) -> Option<Self> {
        let c = [centre[0] as f64, centre[1] as f64];
        if !geometry.fits(c, g.width, g.height) {
            return None;
        }
        let n = geometry.len();
        let (mut v, mut gx, mut gy) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        for &(k, i, j, len) in &geometry.runs {
            let start = (centre[1] as i64 + j) as usize * g.width + (centre[0] as i64 + i) as usize;
            v[k..k + len].copy_from_slice(&g.value[start..start + len]);
            gx[k..k + len].copy_from_slice(&g.gx[start..start + len]);
            gy[k..k + len].copy_from_slice(&g.gy[start..start + len]);
        }
        Some(Self::finish(c, geometry, shape_function, v, gx, gy))
    }

    /// The subset from the pixel values `f` and gradients `(gx, gy)` (in the order of the
    /// geometry's offsets).
    fn finish(
        c: [f64; 2],
        geometry: Arc<Geometry>,
        shape_function: ShapeFunction,
        mut f: Vec<f64>,
        gx: Vec<f64>,
        gy: Vec<f64>,
    ) -> Self {
        let n = geometry.len();
        let mean = f.iter().sum::<f64>() / n as f64;
        let px = Pixels {
            xi: &geometry.xi,
            eta: &geometry.eta,
            gx: &gx,
            gy: &gy,
        };
        let s = subset_sums(&px, &mut f, mean);
        let mom = s.moments;
        let norm_f = s.sum_f2.sqrt();
        let rms_gradient = ((mom[0][0] + mom[2][0]) / n as f64).sqrt();
        let mut sum_j = [0.0; 12];
        let mut sum_jf = [0.0; 12];
        sum_j[..6].copy_from_slice(&s.sum_j);
        sum_jf[..6].copy_from_slice(&s.sum_jf);
        let hinv = match shape_function {
            ShapeFunction::Affine => {
                // J index a → (gradient component, monomial of {1, ξ, η}); H[a][b] = M[P][μ]
                // with P = f_(a) f_(b) and μ the product of the two monomials.
                const GA: [usize; 6] = [0, 0, 0, 1, 1, 1];
                const MA: [usize; 6] = [0, 1, 2, 0, 1, 2];
                const MONO: [[usize; 3]; 3] = [[0, 1, 2], [1, 3, 4], [2, 4, 5]];
                let h = Matrix6::<f64>::from_fn(|a, b| mom[GA[a] + GA[b]][MONO[MA[a]][MA[b]]]);
                h.try_inverse().map(|hi| {
                    let mut m = Matrix12::zeros();
                    m.fixed_view_mut::<6, 6>(0, 0).copy_from(&hi);
                    m
                })
            }
            ShapeFunction::Quadratic => {
                let q = quadratic_sums(&px, &f);
                sum_j[6..].copy_from_slice(&q.sum_j);
                sum_jf[6..].copy_from_slice(&q.sum_jf);
                // All moments M[P][i][j] = Σ P ξ^i η^j, i + j ≤ 4.
                let mut m = [[[0.0; 5]; 5]; 3];
                const LOW: [(usize, usize); 6] = [(0, 0), (1, 0), (0, 1), (2, 0), (1, 1), (0, 2)];
                const HIGH: [(usize, usize); 9] = [
                    (3, 0),
                    (2, 1),
                    (1, 2),
                    (0, 3),
                    (4, 0),
                    (3, 1),
                    (2, 2),
                    (1, 3),
                    (0, 4),
                ];
                for p in 0..3 {
                    for (k, &(i, j)) in LOW.iter().enumerate() {
                        m[p][i][j] = mom[p][k];
                    }
                    for (k, &(i, j)) in HIGH.iter().enumerate() {
                        m[p][i][j] = q.moments[p][k];
                    }
                }
                let h = Matrix12::from_fn(|a, b| {
                    let (ga, ia, ja, ca) = J_TERMS[a];
                    let (gb, ib, jb, cb) = J_TERMS[b];
                    ca * cb * m[ga + gb][ia + ib][ja + jb]
                });
                // Jacobi scaling D H D (D = diag(H)^−½) before inverting: the monomials span
                // four orders of magnitude over a subset.
                let d = Vector12::from_fn(|a, _| 1.0 / h[(a, a)].sqrt());
                if d.iter().all(|v| v.is_finite()) {
                    let scaled = Matrix12::from_fn(|a, b| d[a] * h[(a, b)] * d[b]);
                    scaled
                        .try_inverse()
                        .map(|si| Matrix12::from_fn(|a, b| d[a] * si[(a, b)] * d[b]))
                } else {
                    None
                }
            }
        };
        let [lo, hi] = geometry.bounds;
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
            shape_function,
            geometry,
            gx,
            gy,
            sum_j,
            sum_jf,
            sum_f: s.sum_f,
            hinv,
        }
    }

    /// Integer offsets ξ of the subset's pixels (shared between subsets of one geometry).
    pub fn offsets(&self) -> &[[f64; 2]] {
        &self.geometry.offsets
    }

    /// Runs of pixels in consecutive columns of one row, `(first index, ξ, η, length)`, in
    /// the order of `offsets`: pixels `k..k + length` are at `ξ..ξ + length` in row `η`.
    pub fn runs(&self) -> &[(usize, i64, i64, usize)] {
        &self.geometry.runs
    }

    /// Bounding box of the offsets `[min, max]`.
    pub fn bounds(&self) -> [[f64; 2]; 2] {
        self.geometry.bounds
    }

    /// `eᵀ H⁻¹ e`: with independent noise of std σ in both images, the variance of the linear
    /// combination `e · p` of the refined parameters is `2 σ² eᵀ H⁻¹ e` (Gauss–Newton error
    /// propagation, the factor 2 for the noise of both images). Entries of `e` beyond the
    /// shape's parameters are ignored. NaN if H is singular.
    pub fn variance_factor(&self, e: &Params) -> f64 {
        match &self.hinv {
            Some(h) => {
                let v = Vector12::from_column_slice(e);
                (v.transpose() * h * v)[(0, 0)]
            }
            None => f64::NAN,
        }
    }

    /// The Gauss–Newton projection of a small displacement field onto the subset's warp: the
    /// parameters `H⁻¹ Σ J (∇f · u(c + ξ))` that IC-GN converges to, to first order in `u`, for
    /// a current image `g(x) = f(X)`, `x = X + u(X)`, without noise or interpolation error.
    /// `None` if H is singular.
    pub fn project(&self, u: impl Fn([f64; 2]) -> [f64; 2]) -> Option<Params> {
        let hinv = self.hinv?;
        let mut b = Vector12::zeros();
        for (k, o) in self.offsets().iter().enumerate() {
            let d = u([self.centre[0] + o[0], self.centre[1] + o[1]]);
            let j = self.jacobian(k);
            let s = j[0] * d[0] + j[3] * d[1];
            for a in 0..12 {
                b[a] += j[a] * s;
            }
        }
        let p = hinv * b;
        Some(std::array::from_fn(|a| p[a]))
    }

    /// The sensitivity of `e · p` to the grey level of each subset pixel,
    /// `eᵀ H⁻¹ J_k` (in the order of `offsets`): with independent noise, the covariance of two
    /// such combinations is `2σ²` times the sum of their sensitivities' products over shared
    /// pixels. `None` if H is singular.
    pub fn sensitivities(&self, e: &Params) -> Option<Vec<f64>> {
        let hinv = self.hinv?;
        let w = hinv * Vector12::from_column_slice(e);
        Some(
            (0..self.geometry.len())
                .map(|k| {
                    let j = self.jacobian(k);
                    (0..12).map(|a| w[a] * j[a]).sum()
                })
                .collect(),
        )
    }

    /// J of pixel `k` in the order of [`Params`] (zero beyond the shape's parameters).
    fn jacobian(&self, k: usize) -> Params {
        let (xi, eta) = (self.geometry.xi[k], self.geometry.eta[k]);
        let g = [self.gx[k], self.gy[k]];
        let n = self.shape_function.len();
        std::array::from_fn(|a| {
            let (c, i, j, coef) = J_TERMS[a];
            if a < n {
                coef * g[c] * xi.powi(i as i32) * eta.powi(j as i32)
            } else {
                0.0
            }
        })
    }

    /// Offsets and gradients of the subset's pixels (in the order of `offsets`).
    pub(crate) fn pixels(&self) -> Pixels<'_> {
        Pixels {
            xi: &self.geometry.xi,
            eta: &self.geometry.eta,
            gx: &self.gx,
            gy: &self.gy,
        }
    }

    /// The predicted std (px) of the centre displacement (the larger of u and v) for image
    /// noise of std `sigma` grey levels: `σ √(2 max([H⁻¹]_uu, [H⁻¹]_vv))`; infinite if H is
    /// singular.
    pub fn noise_std(&self, sigma: f64) -> f64 {
        let a = self.variance_factor(&ShapeFunction::translation(1.0, 0.0));
        let b = self.variance_factor(&ShapeFunction::translation(0.0, 1.0));
        let v = a.max(b);
        if v.is_finite() {
            sigma * (2.0 * v).sqrt()
        } else {
            f64::INFINITY
        }
    }

    /// The predicted std (px) of the centre displacement of a match with zero-normalized
    /// correlation C, the image noise estimated from the match itself: with g = f + e (e the
    /// difference of the two images' noises, variance 2σ² per pixel), the zero-normalized sum
    /// of squared differences is 2(1 − C) ≈ Σe²/Σ(f − f̄)² = 2σ² n/Δf², so
    /// σ² ≈ (1 − C) Δf²/n (n pixels). Whatever else lowers C (interpolation, a field the shape
    /// function cannot follow) counts as noise too, so the estimate errs on the safe side.
    pub fn noise_std_of_match(&self, zncc: f64) -> f64 {
        let n = self.f.len() as f64;
        let sigma = (1.0 - zncc).max(0.0).sqrt() * self.norm_f / n.sqrt();
        self.noise_std(sigma)
    }

    /// The square subset of side `2 half + 1`, from precomputed pixel gradients.
    pub fn square_nodes(
        g: &NodeGradients,
        centre: [usize; 2],
        half: usize,
        shape_function: ShapeFunction,
    ) -> Option<Self> {
        thread_local! {
            static SQUARE: RefCell<Option<(usize, Arc<Geometry>)>> = const { RefCell::new(None) };
        }
        let geometry = SQUARE.with(|c| {
            let mut c = c.borrow_mut();
            match &*c {
                Some((h, s)) if *h == half => Some(s.clone()),
                _ => {
                    let s = Arc::new(Geometry::new(square_offsets(half).into())?);
                    *c = Some((half, s.clone()));
                    Some(s)
                }
            }
        })?;
        Self::from_geometry(g, centre, geometry, shape_function)
    }

    /// The square subset of side `2 half + 1`.
    pub fn square(
        f: &BSpline,
        centre: [usize; 2],
        half: usize,
        shape_function: ShapeFunction,
    ) -> Option<Self> {
        Self::new(f, centre, square_offsets(half), shape_function)
    }

    /// True if the subset warped by `p` lies on the current image `g`. Affine: the corners of
    /// the bounding box decide. Quadratic: first the corners of the affine part, each moved by at
    /// most the bound `½|u_xx| ξ_m² + |u_xy| ξ_m η_m + ½|u_yy| η_m²` of the second-order part
    /// (ξ_m, η_m the largest offsets); if that fails (near the image edge), every integer offset
    /// on the bounding box's perimeter, warped exactly (for a warp that does not fold, the
    /// perimeter holds the extreme positions).
    fn warped_inside(&self, g: &BSpline, p: &Params) -> bool {
        let [lo, hi] = self.geometry.bounds;
        let (mx, my) = (lo[0].abs().max(hi[0].abs()), lo[1].abs().max(hi[1].abs()));
        let bound = |s: usize| {
            0.5 * p[s].abs() * mx * mx + p[s + 1].abs() * mx * my + 0.5 * p[s + 2].abs() * my * my
        };
        let (ex, ey) = match self.shape_function {
            ShapeFunction::Affine => (0.0, 0.0),
            ShapeFunction::Quadratic => (bound(6), bound(9)),
        };
        let (cx, cy) = (self.centre[0] + p[0], self.centre[1] + p[3]);
        let (a11, a12, a21, a22) = (1.0 + p[1], p[2], p[4], 1.0 + p[5]);
        let bounded = [
            [lo[0], lo[1]],
            [hi[0], lo[1]],
            [lo[0], hi[1]],
            [hi[0], hi[1]],
        ]
        .iter()
        .all(|o| {
            let (x, y) = (cx + a11 * o[0] + a12 * o[1], cy + a21 * o[0] + a22 * o[1]);
            if ex == 0.0 && ey == 0.0 {
                g.inside(x, y)
            } else {
                g.inside(x - ex, y - ey) && g.inside(x + ex, y + ey)
            }
        });
        if bounded || self.shape_function == ShapeFunction::Affine {
            return bounded;
        }
        let (i0, i1, j0, j1) = (lo[0] as i64, hi[0] as i64, lo[1] as i64, hi[1] as i64);
        let on_image = |i: i64, j: i64| {
            let w = warp_offset(p, [i as f64, j as f64]);
            g.inside(self.centre[0] + w[0], self.centre[1] + w[1])
        };
        (i0..=i1).all(|i| on_image(i, j0) && on_image(i, j1))
            && (j0..=j1).all(|j| on_image(i0, j) && on_image(i1, j))
    }

    /// IC-GN from the initial guess `p0` (entries beyond the shape's parameters are ignored).
    pub fn refine(&self, g: &BSpline, p0: Params, max_iter: usize, tol: f64) -> IcgnResult {
        let sf = self.shape_function;
        let np = sf.len();
        let mut p = p0;
        p[np..].fill(0.0);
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
        let n = self.geometry.len() as f64;
        let nf2 = self.norm_f * self.norm_f;
        let px = self.pixels();
        for it in 1..=max_iter {
            if !self.warped_inside(g, &p) {
                out.inside = false;
                out.p = p;
                out.iterations = it;
                return out;
            }
            // One pass: Σg, Σg², Σ f g and Σ J g.
            let (cx, cy) = (self.centre[0] + p[0], self.centre[1] + p[3]);
            let (a11, a12, a21, a22) = (1.0 + p[1], p[2], p[4], 1.0 + p[5]);
            let s = match sf {
                ShapeFunction::Affine => warped_sums(&px, &self.f, g, [cx, cy, a11, a12, a21, a22]),
                ShapeFunction::Quadratic => warped_sums_quadratic(
                    &px,
                    &self.f,
                    g,
                    [
                        cx, cy, a11, a12, a21, a22, p[6], p[7], p[8], p[9], p[10], p[11],
                    ],
                ),
            };
            let gm = s.sum_g / n;
            let ng2 = s.sum_g2 - s.sum_g * gm;
            if ng2 <= 0.0 || !ng2.is_finite() {
                out.p = p;
                out.iterations = it;
                return out;
            }
            let ratio = self.norm_f / ng2.sqrt();
            // Σ J [(f − f̄) − ratio (g − ḡ)] and the criterion Σ [(f − f̄) − ratio (g − ḡ)]².
            let mut b = Vector12::zeros();
            for a in 0..np {
                b[a] = self.sum_jf[a] - ratio * (s.sum_jg[a] - gm * self.sum_j[a]);
            }
            let sfg_c = s.sum_fg - gm * self.sum_f;
            let c = nf2 - 2.0 * ratio * sfg_c + ratio * ratio * ng2;
            let dpv = -(hinv * b);
            let dp: Params = std::array::from_fn(|a| dpv[a]);
            p = sf.compose_inverse(&p, &dp);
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

pub use crate::dic::shape_function::recentre;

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
        for (shape, np) in [(ShapeFunction::Affine, 6), (ShapeFunction::Quadratic, 12)] {
            for sub in [
                RefSubset::from_nodes(&nodes, c, offsets.clone(), shape).expect("nodes"),
                RefSubset::new(&fs, c, offsets.clone(), shape).expect("spline"),
            ] {
                let n = offsets.len() as f64;
                let vals: Vec<(f64, [f64; 2])> = offsets
                    .iter()
                    .map(|o| fs.value_gradient(c[0] as f64 + o[0], c[1] as f64 + o[1]))
                    .collect();
                let mean = vals.iter().map(|v| v.0).sum::<f64>() / n;
                let mut h = Matrix12::zeros();
                let (mut sj, mut sjf, mut sf2) = ([0.0; 12], [0.0; 12], 0.0);
                for (k, (o, (v, g))) in offsets.iter().zip(&vals).enumerate() {
                    let (x, y) = (o[0], o[1]);
                    let m = [1.0, x, y, 0.5 * x * x, x * y, 0.5 * y * y];
                    let j: [f64; 12] = [
                        g[0] * m[0],
                        g[0] * m[1],
                        g[0] * m[2],
                        g[1] * m[0],
                        g[1] * m[1],
                        g[1] * m[2],
                        g[0] * m[3],
                        g[0] * m[4],
                        g[0] * m[5],
                        g[1] * m[3],
                        g[1] * m[4],
                        g[1] * m[5],
                    ];
                    assert!((sub.f[k] - (v - mean)).abs() < 1e-9);
                    for a in 0..np {
                        sj[a] += j[a];
                        sjf[a] += j[a] * (v - mean);
                        for b in 0..np {
                            h[(a, b)] += j[a] * j[b];
                        }
                    }
                    sf2 += (v - mean) * (v - mean);
                }
                let close = |a: f64, b: f64, scale: f64| (a - b).abs() <= 1e-10 * scale;
                let hmax = h.abs().max();
                let hs = sub
                    .hinv
                    .expect("H regular")
                    .view((0, 0), (np, np))
                    .clone_owned()
                    .try_inverse()
                    .expect("inverse");
                for a in 0..np {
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
                    for b in 0..np {
                        assert!(
                            (hs[(a, b)] - h[(a, b)]).abs() <= 1e-7 * hmax,
                            "{shape:?} H[{a}][{b}]"
                        );
                    }
                }
                assert!(close(sub.norm_f, sf2.sqrt(), sf2.sqrt()));
            }
        }
    }
}
