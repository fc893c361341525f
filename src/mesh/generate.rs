//! Built-in generator of the notched three-point-bending beam.
//!
//! Coordinates: origin at mid-span on the bottom face, x along the beam, y up. The notch is a
//! slot |x| < w/2, 0 ≤ y < a; the ligament is the centre line x = 0 from the notch tip (0, a) to
//! the top (0, H). The grid is a tensor product of x- and y-lines:
//!
//! ```text
//!   y=H  +--+--+--+-+-++++-+-+--+--+--+   load at (0, H)
//!        |  |  |  | | |||| | |  |  |  |   x spacing: h_min at the centre line, growing by
//!        +--+--+--+-+-++++-+-+--+--+--+   `growth` per column up to h_max
//!        |  |  |  | | |||| | |  |  |  |   y spacing: uniform ≤ h_min (the crack may run
//!   y=0  +--+--+--+-+-+||+-+-+--+--+--+   the whole height), with lines at a and H/2
//!           ^support    notch    ^support at (±S/2, 0)
//! ```
//!
//! Groups: node sets `support_left`, `support_right`, `load`, `notch_mouth_left`,
//! `notch_mouth_right`, `mid_na` (0, H/2), `support_left_na`, `support_right_na` (±S/2, H/2);
//! edge sets `ligament` (centre-line edges above the notch), `top`, `bottom`; cell block `bulk`.
//! With `load_width` > 0, the edge group `load_patch` holds the top edges under the pin.
//! With `half`, only x ≥ 0 is meshed (the `_left` groups are absent).

use super::{Cell, CellKind, Groups, Mesh};
use crate::error::{Error, Result};
use serde::{Deserialize, Serialize};

/// Parameters of the generated beam (mm).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BeamSpec {
    /// Height H.
    pub height: f64,
    /// Support span S.
    pub span: f64,
    /// Total length L ≥ S.
    pub length: f64,
    /// Notch length a (from the bottom face).
    pub notch_length: f64,
    /// Notch width (the slot |x| < w/2 is empty).
    pub notch_width: f64,
    /// Element size at the centre line and along the ligament.
    pub h_min: f64,
    /// Largest element size (x direction, away from the centre line).
    pub h_max: f64,
    /// Ratio of neighbouring column widths (1 = uniform h_min everywhere).
    pub growth: f64,
    /// Q4 (quadrilaterals) or T3 (each quadrilateral split in two, mirrored about x = 0).
    pub kind: GeneratedKind,
    /// Width of a loading pin at the top: when > 0, the top edges with |x| ≤ width/2 form the
    /// edge group `load_patch` (a uniform line load there spreads the load over the pin).
    #[serde(default)]
    pub load_width: f64,
    /// Only the half x ≥ 0 (for a symmetric model: the ligament is then the symmetry plane).
    #[serde(default)]
    pub half: bool,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum GeneratedKind {
    Q4,
    T3,
}

impl BeamSpec {
    /// Specimen CN5-1 of the seed paper: H = 62.46, S = 146.8, L = 160, a = 3.44, notch width 2.
    pub fn cn5_1() -> Self {
        BeamSpec {
            height: 62.46,
            span: 146.8,
            length: 160.0,
            notch_length: 3.44,
            notch_width: 2.0,
            h_min: 0.5,
            h_max: 4.0,
            growth: 1.15,
            kind: GeneratedKind::Q4,
            load_width: 0.0,
            half: false,
        }
    }

    /// Whether the point (x, y) lies in the notch slot |x| < w/2, y < a.
    fn inside_notch(&self, x: f64, y: f64) -> bool {
        x.abs() < 0.5 * self.notch_width && y < self.notch_length
    }

