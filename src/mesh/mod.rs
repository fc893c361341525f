//! The mesh: nodes, cells and named groups, plus its readers, writer and generator.
//!
//! A [`Mesh`] is plain data. Readers (`gmsh`, `vtk`) and the generator (`generate`)
//! produce it; `interface` splits it along a curve and inserts cohesive cells.

use std::collections::BTreeMap;

pub mod generate;
pub mod gmsh;
pub mod interface;
pub mod vtk;

/// The kinds of cell fpz computes with.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
pub enum CellKind {
    /// 3-node linear triangle (counter-clockwise).
    Tri3,
    /// 4-node bilinear quadrilateral (counter-clockwise).
    Quad4,
    /// Zero-thickness 4-node cohesive interface: nodes `[m0, m1, p0, p1]`,
    /// `m0 → m1` on the minus face, `p_i` the twin of `m_i` on the plus face.
    /// The unit normal `n = rot90(x_m1 − x_m0)` points from the minus to the plus face.
    Interface4,
}

impl CellKind {
    pub fn node_count(self) -> usize {
        match self {
            CellKind::Tri3 => 3,
            CellKind::Quad4 | CellKind::Interface4 => 4,
        }
    }
    pub fn name(self) -> &'static str {
        match self {
            CellKind::Tri3 => "T3",
            CellKind::Quad4 => "Q4",
            CellKind::Interface4 => "interface",
        }
    }
}

#[derive(Clone, Debug, PartialEq)]
pub struct Cell {
    pub kind: CellKind,
    /// 0-based indices into `Mesh::nodes`.
    pub nodes: Vec<usize>,
}

/// Named groups, as Gmsh physical groups: dimension 0 → `nodes`, 1 → `edges`, 2 → `cells`.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Groups {
    /// Node sets (e.g. `support_left`, `load`).
    pub nodes: BTreeMap<String, Vec<usize>>,
    /// Edge (facet) sets, each edge a node pair (e.g. `ligament`).
    pub edges: BTreeMap<String, Vec<[usize; 2]>>,
    /// Cell blocks: indices into `Mesh::cells` (e.g. `bulk`).
    pub cells: BTreeMap<String, Vec<usize>>,
}

#[derive(Clone, Debug, Default, PartialEq)]
pub struct Mesh {
    /// Node coordinates (x, y) in mm.
    pub nodes: Vec<[f64; 2]>,
    pub cells: Vec<Cell>,
    pub groups: Groups,
}

impl Mesh {
    /// Every group name of any dimension, sorted (for error messages).
    pub fn group_names(&self) -> Vec<String> {
        let mut names: Vec<String> = self
            .groups
            .nodes
            .keys()
            .chain(self.groups.edges.keys())
            .chain(self.groups.cells.keys())
            .cloned()
            .collect();
        names.sort();
        names.dedup();
        names
    }

    /// The nodes of a group of any dimension: a node set as it is, the nodes of an edge set,
    /// or the nodes of a cell block; sorted, without repeats. `None` if no group has the name.
    pub fn group_nodes(&self, name: &str) -> Option<Vec<usize>> {
        let mut out: Vec<usize> = if let Some(n) = self.groups.nodes.get(name) {
            n.clone()
        } else if let Some(e) = self.groups.edges.get(name) {
            e.iter().flatten().copied().collect()
        } else if let Some(c) = self.groups.cells.get(name) {
            c.iter()
                .flat_map(|&i| self.cells[i].nodes.iter().copied())
                .collect()
        } else {
            return None;
        };
        out.sort_unstable();
        out.dedup();
        Some(out)
    }

    /// Number of cells of a kind.
    pub fn count(&self, kind: CellKind) -> usize {
        self.cells.iter().filter(|c| c.kind == kind).count()
    }
}

/// Read a mesh file, choosing the reader by extension: `.msh` (Gmsh), `.vtu` / `.vtk` (VTK).
pub fn read(path: &std::path::Path) -> crate::error::Result<Mesh> {
    match path.extension().and_then(|e| e.to_str()) {
        Some("msh") => gmsh::read(path),
        Some("vtu") | Some("vtk") => vtk::read(path),
        _ => Err(crate::error::Error::input(format!(
            "{}: unknown mesh format (expected .msh, .vtu or .vtk)",
            path.display()
        ))),
    }
}

/// Structural checks of a mesh read from a file: node indices in range, the right node count
/// per cell kind, finite coordinates, cells with positive area (counter-clockwise).
pub fn check(mesh: &Mesh) -> std::result::Result<(), String> {
    if let Some((k, p)) = mesh
        .nodes
        .iter()
        .enumerate()
        .find(|(_, p)| !(p[0].is_finite() && p[1].is_finite()))
    {
        return Err(format!("node {k} has a non-finite coordinate {p:?}"));
    }
    for (c, cell) in mesh.cells.iter().enumerate() {
        if cell.nodes.len() != cell.kind.node_count() {
            return Err(format!(
                "cell {c} ({}) has {} nodes, expected {}",
                cell.kind.name(),
                cell.nodes.len(),
                cell.kind.node_count()
            ));
        }
        if let Some(&k) = cell.nodes.iter().find(|&&k| k >= mesh.nodes.len()) {
            return Err(format!(
                "cell {c} references node {k}, but the mesh has {} nodes",
                mesh.nodes.len()
            ));
        }
        if cell.kind != CellKind::Interface4 {
            // Shoelace area: positive for counter-clockwise cells.
            let n = cell.nodes.len();
            let area: f64 = (0..n)
                .map(|i| {
                    let (a, b) = (
                        mesh.nodes[cell.nodes[i]],
                        mesh.nodes[cell.nodes[(i + 1) % n]],
                    );
                    a[0] * b[1] - a[1] * b[0]
                })
                .sum::<f64>()
                * 0.5;
            if area.is_nan() || area <= 0.0 {
                return Err(format!(
                    "cell {c} ({}, nodes {:?}) has {} area: clockwise (inverted) or degenerate",
                    cell.kind.name(),
                    cell.nodes,
                    if area < 0.0 { "negative" } else { "zero" }
                ));
            }
        }
    }
    for (name, cells) in &mesh.groups.cells {
        if let Some(&c) = cells.iter().find(|&&c| c >= mesh.cells.len()) {
            return Err(format!(
                "cell block '{name}' references cell {c}, but the mesh has {} cells",
                mesh.cells.len()
            ));
        }
    }
    Ok(())
}
