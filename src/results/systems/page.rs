//! The page of `fpz systems` (`OUT/report.html`, self-contained: inline SVG and CSS, no
//! scripts, no network): the verdicts (`#verdicts`), one panel per line (`#panel-y<y>`), the
//! per-line jumps, classes and RMS differences (`#lines`), the load–CMOD curves (`#load-cmod`)
//! and the crack states at peak (`#crack-state`). Lengths on the page in µm, in the JSON in mm.

use serde_json::Value;

use super::inputs::Inputs;
use super::lines::LineData;
use super::panels::{load_cmod, panel, window};
use crate::output::report::Page;
use crate::results::field_sampler::Sampler;

/// A length in mm as µm with two decimals ("–" for null).
fn um(v: &Value) -> String {
    v.as_f64().map_or("–".into(), |x| format!("{:.2}", 1e3 * x))
}

/// δ ± s in µm.
fn um_pm(v: &Value, s: &Value) -> String {
    match (v.as_f64(), s.as_f64()) {
        (Some(a), Some(b)) => format!("{:.2} ± {:.2}", 1e3 * a, 1e3 * b),
        _ => um(v),
    }
}

fn text(v: &Value) -> String {
    match v {
        Value::Null => "–".into(),
        Value::String(s) => s.clone(),
        Value::Bool(b) => if *b { "yes" } else { "no" }.into(),
        Value::Number(n) => n.as_f64().map_or(n.to_string(), |x| format!("{x:.2}")),
        other => other.to_string(),
    }
}

/// The page's HTML.
pub fn html(
    report: &Value,
    inp: &Inputs,
    (sampler, lines): (&Sampler, &[LineData]),
    xrange: Option<(f64, f64)>,
) -> String {
    let s = &report["systems"];
    let mut page = Page::new("fpz systems: FE, BPM and DIC of one specimen");
    // A run's states: `ChosenState` as serialized (spec, step, load_n, fraction_of_peak).
    let state = |sys: &Value| {
        let one = |c: &Value| {
            format!(
                "{} (step {}, {:.1} N, {:.1} % of its peak)",
                text(&c["spec"]),
                c["step"].as_u64().map_or("–".into(), |n| n.to_string()),
                c["load_n"].as_f64().unwrap_or(f64::NAN),
                100.0 * c["fraction_of_peak"].as_f64().unwrap_or(f64::NAN)
            )
        };
        format!("{} → {}", one(&sys["from"]), one(&sys["to"]))
    };
    page.paragraph(&format!(
        "FE run {}: {}. BPM run {}: {}. DIC: {}.",
        text(&s["FE"]["run"]),
        state(&s["FE"]),
        text(&s["BPM"]["run"]),
        state(&s["BPM"]),
        s["DIC"]["files"]
            .as_array()
            .map(|f| f.iter().map(text).collect::<Vec<_>>().join(", "))
            .unwrap_or_default()
    ));
    verdict_table(&mut page, s);
    page.heading("Δu_x along the lines");
    for l in lines {
        let title = format!("Δu_x along y = {} mm", l.y);
        let svg = panel(
            title,
            l.y,
            window(&inp.dic, &l.dic, xrange),
            (sampler, &inp.fe.inc),
            (&inp.bpm.binned.field, &l.bpm),
            (&inp.dic, &l.dic),
        );
        page.figure_with_id(
            &format!("panel-y{}", l.y),
            &svg,
            &format!(
                "y = {} mm: FE (line), BPM bins (dots), DIC (circles), Δu_x between each system's own states.",
                l.y
            ),
        );
    }
    line_table(&mut page, report);
    page.heading("Load–CMOD");
    page.figure_with_id(
        "load-cmod",
        &load_cmod(&inp.fe.run, &inp.bpm.run, inp.dic_curve.as_deref()),
        "Load against CMOD: the FE and BPM runs' curve.csv (and DIC's record if given).",
    );
    crack_table(&mut page, s);
    page.heading("Files");
    page.links(&[(
        "comparison.json — every number of this page".into(),
        "comparison.json".into(),
    )]);
    page.html()
}

