//! TEST GOAL
//!   `OUT/report.html` is written at the end of every path-following run and is one
//!   self-contained page: exactly three inline `<svg>` figures (load–CMOD curve, crack state
//!   against load, crack state against CMOD), no `http://` or `https://` reference of any kind
//!   (no network, no external CSS/JS, no SVG namespace URLs), no `<script>`, the scene's TOML
//!   text HTML-escaped, the summary's peak load, and relative links to the VTK files.
//!
//! SETUP
//!   CN5-1 (the built-in scene) on a coarse mesh (h_min = 2, h_max = 8 mm), linear softening
//!   f_t = 2 MPa, G_F = 52 N/m, CMOD control to 20 % of the peak, VTK every 20th step.
//!
//! REFERENCES
//!   * HTML Living Standard, §13.1.2.4 (escapable raw text: `&`, `<`, `>`, quotes must be
//!     written as character references in element content and attribute values).
//!   * The page layout decided in src/output/report.rs (three charts: the load–CMOD curve and
//!     the two crack-state charts).

use fpz::output::xml::escape;
use fpz::scene::Scene;
use std::path::Path;

mod common;
use common::cn5_1::{builtin_cn5_1_coarse, with_law};
use common::scratch::scratch_dir;

#[test]
fn a_run_writes_a_self_contained_report() {
    let text = with_law(
        &builtin_cn5_1_coarse().replace("title = \"CN5-1", "title = \"<CN5-1> & co:"),
        "{ type = \"linear\", ft = \"2.0 MPa\", gf = \"52 N/m\" }",
    ) + "\n[output]\nvtk_every = 20\n";
    assert!(text.contains("h_min = \"2 mm\""));
    let scene = Scene::parse(&text, "test", Path::new(".")).unwrap();
    let out = scratch_dir("run");
    let outcome = fpz::run::run(&scene, &out, 2).unwrap();
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    assert_eq!(html.matches("<svg").count(), 3, "three inline figures");
    assert_eq!(html.matches("</svg>").count(), 3);
    assert!(!html.contains("http://") && !html.contains("https://"));
    assert!(!html.to_lowercase().contains("<script"));
    assert!(!html.contains("<link"), "no external stylesheet");
    // The scene text is there, escaped (the title's < > & and the TOML's quotes).
    assert!(html.contains("title = &quot;&lt;CN5-1&gt; &amp; co:"));
    assert!(html.contains("law = { type = &quot;linear&quot;, ft = &quot;2.0 MPa&quot;"));
    assert!(!html.contains("<CN5-1>"));
    // The summary's peak load is in the table, and the VTK collection is linked.
    let peak = outcome.summary["peak"]["load_N"].as_f64().unwrap();
    assert!(html.contains(&format!("{peak:.6}")), "peak {peak}");
    // The peak between steps is stated beside the step peak.
    let between = outcome.summary["peak"]["interpolated"]["load_N"]
        .as_f64()
        .unwrap();
    assert!(between >= peak);
    assert!(html.contains("Peak between steps"));
    assert!(html.contains(&format!("{between:.1} N")), "{between}");
    assert!(html.contains("href=\"fields.pvd\""));
    assert!(html.contains("href=\"steps/step_00020.vtu\""));
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn escape_follows_the_html_rules() {
    assert_eq!(
        escape(r#"<a href="x">Tom & 'Jerry'</a>"#),
        "&lt;a href=&quot;x&quot;&gt;Tom &amp; &#39;Jerry&#39;&lt;/a&gt;"
    );
    assert_eq!(escape("σ = 2 MPa"), "σ = 2 MPa");
}
