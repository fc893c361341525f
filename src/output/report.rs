//! `OUT/report.html`: the page a user opens first. One self-contained file — inline SVG charts,
//! inline CSS, no scripts, no network references — with the scene (its TOML text), the summary
//! as a table, the load–CMOD curve, the crack state against load and CMOD, and relative links
//! to the VTK files. Written atomically.
//!
//! [`write_run_report`] is called at the end of every path-following and particle run (it
//! reads the run's `curve.csv` and `crack_state.csv`, and a particle run's `quasi_static.csv`); [`write_compare_report`] is the hook for `fpz compare`
//! output (sections and figures made by the comparison).

use crate::atomic_file::write_atomic;
use crate::error::Result;
use crate::output::chart::{Chart, Series};
use crate::output::xml::escape;
use serde_json::Value;
use std::path::Path;

/// An SVG chart made fit for inlining in HTML: the namespace attributes are implied by the
/// HTML parser, so they are dropped (the page then holds no `http` reference at all).
fn inline_svg(svg: &str) -> String {
    svg.replace(" xmlns=\"http://www.w3.org/2000/svg\"", "")
        .replace(" xmlns:xlink=\"http://www.w3.org/1999/xlink\"", "")
}

/// A report page under construction.
pub struct Page {
    title: String,
    body: String,
}

const STYLE: &str = "body{font-family:sans-serif;max-width:980px;margin:2em auto;padding:0 1em;color:#222}\
h1{font-size:1.5em}h2{font-size:1.2em;border-bottom:1px solid #ccc;padding-bottom:.2em;margin-top:1.8em}\
table{border-collapse:collapse;font-size:.9em}td,th{border:1px solid #ddd;padding:.2em .6em;text-align:left}\
td.num{text-align:right;font-family:monospace}pre{background:#f6f6f6;padding:.8em;overflow-x:auto;font-size:.85em}\
figure{margin:1em 0}figcaption{font-size:.85em;color:#555}";

impl Page {
    pub fn new(title: &str) -> Page {
        Page {
            title: title.to_string(),
            body: String::new(),
        }
    }
    pub fn heading(&mut self, text: &str) {
        self.body.push_str(&format!("<h2>{}</h2>\n", escape(text)));
    }
    pub fn paragraph(&mut self, text: &str) {
        self.body.push_str(&format!("<p>{}</p>\n", escape(text)));
    }
    pub fn preformatted(&mut self, text: &str) {
        self.body
            .push_str(&format!("<pre>{}</pre>\n", escape(text.trim_end())));
    }
    /// A figure: one inline `<svg>` and a caption.
    pub fn figure(&mut self, svg: &str, caption: &str) {
        self.body.push_str(&format!(
            "<figure>{}<figcaption>{}</figcaption></figure>\n",
            inline_svg(svg),
            escape(caption)
        ));
    }
    /// A figure with an element id (for links and checks of the page).
    pub fn figure_with_id(&mut self, id: &str, svg: &str, caption: &str) {
        self.body.push_str(&format!(
            "<figure id=\"{}\">{}<figcaption>{}</figcaption></figure>\n",
            escape(id),
            inline_svg(svg),
            escape(caption)
        ));
    }
    /// A table with an element id, a header row and rows of cells (numbers right-aligned).
    pub fn grid(&mut self, id: &str, header: &[&str], rows: &[Vec<String>]) {
        self.body
            .push_str(&format!("<table id=\"{}\">\n<tr>", escape(id)));
        for h in header {
            self.body.push_str(&format!("<th>{}</th>", escape(h)));
        }
        self.body.push_str("</tr>\n");
        for row in rows {
            self.body.push_str("<tr>");
            for v in row {
                let num = v
                    .split_whitespace()
                    .next()
                    .is_some_and(|w| w.parse::<f64>().is_ok());
                let class = if num { " class=\"num\"" } else { "" };
                self.body
                    .push_str(&format!("<td{class}>{}</td>", escape(v)));
            }
            self.body.push_str("</tr>\n");
        }
        self.body.push_str("</table>\n");
    }
    /// A two-column table of (key, value) rows.
    pub fn table(&mut self, rows: &[(String, String)]) {
        self.body.push_str("<table>\n");
        for (k, v) in rows {
            let class = if v.parse::<f64>().is_ok() {
                " class=\"num\""
            } else {
                ""
            };
            self.body.push_str(&format!(
                "<tr><th>{}</th><td{class}>{}</td></tr>\n",
                escape(k),
                escape(v)
            ));
        }
        self.body.push_str("</table>\n");
    }
    /// A list of relative links (label, target).
    pub fn links(&mut self, links: &[(String, String)]) {
        self.body.push_str("<ul>\n");
        for (label, href) in links {
            self.body.push_str(&format!(
                "<li><a href=\"{}\">{}</a></li>\n",
                escape(href),
                escape(label)
            ));
        }
        self.body.push_str("</ul>\n");
    }
    pub fn html(&self) -> String {
        format!(
            "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>{t}</title>\n<style>{STYLE}</style>\n</head>\n<body>\n<h1>{t}</h1>\n{}</body>\n</html>\n",
            self.body,
            t = escape(&self.title)
        )
    }
    /// Write the page to `path` atomically.
    pub fn write(&self, path: &Path) -> Result<()> {
        write_atomic(path, self.html().as_bytes())
    }
}

