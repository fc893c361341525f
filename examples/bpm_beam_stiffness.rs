//! Where the elastic bonded beam's stiffness against fpz's FE beam comes from: three
//! measurements on one beam geometry.
//!
//! ```sh
//! cargo run --release --example bpm_beam_stiffness -- hex [LENGTH HEIGHT SPAN RADIUS]
//! cargo run --release --example bpm_beam_stiffness -- lab [HEIGHT CELL]
//! cargo run --release --example bpm_beam_stiffness -- packed [LENGTH HEIGHT SPAN CELL]
//! ```
//!
//! - `hex`: a beam of the regular hexagonal packing (rows along x, every touching pair bonded,
//!   no prestress), whose E and ν have a closed form (E = 2√3 k_n (k_n + k_s)/(3k_n + k_s),
//!   ν = (k_n − k_s)/(3k_n + k_s), isotropic in-plane): against the FE beam with those
//!   constants, plane stress. If it agrees, the driver, the gauges and the comparison are right.
//! - `lab`: the lab's uniaxial-stress E and ν of the packed cell along y (as the beam example)
//!   and along x (the same rectangle filled from the cell transposed): the anisotropy of the
//!   one cell that every tile of the beam copies.
//! - `packed`: the packed beam against FE with the constants measured along x and along y.
//! - `faces`: the packed beam's material near its faces and its notch, without loading: the
//!   solid fraction φ(y) in strips of 0.4 mm against the tiled material's φ_m, the second
//!   moment of φ(y)/φ_m about its centroid against H³/12 (a bending stiffness with E ∝ φ), and
//!   the notch as cut: the lowest disk bottom above it and the flanks' innermost disk edges.
//! - `drift`: the packed beam with the pin held still from the relaxed reference (no load
//!   applied): the gauges' drift over the steps of a loading run, with the relaxation
//!   tolerance RELAX (default 1e-5, the beam examples' value).
//!
//! Measured (48 × 24 mm, span 44 mm, BPM/FE slope ratios, plane stress, window E), the bodies
//! seated (each in a valley of its face, then free in x; FE at the seated span):
//!
//! | beam | load–CMOD (gauge) | load–mouth opening | load–δ_NA | max \|F_x\|/P at rest |
//! |---|---|---|---|---|
//! | hexagonal r = 0.35 mm (2 628 disks), FE with the notch as cut | 0.926 | 0.997 | 0.982 | 7e-8 |
//! | hexagonal r = 0.2 mm (8 151 disks), FE with the notch as cut | 0.936 | 0.994 | 0.987 | 2e-7 |
//! | hexagonal r = 0.15 mm (14 516 disks), FE with the notch as cut | 0.941 | | 0.991 | 6e-8 |
//! | packed, 500-disk cells, seeds 14–20 (`bpm_beam_vs_fe`) | 0.67–0.87 (3.5 for seed 20) | | 0.73–0.90 | ≤ 2.4e-5 |
//!
//! The mouth opening: u_x of the innermost disk of the bottom layer on each side of the notch,
//! right − left, where the FE reads its CMOD (the mouth's corner nodes); the gauge fits u_x over
//! the disks 0–6 r_max beside each flank, where the bottom fibre's strain adds opening.
//!
//! Before the seating the bodies took inclined frictionless forces on the ragged faces (the
//! pin's F_x up to 0.8 P, carried by the disk held in x at the left support: packed beams at
//! 0.48–2.23 in CMOD, and the lattice's pin at x = 0 on a single disk, n_x = 0.08).
//!
//! Defaults: a 48 × 24 mm beam, span 44 mm, notch 2 × 3.44 mm, B = 30.9 mm; disks 0.35 mm
//! (hex) or a 500-disk cell of radii 0.3–0.4 mm at 10 MPa (seed 14, or `FPZ_CELL_SEED`);
//! elastic bonds (n_b = 50 N/mm).

