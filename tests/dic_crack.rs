// TEST GOAL: the opening of a 0.15 px crack measured from one-sided regions at the known crack
//   line (issue 6): noise-free (8-bit rounding only), every fully open row within 5 mpx of the
//   imposed opening; at 1 % noise the row scatter as the Gauss–Newton prediction says and the
//   mean over the fully open rows within 5 mpx; the tip within one grid step (10 px). With the
//   quadratic shape on each side (issue 16): the rows behind the tip are its projection of the
//   field within 4 predicted std, and near the tip that projection's bias is at most half the
//   affine one's.
// SETUP: 300 × 1000 px 8-bit synthetic images (5 px speckles, 0.015 spots/px²). Crack along
//   x = 150.4 from its tip at y = 150 down to the bottom edge, field u_x = w θ/(2π),
//   θ = atan2(X − 150.4, 150 − Y) (a Volterra dislocation): the jump is exactly w = 0.15 px on
//   the whole crack, the field is smooth elsewhere; rendered at exactly back-mapped positions
//   (the open gap at the background level). Grid DIC (IC-GN, 31 px subsets, 10 px step) in a band
//   around the line for the initial guesses, then the default stations: every 10 px, regions
//   61 px along the line, 61 px deep, 4 px gap.
// REFERENCES:
//   * the imposed w = 0.15 px and tip y = 150 (renderer ground truth);
//   * the row std: Var(opening) = 2σ² Σ± eᵀH±⁻¹e (Gauss–Newton error propagation; Wang, Sutton
//     et al. 2009, "Quantitative error assessment in pattern matching", Exp. Mech.), σ the noise
//     std, or for noise-free 8-bit images the rounding noise σ = 1/√12 grey levels; the std of
//     the mean over stations from the same propagation with the overlap of their regions;
//   * the bias of the affine extrapolation near the tip: the Gauss–Newton projection of the
//     imposed field onto each side's affine warp (`projected_profile`, computed from the field
//     formula and the reference image only, not from the measurement).
// WHY THESE ROWS: the dislocation field on each side, u_x = ±w/2 − (w/2π) atan(d/L) at distance
//   d from the line and L below the tip, is curved over a region unless L ≫ its depth: the
//   affine extrapolation is 17 mpx low at L = 33, 1 mpx at L = 93. "Fully open" rows are those
//   with L ≥ 2 (gap + depth) = 130 px (predicted bias ≤ 1 mpx, asserted); nearer the tip
//   (from one half region length on) the test asserts the measurement equals the projected
//   field within the same 5 mpx.
// WHY THE 1 % BOUND IS ON THE MEAN: the predicted row std at 1 % noise is ≈ 11 mpx with these
//   regions (≈ 25 mpx with 31 × 31 px half subsets; even faces known to translate rigidly, i.e.
//   no strain to fit, give ≈ 10 mpx from 31 × 31 px per side), so a per-row 5 mpx bound is beyond
//   the information in the image. The mean over the fully open rows of one image pair has a
//   predicted std of ≈ 3 mpx; four noise realisations bring it to ≈ 1.6 mpx so that the 5 mpx
//   bound is a ≥ 3σ test (the predicted std is asserted, so the test cannot pass vacuously).
// THE TIP: a least-squares step fit (`tip_position_fit`) to finer stations (21 px along, every
//   5 px): the tip's std is ≈ along × row std / w, ≈ 3 px at 1 % noise here (≈ 4.5 px with the
//   61 px default stations, where a threshold crossing of single stations is noisier still).

use fpz::dic::bspline::BSpline;
use fpz::dic::crack_line::{
    mean_noise_gain, opening_profile, projected_profile, tip_position_fit, CrackLine,
    SplitSettings, Station,
};
use fpz::dic::propagate::{correlate_splines, DicField, DicSettings};
use fpz::dic::quality::Status;
use fpz::dic::render::{pattern_for, render, Camera};
use fpz::dic::speckle::SpeckleSpec;
use fpz::dic::synth_field::AnalyticField;

