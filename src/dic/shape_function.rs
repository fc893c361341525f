//! The subset shape function: how a reference subset may deform in the current image.
//!
//! The parameters of a point are the displacement, its gradient and (second order) its second
//! derivatives at the subset centre, always stored as 12 numbers
//!
//! ```text
//! p = (u, u_x, u_y, v, v_x, v_y, u_xx, u_xy, u_yy, v_xx, v_xy, v_yy)
//! ```
//!
//! and a pixel at offset `ξ = (ξ, η)` from the centre `c` maps to `c + ξ + (u(ξ), v(ξ))` with
//!
//! ```text
//! affine:     u(ξ) = u + u_x ξ + u_y η                                   (6 parameters)
//! quadratic:  u(ξ) = u + u_x ξ + u_y η + ½ u_xx ξ² + u_xy ξη + ½ u_yy η²  (12 parameters)
//! ```
//!
//! (likewise v). The affine shape keeps the last six parameters at zero. The steepest-descent
//! row of a pixel is `J_a = ∇f · ∂W/∂p_a`: `f_x m_a` for the u parameters and `f_y m_a` for the
//! v parameters, with the monomials `m = (1, ξ, η)` and `(½ ξ², ξη, ½ η²)` in the order of `p`.
//!
//! A second-order shape follows a displacement field that curves within a subset (short
//! wavelengths, a crack tip, bending) where the affine shape averages it: on a field
//! `u = ½ a ξ²` about the centre, the affine fit's centre value is biased by
//! `½ a ⟨ξ²⟩` (`⟨ξ²⟩ = h (h + 1) / 3` over a square subset of side `2h + 1` with uniform
//! texture), the quadratic one is not. The price is noise: for uniform texture the centre
//! variance of the quadratic least-squares fit over a square is 7/2 times the affine one
//! (Legendre basis {1, P₂(ξ), P₂(η)}: ¼ + 2 · ¼ · 5/4 against ¼), √3.5 ≈ 1.87 times the std.

use nalgebra::Matrix6;

use crate::error::{Error, Result};

/// The warp parameters of the module docs (affine: the last six are zero).
pub type Params = [f64; 12];

/// Which shape function IC-GN fits.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum ShapeFunction {
    /// First order: 6 parameters.
    #[default]
    Affine,
    /// Second order: 12 parameters.
    Quadratic,
}

impl ShapeFunction {
    /// The command-line name.
    pub fn name(self) -> &'static str {
        match self {
            ShapeFunction::Affine => "affine",
            ShapeFunction::Quadratic => "quadratic",
        }
    }

    /// Parses a command-line name (`affine` or `quadratic`).
    pub fn parse(s: &str) -> Result<Self> {
        match s.trim() {
            "affine" => Ok(ShapeFunction::Affine),
            "quadratic" => Ok(ShapeFunction::Quadratic),
            other => Err(Error::input(format!(
                "--shape: unknown shape function '{other}' (expected 'affine' or 'quadratic')"
            ))),
        }
    }

    /// The number of parameters (the leading entries of [`Params`]).
    pub fn len(self) -> usize {
        match self {
            ShapeFunction::Affine => 6,
            ShapeFunction::Quadratic => 12,
        }
    }

    /// Always false (a shape has parameters); for clippy's `len` convention.
    pub fn is_empty(self) -> bool {
        false
    }

    /// The parameters of a translation (u, v).
    pub fn translation(u: f64, v: f64) -> Params {
        let mut p = [0.0; 12];
        p[0] = u;
        p[3] = v;
        p
    }

    /// The sensitivity `e` of `dir · u(δ)` (the displacement at the offset `δ` from the centre,
    /// projected on `dir`) to the parameters: `e · p = dir · u(δ)`; zero beyond
    /// [`ShapeFunction::len`].
    pub fn point_sensitivity(self, dir: [f64; 2], d: [f64; 2]) -> Params {
        let [dx, dy] = d;
        let mut e = [0.0; 12];
        let m = [1.0, dx, dy];
        for k in 0..3 {
            e[k] = dir[0] * m[k];
            e[3 + k] = dir[1] * m[k];
        }
        if self == ShapeFunction::Quadratic {
            let q = [0.5 * dx * dx, dx * dy, 0.5 * dy * dy];
            for k in 0..3 {
                e[6 + k] = dir[0] * q[k];
                e[9 + k] = dir[1] * q[k];
            }
        }
        e
    }

    /// W(p) ∘ W(Δp)⁻¹ as parameters (the inverse-compositional update). Affine: exact.
    /// Quadratic: with the 6 × 6 matrix `M(p)` that maps the monomials
    /// `φ = (ξ², ξη, η², ξ, η, 1)` to those of the warped position truncated to second order,
    /// `φ(W(ξ)) ≈ M(p) φ(ξ)`, the update is `M(p) M(Δp)⁻¹` (Gao et al. 2015, Opt. Lasers Eng.
    /// 65, 73); it is exact to first order in Δp, so IC-GN converges to the same least-squares
    /// optimum.
    pub fn compose_inverse(self, p: &Params, dp: &Params) -> Params {
        match self {
            ShapeFunction::Affine => {
                let a = compose_inverse_affine(
                    [p[0], p[1], p[2], p[3], p[4], p[5]],
                    [dp[0], dp[1], dp[2], dp[3], dp[4], dp[5]],
                );
                let mut out = [0.0; 12];
                out[..6].copy_from_slice(&a);
                out
            }
            ShapeFunction::Quadratic => {
                let m = lifted(p);
                let Some(mi) = lifted(dp).try_inverse() else {
                    return [f64::NAN; 12];
                };
                let c = m * mi;
                // Rows 3 (x) and 4 (y) hold the warped offsets in the basis (ξ², ξη, η², ξ, η, 1).
                let row = |r: usize, one: usize| -> [f64; 6] {
                    let mut q = [c[(r, 5)], c[(r, 3)], c[(r, 4)], 0.0, 0.0, 0.0];
                    q[one] -= 1.0;
                    q[3] = 2.0 * c[(r, 0)];
                    q[4] = c[(r, 1)];
                    q[5] = 2.0 * c[(r, 2)];
                    q
                };
                let (x, y) = (row(3, 1), row(4, 2));
                [
                    x[0], x[1], x[2], y[0], y[1], y[2], x[3], x[4], x[5], y[3], y[4], y[5],
                ]
            }
        }
    }
}

