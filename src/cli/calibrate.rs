//! `fpz calibrate`: fit the cohesive law to a target, print the fit's JSON on stdout and each
//! forward run and fitted shape on stderr.

use super::measured_args::ImportArgs;
use super::scene_arg::load_scene;
use super::threads_or_all_cores as threads;
use fpz::calibrate::assumption::Assumption;
use fpz::calibrate::fields::{FieldTargets, Noise};
use fpz::calibrate::{Progress, Target};
use fpz::error::{Error, Result};
use fpz::results::compare::{load_source, CompareOptions};
use fpz::results::particle_run::DEFAULT_LINES;
use fpz::results::profiles::parse_values;
use fpz::units::{parse, Dimension};
use std::path::PathBuf;

#[derive(clap::Args)]
#[command(after_help = "Examples:
  fpz calibrate --target-peak 1473                       # CN5-1, l_ch kept at the scene's
  fpz calibrate --target-peak 1473 --fix gf=0.052        # G_F fixed, f_t fitted
  fpz calibrate scenes/cn5-1.toml --curve measured.csv --laws linear,bilinear --h-min 2
  fpz calibrate --measured DIC=dic_0.9.csv,dic_peak.csv --noise 0.6um --target-peak 1473
  fpz calibrate --measured BPM=bpm_run --noise 0.5um --free e
  fpz calibrate --measured DIC=dic_0.9.csv,dic_peak.csv --noise dic --target-peak 1473")]
