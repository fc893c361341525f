//! Sparse linear solves with faer: the symbolic analysis (fill-reducing ordering, elimination
//! tree) is computed once per sparsity pattern and reused for every numeric factorization.
//!
//! Order of attempts: LLᵀ (Cholesky) for the SPD elastic system; LDLᵀ for symmetric indefinite
//! tangents (softening); LU when LDLᵀ meets a zero pivot or gives a non-finite result, or when
//! the matrix is unsymmetric (friction, mixed-mode damage). LU is several times slower, so it
//! stays the fallback.

use crate::error::{Error, Result};
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::cholesky::ldlt::factor::LdltRegularization;
use faer::perm::PermRef;
use faer::sparse::linalg::cholesky::supernodal::SupernodalLltRef;
use faer::sparse::linalg::cholesky::{
    factorize_symbolic_cholesky, CholeskySymbolicParams, LdltRef, LltRef, SymbolicCholesky,
    SymbolicCholeskyRaw, SymmetricOrdering,
};
use faer::sparse::linalg::solvers::{Lu, SymbolicLu};
use faer::sparse::{SparseColMatRef, SymbolicSparseColMatRef};
use faer::{Conj, Mat, Par, Side};

pub mod aggregation;
pub mod amg;
pub mod csr;
pub mod gmres;

/// Which factorization the last `factor` call used.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Method {
    Llt,
    Ldlt,
    Lu,
}

/// What the caller knows about the matrix.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Structure {
    /// Symmetric positive definite (linear elastic stiffness).
    Spd,
    /// Symmetric, possibly indefinite (softening tangent).
    Symmetric,
    /// Unsymmetric (friction, unsymmetric law tangents).
    General,
}

enum Numeric {
    None,
    Cholesky { values: Vec<f64>, ldlt: bool },
    Lu(Box<Lu<usize, f64>>),
}

/// A reusable sparse solver for one sparsity pattern.
pub struct SparseSolver {
    n: usize,
    par: Par,
    cholesky: Option<SymbolicCholesky<usize>>,
    lu: Option<SymbolicLu<usize>>,
    numeric: Numeric,
    method: Option<Method>,
}

/// Below this many unknowns the sparse Cholesky factorization and its solves use one thread:
/// up to the largest mesh measured (1 M dofs) a second thread never made them faster (see
/// `with_ordering`).
pub const SEQUENTIAL_BELOW: usize = 2_000_000;

/// faer's high-level solvers read one global parallelism setting; fpz passes it explicitly to
/// the low-level calls and sets the global one to match, so both agree.
pub fn parallelism(threads: usize) -> Par {
    let par = if threads <= 1 {
        Par::Seq
    } else {
        Par::rayon(threads)
    };
    faer::set_global_parallelism(par);
    par
}

/// AMD of a pattern whose consecutive unknowns with identical columns (the two dofs of a
/// node) are merged first: the ordering of the node graph, each node's unknowns kept
/// together, at a quarter of the entries (AMD would find the same indistinguishable
/// unknowns, after reading the whole graph).
fn compressed_amd(pattern: SymbolicSparseColMatRef<'_, usize>) -> Result<Vec<usize>> {
    let n = pattern.nrows();
    let (cp, ri) = (pattern.col_ptr(), pattern.row_idx());
    let column = |j: usize| &ri[cp[j]..cp[j + 1]];
    // group[i]: the group of unknown i; first[g]: its first unknown.
    let mut group = vec![0usize; n];
    let mut first = Vec::with_capacity(n);
    for j in 0..n {
        if j > 0 && column(j) == column(j - 1) {
            group[j] = group[j - 1];
        } else {
            group[j] = first.len();
            first.push(j);
        }
    }
    let m = first.len();
    first.push(n);
    // The group graph: rows of each group's first column, mapped to groups (sorted, since
    // groups are runs of consecutive unknowns).
    let (mut gp, mut gi) = (Vec::with_capacity(m + 1), Vec::new());
    gp.push(0);
    for &f in &first[..m] {
        let start = gi.len();
        for &i in column(f) {
            if gi.len() == start || gi[gi.len() - 1] != group[i] {
                gi.push(group[i]);
            }
        }
        gp.push(gi.len());
    }
    let graph = SymbolicSparseColMatRef::new_checked(m, m, &gp, None, &gi);
    let (mut order, mut inv) = (vec![0usize; m], vec![0usize; m]);
    let mut buf = MemBuffer::new(faer::sparse::linalg::amd::order_maybe_unsorted_scratch::<
        usize,
    >(m, gi.len()));
    faer::sparse::linalg::amd::order_maybe_unsorted(
        &mut order,
        &mut inv,
        graph,
        Default::default(),
        MemStack::new(&mut buf),
    )
    .map_err(|e| Error::Numerical(format!("AMD ordering failed: {e:?}")))?;
    Ok(order
        .into_iter()
        .flat_map(|g| first[g]..first[g + 1])
        .collect())
}

