//! The coarse space of one multigrid level (`amg`): nodes grouped into aggregates by their
//! strong couplings, and the tentative prolongator that carries the near-null space (the rigid
//! motions) onto each aggregate.
//!
//! **Nodes.** The unknowns of a node are consecutive (a disk's u_x, u_y, θ; a body's c_x,
//! c_y; on a coarse level an aggregate's coarse unknowns). Nodes I ≠ J are strongly coupled
//! when some entry of their block has |a_ij| ≥ θ_s √(|a_ii a_jj|) ([`STRENGTH`]): the scaled
//! coupling, unchanged by the units of θ against u.
//!
//! **Aggregates** (Vaněk, Mandel & Brezina 1996, §3): (1) a node whose strong neighbours are
//! all free starts an aggregate of itself and them; (2) a free node joins the aggregate it is
//! most strongly coupled to among those of step 1; (3) the rest group with their free strong
//! neighbours. In node order, so the same matrix gives the same aggregates.
//!
//! **Tentative prolongator.** With B the near-null space (n × k, the rigid motions: two
//! translations and the rotation) and B_a its rows on aggregate a, the thin QR B_a = Q_a R_a
//! (modified Gram–Schmidt, twice, columns below 1e-10 of their norm dropped) gives
//! P_tent's block Q_a (orthonormal columns: the coarse unknowns of a) and the coarse level's
//! near-null space R_a, so that P_tent B_c = B exactly.

use super::csr::{Csr, CsrRef, Index};

/// The strength threshold θ_s of a coupling.
pub const STRENGTH: f64 = 0.02;
/// A near-null-space column whose part orthogonal to the earlier ones is below this fraction
/// of its norm on an aggregate is dropped there.
const RANK_DROP: f64 = 1e-10;

/// The nodes of a level: node I's unknowns are `ptr[I]..ptr[I + 1]`.
pub struct Nodes {
    pub ptr: Vec<usize>,
}

impl Nodes {
    pub fn count(&self) -> usize {
        self.ptr.len() - 1
    }

    /// node_of[i]: the node of unknown i.
    fn node_of(&self) -> Vec<u32> {
        let mut of = vec![0u32; self.ptr[self.count()]];
        for node in 0..self.count() {
            of[self.ptr[node]..self.ptr[node + 1]].fill(node as u32);
        }
        of
    }
}

/// Each node's strong neighbours (ascending, itself excluded), row-compressed.
pub fn strong_graph<I: Index>(a: CsrRef<'_, I>, nodes: &Nodes) -> (Vec<usize>, Vec<u32>) {
    let node_of = nodes.node_of();
    let diagonal = a.diagonal();
    let mut ptr = Vec::with_capacity(nodes.count() + 1);
    ptr.push(0);
    let mut adj: Vec<u32> = Vec::new();
    for node in 0..nodes.count() {
        let start = adj.len();
        for i in nodes.ptr[node]..nodes.ptr[node + 1] {
            let (cols, vals) = a.row(i);
            for (j, v) in cols.iter().zip(vals) {
                let (j, other) = (j.get(), node_of[j.get()]);
                if other as usize != node
                    && v.abs() >= STRENGTH * (diagonal[i] * diagonal[j]).abs().sqrt()
                    && v.abs() > 0.0
                {
                    adj.push(other);
                }
            }
        }
        adj[start..].sort_unstable();
        let mut kept = start;
        for k in start..adj.len() {
            if k == start || adj[k] != adj[kept - 1] {
                adj[kept] = adj[k];
                kept += 1;
            }
        }
        adj.truncate(kept);
        ptr.push(adj.len());
    }
    (ptr, adj)
}

const FREE: u32 = u32::MAX;

