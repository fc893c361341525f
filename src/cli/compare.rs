//! `fpz compare RUN_DIR --measured FILE…`: a finished run against measured displacement
//! fields; the report's JSON on stdout.

use super::measured_args::ImportArgs;
use super::run_dir_args::{default_states, range};
use fpz::error::Result;
use fpz::results::compare::{run_compare, CompareOptions};
use fpz::results::profiles::parse_values;
use std::path::PathBuf;

/// `fpz compare RUN_DIR --measured FILE …`
#[derive(clap::Args, Debug)]
#[command(after_help = "Examples:
  fpz compare out --measured dic_increment.csv --rigid
  fpz compare out --measured DIC=dic_0.9.csv,dic_peak.csv --measured BPM=bpm.vtu --lines y=3.9,8.7
  fpz compare out --measured img.txt --px-size 0.030 --origin 512,980 --flip-y")]
pub struct CompareArgs {
    /// A finished run directory (from `fpz solve`).
    run_dir: PathBuf,
    /// A measured source: [LABEL=]FILE (an increment) or [LABEL=]A,B (two states, B − A).
    /// CSV/plain tables (x y u v [exx eyy exy]) or VTK (.vtu/.vtk/.vtp). Repeatable.
    #[arg(long, required = true)]
    measured: Vec<String>,
    /// Output directory (default RUN_DIR/compare).
    #[arg(short, long)]
    out: Option<PathBuf>,
    #[arg(long)]
    from: Option<String>,
    #[arg(long)]
    to: Option<String>,
    /// Remove a least-squares rigid motion t + ω × x from measured − model.
    #[arg(long)]
    rigid: bool,
    /// Lines y=… (mm); default every distinct measured row.
    #[arg(long)]
    lines: Option<String>,
    /// Half-height of a line's band (mm; default half the measured row spacing).
    #[arg(long)]
    line_tol: Option<f64>,
    /// Band on each side of the centre line for the measured jump (mm).
    #[arg(long, default_value_t = 2.0)]
    jump_band: f64,
    /// Only measured points with x in lo,hi (mm, model frame).
    #[arg(long, allow_hyphen_values = true)]
    xrange: Option<String>,
    #[command(flatten)]
    import: ImportArgs,
}

pub fn execute(a: CompareArgs) -> Result<()> {
    let (f, t) = default_states(&a.run_dir);
    let o = CompareOptions {
        from: a.from.unwrap_or_else(|| f.into()),
        to: a.to.unwrap_or_else(|| t.into()),
        sources: a.measured,
        import: a.import.options()?,
        rigid: a.rigid,
        lines: a
            .lines
            .as_deref()
            .map(|l| parse_values(l, 'y'))
            .transpose()?,
        line_tol: a.line_tol,
        jump_band: a.jump_band,
        xrange: a
            .xrange
            .as_deref()
            .map(|r| range(r, "--xrange"))
            .transpose()?,
    };
    let out = a.out.unwrap_or_else(|| a.run_dir.join("compare"));
    let report = run_compare(&a.run_dir, &out, &o)?;
    println!("{}", serde_json::to_string_pretty(&report).expect("json"));
    eprintln!("fpz: wrote {}", out.display());
    Ok(())
}