const W: f64 = 0.15;
const X_LINE: f64 = 150.4;
const Y_TIP: f64 = 150.0;
const WIDTH: usize = 300;
const HEIGHT: usize = 1000;

fn field() -> AnalyticField {
    AnalyticField::Crack {
        x_line: X_LINE,
        y_tip: Y_TIP,
        opening: W,
    }
}

/// From the mouth (bottom, one half region length above the edge) to above the tip.
fn line() -> CrackLine {
    CrackLine {
        a: [X_LINE, (HEIGHT - 31) as f64],
        b: [X_LINE, 16.0],
    }
}

/// The B-splines of the reference and current image and the grid DIC (initial guesses) for one
/// noise realisation.
fn images(noise: f64, seed: u64) -> (BSpline, BSpline, DicField) {
    let mut cam = Camera::new(WIDTH, HEIGHT);
    let pat = pattern_for(&cam, &SpeckleSpec::default(), 20.0);
    cam.noise = noise;
    cam.noise_seed = 2 * seed + 1;
    let f = render(&pat, None, &cam);
    cam.noise_seed = 2 * seed + 2;
    let g = render(&pat, Some(&field()), &cam);
    let (fs, gs) = (BSpline::new(&f), BSpline::new(&g));
    let grid = correlate_splines(
        &f,
        &g,
        &fs,
        &gs,
        &DicSettings {
            roi: Some([90, 0, 210, HEIGHT - 1]),
            ..DicSettings::default()
        },
    )
    .unwrap();
    (fs, gs, grid)
}

/// The profiles for one noise realisation: the default stations and the finer tip stations
/// (21 px along, every 5 px), and the reference B-spline.
fn profile(noise: f64, seed: u64) -> (BSpline, Vec<Station>, Vec<Station>) {
    let (fs, gs, grid) = images(noise, seed);
    let st = opening_profile(
        &fs,
        &gs,
        255.0,
        &line(),
        Some(&grid),
        &SplitSettings::default(),
    );
    let tip = opening_profile(&fs, &gs, 255.0, &line(), Some(&grid), &tip_settings());
    (fs, st, tip)
}

/// Stations for the tip: the tip's std is ≈ along × (row std) / w, and the row std ∝
/// 1/√(along · depth), so short, deep regions locate it best.
fn tip_settings() -> SplitSettings {
    SplitSettings {
        along: 21.0,
        spacing: 5.0,
        ..SplitSettings::default()
    }
}

/// Distance below the tip.
fn below_tip(s: &Station) -> f64 {
    s.y - Y_TIP
}

fn fully_open(s: &Station) -> bool {
    let set = SplitSettings::default();
    below_tip(s) >= 2.0 * (set.gap + set.depth)
}

fn behind_tip(s: &Station) -> bool {
    below_tip(s) >= 0.5 * SplitSettings::default().along + 1.0
}

/// The tip by the step fit to the tip stations.
fn tip_y(st: &[Station]) -> f64 {
    line().a[1] - tip_position_fit(st, tip_settings().along).expect("tip")
}

