//! A synthetic image pair: a reference and a deformed speckle image rendered with an exactly
//! known displacement — the sum of analytic fields (translation, uniform strain, crack), or
//! the displacement of a finished fpz run's state (an FE run's field, or a bonded particle
//! model run's disks).

use std::path::PathBuf;

use crate::dic::image_io::{check_extension, write_grey};
use crate::dic::particle_field::ParticleField;
use crate::dic::render::{pattern_for, render, Camera};
use crate::dic::run_field::{read_state, ModelView, RunField, RunState};
use crate::dic::speckle::SpeckleSpec;
use crate::dic::synth_field::{AnalyticField, DisplacementField};
use crate::error::{Error, Result};

/// What to render and where to write it.
#[derive(Clone, Debug)]
pub struct SynthOptions {
    /// Output reference image (.png / .tif).
    pub reference: PathBuf,
    /// Output deformed image (.png / .tif).
    pub current: PathBuf,
    pub width: usize,
    pub height: usize,
    /// Speckle size (px; twice the 1/e radius of a spot).
    pub speckle: f64,
    /// Spots per px².
    pub density: f64,
    pub seed: u64,
    /// Noise std as a fraction of the grey range (0.01 = 1 %).
    pub noise: f64,
    /// Bit depth, 8 or 16.
    pub bits: u8,
    /// Samples per pixel side for the area integration.
    pub supersample: usize,
    /// Translation (u, v) (px).
    pub translate: Option<[f64; 2]>,
    /// Uniform strain (exx, eyy, exy) about the image centre.
    pub strain: Option<[f64; 3]>,
    /// Crack (x_line, y_tip, opening) (px): vertical, from the tip down to the bottom edge.
    pub crack: Option<[f64; 3]>,
    /// The DIC Challenge 2.0 star ([`star_field`]) added to the analytic fields.
    pub star: bool,
    /// An fpz run directory: the field of RUN_DIR/steps/step_NNNNN.vtu replaces the analytic
    /// fields.
    pub from_run: Option<PathBuf>,
    /// The state of `from_run`: a step number or a state name (`peak`, `0.9pre`, …).
    pub state: String,
    /// Magnification for `from_run` (mm per px).
    pub mm_per_px: f64,
    /// Model point (x, y) (mm) at the image centre for `from_run`.
    pub centre_mm: [f64; 2],
    /// Displacement magnification for `from_run`.
    pub scale: f64,
}

/// The sum of analytic displacement fields (none: zero displacement).
struct SumOfFields(Vec<AnalyticField>);

impl DisplacementField for SumOfFields {
    fn displacement(&self, p: [f64; 2]) -> [f64; 2] {
        self.0.iter().fold([0.0, 0.0], |s, f| {
            let u = f.displacement(p);
            [s[0] + u[0], s[1] + u[1]]
        })
    }
}

/// The analytic fields asked for, in the order translation, strain, crack.
fn analytic_fields(a: &SynthOptions) -> SumOfFields {
    let mut fields = Vec::new();
    if let Some([u, v]) = a.translate {
        fields.push(AnalyticField::Translation { u, v });
    }
    if let Some([exx, eyy, exy]) = a.strain {
        fields.push(AnalyticField::UniformStrain {
            exx,
            eyy,
            exy,
            centre: [0.5 * (a.width as f64 - 1.0), 0.5 * (a.height as f64 - 1.0)],
        });
    }
    if let Some([x_line, y_tip, opening]) = a.crack {
        fields.push(AnalyticField::Crack {
            x_line,
            y_tip,
            opening,
        });
    }
    if a.star {
        fields.push(star_field(a.width, a.height));
    }
    SumOfFields(fields)
}

/// The DIC Challenge 2.0 star for a `width × height` image (its images are 4000 × 501 px):
/// amplitude 0.5 px, period 10 px at x = 0 growing linearly to 300 px at x = width − 1, crest
/// on the middle row.
pub fn star_field(width: usize, height: usize) -> AnalyticField {
    AnalyticField::Star {
        amplitude: 0.5,
        period_start: 10.0,
        period_end: 300.0,
        width: width as f64,
        y_crest: 0.5 * (height as f64 - 1.0),
    }
}

/// Render and write the reference and the deformed image.
pub fn synth_pair(a: &SynthOptions) -> Result<()> {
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
    let analytic = analytic_fields(a);
    let run_state = match &a.from_run {
        Some(dir) => Some(read_state(dir, &a.state)?),
        None => None,
    };
    let view = ModelView {
        mm_per_px: a.mm_per_px,
        centre_mm: a.centre_mm,
        width: a.width,
        height: a.height,
        scale: a.scale,
    };
    let (mesh_field, particle_field) = match &run_state {
        Some(RunState::Mesh(sf)) => (Some(RunField::new(sf, view)?), None),
        Some(RunState::Particles(ps)) => (None, Some(ParticleField::new(ps, view)?)),
        None => (None, None),
    };
    let field: &dyn DisplacementField = match (&mesh_field, &particle_field) {
        (Some(r), _) => r,
        (_, Some(p)) => p,
        _ => &analytic,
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
    write_grey(&a.current, &g, a.bits)
}
