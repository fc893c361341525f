//! Particle scenes: the bonded particle model (BPM, docs/BPM.md) of a notched beam in three-
//! point bending. A scene is a particle scene when it has a `[particles]` table; it has no
//! mesh and no material (the disks and their contact law are the material). Every table
//! denies unknown keys; values may carry units as in FE scenes.
//!
//! ```toml
//! title = "…"
//! thickness = "30.9 mm"          # B: loads and energies are per unit thickness times B
//!
//! [particles]                    # the disks
//! r_min = "0.3 mm"
//! r_max = "0.4 mm"               # radii uniform in [r_min, r_max]
//! seed = 1                       # SplitMix64 seed: the same seed, the same packing
//! density = "2650 kg/m3"
//!
//! [particles.beam]               # the FE generator's keys and CN5-1 defaults
//! length = "160 mm"  height = "62.46 mm"  span = "146.8 mm"
//! notch_length = "3.44 mm"  notch_width = "2 mm"
//! pin_radius = "5 mm"  support_radius = "5 mm"   # the rigid loading pin and supports
//! body_stiffness = "10 GPa"      # their penalty stiffness (default: the law's K_n)
//!
//! [particles.genesis]            # a packed cell (radius expansion), tiled by mirror copies
//! pressure = "10 MPa"            # target Love pressure of the cell (per unit thickness)
//! tolerance = 0.05               # |p − p_t| ≤ tolerance p_t
//! cell_particles = 2000          # disks in the cell
//! friction = 0.0                 # μ during packing (0: the densest random packing)
//! stiffness = "10 GPa"           # K_n during packing (default: the law's K_n; K_s in the
//!                                # law's ratio): the packing does not change with the law
//! gap_tolerance = "3e-4 mm"      # pairs with gap ≤ this are bonded (≤ ½ n_b/K_n;
//!                                # default the smaller of 1e-3 r_min and ½ n_b/K_n)
//! min_contacts = 2               # floaters (fewer contacts) are removed
//!
//! [particles.law]                # per unit thickness (docs/BPM.md): K in N/mm per mm of
//! kn = "10 GPa"                  # thickness per mm of overlap = MPa; n_b, s_b in N/mm
//! ks = "2.5 GPa"                 # per mm of thickness ("690 N/m" = 0.69 N/mm)
//! nb = "0.5 N/mm"
//! sb = "5 N/mm"
//! knp = "0.05 GPa"               # slope of the normal bond's linear softening
//! friction = 0.5                 # Coulomb μ after failure
//!
//! [analysis]
//! control = "cmod"               # "cmod" (servo on the notch mouth) or "pin" (pin velocity)
//! rate = "20 mm/s"               # of CMOD or of the pin's displacement
//! fast_rate = "40 mm/s"          # before the switch to `rate` (default: `rate` throughout)
//! switch_dissipation = 0.06      # switch when the bonds' dissipation exceeds this fraction of
//!                                # the external work (or switch_tangent = f: the load–CMOD
//!                                # tangent over τ below f of the elastic one; or
//!                                # switch_load = "500 N")
//! post_peak_rate = "10 mm/s"     # once the load has fallen below post_peak_fraction
//! post_peak_fraction = 0.9       # of the peak (default: `rate` to the end)
//! stop_load_fraction = 0.2       # after the peak, stop below this fraction of it
//! damping = 0.7                  # local non-viscous damping α
//! time_step_factor = 0.5         # Δt = factor × Δt_crit
//! solver = "static"              # "explicit" (default: central differences, the servo above)
//!                                # or "static" (each increment in static equilibrium,
//!                                # `bpm::static_step`; the keys of the explicit dynamics —
//!                                # fast_rate, switch_*, post_peak_rate — do not apply, and
//!                                # `rate` only sets the time column)
//! step = "0.5 um"                # static: the increment of the controlled quantity
//! min_step = "0.01 um"           # static: the smallest after halvings (default step/256)
//! equilibrium_tolerance = 1e-8   # static: the largest unbalanced-force ratio
//! max_iterations = 30            # static: Newton iterations per attempt
//! max_breaks = 10                # static: bonds one increment may break before it is halved
//! linear_solver = "auto"         # static: "direct" (sparse factorization), "multigrid"
//!                                # (GMRES on smoothed aggregation), or "auto" (direct below
//!                                # 500 000 unknowns)
//! body_contact = "vertical"      # static: "exact" (default: frictionless cylinders, each
//!                                # seated where its horizontal force vanishes) or "vertical"
//!                                # (from the first increment each body acts on the disks near
//!                                # it then by vertical springs, `bpm::supports`: an ideal
//!                                # roller, which cannot jump from seat to seat)
//! far_field_band = "3 mm"        # static: condense the elastic far field beyond |x| > band
//!                                # (and the supports' islands) once, at rest, onto its layer
//!                                # (`bpm::condensed_beam`); default: the whole beam
//! far_field_island = "10 mm"     # static: the supports' live islands reach this beyond R_s
//! far_field_pieces = 4           # static: pieces per side of that condensation
//!
//! [output]
//! record_every = 200             # integrator steps between rows of curve.csv
//! vtk_every = 10                 # rows between particle/bond .vtu (0: none)
//! ```

