//! The elastic far field of a lattice condensed onto the layer next to the band where it
//! stays nonlinear, in pieces, so that no factor of the whole far field is ever held
//! (docs/BPM.md, "The route to the seed's beam in 2 hours").
//!
//! K is the stiffness of one side's far-field contacts alone, over its equations E; the
//! band's equations are not in it. The layer I ⊂ E is the equations of the far field's disks
//! in contact with the band's (the caller names them). The condensed stiffness of the far
//! field on its layer is the Schur complement
//!
//!   A = K_II − K_IR K_RR⁻¹ K_RI,   R = E \ I,
//!
//! the stiffness the far field opposes to a displacement of its layer.
//!
//! **The sweep.** E is cut into pieces 0, 1, …, numbered from the far end towards the
//! layer (by the caller, e.g. by x). The frontier Φ is what the pieces swept so far leave
//! coupled to the rest: the layer's equations among them and those coupled to a later
//! piece; F, dense on Φ, is their condensed stiffness (every entry of K between swept
//! equations is in it). Piece p joins the frontier: on Φ ∪ E_p the matrix is
//!
//!   M = K (its entries on Φ ∪ E_p but not Φ × Φ) + F (on Φ × Φ),
//!
//! the new frontier Φ' ⊂ Φ ∪ E_p is ordered last and everything else eliminated by one LLᵀ,
//! whose trailing block T gives F' = T Tᵀ − σ 1 (σ, the mean |diagonal| of M on Φ', is added
//! to M's Φ' block first, so that the piece, floating but for the σ springs, factors as
//! SPD). After the last piece Φ = I and A = F. So memory holds one piece's factor and one
//! dense frontier (a cut of the beam's height) at a time.
//!
//! **Recovery** of the field for a prescribed layer displacement u_I and forces f on the
//! far field (K u = f on the rows of R) repeats the sweep with the loads condensed along,
//! g' = b_Φ' − M_Φ'e M_ee⁻¹ b_e (b = f on E_p, g on Φ; e the eliminated equations), from the
//! same factor: z = M̃⁻¹ [b_e; 0] gives M_Φ'e M_ee⁻¹ b_e = −T Tᵀ z_Φ'. Then back from the
//! layer, piece by piece: M_ee u_e = b_e − M_eΦ' u_Φ', by an LLᵀ of M_ee.

use crate::error::{Error, Result};
use crate::sparse::{SparseSolver, Structure};
use faer::sparse::{SparseColMatRef, SymbolicSparseColMat};
use faer::Mat;

/// One side's far field condensed onto its layer.
pub struct FarField {
    /// The far field's equations (columns of K), ascending.
    pub equations: Vec<usize>,
    /// The layer I, ascending.
    pub layer: Vec<usize>,
    /// A on I (rows and columns in the order of `layer`).
    pub a: Mat<f64>,
    /// The largest frontier of the sweep (its number of equations).
    pub largest_frontier: usize,
    piece: Vec<Option<usize>>,
    pieces: usize,
    threads: usize,
}

/// One side of a beam's far field by the x of its equations (`x[e]`: the disk's x from the
/// band's centre, NaN for equations of no disk): the equations with |x| > `band` on the
/// `left` (x < 0) or right, in `pieces` pieces of equal width numbered from the beam's end,
/// and the layer, the side's equations coupled in K to one outside it. The arguments of
/// [`FarField::condense`].
pub fn beam_side(
    k: SparseColMatRef<'_, usize, f64>,
    x: &[f64],
    band: f64,
    left: bool,
    pieces: usize,
) -> (Vec<Option<usize>>, Vec<usize>) {
    let n = k.ncols();
    let in_side: Vec<bool> = x
        .iter()
        .map(|&x| x.abs() > band && (x < 0.0) == left)
        .collect();
    let far_end = (0..n)
        .filter(|&e| in_side[e])
        .map(|e| x[e].abs())
        .fold(0.0, f64::max);
    let piece = (0..n)
        .map(|e| {
            in_side[e].then(|| {
                let from_end = (far_end - x[e].abs()) / (far_end - band);
                ((from_end * pieces as f64) as usize).min(pieces.max(1) - 1)
            })
        })
        .collect();
    let (cp, ri) = (k.symbolic().col_ptr(), k.symbolic().row_idx());
    let layer = (0..n)
        .filter(|&e| in_side[e] && ri[cp[e]..cp[e + 1]].iter().any(|&r| !in_side[r]))
        .collect();
    (piece, layer)
}

