//! TEST GOAL: the symmetric half model (x ≥ 0, the crack line as symmetry plane, u⁺ = M u⁻)
//! and the full model of CN5-1 give the same load–CMOD curve and whole-beam energies.
//! MESH: the built-in CN5-1 generator at h_min = 2 mm (full) and its x ≥ 0 half.
//! BCs: full — pin at (−S/2, 0), roller at (S/2, 0); half — roller at (S/2, 0), symmetry on
//! the ligament through the mirrored interface. P at (0, H); CMOD control.
//! REFERENCES: symmetry of the problem (the full model is the reference: identical equations
//! on the meshed half, so the curves agree to round-off, 1e-9 relative asserted).

use fpz::scene::Scene;
use std::path::Path;

mod common;
use common::cn5_1::builtin_cn5_1_coarse;
use common::scratch::scratch_dir;

fn scene(half: bool) -> String {
    let base = builtin_cn5_1_coarse();
    let mut s = if half {
        let (a, b) = base.split_once("[[support]]          # pin").unwrap();
        let (_, c) = b.split_once("[[support]]          # roller").unwrap();
        format!("{a}[[support]]{c}")
            .replace("kind = \"q4\"", "kind = \"q4\"\nhalf = true")
            .replace(
                "curve = \"ligament\"",
                "curve = \"ligament\"\nsymmetry = true",
            )
    } else {
        base
    };
    s.push_str("\n[output]\nvtk_every = 0\n");
    s
}

fn curve(dir: &Path) -> Vec<(f64, f64)> {
    std::fs::read_to_string(dir.join("curve.csv"))
        .unwrap()
        .lines()
        .skip(1)
        .map(|l| {
            let v: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
            (v[1], v[2])
        })
        .collect()
}

#[test]
fn half_model_reproduces_full_model_curve() {
    let tmp = scratch_dir("runs");
    let mut runs = Vec::new();
    for half in [false, true] {
        let sc = Scene::parse(&scene(half), "symmetry test", Path::new(".")).unwrap();
        let out = tmp.join(if half { "half" } else { "full" });
        let r = fpz::run::run(&sc, &out, 2).unwrap();
        assert!(r.failed.is_none(), "{:?}", r.failed);
        runs.push((r.summary, curve(&out)));
    }
    let (full, half) = (&runs[0], &runs[1]);
    assert_eq!(full.1.len(), half.1.len(), "same steps");
    let p_max = full.1.iter().map(|p| p.0).fold(0.0, f64::max);
    for (a, b) in full.1.iter().zip(&half.1) {
        assert!((a.0 - b.0).abs() <= 1e-9 * p_max, "load {a:?} vs {b:?}");
        assert!(
            (a.1 - b.1).abs() <= 1e-9 * a.1.abs().max(1e-12),
            "cmod {a:?} vs {b:?}"
        );
    }
    let e = |s: &serde_json::Value, k: &str| s["energy"][k].as_f64().unwrap();
    for k in ["external_work_J", "dissipated_J", "elastic_J"] {
        let (a, b) = (e(&full.0, k), e(&half.0, k));
        assert!((a - b).abs() <= 1e-8 * a.abs(), "{k}: full {a} half {b}");
    }
    // The half model has about half the unknowns.
    let dofs = |s: &serde_json::Value| s["mesh"]["free_dofs"].as_f64().unwrap();
    assert!(dofs(&half.0) < 0.55 * dofs(&full.0));
    let _ = std::fs::remove_dir_all(&tmp);
}