    fn check(&self) -> Result<()> {
        let fields = [
            ("height", self.height),
            ("span", self.span),
            ("length", self.length),
            ("h_min", self.h_min),
            ("h_max", self.h_max),
            ("growth", self.growth),
        ];
        for (name, v) in fields {
            if !(v.is_finite() && v > 0.0) {
                return Err(Error::input(format!(
                    "beam generator: {name} must be a positive number, got {v}"
                )));
            }
        }
        for (name, v) in [
            ("notch_length", self.notch_length),
            ("notch_width", self.notch_width),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(Error::input(format!(
                    "beam generator: {name} must be ≥ 0, got {v}"
                )));
            }
        }
        let bad = |m: String| Err(Error::input(format!("beam generator: {m}")));
        if self.length < self.span {
            return bad(format!(
                "length {} is shorter than the span {}",
                self.length, self.span
            ));
        }
        if self.notch_length >= self.height {
            return bad(format!(
                "notch length {} must be less than the height {}",
                self.notch_length, self.height
            ));
        }
        if self.notch_width >= self.span {
            return bad(format!(
                "notch width {} must be less than the span {}",
                self.notch_width, self.span
            ));
        }
        if self.h_max < self.h_min {
            return bad(format!(
                "h_max {} is smaller than h_min {}",
                self.h_max, self.h_min
            ));
        }
        if !(self.load_width.is_finite() && self.load_width >= 0.0 && self.load_width < self.length)
        {
            return bad(format!(
                "load_width {} must be in [0, length)",
                self.load_width
            ));
        }
        if self.growth < 1.0 {
            return bad(format!("growth {} must be ≥ 1", self.growth));
        }
        let cells_estimate = (self.length / self.h_min) * (self.height / self.h_min);
        if self.growth == 1.0 && cells_estimate > 5e7 {
            return bad(format!(
                "h_min = {} gives about {cells_estimate:.1e} cells; refuse above 5e7",
                self.h_min
            ));
        }
        Ok(())
    }
}

/// Uniform subdivision of [a, b] into ⌈(b − a)/h⌉ intervals; returns the interior and end
/// points (not `a`).
fn uniform(a: f64, b: f64, h: f64, out: &mut Vec<f64>) {
    if b <= a {
        return;
    }
    let n = ((b - a) / h - 1e-9).ceil().max(1.0) as usize;
    for i in 1..=n {
        out.push(a + (b - a) * i as f64 / n as f64);
    }
}

/// Graded subdivision of [a, b]: first interval ≈ h0, each next one `growth` × larger, capped
/// at h_max, rescaled so the last point lands on b. Returns the end size reached.
fn graded(a: f64, b: f64, h0: f64, growth: f64, h_max: f64, out: &mut Vec<f64>) -> f64 {
    if b <= a {
        return h0;
    }
    let mut sizes = Vec::new();
    let (mut x, mut h) = (a, h0);
    while x + 0.5 * h < b {
        sizes.push(h);
        x += h;
        h = (h * growth).min(h_max);
    }
    if sizes.is_empty() {
        sizes.push(b - a);
    }
    let scale = (b - a) / sizes.iter().sum::<f64>();
    let mut x = a;
    for (i, s) in sizes.iter().enumerate() {
        x += s * scale;
        out.push(if i + 1 == sizes.len() { b } else { x });
    }
    sizes.last().copied().unwrap_or(h0) * scale
}

/// The x-lines for x ≥ 0, from 0 to L/2, through w/2 and S/2.
fn x_lines(spec: &BeamSpec) -> Vec<f64> {
    let mut xs = vec![0.0];
    let w2 = 0.5 * spec.notch_width;
    uniform(0.0, w2, spec.h_min, &mut xs);
    let h_end = graded(
        w2,
        0.5 * spec.span,
        spec.h_min,
        spec.growth,
        spec.h_max,
        &mut xs,
    );
    graded(
        0.5 * spec.span,
        0.5 * spec.length,
        h_end,
        spec.growth,
        spec.h_max,
        &mut xs,
    );
    xs
}

