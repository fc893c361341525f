//! Split a mesh along a named curve and insert zero-thickness cohesive cells.
//!
//! Every node of the curve is duplicated: the minus copy keeps the old index, the plus copy is
//! a new node. Cells on the plus side (the side the curve normal n = rot90(t) points to, t the
//! curve tangent in chain order) are reconnected to the plus copies, and one `Interface4` cell
//! `[m0, m1, p0, p1]` is inserted per curve edge. Node groups that held a curve node hold both
//! copies afterwards, so a load or a support on a duplicated node applies to both.

use super::{Cell, CellKind, Mesh};
use crate::error::{Error, Result};
use std::collections::{HashMap, HashSet};

/// What the split produced.
#[derive(Clone, Debug, PartialEq)]
pub struct Split {
    /// (minus node, plus node) pairs, in curve order.
    pub pairs: Vec<(usize, usize)>,
    /// Indices of the inserted interface cells, in curve order.
    pub cells: Vec<usize>,
}

/// Order a set of edges into one chain a → b → c …; error if they branch or break.
fn chain(name: &str, edges: &[[usize; 2]]) -> Result<Vec<usize>> {
    let mut adj: HashMap<usize, Vec<usize>> = HashMap::new();
    for &[a, b] in edges {
        if a == b {
            return Err(Error::input(format!(
                "interface curve '{name}': edge ({a}, {b}) has zero length"
            )));
        }
        adj.entry(a).or_default().push(b);
        adj.entry(b).or_default().push(a);
    }
    if let Some((n, nb)) = adj.iter().find(|(_, v)| v.len() > 2) {
        return Err(Error::input(format!(
            "interface curve '{name}' branches at node {n} ({} edges meet there); fpz splits one open chain of edges per curve",
            nb.len()
        )));
    }
    let ends: Vec<usize> = adj
        .iter()
        .filter(|(_, v)| v.len() == 1)
        .map(|(&k, _)| k)
        .collect();
    let start = *ends.iter().min().ok_or_else(|| {
        Error::input(format!(
            "interface curve '{name}' is closed; fpz splits open curves only"
        ))
    })?;
    let mut order = vec![start];
    let mut prev = usize::MAX;
    let mut cur = start;
    while let Some(&next) = adj[&cur].iter().find(|&&n| n != prev) {
        if order.len() > edges.len() {
            break;
        }
        order.push(next);
        prev = cur;
        cur = next;
    }
    if order.len() != edges.len() + 1 {
        return Err(Error::input(format!(
            "interface curve '{name}' is not one connected chain ({} edges, chain of {})",
            edges.len(),
            order.len() - 1
        )));
    }
    Ok(order)
}

fn sub(a: [f64; 2], b: [f64; 2]) -> [f64; 2] {
    [a[0] - b[0], a[1] - b[1]]
}

/// A cell edge as an unordered node pair (smaller index first).
fn edge_key(a: usize, b: usize) -> (usize, usize) {
    (a.min(b), a.max(b))
}

/// The edges of a cell, node k to node k + 1 around it, as unordered pairs.
fn cell_edges(cell: &Cell) -> impl Iterator<Item = (usize, usize)> + '_ {
    let n = cell.nodes.len();
    (0..n).map(move |k| edge_key(cell.nodes[k], cell.nodes[(k + 1) % n]))
}

/// The edges of the edge group `curve`; error if there is no such group or it is empty.
fn curve_edges(mesh: &Mesh, curve: &str) -> Result<Vec<[usize; 2]>> {
    let edges = mesh.groups.edges.get(curve).cloned().ok_or_else(|| {
        Error::input(format!(
            "interface curve '{curve}' is not an edge group of the mesh; edge groups: {}",
            mesh.groups
                .edges
                .keys()
                .cloned()
                .collect::<Vec<_>>()
                .join(", ")
        ))
    })?;
    if edges.is_empty() {
        return Err(Error::input(format!(
            "interface curve '{curve}' has no edges"
        )));
    }
    Ok(edges)
}

