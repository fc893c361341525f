//! The three-point bending test of a bonded particle beam: rigid supports and a rigid loading
//! pin acting on the particles, pin-velocity or CMOD servo control, the state of every step
//! with its quasi-static evidence, breakages, and exact checkpoints.
//!
//! # Bodies
//!
//! Three rigid cylinders ([`Cylinder`], frictionless penalty contact of stiffness K_n): the
//! supports of radius R_s centred at x = ±S/2 below the beam, the pin of radius R_p at x = 0
//! above it, each placed so that it just touches the relaxed beam (no initial overlap). The
//! supports are fixed in y; the pin moves vertically with the control's velocity. All three
//! seat themselves in x: each starts in a valley of the face near its nominal x, touching two
//! disks ([`seated_place`]; on top of a single disk a frictionless body is unstable in x), and
//! moves each step by an over-damped update that drives its horizontal force to zero
//! ([`Cylinder::seating_move`]), so that a ragged face's inclined contacts put no horizontal
//! couple on the beam. As the FE beam's pin–roller pair (u_x = 0 at the left
//! support), the disk that touches the left support (the anchor) holds its horizontal
//! velocity at zero: frictionless bodies alone would leave the beam's horizontal translation
//! free; with seated bodies it carries no force at rest. A static test may instead freeze the
//! bodies' contact when its loading starts (`supports`, "Vertical contact": each body acts on
//! the disks near it then by vertical springs, carries no horizontal force, and its c_x stays
//! where it is). Load and
//! reactions are the bodies' contact forces: P = −B Σ_p F_{p,y}(pin),
//! R_k = B Σ_p F_{p,y}(support k) (N). No particle is clamped: the beam may rotate on the
//! supports, the crack may open at the bottom face, as on the rollers of the experiment.
//!
//! A disk that a body touches does not rotate (its ω is held at 0 while the contact lasts):
//! the surface disks of a fill often have only two bonds, and a disk–disk contact does not
//! resist rolling, so a lone surface disk under the pin or on a support would roll out of
//! the contact (measured: a bottom disk on a support turned 0.04 rad and slid 6 µm away
//! while the beam sank). Rough steel bodies on rock hold the grains they touch; the held
//! rotation does not restrain the beam (the contact stays frictionless), and the rotational
//! energy of a disk caught spinning, ½ I ω², is counted in `dissipated_friction`.
//!
//! # Start
//!
//! The filled specimen is not in equilibrium at its cut faces (the tiling's mirror neighbours
//! are gone); it is first relaxed with no body present (local damping α) until the
//! unbalanced-force ratio is ≤ `relax_tolerance` (with α = max(α, 0.7), so that an undamped
//! test can start from rest too). Those positions are the reference x_ref of
//! every displacement.
//!
//! # Control
//!
//! * Pin velocity: the pin moves down at v = `rate` (mm/s).
//! * CMOD: the commanded CMOD grows at `rate` (mm/s); a PI servo ([`CmodServo`]) sets the pin
//!   velocity. For the first 2τ (τ the servo's time constant) the pin moves at a fixed speed
//!   rate/g₀ (g₀ = ½, a three-point beam's typical CMOD per pin travel) while the contacts
//!   with the bodies settle, then the servo takes over with the measured g = CMOD/δ_pin of
//!   that phase (kept in [0.05, 5]), the target starting at the CMOD reached. Its speed is
//!   capped at 20 × the schedule's largest rate / g.
//! * The rate follows the spec's [`RateSchedule`] (`schedule.rs`): a fast rate until a
//!   latched trigger fires (the load–CMOD tangent over τ below a fraction of the elastic one,
//!   the bonds' dissipation above a fraction of the external work, or a load), then the
//!   nominal `rate`, and optionally a post-peak rate once the load has fallen below a
//!   fraction of its largest value. The windows of the tangent are τ long (one servo time
//!   constant, rounded to steps) and begin when the servo takes over.
//! * Density scaling: the masses are multiplied by `mass_scale` (≥ 1), which lengthens the
//!   critical time step by √mass_scale. For a quasi-static test only the ratio of the loading
//!   rate to the wave speed matters; it is recorded in the spec.
//!
//! # State of a step (all per the whole thickness B: forces in N, energies in N·mm)
//!
//! The state is that of the last force evaluation, at x_n and pin centre c_n (the particles
//! then hold x_{n+1}). With the per-unit-thickness sums of the integrator:
//! * `load` P = −B Σ F_y(pin), `reactions` R_k = B Σ F_y(support k);
//! * `pin_displacement` δ_pin = c_y(0) − c_y(n) (down positive), `cmod`, `deflection` (the
//!   gauges, [`Gauges`]);
//! * `kinetic` K = B (½ Σ m v_{n−½}·v_{n+½} + ½ Σ I ω_{n−½} ω_{n+½});
//! * `stored` U = B (Σ_contacts W_e(x_n) + Σ_bodies ½ k δ²) − U_0: the energy the loading
//!   stored, U_0 = B Σ_contacts W_e of the relaxed specimen (the prestress locked in at
//!   genesis, [`BeamTest::locked_in_energy`]);
//! * `dissipated_softening` = B Σ_steps Σ_contacts (ΔD_b + release at breakage),
//!   `dissipated_friction` = B Σ (ΔD − that) (Coulomb sliding and detachment releases);
//! * `damping_work` = B Σ_steps Σ α |F_k| sign(v_{n−½,k}) v̄_k Δt;
//! * `external_work` W = B Σ_steps ½ (G_n + G_{n−1})·(c_n − c_{n−1}), G = Σ_p F_p(pin) the
//!   pin's force on the particles: the work of the pin's prescribed motion by the trapezoidal
//!   rule, the same rule by which the leapfrog's K_n (product form) takes up the work of the
//!   forces on the particles, so that the ledger is exact for a quadratic penalty (a one-sided
//!   rule, U_pin(x_n, c_n) − U_pin(x_n, c_{n−1}), leaves ½ k (v Δt)² per step and contact —
//!   measured, it grows as v² × steps), summed over the three bodies (the seating moves in x
//!   take work out of the beam: G_x Δc_x = −β F_x²/(k N) ≤ 0);
//! * `body_horizontal` F_x = B Σ_p (−F_{p,x}) on each body (N), `anchor_force` the horizontal
//!   force that holds the anchor, −B ΣF_x on it (N), after the last step of an `advance`;
//! * balance: W = K + U + D_softening + D_friction + W_damping up to the leapfrog's error
//!   (all counted from the start of loading);
//! * `bonds_broken` [tensile, shear] so far, `bonds_softening` (bonded, κ > δ_0, counted at
//!   the end of an `advance`),
//!   `unbalanced_force_ratio` (mean |ΣF_p| / mean |F_c|, [`StepReport::unbalanced_ratio`]).

use super::checkpoint::{Decoder, Encoder};
use super::contact::{ContactHistory, ContactLaw, Failure};
use super::crack_state::contact_point;
use super::foundation::Foundation;
use super::gauges::{GaugeGeometry, Gauges};
use super::integrator::{critical_time_step_with, Integrator, StepReport, DEFAULT_DAMPING};
use super::neighbours::{gap, ContactList};
use super::particles::Particles;
use super::schedule::{Observation, RateSchedule, ScheduleState};
use super::servo::CmodServo;
use super::specimen::Specimen;
use super::static_lattice::{BodyDof, BEAM_BODY_DOFS};
use super::supports::{seated_place, touching_height, Cylinder};
use crate::error::{Error, Result};
use std::io::{Read, Write};

/// How the test is driven.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BpmControl {
    /// The pin moves down at `rate` (mm/s).
    PinVelocity,
    /// The CMOD grows at `rate` (mm/s) (servo).
    Cmod,
}

