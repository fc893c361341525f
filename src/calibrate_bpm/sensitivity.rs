//! The sensitivity matrix at the fit, S_ij = ∂ ln M_i / ∂ ln q_j (M: E, ν, σ_t, UCS; q: K_n,
//! r = K_s/K_n, n_b, β = s_b/n_b; the other three held, and K_np/K_n and μ held throughout).
//!
//! Entries known without a run (`Exact`):
//! * E, ν against n_b and β: 0 (the elastic test's bonds do not fail);
//! * E, ν against K_n: 1 and 0 (the law is homogeneous of degree one in the stiffnesses at
//!   fixed r, so E ∝ K_n and ν is unchanged);
//! * σ_t, UCS against K_n: 1 − S_{M,n_b} (`Homogeneity`). M(λK_n, r, λn_b, β) = λ M (all
//!   forces scale by λ; K_np follows K_n), so d ln M/d ln λ = S_{M,K_n} + S_{M,n_b} = 1.
//!
//! The others are forward differences on the same packing, (ln M(q e^h) − ln M(q))/h
//! (`ForwardDifference`).

use super::lab_runs::LabRuns;
use super::micro::{Micro, Parameter};
use super::target::Property;
use crate::error::Result;
use serde::Serialize;

/// How an entry was obtained.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum How {
    /// Known without a run (independence or homogeneity of the law).
    Exact,
    /// 1 − S_{M,n_b} from the homogeneity M(λK_n, r, λn_b, β) = λM.
    Homogeneity,
    /// A forward difference on the same packing.
    ForwardDifference,
}

/// One entry S_ij.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Entry {
    pub property: Property,
    pub parameter: Parameter,
    pub value: f64,
    pub how: How,
}

/// S at `m` for the properties `rows` (each measured at m and at m with one parameter × e^h).
pub fn sensitivity(
    runs: &mut LabRuns,
    m: &Micro,
    rows: &[Property],
    h: f64,
) -> Result<(Vec<Entry>, [Option<f64>; 4])> {
    let at = runs.properties(m, rows)?;
    let ln = |v: &[Option<f64>; 4], p: Property| v[p.index()].expect("measured").ln();
    let mut entries = Vec::new();
    let strengths: Vec<Property> = rows
        .iter()
        .copied()
        .filter(|p| matches!(p, Property::SigmaT | Property::Ucs))
        .collect();
    let elastic: Vec<Property> = rows
        .iter()
        .copied()
        .filter(|p| matches!(p, Property::E | Property::Nu))
        .collect();
    let mut column = |q: Parameter, which: &[Property], entries: &mut Vec<Entry>| -> Result<()> {
        if which.is_empty() {
            return Ok(());
        }
        let moved = m.with(q, m.get(q) * h.exp());
        let v = runs.properties(&moved, which)?;
        for &p in which {
            entries.push(Entry {
                property: p,
                parameter: q,
                value: (ln(&v, p) - ln(&at, p)) / h,
                how: How::ForwardDifference,
            });
        }
        Ok(())
    };
    let both: Vec<Property> = elastic.iter().chain(&strengths).copied().collect();
    column(Parameter::KsRatio, &both, &mut entries)?;
    column(Parameter::Nb, &strengths, &mut entries)?;
    column(Parameter::SbRatio, &strengths, &mut entries)?;
    for &p in &elastic {
        let e = p == Property::E;
        for (q, v) in [
            (Parameter::Kn, if e { 1.0 } else { 0.0 }),
            (Parameter::Nb, 0.0),
            (Parameter::SbRatio, 0.0),
        ] {
            entries.push(Entry {
                property: p,
                parameter: q,
                value: v,
                how: How::Exact,
            });
        }
    }
    for &p in &strengths {
        let nb = entries
            .iter()
            .find(|x| x.property == p && x.parameter == Parameter::Nb)
            .expect("the n_b column")
            .value;
        entries.push(Entry {
            property: p,
            parameter: Parameter::Kn,
            value: 1.0 - nb,
            how: How::Homogeneity,
        });
    }
    entries.sort_by_key(|x| (x.property.index(), x.parameter.index()));
    Ok((entries, at))
}
