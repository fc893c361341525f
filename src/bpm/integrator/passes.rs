//! The arithmetic of one pass of the step: up to PASS contacts (kinematics, law, |F|) and up
//! to PASS particles (force sums, damped update), shared by the parallel steps and the
//! one-thread sweep of [`super::Integrator`]. The formulas are those of the module doc of
//! `integrator`; each pass adds its energies to its block's sums in index order.

use super::{ContactForce, ContactSums, ParticleSums, PASS};
use crate::bpm::contact::{ContactHistory, ContactLaw};
use crate::bpm::neighbours::ContactList;
use crate::bpm::particles::Particles;

/// The particle state a contact reads at x_n.
pub(super) struct Gather<'a> {
    pub(super) x: &'a [[f64; 2]],
    pub(super) v: &'a [[f64; 2]],
    pub(super) omega: &'a [f64],
    pub(super) radius: &'a [f64],
}

impl<'a> Gather<'a> {
    pub(super) fn of(p: &'a Particles) -> Self {
        Gather {
            x: &p.x,
            v: &p.v,
            omega: &p.omega,
            radius: &p.radius,
        }
    }
}

/// The particle data a step does not change.
pub(super) struct Constants<'a> {
    pub(super) radius: &'a [f64],
    pub(super) mass: &'a [f64],
    pub(super) inertia: &'a [f64],
    pub(super) fixed: &'a [[bool; 3]],
}

/// At most PASS consecutive contacts, from index `first`.
pub(super) struct ContactPass<'a> {
    pub(super) first: usize,
    pub(super) pairs: &'a [[u32; 2]],
    pub(super) history: &'a mut [ContactHistory],
    pub(super) forces: &'a mut [ContactForce],
}

impl ContactPass<'_> {
    /// Step 1 for the pass, its energies and breakages added to `sums` in index order. Three
    /// loops over the pass: kinematics, law, |F| (short loops of independent iterations whose
    /// square roots and divisions the processor overlaps).
    #[inline(always)]
    pub(super) fn run(
        self,
        particles: &Gather,
        law: &ContactLaw,
        dt: f64,
        kin: &mut PassKinematics,
        sums: &mut ContactSums,
    ) {
        let ContactPass {
            first,
            pairs,
            history,
            forces,
        } = self;
        kin.compute(particles, pairs, dt);
        let (mut stored, mut dissipated, mut bond_dissipated) =
            (sums.stored, sums.dissipated, sums.bond_dissipated);
        for (c, (h, out)) in history.iter_mut().zip(&mut *forces).enumerate() {
            let (opening, slide) = (kin.opening[c], kin.slide[c]);
            let n = [kin.n[0][c], kin.n[1][c]];
            if !h.bonded && opening >= 0.0 && *h == ContactHistory::default() {
                // Detached without history: no force, nothing to commit.
                *out = ContactForce::default();
                continue;
            }
            let r = law.eval(opening, h.shear + slide, h);
            let t = [-n[1], n[0]];
            *out = ContactForce {
                force: [
                    r.normal * n[0] + r.shear * t[0],
                    r.normal * n[1] + r.shear * t[1],
                ],
                normal_shear: [r.normal, r.shear],
            };
            *h = r.history;
            stored += r.stored;
            dissipated += r.dissipated;
            bond_dissipated += r.bond_dissipated;
            if let Some(mode) = r.failure {
                sums.failures.push((first + c, mode));
            }
        }
        (sums.stored, sums.dissipated, sums.bond_dissipated) =
            (stored, dissipated, bond_dissipated);
        let mut magnitude = [0.0f64; PASS];
        for (m, out) in magnitude.iter_mut().zip(forces.iter()) {
            // |F| = √(F_x² + F_y²): forces are far from overflow.
            *m = (out.force[0] * out.force[0] + out.force[1] * out.force[1]).sqrt();
        }
        for &m in &magnitude[..forces.len()] {
            // Adding +0 for an unloaded contact leaves the sum (≥ +0) unchanged.
            let loaded = m > 0.0;
            sums.contact_force += if loaded { m } else { 0.0 };
            sums.loaded_contacts += usize::from(loaded);
        }
    }
}

