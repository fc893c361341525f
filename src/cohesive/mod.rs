//! Traction–separation laws of the cohesive interface, one file each.
//!
//! A law is a pure function of the local jump δ = (δ_n, δ_t) (opening, sliding; mm) and the
//! committed history: it returns the traction t = (t_n, t_t) (MPa), the consistent tangent
//! ∂t/∂δ (MPa/mm), the trial history and the energy dissipated per unit area so far (N/mm).
//!
//! All laws are intrinsic: an initial penalty stiffness K_n (MPa/mm) up to the strength f_t,
//! then a softening envelope σ(κ) in the equivalent opening κ. Mixed mode enters through the
//! effective opening λ = √(⟨δ_n⟩² + β² δ_t²); damage is driven by κ = max λ over the history,
//! unloading and reloading are secant (towards the origin), compression is a penalty contact
//! (t_n = K_n δ_n for δ_n < 0), and a fully damaged point in compression carries Coulomb
//! friction |t_t| ≤ μ |t_n|.
//!
//! # Adding a law
//!
//! A file `foo.rs` with the envelope σ(κ) (`impl Envelope`), its scene parameters declared by
//! `softening_law_params! { pub struct FooParams { /* own fields */ } }` and
//! `impl SofteningParams for FooParams` (how they make the envelope); `pub mod foo;` below; and
//! one line `"foo" => Foo(super::foo::FooParams),` in the `law_spec!` list in `spec.rs`. A law
//! not set by f_t and G_F implements [`LawParams`] itself, as `bpm.rs` does.

pub mod bilinear;
pub mod bpm;
mod common;
pub mod exponential;
pub mod linear;
mod params;
pub mod spec;

pub(crate) use common::positive;
pub use common::{DamageLaw, Envelope};
pub use params::{LawParams, SofteningParams};
pub use spec::{LawKind, LawSpec};

/// State of one integration point that must survive from step to step.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct History {
    /// κ: the largest effective opening reached (mm). Damage is a function of κ.
    pub kappa: f64,
    /// Plastic (frictional) slip s_p (mm) of a fully damaged point in contact.
    pub slip: f64,
    /// Energy dissipated by friction so far per unit area (N/mm).
    pub friction_work: f64,
}

/// What a law returns for one jump.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Response {
    /// t = (t_n, t_t) in MPa.
    pub traction: [f64; 2],
    /// ∂t/∂δ, row i = component of t, column j = component of δ (MPa/mm).
    pub tangent: [[f64; 2]; 2],
    /// The history after this jump (to be committed when the step converges).
    pub history: History,
    /// Energy dissipated per unit area up to this state (N/mm): damage plus friction.
    pub dissipated: f64,
}

/// The state an integration point is in, as written to VTK and used for crack lengths.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PointState {
    /// Undamaged, in tension or unloaded (κ ≤ δ_0).
    Elastic = 0,
    /// Damaged but still transmitting traction (δ_0 < κ < δ_c): the process zone.
    Softening = 1,
    /// Fully damaged and open (κ ≥ δ_c, δ_n ≥ 0): a traction-free crack.
    TractionFree = 2,
    /// Closed (δ_n < 0): penalty contact.
    Contact = 3,
}

/// A traction–separation law. Implementations are pure: `eval` never mutates `self`.
pub trait CohesiveLaw: Send + Sync + std::fmt::Debug {
    /// Traction, tangent, trial history and dissipated energy for the jump δ given the
    /// committed history.
    fn eval(&self, jump: [f64; 2], committed: &History) -> Response;
    /// Tensile strength f_t (MPa).
    fn strength(&self) -> f64;
    /// Work of separation in pure mode I, ∫ t dδ from 0 to full separation (N/mm) = G_F.
    fn fracture_energy(&self) -> f64;
    /// Opening at which the traction first vanishes, δ_c (mm) (∞ for the exponential law:
    /// there δ_c is where the traction falls below 1e-3 f_t).
    fn critical_opening(&self) -> f64;
    /// Initial (penalty) normal stiffness K_n (MPa/mm).
    fn normal_stiffness(&self) -> f64;
    /// Classify a point by its jump and history.
    fn state(&self, jump: [f64; 2], history: &History) -> PointState;
}
