//! TEST GOAL
//!   The Python-free subset of the external validation (validation/, issue 4) that CI guards:
//!   fpz recomputes, through its library, numbers that independent scikit-fem models computed
//!   on the same committed meshes. (1) Elastic CN5-1 under P = 1000 N: neutral-axis deflection,
//!   load-point deflection, CMOD and the support reactions within 0.1 %. (2) Cohesive CN5-1,
//!   linear softening: peak load and CMOD at peak within 0.5 %.
//!
//! SETUP
//!   Meshes: validation/subset/mesh_full_h2.msh (full beam, structured Q4, h = 2 mm on the
//!   ligament, made by validation/meshgen.py; committed) — fpz solves it; the cohesive
//!   reference solved its x ≥ 0 half, mesh_half_h2.msh (the symmetric half model).
//!   CN5-1: H = 62.46, S = 146.8, B = 30.9, notch 3.44 × 2 mm; E = 7 GPa, ν = 0.25, plane
//!   stress, standard Q4 (2×2 Gauss, as skfem's ElementQuad1). Supports: (−S/2, 0) pinned,
//!   (S/2, 0) roller; load at (0, H).
//!   Cohesive: f_t = 3 MPa, G_F = 60 N/m, K_n = 1e4 MPa/mm, nodal (Lobatto) integration on the
//!   ligament, CMOD control with the reference's fixed increment ΔCMOD = 1e-4 mm (step =
//!   min_step = max_step), so both codes visit the same CMOD values and the discrete maxima are
//!   compared (the reference's peak step is also checked); stopped at CMOD = 0.03 mm (past the
//!   peak at 0.0248 mm) to keep the test short.
//!
//! REFERENCES
//!   validation/subset/reference_numbers.json, written by validation/subset/make_numbers.py
//!   from validation/cn5-1-elastic/reference.py and validation/cn5-1-cohesive/reference.py
//!   (scikit-fem 10, independent assembly and Newton; see those files for the equations).
//!   Regenerate with `validation/run` (never from fpz output).

use fpz::run::run;
use serde_json::Value;
use std::path::{Path, PathBuf};

mod common;
use common::cn5_1::{cn5_1_scene, Cn5_1Scene};
use common::scratch::scratch_dir;

fn subset_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("validation")
        .join("subset")
}

fn numbers() -> Value {
    let f = subset_dir().join("reference_numbers.json");
    let text = std::fs::read_to_string(&f).unwrap_or_else(|e| panic!("{}: {e}", f.display()));
    serde_json::from_str(&text).expect("reference_numbers.json parses")
}

fn num(v: &Value, key: &str) -> f64 {
    v.pointer(key)
        .and_then(Value::as_f64)
        .unwrap_or_else(|| panic!("no number at {key} in {v}"))
}

fn assert_rel(what: &str, fpz: f64, reference: f64, tol: f64) {
    let rel = (fpz - reference).abs() / reference.abs();
    assert!(
        rel <= tol,
        "{what}: fpz {fpz} vs reference {reference}: relative difference {rel:.3e} > {tol}"
    );
}

/// The CN5-1 beam of SETUP on the committed full-beam mesh.
fn beam(title: &str) -> Cn5_1Scene {
    cn5_1_scene()
        .title(title)
        .mesh_file("mesh_full_h2.msh")
        .formulation("q4")
}

#[test]
fn elastic_cn5_1_matches_scikit_fem_on_the_same_mesh() {
    let refs = numbers();
    let r = &refs["elastic"];
    let tol = num(r, "/tolerance");
    let scene = beam("validation subset: elastic")
        .control("load")
        .vtk_every(0)
        .scene_in(&subset_dir());
    let out = run(&scene, &scratch_dir("elastic"), 2).expect("elastic run");
    assert!(out.failed.is_none(), "{:?}", out.failed);
    let s = &out.summary;
    assert_eq!(
        num(s, "/mesh/nodes"),
        num(r, "/nodes"),
        "same mesh: node count"
    );
    assert_eq!(
        num(s, "/mesh/cells"),
        num(r, "/cells"),
        "same mesh: cell count"
    );
    for key in ["deflection_na_mm", "deflection_mm", "cmod_mm"] {
        assert_rel(
            key,
            num(s, &format!("/{key}")),
            num(r, &format!("/{key}")),
            tol,
        );
    }
    for grp in ["support_left", "support_right"] {
        let key = format!("/reactions_N/{grp}/1");
        assert_rel(&format!("Ry {grp}"), num(s, &key), num(r, &key), tol);
    }
}

#[test]
fn cohesive_cn5_1_linear_peak_matches_scikit_fem_half_model() {
    let refs = numbers();
    let r = &refs["cohesive_linear"];
    let tol = num(r, "/tolerance");
    let (ft, gf, kn, d) = (
        num(r, "/ft_MPa"),
        num(r, "/gf_N_per_mm"),
        num(r, "/kn_MPa_per_mm"),
        num(r, "/dcmod_mm"),
    );
    let scene = beam("validation subset: cohesive linear")
        .linear_law(&format!("{ft} MPa"), &format!("{gf} N/mm"))
        .law_penalty(&format!("{kn} MPa/mm"))
        .integration("lobatto")
        .control("cmod")
        .step(d)
        .min_step(d)
        .max_step(d)
        .max_cmod(0.03)
        .vtk_every(0)
        .scene_in(&subset_dir());
    let out = run(&scene, &scratch_dir("cohesive"), 2).expect("cohesive run");
    assert!(out.failed.is_none(), "{:?}", out.failed);
    let s = &out.summary;
    assert_rel(
        "peak load (N)",
        num(s, "/peak/load_N"),
        num(r, "/peak_load_N"),
        tol,
    );
    assert_rel(
        "CMOD at peak (mm)",
        num(s, "/peak/cmod_mm"),
        num(r, "/cmod_at_peak_mm"),
        tol,
    );
}
