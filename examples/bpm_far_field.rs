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
use fpz::bpm::static_lattice::{BodyDof, Matrix, StaticLattice, TestParts, FIXED};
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
    let (particles, contacts, bodies) = (test.particles(), test.contacts(), test.bodies());
    let dofs = [
        [BodyDof::Seated, BodyDof::Held],
        [BodyDof::Seated, BodyDof::Held],
        [BodyDof::Seated, BodyDof::Free],
    ];
    let lattice = StaticLattice::new(particles, contacts, bodies, dofs, &[]);
    let frame = lattice.frame(particles, contacts, bodies);
    let parts = TestParts {
        particles,
        contacts,
        law: test.law(),
        bodies,
    };
    let zero = vec![0.0; lattice.n];
    let evaluation = lattice.evaluate(&frame, &parts, &zero, Matrix::SymmetricTangent);
    let k = lattice.matrix(&evaluation.values);
    println!(
        "{} disks, {} contacts, {} unknowns; K built in {:.1} s",
        particles.len(),
        contacts.pairs.len(),
        lattice.n,
        t.elapsed().as_secs_f64()
    );
    let mut disk_of = vec![usize::MAX; lattice.n];
    for (i, &e) in lattice.eq.iter().enumerate() {
        if e != FIXED {
            disk_of[e] = i / 3;
        }
    }
    let x_pin = bodies[2].centre[0];
    // x − x_pin of each equation's disk (NaN for the bodies').
    let x_of = |e: usize| match disk_of[e] {
        usize::MAX => f64::NAN,
        d => particles.x[d][0] - x_pin,
    };
    let held = memory::status_kb("VmRSS");
    memory::reset_peak();
    let (cp, ri) = (k.symbolic().col_ptr(), k.symbolic().row_idx());
    for left in [true, false] {
        let in_side: Vec<bool> = (0..lattice.n)
            .map(|e| {
                let x = x_of(e);
                x.abs() > band && (x < 0.0) == left
            })
            .collect();
        // Pieces by the distance from the beam's end to the band.
        let far_end = (0..lattice.n)
            .filter(|&e| in_side[e])
            .map(|e| x_of(e).abs())
            .fold(0.0, f64::max);
        let piece: Vec<Option<usize>> = (0..lattice.n)
            .map(|e| {
                in_side[e].then(|| {
                    let from_end = (far_end - x_of(e).abs()) / (far_end - band);
                    ((from_end * pieces as f64) as usize).min(pieces - 1)
                })
            })
            .collect();
        let layer: Vec<usize> = (0..lattice.n)
            .filter(|&e| in_side[e] && ri[cp[e]..cp[e + 1]].iter().any(|&r| !in_side[r]))
            .collect();
        far_field_side::measure(
            k,
            &piece,
            &layer,
            threads,
            if left { "left" } else { "right" },
        )?;
    }
    memory::print_peak(held, "condensing and recovering");
    Ok(())
}
