//! TEST GOAL
//!   The 4-node zero-thickness interface element: geometry (normal from the minus to the plus
//!   face), jump interpolation, zero force under rigid motion, f_e = b L t for a uniform
//!   opening, the consistent tangent against central differences in every law state for
//!   both rules, and what the Lobatto and Gauss rules do differently.
//!
//! SETUP
//!   Element of length L = 2 mm (horizontal, and inclined at 30°), thickness b = 50 mm,
//!   coincident twins; linear law f_t = 3 MPa, G_F = 0.06 N/mm, K_n = 1e4 MPa/mm (1e6 for the
//!   high-penalty case). Nodal openings are prescribed in local (n, t) components and mapped
//!   to the plus face; the minus face carries an arbitrary common motion.
//!
//! REFERENCES
//!   Hand formulas: ∫ N_i N_j dΓ = L/6 (1 + δ_ij) (consistent) vs the trapezoid rule L/2 δ_ij
//!   (lumped, Newton–Cotes); the resultant ∫ t dΓ of a linear traction is exact for both.
//!   Schellekens & de Borst (1993), Int. J. Numer. Meth. Eng. 36: Newton–Cotes/Lobatto
//!   integration decouples the node pairs and avoids the traction oscillations that Gauss
//!   integration shows with a stiff penalty. Laws' tractions are taken from the law itself.

// Index loops over dofs mirror the formulas (f[4 + c], K[i][j]).
#![allow(clippy::needless_range_loop)]

use fpz::cohesive::linear::LinearLaw;
use fpz::cohesive::{CohesiveLaw, History, PointState};
use fpz::element::interface_cell::{
    evaluate, integration_points, local_jump, InterfaceEval, InterfaceGeometry, InterfaceRule,
};

const FT: f64 = 3.0;
const GF: f64 = 0.06;
const KN: f64 = 1.0e4;
const DC: f64 = 2.0 * GF / FT; // 0.04 mm
const L: f64 = 2.0;
const B: f64 = 50.0;
const RULES: [InterfaceRule; 2] = [InterfaceRule::Lobatto, InterfaceRule::Gauss];

/// [m0, m1, p0, p1] of an element of length L at angle θ starting at `origin`, twins coincident.
fn coords(theta: f64, origin: [f64; 2]) -> [[f64; 2]; 4] {
    let (s, c) = theta.sin_cos();
    let x0 = origin;
    let x1 = [origin[0] + L * c, origin[1] + L * s];
    [x0, x1, x0, x1]
}

/// u_e for local nodal openings j0, j1 (n, t) plus a common translation `common` of all nodes.
fn displacements(g: &InterfaceGeometry, j0: [f64; 2], j1: [f64; 2], common: [f64; 2]) -> [f64; 8] {
    let a = g.to_global(j0);
    let b = g.to_global(j1);
    [
        common[0],
        common[1],
        common[0],
        common[1],
        common[0] + a[0],
        common[1] + a[1],
        common[0] + b[0],
        common[1] + b[1],
    ]
}

fn law() -> LinearLaw {
    LinearLaw::new(FT, GF, KN).unwrap()
}

fn fresh() -> [History; 2] {
    [History::default(); 2]
}

fn damaged(kappa: f64) -> [History; 2] {
    [History {
        kappa,
        ..History::default()
    }; 2]
}

#[test]
fn geometry_normal_points_from_minus_to_plus_and_zero_length_is_an_error() {
    let g = InterfaceGeometry::new(&coords(0.0, [1.0, 2.0])).unwrap();
    assert_eq!(g.length, L);
    assert_eq!(g.tangent, [1.0, 0.0]);
    assert_eq!(g.normal, [-0.0, 1.0]);
    let theta = 30f64.to_radians();
    let g = InterfaceGeometry::new(&coords(theta, [0.0, 0.0])).unwrap();
    assert!((g.length - L).abs() < 1e-14);
    assert!(
        (g.tangent[0] - theta.cos()).abs() < 1e-15 && (g.tangent[1] - theta.sin()).abs() < 1e-15
    );
    assert!((g.normal[0] + theta.sin()).abs() < 1e-15 && (g.normal[1] - theta.cos()).abs() < 1e-15);
    // A gap between the faces: the mid-surface is used.
    let gap = InterfaceGeometry::new(&[[0.0, -0.1], [2.0, -0.1], [0.0, 0.1], [2.0, 0.1]]).unwrap();
    assert_eq!(gap.midpoint, [[0.0, 0.0], [2.0, 0.0]]);
    assert_eq!(gap.length, 2.0);
    // Degenerate elements are errors.
    let err = InterfaceGeometry::new(&[[1.0, 1.0]; 4]).unwrap_err();
    assert!(err.contains("zero length"), "{err}");
    assert!(
        InterfaceGeometry::new(&[[f64::NAN, 0.0], [1.0, 0.0], [0.0, 0.0], [1.0, 0.0]]).is_err()
    );
}

