//! A beam test whose elastic far field is condensed once, at rest, onto a layer of disks next
//! to where the beam stays nonlinear, so that every static increment works on that part
//! alone (docs/BPM.md, "The route to the seed's beam in 2 hours").
//!
//! * **Live disks**: those with |x_ref| ≤ `band` (the notch, the crack's band and the pin),
//!   an island around each support (within R_s + `island` of its centre: its disks may
//!   slide on the roller), every gauge group's disks (the neutral-axis groups at ±S/2 are far from
//!   the band) and the bodies' candidates. Every contact with a live disk is live: it keeps
//!   its full law.
//! * **The layer**: the other disks with a contact to a live disk.
//! * **The far field**: all other disks, and every contact between two non-live disks, linear
//!   about the rest state. Each side (x < 0, x > 0) is condensed onto its layer's dofs by
//!   `far_field::FarField` (A, and g its forces at rest), in `pieces` pieces from the beam's
//!   end, into the beam's `foundation`.
//!
//! The condensed beam has the live disks, then the layer's (each in the whole beam's order),
//! the live contacts, and the whole beam's bodies, gauges, control and ledger (U₀ included:
//! the far field's part of it is the foundation's U₀). Its contact list never pairs two
//! layer disks (their contact is in A), and a live disk meets only live and layer disks: a
//! contact it would make with the far field beyond the layer is not seen, so `band` must
//! leave the crack's flanks inside it.

use super::beam_test::BeamTest;
use super::contact::ContactHistory;
use super::far_field::FarField;
use super::foundation::{dof_value, Foundation, FoundationBlock};
use super::gauges::Gauges;
use super::integrator::Integrator;
use super::neighbours::ContactList;
use super::particles::Particles;
use super::static_lattice::{Matrix, StaticLattice, TestParts, BEAM_BODY_DOFS, FIXED};
use super::supports::Cylinder;
use crate::error::{Error, Result};
use std::time::Instant;

/// The settings of a condensation.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct CondensationSettings {
    /// The half-width of the live band around x = 0 (mm).
    pub band: f64,
    /// The reach of the supports' islands beyond R_s (mm).
    pub island: f64,
    /// Pieces per side of the sweep (memory holds one piece's factor at a time).
    pub pieces: usize,
}

impl CondensationSettings {
    /// An input error naming the setting that is out of range.
    pub fn check(&self) -> Result<()> {
        if !(self.band.is_finite() && self.band > 0.0) {
            return Err(Error::input(format!(
                "bpm far field: band must be > 0 mm, got {}",
                self.band
            )));
        }
        if !(self.island.is_finite() && self.island >= 0.0) {
            return Err(Error::input(format!(
                "bpm far field: island must be ≥ 0 mm, got {}",
                self.island
            )));
        }
        if self.pieces == 0 {
            return Err(Error::input("bpm far field: pieces must be ≥ 1"));
        }
        Ok(())
    }
}

/// What a condensation made and cost.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct CondensationReport {
    pub settings: CondensationSettings,
    /// Disks of the whole beam, live, in the layer.
    pub disks: usize,
    pub live_disks: usize,
    pub layer_disks: usize,
    /// Each side's layer dofs (the size of its dense A) and largest frontier.
    pub layer_dofs: Vec<usize>,
    pub largest_frontier: Vec<usize>,
    /// Seconds to build the far field's K and to condense both sides.
    pub assemble_s: f64,
    pub condense_s: f64,
}

/// The condensed beam and what it is made of.
pub struct Condensed {
    pub test: BeamTest,
    /// The whole beam's index of each of the condensed beam's disks.
    pub kept: Vec<usize>,
    pub report: CondensationReport,
}

/// The disks that stay live: see the module documentation.
fn live_disks(test: &BeamTest, settings: CondensationSettings) -> Vec<bool> {
    let x = &test.reference;
    let mut live: Vec<bool> = x.iter().map(|x| x[0].abs() <= settings.band).collect();
    for support in &test.bodies[..2] {
        let reach = support.radius + settings.island;
        for (p, x) in x.iter().enumerate() {
            if (x[0] - support.centre[0]).hypot(x[1] - support.centre[1]) <= reach {
                live[p] = true;
            }
        }
    }
    let g = &test.gauges;
    let groups = g.mouths.iter().chain(&g.neutral_axis).flatten();
    let candidates = test.bodies.iter().flat_map(|b| b.candidates());
    for &p in groups.chain(candidates).chain([&test.anchor]) {
        live[p] = true;
    }
    live
}

