//! The last block of the fit: the three-point-bending peak P* → ρ_p = K_n/K_np, by runs of
//! the scene's own beam with the fitted law.
//!
//! K_np, the slope of the normal bond's softening, sets the bond's work of separation
//! ½ n_b δ_c with δ_c = n_b/K_n + n_b/K_np, and so the beam's peak; the lab properties hardly
//! depend on it (σ_t −0.06 per ln K_np, docs/BPM.md), so it is the peak's own parameter and
//! the lab blocks before it stand. Each evaluation is one beam run (`run::particles::run`,
//! the scene's analysis, stopped once the load has fallen below 0.85 of its peak, no fields)
//! read at its peak between steps; a run that fails after the load has fallen below that
//! fraction (a snap-through it cannot follow: its last row, or the state it stopped in,
//! `failed_at`, below it) still has its peak; one that fails before has none, and it ends
//! the block unconverged with a note (the first run: the fit stops with its error).
//!
//! The equation ln P(ρ_p) = ln P* is solved in x = ln ρ_p ([`next_x`]) by the secant method,
//! the first step a factor 2 towards the target (a larger ρ_p, a softer softening, a tougher
//! bond and a higher peak), every step at most a factor 4, within [`KNP_RATIO_BOUNDS`];
//! where the secant's slope has the wrong sign, a factor 4 towards the target; once two runs
//! bracket it, false position (the measured P(ρ_p) is not monotonic everywhere: a brittle
//! bond's peak depends on the crack's path). A target out of reach ends the block
//! unconverged with a note, the lab blocks' results kept. The beam packs with the scene's
//! genesis stiffness, which the calibration holds (`calibrate`), so every run of this block
//! is on the packing the lab sample was cut from.

use super::fit::FitSettings;
use super::micro::Micro;
use crate::error::{Error, Result};
use crate::scene::particles::ParticleScene;
use crate::units::Quantity;
use serde::Serialize;
use std::time::Instant;

/// ρ_p = K_n/K_np is searched in this range.
pub const KNP_RATIO_BOUNDS: [f64; 2] = [1.0, 1e5];

/// The load fraction after the peak at which a beam run of the fit stops. Not closer to 1:
/// the pin's jump into a new seat of the ragged face (the scaled CN5-1 at CMOD 0.006 mm)
/// drops the load by up to 5.3 % (measured at K_n/K_np = 6.25) before it rises again, and a
/// run stopped there would call that dip its peak.
pub const STOP_AFTER_PEAK: f64 = 0.85;

/// One beam run.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct BeamRun {
    pub knp_ratio: f64,
    /// The peak between steps (N) and its CMOD (mm).
    pub peak_n: f64,
    pub cmod_at_peak_mm: Option<f64>,
    pub status: String,
    pub seconds: f64,
}

/// The block's result: the run nearest the target.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PeakFit {
    pub target_n: f64,
    pub knp_ratio: f64,
    pub peak_n: f64,
    /// |ln P − ln P*| within the fit's tolerance.
    pub converged: bool,
    /// The sensitivity d ln P/d ln ρ_p: the secant through the fit's run and the one before
    /// it (None if the fit is the first run).
    pub d_ln_peak_d_ln_knp_ratio: Option<f64>,
    /// Why the block stopped short of the target (out of reach, or a beam run that failed
    /// after a good one), if it did.
    pub note: Option<String>,
    pub runs: Vec<BeamRun>,
}

