//! The sums over a reference subset that IC-GN needs once per subset ([`crate::dic::icgn`]).
//!
//! Per pixel `k`: offset `(ξ, η)`, value `f`, gradient `(f_x, f_y)`, and the steepest-descent row
//! `J = (f_x, f_x ξ, f_x η, f_y, f_y ξ, f_y η)`. With `f̄` the mean value:
//!
//! ```text
//! f ← f − f̄ (in place),   Σ (f − f̄),   Σ (f − f̄)²,   Σ J,   Σ J (f − f̄)
//! H = Σ Jᵀ J:  the 18 moments  M[P][μ] = Σ P μ,   P ∈ {f_x², f_x f_y, f_y²},
//!              μ ∈ {1, ξ, η, ξ², ξη, η²}
//! ```
//!
//! For the quadratic shape function ([`crate::dic::shape_function`]) [`quadratic_sums`] adds
//! the third and fourth moments `M[P][μ]`, μ ∈ {ξ³, ξ²η, ξη², η³, ξ⁴, ξ³η, ξ²η², ξη³, η⁴}, and
//! `Σ f_c q`, `Σ f_c (f − f̄) q` for `c ∈ {x, y}`, `q ∈ {½ ξ², ξη, ½ η²}`.
//!
//! On x86-64 with AVX2 + FMA (detected at run time) the sums are taken four pixels at a time,
//! one per vector lane, in a few loops of at most 9 vector sums each (so they stay in
//! registers), then the rest pixel by pixel; elsewhere pixel by pixel.

/// The per-pixel data of a subset (equal lengths).
pub(crate) struct Pixels<'a> {
    pub xi: &'a [f64],
    pub eta: &'a [f64],
    pub gx: &'a [f64],
    pub gy: &'a [f64],
}

/// The sums of the module docs.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Sums {
    /// `M[P][μ]`, P ∈ {f_x², f_x f_y, f_y²}, μ ∈ {1, ξ, η, ξ², ξη, η²}.
    pub moments: [[f64; 6]; 3],
    pub sum_j: [f64; 6],
    pub sum_jf: [f64; 6],
    pub sum_f: f64,
    pub sum_f2: f64,
}

/// Centres `f` on its mean `mean` and returns the sums of the module docs.
pub(crate) fn subset_sums(px: &Pixels, f: &mut [f64], mean: f64) -> Sums {
    let n = f.len();
    assert!(px.xi.len() == n && px.eta.len() == n && px.gx.len() == n && px.gy.len() == n);
    #[cfg(target_arch = "x86_64")]
    {
        if crate::dic::icgn::avx2() {
            // SAFETY: the CPU supports AVX2 and FMA (checked at run time); equal lengths
            // checked above.
            return unsafe { sums_avx2(px, f, mean) };
        }
    }
    let mut s = Sums::default();
    add_pixels(&mut s, px, f, mean, 0);
    s
}

/// Adds pixels `k0..` one by one to the sums (centring their `f`).
fn add_pixels(s: &mut Sums, px: &Pixels, f: &mut [f64], mean: f64, k0: usize) {
    for (k, fk) in f.iter_mut().enumerate().skip(k0) {
        let (xi, eta, gx, gy) = (px.xi[k], px.eta[k], px.gx[k], px.gy[k]);
        let v = *fk - mean;
        *fk = v;
        s.sum_f += v;
        s.sum_f2 += v * v;
        let mono = [1.0, xi, eta, xi * xi, xi * eta, eta * eta];
        for (c, g) in [(0, gx), (3, gy)] {
            for (m, u) in mono[..3].iter().enumerate() {
                s.sum_j[c + m] += g * u;
                s.sum_jf[c + m] += g * v * u;
            }
        }
        for (q, p) in s.moments.iter_mut().zip([gx * gx, gx * gy, gy * gy]) {
            for (a, u) in q.iter_mut().zip(mono) {
                *a += p * u;
            }
        }
    }
}

