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
//! External forces (rigid bodies such as the supports and the loading pin of a beam test,
//! evaluated by the caller at x_n) are added to ΣF in step 2 before the damping
//! ([`Integrator::step_with`]); they are damped like the contact forces.
//!
//! The work of the damping forces is W_d = Σ α |F_k| sign(v_{k,n−½}) v̄_k Δt per component,
//! v̄ = (v_{n−½} + v_{n+½})/2: exactly the work the damping force −α|F| sign(v_{n−½}) does
//! over the step with the mean velocity, so that with the kinetic energy below the ledger
//! balances.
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
    /// (F_n, F_s) in the contact's frame (N/mm).
    normal_shear: [f64; 2],
    /// The part of `dissipated` that is the bond's: softening and the release at breakage.
    bond_dissipated: f64,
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
    /// |ΣF| (translation, before damping) on the particle (N/mm).
    unbalanced: f64,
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
    /// The bonds' part of `dissipated`: softening and the release at breakage.
    pub bond_dissipated: f64,
    /// Work of the local damping forces in this step, Σ α |F_k| sign(v_{k,n−½}) v̄_k Δt with
    /// v̄ = (v_{n−½} + v_{n+½})/2.
    pub damping: f64,
    /// Bonds broken in this step, in tension and in shear.
    pub broken: [usize; 2],
    /// Σ_p |ΣF_p| over the free particles (N/mm): the unbalanced force.
    pub unbalanced: f64,
    /// Σ_c |F_c| over the contacts that carry a force (N/mm), and their number.
    pub contact_force: f64,
    pub loaded_contacts: usize,
}

impl StepReport {
    /// The unbalanced-force ratio: mean |ΣF_p| over the particles / mean |F_c| over the loaded
    /// contacts (PFC's "mean" ratio); 0 when no contact carries a force.
    pub fn unbalanced_ratio(&self, particles: usize) -> f64 {
        if self.loaded_contacts == 0 || particles == 0 || self.contact_force == 0.0 {
            return 0.0;
        }
        (self.unbalanced / particles as f64) / (self.contact_force / self.loaded_contacts as f64)
    }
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
        self.step_with(particles, contacts, law, &[])
    }

    /// One step with external forces: `external` lists (particle, force at x_n in N/mm),
    /// ascending particle index, at most one entry per particle; added to ΣF before damping.
    pub fn step_with(
        &mut self,
        particles: &mut Particles,
        contacts: &mut ContactList,
        law: &ContactLaw,
        external: &[(usize, [f64; 2])],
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
        self.move_particles(particles, contacts, external)?;
        let mut report = StepReport {
            kinetic: self.steps.iter().map(|s| s.kinetic).sum(),
            damping: self.steps.iter().map(|s| s.damping).sum(),
            unbalanced: self.steps.iter().map(|s| s.unbalanced).sum(),
            ..StepReport::default()
        };
        for (h, f) in contacts.history.iter_mut().zip(&self.forces) {
            *h = f.history;
            report.stored += f.stored;
            report.dissipated += f.dissipated;
            report.bond_dissipated += f.bond_dissipated;
            let magnitude = f.force[0].hypot(f.force[1]);
            if magnitude > 0.0 {
                report.contact_force += magnitude;
                report.loaded_contacts += 1;
            }
            match f.failure {
                Some(Failure::Tensile) => report.broken[0] += 1,
                Some(Failure::Shear) => report.broken[1] += 1,
                None => {}
            }
        }
        Ok(report)
    }

    /// (F_n, F_s) of every contact in the last step, in the order of the contact list.
    pub fn contact_forces(&self) -> impl ExactSizeIterator<Item = [f64; 2]> + '_ {
        self.forces.iter().map(|f| f.normal_shear)
    }

    /// The bonds that broke in the last step: (contact index, mode), ascending index.
    pub fn failures(&self) -> impl Iterator<Item = (usize, Failure)> + '_ {
        self.forces
            .iter()
            .enumerate()
            .filter_map(|(c, f)| f.failure.map(|m| (c, m)))
    }

    /// Step 2: sum, damp, update velocities and positions; an error if unstable.
    fn move_particles(
        &mut self,
        particles: &mut Particles,
        contacts: &ContactList,
        external: &[(usize, [f64; 2])],
    ) -> Result<()> {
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
                if let Ok(e) = external.binary_search_by_key(&p, |(q, _)| *q) {
                    f[0] += external[e].1[0];
                    f[1] += external[e].1[1];
                }
                let inv = [1.0 / mass[p], 1.0 / mass[p], 1.0 / inertia[p]];
                let old = [v[0], v[1], *omega];
                let mut new = old;
                let mut step = ParticleStep {
                    unbalanced: if fixed[p][0] || fixed[p][1] {
                        0.0
                    } else {
                        f[0].hypot(f[1])
                    },
                    ..ParticleStep::default()
                };
                for k in 0..3 {
                    if fixed[p][k] {
                        continue;
                    }
                    // F_damped = F − α |F| sign(v).
                    let damped = f[k] - alpha * f[k].abs() * signum0(old[k]);
                    new[k] = old[k] + dt * damped * inv[k];
                    step.damping +=
                        alpha * f[k].abs() * signum0(old[k]) * (0.5 * (old[k] + new[k])) * dt;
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
        normal_shear: [r.normal, r.shear],
        bond_dissipated: r.bond_dissipated,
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
    critical_time_step_with(particles, contacts, law, &[])
}

/// [`critical_time_step`] with extra translational stiffness on some particles (rigid-body
/// contacts): (particle, k in MPa) added to k_t.
pub fn critical_time_step_with(
    particles: &Particles,
    contacts: &ContactList,
    law: &ContactLaw,
    extra: &[(usize, f64)],
) -> Result<f64> {
    let mut kt = vec![0.0; particles.len()];
    for &(p, k) in extra {
        kt[p] += k;
    }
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
