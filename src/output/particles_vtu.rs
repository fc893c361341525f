//! The fields of a bonded particle model state: a particle `.vtu` and a bond `.vtu` per output
//! step, and the `.pvd` collections that list them, written through the same `.vtu`
//! serialisation as the FE fields ([`crate::output::vtu_xml`]: zlib-compressed binary arrays,
//! read by meshio, VTK and ParaView) and the FE's `.pvd` writer ([`crate::output::vtk::write_pvd`]).
//!
//! # Layout in the run directory
//!
//! `steps/particles_NNNNN.vtu` and `steps/bonds_NNNNN.vtu` per output step; `fields.pvd` lists
//! the particle files, `bonds.pvd` the bond files (one `.pvd` per kind, as the FE's pvd writer
//! writes one part per time step).
//!
//! # The particle file
//!
//! One point per disk, at its **current** centre x (z = 0), point i = disk i; one vertex cell
//! (`VTK_VERTEX` = 1) per point. Point data:
//! * `displacement` x − x₀ (mm, vector; x₀ the reference centre, so x₀ = point − displacement);
//! * `velocity` (mm/s, vector; the leapfrog half-step velocity v(t − Δt/2) before a step);
//! * `rotation` θ (rad, counter-clockwise), `radius` r (mm);
//! * `broken_bonds`: the number of broken bonds of the disk (Int32);
//! * `stress`: Love's stress σ̄_p = (1/A_p) Σ_c ℓ_c ⊗ f_c with A_p = π r²/(1 − porosity)
//!   (MPa, a 2D symmetric tensor written as 3 × 3; see [`crate::bpm::love_stress`]).
//!
//! # The bond file
//!
//! The same points; one line cell (`VTK_LINE` = 3) per contact of the contact list between the
//! two centres, then one per broken bond that has left the list (its disks moved apart beyond
//! the skin). Cell data:
//! * `state` (Int32): 0 intact (bonded, κ ≤ δ_0), 1 softening (bonded, κ > δ_0), 2 broken and
//!   closed (unbonded, u_n < 0: contact and friction), 3 detached (unbonded, u_n ≥ 0);
//! * `bond` (Int32): 1 for a bond (intact or broken), 0 for a contact never bonded;
//! * `normal_force_N`, `shear_force_N`: F_n (> 0 tension) and F_s times the thickness B (N);
//! * `damage`: κ/δ_c of a bond (capped at 1), 1 once broken, 0 for a contact never bonded;
//! * `opening_mm`: u_n.

use std::collections::BTreeSet;
use std::path::Path;

use crate::bpm::contact::ContactLaw;
use crate::bpm::crack_state::BrokenBond;
use crate::bpm::love_stress::love_stress;
use crate::bpm::neighbours::{gap, ContactList};
use crate::bpm::particles::Particles;
use crate::error::{Error, Result};
use crate::output::vtk::write_pvd;
use crate::output::vtu_xml::{self, Array};

/// zlib level of the arrays (as the FE fields).
const ZLIB_LEVEL: u32 = 1;

/// One state of a bonded particle model, as the writers need it.
pub struct BpmFields<'a> {
    pub particles: &'a Particles,
    /// Reference centres x₀ (mm), one per disk.
    pub reference: &'a [[f64; 2]],
    pub contacts: &'a ContactList,
    /// (F_n, F_s) per contact of `contacts` (N/mm, F_n > 0 in tension).
    pub forces: &'a [[f64; 2]],
    pub law: &'a ContactLaw,
    /// Every bond broken so far.
    pub broken: &'a [BrokenBond],
    /// Porosity n of the packing, for the Love areas A_p = π r²/(1 − n).
    pub porosity: f64,
}

/// The bond states of the `state` cell array.
pub const INTACT: i32 = 0;
pub const SOFTENING: i32 = 1;
pub const BROKEN_CLOSED: i32 = 2;
pub const DETACHED: i32 = 3;

/// `steps/particles_NNNNN.vtu` (relative to the run directory).
pub fn particle_file(step: usize) -> String {
    format!("steps/particles_{step:05}.vtu")
}

/// `steps/bonds_NNNNN.vtu` (relative to the run directory).
pub fn bond_file(step: usize) -> String {
    format!("steps/bonds_{step:05}.vtu")
}

