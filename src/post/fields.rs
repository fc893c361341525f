//! Fields of a converged state written to VTK: displacement (one vector), strain and stress (cell averages and
//! nodal values recovered by averaging the element extrapolations), von Mises and principal
//! stresses; interface cells carry opening, sliding, tractions, damage and state.

use crate::element::continuum;
use crate::element::interface_cell;
use crate::error::{Error, Result};
use crate::material::elastic::{principal, von_mises};
use crate::model::Model;
use crate::output::vtk::{Attribute, Field};
use crate::solver::newton::State;

/// Point and cell fields of one state.
pub fn fields(model: &Model, state: &State) -> Result<(Vec<Field>, Vec<Field>)> {
    let mesh = &model.mesh;
    let (nn, nc) = (mesh.nodes.len(), mesh.cells.len());
    let mut u_full = vec![0.0; model.dofs.n_total()];
    model.expand(&state.u, &mut u_full);
    let displacement: Vec<[f64; 2]> = (0..nn)
        .map(|k| [u_full[2 * k], u_full[2 * k + 1]])
        .collect();
    let bulk = bulk_fields(model, &u_full)?;
    let mat_of_cell = {
        let mut m = vec![0usize; nc];
        for b in &model.bulk {
            m[b.cell] = b.material;
        }
        m
    };
    let vm_cell: Vec<f64> = (0..nc)
        .map(|c| {
            let s = bulk.cell_stress[c];
            von_mises(s, model.materials[mat_of_cell[c]].sigma_zz(s))
        })
        .collect();
    let mat0 = &model.materials[0];
    let vm_node: Vec<f64> = bulk
        .nodal_stress
        .iter()
        .map(|&s| von_mises(s, mat0.sigma_zz(s)))
        .collect();
    let principal_cell: Vec<[f64; 2]> = bulk.cell_stress.iter().map(|&s| principal(s).0).collect();
    let ifc = interface_fields(model, state, &u_full);
    let point = vec![
        Field::new("displacement", Attribute::Vectors(displacement)),
        Field::new("strain", Attribute::Tensor2(bulk.nodal_strain)),
        Field::new("stress", Attribute::Tensor2(bulk.nodal_stress)),
        Field::new("von_mises", Attribute::Scalars(vm_node)),
    ];
    let cell = vec![
        Field::new("strain", Attribute::Tensor2(bulk.cell_strain)),
        Field::new("stress", Attribute::Tensor2(bulk.cell_stress)),
        Field::new("von_mises", Attribute::Scalars(vm_cell)),
        Field::new("principal_stress", Attribute::Vectors(principal_cell)),
        Field::new("opening", Attribute::Scalars(ifc.opening)),
        Field::new("sliding", Attribute::Scalars(ifc.sliding)),
        Field::new("traction_n", Attribute::Scalars(ifc.traction_n)),
        Field::new("traction_t", Attribute::Scalars(ifc.traction_t)),
        Field::new("damage", Attribute::Scalars(ifc.damage)),
        Field::new("interface_state", Attribute::Ints(ifc.state)),
    ];
    Ok((point, cell))
}

/// Strain and stress `[xx, yy, xy]` of the bulk cells: per cell the average over its points,
/// per node the mean of the extrapolations of the cells that share it.
struct BulkFields {
    cell_strain: Vec<[f64; 3]>,
    cell_stress: Vec<[f64; 3]>,
    nodal_strain: Vec<[f64; 3]>,
    nodal_stress: Vec<[f64; 3]>,
}