/// At most PASS consecutive particles, from index `first`: their moving state.
pub(super) struct ParticlePass<'a> {
    pub(super) first: usize,
    pub(super) x: &'a mut [[f64; 2]],
    pub(super) v: &'a mut [[f64; 2]],
    pub(super) theta: &'a mut [f64],
    pub(super) omega: &'a mut [f64],
}

impl ParticlePass<'_> {
    /// Step 2 for the pass (every contact of its particles evaluated), its energies added to
    /// `sums` in index order: ΣF and ΣM, then the damped update.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    pub(super) fn run(
        self,
        constants: &Constants,
        contacts: &ContactList,
        forces: &[ContactForce],
        external: &[(usize, [f64; 3])],
        alpha: f64,
        dt: f64,
        sums: &mut ParticleSums,
    ) {
        let ParticlePass {
            first,
            x,
            v,
            theta,
            omega,
        } = self;
        let Constants {
            radius,
            mass,
            inertia,
            fixed,
        } = *constants;
        let mut total = [[0.0f64; 3]; PASS];
        // ΣF and ΣM in ascending contact index; M_p = r_p F_s on either side.
        for (k, f) in total.iter_mut().take(x.len()).enumerate() {
            let p = first + k;
            let r = radius[p];
            let [mut fx, mut fy, mut m] = [0.0f64; 3];
            // The contacts (i, p), i < p, then the row (p, j): ascending index.
            for &c in contacts.as_second(p) {
                // −F on the second particle.
                let cf = &forces[c as usize];
                fx -= cf.force[0];
                fy -= cf.force[1];
                m += r * cf.normal_shear[1];
            }
            for cf in &forces[contacts.first_of_row(p)..contacts.first_of_row(p + 1)] {
                // +F on the first particle.
                fx += cf.force[0];
                fy += cf.force[1];
                m += r * cf.normal_shear[1];
            }
            *f = [fx, fy, m];
        }
        let (mut kinetic_sum, mut damping_sum, mut unbalanced) =
            (sums.kinetic, sums.damping, sums.unbalanced);
        let particles = x.iter_mut().zip(v).zip(theta).zip(omega).zip(&total);
        for (k, ((((x, v), theta), omega), f)) in particles.enumerate() {
            let p = first + k;
            let (r, fixed) = (radius[p], fixed[p]);
            let mut f = *f;
            if !external.is_empty() {
                if let Ok(e) = external.binary_search_by_key(&p, |(q, _)| *q) {
                    f[0] += external[e].1[0];
                    f[1] += external[e].1[1];
                    f[2] += external[e].1[2];
                }
            }
            let (m, i) = (mass[p], inertia[p]);
            let inv_m = 1.0 / m;
            if !(fixed[0] || fixed[1]) {
                // |ΣF| = √(F_x² + F_y²): forces are far from overflow.
                unbalanced += (f[0] * f[0] + f[1] * f[1]).sqrt();
            }
            let (vx, wx) = damped(f[0], v[0], inv_m, alpha, dt, fixed[0]);
            let (vy, wy) = damped(f[1], v[1], inv_m, alpha, dt, fixed[1]);
            let (w, ww) = damped(f[2], *omega, 1.0 / i, alpha, dt, fixed[2]);
            let old = [v[0], v[1], *omega];
            let new = [vx, vy, w];
            let kinetic = 0.5 * ((old[0] * new[0] + old[1] * new[1]) * m + old[2] * new[2] * i);
            damping_sum += wx + wy + ww;
            kinetic_sum += kinetic;
            *v = [new[0], new[1]];
            *omega = new[2];
            x[0] += dt * new[0];
            x[1] += dt * new[1];
            *theta += dt * new[2];
            // travel ≤ r/2 compared squared: (Δt |v|)² ≤ r²/4.
            let travel2 = dt * dt * (new[0] * new[0] + new[1] * new[1]);
            let stable = travel2 <= 0.25 * r * r && kinetic.is_finite() && new[2].is_finite();
            if !stable && sums.unstable.is_none() {
                sums.unstable = Some(p);
            }
        }
        (sums.kinetic, sums.damping, sums.unbalanced) = (kinetic_sum, damping_sum, unbalanced);
    }
}

/// sign(v) with sign(0) = 0, without a branch (the sign of a velocity is random).
#[inline(always)]
pub(super) fn signum0(v: f64) -> f64 {
    f64::from(u8::from(v > 0.0)) - f64::from(u8::from(v < 0.0))
}