/// One step of the sweep: the local equations (eliminated first, then the new frontier),
/// the frontier before it and its dense F.
struct Step {
    eliminated: Vec<usize>,
    frontier: Vec<usize>,
    previous: Vec<usize>,
    f: Mat<f64>,
}

impl Step {
    /// The step's equations in their local order: eliminated, then the frontier.
    fn order(&self) -> Vec<usize> {
        self.eliminated
            .iter()
            .chain(&self.frontier)
            .copied()
            .collect()
    }
}

impl FarField {
    /// Condense one side's far field: `piece[e]` is the piece of equation e (`None` outside
    /// it), numbered from the far end; `layer` the equations coupled to the band, ascending.
    pub fn condense(
        k: SparseColMatRef<'_, usize, f64>,
        piece: &[Option<usize>],
        layer: &[usize],
        threads: usize,
    ) -> Result<FarField> {
        let n = k.ncols();
        if piece.len() != n || layer.iter().any(|&e| e >= n || piece[e].is_none()) {
            return Err(Error::Numerical(format!(
                "far field: {} piece labels for {n} equations, or a layer equation outside \
                 the far field",
                piece.len()
            )));
        }
        let mut ff = FarField {
            equations: (0..n).filter(|&e| piece[e].is_some()).collect(),
            layer: layer.to_vec(),
            a: Mat::zeros(0, 0),
            largest_frontier: 0,
            pieces: piece.iter().flatten().max().map_or(0, |p| p + 1),
            piece: piece.to_vec(),
            threads,
        };
        let mut sweep = ff.sweep(k);
        let (mut previous, mut f) = (Vec::new(), Mat::zeros(0, 0));
        let mut largest = 0;
        while let Some(step) = sweep.next_step(&previous, &mut f) {
            largest = largest.max(step.frontier.len());
            let (solver, sigma) = factor_step(k, &step, threads)?;
            let t = solver
                .trailing_factor(step.frontier.len())
                .ok_or_else(not_spd)?;
            f = frontier_stiffness(&t, sigma);
            previous = step.frontier;
        }
        ff.a = order_as(&previous, &f, &ff.layer)?;
        ff.largest_frontier = largest;
        Ok(ff)
    }

    /// The forces `f` (K's numbering) on the far field condensed onto its layer (in the
    /// order of `layer`): g = f_I − K_IR K_RR⁻¹ f_R. With f the far field's forces at rest
    /// f₀, its force on the layer at a layer displacement u_I is g + A u_I (the rows of R in
    /// equilibrium: f₀_R + K_RI u_I + K_RR u_R = 0).
    pub fn condensed_load(
        &self,
        k: SparseColMatRef<'_, usize, f64>,
        f: &[f64],
    ) -> Result<Vec<f64>> {
        let (frontier, g, _) = self.forward(k, f)?;
        let mut at = vec![usize::MAX; k.ncols()];
        for (i, &e) in frontier.iter().enumerate() {
            at[e] = i;
        }
        Ok(self.layer.iter().map(|&e| g[at[e]]).collect())
    }

    /// The forward sweep with the loads `f` condensed along: the last frontier, the load g
    /// on it, and every step with its loads (for the way back).
    #[allow(clippy::type_complexity)]
    fn forward(
        &self,
        k: SparseColMatRef<'_, usize, f64>,
        f: &[f64],
    ) -> Result<(Vec<usize>, Vec<f64>, Vec<(Step, Vec<f64>)>)> {
        let mut steps = Vec::with_capacity(self.pieces);
        let mut sweep = self.sweep(k);
        let (mut previous, mut fm, mut g) = (Vec::new(), Mat::zeros(0, 0), Vec::new());
        while let Some(step) = sweep.next_step(&previous, &mut fm) {
            let (solver, sigma) = factor_step(k, &step, self.threads)?;
            let (ne, nf) = (step.eliminated.len(), step.frontier.len());
            let b = step_loads(&step, f, &g);
            let mut z: Vec<f64> = b[..ne].to_vec();
            z.resize(ne + nf, 0.0);
            solver.solve_in_place(&mut z, 1)?;
            let t = solver.trailing_factor(nf).ok_or_else(not_spd)?;
            let ttz = &t * (t.transpose() * Mat::from_fn(nf, 1, |r, _| z[ne + r]));
            g = (0..nf).map(|r| b[ne + r] + ttz[(r, 0)]).collect();
            fm = frontier_stiffness(&t, sigma);
            previous = step.frontier.clone();
            steps.push((step, b));
        }
        Ok((previous, g, steps))
    }

