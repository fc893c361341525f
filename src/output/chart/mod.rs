//! The one chart layer: every SVG figure fpz draws — the run report's curves, the calibration
//! fit, the study's error-against-time panels, the profiles, the compare overlays and the DIC
//! bias curves — is a [`Figure`] of [`Chart`] panels, rendered here into one `<svg>` string
//! (inlined by the HTML report, written as `.svg` by the others).
//!
//! A chart is a title, two axes ([`Axis`]: linear or log₁₀, range from the data or fixed) and
//! [`Series`] of (x, y) points drawn as a line, a dashed line or circles (hollow or filled, with
//! an optional tooltip per point). Points that cannot be drawn (non-finite; ≤ 0 on a log axis)
//! are left out and lift the pen of a line. Axis ranges, ticks and labels: `axis.rs`; drawing:
//! `render.rs`.
//!
//! # Own code rather than `plotters` (measured)
//!
//! The report's load–CMOD chart of the default CN5-1 run (72 points), both renderers in one
//! release binary, mean of 3000 renders, three rounds: `plotters` 0.3.7 (SVG backend, as fpz
//! used it) 154–166 µs and 21.3 kB per chart; this module 28 µs and 2.6 kB (plotters writes
//! every minor grid line and every attribute of every element). plotters has log axes, legends
//! and markers, but no per-point tooltip (`<title>`), which the study figure uses to name the
//! run behind each point; without a font backend it estimates text widths, as this module does.
//! Dropping it removes three crates (`plotters`, `plotters-backend`, `plotters-svg`; ~6 s of a
//! clean release build on this machine) for ~650 lines here.

mod axis;
mod render;

/// Colours of successive series (colour-blind friendly: Okabe–Ito).
pub const PALETTE: [&str; 6] = [
    "#0072b2", "#d55e00", "#009e73", "#cc79a7", "#e69f00", "#56b4e9",
];

/// How an axis maps values.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Scale {
    Linear,
    /// log₁₀, ticks at the decades.
    Log,
}

/// One axis: its label, scale and range (None: from the data, see [`axis`]).
#[derive(Clone, Debug)]
pub struct Axis {
    pub label: String,
    pub scale: Scale,
    pub range: Option<(f64, f64)>,
}

impl Axis {
    pub fn linear(label: impl Into<String>) -> Axis {
        Axis {
            label: label.into(),
            scale: Scale::Linear,
            range: None,
        }
    }
    pub fn log(label: impl Into<String>) -> Axis {
        Axis {
            scale: Scale::Log,
            ..Axis::linear(label)
        }
    }
    /// A fixed range [lo, hi] instead of the data's.
    pub fn range(mut self, lo: f64, hi: f64) -> Axis {
        self.range = Some((lo, hi));
        self
    }
}

/// How a series is drawn.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Mark {
    /// A polyline through the points in order.
    Line,
    DashedLine,
    /// A circle of `radius` px at every point (hollow: measured data).
    Circle {
        radius: f64,
        filled: bool,
    },
}

/// One series of (x, y) points. An empty name keeps it out of the legend; without a colour it
/// takes the [`PALETTE`] colour of its position in the chart.
#[derive(Clone, Debug)]
pub struct Series {
    pub name: String,
    pub points: Vec<[f64; 2]>,
    pub mark: Mark,
    pub colour: Option<String>,
    /// A tooltip per point (circles only; empty: none).
    pub tips: Vec<String>,
}

impl Series {
    pub fn line(
        name: impl Into<String>,
        points: impl IntoIterator<Item = impl Into<[f64; 2]>>,
    ) -> Series {
        Series {
            name: name.into(),
            points: points.into_iter().map(Into::into).collect(),
            mark: Mark::Line,
            colour: None,
            tips: Vec::new(),
        }
    }
    /// Hollow circles (measured data).
    pub fn points(
        name: impl Into<String>,
        points: impl IntoIterator<Item = impl Into<[f64; 2]>>,
    ) -> Series {
        Series {
            mark: Mark::Circle {
                radius: 3.0,
                filled: false,
            },
            ..Series::line(name, points)
        }
    }
    pub fn mark(mut self, mark: Mark) -> Series {
        self.mark = mark;
        self
    }
    pub fn colour(mut self, colour: impl Into<String>) -> Series {
        self.colour = Some(colour.into());
        self
    }
    pub fn tips(mut self, tips: Vec<String>) -> Series {
        self.tips = tips;
        self
    }
}

/// One panel: a title, two axes and the series drawn on them.
#[derive(Clone, Debug)]
pub struct Chart {
    pub title: String,
    pub x: Axis,
    pub y: Axis,
    pub series: Vec<Series>,
}

impl Chart {
    /// A chart on two linear axes ranged by the data.
    pub fn new(
        title: impl Into<String>,
        x_label: impl Into<String>,
        y_label: impl Into<String>,
    ) -> Chart {
        Chart::on(title, Axis::linear(x_label), Axis::linear(y_label))
    }
    pub fn on(title: impl Into<String>, x: Axis, y: Axis) -> Chart {
        Chart {
            title: title.into(),
            x,
            y,
            series: Vec::new(),
        }
    }
    pub fn with(mut self, s: Series) -> Chart {
        self.series.push(s);
        self
    }
    /// The chart alone as an SVG document (720 × 440 px, legend inside the plot area).
    pub fn svg(self) -> String {
        Figure::single(self).svg()
    }
}

/// Where the legend goes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Legend {
    /// A box in the upper right of each panel, naming that panel's series.
    InPanel,
    /// One list below the panels, naming every series name once (first colour and mark).
    Below,
}

/// Panels side by side, a legend and notes below (one text line each).
#[derive(Clone, Debug)]
pub struct Figure {
    pub panels: Vec<Chart>,
    /// Width and height of one panel, px.
    pub panel_size: (f64, f64),
    pub legend: Legend,
    pub notes: Vec<String>,
}

impl Figure {
    pub fn single(chart: Chart) -> Figure {
        Figure {
            panels: vec![chart],
            panel_size: (720.0, 440.0),
            legend: Legend::InPanel,
            notes: Vec::new(),
        }
    }
    /// Panels of `panel_size` in a row with the legend below.
    pub fn row(panels: Vec<Chart>, panel_size: (f64, f64)) -> Figure {
        Figure {
            panels,
            panel_size,
            legend: Legend::Below,
            notes: Vec::new(),
        }
    }
    pub fn note(mut self, text: impl Into<String>) -> Figure {
        self.notes.push(text.into());
        self
    }
    /// The SVG document (`<svg xmlns=…>…</svg>\n`).
    pub fn svg(&self) -> String {
        render::figure(self)
    }
}
