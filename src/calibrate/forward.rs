//! The forward model of a calibration: the scene's model, built once, run for one law
//! (shape, f_t, G_F) at a time, recording only (CMOD, load) per converged step — no VTK, no
//! files. Only the law changes between runs, so the mesh, the bulk stiffness and the penalty
//! K_n stay fixed (K_n is the scene's, or its default factor·E/h).
//!
//! Steps are uniform in CMOD (max_step = step), so that the sampled curve — and the peak and
//! the interpolated loads derived from it — depend smoothly on the parameters, which the
//! finite-difference Jacobian of the optimizer needs.
//!
//! With a [`FieldProbe`], a run also records the displacement at the measured points of every
//! step (the whole field is recovered for that, one sparse solve per step under the condensed
//! solver). Where Young's modulus is fitted too, [`Forward::set_young_factor`] rebuilds the
//! model with every material's E scaled by one factor; the penalty K_n stays the first
//! build's.

use crate::calibrate::fields::FieldProbe;
use crate::cohesive::LawSpec;
use crate::error::{Error, Result};
use crate::model::Model;
use crate::post::peak_between_steps::peak_between_steps;
use crate::scene::{AnalysisSpec, Control, Scene};
use crate::solver::{corrector, path};
use crate::units::Quantity;

/// A forward run: its curve and, when probed, the model's displacement at the measured points
/// at each point of the curve (`fields[k]` at `curve.points[k]`).
pub struct ModelRun {
    pub curve: ModelCurve,
    pub fields: Vec<Vec<[f64; 2]>>,
}

/// A computed load–CMOD curve: (CMOD mm, load N) per converged step, CMOD increasing.
#[derive(Clone, Debug)]
pub struct ModelCurve {
    pub points: Vec<(f64, f64)>,
    /// How the run ended (path-following status).
    pub status: String,
}

impl ModelCurve {
    /// The peak (CMOD, load) between steps ([`peak_between_steps`]: the vertex of the parabola
    /// through the largest sampled load and its two neighbours, or the largest sample itself at
    /// an end or if the parabola is not concave).
    pub fn peak(&self) -> (f64, f64) {
        let p = &self.points;
        let k = (0..p.len())
            .max_by(|&a, &b| p[a].1.total_cmp(&p[b].1))
            .unwrap_or(0);
        match peak_between_steps(p, k) {
            Some(v) => (v.cmod_mm.unwrap_or(p[k].0), v.load_n),
            None => (0.0, 0.0),
        }
    }

    /// The load at a CMOD by linear interpolation between samples; beyond the computed range
    /// the nearest end value (a run stopped early then counts as a misfit, not a failure).
    pub fn load_at(&self, cmod: f64) -> f64 {
        let p = &self.points;
        match p.iter().position(|&(c, _)| c >= cmod) {
            None => p.last().map_or(0.0, |q| q.1),
            Some(0) => p[0].1,
            Some(i) => {
                let ((c0, l0), (c1, l1)) = (p[i - 1], p[i]);
                if c1 > c0 {
                    l0 + (l1 - l0) * (cmod - c0) / (c1 - c0)
                } else {
                    l1
                }
            }
        }
    }

    /// The samples after the peak (CMOD beyond the peak's).
    pub fn post_peak(&self) -> Vec<(f64, f64)> {
        let (cp, _) = self.peak();
        self.points
            .iter()
            .copied()
            .filter(|&(c, _)| c > cp)
            .collect()
    }
}

/// How far each forward run goes.
#[derive(Clone, Copy, Debug)]
pub struct Extent {
    /// Stop when the load falls below this fraction of the peak after the peak.
    pub stop_load_fraction: f64,
    /// Stop at this CMOD (mm), if given.
    pub max_cmod: Option<f64>,
}

pub struct Forward {
    model: Model,
    /// The scene the model was built from, and the factor on its materials' E.
    scene: Scene,
    young_factor: f64,
    penalty: f64,
    analysis: AnalysisSpec,
    threads: usize,
    scale: f64,
    /// Forward runs so far.
    pub runs: usize,
    /// The solver the path follower chose ("condensed" or "full").
    pub solver: &'static str,
}

