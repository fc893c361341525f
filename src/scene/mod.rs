//! Scene files (TOML). Every table denies unknown keys; every group name is checked against
//! the mesh, with the list of existing names in the error. Numbers are in mm, N, MPa; a value
//! may also be a string with a unit ("7 GPa", "60 N/m", "3.44 mm").
//!
//! Two kinds of scene: a finite-element scene ([`Scene`], this file: a mesh, materials, an
//! interface) and a particle scene ([`particles::ParticleScene`]: the bonded particle model,
//! recognised by its `[particles]` table). [`SceneKind`] reads either.
//!
//! Files: `mod.rs` (the FE scene, [`SceneKind`], the TOML error mapping), `particles.rs` (the
//! particle scene), `measures.rs` (densities and speeds with units).

pub mod measures;
pub mod particles;

use crate::cohesive::LawSpec;
use crate::element::continuum::Formulation;
use crate::element::interface_cell::InterfaceRule;
use crate::error::{Error, Result};
use crate::material::elastic::Plane;
use crate::mesh::generate::{BeamSpec, GeneratedKind};
use crate::units::{Force, Length, Stress};
use serde::Deserialize;
use std::path::{Path, PathBuf};

/// The built-in CN5-1 scene (the seed paper's Berea sandstone beam), also shipped as
/// `scenes/cn5-1.toml`.
pub const CN5_1: &str = include_str!("../../scenes/cn5-1.toml");
/// The elastic CN5-1 beam under P = 1000 N (`scenes/cn5-1-elastic.toml`).
pub const CN5_1_ELASTIC: &str = include_str!("../../scenes/cn5-1-elastic.toml");

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    /// A name for reports.
    #[serde(default)]
    pub title: String,
    pub mesh: MeshSpec,
    /// Out-of-plane thickness B (plane stress) — also the width of the cohesive surface.
    pub thickness: Length,
    #[serde(rename = "material")]
    pub materials: Vec<MaterialSpec>,
    #[serde(default, rename = "support")]
    pub supports: Vec<SupportSpec>,
    #[serde(default, rename = "load")]
    pub loads: Vec<LoadSpec>,
    #[serde(default)]
    pub interface: Option<InterfaceSpec>,
    #[serde(default)]
    pub analysis: AnalysisSpec,
    /// The `[measure]` table: where CMOD and deflection are probed.
    #[serde(default, rename = "measure")]
    pub probes: ProbeSpec,
    #[serde(default)]
    pub output: OutputSpec,
    /// Directory of the scene file (to resolve relative mesh paths); not a TOML key.
    #[serde(skip)]
    pub base_dir: PathBuf,
    /// The scene's TOML text as parsed (for reports); not a TOML key.
    #[serde(skip)]
    pub source: String,
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields, rename_all = "snake_case")]
pub enum MeshSpec {
    /// `[mesh.file] path = "beam.msh"` — Gmsh .msh (4.1, 2.2) or VTK (.vtu, .vtk).
    File { path: PathBuf },
    /// `[mesh.beam] height = … ` — the built-in notched-beam generator.
    Beam(BeamMeshSpec),
}

/// The generator's parameters in scene units (defaults: CN5-1, h_min = 0.5, h_max = 4).
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BeamMeshSpec {
    pub height: Option<Length>,
    pub span: Option<Length>,
    pub length: Option<Length>,
    pub notch_length: Option<Length>,
    pub notch_width: Option<Length>,
    pub h_min: Option<Length>,
    pub h_max: Option<Length>,
    pub growth: Option<f64>,
    pub kind: Option<GeneratedKind>,
    /// Width of the loading pin: the top edges under it form the edge group `load_patch`.
    pub load_width: Option<Length>,
    /// Mesh only x ≥ 0 (use with `interface.symmetry = true`).
    #[serde(default)]
    pub half: bool,
}

impl BeamMeshSpec {
    pub fn to_spec(&self) -> BeamSpec {
        let d = BeamSpec::cn5_1();
        let v = |q: Option<Length>, dflt: f64| q.map_or(dflt, |q| q.0);
        BeamSpec {
            height: v(self.height, d.height),
            span: v(self.span, d.span),
            length: v(self.length, d.length),
            notch_length: v(self.notch_length, d.notch_length),
            notch_width: v(self.notch_width, d.notch_width),
            h_min: v(self.h_min, d.h_min),
            h_max: v(self.h_max, d.h_max),
            growth: self.growth.unwrap_or(d.growth),
            kind: self.kind.unwrap_or(d.kind),
            load_width: self.load_width.map_or(0.0, |w| w.0),
            half: self.half,
        }
    }
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MaterialSpec {
    /// Cell block the material applies to.
    pub group: String,
    #[serde(rename = "E")]
    pub e: Stress,
    pub nu: f64,
    #[serde(default = "plane_stress")]
    pub plane: Plane,
    /// Element formulation of quadrilateral cells (triangles are always T3).
    #[serde(default = "qm6")]
    pub formulation: Formulation,
}

fn plane_stress() -> Plane {
    Plane::Stress
}
fn qm6() -> Formulation {
    Formulation::Qm6
}

/// A Dirichlet condition on every node of a group: the components given are fixed.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SupportSpec {
    pub group: String,
    pub x: Option<Length>,
    pub y: Option<Length>,
}

