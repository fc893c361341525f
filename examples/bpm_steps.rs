//! Loading schedules of the three-point bending test and their cost in steps to the peak.
//!
//! ```sh
//! cargo run --release --example bpm_steps -- MODE LENGTH HEIGHT SPAN DAMPING [P1 P2 P3 P4]
//! ```
//! Radii 0.3–0.4 mm, the 500-disk cell at 10 MPa, n_b = 5 N/mm, K_np = 500 MPa (the beam of
//! docs/BPM.md "Halving the loading rate"). Modes:
//! - `ramp RATE FACTOR`: CMOD control at RATE mm/s (× FACTOR until damage begins), to 90 % of
//!   the peak after it.
//! - `adaptive RMIN RMAX LIMIT`: CMOD control, the rate halved (≥ RMIN) each 200 steps while
//!   |P − ΣR|/P > LIMIT and raised × 1.25 (≤ RMAX) while it is below LIMIT/4.
//! - `static DPIN TOL RATE`: pin control; the pin moves DPIN mm at RATE mm/s, is held until the
//!   unbalanced-force ratio ≤ TOL, the relaxed load is the point of the curve; to 90 % of the peak.
//! - `twostage FAST SLOW FRACTION PEAK`: CMOD control at FAST mm/s until the load exceeds
//!   FRACTION × PEAK (a known or estimated peak), then SLOW.
//! - `schedule FAST SLOW KIND VALUE [POST_RATE POST_FRACTION STOP]`: CMOD control with the
//!   loading's schedule (`fpz::bpm::schedule`): FAST mm/s until the trigger KIND (0: the
//!   load–CMOD tangent over τ below VALUE × the elastic one; 1: the bonds' dissipation above
//!   VALUE × W; 2: the load above VALUE N; 3: the bonds' share of the work over a window,
//!   ΔD/ΔW, above VALUE) fires, then SLOW; POST_RATE (> 0) once the load is
//!   below POST_FRACTION of the peak; to STOP (default 0.9) of the peak after it. Prints the
//!   switch, D/W and k/k₀ along the way, and the worst imbalance of the rows within 10 % of
//!   the peak after it (the run layer's check).
//! - `step RATE1 RATE2 STEPS`: pin control at RATE1 for STEPS steps, then RATE2 (0 holds):
//!   the imbalance and K/U after the change, in wave transits.
//!
//! Prints the peak, its step, its imbalance and the wall time.

