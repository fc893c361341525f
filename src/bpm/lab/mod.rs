//! Lab tests of a bonded sample: the elastic constants E, ν (uniaxial stress), the uniaxial
//! compressive strength (UCS) and the direct tensile strength σ_t, measured as a rock lab
//! measures them — a rectangular sample between two grips moved quasi-statically, the stress
//! from the grip reactions, the strain from the displacements of the sample's middle.
//!
//! # Why grips, not platens
//!
//! The grips are prescribed particle groups (the disks within the grip depth of the top and
//! bottom edges, their velocities held by the kernel's `fixed` components): they need no wall
//! contact in the kernel, they pull as well as push (direct tension needs that), and their
//! reactions are the contact forces on known disks. `Frictionless` grips prescribe v_y only —
//! uniaxial stress without end restraint, what E and ν need; `Clamped` grips also hold v_x and
//! ω, as glued or rough platens do (the lateral expansion is restrained near the ends).
//!
//! # A test
//!
//! 1. **Settling**: the bonded sample, free, is damped to rest (the stresses locked in at
//!    genesis relax once the walls are gone); its state is the reference of the strains.
//! 2. **Loading**: the grips move apart (tension) or together (compression) at a constant
//!    nominal strain per step Δε (quasi-static: Δε × the steps a P-wave takes to cross the
//!    sample ≪ the strain at the peak), under local damping α.
//! 3. **Measures** ([`LabPoint`]): the grip stress from each grip's reaction (top and bottom must
//!    agree), Love's stress of the specimen between the grip faces, Love's stress and the affine
//!    strain of the window (the central part, away from the free faces and the grips), the
//!    unbalanced-force ratio, the broken bonds.
//!
//! * [`elastic_constants`]: a small grip displacement, held and relaxed to rest (unbalanced-
//!   force ratio below the tolerance); E = Δσ_yy/Δε_yy (window stress: the bulk material;
//!   the grip stress's E includes the softer free-face layers), ν = −Δε_xx/Δε_yy.
//! * [`uniaxial_compression`], [`direct_tension`]: the curve ([`LabCurve`]) to the peak and past
//!   it (to a drop of the grip stress); the strength is the peak grip stress.
//!
//! Parts: [`measure`] (forces, unbalanced ratio, Love's stress, affine strain), `rig` (grips,
//! stepping, relaxation).
//!
//! ## Symbols
//!
//! | symbol | code | meaning | unit |
//! |---|---|---|---|
//! | W, H | `width`, `height` | the sample's extents | mm |
//! | g | `grip_depth` | depth of the grip layers | mm |
//! | Δε | `strain_per_step` | nominal grip strain per time step | – |
//! | R | `unbalanced` | Σ_p \|F_p\| / Σ_p Σ_c \|F_{c,p}\| over the specimen's disks | – |
//! | φ_m | `solid_fraction` | the material's solid fraction | – |
//! | σ_grip | `grip_stress` | grip reaction / W (tension positive) | MPa |
//! | E, ν | `e`, `nu` | Young's modulus and Poisson's ratio (plane, per unit thickness) | MPa, – |

pub mod measure;
mod rig;

use crate::bpm::contact::ContactLaw;
use crate::bpm::genesis::PackedCell;
use crate::bpm::lattice::hexagonal;
use crate::bpm::neighbours::ContactList;
use crate::bpm::particles::Particles;
use crate::bpm::specimen::{fill_rectangle, RectangleSpec};
use crate::error::{Error, Result};
use measure::Tensor;
use rig::Rig;

/// A bonded rectangular sample in [0, W] × [0, H].
#[derive(Clone, Debug)]
pub struct LabSample {
    pub particles: Particles,
    /// The contacts with the bonds installed.
    pub contacts: ContactList,
    /// Width W and height H (mm).
    pub width: f64,
    pub height: f64,
    /// φ_m: the solid fraction of the material (assigns the window its area Σ π r²/φ_m).
    pub solid_fraction: f64,
}

/// Which lattice direction the hexagonal sample has along y.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LatticeAxis {
    /// Rows along x (contacts at 0°, 60°, 120°): y lies between two contact directions.
    RowsAlongX,
    /// Rows along y (contacts at 90°, 30°, 150°): y is a contact direction.
    RowsAlongY,
}

impl LabSample {
    /// The rectangle W × H filled with mirror copies of a packed cell and bonded; then moved
    /// so that its disks' extents start at (0, 0), W and H being those extents (the disks
    /// that touched the cell's walls at the outline's edges are not kept, so the extents are
    /// slightly smaller than the rectangle).
    pub fn packed(cell: &PackedCell, spec: &RectangleSpec) -> Result<Self> {
        let s = fill_rectangle(cell, spec)?;
        let mut particles = s.particles;
        let mut contacts = s.contacts;
        let (lo, hi) = extents(&particles);
        particles
            .x
            .iter_mut()
            .for_each(|x| *x = [x[0] - lo[0], x[1] - lo[1]]);
        contacts.rebuild(&particles);
        Ok(LabSample {
            particles,
            contacts,
            width: hi[0] - lo[0],
            height: hi[1] - lo[1],
            solid_fraction: s.solid_fraction,
        })
    }