use super::measures::{Density, Measure, Speed};
use crate::error::{Error, Result};
use crate::mesh::generate::BeamSpec;
use crate::units::{EnergyPerArea, Force, Length, Stress};
use serde::Deserialize;
use std::path::Path;

/// A particle scene (see the module documentation).
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ParticleScene {
    /// A name for reports.
    #[serde(default)]
    pub title: String,
    /// Out-of-plane thickness B (mm).
    pub thickness: Length,
    pub particles: ParticlesSpec,
    pub analysis: ParticleAnalysisSpec,
    #[serde(default)]
    pub output: ParticleOutputSpec,
    /// The scene's TOML text as parsed (for reports); not a TOML key.
    #[serde(skip)]
    pub source: String,
    /// Where the scene came from (for messages); not a TOML key.
    #[serde(skip)]
    pub origin: String,
}

/// `[particles]`: the disks, the beam they fill, genesis and the contact law.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ParticlesSpec {
    pub r_min: Length,
    pub r_max: Length,
    #[serde(default = "seed")]
    pub seed: u64,
    #[serde(default = "density")]
    pub density: Density,
    #[serde(default)]
    pub beam: ParticleBeamSpec,
    pub genesis: GenesisSpec,
    pub law: ParticleLawSpec,
}

fn seed() -> u64 {
    1
}
fn density() -> Density {
    // Quartz grains (Berea sandstone): 2650 kg/m³; it sets the time scale only.
    Measure(2.65e-9)
}

/// `[particles.beam]`: the FE generator's geometry keys (defaults: CN5-1) and the rigid
/// loading pin and supports.
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ParticleBeamSpec {
    pub length: Option<Length>,
    pub height: Option<Length>,
    pub span: Option<Length>,
    pub notch_length: Option<Length>,
    pub notch_width: Option<Length>,
    /// Radius of the loading pin at x = 0 on the top face.
    pub pin_radius: Option<Length>,
    /// Radius of the two supports at x = ±span/2 under the bottom face.
    pub support_radius: Option<Length>,
    /// Penalty stiffness of the pin's and the supports' contacts (default: the law's K_n).
    pub body_stiffness: Option<Stress>,
}

/// The beam's geometry in mm, defaults filled in.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BeamGeometry {
    pub length: f64,
    pub height: f64,
    pub span: f64,
    pub notch_length: f64,
    pub notch_width: f64,
    pub pin_radius: f64,
    pub support_radius: f64,
    pub body_stiffness: Option<f64>,
}

/// Default radius of the pin and the supports (mm).
pub const RIG_RADIUS: f64 = 5.0;

impl ParticleBeamSpec {
    pub fn geometry(&self) -> BeamGeometry {
        let d = BeamSpec::cn5_1();
        let v = |q: Option<Length>, dflt: f64| q.map_or(dflt, |q| q.0);
        BeamGeometry {
            length: v(self.length, d.length),
            height: v(self.height, d.height),
            span: v(self.span, d.span),
            notch_length: v(self.notch_length, d.notch_length),
            notch_width: v(self.notch_width, d.notch_width),
            pin_radius: v(self.pin_radius, RIG_RADIUS),
            support_radius: v(self.support_radius, RIG_RADIUS),
            body_stiffness: self.body_stiffness.map(|k| k.0),
        }
    }
}

