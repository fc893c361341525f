//! The layout of a mesh as a Gmsh MSH 4.1 file, chosen so that every group survives reading
//! it back (see [`super::write`]): the physical names, the point, curve and surface entities
//! with their physical tags, and the element blocks. Building it checks the mesh; writing it
//! out as text or binary is `write.rs`.

use std::collections::BTreeSet;

use super::element_type::EType;
use crate::error::{Error, Result};
use crate::mesh::{CellKind, Mesh};

/// A point, curve or surface entity.
pub(super) struct Entity {
    pub(super) tag: i32,
    /// min x, min y, max x, max y (z is 0).
    pub(super) bbox: [f64; 4],
    pub(super) phys: Vec<i32>,
}

/// An element block: elements of one type in one entity.
pub(super) struct Block {
    pub(super) dim: i32,
    pub(super) entity: i32,
    pub(super) et: EType,
    /// Flattened 0-based node indices, `et.nodes()` per element.
    pub(super) conn: Vec<usize>,
}

pub(super) struct Plan {
    /// `$PhysicalNames`: (dimension, physical tag, name).
    pub(super) names: Vec<(i32, i32, String)>,
    pub(super) points: Vec<Entity>,
    pub(super) curves: Vec<Entity>,
    pub(super) surfaces: Vec<Entity>,
    /// The surface entity the single node block belongs to.
    pub(super) node_entity: i32,
    pub(super) blocks: Vec<Block>,
}

/// The bounding box of `nodes` (all zero if there are none).
fn bbox(mesh: &Mesh, nodes: impl Iterator<Item = usize>) -> [f64; 4] {
    let mut b = [
        f64::INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::NEG_INFINITY,
    ];
    for n in nodes {
        let [x, y] = mesh.nodes[n];
        b = [b[0].min(x), b[1].min(y), b[2].max(x), b[3].max(y)];
    }
    if b[0] > b[2] {
        [0.0; 4]
    } else {
        b
    }
}

/// The 1-based Gmsh tag of the `i`-th item.
fn to_tag(i: usize, what: &str) -> Result<i32> {
    i32::try_from(i + 1).map_err(|_| Error::input(format!("too many {what} for a Gmsh file")))
}

/// Finite coordinates; cells with the right number of nodes, all of which exist.
fn check_nodes_and_cells(mesh: &Mesh) -> Result<()> {
    let nn = mesh.nodes.len();
    for (i, p) in mesh.nodes.iter().enumerate() {
        if !p.iter().all(|v| v.is_finite()) {
            return Err(Error::input(format!(
                "cannot write node {i}: coordinates {p:?} are not finite"
            )));
        }
    }
    for (i, c) in mesh.cells.iter().enumerate() {
        if c.nodes.len() != c.kind.node_count() {
            return Err(Error::input(format!(
                "cannot write cell {i}: a {} cell has {} nodes, not {}",
                c.kind.name(),
                c.nodes.len(),
                c.kind.node_count()
            )));
        }
        if let Some(&n) = c.nodes.iter().find(|&&n| n >= nn) {
            return Err(Error::input(format!(
                "cannot write cell {i}: node {n} does not exist (the mesh has {nn} nodes)"
            )));
        }
    }
    Ok(())
}

/// A group name Gmsh can hold between double quotes on one line.
fn check_name(kind: &str, name: &str) -> Result<()> {
    if name.is_empty() || name.contains(['"', '\n', '\r']) {
        return Err(Error::input(format!(
            "cannot write {kind} group {name:?} to Gmsh: a name must be non-empty and \
             hold no double quote or line break"
        )));
    }
    Ok(())
}

impl Plan {
    pub(super) fn new(mesh: &Mesh) -> Result<Plan> {
        check_nodes_and_cells(mesh)?;
        let mut plan = Plan {
            names: Vec::new(),
            points: Vec::new(),
            curves: Vec::new(),
            surfaces: Vec::new(),
            node_entity: 0,
            blocks: Vec::new(),
        };
        plan.add_node_sets(mesh)?;
        plan.add_edge_sets(mesh)?;
        plan.add_cells(mesh)?;
        plan.node_entity = plan.surfaces[0].tag;
        Ok(plan)
    }

    /// Node sets: each node of a set is its own point entity with one point element; an
    /// empty set is a point entity at the origin without element.
    fn add_node_sets(&mut self, mesh: &Mesh) -> Result<()> {
        let nn = mesh.nodes.len();
        for (g, (name, set)) in mesh.groups.nodes.iter().enumerate() {
            check_name("node", name)?;
            let p = to_tag(g, "node sets")?;
            self.names.push((0, p, name.clone()));
            if let Some(&n) = set.iter().find(|&&n| n >= nn) {
                return Err(Error::input(format!(
                    "cannot write node set \"{name}\": node {n} does not exist"
                )));
            }
            if set.is_empty() {
                self.points.push(Entity {
                    tag: to_tag(self.points.len(), "point entities")?,
                    bbox: [0.0; 4],
                    phys: vec![p],
                });
            }
            for &n in set {
                let tag = to_tag(self.points.len(), "point entities")?;
                let [x, y] = mesh.nodes[n];
                self.points.push(Entity {
                    tag,
                    bbox: [x, y, x, y],
                    phys: vec![p],
                });
                self.blocks.push(Block {
                    dim: 0,
                    entity: tag,
                    et: EType::Point,
                    conn: vec![n],
                });
            }
        }
        Ok(())
    }

