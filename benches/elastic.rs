//! Elastic CN5-1 benchmark: mesh generation, `Model::build` (element matrices + assembly),
//! symbolic analysis + numeric Cholesky, and the solve, at about 50 k, 200 k and 1 M dofs,
//! with 1 and 2 threads. Prints Markdown tables on stdout.
//!
//! ```sh
//! cargo bench --bench elastic                    # 50 k, 200 k, 1 M dofs
//! FPZ_BENCH_QUICK=1 cargo bench --bench elastic  # stop at 200 k
//! FPZ_BENCH_EXPERIMENTS=0 cargo bench --bench elastic  # skip the experiments section
//! ```
//!
//! After the tables an "Experiments" section (at the largest size) times prototypes of
//! proposed fixes against the current code: the two halves of `Pattern::new` and a slot
//! search per node pair instead of per dof pair (checked to give identical slots), element
//! kernels with stack coordinates, `DofMap::check_supports`, and fill-reducing orderings
//! through faer directly (faer's AMD on the dof graph, AMD on the node graph as
//! `SparseSolver::new` now orders, a geometric nested dissection) with 1 and 2 threads.
//!
//! Meshes: the built-in generator with uniform cells (growth = 1, h_max = h_min), Q4 cells
//! with the QM6 formulation (the default scene's), E = 7 GPa, ν = 0.25, plane stress,
//! B = 30.9 mm, pin + roller, P = 1000 N at the load point.
//!
//! `Model::build` is one call; inside it the mesh is generated, the sparsity pattern and
//! scatter slots are built (`Pattern::new`, serial), the element matrices are computed in
//! parallel chunks of 8192 cells and scattered serially. The benchmark times the separable
//! pieces again on the built model with the same public functions:
//!   * `pattern`  — `Pattern::new(&mesh, &dofs)` alone,
//!   * `kernels`  — `continuum::stiffness` for every bulk cell, as `Model::build` calls it
//!     (a `Vec` of coordinates per cell, a `Vec` result per cell), on a rayon pool,
//!   * `scatter`  — `Pattern::scatter` of all precomputed element matrices (serial), plus the
//!     per-cell `cell_dofs(..).collect::<Vec<_>>()` that `Model::build` does after it,
//!   * `rest`     — build − mesh − pattern − kernels − scatter (dof map, loads, probes,
//!     chunk/Vec bookkeeping; can come out slightly negative from timing noise).
//!
//! Peak memory: VmHWM is reset before each case by writing "5" to /proc/self/clear_refs
//! (Linux ≥ 4.0; when the reset fails the column is the process peak so far) and read, with
//! VmRSS "after", right after the factorization and solve — before the pieces of the build are
//! re-timed, so it covers what `fpz solve` of this scene holds: mesh, model, K, factor.
//! "RSS before" is read before the case; it holds what the allocator kept from the previous one.

use fpz::dofs::{DofMap, FIXED};
use fpz::element::continuum;
use fpz::mesh::generate::three_point_bending;
use fpz::model::assembly::{cell_dofs, mat_vec, Pattern};
use fpz::model::Model;
use fpz::scene::{MeshSpec, Scene};
use fpz::solver::linear::{SparseSolver, Structure};
use rayon::prelude::*;
use std::hint::black_box;
use std::time::Instant;

// Benches cannot `mod` tests/common by its default path.
#[path = "../tests/common/mod.rs"]
mod common;
use common::cn5_1::cn5_1_scene;

/// The elastic CN5-1 beam on uniform Q4 cells of size h (QM6).
fn scene(h: f64) -> Scene {
    cn5_1_scene()
        .title(&format!("bench: CN5-1 elastic, uniform h = {h} mm"))
        .h_min(h)
        .h_max(h)
        .growth(1.0)
        .kind("q4")
        .formulation("qm6")
        .control("load")
        .scene()
}

fn status_kb(key: &str) -> Option<f64> {
    let s = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = s.lines().find(|l| l.starts_with(key))?;
    line.split_whitespace().nth(1)?.parse().ok()
}

fn mb(kb: Option<f64>) -> String {
    kb.map_or("–".into(), |v| format!("{:.0}", v / 1024.0))
}

