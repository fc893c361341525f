//! The BPM's binned profile of a line ([`crate::results::particle_run::band_profile`]: one value
//! per bin centre, bins edged at the centre line x_c) evaluated at any x of the line, so it can
//! be differenced with DIC at the DIC points.
//!
//! Each half is interpolated on its own (never across the crack): for x between two bin
//! centres x_k < x < x_k+1 of its side,
//!
//!   Δu(x) = Δu_k + (Δu_k+1 − Δu_k) (x − x_k) / (x_k+1 − x_k),
//!
//! and beyond the side's first or last centre the line through its two end centres is
//! extrapolated up to `reach` (one bin width: the points between x_c and the first centre, half
//! a bin away, and those past the last bin). Farther points, and sides with no bin, give None.
//! A side with one bin is constant within `reach`. A point on x_c takes the mean of both halves.
//! Both are exact for a field affine on each half — what the binning is exact for.

/// The bin centres of one line, split by side of x_c, each sorted by x.
pub struct LineProfile {
    minus: Vec<(f64, [f64; 2])>,
    plus: Vec<(f64, [f64; 2])>,
    xc: f64,
    reach: f64,
}

impl LineProfile {
    /// The profile of the bin centres `xy[i]`, values `du[i]`, i ∈ `idx`.
    pub fn new(xy: &[[f64; 2]], du: &[[f64; 2]], idx: &[usize], xc: f64, reach: f64) -> Self {
        let mut minus = Vec::new();
        let mut plus = Vec::new();
        for &i in idx {
            let p = (xy[i][0], du[i]);
            if p.0 < xc {
                minus.push(p);
            } else {
                plus.push(p);
            }
        }
        minus.sort_by(|a, b| a.0.total_cmp(&b.0));
        plus.sort_by(|a, b| a.0.total_cmp(&b.0));
        LineProfile {
            minus,
            plus,
            xc,
            reach,
        }
    }

    /// Δu at x (see the module docs).
    pub fn at(&self, x: f64) -> Option<[f64; 2]> {
        if x < self.xc {
            side_at(&self.minus, x, self.reach)
        } else if x > self.xc {
            side_at(&self.plus, x, self.reach)
        } else {
            let (m, p) = (
                side_at(&self.minus, x, self.reach)?,
                side_at(&self.plus, x, self.reach)?,
            );
            Some([0.5 * (m[0] + p[0]), 0.5 * (m[1] + p[1])])
        }
    }
}

/// Linear interpolation in `pts` (sorted by x), linear extrapolation up to `reach` beyond it.
fn side_at(pts: &[(f64, [f64; 2])], x: f64, reach: f64) -> Option<[f64; 2]> {
    let (first, last) = (pts.first()?, pts.last()?);
    if x < first.0 - reach || x > last.0 + reach {
        return None;
    }
    if pts.len() == 1 {
        return Some(first.1);
    }
    // The segment (k, k+1) that holds x, or the end segment for an extrapolation.
    let k = pts
        .windows(2)
        .position(|w| x <= w[1].0)
        .unwrap_or(pts.len() - 2);
    let (a, b) = (pts[k], pts[k + 1]);
    let t = (x - a.0) / (b.0 - a.0);
    Some([
        a.1[0] + t * (b.1[0] - a.1[0]),
        a.1[1] + t * (b.1[1] - a.1[1]),
    ])
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An affine field on each half, v = a + b x (different on each side), sampled at bin
    /// centres ±0.4, ±1.2, ±2.0: recovered exactly between centres, near x_c and within one
    /// bin past the ends; None farther out.
    #[test]
    fn affine_halves_are_exact() {
        let f = |x: f64| {
            if x < 0.0 {
                [1.0 + 0.5 * x, -2.0 * x]
            } else {
                [3.0 - 0.25 * x, 0.1 + x]
            }
        };
        let xs = [-2.0, -1.2, -0.4, 0.4, 1.2, 2.0];
        let xy: Vec<[f64; 2]> = xs.iter().map(|&x| [x, 5.0]).collect();
        let du: Vec<[f64; 2]> = xs.iter().map(|&x| f(x)).collect();
        let p = LineProfile::new(&xy, &du, &[0, 1, 2, 3, 4, 5], 0.0, 0.8);
        for x in [-2.7, -1.7, -0.1, 0.05, 0.9, 2.7] {
            let v = p.at(x).unwrap();
            let e = f(x);
            assert!(
                (v[0] - e[0]).abs() < 1e-12 && (v[1] - e[1]).abs() < 1e-12,
                "{x}"
            );
        }
        let v = p.at(0.0).unwrap();
        assert!((v[0] - 0.5 * (1.0 + 3.0)).abs() < 1e-12);
        assert!(p.at(-2.9).is_none() && p.at(2.81).is_none());
    }
}
