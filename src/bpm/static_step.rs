//! The implicit quasi-static step of a beam test: instead of integrating the motion, each
//! increment finds the static equilibrium of the disks and the bodies at a prescribed
//! increment s of the controlled quantity (CMOD, or the pin's travel), by Newton's method on
//! the linearized lattice (`static_lattice`), bordered by the control:
//!
//!   f_int(Δ) = λ q,   cᵀΔ = s,
//!
//! q = −e_y of the pin (the load pushes it down), λ = P/B, and c the gradient of the
//! controlled quantity (the CMOD gauge's weights, `Gauges::cmod_weights`, or −e_y of the pin).
//! Each iteration solves K a = −R and K b = q (R = f_int − λ q), then
//! δλ = (s − cᵀΔ − cᵀa)/(cᵀb) and Δ ← Δ + a + δλ b (Batoz & Dhatt 1979: displacement
//! control of a nonlinear structure through a bordered system). K is first the symmetric
//! tangent (`Matrix::SymmetricTangent`: the sliding contacts' coupling dropped, so LLᵀ or,
//! with softening bonds, LDLᵀ), and where that quasi-Newton fails the consistent tangent,
//! solved by GMRES on the factored symmetric tangent when contacts slide (`TangentSolver`;
//! LU the fallback). The quasi-Newton is abandoned at its first iteration that grows the
//! residual while contacts slide: on the seed's beam every one of its attempts went from an
//! unbalanced-force ratio of 2e-2 to 0.2–0.4 in two iterations and then ran to the stall
//! test (3–8 iterations lost an attempt), where on the scaled CN5-1 it mostly converges
//! (the consistent tangent at every sliding iteration cost 3.7 × GMRES's iterations and 19 %
//! more time there).
//!
//! **Converged** when the unbalanced-force ratio — the mean |R| of a disk (its θ part over r̄)
//! over the mean |F| of a loaded contact, the explicit integrator's measure — is at most the
//! tolerance. Every state of the law follows from the increment (a pure function of Δ and the
//! committed history), so a converged increment is consistent with its bond states.
//!
//! **Safeguards.** A Newton correction that would move a disk or a body by more than
//! [`TRUST`] r̄ is scaled down to that (a seated c_x does not count: the seat sets it; on the
//! seed's beam K's correction of a roller's c_x, about the stiffness of a contact's n_x² on
//! its seat, reached the limit at every iteration and held every step to 0.2–0.5 of
//! Newton's), an increment whose regularization springs carry
//! [`MAX_REGULARIZATION`] of the load is refused (the beam would have lost a support; a loose
//! disk moves at no cost), and after every update each body's c_x is seated exactly
//! (`StaticLattice::seat`: a body on a single disk has no stiffness along the contact's
//! tangent, so K cannot place it; a body may slide to the next valley of the face, up to 2 r̄,
//! as a frictionless roller does).
//!
//! **A disk that snaps through.** Past the peak of the scaled CN5-1 a disk at the crack's
//! flank loses its equilibrium as its last bonds soften: the near-singular disk asks Newton
//! for a move of about a radius at every increment, down to the smallest (measured: a disk
//! at the notch corner whose fully softened bond broke, left on a compressive contact and a
//! softening bond). Neither a dissipation-controlled increment (Gutiérrez 2004) nor an arc
//! length on the disks' translations found a path from there (tried, measured): the event is
//! local and dynamic. So where an increment at `min_step` finds no equilibrium, the disks
//! settle by explicit dynamics (`settling`): the pin moves by one nominal increment's travel
//! over [`MIN_SETTLE_STEPS`] steps, then is held until the unbalanced-force ratio is the
//! scene's `relax_tolerance` (at most [`MAX_SETTLE_STEPS`] steps); the supports seat as in
//! the explicit step, the ledger takes the bonds' dissipation and the damping's work, and the
//! static step goes on from where the disks came to rest. Where the path snaps back (under
//! CMOD control the pin rises as the CMOD grows), a held pin lets the crack run; there the
//! failed attempt's least-residual iterate, when it is within `relax_tolerance` of balance,
//! is taken as the state at the increment's CMOD, and its damaged zone alone settles, the
//! rest of the beam and the pin held (`Settling::DamagedZone`). At most
//! [`MAX_SETTLES`] settlings before an increment converges, else a numerical failure.
//! Newton is abandoned early when it stalls ([`STALL`]: a bond or contact switching branch
//! sends it round a 2-cycle) or diverges, so that a hopeless increment costs few
//! factorizations.
//!
//! **The start.** Before the first increment the pin slides down the face to a seat at zero
//! load (`BeamTest::seat_pin_at_rest`: where the face has no valley near the notch,
//! `BeamTest::new` leaves it on a single disk's flank, where a frictionless pin has no
//! equilibrium), and the first increment's energy balance is judged, and U_0 corrected, for
//! what the relaxed specimen's unbalanced forces (at `relax_tolerance`) store as it settles,
//! ½ R₀ᵀΔ (`Trial::settling`).
//!
//! **Jumps.** A converged increment may lie on another branch of the path (a body sliding
//! into another seat of the ragged face, bonds breaking at once): its own energy balance
//! ΔW − ΔU − ΔD is then off by about its work, where a smooth one is off by < 1e-3 of it. Such
//! an increment ([`JUMP`]) is refused like one that did not converge: halved, and at
//! `min_step` settled, so that the energy the snap releases goes into the damping's work
//! instead of out of the ledger.
//!
//! **Step size.** An increment that does not converge, or that breaks more than `max_breaks`
//! bonds, is repeated at half the size, down to `min_step`; after an increment that
//! converged in at most [`EASY_ITERATIONS`] iterations the next one grows by 1.5, up to the
//! nominal step. At `min_step` the disks settle (above); after [`MAX_SETTLES`] settlings
//! without a converged increment the step fails as a numerical failure (the committed state
//! stays the last converged one).
//!
//! **What a static state reports.** K = 0 (damping only from settlings); the pin force against the support
//! reactions, and every body's horizontal force, agree to the tolerance (they are parts of
//! R). W grows by the trapezoid ½ (P₀ + P₁) Δδ_pin (the supports do no work: fixed in y, free
//! in x, so F_x = 0); U and D are the law's, so W − U − D measures the trapezoid's error.
//! The disks a body touches have their rotation held, as in the explicit step
//! (`BeamTest::lock_rotations`, decided at the start of each increment): with their rotation
//! free the small beam of the tests carries 0.8 % less load at the same pin travel than the
//! explicit beam at rest; held, the two agree within 0.2 % (tests/bpm_static.rs).