fn reset_hwm() -> bool {
    std::fs::write("/proc/self/clear_refs", "5").is_ok()
}

fn secs<T>(f: impl FnOnce() -> T) -> (T, f64) {
    let t = Instant::now();
    let r = f();
    (r, t.elapsed().as_secs_f64())
}

#[derive(Default, Clone)]
struct Case {
    dofs: usize,
    free: usize,
    nodes: usize,
    cells: usize,
    nnz: usize,
    factor_len: usize,
    mesh: f64,
    build: f64,
    pattern: f64,
    kernels: f64,
    scatter: f64,
    symbolic: f64,
    factor: f64,
    solve: f64,
    hwm_kb: Option<f64>,
    rss_before_kb: Option<f64>,
    rss_after_kb: Option<f64>,
    residual: f64,
}

impl Case {
    fn rest(&self) -> f64 {
        self.build - self.mesh - self.pattern - self.kernels - self.scatter
    }
    /// Model::build without the mesh generation: element matrices + assembly.
    fn assembly(&self) -> f64 {
        self.build - self.mesh
    }
}

fn run_case(h: f64, threads: usize, reps: usize) -> Case {
    let scene = scene(h);
    let MeshSpec::Beam(beam) = &scene.mesh else {
        unreachable!()
    };
    let spec = beam.to_spec();
    let hwm_reset = reset_hwm();
    let mut c = Case {
        rss_before_kb: status_kb("VmRSS:"),
        ..Default::default()
    };
    // Best of `reps` for the cheap phases; the factorization is timed once per rep too.
    let (mut mesh_t, mut build_t) = (f64::INFINITY, f64::INFINITY);
    let mut model = None;
    for _ in 0..reps {
        let (m, t) = secs(|| three_point_bending(&spec).expect("mesh"));
        drop(black_box(m));
        mesh_t = mesh_t.min(t);
        drop(model.take()); // free the previous model before building the next
        let (m, t) = secs(|| Model::build(&scene, threads).expect("model"));
        build_t = build_t.min(t);
        model = Some(m);
    }
    let model = model.expect("one rep");
    c.mesh = mesh_t;
    c.build = build_t;
    c.nodes = model.mesh.nodes.len();
    c.cells = model.bulk.len();
    c.dofs = model.dofs.n_total();
    c.free = model.dofs.n_free;
    c.nnz = model.pattern.nnz();

    // Symbolic analysis, numeric Cholesky, solve.
    let mut best = (f64::INFINITY, f64::INFINITY, f64::INFINITY);
    let mut u = Vec::new();
    for _ in 0..reps {
        let (solver, t_sym) =
            secs(|| SparseSolver::new(model.pattern.symbolic.as_ref(), threads).expect("sym"));
        let mut solver = solver;
        let (_, t_fac) = secs(|| {
            solver
                .factor(model.pattern.matrix(&model.k_bulk), Structure::Spd)
                .expect("factor")
        });
        u = model
            .q
            .iter()
            .zip(&model.f_prescribed)
            .map(|(q, f)| q - f)
            .collect();
        let (_, t_sol) = secs(|| solver.solve_in_place(&mut u, 1).expect("solve"));
        c.factor_len = solver.factor_len();
        best = (best.0.min(t_sym), best.1.min(t_fac), best.2.min(t_sol));
    }
    (c.symbolic, c.factor, c.solve) = best;

    // Relative residual ‖K u − b‖ / ‖b‖.
    let b: Vec<f64> = model
        .q
        .iter()
        .zip(&model.f_prescribed)
        .map(|(q, f)| q - f)
        .collect();
    let mut ku = vec![0.0; b.len()];
    mat_vec(&model.pattern, &model.k_bulk, &u, &mut ku);
    let num: f64 = ku.iter().zip(&b).map(|(x, y)| (x - y).powi(2)).sum();
    let den: f64 = b.iter().map(|y| y * y).sum();
    c.residual = (num / den).sqrt();

    c.rss_after_kb = status_kb("VmRSS:");
    c.hwm_kb = status_kb("VmHWM:");
    // Separable pieces of Model::build, re-timed on the built model.
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("pool");
    let (mut pt, mut kt, mut st) = (f64::INFINITY, f64::INFINITY, f64::INFINITY);
    for _ in 0..reps {
        let (p, t) = secs(|| Pattern::new(&model.mesh, &model.dofs));
        drop(black_box(p));
        pt = pt.min(t);
        let (kes, t) = secs(|| {
            pool.install(|| {
                model
                    .bulk
                    .par_iter()
                    .map(|b| {
                        let cell = &model.mesh.cells[b.cell];
                        let coords: Vec<[f64; 2]> =
                            cell.nodes.iter().map(|&n| model.mesh.nodes[n]).collect();
                        continuum::stiffness(
                            b.form,
                            &coords,
                            &model.materials[b.material],
                            model.thickness,
                        )
                        .expect("cell")
                        .k
                    })
                    .collect::<Vec<Vec<f64>>>()
            })
        });
        kt = kt.min(t);
        let mut values = vec![0.0; model.pattern.nnz()];
        let (_, t) = secs(|| {
            let mut touched = 0usize;
            for (b, ke) in model.bulk.iter().zip(&kes) {
                model.pattern.scatter(&mut values, b.cell, ke);
                let gd: Vec<usize> = cell_dofs(&model.mesh.cells[b.cell].nodes).collect();
                touched += black_box(gd).len();
            }
            black_box(touched)
        });
        st = st.min(t);
        // Same matrix as Model::build's (identical order of additions).
        assert!(
            values == model.k_bulk,
            "re-assembled K differs from the model's"
        );
        drop(kes);
    }
    c.pattern = pt;
    c.kernels = kt;
    c.scatter = st;

    if !hwm_reset {
        eprintln!("note: /proc/self/clear_refs not writable; VmHWM is the process peak");
    }
    c
}