/// The loading of a beam test.
#[derive(Clone, Debug, PartialEq)]
pub struct LoadingSpec {
    /// Support span S (mm), the supports at x = ±S/2.
    pub span: f64,
    /// Beam height H, notch width w and depth a (mm), for the gauges.
    pub height: f64,
    pub notch_width: f64,
    pub notch_depth: f64,
    /// Radii of the pin and of the supports (mm).
    pub pin_radius: f64,
    pub support_radius: f64,
    /// Penalty stiffness of the bodies (MPa); `None`: the law's K_n.
    pub body_stiffness: Option<f64>,
    pub control: BpmControl,
    /// mm/s of pin travel or of CMOD: the nominal (slow) rate.
    pub rate: f64,
    /// The fast stage before the nominal rate and the post-peak stage after it.
    pub schedule: RateSchedule,
    /// Δt = factor × Δt_crit (0 < factor ≤ 1).
    pub time_step_factor: f64,
    /// Local damping α.
    pub damping: f64,
    /// Density scaling factor on the masses (≥ 1).
    pub mass_scale: f64,
    /// Verlet skin of the contact list and margin of the bodies' candidates (mm).
    pub skin: f64,
    /// The servo's time constant τ in units of the span's wave transit time S/c,
    /// c = 2 r̄ √(K_n/m̄) (a chain of mean disks).
    pub servo_transits: f64,
    /// Relaxation before loading: the unbalanced-force ratio to reach, and the most steps.
    pub relax_tolerance: f64,
    pub relax_steps: usize,
}

/// One bond breakage.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Breakage {
    /// The step (count of steps done when it broke, from 1).
    pub step: u64,
    /// The contact's index in the contact list of that step.
    pub contact: usize,
    /// The particles [i, j].
    pub particles: [usize; 2],
    /// The contact point x_i + (r_i + u_n/2) n (mm).
    pub position: [f64; 2],
    pub mode: Failure,
}

/// The state after a step (see the module documentation for each field's definition).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BeamState {
    pub step: u64,
    /// t_n (s).
    pub time: f64,
    /// δ_pin (mm, down positive).
    pub pin_displacement: f64,
    /// v_pin over the next step (mm/s, down positive).
    pub pin_velocity: f64,
    /// P (N).
    pub load: f64,
    /// R_left, R_right (N).
    pub reactions: [f64; 2],
    /// CMOD (mm).
    pub cmod: f64,
    /// δ_NA (mm).
    pub deflection: f64,
    /// Energies (N·mm).
    pub kinetic: f64,
    pub stored: f64,
    pub dissipated_softening: f64,
    pub dissipated_friction: f64,
    pub damping_work: f64,
    pub external_work: f64,
    /// Broken bonds so far [tensile, shear].
    pub bonds_broken: [usize; 2],
    /// Bonds with κ > δ_0.
    pub bonds_softening: usize,
    pub unbalanced_force_ratio: f64,
    /// F_x on the left support, the right support and the pin (N).
    pub body_horizontal: [f64; 3],
    /// The horizontal force holding the anchor disk (N).
    pub anchor_force: f64,
}

impl BeamState {
    /// |P − ΣR| / |P| (∞ without load).
    pub fn force_imbalance(&self) -> f64 {
        let sum = self.reactions[0] + self.reactions[1];
        (self.load - sum).abs() / self.load.abs()
    }

    /// max_b |F_x,b| / |P| over the bodies (∞ without load).
    pub fn horizontal_ratio(&self) -> f64 {
        let most = self
            .body_horizontal
            .iter()
            .fold(0.0f64, |m, f| m.max(f.abs()));
        most / self.load.abs()
    }

    /// K / U.
    pub fn kinetic_ratio(&self) -> f64 {
        self.kinetic / self.stored
    }

    /// W − (K + U + D + W_d) (N·mm).
    pub fn energy_error(&self) -> f64 {
        self.external_work
            - (self.kinetic
                + self.stored
                + self.dissipated_softening
                + self.dissipated_friction
                + self.damping_work)
    }
}

/// What a quasi-static state must satisfy.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct QuasiStaticLimits {
    /// Largest |P − ΣR| / P (0.01: the 1 %).
    pub force_imbalance: f64,
    /// Largest K / U.
    pub kinetic_ratio: f64,
}

impl Default for QuasiStaticLimits {
    fn default() -> Self {
        QuasiStaticLimits {
            force_imbalance: 0.01,
            kinetic_ratio: 0.01,
        }
    }
}

/// Ok when the state is quasi-static; else an [`Error::Numerical`] that says why (to be
/// checked on the states near the peak: at a small load the imbalance has no meaning).
pub fn check_quasi_static(state: &BeamState, limits: &QuasiStaticLimits) -> Result<()> {
    let imbalance = state.force_imbalance();
    let ratio = state.kinetic_ratio();
    if imbalance <= limits.force_imbalance && ratio <= limits.kinetic_ratio {
        return Ok(());
    }
    Err(Error::Numerical(format!(
        "bpm beam test: not quasi-static at step {} (load {:.4} N): the pin force and the \
         support reactions {:.4} + {:.4} N differ by {:.2} % (limit {:.2} %), kinetic/stored \
         energy {:.3e} (limit {:.1e}); load more slowly (a lower rate, an earlier switch \
         from the fast rate, a smaller mass_scale)",
        state.step,
        state.load,
        state.reactions[0],
        state.reactions[1],
        100.0 * imbalance,
        100.0 * limits.force_imbalance,
        ratio,
        limits.kinetic_ratio
    )))
}

/// The running sums of the test (per unit thickness).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(super) struct Ledger {
    pub(super) softening: f64,
    pub(super) friction: f64,
    pub(super) damping: f64,
    pub(super) external: f64,
    pub(super) broken: [usize; 2],
}

/// The control's state.
#[derive(Clone, Debug, PartialEq)]
pub(super) struct Control {
    /// v_pin (mm/s, down positive) for the next step.
    pin_velocity: f64,
    /// Commanded CMOD (mm), under CMOD control.
    target: f64,
    /// The servo, once it has taken over.
    servo: Option<CmodServo>,
    /// The rate schedule's latched stage.
    schedule: ScheduleState,
}

/// A three-point bending test of a particle beam.
#[derive(Clone, Debug)]
pub struct BeamTest {
    pub(super) particles: Particles,
    pub(super) contacts: ContactList,
    pub(super) law: ContactLaw,
    pub(super) spec: LoadingSpec,
    pub(super) integrator: Integrator,
    /// Left support, right support, pin.
    pub(super) bodies: [Cylinder; 3],
    pub(super) pin_start: [f64; 2],
    /// Each body's centre and G = Σ_p F_p(body) at the previous force evaluation (external
    /// work).
    pub(super) body_previous: [[f64; 2]; 3],
    pub(super) body_force_previous: [[f64; 2]; 3],
    /// The disk held in x at the left support.
    pub(super) anchor: usize,
    pub(super) gauges: Gauges,
    pub(super) reference: Vec<[f64; 2]>,
    /// τ (s).
    pub(super) servo_time: f64,
    pub(super) control: Control,
    pub(super) ledger: Ledger,
    pub(super) time: f64,
    pub(super) steps: u64,
    /// The steps of the relaxation before loading.
    pub(super) relax_steps: u64,
    /// U_0 per unit thickness (N·mm/mm).
    pub(super) locked_in: f64,
    /// The disks whose rotation is held because a body touches them (ascending).
    pub(super) locked: Vec<usize>,
    pub(super) last: BeamState,
    pub(super) forces: Vec<[f64; 2]>,
    pub(super) breakages: Vec<Breakage>,
    /// The condensed far field of a condensed beam (`condensed_beam`), a foundation under
    /// its layer (the disks from `layer_from` on).
    pub(super) foundation: Option<Foundation>,
}

