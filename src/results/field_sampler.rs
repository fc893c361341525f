//! Sampling a nodal field at arbitrary points, inside the cell that contains the point, so a
//! displacement jump across the interface is kept (never smeared).
//!
//! For a point x the containing bulk cell is found (a bucket grid over the cell bounding boxes),
//! its local coordinates are computed (T3: barycentric λ; Q4: Newton on the bilinear map
//! x(ξ, η) = Σ N_i(ξ, η) x_i with N_i = ¼(1 + ξ_i ξ)(1 + η_i η)), and the value is
//! u(x) = Σ N_i u_i. The interpolation is linear (T3) or bilinear (Q4) inside the cell, exactly
//! the finite element field.
//!
//! Interface cells arrive from VTK as zero-area quads `[m0, m1, p1, p0]`: nodes 0, 1 lie on the
//! minus face, nodes 2, 3 on the plus face. A bulk cell touching a plus-face node is on the plus
//! side, one touching a minus-face node on the minus side; other cells take the side of their
//! centroid relative to the (straight, vertical) interface line x = x_c. A point on the line
//! belongs to both sides: [`Sampler::sample`] takes the side wanted.

use crate::error::{Error, Result};
use crate::mesh::{CellKind, Mesh};

/// Which face of the interface a sample belongs to.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Side {
    Minus,
    Plus,
    /// The run has no interface.
    None,
}

impl Side {
    pub fn name(self) -> &'static str {
        match self {
            Side::Minus => "minus",
            Side::Plus => "plus",
            Side::None => "none",
        }
    }
}

/// Point location and interpolation on one mesh.
pub struct Sampler<'a> {
    mesh: &'a Mesh,
    /// Side of every cell of `mesh.cells` (interface cells: `Side::None`).
    side: Vec<Side>,
    pub interface: Option<InterfaceLine>,
    /// Interface cells: (cell, [m0, m1], [p0, p1]).
    pub interface_cells: Vec<InterfaceCell>,
    grid: Grid,
    /// Bounding box `[x0, y0, x1, y1]` of every cell of `mesh.cells` (padded by the tolerance):
    /// the cheap rejection before the local-coordinate solve.
    bbox: Vec<[f64; 4]>,
    /// Length scale for tolerances.
    scale: f64,
}

struct Grid {
    x0: f64,
    y0: f64,
    dx: f64,
    dy: f64,
    nx: usize,
    ny: usize,
    cells: Vec<Vec<usize>>,
}

fn area(mesh: &Mesh, nodes: &[usize]) -> f64 {
    let n = nodes.len();
    (0..n)
        .map(|i| {
            let a = mesh.nodes[nodes[i]];
            let b = mesh.nodes[nodes[(i + 1) % n]];
            a[0] * b[1] - b[0] * a[1]
        })
        .sum::<f64>()
        * 0.5
}

/// The interface line: x_c, and the sign of (x − x_c) on the plus side.
pub type InterfaceLine = (f64, f64);

/// An interface cell: (cell, [m0, m1], [p0, p1]).
pub type InterfaceCell = (usize, [usize; 2], [usize; 2]);

/// The bulk cells, and the interface cells: fpz's own, or zero-area quads in the VTK order
/// [m0, m1, p1, p0].
fn split_cells(mesh: &Mesh, scale: f64) -> (Vec<usize>, Vec<InterfaceCell>) {
    let mut bulk = Vec::new();
    let mut interface_cells = Vec::new();
    for (c, cell) in mesh.cells.iter().enumerate() {
        let zero_area =
            cell.nodes.len() == 4 && area(mesh, &cell.nodes).abs() <= 1e-12 * scale * scale;
        match cell.kind {
            CellKind::Interface4 => interface_cells.push((
                c,
                [cell.nodes[0], cell.nodes[1]],
                [cell.nodes[2], cell.nodes[3]],
            )),
            // The VTK order [m0, m1, p1, p0].
            CellKind::Quad4 if zero_area => interface_cells.push((
                c,
                [cell.nodes[0], cell.nodes[1]],
                [cell.nodes[3], cell.nodes[2]],
            )),
            _ => bulk.push(c),
        }
    }
    (bulk, interface_cells)
}

