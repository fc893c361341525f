//! The crack state of the bonds: the traction-free (broken-bond) crack grown from the notch,
//! the process zone of softening bonds ahead of it, and the crack-tip opening — the BPM
//! counterpart of the FE interface's crack state, with the same meaning of every length.
//!
//! # Definitions
//!
//! Every bond is represented by its contact point x_c = x_i + (r_i + ½ u_n) n (the middle of
//! the gap; for a broken bond the point recorded when it broke, [`BrokenBond::point`]). With
//! r_max the largest radius:
//!
//! * **Seed**: a bond whose contact point lies within 2 r_max of the notch's top edge (the
//!   segment |x − x_tip| ≤ w/2 at y = y_tip). A disk resting on the edge has its centre up to
//!   r_max above it, so the first row of bonds above the notch lies within r_max + r_max.
//! * **Connected**: two bonds whose contact points are at most 2.2 r_max apart. Two bonds of
//!   one disk are at most its diameter 2 r ≤ 2 r_max apart; the 10 % allow for the gaps of the
//!   bonds and the openings at which they broke. A crack running between disks therefore
//!   forms one connected chain.
//! * **The traction-free crack** is the cluster of *broken* bonds connected, through broken
//!   bonds only, to a broken seed. A broken bond transmits no tension (open: no force; closed:
//!   contact and friction only), so this is the cohesionless crack. A broken bond elsewhere
//!   (not connected to the notch) does not count.
//! * **The damaged zone** is the cluster of broken or softening bonds (bonded, κ > δ_0 =
//!   n_b/K_n, open: u_n ≥ 0 — a closed damaged FE point is `Contact`, not softening)
//!   connected, through such bonds, to the traction-free crack or to a damaged seed.
//!
//! A broken bond counts as traction-free whether its faces are open or closed now (its
//! current opening is not known once the disks have left the contact list); FE calls a closed
//! fully damaged point `Contact`. Behind a tensile crack tip the bonds are open, so both count
//! the same crack.
//!
//! # The lengths (as the FE interface measures them)
//!
//! FE measures along its interface, the straight ligament x = 0 from the notch tip upwards:
//! the real tip is the arc length to the farthest traction-free point, the fictitious tip to
//! the farthest damaged point. The BPM crack is tortuous at the scale of the disks, so its
//! lengths are measured the same way, as the **vertical extent above the notch tip** (the
//! projection on the ligament), not as the path length of the bond chain:
//! * `real_crack_tip_mm` = max (y_c − y_tip) over the traction-free crack (0 if none), and
//!   `traction_free_length_mm` the same number (the cluster is connected, so it covers the
//!   ligament from the notch to its tip);
//! * `crack_tip_mm` = max (y_c − y_tip) over the damaged zone (0 if none), at `crack_tip_xy`;
//! * `process_zone_length_mm` = crack_tip_mm − real_crack_tip_mm: the extent of the softening
//!   bonds beyond the crack tip;
//! * `ctod_mm`: the mean u_x of the disks whose reference centres lie within 2 r_max of the
//!   notch tip on the right (x > x_tip), minus the mean on the left (0 if a side has none).
//!
//! `cohesionless_crack` of the summary is `traction_free_length_mm > 0`, as for FE.

use std::collections::HashMap;

use super::contact::{ContactLaw, Failure};
use super::neighbours::{gap, ContactList};
use super::particles::Particles;

/// A bond that broke: its two disks, the contact point when it broke, how it failed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BrokenBond {
    pub particles: [u32; 2],
    /// The contact point x_c when the bond broke (mm).
    pub point: [f64; 2],
    pub mode: Failure,
}

/// The notch: the middle of its top edge (the tip) and its half width w/2 (mm).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Notch {
    pub tip: [f64; 2],
    pub half_width: f64,
}

/// The crack state of the bonds (lengths in mm; see the module docs).
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize)]
pub struct BondCrackState {
    pub traction_free_length_mm: f64,
    pub process_zone_length_mm: f64,
    pub crack_tip_mm: f64,
    pub real_crack_tip_mm: f64,
    pub crack_tip_xy: [f64; 2],
    pub ctod_mm: f64,
    /// Broken bonds in the traction-free crack.
    pub crack_bonds: usize,
    /// Softening bonds in the damaged zone.
    pub process_zone_bonds: usize,
}

/// The contact point x_c = x_i + (r_i + ½ u_n) n of the pair (mm).
pub fn contact_point(particles: &Particles, [i, j]: [u32; 2]) -> [f64; 2] {
    let (a, b) = (i as usize, j as usize);
    let d = [
        particles.x[b][0] - particles.x[a][0],
        particles.x[b][1] - particles.x[a][1],
    ];
    let dist = d[0].hypot(d[1]);
    let arm = particles.radius[a] + 0.5 * gap(particles, [i, j]);
    [
        particles.x[a][0] + arm * d[0] / dist,
        particles.x[a][1] + arm * d[1] / dist,
    ]
}

