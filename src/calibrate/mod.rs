//! `fpz calibrate`: fit the cohesive law's tensile strength f_t and fracture energy G_F (and
//! pick its shape among those given) to a target — a peak load, a measured load–CMOD curve, or
//! both.
//!
//! Residuals (N): for a curve, r_i = P_model(CMOD_i) − P_i at every measured point (the model
//! curve interpolated linearly in CMOD); for a peak, r = P_max,model − P_target. They are
//! minimized by Levenberg–Marquardt in log-parameters ([`levenberg_marquardt`]) on one model
//! built once ([`forward`]). A peak alone fixes one parameter only: the other is tied by an
//! [`assumption::Assumption`] (default: the scene's characteristic length l_ch = E G_F/f_t²).
//! With several shapes, the one with the smallest RMS residual is chosen; a peak alone cannot
//! tell shapes apart (each fits it exactly), so then the first shape given is kept.
//!
//! Sensitivity at the fit: the change of the peak load, and the RMS change of the post-peak
//! curve (at the fitted curve's post-peak CMOD samples), for a +1 % change of f_t alone and of
//! G_F alone — two extra runs per shape.

pub mod assumption;
pub mod forward;
pub mod law_shape;
pub mod levenberg_marquardt;
pub mod mesh_choice;
pub mod progress;
pub mod target;

use crate::atomic_file::write_atomic;
use crate::cohesive::LawSpec;
use crate::error::{Error, Result};
use crate::output::chart::{Chart, Series};
use crate::scene::Scene;
use assumption::Assumption;
use forward::{Extent, Forward, ModelCurve};
pub use progress::Progress;
use serde_json::{json, Value};
use std::path::Path;
pub use target::Target;

/// The relative parameter change of the sensitivity and of the finite-difference Jacobian.
pub const ONE_PERCENT: f64 = 0.01;

/// What the user asked for.
#[derive(Clone, Debug)]
pub struct Options {
    pub target: Target,
    /// Law shapes to try (see [`law_shape::shapes`]); empty = the scene's own law.
    pub laws: Vec<String>,
    /// `--fix`; `None` = the default for the target (l_ch for a peak, nothing for a curve).
    pub fix: Option<Assumption>,
    /// CMOD step of the forward runs (mm); default the scene's first step.
    pub step: Option<f64>,
    pub max_iterations: usize,
    pub threads: usize,
}

/// ∂(peak) and the RMS change of the post-peak curve per +1 % of one parameter (N).
#[derive(Clone, Copy, Debug, serde::Serialize)]
pub struct Sensitivity {
    pub peak_per_1_percent_n: f64,
    pub peak_per_unit_ln_n: f64,
    pub post_peak_rms_per_1_percent_n: f64,
}

/// The fit of one law shape.
#[derive(Clone, Debug)]
pub struct LawFit {
    pub law: String,
    pub ft_mpa: f64,
    pub gf_n_per_mm: f64,
    pub lch_mm: f64,
    pub peak: (f64, f64),
    pub rms_n: f64,
    pub iterations: usize,
    pub converged: bool,
    pub curve: ModelCurve,
    pub sensitivity_ft: Sensitivity,
    pub sensitivity_gf: Sensitivity,
}

pub struct Calibration {
    pub target: Target,
    pub assumption: Assumption,
    pub assumption_text: String,
    pub notes: Vec<String>,
    pub fits: Vec<LawFit>,
    pub best: usize,
    pub runs: usize,
    pub solver: &'static str,
    pub step_mm: f64,
    pub start: (f64, f64),
}

/// RMS of a residual vector.
fn rms(r: &[f64]) -> f64 {
    (r.iter().map(|v| v * v).sum::<f64>() / r.len().max(1) as f64).sqrt()
}