/// The side of every cell and the interface line (x_c, sign of x − x_c on the plus side): a bulk
/// cell touching a face node takes that face's side, the others the side of their centroid.
/// Fails if the interface cells do not lie on one vertical line.
fn sides(
    mesh: &Mesh,
    bulk: &[usize],
    interface_cells: &[InterfaceCell],
    scale: f64,
) -> Result<(Vec<Side>, Option<InterfaceLine>)> {
    let mut side = vec![Side::None; mesh.cells.len()];
    if interface_cells.is_empty() {
        return Ok((side, None));
    }
    let xs: Vec<f64> = interface_cells
        .iter()
        .flat_map(|(_, m, p)| [m[0], m[1], p[0], p[1]])
        .map(|k| mesh.nodes[k][0])
        .collect();
    let xc = xs.iter().sum::<f64>() / xs.len() as f64;
    if xs.iter().any(|x| (x - xc).abs() > 1e-9 * scale) {
        return Err(Error::input(
            "profiles need the interface on one vertical line x = const",
        ));
    }
    let mut face = vec![0i8; mesh.nodes.len()];
    for (_, m, p) in interface_cells {
        for &k in m {
            face[k] = -1;
        }
        for &k in p {
            face[k] = 1;
        }
    }
    let centroid_x = |c: usize| {
        let n = &mesh.cells[c].nodes;
        n.iter().map(|&k| mesh.nodes[k][0]).sum::<f64>() / n.len() as f64
    };
    let mut plus_sign = 0.0;
    for &c in bulk {
        let f = mesh.cells[c]
            .nodes
            .iter()
            .map(|&k| face[k])
            .find(|&f| f != 0);
        side[c] = match f {
            Some(1) => Side::Plus,
            Some(_) => Side::Minus,
            None => continue,
        };
        if plus_sign == 0.0 {
            let s = (centroid_x(c) - xc).signum();
            plus_sign = if side[c] == Side::Plus { s } else { -s };
        }
    }
    if plus_sign == 0.0 {
        plus_sign = 1.0;
    }
    for &c in bulk {
        if side[c] == Side::None {
            side[c] = if (centroid_x(c) - xc) * plus_sign > 0.0 {
                Side::Plus
            } else {
                Side::Minus
            };
        }
    }
    Ok((side, Some((xc, plus_sign))))
}

/// The bounding box `[x0, y0, x1, y1]` of every cell.
fn bounding_boxes(mesh: &Mesh) -> Vec<[f64; 4]> {
    mesh.cells
        .iter()
        .map(|cell| {
            let mut b = [
                f64::INFINITY,
                f64::INFINITY,
                f64::NEG_INFINITY,
                f64::NEG_INFINITY,
            ];
            for &k in &cell.nodes {
                let q = mesh.nodes[k];
                b = [
                    b[0].min(q[0]),
                    b[1].min(q[1]),
                    b[2].max(q[0]),
                    b[3].max(q[1]),
                ];
            }
            b
        })
        .collect()
}

impl<'a> Sampler<'a> {
    /// Builds the locator. Fails if interface cells exist but do not lie on one vertical line.
    pub fn new(mesh: &'a Mesh) -> Result<Self> {
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        for p in &mesh.nodes {
            for c in 0..2 {
                lo[c] = lo[c].min(p[c]);
                hi[c] = hi[c].max(p[c]);
            }
        }
        let scale = (hi[0] - lo[0]).max(hi[1] - lo[1]).max(1e-300);
        let (bulk, interface_cells) = split_cells(mesh, scale);
        let (side, interface) = sides(mesh, &bulk, &interface_cells, scale)?;
        let mut bbox = bounding_boxes(mesh);
        let grid = Grid::new(&bbox, &bulk, lo, hi);
        let pad = 1e-9 * scale;
        for b in &mut bbox {
            *b = [b[0] - pad, b[1] - pad, b[2] + pad, b[3] + pad];
        }
        Ok(Sampler {
            mesh,
            side,
            interface,
            interface_cells,
            grid,
            bbox,
            scale,
        })
    }

    /// True if `x` lies on the interface line (within 1e-9 of the mesh size).
    pub fn on_interface(&self, x: f64) -> bool {
        self.interface
            .is_some_and(|(xc, _)| (x - xc).abs() <= 1e-9 * self.scale)
    }

