//! The discrete model: mesh with interfaces inserted, dof map, elements with their materials
//! and laws, the reference load q, and the assembled (linear) bulk stiffness.
//!
//! Residual of the nonlinear problem on the free dofs:
//!   r(u, λ) = K_bulk u + f_coh(u; κ) + f_d − λ q,
//! with f_coh = Σ_e ∫ Bᵀ t(⟦u⟧) B_thk dΓ and f_d the force of the prescribed dofs.

use crate::assembly::{cell_dofs, Pattern};
use crate::cohesive::{CohesiveLaw, History};
use crate::dofs::{DofMap, FIXED};
use crate::element::cohesive::{self as icell, InterfaceGeometry, InterfaceRule};
use crate::element::continuum::{self, Formulation};
use crate::error::{Error, Result};
use crate::material::elastic::Elastic;
use crate::mesh::{interface, CellKind, Mesh};
use crate::scene::{MeshSpec, Scene};
use rayon::prelude::*;
use symmetry::{fold_mirror, mirror};

mod probes;
pub(crate) mod symmetry;

pub use probes::Probes;

/// A continuum cell with its formulation and material.
#[derive(Clone, Debug)]
pub struct BulkCell {
    pub cell: usize,
    pub form: Formulation,
    pub material: usize,
}

/// A cohesive cell: geometry, law and integration rule.
#[derive(Clone, Debug)]
pub struct InterfaceCell {
    pub cell: usize,
    pub geometry: InterfaceGeometry,
}

/// Receives each interface cell's 8×8 tangent: (index in `Model::interfaces`, matrix).
pub type TangentSink<'a> = dyn FnMut(usize, &[[f64; 8]; 8]) + 'a;

/// What one pass over the interface cells gives.
pub struct CohesiveSums {
    /// Trial histories per interface cell and point.
    pub trial: Vec<[History; 2]>,
    /// Energy dissipated so far (N·mm).
    pub dissipated: f64,
    /// Recoverable (elastic) energy stored in the interface (N·mm).
    pub stored: f64,
    /// Whether every cell tangent was symmetric.
    pub symmetric: bool,
}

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
    boundary: Vec<(Vec<usize>, Vec<f64>)>,
    pub probes: Probes,
}

pub(super) fn group_nodes(mesh: &Mesh, name: &str, what: &str) -> Result<Vec<usize>> {
    mesh.group_nodes(name).ok_or_else(|| {
        Error::input(format!(
            "{what}: unknown group '{name}'; the mesh has: {}",
            mesh.group_names().join(", ")
        ))
    })
}

