//! TEST GOAL
//!   The three-point bending test of a bonded particle beam (`fpz::bpm::beam_test`):
//!   1. statics: loaded, then held and damped to rest, the pin force equals the sum of the
//!      support reactions (a body force balance, independent of the dynamics), within the
//!      residual unbalanced force;
//!   2. energy: external work = stored + dissipated (bond softening, friction) + damping work
//!      + kinetic, through elastic loading and through bond breakage;
//!   3. a checkpoint written mid-run and read back resumes bit-identically;
//!   4. the CMOD servo follows the commanded ramp (each window of τ within 15 %, the mean over
//!      5 τ within 3 %: the PI law has no steady error on a ramp; measured, the rate swings by
//!      ±12 % with a period of about 4 τ, the beam's inertia lagging the servo). Past the peak it is measured
//!      by `examples/bpm_beam.rs` (docs/BPM.md, "Loading"): this small beam's first breakage
//!      at the notch is a burst, and a ductile law takes too many steps for a fast test;
//!   5. bad input is an error naming the parameter; a truncated checkpoint names its section.
//!
//! SETUP
//!   A 300-disk cell (radii 0.3–0.4 mm, p = 10 MPa, seed 14) filled into a 24 × 12 mm beam
//!   with a 2 × 3.44 mm notch (about 500 disks), span 20 mm, pin and supports of radius 2 mm,
//!   K_n = 1e4 MPa, K_s = 2.5e3 MPa, K_np = 50 MPa, μ = 0.5, α = 0.7, Δt = 0.5 Δt_crit.
//!
//! TOLERANCES
//!   Energy: the leapfrog's kinetic energy K_n = ½ m v_{n−½}·v_{n+½} with the trapezoidal
//!   work of the forces makes the ledger exact for linear springs, and the damping work
//!   Σ α|F_n| sign(v_{n−½}) v̄_n Δt telescopes to the same sum up to one half-step boundary
//!   term (docs/BPM.md, "Loading"); what remains is the geometric nonlinearity of the contacts
//!   (normals turning, O(Δx/r) per step of the work) and the kinks of the bond law at onset
//!   and breakage (O(Δu/δ) of the work of a step, once per bond event). Both are ≪ 10⁻³ of the
//!   work for these rates; 10⁻³ W is asserted (measured: a few 10⁻⁴, dominated by the first
//!   steps, where W is smallest).
//!   Statics at rest: |P − ΣR| ≤ B Σ_p |ΣF_p| (the net force on the particles is the body
//!   forces' sum) and, for a ratio of unbalanced force ≤ 1e-5, within 0.1 % of P.

use fpz::bpm::beam_test::{
    check_quasi_static, BeamState, BeamTest, BpmControl, LoadingSpec, QuasiStaticLimits,
};
use fpz::bpm::contact::ContactLaw;
use fpz::bpm::genesis::{pack_cell, CellSpec, PackedCell};
use fpz::bpm::specimen::{fill_beam, BeamSpec, Specimen};
use fpz::error::Error;
use std::sync::OnceLock;

const THICKNESS: f64 = 30.9;

fn cell() -> &'static PackedCell {
    static CELL: OnceLock<PackedCell> = OnceLock::new();
    CELL.get_or_init(|| {
        let spec = CellSpec {
            count: 300,
            r_min: 0.3,
            r_max: 0.4,
            seed: 14,
            pressure: 10.0,
            tolerance: 0.05,
            density: 2.65e-9,
            max_steps: 1_000_000,
        };
        let law = ContactLaw::new(1e4, 2.5e3, 0.069, 0.69, 50.0, 0.0).unwrap();
        pack_cell(&spec, &law).unwrap()
    })
}

fn specimen() -> Specimen {
    let spec = BeamSpec {
        length: 24.0,
        height: 12.0,
        notch_width: 2.0,
        notch_depth: 3.44,
        gap_tolerance: 1e-3 * 0.3,
        min_contacts: 2,
        density: 2.65e-9,
        thickness: THICKNESS,
    };
    fill_beam(cell(), &spec).unwrap()
}

/// The law with normal bond strength n_b (N/mm), s_b = 10 n_b.
fn law(nb: f64) -> ContactLaw {
    ContactLaw::new(1e4, 2.5e3, nb, 10.0 * nb, 50.0, 0.5).unwrap()
}

