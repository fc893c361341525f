//! Rigid cylinders acting on the disks: the supports and the loading pin of a beam test.
//!
//! A cylinder of centre c and radius R (a disk in 2D, per unit thickness) pushes a particle p
//! of centre x_p and radius r_p that overlaps it by δ = R + r_p − |x_p − c| > 0 with the
//! frictionless penalty force F_p = k δ n, n = (x_p − c)/|x_p − c| (N/mm), k in MPa (the
//! stiffness of a disk–disk contact, K_n, by default). Its stored energy is ½ k δ². The force
//! on the cylinder is −Σ_p F_p.
//!
//! Only candidates are tested: the particles whose gap |x_p − c| − R − r_p was below the
//! margin m when they were collected. The set stays complete while the cylinder has moved by
//! less than m/2 and no particle by more than m/2 since (the gap then shrinks by less than m);
//! with m the contact list's skin, a rebuild of the contact list (a particle moved > skin/2)
//! or a cylinder move > m/2 triggers a new collection.
//!
//! Moving a cylinder from c to c′ with the particles held does the work
//! U(x, c′) − U(x, c) on the particles (the external work of a prescribed body motion).

use super::neighbours::ContactList;
use super::particles::Particles;

/// A rigid cylinder with its candidate particles.
#[derive(Clone, Debug, PartialEq)]
pub struct Cylinder {
    /// Centre c (mm).
    pub centre: [f64; 2],
    /// Radius R (mm).
    pub radius: f64,
    /// Penalty stiffness k (MPa).
    pub stiffness: f64,
    /// Candidate particles, ascending.
    candidates: Vec<usize>,
    /// The centre when the candidates were collected.
    collected_at: [f64; 2],
    /// The contact list's build count then.
    collected_builds: u64,
}

/// The cylinder's action on the particles at one configuration.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct CylinderAction {
    /// (particle, F_p) for the overlapping particles, ascending particle index (N/mm).
    pub forces: Vec<(usize, [f64; 2])>,
    /// −Σ F_p: the force the particles exert on the cylinder (N/mm).
    pub on_body: [f64; 2],
    /// Σ ½ k δ² (N·mm/mm).
    pub energy: f64,
}

impl Cylinder {
    /// A cylinder at `centre` with radius R and stiffness k; no candidates yet.
    pub fn new(centre: [f64; 2], radius: f64, stiffness: f64) -> Self {
        Cylinder {
            centre,
            radius,
            stiffness,
            candidates: Vec::new(),
            collected_at: [f64::NAN; 2],
            collected_builds: u64::MAX,
        }
    }

    /// The candidate particles (for the critical time step).
    pub fn candidates(&self) -> &[usize] {
        &self.candidates
    }

    /// Collect the candidates again if the contact list was rebuilt or the cylinder moved by
    /// more than skin/2 since the last collection.
    pub fn update_candidates(&mut self, particles: &Particles, contacts: &ContactList) {
        let margin = contacts.skin();
        let moved =
            (self.centre[0] - self.collected_at[0]).hypot(self.centre[1] - self.collected_at[1]);
        // A NaN `moved` (never collected) fails the comparison and collects.
        if contacts.builds() == self.collected_builds && moved <= 0.5 * margin {
            return;
        }
        self.candidates = (0..particles.len())
            .filter(|&p| self.gap(particles, p, self.centre) < margin)
            .collect();
        self.collected_at = self.centre;
        self.collected_builds = contacts.builds();
    }

    /// Gap |x_p − c| − R − r_p (mm) of particle p to a cylinder centred at c.
    fn gap(&self, particles: &Particles, p: usize, c: [f64; 2]) -> f64 {
        let x = particles.x[p];
        (x[0] - c[0]).hypot(x[1] - c[1]) - self.radius - particles.radius[p]
    }

    /// Forces, the force on the body and the energy at the current centre.
    pub fn action(&self, particles: &Particles) -> CylinderAction {
        let mut action = CylinderAction::default();
        for &p in &self.candidates {
            let x = particles.x[p];
            let d = [x[0] - self.centre[0], x[1] - self.centre[1]];
            let dist = d[0].hypot(d[1]);
            let overlap = self.radius + particles.radius[p] - dist;
            if overlap > 0.0 && dist > 0.0 {
                let f = self.stiffness * overlap;
                let force = [f * d[0] / dist, f * d[1] / dist];
                action.forces.push((p, force));
                action.on_body[0] -= force[0];
                action.on_body[1] -= force[1];
                action.energy += 0.5 * self.stiffness * overlap * overlap;
            }
        }
        action
    }

    /// Σ ½ k δ² with the cylinder centred at `centre` (the particles where they are).
    pub fn energy_at(&self, particles: &Particles, centre: [f64; 2]) -> f64 {
        self.candidates
            .iter()
            .map(|&p| (-self.gap(particles, p, centre)).max(0.0))
            .map(|overlap| 0.5 * self.stiffness * overlap * overlap)
            .sum()
    }

    /// The saved parts (centre, radius, stiffness, candidates, collection centre and builds).
    pub fn parts(&self) -> ([f64; 2], f64, f64, &[usize], [f64; 2], u64) {
        (
            self.centre,
            self.radius,
            self.stiffness,
            &self.candidates,
            self.collected_at,
            self.collected_builds,
        )
    }

    /// A cylinder from its saved parts (see [`Cylinder::parts`]).
    pub fn from_parts(
        centre: [f64; 2],
        radius: f64,
        stiffness: f64,
        candidates: Vec<usize>,
        collected_at: [f64; 2],
        collected_builds: u64,
    ) -> Self {
        Cylinder {
            centre,
            radius,
            stiffness,
            candidates,
            collected_at,
            collected_builds,
        }
    }
}

/// The height at which a cylinder of radius R centred at x = x_c just touches the particles
/// from above (`above`: the lowest centre with no overlap, the pin) or from below (the highest,
/// a support): for every particle within R + r_p horizontally, the centre height at contact is
/// y_p ± √((R + r_p)² − (x_p − x_c)²). `None` when no particle is within reach.
pub fn touching_height(particles: &Particles, x_c: f64, radius: f64, above: bool) -> Option<f64> {
    let heights = particles
        .x
        .iter()
        .zip(&particles.radius)
        .filter_map(|(x, r)| {
            let reach = radius + r;
            let dx = x[0] - x_c;
            (dx.abs() < reach).then(|| {
                let dy = (reach * reach - dx * dx).sqrt();
                if above {
                    x[1] + dy
                } else {
                    x[1] - dy
                }
            })
        });
    if above {
        heights.fold(None, |m: Option<f64>, h| Some(m.map_or(h, |m| m.max(h))))
    } else {
        heights.fold(None, |m: Option<f64>, h| Some(m.map_or(h, |m| m.min(h))))
    }
}