/// aggregate[I] for every node, and the aggregates' count (see the module documentation).
pub fn aggregate(graph: &(Vec<usize>, Vec<u32>)) -> (Vec<u32>, usize) {
    let (ptr, adj) = graph;
    let nodes = ptr.len() - 1;
    let neighbours = |i: usize| &adj[ptr[i]..ptr[i + 1]];
    let mut agg = vec![FREE; nodes];
    let mut count = 0u32;
    // (1) Roots whose whole neighbourhood is free.
    for i in 0..nodes {
        if agg[i] == FREE && neighbours(i).iter().all(|&j| agg[j as usize] == FREE) {
            agg[i] = count;
            neighbours(i).iter().for_each(|&j| agg[j as usize] = count);
            count += 1;
        }
    }
    // (2) The rest join the neighbouring aggregate of step 1 with the most couplings to it
    // (the lowest index on a tie).
    let first = agg.clone();
    for i in 0..nodes {
        if first[i] != FREE {
            continue;
        }
        let mut best: Option<(usize, u32)> = None;
        let mut candidates: Vec<u32> = (neighbours(i).iter())
            .map(|&j| first[j as usize])
            .filter(|&a| a != FREE)
            .collect();
        candidates.sort_unstable();
        for run in candidates.chunk_by(|a, b| a == b) {
            if best.is_none_or(|(n, _)| run.len() > n) {
                best = Some((run.len(), run[0]));
            }
        }
        if let Some((_, a)) = best {
            agg[i] = a;
        }
    }
    // (3) What is left groups with its free neighbours (alone if none).
    for i in 0..nodes {
        if agg[i] == FREE {
            agg[i] = count;
            for &j in neighbours(i) {
                if agg[j as usize] == FREE {
                    agg[j as usize] = count;
                }
            }
            count += 1;
        }
    }
    (agg, count as usize)
}

/// The tentative prolongator P_tent (fine unknowns × coarse unknowns), the coarse level's
/// nodes (one per aggregate) and its near-null space B_c (coarse unknowns × k, row-major),
/// from the fine near-null space `b` (fine unknowns × k, row-major).
pub fn tentative(
    nodes: &Nodes,
    agg: &[u32],
    aggregates: usize,
    b: &[f64],
    k: usize,
) -> (Csr, Nodes, Vec<f64>) {
    let n = nodes.ptr[nodes.count()];
    // Each aggregate's nodes, in node order.
    let mut members_ptr = vec![0usize; aggregates + 1];
    agg.iter().for_each(|&a| members_ptr[a as usize + 1] += 1);
    for a in 0..aggregates {
        members_ptr[a + 1] += members_ptr[a];
    }
    let mut next = members_ptr.clone();
    let mut members = vec![0u32; agg.len()];
    for (node, &a) in agg.iter().enumerate() {
        members[next[a as usize]] = node as u32;
        next[a as usize] += 1;
    }
    // Per aggregate: its unknowns, Q (unknowns × r, column-major) and R (r × k, row-major).
    let mut row_of: Vec<(u32, u32)> = vec![(0, 0); n]; // (aggregate, local row)
    let mut q_blocks: Vec<(Vec<f64>, usize)> = Vec::with_capacity(aggregates);
    let mut coarse_ptr = Vec::with_capacity(aggregates + 1);
    coarse_ptr.push(0);
    let mut b_coarse = Vec::new();
    for a in 0..aggregates {
        let unknowns: Vec<usize> = members[members_ptr[a]..members_ptr[a + 1]]
            .iter()
            .flat_map(|&node| nodes.ptr[node as usize]..nodes.ptr[node as usize + 1])
            .collect();
        for (local, &i) in unknowns.iter().enumerate() {
            row_of[i] = (a as u32, local as u32);
        }
        let m = unknowns.len();
        let columns: Vec<Vec<f64>> = (0..k)
            .map(|c| unknowns.iter().map(|&i| b[i * k + c]).collect())
            .collect();
        let (q, r) = thin_qr(&columns, m);
        let rank = q.len();
        b_coarse.extend_from_slice(&r);
        q_blocks.push((q.concat(), rank));
        coarse_ptr.push(coarse_ptr[a] + rank);
    }
    let coarse_n = coarse_ptr[aggregates];
    let mut ptr = Vec::with_capacity(n + 1);
    ptr.push(0);
    let (mut idx, mut val) = (Vec::new(), Vec::new());
    for &(a, local) in &row_of {
        let (q, rank) = &q_blocks[a as usize];
        let m = q.len() / rank.max(&1);
        for c in 0..*rank {
            idx.push((coarse_ptr[a as usize] + c) as u32);
            val.push(q[c * m + local as usize]);
        }
        ptr.push(idx.len());
    }
    let p = Csr {
        rows: n,
        cols: coarse_n,
        ptr,
        idx,
        val,
    };
    (p, Nodes { ptr: coarse_ptr }, b_coarse)
}

