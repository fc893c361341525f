//! `fpz dic REF CUR… [options]` correlates speckle images, `fpz dic synth …` renders a
//! synthetic pair; one line on stderr per file written.

use std::path::{Path, PathBuf};

use clap::{Args, Subcommand};
use fpz::dic::crack_line::CrackLine;
use fpz::dic::output::Calibration;
use fpz::dic::propagate::{DicField, DicSettings, Method};
use fpz::dic::quality::Status;
use fpz::dic::sequence::{correlate_sequence, SequenceOptions};
use fpz::dic::shape_function::ShapeFunction;
use fpz::dic::synth_pair::{synth_pair, SynthOptions};
use fpz::error::{Error, Result};

/// `fpz dic`: measure displacement fields from speckle images, or render synthetic ones.
#[derive(Args, Debug)]
#[command(
    args_conflicts_with_subcommands = true,
    subcommand_negates_reqs = true,
    after_help = "Examples:
  fpz dic synth --translate 0.25,0 --noise 0.01 --ref ref.png --cur cur.png
  fpz dic synth --star --noise 0.01 --ref star_ref.png --cur star_cur.png  # 4000 × 501
  fpz dic ref.png cur.png --subset 31 --step 10 -o dic.csv
  fpz dic ref.png cur.png --shape quadratic -o dic.csv                # curved fields
  fpz dic ref.png cur.png --crack-line 800,1190,800,400 -o dic.csv   # + dic_profile.csv
  fpz dic ref.png img1.png img2.png img3.png -o seq/                  # a load history"
)]
pub struct DicArgs {
    #[command(subcommand)]
    synth: Option<DicCommand>,
    #[command(flatten)]
    run: CorrelateArgs,
}

#[derive(Subcommand, Debug)]
enum DicCommand {
    /// Render a reference and a deformed speckle image with an exactly known displacement.
    Synth(SynthArgs),
}

#[derive(Args, Debug)]
struct CorrelateArgs {
    /// Reference image (8/16-bit grey PNG or TIFF).
    #[arg(required = true)]
    reference: Option<PathBuf>,
    /// Current image(s); several: a sequence (a load history).
    #[arg(required = true)]
    current: Vec<PathBuf>,
    /// Subset size m (odd, px).
    #[arg(long, default_value_t = 31)]
    subset: usize,
    /// Grid step (px).
    #[arg(long, default_value_t = 10)]
    step: usize,
    /// Search radius of the seeds' FFT search (px).
    #[arg(long, default_value_t = 20)]
    search: usize,
    /// Initial displacement guess for the seeds, "u,v" (px).
    #[arg(long, allow_hyphen_values = true)]
    guess: Option<String>,
    /// The fast option: integer ZNCC + 3-point Gaussian peak fit instead of IC-GN.
    #[arg(long)]
    fast: bool,
    /// IC-GN subset shape function: affine (6 parameters) or quadratic (12; follows fields
    /// that curve within a subset, at ≈ 1.9× the noise of the same subset).
    #[arg(long, default_value = "affine")]
    shape: String,
    /// Region of interest "x0,y0,x1,y1" (px).
    #[arg(long, allow_hyphen_values = true)]
    roi: Option<String>,
    /// Mask image (same size; grid points on zero pixels are skipped).
    #[arg(long)]
    mask: Option<PathBuf>,
    /// Quality gate: minimum ZNCC.
    #[arg(long, default_value_t = 0.9)]
    min_zncc: f64,
    /// Magnification (mm per px); with --origin-mm adds mm columns.
    #[arg(long)]
    mm_per_px: Option<f64>,
    /// Model position "x,y" (mm) of the centre of pixel (0, 0); model y up.
    #[arg(long, allow_hyphen_values = true)]
    origin_mm: Option<String>,
    /// A known crack line "x0,y0,x1,y1" (px, from the mouth to beyond the tip): writes the
    /// opening profile from split subsets to OUT_profile.csv.
    #[arg(long, allow_hyphen_values = true)]
    crack_line: Option<String>,
    /// Station spacing along the crack line (px).
    #[arg(long, default_value_t = 10.0)]
    crack_spacing: f64,
    /// Sequence mode: correlate each image with the previous one (increments) instead of
    /// with the reference (totals); also writes each reference point's accumulated total
    /// (OUT/NNNNN_name_total.csv).
    #[arg(long)]
    incremental: bool,
    /// Threads (default: all cores).
    #[arg(long)]
    threads: Option<usize>,
    /// Output CSV (one current image; a .vtu is written beside it) or directory (a sequence).
    #[arg(short, long)]
    out: Option<PathBuf>,
}

