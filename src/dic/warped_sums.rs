//! The sums over a warped subset that each IC-GN iteration needs ([`crate::dic::icgn`]): the
//! current-image side, as [`crate::dic::subset_sums`] is the reference side.
//!
//! With the affine warp `w = [cx, cy, a11, a12, a21, a22]` a subset pixel at offset `(ξ, η)` is
//! at `x = cx + a11 ξ + a12 η`, `y = cy + a21 ξ + a22 η` in the current image, where the
//! B-spline gives `g = g(x, y)`. One pass takes
//!
//! ```text
//! Σ g,   Σ g²,   Σ (f − f̄) g,   Σ J g = (Σ (g f_x) (1, ξ, η), Σ (g f_y) (1, ξ, η))
//! ```
//!
//! For the quadratic shape function ([`warped_sums_quadratic`]) the warp is
//! `w = [cx, cy, a11, a12, a21, a22, b1, b2, b3, c1, c2, c3]`, the position
//! `x = cx + a11 ξ + a12 η + b1 ½ξ² + b2 ξη + b3 ½η²`, `y = cy + a21 ξ + a22 η + c1 ½ξ² + c2 ξη
//! + c3 ½η²`, and `Σ J g` has the 12 entries of [`crate::dic::shape_function`]'s order.
//!
//! On x86-64 with AVX2 + FMA (detected at run time) four pixels at a time in vectors (one pixel
//! per lane), elsewhere four per step accumulated lane-wise; then the remainder one by one.

use crate::dic::bspline::BSpline;
use crate::dic::subset_sums::Pixels;

/// The sums of the module docs.
#[derive(Clone, Copy, Debug)]
pub(crate) struct WarpedSums {
    /// Σ g.
    pub sum_g: f64,
    /// Σ g².
    pub sum_g2: f64,
    /// Σ (f − f̄) g.
    pub sum_fg: f64,
    /// Σ J g (affine: the first six).
    pub sum_jg: [f64; 12],
}

/// The sums of the module docs over the pixels `px` with centred values `f` (equal lengths),
/// warped by `w` into the current image `g`.
#[inline(always)]
pub(crate) fn warped_sums(px: &Pixels, f: &[f64], g: &BSpline, w: [f64; 6]) -> WarpedSums {
    let n = f.len();
    assert!(px.xi.len() == n && px.eta.len() == n && px.gx.len() == n && px.gy.len() == n);
    #[cfg(target_arch = "x86_64")]
    {
        if crate::dic::icgn::avx2() {
            // SAFETY: the CPU supports AVX2 and FMA (checked at run time); equal lengths
            // checked above.
            return unsafe { sums_avx2(px, f, g, w) };
        }
    }
    sums_generic(px, f, g, w)
}

/// [`warped_sums`] four pixels at a time in AVX2 vectors (one pixel per lane), then the
/// remainder one by one.
///
/// # Safety
/// The CPU must support AVX2 and FMA; all slices have the length of `f`.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn sums_avx2(px: &Pixels, f: &[f64], g: &BSpline, w: [f64; 6]) -> WarpedSums {
    use std::arch::x86_64::*;
    let [cx, cy, a11, a12, a21, a22] = w;
    let n = f.len();
    let n4 = n - n % 4;
    let (xi, eta) = (px.xi.as_ptr(), px.eta.as_ptr());
    let (fp, gx, gy) = (f.as_ptr(), px.gx.as_ptr(), px.gy.as_ptr());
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
        // In bounds: k + 3 < n4 ≤ n, the length of every array read.
        let (e, h) = (_mm256_loadu_pd(xi.add(k)), _mm256_loadu_pd(eta.add(k)));
        let x = _mm256_fmadd_pd(v11, e, _mm256_fmadd_pd(v12, h, vcx));
        let y = _mm256_fmadd_pd(v21, e, _mm256_fmadd_pd(v22, h, vcy));
        let val = g.value4_avx2(x, y);
        acc[0] = _mm256_add_pd(acc[0], val);
        acc[1] = _mm256_fmadd_pd(val, val, acc[1]);
        acc[2] = _mm256_fmadd_pd(_mm256_loadu_pd(fp.add(k)), val, acc[2]);
        for (c, grad) in [(3, gx), (6, gy)] {
            let t = _mm256_mul_pd(val, _mm256_loadu_pd(grad.add(k)));
            acc[c] = _mm256_add_pd(acc[c], t);
            acc[c + 1] = _mm256_fmadd_pd(t, e, acc[c + 1]);
            acc[c + 2] = _mm256_fmadd_pd(t, h, acc[c + 2]);
        }
    }
    let mut r = [0.0f64; 9];
    for (ri, a) in r.iter_mut().zip(&acc) {
        let mut l = [0.0f64; 4];
        _mm256_storeu_pd(l.as_mut_ptr(), *a);
        *ri = (l[0] + l[1]) + (l[2] + l[3]);
    }
    sums_tail(px, f, g, w, n4, r)
}

