//! TEST GOAL
//!   Hostile input never crashes fpz: the mesh readers (Gmsh 2.2 / 4.1 ASCII and binary,
//!   VTK legacy and XML), the scene parser with the model build, the measured-data table
//!   reader and the checkpoint decoder return either a value or an `Error` — no panic, no
//!   hang (each case < 2 s), no allocation driven by a size field (a huge count is an error,
//!   not an out-of-memory abort). Named cases give a clear input error (exit code 2) whose
//!   message names the culprit.
//!
//! SETUP
//!   proptest (bounded: 256 cases per reader, 128 scene cases) mutates valid seed files:
//!   truncation at a random byte, random byte overwrites, random insertions, and replacement
//!   of a random numeric token by a hostile one (0, −1, 2⁶⁴−1, 4e9, NaN, inf, 1e308, "") —
//!   the last reaches every count field in the ASCII formats. Seeds: tests/data/*.msh, the
//!   legacy .vtk there, a .vtu written by fpz (zlib binary), an XML ASCII .vtu, a small scene
//!   on the beam generator, a measured-data CSV.
//!   Named cases: a 2 × 1 quad mesh in Gmsh 2.2 written here, varied one defect at a time.
//!   (vtkio panics on some corrupted compressed XML headers; fpz's VTK reader catches those
//!   panics and turns them into errors, so their messages may appear on stderr here.)
//!
//! REFERENCES
//!   Issue 8 (hostile input); Gmsh file-format 2.2 / 4.1 (gmsh.info/doc, "MSH file format");
//!   VTK file formats (kitware.com, "VTK File Formats"). Expected outcome of every named case:
//!   the input is invalid, so the only correct answer is a refusal that says why.

use fpz::scene::Scene;
use proptest::prelude::*;
use proptest::test_runner::{Config, TestRunner};
use std::path::Path;
use std::time::{Duration, Instant};

mod common;
use common::scratch::scratch_dir;

fn data(name: &str) -> Vec<u8> {
    std::fs::read(
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("tests/data")
            .join(name),
    )
    .unwrap()
}

/// One way of breaking a file.
#[derive(Clone, Debug)]
enum Mutation {
    Truncate(usize),
    Overwrite(Vec<(usize, u8)>),
    Insert(usize, Vec<u8>),
    /// Replace the k-th numeric token (ASCII) by a hostile value.
    Token(usize, &'static str),
}

const HOSTILE: [&str; 10] = [
    "0",
    "-1",
    "18446744073709551615",
    "4000000000",
    "NaN",
    "inf",
    "-inf",
    "1e308",
    "",
    "99999999999999999999999",
];

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        any::<usize>().prop_map(Mutation::Truncate),
        proptest::collection::vec((any::<usize>(), any::<u8>()), 1..8)
            .prop_map(Mutation::Overwrite),
        (
            any::<usize>(),
            proptest::collection::vec(any::<u8>(), 1..16)
        )
            .prop_map(|(at, b)| Mutation::Insert(at, b)),
        (any::<usize>(), 0..HOSTILE.len()).prop_map(|(k, h)| Mutation::Token(k, HOSTILE[h])),
        (any::<usize>(), 0..HOSTILE.len()).prop_map(|(k, h)| Mutation::Token(k, HOSTILE[h])),
    ]
}

/// Byte ranges of the ASCII numeric tokens of `b`.
fn numeric_tokens(b: &[u8]) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    let mut i = 0;
    while i < b.len() {
        if b[i].is_ascii_digit() || (b[i] == b'-' && b.get(i + 1).is_some_and(u8::is_ascii_digit)) {
            let s = i;
            i += 1;
            while i < b.len() && (b[i].is_ascii_digit() || b"+-.eE".contains(&b[i])) {
                i += 1;
            }
            out.push((s, i));
        } else {
            i += 1;
        }
    }
    out
}

fn apply(seed: &[u8], m: &Mutation) -> Vec<u8> {
    let mut b = seed.to_vec();
    match m {
        Mutation::Truncate(at) => b.truncate(at % (seed.len() + 1)),
        Mutation::Overwrite(list) => {
            for &(at, v) in list {
                if !b.is_empty() {
                    let n = b.len();
                    b[at % n] = v;
                }
            }
        }
        Mutation::Insert(at, bytes) => {
            let at = at % (b.len() + 1);
            b.splice(at..at, bytes.iter().copied());
        }
        Mutation::Token(k, v) => {
            let t = numeric_tokens(&b);
            if !t.is_empty() {
                let (s, e) = t[k % t.len()];
                b.splice(s..e, v.bytes());
            }
        }
    }
    b
}