/// The residual vector of a computed curve against the target.
fn residuals(curve: &ModelCurve, target: &Target) -> Vec<f64> {
    let mut r = Vec::new();
    if let Some((pts, _)) = &target.curve {
        r.extend(pts.iter().map(|&(c, p)| curve.load_at(c) - p));
    }
    if let Some(p) = target.peak_n {
        r.push(curve.peak().1 - p);
    }
    r
}

/// RMS difference of two curves at the post-peak samples of the first.
fn post_peak_rms(base: &ModelCurve, other: &ModelCurve) -> f64 {
    let d: Vec<f64> = base
        .post_peak()
        .iter()
        .map(|&(c, p)| other.load_at(c) - p)
        .collect();
    rms(&d)
}

/// Calibrate the scene's cohesive law to the target, silently (see [`calibrate_with_progress`]).
pub fn calibrate(scene: &Scene, opts: &Options) -> Result<Calibration> {
    calibrate_with_progress(scene, opts, &mut |_| {})
}

/// Calibrate the scene's cohesive law to the target, telling `progress` of every forward run
/// of a fit and of every fitted law shape.
pub fn calibrate_with_progress(
    scene: &Scene,
    opts: &Options,
    progress: &mut dyn FnMut(&Progress),
) -> Result<Calibration> {
    opts.target.check()?;
    let scene_law = &scene
        .interface
        .as_ref()
        .ok_or_else(|| Error::input("calibrate: the scene has no [interface]: nothing to fit"))?
        .law;
    let (ft0, gf0) = scene_law.strength_and_energy().ok_or_else(|| {
        Error::input("calibrate: the scene's law is 'bpm', which has no (f_t, G_F) pair to fit")
    })?;
    let shapes: Vec<&'static str> = if opts.laws.is_empty() {
        vec![law_shape::parse_shape(scene_law.name())?]
    } else {
        opts.laws
            .iter()
            .map(|s| law_shape::parse_shape(s))
            .collect::<Result<_>>()?
    };
    let mut notes = Vec::new();
    let peak_only = opts.target.curve.is_none();
    let assumption = match (opts.fix, peak_only) {
        (Some(a), _) => a,
        (None, true) => Assumption::CharacteristicLength,
        (None, false) => Assumption::None,
    };
    if peak_only {
        notes.push(
            "one number (the peak load) cannot fix two parameters (f_t and G_F): many pairs give the same peak; one is tied by the stated assumption".to_string(),
        );
        if shapes.len() > 1 {
            notes.push(format!(
                "the peak alone cannot tell law shapes apart (each fits it exactly): the first given, '{}', is kept",
                shapes[0]
            ));
        }
    }
    let mut fwd = Forward::new(scene, opts.step, opts.threads)?;
    let plan = FitPlan::new(scene, opts, &fwd, assumption, (ft0, gf0));
    let lch0 = plan.young * gf0 / (ft0 * ft0);
    let mut fits = Vec::new();
    for shape in &shapes {
        let base = law_shape::shape_spec(shape, scene_law)?;
        fits.push(fit_shape(&mut fwd, shape, &base, &plan, progress)?);
    }
    let best = if peak_only {
        0
    } else {
        (0..fits.len())
            .min_by(|&a, &b| fits[a].rms_n.total_cmp(&fits[b].rms_n))
            .unwrap_or(0)
    };
    Ok(Calibration {
        target: opts.target.clone(),
        assumption,
        assumption_text: assumption.describe(lch0),
        notes,
        fits,
        best,
        runs: fwd.runs,
        solver: fwd.solver,
        step_mm: fwd.step(),
        start: (ft0, gf0),
    })
}

/// What the fit of every law shape shares: the target, the tie, the start, the
/// Levenberg–Marquardt settings and how far the forward runs go.
struct FitPlan<'a> {
    target: &'a Target,
    assumption: Assumption,
    /// The scene's (f_t, G_F).
    start: (f64, f64),
    /// Young's modulus E of the bulk (l_ch = E G_F / f_t²).
    young: f64,
    settings: levenberg_marquardt::Settings,
    /// Runs during the fit.
    fit_extent: Extent,
    /// The final run and the sensitivity runs.
    full_extent: Extent,
}

