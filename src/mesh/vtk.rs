//! Reading meshes from VTK files (`.vtu` XML and legacy `.vtk`) with `vtkio` 0.7.0-rc2
//! (features `xml` + `flate2`).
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
//! naming the file.

use std::collections::BTreeMap;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::Path;

use vtkio::model::{Attribute, CellType, DataSet, IOBuffer, Piece, VertexNumbers, Vtk};

use crate::error::{Error, Result};
use crate::mesh::{Cell, CellKind, Mesh};

/// Cell-data array names that carry group ids, in order of preference.
pub const GROUP_ARRAYS: [&str; 4] = ["group_id", "gmsh:physical", "CellEntityIds", "physical"];

/// Reads a mesh from a `.vtu`/`.vtp` (XML) or legacy `.vtk` file; see the module docs.
pub fn read(path: &Path) -> Result<Mesh> {
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    read_bytes(path, &bytes)
}

/// As [`read`], from bytes already in memory; `path` only names the file in errors.
pub fn read_bytes(path: &Path, bytes: &[u8]) -> Result<Mesh> {
    let start = bytes
        .iter()
        .position(|b| !b.is_ascii_whitespace())
        .unwrap_or(bytes.len());
    let body = bytes[start..]
        .strip_prefix(b"\xEF\xBB\xBF")
        .unwrap_or(&bytes[start..]);
    let (vtk, names) = if body.starts_with(b"<") {
        (parse_xml(path, bytes)?, group_names_comment(bytes))
    } else if body.starts_with(b"#") {
        (parse_legacy(path, bytes)?, BTreeMap::new())
    } else {
        return Err(Error::parse(
            path,
            1,
            "neither a VTK XML file (`<VTKFile …>`) nor a legacy VTK file (`# vtk DataFile …`)",
        ));
    };
    to_mesh(path, vtk, &names)
}

/// Runs `f`, turning a panic into an error message.
fn no_panic<T>(f: impl FnOnce() -> T) -> std::result::Result<T, String> {
    catch_unwind(AssertUnwindSafe(f)).map_err(|p| {
        p.downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| p.downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "unknown panic".into())
    })
}

fn parse_xml(path: &Path, bytes: &[u8]) -> Result<Vtk> {
    let file = path.display();
    // A corrupt compressed-array header would make vtkio's allocation abort the process.
    crate::mesh::vtk_guard::check(bytes).map_err(|m| Error::input(format!("{file}: {m}")))?;
    let r = no_panic(|| -> std::result::Result<Vtk, String> {
        let xml = vtkio::xml::VTKFile::parse(bytes).map_err(|e| e.to_string())?;
        Vtk::try_from(xml).map_err(|e| e.to_string())
    });
    match r {
        Ok(Ok(vtk)) => Ok(vtk),
        Ok(Err(msg)) => Err(Error::input(format!(
            "{file}: not a readable VTK XML file: {msg}"
        ))),
        Err(msg) => Err(Error::input(format!(
            "{file}: corrupt VTK XML file (vtkio panicked: {msg})"
        ))),
    }
}

/// VTK ≥ 9 (and meshio) name data types `vtktypeint64` etc., which vtkio's legacy parser only
/// accepts after `OFFSETS`/`CONNECTIVITY`; each maps to the classic name of the same size.
const VTKTYPE_NAMES: [(&str, &str); 9] = [
    ("vtktypeint64", "long"),
    ("vtktypeuint64", "unsigned_long"),
    ("vtktypeint32", "int"),
    ("vtktypeuint32", "unsigned_int"),
    ("vtktypeint16", "short"),
    ("vtktypeint8", "char"),
    ("vtktypeuint8", "unsigned_char"),
    ("vtktypefloat32", "float"),
    ("vtktypefloat64", "double"),
];