use super::beam_test::{BeamState, BeamTest, BpmControl};
use super::checkpoint::{Decoder, Encoder};
use super::particles::Particles;
use super::settling::Settling;
use super::static_lattice::{
    Evaluation, Frame, Matrix, StaticLattice, TestParts, FIXED, REGULARIZATION,
};
use super::supports::{touching_height, BodyContact, VERTICAL_MARGIN};
use super::tangent_solver::{solve_bordered, LinearSolverKind, TangentSolver};
use crate::error::{Error, Result};
use crate::sparse::csr::dot;
use std::io::{Read, Write};
use std::time::Instant;

/// An increment that converged in at most this many iterations lets the next one grow.
pub const EASY_ITERATIONS: usize = 4;
/// The growth factor of the increment after an easy one.
const GROWTH: f64 = 1.5;
/// A reused factorization is renewed after an iteration that reduced the unbalanced-force
/// ratio by less than this factor.
const REFACTOR: f64 = 0.1;
/// Newton is abandoned (for the next matrix, or a halving) once the unbalanced-force ratio exceeds
/// this multiple of its value at the start of the increment, or of [`DIVERGENCE_FLOOR`] when
/// that is less: a converged state starts the next increment near the tolerance, and the
/// first correction that switches a bond's branch raises the ratio to 1e-4–1e-2 (measured
/// on the scaled CN5-1) without Newton diverging.
const DIVERGENCE: f64 = 1e3;
const DIVERGENCE_FLOOR: f64 = 1e-4;
/// A converged increment whose energy balance ΔW − ΔU − ΔD is off by more than this fraction
/// of its work (or of JUMP_FLOOR × W, when that is larger) jumped to another branch of the
/// path. Measured on the scaled CN5-1: smooth increments are off by < 1e-3 of their work;
/// the pin's slide into a new seat at CMOD 0.006 mm by about 1 × its work (0.0144 J), and an
/// increment that broke 5 bonds at once past the peak by −0.04 J against −0.016 J.
const JUMP: f64 = 0.1;
const JUMP_FLOOR: f64 = 1e-4;
/// Newton is abandoned after this many iterations without a new least residual.
const STALL: usize = 6;
/// A body's c_x that Newton moved by at most this (× r̄) in one iteration is not re-seated.
const SEAT_KEEP: f64 = 0.01;
/// The trust region of one Newton correction: the largest move of a disk or body, in r̄.
const TRUST: f64 = 0.25;
/// An increment whose regularization forces reach this fraction of the load is refused.
const MAX_REGULARIZATION: f64 = 1e-3;

/// The settings of the static steps.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StaticSettings {
    /// The nominal increment of the controlled quantity (CMOD or pin travel, mm).
    pub step: f64,
    /// The smallest increment after halvings (mm).
    pub min_step: f64,
    /// Newton iterations per attempt.
    pub max_iterations: usize,
    /// The largest unbalanced-force ratio of a converged state.
    pub tolerance: f64,
    /// The most bonds one increment may break before it is halved (above `min_step`).
    pub max_breaks: usize,
    /// The backend of the linear solves (`tangent_solver`).
    pub linear_solver: LinearSolverKind,
    /// How the bodies act on the disks: exact cylinders, or vertical from the first
    /// increment on (`supports`, "Vertical contact").
    pub body_contact: BodyContact,
}

impl StaticSettings {
    /// An input error naming the setting that is out of range.
    pub fn check(&self) -> Result<()> {
        let bad = |m: String| Err(Error::input(format!("bpm static step: {m}")));
        if !(self.step.is_finite() && self.step > 0.0) {
            return bad(format!("step must be > 0, got {}", self.step));
        }
        if !(self.min_step > 0.0 && self.min_step <= self.step) {
            return bad(format!(
                "min_step must be in (0, step = {}], got {}",
                self.step, self.min_step
            ));
        }
        if !(self.tolerance.is_finite() && self.tolerance > 0.0) {
            return bad(format!("tolerance must be > 0, got {}", self.tolerance));
        }
        if self.max_iterations == 0 {
            return bad("max_iterations must be ≥ 1".into());
        }
        Ok(())
    }
}

/// What the static steps cost so far.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct StaticStats {
    pub increments: u64,
    pub iterations: u64,
    pub factorizations: u64,
    /// Of the factorizations, those by LU (an unsymmetric K that GMRES on its symmetric part
    /// did not solve), and GMRES's iterations.
    pub lu_factorizations: u64,
    pub gmres_iterations: u64,
    /// Increments repeated at half the size.
    pub cutbacks: u64,
    /// Symbolic analyses (a new pattern after the contact list or the bodies' candidates
    /// changed).
    pub patterns: u64,
    /// Settlings by explicit dynamics, their steps and seconds.
    pub settles: u64,
    pub settle_steps: u64,
    pub settle_s: f64,
    /// Seconds in the numeric factorizations and solves, and in f_int and K.
    pub factor_s: f64,
    pub assemble_s: f64,
}

/// The static solver of a beam test: settings, the increment to try next, the pattern and
/// its symbolic factorization (reused while the contact list stays the same).
pub struct StaticSolver {
    pub settings: StaticSettings,
    /// The increment tried next (mm).
    pub next_step: f64,
    pub stats: StaticStats,
    threads: usize,
    system: Option<(StaticLattice, TangentSolver)>,
    /// The disks' centres when the bodies' candidates were last collected.
    collected_at: Option<Vec<[f64; 2]>>,
    /// Settlings since the last converged increment.
    settles_in_a_row: usize,
    /// The least-residual iterate of the last attempt at `min_step` that did not converge:
    /// where a settling of the damaged zone starts (`settling`).
    best_failure: Option<Trial>,
    /// The pin's travel per unit of the controlled quantity in the last increment.
    travel_rate: f64,
}

