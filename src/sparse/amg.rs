//! Smoothed-aggregation algebraic multigrid (Vaněk, Mandel & Brezina 1996) as the
//! preconditioner M⁻¹ of a Krylov solve (`gmres`), for systems too large to factor: the
//! tangent of a bonded lattice of a million disks has a Cholesky factor of several GB, its
//! hierarchy here a fraction of the matrix.
//!
//! **Levels.** A₀ = A; for each level, aggregates of strongly coupled nodes and the tentative
//! prolongator P_tent carrying the rigid motions (`aggregation`), smoothed by one damped
//! Jacobi step
//!
//!   P = (I − ω D⁻¹ A) P_tent,   ω = 4 / (3 ρ(D⁻¹A)),
//!
//! and the Galerkin operator A_c = Pᵀ A P; until a level has at most [`COARSEST`] unknowns
//! (or coarsening stalls), which is factored (`SparseSolver`: LLᵀ, LDLᵀ, LU).
//!
//! **Cycle.** One V-cycle from x = 0: on each level a Chebyshev smoother of degree
//! [`DEGREE`] on D⁻¹A over [ρ/[`CHEBYSHEV_RATIO`], [`CHEBYSHEV_UPPER`] ρ] (Adams, Brezina,
//! Hu & Tuminaro 2003) before and after the coarse correction x += P A_c⁻¹ Pᵀ (b − A x). The
//! smoother is a polynomial in D⁻¹A, the same before and after, so the cycle is a symmetric
//! operator; every step is a product of rows (`csr`), so the result does not depend on the
//! number of threads. ρ(D⁻¹A) is estimated by [`POWER_STEPS`] power iterations from a fixed
//! vector.

use super::aggregation::{aggregate, strong_graph, tentative, Nodes};
use super::csr::{dot, Csr, CsrRef, Index};
use super::{SparseSolver, Structure};
use crate::error::Result;
use faer::sparse::{SparseColMatRef, SymbolicSparseColMatRef};

/// A level with at most this many unknowns is factored.
pub const COARSEST: usize = 1000;
/// Coarsening stops when a level keeps more than this fraction of the unknowns above it.
const STALLED_COARSENING: f64 = 0.8;
/// The most levels.
const MAX_LEVELS: usize = 12;
/// The Chebyshev smoother's degree and interval.
pub const DEGREE: usize = 3;
const CHEBYSHEV_RATIO: f64 = 30.0;
const CHEBYSHEV_UPPER: f64 = 1.1;
/// Power iterations of the spectral-radius estimate.
const POWER_STEPS: usize = 15;

/// The smoother of one level: the inverses of A's node blocks D_I (block Jacobi: a disk's
/// u_x, u_y and θ are coupled through its contacts' shear), and ρ(D⁻¹A); the point
/// diagonal's 1/|a_ii| and ρ for the prolongator's smoothing.
struct Smoother {
    block_ptr: Vec<usize>,
    block_inverse: Vec<f64>,
    rho: f64,
    inv_diagonal: Vec<f64>,
    rho_point: f64,
}

impl Smoother {
    /// r ← D⁻¹ r, node block by node block.
    fn apply_blocks(&self, r: &mut [f64]) {
        let mut at = 0;
        for w in self.block_ptr.windows(2) {
            let (s, m) = (w[0], w[1] - w[0]);
            let mut local = [0.0f64; MAX_BLOCK];
            local[..m].copy_from_slice(&r[s..s + m]);
            for i in 0..m {
                let row = &self.block_inverse[at + i * m..at + (i + 1) * m];
                r[s + i] = row.iter().zip(&local[..m]).map(|(a, b)| a * b).sum();
            }
            at += m * m;
        }
    }
}

/// The largest node block inverted whole (larger blocks are inverted by their diagonal).
const MAX_BLOCK: usize = 6;

/// One level below the finest: the transfer from it to the level above (P; the restriction
/// is Pᵀ, applied by scattering P's rows), its operator and smoother (none on the coarsest,
/// which is factored).
struct Level {
    p: Csr,
    a: Csr,
    smoother: Option<Smoother>,
}

/// The hierarchy of A; the finest level's A is the caller's (passed to [`Amg::apply`]).
pub struct Amg {
    fine: Smoother,
    levels: Vec<Level>,
    coarsest: SparseSolver,
}

