//! The fpz side of the YADE comparison (`validation/bpm-yade/`): a notched tension test of a
//! bonded hexagonal packing of equal disks, written as JSON on stdout.
//!
//! ```sh
//! cargo run --release --example bpm_yade_case -- validation/bpm-yade/case.json
//! ```
//!
//! # The test (the same in `validation/bpm-yade/yade_case.py`)
//!
//! * `columns` × `rows` disks of radius r on the triangular lattice of
//!   [`fpz::bpm::lattice::hexagonal`] (row k at y = k d√3/2, odd rows shifted by d/2, d = 2r);
//!   every touching pair is bonded.
//! * **Notch**: the bonds between rows m and m + 1 (m = `notch_row`) whose midpoint has
//!   x < `notch_length` are not installed (the two rows touch there without a bond, so the
//!   faces carry only contact forces in compression).
//! * **Grips**: the lowest and highest `grip_rows` rows move as rigid blocks at v_y = ∓v, v_x = 0,
//!   no rotation (prescribed velocities, [`Particles::fixed`]). The other disks start with the
//!   homogeneous velocity field v_y = v (y − y_c)/(h/2) between the inner grip rows (y_c their
//!   mid-height, h their distance), so the loading starts without a shock wave.
//! * **Measured** every `record_every` steps, before the step (forces at x_n): the strain
//!   ε = (u_top − u_bottom)/h of the grips, the stress σ = F/W on the top grip and on the
//!   bottom grip (F the y-force of the bonds and contacts of the sample on the grip, per unit
//!   thickness; W = columns · d the width), the number of broken bonds (and of those broken in
//!   shear), the kinetic energy.

use fpz::bpm::contact::ContactLaw;
use fpz::bpm::integrator::Integrator;
use fpz::bpm::lattice::hexagonal;
use fpz::bpm::neighbours::{gap, ContactList};
use fpz::bpm::particles::Particles;
use serde::Deserialize;
use serde_json::json;
use std::time::Instant;

/// The case file (`validation/bpm-yade/case.json`), units mm, t, s, N, MPa.
#[derive(Deserialize)]
struct Case {
    columns: usize,
    rows: usize,
    radius: f64,
    density: f64,
    thickness: f64,
    kn: f64,
    ks: f64,
    normal_strength: f64,
    shear_strength: f64,
    softening: f64,
    friction: f64,
    damping: f64,
    dt: f64,
    grip_rows: usize,
    notch_row: usize,
    notch_length: f64,
    grip_velocity: f64,
    steps: usize,
    record_every: usize,
}

