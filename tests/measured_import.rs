//! TEST GOAL: measured-data import reads every supported format (CSV with header and units,
//! DICe-style CSV in pixels, headerless plain table, VTU point data, two-state pairs) into the
//! model frame, and rejects malformed files with messages naming the file, line and column.
//!
//! SETUP: small hand-written files in tests/data/measured/ (values chosen by hand) and a VTU
//! written with fpz's own writer; import options for pixels (0.03 mm/px), origin offsets and a
//! flipped y axis.
//!
//! REFERENCES: the values written in the files; the frame mapping x_m = s (x − X0),
//! y_m = ±s (y − Y0), u_m = s u, v_m = ±s v (s mm per unit).

use std::path::{Path, PathBuf};

use fpz::results::measured::columns::Unit;
use fpz::results::measured::{load, read_raw, to_model_frame, ImportOptions};

mod common;
use common::scratch::scratch_dir;

fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/measured")
        .join(name)
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-12 * (1.0 + b.abs())
}

#[test]
fn csv_with_header_and_units() {
    let r = read_raw(&data("header_mm.csv")).unwrap();
    assert_eq!(r.xy.len(), 3);
    assert_eq!(r.coord_unit, Some(Unit::Mm));
    assert_eq!(r.xy[1], [1.5, 3.9]);
    assert_eq!(r.uv[2], [0.003, -0.003]);
    assert_eq!(r.strain.as_ref().unwrap()[1], [1.5e-4, 2e-4, -3e-5]);
    assert_eq!(r.line, vec![3, 4, 5]);
}

#[test]
fn dice_table_in_pixels_maps_to_the_model_frame() {
    let p = data("dice_px.txt");
    let raw = read_raw(&p).unwrap();
    assert_eq!(raw.uv[1], [0.6, -1.1]);
    // Pixels without a pixel size: rejected.
    let e = to_model_frame(
        &p,
        &raw,
        &ImportOptions {
            unit: Unit::Px,
            ..Default::default()
        },
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("--px-size"), "{e}");
    let o = ImportOptions {
        px_size: Some(0.03),
        origin: [100.0, 300.0],
        flip_y: true,
        unit: Unit::Px,
    };
    let m = to_model_frame(&p, &raw, &o).unwrap();
    assert!(
        close(m.xy[1][0], 0.3) && close(m.xy[1][1], 3.0),
        "{:?}",
        m.xy[1]
    );
    assert!(
        close(m.uv[1][0], 0.018) && close(m.uv[1][1], 0.033),
        "{:?}",
        m.uv[1]
    );
}

#[test]
fn plain_table_without_header() {
    let r = read_raw(&data("plain.txt")).unwrap();
    assert_eq!(r.xy, vec![[-2.0, 5.0], [2.0, 5.0]]);
    assert_eq!(r.uv[1], [3.0e-3, -2.5e-3]);
    assert!(r.strain.is_some());
    assert_eq!(r.coord_unit, None);
}

#[test]
fn two_states_form_the_increment() {
    let dir = scratch_dir("two_states");
    let a = dir.join("a.csv");
    let b = dir.join("b.csv");
    std::fs::write(&a, "x,y,u,v\n0,4,0.001,0.002\n1,4,0.002,0.003\n").unwrap();
    std::fs::write(&b, "x,y,u,v\n0,4,0.004,0.001\n1,4,0.007,0.004\n").unwrap();
    let f = load(
        &format!("DIC={},{}", a.display(), b.display()),
        &ImportOptions::default(),
    )
    .unwrap();
    assert_eq!(f.label, "DIC");
    assert!(close(f.du[0][0], 0.003) && close(f.du[0][1], -0.001));
    assert!(close(f.du[1][0], 0.005) && close(f.du[1][1], 0.001));
    assert_eq!(f.total_b.as_ref().unwrap()[1], [0.007, 0.004]);
    // Different points in two states of as many rows: rejected naming the line.
    std::fs::write(&b, "x,y,u,v\n0,4,0.004,0.001\n1.5,4,0.007,0.004\n").unwrap();
    let e = load(
        &format!("{},{}", a.display(), b.display()),
        &ImportOptions::default(),
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("b.csv:3:"), "{e}");
    // A `std` column (fpz dic's, in px beside std_mm): the increment's std is √(s_A² + s_B²).
    std::fs::write(&a, "x,y,u,v,std,std_mm\n0,4,0.001,0.002,0.01,3e-4\n").unwrap();
    std::fs::write(&b, "x,y,u,v,std,std_mm\n0,4,0.004,0.001,0.01,4e-4\n").unwrap();
    let f = load(
        &format!("{},{}", a.display(), b.display()),
        &ImportOptions::default(),
    )
    .unwrap();
    assert!(close(f.std.as_ref().unwrap()[0], 5e-4), "{:?}", f.std);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn vtu_point_data() {
    use fpz::mesh::{Cell, CellKind, Mesh};
    use fpz::output::vtk::{write_vtu, Attribute, Field};
    let dir = scratch_dir("vtu");
    let mesh = Mesh {
        nodes: vec![[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]],
        cells: vec![Cell {
            kind: CellKind::Tri3,
            nodes: vec![0, 1, 2],
        }],
        ..Default::default()
    };
    let p = dir.join("bpm.vtu");
    let u = Field::new(
        "U",
        Attribute::Vectors(vec![[1e-3, 2e-3], [3e-3, 4e-3], [5e-3, 6e-3]]),
    );
    write_vtu(&p, &mesh, &[u], &[]).unwrap();
    let r = read_raw(&p).unwrap();
    assert_eq!(r.xy[2], [1.0, 1.0]);
    assert_eq!(r.uv[1], [3e-3, 4e-3]);
    // A VTU without a displacement array is rejected naming what it has.
    let q = dir.join("none.vtu");
    let s = Field::new("temperature", Attribute::Scalars(vec![1.0; 3]));
    write_vtu(&q, &mesh, &[s], &[]).unwrap();
    let e = read_raw(&q).unwrap_err().to_string();
    assert!(
        e.contains("displacement") && e.contains("temperature"),
        "{e}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn malformed_files_are_rejected_with_line_and_column() {
    let cases: [(&str, &[&str]); 5] = [
        ("bad_missing_v.csv", &["bad_missing_v.csv:1:", "`v`"]),
        ("bad_nan.csv", &["bad_nan.csv:3:", "column 3", "not finite"]),
        (
            "bad_text.csv",
            &["bad_text.csv:3:", "column 4", "`abc` is not a number"],
        ),
        (
            "bad_units.csv",
            &["bad_units.csv:1:", "column 1", "unknown unit `in`"],
        ),
        (
            "bad_short.txt",
            &["bad_short.txt:2:", "column 4", "missing"],
        ),
    ];
    for (file, needles) in cases {
        let e = read_raw(&data(file)).unwrap_err();
        assert_eq!(e.exit_code(), 2);
        let msg = e.to_string();
        for n in needles {
            assert!(msg.contains(n), "{file}: `{msg}` lacks `{n}`");
        }
    }
    let e = read_raw(&data("no_such_file.csv")).unwrap_err();
    assert!(e.to_string().contains("no_such_file.csv"));
}