    /// Edge sets: one curve entity per set, one line element per edge.
    fn add_edge_sets(&mut self, mesh: &Mesh) -> Result<()> {
        let nn = mesh.nodes.len();
        for (g, (name, set)) in mesh.groups.edges.iter().enumerate() {
            check_name("edge", name)?;
            let p = to_tag(g, "edge sets")?;
            self.names.push((1, p, name.clone()));
            if let Some(e) = set.iter().find(|e| e.iter().any(|&n| n >= nn)) {
                return Err(Error::input(format!(
                    "cannot write edge set \"{name}\": edge {e:?} refers to a node that does not exist"
                )));
            }
            let tag = to_tag(self.curves.len(), "curve entities")?;
            self.curves.push(Entity {
                tag,
                bbox: bbox(mesh, set.iter().flatten().copied()),
                phys: vec![p],
            });
            if !set.is_empty() {
                self.blocks.push(Block {
                    dim: 1,
                    entity: tag,
                    et: EType::Line,
                    conn: set.iter().flatten().copied().collect(),
                });
            }
        }
        Ok(())
    }

    /// The physical tags of the cell blocks each cell is in (interface cells: none), and the
    /// tags of all cell blocks in order.
    fn cell_membership(&mut self, mesh: &Mesh) -> Result<(Vec<Vec<i32>>, Vec<i32>)> {
        let nc = mesh.cells.len();
        let mut member: Vec<Vec<i32>> = vec![Vec::new(); nc];
        let mut block_tags = Vec::new();
        for (g, (name, set)) in mesh.groups.cells.iter().enumerate() {
            check_name("cell", name)?;
            let p = to_tag(g, "cell blocks")?;
            self.names.push((2, p, name.clone()));
            block_tags.push(p);
            for &c in set {
                if c >= nc {
                    return Err(Error::input(format!(
                        "cannot write cell block \"{name}\": cell {c} does not exist (the mesh has {nc} cells)"
                    )));
                }
                if mesh.cells[c].kind != CellKind::Interface4 && !member[c].contains(&p) {
                    member[c].push(p);
                }
            }
        }
        Ok((member, block_tags))
    }

    /// Cells: each run of consecutive cells of one kind and one block membership is a surface
    /// entity with one element block (interface cells skipped); blocks left without cells,
    /// or a mesh without cells, get one more surface entity without elements.
    fn add_cells(&mut self, mesh: &Mesh) -> Result<()> {
        let (member, block_tags) = self.cell_membership(mesh)?;
        let nc = mesh.cells.len();
        let mut used: BTreeSet<i32> = BTreeSet::new();
        let mut c = 0;
        while c < nc {
            let kind = mesh.cells[c].kind;
            if kind == CellKind::Interface4 {
                c += 1;
                continue;
            }
            let mut end = c + 1;
            while end < nc && mesh.cells[end].kind == kind && member[end] == member[c] {
                end += 1;
            }
            let tag = to_tag(self.surfaces.len(), "surface entities")?;
            let mut phys = member[c].clone();
            phys.sort_unstable();
            used.extend(phys.iter().copied());
            self.surfaces.push(Entity {
                tag,
                bbox: bbox(
                    mesh,
                    mesh.cells[c..end]
                        .iter()
                        .flat_map(|k| k.nodes.iter().copied()),
                ),
                phys,
            });
            self.blocks.push(Block {
                dim: 2,
                entity: tag,
                et: if kind == CellKind::Tri3 {
                    EType::Tri
                } else {
                    EType::Quad
                },
                conn: mesh.cells[c..end]
                    .iter()
                    .flat_map(|k| k.nodes.iter().copied())
                    .collect(),
            });
            c = end;
        }
        let empty: Vec<i32> = block_tags
            .into_iter()
            .filter(|p| !used.contains(p))
            .collect();
        if !empty.is_empty() || self.surfaces.is_empty() {
            self.surfaces.push(Entity {
                tag: to_tag(self.surfaces.len(), "surface entities")?,
                bbox: [0.0; 4],
                phys: empty,
            });
        }
        Ok(())
    }

    /// Number of elements in all blocks.
    pub(super) fn n_elements(&self) -> usize {
        self.blocks
            .iter()
            .map(|b| b.conn.len() / b.et.nodes())
            .sum()
    }
}
