//! The lab tests of one packed sample as functions of the micro-parameters: each evaluation is
//! a run of `bpm::lab` on the same sample (the packing is never re-rolled), timed, logged and
//! remembered (a point asked for twice is run once).
//!
//! * elastic: E, ν from `elastic_constants` with unbreakable bonds (E and ν are then functions
//!   of K_n and r = K_s/K_n alone, whatever n_b, s_b);
//! * tension: σ_t, the peak grip stress of `direct_tension`;
//! * compression: UCS, minus the peak grip stress of `uniaxial_compression`.
//!
//! A strength curve that ends without passing its peak (the strain limit too small for the
//! parameters), or whose peak precedes every bond's softening (a transient, not a strength),
//! is a numerical failure.

use super::micro::Micro;
use super::target::Property;
use crate::bpm::lab::{
    direct_tension, elastic_constants, uniaxial_compression, LabCurve, LabSample, LabSpec,
};
use crate::error::{Error, Result};
use serde::Serialize;
use std::time::Instant;

/// Which lab test.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum LabTest {
    Elastic,
    Tension,
    Compression,
}

/// The lab tests' settings.
#[derive(Clone, Debug, PartialEq)]
pub struct LabSettings {
    /// The elastic test's spec and its nominal strain (≠ 0, small).
    pub elastic: LabSpec,
    pub elastic_strain: f64,
    /// Direct tension and uniaxial compression.
    pub tension: LabSpec,
    pub compression: LabSpec,
}

impl LabSettings {
    /// For disks of largest radius r_max: the lab's standard spec (`LabSpec::standard`); the
    /// elastic test at a nominal strain of −1e-4; tension at 2e-8 and compression at 1e-7
    /// nominal strain per step (docs/BPM.md: σ_t at 2e-8 is within 0.5 % of the rate-free
    /// value, the UCS at 1e-7 ≈ 1 % high), each curve to 10 % below its peak.
    pub fn standard(r_max: f64) -> LabSettings {
        let base = LabSpec::standard(r_max);
        LabSettings {
            elastic: base.clone(),
            elastic_strain: -1e-4,
            tension: LabSpec {
                strain_per_step: 2e-8,
                max_strain: 0.01,
                post_peak_drop: 0.1,
                ..base.clone()
            },
            compression: LabSpec {
                strain_per_step: 1e-7,
                max_strain: 0.05,
                post_peak_drop: 0.1,
                ..base
            },
        }
    }
}

/// One lab run: what, at which parameters, what it measured, its cost.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct LabRun {
    pub test: LabTest,
    pub micro: Micro,
    /// The properties measured (E, ν; σ_t; UCS), in MPa or –.
    pub measured: Vec<(Property, f64)>,
    /// Integrator steps and wall-clock seconds.
    pub steps: usize,
    pub seconds: f64,
}

/// The sample, the settings and the runs made so far.
pub struct LabRuns<'a> {
    pub sample: LabSample,
    pub settings: LabSettings,
    pub runs: Vec<LabRun>,
    progress: Box<dyn FnMut(&LabRun) + 'a>,
}

impl<'a> LabRuns<'a> {
    /// `progress` sees every run when it ends.
    pub fn new(
        sample: LabSample,
        settings: LabSettings,
        progress: impl FnMut(&LabRun) + 'a,
    ) -> Self {
        LabRuns {
            sample,
            settings,
            runs: Vec::new(),
            progress: Box::new(progress),
        }
    }

    /// The run of `test` at `m` made before, if any (elastic: at the same K_n and r).
    fn done(&self, test: LabTest, m: &Micro) -> Option<&LabRun> {
        self.runs.iter().find(|r| {
            r.test == test
                && match test {
                    LabTest::Elastic => r.micro.kn == m.kn && r.micro.ks_ratio == m.ks_ratio,
                    _ => r.micro == *m,
                }
        })
    }

    /// Run `test` at `m` (or recall it); returns what it measured.
    pub fn run(&mut self, test: LabTest, m: &Micro) -> Result<Vec<(Property, f64)>> {
        if let Some(r) = self.done(test, m) {
            return Ok(r.measured.clone());
        }
        let t = Instant::now();
        let s = &self.settings;
        let (measured, steps) = match test {
            LabTest::Elastic => {
                let c = elastic_constants(
                    &self.sample,
                    &m.unbreakable_law()?,
                    &s.elastic,
                    s.elastic_strain,
                )?;
                (
                    vec![(Property::E, c.e), (Property::Nu, c.nu)],
                    c.loaded.step,
                )
            }
            LabTest::Tension => {
                let c = direct_tension(&self.sample, &m.law()?, &s.tension)?;
                (
                    vec![(Property::SigmaT, peak(&c, "direct tension")?)],
                    last(&c),
                )
            }
            LabTest::Compression => {
                let c = uniaxial_compression(&self.sample, &m.law()?, &s.compression)?;
                (
                    vec![(Property::Ucs, -peak(&c, "uniaxial compression")?)],
                    last(&c),
                )
            }
        };
        let run = LabRun {
            test,
            micro: *m,
            measured: measured.clone(),
            steps,
            seconds: t.elapsed().as_secs_f64(),
        };
        (self.progress)(&run);
        self.runs.push(run);
        Ok(measured)
    }

    /// The properties `wanted` at `m`, running only the tests they need; the others `None`.
    pub fn properties(&mut self, m: &Micro, wanted: &[Property]) -> Result<[Option<f64>; 4]> {
        let mut out = [None; 4];
        for test in [LabTest::Elastic, LabTest::Tension, LabTest::Compression] {
            if wanted.iter().any(|&p| test_of(p) == test) {
                for (p, v) in self.run(test, m)? {
                    out[p.index()] = Some(v);
                }
            }
        }
        Ok(out)
    }

    /// Total wall-clock seconds of the runs.
    pub fn seconds(&self) -> f64 {
        self.runs.iter().map(|r| r.seconds).sum()
    }
}

/// The test that measures `p`.
pub fn test_of(p: Property) -> LabTest {
    match p {
        Property::E | Property::Nu => LabTest::Elastic,
        Property::SigmaT => LabTest::Tension,
        Property::Ucs => LabTest::Compression,
    }
}

/// The curve's peak grip stress; an error if the curve did not pass its peak.
fn peak(c: &LabCurve, what: &str) -> Result<f64> {
    if !c.past_peak {
        let p = c.points[c.peak];
        return Err(Error::Numerical(format!(
            "calibrate-bpm: {what} reached its strain limit without passing a peak (largest \
             grip stress {:.4} MPa at ε_yy = {:.3e}); raise the strain limit",
            p.grip(),
            p.strain[1][1]
        )));
    }
    let at = c.points[c.peak];
    if c.first_softening
        .is_none_or(|(first, _)| first.step > at.step)
    {
        return Err(Error::Numerical(format!(
            "calibrate-bpm: the peak of {what} ({:.4} MPa at step {}) came before any bond \
             softened: a transient of the loading, not a strength",
            at.grip(),
            at.step
        )));
    }
    Ok(c.strength())
}

fn last(c: &LabCurve) -> usize {
    c.points.last().map_or(0, |p| p.step)
}
