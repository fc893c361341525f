//! The linear run (a scene without an interface): K u = q − K_fd u_d at λ = 1, written to
//! `fields.vtu` and `summary.json`.

use super::summary::{self, LinearEnergy, LinearSolver, LinearSummary, MeshSummary};
use super::{total_load, RunOutcome};
use crate::error::Result;
use crate::model::Model;
use crate::output::vtk;
use crate::post::fields::fields;
use crate::scene::Scene;
use crate::solver::energy::elastic_energy;
use crate::solver::linear::{SparseSolver, Structure};
use crate::solver::newton::State;
use std::path::Path;
use std::time::Instant;

pub(super) fn run(
    scene: &Scene,
    model: &Model,
    out: &Path,
    threads: usize,
    t0: Instant,
    t_build: f64,
) -> Result<RunOutcome> {
    let t1 = Instant::now();
    let mut solver = SparseSolver::new(model.pattern.symbolic.as_ref(), threads)?;
    let method = solver.factor(model.pattern.matrix(&model.k_bulk), Structure::Spd)?;
    let t_factor = t1.elapsed().as_secs_f64();
    // K u = q − K_fd u_d
    let mut u: Vec<f64> = model
        .q
        .iter()
        .zip(&model.f_prescribed)
        .map(|(q, f)| q - f)
        .collect();
    solver.solve_in_place(&mut u, 1)?;
    let t_solve = t1.elapsed().as_secs_f64() - t_factor;
    let state = State {
        u,
        lambda: 1.0,
        history: Vec::new(),
        dissipated: 0.0,
        stored_interface: 0.0,
        pending: None,
    };
    let mut u_full = vec![0.0; model.dofs.n_total()];
    model.expand(&state.u, &mut u_full);
    let (pf, cf) = fields(model, &state)?;
    vtk::write_vtu(&out.join("fields.vtu"), &model.mesh, &pf, &cf)?;
    let summary = LinearSummary {
        title: scene.title.clone(),
        analysis: "linear",
        status: "completed",
        mesh: MeshSummary::of(model),
        load_n: total_load(model),
        deflection_mm: model.deflection(&u_full),
        deflection_na_mm: model.deflection_na(&u_full),
        cmod_mm: model.cmod(&u_full),
        reactions_n: summary::reactions(model, &u_full),
        energy: LinearEnergy {
            elastic_j: 1e-3 * elastic_energy(model, &state),
        },
        solver: LinearSolver {
            method,
            threads,
            nnz: model.pattern.nnz(),
            factor_values: solver.factor_len(),
            build_s: t_build,
            factor_s: t_factor,
            solve_s: t_solve,
            wall_s: t0.elapsed().as_secs_f64(),
        },
    };
    Ok(RunOutcome {
        summary: summary::write(out, &summary)?,
        failed: None,
        warnings: Vec::new(),
    })
}
