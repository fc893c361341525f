//! TEST GOAL
//!   A beam test whose elastic far field is condensed onto a layer next to its live band
//!   (`fpz::bpm::condensed_beam`, `fpz::bpm::foundation`):
//!   1. follows the whole beam's static path (REFERENCE: the same beam, uncondensed, by the
//!      same static step) through the peak, within what the whole beam's far field does
//!      beyond the linear model of it; the bonds at the band's edge that soften on the way
//!      are counted (none with the 3 mm band, whose edge bonds on the softening envelope at
//!      rest do not count; some with a 1 mm band, narrower than the process zone);
//!   2. its lattice's tangent, the foundation's A included, is the derivative of its f_int,
//!      and the foundation's f = g + A u is the derivative of its U_far (central
//!      differences);
//!   3. a checkpoint of it resumes to the same next increment, bit for bit.
//!
//! SETUP
//!   The small bonded beam of `tests/common/small_beam.rs` (516 disks) with n_b = 4 N/mm;
//!   live: |x| ≤ 3 mm and the supports' islands; 2 pieces a side.
//!
//! TOLERANCES
//!   1: the first increment (1 µm of CMOD from rest) solves the same equations in both: the
//!   loads agree within 1e-7 (measured 1.3e-9). Then the whole beam's far field leaves the
//!   linear model the condensed one has of it, in two ways measured here: bonds soften
//!   (this packing leaves 36 of the far field's 432 bonds on the softening envelope at rest,
//!   at the genesis pressure of 10 MPa; 3–6 of them open further, at x = ±6.6 and ±7.6 mm),
//!   and the beam's halves turn by up to CMOD/H ≈ 1e-2 rad, which the far field's frozen
//!   frame does not follow (with stronger bonds, n_b = 8 and 16 N/mm, nothing in the far
//!   field softens and the loads still part by 2e-4 at CMOD 10 µm, 1.5e-3 at 60 µm). So the
//!   loads are asserted within 1 % at every increment (measured 5.5e-3 at worst) and the
//!   peaks within 1 % (measured 0.3 %). The seed's beam turns by ≈ 1e-3 at its peak.
//!   2: h = 1e-4 δ_0 on an increment of ±0.5 δ_0 per unknown (the layer's bonds stay on
//!   their elastic branch, where f_int is linear in Δ and A is exact): ‖K v − FD‖∞ and
//!   dU_far/dv − fᵀv within 1e-6 (measured 2.2e-8 and 2.4e-8, rounding).
//!   3: bit for bit (the state's Debug text).

mod common;

use common::directional::directional;
use common::scratch::scratch_dir;
use common::small_beam::{law, loading, specimen, static_settings as settings};
use fpz::bpm::beam_test::{BeamState, BeamTest, BpmControl};
use fpz::bpm::condensed_beam::CondensationSettings;
use fpz::bpm::foundation::dof_value;
use fpz::bpm::static_lattice::{Matrix, StaticLattice, TestParts, BEAM_BODY_DOFS, FIXED};
use fpz::bpm::static_step::{StaticSettings, StaticSolver};
use fpz::bpm::supports::BodyContact;
use fpz::run::particles::{resume, run};
use fpz::scene::particles::ParticleScene;

/// The states of `increments` static increments of 1 µm of CMOD.
fn path(test: &mut BeamTest, increments: usize) -> Vec<BeamState> {
    let mut solver = StaticSolver::new(settings(1e-3), 1).unwrap();
    (0..increments)
        .map(|i| match test.advance_static(&mut solver) {
            Ok(s) => s,
            Err(e) => panic!("increment {i}: {e}"),
        })
        .collect()
}

#[test]
fn the_condensed_beam_follows_the_whole_beams_path() {
    let whole = BeamTest::new(specimen(), law(4.0), loading(BpmControl::Cmod, 1.0)).unwrap();
    let settings = CondensationSettings {
        band: 3.0,
        island: 3.0,
        pieces: 2,
    };
    let condensed = whole.clone().condense_far_field(settings, 1).unwrap();
    let r = &condensed.report;
    assert_eq!(r.disks, whole.particles().len());
    assert_eq!(r.layer_dofs.len(), 2, "{r:?}");
    assert!(r.disks - r.live_disks - r.layer_disks > 200, "{r:?}");
    let mut test = condensed.test;
    assert_eq!(test.band_edge_softening(), Some(0));
    let a = path(&mut whole.clone(), 120);
    let b = path(&mut test, 120);
    for (s, t) in a.iter().zip(&b) {
        assert!((s.cmod - t.cmod).abs() <= 1e-12, "{s:?} {t:?}");
    }
    let difference = |k: usize| (b[k].load - a[k].load) / a[k].load;
    let worst = (0..a.len())
        .map(|k| difference(k).abs())
        .fold(0.0, f64::max);
    let peak = |p: &[BeamState]| p.iter().map(|s| s.load).fold(0.0, f64::max);
    let (pa, pb) = (peak(&a), peak(&b));
    eprintln!(
        "{r:?}\nfirst increment: loads differ by {:.2e}; at worst {worst:.2e}; peaks {pa:.3} N \
         (whole), {pb:.3} N (condensed)",
        difference(0)
    );
    assert!(difference(0).abs() <= 1e-7, "{}", difference(0));
    assert!(a.last().unwrap().load < 0.9 * pa, "past the peak");
    assert!((pb - pa).abs() <= 1e-2 * pa, "{pa} {pb}");
    assert!(worst <= 1e-2, "{worst}");
    // The bonds on the softening envelope at rest are not the damage reaching the band's
    // edge; no bond there softened further (the whole beam's far field softens beyond it, at
    // |x| ≥ 6.5 mm). A band of 1 mm, narrower than the process zone, has them soften.
    assert_eq!(test.band_edge_softening(), Some(0));
    assert_eq!(whole.band_edge_softening(), None);
    let narrow = CondensationSettings {
        band: 1.0,
        ..settings
    };
    let mut narrow = whole.condense_far_field(narrow, 1).unwrap().test;
    path(&mut narrow, 60);
    let edge = narrow.band_edge_softening().unwrap();
    eprintln!("a 1 mm band: {edge} bonds at its edge softened");
    assert!(edge > 0);
    // The condensed beam's ledger balances, U_far in U.
    let last = b.last().unwrap();
    assert!(
        last.energy_error().abs() <= 1e-3 * last.external_work,
        "{last:?}"
    );
}