fn bulk_fields(model: &Model, u_full: &[f64]) -> Result<BulkFields> {
    let mesh = &model.mesh;
    let (nn, nc) = (mesh.nodes.len(), mesh.cells.len());
    let mut cell_strain = vec![[0.0; 3]; nc];
    let mut cell_stress = vec![[0.0; 3]; nc];
    let mut nodal_strain = vec![[0.0; 3]; nn];
    let mut nodal_stress = vec![[0.0; 3]; nn];
    let mut count = vec![0u32; nn];
    for b in &model.bulk {
        let cell = &mesh.cells[b.cell];
        let coords: Vec<[f64; 2]> = cell.nodes.iter().map(|&k| mesh.nodes[k]).collect();
        let ue: Vec<f64> = cell
            .nodes
            .iter()
            .flat_map(|&k| [u_full[2 * k], u_full[2 * k + 1]])
            .collect();
        let pts = continuum::point_results(b.form, &coords, &ue, &model.materials[b.material])
            .map_err(|e| Error::Numerical(format!("cell {}: {e}", b.cell)))?;
        let (eps, sig) = continuum::cell_average(&pts);
        cell_strain[b.cell] = eps;
        cell_stress[b.cell] = sig;
        let at_nodes_sig = continuum::extrapolate_to_nodes(b.form, &pts);
        let strains: Vec<[f64; 3]> = pts.iter().map(|p| p.strain).collect();
        let at_nodes_eps = continuum::extrapolate_values(b.form, &strains);
        for (i, &k) in cell.nodes.iter().enumerate() {
            for c in 0..3 {
                nodal_stress[k][c] += at_nodes_sig[i][c];
                nodal_strain[k][c] += at_nodes_eps[i][c];
            }
            count[k] += 1;
        }
    }
    for k in 0..nn {
        if count[k] > 0 {
            for c in 0..3 {
                nodal_stress[k][c] /= count[k] as f64;
                nodal_strain[k][c] /= count[k] as f64;
            }
        }
    }
    Ok(BulkFields {
        cell_strain,
        cell_stress,
        nodal_strain,
        nodal_stress,
    })
}

/// Per interface cell (zero elsewhere; state −1): the mean over its two points of the opening,
/// sliding, tractions and damage, and the most advanced point state.
struct InterfaceFields {
    opening: Vec<f64>,
    sliding: Vec<f64>,
    traction_n: Vec<f64>,
    traction_t: Vec<f64>,
    damage: Vec<f64>,
    state: Vec<i32>,
}

fn interface_fields(model: &Model, state: &State, u_full: &[f64]) -> InterfaceFields {
    let nc = model.mesh.cells.len();
    let mut f = InterfaceFields {
        opening: vec![0.0; nc],
        sliding: vec![0.0; nc],
        traction_n: vec![0.0; nc],
        traction_t: vec![0.0; nc],
        damage: vec![0.0; nc],
        state: vec![-1i32; nc],
    };
    let Some(law) = model.law.as_deref() else {
        return f;
    };
    let zero = vec![[Default::default(); 2]; model.interfaces.len()];
    let hist = if state.history.len() == model.interfaces.len() {
        &state.history
    } else {
        &zero
    };
    for (i, ic) in model.interfaces.iter().enumerate() {
        let ue = model.interface_dofs(i, u_full);
        // Evaluate against the state's own (committed) history: the response is elastic
        // with respect to it, so tractions and states are those of the converged step.
        let ev = interface_cell::evaluate(
            &ic.geometry,
            model.rule,
            law,
            &ue,
            &hist[i],
            model.thickness,
        );
        let c = ic.cell;
        let mut worst = 0;
        for p in &ev.points {
            f.opening[c] += 0.5 * p.jump[0];
            f.sliding[c] += 0.5 * p.jump[1];
            f.traction_n[c] += 0.5 * p.traction[0];
            f.traction_t[c] += 0.5 * p.traction[1];
            // d = 1 − t_n/(K_n κ) on the mode-I envelope at κ (the secant stiffness lost).
            let kappa = p.history.kappa;
            if kappa > 0.0 {
                let t = law.eval([kappa, 0.0], &p.history).traction[0];
                f.damage[c] += 0.5 * (1.0 - t / (law.normal_stiffness() * kappa)).clamp(0.0, 1.0);
            }
            worst = worst.max(p.state as i32);
        }
        f.state[c] = worst;
    }
    f
}
