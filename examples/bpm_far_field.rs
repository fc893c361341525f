//! The far field of a packed beam condensed onto its layer next to the band
//! (`fpz::bpm::far_field`), measured on the lattice of a particle run's checkpoint — the
//! seed's beam after genesis, say (docs/BPM.md, "The route to the seed's beam in 2 hours").
//!
//! ```sh
//! cargo run --release --example bpm_far_field -- OUT BAND_MM PIECES [THREADS]
//! ```
//! The band: the disks with |x − x_pin| ≤ BAND_MM, and the bodies. K: the static step's
//! symmetric tangent at the checkpoint's state, all contacts in it (so the layer's diagonal
//! keeps its band contacts: a measurement of the cost, not the static step's assembly). Each
//! side in PIECES pieces by x, swept from the beam's end. Prints the sizes, the times of the
//! condensation and of one recovery per side, and the peak memory from K built.

#[path = "common/far_field_side.rs"]
mod far_field_side;
#[path = "common/memory.rs"]
mod memory;
use fpz::bpm::far_field::beam_side;
use std::path::Path;
use std::time::Instant;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let usage = "usage: bpm_far_field OUT BAND_MM PIECES [THREADS]";
    let (out, band, pieces) = match &args[..] {
        [o, b, p, ..] => (o.as_str(), b.parse::<f64>()?, p.parse::<usize>()?),
        _ => return Err(usage.into()),
    };
    let threads = args.get(3).map_or(Ok(1), |t| t.parse::<usize>())?;
    let t = Instant::now();
    let test = fpz::run::particles::checkpointed_test(Path::new(out))?;
    let (lattice, evaluation) = test.tangent_at_rest();
    let k = lattice.matrix(&evaluation.values);
    println!(
        "{} disks, {} contacts, {} unknowns; K built in {:.1} s",
        test.particles().len(),
        test.contacts().pairs.len(),
        lattice.n,
        t.elapsed().as_secs_f64()
    );
    let x = lattice.equation_x(test.particles(), test.bodies()[2].centre[0]);
    let held = memory::status_kb("VmRSS");
    memory::reset_peak();
    far_field_side::measure_sides(k, threads, |left| beam_side(k, &x, band, left, pieces))?;
    memory::print_peak(held, "condensing and recovering");
    Ok(())
}
