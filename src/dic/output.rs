//! Writing DIC results: the grid field as CSV and as a `.vtu` point field, the crack-line
//! opening profile as CSV. Every file is written atomically.
//!
//! CSV columns of the field: `x, y, u, v` (px, image convention: origin at the centre of the
//! top-left pixel, x right, y down; Lagrangian u at the reference point (x, y)); with a
//! [`Calibration`] also `x_mm, y_mm, u_mm, v_mm` (model frame: x right, y **up**); then the
//! affine terms `dudx, dudy, dvdx, dvdy` (with the quadratic shape function also the second
//! derivatives `d2udx2, d2udxdy, d2udy2, d2vdx2, d2vdxdy, d2vdy2`), `std` (px: the predicted
//! standard deviation of the displacement, image noise estimated from the match; with a
//! [`Calibration`] also `std_mm`), `zncc`, `iterations` and `status` (`ok`,
//! `low_texture`, `low_correlation`, `not_converged`, `out_of_image`, `outlier`, `unreached`,
//! `masked`). Displacements of points that are not `ok` are written as `nan`.

use std::fmt::Write as _;
use std::path::Path;

use crate::atomic_file::write_atomic;
use crate::dic::crack_line::Station;
use crate::dic::propagate::DicField;
use crate::dic::shape_function::ShapeFunction;
use crate::error::Result;
use crate::mesh::{Cell, CellKind, Mesh};
use crate::output::vtk::{write_vtu, Attribute, Field};

/// Pixel → model millimetres: `x_mm = ox + M x`, `y_mm = oy − M y` (model y up), so
/// `u_mm = M u`, `v_mm = −M v`. `origin_mm` is the model position of the centre of pixel (0, 0).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Calibration {
    pub mm_per_px: f64,
    pub origin_mm: [f64; 2],
}

impl Calibration {
    pub fn point(&self, x: f64, y: f64) -> [f64; 2] {
        [
            self.origin_mm[0] + self.mm_per_px * x,
            self.origin_mm[1] - self.mm_per_px * y,
        ]
    }
    pub fn vector(&self, u: f64, v: f64) -> [f64; 2] {
        [self.mm_per_px * u, -self.mm_per_px * v]
    }
}

/// The CSV text of a field.
pub fn field_csv(field: &DicField, cal: Option<&Calibration>) -> String {
    let mut s = String::from("x,y,u,v,");
    if cal.is_some() {
        s.push_str("x_mm,y_mm,u_mm,v_mm,");
    }
    let quadratic = field.shape == ShapeFunction::Quadratic;
    s.push_str("dudx,dudy,dvdx,dvdy,");
    if quadratic {
        s.push_str("d2udx2,d2udxdy,d2udy2,d2vdx2,d2vdxdy,d2vdy2,");
    }
    s.push_str("std,");
    if cal.is_some() {
        s.push_str("std_mm,");
    }
    s.push_str("zncc,iterations,status\n");
    for p in &field.points {
        let _ = write!(s, "{},{},{},{},", p.x, p.y, p.p[0], p.p[3]);
        if let Some(c) = cal {
            let x = c.point(p.x, p.y);
            let u = c.vector(p.p[0], p.p[3]);
            let _ = write!(s, "{},{},{},{},", x[0], x[1], u[0], u[1]);
        }
        let _ = write!(s, "{},{},{},{},", p.p[1], p.p[2], p.p[4], p.p[5]);
        if quadratic {
            for v in &p.p[6..] {
                let _ = write!(s, "{v},");
            }
        }
        let _ = write!(s, "{},", p.std);
        if let Some(c) = cal {
            let _ = write!(s, "{},", c.mm_per_px * p.std);
        }
        let _ = writeln!(s, "{},{},{}", p.zncc, p.iterations, p.status.name());
    }
    s.replace("NaN", "nan")
}

/// Writes the field as CSV.
pub fn write_field_csv(path: &Path, field: &DicField, cal: Option<&Calibration>) -> Result<()> {
    write_atomic(path, field_csv(field, cal).as_bytes())
}

/// Writes the field as a `.vtu`: the grid points as nodes (in mm with a calibration, else px),
/// the grid squares as quads, point data `displacement` (vector, mm or px, NaN where not ok),
/// `zncc` and `status` (the [`crate::dic::quality::Status`] code).
pub fn write_field_vtu(path: &Path, field: &DicField, cal: Option<&Calibration>) -> Result<()> {
    let nodes: Vec<[f64; 2]> = field
        .points
        .iter()
        .map(|p| cal.map_or([p.x, p.y], |c| c.point(p.x, p.y)))
        .collect();
    let mut cells = Vec::new();
    for j in 0..field.ny.saturating_sub(1) {
        for i in 0..field.nx.saturating_sub(1) {
            let k = j * field.nx + i;
            cells.push(Cell {
                kind: CellKind::Quad4,
                nodes: vec![k, k + 1, k + 1 + field.nx, k + field.nx],
            });
        }
    }
    let mesh = Mesh {
        nodes,
        cells,
        groups: Default::default(),
    };
    let disp: Vec<[f64; 2]> = field
        .points
        .iter()
        .map(|p| cal.map_or([p.p[0], p.p[3]], |c| c.vector(p.p[0], p.p[3])))
        .collect();
    let point_data = [
        Field::new("displacement", Attribute::Vectors(disp)),
        Field::new(
            "zncc",
            Attribute::Scalars(field.points.iter().map(|p| p.zncc).collect()),
        ),
        Field::new(
            "status",
            Attribute::Ints(field.points.iter().map(|p| p.status as i32).collect()),
        ),
    ];
    write_vtu(path, &mesh, &point_data, &[])
}

/// Writes the opening profile: `s, x, y, opening, sliding, u_plus, v_plus, u_minus, v_minus,
/// noise_gain, zncc, status` (px; `noise_gain` × image noise std = predicted std of the opening),
/// plus `x_mm, y_mm, opening_mm, sliding_mm` with a calibration.
pub fn write_profile_csv(path: &Path, st: &[Station], cal: Option<&Calibration>) -> Result<()> {
    let mut s =
        String::from("s,x,y,opening,sliding,u_plus,v_plus,u_minus,v_minus,noise_gain,zncc,status");
    s.push_str(if cal.is_some() {
        ",x_mm,y_mm,opening_mm,sliding_mm\n"
    } else {
        "\n"
    });
    for p in st {
        let _ = write!(
            s,
            "{},{},{},{},{},{},{},{},{},{},{},{}",
            p.s,
            p.x,
            p.y,
            p.opening,
            p.sliding,
            p.u_plus[0],
            p.u_plus[1],
            p.u_minus[0],
            p.u_minus[1],
            p.noise_gain,
            p.zncc,
            p.status.name()
        );
        if let Some(c) = cal {
            let x = c.point(p.x, p.y);
            let _ = write!(
                s,
                ",{},{},{},{}",
                x[0],
                x[1],
                c.mm_per_px * p.opening,
                c.mm_per_px * p.sliding
            );
        }
        s.push('\n');
    }
    write_atomic(path, s.replace("NaN", "nan").as_bytes())
}
