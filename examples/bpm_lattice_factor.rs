//! The cost of an implicit quasi-static step of a bonded disk lattice: the nonzeros of the
//! stiffness (3 dof per disk, a 3 × 3 block per disk and per bond) and the time of faer's sparse
//! Cholesky factorization and of one solve, on a triangular lattice of NX × NY disks
//! (coordination 6, bonds ≈ 3 N; a BPM fill has ≈ 1.9 N bonds, so this is an upper bound).
//!
//! ```sh
//! cargo run --release --example bpm_lattice_factor -- NX NY THREADS
//! cargo run --release --example bpm_lattice_factor -- NX NY THREADS BAND PIECES
//! ```
//! With BAND and PIECES: the far field (the disks more than BAND columns from the middle
//! one, the bonds between them) condensed onto its layer by `fpz::bpm::far_field`, PIECES
//! pieces per side, and one recovery of its field; their times and sizes.

#[path = "common/far_field_side.rs"]
mod far_field_side;
#[path = "common/memory.rs"]
mod memory;
use faer::sparse::{SparseColMat, Triplet};
use fpz::solver::linear::{SparseSolver, Structure};
use std::time::Instant;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<usize> = std::env::args()
        .skip(1)
        .map(|a| a.parse::<usize>())
        .collect::<Result<_, _>>()?;
    let (nx, ny, threads) = (args[0], args[1], args.get(2).copied().unwrap_or(1));
    let far = args.get(3).zip(args.get(4)).map(|(&b, &p)| (b, p));
    let id = |i: usize, j: usize| j * nx + i;
    let n = nx * ny;
    let mut bonds = Vec::new();
    for j in 0..ny {
        for i in 0..nx {
            if i + 1 < nx {
                bonds.push((id(i, j), id(i + 1, j), [1.0, 0.0]));
            }
            if j + 1 < ny {
                // Rows shifted by half a spacing on odd j: two upward neighbours.
                let s = 0.5 * 3f64.sqrt();
                bonds.push((
                    id(i, j),
                    id(i, j + 1),
                    [if j % 2 == 0 { 0.5 } else { -0.5 }, s],
                ));
                let k = if j % 2 == 0 { i + 1 } else { i.wrapping_sub(1) };
                if k < nx {
                    bonds.push((
                        id(i, j),
                        id(k, j + 1),
                        [if j % 2 == 0 { -0.5 } else { 0.5 }, s],
                    ));
                }
            }
        }
    }
    // Bond stiffness: k_n n nᵀ + k_s t tᵀ on the translations, k_r on the rotations, with the
    // shear–rotation coupling of a beam bond, as the blocks [K, −K; −K, K]: the pattern is that
    // of the BPM tangent (a full 3 × 3 block per bonded pair), the values only keep it SPD.
    let (kn, ks, kr) = (1.0, 0.25, 0.05);
    let mut t = Vec::with_capacity(9 * (n + 2 * bonds.len()));
    let mut add = |a: usize, b: usize, m: &[[f64; 3]; 3], s: f64| {
        for (r, row) in m.iter().enumerate() {
            for (c, value) in row.iter().enumerate() {
                t.push(Triplet::new(3 * a + r, 3 * b + c, s * value));
            }
        }
    };
    let mid = nx / 2;
    let in_band = |p: usize| far.is_some_and(|(b, _)| (p % nx).abs_diff(mid) <= b);
    for &(a, b, n2) in &bonds {
        if in_band(a) || in_band(b) {
            continue;
        }
        let tt = [-n2[1], n2[0]];
        let mut m = [[0.0; 3]; 3];
        for r in 0..2 {
            for c in 0..2 {
                m[r][c] = kn * n2[r] * n2[c] + ks * tt[r] * tt[c];
            }
        }
        m[2][2] = kr;
        m[0][2] = 0.1 * ks * tt[0];
        m[2][0] = m[0][2];
        m[1][2] = 0.1 * ks * tt[1];
        m[2][1] = m[1][2];
        add(a, a, &m, 1.0);
        add(b, b, &m, 1.0);
        add(a, b, &m, -1.0);
        add(b, a, &m, -1.0);
    }
    for p in 0..n {
        // A small grounding (the supports) keeps the lattice positive definite.
        let g = 1e-3;
        add(p, p, &[[g, 0.0, 0.0], [0.0, g, 0.0], [0.0, 0.0, g]], 1.0);
    }
    let a = SparseColMat::<usize, f64>::try_new_from_triplets(3 * n, 3 * n, &t)?;
    drop(t);
    if let Some((band, per_side)) = far {
        return far_field(a.as_ref(), nx, band, per_side, threads);
    }
    let nnz = a.compute_nnz();
    let start = Instant::now();
    let mut solver = SparseSolver::new(a.symbolic(), threads)?;
    let symbolic = start.elapsed().as_secs_f64();
    let start = Instant::now();
    solver.factor(a.as_ref(), Structure::Spd)?;
    let factor = start.elapsed().as_secs_f64();
    let mut rhs = vec![1.0; 3 * n];
    let start = Instant::now();
    solver.solve_in_place(&mut rhs, 1)?;
    let solve = start.elapsed().as_secs_f64();
    println!(
        "N {n} disks, {} bonds, {} dof, nnz(K) {nnz} ({:.1}/dof), nnz(L) {} ({:.1}/dof); symbolic {symbolic:.3} s, factor {factor:.3} s, solve {solve:.4} s",
        bonds.len(),
        3 * n,
        nnz as f64 / (3 * n) as f64,
        solver.factor_len(),
        solver.factor_len() as f64 / (3 * n) as f64
    );
    Ok(())
}

/// Condense each side's far field of the lattice `k` (BAND columns each side of the middle
/// one are the band) in `per_side` pieces, and recover its field once.
fn far_field(
    k: faer::sparse::SparseColMatRef<'_, usize, f64>,
    nx: usize,
    band: usize,
    per_side: usize,
    threads: usize,
) -> Result<(), Box<dyn std::error::Error>> {
    let mid = nx / 2;
    let column = |e: usize| (e / 3) % nx;
    // The peak memory of the condensation alone: the high-water mark reset after K is built.
    let held = memory::status_kb("VmRSS");
    memory::reset_peak();
    far_field_side::measure_sides(k, threads, |left| {
        let width = if left {
            mid - band
        } else {
            nx - mid - band - 1
        };
        let piece: Vec<Option<usize>> = (0..k.ncols())
            .map(|e| {
                let i = column(e);
                let from_end = if left { i } else { nx - 1 - i };
                (i.abs_diff(mid) > band && (i < mid) == left).then(|| from_end * per_side / width)
            })
            .collect();
        let layer_column = if left { mid - band - 1 } else { mid + band + 1 };
        let layer: Vec<usize> = (0..k.ncols())
            .filter(|&e| column(e) == layer_column)
            .collect();
        (piece, layer)
    })?;
    memory::print_peak(held, "condensing and recovering");
    Ok(())
}
