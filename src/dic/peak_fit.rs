//! The fast option: integer ZNCC hill climb from a predicted displacement, then a 3-point
//! Gaussian fit of the correlation peak along each axis:
//!
//! ```text
//! δ = (ln C₋ − ln C₊) / (2 (ln C₋ − 2 ln C₀ + ln C₊))      (a parabola in C if any C ≤ 0)
//! ```
//!
//! No interpolation and no subset deformation: fast, but the estimate is drawn towards integer
//! shifts ("peak locking"); see the README's bias plot.

use crate::dic::icgn::RefSubset;
use crate::dic::image_io::GreyImage;

/// ZNCC of the subset against the current image shifted by the integer `d`; `None` if the
/// shifted subset leaves the image.
pub fn zncc_at(s: &RefSubset, g: &GreyImage, d: [i64; 2]) -> Option<f64> {
    let (cx, cy) = (s.centre[0] as i64 + d[0], s.centre[1] as i64 + d[1]);
    // The subset stays inside if its bounding box does (one check, not one per pixel).
    let [lo, hi] = s.bounds();
    let (x0, y0) = (cx + lo[0] as i64, cy + lo[1] as i64);
    let (x1, y1) = (cx + hi[0] as i64, cy + hi[1] as i64);
    if x0 < 0 || y0 < 0 || x1 as usize >= g.width || y1 as usize >= g.height {
        return None;
    }
    let w = g.width as i64;
    let base = cy * w + cx;
    let (mut s1, mut s2, mut sfg) = (0.0, 0.0, 0.0);
    for &(k, i, j, len) in s.runs() {
        let start = (base + j * w + i) as usize;
        let (a, b, c) = row_sums(&g.data[start..start + len], &s.f[k..k + len]);
        s1 += a;
        s2 += b;
        sfg += c;
    }
    let n = s.offsets().len() as f64;
    let var = s2 - s1 * s1 / n;
    if var <= 0.0 || s.norm_f <= 0.0 {
        return None;
    }
    Some(sfg / (s.norm_f * var.sqrt()))
}

