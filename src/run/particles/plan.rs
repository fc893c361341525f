//! A particle scene turned into the BPM's typed inputs (the genesis cell, the beam to fill,
//! the contact laws) with what can be predicted without running: the counts, δ_c and the
//! time step. `fpz check` prints the plan; a run starts from it.
//!
//! # Predictions
//!
//! * Particles N ≈ (1 − φ) (L H − w a) / (π ⟨r²⟩), ⟨r²⟩ = (r_min² + r_min r_max + r_max²)/3
//!   for radii uniform in [r_min, r_max]; φ = [`ASSUMED_POROSITY`], the porosity measured on
//!   the packed beams of docs/BPM.md (0.216–0.226 for 9 622 and 39 035 disks).
//! * Bonds ≈ Z N / 2 with Z = [`ASSUMED_COORDINATION`] (3.81–3.83 measured there).
//! * δ_c = n_b/K_n + n_b/K_np (the opening at which a bond has softened to zero).
//! * Δt = f Δt_crit, Δt_crit = min(√(m/k_t), √(I/k_r)) for the smallest disk (m = ρ π r_min²,
//!   I = ½ m r_min²) with Z_max = 6 active contacts (the most a disk can touch among disks of
//!   its size or larger): k_t = 6 K_n, k_r = 6 K_s r_min² — the integrator's estimate
//!   (src/bpm/integrator.rs) at its densest, so the run's Δt is at least this.

use crate::bpm::contact::ContactLaw;
use crate::bpm::genesis::CellSpec;
use crate::bpm::schedule::{FastStage, PostPeakStage, RateSchedule, SwitchTrigger};
use crate::bpm::specimen::BeamSpec;
use crate::error::{Error, Result};
use crate::scene::particles::{BeamGeometry, ParticleScene, SwitchKey};
use serde::Serialize;
use std::f64::consts::PI;

/// Porosity of a packed beam assumed by the prediction of N (measured: docs/BPM.md).
pub const ASSUMED_POROSITY: f64 = 0.22;
/// Mean coordination number assumed by the prediction of the bonds (measured: docs/BPM.md).
pub const ASSUMED_COORDINATION: f64 = 3.82;
/// The most contacts one disk can have in the Δt estimate.
const MAX_CONTACTS: f64 = 6.0;

/// The typed inputs of a particle run.
#[derive(Clone, Debug)]
pub struct Plan {
    pub cell: CellSpec,
    pub beam: BeamSpec,
    pub geometry: BeamGeometry,
    /// The law of the loading run.
    pub law: ContactLaw,
    /// The law during packing (the run's stiffnesses, the genesis friction).
    pub genesis_law: ContactLaw,
    /// The loading's rate schedule (`[analysis]` fast_rate, switch_*, post_peak_*).
    pub schedule: RateSchedule,
    pub estimate: Estimate,
}

/// The schedule of a scene's `[analysis]`.
pub fn rate_schedule(scene: &ParticleScene) -> RateSchedule {
    let a = &scene.analysis;
    RateSchedule {
        fast: a
            .fast_rate
            .zip(scene.switch())
            .map(|(rate, key)| FastStage {
                rate: rate.0,
                trigger: match key {
                    SwitchKey::Tangent(f) => SwitchTrigger::Tangent(f),
                    SwitchKey::Dissipation(f) => SwitchTrigger::Dissipation(f),
                    SwitchKey::Load(p) => SwitchTrigger::Load(p),
                    SwitchKey::DissipationShare(f) => SwitchTrigger::DissipationShare(f),
                },
            }),
        post_peak: a.post_peak_rate.map(|r| PostPeakStage {
            rate: r.0,
            fraction: a.post_peak_fraction,
        }),
    }
}

/// The schedule in words, for `fpz check` and the run's report: "40 mm/s until the load–CMOD
/// tangent over τ < 0.5 of the elastic one, then 5 mm/s; 10 mm/s below 0.9 of the peak".
pub fn describe_schedule(schedule: &RateSchedule, rate: f64) -> String {
    let mut text = match schedule.fast {
        None => format!("{rate} mm/s"),
        Some(f) => {
            let until = match f.trigger {
                SwitchTrigger::Tangent(k) => {
                    format!("the load–CMOD tangent over τ < {k} of the elastic one")
                }
                SwitchTrigger::Dissipation(k) => {
                    format!("the bonds' dissipation > {k} of the external work")
                }
                SwitchTrigger::Load(p) => format!("the load > {p} N"),
                SwitchTrigger::DissipationShare(k) => {
                    format!("the bonds' share of the work over τ > {k}")
                }
            };
            format!("{} mm/s until {until}, then {rate} mm/s", f.rate)
        }
    };
    if let Some(p) = schedule.post_peak {
        text += &format!("; {} mm/s below {} of the peak", p.rate, p.fraction);
    }
    text
}