fn singular(detail: &str) -> Error {
    Error::Numerical(format!(
        "the stiffness matrix is singular ({detail}): rigid-body motion — add supports, or check that every part of the mesh is connected to a support"
    ))
}

impl SparseSolver {
    /// The symbolic analysis in AMD order ([`compressed_amd`]).
    pub fn new(pattern: SymbolicSparseColMatRef<'_, usize>, threads: usize) -> Result<Self> {
        Self::with_last(pattern, threads, &[])
    }

    /// As [`SparseSolver::new`], with the unknowns `last` eliminated after all others, in the
    /// order given; the others keep their order in AMD ([`compressed_amd`]). With
    /// K = [K_BB K_BI; K_IB K_II] (I = `last`) the factor is L = [L_BB 0; L_IB L_II] and
    ///   L_II L_IIᵀ = K_II − K_IB K_BB⁻¹ K_BI,
    /// the Schur complement on I, which [`SparseSolver::trailing_factor`] returns. When I
    /// separates the mesh (the interface cuts the beam in two) this order costs about what
    /// AMD's does.
    pub fn with_last(
        pattern: SymbolicSparseColMatRef<'_, usize>,
        threads: usize,
        last: &[usize],
    ) -> Result<Self> {
        let n = pattern.nrows();
        let amd = compressed_amd(pattern)?;
        let mut is_last = vec![false; n];
        last.iter().for_each(|&i| is_last[i] = true);
        let mut fwd: Vec<usize> = amd.into_iter().filter(|&i| !is_last[i]).collect();
        fwd.extend_from_slice(last);
        let mut inv = vec![0usize; n];
        fwd.iter().enumerate().for_each(|(k, &i)| inv[i] = k);
        let perm = PermRef::new_checked(&fwd, &inv, n);
        Self::with_ordering(pattern, threads, SymmetricOrdering::Custom(perm))
    }

    fn with_ordering(
        pattern: SymbolicSparseColMatRef<'_, usize>,
        threads: usize,
        ordering: SymmetricOrdering<'_, usize>,
    ) -> Result<Self> {
        let par = parallelism(threads);
        // faer parallelizes a supernodal factorization inside its dense blocks only; on 2D
        // meshes those are small, and up to the largest mesh measured the second thread never
        // made it faster (52 k dofs 0.11 s alone, 0.24 s with two threads; 204 k 0.41 / 0.74 s;
        // 1 M half model 7.1 / 7.2 s, full beam 3.3 / 4.9 s).
        let par = if pattern.nrows() < SEQUENTIAL_BELOW {
            Par::Seq
        } else {
            par
        };
        let cholesky = factorize_symbolic_cholesky(
            pattern,
            Side::Lower,
            ordering,
            CholeskySymbolicParams::default(),
        )
        .map_err(|e| Error::Numerical(format!("symbolic Cholesky analysis failed: {e:?}")))?;
        Ok(SparseSolver {
            n: pattern.nrows(),
            par,
            cholesky: Some(cholesky),
            lu: None,
            numeric: Numeric::None,
            method: None,
        })
    }

