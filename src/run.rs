//! A whole run: scene → model → solve → outputs in OUT/ (fields, curve, summary).
//!
//! Without an interface the scene is linear: one solve at λ = 1, written to `fields.vtu`.
//! With an interface it is path-following: every converged step goes to `curve.csv` and (per
//! `output.vtk_every`) to `steps/step_NNNN.vtu`, collected in `fields.pvd`. `summary.json` is
//! written last; a failed run still writes it, with `status` saying why, and exits non-zero.

use crate::error::{Error, Result};
use crate::model::Model;
use crate::output::{atomic, curve, vtk};
use crate::post::crack_state::{crack_state, CrackState};
use crate::post::fields::fields;
use crate::scene::Scene;
use crate::solver::linear::{SparseSolver, Structure};
use crate::solver::newton::State;
use crate::solver::path::{self, Status, StepRecord};
use serde_json::{json, Value};
use std::path::Path;
use std::time::Instant;

/// Append `bytes` to an existing file (one write: a killed run leaves whole rows).
fn append(path: &Path, bytes: &[u8]) -> Result<()> {
    use std::io::Write;
    let mut f = std::fs::OpenOptions::new()
        .append(true)
        .open(path)
        .map_err(|e| Error::io(path, e))?;
    f.write_all(bytes).map_err(|e| Error::io(path, e))
}

/// Power / inverse-power iterations of the condition estimate (a lower bound of κ₂; its cost
/// is one extra factorization and 2 × this many products and solves).
const CONDITION_ITERATIONS: usize = 12;

/// Seconds between checkpoints while a run goes on (the last step is always checkpointed).
const CHECKPOINT_EVERY_S: f64 = 1.0;

/// What a run reports back (the summary, and whether it succeeded).
pub struct RunOutcome {
    pub summary: Value,
    pub failed: Option<String>,
}

fn mesh_json(model: &Model) -> Value {
    json!({
        "nodes": model.mesh.nodes.len(),
        "cells": model.mesh.cells.len(),
        "dofs": model.dofs.n_total(),
        "free_dofs": model.dofs.n_free,
        "interface_cells": model.interfaces.len(),
        "interface_h_mm": model.interface_h(),
    })
}

fn reactions_json(model: &Model, u_full: &[f64]) -> Value {
    let r = model.reactions(u_full);
    let mut m = serde_json::Map::new();
    for (name, nodes) in &model.probes.reaction_groups {
        let (rx, ry) = nodes
            .iter()
            .fold((0.0, 0.0), |(x, y), &k| (x + r[2 * k], y + r[2 * k + 1]));
        m.insert(name.clone(), json!([rx, ry]));
    }
    Value::Object(m)
}

/// |Σ q| over the loaded dofs: the magnitude of the reference load in N.
fn total_load(model: &Model) -> f64 {
    let (fx, fy) = (0..model.mesh.nodes.len()).fold((0.0, 0.0), |(x, y), k| {
        (x + model.q_full[2 * k], y + model.q_full[2 * k + 1])
    });
    (fx * fx + fy * fy).sqrt()
}

fn write_summary(out: &Path, summary: &Value) -> Result<()> {
    let text = serde_json::to_string_pretty(summary).expect("summary serializes");
    atomic::write_atomic(&out.join("summary.json"), text.as_bytes())
}

/// Run a scene, writing into `out` (created if needed).
pub fn run(scene: &Scene, out: &Path, threads: usize) -> Result<RunOutcome> {
    let t0 = Instant::now();
    // Bad input fails here, before anything is written.
    let model = Model::build(scene, threads)?;
    let existed = out.exists();
    std::fs::create_dir_all(out).map_err(|e| Error::io(out, e))?;
    let t_build = t0.elapsed().as_secs_f64();
    let result = if model.law.is_none() {
        run_linear(scene, &model, out, threads, t0, t_build)
    } else {
        run_path(scene, &model, out, threads, t0, t_build, None)
    };
    if result.is_err() && !existed {
        // An error before anything was written (e.g. found by the solver's setup) leaves no
        // empty output directory; `remove_dir` refuses a directory that holds files.
        let _ = std::fs::remove_dir(out);
    }
    result
}

/// Continue a stopped path-following run in `out` from its last converged step
/// (`OUT/checkpoint.bin`, see [`crate::checkpoint`]); the scene must be the stopped run's
/// (its analysis limits, e.g. `max_steps`, may be raised). Nothing is written when the
/// checkpoint is missing or does not fit the scene's model.
pub fn resume(scene: &Scene, out: &Path, threads: usize) -> Result<RunOutcome> {
    let t0 = Instant::now();
    let model = Model::build(scene, threads)?;
    if model.law.is_none() {
        return Err(Error::input(
            "--resume: the scene has no interface; a linear run has nothing to resume",
        ));
    }
    let ck = crate::checkpoint::read(out, model.dofs.n_free, model.interfaces.len())?;
    let t_build = t0.elapsed().as_secs_f64();
    run_path(scene, &model, out, threads, t0, t_build, Some(ck))
}

