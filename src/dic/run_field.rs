//! An fpz run's displacement field as a synthetic-image field: the camera looks at the model.
//!
//! Pixel `(x, y)` sees the model point `X_mm = c_x + M (x − (W−1)/2)`, `Y_mm = c_y − M (y − (H−1)/2)`
//! (`M` mm/px, `c` the model point at the image centre, model y up, image y down). The model
//! displacement there (sampled inside the containing bulk cell by
//! [`crate::results::field_sampler::Sampler`], on the side of the interface the point lies on, so
//! the crack opening stays a jump) becomes `u = u_x / M`, `v = −u_y / M` px, times `scale`.
//! Points outside the mesh (the notch, beyond the beam) do not move.
//!
//! A bonded particle model run's state is rendered by [`crate::dic::particle_field`].

use std::path::Path;

use crate::dic::synth_field::DisplacementField;
use crate::error::{Error, Result};
use crate::results::field_sampler::{Sampler, Side};
use crate::results::particle_run::{choose_state, ParticleStep};
use crate::results::run_dir::RunDir;
use crate::results::states::choose;
use crate::results::step_field::StepField;

/// The camera's view of the model.
#[derive(Clone, Copy, Debug)]
pub struct ModelView {
    pub mm_per_px: f64,
    pub centre_mm: [f64; 2],
    pub width: usize,
    pub height: usize,
    /// Displacement magnification (1 = true scale).
    pub scale: f64,
}

impl ModelView {
    /// A positive magnification.
    pub fn check(&self) -> Result<()> {
        if self.mm_per_px.is_nan() || self.mm_per_px <= 0.0 {
            return Err(Error::input("--mm-per-px must be positive"));
        }
        Ok(())
    }

    pub fn to_model(&self, p: [f64; 2]) -> [f64; 2] {
        [
            self.centre_mm[0] + self.mm_per_px * (p[0] - 0.5 * (self.width as f64 - 1.0)),
            self.centre_mm[1] - self.mm_per_px * (p[1] - 0.5 * (self.height as f64 - 1.0)),
        ]
    }
}

/// `RUN_DIR/steps/step_NNNNN.vtu` (or `RUN_DIR/fields.vtu` for a linear run when `step` is 0
/// and no step file exists).
pub fn step_file(run_dir: &Path, step: usize) -> Result<std::path::PathBuf> {
    let p = run_dir.join("steps").join(format!("step_{step:05}.vtu"));
    if p.is_file() {
        return Ok(p);
    }
    let lin = run_dir.join("fields.vtu");
    if step == 0 && lin.is_file() {
        return Ok(lin);
    }
    Err(Error::input(format!(
        "{}: no field file for step {step} (looked for {})",
        run_dir.display(),
        p.display()
    )))
}

/// Reads one step of an FE run.
pub fn read_step(run_dir: &Path, step: usize) -> Result<StepField> {
    StepField::read(&step_file(run_dir, step)?)
}

/// The state of a run that a synthetic image shows: an FE step's mesh field or a BPM step's
/// disks.
pub enum RunState {
    Mesh(StepField),
    Particles(ParticleStep),
}

/// Reads the state `state` of a run: a step number, or a state named as `fpz profile` names
/// them (`peak`, `0.9pre`, `0.8post`, `final`, `step:N`), picked on the run's own curve.
pub fn read_state(run_dir: &Path, state: &str) -> Result<RunState> {
    if let Ok(step) = state.trim().parse::<usize>() {
        let p = run_dir
            .join("steps")
            .join(format!("particles_{step:05}.vtu"));
        if p.is_file() {
            return Ok(RunState::Particles(ParticleStep::read(&p)?));
        }
        return Ok(RunState::Mesh(read_step(run_dir, step)?));
    }
    let run = RunDir::open(run_dir)?;
    let chosen = if run.is_particle_run() {
        choose_state(&run, state)?
    } else {
        choose(&run, state.parse()?, state)?
    };
    let file = chosen.file.ok_or_else(|| {
        Error::input(format!(
            "{}: state `{state}` is the unloaded state: it has no field to render (the \
             reference image is that state)",
            run_dir.display()
        ))
    })?;
    Ok(if run.is_particle_run() {
        RunState::Particles(ParticleStep::read(&file)?)
    } else {
        RunState::Mesh(StepField::read(&file)?)
    })
}

/// A run step's displacement as a [`DisplacementField`] in px.
pub struct RunField<'a> {
    sampler: Sampler<'a>,
    field: &'a StepField,
    view: ModelView,
}

impl<'a> RunField<'a> {
    pub fn new(field: &'a StepField, view: ModelView) -> Result<Self> {
        view.check()?;
        Ok(RunField {
            sampler: Sampler::new(&field.mesh)?,
            field,
            view,
        })
    }
}

impl DisplacementField for RunField<'_> {
    fn displacement(&self, p: [f64; 2]) -> [f64; 2] {
        let x = self.view.to_model(p);
        let side = if self.sampler.interface.is_some() {
            self.sampler.side_of(x[0])
        } else {
            Side::None
        };
        match self.sampler.sample(&self.field.displacement, x, side) {
            Some(u) => [
                self.view.scale * u[0] / self.view.mm_per_px,
                -self.view.scale * u[1] / self.view.mm_per_px,
            ],
            None => [0.0, 0.0],
        }
    }
}