/// The most settlings (`BeamTest::settle`) before an increment converges; the explicit
/// steps of one: the pin's push, and the most in all (the scaled CN5-1's settlings took
/// 2 000–8 000 steps).
const MAX_SETTLES: usize = 3;
const MIN_SETTLE_STEPS: usize = 2_000;
const MAX_SETTLE_STEPS: usize = 50_000;

/// A converged increment, not yet committed.
struct Trial {
    delta: Vec<f64>,
    lambda: f64,
    evaluation: Evaluation,
    frame: Frame,
    iterations: usize,
    unbalanced: f64,
    breaks: usize,
    /// ½ R₀ᵀΔ (N·mm/mm), R₀ the committed state's residual: what its unbalanced forces add
    /// to ΔU + ΔD beside the pin's work as it comes to equilibrium. With f_int ≈ f₀ + KΔ,
    /// f₀ = λ₀ q + R₀ and KΔ = (λ₁ − λ₀) q − R₀ at convergence, ΔU + ΔD = f₀ᵀΔ + ½ ΔᵀKΔ =
    /// ½ (λ₀ + λ₁) qᵀΔ + ½ R₀ᵀΔ = W + ½ R₀ᵀΔ. Negligible from a converged state (R₀ at the
    /// tolerance); not from the relaxed specimen ([`BeamTest::advance_static`]).
    settling: f64,
}

/// A Newton iterate: a converged one, or one that did not converge kept for a settling of
/// its damaged zone ([`StaticSolver::best_failure`]).
struct Iterate {
    delta: Vec<f64>,
    lambda: f64,
    iterations: usize,
    unbalanced: f64,
}

/// An attempt's least-residual iterate since its first correction, when it is `kept` (at
/// `min_step`: only there can it start a settling).
struct LeastResidual {
    kept: bool,
    best: Option<Iterate>,
}

impl LeastResidual {
    fn kept_if(kept: bool) -> Self {
        LeastResidual { kept, best: None }
    }

    /// Keep (Δ, λ) when its ratio r is the least so far (f_int and K are evaluated again
    /// only for the iterate a settling takes: a copy at every new least would cost the
    /// pattern's values, with a condensed beam's dense blocks some 50 MB).
    fn offer(&mut self, delta: &[f64], lambda: f64, iterations: usize, r: f64) {
        if self.kept && iterations > 0 && self.best.as_ref().is_none_or(|b| r < b.unbalanced) {
            self.best = Some(Iterate {
                delta: delta.to_vec(),
                lambda,
                iterations,
                unbalanced: r,
            });
        }
    }
}

impl Iterate {
    /// The iterate as a state to commit, with its f_int and K, in its increment's frame (its
    /// breaks counted, no settling term).
    fn into_trial(self, evaluation: Evaluation, frame: Frame) -> Trial {
        let breaks = (evaluation.responses.iter())
            .filter(|r| r.failure.is_some())
            .count();
        Trial {
            delta: self.delta,
            lambda: self.lambda,
            evaluation,
            frame,
            iterations: self.iterations,
            unbalanced: self.unbalanced,
            breaks,
            settling: 0.0,
        }
    }
}

/// The unbalanced-force ratios of one attempt's Newton iterations, to abandon it early.
struct NewtonProgress {
    start: Option<f64>,
    previous: f64,
    /// The least ratio since the first correction, and its iteration.
    best: (f64, usize),
}

impl Default for NewtonProgress {
    fn default() -> Self {
        NewtonProgress {
            start: None,
            previous: f64::NAN,
            best: (f64::INFINITY, 1),
        }
    }
}

impl NewtonProgress {
    /// Record iteration `iterations`'s ratio; whether Newton diverged (beyond [`DIVERGENCE`]
    /// times its start, or [`DIVERGENCE_FLOOR`]) or stalled: no new least residual in
    /// [`STALL`] iterations (a bond or contact switching between two branches sends Newton
    /// round a 2-cycle), counted from the first correction (before it the residual is the
    /// last increment's, at the tolerance).
    fn hopeless(&mut self, unbalanced: f64, iterations: usize) -> bool {
        let start = *self.start.get_or_insert(unbalanced);
        self.previous = unbalanced;
        if iterations > 0 && unbalanced < self.best.0 {
            self.best = (unbalanced, iterations);
        }
        let diverged = unbalanced > DIVERGENCE * start.max(DIVERGENCE_FLOOR);
        let stalled = iterations > 0 && iterations >= self.best.1 + STALL;
        diverged || stalled
    }
}

impl StaticSolver {
    /// A solver with these settings (checked), its linear solves on `threads` threads.
    pub fn new(settings: StaticSettings, threads: usize) -> Result<Self> {
        settings.check()?;
        Ok(StaticSolver {
            settings,
            next_step: settings.step,
            stats: StaticStats::default(),
            threads,
            system: None,
            collected_at: None,
            settles_in_a_row: 0,
            best_failure: None,
            travel_rate: 0.0,
        })
    }
}

/// The linear solves' backend in use and, for multigrid, its last hierarchy (`None` before
/// the first increment).
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct LinearBackend {
    pub name: &'static str,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub multigrid: Option<crate::sparse::amg::Summary>,
}

impl StaticSolver {
    pub fn linear_backend(&self) -> Option<LinearBackend> {
        let (lattice, linear) = self.system.as_ref()?;
        Some(LinearBackend {
            name: linear.name(),
            multigrid: linear.hierarchy(lattice),
        })
    }
}

const STATE_TAG: &str = "fpz-bpm-static-2";

impl StaticSolver {
    /// Write what a resume needs: the next increment and the costs so far (the pattern and
    /// its factorization are rebuilt: the same contact list gives the same ones).
    pub fn write_state(&self, w: &mut impl Write) -> Result<()> {
        let mut e = Encoder::new(w);
        e.tag(STATE_TAG)?;
        e.f64(self.next_step)?;
        let st = &self.stats;
        for v in [
            st.increments,
            st.iterations,
            st.factorizations,
            st.lu_factorizations,
            st.gmres_iterations,
            st.cutbacks,
            st.patterns,
        ] {
            e.u64(v)?;
        }
        e.u64(st.settles)?;
        e.u64(st.settle_steps)?;
        e.f64(st.settle_s)?;
        e.f64(st.factor_s)?;
        e.f64(st.assemble_s)?;
        e.f64(self.travel_rate)?;
        e.u64(self.settles_in_a_row as u64)
    }

