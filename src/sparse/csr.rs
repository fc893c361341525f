//! Row-compressed sparse matrices for the multigrid hierarchy (`amg`): y = A x, Aᵀ, A B.
//!
//! A symmetric matrix stored by columns (faer's CSC, as the lattice assembles it) is the same
//! arrays read by rows, so the finest level borrows the tangent's own storage ([`CsrRef`] with
//! `usize` indices); the hierarchy's own matrices use `u32` indices (half the memory). Every
//! product is computed row by row, each row's sum in storage order, so the results do not
//! depend on the number of threads.

use rayon::prelude::*;

/// A column index of a stored entry.
pub trait Index: Copy + Send + Sync {
    fn get(self) -> usize;
}

impl Index for u32 {
    fn get(self) -> usize {
        self as usize
    }
}

impl Index for usize {
    fn get(self) -> usize {
        self
    }
}

/// Rows at a time of a parallel row loop.
const ROWS_PER_TASK: usize = 4096;

/// A borrowed row-compressed matrix: row i's entries are `idx[ptr[i]..ptr[i + 1]]` (columns,
/// ascending) and the same range of `val`.
#[derive(Clone, Copy)]
pub struct CsrRef<'a, I> {
    pub rows: usize,
    pub cols: usize,
    pub ptr: &'a [usize],
    pub idx: &'a [I],
    pub val: &'a [f64],
}

/// An owned row-compressed matrix with `u32` column indices.
#[derive(Clone, Debug, Default)]
pub struct Csr {
    pub rows: usize,
    pub cols: usize,
    pub ptr: Vec<usize>,
    pub idx: Vec<u32>,
    pub val: Vec<f64>,
}

impl Csr {
    pub fn as_ref(&self) -> CsrRef<'_, u32> {
        CsrRef {
            rows: self.rows,
            cols: self.cols,
            ptr: &self.ptr,
            idx: &self.idx,
            val: &self.val,
        }
    }

    /// The stored entries' count.
    pub fn nnz(&self) -> usize {
        self.idx.len()
    }

    /// Bytes held by the three arrays.
    pub fn bytes(&self) -> usize {
        8 * self.ptr.len() + 4 * self.idx.len() + 8 * self.val.len()
    }
}

impl<'a, I: Index> CsrRef<'a, I> {
    /// Row i's columns and values.
    pub fn row(&self, i: usize) -> (&'a [I], &'a [f64]) {
        let range = self.ptr[i]..self.ptr[i + 1];
        (&self.idx[range.clone()], &self.val[range])
    }

    /// a_ii (0 where not stored).
    pub fn diagonal(&self) -> Vec<f64> {
        (0..self.rows)
            .into_par_iter()
            .map(|i| {
                let (cols, vals) = self.row(i);
                (cols.iter().zip(vals))
                    .find(|(j, _)| j.get() == i)
                    .map_or(0.0, |(_, v)| *v)
            })
            .collect()
    }

    /// y = A x.
    pub fn multiply(&self, x: &[f64], y: &mut [f64]) {
        debug_assert_eq!(x.len(), self.cols);
        y.par_chunks_mut(ROWS_PER_TASK)
            .enumerate()
            .for_each(|(chunk, ys)| {
                for (k, yi) in ys.iter_mut().enumerate() {
                    let (cols, vals) = self.row(chunk * ROWS_PER_TASK + k);
                    *yi = (cols.iter().zip(vals)).map(|(j, v)| v * x[j.get()]).sum();
                }
            });
    }

    /// y = Aᵀ x (rows scattered in order: one thread).
    pub fn multiply_transposed(&self, x: &[f64], y: &mut [f64]) {
        y.iter_mut().for_each(|v| *v = 0.0);
        for (i, xi) in x.iter().enumerate() {
            let (cols, vals) = self.row(i);
            for (j, v) in cols.iter().zip(vals) {
                y[j.get()] += v * xi;
            }
        }
    }

    /// r = b − A x.
    pub fn residual(&self, b: &[f64], x: &[f64], r: &mut [f64]) {
        r.par_chunks_mut(ROWS_PER_TASK)
            .enumerate()
            .for_each(|(chunk, rs)| {
                for (k, ri) in rs.iter_mut().enumerate() {
                    let i = chunk * ROWS_PER_TASK + k;
                    let (cols, vals) = self.row(i);
                    let ax: f64 = (cols.iter().zip(vals)).map(|(j, v)| v * x[j.get()]).sum();
                    *ri = b[i] - ax;
                }
            });
    }

