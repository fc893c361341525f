//! The loading rig of the lab tests: the sample between two grips (prescribed particle groups),
//! stepped by the kernel's integrator, relaxed to rest, measured.
//!
//! * **Grips**: the disks whose centre lies within the grip depth g of the top (bottom) edge.
//!   Their y velocity is prescribed, ±½ ε̇ L with L the distance between the grips' mean
//!   heights, so the nominal strain rate between them is ε̇. `Frictionless` grips prescribe only
//!   v_y (the grip layer slides freely sideways: uniaxial stress, no end restraint; one bottom
//!   disk near x = W/2 has v_x = 0 too, against the rigid drift); `Clamped` grips prescribe
//!   v_x = 0, v_y and ω = 0 (full end restraint, as glued platens).
//! * **Reactions**: the force the rig applies to a grip is minus the contact forces on its
//!   disks, R = −Σ_{p∈grip} Σ_c F_{c,p} (grip–grip contacts cancel); the grip stress is
//!   σ_yy = R_top,y / W = −R_bottom,y / W (tension positive).
//! * **Love's stress of the specimen** (the non-grip disks) over A = W L_f, L_f the distance
//!   between the mean heights of the contact points of the grips with the specimen (the grip
//!   faces); at rest σ_yy equals the grip stress up to the spread of the contact points.
//! * **Window**: the disks whose reference centre lies in the central fraction w of the sample
//!   in x and y; their affine fit gives the strain, their Love stress over A_w = Σ π r²/φ_m
//!   (φ_m the material's solid fraction) the stress of the bulk, free of the free-face and grip
//!   boundary layers.
//! * **At rest**: the unbalanced-force ratio of the non-grip disks below the tolerance,
//!   checked every `CHECK_EVERY` steps (forces below 10⁻⁹ K_n r̄ count as none).

use super::measure::{
    contact_forces, displacement_gradient, force_floor, love_stress, resultants, unbalanced_ratio,
    Tensor,
};
use super::{Grips, LabPoint, LabSample, LabSpec};
use crate::bpm::contact::ContactLaw;
use crate::bpm::crack_state::contact_point;
use crate::bpm::integrator::{critical_time_step, Integrator};
use crate::bpm::neighbours::ContactList;
use crate::bpm::particles::Particles;
use crate::error::{Error, Result};
use std::f64::consts::PI;

/// Steps between two checks of the rest criterion.
pub(super) const CHECK_EVERY: usize = 100;

/// The sample in the rig.
pub(super) struct Rig<'a> {
    pub p: Particles,
    pub c: ContactList,
    law: &'a ContactLaw,
    spec: &'a LabSpec,
    integrator: Integrator,
    width: f64,
    solid_fraction: f64,
    top: Vec<usize>,
    bottom: Vec<usize>,
    /// Whether a disk belongs to the specimen (not to a grip).
    specimen: Vec<bool>,
    /// Reference centres (the state the strains are measured from).
    x0: Vec<[f64; 2]>,
    window: Vec<usize>,
    in_window: Vec<bool>,
    /// Steps taken, bonds broken, whether a bond has softened yet.
    pub steps: usize,
    pub broken: usize,
    pub softened: bool,
}