/// The far field's stiffness and forces at rest over the whole beam's equations.
struct FarSystem {
    lattice: StaticLattice,
    /// K's values and f₀.
    values: Vec<f64>,
    f0: Vec<f64>,
    /// U₀ (N·mm/mm).
    rest_energy: f64,
    /// The disk dof 3p + k of each equation.
    dof_of: Vec<usize>,
}

/// One side's pieces, numbered from the beam's end in `settings.pieces` of equal width from
/// the band's edge, and its layer: the arguments of [`FarField::condense`] for the equations
/// `in_side` (`x` their disk's x, `is_layer` whether their disk is in the layer).
fn side_pieces(
    x: &[f64],
    in_side: impl Fn(usize) -> bool,
    is_layer: impl Fn(usize) -> bool,
    settings: CondensationSettings,
) -> (Vec<Option<usize>>, Vec<usize>) {
    let n = x.len();
    let far_end = (0..n)
        .filter(|&e| in_side(e))
        .map(|e| x[e].abs())
        .fold(0.0, f64::max);
    let width = (far_end - settings.band).max(f64::MIN_POSITIVE);
    let piece = (0..n)
        .map(|e| {
            in_side(e).then(|| {
                let from_end = (far_end - x[e].abs()) / width;
                ((from_end * settings.pieces as f64) as usize).min(settings.pieces - 1)
            })
        })
        .collect();
    let layer = (0..n).filter(|&e| in_side(e) && is_layer(e)).collect();
    (piece, layer)
}

impl BeamTest {
    /// Whether the far field is condensed.
    pub fn is_condensed(&self) -> bool {
        self.foundation.is_some()
    }

    /// In a condensed beam, the bonds between a live disk and the layer that softened or broke
    /// since the condensation (κ past both δ_0 and its value then): the damage has reached
    /// the band's edge, beyond which the far field is taken as elastic. `None` for a whole
    /// beam.
    pub fn band_edge_softening(&self) -> Option<usize> {
        let f = self.foundation.as_ref()?;
        let first = f.layer_from as u32;
        let onset = self.law.peak_opening();
        let at_rest = |pair: &[u32; 2]| {
            (f.edge.binary_search_by_key(pair, |(p, _)| *p)).map_or(0.0, |k| f.edge[k].1)
        };
        let c = &self.contacts;
        let softened = (c.pairs.iter().zip(&c.history))
            .filter(|(&[i, j], _)| (i < first) != (j < first))
            .filter(|(p, h)| h.kappa > onset.max(at_rest(p)))
            .count();
        Some(softened)
    }

    /// The condensed far field, in a condensed beam.
    pub fn foundation(&self) -> Option<&Foundation> {
        self.foundation.as_ref()
    }