    /// The side a point off the interface line belongs to.
    pub fn side_of(&self, x: f64) -> Side {
        match self.interface {
            None => Side::None,
            Some((xc, s)) => {
                if (x - xc) * s > 0.0 {
                    Side::Plus
                } else {
                    Side::Minus
                }
            }
        }
    }

    /// The bulk cell containing `p` on `side` and the shape function values at `p` (the first
    /// `nodes.len()` entries; no allocation).
    fn locate(&self, p: [f64; 2], side: Side) -> Option<(usize, [f64; 4])> {
        let tol = 1e-10;
        for &c in self.grid.candidates(p) {
            if side != Side::None && self.side[c] != side {
                continue;
            }
            let b = &self.bbox[c];
            if p[0] < b[0] || p[0] > b[2] || p[1] < b[1] || p[1] > b[3] {
                continue;
            }
            let cell = &self.mesh.cells[c];
            let mut x = [[0.0; 2]; 4];
            for (xi, &k) in x.iter_mut().zip(&cell.nodes) {
                *xi = self.mesh.nodes[k];
            }
            let n = match cell.kind {
                CellKind::Tri3 => tri_weights(&x[..3], p, tol).map(|l| [l[0], l[1], l[2], 0.0]),
                _ => quad_weights(&x, p, tol),
            };
            if let Some(n) = n {
                return Some((c, n));
            }
        }
        None
    }

    /// The field value Σ N_i f_i at `p` on `side`, or `None` outside the mesh.
    pub fn sample(&self, field: &[[f64; 2]], p: [f64; 2], side: Side) -> Option<[f64; 2]> {
        let (c, n) = self.locate(p, side)?;
        let nodes = &self.mesh.cells[c].nodes;
        Some(nodes.iter().zip(n).fold([0.0, 0.0], |s, (&k, n)| {
            [s[0] + n * field[k][0], s[1] + n * field[k][1]]
        }))
    }

    /// The weights w_k of the value at a measured point, f(p) = Σ_k w_k f_k over nodes k, or
    /// `None` outside the mesh. Off the interface line they are the shape functions of the
    /// cell on the point's side; a point on the line takes the mean of the two faces,
    /// w = ½ (N⁻ + N⁺) (one face if the other has no cell there).
    pub fn point_weights(&self, p: [f64; 2]) -> Option<Vec<(usize, f64)>> {
        let face = |side: Side| {
            self.locate(p, side).map(|(c, n)| {
                let nodes = &self.mesh.cells[c].nodes;
                nodes.iter().copied().zip(n).collect::<Vec<_>>()
            })
        };
        if !self.on_interface(p[0]) {
            return face(self.side_of(p[0]));
        }
        match (face(Side::Minus), face(Side::Plus)) {
            (Some(m), Some(q)) => Some(m.into_iter().chain(q).map(|(k, w)| (k, 0.5 * w)).collect()),
            (m, q) => m.or(q),
        }
    }

    /// The interface cell whose y-range holds `y`, with the local coordinate t ∈ [0, 1] from
    /// node 0 to node 1: (cell, [m0, m1], [p0, p1], t).
    pub fn interface_at(&self, y: f64) -> Option<(usize, [usize; 2], [usize; 2], f64)> {
        self.interface_cells.iter().find_map(|&(c, m, p)| {
            let (y0, y1) = (self.mesh.nodes[m[0]][1], self.mesh.nodes[m[1]][1]);
            let t = (y - y0) / (y1 - y0);
            (-1e-12..=1.0 + 1e-12)
                .contains(&t)
                .then_some((c, m, p, t.clamp(0.0, 1.0)))
        })
    }
}

/// Barycentric weights of `p` in the triangle `x`, if inside (within `tol`).
fn tri_weights(x: &[[f64; 2]], p: [f64; 2], tol: f64) -> Option<[f64; 3]> {
    let d = (x[1][0] - x[0][0]) * (x[2][1] - x[0][1]) - (x[2][0] - x[0][0]) * (x[1][1] - x[0][1]);
    if d == 0.0 {
        return None;
    }
    let l1 = ((p[0] - x[0][0]) * (x[2][1] - x[0][1]) - (x[2][0] - x[0][0]) * (p[1] - x[0][1])) / d;
    let l2 = ((x[1][0] - x[0][0]) * (p[1] - x[0][1]) - (p[0] - x[0][0]) * (x[1][1] - x[0][1])) / d;
    let l0 = 1.0 - l1 - l2;
    [l0, l1, l2]
        .iter()
        .all(|&l| l >= -tol)
        .then_some([l0, l1, l2])
}