impl<'a> Rig<'a> {
    /// The sample in the rig with free grips (nothing prescribed yet).
    pub fn new(sample: &LabSample, law: &'a ContactLaw, spec: &'a LabSpec) -> Result<Self> {
        spec.check()?;
        let p = sample.particles.clone();
        let c = sample.contacts.clone();
        let dt = spec.time_step_factor * critical_time_step(&p, &c, law)?;
        let integrator = Integrator::new(dt, spec.damping)?;
        let g = spec.grip_depth;
        let top: Vec<usize> = (0..p.len())
            .filter(|&q| p.x[q][1] > sample.height - g)
            .collect();
        let bottom: Vec<usize> = (0..p.len()).filter(|&q| p.x[q][1] < g).collect();
        if top.is_empty() || bottom.is_empty() || top.len() + bottom.len() >= p.len() {
            return Err(Error::input(format!(
                "bpm lab: the grip depth {g} mm leaves {} top, {} bottom and {} specimen disks \
                 in the {} × {} mm sample; each must be non-empty",
                top.len(),
                bottom.len(),
                p.len().saturating_sub(top.len() + bottom.len()),
                sample.width,
                sample.height
            )));
        }
        let mut specimen = vec![true; p.len()];
        top.iter().chain(&bottom).for_each(|&q| specimen[q] = false);
        let mut rig = Rig {
            x0: p.x.clone(),
            p,
            c,
            law,
            spec,
            integrator,
            width: sample.width,
            solid_fraction: sample.solid_fraction,
            top,
            bottom,
            specimen,
            window: Vec::new(),
            in_window: Vec::new(),
            steps: 0,
            broken: 0,
            softened: false,
        };
        rig.set_window(sample);
        Ok(rig)
    }

    fn set_window(&mut self, sample: &LabSample) {
        let w = self.spec.window;
        let [cx, cy] = [0.5 * sample.width, 0.5 * sample.height];
        let in_window: Vec<bool> = self
            .x0
            .iter()
            .zip(&self.specimen)
            .map(|(x, &s)| {
                s && (x[0] - cx).abs() < 0.5 * w * sample.width
                    && (x[1] - cy).abs() < 0.5 * w * sample.height
            })
            .collect();
        self.window = (0..in_window.len()).filter(|&q| in_window[q]).collect();
        self.in_window = in_window;
    }

    /// The current state becomes the reference of the strains.
    pub fn set_reference(&mut self) {
        self.x0 = self.p.x.clone();
    }

    /// Number of window disks.
    pub fn window_size(&self) -> usize {
        self.window.len()
    }

    /// Hold the grips (prescribed, at rest).
    pub fn grip(&mut self) {
        let (lateral, rotation) = match self.spec.grips {
            Grips::Frictionless => (false, false),
            Grips::Clamped => (true, true),
        };
        for &q in self.top.iter().chain(&self.bottom) {
            self.p.fixed[q] = [lateral, true, rotation];
            self.p.v[q] = [0.0; 2];
            self.p.omega[q] = 0.0;
        }
        if !lateral {
            // Against the rigid drift in x: the bottom disk nearest x = W/2.
            let mid = 0.5 * self.width;
            if let Some(&q) = self.bottom.iter().min_by(|&&a, &&b| {
                (self.p.x[a][0] - mid)
                    .abs()
                    .total_cmp(&(self.p.x[b][0] - mid).abs())
            }) {
                self.p.fixed[q][0] = true;
            }
        }
    }

    /// Move the grips apart at the nominal strain rate ε̇ = `strain_per_step`/Δt between their
    /// mean heights (ε̇ < 0: together).
    pub fn set_grip_rate(&mut self, strain_per_step: f64) {
        let length = self.grip_distance();
        let v = 0.5 * strain_per_step * length / self.integrator.dt;
        self.top.iter().for_each(|&q| self.p.v[q][1] = v);
        self.bottom.iter().for_each(|&q| self.p.v[q][1] = -v);
    }

    /// The distance between the grips' mean heights (mm).
    fn grip_distance(&self) -> f64 {
        let mean = |g: &[usize]| g.iter().map(|&q| self.p.x[q][1]).sum::<f64>() / g.len() as f64;
        mean(&self.top) - mean(&self.bottom)
    }

    /// `n` steps; counts broken bonds and notes the first softening (bond dissipation; friction of unbonded contacts does not count).
    pub fn run(&mut self, n: usize) -> Result<()> {
        for _ in 0..n {
            let r = self.integrator.step(&mut self.p, &mut self.c, self.law)?;
            self.steps += 1;
            self.broken += r.broken[0] + r.broken[1];
            if r.bond_dissipated > 0.0 {
                self.softened = true;
            }
        }
        Ok(())
    }