/// Flatten a JSON value into (dotted key, value) rows: `peak.load_N` → `1473.6`.
pub fn flatten(prefix: &str, v: &Value, rows: &mut Vec<(String, String)>) {
    let key = |k: &str| {
        if prefix.is_empty() {
            k.to_string()
        } else {
            format!("{prefix}.{k}")
        }
    };
    match v {
        Value::Object(m) => {
            for (k, x) in m {
                flatten(&key(k), x, rows);
            }
        }
        Value::Null => rows.push((prefix.to_string(), "–".into())),
        Value::String(s) => rows.push((prefix.to_string(), s.clone())),
        Value::Number(n) => rows.push((
            prefix.to_string(),
            n.as_f64()
                .filter(|_| !n.is_i64() && !n.is_u64())
                .map_or(n.to_string(), |x| format!("{x:.6}")),
        )),
        other => rows.push((prefix.to_string(), other.to_string())),
    }
}

/// Columns of a CSV text with a header, by name (blank or unparsable cells become NaN; a
/// column absent from the header is all NaN).
pub fn csv_columns(text: &str, names: &[&str]) -> Vec<Vec<f64>> {
    let mut lines = text.lines().filter(|l| !l.trim().is_empty());
    let header: Vec<&str> = lines
        .next()
        .unwrap_or("")
        .split(',')
        .map(str::trim)
        .collect();
    let idx: Vec<Option<usize>> = names
        .iter()
        .map(|n| header.iter().position(|h| h == n))
        .collect();
    let mut cols = vec![Vec::new(); names.len()];
    for line in lines {
        let cells: Vec<&str> = line.split(',').collect();
        for (c, i) in cols.iter_mut().zip(&idx) {
            let v = i
                .and_then(|i| cells.get(i))
                .and_then(|s| s.trim().parse::<f64>().ok())
                .unwrap_or(f64::NAN);
            c.push(v);
        }
    }
    cols
}

fn zip(x: &[f64], y: &[f64]) -> Vec<[f64; 2]> {
    x.iter().zip(y).map(|(&a, &b)| [a, b]).collect()
}

/// The number of `<svg>` figures [`write_run_report`] puts on the page of an FE run (a particle
/// run's has one more, its quasi-static evidence).
pub const RUN_REPORT_FIGURES: usize = 3;

