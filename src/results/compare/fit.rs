//! The fits of `fpz compare` (see the module docs of [`super`]): the rigid-body motion of a
//! difference field and the class of a line from its opening (the measured jump is
//! [`super::jump`]).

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