    /// A bonded regular hexagonal packing of `columns` × `rows` touching disks of radius r
    /// (every touching pair bonded), φ_m = π/(2√3).
    pub fn hexagonal(
        columns: usize,
        rows: usize,
        radius: f64,
        density: f64,
        axis: LatticeAxis,
    ) -> Result<Self> {
        if columns < 2 || rows < 2 {
            return Err(Error::input(format!(
                "bpm lab: a hexagonal sample needs at least 2 × 2 disks, got {columns} × {rows}"
            )));
        }
        let mut centres = hexagonal(columns, rows, radius);
        if axis == LatticeAxis::RowsAlongY {
            centres.iter_mut().for_each(|x| *x = [x[1], x[0]]);
        }
        let lo = centres
            .iter()
            .fold([f64::INFINITY; 2], |a, x| [a[0].min(x[0]), a[1].min(x[1])]);
        centres
            .iter_mut()
            .for_each(|x| *x = [x[0] - lo[0] + radius, x[1] - lo[1] + radius]);
        let hi = centres
            .iter()
            .fold([0.0f64; 2], |a, x| [a[0].max(x[0]), a[1].max(x[1])]);
        let n = centres.len();
        let particles = Particles::new(centres, vec![radius; n], density, 1.0)?;
        let mut contacts = ContactList::new(&particles, 0.1 * radius);
        contacts.bond_within(&particles, 1e-9 * radius);
        Ok(LabSample {
            particles,
            contacts,
            width: hi[0] + radius,
            height: hi[1] + radius,
            solid_fraction: std::f64::consts::PI / (2.0 * 3f64.sqrt()),
        })
    }
}

/// The lower-left and upper-right corners of the disks' extents, min (x − r), max (x + r).
fn extents(p: &Particles) -> ([f64; 2], [f64; 2]) {
    p.x.iter().zip(&p.radius).fold(
        ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]),
        |(lo, hi), (x, r)| {
            (
                [lo[0].min(x[0] - r), lo[1].min(x[1] - r)],
                [hi[0].max(x[0] + r), hi[1].max(x[1] + r)],
            )
        },
    )
}

/// The grips' kinematics.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Grips {
    /// v_y prescribed, sideways free (uniaxial stress).
    Frictionless,
    /// v_x = 0, v_y and ω = 0 prescribed (end restraint).
    Clamped,
}

/// How to run a lab test.
#[derive(Clone, Debug, PartialEq)]
pub struct LabSpec {
    /// Grip depth g (mm): disks with centres within g of the top or bottom edge are grips.
    pub grip_depth: f64,
    pub grips: Grips,
    /// Local damping α (–).
    pub damping: f64,
    /// Δt = f Δt_crit.
    pub time_step_factor: f64,
    /// Nominal strain per step Δε of the loading (> 0).
    pub strain_per_step: f64,
    /// The window: the central fraction w of W and H (0 < w ≤ 1).
    pub window: f64,
    /// At rest: the specimen's unbalanced-force ratio at most this.
    pub rest_tolerance: f64,
    /// Steps allowed for one relaxation, and for one loading to the end of the curve.
    pub max_steps: usize,
    /// Steps between two points of a curve.
    pub record_every: usize,
    /// The curve ends when the grip stress has dropped to (1 − drop) × the peak after it …
    pub post_peak_drop: f64,
    /// … or when the nominal grip strain reaches this (> 0).
    pub max_strain: f64,
}

impl LabSpec {
    /// Defaults for disks of largest radius r_max: grips 3 r_max deep (about two layers), frictionless, α = 0.7,
    /// f = 0.5, Δε = 1e-7 per step, window w = 0.5, rest at a ratio 1e-4, 2 × 10⁶ steps,
    /// a point every 200 steps, the curve to 20 % below the peak or to a nominal strain of 5 %.
    pub fn standard(r_max: f64) -> Self {
        LabSpec {
            grip_depth: 3.0 * r_max,
            grips: Grips::Frictionless,
            damping: crate::bpm::integrator::DEFAULT_DAMPING,
            time_step_factor: 0.5,
            strain_per_step: 1e-7,
            window: 0.5,
            rest_tolerance: 1e-4,
            max_steps: 2_000_000,
            record_every: 200,
            post_peak_drop: 0.2,
            max_strain: 0.05,
        }
    }