#[test]
fn local_jump_interpolates_the_nodal_openings() {
    let g = InterfaceGeometry::new(&coords(0.7, [3.0, -1.0])).unwrap();
    let (j0, j1) = ([1e-3, -2e-3], [4e-3, 5e-4]);
    let u = displacements(&g, j0, j1, [0.3, -0.2]);
    for (xi, expected) in [
        (-1.0, j0),
        (1.0, j1),
        (0.0, [0.5 * (j0[0] + j1[0]), 0.5 * (j0[1] + j1[1])]),
    ] {
        let jump = local_jump(&g, xi, &u);
        for c in 0..2 {
            assert!(
                (jump[c] - expected[c]).abs() < 1e-15,
                "ξ = {xi}: {jump:?} vs {expected:?}"
            );
        }
    }
    assert_eq!(
        integration_points(InterfaceRule::Lobatto),
        &[(-1.0, 1.0), (1.0, 1.0)]
    );
    let gauss = integration_points(InterfaceRule::Gauss);
    assert!((gauss[1].0 - 1.0 / 3f64.sqrt()).abs() < 1e-16 && gauss[0].0 == -gauss[1].0);
}

#[test]
fn rigid_translation_and_rotation_give_no_force() {
    let law = law();
    let theta = 30f64.to_radians();
    let x = coords(theta, [5.0, 1.0]);
    let g = InterfaceGeometry::new(&x).unwrap();
    for rule in RULES {
        for history in [fresh(), damaged(0.5 * DC)] {
            // Both faces translated together.
            let u = displacements(&g, [0.0; 2], [0.0; 2], [0.37, -1.2]);
            let e = evaluate(&g, rule, &law, &u, &history, B);
            assert!(e.force.iter().all(|f| *f == 0.0), "{rule:?}: {:?}", e.force);
            // Infinitesimal rigid rotation u = ω × x about the origin of every node.
            let omega = 1e-3;
            let mut u = [0.0; 8];
            for (i, xi) in x.iter().enumerate() {
                u[2 * i] = -omega * xi[1];
                u[2 * i + 1] = omega * xi[0];
            }
            let e = evaluate(&g, rule, &law, &u, &history, B);
            assert!(e.force.iter().all(|f| *f == 0.0), "{rule:?}: {:?}", e.force);
            // A common translation on top of an opening changes nothing.
            let open = displacements(&g, [0.3 * DC, 0.1 * DC], [0.2 * DC, 0.0], [0.0; 2]);
            let moved = displacements(&g, [0.3 * DC, 0.1 * DC], [0.2 * DC, 0.0], [2.0, -3.0]);
            let a = evaluate(&g, rule, &law, &open, &history, B);
            let b = evaluate(&g, rule, &law, &moved, &history, B);
            for i in 0..8 {
                assert!((a.force[i] - b.force[i]).abs() <= 1e-12 * a.force[i].abs().max(1.0));
            }
        }
    }
}

