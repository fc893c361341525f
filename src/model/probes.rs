//! Probes: the named measurement points of `[measure]` (CMOD mouths, load point, supports,
//! neutral axis) resolved to node lists (build step 5), and what the model reads from them:
//! the CMOD and the deflections, as values of u and as linear functionals gᵀu_free.

use super::mesh_load::group_nodes;
use super::Model;
use crate::error::Result;
use crate::mesh::Mesh;
use crate::scene::Scene;

/// Named measurement points resolved to node lists (empty when absent from the mesh).
#[derive(Clone, Debug, Default)]
pub struct Probes {
    pub cmod: Option<[Vec<usize>; 2]>,
    pub load_point: Option<Vec<usize>>,
    pub supports: Option<[Vec<usize>; 2]>,
    pub mid_na: Option<Vec<usize>>,
    pub supports_na: Option<[Vec<usize>; 2]>,
    /// Reaction groups: name → nodes.
    pub reaction_groups: Vec<(String, Vec<usize>)>,
}

impl Probes {
    /// The scene's probe groups on `mesh`; on a half model (`symmetry`) one side of a pair
    /// may be absent and its mirror stands in. The support groups are the reaction groups.
    pub(super) fn resolve(mesh: &Mesh, scene: &Scene, symmetry: bool) -> Result<Probes> {
        let m = &scene.probes;
        let get = |n: &str| mesh.group_nodes(n).filter(|v| !v.is_empty());
        let pair = |p: &[String; 2]| match (get(&p[0]), get(&p[1])) {
            (Some(a), Some(b)) => Some([a, b]),
            (None, Some(b)) if symmetry => Some([b.clone(), b]),
            (Some(a), None) if symmetry => Some([a.clone(), a]),
            _ => None,
        };
        // A half model has no left mouth: an empty list marks the mirror image.
        let cmod = match (get(&m.cmod[0]), get(&m.cmod[1])) {
            (Some(a), Some(b)) => Some([a, b]),
            (None, Some(b)) if symmetry => Some([Vec::new(), b]),
            _ => None,
        };
        let mut reaction_groups = Vec::new();
        for s in &scene.supports {
            if !reaction_groups
                .iter()
                .any(|(n, _): &(String, Vec<usize>)| n == &s.group)
            {
                reaction_groups.push((s.group.clone(), group_nodes(mesh, &s.group, "support")?));
            }
        }
        Ok(Probes {
            cmod,
            load_point: get(&m.load_point),
            supports: pair(&m.supports),
            mid_na: get(&m.mid_na),
            supports_na: pair(&m.supports_na),
            reaction_groups,
        })
    }
}

impl Model {
    /// Mean displacement component of a node list.
    pub fn mean(&self, nodes: &[usize], comp: usize, u_full: &[f64]) -> f64 {
        nodes.iter().map(|&n| u_full[2 * n + comp]).sum::<f64>() / nodes.len() as f64
    }

    /// CMOD = mean u_x(right mouth) − mean u_x(left mouth); on a half model (no left mouth)
    /// the left mouth is the mirror image: CMOD = 2 u_x(right mouth).
    pub fn cmod(&self, u_full: &[f64]) -> Option<f64> {
        self.probes.cmod.as_ref().map(|[l, r]| {
            let left = if l.is_empty() {
                -self.mean(r, 0, u_full)
            } else {
                self.mean(l, 0, u_full)
            };
            self.mean(r, 0, u_full) - left
        })
    }

    /// Load-point deflection relative to the supports (positive down).
    pub fn deflection(&self, u_full: &[f64]) -> Option<f64> {
        let (lp, [s1, s2]) = (
            self.probes.load_point.as_ref()?,
            self.probes.supports.as_ref()?,
        );
        Some(0.5 * (self.mean(s1, 1, u_full) + self.mean(s2, 1, u_full)) - self.mean(lp, 1, u_full))
    }

    /// Mid-span neutral-axis deflection relative to the neutral axis above the supports.
    pub fn deflection_na(&self, u_full: &[f64]) -> Option<f64> {
        let (m, [s1, s2]) = (
            self.probes.mid_na.as_ref()?,
            self.probes.supports_na.as_ref()?,
        );
        Some(0.5 * (self.mean(s1, 1, u_full) + self.mean(s2, 1, u_full)) - self.mean(m, 1, u_full))
    }

    /// The CMOD as a linear functional c·u_free (its gradient on the free dofs).
    pub fn cmod_gradient(&self) -> Option<Vec<f64>> {
        let [l, r] = self.probes.cmod.as_ref()?;
        let mut terms = Vec::new();
        let sides: &[(&Vec<usize>, f64)] = if l.is_empty() {
            &[(r, 2.0)]
        } else {
            &[(l, -1.0), (r, 1.0)]
        };
        for &(nodes, sign) in sides {
            terms.extend(nodes.iter().map(|&n| (n, 0, sign / nodes.len() as f64)));
        }
        Some(self.functional_gradient(&terms))
    }

    /// The load-point deflection ([`Model::deflection`]) as a linear functional d·u_free.
    pub fn deflection_gradient(&self) -> Option<Vec<f64>> {
        let (lp, [s1, s2]) = (
            self.probes.load_point.as_ref()?,
            self.probes.supports.as_ref()?,
        );
        let mut terms = Vec::new();
        for (nodes, w) in [(s1, 0.5), (s2, 0.5), (lp, -1.0)] {
            terms.extend(nodes.iter().map(|&n| (n, 1, w / nodes.len() as f64)));
        }
        Some(self.functional_gradient(&terms))
    }
}
