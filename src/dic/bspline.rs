//! Cubic B-spline interpolation of an image (Unser, Aldroubi & Eden 1993; Thévenaz et al. 2000).
//!
//! The interpolant is `f(x, y) = Σ_{k,l} c[k, l] β³(x − k) β³(y − l)` with coefficients `c`
//! chosen so that `f` passes through every pixel value. They come from a recursive prefilter on
//! each row and then each column: gain 6, pole z = √3 − 2, mirror-symmetric boundaries
//! (c[−k] = c[k], c[n−1+k] = c[n−1−k]). For `t ∈ [0, 1)` the four weights of
//! `c[i−1], c[i], c[i+1], c[i+2]` at `x = i + t` are
//!
//! ```text
//! w0 = (1−t)³/6,  w1 = (3t³ − 6t² + 4)/6,  w2 = (−3t³ + 3t² + 3t + 1)/6,  w3 = t³/6
//! ```
//!
//! and their derivatives give the exact gradient of the interpolant.

use crate::dic::image_io::GreyImage;

/// Padding of the coefficient image on each side (mirror extension).
pub(crate) const PAD: usize = 2;

/// Cubic B-spline coefficients of an image, padded by 2 on each side.
#[derive(Clone, Debug)]
pub struct BSpline {
    pub width: usize,
    pub height: usize,
    pub(crate) stride: usize,
    pub(crate) c: Vec<f64>,
}

/// In-place cubic B-spline prefilter of one line (mirror boundaries).
fn prefilter_line(s: &mut [f64]) {
    let n = s.len();
    if n < 2 {
        return;
    }
    let z: f64 = 3f64.sqrt() - 2.0;
    for v in s.iter_mut() {
        *v *= 6.0;
    }
    // Causal initialisation: c⁺[0] = Σ_k z^k s[k] (truncated once z^k < 1e−16).
    let horizon = ((1e-16f64).ln() / z.abs().ln()).ceil() as usize;
    let mut zk = 1.0;
    let mut sum = 0.0;
    for &v in s.iter().take(horizon.min(n)) {
        sum += zk * v;
        zk *= z;
    }
    s[0] = sum;
    for k in 1..n {
        s[k] += z * s[k - 1];
    }
    // Anti-causal initialisation and recursion.
    s[n - 1] = (z / (z * z - 1.0)) * (z * s[n - 2] + s[n - 1]);
    for k in (0..n - 1).rev() {
        s[k] = z * (s[k + 1] - s[k]);
    }
}

/// [`prefilter_line`] on every column of the row-major `w × h` image `core`, each recursion
/// step one pass over a row (identical arithmetic per column).
fn prefilter_columns(core: &mut [f64], w: usize, h: usize) {
    if h < 2 {
        return;
    }
    let z: f64 = 3f64.sqrt() - 2.0;
    for v in core.iter_mut() {
        *v *= 6.0;
    }
    // Causal initialisation: row 0 ← Σ_k z^k row k (k < horizon).
    let horizon = ((1e-16f64).ln() / z.abs().ln()).ceil() as usize;
    let mut sum = vec![0.0; w];
    let mut zk = 1.0;
    for k in 0..horizon.min(h) {
        for (s, v) in sum.iter_mut().zip(&core[k * w..(k + 1) * w]) {
            *s += zk * v;
        }
        zk *= z;
    }
    core[..w].copy_from_slice(&sum);
    for j in 1..h {
        let (prev, cur) = core[(j - 1) * w..(j + 1) * w].split_at_mut(w);
        for (c, p) in cur.iter_mut().zip(prev.iter()) {
            *c += z * p;
        }
    }
    // Anti-causal initialisation and recursion.
    let g = z / (z * z - 1.0);
    let (prev, last) = core[(h - 2) * w..h * w].split_at_mut(w);
    for (l, p) in last.iter_mut().zip(prev.iter()) {
        *l = g * (z * p + *l);
    }
    for j in (0..h - 1).rev() {
        let (cur, next) = core[j * w..(j + 2) * w].split_at_mut(w);
        for (c, n) in cur.iter_mut().zip(next.iter()) {
            *c = z * (n - *c);
        }
    }
}

