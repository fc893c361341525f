//! Genesis, part 1: a packed cell of disks at a target isotropic pressure.
//!
//! # Method (radius expansion in a box with flat, frictionless walls)
//!
//! 1. Radii r_k drawn uniformly from [r_min, r_max] by [`SplitMix64`] (seeded: the same seed
//!    gives the same packing on any machine and, the integrator being deterministic, on any
//!    thread count).
//! 2. A square box of side W = √(Σ π r_k² / φ_ref), φ_ref = 0.84 (random close packing of
//!    disks). The disks are placed at random without overlap (random sequential addition, a
//!    cell grid for the overlap test) at the reduced radii s₀ r_k, s₀ = √(φ₀/φ_ref), φ₀ = 0.35.
//! 3. All radii are scaled by s and grown or shrunk (radius expansion) under the kernel's
//!    integrator without local damping, with the caller's contact law acting on unbonded
//!    contacts (normal spring, Coulomb friction with its shear spring, no tension; μ = 0 gives
//!    the densest random packing), relaxed by **viscous (mass-proportional) damping**: after
//!    each step v ← (1 − c) v, ω ← (1 − c) ω, with c ≈ ω_min Δt of the box's slowest mode
//!    (ω_min ≈ π c_p/W, Δt ≈ d̄/(4.4 c_p): c = (π/4.4) d̄/W), which damps that mode about
//!    critically and every faster one within ~1/c steps. The velocity is damped *before* the
//!    wall kick (below): damping a velocity that holds the kick would hold every wall disk by a
//!    spurious force c F_w — with local damping it was α |F|, the cause of the wall tractions
//!    that exceeded Love's stress by 60 % in an earlier version.
//!    The stress is measured after every stage of `STAGE_STEPS` steps:
//!    Love's mean stress p = −½ tr σ,
//!    σ = (1/A) [Σ_contacts (x_j − x_i) ⊗ F_i + Σ_wall contacts (x_c − x_p) ⊗ F_w],
//!    A = W², F_i the force on i, x_c the wall contact point; the walls' mean traction
//!    p_w = ½ (ΣF_left + ΣF_right)/(2H) + ½ (ΣF_bottom + ΣF_top)/(2W); and the unbalanced-force
//!    ratio R = Σ_p |F_p| / Σ_p Σ_c |F_{c,p}| (walls counted as contacts).
//!    Far below the target (p < p_t/2) the radii grow by ε per stage; near it the packing is
//!    first relaxed (R ≤ `RELAX`, at most `RELAX_STAGES` stages), then the radii change by the
//!    stiffness estimate of a jammed packing, Δs/s = (p_t − p)/K_n
//!    (p ≈ (Z φ/π) K_n Δs/s with Z φ/π ≈ 1), capped at ±ε. The cap ε starts at ε_max and is
//!    halved whenever the change of radius reverses (an overshoot). Within ½ tol of p_t the
//!    radii are held. **Done** when the packing is in static equilibrium and at the target:
//!    R ≤ `RELAX`, |p − p_t| ≤ tol p_t and |p_w − p| ≤ tol p_t (Love's stress equals the
//!    boundary tractions only at equilibrium: the sum of x_p ⊗ F_p that separates them vanishes).
//! 4. Finally positions, radii and the box are scaled by 1/s, so that the radii are exactly the
//!    drawn ones. For linear springs per unit thickness σ is invariant under this scaling
//!    (A ∝ s², x_j − x_i ∝ s, F = K u ∝ s), so the pressure is unchanged.
//!
//! # Why walls, not a periodic cell
//!
//! The kernel's contact list has no periodic boundary. The walls are flat and frictionless, of
//! stiffness K_w = 2 K_n, applied as a kick v ← v + Δt F_w(x_{n+1})/m after each step (the
//! leapfrog update with the wall force added), after the damping. A disk touching a wall with
//! overlap δ feels K_w δ; its mirror image across the wall would overlap it by 2δ and push with
//! K_n 2δ — the same force. So the cell tiles the plane by **mirror images** (the tile (a, b)
//! reflected in x when a is odd, in y when b is odd; see `specimen`) with the seams in
//! equilibrium and no overlap larger than the wall overlaps. What remains of the walls is the
//! ordering of the first layer of disks along a flat wall: the seams are planes of mirror
//! symmetry, slightly looser than the bulk (measured in docs/BPM.md).

