//! The damage machinery shared by every law: a law is a mode-I softening [`Envelope`] plus
//! the common interface parameters, assembled into a [`DamageLaw`].
//!
//! # The math
//!
//! Jump δ = (δ_n, δ_t) (mm), stiffness K = diag(K_n, K_s) (MPa/mm), mixed-mode weight β.
//!
//! * Effective opening λ = √(⟨δ_n⟩² + β² δ_t²), ⟨x⟩ = max(x, 0) (Macaulay: closing does not
//!   damage). Damage variable κ_trial = max(κ_committed, λ).
//! * Onset δ_0 = f_t / K_n. The intrinsic curve is the ramp K_n κ up to (δ_0, f_t), then the
//!   envelope σ(κ) down to zero at δ_c. Every law is built so that the total area under that
//!   curve (ramp + envelope) is exactly G_F.
//! * Secant stiffness fraction s = 1 − d: s(κ) = 1 for κ ≤ δ_0, s(κ) = σ(κ)/(K_n κ) for
//!   κ > δ_0 (so s = 0 once σ(κ) = 0). Unloading and reloading follow the secant to the origin.
//! * Tension (δ_n ≥ 0): t_n = s K_n δ_n, t_t = s K_s δ_t.
//!   Compression (δ_n < 0): t_n = K_n δ_n (penalty contact, never damaged), t_t = s K_s δ_t.
//! * Coulomb friction on a fully damaged point (traction-free envelope) in compression:
//!   elastic predictor t* = K_s (δ_t − s_p); stick if |t*| ≤ μ |t_n|, else slide:
//!   t_f = μ |t_n| sign(t*), s_p ← δ_t − t_f / K_s, W_f ← W_f + μ |t_n| |Δs_p|. t_t gets + t_f.
//!   While a fully damaged point is open the faces are apart: s_p follows δ_t (nothing sticks),
//!   so a crack that closes again starts in stick with zero shear.
//! * Consistent tangent: with g = ∂s/∂δ = (ds/dκ) ∂λ/∂δ when loading (λ ≥ κ_committed and
//!   λ > δ_0), g = 0 otherwise (unloading / elastic), and ∂λ/∂δ = (⟨δ_n⟩, β² δ_t)/λ:
//!   ∂t/∂δ = s K + (K δ) ⊗ g in tension (ds/dκ ≤ 0, i.e. the same as s K − K δ ⊗ (∂d/∂κ ∂λ/∂δ));
//!   in compression the normal row is (K_n, 0) and the shear row is as in tension (⟨δ_n⟩ = 0
//!   so g_n = 0); friction adds K_s (stick) or −μ K_n sign(t*) in ∂t_t/∂δ_n (slide).
//!   ds/dκ = (σ'(κ) κ − σ(κ)) / (K_n κ²). The tangent may be unsymmetric. λ = 0 never divides:
//!   the loading branch needs λ > δ_0 > 0.
//! * Dissipated energy per unit area: D(κ) = Φ(κ) − ½ s(κ) K_n κ², Φ(κ) = ∫₀^κ of the intrinsic
//!   curve (the area below the curve minus the recoverable secant triangle), plus W_f.
//!   At full separation s = 0 and Φ = G_F, so D = G_F. For the mixed-mode case this is the
//!   mode-I measure; it is the exact dissipation when K_s = β² K_n (the default).

use super::{CohesiveLaw, History, PointState, Response};

/// The 1D mode-I part of a law: the intrinsic curve (penalty ramp, then softening envelope).
pub trait Envelope: std::fmt::Debug + Send + Sync + 'static {
    /// Tensile strength f_t (MPa).
    fn strength(&self) -> f64;
    /// Penalty (initial) normal stiffness K_n (MPa/mm).
    fn penalty(&self) -> f64;
    /// Damage onset δ_0 = f_t / K_n (mm).
    fn onset(&self) -> f64 {
        self.strength() / self.penalty()
    }
    /// Envelope σ(κ) ≥ 0 (MPa) for κ ≥ δ_0; zero beyond δ_c.
    fn stress(&self, kappa: f64) -> f64;
    /// dσ/dκ (MPa/mm) for κ > δ_0; zero beyond δ_c.
    fn slope(&self, kappa: f64) -> f64;
    /// ∫ from δ_0 to κ of σ (N/mm), for κ ≥ δ_0.
    fn softening_work(&self, kappa: f64) -> f64;
    /// Φ(κ) = ∫₀^κ of the full intrinsic curve (N/mm): ½ K_n κ² on the ramp, then
    /// ½ f_t δ_0 + the softening work.
    fn work(&self, kappa: f64) -> f64 {
        let delta0 = self.onset();
        if kappa <= delta0 {
            0.5 * self.penalty() * kappa * kappa
        } else {
            0.5 * self.strength() * delta0 + self.softening_work(kappa)
        }
    }
    /// Opening where the traction vanishes, δ_c (mm).
    fn critical_opening(&self) -> f64;
    /// Total area under the intrinsic curve, G_F (N/mm).
    fn fracture_energy(&self) -> f64;
    /// Whether a point with damage variable κ is fully damaged (traction-free crack,
    /// friction active in contact). Default: κ ≥ δ_c.
    fn is_traction_free(&self, kappa: f64) -> bool {
        kappa >= self.critical_opening()
    }
}

