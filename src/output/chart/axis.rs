//! Axis ranges, ticks and tick labels.
//!
//! Range from the data: linear — the bounding box [lo, hi] of the drawable values widened by
//! 5 % of hi − lo on each side (a degenerate range becomes [v − ½, v + ½], no data [0, 1]);
//! log — the decades [10^⌊log₁₀ lo⌋, 10^⌈log₁₀ hi⌉] (at least one decade; no data 10⁻¹…10⁰).
//! A fixed range is taken as given (log: its decades).
//!
//! Ticks: linear — multiples of the "nice" step s = m·10^k, m ∈ {1, 2, 5, 10}, the smallest
//! s ≥ (hi − lo)/6; log — every decade, labelled `1e<k>`.

use super::{Axis, Scale};

/// An axis as drawn: values map to u ∈ [0, 1] along it.
#[derive(Clone, Copy, Debug)]
pub struct Mapped {
    scale: Scale,
    /// Range ends: values (linear) or decade exponents (log).
    lo: f64,
    hi: f64,
}

impl Mapped {
    /// The axis ranged by `values` (all the values its series put on it).
    pub fn new(axis: &Axis, values: impl Iterator<Item = f64>) -> Mapped {
        let (lo, hi) = match (axis.scale, axis.range) {
            (Scale::Linear, Some(r)) => r,
            (Scale::Log, Some((a, b))) => decades(a, b),
            (scale, None) => {
                let (lo, hi) = values
                    .filter(|&v| drawable(scale, v))
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), v| {
                        (l.min(v), h.max(v))
                    });
                match scale {
                    Scale::Linear => padded(lo, hi),
                    Scale::Log if lo.is_finite() => decades(lo, hi),
                    Scale::Log => (-1.0, 0.0),
                }
            }
        };
        Mapped {
            scale: axis.scale,
            lo,
            hi,
        }
    }

    /// Where `v` lies along the axis (0 at the low end, 1 at the high end); None if it cannot
    /// be drawn on this axis.
    pub fn unit(&self, v: f64) -> Option<f64> {
        if !drawable(self.scale, v) {
            return None;
        }
        let t = match self.scale {
            Scale::Linear => v,
            Scale::Log => v.log10(),
        };
        Some((t - self.lo) / (self.hi - self.lo))
    }

    /// Tick positions (u ∈ [0, 1]) and their labels.
    pub fn ticks(&self) -> Vec<(f64, String)> {
        let span = self.hi - self.lo;
        match self.scale {
            Scale::Linear => nice_ticks(self.lo, self.hi)
                .into_iter()
                .map(|t| ((t - self.lo) / span, tick_label(t)))
                .collect(),
            Scale::Log => (self.lo as i32..=self.hi as i32)
                .map(|d| ((d as f64 - self.lo) / span, format!("1e{d}")))
                .collect(),
        }
    }
}

fn drawable(scale: Scale, v: f64) -> bool {
    v.is_finite() && (scale == Scale::Linear || v > 0.0)
}

/// [lo, hi] widened by 5 % per side; a degenerate or empty range becomes a unit interval.
fn padded(lo: f64, hi: f64) -> (f64, f64) {
    if !(lo.is_finite() && hi.is_finite()) {
        return (0.0, 1.0);
    }
    if hi - lo <= 1e-12 * (lo.abs() + hi.abs()).max(1e-300) {
        return (lo - 0.5, hi + 0.5);
    }
    let pad = 0.05 * (hi - lo);
    (lo - pad, hi + pad)
}

/// Decade exponents (⌊log₁₀ lo⌋, ⌈log₁₀ hi⌉), at least one decade apart.
fn decades(lo: f64, hi: f64) -> (f64, f64) {
    let (a, b) = (lo.log10().floor(), hi.log10().ceil());
    (a, if b > a { b } else { a + 1.0 })
}

/// Multiples of the nice step inside [lo, hi].
fn nice_ticks(lo: f64, hi: f64) -> Vec<f64> {
    let raw = (hi - lo).max(1e-300) / 6.0;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0]
        .iter()
        .map(|m| m * mag)
        .find(|s| *s >= raw)
        .unwrap_or(10.0 * mag);
    let mut t = (lo / step).ceil() * step;
    let mut out = Vec::new();
    while t <= hi + 1e-9 * step {
        out.push(if t.abs() < 1e-12 * step { 0.0 } else { t });
        t += step;
    }
    out
}

/// `0`, `0.05`, `1500`; outside [0.01, 10⁴) in exponent form `2.5e-3`.
fn tick_label(t: f64) -> String {
    if t == 0.0 {
        "0".into()
    } else if t.abs() >= 1e-2 && t.abs() < 1e4 {
        format!("{}", (t * 1e6).round() / 1e6)
    } else {
        format!("{t:.1e}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// TEST GOAL: nice steps {1, 2, 5}·10^k, padded data ranges and decade ranges.
    #[test]
    fn ranges_and_ticks() {
        let labels = |t: Vec<f64>| t.into_iter().map(tick_label).collect::<Vec<_>>();
        assert_eq!(
            labels(nice_ticks(0.0, 1.0)),
            ["0", "0.2", "0.4", "0.6", "0.8", "1"]
        );
        assert_eq!(
            labels(nice_ticks(-3.0, 3.0)),
            ["-3", "-2", "-1", "0", "1", "2", "3"]
        );
        assert_eq!(padded(0.0, 10.0), (-0.5, 10.5));
        assert_eq!(padded(2.0, 2.0), (1.5, 2.5));
        assert_eq!(decades(0.003, 0.02), (-3.0, -1.0));
        assert_eq!(decades(1.0, 1.0), (0.0, 1.0));
        let log = Mapped::new(&Axis::log("t"), [0.1, 10.0, -1.0, f64::NAN].into_iter());
        assert_eq!(log.unit(1.0), Some(0.5));
        assert_eq!(log.unit(0.0), None);
        let labels: Vec<String> = log.ticks().into_iter().map(|t| t.1).collect();
        assert_eq!(labels, ["1e-1", "1e0", "1e1"]);
        assert_eq!(tick_label(1500.0), "1500");
        assert_eq!(tick_label(0.0025), "2.5e-3");
    }
}
