//! `fpz check FILE`: validate a scene (building its model), a mesh or a measured-data table,
//! and print one line saying what it holds.

use super::scene_arg::load_scene;
use fpz::error::{Error, Result};
use std::path::Path;

#[derive(clap::Args)]
#[command(after_help = "Examples:
  fpz check scenes/cn5-1.toml
  fpz check meshes/cn5-1-medium.msh
  fpz check dic_points.csv")]
pub struct CheckArgs {
    /// A scene (.toml) or a mesh (.msh, .vtu, .vtk).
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
    let scene = load_scene(Some(file))?;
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
