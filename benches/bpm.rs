//! BPM kernel throughput: a bonded hexagonal block of 100 × 100 disks (10 000 particles,
//! about 30 000 contacts) with local damping, 1 and 2 threads, in particle-steps per second.
//! Prints a Markdown table on stdout.
//!
//! ```sh
//! cargo bench --bench bpm
//! ```

use fpz::bpm::contact::ContactLaw;
use fpz::bpm::integrator::{critical_time_step, Integrator, DEFAULT_DAMPING};
use fpz::bpm::lattice::hexagonal;
use fpz::bpm::neighbours::ContactList;
use fpz::bpm::particles::Particles;
use std::time::Instant;

fn run(steps: usize) -> (usize, f64) {
    let r = 0.075;
    let centres = hexagonal(100, 100, r);
    let n = centres.len();
    let mut p = Particles::new(centres, vec![r; n], 2.65e-9, 1.0).unwrap();
    let mut c = ContactList::new(&p, 0.1 * r);
    c.bond_within(&p, 1e-9 * r);
    let law = ContactLaw::new(1e4, 2.5e3, 0.069, 0.69, 50.0, 0.5).unwrap();
    let dt = 0.5 * critical_time_step(&p, &c, &law).unwrap();
    for q in 0..n {
        p.v[q] = [
            ((q * 7919) % 13) as f64 - 6.0,
            ((q * 104729) % 11) as f64 - 5.0,
        ];
    }
    let mut integrator = Integrator::new(dt, DEFAULT_DAMPING).unwrap();
    let start = Instant::now();
    for _ in 0..steps {
        integrator.step(&mut p, &mut c, &law).unwrap();
    }
    (n, start.elapsed().as_secs_f64())
}

fn main() {
    let steps = 1000;
    println!("| threads | particles | steps | time (s) | particle-steps/s |");
    println!("|---|---|---|---|---|");
    for threads in [1, 2] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        let (n, secs) = pool.install(|| run(steps));
        println!(
            "| {threads} | {n} | {steps} | {secs:.3} | {:.3e} |",
            (n * steps) as f64 / secs
        );
    }
}