    /// Step until the specimen's unbalanced-force ratio is at most the rest tolerance (checked
    /// every `CHECK_EVERY` steps); an error after `max_steps` steps.
    pub fn relax(&mut self, what: &str) -> Result<LabPoint> {
        let start = self.steps;
        loop {
            let point = self.measure();
            if point.unbalanced <= self.spec.rest_tolerance {
                return Ok(point);
            }
            if self.steps - start >= self.spec.max_steps {
                return Err(Error::Numerical(format!(
                    "bpm lab: {what}: the sample did not come to rest in {} steps (unbalanced-force \
                     ratio {:.2e} > {:.1e})",
                    self.spec.max_steps, point.unbalanced, self.spec.rest_tolerance
                )));
            }
            self.run(CHECK_EVERY)?;
        }
    }

    /// The contact point of the first contact (lowest index) that has dissipated energy.
    pub fn softened_at(&self) -> [f64; 2] {
        self.c
            .pairs
            .iter()
            .zip(&self.c.history)
            .find(|(_, h)| h.dissipated > 0.0)
            .map_or([f64::NAN; 2], |(pair, _)| contact_point(&self.p, *pair))
    }

    /// Whether a contact between two window disks has dissipated energy.
    pub fn window_softened(&self) -> bool {
        self.c.pairs.iter().zip(&self.c.history).any(|(pair, h)| {
            h.dissipated > 0.0
                && self.in_window[pair[0] as usize]
                && self.in_window[pair[1] as usize]
        })
    }

    /// The measures of the current state.
    pub fn measure(&self) -> LabPoint {
        let (p, c) = (&self.p, &self.c);
        let forces = contact_forces(p, c, self.law);
        let (resultant, magnitude) = resultants(p, c, &forces);
        let unbalanced = unbalanced_ratio(
            &resultant,
            &magnitude,
            &self.specimen,
            force_floor(p, self.law),
        );
        let reaction = |g: &[usize]| -> f64 { -g.iter().map(|&q| resultant[q][1]).sum::<f64>() };
        let grip_stress = [
            reaction(&self.top) / self.width,
            -reaction(&self.bottom) / self.width,
        ];
        // The grip faces: mean heights of the active grip–specimen contact points.
        let mut face = [(0.0, 0usize); 2];
        let mut grip_of = vec![2u8; p.len()];
        self.top.iter().for_each(|&q| grip_of[q] = 0);
        self.bottom.iter().for_each(|&q| grip_of[q] = 1);
        for (pair, f) in c.pairs.iter().zip(&forces) {
            let (i, j) = (pair[0] as usize, pair[1] as usize);
            if f.is_none() || self.specimen[i] == self.specimen[j] {
                continue;
            }
            let g = grip_of[if self.specimen[i] { j } else { i }] as usize;
            face[g].0 += contact_point(p, *pair)[1];
            face[g].1 += 1;
        }
        let faces = face.map(|(s, n)| s / n.max(1) as f64);
        let love = love_stress(
            p,
            c,
            &forces,
            &self.specimen,
            self.width * (faces[0] - faces[1]),
        );
        let solid: f64 = self
            .window
            .iter()
            .map(|&q| PI * p.radius[q] * p.radius[q])
            .sum();
        let window_stress =
            love_stress(p, c, &forces, &self.in_window, solid / self.solid_fraction);
        let g = displacement_gradient(&self.x0, &p.x, &self.window);
        let strain: Tensor = [
            [g[0][0], 0.5 * (g[0][1] + g[1][0])],
            [0.5 * (g[0][1] + g[1][0]), g[1][1]],
        ];
        let onset = self.law.softening_onset();
        let softening = c.history.iter().filter(|h| h.is_softening(onset)).count();
        let peak_kappa = c
            .history
            .iter()
            .filter(|h| h.bonded)
            .fold(0.0f64, |m, h| m.max(h.kappa));
        LabPoint {
            step: self.steps,
            strain,
            grip_stress,
            love_stress: love,
            window_stress,
            unbalanced,
            kinetic: p.kinetic_energy(),
            broken: self.broken,
            softening,
            peak_kappa,
        }
    }
}
