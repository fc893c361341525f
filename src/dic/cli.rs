//! The `fpz dic` command line: `fpz dic REF CUR… [options]` correlates, `fpz dic synth …`
//! renders synthetic speckle image pairs. `main.rs` only forwards to [`run`].

use std::path::{Path, PathBuf};

use clap::{Args, Subcommand};

use crate::dic::accumulate::accumulate;
use crate::dic::bspline::BSpline;
use crate::dic::crack_line::{opening_profile, CrackLine, SplitSettings};
use crate::dic::image_io::{check_extension, read_grey, write_grey};
use crate::dic::output::{write_field_csv, write_field_vtu, write_profile_csv, Calibration};
use crate::dic::propagate::{correlate_splines, DicField, DicSettings, Method};
use crate::dic::quality::Status;
use crate::dic::render::{pattern_for, render, Camera};
use crate::dic::run_field::{read_step, ModelView, RunField};
use crate::dic::speckle::SpeckleSpec;
use crate::dic::synth_field::{AnalyticField, DisplacementField};
use crate::error::{Error, Result};

/// `fpz dic`: measure displacement fields from speckle images, or render synthetic ones.
#[derive(Args, Debug)]
#[command(
    args_conflicts_with_subcommands = true,
    subcommand_negates_reqs = true,
    after_help = "Examples:
  fpz dic synth --translate 0.25,0 --noise 0.01 --ref ref.png --cur cur.png
  fpz dic ref.png cur.png --subset 31 --step 10 -o dic.csv
  fpz dic ref.png cur.png --crack-line 800,1190,800,400 -o dic.csv   # + dic_profile.csv
  fpz dic ref.png img1.png img2.png img3.png -o seq/                  # a load history"
)]
pub struct DicArgs {
    #[command(subcommand)]
    pub synth: Option<DicCommand>,
    #[command(flatten)]
    pub run: CorrelateArgs,
}

#[derive(Subcommand, Debug)]
pub enum DicCommand {
    /// Render a reference and a deformed speckle image with an exactly known displacement.
    Synth(SynthArgs),
}

#[derive(Args, Debug)]
pub struct CorrelateArgs {
    /// Reference image (8/16-bit grey PNG or TIFF).
    #[arg(required = true)]
    pub reference: Option<PathBuf>,
    /// Current image(s); several: a sequence (a load history).
    #[arg(required = true)]
    pub current: Vec<PathBuf>,
    /// Subset size m (odd, px).
    #[arg(long, default_value_t = 31)]
    pub subset: usize,
    /// Grid step (px).
    #[arg(long, default_value_t = 10)]
    pub step: usize,
    /// Search radius of the seeds' FFT search (px).
    #[arg(long, default_value_t = 20)]
    pub search: usize,
    /// Initial displacement guess for the seeds, "u,v" (px).
    #[arg(long, allow_hyphen_values = true)]
    pub guess: Option<String>,
    /// The fast option: integer ZNCC + 3-point Gaussian peak fit instead of IC-GN.
    #[arg(long)]
    pub fast: bool,
    /// Region of interest "x0,y0,x1,y1" (px).
    #[arg(long, allow_hyphen_values = true)]
    pub roi: Option<String>,
    /// Mask image (same size; grid points on zero pixels are skipped).
    #[arg(long)]
    pub mask: Option<PathBuf>,
    /// Quality gate: minimum ZNCC.
    #[arg(long, default_value_t = 0.9)]
    pub min_zncc: f64,
    /// Magnification (mm per px); with --origin-mm adds mm columns.
    #[arg(long)]
    pub mm_per_px: Option<f64>,
    /// Model position "x,y" (mm) of the centre of pixel (0, 0); model y up.
    #[arg(long, allow_hyphen_values = true)]
    pub origin_mm: Option<String>,
    /// A known crack line "x0,y0,x1,y1" (px, from the mouth to beyond the tip): writes the
    /// opening profile from split subsets to OUT_profile.csv.
    #[arg(long, allow_hyphen_values = true)]
    pub crack_line: Option<String>,
    /// Station spacing along the crack line (px).
    #[arg(long, default_value_t = 10.0)]
    pub crack_spacing: f64,
    /// Sequence mode: correlate each image with the previous one (increments) instead of
    /// with the reference (totals); also writes each reference point's accumulated total
    /// (OUT/NNNNN_name_total.csv).
    #[arg(long)]
    pub incremental: bool,
    /// Threads (default: all cores).
    #[arg(long)]
    pub threads: Option<usize>,
    /// Output CSV (one current image; a .vtu is written beside it) or directory (a sequence).
    #[arg(short, long)]
    pub out: Option<PathBuf>,
}

