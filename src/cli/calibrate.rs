//! `fpz calibrate`: fit the cohesive law to a target, print the fit's JSON on stdout and each
//! forward run and fitted shape on stderr.

use super::scene_arg::load_scene;
use super::threads_or_all_cores as threads;
use fpz::calibrate::assumption::Assumption;
use fpz::calibrate::{Progress, Target};
use fpz::error::Result;
use std::path::PathBuf;

#[derive(clap::Args)]
#[command(after_help = "Examples:
  fpz calibrate --target-peak 1473                       # CN5-1, l_ch kept at the scene's
  fpz calibrate --target-peak 1473 --fix gf=0.052        # G_F fixed, f_t fitted
  fpz calibrate scenes/cn5-1.toml --curve measured.csv --laws linear,bilinear --h-min 2")]
pub struct CalibrateArgs {
    /// Scene file (TOML) or builtin:cn5-1. Default: builtin:cn5-1.
    scene: Option<String>,
    /// Target peak load (N).
    #[arg(long)]
    target_peak: Option<f64>,
    /// Measured load–CMOD curve: CSV with columns load_N, cmod_mm (fpz's curve.csv).
    #[arg(long)]
    curve: Option<PathBuf>,
    /// Law shapes to try, comma separated (linear, bilinear, exponential). Default: the scene's.
    #[arg(long, value_delimiter = ',')]
    laws: Vec<String>,
    /// Tie one parameter: gf=VALUE (N/mm or with unit), ft=VALUE (MPa), or lch.
    #[arg(long)]
    fix: Option<String>,
    /// Element size on the ligament for the forward runs (generated meshes).
    #[arg(long)]
    h_min: Option<f64>,
    /// Mesh file for the forward runs instead of the scene's mesh.
    #[arg(long)]
    mesh: Option<PathBuf>,
    /// CMOD step of the forward runs (mm). Default: the scene's analysis.step.
    #[arg(long)]
    step: Option<f64>,
    /// Levenberg–Marquardt iterations per law shape.
    #[arg(long, default_value_t = 12)]
    max_iterations: usize,
    /// Output directory (calibration.json, calibration.svg).
    #[arg(short, long, default_value = "calibration")]
    out: PathBuf,
    #[arg(long)]
    threads: Option<usize>,
}

pub fn execute(a: CalibrateArgs) -> Result<()> {
    let mut scene = load_scene(a.scene.as_deref())?;
    fpz::calibrate::mesh_choice::choose_mesh(&mut scene, a.h_min, a.mesh)?;
    let target = Target {
        peak_n: a.target_peak,
        curve: match a.curve {
            Some(p) => Some((
                fpz::calibrate::target::read_curve(&p)?,
                p.display().to_string(),
            )),
            None => None,
        },
    };
    let opts = fpz::calibrate::Options {
        target,
        laws: a.laws,
        fix: a.fix.as_deref().map(Assumption::parse).transpose()?,
        step: a.step,
        max_iterations: a.max_iterations,
        threads: threads(a.threads),
    };
    let cal = fpz::calibrate::calibrate_with_progress(&scene, &opts, &mut print_progress)?;
    cal.write(
        &a.out,
        &format!("{}: calibrated load–CMOD curve", scene.title),
    )?;
    println!(
        "{}",
        serde_json::to_string_pretty(&cal.to_json()).expect("json")
    );
    eprintln!("fpz: wrote {}", a.out.display());
    Ok(())
}

/// One line on stderr per forward run of a fit and per fitted law shape.
fn print_progress(p: &Progress) {
    match *p {
        Progress::Run {
            run,
            law,
            ft_mpa: ft,
            gf_n_per_mm: gf,
            peak_n,
            rms_n,
        } => eprintln!(
            "calibrate: run {run:3} {law:<11} f_t = {ft:.5} MPa, G_F = {:.4} N/m → peak {peak_n:.1} N, RMS {rms_n:.3} N",
            1e3 * gf,
        ),
        Progress::Fitted {
            law,
            ft_mpa: ft,
            gf_n_per_mm: gf,
            rms_n,
            iterations,
        } => eprintln!(
            "calibrate: {law}: f_t = {ft:.5} MPa, G_F = {:.4} N/m, RMS {rms_n:.3} N ({iterations} LM iterations)",
            1e3 * gf,
        ),
    }
}