/// A reference load (scaled by the load factor λ in nonlinear runs). On a node group the total
/// force is shared equally by its nodes; on an edge group it is a uniform line load whose
/// resultant is the given force (consistent nodal forces).
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LoadSpec {
    pub group: String,
    #[serde(default)]
    pub fx: Option<Force>,
    #[serde(default)]
    pub fy: Option<Force>,
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InterfaceSpec {
    /// Edge group along which the mesh is split (e.g. `ligament`).
    pub curve: String,
    pub law: LawSpec,
    #[serde(default = "lobatto")]
    pub integration: InterfaceRule,
    /// The curve is a symmetry plane of a half model: the plus face is the mirror image of the
    /// minus face (u⁺ = M u⁻, M the reflection about the curve), so the opening is twice the
    /// normal displacement of the meshed half, and the half carries half of the energy.
    #[serde(default)]
    pub symmetry: bool,
    /// Default penalty K_n = penalty_factor · E / h (h: mean interface cell length) when the law
    /// gives none.
    #[serde(default = "penalty_factor")]
    pub penalty_factor: f64,
}

fn lobatto() -> InterfaceRule {
    InterfaceRule::Lobatto
}
fn penalty_factor() -> f64 {
    100.0
}

#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Control {
    /// λ prescribed.
    Load,
    /// A node's displacement component prescribed (`[analysis.displacement]`).
    Displacement,
    /// Relative displacement of two groups prescribed (`measure.cmod`).
    Cmod,
    /// Crisfield's cylindrical arc length ‖Δu‖ = Δl.
    ArcLength,
    /// Dissipated energy per step prescribed (Gutiérrez 2004); CMOD control until damage starts.
    Dissipation,
}

#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum SolverChoice {
    /// Condensed when the bulk is linear and the interface is small, else full.
    Auto,
    /// Sparse Newton on all dofs.
    Full,
    /// Bulk condensed onto the interface and control dofs.
    Condensed,
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AnalysisSpec {
    #[serde(default = "cmod")]
    pub control: Control,
    /// First step size (mm of CMOD/displacement, load-factor units, mm of arc length, or N·mm
    /// of dissipated energy).
    pub step: Option<f64>,
    pub min_step: Option<f64>,
    pub max_step: Option<f64>,
    /// Stop when the load falls below this fraction of the peak after the peak.
    #[serde(default = "stop_fraction")]
    pub stop_load_fraction: f64,
    pub max_cmod: Option<Length>,
    #[serde(default = "max_steps")]
    pub max_steps: usize,
    /// Relative residual tolerance ‖r‖ / ‖f_ext‖.
    #[serde(default = "tolerance")]
    pub tolerance: f64,
    #[serde(default = "max_iterations")]
    pub max_iterations: usize,
    /// Node group and component for displacement control.
    pub displacement: Option<DisplacementControl>,
    #[serde(default = "auto")]
    pub solver: SolverChoice,
    /// Threads for assembly, element kernels and the dense interface work (0 = all cores); the
    /// sparse factorization uses one below 2 M unknowns, where a second was never faster.
    #[serde(default)]
    pub threads: usize,
}

fn cmod() -> Control {
    Control::Cmod
}
fn stop_fraction() -> f64 {
    0.2
}
fn max_steps() -> usize {
    2000
}
fn tolerance() -> f64 {
    1e-8
}
fn max_iterations() -> usize {
    25
}
fn auto() -> SolverChoice {
    SolverChoice::Auto
}

impl Default for AnalysisSpec {
    fn default() -> Self {
        toml::from_str("").expect("defaults parse")
    }
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DisplacementControl {
    pub group: String,
    pub component: Component,
}

#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum Component {
    X,
    Y,
}

/// Where the summary measures things. Defaults are the generator's group names; a measure
/// whose groups are absent from the mesh is left out of the summary.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ProbeSpec {
    /// CMOD = mean u_x(second) − mean u_x(first).
    #[serde(default = "cmod_groups")]
    pub cmod: [String; 2],
    /// Load point and supports for the deflection (what an LVDT measures).
    #[serde(default = "load_group")]
    pub load_point: String,
    #[serde(default = "support_groups")]
    pub supports: [String; 2],
    /// Mid-span neutral axis and the neutral axis above the supports.
    #[serde(default = "mid_na")]
    pub mid_na: String,
    #[serde(default = "supports_na")]
    pub supports_na: [String; 2],
}

fn cmod_groups() -> [String; 2] {
    ["notch_mouth_left".into(), "notch_mouth_right".into()]
}
fn load_group() -> String {
    "load".into()
}
fn support_groups() -> [String; 2] {
    ["support_left".into(), "support_right".into()]
}
fn mid_na() -> String {
    "mid_na".into()
}
fn supports_na() -> [String; 2] {
    ["support_left_na".into(), "support_right_na".into()]
}

