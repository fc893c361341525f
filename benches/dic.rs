//! DIC speed and the star benchmark. `cargo bench --bench dic`. Everything on 2 threads.
//!
//! 1. Points per second on a full 1600 × 1200 image pair (8-bit, 5 px speckles, 1 % noise,
//!    translation (2.3, −1.7) px + 0.2 % strain), 31 px subsets, for the fast option and IC-GN
//!    with both shape functions, at grid steps 10 and 5 px.
//! 2. The large-image case: the DIC Challenge 2.0 star pair (4000 × 501 px, 8-bit, 1 % noise),
//!    31 px subsets, 10 px step, the whole `fpz dic` pipeline phase by phase (read both PNGs,
//!    B-splines, correlation, CSV + VTU); its µs per point as a ratio to case 1's (the same
//!    subset and step: 1 means the image shape costs nothing), and quadratic / affine.
//! 3. The star's resolution–noise table ([`fpz::dic::star`]): both shapes, subsets 21/31/41 px
//!    (quadratic also 51/61 px), P₉₀ and P₅₀ measured and predicted, the noise at periods
//!    ≥ 250 px from two noise realisations, and the metrological efficiency σ × P₉₀.

use std::time::Instant;

use fpz::dic::bspline::BSpline;
use fpz::dic::image_io::{read_grey, write_grey, GreyImage};
use fpz::dic::output::{write_field_csv, write_field_vtu};
use fpz::dic::propagate::{correlate_splines, DicField, DicSettings, Method};
use fpz::dic::render::{pattern_for, render, Camera};
use fpz::dic::shape_function::ShapeFunction;
use fpz::dic::speckle::SpeckleSpec;
use fpz::dic::star::{
    crest_aligned_y0, crest_ratio, noise_from_pair, period_at, predicted_period_at,
};
use fpz::dic::synth_field::{AnalyticField, Sum};
use fpz::dic::synth_pair::star_field;

/// CPU time of this process (all threads), s: unlike wall time, not inflated by other processes
/// on a shared machine.
fn cpu_seconds() -> f64 {
    let mut t = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: clock_gettime writes one timespec.
    unsafe { libc::clock_gettime(libc::CLOCK_PROCESS_CPUTIME_ID, &mut t) };
    t.tv_sec as f64 + 1e-9 * t.tv_nsec as f64
}

/// Best wall and best CPU time (s) of `runs` calls, and the last result.
fn timed<T>(runs: usize, mut f: impl FnMut() -> T) -> (f64, f64, T) {
    let (mut wall, mut cpu) = (f64::INFINITY, f64::INFINITY);
    let mut out = None;
    for _ in 0..runs {
        let (t, c) = (Instant::now(), cpu_seconds());
        out = Some(f());
        wall = wall.min(t.elapsed().as_secs_f64());
        cpu = cpu.min(cpu_seconds() - c);
    }
    (wall, cpu, out.expect("runs ≥ 1"))
}

fn mean_iterations(r: &DicField) -> f64 {
    r.accepted().map(|p| p.iterations as f64).sum::<f64>() / r.accepted().count() as f64
}

fn main() {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .expect("pool");
    pool.install(|| {
        let baseline = full_image();
        let star = large_image(baseline);
        resolution_noise(&star);
    });
}

