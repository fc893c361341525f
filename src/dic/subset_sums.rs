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
//! The loops take four pixels at a time, lane-wise (`[f64; 4]` per quantity, which the
//! compiler turns into vector instructions), then the rest one by one. On x86-64 with AVX2 + FMA
//! (detected at run time) they are compiled for those and the products are fused multiply-adds;
//! elsewhere the same code with separate multiplies and adds.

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

/// `a b + c`: fused (one rounding) or as a multiply and an add.
trait MulAdd {
    fn mul_add(a: f64, b: f64, c: f64) -> f64;
}
struct Fused;
impl MulAdd for Fused {
    #[inline(always)]
    fn mul_add(a: f64, b: f64, c: f64) -> f64 {
        a.mul_add(b, c)
    }
}
struct Separate;
impl MulAdd for Separate {
    #[inline(always)]
    fn mul_add(a: f64, b: f64, c: f64) -> f64 {
        a * b + c
    }
}

/// Centres `f` on its mean `mean` and returns the sums of the module docs.
pub(crate) fn subset_sums(px: &Pixels, f: &mut [f64], mean: f64) -> Sums {
    #[cfg(target_arch = "x86_64")]
    {
        if crate::dic::icgn::avx2() {
            // SAFETY: the CPU supports AVX2 and FMA (checked at run time).
            return unsafe { sums_avx2(px, f, mean) };
        }
    }
    sums::<Separate>(px, f, mean)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn sums_avx2(px: &Pixels, f: &mut [f64], mean: f64) -> Sums {
    sums::<Fused>(px, f, mean)
}

/// Lane-wise sum of four values.
#[inline(always)]
fn total(a: [f64; 4]) -> f64 {
    (a[0] + a[1]) + (a[2] + a[3])
}

#[inline(always)]
fn sums<M: MulAdd>(px: &Pixels, f: &mut [f64], mean: f64) -> Sums {
    let n = f.len();
    assert!(px.xi.len() == n && px.eta.len() == n && px.gx.len() == n && px.gy.len() == n);
    let n4 = n - n % 4;
    let mut s = Sums::default();
    // Pass 1: centring, Σ f, Σ f², Σ J, Σ J f (14 lane-wise sums).
    {
        let mut sf = [0.0f64; 4];
        let mut sf2 = [0.0f64; 4];
        let mut sj = [[0.0f64; 4]; 6];
        let mut sjf = [[0.0f64; 4]; 6];
        for k in (0..n4).step_by(4) {
            let (xi, eta) = (&px.xi[k..k + 4], &px.eta[k..k + 4]);
            let (gx, gy) = (&px.gx[k..k + 4], &px.gy[k..k + 4]);
            let fk = &mut f[k..k + 4];
            for l in 0..4 {
                let v = fk[l] - mean;
                fk[l] = v;
                sf[l] += v;
                sf2[l] = M::mul_add(v, v, sf2[l]);
                for (c, g) in [(0, gx[l]), (3, gy[l])] {
                    sj[c][l] += g;
                    sj[c + 1][l] = M::mul_add(g, xi[l], sj[c + 1][l]);
                    sj[c + 2][l] = M::mul_add(g, eta[l], sj[c + 2][l]);
                }
                for (c, g) in [(0, gx[l] * v), (3, gy[l] * v)] {
                    sjf[c][l] += g;
                    sjf[c + 1][l] = M::mul_add(g, xi[l], sjf[c + 1][l]);
                    sjf[c + 2][l] = M::mul_add(g, eta[l], sjf[c + 2][l]);
                }
            }
        }
        s.sum_f = total(sf);
        s.sum_f2 = total(sf2);
        for a in 0..6 {
            s.sum_j[a] = total(sj[a]);
            s.sum_jf[a] = total(sjf[a]);
        }
        for (k, fk) in f.iter_mut().enumerate().skip(n4) {
            let (xi, eta, gx, gy) = (px.xi[k], px.eta[k], px.gx[k], px.gy[k]);
            let v = *fk - mean;
            *fk = v;
            s.sum_f += v;
            s.sum_f2 += v * v;
            for (c, g) in [(0, gx), (3, gy)] {
                s.sum_j[c] += g;
                s.sum_j[c + 1] += g * xi;
                s.sum_j[c + 2] += g * eta;
                s.sum_jf[c] += g * v;
                s.sum_jf[c + 1] += g * v * xi;
                s.sum_jf[c + 2] += g * v * eta;
            }
        }
    }
    // Pass 2: the 18 Hessian moments.
    {
        let mut mom = [[[0.0f64; 4]; 6]; 3];
        for k in (0..n4).step_by(4) {
            let (xi, eta) = (&px.xi[k..k + 4], &px.eta[k..k + 4]);
            let (gx, gy) = (&px.gx[k..k + 4], &px.gy[k..k + 4]);
            for l in 0..4 {
                let p = [gx[l] * gx[l], gx[l] * gy[l], gy[l] * gy[l]];
                let mu = [
                    xi[l],
                    eta[l],
                    xi[l] * xi[l],
                    xi[l] * eta[l],
                    eta[l] * eta[l],
                ];
                for (m, pq) in mom.iter_mut().zip(p) {
                    m[0][l] += pq;
                    for (mm, u) in m[1..].iter_mut().zip(mu) {
                        mm[l] = M::mul_add(pq, u, mm[l]);
                    }
                }
            }
        }
        for (q, m) in s.moments.iter_mut().zip(&mom) {
            for (a, b) in q.iter_mut().zip(m) {
                *a = total(*b);
            }
        }
        for k in n4..n {
            let (xi, eta, gx, gy) = (px.xi[k], px.eta[k], px.gx[k], px.gy[k]);
            let mu = [1.0, xi, eta, xi * xi, xi * eta, eta * eta];
            for (q, pq) in s.moments.iter_mut().zip([gx * gx, gx * gy, gy * gy]) {
                for (a, u) in q.iter_mut().zip(mu) {
                    *a += pq * u;
                }
            }
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fused_and_separate_sums_agree() {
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
        let a = sums::<Fused>(&px, &mut fa, mean);
        let b = sums::<Separate>(&px, &mut fb, mean);
        assert_eq!(fa, fb);
        let close = |x: f64, y: f64| (x - y).abs() <= 1e-12 * (1.0 + x.abs());
        assert!(close(a.sum_f, b.sum_f) && close(a.sum_f2, b.sum_f2));
        for k in 0..6 {
            assert!(close(a.sum_j[k], b.sum_j[k]) && close(a.sum_jf[k], b.sum_jf[k]));
            for q in 0..3 {
                assert!(close(a.moments[q][k], b.moments[q][k]));
            }
        }
    }
}
