//! fpz's FE beam for the BPM examples: the generated notched beam (Q4/QM6, h_min = 0.25 mm),
//! linear elastic, supports at ±S/2, a point load P = 1 kN at mid-span; the slopes it gives.

use fpz::scene::Scene;

/// The beam's outline and notch (mm).
pub struct FeBeam {
    pub length: f64,
    pub height: f64,
    pub span: f64,
    pub notch_depth: f64,
    pub notch_width: f64,
    pub thickness: f64,
}

/// P/CMOD, P/δ_NA, P/δ_pin (N/mm) of the elastic FE beam with E (MPa), ν and `plane`
/// ("stress" or "strain").
pub fn slopes(
    beam: &FeBeam,
    e: f64,
    nu: f64,
    plane: &str,
) -> Result<[f64; 3], Box<dyn std::error::Error>> {
    let p = 1000.0;
    let FeBeam {
        length,
        height,
        span,
        notch_depth,
        notch_width,
        thickness,
    } = *beam;
    let text = format!(
        r#"
title = "BPM beam against FE"
thickness = {thickness:?}

[mesh.beam]
height = {height:?}
span = {span:?}
length = {length:?}
notch_length = {notch_depth:?}
notch_width = {notch_width:?}
h_min = 0.25
h_max = 2.0
growth = 1.1
kind = "q4"

[[material]]
group = "bulk"
E = {e:?}
nu = {nu:?}
plane = "{plane}"
formulation = "qm6"

[[support]]
group = "support_left"
x = 0.0
y = 0.0

[[support]]
group = "support_right"
y = 0.0

[[load]]
group = "load"
fy = {fy:?}

[analysis]
control = "load"
"#,
        fy = -p,
    );
    let out = std::env::temp_dir().join(format!("fpz-bpm-fe-beam-{}", std::process::id()));
    let scene = Scene::parse(&text, "fe_beam", std::path::Path::new("."))?;
    let outcome = fpz::run::run(&scene, &out, 2)?;
    let s = &outcome.summary;
    let get = |k: &str| s[k].as_f64().unwrap_or(f64::NAN);
    let _ = std::fs::remove_dir_all(&out);
    Ok([
        p / get("cmod_mm"),
        p / get("deflection_na_mm"),
        p / get("deflection_mm"),
    ])
}
