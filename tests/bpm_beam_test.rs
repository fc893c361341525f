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
//!   5. bad input is an error naming the parameter; a truncated checkpoint names its section;
//!   6. the rate schedule (`fpz::bpm::schedule`): each trigger (load, the bonds' dissipation
//!      share, the load–pin tangent over a window) latches at the step its definition predicts
//!      from the states of a run at the fast rate alone (the scheduled run is the same
//!      arithmetic up to its switch), the next pin move is at the nominal rate and stays so; a
//!      checkpoint written mid-window before the switch resumes bit-identically across it; a
//!      bad schedule is an error naming its parameter.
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
use fpz::bpm::schedule::{FastStage, PostPeakStage, RateSchedule, Stage, SwitchTrigger};
use fpz::error::Error;

mod common;

use common::small_beam::{law, loading, specimen};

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

/// The spec with a fast stage at `fast` mm/s until `trigger`, then `rate`.
fn scheduled(control: BpmControl, fast: f64, rate: f64, trigger: SwitchTrigger) -> LoadingSpec {
    let mut spec = loading(control, rate);
    spec.servo_transits = 1.0;
    spec.schedule = RateSchedule {
        fast: Some(FastStage {
            rate: fast,
            trigger,
        }),
        post_peak: None,
    };
    spec
}

/// The first step whose state fires `trigger` by its definition (module doc of
/// `fpz::bpm::schedule`), from the states of every step of a run at the fast rate under pin
/// control (the windows of the tangent start at step 1 and are `window` steps long).
fn predicted_switch(states: &[BeamState], trigger: SwitchTrigger, window: u64) -> Option<u64> {
    match trigger {
        SwitchTrigger::Load(p) => states.iter().find(|s| s.load >= p).map(|s| s.step),
        SwitchTrigger::Dissipation(f) => states
            .iter()
            .find(|s| s.external_work > 0.0 && s.dissipated_softening >= f * s.external_work)
            .map(|s| s.step),
        SwitchTrigger::Tangent(_) | SwitchTrigger::DissipationShare(_) => {
            let mut start = &states[0];
            let mut k0 = None;
            for s in &states[1..] {
                if s.step < start.step + window {
                    continue;
                }
                let k = (s.load - start.load) / (s.pin_displacement - start.pin_displacement);
                let share = (s.dissipated_softening - start.dissipated_softening)
                    / (s.external_work - start.external_work);
                start = s;
                let k0 = *k0.get_or_insert(k);
                let fire = match trigger {
                    SwitchTrigger::Tangent(f) => k < f * k0,
                    SwitchTrigger::DissipationShare(f) => share >= f,
                    _ => unreachable!(),
                };
                if fire {
                    return Some(s.step);
                }
            }
            None
        }
    }
}

