//! Checkpoints of a particle run: `OUT/checkpoint.bin` (the FE run's file name; the magic
//! tells them apart) holds what `--resume` needs to continue exactly where the run stood —
//! the bending test's own checkpoint (positions, velocities, contact histories, rig, servo,
//! energies: `bpm::beam_test`; a resumed run needs no genesis), what genesis made (for the
//! summary) and the recorder's outputs so far (the tables' text, the .pvd
//! steps, every bond broken so far, the peak and the last row).
//!
//! Format (little endian, exact): the magic `FPZBPMK1`, the scene's fingerprint (the model,
//! the control, the rate, the integration and the recording cadence: a resume with other
//! values would not continue the same run), then the fields below; every f64 as its IEEE-754
//! bits. Lengths are checked against the bytes that remain before anything is allocated: a
//! truncated or corrupted file is a clean input error.

use super::rows::Sample;
use super::summary::GenesisSummary;
use crate::atomic_file;
use crate::bpm::contact::Failure;
use crate::bpm::crack_state::BrokenBond;
use crate::error::{Error, Result};
use crate::run::binary::{Reader, Writer};
use std::path::{Path, PathBuf};

const MAGIC: &[u8; 8] = b"FPZBPMK1";

/// What the recorder has written so far.
#[derive(Clone, Debug, Default)]
pub struct Recorded {
    pub curve_csv: String,
    pub crack_csv: String,
    pub quasi_static_csv: String,
    pub breakage_csv: String,
    /// The rows with fields in `steps/`.
    pub outputs: Vec<usize>,
    /// Every bond broken so far.
    pub broken: Vec<BrokenBond>,
    /// The row of the largest load.
    pub peak: Option<Sample>,
    /// The last recorded row.
    pub last: Option<Sample>,
    /// A row whose fields were written only because it was the peak (removed when a later
    /// row becomes the peak).
    pub peak_only_fields: Option<usize>,
}

/// A whole checkpoint.
#[derive(Clone, Debug)]
pub struct Checkpoint {
    pub fingerprint: String,
    pub genesis: GenesisSummary,
    pub recorded: Recorded,
    /// The bending test's checkpoint.
    pub test: Vec<u8>,
}

pub fn path(out: &Path) -> PathBuf {
    out.join(crate::run::checkpoint::FILE)
}

impl Writer {
    fn sample(&mut self, s: &Sample) {
        for v in [
            s.step,
            s.integrator_step,
            s.steps_in_row,
            s.bonds_broken[0],
            s.bonds_broken[1],
            s.bonds_softening,
        ] {
            self.u64(v as u64);
        }
        for v in [
            s.time,
            s.load,
            s.pin_displacement,
            s.reactions[0],
            s.reactions[1],
            s.cmod,
            s.kinetic,
            s.stored,
            s.dissipated_softening,
            s.dissipated_friction,
            s.damping_work,
            s.external_work,
            s.unbalanced_force_ratio,
        ] {
            self.f64(v);
        }
        self.crack(&s.crack);
    }
    fn opt_sample(&mut self, s: &Option<Sample>) {
        self.u64(s.is_some() as u64);
        if let Some(s) = s {
            self.sample(s);
        }
    }
    fn genesis(&mut self, g: &GenesisSummary) {
        for v in [
            g.bonds,
            g.cell_particles,
            g.cell_steps,
            g.floaters,
            g.ligament_bonds,
            g.particles,
            g.touching,
        ] {
            self.u64(v as u64);
        }
        for v in [
            g.cell_pressure_mpa,
            g.coordination,
            g.predicted_particles,
            g.porosity,
        ] {
            self.f64(v);
        }
    }
}

/// Encodes a checkpoint.
pub fn encode(ck: &Checkpoint) -> Vec<u8> {
    let mut w = Writer(MAGIC.to_vec());
    w.bytes(ck.fingerprint.as_bytes());
    w.genesis(&ck.genesis);
    let r = &ck.recorded;
    for text in [
        &r.curve_csv,
        &r.crack_csv,
        &r.quasi_static_csv,
        &r.breakage_csv,
    ] {
        w.bytes(text.as_bytes());
    }
    w.u64(r.outputs.len() as u64);
    r.outputs.iter().for_each(|&s| w.u64(s as u64));
    w.u64(r.broken.len() as u64);
    for b in &r.broken {
        w.u64(b.particles[0] as u64);
        w.u64(b.particles[1] as u64);
        w.f64(b.point[0]);
        w.f64(b.point[1]);
        w.u64(matches!(b.mode, Failure::Shear) as u64);
    }
    w.opt_sample(&r.peak);
    w.opt_sample(&r.last);
    w.u64(r.peak_only_fields.is_some() as u64);
    w.u64(r.peak_only_fields.unwrap_or(0) as u64);
    w.bytes(&ck.test);
    w.0
}

/// Writes `OUT/checkpoint.bin` atomically.
pub fn write(out: &Path, bytes: &[u8]) -> Result<()> {
    atomic_file::write_replace(&path(out), bytes)
}