/// What the hierarchy holds, for reports.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Summary {
    /// Unknowns per level, finest first.
    pub unknowns: Vec<usize>,
    /// Σ nnz(A_l) / nnz(A₀).
    pub operator_complexity: f64,
    /// Bytes of the levels' matrices (P, A_c).
    pub bytes: usize,
}

impl Amg {
    /// The hierarchy of the symmetric `a` (read by rows) whose unknowns are grouped in `nodes`,
    /// with the near-null space `b` (n × k, row-major).
    pub fn new<I: Index>(a: CsrRef<'_, I>, nodes: Nodes, b: &[f64], k: usize) -> Result<Amg> {
        let fine = smoother(a, &nodes);
        let mut levels: Vec<Level> = Vec::new();
        let (mut nodes, mut b) = (nodes, b.to_vec());
        loop {
            let above = levels.last().map_or(a.rows, |l| l.a.rows);
            if above <= COARSEST || levels.len() + 1 >= MAX_LEVELS {
                break;
            }
            let level = match levels.last() {
                None => coarsen(a, &fine, &nodes, &b, k),
                Some(last) => {
                    let smooth = last
                        .smoother
                        .as_ref()
                        .expect("levels above the last smooth");
                    coarsen(last.a.as_ref(), smooth, &nodes, &b, k)
                }
            };
            let (mut level, coarse_nodes, coarse_b) = level;
            if level.a.rows as f64 > STALLED_COARSENING * above as f64 {
                break;
            }
            level.smoother = Some(smoother(level.a.as_ref(), &coarse_nodes));
            levels.push(level);
            (nodes, b) = (coarse_nodes, coarse_b);
        }
        if let Some(last) = levels.last_mut() {
            last.smoother = None;
        }
        // The coarsest level is factored (A itself when it is already small).
        let coarsest = match levels.last() {
            Some(last) => factor(last.a.as_ref())?,
            None => factor(a)?,
        };
        Ok(Amg {
            fine,
            levels,
            coarsest,
        })
    }

    /// The unknowns per level, the operator complexity and the bytes held.
    pub fn summary(&self, fine_nnz: usize, fine_rows: usize) -> Summary {
        let mut unknowns = vec![fine_rows];
        unknowns.extend(self.levels.iter().map(|l| l.a.rows));
        let coarse: usize = self.levels.iter().map(|l| l.a.nnz()).sum();
        Summary {
            unknowns,
            operator_complexity: (fine_nnz + coarse) as f64 / fine_nnz.max(1) as f64,
            bytes: (self.levels.iter())
                .map(|l| l.p.bytes() + l.a.bytes())
                .sum(),
        }
    }

    /// x ← M⁻¹ x: one V-cycle for A y = x from y = 0 (`a` is the finest A, as given to
    /// [`Amg::new`]).
    pub fn apply<I: Index>(&self, a: CsrRef<'_, I>, x: &mut [f64]) -> Result<()> {
        let b = x.to_vec();
        self.cycle(0, a, &b, x)
    }

    /// y = (level `l`'s V-cycle) b, with `a` level l's operator.
    fn cycle<I: Index>(&self, l: usize, a: CsrRef<'_, I>, b: &[f64], y: &mut [f64]) -> Result<()> {
        if self.levels.is_empty() {
            y.copy_from_slice(b);
            return self.coarsest.solve_in_place(y, 1);
        }
        let smoother = if l == 0 {
            &self.fine
        } else {
            self.levels[l - 1]
                .smoother
                .as_ref()
                .expect("a smoothed level")
        };
        y.iter_mut().for_each(|v| *v = 0.0);
        chebyshev(a, smoother, b, y, true);
        let mut r = vec![0.0; a.rows];
        a.residual(b, y, &mut r);
        let below = &self.levels[l];
        let mut rc = vec![0.0; below.a.rows];
        below.p.as_ref().multiply_transposed(&r, &mut rc);
        let mut yc = vec![0.0; rc.len()];
        if l + 1 == self.levels.len() {
            yc.copy_from_slice(&rc);
            self.coarsest.solve_in_place(&mut yc, 1)?;
        } else {
            self.cycle(l + 1, below.a.as_ref(), &rc, &mut yc)?;
        }
        below.p.as_ref().multiply(&yc, &mut r);
        y.iter_mut().zip(&r).for_each(|(y, c)| *y += c);
        chebyshev(a, smoother, b, y, false);
        Ok(())
    }
}