#[test]
fn uniform_opening_force_is_thickness_times_length_times_traction() {
    let law = law();
    let g = InterfaceGeometry::new(&coords(30f64.to_radians(), [0.0, 0.0])).unwrap();
    // Softening, loading from a fresh history, mixed mode.
    let jump = [0.3 * DC, 0.1 * DC];
    let point = law.eval(jump, &History::default());
    let t = g.to_global(point.traction);
    let u = displacements(&g, jump, jump, [0.1, 0.2]);
    for rule in RULES {
        let e = evaluate(&g, rule, &law, &u, &fresh(), B);
        for c in 0..2 {
            let plus = e.force[4 + c] + e.force[6 + c];
            let minus = e.force[c] + e.force[2 + c];
            let expected = B * L * t[c];
            assert!(
                (plus - expected).abs() < 1e-12 * expected.abs().max(1e-12),
                "{rule:?}"
            );
            assert!(
                (minus + expected).abs() < 1e-12 * expected.abs().max(1e-12),
                "{rule:?}"
            );
            // Half to each node pair.
            assert!((e.force[4 + c] - 0.5 * expected).abs() < 1e-12 * expected.abs());
        }
        println!(
            "{rule:?}: plus-face resultant = b L t = {:?} N",
            [B * L * t[0], B * L * t[1]]
        );
        assert!((e.dissipated - B * L * point.dissipated).abs() < 1e-12 * e.dissipated);
        for p in &e.points {
            assert_eq!(p.state, PointState::Softening);
            // Same κ up to the round-off of mapping the jump to global and back.
            assert!((p.history.kappa - point.history.kappa).abs() < 1e-14 * point.history.kappa);
        }
    }
}

/// Central-difference K_e, step h.
fn fd_stiffness(
    g: &InterfaceGeometry,
    rule: InterfaceRule,
    law: &dyn CohesiveLaw,
    u: &[f64; 8],
    committed: &[History; 2],
    h: f64,
) -> [[f64; 8]; 8] {
    let mut k = [[0.0; 8]; 8];
    for j in 0..8 {
        let mut up = *u;
        let mut um = *u;
        up[j] += h;
        um[j] -= h;
        let fp = evaluate(g, rule, law, &up, committed, B).force;
        let fm = evaluate(g, rule, law, &um, committed, B).force;
        for i in 0..8 {
            k[i][j] = (fp[i] - fm[i]) / (2.0 * h);
        }
    }
    k
}

fn max_abs(k: &[[f64; 8]; 8]) -> f64 {
    k.iter().flatten().fold(0.0_f64, |m, v| m.max(v.abs()))
}

#[test]
fn element_tangent_matches_central_differences_in_every_state() {
    let plain = law();
    let mixed = law().with_mixed_mode(Some(3000.0), 0.7, 0.0).unwrap();
    let friction = law().with_mixed_mode(None, 1.0, 0.5).unwrap();
    let g = InterfaceGeometry::new(&coords(0.4, [1.0, 1.0])).unwrap();
    let d0 = FT / KN;
    // (label, law, j0, j1, committed κ, committed slip)
    type Case<'a> = (&'a str, &'a dyn CohesiveLaw, [f64; 2], [f64; 2], f64, f64);
    let cases: Vec<Case> = vec![
        (
            "elastic",
            &plain,
            [0.5 * d0, 0.2 * d0],
            [0.2 * d0, -0.3 * d0],
            0.0,
            0.0,
        ),
        (
            "softening, loading",
            &plain,
            [0.4 * DC, 0.1 * DC],
            [0.3 * DC, 0.05 * DC],
            0.1 * DC,
            0.0,
        ),
        (
            "unloading",
            &plain,
            [0.2 * DC, 0.1 * DC],
            [0.1 * DC, 0.05 * DC],
            0.6 * DC,
            0.0,
        ),
        (
            "contact",
            &plain,
            [-0.1 * DC, 0.2 * DC],
            [-0.05 * DC, 0.1 * DC],
            0.5 * DC,
            0.0,
        ),
        (
            "mixed mode, unsymmetric",
            &mixed,
            [0.3 * DC, 0.25 * DC],
            [0.35 * DC, 0.2 * DC],
            0.0,
            0.0,
        ),
        (
            "friction, sliding",
            &friction,
            [-0.01 * DC, 0.05 * DC],
            [-0.02 * DC, 0.06 * DC],
            2.0 * DC,
            0.0,
        ),
        (
            "friction, stick",
            &friction,
            [-0.1 * DC, 0.05 * DC],
            [-0.1 * DC, 0.045 * DC],
            2.0 * DC,
            0.04 * DC,
        ),
    ];
    for rule in RULES {
        for (label, law, j0, j1, kappa, slip) in &cases {
            let committed = [History {
                kappa: *kappa,
                slip: *slip,
                friction_work: 0.0,
            }; 2];
            let u = displacements(&g, *j0, *j1, [0.2, -0.1]);
            let e = evaluate(&g, rule, *law, &u, &committed, B);
            let k_fd = fd_stiffness(&g, rule, *law, &u, &committed, 1e-7 * DC);
            let scale = max_abs(&e.stiffness);
            let mut err: f64 = 0.0;
            for i in 0..8 {
                for j in 0..8 {
                    err = err.max((e.stiffness[i][j] - k_fd[i][j]).abs());
                }
            }
            let rel = err / scale;
            println!("{rule:?} / {label}: max|K| = {scale:.4e} N/mm, rel err {rel:.2e}");
            assert!(rel < 1e-6, "{rule:?} / {label}: rel err {rel}");
        }
    }
}

