//! The discrete model: mesh with interfaces inserted, dof map, elements with their materials
//! and laws, the reference load q, and the assembled (linear) bulk stiffness.
//!
//! Residual of the nonlinear problem on the free dofs:
//!   r(u, λ) = K_bulk u + f_coh(u; κ) + f_d − λ q,
//! with f_coh = Σ_e ∫ Bᵀ t(⟦u⟧) B_thk dΓ and f_d the force of the prescribed dofs.
//!
//! [`Model::build`] runs the steps in order, one file each: the mesh and its groups
//! (`mesh_load`), materials (`materials`), the interface (`interface`), supports and loads
//! (`boundary_conditions`), probes (`probes`), then the bulk stiffness
//! ([`assembly::bulk`]). The half-model mirror u⁺ = M u⁻ is in `symmetry`; the
//! cohesive pass f_coh is [`assembly::interface`].

pub mod assembly;
mod boundary_conditions;
mod interface;
mod materials;
mod mesh_load;
mod probes;
pub(crate) mod symmetry;

pub use assembly::interface::{CohesiveSums, TangentSink};
pub use interface::InterfaceCell;
pub use materials::BulkCell;
pub use probes::Probes;

use crate::cohesive::{CohesiveLaw, History};
use crate::dofs::DofMap;
use crate::element::interface_cell::InterfaceRule;
use crate::error::Result;
use crate::material::elastic::Elastic;
use crate::mesh::Mesh;
use crate::scene::Scene;
use assembly::bulk::{self, BoundaryCell};
use assembly::{interface as cohesive_pass, Pattern};

pub struct Model {
    pub mesh: Mesh,
    pub dofs: DofMap,
    pub thickness: f64,
    pub materials: Vec<Elastic>,
    pub bulk: Vec<BulkCell>,
    pub interfaces: Vec<InterfaceCell>,
    pub law: Option<Box<dyn CohesiveLaw>>,
    pub rule: InterfaceRule,
    /// (minus, plus) node pairs along the interface, in curve order.
    pub pairs: Vec<(usize, usize)>,
    /// The interface is a symmetry plane: plus nodes mirror their minus twins (u⁺ = M u⁻).
    pub symmetry: bool,
    /// Reference load on all dofs (full vector) and on the free dofs.
    pub q_full: Vec<f64>,
    pub q: Vec<f64>,
    pub pattern: Pattern,
    /// Bulk stiffness values in `pattern` order.
    pub k_bulk: Vec<f64>,
    /// Force on the free dofs from the prescribed values, K_fd u_d.
    pub f_prescribed: Vec<f64>,
    /// Stiffness of the cells that touch a prescribed dof (for reactions), with their dofs.
    boundary: Vec<BoundaryCell>,
    pub probes: Probes,
}

impl Model {
    /// Build the model of a scene: read or generate the mesh, split it along the interface,
    /// number dofs, compute element matrices and assemble the bulk stiffness.
    pub fn build(scene: &Scene, threads: usize) -> Result<Model> {
        let mut mesh = mesh_load::load_mesh(scene)?;
        let thickness = scene.thickness.0;
        let (materials, bulk) = materials::assign_materials(scene, &mesh)?;
        let interface = interface::insert_interface(scene, &mut mesh, &materials)?;
        let dofs =
            boundary_conditions::supports(scene, &mesh, &interface.pairs, interface.symmetry)?;
        let (q_full, q) = boundary_conditions::reference_load(scene, &mesh, &dofs)?;
        let probes = Probes::resolve(&mesh, scene, interface.symmetry)?;
        let pattern = Pattern::new(&mesh, &dofs);
        let stiffness = bulk::assemble(
            &mesh, &dofs, &pattern, &bulk, &materials, thickness, threads,
        )?;
        Ok(Model {
            mesh,
            dofs,
            thickness,
            materials,
            bulk,
            interfaces: interface.cells,
            law: interface.law,
            rule: interface.rule,
            pairs: interface.pairs,
            symmetry: interface.symmetry,
            q_full,
            q,
            pattern,
            k_bulk: stiffness.k_bulk,
            f_prescribed: stiffness.f_prescribed,
            boundary: stiffness.boundary,
            probes,
        })
    }

    /// Internal forces of the cells that touch prescribed dofs, at the prescribed dofs:
    /// f_d = Σ_e (Kₑ uₑ)_d. With no loads on prescribed dofs these are the support reactions.
    pub fn reactions(&self, u_full: &[f64]) -> Vec<f64> {
        bulk::reactions(&self.boundary, &self.dofs, u_full)
    }

    /// Cohesive forces added into `f_free` for the full displacement `u_full` and the
    /// committed histories; when `tangent` is given it receives each interface cell's 8×8
    /// tangent (cell index in `interfaces`, local dof order of `cell_dofs`).
    pub fn cohesive(
        &self,
        u_full: &[f64],
        committed: &[[History; 2]],
        f_free: &mut [f64],
        tangent: Option<&mut TangentSink>,
    ) -> CohesiveSums {
        cohesive_pass::cohesive_forces(self, u_full, committed, f_free, tangent)
    }

    /// Element size along the interface (mean cell length), mm.
    pub fn interface_h(&self) -> Option<f64> {
        if self.interfaces.is_empty() {
            return None;
        }
        Some(
            self.interfaces
                .iter()
                .map(|i| i.geometry.length)
                .sum::<f64>()
                / self.interfaces.len() as f64,
        )
    }
}