/// Runs `cases` mutations of every seed through `f`; fails on a panic or a slow case.
fn fuzz(name: &str, seeds: &[Vec<u8>], cases: u32, f: impl Fn(&[u8])) {
    let mut runner = TestRunner::new(Config {
        cases,
        failure_persistence: None,
        ..Config::default()
    });
    for (i, seed) in seeds.iter().enumerate() {
        runner
            .run(&mutation(), |m| {
                let bytes = apply(seed, &m);
                let t = Instant::now();
                let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| f(&bytes)));
                prop_assert!(r.is_ok(), "{name} seed {i}: panic on {m:?}");
                prop_assert!(
                    t.elapsed() < Duration::from_secs(2),
                    "{name} seed {i}: {m:?} took {:?}",
                    t.elapsed()
                );
                Ok(())
            })
            .unwrap_or_else(|e| panic!("{name}: {e}"));
    }
}

fn read_mesh_ok(name: &str, bytes: &[u8]) {
    let p = Path::new(name);
    let r = if name.ends_with(".msh") {
        fpz::mesh::gmsh::read_bytes(p, bytes)
    } else {
        fpz::mesh::vtk::read_bytes(p, bytes)
    };
    if let Ok(mesh) = r {
        let _ = fpz::mesh::check(&mesh);
    }
}

#[test]
fn gmsh_readers_survive_mutated_files() {
    let seeds: Vec<Vec<u8>> = [
        "gmsh_small_22.msh",
        "gmsh_small_22_by_gmsh.msh",
        "gmsh_small_41.msh",
        "gmsh_small_41_bin.msh",
        "gmsh_permuted_41.msh",
    ]
    .iter()
    .map(|n| data(n))
    .collect();
    fuzz("gmsh", &seeds, 256, |b| read_mesh_ok("fuzz.msh", b));
}

fn vtu_seed() -> Vec<u8> {
    let mesh = fpz::mesh::gmsh::read_bytes(Path::new("s.msh"), &data("gmsh_small_41.msh")).unwrap();
    let dir = scratch_dir("vtu_seed");
    let p = dir.join("seed.vtu");
    fpz::output::vtk::write_vtu(&p, &mesh, &[], &[]).unwrap();
    std::fs::read(p).unwrap()
}

const VTU_ASCII: &str = r#"<?xml version="1.0"?>
<VTKFile type="UnstructuredGrid" version="0.1" byte_order="LittleEndian">
  <UnstructuredGrid>
    <Piece NumberOfPoints="4" NumberOfCells="1">
      <Points>
        <DataArray type="Float64" NumberOfComponents="3" format="ascii">0 0 0 1 0 0 1 1 0 0 1 0</DataArray>
      </Points>
      <Cells>
        <DataArray type="Int64" Name="connectivity" format="ascii">0 1 2 3</DataArray>
        <DataArray type="Int64" Name="offsets" format="ascii">4</DataArray>
        <DataArray type="UInt8" Name="types" format="ascii">9</DataArray>
      </Cells>
    </Piece>
  </UnstructuredGrid>
</VTKFile>
"#;

#[test]
fn vtk_readers_survive_mutated_files() {
    let legacy = data("legacy_ascii_groups.vtk");
    fuzz("vtk legacy", &[legacy], 256, |b| {
        read_mesh_ok("fuzz.vtk", b)
    });
    let xml = vec![vtu_seed(), VTU_ASCII.as_bytes().to_vec()];
    fuzz("vtu", &xml, 256, |b| read_mesh_ok("fuzz.vtu", b));
}

const SMALL_SCENE: &str = r#"title = "small"
thickness = 5.0
[mesh.beam]
height = 10.0
span = 40.0
length = 44.0
notch_length = 1.0
notch_width = 1.0
h_min = 1.0
h_max = 2.0
growth = 1.2
[[material]]
group = "bulk"
E = "7 GPa"
nu = 0.25
plane = "stress"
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
fy = "-100 N"
[interface]
curve = "ligament"
penalty_factor = 100
law = { type = "linear", ft = "2.0 MPa", gf = "52 N/m" }
[analysis]
control = "cmod"
step = 0.001
max_steps = 10
"#;

#[test]
fn scene_parser_and_model_build_survive_mutated_scenes() {
    // The seed itself is valid.
    let s = Scene::parse(SMALL_SCENE, "small", Path::new(".")).unwrap();
    fpz::model::Model::build(&s, 1).unwrap();
    fuzz("scene", &[SMALL_SCENE.as_bytes().to_vec()], 128, |b| {
        let Ok(text) = std::str::from_utf8(b) else {
            return;
        };
        if let Ok(scene) = Scene::parse(text, "fuzz.toml", Path::new(".")) {
            let _ = fpz::model::Model::build(&scene, 1);
        }
    });
}

