//! Calibration of the bonded particle model's micro-parameters to target macro-properties by
//! numerical lab tests of one packed sample (`fpz calibrate-bpm`, docs/BPM.md "Calibration").
//!
//! 1. **One packing.** The scene's genesis packs its cell once, with the scene's genesis
//!    stiffness (or its law's K_n) held through the fit (K_n enters genesis: another K_n
//!    would be another realization of the packing), and the lab rectangle W × H
//!    (the seed's 40 × 80 mm by default) is cut from it (`bpm::lab::LabSample::packed`).
//!    Every lab run of the fit varies the material on that one sample.
//! 2. **Lab tests** (`lab_runs`): E, ν (elastic, unbreakable bonds), σ_t (direct tension),
//!    UCS (uniaxial compression), each a `bpm::lab` run.
//! 3. **The fit** (`fit`): block by block — ν → r = K_s/K_n (Newton in ln r), E → K_n (exact:
//!    E ∝ K_n), then (σ_t, UCS) → (n_b, β = s_b/n_b) by Newton–Broyden in logarithms
//!    (`newton`) — the parameters without a target held at the scene's.
//! 4. **The beam's peak** (`beam_peak`, when `peak` is a target): ρ_p = K_n/K_np by runs of
//!    the scene's beam with the fitted law, after the lab blocks.
//! 5. **The sensitivity** (`sensitivity`) S_ij = ∂ ln M_i/∂ ln q_j at the fit, by forward
//!    differences on the same packing where no identity gives it.
//! 6. **Outputs** (`report`): `calibration.json`, `particles_law.toml` (the fitted
//!    `[particles.law]` to paste into the scene), a table.
//!
//! ## Symbols
//!
//! | symbol | code | meaning | unit |
//! |---|---|---|---|
//! | M, M* | `measured`, `targets` | a macro-property (E, ν, σ_t, UCS) and its target | MPa, – |
//! | q | `Parameter` | a fitted micro-parameter: K_n, r, n_b, β | MPa, –, N/mm, – |
//! | r | `ks_ratio` | K_s/K_n | – |
//! | β | `sb_ratio` | s_b/n_b | – |
//! | ρ_p | `knp_ratio` | K_n/K_np (held, or fitted to the beam's peak: `beam_peak`) | – |
//! | S_ij | `sensitivity` | ∂ ln M_i/∂ ln q_j, the other q held | – |
//! | h | `step` | finite-difference step in ln q | – |
//! | tol | `tolerance` | convergence: \|ln M − ln M*\| ≤ tol for every target | – |

pub mod beam_peak;
pub mod fit;
pub mod lab_runs;
pub mod micro;
pub mod newton;
pub mod report;
pub mod sensitivity;
pub mod target;

use crate::bpm::contact::ContactLaw;
use crate::bpm::genesis::pack_cell;
use crate::bpm::lab::LabSample;
use crate::bpm::specimen::RectangleSpec;
use crate::error::{Error, Result};
use crate::scene::particles::ParticleScene;
use beam_peak::{fit_peak, BeamRun, PeakFit};
use fit::{fit, FitSettings, Fitted};
use lab_runs::{LabRun, LabRuns, LabSettings};
use micro::Micro;
use sensitivity::{sensitivity, Entry};
use serde::Serialize;
use std::time::Instant;
use target::{Property, Targets};

/// What `fpz calibrate-bpm` was asked.
#[derive(Clone, Debug, PartialEq)]
pub struct Options {
    pub targets: Targets,
    /// The lab sample's width and height (mm).
    pub sample: [f64; 2],
    pub fit: FitSettings,
    /// Nominal strain per step of direct tension and uniaxial compression (None: the
    /// standard 2e-8 and 1e-7 of `LabSettings::standard`).
    pub tension_rate: Option<f64>,
    pub compression_rate: Option<f64>,
}