/// `[particles.genesis]`: the packed cell and the filling of the beam (src/bpm/genesis.rs,
/// src/bpm/specimen.rs).
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GenesisSpec {
    /// Target isotropic (Love) pressure of the cell, per unit thickness (MPa).
    pub pressure: Stress,
    /// Relative tolerance on the pressure.
    #[serde(default = "pressure_tolerance")]
    pub tolerance: f64,
    /// Disks in the packed cell that tiles the beam.
    #[serde(default = "cell_particles")]
    pub cell_particles: usize,
    /// Friction coefficient during packing.
    #[serde(default)]
    pub friction: f64,
    /// The contact stiffness K_n during packing (default: the law's K_n). Genesis is a
    /// dynamic run whose path depends on K_n, so another K_n is another realization of the
    /// packing; a fixed genesis stiffness keeps the packing while the law changes (what
    /// `fpz calibrate-bpm` fits on).
    pub stiffness: Option<Stress>,
    /// Bond gap tolerance g_b (default 1e-3 r_min).
    pub gap_tolerance: Option<Length>,
    /// Fewest contacts a disk may keep.
    #[serde(default = "min_contacts")]
    pub min_contacts: usize,
    /// Largest number of integrator steps genesis may take.
    #[serde(default = "genesis_steps")]
    pub max_steps: usize,
}

fn pressure_tolerance() -> f64 {
    0.05
}
fn cell_particles() -> usize {
    2000
}
fn min_contacts() -> usize {
    // 3 removes a quarter of the disks of a 0.92 MPa packing in cascades.
    2
}
fn genesis_steps() -> usize {
    2_000_000
}

/// `[particles.law]`: the contact and bond law per unit thickness (src/bpm/contact.rs).
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ParticleLawSpec {
    /// K_n, K_s (MPa: N/mm of force per mm of overlap per mm of thickness).
    pub kn: Stress,
    pub ks: Stress,
    /// n_b, s_b (N/mm: N per mm of thickness).
    pub nb: EnergyPerArea,
    pub sb: EnergyPerArea,
    /// K_np, the slope of the normal bond's softening (MPa).
    pub knp: Stress,
    /// μ after failure.
    pub friction: f64,
}

/// The control of a particle run.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ParticleControl {
    /// The notch mouth opens at `rate` (a servo on the pin).
    Cmod,
    /// The pin moves down at `rate`.
    Pin,
}