fn run_linear(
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
    let summary = json!({
        "title": scene.title,
        "analysis": "linear",
        "status": "completed",
        "mesh": mesh_json(model),
        "load_N": total_load(model),
        "deflection_mm": model.deflection(&u_full),
        "deflection_na_mm": model.deflection_na(&u_full),
        "cmod_mm": model.cmod(&u_full),
        "reactions_N": reactions_json(model, &u_full),
        "energy": { "elastic_J": 1e-3 * path::elastic_energy(model, &state) },
        "solver": {
            "method": method,
            "threads": threads,
            "nnz": model.pattern.nnz(),
            "factor_values": solver.factor_len(),
            "build_s": t_build,
            "factor_s": t_factor,
            "solve_s": t_solve,
            "wall_s": t0.elapsed().as_secs_f64(),
        },
    });
    write_summary(out, &summary)?;
    Ok(RunOutcome {
        summary,
        failed: None,
    })
}

fn run_path(
    scene: &Scene,
    model: &Model,
    out: &Path,
    threads: usize,
    t0: Instant,
    t_build: f64,
    resume: Option<crate::checkpoint::Checkpoint>,
) -> Result<RunOutcome> {
    let scale = total_load(model);
    // A half model carries half of every energy; reports are for the whole specimen.
    let energy_scale = if model.symmetry { 2.0 } else { 1.0 };
    let kj = 1e-3 * energy_scale;
    let t_setup = Instant::now();
    let mut corrector = path::Corrector::new(model, &scene.analysis, threads)?;
    let setup_s = t_setup.elapsed().as_secs_f64();
    // κ₂ of K₀ (src/solver/condition.rs): on the condensed solver's factorization of K₀ and,
    // with more than one thread, beside the path following; otherwise first, on its own.
    use crate::solver::condition::{estimate, estimate_factored};
    let (beside, condition_first) = match corrector.take_factored_k0() {
        Some(f) if threads > 1 => (Some(f), None),
        Some((solver, k0)) => (
            None,
            estimate_factored(&model.pattern, &k0, &solver, CONDITION_ITERATIONS).ok(),
        ),
        None => (None, estimate(model, threads, CONDITION_ITERATIONS).ok()),
    };
    // Created when the first field is written, so an input error found by the solver's setup
    // leaves no output behind.
    let steps_dir = out.join("steps");
    let every = scene.output.vtk_every;
    let mut csv = String::from(curve::HEADER);
    // The crack state of every converged step (lengths along the interface curve, mm).
    let mut crack_csv = String::from(
        "step,load_N,cmod_mm,traction_free_length_mm,process_zone_length_mm,crack_tip_mm,real_crack_tip_mm,crack_tip_y_mm,ctod_mm\n",
    );
    let mut pvd: Vec<(f64, String)> = Vec::new();
    let mut records: Vec<(StepRecord, CrackState)> = Vec::new();
    let mut peak: Option<(StepRecord, CrackState, State)> = None;
    let mut last: Option<State> = None;
    // Resuming: the recorder continues from the checkpoint's outputs.
    if let Some(ck) = &resume {
        let r = &ck.recorded;
        (csv, crack_csv, pvd, peak) = (
            r.curve_csv.clone(),
            r.crack_csv.clone(),
            r.pvd.clone(),
            r.peak.clone(),
        );
        records.push((ck.cursor.rec.clone(), r.last_crack.clone()));
        last = Some(ck.cursor.committed.clone());
    }
    let progress = crate::progress::Progress::new();
    let mut last_checkpoint: Option<Instant> = None;
    let mut unsaved = false;
    let mut first_rows = true;
    let (spec, c0) = (&scene.analysis, resume.map(|c| c.cursor));
    let (stats, condition) = std::thread::scope(|scope| {
        let job = beside.map(|(solver, k0)| {
            let pattern = &model.pattern;
            scope.spawn(move || estimate_factored(pattern, &k0, &solver, CONDITION_ITERATIONS))
        });
        let t_path = Instant::now();
        let stats = path::run_resumable(
            model,
            spec,
            &mut corrector,
            c0,
            |rec, state, cursor, corrector| {
                let (csv_len, crack_len) = (csv.len(), crack_csv.len());
                curve::row(rec, scale, energy_scale, &mut csv);
                let cs = crack_state(model, state);
                let is_peak = peak
                    .as_ref()
                    .is_none_or(|(p, _, _)| rec.lambda.abs() > p.lambda.abs());
                if is_peak {
                    peak = Some((rec.clone(), cs.clone(), state.clone()));
                }
                if every > 0 && rec.step % every == 0 {
                    let name = format!("steps/step_{:05}.vtu", rec.step);
                    let (pf, cf) = fields(model, &*corrector.whole(model, state)?)?;
                    std::fs::create_dir_all(&steps_dir).map_err(|e| Error::io(&steps_dir, e))?;
                    vtk::write_vtu(&out.join(&name), &model.mesh, &pf, &cf)?;
                    pvd.push((rec.step as f64, name));
                    vtk::write_pvd(&out.join("fields.pvd"), &pvd)?;
                }
                crack_csv.push_str(&format!(
                    "{},{:.9e},{},{:.6e},{:.6e},{:.6e},{:.6e},{:.6e},{:.6e}\n",
                    rec.step,
                    rec.lambda * scale,
                    rec.cmod.map_or(String::new(), |v| format!("{v:.9e}")),
                    cs.traction_free_length_mm,
                    cs.process_zone_length_mm,
                    cs.crack_tip_mm,
                    cs.real_crack_tip_mm,
                    cs.crack_tip_xy[1],
                    cs.ctod_mm
                ));
                // The first write of a run replaces the files whole (header and, on resume, the rows
                // so far); later steps append their row, so a stopped run keeps every converged row.
                for (name, text, old) in [
                    ("curve.csv", &csv, csv_len),
                    ("crack_state.csv", &crack_csv, crack_len),
                ] {
                    let path = out.join(name);
                    if first_rows {
                        atomic::write_replace(&path, text.as_bytes())?;
                    } else {
                        append(&path, &text.as_bytes()[old..])?;
                    }
                }
                first_rows = false;
                progress.step(rec.step, rec.lambda * scale, rec.cmod.unwrap_or(0.0));
                records.push((rec.clone(), cs));
                match cursor {
                    None => last = Some(state.clone()),
                    // At most one checkpoint a second while running (each is a rename over the
                    // last, which the file system flushes); the newest one is always written at
                    // the end.
                    Some(make) => {
                        if last_checkpoint
                            .is_none_or(|t| t.elapsed().as_secs_f64() >= CHECKPOINT_EVERY_S)
                        {
                            let recorded = recorded(&csv, &crack_csv, &pvd, &peak, &records);
                            crate::checkpoint::write(out, &checkpoint(model, make(), recorded))?;
                            last_checkpoint = Some(Instant::now());
                            unsaved = false;
                        } else {
                            unsaved = true;
                        }
                    }
                }
                Ok(())
            },
        );
        let path_s = t_path.elapsed().as_secs_f64();
        let condition = match job {
            Some(h) => h.join().ok().and_then(|r| r.ok()),
            None => condition_first,
        };
        (stats.map(|s| (s, path_s)), condition)
    });
    let (stats, path_s) = stats?;
    if let (true, Some(c)) = (unsaved, &stats.cursor) {
        let recorded = recorded(&csv, &crack_csv, &pvd, &peak, &records);
        crate::checkpoint::write(out, &checkpoint(model, c.clone(), recorded))?;
    }
    let last = stats
        .cursor
        .as_ref()
        .map(|c| &c.committed)
        .or(last.as_ref());
    progress.finish();
    // The peak and the last state always get fields.
    if every > 0 {
        for (step, st) in [
            peak.as_ref().map(|(r, _, s)| (r.step, s)),
            last.map(|s| (records.last().map_or(0, |r| r.0.step), s)),
        ]
        .into_iter()
        .flatten()
        {
            if step % every != 0 {
                let name = format!("steps/step_{step:05}.vtu");
                let (pf, cf) = fields(model, &*corrector.whole(model, st)?)?;
                vtk::write_vtu(&out.join(&name), &model.mesh, &pf, &cf)?;
                pvd.push((step as f64, name));
            }
        }
        pvd.sort_by(|a, b| a.0.total_cmp(&b.0));
        pvd.dedup_by(|a, b| a.0 == b.0);
        vtk::write_pvd(&out.join("fields.pvd"), &pvd)?;
    }
    let (status, failed) = match &stats.status {
        Status::Completed(why) => (format!("completed: {why}"), None),
        Status::Failed(why) => (format!("failed: {why}"), Some(why.clone())),
    };
    let last_rec = records.last().map(|r| r.0.clone());
    let peak_json = peak.as_ref().map(|(r, cs, _)| {
        json!({
            "load_N": r.lambda.abs() * scale,
            "cmod_mm": r.cmod,
            "deflection_mm": r.deflection,
            "step": r.step,
            "traction_free_length_mm": cs.traction_free_length_mm,
            "process_zone_length_mm": cs.process_zone_length_mm,
            "crack_tip_mm": cs.crack_tip_mm,
            "real_crack_tip_mm": cs.real_crack_tip_mm,
            "crack_tip_xy_mm": cs.crack_tip_xy,
            "ctod_mm": cs.ctod_mm,
            "cohesionless_crack": cs.traction_free_length_mm > 0.0,
        })
    });
    let law = model.law.as_deref().expect("path runs have a law");
    let warnings = under_resolution_warning(model, peak.as_ref().map(|p| &p.1));
    for w in &warnings {
        eprintln!("fpz: warning: {w}");
    }
    let ligament: f64 = model.interfaces.iter().map(|i| i.geometry.length).sum();
    let summary = json!({
        "title": scene.title,
        "analysis": "path_following",
        "status": status,
        "control": scene.analysis.control,
        "mesh": mesh_json(model),
        "law": {
            "strength_MPa": law.strength(),
            "fracture_energy_N_per_mm": law.fracture_energy(),
            "critical_opening_mm": law.critical_opening(),
            "penalty_MPa_per_mm": law.normal_stiffness(),
            "integration": format!("{:?}", model.rule).to_lowercase(),
        },
        "peak": peak_json,
        "energy": last_rec.as_ref().map(|r| json!({
            "external_work_J": kj * r.external_work,
            "elastic_J": kj * r.elastic_energy,
            "dissipated_J": kj * r.dissipated,
            "balance_error_J": kj * (r.external_work - r.elastic_energy - r.dissipated),
            "fracture_energy_of_ligament_J": 1e-3 * law.fracture_energy() * ligament * model.thickness,
        })),
        "symmetry_half_model": model.symmetry,
        "warnings": warnings,
        "final": last_rec.as_ref().map(|r| json!({
            "load_N": r.lambda.abs() * scale,
            "cmod_mm": r.cmod,
            "step": r.step,
        })),
        "solver": {
            "kind": stats.solver,
            "condition_estimate": condition.map(|c| c.condition_estimate),
            "condition": condition,
            "interface_unknowns": stats.interface_unknowns,
            "steps": stats.steps,
            "newton_iterations": stats.newton_iterations,
            "cutbacks": stats.cutbacks,
            "threads": threads,
            "build_s": t_build,
            // the corrector's setup (condensed: ordering, factorization, reductions), the
            // path following, and everything
            "setup_s": setup_s,
            "path_s": path_s,
            "wall_s": t0.elapsed().as_secs_f64(),
        },
    });
    write_summary(out, &summary)?;
    crate::output::report::write_run_report(out, &scene.title, &scene.source, &summary)?;
    Ok(RunOutcome { summary, failed })
}

