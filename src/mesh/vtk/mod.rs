//! Reading VTK files (`.vtu`/`.vtp` XML and legacy `.vtk`) with `vtkio` 0.7.0-rc2 (features
//! `xml` + `flate2`): one reader ([`file`]: format, size guard (`guard.rs`), panic guard) whose
//! result becomes a [`Mesh`] ([`to_mesh`], via [`read`]) or the points and named data arrays
//! ([`arrays`]: a run's step fields, measured VTK point data).
//!
//! # What reads (measured, vtkio =0.7.0-rc2 with features xml + flate2)
//!
//! Measured on hand-built files in `tests/vtk_io.rs` and, once by hand, on files written by
//! VTK 9.7.2 (`vtkXMLUnstructuredGridWriter`, `vtkUnstructuredGridWriter`, i.e. ParaView's
//! writers) and by meshio 5.3.5.
//!
//! | flavour | reads? |
//! | --- | --- |
//! | XML `.vtu`, `format="ascii"` | yes |
//! | XML `.vtu`, `format="binary"` (inline base64), uncompressed, `header_type` UInt32 or UInt64 | yes |
//! | XML `.vtu`, inline base64, `vtkZLibDataCompressor` (fpz's output, meshio's default, VTK "Binary" + zlib) | yes |
//! | XML `.vtu`, `format="appended"`, `encoding="base64"` (uncompressed or zlib) | yes |
//! | XML `.vtu`, `format="appended"`, `encoding="raw"` (ParaView's default "Appended" save) | **no**: vtkio compiles raw appended data only behind a `binary` feature it does not declare; rejected with an error (`unknown variant raw`) |
//! | XML `.vtu`, `vtkLZ4DataCompressor` or `vtkLZMADataCompressor` | **no**: the lz4/xz2 features are not enabled; rejected with an error (`MissingCompressionLibrary`) |
//! | XML `.vtp` PolyData (verts, lines, polys) | yes (not measured on real files) |
//! | XML `.pvtu` (parallel pieces) | no |
//! | legacy `.vtk` ASCII, `UNSTRUCTURED_GRID` or `POLYDATA`, versions 2.0–4.2 (`CELLS n size`) and 5.1 (`OFFSETS`/`CONNECTIVITY`) | yes |
//! | legacy `.vtk` BINARY (big-endian, as the format prescribes), 4.2 and 5.1 | yes |
//! | legacy 5.1 data arrays typed `vtktypeint64` etc. (meshio writes `gmsh:physical` so) | yes: vtkio's parser knows these names only after `OFFSETS`/`CONNECTIVITY`, so `read` renames the token in the failing header line to the classic name of the same size (`long`, `int`, `double`, …) and parses again |
//! | legacy BINARY little-endian | no (not a standard flavour) |
//!
//! The format is chosen by content, not by extension: a file whose first non-blank byte is `<`
//! is XML, one starting with `# vtk DataFile` is legacy.
//!
//! # What comes out
//!
//! * Nodes: x and y of each point. A point with a non-finite coordinate, or with a z that is not
//!   (close to) zero, is an error.
//! * Cells: `VTK_TRIANGLE` (5) → [`CellKind::Tri3`], `VTK_QUAD` (9) → [`CellKind::Quad4`]
//!   (fpz's own interface cells, written as quads `[m0, m1, p1, p0]`, come back as `Quad4`; the
//!   kind is not recoverable), `VTK_LINE` (3) → an edge, `VTK_VERTEX` (1) → a node (edges and
//!   nodes exist in a [`Mesh`] only as groups, see below). Any other type is an error naming the
//!   file, the cell index and the type. (A type code vtkio does not know at all, e.g. 70, is
//!   rejected by vtkio itself, without the cell index.) In PolyData, polygons of 3 and 4 vertices
//!   are triangles and quads, 2-vertex lines are edges, single vertices are nodes; strips are an
//!   error.
//! * Groups: the first integer-valued cell array named `group_id`, `gmsh:physical`,
//!   `CellEntityIds` or `physical` (in that order) gives each cell a value `v`. 2D cells go to
//!   `groups.cells[name(v)]`, lines to `groups.edges[name(v)]`, vertices to
//!   `groups.nodes[name(v)]`, where `name(v)` is the block name fpz wrote in its
//!   `<!-- fpz:group_names … -->` comment (see `crate::output::vtk`) or else `group_<v>`. Cells
//!   with a negative value belong to no group. Without such an array, 2D cells are in no group,
//!   all lines form `groups.edges["lines"]` and all vertices `groups.nodes["vertices"]`.
//!
//! Errors never panic (a panic inside vtkio on a corrupt file is caught and reported as an
//! error, though the panic message still reaches stderr). A file that does not parse is an
//! `Error::Parse` with the line when vtkio tells where (legacy), otherwise an `Error::Input`
//! naming the file. The same reader and messages serve meshes, step fields and measured data.

use std::path::Path;

use crate::error::{Error, Result};
use crate::mesh::Mesh;

pub mod arrays;
pub mod file;
pub mod group_names;
mod guard;
pub mod to_mesh;

use file::VtkFile;

/// Reads a mesh from a `.vtu`/`.vtp` (XML) or legacy `.vtk` file; see the module docs.
pub fn read(path: &Path) -> Result<Mesh> {
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    read_bytes(path, &bytes)
}

/// As [`read`], from bytes already in memory; `path` only names the file in errors.
pub fn read_bytes(path: &Path, bytes: &[u8]) -> Result<Mesh> {
    to_mesh::to_mesh(path, &VtkFile::parse(path, bytes)?)
}
