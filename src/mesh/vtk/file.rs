//! The one VTK reader: a file's bytes → [`VtkFile`], its pieces with points, cell topology and
//! the point and cell data attributes. Meshes ([`super::read`]), a run's step fields and
//! measured VTK point data ([`super::arrays`]) are all read through [`VtkFile::parse`].
//!
//! The format is chosen by content (first non-blank byte after an optional UTF-8 BOM: `<` XML,
//! `#` legacy). An XML file passes the size checks of `guard.rs` before vtkio sees it (a
//! corrupt compressed-array header would abort the process in vtkio's allocation). Every vtkio
//! call runs under [`no_panic`], which turns a panic into an error. A legacy file whose parse
//! fails at a header naming a `vtktype*` data type is retried with that token renamed to the
//! classic name of the same size (see the module docs of [`super`]).

use std::collections::BTreeMap;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::Path;

use vtkio::model::{Attribute, Cells, DataSet, IOBuffer, Piece as VtkPiece, VertexNumbers, Vtk};

use crate::error::{Error, Result};

/// A parsed VTK file: its pieces in order, and the group names of fpz's
/// `<!-- fpz:group_names … -->` comment (XML files written by fpz; empty otherwise).
pub struct VtkFile {
    pub pieces: Vec<Piece>,
    pub group_names: BTreeMap<i64, String>,
}

/// One piece: points (x, y, z), cells, and the data attributes as vtkio gives them.
pub struct Piece {
    pub points: Vec<[f64; 3]>,
    pub topology: Topology,
    pub point_data: Vec<Attribute>,
    pub cell_data: Vec<Attribute>,
}

/// The cells of a piece.
pub enum Topology {
    /// An UnstructuredGrid piece: a type per cell and the node lists.
    Unstructured(Cells),
    /// A PolyData piece: vertices, lines, polygons and strips, in VTK's cell order.
    Poly {
        verts: Option<VertexNumbers>,
        lines: Option<VertexNumbers>,
        polys: Option<VertexNumbers>,
        strips: Option<VertexNumbers>,
    },
}

impl Topology {
    /// The number of cells (PolyData: of every kind, strips included).
    pub fn cell_count(&self) -> usize {
        match self {
            Topology::Unstructured(c) => c.types.len(),
            Topology::Poly {
                verts,
                lines,
                polys,
                strips,
            } => [verts, lines, polys, strips]
                .iter()
                .map(|t| t.as_ref().map_or(0, VertexNumbers::num_cells))
                .sum(),
        }
    }
}

impl VtkFile {
    /// Parses a `.vtu`/`.vtp` (XML) or legacy `.vtk` file; `path` only names the file in errors.
    pub fn parse(path: &Path, bytes: &[u8]) -> Result<VtkFile> {
        let start = bytes
            .iter()
            .position(|b| !b.is_ascii_whitespace())
            .unwrap_or(bytes.len());
        let body = bytes[start..]
            .strip_prefix(b"\xEF\xBB\xBF")
            .unwrap_or(&bytes[start..]);
        let (vtk, group_names) = if body.starts_with(b"<") {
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
        Ok(VtkFile {
            pieces: pieces(path, vtk)?,
            group_names,
        })
    }
}

/// The pieces of an UnstructuredGrid or PolyData data set, points converted to f64 triples.
fn pieces(path: &Path, vtk: Vtk) -> Result<Vec<Piece>> {
    let file = path.display().to_string();
    let mut out = Vec::new();
    match vtk.data {
        DataSet::UnstructuredGrid { pieces, .. } => {
            for (i, piece) in pieces.into_iter().enumerate() {
                let p = inline_piece(&file, i, piece)?;
                out.push(Piece {
                    points: points(&file, &p.points)?,
                    topology: Topology::Unstructured(p.cells),
                    point_data: p.data.point,
                    cell_data: p.data.cell,
                });
            }
        }
        DataSet::PolyData { pieces, .. } => {
            for (i, piece) in pieces.into_iter().enumerate() {
                let p = inline_piece(&file, i, piece)?;
                out.push(Piece {
                    points: points(&file, &p.points)?,
                    topology: Topology::Poly {
                        verts: p.verts,
                        lines: p.lines,
                        polys: p.polys,
                        strips: p.strips,
                    },
                    point_data: p.data.point,
                    cell_data: p.data.cell,
                });
            }
        }
        _ => {
            return Err(Error::input(format!(
                "{file}: only unstructured grids (and polygon PolyData) can be read as meshes"
            )))
        }
    }
    Ok(out)
}

fn inline_piece<P>(file: &str, i: usize, piece: VtkPiece<P>) -> Result<P> {
    match piece {
        VtkPiece::Inline(p) => Ok(*p),
        _ => Err(Error::input(format!(
            "{file}: piece {i} is stored in another file (parallel VTK files are not supported)"
        ))),
    }
}

fn points(file: &str, points: &IOBuffer) -> Result<Vec<[f64; 3]>> {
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
    Ok(xyz.chunks_exact(3).map(|p| [p[0], p[1], p[2]]).collect())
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
    super::guard::check(bytes).map_err(|m| Error::input(format!("{file}: {m}")))?;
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
            Ok(Err(Some(offset))) => owned = Some(renamed_type(path, buf, offset)?),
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

/// `buf` with the first `vtktype*` name of the line holding byte `offset` renamed to its classic
/// name; an error naming the line if it holds none.
fn renamed_type(path: &Path, buf: &[u8], offset: usize) -> Result<Vec<u8>> {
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
    Ok(next)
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
                (id.parse::<i64>(), super::group_names::percent_decode(name))
            {
                out.insert(id, name);
            }
        }
    }
    out
}
