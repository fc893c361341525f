//! Build step 3, the interface: the mesh is split along the scene's curve (minus/plus node
//! pairs, one zero-thickness cell per curve edge), the cohesive law is built with its default
//! penalty K_n = penalty_factor · E_max / h̄ (h̄ the mean interface cell length), and each
//! inserted cell gets its mid-surface geometry.

use crate::cohesive::CohesiveLaw;
use crate::element::interface_cell::{InterfaceGeometry, InterfaceRule};
use crate::error::{Error, Result};
use crate::material::elastic::Elastic;
use crate::mesh::{interface, Mesh};
use crate::scene::Scene;

/// A cohesive cell: geometry, law and integration rule.
#[derive(Clone, Debug)]
pub struct InterfaceCell {
    pub cell: usize,
    pub geometry: InterfaceGeometry,
}

/// The interface part of a model; empty (no law, no cells) when the scene has no interface.
pub(super) struct Interface {
    /// (minus, plus) node pairs along the interface, in curve order.
    pub pairs: Vec<(usize, usize)>,
    pub law: Option<Box<dyn CohesiveLaw>>,
    pub rule: InterfaceRule,
    pub cells: Vec<InterfaceCell>,
    /// The curve is a symmetry plane of a half model (u⁺ = M u⁻).
    pub symmetry: bool,
}

/// Insert the scene's interface into `mesh`; `materials` set the default penalty.
pub(super) fn insert_interface(
    scene: &Scene,
    mesh: &mut Mesh,
    materials: &[Elastic],
) -> Result<Interface> {
    let Some(spec) = &scene.interface else {
        return Ok(Interface {
            pairs: Vec::new(),
            law: None,
            rule: InterfaceRule::Lobatto,
            cells: Vec::new(),
            symmetry: false,
        });
    };
    let split = interface::insert(mesh, &spec.curve, "interface")?;
    let mean_h = split
        .cells
        .iter()
        .map(|&c| {
            let n = &mesh.cells[c].nodes;
            let (a, b) = (mesh.nodes[n[0]], mesh.nodes[n[1]]);
            ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt()
        })
        .sum::<f64>()
        / split.cells.len() as f64;
    let e_max = materials.iter().map(|m| m.e).fold(0.0, f64::max);
    let default_penalty = spec.penalty_factor * e_max / mean_h;
    let law = spec
        .law
        .build(default_penalty)
        .map_err(|e| Error::input(format!("interface law: {e}")))?;
    let mut cells = Vec::with_capacity(split.cells.len());
    for &c in &split.cells {
        let n = &mesh.cells[c].nodes;
        let coords = [n[0], n[1], n[2], n[3]].map(|k| mesh.nodes[k]);
        let geometry = InterfaceGeometry::new(&coords)
            .map_err(|e| Error::input(format!("interface cell {c}: {e}")))?;
        cells.push(InterfaceCell { cell: c, geometry });
    }
    Ok(Interface {
        pairs: split.pairs,
        law: Some(law),
        rule: spec.integration,
        cells,
        symmetry: spec.symmetry,
    })
}
