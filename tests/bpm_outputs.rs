//! TEST GOAL: the outputs of a bonded particle model state — Love's stress per disk, the
//! particle and bond `.vtu` (read back by fpz's VTK reader), `breakage.csv` rows, the `.pvd`
//! collections — and the crack state of the bonds (traction-free length from the notch through
//! connected broken bonds, the process zone of softening bonds ahead of it, CTOD).
//!
//! SETUP: a 9 × 9 hexagonal packing under a uniform strain (forces from the linear springs);
//! six disks with one bond of each state; a column of disks above a notch with hand-chosen
//! broken and softening bonds (a chain from the notch, a disconnected broken bond, a gap
//! in the chain, an inclined chain).
//!
//! REFERENCES: the hexagonal lattice's closed form (docs/BPM.md): σ = λ tr ε I + 2 μ ε with
//! λ = (√3/4)(k_n − k_s), μ = (√3/4)(k_n + k_s), the area per disk (√3/2) d² = π r²/(1 − n)
//! at the lattice porosity n = 1 − π/(2√3); lengths of the hand-built crack configurations
//! (the definitions in `src/bpm/crack_state.rs`).

use fpz::bpm::contact::{ContactHistory, ContactLaw, Failure};
use fpz::bpm::crack_state::{crack_state, BrokenBond, Notch};
use fpz::bpm::lattice::hexagonal;
use fpz::bpm::love_stress::love_stress;
use fpz::bpm::neighbours::ContactList;
use fpz::bpm::particles::Particles;
use fpz::mesh::vtk::arrays::read_arrays;
use fpz::mesh::vtk::file::{Topology, VtkFile};
use fpz::output::breakage_table::{breakage_row, BREAKAGE_HEADER};
use fpz::output::particles_vtu::{
    bond_file, particle_file, write_collections, write_step, BpmFields, BROKEN_CLOSED, DETACHED,
    INTACT, SOFTENING,
};
use fpz::results::particle_run::ParticleStep;

mod common;
use common::scratch::scratch_dir;

const KN: f64 = 1.0e4;
const KS: f64 = 2.5e3;
const NB: f64 = 0.5;

fn law() -> ContactLaw {
    ContactLaw::new(KN, KS, NB, 5.0, 50.0, 0.5).unwrap()
}

#[test]
fn love_stress_of_a_strained_hexagonal_packing_is_the_lattice_closed_form() {
    let r = 0.5;
    let d = 2.0 * r;
    let p = Particles::new(hexagonal(9, 9, r), vec![r; 81], 2.7e-9, 1.0).unwrap();
    let contacts = ContactList::new(&p, 1e-6 * r);
    let eps = [[2.0e-4, 0.7e-4], [0.7e-4, -1.1e-4]];
    // The affine relative displacement of a contact along n and t, times the springs.
    let forces: Vec<[f64; 2]> = contacts
        .pairs
        .iter()
        .map(|&[i, j]| {
            let (a, b) = (p.x[i as usize], p.x[j as usize]);
            let l = (b[0] - a[0]).hypot(b[1] - a[1]);
            let n = [(b[0] - a[0]) / l, (b[1] - a[1]) / l];
            let t = [-n[1], n[0]];
            let en = [
                eps[0][0] * n[0] + eps[0][1] * n[1],
                eps[1][0] * n[0] + eps[1][1] * n[1],
            ];
            [
                KN * d * (n[0] * en[0] + n[1] * en[1]),
                KS * d * (t[0] * en[0] + t[1] * en[1]),
            ]
        })
        .collect();
    let porosity = 1.0 - std::f64::consts::PI / (2.0 * 3f64.sqrt());
    let s = love_stress(&p, &contacts, &forces, porosity);
    let lambda = 3f64.sqrt() / 4.0 * (KN - KS);
    let mu = 3f64.sqrt() / 4.0 * (KN + KS);
    let tr = eps[0][0] + eps[1][1];
    let expected = [
        lambda * tr + 2.0 * mu * eps[0][0],
        lambda * tr + 2.0 * mu * eps[1][1],
        2.0 * mu * eps[0][1],
    ];
    let scale = expected.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    // Interior disks (6 contacts) only: a free face has fewer.
    let mut interior = 0;
    for (k, sk) in s.iter().enumerate() {
        if contacts.of_particle(k).len() != 6 {
            continue;
        }
        interior += 1;
        for (c, (got, want)) in sk.iter().zip(&expected).enumerate() {
            assert!(
                (got - want).abs() <= 1e-12 * scale,
                "disk {k} component {c}: {got} vs {want}"
            );
        }
    }
    assert_eq!(interior, 7 * 7);
}

