//! Build step 4, boundary conditions: the supports fix dofs (the dof map numbers the rest),
//! and the loads make the reference load vector q, of which the solver applies λ q.

use super::mesh_load::group_nodes;
use crate::dofs::DofMap;
use crate::error::Result;
use crate::mesh::Mesh;
use crate::scene::Scene;

/// The dof map of the supports' prescribed values; on a half model the plus copies of the
/// interface nodes are images of the minus face (u⁺ = M u⁻), not unknowns, so they are fixed
/// too. Refuses a mesh part left free to move as a rigid body.
pub(super) fn supports(
    scene: &Scene,
    mesh: &Mesh,
    pairs: &[(usize, usize)],
    symmetry: bool,
) -> Result<DofMap> {
    let mut fixed = Vec::new();
    for s in &scene.supports {
        let nodes = group_nodes(mesh, &s.group, "support")?;
        for &n in &nodes {
            if let Some(x) = s.x {
                fixed.push((2 * n, x.0));
            }
            if let Some(y) = s.y {
                fixed.push((2 * n + 1, y.0));
            }
        }
    }
    if symmetry {
        for &(_, p) in pairs {
            fixed.extend([(2 * p, 0.0), (2 * p + 1, 0.0)]);
        }
    }
    let dofs = DofMap::new(mesh.nodes.len(), &fixed)?;
    dofs.check_supports(mesh)?;
    Ok(dofs)
}

/// The reference load q on all dofs and on the free dofs. A load on an edge group is a
/// uniform line load of resultant f: each edge e carries f·ℓ_e/ℓ, half per node; a load on a
/// node group is shared equally by its nodes.
pub(super) fn reference_load(
    scene: &Scene,
    mesh: &Mesh,
    dofs: &DofMap,
) -> Result<(Vec<f64>, Vec<f64>)> {
    let mut q_full = vec![0.0; dofs.n_total()];
    for l in &scene.loads {
        let f = [l.fx.map_or(0.0, |v| v.0), l.fy.map_or(0.0, |v| v.0)];
        if let Some(edges) = mesh.groups.edges.get(&l.group) {
            let len = |e: &[usize; 2]| {
                let (a, b) = (mesh.nodes[e[0]], mesh.nodes[e[1]]);
                ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt()
            };
            let total: f64 = edges.iter().map(len).sum();
            for e in edges {
                let share = 0.5 * len(e) / total;
                for &n in e {
                    for c in 0..2 {
                        q_full[2 * n + c] += share * f[c];
                    }
                }
            }
        } else {
            let nodes = group_nodes(mesh, &l.group, "load")?;
            for &n in &nodes {
                for c in 0..2 {
                    q_full[2 * n + c] += f[c] / nodes.len() as f64;
                }
            }
        }
    }
    let mut q = vec![0.0; dofs.n_free];
    dofs.restrict(&q_full, &mut q);
    Ok((q_full, q))
}