pub struct CalibrateArgs {
    /// Scene file (TOML) or builtin:cn5-1. Default: builtin:cn5-1.
    scene: Option<String>,
    /// Target peak load (N).
    #[arg(long)]
    target_peak: Option<f64>,
    /// Measured load–CMOD curve: CSV with columns load_N, cmod_mm (fpz's curve.csv).
    #[arg(long)]
    curve: Option<PathBuf>,
    /// Measured displacement fields: [LABEL=]FILE (an increment), [LABEL=]A,B (two states,
    /// B − A; DIC tables or `fpz dic` output) or [LABEL=]DIR (a BPM run). Repeatable.
    #[arg(long)]
    measured: Vec<String>,
    /// The earlier state of the measured fields, as a load fraction of the peak.
    #[arg(long, default_value = "0.9pre")]
    from: String,
    /// The later state of the measured fields.
    #[arg(long, default_value = "peak")]
    to: String,
    /// Standard deviation of one measured displacement component (e.g. 0.6um; mm without a
    /// unit), or `dic`: each point's own, from the files' std column (fpz dic's prediction).
    /// Needed with --measured.
    #[arg(long)]
    noise: Option<String>,
    /// Standard deviation of a measured load (N), with --measured. Default: 1 % of the largest
    /// target load.
    #[arg(long)]
    load_noise: Option<f64>,
    /// Lines y=… (mm) for the residual report per line.
    #[arg(long)]
    lines: Option<String>,
    /// Parameters to fit besides the law's: e (Young's modulus, a factor on every material's).
    #[arg(long, value_delimiter = ',')]
    free: Vec<String>,
    #[command(flatten)]
    import: ImportArgs,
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
    fpz::calibrate::mesh_choice::choose_mesh(&mut scene, a.h_min, a.mesh.clone())?;
    let free_young = match a.free.iter().map(|s| s.trim()).collect::<Vec<_>>()[..] {
        [] => false,
        ["e" | "E"] => true,
        _ => {
            return Err(Error::input(format!(
                "--free `{}`: the parameter that can be freed is e (Young's modulus)",
                a.free.join(",")
            )))
        }
    };
    let target = Target {
        peak_n: a.target_peak,
        curve: match &a.curve {
            Some(p) => Some((
                fpz::calibrate::target::read_curve(p)?,
                p.display().to_string(),
            )),
            None => None,
        },
        fields: field_targets(&a)?,
        load_noise_n: a.load_noise,
    };
    let opts = fpz::calibrate::Options {
        target,
        laws: a.laws,
        fix: a.fix.as_deref().map(Assumption::parse).transpose()?,
        step: a.step,
        max_iterations: a.max_iterations,
        threads: threads(a.threads),
        free_young,
    };
    let cal = fpz::calibrate::calibrate_with_progress(&scene, &opts, &mut print_progress)?;
    print_uncertainty(cal.best());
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

/// The measured fields of `--measured`, read as `fpz compare` reads them.
fn field_targets(a: &CalibrateArgs) -> Result<Option<FieldTargets>> {
    if a.measured.is_empty() {
        return Ok(None);
    }
    let noise = a.noise.as_deref().ok_or_else(|| {
        Error::input(
            "--measured needs --noise: the standard deviation of one measured displacement \
             component (e.g. --noise 0.6um), or --noise dic for each point's own from fpz \
             dic's std column",
        )
    })?;
    let noise = match noise.trim() {
        "dic" => Noise::Predicted,
        text => Noise::Given(
            parse(text, Dimension::Length).map_err(|e| Error::input(format!("--noise: {e}")))?,
        ),
    };
    let lines = match a.lines.as_deref() {
        Some(l) => parse_values(l, 'y')?,
        None => DEFAULT_LINES.to_vec(),
    };
    let o = CompareOptions {
        from: a.from.clone(),
        to: a.to.clone(),
        sources: a.measured.clone(),
        import: a.import.options()?,
        rigid: true,
        lines: Some(lines.clone()),
        line_tol: None,
        jump_band: 2.0,
        xrange: None,
    };
    let sources = a
        .measured
        .iter()
        .map(|s| load_source(s, &o))
        .collect::<Result<_>>()?;
    Ok(Some(FieldTargets {
        sources,
        from: (a.from.clone(), a.from.parse()?),
        to: (a.to.clone(), a.to.parse()?),
        noise,
        lines,
    }))
}

/// The fitted parameters' standard errors and correlation, and what the data cannot tell.
fn print_uncertainty(fit: &fpz::calibrate::LawFit) {
    let Some(f) = &fit.fields else { return };
    for s in &f.sources {
        eprintln!(
            "calibrate: {}: {} points ({} outside the mesh), RMS misfit Δu_x {:.3} µm, Δu_y {:.3} µm",
            s.label,
            s.points,
            s.points_outside_mesh,
            1e3 * s.rms_dux_mm,
            1e3 * s.rms_duy_mm
        );
    }
    match &f.uncertainty {
        Ok(u) => {
            let errors: Vec<String> = (u.parameters.iter())
                .zip(
                    u.relative_standard_error
                        .iter()
                        .zip(&u.relative_standard_error_scaled),
                )
                .map(|(p, (e, scaled))| match e == scaled {
                    true => format!("{p} ± {:.2} %", 100.0 * e),
                    false => format!(
                        "{p} ± {:.2} % (scaled ± {:.2} %)",
                        100.0 * e,
                        100.0 * scaled
                    ),
                })
                .collect();
            eprintln!(
                "calibrate: standard errors {} (χ²/ν = {:.3}, ν = {})",
                errors.join(", "),
                u.reduced_chi_square,
                u.degrees_of_freedom
            );
            for n in &u.notes {
                eprintln!("calibrate: note: {n}");
            }
        }
        Err(why) => eprintln!("calibrate: no standard errors: {why}"),
    }
    for x in &f.fixed {
        eprintln!("calibrate: fixed: {x}");
    }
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
            "calibrate: run {run:3} {law:<11} f_t = {ft:.5} MPa, G_F = {:.4} N/m → peak {peak_n:.1} N{}",
            1e3 * gf,
            load_rms(rms_n),
        ),
        Progress::Fitted {
            law,
            ft_mpa: ft,
            gf_n_per_mm: gf,
            rms_n,
            iterations,
        } => eprintln!(
            "calibrate: {law}: f_t = {ft:.5} MPa, G_F = {:.4} N/m{} ({iterations} LM iterations)",
            1e3 * gf,
            load_rms(rms_n),
        ),
    }
}

/// ", RMS … N" of the load residuals, or nothing when the target has none.
fn load_rms(rms_n: f64) -> String {
    if rms_n.is_nan() {
        String::new()
    } else {
        format!(", RMS {rms_n:.3} N")
    }
}
