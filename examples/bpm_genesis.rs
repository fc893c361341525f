//! Genesis timing: pack a cell, fill a beam with it, report counts and wall-clock times.
//!
//! ```sh
//! cargo run --release --example bpm_genesis -- CELL_DISKS LENGTH HEIGHT [R_MIN R_MAX PRESSURE]
//! ```
//! Defaults: 2000 disks, the scaled CN5-1 outline 160 × 62.46 mm with radii 0.3–0.4 mm; the
//! notch 2 × 3.44 mm; p = 0.92 MPa (default), K_n = 1e4 MPa, K_s = 2.5e3 MPa, μ = 0 during genesis.

use fpz::bpm::contact::ContactLaw;
use fpz::bpm::genesis::{pack_cell, CellSpec};
use fpz::bpm::specimen::{fill_beam, BeamSpec};
use std::time::Instant;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<f64> = std::env::args()
        .skip(1)
        .map(|a| a.parse::<f64>())
        .collect::<Result<_, _>>()?;
    let arg = |k: usize, default: f64| args.get(k).copied().unwrap_or(default);
    let (r_min, r_max) = (arg(3, 0.3), arg(4, 0.4));
    let cell = CellSpec {
        count: arg(0, 2000.0) as usize,
        r_min,
        r_max,
        seed: 1,
        pressure: arg(5, 0.92),
        tolerance: 0.02,
        density: 2.65e-9,
        max_steps: 2_000_000,
    };
    let law = ContactLaw::new(1e4, 2.5e3, 0.069, 0.69, 50.0, 0.0)?;
    let start = Instant::now();
    let packed = pack_cell(&cell, &law)?;
    let t_cell = start.elapsed().as_secs_f64();
    let beam = BeamSpec {
        length: arg(1, 160.0),
        height: arg(2, 62.46),
        notch_width: 2.0,
        notch_depth: 3.44,
        gap_tolerance: 1e-3 * r_min,
        min_contacts: 2,
        density: 2.65e-9,
        thickness: 1.0,
    };
    let start = Instant::now();
    let specimen = fill_beam(&packed, &beam)?;
    let t_fill = start.elapsed().as_secs_f64();
    let r = specimen.report;
    println!(
        "cell: {} disks, {:.3} × {:.3} mm, p = {:.4} MPa (walls {:.4}, unbalanced-force ratio \
         {:.1e}), porosity {:.4}, {} steps, {t_cell:.2} s",
        cell.count,
        packed.size[0],
        packed.size[1],
        packed.pressure,
        packed.wall_pressure,
        packed.unbalanced,
        packed.porosity(),
        packed.steps
    );
    println!(
        "beam: {} particles, {} touching, {} bonds, {} floaters in {} passes, porosity {:.4}, Z = {:.3}, fill {t_fill:.2} s, total {:.2} s",
        r.particles, r.touching, r.bonds, r.floaters, r.passes, r.porosity, r.coordination, t_cell + t_fill
    );
    Ok(())
}