#[derive(Args, Debug)]
pub struct SynthArgs {
    /// Output reference image (.png / .tif).
    #[arg(long = "ref")]
    pub reference: PathBuf,
    /// Output deformed image (.png / .tif).
    #[arg(long = "cur")]
    pub current: PathBuf,
    #[arg(long, default_value_t = 1600)]
    pub width: usize,
    #[arg(long, default_value_t = 1200)]
    pub height: usize,
    /// Speckle size (px; twice the 1/e radius of a spot).
    #[arg(long, default_value_t = 5.0)]
    pub speckle: f64,
    /// Spots per px².
    #[arg(long, default_value_t = 0.015)]
    pub density: f64,
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Noise std as a fraction of the grey range (0.01 = 1 %).
    #[arg(long, default_value_t = 0.0)]
    pub noise: f64,
    /// Bit depth, 8 or 16.
    #[arg(long, default_value_t = 8)]
    pub bits: u8,
    /// Samples per pixel side for the area integration.
    #[arg(long, default_value_t = 3)]
    pub supersample: usize,
    /// Translation "u,v" (px).
    #[arg(long, allow_hyphen_values = true)]
    pub translate: Option<String>,
    /// Uniform strain "exx,eyy,exy" about the image centre.
    #[arg(long, allow_hyphen_values = true)]
    pub strain: Option<String>,
    /// Crack "x_line,y_tip,opening" (px): vertical, from the tip down to the bottom edge.
    #[arg(long, allow_hyphen_values = true)]
    pub crack: Option<String>,
    /// An fpz run directory: the field of RUN_DIR/steps/step_NNNNN.vtu.
    #[arg(long)]
    pub from_run: Option<PathBuf>,
    /// The step of --from-run.
    #[arg(long, default_value_t = 0)]
    pub step: usize,
    /// Magnification for --from-run (mm per px); the seed's camera: 0.03.
    #[arg(long, default_value_t = 0.03)]
    pub mm_per_px: f64,
    /// Model point "x,y" (mm) at the image centre for --from-run.
    #[arg(long, default_value = "0,18", allow_hyphen_values = true)]
    pub centre_mm: String,
    /// Displacement magnification for --from-run.
    #[arg(long, default_value_t = 1.0)]
    pub scale: f64,
}

fn numbers(s: &str, n: usize, what: &str) -> Result<Vec<f64>> {
    let v: std::result::Result<Vec<f64>, _> = s.split(',').map(|t| t.trim().parse()).collect();
    match v {
        Ok(v) if v.len() == n && v.iter().all(|x| x.is_finite()) => Ok(v),
        _ => Err(Error::input(format!(
            "{what}: expected {n} comma-separated numbers, got '{s}'"
        ))),
    }
}

/// Runs `fpz dic`.
pub fn run(args: DicArgs) -> Result<()> {
    match args.synth {
        Some(DicCommand::Synth(s)) => synth(s),
        None => correlate_cmd(args.run),
    }
}

struct Sum3(Vec<Box<dyn DisplacementField>>);
impl DisplacementField for Sum3 {
    fn displacement(&self, p: [f64; 2]) -> [f64; 2] {
        self.0.iter().fold([0.0, 0.0], |s, f| {
            let u = f.displacement(p);
            [s[0] + u[0], s[1] + u[1]]
        })
    }
}