/// Q (orthonormal columns, each of length m) and R (rank × k, row-major) with
/// [columns] = Q R, by modified Gram–Schmidt applied twice; a column whose remainder is below
/// [`RANK_DROP`] of its norm adds no column to Q (its row of R is dropped: R's rows are Q's).
fn thin_qr(columns: &[Vec<f64>], m: usize) -> (Vec<Vec<f64>>, Vec<f64>) {
    let k = columns.len();
    let mut q: Vec<Vec<f64>> = Vec::with_capacity(k);
    // r_full[c][j]: the coefficient of q_j in column c.
    let mut r_full: Vec<Vec<f64>> = Vec::with_capacity(k);
    for col in columns {
        let norm0 = col.iter().map(|x| x * x).sum::<f64>().sqrt();
        let mut v = col.clone();
        let mut coef = vec![0.0; k];
        for _ in 0..2 {
            for (j, qj) in q.iter().enumerate() {
                let h: f64 = qj.iter().zip(&v).map(|(a, b)| a * b).sum();
                v.iter_mut().zip(qj).for_each(|(x, y)| *x -= h * y);
                coef[j] += h;
            }
        }
        let norm = v.iter().map(|x| x * x).sum::<f64>().sqrt();
        if norm > RANK_DROP * norm0 && norm > 0.0 && q.len() < m {
            coef[q.len()] = norm;
            v.iter_mut().for_each(|x| *x /= norm);
            q.push(v);
        }
        r_full.push(coef);
    }
    let rank = q.len();
    let mut r = vec![0.0; rank * k];
    for (c, coef) in r_full.iter().enumerate() {
        for j in 0..rank {
            r[j * k + c] = coef[j];
        }
    }
    (q, r)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// P_tent B_c = B and P_tentᵀ P_tent = I on a chain of 2-unknown nodes with the three
    /// rigid motions of points on a line (rank 3 where an aggregate has 2 or more nodes).
    #[test]
    fn the_tentative_prolongator_reproduces_the_near_null_space() {
        let nodes = Nodes {
            ptr: (0..=7).map(|i| 2 * i).collect(),
        };
        let n = 14;
        // B rows: u_x → (1, 0, −y), u_y → (0, 1, x) at x = node, y = node².
        let mut b = vec![0.0; n * 3];
        for node in 0..7 {
            let (x, y) = (node as f64, (node * node) as f64 * 0.1);
            b[(2 * node) * 3..(2 * node) * 3 + 3].copy_from_slice(&[1.0, 0.0, -y]);
            b[(2 * node + 1) * 3..(2 * node + 1) * 3 + 3].copy_from_slice(&[0.0, 1.0, x]);
        }
        let agg = vec![0, 0, 0, 1, 1, 2, 2];
        let (p, coarse, bc) = tentative(&nodes, &agg, 3, &b, 3);
        assert_eq!(coarse.ptr, vec![0, 3, 6, 9]);
        for i in 0..n {
            let (cols, vals) = p.as_ref().row(i);
            for c in 0..3 {
                let pb: f64 = (cols.iter().zip(vals))
                    .map(|(j, v)| v * bc[*j as usize * 3 + c])
                    .sum();
                assert!((pb - b[i * 3 + c]).abs() < 1e-12, "{i} {c}: {pb}");
            }
        }
        let pt = p.as_ref().transpose();
        let ptp = pt.as_ref().product(p.as_ref());
        for i in 0..ptp.rows {
            let (cols, vals) = ptp.as_ref().row(i);
            for (j, v) in cols.iter().zip(vals) {
                let expected = if *j as usize == i { 1.0 } else { 0.0 };
                assert!((v - expected).abs() < 1e-12);
            }
        }
    }

    /// The aggregates of a path graph: roots every third node, the rest attached.
    #[test]
    fn aggregates_cover_a_path_in_order() {
        // 0-1-2-3-4-5-6-7
        let mut ptr = vec![0];
        let mut adj = Vec::new();
        for i in 0..8u32 {
            if i > 0 {
                adj.push(i - 1);
            }
            if i < 7 {
                adj.push(i + 1);
            }
            ptr.push(adj.len());
        }
        let (agg, count) = aggregate(&(ptr, adj));
        // Roots: 0 (with 1), 3 (with 2, 4), 6 (with 5, 7).
        assert_eq!(agg, vec![0, 0, 1, 1, 1, 2, 2, 2]);
        assert_eq!(count, 3);
    }
}