/// Plus-face normal force at node pairs 0 and 1 (local n component).
fn plus_normal_forces(g: &InterfaceGeometry, e: &InterfaceEval) -> [f64; 2] {
    let n = g.normal;
    [
        e.force[4] * n[0] + e.force[5] * n[1],
        e.force[6] * n[0] + e.force[7] * n[1],
    ]
}

#[test]
fn gauss_and_lobatto_agree_on_the_resultant_of_a_linear_elastic_opening() {
    let law = law();
    let g = InterfaceGeometry::new(&coords(30f64.to_radians(), [0.0, 0.0])).unwrap();
    let d0 = FT / KN;
    let (a, b) = (0.2 * d0, 0.9 * d0);
    let u = displacements(&g, [a, 0.0], [b, 0.0], [0.0; 2]);
    let lobatto = evaluate(&g, InterfaceRule::Lobatto, &law, &u, &fresh(), B);
    let gauss = evaluate(&g, InterfaceRule::Gauss, &law, &u, &fresh(), B);
    let fl = plus_normal_forces(&g, &lobatto);
    let fg = plus_normal_forces(&g, &gauss);
    // Resultant b ∫ K_n δ_n dΓ = b L K_n (a + b)/2 for both rules.
    let resultant = B * L * KN * (a + b) / 2.0;
    println!("resultant {resultant:.6} N; Lobatto {fl:?}, Gauss {fg:?}");
    assert!((fl[0] + fl[1] - resultant).abs() < 1e-12 * resultant);
    assert!((fg[0] + fg[1] - resultant).abs() < 1e-12 * resultant);
    // Nodal split: lumped b L/2 K_n δ_i (Lobatto) vs consistent b L K_n (2a + b)/6 (Gauss).
    assert!((fl[0] - B * L / 2.0 * KN * a).abs() < 1e-12 * resultant);
    assert!((fl[1] - B * L / 2.0 * KN * b).abs() < 1e-12 * resultant);
    assert!((fg[0] - B * L * KN * (2.0 * a + b) / 6.0).abs() < 1e-12 * resultant);
    assert!((fg[1] - B * L * KN * (a + 2.0 * b) / 6.0).abs() < 1e-12 * resultant);
    // Uniform opening: identical nodal forces.
    let u = displacements(&g, [a, 0.3 * a], [a, 0.3 * a], [0.0; 2]);
    let lobatto = evaluate(&g, InterfaceRule::Lobatto, &law, &u, &fresh(), B);
    let gauss = evaluate(&g, InterfaceRule::Gauss, &law, &u, &fresh(), B);
    for i in 0..8 {
        assert!((lobatto.force[i] - gauss.force[i]).abs() < 1e-12 * resultant);
    }
    // Elastic stiffness: Lobatto couples no two node pairs (lumped), Gauss is the consistent
    // matrix, whose pair-0/pair-1 coupling is half the diagonal: b K_n L/6 vs b K_n L/3.
    // Dof 5 = p0 y, dof 7 = p1 y on a horizontal element see only the normal stiffness.
    let h = InterfaceGeometry::new(&coords(0.0, [0.0, 0.0])).unwrap();
    let lob = evaluate(&h, InterfaceRule::Lobatto, &law, &[0.0; 8], &fresh(), B).stiffness;
    let gau = evaluate(&h, InterfaceRule::Gauss, &law, &[0.0; 8], &fresh(), B).stiffness;
    assert_eq!(lob[5][7], 0.0);
    assert!((lob[5][5] - B * KN * L / 2.0).abs() < 1e-9);
    assert!((gau[5][5] - B * KN * L / 3.0).abs() < 1e-9);
    assert!((gau[5][7] - B * KN * L / 6.0).abs() < 1e-9);
}