/// Case 1; returns IC-GN's µs per point (CPU / 2) for the affine and the quadratic shape at
/// step 10.
fn full_image() -> [f64; 2] {
    let mut cam = Camera::new(1600, 1200);
    cam.noise = 2.55;
    cam.supersample = 2;
    let pat = pattern_for(&cam, &SpeckleSpec::default(), 30.0);
    let field = Sum(
        AnalyticField::Translation { u: 2.3, v: -1.7 },
        AnalyticField::UniformStrain {
            exx: 0.002,
            eyy: -0.0005,
            exy: 0.0,
            centre: [800.0, 600.0],
        },
    );
    let t = Instant::now();
    let f = render(&pat, None, &cam);
    cam.noise_seed = 3;
    let g = render(&pat, Some(&field), &cam);
    println!(
        "render 2 images 1600 × 1200: {:.2} s",
        t.elapsed().as_secs_f64()
    );
    let t = Instant::now();
    let (fs, gs) = (BSpline::new(&f), BSpline::new(&g));
    println!(
        "B-spline coefficients of both: {:.3} s",
        t.elapsed().as_secs_f64()
    );
    println!();
    println!(
        "| method | shape | step (px) | points | accepted | mean iterations | wall (s) | points/s | \
         µs/point (wall, 2 threads) | µs/point (CPU / 2) |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|");
    let mut base = [f64::NAN; 2];
    for step in [10, 5] {
        for (method, shape) in [
            (Method::Fast, ShapeFunction::Affine),
            (Method::Icgn, ShapeFunction::Affine),
            (Method::Icgn, ShapeFunction::Quadratic),
        ] {
            let s = DicSettings {
                method,
                shape,
                step,
                ..DicSettings::default()
            };
            let (wall, cpu, r) = timed(3, || correlate_splines(&f, &g, &fs, &gs, &s).expect("dic"));
            let n = r.points.len();
            let per_point = 1e6 * cpu / 2.0 / n as f64;
            if method == Method::Icgn && step == 10 {
                base[(shape == ShapeFunction::Quadratic) as usize] = per_point;
            }
            println!(
                "| {method:?} | {} | {step} | {n} | {} | {:.2} | {wall:.3} | {:.0} | {:.1} | {per_point:.1} |",
                if method == Method::Fast { "–" } else { shape.name() },
                r.accepted().count(),
                mean_iterations(&r),
                n as f64 / wall,
                1e6 * wall / n as f64,
            );
        }
    }
    base
}

/// The two star pairs (independent noise, same speckles): `(f_a, g_a, f_b, g_b)`.
struct StarImages {
    field: AnalyticField,
    pairs: [(GreyImage, GreyImage); 2],
}