#[derive(Args, Debug)]
struct SynthArgs {
    /// Output reference image (.png / .tif).
    #[arg(long = "ref")]
    reference: PathBuf,
    /// Output deformed image(s) (.png / .tif): one per state of --step, comma separated.
    #[arg(long = "cur", value_delimiter = ',', required = true)]
    current: Vec<PathBuf>,
    /// Image width (px; default 1600, with --star 4000).
    #[arg(long)]
    width: Option<usize>,
    /// Image height (px; default 1200, with --star 501).
    #[arg(long)]
    height: Option<usize>,
    /// The DIC Challenge 2.0 star: v = 0.5 cos(2π (y − y_c)/P(x)) px, the period P growing
    /// linearly from 10 px (left edge) to 300 px (right edge), crest y_c the middle row.
    #[arg(long)]
    star: bool,
    /// Speckle size (px; twice the 1/e radius of a spot).
    #[arg(long, default_value_t = 5.0)]
    speckle: f64,
    /// Spots per px².
    #[arg(long, default_value_t = 0.015)]
    density: f64,
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Noise std as a fraction of the grey range (0.01 = 1 %).
    #[arg(long, default_value_t = 0.0)]
    noise: f64,
    /// Bit depth, 8 or 16.
    #[arg(long, default_value_t = 8)]
    bits: u8,
    /// Samples per pixel side for the area integration.
    #[arg(long, default_value_t = 3)]
    supersample: usize,
    /// Translation "u,v" (px).
    #[arg(long, allow_hyphen_values = true)]
    translate: Option<String>,
    /// Uniform strain "exx,eyy,exy" about the image centre.
    #[arg(long, allow_hyphen_values = true)]
    strain: Option<String>,
    /// Crack "x_line,y_tip,opening" (px): vertical, from the tip down to the bottom edge.
    #[arg(long, allow_hyphen_values = true)]
    crack: Option<String>,
    /// An fpz run directory (FE or bonded particle model): the field of one of its states.
    #[arg(long)]
    from_run: Option<PathBuf>,
    /// The state(s) of --from-run, comma separated, one per --cur image: step numbers, or
    /// peak, 0.9pre, 0.8post, final, step:N. All share the reference image.
    #[arg(
        long,
        visible_alias = "state",
        value_delimiter = ',',
        default_value = "0"
    )]
    step: Vec<String>,
    /// Magnification for --from-run (mm per px); the seed's camera: 0.03.
    #[arg(long, default_value_t = 0.03)]
    mm_per_px: f64,
    /// Model point "x,y" (mm) at the image centre for --from-run.
    #[arg(long, default_value = "0,18", allow_hyphen_values = true)]
    centre_mm: String,
    /// Displacement magnification for --from-run.
    #[arg(long, default_value_t = 1.0)]
    scale: f64,
}

pub fn execute(args: DicArgs) -> Result<()> {
    match args.synth {
        Some(DicCommand::Synth(s)) => synth(s),
        None => correlate(args.run),
    }
}

/// `N` comma-separated finite numbers; `what` names the option in the error.
fn numbers<const N: usize>(s: &str, what: &str) -> Result<[f64; N]> {
    let v: std::result::Result<Vec<f64>, _> = s.split(',').map(|t| t.trim().parse()).collect();
    match v {
        Ok(v) if v.len() == N && v.iter().all(|x| x.is_finite()) => {
            Ok(v.try_into().expect("length checked"))
        }
        _ => Err(Error::input(format!(
            "{what}: expected {N} comma-separated numbers, got '{s}'"
        ))),
    }
}

