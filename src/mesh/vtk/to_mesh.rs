//! A parsed VTK file → [`Mesh`]: nodes from the points (2D: z must vanish), 2D cells, lines and
//! vertices as cells, edge groups and node groups, groups from the first group array (see
//! [`GROUP_ARRAYS`] and the module docs of [`super`]). Never panics: every count and index is
//! checked.

use std::collections::BTreeMap;
use std::path::Path;

use vtkio::model::{Attribute, CellType, VertexNumbers};

use super::file::{Topology, VtkFile};
use crate::error::{Error, Result};
use crate::mesh::{Cell, CellKind, Mesh};

/// Cell-data array names that carry group ids, in order of preference.
pub const GROUP_ARRAYS: [&str; 4] = ["group_id", "gmsh:physical", "CellEntityIds", "physical"];

/// A cell before conversion: VTK type and node list (offset to the whole file's points).
struct RawCell {
    ty: CellType,
    nodes: Vec<usize>,
}

/// Every cell of the file with its group value, and whether a group array was found.
#[derive(Default)]
struct Cells {
    raw: Vec<RawCell>,
    group: Vec<Option<i64>>,
    any_group_array: bool,
    /// fpz's block names belong to its own `group_id` array only.
    names_apply: bool,
}

pub fn to_mesh(path: &Path, vtk: &VtkFile) -> Result<Mesh> {
    let file = path.display().to_string();
    let mut nodes: Vec<[f64; 2]> = Vec::new();
    let mut cells = Cells {
        names_apply: true,
        ..Cells::default()
    };
    for p in &vtk.pieces {
        let base = nodes.len();
        planar_points(&file, &p.points, &mut nodes)?;
        let raw = piece_cells(&file, &p.topology, base)?;
        let n_cells = raw.len();
        cells.raw.extend(raw);
        let g = group_array(&file, &p.cell_data, n_cells)?;
        cells.any_group_array |= g.is_some();
        cells.names_apply &= g.as_ref().is_none_or(|(name, _)| *name == GROUP_ARRAYS[0]);
        let g = g.map(|(_, v)| v.into_iter().map(Some).collect::<Vec<_>>());
        cells.group.extend(g.unwrap_or_else(|| vec![None; n_cells]));
    }
    let no_names = BTreeMap::new();
    let names = if cells.names_apply {
        &vtk.group_names
    } else {
        &no_names
    };
    assemble(&file, nodes, cells, names)
}

/// Appends the (x, y) of each point; a non-finite coordinate or a z ≠ 0 is an error.
fn planar_points(file: &str, xyz: &[[f64; 3]], out: &mut Vec<[f64; 2]>) -> Result<()> {
    let base = out.len();
    let scale = xyz
        .iter()
        .flatten()
        .filter(|v| v.is_finite())
        .fold(1.0f64, |m, v| m.max(v.abs()));
    for (i, p) in xyz.iter().enumerate() {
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

/// The cells of one piece with node numbers offset by `base`. PolyData: polygons of 3 and 4
/// vertices are triangles and quads, 2-vertex lines edges, single vertices nodes (VTK's order:
/// verts, lines, polys); strips are an error.
fn piece_cells(file: &str, topology: &Topology, base: usize) -> Result<Vec<RawCell>> {
    let offset = |list: Vec<usize>| list.into_iter().map(|n| n.saturating_add(base)).collect();
    let mut out = Vec::new();
    match topology {
        Topology::Unstructured(c) => {
            let lists = cell_lists(file, "cells", &c.cell_verts, c.types.len())?;
            for (&ty, list) in c.types.iter().zip(lists) {
                out.push(RawCell {
                    ty,
                    nodes: offset(list),
                });
            }
        }
        Topology::Poly {
            verts,
            lines,
            polys,
            strips,
        } => {
            if strips.as_ref().is_some_and(|s| s.num_cells() > 0) {
                return Err(Error::input(format!(
                    "{file}: triangle strips are not supported"
                )));
            }
            for (what, topo, ty) in [
                ("verts", verts, CellType::Vertex),
                ("lines", lines, CellType::Line),
                ("polys", polys, CellType::Polygon),
            ] {
                let Some(topo) = topo else { continue };
                for list in cell_lists(file, what, topo, topo.num_cells())? {
                    let ty = match (ty, list.len()) {
                        (CellType::Polygon, 3) => CellType::Triangle,
                        (CellType::Polygon, 4) => CellType::Quad,
                        (CellType::Vertex, n) if n != 1 => CellType::PolyVertex,
                        (CellType::Line, n) if n != 2 => CellType::PolyLine,
                        (t, _) => t,
                    };
                    out.push(RawCell {
                        ty,
                        nodes: offset(list),
                    });
                }
            }
        }
    }
    Ok(out)
}

/// The mesh from the checked points and the cells: 2D cells, edges and vertices into their
/// groups (`names` maps group values to names; otherwise `group_<v>`).
fn assemble(
    file: &str,
    nodes: Vec<[f64; 2]>,
    cells: Cells,
    names: &BTreeMap<i64, String>,
) -> Result<Mesh> {
    let mut mesh = Mesh {
        nodes,
        ..Mesh::default()
    };
    let name_of = |v: i64| {
        names
            .get(&v)
            .cloned()
            .unwrap_or_else(|| format!("group_{v}"))
    };
    for (i, (c, g)) in cells.raw.into_iter().zip(cells.group).enumerate() {
        check_cell(file, i, &c, mesh.nodes.len())?;
        let g = g.filter(|&v| v >= 0);
        let (name, fallback) = match c.ty {
            CellType::Triangle | CellType::Quad => {
                let kind = if c.ty == CellType::Triangle {
                    CellKind::Tri3
                } else {
                    CellKind::Quad4
                };
                if let Some(v) = g {
                    let at = mesh.cells.len();
                    mesh.groups.cells.entry(name_of(v)).or_default().push(at);
                }
                mesh.cells.push(Cell {
                    kind,
                    nodes: c.nodes,
                });
                continue;
            }
            CellType::Line => (g.map(name_of), "lines"),
            _ => (g.map(name_of), "vertices"),
        };
        let name = match name {
            Some(n) => n,
            None if cells.any_group_array => continue,
            None => fallback.to_string(),
        };
        if c.ty == CellType::Line {
            let edge = [c.nodes[0], c.nodes[1]];
            mesh.groups.edges.entry(name).or_default().push(edge);
        } else {
            mesh.groups.nodes.entry(name).or_default().push(c.nodes[0]);
        }
    }
    for v in mesh.groups.nodes.values_mut() {
        v.sort_unstable();
        v.dedup();
    }
    Ok(mesh)
}

/// Cell `i` references existing nodes only, is of a type fpz reads and has its node count.
fn check_cell(file: &str, i: usize, c: &RawCell, n_nodes: usize) -> Result<()> {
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
    Ok(())
}

/// Splits vtkio's topology into one node list per cell, checking the counts (never panics).
fn cell_lists(
    file: &str,
    what: &str,
    topo: &VertexNumbers,
    n_cells: usize,
) -> Result<Vec<Vec<usize>>> {
    let bad = |msg: String| Error::input(format!("{file}: {what}: {msg}"));
    let mut out = Vec::with_capacity(n_cells);
    match topo {
        VertexNumbers::Legacy {
            num_cells,
            vertices,
        } => {
            if *num_cells as usize != n_cells {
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
            offsets,
        } => {
            // Legacy 5.x files carry a leading 0 in OFFSETS.
            let offsets = match offsets.split_first() {
                Some((&0, rest)) if offsets.len() == n_cells + 1 => rest,
                _ => &offsets[..],
            };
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
