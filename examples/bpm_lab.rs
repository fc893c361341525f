//! The packed material's macro-properties against the bond strength: pack a cell, cut a
//! rectangular sample, measure E and ν (uniaxial stress, relaxed to rest), the UCS (uniaxial
//! compression) and σ_t (direct tension) for each normal bond strength n_b (s_b = 10 n_b),
//! print the table micro → macro.
//!
//! ```sh
//! cargo run --release --example bpm_lab -- [CELL_DISKS PRESSURE WIDTH HEIGHT R_MIN R_MAX NB...]
//! ```
//! Defaults: a 500-disk cell packed to 0.92 MPa (μ = 0), a 20 × 40 mm sample, radii
//! 0.3–0.4 mm, n_b = 0.069 0.25 0.5 1.0 N/mm; K_n = 1e4 MPa, K_s = 2.5e3 MPa, K_np = 50 MPa,
//! μ = 0.5 (the seed's, per unit thickness). Compression at 2e-7 strain per step, tension at
//! 2e-8 (≥ 40 P-wave transits of the sample to the peak); the rate-halving check on the last
//! n_b when `HALVE=1` is set.

use fpz::bpm::contact::ContactLaw;
use fpz::bpm::genesis::{pack_cell, CellSpec};
use fpz::bpm::lab::{direct_tension, elastic_constants, uniaxial_compression, LabSample, LabSpec};
use fpz::bpm::specimen::RectangleSpec;
use std::time::Instant;

const KN: f64 = 1e4;
const KS: f64 = 2.5e3;
const KNP: f64 = 50.0;
const RHO: f64 = 2.65e-9;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<f64> = std::env::args()
        .skip(1)
        .map(|a| a.parse::<f64>())
        .collect::<Result<_, _>>()?;
    let arg = |k: usize, default: f64| args.get(k).copied().unwrap_or(default);
    let (r_min, r_max) = (arg(4, 0.3), arg(5, 0.4));
    let strengths: Vec<f64> = if args.len() > 6 {
        args[6..].to_vec()
    } else {
        vec![0.069, 0.25, 0.5, 1.0]
    };
    let genesis_law = ContactLaw::new(KN, KS, 1.0, 10.0, KNP, 0.0)?;
    let start = Instant::now();
    let cell = pack_cell(
        &CellSpec {
            count: arg(0, 500.0) as usize,
            r_min,
            r_max,
            seed: 1,
            pressure: arg(1, 0.92),
            tolerance: 0.05,
            density: RHO,
            max_steps: 5_000_000,
        },
        &genesis_law,
    )?;
    println!(
        "cell: {} disks, p = {:.4} MPa (walls {:.4}), porosity {:.4}, {} steps, {:.1} s",
        cell.particles.len(),
        cell.pressure,
        cell.wall_pressure,
        cell.porosity(),
        cell.steps,
        start.elapsed().as_secs_f64()
    );
    let sample = LabSample::packed(
        &cell,
        &RectangleSpec {
            width: arg(2, 20.0),
            height: arg(3, 40.0),
            gap_tolerance: 1e-3 * r_min,
            min_contacts: 2,
            density: RHO,
            thickness: 1.0,
        },
    )?;
    println!(
        "sample: {:.2} × {:.2} mm, {} disks, {} bonds",
        sample.width,
        sample.height,
        sample.particles.len(),
        sample.contacts.history.iter().filter(|h| h.bonded).count()
    );
    let spec = LabSpec::standard(r_max);
    let start = Instant::now();
    let unbreakable = ContactLaw::new(KN, KS, 1e9, 1e10, KNP, 0.5)?;
    let elastic = elastic_constants(&sample, &unbreakable, &spec, -1e-4)?;
    println!(
        "elastic (unbreakable bonds, ε = −1e-4, at rest R = {:.1e}): E = {:.0} MPa (window), \
         {:.0} MPa (grips), ν = {:.4}; {:.1} s",
        elastic.loaded.unbalanced,
        elastic.e,
        elastic.e_grip,
        elastic.nu,
        start.elapsed().as_secs_f64()
    );
    println!(
        "| n_b (N/mm) | s_b (N/mm) | E (MPa) | ν | UCS (MPa) | σ_t (MPa) | ε at UCS | ε at σ_t | \
         bonds broken at UCS / σ_t | grips top/bottom at UCS | Love/grips at UCS | time |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|");
    let halve = std::env::var("HALVE").is_ok();
    for (k, &nb) in strengths.iter().enumerate() {
        let law = ContactLaw::new(KN, KS, nb, 10.0 * nb, KNP, 0.5)?;
        let start = Instant::now();
        let compression = LabSpec {
            strain_per_step: 2e-7,
            max_strain: 0.03,
            ..spec.clone()
        };
        let tension = LabSpec {
            strain_per_step: 2e-8,
            max_strain: 3e-3,
            ..spec.clone()
        };
        let ucs = uniaxial_compression(&sample, &law, &compression)?;
        let ten = direct_tension(&sample, &law, &tension)?;
        let (e, nu) = ucs.elastic();
        let p = ucs.points[ucs.peak];
        let t = ten.points[ten.peak];
        println!(
            "| {nb} | {} | {e:.0} | {nu:.3} | {:.2}{} | {:.3}{} | {:.2e} | {:.2e} | {} / {} | {:.4} | {:.4} | {:.0} s |",
            10.0 * nb,
            -ucs.strength(),
            if ucs.past_peak { "" } else { " (no peak)" },
            ten.strength(),
            if ten.past_peak { "" } else { " (no peak)" },
            -p.strain[1][1],
            t.strain[1][1],
            p.broken,
            t.broken,
            p.grip_stress[0] / p.grip_stress[1],
            p.love_stress[1][1] / p.grip(),
            start.elapsed().as_secs_f64()
        );
        if halve && k + 1 == strengths.len() {
            let slow = |s: &LabSpec| LabSpec {
                strain_per_step: 0.5 * s.strain_per_step,
                record_every: 2 * s.record_every,
                ..s.clone()
            };
            let ucs2 = uniaxial_compression(&sample, &law, &slow(&compression))?;
            let ten2 = direct_tension(&sample, &law, &slow(&tension))?;
            println!(
                "halved rate, n_b = {nb}: UCS {:.3} → {:.3} MPa ({:+.2} %), σ_t {:.4} → {:.4} MPa ({:+.2} %)",
                -ucs.strength(),
                -ucs2.strength(),
                100.0 * (ucs2.strength() / ucs.strength() - 1.0),
                ten.strength(),
                ten2.strength(),
                100.0 * (ten2.strength() / ten.strength() - 1.0)
            );
        }
    }
    Ok(())
}
