//! The verdict of one system: is there a cohesionless (traction-free) crack at peak, and how
//! sure is it.
//!
//! * A measured system (DIC, and the BPM read like DIC from its binned disks): the opening δ at
//!   the peak on the lowest line (nearest the notch tip, where the crack opens most), with its
//!   standard error s, against the critical opening δ_c of a law:
//!
//!     z = (δ − δ_c) / s,
//!
//!   the distance of δ past δ_c in standard errors. The crack is cohesionless at that line if
//!   δ ≥ δ_c (the rule of the line class `cohesionless`); the verdict is *sure* if |z| ≥
//!   [`Z_SURE`] (under Gaussian errors, a one-sided level of 0.13 %), *undecided* otherwise.
//!   With s = 0 (an exact opening: noise-free data; s ≤ 10⁻⁹ |δ| counts as rounding) z is not
//!   formed and the verdict is exact.
//! * A model's own state (FE, and the BPM's broken bonds): `summary.json`'s `peak`, whether a
//!   traction-free length exists at the peak step — exact, no uncertainty.

use serde::Serialize;

/// |z| from which a verdict from a measured opening is sure.
pub const Z_SURE: f64 = 3.0;

/// One system's answer at peak.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Verdict {
    /// A cohesionless (traction-free) crack at peak.
    pub cohesionless: bool,
    /// "opening at the lowest line against δ_c" or "model state at the peak step".
    pub basis: &'static str,
    /// The lowest line (mm) and the opening δ there (mm) with its standard error s (mm; 0 for
    /// a model's exact opening).
    pub line_y_mm: Option<f64>,
    pub opening_mm: Option<f64>,
    pub std_error_mm: Option<f64>,
    /// δ_c the opening is judged against (mm).
    pub critical_opening_mm: f64,
    /// z = (δ − δ_c)/s (None: s = 0, or no opening).
    pub z: Option<f64>,
    /// |z| ≥ Z_SURE, or an exact basis.
    pub sure: bool,
    pub wording: String,
}

/// The verdict of a measured opening δ ± s at line y against δ_c (see the module docs);
/// `what` names the system and the law in the wording, `lower_bound` says δ is the jump of an
/// increment (a lower bound of the opening at peak).
pub fn from_opening(
    what: &str,
    y: f64,
    opening: f64,
    std_error: f64,
    delta_c: f64,
    lower_bound: bool,
) -> Verdict {
    let cohesionless = opening >= delta_c;
    // An error at the level of rounding (noise-free data) is no error: the opening is exact.
    let z = (std_error > 1e-9 * opening.abs()).then(|| (opening - delta_c) / std_error);
    let sure = z.is_none_or(|z| z.abs() >= Z_SURE);
    let um = |v: f64| format!("{:.2} µm", 1e3 * v);
    let state = if cohesionless {
        "a cohesionless crack at peak"
    } else {
        "no cohesionless crack at peak"
    };
    let evidence = match z {
        None => format!(
            "the opening at y = {y} mm is {} (exact), δ_c = {}",
            um(opening),
            um(delta_c)
        ),
        Some(z) => format!(
            "the opening at y = {y} mm is {} ± {}, δ_c = {}: z = (δ − δ_c)/s = {z:.2}",
            um(opening),
            um(std_error),
            um(delta_c)
        ),
    };
    let mut wording = if sure {
        format!("{what}: {state} — {evidence}")
    } else {
        format!(
            "{what}: undecided, {state} by the point estimate but within {Z_SURE} standard errors of δ_c — {evidence}"
        )
    };
    if lower_bound {
        wording.push_str(
            " (δ is the jump of the increment, a lower bound of the opening at peak: \
             `no` is not conclusive)",
        );
    }
    Verdict {
        cohesionless,
        basis: "opening at the lowest line against δ_c",
        line_y_mm: Some(y),
        opening_mm: Some(opening),
        std_error_mm: Some(std_error),
        critical_opening_mm: delta_c,
        z: z.filter(|z| z.is_finite()),
        // A lower bound below δ_c cannot rule a crack out.
        sure: sure && (cohesionless || !lower_bound),
        wording,
    }
}