    /// This beam test, at rest before its first increment, with its far field condensed (see
    /// the module documentation); the linear solves on `threads` threads.
    pub fn condense_far_field(
        mut self,
        settings: CondensationSettings,
        threads: usize,
    ) -> Result<Condensed> {
        settings.check()?;
        if self.steps != 0 || self.foundation.is_some() {
            return Err(Error::input(
                "bpm far field: a beam is condensed at rest, before its first step, and once",
            ));
        }
        // The explicit step's buffers are the whole beam's size; the condensed beam makes its
        // own.
        self.integrator = Integrator::new(self.integrator.dt, self.integrator.damping)?;
        let n = self.particles.len();
        let live = live_disks(&self, settings);
        let t = Instant::now();
        let (layer, far) = self.far_contacts(&live);
        let system = self.far_system(far);
        let assemble_s = t.elapsed().as_secs_f64();
        // The kept disks: live, then the layer.
        let kept: Vec<usize> = (0..n)
            .filter(|&p| live[p])
            .chain((0..n).filter(|&p| layer[p]))
            .collect();
        let live_count = live.iter().filter(|&&l| l).count();
        let mut sub = vec![usize::MAX; n];
        for (s, &p) in kept.iter().enumerate() {
            sub[p] = s;
        }
        let t = Instant::now();
        let k = system.lattice.matrix(&system.values);
        let x = system.lattice.equation_x(&self.particles, 0.0);
        let mut blocks = Vec::new();
        let mut report = CondensationReport {
            settings,
            disks: n,
            live_disks: live_count,
            layer_disks: kept.len() - live_count,
            layer_dofs: Vec::new(),
            largest_frontier: Vec::new(),
            assemble_s,
            condense_s: 0.0,
        };
        for left in [true, false] {
            let in_side = |e: usize| {
                let d = system.dof_of[e];
                d != usize::MAX && !live[d / 3] && (x[e] < 0.0) == left
            };
            let (piece, side_layer) =
                side_pieces(&x, in_side, |e| layer[system.dof_of[e] / 3], settings);
            if side_layer.is_empty() {
                continue;
            }
            let ff = FarField::condense(k, &piece, &side_layer, threads)?;
            let g = ff.condensed_load(k, &system.f0)?;
            let dof = |e: usize| system.dof_of[e];
            report.layer_dofs.push(ff.layer.len());
            report.largest_frontier.push(ff.largest_frontier);
            blocks.push(FoundationBlock {
                dofs: (ff.layer.iter())
                    .map(|&e| 3 * sub[dof(e) / 3] + dof(e) % 3)
                    .collect(),
                rest: (ff.layer.iter())
                    .map(|&e| dof_value(&self.particles, dof(e)))
                    .collect(),
                a: ff.a,
                g,
            });
        }
        report.condense_s = t.elapsed().as_secs_f64();
        let foundation = Foundation {
            layer_from: live_count,
            blocks,
            rest_energy: system.rest_energy,
            edge: Vec::new(),
        };
        drop(system);
        let test = self.keep_disks(&kept, &sub, &live, foundation)?;
        Ok(Condensed { test, kept, report })
    }

    /// The layer (the non-live partners of live disks) and the far field's contacts (those
    /// of two non-live disks).
    fn far_contacts(&self, live: &[bool]) -> (Vec<bool>, ContactList) {
        let n = self.particles.len();
        let mut layer = vec![false; n];
        let (mut pairs, mut history) = (Vec::new(), Vec::new());
        for (&[i, j], h) in self.contacts.pairs.iter().zip(&self.contacts.history) {
            let (li, lj) = (live[i as usize], live[j as usize]);
            if !li && !lj {
                pairs.push([i, j]);
                history.push(*h);
            }
            layer[i as usize] |= lj && !li;
            layer[j as usize] |= li && !lj;
        }
        let c = &self.contacts;
        let far = ContactList::from_parts(
            pairs,
            history,
            c.skin(),
            c.built_at().to_vec(),
            c.builds(),
            n,
        );
        (layer, far)
    }

    /// K and f₀ of the contacts `far` at rest, over the whole beam's equations (the symmetric
    /// tangent: their bonds are elastic, nothing slides), and their U₀.
    fn far_system(&self, far: ContactList) -> FarSystem {
        let (p, b) = (&self.particles, &self.bodies);
        let lattice = StaticLattice::new(p, &far, b, BEAM_BODY_DOFS, &[], None);
        let frame = lattice.frame(p, &far, b);
        let parts = TestParts {
            particles: p,
            contacts: &far,
            law: &self.law,
            bodies: b,
            foundation: None,
        };
        let zero = vec![0.0; lattice.n];
        let at_rest = lattice.evaluate(&frame, &parts, &zero, Matrix::SymmetricTangent);
        let mut dof_of = vec![usize::MAX; lattice.n];
        for (d, &e) in lattice.eq.iter().enumerate() {
            if e != FIXED {
                dof_of[e] = d;
            }
        }
        FarSystem {
            rest_energy: at_rest.responses.iter().map(|r| r.stored).sum(),
            values: at_rest.values,
            f0: at_rest.f_int,
            dof_of,
            lattice,
        }
    }

