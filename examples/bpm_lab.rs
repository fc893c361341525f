//! The packed material's macro-properties against the micro-parameters: pack a cell, cut a
//! rectangular sample, count the bonds softening after the genesis stresses are released,
//! measure E and ν (uniaxial stress, relaxed to rest), the UCS (uniaxial compression) and σ_t
//! (direct tension) for each normal bond strength n_b (s_b = 10 n_b), print the table
//! micro → macro.
//!
//! ```sh
//! cargo run --release --example bpm_lab -- [CELL_DISKS PRESSURE WIDTH HEIGHT R_MIN R_MAX NB...]
//! ```
//! Defaults: the scaled scene's packing (`scenes/cn5-1-bpm.toml`): a 500-disk cell packed to
//! 10 MPa (μ = 0), radii 0.3–0.4 mm, a 20 × 40 mm sample, bonds at gaps ≤ 1e-3 r_min;
//! n_b = 0.069 0.25 0.5 1.0 N/mm; μ = 0.5. Environment (optional):
//!
//! * `KN` K_n in MPa (1e4, the seed's), `KS_RATIO` K_s/K_n (0.25), `KNP_RATIO` K_n/K_np (200),
//!   `GAP` the bond gap tolerance in mm; `GENESIS_KN` the K_n of the packing (K_n): the
//!   packing's trajectory changes with K_n, so a sensitivity to K_n on one packing holds it;
//! * `RATIOS="0.25 0.4 …"`: E and ν for each K_s/K_n on the same sample (no strength tests);
//! * `TESTS`: `u` (compression), `t` (tension), `ut` (both, the default) or `none`;
//! * `RATE`, `TRATE`: the nominal strain per step of compression (2e-7) and tension (2e-8);
//!   `HALVE=1` repeats the last n_b's tests at half the rate (the quasi-static check).

use fpz::bpm::contact::ContactLaw;
use fpz::bpm::genesis::{pack_cell, CellSpec};
use fpz::bpm::lab::{
    direct_tension, elastic_constants, settle, uniaxial_compression, LabSample, LabSpec,
};
use fpz::bpm::specimen::RectangleSpec;
use std::time::Instant;

const RHO: f64 = 2.65e-9;

/// An environment variable parsed as numbers (empty if unset).
fn env_numbers(key: &str) -> Result<Vec<f64>, Box<dyn std::error::Error>> {
    match std::env::var(key) {
        Ok(s) => Ok(s
            .split_whitespace()
            .map(|a| a.parse::<f64>())
            .collect::<Result<_, _>>()?),
        Err(_) => Ok(Vec::new()),
    }
}

