//! `fpz calibrate`: fit the cohesive law's tensile strength f_t and fracture energy G_F (and
//! pick its shape among those given, and Young's modulus E where freed) to a target — a peak
//! load, a measured load–CMOD curve, measured displacement fields ([`fields`]), or several.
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
//!
//! With fields, every residual is weighed by its noise ([`target`]), and the fit reports the
//! standard errors of the fitted parameters and their correlation ([`uncertainty`]; one more
//! run per fitted parameter for the Jacobian at the fit), the misfit per source and line, and
//! the parameters it held fixed.

pub mod assumption;
pub mod fields;
pub mod forward;
pub mod law_shape;
pub mod levenberg_marquardt;
pub mod mesh_choice;
pub mod progress;
pub mod target;
pub mod uncertainty;

use crate::atomic_file::write_atomic;
use crate::cohesive::LawSpec;
use crate::error::{Error, Result};
use crate::output::chart::{Chart, Series};
use crate::scene::Scene;
use assumption::{Assumption, Parameters};
use fields::{FieldProbe, SourceMisfit};
use forward::{Extent, Forward, ModelCurve, ModelRun};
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
    /// Fit Young's modulus E too (a factor on every material's).
    pub free_young: bool,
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
    /// E / E⁰ (1 unless E is freed).
    pub young_factor: f64,
    /// ½ Σ r² at the fit (weighed residuals with fields, newtons without).
    pub cost: f64,
    /// With fields: the misfit per source at the fit, and the parameters' uncertainty.
    pub fields: Option<FieldFit>,
}