/// Mirror index for the symmetric extension of `0..n`.
fn mirror(k: isize, n: usize) -> usize {
    let n = n as isize;
    if n == 1 {
        return 0;
    }
    let period = 2 * (n - 1);
    let mut k = k.rem_euclid(period);
    if k >= n {
        k = period - k;
    }
    k as usize
}

/// The weights of the four coefficients at fractional offset `t` and their derivatives.
#[inline]
pub fn weights(t: f64) -> ([f64; 4], [f64; 4]) {
    let t2 = t * t;
    let t3 = t2 * t;
    let u = 1.0 - t;
    (
        [
            u * u * u / 6.0,
            (3.0 * t3 - 6.0 * t2 + 4.0) / 6.0,
            (-3.0 * t3 + 3.0 * t2 + 3.0 * t + 1.0) / 6.0,
            t3 / 6.0,
        ],
        [
            -0.5 * u * u,
            1.5 * t2 - 2.0 * t,
            -1.5 * t2 + t + 0.5,
            0.5 * t2,
        ],
    )
}

/// The four value weights at fractional offset `t` (as [`weights`], without derivatives).
#[inline(always)]
fn value_weights(t: f64) -> [f64; 4] {
    const S: f64 = 1.0 / 6.0;
    let t2 = t * t;
    let t3 = t2 * t;
    let u = 1.0 - t;
    [
        u * u * u * S,
        0.5 * t3 - t2 + 4.0 * S,
        -0.5 * t3 + 0.5 * (t2 + t) + S,
        t3 * S,
    ]
}

/// [`value_weights`] of four fractional positions, weight-major: `w[m][lane]`.
#[inline(always)]
fn lane_weights(t: [f64; 4]) -> [[f64; 4]; 4] {
    let w = t.map(value_weights);
    std::array::from_fn(|m| std::array::from_fn(|l| w[l][m]))
}

impl BSpline {
    /// The coefficients of `img`: the prefilter on every row (rows in parallel), then on every
    /// column — with the loops over rows outermost, so each step of the recursion is one pass
    /// along a contiguous row for all columns at once (the same arithmetic per column as
    /// [`prefilter_line`], cache-friendly on wide images) — then the mirror padding.
    pub fn new(img: &GreyImage) -> Self {
        use rayon::prelude::*;
        let (w, h) = (img.width, img.height);
        let mut core = img.data.clone();
        core.par_chunks_mut(w).for_each(prefilter_line);
        prefilter_columns(&mut core, w, h);
        let stride = w + 2 * PAD;
        let mut c = vec![0.0; stride * (h + 2 * PAD)];
        c.par_chunks_mut(stride).enumerate().for_each(|(jj, row)| {
            let j = mirror(jj as isize - PAD as isize, h);
            let src = &core[j * w..(j + 1) * w];
            row[PAD..PAD + w].copy_from_slice(src);
            for ii in (0..PAD).chain(PAD + w..stride) {
                row[ii] = src[mirror(ii as isize - PAD as isize, w)];
            }
        });
        BSpline {
            width: w,
            height: h,
            stride,
            c,
        }
    }

    /// True if (x, y) lies on the image: within half a pixel of the pixel centres,
    /// `[−½, w − ½] × [−½, h − ½]` (beyond the outer centres the mirror extension is used).
    #[inline]
    pub fn inside(&self, x: f64, y: f64) -> bool {
        x >= -0.5 && y >= -0.5 && x <= self.width as f64 - 0.5 && y <= self.height as f64 - 0.5
    }