use super::contact::ContactLaw;
use super::integrator::Integrator;
use super::lab::measure::{contact_forces, force_floor, resultants, unbalanced_ratio};
use super::neighbours::{gap, ContactList};
use super::particles::Particles;
use super::random::SplitMix64;
use crate::error::{Error, Result};
use std::f64::consts::PI;

/// Random close packing fraction of disks used to size the box (the final fraction is measured).
const PHI_REF: f64 = 0.84;
/// Packing fraction of the random placement.
const PHI_START: f64 = 0.35;
/// Steps between two pressure measurements.
const STAGE_STEPS: usize = 50;
/// Largest relative radius change per stage, ε_max.
const GROWTH_MAX: f64 = 2e-3;
/// Gain of the pressure servo.
const GAIN: f64 = 1.0;
/// Static equilibrium: the unbalanced-force ratio R at most this.
const RELAX: f64 = 1e-3;
/// Most stages of relaxation before the servo acts again.
const RELAX_STAGES: usize = 20;
/// Safety factor on √(m_min / (8 K_n)) (at most 6 contacts and a wall of 2 K_n per disk).
const TIME_STEP_FACTOR: f64 = 0.5;
/// The viscous damping per step is c = VISCOUS d̄/W (≈ ω_min Δt of the box's slowest mode).
const VISCOUS: f64 = std::f64::consts::PI / 4.4;

/// What to pack.
#[derive(Clone, Debug, PartialEq)]
pub struct CellSpec {
    /// Number of disks in the cell.
    pub count: usize,
    /// Smallest and largest radius (mm).
    pub r_min: f64,
    pub r_max: f64,
    /// Seed of the generator.
    pub seed: u64,
    /// Target mean stress p_t = −½ tr σ (MPa per unit thickness, compression positive).
    pub pressure: f64,
    /// Relative tolerance on p: |p − p_t| ≤ tol p_t.
    pub tolerance: f64,
    /// Density ρ (t/mm³): sets the time scale only.
    pub density: f64,
    /// Largest number of integrator steps before genesis is reported as failed.
    pub max_steps: usize,
}

/// A packed cell: disks in the box [0, W] × [0, H] at the target pressure (Love).
#[derive(Clone, Debug)]
pub struct PackedCell {
    /// The disks, with their drawn radii (thickness 1).
    pub particles: Particles,
    /// Their contacts (unbonded), histories included.
    pub contacts: ContactList,
    /// Box size [W, H] (mm).
    pub size: [f64; 2],
    /// Wall stiffness K_w = 2 K_n (MPa).
    pub wall_stiffness: f64,
    /// Love's mean stress p at the end (MPa).
    pub pressure: f64,
    /// The walls' mean traction p_w at the end (MPa).
    pub wall_pressure: f64,
    /// The unbalanced-force ratio R at the end.
    pub unbalanced: f64,
    /// Integrator steps taken.
    pub steps: usize,
}

impl CellSpec {
    fn check(&self) -> Result<()> {
        let bad = |msg: String| Err(Error::input(format!("bpm genesis: {msg}")));
        if self.count < 2 {
            return bad(format!(
                "the cell needs at least 2 disks, got {}",
                self.count
            ));
        }
        if !(self.r_min.is_finite() && self.r_min > 0.0) {
            return bad(format!("r_min must be > 0, got {}", self.r_min));
        }
        if !(self.r_max.is_finite() && self.r_max >= self.r_min) {
            return bad(format!(
                "r_max must be ≥ r_min = {}, got {}",
                self.r_min, self.r_max
            ));
        }
        for (name, v) in [("pressure", self.pressure), ("density", self.density)] {
            if !(v.is_finite() && v > 0.0) {
                return bad(format!("{name} must be > 0, got {v}"));
            }
        }
        if !(self.tolerance > 0.0 && self.tolerance < 1.0) {
            return bad(format!(
                "the pressure tolerance must be in (0, 1), got {}",
                self.tolerance
            ));
        }
        Ok(())
    }
}