impl<'a> FitPlan<'a> {
    fn new(
        scene: &Scene,
        opts: &'a Options,
        fwd: &Forward,
        assumption: Assumption,
        start: (f64, f64),
    ) -> FitPlan<'a> {
        let peak_only = opts.target.curve.is_none();
        // How far each run goes: past the last measured CMOD for a curve, to 90 % of the peak
        // after it for a peak alone; the final runs go on to the scene's stop fraction.
        let fit_extent = match &opts.target.curve {
            Some((pts, _)) => Extent {
                stop_load_fraction: 0.0,
                max_cmod: Some(pts.iter().map(|p| p.0).fold(0.0, f64::max) + 2.0 * fwd.step()),
            },
            None => Extent {
                stop_load_fraction: 0.9,
                max_cmod: None,
            },
        };
        let full_extent = Extent {
            stop_load_fraction: if peak_only {
                scene.analysis.stop_load_fraction
            } else {
                0.0
            },
            max_cmod: fit_extent.max_cmod,
        };
        let n_residuals = opts.target.curve.as_ref().map_or(0, |c| c.0.len())
            + usize::from(opts.target.peak_n.is_some());
        let load_scale = opts
            .target
            .curve
            .iter()
            .flat_map(|c| c.0.iter().map(|p| p.1))
            .chain(opts.target.peak_n)
            .fold(0.0, f64::max);
        let settings = levenberg_marquardt::Settings {
            h: (1.0 + ONE_PERCENT).ln(),
            max_iterations: opts.max_iterations,
            tol_x: 1e-4,
            // |r_i| ≲ 1e-4 of the largest target load on average: far below any measurement,
            // and about the sampling noise of the computed peak.
            tol_cost: 0.5 * n_residuals as f64 * (1e-4 * load_scale).powi(2),
            max_retries: 4,
        };
        FitPlan {
            target: &opts.target,
            assumption,
            start,
            young: fwd.young(),
            settings,
            fit_extent,
            full_extent,
        }
    }
}

/// Fit (f_t, G_F) of one law shape (`base`: the shape's law with the scene's values), then
/// its final curve and the sensitivity runs at +1 % f_t and +1 % G_F.
fn fit_shape(
    fwd: &mut Forward,
    shape: &str,
    base: &LawSpec,
    plan: &FitPlan,
    progress: &mut dyn FnMut(&Progress),
) -> Result<LawFit> {
    let (ft0, gf0) = plan.start;
    let assumption = plan.assumption;
    let x0 = assumption.start(ft0, gf0);
    let target = plan.target;
    let fit = levenberg_marquardt::minimize(&x0, plan.settings, |x| {
        let (ft, gf) = assumption.params(x, ft0, gf0);
        let curve = fwd.curve(&base.with_strength_and_energy(ft, gf), plan.fit_extent)?;
        let r = residuals(&curve, target);
        progress(&Progress::Run {
            run: fwd.runs,
            law: shape,
            ft_mpa: ft,
            gf_n_per_mm: gf,
            peak_n: curve.peak().1,
            rms_n: rms(&r),
        });
        Ok(r)
    })?;
    let (ft, gf) = assumption.params(&fit.x, ft0, gf0);
    let run = |fwd: &mut Forward, ft: f64, gf: f64| {
        fwd.curve(&base.with_strength_and_energy(ft, gf), plan.full_extent)
    };
    let curve = run(fwd, ft, gf)?;
    let up_ft = run(fwd, ft * (1.0 + ONE_PERCENT), gf)?;
    let up_gf = run(fwd, ft, gf * (1.0 + ONE_PERCENT))?;
    let sens = |other: &ModelCurve| {
        let dp = other.peak().1 - curve.peak().1;
        Sensitivity {
            peak_per_1_percent_n: dp,
            peak_per_unit_ln_n: dp / (1.0 + ONE_PERCENT).ln(),
            post_peak_rms_per_1_percent_n: post_peak_rms(&curve, other),
        }
    };
    progress(&Progress::Fitted {
        law: shape,
        ft_mpa: ft,
        gf_n_per_mm: gf,
        rms_n: rms(&fit.residual),
        iterations: fit.iterations,
    });
    Ok(LawFit {
        law: shape.to_string(),
        ft_mpa: ft,
        gf_n_per_mm: gf,
        lch_mm: plan.young * gf / (ft * ft),
        peak: curve.peak(),
        rms_n: rms(&fit.residual),
        iterations: fit.iterations,
        converged: fit.converged,
        sensitivity_ft: sens(&up_ft),
        sensitivity_gf: sens(&up_gf),
        curve,
    })
}