/// `[analysis]` of a particle scene.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ParticleAnalysisSpec {
    #[serde(default = "cmod")]
    pub control: ParticleControl,
    /// Rate of the controlled quantity (mm/s).
    pub rate: Speed,
    /// Stop when the load falls below this fraction of the peak after the peak.
    #[serde(default = "stop_fraction")]
    pub stop_load_fraction: f64,
    /// Stop at this CMOD.
    pub max_cmod: Option<Length>,
    /// Largest number of integrator steps of the loading (a stopped run resumes with more;
    /// static: the increments plus the explicit steps of the settlings).
    #[serde(default = "max_steps")]
    pub max_steps: usize,
    /// Local non-viscous damping α.
    #[serde(default = "damping")]
    pub damping: f64,
    /// Δt = factor × Δt_crit.
    #[serde(default = "time_step_factor")]
    pub time_step_factor: f64,
    /// The rate before the switch to `rate` (≥ `rate`; absent: `rate` from the start).
    pub fast_rate: Option<Speed>,
    /// The switch's trigger, at most one of the three (with `fast_rate`; none given: the
    /// dissipation at [`DEFAULT_SWITCH_DISSIPATION`]): the load–CMOD tangent over one servo
    /// time constant below this fraction of the elastic one …
    pub switch_tangent: Option<f64>,
    /// … the bonds' dissipation above this fraction of the external work …
    pub switch_dissipation: Option<f64>,
    /// … the bonds' share of the external work over one servo time constant above this …
    pub switch_dissipation_share: Option<f64>,
    /// … or the load above this.
    pub switch_load: Option<Force>,
    /// The rate once the load has fallen below `post_peak_fraction` of the peak (absent:
    /// `rate` to the end).
    pub post_peak_rate: Option<Speed>,
    #[serde(default = "post_peak_fraction")]
    pub post_peak_fraction: f64,
    /// Density scaling of the masses (≥ 1; Δt grows by its square root).
    #[serde(default = "one")]
    pub mass_scale: f64,
    /// The CMOD servo's time constant in wave transits of the span (20: 4 and 10 oscillated
    /// on a 24 × 12 mm beam, and 4 kept the scaled CN5-1's pin force swinging by ±4 %
    /// around the reactions at the bending period; docs/BPM.md, "Control").
    #[serde(default = "servo_transits")]
    pub servo_transits: f64,
    /// Before loading, the specimen relaxes to this unbalanced-force ratio, in at most
    /// `relax_steps` steps.
    #[serde(default = "relax_tolerance")]
    pub relax_tolerance: f64,
    #[serde(default = "relax_steps")]
    pub relax_steps: usize,
    /// Verlet skin of the contact list (default 0.1 r_min).
    pub skin: Option<Length>,
    /// The integration of the loading: explicit dynamics (default) or static equilibrium.
    #[serde(default)]
    pub solver: ParticleSolverKind,
    /// Static: the increment of the controlled quantity (required), the smallest after
    /// halvings (default step/256), the equilibrium tolerance, Newton's iterations per
    /// attempt, the bonds one increment may break before it is halved.
    pub step: Option<Length>,
    pub min_step: Option<Length>,
    #[serde(default = "equilibrium_tolerance")]
    pub equilibrium_tolerance: f64,
    #[serde(default = "max_iterations")]
    pub max_iterations: usize,
    #[serde(default = "max_breaks")]
    pub max_breaks: usize,
    /// Static: the linear solves' backend (default auto: direct below
    /// `bpm::tangent_solver::AUTO_MULTIGRID` unknowns, multigrid above).
    pub linear_solver: Option<crate::bpm::tangent_solver::LinearSolverKind>,
    /// Static: how the bodies act on the disks (default exact; "vertical" from the first
    /// increment on, `bpm::supports`).
    pub body_contact: Option<crate::bpm::supports::BodyContact>,
    /// Static: the half-width of the live band whose far field is condensed
    /// (`bpm::condensed_beam`), and the condensation's pieces per side (default 4).
    pub far_field_band: Option<Length>,
    pub far_field_island: Option<Length>,
    pub far_field_pieces: Option<usize>,
    /// Quasi-static near the peak: |P − ΣR|/P at most this …
    #[serde(default = "quasi_static_limit")]
    pub max_force_imbalance: f64,
    /// … and the kinetic over the stored energy at most this.
    #[serde(default = "quasi_static_limit")]
    pub max_kinetic_ratio: f64,
}

fn cmod() -> ParticleControl {
    ParticleControl::Cmod
}

/// How a particle run integrates the loading.
#[derive(Clone, Copy, Debug, Default, Deserialize, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ParticleSolverKind {
    /// Central differences with local damping (`bpm::integrator`), driven by the servo.
    #[default]
    Explicit,
    /// Static equilibrium at each increment of the controlled quantity (`bpm::static_step`).
    Static,
}

/// The static step's default equilibrium tolerance (an unbalanced-force ratio: with it the
/// pin force and the support reactions agree within about 1e-6, tests/bpm_static.rs).
pub const DEFAULT_EQUILIBRIUM_TOLERANCE: f64 = 1e-8;

fn equilibrium_tolerance() -> f64 {
    DEFAULT_EQUILIBRIUM_TOLERANCE
}
fn max_iterations() -> usize {
    30
}
fn max_breaks() -> usize {
    10
}
fn stop_fraction() -> f64 {
    0.2
}
fn max_steps() -> usize {
    10_000_000
}
fn damping() -> f64 {
    crate::bpm::integrator::DEFAULT_DAMPING
}
fn time_step_factor() -> f64 {
    0.5
}
/// The switch's default trigger: the bonds' dissipation since the start of loading above this
/// fraction of the external work (docs/BPM.md, "Loading schedules": from 40 mm/s it switched
/// at 0.80 and 0.85 of the peak of a 24 × 12 and a 48 × 24 mm beam, whose slow rates then
/// reached the slow ramps' peaks within +0.6 % and −0.2 %).
pub const DEFAULT_SWITCH_DISSIPATION: f64 = 0.06;