/// [`warped_sums`] without explicit vectors: four pixels per step, accumulated lane-wise; then
/// the remainder one by one.
#[inline(always)]
fn sums_generic(px: &Pixels, f: &[f64], g: &BSpline, w: [f64; 6]) -> WarpedSums {
    let [cx, cy, a11, a12, a21, a22] = w;
    let mut acc = [[0.0f64; 4]; 9];
    let n = f.len();
    let n4 = n - n % 4;
    for k in (0..n4).step_by(4) {
        let (xi, eta) = (&px.xi[k..k + 4], &px.eta[k..k + 4]);
        let x: [f64; 4] = std::array::from_fn(|l| cx + a11 * xi[l] + a12 * eta[l]);
        let y: [f64; 4] = std::array::from_fn(|l| cy + a21 * xi[l] + a22 * eta[l]);
        let val = g.value4(x, y);
        let fk = &f[k..k + 4];
        let (gx, gy) = (&px.gx[k..k + 4], &px.gy[k..k + 4]);
        for l in 0..4 {
            acc[0][l] += val[l];
            acc[1][l] += val[l] * val[l];
            acc[2][l] += fk[l] * val[l];
            for (c, grad) in [(3, gx[l]), (6, gy[l])] {
                let t = val[l] * grad;
                acc[c][l] += t;
                acc[c + 1][l] += t * xi[l];
                acc[c + 2][l] += t * eta[l];
            }
        }
    }
    let mut r = [0.0f64; 9];
    for (ri, a) in r.iter_mut().zip(&acc) {
        *ri = (a[0] + a[1]) + (a[2] + a[3]);
    }
    sums_tail(px, f, g, w, n4, r)
}

/// The pixels `k0..` one by one, added to the sums `r` (Σg, Σg², Σ f g, Σ J_a g) as in
/// [`warped_sums`].
#[inline(always)]
fn sums_tail(
    px: &Pixels,
    f: &[f64],
    g: &BSpline,
    w: [f64; 6],
    k0: usize,
    mut r: [f64; 9],
) -> WarpedSums {
    let [cx, cy, a11, a12, a21, a22] = w;
    for (k, fk) in f.iter().enumerate().skip(k0) {
        let (xi, eta, gx, gy) = (px.xi[k], px.eta[k], px.gx[k], px.gy[k]);
        let val = g.value_fast(cx + a11 * xi + a12 * eta, cy + a21 * xi + a22 * eta);
        r[0] += val;
        r[1] += val * val;
        r[2] += fk * val;
        // J = (f_x, f_x ξ, f_x η, f_y, f_y ξ, f_y η).
        let j = [gx, gx * xi, gx * eta, gy, gy * xi, gy * eta];
        for (ra, j) in r[3..].iter_mut().zip(j) {
            *ra += j * val;
        }
    }
    WarpedSums {
        sum_g: r[0],
        sum_g2: r[1],
        sum_fg: r[2],
        sum_jg: [
            r[3], r[4], r[5], r[6], r[7], r[8], 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
        ],
    }
}

