//! Build step 1, the mesh and its groups: read from a file or generated from `[mesh.beam]`,
//! and node groups looked up by name with an error that lists what the mesh has.

use crate::error::{Error, Result};
use crate::mesh::Mesh;
use crate::scene::{MeshSpec, Scene};

/// The scene's mesh: a file (relative paths from the scene's directory) or the generated
/// three-point-bending beam, whose notch must have a width.
pub(super) fn load_mesh(scene: &Scene) -> Result<Mesh> {
    match &scene.mesh {
        MeshSpec::File { path } => {
            let p = if path.is_absolute() {
                path.clone()
            } else {
                scene.base_dir.join(path)
            };
            crate::mesh::read(&p)
        }
        MeshSpec::Beam(b) => {
            let spec = b.to_spec();
            if spec.notch_width == 0.0 && spec.notch_length > 0.0 {
                // The generator's grid would leave the material below y = a bonded (no
                // crack at all) and put both CMOD points (±w/2, 0) on one node.
                return Err(Error::input(format!(
                    "mesh.beam: notch_width = 0 with notch_length = {}: a zero-width notch (a pre-existing traction-free crack) is not supported and would put both CMOD points on one node; give the notch a width > 0 (e.g. notch_width = h_min = {}), or notch_length = 0 for an un-notched beam (its crack starts at the bottom face)",
                    spec.notch_length, spec.h_min
                )));
            }
            crate::mesh::generate::three_point_bending(&spec)
        }
    }
}

/// The nodes of group `name`; `what` names the scene entry that asked for it.
pub(super) fn group_nodes(mesh: &Mesh, name: &str, what: &str) -> Result<Vec<usize>> {
    mesh.group_nodes(name).ok_or_else(|| {
        Error::input(format!(
            "{what}: unknown group '{name}'; the mesh has: {}",
            mesh.group_names().join(", ")
        ))
    })
}