    /// The interpolant at (x, y); the caller guarantees [`BSpline::inside`].
    #[inline]
    pub fn value(&self, x: f64, y: f64) -> f64 {
        let (fi, fj) = (x.floor(), y.floor());
        let (wx, _) = weights(x - fi);
        let (wy, _) = weights(y - fj);
        // Coefficient c[i−1] sits at padded column i − 1 + PAD.
        let base = (fj as isize + PAD as isize - 1) as usize * self.stride
            + (fi as isize + PAD as isize - 1) as usize;
        let mut s = 0.0;
        for (m, wym) in wy.iter().enumerate() {
            let r = &self.c[base + m * self.stride..base + m * self.stride + 4];
            s += wym * (wx[0] * r[0] + wx[1] * r[1] + wx[2] * r[2] + wx[3] * r[3]);
        }
        s
    }

    /// [`BSpline::value_fast`] at four points at once (lane-wise, so the weights and the dot
    /// products vectorise); the IC-GN pass without AVX2 + FMA (with them:
    /// `BSpline::value4_avx2`).
    #[inline(always)]
    pub fn value4(&self, x: [f64; 4], y: [f64; 4]) -> [f64; 4] {
        let st = self.stride;
        let px = x.map(|v| v + PAD as f64);
        let py = y.map(|v| v + PAD as f64);
        let i = px.map(|v| v as usize);
        let j = py.map(|v| v as usize);
        let tx: [f64; 4] = std::array::from_fn(|l| px[l] - i[l] as f64);
        let ty: [f64; 4] = std::array::from_fn(|l| py[l] - j[l] as f64);
        let wx = lane_weights(tx);
        let wy = lane_weights(ty);
        let mut out = [0.0; 4];
        for l in 0..4 {
            let base = (j[l] - 1) * st + (i[l] - 1);
            let c = &self.c[base..base + 3 * st + 4];
            let mut s = 0.0;
            for (m, wym) in wy.iter().enumerate() {
                let r = &c[m * st..m * st + 4];
                s += wym[l]
                    * (wx[0][l] * r[0] + wx[1][l] * r[1] + wx[2][l] * r[2] + wx[3][l] * r[3]);
            }
            out[l] = s;
        }
        out
    }

    /// As [`BSpline::value`], without a call to `floor` (truncation of the padded, positive
    /// coordinate) and with one bounds check per sample; the caller guarantees
    /// [`BSpline::inside`].
    #[inline(always)]
    pub fn value_fast(&self, x: f64, y: f64) -> f64 {
        // x + PAD ≥ 1.5 > 0 inside the image, so truncation is the floor.
        let (px, py) = (x + PAD as f64, y + PAD as f64);
        let (i, j) = (px as usize, py as usize);
        let (tx, ty) = (px - i as f64, py - j as f64);
        let wx = value_weights(tx);
        let wy = value_weights(ty);
        let st = self.stride;
        let base = (j - 1) * st + (i - 1);
        let c = &self.c[base..base + 3 * st + 4];
        let row = |m: usize| {
            let r = &c[m * st..m * st + 4];
            wx[0] * r[0] + wx[1] * r[1] + wx[2] * r[2] + wx[3] * r[3]
        };
        wy[0] * row(0) + wy[1] * row(1) + wy[2] * row(2) + wy[3] * row(3)
    }

    /// [`BSpline::value_gradient`] at the pixel centre (i, j): at t = 0 the weights are
    /// (1/6, 4/6, 1/6, 0) and (−½, 0, ½, 0), so only the 3 × 3 coefficients with nonzero
    /// weights are read (the same sums without their exact zero terms).
    #[inline]
    fn node_value_gradient(&self, i: usize, j: usize) -> (f64, [f64; 2]) {
        let (wx, dx) = weights(0.0);
        let st = self.stride;
        let base = (j + PAD - 1) * st + (i + PAD - 1);
        let (mut s, mut gx, mut gy) = (0.0, 0.0, 0.0);
        for m in 0..3 {
            let r = &self.c[base + m * st..base + m * st + 3];
            let rv = wx[0] * r[0] + wx[1] * r[1] + wx[2] * r[2];
            let rd = dx[0] * r[0] + dx[1] * r[1] + dx[2] * r[2];
            s += wx[m] * rv;
            gx += wx[m] * rd;
            gy += dx[m] * rv;
        }
        (s, [gx, gy])
    }