    pub fn method(&self) -> Option<Method> {
        self.method
    }

    /// Number of stored values of the factor (L for Cholesky/LDLᵀ), for memory reports.
    pub fn factor_len(&self) -> usize {
        match &self.numeric {
            Numeric::Cholesky { values, .. } => values.len(),
            _ => self.cholesky.as_ref().map_or(0, |c| c.len_val()),
        }
    }

    /// Numeric factorization of `a` (which must have the pattern given to `new`).
    pub fn factor(
        &mut self,
        a: SparseColMatRef<'_, usize, f64>,
        structure: Structure,
    ) -> Result<Method> {
        if structure != Structure::General {
            if let Some(m) = self.try_cholesky(a, structure == Structure::Symmetric)? {
                self.method = Some(m);
                return Ok(m);
            }
            if structure == Structure::Spd {
                return Err(singular(
                    "a non-positive pivot in the Cholesky factorization",
                ));
            }
        }
        self.factor_lu(a)?;
        self.method = Some(Method::Lu);
        Ok(Method::Lu)
    }

    /// LLᵀ, or LDLᵀ when `indefinite`; `Ok(None)` when the pivots say to try the next method.
    fn try_cholesky(
        &mut self,
        a: SparseColMatRef<'_, usize, f64>,
        indefinite: bool,
    ) -> Result<Option<Method>> {
        let sym = self.cholesky.as_ref().expect("symbolic analysis exists");
        let mut values = match std::mem::replace(&mut self.numeric, Numeric::None) {
            Numeric::Cholesky { values, .. } => values,
            _ => Vec::new(),
        };
        values.resize(sym.len_val(), 0.0);
        let par = self.par;
        let ok = if indefinite {
            let scratch = sym.factorize_numeric_ldlt_scratch::<f64>(par, Default::default());
            let mut buf = MemBuffer::new(scratch);
            sym.factorize_numeric_ldlt(
                &mut values,
                a,
                Side::Lower,
                LdltRegularization::default(),
                par,
                MemStack::new(&mut buf),
                Default::default(),
            )
            .is_ok()
        } else {
            let scratch = sym.factorize_numeric_llt_scratch::<f64>(par, Default::default());
            let mut buf = MemBuffer::new(scratch);
            sym.factorize_numeric_llt(
                &mut values,
                a,
                Side::Lower,
                Default::default(),
                par,
                MemStack::new(&mut buf),
                Default::default(),
            )
            .is_ok()
        };
        let finite = values.iter().all(|v| v.is_finite());
        self.numeric = Numeric::Cholesky {
            values,
            ldlt: indefinite,
        };
        if ok && finite {
            Ok(Some(if indefinite {
                Method::Ldlt
            } else {
                Method::Llt
            }))
        } else {
            self.numeric = Numeric::None;
            Ok(None)
        }
    }

    fn factor_lu(&mut self, a: SparseColMatRef<'_, usize, f64>) -> Result<()> {
        if self.lu.is_none() {
            self.lu =
                Some(SymbolicLu::try_new(a.symbolic()).map_err(|e| {
                    Error::Numerical(format!("symbolic LU analysis failed: {e:?}"))
                })?);
        }
        let sym = self.lu.clone().expect("just set");
        let lu = Lu::try_new_with_symbolic(sym, a)
            .map_err(|e| singular(&format!("LU factorization failed: {e:?}")))?;
        self.numeric = Numeric::Lu(Box::new(lu));
        Ok(())
    }