    /// C = A B by rows (Gustavson 1978): row i of C is Σ_k a_ik (row k of B), gathered in a
    /// dense accumulator over B's columns; columns ascending.
    pub fn product<J: Index>(&self, b: CsrRef<'_, J>) -> Csr {
        assert_eq!(self.cols, b.rows);
        // Each task's rows as (row lengths, columns, values), joined in row order.
        let parts: Vec<(Vec<usize>, Vec<u32>, Vec<f64>)> = (0..self.rows)
            .into_par_iter()
            .chunks(ROWS_PER_TASK)
            .map(|chunk| {
                let mut dense = vec![0.0f64; b.cols];
                let mut seen = vec![false; b.cols];
                let mut touched: Vec<usize> = Vec::new();
                let (mut lengths, mut idx, mut val) = (Vec::new(), Vec::new(), Vec::new());
                for i in chunk {
                    let (cols, vals) = self.row(i);
                    for (k, a) in cols.iter().zip(vals) {
                        let (bc, bv) = b.row(k.get());
                        for (j, v) in bc.iter().zip(bv) {
                            let j = j.get();
                            if !seen[j] {
                                seen[j] = true;
                                touched.push(j);
                            }
                            dense[j] += a * v;
                        }
                    }
                    touched.sort_unstable();
                    for &j in &touched {
                        idx.push(j as u32);
                        val.push(dense[j]);
                        dense[j] = 0.0;
                        seen[j] = false;
                    }
                    lengths.push(touched.len());
                    touched.clear();
                }
                (lengths, idx, val)
            })
            .collect();
        let total = parts.iter().map(|p| p.1.len()).sum();
        let mut c = Csr {
            rows: self.rows,
            cols: b.cols,
            ptr: Vec::with_capacity(self.rows + 1),
            idx: Vec::with_capacity(total),
            val: Vec::with_capacity(total),
        };
        c.ptr.push(0);
        for (lengths, idx, val) in parts {
            for l in lengths {
                let last = c.ptr[c.ptr.len() - 1];
                c.ptr.push(last + l);
            }
            c.idx.extend_from_slice(&idx);
            c.val.extend_from_slice(&val);
        }
        c
    }

    /// Aᵀ.
    pub fn transpose(&self) -> Csr {
        let mut count = vec![0usize; self.cols + 1];
        for j in self.idx {
            count[j.get() + 1] += 1;
        }
        for c in 0..self.cols {
            count[c + 1] += count[c];
        }
        let ptr = count.clone();
        let mut next = count;
        let mut idx = vec![0u32; self.idx.len()];
        let mut val = vec![0.0; self.idx.len()];
        for i in 0..self.rows {
            let (cols, vals) = self.row(i);
            for (j, v) in cols.iter().zip(vals) {
                let slot = next[j.get()];
                idx[slot] = i as u32;
                val[slot] = *v;
                next[j.get()] += 1;
            }
        }
        Csr {
            rows: self.cols,
            cols: self.rows,
            ptr,
            idx,
            val,
        }
    }
}

/// aᵀb, summed in index order.
pub fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dense(m: &Csr) -> Vec<Vec<f64>> {
        let mut d = vec![vec![0.0; m.cols]; m.rows];
        for (i, row) in d.iter_mut().enumerate() {
            let (c, v) = m.as_ref().row(i);
            for (j, x) in c.iter().zip(v) {
                row[*j as usize] = *x;
            }
        }
        d
    }

    /// Assembled from rows given as (column, value) lists with ascending columns.
    fn from_rows(rows: usize, cols: usize, each: Vec<Vec<(u32, f64)>>) -> Csr {
        let mut ptr = Vec::with_capacity(rows + 1);
        ptr.push(0);
        let total = each.iter().map(Vec::len).sum();
        let (mut idx, mut val) = (Vec::with_capacity(total), Vec::with_capacity(total));
        for row in each {
            for (j, v) in row {
                idx.push(j);
                val.push(v);
            }
            ptr.push(idx.len());
        }
        Csr {
            rows,
            cols,
            ptr,
            idx,
            val,
        }
    }

    fn from_dense(d: &[Vec<f64>]) -> Csr {
        let rows = d
            .iter()
            .map(|r| {
                (r.iter().enumerate())
                    .filter(|(_, v)| **v != 0.0)
                    .map(|(j, v)| (j as u32, *v))
                    .collect()
            })
            .collect();
        from_rows(d.len(), d[0].len(), rows)
    }

    /// A B, Aᵀ and A x against the dense products of two small matrices.
    #[test]
    fn products_match_the_dense_ones() {
        let a = from_dense(&[
            vec![2.0, 0.0, -1.0],
            vec![0.0, 3.0, 0.5],
            vec![1.0, 0.0, 0.0],
            vec![0.0, -2.0, 4.0],
        ]);
        let b = from_dense(&[vec![1.0, 2.0], vec![0.0, -1.0], vec![3.0, 0.0]]);
        let c = dense(&a.as_ref().product(b.as_ref()));
        assert_eq!(
            c,
            vec![
                vec![-1.0, 4.0],
                vec![1.5, -3.0],
                vec![1.0, 2.0],
                vec![12.0, 2.0]
            ]
        );
        let t = dense(&a.as_ref().transpose());
        for (i, row) in dense(&a).iter().enumerate() {
            for (j, v) in row.iter().enumerate() {
                assert_eq!(t[j][i], *v);
            }
        }
        let mut y = vec![0.0; 4];
        a.as_ref().multiply(&[1.0, 2.0, 3.0], &mut y);
        assert_eq!(y, vec![-1.0, 7.5, 1.0, 8.0]);
        let mut z = vec![0.0; 3];
        a.as_ref()
            .multiply_transposed(&[1.0, 2.0, 3.0, 4.0], &mut z);
        assert_eq!(z, vec![5.0, -2.0, 16.0]);
    }
}