    /// The interpolant and its gradient (∂/∂x, ∂/∂y) at (x, y), inside the image.
    pub fn value_gradient(&self, x: f64, y: f64) -> (f64, [f64; 2]) {
        let (fi, fj) = (x.floor(), y.floor());
        let (wx, dx) = weights(x - fi);
        let (wy, dy) = weights(y - fj);
        let base = (fj as isize + PAD as isize - 1) as usize * self.stride
            + (fi as isize + PAD as isize - 1) as usize;
        let (mut s, mut gx, mut gy) = (0.0, 0.0, 0.0);
        for m in 0..4 {
            let r = &self.c[base + m * self.stride..base + m * self.stride + 4];
            let rv = wx[0] * r[0] + wx[1] * r[1] + wx[2] * r[2] + wx[3] * r[3];
            let rd = dx[0] * r[0] + dx[1] * r[1] + dx[2] * r[2] + dx[3] * r[3];
            s += wy[m] * rv;
            gx += wy[m] * rd;
            gy += dy[m] * rv;
        }
        (s, [gx, gy])
    }
}

/// The interpolant's values and gradients at every pixel centre, computed once (subsets at a
/// grid step smaller than their size share most pixels). Row-major, one array per quantity (a
/// row segment of a subset is one contiguous slice of each).
#[derive(Clone, Debug)]
pub struct NodeGradients {
    pub width: usize,
    pub height: usize,
    /// f per pixel.
    pub value: Vec<f64>,
    /// ∂f/∂x per pixel.
    pub gx: Vec<f64>,
    /// ∂f/∂y per pixel.
    pub gy: Vec<f64>,
}

impl NodeGradients {
    pub fn new(s: &BSpline) -> Self {
        use rayon::prelude::*;
        let (w, h) = (s.width, s.height);
        let n = w * h;
        let (mut value, mut gx, mut gy) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        value
            .par_chunks_mut(w)
            .zip(gx.par_chunks_mut(w))
            .zip(gy.par_chunks_mut(w))
            .enumerate()
            .for_each(|(j, ((v, x), y))| {
                for i in 0..w {
                    let (f, g) = s.node_value_gradient(i, j);
                    (v[i], x[i], y[i]) = (f, g[0], g[1]);
                }
            });
        NodeGradients {
            width: w,
            height: h,
            value,
            gx,
            gy,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn column_pass_is_the_line_prefilter_of_each_column() {
        let (w, h) = (7, 33);
        let data: Vec<f64> = (0..w * h).map(|k| ((k * 7919) % 97) as f64).collect();
        let mut rows = data.clone();
        prefilter_columns(&mut rows, w, h);
        for i in 0..w {
            let mut col: Vec<f64> = (0..h).map(|j| data[j * w + i]).collect();
            prefilter_line(&mut col);
            for j in 0..h {
                assert_eq!(col[j], rows[j * w + i], "({i}, {j})");
            }
        }
    }

    #[test]
    fn interpolates_pixels_and_reproduces_cubics() {
        let (w, h) = (40, 40);
        let f = |x: f64, y: f64| 3.0 + 0.5 * x - 0.25 * y + 0.1 * x * y;
        let mut img = GreyImage::filled(w, h, 0.0, 255.0);
        for j in 0..h {
            for i in 0..w {
                img.data[j * w + i] = f(i as f64, j as f64);
            }
        }
        let s = BSpline::new(&img);
        for j in 0..h {
            for i in 0..w {
                assert!((s.value(i as f64, j as f64) - img.get(i, j)).abs() < 1e-9);
            }
        }
        // A bilinear function is reproduced away from the mirror boundaries.
        let (v, g) = s.value_gradient(20.3, 19.6);
        assert!((v - f(20.3, 19.6)).abs() < 1e-6, "{v}");
        assert!((g[0] - (0.5 + 0.1 * 19.6)).abs() < 1e-6);
        assert!((g[1] - (-0.25 + 0.1 * 20.3)).abs() < 1e-6);
    }
}
