//! The small bonded beam of the beam-test and static-step tests: a 300-disk cell (radii
//! 0.3–0.4 mm, p = 10 MPa, seed 14) filled into a 24 × 12 mm beam with a 2 × 3.44 mm notch
//! (about 500 disks), span 20 mm, pin and supports of radius 2 mm, K_n = 1e4 MPa,
//! K_s = 2.5e3 MPa, K_np = 50 MPa, μ = 0.5, α = 0.7, Δt = 0.5 Δt_crit; the static step's test
//! settings.

use fpz::bpm::beam_test::{BpmControl, LoadingSpec};
use fpz::bpm::contact::ContactLaw;
use fpz::bpm::genesis::{pack_cell, CellSpec, PackedCell};
use fpz::bpm::schedule::RateSchedule;
use fpz::bpm::specimen::{fill_beam, BeamSpec, Specimen};
use fpz::bpm::static_step::StaticSettings;
use std::sync::OnceLock;

pub const THICKNESS: f64 = 30.9;

pub fn cell() -> &'static PackedCell {
    static CELL: OnceLock<PackedCell> = OnceLock::new();
    CELL.get_or_init(|| {
        let spec = CellSpec {
            count: 300,
            r_min: 0.3,
            r_max: 0.4,
            seed: 14,
            pressure: 10.0,
            tolerance: 0.05,
            density: 2.65e-9,
            max_steps: 1_000_000,
        };
        let law = ContactLaw::new(1e4, 2.5e3, 0.069, 0.69, 50.0, 0.0).unwrap();
        pack_cell(&spec, &law).unwrap()
    })
}

pub fn specimen() -> Specimen {
    let spec = BeamSpec {
        length: 24.0,
        height: 12.0,
        notch_width: 2.0,
        notch_depth: 3.44,
        gap_tolerance: 1e-3 * 0.3,
        min_contacts: 2,
        density: 2.65e-9,
        thickness: THICKNESS,
    };
    fill_beam(cell(), &spec).unwrap()
}

/// The static step's settings of the tests: increments of `step` (mm), halved down to
/// step/64, 40 Newton iterations, the tolerance 1e-8, 5 breaks per increment.
pub fn static_settings(step: f64) -> StaticSettings {
    StaticSettings {
        step,
        min_step: step / 64.0,
        max_iterations: 40,
        tolerance: 1e-8,
        max_breaks: 5,
        linear_solver: Default::default(),
        body_contact: Default::default(),
    }
}

/// The law with normal bond strength n_b (N/mm), s_b = 10 n_b.
pub fn law(nb: f64) -> ContactLaw {
    ContactLaw::new(1e4, 2.5e3, nb, 10.0 * nb, 50.0, 0.5).unwrap()
}

pub fn loading(control: BpmControl, rate: f64) -> LoadingSpec {
    LoadingSpec {
        span: 20.0,
        height: 12.0,
        notch_width: 2.0,
        notch_depth: 3.44,
        pin_radius: 2.0,
        support_radius: 2.0,
        body_stiffness: None,
        control,
        rate,
        schedule: RateSchedule::default(),
        time_step_factor: 0.5,
        damping: 0.7,
        mass_scale: 1.0,
        skin: 0.03,
        servo_transits: 20.0,
        relax_tolerance: 1e-4,
        relax_steps: 100_000,
    }
}