/// Write `out/report.html` for a finished path-following or particle run in `out` (reads
/// `curve.csv`, `crack_state.csv` and, for a particle run, `quasi_static.csv` there; a missing
/// file gives an empty chart, not an error).
pub fn write_run_report(out: &Path, title: &str, scene_text: &str, summary: &Value) -> Result<()> {
    let title = if title.is_empty() { "fpz run" } else { title };
    let mut page = Page::new(title);
    peak_paragraphs(&mut page, summary);
    run_figures(&mut page, out);
    page.heading("Summary");
    let mut rows = Vec::new();
    flatten("", summary, &mut rows);
    page.table(&rows);
    page.heading("Files");
    page.links(&run_files(out));
    page.heading("Scene");
    if scene_text.is_empty() {
        page.paragraph("(scene text not available)");
    } else {
        page.preformatted(scene_text);
    }
    page.write(&out.join("report.html"))
}

/// The status and the crack state at the peak, in words.
fn peak_paragraphs(page: &mut Page, summary: &Value) {
    if let Some(s) = summary.get("status").and_then(Value::as_str) {
        page.paragraph(&format!("Status: {s}"));
    }
    if let Some(p) = summary.get("peak").filter(|p| !p.is_null()) {
        let f = |k: &str| p.get(k).and_then(Value::as_f64).unwrap_or(f64::NAN);
        let free = p.get("cohesionless_crack").and_then(Value::as_bool);
        page.paragraph(&format!(
            "Peak load {:.1} N at CMOD {:.4} mm (the peak step, {}: the largest load of the steps). At the peak the process zone is {:.2} mm long; traction-free (cohesionless) crack: {} ({:.2} mm).",
            f("load_N"),
            f("cmod_mm"),
            p.get("step").map_or("–".to_string(), |s| s.to_string()),
            f("process_zone_length_mm"),
            match free {
                Some(true) => "yes",
                Some(false) => "no",
                None => "–",
            },
            f("traction_free_length_mm"),
        ));
        if let Some(text) = between_steps_sentence(p) {
            page.paragraph(&text);
        }
    }
}

/// The sentence on the peak between steps (`peak.interpolated` of the summary's `peak`),
/// beside the step peak: the parabola's vertex and how far the step peak is from it, or the
/// step peak and why.
fn between_steps_sentence(peak: &Value) -> Option<String> {
    let i = peak.get("interpolated")?;
    let method = i.get("method")?.as_str()?;
    let load = i.get("load_N")?.as_f64()?;
    let cmod = i.get("cmod_mm").and_then(Value::as_f64);
    let at = cmod.map_or(String::new(), |c| format!(" at CMOD {c:.4} mm"));
    if let Some(why) = method.strip_prefix("step: ") {
        return Some(format!(
            "Peak between steps: the peak step itself ({load:.1} N{at}), since {why}."
        ));
    }
    let percent = |step: Option<f64>, between: Option<f64>| match (step, between) {
        (Some(s), Some(b)) if b != 0.0 => {
            let pct = 100.0 * (s - b) / b;
            if pct.abs() >= 0.01 || pct == 0.0 {
                format!("{pct:+.2} %")
            } else {
                format!("{pct:+.1e} %")
            }
        }
        _ => "–".to_string(),
    };
    let step_load = peak.get("load_N").and_then(Value::as_f64);
    let step_cmod = peak.get("cmod_mm").and_then(Value::as_f64);
    Some(format!(
        "Peak between steps (the vertex of the parabola through the peak step and its two neighbours of the load–CMOD curve): {load:.1} N{at}; the peak step's load is {} and its CMOD {} from it.",
        percent(step_load, Some(load)),
        percent(step_cmod, cmod),
    ))
}

