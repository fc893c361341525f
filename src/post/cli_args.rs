//! Command-line arguments of `fpz profile` and `fpz compare` (clap), and what each does:
//! parse the options, call [`crate::results::profiles::run_profile`] /
//! [`crate::results::compare::run_compare`], print the JSON report.

use std::path::PathBuf;

use crate::error::{Error, Result};
use crate::results::compare::{run_compare, CompareOptions};
use crate::results::measured::table::parse_unit;
use crate::results::measured::ImportOptions;
use crate::results::profiles::{parse_values, run_profile, ProfileOptions};

/// `fpz profile RUN_DIR …`
#[derive(clap::Args, Debug)]
#[command(after_help = "Examples:
  fpz profile out                                   # 0.9pre → peak, the seed's four lines
  fpz profile out --to 0.8post --lines y=3.9,15.9 --spacing 0.1
  fpz profile out --from step:10 --to step:20 --vertical x=0 -o prof")]
pub struct ProfileArgs {
    /// A finished run directory (from `fpz solve`).
    pub run_dir: PathBuf,
    /// Output directory (default RUN_DIR/profiles).
    #[arg(short, long)]
    pub out: Option<PathBuf>,
    /// Earlier state: zero, peak, final, <f>pre, <f>post, step:N (linear runs: zero).
    #[arg(long)]
    pub from: Option<String>,
    /// Later state (linear runs: final).
    #[arg(long)]
    pub to: Option<String>,
    /// Horizontal lines, y=… (mm).
    #[arg(long, default_value = "y=3.9,8.7,15.9,30.3")]
    pub lines: String,
    /// Vertical lines, x=… (mm).
    #[arg(long)]
    pub vertical: Option<String>,
    /// x range of horizontal lines, lo,hi (mm).
    #[arg(long, default_value = "-10,10", allow_hyphen_values = true)]
    pub xrange: String,
    /// y range of vertical lines, lo,hi (mm; default the mesh's).
    #[arg(long, allow_hyphen_values = true)]
    pub yrange: Option<String>,
    /// Distance between samples (mm).
    #[arg(long, default_value_t = 0.25)]
    pub spacing: f64,
}

fn range(text: &str, what: &str) -> Result<(f64, f64)> {
    let v = parse_values(text, ' ')?;
    match v[..] {
        [a, b] if a < b => Ok((a, b)),
        _ => Err(Error::input(format!(
            "{what} `{text}`: expected lo,hi with lo < hi"
        ))),
    }
}

/// The default states: 0.9pre → peak for a path-following run, zero → final for a linear one.
fn default_states(run_dir: &std::path::Path) -> (&'static str, &'static str) {
    if run_dir.join("curve.csv").exists() {
        ("0.9pre", "peak")
    } else {
        ("zero", "final")
    }
}

impl ProfileArgs {
    pub fn execute(self) -> Result<()> {
        let (f, t) = default_states(&self.run_dir);
        let o = ProfileOptions {
            from: self.from.unwrap_or_else(|| f.into()),
            to: self.to.unwrap_or_else(|| t.into()),
            horizontal: if self.lines.trim().is_empty() {
                Vec::new()
            } else {
                parse_values(&self.lines, 'y')?
            },
            vertical: match &self.vertical {
                Some(v) => parse_values(v, 'x')?,
                None => Vec::new(),
            },
            xrange: range(&self.xrange, "--xrange")?,
            yrange: self
                .yrange
                .as_deref()
                .map(|r| range(r, "--yrange"))
                .transpose()?,
            spacing: self.spacing,
        };
        let out = self.out.unwrap_or_else(|| self.run_dir.join("profiles"));
        let report = run_profile(&self.run_dir, &out, &o)?;
        println!("{}", serde_json::to_string_pretty(&report).expect("json"));
        eprintln!("fpz: wrote {}", out.display());
        Ok(())
    }
}

/// `fpz compare RUN_DIR --measured FILE …`
#[derive(clap::Args, Debug)]
#[command(after_help = "Examples:
  fpz compare out --measured dic_increment.csv --rigid
  fpz compare out --measured DIC=dic_0.9.csv,dic_peak.csv --measured BPM=bpm.vtu --lines y=3.9,8.7
  fpz compare out --measured img.txt --px-size 0.030 --origin 512,980 --flip-y")]
pub struct CompareArgs {
    /// A finished run directory (from `fpz solve`).
    pub run_dir: PathBuf,
    /// A measured source: [LABEL=]FILE (an increment) or [LABEL=]A,B (two states, B − A).
    /// CSV/plain tables (x y u v [exx eyy exy]) or VTK (.vtu/.vtk/.vtp). Repeatable.
    #[arg(long, required = true)]
    pub measured: Vec<String>,
    /// Output directory (default RUN_DIR/compare).
    #[arg(short, long)]
    pub out: Option<PathBuf>,
    #[arg(long)]
    pub from: Option<String>,
    #[arg(long)]
    pub to: Option<String>,
    /// Remove a least-squares rigid motion t + ω × x from measured − model.
    #[arg(long)]
    pub rigid: bool,
    /// Lines y=… (mm); default every distinct measured row.
    #[arg(long)]
    pub lines: Option<String>,
    /// Half-height of a line's band (mm; default half the measured row spacing).
    #[arg(long)]
    pub line_tol: Option<f64>,
    /// Band on each side of the centre line for the measured jump (mm).
    #[arg(long, default_value_t = 2.0)]
    pub jump_band: f64,
    /// Only measured points with x in lo,hi (mm, model frame).
    #[arg(long, allow_hyphen_values = true)]
    pub xrange: Option<String>,
    /// Millimetres per pixel for pixel data (the seed: 0.030).
    #[arg(long)]
    pub px_size: Option<f64>,
    /// Unit of columns whose header names none: mm, px, m, um.
    #[arg(long, default_value = "mm")]
    pub units: String,
    /// Where the model origin (mid-span, bottom face) lies in the file's coordinates: X0,Y0.
    #[arg(long, default_value = "0,0", allow_hyphen_values = true)]
    pub origin: String,
    /// The file's y axis points down (image rows).
    #[arg(long)]
    pub flip_y: bool,
}

impl CompareArgs {
    pub fn execute(self) -> Result<()> {
        let (f, t) = default_states(&self.run_dir);
        let origin = parse_values(&self.origin, ' ')?;
        let [x0, y0] = origin[..] else {
            return Err(Error::input(format!(
                "--origin `{}`: expected X0,Y0",
                self.origin
            )));
        };
        let o = CompareOptions {
            from: self.from.unwrap_or_else(|| f.into()),
            to: self.to.unwrap_or_else(|| t.into()),
            sources: self.measured,
            import: ImportOptions {
                px_size: self.px_size,
                origin: [x0, y0],
                flip_y: self.flip_y,
                unit: parse_unit(&self.units)?,
            },
            rigid: self.rigid,
            lines: self
                .lines
                .as_deref()
                .map(|l| parse_values(l, 'y'))
                .transpose()?,
            line_tol: self.line_tol,
            jump_band: self.jump_band,
            xrange: self
                .xrange
                .as_deref()
                .map(|r| range(r, "--xrange"))
                .transpose()?,
        };
        let out = self.out.unwrap_or_else(|| self.run_dir.join("compare"));
        let report = run_compare(&self.run_dir, &out, &o)?;
        println!("{}", serde_json::to_string_pretty(&report).expect("json"));
        eprintln!("fpz: wrote {}", out.display());
        Ok(())
    }
}