/// CMOD per pin travel assumed for the servo's first phase.
const INITIAL_GAIN: f64 = 0.5;
/// The servo's first (open-loop) phase lasts this many time constants τ.
const OPEN_LOOP_TIME_CONSTANTS: f64 = 2.0;
/// The longest open-loop start, waiting for the CMOD to open, in time constants τ.
const MAX_OPEN_LOOP_TIME_CONSTANTS: f64 = 10.0;
/// The measured g is kept within these bounds.
const GAIN_RANGE: [f64; 2] = [0.05, 5.0];
/// The largest |n_x| of a seat's contact normals before a wider search (a valley between two
/// face disks of radius r under a body of radius R has |n_x| ≈ r/(R + r), 0.15 for R = 2 mm,
/// r = 0.35 mm; twice that is a hole in the face layer).
const STEEP_SEAT: f64 = 0.3;
/// Steps between two checks of the relaxation (and of a settling's rest).
pub(super) const RELAX_CHUNK: usize = 100;

impl LoadingSpec {
    fn check(&self) -> Result<()> {
        let bad = |msg: String| Err(Error::input(format!("bpm loading: {msg}")));
        for (name, v) in [
            ("span", self.span),
            ("height", self.height),
            ("pin_radius", self.pin_radius),
            ("support_radius", self.support_radius),
            ("skin", self.skin),
            ("servo_transits", self.servo_transits),
            ("relax_tolerance", self.relax_tolerance),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return bad(format!("{name} must be > 0, got {v}"));
            }
        }
        for (name, v) in [
            ("rate", self.rate),
            ("notch_width", self.notch_width),
            ("notch_depth", self.notch_depth),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return bad(format!("{name} must be ≥ 0, got {v}"));
            }
        }
        if let Some(k) = self.body_stiffness {
            if !(k.is_finite() && k > 0.0) {
                return bad(format!("body_stiffness must be > 0, got {k}"));
            }
        }
        if !(self.time_step_factor > 0.0 && self.time_step_factor <= 1.0) {
            return bad(format!(
                "time_step_factor must be in (0, 1], got {}",
                self.time_step_factor
            ));
        }
        if !(self.mass_scale.is_finite() && self.mass_scale >= 1.0) {
            return bad(format!("mass_scale must be ≥ 1, got {}", self.mass_scale));
        }
        self.schedule.check(self.rate)
    }
}

impl BeamTest {
    /// Relax the specimen, place the bodies touching it, set up the control.
    pub fn new(specimen: Specimen, law: ContactLaw, spec: LoadingSpec) -> Result<Self> {
        spec.check()?;
        let Specimen {
            mut particles,
            mut contacts,
            ..
        } = specimen;
        if particles.is_empty() {
            return Err(Error::input("bpm beam test: the specimen has no particle"));
        }
        scale_masses(&mut particles, spec.mass_scale);
        contacts.set_skin(&particles, spec.skin);
        let kb = spec.body_stiffness.unwrap_or(law.kn());
        let dt = loading_time_step(&particles, &contacts, &law, &spec, kb)?;
        let mut integrator = Integrator::new(dt, spec.damping)?;
        let relax_steps =
            relax_to_rest(&mut particles, &mut contacts, &law, &mut integrator, &spec)?;
        let mut bodies = place_bodies(&particles, &spec, kb)?;
        bodies
            .iter_mut()
            .for_each(|b| b.update_candidates(&particles, &contacts));
        // The pin support: the disk the left support touches holds u_x (FE: u_x = 0 there).
        let anchor = nearest_to_body(&particles, &bodies[0])
            .ok_or_else(|| Error::input("bpm beam test: no particle touches the left support"))?;
        particles.fixed[anchor][0] = true;
        let gauges = Gauges::new(
            &particles,
            GaugeGeometry {
                notch_width: spec.notch_width,
                notch_depth: spec.notch_depth,
                span: spec.span,
                height: spec.height,
            },
        )?;
        let locked_in = stored_energy(&particles, &contacts, &law);
        let servo_time = spec.servo_transits * spec.span / wave_speed(&particles, &law);
        let pin_start = bodies[2].centre;
        let mut test = BeamTest {
            reference: particles.x.clone(),
            particles,
            contacts,
            law,
            integrator,
            pin_start,
            body_previous: bodies.each_ref().map(|b| b.centre),
            body_force_previous: [[0.0; 2]; 3],
            anchor,
            bodies,
            gauges,
            servo_time,
            control: Control {
                pin_velocity: 0.0,
                target: 0.0,
                servo: None,
                schedule: ScheduleState::new(&spec.schedule),
            },
            ledger: Ledger::default(),
            time: 0.0,
            steps: 0,
            relax_steps,
            locked_in,
            locked: Vec::new(),
            last: BeamState::default(),
            forces: Vec::new(),
            breakages: Vec::new(),
            foundation: None,
            spec,
        };
        test.control.pin_velocity = test.open_loop_speed();
        Ok(test)
    }

    /// The rate in force now (mm/s): the schedule's stage.
    pub fn rate(&self) -> f64 {
        self.control
            .schedule
            .rate(&self.spec.schedule, self.spec.rate)
    }

    /// The schedule's latched state: the stage, the steps of the switches, the tangents.
    pub fn schedule_state(&self) -> &ScheduleState {
        &self.control.schedule
    }

    /// The tangent window of the schedule: τ in steps (≥ 1).
    pub fn tangent_window(&self) -> u64 {
        ((self.servo_time / self.integrator.dt).round() as u64).max(1)
    }

    /// The pin speed without feedback: the rate, or under CMOD control rate/g₀.
    fn open_loop_speed(&self) -> f64 {
        match self.spec.control {
            BpmControl::PinVelocity => self.rate(),
            BpmControl::Cmod => self.rate() / INITIAL_GAIN,
        }
    }