/// The polynomial `c₀ + c₁ ξ + c₂ η + c₃ ξ² + c₄ ξη + c₅ η²` times another, truncated to
/// second order.
fn product(a: &[f64; 6], b: &[f64; 6]) -> [f64; 6] {
    [
        a[0] * b[0],
        a[0] * b[1] + a[1] * b[0],
        a[0] * b[2] + a[2] * b[0],
        a[0] * b[3] + a[3] * b[0] + a[1] * b[1],
        a[0] * b[4] + a[4] * b[0] + a[1] * b[2] + a[2] * b[1],
        a[0] * b[5] + a[5] * b[0] + a[2] * b[2],
    ]
}

/// `M(p)` of [`ShapeFunction::compose_inverse`]: row r holds the coefficients of the r-th
/// warped monomial of `φ = (ξ², ξη, η², ξ, η, 1)` in the same basis.
fn lifted(p: &Params) -> Matrix6<f64> {
    // Warped offsets as polynomials (1, ξ, η, ξ², ξη, η²).
    let x = [p[0], 1.0 + p[1], p[2], 0.5 * p[6], p[7], 0.5 * p[8]];
    let y = [p[3], p[4], 1.0 + p[5], 0.5 * p[9], p[10], 0.5 * p[11]];
    let one = [1.0, 0.0, 0.0, 0.0, 0.0, 0.0];
    let rows = [product(&x, &x), product(&x, &y), product(&y, &y), x, y, one];
    // Polynomial order (1, ξ, η, ξ², ξη, η²) → basis order (ξ², ξη, η², ξ, η, 1).
    const ORDER: [usize; 6] = [3, 4, 5, 1, 2, 0];
    Matrix6::from_fn(|r, c| rows[r][ORDER[c]])
}

/// The parameters re-centred at the offset `d` from the centre: the same displacement field
/// (exact for both shapes), `u(c + d + ξ)` by Taylor expansion about `c`:
/// `u' = u + u_x d_x + u_y d_y + ½ u_xx d_x² + u_xy d_x d_y + ½ u_yy d_y²`,
/// `u_x' = u_x + u_xx d_x + u_xy d_y`, `u_y' = u_y + u_xy d_x + u_yy d_y`, second derivatives
/// unchanged (likewise v).
pub fn recentre(p: &Params, d: [f64; 2]) -> Params {
    let [dx, dy] = d;
    let mut q = *p;
    for (first, second) in [(0, 6), (3, 9)] {
        let [a, ax, ay] = [p[first], p[first + 1], p[first + 2]];
        let [axx, axy, ayy] = [p[second], p[second + 1], p[second + 2]];
        q[first] =
            a + ax * dx + ay * dy + 0.5 * axx * dx * dx + axy * dx * dy + 0.5 * ayy * dy * dy;
        q[first + 1] = ax + axx * dx + axy * dy;
        q[first + 2] = ay + axy * dx + ayy * dy;
    }
    q
}

