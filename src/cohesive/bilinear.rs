//! Bilinear softening (Petersson 1981; CEB-FIP): two straight lines, from (δ_0, f_t) to the
//! kink (δ_1, ψ f_t), then to (δ_c, 0).
//!
//! Parameters: ψ = kink stress ratio σ_1/f_t (default 1/3) and r = kink opening ratio
//! w_1 f_t / G_F (default 0.8), where w_1 = δ_1 − δ_0 is the crack opening at the kink measured
//! from the damage onset, so the first branch has Petersson's slope whatever the penalty.
//! The total area of the intrinsic curve (0,0)–(δ_0,f_t)–(δ_1,ψf_t)–(δ_c,0) is
//!   A = ½ f_t (δ_1 − ψ δ_0 + ψ δ_c),
//! and A = G_F gives
//!   δ_c = δ_0 + (2 G_F/f_t − δ_0 − w_1) / ψ.
//! For a rigid penalty (δ_0 → 0) and Petersson's ψ = 1/3, r = 0.8: w_1 = 0.8 G_F/f_t and
//! w_c = δ_c = (2 − 0.8)·3 G_F/f_t = 3.6 G_F/f_t, Petersson's values. A finite penalty
//! shortens the tail by 3 δ_0 so the elastic triangle is paid for and the area stays G_F.
//! Requires 0 < ψ < 1, r > 0, (1 + ψ) r < 2 (the first branch alone, area ½ (1+ψ) f_t w_1,
//! must hold less than G_F) and δ_c > δ_1, i.e. K_n > f_t² / ((2 − (1 + ψ) r) G_F)
//! (Petersson's values: K_n > 1.0714 f_t²/G_F).

use super::common::{penalty_too_soft, positive, DamageLaw, Envelope};
use super::params::{softening_law_params, SofteningParams};
use crate::units::{Quantity, Ratio};

/// Petersson's kink stress ratio σ_1/f_t.
pub const PETERSSON_KINK_STRESS_RATIO: f64 = 1.0 / 3.0;
/// Petersson's kink opening ratio w_1 f_t / G_F.
pub const PETERSSON_KINK_OPENING_RATIO: f64 = 0.8;

/// The bilinear envelope.
#[derive(Clone, Debug, PartialEq)]
pub struct BilinearSoftening {
    strength: f64,
    fracture_energy: f64,
    penalty: f64,
    onset: f64,
    /// δ_1 (mm).
    kink_opening: f64,
    /// σ_1 = ψ f_t (MPa).
    kink_stress: f64,
    critical_opening: f64,
}

impl BilinearSoftening {
    /// f_t (MPa), G_F (N/mm), K_n (MPa/mm), ψ = σ_1/f_t, r = w_1 f_t/G_F.
    pub fn new(
        strength: f64,
        fracture_energy: f64,
        penalty: f64,
        kink_stress_ratio: f64,
        kink_opening_ratio: f64,
    ) -> Result<Self, String> {
        let ft = positive("bilinear law: tensile strength f_t", strength)?;
        let gf = positive("bilinear law: fracture energy G_F", fracture_energy)?;
        let kn = positive("bilinear law: penalty stiffness K_n", penalty)?;
        let psi = kink_stress_ratio;
        if !(psi > 0.0 && psi < 1.0) {
            return Err(format!(
                "bilinear law: kink_stress_ratio σ_1/f_t must lie strictly between 0 and 1, got {psi}"
            ));
        }
        let r = kink_opening_ratio;
        if !(r > 0.0 && (1.0 + psi) * r < 2.0) {
            return Err(format!(
                "bilinear law: kink_opening_ratio w_1 f_t/G_F must lie strictly between 0 and \
                 2/(1 + kink_stress_ratio) = {} (the first branch alone must hold less than \
                 G_F), got {r}",
                2.0 / (1.0 + psi)
            ));
        }
        let onset = ft / kn;
        let w1 = r * gf / ft;
        let kink_opening = onset + w1;
        let critical_opening = onset + (2.0 * gf / ft - onset - w1) / psi;
        if critical_opening <= kink_opening {
            return Err(penalty_too_soft(
                "bilinear",
                kn,
                ft * ft / ((2.0 - (1.0 + psi) * r) * gf),
            ));
        }
        Ok(BilinearSoftening {
            strength: ft,
            fracture_energy: gf,
            penalty: kn,
            onset,
            kink_opening,
            kink_stress: psi * ft,
            critical_opening,
        })
    }