/// The switch of a scene: its trigger.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SwitchKey {
    Tangent(f64),
    Dissipation(f64),
    Load(f64),
    DissipationShare(f64),
}

fn post_peak_fraction() -> f64 {
    0.9
}
fn one() -> f64 {
    1.0
}
fn servo_transits() -> f64 {
    20.0
}
fn relax_tolerance() -> f64 {
    1e-3
}
fn relax_steps() -> usize {
    200_000
}
fn quasi_static_limit() -> f64 {
    // The issue's 1 % for the pin force against the reactions.
    0.01
}

/// `[output]` of a particle scene.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ParticleOutputSpec {
    /// Integrator steps between two recorded rows (curve.csv, quasi_static.csv, …).
    #[serde(default = "record_every")]
    pub record_every: usize,
    /// A particle and a bond .vtu every `vtk_every`-th recorded row (0 = none; when > 0 the
    /// peak and the last row are always written).
    #[serde(default = "vtk_every")]
    pub vtk_every: usize,
}

fn record_every() -> usize {
    200
}
fn vtk_every() -> usize {
    10
}

impl Default for ParticleOutputSpec {
    fn default() -> Self {
        ParticleOutputSpec {
            record_every: record_every(),
            vtk_every: vtk_every(),
        }
    }
}

impl ParticleScene {
    /// Parse a particle scene from TOML text; `origin` names it in errors.
    pub fn parse(text: &str, origin: &str) -> Result<ParticleScene> {
        let mut scene: ParticleScene = super::from_toml(text, origin)?;
        scene.source = text.to_string();
        scene.origin = origin.to_string();
        scene.check()?;
        Ok(scene)
    }

    pub fn load(path: &Path) -> Result<ParticleScene> {
        let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
        ParticleScene::parse(&text, &path.display().to_string())
    }

    /// The Verlet skin of the loading (mm).
    pub fn skin(&self) -> f64 {
        self.analysis
            .skin
            .map_or(0.1 * self.particles.r_min.0, |s| s.0)
    }

    /// The bond gap tolerance g_b (mm): by default 1e-3 r_min, at most ½ δ_0 = ½ n_b/K_n
    /// (`bpm::genesis::check_gap_tolerance`).
    pub fn gap_tolerance(&self) -> f64 {
        let p = &self.particles;
        let half_onset = crate::bpm::genesis::MAX_GAP_FRACTION * p.law.nb.0 / p.law.kn.0;
        p.genesis
            .gap_tolerance
            .map_or((1e-3 * p.r_min.0).min(half_onset), |g| g.0)
    }

    /// The switch from `fast_rate` to `rate`: `None` without a fast rate.
    pub fn switch(&self) -> Option<SwitchKey> {
        let a = &self.analysis;
        a.fast_rate?;
        Some(if let Some(f) = a.switch_tangent {
            SwitchKey::Tangent(f)
        } else if let Some(p) = a.switch_load {
            SwitchKey::Load(p.0)
        } else if let Some(f) = a.switch_dissipation_share {
            SwitchKey::DissipationShare(f)
        } else {
            SwitchKey::Dissipation(a.switch_dissipation.unwrap_or(DEFAULT_SWITCH_DISSIPATION))
        })
    }