/// The y-lines from 0 to H through a and H/2, uniform ≤ h_min.
fn y_lines(spec: &BeamSpec) -> Vec<f64> {
    let mut ys = vec![0.0];
    let (a, h2, h) = (spec.notch_length, 0.5 * spec.height, spec.height);
    if a < h2 {
        uniform(0.0, a, spec.h_min, &mut ys);
        uniform(a, h2, spec.h_min, &mut ys);
        uniform(h2, h, spec.h_min, &mut ys);
    } else {
        uniform(0.0, h2, spec.h_min, &mut ys);
        uniform(h2, a, spec.h_min, &mut ys);
        uniform(a, h, spec.h_min, &mut ys);
    }
    ys.dedup_by(|p, q| (*p - *q).abs() < 1e-12);
    ys
}

/// Most grid lines in either direction before the grid is built (H/h_min rows, L/h_min
/// columns at most, the y spacing being uniform ≤ h_min).
const MAX_LINES: f64 = 1e6;
/// Most grid points nx · ny.
const MAX_GRID: usize = 20_000_000;

/// Refuse an h_min that would give more than `MAX_LINES` grid lines, before any line is made.
fn check_line_count(spec: &BeamSpec) -> Result<()> {
    if spec.height / spec.h_min > MAX_LINES || spec.length / spec.h_min > MAX_LINES {
        return Err(Error::input(format!(
            "beam generator: h_min = {} is too small for a {} × {} beam (more than {MAX_LINES:e} grid lines)",
            spec.h_min, spec.length, spec.height
        )));
    }
    Ok(())
}

/// All x-lines, left to right: the lines for x ≥ 0 plus a line at the pin edge
/// load_width/2 (if not already one), mirrored to x < 0 unless only the half x ≥ 0 is meshed.
fn all_x_lines(spec: &BeamSpec) -> Vec<f64> {
    let mut half = x_lines(spec);
    let wl = 0.5 * spec.load_width;
    if wl > 0.0 && !half.iter().any(|&x| (x - wl).abs() < 1e-9) {
        half.push(wl);
        half.sort_by(f64::total_cmp);
    }
    let mut xs: Vec<f64> = if spec.half {
        vec![0.0]
    } else {
        half.iter().rev().map(|x| -x).collect()
    };
    xs.extend_from_slice(&half[1..]);
    xs
}

/// Marks a grid point no cell uses (inside the notch).
const UNUSED: usize = usize::MAX;

/// The tensor grid of x- and y-lines, and the mesh node index of each grid point (i, j), stored
/// at j · nx + i (`UNUSED` until a cell uses the point).
struct Grid {
    xs: Vec<f64>,
    ys: Vec<f64>,
    index: Vec<usize>,
}

impl Grid {
    /// The grid of the lines `xs` × `ys`; error if it has more than `MAX_GRID` points.
    fn new(spec: &BeamSpec, xs: Vec<f64>, ys: Vec<f64>) -> Result<Grid> {
        let (nx, ny) = (xs.len(), ys.len());
        if nx.saturating_mul(ny) > MAX_GRID {
            return Err(Error::input(format!(
                "beam generator: {nx} × {ny} grid points exceed the limit of {MAX_GRID} (h_min = {}, h_max = {}, growth = {}); coarsen the mesh",
                spec.h_min, spec.h_max, spec.growth
            )));
        }
        let index = vec![UNUSED; nx * ny];
        Ok(Grid { xs, ys, index })
    }

    fn nx(&self) -> usize {
        self.xs.len()
    }

    fn ny(&self) -> usize {
        self.ys.len()
    }

    /// Mesh node index of grid point (i, j), `UNUSED` if no cell holds it.
    fn node(&self, i: usize, j: usize) -> usize {
        self.index[j * self.nx() + i]
    }

    /// Mesh node index of grid point (i, j); the point becomes the next node of `nodes` when
    /// first used.
    fn number(&mut self, i: usize, j: usize, nodes: &mut Vec<[f64; 2]>) -> usize {
        let k = j * self.nx() + i;
        if self.index[k] == UNUSED {
            self.index[k] = nodes.len();
            nodes.push([self.xs[i], self.ys[j]]);
        }
        self.index[k]
    }

