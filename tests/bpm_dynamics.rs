//! TEST GOAL
//!   The BPM kernel's dynamics: a regular hexagonal packing has the closed-form E and ν of its
//!   contact springs; a bar of it carries a P-wave at √(E/ρ); without damping and breakage the
//!   leapfrog energy does not drift; an over-large time step is an error; runs are
//!   bit-identical on rerun and for 1 or 2 threads.
//!
//! SETUP
//!   Disks of radius r = 0.075 mm (the seed's mean), density ρ = 2.65e-9 t/mm³, K_n = 1e4 MPa,
//!   K_s = 2.5e3 MPa (the seed's, per unit thickness), bonds on every touching pair, strengths
//!   large enough that nothing breaks (except in the determinism run).
//!
//! REFERENCES
//!   Triangular lattice of normal (k_n) and tangential (k_s) springs, spacing d, affine strain
//!   (exact for this lattice: every disk is a centre of symmetry and the contact moments
//!   cancel): strain energy per area W = (λ/2)(tr ε)² + μ ε:ε with λ = (√3/4)(k_n − k_s),
//!   μ = (√3/4)(k_n + k_s), hence (plane, per unit thickness)
//!     ν = (k_n − k_s)/(3k_n + k_s),  E = 2√3 k_n (k_n + k_s)/(3k_n + k_s);
//!   derived in docs/BPM.md, the inverse of Griffiths & Mustoe (2001), IJNME 50:1759, eq. for
//!   plane stress k_n = E t/(√3(1 − ν)), k_s = E t (1 − 3ν)/(√3 (1 − ν²)).
//!   Bar (long-wavelength) speed c = √(E/ρ'), ρ' = m/A = ρ π r²/((√3/2) d²) (the lattice's
//!   mass per area); 20 rows, because a free lattice face carries fewer inclined contacts than
//!   the bulk (measured: a 4-row bar is 1.7 % slower, a 20-row bar 0.2 %). Leapfrog: ½ m v_{n−½}·v_{n+½} + W(x_n) is conserved for linear springs.

use fpz::bpm::contact::ContactLaw;
use fpz::bpm::integrator::{critical_time_step, Integrator, DEFAULT_DAMPING};
use fpz::bpm::lattice::{cell_area, hexagonal};
use fpz::bpm::neighbours::{gap, ContactList};
use fpz::bpm::particles::Particles;
use fpz::error::Error;

const R: f64 = 0.075;
const RHO: f64 = 2.65e-9;
const KN: f64 = 1.0e4;
const KS: f64 = 2.5e3;

fn unbreakable() -> ContactLaw {
    ContactLaw::new(KN, KS, 1e9, 1e9, 1e3, 0.5).unwrap()
}

fn e_closed() -> f64 {
    2.0 * 3f64.sqrt() * KN * (KN + KS) / (3.0 * KN + KS)
}

fn nu_closed() -> f64 {
    (KN - KS) / (3.0 * KN + KS)
}

/// A bonded hexagonal block and its contact list.
fn block(columns: usize, rows: usize) -> (Particles, ContactList) {
    let centres = hexagonal(columns, rows, R);
    let n = centres.len();
    let p = Particles::new(centres, vec![R; n], RHO, 1.0).unwrap();
    let mut c = ContactList::new(&p, 0.1 * R);
    c.bond_within(&p, 1e-9 * R);
    (p, c)
}

