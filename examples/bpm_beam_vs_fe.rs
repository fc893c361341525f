//! The elastic bonded beam against fpz's FE beam of the same geometry, with the E and ν
//! measured on the same packing (a uniaxial-stress lab test of a rectangle filled from the same
//! cell): load–CMOD and load–deflection (neutral axis) slopes, and the load–pin-travel slope.
//!
//! ```sh
//! cargo run --release --example bpm_beam_vs_fe -- [LENGTH HEIGHT SPAN CELL SEED]
//! ```
//! Defaults: a 48 × 24 mm beam, span 44 mm, notch 2 × 3.44 mm, B = 30.9 mm, a 500-disk cell
//! (radii 0.3–0.4 mm, p = 10 MPa, seed 14); elastic bonds (n_b = 50 N/mm). The BPM beam is
//! loaded by the pin at 0.5 mm/s, then held and damped to rest; the slopes are secants from
//! the relaxed, unloaded reference. The bodies seat themselves in x (each in the valley of the
//! ragged face nearest its nominal place, then free in x): the FE beam takes the seated span
//! c_x(right support) − c_x(left support); the FE beam at the nominal span is printed too.
//! Also printed: the CMOD ratio corrected by the moment at the notch of the seated bodies
//! against the FE's P S′/4, δ_NA between the seated supports, the mouth opening (u_x of the
//! innermost bottom disks, where the FE reads its CMOD) and the FE of the beam as filled (its
//! faces at the lowest disk bottom and highest top, the notch as cut). The lines `EFF ...` and
//! `ROW ...` hold the numbers of one seed for a table (docs/BPM.md, "Loading").

#[path = "common/fe_beam.rs"]
mod fe_beam;

