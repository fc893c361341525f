//! Genesis, part 2: a beam (or a plain rectangle, the lab sample) filled with copies of a packed
//! cell, its floaters removed and its bonds installed.
//!
//! * **Outline** of the beam (the FE beam's coordinates, `mesh::generate`): x ∈ [−L/2, L/2],
//!   y ∈ [0, H], the notch the slot |x| < w/2, 0 ≤ y < a. A disk is kept when it lies wholly in
//!   the rectangle and does not intersect the notch (its centre is at least r from the slot).
//!   The lab sample ([`fill_rectangle`]) is the rectangle x ∈ [0, W], y ∈ [0, H] without notch.
//! * **Tiling by mirror images**: the cell [0, W] × [0, H_c] (see `genesis`) is copied to tile
//!   (a, b) at (−L/2 + a W, b H_c), reflected x → W − x when a is odd and y → H_c − y when b is
//!   odd. A disk touching a wall of the cell then meets its own mirror image across the seam,
//!   at the force the wall gave it. The cost is that of one cell plus O(N) copying.
//! * **Contacts**: a pair is a contact when its gap u_n = |x_j − x_i| − r_i − r_j is at most
//!   the bond tolerance g_b. A **floater** has fewer than `min_contacts` contacts; floaters are
//!   removed and the count repeated (removing a disk can make a neighbour a floater) until none
//!   is left. Then every contact is bonded ([`ContactList::bond_within`]).
//! * **Report**: particles N, touching pairs (u_n ≤ 0), bonds B, porosity
//!   1 − Σ π r² / (L H − w a), mean coordination number Z = 2B/N.
//! * **Material solid fraction** φ_m = 1 − the cell's porosity: the mean solid fraction of
//!   the tiled material away from the outline (mirror copies repeat the cell with its seams),
//!   kept with the specimen to assign an area Σ π r²/φ_m to a set of interior disks.

use super::genesis::PackedCell;
use super::neighbours::{gap, ContactList};
use super::particles::Particles;
use crate::error::{Error, Result};
use std::f64::consts::PI;

/// The beam to fill.
#[derive(Clone, Debug, PartialEq)]
pub struct BeamSpec {
    /// Length L and height H (mm).
    pub length: f64,
    pub height: f64,
    /// Notch width w and depth a (mm).
    pub notch_width: f64,
    pub notch_depth: f64,
    /// Bond tolerance g_b (mm): pairs with gap u_n ≤ g_b are contacts and get bonds.
    pub gap_tolerance: f64,
    /// Fewest contacts a disk may keep (floaters have fewer).
    pub min_contacts: usize,
    /// Density ρ (t/mm³) and thickness B (mm) of the specimen's disks.
    pub density: f64,
    pub thickness: f64,
}

/// What genesis made.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GenesisReport {
    /// Disks kept.
    pub particles: usize,
    /// Pairs with u_n ≤ 0.
    pub touching: usize,
    /// Bonds (pairs with u_n ≤ g_b).
    pub bonds: usize,
    /// Floaters removed, and the passes it took.
    pub floaters: usize,
    pub passes: usize,
    /// 1 − Σ π r² / (L H − w a).
    pub porosity: f64,
    /// Z = 2 B / N.
    pub coordination: f64,
}

/// A bonded specimen.
#[derive(Clone, Debug)]
pub struct Specimen {
    pub particles: Particles,
    /// The contact list with the bonds installed.
    pub contacts: ContactList,
    pub report: GenesisReport,
    /// φ_m: the solid fraction of the tiled material (1 − the cell's porosity).
    pub solid_fraction: f64,
}

/// The lab sample to fill: the rectangle [0, W] × [0, H], no notch.
#[derive(Clone, Debug, PartialEq)]
pub struct RectangleSpec {
    /// Width W and height H (mm).
    pub width: f64,
    pub height: f64,
    /// Bond tolerance g_b (mm), as for the beam.
    pub gap_tolerance: f64,
    /// Fewest contacts a disk may keep.
    pub min_contacts: usize,
    /// Density ρ (t/mm³) and thickness B (mm).
    pub density: f64,
    pub thickness: f64,
}