impl LawFit {
    fn to_json(&self) -> Value {
        json!({
            "law": self.law,
            "ft_MPa": self.ft_mpa,
            "gf_N_per_mm": self.gf_n_per_mm,
            "gf_N_per_m": 1e3 * self.gf_n_per_mm,
            "characteristic_length_mm": self.lch_mm,
            "peak": { "load_N": self.peak.1, "cmod_mm": self.peak.0 },
            "residual_rms_N": self.rms_n,
            "iterations": self.iterations,
            "converged": self.converged,
            "status": self.curve.status,
            "sensitivity": {
                "ln_ft": self.sensitivity_ft,
                "ln_gf": self.sensitivity_gf,
            },
        })
    }
}

impl Calibration {
    /// The chosen fit.
    pub fn best(&self) -> &LawFit {
        &self.fits[self.best]
    }

    pub fn to_json(&self) -> Value {
        let b = self.best();
        json!({
            "target": {
                "peak_load_N": self.target.peak_n,
                "curve": self.target.curve.as_ref().map(|(p, src)| json!({"file": src, "points": p.len()})),
            },
            "assumption": self.assumption_text,
            "notes": self.notes,
            "start": { "ft_MPa": self.start.0, "gf_N_per_mm": self.start.1 },
            "best": { "law": b.law, "ft_MPa": b.ft_mpa, "gf_N_per_mm": b.gf_n_per_mm, "residual_rms_N": b.rms_n },
            "fits": self.fits.iter().map(LawFit::to_json).collect::<Vec<_>>(),
            "model_runs": self.runs,
            "solver": self.solver,
            "cmod_step_mm": self.step_mm,
        })
    }

    /// The fitted curves against the target, as one SVG chart.
    pub fn figure(&self, title: &str) -> String {
        let mut chart = Chart::new(title, "CMOD (mm)", "load (N)");
        for f in &self.fits {
            chart = chart.with(Series::line(
                format!(
                    "{}: f_t = {:.3} MPa, G_F = {:.1} N/m",
                    f.law,
                    f.ft_mpa,
                    1e3 * f.gf_n_per_mm
                ),
                f.curve.points.clone(),
            ));
        }
        if let Some((pts, _)) = &self.target.curve {
            chart = chart.with(Series::points("measured", pts.clone()));
        }
        if let Some(p) = self.target.peak_n {
            let c = self.best().peak.0;
            chart = chart.with(Series::points(
                format!("target peak {p:.0} N"),
                vec![(c, p)],
            ));
        }
        chart.svg()
    }

    /// Write `calibration.json` and `calibration.svg` into `out` (created if needed).
    pub fn write(&self, out: &Path, title: &str) -> Result<()> {
        std::fs::create_dir_all(out).map_err(|e| Error::io(out, e))?;
        let text = serde_json::to_string_pretty(&self.to_json()).expect("json");
        write_atomic(&out.join("calibration.json"), text.as_bytes())?;
        write_atomic(&out.join("calibration.svg"), self.figure(title).as_bytes())
    }
}