fn synth(a: SynthArgs) -> Result<()> {
    let o = SynthOptions {
        translate: a
            .translate
            .map(|t| numbers(&t, "--translate"))
            .transpose()?,
        strain: a.strain.map(|t| numbers(&t, "--strain")).transpose()?,
        crack: a.crack.map(|t| numbers(&t, "--crack")).transpose()?,
        centre_mm: numbers(&a.centre_mm, "--centre-mm")?,
        reference: a.reference,
        current: a.current,
        width: a.width.unwrap_or(if a.star { 4000 } else { 1600 }),
        height: a.height.unwrap_or(if a.star { 501 } else { 1200 }),
        star: a.star,
        speckle: a.speckle,
        density: a.density,
        seed: a.seed,
        noise: a.noise,
        bits: a.bits,
        supersample: a.supersample,
        from_run: a.from_run,
        states: a.step,
        mm_per_px: a.mm_per_px,
        scale: a.scale,
    };
    synth_pair(&o)?;
    eprintln!(
        "fpz: wrote {} and {}",
        o.reference.display(),
        o.current
            .iter()
            .map(|p| p.display().to_string())
            .collect::<Vec<_>>()
            .join(", ")
    );
    Ok(())
}

fn correlate(a: CorrelateArgs) -> Result<()> {
    let reference = a
        .reference
        .clone()
        .ok_or_else(|| Error::input("dic: a reference image is required"))?;
    if a.current.is_empty() {
        return Err(Error::input("dic: at least one current image is required"));
    }
    let o = SequenceOptions {
        reference,
        settings: settings(&a)?,
        calibration: calibration(a.mm_per_px, a.origin_mm.as_deref())?,
        crack_line: match &a.crack_line {
            Some(l) => {
                let [x0, y0, x1, y1] = numbers(l, "--crack-line")?;
                Some(CrackLine {
                    a: [x0, y0],
                    b: [x1, y1],
                })
            }
            None => None,
        },
        out: a.out.clone().unwrap_or_else(|| {
            PathBuf::from(if a.current.len() > 1 {
                "dic"
            } else {
                "dic.csv"
            })
        }),
        current: a.current,
        mask: a.mask,
        crack_spacing: a.crack_spacing,
        incremental: a.incremental,
        threads: super::threads_or_all_cores(a.threads),
    };
    correlate_sequence(&o, &mut report)
}

/// Subset, grid, search, method, gate, seed guess and region of interest.
fn settings(a: &CorrelateArgs) -> Result<DicSettings> {
    let shape = ShapeFunction::parse(&a.shape)?;
    if a.fast && shape != ShapeFunction::Affine {
        return Err(Error::input(
            "--fast measures translations only: it takes no --shape",
        ));
    }
    let mut s = DicSettings {
        subset: a.subset,
        step: a.step,
        search: a.search,
        method: if a.fast { Method::Fast } else { Method::Icgn },
        shape,
        ..DicSettings::default()
    };
    s.gate.min_zncc = a.min_zncc;
    if let Some(g) = &a.guess {
        s.guess = numbers(g, "--guess")?;
    }
    if let Some(r) = &a.roi {
        let v: [f64; 4] = numbers(r, "--roi")?;
        if v.iter().any(|&x| x < 0.0) {
            return Err(Error::input("--roi: coordinates must be ≥ 0"));
        }
        s.roi = Some(v.map(|x| x as usize));
    }
    Ok(s)
}

/// `--mm-per-px` with `--origin-mm` (default origin 0, 0); none without `--mm-per-px`.
fn calibration(mm_per_px: Option<f64>, origin_mm: Option<&str>) -> Result<Option<Calibration>> {
    match (mm_per_px, origin_mm) {
        (Some(m), Some(o)) => Ok(Some(Calibration {
            mm_per_px: m,
            origin_mm: numbers(o, "--origin-mm")?,
        })),
        (Some(m), None) => Ok(Some(Calibration {
            mm_per_px: m,
            origin_mm: [0.0, 0.0],
        })),
        (None, Some(_)) => Err(Error::input("--origin-mm needs --mm-per-px")),
        (None, None) => Ok(None),
    }
}

/// One line per field written: accepted points and the count of each flag.
fn report(path: &Path, field: &DicField) {
    let n = field.points.len();
    let ok = field.accepted().count();
    let mut counts = std::collections::BTreeMap::new();
    for p in field.points.iter().filter(|p| p.status != Status::Ok) {
        *counts.entry(p.status.name()).or_insert(0usize) += 1;
    }
    eprintln!(
        "fpz: wrote {} ({ok} of {n} points accepted; flagged: {counts:?})",
        path.display()
    );
}
