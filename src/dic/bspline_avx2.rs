//! The cubic B-spline interpolant ([`crate::dic::bspline`]) at four points at once with AVX2 +
//! FMA: the inner loop of IC-GN.
//!
//! Per point, with `(i, j)` the integer and `(t, s)` the fractional part of the padded position
//! and `wₖ(t)`, `vₘ(s)` the four cubic weights of x and y,
//!
//! ```text
//! f = Σₖ wₖ(t) Sₖ,   Sₖ = Σₘ vₘ(s) c[j−1+m, i−1+k]      (k, m = 0…3)
//! ```
//!
//! `S` is a combination of four rows of four contiguous coefficients: four vector loads, scaled
//! by the broadcast `vₘ` (4 FMAs per point). The four points' `S` form a 4 × 4 matrix; after a
//! transpose its k-th row holds `Sₖ` of the four points, so the last sum is lane-wise
//! (`f = Σₖ wₖ ⊙ Sₖ`) and the weights are computed lane-wise too. The weights are those of
//! [`crate::dic::bspline::weights`]:
//! `w₀ = (1−t)³/6, w₁ = t³/2 − t² + 2/3, w₂ = −t³/2 + (t² + t)/2 + 1/6, w₃ = t³/6`.
//!
//! The cell indices are clamped to the padded coefficient image, so every load is in bounds
//! whatever the coordinates (a point off the image gets a meaningless value, never a wild
//! read); for points inside the image ([`BSpline::inside`]) the clamp changes nothing.

#![cfg(target_arch = "x86_64")]

use std::arch::x86_64::*;

use crate::dic::bspline::{BSpline, PAD};

/// The four cubic B-spline value weights of four fractional offsets `t` (lane-wise).
#[inline(always)]
unsafe fn weights4(t: __m256d) -> [__m256d; 4] {
    let sixth = _mm256_set1_pd(1.0 / 6.0);
    let half = _mm256_set1_pd(0.5);
    let t2 = _mm256_mul_pd(t, t);
    let t3 = _mm256_mul_pd(t2, t);
    let u = _mm256_sub_pd(_mm256_set1_pd(1.0), t);
    let w0 = _mm256_mul_pd(_mm256_mul_pd(u, u), _mm256_mul_pd(u, sixth));
    // t³/2 − t² + 2/3
    let w1 = _mm256_fmadd_pd(half, t3, _mm256_sub_pd(_mm256_set1_pd(4.0 / 6.0), t2));
    // −t³/2 + (t² + t)/2 + 1/6
    let w2 = _mm256_fnmadd_pd(half, t3, _mm256_fmadd_pd(half, _mm256_add_pd(t2, t), sixth));
    let w3 = _mm256_mul_pd(t3, sixth);
    [w0, w1, w2, w3]
}

