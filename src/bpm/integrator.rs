//! Explicit central differences (leapfrog, as PFC) for the disks, with local non-viscous
//! damping, the critical time step and the energy of each step.
//!
//! # The step (from t_n to t_{n+1})
//!
//! With the half-step velocities v_{n−½}, ω_{n−½} and the centres x_n:
//! 1. every contact (in parallel): n = (x_j − x_i)/|x_j − x_i|,
//!    t = (−n_y, n_x), u_n = |x_j − x_i| − r_i − r_j, the shear increment
//!    Δu_s = Δt [(v_j − v_i)·t − (ω_i r_i + ω_j r_j)], u_s = u_s,committed + Δu_s, then the
//!    law ([`ContactLaw::eval`]) → F_n, F_s; the new history is committed in place and only
//!    F and (F_n, F_s) are kept per contact. Particle i receives F = F_n n + F_s t and the
//!    moment M_i = r_i F_s; particle j receives −F and M_j = r_j F_s (F_n > 0 pulls them
//!    together; F_s = −∂W/∂u_s resists the sliding).
//! 2. every particle (in parallel): F and M summed over its contacts in ascending contact
//!    index (a fixed order: the sums are bit-identical for any thread count); local damping
//!    per component, F_k ← F_k − α |F_k| sign(v_k) (PFC; α = 0.7 by default, 0 allowed), the
//!    same for M with ω; v_{n+½} = v_{n−½} + Δt F/m, ω_{n+½} = ω_{n−½} + Δt M/I (components
//!    marked `fixed` keep their velocity), x_{n+1} = x_n + Δt v_{n+½}, θ_{n+1} = θ_n + Δt ω_{n+½}.
//!
//! The work is split into fixed blocks (2048 contacts, 1024 particles) that the threads share:
//! each block sums its energies in index order and the step adds the blocks' sums in block
//! order, so every reported sum is the same for any thread count. Inside a block the contacts
//! go in passes of 64 (their kinematics, then the law, then |F|) and the particles likewise
//! (their force sums, then the update): short loops of independent iterations, whose square
//! roots and divisions the processor overlaps.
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

/// Contacts per block of step 1 and particles per block of step 2: the blocks, not the
/// threads, fix the order of every sum (each block sums in index order, the blocks' sums are
/// added in block order), so the report is bit-identical for any thread count.
const CONTACT_BLOCK: usize = 2048;
const PARTICLE_BLOCK: usize = 1024;
/// Contacts and particles per pass inside a block.
const PASS: usize = 64;

/// The result of one contact in step 1 that step 2 reads (the hot data; the history is
/// committed in place and the energies are summed per block in step 1).
#[derive(Clone, Copy, Debug, Default)]
struct ContactForce {
    /// Force on particle i (N/mm); j receives the opposite.
    force: [f64; 2],
    /// (F_n, F_s) in the contact's frame (N/mm); the moment on either particle p is r_p F_s.
    normal_shear: [f64; 2],
}

/// The sums of one block of contacts in step 1.
#[derive(Clone, Debug, Default)]
struct ContactSums {
    stored: f64,
    dissipated: f64,
    bond_dissipated: f64,
    contact_force: f64,
    loaded_contacts: usize,
    /// Bonds broken in the block: (contact index, mode), ascending index.
    failures: Vec<(usize, Failure)>,
}