/// The verdict of an opening δ at line y whose standard error cannot be estimated (fewer than
/// three points on a side of the crack within the jump band): the point estimate's answer,
/// never sure.
pub fn not_estimable(what: &str, y: f64, opening: f64, delta_c: f64) -> Verdict {
    let cohesionless = opening >= delta_c;
    Verdict {
        cohesionless,
        basis: "opening at the lowest line against δ_c",
        line_y_mm: Some(y),
        opening_mm: Some(opening),
        std_error_mm: None,
        critical_opening_mm: delta_c,
        z: None,
        sure: false,
        wording: format!(
            "{what}: undecided — the opening at y = {y} mm is {:.2} µm against δ_c = {:.2} µm, \
             but its standard error cannot be estimated (fewer than 3 points on a side of the \
             crack within the jump band: widen --jump-band)",
            1e3 * opening,
            1e3 * delta_c
        ),
    }
}

/// A model's exact verdict from its crack state at the peak step (`summary.json` `peak`):
/// a traction-free length ℓ_free > 0 is a cohesionless crack. The opening at the lowest line
/// (exact, s = 0) is reported beside it.
pub fn from_model_state(
    what: &str,
    traction_free_mm: f64,
    process_zone_mm: f64,
    lowest: Option<(f64, f64)>,
    delta_c: f64,
) -> Verdict {
    let cohesionless = traction_free_mm > 0.0;
    let mut wording = format!(
        "{what}: {} — at the peak step the traction-free length is {traction_free_mm:.3} mm \
         and the process zone {process_zone_mm:.3} mm (exact model state)",
        if cohesionless {
            "a cohesionless crack at peak"
        } else {
            "no cohesionless crack at peak"
        }
    );
    if let Some((y, d)) = lowest {
        wording.push_str(&format!(
            "; the opening at y = {y} mm is {:.2} µm, δ_c = {:.2} µm",
            1e3 * d,
            1e3 * delta_c
        ));
    }
    Verdict {
        cohesionless,
        basis: "model state at the peak step",
        line_y_mm: lowest.map(|l| l.0),
        opening_mm: lowest.map(|l| l.1),
        std_error_mm: lowest.map(|_| 0.0),
        critical_opening_mm: delta_c,
        z: None,
        sure: true,
        wording,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// δ = δ_c + 5 s: cohesionless, z = 5, sure.
    #[test]
    fn five_standard_errors_past_the_critical_opening_is_a_sure_crack() {
        let (dc, s) = (0.05, 0.002);
        let v = from_opening("DIC", 3.9, dc + 5.0 * s, s, dc, false);
        assert!(v.cohesionless && v.sure);
        assert!((v.z.unwrap() - 5.0).abs() < 1e-12, "{:?}", v.z);
        assert!(v.wording.contains("a cohesionless crack"), "{}", v.wording);
    }

    /// δ = δ_c − 4 s: no crack, z = −4, sure; δ = δ_c + s: cohesionless by the point estimate
    /// but undecided.
    #[test]
    fn below_or_near_the_critical_opening() {
        let (dc, s) = (0.05, 0.002);
        let v = from_opening("DIC", 3.9, dc - 4.0 * s, s, dc, false);
        assert!(!v.cohesionless && v.sure);
        assert!((v.z.unwrap() + 4.0).abs() < 1e-12);
        let v = from_opening("DIC", 3.9, dc + s, s, dc, false);
        assert!(v.cohesionless && !v.sure);
        assert!((v.z.unwrap() - 1.0).abs() < 1e-12);
        assert!(v.wording.contains("undecided"), "{}", v.wording);
    }

    /// An exact opening (s = 0) has no z and is sure; a lower bound below δ_c is not.
    #[test]
    fn exact_openings_and_lower_bounds() {
        let v = from_opening("BPM", 3.9, 0.06, 0.0, 0.05, false);
        assert!(v.cohesionless && v.sure && v.z.is_none());
        let v = from_opening("DIC", 3.9, 0.01, 0.001, 0.05, true);
        assert!(!v.cohesionless && !v.sure, "{v:?}");
        let v = from_opening("DIC", 3.9, 0.07, 0.001, 0.05, true);
        assert!(v.cohesionless && v.sure);
    }

    /// Too few points for a standard error: the point estimate, never sure.
    #[test]
    fn an_opening_without_an_error_is_undecided() {
        let v = not_estimable("DIC", 3.9, 0.07, 0.05);
        assert!(v.cohesionless && !v.sure && v.z.is_none() && v.std_error_mm.is_none());
    }

    /// The model state: a positive traction-free length is a crack.
    #[test]
    fn model_state() {
        let v = from_model_state("FE", 1.5, 20.0, Some((3.9, 0.06)), 0.05);
        assert!(v.cohesionless && v.sure && v.z.is_none());
        assert_eq!(v.std_error_mm, Some(0.0));
        let v = from_model_state("FE", 0.0, 20.0, None, 0.05);
        assert!(!v.cohesionless);
    }
}