    /// Read what [`StaticSolver::write_state`] wrote.
    pub fn read_state(&mut self, r: &mut impl Read) -> Result<()> {
        let mut d = Decoder::new(r);
        d.tag(STATE_TAG)?;
        self.next_step = d.f64()?;
        let st = &mut self.stats;
        for v in [
            &mut st.increments,
            &mut st.iterations,
            &mut st.factorizations,
            &mut st.lu_factorizations,
            &mut st.gmres_iterations,
            &mut st.cutbacks,
            &mut st.patterns,
        ] {
            *v = d.u64()?;
        }
        st.settles = d.u64()?;
        st.settle_steps = d.u64()?;
        st.settle_s = d.f64()?;
        st.factor_s = d.f64()?;
        st.assemble_s = d.f64()?;
        self.travel_rate = d.f64()?;
        self.settles_in_a_row = d.u64()? as usize;
        Ok(())
    }
}

impl BeamTest {
    /// Before the first increment: the pin, lowered onto the relaxed beam at zero load, slides
    /// down the face to its rest place ([`downhill_seat`]), and the pin's travel is counted
    /// from there (`pin_start`). `BeamTest::new` puts the pin in a valley of the face within
    /// ±2 r_max of the notch when there is one; where there is none (a face disk standing
    /// proud of its neighbours), the pin rests on a single disk's flank, where a frictionless
    /// pin has no equilibrium under any load: the horizontal force k δ n_x ≠ 0 for every
    /// overlap δ > 0. The explicit step's over-damped seating slides it off as the servo
    /// pushes; a static increment cannot (measured, the small beam of seed 7: the pin on the
    /// flank of disk 424, n = (−0.216, −0.976), its other candidates 0.43–0.72 mm away; each
    /// Newton correction slid the pin along the flank by the trust region while the disks did
    /// not move, the unbalanced-force ratio 5.1e-4 for 12 iterations, until the pin fell into
    /// the valley 0.97 mm to the right, 0.47 mm lower, with overlaps of 0.008 and 0.031 mm:
    /// diverged at every step size). Seated so, the pin does no work (it touches the face
    /// with zero overlap all the way) and stores nothing. A pin already in a valley stays.
    fn seat_pin_at_rest(&mut self) -> Result<()> {
        let pin = &self.bodies[2];
        let reach = 4.0 * self.particles.max_radius();
        let Some(centre) = downhill_seat(&self.particles, pin.centre, pin.radius, reach) else {
            return Err(Error::Numerical(format!(
                "bpm static step: the pin at x = {:.4} mm finds no seat on the beam's top face \
                 within {reach:.3} mm (the face falls away from it)",
                pin.centre[0]
            )));
        };
        self.bodies[2].centre = centre;
        self.pin_start = centre;
        self.body_previous[2] = centre;
        Ok(())
    }

    /// Before an increment: the contact list and the bodies' candidates renewed where the
    /// disks moved, the rotation of the disks the bodies touch held, and the pattern (and its
    /// symbolic factorization) rebuilt when these changed it.
    fn prepare_static(&mut self, solver: &mut StaticSolver) -> Result<()> {
        if self.contacts.needs_rebuild(&self.particles) {
            self.contacts.rebuild(&self.particles);
        }
        // Candidates within two disk radii: a body seats by sliding along the face (up to
        // 2 r̄ in an increment, `StaticLattice::seat`); collected again after a body or the
        // disks moved by a quarter of that (the pattern then changes).
        let margin = 2.0 * self.particles.max_radius();
        let moved = solver.collected_at.as_ref().is_none_or(|at| {
            let limit = (0.25 * margin).powi(2);
            (self.particles.x.iter().zip(at))
                .any(|(x, a)| (x[0] - a[0]).powi(2) + (x[1] - a[1]).powi(2) > limit)
        });
        let mut collected = false;
        for body in &mut self.bodies {
            collected |= body.collect_within(&self.particles, margin, moved);
        }
        if solver.settings.body_contact == BodyContact::Vertical && !self.has_vertical_contact() {
            let margin = VERTICAL_MARGIN * self.particles.max_radius();
            for body in &mut self.bodies {
                body.freeze_vertical(&self.particles, margin);
            }
            collected = true;
        }
        if collected || moved {
            solver.collected_at = Some(self.particles.x.clone());
        }
        // Hold the rotation of the disks the bodies touch, as the explicit step does.
        let mut touched: Vec<(usize, [f64; 2])> = (self.bodies.iter())
            .flat_map(|c| c.action(&self.particles).forces)
            .collect();
        touched.sort_by_key(|(p, _)| *p);
        touched.dedup_by_key(|(p, _)| *p);
        self.lock_rotations(&touched);
        let fits = (solver.system.as_ref()).is_some_and(|(lattice, _)| {
            lattice.fits(&self.contacts, &self.bodies, self.body_dofs(), &self.locked)
        });
        if !fits {
            let lattice = StaticLattice::new(
                &self.particles,
                &self.contacts,
                &self.bodies,
                self.body_dofs(),
                &self.locked,
                self.foundation.as_ref(),
            );
            let linear =
                TangentSolver::new(&lattice, solver.settings.linear_solver, solver.threads)?;
            solver.system = Some((lattice, linear));
            solver.stats.patterns += 1;
        }
        Ok(())
    }

    /// The static system at the committed state (no rotation held) and its evaluation at
    /// Δ = 0 with the symmetric tangent: K of the beam as it stands, for tools that measure
    /// it (`bpm::far_field`'s tests and example).
    pub fn tangent_at_rest(&self) -> (StaticLattice, Evaluation) {
        let (p, c, b) = (&self.particles, &self.contacts, &self.bodies);
        let foundation = self.foundation.as_ref();
        let lattice = StaticLattice::new(p, c, b, self.body_dofs(), &[], foundation);
        let frame = lattice.frame(p, c, b);
        let parts = TestParts {
            particles: p,
            contacts: c,
            law: &self.law,
            bodies: b,
            foundation,
        };
        let zero = vec![0.0; lattice.n];
        let evaluation = lattice.evaluate(&frame, &parts, &zero, Matrix::SymmetricTangent);
        (lattice, evaluation)
    }

