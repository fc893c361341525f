//! TEST GOAL
//!   The peak between steps (`summary.json` `peak.interpolated`, src/post/peak_between_steps.rs)
//!   is closer to the curve's maximum than the peak step: the interpolated peak of a run at a
//!   coarse step h is nearer the peak of the same beam run at h/8 than its step peak is, in
//!   load and in CMOD, by more than a factor of two.
//!
//! SETUP
//!   CN5-1 from the generator, h_min = 0.5 mm along the ligament, h_max = 8 mm, linear law
//!   f_t = 2 MPa, G_F = 52 N/m, CMOD control at a fixed step (max_step = step), stopped at a
//!   CMOD of 0.036 mm (past the peak at ≈ 0.0278 mm). Two coarse steps, h = 3.2 µm and
//!   3.7 µm, whose rows fall 0.3 h and 0.5 h from the peak (a step peak as far from it as a
//!   grid allows); each against h/8.
//!
//! REFERENCES
//!   The run at h/8 is the reference: its step peak is within h/16 of its curve's maximum in
//!   CMOD (the rows are every h/8), and both runs follow the same equilibrium path (the same
//!   mesh and law; only the steps differ). Measured (coarse step / coarse interpolated / fine
//!   step): h = 3.2 µm: CMOD 0.028800 / 0.027635 / 0.027600 mm, load 1473.230 / 1473.971 /
//!   1474.002 N; h = 3.7 µm: CMOD 0.025900 / 0.027597 / 0.027750 mm, load 1472.436 /
//!   1474.271 / 1474.033 N. The curve's top is a chain of kinks (an interface point starts
//!   softening at each): at steps that span few kinks the parabola gains little, hence
//!   coarse steps here.

mod common;
use common::cn5_1::cn5_1_scene;
use common::scratch::scratch_dir;
use serde_json::Value;

/// The summary's `peak` of the SETUP beam at the fixed CMOD step `step` (mm).
fn peak_at_step(step: f64, name: &str) -> Value {
    let scene = cn5_1_scene()
        .title(name)
        .h_min(0.5)
        .h_max(8.0)
        .linear_law("2.0 MPa", "52 N/m")
        .control("cmod")
        .step(step)
        .max_step(step)
        .max_cmod(0.036)
        .vtk_every(0)
        .scene();
    let out = scratch_dir(name);
    let r = fpz::run::run(&scene, &out, 1).unwrap();
    assert!(r.failed.is_none(), "{}", r.summary["status"]);
    let _ = std::fs::remove_dir_all(&out);
    r.summary["peak"].clone()
}

fn num(v: &Value, key: &str) -> f64 {
    v[key]
        .as_f64()
        .unwrap_or_else(|| panic!("no number `{key}` in {v}"))
}

#[test]
fn the_interpolated_peak_of_a_coarse_run_is_nearer_the_fine_runs_peak() {
    for (h, name) in [(0.0032, "h3.2um"), (0.0037, "h3.7um")] {
        let coarse = peak_at_step(h, name);
        let fine = peak_at_step(h / 8.0, &format!("{name}_over_8"));
        let i = &coarse["interpolated"];
        assert_eq!(i["method"], "parabola", "{coarse}");
        let (x_step, p_step) = (num(&coarse, "cmod_mm"), num(&coarse, "load_N"));
        let (x_int, p_int) = (num(i, "cmod_mm"), num(i, "load_N"));
        let (x_fine, p_fine) = (num(&fine, "cmod_mm"), num(&fine, "load_N"));
        // The vertex of a parabola opening downward through the peak row is above it.
        assert!(p_int >= p_step, "{coarse}");
        let (dx_step, dx_int) = ((x_step - x_fine).abs(), (x_int - x_fine).abs());
        let (dp_step, dp_int) = ((p_step - p_fine).abs(), (p_int - p_fine).abs());
        assert!(
            dx_int < 0.5 * dx_step,
            "h = {h}: |CMOD_interp − CMOD_fine| = {dx_int:.3e}, |CMOD_step − CMOD_fine| = {dx_step:.3e} mm"
        );
        assert!(
            dp_int < 0.5 * dp_step,
            "h = {h}: |P_interp − P_fine| = {dp_int:.3e}, |P_step − P_fine| = {dp_step:.3e} N"
        );
        // The fine run's own interpolation moves its peak by less than its half step.
        let fi = &fine["interpolated"];
        assert!((num(fi, "cmod_mm") - x_fine).abs() <= h / 16.0, "{fine}");
    }
}