const MEASURED_CSV: &str =
    "# x, y and u_x of a DIC line\nx_mm,y_mm,ux_mm\n-1.0,3.9,0.001\n0.0,3.9,0.002\n1.0,3.9,0.003\n";

#[test]
fn measured_table_reader_and_checkpoint_decoder_survive_mutations() {
    fuzz(
        "measured csv",
        &[MEASURED_CSV.as_bytes().to_vec()],
        256,
        |b| {
            if let Ok(text) = std::str::from_utf8(b) {
                let _ = fpz::results::measured::table::read_str(Path::new("fuzz.csv"), text);
            }
        },
    );
    // A real checkpoint from a 3-step run of the small scene.
    let dir = scratch_dir("ck_seed");
    let scene = Scene::parse(
        &SMALL_SCENE.replace("max_steps = 10", "max_steps = 3"),
        "s",
        Path::new("."),
    )
    .unwrap();
    fpz::run::run(&scene, &dir, 1).unwrap();
    let ck = std::fs::read(dir.join("checkpoint.bin")).unwrap();
    fuzz("checkpoint", &[ck], 256, |b| {
        let _ = fpz::run::checkpoint::decode(b);
    });
}

// ------------------------------------------------------------------ named cases

/// A 2 × 1 quad strip in Gmsh 2.2 (nodes 1–6 on x = 0, 1, 2 × y = 0, 1): point groups
/// `fix_a` (node 1), `fix_b` (node 3), `tip` (node 6); line group `mid` (2–5); cells `bulk`.
fn strip(nodes: &str, elements: &str) -> String {
    format!(
        "$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$PhysicalNames\n5\n0 1 \"fix_a\"\n0 2 \"fix_b\"\n0 6 \"tip\"\n1 3 \"mid\"\n2 4 \"bulk\"\n$EndPhysicalNames\n$Nodes\n{nodes}$EndNodes\n$Elements\n{elements}$EndElements\n"
    )
}

const NODES: &str = "6\n1 0 0 0\n2 1 0 0\n3 2 0 0\n4 0 1 0\n5 1 1 0\n6 2 1 0\n";
const ELEMENTS: &str = "6\n1 15 2 1 1 1\n2 15 2 2 2 3\n3 15 2 6 6 6\n4 1 2 3 3 2 5\n5 3 2 4 1 1 2 5 4\n6 3 2 4 1 2 3 6 5\n";

fn strip_scene(mesh: &str, supports: &str, extra: &str) -> String {
    format!(
        r#"thickness = 1.0
[mesh.file]
path = "{mesh}"
[[material]]
group = "bulk"
E = 1000.0
nu = 0.2
{supports}
[[load]]
group = "tip"
fy = -1.0
{extra}
"#
    )
}

const SUPPORTS: &str =
    "[[support]]\ngroup = \"fix_a\"\nx = 0.0\ny = 0.0\n[[support]]\ngroup = \"fix_b\"\ny = 0.0\n";
const IFACE: &str = "[interface]\ncurve = \"mid\"\nlaw = { type = \"linear\", ft = 1.0, gf = 0.01 }\n[measure]\ncmod = [\"fix_a\", \"fix_b\"]\n";

/// Writes the mesh and scene, builds the model; returns the error message (must be an input
/// error, exit code 2).
fn build_error(tag: &str, mesh: &str, scene: &str) -> String {
    let dir = scratch_dir(tag);
    std::fs::write(dir.join("m.msh"), mesh).unwrap();
    let text = scene.replace("{mesh}", "m.msh");
    let r = Scene::parse(&text, "case.toml", &dir).and_then(|s| fpz::model::Model::build(&s, 1));
    let e = r.err().unwrap_or_else(|| panic!("{tag}: accepted"));
    assert_eq!(e.exit_code(), 2, "{tag}: {e}");
    let msg = e.to_string();
    eprintln!("{tag}: {msg}");
    msg
}

fn expect(tag: &str, msg: &str, any_of: &[&str]) {
    let low = msg.to_lowercase();
    assert!(
        any_of.iter().any(|w| low.contains(&w.to_lowercase())),
        "{tag}: message does not name the problem ({any_of:?}): {msg}"
    );
}