/// Case 2; returns the star's images for case 3.
fn large_image(baseline: [f64; 2]) -> StarImages {
    let (w, h) = (4000, 501);
    let field = star_field(w, h);
    let mut cam = Camera::new(w, h);
    cam.noise = 2.55;
    cam.supersample = 2;
    let pat = pattern_for(&cam, &SpeckleSpec::default(), 20.0);
    let t = Instant::now();
    let pairs = [(11, 12), (13, 14)].map(|(a, b)| {
        cam.noise_seed = a;
        let f = render(&pat, None, &cam);
        cam.noise_seed = b;
        (f, render(&pat, Some(&field), &cam))
    });
    println!();
    println!(
        "render 4 star images 4000 × 501: {:.2} s",
        t.elapsed().as_secs_f64()
    );
    let dir = std::env::temp_dir().join(format!("fpz-bench-dic-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let (rp, cp) = (dir.join("star_ref.png"), dir.join("star_cur.png"));
    write_grey(&rp, &pairs[0].0, 8).expect("write");
    write_grey(&cp, &pairs[0].1, 8).expect("write");
    println!();
    println!(
        "Large image: the star pair 4000 × 501 px, 31 px subsets, 10 px step, the `fpz dic` \
         pipeline"
    );
    println!();
    println!(
        "| shape | phase | wall (s) | CPU (s) | points | mean iterations | µs/point (CPU / 2) | \
         ratio to 1600 × 1200 |"
    );
    println!("|---|---|---|---|---|---|---|---|");
    let mut per_shape = [f64::NAN; 2];
    for shape in [ShapeFunction::Affine, ShapeFunction::Quadratic] {
        let s = DicSettings {
            shape,
            ..DicSettings::default()
        };
        let name = shape.name();
        let (wr, cr, (f, g)) = timed(3, || {
            let (a, b) = rayon::join(|| read_grey(&rp), || read_grey(&cp));
            (a.expect("read"), b.expect("read"))
        });
        println!("| {name} | read 2 PNG | {wr:.3} | {cr:.3} | | | | |");
        let (ws, cs, (fs, gs)) = timed(3, || rayon::join(|| BSpline::new(&f), || BSpline::new(&g)));
        println!("| {name} | B-splines of both | {ws:.3} | {cs:.3} | | | | |");
        let (wc, cc, r) = timed(3, || correlate_splines(&f, &g, &fs, &gs, &s).expect("dic"));
        let n = r.points.len();
        let per_point = 1e6 * cc / 2.0 / n as f64;
        per_shape[(shape == ShapeFunction::Quadratic) as usize] = per_point;
        let base = baseline[(shape == ShapeFunction::Quadratic) as usize];
        println!(
            "| {name} | correlation | {wc:.3} | {cc:.3} | {n} | {:.2} | {per_point:.1} | {:.2} |",
            mean_iterations(&r),
            per_point / base
        );
        let csv = dir.join("star.csv");
        let (ww, cw, ()) = timed(3, || {
            write_field_csv(&csv, &r, None).expect("csv");
            write_field_vtu(&csv.with_extension("vtu"), &r, None).expect("vtu");
        });
        println!("| {name} | write CSV + VTU | {ww:.3} | {cw:.3} | | | | |");
        let (wt, ct) = (wr + ws + wc + ww, cr + cs + cc + cw);
        println!(
            "| {name} | whole pipeline | {wt:.3} | {ct:.3} | {n} | | {:.1} | |",
            1e6 * ct / 2.0 / n as f64
        );
    }
    println!();
    println!(
        "quadratic / affine cost per point: {:.2} (1600 × 1200), {:.2} (star)",
        baseline[1] / baseline[0],
        per_shape[1] / per_shape[0]
    );
    let _ = std::fs::remove_dir_all(&dir);
    StarImages { field, pairs }
}

/// Case 3.
fn resolution_noise(star: &StarImages) {
    let AnalyticField::Star { y_crest, .. } = star.field else {
        unreachable!("a star")
    };
    let splines = star
        .pairs
        .each_ref()
        .map(|(f, g)| (BSpline::new(f), BSpline::new(g)));
    println!();
    println!(
        "Star (4000 × 501 px, ±0.5 px, period 10 → 300 px, 8-bit, 1 % noise), 10 px step; noise \
         at periods ≥ 250 px from two noise realisations; predicted: uniform-texture subset fit"
    );
    println!();
    println!(
        "| shape | subset (px) | P₉₀ (px) | P₉₀ predicted | P₅₀ (px) | P₅₀ predicted | noise σ (mpx) | \
         σ × P₉₀ (mpx·px) | crest points |"
    );
    println!("|---|---|---|---|---|---|---|---|---|");
    for (shape, subsets) in [
        (ShapeFunction::Affine, &[21, 31, 41][..]),
        (ShapeFunction::Quadratic, &[21, 31, 41, 51, 61][..]),
    ] {
        for &subset in subsets {
            let s = DicSettings {
                shape,
                subset,
                roi: Some([
                    0,
                    crest_aligned_y0(y_crest, subset, 10),
                    usize::MAX,
                    usize::MAX,
                ]),
                ..DicSettings::default()
            };
            let fields: Vec<DicField> = star
                .pairs
                .iter()
                .zip(&splines)
                .map(|((f, g), (fs, gs))| correlate_splines(f, g, fs, gs, &s).expect("dic"))
                .collect();
            let ratio = crest_ratio(&fields[0], &star.field).expect("crest");
            let show = |p: Option<f64>| p.map_or("–".to_string(), |v| format!("{v:.1}"));
            let p90 = period_at(&ratio, 0.9);
            let p50 = period_at(&ratio, 0.5);
            let (sigma, _) = noise_from_pair(&fields[0], &fields[1], &star.field, 250.0);
            println!(
                "| {} | {subset} | {} | {:.1} | {} | {:.1} | {:.2} | {} | {} |",
                shape.name(),
                show(p90),
                predicted_period_at(shape, subset, 0.9, 300.0),
                show(p50),
                predicted_period_at(shape, subset, 0.5, 300.0),
                1e3 * sigma,
                p90.map_or("–".to_string(), |p| format!("{:.0}", 1e3 * sigma * p)),
                ratio.len()
            );
        }
    }
}