impl Default for ProbeSpec {
    fn default() -> Self {
        toml::from_str("").expect("defaults parse")
    }
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OutputSpec {
    /// Write a .vtu of every `vtk_every`-th converged step (0 = none; the peak and the last
    /// step are always written when > 0).
    #[serde(default = "one")]
    pub vtk_every: usize,
}

fn one() -> usize {
    1
}

impl Default for OutputSpec {
    fn default() -> Self {
        OutputSpec { vtk_every: 1 }
    }
}

impl Scene {
    /// Parse a scene from TOML text; `origin` names it in errors.
    pub fn parse(text: &str, origin: &str, base_dir: &Path) -> Result<Scene> {
        if is_particle_scene(text) {
            return Err(Error::input(format!(
                "{origin}: a particle scene ([particles]); `fpz solve` and `fpz check` run it, \
                 this command needs a finite-element scene (a mesh and materials)"
            )));
        }
        let mut scene: Scene = from_toml(text, origin)?;
        scene.base_dir = base_dir.to_path_buf();
        scene.source = text.to_string();
        scene.check(origin)?;
        Ok(scene)
    }

    pub fn load(path: &Path) -> Result<Scene> {
        let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
        let dir = path.parent().unwrap_or(Path::new("."));
        Scene::parse(&text, &path.display().to_string(), dir)
    }

    /// Value checks that need no mesh.
    fn check(&self, origin: &str) -> Result<()> {
        let bad = |m: String| Err(Error::input(format!("{origin}: {m}")));
        if self.thickness.0.is_nan() || self.thickness.0 <= 0.0 {
            return bad(format!("thickness must be > 0, got {}", self.thickness.0));
        }
        if self.materials.is_empty() {
            return bad("at least one [[material]] is needed".into());
        }
        for m in &self.materials {
            crate::material::elastic::Elastic::new(m.e.0, m.nu, m.plane)
                .map_err(|e| Error::input(format!("{origin}: material '{}': {e}", m.group)))?;
        }
        let a = &self.analysis;
        if !(a.tolerance > 0.0 && a.tolerance < 1.0) {
            return bad(format!(
                "analysis.tolerance must be in (0, 1), got {}",
                a.tolerance
            ));
        }
        if !(0.0..1.0).contains(&a.stop_load_fraction) {
            return bad(format!(
                "analysis.stop_load_fraction must be in [0, 1), got {}",
                a.stop_load_fraction
            ));
        }
        for (name, v) in [
            ("step", a.step),
            ("min_step", a.min_step),
            ("max_step", a.max_step),
        ] {
            if let Some(v) = v {
                if !(v.is_finite() && v > 0.0) {
                    return bad(format!("analysis.{name} must be > 0, got {v}"));
                }
            }
        }
        if let Some(i) = &self.interface {
            if !(i.penalty_factor.is_finite() && i.penalty_factor > 0.0) {
                return bad(format!(
                    "interface.penalty_factor must be > 0, got {}",
                    i.penalty_factor
                ));
            }
        }
        if a.control == Control::Displacement && a.displacement.is_none() {
            return bad(
                "control = \"displacement\" needs [analysis.displacement] group and component"
                    .into(),
            );
        }
        Ok(())
    }
}

/// Deserialize TOML text; a parse or schema error names `origin`, the line and the key.
pub(crate) fn from_toml<T: serde::de::DeserializeOwned>(text: &str, origin: &str) -> Result<T> {
    toml::from_str(text).map_err(|e| {
        let line = e
            .span()
            .map(|s| text[..s.start.min(text.len())].matches('\n').count() + 1)
            .unwrap_or(0);
        Error::parse(origin, line, e.message().to_string())
    })
}

/// Whether the TOML text has a top-level `[particles]` table (a text that is no TOML is not).
fn is_particle_scene(text: &str) -> bool {
    toml::from_str::<toml::Table>(text).is_ok_and(|t| t.contains_key("particles"))
}

/// A scene of either kind.
#[derive(Clone, Debug)]
pub enum SceneKind {
    /// A finite-element scene.
    Continuum(Box<Scene>),
    /// A bonded particle scene.
    Particles(Box<particles::ParticleScene>),
}

impl SceneKind {
    /// Parse TOML text as a particle scene when it has a `[particles]` table, else as an FE
    /// scene; `origin` names it in errors.
    pub fn parse(text: &str, origin: &str, base_dir: &Path) -> Result<SceneKind> {
        if is_particle_scene(text) {
            particles::ParticleScene::parse(text, origin).map(|s| SceneKind::Particles(Box::new(s)))
        } else {
            Scene::parse(text, origin, base_dir).map(|s| SceneKind::Continuum(Box::new(s)))
        }
    }

    pub fn load(path: &Path) -> Result<SceneKind> {
        let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
        let dir = path.parent().unwrap_or(Path::new("."));
        SceneKind::parse(&text, &path.display().to_string(), dir)
    }
}