/// Bilinear shape functions of `p` in the quadrilateral `x` (counter-clockwise), if inside.
/// Newton on x(ξ, η) − p = 0 from the centre; exact in one step for parallelograms.
fn quad_weights(x: &[[f64; 2]], p: [f64; 2], tol: f64) -> Option<[f64; 4]> {
    const XI: [[f64; 2]; 4] = [[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]];
    let shape = |xi: f64, eta: f64| -> [f64; 4] {
        std::array::from_fn(|i| 0.25 * (1.0 + XI[i][0] * xi) * (1.0 + XI[i][1] * eta))
    };
    let (mut xi, mut eta) = (0.0, 0.0);
    for _ in 0..30 {
        let n = shape(xi, eta);
        let mut r = [-p[0], -p[1]];
        let mut j = [[0.0; 2]; 2]; // j[a][b] = ∂x_a/∂ξ_b
        for i in 0..4 {
            let dxi = 0.25 * XI[i][0] * (1.0 + XI[i][1] * eta);
            let deta = 0.25 * XI[i][1] * (1.0 + XI[i][0] * xi);
            for a in 0..2 {
                r[a] += n[i] * x[i][a];
                j[a][0] += dxi * x[i][a];
                j[a][1] += deta * x[i][a];
            }
        }
        let det = j[0][0] * j[1][1] - j[0][1] * j[1][0];
        if det == 0.0 || !det.is_finite() {
            return None;
        }
        let dxi = (j[1][1] * r[0] - j[0][1] * r[1]) / det;
        let deta = (-j[1][0] * r[0] + j[0][0] * r[1]) / det;
        xi -= dxi;
        eta -= deta;
        if dxi.abs() + deta.abs() < 1e-13 {
            break;
        }
        if xi.abs() > 10.0 || eta.abs() > 10.0 {
            return None;
        }
    }
    (xi.abs() <= 1.0 + tol && eta.abs() <= 1.0 + tol).then(|| shape(xi, eta))
}

impl Grid {
    /// The grid over `[lo, hi]` holding the cells `bulk`, binned by their bounding boxes
    /// `bbox` (`[x0, y0, x1, y1]` per cell of the mesh).
    fn new(bbox: &[[f64; 4]], bulk: &[usize], lo: [f64; 2], hi: [f64; 2]) -> Self {
        let n = (bulk.len() as f64).sqrt().ceil().max(1.0) as usize;
        let (w, h) = ((hi[0] - lo[0]).max(1e-12), (hi[1] - lo[1]).max(1e-12));
        let aspect = (w / h).sqrt();
        let nx = ((n as f64 * aspect).ceil() as usize).clamp(1, 4096);
        let ny = ((n as f64 / aspect).ceil() as usize).clamp(1, 4096);
        let (dx, dy) = (w / nx as f64, h / ny as f64);
        let mut cells = vec![Vec::new(); nx * ny];
        let pad = 1e-9 * w.max(h);
        for &c in bulk {
            let [x0, y0, x1, y1] = bbox[c];
            let ix = |x: f64| (((x - lo[0]) / dx).floor().max(0.0) as usize).min(nx - 1);
            let iy = |y: f64| (((y - lo[1]) / dy).floor().max(0.0) as usize).min(ny - 1);
            for j in iy(y0 - pad)..=iy(y1 + pad) {
                for i in ix(x0 - pad)..=ix(x1 + pad) {
                    cells[j * nx + i].push(c);
                }
            }
        }
        Grid {
            x0: lo[0],
            y0: lo[1],
            dx,
            dy,
            nx,
            ny,
            cells,
        }
    }

    fn candidates(&self, p: [f64; 2]) -> &[usize] {
        let fx = (p[0] - self.x0) / self.dx;
        let fy = (p[1] - self.y0) / self.dy;
        if !(fx > -1e-6 && fy > -1e-6 && fx < self.nx as f64 + 1e-6 && fy < self.ny as f64 + 1e-6) {
            return &[];
        }
        let i = (fx.floor().max(0.0) as usize).min(self.nx - 1);
        let j = (fy.floor().max(0.0) as usize).min(self.ny - 1);
        &self.cells[j * self.nx + i]
    }
}