    /// Advance by `steps` steps; the state after the last one. A condensed beam's far field
    /// acts on its layer by its static response −(g + A u_I) (`foundation`: massless, so it
    /// follows the layer at once), and U_far is in U.
    pub fn advance(&mut self, steps: usize) -> Result<BeamState> {
        let b = self.particles.thickness;
        let mut state = self.last;
        // The bodies' horizontal force on the anchor in the last step (N/mm).
        let mut anchor_external = 0.0;
        for _ in 0..steps {
            // Bodies at (x_n, c_n).
            for body in &mut self.bodies {
                body.update_candidates(&self.particles, &self.contacts);
            }
            let actions: Vec<_> = self
                .bodies
                .iter()
                .map(|c| c.action(&self.particles))
                .collect();
            // W += Σ_bodies ½ (G_n + G_{n−1})·(c_n − c_{n−1}), G = −(force on the body).
            for (k, (body, action)) in self.bodies.iter().zip(&actions).enumerate() {
                let g = [-action.on_body[0], -action.on_body[1]];
                let (c, g_prev) = (self.body_previous[k], self.body_force_previous[k]);
                self.ledger.external += 0.5
                    * ((g[0] + g_prev[0]) * (body.centre[0] - c[0])
                        + (g[1] + g_prev[1]) * (body.centre[1] - c[1]));
                self.body_force_previous[k] = g;
            }
            let external = summed_forces(&actions);
            self.lock_rotations(&external);
            let (loads, far) = self.external_loads(&external);
            let cmod = self.gauges.cmod(&self.particles, &self.reference);
            let deflection = self.gauges.deflection(&self.particles, &self.reference);
            let body_energy: f64 = actions.iter().map(|a| a.energy).sum();

            let report = self.integrator.step_with(
                &mut self.particles,
                &mut self.contacts,
                &self.law,
                &loads,
            )?;
            self.steps += 1;
            let failures: Vec<_> = self.integrator.failures().collect();
            for (c, mode) in failures {
                self.record_breakage(c, mode);
            }
            self.ledger.softening += report.bond_dissipated;
            self.ledger.friction += report.dissipated - report.bond_dissipated;
            self.ledger.damping += report.damping;
            self.ledger.broken[0] += report.broken[0];
            self.ledger.broken[1] += report.broken[1];

            let pin_c = self.bodies[2].centre;
            state = BeamState {
                step: self.steps,
                time: self.time,
                pin_displacement: self.pin_start[1] - pin_c[1],
                pin_velocity: 0.0,
                load: b * actions[2].on_body[1],
                reactions: [-b * actions[0].on_body[1], -b * actions[1].on_body[1]],
                cmod,
                deflection,
                kinetic: b * report.kinetic,
                stored: b * (report.stored + body_energy + far - self.locked_in),
                dissipated_softening: b * self.ledger.softening,
                dissipated_friction: b * self.ledger.friction,
                damping_work: b * self.ledger.damping,
                external_work: b * self.ledger.external,
                bonds_broken: self.ledger.broken,
                bonds_softening: 0,
                unbalanced_force_ratio: report.unbalanced_ratio(self.particles.len()),
                body_horizontal: [0, 1, 2].map(|k| b * actions[k].on_body[0]),
                anchor_force: 0.0,
            };
            // The schedule sees the step, then the pin's move c_n → c_{n+1}.
            self.observe_schedule(&state);
            let v = self.pin_speed(cmod, state.pin_displacement)?;
            state.pin_velocity = v;
            // The bodies' moves c_n → c_{n+1}: seating in x, the pin's travel in y.
            self.body_previous = self.bodies.each_ref().map(|b| b.centre);
            for (body, action) in self.bodies.iter_mut().zip(&actions) {
                body.centre[0] += body.seating_move(action);
            }
            self.bodies[2].centre[1] -= v * self.integrator.dt;
            anchor_external = external
                .binary_search_by_key(&self.anchor, |(p, _)| *p)
                .map_or(0.0, |k| external[k].1[0]);
            self.time += self.integrator.dt;
        }
        if steps > 0 {
            state.anchor_force = -b * (self.anchor_contact_force() + anchor_external);
            let onset = self.law.peak_opening();
            state.bonds_softening = self
                .contacts
                .history
                .iter()
                .filter(|h| h.is_softening(onset))
                .count();
            self.forces.clear();
            self.forces.extend(self.integrator.contact_forces());
            self.last = state;
        }
        Ok(state)
    }

    /// The loads of an explicit step: the bodies' forces `external` and the far field's
    /// loads on the layer of a condensed beam, merged by disk (ascending); U_far (0 for a
    /// whole beam).
    fn external_loads(&self, external: &[(usize, [f64; 2])]) -> (Vec<(usize, [f64; 3])>, f64) {
        let bodies = external.iter().map(|&(p, f)| (p, [f[0], f[1], 0.0]));
        let Some(foundation) = &self.foundation else {
            return (bodies.collect(), 0.0);
        };
        let (far, energy) = foundation.loads(&self.particles);
        let mut loads: Vec<(usize, [f64; 3])> = bodies.chain(far).collect();
        loads.sort_by_key(|(p, _)| *p);
        loads.dedup_by(|(p, f), (q, g)| {
            let same = p == q;
            if same {
                (0..3).for_each(|k| g[k] += f[k]);
            }
            same
        });
        (loads, energy)
    }

    /// Record that contact `c`'s bond broke (in `mode`) at the current step.
    pub(super) fn record_breakage(&mut self, c: usize, mode: Failure) {
        let [i, j] = self.contacts.pairs[c];
        self.breakages.push(Breakage {
            step: self.steps,
            contact: c,
            particles: [i as usize, j as usize],
            position: contact_point(&self.particles, [i, j]),
            mode,
        });
    }

    /// Σ F_x of the contacts on the anchor disk in the last step (N/mm per unit thickness).
    fn anchor_contact_force(&self) -> f64 {
        let a = self.anchor as u32;
        self.contacts
            .pairs
            .iter()
            .zip(self.integrator.contact_force_vectors())
            .map(|([i, j], f)| {
                if *i == a {
                    f[0]
                } else if *j == a {
                    -f[0]
                } else {
                    0.0
                }
            })
            .sum()
    }

    /// Hold the rotation of the disks the bodies touch (`external`, ascending); release a held
    /// disk once its gap to every body exceeds half the skin (a hysteresis: a disk at a
    /// seated body's edge that touches and leaves it every few steps stays held, instead of
    /// being released to spin up and caught again); the rotational energy ½ I ω² of a disk
    /// caught spinning is counted as friction.
    pub(super) fn lock_rotations(&mut self, external: &[(usize, [f64; 2])]) {
        let release = 0.5 * self.contacts.skin();
        let p = &mut self.particles;
        let mut held = Vec::with_capacity(self.locked.len() + external.len());
        for &q in &self.locked {
            let touched = external.binary_search_by_key(&q, |(k, _)| *k).is_ok();
            let gap = self
                .bodies
                .iter()
                .map(|b| b.gap_to(p, q))
                .fold(f64::INFINITY, f64::min);
            if touched || gap <= release {
                held.push(q);
            } else {
                p.fixed[q][2] = false;
            }
        }
        for &(q, _) in external {
            if !p.fixed[q][2] {
                self.ledger.friction += 0.5 * p.inertia[q] * p.omega[q] * p.omega[q];
                p.omega[q] = 0.0;
                p.fixed[q][2] = true;
                held.push(q);
            }
        }
        held.sort_unstable();
        self.locked = held;
    }

    /// Change the nominal rate (mm/s of pin or CMOD); 0 holds the pin (pin-velocity control)
    /// or the CMOD (servo). An error for a negative or non-finite rate.
    pub fn set_rate(&mut self, rate: f64) -> Result<()> {
        if !(rate.is_finite() && rate >= 0.0) {
            return Err(Error::input(format!(
                "bpm loading: rate must be ≥ 0, got {rate}"
            )));
        }
        self.spec.rate = rate;
        Ok(())
    }

    /// Let the schedule take in the step's state (it may latch a switch).
    fn observe_schedule(&mut self, state: &BeamState) {
        let observation = Observation {
            step: state.step,
            load: state.load,
            controlled: match self.spec.control {
                BpmControl::Cmod => state.cmod,
                BpmControl::PinVelocity => state.pin_displacement,
            },
            dissipated_softening: state.dissipated_softening,
            external_work: state.external_work,
            measuring: self.spec.control == BpmControl::PinVelocity || self.control.servo.is_some(),
        };
        let window = self.tangent_window();
        self.control
            .schedule
            .observe(&self.spec.schedule, window, &observation);
    }

    /// The pin velocity for the next step from the control (CMOD c and pin travel δ at x_n).
    /// The open-loop start lasts until the CMOD has opened (a pin's first push closes the
    /// notch mouth slightly until bending reaches it); a CMOD that has still not opened after
    /// [`MAX_OPEN_LOOP_TIME_CONSTANTS`] τ is a numerical failure: with g ≤ 0 the servo would
    /// drive the pin ever faster.
    fn pin_speed(&mut self, cmod: f64, travel: f64) -> Result<f64> {
        let dt = self.integrator.dt;
        let rate = self.rate();
        if self.spec.control == BpmControl::PinVelocity {
            return Ok(rate);
        }
        if self.control.servo.is_none() {
            let open_loop = self.time + dt < OPEN_LOOP_TIME_CONSTANTS * self.servo_time;
            let longest = self.time + dt < MAX_OPEN_LOOP_TIME_CONSTANTS * self.servo_time;
            if open_loop || (cmod <= 0.0 && longest) {
                return Ok(self.open_loop_speed());
            }
            if cmod <= 0.0 {
                return Err(Error::Numerical(format!(
                    "the CMOD servo cannot start at t = {:.3e} s: the CMOD is {cmod:.3e} mm after \
                     {travel:.3e} mm of pin travel (the notch mouth did not open as the pin \
                     went down)",
                    self.time
                )));
            }
            // The servo takes over with g = c/δ_pin measured over the first phase.
            let gain = if travel > 0.0 {
                (cmod / travel).clamp(GAIN_RANGE[0], GAIN_RANGE[1])
            } else {
                INITIAL_GAIN
            };
            let max_speed = 20.0 * self.spec.schedule.largest_rate(self.spec.rate) / gain;
            self.control.servo = Some(CmodServo::new(self.servo_time, gain, max_speed));
            self.control.target = cmod;
        }
        self.control.target += rate * dt;
        let error = self.control.target - cmod;
        let servo = self.control.servo.as_mut().expect("set above");
        Ok(servo.pin_velocity(error, dt))
    }