#[test]
fn crack_opening_noise_free() {
    let sigma = 1.0 / 12f64.sqrt();
    let (fs, st, tip) = profile(0.0, 0);
    let set = SplitSettings::default();
    let proj = projected_profile(&fs, &line(), &set, &field());
    let (mut worst_open, mut worst_proj, mut z2, mut n_open, mut n_behind) =
        (0.0f64, 0.0f64, 0.0, 0, 0);
    let (mut sd_max, mut sd_sum) = (0.0f64, 0.0);
    for (s, pr) in st.iter().zip(&proj) {
        if !behind_tip(s) {
            continue;
        }
        assert_eq!(s.status, Status::Ok, "station at y = {}", s.y);
        let sd = s.noise_gain * sigma;
        sd_max = sd_max.max(sd);
        sd_sum += sd;
        let e_proj = s.opening - pr[0];
        worst_proj = worst_proj.max(e_proj.abs());
        z2 += (e_proj / sd).powi(2);
        n_behind += 1;
        // The measurement is the projected field plus rounding noise, at every row behind the tip.
        assert!(
            e_proj.abs() <= 5e-3,
            "y = {}: opening {:.2} mpx, projected field {:.2} mpx",
            s.y,
            s.opening * 1e3,
            pr[0] * 1e3
        );
        if fully_open(s) {
            n_open += 1;
            assert!(
                (pr[0] - W).abs() <= 1e-3,
                "y = {}: predicted affine bias {:.2} mpx",
                s.y,
                (pr[0] - W) * 1e3
            );
            worst_open = worst_open.max((s.opening - W).abs());
            assert!(
                (s.opening - W).abs() <= 5e-3,
                "fully open row y = {}: opening {:.2} mpx (true 150)",
                s.y,
                s.opening * 1e3
            );
        }
    }
    let rms_z = (z2 / n_behind as f64).sqrt();
    println!(
        "noise-free: {n_open} fully open rows, worst error {:.2} mpx; {n_behind} rows behind the \
         tip, worst error against the projected field {:.2} mpx, predicted rounding-noise std \
         {:.2} mpx (max {:.2}), rms(error / predicted std) {rms_z:.2}",
        worst_open * 1e3,
        worst_proj * 1e3,
        sd_sum / n_behind as f64 * 1e3,
        sd_max * 1e3
    );
    assert!(n_open >= 60, "{n_open} fully open rows");
    // 5 mpx is ≥ 3.3 predicted std of the rounding noise on every row (≈ 4 on average).
    let sd_mean_row = sd_sum / n_behind as f64;
    assert!(
        sd_max <= 1.5e-3 && sd_mean_row <= 1.3e-3,
        "predicted row std: max {sd_max}, mean {sd_mean_row}"
    );
    // Systematic errors (interpolation at the gap) stay below the rounding noise.
    assert!(
        rms_z <= 1.5,
        "row errors exceed the noise prediction: {rms_z}"
    );
    // Ahead of the tip, beyond one half region length, the jump vanishes: the measurement is the
    // projected (continuous) field within 4 predicted std.
    for (s, pr) in st.iter().zip(&proj) {
        if s.y <= Y_TIP - 0.5 * set.along - 1.0 && s.status == Status::Ok {
            let sd = s.noise_gain * sigma;
            assert!(
                (s.opening - pr[0]).abs() <= 4.0 * sd,
                "ahead of the tip, y = {}: opening {:.2} mpx, projected {:.2} mpx",
                s.y,
                s.opening * 1e3,
                pr[0] * 1e3
            );
        }
    }
    let y_tip = tip_y(&tip);
    println!("noise-free: tip at y = {y_tip:.2} (true {Y_TIP})");
    assert!((y_tip - Y_TIP).abs() <= 10.0);
}

