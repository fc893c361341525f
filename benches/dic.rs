//! DIC speed: points per second on a full 1600 × 1200 image pair (8-bit, 5 px speckles, 1 %
//! noise, translation (2.3, −1.7) px + 0.2 % strain), 31 px subsets, 2 threads, for IC-GN and
//! the fast option, at grid steps 10 and 5 px. `cargo bench --bench dic`.

use std::time::Instant;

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

use fpz::dic::bspline::BSpline;
use fpz::dic::propagate::{correlate_splines, DicSettings, Method};
use fpz::dic::render::{pattern_for, render, Camera};
use fpz::dic::speckle::SpeckleSpec;
use fpz::dic::synth_field::{AnalyticField, Sum};

fn main() {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .expect("pool");
    pool.install(|| {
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
        println!("render 2 images: {:.2} s", t.elapsed().as_secs_f64());
        let t = Instant::now();
        let (fs, gs) = (BSpline::new(&f), BSpline::new(&g));
        println!("B-spline coefficients of both: {:.3} s", t.elapsed().as_secs_f64());
        println!(
            "| method | step (px) | points | accepted | mean iterations | wall (s) | points/s | \
             µs/point (wall, 2 threads) | µs/point (CPU / 2) |"
        );
        println!("|---|---|---|---|---|---|---|---|---|");
        for step in [10, 5] {
            for method in [Method::Fast, Method::Icgn] {
                let s = DicSettings {
                    method,
                    step,
                    ..DicSettings::default()
                };
                let (mut best, mut best_cpu) = (f64::INFINITY, f64::INFINITY);
                let mut r = None;
                for _ in 0..3 {
                    let (t, c) = (Instant::now(), cpu_seconds());
                    r = Some(correlate_splines(&f, &g, &fs, &gs, &s).expect("dic"));
                    best = best.min(t.elapsed().as_secs_f64());
                    best_cpu = best_cpu.min(cpu_seconds() - c);
                }
                let r = r.expect("result");
                let n = r.points.len();
                let iters = r.accepted().map(|p| p.iterations as f64).sum::<f64>()
                    / r.accepted().count() as f64;
                println!(
                    "| {method:?} | {step} | {n} | {} | {iters:.2} | {best:.3} | {:.0} | {:.1} | {:.1} |",
                    r.accepted().count(),
                    n as f64 / best,
                    1e6 * best / n as f64,
                    1e6 * best_cpu / 2.0 / n as f64
                );
            }
        }
    });
}
