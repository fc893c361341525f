//! `fpz check FILE`: validate a scene (building its model), a mesh or a measured-data table,
//! and print one line saying what it holds.

use super::scene_arg::load_any_scene;
use fpz::error::{Error, Result};
use fpz::scene::particles::ParticleScene;
use fpz::scene::SceneKind;
use std::path::Path;

#[derive(clap::Args)]
#[command(after_help = "Examples:
  fpz check scenes/cn5-1.toml
  fpz check scenes/cn5-1-bpm.toml          # a particle scene: counts, law, time step
  fpz check meshes/cn5-1-medium.msh
  fpz check dic_points.csv")]
pub struct CheckArgs {
    /// A scene (.toml: finite-element or particle), a mesh (.msh, .vtu, .vtk) or a
    /// measured-data table.
    file: String,
}

pub fn execute(args: CheckArgs) -> Result<()> {
    let file = args.file;
    if file.ends_with(".toml") || file.starts_with("builtin:") {
        check_scene(&file)
    } else if [".csv", ".txt", ".dat", ".tsv"]
        .iter()
        .any(|e| file.to_lowercase().ends_with(e))
    {
        check_measured(&file)
    } else {
        check_mesh(&file)
    }
}

fn check_scene(file: &str) -> Result<()> {
    let scene = match load_any_scene(Some(file))? {
        SceneKind::Continuum(scene) => scene,
        SceneKind::Particles(scene) => return check_particle_scene(file, &scene),
    };
    let model = fpz::model::Model::build(&scene, 1)?;
    println!(
        "{file}: valid scene — {} nodes, {} cells ({} interface), {} free dofs",
        model.mesh.nodes.len(),
        model.mesh.cells.len(),
        model.interfaces.len(),
        model.dofs.n_free
    );
    Ok(())
}

/// A particle scene: its plan (predicted counts, the law's openings, the time step), without
/// genesis.
fn check_particle_scene(file: &str, scene: &ParticleScene) -> Result<()> {
    let plan = fpz::run::particles::plan(scene)?;
    let (e, l) = (&plan.estimate, &scene.particles.law);
    let g = &plan.geometry;
    println!(
        "{file}: valid particle scene — {} × {} mm beam, radii {}–{} mm: ≈ {:.0} particles, \
         ≈ {:.0} bonds (porosity {}, Z {} assumed); K_n = {} MPa, K_s = {} MPa, n_b = {} N/mm, \
         s_b = {} N/mm, K_np = {} MPa, μ = {}: n_b/K_n = {:.4e} mm, δ_c = {:.4e} mm; \
         Δt ≈ {:.3e} s ({:.3e} mm of {} per step); rate: {}{}",
        g.length,
        g.height,
        scene.particles.r_min.0,
        scene.particles.r_max.0,
        e.particles,
        e.bonds,
        e.assumed_porosity,
        e.assumed_coordination,
        l.kn.0,
        l.ks.0,
        l.nb.0,
        l.sb.0,
        l.knp.0,
        l.friction,
        e.strength_opening_mm,
        e.critical_opening_mm,
        e.time_step_s,
        e.control_per_step_mm,
        match scene.analysis.control {
            fpz::scene::particles::ParticleControl::Cmod => "CMOD",
            fpz::scene::particles::ParticleControl::Pin => "pin displacement",
        },
        fpz::run::particles::describe_schedule(&plan.schedule, scene.analysis.rate.0),
        match scene.static_settings()? {
            Some(st) => format!(
                " (the time column only); solver static: increments of {:e} mm (smallest \
                 {:e} mm), equilibrium tolerance {:e}, {} Newton iterations, {} breaks per \
                 increment, {}{}",
                st.step,
                st.min_step,
                st.tolerance,
                st.max_iterations,
                st.max_breaks,
                match st.body_contact {
                    fpz::bpm::supports::BodyContact::Exact => "bodies seated on the face",
                    fpz::bpm::supports::BodyContact::Vertical => {
                        "bodies in vertical contact from the first increment"
                    }
                },
                match scene.far_field()? {
                    Some(f) => format!(
                        "; far field condensed beyond |x| > {} mm and R_s + {} mm of the \
                         rollers ({} pieces a side)",
                        f.band, f.island, f.pieces
                    ),
                    None => String::new(),
                }
            ),
            None => String::new(),
        }
    );
    Ok(())
}

/// Measured displacements (DIC / BPM tables).
fn check_measured(file: &str) -> Result<()> {
    let raw = fpz::results::measured::read_raw(Path::new(file))?;
    println!(
        "{file}: valid measured data — {} points{}",
        raw.xy.len(),
        if raw.strain.is_some() {
            ", with strains"
        } else {
            ""
        }
    );
    Ok(())
}

fn check_mesh(file: &str) -> Result<()> {
    let mesh = fpz::mesh::read(Path::new(file))?;
    fpz::mesh::check(&mesh).map_err(|e| Error::input(format!("{file}: {e}")))?;
    println!(
        "{file}: valid mesh — {} nodes, {} cells; groups: {}",
        mesh.nodes.len(),
        mesh.cells.len(),
        mesh.group_names().join(", ")
    );
    Ok(())
}
