//! `study.svg`: error against wall time, log–log, two panels (peak-load error, post-peak curve
//! RMS), one colour per series (each point's tooltip names its run), the Pareto front as a
//! dashed line through ringed points. Drawn by the chart layer ([`crate::output::chart`]).
//! Errors below 1e-6 (the reference run's own curve RMS is 0) are drawn at 1e-6.

use super::table::{Row, Table};
use crate::output::chart::{Axis, Chart, Figure, Mark, Series, PALETTE};

const FLOOR: f64 = 1e-6;

/// One panel: every run with a wall time and an error, coloured by its series.
fn panel(
    title: &str,
    rows: &[Row],
    err: &dyn Fn(&Row) -> Option<f64>,
    on_front: &dyn Fn(&Row) -> bool,
    series: &[String],
) -> Chart {
    let pts: Vec<(f64, f64, &Row)> = rows
        .iter()
        .filter_map(|r| Some((r.wall_s?, err(r)?.abs().max(FLOOR), r)))
        .filter(|p| p.0 > 0.0)
        .collect();
    let mut front: Vec<[f64; 2]> = pts
        .iter()
        .filter(|p| on_front(p.2))
        .map(|p| [p.0, p.1])
        .collect();
    front.sort_by(|a, b| a[0].total_cmp(&b[0]));
    let mut chart = Chart::on(
        title,
        Axis::log("wall time per run (s)"),
        Axis::log("relative error"),
    )
    .with(
        Series::line("", front.clone())
            .mark(Mark::DashedLine)
            .colour("#000"),
    );
    for (k, name) in series.iter().enumerate() {
        let mine: Vec<&(f64, f64, &Row)> = pts
            .iter()
            .filter(|p| p.2.spec.series.name() == *name)
            .collect();
        chart = chart.with(
            Series::line(name.clone(), mine.iter().map(|p| [p.0, p.1]))
                .mark(Mark::Circle {
                    radius: 3.5,
                    filled: true,
                })
                .colour(PALETTE[k % PALETTE.len()])
                .tips(
                    mine.iter()
                        .map(|p| format!("{} — {:.3e} s, {:.3e}", p.2.id, p.0, p.1))
                        .collect(),
                ),
        );
    }
    let ring = Mark::Circle {
        radius: 6.5,
        filled: false,
    };
    chart.with(Series::line("", front).mark(ring).colour("#000"))
}

/// The whole SVG document.
pub fn svg(t: &Table) -> String {
    let mut series: Vec<String> = Vec::new();
    for r in &t.rows {
        let n = r.spec.series.name();
        if !series.contains(&n) {
            series.push(n);
        }
    }
    let peak = panel(
        "peak-load error vs. the reference",
        &t.rows,
        &|r| Some(r.peak_load_err),
        &|r| r.pareto_peak,
        &series,
    );
    let curve = panel(
        "post-peak curve RMS / peak load",
        &t.rows,
        &|r| r.curve_rms,
        &|r| r.pareto_curve,
        &series,
    );
    Figure::row(vec![peak, curve], (460.0, 340.0))
        .note(
            "ringed, dashed: Pareto front (no run is both faster and more accurate); errors below 1e-6 drawn at 1e-6",
        )
        .svg()
}