/// The scene's beam run with the law of `micro`: its peak.
fn beam_run(scene: &ParticleScene, micro: &Micro, threads: usize, k: usize) -> Result<BeamRun> {
    let t = Instant::now();
    let mut s = scene.clone();
    let law = &mut s.particles.law;
    (law.kn, law.ks, law.knp) = (
        Quantity(micro.kn),
        Quantity(micro.ks()),
        Quantity(micro.knp()),
    );
    (law.nb, law.sb, law.friction) = (Quantity(micro.nb), Quantity(micro.sb()), micro.friction);
    s.analysis.stop_load_fraction = STOP_AFTER_PEAK;
    s.output.vtk_every = 0;
    let dir =
        std::env::temp_dir().join(format!("fpz-calibrate-bpm-{}-beam-{k}", std::process::id()));
    let outcome = crate::run::particles::run(&s, &dir, threads);
    let _ = std::fs::remove_dir_all(&dir);
    let outcome = outcome?;
    let outcome_failed = outcome.failed.is_some();
    let summary = outcome.summary;
    let peak = &summary["peak"];
    let between = &peak["interpolated"];
    let peak_n = between["load_N"]
        .as_f64()
        .or(peak["load_N"].as_f64())
        .ok_or_else(|| {
            Error::Numerical(format!(
                "calibrate-bpm: the beam run at K_n/K_np = {:.4} has no peak ({})",
                micro.knp_ratio, summary["status"]
            ))
        })?;
    // A run that failed before its load fell from the peak has no peak yet. Its load fell
    // if the last row, or the state it stopped in past that row (`failed_at`: where the
    // disks came to rest after a snap-through), is below the stop fraction of the peak.
    let fell = ["final", "failed_at"].iter().any(|k| {
        summary[k]["load_N"]
            .as_f64()
            .is_some_and(|load| load < STOP_AFTER_PEAK * peak_n)
    });
    if outcome_failed && !fell {
        return Err(Error::Numerical(format!(
            "calibrate-bpm: the beam run at K_n/K_np = {:.4} failed before its peak ({})",
            micro.knp_ratio, summary["status"]
        )));
    }
    Ok(BeamRun {
        knp_ratio: micro.knp_ratio,
        peak_n,
        cmod_at_peak_mm: between["cmod_mm"].as_f64().or(peak["cmod_mm"].as_f64()),
        status: summary["status"].as_str().unwrap_or("").to_string(),
        seconds: t.elapsed().as_secs_f64(),
    })
}

/// The next x = ln ρ_p from the evaluations (x, f = ln P − ln P*) so far: the secant
/// through the last two where P rises with ρ_p (as a tougher bond's should), else a factor
/// 2 (first) or 4 towards the target; once two evaluations bracket the target, a step that
/// would leave the bracket is false position between its ends instead. Every step at most
/// a factor 4.
fn next_x(points: &[(f64, f64)]) -> f64 {
    let &(x, f) = points.last().expect("an evaluation");
    let max = 4f64.ln();
    let step = match points {
        [.., (x0, f0), (x1, f1)] if (f1 - f0) * (x1 - x0) > 0.0 => -f1 * (x1 - x0) / (f1 - f0),
        [_] => -f.signum() * std::f64::consts::LN_2,
        _ => -f.signum() * max,
    };
    let mut next = x + step.clamp(-max, max);
    // The nearest evaluations on either side of the target.
    let below = points
        .iter()
        .filter(|p| p.1 < 0.0)
        .max_by(|a, b| a.1.total_cmp(&b.1));
    let above = points
        .iter()
        .filter(|p| p.1 > 0.0)
        .min_by(|a, b| a.1.total_cmp(&b.1));
    if let (Some(&(xb, fb)), Some(&(xa, fa))) = (below, above) {
        let (lo, hi) = (xb.min(xa), xb.max(xa));
        if !(next > lo && next < hi) {
            next = xb - fb * (xa - xb) / (fa - fb);
        }
    }
    next
}