fn loading(control: BpmControl, rate: f64) -> LoadingSpec {
    LoadingSpec {
        span: 20.0,
        height: 12.0,
        notch_width: 2.0,
        notch_depth: 3.44,
        pin_radius: 2.0,
        support_radius: 2.0,
        body_stiffness: None,
        control,
        rate,
        elastic_rate_factor: 1.0,
        time_step_factor: 0.5,
        damping: 0.7,
        mass_scale: 1.0,
        skin: 0.03,
        servo_transits: 20.0,
        relax_tolerance: 1e-4,
        relax_steps: 100_000,
    }
}

#[test]
fn held_at_rest_the_pin_force_equals_the_support_reactions() {
    let mut test =
        BeamTest::new(specimen(), law(50.0), loading(BpmControl::PinVelocity, 1.0)).unwrap();
    let loaded = test.advance(8_000).unwrap();
    assert!(loaded.load > 0.0, "the pin loads the beam: {loaded:?}");
    test.set_rate(0.0).unwrap();
    let mut rest = test.advance(2_000).unwrap();
    // The ratio is mean |ΣF_p| / mean |F_c|; the genesis prestress makes mean |F_c| of the order
    // of the load, so the beam's net vertical force is ≤ N × ratio × mean |F_c| ≈ 5e-4 P at
    // 1e-6 for these ~500 disks: below the 1e-3 P asserted.
    for _ in 0..40 {
        if rest.unbalanced_force_ratio <= 1e-6 {
            break;
        }
        rest = test.advance(1_000).unwrap();
    }
    assert!(rest.unbalanced_force_ratio <= 1e-5, "not at rest: {rest:?}");
    let sum = rest.reactions[0] + rest.reactions[1];
    assert!(
        (rest.load - sum).abs() <= 1e-3 * rest.load,
        "pin {} N against reactions {sum} N",
        rest.load
    );
    assert!(rest.reactions.iter().all(|r| *r > 0.0), "{rest:?}");
    check_quasi_static(&rest, &QuasiStaticLimits::default()).unwrap();
    // The energy ledger through loading and holding.
    assert!(
        rest.energy_error().abs() <= 1e-4 * rest.external_work,
        "energy: W = {}, error {}",
        rest.external_work,
        rest.energy_error()
    );
}

/// Seated bodies (each free in x, moved each step by Δc_x = β F_x/(k N)): at rest on the
/// packed beam's ragged faces no body and not the anchor disk carries a horizontal force. A
/// frictionless body pressed against a disk off its axis takes an inclined force; with the
/// bodies held in x that horizontal part reached 0.8 P on packed beams (docs/BPM.md), so the
/// 1e-3 P asserted fails without the seating. The anchor's force is summed from its contacts'
/// force vectors and the bodies' forces on it, independently of the bodies' own forces.
#[test]
fn seated_bodies_and_the_anchor_carry_no_horizontal_force_at_rest() {
    let mut test =
        BeamTest::new(specimen(), law(50.0), loading(BpmControl::PinVelocity, 1.0)).unwrap();
    let start: Vec<f64> = test.bodies().iter().map(|b| b.centre[0]).collect();
    test.advance(8_000).unwrap();
    test.set_rate(0.0).unwrap();
    let mut rest = test.advance(2_000).unwrap();
    for _ in 0..40 {
        if rest.unbalanced_force_ratio <= 1e-6 {
            break;
        }
        rest = test.advance(1_000).unwrap();
    }
    assert!(rest.unbalanced_force_ratio <= 1e-5, "not at rest: {rest:?}");
    let p = rest.load;
    assert!(p > 0.0, "{rest:?}");
    for (k, f) in rest.body_horizontal.iter().enumerate() {
        assert!(f.abs() <= 1e-3 * p, "body {k}: F_x = {f} N at P = {p} N");
    }
    assert!(rest.horizontal_ratio() <= 1e-3, "{rest:?}");
    assert!(
        rest.anchor_force.abs() <= 1e-3 * p,
        "anchor: {} N at P = {p} N",
        rest.anchor_force
    );
    let sum = rest.reactions[0] + rest.reactions[1];
    assert!((p - sum).abs() <= 1e-3 * p, "pin {p} N against {sum} N");
    // The bodies did seat: at least one moved off its starting x.
    let moved = test
        .bodies()
        .iter()
        .zip(&start)
        .map(|(b, x)| (b.centre[0] - x).abs())
        .fold(0.0f64, f64::max);
    assert!(moved > 0.0, "no body moved");
    assert!(
        rest.energy_error().abs() <= 1e-4 * rest.external_work,
        "energy: W = {}, error {}",
        rest.external_work,
        rest.energy_error()
    );
}

