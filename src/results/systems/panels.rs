//! The figures of `fpz systems`: one panel per line in the style of the seed's Fig. 2 (Δu_x
//! against x from the first state to the second, FE as a line, BPM bins as filled dots, DIC as
//! hollow circles), and the load–CMOD curves of the three systems.

use crate::output::chart::{Chart, Mark, Series, PALETTE};
use crate::results::field_sampler::Sampler;
use crate::results::measured::MeasuredField;
use crate::results::profiles::{sample_line, Line};
use crate::results::run_dir::RunDir;
use crate::results::states::Increment;

/// The series colours: FE, BPM, DIC.
pub const COLOURS: [&str; 3] = [PALETTE[0], PALETTE[1], PALETTE[2]];

/// The x window of a panel: `xrange`, else the x span of the DIC points `idx` (± 1 mm if they
/// hold one x).
pub fn window(dic: &MeasuredField, idx: &[usize], xrange: Option<(f64, f64)>) -> (f64, f64) {
    if let Some(r) = xrange {
        return r;
    }
    let (lo, hi) = idx
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &i| {
            (a.min(dic.xy[i][0]), b.max(dic.xy[i][0]))
        });
    if lo < hi {
        (lo, hi)
    } else if lo.is_finite() {
        (lo - 1.0, lo + 1.0)
    } else {
        (-10.0, 10.0)
    }
}

/// The panel of line y over [lo, hi]: the FE increment sampled at 400 points, the BPM's bin
/// centres `bpm_idx` of `bpm` and the DIC points `dic_idx`, Δu_x in µm.
#[allow(clippy::too_many_arguments)]
pub fn panel(
    title: String,
    y: f64,
    (lo, hi): (f64, f64),
    fe: (&Sampler, &Increment),
    bpm: (&MeasuredField, &[usize]),
    dic: (&MeasuredField, &[usize]),
) -> String {
    let spacing = ((hi - lo) / 400.0).max(1e-6);
    let fe_pts = sample_line(fe.0, &fe.1.du, Line::Horizontal(y), lo, hi, spacing);
    let points = |f: &MeasuredField, idx: &[usize]| {
        let mut p: Vec<[f64; 2]> = idx
            .iter()
            .map(|&i| [f.xy[i][0], 1e3 * f.du[i][0]])
            .filter(|p| p[0] >= lo && p[0] <= hi)
            .collect();
        p.sort_by(|a, b| a[0].total_cmp(&b[0]));
        p
    };
    let mut chart = Chart::new(title, "x (mm)", "Δu_x (µm)");
    chart.series = vec![
        Series::line("FE", fe_pts.iter().map(|p| [p.x, 1e3 * p.dux])).colour(COLOURS[0]),
        Series::points("BPM", points(bpm.0, bpm.1))
            .mark(Mark::Circle {
                radius: 2.5,
                filled: true,
            })
            .colour(COLOURS[1]),
        Series::points("DIC", points(dic.0, dic.1)).colour(COLOURS[2]),
    ];
    chart.svg()
}

/// The load–CMOD curves of the FE and BPM runs (their `curve.csv`) and DIC's record if given.
pub fn load_cmod(fe: &RunDir, bpm: &RunDir, dic_curve: Option<&[[f64; 2]]>) -> String {
    let curve = |r: &RunDir| -> Vec<[f64; 2]> {
        r.curve
            .iter()
            .filter_map(|c| c.cmod_mm.map(|m| [m, c.load_n.abs()]))
            .collect()
    };
    let mut chart = Chart::new("Load against CMOD", "CMOD (mm)", "load (N)")
        .with(Series::line("FE", curve(fe)).colour(COLOURS[0]))
        .with(Series::line("BPM", curve(bpm)).colour(COLOURS[1]));
    if let Some(d) = dic_curve {
        chart = chart.with(Series::points("DIC", d.to_vec()).colour(COLOURS[2]));
    }
    chart.svg()
}
