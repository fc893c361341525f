//! TEST GOAL
//!   The implicit quasi-static step of the beam test (`fpz::bpm::static_step`,
//!   `fpz::bpm::static_lattice`):
//!   1. the lattice's tangent K is the derivative of its f_int (central differences), with
//!      bonds in compression, elastic tension, softening and unloading, with the bodies'
//!      exact contact and with their vertical one (`supports`, "Vertical contact");
//!   2. the static equilibrium at a pin travel is the one the explicit dynamics comes to rest
//!      at (the same beam, loaded by the pin and damped to rest): the same load;
//!   3. through the peak under CMOD control, every converged increment is in equilibrium (pin
//!      force = Σ support reactions, no horizontal force on the bodies), the CMOD is the
//!      commanded one, and the energy balances (W = U + D), with the bodies' exact contact
//!      and with their vertical one, and the two peaks agree;
//!   4. a settling by explicit dynamics with the bodies held (the static step's way across a
//!      disk that snaps through) comes to rest at the static equilibrium of the same pin
//!      travel, pushed down or up, and its ledger balances with the damping's work;
//!   5. bad settings are an input error naming the setting;
//!   6. a seated body touches a disk where it is seated: a roller whose beam is lifted until
//!      its deepest contact overlaps 1e-9 mm is seated on a disk or refused, never put where
//!      it touches nothing.
//!
//! SETUP
//!   The small bonded beam of `tests/common/small_beam.rs` (about 500 disks).
//!
//! TOLERANCES
//!   1: relative error of the directional derivative ≤ 1e-6, with h = 1e-4 δ_0 (2e-8 mm): the
//!      bond law is piecewise linear, so away from its kinks the central difference is exact
//!      up to rounding, and the body contacts' curvature makes an O(h²) error far below it;
//!      the rounding of an overlap R + r − |x − c| (≈ 1e-15 × 5 mm) over 2h is ≈ 1e-7 of a
//!      contact force (with h = 1e-6 δ_0 it was 5e-7).
//!   2: the explicit rest state has an unbalanced-force ratio ≤ 1e-6, the static one ≤ 1e-8;
//!      the explicit step holds the rotation of the disks a body touches (the static one does
//!      not) and seats its bodies to ≈ 1e-5 P: agreement within 0.2 % of P is asserted.
//!   3: equilibrium at the tolerance 1e-8 (the mean unbalanced force of a disk over the mean
//!      contact force) bounds the net force on the beam by B N 1e-8 F̄ ≈ 1.5e-4 N here:
//!      |P − ΣR| and each body's F_x ≤ 1e-4 max(P, 1 N) (the bodies are seated exactly). The CMOD is a linear function
//!      of the increment, held exactly by the bordered system: ≤ 1e-9 mm. W is the trapezoid of
//!      P over the pin's travel, U and D are exact: the trapezoid's error, with increments of
//!      ≈ 1 % of the peak's CMOD, is asserted ≤ 1 % of W. The vertical contact drops
//!      the horizontal pushes of the seats' inclined normals: at the pin, whose two contacts
//!      (|n_x/n_y| = 0.14 here) each push their half of the beam aside by (P/2) n_x/n_y at the
//!      top face, a wedge that opens the notch. Its moment about the ligament's middle, over
//!      the load's P S/4, is (n_x/n_y)(H − a₀)/S = 0.061: the exact contact's peak is the
//!      lower, by at most that; measured +4.4 %.

mod common;

use common::directional::directional;
use common::small_beam::{law, loading, specimen, static_settings as settings};
use fpz::bpm::beam_test::{BeamTest, BpmControl};
use fpz::bpm::settling::Settling;
use fpz::bpm::static_lattice::{BodyDof, Matrix, StaticLattice, TestParts, BEAM_BODY_DOFS, FIXED};
use fpz::bpm::static_step::{StaticSettings, StaticSolver};
use fpz::bpm::supports::{BodyContact, Cylinder, VERTICAL_MARGIN};
use fpz::error::Error;