/// Six disks on a line: bonds (0,1) intact, (1,2) softening, (2,3) broken and closed,
/// (3,4) a contact never bonded, (4,5) broken and out of the contact list.
fn six_disks() -> (Particles, Vec<[f64; 2]>, ContactList, Vec<BrokenBond>) {
    let centres = vec![
        [0.0, 0.0],
        [1.0, 0.0],
        [2.0, 0.0],
        [2.95, 0.0],
        [4.0, 0.0],
        [10.0, 0.0],
    ];
    let reference: Vec<[f64; 2]> = centres.iter().map(|c| [c[0] - 0.01, c[1] + 0.02]).collect();
    let mut p = Particles::new(centres, vec![0.5; 6], 2.7e-9, 40.0).unwrap();
    p.v[2] = [3.0, -4.0];
    p.theta[1] = 0.125;
    let mut contacts = ContactList::new(&p, 0.1);
    assert_eq!(contacts.pairs, vec![[0, 1], [1, 2], [2, 3], [3, 4]]);
    let onset = NB / KN;
    contacts.history[0] = ContactHistory {
        bonded: true,
        ..Default::default()
    };
    contacts.history[1] = ContactHistory {
        bonded: true,
        kappa: 3.0 * onset,
        ..Default::default()
    };
    let broken = vec![
        BrokenBond {
            particles: [2, 3],
            point: [2.475, 0.0],
            mode: Failure::Shear,
        },
        BrokenBond {
            particles: [4, 5],
            point: [4.5, 0.0],
            mode: Failure::Tensile,
        },
    ];
    (p, reference, contacts, broken)
}