/// The largest bond gap tolerance g_b, as a fraction of δ_0 = n_b/K_n, that genesis accepts.
///
/// A pair bonded at a gap g starts at the opening g, i.e. with the tension K_n g = (g/δ_0) n_b;
/// releasing the genesis pressure adds a tension of the order of the packing's contact forces
/// (p d̄/√3 ≈ 0.1 n_b for the scenes' 0.92 MPa), so a bond installed at g ≥ δ_0 softens at once
/// and one at g near δ_0 softens when the sample settles. Half of δ_0 leaves n_b/2 for the
/// release (measured on the packed lab sample: no bond softens at settling, docs/BPM.md).
pub const MAX_GAP_FRACTION: f64 = 0.5;

/// The bond gap tolerance g_b checked against the law's δ_0: g_b ≤ `MAX_GAP_FRACTION` δ_0.
pub fn check_gap_tolerance(gap_tolerance: f64, law: &ContactLaw) -> Result<()> {
    let onset = law.softening_onset();
    if gap_tolerance > MAX_GAP_FRACTION * onset {
        return Err(Error::input(format!(
            "the bond gap tolerance {gap_tolerance:.4e} mm exceeds {MAX_GAP_FRACTION} δ_0 = \
             {:.4e} mm (δ_0 = n_b/K_n = {onset:.4e} mm): a bond installed at that gap starts at \
             a tension of {:.2} n_b and softens when the genesis pressure is released",
            MAX_GAP_FRACTION * onset,
            gap_tolerance / onset
        )));
    }
    Ok(())
}

/// Radii drawn uniformly from [r_min, r_max] (r_min when they are equal).
pub fn draw_radii(count: usize, r_min: f64, r_max: f64, random: &mut SplitMix64) -> Vec<f64> {
    (0..count).map(|_| random.between(r_min, r_max)).collect()
}

/// Pack a cell (see the module documentation). `law` acts on unbonded contacts only.
pub fn pack_cell(spec: &CellSpec, law: &ContactLaw) -> Result<PackedCell> {
    spec.check()?;
    let mut random = SplitMix64::new(spec.seed);
    let radii = draw_radii(spec.count, spec.r_min, spec.r_max, &mut random);
    let solid: f64 = radii.iter().map(|r| PI * r * r).sum();
    let side = (solid / PHI_REF).sqrt();
    let box_size = [side, side];
    let mut scale = (PHI_START / PHI_REF).sqrt();
    let scaled: Vec<f64> = radii.iter().map(|r| scale * r).collect();
    let centres = random_placement(&scaled, box_size, &mut random)?;
    let mut p = Particles::new(centres, scaled, spec.density, 1.0)?;
    let walls = Walls {
        size: box_size,
        stiffness: 2.0 * law.kn(),
    };
    let mut contacts = ContactList::new(&p, 0.1 * spec.r_min);
    let mut integrator = Integrator::new(time_step(&p, law), 0.0)?;
    // c = ω_min Δt for the slowest mode of the box, ω_min ≈ π c_p/W, Δt ≈ d̄/(4.4 c_p).
    let mean_diameter = 2.0 * radii.iter().sum::<f64>() / radii.len() as f64;
    let damping = Viscous {
        c: (VISCOUS * mean_diameter / side).min(0.1),
    };
    let mut steps = 0;
    let (mut cap, mut last_growth) = (GROWTH_MAX, 0.0);
    let mut relaxing = 0;
    loop {
        for _ in 0..STAGE_STEPS {
            damping.step(&mut p, &mut contacts, law, &walls, &mut integrator)?;
        }
        steps += STAGE_STEPS;
        let state = balance(&p, &contacts, law, &walls);
        let pressure = state.pressure;
        let near = pressure >= 0.5 * spec.pressure;
        let relaxed = state.unbalanced <= RELAX;
        let on_target = (pressure - spec.pressure).abs() <= spec.tolerance * spec.pressure;
        let agree = (state.wall_pressure - pressure).abs() <= spec.tolerance * spec.pressure;
        if relaxed && on_target && agree {
            let end = Finish {
                radii: &radii,
                scale,
                density: spec.density,
                steps,
            };
            return end.apply(p, contacts, law, walls);
        }
        if steps >= spec.max_steps {
            return Err(Error::Numerical(format!(
                "bpm genesis: the cell of {} disks did not reach p = {} MPa within {} % in \
                 static equilibrium in {} steps (p = {pressure:.4e} MPa, walls {:.4e} MPa, \
                 unbalanced-force ratio {:.2e})",
                spec.count,
                spec.pressure,
                100.0 * spec.tolerance,
                steps,
                state.wall_pressure,
                state.unbalanced
            )));
        }
        // Near the target, the servo acts on a relaxed packing only.
        if near && !relaxed && relaxing < RELAX_STAGES {
            relaxing += 1;
            continue;
        }
        relaxing = 0;
        let growth = if !near {
            cap
        } else if (pressure - spec.pressure).abs() <= 0.5 * spec.tolerance * spec.pressure {
            0.0
        } else {
            (GAIN * (spec.pressure - pressure) / law.kn()).clamp(-cap, cap)
        };
        if growth * last_growth < 0.0 {
            cap = (0.5 * cap).max(GAIN * spec.tolerance * spec.pressure / law.kn());
        }
        if growth != 0.0 {
            last_growth = growth;
            scale *= 1.0 + growth;
            set_radii(&mut p, &radii, scale, spec.density);
            contacts.rebuild(&p);
            integrator.dt = time_step(&p, law);
        }
    }
}