#[test]
fn the_lattice_tangent_is_the_derivative_of_the_internal_force() {
    let test = BeamTest::new(specimen(), law(2.0), loading(BpmControl::Cmod, 1.0)).unwrap();
    let free = [
        [BodyDof::Free, BodyDof::Held],
        [BodyDof::Free, BodyDof::Held],
        [BodyDof::Free, BodyDof::Free],
    ];
    tangent_matches_differences(&test, test.bodies(), free);
    // The bodies' vertical contact (`supports`, "Vertical contact"): c_x is no unknown.
    let mut vertical = test.bodies().clone();
    let margin = VERTICAL_MARGIN * test.particles().max_radius();
    for body in &mut vertical {
        body.freeze_vertical(test.particles(), margin);
    }
    let held_x = free.map(|[_, y]| [BodyDof::Held, y]);
    tangent_matches_differences(&test, &vertical, held_x);
}

/// K v against the central difference of f_int along v, with `bodies` and their unknowns
/// `dofs`.
fn tangent_matches_differences(test: &BeamTest, bodies: &[Cylinder; 3], dofs: [[BodyDof; 2]; 3]) {
    let lattice = StaticLattice::new(test.particles(), test.contacts(), bodies, dofs, &[], None);
    let frame = lattice.frame(test.particles(), test.contacts(), bodies);
    // An increment that bends the beam (u_y ∝ x², u_x ∝ x (y − H/2)) by openings of a few δ_0,
    // plus a deterministic scatter of ±0.3 δ_0 per dof.
    let delta0 = test.law().softening_onset();
    let mut delta = vec![0.0; lattice.n];
    let mut v = vec![0.0; lattice.n];
    for (p, x) in test.particles().x.iter().enumerate() {
        for k in 0..3 {
            let e = lattice.eq[3 * p + k];
            if e == FIXED {
                continue;
            }
            let scatter = 0.3 * delta0 * (((p * 3 + k) as f64 * 0.618_034).fract() - 0.5);
            let smooth = match k {
                0 => 0.5 * delta0 * x[0] * (x[1] - 6.0),
                1 => -0.05 * delta0 * x[0] * x[0],
                _ => 0.0,
            };
            delta[e] = smooth + scatter;
            v[e] = ((p * 7 + k) as f64 * 0.414_214).fract() - 0.5;
        }
    }
    // The pin pressed 2 δ_0 into the beam: its contacts are in the comparison too.
    delta[lattice.body_eq[2][1]] = -2.0 * delta0;
    let parts = TestParts {
        particles: test.particles(),
        contacts: test.contacts(),
        law: test.law(),
        bodies,
        foundation: None,
    };
    let eval = |d: &[f64]| lattice.evaluate(&frame, &parts, d, Matrix::Tangent);
    let h = 1e-4 * delta0;
    let d = directional(&lattice, eval, &delta, &v, h);
    let at = &d.at;
    let (mut tension, mut softening, mut compression) = (0, 0, 0);
    for r in &at.responses {
        let h = r.history;
        if h.bonded && h.kappa > delta0 {
            softening += 1;
        } else if r.normal > 0.0 {
            tension += 1;
        } else if r.normal < 0.0 {
            compression += 1;
        }
    }
    assert!(
        tension > 50 && softening > 20 && compression > 50,
        "the increment reaches every branch: {tension} in tension, {softening} softening, \
         {compression} in compression"
    );
    // A body pair within NEAR_GAP of touching is in K but not in f_int (by design: a body
    // resting with zero overlap has stiffness in the first iteration): its disk and the
    // bodies are left out of the comparison, which then covers the body contacts too.
    let mut excluded: Vec<usize> = lattice.body_eq.iter().flatten().copied().collect();
    for (&(_, p), overlap) in lattice.body_pairs.iter().zip(&at.body_overlaps) {
        if *overlap <= 0.0 {
            excluded.extend((0..3).map(|k| lattice.eq[3 * p + k]));
        }
    }
    let (mut err, mut norm) = (0.0f64, 0.0f64);
    for e in (0..lattice.n).filter(|e| !excluded.contains(e)) {
        err = err.max((d.difference(e, h) - d.kv[e]).abs());
        norm = norm.max(d.kv[e].abs());
    }
    let touching = at.body_forces.iter().filter(|f| **f > 0.0).count();
    eprintln!(
        "tangent (vertical: {}): ‖K v − FD‖∞ = {err:e}, ‖K v‖∞ = {norm:e}, {touching} body \
         contacts",
        bodies[0].contact_heights().is_some()
    );
    assert!(
        touching >= 3,
        "the bodies press the beam: {touching} contacts"
    );
    assert!(
        err <= 1e-6 * norm,
        "‖K v − FD‖∞ = {err:e}, ‖K v‖∞ = {norm:e}"
    );
}

