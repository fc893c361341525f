//! The elastic far field of a condensed beam (`condensed_beam`) as a foundation under the
//! disks of its layer: each side's far field, condensed onto its layer I by
//! `far_field::FarField`, acts on the layer's dofs (u_x, u_y, θ of each layer disk) with
//!
//!   f_I = g + A u_I,   U_far = U₀ + gᵀu_I + ½ u_Iᵀ A u_I,
//!
//! u_I the dofs' displacement from the rest state (x − x_rest, θ − θ_rest), A the Schur
//! complement of the far field's stiffness on I, g = f₀_I − K_IR K_RR⁻¹ f₀_R its forces at
//! rest f₀ condensed (`FarField::condensed_load`) and U₀ = Σ W_e of the far field's contacts
//! at rest. The far field is linear about the rest state: its bonds elastic, its contacts
//! neither opening, closing nor sliding, its rotations (≈ CMOD/H ≈ 1e-3) too small to turn a
//! contact's normal. U_far leaves out the constant −½ f₀_Rᵀ K_RR⁻¹ f₀_R, what the far
//! field's unbalanced forces at rest (at the relaxation's tolerance) store as it settles, so
//! that U_far = U₀ at rest, as in the whole beam.

use super::checkpoint::{Decoder, Encoder};
use super::particles::Particles;
use crate::error::Result;
use faer::Mat;
use std::io::{Read, Write};

/// One side's far field on its layer's dofs.
#[derive(Clone, Debug)]
pub struct FoundationBlock {
    /// The dofs 3p + k (disk p; k = 0, 1, 2: u_x, u_y, θ) of the rows of A.
    pub dofs: Vec<usize>,
    /// Each dof's value at rest (x_k, or θ).
    pub rest: Vec<f64>,
    /// A (N/mm per unit thickness; θ rows and columns per rad).
    pub a: Mat<f64>,
    /// g (N/mm; θ rows N·mm/mm).
    pub g: Vec<f64>,
}

/// The condensed far field of a beam.
#[derive(Clone, Debug)]
pub struct Foundation {
    /// The layer's disks are the beam's disks from this index on (their mutual contacts are
    /// in A, so the contact list leaves them out).
    pub layer_from: usize,
    pub blocks: Vec<FoundationBlock>,
    /// U₀ (N·mm/mm).
    pub rest_energy: f64,
    /// The contacts between a live disk and the layer at rest, sorted, with their κ then
    /// (`BeamTest::band_edge_softening`).
    pub edge: Vec<([u32; 2], f64)>,
}

/// Disk dof 3p + k's current value: x_k, or θ for k = 2.
pub fn dof_value(particles: &Particles, dof: usize) -> f64 {
    let (p, k) = (dof / 3, dof % 3);
    if k < 2 {
        particles.x[p][k]
    } else {
        particles.theta[p]
    }
}

impl FoundationBlock {
    /// u_I at the particles' state plus `increment(dof)`.
    pub fn displacement(
        &self,
        particles: &Particles,
        increment: impl Fn(usize) -> f64,
    ) -> Vec<f64> {
        (self.dofs.iter().zip(&self.rest))
            .map(|(&d, r)| dof_value(particles, d) + increment(d) - r)
            .collect()
    }

    /// u_I at the particles' state plus `increment(dof)`, A u_I, and the block's part of
    /// U_far − U₀, gᵀu_I + ½ u_Iᵀ A u_I.
    pub fn response(
        &self,
        particles: &Particles,
        increment: impl Fn(usize) -> f64,
    ) -> (Vec<f64>, Vec<f64>, f64) {
        let u = self.displacement(particles, increment);
        let au = self.times(&u);
        let energy = (u.iter().zip(&self.g).zip(&au))
            .map(|((u, g), au)| u * (g + 0.5 * au))
            .sum();
        (u, au, energy)
    }

    /// A u.
    pub fn times(&self, u: &[f64]) -> Vec<f64> {
        let n = u.len();
        let mut au = vec![0.0; n];
        // A is symmetric: column j times u_j, down the columns (contiguous in faer).
        for (j, &uj) in u.iter().enumerate() {
            if uj != 0.0 {
                for (v, a) in au.iter_mut().zip(self.a.col_as_slice(j)) {
                    *v += a * uj;
                }
            }
        }
        au
    }
}

impl Foundation {
    /// The far field's loads on the layer's disks, −(g + A u_I) as (disk, [F_x, F_y, M]),
    /// ascending disk, and U_far, at the particles' state (the explicit steps).
    pub fn loads(&self, particles: &Particles) -> (Vec<(usize, [f64; 3])>, f64) {
        let n = particles.len() - self.layer_from;
        let mut on = vec![[0.0f64; 3]; n];
        let mut far = self.rest_energy;
        for b in &self.blocks {
            let (_, au, energy) = b.response(particles, |_| 0.0);
            for (i, &d) in b.dofs.iter().enumerate() {
                on[d / 3 - self.layer_from][d % 3] -= b.g[i] + au[i];
            }
            far += energy;
        }
        let loads = on
            .into_iter()
            .enumerate()
            .map(|(k, f)| (self.layer_from + k, f))
            .collect();
        (loads, far)
    }

    /// The `far field` section of a checkpoint.
    pub fn write(&self, e: &mut Encoder<'_, impl Write>) -> Result<()> {
        e.tag("far field")?;
        e.u64(self.layer_from as u64)?;
        e.f64(self.rest_energy)?;
        e.u64(self.blocks.len() as u64)?;
        for b in &self.blocks {
            e.indices(&b.dofs)?;
            e.f64s(&b.rest)?;
            e.f64s(&b.g)?;
            let n = b.dofs.len();
            let a: Vec<f64> = (0..n * n).map(|t| b.a[(t % n, t / n)]).collect();
            e.f64s(&a)?;
        }
        let pairs: Vec<usize> = (self.edge.iter())
            .flat_map(|(p, _)| p.map(|i| i as usize))
            .collect();
        e.indices(&pairs)?;
        e.f64s(&self.edge.iter().map(|(_, k)| *k).collect::<Vec<_>>())
    }

    /// Read the section [`Foundation::write`] wrote (its tag already read), for `n` disks.
    pub fn read(d: &mut Decoder<'_, impl Read>, n: usize) -> Result<Self> {
        let layer_from = d.u64()? as usize;
        if layer_from > n {
            return Err(d.error(&format!("the layer starts at disk {layer_from} of {n}")));
        }
        let rest_energy = d.f64()?;
        let count = d.len(2)?;
        let mut blocks = Vec::with_capacity(count);
        for _ in 0..count {
            let dofs = d.indices(3 * n, 3 * n)?;
            let m = dofs.len();
            let rest = d.f64s(m)?;
            let g = d.f64s(m)?;
            let a = d.f64s(m * m)?;
            if rest.len() != m || g.len() != m || a.len() != m * m {
                return Err(d.error(&format!("a block of {m} dofs has the wrong sizes")));
            }
            blocks.push(FoundationBlock {
                a: Mat::from_fn(m, m, |i, j| a[j * m + i]),
                dofs,
                rest,
                g,
            });
        }
        let pairs = d.indices(usize::MAX, n)?;
        let kappa = d.f64s(pairs.len() / 2)?;
        if pairs.len() != 2 * kappa.len() {
            return Err(d.error("the band's edge contacts and their κ differ in number"));
        }
        let edge = (pairs.chunks(2).zip(kappa))
            .map(|(p, k)| ([p[0] as u32, p[1] as u32], k))
            .collect();
        Ok(Foundation {
            layer_from,
            blocks,
            rest_energy,
            edge,
        })
    }
}
