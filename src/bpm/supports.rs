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
//!
//! # Seating
//!
//! A body free to move in x (frictionless, no inertia) carries no horizontal force at rest: on
//! a ragged face it slides into the valley between the disks it presses. Each step its centre
//! moves by the over-damped update
//!
//!   Δc_x = β F_x / (k N),  F_x = the particles' horizontal force on it, N = its contacts,
//!
//! β = [`SEATING_GAIN`]. Why it cannot overshoot: with the particles held,
//! ∂F_x/∂c_x = −H_xx, H_xx = Σ_p k (n_x² − (δ/d)(1 − n_x²)) (d = |x_p − c|), and δ/d ≪ 1,
//! so |H_xx| ≤ k N: the move is at most β of the Newton step F_x/H_xx, and F_x after it is
//! F_x (1 − β H_xx/(k N)) with the same sign (a gradient step of U(c_x) with step β/L, L = k N a
//! bound of its curvature). The beam's compliance, in series, only lowers the stiffness the
//! body meets, so the move is a smaller fraction still. A contact that engages during the move
//! changes its overlap by at most |Δc_x| |n_x| ≤ β δ_max, a fraction of the overlaps already
//! there. On top of a single disk H_xx < 0 (the top is unstable) and the body slides off, as
//! a frictionless roller does. The rate is β H_xx/(k N) per step: in a valley between two disks
//! of radius r under a body of radius R, n_x ≈ ±r/(R + r): for R = 2 mm,
//! r = 0.35 mm, β = ½ (n_x² = 0.022), 1 % per step: seated within a few hundred steps.
//!
//! # Vertical contact
//!
//! On a face of small disks a seated body rolls from seat to seat: as the beam's end turns on
//! its support, the seat's two contacts unload unevenly; where one disk's top is all that is
//! left, the body jumps into the next valley a disk further on — a snap (the energy of c_x
//! has lost its local minimum: H_xx < 0 on a top). Measured on the seed's beam (disks of
//! radius 0.075 mm under 5 mm rollers): Newton cannot follow it at any increment.
//!
//! [`Cylinder::freeze_vertical`] makes the body an ideal frictionless roller, whose reaction
//! is normal to the face it rolls along: from the start of the loading it acts on the disks
//! within a margin of it then (its candidates, fixed from then on) by vertical penalty
//! springs, with the overlap of each counted from that state,
//!
//!   δ_p = h_p − |y_p − c_y|,  h_p = δ_p⁰ + |y_p − c_y|⁰,  F_p = k max(δ_p, 0) (0, ±1),
//!
//! δ_p⁰ = R + r_p − |x_p − c|⁰ the exact overlap then (a gap, ≈ −(x_p − c_x)²/(2(R + r_p)),
//! for the disks beside the seat). The cylinder's shape is kept in those initial gaps: as the
//! beam's end turns by θ, the contact moves along the face to where the gap closes,
//! x ≈ (R + r) θ, as a rolling cylinder's contact does to first order. The seat's inclined
//! normals (±n_x, their horizontal pushes cancelling on the body) become vertical: the body
//! carries no horizontal force (H = 0 identically), its c_x is not an unknown, and nothing is
//! left to snap. The energy ½ k max(δ, 0)² is that of the forces, so the ledger holds.

use super::neighbours::ContactList;
use super::particles::Particles;

/// β of the seating update (0 < β ≤ 1: no overshoot).
pub const SEATING_GAIN: f64 = 0.5;

/// How the bodies of a static beam test act on the disks (see the module documentation).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Deserialize, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum BodyContact {
    /// The exact cylinder: a frictionless body seated where its horizontal force vanishes.
    #[default]
    Exact,
    /// From the start of the loading, vertical springs to the disks within
    /// [`VERTICAL_MARGIN`] r_max ([`Cylinder::freeze_vertical`]).
    Vertical,
}

