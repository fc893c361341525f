//! A law's scene parameters (the `[interface.law]` table without its `type`): what fpz asks of
//! them ([`LawParams`]) and the fields every softening law shares, declared once by
//! [`softening_law_params!`].
//!
//! A softening law is set by f_t, G_F and the penalty K_n plus the mixed-mode parameters K_s, β,
//! μ; the envelope may take more (the bilinear kink ratios). The shared fields cannot be one
//! struct flattened into each law's own (`#[serde(flatten)]`), because serde does not support
//! `flatten` together with `deny_unknown_fields`, which a scene file relies on to reject a
//! misspelt field: hence a macro that writes them into each law's struct, first and in this
//! order (the order serde lists them in "expected one of …").
//!
//! `bpm` is parameterised otherwise (its K_n `kn` is a required physical stiffness, K_s is
//! `ks`, μ defaults to 0.5, G_F is not an input) and declares its struct itself.

use super::common::{DamageLaw, Envelope};
use super::CohesiveLaw;
use crate::units::{Ratio, StiffnessPerArea};

/// What fpz needs from the scene parameters of a law.
pub trait LawParams {
    /// Whether the law is set by f_t and G_F, given as `ft` and `gf` with an optional
    /// `penalty` (so `fpz calibrate` can fit it). True for every law declared with
    /// `softening_law_params!`.
    const HAS_STRENGTH_AND_ENERGY: bool;
    /// The law; `default_penalty` (MPa/mm, e.g. from E/h) is the K_n used when the scene gives
    /// none.
    fn build_law(&self, default_penalty: f64) -> Result<Box<dyn CohesiveLaw>, String>;
    /// The penalty K_n the scene gives (MPa/mm), if any.
    fn penalty(&self) -> Option<f64>;
    /// (f_t, G_F) as the scene gives them, if they are parameters of the law.
    fn strength_and_energy(&self) -> Option<(f64, f64)>;
    /// The same parameters with f_t and G_F replaced (a law without them is left as it is).
    fn set_strength_and_energy(&mut self, ft: f64, gf: f64);
}

/// The part of a softening law's parameters that is its own: how they make its envelope.
pub trait SofteningParams {
    type Envelope: Envelope;
    /// The envelope for the penalty K_n = `penalty` (MPa/mm).
    fn envelope(&self, penalty: f64) -> Result<Self::Envelope, String>;
}

/// serde default for `beta`.
pub(super) fn default_beta() -> Ratio {
    crate::units::Quantity(1.0)
}

/// serde default for `mu`.
pub(super) fn default_mu() -> Ratio {
    crate::units::Quantity(0.0)
}

/// The penalty a scene gave, or the caller's default (from E/h).
pub(super) fn resolve_penalty(penalty: Option<StiffnessPerArea>, default_penalty: f64) -> f64 {
    penalty.map_or(default_penalty, |k| k.value())
}

/// The damage law of an envelope with the scene's mixed-mode parameters (K_s, β, μ).
pub(super) fn with_scene_mixed_mode<E: Envelope>(
    envelope: E,
    shear_stiffness: Option<StiffnessPerArea>,
    beta: Ratio,
    mu: Ratio,
) -> Result<DamageLaw<E>, String> {
    DamageLaw::from_envelope(
        envelope,
        shear_stiffness.map(|k| k.value()),
        beta.value(),
        mu.value(),
    )
}

/// Declares the scene parameters of a softening law: the struct with the shared fields `ft`,
/// `gf`, `penalty`, `shear_stiffness`, `beta`, `mu` followed by the law's own fields, its
/// typed `build`, and its [`LawParams`]. The law implements [`SofteningParams`] itself.
///
/// ```text
/// softening_law_params! {
///     /// Scene parameters of `type = "linear"`.
///     pub struct LinearParams {}
/// }
/// ```
macro_rules! softening_law_params {
    (
        $(#[$meta:meta])*
        pub struct $name:ident { $($own:tt)* }
    ) => {
        $(#[$meta])*
        #[derive(Clone, Debug, PartialEq, ::serde::Deserialize)]
        #[serde(deny_unknown_fields)]
        pub struct $name {
            /// f_t.
            pub ft: $crate::units::Stress,
            /// G_F.
            pub gf: $crate::units::EnergyPerArea,
            /// K_n; absent → the caller's default (from E/h).
            #[serde(default)]
            pub penalty: Option<$crate::units::StiffnessPerArea>,
            /// K_s; absent → β² K_n.
            #[serde(default)]
            pub shear_stiffness: Option<$crate::units::StiffnessPerArea>,
            #[serde(default = "crate::cohesive::params::default_beta")]
            pub beta: $crate::units::Ratio,
            #[serde(default = "crate::cohesive::params::default_mu")]
            pub mu: $crate::units::Ratio,
            $($own)*
        }

        impl $name {
            /// The law: the envelope for K_n (the scene's, else `default_penalty`) with the
            /// scene's K_s, β, μ.
            pub fn build(
                &self,
                default_penalty: f64,
            ) -> Result<
                $crate::cohesive::DamageLaw<
                    <Self as $crate::cohesive::params::SofteningParams>::Envelope,
                >,
                String,
            > {
                let kn = $crate::cohesive::params::resolve_penalty(self.penalty, default_penalty);
                let envelope = $crate::cohesive::params::SofteningParams::envelope(self, kn)?;
                $crate::cohesive::params::with_scene_mixed_mode(
                    envelope,
                    self.shear_stiffness,
                    self.beta,
                    self.mu,
                )
            }
        }

        impl $crate::cohesive::params::LawParams for $name {
            const HAS_STRENGTH_AND_ENERGY: bool = true;
            fn build_law(
                &self,
                default_penalty: f64,
            ) -> Result<Box<dyn $crate::cohesive::CohesiveLaw>, String> {
                Ok(Box::new(self.build(default_penalty)?))
            }
            fn penalty(&self) -> Option<f64> {
                self.penalty.map(|k| k.value())
            }
            fn strength_and_energy(&self) -> Option<(f64, f64)> {
                Some((self.ft.0, self.gf.0))
            }
            fn set_strength_and_energy(&mut self, ft: f64, gf: f64) {
                (self.ft, self.gf) = ($crate::units::Quantity(ft), $crate::units::Quantity(gf));
            }
        }
    };
}
pub(super) use softening_law_params;