impl Model {
    /// Build the model of a scene: read or generate the mesh, split it along the interface,
    /// number dofs, compute element matrices and assemble the bulk stiffness.
    pub fn build(scene: &Scene, threads: usize) -> Result<Model> {
        let mut mesh = match &scene.mesh {
            MeshSpec::File { path } => {
                let p = if path.is_absolute() {
                    path.clone()
                } else {
                    scene.base_dir.join(path)
                };
                crate::mesh::read(&p)?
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
                crate::mesh::generate::three_point_bending(&spec)?
            }
        };
        let thickness = scene.thickness.0;

        // Materials per cell block; every continuum cell needs exactly one.
        let mut material_of = vec![usize::MAX; mesh.cells.len()];
        let mut materials = Vec::new();
        let mut forms = Vec::new();
        for (i, m) in scene.materials.iter().enumerate() {
            let cells = mesh.groups.cells.get(&m.group).ok_or_else(|| {
                Error::input(format!(
                    "material {}: unknown cell block '{}'; the mesh's cell blocks: {}",
                    i + 1,
                    m.group,
                    mesh.groups
                        .cells
                        .keys()
                        .cloned()
                        .collect::<Vec<_>>()
                        .join(", ")
                ))
            })?;
            for &c in cells {
                material_of[c] = i;
            }
            materials.push(Elastic::new(m.e.0, m.nu, m.plane).map_err(Error::input)?);
            forms.push(m.formulation);
        }
        if let Some(c) = (0..mesh.cells.len()).find(|&c| material_of[c] == usize::MAX) {
            return Err(Error::input(format!(
                "cell {c} ({}) belongs to no cell block with a [[material]]",
                mesh.cells[c].kind.name()
            )));
        }

        // Interface insertion.
        let (mut pairs, mut law, mut rule, mut iface_cells) =
            (Vec::new(), None, InterfaceRule::Lobatto, Vec::new());
        let symmetry = scene.interface.as_ref().is_some_and(|i| i.symmetry);
        if let Some(spec) = &scene.interface {
            let split = interface::insert(&mut mesh, &spec.curve, "interface")?;
            pairs = split.pairs;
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
            law = Some(
                spec.law
                    .build(default_penalty)
                    .map_err(|e| Error::input(format!("interface law: {e}")))?,
            );
            rule = spec.integration;
            for &c in &split.cells {
                let n = &mesh.cells[c].nodes;
                let coords = [n[0], n[1], n[2], n[3]].map(|k| mesh.nodes[k]);
                let geometry = InterfaceGeometry::new(&coords)
                    .map_err(|e| Error::input(format!("interface cell {c}: {e}")))?;
                iface_cells.push(InterfaceCell { cell: c, geometry });
            }
            material_of.resize(mesh.cells.len(), usize::MAX);
        }
        let bulk: Vec<BulkCell> = mesh
            .cells
            .iter()
            .enumerate()
            .filter(|(_, c)| c.kind != CellKind::Interface4)
            .map(|(i, c)| BulkCell {
                cell: i,
                form: match c.kind {
                    CellKind::Tri3 => Formulation::T3,
                    _ => forms[material_of[i]],
                },
                material: material_of[i],
            })
            .collect();

        // Supports → dof map.
        let mut fixed = Vec::new();
        for s in &scene.supports {
            let nodes = group_nodes(&mesh, &s.group, "support")?;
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
            // The plus copies are images of the minus face, not unknowns.
            for &(_, p) in &pairs {
                fixed.extend([(2 * p, 0.0), (2 * p + 1, 0.0)]);
            }
        }
        let dofs = DofMap::new(mesh.nodes.len(), &fixed)?;
        dofs.check_supports(&mesh)?;

        // Reference load q.
        let mut q_full = vec![0.0; dofs.n_total()];
        for l in &scene.loads {
            let f = [l.fx.map_or(0.0, |v| v.0), l.fy.map_or(0.0, |v| v.0)];
            if let Some(edges) = mesh.groups.edges.get(&l.group) {
                // Uniform line load of resultant f: each edge carries f·ℓ_e/ℓ, half per node.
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
                let nodes = group_nodes(&mesh, &l.group, "load")?;
                for &n in &nodes {
                    for c in 0..2 {
                        q_full[2 * n + c] += f[c] / nodes.len() as f64;
                    }
                }
            }
        }
        let mut q = vec![0.0; dofs.n_free];
        dofs.restrict(&q_full, &mut q);

        let probes = Probes::resolve(&mesh, scene, symmetry)?;

        // Bulk stiffness: element matrices in parallel chunks, scattered in order.
        let pattern = Pattern::new(&mesh, &dofs);
        let mut k_bulk = vec![0.0; pattern.nnz()];
        let mut f_prescribed = vec![0.0; dofs.n_free];
        let mut boundary = Vec::new();
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads.max(1))
            .build()
            .map_err(|e| Error::Numerical(format!("thread pool: {e}")))?;
        for chunk in bulk.chunks(8192) {
            let mats: Vec<Result<Vec<f64>>> = pool.install(|| {
                chunk
                    .par_iter()
                    .map(|b| {
                        let cell = &mesh.cells[b.cell];
                        let coords: Vec<[f64; 2]> =
                            cell.nodes.iter().map(|&n| mesh.nodes[n]).collect();
                        continuum::stiffness(b.form, &coords, &materials[b.material], thickness)
                            .map(|m| m.k)
                            .map_err(|e| {
                                Error::input(format!(
                                    "cell {} ({}, nodes {:?}): {e}",
                                    b.cell,
                                    cell.kind.name(),
                                    cell.nodes
                                ))
                            })
                    })
                    .collect()
            });
            for (b, ke) in chunk.iter().zip(mats) {
                let ke = ke?;
                pattern.scatter(&mut k_bulk, b.cell, &ke);
                let gd: Vec<usize> = cell_dofs(&mesh.cells[b.cell].nodes).collect();
                if gd.iter().any(|&d| dofs.eq[d] == FIXED) {
                    let n = gd.len();
                    for (i, &di) in gd.iter().enumerate() {
                        let ei = dofs.eq[di];
                        if ei == FIXED {
                            continue;
                        }
                        for (j, &dj) in gd.iter().enumerate() {
                            if dofs.eq[dj] == FIXED {
                                f_prescribed[ei] += ke[i * n + j] * dofs.prescribed[dj];
                            }
                        }
                    }
                    boundary.push((gd, ke));
                }
            }
        }
        Ok(Model {
            mesh,
            dofs,
            thickness,
            materials,
            bulk,
            interfaces: iface_cells,
            law,
            rule,
            pairs,
            symmetry,
            q_full,
            q,
            pattern,
            k_bulk,
            f_prescribed,
            boundary,
            probes,
        })
    }

    /// Internal forces of the cells that touch prescribed dofs, at the prescribed dofs:
    /// f_d = Σ_e (Kₑ uₑ)_d. With no loads on prescribed dofs these are the support reactions.
    pub fn reactions(&self, u_full: &[f64]) -> Vec<f64> {
        let mut r = vec![0.0; self.dofs.n_total()];
        for (gd, ke) in &self.boundary {
            let n = gd.len();
            for (i, &di) in gd.iter().enumerate() {
                if self.dofs.eq[di] == FIXED {
                    r[di] += (0..n).map(|j| ke[i * n + j] * u_full[gd[j]]).sum::<f64>();
                }
            }
        }
        r
    }

    /// Cohesive forces added into `f_free` for the full displacement `u_full` and the
    /// committed histories; when `tangent` is given it receives each interface cell's 8×8
    /// tangent (cell index in `interfaces`, local dof order of `cell_dofs`).
    pub fn cohesive(
        &self,
        u_full: &[f64],
        committed: &[[History; 2]],
        f_free: &mut [f64],
        mut tangent: Option<&mut TangentSink>,
    ) -> CohesiveSums {
        let mut sums = CohesiveSums {
            trial: Vec::with_capacity(self.interfaces.len()),
            dissipated: 0.0,
            stored: 0.0,
            symmetric: true,
        };
        let Some(law) = self.law.as_deref() else {
            return sums;
        };
        let rule_points = icell::integration_points(self.rule);
        for (i, ic) in self.interfaces.iter().enumerate() {
            let ue = self.interface_dofs(i, u_full);
            let mut ev = icell::evaluate(
                &ic.geometry,
                self.rule,
                law,
                &ue,
                &committed[i],
                self.thickness,
            );
            // On a symmetry plane the meshed half carries half of the interface energy.
            let share = if self.symmetry {
                fold_mirror(&mut ev, mirror(ic.geometry.normal));
                0.5
            } else {
                1.0
            };
            let nodes = &self.mesh.cells[ic.cell].nodes;
            for (k, d) in cell_dofs(nodes).enumerate() {
                let e = self.dofs.eq[d];
                if e != FIXED {
                    f_free[e] += ev.force[k];
                }
            }
            if let Some(sink) = tangent.as_deref_mut() {
                let k = &ev.stiffness;
                let kmax = k.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
                if (0..8).any(|a| (0..a).any(|b| (k[a][b] - k[b][a]).abs() > 1e-12 * kmax)) {
                    sums.symmetric = false;
                }
                sink(i, k);
            }
            // Recoverable energy ½ t·δ at each point (secant unloading), ∫ dΓ = Σ w L/2 B.
            for (p, &(_, w)) in ev.points.iter().zip(rule_points) {
                let t = p.traction;
                let d = p.jump;
                sums.stored += share
                    * 0.5
                    * (t[0] * d[0] + t[1] * d[1])
                    * w
                    * 0.5
                    * ic.geometry.length
                    * self.thickness;
            }
            sums.trial
                .push([ev.points[0].history, ev.points[1].history]);
            sums.dissipated += ev.dissipated;
        }
        sums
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
