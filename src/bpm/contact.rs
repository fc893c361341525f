//! The contact and bond law of the seed (section 4.1), as a pure function of the contact's
//! relative displacement — normal opening u_n (< 0: overlap) and accumulated shear u_s — and its
//! committed history. Forces per unit thickness (N/mm), F_n > 0 in tension.
//!
//! # The law
//!
//! * **Bonded** (installed at genesis):
//!   - normal: F_n = K_n u_n in compression (u_n < 0, never damaged); in tension the bond's
//!     curve is the ramp K_n u_n up to n_b at δ_0 = n_b/K_n, then the linear softening
//!     σ(κ) = n_b − K_np (κ − δ_0), zero at δ_c = δ_0 + n_b/K_np, with κ = max u_n over the
//!     history. **Unloading** and reloading follow the damaged secant towards the origin,
//!     F_n = s(κ) K_n u_n, s(κ) = σ(κ)/(K_n κ) — the same function of (u_n, κ) as fpz's `bpm`
//!     cohesive law, so its envelope and secant ([`BpmLaw`]) are reused, not rewritten;
//!   - shear: F_s = K_s u_s (the shear spring is not softened by the normal damage).
//! * **Failure** (our choice): the bond breaks when the normal bond has softened to zero
//!   (κ ≥ δ_c, tensile mode) or when |K_s u_s| ≥ s_b (shear mode; s_b is not reduced by the
//!   normal damage). It breaks within the evaluation that reaches the limit.
//! * **Broken** (and every contact that was never bonded):
//!   - open (u_n ≥ 0): detached, F_n = F_s = 0, and no shear history is kept (u_s and u_p
//!     restart at 0 when the faces touch again);
//!   - closed (u_n < 0): F_n = K_n u_n; Coulomb friction by return mapping of the elastic
//!     predictor F* = K_s (u_s − u_p): stick if |F*| ≤ μ |F_n|, else slide with
//!     F_s = μ |F_n| sign F*, u_p ← u_s − F_s/K_s.
//!   - at the breaking evaluation the predictor starts from the bond's shear force
//!     (u_p = 0, as PFC keeps F_s and caps it by μ F_n).
//!
//! # Energy (exact bookkeeping)
//!
//! Stored energy W_e: bonded ½ s K_n u_n² (tension) or ½ K_n u_n² (compression), plus
//! ½ K_s u_s²; broken and closed ½ K_n u_n² + ½ K_s (u_s − u_p)²; detached 0.
//! Dissipated energy D, cumulative in the history:
//! * bond softening D_b(κ) = Φ(κ) − ½ s(κ) K_n κ² (Φ: the area under the bond curve up to κ;
//!   D_b(δ_c) = ½ n_b δ_c, the whole area under the law);
//! * friction μ |F_n| |Δu_p| per sliding evaluation;
//! * at breakage, the stored energy that the jump of state releases, W_e(bonded, at the new u)
//!   − W_e(broken); when a closed broken contact opens, its committed ½ K_s (u_s − u_p)².

use crate::cohesive::bpm::BpmLaw;
use crate::cohesive::{positive, Envelope};

/// The parameters of the contact law (per unit thickness).
#[derive(Clone, Debug, PartialEq)]
pub struct ContactLaw {
    /// K_n (MPa = N/mm per mm of thickness).
    kn: f64,
    /// K_s (MPa).
    ks: f64,
    /// s_b (N/mm).
    shear_strength: f64,
    /// μ (–).
    friction: f64,
    /// The normal bond curve: ramp K_n, strength n_b, softening K_np (fpz's `bpm` law).
    bond: BpmLaw,
}

/// The committed state of one contact.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ContactHistory {
    /// Whether the bond is intact.
    pub bonded: bool,
    /// κ: the largest normal opening the bond reached (mm).
    pub kappa: f64,
    /// u_s: accumulated tangential displacement (mm).
    pub shear: f64,
    /// u_p: frictional slip (mm).
    pub slip: f64,
    /// Dissipated energy so far per unit thickness (N·mm/mm): softening + friction + releases.
    pub dissipated: f64,
}

impl ContactHistory {
    /// Whether this is an intact bond past its peak opening δ_0 (`onset`, the law's
    /// [`ContactLaw::peak_opening`]): on its softening branch.
    pub fn is_softening(&self, onset: f64) -> bool {
        self.bonded && self.kappa > onset
    }
}

/// How a bond failed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Failure {
    /// The normal bond softened to zero.
    Tensile,
    /// |F_s| reached s_b.
    Shear,
}