    /// The last `m` rows and columns of the LLᵀ factor in the elimination order, as a dense
    /// lower triangle (for a solver made by [`SparseSolver::with_last`]: L_II, rows and
    /// columns in the order of `last`). None unless the last factorization was LLᵀ.
    pub fn trailing_factor(&self, m: usize) -> Option<Mat<f64>> {
        let (
            Numeric::Cholesky {
                values,
                ldlt: false,
            },
            Some(sym),
        ) = (&self.numeric, &self.cholesky)
        else {
            return None;
        };
        let first = self.n - m;
        let mut l = Mat::<f64>::zeros(m, m);
        match sym.raw() {
            SymbolicCholeskyRaw::Simplicial(s) => {
                let (cp, ri) = (s.col_ptr(), s.row_idx());
                for j in first..self.n {
                    for p in cp[j]..cp[j + 1] {
                        if ri[p] >= j {
                            l[(ri[p] - first, j - first)] = values[p];
                        }
                    }
                }
            }
            SymbolicCholeskyRaw::Supernodal(s) => {
                let factor = SupernodalLltRef::<usize, f64>::new(s, values);
                for k in 0..s.n_supernodes() {
                    let (start, end) = (s.supernode_begin()[k], s.supernode_end()[k]);
                    if end <= first {
                        continue;
                    }
                    // Rows of a supernode: its diagonal block start..end, then `pattern`.
                    let node = factor.supernode(k);
                    let (val, pattern) = (node.val(), node.pattern());
                    for j in start.max(first)..end {
                        let c = j - start;
                        for r in j..end {
                            l[(r - first, j - first)] = val[(r - start, c)];
                        }
                        for (t, &r) in pattern.iter().enumerate() {
                            l[(r - first, j - first)] = val[(end - start + t, c)];
                        }
                    }
                }
            }
        }
        Some(l)
    }

