//! TEST GOAL
//!   Particle scenes (`[particles]`, src/scene/particles.rs) as a user meets them through the
//!   `fpz` binary: a bad scene — an unknown key, a value with a wrong unit, out-of-range
//!   values, a missing key, an unknown control — is an error naming the file, the line or the
//!   key, with exit code 2 and nothing written (`fpz solve` creates no output directory), and
//!   `fpz check` agrees with `fpz solve`; `fpz check` accepts both shipped particle scenes and
//!   prints the law's openings and the time step; an FE-only command refuses a particle scene
//!   by name.
//!
//! SETUP
//!   A small valid particle scene (24 × 12 mm beam, radii 0.3–0.4 mm), each bad case one edit
//!   of it; `scenes/cn5-1-bpm.toml` and `scenes/cn5-1-bpm-seed.toml`. Nothing here runs
//!   genesis (every error is found before it).
//!
//! REFERENCES
//!   Closed forms of the plan (src/run/particles/plan.rs): δ_c = n_b/K_n + n_b/K_np
//!   (= 4.3/10 950 + 4.3/54.75 = 7.89e-2 mm for the scaled scene), Δt = f min(√(m/(6 K_n)),
//!   √(I/(6 K_s r²))) with m = ρ π r_min², I = m r_min²/2 (the smallest disk with 6 contacts;
//!   the rotational bound √(m/(12 K_s)) is the smaller one for K_s > K_n/2, the translational
//!   one for the scenes' K_s = 0.434 K_n). The bond gap tolerance at most ½ δ_0 = ½ n_b/K_n
//!   (src/bpm/genesis.rs). README "Exit codes".

use std::path::Path;
use std::process::{Command, Output};

mod common;
use common::particle_scene::small_particle_beam;
use common::scratch::scratch_dir;

const FPZ: &str = env!("CARGO_BIN_EXE_fpz");

/// The shipped scenes' calibrated law (MPa, N/mm), as `scenes/cn5-1-bpm*.toml` state it.
const KN: f64 = 10_950.0;
const KS: f64 = 4_750.0;
const NB_SCALED: f64 = 4.3;
const NB_SEED: f64 = 0.92;

fn fpz(cwd: &Path, args: &[&str]) -> Output {
    Command::new(FPZ)
        .args(args)
        .current_dir(cwd)
        .output()
        .expect("fpz runs")
}

/// A valid particle scene (no genesis runs in this file).
fn valid() -> String {
    small_particle_beam("50 mm/s", None, 2)
}

/// The scene with `from` replaced by `to` (which must occur once).
fn edit(from: &str, to: &str) -> String {
    let valid = valid();
    assert_eq!(valid.matches(from).count(), 1, "{from}");
    valid.replace(from, to)
}

/// Writes `text` as `dir/scene.toml`, runs `fpz check` and `fpz solve` on it and checks both
/// fail with exit 2, the same message, and no output directory; returns the message.
fn rejected(name: &str, text: &str) -> String {
    let dir = scratch_dir(name);
    std::fs::write(dir.join("scene.toml"), text).unwrap();
    let check = fpz(&dir, &["check", "scene.toml"]);
    let solve = fpz(&dir, &["solve", "scene.toml", "-o", "out"]);
    for (what, o) in [("check", &check), ("solve", &solve)] {
        assert_eq!(
            o.status.code(),
            Some(2),
            "{name}: fpz {what} should exit 2: {}",
            String::from_utf8_lossy(&o.stderr)
        );
    }
    assert!(!dir.join("out").exists(), "{name}: solve wrote out/");
    let message = String::from_utf8_lossy(&check.stderr).into_owned();
    assert_eq!(
        message,
        String::from_utf8_lossy(&solve.stderr),
        "{name}: check and solve disagree"
    );
    assert!(
        message.contains("scene.toml"),
        "{name}: no file named: {message}"
    );
    message
}

