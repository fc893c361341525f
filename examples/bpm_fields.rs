//! Writes the particle and bond `.vtu` of a small hand-built bonded particle state into a
//! directory, for the meshio check `validation/io/bpm_meshio.py`:
//!
//!   cargo run --release --example bpm_fields -- OUT_DIR
//!
//! Three disks of radius 0.5 mm on the x axis at x = 0, 1, 2 (touching), thickness 40 mm,
//! porosity 0.2; bond (0, 1) intact with (F_n, F_s) = (2, 0.5) N/mm, bond (1, 2) broken in
//! tension and detached (no force); disk 2 displaced by (0.01, −0.02) mm from its reference.
//! Files: OUT_DIR/steps/particles_00001.vtu, OUT_DIR/steps/bonds_00001.vtu, OUT_DIR/fields.pvd,
//! OUT_DIR/bonds.pvd.

use std::path::PathBuf;

use fpz::bpm::contact::{ContactHistory, ContactLaw, Failure};
use fpz::bpm::crack_state::BrokenBond;
use fpz::bpm::neighbours::ContactList;
use fpz::bpm::particles::Particles;
use fpz::output::particles_vtu::{write_collections, write_step, BpmFields};

fn main() -> fpz::error::Result<()> {
    let out = PathBuf::from(
        std::env::args()
            .nth(1)
            .ok_or_else(|| fpz::error::Error::input("usage: bpm_fields OUT_DIR"))?,
    );
    let centres = vec![[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]];
    let mut reference = centres.clone();
    reference[2] = [1.99, 0.02];
    let p = Particles::new(centres, vec![0.5; 3], 2.7e-9, 40.0)?;
    let mut contacts = ContactList::new(&p, 0.1);
    contacts.history[0] = ContactHistory {
        bonded: true,
        ..Default::default()
    };
    let law =
        ContactLaw::new(1.0e4, 2.5e3, 0.5, 5.0, 50.0, 0.5).map_err(fpz::error::Error::input)?;
    let broken = [BrokenBond {
        particles: [1, 2],
        point: [1.5, 0.0],
        mode: Failure::Tensile,
    }];
    let forces = vec![[2.0, 0.5], [0.0, 0.0]];
    let fields = BpmFields {
        particles: &p,
        reference: &reference,
        contacts: &contacts,
        forces: &forces,
        law: &law,
        broken: &broken,
        porosity: 0.2,
    };
    write_step(&out, 1, &fields)?;
    write_collections(&out, &[(1.0, 1)])
}
