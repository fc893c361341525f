//! TEST GOAL
//!   The `fpz` binary as a user runs it (std::process::Command on CARGO_BIN_EXE_fpz, each test
//!   in a fresh directory under CARGO_TARGET_TMPDIR): exit codes (0 success, 2 bad input),
//!   error messages that name the place (file:line for parse errors, the group and the list
//!   of existing names for an unknown group, the cell for an inverted cell, the rigid-body
//!   message for missing supports), nothing written on bad input (the -o directory does not
//!   exist afterwards), `fpz check` agreeing with `fpz solve` on every bad file, the mesh
//!   generator's output accepted by `fpz check`, and `--help` with "Examples" everywhere.
//!
//! MESH
//!   `fpz mesh 3pb` output: a small notched beam (H = 4, S = 8, L = 10, a = 1, w = 2,
//!   h = 2, 16 Q4 cells, 27 nodes) for the bad-input cases, edited in the test (truncated;
//!   quad block's element type 3 → 9; first quad's node order reversed = clockwise), and the
//!   CN5-1 beam with h_min = 2. Scenes are TOML strings written next to the meshes
//!   (`sc/…toml`, meshes in `sc/m/`, so `[mesh.file] path` is relative to the scene's
//!   directory, not to the working directory).
//!
//! BCs
//!   Pin at support_left, roller at support_right, load −1000 N at `load` (built-in elastic
//!   CN5-1: the same, thickness 30.9 mm, E = 7 GPa, ν = 0.25).
//!
//! REFERENCES
//!   README.md "Exit codes" (0 / 1 / 2, nothing written on bad input) and "Scene files";
//!   statics: ΣR_y = P for the built-in elastic scene (P = 1000 N).

use std::path::Path;
use std::process::{Command, Output};

mod common;
use common::scratch::scratch_dir;

const FPZ: &str = env!("CARGO_BIN_EXE_fpz");