fn parse_legacy(path: &Path, bytes: &[u8]) -> Result<Vtk> {
    // On a parse failure at a header line naming a `vtktype*` data type, rewrite that one token
    // to its classic name and try again (only that line changes, so binary data is untouched).
    let mut owned: Option<Vec<u8>> = None;
    for _attempt in 0..64 {
        let buf: &[u8] = owned.as_deref().unwrap_or(bytes);
        match parse_legacy_once(buf) {
            Ok(Ok(vtk)) => return Ok(vtk),
            Ok(Err(Some(offset))) => {
                let line_start = buf[..offset]
                    .iter()
                    .rposition(|&b| b == b'\n')
                    .map_or(0, |i| i + 1);
                let line_end = buf[offset..]
                    .iter()
                    .position(|&b| b == b'\n')
                    .map_or(buf.len(), |i| offset + i);
                let line = &buf[line_start..line_end];
                let fix = VTKTYPE_NAMES.iter().find_map(|(from, to)| {
                    line.windows(from.len())
                        .position(|w| w == from.as_bytes())
                        .map(|i| (line_start + i, from.len(), *to))
                });
                let Some((at, len, to)) = fix else {
                    let line_no = 1 + buf[..offset].iter().filter(|&&b| b == b'\n').count();
                    let shown = String::from_utf8_lossy(&line[..line.len().min(60)]).into_owned();
                    return Err(Error::parse(
                        path,
                        line_no,
                        format!("legacy VTK file does not parse here (or is truncated): `{shown}`"),
                    ));
                };
                let mut next = Vec::with_capacity(buf.len());
                next.extend_from_slice(&buf[..at]);
                next.extend_from_slice(to.as_bytes());
                next.extend_from_slice(&buf[at + len..]);
                owned = Some(next);
            }
            Ok(Err(None)) => {
                return Err(Error::input(format!(
                    "{}: legacy VTK file is truncated or does not parse",
                    path.display()
                )))
            }
            Err(msg) => {
                return Err(Error::input(format!(
                    "{}: corrupt legacy VTK file (vtkio panicked: {msg})",
                    path.display()
                )))
            }
        }
    }
    Err(Error::input(format!(
        "{}: legacy VTK file does not parse (too many unsupported data type names)",
        path.display()
    )))
}

/// One vtkio legacy parse: the data set, or the byte offset where parsing failed (if known), or
/// the message of a panic inside vtkio.
fn parse_legacy_once(
    bytes: &[u8],
) -> std::result::Result<std::result::Result<Vtk, Option<usize>>, String> {
    no_panic(|| match vtkio::parser::parse_be(bytes) {
        Ok((_, vtk)) => Ok(vtk),
        Err(e) => {
            let mut at = None;
            let _ = e.map(|inner| {
                at = Some(bytes.len().saturating_sub(inner.input.len()));
            });
            Err(at)
        }
    })
}

/// The `id → name` map of an `<!-- fpz:group_names 0=a 1=b -->` comment, if present.
fn group_names_comment(bytes: &[u8]) -> BTreeMap<i64, String> {
    const KEY: &[u8] = b"<!-- fpz:group_names";
    let mut out = BTreeMap::new();
    // The comment sits before the root element; don't scan megabytes of data for it.
    let head = &bytes[..bytes.len().min(1 << 20)];
    let Some(i) = head.windows(KEY.len()).position(|w| w == KEY) else {
        return out;
    };
    let rest = &head[i + KEY.len()..];
    let Some(j) = rest.windows(3).position(|w| w == b"-->") else {
        return out;
    };
    let Ok(list) = std::str::from_utf8(&rest[..j]) else {
        return out;
    };
    for item in list.split_whitespace() {
        if let Some((id, name)) = item.split_once('=') {
            if let (Ok(id), Some(name)) =
                (id.parse::<i64>(), crate::output::vtk::percent_decode(name))
            {
                out.insert(id, name);
            }
        }
    }
    out
}

/// Cells of one piece before conversion: VTK type and node list (already offset).
struct RawCell {
    ty: CellType,
    nodes: Vec<usize>,
}

