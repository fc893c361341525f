//! The stress of each disk by Love's formula, from the contact forces.
//!
//! For particle p with contacts c, contact point x_c and force f_c acting on p,
//!
//!   σ̄_p = (1/A_p) Σ_c (x_c − x_p) ⊗ f_c,
//!
//! symmetrised, σ̄_xy = ½ (σ̄_xy + σ̄_yx) (the two agree when the moments on p balance). The
//! contact point lies in the middle of the gap, x_c = x_i + (r_i + ½ u_n) n, so the branch
//! vector is ℓ n from i and −ℓ' n from j, ℓ = r_i + ½ u_n, ℓ' = r_j + ½ u_n. The force on i is
//! F_n n + F_s t (F_n > 0 in tension pulls i towards j), the force on j its opposite, so both
//! add (ℓ or ℓ') n ⊗ (F_n n + F_s t): tension gives σ̄_nn > 0.
//!
//! **The area A_p** is the disk's share of the specimen without a Voronoi tessellation:
//! A_p = π r_p² / (1 − n), with n the porosity of the packing (the specimen's, from genesis).
//! Then Σ_p A_p is the area of the specimen, and the area-weighted mean of σ̄_p over all disks
//! is Love's stress of the whole assembly (1/A) Σ_c ℓ_c ⊗ f_c. Per disk it is an estimate: a
//! disk with more void around it than the mean is given too small an area. Forces per unit
//! thickness (N/mm) and areas in mm² give σ̄ in MPa.

use super::neighbours::{gap, ContactList};
use super::particles::Particles;

/// σ̄_p = [xx, yy, xy] (MPa) of every disk; `forces[c]` = (F_n, F_s) of contact c (N/mm),
/// `porosity` n ∈ [0, 1) the packing's.
pub fn love_stress(
    particles: &Particles,
    contacts: &ContactList,
    forces: &[[f64; 2]],
    porosity: f64,
) -> Vec<[f64; 3]> {
    let n = particles.len();
    // Unsymmetrised Σ ℓ n ⊗ f per disk: [xx, xy, yx, yy].
    let mut sum = vec![[0.0f64; 4]; n];
    for (c, &[i, j]) in contacts.pairs.iter().enumerate() {
        let [fnormal, fshear] = forces[c];
        if fnormal == 0.0 && fshear == 0.0 {
            continue;
        }
        let (i, j) = (i as usize, j as usize);
        let d = [
            particles.x[j][0] - particles.x[i][0],
            particles.x[j][1] - particles.x[i][1],
        ];
        let dist = d[0].hypot(d[1]);
        let nv = [d[0] / dist, d[1] / dist];
        let t = [-nv[1], nv[0]];
        let f = [
            fnormal * nv[0] + fshear * t[0],
            fnormal * nv[1] + fshear * t[1],
        ];
        let half_gap = 0.5 * gap(particles, [i as u32, j as u32]);
        for (p, arm) in [
            (i, particles.radius[i] + half_gap),
            (j, particles.radius[j] + half_gap),
        ] {
            let s = &mut sum[p];
            s[0] += arm * nv[0] * f[0];
            s[1] += arm * nv[0] * f[1];
            s[2] += arm * nv[1] * f[0];
            s[3] += arm * nv[1] * f[1];
        }
    }
    let solid = 1.0 - porosity;
    sum.iter()
        .zip(&particles.radius)
        .map(|(s, r)| {
            let area = std::f64::consts::PI * r * r / solid;
            [s[0] / area, s[3] / area, 0.5 * (s[1] + s[2]) / area]
        })
        .collect()
}