    /// The schedule's keys: a fast rate ≥ the rate, one trigger at most and only with a fast
    /// rate, fractions in (0, 1), a positive switch load and post-peak rate.
    fn check_schedule(&self) -> Result<()> {
        let origin = &self.origin;
        let bad = |m: String| Err(Error::input(format!("{origin}: {m}")));
        let a = &self.analysis;
        let triggers: Vec<&str> = [
            ("analysis.switch_tangent", a.switch_tangent.is_some()),
            (
                "analysis.switch_dissipation",
                a.switch_dissipation.is_some(),
            ),
            ("analysis.switch_load", a.switch_load.is_some()),
            (
                "analysis.switch_dissipation_share",
                a.switch_dissipation_share.is_some(),
            ),
        ]
        .iter()
        .filter(|(_, given)| *given)
        .map(|(k, _)| *k)
        .collect();
        if triggers.len() > 1 {
            return bad(format!(
                "{} are exclusive: give one trigger of the switch",
                triggers.join(" and ")
            ));
        }
        match a.fast_rate {
            None => {
                if let Some(k) = triggers.first() {
                    return bad(format!(
                        "{k} needs analysis.fast_rate (the rate before the switch)"
                    ));
                }
            }
            Some(f) => {
                if !(f.0.is_finite() && f.0 >= a.rate.0) {
                    return bad(format!(
                        "analysis.fast_rate must be ≥ analysis.rate ({} mm/s), got {} mm/s",
                        a.rate.0, f.0
                    ));
                }
            }
        }
        for (key, v) in [
            ("analysis.switch_tangent", a.switch_tangent),
            ("analysis.switch_dissipation", a.switch_dissipation),
            (
                "analysis.switch_dissipation_share",
                a.switch_dissipation_share,
            ),
            ("analysis.post_peak_fraction", Some(a.post_peak_fraction)),
        ] {
            if let Some(v) = v {
                if !(v.is_finite() && v > 0.0 && v < 1.0) {
                    return bad(format!("{key} must be in (0, 1), got {v}"));
                }
            }
        }
        for (key, v) in [
            ("analysis.switch_load", a.switch_load.map(|p| p.0)),
            ("analysis.post_peak_rate", a.post_peak_rate.map(|r| r.0)),
        ] {
            if let Some(v) = v {
                if !(v.is_finite() && v > 0.0) {
                    return bad(format!("{key} must be > 0, got {v}"));
                }
            }
        }
        Ok(())
    }

    /// The static step's settings: `None` for the explicit solver; an input error naming the
    /// key for a missing `step` or a key of the explicit dynamics given to the static solver.
    pub fn static_settings(&self) -> Result<Option<crate::bpm::static_step::StaticSettings>> {
        let a = &self.analysis;
        let origin = &self.origin;
        if a.solver == ParticleSolverKind::Explicit {
            let keys = [
                ("analysis.step", a.step.is_some()),
                ("analysis.min_step", a.min_step.is_some()),
                ("analysis.linear_solver", a.linear_solver.is_some()),
                ("analysis.body_contact", a.body_contact.is_some()),
                ("analysis.far_field_band", a.far_field_band.is_some()),
                ("analysis.far_field_island", a.far_field_island.is_some()),
                ("analysis.far_field_pieces", a.far_field_pieces.is_some()),
            ];
            self.refuse_given(&keys, |key| {
                format!("{key} applies to solver = \"static\" (this scene's solver is explicit)")
            })?;
            return Ok(None);
        }
        let keys = [
            ("analysis.fast_rate", a.fast_rate.is_some()),
            ("analysis.post_peak_rate", a.post_peak_rate.is_some()),
            ("analysis.switch_tangent", a.switch_tangent.is_some()),
            (
                "analysis.switch_dissipation",
                a.switch_dissipation.is_some(),
            ),
            ("analysis.switch_load", a.switch_load.is_some()),
            (
                "analysis.switch_dissipation_share",
                a.switch_dissipation_share.is_some(),
            ),
        ];
        self.refuse_given(&keys, |key| {
            format!(
                "{key} is a key of the explicit dynamics; solver = \"static\" steps in \
                 equilibrium (remove it, or use solver = \"explicit\")"
            )
        })?;
        let step = a.step.ok_or_else(|| {
            Error::input(format!(
                "{origin}: solver = \"static\" needs analysis.step (the increment of the \
                 controlled quantity, e.g. step = \"0.5 um\")"
            ))
        })?;
        let settings = crate::bpm::static_step::StaticSettings {
            step: step.0,
            min_step: a.min_step.map_or(step.0 / 256.0, |m| m.0),
            max_iterations: a.max_iterations,
            tolerance: a.equilibrium_tolerance,
            max_breaks: a.max_breaks,
            linear_solver: a.linear_solver.unwrap_or_default(),
            body_contact: a.body_contact.unwrap_or_default(),
        };
        settings
            .check()
            .map_err(|e| Error::input(format!("{origin}: analysis: {e}")))?;
        Ok(Some(settings))
    }

