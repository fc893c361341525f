//! The controls of the path following: the constraint g(Δu, Δλ) = 0 each imposes on a step of
//! size s, the first step of each, and the phases of dissipation control.
//!
//!   load          g = Δλ − s
//!   CMOD          g = (∂CMOD/∂u)ᵀΔu − s                      (the mouth opens)
//!   displacement  g = cᵀΔu ∓ s, c the mean of a group's component (it follows the load)
//!   dissipation   g = ½(λ₀ qᵀΔu − Δλ qᵀu₀) − s,  i.e. ΔD = s   (Gutiérrez 2004)
//!   arc length    ‖Δu‖ = s                                   (Crisfield, cylindrical)
//!
//! Dissipation control runs in phases: CMOD control while the interface is elastic (nothing
//! dissipates yet), arc length where a CMOD step fails or jumps (damage starting right at a
//! limit point), and dissipation control once the interface dissipates.

use crate::error::{Error, Result};
use crate::model::Model;
use crate::scene::{AnalysisSpec, Component, Control};
use crate::solver::corrector::Corrector;
use crate::solver::cursor::Cursor;
use crate::solver::dot;
use crate::solver::newton::{Constraint, Functional};

/// The constraint functionals c of a model, built once (shared, so a corrector can cache
/// what it derives from them).
pub struct Controls {
    /// c = 0 (load control).
    none: Functional,
    cmod: Option<Functional>,
    /// The displacement functional and the sign that makes it follow the load.
    displacement: Option<(Functional, f64)>,
}

impl Controls {
    /// An input error when `spec` asks for a control the mesh cannot give (a displacement
    /// group it lacks, CMOD points that are missing, coincide or are fixed).
    pub fn new(model: &Model, spec: &AnalysisSpec) -> Result<Self> {
        let n = model.dofs.n_free;
        let cmod: Option<Functional> = model.cmod_gradient().map(Into::into);
        let displacement = match &spec.displacement {
            Some(d) => {
                let nodes = model.mesh.group_nodes(&d.group).ok_or_else(|| {
                    Error::input(format!(
                        "analysis.displacement: unknown group '{}'; the mesh has: {}",
                        d.group,
                        model.mesh.group_names().join(", ")
                    ))
                })?;
                let comp = if d.component == Component::X { 0 } else { 1 };
                let mut c = vec![0.0; n];
                for &k in &nodes {
                    let e = model.dofs.eq[2 * k + comp];
                    if e != crate::dofs::FIXED {
                        c[e] += 1.0 / nodes.len() as f64;
                    }
                }
                let sign = if dot(&c, &model.q) < 0.0 { -1.0 } else { 1.0 };
                Some((Functional::from(c), sign))
            }
            None => None,
        };
        if matches!(spec.control, Control::Cmod | Control::Dissipation) && cmod.is_none() {
            return Err(Error::input(format!(
                "control = \"{}\" needs the CMOD groups {:?} in the mesh (measure.cmod)",
                if spec.control == Control::Cmod {
                    "cmod"
                } else {
                    "dissipation"
                },
                ["notch_mouth_left", "notch_mouth_right"]
            )));
        }
        if matches!(spec.control, Control::Cmod | Control::Dissipation)
            && cmod.as_ref().is_some_and(|c| c.iter().all(|&v| v == 0.0))
        {
            return Err(Error::input(
                "the CMOD points coincide or are fixed (notch_mouth_left and notch_mouth_right on the same node, e.g. notch_width = 0): the CMOD cannot control the run; give the notch a width > 0, or use control = \"load\", \"displacement\" or \"arc_length\"",
            ));
        }
        Ok(Controls {
            none: vec![0.0; n].into(),
            cmod,
            displacement,
        })
    }

    /// ∂CMOD/∂u, when the mesh has the CMOD points.
    pub fn cmod(&self) -> Option<&Functional> {
        self.cmod.as_ref()
    }

    /// The constraint of a step of `size` under `control` from the cursor's committed state.
    pub fn constraint(
        &self,
        model: &Model,
        control: Control,
        size: f64,
        at: &Cursor,
        corrector: &mut dyn Corrector,
    ) -> Result<Constraint> {
        let linear = |c: &Functional, c_lambda: f64, s: f64| Constraint::Linear {
            c: c.clone(),
            c_lambda,
            s,
        };
        Ok(match control {
            Control::Load => linear(&self.none, 1.0, size),
            Control::Cmod => linear(self.cmod.as_ref().expect("checked"), 0.0, size),
            Control::Displacement => {
                let (c, sign) = self.displacement.as_ref().expect("checked in scene");
                linear(c, 0.0, sign * size)
            }
            Control::Dissipation => {
                // ΔD = ½(λ₀ qᵀΔu − Δλ qᵀu₀) = Δτ
                let q = corrector.load().clone();
                Constraint::Linear {
                    c: model
                        .q
                        .iter()
                        .map(|q| 0.5 * at.committed.lambda * q)
                        .collect(),
                    c_lambda: -0.5 * corrector.functional(&q, &at.committed)?,
                    s: size,
                }
            }
            Control::ArcLength => Constraint::Arc {
                dl: size,
                previous: corrector.increment(model, &at.committed, at.previous.as_ref())?,
            },
        })
    }
}

/// The control of the first step: dissipation control starts as CMOD control.
pub fn first(spec: Control) -> Control {
    if spec == Control::Dissipation {
        Control::Cmod
    } else {
        spec
    }
}

/// Whether a step that failed or jumped under `control` goes on by arc length: dissipation
/// control (`spec`) still in its CMOD phase.
pub fn falls_back_to_arc_length(spec: Control, control: Control) -> bool {
    spec == Control::Dissipation && control == Control::Cmod
}

/// Whether dissipation control (`spec`) takes over after a converged step under `control`
/// that dissipated `dissipated` N·mm.
pub fn dissipation_takes_over(spec: Control, control: Control, dissipated: f64) -> bool {
    spec == Control::Dissipation
        && matches!(control, Control::Cmod | Control::ArcLength)
        && dissipated > 0.0
}

/// Default first step of each control, from the model's scales.
pub fn default_step(model: &Model, control: Control) -> f64 {
    let h = model.interface_h().unwrap_or(1.0);
    match control {
        Control::Load => 0.05,
        Control::Cmod | Control::Displacement | Control::Dissipation => {
            // about a twentieth of the critical opening, or 1e-3 h
            model
                .law
                .as_ref()
                .map_or(1e-3 * h, |l| (l.critical_opening().min(1e3 * h)) / 20.0)
        }
        Control::ArcLength => 1e-3 * h,
    }
}