/// The sums of the module docs for the quadratic warp `w`.
#[inline(always)]
pub(crate) fn warped_sums_quadratic(
    px: &Pixels,
    f: &[f64],
    g: &BSpline,
    w: [f64; 12],
) -> WarpedSums {
    let n = f.len();
    assert!(px.xi.len() == n && px.eta.len() == n && px.gx.len() == n && px.gy.len() == n);
    #[cfg(target_arch = "x86_64")]
    {
        if crate::dic::icgn::avx2() {
            // SAFETY: the CPU supports AVX2 and FMA (checked at run time); equal lengths
            // checked above.
            return unsafe { quadratic_avx2(px, f, g, w) };
        }
    }
    quadratic_tail(px, f, g, w, 0, [0.0; 15])
}

/// [`warped_sums_quadratic`] four pixels at a time in AVX2 vectors, then the rest one by one.
///
/// # Safety
/// The CPU must support AVX2 and FMA; all slices have the length of `f`.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn quadratic_avx2(px: &Pixels, f: &[f64], g: &BSpline, w: [f64; 12]) -> WarpedSums {
    use std::arch::x86_64::*;
    let n = f.len();
    let n4 = n - n % 4;
    let (xi, eta) = (px.xi.as_ptr(), px.eta.as_ptr());
    let (fp, gx, gy) = (f.as_ptr(), px.gx.as_ptr(), px.gy.as_ptr());
    let v: [__m256d; 12] = std::array::from_fn(|k| _mm256_set1_pd(w[k]));
    let half = _mm256_set1_pd(0.5);
    // Lane-wise sums: Σg, Σg², Σ f g, Σ (g f_x) m, Σ (g f_y) m, m = (1, ξ, η, ½ξ², ξη, ½η²).
    let mut acc = [_mm256_setzero_pd(); 15];
    for k in (0..n4).step_by(4) {
        // In bounds: k + 3 < n4 ≤ n, the length of every array read.
        let (e, h) = (_mm256_loadu_pd(xi.add(k)), _mm256_loadu_pd(eta.add(k)));
        let q0 = _mm256_mul_pd(half, _mm256_mul_pd(e, e));
        let q1 = _mm256_mul_pd(e, h);
        let q2 = _mm256_mul_pd(half, _mm256_mul_pd(h, h));
        let quad = |b: usize| {
            _mm256_fmadd_pd(
                v[b],
                q0,
                _mm256_fmadd_pd(v[b + 1], q1, _mm256_mul_pd(v[b + 2], q2)),
            )
        };
        let x = _mm256_fmadd_pd(
            v[2],
            e,
            _mm256_fmadd_pd(v[3], h, _mm256_add_pd(v[0], quad(6))),
        );
        let y = _mm256_fmadd_pd(
            v[4],
            e,
            _mm256_fmadd_pd(v[5], h, _mm256_add_pd(v[1], quad(9))),
        );
        let val = g.value4_avx2(x, y);
        acc[0] = _mm256_add_pd(acc[0], val);
        acc[1] = _mm256_fmadd_pd(val, val, acc[1]);
        acc[2] = _mm256_fmadd_pd(_mm256_loadu_pd(fp.add(k)), val, acc[2]);
        for (c, grad) in [(3, gx), (9, gy)] {
            let t = _mm256_mul_pd(val, _mm256_loadu_pd(grad.add(k)));
            acc[c] = _mm256_add_pd(acc[c], t);
            acc[c + 1] = _mm256_fmadd_pd(t, e, acc[c + 1]);
            acc[c + 2] = _mm256_fmadd_pd(t, h, acc[c + 2]);
            acc[c + 3] = _mm256_fmadd_pd(t, q0, acc[c + 3]);
            acc[c + 4] = _mm256_fmadd_pd(t, q1, acc[c + 4]);
            acc[c + 5] = _mm256_fmadd_pd(t, q2, acc[c + 5]);
        }
    }
    let mut r = [0.0f64; 15];
    for (ri, a) in r.iter_mut().zip(&acc) {
        let mut l = [0.0f64; 4];
        _mm256_storeu_pd(l.as_mut_ptr(), *a);
        *ri = (l[0] + l[1]) + (l[2] + l[3]);
    }
    quadratic_tail(px, f, g, w, n4, r)
}