/// Deterministic pseudo-random numbers in [−1, 1) (a 64-bit LCG).
fn noise(seed: &mut u64) -> f64 {
    *seed = seed
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    ((*seed >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
}

/// Least-squares affine fit u = a + G X over the chosen particles: returns G.
fn displacement_gradient(x0: &[[f64; 2]], x: &[[f64; 2]], chosen: &[usize]) -> [[f64; 2]; 2] {
    let n = chosen.len() as f64;
    let mean = |f: &dyn Fn(usize) -> f64| chosen.iter().map(|&p| f(p)).sum::<f64>() / n;
    let (mx, my) = (mean(&|p| x0[p][0]), mean(&|p| x0[p][1]));
    let mut g = [[0.0; 2]; 2];
    let (mut sxx, mut sxy, mut syy) = (0.0, 0.0, 0.0);
    let mut b = [[0.0; 2]; 2]; // b[k][j] = Σ u_k X_j
    for &p in chosen {
        let dx = [x0[p][0] - mx, x0[p][1] - my];
        let u = [x[p][0] - x0[p][0], x[p][1] - x0[p][1]];
        sxx += dx[0] * dx[0];
        sxy += dx[0] * dx[1];
        syy += dx[1] * dx[1];
        for k in 0..2 {
            b[k][0] += u[k] * dx[0];
            b[k][1] += u[k] * dx[1];
        }
    }
    let det = sxx * syy - sxy * sxy;
    for k in 0..2 {
        g[k][0] = (b[k][0] * syy - b[k][1] * sxy) / det;
        g[k][1] = (b[k][1] * sxx - b[k][0] * sxy) / det;
    }
    g
}

/// Love's average stress over the chosen particles, σ = (1/(N A)) Σ_p Σ_c r n ⊗ F.
fn love_stress(
    p: &Particles,
    c: &ContactList,
    law: &ContactLaw,
    chosen: &[usize],
) -> [[f64; 2]; 2] {
    let mut s = [[0.0; 2]; 2];
    for &q in chosen {
        for &(k, _) in c.of_particle(q) {
            let [i, j] = c.pairs[k as usize];
            let h = &c.history[k as usize];
            let (xi, xj) = (p.x[i as usize], p.x[j as usize]);
            let d = [xj[0] - xi[0], xj[1] - xi[1]];
            let l = d[0].hypot(d[1]);
            let n = [d[0] / l, d[1] / l];
            let t = [-n[1], n[0]];
            let r = law.eval(gap(p, [i, j]), h.shear, h);
            let f = [
                r.normal * n[0] + r.shear * t[0],
                r.normal * n[1] + r.shear * t[1],
            ];
            for a in 0..2 {
                for b in 0..2 {
                    s[a][b] += R * n[a] * f[b];
                }
            }
        }
    }
    let area = chosen.len() as f64 * cell_area(R);
    s.map(|row| row.map(|v| v / area))
}

#[test]
fn hexagonal_block_has_the_closed_form_e_and_nu_in_uniaxial_strain() {
    let (cols, rows) = (24, 24);
    let (mut p, mut c) = block(cols, rows);
    let law = unbreakable();
    let x0 = p.x.clone();
    let (w, h) = (x0[cols - 1][0], x0[(rows - 1) * cols][1]);
    // Uniaxial strain ε_yy = −1e-4 imposed on the two outer layers (prescribed velocities
    // v_y = ε̇ (y − h/2) for `ramp` steps, rotation held at 0); the interior follows and
    // relaxes under local damping.
    let strain = -1e-4;
    let layer = 2.1 * 2.0 * R;
    let ramp = 2000;
    let dt = 0.5 * critical_time_step(&p, &c, &law).unwrap();
    let boundary: Vec<usize> = (0..p.len())
        .filter(|&q| {
            let [x, y] = x0[q];
            x < layer || x > w - layer || y < layer || y > h - layer
        })
        .collect();
    for &q in &boundary {
        p.fixed[q] = [true; 3];
        p.v[q][1] = strain * (x0[q][1] - 0.5 * h) / (ramp as f64 * dt);
    }
    let mut integrator = Integrator::new(dt, DEFAULT_DAMPING).unwrap();
    let mut last = None;
    for step in 0..ramp + 8000 {
        if step == ramp {
            boundary.iter().for_each(|&q| p.v[q] = [0.0; 2]);
        }
        last = Some(integrator.step(&mut p, &mut c, &law).unwrap());
    }
    let report = last.unwrap();
    assert!(
        report.kinetic < 1e-12 * report.stored,
        "at rest: K = {:e}, W = {:e}",
        report.kinetic,
        report.stored
    );
    // Interior: the middle half in x and y.
    let interior: Vec<usize> = (0..p.len())
        .filter(|&q| (x0[q][0] - 0.5 * w).abs() < 0.25 * w && (x0[q][1] - 0.5 * h).abs() < 0.25 * h)
        .collect();
    let g = displacement_gradient(&x0, &p.x, &interior);
    let s = love_stress(&p, &c, &law, &interior);
    // σ_yy = (λ + 2μ) ε, σ_xx = λ ε: ν = λ/(λ + 2μ), E = (λ + 2μ)(1 − ν²).
    let nu = s[0][0] / s[1][1];
    let e = s[1][1] / g[1][1] * (1.0 - nu * nu);
    println!(
        "hex block: ε = ({:.3e}, {:.4e}), σ_xx = {:.5e}, σ_yy = {:.5e} MPa, E = {e:.2} MPa (closed form {:.2}), ν = {nu:.6} (closed form {:.6})",
        g[0][0], g[1][1], s[0][0], s[1][1], e_closed(), nu_closed()
    );
    assert!((g[1][1] / strain - 1.0).abs() < 1e-3 && g[0][0].abs() < 1e-3 * strain.abs());
    assert!(
        (e / e_closed() - 1.0).abs() < 0.005,
        "E = {e} vs {}",
        e_closed()
    );
    assert!(
        (nu / nu_closed() - 1.0).abs() < 0.005,
        "ν = {nu} vs {}",
        nu_closed()
    );
}

#[test]
fn p_wave_in_a_bar_travels_at_the_bar_speed() {
    let (cols, rows) = (500, 20);
    let (mut p, mut c) = block(cols, rows);
    let law = unbreakable();
    let d = 2.0 * R;
    let c0 = (e_closed() / (p.mass[0] / cell_area(R))).sqrt();
    let dt = 0.5 * critical_time_step(&p, &c, &law).unwrap();
    // A sin² velocity pulse on the left end, 100 d long.
    let duration = 100.0 * d / c0;
    let left: Vec<usize> = (0..rows).map(|k| k * cols).collect();
    left.iter().for_each(|&q| p.fixed[q] = [true, false, false]);
    let stations = [150usize, 300];
    let mut moments = [[0.0f64; 2]; 2]; // Σ v, Σ t v per station
    let end = (stations[1] as f64 * d + 150.0 * d) / c0 + duration;
    let mut integrator = Integrator::new(dt, 0.0).unwrap();
    let mut time = 0.0;
    while time < end {
        let pulse = if time < duration {
            (std::f64::consts::PI * time / duration).sin().powi(2)
        } else {
            0.0
        };
        left.iter().for_each(|&q| p.v[q][0] = 1e-3 * c0 * pulse);
        integrator.step(&mut p, &mut c, &law).unwrap();
        time += dt;
        for (s, &col) in stations.iter().enumerate() {
            let v: f64 = (0..rows).map(|k| p.v[k * cols + col][0]).sum::<f64>() / rows as f64;
            moments[s][0] += v;
            moments[s][1] += (time - 0.5 * dt) * v;
        }
    }
    let arrival: Vec<f64> = moments.iter().map(|m| m[1] / m[0]).collect();
    let speed = (stations[1] - stations[0]) as f64 * d / (arrival[1] - arrival[0]);
    println!(
        "bar: c = {speed:.1} mm/s, √(E/ρ') = {c0:.1} mm/s, ratio {:.5}",
        speed / c0
    );
    assert!((speed / c0 - 1.0).abs() < 0.01, "c = {speed} vs {c0}");
}

/// A bonded 10 × 10 block with small random velocities (no net momentum).
fn shaken_block(seed: u64) -> (Particles, ContactList) {
    let (mut p, c) = block(10, 10);
    let mut s = seed;
    let n = p.len() as f64;
    for q in 0..p.len() {
        p.v[q] = [noise(&mut s), noise(&mut s)];
        p.omega[q] = noise(&mut s) / R;
    }
    let mean =
        p.v.iter()
            .fold([0.0; 2], |a, v| [a[0] + v[0] / n, a[1] + v[1] / n]);
    p.v.iter_mut()
        .for_each(|v| *v = [v[0] - mean[0], v[1] - mean[1]]);
    (p, c)
}

#[test]
fn without_damping_or_breakage_the_energy_does_not_drift() {
    let (mut p, mut c) = shaken_block(7);
    let law = unbreakable();
    let dt = 0.5 * critical_time_step(&p, &c, &law).unwrap();
    let mut integrator = Integrator::new(dt, 0.0).unwrap();
    let mut energies = Vec::with_capacity(100_000);
    for _ in 0..100_000 {
        let r = integrator.step(&mut p, &mut c, &law).unwrap();
        assert_eq!(r.dissipated, 0.0);
        energies.push(r.kinetic + r.stored);
    }
    let e0 = energies[0];
    let worst = energies
        .iter()
        .map(|e| (e / e0 - 1.0).abs())
        .fold(0.0, f64::max);
    let drift = energies[energies.len() - 1] / e0 - 1.0;
    println!(
        "energy: E0 = {e0:.6e}, drift {drift:.3e}, largest deviation {worst:.3e} over 1e5 steps"
    );
    assert!(worst < 1e-6, "relative energy deviation {worst:e}");
}

#[test]
fn an_unstable_time_step_is_an_error() {
    let (mut p, mut c) = shaken_block(3);
    let law = unbreakable();
    let dt = 3.0 * critical_time_step(&p, &c, &law).unwrap();
    let mut integrator = Integrator::new(dt, 0.0).unwrap();
    let outcome = (0..100_000).try_for_each(|_| integrator.step(&mut p, &mut c, &law).map(|_| ()));
    assert!(matches!(outcome, Err(Error::Numerical(_))), "{outcome:?}");
}

/// A block with slightly uneven radii pulled apart until bonds break, with damping: the
/// final centres and the bit patterns of every step's report. 60 × 20 disks: more than one
/// of the integrator's blocks of particles (1024) and of contacts (2048).
fn breaking_run() -> (Vec<[f64; 2]>, Vec<u64>) {
    let mut s = 11u64;
    let centres = hexagonal(60, 20, R);
    let radii: Vec<f64> = centres
        .iter()
        .map(|_| R * (0.97 + 0.03 * noise(&mut s)))
        .collect();
    let mut p = Particles::new(centres, radii, RHO, 1.0).unwrap();
    let mut c = ContactList::new(&p, 0.2 * R);
    c.bond_within(&p, 0.07 * R);
    let law = ContactLaw::new(KN, KS, 0.069, 0.69, 50.0, 0.5).unwrap();
    let dt = 0.5 * critical_time_step(&p, &c, &law).unwrap();
    let top = p.x.iter().fold(0.0f64, |a, x| a.max(x[1]));
    for q in 0..p.len() {
        if p.x[q][1] < 0.5 * R {
            p.fixed[q] = [true; 3];
        } else if p.x[q][1] > top - 0.5 * R {
            p.fixed[q] = [true; 3];
            p.v[q] = [0.0, 2e-4 * R / dt];
        }
    }
    let mut integrator = Integrator::new(dt, DEFAULT_DAMPING).unwrap();
    let mut broken = 0;
    let mut reports = Vec::new();
    for _ in 0..3000 {
        let r = integrator.step(&mut p, &mut c, &law).unwrap();
        broken += r.broken[0] + r.broken[1];
        reports.extend(
            [
                r.kinetic,
                r.stored,
                r.dissipated,
                r.bond_dissipated,
                r.damping,
                r.unbalanced,
                r.contact_force,
            ]
            .map(f64::to_bits),
        );
        reports.extend([r.broken[0], r.broken[1], r.loaded_contacts].map(|k| k as u64));
        reports.extend(integrator.failures().map(|(c, _)| c as u64));
    }
    assert!(broken > 0, "the run breaks bonds");
    (p.x, reports)
}

#[test]
fn runs_are_bit_identical_on_rerun_and_for_one_or_two_threads() {
    let pool = |n| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .unwrap()
    };
    let one = pool(1).install(breaking_run);
    let two = pool(2).install(breaking_run);
    let again = pool(2).install(breaking_run);
    let bits = |x: &[[f64; 2]]| {
        x.iter()
            .flat_map(|p| [p[0].to_bits(), p[1].to_bits()])
            .collect::<Vec<_>>()
    };
    assert_eq!(bits(&one.0), bits(&two.0), "1 vs 2 threads");
    assert_eq!(one.1, two.1, "reports, 1 vs 2 threads");
    assert_eq!(bits(&two.0), bits(&again.0), "rerun");
    assert_eq!(two.1, again.1, "reports, rerun");
}

#[test]
fn a_negative_or_non_finite_skin_is_an_input_error() {
    let centres = hexagonal(4, 3, R);
    let n = centres.len();
    let p = Particles::new(centres, vec![R; n], RHO, 1.0).unwrap();
    for skin in [-0.1 * R, -3.0 * R, f64::NAN, f64::INFINITY] {
        let e = ContactList::try_new(&p, skin).unwrap_err();
        assert!(matches!(e, Error::Input(_)), "{e}");
        assert!(e.to_string().contains("skin"), "{e}");
    }
    // Skin 0 is allowed; a tiny skin: the list holds exactly the pairs a brute-force search
    // over all pairs finds within it.
    for skin in [0.0, 1e-9 * R] {
        let c = ContactList::try_new(&p, skin).unwrap();
        let mut within = 0;
        for i in 0..n {
            for j in i + 1..n {
                if gap(&p, [i as u32, j as u32]) < skin {
                    within += 1;
                }
            }
        }
        assert_eq!(c.pairs.len(), within, "skin {skin}");
        if skin > 0.0 {
            assert!(within > 0, "the touching pairs are found");
        }
    }
}

#[test]
#[should_panic(expected = "Verlet skin")]
fn the_infallible_constructor_names_a_bad_skin() {
    let p = Particles::new(vec![[0.0, 0.0], [2.0 * R, 0.0]], vec![R; 2], RHO, 1.0).unwrap();
    let _ = ContactList::new(&p, -R);
}
