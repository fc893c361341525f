//! Correlating a reference image with one current image or a sequence of them (a load
//! history), and writing every field: `OUT` (CSV, a `.vtu` beside it) for one image; for a
//! sequence `OUT/NNNNN_name.csv` per image, with `--incremental` each image against the
//! previous one plus each reference point's accumulated total (`…_total.csv`); with a crack
//! line the opening profile from split subsets (`…_profile.csv`).

use std::path::{Path, PathBuf};

use crate::dic::accumulate::accumulate;
use crate::dic::bspline::BSpline;
use crate::dic::crack_line::{opening_profile, CrackLine, SplitSettings};
use crate::dic::image_io::{read_grey, GreyImage};
use crate::dic::output::{write_field_csv, write_field_vtu, write_profile_csv, Calibration};
use crate::dic::propagate::{correlate_splines, DicField, DicSettings};
use crate::error::{Error, Result};

/// What to correlate and where the fields go.
#[derive(Clone, Debug)]
pub struct SequenceOptions {
    /// Reference image (8/16-bit grey PNG or TIFF).
    pub reference: PathBuf,
    /// Current image(s); several: a sequence.
    pub current: Vec<PathBuf>,
    /// Subset, grid, search, method, gate, ROI and seed guess (its mask is `mask`).
    pub settings: DicSettings,
    /// Mask image (same size; grid points on zero pixels are skipped).
    pub mask: Option<PathBuf>,
    /// Pixel → model millimetres: adds mm columns.
    pub calibration: Option<Calibration>,
    /// A known crack line (from the mouth to beyond the tip): writes the opening profile.
    pub crack_line: Option<CrackLine>,
    /// Station spacing along the crack line (px).
    pub crack_spacing: f64,
    /// Sequence mode: each image against the previous one, plus accumulated totals.
    pub incremental: bool,
    pub threads: usize,
    /// Output CSV (one current image) or directory (a sequence).
    pub out: PathBuf,
}

/// Correlate and write every field on `threads` threads; `written(path, field)` is told of
/// each displacement field as its CSV is written.
pub fn correlate_sequence(
    o: &SequenceOptions,
    written: &mut (dyn FnMut(&Path, &DicField) + Send),
) -> Result<()> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(o.threads)
        .build()
        .map_err(|e| Error::input(format!("thread pool: {e}")))?;
    pool.install(|| correlate_all(o, written))
}

/// The reference and every current image, read (decoded in parallel; the first error in the
/// order reference, current images is reported) and size-checked first: bad input writes
/// nothing.
fn read_images(reference: &Path, current: &[PathBuf]) -> Result<(GreyImage, Vec<GreyImage>)> {
    use rayon::prelude::*;
    let (f, imgs) = rayon::join(
        || read_grey(reference),
        || current.par_iter().map(|p| read_grey(p)).collect::<Vec<_>>(),
    );
    let f = f?;
    let imgs: Vec<GreyImage> = imgs.into_iter().collect::<Result<_>>()?;
    for (p, g) in current.iter().zip(&imgs) {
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
    Ok((f, imgs))
}

/// `stem` of `path` followed by `suffix`, beside `path` (stem "dic" if it has none).
fn beside(path: &Path, suffix: &str) -> PathBuf {
    let stem = path
        .file_stem()
        .map_or("dic".into(), |x| x.to_string_lossy());
    path.with_file_name(format!("{stem}{suffix}"))
}

fn correlate_all(o: &SequenceOptions, written: &mut dyn FnMut(&Path, &DicField)) -> Result<()> {
    let mut s = o.settings.clone();
    if let Some(m) = &o.mask {
        s.mask = Some(read_grey(m)?);
    }
    let cal = o.calibration.as_ref();
    let (f, imgs) = read_images(&o.reference, &o.current)?;
    if imgs.is_empty() {
        return Err(Error::input("dic: at least one current image is required"));
    }
    let sequence = imgs.len() > 1;
    if sequence {
        std::fs::create_dir_all(&o.out).map_err(|e| Error::io(&o.out, e))?;
    }
    let (fs, first) = rayon::join(|| BSpline::new(&f), || BSpline::new(&imgs[0]));
    let mut next_spline = Some(first);
    // Incremental mode: each reference point's accumulated total.
    let mut total: Option<DicField> = None;
    let mut prev_spline: Option<BSpline> = None;
    for (k, g) in imgs.iter().enumerate() {
        let gs = next_spline.take().unwrap_or_else(|| BSpline::new(g));
        let (rf, rfs) = match (o.incremental, k.checked_sub(1), &prev_spline) {
            (true, Some(prev), Some(ps)) => (&imgs[prev], ps),
            _ => (&f, &fs),
        };
        let field = correlate_splines(rf, g, rfs, &gs, &s)?;
        let csv = if sequence {
            let stem = o.current[k]
                .file_stem()
                .map(|x| x.to_string_lossy().into_owned())
                .unwrap_or_else(|| format!("{k:05}"));
            o.out.join(format!("{k:05}_{stem}.csv"))
        } else {
            o.out.clone()
        };
        write_field_csv(&csv, &field, cal)?;
        write_field_vtu(&csv.with_extension("vtu"), &field, cal)?;
        if o.incremental && sequence {
            let t = match &total {
                None => field.clone(),
                Some(t) => accumulate(t, &field),
            };
            let tcsv = beside(&csv, "_total.csv");
            write_field_csv(&tcsv, &t, cal)?;
            write_field_vtu(&tcsv.with_extension("vtu"), &t, cal)?;
            written(&tcsv, &t);
            total = Some(t);
        }
        if let Some(l) = &o.crack_line {
            let split = SplitSettings {
                spacing: o.crack_spacing,
                gate: s.gate.clone(),
                shape: s.shape,
                ..SplitSettings::default()
            };
            let st = opening_profile(rfs, &gs, rf.max_value, l, Some(&field), &split);
            write_profile_csv(&beside(&csv, "_profile.csv"), &st, cal)?;
        }
        written(&csv, &field);
        // Sequence totals: the next seeds start from this image's median displacement.
        if !o.incremental {
            if let Some(m) = median_displacement(&field) {
                s.guess = m;
            }
        }
        prev_spline = Some(gs);
    }
    Ok(())
}

/// The median (u, v) of the accepted points, `None` if none was accepted.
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