use fe_beam::FeBeam;
use fpz::bpm::beam_test::{BeamTest, BpmControl, LoadingSpec};
use fpz::bpm::contact::ContactLaw;
use fpz::bpm::genesis::{pack_cell, CellSpec};
use fpz::bpm::lab::{elastic_constants, LabSample, LabSpec};
use fpz::bpm::schedule::RateSchedule;
use fpz::bpm::specimen::{fill_beam, BeamSpec, RectangleSpec};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<f64> = std::env::args()
        .skip(1)
        .map(|a| a.parse::<f64>())
        .collect::<Result<_, _>>()?;
    let arg = |k: usize, default: f64| args.get(k).copied().unwrap_or(default);
    let (length, height, span) = (arg(0, 48.0), arg(1, 24.0), arg(2, 44.0));
    let (thickness, notch_width, notch_depth) = (30.9, 2.0, 3.44);
    let cell = pack_cell(
        &CellSpec {
            count: arg(3, 500.0) as usize,
            r_min: 0.3,
            r_max: 0.4,
            seed: arg(4, 14.0) as u64,
            pressure: 10.0,
            tolerance: 0.05,
            density: 2.65e-9,
            max_steps: 2_000_000,
        },
        &ContactLaw::new(1e4, 2.5e3, 0.069, 0.69, 50.0, 0.0)?,
    )?;
    let law = ContactLaw::new(1e4, 2.5e3, 50.0, 500.0, 50.0, 0.5)?;
    // E, ν of the packing.
    let sample = LabSample::packed(
        &cell,
        &RectangleSpec {
            width: height,
            height,
            gap_tolerance: 3e-4,
            min_contacts: 2,
            density: 2.65e-9,
            thickness,
        },
    )?;
    let lab = elastic_constants(&sample, &law, &LabSpec::standard(0.4), -1e-4)?;
    println!(
        "lab: E = {:.1} MPa (window), {:.1} MPa (grips), ν = {:.4}",
        lab.e, lab.e_grip, lab.nu
    );
    // The BPM beam, loaded then held at rest.
    let specimen = fill_beam(
        &cell,
        &BeamSpec {
            length,
            height,
            notch_width,
            notch_depth,
            gap_tolerance: 3e-4,
            min_contacts: 2,
            density: 2.65e-9,
            thickness,
        },
    )?;
    let n = specimen.report.particles;
    let mut test = BeamTest::new(
        specimen,
        law,
        LoadingSpec {
            span,
            height,
            notch_width,
            notch_depth,
            pin_radius: 2.0,
            support_radius: 2.0,
            body_stiffness: None,
            control: BpmControl::PinVelocity,
            rate: 0.5,
            schedule: RateSchedule::default(),
            time_step_factor: 0.5,
            damping: 0.7,
            mass_scale: 1.0,
            skin: 0.03,
            servo_transits: 20.0,
            relax_tolerance: 1e-5,
            relax_steps: 400_000,
        },
    )?;
    test.advance(40_000)?;
    test.set_rate(0.0)?;
    let mut rest = test.advance(5_000)?;
    while rest.unbalanced_force_ratio > 1e-6 && rest.step < 400_000 {
        rest = test.advance(5_000)?;
    }
    println!(
        "BPM ({n} disks): P = {:.3} N (reactions {:.3} N), CMOD = {:.4e} mm, δ_NA = {:.4e} mm, pin = {:.4e} mm, unbalanced {:.1e}",
        rest.load,
        rest.reactions[0] + rest.reactions[1],
        rest.cmod,
        rest.deflection,
        rest.pin_displacement,
        rest.unbalanced_force_ratio
    );
    let centres = test.bodies().each_ref().map(|b| b.centre[0]);
    let seated_span = centres[1] - centres[0];
    // δ_NA between the seated supports: ū_y the mean over the 7 disks nearest each point at
    // y = H/2 (as the gauges, which take the nominal ±S/2: a support seated Δ off them puts a
    // rotation θ Δ ≈ 3 δ Δ/S into δ_NA).
    let mean_uy = |x: f64| {
        let (p, r) = (test.particles(), test.reference_positions());
        let mut near: Vec<usize> = (0..p.len()).collect();
        let d = |q: usize| (r[q][0] - x).hypot(r[q][1] - 0.5 * height);
        near.sort_by(|&a, &b| d(a).total_cmp(&d(b)));
        near[..7].iter().map(|&q| p.x[q][1] - r[q][1]).sum::<f64>() / 7.0
    };
    let deflection_seated = 0.5 * (mean_uy(centres[0]) + mean_uy(centres[1])) - mean_uy(0.0);
    // The moment at the notch (x = 0) per unit load, supports at x_L, x_R, pin at x_P:
    // (x_R − x_P)(−x_L)/S for x_P ≥ 0, (x_P − x_L) x_R/S for x_P < 0; the FE beam's S′/4. The
    // CMOD is the notch's opening under that moment: the ratio corrected by m_BPM/(S′/4).
    let (xl, xr, xp) = (centres[0], centres[1], centres[2]);
    let moment = if xp >= 0.0 {
        (xr - xp) * (-xl) / seated_span
    } else {
        (xp - xl) * xr / seated_span
    };
    let moment_factor = moment / (0.25 * seated_span);
    println!(
        "δ_NA between the seated supports {deflection_seated:.4e} mm (gauges {:.4e}); moment at the notch / (S′/4) = {moment_factor:.4}",
        rest.deflection
    );
    println!(
        "bodies seated at x = {:.4} / {:.4} / {:.4} mm (supports, pin): span {seated_span:.4} mm; \
         max |F_x|/P = {:.2e}, anchor force {:.3e} N ({:.2e} P)",
        centres[0],
        centres[1],
        centres[2],
        rest.horizontal_ratio(),
        rest.anchor_force,
        rest.anchor_force / rest.load
    );
    // FE of the same geometry, E and ν (plane stress per unit thickness × B: E of the lab is
    // per unit thickness, the FE takes it with thickness B).
    let mut rows = Vec::new();
    // The beam as filled: the lowest disk bottom y_b and the highest disk top y_t (the faces),
    // the notch's ceiling (the lowest disk bottom with |x| < w/2) and flanks (the innermost
    // disk edges below the nominal depth); the FE beam of that height, notch depth and width.
    let (xs, rs) = (test.reference_positions(), &test.particles().radius);
    let fold = |f: &dyn Fn(usize) -> Option<f64>, max: bool| {
        (0..xs.len()).filter_map(f).fold(
            if max {
                f64::NEG_INFINITY
            } else {
                f64::INFINITY
            },
            |m, v| if max { m.max(v) } else { m.min(v) },
        )
    };
    let y_b = fold(&|q| Some(xs[q][1] - rs[q]), false);
    let y_t = fold(&|q| Some(xs[q][1] + rs[q]), true);
    let ceiling = fold(
        &|q| (xs[q][0].abs() < 0.5 * notch_width).then(|| xs[q][1] - rs[q]),
        false,
    );
    let flank = |side: f64| {
        fold(
            &|q| (side * xs[q][0] > 0.0 && xs[q][1] < notch_depth).then(|| side * xs[q][0] - rs[q]),
            false,
        )
    };
    let (h_eff, a_eff, w_eff) = (y_t - y_b, ceiling - y_b, flank(-1.0) + flank(1.0));
    // The mouth's opening where the FE reads its CMOD: u_x of the innermost disk of the bottom
    // layer (bottoms within r_max of the lowest) on each side of the notch, right − left.
    let r_max = test.particles().max_radius();
    let innermost = |side: f64| {
        (0..xs.len())
            .filter(|&q| side * xs[q][0] > 0.0 && xs[q][1] - rs[q] < y_b + r_max)
            .min_by(|&a, &b| (side * xs[a][0]).total_cmp(&(side * xs[b][0])))
    };
    let mouth = match (innermost(-1.0), innermost(1.0)) {
        (Some(l), Some(r)) => {
            let u = |q: usize| test.particles().x[q][0] - xs[q][0];
            u(r) - u(l)
        }
        _ => f64::NAN,
    };
    println!(
        "mouth opening between the innermost bottom disks {mouth:.4e} mm (gauge CMOD {:.4e} mm)",
        rest.cmod
    );
    println!(
        "as filled: faces at y = {y_b:.3} / {y_t:.3} mm (H_eff = {h_eff:.3}), notch depth {a_eff:.3} (nominal {notch_depth}), width {w_eff:.3} (nominal {notch_width})"
    );
    let mut fe_effective = None;
    for (label, e, span, height, notch_depth, notch_width) in [
        (
            "window E",
            lab.e,
            seated_span,
            height,
            notch_depth,
            notch_width,
        ),
        (
            "grip E",
            lab.e_grip,
            seated_span,
            height,
            notch_depth,
            notch_width,
        ),
        (
            "window E, nominal span",
            lab.e,
            span,
            height,
            notch_depth,
            notch_width,
        ),
        (
            "window E, as filled",
            lab.e,
            seated_span,
            h_eff,
            a_eff,
            w_eff,
        ),
    ] {
        let beam = FeBeam {
            length,
            height,
            span,
            notch_depth,
            notch_width,
            thickness,
        };
        let [cmod_slope, defl_slope, pin_slope] = fe_beam::slopes(&beam, e, lab.nu, "stress")?;
        if label.ends_with("as filled") {
            fe_effective = Some([cmod_slope, defl_slope]);
        } else {
            rows.push((label, e, cmod_slope, defl_slope, pin_slope));
        }
    }
    println!(
        "| slope (N/mm) | BPM | FE ({}) | ratio | FE ({}) | ratio |",
        rows[0].0, rows[1].0
    );
    println!("|---|---|---|---|---|---|");
    let bpm = [
        rest.load / rest.cmod,
        rest.load / rest.deflection,
        rest.load / rest.pin_displacement,
    ];
    let fe = |r: &(&str, f64, f64, f64, f64), k: usize| [r.2, r.3, r.4][k];
    let effective = fe_effective.map(|f| {
        [
            rest.load / rest.cmod / f[0],
            rest.load / deflection_seated / f[1],
        ]
    });
    for (k, name) in ["load–CMOD", "load–δ_NA", "load–pin travel"]
        .iter()
        .enumerate()
    {
        println!(
            "| {name} | {:.4e} | {:.4e} | {:.4} | {:.4e} | {:.4} |",
            bpm[k],
            fe(&rows[0], k),
            bpm[k] / fe(&rows[0], k),
            fe(&rows[1], k),
            bpm[k] / fe(&rows[1], k)
        );
    }
    println!(
        "nominal span {span} mm, window E: BPM/FE load–CMOD {:.4}, load–δ_NA {:.4}",
        bpm[0] / fe(&rows[2], 0),
        bpm[1] / fe(&rows[2], 1)
    );
    let corrected = [
        bpm[0] * moment_factor / fe(&rows[0], 0),
        rest.load / deflection_seated / fe(&rows[0], 1),
        bpm[0] * moment_factor / fe(&rows[1], 0),
        rest.load / deflection_seated / fe(&rows[1], 1),
    ];
    println!(
        "seated geometry (CMOD × moment factor, δ_NA between the seated supports): window E: \
         load–CMOD {:.4}, load–δ_NA {:.4}; grip E: {:.4}, {:.4}",
        corrected[0], corrected[1], corrected[2], corrected[3]
    );
    if let Some([c, d]) = effective {
        println!(
            "FE of the beam as filled (H_eff, notch as cut, seated span), window E: load–CMOD {c:.4}, load–δ_NA {d:.4}"
        );
    }
    let effective = effective.unwrap_or([f64::NAN; 2]);
    println!(
        "EFF seed {} h_eff {h_eff:.3} a_eff {a_eff:.3} w_eff {w_eff:.3} cmod_eff {:.4} dna_eff {:.4} \
         mouth_w_c {:.4} mouth_eff {:.4}",
        arg(4, 14.0),
        effective[0],
        effective[1],
        rest.load / mouth * moment_factor / fe(&rows[0], 0),
        effective[0] * rest.cmod / mouth
    );
    println!(
        "ROW seed {} disks {n} E {:.1} Egrip {:.1} nu {:.4} span {seated_span:.4} left {xl:.4} \
         pin_x {xp:.4} Fx/P {:.2e} anchor/P {:.2e} cmod_w {:.4} dna_w {:.4} cmod_g {:.4} dna_g {:.4} \
         pin_w {:.4} m {moment_factor:.4} cmod_w_c {:.4} dna_w_c {:.4} cmod_g_c {:.4} dna_g_c {:.4}",
        arg(4, 14.0),
        lab.e,
        lab.e_grip,
        lab.nu,
        rest.horizontal_ratio(),
        rest.anchor_force / rest.load,
        bpm[0] / fe(&rows[0], 0),
        bpm[1] / fe(&rows[0], 1),
        bpm[0] / fe(&rows[1], 0),
        bpm[1] / fe(&rows[1], 1),
        bpm[2] / fe(&rows[0], 2),
        corrected[0],
        corrected[1],
        corrected[2],
        corrected[3]
    );
    Ok(())
}