/// Fit ρ_p = K_n/K_np of `micro` to the beam peak `target` (N). A target beyond the beam's
/// reach within [`KNP_RATIO_BOUNDS`] ends the block unconverged, with a note.
pub fn fit_peak(
    scene: &ParticleScene,
    micro: &Micro,
    target: f64,
    settings: &FitSettings,
    threads: usize,
    progress: &mut dyn FnMut(&BeamRun),
) -> Result<PeakFit> {
    let [lo, hi] = KNP_RATIO_BOUNDS.map(f64::ln);
    let mut m = *micro;
    let mut runs: Vec<BeamRun> = Vec::new();
    // (x, f) of the evaluations: x = ln ρ_p, f = ln P − ln P*.
    let mut points: Vec<(f64, f64)> = Vec::new();
    let mut note = None;
    for k in 0..=settings.max_iterations {
        let run = match beam_run(scene, &m, threads, k) {
            Ok(run) => run,
            // A numerical failure after a good run ends the block with what it has.
            Err(Error::Numerical(why)) if !runs.is_empty() => {
                note = Some(format!("stopped: {why}"));
                break;
            }
            Err(e) => return Err(e),
        };
        progress(&run);
        let (x, f) = (m.knp_ratio.ln(), (run.peak_n / target).ln());
        runs.push(run);
        points.push((x, f));
        if f.abs() <= settings.tolerance {
            break;
        }
        let next = next_x(&points).clamp(lo, hi);
        if next == x {
            note = Some(format!(
                "out of reach: at K_n/K_np = {:.4e}, the bound of the search, the beam's peak \
                 is {:.1} N against the target {target} N",
                m.knp_ratio,
                runs.last().map_or(f64::NAN, |r| r.peak_n)
            ));
            break;
        }
        m.knp_ratio = next.exp();
    }
    // The run nearest the target is the fit.
    let best = (0..runs.len())
        .min_by(|&a, &b| points[a].1.abs().total_cmp(&points[b].1.abs()))
        .expect("a run");
    let (knp_ratio, peak_n) = (runs[best].knp_ratio, runs[best].peak_n);
    // The secant through the fit and the run before it.
    let slope = best.checked_sub(1).and_then(|a| {
        let ((x0, f0), (x1, f1)) = (points[a], points[best]);
        (x1 != x0).then(|| (f1 - f0) / (x1 - x0))
    });
    Ok(PeakFit {
        target_n: target,
        knp_ratio,
        peak_n,
        converged: (peak_n / target).ln().abs() <= settings.tolerance,
        d_ln_peak_d_ln_knp_ratio: slope,
        note,
        runs,
    })
}

#[cfg(test)]
mod tests {
    use super::next_x;

    const LN4: f64 = 1.386_294_361_119_890_6;

    /// TEST GOAL: the steps of the peak's search. REFERENCE: the secant and false-position
    /// formulas, x₂ = x₁ − f₁ (x₁ − x₀)/(f₁ − f₀).
    #[test]
    fn the_search_steps_by_secant_towards_the_target_and_stays_in_a_bracket() {
        // One run above the target: a factor 2 down.
        assert!((next_x(&[(3.0, 0.4)]) - (3.0 - std::f64::consts::LN_2)).abs() < 1e-15);
        // Rising with ρ_p: the secant (here 0.25 below the last point).
        let secant = next_x(&[(3.0, 0.4), (2.5, 0.2)]);
        assert!((secant - 2.0).abs() < 1e-12, "{secant}");
        // Falling with ρ_p (no bracket): a factor 4 towards the target, not the secant.
        let wrong = next_x(&[(3.2, 0.44), (1.8, 0.85)]);
        assert!((wrong - (1.8 - LN4)).abs() < 1e-12, "{wrong}");
        // Bracketed, and the secant through the last two would leave the bracket: false
        // position between the nearest runs below (1.0, −0.3) and above (2.0, 0.1).
        let points = [(2.0, 0.1), (1.0, -0.3), (1.2, -0.31)];
        let fp = next_x(&points);
        assert!((fp - (1.0 + 0.3 * 1.0 / 0.4)).abs() < 1e-12, "{fp}");
        // Bracketed and the secant inside: the secant.
        let points = [(2.0, 0.2), (1.0, -0.2)];
        assert!((next_x(&points) - 1.5).abs() < 1e-12);
    }
}
