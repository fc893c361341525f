//! Exponential softening: σ(κ) = f_t exp(−f_t (κ − δ_0) / G_s) for κ ≥ δ_0, with
//! G_s = G_F − ½ f_t δ_0 the area under the envelope, so that the total area of the intrinsic
//! curve (ramp ½ f_t δ_0 + envelope G_s) is G_F exactly. Requires G_s > 0, i.e.
//! K_n > f_t² / (2 G_F).
//!
//! The traction never vanishes exactly. The law keeps the exact exponential everywhere
//! (no truncation, so D(κ) → G_F as κ → ∞ and the tangent stays smooth); a point counts as
//! fully damaged (state `TractionFree`, Coulomb friction in contact) once σ(κ) ≤ 1e-3 f_t,
//! i.e. κ ≥ δ_c = δ_0 + G_s ln(1000) / f_t, which is what `critical_opening` returns.
//! Note D(δ_c) = G_F − 1e-3 (G_s + ½ f_t δ_c) ≈ 0.995 G_F: the last half percent of G_F is
//! dissipated beyond δ_c.

use super::common::{penalty_too_soft, positive, DamageLaw, Envelope};
use super::params::{softening_law_params, SofteningParams};

/// σ(δ_c)/f_t: the residual traction fraction taken as traction-free.
pub const TRACTION_FREE_FRACTION: f64 = 1e-3;

/// The exponential envelope.
#[derive(Clone, Debug, PartialEq)]
pub struct ExponentialSoftening {
    strength: f64,
    fracture_energy: f64,
    penalty: f64,
    onset: f64,
    /// G_s = G_F − ½ f_t δ_0 (N/mm).
    softening_energy: f64,
    critical_opening: f64,
}

impl ExponentialSoftening {
    /// f_t (MPa), G_F (N/mm), K_n (MPa/mm).
    pub fn new(strength: f64, fracture_energy: f64, penalty: f64) -> Result<Self, String> {
        let ft = positive("exponential law: tensile strength f_t", strength)?;
        let gf = positive("exponential law: fracture energy G_F", fracture_energy)?;
        let kn = positive("exponential law: penalty stiffness K_n", penalty)?;
        let onset = ft / kn;
        let softening_energy = gf - 0.5 * ft * onset;
        if softening_energy <= 0.0 {
            return Err(penalty_too_soft("exponential", kn, ft * ft / (2.0 * gf)));
        }
        let critical_opening = onset + softening_energy * (1.0 / TRACTION_FREE_FRACTION).ln() / ft;
        Ok(ExponentialSoftening {
            strength: ft,
            fracture_energy: gf,
            penalty: kn,
            onset,
            softening_energy,
            critical_opening,
        })
    }

    /// G_s = G_F − ½ f_t δ_0, the area under the envelope (N/mm).
    pub fn softening_energy(&self) -> f64 {
        self.softening_energy
    }

    /// exp(−f_t (κ − δ_0)/G_s).
    fn decay(&self, kappa: f64) -> f64 {
        (-self.strength * (kappa - self.onset) / self.softening_energy).exp()
    }
}

impl Envelope for ExponentialSoftening {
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
        self.strength * self.decay(kappa)
    }
    fn slope(&self, kappa: f64) -> f64 {
        -self.strength * self.strength / self.softening_energy * self.decay(kappa)
    }
    fn softening_work(&self, kappa: f64) -> f64 {
        self.softening_energy * (1.0 - self.decay(kappa))
    }
    /// Where σ = 1e-3 f_t (not where it vanishes: it never does).
    fn critical_opening(&self) -> f64 {
        self.critical_opening
    }
    fn fracture_energy(&self) -> f64 {
        self.fracture_energy
    }
}

/// Exponential-softening cohesive law.
pub type ExponentialLaw = DamageLaw<ExponentialSoftening>;

impl DamageLaw<ExponentialSoftening> {
    /// Mode-I defaults: K_s = K_n, β = 1, μ = 0 (change with `with_mixed_mode`).
    pub fn new(strength: f64, fracture_energy: f64, penalty: f64) -> Result<Self, String> {
        let envelope = ExponentialSoftening::new(strength, fracture_energy, penalty)?;
        DamageLaw::from_envelope(envelope, None, 1.0, 0.0)
    }
}

softening_law_params! {
    /// Scene parameters of `type = "exponential"`.
    pub struct ExponentialParams {}
}

impl SofteningParams for ExponentialParams {
    type Envelope = ExponentialSoftening;
    fn envelope(&self, penalty: f64) -> Result<ExponentialSoftening, String> {
        ExponentialSoftening::new(self.ft.value(), self.gf.value(), penalty)
    }
}