    pub fn particles(&self) -> &Particles {
        &self.particles
    }

    pub fn contacts(&self) -> &ContactList {
        &self.contacts
    }

    pub fn law(&self) -> &ContactLaw {
        &self.law
    }

    pub fn spec(&self) -> &LoadingSpec {
        &self.spec
    }

    /// The supports (left, right) and the pin.
    pub fn bodies(&self) -> &[Cylinder; 3] {
        &self.bodies
    }

    /// The disk held in x at the left support.
    pub fn anchor(&self) -> usize {
        self.anchor
    }

    /// Δt (s).
    pub fn time_step(&self) -> f64 {
        self.integrator.dt
    }

    /// The servo's time constant τ (s).
    pub fn servo_time(&self) -> f64 {
        self.servo_time
    }

    /// Steps of the relaxation before loading.
    pub fn relax_steps(&self) -> u64 {
        self.relax_steps
    }

    /// U_0 (N·mm for the thickness B): the stored energy of the relaxed specimen.
    pub fn locked_in_energy(&self) -> f64 {
        self.particles.thickness * self.locked_in
    }

    /// The state after the last step (default before the first).
    pub fn state(&self) -> &BeamState {
        &self.last
    }

    /// The gauges' particle groups.
    pub fn gauges(&self) -> &Gauges {
        &self.gauges
    }

    /// (F_n, F_s) per contact of the last step (N/mm per unit thickness), in the order of
    /// [`BeamTest::contacts`].
    pub fn contact_forces(&self) -> &[[f64; 2]] {
        &self.forces
    }

    /// The breakages since the last call.
    pub fn take_breakages(&mut self) -> Vec<Breakage> {
        std::mem::take(&mut self.breakages)
    }

    /// x_ref: the relaxed centres at the start of loading (mm).
    pub fn reference_positions(&self) -> &[[f64; 2]] {
        &self.reference
    }
}

/// The version tag of the checkpoint encoding.
const CHECKPOINT_TAG: &str = "fpz-bpm-beam-test-2";
/// Largest sequence length a checkpoint may declare.
const LIMIT: usize = 1 << 32;

impl BeamTest {
    /// Write the whole state (bit patterns): [`BeamTest::read_checkpoint`] resumes exactly.
    /// The sections in order: the spec, the law, the particles, the contacts, the bodies, the
    /// gauges, the control, the ledger, the last step's state; then the far field and the
    /// bodies' vertical contact, where there are.
    pub fn write_checkpoint(&self, w: &mut impl Write) -> Result<()> {
        let mut e = Encoder::new(w);
        e.tag(CHECKPOINT_TAG)?;
        write_spec(&mut e, &self.spec)?;
        e.tag("law")?;
        e.f64s(&self.law.parameters())?;
        write_particles(&mut e, &self.particles)?;
        write_contacts(&mut e, &self.contacts)?;
        self.write_bodies(&mut e)?;
        self.write_gauges(&mut e)?;
        self.write_control(&mut e)?;
        self.write_ledger(&mut e)?;
        self.write_last_step(&mut e)?;
        if let Some(f) = &self.foundation {
            f.write(&mut e)?;
        }
        if self.has_vertical_contact() {
            e.tag("vertical contact")?;
            for b in &self.bodies {
                e.f64s(b.contact_heights().unwrap_or_default())?;
            }
        }
        e.tag("end")
    }

    /// Whether the bodies' contact is vertical, frozen (`supports`, "Vertical contact").
    pub fn has_vertical_contact(&self) -> bool {
        self.bodies.iter().any(|b| b.contact_heights().is_some())
    }

    /// The bodies' unknowns of a static increment: the supports' c_y held, the pin's c_y
    /// free, every c_x seated, or held once the bodies' contact is vertical (it carries no
    /// horizontal force).
    pub fn body_dofs(&self) -> [[BodyDof; 2]; 3] {
        let mut dofs = BEAM_BODY_DOFS;
        for (d, body) in dofs.iter_mut().zip(&self.bodies) {
            if body.contact_heights().is_some() {
                d[0] = BodyDof::Held;
            }
        }
        dofs
    }

    /// Read a checkpoint written by [`BeamTest::write_checkpoint`].
    pub fn read_checkpoint(r: &mut impl Read) -> Result<Self> {
        let mut d = Decoder::new(r);
        d.tag(CHECKPOINT_TAG)?;
        let spec = read_spec(&mut d)?;
        let law = read_law(&mut d)?;
        let particles = read_particles(&mut d)?;
        let n = particles.len();
        let contacts = read_contacts(&mut d, n)?;
        let placed = read_bodies(&mut d, n)?;
        let (gauges, reference) = read_gauges(&mut d, n)?;
        let (integrator, servo_time, control) = read_control(&mut d)?;
        let progress = read_ledger(&mut d, n)?;
        let (last, forces, breakages) = read_last_step(&mut d, n)?;
        let mut contacts = contacts;
        let (mut foundation, mut bodies) = (None, placed.bodies);
        // The optional sections, in the order written, then the end.
        let mut tags = vec!["far field", "vertical contact", "end"];
        loop {
            let k = d.tag_of(&tags)?;
            match tags[k] {
                "far field" => {
                    let f = Foundation::read(&mut d, n)?;
                    contacts.set_passive_from(f.layer_from);
                    foundation = Some(f);
                }
                "vertical contact" => {
                    for body in &mut bodies {
                        let heights = d.f64s(body.candidates().len())?;
                        body.set_contact_heights(heights).map_err(|e| d.error(&e))?;
                    }
                }
                _ => break,
            }
            tags.drain(..=k);
        }
        Ok(BeamTest {
            particles,
            contacts,
            law,
            spec,
            integrator,
            bodies,
            pin_start: placed.pin_start,
            body_previous: placed.previous,
            body_force_previous: placed.force_previous,
            anchor: placed.anchor,
            gauges,
            reference,
            servo_time,
            control,
            ledger: progress.ledger,
            time: progress.time,
            steps: progress.steps,
            relax_steps: progress.relax_steps,
            locked_in: progress.locked_in,
            locked: progress.locked,
            last,
            forces,
            breakages,
            foundation,
        })
    }

    /// The `bodies` section: each cylinder's parts, the pin's start, each body's previous
    /// centre and force, the anchor.
    fn write_bodies<W: Write>(&self, e: &mut Encoder<'_, W>) -> Result<()> {
        e.tag("bodies")?;
        for b in &self.bodies {
            let (centre, radius, stiffness, candidates, at, builds) = b.parts();
            e.points(&[centre, at])?;
            e.f64(radius)?;
            e.f64(stiffness)?;
            e.indices(candidates)?;
            e.u64(builds)?;
        }
        e.points(&[self.pin_start])?;
        e.points(&self.body_previous)?;
        e.points(&self.body_force_previous)?;
        e.u64(self.anchor as u64)
    }