#[test]
fn the_static_equilibrium_is_where_the_explicit_dynamics_comes_to_rest() {
    let start =
        BeamTest::new(specimen(), law(50.0), loading(BpmControl::PinVelocity, 1.0)).unwrap();
    let mut explicit = start.clone();
    explicit.advance(8_000).unwrap();
    explicit.set_rate(0.0).unwrap();
    let mut rest = explicit.advance(2_000).unwrap();
    for _ in 0..40 {
        if rest.unbalanced_force_ratio <= 1e-6 {
            break;
        }
        rest = explicit.advance(1_000).unwrap();
    }
    assert!(rest.unbalanced_force_ratio <= 1e-6, "not at rest: {rest:?}");
    let mut implicit = start;
    let travel = rest.pin_displacement;
    let mut solver = StaticSolver::new(settings(travel / 4.0), 1).unwrap();
    let mut state = implicit.advance_static(&mut solver).unwrap();
    while state.pin_displacement < travel * (1.0 - 1e-12) {
        solver.next_step = solver.next_step.min(travel - state.pin_displacement);
        state = implicit.advance_static(&mut solver).unwrap();
    }
    assert!(
        (state.pin_displacement - travel).abs() <= 1e-12,
        "{state:?}"
    );
    eprintln!(
        "static {} N, explicit {} N; CMOD {} / {} mm",
        state.load, rest.load, state.cmod, rest.cmod
    );
    assert!(
        (state.load - rest.load).abs() <= 2e-3 * rest.load,
        "static {} N against explicit at rest {} N",
        state.load,
        rest.load
    );
    assert!(
        (state.cmod - rest.cmod).abs() <= 2e-3 * rest.cmod,
        "{state:?} {rest:?}"
    );
}

#[test]
fn a_settling_with_the_bodies_held_rests_at_the_static_equilibrium_and_keeps_the_ledger() {
    // Both beams: static increments of the pin to a travel T. Then one moves the pin by e and
    // settles by explicit dynamics (`settle`, the static step's way across a snap-through),
    // the other takes the static increment e: the same equilibrium, reached two ways.
    let start =
        BeamTest::new(specimen(), law(50.0), loading(BpmControl::PinVelocity, 1.0)).unwrap();
    let step = 2e-4;
    let mut settled = start.clone();
    let mut solver = StaticSolver::new(settings(step), 1).unwrap();
    let mut two = None;
    for k in 0..3 {
        let state = settled.advance_static(&mut solver).unwrap();
        if k == 1 {
            two = Some(state);
        }
    }
    let two = two.unwrap();
    // Up as well (the push of a path that snaps back): from the third increment's travel back
    // to the second's, where the elastic beam (no bond softens at n_b = 50 N/mm) carries the
    // load it carried there.
    let mut lifted = settled.clone();
    let back = two.pin_displacement - settled.state().pin_displacement;
    lifted
        .settle(Settling::PinTravel(back), 1e-7, 2_000, 400_000)
        .unwrap();
    let up = *lifted.state();
    assert!(back < 0.0 && (up.pin_displacement - two.pin_displacement).abs() <= 1e-10);
    assert!(
        (up.load - two.load).abs() <= 2e-3 * two.load,
        "lifted: {} N against {} N",
        up.load,
        two.load
    );
    let mut reference = settled.clone();
    let before = *settled.state();
    let steps = settled
        .settle(Settling::PinTravel(step), 1e-7, 2_000, 400_000)
        .unwrap();
    let rest = *settled.state();
    let mut once = StaticSolver::new(settings(step), 1).unwrap();
    let target = reference.advance_static(&mut once).unwrap();
    eprintln!(
        "settled in {steps} steps: {} N (ratio {:.1e}), static {} N; damping {:.3e} of W",
        rest.load,
        rest.unbalanced_force_ratio,
        target.load,
        rest.damping_work / rest.external_work
    );
    assert!(rest.unbalanced_force_ratio <= 1e-7, "{rest:?}");
    assert!(
        (rest.pin_displacement - target.pin_displacement).abs() <= 1e-10,
        "{} {}",
        rest.pin_displacement,
        target.pin_displacement
    );
    // The explicit rest against the static equilibrium, as in the test above.
    assert!(
        (rest.load - target.load).abs() <= 2e-3 * target.load,
        "settled {} N against static {} N",
        rest.load,
        target.load
    );
    let sum = rest.reactions[0] + rest.reactions[1];
    assert!((rest.load - sum).abs() <= 1e-3 * rest.load, "{rest:?}");
    // W = U + D + the damping's work over the settling (the error of the static increments
    // before it, their trapezoid over the pin's first contact, is carried along unchanged).
    assert!(rest.damping_work > 0.0);
    let added = rest.external_work - before.external_work;
    let error = rest.energy_error() - before.energy_error();
    assert!(
        error.abs() <= 1e-3 * added,
        "ΔW = {added}, its error {error}: {rest:?}"
    );
    // The static step goes on from the settled state.
    let next = settled.advance_static(&mut solver).unwrap();
    assert!(next.pin_displacement > rest.pin_displacement, "{next:?}");
    assert!(
        next.energy_error().abs() <= 1e-2 * next.external_work,
        "{next:?}"
    );
}

