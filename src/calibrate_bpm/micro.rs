//! The micro-parameters of the bonded material as the calibration varies them: K_n, the ratios
//! r = K_s/K_n and β = s_b/n_b, n_b, with ρ_p = K_n/K_np and μ held.
//!
//! Why ratios: the contact law is homogeneous of degree one in (K_n, K_s, n_b, s_b, K_np) —
//! every force scales by λ when they all do — and with Δt ∝ 1/√K_n the lab tests' steps are
//! the same in step units, so a macro-stress M obeys M(λK_n, r, λn_b, β) = λ M(K_n, r, n_b, β)
//! (strains and ν unchanged). Each macro-property then has one "own" parameter: E ∝ K_n at
//! fixed r (exact), ν depends on r only, σ_t ∝ n_b (nearly) and UCS/σ_t is set by β.

use crate::bpm::contact::ContactLaw;
use crate::error::{Error, Result};
use serde::Serialize;

/// A fitted micro-parameter.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub enum Parameter {
    /// K_n (MPa).
    Kn,
    /// r = K_s/K_n.
    KsRatio,
    /// n_b (N/mm).
    Nb,
    /// β = s_b/n_b.
    SbRatio,
}

impl Parameter {
    pub const ALL: [Parameter; 4] = [
        Parameter::Kn,
        Parameter::KsRatio,
        Parameter::Nb,
        Parameter::SbRatio,
    ];

    /// The key in `calibration.json`.
    pub fn key(self) -> &'static str {
        match self {
            Parameter::Kn => "kn",
            Parameter::KsRatio => "ks/kn",
            Parameter::Nb => "nb",
            Parameter::SbRatio => "sb/nb",
        }
    }

    pub fn index(self) -> usize {
        self as usize
    }
}

/// The micro-parameters (per unit thickness, docs/BPM.md).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Micro {
    /// K_n (MPa).
    pub kn: f64,
    /// r = K_s/K_n.
    pub ks_ratio: f64,
    /// n_b (N/mm).
    pub nb: f64,
    /// β = s_b/n_b.
    pub sb_ratio: f64,
    /// ρ_p = K_n/K_np (held: K_np follows K_n).
    pub knp_ratio: f64,
    /// μ after failure (held).
    pub friction: f64,
}

impl Micro {
    /// From a law [K_n, K_s, n_b, s_b, K_np, μ].
    pub fn of_law(law: &ContactLaw) -> Micro {
        let [kn, ks, nb, sb, knp, friction] = law.parameters();
        Micro {
            kn,
            ks_ratio: ks / kn,
            nb,
            sb_ratio: sb / nb,
            knp_ratio: kn / knp,
            friction,
        }
    }

    pub fn get(&self, p: Parameter) -> f64 {
        match p {
            Parameter::Kn => self.kn,
            Parameter::KsRatio => self.ks_ratio,
            Parameter::Nb => self.nb,
            Parameter::SbRatio => self.sb_ratio,
        }
    }

    /// The same parameters with `p` set to `v`.
    pub fn with(&self, p: Parameter, v: f64) -> Micro {
        let mut m = *self;
        match p {
            Parameter::Kn => m.kn = v,
            Parameter::KsRatio => m.ks_ratio = v,
            Parameter::Nb => m.nb = v,
            Parameter::SbRatio => m.sb_ratio = v,
        }
        m
    }

    /// K_s, s_b, K_np.
    pub fn ks(&self) -> f64 {
        self.ks_ratio * self.kn
    }
    pub fn sb(&self) -> f64 {
        self.sb_ratio * self.nb
    }
    pub fn knp(&self) -> f64 {
        self.kn / self.knp_ratio
    }

    /// The contact law of these parameters.
    pub fn law(&self) -> Result<ContactLaw> {
        ContactLaw::new(
            self.kn,
            self.ks(),
            self.nb,
            self.sb(),
            self.knp(),
            self.friction,
        )
        .map_err(|e| Error::Numerical(format!("calibrate-bpm: the fit left the law's range: {e}")))
    }

    /// The law with bonds that cannot fail (n_b, s_b = 10⁹ N/mm): the elastic test's, whose
    /// E and ν depend on K_n and r alone.
    pub fn unbreakable_law(&self) -> Result<ContactLaw> {
        Micro {
            nb: 1e9,
            sb_ratio: 10.0,
            ..*self
        }
        .law()
    }
}
