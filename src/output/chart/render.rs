//! Drawing a [`Figure`] as SVG text: per panel a frame, grid lines at the ticks, tick labels,
//! the title, the axis labels and the series; then the legend and the notes.
//!
//! Panel layout (px): margins left 72, right 16, top 36, bottom 48 around the plot area; a
//! value maps to x = left + u_x·width, y = top + (1 − u_y)·height with u from
//! [`Mapped::unit`]. Text widths are estimated at 7 px per character (12 px sans-serif).

use std::fmt::Write as _;

use super::axis::Mapped;
use super::{Chart, Figure, Legend, Mark, Series, PALETTE};
use crate::output::xml::escape;

const MARGIN: (f64, f64, f64, f64) = (72.0, 16.0, 36.0, 48.0); // left, right, top, bottom
const ROW: f64 = 18.0;
const CHAR_WIDTH: f64 = 7.0;

/// The plot area of one panel and its two axes.
struct Plot {
    left: f64,
    top: f64,
    width: f64,
    height: f64,
    x: Mapped,
    y: Mapped,
}

impl Plot {
    fn new(chart: &Chart, x0: f64, (w, h): (f64, f64)) -> Plot {
        let values = |k: usize| {
            chart
                .series
                .iter()
                .flat_map(move |s| s.points.iter().map(move |p| p[k]))
        };
        Plot {
            left: x0 + MARGIN.0,
            top: MARGIN.2,
            width: w - MARGIN.0 - MARGIN.1,
            height: h - MARGIN.2 - MARGIN.3,
            x: Mapped::new(&chart.x, values(0)),
            y: Mapped::new(&chart.y, values(1)),
        }
    }
    fn bottom(&self) -> f64 {
        self.top + self.height
    }
    /// The pixel position of a point, if it can be drawn.
    fn at(&self, p: [f64; 2]) -> Option<(f64, f64)> {
        Some((
            self.left + self.x.unit(p[0])? * self.width,
            self.top + (1.0 - self.y.unit(p[1])?) * self.height,
        ))
    }
}

/// The colour of the `k`-th series of a chart.
fn colour_of(s: &Series, k: usize) -> &str {
    s.colour.as_deref().unwrap_or(PALETTE[k % PALETTE.len()])
}

pub fn figure(f: &Figure) -> String {
    let (w, h) = f.panel_size;
    let below = legend_below_entries(f);
    let rows = below.len() + f.notes.len();
    let height = if rows > 0 {
        h + ROW * rows as f64 + 10.0
    } else {
        h
    };
    let width = w * f.panels.len().max(1) as f64;
    let mut s = String::new();
    let _ = writeln!(
        s,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{width}" height="{height}" viewBox="0 0 {width} {height}" font-family="sans-serif" font-size="12">"#
    );
    let _ = writeln!(
        s,
        r#"<rect width="{width}" height="{height}" fill="white"/>"#
    );
    for (i, chart) in f.panels.iter().enumerate() {
        let plot = Plot::new(chart, i as f64 * w, f.panel_size);
        frame(&mut s, &plot, chart, h);
        for (k, series) in chart.series.iter().enumerate() {
            draw(&mut s, &plot, series, colour_of(series, k));
        }
        if f.legend == Legend::InPanel {
            let entries: Vec<(&Series, &str)> = chart
                .series
                .iter()
                .enumerate()
                .filter(|(_, s)| !s.name.is_empty())
                .map(|(k, s)| (s, colour_of(s, k)))
                .collect();
            legend_box(&mut s, &plot, &entries);
        }
    }
    let mut y = h + ROW;
    for (series, colour) in &below {
        sample(&mut s, series.mark, colour, MARGIN.0 + 6.0, y - 4.0);
        let _ = writeln!(
            s,
            r#"<text x="{:.1}" y="{y:.1}">{}</text>"#,
            MARGIN.0 + 24.0,
            escape(&series.name)
        );
        y += ROW;
    }
    for note in &f.notes {
        let _ = writeln!(
            s,
            r#"<text x="{:.1}" y="{y:.1}">{}</text>"#,
            MARGIN.0,
            escape(note)
        );
        y += ROW;
    }
    s.push_str("</svg>\n");
    s
}

/// For [`Legend::Below`]: each series name once, with the colour and mark it first has.
fn legend_below_entries(f: &Figure) -> Vec<(&Series, &str)> {
    let mut out: Vec<(&Series, &str)> = Vec::new();
    if f.legend != Legend::Below {
        return out;
    }
    for chart in &f.panels {
        for (k, s) in chart.series.iter().enumerate() {
            if !s.name.is_empty() && !out.iter().any(|(o, _)| o.name == s.name) {
                out.push((s, colour_of(s, k)));
            }
        }
    }
    out
}

