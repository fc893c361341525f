//! TEST GOAL
//!   BPM genesis: a seeded packed cell (radius expansion between flat frictionless walls) is
//!   bit-identical for the same seed on 1 and 2 threads; it reaches the target pressure within
//!   its tolerance in static equilibrium (an independent Love-stress sum, and the wall
//!   tractions equal to it within the tolerance: at rest Love's stress is the boundary
//!   traction); its
//!   porosity is that of a dense random disk packing; the beam filled with it has no disk in
//!   the notch, no floater, bonds exactly on the pairs within the gap tolerance; bad input is
//!   an error.
//!
//! SETUP
//!   A cell of 500 disks, radii uniform in [0.3, 0.4] mm (the scaled CN5-1 of issue 14),
//!   K_n = 1e4 MPa, K_s = 2.5e3 MPa, μ = 0 during genesis, p_t = 10 MPa ± 5 %; a 24 × 12 mm
//!   beam with a 2 × 3.44 mm notch, bond tolerance 1e-3 r_min, at least 2 contacts per disk.
//!
//! REFERENCES
//!   Love's average stress σ = (1/A) Σ_c l_c ⊗ f_c (Love 1927; Christoffersen, Mehrabadi &
//!   Nemat-Nasser 1981, J. Appl. Mech. 48:339); at rest it equals the mean boundary traction.
//!   Random close packing of disks: packing fraction φ ≈ 0.82–0.84, porosity 0.16–0.18
//!   (Berryman 1983, Phys. Rev. A 27:1053: φ_rcp = 0.82 ± 0.02; O'Hern et al. 2003, Phys.
//!   Rev. E 68:011306: φ_J ≈ 0.84 for bidisperse disks). The box's walls loosen the first layer
//!   of disks (φ ≈ 0.5–0.6 within one radius of a flat wall), which adds about 0.01–0.02 to the
//!   porosity of a 500-disk cell: the band asserted is 0.15–0.20.

use fpz::bpm::contact::ContactLaw;
use fpz::bpm::genesis::{draw_radii, pack_cell, CellSpec, PackedCell};
use fpz::bpm::neighbours::gap;
use fpz::bpm::random::SplitMix64;
use fpz::bpm::specimen::{fill_beam, BeamSpec, Specimen};
use fpz::error::Error;
use std::sync::OnceLock;

const R_MIN: f64 = 0.3;
const R_MAX: f64 = 0.4;
const P_T: f64 = 10.0;
const TOL: f64 = 0.05;

fn law() -> ContactLaw {
    ContactLaw::new(1e4, 2.5e3, 0.069, 0.69, 50.0, 0.0).unwrap()
}

fn cell_spec() -> CellSpec {
    CellSpec {
        count: 500,
        r_min: R_MIN,
        r_max: R_MAX,
        seed: 14,
        pressure: P_T,
        tolerance: TOL,
        density: 2.65e-9,
        max_steps: 1_000_000,
    }
}

fn beam_spec() -> BeamSpec {
    BeamSpec {
        length: 24.0,
        height: 12.0,
        notch_width: 2.0,
        notch_depth: 3.44,
        gap_tolerance: 1e-3 * R_MIN,
        min_contacts: 2,
        density: 2.65e-9,
        thickness: 1.0,
    }
}

fn genesis() -> (PackedCell, Specimen) {
    let cell = pack_cell(&cell_spec(), &law()).unwrap();
    let beam = fill_beam(&cell, &beam_spec()).unwrap();
    (cell, beam)
}

fn shared() -> &'static (PackedCell, Specimen) {
    static RUN: OnceLock<(PackedCell, Specimen)> = OnceLock::new();
    RUN.get_or_init(genesis)
}

#[test]
fn the_same_seed_gives_a_bit_identical_packing_on_one_and_two_threads() {
    let pool = |n| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .unwrap()
    };
    // A smaller cell than the shared one (the same code path, a third of the cost).
    let small = || {
        let spec = CellSpec {
            count: 150,
            ..cell_spec()
        };
        let cell = pack_cell(&spec, &law()).unwrap();
        let beam = fill_beam(&cell, &beam_spec()).unwrap();
        (cell, beam)
    };
    let one = pool(1).install(small);
    let two = pool(2).install(small);
    let bits = |s: &Specimen| {
        s.particles
            .x
            .iter()
            .flat_map(|p| [p[0].to_bits(), p[1].to_bits()])
            .chain(s.particles.radius.iter().map(|r| r.to_bits()))
            .collect::<Vec<_>>()
    };
    assert_eq!(bits(&one.1), bits(&two.1), "1 vs 2 threads");
    assert_eq!(one.0.particles.x, two.0.particles.x);
    assert_eq!(one.1.report, two.1.report);
    let radii = |seed| draw_radii(150, R_MIN, R_MAX, &mut SplitMix64::new(seed));
    assert_eq!(
        radii(14),
        one.0.particles.radius,
        "the cell keeps the drawn radii"
    );
    assert_ne!(radii(15), radii(14));
}

