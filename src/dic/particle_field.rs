//! A bonded particle model run's displacement as a synthetic-image field: the speckle is
//! painted on the disks, so every material point moves with the disk it lies on.
//!
//! Pixel p sees the model point X (reference configuration, [`ModelView::to_model`]). The
//! point belongs to the disk whose reference centre X_p is nearest (the Voronoi cell of the
//! centres: a disk, and its share of the pores around it), and moves with it as a rigid body:
//! u(X) = u_p + θ_p ẑ × (X − X_p) = u_p + θ_p (−(Y − Y_p), X − X_p). A crack between two disks
//! is then a jump of the displacement across their cell boundary, as on a real specimen.
//! Points farther than [`REACH`] r_max from every centre lie off the specimen (outside the beam,
//! in the notch) and do not move.

use crate::dic::run_field::ModelView;
use crate::dic::synth_field::DisplacementField;
use crate::error::Result;
use crate::results::particle_run::ParticleStep;

/// How far from a disk's centre, in units of the largest radius, a point still lies on the
/// specimen: beyond the widest pore of a packing, and the hole a removed floater leaves (its
/// centre is about 2 r from its former neighbours' centres).
pub const REACH: f64 = 3.0;

/// The disks of one state, on a bucket grid of cell size REACH r_max for the nearest-centre
/// search.
pub struct ParticleField<'a> {
    step: &'a ParticleStep,
    view: ModelView,
    reach: f64,
    origin: [f64; 2],
    nx: usize,
    ny: usize,
    /// The disks in each grid cell, row-major.
    cells: Vec<Vec<u32>>,
}

impl<'a> ParticleField<'a> {
    pub fn new(step: &'a ParticleStep, view: ModelView) -> Result<ParticleField<'a>> {
        view.check()?;
        let reach = (REACH * step.max_radius()).max(1e-9);
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        for p in &step.reference {
            for c in 0..2 {
                lo[c] = lo[c].min(p[c]);
                hi[c] = hi[c].max(p[c]);
            }
        }
        if step.reference.is_empty() {
            (lo, hi) = ([0.0; 2], [0.0; 2]);
        }
        let nx = ((hi[0] - lo[0]) / reach).floor() as usize + 1;
        let ny = ((hi[1] - lo[1]) / reach).floor() as usize + 1;
        let mut cells = vec![Vec::new(); nx * ny];
        for (k, p) in step.reference.iter().enumerate() {
            let (i, j) = (
                ((p[0] - lo[0]) / reach) as usize,
                ((p[1] - lo[1]) / reach) as usize,
            );
            cells[j.min(ny - 1) * nx + i.min(nx - 1)].push(k as u32);
        }
        Ok(ParticleField {
            step,
            view,
            reach,
            origin: lo,
            nx,
            ny,
            cells,
        })
    }

    /// The disk whose reference centre is nearest to `x`, if within the reach.
    pub fn nearest(&self, x: [f64; 2]) -> Option<usize> {
        let fi = ((x[0] - self.origin[0]) / self.reach).floor();
        let fj = ((x[1] - self.origin[1]) / self.reach).floor();
        let mut best: Option<(f64, usize)> = None;
        for dj in -1..=1 {
            for di in -1..=1 {
                let (i, j) = (fi + di as f64, fj + dj as f64);
                if i < 0.0 || j < 0.0 || i >= self.nx as f64 || j >= self.ny as f64 {
                    continue;
                }
                for &k in &self.cells[j as usize * self.nx + i as usize] {
                    let c = self.step.reference[k as usize];
                    let d2 = (x[0] - c[0]).powi(2) + (x[1] - c[1]).powi(2);
                    // Ties go to the lower index, so the field does not depend on cell order.
                    if best.is_none_or(|(b, kb)| d2 < b || (d2 == b && (k as usize) < kb)) {
                        best = Some((d2, k as usize));
                    }
                }
            }
        }
        best.filter(|&(d2, _)| d2 <= self.reach * self.reach)
            .map(|(_, k)| k)
    }
}

impl DisplacementField for ParticleField<'_> {
    fn displacement(&self, p: [f64; 2]) -> [f64; 2] {
        let x = self.view.to_model(p);
        let Some(k) = self.nearest(x) else {
            return [0.0, 0.0];
        };
        let (c, u) = (self.step.reference[k], self.step.displacement[k]);
        let theta = self.step.rotation.as_ref().map_or(0.0, |r| r[k]);
        let ux = u[0] - theta * (x[1] - c[1]);
        let uy = u[1] + theta * (x[0] - c[0]);
        let (s, m) = (self.view.scale, self.view.mm_per_px);
        [s * ux / m, -s * uy / m]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn points_move_with_the_nearest_disk_as_a_rigid_body() {
        // Two disks of radius 0.5 at x = 0 and x = 1: a jump of 0.01 mm in u_x between them,
        // the right one turned by θ = 1e-3.
        let step = ParticleStep {
            reference: vec![[0.0, 0.0], [1.0, 0.0]],
            displacement: vec![[0.0, 0.0], [0.01, 0.0]],
            radius: vec![0.5, 0.5],
            rotation: Some(vec![0.0, 1e-3]),
        };
        // 1 mm per px, image 3 × 1 px centred on (1, 0): pixel x sees X = x.
        let view = ModelView {
            mm_per_px: 1.0,
            centre_mm: [1.0, 0.0],
            width: 3,
            height: 1,
            scale: 1.0,
        };
        let f = ParticleField::new(&step, view).unwrap();
        assert_eq!(f.displacement([0.4, 0.0]), [0.0, 0.0]);
        // X = (0.6, 0) on the right disk: u = (0.01 − θ·0, θ (0.6 − 1)); image v = −u_y.
        let u = f.displacement([0.6, 0.0]);
        assert!(
            (u[0] - 0.01).abs() < 1e-15 && (u[1] - 4e-4).abs() < 1e-15,
            "{u:?}"
        );
        // Beyond 3 r_max = 1.5 of both centres: off the specimen.
        assert_eq!(f.nearest([2.6, 0.0]), None);
        assert_eq!(f.nearest([2.4, 0.0]), Some(1));
    }
}