use fpz::bpm::beam_test::{BeamState, BeamTest, BpmControl, LoadingSpec};
use fpz::bpm::contact::ContactLaw;
use fpz::bpm::genesis::{pack_cell, CellSpec};
use fpz::bpm::schedule::{FastStage, PostPeakStage, RateSchedule, SwitchTrigger};
use fpz::bpm::specimen::{fill_beam, BeamSpec};
use std::time::Instant;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let raw: Vec<String> = std::env::args().skip(1).collect();
    let mode = raw.first().cloned().unwrap_or_else(|| "ramp".into());
    let args: Vec<f64> = raw[1..]
        .iter()
        .map(|a| a.parse::<f64>())
        .collect::<Result<_, _>>()?;
    let arg = |k: usize, default: f64| args.get(k).copied().unwrap_or(default);
    let (length, height, span, damping) = (arg(0, 24.0), arg(1, 12.0), arg(2, 20.0), arg(3, 0.7));
    let p = |k: usize, d: f64| arg(4 + k, d);
    let cell = CellSpec {
        count: 500,
        r_min: 0.3,
        r_max: 0.4,
        seed: 14,
        pressure: 10.0,
        tolerance: 0.05,
        density: 2.65e-9,
        max_steps: 2_000_000,
    };
    let packed = pack_cell(&cell, &ContactLaw::new(1e4, 2.5e3, 0.069, 0.69, 50.0, 0.0)?)?;
    let beam = BeamSpec {
        length,
        height,
        notch_width: 2.0,
        notch_depth: 3.44,
        gap_tolerance: 1e-3 * 0.3,
        min_contacts: 2,
        density: 2.65e-9,
        thickness: 30.9,
    };
    let specimen = fill_beam(&packed, &beam)?;
    let n = specimen.report.particles;
    let law = ContactLaw::new(1e4, 2.5e3, 5.0, 50.0, 500.0, 0.5)?;
    let control = if ["ramp", "adaptive", "twostage", "schedule"].contains(&mode.as_str()) {
        BpmControl::Cmod
    } else {
        BpmControl::PinVelocity
    };
    let (rate, factor) = match mode.as_str() {
        "ramp" => (p(0, 5.0), p(1, 1.0)),
        "adaptive" => (p(1, 20.0), 1.0),
        "twostage" => (p(0, 40.0), 1.0),
        "static" => (p(2, 1.0), 1.0),
        "schedule" => (p(1, 5.0), 1.0),
        _ => (p(0, 1.0), 1.0),
    };
    let spec = LoadingSpec {
        span,
        height,
        notch_width: 2.0,
        notch_depth: 3.44,
        pin_radius: 2.0,
        support_radius: 2.0,
        body_stiffness: None,
        control,
        rate,
        schedule: if mode == "schedule" {
            RateSchedule {
                fast: Some(FastStage {
                    rate: p(0, 40.0),
                    trigger: match p(2, 0.0) as u32 {
                        0 => SwitchTrigger::Tangent(p(3, 0.5)),
                        1 => SwitchTrigger::Dissipation(p(3, 0.01)),
                        3 => SwitchTrigger::DissipationShare(p(3, 0.3)),
                        _ => SwitchTrigger::Load(p(3, 500.0)),
                    },
                }),
                post_peak: (p(4, 0.0) > 0.0).then_some(PostPeakStage {
                    rate: p(4, 0.0),
                    fraction: p(5, 0.9),
                }),
            }
        } else {
            RateSchedule::fast(rate, factor, SwitchTrigger::Dissipation(1e-3))
        },
        time_step_factor: 0.5,
        damping,
        mass_scale: 1.0,
        skin: 0.03,
        servo_transits: 20.0,
        relax_tolerance: 1e-4,
        relax_steps: 200_000,
    };
    let mut test = BeamTest::new(specimen, law, spec)?;
    let transit = test.servo_time() / 20.0 / test.time_step();
    let mut history: Vec<(u64, f64, f64, f64)> = Vec::new();
    println!(
        "{n} particles; relaxed in {} steps; one transit = {transit:.0} steps",
        test.relax_steps()
    );
    let start = Instant::now();
    let mut peak = BeamState::default();
    let mut worst_near_peak = 0.0f64;
    let stop = if mode == "schedule" { p(6, 0.9) } else { 0.9 };
    let mut track = |s: &BeamState, peak: &mut BeamState| {
        if s.load > peak.load {
            *peak = *s;
        }
        history.push((s.step, s.load, s.force_imbalance(), s.cmod));
        let broken = s.bonds_broken[0] + s.bonds_broken[1];
        broken > 0 && s.load < stop * peak.load
    };
    match mode.as_str() {
        "schedule" => {
            let mut switched = false;
            loop {
                let s = test.advance(200)?;
                let st = test.schedule_state();
                if !switched && st.switched[0].is_some() {
                    switched = true;
                    println!(
                        "SWITCH at step {} ({:.1} transits): load {:.2} N, CMOD {:.5e} mm, D/W {:.4}, k/k0 {:.3}, dD/dW {:.3}",
                        s.step,
                        s.step as f64 / transit,
                        s.load,
                        s.cmod,
                        s.dissipated_softening / s.external_work,
                        st.last_tangent / st.elastic_tangent.unwrap_or(f64::NAN),
                        st.last_share
                    );
                }
                if s.step % 2000 == 0 {
                    println!(
                        "{},{:.5e},{:.2},{:.3e},{:.2},{:.4},{:.3},{:.3},{}",
                        s.step,
                        s.cmod,
                        s.load,
                        s.force_imbalance(),
                        test.rate(),
                        s.dissipated_softening / s.external_work,
                        st.last_tangent / st.elastic_tangent.unwrap_or(f64::NAN),
                        st.last_share,
                        s.bonds_broken[0] + s.bonds_broken[1]
                    );
                }
                if track(&s, &mut peak) || s.step > 3_000_000 {
                    break;
                }
            }
            let st = test.schedule_state();
            println!(
                "post-peak switch at step {:?}; end at step {} load {:.2} N ({:.3} of the peak)",
                st.switched[1],
                test.state().step,
                test.state().load,
                test.state().load / peak.load
            );
        }
        "ramp" | "adaptive" | "twostage" => {
            let (rmin, rmax, limit) = (p(0, 0.5), p(1, 20.0), p(2, 5e-3));
            let mut r = rmax;
            loop {
                let s = test.advance(200)?;
                if mode == "twostage" && s.load > p(2, 0.7) * p(3, 630.0) {
                    r = p(1, 5.0);
                    test.set_rate(r)?;
                }
                if mode == "adaptive" && s.load > 0.0 {
                    let imb = s.force_imbalance();
                    if imb > limit {
                        r = (0.5 * r).max(rmin);
                    } else if imb < 0.25 * limit {
                        r = (1.25 * r).min(rmax);
                    }
                    test.set_rate(r)?;
                }
                if s.step % 5000 == 0 {
                    println!(
                        "{},{:.5e},{:.2},{:.3e},{:.2}",
                        s.step,
                        s.cmod,
                        s.load,
                        s.force_imbalance(),
                        r
                    );
                }
                if track(&s, &mut peak) || s.step > 3_000_000 {
                    break;
                }
            }
        }
        "static" => {
            let (dpin, tol, v) = (p(0, 2e-4), p(1, 1e-3), p(2, 1.0));
            let move_steps = (dpin / (v * test.time_step())).ceil() as usize;
            let mut relaxed_peak = BeamState::default();
            loop {
                test.set_rate(v)?;
                test.advance(move_steps)?;
                test.set_rate(0.0)?;
                let mut s;
                let mut held = 0;
                loop {
                    s = test.advance(50)?;
                    held += 50;
                    if s.unbalanced_force_ratio <= tol || held >= 200_000 {
                        break;
                    }
                }
                println!(
                    "{},{:.5e},{:.5e},{:.2},{:.3e},{held}",
                    s.step,
                    s.pin_displacement,
                    s.cmod,
                    s.load,
                    s.force_imbalance()
                );
                let stop = track(&s, &mut relaxed_peak);
                peak = relaxed_peak;
                if stop || s.step > 3_000_000 {
                    break;
                }
            }
        }
        _ => {
            let (r2, steps) = (p(1, 0.0), p(2, 20_000.0) as usize);
            let s0 = test.advance(steps)?;
            println!(
                "before change: load {:.3}, imbalance {:.3e}, K/U {:.3e}",
                s0.load,
                s0.force_imbalance(),
                s0.kinetic_ratio()
            );
            test.set_rate(r2)?;
            let every = (transit / 2.0).ceil() as usize;
            println!("transits,load,r_sum,imbalance,ke_ratio,unbalanced");
            for _ in 0..200 {
                let s = test.advance(every)?;
                println!(
                    "{:.2},{:.3},{:.3},{:.3e},{:.3e},{:.3e}",
                    (s.step - s0.step) as f64 / transit,
                    s.load,
                    s.reactions[0] + s.reactions[1],
                    s.force_imbalance(),
                    s.kinetic_ratio(),
                    s.unbalanced_force_ratio
                );
            }
            peak = *test.state();
        }
    }
    let mut worst_post_peak = 0.0f64;
    let mut worst_below = 0.0f64;
    let mut passed = [None; 3];
    for (step, load, imb, cmod) in &history {
        if *step > peak.step {
            for (k, f) in [0.8, 0.5, 0.3].iter().enumerate() {
                if passed[k].is_none() && *load < f * peak.load {
                    passed[k] = Some((*step, *cmod));
                }
            }
            if *load < 0.9 * peak.load {
                worst_below = worst_below.max(*imb);
            }
        }
        if *load > 0.95 * peak.load {
            worst_near_peak = worst_near_peak.max(*imb);
        }
        if *step > peak.step && *load >= 0.9 * peak.load {
            worst_post_peak = worst_post_peak.max(*imb);
        }
    }
    println!(
        "worst imbalance after the peak within 10 % of it: {worst_post_peak:.2e}, below: {worst_below:.2e}; steps to the end {}; (step, CMOD) past 0.8, 0.5, 0.3 of the peak: {passed:?}",
        test.state().step
    );
    println!(
        "RESULT mode {mode} args {:?}: peak {:.3} N at step {} ({:.1} transits), CMOD {:.5} mm, imbalance {:.2e} (worst within 5 % of the peak {:.2e}); {:.1} s",
        &args,
        peak.load,
        peak.step,
        peak.step as f64 / transit,
        peak.cmod,
        peak.force_imbalance(),
        worst_near_peak,
        start.elapsed().as_secs_f64()
    );
    Ok(())
}