    /// One converged static increment (halved as needed, see the module documentation); the
    /// state after it.
    pub fn advance_static(&mut self, solver: &mut StaticSolver) -> Result<BeamState> {
        if self.steps == 0 {
            self.seat_pin_at_rest()?;
        }
        self.prepare_static(solver)?;
        let settings = solver.settings;
        loop {
            let s = solver.next_step;
            // The symmetric quasi-Newton first (cheap factorizations), then Newton.
            let mut attempt = self.static_attempt(solver, s, Matrix::SymmetricTangent);
            if matches!(attempt, Err(Error::Numerical(_))) {
                attempt = self.static_attempt(solver, s, Matrix::Tangent);
            }
            if let Ok(trial) = &attempt {
                let (work, mut error) = self.increment_balance(solver, trial);
                if self.steps == 0 {
                    // The first increment starts from the relaxed specimen, at the relaxation's
                    // unbalanced-force ratio (`relax_tolerance`, 1e-3), not the static
                    // tolerance: what its unbalanced forces store as it settles, ½ R₀ᵀΔ
                    // (`Trial::settling`), is no jump. Measured, the small beam of seed 7:
                    // ΔW − ΔU − ΔD = −5.5e-7 N·mm/mm against a work of 5.5e-6 at 0.1 µm, and
                    // still −1.1e-7 against 9.9e-7 at min_step (refused as jumps at every
                    // size); less ½ R₀ᵀΔ, −2.3e-8 and −6.2e-9 (0.4 %, 0.6 % of the work).
                    error += trial.settling;
                }
                if error.abs() > JUMP * work.abs().max(JUMP_FLOOR * self.ledger.external) {
                    // Converged, but not to the continuation of the path: a snap (a body
                    // sliding into another seat, bonds breaking at once) released energy the
                    // static step cannot follow; halved, and at min_step settled.
                    attempt = Err(Error::Numerical(format!(
                        "the equilibrium path jumps: the increment's energy balance is off by \
                         {error:.3e} N·mm/mm against a work of {work:.3e}"
                    )));
                }
            }
            let failed = matches!(attempt, Err(Error::Numerical(_)));
            if s <= settings.min_step && failed && solver.settles_in_a_row < MAX_SETTLES {
                // No equilibrium at the smallest increment: a disk snapping through as its
                // last bond softens (module documentation). Measured on the seed's beam past
                // its peak, the whole beam settling under a held pin: pushed up by the
                // smallest increment's travel, three settlings did not leave a kink of the
                // path; by a nominal increment's, the beam unloaded (CMOD back from 0.0315 to
                // 0.0259 mm) or the crack ran (1 842.9 N to 1 394.9 N).
                let t = Instant::now();
                let zone_start = match self.spec.control {
                    BpmControl::Cmod if solver.travel_rate < 0.0 => solver.best_failure.take(),
                    _ => None,
                }
                .filter(|best| best.unbalanced <= self.spec.relax_tolerance);
                let settling = match zone_start {
                    Some(best) => {
                        self.commit_static(solver, s, best);
                        Settling::DamagedZone
                    }
                    None if solver.travel_rate >= 0.0 => {
                        Settling::PinTravel(solver.travel_rate * settings.step)
                    }
                    None => Settling::PinTravel(solver.travel_rate * settings.min_step),
                };
                let steps = self.settle(
                    settling,
                    self.spec.relax_tolerance,
                    MIN_SETTLE_STEPS,
                    MAX_SETTLE_STEPS,
                )?;
                solver.stats.settles += 1;
                solver.stats.settle_steps += steps;
                solver.stats.settle_s += t.elapsed().as_secs_f64();
                solver.settles_in_a_row += 1;
                solver.next_step = (settings.step / 8.0).max(settings.min_step);
                return self.advance_static(solver);
            }
            let accepted = match &attempt {
                Ok(t) => t.breaks <= settings.max_breaks || s <= settings.min_step,
                Err(Error::Numerical(_)) => false,
                Err(_) => return attempt.map(|_| self.last),
            };
            if accepted {
                let trial = attempt.expect("accepted");
                if self.steps == 0 {
                    // U_0, the relaxed specimen's stored energy, takes what its settling
                    // stores (above): U counts the loading's energy, W = U + D holds from the
                    // first row.
                    self.locked_in += trial.settling;
                }
                let easy = trial.iterations <= EASY_ITERATIONS;
                let travel_before = self.last.pin_displacement;
                let state = self.commit_static(solver, s, trial);
                solver.travel_rate = (state.pin_displacement - travel_before) / s;
                if easy {
                    solver.next_step = (GROWTH * s).min(settings.step);
                }
                solver.stats.increments += 1;
                solver.settles_in_a_row = 0;
                return Ok(state);
            }
            if s <= settings.min_step {
                let why = attempt.err().map_or_else(String::new, |e| e.to_string());
                return Err(Error::Numerical(format!(
                    "bpm static step: no equilibrium at the smallest increment ({:e} mm) from \
                     CMOD {:.6} mm, load {:.2} N, after {MAX_SETTLES} settlings by explicit \
                     dynamics: {why}",
                    s, self.last.cmod, self.last.load
                )));
            }
            solver.next_step = (0.5 * s).max(settings.min_step);
            solver.stats.cutbacks += 1;
        }
    }

    /// The work of a converged increment, ½ (λ₀ + λ₁) Δδ_pin, and its balance error
    /// ΔW − ΔU − ΔD (both per unit thickness).
    fn increment_balance(&self, solver: &StaticSolver, trial: &Trial) -> (f64, f64) {
        let (lattice, _) = solver.system.as_ref().expect("the system is built");
        let b = self.particles.thickness;
        let e = &trial.evaluation;
        let travel = -lattice.body_increment(&trial.delta, 2)[1];
        let work = 0.5 * (self.last.load / b + trial.lambda) * travel;
        let bodies: f64 = (e.body_forces.iter().zip(&e.body_overlaps))
            .map(|(f, o)| 0.5 * f * o.max(0.0))
            .sum();
        let stored =
            e.responses.iter().map(|r| r.stored).sum::<f64>() + e.foundation_stored + bodies
                - self.locked_in;
        let dissipated: f64 = e.responses.iter().map(|r| r.dissipated).sum();
        (work, work - (stored - self.last.stored / b) - dissipated)
    }