/// `(Σ g, Σ g², Σ f g)` over one row segment.
fn row_sums(g: &[f64], f: &[f64]) -> (f64, f64, f64) {
    #[cfg(target_arch = "x86_64")]
    {
        if crate::dic::icgn::avx2() {
            // SAFETY: the CPU supports AVX2 and FMA (checked at run time).
            return unsafe { row_sums_avx2(g, f) };
        }
    }
    row_sums_lanes(g, f)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn row_sums_avx2(g: &[f64], f: &[f64]) -> (f64, f64, f64) {
    row_sums_lanes(g, f)
}

/// [`row_sums`] four pixels at a time in independent lane sums (vectorisable), then the rest.
#[inline(always)]
fn row_sums_lanes(g: &[f64], f: &[f64]) -> (f64, f64, f64) {
    let mut acc = [[0.0f64; 4]; 3];
    let (gc, fc) = (g.chunks_exact(4), f.chunks_exact(4));
    let (gr, fr) = (gc.remainder(), fc.remainder());
    for (gk, fk) in gc.zip(fc) {
        for l in 0..4 {
            acc[0][l] += gk[l];
            acc[1][l] += gk[l] * gk[l];
            acc[2][l] += fk[l] * gk[l];
        }
    }
    let mut r = acc.map(|a| (a[0] + a[1]) + (a[2] + a[3]));
    for (v, fv) in gr.iter().zip(fr) {
        r[0] += v;
        r[1] += v * v;
        r[2] += fv * v;
    }
    (r[0], r[1], r[2])
}

/// The sub-pixel offset of a peak from three samples.
pub fn three_point(cm: f64, c0: f64, cp: f64) -> f64 {
    let d = if cm > 0.0 && c0 > 0.0 && cp > 0.0 {
        let (lm, l0, lp) = (cm.ln(), c0.ln(), cp.ln());
        let den = 2.0 * (lm - 2.0 * l0 + lp);
        if den.abs() > 0.0 {
            (lm - lp) / den
        } else {
            0.0
        }
    } else {
        let den = 2.0 * (cm - 2.0 * c0 + cp);
        if den.abs() > 0.0 {
            (cm - cp) / den
        } else {
            0.0
        }
    };
    d.clamp(-0.5, 0.5)
}

/// Hill climb from `guess` (at most `max_steps` moves) and the peak fit: `(u, v, zncc)`.
pub fn fast_match(
    s: &RefSubset,
    g: &GreyImage,
    guess: [f64; 2],
    max_steps: usize,
) -> Option<(f64, f64, f64)> {
    let mut d = [guess[0].round() as i64, guess[1].round() as i64];
    let mut c0 = zncc_at(s, g, d)?;
    for _ in 0..max_steps {
        let mut best = (c0, d);
        for (dx, dy) in [
            (1, 0),
            (-1, 0),
            (0, 1),
            (0, -1),
            (1, 1),
            (-1, -1),
            (1, -1),
            (-1, 1),
        ] {
            let q = [d[0] + dx, d[1] + dy];
            if let Some(c) = zncc_at(s, g, q) {
                if c > best.0 {
                    best = (c, q);
                }
            }
        }
        if best.1 == d {
            break;
        }
        (c0, d) = best;
    }
    let cxm = zncc_at(s, g, [d[0] - 1, d[1]])?;
    let cxp = zncc_at(s, g, [d[0] + 1, d[1]])?;
    let cym = zncc_at(s, g, [d[0], d[1] - 1])?;
    let cyp = zncc_at(s, g, [d[0], d[1] + 1])?;
    if cxm > c0 || cxp > c0 || cym > c0 || cyp > c0 {
        return None; // no peak within the steps allowed
    }
    let (dx, dy) = (three_point(cxm, c0, cxp), three_point(cym, c0, cyp));
    if dx.abs() >= 0.5 || dy.abs() >= 0.5 {
        return None; // the fit put the peak outside the bracket: no reliable sub-pixel peak
    }
    Some((d[0] as f64 + dx, d[1] as f64 + dy, c0))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dic::bspline::BSpline;

    #[test]
    fn zncc_by_row_segments_matches_pixel_sums() {
        let (w, h) = (40, 30);
        let mut img = GreyImage::filled(w, h, 0.0, 255.0);
        for (k, v) in img.data.iter_mut().enumerate() {
            *v = ((k * 7919) % 251) as f64;
        }
        let fs = BSpline::new(&img);
        // A ring: rows of two segments, lengths not a multiple of 4.
        let offsets: Vec<[f64; 2]> = (-5i64..=5)
            .flat_map(|j| (-5i64..=5).map(move |i| [i as f64, j as f64]))
            .filter(|o| (4.0..=25.0).contains(&(o[0] * o[0] + o[1] * o[1])))
            .collect();
        let s = RefSubset::new(
            &fs,
            [20, 15],
            offsets.clone(),
            crate::dic::shape_function::ShapeFunction::Affine,
        )
        .expect("subset");
        let d = [2i64, -1];
        let g: Vec<f64> = offsets
            .iter()
            .map(|o| img.get((22.0 + o[0]) as usize, (14.0 + o[1]) as usize))
            .collect();
        let n = g.len() as f64;
        let gm = g.iter().sum::<f64>() / n;
        let var: f64 = g.iter().map(|v| (v - gm) * (v - gm)).sum();
        let cov: f64 = g.iter().zip(&s.f).map(|(v, f)| f * (v - gm)).sum();
        let want = cov / (s.norm_f * var.sqrt());
        let got = zncc_at(&s, &img, d).expect("inside");
        assert!((got - want).abs() < 1e-12, "{got} vs {want}");
    }
}