    /// Solve A x = b in place for each column of `rhs` (n × k, column-major).
    pub fn solve_in_place(&self, rhs: &mut [f64], k: usize) -> Result<()> {
        assert_eq!(rhs.len(), self.n * k);
        let mat = faer::MatMut::from_column_major_slice_mut(rhs, self.n, k);
        let par = self.par;
        match &self.numeric {
            Numeric::None => {
                return Err(Error::Numerical(
                    "solve before a successful factorization".into(),
                ))
            }
            Numeric::Cholesky { values, ldlt } => {
                let sym = self.cholesky.as_ref().expect("symbolic analysis exists");
                let mut buf = MemBuffer::new(sym.solve_in_place_scratch::<f64>(k, par));
                let stack = MemStack::new(&mut buf);
                if *ldlt {
                    LdltRef::<usize, f64>::new(sym, values).solve_in_place_with_conj(
                        Conj::No,
                        mat,
                        par,
                        stack,
                    );
                } else {
                    LltRef::<usize, f64>::new(sym, values).solve_in_place_with_conj(
                        Conj::No,
                        mat,
                        par,
                        stack,
                    );
                }
            }
            Numeric::Lu(lu) => {
                use faer::linalg::solvers::SolveCore;
                lu.solve_in_place_with_conj(Conj::No, mat);
            }
        }
        if rhs.iter().any(|v| !v.is_finite()) {
            return Err(singular("the solution is not finite"));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use faer::sparse::SymbolicSparseColMat;

    /// TEST GOAL: the AMD order of a two-dofs-per-node pattern is a permutation that keeps
    /// each node's two unknowns together (they are indistinguishable), and the compressed
    /// graph's order fills no more than 10 % beyond faer's AMD of the whole pattern.
    /// REFERENCE: faer's `SymmetricOrdering::Amd` symbolic factor of the same pattern.
    #[test]
    fn compressed_amd_keeps_nodes_together() {
        let (nx, ny) = (12, 9);
        let node = |i: usize, j: usize| j * nx + i;
        let n = 2 * nx * ny;
        let (mut cp, mut ri) = (vec![0], Vec::new());
        for j in 0..ny {
            for i in 0..nx {
                // Q4-like coupling: the 3 × 3 block of nodes around (i, j), both components.
                let mut rows = Vec::new();
                for b in j.saturating_sub(1)..(j + 2).min(ny) {
                    for a in i.saturating_sub(1)..(i + 2).min(nx) {
                        rows.extend([2 * node(a, b), 2 * node(a, b) + 1]);
                    }
                }
                rows.sort_unstable();
                for _ in 0..2 {
                    ri.extend_from_slice(&rows);
                    cp.push(ri.len());
                }
            }
        }
        let sym = SymbolicSparseColMat::new_checked(n, n, cp, None, ri);
        let order = compressed_amd(sym.as_ref()).unwrap();
        let mut seen = order.clone();
        seen.sort_unstable();
        assert_eq!(seen, (0..n).collect::<Vec<_>>());
        for pair in order.chunks(2) {
            assert_eq!(pair[0] / 2, pair[1] / 2, "{pair:?}");
        }
        let len = |ordering| {
            factorize_symbolic_cholesky(sym.as_ref(), Side::Lower, ordering, Default::default())
                .unwrap()
                .len_val()
        };
        let mut inv = vec![0usize; n];
        order.iter().enumerate().for_each(|(k, &i)| inv[i] = k);
        let ours = len(SymmetricOrdering::Custom(PermRef::new_checked(
            &order, &inv, n,
        )));
        let faer_amd = len(SymmetricOrdering::Amd);
        assert!(ours as f64 <= 1.1 * faer_amd as f64, "{ours} vs {faer_amd}");
    }

    /// TEST GOAL: the trailing block of the LLᵀ factor with `last` eliminated last is the
    /// Cholesky factor of the Schur complement on `last`.
    /// REFERENCE: S = K_II − K_IB K_BB⁻¹ K_BI formed densely (faer dense LU of K_BB).
    #[test]
    fn trailing_factor_is_the_schur_complement_factor() {
        // A 5 × 4 grid Laplacian plus a varying diagonal: SPD, sparse, both triangles stored.
        let (nx, ny) = (5, 4);
        let n = nx * ny;
        let mut dense = Mat::<f64>::zeros(n, n);
        for j in 0..ny {
            for i in 0..nx {
                let a = j * nx + i;
                dense[(a, a)] = 4.5 + 0.1 * a as f64;
                for (di, dj) in [(1, 0), (0, 1)] {
                    let (i2, j2) = (i + di, j + dj);
                    if i2 < nx && j2 < ny {
                        let b = j2 * nx + i2;
                        dense[(a, b)] = -1.0;
                        dense[(b, a)] = -1.0;
                    }
                }
            }
        }
        let (mut col_ptr, mut row_idx, mut values) = (vec![0], Vec::new(), Vec::new());
        for c in 0..n {
            for r in 0..n {
                if dense[(r, c)] != 0.0 {
                    row_idx.push(r);
                    values.push(dense[(r, c)]);
                }
            }
            col_ptr.push(row_idx.len());
        }
        let sym = SymbolicSparseColMat::new_checked(n, n, col_ptr, None, row_idx);
        // The middle column of the grid, in a scrambled order.
        let last = [17, 2, 12, 7];
        let mut solver = SparseSolver::with_last(sym.as_ref(), 1, &last).unwrap();
        solver
            .factor(SparseColMatRef::new(sym.as_ref(), &values), Structure::Spd)
            .unwrap();
        let l = solver.trailing_factor(last.len()).unwrap();
        let a0 = &l * l.transpose();
        let rest: Vec<usize> = (0..n).filter(|i| !last.contains(i)).collect();
        let sub = |rows: &[usize], cols: &[usize]| {
            Mat::<f64>::from_fn(rows.len(), cols.len(), |r, c| dense[(rows[r], cols[c])])
        };
        let (k_bb, k_bi, k_ii) = (sub(&rest, &rest), sub(&rest, &last), sub(&last, &last));
        use faer::linalg::solvers::Solve;
        let x = k_bb.partial_piv_lu().solve(&k_bi);
        let s = &k_ii - k_bi.transpose() * &x;
        for r in 0..last.len() {
            for c in 0..last.len() {
                assert!(
                    (a0[(r, c)] - s[(r, c)]).abs() <= 1e-12 * s[(r, r)].abs(),
                    "({r}, {c}): {} vs {}",
                    a0[(r, c)],
                    s[(r, c)]
                );
            }
        }
    }
}
