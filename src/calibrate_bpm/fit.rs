//! The staged solve of the micro-parameters on one packing. The lab's structure makes the
//! system targets ↔ parameters block-triangular, so it is solved block by block, each block
//! exactly (Newton, `newton`), not approximately:
//!
//! 1. ν(r) = ν*: ν depends on r = K_s/K_n alone (the elastic test's law is homogeneous in
//!    K_n at fixed r, so ν does not change with K_n; it has unbreakable bonds, so no strength
//!    enters). One-dimensional Newton in ln r, r ∈ [[`RATIO_BOUNDS`]].
//! 2. E = E*: E ∝ K_n at fixed r (the same homogeneity), so K_n ← K_n E*/E(K_n, r) — one run,
//!    exact.
//! 3. The strengths at the fitted K_n, r (which they do not feed back into): (σ_t, UCS) in
//!    (ln n_b, ln β), β = s_b/n_b ∈ [[`SHEAR_RATIO_BOUNDS`]]; σ_t alone (or UCS alone) in
//!    ln n_b, β held. Each target is paired with its own parameter (ν ↔ r, E ↔ K_n, σ_t ↔ n_b,
//!    UCS ↔ β, or UCS ↔ n_b when σ_t is not a target); a target the lab cannot reach within
//!    the pair's bounds is an input error naming its key.
//!
//! The parameters without a target are held at the scene's values.

use super::lab_runs::LabRuns;
use super::micro::{Micro, Parameter};
use super::newton::{solve, Outcome, Problem};
use super::target::{Property, Targets};
use crate::error::{Error, Result};
use serde::Serialize;

/// r = K_s/K_n is searched in this range.
pub const RATIO_BOUNDS: [f64; 2] = [0.01, 1.0];
/// β = s_b/n_b is searched in this range.
pub const SHEAR_RATIO_BOUNDS: [f64; 2] = [0.1, 1000.0];
/// n_b is searched within this factor of its start, either way.
pub const STRENGTH_RANGE: f64 = 1e3;

/// How to fit.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct FitSettings {
    /// Converged when every targeted property is within this relative error (|ln M − ln M*|).
    pub tolerance: f64,
    /// The finite-difference step in ln(parameter) of the Jacobians.
    pub step: f64,
    /// Newton iterations per block.
    pub max_iterations: usize,
}

impl Default for FitSettings {
    /// 0.5 % on each property, 5 % steps, 10 iterations.
    fn default() -> Self {
        FitSettings {
            tolerance: 5e-3,
            step: 0.05,
            max_iterations: 10,
        }
    }
}

/// The fitted micro-parameters and the blocks' Newton iterations.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Fitted {
    pub micro: Micro,
    /// The parameters the targets determined (the others held).
    pub fitted: Vec<Parameter>,
    /// Per block: its targets' keys and the Newton iterations it took.
    pub iterations: Vec<(String, usize)>,
}

/// One block: targets paired with parameters, solved at `base` (its other parameters held).
fn block(
    runs: &mut LabRuns,
    base: &Micro,
    pairs: &[(Property, Parameter)],
    targets: &Targets,
    s: &FitSettings,
) -> Result<(Micro, usize)> {
    let bounds = |p: Parameter| -> [f64; 2] {
        match p {
            Parameter::KsRatio => RATIO_BOUNDS,
            Parameter::SbRatio => SHEAR_RATIO_BOUNDS,
            _ => [base.get(p) / STRENGTH_RANGE, base.get(p) * STRENGTH_RANGE],
        }
    };
    let problem = Problem {
        x0: pairs.iter().map(|&(_, q)| base.get(q).ln()).collect(),
        lower: pairs.iter().map(|&(_, q)| bounds(q)[0].ln()).collect(),
        upper: pairs.iter().map(|&(_, q)| bounds(q)[1].ln()).collect(),
        goal: pairs
            .iter()
            .map(|&(t, _)| targets.get(t).expect("a target").ln())
            .collect(),
        tolerance: s.tolerance,
        step: s.step,
        max_iterations: s.max_iterations,
    };
    let at = |x: &[f64]| -> Micro {
        pairs
            .iter()
            .zip(x)
            .fold(*base, |m, (&(_, q), v)| m.with(q, v.exp()))
    };
    let wanted: Vec<Property> = pairs.iter().map(|&(t, _)| t).collect();
    let mut f = |x: &[f64]| -> Result<Vec<f64>> {
        let v = runs.properties(&at(x), &wanted)?;
        Ok(wanted
            .iter()
            .map(|t| v[t.index()].expect("measured").ln())
            .collect())
    };
    match solve(&problem, &mut f)? {
        Outcome::Converged { x, iterations, .. } => Ok((at(&x), iterations)),
        Outcome::Unreachable { index, x, y } => {
            let (t, q) = pairs[index];
            let reached: Vec<String> = wanted
                .iter()
                .zip(&y)
                .map(|(w, v)| format!("{} = {:.4}", w.key(), v.exp()))
                .collect();
            Err(Error::input(format!(
                "--target: {} = {} cannot be reached on this packing: at the bound {} = {} the \
                 lab gives {}",
                t.key(),
                targets.get(t).expect("a target"),
                q.key(),
                x[index].exp(),
                reached.join(", ")
            )))
        }
    }
}

/// Fit the parameters the targets determine, from `start` (see the module documentation).
pub fn fit(
    runs: &mut LabRuns,
    start: &Micro,
    targets: &Targets,
    s: &FitSettings,
) -> Result<Fitted> {
    let mut m = *start;
    let mut fitted = Vec::new();
    let mut iterations = Vec::new();
    if targets.get(Property::Nu).is_some() {
        let (next, k) = block(runs, &m, &[(Property::Nu, Parameter::KsRatio)], targets, s)?;
        m = next;
        fitted.push(Parameter::KsRatio);
        iterations.push(("nu".to_string(), k));
    }
    if let Some(e) = targets.get(Property::E) {
        // E(λK_n, r) = λ E(K_n, r): one run gives the K_n of E*.
        let v = runs.properties(&m, &[Property::E])?;
        m.kn *= e / v[Property::E.index()].expect("measured");
        fitted.push(Parameter::Kn);
        iterations.push(("e".to_string(), 1));
    }
    let pairs: Vec<(Property, Parameter)> = match (
        targets.get(Property::SigmaT).is_some(),
        targets.get(Property::Ucs).is_some(),
    ) {
        (true, true) => vec![
            (Property::SigmaT, Parameter::Nb),
            (Property::Ucs, Parameter::SbRatio),
        ],
        (true, false) => vec![(Property::SigmaT, Parameter::Nb)],
        (false, true) => vec![(Property::Ucs, Parameter::Nb)],
        (false, false) => vec![],
    };
    if !pairs.is_empty() {
        let (next, k) = block(runs, &m, &pairs, targets, s)?;
        m = next;
        fitted.extend(pairs.iter().map(|&(_, q)| q));
        let keys: Vec<&str> = pairs.iter().map(|(t, _)| t.key()).collect();
        iterations.push((keys.join(","), k));
    }
    Ok(Fitted {
        micro: m,
        fitted,
        iterations,
    })
}