/// What a fit to fields reports besides the parameters.
#[derive(Clone, Debug, serde::Serialize)]
pub struct FieldFit {
    pub sources: Vec<SourceMisfit>,
    /// The uncertainty from the Jacobian and the noise, or why there is none (written as
    /// `{"unavailable": reason}`).
    #[serde(serialize_with = "uncertainty::serialize_or_reason")]
    pub uncertainty: std::result::Result<uncertainty::Uncertainty, String>,
    /// The parameters held fixed and at what.
    pub fixed: Vec<String>,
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

/// RMS of a residual vector (NaN if empty: no such residual).
fn rms(r: &[f64]) -> f64 {
    (r.iter().map(|v| v * v).sum::<f64>() / r.len() as f64).sqrt()
}

/// The load residuals (N) of a computed curve against the target: the curve's points, then
/// the peak.
fn load_residuals(curve: &ModelCurve, target: &Target) -> Vec<f64> {
    let mut r = Vec::new();
    if let Some((pts, _)) = &target.curve {
        r.extend(pts.iter().map(|&(c, p)| curve.load_at(c) - p));
    }
    if let Some(p) = target.peak_n {
        r.push(curve.peak().1 - p);
    }
    r
}

/// The residual vector of a forward run: the load residuals (weighed by 1/σ_P with fields),
/// then every source's field residuals.
fn residuals(run: &ModelRun, target: &Target, probe: Option<&FieldProbe>) -> Result<Vec<f64>> {
    let w = target.load_weight();
    let mut r: Vec<f64> = (load_residuals(&run.curve, target).into_iter())
        .map(|v| w * v)
        .collect();
    if let (Some(f), Some(p)) = (&target.fields, probe) {
        let du = fields::model_increment(&run.curve, &run.fields, f)?;
        for m in fields::misfits(f, p, &du)? {
            r.extend(m.residuals);
        }
    }
    Ok(r)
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
    let peak_only = opts.target.curve.is_none() && opts.target.fields.is_none();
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
    if peak_only && opts.free_young {
        return Err(Error::input(
            "calibrate: --free e needs a curve or fields: the peak alone cannot fix E as well",
        ));
    }
    let mut fwd = Forward::new(scene, opts.step, opts.threads)?;
    let probe = (opts.target.fields.as_ref())
        .map(|f| FieldProbe::new(fwd.mesh(), f))
        .transpose()?;
    let parameters = Parameters {
        assumption,
        free_young: opts.free_young,
        start: (ft0, gf0),
    };
    let plan = FitPlan::new(scene, opts, &fwd, parameters, probe.as_ref());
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
            .min_by(|&a, &b| fits[a].cost.total_cmp(&fits[b].cost))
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

/// What the fit of every law shape shares: the target, the parameters, the
/// Levenberg–Marquardt settings and how far the forward runs go.
struct FitPlan<'a> {
    target: &'a Target,
    parameters: Parameters,
    probe: Option<&'a FieldProbe>,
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
        parameters: Parameters,
        probe: Option<&'a FieldProbe>,
    ) -> FitPlan<'a> {
        let target = &opts.target;
        let peak_only = target.curve.is_none() && target.fields.is_none();
        // How far each run goes: past the last measured CMOD for a curve; for fields, past
        // their later state; for a peak alone, to 90 % of the peak after it. The final runs
        // go on to the scene's stop fraction.
        let max_cmod = (target.curve.as_ref())
            .map(|(pts, _)| pts.iter().map(|p| p.0).fold(0.0, f64::max) + 2.0 * fwd.step());
        let fit_extent = Extent {
            stop_load_fraction: match (&target.curve, &target.fields) {
                (Some(_), _) => 0.0,
                (None, Some(f)) => f.stop_load_fraction(),
                (None, None) => 0.9,
            },
            max_cmod,
        };
        let full_extent = Extent {
            stop_load_fraction: if peak_only {
                scene.analysis.stop_load_fraction
            } else {
                fit_extent.stop_load_fraction
            },
            max_cmod,
        };
        let n_residuals = target.load_residuals();
        let settings = levenberg_marquardt::Settings {
            h: (1.0 + ONE_PERCENT).ln(),
            max_iterations: opts.max_iterations,
            tol_x: 1e-4,
            // Loads alone: |r_i| ≲ 1e-4 of the largest target load on average, far below any
            // measurement and about the sampling noise of the computed peak. Weighed residuals
            // are O(1) at the fit: only the step size ends the fit.
            tol_cost: match target.fields {
                None => 0.5 * n_residuals as f64 * (1e-4 * target.load_scale()).powi(2),
                Some(_) => 0.0,
            },
            max_retries: 10,
            max_step: 0.5,
        };
        FitPlan {
            target,
            parameters,
            probe,
            young: fwd.young(),
            settings,
            fit_extent,
            full_extent,
        }
    }

    /// One forward run at (f_t, G_F, E/E⁰), with the fields where the target has them.
    fn run(
        &self,
        fwd: &mut Forward,
        base: &LawSpec,
        (ft, gf, e): (f64, f64, f64),
        extent: Extent,
    ) -> Result<ModelRun> {
        fwd.set_young_factor(e)?;
        fwd.run(&base.with_strength_and_energy(ft, gf), extent, self.probe)
    }

    /// The parameters held fixed, for the report.
    fn fixed(&self, gf: f64) -> Vec<String> {
        let mut fixed = Vec::new();
        match self.parameters.assumption {
            Assumption::None => {}
            Assumption::CharacteristicLength => fixed.push(format!(
                "G_F = {:.4} N/m, tied to f_t by the scene's l_ch",
                1e3 * gf
            )),
            Assumption::Gf(g) => fixed.push(format!("G_F = {:.4} N/m (--fix)", 1e3 * g)),
            Assumption::Ft(f) => fixed.push(format!("f_t = {f:.4} MPa (--fix)")),
        }
        if !self.parameters.free_young {
            fixed.push(format!(
                "E = {:.0} MPa, the scene's (free it with --free e)",
                self.young
            ));
        }
        fixed
    }
}

