//! `fpz calibrate-bpm`: fit a particle scene's contact law to target macro-properties by lab
//! tests of one packed sample; the fitted `[particles.law]` on stdout, each lab run and the
//! table on stderr, `calibration.json` and `particles_law.toml` in OUT.

use fpz::calibrate_bpm::fit::FitSettings;
use fpz::calibrate_bpm::lab_runs::LabTest;
use fpz::calibrate_bpm::target::Targets;
use fpz::calibrate_bpm::{calibrate, Options, Progress};
use fpz::error::{Error, Result};
use fpz::scene::SceneKind;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

#[derive(clap::Args)]
#[command(after_help = "Examples:
  fpz calibrate-bpm scenes/cn5-1-bpm.toml --target e=7.0GPa,nu=0.25,sigma_t=3.8MPa,ucs=31.6MPa
  fpz calibrate-bpm scenes/cn5-1-bpm.toml --target e=7GPa,nu=0.25 --sample 20x40 -o cal
  fpz calibrate-bpm scenes/cn5-1-bpm.toml --target sigma_t=3.8MPa,peak=1498N  # K_np by beam runs")]
pub struct CalibrateBpmArgs {
    /// Particle scene (TOML with a [particles] table): its genesis packs the sample once.
    scene: PathBuf,
    /// Targets KEY=VALUE,…: e (E), nu (ν), sigma_t (direct tensile strength), ucs (uniaxial
    /// compressive strength); values with units as in scenes (7.0GPa, 3.8MPa, 0.25).
    #[arg(long)]
    target: String,
    /// The lab sample W×H in mm.
    #[arg(long, default_value = "40x80")]
    sample: String,
    /// Converged when every target is within this relative error.
    #[arg(long, default_value_t = 5e-3)]
    tolerance: f64,
    /// Finite-difference step in ln(parameter) of the Jacobians and the sensitivity.
    #[arg(long, default_value_t = 0.05)]
    step: f64,
    /// Newton iterations per block of the fit.
    #[arg(long, default_value_t = 10)]
    max_iterations: usize,
    /// Nominal strain per step of direct tension (default 2e-8).
    #[arg(long)]
    tension_rate: Option<f64>,
    /// Nominal strain per step of uniaxial compression (default 1e-7).
    #[arg(long)]
    compression_rate: Option<f64>,
    /// Output directory (calibration.json, particles_law.toml).
    #[arg(short, long, default_value = "calibration-bpm")]
    out: PathBuf,
    #[arg(long)]
    threads: Option<usize>,
}

/// "40x80" (or "40×80", "40 x 80") → [40, 80] mm.
fn parse_sample(text: &str) -> Result<[f64; 2]> {
    let bad = || {
        Error::input(format!(
            "--sample: '{text}' is not WIDTHxHEIGHT in mm (e.g. 40x80)"
        ))
    };
    let (w, h) = text.split_once(['x', 'X', '×']).ok_or_else(bad)?;
    let w: f64 = w.trim().parse().map_err(|_| bad())?;
    let h: f64 = h.trim().parse().map_err(|_| bad())?;
    Ok([w, h])
}

fn check_positive(name: &str, v: f64) -> Result<()> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(Error::input(format!("--{name} must be > 0, got {v}")))
    }
}

pub fn execute(a: CalibrateBpmArgs) -> Result<ExitCode> {
    let targets = Targets::parse(&a.target)?;
    let sample = parse_sample(&a.sample)?;
    check_positive("tolerance", a.tolerance)?;
    check_positive("step", a.step)?;
    for (name, r) in [
        ("tension-rate", a.tension_rate),
        ("compression-rate", a.compression_rate),
    ] {
        if let Some(r) = r {
            check_positive(name, r)?;
        }
    }
    let scene = match SceneKind::load(&a.scene)? {
        SceneKind::Particles(s) => s,
        SceneKind::Continuum(_) => {
            return Err(Error::input(format!(
                "{}: not a particle scene (no [particles] table); calibrate-bpm fits a bonded \
                 particle model's contact law (`fpz calibrate` fits an FE scene)",
                a.scene.display()
            )))
        }
    };
    let opts = Options {
        targets,
        sample,
        fit: FitSettings {
            tolerance: a.tolerance,
            step: a.step,
            max_iterations: a.max_iterations,
        },
        tension_rate: a.tension_rate,
        compression_rate: a.compression_rate,
    };
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(super::threads_or_all_cores(a.threads))
        .build()
        .map_err(|e| Error::Numerical(format!("cannot start the threads: {e}")))?;
    let cal = pool.install(|| calibrate(&scene, &opts, &mut print_progress))?;
    cal.write(&a.out)?;
    eprintln!("\n{}", cal.table());
    print!("{}", cal.snippet());
    eprintln!("fpz: wrote {}", Path::new(&a.out).display());
    if cal.reached_all() {
        Ok(ExitCode::SUCCESS)
    } else {
        eprintln!("fpz: calibrate-bpm: not every target was reached within the tolerance");
        Ok(ExitCode::from(1))
    }
}

/// One line on stderr for the packed sample and for each lab run.
fn print_progress(p: &Progress) {
    match p {
        Progress::Packed(s) => eprintln!(
            "calibrate-bpm: packed {} disks ({} steps, {:.0} s); sample {:.2} × {:.2} mm, {} \
             disks, {} bonds (Z = {:.2})",
            s.cell_disks,
            s.genesis_steps,
            s.genesis_seconds,
            s.width_mm,
            s.height_mm,
            s.disks,
            s.bonds,
            s.coordination
        ),
        Progress::Run(r) => {
            let m = &r.micro;
            let what = match r.test {
                LabTest::Elastic => "elastic",
                LabTest::Tension => "tension",
                LabTest::Compression => "compression",
            };
            let measured: Vec<String> = r
                .measured
                .iter()
                .map(|(p, v)| format!("{} = {v:.5}", p.key()))
                .collect();
            eprintln!(
                "calibrate-bpm: {what:<11} K_n = {:.1} MPa, K_s/K_n = {:.4}, n_b = {:.4} N/mm, \
                 s_b/n_b = {:.3} → {} ({} steps, {:.1} s)",
                m.kn,
                m.ks_ratio,
                m.nb,
                m.sb_ratio,
                measured.join(", "),
                r.steps,
                r.seconds
            );
        }
        Progress::Beam(b) => eprintln!(
            "calibrate-bpm: beam        K_n/K_np = {:.2} → peak {:.1} N at CMOD {} mm ({:.0} s)",
            b.knp_ratio,
            b.peak_n,
            b.cmod_at_peak_mm.map_or("–".into(), |c| format!("{c:.5}")),
            b.seconds
        ),
    }
}
