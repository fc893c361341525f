//! The sub-pixel bias figure (bias in mpx over the imposed sub-pixel shift), for the README's
//! peak-locking figure; drawn by the chart layer ([`crate::output::chart`]).

use crate::output::chart::{Axis, Chart, Series};

/// One named curve: (shift px, bias px) points and a stroke colour.
pub struct Curve<'a> {
    pub name: &'a str,
    pub colour: &'a str,
    pub points: &'a [(f64, f64)],
}

/// The SVG text of the curves (x: imposed shift 0–1 px; y: bias in mpx, a symmetric range
/// ±⌈max(|bias|, 2 mpx)⌉ with the zero line drawn).
pub fn bias_svg(title: &str, curves: &[Curve]) -> String {
    let ymax = curves
        .iter()
        .flat_map(|c| c.points.iter().map(|p| (p.1 * 1e3).abs()))
        .fold(2.0f64, f64::max)
        .ceil();
    let mut chart = Chart::on(
        title,
        Axis::linear("imposed sub-pixel shift (px)").range(0.0, 1.0),
        Axis::linear("bias (mpx)").range(-ymax, ymax),
    )
    .with(Series::line("", [[0.0, 0.0], [1.0, 0.0]]).colour("#888"));
    for c in curves {
        chart = chart.with(
            Series::line(c.name, c.points.iter().map(|&(x, b)| [x, b * 1e3])).colour(c.colour),
        );
    }
    chart.svg()
}