/// The pixels `k0..` one by one added to the sums `r` (Σg, Σg², Σ f g, Σ (g f_x) m,
/// Σ (g f_y) m) of [`warped_sums_quadratic`].
#[inline(always)]
fn quadratic_tail(
    px: &Pixels,
    f: &[f64],
    g: &BSpline,
    w: [f64; 12],
    k0: usize,
    mut r: [f64; 15],
) -> WarpedSums {
    for (k, fk) in f.iter().enumerate().skip(k0) {
        let (xi, eta, gx, gy) = (px.xi[k], px.eta[k], px.gx[k], px.gy[k]);
        let m = [1.0, xi, eta, 0.5 * xi * xi, xi * eta, 0.5 * eta * eta];
        let x = w[0] + w[2] * xi + w[3] * eta + w[6] * m[3] + w[7] * m[4] + w[8] * m[5];
        let y = w[1] + w[4] * xi + w[5] * eta + w[9] * m[3] + w[10] * m[4] + w[11] * m[5];
        let val = g.value_fast(x, y);
        r[0] += val;
        r[1] += val * val;
        r[2] += fk * val;
        for (c, grad) in [(3, gx), (9, gy)] {
            for (a, mm) in m.iter().enumerate() {
                r[c + a] += val * grad * mm;
            }
        }
    }
    // Lane order (x: 1 ξ η q; y: 1 ξ η q) → parameter order (x: 1 ξ η; y: 1 ξ η; x: q; y: q).
    WarpedSums {
        sum_g: r[0],
        sum_g2: r[1],
        sum_fg: r[2],
        sum_jg: [
            r[3], r[4], r[5], r[9], r[10], r[11], r[6], r[7], r[8], r[12], r[13], r[14],
        ],
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dic::icgn::tests::image;
    use crate::dic::icgn::RefSubset;

    #[test]
    fn lane_wise_pass_matches_the_scalar_pass() {
        let (f, g) = (image(60, 50), image(60, 50));
        let (fs, gs) = (BSpline::new(&f), BSpline::new(&g));
        let sub = RefSubset::square(
            &fs,
            [30, 25],
            7,
            crate::dic::shape_function::ShapeFunction::Affine,
        )
        .expect("subset");
        let w = [30.4, 24.7, 1.01, -0.02, 0.015, 0.99];
        let px = sub.pixels();
        let s = warped_sums(&px, &sub.f, &gs, w);
        let (s1, s2, sfg, sjg) = (s.sum_g, s.sum_g2, s.sum_fg, s.sum_jg);
        let t = sums_generic(&px, &sub.f, &gs, w);
        let (t1, t2, tfg, tjg) = (t.sum_g, t.sum_g2, t.sum_fg, t.sum_jg);
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-10 * (1.0 + a.abs().max(b.abs()));
        assert!(
            close(s1, t1) && close(s2, t2) && close(sfg, tfg),
            "{s1} {t1} {s2} {t2}"
        );
        for (a, b) in sjg.iter().zip(&tjg) {
            assert!(close(*a, *b), "{a} vs {b}");
        }
        // The quadratic pass with zero second-order terms is the affine pass; with them, the
        // vector pass matches the scalar one.
        let mut wq = [0.0; 12];
        wq[..6].copy_from_slice(&w);
        let q = warped_sums_quadratic(&px, &sub.f, &gs, wq);
        assert!(close(q.sum_g, t1) && close(q.sum_g2, t2) && close(q.sum_fg, tfg));
        for (a, t) in tjg.iter().enumerate().take(6) {
            assert!(close(q.sum_jg[a], *t), "{a}");
        }
        wq[6..].copy_from_slice(&[2e-3, -1e-3, 5e-4, -4e-4, 1e-3, 2e-3]);
        let q = warped_sums_quadratic(&px, &sub.f, &gs, wq);
        let t = quadratic_tail(&px, &sub.f, &gs, wq, 0, [0.0; 15]);
        assert!(close(q.sum_g, t.sum_g) && close(q.sum_g2, t.sum_g2));
        for (a, b) in q.sum_jg.iter().zip(&t.sum_jg) {
            assert!(close(*a, *b), "{a} vs {b}");
        }
    }
}
