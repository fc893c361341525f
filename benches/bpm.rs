//! BPM speed, Markdown tables on stdout.
//!
//! * `kernel` (default): throughput of a bonded hexagonal block of 100 × 100 disks (10 000
//!   particles, about 30 000 contacts) with local damping, 1 and 2 threads, particle-steps/s.
//! * `cost`: the beam test's cost per step against N (packed beams of about 10 k, 40 k and
//!   160 k disks, radii 0.3–0.4 mm, the CN5-1 aspect, and one of the seed's 633 k), 2 threads,
//!   side by side with the kernel's bare step on the same beam (the loading's overhead is the
//!   ratio), and the peak resident memory of the beam test (VmHWM, reset per beam).
//! * `order`: the bare kernel on one thread on packed beams (about 40 k and 160 k disks), the
//!   disks in the fill's order (tile by tile, each tile in the cell's order) against the same
//!   disks in Morton order (`bpm::ordering`), alternately, 3 rounds: particle-steps per CPU
//!   second and the ratio (whether reordering the specimen would pay).
//! * `beam [RATE FAST_FACTOR]`: the scaled CN5-1 (160 × 62.46 mm, notch 3.44 × 2 mm, span
//!   146.8 mm, radii 0.3–0.4 mm, about 25 k disks) from genesis under CMOD control to the
//!   peak and to 20 % post-peak (the load below 80 % of the peak): wall-clock time of each
//!   part, steps, and the quasi-static evidence at the peak; a progress line every 10 000
//!   steps (the run may take long: run it in the background). FAST_FACTOR × RATE until the
//!   bonds have dissipated 10⁻³ of the external work, then RATE.
//!
//! ```sh
//! cargo bench --bench bpm [-- kernel | cost | order | beam [RATE FAST_FACTOR]]
//! ```

use fpz::bpm::beam_test::{BeamTest, BpmControl, LoadingSpec};
use fpz::bpm::contact::ContactLaw;
use fpz::bpm::genesis::{pack_cell, CellSpec, PackedCell};
use fpz::bpm::integrator::{critical_time_step, Integrator, DEFAULT_DAMPING};
use fpz::bpm::lattice::hexagonal;
use fpz::bpm::neighbours::ContactList;
use fpz::bpm::ordering::morton_order;
use fpz::bpm::particles::Particles;
use fpz::bpm::schedule::{RateSchedule, SwitchTrigger};
use fpz::bpm::specimen::{fill_beam, BeamSpec, Specimen};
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
    let args: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| a != "--bench")
        .collect();
    match args.first().map(String::as_str) {
        Some("cost") => cost(),
        Some("order") => order(),
        Some("beam") => {
            let rate = args.get(1).and_then(|a| a.parse().ok()).unwrap_or(5.0);
            let factor = args.get(2).and_then(|a| a.parse().ok()).unwrap_or(4.0);
            beam(rate, factor)
        }
        _ => kernel(),
    }
}

/// The 500-disk cell at 10 MPa (radii 0.3–0.4 mm) and its packing time (s).
fn cell() -> (PackedCell, f64) {
    let spec = CellSpec {
        count: 500,
        r_min: 0.3,
        r_max: 0.4,
        seed: 14,
        pressure: 10.0,
        tolerance: 0.05,
        density: 2.65e-9,
        max_steps: 2_000_000,
    };
    let law = ContactLaw::new(1e4, 2.5e3, 0.069, 0.69, 50.0, 0.0).unwrap();
    let start = Instant::now();
    let cell = pack_cell(&spec, &law).unwrap();
    (cell, start.elapsed().as_secs_f64())
}

fn specimen(cell: &PackedCell, length: f64, height: f64) -> Specimen {
    let spec = BeamSpec {
        length,
        height,
        notch_width: 2.0,
        notch_depth: 3.44,
        gap_tolerance: 1e-3 * 0.3,
        min_contacts: 2,
        density: 2.65e-9,
        thickness: 30.9,
    };
    fill_beam(cell, &spec).unwrap()
}