/// A cohesive law: an envelope plus the shear, mixed-mode and friction parameters.
#[derive(Clone, Debug, PartialEq)]
pub struct DamageLaw<E> {
    envelope: E,
    /// K_n (MPa/mm), copied from the envelope.
    normal_stiffness: f64,
    /// K_s (MPa/mm).
    shear_stiffness: f64,
    /// β (–), weight of sliding in the effective opening.
    beta: f64,
    /// μ (–), Coulomb friction of a fully damaged point in contact.
    friction: f64,
}

/// A finite, strictly positive number, or an error naming it.
pub(crate) fn positive(name: &str, value: f64) -> Result<f64, String> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(format!("{name} must be a finite number > 0, got {value}"))
    }
}

/// The error for a penalty too soft for the envelope: the ramp must end before the envelope does.
pub(super) fn penalty_too_soft(law: &str, kn: f64, minimum: f64) -> String {
    format!(
        "{law} law: penalty stiffness K_n = {kn} MPa/mm is too soft: the elastic ramp up to f_t \
         would reach past the softening branch (δ_0 = f_t/K_n ≥ δ_c); use K_n > {minimum:.6e} \
         MPa/mm, in practice 10–1000 times more (a stiff penalty keeps the elastic opening small)"
    )
}

impl<E: Envelope> DamageLaw<E> {
    /// Assemble a law. `shear_stiffness` defaults to β² K_n (β-consistent: with it the
    /// free energy is ½ s K_n λ² in tension, so D is the exact dissipation in mixed mode too;
    /// = K_n for the default β = 1). β > 0, μ ≥ 0.
    pub fn from_envelope(
        envelope: E,
        shear_stiffness: Option<f64>,
        beta: f64,
        friction: f64,
    ) -> Result<Self, String> {
        let normal_stiffness = positive("penalty stiffness K_n", envelope.penalty())?;
        let beta = positive("mixed-mode weight beta", beta)?;
        let shear_stiffness = match shear_stiffness {
            Some(ks) => positive("shear stiffness K_s", ks)?,
            None => beta * beta * normal_stiffness,
        };
        if !(friction.is_finite() && friction >= 0.0) {
            return Err(format!(
                "friction coefficient mu must be a finite number ≥ 0, got {friction}"
            ));
        }
        Ok(DamageLaw {
            envelope,
            normal_stiffness,
            shear_stiffness,
            beta,
            friction,
        })
    }

    /// The same envelope with other shear, mixed-mode and friction parameters
    /// (`shear_stiffness: None` → β² K_n).
    pub fn with_mixed_mode(
        self,
        shear_stiffness: Option<f64>,
        beta: f64,
        friction: f64,
    ) -> Result<Self, String> {
        Self::from_envelope(self.envelope, shear_stiffness, beta, friction)
    }

    /// The softening envelope.
    pub fn envelope(&self) -> &E {
        &self.envelope
    }

    /// K_s (MPa/mm).
    pub fn shear_stiffness(&self) -> f64 {
        self.shear_stiffness
    }

    /// β (–).
    pub fn beta(&self) -> f64 {
        self.beta
    }

    /// μ (–).
    pub fn friction(&self) -> f64 {
        self.friction
    }

    /// λ = √(⟨δ_n⟩² + β² δ_t²) (mm).
    pub fn effective_opening(&self, jump: [f64; 2]) -> f64 {
        let open = jump[0].max(0.0);
        let slide = self.beta * jump[1];
        (open * open + slide * slide).sqrt()
    }

    /// s(κ) = 1 − d: 1 on the ramp, σ(κ)/(K_n κ) on the envelope, 0 once σ = 0.
    pub fn stiffness_fraction(&self, kappa: f64) -> f64 {
        if kappa <= self.envelope.onset() {
            1.0
        } else {
            (self.envelope.stress(kappa) / (self.normal_stiffness * kappa)).max(0.0)
        }
    }