#[test]
fn the_small_scene_is_valid() {
    let dir = scratch_dir("valid");
    std::fs::write(dir.join("scene.toml"), valid()).unwrap();
    let o = fpz(&dir, &["check", "scene.toml"]);
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(out.contains("valid particle scene"), "{out}");
}

#[test]
fn an_unknown_key_is_named_with_its_line() {
    let m = rejected("unknown_key", &edit("knp = ", "kn_p = "));
    assert!(m.contains("kn_p"), "{m}");
    // The key is on line 28 of the scene.
    assert!(m.contains("scene.toml:28"), "{m}");
}

#[test]
fn a_value_with_a_unit_of_another_dimension_is_refused() {
    let m = rejected(
        "bad_unit",
        &edit(r#"r_min = "0.3 mm""#, r#"r_min = "0.3 N""#),
    );
    assert!(
        m.contains("unknown unit") && m.contains("scene.toml:5"),
        "{m}"
    );
    let m = rejected(
        "bad_rate",
        &edit(r#"rate = "50 mm/s""#, r#"rate = "50 km/h""#),
    );
    assert!(m.contains("unknown unit") && m.contains("mm/s"), "{m}");
}

#[test]
fn out_of_range_values_name_their_key() {
    for (name, from, to, key) in [
        (
            "radii",
            r#"r_max = "0.4 mm""#,
            r#"r_max = "0.2 mm""#,
            "particles.r_max",
        ),
        ("nb", r#"nb = "0.5 N/mm""#, "nb = 0", "particles.law.nb"),
        (
            // Above ½ δ_0 = ½ n_b/K_n = ½ × 0.5/1e4 = 2.5e-5 mm.
            "gap_tolerance",
            "cell_particles = 150",
            "cell_particles = 150\ngap_tolerance = \"3e-5 mm\"",
            "particles.genesis.gap_tolerance",
        ),
        (
            "friction",
            "friction = 0.5",
            "friction = -1",
            "particles.law.friction",
        ),
        (
            "damping",
            r#"control = "cmod""#,
            "control = \"cmod\"\ndamping = 1.5",
            "analysis.damping",
        ),
        (
            "record_every",
            "record_every = 100",
            "record_every = 0",
            "output.record_every",
        ),
        (
            "notch",
            r#"notch_length = "3.44 mm""#,
            r#"notch_length = "13 mm""#,
            "particles.beam",
        ),
        (
            "mass_scale",
            r#"control = "cmod""#,
            "control = \"cmod\"\nmass_scale = 0.5",
            "analysis.mass_scale",
        ),
    ] {
        let m = rejected(name, &edit(from, to));
        assert!(m.contains(key), "{name}: {m}");
    }
}

#[test]
fn a_missing_key_and_an_unknown_control_are_refused() {
    let m = rejected("missing_rate", &edit("rate = \"50 mm/s\"\n", ""));
    assert!(m.contains("rate"), "{m}");
    let m = rejected(
        "control",
        &edit(r#"control = "cmod""#, r#"control = "load""#),
    );
    assert!(m.contains("load") && m.contains("pin"), "{m}");
}

#[test]
fn an_fe_command_refuses_a_particle_scene_by_name() {
    let dir = scratch_dir("calibrate");
    std::fs::write(dir.join("scene.toml"), valid()).unwrap();
    let o = fpz(&dir, &["calibrate", "scene.toml", "--target-peak", "1000"]);
    let m = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{m}");
    assert!(m.contains("a particle scene"), "{m}");
}

/// The number after `key` in `text` (up to the next space or parenthesis).
fn number_after(text: &str, key: &str) -> f64 {
    let i = text.find(key).unwrap_or_else(|| panic!("{key} in {text}")) + key.len();
    let s: String = text[i..]
        .chars()
        .take_while(|c| !c.is_whitespace() && *c != '(' && *c != ';' && *c != ',')
        .collect();
    s.parse()
        .unwrap_or_else(|_| panic!("{key}: '{s}' in {text}"))
}

#[test]
fn both_shipped_particle_scenes_check_with_the_closed_form_openings_and_time_step() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let pi = std::f64::consts::PI;
    // (scene, r_min in mm, n_b in N/mm, K_n and K_s in MPa, as the scene states them)
    for (scene, r_min, nb, kn, ks) in [
        ("scenes/cn5-1-bpm.toml", 0.3, NB_SCALED, KN, KS),
        ("scenes/cn5-1-bpm-seed.toml", 0.068, NB_SEED, KN, KS),
    ] {
        let o = fpz(root, &["check", scene]);
        let out = String::from_utf8_lossy(&o.stdout);
        assert!(
            o.status.success(),
            "{scene}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        assert!(out.contains("valid particle scene"), "{out}");
        // δ_c = n_b/K_n + n_b/K_np with K_np = K_n/200.
        let delta_c = number_after(&out, "δ_c = ");
        assert!(
            (delta_c / (nb / kn + 200.0 * nb / kn) - 1.0).abs() < 1e-4,
            "{scene}: {out}"
        );
        // Δt = 0.5 min(√(m/(6 K_n)), √(I/(6 K_s r²))) with m = ρ π r_min², I = m r_min²/2,
        // ρ = 2.65e-9 t/mm³.
        let dt = number_after(&out, "Δt ≈ ");
        let m = 2.65e-9 * pi * r_min * r_min;
        let expected = 0.5 * (m / (6.0 * kn)).sqrt().min((m / (12.0 * ks)).sqrt());
        assert!(
            (dt / expected - 1.0).abs() < 1e-3,
            "{scene}: {dt} vs {expected}"
        );
    }
}

/// The static solver's keys: `step` is required with solver = "static" and belongs to it
/// alone (as are `linear_solver` and `body_contact`); the keys of the explicit dynamics are refused with it; a bad
/// setting names its key.
#[test]
fn the_static_solver_keys_are_checked() {
    let static_solver = r#"control = "cmod"
solver = "static""#;
    for (name, from, to, key) in [
        (
            "static_no_step",
            r#"control = "cmod""#,
            static_solver,
            "analysis.step",
        ),
        (
            "static_fast_rate",
            r#"control = "cmod""#,
            "control = \"cmod\"\nsolver = \"static\"\nstep = \"1 um\"\nfast_rate = \"100 mm/s\"",
            "analysis.fast_rate",
        ),
        (
            "explicit_step",
            r#"control = "cmod""#,
            "control = \"cmod\"\nstep = \"1 um\"",
            "analysis.step",
        ),
        (
            "static_min_step",
            r#"control = "cmod""#,
            "control = \"cmod\"\nsolver = \"static\"\nstep = \"1 um\"\nmin_step = \"2 um\"",
            "min_step",
        ),
        (
            "explicit_linear_solver",
            r#"control = "cmod""#,
            "control = \"cmod\"\nlinear_solver = \"multigrid\"",
            "analysis.linear_solver",
        ),
        (
            "explicit_body_contact",
            r#"control = "cmod""#,
            "control = \"cmod\"\nbody_contact = \"vertical\"",
            "analysis.body_contact",
        ),
        (
            "static_unknown_body_contact",
            r#"control = "cmod""#,
            "control = \"cmod\"\nsolver = \"static\"\nstep = \"1 um\"\nbody_contact = \"rolling\"",
            "unknown variant `rolling`, expected `exact` or `vertical`",
        ),
        (
            "static_unknown_linear_solver",
            r#"control = "cmod""#,
            "control = \"cmod\"\nsolver = \"static\"\nstep = \"1 um\"\nlinear_solver = \"cholesky\"",
            "unknown variant `cholesky`, expected one of `auto`, `direct`, `multigrid`",
        ),
        (
            "static_tolerance",
            r#"control = "cmod""#,
            "control = \"cmod\"\nsolver = \"static\"\nstep = \"1 um\"\nequilibrium_tolerance = -1",
            "tolerance",
        ),
    ] {
        let m = rejected(name, &edit(from, to));
        assert!(m.contains(key), "{name}: {m}");
    }
}