#[test]
fn a_settling_of_the_damaged_zone_moves_only_the_zone_and_keeps_the_ledger() {
    // Static increments until bonds soften; then one increment to a loose tolerance, whose
    // disks are out of balance everywhere. Settling its damaged zone (`Settling::DamagedZone`,
    // the static step's way across a snap where the path snaps back): the pin and every disk
    // outside the zone stay where they are, the zone comes to rest, and with no work done
    // W − U − D − damping is unchanged.
    // n_b = 5 N/mm: δ_0 = n_b/K_n above the genesis gap tolerance, so that no bond is past it
    // at rest.
    let mut test = BeamTest::new(specimen(), law(5.0), loading(BpmControl::Cmod, 1.0)).unwrap();
    let mut solver = StaticSolver::new(settings(2e-4), 1).unwrap();
    while test.state().bonds_softening < 20 {
        test.advance_static(&mut solver).unwrap();
    }
    let loose = StaticSettings {
        tolerance: 1e-4,
        ..settings(2e-4)
    };
    test.advance_static(&mut StaticSolver::new(loose, 1).unwrap())
        .unwrap();
    let before = *test.state();
    let (x0, pin0) = (test.particles().x.clone(), test.bodies()[2].centre);
    let fixed0 = test.particles().fixed.clone();
    let steps = (test.settle(Settling::DamagedZone, 1e-9, 2_000, 400_000)).unwrap();
    let rest = *test.state();
    let x1 = &test.particles().x;
    let moved = (0..x0.len()).filter(|&p| x1[p] != x0[p]).count();
    eprintln!(
        "{steps} steps, {moved} of {} disks moved; ratio {:.1e} → {:.1e}; damping {:.3e}, \
         energy error {:.3e} → {:.3e} N·mm",
        x0.len(),
        before.unbalanced_force_ratio,
        rest.unbalanced_force_ratio,
        rest.damping_work - before.damping_work,
        before.energy_error(),
        rest.energy_error()
    );
    assert!(moved > 0 && moved < x0.len(), "{moved} of {}", x0.len());
    assert_eq!(test.bodies()[2].centre[1], pin0[1], "the pin is held");
    // The bodies seat in x as the disks under them move (work of their F_x ≈ 0).
    let work = rest.external_work - before.external_work;
    assert!(work.abs() <= 1e-6 * before.external_work, "ΔW = {work:e}");
    assert_eq!(test.particles().fixed, fixed0, "the zone's hold is let go");
    assert!(rest.damping_work > before.damping_work);
    // U of the static state is the linearized lattice's, U after the settling the exact
    // kinematics' (measured: 2e-5 W apart at these states).
    assert!(
        (rest.energy_error() - before.energy_error()).abs() <= 1e-4 * before.external_work,
        "{before:?} {rest:?}"
    );
    // The static step goes on from the settled state, held no more.
    let next = test.advance_static(&mut solver).unwrap();
    assert!(
        next.cmod > rest.cmod && next.unbalanced_force_ratio <= 1e-8,
        "{next:?}"
    );
}