/// The verdicts: per system the δ_c used, the opening at the lowest line, z and the answer.
fn verdict_table(page: &mut Page, s: &Value) {
    page.heading("Verdict: a cohesionless crack at peak?");
    let rows: Vec<Vec<String>> = [
        ("FE (exact model state)", &s["FE"]["verdict"]),
        ("BPM (binned disks, against its bond)", &s["BPM"]["verdict"]),
        ("BPM (exact broken-bond state)", &s["BPM"]["model_state"]),
        ("DIC against the FE law", &s["DIC"]["verdict_vs_fe_law"]),
        ("DIC against the BPM bond", &s["DIC"]["verdict_vs_bpm_bond"]),
    ]
    .iter()
    .map(|(name, v)| {
        vec![
            name.to_string(),
            um(&v["critical_opening_mm"]),
            text(&v["line_y_mm"]),
            um_pm(&v["opening_mm"], &v["std_error_mm"]),
            text(&v["z"]),
            text(&v["cohesionless"]),
            text(&v["sure"]),
            text(&v["wording"]),
        ]
    })
    .collect();
    page.grid(
        "verdicts",
        &[
            "system",
            "δ_c (µm)",
            "lowest line y (mm)",
            "opening δ ± s (µm)",
            "z = (δ − δ_c)/s",
            "cohesionless",
            "sure",
            "wording",
        ],
        &rows,
    );
}

/// Per line: the jumps ± s, the classes and the RMS differences.
fn line_table(page: &mut Page, report: &Value) {
    page.heading("Jumps, classes and differences per line");
    let rows: Vec<Vec<String>> = report["lines"]
        .as_array()
        .into_iter()
        .flatten()
        .map(|l| {
            let j = |sys: &str| um_pm(&l[sys]["jump_dux_mm"], &l[sys]["jump_std_error_mm"]);
            vec![
                text(&l["y_mm"]),
                j("FE"),
                j("BPM"),
                j("DIC"),
                text(&l["FE"]["class"]),
                text(&l["BPM"]["class"]),
                format!(
                    "{} / {}",
                    text(&l["DIC"]["class_vs_fe_law"]),
                    text(&l["DIC"]["class_vs_bpm_bond"])
                ),
                format!(
                    "{} ({})",
                    um(&l["fe_minus_dic"]["rms_dux_mm"]),
                    text(&l["fe_minus_dic"]["points"])
                ),
                format!(
                    "{} ({})",
                    um(&l["bpm_minus_dic"]["rms_dux_mm"]),
                    text(&l["bpm_minus_dic"]["points"])
                ),
            ]
        })
        .collect();
    page.grid(
        "lines",
        &[
            "y (mm)",
            "FE jump (µm)",
            "BPM jump ± s (µm)",
            "DIC jump ± s (µm)",
            "class FE",
            "class BPM",
            "class DIC (FE law / BPM bond)",
            "RMS Δu_x FE − DIC (µm, n)",
            "RMS Δu_x BPM − DIC (µm, n)",
        ],
        &rows,
    );
}

/// The crack state at peak of the two models (`summary.json` `peak`) and DIC's peak if known.
fn crack_table(page: &mut Page, s: &Value) {
    page.heading("Crack state at peak");
    let row = |name: &str, p: &Value| {
        vec![
            name.to_string(),
            text(&p["load_N"]),
            p["cmod_mm"]
                .as_f64()
                .map_or("–".into(), |c| format!("{c:.4}")),
            text(&p["traction_free_length_mm"]),
            text(&p["process_zone_length_mm"]),
            text(&p["cohesionless_crack"]),
        ]
    };
    let rows = vec![
        row("FE", &s["FE"]["peak"]),
        row("BPM", &s["BPM"]["peak"]),
        row("DIC", &s["DIC"]["peak"]),
    ];
    page.grid(
        "crack-state",
        &[
            "system",
            "peak load (N)",
            "CMOD at peak (mm)",
            "traction-free length (mm)",
            "process zone length (mm)",
            "cohesionless crack (summary)",
        ],
        &rows,
    );
}
