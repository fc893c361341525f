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
    /// Output deformed images (.png / .tif): one, or one per state of `from_run`.
    pub current: Vec<PathBuf>,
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
    /// The states of `from_run`, one per current image: step numbers or state names (`peak`,
    /// `0.9pre`, …).
    pub states: Vec<String>,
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

/// One run state's displacement as an image field.
enum StateField<'a> {
    Mesh(RunField<'a>),
    Particles(ParticleField<'a>),
}

impl DisplacementField for StateField<'_> {
    fn displacement(&self, p: [f64; 2]) -> [f64; 2] {
        match self {
            StateField::Mesh(f) => f.displacement(p),
            StateField::Particles(f) => f.displacement(p),
        }
    }
}

/// Render and write the reference and the deformed images: one speckle pattern, so every
/// current image of a sequence shares the reference; independent noise in each image (seeds
/// 31 s + 1 for the reference, 31 s + 2 + k for current image k).
pub fn synth_pair(a: &SynthOptions) -> Result<()> {
    if a.width < 8 || a.height < 8 || a.supersample == 0 || a.noise.is_nan() || a.noise < 0.0 {
        return Err(Error::input(
            "synth: image must be ≥ 8 × 8 px, supersample ≥ 1, noise ≥ 0",
        ));
    }
    if a.bits != 8 && a.bits != 16 {
        return Err(Error::input("synth: --bits must be 8 or 16"));
    }
    let wanted = if a.from_run.is_some() {
        a.states.len()
    } else {
        1
    };
    if a.current.len() != wanted {
        return Err(Error::input(format!(
            "synth: {} current image(s) given for {wanted} state(s): give one --cur per state \
             of --step (comma separated)",
            a.current.len()
        )));
    }
    // Every output must be a writable format before anything is rendered or written.
    check_extension(&a.reference)?;
    for c in &a.current {
        check_extension(c)?;
    }
    let mut cam = Camera::new(a.width, a.height);
    cam.bits = a.bits;
    cam.supersample = a.supersample;
    cam.noise = a.noise * cam.max_value();
    let analytic = analytic_fields(a);
    let run_states: Vec<RunState> = match &a.from_run {
        Some(dir) => a
            .states
            .iter()
            .map(|s| read_state(dir, s))
            .collect::<Result<_>>()?,
        None => Vec::new(),
    };
    let view = ModelView {
        mm_per_px: a.mm_per_px,
        centre_mm: a.centre_mm,
        width: a.width,
        height: a.height,
        scale: a.scale,
    };
    let state_fields: Vec<StateField> = (run_states.iter())
        .map(|st| match st {
            RunState::Mesh(sf) => RunField::new(sf, view).map(StateField::Mesh),
            RunState::Particles(ps) => ParticleField::new(ps, view).map(StateField::Particles),
        })
        .collect::<Result<_>>()?;
    let fields: Vec<&dyn DisplacementField> = if state_fields.is_empty() {
        vec![&analytic]
    } else {
        state_fields
            .iter()
            .map(|f| f as &dyn DisplacementField)
            .collect()
    };
    // Largest displacement on the image border and centre → pattern margin.
    let mut umax: f64 = 0.0;
    for field in &fields {
        for (x, y) in [(0.0, 0.0), (a.width as f64, 0.0), (0.0, a.height as f64)] {
            let u = field.displacement([x, y]);
            umax = umax.max(u[0].abs()).max(u[1].abs());
        }
    }
    let spec = SpeckleSpec {
        diameter: a.speckle,
        density: a.density,
        seed: a.seed,
    };
    let pat = pattern_for(&cam, &spec, 20.0 + 2.0 * umax);
    cam.noise_seed = a.seed.wrapping_mul(31).wrapping_add(1);
    let f = render(&pat, None, &cam);
    let mut images = Vec::new();
    for (k, field) in fields.iter().enumerate() {
        cam.noise_seed = a.seed.wrapping_mul(31).wrapping_add(2 + k as u64);
        images.push(render(&pat, Some(*field), &cam));
    }
    write_grey(&a.reference, &f, a.bits)?;
    for (path, g) in a.current.iter().zip(&images) {
        write_grey(path, g, a.bits)?;
    }
    Ok(())
}