/// The margin of a body's frozen candidates, in r_max: the disks whose gap is below it when
/// the loading starts. A 5 mm body over disks of radius r is (x² / (2(R + r))) from a disk x
/// beside its seat: the margin reaches x ≈ √(R r_max) ≈ 0.6 mm at the seed's radii, a
/// turn of the beam's end of 0.1 rad, beyond any 3PB test.
pub const VERTICAL_MARGIN: f64 = 0.5;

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
    /// Each candidate's h_p ([`Cylinder::freeze_vertical`]), or `None`: the exact cylinder.
    vertical: Option<Vec<f64>>,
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
            vertical: None,
        }
    }

    /// Freeze the vertical contact (see the module documentation): the candidates become
    /// those whose gap is below `margin` (mm) now, each with h_p = δ_p⁰ + |y_p − c_y|.
    pub fn freeze_vertical(&mut self, particles: &Particles, margin: f64) {
        let mut candidates = std::mem::take(&mut self.candidates);
        candidates.retain(|&p| self.gap(particles, p, self.centre) < margin);
        self.candidates = candidates;
        let heights = (self.candidates.iter())
            .map(|&p| {
                let dy = (particles.x[p][1] - self.centre[1]).abs();
                dy - self.gap(particles, p, self.centre)
            })
            .collect();
        self.vertical = Some(heights);
    }

    /// Each candidate's h_p once the vertical contact is frozen (mm).
    pub fn contact_heights(&self) -> Option<&[f64]> {
        self.vertical.as_deref()
    }

    /// Set h_p read back from a checkpoint (one per candidate: an error otherwise).
    pub fn set_contact_heights(&mut self, heights: Vec<f64>) -> Result<(), String> {
        if heights.len() != self.candidates.len() {
            return Err(format!(
                "{} contact heights for {} candidates",
                heights.len(),
                self.candidates.len()
            ));
        }
        self.vertical = Some(heights);
        Ok(())
    }

    /// Candidate k against the body centred at c: the normal n (body → disk), the distance
    /// |x_p − c| that turns it (∞ for the vertical contact) and the overlap δ.
    pub fn contact_at(&self, particles: &Particles, k: usize, c: [f64; 2]) -> ([f64; 2], f64, f64) {
        let p = self.candidates[k];
        let d = [particles.x[p][0] - c[0], particles.x[p][1] - c[1]];
        let height = self.vertical.as_ref().map(|h| h[k]);
        contact_geometry(d, self.radius + particles.radius[p], height)
    }

    /// The candidate particles (for the critical time step).
    pub fn candidates(&self) -> &[usize] {
        &self.candidates
    }

    /// Collect the candidates again if the contact list was rebuilt or the cylinder moved by
    /// more than skin/2 since the last collection (never once the vertical contact is frozen).
    pub fn update_candidates(&mut self, particles: &Particles, contacts: &ContactList) {
        let margin = contacts.skin();
        let moved =
            (self.centre[0] - self.collected_at[0]).hypot(self.centre[1] - self.collected_at[1]);
        // A NaN `moved` (never collected) fails the comparison and collects.
        if self.vertical.is_some()
            || contacts.builds() == self.collected_builds && moved <= 0.5 * margin
        {
            return;
        }
        self.candidates = (0..particles.len())
            .filter(|&p| self.gap(particles, p, self.centre) < margin)
            .collect();
        self.collected_at = self.centre;
        self.collected_builds = contacts.builds();
    }

    /// Collect the candidates with the margin m (mm) — the particles whose gap is below m (a
    /// static increment's bodies may slide along the face by more than a skin) — when the
    /// body has moved by more than m/4 since the last collection, or `particles` moved by
    /// more than m/4 (`moved`), unless the vertical contact is frozen; whether it collected.
    pub fn collect_within(&mut self, particles: &Particles, margin: f64, moved: bool) -> bool {
        let shift =
            (self.centre[0] - self.collected_at[0]).hypot(self.centre[1] - self.collected_at[1]);
        // A NaN shift (never collected) fails the comparison and collects.
        if self.vertical.is_some() || !moved && shift <= 0.25 * margin {
            return false;
        }
        self.candidates = (0..particles.len())
            .filter(|&p| self.gap(particles, p, self.centre) < margin)
            .collect();
        self.collected_at = self.centre;
        true
    }

    /// Gap |x_p − c| − R − r_p (mm) of particle p to this cylinder.
    pub fn gap_to(&self, particles: &Particles, p: usize) -> f64 {
        self.gap(particles, p, self.centre)
    }

    /// Gap |x_p − c| − R − r_p (mm) of particle p to a cylinder centred at c.
    fn gap(&self, particles: &Particles, p: usize, c: [f64; 2]) -> f64 {
        let x = particles.x[p];
        (x[0] - c[0]).hypot(x[1] - c[1]) - self.radius - particles.radius[p]
    }

    /// Forces, the force on the body and the energy at the current centre.
    pub fn action(&self, particles: &Particles) -> CylinderAction {
        let mut action = CylinderAction::default();
        for (k, &p) in self.candidates.iter().enumerate() {
            let (n, dist, overlap) = self.contact_at(particles, k, self.centre);
            if overlap > 0.0 && dist > 0.0 {
                let f = self.stiffness * overlap;
                let force = [f * n[0], f * n[1]];
                action.forces.push((p, force));
                action.on_body[0] -= force[0];
                action.on_body[1] -= force[1];
                action.energy += 0.5 * self.stiffness * overlap * overlap;
            }
        }
        action
    }

    /// The seating move Δc_x = β F_x / (k N) for `action` (this body's action at its centre;
    /// 0 without contact), see the module documentation.
    pub fn seating_move(&self, action: &CylinderAction) -> f64 {
        let contacts = action.forces.len();
        if contacts == 0 {
            return 0.0;
        }
        SEATING_GAIN * action.on_body[0] / (self.stiffness * contacts as f64)
    }

    /// The saved parts (centre, radius, stiffness, candidates, collection centre and builds;
    /// h_p: [`Cylinder::contact_heights`]).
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
            vertical: None,
        }
    }
}