fn fpz(cwd: &Path, args: &[&str]) -> Output {
    Command::new(FPZ)
        .args(args)
        .current_dir(cwd)
        .output()
        .expect("fpz runs")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn show(o: &Output) -> String {
    format!(
        "exit {:?}\n--- stdout\n{}\n--- stderr\n{}",
        o.status.code(),
        String::from_utf8_lossy(&o.stdout),
        stderr(o)
    )
}

/// 1-based line of the first line of `text` containing `needle`.
fn line_of(text: &str, needle: &str) -> usize {
    1 + text
        .lines()
        .position(|l| l.contains(needle))
        .unwrap_or_else(|| panic!("'{needle}' not in the text"))
}

const SUPPORTS_AND_LOAD: &str = r#"
[[support]]
group = "support_left"
x = 0.0
y = 0.0

[[support]]
group = "support_right"
y = 0.0

[[load]]
group = "load"
fy = "-1000 N"

[analysis]
control = "load"
"#;

/// A scene on the mesh file `mesh` (relative to the scene), with material lines `material`.
fn scene_on(mesh: &str, material: &str, rest: &str) -> String {
    format!(
        "title = \"cli test\"\nthickness = 1.0\n\n[mesh.file]\npath = \"{mesh}\"\n\n\
         [[material]]\ngroup = \"bulk\"\n{material}\n{rest}"
    )
}

const GOOD_MATERIAL: &str = "E = \"7 GPa\"\nnu = 0.25";

/// The small beam written by `fpz mesh 3pb` into `dir/name`.
fn small_mesh(dir: &Path, name: &str) -> String {
    let o = fpz(
        dir,
        &[
            "mesh",
            "3pb",
            "--height",
            "4",
            "--span",
            "8",
            "--length",
            "10",
            "--notch-length",
            "1",
            "--notch-width",
            "2",
            "--h-min",
            "2",
            "--h-max",
            "2",
            "--growth",
            "1",
            "-o",
            name,
        ],
    );
    assert_eq!(o.status.code(), Some(0), "{}", show(&o));
    std::fs::read_to_string(dir.join(name)).unwrap()
}

/// Index (0-based) of the header line of the 4.1 element block of quadrangles (type 3):
/// the line after `$Elements` + 1 whose tokens are `2 tag 3 count`.
fn quad_block_header(lines: &[&str]) -> usize {
    let start = lines.iter().position(|l| l.trim() == "$Elements").unwrap() + 2;
    (start..lines.len())
        .find(|&i| {
            let t: Vec<&str> = lines[i].split_whitespace().collect();
            t.len() == 4 && t[0] == "2" && t[2] == "3"
        })
        .expect("a quad element block")
}

#[test]
fn solve_builtin_elastic_writes_fields_and_summary() {
    let dir = scratch_dir("builtin");
    let o = fpz(&dir, &["solve", "builtin:cn5-1-elastic", "-o", "D"]);
    assert_eq!(o.status.code(), Some(0), "{}", show(&o));
    assert!(dir.join("D/fields.vtu").is_file(), "no D/fields.vtu");
    let text = std::fs::read_to_string(dir.join("D/summary.json")).expect("D/summary.json");
    let s: serde_json::Value = serde_json::from_str(&text).unwrap();
    let p = s["load_N"].as_f64().unwrap();
    assert!((p - 1000.0).abs() < 1e-9, "load_N = {p}");
    let r = s["reactions_N"].as_object().expect("reactions_N");
    let (sx, sy) = r.values().fold((0.0, 0.0), |(x, y), v| {
        (x + v[0].as_f64().unwrap(), y + v[1].as_f64().unwrap())
    });
    println!("reactions {r:?}: ΣRx = {sx:e}, ΣRy = {sy}");
    assert!((sy - 1000.0).abs() < 1e-9 * 1000.0, "ΣRy = {sy}");
    assert!(sx.abs() < 1e-9 * 1000.0, "ΣRx = {sx}");
}

/// One bad input: the scene to solve (and check), an optional mesh file to check on its
/// own, and what stderr must contain.
struct Bad {
    name: &'static str,
    scene: String,
    mesh: Option<String>,
    expect: Vec<String>,
}

#[test]
fn bad_input_exits_2_names_the_place_and_writes_nothing() {
    let dir = scratch_dir("bad");
    let sc = dir.join("sc");
    let m = sc.join("m");
    std::fs::create_dir_all(&m).unwrap();
    let good = small_mesh(&m, "good.msh");
    let lines: Vec<&str> = good.lines().collect();
    let hdr = quad_block_header(&lines);

    // Truncated: the first half of the file, cut at a line boundary.
    let cut = good[..good.len() / 2].rfind('\n').unwrap() + 1;
    std::fs::write(m.join("truncated.msh"), &good[..cut]).unwrap();
    // Unknown element type 9 (6-node triangle) in the quad block header.
    let mut l9: Vec<String> = lines.iter().map(|s| s.to_string()).collect();
    let mut t: Vec<&str> = lines[hdr].split_whitespace().collect();
    t[2] = "9";
    l9[hdr] = t.join(" ");
    std::fs::write(m.join("type9.msh"), l9.join("\n") + "\n").unwrap();
    // Inverted: the first quad listed clockwise.
    let mut linv: Vec<String> = lines.iter().map(|s| s.to_string()).collect();
    let q: Vec<&str> = lines[hdr + 1].split_whitespace().collect();
    assert_eq!(q.len(), 5, "quad element line: {}", lines[hdr + 1]);
    linv[hdr + 1] = format!("{} {} {} {} {}", q[0], q[4], q[3], q[2], q[1]);
    std::fs::write(m.join("inverted.msh"), linv.join("\n") + "\n").unwrap();
    let trunc_line_hint = good[..cut].lines().count(); // the error is at or after the cut

    let unknown_key = scene_on(
        "m/good.msh",
        "E = \"7 GPa\"\nnu = 0.25\nyoungs_modulus = 7000",
        SUPPORTS_AND_LOAD,
    );
    let nan_e = scene_on("m/good.msh", "E = \"nan\"\nnu = 0.25", SUPPORTS_AND_LOAD);
    let bad_unit = scene_on("m/good.msh", "E = \"7 Gpa\"\nnu = 0.25", SUPPORTS_AND_LOAD);
    let cases =
        vec![
        Bad {
            name: "truncated",
            scene: scene_on("m/truncated.msh", GOOD_MATERIAL, SUPPORTS_AND_LOAD),
            mesh: Some("m/truncated.msh".into()),
            expect: vec!["truncated.msh:".into()],
        },
        Bad {
            name: "type9",
            scene: scene_on("m/type9.msh", GOOD_MATERIAL, SUPPORTS_AND_LOAD),
            mesh: Some("m/type9.msh".into()),
            expect: vec![format!("type9.msh:{}:", hdr + 1), "9".into()],
        },
        Bad {
            name: "unknown_key",
            expect: vec![
                format!("unknown_key.toml:{}:", line_of(&unknown_key, "youngs_modulus")),
                "youngs_modulus".into(),
            ],
            scene: unknown_key,
            mesh: None,
        },
        Bad {
            name: "unknown_group",
            scene: scene_on(
                "m/good.msh",
                GOOD_MATERIAL,
                &SUPPORTS_AND_LOAD.replace("\"support_right\"", "\"support_middle\""),
            ),
            mesh: None,
            expect: vec![
                "support_middle".into(),
                "support_left".into(),
                "support_right".into(),
                "notch_mouth_left".into(),
                "bulk".into(),
            ],
        },
        Bad {
            name: "negative_e",
            scene: scene_on("m/good.msh", "E = -7000\nnu = 0.25", SUPPORTS_AND_LOAD),
            mesh: None,
            expect: vec!["negative_e.toml".into(), "-7000".into(), "bulk".into()],
        },
        Bad {
            name: "nan_e",
            expect: vec![
                format!("nan_e.toml:{}:", line_of(&nan_e, "nan")),
                "nan".into(),
            ],
            scene: nan_e,
            mesh: None,
        },
        Bad {
            name: "bad_unit",
            expect: vec![
                format!("bad_unit.toml:{}:", line_of(&bad_unit, "Gpa")),
                "Gpa".into(),
            ],
            scene: bad_unit,
            mesh: None,
        },
        Bad {
            name: "inverted",
            scene: scene_on("m/inverted.msh", GOOD_MATERIAL, SUPPORTS_AND_LOAD),
            mesh: Some("m/inverted.msh".into()),
            expect: vec!["cell 0".into()],
        },
        Bad {
            name: "no_supports",
            scene: scene_on(
                "m/good.msh",
                GOOD_MATERIAL,
                "[[support]]\ngroup = \"support_right\"\ny = 0.0\n\n[[load]]\ngroup = \"load\"\n\
                 fy = -1000.0\n\n[analysis]\ncontrol = \"load\"\n",
            ),
            mesh: None,
            expect: vec!["rigid-body motion — add supports".into()],
        },
    ];
    let mut failures = Vec::new();
    for c in &cases {
        let scene_rel = format!("sc/{}.toml", c.name);
        std::fs::write(dir.join(&scene_rel), &c.scene).unwrap();
        let out = format!("out_{}", c.name);
        let o = fpz(&dir, &["solve", &scene_rel, "-o", &out]);
        let err = stderr(&o);
        println!("{}: exit {:?}: {}", c.name, o.status.code(), err.trim());
        let mut problems = Vec::new();
        if o.status.code() != Some(2) {
            problems.push(format!("solve exit {:?}, expected 2", o.status.code()));
        }
        if dir.join(&out).exists() {
            problems.push(format!("solve created the output directory {out}"));
        }
        for e in &c.expect {
            if !err.contains(e.as_str()) {
                problems.push(format!("stderr lacks '{e}'"));
            }
        }
        if c.name == "inverted" && !(err.contains("negative Jacobian") || err.contains("inverted"))
        {
            problems.push("stderr says neither 'negative Jacobian' nor 'inverted'".into());
        }
        if c.name == "truncated" {
            // file:line with a line at or after the cut
            let line = err
                .split("truncated.msh:")
                .nth(1)
                .and_then(|s| s.split(':').next())
                .and_then(|s| s.trim().parse::<usize>().ok());
            if line.is_none_or(|l| l < trunc_line_hint) {
                problems.push(format!(
                    "truncated: no line ≥ {trunc_line_hint} after the file name"
                ));
            }
        }
        let chk = fpz(&dir, &["check", &scene_rel]);
        if chk.status.code() != Some(2) {
            problems.push(format!("check {scene_rel}: {}", show(&chk)));
        }
        if let Some(mesh) = &c.mesh {
            let chk = fpz(&sc, &["check", mesh]);
            println!(
                "  check {mesh}: exit {:?}: {}",
                chk.status.code(),
                stderr(&chk).trim()
            );
            if chk.status.code() != Some(2) {
                problems.push(format!("check {mesh}: {}", show(&chk)));
            }
            if c.name == "inverted" {
                let e = stderr(&chk);
                if !(e.contains("negative Jacobian") || e.contains("inverted"))
                    || !e.contains("cell 0")
                {
                    problems.push(format!("check {mesh} does not name the inverted cell: {e}"));
                }
            }
        }
        if !problems.is_empty() {
            failures.push(format!(
                "{}: {}\n  stderr: {}",
                c.name,
                problems.join("; "),
                err.trim()
            ));
        }
    }
    assert!(failures.is_empty(), "\n{}", failures.join("\n"));

    // The good scene on the good mesh passes check and solves.
    std::fs::write(
        sc.join("good.toml"),
        scene_on("m/good.msh", GOOD_MATERIAL, SUPPORTS_AND_LOAD),
    )
    .unwrap();
    let o = fpz(&dir, &["check", "sc/good.toml"]);
    assert_eq!(o.status.code(), Some(0), "{}", show(&o));
    let o = fpz(&dir, &["check", "builtin:cn5-1-elastic"]);
    assert_eq!(o.status.code(), Some(0), "{}", show(&o));
    let o = fpz(&dir, &["solve", "sc/good.toml", "-o", "out_good"]);
    assert_eq!(o.status.code(), Some(0), "{}", show(&o));
    assert!(dir.join("out_good/summary.json").is_file());
}

#[test]
fn mesh_3pb_output_passes_check() {
    let dir = scratch_dir("mesh");
    let o = fpz(&dir, &["mesh", "3pb", "--h-min", "2", "-o", "F.msh"]);
    assert_eq!(o.status.code(), Some(0), "{}", show(&o));
    assert!(dir.join("F.msh").is_file());
    let o = fpz(&dir, &["check", "F.msh"]);
    assert_eq!(o.status.code(), Some(0), "{}", show(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    for g in ["support_left", "support_right", "load", "ligament", "bulk"] {
        assert!(out.contains(g), "check output lacks group {g}: {out}");
    }
}

#[test]
fn every_help_exits_0_and_shows_examples() {
    let dir = scratch_dir("help");
    let mut missing = Vec::new();
    for args in [
        &["solve", "--help"][..],
        &["check", "--help"],
        &["mesh", "--help"],
        &["mesh", "3pb", "--help"],
    ] {
        let o = fpz(&dir, args);
        assert_eq!(o.status.code(), Some(0), "fpz {args:?}: {}", show(&o));
        if !String::from_utf8_lossy(&o.stdout).contains("Examples") {
            missing.push(format!("fpz {}", args.join(" ")));
        }
    }
    assert!(missing.is_empty(), "no \"Examples\" in: {missing:?}");
}

/// `fpz check` on measured-data tables: a well-formed DIC table is accepted (exit 0, point count
/// as written in the file); a NaN or a text cell is refused with exit 2 naming line and column.
#[test]
fn check_validates_measured_data_tables() {
    let dir = scratch_dir("check-measured");
    let good = dir.join("points.csv");
    std::fs::write(
        &good,
        "x,y,u,v\n0,0,0.001,0\n1,0,0.002,0\n2,1,0.003,0.0001\n",
    )
    .unwrap();
    let o = fpz(&dir, &["check", good.to_str().unwrap()]);
    assert!(o.status.success(), "{}", show(&o));
    assert!(
        String::from_utf8_lossy(&o.stdout).contains("3 points"),
        "{}",
        show(&o)
    );
    for (name, body, line, col) in [
        ("nan.csv", "x,y,u,v\n0,0,0.001,0\n1,0,NaN,0\n", 3, 3),
        ("text.csv", "x,y,u,v\n0,0,0.001,0\n1,0,0.002,abc\n", 3, 4),
    ] {
        let p = dir.join(name);
        std::fs::write(&p, body).unwrap();
        let o = fpz(&dir, &["check", p.to_str().unwrap()]);
        assert_eq!(o.status.code(), Some(2), "{}", show(&o));
        let err = stderr(&o);
        assert!(err.contains(&format!("{name}:{line}")), "{err}");
        assert!(err.contains(&format!("column {col}")), "{err}");
    }
}
