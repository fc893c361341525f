//! The CMOD servo: the pin velocity that makes the CMOD follow a commanded ramp.
//!
//! Target CMOD c*(t) = ∫ ċ* dt (the commanded rate, integrated by the caller step by step);
//! error e = c* − c (mm). The pin's downward velocity is a proportional–integral law
//!
//! ```text
//! v_pin = (2 e + (1/τ) ∫ e dt) / (g τ),
//! ```
//!
//! with τ the servo's time constant (s) and g = dc/dδ_pin the CMOD gained per mm of pin
//! travel, measured by the caller (the ratio over the servo's open-loop start). For a
//! quasi-static plant c = g δ_pin the closed loop is ë + (2/τ) ė + e/τ² = c̈* (critically
//! damped, time constant τ): a ramp c* = ċ* t is followed with no steady error, the CMOD rate
//! converges to ċ* within a few τ. Past the peak the crack opens more per mm of pin travel
//! (g grows), the loop gets faster and stays overdamped; a snap-back in the pin's travel
//! (g < 0) is not expected under CMOD control and would show as a diverging error. τ must be
//! long against the beam's lowest bending period (the plant is quasi-static only on that scale).
//! |v_pin| is capped at `max_speed`, and the error is not integrated while the cap binds.

/// The servo's state.
#[derive(Clone, Debug, PartialEq)]
pub struct CmodServo {
    /// τ (s).
    pub time_constant: f64,
    /// g = dc/dδ_pin (–).
    pub gain: f64,
    /// Largest |v_pin| (mm/s).
    pub max_speed: f64,
    /// ∫ e dt (mm·s).
    pub integral: f64,
}

impl CmodServo {
    /// A servo with τ, g and the speed cap; no error integrated yet.
    pub fn new(time_constant: f64, gain: f64, max_speed: f64) -> Self {
        CmodServo {
            time_constant,
            gain,
            max_speed,
            integral: 0.0,
        }
    }

    /// The pin velocity (mm/s, downward positive) for the error e (mm) over the next Δt (s).
    /// While the speed is capped the error is not integrated (anti-windup: a pin that has lost
    /// contact, or a cap that binds, would otherwise build up an integral that overshoots).
    pub fn pin_velocity(&mut self, error: f64, dt: f64) -> f64 {
        let tau = self.time_constant;
        let integral = self.integral + error * dt;
        let v = (2.0 * error + integral / tau) / (self.gain * tau);
        if v.abs() <= self.max_speed {
            self.integral = integral;
            return v;
        }
        v.clamp(-self.max_speed, self.max_speed)
    }
}