#[test]
fn each_switch_latches_at_the_step_its_trigger_predicts() {
    let (fast, slow, n) = (20.0, 5.0, 4_000usize);
    // The reference: the fast rate throughout; the scheduled runs are the same arithmetic up
    // to their switch.
    let mut reference = BeamTest::new(
        specimen(),
        law(0.5),
        scheduled(
            BpmControl::PinVelocity,
            fast,
            fast,
            SwitchTrigger::Load(1e30),
        ),
    )
    .unwrap();
    let window = reference.tangent_window();
    let states: Vec<BeamState> = (0..n).map(|_| reference.advance(1).unwrap()).collect();
    let last = states[n - 1];
    assert!(last.dissipated_softening > 0.0, "{last:?}");
    // Thresholds met halfway through the reference (or, for the tangent, by its lowest window).
    let mut lowest_ratio = f64::INFINITY;
    {
        let mut start = &states[0];
        let mut k0 = None;
        for s in &states[1..] {
            if s.step >= start.step + window {
                let k = (s.load - start.load) / (s.pin_displacement - start.pin_displacement);
                start = s;
                let k0 = *k0.get_or_insert(k);
                // A ratio the trigger accepts (0 < f < 1).
                if k != k0 && k / k0 > 0.0 && k / k0 < 1.0 {
                    lowest_ratio = lowest_ratio.min(k / k0);
                }
            }
        }
    }
    for trigger in [
        SwitchTrigger::Load(0.5 * last.load),
        SwitchTrigger::Dissipation(0.5 * last.dissipated_softening / last.external_work),
        SwitchTrigger::Tangent(lowest_ratio + 1e-9),
    ] {
        let at = predicted_switch(&states, trigger, window)
            .unwrap_or_else(|| panic!("{trigger:?} fires in the reference"));
        let mut test = BeamTest::new(
            specimen(),
            law(0.5),
            scheduled(BpmControl::PinVelocity, fast, slow, trigger),
        )
        .unwrap();
        let before = test.advance(at as usize - 1).unwrap();
        assert_eq!(
            before,
            states[at as usize - 2],
            "{trigger:?}: the fast stage"
        );
        assert_eq!(test.schedule_state().stage, Stage::Fast, "{trigger:?}");
        assert_eq!(test.rate(), fast);
        let switched = test.advance(1).unwrap();
        assert_eq!(test.schedule_state().switched[0], Some(at), "{trigger:?}");
        assert_eq!(test.schedule_state().stage, Stage::Nominal);
        assert_eq!(
            switched.pin_velocity, slow,
            "{trigger:?}: the pin's next move"
        );
        // Latched: the nominal rate stays whatever the state does next.
        test.advance(500).unwrap();
        assert_eq!(test.rate(), slow);
        assert_eq!(test.schedule_state().switched[0], Some(at));
    }
}

#[test]
fn a_checkpoint_resumes_bit_identically_across_the_switch() {
    let trigger = SwitchTrigger::Tangent(0.9);
    let spec = scheduled(BpmControl::Cmod, 2.0, 0.5, trigger);
    let mut whole = BeamTest::new(specimen(), law(0.5), spec.clone()).unwrap();
    let mut first = whole.clone();
    whole.advance(6_000).unwrap();
    let at = whole.schedule_state().switched[0].expect("the switch within 6 000 steps");
    // The checkpoint mid-window before the switch.
    let cut = (at as usize - whole.tangent_window() as usize / 2).max(1);
    first.advance(cut).unwrap();
    let mut bytes = Vec::new();
    first.write_checkpoint(&mut bytes).unwrap();
    let mut resumed = BeamTest::read_checkpoint(&mut bytes.as_slice()).unwrap();
    assert_eq!(resumed.schedule_state().stage, Stage::Fast);
    let b = resumed.advance(6_000 - cut).unwrap();
    assert_eq!(*whole.state(), b);
    assert_eq!(whole.schedule_state(), resumed.schedule_state());
    assert_eq!(whole.particles(), resumed.particles());
    assert_eq!(resumed.rate(), 0.5);
}

#[test]
fn a_bad_schedule_is_an_error_naming_the_parameter() {
    let fast = |rate: f64, trigger: SwitchTrigger| RateSchedule {
        fast: Some(FastStage { rate, trigger }),
        post_peak: None,
    };
    for (name, schedule) in [
        ("fast_rate", fast(0.5, SwitchTrigger::Load(10.0))),
        ("switch_tangent", fast(4.0, SwitchTrigger::Tangent(1.5))),
        (
            "switch_dissipation",
            fast(4.0, SwitchTrigger::Dissipation(0.0)),
        ),
        ("switch_load", fast(4.0, SwitchTrigger::Load(f64::NAN))),
        (
            "post_peak_fraction",
            RateSchedule {
                fast: None,
                post_peak: Some(PostPeakStage {
                    rate: 4.0,
                    fraction: 1.0,
                }),
            },
        ),
    ] {
        let mut spec = loading(BpmControl::Cmod, 1.0);
        spec.schedule = schedule;
        match BeamTest::new(specimen(), law(1.0), spec) {
            Err(Error::Input(msg)) => assert!(msg.contains(name), "{name}: {msg}"),
            other => panic!(
                "{name}: expected an input error, got {:?}",
                other.map(|_| ())
            ),
        }
    }
}