/// n_b = 5 N/mm, s_b = 50 N/mm, K_np = 500 MPa (K_n/K_np = 20), μ = 0.5.
fn beam_law() -> ContactLaw {
    ContactLaw::new(1e4, 2.5e3, 5.0, 50.0, 500.0, 0.5).unwrap()
}

fn loading(span: f64, height: f64, rate: f64, factor: f64, relax_tolerance: f64) -> LoadingSpec {
    LoadingSpec {
        span,
        height,
        notch_width: 2.0,
        notch_depth: 3.44,
        pin_radius: 5.0,
        support_radius: 5.0,
        body_stiffness: None,
        control: BpmControl::Cmod,
        rate,
        schedule: RateSchedule::fast(rate, factor, SwitchTrigger::Dissipation(1e-3)),
        time_step_factor: 0.5,
        damping: 0.7,
        mass_scale: 1.0,
        skin: 0.03,
        servo_transits: 20.0,
        relax_tolerance,
        relax_steps: 1_000_000,
    }
}

fn cost() {
    let (cell, _) = cell();
    println!(
        "| N | bonds | beam test (s/step) | kernel step (s/step) | particle-steps/s (beam test) | peak memory (MB) |"
    );
    println!("|---|---|---|---|---|---|");
    // The last beam has the seed's 633 000 disks (and its bonds per disk) at the scaled radii.
    for (length, height) in [(80.0, 60.0), (160.0, 120.0), (320.0, 240.0), (640.0, 480.0)] {
        let hwm_reset = reset_hwm();
        let beam = specimen(&cell, length, height);
        let (n, bonds) = (beam.report.particles, beam.report.bonds);
        let span = 0.9 * length;
        let mut test =
            BeamTest::new(beam, beam_law(), loading(span, height, 5.0, 1.0, 1.0)).unwrap();
        let steps = 300;
        test.advance(20).unwrap();
        let start = Instant::now();
        test.advance(steps).unwrap();
        let per_step = start.elapsed().as_secs_f64() / steps as f64;
        let memory = match (hwm_reset, status_kb("VmHWM:")) {
            (true, Some(kb)) => format!("{:.0}", kb / 1024.0),
            _ => "–".into(),
        };
        // The bare kernel from the same state (a freshly filled beam is not comparable: its
        // cut faces release the genesis prestress and the contact list rebuilds every step).
        let (mut particles, mut contacts) = (test.particles().clone(), test.contacts().clone());
        drop(test);
        let law = beam_law();
        let dt = 0.5 * critical_time_step(&particles, &contacts, &law).unwrap();
        let mut integrator = Integrator::new(dt, DEFAULT_DAMPING).unwrap();
        let start = Instant::now();
        for _ in 0..steps {
            integrator
                .step(&mut particles, &mut contacts, &law)
                .unwrap();
        }
        let kernel = start.elapsed().as_secs_f64() / steps as f64;
        println!(
            "| {n} | {bonds} | {per_step:.3e} | {kernel:.3e} | {:.3e} | {memory} |",
            n as f64 / per_step
        );
    }
}

fn order() {
    let (cell, _) = cell();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    println!(
        "| N | bonds | fill order (particle-steps/s) | Morton order (particle-steps/s) | ratio |"
    );
    println!("|---|---|---|---|---|");
    for (length, height) in [(160.0, 120.0), (320.0, 240.0)] {
        let beam = specimen(&cell, length, height);
        let tiled = beam.particles;
        let order = morton_order(&tiled.x, tiled.max_radius());
        let morton = Particles::new(
            order.iter().map(|&k| tiled.x[k]).collect(),
            order.iter().map(|&k| tiled.radius[k]).collect(),
            2.65e-9,
            tiled.thickness,
        )
        .unwrap();
        let (mut rates, mut bonds) = ([Vec::new(), Vec::new()], 0);
        for _ in 0..3 {
            for (rate, particles) in rates.iter_mut().zip([&tiled, &morton]) {
                let (b, r) = pool.install(|| bare_kernel_rate(particles, 200));
                bonds = b;
                rate.push(r);
            }
        }
        let [fill, z] = rates.map(|mut r| {
            r.sort_by(f64::total_cmp);
            r[1]
        });
        println!(
            "| {} | {bonds} | {fill:.3e} | {z:.3e} | {:.2} |",
            tiled.len(),
            z / fill
        );
    }
}