/// The sums of one block of particles in step 2.
#[derive(Clone, Copy, Debug, Default)]
struct ParticleSums {
    kinetic: f64,
    damping: f64,
    /// Σ |ΣF| (translation, before damping) over the block's free particles (N/mm).
    unbalanced: f64,
    /// The first particle of the block that moved more than half its radius or whose state is
    /// not finite.
    unstable: Option<usize>,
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
    contact_sums: Vec<ContactSums>,
    particle_sums: Vec<ParticleSums>,
    failures: Vec<(usize, Failure)>,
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
            contact_sums: Vec::new(),
            particle_sums: Vec::new(),
            failures: Vec::new(),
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
    ///
    /// The contact histories are committed in step 1: after an error (an unstable step) the
    /// particles and the histories are both those of the failed step.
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
        self.contact_step(particles, contacts, law);
        self.move_particles(particles, contacts, external)?;
        let mut report = StepReport::default();
        for s in &self.particle_sums {
            report.kinetic += s.kinetic;
            report.damping += s.damping;
            report.unbalanced += s.unbalanced;
        }
        self.failures.clear();
        for s in &mut self.contact_sums {
            report.stored += s.stored;
            report.dissipated += s.dissipated;
            report.bond_dissipated += s.bond_dissipated;
            report.contact_force += s.contact_force;
            report.loaded_contacts += s.loaded_contacts;
            self.failures.append(&mut s.failures);
        }
        for (_, mode) in &self.failures {
            match mode {
                Failure::Tensile => report.broken[0] += 1,
                Failure::Shear => report.broken[1] += 1,
            }
        }
        Ok(report)
    }

    /// (F_n, F_s) of every contact in the last step, in the order of the contact list.
    pub fn contact_forces(&self) -> impl ExactSizeIterator<Item = [f64; 2]> + '_ {
        self.forces.iter().map(|f| f.normal_shear)
    }

    /// F = F_n n + F_s t of every contact in the last step: the force on its first particle
    /// (the second takes −F), N/mm, in the order of the contact list.
    pub fn contact_force_vectors(&self) -> impl ExactSizeIterator<Item = [f64; 2]> + '_ {
        self.forces.iter().map(|f| f.force)
    }

    /// The bonds that broke in the last step: (contact index, mode), ascending index.
    pub fn failures(&self) -> impl Iterator<Item = (usize, Failure)> + '_ {
        self.failures.iter().copied()
    }

    /// Step 1 and 3: every contact's force into `forces`, its history committed, the energies
    /// summed per block.
    fn contact_step(
        &mut self,
        particles: &Particles,
        contacts: &mut ContactList,
        law: &ContactLaw,
    ) {
        let dt = self.dt;
        let ContactList { pairs, history, .. } = contacts;
        self.forces.resize(pairs.len(), ContactForce::default());
        pairs
            .par_chunks(CONTACT_BLOCK)
            .zip(history.par_chunks_mut(CONTACT_BLOCK))
            .zip(self.forces.par_chunks_mut(CONTACT_BLOCK))
            .enumerate()
            .map(|(b, ((pairs, history), forces))| {
                let mut sums = ContactSums::default();
                let mut kin = [Kinematics::default(); PASS];
                let passes = pairs
                    .chunks(PASS)
                    .zip(history.chunks_mut(PASS))
                    .zip(forces.chunks_mut(PASS));
                for (q, ((pairs, history), forces)) in passes.enumerate() {
                    // Three passes over PASS contacts: short loops of independent iterations
                    // (the square roots and the division overlap across contacts).
                    for (k, pair) in kin.iter_mut().zip(pairs) {
                        *k = kinematics(particles, *pair, dt);
                    }
                    for (c, ((k, h), out)) in kin.iter().zip(history).zip(&mut *forces).enumerate()
                    {
                        if !h.bonded && k.opening >= 0.0 && *h == ContactHistory::default() {
                            // Detached without history: no force, nothing to commit.
                            *out = ContactForce::default();
                            continue;
                        }
                        let r = law.eval(k.opening, h.shear + k.slide, h);
                        let t = [-k.n[1], k.n[0]];
                        *out = ContactForce {
                            force: [
                                r.normal * k.n[0] + r.shear * t[0],
                                r.normal * k.n[1] + r.shear * t[1],
                            ],
                            normal_shear: [r.normal, r.shear],
                        };
                        *h = r.history;
                        sums.stored += r.stored;
                        sums.dissipated += r.dissipated;
                        sums.bond_dissipated += r.bond_dissipated;
                        if let Some(mode) = r.failure {
                            sums.failures.push((b * CONTACT_BLOCK + q * PASS + c, mode));
                        }
                    }
                    for out in forces.iter() {
                        // |F| = √(F_x² + F_y²): forces are far from overflow.
                        let magnitude =
                            (out.force[0] * out.force[0] + out.force[1] * out.force[1]).sqrt();
                        if magnitude > 0.0 {
                            sums.contact_force += magnitude;
                            sums.loaded_contacts += 1;
                        }
                    }
                }
                sums
            })
            .collect_into_vec(&mut self.contact_sums);
    }

    /// Step 2: sum, damp, update velocities and positions; an error if unstable.
    fn move_particles(
        &mut self,
        particles: &mut Particles,
        contacts: &ContactList,
        external: &[(usize, [f64; 2])],
    ) -> Result<()> {
        let (dt, alpha, forces) = (self.dt, self.damping, &self.forces[..]);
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
        let (radius, mass, inertia, fixed) = (&radius[..], &mass[..], &inertia[..], &fixed[..]);
        x.par_chunks_mut(PARTICLE_BLOCK)
            .zip(v.par_chunks_mut(PARTICLE_BLOCK))
            .zip(theta.par_chunks_mut(PARTICLE_BLOCK))
            .zip(omega.par_chunks_mut(PARTICLE_BLOCK))
            .enumerate()
            .map(|(b, (((x, v), theta), omega))| {
                let mut sums = ParticleSums::default();
                let mut total = [[0.0f64; 3]; PASS];
                let passes = x
                    .chunks_mut(PASS)
                    .zip(v.chunks_mut(PASS))
                    .zip(theta.chunks_mut(PASS))
                    .zip(omega.chunks_mut(PASS));
                for (q, (((x, v), theta), omega)) in passes.enumerate() {
                    let first = b * PARTICLE_BLOCK + q * PASS;
                    // ΣF and ΣM in ascending contact index; M_p = r_p F_s on either side.
                    for (k, f) in total.iter_mut().take(x.len()).enumerate() {
                        let p = first + k;
                        let r = radius[p];
                        *f = [0.0; 3];
                        for &(c, side) in contacts.of_particle(p) {
                            let cf = &forces[c as usize];
                            if side == 0 {
                                f[0] += cf.force[0];
                                f[1] += cf.force[1];
                            } else {
                                f[0] -= cf.force[0];
                                f[1] -= cf.force[1];
                            }
                            f[2] += r * cf.normal_shear[1];
                        }
                    }
                    let particles = x.iter_mut().zip(v).zip(theta).zip(omega).zip(&total);
                    for (k, ((((x, v), theta), omega), f)) in particles.enumerate() {
                        let p = first + k;
                        let (r, fixed) = (radius[p], fixed[p]);
                        let mut f = *f;
                        if !external.is_empty() {
                            if let Ok(e) = external.binary_search_by_key(&p, |(q, _)| *q) {
                                f[0] += external[e].1[0];
                                f[1] += external[e].1[1];
                            }
                        }
                        let (m, i) = (mass[p], inertia[p]);
                        let inv_m = 1.0 / m;
                        let inv = [inv_m, inv_m, 1.0 / i];
                        let old = [v[0], v[1], *omega];
                        let mut new = old;
                        if !(fixed[0] || fixed[1]) {
                            // |ΣF| = √(F_x² + F_y²): forces are far from overflow.
                            sums.unbalanced += (f[0] * f[0] + f[1] * f[1]).sqrt();
                        }
                        let mut damping = 0.0;
                        for k in 0..3 {
                            if fixed[k] {
                                continue;
                            }
                            // F_damped = F − α |F| sign(v).
                            let damped = f[k] - alpha * f[k].abs() * signum0(old[k]);
                            new[k] = old[k] + dt * damped * inv[k];
                            damping += alpha
                                * f[k].abs()
                                * signum0(old[k])
                                * (0.5 * (old[k] + new[k]))
                                * dt;
                        }
                        let kinetic =
                            0.5 * ((old[0] * new[0] + old[1] * new[1]) * m + old[2] * new[2] * i);
                        sums.damping += damping;
                        sums.kinetic += kinetic;
                        *v = [new[0], new[1]];
                        *omega = new[2];
                        x[0] += dt * new[0];
                        x[1] += dt * new[1];
                        *theta += dt * new[2];
                        // travel ≤ r/2 compared squared: (Δt |v|)² ≤ r²/4.
                        let travel2 = dt * dt * (new[0] * new[0] + new[1] * new[1]);
                        let stable =
                            travel2 <= 0.25 * r * r && kinetic.is_finite() && new[2].is_finite();
                        if !stable && sums.unstable.is_none() {
                            sums.unstable = Some(p);
                        }
                    }
                }
                sums
            })
            .collect_into_vec(&mut self.particle_sums);
        match self.particle_sums.iter().find_map(|s| s.unstable) {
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
#[inline]
fn signum0(v: f64) -> f64 {
    if v > 0.0 {
        1.0
    } else if v < 0.0 {
        -1.0
    } else {
        0.0
    }
}

/// The kinematics of one contact at x_n: u_n, the shear increment Δu_s and the normal n.
#[derive(Clone, Copy, Debug, Default)]
struct Kinematics {
    opening: f64,
    slide: f64,
    n: [f64; 2],
}

/// Step 1's kinematics for one contact: n = (x_j − x_i)/|x_j − x_i|, t = (−n_y, n_x),
/// u_n = |x_j − x_i| − r_i − r_j, Δu_s = Δt [(v_j − v_i)·t − (ω_i r_i + ω_j r_j)].
#[inline(always)]
fn kinematics(particles: &Particles, [i, j]: [u32; 2], dt: f64) -> Kinematics {
    let (i, j) = (i as usize, j as usize);
    let (xi, xj) = (particles.x[i], particles.x[j]);
    let d = [xj[0] - xi[0], xj[1] - xi[1]];
    // |x_j − x_i| = √(d_x² + d_y²): coordinates are far from overflow.
    let dist = (d[0] * d[0] + d[1] * d[1]).sqrt();
    let (ri, rj) = (particles.radius[i], particles.radius[j]);
    let inv_dist = 1.0 / dist;
    let n = [d[0] * inv_dist, d[1] * inv_dist];
    let t = [-n[1], n[0]];
    let (vi, vj) = (particles.v[i], particles.v[j]);
    let slide = (vj[0] - vi[0]) * t[0] + (vj[1] - vi[1]) * t[1]
        - (particles.omega[i] * ri + particles.omega[j] * rj);
    Kinematics {
        opening: dist - ri - rj,
        slide: dt * slide,
        n,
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