/// Viscous (mass-proportional) damping of the packing: after each step v ← (1 − c) v,
/// ω ← (1 − c) ω.
struct Viscous {
    /// c per step.
    c: f64,
}

impl Viscous {
    /// One leapfrog step, the velocity scaling, the wall kick.
    fn step(
        &self,
        p: &mut Particles,
        contacts: &mut ContactList,
        law: &ContactLaw,
        walls: &Walls,
        integrator: &mut Integrator,
    ) -> Result<()> {
        integrator.step(p, contacts, law)?;
        // Damp the half-step velocity before the wall kick: the kick belongs to the next
        // half step (damping it would hold a wall disk by a spurious force c F_w).
        let keep = 1.0 - self.c;
        p.v.iter_mut().for_each(|v| *v = [keep * v[0], keep * v[1]]);
        p.omega.iter_mut().for_each(|w| *w *= keep);
        walls.kick(p, integrator.dt);
        Ok(())
    }
}

/// The equilibrium measures of the cell.
#[derive(Clone, Copy, Debug)]
struct Balance {
    /// Love's mean stress p (MPa).
    pressure: f64,
    /// The walls' mean traction p_w (MPa).
    wall_pressure: f64,
    /// R = Σ_p |F_p| / Σ_p Σ_c |F_{c,p}|, wall forces included.
    unbalanced: f64,
}

/// p, p_w and R of the current state.
fn balance(p: &Particles, contacts: &ContactList, law: &ContactLaw, walls: &Walls) -> Balance {
    let forces = contact_forces(p, contacts, law);
    let (mut resultant, mut magnitude) = resultants(p, contacts, &forces);
    let mut wall_force = [0.0; 4]; // left, right, bottom, top
    for k in 0..p.len() {
        for (c, f) in walls.forces(p, k) {
            resultant[k] = [resultant[k][0] + f[0], resultant[k][1] + f[1]];
            let size = f[0].hypot(f[1]);
            magnitude[k] += size;
            let side = if c[0] == 0.0 {
                0
            } else if c[0] == walls.size[0] {
                1
            } else if c[1] == 0.0 {
                2
            } else {
                3
            };
            wall_force[side] += size;
        }
    }
    let [w, h] = walls.size;
    let sxx = 0.5 * (wall_force[0] + wall_force[1]) / h;
    let syy = 0.5 * (wall_force[2] + wall_force[3]) / w;
    Balance {
        pressure: mean_pressure(&love_stress(p, contacts, law, walls)),
        wall_pressure: 0.5 * (sxx + syy),
        unbalanced: unbalanced_ratio(
            &resultant,
            &magnitude,
            &vec![true; p.len()],
            force_floor(p, law),
        ),
    }
}

