//! Linear softening: the envelope falls on a straight line from (δ_0, f_t) to (δ_c, 0),
//! δ_0 = f_t/K_n, δ_c = 2 G_F / f_t. The intrinsic curve is the triangle (0,0)–(δ_0, f_t)–(δ_c, 0)
//! whose area ½ f_t δ_c is G_F exactly, whatever the penalty. Requires δ_c > δ_0, i.e.
//! K_n > f_t² / (2 G_F).

use super::common::{penalty_too_soft, positive, DamageLaw, Envelope};
use super::params::{softening_law_params, SofteningParams};

/// The linear envelope σ(κ) = f_t (δ_c − κ)/(δ_c − δ_0).
#[derive(Clone, Debug, PartialEq)]
pub struct LinearSoftening {
    strength: f64,
    fracture_energy: f64,
    penalty: f64,
    onset: f64,
    critical_opening: f64,
}

impl LinearSoftening {
    /// f_t (MPa), G_F (N/mm), K_n (MPa/mm).
    pub fn new(strength: f64, fracture_energy: f64, penalty: f64) -> Result<Self, String> {
        let ft = positive("linear law: tensile strength f_t", strength)?;
        let gf = positive("linear law: fracture energy G_F", fracture_energy)?;
        let kn = positive("linear law: penalty stiffness K_n", penalty)?;
        let onset = ft / kn;
        let critical_opening = 2.0 * gf / ft;
        if critical_opening <= onset {
            return Err(penalty_too_soft("linear", kn, ft * ft / (2.0 * gf)));
        }
        Ok(LinearSoftening {
            strength: ft,
            fracture_energy: gf,
            penalty: kn,
            onset,
            critical_opening,
        })
    }
}

impl Envelope for LinearSoftening {
    fn strength(&self) -> f64 {
        self.strength
    }
    fn penalty(&self) -> f64 {
        self.penalty
    }
    fn onset(&self) -> f64 {
        self.onset
    }
    fn stress(&self, kappa: f64) -> f64 {
        let (d0, dc) = (self.onset, self.critical_opening);
        if kappa >= dc {
            0.0
        } else {
            self.strength * (dc - kappa) / (dc - d0)
        }
    }
    fn slope(&self, kappa: f64) -> f64 {
        if kappa >= self.critical_opening {
            0.0
        } else {
            -self.strength / (self.critical_opening - self.onset)
        }
    }
    fn softening_work(&self, kappa: f64) -> f64 {
        // Trapezoid between (δ_0, f_t) and (κ, σ(κ)); the full triangle beyond δ_c.
        let k = kappa.min(self.critical_opening);
        0.5 * (self.strength + self.stress(k)) * (k - self.onset)
    }
    fn critical_opening(&self) -> f64 {
        self.critical_opening
    }
    fn fracture_energy(&self) -> f64 {
        self.fracture_energy
    }
}

/// Linear-softening cohesive law.
pub type LinearLaw = DamageLaw<LinearSoftening>;

impl DamageLaw<LinearSoftening> {
    /// Mode-I defaults: K_s = K_n, β = 1, μ = 0 (change with `with_mixed_mode`).
    pub fn new(strength: f64, fracture_energy: f64, penalty: f64) -> Result<Self, String> {
        let envelope = LinearSoftening::new(strength, fracture_energy, penalty)?;
        DamageLaw::from_envelope(envelope, None, 1.0, 0.0)
    }
}

softening_law_params! {
    /// Scene parameters of `type = "linear"`.
    pub struct LinearParams {}
}

impl SofteningParams for LinearParams {
    type Envelope = LinearSoftening;
    fn envelope(&self, penalty: f64) -> Result<LinearSoftening, String> {
        LinearSoftening::new(self.ft.value(), self.gf.value(), penalty)
    }
}
