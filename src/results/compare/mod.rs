//! `fpz compare`: a run's incremental displacement field against measured fields (DIC, BPM).
//!
//! 1. The measured points are mapped into the model frame ([`crate::results::measured`]).
//! 2. The model increment Δu = u(B) − u(A) is sampled at every measured point inside its cell
//!    ([`crate::results::field_sampler`]); a point exactly on the interface line takes the mean of
//!    the two faces. Points outside the mesh (the notch, off the specimen) are left out and
//!    counted.
//! 3. With `rigid`, the rigid-body motion of the difference d_i = m_i − Δu_model(x_i) is removed
//!    by least squares, u_rigid(x) = t + ω × x = (t_x − ω y, t_y + ω x) (small rotation ω about
//!    the model origin), over all points of the source: min Σ |d_i − u_rigid(x_i)|². The fitted
//!    (t_x, t_y, ω) is reported, and the measured values used from then on are m_i − u_rigid(x_i).
//! 4. Per line (points with |y − y_line| ≤ tol; or every distinct measured row): RMS and largest
//!    |difference| of Δu_x and Δu_y; the jump across the centre line x = x_c and the class of
//!    the line (below).
//!
//! # The jump across the crack
//!
//! Measured ([`jump`]): on each side of a split x_s, the points of the line with
//! 0 < |x − x_s| ≤ `jump_band` are fitted by a straight line Δu_x ≈ α + β (x − x_s) (least
//! squares; with one distinct x on a side, the mean, β = 0). The jump is α_right − α_left: both
//! sides extrapolated to x_s, so the elastic strain across the band does not count as opening.
//! Its standard error s comes from the fits' residuals, s² = s²_α,right + s²_α,left. The plain
//! difference of the two sides' means is reported too (`jump_means_mm`). The split is where the
//! crack crosses the line: the least-squares split of the points within one jump band of the
//! centre line (the window w = `jump_band`), kept if its step stands out of the noise of the
//! K candidate splits (|t| ≥ Φ⁻¹(1 − 0.025/K)), else x_c; `jump_x_mm` reports it,
//! `jump_at_centre_dux_mm` the jump at x_c. Model: exact, Δu_x(right face) − Δu_x(left face) at
//! (x_c, y_line) from the two faces' own nodes.
//!
//! # The class of a line (after Lin et al., Eng. Fract. Mech. 2019)
//!
//! With δ the normal opening at the line's height in state B, δ_0 = f_t / K_n the opening at
//! which the cohesive law starts to soften, and δ_c the critical opening (traction zero):
//! * `elastic` — elastic tension, no displacement jump: δ ≤ δ_0 (measured: δ ≤ max(δ_0, 3 s),
//!   i.e. no jump distinguishable from the noise);
//! * `softening` — inside the cohesive (process) zone: a jump but traction still transmitted,
//!   δ_0 < δ < δ_c;
//! * `cohesionless` — a traction-free crack: δ ≥ δ_c.
//!
//! The model's δ is the exact opening of the two faces at state B, u_x(right) − u_x(left); its
//! traction is the interface cell's `traction_n` at that height. The measured δ is the jump of
//! state B's total displacement when the source gives two states (DIC reports displacements
//! from the unloaded reference image); for an increment-only source, the jump of the increment
//! — a lower bound of the opening at B while the crack opens monotonically (`opening_from`
//! says which).

pub mod fit;
pub mod jump;
pub mod source;

pub use source::{group_lines, load as load_source};

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use serde_json::{json, Value};

use crate::atomic_file::write_atomic;
use crate::error::{Error, Result};
use crate::output::chart::{Chart, Series};
use crate::results::field_sampler::Sampler;
use crate::results::measured::{ImportOptions, MeasuredField};
use crate::results::profiles::{sample_line, Line};
use crate::results::run_dir::RunDir;
use crate::results::states::{choose, increment, ChosenState};
use source::{compare_source, Model};

/// Options of `fpz compare`.
#[derive(Clone, Debug)]
pub struct CompareOptions {
    pub from: String,
    pub to: String,
    /// `[LABEL=]FILE` or `[LABEL=]A,B` per source.
    pub sources: Vec<String>,
    pub import: ImportOptions,
    pub rigid: bool,
    /// Line heights (None: every distinct measured row).
    pub lines: Option<Vec<f64>>,
    /// Half-height of a line's band (None: half the median spacing of the measured rows).
    pub line_tol: Option<f64>,
    /// Half-width of the band on each side of the centre line used for the measured jump, mm.
    pub jump_band: f64,
    /// Only points with x in this range.
    pub xrange: Option<(f64, f64)>,
}