fn condensed_small_beam() -> BeamTest {
    let whole = BeamTest::new(specimen(), law(4.0), loading(BpmControl::Cmod, 1.0)).unwrap();
    let settings = CondensationSettings {
        band: 3.0,
        island: 3.0,
        pieces: 2,
    };
    whole.condense_far_field(settings, 1).unwrap().test
}

#[test]
fn the_condensed_lattices_tangent_and_the_foundations_force_are_derivatives() {
    let test = condensed_small_beam();
    let f = test.foundation().expect("condensed");
    let (p, c, b) = (test.particles(), test.contacts(), test.bodies());
    let lattice = StaticLattice::new(p, c, b, BEAM_BODY_DOFS, &[], Some(f));
    let frame = lattice.frame(p, c, b);
    let parts = TestParts {
        particles: p,
        contacts: c,
        law: test.law(),
        bodies: b,
        foundation: Some(f),
    };
    // An increment that moves every unknown by a deterministic scatter of ±0.5 δ_0, and a
    // direction v of the same kind.
    let delta0 = test.law().softening_onset();
    let scatter = |e: usize, a: f64| (e as f64 * a).fract() - 0.5;
    let delta: Vec<f64> = (0..lattice.n)
        .map(|e| delta0 * scatter(e, 0.618_034))
        .collect();
    let v: Vec<f64> = (0..lattice.n).map(|e| scatter(e, 0.414_214)).collect();
    let eval = |d: &[f64]| lattice.evaluate(&frame, &parts, d, Matrix::SymmetricTangent);
    let h = 1e-4 * delta0;
    // K v against the central difference of f_int on the layer's equations (the
    // foundation's rows; their contacts are bonded and elastic at ±0.5 δ_0).
    let d = directional(&lattice, eval, &delta, &v, h);
    let layer: Vec<usize> = (f.blocks.iter())
        .flat_map(|b| b.dofs.iter().map(|&d| lattice.eq[d]))
        .filter(|&e| e != FIXED)
        .collect();
    assert!(layer.len() > 150, "{}", layer.len());
    let (mut err, mut norm) = (0.0f64, 0.0f64);
    for &e in &layer {
        err = err.max((d.difference(e, h) - d.kv[e]).abs());
        norm = norm.max(d.kv[e].abs());
    }
    // U_far's central difference against the foundation's f = g + A u along v.
    let (mut f_v, mut du) = (0.0, 0.0);
    for block in &f.blocks {
        let u = block.displacement(p, |d| delta.get(lattice.eq[d]).copied().unwrap_or(0.0));
        let au = block.times(&u);
        for (i, &d) in block.dofs.iter().enumerate() {
            let e = lattice.eq[d];
            if e != FIXED {
                f_v += (block.g[i] + au[i]) * v[e];
            }
        }
    }
    du += (d.plus.foundation_stored - d.minus.foundation_stored) / (2.0 * h);
    eprintln!(
        "tangent on the layer: ‖K v − FD‖∞ = {err:e} of {norm:e}; dU_far/dv {du:e} against \
         fᵀv {f_v:e}"
    );
    assert!(err <= 1e-6 * norm, "{err:e} {norm:e}");
    assert!((du - f_v).abs() <= 1e-6 * f_v.abs(), "{du:e} {f_v:e}");
    // At rest u = 0: the foundation's energy is U₀ and its rows start from the rest values.
    for block in &f.blocks {
        for (&d, &r) in block.dofs.iter().zip(&block.rest) {
            assert_eq!(dof_value(p, d), r);
        }
    }
    assert_eq!(f.loads(p).1, f.rest_energy);
}