/// Δt = f √(m_min / (8 K_n)).
fn time_step(p: &Particles, law: &ContactLaw) -> f64 {
    let m_min = p.mass.iter().fold(f64::INFINITY, |a, &m| a.min(m));
    TIME_STEP_FACTOR * (m_min / (8.0 * law.kn())).sqrt()
}

/// Radii s r_k with their masses ρ π r² and inertias ½ m r².
fn set_radii(p: &mut Particles, radii: &[f64], scale: f64, density: f64) {
    for (k, r) in radii.iter().enumerate() {
        let r = scale * r;
        p.radius[k] = r;
        p.mass[k] = density * PI * r * r;
        p.inertia[k] = 0.5 * p.mass[k] * r * r;
    }
}

/// The last step of genesis: the drawn radii and the scale s they were multiplied by.
struct Finish<'a> {
    radii: &'a [f64],
    scale: f64,
    density: f64,
    steps: usize,
}

impl Finish<'_> {
    /// Scale the packing by 1/s: drawn radii, box W/s, overlaps and shear histories /s;
    /// σ unchanged.
    fn apply(
        &self,
        p: Particles,
        mut contacts: ContactList,
        law: &ContactLaw,
        walls: Walls,
    ) -> Result<PackedCell> {
        let s = self.scale;
        let centres = p.x.iter().map(|x| [x[0] / s, x[1] / s]).collect();
        let particles = Particles::new(centres, self.radii.to_vec(), self.density, 1.0)?;
        for h in &mut contacts.history {
            h.shear /= s;
            h.slip /= s;
        }
        contacts.rebuild(&particles);
        let walls = Walls {
            size: [walls.size[0] / s, walls.size[1] / s],
            ..walls
        };
        let state = balance(&particles, &contacts, law, &walls);
        Ok(PackedCell {
            particles,
            contacts,
            size: walls.size,
            wall_stiffness: walls.stiffness,
            pressure: state.pressure,
            wall_pressure: state.wall_pressure,
            unbalanced: state.unbalanced,
            steps: self.steps,
        })
    }
}

/// Centres for disks of the given radii in the box, at random without overlap (random
/// sequential addition; a grid of side 2 r_max holds the placed disks).
fn random_placement(
    radii: &[f64],
    size: [f64; 2],
    random: &mut SplitMix64,
) -> Result<Vec<[f64; 2]>> {
    let r_max = radii.iter().fold(0.0f64, |a, &r| a.max(r));
    let h = 2.0 * r_max;
    let (nx, ny) = ((size[0] / h).ceil() as usize, (size[1] / h).ceil() as usize);
    let mut grid: Vec<Vec<u32>> = vec![Vec::new(); nx * ny];
    let mut centres: Vec<[f64; 2]> = Vec::with_capacity(radii.len());
    let cell = |x: &[f64; 2]| {
        (
            ((x[0] / h) as usize).min(nx - 1),
            ((x[1] / h) as usize).min(ny - 1),
        )
    };
    for (k, &r) in radii.iter().enumerate() {
        let placed = (0..10_000).find_map(|_| {
            let x = [
                random.between(r, size[0] - r),
                random.between(r, size[1] - r),
            ];
            let (cx, cy) = cell(&x);
            let free = (cy.saturating_sub(1)..(cy + 2).min(ny)).all(|y| {
                (cx.saturating_sub(1)..(cx + 2).min(nx)).all(|gx| {
                    grid[y * nx + gx].iter().all(|&j| {
                        let c = centres[j as usize];
                        (c[0] - x[0]).hypot(c[1] - x[1]) >= r + radii[j as usize]
                    })
                })
            });
            free.then_some(x)
        });
        let Some(x) = placed else {
            return Err(Error::Numerical(format!(
                "bpm genesis: no free place found for disk {k} of {} at packing fraction {PHI_START}",
                radii.len()
            )));
        };
        let (cx, cy) = cell(&x);
        grid[cy * nx + cx].push(k as u32);
        centres.push(x);
    }
    Ok(centres)
}