#[path = "common/fe_beam.rs"]
mod fe_beam;

use fe_beam::FeBeam;
use fpz::bpm::beam_test::{BeamState, BeamTest, BpmControl, LoadingSpec};
use fpz::bpm::contact::ContactLaw;
use fpz::bpm::genesis::{pack_cell, CellSpec, PackedCell};
use fpz::bpm::lab::{elastic_constants, LabSample, LabSpec};
use fpz::bpm::lattice::hexagonal;
use fpz::bpm::neighbours::ContactList;
use fpz::bpm::particles::Particles;
use fpz::bpm::schedule::RateSchedule;
use fpz::bpm::specimen::{fill_beam, BeamSpec, GenesisReport, RectangleSpec, Specimen};

const THICKNESS: f64 = 30.9;
const NOTCH_WIDTH: f64 = 2.0;
const NOTCH_DEPTH: f64 = 3.44;
const DENSITY: f64 = 2.65e-9;
const KN: f64 = 1e4;
const KS: f64 = 2.5e3;

type Args = Vec<f64>;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mode = std::env::args().nth(1).unwrap_or_else(|| "hex".into());
    let args: Args = std::env::args()
        .skip(2)
        .map(|a| a.parse::<f64>())
        .collect::<Result<_, _>>()?;
    match mode.as_str() {
        "hex" => hex_beam(&args),
        "lab" => {
            let height = args.first().copied().unwrap_or(24.0);
            let cell = cell(args.get(1).copied().unwrap_or(500.0) as usize)?;
            let width = args.get(2).copied().unwrap_or(height);
            let strain = args.get(3).copied().unwrap_or(-1e-4);
            lab_both(&cell, width, height, strain).map(|_| ())
        }
        "packed" => packed_beam(&args),
        "drift" => drift(&args),
        "faces" => faces(&args),
        other => Err(format!("unknown mode {other:?} (hex, lab, packed)").into()),
    }
}

/// Elastic bonds; the unbonded contacts frictionless (μ = 0), so that no contact dissipates
/// (with μ = 0.5 a slipping unbonded contact of the released packing counts as "softened" and
/// the lab's elastic test refuses the state).
fn law() -> Result<ContactLaw, String> {
    ContactLaw::new(KN, KS, 50.0, 500.0, 50.0, 0.0)
}

fn cell(count: usize) -> Result<PackedCell, Box<dyn std::error::Error>> {
    let seed = std::env::var("FPZ_CELL_SEED")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(14);
    Ok(pack_cell(
        &CellSpec {
            count,
            r_min: 0.3,
            r_max: 0.4,
            seed,
            pressure: 10.0,
            tolerance: 0.05,
            density: DENSITY,
            max_steps: 2_000_000,
        },
        &ContactLaw::new(KN, KS, 0.069, 0.69, 50.0, 0.0)?,
    )?)
}

/// The cell mirrored about x = y: its x direction becomes y.
fn transposed(cell: &PackedCell) -> PackedCell {
    let mut t = cell.clone();
    t.particles.x.iter_mut().for_each(|x| *x = [x[1], x[0]]);
    t.size = [cell.size[1], cell.size[0]];
    t.contacts = ContactList::new(&t.particles, 0.05 * cell.particles.max_radius());
    t
}

/// E (window), E (grips), ν along y and along x.
fn lab_both(
    cell: &PackedCell,
    width: f64,
    height: f64,
    strain: f64,
) -> Result<[[f64; 3]; 2], Box<dyn std::error::Error>> {
    let spec = RectangleSpec {
        width,
        height,
        gap_tolerance: 3e-4,
        min_contacts: 2,
        density: DENSITY,
        thickness: THICKNESS,
    };
    let mut out = [[0.0; 3]; 2];
    for (k, (label, c)) in [("y", cell.clone()), ("x", transposed(cell))]
        .into_iter()
        .enumerate()
    {
        let sample = LabSample::packed(&c, &spec)?;
        let lab = elastic_constants(&sample, &law()?, &LabSpec::standard(0.4), strain)?;
        println!(
            "lab {width} × {height} mm along {label}, strain {strain:e} ({} disks): E = {:.1} MPa (window), {:.1} MPa (grips), ν = {:.4}",
            sample.particles.len(),
            lab.e,
            lab.e_grip,
            lab.nu
        );
        out[k] = [lab.e, lab.e_grip, lab.nu];
    }
    Ok(out)
}