    /// ds/dκ = (σ'(κ) κ − σ(κ)) / (K_n κ²) on the envelope, 0 on the ramp.
    fn stiffness_fraction_slope(&self, kappa: f64) -> f64 {
        if kappa <= self.envelope.onset() {
            0.0
        } else {
            let sigma = self.envelope.stress(kappa);
            let dsigma = self.envelope.slope(kappa);
            (dsigma * kappa - sigma) / (self.normal_stiffness * kappa * kappa)
        }
    }

    /// D(κ) = Φ(κ) − ½ s(κ) K_n κ² (N/mm): damage dissipation, friction excluded.
    pub fn damage_dissipation(&self, kappa: f64) -> f64 {
        if kappa <= self.envelope.onset() {
            return 0.0;
        }
        let recoverable =
            0.5 * self.stiffness_fraction(kappa) * self.normal_stiffness * kappa * kappa;
        self.envelope.work(kappa) - recoverable
    }
}

impl<E: Envelope> CohesiveLaw for DamageLaw<E> {
    fn eval(&self, jump: [f64; 2], committed: &History) -> Response {
        let [dn, dt] = jump;
        let kn = self.normal_stiffness;
        let ks = self.shear_stiffness;
        let beta2 = self.beta * self.beta;
        let open = dn.max(0.0);
        let lambda = self.effective_opening(jump);
        let kappa = committed.kappa.max(lambda);
        let s = self.stiffness_fraction(kappa);

        // g = ∂s/∂δ: non-zero only while the damage grows (λ > δ_0 guarantees λ > 0).
        let loading = lambda >= committed.kappa && lambda > self.envelope.onset();
        let g = if loading {
            let dsdk = self.stiffness_fraction_slope(kappa);
            [dsdk * open / lambda, dsdk * beta2 * dt / lambda]
        } else {
            [0.0, 0.0]
        };

        let mut history = History {
            kappa,
            ..*committed
        };

        // Normal row: damaged secant in tension, undamaged penalty in compression.
        let (tn, dtn) = if dn >= 0.0 {
            (s * kn * dn, [s * kn + kn * dn * g[0], kn * dn * g[1]])
        } else {
            (kn * dn, [kn, 0.0])
        };
        // Shear row: damaged secant (g[0] = 0 in compression because ⟨δ_n⟩ = 0).
        let mut tt = s * ks * dt;
        let mut dtt = [ks * dt * g[0], s * ks + ks * dt * g[1]];

        if self.envelope.is_traction_free(kappa) {
            if dn < 0.0 {
                // Coulomb friction, return-mapped from the elastic predictor.
                let limit = self.friction * (-tn); // μ |t_n|
                let trial = ks * (dt - committed.slip);
                if self.friction > 0.0 && trial.abs() <= limit {
                    tt += trial;
                    dtt[1] += ks;
                } else {
                    let sign = if trial < 0.0 { -1.0 } else { 1.0 };
                    let t_friction = limit * sign;
                    tt += t_friction;
                    // ∂(μ |t_n|)/∂δ_n = ∂(−μ K_n δ_n)/∂δ_n = −μ K_n.
                    dtt[0] += -self.friction * kn * sign;
                    let slip = dt - t_friction / ks;
                    history.friction_work += limit * (slip - committed.slip).abs();
                    history.slip = slip;
                }
            } else {
                // Open crack: faces apart, nothing sticks.
                history.slip = dt;
            }
        }

        Response {
            traction: [tn, tt],
            tangent: [dtn, dtt],
            history,
            dissipated: self.damage_dissipation(kappa) + history.friction_work,
        }
    }

    fn strength(&self) -> f64 {
        self.envelope.strength()
    }

    fn fracture_energy(&self) -> f64 {
        self.envelope.fracture_energy()
    }

    fn critical_opening(&self) -> f64 {
        self.envelope.critical_opening()
    }

    fn normal_stiffness(&self) -> f64 {
        self.normal_stiffness
    }

    fn state(&self, jump: [f64; 2], history: &History) -> PointState {
        let kappa = history.kappa.max(self.effective_opening(jump));
        if jump[0] < 0.0 {
            PointState::Contact
        } else if self.envelope.is_traction_free(kappa) {
            PointState::TractionFree
        } else if kappa > self.envelope.onset() {
            PointState::Softening
        } else {
            PointState::Elastic
        }
    }
}