/// The small beam under CMOD control through the peak to half of it, with the bodies'
/// `contact`: every increment in equilibrium, the CMOD the commanded one, the energy
/// balanced (TOLERANCES 3); the peak (N).
fn through_the_peak(contact: BodyContact) -> f64 {
    let mut test = BeamTest::new(specimen(), law(0.5), loading(BpmControl::Cmod, 1.0)).unwrap();
    let mut solver = StaticSolver::new(
        StaticSettings {
            body_contact: contact,
            ..settings(2e-4)
        },
        1,
    )
    .unwrap();
    let (mut peak, mut commanded, mut broke_after_peak) = (0.0f64, 0.0, false);
    let mut states = Vec::new();
    for _ in 0..400 {
        let before = test.state().cmod;
        let state = match test.advance_static(&mut solver) {
            Ok(state) => state,
            Err(e) => panic!("{contact:?}: increment {}: {e}", states.len()),
        };
        commanded += state.cmod - before;
        let sum = state.reactions[0] + state.reactions[1];
        assert!(
            (state.load - sum).abs() <= 1e-4 * state.load.abs().max(1.0),
            "increment {}: pin {} N, reactions {sum} N",
            state.step,
            state.load
        );
        for f in state.body_horizontal {
            assert!(f.abs() <= 1e-4 * state.load.abs().max(1.0), "{state:?}");
        }
        if state.load > peak {
            peak = state.load;
        } else if state.bonds_broken[0] + state.bonds_broken[1] > 0 {
            broke_after_peak = true;
        }
        states.push(state);
        if broke_after_peak && state.load < 0.5 * peak {
            break;
        }
    }
    assert_eq!(
        test.has_vertical_contact(),
        contact == BodyContact::Vertical,
        "the bodies' contact is frozen as asked"
    );
    let last = states.last().unwrap();
    assert!(
        last.load < 0.5 * peak,
        "the load falls past the peak: {last:?}"
    );
    assert!((last.cmod - commanded).abs() <= 1e-9, "{last:?}");
    assert!(
        last.energy_error().abs() <= 1e-2 * last.external_work,
        "W = {} N·mm, error {}",
        last.external_work,
        last.energy_error()
    );
    assert!(
        last.dissipated_softening > 0.0,
        "the bonds dissipate: {last:?}"
    );
    eprintln!(
        "{contact:?}: peak {peak:.3} N, {} increments, stats {:?}, last {last:?}",
        states.len(),
        solver.stats
    );
    peak
}

/// With the bodies' vertical contact too; and the two peaks agree (TOLERANCES 3).
#[test]
fn through_the_peak_every_increment_is_in_equilibrium_and_the_energy_balances() {
    let exact = through_the_peak(BodyContact::Exact);
    let vertical = through_the_peak(BodyContact::Vertical);
    // The wedge of the pin's seat (TOLERANCES 3): its largest |n_x| at the start.
    let test = BeamTest::new(specimen(), law(0.5), loading(BpmControl::Cmod, 1.0)).unwrap();
    let (particles, pin) = (test.particles(), &test.bodies()[2]);
    let n_x = (pin.candidates().iter())
        .filter(|&&p| pin.gap_to(particles, p) <= 1e-9)
        .map(|&p| {
            let d = [
                particles.x[p][0] - pin.centre[0],
                particles.x[p][1] - pin.centre[1],
            ];
            (d[0] / d[1]).abs()
        })
        .fold(0.0f64, f64::max);
    let spec = test.spec();
    let bound = n_x * (spec.height - spec.notch_depth) / spec.span;
    let change = (vertical - exact) / exact;
    eprintln!("peaks: exact {exact} N, vertical {vertical} N, +{change:.4} (bound {bound:.4})");
    assert!(
        change > 0.0 && change <= bound,
        "peak with the vertical contact {vertical} N, with the exact one {exact} N: +{change} \
         against (0, {bound}]"
    );
}