    /// The field u (K's numbering, zero outside the far field) for the layer's displacement
    /// `u_layer` and the forces `f` (K's numbering) on the rest.
    pub fn recover(
        &self,
        k: SparseColMatRef<'_, usize, f64>,
        u_layer: &[f64],
        f: &[f64],
    ) -> Result<Vec<f64>> {
        let n = k.ncols();
        // Forward: the sweep again, the loads condensed along (g on the frontier).
        let (previous, _, steps) = self.forward(k, f)?;
        // Back from the layer.
        let mut u = vec![0.0; n];
        let mut is_layer = vec![false; n];
        for (i, &e) in self.layer.iter().enumerate() {
            u[e] = u_layer[i];
            is_layer[e] = true;
        }
        if previous.iter().any(|&e| !is_layer[e]) {
            return Err(Error::Numerical(
                "far field: the sweep ended on equations outside the layer".into(),
            ));
        }
        for (step, b) in steps.into_iter().rev() {
            let (sym, values) = step_matrix(k, &step, 0.0);
            let ne = step.eliminated.len();
            let order = step.order();
            // b_e − M_eΦ' u_Φ', then M_ee u_e by an LLᵀ of the leading block.
            let mut rhs: Vec<f64> = b[..ne].to_vec();
            let (cp, ri) = (sym.col_ptr(), sym.row_idx());
            for c in ne..order.len() {
                for t in cp[c]..cp[c + 1] {
                    if ri[t] < ne {
                        rhs[ri[t]] -= values[t] * u[order[c]];
                    }
                }
            }
            let (lead, lead_values) = leading_block(&sym, &values, ne);
            let mut solver = SparseSolver::new(lead.as_ref(), self.threads)?;
            solver.factor(
                SparseColMatRef::new(lead.as_ref(), &lead_values),
                Structure::Spd,
            )?;
            solver.solve_in_place(&mut rhs, 1)?;
            for (i, &e) in step.eliminated.iter().enumerate() {
                u[e] = rhs[i];
            }
        }
        Ok(u)
    }

    fn sweep<'a>(&'a self, k: SparseColMatRef<'a, usize, f64>) -> Sweep<'a> {
        let mut last_piece = vec![0usize; k.ncols()];
        // The last piece each equation is coupled to.
        let (cp, ri) = (k.symbolic().col_ptr(), k.symbolic().row_idx());
        for &e in &self.equations {
            let own = self.piece[e].expect("a far-field equation");
            last_piece[e] = ri[cp[e]..cp[e + 1]]
                .iter()
                .filter_map(|&r| self.piece[r])
                .fold(own, usize::max);
        }
        let mut is_layer = vec![false; k.ncols()];
        self.layer.iter().for_each(|&e| is_layer[e] = true);
        Sweep {
            ff: self,
            next: 0,
            last_piece,
            is_layer,
        }
    }
}

/// The steps of the sweep, one piece at a time.
struct Sweep<'a> {
    ff: &'a FarField,
    next: usize,
    last_piece: Vec<usize>,
    is_layer: Vec<bool>,
}

impl Sweep<'_> {
    /// The next step after the frontier `previous` with its F (taken), or None after the
    /// last piece.
    fn next_step(&mut self, previous: &[usize], f: &mut Mat<f64>) -> Option<Step> {
        let p = self.next;
        if p >= self.ff.pieces {
            return None;
        }
        self.next += 1;
        let mut local: Vec<usize> = previous.to_vec();
        local.extend(
            self.ff
                .equations
                .iter()
                .filter(|&&e| self.ff.piece[e] == Some(p)),
        );
        let keep = |e: &usize| self.is_layer[*e] || self.last_piece[*e] > p;
        let frontier: Vec<usize> = local.iter().filter(|e| keep(e)).copied().collect();
        let eliminated: Vec<usize> = local.iter().filter(|e| !keep(e)).copied().collect();
        Some(Step {
            eliminated,
            frontier,
            previous: previous.to_vec(),
            f: std::mem::replace(f, Mat::zeros(0, 0)),
        })
    }
}

fn not_spd() -> Error {
    Error::Numerical("far field: a piece is not SPD with its frontier held".into())
}