/// `fpz compare`: writes `OUT/compare.json`, `OUT/compare_y<y>.svg` per line and
/// `OUT/report.html`; returns the JSON report.
pub fn run_compare(run_dir: &Path, out: &Path, o: &CompareOptions) -> Result<Value> {
    if o.sources.is_empty() {
        return Err(Error::input("compare needs at least one --measured FILE"));
    }
    if !(o.jump_band.is_finite() && o.jump_band > 0.0) {
        return Err(Error::input("--jump-band: must be a positive length (mm)"));
    }
    let run = RunDir::open(run_dir)?;
    if run.is_particle_run() {
        return Err(Error::input(format!(
            "{}: a bonded particle model run is compared as a measured source of an FE run: \
             fpz compare FE_RUN --measured BPM={}",
            run_dir.display(),
            run_dir.display()
        )));
    }
    let a = choose(&run, o.from.parse()?, &o.from)?;
    let b = choose(&run, o.to.parse()?, &o.to)?;
    let inc = increment(&a, &b)?;
    let sampler = Sampler::new(&inc.field_b.mesh)?;
    let (xc, plus_sign) = sampler.interface.unwrap_or((0.0, 1.0));
    let (delta_c, delta_0) = match run.law() {
        Some((dc, ft, kn)) => (dc, ft / kn),
        None => (f64::INFINITY, f64::INFINITY),
    };
    let sources: Vec<MeasuredField> = o
        .sources
        .iter()
        .map(|s| source::load(s, o))
        .collect::<Result<_>>()?;
    let model = Model {
        sampler: &sampler,
        inc: &inc,
        xc,
        plus_sign,
        delta_0,
        delta_c,
    };
    let mut source_reports = Vec::new();
    // Per line: the overlay series of every source.
    let mut overlays: BTreeMap<String, (f64, Vec<Series>)> = Default::default();
    for (si, src) in sources.iter().enumerate() {
        let (report, lines) = compare_source(&model, o, si, src)?;
        source_reports.push(report);
        for (y, series) in lines {
            let entry = overlays
                .entry(format!("{y}"))
                .or_insert_with(|| (y, Vec::new()));
            entry.1.push(series);
        }
    }
    // Figures: the model profile along each line and every source's points.
    let mut files: Vec<(PathBuf, String)> = Vec::new();
    let mut figures = Vec::new();
    let mut page_figures: Vec<(String, String)> = Vec::new();
    for (y, series) in overlays.into_values() {
        let name = format!("compare_y{y}.svg");
        let svg = overlay_figure(&model, y, series, &a, &b);
        page_figures.push((
            svg.clone(),
            format!("Δu_x along y = {y} mm: model and measured sources"),
        ));
        files.push((out.join(&name), svg));
        figures.push(name);
    }
    let report = json!({
        "run": run_dir.display().to_string(),
        "from": a,
        "to": b,
        "interface_x_mm": sampler.interface.map(|i| i.0),
        "law": { "delta_0_mm": delta_0.is_finite().then_some(delta_0),
                 "delta_c_mm": delta_c.is_finite().then_some(delta_c) },
        "jump_band_mm": o.jump_band,
        "jump_window_mm": o.jump_band,
        "definitions": {
            "difference": "measured (rigid motion removed) − model, at the measured points",
            "jump": "Δu_x(right) − Δu_x(left) across the crack; model: at the centre line x_c; measured: side line fits over 0 < |x − x_s| ≤ jump_band extrapolated to the split x_s (jump_x_mm), the least-squares split within jump_window of x_c kept if its t beats the Bonferroni bound of the candidates, else x_c",
            "class": "elastic: δ ≤ max(δ_0, 3 s); softening: δ_0 < δ < δ_c; cohesionless: δ ≥ δ_c (δ opening at the later state, s its standard error)",
        },
        "sources": source_reports,
        "figures": figures,
    });
    let mut text = serde_json::to_string_pretty(&report).expect("json");
    let _ = writeln!(text);
    files.push((out.join("compare.json"), text));
    std::fs::create_dir_all(out).map_err(|e| Error::io(out, e))?;
    for (p, t) in files {
        write_atomic(&p, t.as_bytes())?;
    }
    // OUT/report.html: the overlays and the metrics on one self-contained page.
    crate::output::report::write_compare_report(
        out,
        &format!("fpz compare: {}", run_dir.display()),
        &report,
        &page_figures,
    )?;
    Ok(report)
}

/// The figure of line y: the model's Δu_x profile (400 samples over the sources' x range) and
/// every source's points.
fn overlay_figure(
    m: &Model,
    y: f64,
    mut series: Vec<Series>,
    a: &ChosenState,
    b: &ChosenState,
) -> String {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for s in &series {
        for p in &s.points {
            lo = lo.min(p[0]);
            hi = hi.max(p[0]);
        }
    }
    if lo.partial_cmp(&hi) != Some(std::cmp::Ordering::Less) {
        (lo, hi) = (lo - 1.0, lo + 1.0);
    }
    let spacing = ((hi - lo) / 400.0).max(1e-6);
    let prof = sample_line(m.sampler, &m.inc.du, Line::Horizontal(y), lo, hi, spacing);
    series.insert(
        0,
        Series::line("fpz model", prof.iter().map(|p| [p.x, 1e3 * p.dux])),
    );
    let mut chart = Chart::new(
        format!(
            "Δu_x along y = {y} mm: {} → {} ({:.0} N → {:.0} N)",
            a.spec, b.spec, a.load_n, b.load_n
        ),
        "x (mm)",
        "Δu_x (µm)",
    );
    chart.series = series;
    chart.svg()
}
