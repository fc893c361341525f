//! TEST GOAL
//!   The BPM contact and bond law (src/bpm/contact.rs) follows the seed's law exactly for one
//!   bond: elastic loading, the peak n_b, linear softening with slope K_np, secant unloading
//!   and reloading, undamaged compression, tensile failure at δ_c, detachment in tension,
//!   Coulomb friction in compression, shear failure at s_b; the dissipated energy equals the
//!   area under the law.
//!
//! SETUP
//!   The seed's parameters in the per-unit-thickness reading (docs/BPM.md): K_n = 10 GPa =
//!   1e4 MPa, K_s = 2.5e3 MPa, n_b = 69 N/m = 0.069 N/mm, s_b = 0.69 N/mm, K_np = 50 MPa,
//!   μ = 0.5. One contact driven by prescribed (u_n, u_s), the history committed every step.
//!
//! REFERENCES
//!   The law written out here from the seed's words (section 4.1): F = K_n u up to
//!   δ_0 = n_b/K_n, F = n_b − K_np (κ − δ_0) after, zero at δ_c = δ_0 + n_b/K_np; secant
//!   unloading F = σ(κ) u/κ; area under the law ½ n_b δ_c (a triangle); Coulomb
//!   |F_s| = μ |F_n| while sliding, friction work μ |F_n| × slip; energy released at a shear
//!   break ½ s_b²/K_s − ½ (μ |F_n|)²/K_s. Work ∫ F du along the path by the trapezoid rule.

use fpz::bpm::contact::{ContactHistory, ContactLaw, Failure};

const KN: f64 = 1.0e4;
const KS: f64 = 2.5e3;
const NB: f64 = 0.069;
const SB: f64 = 0.69;
const KNP: f64 = 50.0;
const MU: f64 = 0.5;
const D0: f64 = NB / KN;
const DC: f64 = D0 + NB / KNP;

fn law() -> ContactLaw {
    ContactLaw::new(KN, KS, NB, SB, KNP, MU).unwrap()
}

fn bonded() -> ContactHistory {
    ContactHistory {
        bonded: true,
        ..ContactHistory::default()
    }
}

/// The seed's envelope, written independently: σ(κ) = n_b − K_np (κ − δ_0), ≥ 0.
fn sigma(kappa: f64) -> f64 {
    (NB - KNP * (kappa - D0)).max(0.0)
}

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * b.abs().max(1e-300)
}

#[test]
fn normal_bond_loads_softens_unloads_and_fails_as_the_seed_says() {
    let law = law();
    let mut h = bonded();
    let mut work = 0.0;
    let (mut u_prev, mut f_prev) = (0.0, 0.0);
    // Path: 0 → 0.4 δ_c → 0.1 δ_c → −2 δ_0 → 0.4 δ_c → 1.1 δ_c, in small steps.
    let legs = [
        (0.0, 0.4 * DC),
        (0.4 * DC, 0.1 * DC),
        (0.1 * DC, -2.0 * D0),
        (-2.0 * D0, 0.4 * DC),
        (0.4 * DC, 1.1 * DC),
    ];
    let mut kappa = 0.0f64;
    let mut failed = None;
    for (a, b) in legs {
        for k in 1..=4000 {
            let u = a + (b - a) * k as f64 / 4000.0;
            let r = law.eval(u, 0.0, &h);
            kappa = kappa.max(u);
            let expected = if failed.is_some() || (!r.history.bonded && u >= 0.0) {
                0.0
            } else if u < 0.0 || kappa <= D0 {
                KN * u
            } else {
                sigma(kappa) * u / kappa
            };
            assert!(
                (r.normal - expected).abs() <= 1e-12 * NB,
                "u = {u}: F = {} expected {expected}",
                r.normal
            );
            if r.failure.is_some() {
                assert_eq!(r.failure, Some(Failure::Tensile));
                assert!(
                    u >= DC && u - (b - a) / 4000.0 < DC,
                    "fails at δ_c = {DC}, got {u}"
                );
                failed = Some(u);
            }
            work += 0.5 * (f_prev + r.normal) * (u - u_prev);
            (u_prev, f_prev) = (u, r.normal);
            // Energy balance: work in = stored + dissipated (trapezoid error O(step²)).
            assert!((work - r.stored - r.history.dissipated).abs() <= 2e-4 * 0.5 * NB * DC);
            h = r.history;
        }
    }
    assert!(failed.is_some(), "the bond fails at δ_c");
    // The peak is n_b at δ_0; the slope after it is −K_np.
    let peak = law.eval(D0, 0.0, &bonded());
    assert!(close(peak.normal, NB, 1e-12));
    let a = law.eval(D0 + 1e-4, 0.0, &bonded()).normal;
    let b = law.eval(D0 + 2e-4, 0.0, &bonded()).normal;
    assert!(
        close((a - b) / 1e-4, KNP, 1e-9),
        "softening slope {}",
        (a - b) / 1e-4
    );
    // Dissipated = the area under the law, ½ n_b δ_c.
    assert!(
        close(h.dissipated, 0.5 * NB * DC, 1e-12),
        "D = {} vs {}",
        h.dissipated,
        0.5 * NB * DC
    );
    assert!(!h.bonded);
}