/// The next level below `a`: its transfer, operator, nodes and near-null space.
fn coarsen<I: Index>(
    a: CsrRef<'_, I>,
    smooth: &Smoother,
    nodes: &Nodes,
    b: &[f64],
    k: usize,
) -> (Level, Nodes, Vec<f64>) {
    let graph = strong_graph(a, nodes);
    let (agg, count) = aggregate(&graph);
    drop(graph);
    let (p_tent, coarse_nodes, coarse_b) = tentative(nodes, &agg, count, b, k);
    // P = P_tent − ω D⁻¹ (A P_tent): A's diagonal is stored, so A P_tent's pattern holds
    // P_tent's.
    let omega = 4.0 / (3.0 * smooth.rho_point);
    let mut p = a.product(p_tent.as_ref());
    for i in 0..p.rows {
        let scale = omega * smooth.inv_diagonal[i];
        let range = p.ptr[i]..p.ptr[i + 1];
        p.val[range.clone()].iter_mut().for_each(|v| *v *= -scale);
        let (tc, tv) = p_tent.as_ref().row(i);
        for (j, v) in tc.iter().zip(tv) {
            let at = p.idx[range.clone()]
                .binary_search(j)
                .expect("A P_tent holds P_tent's pattern");
            p.val[p.ptr[i] + at] += v;
        }
    }
    drop(p_tent);
    let ap = a.product(p.as_ref());
    let coarse = p.as_ref().transpose().as_ref().product(ap.as_ref());
    let level = Level {
        p,
        a: coarse,
        smoother: None,
    };
    (level, coarse_nodes, coarse_b)
}

/// The block and point inverses of A's diagonal and the power-iteration estimates of ρ(D⁻¹A)
/// for each.
fn smoother<I: Index>(a: CsrRef<'_, I>, nodes: &Nodes) -> Smoother {
    let diagonal = a.diagonal();
    let inv_diagonal: Vec<f64> = (diagonal.iter())
        .map(|d| if *d != 0.0 { 1.0 / d.abs() } else { 0.0 })
        .collect();
    let (block_ptr, block_inverse) = block_inverses(a, nodes, &inv_diagonal);
    let mut s = Smoother {
        block_ptr,
        block_inverse,
        rho: 1.0,
        inv_diagonal,
        rho_point: 1.0,
    };
    s.rho = spectral_radius(a, |r| s.apply_blocks(r));
    let inv = &s.inv_diagonal;
    s.rho_point = spectral_radius(a, |r| r.iter_mut().zip(inv).for_each(|(v, d)| *v *= d));
    s
}

/// Each node's block of A, inverted (row-major); a singular block, or one larger than
/// [`MAX_BLOCK`], by its diagonal.
fn block_inverses<I: Index>(
    a: CsrRef<'_, I>,
    nodes: &Nodes,
    inv_diagonal: &[f64],
) -> (Vec<usize>, Vec<f64>) {
    let mut ptr = Vec::with_capacity(nodes.ptr.len());
    let mut inverse = Vec::new();
    for w in nodes.ptr.windows(2) {
        let (s, e) = (w[0], w[1]);
        if e - s > MAX_BLOCK {
            // Split into single unknowns.
            ptr.extend(s..e);
            inverse.extend_from_slice(&inv_diagonal[s..e]);
            continue;
        }
        ptr.push(s);
        let m = e - s;
        let mut block = nalgebra::DMatrix::<f64>::zeros(m, m);
        for i in s..e {
            let (cols, vals) = a.row(i);
            for (j, v) in cols.iter().zip(vals) {
                if (s..e).contains(&j.get()) {
                    block[(i - s, j.get() - s)] = *v;
                }
            }
        }
        match block
            .clone()
            .try_inverse()
            .filter(|b| b.iter().all(|v| v.is_finite()))
        {
            Some(inv) => (0..m).for_each(|i| (0..m).for_each(|j| inverse.push(inv[(i, j)]))),
            None => (0..m).for_each(|i| {
                (0..m).for_each(|j| inverse.push(if i == j { inv_diagonal[s + i] } else { 0.0 }))
            }),
        }
    }
    ptr.push(a.rows);
    (ptr, inverse)
}