impl Reader<'_> {
    fn index(&mut self) -> Result<u32> {
        let v = self.u64()?;
        u32::try_from(v).map_err(|_| self.bad("a particle index out of range"))
    }
    fn sample(&mut self) -> Result<Sample> {
        let mut s = Sample {
            step: self.usize()?,
            integrator_step: self.usize()?,
            steps_in_row: self.usize()?,
            bonds_broken: [self.usize()?, self.usize()?],
            bonds_softening: self.usize()?,
            ..Sample::default()
        };
        let mut v = [0.0; 13];
        for x in v.iter_mut() {
            *x = self.f64()?;
        }
        [s.time, s.load, s.pin_displacement] = [v[0], v[1], v[2]];
        s.reactions = [v[3], v[4]];
        [s.cmod, s.kinetic, s.stored] = [v[5], v[6], v[7]];
        [s.dissipated_softening, s.dissipated_friction] = [v[8], v[9]];
        [s.damping_work, s.external_work, s.unbalanced_force_ratio] = [v[10], v[11], v[12]];
        s.crack = self.crack()?;
        Ok(s)
    }
    fn genesis(&mut self) -> Result<GenesisSummary> {
        let mut g = GenesisSummary {
            bonds: self.usize()?,
            cell_particles: self.usize()?,
            cell_steps: self.usize()?,
            floaters: self.usize()?,
            ligament_bonds: self.usize()?,
            particles: self.usize()?,
            touching: self.usize()?,
            ..GenesisSummary::default()
        };
        g.cell_pressure_mpa = self.f64()?;
        g.coordination = self.f64()?;
        g.predicted_particles = self.f64()?;
        g.porosity = self.f64()?;
        Ok(g)
    }
    fn opt_sample(&mut self) -> Result<Option<Sample>> {
        Ok(if self.flag()? {
            Some(self.sample()?)
        } else {
            None
        })
    }
}

/// Decodes a checkpoint; every inconsistency is an input error naming the byte offset.
pub fn decode(bytes: &[u8]) -> Result<Checkpoint> {
    if bytes.get(..8) != Some(MAGIC.as_slice()) {
        return Err(Error::input(
            "checkpoint: not the checkpoint of a particle run (bad magic; expected FPZBPMK1)",
        ));
    }
    let mut r = Reader { b: bytes, at: 8 };
    let fingerprint = r.str()?;
    let genesis = r.genesis()?;
    let (curve_csv, crack_csv) = (r.str()?, r.str()?);
    let (quasi_static_csv, breakage_csv) = (r.str()?, r.str()?);
    let n = r.count(8)?;
    let outputs = (0..n).map(|_| r.usize()).collect::<Result<Vec<_>>>()?;
    let n = r.count(40)?;
    let mut broken = Vec::with_capacity(n);
    for _ in 0..n {
        let particles = [r.index()?, r.index()?];
        let point = [r.f64()?, r.f64()?];
        let mode = if r.flag()? {
            Failure::Shear
        } else {
            Failure::Tensile
        };
        broken.push(BrokenBond {
            particles,
            point,
            mode,
        });
    }
    let peak = r.opt_sample()?;
    let last = r.opt_sample()?;
    let has_extra = r.flag()?;
    let extra = r.usize()?;
    let test = r.bytes()?;
    if r.at != bytes.len() {
        return Err(r.bad("trailing bytes"));
    }
    Ok(Checkpoint {
        fingerprint,
        genesis,
        recorded: Recorded {
            curve_csv,
            crack_csv,
            quasi_static_csv,
            breakage_csv,
            outputs,
            broken,
            peak,
            last,
            peak_only_fields: has_extra.then_some(extra),
        },
        test,
    })
}

/// Reads `OUT/checkpoint.bin` and checks that it belongs to the scene (`fingerprint`).
pub fn read(out: &Path, fingerprint: &str) -> Result<Checkpoint> {
    let p = path(out);
    let bytes = std::fs::read(&p).map_err(|e| {
        Error::input(format!(
            "--resume: cannot read {} ({e}); a particle run writes it as it records its rows",
            p.display()
        ))
    })?;
    let ck = decode(&bytes).map_err(|e| Error::input(format!("{}: {e}", p.display())))?;
    if ck.fingerprint != fingerprint {
        return Err(Error::input(format!(
            "{}: written for another particle model, control or cadence than the scene's \
             (only the stop rules may change on --resume) — resume with the scene of the \
             stopped run",
            p.display()
        )));
    }
    Ok(ck)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::post::crack_state::CrackState;

    fn example() -> Checkpoint {
        let s = Sample {
            step: 3,
            integrator_step: 600,
            steps_in_row: 200,
            time: 1.5e-5,
            load: 12.25,
            reactions: [6.0, 6.5],
            cmod: 1e-3,
            crack: CrackState {
                traction_free_length_mm: 0.5,
                ..CrackState::default()
            },
            ..Sample::default()
        };
        Checkpoint {
            fingerprint: "model".into(),
            genesis: GenesisSummary {
                particles: 495,
                porosity: 0.31,
                ..GenesisSummary::default()
            },
            recorded: Recorded {
                curve_csv: "a\n".into(),
                crack_csv: "b\n".into(),
                quasi_static_csv: "c\n".into(),
                breakage_csv: "d\n".into(),
                outputs: vec![0, 3],
                broken: vec![BrokenBond {
                    particles: [4, 9],
                    point: [0.25, 3.5],
                    mode: Failure::Shear,
                }],
                peak: Some(s.clone()),
                last: Some(s),
                peak_only_fields: Some(3),
            },
            test: vec![1, 2, 3],
        }
    }

    #[test]
    fn a_checkpoint_decodes_to_itself_and_a_truncated_one_is_an_input_error() {
        let ck = example();
        let bytes = encode(&ck);
        // Decoding and encoding again gives the same bytes: every field survives.
        let back = decode(&bytes).unwrap();
        assert_eq!(encode(&back), bytes);
        assert_eq!(back.recorded.peak.as_ref().unwrap().load, 12.25);
        assert_eq!(back.recorded.peak_only_fields, Some(3));
        assert_eq!(back.test, vec![1, 2, 3]);
        assert_eq!(back.recorded.broken, ck.recorded.broken);
        assert_eq!(back.genesis.particles, 495);
        for cut in [0, 7, 8, 20, bytes.len() - 1] {
            let e = decode(&bytes[..cut]).unwrap_err();
            assert_eq!(e.exit_code(), 2, "{e}");
        }
    }
}
