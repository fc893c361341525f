//! A settling: explicit steps (`BeamTest::advance`: damped, the bodies seating in x) from a
//! static state until the disks are at rest again — the static step's way across a disk that
//! snaps through (`static_step`, "A disk that snaps through"). The disks move as dynamics
//! moves them, the ledger takes the bonds' dissipation and the damping's work, and the kinetic
//! energy left at the end is counted as damping (the state, `state()`, is at rest; the time
//! column does not move).
//!
//! * [`Settling::PinTravel`]: the whole beam settles; the pin moves by the travel at a
//!   constant speed over the first `min_steps` steps, then is held.
//! * [`Settling::DamagedZone`]: the disks of the damaged zone settle — those of a bond that
//!   softened or broke, and [`ZONE_RINGS`] rings of their contact partners — with the rest of
//!   the beam and the pin held. Past a peak where the static path snaps back (the pin rises as
//!   the CMOD grows) a whole beam settling under a held pin is unstable: its strain energy
//!   drives the crack on until it arrests at a lower load (measured on the seed's beam: from
//!   1 842.9 N to 1 394.9 N in one settling). Held around the damaged zone, the beam keeps its
//!   CMOD and its load, and only the snap inside the zone runs; the static step, under its
//!   control again, then balances the rest. (A CMOD servo instead of the held pin was tried:
//!   the pin's push reaches the mouth only after a wave's transit of the beam, and with a
//!   time constant of two transits of the seed's height the servo drove the beam past its
//!   peak load and off the pin; one long enough, as the explicit runs' 20 spans, would take
//!   some 20 min a settling.) The unbalanced-force ratio is then taken over the zone's disks.

use super::beam_test::{BeamTest, BpmControl, RELAX_CHUNK};
use super::schedule::RateSchedule;
use crate::error::Result;

/// What moves in a settling.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Settling {
    /// The whole beam, the pin pushed by this travel (mm, down positive) and held.
    PinTravel(f64),
    /// The damaged zone, the rest of the beam and the pin held.
    DamagedZone,
}

/// The rings of contact partners around the damaged disks that settle with them.
pub const ZONE_RINGS: usize = 2;

impl BeamTest {
    /// Settle from the current state (`settling`: what moves): the push over `min_steps`
    /// steps (rounded up to the check's chunk), then held until the unbalanced-force ratio of
    /// the moving disks is at most `tolerance`, at most `max_steps` in all; the steps taken.
    pub fn settle(
        &mut self,
        settling: Settling,
        tolerance: f64,
        min_steps: usize,
        max_steps: usize,
    ) -> Result<u64> {
        let (spec, time) = (self.spec.clone(), self.time);
        let min_steps = min_steps.div_ceil(RELAX_CHUNK).max(1) * RELAX_CHUNK;
        self.spec.control = BpmControl::PinVelocity;
        self.spec.schedule = RateSchedule::default();
        let n = self.particles.len();
        let (travel, held) = match settling {
            Settling::PinTravel(travel) => (travel, Vec::new()),
            Settling::DamagedZone => (0.0, self.hold_outside_damaged_zone()),
        };
        // The ratio is a mean over all disks; the held ones add nothing to it.
        let moving = (n - held.len()).max(1) as f64 / n as f64;
        self.spec.rate = travel / (min_steps as f64 * self.integrator.dt);
        let mut steps = 0;
        let mut state = self.last;
        let settled = loop {
            let ratio = state.unbalanced_force_ratio / moving;
            if (steps >= min_steps && ratio <= tolerance) || steps >= max_steps {
                break Ok(());
            }
            if steps == min_steps {
                self.spec.rate = 0.0;
            }
            match self.advance(RELAX_CHUNK) {
                Ok(s) => state = s,
                Err(e) => break Err(e),
            }
            steps += RELAX_CHUNK;
        };
        for (p, fixed) in held {
            self.particles.fixed[p] = fixed;
        }
        self.spec = spec;
        self.time = time;
        settled?;
        self.ledger.damping += state.kinetic / self.particles.thickness;
        for p in 0..n {
            self.particles.v[p] = [0.0; 2];
            self.particles.omega[p] = 0.0;
        }
        self.last.kinetic = 0.0;
        self.last.time = time;
        self.last.damping_work = self.particles.thickness * self.ledger.damping;
        Ok(steps as u64)
    }

    /// Hold every disk outside the damaged zone (module documentation); the held disks with
    /// their `fixed` flags before.
    fn hold_outside_damaged_zone(&mut self) -> Vec<(usize, [bool; 3])> {
        let n = self.particles.len();
        let onset = self.law.peak_opening();
        let mut zone = vec![false; n];
        let c = &self.contacts;
        for (&[i, j], h) in c.pairs.iter().zip(&c.history) {
            if h.is_softening(onset) {
                zone[i as usize] = true;
                zone[j as usize] = true;
            }
        }
        for p in self.breakages.iter().flat_map(|b| b.particles) {
            zone[p] = true;
        }
        for _ in 0..ZONE_RINGS {
            let ring = zone.clone();
            for &[i, j] in &c.pairs {
                let (i, j) = (i as usize, j as usize);
                zone[i] |= ring[j];
                zone[j] |= ring[i];
            }
        }
        let mut held = Vec::new();
        for p in (0..n).filter(|&p| !zone[p]) {
            held.push((p, self.particles.fixed[p]));
            self.particles.fixed[p] = [true; 3];
        }
        held
    }
}
