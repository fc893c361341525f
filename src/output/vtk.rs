//! VTK output: `.vtu` files (VTK XML UnstructuredGrid) and ParaView `.pvd` collections.
//!
//! # The `.vtu` files
//!
//! Written by [`crate::output::vtu_xml`] as VTK XML version 1.0, `byte_order="LittleEndian"`,
//! `header_type="UInt64"`, every array `format="binary"` (inline base64) and zlib-compressed
//! (`compressor="vtkZLibDataCompressor"`, level 1, 32 KiB blocks). LZ4 is never used: meshio
//! cannot read it. Python meshio and ParaView read these files; vtkio reads them back.
//!
//! * Points: `Float64`, 3 components, z = 0.
//! * Cells: [`CellKind::Tri3`] → `VTK_TRIANGLE` (5), [`CellKind::Quad4`] → `VTK_QUAD` (9),
//!   [`CellKind::Interface4`] → `VTK_QUAD` (9) with node order `[m0, m1, p1, p0]`, so the
//!   (zero-area) quad is not self-intersecting. Reading such a file back gives a `Quad4` with
//!   those nodes: the cell kind is not recoverable from VTK.
//! * Point and cell [`Field`]s, one `DataArray` each:
//!   - [`Attribute::Scalars`]: `Float64`, 1 component.
//!   - [`Attribute::Vectors`]: `Float64`, 3 components `(x, y, 0)`, so ParaView's Glyph and
//!     Warp By Vector work on them.
//!   - [`Attribute::Tensor2`]: a symmetric 2D tensor given as `[xx, yy, xy]` is written as a
//!     9-component `Float64` tensor, row-major `[xx, xy, 0, xy, yy, 0, 0, 0, 0]`, which ParaView
//!     recognises as a tensor (components `XX, XY, XZ, YX, …`; eigen-vector filters work) and meshio
//!     reads as an `(n, 9)` array.
//!   - [`Attribute::Ints`]: `Int32`, 1 component.
//! * Always a cell array `group_id` (`Int32`): the index of the cell's block in
//!   `mesh.groups.cells`, in `BTreeMap` (i.e. sorted-name) order, or −1 if the cell is in no
//!   block. If a cell is in several blocks, the first in that order wins. [`group_ids`] returns the
//!   ids and the names.
//! * The id → name mapping: vtkio 0.7.0-rc2 cannot write `FieldData` in XML files (it drops field
//!   attributes), so the names are written as an XML comment right before the `<VTKFile>` element:
//!   `<!-- fpz:group_names 0=bulk 1=interface -->`, each name percent-encoded (`%`, space, `-`,
//!   `<`, `>`, `&`, control and non-ASCII bytes as `%XX`). ParaView and meshio ignore the comment;
//!   `crate::mesh::vtk::read` uses it to restore the block names.
//!
//! Only the cells and the cell blocks of the mesh are written; node and edge groups are not.
//!
//! # The `.pvd` files
//!
//! [`write_pvd`] writes a ParaView Collection: one `<DataSet timestep=… part="0" file=…/>` per
//! entry, in the order given.

use std::fmt::Write as _;
use std::path::Path;

use crate::error::{Error, Result};
use crate::mesh::vtk::group_names::percent_encode;
use crate::mesh::{CellKind, Mesh};
use crate::output::vtu_xml;
use crate::output::xml::escape;

/// Values of a point or cell field; one entry per node or cell.
#[derive(Clone, Debug, PartialEq)]
pub enum Attribute {
    /// One value per entry (`Float64`).
    Scalars(Vec<f64>),
    /// A 2D vector per entry, written as a 3-component vector with z = 0.
    Vectors(Vec<[f64; 2]>),
    /// A symmetric 2D tensor `[xx, yy, xy]` per entry, written as a 9-component 3×3 tensor
    /// `[xx, xy, 0, xy, yy, 0, 0, 0, 0]`.
    Tensor2(Vec<[f64; 3]>),
    /// One integer per entry (`Int32`).
    Ints(Vec<i32>),
}