#[test]
fn particle_and_bond_files_hold_the_state() {
    let dir = scratch_dir("six_disks");
    let (p, reference, contacts, broken) = six_disks();
    let forces = vec![[2.0, 0.5], [0.3, -0.1], [-1.5, 0.2], [0.0, 0.0]];
    let law = law();
    let porosity = 0.2;
    let f = BpmFields {
        particles: &p,
        reference: &reference,
        contacts: &contacts,
        forces: &forces,
        law: &law,
        broken: &broken,
        porosity,
    };
    write_step(&dir, 7, &f).unwrap();
    write_collections(&dir, &[(0.5, 3), (1.0, 7)]).unwrap();

    // Particles: points at the current centres, displacement x − x₀, one vertex cell each.
    let path = dir.join(particle_file(7));
    let bytes = std::fs::read(&path).unwrap();
    let vtk = VtkFile::parse(&path, &bytes).unwrap();
    let Topology::Unstructured(cells) = &vtk.pieces[0].topology else {
        panic!("not an unstructured grid")
    };
    assert_eq!(cells.types, vec![vtkio::model::CellType::Vertex; 6]);
    let a = read_arrays(&path, &bytes).unwrap();
    for (k, q) in a.points.iter().enumerate() {
        assert_eq!([q[0], q[1], q[2]], [p.x[k][0], p.x[k][1], 0.0]);
    }
    let get = |name: &str| a.point_array(&[name]).unwrap().values.clone();
    let u = get("displacement");
    assert_eq!(&u[..3], &[0.01, -0.02, 0.0]);
    assert_eq!(&get("velocity")[6..9], &[3.0, -4.0, 0.0]);
    assert_eq!(get("rotation")[1], 0.125);
    assert_eq!(get("radius"), vec![0.5; 6]);
    assert_eq!(get("broken_bonds"), vec![0.0, 0.0, 1.0, 1.0, 1.0, 1.0]);
    // Disk 0 has one contact, n = (1, 0), arm r = 0.5 (no gap), f = (2, 0.5):
    // σ_xx = 0.5·2/A, σ_xy = ½·0.5·0.5/A, A = π r²/(1 − n).
    let area = std::f64::consts::PI * 0.25 / (1.0 - porosity);
    let s = get("stress");
    let want = [1.0 / area, 0.125 / area, 0.0, 0.125 / area, 0.0];
    for (c, w) in want.iter().enumerate() {
        assert!((s[c] - w).abs() < 1e-15, "stress[{c}] = {} vs {w}", s[c]);
    }
    // The profile reader recovers x₀.
    let step = ParticleStep::read(&path).unwrap();
    for (x0, r) in step.reference.iter().zip(&reference) {
        assert!((x0[0] - r[0]).abs() < 1e-15 && (x0[1] - r[1]).abs() < 1e-15);
    }

    // Bonds: lines between the centres, one state each; forces × thickness.
    let path = dir.join(bond_file(7));
    let bytes = std::fs::read(&path).unwrap();
    let vtk = VtkFile::parse(&path, &bytes).unwrap();
    let Topology::Unstructured(cells) = &vtk.pieces[0].topology else {
        panic!("not an unstructured grid")
    };
    assert_eq!(cells.types, vec![vtkio::model::CellType::Line; 5]);
    let (_, verts) = cells.cell_verts.clone().into_legacy();
    assert_eq!(
        verts,
        vec![2, 0, 1, 2, 1, 2, 2, 2, 3, 2, 3, 4, 2, 4, 5],
        "legacy cell list"
    );
    let b = read_arrays(&path, &bytes).unwrap();
    let cell = |name: &str| {
        b.cell
            .iter()
            .find(|x| x.name == name)
            .unwrap()
            .values
            .clone()
    };
    let states = [INTACT, SOFTENING, BROKEN_CLOSED, DETACHED, DETACHED];
    assert_eq!(
        cell("state"),
        states.iter().map(|&s| s as f64).collect::<Vec<_>>()
    );
    assert_eq!(cell("bond"), vec![1.0, 1.0, 1.0, 0.0, 1.0]);
    assert_eq!(cell("normal_force_N"), vec![80.0, 12.0, -60.0, 0.0, 0.0]);
    assert_eq!(cell("shear_force_N"), vec![20.0, -4.0, 8.0, 0.0, 0.0]);
    let critical = law.critical_opening();
    let damage = cell("damage");
    assert_eq!(damage[0], 0.0);
    assert!((damage[1] - 3.0 * NB / KN / critical).abs() < 1e-15);
    assert_eq!(&damage[2..], &[1.0, 0.0, 1.0]);
    let opening = cell("opening_mm");
    assert!((opening[2] + 0.05).abs() < 1e-12 && (opening[4] - 5.0).abs() < 1e-12);

    // The collections list the steps.
    let pvd = std::fs::read_to_string(dir.join("fields.pvd")).unwrap();
    assert!(pvd.contains("timestep=\"0.5\"") && pvd.contains("file=\"steps/particles_00003.vtu\""));
    assert!(pvd.contains("timestep=\"1\"") && pvd.contains("file=\"steps/particles_00007.vtu\""));
    let pvd = std::fs::read_to_string(dir.join("bonds.pvd")).unwrap();
    assert!(pvd.contains("file=\"steps/bonds_00007.vtu\""));
}