impl BeamSpec {
    fn check(&self) -> Result<()> {
        let bad = |msg: String| Err(Error::input(format!("bpm beam: {msg}")));
        for (name, v) in [
            ("length L", self.length),
            ("height H", self.height),
            ("density", self.density),
            ("thickness", self.thickness),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return bad(format!("{name} must be > 0, got {v}"));
            }
        }
        for (name, v) in [
            ("notch width", self.notch_width),
            ("notch depth", self.notch_depth),
            ("gap tolerance", self.gap_tolerance),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return bad(format!("{name} must be ≥ 0, got {v}"));
            }
        }
        if self.notch_width >= self.length || self.notch_depth >= self.height {
            return bad(format!(
                "the notch ({} × {} mm) must be smaller than the beam ({} × {} mm)",
                self.notch_width, self.notch_depth, self.length, self.height
            ));
        }
        if self.min_contacts == 0 {
            return bad("min_contacts must be ≥ 1".into());
        }
        Ok(())
    }

    /// Whether a disk of radius r at x lies in the rectangle and does not intersect the notch.
    fn holds(&self, x: [f64; 2], r: f64) -> bool {
        let half = 0.5 * self.length;
        let inside =
            x[0] - r >= -half && x[0] + r <= half && x[1] - r >= 0.0 && x[1] + r <= self.height;
        // Distance from x to the slot [−w/2, w/2] × [0, a].
        let dx = (x[0].abs() - 0.5 * self.notch_width).max(0.0);
        let dy = (x[1] - self.notch_depth).max(0.0);
        inside && dx.hypot(dy) >= r
    }
}

/// What the filling needs of an outline.
struct Outline<'a> {
    /// "beam" or "rectangle", for messages.
    name: &'static str,
    /// Lower-left corner of tile (0, 0) and the outline's bounding size (mm).
    origin: [f64; 2],
    size: [f64; 2],
    /// The outline's area (mm²).
    area: f64,
    /// Whether a disk of radius r at x lies in the outline.
    holds: &'a dyn Fn([f64; 2], f64) -> bool,
    gap_tolerance: f64,
    min_contacts: usize,
    density: f64,
    thickness: f64,
}

/// Fill the beam with mirror copies of the cell, remove floaters, bond the contacts.
pub fn fill_beam(cell: &PackedCell, spec: &BeamSpec) -> Result<Specimen> {
    spec.check()?;
    let holds = |x: [f64; 2], r: f64| spec.holds(x, r);
    fill(
        cell,
        &Outline {
            name: "beam",
            origin: [-0.5 * spec.length, 0.0],
            size: [spec.length, spec.height],
            area: spec.length * spec.height - spec.notch_width * spec.notch_depth,
            holds: &holds,
            gap_tolerance: spec.gap_tolerance,
            min_contacts: spec.min_contacts,
            density: spec.density,
            thickness: spec.thickness,
        },
    )
}

/// Fill the rectangle [0, W] × [0, H] with mirror copies of the cell (the lab sample).
pub fn fill_rectangle(cell: &PackedCell, spec: &RectangleSpec) -> Result<Specimen> {
    let bad = |msg: String| Err(Error::input(format!("bpm rectangle: {msg}")));
    for (name, v) in [
        ("width W", spec.width),
        ("height H", spec.height),
        ("density", spec.density),
        ("thickness", spec.thickness),
    ] {
        if !(v.is_finite() && v > 0.0) {
            return bad(format!("{name} must be > 0, got {v}"));
        }
    }
    if !(spec.gap_tolerance.is_finite() && spec.gap_tolerance >= 0.0) {
        return bad(format!(
            "gap tolerance must be ≥ 0, got {}",
            spec.gap_tolerance
        ));
    }
    if spec.min_contacts == 0 {
        return bad("min_contacts must be ≥ 1".into());
    }
    let [w, h] = [spec.width, spec.height];
    let holds =
        |x: [f64; 2], r: f64| x[0] - r >= 0.0 && x[0] + r <= w && x[1] - r >= 0.0 && x[1] + r <= h;
    fill(
        cell,
        &Outline {
            name: "rectangle",
            origin: [0.0, 0.0],
            size: [w, h],
            area: w * h,
            holds: &holds,
            gap_tolerance: spec.gap_tolerance,
            min_contacts: spec.min_contacts,
            density: spec.density,
            thickness: spec.thickness,
        },
    )
}