/// σ from Love's formula, summed here independently of the library: contact forces from the
/// law at the current positions and committed histories, wall forces 2 K_n (r − d).
fn love_and_wall_pressure(cell: &PackedCell) -> (f64, f64) {
    let (p, c, law) = (&cell.particles, &cell.contacts, law());
    let [w, h] = cell.size;
    let mut trace = 0.0;
    for (pair, hist) in c.pairs.iter().zip(&c.history) {
        let (xi, xj) = (p.x[pair[0] as usize], p.x[pair[1] as usize]);
        let l = [xj[0] - xi[0], xj[1] - xi[1]];
        let len = l[0].hypot(l[1]);
        let r = law.eval(gap(p, *pair), hist.shear, hist);
        // l·F with F = F_n n + F_s t: l ⊥ t, so tr(l ⊗ F) = F_n |l|.
        trace += r.normal * len;
    }
    let mut wall_force = [0.0; 4]; // left, right, bottom, top
    for (x, &r) in p.x.iter().zip(&p.radius) {
        for (k, d) in [x[0], w - x[0], x[1], h - x[1]].into_iter().enumerate() {
            if d < r {
                let f = cell.wall_stiffness * (r - d);
                wall_force[k] += f;
                trace -= d * f; // (x_c − x_p)·F_w = −d |F_w|
            }
        }
    }
    let love = -0.5 * trace / (w * h);
    let sxx = 0.5 * (wall_force[0] + wall_force[1]) / h;
    let syy = 0.5 * (wall_force[2] + wall_force[3]) / w;
    (love, 0.5 * (sxx + syy))
}

#[test]
fn the_cell_reaches_the_target_pressure_within_its_tolerance() {
    let (cell, _) = shared();
    let (love, walls) = love_and_wall_pressure(cell);
    println!(
        "cell: p = {:.4} MPa (library), {love:.4} (Love, here), {walls:.4} (wall tractions); \
         target {P_T} ± {} %; unbalanced-force ratio {:.2e}; {} steps",
        cell.pressure,
        100.0 * TOL,
        cell.unbalanced,
        cell.steps
    );
    assert!(
        (love / cell.pressure - 1.0).abs() < 1e-9,
        "Love here vs library"
    );
    assert!((love - P_T).abs() <= TOL * P_T, "p = {love}");
    // Static equilibrium: Love's stress equals the boundary (wall) tractions.
    assert!(
        (walls - love).abs() <= TOL * P_T,
        "walls {walls} MPa vs Love {love} MPa"
    );
    assert!(
        (walls / cell.wall_pressure - 1.0).abs() < 1e-9,
        "walls here vs library"
    );
    assert!(
        cell.unbalanced <= 1e-3,
        "unbalanced-force ratio {}",
        cell.unbalanced
    );
    let radii = &cell.particles.radius;
    assert!(radii.iter().all(|r| (R_MIN..=R_MAX).contains(r)));
}

#[test]
fn the_cell_has_the_porosity_of_a_dense_random_disk_packing() {
    let (cell, _) = shared();
    let n = cell.porosity();
    println!("cell porosity {n:.4} (packing fraction {:.4})", 1.0 - n);
    assert!((0.15..=0.20).contains(&n), "porosity {n}");
}

#[test]
fn the_beam_has_no_disk_in_the_notch_no_floater_and_bonds_within_the_tolerance() {
    let (_, beam) = shared();
    let spec = beam_spec();
    let (p, c, r) = (&beam.particles, &beam.contacts, beam.report);
    println!(
        "beam: {} particles, {} touching pairs, {} bonds, {} floaters removed in {} passes, \
         porosity {:.4}, Z = {:.3}",
        r.particles, r.touching, r.bonds, r.floaters, r.passes, r.porosity, r.coordination
    );
    for (x, &rad) in p.x.iter().zip(&p.radius) {
        let dx = (x[0].abs() - 0.5 * spec.notch_width).max(0.0);
        let dy = (x[1] - spec.notch_depth).max(0.0);
        assert!(dx.hypot(dy) >= rad, "disk at {x:?} intersects the notch");
        assert!(x[0].abs() + rad <= 0.5 * spec.length + 1e-12);
        assert!(x[1] - rad >= -1e-12 && x[1] + rad <= spec.height + 1e-12);
    }
    let mut bonds = vec![0usize; p.len()];
    for (pair, h) in c.pairs.iter().zip(&c.history) {
        let g = gap(p, *pair);
        assert_eq!(
            h.bonded,
            g <= spec.gap_tolerance,
            "pair {pair:?}, gap {g:e}"
        );
        if h.bonded {
            bonds[pair[0] as usize] += 1;
            bonds[pair[1] as usize] += 1;
        }
    }
    assert!(
        bonds.iter().all(|&b| b >= spec.min_contacts),
        "a floater is left"
    );
    assert_eq!(bonds.iter().sum::<usize>(), 2 * r.bonds);
    assert!(r.particles > 0 && r.touching <= r.bonds);
    assert!((r.coordination - 2.0 * r.bonds as f64 / r.particles as f64).abs() < 1e-12);
}

#[test]
fn bad_input_is_an_error_with_a_message() {
    let law = law();
    let bad_cells = [
        CellSpec {
            r_min: 0.5,
            r_max: 0.4,
            ..cell_spec()
        },
        CellSpec {
            r_min: -0.1,
            ..cell_spec()
        },
        CellSpec {
            pressure: 0.0,
            ..cell_spec()
        },
        CellSpec {
            count: 1,
            ..cell_spec()
        },
        CellSpec {
            tolerance: f64::NAN,
            ..cell_spec()
        },
    ];
    for spec in bad_cells {
        let e = pack_cell(&spec, &law).unwrap_err();
        assert!(matches!(e, Error::Input(_)), "{e}");
    }
    let (cell, _) = shared();
    let bad_beams = [
        BeamSpec {
            notch_width: 30.0,
            ..beam_spec()
        },
        BeamSpec {
            notch_depth: 12.0,
            ..beam_spec()
        },
        BeamSpec {
            length: -1.0,
            ..beam_spec()
        },
        BeamSpec {
            gap_tolerance: -1e-3,
            ..beam_spec()
        },
        BeamSpec {
            height: 0.1,
            ..beam_spec()
        },
    ];
    for spec in bad_beams {
        let e = fill_beam(cell, &spec).unwrap_err();
        assert!(matches!(e, Error::Input(_)), "{e}");
        assert!(!e.to_string().is_empty());
    }
}