    /// The `gauges` section: the two mouth groups, the three neutral-axis groups, x_ref.
    fn write_gauges<W: Write>(&self, e: &mut Encoder<'_, W>) -> Result<()> {
        e.tag("gauges")?;
        for g in self.gauges.mouths.iter().chain(&self.gauges.neutral_axis) {
            e.indices(g)?;
        }
        e.points(&self.reference)
    }

    /// The `control` section: Δt and α, τ, the pin velocity, the commanded CMOD, the
    /// schedule's state, the servo (zeros when it has not taken over).
    fn write_control<W: Write>(&self, e: &mut Encoder<'_, W>) -> Result<()> {
        e.tag("control")?;
        e.f64(self.integrator.dt)?;
        e.f64(self.integrator.damping)?;
        e.f64(self.servo_time)?;
        e.f64(self.control.pin_velocity)?;
        e.f64(self.control.target)?;
        self.control.schedule.write(e)?;
        e.bool(self.control.servo.is_some())?;
        let servo = self
            .control
            .servo
            .clone()
            .unwrap_or(CmodServo::new(0.0, 0.0, 0.0));
        for v in [
            servo.time_constant,
            servo.gain,
            servo.max_speed,
            servo.integral,
        ] {
            e.f64(v)?;
        }
        Ok(())
    }

    /// The `ledger` section: the running sums and t, the broken bonds, the step counts, U_0,
    /// the disks whose rotation is held.
    fn write_ledger<W: Write>(&self, e: &mut Encoder<'_, W>) -> Result<()> {
        e.tag("ledger")?;
        let l = &self.ledger;
        for v in [l.softening, l.friction, l.damping, l.external, self.time] {
            e.f64(v)?;
        }
        for v in [l.broken[0], l.broken[1]] {
            e.u64(v as u64)?;
        }
        e.u64(self.steps)?;
        e.u64(self.relax_steps)?;
        e.f64(self.locked_in)?;
        e.indices(&self.locked)
    }

    /// The `state` section: the last step's state, its contact forces, the breakages not
    /// yet taken.
    fn write_last_step<W: Write>(&self, e: &mut Encoder<'_, W>) -> Result<()> {
        e.tag("state")?;
        write_state(e, &self.last)?;
        e.points(&self.forces)?;
        e.u64(self.breakages.len() as u64)?;
        for b in &self.breakages {
            e.u64(b.step)?;
            e.u64(b.contact as u64)?;
            e.u64(b.particles[0] as u64)?;
            e.u64(b.particles[1] as u64)?;
            e.points(&[b.position])?;
            e.bool(b.mode == Failure::Shear)?;
        }
        Ok(())
    }
}

/// The `law` section: the contact law from its 6 parameters.
fn read_law<R: Read>(d: &mut Decoder<'_, R>) -> Result<ContactLaw> {
    d.tag("law")?;
    let q = d.f64s(6)?;
    if q.len() != 6 {
        return Err(d.error("the law needs 6 parameters"));
    }
    ContactLaw::new(q[0], q[1], q[2], q[3], q[4], q[5]).map_err(|m| d.error(&m))
}

/// The contact list, in the checkpoint's `contacts` section: the pairs with their histories,
/// the skin, the positions and count of the last build.
fn write_contacts<W: Write>(e: &mut Encoder<'_, W>, c: &ContactList) -> Result<()> {
    e.tag("contacts")?;
    e.u64(c.pairs.len() as u64)?;
    for ([i, j], h) in c.pairs.iter().zip(&c.history) {
        e.u64(*i as u64)?;
        e.u64(*j as u64)?;
        e.bool(h.bonded)?;
        for v in [h.kappa, h.shear, h.slip, h.dissipated] {
            e.f64(v)?;
        }
    }
    e.f64(c.skin())?;
    e.points(c.built_at())?;
    e.u64(c.builds())
}

/// The contact list of `n` particles from the `contacts` section; an error for a pair out of
/// order or range, or a build for another particle count.
fn read_contacts<R: Read>(d: &mut Decoder<'_, R>, n: usize) -> Result<ContactList> {
    d.tag("contacts")?;
    let m = d.len(LIMIT)?;
    let mut pairs = Vec::with_capacity(m);
    let mut history = Vec::with_capacity(m);
    for _ in 0..m {
        let (i, j) = (d.u64()?, d.u64()?);
        if i >= j || j >= n as u64 {
            return Err(d.error(&format!("the pair ({i}, {j}) for {n} particles")));
        }
        pairs.push([i as u32, j as u32]);
        history.push(ContactHistory {
            bonded: d.bool()?,
            kappa: d.f64()?,
            shear: d.f64()?,
            slip: d.f64()?,
            dissipated: d.f64()?,
        });
    }
    let skin = d.f64()?;
    let built_at = d.points(LIMIT)?;
    if built_at.len() != n {
        return Err(d.error("the contact list was built for another particle count"));
    }
    let builds = d.u64()?;
    Ok(ContactList::from_parts(
        pairs, history, skin, built_at, builds, n,
    ))
}

/// The bodies as the `bodies` section holds them.
struct PlacedBodies {
    bodies: [Cylinder; 3],
    pin_start: [f64; 2],
    /// Each body's centre and force G at the previous force evaluation.
    previous: [[f64; 2]; 3],
    force_previous: [[f64; 2]; 3],
    anchor: usize,
}

/// The bodies for `n` particles from the `bodies` section.
fn read_bodies<R: Read>(d: &mut Decoder<'_, R>, n: usize) -> Result<PlacedBodies> {
    d.tag("bodies")?;
    let mut bodies = Vec::with_capacity(3);
    for _ in 0..3 {
        bodies.push(read_cylinder(d, n)?);
    }
    let pin_start = d.points(1)?;
    let previous = d.points(3)?;
    let force_previous = d.points(3)?;
    if pin_start.len() != 1 || previous.len() != 3 || force_previous.len() != 3 {
        return Err(d.error("the pin's start and the bodies' previous centres are missing"));
    }
    let anchor = d.u64()?;
    if anchor >= n as u64 {
        return Err(d.error(&format!("the anchor {anchor} for {n} particles")));
    }
    Ok(PlacedBodies {
        bodies: bodies.try_into().expect("three bodies read"),
        pin_start: pin_start[0],
        previous: previous.try_into().expect("three read"),
        force_previous: force_previous.try_into().expect("three read"),
        anchor: anchor as usize,
    })
}

/// One body's parts (as [`Cylinder::parts`] gives them) for `n` particles.
fn read_cylinder<R: Read>(d: &mut Decoder<'_, R>, n: usize) -> Result<Cylinder> {
    let c = d.points(2)?;
    if c.len() != 2 {
        return Err(d.error("a body needs its centre and collection centre"));
    }
    let (radius, stiffness) = (d.f64()?, d.f64()?);
    let candidates = d.indices(n, n)?;
    let builds = d.u64()?;
    Ok(Cylinder::from_parts(
        c[0], radius, stiffness, candidates, c[1], builds,
    ))
}

/// The gauges and x_ref for `n` particles from the `gauges` section.
fn read_gauges<R: Read>(d: &mut Decoder<'_, R>, n: usize) -> Result<(Gauges, Vec<[f64; 2]>)> {
    d.tag("gauges")?;
    let mut groups = Vec::with_capacity(5);
    for _ in 0..5 {
        groups.push(d.indices(n, n)?);
    }
    let gauges = Gauges {
        neutral_axis: [groups[2].clone(), groups[3].clone(), groups[4].clone()],
        mouths: [groups[0].clone(), groups[1].clone()],
    };
    let reference = d.points(LIMIT)?;
    if reference.len() != n {
        return Err(d.error("the reference positions differ in count from the particles"));
    }
    Ok((gauges, reference))
}