    fn check(&self) -> Result<()> {
        let bad = |msg: String| Err(Error::input(format!("bpm lab: {msg}")));
        for (name, v) in [
            ("grip depth", self.grip_depth),
            ("time step factor", self.time_step_factor),
            ("strain per step", self.strain_per_step),
            ("rest tolerance", self.rest_tolerance),
            ("max strain", self.max_strain),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return bad(format!("{name} must be > 0, got {v}"));
            }
        }
        if !(self.window > 0.0 && self.window <= 1.0) {
            return bad(format!("the window must be in (0, 1], got {}", self.window));
        }
        if !(self.post_peak_drop > 0.0 && self.post_peak_drop < 1.0) {
            return bad(format!(
                "the post-peak drop must be in (0, 1), got {}",
                self.post_peak_drop
            ));
        }
        if self.max_steps == 0 || self.record_every == 0 {
            return bad("max_steps and record_every must be ≥ 1".into());
        }
        Ok(())
    }
}

/// The measures of one state (stresses in MPa per unit thickness, tension positive).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LabPoint {
    /// Steps since the test started.
    pub step: usize,
    /// ε of the window (affine fit), from the settled reference.
    pub strain: Tensor,
    /// σ_yy from the top and from the bottom grip reaction, R/W.
    pub grip_stress: [f64; 2],
    /// Love's stress of the specimen (non-grip disks) over W × the distance between the grip faces.
    pub love_stress: Tensor,
    /// Love's stress of the window over Σ π r²/φ_m.
    pub window_stress: Tensor,
    /// The specimen's unbalanced-force ratio Σ|F_p| / Σ Σ|F_c|.
    pub unbalanced: f64,
    /// Kinetic energy (N·mm/mm).
    pub kinetic: f64,
    /// Bonds broken so far.
    pub broken: usize,
    /// Intact bonds that are softening (κ > δ_0 = n_b/K_n).
    pub softening: usize,
    /// The largest κ of an intact bond (mm).
    pub peak_kappa: f64,
}

impl LabPoint {
    /// The mean of the two grip stresses.
    pub fn grip(&self) -> f64 {
        0.5 * (self.grip_stress[0] + self.grip_stress[1])
    }
}

/// E, ν of a sample (uniaxial stress) and the state they were measured in.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ElasticConstants {
    /// E = Δσ_yy/Δε_yy with the window's Love stress (MPa).
    pub e: f64,
    /// ν = −Δε_xx/Δε_yy.
    pub nu: f64,
    /// E with the grip stress instead (the specimen's, free-face layers included) (MPa).
    pub e_grip: f64,
    /// The settled reference and the loaded state at rest.
    pub reference: LabPoint,
    pub loaded: LabPoint,
}

/// A loading curve to the peak and past it.
#[derive(Clone, Debug, PartialEq)]
pub struct LabCurve {
    /// The settled state (before the grips move).
    pub settled: LabPoint,
    /// Points every `record_every` steps.
    pub points: Vec<LabPoint>,
    /// Index of the peak |grip stress| in `points`.
    pub peak: usize,
    /// Whether the curve passed the peak (dropped by `post_peak_drop` after it, once a bond
    /// has softened in the loading); if not, it ended at `max_strain`.
    pub past_peak: bool,
    /// The state at the first step in which a bond dissipated energy (reached its strength),
    /// and where that bond was (its contact point).
    pub first_softening: Option<(LabPoint, [f64; 2])>,
    /// The first recorded point at which a bond between two window disks had softened: the
    /// bulk's strength onset, free of the grips' stress concentration.
    pub first_window_softening: Option<LabPoint>,
}

impl LabCurve {
    /// The peak grip stress (MPa, signed: < 0 in compression); the largest reached when the
    /// curve did not pass the peak.
    pub fn strength(&self) -> f64 {
        self.points[self.peak].grip()
    }

    /// E and ν from the elastic part: least-squares slopes of the grip stress and of −ε_xx
    /// against ε_yy over the points up to half the peak stress (through the settled origin).
    pub fn elastic(&self) -> (f64, f64) {
        let half = 0.5 * self.strength().abs();
        let part: Vec<&LabPoint> = self.points[..=self.peak]
            .iter()
            .filter(|q| q.grip().abs() <= half)
            .collect();
        let (mut ee, mut es, mut ex) = (0.0, 0.0, 0.0);
        for q in part {
            let e = q.strain[1][1];
            ee += e * e;
            es += e * (q.grip() - self.settled.grip());
            ex += e * q.strain[0][0];
        }
        (es / ee, -ex / ee)
    }
}