fn loadavg() -> String {
    std::fs::read_to_string("/proc/loadavg")
        .map(|s| s.split_whitespace().take(3).collect::<Vec<_>>().join(" "))
        .unwrap_or_else(|_| "?".into())
}

/// Prototypes of the proposed fixes, timed against what `Model::build` does now (1 thread
/// unless said). Set FPZ_BENCH_EXPERIMENTS=0 to skip.
fn experiments(h: f64) {
    let scene = scene(h);
    let model = Model::build(&scene, 1).expect("model");
    let (mesh, dofs) = (&model.mesh, &model.dofs);
    let best = |reps: usize, f: &mut dyn FnMut()| {
        (0..reps)
            .map(|_| {
                let t = Instant::now();
                f();
                t.elapsed().as_secs_f64()
            })
            .fold(f64::INFINITY, f64::min)
    };
    let mut rows: Vec<(String, f64)> = Vec::new();
    rows.push((
        "Pattern::new (as is)".into(),
        best(3, &mut || drop(black_box(Pattern::new(mesh, dofs)))),
    ));
    // Its first half: node adjacency as Vec<Vec<u32>>, sort, dedup.
    rows.push((
        "  replica: node adjacency Vec<Vec<u32>> + sort + dedup".into(),
        best(3, &mut || {
            let mut adj: Vec<Vec<u32>> = vec![Vec::new(); mesh.nodes.len()];
            for cell in &mesh.cells {
                for &a in &cell.nodes {
                    adj[a].extend(cell.nodes.iter().map(|&b| b as u32));
                }
            }
            for list in adj.iter_mut() {
                list.sort_unstable();
                list.dedup();
            }
            black_box(adj);
        }),
    ));
    let (cp, ri) = (
        model.pattern.symbolic.col_ptr(),
        model.pattern.symbolic.row_idx(),
    );
    // Its second half: one binary search per (dof, dof) pair of every cell (64 per Q4).
    let slots_dof = |cells: &[fpz::mesh::Cell]| -> Vec<u32> {
        let mut slots = Vec::new();
        for cell in cells {
            let local: Vec<usize> = cell_dofs(&cell.nodes).map(|d| dofs.eq[d]).collect();
            for &ei in &local {
                for &ej in &local {
                    if ei == FIXED || ej == FIXED {
                        slots.push(u32::MAX);
                        continue;
                    }
                    let col = &ri[cp[ej]..cp[ej + 1]];
                    slots.push((cp[ej] + col.binary_search(&ei).unwrap()) as u32);
                }
            }
        }
        slots
    };
    rows.push((
        "  replica: slots, binary search per dof pair".into(),
        best(3, &mut || drop(black_box(slots_dof(&mesh.cells)))),
    ));
    // Proposed: one search per node pair; the x/y rows of a node are adjacent in every
    // column (equations are numbered node by node), so the 2×2 block is k, k+1.
    let slots_node = |cells: &[fpz::mesh::Cell]| -> Vec<u32> {
        let mut slots = Vec::with_capacity(cells.iter().map(|c| 4 * c.nodes.len().pow(2)).sum());
        let mut local = [FIXED; 16];
        for cell in cells {
            let nd = 2 * cell.nodes.len();
            for (k, d) in cell_dofs(&cell.nodes).enumerate() {
                local[k] = dofs.eq[d];
            }
            let base = slots.len();
            slots.resize(base + nd * nd, u32::MAX);
            for j in 0..nd {
                let ej = local[j];
                if ej == FIXED {
                    continue;
                }
                let col = &ri[cp[ej]..cp[ej + 1]];
                let mut i = 0;
                while i < nd {
                    let (ex, ey) = (local[i], local[i + 1]);
                    let first = if ex != FIXED { ex } else { ey };
                    if first != FIXED {
                        let k = cp[ej] + col.binary_search(&first).unwrap();
                        if ex != FIXED {
                            slots[base + i * nd + j] = k as u32;
                            if ey != FIXED {
                                slots[base + (i + 1) * nd + j] = (k + 1) as u32;
                            }
                        } else {
                            slots[base + (i + 1) * nd + j] = k as u32;
                        }
                    }
                    i += 2;
                }
            }
        }
        slots
    };
    let a = slots_dof(&mesh.cells);
    let b = slots_node(&mesh.cells);
    assert!(a == b, "node-pair slots differ from dof-pair slots");
    rows.push((
        "  proposed: slots, search per node pair, no per-cell Vec".into(),
        best(3, &mut || drop(black_box(slots_node(&mesh.cells)))),
    ));
    let pool2 = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap();
    rows.push((
        "  proposed: same, cells in parallel (2 threads, par_chunks 4096)".into(),
        best(3, &mut || {
            let parts: Vec<Vec<u32>> =
                pool2.install(|| mesh.cells.par_chunks(4096).map(&slots_node).collect());
            black_box(parts.concat());
        }),
    ));
    // Kernels: Vec of coordinates per cell (as now) vs a stack array.
    rows.push((
        "element kernels, coords in a Vec per cell (as now), serial".into(),
        best(3, &mut || {
            for b in &model.bulk {
                let cell = &mesh.cells[b.cell];
                let coords: Vec<[f64; 2]> = cell.nodes.iter().map(|&n| mesh.nodes[n]).collect();
                let k = continuum::stiffness(
                    b.form,
                    &coords,
                    &model.materials[b.material],
                    model.thickness,
                );
                black_box(k.unwrap());
            }
        }),
    ));
    rows.push((
        "element kernels, coords on the stack, serial".into(),
        best(3, &mut || {
            let mut coords = [[0.0; 2]; 4];
            for b in &model.bulk {
                let cell = &mesh.cells[b.cell];
                let n = cell.nodes.len();
                for (c, &k) in coords.iter_mut().zip(&cell.nodes) {
                    *c = mesh.nodes[k];
                }
                let k = continuum::stiffness(
                    b.form,
                    &coords[..n],
                    &model.materials[b.material],
                    model.thickness,
                );
                black_box(k.unwrap());
            }
        }),
    ));
    // Dof map and the rigid-body check (HashMaps per node).
    let fixed: Vec<(usize, f64)> = (0..dofs.n_total())
        .filter(|&d| dofs.eq[d] == FIXED)
        .map(|d| (d, dofs.prescribed[d]))
        .collect();
    rows.push((
        "DofMap::new".into(),
        best(3, &mut || {
            drop(black_box(DofMap::new(mesh.nodes.len(), &fixed).unwrap()))
        }),
    ));
    rows.push((
        "DofMap::check_supports".into(),
        best(3, &mut || dofs.check_supports(mesh).unwrap()),
    ));
    rows.push((
        "three_point_bending (mesh generation)".into(),
        best(3, &mut || {
            let MeshSpec::Beam(b) = &scene.mesh else {
                unreachable!()
            };
            drop(black_box(three_point_bending(&b.to_spec()).unwrap()))
        }),
    ));
    println!(
        "\n## Experiments at {} dofs (best of 3; 1 thread unless said)\n",
        dofs.n_total()
    );
    println!("| what | s |");
    println!("|---|---:|");
    for (name, t) in rows {
        println!("| {name} | {t:.4} |");
    }
    for threads in [1, 2] {
        println!(
            "\n### Orderings at {} dofs, {threads} thread(s)\n",
            model.dofs.n_total()
        );
        println!("| ordering | symbolic incl. ordering (s) | numeric LLᵀ (s) | factor_len |");
        println!("|---|---:|---:|---:|");
        for (name, s, f, l) in ordering_experiment(&model, threads) {
            println!("| {name} | {s:.3} | {f:.3} | {l} |");
        }
    }
}

