//! The `[interface.law]`-style table of a scene: `type` (`"linear"`, `"bilinear"`,
//! `"exponential"`, `"bpm"`, …) plus that law's parameters (see each law's `*Params`).
//!
//! The laws are listed once, in [`LawSpec`]'s `law_spec!` below: a `type` name, a variant
//! and the law's parameters (which implement [`LawParams`]). Everything that dispatches on the
//! law is generated from that list.

use super::params::LawParams;
use super::CohesiveLaw;

/// A law `fpz` knows: its `type` name and whether it is set by f_t and G_F.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct LawKind {
    pub name: &'static str,
    /// See [`LawParams::HAS_STRENGTH_AND_ENERGY`].
    pub has_strength_and_energy: bool,
}

/// Declares [`LawSpec`] from the list of laws `"type" => Variant(Params)`, in the order
/// error messages list them.
macro_rules! law_spec {
    ($($name:tt => $variant:ident($params:ty),)*) => {
        /// A cohesive law as written in a scene file.
        #[derive(Clone, Debug, PartialEq, serde::Deserialize)]
        #[serde(tag = "type", deny_unknown_fields)]
        pub enum LawSpec {
            $(
                #[serde(rename = $name)]
                $variant($params),
            )*
        }

        impl LawSpec {
            /// Every law, in the order of the list.
            pub const KINDS: &'static [LawKind] = &[$(LawKind {
                name: $name,
                has_strength_and_energy: <$params as LawParams>::HAS_STRENGTH_AND_ENERGY,
            },)*];

            /// The law's name as written in `type`.
            pub fn name(&self) -> &'static str {
                match self {
                    $(LawSpec::$variant(_) => $name,)*
                }
            }

            /// Build the law; `default_penalty` (MPa/mm, e.g. from E/h) is used when the scene
            /// gives no penalty (ignored by `bpm`, whose `kn` is required).
            pub fn build(&self, default_penalty: f64) -> Result<Box<dyn CohesiveLaw>, String> {
                match self {
                    $(LawSpec::$variant(p) => p.build_law(default_penalty),)*
                }
            }

            /// The penalty K_n the scene gives (MPa/mm), if any.
            pub fn penalty(&self) -> Option<f64> {
                match self {
                    $(LawSpec::$variant(p) => p.penalty(),)*
                }
            }

            /// (f_t, G_F) as the scene gives them; `None` for a law without them (`bpm`).
            pub fn strength_and_energy(&self) -> Option<(f64, f64)> {
                match self {
                    $(LawSpec::$variant(p) => p.strength_and_energy(),)*
                }
            }

            /// The same law with f_t and G_F replaced (a law without them is left as it is).
            pub fn with_strength_and_energy(&self, ft: f64, gf: f64) -> LawSpec {
                let mut s = self.clone();
                match &mut s {
                    $(LawSpec::$variant(p) => p.set_strength_and_energy(ft, gf),)*
                }
                s
            }
        }
    };
}

law_spec! {
    "linear" => Linear(super::linear::LinearParams),
    "bilinear" => Bilinear(super::bilinear::BilinearParams),
    "exponential" => Exponential(super::exponential::ExponentialParams),
    "bpm" => Bpm(super::bpm::BpmParams),
}
