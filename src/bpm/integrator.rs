//! Explicit central differences (leapfrog, as PFC) for the disks, with local non-viscous
//! damping, the critical time step and the energy of each step.
//!
//! # The step (from t_n to t_{n+1})
//!
//! With the half-step velocities v_{n−½}, ω_{n−½} and the centres x_n:
//! 1. every contact (in parallel, into a per-contact array): n = (x_j − x_i)/|x_j − x_i|,
//!    t = (−n_y, n_x), u_n = |x_j − x_i| − r_i − r_j, the shear increment
//!    Δu_s = Δt [(v_j − v_i)·t − (ω_i r_i + ω_j r_j)], u_s = u_s,committed + Δu_s, then the
//!    law ([`ContactLaw::eval`]) → F_n, F_s. Particle i receives F = F_n n + F_s t and the
//!    moment M_i = r_i F_s; particle j receives −F and M_j = r_j F_s (F_n > 0 pulls them
//!    together; F_s = −∂W/∂u_s resists the sliding).
//! 2. every particle (in parallel): F and M summed over its contacts in ascending contact
//!    index (a fixed order: the sums are bit-identical for any thread count); local damping
//!    per component, F_k ← F_k − α |F_k| sign(v_k) (PFC; α = 0.7 by default, 0 allowed), the
//!    same for M with ω; v_{n+½} = v_{n−½} + Δt F/m, ω_{n+½} = ω_{n−½} + Δt M/I (components
//!    marked `fixed` keep their velocity), x_{n+1} = x_n + Δt v_{n+½}, θ_{n+1} = θ_n + Δt ω_{n+½}.
//! 3. the contact histories are committed.
//!
//! The kinetic energy of step n is K_n = ½ Σ m v_{n−½}·v_{n+½} + ½ Σ I ω_{n−½} ω_{n+½}: with
//! the stored energy of x_n it is the leapfrog's conserved energy for linear springs (no drift).
//!
//! Prescribed motion is given as velocities (`fixed` components keep theirs): u_s accumulates
//! from velocities, so a position set directly would not load the shear springs.
//!
//! # Critical time step
//!
//! Δt_crit = min over particles of min(√(m/k_t), √(I/k_r)), k_t = Σ K_n and k_r = Σ K_s r²
//! over the particle's active contacts (bonded or closed) (PFC's estimate); use Δt = f Δt_crit
//! with a safety factor f < 1. A step that moves a particle by more than half its radius, or
//! produces a non-finite value, is an unstable time step: an error, never a panic.

use super::contact::{ContactHistory, ContactLaw, Failure};
use super::neighbours::ContactList;
use super::particles::Particles;
use crate::error::{Error, Result};
use rayon::prelude::*;

/// The default local damping coefficient α (PFC, CA2).
pub const DEFAULT_DAMPING: f64 = 0.7;

/// The result of one contact in step 1.
#[derive(Clone, Copy, Debug, Default)]
struct ContactForce {
    /// Force on particle i (N/mm); j receives the opposite.
    force: [f64; 2],
    /// Moments on i and j (N·mm/mm).
    moment: [f64; 2],
    history: ContactHistory,
    stored: f64,
    dissipated: f64,
    failure: Option<Failure>,
}

/// What one particle contributes to the step's energy.
#[derive(Clone, Copy, Debug, Default)]
struct ParticleStep {
    kinetic: f64,
    damping: f64,
    stable: bool,
}

/// The energies of one step, per unit thickness (N·mm/mm).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StepReport {
    /// K_n = ½ Σ m v_{n−½}·v_{n+½} + ½ Σ I ω_{n−½} ω_{n+½}.
    pub kinetic: f64,
    /// Σ W_e of the contacts at x_n.
    pub stored: f64,
    /// Σ ΔD of the contacts in this step (softening, friction, releases).
    pub dissipated: f64,
    /// Work of the local damping forces in this step, Σ α |F_k| |v̄_k| Δt with
    /// v̄ = (v_{n−½} + v_{n+½})/2.
    pub damping: f64,
    /// Bonds broken in this step, in tension and in shear.
    pub broken: [usize; 2],
}