#[test]
fn the_valid_strip_builds() {
    let dir = scratch_dir("valid");
    std::fs::write(dir.join("m.msh"), strip(NODES, ELEMENTS)).unwrap();
    let s = Scene::parse(&strip_scene("m.msh", SUPPORTS, IFACE), "case.toml", &dir).unwrap();
    let m = fpz::model::Model::build(&s, 1).unwrap();
    assert_eq!(m.interfaces.len(), 1);
}

#[test]
fn named_mesh_defects_are_refused_clearly() {
    let scene = strip_scene("{mesh}", SUPPORTS, "");
    let ok = strip(NODES, ELEMENTS);
    // truncated inside $Nodes / $Elements
    for cut in [ok.find("3 2 0 0").unwrap(), ok.find("5 3 2 4").unwrap()] {
        let m = &ok[..cut];
        let msg = build_error("truncated", m, &scene);
        expect(
            "truncated",
            &msg,
            &["end", "truncat", "missing", "expected"],
        );
    }
    // wrong counts
    let msg = build_error(
        "node_count",
        &strip(&NODES.replacen('6', "9", 1), ELEMENTS),
        &scene,
    );
    expect(
        "node_count",
        &msg,
        &["node", "count", "expected", "$EndNodes"],
    );
    let msg = build_error(
        "elem_count",
        &strip(NODES, &ELEMENTS.replacen('6', "7", 1)),
        &scene,
    );
    expect(
        "elem_count",
        &msg,
        &["element", "count", "expected", "$EndElements"],
    );
    // a huge count: refused, not allocated
    let msg = build_error(
        "huge_count",
        &strip(&NODES.replacen('6', "4000000000000", 1), ELEMENTS),
        &scene,
    );
    expect(
        "huge_count",
        &msg,
        &["node", "count", "expected", "exceeds", "$EndNodes"],
    );
    // NaN / Inf coordinates
    for bad in ["nan", "inf"] {
        let m = strip(&NODES.replace("5 1 1 0", &format!("5 1 {bad} 0")), ELEMENTS);
        let msg = build_error(bad, &m, &scene);
        expect(bad, &msg, &["finite", "nan", "inf", "number", "coordinate"]);
    }
    // duplicate node id
    let m = strip(
        &NODES
            .replace("6\n1 0 0 0", "6\n1 0 0 0\n1 0 0 0")
            .replacen("6\n", "7\n", 1),
        ELEMENTS,
    );
    let msg = build_error("duplicate", &m, &scene);
    expect(
        "duplicate",
        &msg,
        &["duplicate", "twice", "repeated", "node 1"],
    );
    // node id out of range
    let msg = build_error(
        "out_of_range",
        &strip(NODES, &ELEMENTS.replace("2 3 6 5\n", "2 3 9 5\n")),
        &scene,
    );
    expect(
        "out_of_range",
        &msg,
        &["9", "unknown node", "does not exist", "range"],
    );
    // inverted (clockwise) and degenerate cells
    let msg = build_error(
        "inverted",
        &strip(NODES, &ELEMENTS.replace("1 2 5 4\n", "1 4 5 2\n")),
        &scene,
    );
    expect(
        "inverted",
        &msg,
        &["negative jacobian", "clockwise", "inverted"],
    );
    // (a quad with two coincident nodes is a valid collapsed triangle; three collinear nodes
    // with a repeated one have zero area)
    let m = strip(NODES, &ELEMENTS.replace("1 2 5 4\n", "1 2 3 2\n"));
    let msg = build_error("degenerate", &m, &scene);
    expect("degenerate", &msg, &["degenerate", "zero area", "jacobian"]);
    // disconnected mesh: a third quad (nodes 7–10) with no support
    let nodes = format!(
        "{}7 5 0 0\n8 6 0 0\n9 6 1 0\n10 5 1 0\n",
        NODES.replacen('6', "10", 1)
    );
    let elems = format!("{}7 3 2 4 1 7 8 9 10\n", ELEMENTS.replacen('6', "7", 1));
    let msg = build_error("disconnected", &strip(&nodes, &elems), &scene);
    expect("disconnected", &msg, &["rigid-body motion — add supports"]);
    // missing supports
    let msg = build_error("no_supports", &ok, &strip_scene("{mesh}", "", ""));
    expect("no_supports", &msg, &["rigid-body motion — add supports"]);
    // an interface curve that is not a chain of mesh edges (diagonal 1–6)
    let m = strip(
        NODES,
        &ELEMENTS.replace("4 1 2 3 3 2 5\n", "4 1 2 3 3 1 6\n"),
    );
    let msg = build_error(
        "curve_off_edges",
        &m,
        &strip_scene("{mesh}", SUPPORTS, IFACE),
    );
    expect("curve_off_edges", &msg, &["edge", "curve", "mid"]);
}