/// For every node, the continuum cells (not interface cells) that hold it, in cell order;
/// error unless every curve edge is an edge of a continuum cell.
fn continuum_cells_of_nodes(
    mesh: &Mesh,
    curve: &str,
    edges: &[[usize; 2]],
) -> Result<HashMap<usize, Vec<usize>>> {
    let mut continuum_edges: HashSet<(usize, usize)> = HashSet::new();
    let mut cells_of_node: HashMap<usize, Vec<usize>> = HashMap::new();
    for (c, cell) in mesh.cells.iter().enumerate() {
        if cell.kind == CellKind::Interface4 {
            continue;
        }
        continuum_edges.extend(cell_edges(cell));
        for &a in &cell.nodes {
            cells_of_node.entry(a).or_default().push(c);
        }
    }
    for &[a, b] in edges {
        if !continuum_edges.contains(&edge_key(a, b)) {
            return Err(Error::input(format!(
                "interface curve '{curve}': edge from node {a} {:?} to node {b} {:?} is not an edge of any cell — the curve must follow mesh edges",
                mesh.nodes[a], mesh.nodes[b]
            )));
        }
    }
    Ok(cells_of_node)
}

/// Normal at the i-th node of the chain `order`: the sum of the unit normals
/// n = rot90(t) = (−t_y, t_x) of the one or two chain edges that meet there.
fn node_normal(nodes: &[[f64; 2]], order: &[usize], i: usize) -> [f64; 2] {
    let mut n = [0.0, 0.0];
    for (a, b) in [(i.wrapping_sub(1), i), (i, i + 1)] {
        if a < order.len() && b < order.len() {
            let t = sub(nodes[order[b]], nodes[order[a]]);
            let l = (t[0] * t[0] + t[1] * t[1]).sqrt();
            n[0] -= t[1] / l;
            n[1] += t[0] / l;
        }
    }
    n
}

/// The (cell, curve node) pairs in which the cell lies on the plus side of the curve at that
/// node: (x̄_cell − x_node) · n > 0, x̄ the cell centroid. Decided on the original
/// connectivity; error if a cell's centroid lies on the curve's normal line (it straddles).
fn plus_side_cells(
    mesh: &Mesh,
    curve: &str,
    order: &[usize],
    cells_of_node: &HashMap<usize, Vec<usize>>,
) -> Result<Vec<(usize, usize)>> {
    let x = |k: usize| mesh.nodes[k];
    let mut plus_side = Vec::new();
    for (i, &k) in order.iter().enumerate() {
        let n = node_normal(&mesh.nodes, order, i);
        for &c in cells_of_node.get(&k).into_iter().flatten() {
            let cell = &mesh.cells[c];
            let m = cell.nodes.len() as f64;
            let centroid = cell
                .nodes
                .iter()
                .fold([0.0, 0.0], |s, &v| [s[0] + x(v)[0] / m, s[1] + x(v)[1] / m]);
            let d = sub(centroid, x(k));
            let side = d[0] * n[0] + d[1] * n[1];
            if side.abs() <= 1e-9 * (d[0].abs() + d[1].abs()) {
                return Err(Error::input(format!(
                    "interface curve '{curve}': cell {c} straddles the curve at node {k}"
                )));
            }
            if side > 0.0 {
                plus_side.push((c, k));
            }
        }
    }
    Ok(plus_side)
}

