//! Gauges of a particle beam: the CMOD and the neutral-axis deflection, from the mean
//! displacement of small particle groups, matching fpz's FE probes (`model::probes`).
//!
//! FE: CMOD = ū_x(right mouth) − ū_x(left mouth), the mouths being the nodes at the notch's
//! bottom corners (±w/2, 0); the neutral-axis deflection
//! δ_NA = ½ (ū_y(−S/2, H/2) + ū_y(S/2, H/2)) − ū_y(0, H/2), positive down.
//!
//! BPM, neutral axis: a point's group is the 7 particles whose centres are nearest to the
//! point (a disk and its ring of neighbours; ties by index); ū is the mean displacement
//! x − x_ref of the group.
//!
//! BPM, notch mouths: the fill leaves no disk exactly at the corner (disks are whole, and the
//! first layer along the bottom face may be missing), so each mouth is a flank group — the
//! disks beside the notch's flank, w/2 ≤ ±x ≤ w/2 + 6 r_max (two or three layers), with centres below
//! h_m = max(a, 4 r_max) + r_max — and the mouth's u_x is the value at y = 0 of the
//! least-squares line u_x = α + β y through the group (the flank's opening is linear in y near
//! the mouth: the halves rotate about the neutral axis). CMOD = α_right − α_left.

use super::particles::Particles;
use crate::error::{Error, Result};

/// The particle groups of the gauges (indices ascending).
#[derive(Clone, Debug, PartialEq)]
pub struct Gauges {
    /// Left and right notch-flank groups.
    pub mouths: [Vec<usize>; 2],
    /// Neutral-axis groups at x = −S/2, 0, S/2 (y = H/2).
    pub neutral_axis: [Vec<usize>; 3],
}

/// The geometry the gauges are placed on (mm).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GaugeGeometry {
    pub notch_width: f64,
    pub notch_depth: f64,
    pub span: f64,
    pub height: f64,
}

impl Gauges {
    /// The groups on `particles` (the reference configuration); an error naming a group that
    /// finds too few particles within 4 r_max of its point.
    pub fn new(particles: &Particles, g: GaugeGeometry) -> Result<Self> {
        let reach = 4.0 * particles.max_radius();
        let near = |point: [f64; 2], k: usize| -> Vec<usize> {
            let distance = |p: usize| {
                let x = particles.x[p];
                (x[0] - point[0]).hypot(x[1] - point[1])
            };
            let mut found: Vec<usize> = (0..particles.len())
                .filter(|&p| distance(p) <= reach)
                .collect();
            found.sort_by(|&a, &b| distance(a).total_cmp(&distance(b)).then(a.cmp(&b)));
            found.truncate(k);
            found.sort_unstable();
            if found.len() < k {
                found.clear();
            }
            found
        };
        let (s, h) = (0.5 * g.span, 0.5 * g.height);
        let gauges = Gauges {
            mouths: [flank(particles, &g, -1.0), flank(particles, &g, 1.0)],
            neutral_axis: [near([-s, h], 7), near([0.0, h], 7), near([s, h], 7)],
        };
        let names = [
            "left notch mouth",
            "right notch mouth",
            "neutral axis at −S/2",
            "neutral axis at mid-span",
            "neutral axis at S/2",
        ];
        let groups = gauges.mouths.iter().chain(&gauges.neutral_axis);
        if let Some((name, _)) = names.iter().zip(groups).find(|(_, g)| g.is_empty()) {
            return Err(Error::input(format!(
                "bpm beam test: the {name} gauge group has too few particles (a flank group \
                 needs 2 at different heights, a neutral-axis group 7 within {reach} mm)"
            )));
        }
        Ok(gauges)
    }

    /// CMOD = α_right − α_left (mm): the flank lines' u_x at y = 0.
    pub fn cmod(&self, particles: &Particles, reference: &[[f64; 2]]) -> f64 {
        mouth(particles, reference, &self.mouths[1]) - mouth(particles, reference, &self.mouths[0])
    }

    /// The CMOD as a linear function of the disks' u_x: CMOD = Σ_p w_p u_x,p over the two
    /// flank groups, (p, w_p) ascending in p. For a group of n disks at heights y_p (the
    /// reference), α = ū − β ȳ with β = Σ (y_p − ȳ) u_p / S_yy, S_yy = Σ (y_p − ȳ)², so
    /// w_p = ±(1/n − ȳ (y_p − ȳ)/S_yy) (+ right flank, − left).
    pub fn cmod_weights(&self, reference: &[[f64; 2]]) -> Vec<(usize, f64)> {
        let mut weights = Vec::new();
        for (group, sign) in self.mouths.iter().zip([-1.0, 1.0]) {
            let n = group.len() as f64;
            let ym = group.iter().map(|&p| reference[p][1]).sum::<f64>() / n;
            let syy: f64 = group.iter().map(|&p| (reference[p][1] - ym).powi(2)).sum();
            weights.extend(
                group
                    .iter()
                    .map(|&p| (p, sign * (1.0 / n - ym * (reference[p][1] - ym) / syy))),
            );
        }
        weights.sort_by_key(|&(p, _)| p);
        weights
    }

    /// δ_NA = ½ (ū_y(−S/2) + ū_y(S/2)) − ū_y(0) (mm, positive down).
    pub fn deflection(&self, particles: &Particles, reference: &[[f64; 2]]) -> f64 {
        let [l, m, r] = &self.neutral_axis;
        0.5 * (mean(particles, reference, l, 1) + mean(particles, reference, r, 1))
            - mean(particles, reference, m, 1)
    }
}

/// Mean displacement component `k` of a group.
fn mean(particles: &Particles, reference: &[[f64; 2]], group: &[usize], k: usize) -> f64 {
    group
        .iter()
        .map(|&p| particles.x[p][k] - reference[p][k])
        .sum::<f64>()
        / group.len() as f64
}

/// The flank group on `side` (−1 left, +1 right); empty when it has fewer than 2 disks or
/// all at one height.
fn flank(particles: &Particles, g: &GaugeGeometry, side: f64) -> Vec<usize> {
    let r = particles.max_radius();
    let top = g.notch_depth.max(4.0 * r) + r;
    let w = 0.5 * g.notch_width;
    let group: Vec<usize> = (0..particles.len())
        .filter(|&p| {
            let x = particles.x[p];
            let lateral = side * x[0];
            lateral >= w && lateral <= w + 6.0 * r && x[1] <= top
        })
        .collect();
    let heights = group.iter().map(|&p| particles.x[p][1]);
    let spread =
        heights.clone().fold(f64::NEG_INFINITY, f64::max) - heights.fold(f64::INFINITY, f64::min);
    if group.len() < 2 || spread <= 0.0 {
        return Vec::new();
    }
    group
}

/// α of the least-squares line u_x = α + β y through a flank group (y at the reference).
fn mouth(particles: &Particles, reference: &[[f64; 2]], group: &[usize]) -> f64 {
    let n = group.len() as f64;
    let (mut sy, mut su, mut syy, mut syu) = (0.0, 0.0, 0.0, 0.0);
    for &p in group {
        let y = reference[p][1];
        let u = particles.x[p][0] - reference[p][0];
        sy += y;
        su += u;
        syy += y * y;
        syu += y * u;
    }
    let (ym, um) = (sy / n, su / n);
    let beta = (syu - n * ym * um) / (syy - n * ym * ym);
    um - beta * ym
}