/// Frame, grid and tick labels, title and axis labels of a panel of height `h`.
fn frame(s: &mut String, p: &Plot, chart: &Chart, h: f64) {
    let (right, bottom) = (p.left + p.width, p.bottom());
    for (u, label) in p.x.ticks() {
        let x = p.left + u * p.width;
        let _ = writeln!(
            s,
            r##"<line x1="{x:.1}" y1="{:.1}" x2="{x:.1}" y2="{bottom:.1}" stroke="#e5e5e5"/><text x="{x:.1}" y="{:.1}" text-anchor="middle">{label}</text>"##,
            p.top,
            bottom + 16.0
        );
    }
    for (u, label) in p.y.ticks() {
        let y = p.top + (1.0 - u) * p.height;
        let _ = writeln!(
            s,
            r##"<line x1="{:.1}" y1="{y:.1}" x2="{right:.1}" y2="{y:.1}" stroke="#e5e5e5"/><text x="{:.1}" y="{:.1}" text-anchor="end">{label}</text>"##,
            p.left,
            p.left - 6.0,
            y + 4.0
        );
    }
    let _ = writeln!(
        s,
        r##"<rect x="{:.1}" y="{:.1}" width="{:.1}" height="{:.1}" fill="none" stroke="#444"/>"##,
        p.left, p.top, p.width, p.height
    );
    let centre = p.left + p.width / 2.0;
    let _ = writeln!(
        s,
        r#"<text x="{centre:.1}" y="22" text-anchor="middle" font-size="14">{}</text>"#,
        escape(&chart.title)
    );
    let _ = writeln!(
        s,
        r#"<text x="{centre:.1}" y="{:.1}" text-anchor="middle">{}</text>"#,
        h - 12.0,
        escape(&chart.x.label)
    );
    let (lx, ly) = (p.left - MARGIN.0 + 16.0, p.top + p.height / 2.0);
    let _ = writeln!(
        s,
        r#"<text x="{lx:.1}" y="{ly:.1}" transform="rotate(-90 {lx:.1} {ly:.1})" text-anchor="middle">{}</text>"#,
        escape(&chart.y.label)
    );
}

/// One series: a path (lines; an undrawable point lifts the pen) or circles.
fn draw(s: &mut String, p: &Plot, series: &Series, colour: &str) {
    match series.mark {
        Mark::Line | Mark::DashedLine => {
            let mut d = String::new();
            let mut pen_up = true;
            for &pt in &series.points {
                let Some((x, y)) = p.at(pt) else {
                    pen_up = true;
                    continue;
                };
                let _ = write!(d, "{}{x:.1},{y:.1} ", if pen_up { "M" } else { "L" });
                pen_up = false;
            }
            let _ = writeln!(
                s,
                r#"<path d="{}" fill="none" stroke="{colour}" {}/>"#,
                d.trim_end(),
                stroke(series.mark)
            );
        }
        Mark::Circle { radius, filled } => {
            let fill = if filled { colour } else { "none" };
            for (i, &pt) in series.points.iter().enumerate() {
                let Some((x, y)) = p.at(pt) else { continue };
                let _ = write!(
                    s,
                    r#"<circle cx="{x:.1}" cy="{y:.1}" r="{radius}" fill="{fill}" stroke="{colour}" stroke-width="1.2""#
                );
                match series.tips.get(i) {
                    Some(tip) => {
                        let _ = writeln!(s, "><title>{}</title></circle>", escape(tip));
                    }
                    None => s.push_str("/>\n"),
                }
            }
        }
    }
}

/// Stroke attributes of a line mark.
fn stroke(mark: Mark) -> &'static str {
    match mark {
        Mark::DashedLine => r#"stroke-width="1.5" stroke-dasharray="5 3""#,
        _ => r#"stroke-width="2""#,
    }
}

/// A legend sample of `mark` centred vertically on `y`, starting at `x`.
fn sample(s: &mut String, mark: Mark, colour: &str, x: f64, y: f64) {
    match mark {
        Mark::Line | Mark::DashedLine => {
            let _ = writeln!(
                s,
                r#"<line x1="{x:.1}" y1="{y:.1}" x2="{:.1}" y2="{y:.1}" stroke="{colour}" {}/>"#,
                x + 18.0,
                stroke(mark)
            );
        }
        Mark::Circle { radius, filled } => {
            let _ = writeln!(
                s,
                r#"<circle cx="{:.1}" cy="{y:.1}" r="{}" fill="{}" stroke="{colour}" stroke-width="1.2"/>"#,
                x + 9.0,
                radius.min(5.0),
                if filled { colour } else { "none" }
            );
        }
    }
}

/// The legend box in the upper right of the plot area.
fn legend_box(s: &mut String, p: &Plot, entries: &[(&Series, &str)]) {
    if entries.is_empty() {
        return;
    }
    let chars = entries
        .iter()
        .map(|(e, _)| e.name.chars().count())
        .max()
        .unwrap_or(0);
    let width = 36.0 + CHAR_WIDTH * chars as f64;
    let height = ROW * entries.len() as f64 + 8.0;
    let (x, y) = (p.left + p.width - width - 8.0, p.top + 8.0);
    let _ = writeln!(
        s,
        r##"<rect x="{x:.1}" y="{y:.1}" width="{width:.1}" height="{height:.1}" fill="white" fill-opacity="0.85" stroke="#444"/>"##
    );
    for (k, (series, colour)) in entries.iter().enumerate() {
        let row = y + 4.0 + ROW * (k as f64 + 0.5);
        sample(s, series.mark, colour, x + 6.0, row);
        let _ = writeln!(
            s,
            r#"<text x="{:.1}" y="{:.1}">{}</text>"#,
            x + 30.0,
            row + 4.0,
            escape(&series.name)
        );
    }
}