    /// The regularization must stay negligible: a beam that has lost its support would be held
    /// by it alone (ε Σ|Δ| ≈ P), while a loose disk moves freely at no cost.
    fn check_regularization(
        &self,
        lattice: &StaticLattice,
        delta: &[f64],
        lambda: f64,
    ) -> Result<()> {
        let held =
            REGULARIZATION * self.law.kn() * total_disk_move(lattice, self.particles.len(), delta);
        if held > MAX_REGULARIZATION * lambda.abs().max(1e-12) {
            return Err(Error::Numerical(format!(
                "the disks are held by the regularization alone ({held:.3e} N/mm against a load \
                 of {lambda:.3e} N/mm): the beam has lost a support"
            )));
        }
        Ok(())
    }

    /// c, the gradient of the controlled quantity over the unknowns: the CMOD gauge's weights
    /// on the disks' u_x, or −e_y of the pin.
    fn control_gradient(&self, lattice: &StaticLattice) -> Vec<f64> {
        let mut c = vec![0.0; lattice.n];
        match self.spec.control {
            BpmControl::Cmod => {
                for (p, w) in self.gauges.cmod_weights(&self.reference) {
                    let e = lattice.eq[3 * p];
                    if e != FIXED {
                        c[e] += w;
                    }
                }
            }
            BpmControl::PinVelocity => c[lattice.body_eq[2][1]] = -1.0,
        }
        c
    }

    /// Newton's iterations for the increment `s`, from the committed state.
    fn static_attempt(&self, solver: &mut StaticSolver, s: f64, matrix: Matrix) -> Result<Trial> {
        let settings = solver.settings;
        let (lattice, linear) = solver.system.as_mut().expect("the system is built");
        let n = lattice.n;
        let frame = lattice.frame(&self.particles, &self.contacts, &self.bodies);
        let parts = TestParts {
            particles: &self.particles,
            contacts: &self.contacts,
            law: &self.law,
            bodies: &self.bodies,
            foundation: self.foundation.as_ref(),
        };
        let seat = |delta: &mut [f64], around: [f64; 3], keep: f64| {
            lattice
                .seat(&frame, delta, around, keep)
                .map_err(Error::Numerical)
        };
        let body_x = |delta: &[f64]| [0, 1, 2].map(|b| lattice.body_increment(delta, b)[0]);
        let mut q = vec![0.0; n];
        q[lattice.body_eq[2][1]] = -1.0; // the pin's c_y
        let c = self.control_gradient(lattice);
        let mean_radius = self.particles.radius.iter().sum::<f64>() / self.particles.len() as f64;
        let mut lambda = self.last.load / self.particles.thickness;
        let mut delta = vec![0.0; n];
        seat(&mut delta, [0.0; 3], -1.0)?;
        let mut rhs = vec![0.0; 2 * n];
        let mut iterations = 0;
        let mut progress = NewtonProgress::default();
        // R₀, the committed state's residual (at the tolerance, but for the relaxed specimen).
        let mut start_residual: Option<Vec<f64>> = None;
        solver.best_failure = None;
        let mut least = LeastResidual::kept_if(s <= settings.min_step);
        loop {
            let t = Instant::now();
            let evaluation = lattice.evaluate(&frame, &parts, &delta, matrix);
            solver.stats.assemble_s += t.elapsed().as_secs_f64();
            let residual: Vec<f64> = (evaluation.f_int.iter().zip(&q))
                .map(|(f, q)| f - lambda * q)
                .collect();
            let unbalanced =
                unbalanced_ratio(lattice, &self.particles.radius, &evaluation, &residual);
            self.check_regularization(lattice, &delta, lambda)?;
            if iterations > 0 && unbalanced <= settings.tolerance {
                let r0 = start_residual.as_deref().unwrap_or(&residual);
                let settling = 0.5 * dot(r0, &delta);
                let converged = Iterate {
                    delta,
                    lambda,
                    iterations,
                    unbalanced,
                };
                return Ok(Trial {
                    settling,
                    ..converged.into_trial(evaluation, frame)
                });
            }
            if start_residual.is_none() {
                start_residual = Some(residual.clone());
            }
            least.offer(&delta, lambda, iterations, unbalanced);
            let previous = progress.previous;
            let diverges = matrix == Matrix::SymmetricTangent && evaluation.sliding;
            let failure = if diverges && unbalanced > previous {
                Some(quasi_newton_diverges(iterations, unbalanced))
            } else if progress.hopeless(unbalanced, iterations)
                || iterations == settings.max_iterations
            {
                Some(not_converged(iterations, unbalanced, settings.tolerance))
            } else {
                None
            };
            if let Some(e) = failure {
                solver.best_failure = least.best.map(|b| {
                    let evaluation = lattice.evaluate(&frame, &parts, &b.delta, matrix);
                    b.into_trial(evaluation, frame)
                });
                return Err(e);
            }
            // Modified Newton: K is factored at the first iteration and again only when the
            // last iteration reduced the residual by less than REFACTOR (as in a
            // slowly converging Newton).
            let t = Instant::now();
            let refactor = iterations == 0 || unbalanced > REFACTOR * previous;
            if refactor {
                solver.stats.factorizations += 1;
            }
            // K_sym beside an unsymmetric K, for the direct backend's GMRES (`TangentSolver`).
            let symmetric = (refactor && evaluation.unsymmetric && linear.factors_symmetric_part())
                .then(|| {
                    (lattice.evaluate(&frame, &parts, &delta, Matrix::SymmetricTangent)).values
                });
            solve_bordered(
                lattice,
                &parts,
                linear,
                &evaluation,
                symmetric.as_deref(),
                &residual,
                &q,
                &mut rhs,
                refactor,
                &mut solver.stats,
            )?;
            solver.stats.factor_s += t.elapsed().as_secs_f64();
            let control = Prescribed {
                c: &c,
                s,
                mean_radius,
            };
            let (correction, dl) =
                bordered_correction(lattice, &evaluation, &control, &delta, &rhs)?;
            let before = body_x(&delta);
            for (d, x) in delta.iter_mut().zip(&correction) {
                *d += x;
            }
            seat(&mut delta, before, SEAT_KEEP * mean_radius)?;
            lambda += dl;
            iterations += 1;
            solver.stats.iterations += 1;
        }
    }