/// The integrator, τ and the control's state from the `control` section.
fn read_control<R: Read>(d: &mut Decoder<'_, R>) -> Result<(Integrator, f64, Control)> {
    d.tag("control")?;
    let integrator = Integrator::new(d.f64()?, d.f64()?)?;
    let servo_time = d.f64()?;
    let pin_velocity = d.f64()?;
    let target = d.f64()?;
    let schedule = ScheduleState::read(d)?;
    let has_servo = d.bool()?;
    let mut servo = CmodServo::new(d.f64()?, d.f64()?, d.f64()?);
    servo.integral = d.f64()?;
    let control = Control {
        pin_velocity,
        target,
        servo: has_servo.then_some(servo),
        schedule,
    };
    Ok((integrator, servo_time, control))
}

/// The test's running totals as the `ledger` section holds them.
struct Progress {
    ledger: Ledger,
    time: f64,
    steps: u64,
    relax_steps: u64,
    locked_in: f64,
    locked: Vec<usize>,
}

/// The running totals for `n` particles from the `ledger` section.
fn read_ledger<R: Read>(d: &mut Decoder<'_, R>, n: usize) -> Result<Progress> {
    d.tag("ledger")?;
    let (softening, friction, damping, external, time) =
        (d.f64()?, d.f64()?, d.f64()?, d.f64()?, d.f64()?);
    let ledger = Ledger {
        softening,
        friction,
        damping,
        external,
        broken: [d.u64()? as usize, d.u64()? as usize],
    };
    Ok(Progress {
        ledger,
        time,
        steps: d.u64()?,
        relax_steps: d.u64()?,
        locked_in: d.f64()?,
        locked: d.indices(n, n)?,
    })
}

/// The last step's state, its contact forces and the breakages not yet taken, for `n`
/// particles, from the `state` section.
fn read_last_step<R: Read>(
    d: &mut Decoder<'_, R>,
    n: usize,
) -> Result<(BeamState, Vec<[f64; 2]>, Vec<Breakage>)> {
    d.tag("state")?;
    let last = read_state(d)?;
    let forces = d.points(LIMIT)?;
    let count = d.len(LIMIT)?;
    let mut breakages = Vec::with_capacity(count);
    for _ in 0..count {
        breakages.push(read_breakage(d, n)?);
    }
    Ok((last, forces, breakages))
}

/// One breakage record for `n` particles.
fn read_breakage<R: Read>(d: &mut Decoder<'_, R>, n: usize) -> Result<Breakage> {
    let (step, contact, i, j) = (d.u64()?, d.u64()?, d.u64()?, d.u64()?);
    let position = d.points(1)?;
    if position.len() != 1 || i >= n as u64 || j >= n as u64 {
        return Err(d.error("a breakage record is malformed"));
    }
    Ok(Breakage {
        step,
        contact: contact as usize,
        particles: [i as usize, j as usize],
        position: position[0],
        mode: if d.bool()? {
            Failure::Shear
        } else {
            Failure::Tensile
        },
    })
}

/// The loading's parameters, in the checkpoint's `spec` section.
fn write_spec<W: Write>(e: &mut Encoder<'_, W>, s: &LoadingSpec) -> Result<()> {
    e.tag("spec")?;
    for v in [
        s.span,
        s.height,
        s.notch_width,
        s.pin_radius,
        s.support_radius,
        s.rate,
        s.time_step_factor,
        s.damping,
        s.mass_scale,
        s.skin,
        s.servo_transits,
        s.relax_tolerance,
        s.notch_depth,
    ] {
        e.f64(v)?;
    }
    e.bool(s.body_stiffness.is_some())?;
    e.f64(s.body_stiffness.unwrap_or(0.0))?;
    e.u64(match s.control {
        BpmControl::PinVelocity => 0,
        BpmControl::Cmod => 1,
    })?;
    e.u64(s.relax_steps as u64)?;
    s.schedule.write(e)?;
    Ok(())
}

fn read_spec<R: Read>(d: &mut Decoder<'_, R>) -> Result<LoadingSpec> {
    d.tag("spec")?;
    let mut f = [0.0; 13];
    for v in &mut f {
        *v = d.f64()?;
    }
    let has_stiffness = d.bool()?;
    let stiffness = d.f64()?;
    let control = match d.u64()? {
        0 => BpmControl::PinVelocity,
        1 => BpmControl::Cmod,
        v => return Err(d.error(&format!("control {v}"))),
    };
    let spec = LoadingSpec {
        span: f[0],
        height: f[1],
        notch_width: f[2],
        notch_depth: f[12],
        pin_radius: f[3],
        support_radius: f[4],
        body_stiffness: has_stiffness.then_some(stiffness),
        control,
        rate: f[5],
        time_step_factor: f[6],
        damping: f[7],
        mass_scale: f[8],
        skin: f[9],
        servo_transits: f[10],
        relax_tolerance: f[11],
        relax_steps: d.u64()? as usize,
        schedule: RateSchedule::read(d)?,
    };
    spec.check()?;
    Ok(spec)
}

/// The disks' arrays, in the checkpoint's `particles` section.
fn write_particles<W: Write>(e: &mut Encoder<'_, W>, p: &Particles) -> Result<()> {
    e.tag("particles")?;
    e.points(&p.x)?;
    e.points(&p.v)?;
    e.f64s(&p.theta)?;
    e.f64s(&p.omega)?;
    e.f64s(&p.radius)?;
    e.f64s(&p.mass)?;
    e.f64s(&p.inertia)?;
    for f in &p.fixed {
        f.iter().try_for_each(|b| e.bool(*b))?;
    }
    e.f64(p.thickness)?;
    Ok(())
}

fn read_particles<R: Read>(d: &mut Decoder<'_, R>) -> Result<Particles> {
    d.tag("particles")?;
    let x = d.points(LIMIT)?;
    let n = x.len();
    let v = d.points(LIMIT)?;
    let theta = d.f64s(LIMIT)?;
    let omega = d.f64s(LIMIT)?;
    let radius = d.f64s(LIMIT)?;
    let mass = d.f64s(LIMIT)?;
    let inertia = d.f64s(LIMIT)?;
    if [
        v.len(),
        theta.len(),
        omega.len(),
        radius.len(),
        mass.len(),
        inertia.len(),
    ]
    .iter()
    .any(|&k| k != n)
    {
        return Err(d.error("the particle arrays differ in length"));
    }
    let mut fixed = Vec::with_capacity(n);
    for _ in 0..n {
        fixed.push([d.bool()?, d.bool()?, d.bool()?]);
    }
    let thickness = d.f64()?;
    Ok(Particles {
        x,
        v,
        theta,
        omega,
        radius,
        mass,
        inertia,
        fixed,
        thickness,
    })
}

fn write_state<W: Write>(e: &mut Encoder<'_, W>, s: &BeamState) -> Result<()> {
    e.u64(s.step)?;
    for v in state_floats(s) {
        e.f64(v)?;
    }
    for v in [s.bonds_broken[0], s.bonds_broken[1], s.bonds_softening] {
        e.u64(v as u64)?;
    }
    Ok(())
}

/// The floating-point fields of a state in a fixed order.
fn state_floats(s: &BeamState) -> [f64; 20] {
    [
        s.time,
        s.pin_displacement,
        s.pin_velocity,
        s.load,
        s.reactions[0],
        s.reactions[1],
        s.cmod,
        s.deflection,
        s.kinetic,
        s.stored,
        s.dissipated_softening,
        s.dissipated_friction,
        s.damping_work,
        s.external_work,
        s.unbalanced_force_ratio,
        0.0,
        s.body_horizontal[0],
        s.body_horizontal[1],
        s.body_horizontal[2],
        s.anchor_force,
    ]
}