fn env_number(key: &str, default: f64) -> Result<f64, Box<dyn std::error::Error>> {
    Ok(env_numbers(key)?.first().copied().unwrap_or(default))
}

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
    let kn = env_number("KN", 1e4)?;
    let ks = env_number("KS_RATIO", 0.25)? * kn;
    let knp = kn / env_number("KNP_RATIO", 200.0)?;
    let gap = env_number("GAP", 1e-3 * r_min)?;
    let genesis_kn = env_number("GENESIS_KN", kn)?;
    let tests = std::env::var("TESTS").unwrap_or_else(|_| "ut".into());
    println!(
        "K_n = {kn} MPa, K_s = {ks} MPa (K_s/K_n = {:.4}), K_np = {knp} MPa, bond gap ≤ {gap:.3e} mm; \
         packed with K_n = {genesis_kn} MPa",
        ks / kn
    );
    let genesis_law = ContactLaw::new(genesis_kn, ks, 1.0, 10.0, knp, 0.0)?;
    let start = Instant::now();
    let cell = pack_cell(
        &CellSpec {
            count: arg(0, 500.0) as usize,
            r_min,
            r_max,
            seed: 1,
            pressure: arg(1, 10.0),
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
            gap_tolerance: gap,
            min_contacts: 2,
            density: RHO,
            thickness: 1.0,
        },
    )?;
    let bonds = sample.contacts.history.iter().filter(|h| h.bonded).count();
    println!(
        "sample: {:.2} × {:.2} mm, {} disks, {} bonds (Z = {:.2})",
        sample.width,
        sample.height,
        sample.particles.len(),
        bonds,
        2.0 * bonds as f64 / sample.particles.len() as f64
    );
    let spec = LabSpec::standard(r_max);
    let ratios = env_numbers("RATIOS")?;
    if !ratios.is_empty() {
        println!("| K_s/K_n | E (MPa, window) | E (MPa, grips) | ν | R at rest | time |");
        println!("|---|---|---|---|---|---|");
        for ratio in ratios {
            let start = Instant::now();
            let law = ContactLaw::new(kn, ratio * kn, 1e9, 1e10, knp, 0.5)?;
            let el = elastic_constants(&sample, &law, &spec, -1e-4)?;
            println!(
                "| {ratio} | {:.0} | {:.0} | {:.4} | {:.1e} | {:.0} s |",
                el.e,
                el.e_grip,
                el.nu,
                el.loaded.unbalanced,
                start.elapsed().as_secs_f64()
            );
        }
        return Ok(());
    }
    let start = Instant::now();
    let unbreakable = ContactLaw::new(kn, ks, 1e9, 1e10, knp, 0.5)?;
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
    for &nb in &strengths {
        let law = ContactLaw::new(kn, ks, nb, 10.0 * nb, knp, 0.5)?;
        let rest = settle(&sample, &law, &spec)?;
        println!(
            "settled, n_b = {nb} N/mm (δ_0 = {:.3e} mm): {} of {bonds} bonds softening (κ > δ_0), \
             largest κ/δ_0 = {:.3}, {} broken, R = {:.1e}",
            law.softening_onset(),
            rest.softening,
            rest.peak_kappa / law.softening_onset(),
            rest.broken,
            rest.unbalanced
        );
    }
    if tests == "none" {
        return Ok(());
    }
    let compression = LabSpec {
        strain_per_step: env_number("RATE", 2e-7)?,
        max_strain: 0.03,
        ..spec.clone()
    };
    let tension = LabSpec {
        strain_per_step: env_number("TRATE", 2e-8)?,
        max_strain: 3e-3,
        ..spec.clone()
    };
    println!(
        "| n_b (N/mm) | s_b (N/mm) | test | strength (MPa) | ε_yy at peak | bonds broken at peak | \
         grips top/bottom at peak | Love/grips at peak | time |"
    );
    println!("|---|---|---|---|---|---|---|---|---|");
    let halve = std::env::var("HALVE").is_ok();
    for (k, &nb) in strengths.iter().enumerate() {
        let law = ContactLaw::new(kn, ks, nb, 10.0 * nb, knp, 0.5)?;
        let mut rates = vec![1.0];
        if halve && k + 1 == strengths.len() {
            rates.push(0.5);
        }
        for &f in &rates {
            for (name, base) in [("u", &compression), ("t", &tension)] {
                if !tests.contains(name) {
                    continue;
                }
                let s = LabSpec {
                    strain_per_step: f * base.strain_per_step,
                    record_every: (base.record_every as f64 / f) as usize,
                    ..base.clone()
                };
                let start = Instant::now();
                let c = if name == "u" {
                    uniaxial_compression(&sample, &law, &s)?
                } else {
                    direct_tension(&sample, &law, &s)?
                };
                let p = c.points[c.peak];
                println!(
                    "| {nb} | {} | {} at {:.1e}/step | {:.3}{} | {:.3e} | {} | {:.4} | {:.4} | {:.0} s |",
                    10.0 * nb,
                    if name == "u" { "UCS" } else { "σ_t" },
                    s.strain_per_step,
                    c.strength().abs(),
                    if c.past_peak { "" } else { " (no peak)" },
                    p.strain[1][1].abs(),
                    p.broken,
                    p.grip_stress[0] / p.grip_stress[1],
                    p.love_stress[1][1] / p.grip(),
                    start.elapsed().as_secs_f64()
                );
            }
        }
    }
    Ok(())
}