/// The pin's and supports' radius: 2 mm, or `FPZ_BODY_RADIUS`.
fn loading(span: f64, height: f64, relax_tolerance: f64) -> LoadingSpec {
    let body_radius = std::env::var("FPZ_BODY_RADIUS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(2.0);
    LoadingSpec {
        span,
        height,
        notch_width: NOTCH_WIDTH,
        notch_depth: NOTCH_DEPTH,
        pin_radius: body_radius,
        support_radius: body_radius,
        body_stiffness: None,
        control: BpmControl::PinVelocity,
        rate: 0.5,
        schedule: RateSchedule::default(),
        time_step_factor: 0.5,
        damping: 0.7,
        mass_scale: 1.0,
        skin: 0.03,
        servo_transits: 20.0,
        relax_tolerance,
        relax_steps: 400_000,
    }
}

/// Load by the pin, hold, damp to rest; the state at rest and the bodies' seated x (left
/// support, right support, pin).
fn load_to_rest(
    specimen: Specimen,
    span: f64,
    height: f64,
    relax_tolerance: f64,
) -> Result<(BeamState, [f64; 3], f64), Box<dyn std::error::Error>> {
    let bonds = specimen
        .contacts
        .history
        .iter()
        .filter(|h| h.bonded)
        .count();
    let mut test = BeamTest::new(specimen, law()?, loading(span, height, relax_tolerance))?;
    let h = &test.contacts().history;
    let onset = law()?.softening_onset();
    println!(
        "relaxed in {} steps: bonds {} of {bonds} intact, {} opened (κ > 0), {} softened (κ > δ_0 = {onset:e} mm)",
        test.relax_steps(),
        h.iter().filter(|h| h.bonded).count(),
        h.iter().filter(|h| h.bonded && h.kappa > 0.0).count(),
        h.iter().filter(|h| h.bonded && h.kappa > onset).count()
    );
    test.advance(40_000)?;
    test.set_rate(0.0)?;
    let mut rest = test.advance(5_000)?;
    while rest.unbalanced_force_ratio > 1e-6 && rest.step < 400_000 {
        rest = test.advance(5_000)?;
    }
    println!(
        "BPM: P = {:.3} N (reactions {:.3} N), CMOD = {:.4e} mm, δ_NA = {:.4e} mm, pin = {:.4e} mm, unbalanced {:.1e}, step {}",
        rest.load,
        rest.reactions[0] + rest.reactions[1],
        rest.cmod,
        rest.deflection,
        rest.pin_displacement,
        rest.unbalanced_force_ratio,
        rest.step
    );
    // Each body's force on the beam (N, for the thickness B): a frictionless cylinder pushes
    // along the line from its centre to the touched disk's, so a disk off the body's axis gets
    // a horizontal force.
    let b = test.particles().thickness;
    for (name, body) in ["left support", "right support", "pin"]
        .iter()
        .zip(test.bodies())
    {
        let a = body.action(test.particles());
        println!(
            "  {name} at x = {:.3} mm: force on the beam ({:.3}, {:.3}) N",
            body.centre[0],
            -b * a.on_body[0],
            -b * a.on_body[1]
        );
    }
    let centres = test.bodies().each_ref().map(|b| b.centre[0]);
    // The mouth's opening read at the flanks' faces: u_x of the innermost disk of the bottom
    // layer (bottoms within r_max of the lowest) on each side of the notch, right − left: the
    // FE's CMOD is read at the mouth's corner nodes, the gauge fits u_x over 0–6 r_max beside
    // each flank.
    let (xs, rs) = (test.reference_positions(), &test.particles().radius);
    let lowest = (0..xs.len())
        .map(|q| xs[q][1] - rs[q])
        .fold(f64::INFINITY, f64::min);
    let r_max = test.particles().max_radius();
    let innermost = |side: f64| {
        (0..xs.len())
            .filter(|&q| side * xs[q][0] > 0.0 && xs[q][1] - rs[q] < lowest + r_max)
            .min_by(|&a, &b| (side * xs[a][0]).total_cmp(&(side * xs[b][0])))
    };
    let mut mouth = f64::NAN;
    if let (Some(l), Some(r)) = (innermost(-1.0), innermost(1.0)) {
        let u = |q: usize| test.particles().x[q][0] - xs[q][0];
        mouth = u(r) - u(l);
        println!(
            "  mouth opening between the innermost bottom disks (x = {:.3} / {:.3} mm): {mouth:.4e} mm (gauge CMOD {:.4e} mm, ratio {:.4})",
            xs[l][0],
            xs[r][0],
            rest.cmod,
            rest.cmod / mouth
        );
    }
    println!(
        "  seated span {:.4} mm (nominal {span}), max |F_x|/P = {:.2e}, anchor force {:.3e} N ({:.2e} P)",
        centres[1] - centres[0],
        rest.horizontal_ratio(),
        rest.anchor_force,
        rest.anchor_force / rest.load
    );
    Ok((rest, centres, mouth))
}

/// FE slopes (load–CMOD, load–δ_NA, load–load-node) of the beam, plane stress or strain.
fn fe(
    length: f64,
    height: f64,
    span: f64,
    e: f64,
    nu: f64,
    plane: &str,
) -> Result<[f64; 3], Box<dyn std::error::Error>> {
    fe_notch(
        length,
        height,
        span,
        [NOTCH_DEPTH, NOTCH_WIDTH],
        e,
        nu,
        plane,
    )
}

/// [`fe`] with the notch's depth and width.
fn fe_notch(
    length: f64,
    height: f64,
    span: f64,
    [notch_depth, notch_width]: [f64; 2],
    e: f64,
    nu: f64,
    plane: &str,
) -> Result<[f64; 3], Box<dyn std::error::Error>> {
    let beam = FeBeam {
        length,
        height,
        span,
        notch_depth,
        notch_width,
        thickness: THICKNESS,
    };
    fe_beam::slopes(&beam, e, nu, plane)
}

/// P/CMOD, P/δ_NA, P/δ_pin (N/mm).
fn slopes(rest: &BeamState) -> [f64; 3] {
    [
        rest.load / rest.cmod,
        rest.load / rest.deflection,
        rest.load / rest.pin_displacement,
    ]
}

fn table(rest: &BeamState, rows: &[(String, [f64; 3])]) {
    let bpm = slopes(rest);
    for (label, fe) in rows {
        println!("FE {label}:");
        for (k, name) in ["load–CMOD", "load–δ_NA", "load–pin travel"]
            .iter()
            .enumerate()
        {
            println!(
                "  {name}: BPM {:.4e}, FE {:.4e}, BPM/FE {:.4}",
                bpm[k],
                fe[k],
                bpm[k] / fe[k]
            );
        }
    }
}

/// The hexagonal beam: rows along x, centred on x = 0, bottom row touching y = 0, the notch's
/// intersecting disks removed.
fn hex_beam(args: &Args) -> Result<(), Box<dyn std::error::Error>> {
    let arg = |k: usize, d: f64| args.get(k).copied().unwrap_or(d);
    let (length, height, span, r) = (arg(0, 48.0), arg(1, 24.0), arg(2, 44.0), arg(3, 0.35));
    let d = 2.0 * r;
    let dy = d * 3f64.sqrt() / 2.0;
    let columns = ((length - 2.0 * r - 0.5 * d) / d).floor() as usize + 1;
    let rows = ((height - 2.0 * r) / dy).floor() as usize + 1;
    let h = (rows - 1) as f64 * dy + 2.0 * r;
    let l = (columns - 1) as f64 * d + 0.5 * d + 2.0 * r;
    let centres: Vec<[f64; 2]> = hexagonal(columns, rows, r)
        .into_iter()
        .map(|x| [x[0] + r - 0.5 * l, x[1] + r])
        .filter(|x| !(x[0].abs() < 0.5 * NOTCH_WIDTH + r && x[1] < NOTCH_DEPTH + r))
        .collect();
    let n = centres.len();
    // The notch as cut from the lattice: its ceiling (the lowest disk bottom with |x| < w/2)
    // and flanks (the innermost disk edges below the nominal depth).
    let ceiling = centres
        .iter()
        .filter(|x| x[0].abs() < 0.5 * NOTCH_WIDTH)
        .map(|x| x[1] - r)
        .fold(f64::INFINITY, f64::min);
    let flank = |side: f64| {
        centres
            .iter()
            .filter(|x| side * x[0] > 0.0 && x[1] < NOTCH_DEPTH)
            .map(|x| side * x[0] - r)
            .fold(f64::INFINITY, f64::min)
    };
    let cut = [ceiling, flank(-1.0) + flank(1.0)];
    println!(
        "notch as cut: depth {:.4} mm, width {:.4} mm (nominal {NOTCH_DEPTH} × {NOTCH_WIDTH})",
        cut[0], cut[1]
    );
    let particles = Particles::new(centres, vec![r; n], DENSITY, THICKNESS)?;
    let mut contacts = ContactList::new(&particles, 0.03);
    let bonds = contacts.bond_within(&particles, 1e-9 * r);
    let e = 2.0 * 3f64.sqrt() * KN * (KN + KS) / (3.0 * KN + KS);
    let nu = (KN - KS) / (3.0 * KN + KS);
    println!(
        "hex beam {l:.3} × {h:.3} mm, span {span}, r = {r}: {n} disks, {bonds} bonds; closed form E = {e:.1} MPa, ν = {nu:.5}"
    );
    let specimen = Specimen {
        particles,
        contacts,
        report: GenesisReport {
            particles: n,
            touching: bonds,
            bonds,
            floaters: 0,
            passes: 0,
            porosity: 0.0,
            coordination: 2.0 * bonds as f64 / n as f64,
        },
        solid_fraction: std::f64::consts::PI / (2.0 * 3f64.sqrt()),
    };
    // Unstressed at the start: the unbalanced-force ratio is round-off over round-off, so the
    // initial relaxation is skipped (tolerance 1).
    let (rest, centres, mouth) = load_to_rest(specimen, span, h, 1.0)?;
    let seated = centres[1] - centres[0];
    let stress = fe_notch(l, h, seated, cut, e, nu, "stress")?;
    let nominal = fe(l, h, seated, e, nu, "stress")?;
    let rows = vec![
        (
            format!("plane stress, seated span {seated:.4}, notch as cut"),
            stress,
        ),
        (
            format!("plane stress, seated span {seated:.4}, nominal notch"),
            nominal,
        ),
        (
            format!("plane strain, seated span {seated:.4}"),
            fe(l, h, seated, e, nu, "strain")?,
        ),
    ];
    table(&rest, &rows);
    // One line of JSON for validation/bpm-beam-fe.
    let bpm = slopes(&rest);
    println!(
        "JSON {{\"disks\": {n}, \"bonds\": {bonds}, \"radius_mm\": {r}, \"E_MPa\": {e}, \"nu\": {nu}, \
         \"span_nominal_mm\": {span}, \"span_seated_mm\": {seated}, \"pin_x_mm\": {}, \
         \"load_N\": {}, \"reactions_N\": {}, \"unbalanced_ratio\": {}, \"horizontal_ratio\": {}, \
         \"anchor_to_load\": {}, \"notch_cut_mm\": [{}, {}], \"bpm_mouth_slope\": {}, \
         \"bpm_slopes\": [{}, {}, {}], \
         \"fe_slopes\": [{}, {}, {}], \"fe_nominal_notch_slopes\": [{}, {}, {}]}}",
        centres[2],
        rest.load,
        rest.reactions[0] + rest.reactions[1],
        rest.unbalanced_force_ratio,
        rest.horizontal_ratio(),
        rest.anchor_force / rest.load,
        cut[0],
        cut[1],
        rest.load / mouth,
        bpm[0],
        bpm[1],
        bpm[2],
        stress[0],
        stress[1],
        stress[2],
        nominal[0],
        nominal[1],
        nominal[2]
    );
    Ok(())
}

fn packed_beam(args: &Args) -> Result<(), Box<dyn std::error::Error>> {
    let arg = |k: usize, d: f64| args.get(k).copied().unwrap_or(d);
    let (length, height, span) = (arg(0, 48.0), arg(1, 24.0), arg(2, 44.0));
    let cell = cell(arg(3, 500.0) as usize)?;
    let [y, x] = lab_both(&cell, height, height, -1e-4)?;
    let specimen = fill_beam(
        &cell,
        &BeamSpec {
            length,
            height,
            notch_width: NOTCH_WIDTH,
            notch_depth: NOTCH_DEPTH,
            gap_tolerance: 3e-4,
            min_contacts: 2,
            density: DENSITY,
            thickness: THICKNESS,
        },
    )?;
    println!("packed beam: {} disks", specimen.report.particles);
    let (rest, centres, _) = load_to_rest(specimen, span, height, 1e-5)?;
    let seated = centres[1] - centres[0];
    let mut rows = Vec::new();
    for (label, c) in [("y", y), ("x", x)] {
        rows.push((
            format!("E_{label} window {:.0}, seated span {seated:.4}", c[0]),
            fe(length, height, seated, c[0], c[2], "stress")?,
        ));
        rows.push((
            format!("E_{label} grips {:.0}, seated span {seated:.4}", c[1]),
            fe(length, height, seated, c[1], c[2], "stress")?,
        ));
    }
    table(&rest, &rows);
    Ok(())
}

/// The packed beam held unloaded: what the gauges read without load.
fn drift(args: &Args) -> Result<(), Box<dyn std::error::Error>> {
    let arg = |k: usize, d: f64| args.get(k).copied().unwrap_or(d);
    let (length, height, span) = (arg(0, 48.0), arg(1, 24.0), arg(2, 44.0));
    let cell = cell(arg(3, 500.0) as usize)?;
    let relax_tolerance = arg(4, 1e-5);
    let specimen = fill_beam(
        &cell,
        &BeamSpec {
            length,
            height,
            notch_width: NOTCH_WIDTH,
            notch_depth: NOTCH_DEPTH,
            gap_tolerance: 3e-4,
            min_contacts: 2,
            density: DENSITY,
            thickness: THICKNESS,
        },
    )?;
    let mut test = BeamTest::new(specimen, law()?, loading(span, height, relax_tolerance))?;
    test.set_rate(0.0)?;
    for _ in 0..10 {
        let s = test.advance(5_000)?;
        println!(
            "step {}: P = {:.4} N, CMOD = {:.4e} mm, δ_NA = {:.4e} mm, pin = {:.4e} mm, unbalanced {:.1e}",
            s.step, s.load, s.cmod, s.deflection, s.pin_displacement, s.unbalanced_force_ratio
        );
    }
    Ok(())
}

/// The face layers and the notch of the packed beam (no loading).
fn faces(args: &Args) -> Result<(), Box<dyn std::error::Error>> {
    let arg = |k: usize, d: f64| args.get(k).copied().unwrap_or(d);
    let (length, height, span) = (arg(0, 48.0), arg(1, 24.0), arg(2, 44.0));
    let cell = cell(arg(3, 500.0) as usize)?;
    let specimen = fill_beam(
        &cell,
        &BeamSpec {
            length,
            height,
            notch_width: NOTCH_WIDTH,
            notch_depth: NOTCH_DEPTH,
            gap_tolerance: 3e-4,
            min_contacts: 2,
            density: DENSITY,
            thickness: THICKNESS,
        },
    )?;
    let p = &specimen.particles;
    let phi_m = specimen.solid_fraction;
    // φ(y) over |x| ∈ [w/2 + 1, S/2] (beside the notch, inside the span): each disk's area
    // split over the strips by its centre (strips of 0.4 mm ≈ a disk's radius).
    let strip = 0.4;
    let strips = (height / strip).ceil() as usize;
    let mut area = vec![0.0; strips];
    let (x_in, x_out) = (0.5 * NOTCH_WIDTH + 1.0, 0.5 * span);
    for (x, r) in p.x.iter().zip(&p.radius) {
        if x[0].abs() >= x_in && x[0].abs() <= x_out && x[1] >= 0.0 && x[1] < height {
            area[(x[1] / strip) as usize] += std::f64::consts::PI * r * r;
        }
    }
    let band = 2.0 * (x_out - x_in);
    let phi: Vec<f64> = area.iter().map(|a| a / (band * strip)).collect();
    let show = |k: usize| format!("{:.3}", phi[k] / phi_m);
    println!(
        "{} disks; φ_m = {phi_m:.4}; φ/φ_m from the bottom: {} … top: {}",
        p.len(),
        (0..4).map(show).collect::<Vec<_>>().join(" "),
        (strips - 4..strips).map(show).collect::<Vec<_>>().join(" ")
    );
    // Second moment of the relative stiffness φ/φ_m about its centroid (per unit width).
    let y = |k: usize| (k as f64 + 0.5) * strip;
    let w: Vec<f64> = phi.iter().map(|f| f / phi_m).collect();
    let total: f64 = w.iter().sum::<f64>() * strip;
    let centroid = (0..strips).map(|k| w[k] * y(k)).sum::<f64>() * strip / total;
    let second = (0..strips)
        .map(|k| w[k] * ((y(k) - centroid).powi(2) + strip * strip / 12.0))
        .sum::<f64>()
        * strip;
    let nominal = height.powi(3) / 12.0;
    println!(
        "E ∝ φ: area {:.4} of H, centroid {centroid:.3} mm (H/2 = {}), second moment {:.4} of H³/12",
        total / height,
        0.5 * height,
        second / nominal
    );
    // The notch as cut: the ceiling (lowest disk bottom with |x| < w/2) and the flanks.
    let ceiling =
        p.x.iter()
            .zip(&p.radius)
            .filter(|(x, _)| x[0].abs() < 0.5 * NOTCH_WIDTH)
            .map(|(x, r)| x[1] - r)
            .fold(f64::INFINITY, f64::min);
    let flank = |side: f64| {
        p.x.iter()
            .zip(&p.radius)
            .filter(|(x, _)| side * x[0] > 0.0 && x[1] < NOTCH_DEPTH)
            .map(|(x, r)| side * x[0] - r)
            .fold(f64::INFINITY, f64::min)
    };
    let bottom =
        p.x.iter()
            .zip(&p.radius)
            .map(|(x, r)| x[1] - r)
            .fold(f64::INFINITY, f64::min);
    println!(
        "notch as cut: ceiling at y = {ceiling:.3} mm (nominal {NOTCH_DEPTH}), flanks at x = −{:.3} / {:.3} mm (nominal ∓{}), lowest disk bottom {bottom:.3} mm",
        flank(-1.0),
        flank(1.0),
        0.5 * NOTCH_WIDTH
    );
    Ok(())
}