/// Fit the parameters of one law shape (`base`: the shape's law with the scene's values), then
/// its final curve, the sensitivity runs at +1 % f_t and +1 % G_F, and with fields the
/// Jacobian at the fit.
fn fit_shape(
    fwd: &mut Forward,
    shape: &str,
    base: &LawSpec,
    plan: &FitPlan,
    progress: &mut dyn FnMut(&Progress),
) -> Result<LawFit> {
    let params = plan.parameters;
    let target = plan.target;
    let w = target.load_weight();
    let fit = levenberg_marquardt::minimize(&params.x0(), plan.settings, |x| {
        let (ft, gf, e) = params.values(x);
        let run = plan.run(fwd, base, (ft, gf, e), plan.fit_extent)?;
        let r = residuals(&run, target, plan.probe)?;
        progress(&Progress::Run {
            run: fwd.runs,
            law: shape,
            ft_mpa: ft,
            gf_n_per_mm: gf,
            peak_n: run.curve.peak().1,
            rms_n: rms(&r[..target.load_residuals()]) / w,
        });
        Ok(r)
    })?;
    let (ft, gf, e) = params.values(&fit.x);
    let final_run = plan.run(fwd, base, (ft, gf, e), plan.full_extent)?;
    let up_ft = plan.run(
        fwd,
        base,
        (ft * (1.0 + ONE_PERCENT), gf, e),
        plan.full_extent,
    )?;
    let up_gf = plan.run(
        fwd,
        base,
        (ft, gf * (1.0 + ONE_PERCENT), e),
        plan.full_extent,
    )?;
    let curve = final_run.curve.clone();
    let sens = |other: &ModelCurve| {
        let dp = other.peak().1 - curve.peak().1;
        Sensitivity {
            peak_per_1_percent_n: dp,
            peak_per_unit_ln_n: dp / (1.0 + ONE_PERCENT).ln(),
            post_peak_rms_per_1_percent_n: post_peak_rms(&curve, other),
        }
    };
    let fields = match (&target.fields, plan.probe) {
        (Some(f), Some(probe)) => {
            let du = fields::model_increment(&final_run.curve, &final_run.fields, f)?;
            Some(FieldFit {
                sources: fields::misfits(f, probe, &du)?,
                uncertainty: jacobian_at(fwd, base, plan, &fit)?,
                fixed: plan.fixed(gf),
            })
        }
        _ => None,
    };
    let rms_n = rms(&fit.residual[..target.load_residuals()]) / w;
    progress(&Progress::Fitted {
        law: shape,
        ft_mpa: ft,
        gf_n_per_mm: gf,
        rms_n,
        iterations: fit.iterations,
    });
    Ok(LawFit {
        law: shape.to_string(),
        ft_mpa: ft,
        gf_n_per_mm: gf,
        lch_mm: e * plan.young * gf / (ft * ft),
        peak: curve.peak(),
        rms_n,
        iterations: fit.iterations,
        converged: fit.converged,
        sensitivity_ft: sens(&up_ft.curve),
        sensitivity_gf: sens(&up_gf.curve),
        young_factor: e,
        cost: fit.cost,
        fields,
        curve,
    })
}

/// The uncertainty at the fit: J_j = (r(x̂ + h e_j) − r(x̂))/h, one run per fitted parameter.
fn jacobian_at(
    fwd: &mut Forward,
    base: &LawSpec,
    plan: &FitPlan,
    fit: &levenberg_marquardt::Fit,
) -> Result<std::result::Result<uncertainty::Uncertainty, String>> {
    let h = plan.settings.h;
    let (m, n) = (fit.residual.len(), fit.x.len());
    let mut jac = vec![vec![0.0; n]; m];
    for j in 0..n {
        let mut x = fit.x.clone();
        x[j] += h;
        let run = plan.run(fwd, base, plan.parameters.values(&x), plan.fit_extent)?;
        let r = residuals(&run, plan.target, plan.probe)?;
        for i in 0..m {
            jac[i][j] = (r[i] - fit.residual[i]) / h;
        }
    }
    Ok(uncertainty::from_jacobian(
        plan.parameters.names(),
        &jac,
        &fit.residual,
    ))
}

impl LawFit {
    fn to_json(&self) -> Value {
        json!({
            "law": self.law,
            "ft_MPa": self.ft_mpa,
            "gf_N_per_mm": self.gf_n_per_mm,
            "gf_N_per_m": 1e3 * self.gf_n_per_mm,
            "characteristic_length_mm": self.lch_mm,
            "young_factor": self.young_factor,
            "fields": self.fields,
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
                "fields": self.target.fields.as_ref().map(|f| json!({
                    "sources": f.sources.iter().map(|s| json!({"label": s.label, "files": s.files, "points": s.xy.len()})).collect::<Vec<_>>(),
                    "from": f.from.0, "to": f.to.0,
                    "noise_mm": match f.noise { fields::Noise::Given(s) => json!(s), fields::Noise::Predicted => json!("per point: the sources' std column (fpz dic's prediction)") },
                })),
                "load_noise_N": self.target.fields.as_ref().map(|_| 1.0 / self.target.load_weight()),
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