#[test]
fn crack_opening_one_percent_noise() {
    const SIGMA: f64 = 2.55;
    const REALISATIONS: u64 = 4;
    let set = SplitSettings::default();
    let (mut z2, mut nz, mut zmax) = (0.0, 0usize, 0.0f64);
    let (mut sum_open, mut n_open) = (0.0, 0usize);
    let mut sd_row = 0.0;
    let mut sd_mean2 = 0.0;
    for seed in 1..=REALISATIONS {
        let (fs, st, tip) = profile(SIGMA, seed);
        let proj = projected_profile(&fs, &line(), &set, &field());
        let mut open_idx = Vec::new();
        for (k, (s, pr)) in st.iter().zip(&proj).enumerate() {
            if !behind_tip(s) {
                continue;
            }
            assert_eq!(s.status, Status::Ok, "station at y = {}", s.y);
            let sd = s.noise_gain * SIGMA;
            let z = (s.opening - pr[0]) / sd;
            z2 += z * z;
            zmax = zmax.max(z.abs());
            nz += 1;
            if fully_open(s) {
                open_idx.push(k);
                sum_open += s.opening;
                n_open += 1;
                sd_row += sd;
            }
        }
        // Std of this realisation's mean over its fully open rows (overlapping regions).
        let g = mean_noise_gain(&fs, &line(), &set, &open_idx) * SIGMA;
        sd_mean2 += g * g;
        let y_tip = tip_y(&tip);
        println!("1 % noise, realisation {seed}: tip at y = {y_tip:.2} (true {Y_TIP})");
        assert!((y_tip - Y_TIP).abs() <= 10.0);
    }
    let mean = sum_open / n_open as f64;
    let sd_mean = sd_mean2.sqrt() / REALISATIONS as f64;
    let rms_z = (z2 / nz as f64).sqrt();
    println!(
        "1 % noise: {REALISATIONS} realisations, mean opening over {n_open} fully open rows \
         {:.2} mpx (true 150, predicted std of the mean {:.2} mpx), predicted row std {:.2} mpx, \
         {nz} rows behind the tip: rms(error / predicted std) {rms_z:.2}, max {zmax:.2}",
        mean * 1e3,
        sd_mean * 1e3,
        sd_row / n_open as f64 * 1e3
    );
    // The 5 mpx bound on the mean is a ≥ 3σ test.
    assert!(sd_mean <= 5e-3 / 3.0, "predicted std of the mean {sd_mean}");
    assert!((mean - W).abs() <= 5e-3, "mean opening {mean}");
    // The row scatter is the predicted one: rows within 10 px share 5/6 of their pixels, so the
    // ≈ 280 rows are ≈ 50 independent samples (rms within ± 0.2 of 1 at 2σ).
    assert!((0.75..=1.25).contains(&rms_z), "rms(z) = {rms_z}");
    assert!(zmax <= 4.5, "max |z| = {zmax}");
}

/// The quadratic shape function on each side (issue 16), noise-free: every row behind the tip
/// is the quadratic projection of the field within 4 predicted std of the rounding noise; near
/// the tip (from one half region length behind it to 1.5 region depths) that projection is
/// closer to the true jump than the affine one, whose one-sided extrapolation cannot follow
/// the field's curvature there.
#[test]
fn crack_opening_noise_free_quadratic() {
    let sigma = 1.0 / 12f64.sqrt();
    let (fs, gs, grid) = images(0.0, 0);
    let quad = SplitSettings {
        shape: fpz::dic::shape_function::ShapeFunction::Quadratic,
        ..SplitSettings::default()
    };
    let st = opening_profile(&fs, &gs, 255.0, &line(), Some(&grid), &quad);
    let proj_q = projected_profile(&fs, &line(), &quad, &field());
    let proj_a = projected_profile(&fs, &line(), &SplitSettings::default(), &field());
    let (mut worst_z, mut n, mut sd_sum) = (0.0f64, 0, 0.0);
    let (mut bias_a, mut bias_q, mut n_near) = (0.0f64, 0.0f64, 0);
    for ((s, pq), pa) in st.iter().zip(&proj_q).zip(&proj_a) {
        if !behind_tip(s) {
            continue;
        }
        assert_eq!(s.status, Status::Ok, "station at y = {}", s.y);
        let sd = s.noise_gain * sigma;
        worst_z = worst_z.max(((s.opening - pq[0]) / sd).abs());
        sd_sum += sd;
        n += 1;
        if !fully_open(s) {
            bias_a = bias_a.max((pa[0] - W).abs());
            bias_q = bias_q.max((pq[0] - W).abs());
            n_near += 1;
        }
    }
    println!(
        "quadratic sides, noise-free: {n} rows behind the tip, predicted rounding-noise std \
         {:.2} mpx, worst |error − projected| / std {worst_z:.2}; {n_near} rows near the tip: \
         worst projected bias affine {:.2} mpx, quadratic {:.2} mpx",
        sd_sum / n as f64 * 1e3,
        bias_a * 1e3,
        bias_q * 1e3
    );
    assert!(worst_z <= 4.0, "{worst_z}");
    assert!(
        n_near >= 5 && bias_q <= 0.5 * bias_a,
        "{bias_q} vs {bias_a}"
    );
}