/// The leapfrog integrator with its per-step scratch arrays.
#[derive(Clone, Debug)]
pub struct Integrator {
    /// Δt (s).
    pub dt: f64,
    /// α (–).
    pub damping: f64,
    forces: Vec<ContactForce>,
    steps: Vec<ParticleStep>,
}

impl Integrator {
    /// Δt > 0 (s), 0 ≤ α < 1.
    pub fn new(dt: f64, damping: f64) -> Result<Self> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(Error::input(format!(
                "bpm: time step must be > 0, got {dt}"
            )));
        }
        if !(0.0..1.0).contains(&damping) {
            return Err(Error::input(format!(
                "bpm: local damping α must be in [0, 1), got {damping}"
            )));
        }
        Ok(Integrator {
            dt,
            damping,
            forces: Vec::new(),
            steps: Vec::new(),
        })
    }

    /// One step; rebuilds the contact list first when a particle moved more than skin/2.
    pub fn step(
        &mut self,
        particles: &mut Particles,
        contacts: &mut ContactList,
        law: &ContactLaw,
    ) -> Result<StepReport> {
        if contacts.needs_rebuild(particles) {
            contacts.rebuild(particles);
        }
        let dt = self.dt;
        contacts
            .pairs
            .par_iter()
            .zip(contacts.history.par_iter())
            .map(|(pair, h)| contact_force(particles, law, *pair, h, dt))
            .collect_into_vec(&mut self.forces);
        self.move_particles(particles, contacts)?;
        let mut report = StepReport {
            kinetic: self.steps.iter().map(|s| s.kinetic).sum(),
            damping: self.steps.iter().map(|s| s.damping).sum(),
            ..StepReport::default()
        };
        for (h, f) in contacts.history.iter_mut().zip(&self.forces) {
            *h = f.history;
            report.stored += f.stored;
            report.dissipated += f.dissipated;
            match f.failure {
                Some(Failure::Tensile) => report.broken[0] += 1,
                Some(Failure::Shear) => report.broken[1] += 1,
                None => {}
            }
        }
        Ok(report)
    }

    /// Step 2: sum, damp, update velocities and positions; an error if unstable.
    fn move_particles(&mut self, particles: &mut Particles, contacts: &ContactList) -> Result<()> {
        let (dt, alpha, forces) = (self.dt, self.damping, &self.forces);
        let Particles {
            x,
            v,
            theta,
            omega,
            radius,
            mass,
            inertia,
            fixed,
            ..
        } = particles;
        (x, v, theta, omega)
            .into_par_iter()
            .enumerate()
            .map(|(p, (x, v, theta, omega))| {
                // ΣF and ΣM in ascending contact index.
                let mut f = [0.0; 3];
                for &(c, side) in contacts.of_particle(p) {
                    let cf = &forces[c as usize];
                    let sign = if side == 0 { 1.0 } else { -1.0 };
                    f[0] += sign * cf.force[0];
                    f[1] += sign * cf.force[1];
                    f[2] += cf.moment[side as usize];
                }
                let inv = [1.0 / mass[p], 1.0 / mass[p], 1.0 / inertia[p]];
                let old = [v[0], v[1], *omega];
                let mut new = old;
                let mut step = ParticleStep::default();
                for k in 0..3 {
                    if fixed[p][k] {
                        continue;
                    }
                    // F_damped = F − α |F| sign(v).
                    let damped = f[k] - alpha * f[k].abs() * signum0(old[k]);
                    new[k] = old[k] + dt * damped * inv[k];
                    step.damping += alpha * f[k].abs() * (0.5 * (old[k] + new[k])).abs() * dt;
                }
                step.kinetic =
                    0.5 * ((old[0] * new[0] + old[1] * new[1]) / inv[0] + old[2] * new[2] / inv[2]);
                *v = [new[0], new[1]];
                *omega = new[2];
                x[0] += dt * new[0];
                x[1] += dt * new[1];
                *theta += dt * new[2];
                let travel = dt * new[0].hypot(new[1]);
                step.stable =
                    travel <= 0.5 * radius[p] && step.kinetic.is_finite() && new[2].is_finite();
                step
            })
            .collect_into_vec(&mut self.steps);
        match self.steps.iter().position(|s| !s.stable) {
            None => Ok(()),
            Some(p) => Err(Error::Numerical(format!(
                "bpm: unstable time step: particle {p} moved more than half its radius in one \
                 step of Δt = {dt:e} s (or its state is not finite); reduce the time step \
                 (see the critical time step)"
            ))),
        }
    }
}

