//! `fpz systems --fe FE_RUN --bpm BPM_RUN --dic A,B -o OUT`: the three systems of one specimen
//! side by side and each one's verdict at peak; the JSON on stdout.

use super::measured_args::ImportArgs;
use super::run_dir_args::range;
use fpz::error::Result;
use fpz::results::profiles::parse_values;
use fpz::results::systems::{run_systems, SystemsOptions};
use std::path::PathBuf;

/// `fpz systems --fe FE_RUN --bpm BPM_RUN --dic [LABEL=]A,B -o OUT`
#[derive(clap::Args, Debug)]
#[command(after_help = "Examples:
  fpz systems --fe fe_run --bpm bpm_run --dic dic_0.9.csv,dic_peak.csv -o systems
  fpz systems --fe fe_run --bpm bpm_run --dic seq/dic_0003.csv,seq/dic_0007.csv --px-size 0.030 \\
      --origin 800,1190 --flip-y --lines y=3.9,8.7,15.9,30.3 -o systems")]
pub struct SystemsArgs {
    /// The FE run directory (from `fpz solve` of a cohesive scene).
    #[arg(long)]
    fe: PathBuf,
    /// The bonded particle model run directory (from `fpz solve` of a particle scene).
    #[arg(long)]
    bpm: PathBuf,
    /// The DIC data: [LABEL=]A,B (two states, B − A; B gives the opening) or [LABEL=]FILE (an
    /// increment). CSV/plain tables (x y u v …) or VTK, as `fpz compare --measured` reads.
    #[arg(long)]
    dic: String,
    /// DIC's load–CMOD record: a CSV whose header names load_N and cmod_mm.
    #[arg(long)]
    dic_curve: Option<PathBuf>,
    /// Output directory: comparison.json and report.html.
    #[arg(short, long)]
    out: PathBuf,
    /// The earlier state of each run, by its own curve (default 0.9pre).
    #[arg(long, default_value = "0.9pre")]
    from: String,
    /// The later state of each run (default peak).
    #[arg(long, default_value = "peak")]
    to: String,
    /// Lines y=… (mm; default the seed's 3.9, 8.7, 15.9, 30.3).
    #[arg(long)]
    lines: Option<String>,
    /// Half-height of a line's band of DIC points (mm; default half the DIC row spacing).
    #[arg(long)]
    line_tol: Option<f64>,
    /// Band on each side of the crack for the DIC jump (mm; the BPM's: max(this, 3 bins)).
    #[arg(long, default_value_t = 2.0)]
    jump_band: f64,
    /// Remove the least-squares rigid motion of DIC − FE and of DIC − BPM.
    #[arg(long)]
    rigid: bool,
    /// Only DIC points with x in lo,hi (mm, model frame); also the panels' x range.
    #[arg(long, allow_hyphen_values = true)]
    xrange: Option<String>,
    #[command(flatten)]
    import: ImportArgs,
}

pub fn execute(a: SystemsArgs) -> Result<()> {
    let o = SystemsOptions {
        fe: a.fe,
        bpm: a.bpm,
        dic: a.dic,
        dic_curve: a.dic_curve,
        from: a.from,
        to: a.to,
        lines: a
            .lines
            .as_deref()
            .map(|l| parse_values(l, 'y'))
            .transpose()?
            .unwrap_or_default(),
        import: a.import.options()?,
        rigid: a.rigid,
        line_tol: a.line_tol,
        jump_band: a.jump_band,
        xrange: a
            .xrange
            .as_deref()
            .map(|r| range(r, "--xrange"))
            .transpose()?,
    };
    let report = run_systems(&o, &a.out)?;
    println!("{}", serde_json::to_string_pretty(&report).expect("json"));
    eprintln!("fpz: wrote {}", a.out.display());
    Ok(())
}