/// Fill-reducing orderings, timed through faer directly (what `SparseSolver::new` + `factor`
/// do, with `SymmetricOrdering::Custom`): faer's AMD on the dof graph, AMD on the node graph
/// (¼ of the entries) expanded to dofs (the order `SparseSolver::new` now uses), and a geometric nested dissection of the
/// nodes (recursive median bisection along the longer side, one-sided vertex separators).
fn ordering_experiment(model: &Model, threads: usize) -> Vec<(String, f64, f64, usize)> {
    use faer::dyn_stack::{MemBuffer, MemStack};
    use faer::perm::PermRef;
    use faer::sparse::linalg::amd;
    use faer::sparse::linalg::cholesky::{factorize_symbolic_cholesky, SymmetricOrdering};
    use faer::sparse::SymbolicSparseColMat;
    use faer::Side;

    let pattern = model.pattern.symbolic.as_ref();
    let n = pattern.nrows();
    let (cp, ri) = (pattern.col_ptr(), pattern.row_idx());
    let par = fpz::solver::linear::parallelism(threads);
    let a = model.pattern.matrix(&model.k_bulk);
    let factor = |ord: SymmetricOrdering<'_, usize>| -> (f64, f64, usize) {
        let t = Instant::now();
        let sym = factorize_symbolic_cholesky(pattern, Side::Lower, ord, Default::default())
            .expect("symbolic");
        let t_sym = t.elapsed().as_secs_f64();
        let t = Instant::now();
        let mut values = vec![0.0; sym.len_val()];
        let mut buf =
            MemBuffer::new(sym.factorize_numeric_llt_scratch::<f64>(par, Default::default()));
        sym.factorize_numeric_llt(
            &mut values,
            a,
            Side::Lower,
            Default::default(),
            par,
            MemStack::new(&mut buf),
            Default::default(),
        )
        .expect("llt");
        (t_sym, t.elapsed().as_secs_f64(), sym.len_val())
    };
    let mut out = Vec::new();
    let (s, f, l) = factor(SymmetricOrdering::Amd);
    out.push(("faer AMD on the dof graph".to_string(), s, f, l));

    // Node graph of the nodes with a free dof.
    let t0 = Instant::now();
    let nn_all = model.mesh.nodes.len();
    let mut node_of_eq = vec![0usize; n];
    for (d, &e) in model.dofs.eq.iter().enumerate() {
        if e != FIXED {
            node_of_eq[e] = d / 2;
        }
    }
    let mut compact = vec![usize::MAX; nn_all];
    let mut first_eq = Vec::new(); // compact node → its first free equation
    for (e, &nd) in node_of_eq.iter().enumerate() {
        if compact[nd] == usize::MAX {
            compact[nd] = first_eq.len();
            first_eq.push(e);
        }
    }
    let nn = first_eq.len();
    let mut gcp = Vec::with_capacity(nn + 1);
    let mut gri = Vec::with_capacity(ri.len() / 4 + nn);
    gcp.push(0);
    for &e in &first_eq {
        let mut last = usize::MAX;
        for &r in &ri[cp[e]..cp[e + 1]] {
            let m = compact[node_of_eq[r]];
            if m != last {
                gri.push(m);
                last = m;
            }
        }
        gcp.push(gri.len());
    }
    let nodes_of = |order: &[usize]| -> (Vec<usize>, Vec<usize>) {
        let mut fwd = Vec::with_capacity(n);
        for &k in order {
            let e = first_eq[k];
            fwd.push(e);
            if e + 1 < n && node_of_eq[e + 1] == node_of_eq[e] {
                fwd.push(e + 1);
            }
        }
        let mut inv = vec![0usize; n];
        for (i, &e) in fwd.iter().enumerate() {
            inv[e] = i;
        }
        (fwd, inv)
    };
    let t_graph = t0.elapsed().as_secs_f64();

    let t = Instant::now();
    let graph = SymbolicSparseColMat::new_checked(nn, nn, gcp.clone(), None, gri.clone());
    let (mut perm, mut perm_inv) = (vec![0usize; nn], vec![0usize; nn]);
    let mut buf = MemBuffer::new(amd::order_scratch::<usize>(nn, gri.len()));
    amd::order(
        &mut perm,
        &mut perm_inv,
        graph.as_ref(),
        amd::Control::default(),
        MemStack::new(&mut buf),
    )
    .expect("amd");
    let (fwd, inv) = nodes_of(&perm);
    let t_amd = t.elapsed().as_secs_f64() + t_graph;
    let (s, f, l) = factor(SymmetricOrdering::Custom(PermRef::new_checked(
        &fwd, &inv, n,
    )));
    out.push((
        "faer AMD on the node graph, expanded (as SparseSolver::new)".to_string(),
        t_amd + s,
        f,
        l,
    ));

    // Geometric nested dissection on the node graph.
    let t = Instant::now();
    let xy: Vec<[f64; 2]> = first_eq
        .iter()
        .map(|&e| model.mesh.nodes[node_of_eq[e]])
        .collect();
    let mut stamp = vec![0u32; nn];
    let mut next_stamp = 0u32;
    let mut order = Vec::with_capacity(nn);
    // Explicit stack of (nodes, separator-to-append-after) work items.
    enum Work {
        Split(Vec<usize>),
        Emit(Vec<usize>),
    }
    let mut stack = vec![Work::Split((0..nn).collect())];
    while let Some(w) = stack.pop() {
        match w {
            Work::Emit(v) => order.extend(v),
            Work::Split(mut v) => {
                if v.len() <= 64 {
                    order.extend(v);
                    continue;
                }
                let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
                for &k in &v {
                    for c in 0..2 {
                        lo[c] = lo[c].min(xy[k][c]);
                        hi[c] = hi[c].max(xy[k][c]);
                    }
                }
                let ax = usize::from(hi[1] - lo[1] > hi[0] - lo[0]);
                let mid = v.len() / 2;
                v.select_nth_unstable_by(mid, |&p, &q| xy[p][ax].total_cmp(&xy[q][ax]));
                next_stamp += 1;
                for &k in &v[..mid] {
                    stamp[k] = next_stamp;
                }
                let (mut right, mut sep) = (Vec::new(), Vec::new());
                for &k in &v[mid..] {
                    if gri[gcp[k]..gcp[k + 1]]
                        .iter()
                        .any(|&m| stamp[m] == next_stamp)
                    {
                        sep.push(k);
                    } else {
                        right.push(k);
                    }
                }
                v.truncate(mid);
                // Processed in stack order: left, right, then the separator.
                stack.push(Work::Emit(sep));
                stack.push(Work::Split(right));
                stack.push(Work::Split(v));
            }
        }
    }
    assert_eq!(order.len(), nn);
    let (fwd, inv) = nodes_of(&order);
    let t_nd = t.elapsed().as_secs_f64() + t_graph;
    let (s, f, l) = factor(SymmetricOrdering::Custom(PermRef::new_checked(
        &fwd, &inv, n,
    )));
    out.push((
        "geometric nested dissection of the nodes, expanded".to_string(),
        t_nd + s,
        f,
        l,
    ));
    out
}

