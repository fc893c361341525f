//! The uncertainty of fitted parameters from the Jacobian and the noise.
//!
//! With residuals weighed by their noise, r_i = (model_i − measured_i)/σ_i, independent and
//! Gaussian, the least-squares estimate x̂ has the covariance C = (JᵀJ)⁻¹ to first order
//! (J_ij = ∂r_i/∂x_j at x̂; e.g. Press et al., Numerical Recipes, § 15.6). The parameters are
//! logarithms (x = ln f_t, ln G_F, ln E), so √C_jj is the relative standard error of
//! parameter j, and ρ_jk = C_jk / √(C_jj C_kk) the correlation of two of them. χ² = Σ r² at x̂
//! against its expectation m − n (m residuals, n parameters) says whether the stated noise
//! explains the misfit: χ²/(m − n) ≫ 1 means a model error or noise larger than stated, and
//! then the errors are too small by about √(χ²/(m − n)) (reported as `scaled`).
//!
//! Whether the data tell the parameters apart: |ρ| ≥ [`INDISTINGUISHABLE`] means the fit
//! determines only a combination of the two.

use nalgebra::DMatrix;
use serde::Serialize;

/// |ρ| at and above which two parameters are reported as not told apart by the data.
pub const INDISTINGUISHABLE: f64 = 0.95;

#[derive(Clone, Debug, Serialize)]
pub struct Uncertainty {
    /// The fitted parameters, in the order of x.
    pub parameters: Vec<String>,
    /// √C_jj: the relative standard error of each parameter (from the stated noise).
    pub relative_standard_error: Vec<f64>,
    /// The same, scaled by √(χ²/(m − n)) where that exceeds 1.
    pub relative_standard_error_scaled: Vec<f64>,
    pub correlation: Vec<Vec<f64>>,
    pub chi_square: f64,
    pub degrees_of_freedom: usize,
    pub reduced_chi_square: f64,
    /// What the data can and cannot tell apart.
    pub notes: Vec<String>,
}

/// The uncertainty of x̂ from the Jacobian `jac` (m rows of n) and the residual at x̂. `None`
/// if JᵀJ is singular (a parameter the data do not see at all: named in the error text).
pub fn from_jacobian(
    parameters: Vec<String>,
    jac: &[Vec<f64>],
    residual: &[f64],
) -> Result<Uncertainty, String> {
    let (m, n) = (jac.len(), parameters.len());
    let j = DMatrix::from_fn(m, n, |i, k| jac[i][k]);
    let jtj = j.transpose() * &j;
    for k in 0..n {
        if jtj[(k, k)].is_nan() || jtj[(k, k)] <= 0.0 {
            return Err(format!(
                "the residuals do not depend on {}: the data cannot determine it",
                parameters[k]
            ));
        }
    }
    let cov = jtj.clone().try_inverse().ok_or_else(|| {
        format!(
            "JᵀJ is singular: the data cannot tell {} apart",
            parameters.join(", ")
        )
    })?;
    let chi_square: f64 = residual.iter().map(|r| r * r).sum();
    let dof = m.saturating_sub(n);
    let reduced = chi_square / dof.max(1) as f64;
    let se: Vec<f64> = (0..n).map(|k| cov[(k, k)].max(0.0).sqrt()).collect();
    let correlation: Vec<Vec<f64>> = (0..n)
        .map(|a| (0..n).map(|b| cov[(a, b)] / (se[a] * se[b])).collect())
        .collect();
    let mut notes = Vec::new();
    for a in 0..n {
        for b in a + 1..n {
            let rho = correlation[a][b];
            if rho.abs() >= INDISTINGUISHABLE {
                notes.push(format!(
                    "{} and {} are correlated at ρ = {rho:.3}: the data determine a combination \
                     of the two, not each (fix one, or add a target that separates them)",
                    parameters[a], parameters[b]
                ));
            }
        }
    }
    if reduced > 4.0 {
        notes.push(format!(
            "χ²/(m − n) = {reduced:.2}: the misfit is larger than the stated noise explains \
             (a model error, or noise larger than stated); the scaled errors allow for it"
        ));
    }
    let scale = reduced.max(1.0).sqrt();
    Ok(Uncertainty {
        parameters,
        relative_standard_error_scaled: se.iter().map(|s| s * scale).collect(),
        relative_standard_error: se,
        correlation,
        chi_square,
        degrees_of_freedom: dof,
        reduced_chi_square: reduced,
        notes,
    })
}

/// Serialize an uncertainty, or `{"unavailable": reason}` where there is none.
pub fn serialize_or_reason<S: serde::Serializer>(
    u: &Result<Uncertainty, String>,
    s: S,
) -> Result<S::Ok, S::Error> {
    match u {
        Ok(u) => u.serialize(s),
        Err(why) => serde_json::json!({ "unavailable": why }).serialize(s),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn straight_line_fit_errors_match_the_closed_form() {
        // r_i = (a + b t_i − y_i)/σ with σ = 1: C = (AᵀA)⁻¹, A = [1, t_i]. For t = 0, 1, 2, 3:
        // AᵀA = [[4, 6], [6, 14]], det = 20, C = [[14, −6], [−6, 4]]/20.
        let t = [0.0, 1.0, 2.0, 3.0];
        let jac: Vec<Vec<f64>> = t.iter().map(|&t| vec![1.0, t]).collect();
        let r = [0.5, -0.5, -0.5, 0.5];
        let u = from_jacobian(vec!["a".into(), "b".into()], &jac, &r).unwrap();
        assert!((u.relative_standard_error[0] - (14.0f64 / 20.0).sqrt()).abs() < 1e-12);
        assert!((u.relative_standard_error[1] - (4.0f64 / 20.0).sqrt()).abs() < 1e-12);
        let rho = -6.0 / (14.0f64 * 4.0).sqrt();
        assert!((u.correlation[0][1] - rho).abs() < 1e-12);
        assert_eq!(u.degrees_of_freedom, 2);
        assert!((u.chi_square - 1.0).abs() < 1e-12);
        assert!(u.notes.is_empty(), "{:?}", u.notes);
    }

    #[test]
    fn collinear_columns_are_reported() {
        let jac: Vec<Vec<f64>> = (0..5)
            .map(|i| vec![i as f64, 2.0 * i as f64 + 1e-3 * (i * i) as f64])
            .collect();
        let u = from_jacobian(vec!["f_t".into(), "G_F".into()], &jac, &[0.0; 5]).unwrap();
        assert!(
            u.notes[0].contains("f_t and G_F are correlated"),
            "{:?}",
            u.notes
        );
        let zero: Vec<Vec<f64>> = (0..5).map(|i| vec![i as f64, 0.0]).collect();
        let e = from_jacobian(vec!["f_t".into(), "E".into()], &zero, &[0.0; 5]).unwrap_err();
        assert!(e.contains("do not depend on E"), "{e}");
    }
}