/// What the scene predicts before genesis.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct Estimate {
    pub particles: f64,
    pub bonds: f64,
    pub assumed_porosity: f64,
    pub assumed_coordination: f64,
    /// n_b / K_n (mm): the opening at the bond strength.
    pub strength_opening_mm: f64,
    /// δ_c (mm).
    pub critical_opening_mm: f64,
    /// Δt = f Δt_crit for the smallest disk with 6 contacts (s).
    pub time_step_s: f64,
    /// Increment of the controlled quantity (CMOD or pin) per integrator step: rate × Δt (mm).
    pub control_per_step_mm: f64,
}

/// The plan of a particle scene; a law or genesis parameter out of range is an input error
/// naming the scene and the key.
pub fn plan(scene: &ParticleScene) -> Result<Plan> {
    let origin = &scene.origin;
    let p = &scene.particles;
    let l = &p.law;
    let law = ContactLaw::new(l.kn.0, l.ks.0, l.nb.0, l.sb.0, l.knp.0, l.friction)
        .map_err(|e| Error::input(format!("{origin}: particles.law: {e}")))?;
    crate::bpm::genesis::check_gap_tolerance(scene.gap_tolerance(), &law)
        .map_err(|e| Error::input(format!("{origin}: particles.genesis.gap_tolerance: {e}")))?;
    // Genesis packs with its own K_n (default the law's), K_s in the law's ratio.
    let kg = p.genesis.stiffness.map_or(l.kn.0, |k| k.0);
    let ksg = l.ks.0 * kg / l.kn.0;
    let genesis_law = ContactLaw::new(kg, ksg, l.nb.0, l.sb.0, l.knp.0, p.genesis.friction)
        .map_err(|e| Error::input(format!("{origin}: particles.genesis: {e}")))?;
    let g = p.beam.geometry();
    let cell = CellSpec {
        count: p.genesis.cell_particles,
        r_min: p.r_min.0,
        r_max: p.r_max.0,
        seed: p.seed,
        pressure: p.genesis.pressure.0,
        tolerance: p.genesis.tolerance,
        density: p.density.0,
        max_steps: p.genesis.max_steps,
    };
    let beam = BeamSpec {
        length: g.length,
        height: g.height,
        notch_width: g.notch_width,
        notch_depth: g.notch_length,
        gap_tolerance: scene.gap_tolerance(),
        min_contacts: p.genesis.min_contacts,
        density: p.density.0,
        thickness: scene.thickness.0,
    };
    let (a, b) = (p.r_min.0, p.r_max.0);
    let mean_square = (a * a + a * b + b * b) / 3.0;
    let area = g.length * g.height - g.notch_width * g.notch_length;
    let particles = (1.0 - ASSUMED_POROSITY) * area / (PI * mean_square);
    let mass = p.density.0 * PI * a * a;
    let inertia = 0.5 * mass * a * a;
    let critical = (mass / (MAX_CONTACTS * law.kn()))
        .sqrt()
        .min((inertia / (MAX_CONTACTS * law.ks() * a * a)).sqrt());
    let time_step_s = scene.analysis.time_step_factor * critical;
    let estimate = Estimate {
        particles,
        bonds: 0.5 * ASSUMED_COORDINATION * particles,
        assumed_porosity: ASSUMED_POROSITY,
        assumed_coordination: ASSUMED_COORDINATION,
        strength_opening_mm: l.nb.0 / l.kn.0,
        critical_opening_mm: law.critical_opening(),
        time_step_s,
        control_per_step_mm: scene.analysis.rate.0 * time_step_s,
    };
    Ok(Plan {
        cell,
        beam,
        geometry: g,
        law,
        genesis_law,
        schedule: rate_schedule(scene),
        estimate,
    })
}
