//! Integer displacement search by FFT cross-correlation, zero-normalised (ZNCC).
//!
//! The seed paper's eq. 1 is the plain cross-correlation `CC(d) = Σ I(X) I*(X + d)`, whose peak
//! on real speckle drifts to bright areas. Here the subset `T = f − f̄` (zero mean, so
//! `Σ T (g − ḡ) = Σ T g`) is correlated with an n × n window of the current image (n = m + 2r),
//! by FFT:
//!
//! ```text
//! CC(d) = IFFT( conj(FFT(T)) · FFT(G) )(d),       d ∈ [0, 2r]² (no wrap-around: FFT size ≥ n)
//! ZNCC(d) = CC(d) / ( ‖T‖ · √(S₂(d) − S₁(d)²/m²) )
//! ```
//!
//! with S₁, S₂ the sums of g and g² over the m × m window at d, from summed-area tables.
//! Window pixels outside the current image are excluded: a shift whose window touches them is
//! not a candidate.

use rustfft::num_complex::Complex;
use rustfft::{Fft, FftPlanner};
use std::sync::Arc;

use crate::dic::image_io::GreyImage;

/// The best integer displacement and its ZNCC.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IntegerMatch {
    pub du: i64,
    pub dv: i64,
    pub zncc: f64,
}

/// 2D FFT in place on an N × N row-major buffer (rows, transpose, rows, transpose).
fn fft2(buf: &mut [Complex<f64>], n: usize, fft: &Arc<dyn Fft<f64>>) {
    fft.process(buf);
    transpose(buf, n);
    fft.process(buf);
    transpose(buf, n);
}

fn transpose(buf: &mut [Complex<f64>], n: usize) {
    for j in 0..n {
        for i in j + 1..n {
            buf.swap(j * n + i, i * n + j);
        }
    }
}

/// ZNCC search for the subset of half size `half` at `centre` of `f`, over displacements
/// `guess ± radius` in `g`. `None` if no candidate shift is valid.
pub fn fft_zncc_search(
    f: &GreyImage,
    g: &GreyImage,
    centre: [usize; 2],
    half: usize,
    guess: [i64; 2],
    radius: usize,
) -> Option<IntegerMatch> {
    let m = 2 * half + 1;
    let n = m + 2 * radius;
    let (cx, cy) = (centre[0] as i64, centre[1] as i64);
    let h = half as i64;
    if cx < h || cy < h || cx + h >= f.width as i64 || cy + h >= f.height as i64 {
        return None;
    }
    // Zero-mean template.
    let mut t = vec![0.0; m * m];
    for j in 0..m {
        for i in 0..m {
            t[j * m + i] = f.get((cx - h) as usize + i, (cy - h) as usize + j);
        }
    }
    let mean = t.iter().sum::<f64>() / (m * m) as f64;
    t.iter_mut().for_each(|v| *v -= mean);
    let norm_t = t.iter().map(|v| v * v).sum::<f64>().sqrt();
    if norm_t <= 0.0 {
        return None;
    }
    // Window of g: top-left at (cx + gu − h − r, cy + gv − h − r).
    let (wx0, wy0) = (
        cx + guess[0] - h - radius as i64,
        cy + guess[1] - h - radius as i64,
    );
    let nn = n.next_power_of_two();
    let mut a = vec![Complex::new(0.0, 0.0); nn * nn];
    let mut b = vec![Complex::new(0.0, 0.0); nn * nn];
    // Summed-area tables (n+1)² of g, g² and the valid-pixel count.
    let w1 = n + 1;
    let mut s1 = vec![0.0; w1 * w1];
    let mut s2 = vec![0.0; w1 * w1];
    let mut sc = vec![0u32; w1 * w1];
    for j in 0..n {
        for i in 0..n {
            let (x, y) = (wx0 + i as i64, wy0 + j as i64);
            let (v, c) = if x >= 0 && y >= 0 && (x as usize) < g.width && (y as usize) < g.height {
                (g.get(x as usize, y as usize), 1)
            } else {
                (0.0, 0)
            };
            b[j * nn + i] = Complex::new(v, 0.0);
            let k = (j + 1) * w1 + i + 1;
            s1[k] = v + s1[k - 1] + s1[k - w1] - s1[k - w1 - 1];
            s2[k] = v * v + s2[k - 1] + s2[k - w1] - s2[k - w1 - 1];
            sc[k] = c + sc[k - 1] + sc[k - w1] - sc[k - w1 - 1];
        }
    }
    for j in 0..m {
        for i in 0..m {
            a[j * nn + i] = Complex::new(t[j * m + i], 0.0);
        }
    }
    // One planner per thread: it keeps its plans, so each size is planned once.
    thread_local! {
        static PLANNER: std::cell::RefCell<FftPlanner<f64>> =
            std::cell::RefCell::new(FftPlanner::new());
    }
    let (fwd, inv) = PLANNER.with(|p| {
        let mut p = p.borrow_mut();
        (p.plan_fft_forward(nn), p.plan_fft_inverse(nn))
    });
    fft2(&mut a, nn, &fwd);
    fft2(&mut b, nn, &fwd);
    for (x, y) in a.iter_mut().zip(&b) {
        *x = x.conj() * y;
    }
    fft2(&mut a, nn, &inv);
    let scale = 1.0 / (nn * nn) as f64;
    let mm = (m * m) as f64;
    let mut best: Option<IntegerMatch> = None;
    let rect = |s: &[f64], i: usize, j: usize| {
        s[(j + m) * w1 + i + m] - s[j * w1 + i + m] - s[(j + m) * w1 + i] + s[j * w1 + i]
    };
    for dj in 0..=2 * radius {
        for di in 0..=2 * radius {
            let cnt = sc[(dj + m) * w1 + di + m] - sc[dj * w1 + di + m] - sc[(dj + m) * w1 + di]
                + sc[dj * w1 + di];
            if cnt as usize != m * m {
                continue;
            }
            let sum1 = rect(&s1, di, dj);
            let var = rect(&s2, di, dj) - sum1 * sum1 / mm;
            if var <= 1e-12 {
                continue;
            }
            let z = a[dj * nn + di].re * scale / (norm_t * var.sqrt());
            if best.is_none_or(|b| z > b.zncc) {
                best = Some(IntegerMatch {
                    du: guess[0] - radius as i64 + di as i64,
                    dv: guess[1] - radius as i64 + dj as i64,
                    zncc: z,
                });
            }
        }
    }
    best
}