#[test]
fn named_scene_defects_are_refused_clearly() {
    let ok = strip(NODES, ELEMENTS);
    let base = strip_scene("{mesh}", SUPPORTS, IFACE);
    let cases: [(&str, String, &[&str]); 9] = [
        (
            "zero thickness",
            base.replace("thickness = 1.0", "thickness = 0.0"),
            &["thickness"],
        ),
        (
            "negative thickness",
            base.replace("thickness = 1.0", "thickness = -1.0"),
            &["thickness"],
        ),
        (
            "zero modulus",
            base.replace("E = 1000.0", "E = 0.0"),
            &["modulus", "E ="],
        ),
        (
            "negative modulus",
            base.replace("E = 1000.0", "E = -5.0"),
            &["modulus", "E ="],
        ),
        (
            "negative G_F",
            base.replace("gf = 0.01", "gf = -0.01"),
            &["gf", "fracture energy", "G_F"],
        ),
        (
            "f_t = 0",
            base.replace("ft = 1.0", "ft = 0.0"),
            &["ft", "strength", "f_t"],
        ),
        (
            "unknown group",
            base.replace("group = \"fix_b\"", "group = \"fix_c\""),
            &["fix_c"],
        ),
        (
            "7 Gpa",
            base.replace("E = 1000.0", "E = \"7 Gpa\""),
            &["Gpa"],
        ),
        (
            "unknown key",
            base.replace("nu = 0.2", "nu = 0.2\npoisson = 0.3"),
            &["poisson"],
        ),
    ];
    for (tag, scene, words) in cases {
        let msg = build_error(&tag.replace(' ', "_"), &ok, &scene);
        expect(tag, &msg, words);
    }
    // Scene errors name the file and the line.
    let msg = build_error("line", &ok, &base.replace("E = 1000.0", "E = \"7 Gpa\""));
    assert!(msg.contains("case.toml:6:"), "{msg}");
}

#[test]
fn absurd_generator_sizes_are_refused_before_allocating() {
    let t = Instant::now();
    let s = Scene::parse(
        &SMALL_SCENE.replace("h_min = 1.0", "h_min = 1e-9"),
        "tiny.toml",
        Path::new("."),
    )
    .unwrap();
    let e = fpz::model::Model::build(&s, 1).err().expect("refused");
    assert_eq!(e.exit_code(), 2);
    assert!(e.to_string().contains("h_min"), "{e}");
    assert!(t.elapsed() < Duration::from_secs(1));
}

/// TEST GOAL: a zlib-compressed `.vtu` whose block header declares a 4 GB block for a few
/// bytes of data is refused by both VTK readers with an error naming the array (vtkio would
/// allocate the declared size first; the failed allocation aborts the process).
/// REFERENCE: the VTK XML compressed-array header [nb][nu][np][nc…]; zlib expands ≤ 1032:1.
#[test]
fn a_vtu_declaring_an_impossible_uncompressed_size_is_refused() {
    use base64::Engine;
    let b64 = base64::engine::general_purpose::STANDARD;
    let header: Vec<u8> = [2u32, u32::MAX, 24, 6, 6]
        .iter()
        .flat_map(|v| v.to_le_bytes())
        .collect();
    let payload = format!(
        "{}{}",
        b64.encode(header),
        b64.encode([0x78u8, 0x9c, 3, 0, 0, 0, 0, 1, 0, 0, 0, 0])
    );
    let text = format!(
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\" version=\"0.1\" byte_order=\"LittleEndian\" header_type=\"UInt32\" compressor=\"vtkZLibDataCompressor\">\n<UnstructuredGrid><Piece NumberOfPoints=\"1\" NumberOfCells=\"0\"><Points>\n<DataArray type=\"Float64\" Name=\"Points\" NumberOfComponents=\"3\" format=\"binary\">\n{payload}\n</DataArray>\n</Points></Piece></UnstructuredGrid></VTKFile>\n"
    );
    // As a mesh, and as a measured field (`fpz compare --measured`, `fpz dic` output).
    let p = Path::new("huge.vtu");
    for err in [
        fpz::mesh::vtk::read_bytes(p, text.as_bytes()).unwrap_err(),
        match fpz::mesh::vtk::arrays::read_arrays(p, text.as_bytes()) {
            Err(e) => e,
            Ok(_) => panic!("vtk_arrays read it"),
        },
    ] {
        let msg = err.to_string();
        assert!(
            msg.contains("huge.vtu") && msg.contains("DataArray \"Points\""),
            "{msg}"
        );
    }
}