    /// The condensation of the far field (`far_field_band`, static only): `None` for the whole
    /// beam; an input error naming the key out of range, or `far_field_island` or
    /// `far_field_pieces` without a band.
    pub fn far_field(&self) -> Result<Option<crate::bpm::condensed_beam::CondensationSettings>> {
        let a = &self.analysis;
        let origin = &self.origin;
        let Some(band) = a.far_field_band else {
            let keys = [
                ("analysis.far_field_island", a.far_field_island.is_some()),
                ("analysis.far_field_pieces", a.far_field_pieces.is_some()),
            ];
            self.refuse_given(&keys, |key| format!("{key} needs analysis.far_field_band"))?;
            return Ok(None);
        };
        self.static_settings()?;
        let settings = crate::bpm::condensed_beam::CondensationSettings {
            band: band.0,
            island: a.far_field_island.map_or(10.0, |l| l.0),
            pieces: a.far_field_pieces.unwrap_or(4),
        };
        settings
            .check()
            .map_err(|e| Error::input(format!("{origin}: analysis: {e}")))?;
        Ok(Some(settings))
    }

    /// Value checks, each naming the file and the key, in this order (the first that fails is
    /// reported). The contact law's own checks (through `bpm::contact::ContactLaw::new`) run
    /// when the run is planned.
    fn check(&self) -> Result<()> {
        self.check_positive_keys()?;
        self.check_radius_range()?;
        self.check_non_negative_keys()?;
        self.check_beam_proportions()?;
        self.check_genesis_tolerance()?;
        self.check_counts()?;
        self.check_loading_ranges()?;
        self.check_schedule()?;
        self.static_settings()?;
        self.far_field()?;
        if self.analysis.relax_steps == 0 {
            return self.invalid("analysis.relax_steps must be ≥ 1, got 0".into());
        }
        Ok(())
    }

    /// An input error naming the scene: "<origin>: <message>".
    fn invalid(&self, message: String) -> Result<()> {
        Err(Error::input(format!("{}: {message}", self.origin)))
    }

    /// An input error for the first of `keys` that the scene gives, worded by `why(key)`.
    fn refuse_given(&self, keys: &[(&str, bool)], why: impl Fn(&str) -> String) -> Result<()> {
        match keys.iter().find(|(_, given)| *given) {
            Some((key, _)) => self.invalid(why(key)),
            None => Ok(()),
        }
    }

    /// An input error naming `key` unless v > 0 (and finite).
    fn require_positive(&self, key: &str, v: f64) -> Result<()> {
        if v.is_finite() && v > 0.0 {
            Ok(())
        } else {
            Err(Error::input(format!(
                "{}: {key} must be > 0, got {v}",
                self.origin
            )))
        }
    }

    /// The lengths, moduli, strengths and tolerances that must be > 0.
    fn check_positive_keys(&self) -> Result<()> {
        let p = &self.particles;
        let g = p.beam.geometry();
        let law = &p.law;
        let a = &self.analysis;
        for (key, v) in [
            ("thickness", self.thickness.0),
            ("particles.r_min", p.r_min.0),
            ("particles.r_max", p.r_max.0),
            ("particles.density", p.density.0),
            ("particles.beam.length", g.length),
            ("particles.beam.height", g.height),
            ("particles.beam.span", g.span),
            ("particles.beam.pin_radius", g.pin_radius),
            ("particles.beam.support_radius", g.support_radius),
            ("particles.genesis.pressure", p.genesis.pressure.0),
            ("particles.law.kn", law.kn.0),
            ("particles.law.ks", law.ks.0),
            ("particles.law.nb", law.nb.0),
            ("particles.law.sb", law.sb.0),
            ("particles.law.knp", law.knp.0),
            ("analysis.rate", a.rate.0),
            ("analysis.time_step_factor", a.time_step_factor),
            ("analysis.servo_transits", a.servo_transits),
            ("analysis.relax_tolerance", a.relax_tolerance),
            ("analysis.skin", self.skin()),
            ("analysis.max_force_imbalance", a.max_force_imbalance),
            ("analysis.max_kinetic_ratio", a.max_kinetic_ratio),
        ] {
            self.require_positive(key, v)?;
        }
        Ok(())
    }

    /// r_max ≥ r_min.
    fn check_radius_range(&self) -> Result<()> {
        let p = &self.particles;
        if p.r_max.0 < p.r_min.0 {
            return self.invalid(format!(
                "particles.r_max ({} mm) must be ≥ particles.r_min ({} mm)",
                p.r_max.0, p.r_min.0
            ));
        }
        Ok(())
    }

