//! TEST GOAL
//!   The lab tests of a bonded sample (`bpm::lab`): on the regular hexagonal packing they give
//!   back the closed-form E and ν (uniaxial stress between frictionless grips, either lattice
//!   orientation) and, in tension along a contact direction, the stress at which the first
//!   bond of the bulk reaches its strength; on a random packing from genesis E is positive and
//!   the sample is in equilibrium when measured (both grip reactions and Love's stress of the
//!   specimen agree within 1 %), and doubling K_n and K_s doubles E and keeps ν; bad input is
//!   an error.
//!
//! SETUP
//!   Disks of radius 0.35 mm (the scaled CN5-1), ρ = 2.65e-9 t/mm³, K_n = 1e4 MPa,
//!   K_s = 2.5e3 MPa (the seed's, per unit thickness). Hexagonal samples of 920 disks, about
//!   14 × 28 mm (H/W = 2), grips 3 r deep (two layers), window the central half; elastic test at
//!   a nominal strain of −1e-4 relaxed to an unbalanced-force ratio of 1e-4. Tension:
//!   n_b = 0.5 N/mm, s_b = 5 N/mm, K_np = 50 MPa, 3e-8 strain per step (about 40 P-wave transits
//!   to the strength). Random packing: the 500-disk cell of tests/bpm_genesis.rs (radii
//!   0.3–0.4 mm, 10 MPa), a 14 × 28 mm sample, unbreakable bonds.
//!
//! REFERENCES
//!   Triangular lattice of normal (k_n) and tangential (k_s) springs, spacing d (docs/BPM.md,
//!   the inverse of Griffiths & Mustoe 2001, IJNME 50:1759): E = 2√3 k_n (k_n + k_s)/(3k_n + k_s),
//!   ν = (k_n − k_s)/(3k_n + k_s) — isotropic, the same for both orientations. Under uniaxial
//!   stress σ along a contact direction that contact's strain is ε = σ/E, its force k_n d σ/E,
//!   so it reaches n_b at σ_t = n_b E/(k_n d) (docs/BPM.md). Love's stress equals the boundary
//!   tractions at static equilibrium (Christoffersen, Mehrabadi & Nemat-Nasser 1981).

use fpz::bpm::contact::ContactLaw;
use fpz::bpm::genesis::{pack_cell, CellSpec};
use fpz::bpm::lab::{direct_tension, elastic_constants, Grips, LabSample, LabSpec, LatticeAxis};
use fpz::bpm::specimen::RectangleSpec;
use fpz::error::Error;

const KN: f64 = 1e4;
const KS: f64 = 2.5e3;
const R: f64 = 0.35;
const RHO: f64 = 2.65e-9;

fn e_closed() -> f64 {
    2.0 * 3f64.sqrt() * KN * (KN + KS) / (3.0 * KN + KS)
}

fn nu_closed() -> f64 {
    (KN - KS) / (3.0 * KN + KS)
}

fn unbreakable() -> ContactLaw {
    ContactLaw::new(KN, KS, 1e9, 1e9, 50.0, 0.5).unwrap()
}

fn spec() -> LabSpec {
    LabSpec::standard(R)
}

/// A hexagonal sample about 14 × 28 mm with the given lattice direction along y.
fn hexagonal(axis: LatticeAxis) -> LabSample {
    let (columns, rows) = match axis {
        LatticeAxis::RowsAlongX => (20, 46),
        LatticeAxis::RowsAlongY => (40, 23),
    };
    LabSample::hexagonal(columns, rows, R, RHO, axis).unwrap()
}

#[test]
fn the_hexagonal_packing_has_the_closed_form_e_and_nu_in_uniaxial_stress() {
    for axis in [LatticeAxis::RowsAlongX, LatticeAxis::RowsAlongY] {
        let sample = hexagonal(axis);
        let c = elastic_constants(&sample, &unbreakable(), &spec(), -1e-4).unwrap();
        let l = c.loaded;
        println!(
            "{axis:?}: E = {:.2} MPa (closed form {:.2}), ν = {:.5} ({:.5}), E from the grip \
             stress {:.2}; σ_yy grips {:?}, Love {:.5}, window {:.5} MPa; ratio {:.1e}, {} steps",
            c.e,
            e_closed(),
            c.nu,
            nu_closed(),
            c.e_grip,
            l.grip_stress,
            l.love_stress[1][1],
            l.window_stress[1][1],
            l.unbalanced,
            l.step
        );
        assert!(
            (c.e / e_closed() - 1.0).abs() < 0.005,
            "{axis:?}: E = {}",
            c.e
        );
        assert!(
            (c.nu / nu_closed() - 1.0).abs() < 0.005,
            "{axis:?}: ν = {}",
            c.nu
        );
        // Uniaxial stress: no lateral stress in the window.
        assert!(l.window_stress[0][0].abs() < 0.01 * l.window_stress[1][1].abs());
        assert!(l.unbalanced <= spec().rest_tolerance);
    }
}