/// F' = T Tᵀ − σ 1 from the trailing factor T of a step's σ-shifted matrix.
fn frontier_stiffness(t: &Mat<f64>, sigma: f64) -> Mat<f64> {
    t * t.transpose() - sigma * Mat::<f64>::identity(t.nrows(), t.nrows())
}

/// The step's matrix M on (eliminated, frontier) with σ (the mean |diagonal| of M on the
/// frontier) added to the frontier's diagonal, factored with the frontier last; σ.
fn factor_step(
    k: SparseColMatRef<'_, usize, f64>,
    step: &Step,
    threads: usize,
) -> Result<(SparseSolver, f64)> {
    let (sym0, values0) = step_matrix(k, step, 0.0);
    let ne = step.eliminated.len();
    let m = sym0.nrows();
    let (cp, ri) = (sym0.col_ptr(), sym0.row_idx());
    let diagonal: f64 = (ne..m)
        .map(|c| {
            (cp[c]..cp[c + 1])
                .find(|&t| ri[t] == c)
                .map_or(0.0, |t| values0[t].abs())
        })
        .sum();
    let sigma = diagonal / (m - ne).max(1) as f64;
    let (sym, values) = step_matrix(k, step, sigma);
    let last: Vec<usize> = (ne..m).collect();
    let mut solver = SparseSolver::with_last(sym.as_ref(), threads, &last)?;
    solver
        .factor(SparseColMatRef::new(sym.as_ref(), &values), Structure::Spd)
        .map_err(|_| not_spd())?;
    Ok((solver, sigma))
}

/// M on the step's equations (eliminated, then frontier): K's entries among them but not
/// between two equations of the previous frontier, F there, and `sigma` on the new
/// frontier's diagonal.
fn step_matrix(
    k: SparseColMatRef<'_, usize, f64>,
    step: &Step,
    sigma: f64,
) -> (SymbolicSparseColMat<usize>, Vec<f64>) {
    let order = step.order();
    let mut local = vec![usize::MAX; k.ncols()];
    for (i, &e) in order.iter().enumerate() {
        local[e] = i;
    }
    let mut previous = vec![usize::MAX; k.ncols()];
    for (i, &e) in step.previous.iter().enumerate() {
        previous[e] = i;
    }
    let ne = step.eliminated.len();
    let (kcp, kri) = (k.symbolic().col_ptr(), k.symbolic().row_idx());
    let (mut cp, mut ri, mut values) = (vec![0usize], Vec::new(), Vec::new());
    let mut entries: Vec<(usize, f64)> = Vec::new();
    for (c, &e) in order.iter().enumerate() {
        entries.clear();
        let rows = kri[kcp[e]..kcp[e + 1]].iter();
        for (&r, &v) in rows.zip(&k.val()[kcp[e]..kcp[e + 1]]) {
            // Entries between two equations of the previous frontier are in F.
            let in_f = previous[r] != usize::MAX && previous[e] != usize::MAX;
            if local[r] != usize::MAX && !in_f {
                entries.push((local[r], v));
            }
        }
        if previous[e] != usize::MAX {
            for (j, &r) in step.previous.iter().enumerate() {
                entries.push((local[r], step.f[(j, previous[e])]));
            }
        }
        if c >= ne {
            entries.push((c, sigma));
        }
        entries.sort_unstable_by_key(|&(r, _)| r);
        // Merge duplicates (the diagonal's σ, F beside K).
        for &(r, v) in entries.iter() {
            if ri.len() > cp[c] && ri[ri.len() - 1] == r {
                *values.last_mut().expect("an entry") += v;
            } else {
                ri.push(r);
                values.push(v);
            }
        }
        cp.push(ri.len());
    }
    let m = order.len();
    (
        SymbolicSparseColMat::new_checked(m, m, cp, None, ri),
        values,
    )
}

/// The leading ne × ne block of a local matrix.
fn leading_block(
    sym: &SymbolicSparseColMat<usize>,
    values: &[f64],
    ne: usize,
) -> (SymbolicSparseColMat<usize>, Vec<f64>) {
    let (cp, ri) = (sym.col_ptr(), sym.row_idx());
    let (mut lcp, mut lri, mut lv) = (vec![0usize], Vec::new(), Vec::new());
    for c in 0..ne {
        for t in cp[c]..cp[c + 1] {
            if ri[t] < ne {
                lri.push(ri[t]);
                lv.push(values[t]);
            }
        }
        lcp.push(lri.len());
    }
    (
        SymbolicSparseColMat::new_checked(ne, ne, lcp, None, lri),
        lv,
    )
}