    /// Index of the x-line at x (within 1e-9).
    fn find_x(&self, x: f64) -> Option<usize> {
        self.xs.iter().position(|&v| (v - x).abs() < 1e-9)
    }

    /// Index of the y-line at y (within 1e-9).
    fn find_y(&self, y: f64) -> Option<usize> {
        self.ys.iter().position(|&v| (v - y).abs() < 1e-9)
    }

    /// The mesh node at the grid point (x, y); error if there is none.
    fn node_at(&self, x: f64, y: f64) -> Result<usize> {
        match (self.find_x(x), self.find_y(y)) {
            (Some(i), Some(j)) if self.node(i, j) != UNUSED => Ok(self.node(i, j)),
            _ => Err(Error::input(format!(
                "beam generator: no node at ({x}, {y}) — internal grid error"
            ))),
        }
    }
}

/// The cells of every grid square outside the notch, row by row from the bottom, left to
/// right, and their nodes numbered in order of first use (corners counter-clockwise from the
/// bottom left).
fn grid_cells(spec: &BeamSpec, grid: &mut Grid) -> (Vec<[f64; 2]>, Vec<Cell>) {
    let mut nodes = Vec::new();
    let mut cells = Vec::new();
    for j in 0..grid.ny() - 1 {
        for i in 0..grid.nx() - 1 {
            let xc = 0.5 * (grid.xs[i] + grid.xs[i + 1]);
            let yc = 0.5 * (grid.ys[j] + grid.ys[j + 1]);
            if spec.inside_notch(xc, yc) {
                continue;
            }
            let q = [
                grid.number(i, j, &mut nodes),
                grid.number(i + 1, j, &mut nodes),
                grid.number(i + 1, j + 1, &mut nodes),
                grid.number(i, j + 1, &mut nodes),
            ];
            push_square(spec.kind, q, xc, &mut cells);
        }
    }
    (nodes, cells)
}

/// The cell(s) of one grid square with corners `q` (counter-clockwise) centred at x = xc: one
/// Q4, or two T3 split along the diagonal pointing away from the centre line, so the mesh is
/// mirror-symmetric about x = 0.
fn push_square(kind: GeneratedKind, q: [usize; 4], xc: f64, cells: &mut Vec<Cell>) {
    match kind {
        GeneratedKind::Q4 => cells.push(Cell {
            kind: CellKind::Quad4,
            nodes: q.to_vec(),
        }),
        GeneratedKind::T3 => {
            let (t1, t2) = if xc > 0.0 {
                ([q[0], q[1], q[2]], [q[0], q[2], q[3]])
            } else {
                ([q[0], q[1], q[3]], [q[1], q[2], q[3]])
            };
            for t in [t1, t2] {
                cells.push(Cell {
                    kind: CellKind::Tri3,
                    nodes: t.to_vec(),
                });
            }
        }
    }
}

/// The one-node groups: supports (±S/2, 0), load (0, H), notch mouth (±w/2, 0), neutral-axis
/// points (0, H/2) and (±S/2, H/2); with `half`, those at x < 0 are left out.
fn point_groups(spec: &BeamSpec, grid: &Grid, groups: &mut Groups) -> Result<()> {
    let (s2, w2, h) = (0.5 * spec.span, 0.5 * spec.notch_width, spec.height);
    let points = [
        ("support_left", -s2, 0.0),
        ("support_right", s2, 0.0),
        ("load", 0.0, h),
        ("notch_mouth_left", -w2, 0.0),
        ("notch_mouth_right", w2, 0.0),
        ("mid_na", 0.0, 0.5 * h),
        ("support_left_na", -s2, 0.5 * h),
        ("support_right_na", s2, 0.5 * h),
    ];
    for (name, x, y) in points {
        if !(spec.half && x < 0.0) {
            groups
                .nodes
                .insert(name.to_string(), vec![grid.node_at(x, y)?]);
        }
    }
    Ok(())
}