#[test]
fn bad_fields_are_refused_and_nothing_is_written() {
    let dir = scratch_dir("bad_fields");
    let (p, reference, contacts, broken) = six_disks();
    let forces = vec![[0.0; 2]; 4];
    let law = law();
    let ok = BpmFields {
        particles: &p,
        reference: &reference,
        contacts: &contacts,
        forces: &forces,
        law: &law,
        broken: &broken,
        porosity: 0.2,
    };
    let short = [[0.0; 2]; 3];
    for (bad, what) in [
        (
            BpmFields {
                porosity: 1.0,
                ..ok
            },
            "porosity",
        ),
        (
            BpmFields {
                forces: &short,
                ..ok
            },
            "contact forces",
        ),
        (
            BpmFields {
                reference: &reference[..5],
                ..ok
            },
            "reference",
        ),
    ] {
        let e = write_step(&dir, 1, &bad).unwrap_err();
        assert!(matches!(e, fpz::error::Error::Input(_)), "{e}");
        assert!(e.to_string().contains(what), "{e}");
    }
    assert!(!dir.join("steps").exists());
}

#[test]
fn breakage_rows_parse_back() {
    let mut text = String::from(BREAKAGE_HEADER);
    let bond = BrokenBond {
        particles: [12, 40],
        point: [-0.125, 3.75],
        mode: Failure::Tensile,
    };
    breakage_row(17, &bond, 1234.5, Some(0.0375), &mut text);
    breakage_row(
        18,
        &BrokenBond {
            mode: Failure::Shear,
            ..bond
        },
        1200.0,
        None,
        &mut text,
    );
    let lines: Vec<Vec<&str>> = text.lines().map(|l| l.split(',').collect()).collect();
    assert_eq!(
        lines[0],
        [
            "step",
            "particle_i",
            "particle_j",
            "x_mm",
            "y_mm",
            "mode",
            "load_N",
            "cmod_mm"
        ]
    );
    let r = &lines[1];
    assert_eq!((r[0], r[1], r[2], r[5]), ("17", "12", "40", "tensile"));
    let num = |s: &str| s.parse::<f64>().unwrap();
    assert_eq!(
        (num(r[3]), num(r[4]), num(r[6]), num(r[7])),
        (-0.125, 3.75, 1234.5, 0.0375)
    );
    assert_eq!((lines[2][5], lines[2][7]), ("shear", ""));
}

/// A column of disks of radius 0.5 at x = 0 above the notch tip (0, 3.2): disk m has its
/// centre at y = 3.5 + m, its contact with disk m + 1 at y = 4 + m.
fn column(softening: std::ops::Range<usize>) -> (Particles, ContactList) {
    let centres: Vec<[f64; 2]> = (0..20).map(|m| [0.0, 3.5 + m as f64]).collect();
    let p = Particles::new(centres, vec![0.5; 20], 2.7e-9, 1.0).unwrap();
    let mut contacts = ContactList::new(&p, 0.01);
    assert_eq!(contacts.pairs.len(), 19);
    for (m, h) in contacts.history.iter_mut().enumerate() {
        h.bonded = true;
        if softening.contains(&m) {
            h.kappa = 2.0 * NB / KN;
        }
    }
    (p, contacts)
}

fn broken_at(points: &[[f64; 2]]) -> Vec<BrokenBond> {
    points
        .iter()
        .enumerate()
        .map(|(k, &point)| BrokenBond {
            particles: [k as u32, k as u32 + 1],
            point,
            mode: Failure::Tensile,
        })
        .collect()
}

const NOTCH: Notch = Notch {
    tip: [0.0, 3.2],
    half_width: 1.0,
};