/// A body's contact with a disk at offset d = x_p − c: the normal n (body → disk), the
/// distance |d| that turns it and the overlap δ. Exact: n = d/|d|, δ = `reach` − |d|
/// (reach = R + r_p); vertical, with the disk's h_p (`height`): n = (0, ±1), the distance ∞
/// (no curvature), δ = h_p − |d_y|. The static lattice evaluates the same contact at an
/// increment's offset.
pub fn contact_geometry(d: [f64; 2], reach: f64, height: Option<f64>) -> ([f64; 2], f64, f64) {
    match height {
        Some(h) => ([0.0, d[1].signum()], f64::INFINITY, h - d[1].abs()),
        None => {
            let dist = d[0].hypot(d[1]);
            ([d[0] / dist, d[1] / dist], dist, reach - dist)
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

/// The seated place of a body of radius R near x = x_0 on a ragged face, touching it from
/// above (`above`, the pin) or from below (a support): of the kinks of the touching height
/// h(x) ([`touching_height`]) within ±`range` of x_0 that are valleys for the body (a local
/// minimum of h above, a maximum below), where the body touches two particles and a
/// frictionless body is in stable equilibrium in x (on top of a single particle it is not: it
/// slides off), the nearest of those whose contact normals have max |n_x| ≤ `steep`, else the
/// flattest (the least max |n_x|). A steep valley
/// (a disk missing from the face layer, or a beam's corner under a support that overhangs
/// it) turns most of the load into horizontal force on its two disks, and a compliant corner
/// disk lets the body sink into it (measured: a support 1.6 mm from a beam's end seated
/// against the corner disk carried 0.1 N vertical with 0.1 N horizontal and slid on). Each particle p gives a branch h_p(x) = y_p ± √((R + r_p)² − (x − x_p)²) that
/// falls (above) or rises (below) away from x_p, so h's valleys are the crossings of two
/// branches, found on a grid of spacing range/1000 and placed exactly at the intersection of
/// the circles of radii R + r_p and R + r_q about the two centres. The centre and its max |n_x|;
/// `None` without a valley.
pub fn seated_place(
    particles: &Particles,
    x_0: f64,
    radius: f64,
    above: bool,
    range: f64,
    steep: f64,
) -> Option<([f64; 2], f64)> {
    let sign = if above { 1.0 } else { -1.0 };
    let near: Vec<usize> = (0..particles.len())
        .filter(|&p| (particles.x[p][0] - x_0).abs() < radius + particles.radius[p] + range)
        .collect();
    // The active particle at x and its branch's height: the largest branch above, the
    // smallest below.
    let active = |x: f64| {
        near.iter()
            .filter_map(|&p| {
                let reach = radius + particles.radius[p];
                let dx = x - particles.x[p][0];
                (dx.abs() < reach).then(|| {
                    (
                        p,
                        particles.x[p][1] + sign * (reach * reach - dx * dx).sqrt(),
                    )
                })
            })
            .max_by(|a, b| (sign * a.1).total_cmp(&(sign * b.1)).then(b.0.cmp(&a.0)))
    };
    const SAMPLES: usize = 1000;
    let h = range / SAMPLES as f64;
    let grid: Vec<Option<(usize, f64)>> = (0..=2 * SAMPLES)
        .map(|k| active(x_0 - range + k as f64 * h))
        .collect();
    // Valleys: the active particle changes between neighbouring samples and the envelope
    // rises on both sides (above) / falls on both sides (below) of the change.
    let mut best: Option<([f64; 2], f64)> = None;
    for k in 1..2 * SAMPLES - 1 {
        let (Some((p, hp)), Some((q, hq))) = (grid[k], grid[k + 1]) else {
            continue;
        };
        let (Some((_, before)), Some((_, after))) = (grid[k - 1], grid[k + 2]) else {
            continue;
        };
        if p == q || sign * (before - hp) < 0.0 || sign * (after - hq) < 0.0 {
            continue;
        }
        let (xa, xb) = (x_0 - range + k as f64 * h, x_0 - range + (k + 1) as f64 * h);
        let ([pa, pb], [ra, rb]) = (
            [particles.x[p], particles.x[q]],
            [radius + particles.radius[p], radius + particles.radius[q]],
        );
        let exact = crossings(pa, ra, pb, rb).into_iter().flatten().find(|c| {
            // Within the grid cell, one spacing of slack for a crossing on a node.
            c[0] >= xa - h
                && c[0] <= xb + h
                && sign * (c[1] - pa[1]) >= 0.0
                && sign * (c[1] - pb[1]) >= 0.0
        });
        let Some(c) = exact else { continue };
        // No particle overlaps the body there.
        match touching_height(particles, c[0], radius, above) {
            Some(t) if (t - c[1]).abs() <= 1e-9 * radius => {}
            _ => continue,
        }
        let slope = [pa, pb]
            .iter()
            .zip([ra, rb])
            .map(|(x, rho)| ((x[0] - c[0]) / rho).abs())
            .fold(0.0f64, f64::max);
        // Acceptable (≤ steep) and nearer, or flatter while none is acceptable.
        let better =
            best.is_none_or(
                |(b, s): ([f64; 2], f64)| match (slope <= steep, s <= steep) {
                    (true, true) => (c[0] - x_0).abs() < (b[0] - x_0).abs(),
                    (true, false) => true,
                    (false, true) => false,
                    (false, false) => slope < s,
                },
            );
        if better {
            best = Some((c, slope));
        }
    }
    best
}

/// The intersections of the circles about a (radius ρ_a) and b (ρ_b), if they cross.
fn crossings(a: [f64; 2], rho_a: f64, b: [f64; 2], rho_b: f64) -> [Option<[f64; 2]>; 2] {
    let e = [b[0] - a[0], b[1] - a[1]];
    let d = e[0].hypot(e[1]);
    if d == 0.0 || d >= rho_a + rho_b || d <= (rho_a - rho_b).abs() {
        return [None, None];
    }
    let along = (rho_a * rho_a - rho_b * rho_b + d * d) / (2.0 * d);
    let off = (rho_a * rho_a - along * along).max(0.0).sqrt();
    let m = [a[0] + along * e[0] / d, a[1] + along * e[1] / d];
    let t = [-e[1] / d, e[0] / d];
    [
        Some([m[0] + off * t[0], m[1] + off * t[1]]),
        Some([m[0] - off * t[0], m[1] - off * t[1]]),
    ]
}