/// What the law returns for one displacement.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactResponse {
    /// F_n (N/mm), > 0 in tension.
    pub normal: f64,
    /// F_s (N/mm), along the tangent t.
    pub shear: f64,
    /// The history after this displacement.
    pub history: ContactHistory,
    /// Stored elastic energy W_e (N·mm/mm).
    pub stored: f64,
    /// D_new − D_committed (N·mm/mm).
    pub dissipated: f64,
    /// The bond's part of `dissipated`: softening ΔD_b, and at the breaking evaluation the
    /// stored energy the breakage releases (the rest, friction and detachment, is the
    /// frictional part).
    pub bond_dissipated: f64,
    /// Set when the bond broke in this evaluation.
    pub failure: Option<Failure>,
}

impl ContactLaw {
    /// K_n, K_s (MPa), n_b, s_b (N/mm), K_np (MPa), μ (–).
    pub fn new(
        kn: f64,
        ks: f64,
        normal_strength: f64,
        shear_strength: f64,
        softening: f64,
        friction: f64,
    ) -> Result<Self, String> {
        let bond = BpmLaw::new(kn, normal_strength, softening)?;
        for (name, value) in [("ks", ks), ("shear strength s_b", shear_strength)] {
            positive(name, value).map_err(|e| format!("bpm contact: {e}"))?;
        }
        if !(friction.is_finite() && friction >= 0.0) {
            return Err(format!(
                "bpm contact: friction must be a finite number ≥ 0, got {friction}"
            ));
        }
        Ok(ContactLaw {
            kn,
            ks,
            shear_strength,
            friction,
            bond,
        })
    }

    /// The parameters as given to [`ContactLaw::new`]: [K_n, K_s, n_b, s_b, K_np, μ].
    pub fn parameters(&self) -> [f64; 6] {
        let envelope = self.bond.envelope();
        [
            self.kn,
            self.ks,
            envelope.strength(),
            self.shear_strength,
            envelope.softening_stiffness(),
            self.friction,
        ]
    }

    /// K_n (MPa).
    pub fn kn(&self) -> f64 {
        self.kn
    }

    /// K_s (MPa).
    pub fn ks(&self) -> f64 {
        self.ks
    }

    /// δ_0 = n_b/K_n (mm): the opening where the normal bond reaches its strength; a bond with
    /// κ > δ_0 is softening.
    pub fn peak_opening(&self) -> f64 {
        self.bond.envelope().onset()
    }

    /// δ_c = n_b/K_n + n_b/K_np (mm): a bonded pair must stay in the contact list up to it.
    pub fn critical_opening(&self) -> f64 {
        self.bond.envelope().critical_opening()
    }

    /// δ_0 = n_b/K_n (mm): the normal opening where the bond starts to soften.
    pub fn softening_onset(&self) -> f64 {
        self.bond.envelope().onset()
    }

    /// Forces, history, stored and dissipated energy at (u_n, u_s) from `committed`.
    #[inline(always)]
    pub fn eval(&self, opening: f64, shear: f64, committed: &ContactHistory) -> ContactResponse {
        if committed.bonded {
            self.bonded(opening, shear, committed)
        } else {
            self.broken(opening, shear, committed)
        }
    }

    /// The consistent tangent ∂(F_n, F_s)/∂(u_n, u_s) of [`ContactLaw::eval`] at (u_n, u_s)
    /// from `committed` (rows F_n, F_s; columns u_n, u_s), for an implicit step:
    /// * bonded, in tension on the envelope (u_n ≥ κ_committed, u_n > δ_0): ∂F_n/∂u_n =
    ///   σ′(u_n) = −K_np; unloading or below the strength: the secant s(κ) K_n; in
    ///   compression K_n; ∂F_s/∂u_s = K_s;
    /// * broken (also when this evaluation breaks the bond) and open: 0; closed: ∂F_n/∂u_n =
    ///   K_n, sticking ∂F_s/∂u_s = K_s, sliding F_s = −μ K_n u_n sign F*, so
    ///   ∂F_s/∂u_n = −μ K_n sign F* and ∂F_s/∂u_s = 0.
    ///
    /// At a kink (u_n = κ_committed, u_n = 0, |F*| = μ |F_n|) it is the loading side's.
    pub fn tangent(&self, opening: f64, shear: f64, committed: &ContactHistory) -> [[f64; 2]; 2] {
        let un = opening;
        if committed.bonded {
            let kappa = committed.kappa.max(un);
            let envelope = self.bond.envelope();
            let breaks =
                envelope.is_traction_free(kappa) || (self.ks * shear).abs() >= self.shear_strength;
            if !breaks {
                let normal = if un < 0.0 {
                    self.kn
                } else if un >= committed.kappa && un > envelope.onset() {
                    envelope.slope(un)
                } else {
                    self.bond.stiffness_fraction(kappa) * self.kn
                };
                return [[normal, 0.0], [0.0, self.ks]];
            }
            return self.broken_tangent(un, shear, 0.0);
        }
        self.broken_tangent(un, shear, committed.slip)
    }

