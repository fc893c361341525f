//! The CN5-1 scene of the tests and benches, written key by key.
//!
//! CN5-1 (the seed paper's notched Berea sandstone beam): thickness B = 30.9 mm, E = 7 GPa,
//! ν = 0.25 on the cell group `bulk`, pin at `support_left` (u_x = u_y = 0), roller at
//! `support_right` (u_y = 0), P = 1000 N downwards at `load`. The mesh is the built-in
//! generator (whose defaults are CN5-1: H = 62.46, S = 146.8, L = 160 mm, notch 3.44 × 2 mm)
//! or a mesh file. A key that is not set is left out of the TOML, so the scene takes fpz's
//! default for it, as a hand-written scene would.
//!
//! ```ignore
//! let scene = cn5_1_scene()
//!     .h_min(2.0)
//!     .h_max(8.0)
//!     .linear_law("2.0 MPa", "52 N/m")
//!     .control("cmod")
//!     .stop_load_fraction(0.5)
//!     .vtk_every(0)
//!     .scene();
//! ```

use fpz::scene::Scene;
use std::path::Path;

/// `key = value` lines of one TOML table, values already written as TOML.
type Keys = Vec<(&'static str, String)>;

/// Sets `key` (replacing an earlier value, else appending it).
fn set(keys: &mut Keys, key: &'static str, value: String) {
    match keys.iter_mut().find(|(k, _)| *k == key) {
        Some(kv) => kv.1 = value,
        None => keys.push((key, value)),
    }
}

fn quoted(s: &str) -> String {
    format!("\"{s}\"")
}

/// A length in mm as a TOML string with its unit.
fn mm(v: f64) -> String {
    format!("\"{v} mm\"")
}

/// An `f64` as a TOML float (`Debug` always writes a decimal point or an exponent, and
/// the shortest digits that read back to the same number).
fn float(v: f64) -> String {
    format!("{v:?}")
}

fn write_table(out: &mut String, header: &str, keys: &Keys) {
    out.push_str(&format!("\n{header}\n"));
    for (k, v) in keys {
        out.push_str(&format!("{k} = {v}\n"));
    }
}

/// The CN5-1 scene under construction (start from [`cn5_1_scene`]).
#[derive(Clone, Debug, Default)]
pub struct Cn5_1Scene {
    title: Option<String>,
    /// `[mesh.file] path`; the generator (`[mesh.beam]`) when `None`.
    mesh_file: Option<String>,
    beam: Keys,
    material: Keys,
    /// `[interface]` keys without the law; `None`: no interface (a linear elastic scene).
    interface: Option<Keys>,
    law: Keys,
    analysis: Keys,
    output: Keys,
}

/// The elastic CN5-1 beam on the generator's default mesh; nothing else set.
pub fn cn5_1_scene() -> Cn5_1Scene {
    Cn5_1Scene::default()
}

impl Cn5_1Scene {
    pub fn title(mut self, title: &str) -> Self {
        self.title = Some(title.to_string());
        self
    }

    // ------------------------------------------------------------------ mesh

    /// A mesh file instead of the generator (path as written, relative to the scene's base
    /// directory unless absolute).
    pub fn mesh_file(mut self, path: &str) -> Self {
        self.mesh_file = Some(path.to_string());
        self
    }

    /// Smallest generated cell (mm), at the ligament.
    pub fn h_min(mut self, h: f64) -> Self {
        set(&mut self.beam, "h_min", mm(h));
        self
    }

    /// Largest generated cell (mm).
    pub fn h_max(mut self, h: f64) -> Self {
        set(&mut self.beam, "h_max", mm(h));
        self
    }

    /// Cell-size growth ratio away from the ligament.
    pub fn growth(mut self, g: f64) -> Self {
        set(&mut self.beam, "growth", float(g));
        self
    }

    /// Generated cell kind (`"q4"`, `"t3"`).
    pub fn kind(mut self, kind: &str) -> Self {
        set(&mut self.beam, "kind", quoted(kind));
        self
    }

    /// Notch length and width (mm).
    pub fn notch(mut self, length: f64, width: f64) -> Self {
        set(&mut self.beam, "notch_length", float(length));
        set(&mut self.beam, "notch_width", float(width));
        self
    }

    // ------------------------------------------------------------------ material

    /// Plane stress with the given quadrilateral formulation (`"qm6"`, `"q4"`, …).
    pub fn formulation(mut self, formulation: &str) -> Self {
        set(&mut self.material, "plane", quoted("stress"));
        set(&mut self.material, "formulation", quoted(formulation));
        self
    }

    // ------------------------------------------------------------------ interface

    /// A cohesive interface along `ligament` with the linear softening law f_t, G_F (values
    /// with their units, e.g. `"2.0 MPa"`, `"52 N/m"`).
    pub fn linear_law(mut self, ft: &str, gf: &str) -> Self {
        self.interface.get_or_insert_with(|| {
            let mut keys = Keys::new();
            set(&mut keys, "curve", quoted("ligament"));
            keys
        });
        set(&mut self.law, "type", quoted("linear"));
        set(&mut self.law, "ft", quoted(ft));
        set(&mut self.law, "gf", quoted(gf));
        self
    }

    /// The law's own penalty stiffness K_n (with its unit, e.g. `"1e4 MPa/mm"`).
    pub fn law_penalty(mut self, kn: &str) -> Self {
        set(&mut self.law, "penalty", quoted(kn));
        self
    }

    fn interface_keys(&mut self) -> &mut Keys {
        self.interface
            .as_mut()
            .expect("set the interface law (linear_law) first")
    }

    /// Interface integration rule (`"lobatto"`, `"gauss"`).
    pub fn integration(mut self, rule: &str) -> Self {
        set(self.interface_keys(), "integration", quoted(rule));
        self
    }

    /// K_n = penalty_factor · E / h when the law gives no penalty.
    pub fn penalty_factor(mut self, factor: f64) -> Self {
        set(self.interface_keys(), "penalty_factor", float(factor));
        self
    }

    // ------------------------------------------------------------------ analysis

    /// `"load"`, `"cmod"`, `"dissipation"`, …
    pub fn control(mut self, control: &str) -> Self {
        set(&mut self.analysis, "control", quoted(control));
        self
    }

    pub fn step(mut self, v: f64) -> Self {
        set(&mut self.analysis, "step", float(v));
        self
    }

    pub fn min_step(mut self, v: f64) -> Self {
        set(&mut self.analysis, "min_step", float(v));
        self
    }

    pub fn max_step(mut self, v: f64) -> Self {
        set(&mut self.analysis, "max_step", float(v));
        self
    }

    pub fn stop_load_fraction(mut self, v: f64) -> Self {
        set(&mut self.analysis, "stop_load_fraction", float(v));
        self
    }

    /// CMOD (mm) at which the run stops.
    pub fn max_cmod(mut self, v: f64) -> Self {
        set(&mut self.analysis, "max_cmod", float(v));
        self
    }

    pub fn max_steps(mut self, n: usize) -> Self {
        set(&mut self.analysis, "max_steps", n.to_string());
        self
    }

    pub fn max_iterations(mut self, n: usize) -> Self {
        set(&mut self.analysis, "max_iterations", n.to_string());
        self
    }

    /// `"auto"`, `"full"`, `"condensed"`.
    pub fn solver(mut self, solver: &str) -> Self {
        set(&mut self.analysis, "solver", quoted(solver));
        self
    }

    // ------------------------------------------------------------------ output

    /// Write a .vtu every n-th converged step (0: none).
    pub fn vtk_every(mut self, n: usize) -> Self {
        set(&mut self.output, "vtk_every", n.to_string());
        self
    }

    // ------------------------------------------------------------------ text and scene

    /// The scene as TOML.
    pub fn toml(&self) -> String {
        let mut t = String::new();
        if let Some(title) = &self.title {
            t.push_str(&format!("title = {}\n", quoted(title)));
        }
        t.push_str("thickness = \"30.9 mm\"\n");
        match &self.mesh_file {
            Some(path) => {
                assert!(self.beam.is_empty(), "generator keys on a mesh file");
                write_table(&mut t, "[mesh.file]", &vec![("path", quoted(path))]);
            }
            None => write_table(&mut t, "[mesh.beam]", &self.beam),
        }
        let mut material = vec![
            ("group", quoted("bulk")),
            ("E", quoted("7 GPa")),
            ("nu", float(0.25)),
        ];
        material.extend(self.material.iter().cloned());
        write_table(&mut t, "[[material]]", &material);
        t.push_str(
            r#"
[[support]]
group = "support_left"
x = 0.0
y = 0.0

[[support]]
group = "support_right"
y = 0.0

[[load]]
group = "load"
fy = "-1000 N"
"#,
        );
        if let Some(interface) = &self.interface {
            let law: Vec<String> = self.law.iter().map(|(k, v)| format!("{k} = {v}")).collect();
            let mut keys = interface.clone();
            keys.push(("law", format!("{{ {} }}", law.join(", "))));
            write_table(&mut t, "[interface]", &keys);
        }
        if !self.analysis.is_empty() {
            write_table(&mut t, "[analysis]", &self.analysis);
        }
        if !self.output.is_empty() {
            write_table(&mut t, "[output]", &self.output);
        }
        t
    }

    /// The parsed scene (relative paths from the current directory).
    pub fn scene(&self) -> Scene {
        self.scene_in(Path::new("."))
    }

    /// The parsed scene with relative paths from `base_dir`.
    pub fn scene_in(&self, base_dir: &Path) -> Scene {
        Scene::parse(&self.toml(), "CN5-1 test scene", base_dir)
            .unwrap_or_else(|e| panic!("{e}\n{}", self.toml()))
    }
}

/// The built-in CN5-1 scene (`scenes/cn5-1.toml`) on the coarse mesh of the tests
/// (h_min = 2 mm, h_max = 8 mm), for tests that follow the default scene.
pub fn builtin_cn5_1_coarse() -> String {
    let text = include_str!("../../scenes/cn5-1.toml");
    let (fine_min, fine_max) = ("h_min = \"0.5 mm\"", "h_max = \"4 mm\"");
    assert!(text.contains(fine_min) && text.contains(fine_max));
    text.replace(fine_min, "h_min = \"2 mm\"")
        .replace(fine_max, "h_max = \"8 mm\"")
}

/// `scene_text` with its `law = …` line replaced by `law = {law}` (each line ended by `\n`).
pub fn with_law(scene_text: &str, law: &str) -> String {
    scene_text
        .lines()
        .map(|l| match l.starts_with("law = ") {
            true => format!("law = {law}\n"),
            false => format!("{l}\n"),
        })
        .collect()
}