/// The crack state of the bonds at the current state: `reference` holds the disks' reference
/// centres x₀, `broken` every bond broken so far.
pub fn crack_state(
    particles: &Particles,
    reference: &[[f64; 2]],
    contacts: &ContactList,
    law: &ContactLaw,
    broken: &[BrokenBond],
    notch: &Notch,
) -> BondCrackState {
    let r_max = particles.max_radius();
    let seed = 2.0 * r_max;
    let link = 2.2 * r_max;
    let onset = law.softening_onset();
    // Nodes of the clusters: the broken bonds, then the softening ones.
    let mut points: Vec<[f64; 2]> = broken.iter().map(|b| b.point).collect();
    let n_broken = points.len();
    for (c, h) in contacts.history.iter().enumerate() {
        if h.is_softening(onset) && gap(particles, contacts.pairs[c]) >= 0.0 {
            points.push(contact_point(particles, contacts.pairs[c]));
        }
    }
    let is_seed = |p: &[f64; 2]| {
        let dx = ((p[0] - notch.tip[0]).abs() - notch.half_width).max(0.0);
        let dy = p[1] - notch.tip[1];
        dx.hypot(dy) <= seed
    };
    let grid = Grid::new(&points, link);
    // The traction-free crack: broken seeds grown through broken bonds.
    let crack = grid.cluster(
        &points,
        (0..n_broken).filter(|&k| is_seed(&points[k])),
        |k| k < n_broken,
    );
    // The damaged zone: the crack and every damaged seed, grown through damaged bonds.
    let damaged = grid.cluster(
        &points,
        crack
            .iter()
            .copied()
            .chain((0..points.len()).filter(|&k| is_seed(&points[k]))),
        |_| true,
    );
    let height = |k: &usize| points[*k][1] - notch.tip[1];
    let real_tip = crack.iter().map(height).fold(0.0f64, f64::max);
    let mut state = BondCrackState {
        traction_free_length_mm: real_tip,
        real_crack_tip_mm: real_tip,
        crack_bonds: crack.len(),
        process_zone_bonds: damaged.iter().filter(|&&k| k >= n_broken).count(),
        ctod_mm: ctod(particles, reference, notch, seed),
        ..BondCrackState::default()
    };
    if let Some(&far) = damaged
        .iter()
        .max_by(|a, b| height(a).total_cmp(&height(b)))
    {
        state.crack_tip_mm = height(&far).max(0.0);
        state.crack_tip_xy = points[far];
    }
    state.process_zone_length_mm = (state.crack_tip_mm - real_tip).max(0.0);
    state
}

/// Mean u_x of the disks within `radius` of the notch tip right of it, minus left of it.
fn ctod(particles: &Particles, reference: &[[f64; 2]], notch: &Notch, radius: f64) -> f64 {
    let mut sums = [(0.0, 0usize); 2];
    for (x, x0) in particles.x.iter().zip(reference) {
        let d = [x0[0] - notch.tip[0], x0[1] - notch.tip[1]];
        if d[0] == 0.0 || d[0].hypot(d[1]) > radius {
            continue;
        }
        let s = &mut sums[usize::from(d[0] > 0.0)];
        s.0 += x[0] - x0[0];
        s.1 += 1;
    }
    match sums {
        [(l, nl), (r, nr)] if nl > 0 && nr > 0 => r / nr as f64 - l / nl as f64,
        _ => 0.0,
    }
}

/// Points bucketed in square cells of side `link`: the neighbours within `link` of a point
/// lie in its own or the 8 adjacent cells.
struct Grid {
    link: f64,
    cells: HashMap<(i64, i64), Vec<usize>>,
}

impl Grid {
    fn new(points: &[[f64; 2]], link: f64) -> Self {
        let mut cells: HashMap<(i64, i64), Vec<usize>> = HashMap::new();
        for (k, p) in points.iter().enumerate() {
            cells.entry(Self::cell(p, link)).or_default().push(k);
        }
        Grid { link, cells }
    }

    fn cell(p: &[f64; 2], link: f64) -> (i64, i64) {
        ((p[0] / link).floor() as i64, (p[1] / link).floor() as i64)
    }

    /// The points reached from `seeds` through steps of at most `link` onto points that
    /// `allowed` admits (seeds are members whether admitted or not), ascending.
    fn cluster(
        &self,
        points: &[[f64; 2]],
        seeds: impl Iterator<Item = usize>,
        allowed: impl Fn(usize) -> bool,
    ) -> Vec<usize> {
        let mut member = vec![false; points.len()];
        let mut stack: Vec<usize> = Vec::new();
        for s in seeds {
            if !member[s] {
                member[s] = true;
                stack.push(s);
            }
        }
        while let Some(k) = stack.pop() {
            let (cx, cy) = Self::cell(&points[k], self.link);
            for gx in cx - 1..=cx + 1 {
                for gy in cy - 1..=cy + 1 {
                    for &m in self.cells.get(&(gx, gy)).into_iter().flatten() {
                        if member[m] || !allowed(m) {
                            continue;
                        }
                        let d = [points[m][0] - points[k][0], points[m][1] - points[k][1]];
                        if d[0].hypot(d[1]) <= self.link {
                            member[m] = true;
                            stack.push(m);
                        }
                    }
                }
            }
        }
        (0..points.len()).filter(|&k| member[k]).collect()
    }
}