#[test]
fn a_checkpoint_of_the_condensed_beam_resumes_to_the_same_increment() {
    let mut test = condensed_small_beam();
    // The bodies' vertical contact: the checkpoint carries both optional sections.
    let vertical = StaticSettings {
        body_contact: BodyContact::Vertical,
        ..settings(1e-3)
    };
    let mut solver = StaticSolver::new(vertical, 1).unwrap();
    for _ in 0..3 {
        test.advance_static(&mut solver).unwrap();
    }
    let mut bytes = Vec::new();
    test.write_checkpoint(&mut bytes).unwrap();
    let mut state = Vec::new();
    solver.write_state(&mut state).unwrap();
    let mut back = BeamTest::read_checkpoint(&mut bytes.as_slice()).unwrap();
    assert!(back.is_condensed() && back.has_vertical_contact());
    assert_eq!(back.bodies(), test.bodies());
    assert_eq!(
        back.contacts().passive_from(),
        test.foundation().unwrap().layer_from
    );
    let mut resumed = StaticSolver::new(vertical, 1).unwrap();
    resumed.read_state(&mut state.as_slice()).unwrap();
    let (a, b) = (
        test.advance_static(&mut solver).unwrap(),
        back.advance_static(&mut resumed).unwrap(),
    );
    assert_eq!(format!("{a:?}"), format!("{b:?}"));
    assert!(a.load > 0.0);
}

/// The small particle scene with `keys` in [analysis].
fn small_scene(keys: &str) -> fpz::error::Result<ParticleScene> {
    let text = common::particle_scene::small_particle_beam("1 mm/s", None, 0)
        .replace("[analysis]\n", &format!("[analysis]\n{keys}"));
    ParticleScene::parse(&text, "small beam")
}

const STATIC: &str = "solver = \"static\"\nstep = \"0.2 um\"\n";

/// The scene's keys: `far_field_band` (with `far_field_island`, `far_field_pieces`) only for
/// the static solver and in range, each error naming the key; a run condenses its beam and
/// says so in `far_field.json` and the summary; a whole beam's checkpoint past its first
/// increment does not resume condensed, nor a condensed one whole, and nothing is written
/// then. (A checkpoint at rest, before the first increment, resumes condensed: the seed's
/// beam in docs/BPM.md.)
#[test]
fn a_scene_condenses_its_beam_and_a_resume_checks_the_checkpoint() {
    let err = |keys: &str| match small_scene(keys) {
        Err(e) => e.to_string(),
        Ok(_) => panic!("{keys}: an input error expected"),
    };
    let e = err("far_field_band = \"3 mm\"\n");
    assert!(
        e.contains("analysis.far_field_band applies to solver = \"static\""),
        "{e}"
    );
    let e = err(&format!("{STATIC}far_field_pieces = 2\n"));
    assert!(
        e.contains("analysis.far_field_pieces needs analysis.far_field_band"),
        "{e}"
    );
    let e = err(&format!("{STATIC}far_field_band = \"0 mm\"\n"));
    assert!(e.contains("band must be > 0"), "{e}");
    let e = err(&format!(
        "{STATIC}far_field_band = \"3 mm\"\nfar_field_pieces = 0\n"
    ));
    assert!(e.contains("pieces must be ≥ 1"), "{e}");

    let dir = scratch_dir("condensed-run");
    let band = format!("{STATIC}far_field_band = \"3 mm\"\nfar_field_island = \"3 mm\"\n");
    let condensed = small_scene(&format!("{band}max_steps = 4\n")).unwrap();
    run(&condensed, &dir.join("fresh"), 1).unwrap();
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("fresh/summary.json")).unwrap())
            .unwrap();
    let report = &summary["solver"]["far_field"];
    assert!(report["live_disks"].as_u64().unwrap() > 100, "{summary}");
    assert_eq!(report["settings"]["band"], 3.0, "{summary}");
    assert!(dir.join("fresh/far_field.json").exists());
    // Past its first increment, a whole beam's run does not go on condensed.
    run(
        &small_scene(&format!("{STATIC}max_steps = 2\n")).unwrap(),
        &dir.join("whole"),
        1,
    )
    .unwrap();
    let curve = |d: &str| std::fs::read_to_string(dir.join(d).join("curve.csv")).unwrap();
    let refused =
        |scene: &ParticleScene, d: &str| resume(scene, &dir.join(d), 1).err().unwrap().to_string();
    let before = curve("whole");
    let e = refused(&condensed, "whole");
    assert!(e.contains("past its first increment"), "{e}");
    assert_eq!(curve("whole"), before);
    // Nor do its exact bodies take up the vertical contact (`supports`, "Vertical contact").
    let vertical = small_scene(&format!(
        "{STATIC}body_contact = \"vertical\"\nmax_steps = 4\n"
    ))
    .unwrap();
    let e = refused(&vertical, "whole");
    assert!(e.contains("analysis.body_contact = \"vertical\""), "{e}");
    assert_eq!(curve("whole"), before);
    // Nor does a condensed run go on whole.
    let whole = small_scene(&format!("{STATIC}max_steps = 6\n")).unwrap();
    let e = refused(&whole, "fresh");
    assert!(e.contains("which the scene does not ask for"), "{e}");
}