/// The loads of a step on (eliminated, frontier): f on the piece's own equations, the
/// condensed g on the previous frontier's.
fn step_loads(step: &Step, f: &[f64], g: &[f64]) -> Vec<f64> {
    let mut on_previous = std::collections::HashMap::new();
    for (i, &e) in step.previous.iter().enumerate() {
        on_previous.insert(e, g[i]);
    }
    (step.order().into_iter())
        .map(|e| on_previous.get(&e).copied().unwrap_or(f[e]))
        .collect()
}

/// F on `frontier` reordered as `layer` (the frontier after the last piece must be it).
fn order_as(frontier: &[usize], f: &Mat<f64>, layer: &[usize]) -> Result<Mat<f64>> {
    let mut at = std::collections::HashMap::new();
    for (i, &e) in frontier.iter().enumerate() {
        at.insert(e, i);
    }
    if frontier.len() != layer.len() || layer.iter().any(|e| !at.contains_key(e)) {
        return Err(Error::Numerical(format!(
            "far field: the sweep ended on {} equations, the layer has {}",
            frontier.len(),
            layer.len()
        )));
    }
    let idx: Vec<usize> = layer.iter().map(|e| at[e]).collect();
    Ok(Mat::from_fn(layer.len(), layer.len(), |r, c| {
        f[(idx[r], idx[c])]
    }))
}

#[cfg(test)]
mod tests {
    use super::*;
    use faer::sparse::{SparseColMat, Triplet};

    /// A triangular lattice of nx × ny disks (3 dof each) with the band |i − nx/2| ≤ 1, the
    /// bonds of the far field only (both ends outside the band; the shear–rotation coupling
    /// of a beam bond) and a grounding of 1e-9: the far field's K, and each disk's column.
    fn far_field_lattice(nx: usize, ny: usize) -> (SparseColMat<usize, f64>, Vec<usize>) {
        let id = |i: usize, j: usize| j * nx + i;
        let band = |i: usize| i.abs_diff(nx / 2) <= 1;
        let mut t = Vec::new();
        let mut add = |a: usize, b: usize, m: &[[f64; 3]; 3], s: f64| {
            for (r, row) in m.iter().enumerate() {
                for (c, v) in row.iter().enumerate() {
                    t.push(Triplet::new(3 * a + r, 3 * b + c, s * v));
                }
            }
        };
        let column = (0..nx * ny).map(|p| p % nx).collect::<Vec<_>>();
        for j in 0..ny {
            for i in 0..nx {
                let mut neighbours = Vec::new();
                if i + 1 < nx {
                    neighbours.push((i + 1, j, [1.0, 0.0]));
                }
                if j + 1 < ny {
                    let s = 0.5 * 3f64.sqrt();
                    let (dx, k) = if j % 2 == 0 {
                        (0.5, i + 1)
                    } else {
                        (-0.5, i.wrapping_sub(1))
                    };
                    neighbours.push((i, j + 1, [-dx, s]));
                    if k < nx {
                        neighbours.push((k, j + 1, [dx, s]));
                    }
                }
                for (k, l, n) in neighbours {
                    if band(i) || band(k) {
                        continue;
                    }
                    let tt = [-n[1], n[0]];
                    let mut m = [[0.0; 3]; 3];
                    for r in 0..2 {
                        for c in 0..2 {
                            m[r][c] = n[r] * n[c] + 0.3 * tt[r] * tt[c];
                        }
                    }
                    m[2][2] = 0.05;
                    (m[0][2], m[1][2]) = (0.03 * tt[0], 0.03 * tt[1]);
                    (m[2][0], m[2][1]) = (m[0][2], m[1][2]);
                    let (a, b) = (id(i, j), id(k, l));
                    add(a, a, &m, 1.0);
                    add(b, b, &m, 1.0);
                    add(a, b, &m, -1.0);
                    add(b, a, &m, -1.0);
                }
                let g = 1e-9;
                add(
                    id(i, j),
                    id(i, j),
                    &[[g, 0.0, 0.0], [0.0, g, 0.0], [0.0, 0.0, g]],
                    1.0,
                );
            }
        }
        let n = 3 * nx * ny;
        let k = SparseColMat::try_new_from_triplets(n, n, &t).unwrap();
        (k, column)
    }