impl Attribute {
    /// Number of entries (nodes or cells) this attribute covers.
    pub fn len(&self) -> usize {
        match self {
            Attribute::Scalars(v) => v.len(),
            Attribute::Vectors(v) => v.len(),
            Attribute::Tensor2(v) => v.len(),
            Attribute::Ints(v) => v.len(),
        }
    }
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// A named point or cell field.
#[derive(Clone, Debug, PartialEq)]
pub struct Field {
    pub name: String,
    pub data: Attribute,
}

impl Field {
    pub fn new(name: impl Into<String>, data: Attribute) -> Self {
        Field {
            name: name.into(),
            data,
        }
    }
}

/// Name of the always-written integer cell array holding each cell's block index.
pub const GROUP_ID: &str = "group_id";

/// The prefix of the XML comment that carries the `group_id` → block name mapping.
pub const GROUP_NAMES_COMMENT: &str = "fpz:group_names";

/// The `group_id` of each cell (index of its block in `mesh.groups.cells` in `BTreeMap` order, −1
/// if in none; the first block wins for a cell in several) and the block names, indexed by id.
pub fn group_ids(mesh: &Mesh) -> (Vec<i32>, Vec<String>) {
    let mut ids = vec![-1i32; mesh.cells.len()];
    let mut names = Vec::with_capacity(mesh.groups.cells.len());
    for (g, (name, cells)) in mesh.groups.cells.iter().enumerate() {
        names.push(name.clone());
        for &c in cells {
            if let Some(id) = ids.get_mut(c) {
                if *id < 0 {
                    *id = g as i32;
                }
            }
        }
    }
    (ids, names)
}

/// Writes `mesh` with its point and cell fields to `path` as a zlib-compressed binary `.vtu`,
/// atomically. Fails with `Error::Input` (and writes nothing) if a field's length differs from
/// the node / cell count, a name is empty or repeated, a cell field is named `group_id`, or a
/// cell references a node that does not exist.
pub fn write_vtu(
    path: &Path,
    mesh: &Mesh,
    point_data: &[Field],
    cell_data: &[Field],
) -> Result<()> {
    let bytes = vtu_bytes(path, mesh, point_data, cell_data)?;
    crate::atomic_file::write_replace(path, &bytes)
}

/// The bytes of the `.vtu` file [`write_vtu`] writes (`path` only names the file in errors).
pub fn vtu_bytes(
    path: &Path,
    mesh: &Mesh,
    point_data: &[Field],
    cell_data: &[Field],
) -> Result<Vec<u8>> {
    let file = path.display();
    let n_nodes = mesh.nodes.len();
    let n_cells = mesh.cells.len();
    check_fields(path, "point", point_data, n_nodes)?;
    check_fields(path, "cell", cell_data, n_cells)?;
    if let Some(f) = cell_data.iter().find(|f| f.name == GROUP_ID) {
        return Err(Error::input(format!(
            "{file}: cell field name `{}` is reserved (fpz writes the block ids under it)",
            f.name
        )));
    }
    if n_nodes > u32::MAX as usize || n_cells > i32::MAX as usize {
        return Err(Error::input(format!(
            "{file}: mesh too large for VTK output"
        )));
    }

    // Points, z = 0.
    let mut points = Vec::with_capacity(3 * n_nodes);
    for p in &mesh.nodes {
        points.extend_from_slice(&[p[0], p[1], 0.0]);
    }

    // Cells.
    let mut connectivity: Vec<i64> = Vec::with_capacity(4 * n_cells);
    let mut offsets: Vec<i64> = Vec::with_capacity(n_cells);
    let mut types = Vec::with_capacity(n_cells);
    for (i, cell) in mesh.cells.iter().enumerate() {
        let k = cell.kind.node_count();
        if cell.nodes.len() != k {
            return Err(Error::input(format!(
                "{file}: cell {i} ({}) has {} nodes, expected {k}",
                cell.kind.name(),
                cell.nodes.len()
            )));
        }
        if let Some(&n) = cell.nodes.iter().find(|&&n| n >= n_nodes) {
            return Err(Error::input(format!(
                "{file}: cell {i} references node {n}, but the mesh has {n_nodes} nodes"
            )));
        }
        let order: &[usize] = match cell.kind {
            CellKind::Tri3 => &[0, 1, 2],
            CellKind::Quad4 => &[0, 1, 2, 3],
            // [m0, m1, p0, p1] → [m0, m1, p1, p0]
            CellKind::Interface4 => &[0, 1, 3, 2],
        };
        connectivity.extend(order.iter().map(|&j| cell.nodes[j] as i64));
        offsets.push(connectivity.len() as i64);
        // VTK_TRIANGLE = 5, VTK_QUAD = 9
        types.push(match cell.kind {
            CellKind::Tri3 => 5u8,
            CellKind::Quad4 | CellKind::Interface4 => 9u8,
        });
    }

    let (gids, gnames) = group_ids(mesh);

    let point_arrays: Vec<vtu_xml::Array> = point_data.iter().map(to_array).collect();
    let mut cell_arrays = vec![vtu_xml::Array {
        name: GROUP_ID,
        vtk_type: "Int32",
        components: 1,
        bytes: vtu_xml::i32_bytes(&gids),
    }];
    cell_arrays.extend(cell_data.iter().map(to_array));
    let body = vtu_xml::unstructured_grid(
        n_nodes,
        n_cells,
        &points,
        &connectivity,
        &offsets,
        &types,
        &point_arrays,
        &cell_arrays,
        ZLIB_LEVEL,
    );
    let mut out = String::with_capacity(64 + 16 * gnames.len());
    out.push_str("<?xml version=\"1.0\"?>\n<!-- ");
    out.push_str(GROUP_NAMES_COMMENT);
    for (i, name) in gnames.iter().enumerate() {
        let _ = write!(out, " {i}={}", percent_encode(name));
    }
    out.push_str(" -->\n");
    let mut bytes = out.into_bytes();
    bytes.extend_from_slice(body.as_bytes());
    Ok(bytes)
}

fn check_fields(path: &Path, what: &str, fields: &[Field], n: usize) -> Result<()> {
    let file = path.display();
    let entity = if what == "point" { "nodes" } else { "cells" };
    for (i, f) in fields.iter().enumerate() {
        if f.name.is_empty() {
            return Err(Error::input(format!(
                "{file}: {what} field {i} has an empty name"
            )));
        }
        if fields[..i].iter().any(|g| g.name == f.name) {
            return Err(Error::input(format!(
                "{file}: {what} field `{}` given twice",
                f.name
            )));
        }
        if f.data.len() != n {
            return Err(Error::input(format!(
                "{file}: {what} field `{}` has {} values, but the mesh has {n} {entity}",
                f.name,
                f.data.len()
            )));
        }
    }
    Ok(())
}

/// zlib level of the written arrays: 1 is several times faster than 6 for ~10 % larger files.
const ZLIB_LEVEL: u32 = 1;

fn to_array(f: &Field) -> vtu_xml::Array<'_> {
    let (vtk_type, components, bytes) = match &f.data {
        Attribute::Scalars(v) => ("Float64", 1, vtu_xml::f64_bytes(v)),
        Attribute::Vectors(v) => {
            let xyz: Vec<f64> = v.iter().flat_map(|a| [a[0], a[1], 0.0]).collect();
            ("Float64", 3, vtu_xml::f64_bytes(&xyz))
        }
        Attribute::Tensor2(v) => {
            let t: Vec<f64> = v
                .iter()
                .flat_map(|&[xx, yy, xy]| [xx, xy, 0.0, xy, yy, 0.0, 0.0, 0.0, 0.0])
                .collect();
            ("Float64", 9, vtu_xml::f64_bytes(&t))
        }
        Attribute::Ints(v) => ("Int32", 1, vtu_xml::i32_bytes(v)),
    };
    vtu_xml::Array {
        name: &f.name,
        vtk_type,
        components,
        bytes,
    }
}