#[test]
fn bad_static_settings_are_an_input_error_naming_the_setting() {
    for (mutate, name) in [
        (
            Box::new(|s: &mut StaticSettings| s.step = 0.0) as Box<dyn Fn(&mut StaticSettings)>,
            "step",
        ),
        (
            Box::new(|s: &mut StaticSettings| s.min_step = 2.0 * s.step),
            "min_step",
        ),
        (
            Box::new(|s: &mut StaticSettings| s.tolerance = f64::NAN),
            "tolerance",
        ),
        (
            Box::new(|s: &mut StaticSettings| s.max_iterations = 0),
            "max_iterations",
        ),
    ] {
        let mut s = settings(1e-3);
        mutate(&mut s);
        match StaticSolver::new(s, 1) {
            Err(Error::Input(m)) => assert!(m.contains(name), "{name}: {m}"),
            Err(e) => panic!("{name}: not an input error: {e}"),
            Ok(_) => panic!("{name}: accepted"),
        }
    }
}

#[test]
fn a_seated_body_touches_a_disk_or_finds_no_seat() {
    let test = BeamTest::new(specimen(), law(2.0), loading(BpmControl::Cmod, 1.0)).unwrap();
    let (particles, bodies) = (test.particles(), test.bodies());
    let lattice = StaticLattice::new(
        particles,
        test.contacts(),
        bodies,
        BEAM_BODY_DOFS,
        &[],
        None,
    );
    let frame = lattice.frame(particles, test.contacts(), bodies);
    let parts = TestParts {
        particles,
        contacts: test.contacts(),
        law: test.law(),
        bodies,
        foundation: None,
    };
    let roller = lattice.body_eq[1][0];
    // The right roller's overlaps, by candidate disk, at the increment `delta`.
    let overlaps = |delta: &[f64]| {
        let e = lattice.evaluate(&frame, &parts, delta, Matrix::SymmetricTangent);
        (lattice.body_pairs.iter().zip(e.body_overlaps))
            .filter(|((b, _), _)| *b == 1)
            .map(|(&(_, p), o)| (p, o))
            .collect::<Vec<(usize, f64)>>()
    };
    // The roller moved under a disk A, the candidate that overlaps it most there, 1e-5 mm to
    // either side of A's lowest point; the beam lifted until A overlaps it by 1e-9 mm and no
    // other disk touches it. A's contact then opens within √(2 (R + r) 1e-9) ≈ 7e-5 mm of
    // that place either way, well inside the seat's first scan step (r̄/50 ≈ 7e-3 mm), and no
    // other disk is within reach: the roller is on the very top of A, h(c_x) = δ n_x ≈ 4e-15.
    // (The seat once took the first scan step's h = 0, where the roller touches nothing, for
    // a sign change, and put the roller at the edge of A's contact: measured, overlap 0.)
    let mut delta = vec![0.0; lattice.n];
    let (mut best, mut a, mut lift) = (f64::MIN, usize::MAX, 0.0);
    for (p, _) in overlaps(&delta) {
        delta[roller] = particles.x[p][0] - bodies[1].centre[0];
        let here = overlaps(&delta);
        let own = here.iter().find(|(q, _)| *q == p).unwrap().1;
        let others = here
            .iter()
            .filter(|(q, _)| *q != p)
            .fold(f64::MIN, |m, o| m.max(o.1));
        if own - others > best {
            (best, a, lift) = (own - others, p, own - 1e-9);
        }
    }
    assert!(
        best > 1e-6,
        "a disk stands out under the roller by {best:e} mm"
    );
    for offset in [-1e-5, 1e-5] {
        let centre = particles.x[a][0] - bodies[1].centre[0] + offset;
        for p in 0..particles.len() {
            let e = lattice.eq[3 * p + 1];
            if e != FIXED {
                delta[e] = lift;
            }
        }
        delta[roller] = centre;
        let before = overlaps(&delta);
        let touching: Vec<_> = before.iter().filter(|(_, o)| *o > 0.0).collect();
        assert!(touching.len() == 1 && touching[0].0 == a, "{before:?}");
        // Only the right roller is seated (the others have not moved from `around`).
        let around = [0.0, centre, 0.0];
        delta[roller] = centre + 1e-12;
        match lattice.seat(&frame, &mut delta, around, 0.0) {
            Ok(()) => {
                let after = overlaps(&delta);
                assert!(
                    after.iter().any(|(_, o)| *o > 0.0),
                    "the roller was seated at c_x = {:e} mm, touching no disk: {after:?}",
                    delta[roller]
                );
            }
            Err(message) => assert!(message.contains("body 1"), "{message}"),
        }
    }
}