#[test]
fn broken_contact_detaches_in_tension_and_slides_with_coulomb_friction() {
    let law = law();
    let broken = law.eval(1.5 * DC, 0.0, &bonded()).history;
    assert!(!broken.bonded);
    let g = broken.dissipated;
    assert!(close(g, 0.5 * NB * DC, 1e-12));
    // Tension: no force at all, also in shear.
    let r = law.eval(1e-3, 1e-3, &broken);
    assert_eq!((r.normal, r.shear, r.stored), (0.0, 0.0, 0.0));
    // Compression u_n = −1e-5: F_n = −0.1 N/mm; shear ramps stick then slide at μ|F_n| = 0.05.
    let un = -1e-5;
    let fn_abs = KN * 1e-5;
    let mut h = broken;
    let stick_limit = MU * fn_abs / KS;
    let steps = 1000;
    let us_max = 10.0 * stick_limit;
    for k in 1..=steps {
        let us = us_max * k as f64 / steps as f64;
        let r = law.eval(un, us, &h);
        assert!(close(r.normal, -fn_abs, 1e-12));
        let expected = (KS * us).min(MU * fn_abs);
        assert!(
            close(r.shear, expected, 1e-12),
            "u_s = {us}: F_s = {} vs {expected}",
            r.shear
        );
        h = r.history;
    }
    // Friction work μ |F_n| × slip, slip = u_s − μ|F_n|/K_s.
    let slip = us_max - stick_limit;
    assert!(
        close(h.dissipated - g, MU * fn_abs * slip, 1e-9),
        "friction work {} vs {}",
        h.dissipated - g,
        MU * fn_abs * slip
    );
    // Reverse: sticks (F_s = 0 after backing off μ|F_n|/K_s), then slides the other way.
    let r = law.eval(un, us_max - stick_limit, &h);
    assert!(r.shear.abs() < 1e-12 * MU * fn_abs, "F_s = {}", r.shear);
    let r = law.eval(un, us_max - 3.0 * stick_limit, &h);
    assert!(close(r.shear, -MU * fn_abs, 1e-12));
}

#[test]
fn shear_bond_fails_at_its_strength_and_releases_its_energy() {
    let law = law();
    let un = -1e-5; // compression, F_n = −0.1 N/mm
    let mut h = bonded();
    let du = SB / KS / 1000.0;
    let mut broke_at = None;
    for k in 1..=1100 {
        let us = du * k as f64;
        let r = law.eval(un, us, &h);
        if h.bonded && r.failure.is_none() {
            assert!(close(r.shear, KS * us, 1e-12));
            assert_eq!(r.history.dissipated, 0.0);
        }
        if let Some(mode) = r.failure {
            assert_eq!(mode, Failure::Shear);
            broke_at = Some(us);
            // After the break: friction, |F_s| = μ |F_n|.
            assert!(close(r.shear, MU * KN * 1e-5, 1e-12));
            // Released: ½ K_s u_s² − ½ (μ|F_n|)²/K_s.
            let f = MU * KN * 1e-5;
            let released = 0.5 * KS * us * us - 0.5 * f * f / KS;
            assert!(close(r.history.dissipated, released, 1e-12));
        }
        h = r.history;
    }
    let us = broke_at.expect("the shear bond breaks");
    assert!(
        KS * us >= SB && KS * (us - du) < SB,
        "breaks when K_s u_s first reaches s_b"
    );
}

#[test]
fn bad_parameters_are_errors() {
    assert!(ContactLaw::new(KN, 0.0, NB, SB, KNP, MU).is_err());
    assert!(ContactLaw::new(KN, KS, -1.0, SB, KNP, MU).is_err());
    assert!(ContactLaw::new(KN, KS, NB, f64::NAN, KNP, MU).is_err());
    assert!(ContactLaw::new(KN, KS, NB, SB, KNP, -0.1).is_err());
}