/// What happened so far (for a progress line).
pub enum Progress<'a> {
    /// The sample was cut from the packed cell.
    Packed(&'a SampleSummary),
    /// A lab run ended.
    Run(&'a LabRun),
    /// A beam run of the peak's block ended.
    Beam(&'a BeamRun),
}

/// The packed sample.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SampleSummary {
    pub width_mm: f64,
    pub height_mm: f64,
    pub disks: usize,
    pub bonds: usize,
    /// Z = 2 bonds / disks.
    pub coordination: f64,
    /// φ_m, the material's solid fraction.
    pub solid_fraction: f64,
    /// Genesis of the cell: its disks, Love pressure, steps, seconds (0 if not packed here).
    pub cell_disks: usize,
    pub cell_pressure_mpa: f64,
    pub genesis_steps: usize,
    pub genesis_seconds: f64,
}

impl SampleSummary {
    pub fn of(sample: &LabSample) -> SampleSummary {
        let bonds = sample.contacts.history.iter().filter(|h| h.bonded).count();
        let disks = sample.particles.len();
        SampleSummary {
            width_mm: sample.width,
            height_mm: sample.height,
            disks,
            bonds,
            coordination: 2.0 * bonds as f64 / disks.max(1) as f64,
            solid_fraction: sample.solid_fraction,
            cell_disks: 0,
            cell_pressure_mpa: f64::NAN,
            genesis_steps: 0,
            genesis_seconds: 0.0,
        }
    }
}

/// A finished calibration.
#[derive(Clone, Debug, PartialEq)]
pub struct Calibration {
    pub title: String,
    pub sample: SampleSummary,
    pub targets: Targets,
    /// The scene's parameters (the fit's start) and the fitted ones.
    pub start: Micro,
    pub fitted: Fitted,
    /// The properties measured at the fit (the targets and E, ν).
    pub reached: [Option<f64>; 4],
    pub sensitivity: Vec<Entry>,
    pub settings: FitSettings,
    pub runs: Vec<LabRun>,
    /// The beam's peak block (with `peak` as a target).
    pub beam: Option<PeakFit>,
    /// The genesis stiffness the packing was made with (MPa; None for a given sample).
    pub genesis_stiffness: Option<f64>,
    pub seconds: f64,
}

/// Calibrate on the lab sample of a particle scene (see the module documentation).
pub fn calibrate(
    scene: &ParticleScene,
    opts: &Options,
    progress: &mut dyn FnMut(&Progress),
) -> Result<Calibration> {
    let t = Instant::now();
    // One packing throughout: genesis packs with the scene's K_n (its genesis stiffness, or
    // its law's), whatever K_n the fit gives the law, so the lab sample and every beam run of
    // the peak's block are cut from the same realization of the cell.
    let mut scene = scene.clone();
    let kg = scene
        .particles
        .genesis
        .stiffness
        .unwrap_or(scene.particles.law.kn);
    scene.particles.genesis.stiffness = Some(kg);
    let scene = &scene;
    let plan = crate::run::particles::plan(scene)?;
    let [width, height] = opts.sample;
    let r_max = scene.particles.r_max.0;
    if !(width.is_finite() && height.is_finite() && width > 0.0 && height > 0.0) {
        return Err(Error::input(format!(
            "--sample: the sample's width and height must be > 0, got {width} × {height} mm"
        )));
    }
    if width.min(height) < 8.0 * r_max {
        return Err(Error::input(format!(
            "--sample: {width} × {height} mm is too small for disks of radius up to {r_max} mm \
             (each side at least 8 r_max = {} mm: grips of 3 r_max and a window between)",
            8.0 * r_max
        )));
    }
    let settings = lab_settings(r_max, opts);
    let cell = pack_cell(&plan.cell, &plan.genesis_law)?;
    let sample = LabSample::packed(
        &cell,
        &RectangleSpec {
            width,
            height,
            gap_tolerance: scene.gap_tolerance(),
            min_contacts: scene.particles.genesis.min_contacts,
            density: scene.particles.density.0,
            thickness: 1.0,
        },
    )?;
    let summary = SampleSummary {
        cell_disks: cell.particles.len(),
        cell_pressure_mpa: cell.pressure,
        genesis_steps: cell.steps,
        genesis_seconds: t.elapsed().as_secs_f64(),
        ..SampleSummary::of(&sample)
    };
    progress(&Progress::Packed(&summary));
    let mut c = calibrate_sample(
        sample,
        settings,
        &plan.law,
        &opts.targets,
        &opts.fit,
        progress,
    )?;
    if let Some(p) = opts.targets.peak_n {
        let threads = rayon::current_num_threads();
        let beam = fit_peak(scene, &c.fitted.micro, p, &opts.fit, threads, &mut |r| {
            progress(&Progress::Beam(r))
        })?;
        c.fitted.micro.knp_ratio = beam.knp_ratio;
        c.beam = Some(beam);
    }
    c.title = scene.title.clone();
    c.genesis_stiffness = Some(kg.0);
    c.sample = summary;
    c.seconds = t.elapsed().as_secs_f64();
    Ok(c)
}

/// The lab settings of `opts` for disks of largest radius r_max.
pub fn lab_settings(r_max: f64, opts: &Options) -> LabSettings {
    let mut s = LabSettings::standard(r_max);
    if let Some(r) = opts.tension_rate {
        s.tension.strain_per_step = r;
    }
    if let Some(r) = opts.compression_rate {
        s.compression.strain_per_step = r;
    }
    s
}

/// Calibrate on a given sample, starting from `start`'s parameters.
pub fn calibrate_sample(
    sample: LabSample,
    settings: LabSettings,
    start: &ContactLaw,
    targets: &Targets,
    fit_settings: &FitSettings,
    progress: &mut dyn FnMut(&Progress),
) -> Result<Calibration> {
    let t = Instant::now();
    let summary = SampleSummary::of(&sample);
    let start = Micro::of_law(start);
    let mut runs = LabRuns::new(sample, settings, |r: &LabRun| progress(&Progress::Run(r)));
    let fitted = fit(&mut runs, &start, targets, fit_settings)?;
    let mut rows = vec![Property::E, Property::Nu];
    rows.extend(
        [Property::SigmaT, Property::Ucs]
            .into_iter()
            .filter(|&p| targets.get(p).is_some()),
    );
    let (entries, reached) = sensitivity(&mut runs, &fitted.micro, &rows, fit_settings.step)?;
    Ok(Calibration {
        title: String::new(),
        sample: summary,
        targets: *targets,
        start,
        fitted,
        reached,
        sensitivity: entries,
        settings: *fit_settings,
        runs: runs.runs,
        beam: None,
        genesis_stiffness: None,
        seconds: t.elapsed().as_secs_f64(),
    })
}
