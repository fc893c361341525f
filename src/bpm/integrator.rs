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
//! roots and divisions the processor overlaps (and packs: the kinematics and |F| are loops
//! over arrays of the pass).
//!
//! On one thread the two steps run as one sweep over passes of particles: the contacts of the
//! pass's rows (a contact (i, j) belongs to the row of i < j), then the pass's particles. The
//! contacts still see x_n and every sum keeps its order, so the sweep gives the bits of the
//! two steps, but each contact's force is summed while it is in cache. The sweep is compiled
//! three times on x86-64 (plain, AVX2, AVX-512) and the widest the CPU supports runs; without
//! FMA every operation rounds the same way in each, so the results are the same on any
//! machine.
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

mod passes;

use super::contact::{ContactLaw, Failure};
use super::neighbours::ContactList;
use super::particles::Particles;
use crate::error::{Error, Result};
use passes::{Constants, ContactPass, Gather, ParticlePass, PassKinematics};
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

/// How a step runs steps 1 and 2.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Kernel {
    /// Both in one sweep on the calling thread, in the widest SIMD build the CPU runs.
    Sweep,
    /// The sweep in the plain (SSE2) build.
    #[cfg(test)]
    PlainSweep,
    /// The sweep in the AVX2 build (the CPU must support AVX2).
    #[cfg(all(test, target_arch = "x86_64"))]
    Avx2Sweep,
    /// Step 1 for every contact, then step 2 for every particle, each on the rayon pool.
    Parallel,
}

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

    /// One step with external loads: `external` lists (particle, [F_x, F_y] at x_n in N/mm
    /// and the moment M in N·mm/mm), ascending particle index, at most one entry per
    /// particle; added to ΣF and ΣM before damping.
    ///
    /// The contact histories are committed in step 1: after an error (an unstable step) the
    /// particles and the histories are both those of the failed step.
    pub fn step_with(
        &mut self,
        particles: &mut Particles,
        contacts: &mut ContactList,
        law: &ContactLaw,
        external: &[(usize, [f64; 3])],
    ) -> Result<StepReport> {
        let kernel = if rayon::current_num_threads() == 1 {
            Kernel::Sweep
        } else {
            Kernel::Parallel
        };
        self.step_by(particles, contacts, law, external, kernel)
    }

    /// [`Integrator::step_with`] by the given kernel (every kernel gives the same bits).
    fn step_by(
        &mut self,
        particles: &mut Particles,
        contacts: &mut ContactList,
        law: &ContactLaw,
        external: &[(usize, [f64; 3])],
        kernel: Kernel,
    ) -> Result<StepReport> {
        if contacts.needs_rebuild(particles) {
            contacts.rebuild(particles);
        }
        match kernel {
            Kernel::Sweep => self.sweep(particles, contacts, law, external)?,
            #[cfg(test)]
            Kernel::PlainSweep => self.sweep_body(particles, contacts, law, external)?,
            #[cfg(all(test, target_arch = "x86_64"))]
            Kernel::Avx2Sweep => {
                assert!(std::arch::is_x86_feature_detected!("avx2"));
                // SAFETY: the CPU supports AVX2 (asserted).
                unsafe { self.sweep_avx2(particles, contacts, law, external)? }
            }
            Kernel::Parallel => {
                self.contact_step(particles, contacts, law);
                self.move_particles(particles, contacts, external)?;
            }
        }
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

    /// Step 1 on a rayon pool: every contact's force into `forces`, its history committed,
    /// the energies summed per block of contacts.
    fn contact_step(
        &mut self,
        particles: &Particles,
        contacts: &mut ContactList,
        law: &ContactLaw,
    ) {
        let dt = self.dt;
        let gather = Gather::of(particles);
        let ContactList { pairs, history, .. } = contacts;
        self.forces.resize(pairs.len(), ContactForce::default());
        pairs
            .par_chunks(CONTACT_BLOCK)
            .zip(history.par_chunks_mut(CONTACT_BLOCK))
            .zip(self.forces.par_chunks_mut(CONTACT_BLOCK))
            .enumerate()
            .map(|(b, ((pairs, history), forces))| {
                let mut sums = ContactSums::default();
                let mut kin = PassKinematics::default();
                let passes = pairs
                    .chunks(PASS)
                    .zip(history.chunks_mut(PASS))
                    .zip(forces.chunks_mut(PASS));
                for (q, ((pairs, history), forces)) in passes.enumerate() {
                    let first = b * CONTACT_BLOCK + q * PASS;
                    let pass = ContactPass {
                        first,
                        pairs,
                        history,
                        forces,
                    };
                    pass.run(&gather, law, dt, &mut kin, &mut sums);
                }
                sums
            })
            .collect_into_vec(&mut self.contact_sums);
    }

    /// Step 2 on a rayon pool: sum, damp, update velocities and positions; an error if
    /// unstable.
    fn move_particles(
        &mut self,
        particles: &mut Particles,
        contacts: &ContactList,
        external: &[(usize, [f64; 3])],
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
        let constants = Constants {
            radius,
            mass,
            inertia,
            fixed,
        };
        x.par_chunks_mut(PARTICLE_BLOCK)
            .zip(v.par_chunks_mut(PARTICLE_BLOCK))
            .zip(theta.par_chunks_mut(PARTICLE_BLOCK))
            .zip(omega.par_chunks_mut(PARTICLE_BLOCK))
            .enumerate()
            .map(|(b, (((x, v), theta), omega))| {
                let mut sums = ParticleSums::default();
                let passes = x
                    .chunks_mut(PASS)
                    .zip(v.chunks_mut(PASS))
                    .zip(theta.chunks_mut(PASS))
                    .zip(omega.chunks_mut(PASS));
                for (q, (((x, v), theta), omega)) in passes.enumerate() {
                    let pass = ParticlePass {
                        first: b * PARTICLE_BLOCK + q * PASS,
                        x,
                        v,
                        theta,
                        omega,
                    };
                    pass.run(&constants, contacts, forces, external, alpha, dt, &mut sums);
                }
                sums
            })
            .collect_into_vec(&mut self.particle_sums);
        self.unstable()
    }

    /// Steps 1 and 2 in one sweep on the calling thread (the kernel on one thread): for each
    /// pass of particles [p₀, p₁), the contacts whose first particle is in it (rows p₀..p₁ of
    /// the list sorted by (i, j)), then the particles themselves. A contact (i, j), i < j, is
    /// evaluated in the pass of i, before either moves (j is in the same pass, whose particles
    /// move after its contacts, or in a later one); a particle p moves after every contact
    /// (i, p) and (p, j) has been evaluated (i < p: an earlier row). So each contact sees x_n
    /// and each particle sums its contacts in ascending index: the same arithmetic in the same
    /// order as [`Integrator::contact_step`] then [`Integrator::move_particles`], block sums
    /// included, but a contact's force is read back while it is still in cache.
    fn sweep(
        &mut self,
        particles: &mut Particles,
        contacts: &mut ContactList,
        law: &ContactLaw,
        external: &[(usize, [f64; 3])],
    ) -> Result<()> {
        #[cfg(target_arch = "x86_64")]
        {
            if std::arch::is_x86_feature_detected!("avx512f")
                && std::arch::is_x86_feature_detected!("avx512vl")
                && std::arch::is_x86_feature_detected!("avx512dq")
            {
                // SAFETY: the CPU supports these AVX-512 sets (checked at run time).
                return unsafe { self.sweep_avx512(particles, contacts, law, external) };
            }
            if std::arch::is_x86_feature_detected!("avx2") {
                // SAFETY: the CPU supports AVX2 (checked at run time).
                return unsafe { self.sweep_avx2(particles, contacts, law, external) };
            }
        }
        self.sweep_body(particles, contacts, law, external)
    }

    /// [`Integrator::sweep`] compiled for AVX2: wider packed square roots and divisions and
    /// three-operand instructions. No FMA: every operation rounds as in the plain build, so the
    /// results are bit-identical on any x86-64 processor.
    ///
    /// # Safety
    /// The CPU must support AVX2.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn sweep_avx2(
        &mut self,
        particles: &mut Particles,
        contacts: &mut ContactList,
        law: &ContactLaw,
        external: &[(usize, [f64; 3])],
    ) -> Result<()> {
        self.sweep_body(particles, contacts, law, external)
    }

    /// [`Integrator::sweep`] compiled for AVX-512 (F, VL, DQ), no FMA, as
    /// [`Integrator::sweep_avx2`].
    ///
    /// # Safety
    /// The CPU must support AVX-512 F, VL and DQ.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,avx512f,avx512vl,avx512dq")]
    unsafe fn sweep_avx512(
        &mut self,
        particles: &mut Particles,
        contacts: &mut ContactList,
        law: &ContactLaw,
        external: &[(usize, [f64; 3])],
    ) -> Result<()> {
        self.sweep_body(particles, contacts, law, external)
    }

    /// The sweep itself (inlined into each of the builds above).
    #[inline(always)]
    fn sweep_body(
        &mut self,
        particles: &mut Particles,
        contacts: &mut ContactList,
        law: &ContactLaw,
        external: &[(usize, [f64; 3])],
    ) -> Result<()> {
        let (dt, alpha) = (self.dt, self.damping);
        let n = particles.len();
        let count = contacts.pairs.len();
        self.forces.resize(count, ContactForce::default());
        self.contact_sums.clear();
        self.contact_sums
            .resize(count.div_ceil(CONTACT_BLOCK), ContactSums::default());
        self.particle_sums.clear();
        self.particle_sums
            .resize(n.div_ceil(PARTICLE_BLOCK), ParticleSums::default());
        let mut kin = PassKinematics::default();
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
        let constants = Constants {
            radius,
            mass,
            inertia,
            fixed,
        };
        let mut c = 0;
        for p0 in (0..n).step_by(PASS) {
            let p1 = (p0 + PASS).min(n);
            // The contacts of the pass: rows p₀..p₁ of the list sorted by (i, j).
            let end = contacts.first_of_row(p1);
            let gather = Gather {
                x,
                v,
                omega,
                radius,
            };
            while c < end {
                // PASS contacts at most, none across a block of CONTACT_BLOCK.
                let stop = end
                    .min(c + PASS)
                    .min((c / CONTACT_BLOCK + 1) * CONTACT_BLOCK);
                let pass = ContactPass {
                    first: c,
                    pairs: &contacts.pairs[c..stop],
                    history: &mut contacts.history[c..stop],
                    forces: &mut self.forces[c..stop],
                };
                pass.run(
                    &gather,
                    law,
                    dt,
                    &mut kin,
                    &mut self.contact_sums[c / CONTACT_BLOCK],
                );
                c = stop;
            }
            let pass = ParticlePass {
                first: p0,
                x: &mut x[p0..p1],
                v: &mut v[p0..p1],
                theta: &mut theta[p0..p1],
                omega: &mut omega[p0..p1],
            };
            pass.run(
                &constants,
                contacts,
                &self.forces,
                external,
                alpha,
                dt,
                &mut self.particle_sums[p0 / PARTICLE_BLOCK],
            );
        }
        self.unstable()
    }

    /// An error naming the first unstable particle of the last step, if any.
    fn unstable(&self) -> Result<()> {
        match self.particle_sums.iter().find_map(|s| s.unstable) {
            None => Ok(()),
            Some(p) => Err(Error::Numerical(format!(
                "bpm: unstable time step: particle {p} moved more than half its radius in one \
                 step of Δt = {:e} s (or its state is not finite); reduce the time step \
                 (see the critical time step)",
                self.dt
            ))),
        }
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bpm::lattice::hexagonal;

    /// A block of 60 × 20 slightly uneven disks (more than one block of particles and of
    /// contacts) pulled apart by its top row until bonds break, the bottom row fixed, a
    /// constant external force on every 7th disk; the bits of the final state and of every
    /// report and breakage, each step run by `kernel`.
    fn pulled(kernel: Kernel) -> Vec<u64> {
        let r = 0.075;
        let centres = hexagonal(60, 20, r);
        let radii: Vec<f64> = (0..centres.len())
            .map(|q| r * (0.97 + 0.03 * ((q * 7919) % 101) as f64 / 101.0))
            .collect();
        let mut p = Particles::new(centres, radii, 2.65e-9, 1.0).unwrap();
        let mut c = ContactList::new(&p, 0.2 * r);
        c.bond_within(&p, 0.07 * r);
        let law = ContactLaw::new(1e4, 2.5e3, 0.069, 0.69, 50.0, 0.5).unwrap();
        let dt = 0.5 * critical_time_step(&p, &c, &law).unwrap();
        let top = p.x.iter().fold(0.0f64, |a, x| a.max(x[1]));
        for q in 0..p.len() {
            if p.x[q][1] < 0.5 * r {
                p.fixed[q] = [true; 3];
            } else if p.x[q][1] > top - 0.5 * r {
                p.fixed[q] = [true, true, false];
                p.v[q] = [0.0, 2e-4 * r / dt];
            }
        }
        let external: Vec<(usize, [f64; 3])> = (0..p.len())
            .step_by(7)
            .map(|q| (q, [1e-3, -2e-3, 1e-4]))
            .collect();
        let mut integrator = Integrator::new(dt, DEFAULT_DAMPING).unwrap();
        let mut bits = Vec::new();
        let mut broken = 0;
        for _ in 0..2000 {
            let s = integrator
                .step_by(&mut p, &mut c, &law, &external, kernel)
                .unwrap();
            broken += s.broken[0] + s.broken[1];
            bits.extend(
                [
                    s.kinetic,
                    s.stored,
                    s.dissipated,
                    s.bond_dissipated,
                    s.damping,
                    s.unbalanced,
                    s.contact_force,
                ]
                .map(f64::to_bits),
            );
            bits.extend([s.loaded_contacts as u64]);
            bits.extend(integrator.failures().map(|(c, _)| c as u64));
            bits.extend(
                integrator
                    .contact_force_vectors()
                    .flatten()
                    .map(f64::to_bits),
            );
        }
        assert!(broken > 0, "the run breaks bonds");
        bits.extend(p.x.iter().chain(&p.v).flatten().map(|v| v.to_bits()));
        bits.extend(p.omega.iter().chain(&p.theta).map(|v| v.to_bits()));
        bits
    }

    #[test]
    fn the_sweep_its_simd_builds_and_the_parallel_steps_give_the_same_bits() {
        let parallel = rayon::ThreadPoolBuilder::new()
            .num_threads(2)
            .build()
            .unwrap()
            .install(|| pulled(Kernel::Parallel));
        assert_eq!(
            pulled(Kernel::PlainSweep),
            parallel,
            "plain sweep vs parallel"
        );
        assert_eq!(
            pulled(Kernel::Sweep),
            parallel,
            "widest SIMD sweep vs parallel"
        );
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            assert_eq!(
                pulled(Kernel::Avx2Sweep),
                parallel,
                "AVX2 sweep vs parallel"
            );
        }
    }
}
