//! The disks of a BPM, as a structure of arrays (f64).
//!
//! Per unit thickness: m = ρ π r² (t/mm), I = ½ m r² (t·mm, a uniform disk). The thickness B
//! (mm) converts to the whole specimen: mass B m, force B F, energy B W.

use crate::cohesive::positive;
use crate::error::{Error, Result};

/// Disk states. `v` and `omega` are the half-step velocities of the leapfrog scheme
/// (v at t − Δt/2 before a step, at t + Δt/2 after it).
#[derive(Clone, Debug, PartialEq)]
pub struct Particles {
    /// Centres x (mm).
    pub x: Vec<[f64; 2]>,
    /// Velocities v (mm/s).
    pub v: Vec<[f64; 2]>,
    /// Rotations θ (rad, counter-clockwise).
    pub theta: Vec<f64>,
    /// Angular velocities ω (rad/s).
    pub omega: Vec<f64>,
    /// Radii r (mm).
    pub radius: Vec<f64>,
    /// m = ρ π r² per unit thickness (t/mm).
    pub mass: Vec<f64>,
    /// I = ½ m r² per unit thickness (t·mm).
    pub inertia: Vec<f64>,
    /// Velocity components held at their current value (x, y, rotation): prescribed motion.
    pub fixed: Vec<[bool; 3]>,
    /// Out-of-plane thickness B (mm).
    pub thickness: f64,
}

impl Particles {
    /// Disks at rest at `centres` with `radii`, density ρ (t/mm³) and thickness B (mm).
    pub fn new(
        centres: Vec<[f64; 2]>,
        radii: Vec<f64>,
        density: f64,
        thickness: f64,
    ) -> Result<Self> {
        if centres.len() != radii.len() {
            return Err(Error::input(format!(
                "bpm particles: {} centres but {} radii",
                centres.len(),
                radii.len()
            )));
        }
        for (name, value) in [("density", density), ("thickness", thickness)] {
            positive(name, value).map_err(|e| Error::input(format!("bpm particles: {e}")))?;
        }
        if let Some(i) = radii.iter().position(|r| !(r.is_finite() && *r > 0.0)) {
            return Err(Error::input(format!(
                "bpm particles: particle {i} has radius {}, must be > 0",
                radii[i]
            )));
        }
        if let Some(i) = centres
            .iter()
            .position(|c| !c.iter().all(|v| v.is_finite()))
        {
            return Err(Error::input(format!(
                "bpm particles: particle {i} has a non-finite centre"
            )));
        }
        let n = radii.len();
        let mass: Vec<f64> = radii
            .iter()
            .map(|r| density * std::f64::consts::PI * r * r)
            .collect();
        let inertia = mass
            .iter()
            .zip(&radii)
            .map(|(m, r)| 0.5 * m * r * r)
            .collect();
        Ok(Particles {
            x: centres,
            v: vec![[0.0; 2]; n],
            theta: vec![0.0; n],
            omega: vec![0.0; n],
            radius: radii,
            mass,
            inertia,
            fixed: vec![[false; 3]; n],
            thickness,
        })
    }

    /// Number of disks.
    pub fn len(&self) -> usize {
        self.x.len()
    }

    /// Whether there are no disks.
    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }

    /// Largest radius (mm); 0 without disks.
    pub fn max_radius(&self) -> f64 {
        self.radius.iter().fold(0.0, |a, &r| a.max(r))
    }

    /// Kinetic energy per unit thickness (N·mm/mm) of the current velocities,
    /// ½ Σ (m |v|² + I ω²).
    pub fn kinetic_energy(&self) -> f64 {
        let translation: f64 = self
            .v
            .iter()
            .zip(&self.mass)
            .map(|(v, m)| m * (v[0] * v[0] + v[1] * v[1]))
            .sum();
        let rotation: f64 = self
            .omega
            .iter()
            .zip(&self.inertia)
            .map(|(w, i)| i * w * w)
            .sum();
        0.5 * (translation + rotation)
    }
}
