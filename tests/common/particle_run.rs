//! A synthetic bonded particle model run, written by fpz's particle writer, for the tests that
//! read BPM run directories (profiles, compare, systems): 6 400 disks (radii 0.3–0.4 mm) on a
//! jittered 0.5 mm grid over |x| < 20, 0 < y < 40 mm, moved in step k (1-based in the files)
//! by a given field u(k − 1, x) of the reference position x. The caller writes the run's
//! `curve.csv` and `summary.json`.

use std::path::Path;

use fpz::bpm::contact::ContactLaw;
use fpz::bpm::neighbours::ContactList;
use fpz::bpm::particles::Particles;
use fpz::output::particles_vtu::{write_collections, write_step, BpmFields};

/// Uniform (0, 1) from a 64-bit LCG (Knuth's MMIX constants).
pub struct Lcg(pub u64);

impl Lcg {
    pub fn uniform(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((self.0 >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }
    /// Standard normal by Box–Muller.
    pub fn normal(&mut self) -> f64 {
        let (u1, u2) = (self.uniform(), self.uniform());
        (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
    }
}

/// Writes `steps` particle states (`steps/particles_NNNNN.vtu`, `fields.pvd`, `bonds.pvd`)
/// into `dir`; the jitter and radii come from `seed`.
pub fn write_particle_steps(
    dir: &Path,
    seed: u64,
    steps: usize,
    u: impl Fn(usize, [f64; 2]) -> [f64; 2],
) {
    let mut rng = Lcg(seed);
    let mut reference = Vec::new();
    let mut radii = Vec::new();
    for i in 0..80 {
        for j in 0..80 {
            let jitter = |r: &mut Lcg| 0.2 * (r.uniform() - 0.5);
            reference.push([
                -19.75 + 0.5 * i as f64 + jitter(&mut rng),
                0.25 + 0.5 * j as f64 + jitter(&mut rng),
            ]);
            radii.push(0.3 + 0.1 * rng.uniform());
        }
    }
    let law = ContactLaw::new(1.0e4, 2.5e3, 0.5, 5.0, 50.0, 0.5).unwrap();
    let mut written = Vec::new();
    for k in 0..steps {
        let centres: Vec<[f64; 2]> = reference
            .iter()
            .map(|&p| {
                let d = u(k, p);
                [p[0] + d[0], p[1] + d[1]]
            })
            .collect();
        let p = Particles::new(centres, radii.clone(), 2.7e-9, 40.0).unwrap();
        let contacts = ContactList::new(&p, 0.0);
        let forces = vec![[0.0; 2]; contacts.pairs.len()];
        let fields = BpmFields {
            particles: &p,
            reference: &reference,
            contacts: &contacts,
            forces: &forces,
            law: &law,
            broken: &[],
            porosity: 0.2,
        };
        write_step(dir, k + 1, &fields).unwrap();
        written.push((k as f64 + 1.0, k + 1));
    }
    write_collections(dir, &written).unwrap();
}