#[test]
fn the_first_bulk_bond_of_the_hexagonal_packing_fails_at_the_closed_form_stress() {
    let nb = 0.5;
    let law = ContactLaw::new(KN, KS, nb, 10.0 * nb, 50.0, 0.5).unwrap();
    let sample = hexagonal(LatticeAxis::RowsAlongY);
    let predicted = nb * e_closed() / (KN * 2.0 * R);
    let spec = LabSpec {
        strain_per_step: 3e-8,
        record_every: 20,
        max_strain: 1.3 * nb / (KN * 2.0 * R),
        ..spec()
    };
    let curve = direct_tension(&sample, &law, &spec).unwrap();
    let bulk = curve.first_window_softening.expect("a window bond softens");
    let (first, at) = curve.first_softening.expect("a bond softens");
    println!(
        "first bulk bond at σ_yy = {:.5} MPa (window), ε_yy = {:.4e}; closed form {predicted:.5} \
         MPa at ε = {:.4e}; the very first bond softened at {at:?} (grip stress {:.5}), at the \
         grip face",
        bulk.window_stress[1][1],
        bulk.strain[1][1],
        nb / (KN * 2.0 * R),
        first.grip()
    );
    assert!(
        (bulk.window_stress[1][1] / predicted - 1.0).abs() < 0.01,
        "σ_t = {} vs {predicted}",
        bulk.window_stress[1][1]
    );
}

#[test]
fn a_random_packing_has_a_positive_modulus_and_is_measured_at_rest() {
    let law = ContactLaw::new(KN, KS, 0.069, 0.69, 50.0, 0.0).unwrap();
    let cell = pack_cell(
        &CellSpec {
            count: 500,
            r_min: 0.3,
            r_max: 0.4,
            seed: 14,
            pressure: 10.0,
            tolerance: 0.05,
            density: RHO,
            max_steps: 1_000_000,
        },
        &law,
    )
    .unwrap();
    let sample = LabSample::packed(
        &cell,
        &RectangleSpec {
            width: 14.0,
            height: 28.0,
            gap_tolerance: 3e-4,
            min_contacts: 2,
            density: RHO,
            thickness: 1.0,
        },
    )
    .unwrap();
    // Rest at an unbalanced-force ratio of 1e-5 (the standard 1e-4 leaves the net force on a
    // grip uncertain by ~N × ratio × mean |F_c|, about 1 % of the traction with the genesis
    // prestress of these ~700 disks).
    let spec = LabSpec {
        rest_tolerance: 1e-5,
        ..LabSpec::standard(0.4)
    };
    let c = elastic_constants(&sample, &unbreakable(), &spec, -1e-4).unwrap();
    let (l, r) = (c.loaded, c.reference);
    let grips = l.grip_stress.map(|s| s - r.grip());
    println!(
        "random packing ({} disks): E = {:.1} MPa (window), {:.1} (grips), ν = {:.4}; Δσ_yy \
         grips {grips:?}; σ_yy grips {:.5}, Love {:.5} MPa; ratio {:.1e}; {} steps",
        sample.particles.len(),
        c.e,
        c.e_grip,
        c.nu,
        l.grip(),
        l.love_stress[1][1],
        l.unbalanced,
        l.step
    );
    assert!(c.e > 0.0 && c.e_grip > 0.0);
    assert!(
        (grips[0] / grips[1] - 1.0).abs() < 0.01,
        "top vs bottom {grips:?}"
    );
    // At rest Love's stress of the specimen is the grips' traction (both include the stress
    // locked in at genesis, which the free settling leaves self-equilibrated).
    assert!(
        (l.love_stress[1][1] / l.grip() - 1.0).abs() < 0.01,
        "Love {} vs grips {}",
        l.love_stress[1][1],
        l.grip()
    );
    // The law is homogeneous of degree one in (K_n, K_s) for unbreakable bonds: on the same
    // sample, K_n and K_s doubled (K_s/K_n fixed) double E and leave ν (the calibration's
    // "E ∝ K_n at a fixed K_s/K_n, ν set by K_s/K_n").
    let stiff = ContactLaw::new(2.0 * KN, 2.0 * KS, 1e9, 1e9, 100.0, 0.5).unwrap();
    let d = elastic_constants(&sample, &stiff, &spec, -1e-4).unwrap();
    println!("doubled K: E = {:.1} MPa, ν = {:.4}", d.e, d.nu);
    assert!(
        (d.e / (2.0 * c.e) - 1.0).abs() < 1e-3,
        "{} vs 2 × {}",
        d.e,
        c.e
    );
    assert!((d.nu - c.nu).abs() < 1e-3, "ν {} vs {}", d.nu, c.nu);
}

#[test]
fn bad_input_is_an_error_with_a_message() {
    let sample = hexagonal(LatticeAxis::RowsAlongX);
    let law = unbreakable();
    let bad = [
        LabSpec {
            grip_depth: 20.0,
            ..spec()
        },
        LabSpec {
            strain_per_step: 0.0,
            ..spec()
        },
        LabSpec {
            window: 1.5,
            ..spec()
        },
        LabSpec {
            damping: 1.0,
            ..spec()
        },
        LabSpec {
            grips: Grips::Clamped,
            post_peak_drop: 0.0,
            ..spec()
        },
    ];
    for s in bad {
        let e = direct_tension(&sample, &law, &s).unwrap_err();
        assert!(matches!(e, Error::Input(_)), "{e}");
        assert!(e.to_string().contains("bpm"), "{e}");
    }
    let e = elastic_constants(&sample, &law, &spec(), 0.0).unwrap_err();
    assert!(matches!(e, Error::Input(_)), "{e}");
    assert!(LabSample::hexagonal(1, 5, R, RHO, LatticeAxis::RowsAlongX).is_err());
}