    /// The piece of each equation of one side (`left` or not; None elsewhere), numbered
    /// from the beam's end, `per_side` pieces.
    fn side_pieces(nx: usize, column: &[usize], left: bool, per_side: usize) -> Vec<Option<usize>> {
        let mid = nx / 2;
        (0..3 * column.len())
            .map(|e| {
                let i = column[e / 3];
                let from_end = if left { i } else { (nx - 1).checked_sub(i)? };
                (i.abs_diff(mid) > 1 && (i < mid) == left).then(|| from_end * per_side / (mid - 1))
            })
            .collect()
    }

    /// TEST GOAL: the sweep's A equals the Schur complement of a side's whole far field onto
    /// its layer, and the recovered field satisfies the far field's equations.
    /// REFERENCE: one LLᵀ of the side's whole far field with the layer last, whose trailing
    /// block is that Schur complement (`SparseSolver::trailing_factor`, itself checked
    /// against the dense formula in `sparse`); the residual K_RR u_R + K_RI u_I − f_R.
    #[test]
    fn the_sweep_condenses_to_the_whole_far_fields_schur_complement() {
        let (nx, ny) = (26, 9);
        let mid = nx / 2;
        let (k, column) = far_field_lattice(nx, ny);
        for (left, per_side) in [(true, 1), (true, 3), (false, 4)] {
            let piece = side_pieces(nx, &column, left, per_side);
            let layer_column = if left { mid - 2 } else { mid + 2 };
            let layer: Vec<usize> = (0..k.ncols())
                .filter(|&e| column[e / 3] == layer_column)
                .collect();
            let ff = FarField::condense(k.as_ref(), &piece, &layer, 1).unwrap();
            assert_eq!(ff.layer.len(), 3 * ny, "a column of disks beside the band");
            // The memory bound: a cut's frontier is one column of disks, as the layer is.
            assert_eq!(ff.largest_frontier, 3 * ny);
            assert_eq!(ff.pieces, per_side);
            // The reference: the side's equations, the layer last.
            let far = ff.equations.clone();
            let mut local = vec![usize::MAX; k.ncols()];
            far.iter().enumerate().for_each(|(i, &e)| local[e] = i);
            let whole = Step {
                eliminated: far.clone(),
                frontier: Vec::new(),
                previous: Vec::new(),
                f: Mat::zeros(0, 0),
            };
            let (sym, values) = step_matrix(k.as_ref(), &whole, 0.0);
            let last: Vec<usize> = ff.layer.iter().map(|&e| local[e]).collect();
            let mut solver = SparseSolver::with_last(sym.as_ref(), 1, &last).unwrap();
            solver
                .factor(SparseColMatRef::new(sym.as_ref(), &values), Structure::Spd)
                .unwrap();
            let l = solver.trailing_factor(last.len()).unwrap();
            let reference = &l * l.transpose();
            let scale = (0..last.len())
                .map(|i| reference[(i, i)])
                .fold(0.0, f64::max);
            for r in 0..last.len() {
                for c in 0..last.len() {
                    let d = (ff.a[(r, c)] - reference[(r, c)]).abs();
                    assert!(
                        d <= 1e-10 * scale,
                        "{left} {per_side}: ({r}, {c}) off by {d:e}"
                    );
                }
            }
            // Recovery: u_I and f given, the far field's rows of R balance.
            let u_layer: Vec<f64> = (0..ff.layer.len())
                .map(|i| (0.37 * i as f64).sin())
                .collect();
            let f: Vec<f64> = (0..k.ncols())
                .map(|e| 1e-2 * (0.11 * e as f64).cos())
                .collect();
            let u = ff.recover(k.as_ref(), &u_layer, &f).unwrap();
            let mut worst: f64 = 0.0;
            for &e in far.iter().filter(|e| !layer.contains(e)) {
                // Row e of K u (K symmetric: column e).
                let ku: f64 = column_entries(&k, e).map(|(v, r)| v * u[r]).sum();
                worst = worst.max((ku - f[e]).abs());
            }
            assert!(worst <= 1e-10, "{left} {per_side}: residual {worst:e}");
        }
    }

    fn column_entries(
        k: &SparseColMat<usize, f64>,
        e: usize,
    ) -> impl Iterator<Item = (f64, usize)> + '_ {
        let (cp, ri) = (k.symbolic().col_ptr(), k.symbolic().row_idx());
        (cp[e]..cp[e + 1]).map(move |t| (k.val()[t], ri[t]))
    }
}
