//! The fpz side of the throughput comparison with YADE (`validation/bpm-yade/`): a bonded
//! hexagonal block of `columns` × `rows` equal disks (6 bonds per interior disk, 3 per disk),
//! unbreakable bonds, local damping α = 0.7, every disk started with the velocity
//! ((7919 q mod 13) − 6, (104729 q mod 11) − 5) mm/s (the same in
//! `validation/bpm-yade/yade_throughput.py`); `steps` timed steps after 50 untimed ones,
//! repeated `repeats` times, on a rayon pool of `threads` threads. JSON on stdout: the wall
//! time and the process CPU time (all threads) of each repetition — on a shared machine the CPU
//! time of a 1-thread run is the cost of the work, the wall time also counts the waits — and
//! `state`, a 64-bit FNV-1a hash of the bits of the final x, v and ω: two builds (or thread
//! counts) that compute the same thing print the same hash.
//!
//! ```sh
//! cargo run --release --example bpm_yade_throughput -- COLUMNS ROWS STEPS REPEATS THREADS
//! ```

use fpz::bpm::contact::ContactLaw;
use fpz::bpm::integrator::{critical_time_step, Integrator, DEFAULT_DAMPING};
use fpz::bpm::lattice::hexagonal;
use fpz::bpm::neighbours::ContactList;
use fpz::bpm::particles::Particles;
use serde_json::json;
use std::time::Instant;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<usize> = std::env::args()
        .skip(1)
        .map(|a| a.parse::<usize>())
        .collect::<Result<_, _>>()?;
    let [columns, rows, steps, repeats, threads] = args[..] else {
        return Err("usage: bpm_yade_throughput COLUMNS ROWS STEPS REPEATS THREADS".into());
    };
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()?;
    let r = 0.075;
    let centres = hexagonal(columns, rows, r);
    let n = centres.len();
    let mut p = Particles::new(centres, vec![r; n], 2.65e-9, 1.0)?;
    let mut c = ContactList::new(&p, 0.1 * r);
    let bonds = c.bond_within(&p, 1e-9 * r);
    let law = ContactLaw::new(1e4, 2.5e3, 1e9, 1e9, 1e12, 0.5)?;
    let dt = 0.5 * critical_time_step(&p, &c, &law)?;
    for q in 0..n {
        p.v[q] = [
            ((q * 7919) % 13) as f64 - 6.0,
            ((q * 104729) % 11) as f64 - 5.0,
        ];
    }
    let mut integrator = Integrator::new(dt, DEFAULT_DAMPING)?;
    let seconds = pool.install(|| -> fpz::error::Result<Vec<[f64; 2]>> {
        for _ in 0..50 {
            integrator.step(&mut p, &mut c, &law)?;
        }
        (0..repeats)
            .map(|_| {
                let (start, cpu) = (Instant::now(), cpu_seconds());
                for _ in 0..steps {
                    integrator.step(&mut p, &mut c, &law)?;
                }
                Ok([start.elapsed().as_secs_f64(), cpu_seconds() - cpu])
            })
            .collect()
    })?;
    let out = json!({
        "code": "fpz",
        "threads": threads,
        "particles": n,
        "bonds": bonds,
        "contacts": c.pairs.len(),
        "steps": steps,
        "dt": dt,
        "seconds": seconds.iter().map(|s| s[0]).collect::<Vec<_>>(),
        "cpu_seconds": seconds.iter().map(|s| s[1]).collect::<Vec<_>>(),
        "state": format!("{:016x}", state_hash(&p)),
    });
    println!("{out}");
    Ok(())
}

/// FNV-1a (64 bit) over the bytes of the bits of every x, v and ω, in particle order.
fn state_hash(p: &Particles) -> u64 {
    let values = p.x.iter().chain(&p.v).flatten().chain(&p.omega);
    values
        .flat_map(|v| v.to_bits().to_le_bytes())
        .fold(0xcbf2_9ce4_8422_2325, |h, b| {
            (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3)
        })
}

/// CPU time of this process, all threads (s).
fn cpu_seconds() -> f64 {
    let mut t = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: `t` is a valid timespec for clock_gettime to fill.
    unsafe { libc::clock_gettime(libc::CLOCK_PROCESS_CPUTIME_ID, &mut t) };
    t.tv_sec as f64 + 1e-9 * t.tv_nsec as f64
}