    /// Make a converged increment the committed state; the state after it.
    fn commit_static(&mut self, solver: &StaticSolver, s: f64, trial: Trial) -> BeamState {
        let (lattice, _) = solver.system.as_ref().expect("the system is built");
        let Trial {
            delta,
            lambda,
            evaluation,
            frame,
            unbalanced,
            ..
        } = trial;
        let b = self.particles.thickness;
        let pin_before = self.bodies[2].centre;
        for p in 0..self.particles.len() {
            let d = lattice.disk_increment(&delta, p);
            self.particles.x[p][0] += d[0];
            self.particles.x[p][1] += d[1];
            self.particles.theta[p] += d[2];
            self.particles.v[p] = [0.0; 2];
            self.particles.omega[p] = 0.0;
        }
        for (k, body) in self.bodies.iter_mut().enumerate() {
            let d = lattice.body_increment(&delta, k);
            body.centre[0] += d[0];
            body.centre[1] += d[1];
        }
        // The bodies' forces on the particles, F_p = k δ_b n_b, and their sums on each body.
        let mut on_body = [[0.0f64; 2]; 3];
        let mut body_energy = 0.0;
        let mut anchor = 0.0;
        for (k, &(bi, p)) in lattice.body_pairs.iter().enumerate() {
            let (f, n) = (evaluation.body_forces[k], evaluation.body_normals[k]);
            on_body[bi][0] -= f * n[0];
            on_body[bi][1] -= f * n[1];
            body_energy += 0.5 * f * evaluation.body_overlaps[k].max(0.0);
            if p == self.anchor {
                anchor += f * n[0];
            }
        }
        self.steps += 1;
        let mut stored = evaluation.foundation_stored;
        let (mut softening, mut dissipated) = (0.0, 0.0);
        self.forces.clear();
        for (c, r) in evaluation.responses.iter().enumerate() {
            let [i, j] = self.contacts.pairs[c];
            stored += r.stored;
            softening += r.bond_dissipated;
            dissipated += r.dissipated;
            if let Some(mode) = r.failure {
                self.ledger.broken[mode as usize] += 1;
                self.record_breakage(c, mode);
            }
            if i as usize == self.anchor || j as usize == self.anchor {
                let n = frame.normals[c];
                let fx = r.normal * n[0] - r.shear * n[1];
                anchor += if i as usize == self.anchor { fx } else { -fx };
            }
            self.contacts.history[c] = r.history;
            self.forces.push([r.normal, r.shear]);
        }
        self.ledger.softening += softening;
        self.ledger.friction += dissipated - softening;
        // W += ½ (P₀ + P₁) Δδ_pin, per unit thickness.
        let travel = pin_before[1] - self.bodies[2].centre[1];
        self.ledger.external += 0.5 * (self.last.load / b + lambda) * travel;
        if self.spec.rate > 0.0 {
            self.time += s / self.spec.rate;
        }
        self.body_previous = self.bodies.each_ref().map(|b| b.centre);
        self.body_force_previous = on_body.map(|f| [-f[0], -f[1]]);
        let onset = self.law.peak_opening();
        self.last = BeamState {
            step: self.steps,
            time: self.time,
            pin_displacement: self.pin_start[1] - self.bodies[2].centre[1],
            pin_velocity: 0.0,
            load: b * on_body[2][1],
            reactions: [-b * on_body[0][1], -b * on_body[1][1]],
            cmod: self.gauges.cmod(&self.particles, &self.reference),
            deflection: self.gauges.deflection(&self.particles, &self.reference),
            kinetic: 0.0,
            stored: b * (stored + body_energy - self.locked_in),
            dissipated_softening: b * self.ledger.softening,
            dissipated_friction: b * self.ledger.friction,
            damping_work: b * self.ledger.damping,
            external_work: b * self.ledger.external,
            bonds_broken: self.ledger.broken,
            bonds_softening: (self.contacts.history.iter())
                .filter(|h| h.is_softening(onset))
                .count(),
            unbalanced_force_ratio: unbalanced,
            body_horizontal: [0, 1, 2].map(|k| b * on_body[k][0]),
            anchor_force: -b * anchor,
        };
        self.last
    }
}

/// What an increment prescribes: c, the controlled quantity's gradient, its increment s
/// (mm), and r̄ (mm) for the trust region.
struct Prescribed<'a> {
    c: &'a [f64],
    s: f64,
    mean_radius: f64,
}

/// The bordered Newton correction from `rhs` = [a; b] (K a = −R, K b = q):
/// δλ = (s − cᵀΔ − cᵀa)/(cᵀb) and d = a + δλ b, both scaled down so that no disk or body
/// moves by more than [`TRUST`] r̄ (the constraint then holds at the next iteration);
/// (d, δλ). An error when the load does not move the controlled quantity.
fn bordered_correction(
    lattice: &StaticLattice,
    evaluation: &Evaluation,
    control: &Prescribed<'_>,
    delta: &[f64],
    rhs: &[f64],
) -> Result<(Vec<f64>, f64)> {
    let (a, b) = rhs.split_at(lattice.n);
    let c = control.c;
    let cb = dot(c, b);
    if !(cb.is_finite() && cb != 0.0) {
        return Err(Error::Numerical(format!(
            "the load does not move the controlled quantity (cᵀK⁻¹q = {cb:e}): the pin \
             touches no disk (its nearest gap {:.3e} mm)",
            pin_gap(lattice, evaluation)
        )));
    }
    let dl = (control.s - dot(c, delta) - dot(c, a)) / cb;
    let correction: Vec<f64> = a.iter().zip(b).map(|(a, b)| a + dl * b).collect();
    let disks = lattice.eq.len() / 3;
    let largest = largest_move(lattice, disks, &correction);
    let scale = (TRUST * control.mean_radius / largest).min(1.0);
    Ok((correction.iter().map(|x| scale * x).collect(), scale * dl))
}

