//! The peak between steps: the vertex of the parabola through the three highest consecutive
//! rows of a load–CMOD curve (the peak row and its two neighbours), load as a function of the
//! path parameter CMOD. A run's peak step lies up to half a step from the curve's maximum; the
//! vertex is second-order closer where the curve is smooth.
//!
//! With the rows (x_{k−1}, P_{k−1}), (x_k, P_k), (x_{k+1}, P_{k+1}) (x = CMOD, P = |load|,
//! k the peak row), the Lagrange parabola through the three points, written about x_k, is
//!
//! ```text
//! P(x) = P_k + b (x − x_k) + a (x − x_k)²,
//! d₋ = (P_k − P_{k−1}) / (x_k − x_{k−1}),   d₊ = (P_{k+1} − P_k) / (x_{k+1} − x_k),
//! a  = (d₊ − d₋) / (x_{k+1} − x_{k−1})                  (the second divided difference, ½ P''),
//! b  = P'(x_k) = (d₋ (x_{k+1} − x_k) + d₊ (x_k − x_{k−1})) / (x_{k+1} − x_{k−1}),
//! ```
//!
//! and its vertex (P'(x*) = 0) is
//!
//! ```text
//! x* = x_k − b / (2a),   P* = P(x*) = P_k − b² / (4a).
//! ```
//!
//! With a < 0 (the parabola opens downward) P* ≥ P_k, and with P_k ≥ P_{k±1} the vertex lies
//! in [x_{k−1}, x_{k+1}]. The step peak is kept instead (and the reason said) where the vertex
//! is not the curve's maximum between the steps: the peak is the first or the last row (one
//! neighbour is missing), a CMOD is missing, the three CMODs are not strictly increasing (a
//! snap-back: load is no function of CMOD there), or a ≥ 0 (the parabola opens upward or is a
//! line).

use serde::{Serialize, Serializer};

/// How the peak between steps was found.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum PeakMethod {
    /// The vertex of the parabola through the peak row and its neighbours.
    Parabola,
    /// The peak row itself, for the reason given.
    Step(StepReason),
}

/// Why the step peak stands for the peak between steps.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum StepReason {
    /// The peak is the first row: no row before it.
    FirstRow,
    /// The peak is the last row: no row after it.
    LastRow,
    /// A CMOD of the three rows is missing (not finite).
    NoCmod,
    /// x_{k−1} < x_k < x_{k+1} does not hold: the curve snaps back at the peak.
    SnapBack,
    /// The parabola opens upward or is a line (a ≥ 0): it has no maximum.
    OpensUpward,
}

impl StepReason {
    fn says(self) -> &'static str {
        match self {
            StepReason::FirstRow => "the peak is the first row",
            StepReason::LastRow => "the peak is the last row",
            StepReason::NoCmod => "no CMOD at the peak or a neighbour",
            StepReason::SnapBack => {
                "the CMODs of the peak and its neighbours are not strictly increasing (snap-back)"
            }
            StepReason::OpensUpward => {
                "the parabola through the peak and its neighbours does not open downward"
            }
        }
    }
}

impl std::fmt::Display for PeakMethod {
    /// `parabola`, or `step: <reason>`.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            PeakMethod::Parabola => f.write_str("parabola"),
            PeakMethod::Step(why) => write!(f, "step: {}", why.says()),
        }
    }
}

impl Serialize for PeakMethod {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_str(self)
    }
}

/// The peak between steps (`summary.json`'s `peak.interpolated`): CMOD (None where the run
/// records none), load and how they were found.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct PeakBetweenSteps {
    pub cmod_mm: Option<f64>,
    #[serde(rename = "load_N")]
    pub load_n: f64,
    pub method: PeakMethod,
}

