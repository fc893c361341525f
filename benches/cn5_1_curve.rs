//! CN5-1 full-curve benchmark: the whole load–CMOD curve to 20 % post-peak (CMOD control, the
//! default scene's law and steps, no VTK output) with the full sparse Newton and with the
//! condensed interface solver, next to one sparse factorization plus solve of the same mesh,
//! at about 50 k, 200 k and 1 M dofs. Prints a Markdown table with the ratios
//! curve wall / (one factorization + solve), (curve − model build) / (symbolic analysis + one
//! factorization + solve) — like for like: both include an ordering, a factorization and
//! solves — and full / condensed.
//!
//! ```sh
//! cargo bench --bench cn5_1_curve                     # 50 k, 200 k, 1 M dofs
//! FPZ_BENCH_QUICK=1 cargo bench --bench cn5_1_curve   # 50 k only
//! FPZ_BENCH_FULL=1 cargo bench --bench cn5_1_curve    # the full solver above 100 k dofs too
//! ```
//!
//! Meshes: the built-in generator with uniform cells (growth = 1, h_max = h_min = h), Q4 cells
//! with the QM6 formulation, interface along the ligament with Lobatto points. The full
//! solver above 100 k dofs takes minutes and is skipped unless FPZ_BENCH_FULL=1.
//!
//! "one factorization + solve": the same generated mesh without the interface (the split
//! mesh's bulk matrix alone is singular: the two halves touch only through the interface),
//! symbolic analysis, numeric LLᵀ/LDLᵀ and one solve, through `SparseSolver` as `fpz solve`
//! of a linear scene uses it; the symbolic analysis is reported separately.
//! "curve": `fpz::run::run` of the fracture scene, wall time of the whole call (model build
//! included) and the solve part (wall − build).

use fpz::model::Model;
use fpz::solver::linear::{SparseSolver, Structure};
use std::time::Instant;

// Benches cannot `mod` tests/common by its default path.
#[path = "../tests/common/mod.rs"]
mod common;
use common::cn5_1::{cn5_1_scene, Cn5_1Scene};
use common::scratch::scratch_dir;

/// The CN5-1 beam on uniform Q4 cells of size h (QM6), no VTK output.
fn beam(h: f64) -> Cn5_1Scene {
    cn5_1_scene()
        .title(&format!("bench: CN5-1 curve, uniform h = {h} mm"))
        .h_min(h)
        .h_max(h)
        .growth(1.0)
        .kind("q4")
        .formulation("qm6")
        .vtk_every(0)
}

struct Factor {
    dofs: usize,
    symbolic_s: f64,
    factor_solve_s: f64,
}

/// Symbolic analysis, then numeric factorization + one solve of the elastic mesh.
fn one_factorization(h: f64, threads: usize) -> Factor {
    let scene = beam(h).control("load").scene();
    let model = Model::build(&scene, threads).expect("model");
    let t0 = Instant::now();
    let mut solver = SparseSolver::new(model.pattern.symbolic.as_ref(), threads).expect("symbolic");
    let symbolic_s = t0.elapsed().as_secs_f64();
    let t1 = Instant::now();
    solver
        .factor(model.pattern.matrix(&model.k_bulk), Structure::Spd)
        .expect("factor");
    let mut u: Vec<f64> = model
        .q
        .iter()
        .zip(&model.f_prescribed)
        .map(|(q, f)| q - f)
        .collect();
    solver.solve_in_place(&mut u, 1).expect("solve");
    std::hint::black_box(&u);
    Factor {
        dofs: model.dofs.n_free,
        symbolic_s,
        factor_solve_s: t1.elapsed().as_secs_f64(),
    }
}

struct Curve {
    dofs: u64,
    wall_s: f64,
    solve_s: f64,
    steps: u64,
    iterations: u64,
    peak_n: f64,
    kind: String,
}

fn curve(h: f64, kind: &str, threads: usize) -> Curve {
    let scene = beam(h)
        .linear_law("2.0 MPa", "52 N/m")
        .integration("lobatto")
        .penalty_factor(100.0)
        .control("cmod")
        .step(0.001)
        .max_step(0.004)
        .stop_load_fraction(0.2)
        .solver(kind)
        .scene();
    let out = scratch_dir(&format!("{kind}-{h}"));
    let t0 = Instant::now();
    let o = fpz::run::run(&scene, &out, threads).expect("run");
    let wall_s = t0.elapsed().as_secs_f64();
    let _ = std::fs::remove_dir_all(&out);
    let s = &o.summary;
    assert!(o.failed.is_none(), "{kind} run failed: {:?}", o.failed);
    let build = s["solver"]["build_s"].as_f64().unwrap_or(0.0);
    Curve {
        dofs: s["mesh"]["free_dofs"].as_u64().unwrap_or(0),
        wall_s,
        solve_s: wall_s - build,
        steps: s["solver"]["steps"].as_u64().unwrap_or(0),
        iterations: s["solver"]["newton_iterations"].as_u64().unwrap_or(0),
        peak_n: s["peak"]["load_N"].as_f64().unwrap_or(f64::NAN),
        kind: s["solver"]["kind"].as_str().unwrap_or("").to_string(),
    }
}

fn main() {
    let quick = std::env::var("FPZ_BENCH_QUICK").is_ok_and(|v| v == "1");
    let force_full = std::env::var("FPZ_BENCH_FULL").is_ok_and(|v| v == "1");
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    // h → free dofs of the uniform Q4 mesh: ≈ 2 · 160 · 62.46 / h² (50 k, 200 k, 1 M).
    let mut sizes = vec![0.63];
    if !quick {
        sizes.extend([0.315, 0.1414]);
    }
    println!("CN5-1 curve to 20 % post-peak, {threads} threads\n");
    println!("| h (mm) | free dofs (elastic / fracture) | symbolic (s) | one factorization + solve (s) | solver | steps | Newton its | curve wall (s) | curve − build (s) | curve wall / (factorization + solve) | (curve − build) / (symbolic + factorization + solve) | peak (N) |");
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|");
    let mut ratio_rows = Vec::new();
    for &h in &sizes {
        let f = one_factorization(h, threads);
        let mut times = Vec::new();
        for kind in ["condensed", "full"] {
            if kind == "full" && f.dofs > 100_000 && !force_full {
                println!("| {h} | {} | | | full | skipped above 100 k dofs (FPZ_BENCH_FULL=1 runs it) | | | | | | |", f.dofs);
                continue;
            }
            let c = curve(h, kind, threads);
            println!(
                "| {h} | {} / {} | {:.3} | {:.3} | {} | {} | {} | {:.2} | {:.2} | {:.1} | {:.1} | {:.1} |",
                f.dofs,
                c.dofs,
                f.symbolic_s,
                f.factor_solve_s,
                c.kind,
                c.steps,
                c.iterations,
                c.wall_s,
                c.solve_s,
                c.wall_s / f.factor_solve_s,
                c.solve_s / (f.symbolic_s + f.factor_solve_s),
                c.peak_n
            );
            times.push((kind, c.wall_s));
        }
        if let [(_, cond), (_, full)] = times[..] {
            ratio_rows.push((h, f.dofs, full / cond));
        }
    }
    println!("\n| h (mm) | free dofs | full / condensed (curve wall) |\n|---|---|---|");
    for (h, d, r) in ratio_rows {
        println!("| {h} | {d} | {r:.1} |");
    }
}