/// The [`RUN_REPORT_FIGURES`] charts of a run: the load–CMOD curve (`curve.csv`) and the crack
/// state against load and CMOD (`crack_state.csv`).
fn run_figures(page: &mut Page, out: &Path) {
    let read = |name: &str| std::fs::read_to_string(out.join(name)).unwrap_or_default();
    let curve = csv_columns(&read("curve.csv"), &["load_N", "cmod_mm"]);
    let crack = csv_columns(
        &read("crack_state.csv"),
        &[
            "load_N",
            "cmod_mm",
            "traction_free_length_mm",
            "process_zone_length_mm",
        ],
    );
    let load: Vec<f64> = curve[0].iter().map(|p| p.abs()).collect();
    let crack_load: Vec<f64> = crack[0].iter().map(|p| p.abs()).collect();
    page.heading("Load–CMOD curve");
    let c1 = Chart::new("Load against CMOD", "CMOD (mm)", "load (N)")
        .with(Series::line("fpz", zip(&curve[1], &load)));
    page.figure(
        &c1.svg(),
        "Load against crack-mouth opening, every converged step (curve.csv).",
    );
    page.heading("Crack state");
    let lengths = |title: &str, x_label: &str, x: &[f64]| {
        Chart::new(title, x_label, "length along the ligament (mm)")
            .with(Series::line("traction-free", zip(x, &crack[2])))
            .with(Series::line("process zone", zip(x, &crack[3])))
            .svg()
    };
    page.figure(
        &lengths("Crack state against load", "load (N)", &crack_load),
        "Traction-free and process-zone lengths against the load, in step order (the branch after the peak returns to lower loads; crack_state.csv).",
    );
    page.figure(
        &lengths("Crack state against CMOD", "CMOD (mm)", &crack[1]),
        "The same lengths against CMOD.",
    );
    quasi_static_figure(page, &read("quasi_static.csv"));
}

/// A particle run's quasi-static evidence (`quasi_static.csv`; FE runs have none, and get no
/// figure): the pin force and the sum of the support reactions against the row.
fn quasi_static_figure(page: &mut Page, text: &str) {
    if text.is_empty() {
        return;
    }
    let q = csv_columns(text, &["step", "load_N", "reaction_sum_N"]);
    page.heading("Quasi-static evidence");
    let chart = Chart::new("Pin force and support reactions", "row", "force (N)")
        .with(Series::line("pin force", zip(&q[0], &q[1])))
        .with(Series::line(
            "sum of the support reactions",
            zip(&q[0], &q[2]),
        ));
    page.figure(
        &chart.svg(),
        "The pin's contact force against the sum of the supports' contact forces, every recorded row (quasi_static.csv, which also holds the kinetic and stored energy).",
    );
}

/// Relative links to the run's files that exist: the VTK collection, the tables, each step.
fn run_files(out: &Path) -> Vec<(String, String)> {
    let mut links = Vec::new();
    // The last four are a particle run's (an FE run has none of them).
    for name in [
        "fields.pvd",
        "curve.csv",
        "crack_state.csv",
        "summary.json",
        "bonds.pvd",
        "quasi_static.csv",
        "breakage.csv",
    ] {
        if out.join(name).exists() {
            let label = match name {
                "fields.pvd" => "fields.pvd — the VTK time series (open in ParaView)".to_string(),
                "bonds.pvd" => "bonds.pvd — the bonds' VTK time series".to_string(),
                _ => name.to_string(),
            };
            links.push((label, name.to_string()));
        }
    }
    if let Ok(dir) = std::fs::read_dir(out.join("steps")) {
        let mut steps: Vec<String> = dir
            .filter_map(|e| e.ok())
            .map(|e| e.file_name().to_string_lossy().into_owned())
            .filter(|n| n.ends_with(".vtu"))
            .collect();
        steps.sort();
        links.extend(
            steps
                .into_iter()
                .map(|n| (format!("steps/{n}"), format!("steps/{n}"))),
        );
    }
    links
}

/// Hook for `fpz compare`: write `out/report.html` with the comparison's JSON report as a
/// table and its figures (SVG text, caption) inline.
pub fn write_compare_report(
    out: &Path,
    title: &str,
    report: &Value,
    figures: &[(String, String)],
) -> Result<()> {
    let mut page = Page::new(title);
    page.heading("Profiles and measured overlays");
    for (svg, caption) in figures {
        page.figure(svg, caption);
    }
    page.heading("Metrics");
    let mut rows = Vec::new();
    flatten("", report, &mut rows);
    page.table(&rows);
    page.write(&out.join("report.html"))
}