/// The edge groups: `ligament` (centre-line edges from the notch tip y = a up to the top),
/// `top` and `bottom` (the used edges of the top and bottom rows whose midpoint x is outside
/// the notch width), and with load_width > 0 `load_patch` (top edges with |x| ≤ load_width/2).
fn edge_groups(spec: &BeamSpec, grid: &Grid, groups: &mut Groups) {
    let (nx, ny) = (grid.nx(), grid.ny());
    let i0 = grid.find_x(0.0).expect("x = 0 is a grid line");
    let ja = grid
        .find_y(spec.notch_length)
        .expect("y = a is a grid line");
    let ligament: Vec<[usize; 2]> = (ja..ny - 1)
        .map(|j| [grid.node(i0, j), grid.node(i0, j + 1)])
        .collect();
    groups.edges.insert("ligament".into(), ligament);
    let row_edges = |j: usize| -> Vec<[usize; 2]> {
        (0..nx - 1)
            .filter_map(|i| {
                let (p, q) = (grid.node(i, j), grid.node(i + 1, j));
                (p != UNUSED
                    && q != UNUSED
                    && !spec.inside_notch(0.5 * (grid.xs[i] + grid.xs[i + 1]), grid.ys[j]))
                .then_some([p, q])
            })
            .collect()
    };
    groups.edges.insert("top".into(), row_edges(ny - 1));
    let wl = 0.5 * spec.load_width;
    if wl > 0.0 {
        let patch = (0..nx - 1)
            .filter(|&i| grid.xs[i] >= -wl - 1e-9 && grid.xs[i + 1] <= wl + 1e-9)
            .map(|i| [grid.node(i, ny - 1), grid.node(i + 1, ny - 1)])
            .collect();
        groups.edges.insert("load_patch".into(), patch);
    }
    groups.edges.insert("bottom".into(), row_edges(0));
}

/// Generate the notched beam.
pub fn three_point_bending(spec: &BeamSpec) -> Result<Mesh> {
    spec.check()?;
    check_line_count(spec)?;
    let mut grid = Grid::new(spec, all_x_lines(spec), y_lines(spec))?;
    let (nodes, cells) = grid_cells(spec, &mut grid);
    let mut groups = Groups::default();
    point_groups(spec, &grid, &mut groups)?;
    edge_groups(spec, &grid, &mut groups);
    groups
        .cells
        .insert("bulk".into(), (0..cells.len()).collect());
    Ok(Mesh {
        nodes,
        cells,
        groups,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Total length of an edge group.
    fn length_of(mesh: &Mesh, group: &str) -> f64 {
        mesh.groups.edges[group]
            .iter()
            .map(|&[p, q]| {
                let (a, b) = (mesh.nodes[p], mesh.nodes[q]);
                (b[0] - a[0]).hypot(b[1] - a[1])
            })
            .sum()
    }

    /// The top face runs the whole length L (the notch is at the bottom); the bottom face is L
    /// without the notch's mouth, of width w.
    #[test]
    fn top_and_bottom_groups_cover_their_faces() {
        for kind in [GeneratedKind::Q4, GeneratedKind::T3] {
            let spec = BeamSpec {
                h_min: 2.0,
                kind,
                ..BeamSpec::cn5_1()
            };
            let mesh = three_point_bending(&spec).unwrap();
            let top = length_of(&mesh, "top");
            let bottom = length_of(&mesh, "bottom");
            assert!((top - spec.length).abs() < 1e-9, "{kind:?}: top {top}");
            let expected = spec.length - spec.notch_width;
            assert!(
                (bottom - expected).abs() < 1e-9,
                "{kind:?}: bottom {bottom}"
            );
        }
    }
}