impl BSpline {
    /// The interpolant at the four points `(x[l], y[l])` (see the module docs); the caller
    /// guarantees [`BSpline::inside`] for a meaningful value (memory safety does not depend on
    /// it).
    ///
    /// # Safety
    /// The CPU must support AVX2 and FMA.
    #[inline]
    #[target_feature(enable = "avx2,fma")]
    pub(crate) unsafe fn value4_avx2(&self, x: __m256d, y: __m256d) -> __m256d {
        let pad = _mm256_set1_pd(PAD as f64);
        let (px, py) = (_mm256_add_pd(x, pad), _mm256_add_pd(y, pad));
        // Inside the image px, py ≥ 1.5 > 0, so truncation is the floor.
        let (ii, jj) = (_mm256_cvttpd_epi32(px), _mm256_cvttpd_epi32(py));
        let tx = _mm256_sub_pd(px, _mm256_cvtepi32_pd(ii));
        let ty = _mm256_sub_pd(py, _mm256_cvtepi32_pd(jj));
        // Rows j−1 … j+2 and columns i−1 … i+2 must lie in the padded image: 1 ≤ i ≤ w + 1,
        // 1 ≤ j ≤ h + 1 (the padded image is (w + 4) × (h + 4)).
        let one = _mm_set1_epi32(1);
        let ii = _mm_max_epi32(
            _mm_min_epi32(ii, _mm_set1_epi32(self.width as i32 + 1)),
            one,
        );
        let jj = _mm_max_epi32(
            _mm_min_epi32(jj, _mm_set1_epi32(self.height as i32 + 1)),
            one,
        );
        let (mut ia, mut ja) = ([0i32; 4], [0i32; 4]);
        _mm_storeu_si128(ia.as_mut_ptr().cast(), ii);
        _mm_storeu_si128(ja.as_mut_ptr().cast(), jj);
        let wx = weights4(tx);
        let wy = weights4(ty);
        // vₘ of each point, to broadcast from memory.
        let mut v = [[0.0f64; 4]; 4];
        for (m, w) in wy.iter().enumerate() {
            _mm256_storeu_pd(v[m].as_mut_ptr(), *w);
        }
        let st = self.stride;
        let c = self.c.as_ptr();
        let mut s = [_mm256_setzero_pd(); 4];
        for l in 0..4 {
            // In bounds: (j − 1 + 3) st + i − 1 + 3 ≤ (h + 3) st + w + 3 < (h + 4) st.
            let base = c.add((ja[l] as usize - 1) * st + (ia[l] as usize - 1));
            let mut acc = _mm256_mul_pd(_mm256_broadcast_sd(&v[0][l]), _mm256_loadu_pd(base));
            for (m, vm) in v.iter().enumerate().skip(1) {
                acc = _mm256_fmadd_pd(
                    _mm256_broadcast_sd(&vm[l]),
                    _mm256_loadu_pd(base.add(m * st)),
                    acc,
                );
            }
            s[l] = acc;
        }
        // Transpose: row k = (S₀[k], S₁[k], S₂[k], S₃[k]).
        let a = _mm256_unpacklo_pd(s[0], s[1]); // S₀[0] S₁[0] S₀[2] S₁[2]
        let b = _mm256_unpackhi_pd(s[0], s[1]); // S₀[1] S₁[1] S₀[3] S₁[3]
        let cc = _mm256_unpacklo_pd(s[2], s[3]);
        let d = _mm256_unpackhi_pd(s[2], s[3]);
        let r0 = _mm256_permute2f128_pd(a, cc, 0x20);
        let r1 = _mm256_permute2f128_pd(b, d, 0x20);
        let r2 = _mm256_permute2f128_pd(a, cc, 0x31);
        let r3 = _mm256_permute2f128_pd(b, d, 0x31);
        let f = _mm256_mul_pd(wx[0], r0);
        let f = _mm256_fmadd_pd(wx[1], r1, f);
        let f = _mm256_fmadd_pd(wx[2], r2, f);
        _mm256_fmadd_pd(wx[3], r3, f)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dic::image_io::GreyImage;

    #[test]
    fn four_points_match_the_scalar_interpolant() {
        if !(is_x86_feature_detected!("avx2") && is_x86_feature_detected!("fma")) {
            return;
        }
        let (w, h) = (23, 17);
        let mut img = GreyImage::filled(w, h, 0.0, 255.0);
        for (k, v) in img.data.iter_mut().enumerate() {
            *v = ((k * 7919) % 251) as f64;
        }
        let s = BSpline::new(&img);
        // Points over the whole image, its edges (±½ px beyond the outer centres) included.
        let mut pts = vec![
            [-0.5, -0.5],
            [w as f64 - 0.5, h as f64 - 0.5],
            [0.0, 16.5],
            [22.5, 0.0],
        ];
        let mut r = 12345u64;
        for _ in 0..400 {
            let mut next = || {
                r = r
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                (r >> 11) as f64 / (1u64 << 53) as f64
            };
            pts.push([-0.5 + w as f64 * next(), -0.5 + h as f64 * next()]);
        }
        for q in pts.chunks_exact(4) {
            // SAFETY: AVX2 and FMA checked above.
            let got = unsafe {
                let x = _mm256_setr_pd(q[0][0], q[1][0], q[2][0], q[3][0]);
                let y = _mm256_setr_pd(q[0][1], q[1][1], q[2][1], q[3][1]);
                let mut out = [0.0; 4];
                _mm256_storeu_pd(out.as_mut_ptr(), s.value4_avx2(x, y));
                out
            };
            for (p, g) in q.iter().zip(got) {
                let want = s.value(p[0], p[1]);
                assert!(
                    (g - want).abs() <= 1e-10 * (1.0 + want.abs()),
                    "{p:?}: {g} vs {want}"
                );
            }
        }
    }
}