/// One velocity component under local damping: F_d = F − α |F| sign(v_old),
/// v_new = v_old + Δt F_d / m (`inv` = 1/m or 1/I), and the damping work
/// α |F| sign(v_old) (v_old + v_new)/2 Δt; a fixed component keeps v_old and does no work.
#[inline(always)]
pub(super) fn damped(f: f64, old: f64, inv: f64, alpha: f64, dt: f64, fixed: bool) -> (f64, f64) {
    let sign = signum0(old);
    let new = old + dt * (f - alpha * f.abs() * sign) * inv;
    let work = alpha * f.abs() * sign * (0.5 * (old + new)) * dt;
    if fixed {
        (old, 0.0)
    } else {
        (new, work)
    }
}

/// The kinematics of one pass of contacts at x_n, as arrays (one entry per contact): the
/// gathered differences first, then u_n, Δu_s and n computed from them in a loop of
/// independent lanes (packed square roots and divisions).
#[derive(Clone, Debug)]
pub(super) struct PassKinematics {
    /// x_j − x_i (mm).
    pub(super) d: [[f64; PASS]; 2],
    /// v_j − v_i (mm/s).
    pub(super) dv: [[f64; PASS]; 2],
    /// ω_i r_i + ω_j r_j (mm/s).
    pub(super) spin: [f64; PASS],
    /// r_i, r_j (mm).
    pub(super) radii: [[f64; PASS]; 2],
    /// u_n = |x_j − x_i| − r_i − r_j (mm).
    pub(super) opening: [f64; PASS],
    /// Δu_s = Δt [(v_j − v_i)·t − (ω_i r_i + ω_j r_j)] (mm).
    pub(super) slide: [f64; PASS],
    /// n = (x_j − x_i)/|x_j − x_i|.
    pub(super) n: [[f64; PASS]; 2],
}

impl Default for PassKinematics {
    fn default() -> Self {
        PassKinematics {
            d: [[0.0; PASS]; 2],
            dv: [[0.0; PASS]; 2],
            spin: [0.0; PASS],
            radii: [[0.0; PASS]; 2],
            opening: [0.0; PASS],
            slide: [0.0; PASS],
            n: [[0.0; PASS]; 2],
        }
    }
}

impl PassKinematics {
    /// Step 1's kinematics for the contacts `pairs` (at most PASS): n = (x_j − x_i)/|x_j − x_i|,
    /// t = (−n_y, n_x), u_n = |x_j − x_i| − r_i − r_j, Δu_s = Δt [(v_j − v_i)·t − (ω_i r_i + ω_j r_j)].
    /// Lanes past `pairs.len()` hold stale finite values and are not read.
    #[inline(always)]
    pub(super) fn compute(&mut self, particles: &Gather, pairs: &[[u32; 2]], dt: f64) {
        let Gather {
            x,
            v,
            omega,
            radius,
        } = *particles;
        for (k, &[i, j]) in pairs.iter().enumerate() {
            let (i, j) = (i as usize, j as usize);
            let (xi, xj, vi, vj) = (x[i], x[j], v[i], v[j]);
            let (ri, rj) = (radius[i], radius[j]);
            self.d[0][k] = xj[0] - xi[0];
            self.d[1][k] = xj[1] - xi[1];
            self.dv[0][k] = vj[0] - vi[0];
            self.dv[1][k] = vj[1] - vi[1];
            self.spin[k] = omega[i] * ri + omega[j] * rj;
            self.radii[0][k] = ri;
            self.radii[1][k] = rj;
        }
        for k in 0..PASS {
            let d = [self.d[0][k], self.d[1][k]];
            // |x_j − x_i| = √(d_x² + d_y²): coordinates are far from overflow.
            let dist = (d[0] * d[0] + d[1] * d[1]).sqrt();
            let inv_dist = 1.0 / dist;
            let n = [d[0] * inv_dist, d[1] * inv_dist];
            let t = [-n[1], n[0]];
            let slide = self.dv[0][k] * t[0] + self.dv[1][k] * t[1] - self.spin[k];
            self.opening[k] = dist - self.radii[0][k] - self.radii[1][k];
            self.slide[k] = dt * slide;
            self.n[0][k] = n[0];
            self.n[1][k] = n[1];
        }
    }
}
