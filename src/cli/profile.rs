//! `fpz profile RUN_DIR`: incremental displacement profiles of a finished run; the report's
//! JSON on stdout.

use super::run_dir_args::{default_states, range};
use fpz::error::Result;
use fpz::results::profiles::{parse_values, run_profile, ProfileOptions};
use std::path::PathBuf;

/// `fpz profile RUN_DIR …`
#[derive(clap::Args, Debug)]
#[command(after_help = "Examples:
  fpz profile out                                   # 0.9pre → peak, the seed's four lines
  fpz profile out --to 0.8post --lines y=3.9,15.9 --spacing 0.1
  fpz profile out --from step:10 --to step:20 --vertical x=0 -o prof")]
pub struct ProfileArgs {
    /// A finished run directory (from `fpz solve`).
    run_dir: PathBuf,
    /// Output directory (default RUN_DIR/profiles).
    #[arg(short, long)]
    out: Option<PathBuf>,
    /// Earlier state: zero, peak, final, <f>pre, <f>post, step:N (linear runs: zero).
    #[arg(long)]
    from: Option<String>,
    /// Later state (linear runs: final).
    #[arg(long)]
    to: Option<String>,
    /// Horizontal lines, y=… (mm).
    #[arg(long, default_value = "y=3.9,8.7,15.9,30.3")]
    lines: String,
    /// Vertical lines, x=… (mm).
    #[arg(long)]
    vertical: Option<String>,
    /// x range of horizontal lines, lo,hi (mm).
    #[arg(long, default_value = "-10,10", allow_hyphen_values = true)]
    xrange: String,
    /// y range of vertical lines, lo,hi (mm; default the mesh's).
    #[arg(long, allow_hyphen_values = true)]
    yrange: Option<String>,
    /// Distance between samples (mm).
    #[arg(long, default_value_t = 0.25)]
    spacing: f64,
}

pub fn execute(a: ProfileArgs) -> Result<()> {
    let (f, t) = default_states(&a.run_dir);
    let o = ProfileOptions {
        from: a.from.unwrap_or_else(|| f.into()),
        to: a.to.unwrap_or_else(|| t.into()),
        horizontal: if a.lines.trim().is_empty() {
            Vec::new()
        } else {
            parse_values(&a.lines, 'y')?
        },
        vertical: match &a.vertical {
            Some(v) => parse_values(v, 'x')?,
            None => Vec::new(),
        },
        xrange: range(&a.xrange, "--xrange")?,
        yrange: a
            .yrange
            .as_deref()
            .map(|r| range(r, "--yrange"))
            .transpose()?,
        spacing: a.spacing,
    };
    let out = a.out.unwrap_or_else(|| a.run_dir.join("profiles"));
    let report = run_profile(&a.run_dir, &out, &o)?;
    println!("{}", serde_json::to_string_pretty(&report).expect("json"));
    eprintln!("fpz: wrote {}", out.display());
    Ok(())
}