/// Settle the free sample and make its rest state the reference.
fn settled<'a>(
    sample: &LabSample,
    law: &'a ContactLaw,
    spec: &'a LabSpec,
) -> Result<(Rig<'a>, LabPoint)> {
    let mut rig = Rig::new(sample, law, spec)?;
    if rig.window_size() < 3 {
        return Err(Error::input(format!(
            "bpm lab: the window (central {} of the sample) holds {} disks; it needs at least 3",
            spec.window,
            rig.window_size()
        )));
    }
    rig.relax("settling")?;
    rig.set_reference();
    rig.grip();
    let point = rig.measure();
    Ok((rig, point))
}

/// The sample settled free (the genesis stresses released) and held by its grips: the rest
/// state every test starts from, with its count of softening bonds.
pub fn settle(sample: &LabSample, law: &ContactLaw, spec: &LabSpec) -> Result<LabPoint> {
    settled(sample, law, spec).map(|(_, point)| point)
}

/// E and ν in uniaxial stress: the grips moved by the nominal strain `strain` (≠ 0, small:
/// no bond may soften) at `strain_per_step`, held, relaxed to rest.
pub fn elastic_constants(
    sample: &LabSample,
    law: &ContactLaw,
    spec: &LabSpec,
    strain: f64,
) -> Result<ElasticConstants> {
    if !(strain.is_finite() && strain != 0.0) {
        return Err(Error::input(format!(
            "bpm lab: the strain of the elastic test must be finite and ≠ 0, got {strain}"
        )));
    }
    let (mut rig, reference) = settled(sample, law, spec)?;
    let steps = (strain.abs() / spec.strain_per_step).ceil().max(1.0) as usize;
    rig.set_grip_rate(strain / steps as f64);
    rig.run(steps)?;
    rig.set_grip_rate(0.0);
    let loaded = rig.relax("elastic test")?;
    if rig.softened {
        return Err(Error::input(format!(
            "bpm lab: a bond reached its strength in the elastic test at strain {strain}; use a \
             smaller strain"
        )));
    }
    let de = loaded.strain[1][1];
    Ok(ElasticConstants {
        e: (loaded.window_stress[1][1] - reference.window_stress[1][1]) / de,
        nu: -loaded.strain[0][0] / de,
        e_grip: (loaded.grip() - reference.grip()) / de,
        reference,
        loaded,
    })
}

/// The uniaxial compression curve (grips moved together) to the peak and past it.
pub fn uniaxial_compression(
    sample: &LabSample,
    law: &ContactLaw,
    spec: &LabSpec,
) -> Result<LabCurve> {
    curve(sample, law, spec, -1.0, "uniaxial compression")
}

/// The direct tension curve (grips moved apart) to the peak and past it.
pub fn direct_tension(sample: &LabSample, law: &ContactLaw, spec: &LabSpec) -> Result<LabCurve> {
    curve(sample, law, spec, 1.0, "direct tension")
}

fn curve(
    sample: &LabSample,
    law: &ContactLaw,
    spec: &LabSpec,
    sign: f64,
    what: &str,
) -> Result<LabCurve> {
    let (mut rig, settled) = settled(sample, law, spec)?;
    rig.set_grip_rate(sign * spec.strain_per_step);
    let start = rig.steps;
    let mut points: Vec<LabPoint> = Vec::new();
    let mut first_softening = None;
    let mut first_window_softening = None;
    let mut peak = 0;
    loop {
        for _ in 0..spec.record_every {
            let was = rig.softened;
            rig.run(1)?;
            if rig.softened && !was {
                first_softening = Some((rig.measure(), rig.softened_at()));
            }
        }
        let point = rig.measure();
        points.push(point);
        if first_window_softening.is_none() && rig.softened && rig.window_softened() {
            first_window_softening = Some(point);
        }
        let k = points.len() - 1;
        let s = sign * (point.grip() - settled.grip());
        if s > sign * (points[peak].grip() - settled.grip()) {
            peak = k;
        }
        let top = sign * (points[peak].grip() - settled.grip());
        // A drop counts once a bond has softened in the loading: before that it is the
        // grips' starting wave (the stress ρ c v at the grip faces spreading into the sample).
        let past_peak =
            first_softening.is_some() && top > 0.0 && s < (1.0 - spec.post_peak_drop) * top;
        if past_peak || (rig.steps - start) as f64 * spec.strain_per_step >= spec.max_strain {
            return Ok(LabCurve {
                settled,
                points,
                peak,
                past_peak,
                first_softening,
                first_window_softening,
            });
        }
        if rig.steps - start >= spec.max_steps {
            return Err(Error::Numerical(format!(
                "bpm lab: {what}: no drop of {} % after the peak within {} steps (peak {:.4} MPa \
                 at ε_yy = {:.3e}, now {:.4} MPa)",
                100.0 * spec.post_peak_drop,
                spec.max_steps,
                points[peak].grip(),
                points[peak].strain[1][1],
                point.grip()
            )));
        }
    }
}
