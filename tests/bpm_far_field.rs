//! The far field of a packed beam condensed onto its layer (`fpz::bpm::far_field`) on a real
//! lattice: the small particle beam's static tangent, bodies, rotations and regularization
//! included. The elastic increment under a unit pin force, solved on the band and the layer
//! with the condensed A of each side, and the far field then recovered, is the whole
//! lattice's increment (REFERENCE: one sparse LLᵀ of the whole K).

mod common;
use common::particle_scene::small_particle_beam;
use common::scratch::scratch_dir;
use faer::{Mat, Side};
use fpz::bpm::far_field::{beam_side, FarField};
use fpz::solver::linear::{SparseSolver, Structure};

#[test]
fn the_band_with_the_condensed_far_field_gives_the_whole_lattices_elastic_increment() {
    let dir = scratch_dir("far-field");
    // Three static increments: the pin seated on the beam, every bond elastic.
    let text = small_particle_beam("1 mm/s", None, 0).replace(
        "[analysis]\n",
        "[analysis]\nsolver = \"static\"\nstep = \"0.2 um\"\nmax_cmod = \"0.6 um\"\n",
    );
    let scene = fpz::scene::particles::ParticleScene::parse(&text, "small beam").unwrap();
    fpz::run::particles::run(&scene, &dir, 1).unwrap();
    let test = fpz::run::particles::checkpointed_test(&dir).unwrap();
    let (lattice, evaluation) = test.tangent_at_rest();
    let n = lattice.n;
    let k = lattice.matrix(&evaluation.values);
    // The reference: K d = q, q a unit downward force on the pin.
    let mut q = vec![0.0; n];
    q[lattice.body_eq[2][1]] = -1.0;
    let mut whole = SparseSolver::new(k.symbolic(), 1).unwrap();
    whole.factor(k, Structure::Spd).unwrap();
    let mut d = q.clone();
    whole.solve_in_place(&mut d, 1).unwrap();
    // The band: the disks within 2 mm of the pin's x, and the bodies.
    let x = lattice.equation_x(test.particles(), test.bodies()[2].centre[0]);
    let (cp, ri) = (k.symbolic().col_ptr(), k.symbolic().row_idx());
    let mut sides = Vec::new();
    for left in [true, false] {
        let (piece, layer) = beam_side(k, &x, 2.0, left, 2);
        let in_side: Vec<bool> = piece.iter().map(Option::is_some).collect();
        let ff = FarField::condense(k, &piece, &layer, 1).unwrap();
        assert!(ff.largest_frontier >= ff.layer.len() && ff.equations.len() > 5 * layer.len());
        sides.push((in_side, ff));
    }
    // The band's system on B ∪ I_left ∪ I_right: K's entries, with each side's layer block
    // replaced by its A (which holds K_II and the condensed far field behind it).
    let far = |e: usize| sides.iter().any(|(s, _)| s[e]);
    let mut kept: Vec<usize> = (0..n).filter(|&e| !far(e)).collect();
    for (_, ff) in &sides {
        kept.extend(&ff.layer);
    }
    let mut at = vec![usize::MAX; n];
    kept.iter().enumerate().for_each(|(i, &e)| at[e] = i);
    let m = kept.len();
    let mut a = Mat::<f64>::zeros(m, m);
    for (c, &e) in kept.iter().enumerate() {
        for (t, &r) in ri[cp[e]..cp[e + 1]].iter().enumerate() {
            // Entries between two kept equations of one side (its layer) come from its A.
            let in_a = sides.iter().any(|(s, _)| s[e] && s[r]);
            if at[r] != usize::MAX && !in_a {
                a[(at[r], c)] += k.val()[cp[e] + t];
            }
        }
    }
    for (_, ff) in &sides {
        for (i, &ei) in ff.layer.iter().enumerate() {
            for (j, &ej) in ff.layer.iter().enumerate() {
                a[(at[ei], at[ej])] += ff.a[(i, j)];
            }
        }
    }
    let rhs = Mat::<f64>::from_fn(m, 1, |i, _| q[kept[i]]);
    let llt = a.llt(Side::Lower).expect("the band's system is SPD");
    use faer::linalg::solvers::Solve;
    let x = llt.solve(&rhs);
    let scale = d.iter().fold(0.0f64, |s, v| s.max(v.abs()));
    // Measured: 5.2e-13 of max |d| at worst.
    for (i, &e) in kept.iter().enumerate() {
        let err = (x[(i, 0)] - d[e]).abs();
        assert!(
            err <= 1e-9 * scale,
            "equation {e}: {} against {}",
            x[(i, 0)],
            d[e]
        );
    }
    // The far field recovered from its layer (no forces on it): with the band's solution it
    // balances the whole lattice, K u = q, to rounding (measured: a backward error of 4e-16),
    // and it is the whole solve's within what the lattice's conditioning leaves to either
    // solve (its loosest disks hang on 1e-12 K_n springs; measured 2.3e-5 of max |d|).
    let mut u = vec![0.0; n];
    for (i, &e) in kept.iter().enumerate() {
        u[e] = x[(i, 0)];
    }
    for (in_side, ff) in &sides {
        let u_layer: Vec<f64> = ff.layer.iter().map(|&e| x[(at[e], 0)]).collect();
        let recovered = ff.recover(k, &u_layer, &vec![0.0; n]).unwrap();
        for e in (0..n).filter(|&e| in_side[e]) {
            u[e] = recovered[e];
        }
    }
    let (mut residual, mut k_max, mut forward) = (0.0f64, 0.0f64, 0.0f64);
    for e in 0..n {
        let row: f64 = (cp[e]..cp[e + 1]).map(|t| k.val()[t] * u[ri[t]]).sum();
        residual = residual.max((row - q[e]).abs());
        k_max = (cp[e]..cp[e + 1]).fold(k_max, |m, t| m.max(k.val()[t].abs()));
        forward = forward.max((u[e] - d[e]).abs());
    }
    assert!(residual <= 1e-12 * k_max * scale, "K u − q: {residual:e}");
    assert!(
        forward <= 1e-4 * scale,
        "u − d: {forward:e} against |d| {scale:e}"
    );
}