/// Which block a disk belongs to.
#[derive(Clone, Copy, PartialEq)]
enum Part {
    Bottom,
    Sample,
    Top,
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let path = std::env::args()
        .nth(1)
        .ok_or("usage: bpm_yade_case CASE.json")?;
    let case: Case = serde_json::from_str(&std::fs::read_to_string(&path)?)?;
    let start = Instant::now();
    let r = case.radius;
    let d = 2.0 * r;
    let dy = d * 3f64.sqrt() / 2.0;
    let centres = hexagonal(case.columns, case.rows, r);
    let n = centres.len();
    let row_of = |q: usize| q / case.columns;
    let part: Vec<Part> = (0..n)
        .map(|q| {
            if row_of(q) < case.grip_rows {
                Part::Bottom
            } else if row_of(q) >= case.rows - case.grip_rows {
                Part::Top
            } else {
                Part::Sample
            }
        })
        .collect();
    let mut p = Particles::new(centres, vec![r; n], case.density, case.thickness)?;
    let mut c = ContactList::new(&p, 0.1 * r);
    c.bond_within(&p, 1e-9 * r);
    // The notch: unbond the pairs between rows m and m + 1 with midpoint x < a.
    let y_cut = (case.notch_row as f64 + 0.5) * dy;
    for (pair, h) in c.pairs.iter().zip(c.history.iter_mut()) {
        let (xi, xj) = (p.x[pair[0] as usize], p.x[pair[1] as usize]);
        let mid = [0.5 * (xi[0] + xj[0]), 0.5 * (xi[1] + xj[1])];
        if h.bonded && (mid[1] - y_cut).abs() < 0.25 * dy && mid[0] < case.notch_length {
            h.bonded = false;
        }
    }
    let bonds = c.history.iter().filter(|h| h.bonded).count();
    let law = ContactLaw::new(
        case.kn,
        case.ks,
        case.normal_strength,
        case.shear_strength,
        case.softening,
        case.friction,
    )?;
    // Grips and the initial velocity field.
    let y_low = (case.grip_rows - 1) as f64 * dy;
    let y_high = (case.rows - case.grip_rows) as f64 * dy;
    let (y_c, h) = (0.5 * (y_low + y_high), y_high - y_low);
    let v = case.grip_velocity;
    for (q, &role) in part.iter().enumerate() {
        p.v[q][1] = match role {
            Part::Bottom => -v,
            Part::Top => v,
            Part::Sample => v * (p.x[q][1] - y_c) / (0.5 * h),
        };
        if role != Part::Sample {
            p.fixed[q] = [true; 3];
        }
    }
    let width = case.columns as f64 * d;
    let mut integrator = Integrator::new(case.dt, case.damping)?;
    let mut records = Records::default();
    // Broken bonds so far: tensile, shear.
    let mut broken = [0usize; 2];
    for step in 0..=case.steps {
        if step % case.record_every == 0 {
            let [top, bottom] = grip_forces(&p, &c, &law, &part);
            records.step.push(step);
            records.strain.push(2.0 * v * step as f64 * case.dt / h);
            records.stress_top.push(top / width);
            records.stress_bottom.push(bottom / width);
            records.broken.push(broken[0] + broken[1]);
            records.broken_shear.push(broken[1]);
            records.kinetic.push(p.kinetic_energy());
        }
        if step == case.steps {
            break;
        }
        let report = integrator.step(&mut p, &mut c, &law)?;
        broken[0] += report.broken[0];
        broken[1] += report.broken[1];
    }
    let out = json!({
        "code": "fpz",
        "particles": n,
        "bonds": bonds,
        "dt": case.dt,
        "gauge_length_mm": h,
        "width_mm": width,
        "wall_s": start.elapsed().as_secs_f64(),
        "records": {
            "step": records.step,
            "strain": records.strain,
            "stress_top_MPa": records.stress_top,
            "stress_bottom_MPa": records.stress_bottom,
            "broken": records.broken,
            "broken_shear": records.broken_shear,
            "kinetic": records.kinetic,
        }
    });
    println!("{out}");
    Ok(())
}

#[derive(Default)]
struct Records {
    step: Vec<usize>,
    strain: Vec<f64>,
    stress_top: Vec<f64>,
    stress_bottom: Vec<f64>,
    broken: Vec<usize>,
    broken_shear: Vec<usize>,
    kinetic: Vec<f64>,
}

/// The y-force (N/mm) that the sample exerts on the top grip, sign reversed (tension > 0),
/// and the y-force on the bottom grip (tension > 0): from the law at the current centres and
/// the committed histories of the contacts between a grip and the sample.
fn grip_forces(p: &Particles, c: &ContactList, law: &ContactLaw, part: &[Part]) -> [f64; 2] {
    let mut f = [0.0; 2];
    for (pair, h) in c.pairs.iter().zip(&c.history) {
        let (i, j) = (pair[0] as usize, pair[1] as usize);
        let (a, b) = (part[i], part[j]);
        if a == b || (a != Part::Sample && b != Part::Sample) {
            continue;
        }
        let (xi, xj) = (p.x[i], p.x[j]);
        let dx = [xj[0] - xi[0], xj[1] - xi[1]];
        let l = dx[0].hypot(dx[1]);
        let normal = [dx[0] / l, dx[1] / l];
        let tangent = [-normal[1], normal[0]];
        let r = law.eval(gap(p, *pair), h.shear, h);
        // Force on i: F_n n + F_s t; on j the opposite.
        let fy_i = r.normal * normal[1] + r.shear * tangent[1];
        let (grip, fy) = if a != Part::Sample {
            (a, fy_i)
        } else {
            (b, -fy_i)
        };
        match grip {
            Part::Top => f[0] -= fy,
            Part::Bottom => f[1] += fy,
            Part::Sample => {}
        }
    }
    f
}