/// Tile the outline, remove floaters, bond.
fn fill(cell: &PackedCell, spec: &Outline) -> Result<Specimen> {
    let (centres, radii) = tile(cell, spec);
    if centres.is_empty() {
        return Err(Error::input(format!(
            "bpm {}: no disk of the cell (radii up to {} mm) fits in the {} × {} mm outline",
            spec.name,
            cell.particles.max_radius(),
            spec.size[0],
            spec.size[1]
        )));
    }
    let tiled = Particles::new(centres, radii, spec.density, spec.thickness)?;
    let skin = spec.gap_tolerance + 1e-3 * cell.particles.max_radius();
    let (keep, floaters, passes) = without_floaters(&tiled, skin, spec);
    let kept: Vec<usize> = (0..tiled.len()).filter(|&k| keep[k]).collect();
    if kept.is_empty() {
        return Err(Error::input(format!(
            "bpm {}: every disk is a floater (the gap tolerance is too small for the packing)",
            spec.name
        )));
    }
    let particles = Particles::new(
        kept.iter().map(|&k| tiled.x[k]).collect(),
        kept.iter().map(|&k| tiled.radius[k]).collect(),
        spec.density,
        spec.thickness,
    )?;
    let mut contacts = ContactList::new(&particles, skin);
    let bonds = contacts.bond_within(&particles, spec.gap_tolerance);
    let touching = contacts
        .pairs
        .iter()
        .filter(|pair| gap(&particles, **pair) <= 0.0)
        .count();
    let solid: f64 = particles.radius.iter().map(|r| PI * r * r).sum();
    let area = spec.area;
    let report = GenesisReport {
        particles: particles.len(),
        touching,
        bonds,
        floaters,
        passes,
        porosity: 1.0 - solid / area,
        coordination: 2.0 * bonds as f64 / particles.len() as f64,
    };
    Ok(Specimen {
        particles,
        contacts,
        report,
        solid_fraction: 1.0 - cell.porosity(),
    })
}

/// The centres and radii of the mirror copies of the cell that the outline holds, tile by tile
/// (row b, then column a, then the cell's order): a fixed order, so a fixed result.
fn tile(cell: &PackedCell, spec: &Outline) -> (Vec<[f64; 2]>, Vec<f64>) {
    let [w, h] = cell.size;
    let columns = (spec.size[0] / w).ceil() as usize;
    let rows = (spec.size[1] / h).ceil() as usize;
    let mut centres = Vec::new();
    let mut radii = Vec::new();
    for b in 0..rows {
        for a in 0..columns {
            let origin = [spec.origin[0] + a as f64 * w, spec.origin[1] + b as f64 * h];
            for (x, &r) in cell.particles.x.iter().zip(&cell.particles.radius) {
                let local = [
                    if a % 2 == 1 { w - x[0] } else { x[0] },
                    if b % 2 == 1 { h - x[1] } else { x[1] },
                ];
                let global = [origin[0] + local[0], origin[1] + local[1]];
                if (spec.holds)(global, r) {
                    centres.push(global);
                    radii.push(r);
                }
            }
        }
    }
    (centres, radii)
}

/// Which disks remain after removing floaters repeatedly, the number removed and the passes.
fn without_floaters(p: &Particles, skin: f64, spec: &Outline) -> (Vec<bool>, usize, usize) {
    let candidates = ContactList::new(p, skin);
    let contacts: Vec<[u32; 2]> = candidates
        .pairs
        .iter()
        .copied()
        .filter(|pair| gap(p, *pair) <= spec.gap_tolerance)
        .collect();
    let mut keep = vec![true; p.len()];
    let mut removed = 0;
    let mut passes = 0;
    loop {
        let mut degree = vec![0usize; p.len()];
        for [i, j] in &contacts {
            let (i, j) = (*i as usize, *j as usize);
            if keep[i] && keep[j] {
                degree[i] += 1;
                degree[j] += 1;
            }
        }
        let floaters: Vec<usize> = (0..p.len())
            .filter(|&k| keep[k] && degree[k] < spec.min_contacts)
            .collect();
        if floaters.is_empty() {
            return (keep, removed, passes);
        }
        passes += 1;
        removed += floaters.len();
        floaters.iter().for_each(|&k| keep[k] = false);
    }
}