#[test]
fn high_penalty_nodal_jump_lobatto_keeps_the_crack_at_the_node_gauss_spreads_it() {
    // K_n = 1e6 MPa/mm: δ_0 = 3e-6 mm. Node pair 0 opens to δ_a = 0.5 δ_c (softening), node
    // pair 1 stays closed: the opening jumps from δ_a to 0 across one element.
    let kn = 1e6;
    let law = LinearLaw::new(FT, GF, kn).unwrap();
    let g = InterfaceGeometry::new(&coords(0.0, [0.0, 0.0])).unwrap();
    let da = 0.5 * DC;
    let u = displacements(&g, [da, 0.0], [0.0, 0.0], [0.0; 2]);

    // Lobatto: the points are the node pairs. Pair 1 carries nothing and stays elastic,
    // pair 0 carries σ(δ_a) over L/2.
    let lob = evaluate(&g, InterfaceRule::Lobatto, &law, &u, &fresh(), B);
    let sigma_a = law.eval([da, 0.0], &History::default()).traction[0];
    let fl = plus_normal_forces(&g, &lob);
    assert_eq!(fl[1], 0.0);
    assert!((fl[0] - B * L / 2.0 * sigma_a).abs() < 1e-12 * fl[0]);
    assert_eq!(lob.points[1].state, PointState::Elastic);
    assert_eq!(lob.points[0].state, PointState::Softening);
    // No coupling between the node pairs in the tangent: the closed pair keeps b K_n L/2.
    for i in [4, 5] {
        for j in [6, 7] {
            assert_eq!(lob.stiffness[i][j], 0.0);
        }
    }
    assert!((lob.stiffness[7][7] - B * kn * L / 2.0).abs() < 1e-6 * B * kn * L);

    // Gauss: both points lie inside the element, at openings (1 ± 1/√3)/2 δ_a = 0.789 δ_a and
    // 0.211 δ_a ≫ δ_0, so the point next to the closed pair 1 is damaged too and pair 1 is
    // pulled open by a tensile force.
    let gau = evaluate(&g, InterfaceRule::Gauss, &law, &u, &fresh(), B);
    assert_eq!(gau.points[1].state, PointState::Softening);
    let xi = 1.0 / 3f64.sqrt();
    let (n0_far, n0_near) = ((1.0 + xi) / 2.0, (1.0 - xi) / 2.0); // N_0 at ξ = −1/√3, +1/√3
    let t_far = law.eval([n0_far * da, 0.0], &History::default()).traction[0];
    let t_near = law.eval([n0_near * da, 0.0], &History::default()).traction[0];
    let fg = plus_normal_forces(&g, &gau);
    let f1 = B * L / 2.0 * (n0_near * t_far + n0_far * t_near); // N_1(ξ_q) = N_0(−ξ_q)
    let f0 = B * L / 2.0 * (n0_far * t_far + n0_near * t_near);
    println!("Lobatto pair forces {fl:?} N, Gauss {fg:?} N (hand: [{f0}, {f1}])");
    assert!((fg[1] - f1).abs() < 1e-12 * f1 && f1 > 0.1 * fg[0]);
    assert!((fg[0] - f0).abs() < 1e-12 * f0);
    // The resultants differ: Gauss samples two damaged points with higher traction
    // (σ is larger at smaller openings) than the lumped σ(δ_a) L/2.
    assert!(fg[0] + fg[1] > fl[0] + fl[1]);
    // And its tangent couples the pairs.
    assert!(gau.stiffness[5][7].abs() > 0.0);
}

#[test]
fn rules_deserialize_by_name() {
    let rule: InterfaceRule = serde_json::from_str("\"gauss\"").unwrap();
    assert_eq!(rule, InterfaceRule::Gauss);
    let rule: InterfaceRule = serde_json::from_str("\"lobatto\"").unwrap();
    assert_eq!(rule, InterfaceRule::Lobatto);
    assert_eq!(InterfaceRule::default(), InterfaceRule::Lobatto);
    assert!(serde_json::from_str::<InterfaceRule>("\"simpson\"").is_err());
}