/// The four flat frictionless walls of the box [0, W] × [0, H], stiffness K_w.
#[derive(Clone, Copy, Debug)]
struct Walls {
    size: [f64; 2],
    stiffness: f64,
}

impl Walls {
    /// The wall forces on disk k: (contact point, force) for each wall it overlaps; a disk at
    /// distance d < r from a wall is pushed inwards by K_w (r − d).
    fn forces(&self, p: &Particles, k: usize) -> impl Iterator<Item = ([f64; 2], [f64; 2])> {
        let ([x, y], r, kw) = (p.x[k], p.radius[k], self.stiffness);
        let [w, h] = self.size;
        [
            (x, [0.0, y], [1.0, 0.0]),
            (w - x, [w, y], [-1.0, 0.0]),
            (y, [x, 0.0], [0.0, 1.0]),
            (h - y, [x, h], [0.0, -1.0]),
        ]
        .into_iter()
        .filter(move |(d, _, _)| *d < r)
        .map(move |(d, c, n)| (c, [kw * (r - d) * n[0], kw * (r - d) * n[1]]))
    }

    /// v ← v + Δt F_w/m for the free components (the leapfrog update with the wall force).
    fn kick(&self, p: &mut Particles, dt: f64) {
        for k in 0..p.len() {
            let mut f = [0.0; 2];
            for (_, fw) in self.forces(p, k) {
                f[0] += fw[0];
                f[1] += fw[1];
            }
            for (a, fa) in f.into_iter().enumerate() {
                if !p.fixed[k][a] {
                    p.v[k][a] += dt * fa / p.mass[k];
                }
            }
        }
    }
}

/// Love's stress over the box (MPa): σ = (1/A)[Σ_c (x_j − x_i) ⊗ F_i + Σ_w (x_c − x_p) ⊗ F_w],
/// F_i = F_n n + F_s t the force on i from the committed contact state, A = W H.
fn love_stress(
    p: &Particles,
    contacts: &ContactList,
    law: &ContactLaw,
    walls: &Walls,
) -> [[f64; 2]; 2] {
    let mut s = [[0.0; 2]; 2];
    let mut add = |l: [f64; 2], f: [f64; 2]| {
        for a in 0..2 {
            for b in 0..2 {
                s[a][b] += l[a] * f[b];
            }
        }
    };
    for (pair, h) in contacts.pairs.iter().zip(&contacts.history) {
        let (xi, xj) = (p.x[pair[0] as usize], p.x[pair[1] as usize]);
        let l = [xj[0] - xi[0], xj[1] - xi[1]];
        let len = l[0].hypot(l[1]);
        let (n, t) = ([l[0] / len, l[1] / len], [-l[1] / len, l[0] / len]);
        let r = law.eval(gap(p, *pair), h.shear, h);
        add(
            l,
            [
                r.normal * n[0] + r.shear * t[0],
                r.normal * n[1] + r.shear * t[1],
            ],
        );
    }
    for k in 0..p.len() {
        for (c, f) in walls.forces(p, k) {
            add([c[0] - p.x[k][0], c[1] - p.x[k][1]], f);
        }
    }
    let area = walls.size[0] * walls.size[1];
    s.map(|row| row.map(|v| v / area))
}

/// p = −½ (σ_xx + σ_yy) (compression positive).
fn mean_pressure(s: &[[f64; 2]; 2]) -> f64 {
    -0.5 * (s[0][0] + s[1][1])
}

impl PackedCell {
    /// Porosity of the cell, 1 − Σ π r² / (W H).
    pub fn porosity(&self) -> f64 {
        let solid: f64 = self.particles.radius.iter().map(|r| PI * r * r).sum();
        1.0 - solid / (self.size[0] * self.size[1])
    }
}