/// Where a frictionless cylinder of radius R resting on the particles from above at x_0 comes
/// to rest at zero load: it slides down its touching height h(x) ([`touching_height`], the
/// upper envelope of the caps y_p + √((R + r_p)² − (x − x_p)²)) to the nearest local minimum
/// on the side where h falls (a crossing of two caps: the cylinder touches two particles, a
/// stable seat). The centre (x, h(x)); `centre` itself when h rises on both sides of x_0
/// (a valley already, or the top of a single particle: an equilibrium too); `None` when h
/// keeps falling for `reach` (mm).
fn downhill_seat(
    particles: &Particles,
    centre: [f64; 2],
    radius: f64,
    reach: f64,
) -> Option<[f64; 2]> {
    let h = |x: f64| touching_height(particles, x, radius, true);
    let x_0 = centre[0];
    let here = h(x_0)?;
    // The side where h falls (the pin's horizontal force points there).
    let probe = 1e-6 * particles.max_radius();
    let (left, right) = (h(x_0 - probe)?, h(x_0 + probe)?);
    let side = if right < here && right <= left {
        1.0
    } else if left < here {
        -1.0
    } else {
        return Some(centre);
    };
    // March downhill in steps of r_max/100 until h rises; the minimum is then within the last
    // two steps, where golden-section search finds it (h is V-shaped at a crossing, so the
    // search converges to rounding).
    let step = 0.01 * particles.max_radius();
    let (mut before, mut at, mut h_at) = (x_0, x_0, here);
    let mut next = x_0 + side * step;
    let mut h_next = h(next)?;
    while h_next < h_at {
        if (next - x_0).abs() > reach {
            return None;
        }
        (before, at, h_at) = (at, next, h_next);
        next += side * step;
        h_next = h(next)?;
    }
    let (mut lo, mut hi) = (before.min(next), before.max(next));
    const GOLDEN: f64 = 0.618_033_988_749_894_9;
    for _ in 0..200 {
        let (x1, x2) = (hi - GOLDEN * (hi - lo), lo + GOLDEN * (hi - lo));
        if h(x1)? <= h(x2)? {
            hi = x2;
        } else {
            lo = x1;
        }
        if hi - lo <= 1e-14 * (1.0 + x_0.abs()) {
            break;
        }
    }
    let x = 0.5 * (lo + hi);
    Some([x, h(x)?])
}

/// Σ_p |Δx_p| over the disks (mm).
fn total_disk_move(lattice: &StaticLattice, disks: usize, delta: &[f64]) -> f64 {
    (0..disks)
        .map(|p| {
            let d = lattice.disk_increment(delta, p);
            d[0].hypot(d[1])
        })
        .sum()
}

/// The pin's smallest gap to a candidate disk (mm; < 0 an overlap).
fn pin_gap(lattice: &StaticLattice, evaluation: &Evaluation) -> f64 {
    (lattice.body_pairs.iter().zip(&evaluation.body_overlaps))
        .filter(|((b, _), _)| *b == 2)
        .map(|(_, o)| -o)
        .fold(f64::INFINITY, f64::min)
}

/// The symmetric quasi-Newton misses the sliding coupling, and its last iteration grew the
/// residual: Newton on the consistent tangent instead, from the start.
/// Newton did not reach the tolerance: its last ratio.
fn not_converged(iterations: usize, unbalanced: f64, tolerance: f64) -> Error {
    Error::Numerical(format!(
        "not converged in {iterations} iterations (unbalanced-force ratio {unbalanced:.2e}, \
         tolerance {tolerance:.1e})"
    ))
}

fn quasi_newton_diverges(iterations: usize, unbalanced: f64) -> Error {
    Error::Numerical(format!(
        "the symmetric tangent's iteration {iterations} grew the unbalanced-force ratio to \
         {unbalanced:.2e} where contacts slide"
    ))
}

/// The largest |Δx| of a disk or a body in `delta` (mm); a seated c_x does not count (the
/// seat sets it after the update).
fn largest_move(lattice: &StaticLattice, disks: usize, delta: &[f64]) -> f64 {
    let disk = (0..disks)
        .map(|p| {
            let d = lattice.disk_increment(delta, p);
            d[0].hypot(d[1])
        })
        .fold(0.0f64, f64::max);
    (0..3)
        .map(|b| {
            let d = lattice.body_increment(delta, b);
            if lattice.is_seated(b) {
                d[1].abs()
            } else {
                d[0].hypot(d[1])
            }
        })
        .fold(disk, f64::max)
}

/// The mean |F| of a loaded contact (N/mm; 0 without one).
fn mean_contact_force(evaluation: &Evaluation) -> f64 {
    let (mut total, mut loaded) = (0.0, 0usize);
    for r in &evaluation.responses {
        let f = r.normal.hypot(r.shear);
        if f > 0.0 {
            total += f;
            loaded += 1;
        }
    }
    if loaded == 0 {
        0.0
    } else {
        total / loaded as f64
    }
}

/// The unbalanced-force ratio of a residual: the mean |R| of a disk, |(R_x, R_y, R_θ/r)|,
/// over the mean |F| of a loaded contact.
fn unbalanced_ratio(
    lattice: &StaticLattice,
    radius: &[f64],
    evaluation: &Evaluation,
    residual: &[f64],
) -> f64 {
    let at = |e: usize| if e == FIXED { 0.0 } else { residual[e] };
    let unbalanced: f64 = (0..radius.len())
        .map(|p| {
            let [x, y, t] = [0, 1, 2].map(|k| at(lattice.eq[3 * p + k]));
            (x * x + y * y + (t / radius[p]).powi(2)).sqrt()
        })
        .sum();
    let mean = mean_contact_force(evaluation);
    if mean == 0.0 {
        return unbalanced;
    }
    (unbalanced / radius.len() as f64) / mean
}
