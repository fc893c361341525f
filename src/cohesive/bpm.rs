//! The bonded-particle-model (BPM) parameterisation of the seed paper: the contact bond's
//! initial normal stiffness K_n, strength f_t and post-peak softening stiffness K_np, given
//! directly or as the ratio K_n/K_np (200 in the seed). The envelope is linear,
//!   σ(κ) = f_t − K_np (κ − δ_0), δ_0 = f_t/K_n,
//! down to zero at δ_c = δ_0 + f_t/K_np; G_F is not an input but follows as the triangle's
//! area, G_F = ½ f_t δ_c. Once broken the bond keeps Coulomb friction, μ = 0.5 by default.
//! K_n is the physical bond stiffness here, not a numerical penalty, so it is required.

use super::common::{positive, DamageLaw, Envelope};
use super::params::{default_beta, LawParams};
use super::CohesiveLaw;
use crate::units::{Quantity, Ratio, StiffnessPerArea, Stress};
use serde::Deserialize;

/// The seed's friction coefficient of a broken bond.
pub const BPM_DEFAULT_FRICTION: f64 = 0.5;

/// The BPM linear envelope.
#[derive(Clone, Debug, PartialEq)]
pub struct BpmSoftening {
    strength: f64,
    penalty: f64,
    /// K_np (MPa/mm).
    softening_stiffness: f64,
    onset: f64,
    critical_opening: f64,
}

impl BpmSoftening {
    /// K_n (MPa/mm), f_t (MPa), K_np (MPa/mm).
    pub fn new(penalty: f64, strength: f64, softening_stiffness: f64) -> Result<Self, String> {
        let kn = positive("bpm law: normal stiffness kn", penalty)?;
        let ft = positive("bpm law: tensile strength ft", strength)?;
        let knp = positive("bpm law: softening stiffness knp", softening_stiffness)?;
        let onset = ft / kn;
        let critical_opening = onset + ft / knp;
        Ok(BpmSoftening {
            strength: ft,
            penalty: kn,
            softening_stiffness: knp,
            onset,
            critical_opening,
        })
    }

    /// K_np (MPa/mm).
    pub fn softening_stiffness(&self) -> f64 {
        self.softening_stiffness
    }
}

impl Envelope for BpmSoftening {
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
        if kappa >= self.critical_opening {
            0.0
        } else {
            (self.strength - self.softening_stiffness * (kappa - self.onset)).max(0.0)
        }
    }
    fn slope(&self, kappa: f64) -> f64 {
        if kappa >= self.critical_opening {
            0.0
        } else {
            -self.softening_stiffness
        }
    }
    fn softening_work(&self, kappa: f64) -> f64 {
        let k = kappa.min(self.critical_opening);
        0.5 * (self.strength + self.stress(k)) * (k - self.onset)
    }
    fn critical_opening(&self) -> f64 {
        self.critical_opening
    }
    /// G_F = ½ f_t δ_c.
    fn fracture_energy(&self) -> f64 {
        0.5 * self.strength * self.critical_opening
    }
}

/// BPM-style cohesive law.
pub type BpmLaw = DamageLaw<BpmSoftening>;

impl DamageLaw<BpmSoftening> {
    /// K_s = K_n, β = 1, μ = 0.5 (change with `with_mixed_mode`).
    pub fn new(penalty: f64, strength: f64, softening_stiffness: f64) -> Result<Self, String> {
        let envelope = BpmSoftening::new(penalty, strength, softening_stiffness)?;
        DamageLaw::from_envelope(envelope, None, 1.0, BPM_DEFAULT_FRICTION)
    }
}

fn default_bpm_mu() -> Ratio {
    Quantity(BPM_DEFAULT_FRICTION)
}

/// Scene parameters of `type = "bpm"`: give exactly one of `knp` and `kn_over_knp`.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BpmParams {
    /// K_n, the bond's initial normal stiffness (required).
    pub kn: StiffnessPerArea,
    /// f_t.
    pub ft: Stress,
    /// K_np, the post-peak softening stiffness.
    #[serde(default)]
    pub knp: Option<StiffnessPerArea>,
    /// K_n/K_np (200 in the seed).
    #[serde(default)]
    pub kn_over_knp: Option<Ratio>,
    /// K_s; absent → β² K_n.
    #[serde(default)]
    pub ks: Option<StiffnessPerArea>,
    #[serde(default = "default_beta")]
    pub beta: Ratio,
    /// μ of a broken bond (default 0.5).
    #[serde(default = "default_bpm_mu")]
    pub mu: Ratio,
}

impl BpmParams {
    /// K_np from whichever of `knp`, `kn_over_knp` was given.
    pub fn softening_stiffness(&self) -> Result<f64, String> {
        match (self.knp, self.kn_over_knp) {
            (Some(knp), None) => Ok(knp.value()),
            (None, Some(ratio)) => {
                let ratio = positive("bpm law: kn_over_knp", ratio.value())?;
                Ok(self.kn.value() / ratio)
            }
            (Some(_), Some(_)) => {
                Err("bpm law: give either knp or kn_over_knp, not both".to_string())
            }
            (None, None) => Err(
                "bpm law: the post-peak stiffness is missing: give knp (MPa/mm) or kn_over_knp \
                 (the seed uses kn_over_knp = 200)"
                    .to_string(),
            ),
        }
    }

    pub fn build(&self) -> Result<BpmLaw, String> {
        let envelope = BpmSoftening::new(
            self.kn.value(),
            self.ft.value(),
            self.softening_stiffness()?,
        )?;
        DamageLaw::from_envelope(
            envelope,
            self.ks.map(|k| k.value()),
            self.beta.value(),
            self.mu.value(),
        )
    }
}

impl LawParams for BpmParams {
    const HAS_STRENGTH_AND_ENERGY: bool = false;
    /// K_n is the scene's `kn`: `default_penalty` is not used.
    fn build_law(&self, _default_penalty: f64) -> Result<Box<dyn CohesiveLaw>, String> {
        Ok(Box::new(self.build()?))
    }
    fn penalty(&self) -> Option<f64> {
        Some(self.kn.value())
    }
    fn strength_and_energy(&self) -> Option<(f64, f64)> {
        None
    }
    fn set_strength_and_energy(&mut self, _ft: f64, _gf: f64) {}
}