/// ρ(D⁻¹A) by [`POWER_STEPS`] power iterations from a fixed vector (`d_inv` applies D⁻¹ in
/// place).
fn spectral_radius<I: Index>(a: CsrRef<'_, I>, d_inv: impl Fn(&mut [f64])) -> f64 {
    // A fixed start with every component nonzero: 1 + (i mod 7)/7.
    let mut x: Vec<f64> = (0..a.rows).map(|i| 1.0 + (i % 7) as f64 / 7.0).collect();
    let mut y = vec![0.0; a.rows];
    let mut rho = 0.0;
    for _ in 0..POWER_STEPS {
        let norm = dot(&x, &x).sqrt();
        if norm == 0.0 {
            break;
        }
        x.iter_mut().for_each(|v| *v /= norm);
        a.multiply(&x, &mut y);
        d_inv(&mut y);
        rho = dot(&y, &y).sqrt();
        std::mem::swap(&mut x, &mut y);
    }
    rho.max(f64::MIN_POSITIVE)
}

/// [`DEGREE`] steps of Chebyshev iteration for A y = b preconditioned by D (Saad 2003,
/// Algorithm 12.1) on [ρ/[`CHEBYSHEV_RATIO`], [`CHEBYSHEV_UPPER`] ρ]; `from_zero` when y = 0.
fn chebyshev<I: Index>(a: CsrRef<'_, I>, s: &Smoother, b: &[f64], y: &mut [f64], from_zero: bool) {
    let upper = CHEBYSHEV_UPPER * s.rho;
    let lower = s.rho / CHEBYSHEV_RATIO;
    let (theta, delta) = (0.5 * (upper + lower), 0.5 * (upper - lower));
    let sigma = theta / delta;
    let mut rho = 1.0 / sigma;
    let mut r = vec![0.0; a.rows];
    if from_zero {
        r.copy_from_slice(b);
    } else {
        a.residual(b, y, &mut r);
    }
    s.apply_blocks(&mut r);
    let mut d: Vec<f64> = r.iter().map(|v| v / theta).collect();
    for step in 1..=DEGREE {
        y.iter_mut().zip(&d).for_each(|(y, d)| *y += d);
        if step == DEGREE {
            break;
        }
        a.residual(b, y, &mut r);
        s.apply_blocks(&mut r);
        let rho_next = 1.0 / (2.0 * sigma - rho);
        d.iter_mut()
            .zip(&r)
            .for_each(|(d, r)| *d = rho_next * rho * *d + 2.0 * rho_next / delta * r);
        rho = rho_next;
    }
}