fn synth(a: SynthArgs) -> Result<()> {
    if a.width < 8 || a.height < 8 || a.supersample == 0 || a.noise.is_nan() || a.noise < 0.0 {
        return Err(Error::input(
            "synth: image must be ≥ 8 × 8 px, supersample ≥ 1, noise ≥ 0",
        ));
    }
    if a.bits != 8 && a.bits != 16 {
        return Err(Error::input("synth: --bits must be 8 or 16"));
    }
    // Both outputs must be writable formats before anything is rendered or written.
    check_extension(&a.reference)?;
    check_extension(&a.current)?;
    let mut cam = Camera::new(a.width, a.height);
    cam.bits = a.bits;
    cam.supersample = a.supersample;
    cam.noise = a.noise * cam.max_value();
    let mut fields: Vec<Box<dyn DisplacementField>> = Vec::new();
    if let Some(t) = &a.translate {
        let v = numbers(t, 2, "--translate")?;
        fields.push(Box::new(AnalyticField::Translation { u: v[0], v: v[1] }));
    }
    if let Some(t) = &a.strain {
        let v = numbers(t, 3, "--strain")?;
        fields.push(Box::new(AnalyticField::UniformStrain {
            exx: v[0],
            eyy: v[1],
            exy: v[2],
            centre: [0.5 * (a.width as f64 - 1.0), 0.5 * (a.height as f64 - 1.0)],
        }));
    }
    if let Some(t) = &a.crack {
        let v = numbers(t, 3, "--crack")?;
        fields.push(Box::new(AnalyticField::Crack {
            x_line: v[0],
            y_tip: v[1],
            opening: v[2],
        }));
    }
    let step_field = match &a.from_run {
        Some(dir) => Some(read_step(dir, a.step)?),
        None => None,
    };
    let c = numbers(&a.centre_mm, 2, "--centre-mm")?;
    let view = ModelView {
        mm_per_px: a.mm_per_px,
        centre_mm: [c[0], c[1]],
        width: a.width,
        height: a.height,
        scale: a.scale,
    };
    let run_field = match &step_field {
        Some(sf) => Some(RunField::new(sf, view)?),
        None => None,
    };
    let analytic = Sum3(fields);
    let field: &dyn DisplacementField = match &run_field {
        Some(r) => r,
        None => &analytic,
    };
    // Largest displacement on the image border and centre → pattern margin.
    let mut umax: f64 = 0.0;
    for (x, y) in [(0.0, 0.0), (a.width as f64, 0.0), (0.0, a.height as f64)] {
        let u = field.displacement([x, y]);
        umax = umax.max(u[0].abs()).max(u[1].abs());
    }
    let spec = SpeckleSpec {
        diameter: a.speckle,
        density: a.density,
        seed: a.seed,
    };
    let pat = pattern_for(&cam, &spec, 20.0 + 2.0 * umax);
    cam.noise_seed = a.seed.wrapping_mul(31).wrapping_add(1);
    let f = render(&pat, None, &cam);
    cam.noise_seed = a.seed.wrapping_mul(31).wrapping_add(2);
    let g = render(&pat, Some(field), &cam);
    write_grey(&a.reference, &f, a.bits)?;
    write_grey(&a.current, &g, a.bits)?;
    eprintln!(
        "fpz: wrote {} and {}",
        a.reference.display(),
        a.current.display()
    );
    Ok(())
}

fn correlate_cmd(a: CorrelateArgs) -> Result<()> {
    let reference = a
        .reference
        .clone()
        .ok_or_else(|| Error::input("dic: a reference image is required"))?;
    if a.current.is_empty() {
        return Err(Error::input("dic: at least one current image is required"));
    }
    let threads = a
        .threads
        .filter(|&t| t > 0)
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| Error::input(format!("thread pool: {e}")))?;
    pool.install(|| correlate_all(&reference, &a))
}