fn read_state<R: Read>(d: &mut Decoder<'_, R>) -> Result<BeamState> {
    let step = d.u64()?;
    let mut f = [0.0; 20];
    for v in &mut f {
        *v = d.f64()?;
    }
    Ok(BeamState {
        step,
        time: f[0],
        pin_displacement: f[1],
        pin_velocity: f[2],
        load: f[3],
        reactions: [f[4], f[5]],
        cmod: f[6],
        deflection: f[7],
        kinetic: f[8],
        stored: f[9],
        dissipated_softening: f[10],
        dissipated_friction: f[11],
        damping_work: f[12],
        external_work: f[13],
        unbalanced_force_ratio: f[14],
        body_horizontal: [f[16], f[17], f[18]],
        anchor_force: f[19],
        bonds_broken: [d.u64()? as usize, d.u64()? as usize],
        bonds_softening: d.u64()? as usize,
    })
}

/// The candidate of a body with the smallest gap to it.
fn nearest_to_body(particles: &Particles, body: &Cylinder) -> Option<usize> {
    let gap = |p: usize| {
        let x = particles.x[p];
        (x[0] - body.centre[0]).hypot(x[1] - body.centre[1]) - body.radius - particles.radius[p]
    };
    body.candidates()
        .iter()
        .copied()
        .min_by(|&a, &b| gap(a).total_cmp(&gap(b)).then(a.cmp(&b)))
}

/// Σ W_e of the contacts at the current positions and committed shear (N·mm/mm): the
/// stored energy with the particles at rest.
fn stored_energy(particles: &Particles, contacts: &ContactList, law: &ContactLaw) -> f64 {
    contacts
        .pairs
        .iter()
        .zip(&contacts.history)
        .map(|(pair, h)| law.eval(gap(particles, *pair), h.shear, h).stored)
        .sum()
}

/// c = 2 r̄ √(K_n/m̄): the wave speed of a chain of mean disks (mm/s).
fn wave_speed(particles: &Particles, law: &ContactLaw) -> f64 {
    let n = particles.len() as f64;
    let r = particles.radius.iter().sum::<f64>() / n;
    let m = particles.mass.iter().sum::<f64>() / n;
    2.0 * r * (law.kn() / m).sqrt()
}

/// The bodies' forces on the particles, summed per particle (ascending).
fn summed_forces(actions: &[super::supports::CylinderAction]) -> Vec<(usize, [f64; 2])> {
    let mut external: Vec<(usize, [f64; 2])> = (actions.iter())
        .flat_map(|a| a.forces.iter().copied())
        .collect();
    external.sort_by_key(|(p, _)| *p);
    external.dedup_by(|next, kept| {
        if next.0 == kept.0 {
            kept.1[0] += next.1[0];
            kept.1[1] += next.1[1];
            true
        } else {
            false
        }
    });
    external
}

/// Relax with no body until the unbalanced-force ratio ≤ the tolerance; the steps taken.
fn relax(
    particles: &mut Particles,
    contacts: &mut ContactList,
    law: &ContactLaw,
    integrator: &mut Integrator,
    spec: &LoadingSpec,
) -> Result<u64> {
    let mut steps = 0;
    loop {
        let mut report = StepReport::default();
        for _ in 0..RELAX_CHUNK {
            report = integrator.step(particles, contacts, law)?;
        }
        steps += RELAX_CHUNK;
        let ratio = report.unbalanced_ratio(particles.len());
        if ratio <= spec.relax_tolerance {
            return Ok(steps as u64);
        }
        if steps >= spec.relax_steps {
            return Err(Error::Numerical(format!(
                "bpm beam test: the specimen did not relax to an unbalanced-force ratio of {:e} \
                 in {steps} steps (ratio {ratio:.3e}); raise relax_steps or the tolerance",
                spec.relax_tolerance
            )));
        }
    }
}

/// Density scaling: every mass and moment of inertia multiplied by `factor`.
fn scale_masses(particles: &mut Particles, factor: f64) {
    particles.mass.iter_mut().for_each(|m| *m *= factor);
    particles.inertia.iter_mut().for_each(|i| *i *= factor);
}

/// Δt = factor × Δt_crit of the loading: the critical step with one body contact of stiffness
/// `kb` on every particle within 2 r_max of the top or bottom face (where the bodies touch).
fn loading_time_step(
    particles: &Particles,
    contacts: &ContactList,
    law: &ContactLaw,
    spec: &LoadingSpec,
    kb: f64,
) -> Result<f64> {
    let h = spec.height;
    let reach = 2.0 * particles.max_radius();
    let extra: Vec<(usize, f64)> = (0..particles.len())
        .filter(|&p| {
            let y = particles.x[p][1];
            y < reach || y > h - reach
        })
        .map(|p| (p, kb))
        .collect();
    Ok(spec.time_step_factor * critical_time_step_with(particles, contacts, law, &extra)?)
}

/// Relax the specimen ([`relax`]) with α = max(α, [`DEFAULT_DAMPING`]), then restore α and
/// set every disk at rest; the steps taken.
fn relax_to_rest(
    particles: &mut Particles,
    contacts: &mut ContactList,
    law: &ContactLaw,
    integrator: &mut Integrator,
    spec: &LoadingSpec,
) -> Result<u64> {
    integrator.damping = spec.damping.max(DEFAULT_DAMPING);
    let steps = relax(particles, contacts, law, integrator, spec)?;
    integrator.damping = spec.damping;
    particles.v.iter_mut().for_each(|v| *v = [0.0; 2]);
    particles.omega.iter_mut().for_each(|w| *w = 0.0);
    Ok(steps)
}

/// The left support, the right support (x = ∓S/2, below the beam) and the pin (x = 0, above
/// it), each seated on the relaxed beam ([`seat`]), of penalty stiffness `kb`.
fn place_bodies(particles: &Particles, spec: &LoadingSpec, kb: f64) -> Result<[Cylinder; 3]> {
    let s2 = 0.5 * spec.span;
    let (rs, rp) = (spec.support_radius, spec.pin_radius);
    Ok([
        Cylinder::new(seat(particles, spec, -s2, rs, false)?, rs, kb),
        Cylinder::new(seat(particles, spec, s2, rs, false)?, rs, kb),
        Cylinder::new(seat(particles, spec, 0.0, rp, true)?, rp, kb),
    ])
}

/// The centre of a body of radius `r` placed at nominal `x` above (`above`) or below the
/// beam: in the nearest valley within ±2 r_max (a disk's diameter) of x whose normals have
/// |n_x| ≤ [`STEEP_SEAT`] (seated: touching two disks), else the flattest; for a support,
/// where the face layer has a hole there (every valley with max |n_x| > STEEP_SEAT), within
/// ±4, then ±8 r_max (the pin stays within ±2 r_max of the notch); else at x, touching the
/// beam ([`touching_place`]).
fn seat(
    particles: &Particles,
    spec: &LoadingSpec,
    x: f64,
    r: f64,
    above: bool,
) -> Result<[f64; 2]> {
    let mut found = None;
    let reaches: &[f64] = if above { &[2.0] } else { &[2.0, 4.0, 8.0] };
    for &reach in reaches {
        let range = reach * particles.max_radius();
        found = seated_place(particles, x, r, above, range, STEEP_SEAT).or(found);
        if found.is_some_and(|(_, slope)| slope <= STEEP_SEAT) {
            break;
        }
    }
    match found {
        Some((c, _)) => Ok(c),
        None => touching_place(particles, spec.span, x, r, above),
    }
}

/// The centre [x, y] of a body of radius `r` at `x` that just touches the beam from above
/// (`above`) or below; an input error naming x and the `span` when no particle is there.
fn touching_place(
    particles: &Particles,
    span: f64,
    x: f64,
    r: f64,
    above: bool,
) -> Result<[f64; 2]> {
    touching_height(particles, x, r, above)
        .map(|y| [x, y])
        .ok_or_else(|| {
            Error::input(format!(
                "bpm beam test: no particle under the body at x = {x} mm (span {span} mm)"
            ))
        })
}