/// sign(v) with sign(0) = 0.
fn signum0(v: f64) -> f64 {
    if v > 0.0 {
        1.0
    } else if v < 0.0 {
        -1.0
    } else {
        0.0
    }
}

/// Step 1 for one contact.
fn contact_force(
    particles: &Particles,
    law: &ContactLaw,
    [i, j]: [u32; 2],
    committed: &ContactHistory,
    dt: f64,
) -> ContactForce {
    let (i, j) = (i as usize, j as usize);
    let (xi, xj) = (particles.x[i], particles.x[j]);
    let d = [xj[0] - xi[0], xj[1] - xi[1]];
    let dist = d[0].hypot(d[1]);
    let (ri, rj) = (particles.radius[i], particles.radius[j]);
    let opening = dist - ri - rj;
    if !committed.bonded && opening >= 0.0 && *committed == ContactHistory::default() {
        return ContactForce::default();
    }
    let n = [d[0] / dist, d[1] / dist];
    let t = [-n[1], n[0]];
    let (vi, vj) = (particles.v[i], particles.v[j]);
    // Δu_s = Δt [(v_j − v_i)·t − (ω_i r_i + ω_j r_j)].
    let slide = (vj[0] - vi[0]) * t[0] + (vj[1] - vi[1]) * t[1]
        - (particles.omega[i] * ri + particles.omega[j] * rj);
    let r = law.eval(opening, committed.shear + dt * slide, committed);
    ContactForce {
        force: [
            r.normal * n[0] + r.shear * t[0],
            r.normal * n[1] + r.shear * t[1],
        ],
        moment: [ri * r.shear, rj * r.shear],
        history: r.history,
        stored: r.stored,
        dissipated: r.dissipated,
        failure: r.failure,
    }
}

/// Δt_crit = min over particles of min(√(m/k_t), √(I/k_r)) over the active (bonded or
/// closed) contacts; an error if no contact is active.
pub fn critical_time_step(
    particles: &Particles,
    contacts: &ContactList,
    law: &ContactLaw,
) -> Result<f64> {
    let mut kt = vec![0.0; particles.len()];
    let mut kr = vec![0.0; particles.len()];
    for (pair, h) in contacts.pairs.iter().zip(&contacts.history) {
        if h.bonded || super::neighbours::gap(particles, *pair) < 0.0 {
            for p in [pair[0] as usize, pair[1] as usize] {
                kt[p] += law.kn();
                kr[p] += law.ks() * particles.radius[p] * particles.radius[p];
            }
        }
    }
    let dt = (0..particles.len())
        .filter(|&p| kt[p] > 0.0)
        .map(|p| {
            (particles.mass[p] / kt[p])
                .sqrt()
                .min((particles.inertia[p] / kr[p]).sqrt())
        })
        .fold(f64::INFINITY, f64::min);
    if dt.is_finite() {
        Ok(dt)
    } else {
        Err(Error::input(
            "bpm: no active contact: the critical time step is undefined",
        ))
    }
}