    /// The notch's sizes, the friction coefficients and the bond gap tolerance: ≥ 0.
    fn check_non_negative_keys(&self) -> Result<()> {
        let p = &self.particles;
        let g = p.beam.geometry();
        for (key, v) in [
            ("particles.beam.notch_length", g.notch_length),
            ("particles.beam.notch_width", g.notch_width),
            ("particles.genesis.friction", p.genesis.friction),
            ("particles.law.friction", p.law.friction),
            ("particles.genesis.gap_tolerance", self.gap_tolerance()),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return self.invalid(format!("{key} must be ≥ 0, got {v}"));
            }
        }
        Ok(())
    }

    /// The notch smaller than the beam, the span shorter than it, a disk's diameter 2 r_max
    /// below its smaller side.
    fn check_beam_proportions(&self) -> Result<()> {
        let p = &self.particles;
        let g = p.beam.geometry();
        if g.notch_length >= g.height || g.notch_width >= g.length {
            return self.invalid(format!(
                "particles.beam: the notch ({} × {} mm) must be smaller than the beam ({} × {} mm)",
                g.notch_width, g.notch_length, g.length, g.height
            ));
        }
        if g.span >= g.length {
            return self.invalid(format!(
                "particles.beam.span ({} mm) must be shorter than the beam ({} mm)",
                g.span, g.length
            ));
        }
        if 2.0 * p.r_max.0 >= g.height.min(g.length) {
            return self.invalid(format!(
                "particles.r_max ({} mm) is too large for the {} × {} mm beam",
                p.r_max.0, g.length, g.height
            ));
        }
        Ok(())
    }

    /// The genesis pressure's relative tolerance in (0, 1).
    fn check_genesis_tolerance(&self) -> Result<()> {
        let tolerance = self.particles.genesis.tolerance;
        if !(tolerance > 0.0 && tolerance < 1.0) {
            return self.invalid(format!(
                "particles.genesis.tolerance must be in (0, 1), got {tolerance}"
            ));
        }
        Ok(())
    }

    /// The counts of disks, contacts, steps and rows, each at least its least value.
    fn check_counts(&self) -> Result<()> {
        let gen = &self.particles.genesis;
        for (key, v, least) in [
            ("particles.genesis.cell_particles", gen.cell_particles, 2),
            ("particles.genesis.min_contacts", gen.min_contacts, 1),
            ("particles.genesis.max_steps", gen.max_steps, 1),
            ("analysis.max_steps", self.analysis.max_steps, 1),
            ("output.record_every", self.output.record_every, 1),
        ] {
            if v < least {
                return self.invalid(format!("{key} must be ≥ {least}, got {v}"));
            }
        }
        Ok(())
    }

    /// The loading's ranges: the stop fraction and α in [0, 1), the time step factor ≤ 1,
    /// max_cmod and the bodies' stiffness > 0 when given, mass_scale ≥ 1.
    fn check_loading_ranges(&self) -> Result<()> {
        let a = &self.analysis;
        if !(0.0..1.0).contains(&a.stop_load_fraction) {
            return self.invalid(format!(
                "analysis.stop_load_fraction must be in [0, 1), got {}",
                a.stop_load_fraction
            ));
        }
        if !(0.0..1.0).contains(&a.damping) {
            return self.invalid(format!(
                "analysis.damping must be in [0, 1), got {}",
                a.damping
            ));
        }
        if a.time_step_factor > 1.0 {
            return self.invalid(format!(
                "analysis.time_step_factor must be ≤ 1 (a fraction of the critical time step), got {}",
                a.time_step_factor
            ));
        }
        if let Some(m) = a.max_cmod {
            self.require_positive("analysis.max_cmod", m.0)?;
        }
        if let Some(k) = self.particles.beam.geometry().body_stiffness {
            self.require_positive("particles.beam.body_stiffness", k)?;
        }
        if let Some(k) = self.particles.genesis.stiffness {
            self.require_positive("particles.genesis.stiffness", k.0)?;
        }
        if !(a.mass_scale.is_finite() && a.mass_scale >= 1.0) {
            return self.invalid(format!(
                "analysis.mass_scale must be ≥ 1, got {}",
                a.mass_scale
            ));
        }
        Ok(())
    }
}