#[test]
fn the_energy_balances_through_bond_breakage() {
    let mut spec = loading(BpmControl::PinVelocity, 20.0);
    spec.damping = 0.3;
    let mut test = BeamTest::new(specimen(), law(0.5), spec).unwrap();
    let mut state = test.advance(1_000).unwrap();
    while state.bonds_broken == [0, 0] && state.step < 40_000 {
        state = test.advance(1_000).unwrap();
    }
    let state = test.advance(3_000).unwrap();
    let broken = state.bonds_broken[0] + state.bonds_broken[1];
    assert!(broken > 0, "no bond broke: {state:?}");
    assert!(state.dissipated_softening > 0.0);
    let breakages = test.take_breakages();
    assert_eq!(breakages.len(), broken, "one record per broken bond");
    assert!(test.take_breakages().is_empty(), "taken once");
    assert!(
        state.energy_error().abs() <= 1e-3 * state.external_work,
        "energy: W = {}, error {} ({state:?})",
        state.external_work,
        state.energy_error()
    );
}

#[test]
fn a_checkpoint_resumes_bit_identically() {
    let mut spec = loading(BpmControl::Cmod, 0.5);
    spec.servo_transits = 1.0;
    let mut first = BeamTest::new(specimen(), law(0.5), spec).unwrap();
    first.advance(1_500).unwrap();
    let mut bytes = Vec::new();
    first.write_checkpoint(&mut bytes).unwrap();
    let mut resumed = BeamTest::read_checkpoint(&mut bytes.as_slice()).unwrap();
    let a = first.advance(2_500).unwrap();
    let b = resumed.advance(2_500).unwrap();
    assert_eq!(a, b);
    assert_eq!(first.particles(), resumed.particles());
    assert_eq!(first.contacts(), resumed.contacts());
    assert_eq!(first.contact_forces(), resumed.contact_forces());
    assert_eq!(first.take_breakages(), resumed.take_breakages());
    // A truncated checkpoint is an input error naming its section.
    let cut = &bytes[..bytes.len() / 2];
    match BeamTest::read_checkpoint(&mut &cut[..]) {
        Err(Error::Input(msg)) => assert!(msg.contains("section"), "{msg}"),
        other => panic!("expected an input error, got {:?}", other.map(|_| ())),
    }
}

#[test]
fn the_cmod_servo_follows_the_commanded_ramp() {
    let rate = 5.0;
    let mut test = BeamTest::new(specimen(), law(50.0), loading(BpmControl::Cmod, rate)).unwrap();
    let tau = (test.servo_time() / test.time_step()).round() as usize;
    // The open-loop phase (2τ) and 8τ of settling (the critically damped loop's error decays
    // as (1 + t/τ) e^(−t/τ): 3e-3 of its start after 8τ), then 5 windows of τ.
    test.advance(10 * tau).unwrap();
    let mut states = vec![test.advance(1).unwrap()];
    for _ in 0..5 {
        states.push(test.advance(tau).unwrap());
    }
    let rate_between = |a: &BeamState, b: &BeamState| (b.cmod - a.cmod) / (b.time - a.time);
    for w in states.windows(2) {
        let measured = rate_between(&w[0], &w[1]);
        assert!(
            (measured - rate).abs() <= 0.15 * rate,
            "CMOD rate {measured} mm/s against {rate} mm/s at step {}",
            w[1].step
        );
    }
    let whole = rate_between(&states[0], &states[5]);
    assert!(
        (whole - rate).abs() <= 0.02 * rate,
        "mean CMOD rate {whole} mm/s"
    );
    assert!(
        states[5].load > states[0].load,
        "the load grows: {states:?}"
    );
}

#[test]
fn bad_loading_input_is_an_error_naming_the_parameter() {
    for (name, edit) in [
        (
            "span",
            Box::new(|s: &mut LoadingSpec| s.span = -1.0) as Box<dyn Fn(&mut LoadingSpec)>,
        ),
        ("rate", Box::new(|s: &mut LoadingSpec| s.rate = f64::NAN)),
        (
            "time_step_factor",
            Box::new(|s: &mut LoadingSpec| s.time_step_factor = 1.5),
        ),
        (
            "mass_scale",
            Box::new(|s: &mut LoadingSpec| s.mass_scale = 0.5),
        ),
    ] {
        let mut spec = loading(BpmControl::PinVelocity, 1.0);
        edit(&mut spec);
        match BeamTest::new(specimen(), law(1.0), spec) {
            Err(Error::Input(msg)) => assert!(msg.contains(name), "{name}: {msg}"),
            other => panic!(
                "{name}: expected an input error, got {:?}",
                other.map(|_| ())
            ),
        }
    }
}