/// What the recorder has written so far, for a checkpoint.
fn recorded(
    csv: &str,
    crack_csv: &str,
    pvd: &[(f64, String)],
    peak: &Option<(StepRecord, CrackState, State)>,
    records: &[(StepRecord, CrackState)],
) -> crate::checkpoint::Recorded {
    crate::checkpoint::Recorded {
        curve_csv: csv.to_string(),
        crack_csv: crack_csv.to_string(),
        pvd: pvd.to_vec(),
        peak: peak.clone(),
        last_crack: records.last().map(|r| r.1.clone()).unwrap_or_default(),
    }
}

/// Everything needed to continue from a step (src/checkpoint.rs).
fn checkpoint(
    model: &Model,
    cursor: crate::checkpoint::Cursor,
    recorded: crate::checkpoint::Recorded,
) -> crate::checkpoint::Checkpoint {
    crate::checkpoint::Checkpoint {
        free_dofs: model.dofs.n_free,
        interface_cells: model.interfaces.len(),
        cursor,
        recorded,
    }
}

/// Fewer than 3 interface cells across the process zone at the peak: the cohesive stresses are
/// under-resolved (the peak load and the crack state then depend on the mesh). Returns the
/// warning with its numbers (process-zone length, mean interface cell length, their ratio).
fn under_resolution_warning(model: &Model, peak: Option<&CrackState>) -> Vec<String> {
    let (Some(cs), Some(h)) = (peak, model.interface_h()) else {
        return Vec::new();
    };
    let cells = cs.process_zone_length_mm / h;
    if cs.process_zone_length_mm <= 0.0 {
        vec![format!(
            "cohesive zone under-resolved: no softening interface point at the peak (process zone 0 of 3 interface cells of {h:.4} mm needed) — the peak is the elastic limit of the first point; refine the mesh along the interface (h well below the process-zone length, of the order of l_ch = E G_F / f_t²)"
        )]
    } else if cells < 3.0 {
        vec![format!(
            "cohesive zone under-resolved: the process zone at the peak is {:.4} mm long, {:.2} interface cells of {:.4} mm (fewer than 3); refine the mesh along the interface (h ≤ {:.4} mm)",
            cs.process_zone_length_mm,
            cells,
            h,
            cs.process_zone_length_mm / 3.0
        )]
    } else {
        Vec::new()
    }
}