/// The coarsest level's factorization (its A is symmetric: rows are columns).
fn factor<I: Index>(a: CsrRef<'_, I>) -> Result<SparseSolver> {
    let idx: Vec<usize> = a.idx.iter().map(|j| j.get()).collect();
    let pattern = SymbolicSparseColMatRef::new_checked(a.rows, a.cols, a.ptr, None, &idx);
    let mut solver = SparseSolver::new(pattern, 1)?;
    solver.factor(SparseColMatRef::new(pattern, a.val), Structure::Symmetric)?;
    Ok(solver)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sparse::gmres;

    /// A 2D spring lattice (unknowns u_x, u_y per node on an m × m square grid with diagonal
    /// springs, the left column held by stiff springs), its rigid-motion near-null space.
    fn lattice(m: usize) -> (Csr, Nodes, Vec<f64>) {
        let node = |i: usize, j: usize| i * m + j;
        let n = 2 * m * m;
        let mut dense_rows: Vec<std::collections::BTreeMap<u32, f64>> = vec![Default::default(); n];
        let mut spring = |a: usize, b: usize, dir: [f64; 2], k: f64| {
            let len = dir[0].hypot(dir[1]);
            let e = [dir[0] / len, dir[1] / len];
            for (p, sp) in [(a, 1.0), (b, -1.0)] {
                for (q, sq) in [(a, 1.0), (b, -1.0)] {
                    for r in 0..2 {
                        for c in 0..2 {
                            *dense_rows[2 * p + r].entry((2 * q + c) as u32).or_default() +=
                                sp * sq * k * e[r] * e[c];
                        }
                    }
                }
            }
        };
        for i in 0..m {
            for j in 0..m {
                if j + 1 < m {
                    spring(node(i, j), node(i, j + 1), [1.0, 0.0], 1.0);
                }
                if i + 1 < m {
                    spring(node(i, j), node(i + 1, j), [0.0, 1.0], 1.0);
                }
                if i + 1 < m && j + 1 < m {
                    spring(node(i, j), node(i + 1, j + 1), [1.0, 1.0], 0.5);
                    spring(node(i, j + 1), node(i + 1, j), [-1.0, 1.0], 0.5);
                }
            }
        }
        for i in 0..m {
            for c in 0..2 {
                let e = 2 * node(i, 0) + c;
                *dense_rows[e].entry(e as u32).or_default() += 10.0;
            }
        }
        let mut a = Csr {
            rows: n,
            cols: n,
            ptr: vec![0],
            ..Default::default()
        };
        for row in dense_rows {
            for (j, v) in row {
                a.idx.push(j);
                a.val.push(v);
            }
            a.ptr.push(a.idx.len());
        }
        let mut b = vec![0.0; n * 3];
        for i in 0..m {
            for j in 0..m {
                let (x, y) = (j as f64, i as f64);
                let p = node(i, j);
                b[6 * p..6 * p + 6].copy_from_slice(&[1.0, 0.0, -y, 0.0, 1.0, x]);
            }
        }
        let nodes = Nodes {
            ptr: (0..=m * m).map(|p| 2 * p).collect(),
        };
        (a, nodes, b)
    }

    /// On a 120 × 120 lattice (28 800 unknowns, three levels below) GMRES preconditioned by
    /// the V-cycle reaches 1e-10 in far fewer iterations than the lattice's width (an
    /// unpreconditioned Krylov method needs O(width) of them), and the solution satisfies
    /// A x = b.
    #[test]
    fn the_v_cycle_preconditions_a_spring_lattice() {
        let (a, nodes, b) = lattice(120);
        let amg = Amg::new(a.as_ref(), nodes, &b, 3).unwrap();
        let s = amg.summary(a.nnz(), a.rows);
        assert!(s.unknowns.len() >= 3, "{s:?}");
        assert!(s.operator_complexity < 1.6, "{s:?}");
        let rhs: Vec<f64> = (0..a.rows)
            .map(|i| ((i * 7919) % 13) as f64 - 6.0)
            .collect();
        let mut x = vec![0.0; a.rows];
        let settings = gmres::Settings {
            tolerance: 1e-10,
            accept: 1e-10,
            restart: 40,
            max_iterations: 200,
        };
        let solved = gmres::solve(
            |x, y| a.as_ref().multiply(x, y),
            |v| amg.apply(a.as_ref(), v),
            &rhs,
            &mut x,
            settings,
        )
        .unwrap();
        assert!(solved.iterations <= 40, "{solved:?}");
        let mut ax = vec![0.0; a.rows];
        a.as_ref().multiply(&x, &mut ax);
        let err: f64 = ax
            .iter()
            .zip(&rhs)
            .map(|(p, q)| (p - q).powi(2))
            .sum::<f64>()
            .sqrt();
        assert!(err <= 1e-9 * dot(&rhs, &rhs).sqrt(), "{err}");
    }

    /// The hierarchy and a V-cycle give the same bits on one thread and on two.
    #[test]
    fn the_v_cycle_does_not_depend_on_the_thread_count() {
        let (a, nodes, b) = lattice(60);
        let ptr = nodes.ptr.clone();
        let rhs: Vec<f64> = (0..a.rows).map(|i| ((i * 31) % 17) as f64 - 8.0).collect();
        let cycle = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            pool.install(|| {
                let amg = Amg::new(a.as_ref(), Nodes { ptr: ptr.clone() }, &b, 3).unwrap();
                let mut x = rhs.clone();
                amg.apply(a.as_ref(), &mut x).unwrap();
                x
            })
        };
        let (one, two) = (cycle(1), cycle(2));
        assert!(one
            .iter()
            .zip(&two)
            .all(|(p, q)| p.to_bits() == q.to_bits()));
    }
}