/// Writes a ParaView Collection (`.pvd`) listing `entries` as `(timestep, relative .vtu path)`,
/// atomically. Fails with `Error::Input` on a non-finite timestep.
pub fn write_pvd(path: &Path, entries: &[(f64, String)]) -> Result<()> {
    let mut s = String::from(
        "<?xml version=\"1.0\"?>\n\
         <VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n  <Collection>\n",
    );
    for (t, file) in entries {
        if !t.is_finite() {
            return Err(Error::input(format!(
                "{}: timestep {t} of `{file}` is not finite",
                path.display()
            )));
        }
        let _ = writeln!(
            s,
            "    <DataSet timestep=\"{}\" group=\"\" part=\"0\" file=\"{}\"/>",
            fmt_f64(*t),
            escape(file)
        );
    }
    s.push_str("  </Collection>\n</VTKFile>\n");
    crate::atomic_file::write_replace(path, s.as_bytes())
}

/// Shortest round-trip decimal form (`1`, `0.25`, `1e-7`).
fn fmt_f64(x: f64) -> String {
    format!("{x:?}").trim_end_matches(".0").to_string()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::{Cell, Groups};

    fn two_cells() -> Mesh {
        let mut groups = Groups::default();
        groups.cells.insert("b".into(), vec![1]);
        groups.cells.insert("a".into(), vec![0, 1]);
        Mesh {
            nodes: vec![[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]],
            cells: vec![
                Cell {
                    kind: CellKind::Tri3,
                    nodes: vec![0, 1, 2],
                },
                Cell {
                    kind: CellKind::Quad4,
                    nodes: vec![0, 1, 2, 3],
                },
            ],
            groups,
        }
    }

    #[test]
    fn group_ids_follow_btreemap_order_first_wins() {
        let (ids, names) = group_ids(&two_cells());
        assert_eq!(names, vec!["a".to_string(), "b".to_string()]);
        assert_eq!(ids, vec![0, 0]);
        let mut m = two_cells();
        m.groups.cells.clear();
        m.groups.cells.insert("z".into(), vec![1]);
        assert_eq!(group_ids(&m).0, vec![-1, 0]);
    }

    #[test]
    fn bytes_are_zlib_binary_with_names_comment() {
        let m = two_cells();
        let b = vtu_bytes(Path::new("t.vtu"), &m, &[], &[]).unwrap();
        let s = String::from_utf8(b).unwrap();
        assert!(s.contains("compressor=\"vtkZLibDataCompressor\""), "{s}");
        assert!(s.contains("format=\"binary\""));
        assert!(s.contains("<!-- fpz:group_names 0=a 1=b -->"));
        assert!(!s.contains("LZ4"));
    }

    #[test]
    fn block_multiple_is_still_compressed() {
        // 4096 cell scalars = 32768 bytes exactly: a smaller block keeps the last one partial.
        let m = two_cells();
        let mut big = m.clone();
        big.cells = (0..4096).map(|_| m.cells[0].clone()).collect();
        big.groups.cells.clear();
        let f = Field::new("s", Attribute::Scalars(vec![1.0; 4096]));
        let s = String::from_utf8(vtu_bytes(Path::new("t.vtu"), &big, &[], &[f]).unwrap()).unwrap();
        assert!(s.contains("compressor=\"vtkZLibDataCompressor\""));
    }

    #[test]
    fn reserved_and_duplicate_names_rejected() {
        let m = two_cells();
        let g = Field::new(GROUP_ID, Attribute::Ints(vec![0, 0]));
        assert!(matches!(
            vtu_bytes(Path::new("t.vtu"), &m, &[], &[g]),
            Err(Error::Input(_))
        ));
        let a = Field::new("a", Attribute::Scalars(vec![0.0; 4]));
        assert!(vtu_bytes(Path::new("t.vtu"), &m, &[a.clone(), a], &[]).is_err());
        let e = Field::new("", Attribute::Scalars(vec![0.0; 4]));
        assert!(vtu_bytes(Path::new("t.vtu"), &m, &[e], &[]).is_err());
    }

    #[test]
    fn pvd_format() {
        assert_eq!(fmt_f64(1.0), "1");
        assert_eq!(fmt_f64(0.25), "0.25");
        assert_eq!(escape("a&\"b"), "a&amp;&quot;b");
    }
}