    /// (δ_1, σ_1): the kink (mm, MPa).
    pub fn kink(&self) -> (f64, f64) {
        (self.kink_opening, self.kink_stress)
    }
}

impl Envelope for BilinearSoftening {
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
        let (d0, d1, dc) = (self.onset, self.kink_opening, self.critical_opening);
        let (ft, s1) = (self.strength, self.kink_stress);
        if kappa <= d1 {
            ft - (ft - s1) * (kappa - d0) / (d1 - d0)
        } else if kappa < dc {
            s1 * (dc - kappa) / (dc - d1)
        } else {
            0.0
        }
    }
    fn slope(&self, kappa: f64) -> f64 {
        let (d0, d1, dc) = (self.onset, self.kink_opening, self.critical_opening);
        if kappa <= d1 {
            -(self.strength - self.kink_stress) / (d1 - d0)
        } else if kappa < dc {
            -self.kink_stress / (dc - d1)
        } else {
            0.0
        }
    }
    fn softening_work(&self, kappa: f64) -> f64 {
        let (d0, d1) = (self.onset, self.kink_opening);
        if kappa <= d1 {
            0.5 * (self.strength + self.stress(kappa)) * (kappa - d0)
        } else {
            let k = kappa.min(self.critical_opening);
            0.5 * (self.strength + self.kink_stress) * (d1 - d0)
                + 0.5 * (self.kink_stress + self.stress(k)) * (k - d1)
        }
    }
    fn critical_opening(&self) -> f64 {
        self.critical_opening
    }
    fn fracture_energy(&self) -> f64 {
        self.fracture_energy
    }
}

/// Bilinear-softening cohesive law.
pub type BilinearLaw = DamageLaw<BilinearSoftening>;

impl DamageLaw<BilinearSoftening> {
    /// Mode-I defaults: K_s = K_n, β = 1, μ = 0 (change with `with_mixed_mode`).
    pub fn new(
        strength: f64,
        fracture_energy: f64,
        penalty: f64,
        kink_stress_ratio: f64,
        kink_opening_ratio: f64,
    ) -> Result<Self, String> {
        let envelope = BilinearSoftening::new(
            strength,
            fracture_energy,
            penalty,
            kink_stress_ratio,
            kink_opening_ratio,
        )?;
        DamageLaw::from_envelope(envelope, None, 1.0, 0.0)
    }

    /// Petersson's kink: σ_1 = f_t/3, w_1 = 0.8 G_F/f_t.
    pub fn petersson(strength: f64, fracture_energy: f64, penalty: f64) -> Result<Self, String> {
        Self::new(
            strength,
            fracture_energy,
            penalty,
            PETERSSON_KINK_STRESS_RATIO,
            PETERSSON_KINK_OPENING_RATIO,
        )
    }
}

fn default_kink_stress_ratio() -> Ratio {
    Quantity(PETERSSON_KINK_STRESS_RATIO)
}

fn default_kink_opening_ratio() -> Ratio {
    Quantity(PETERSSON_KINK_OPENING_RATIO)
}

softening_law_params! {
    /// Scene parameters of `type = "bilinear"`.
    pub struct BilinearParams {
        /// ψ = σ_1/f_t (default 1/3).
        #[serde(default = "default_kink_stress_ratio")]
        pub kink_stress_ratio: Ratio,
        /// r = w_1 f_t/G_F (default 0.8).
        #[serde(default = "default_kink_opening_ratio")]
        pub kink_opening_ratio: Ratio,
    }
}

impl SofteningParams for BilinearParams {
    type Envelope = BilinearSoftening;
    fn envelope(&self, penalty: f64) -> Result<BilinearSoftening, String> {
        BilinearSoftening::new(
            self.ft.value(),
            self.gf.value(),
            penalty,
            self.kink_stress_ratio.value(),
            self.kink_opening_ratio.value(),
        )
    }
}
