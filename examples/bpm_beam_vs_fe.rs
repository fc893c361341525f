//! The elastic bonded beam against fpz's FE beam of the same geometry, with the E and ν
//! measured on the same packing (a uniaxial-stress lab test of a rectangle filled from the same
//! cell): load–CMOD and load–deflection (neutral axis) slopes, and the load–pin-travel slope.
//!
//! ```sh
//! cargo run --release --example bpm_beam_vs_fe -- [LENGTH HEIGHT SPAN CELL]
//! ```
//! Defaults: a 48 × 24 mm beam, span 44 mm, notch 2 × 3.44 mm, B = 30.9 mm, a 500-disk cell
//! (radii 0.3–0.4 mm, p = 10 MPa); elastic bonds (n_b = 50 N/mm). The BPM beam is loaded by the
//! pin at 0.5 mm/s, then held and damped to rest; the slopes are secants from the relaxed,
//! unloaded reference.

use fpz::bpm::beam_test::{BeamTest, BpmControl, LoadingSpec};
use fpz::bpm::contact::ContactLaw;
use fpz::bpm::genesis::{pack_cell, CellSpec};
use fpz::bpm::lab::{elastic_constants, LabSample, LabSpec};
use fpz::bpm::schedule::RateSchedule;
use fpz::bpm::specimen::{fill_beam, BeamSpec, RectangleSpec};
use fpz::scene::Scene;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<f64> = std::env::args()
        .skip(1)
        .map(|a| a.parse::<f64>())
        .collect::<Result<_, _>>()?;
    let arg = |k: usize, default: f64| args.get(k).copied().unwrap_or(default);
    let (length, height, span) = (arg(0, 48.0), arg(1, 24.0), arg(2, 44.0));
    let (thickness, notch_width, notch_depth) = (30.9, 2.0, 3.44);
    let cell = pack_cell(
        &CellSpec {
            count: arg(3, 500.0) as usize,
            r_min: 0.3,
            r_max: 0.4,
            seed: 14,
            pressure: 10.0,
            tolerance: 0.05,
            density: 2.65e-9,
            max_steps: 2_000_000,
        },
        &ContactLaw::new(1e4, 2.5e3, 0.069, 0.69, 50.0, 0.0)?,
    )?;
    let law = ContactLaw::new(1e4, 2.5e3, 50.0, 500.0, 50.0, 0.5)?;
    // E, ν of the packing.
    let sample = LabSample::packed(
        &cell,
        &RectangleSpec {
            width: height,
            height,
            gap_tolerance: 3e-4,
            min_contacts: 2,
            density: 2.65e-9,
            thickness,
        },
    )?;
    let lab = elastic_constants(&sample, &law, &LabSpec::standard(0.4), -1e-4)?;
    println!(
        "lab: E = {:.1} MPa (window), {:.1} MPa (grips), ν = {:.4}",
        lab.e, lab.e_grip, lab.nu
    );
    // The BPM beam, loaded then held at rest.
    let specimen = fill_beam(
        &cell,
        &BeamSpec {
            length,
            height,
            notch_width,
            notch_depth,
            gap_tolerance: 3e-4,
            min_contacts: 2,
            density: 2.65e-9,
            thickness,
        },
    )?;
    let n = specimen.report.particles;
    let mut test = BeamTest::new(
        specimen,
        law,
        LoadingSpec {
            span,
            height,
            notch_width,
            notch_depth,
            pin_radius: 2.0,
            support_radius: 2.0,
            body_stiffness: None,
            control: BpmControl::PinVelocity,
            rate: 0.5,
            schedule: RateSchedule::default(),
            time_step_factor: 0.5,
            damping: 0.7,
            mass_scale: 1.0,
            skin: 0.03,
            servo_transits: 20.0,
            relax_tolerance: 1e-5,
            relax_steps: 400_000,
        },
    )?;
    test.advance(40_000)?;
    test.set_rate(0.0)?;
    let mut rest = test.advance(5_000)?;
    while rest.unbalanced_force_ratio > 1e-6 && rest.step < 400_000 {
        rest = test.advance(5_000)?;
    }
    println!(
        "BPM ({n} disks): P = {:.3} N (reactions {:.3} N), CMOD = {:.4e} mm, δ_NA = {:.4e} mm, pin = {:.4e} mm, unbalanced {:.1e}",
        rest.load,
        rest.reactions[0] + rest.reactions[1],
        rest.cmod,
        rest.deflection,
        rest.pin_displacement,
        rest.unbalanced_force_ratio
    );
    // FE of the same geometry, E and ν (plane stress per unit thickness × B: E of the lab is
    // per unit thickness, the FE takes it with thickness B).
    let p = 1000.0;
    let mut rows = Vec::new();
    for (label, e) in [("window E", lab.e), ("grip E", lab.e_grip)] {
        let text = format!(
            r#"
title = "BPM beam against FE"
thickness = {thickness:?}

[mesh.beam]
height = {height:?}
span = {span:?}
length = {length:?}
notch_length = {notch_depth:?}
notch_width = {notch_width:?}
h_min = 0.25
h_max = 2.0
growth = 1.1
kind = "q4"

[[material]]
group = "bulk"
E = {e:?}
nu = {nu:?}
plane = "stress"
formulation = "qm6"

[[support]]
group = "support_left"
x = 0.0
y = 0.0

[[support]]
group = "support_right"
y = 0.0

[[load]]
group = "load"
fy = {fy:?}

[analysis]
control = "load"
"#,
            nu = lab.nu,
            fy = -p,
        );
        let out = std::env::temp_dir().join(format!("fpz-bpm-vs-fe-{}", std::process::id()));
        let scene = Scene::parse(&text, "bpm_beam_vs_fe", std::path::Path::new("."))?;
        let outcome = fpz::run::run(&scene, &out, 2)?;
        let s = &outcome.summary;
        let cmod = s["cmod_mm"].as_f64().unwrap_or(f64::NAN);
        let defl = s["deflection_na_mm"].as_f64().unwrap_or(f64::NAN);
        let pin = s["deflection_mm"].as_f64().unwrap_or(f64::NAN);
        let _ = std::fs::remove_dir_all(&out);
        rows.push((label, e, p / cmod, p / defl, p / pin));
    }
    println!(
        "| slope (N/mm) | BPM | FE ({}) | ratio | FE ({}) | ratio |",
        rows[0].0, rows[1].0
    );
    println!("|---|---|---|---|---|---|");
    let bpm = [
        rest.load / rest.cmod,
        rest.load / rest.deflection,
        rest.load / rest.pin_displacement,
    ];
    for (k, name) in ["load–CMOD", "load–δ_NA", "load–pin travel"]
        .iter()
        .enumerate()
    {
        let fe = |r: &(&str, f64, f64, f64, f64)| [r.2, r.3, r.4][k];
        println!(
            "| {name} | {:.4e} | {:.4e} | {:.4} | {:.4e} | {:.4} |",
            bpm[k],
            fe(&rows[0]),
            bpm[k] / fe(&rows[0]),
            fe(&rows[1]),
            bpm[k] / fe(&rows[1])
        );
    }
    Ok(())
}
