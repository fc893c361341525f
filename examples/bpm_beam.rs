//! A three-point bending test of a packed particle beam: genesis, relaxation, loading to a
//! fraction of the peak after it; prints the states and the quasi-static evidence.
//!
//! ```sh
//! cargo run --release --example bpm_beam -- LENGTH HEIGHT SPAN CONTROL RATE [FAST_FACTOR
//!     MASS_SCALE CELL N_B POST_PEAK_FRACTION PRINT_EVERY MAX_STEPS MIN_CONTACTS K_NP]
//! ```
//! CONTROL: 0 pin velocity, 1 CMOD; RATE in mm/s (FAST_FACTOR × RATE until the bonds have
//! dissipated 10⁻³ of the external work). Radii 0.3–0.4 mm, a 500-disk cell at
//! p = 10 MPa, K_n = 1e4 MPa, K_s = 2.5e3 MPa, s_b = 10 n_b, K_np = 50 MPa, μ = 0.5, notch
//! 2 × 3.44 mm, B = 30.9 mm.

use fpz::bpm::beam_test::{BeamTest, BpmControl, LoadingSpec};
use fpz::bpm::contact::ContactLaw;
use fpz::bpm::genesis::{pack_cell, CellSpec};
use fpz::bpm::schedule::{RateSchedule, SwitchTrigger};
use fpz::bpm::specimen::{fill_beam, BeamSpec};
use std::time::Instant;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<f64> = std::env::args()
        .skip(1)
        .map(|a| a.parse::<f64>())
        .collect::<Result<_, _>>()?;
    let arg = |k: usize, default: f64| args.get(k).copied().unwrap_or(default);
    let (length, height, span) = (arg(0, 48.0), arg(1, 24.0), arg(2, 44.0));
    let control = if arg(3, 1.0) == 0.0 {
        BpmControl::PinVelocity
    } else {
        BpmControl::Cmod
    };
    let nb = arg(8, 0.5);
    let start = Instant::now();
    let cell = CellSpec {
        count: arg(7, 500.0) as usize,
        r_min: 0.3,
        r_max: 0.4,
        seed: 14,
        pressure: 10.0,
        tolerance: 0.05,
        density: 2.65e-9,
        max_steps: 2_000_000,
    };
    let packing_law = ContactLaw::new(1e4, 2.5e3, 0.069, 0.69, 50.0, 0.0)?;
    let packed = pack_cell(&cell, &packing_law)?;
    let beam = BeamSpec {
        length,
        height,
        notch_width: 2.0,
        notch_depth: 3.44,
        gap_tolerance: 1e-3 * 0.3,
        min_contacts: arg(12, 2.0) as usize,
        density: 2.65e-9,
        thickness: 30.9,
    };
    let specimen = fill_beam(&packed, &beam)?;
    let t_genesis = start.elapsed().as_secs_f64();
    println!(
        "genesis: {} particles, {} bonds, {t_genesis:.2} s",
        specimen.report.particles, specimen.report.bonds
    );
    if std::env::var("BPM_DEBUG").is_ok() {
        let p = &specimen.particles;
        for (k, x) in p.x.iter().enumerate() {
            if (x[0].abs() - 1.0).abs() < 2.0 && x[1] < 2.0 {
                println!("{k}: {:?} r {}", x, p.radius[k]);
            }
        }
    }
    let law = ContactLaw::new(1e4, 2.5e3, nb, 10.0 * nb, arg(13, 50.0), 0.5)?;
    let spec = LoadingSpec {
        span,
        height,
        notch_width: 2.0,
        notch_depth: 3.44,
        pin_radius: 2.0,
        support_radius: 2.0,
        body_stiffness: None,
        control,
        rate: arg(4, 1.0),
        schedule: RateSchedule::fast(arg(4, 1.0), arg(5, 1.0), SwitchTrigger::Dissipation(1e-3)),
        time_step_factor: 0.5,
        damping: 0.7,
        mass_scale: arg(6, 1.0),
        skin: 0.03,
        servo_transits: 20.0,
        relax_tolerance: 1e-4,
        relax_steps: 200_000,
    };
    let start = Instant::now();
    let mut test = BeamTest::new(specimen, law, spec)?;
    println!(
        "relaxed in {} steps, {:.2} s; Δt = {:.3e} s, τ = {:.3e} s",
        test.relax_steps(),
        start.elapsed().as_secs_f64(),
        test.time_step(),
        test.servo_time()
    );
    println!(
        "gauge groups: mouths {:?}, neutral axis {:?}",
        test.gauges().mouths,
        test.gauges().neutral_axis
    );
    let every = arg(10, 1000.0) as usize;
    let max_steps = arg(11, 1e6) as u64;
    let post = arg(9, 0.8);
    let mut peak = 0.0f64;
    let mut peak_state = None;
    println!("step,time,pin,cmod,defl,load,r_sum,imbalance,ke_ratio,energy_err_rel,broken_t,broken_s,softening,unbalanced");
    loop {
        let s = test.advance(every)?;
        if std::env::var("BPM_DEBUG").is_ok() {
            let (x, r) = (&test.particles().x, test.reference_positions());
            let n = x.len() as f64;
            let mean = [
                x.iter().zip(r).map(|(a, b)| a[0] - b[0]).sum::<f64>() / n,
                x.iter().zip(r).map(|(a, b)| a[1] - b[1]).sum::<f64>() / n,
            ];
            println!("mean displacement {mean:?}");
            for b in test.bodies() {
                let a = b.action(test.particles());
                for (q, _) in &a.forces {
                    println!(
                        "  particle {q} u = {:?} theta {}",
                        [x[*q][0] - r[*q][0], x[*q][1] - r[*q][1]],
                        test.particles().theta[*q]
                    );
                }
                println!(
                    "body at {:?}: {} candidates, forces {:?}",
                    b.centre,
                    b.candidates().len(),
                    a.forces
                );
            }
        }
        if s.load > peak {
            peak = s.load;
            peak_state = Some(s);
        }
        println!(
            "{},{:.4e},{:.5e},{:.5e},{:.5e},{:.2},{:.2},{:.3e},{:.3e},{:.3e},{},{},{},{:.2e}",
            s.step,
            s.time,
            s.pin_displacement,
            s.cmod,
            s.deflection,
            s.load,
            s.reactions[0] + s.reactions[1],
            s.force_imbalance(),
            s.kinetic_ratio(),
            s.energy_error() / s.external_work,
            s.bonds_broken[0],
            s.bonds_broken[1],
            s.bonds_softening,
            s.unbalanced_force_ratio
        );
        if (peak > 0.0 && s.load < post * peak && s.bonds_broken[0] + s.bonds_broken[1] > 0)
            || s.step >= max_steps
        {
            break;
        }
    }
    let p = peak_state.unwrap_or_default();
    println!(
        "peak {:.3} N at CMOD {:.5} mm, pin {:.5} mm, step {}; imbalance {:.3e}, K/U {:.3e}; {:.2} s",
        p.load,
        p.cmod,
        p.pin_displacement,
        p.step,
        p.force_imbalance(),
        p.kinetic_ratio(),
        start.elapsed().as_secs_f64()
    );
    Ok(())
}