fn to_mesh(path: &Path, vtk: Vtk, names: &BTreeMap<i64, String>) -> Result<Mesh> {
    let file = path.display().to_string();
    let mut nodes: Vec<[f64; 2]> = Vec::new();
    let mut raw: Vec<RawCell> = Vec::new();
    let mut group_vals: Vec<Option<i64>> = Vec::new();
    let mut any_group_array = false;
    // fpz's block names belong to its own `group_id` array only.
    let mut names_apply = true;

    match vtk.data {
        DataSet::UnstructuredGrid { pieces, .. } => {
            for (pi, piece) in pieces.into_iter().enumerate() {
                let p = inline_piece(&file, pi, piece)?;
                let base = nodes.len();
                read_points(&file, &p.points, &mut nodes)?;
                let n_cells = p.cells.types.len();
                let lists = cell_lists(&file, "cells", p.cells.cell_verts, n_cells)?;
                for (ty, list) in p.cells.types.into_iter().zip(lists) {
                    raw.push(RawCell {
                        ty,
                        nodes: list.into_iter().map(|n| n.saturating_add(base)).collect(),
                    });
                }
                let g = group_array(&file, &p.data.cell, n_cells)?;
                any_group_array |= g.is_some();
                names_apply &= g.as_ref().is_none_or(|(name, _)| *name == GROUP_ARRAYS[0]);
                let g = g.map(|(_, v)| v.into_iter().map(Some).collect::<Vec<_>>());
                group_vals.extend(g.unwrap_or_else(|| vec![None; n_cells]));
            }
        }
        DataSet::PolyData { pieces, .. } => {
            for (pi, piece) in pieces.into_iter().enumerate() {
                let p = inline_piece(&file, pi, piece)?;
                let base = nodes.len();
                read_points(&file, &p.points, &mut nodes)?;
                if p.strips.as_ref().is_some_and(|s| s.num_cells() > 0) {
                    return Err(Error::input(format!(
                        "{file}: triangle strips are not supported"
                    )));
                }
                // VTK orders PolyData cells as verts, lines, polys, strips.
                let mut piece_cells = Vec::new();
                for (what, topo, ty) in [
                    ("verts", p.verts, CellType::Vertex),
                    ("lines", p.lines, CellType::Line),
                    ("polys", p.polys, CellType::Polygon),
                ] {
                    let Some(topo) = topo else { continue };
                    let n = topo.num_cells();
                    for list in cell_lists(&file, what, topo, n)? {
                        let ty = match (ty, list.len()) {
                            (CellType::Polygon, 3) => CellType::Triangle,
                            (CellType::Polygon, 4) => CellType::Quad,
                            (CellType::Vertex, n) if n != 1 => CellType::PolyVertex,
                            (CellType::Line, n) if n != 2 => CellType::PolyLine,
                            (t, _) => t,
                        };
                        piece_cells.push(RawCell {
                            ty,
                            nodes: list.into_iter().map(|n| n.saturating_add(base)).collect(),
                        });
                    }
                }
                let n_cells = piece_cells.len();
                raw.extend(piece_cells);
                let g = group_array(&file, &p.data.cell, n_cells)?;
                any_group_array |= g.is_some();
                names_apply &= g.as_ref().is_none_or(|(name, _)| *name == GROUP_ARRAYS[0]);
                let g = g.map(|(_, v)| v.into_iter().map(Some).collect::<Vec<_>>());
                group_vals.extend(g.unwrap_or_else(|| vec![None; n_cells]));
            }
        }
        _ => {
            return Err(Error::input(format!(
                "{file}: only unstructured grids (and polygon PolyData) can be read as meshes"
            )))
        }
    }

    let mut mesh = Mesh {
        nodes,
        ..Mesh::default()
    };
    let n_nodes = mesh.nodes.len();
    let no_names = BTreeMap::new();
    let names = if names_apply { names } else { &no_names };
    let name_of = |v: i64| {
        names
            .get(&v)
            .cloned()
            .unwrap_or_else(|| format!("group_{v}"))
    };
    for (i, (c, g)) in raw.into_iter().zip(group_vals).enumerate() {
        if let Some(&n) = c.nodes.iter().find(|&&n| n >= n_nodes) {
            return Err(Error::input(format!(
                "{file}: cell {i} references node {n}, but the file has {n_nodes} points"
            )));
        }
        let expected = match c.ty {
            CellType::Triangle => 3,
            CellType::Quad => 4,
            CellType::Line => 2,
            CellType::Vertex => 1,
            other => {
                return Err(Error::input(format!(
                    "{file}: cell {i} has unsupported VTK cell type {} ({other:?}); \
                     fpz reads triangles (5), quads (9), lines (3) and vertices (1)",
                    other as u8
                )))
            }
        };
        if c.nodes.len() != expected {
            return Err(Error::input(format!(
                "{file}: cell {i} of VTK type {} ({:?}) has {} nodes, expected {expected}",
                c.ty as u8,
                c.ty,
                c.nodes.len()
            )));
        }
        let g = g.filter(|&v| v >= 0);
        match c.ty {
            CellType::Triangle | CellType::Quad => {
                let kind = if c.ty == CellType::Triangle {
                    CellKind::Tri3
                } else {
                    CellKind::Quad4
                };
                if let Some(v) = g {
                    mesh.groups
                        .cells
                        .entry(name_of(v))
                        .or_default()
                        .push(mesh.cells.len());
                }
                mesh.cells.push(Cell {
                    kind,
                    nodes: c.nodes,
                });
            }
            CellType::Line => {
                let name = match g {
                    Some(v) => name_of(v),
                    None if any_group_array => continue,
                    None => "lines".to_string(),
                };
                mesh.groups
                    .edges
                    .entry(name)
                    .or_default()
                    .push([c.nodes[0], c.nodes[1]]);
            }
            _ => {
                let name = match g {
                    Some(v) => name_of(v),
                    None if any_group_array => continue,
                    None => "vertices".to_string(),
                };
                mesh.groups.nodes.entry(name).or_default().push(c.nodes[0]);
            }
        }
    }
    for v in mesh.groups.nodes.values_mut() {
        v.sort_unstable();
        v.dedup();
    }
    Ok(mesh)
}

fn inline_piece<P>(file: &str, i: usize, piece: Piece<P>) -> Result<P> {
    match piece {
        Piece::Inline(p) => Ok(*p),
        _ => Err(Error::input(format!(
            "{file}: piece {i} is stored in another file (parallel VTK files are not supported)"
        ))),
    }
}