/// The peak between steps of the rows `(cmod, |load|)` whose `peak`-th row is the step peak
/// (the row of the largest |load|); None when `peak` is not a row. A missing CMOD is NaN.
pub fn peak_between_steps(rows: &[(f64, f64)], peak: usize) -> Option<PeakBetweenSteps> {
    let &(xk, pk) = rows.get(peak)?;
    let step = |why| PeakBetweenSteps {
        cmod_mm: xk.is_finite().then_some(xk),
        load_n: pk,
        method: PeakMethod::Step(why),
    };
    if peak == 0 {
        return Some(step(StepReason::FirstRow));
    }
    let Some(&(x2, p2)) = rows.get(peak + 1) else {
        return Some(step(StepReason::LastRow));
    };
    let (x0, p0) = rows[peak - 1];
    if !(x0.is_finite() && xk.is_finite() && x2.is_finite()) {
        return Some(step(StepReason::NoCmod));
    }
    if !(x0 < xk && xk < x2) {
        return Some(step(StepReason::SnapBack));
    }
    let (h0, h2) = (xk - x0, x2 - xk);
    let (d0, d2) = ((pk - p0) / h0, (p2 - pk) / h2);
    let a = (d2 - d0) / (h0 + h2);
    // (a NaN load gives a NaN a: no maximum either)
    if a >= 0.0 || a.is_nan() {
        return Some(step(StepReason::OpensUpward));
    }
    let b = (d0 * h2 + d2 * h0) / (h0 + h2);
    Some(PeakBetweenSteps {
        cmod_mm: Some(xk - b / (2.0 * a)),
        load_n: pk - b * b / (4.0 * a),
        method: PeakMethod::Parabola,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// P(x) = 3 − 2 (x − 0.37)²: vertex (0.37, 3).
    fn parabola(x: f64) -> f64 {
        3.0 - 2.0 * (x - 0.37) * (x - 0.37)
    }

    #[test]
    fn an_exact_parabola_sampled_unevenly_gives_its_vertex() {
        let xs = [0.0, 0.1, 0.33, 0.8, 0.9];
        let rows: Vec<(f64, f64)> = xs.iter().map(|&x| (x, parabola(x))).collect();
        // Row 2 (x = 0.33) is the highest; its neighbours are 0.23 and 0.47 away.
        let p = peak_between_steps(&rows, 2).unwrap();
        assert_eq!(p.method, PeakMethod::Parabola);
        assert!((p.cmod_mm.unwrap() - 0.37).abs() < 1e-12, "{p:?}");
        assert!((p.load_n - 3.0).abs() < 1e-12, "{p:?}");
        assert_eq!(p.method.to_string(), "parabola");
    }

    #[test]
    fn a_vertex_right_of_the_peak_row_and_at_scale() {
        // A 0.5 µm step near a CMOD of 0.03 mm and a 1500 N peak: P = 1500 − 4e6 (x − x*)².
        let xv = 0.030_217_3;
        let f = |x: f64| 1500.0 - 4e6 * (x - xv) * (x - xv);
        let rows: Vec<(f64, f64)> = [0.0295, 0.030, 0.0305, 0.0312]
            .iter()
            .map(|&x| (x, f(x)))
            .collect();
        let p = peak_between_steps(&rows, 1).unwrap();
        assert!(
            (p.cmod_mm.unwrap() - xv).abs() < 1e-12 * xv.max(1.0),
            "{p:?}"
        );
        assert!((p.load_n - 1500.0).abs() < 1e-9, "{p:?}");
    }

    #[test]
    fn the_step_peak_stands_where_the_parabola_cannot() {
        let rows = [(0.0, 1.0), (0.1, 2.0), (0.2, 1.5)];
        let step = |rows: &[(f64, f64)], k: usize| peak_between_steps(rows, k).unwrap().method;
        assert_eq!(step(&rows, 0), PeakMethod::Step(StepReason::FirstRow));
        assert_eq!(step(&rows, 2), PeakMethod::Step(StepReason::LastRow));
        assert!(peak_between_steps(&rows, 3).is_none());
        assert!(peak_between_steps(&[], 0).is_none());
        // Snap-back: the CMOD falls after the peak row, or stands still.
        for x2 in [0.05, 0.1] {
            let back = [(0.0, 1.0), (0.1, 2.0), (x2, 1.5)];
            assert_eq!(step(&back, 1), PeakMethod::Step(StepReason::SnapBack));
        }
        // A kink upward (the peak row lower than the line through its neighbours): a > 0;
        // three collinear rows: a = 0.
        let up = [(0.0, 1.0), (0.1, 1.05), (0.2, 1.2)];
        assert_eq!(step(&up, 1), PeakMethod::Step(StepReason::OpensUpward));
        let line = [(0.0, 1.0), (0.1, 2.0), (0.2, 3.0)];
        assert_eq!(step(&line, 1), PeakMethod::Step(StepReason::OpensUpward));
        let no_cmod = [(f64::NAN, 1.0), (f64::NAN, 2.0), (f64::NAN, 1.5)];
        let p = peak_between_steps(&no_cmod, 1).unwrap();
        assert_eq!(p.method, PeakMethod::Step(StepReason::NoCmod));
        assert_eq!((p.cmod_mm, p.load_n), (None, 2.0));
        // The fall-back is the step peak itself.
        let p = peak_between_steps(&rows, 2).unwrap();
        assert_eq!((p.cmod_mm, p.load_n), (Some(0.2), 1.5));
        assert_eq!(p.method.to_string(), "step: the peak is the last row");
    }
}