    /// The tangent of a broken contact with committed slip u_p (see [`ContactLaw::tangent`]).
    fn broken_tangent(&self, un: f64, us: f64, slip: f64) -> [[f64; 2]; 2] {
        if un >= 0.0 {
            return [[0.0; 2]; 2];
        }
        let trial = self.ks * (us - slip);
        if trial.abs() <= self.friction * self.kn * (-un) {
            [[self.kn, 0.0], [0.0, self.ks]]
        } else {
            [
                [self.kn, 0.0],
                [-self.friction * self.kn * trial.signum(), 0.0],
            ]
        }
    }

    #[inline(always)]
    fn bonded(&self, un: f64, us: f64, committed: &ContactHistory) -> ContactResponse {
        let kappa = committed.kappa.max(un);
        let s = self.bond.stiffness_fraction(kappa);
        let (normal, normal_energy) = if un >= 0.0 {
            (s * self.kn * un, 0.5 * s * self.kn * un * un)
        } else {
            (self.kn * un, 0.5 * self.kn * un * un)
        };
        let shear = self.ks * us;
        let stored = normal_energy + 0.5 * self.ks * us * us;
        // ΔD_b = D_b(κ) − D_b(κ_committed).
        let softening =
            self.bond.damage_dissipation(kappa) - self.bond.damage_dissipation(committed.kappa);
        let failure = if self.bond.envelope().is_traction_free(kappa) {
            Some(Failure::Tensile)
        } else if shear.abs() >= self.shear_strength {
            Some(Failure::Shear)
        } else {
            None
        };
        let Some(mode) = failure else {
            let history = ContactHistory {
                kappa,
                shear: us,
                dissipated: committed.dissipated + softening,
                ..*committed
            };
            return ContactResponse {
                normal,
                shear,
                history,
                stored,
                dissipated: softening,
                bond_dissipated: softening,
                failure: None,
            };
        };
        // Broken now: the predictor starts from the bond's shear force (u_p = 0); the whole
        // drop of stored energy is dissipated (friction of this instant included).
        let start = ContactHistory {
            bonded: false,
            kappa,
            shear: us,
            slip: 0.0,
            dissipated: committed.dissipated + softening,
        };
        let after = self.broken(un, us, &start);
        let released = stored - after.stored;
        let history = ContactHistory {
            dissipated: start.dissipated + released,
            ..after.history
        };
        ContactResponse {
            history,
            dissipated: softening + released,
            bond_dissipated: softening + released,
            failure: Some(mode),
            ..after
        }
    }

    #[inline(always)]
    fn broken(&self, un: f64, us: f64, committed: &ContactHistory) -> ContactResponse {
        if un >= 0.0 {
            // Detached: F = 0; the committed elastic shear energy ½ K_s (u_s − u_p)² is released.
            let elastic = committed.shear - committed.slip;
            let released = 0.5 * self.ks * elastic * elastic;
            let history = ContactHistory {
                bonded: false,
                kappa: committed.kappa,
                shear: 0.0,
                slip: 0.0,
                dissipated: committed.dissipated + released,
            };
            return ContactResponse {
                normal: 0.0,
                shear: 0.0,
                history,
                stored: 0.0,
                dissipated: released,
                bond_dissipated: 0.0,
                failure: None,
            };
        }
        let normal = self.kn * un;
        let limit = self.friction * (-normal); // μ |F_n|
        let trial = self.ks * (us - committed.slip);
        let (shear, slip, work) = if trial.abs() <= limit {
            (trial, committed.slip, 0.0)
        } else {
            let f = limit * trial.signum();
            let slip = us - f / self.ks;
            (f, slip, limit * (slip - committed.slip).abs())
        };
        let elastic = us - slip;
        let history = ContactHistory {
            bonded: false,
            kappa: committed.kappa,
            shear: us,
            slip,
            dissipated: committed.dissipated + work,
        };
        ContactResponse {
            normal,
            shear,
            history,
            stored: 0.5 * self.kn * un * un + 0.5 * self.ks * elastic * elastic,
            dissipated: work,
            bond_dissipated: 0.0,
            failure: None,
        }
    }
}