impl BpmFields<'_> {
    fn check(&self) -> Result<()> {
        let n = self.particles.len();
        if self.reference.len() != n {
            return Err(Error::input(format!(
                "bpm fields: {} reference centres for {n} particles",
                self.reference.len()
            )));
        }
        if self.forces.len() != self.contacts.pairs.len() {
            return Err(Error::input(format!(
                "bpm fields: {} contact forces for {} contacts",
                self.forces.len(),
                self.contacts.pairs.len()
            )));
        }
        if !(self.porosity.is_finite() && (0.0..1.0).contains(&self.porosity)) {
            return Err(Error::input(format!(
                "bpm fields: porosity {} must lie in [0, 1)",
                self.porosity
            )));
        }
        if let Some(b) = self
            .broken
            .iter()
            .find(|b| b.particles.iter().any(|&p| p as usize >= n))
        {
            return Err(Error::input(format!(
                "bpm fields: broken bond {:?} names a particle beyond the {n} particles",
                b.particles
            )));
        }
        Ok(())
    }

    /// Broken bonds per disk.
    pub fn broken_counts(&self) -> Vec<i32> {
        let mut count = vec![0i32; self.particles.len()];
        for b in self.broken {
            for p in b.particles {
                count[p as usize] += 1;
            }
        }
        count
    }
}

/// Points (current centres, z = 0) of the disks.
fn points(particles: &Particles) -> Vec<f64> {
    particles.x.iter().flat_map(|p| [p[0], p[1], 0.0]).collect()
}

fn array<'a>(
    name: &'a str,
    vtk_type: &'static str,
    components: usize,
    bytes: Vec<u8>,
) -> Array<'a> {
    Array {
        name,
        vtk_type,
        components,
        bytes,
    }
}

fn vectors(v: &[[f64; 2]]) -> Vec<u8> {
    let xyz: Vec<f64> = v.iter().flat_map(|a| [a[0], a[1], 0.0]).collect();
    vtu_xml::f64_bytes(&xyz)
}

/// The bytes of the particle `.vtu` (see the module docs).
pub fn particle_vtu_bytes(f: &BpmFields) -> Result<Vec<u8>> {
    f.check()?;
    let p = f.particles;
    let n = p.len();
    let displacement: Vec<[f64; 2]> =
        p.x.iter()
            .zip(f.reference)
            .map(|(x, x0)| [x[0] - x0[0], x[1] - x0[1]])
            .collect();
    let stress: Vec<f64> = love_stress(p, f.contacts, f.forces, f.porosity)
        .into_iter()
        .flat_map(|[xx, yy, xy]| [xx, xy, 0.0, xy, yy, 0.0, 0.0, 0.0, 0.0])
        .collect();
    let point_data = vec![
        array("displacement", "Float64", 3, vectors(&displacement)),
        array("velocity", "Float64", 3, vectors(&p.v)),
        array("rotation", "Float64", 1, vtu_xml::f64_bytes(&p.theta)),
        array("radius", "Float64", 1, vtu_xml::f64_bytes(&p.radius)),
        array(
            "broken_bonds",
            "Int32",
            1,
            vtu_xml::i32_bytes(&f.broken_counts()),
        ),
        array("stress", "Float64", 9, vtu_xml::f64_bytes(&stress)),
    ];
    let connectivity: Vec<i64> = (0..n as i64).collect();
    let offsets: Vec<i64> = (1..=n as i64).collect();
    // VTK_VERTEX = 1
    let types = vec![1u8; n];
    Ok(xml_file(vtu_xml::unstructured_grid(
        n,
        n,
        &points(p),
        &connectivity,
        &offsets,
        &types,
        &point_data,
        &[],
        ZLIB_LEVEL,
    )))
}