impl Forward {
    /// Build the scene's model once. `step` overrides the scene's first CMOD step (mm).
    pub fn new(scene: &Scene, step: Option<f64>, threads: usize) -> Result<Forward> {
        if scene.interface.is_none() {
            return Err(Error::input(
                "calibrate: the scene has no [interface] (a linear scene has no cohesive law to fit)",
            ));
        }
        if scene.analysis.control != Control::Cmod {
            return Err(Error::input(format!(
                "calibrate: the scene's analysis.control is {:?}; calibration follows the curve under control = \"cmod\"",
                scene.analysis.control
            )));
        }
        let model = Model::build(scene, threads)?;
        let law = model
            .law
            .as_deref()
            .expect("a scene with an interface has a law");
        let penalty = law.normal_stiffness();
        let mut analysis = scene.analysis.clone();
        let h = step
            .or(analysis.step)
            .unwrap_or(law.critical_opening() / 40.0);
        if !(h.is_finite() && h > 0.0) {
            return Err(Error::input(format!(
                "calibrate: --step must be > 0, got {h}"
            )));
        }
        analysis.step = Some(h);
        analysis.max_step = Some(h);
        analysis.min_step = Some(h * 1e-3);
        let (fx, fy) = (0..model.mesh.nodes.len()).fold((0.0, 0.0), |(x, y), k| {
            (x + model.q_full[2 * k], y + model.q_full[2 * k + 1])
        });
        Ok(Forward {
            model,
            scene: scene.clone(),
            young_factor: 1.0,
            penalty,
            analysis,
            threads,
            scale: (fx * fx + fy * fy).sqrt(),
            runs: 0,
            solver: "",
        })
    }

    /// The uniform CMOD step of every run (mm).
    pub fn step(&self) -> f64 {
        self.analysis.step.unwrap_or(0.0)
    }

    /// The model's mesh (the measured points are located in it).
    pub fn mesh(&self) -> &crate::mesh::Mesh {
        &self.model.mesh
    }

    /// The model's Young's modulus (first material), for l_ch = E G_F / f_t².
    pub fn young(&self) -> f64 {
        self.model.materials.first().map_or(f64::NAN, |m| m.e)
    }

    /// Scale every material's Young's modulus by `factor` (relative to the scene's), rebuilding
    /// the model if it changes.
    pub fn set_young_factor(&mut self, factor: f64) -> Result<()> {
        if factor == self.young_factor {
            return Ok(());
        }
        let mut scene = self.scene.clone();
        for m in &mut scene.materials {
            m.e = Quantity(m.e.0 * factor);
        }
        let law = self.model.law.take();
        self.model = Model::build(&scene, self.threads)?;
        self.model.law = law;
        self.young_factor = factor;
        Ok(())
    }

    /// Run the law `spec` with (f_t, G_F) and return its load–CMOD curve.
    pub fn curve(&mut self, spec: &LawSpec, extent: Extent) -> Result<ModelCurve> {
        Ok(self.run(spec, extent, None)?.curve)
    }

    /// Run the law `spec`: its load–CMOD curve and, with a probe, the field at the measured
    /// points of every step.
    pub fn run(
        &mut self,
        spec: &LawSpec,
        extent: Extent,
        probe: Option<&FieldProbe>,
    ) -> Result<ModelRun> {
        let law = spec
            .build(self.penalty)
            .map_err(|e| Error::input(format!("calibrate: law {}: {e}", spec.name())))?;
        self.model.law = Some(law);
        let mut a = self.analysis.clone();
        a.stop_load_fraction = extent.stop_load_fraction;
        a.max_cmod = extent.max_cmod.map(Quantity);
        let mut points = Vec::new();
        let mut fields = Vec::new();
        let scale = self.scale;
        let model = &self.model;
        // Without a probe only the load–CMOD points are needed: the states stay pending.
        let mut corrector = corrector::select(model, &a, self.threads)?;
        let mut u_full = vec![0.0; model.dofs.n_total()];
        let stats = path::run_resumable(model, &a, corrector.as_mut(), None, |step| {
            if let Some(c) = step.rec.cmod {
                points.push((c, step.rec.lambda.abs() * scale));
                if let Some(probe) = probe {
                    model.expand(&step.whole()?.u, &mut u_full);
                    fields.push(probe.sample(&u_full));
                }
            }
            Ok(())
        })?;
        self.runs += 1;
        self.solver = stats.solver;
        let status = match stats.status {
            path::Status::Completed(s) => format!("completed: {s}"),
            path::Status::Failed(s) => format!("failed: {s}"),
        };
        if points.len() < 3 {
            return Err(Error::Numerical(format!(
                "calibrate: the run with law {} stopped after {} steps ({status})",
                spec.name(),
                points.len()
            )));
        }
        Ok(ModelRun {
            curve: ModelCurve { points, status },
            fields,
        })
    }
}