/// The bonds of `particles` (gap tolerance and skin of `specimen`, the beam law, every disk
/// started with a small velocity) and the bare kernel's particle-steps per CPU second of
/// `steps` steps after 20 untimed ones.
fn bare_kernel_rate(particles: &Particles, steps: usize) -> (usize, f64) {
    let mut p = particles.clone();
    let mut c = ContactList::new(&p, 0.03);
    let bonds = c.bond_within(&p, 1e-3 * 0.3);
    let law = beam_law();
    let dt = 0.5 * critical_time_step(&p, &c, &law).unwrap();
    for q in 0..p.len() {
        p.v[q] = [
            1e-3 * ((q * 7919) % 13) as f64,
            1e-3 * ((q * 104729) % 11) as f64,
        ];
    }
    let mut integrator = Integrator::new(dt, DEFAULT_DAMPING).unwrap();
    for _ in 0..20 {
        integrator.step(&mut p, &mut c, &law).unwrap();
    }
    let start = cpu_seconds();
    for _ in 0..steps {
        integrator.step(&mut p, &mut c, &law).unwrap();
    }
    (bonds, (p.len() * steps) as f64 / (cpu_seconds() - start))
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

/// A line of /proc/self/status in kB (Linux).
fn status_kb(key: &str) -> Option<f64> {
    let s = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = s.lines().find(|l| l.starts_with(key))?;
    line.split_whitespace().nth(1)?.parse().ok()
}

/// Resets VmHWM to the current resident size, so the next reading is the peak since (Linux).
fn reset_hwm() -> bool {
    std::fs::write("/proc/self/clear_refs", "5").is_ok()
}

fn beam(rate: f64, factor: f64) {
    let start = Instant::now();
    let (cell, t_cell) = cell();
    let specimen = specimen(&cell, 160.0, 62.46);
    let n = specimen.report.particles;
    let mut test = BeamTest::new(
        specimen,
        beam_law(),
        loading(146.8, 62.46, rate, factor, 1e-4),
    )
    .unwrap();
    let t_setup = start.elapsed().as_secs_f64();
    println!(
        "scaled CN5-1: {n} disks; cell {t_cell:.1} s; genesis + relaxation ({} steps) {t_setup:.1} s; Δt = {:.3e} s; CMOD rate {rate} mm/s (× {factor} until damage)",
        test.relax_steps(),
        test.time_step()
    );
    let mut peak = test.advance(1).unwrap();
    let mut t_peak = 0.0;
    loop {
        let s = test.advance(1000).unwrap();
        if s.load > peak.load {
            peak = s;
            t_peak = start.elapsed().as_secs_f64();
        }
        if s.step.is_multiple_of(10_000) {
            println!(
                "step {} t {:.1} s: CMOD {:.5} mm, load {:.1} N, reactions {:.1} N, imbalance {:.2e}, K/U {:.2e}, broken {:?}",
                s.step,
                start.elapsed().as_secs_f64(),
                s.cmod,
                s.load,
                s.reactions[0] + s.reactions[1],
                s.force_imbalance(),
                s.kinetic_ratio(),
                s.bonds_broken
            );
        }
        if s.load < 0.8 * peak.load && s.bonds_broken != [0, 0] {
            let total = start.elapsed().as_secs_f64();
            println!("| part | steps | wall-clock (s) |");
            println!("|---|---|---|");
            println!(
                "| genesis + relaxation | {} | {t_setup:.1} |",
                test.relax_steps()
            );
            println!("| to the peak ({:.1} N, CMOD {:.5} mm, imbalance {:.2e}, K/U {:.2e}) | {} | {t_peak:.1} |", peak.load, peak.cmod, peak.force_imbalance(), peak.kinetic_ratio(), peak.step);
            println!("| to 20 % post-peak | {} | {total:.1} |", s.step);
            return;
        }
    }
}

fn kernel() {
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