/// The bytes of the bond `.vtu` (see the module docs).
pub fn bond_vtu_bytes(f: &BpmFields) -> Result<Vec<u8>> {
    f.check()?;
    let (p, c) = (f.particles, f.contacts);
    let thickness = p.thickness;
    let (onset, critical) = (f.law.softening_onset(), f.law.critical_opening());
    let broken: BTreeSet<[u32; 2]> = f.broken.iter().map(|b| ordered(b.particles)).collect();
    let listed: BTreeSet<[u32; 2]> = c.pairs.iter().copied().collect();
    let mut pairs: Vec<[u32; 2]> = c.pairs.clone();
    let mut state = Vec::with_capacity(pairs.len());
    let mut bond = Vec::with_capacity(pairs.len());
    let mut normal = Vec::with_capacity(pairs.len());
    let mut shear = Vec::with_capacity(pairs.len());
    let mut damage = Vec::with_capacity(pairs.len());
    let mut opening = Vec::with_capacity(pairs.len());
    for (k, (pair, h)) in c.pairs.iter().zip(&c.history).enumerate() {
        let un = gap(p, *pair);
        let was_bonded = h.bonded || broken.contains(pair);
        state.push(if h.bonded {
            if h.kappa > onset {
                SOFTENING
            } else {
                INTACT
            }
        } else if un < 0.0 {
            BROKEN_CLOSED
        } else {
            DETACHED
        });
        bond.push(i32::from(was_bonded));
        normal.push(f.forces[k][0] * thickness);
        shear.push(f.forces[k][1] * thickness);
        damage.push(if h.bonded {
            (h.kappa / critical).min(1.0)
        } else if was_bonded {
            1.0
        } else {
            0.0
        });
        opening.push(un);
    }
    // Broken bonds no longer in the contact list: detached, no force.
    for pair in broken.iter().filter(|b| !listed.contains(*b)) {
        pairs.push(*pair);
        state.push(DETACHED);
        bond.push(1);
        normal.push(0.0);
        shear.push(0.0);
        damage.push(1.0);
        opening.push(gap(p, *pair));
    }
    let m = pairs.len();
    let connectivity: Vec<i64> = pairs
        .iter()
        .flat_map(|[i, j]| [*i as i64, *j as i64])
        .collect();
    let offsets: Vec<i64> = (1..=m as i64).map(|k| 2 * k).collect();
    // VTK_LINE = 3
    let types = vec![3u8; m];
    let cell_data = vec![
        array("state", "Int32", 1, vtu_xml::i32_bytes(&state)),
        array("bond", "Int32", 1, vtu_xml::i32_bytes(&bond)),
        array("normal_force_N", "Float64", 1, vtu_xml::f64_bytes(&normal)),
        array("shear_force_N", "Float64", 1, vtu_xml::f64_bytes(&shear)),
        array("damage", "Float64", 1, vtu_xml::f64_bytes(&damage)),
        array("opening_mm", "Float64", 1, vtu_xml::f64_bytes(&opening)),
    ];
    Ok(xml_file(vtu_xml::unstructured_grid(
        p.len(),
        m,
        &points(p),
        &connectivity,
        &offsets,
        &types,
        &[],
        &cell_data,
        ZLIB_LEVEL,
    )))
}

fn ordered([i, j]: [u32; 2]) -> [u32; 2] {
    [i.min(j), i.max(j)]
}

fn xml_file(body: String) -> Vec<u8> {
    let mut bytes = b"<?xml version=\"1.0\"?>\n".to_vec();
    bytes.extend_from_slice(body.as_bytes());
    bytes
}

/// Writes `steps/particles_NNNNN.vtu` and `steps/bonds_NNNNN.vtu` of `step` under `run_dir`,
/// atomically (both are formed before either is written).
pub fn write_step(run_dir: &Path, step: usize, f: &BpmFields) -> Result<()> {
    let particles = particle_vtu_bytes(f)?;
    let bonds = bond_vtu_bytes(f)?;
    let steps = run_dir.join("steps");
    std::fs::create_dir_all(&steps).map_err(|e| Error::io(&steps, e))?;
    crate::atomic_file::write_replace(&run_dir.join(particle_file(step)), &particles)?;
    crate::atomic_file::write_replace(&run_dir.join(bond_file(step)), &bonds)
}

/// Writes `fields.pvd` (the particle files) and `bonds.pvd` (the bond files) listing the
/// output steps `(timestep, step)` in the order given.
pub fn write_collections(run_dir: &Path, steps: &[(f64, usize)]) -> Result<()> {
    let list = |file: fn(usize) -> String| -> Vec<(f64, String)> {
        steps.iter().map(|&(t, s)| (t, file(s))).collect()
    };
    write_pvd(&run_dir.join("fields.pvd"), &list(particle_file))?;
    write_pvd(&run_dir.join("bonds.pvd"), &list(bond_file))
}