/// The affine W(p) ∘ W(Δp)⁻¹ with `p = (u, u_x, u_y, v, v_x, v_y)`.
pub fn compose_inverse_affine(p: [f64; 6], dp: [f64; 6]) -> [f64; 6] {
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

/// The warped offset `(ξ, η) + (u(ξ), v(ξ))` of the parameters `p` (either shape).
pub fn warp_offset(p: &Params, o: [f64; 2]) -> [f64; 2] {
    let [x, y] = o;
    let q = [0.5 * x * x, x * y, 0.5 * y * y];
    let poly = |k: usize, s: usize| {
        p[k] + p[k + 1] * x + p[k + 2] * y + p[s] * q[0] + p[s + 1] * q[1] + p[s + 2] * q[2]
    };
    [x + poly(0, 6), y + poly(3, 9)]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quadratic_composition_inverts_a_warp_to_first_order_and_matches_affine() {
        let p: Params = [
            0.4, 0.01, -0.02, -0.3, 0.015, 0.005, 1e-3, -5e-4, 2e-4, -3e-4, 7e-4, 1e-4,
        ];
        // Composing with its own inverse: W(p) ∘ W(p)⁻¹ = identity.
        let id = ShapeFunction::Quadratic.compose_inverse(&p, &p);
        assert!(id.iter().all(|v| v.abs() < 1e-12), "{id:?}");
        // With zero second-order terms the quadratic update is the affine one.
        let mut a = p;
        a[6..].fill(0.0);
        let mut da = [0.0; 12];
        da[..6].copy_from_slice(&[0.01, 0.002, -0.001, -0.02, 0.003, 0.001]);
        let q = ShapeFunction::Quadratic.compose_inverse(&a, &da);
        let r = ShapeFunction::Affine.compose_inverse(&a, &da);
        for k in 0..12 {
            assert!((q[k] - r[k]).abs() < 1e-14, "{k}: {} {}", q[k], r[k]);
        }
        // W(p) ∘ W(Δp)⁻¹ (W(Δp)(ξ)) = W(p)(ξ) to second order in the small Δp.
        let mut dp = [0.0; 12];
        dp.copy_from_slice(&[
            1e-3, 2e-4, -1e-4, -2e-3, 1e-4, 3e-4, 1e-5, -2e-5, 1e-5, 2e-5, 1e-5, -1e-5,
        ]);
        let c = ShapeFunction::Quadratic.compose_inverse(&p, &dp);
        for o in [[5.0, -3.0], [-7.0, 6.0], [0.0, 0.0]] {
            let w = warp_offset(&dp, o);
            let lhs = warp_offset(&c, w);
            let rhs = warp_offset(&p, o);
            for k in 0..2 {
                assert!((lhs[k] - rhs[k]).abs() < 2e-5, "{o:?}: {lhs:?} vs {rhs:?}");
            }
        }
    }

    #[test]
    fn recentre_is_exact_for_a_quadratic_field() {
        let p: Params = [
            0.4, 0.01, -0.02, -0.3, 0.015, 0.005, 1e-3, -5e-4, 2e-4, -3e-4, 7e-4, 1e-4,
        ];
        let d = [7.0, -4.0];
        let q = recentre(&p, d);
        for o in [[0.0, 0.0], [3.0, 2.0], [-5.0, 8.0]] {
            let a = warp_offset(&p, [d[0] + o[0], d[1] + o[1]]);
            let b = warp_offset(&q, o);
            assert!((a[0] - d[0] - b[0]).abs() < 1e-12 && (a[1] - d[1] - b[1]).abs() < 1e-12);
        }
    }

    #[test]
    fn a_bad_name_is_an_input_error() {
        let e = ShapeFunction::parse("cubic").unwrap_err().to_string();
        assert!(e.contains("--shape") && e.contains("cubic"), "{e}");
        assert_eq!(ShapeFunction::parse("quadratic").unwrap().len(), 12);
    }
}