    /// The beam of the disks `kept` (`sub` the inverse map) and the contacts with a live disk,
    /// on `foundation`.
    fn keep_disks(
        self,
        kept: &[usize],
        sub: &[usize],
        live: &[bool],
        mut foundation: Foundation,
    ) -> Result<BeamTest> {
        let p = &self.particles;
        let particles = Particles {
            x: kept.iter().map(|&q| p.x[q]).collect(),
            v: kept.iter().map(|&q| p.v[q]).collect(),
            theta: kept.iter().map(|&q| p.theta[q]).collect(),
            omega: kept.iter().map(|&q| p.omega[q]).collect(),
            radius: kept.iter().map(|&q| p.radius[q]).collect(),
            mass: kept.iter().map(|&q| p.mass[q]).collect(),
            inertia: kept.iter().map(|&q| p.inertia[q]).collect(),
            fixed: kept.iter().map(|&q| p.fixed[q]).collect(),
            thickness: p.thickness,
        };
        // The live contacts in the new numbering, sorted, with their histories and forces.
        let mut contacts: Vec<([u32; 2], ContactHistory, [f64; 2])> = Vec::new();
        for (c, (&[i, j], h)) in
            (self.contacts.pairs.iter().zip(&self.contacts.history)).enumerate()
        {
            if live[i as usize] || live[j as usize] {
                let (a, b) = (sub[i as usize] as u32, sub[j as usize] as u32);
                let force = self.forces.get(c).copied().unwrap_or([0.0; 2]);
                contacts.push(([a.min(b), a.max(b)], *h, force));
            }
        }
        contacts.sort_by_key(|(pair, _, _)| *pair);
        let built_at = kept.iter().map(|&q| self.contacts.built_at()[q]).collect();
        let mut list = ContactList::from_parts(
            contacts.iter().map(|c| c.0).collect(),
            contacts.iter().map(|c| c.1).collect(),
            self.contacts.skin(),
            built_at,
            self.contacts.builds(),
            kept.len(),
        );
        list.set_passive_from(foundation.layer_from);
        let first = foundation.layer_from as u32;
        foundation.edge = (contacts.iter())
            .filter(|([i, j], _, _)| (*i < first) != (*j < first))
            .map(|(p, h, _)| (*p, h.kappa))
            .collect();
        let renumber = |q: usize, what: &str| -> Result<usize> {
            (sub[q] < foundation.layer_from)
                .then_some(sub[q])
                .ok_or_else(|| {
                    Error::Numerical(format!("bpm far field: {what} disk {q} is not live"))
                })
        };
        let mut bodies = Vec::with_capacity(3);
        for b in &self.bodies {
            let (centre, radius, stiffness, candidates, at, builds) = b.parts();
            let candidates = (candidates.iter())
                .map(|&q| renumber(q, "a body's candidate"))
                .collect::<Result<Vec<_>>>()?;
            bodies.push(Cylinder::from_parts(
                centre, radius, stiffness, candidates, at, builds,
            ));
        }
        let group = |g: &[usize]| -> Result<Vec<usize>> {
            g.iter().map(|&q| renumber(q, "a gauge's")).collect()
        };
        let gauges = Gauges {
            mouths: [
                group(&self.gauges.mouths[0])?,
                group(&self.gauges.mouths[1])?,
            ],
            neutral_axis: [
                group(&self.gauges.neutral_axis[0])?,
                group(&self.gauges.neutral_axis[1])?,
                group(&self.gauges.neutral_axis[2])?,
            ],
        };
        if !self.breakages.is_empty() {
            return Err(Error::Numerical(
                "bpm far field: the beam has breakages not yet taken".into(),
            ));
        }
        let anchor = renumber(self.anchor, "the anchor")?;
        let locked = (self.locked.iter())
            .map(|&q| renumber(q, "a rotation-held"))
            .collect::<Result<Vec<_>>>()?;
        let reference = kept.iter().map(|&q| self.reference[q]).collect();
        Ok(BeamTest {
            particles,
            contacts: list,
            bodies: bodies.try_into().expect("three bodies"),
            gauges,
            reference,
            anchor,
            locked,
            forces: contacts.iter().map(|c| c.2).collect(),
            foundation: Some(foundation),
            ..self
        })
    }
}
