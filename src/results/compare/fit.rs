//! The fits of `fpz compare` (see the module docs of [`super`]): the rigid-body motion of a
//! difference field, the straight-line fits either side of the centre line that give the
//! measured jump and its standard error, and the class of a line from its opening.

use nalgebra::{Matrix3, Vector3};

use crate::error::{Error, Result};

/// The fitted rigid-body motion t + ω × x.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct Rigid {
    pub tx_mm: f64,
    pub ty_mm: f64,
    pub omega_rad: f64,
}

impl Rigid {
    pub fn at(&self, p: [f64; 2]) -> [f64; 2] {
        [
            self.tx_mm - self.omega_rad * p[1],
            self.ty_mm + self.omega_rad * p[0],
        ]
    }
}

/// Least-squares rigid motion of the vectors `d` at the points `x`:
/// normal equations Σ Aᵢᵀ Aᵢ p = Σ Aᵢᵀ dᵢ with Aᵢ = [[1, 0, −y], [0, 1, x]], p = (t_x, t_y, ω).
pub fn fit_rigid(x: &[[f64; 2]], d: &[[f64; 2]]) -> Result<Rigid> {
    let mut n = Matrix3::<f64>::zeros();
    let mut r = Vector3::<f64>::zeros();
    for (p, v) in x.iter().zip(d) {
        let ax = Vector3::new(1.0, 0.0, -p[1]);
        let ay = Vector3::new(0.0, 1.0, p[0]);
        n += ax * ax.transpose() + ay * ay.transpose();
        r += ax * v[0] + ay * v[1];
    }
    let sol = n.lu().solve(&r).filter(|s| s.iter().all(|v| v.is_finite()));
    let Some(s) = sol.filter(|_| x.len() >= 2) else {
        return Err(Error::input(
            "--rigid: too few distinct measured points to fit a rigid motion",
        ));
    };
    Ok(Rigid {
        tx_mm: s[0],
        ty_mm: s[1],
        omega_rad: s[2],
    })
}

/// A straight-line fit v ≈ α + β s and the standard error of α.
fn line_fit(s: &[f64], v: &[f64]) -> Option<(f64, f64, f64)> {
    let n = s.len();
    if n == 0 {
        return None;
    }
    let ms = s.iter().sum::<f64>() / n as f64;
    let mv = v.iter().sum::<f64>() / n as f64;
    let sss: f64 = s.iter().map(|a| (a - ms).powi(2)).sum();
    if n < 2 || sss <= 1e-24 * (1.0 + ms * ms) {
        let var = if n > 1 {
            v.iter().map(|a| (a - mv).powi(2)).sum::<f64>() / (n - 1) as f64
        } else {
            0.0
        };
        return Some((mv, 0.0, (var / n as f64).sqrt()));
    }
    let beta = s
        .iter()
        .zip(v)
        .map(|(a, b)| (a - ms) * (b - mv))
        .sum::<f64>()
        / sss;
    let alpha = mv - beta * ms;
    let se = if n > 2 {
        let res: f64 = s
            .iter()
            .zip(v)
            .map(|(a, b)| (b - alpha - beta * a).powi(2))
            .sum();
        let sigma2 = res / (n - 2) as f64;
        (sigma2 * (1.0 / n as f64 + ms * ms / sss)).sqrt()
    } else {
        0.0
    };
    Some((alpha, beta, se))
}

/// The measured jump of `v` across x = xc: (jump by line fits, its standard error, jump of the
/// means), from the points with 0 < |x − xc| ≤ band.
pub fn measured_jump(xs: &[f64], v: &[f64], xc: f64, band: f64) -> Option<(f64, f64, f64)> {
    let side = |right: bool| -> (Vec<f64>, Vec<f64>) {
        xs.iter()
            .zip(v)
            .filter(|(x, _)| {
                let d = *x - xc;
                d.abs() <= band && d != 0.0 && (d > 0.0) == right
            })
            .map(|(x, v)| (x - xc, *v))
            .unzip()
    };
    let (sl, vl) = side(false);
    let (sr, vr) = side(true);
    let (al, _, el) = line_fit(&sl, &vl)?;
    let (ar, _, er) = line_fit(&sr, &vr)?;
    let mean = |a: &[f64]| a.iter().sum::<f64>() / a.len() as f64;
    Some((ar - al, (el * el + er * er).sqrt(), mean(&vr) - mean(&vl)))
}

/// The class of a line from its opening δ (see the module docs).
pub fn classify(opening: f64, delta_0: f64, delta_c: f64, noise: f64) -> &'static str {
    if opening <= delta_0.max(noise) {
        "elastic"
    } else if opening < delta_c {
        "softening"
    } else {
        "cohesionless"
    }
}