/// [`subset_sums`] with AVX2 vectors (four pixels, one per lane), then the rest one by one.
///
/// # Safety
/// The CPU must support AVX2 and FMA; all slices have the length of `f`.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn sums_avx2(px: &Pixels, f: &mut [f64], mean: f64) -> Sums {
    use std::arch::x86_64::*;
    let n = f.len();
    let n4 = n - n % 4;
    let (xi, eta, gx, gy) = (
        px.xi.as_ptr(),
        px.eta.as_ptr(),
        px.gx.as_ptr(),
        px.gy.as_ptr(),
    );
    let fp = f.as_mut_ptr();
    let total = |a: __m256d| {
        let mut l = [0.0f64; 4];
        _mm256_storeu_pd(l.as_mut_ptr(), a);
        (l[0] + l[1]) + (l[2] + l[3])
    };
    let mut s = Sums::default();
    // In bounds below: k + 3 < n4 ≤ n.
    // Loop 1: f ← f − f̄; Σ f, Σ f², Σ f_x f (1, ξ, η), Σ f_y f (1, ξ, η).
    let vm = _mm256_set1_pd(mean);
    let mut a = [_mm256_setzero_pd(); 8];
    for k in (0..n4).step_by(4) {
        let v = _mm256_sub_pd(_mm256_loadu_pd(fp.add(k)), vm);
        _mm256_storeu_pd(fp.add(k), v);
        let (e, h) = (_mm256_loadu_pd(xi.add(k)), _mm256_loadu_pd(eta.add(k)));
        a[0] = _mm256_add_pd(a[0], v);
        a[1] = _mm256_fmadd_pd(v, v, a[1]);
        for (c, g) in [(2, gx), (5, gy)] {
            let t = _mm256_mul_pd(_mm256_loadu_pd(g.add(k)), v);
            a[c] = _mm256_add_pd(a[c], t);
            a[c + 1] = _mm256_fmadd_pd(t, e, a[c + 1]);
            a[c + 2] = _mm256_fmadd_pd(t, h, a[c + 2]);
        }
    }
    s.sum_f = total(a[0]);
    s.sum_f2 = total(a[1]);
    for m in 0..6 {
        s.sum_jf[m] = total(a[2 + m]);
    }
    // Loop 2: Σ f_x (1, ξ, η), Σ f_y (1, ξ, η) and Σ P for P ∈ {f_x², f_x f_y, f_y²}.
    let mut a = [_mm256_setzero_pd(); 9];
    for k in (0..n4).step_by(4) {
        let (e, h) = (_mm256_loadu_pd(xi.add(k)), _mm256_loadu_pd(eta.add(k)));
        let (x, y) = (_mm256_loadu_pd(gx.add(k)), _mm256_loadu_pd(gy.add(k)));
        for (c, g) in [(0, x), (3, y)] {
            a[c] = _mm256_add_pd(a[c], g);
            a[c + 1] = _mm256_fmadd_pd(g, e, a[c + 1]);
            a[c + 2] = _mm256_fmadd_pd(g, h, a[c + 2]);
        }
        a[6] = _mm256_fmadd_pd(x, x, a[6]);
        a[7] = _mm256_fmadd_pd(x, y, a[7]);
        a[8] = _mm256_fmadd_pd(y, y, a[8]);
    }
    for (sj, am) in s.sum_j.iter_mut().zip(&a) {
        *sj = total(*am);
    }
    for q in 0..3 {
        s.moments[q][0] = total(a[6 + q]);
    }
    // Loops 3–5: Σ P (ξ, η, ξ², ξη, η²), one product P at a time.
    for q in 0..3 {
        let (u, w) = [(gx, gx), (gx, gy), (gy, gy)][q];
        let mut a = [_mm256_setzero_pd(); 5];
        for k in (0..n4).step_by(4) {
            let (e, h) = (_mm256_loadu_pd(xi.add(k)), _mm256_loadu_pd(eta.add(k)));
            let p = _mm256_mul_pd(_mm256_loadu_pd(u.add(k)), _mm256_loadu_pd(w.add(k)));
            let (pe, ph) = (_mm256_mul_pd(p, e), _mm256_mul_pd(p, h));
            a[0] = _mm256_add_pd(a[0], pe);
            a[1] = _mm256_add_pd(a[1], ph);
            a[2] = _mm256_fmadd_pd(pe, e, a[2]);
            a[3] = _mm256_fmadd_pd(pe, h, a[3]);
            a[4] = _mm256_fmadd_pd(ph, h, a[4]);
        }
        for (mq, am) in s.moments[q][1..].iter_mut().zip(&a) {
            *mq = total(*am);
        }
    }
    add_pixels(&mut s, px, f, mean, n4);
    s
}

