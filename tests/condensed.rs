//! TEST GOAL: the condensed interface solver (bulk condensed onto the interface dofs by its
//! Schur complement, dense Newton on the interface) and the full sparse Newton give the same
//! CN5-1 load–CMOD curve.
//! MESH: the built-in CN5-1 generator at h_min = 1 mm; linear softening law.
//! BCs: pin and roller supports, P at (0, H); CMOD control with a fixed step (no adaptation,
//! so both runs visit the same CMOD values).
//! REFERENCES: the full sparse Newton on the same equations (the condensation is exact:
//! u_B = K_BB⁻¹(λq_B − K_BI u_I) solves the bulk rows identically), so the curves agree to
//! the Newton tolerance; asserted 1e-9 relative to the peak load.

use fpz::scene::Scene;
use std::path::Path;

mod common;
use common::scratch::scratch_dir;

fn run(solver: &str, dir: &Path) -> (serde_json::Value, Vec<(f64, f64)>) {
    let text = include_str!("../scenes/cn5-1.toml")
        .replace("h_min = \"0.5 mm\"", "h_min = \"1 mm\"")
        .replace("max_step = 0.002", "max_step = 0.001\nmin_step = 0.001")
        .replace(
            "stop_load_fraction = 0.2",
            &format!("stop_load_fraction = 0.2\nsolver = \"{solver}\"\ntolerance = 1e-10"),
        )
        + "\n[output]\nvtk_every = 0\n";
    let scene = Scene::parse(&text, "condensed test", Path::new(".")).unwrap();
    let out = fpz::run::run(&scene, dir, 2).unwrap();
    assert!(out.failed.is_none(), "{solver}: {:?}", out.failed);
    let curve = std::fs::read_to_string(dir.join("curve.csv"))
        .unwrap()
        .lines()
        .skip(1)
        .map(|l| {
            let v: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
            (v[1], v[2])
        })
        .collect();
    (out.summary, curve)
}

#[test]
fn condensed_and_full_newton_give_the_same_curve() {
    let tmp = scratch_dir("runs");
    let (sc, cc) = run("condensed", &tmp.join("condensed"));
    let (sf, cf) = run("full", &tmp.join("full"));
    assert_eq!(sc["solver"]["kind"], "condensed");
    assert_eq!(sf["solver"]["kind"], "full");
    assert!(sc["solver"]["interface_unknowns"].as_u64().unwrap() > 0);
    assert_eq!(cc.len(), cf.len(), "same steps");
    assert!(cc.len() > 50, "the run passes the peak into the tail");
    let peak = cf.iter().map(|p| p.0).fold(0.0, f64::max);
    for (a, b) in cc.iter().zip(&cf) {
        assert!(
            (a.1 - b.1).abs() <= 1e-9 * peak.max(1e-12) + 1e-12,
            "CMOD {a:?} vs {b:?}"
        );
        assert!((a.0 - b.0).abs() <= 1e-9 * peak, "load {a:?} vs {b:?}");
    }
    let e = |s: &serde_json::Value, k: &str| s["energy"][k].as_f64().unwrap();
    for k in ["external_work_J", "dissipated_J", "elastic_J"] {
        assert!(
            (e(&sc, k) - e(&sf, k)).abs() <= 1e-8 * e(&sf, k).abs(),
            "{k}"
        );
    }
    let _ = std::fs::remove_dir_all(&tmp);
}

/// The default (or half-model) CN5-1 scene at h_min = 2 mm with a fixed CMOD step.
fn coarse_scene(text: &str, solver: &str) -> Scene {
    let text = text
        .replace("h_min = \"0.5 mm\"", "h_min = \"2 mm\"")
        .replace("step = 0.001 ", "step = 0.002 ")
        .replace("max_step = 0.002", "max_step = 0.002\nmin_step = 0.002")
        .replace(
            "stop_load_fraction = 0.2",
            &format!("stop_load_fraction = 0.5\nsolver = \"{solver}\"\ntolerance = 1e-10"),
        );
    Scene::parse(&text, "condensed test", Path::new("scenes")).unwrap()
}

/// TEST GOAL: the whole field the condensed solver recovers from an interface-only state
/// (u = K₀⁻¹(λq − g)) is the field of the full sparse Newton at the same step, on the full
/// beam and on the symmetric half model; and the gradients of the CMOD and of the load-point
/// deflection (used for interface-only states) reproduce the probes.
/// REFERENCES: the full Newton's state at every step (same equations); the probes evaluated
/// on `Model::expand` of the same vectors (pseudo-random, deterministic).
#[test]
fn recovered_fields_and_functional_gradients_match() {
    use fpz::model::Model;
    use fpz::solver::path;
    let texts = [
        include_str!("../scenes/cn5-1.toml"),
        include_str!("../scenes/cn5-1-half.toml"),
    ];
    for text in texts {
        let run = |solver: &str| {
            let scene = coarse_scene(text, solver);
            let model = Model::build(&scene, 2).unwrap();
            let mut states = Vec::new();
            let stats = path::run(&model, &scene.analysis, 2, |_, s| {
                states.push(s.clone());
                Ok(())
            })
            .unwrap();
            assert_eq!(stats.solver, solver);
            (model, states)
        };
        let (model, condensed) = run("condensed");
        let (_, full) = run("full");
        assert_eq!(condensed.len(), full.len());
        assert!(condensed.len() > 10);
        for (c, f) in condensed.iter().zip(&full) {
            assert!(c.pending.is_none(), "path::run hands out whole states");
            let scale = f.u.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            let diff =
                c.u.iter()
                    .zip(&f.u)
                    .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
            assert!(diff <= 1e-8 * scale, "max |Δu| {diff:e} of {scale:e}");
        }
        // Gradients against the probes, on pseudo-random free-dof vectors.
        let n = model.dofs.n_free;
        let mut seed = 12345u64;
        let mut u_full = vec![0.0; model.dofs.n_total()];
        for _ in 0..3 {
            let u: Vec<f64> = (0..n)
                .map(|_| {
                    seed = seed
                        .wrapping_mul(6364136223846793005)
                        .wrapping_add(1442695040888963407);
                    (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
                })
                .collect();
            model.expand(&u, &mut u_full);
            let dot = |g: &[f64]| g.iter().zip(&u).map(|(a, b)| a * b).sum::<f64>();
            let (c, d) = (
                model.cmod(&u_full).unwrap(),
                model.deflection(&u_full).unwrap(),
            );
            assert!((dot(&model.cmod_gradient().unwrap()) - c).abs() <= 1e-12 * (1.0 + c.abs()));
            assert!(
                (dot(&model.deflection_gradient().unwrap()) - d).abs() <= 1e-12 * (1.0 + d.abs()),
                "deflection {d} vs gradient {}",
                dot(&model.deflection_gradient().unwrap())
            );
        }
    }
}