fn correlate_all(reference: &Path, a: &CorrelateArgs) -> Result<()> {
    let mut s = DicSettings {
        subset: a.subset,
        step: a.step,
        search: a.search,
        method: if a.fast { Method::Fast } else { Method::Icgn },
        ..DicSettings::default()
    };
    s.gate.min_zncc = a.min_zncc;
    if let Some(g) = &a.guess {
        let v = numbers(g, 2, "--guess")?;
        s.guess = [v[0], v[1]];
    }
    if let Some(r) = &a.roi {
        let v = numbers(r, 4, "--roi")?;
        if v.iter().any(|&x| x < 0.0) {
            return Err(Error::input("--roi: coordinates must be ≥ 0"));
        }
        s.roi = Some([v[0] as usize, v[1] as usize, v[2] as usize, v[3] as usize]);
    }
    if let Some(m) = &a.mask {
        s.mask = Some(read_grey(m)?);
    }
    let cal = match (a.mm_per_px, &a.origin_mm) {
        (Some(m), Some(o)) => {
            let v = numbers(o, 2, "--origin-mm")?;
            Some(Calibration {
                mm_per_px: m,
                origin_mm: [v[0], v[1]],
            })
        }
        (Some(m), None) => Some(Calibration {
            mm_per_px: m,
            origin_mm: [0.0, 0.0],
        }),
        (None, Some(_)) => return Err(Error::input("--origin-mm needs --mm-per-px")),
        (None, None) => None,
    };
    let line = match &a.crack_line {
        Some(l) => {
            let v = numbers(l, 4, "--crack-line")?;
            Some(CrackLine {
                a: [v[0], v[1]],
                b: [v[2], v[3]],
            })
        }
        None => None,
    };
    // Read everything first: bad input writes nothing.
    let f = read_grey(reference)?;
    let imgs: Vec<_> = a
        .current
        .iter()
        .map(|p| read_grey(p))
        .collect::<Result<_>>()?;
    for (p, g) in a.current.iter().zip(&imgs) {
        if g.width != f.width || g.height != f.height {
            return Err(Error::input(format!(
                "{}: image is {} × {} px, the reference {} is {} × {} px",
                p.display(),
                g.width,
                g.height,
                reference.display(),
                f.width,
                f.height
            )));
        }
    }
    let sequence = imgs.len() > 1;
    let out = a
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from(if sequence { "dic" } else { "dic.csv" }));
    if sequence {
        std::fs::create_dir_all(&out).map_err(|e| Error::io(&out, e))?;
    }
    let fs = BSpline::new(&f);
    // Incremental mode: each reference point's accumulated total.
    let mut total: Option<DicField> = None;
    let mut prev_spline: Option<BSpline> = None;
    let mut prev_img = None;
    for (k, g) in imgs.iter().enumerate() {
        let gs = BSpline::new(g);
        let (rf, rfs) = match (a.incremental, &prev_img, &prev_spline) {
            (true, Some(pi), Some(ps)) => (pi, ps),
            _ => (&f, &fs),
        };
        let field = correlate_splines(rf, g, rfs, &gs, &s)?;
        let csv = if sequence {
            let stem = a.current[k]
                .file_stem()
                .map(|x| x.to_string_lossy().into_owned())
                .unwrap_or_else(|| format!("{k:05}"));
            out.join(format!("{k:05}_{stem}.csv"))
        } else {
            out.clone()
        };
        write_field_csv(&csv, &field, cal.as_ref())?;
        write_field_vtu(&csv.with_extension("vtu"), &field, cal.as_ref())?;
        if a.incremental && sequence {
            let t = match &total {
                None => field.clone(),
                Some(t) => accumulate(t, &field),
            };
            let stem = csv
                .file_stem()
                .map_or("dic".into(), |x| x.to_string_lossy());
            let tcsv = csv.with_file_name(format!("{stem}_total.csv"));
            write_field_csv(&tcsv, &t, cal.as_ref())?;
            write_field_vtu(&tcsv.with_extension("vtu"), &t, cal.as_ref())?;
            report(&tcsv, &t);
            total = Some(t);
        }
        if let Some(l) = &line {
            let st = opening_profile(
                rfs,
                &gs,
                rf.max_value,
                l,
                Some(&field),
                &SplitSettings {
                    spacing: a.crack_spacing,
                    gate: s.gate.clone(),
                    ..SplitSettings::default()
                },
            );
            let name = format!(
                "{}_profile.csv",
                csv.file_stem()
                    .map_or("dic".into(), |x| x.to_string_lossy())
            );
            write_profile_csv(&csv.with_file_name(name), &st, cal.as_ref())?;
        }
        report(&csv, &field);
        // Sequence totals: the next seeds start from this image's median displacement.
        if !a.incremental {
            if let Some(m) = median_displacement(&field) {
                s.guess = m;
            }
        }
        prev_img = Some(g.clone());
        prev_spline = Some(gs);
    }
    Ok(())
}

fn median_displacement(field: &DicField) -> Option<[f64; 2]> {
    let mut u: Vec<f64> = field.accepted().map(|p| p.p[0]).collect();
    let mut v: Vec<f64> = field.accepted().map(|p| p.p[3]).collect();
    if u.is_empty() {
        return None;
    }
    u.sort_by(f64::total_cmp);
    v.sort_by(f64::total_cmp);
    Some([u[u.len() / 2], v[v.len() / 2]])
}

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