/// Append a plus copy of every chain node (same coordinates) and reconnect each plus-side
/// cell at that node to the copy. Returns the (minus, plus) pairs in chain order and the map
/// minus → plus.
fn duplicate_nodes(
    mesh: &mut Mesh,
    order: &[usize],
    plus_side: &[(usize, usize)],
) -> (Vec<(usize, usize)>, HashMap<usize, usize>) {
    let mut plus_of: HashMap<usize, usize> = HashMap::new();
    let mut pairs = Vec::with_capacity(order.len());
    for &k in order {
        let p = mesh.nodes.len();
        mesh.nodes.push(mesh.nodes[k]);
        plus_of.insert(k, p);
        pairs.push((k, p));
    }
    for &(c, k) in plus_side {
        for v in mesh.cells[c].nodes.iter_mut() {
            if *v == k {
                *v = plus_of[&k];
            }
        }
    }
    (pairs, plus_of)
}

/// Append one `Interface4` cell `[m0, m1, p0, p1]` per chain edge m0 → m1, in chain order, and
/// add them to the cell block `block`. Returns their indices.
fn push_interface_cells(
    mesh: &mut Mesh,
    order: &[usize],
    plus_of: &HashMap<usize, usize>,
    block: &str,
) -> Vec<usize> {
    let first = mesh.cells.len();
    for w in order.windows(2) {
        let (m0, m1) = (w[0], w[1]);
        mesh.cells.push(Cell {
            kind: CellKind::Interface4,
            nodes: vec![m0, m1, plus_of[&m0], plus_of[&m1]],
        });
    }
    let inserted: Vec<usize> = (first..mesh.cells.len()).collect();
    mesh.groups
        .cells
        .entry(block.to_string())
        .or_default()
        .extend(inserted.iter().copied());
    inserted
}

/// Node groups: a group that held a duplicated node holds its plus copy too (appended).
fn add_plus_copies_to_node_groups(mesh: &mut Mesh, plus_of: &HashMap<usize, usize>) {
    for set in mesh.groups.nodes.values_mut() {
        let extra: Vec<usize> = set.iter().filter_map(|k| plus_of.get(k).copied()).collect();
        set.extend(extra);
    }
}

/// Edge groups other than the curve: an edge that lost its cell to the plus side follows it to
/// the plus copies — each edge [a, b] becomes the first of [a, b], [a⁺, b], [a, b⁺], [a⁺, b⁺]
/// that is an edge of one of the cells before `first` (the cells that existed before the split).
fn move_edge_groups_to_plus_side(
    mesh: &mut Mesh,
    curve: &str,
    first: usize,
    plus_of: &HashMap<usize, usize>,
) {
    let edges_now: HashSet<(usize, usize)> =
        mesh.cells[..first].iter().flat_map(cell_edges).collect();
    let is_edge = |a: usize, b: usize| edges_now.contains(&edge_key(a, b));
    let plus = |k: usize| plus_of.get(&k).copied().unwrap_or(k);
    for (name, set) in mesh.groups.edges.iter_mut() {
        if name == curve {
            continue;
        }
        for e in set.iter_mut() {
            let [a, b] = *e;
            if let Some(v) = [[a, b], [plus(a), b], [a, plus(b)], [plus(a), plus(b)]]
                .into_iter()
                .find(|v| is_edge(v[0], v[1]))
            {
                *e = v;
            }
        }
    }
}

/// Split `mesh` along the edge group `curve` and insert interface cells into the cell block
/// `block`. The chain runs from its end node with the smaller index (for the generated beam:
/// the notch tip) to the other end.
pub fn insert(mesh: &mut Mesh, curve: &str, block: &str) -> Result<Split> {
    let edges = curve_edges(mesh, curve)?;
    let cells_of_node = continuum_cells_of_nodes(mesh, curve, &edges)?;
    let order = chain(curve, &edges)?;
    let plus_side = plus_side_cells(mesh, curve, &order, &cells_of_node)?;
    let first = mesh.cells.len();
    let (pairs, plus_of) = duplicate_nodes(mesh, &order, &plus_side);
    let cells = push_interface_cells(mesh, &order, &plus_of, block);
    add_plus_copies_to_node_groups(mesh, &plus_of);
    move_edge_groups_to_plus_side(mesh, curve, first, &plus_of);
    Ok(Split { pairs, cells })
}