/// The second-order sums of the module docs.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct QuadraticSums {
    /// `M[P][μ]`, P ∈ {f_x², f_x f_y, f_y²}, μ ∈ {ξ³, ξ²η, ξη², η³, ξ⁴, ξ³η, ξ²η², ξη³, η⁴}.
    pub moments: [[f64; 9]; 3],
    /// `Σ f_c q`: `[f_x (½ξ², ξη, ½η²), f_y (½ξ², ξη, ½η²)]`.
    pub sum_j: [f64; 6],
    /// `Σ f_c (f − f̄) q` in the same order.
    pub sum_jf: [f64; 6],
}

/// The second-order sums over the pixels `px` with the centred values `f`.
pub(crate) fn quadratic_sums(px: &Pixels, f: &[f64]) -> QuadraticSums {
    let n = f.len();
    assert!(px.xi.len() == n && px.eta.len() == n && px.gx.len() == n && px.gy.len() == n);
    #[cfg(target_arch = "x86_64")]
    {
        if crate::dic::icgn::avx2() {
            // SAFETY: the CPU supports AVX2 and FMA (checked at run time).
            return unsafe { quadratic_sums_avx2(px, f) };
        }
    }
    quadratic_sums_scalar(px, f)
}

/// [`quadratic_sums`] with AVX2 vectors (four pixels, one per lane) in four loops of at most
/// 12 vector sums, then the rest one by one.
///
/// # Safety
/// The CPU must support AVX2 and FMA; all slices have the length of `f`.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn quadratic_sums_avx2(px: &Pixels, f: &[f64]) -> QuadraticSums {
    use std::arch::x86_64::*;
    let n = f.len();
    let n4 = n - n % 4;
    let (xi, eta, gx, gy) = (
        px.xi.as_ptr(),
        px.eta.as_ptr(),
        px.gx.as_ptr(),
        px.gy.as_ptr(),
    );
    let fp = f.as_ptr();
    let total = |a: __m256d| {
        let mut l = [0.0f64; 4];
        _mm256_storeu_pd(l.as_mut_ptr(), a);
        (l[0] + l[1]) + (l[2] + l[3])
    };
    let mut s = QuadraticSums::default();
    // In bounds below: k + 3 < n4 ≤ n.
    // Loops 1–3: Σ P (ξ³, ξ²η, ξη², η³, ξ⁴, ξ³η, ξ²η², ξη³, η⁴), one product P at a time.
    for q in 0..3 {
        let (u, w) = [(gx, gx), (gx, gy), (gy, gy)][q];
        let mut a = [_mm256_setzero_pd(); 9];
        for k in (0..n4).step_by(4) {
            let (e, h) = (_mm256_loadu_pd(xi.add(k)), _mm256_loadu_pd(eta.add(k)));
            let p = _mm256_mul_pd(_mm256_loadu_pd(u.add(k)), _mm256_loadu_pd(w.add(k)));
            let (x2, y2, xy) = (
                _mm256_mul_pd(e, e),
                _mm256_mul_pd(h, h),
                _mm256_mul_pd(e, h),
            );
            let (px2, pxy, py2) = (
                _mm256_mul_pd(p, x2),
                _mm256_mul_pd(p, xy),
                _mm256_mul_pd(p, y2),
            );
            a[0] = _mm256_fmadd_pd(px2, e, a[0]);
            a[1] = _mm256_fmadd_pd(px2, h, a[1]);
            a[2] = _mm256_fmadd_pd(pxy, h, a[2]);
            a[3] = _mm256_fmadd_pd(py2, h, a[3]);
            a[4] = _mm256_fmadd_pd(px2, x2, a[4]);
            a[5] = _mm256_fmadd_pd(px2, xy, a[5]);
            a[6] = _mm256_fmadd_pd(px2, y2, a[6]);
            a[7] = _mm256_fmadd_pd(pxy, y2, a[7]);
            a[8] = _mm256_fmadd_pd(py2, y2, a[8]);
        }
        for (m, am) in s.moments[q].iter_mut().zip(&a) {
            *m = total(*am);
        }
    }
    // Loop 4: Σ f_c q and Σ f_c (f − f̄) q, q = (½ξ², ξη, ½η²).
    let half = _mm256_set1_pd(0.5);
    let mut a = [_mm256_setzero_pd(); 12];
    for k in (0..n4).step_by(4) {
        let (e, h) = (_mm256_loadu_pd(xi.add(k)), _mm256_loadu_pd(eta.add(k)));
        let qs = [
            _mm256_mul_pd(half, _mm256_mul_pd(e, e)),
            _mm256_mul_pd(e, h),
            _mm256_mul_pd(half, _mm256_mul_pd(h, h)),
        ];
        let v = _mm256_loadu_pd(fp.add(k));
        for (c, g) in [(0, gx), (3, gy)] {
            let g = _mm256_loadu_pd(g.add(k));
            let gv = _mm256_mul_pd(g, v);
            for m in 0..3 {
                a[c + m] = _mm256_fmadd_pd(g, qs[m], a[c + m]);
                a[6 + c + m] = _mm256_fmadd_pd(gv, qs[m], a[6 + c + m]);
            }
        }
    }
    for m in 0..6 {
        s.sum_j[m] = total(a[m]);
        s.sum_jf[m] = total(a[6 + m]);
    }
    add_quadratic_pixels(&mut s, px, f, n4);
    s
}