fn main() {
    // `cargo bench` passes `--bench`; ignore arguments.
    let quick = std::env::var("FPZ_BENCH_QUICK").is_ok_and(|v| v == "1");
    // Uniform h giving ≈ 50 k, 200 k and 1 M dofs on the 160 × 62.46 beam.
    let mut sizes: Vec<(f64, usize)> = vec![(0.63, 5), (0.315, 3)];
    if !quick {
        sizes.push((0.1414, 2));
    }
    let ncpu = std::thread::available_parallelism().map_or(1, |n| n.get());
    let cpu = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split(':').nth(1))
                .map(|v| v.trim().to_string())
        })
        .unwrap_or_else(|| "unknown".into());
    println!("# fpz elastic CN5-1 benchmark\n");
    println!(
        "machine: {ncpu} cpus, {cpu}; load average at start: {}\n",
        loadavg()
    );
    let thread_list = [1usize, 2];
    let mut results: Vec<(f64, [Case; 2])> = Vec::new();
    for &(h, reps) in &sizes {
        let mut pair: [Case; 2] = Default::default();
        for (k, &t) in thread_list.iter().enumerate() {
            eprintln!("bench: h = {h} mm, {t} thread(s), best of {reps} …");
            let c = run_case(h, t, reps);
            eprintln!(
                "bench:   {} dofs, build {:.3} s, factor {:.3} s",
                c.dofs, c.build, c.factor
            );
            pair[k] = c;
        }
        results.push((h, pair));
    }

    println!("## Times (s), 1 vs 2 threads (best of the reps: 5 at 50 k, 3 at 200 k, 2 at 1 M)\n");
    println!("| h (mm) | dofs (free) | phase | 1 thread | 2 threads | speed-up |");
    println!("|---:|---:|---|---:|---:|---:|");
    for (h, [a, b]) in &results {
        let rows: [(&str, f64, f64); 11] = [
            ("mesh generation", a.mesh, b.mesh),
            ("Model::build (total, incl. mesh)", a.build, b.build),
            ("  ↳ Pattern::new (serial)", a.pattern, b.pattern),
            ("  ↳ element kernels (rayon)", a.kernels, b.kernels),
            ("  ↳ scatter + per-cell Vec (serial)", a.scatter, b.scatter),
            ("  ↳ rest", a.rest(), b.rest()),
            ("assembly = build − mesh", a.assembly(), b.assembly()),
            ("symbolic (SparseSolver::new)", a.symbolic, b.symbolic),
            ("numeric Cholesky (factor)", a.factor, b.factor),
            ("solve", a.solve, b.solve),
            (
                "total (build + sym + factor + solve)",
                a.build + a.symbolic + a.factor + a.solve,
                b.build + b.symbolic + b.factor + b.solve,
            ),
        ];
        for (name, x, y) in rows {
            println!(
                "| {h} | {} ({}) | {name} | {x:.4} | {y:.4} | {:.2} |",
                a.dofs,
                a.free,
                x / y
            );
        }
    }

    println!("\n## Sizes, memory, rates\n");
    println!("| dofs | threads | nodes | cells | nnz(K) | factor_len | fill factor_len/nnz(K lower) | VmHWM MB | RSS before MB | RSS after MB | assembly cells/s | kernel cells/s | assembly / (sym+factor) | residual |");
    println!("|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
    for (_, pair) in &results {
        for (c, t) in pair.iter().zip(thread_list) {
            let lower = (c.nnz + c.free) / 2;
            println!(
                "| {} | {t} | {} | {} | {} | {} | {:.1} | {} | {} | {} | {:.3e} | {:.3e} | {:.2} | {:.1e} |",
                c.dofs,
                c.nodes,
                c.cells,
                c.nnz,
                c.factor_len,
                c.factor_len as f64 / lower as f64,
                mb(c.hwm_kb),
                mb(c.rss_before_kb),
                mb(c.rss_after_kb),
                c.cells as f64 / c.assembly(),
                c.cells as f64 / c.kernels,
                c.assembly() / (c.symbolic + c.factor),
                c.residual
            );
        }
    }
    if std::env::var("FPZ_BENCH_EXPERIMENTS").map_or(true, |v| v != "0") {
        experiments(if quick { 0.315 } else { 0.1414 });
    }
    println!("\nload average at end: {}", loadavg());
}