fn read_points(file: &str, points: &IOBuffer, out: &mut Vec<[f64; 2]>) -> Result<()> {
    let Some(xyz) = points.cast_into::<f64>() else {
        return Err(Error::input(format!(
            "{file}: point coordinates are not numbers ({:?})",
            points.scalar_type()
        )));
    };
    if xyz.len() % 3 != 0 {
        return Err(Error::input(format!(
            "{file}: {} point coordinates is not a multiple of 3",
            xyz.len()
        )));
    }
    let base = out.len();
    let scale = xyz
        .iter()
        .filter(|v| v.is_finite())
        .fold(1.0f64, |m, v| m.max(v.abs()));
    for (i, p) in xyz.chunks_exact(3).enumerate() {
        if !p.iter().all(|v| v.is_finite()) {
            return Err(Error::input(format!(
                "{file}: point {} has a non-finite coordinate ({}, {}, {})",
                base + i,
                p[0],
                p[1],
                p[2]
            )));
        }
        if p[2].abs() > 1e-9 * scale {
            return Err(Error::input(format!(
                "{file}: point {} has z = {} ≠ 0; fpz reads 2D meshes in the x-y plane",
                base + i,
                p[2]
            )));
        }
        out.push([p[0], p[1]]);
    }
    Ok(())
}

/// Splits vtkio's topology into one node list per cell, checking the counts (never panics).
fn cell_lists(
    file: &str,
    what: &str,
    topo: VertexNumbers,
    n_cells: usize,
) -> Result<Vec<Vec<usize>>> {
    let bad = |msg: String| Error::input(format!("{file}: {what}: {msg}"));
    let mut out = Vec::with_capacity(n_cells);
    match topo {
        VertexNumbers::Legacy {
            num_cells,
            vertices,
        } => {
            if num_cells as usize != n_cells {
                return Err(bad(format!(
                    "{num_cells} cells in the connectivity but {n_cells} cell types"
                )));
            }
            let mut i = 0usize;
            for c in 0..n_cells {
                let Some(&k) = vertices.get(i) else {
                    return Err(bad(format!("connectivity ends before cell {c}")));
                };
                let k = k as usize;
                let Some(list) = vertices.get(i + 1..i + 1 + k) else {
                    return Err(bad(format!("connectivity ends inside cell {c}")));
                };
                out.push(list.iter().map(|&n| n as usize).collect());
                i += 1 + k;
            }
            if i != vertices.len() {
                return Err(bad(format!(
                    "connectivity has {} values, the cells use {i}",
                    vertices.len()
                )));
            }
        }
        VertexNumbers::XML {
            connectivity,
            mut offsets,
        } => {
            // Legacy 5.x files carry a leading 0 in OFFSETS.
            if offsets.len() == n_cells + 1 && offsets.first() == Some(&0) {
                offsets.remove(0);
            }
            if offsets.len() != n_cells {
                return Err(bad(format!(
                    "{} offsets for {n_cells} cells",
                    offsets.len()
                )));
            }
            let mut prev = 0usize;
            for (c, &end) in offsets.iter().enumerate() {
                let end = usize::try_from(end).unwrap_or(usize::MAX);
                let Some(list) = connectivity.get(prev..end) else {
                    return Err(bad(format!(
                        "offset {end} of cell {c} is out of order or past the {} connectivity values",
                        connectivity.len()
                    )));
                };
                out.push(
                    list.iter()
                        .map(|&n| usize::try_from(n).unwrap_or(usize::MAX))
                        .collect(),
                );
                prev = end;
            }
        }
    }
    Ok(out)
}

/// The per-cell group values of the first group array present (see [`GROUP_ARRAYS`]).
fn group_array(
    file: &str,
    attrs: &[Attribute],
    n_cells: usize,
) -> Result<Option<(&'static str, Vec<i64>)>> {
    for name in GROUP_ARRAYS {
        let buf = attrs.iter().find_map(|a| match a {
            Attribute::DataArray(d) if d.name == name && d.num_comp() == 1 => Some(&d.data),
            Attribute::Field { data_array, .. } => data_array
                .iter()
                .find(|f| f.name == name && f.elem == 1)
                .map(|f| &f.data),
            _ => None,
        });
        let Some(buf) = buf else { continue };
        let Some(vals) = buf.cast_into::<f64>() else {
            continue;
        };
        if vals.iter().any(|v| !v.is_finite() || v.fract() != 0.0) {
            // Not an integer array: not a group array.
            continue;
        }
        if vals.len() != n_cells {
            return Err(Error::input(format!(
                "{file}: cell array `{name}` has {} values for {n_cells} cells",
                vals.len()
            )));
        }
        return Ok(Some((name, vals.into_iter().map(|v| v as i64).collect())));
    }
    Ok(None)
}