/// [`quadratic_sums`] pixel by pixel.
fn quadratic_sums_scalar(px: &Pixels, f: &[f64]) -> QuadraticSums {
    let mut s = QuadraticSums::default();
    add_quadratic_pixels(&mut s, px, f, 0);
    s
}

/// Adds pixels `k0..` one by one to the second-order sums.
fn add_quadratic_pixels(s: &mut QuadraticSums, px: &Pixels, f: &[f64], k0: usize) {
    for (k, &v) in f.iter().enumerate().skip(k0) {
        let (x, y, gx, gy) = (px.xi[k], px.eta[k], px.gx[k], px.gy[k]);
        let (x2, y2, xy) = (x * x, y * y, x * y);
        let mu = [
            x2 * x,
            x2 * y,
            x * y2,
            y2 * y,
            x2 * x2,
            x2 * xy,
            x2 * y2,
            xy * y2,
            y2 * y2,
        ];
        for (q, p) in [gx * gx, gx * gy, gy * gy].into_iter().enumerate() {
            for (a, m) in s.moments[q].iter_mut().zip(mu) {
                *a += p * m;
            }
        }
        let q = [0.5 * x2, xy, 0.5 * y2];
        for (c, g) in [(0, gx), (3, gy)] {
            for (m, qm) in q.iter().enumerate() {
                s.sum_j[c + m] += g * qm;
                s.sum_jf[c + m] += g * v * qm;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn vector_and_scalar_sums_agree() {
        let n = 23;
        let xi: Vec<f64> = (0..n).map(|k| (k % 5) as f64 - 2.0).collect();
        let eta: Vec<f64> = (0..n).map(|k| (k / 5) as f64 - 2.0).collect();
        let gx: Vec<f64> = (0..n).map(|k| ((k * 37) % 11) as f64 - 5.0).collect();
        let gy: Vec<f64> = (0..n).map(|k| ((k * 17) % 13) as f64 - 6.0).collect();
        let f: Vec<f64> = (0..n).map(|k| ((k * 29) % 19) as f64).collect();
        let px = Pixels {
            xi: &xi,
            eta: &eta,
            gx: &gx,
            gy: &gy,
        };
        let mean = f.iter().sum::<f64>() / n as f64;
        let (mut fa, mut fb) = (f.clone(), f);
        let a = subset_sums(&px, &mut fa, mean);
        let mut b = Sums::default();
        add_pixels(&mut b, &px, &mut fb, mean, 0);
        assert_eq!(fa, fb);
        let close = |x: f64, y: f64| (x - y).abs() <= 1e-12 * (1.0 + x.abs());
        assert!(close(a.sum_f, b.sum_f) && close(a.sum_f2, b.sum_f2));
        let (qa, qb) = (quadratic_sums(&px, &fa), quadratic_sums_scalar(&px, &fb));
        for k in 0..6 {
            assert!(close(qa.sum_j[k], qb.sum_j[k]) && close(qa.sum_jf[k], qb.sum_jf[k]));
        }
        for q in 0..3 {
            for k in 0..9 {
                assert!(close(qa.moments[q][k], qb.moments[q][k]), "{q} {k}");
            }
        }
        for k in 0..6 {
            assert!(close(a.sum_j[k], b.sum_j[k]) && close(a.sum_jf[k], b.sum_jf[k]));
            for q in 0..3 {
                assert!(close(a.moments[q][k], b.moments[q][k]));
            }
        }
    }
}