#[test]
fn the_crack_is_the_broken_chain_from_the_notch_and_the_process_zone_lies_ahead_of_it() {
    // Broken: contacts 0..5 (y = 4 … 8) and a disconnected one at y = 14.5; softening 5..8
    // (y = 9, 10, 11). Seeds within 2 r_max = 1 of the notch edge: y = 4 (0.8 above).
    let (mut p, mut contacts) = column(5..8);
    for h in &mut contacts.history[..5] {
        h.bonded = false;
    }
    let mut points: Vec<[f64; 2]> = (0..5).map(|m| [0.0, 4.0 + m as f64]).collect();
    points.push([0.0, 14.5]);
    let broken = broken_at(&points);
    let reference = p.x.clone();
    let law = law();
    let cs = crack_state(&p, &reference, &contacts, &law, &broken, &NOTCH);
    assert!((cs.real_crack_tip_mm - 4.8).abs() < 1e-12, "{cs:?}");
    assert_eq!(cs.traction_free_length_mm, cs.real_crack_tip_mm);
    assert_eq!(cs.crack_bonds, 5);
    assert!((cs.crack_tip_mm - 7.8).abs() < 1e-12, "{cs:?}");
    assert!((cs.process_zone_length_mm - 3.0).abs() < 1e-12, "{cs:?}");
    assert_eq!(cs.process_zone_bonds, 3);
    assert!((cs.crack_tip_xy[0]).abs() < 1e-12 && (cs.crack_tip_xy[1] - 11.0).abs() < 1e-12);
    assert_eq!(cs.ctod_mm, 0.0, "no disk beside the tip");

    // A closed softening bond (disk 8 pressed 0.01 mm into disk 7) is in contact, not in the
    // process zone: the zone ends at the bond at y = 10.
    let mut centres = p.x.clone();
    centres[8][1] -= 0.01;
    let closed = Particles::new(centres, vec![0.5; 20], 2.7e-9, 1.0).unwrap();
    let cs = crack_state(&closed, &reference, &contacts, &law, &broken, &NOTCH);
    assert!((cs.crack_tip_mm - 6.8).abs() < 1e-12, "{cs:?}");
    assert!((cs.process_zone_length_mm - 2.0).abs() < 1e-12, "{cs:?}");
    assert_eq!(cs.process_zone_bonds, 2);

    // Without the seed (the bond at y = 4 intact) the chain is not connected to the notch:
    // no crack, and the softening bonds are not connected either.
    contacts.history[0].bonded = true;
    let cs = crack_state(&p, &reference, &contacts, &law, &broken[1..], &NOTCH);
    assert_eq!((cs.traction_free_length_mm, cs.crack_tip_mm), (0.0, 0.0));
    assert_eq!((cs.crack_bonds, cs.process_zone_bonds), (0, 0));

    // CTOD: two disks beside the tip, moved apart by 0.003 + 0.002.
    let mut centres = p.x.clone();
    centres.extend([[-0.4, 3.6], [0.4, 3.6]]);
    let mut reference = centres.clone();
    reference[20][0] += 0.003;
    reference[21][0] -= 0.002;
    p = Particles::new(centres, vec![0.5; 22], 2.7e-9, 1.0).unwrap();
    let contacts = ContactList::new(&p, 0.0); // unbonded pairs only: no damage
    let cs = crack_state(&p, &reference, &contacts, &law, &[], &NOTCH);
    assert!((cs.ctod_mm - 0.005).abs() < 1e-15, "{}", cs.ctod_mm);
}

#[test]
fn a_gap_in_the_chain_stops_the_crack_and_an_inclined_crack_counts_its_vertical_extent() {
    let (p, contacts) = column(0..0);
    let reference = p.x.clone();
    let law = law();
    // Link distance 2.2 r_max = 1.1: steps of 1.0 connect, a step of 1.2 does not.
    let points = [[0.0, 4.0], [0.0, 5.0], [0.0, 6.2], [0.0, 7.2]];
    let cs = crack_state(&p, &reference, &contacts, &law, &broken_at(&points), &NOTCH);
    assert!((cs.real_crack_tip_mm - 1.8).abs() < 1e-12, "{cs:?}");
    assert_eq!(cs.crack_bonds, 2);
    // A chain at 45° with steps of 1.0 from (0.5, 4): its vertical extent, not its length.
    let s = 0.5f64.sqrt();
    let points: Vec<[f64; 2]> = (0..6)
        .map(|k| [0.5 + k as f64 * s, 4.0 + k as f64 * s])
        .collect();
    let cs = crack_state(&p, &reference, &contacts, &law, &broken_at(&points), &NOTCH);
    assert!(
        (cs.traction_free_length_mm - (0.8 + 5.0 * s)).abs() < 1e-12,
        "{cs:?}"
    );
    assert_eq!(cs.crack_bonds, 6);
    assert_eq!(cs.process_zone_length_mm, 0.0);
}
