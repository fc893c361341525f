//! Measures of a packing's static state: the contact forces at the committed histories, the
//! per-particle resultants, the unbalanced-force ratio, Love's average stress over a set of
//! disks and the affine strain of a set of disks.
//!
//! * Contact force on i (j receives the opposite): F = F_n n + F_s t from the law at the current
//!   gap and the committed shear u_s (the state the last step committed).
//! * Resultant of disk p: F_p = Σ_c F_{c,p}; unbalanced-force ratio over a set S of free disks
//!   R = Σ_{p∈S} |F_p| / Σ_{p∈S} Σ_c |F_{c,p}| (0 when no force acts): R → 0 at static
//!   equilibrium; a low kinetic energy alone does not show it (damping can hold a load up).
//! * Love's average stress of a set S of disks over an area A (Love 1927; Christoffersen,
//!   Mehrabadi & Nemat-Nasser 1981): σ = (1/A) Σ_{p∈S} Σ_c (x_c − x_p) ⊗ F_{c,p}, x_c the
//!   contact point, the middle of the overlap x_i + (r_i + u_n/2) n
//!   ([`crate::bpm::crack_state::contact_point`]). At equilibrium it equals (1/A) Σ x_c ⊗ F
//!   over the contacts with disks outside S (the boundary tractions).
//! * Affine strain: the least-squares fit u = a + G X of the displacements u = x − X of a set of
//!   disks against their reference centres X; ε = ½ (G + Gᵀ).

use crate::bpm::contact::ContactLaw;
use crate::bpm::crack_state::contact_point;
use crate::bpm::neighbours::{gap, ContactList};
use crate::bpm::particles::Particles;
use rayon::prelude::*;

/// A 2 × 2 tensor, row-major.
pub type Tensor = [[f64; 2]; 2];

/// The force on particle i of every contact (N/mm) and whether it is active (bonded or
/// closed): j receives the opposite.
pub fn contact_forces(p: &Particles, c: &ContactList, law: &ContactLaw) -> Vec<Option<[f64; 2]>> {
    c.pairs
        .par_iter()
        .zip(c.history.par_iter())
        .map(|(pair, h)| {
            let u_n = gap(p, *pair);
            if !h.bonded && u_n >= 0.0 {
                return None;
            }
            let (xi, xj) = (p.x[pair[0] as usize], p.x[pair[1] as usize]);
            let d = [xj[0] - xi[0], xj[1] - xi[1]];
            let len = d[0].hypot(d[1]);
            let (n, t) = ([d[0] / len, d[1] / len], [-d[1] / len, d[0] / len]);
            let r = law.eval(u_n, h.shear, h);
            Some([
                r.normal * n[0] + r.shear * t[0],
                r.normal * n[1] + r.shear * t[1],
            ])
        })
        .collect()
}

/// The force of contact k on particle p (`side` 0: p is i, 1: p is j).
fn on_side(f: [f64; 2], side: u8) -> [f64; 2] {
    if side == 0 {
        f
    } else {
        [-f[0], -f[1]]
    }
}

/// Per particle: the resultant Σ_c F_{c,p} and Σ_c |F_{c,p}|, summed in ascending contact index.
pub fn resultants(
    p: &Particles,
    c: &ContactList,
    forces: &[Option<[f64; 2]>],
) -> (Vec<[f64; 2]>, Vec<f64>) {
    (0..p.len())
        .into_par_iter()
        .map(|q| {
            let (mut sum, mut abs) = ([0.0; 2], 0.0);
            for &(k, side) in c.of_particle(q) {
                if let Some(f) = forces[k as usize] {
                    let f = on_side(f, side);
                    sum = [sum[0] + f[0], sum[1] + f[1]];
                    abs += f[0].hypot(f[1]);
                }
            }
            (sum, abs)
        })
        .unzip()
}

/// R = Σ_{p∈S} |F_p| / max(Σ_{p∈S} Σ_c |F_{c,p}|, |S| F_0) over the particles with
/// `chosen[p]`. The floor F_0 (N/mm) is a force below which a disk counts as unloaded: an
/// unstressed packing (forces of rounding size) is at rest, not out of balance.
pub fn unbalanced_ratio(
    resultant: &[[f64; 2]],
    magnitude: &[f64],
    chosen: &[bool],
    floor: f64,
) -> f64 {
    let (mut num, mut den, mut count) = (0.0, 0.0, 0usize);
    for ((f, m), &c) in resultant.iter().zip(magnitude).zip(chosen) {
        if c {
            num += f[0].hypot(f[1]);
            den += m;
            count += 1;
        }
    }
    let den = den.max(count as f64 * floor);
    if den > 0.0 {
        num / den
    } else {
        0.0
    }
}

/// The force floor F_0 = 10⁻⁹ K_n r̄ (N/mm): the contact force at a strain of 10⁻⁹.
pub fn force_floor(p: &Particles, law: &ContactLaw) -> f64 {
    let mean = p.radius.iter().sum::<f64>() / p.len().max(1) as f64;
    1e-9 * law.kn() * mean
}

/// Love's σ = (1/A) Σ_{p∈S} Σ_c (x_c − x_p) ⊗ F_{c,p} over the particles with `chosen[p]`.
pub fn love_stress(
    p: &Particles,
    c: &ContactList,
    forces: &[Option<[f64; 2]>],
    chosen: &[bool],
    area: f64,
) -> Tensor {
    let mut s = [[0.0; 2]; 2];
    for (pair, f) in c.pairs.iter().zip(forces) {
        let Some(f) = f else { continue };
        let (i, j) = (pair[0] as usize, pair[1] as usize);
        if !(chosen[i] || chosen[j]) {
            continue;
        }
        let xc = contact_point(p, *pair);
        for (q, side) in [(i, 0u8), (j, 1u8)] {
            if chosen[q] {
                let l = [xc[0] - p.x[q][0], xc[1] - p.x[q][1]];
                let fq = on_side(*f, side);
                for a in 0..2 {
                    for b in 0..2 {
                        s[a][b] += l[a] * fq[b];
                    }
                }
            }
        }
    }
    s.map(|row| row.map(|v| v / area))
}

/// The least-squares affine fit u = a + G X of the displacements of the chosen particles
/// (x − x0 against x0): returns G (G[k][j] = ∂u_k/∂X_j).
pub fn displacement_gradient(x0: &[[f64; 2]], x: &[[f64; 2]], chosen: &[usize]) -> Tensor {
    let n = chosen.len() as f64;
    let mx = chosen.iter().map(|&p| x0[p][0]).sum::<f64>() / n;
    let my = chosen.iter().map(|&p| x0[p][1]).sum::<f64>() / n;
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
    let mut g = [[0.0; 2]; 2];
    for k in 0..2 {
        g[k][0] = (b[k][0] * syy - b[k][1] * sxy) / det;
        g[k][1] = (b[k][1] * sxx - b[k][0] * sxy) / det;
    }
    g
}
