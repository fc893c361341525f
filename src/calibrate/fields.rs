//! Measured displacement fields as a calibration target (finite-element model updating).
//!
//! A target field is what `fpz compare` reads (a DIC table or `fpz dic` output, two states
//! A,B or their increment, or a BPM run): the measured increment m_i = Δu(x_i) between two
//! states named by load fraction (`0.9pre` → `peak`), at points x_i in the model frame.
//!
//! # The model's states, between steps
//!
//! Every forward run records the model's displacement at every measured point and every
//! converged step (f(x_i) = Σ_k w_ik u_k, with the weights of [`Sampler::point_weights`]: the
//! finite element field of the cell holding x_i, the mean of the two faces on the crack line).
//! A state is then located on the model's own curve, between steps, so that the residuals
//! depend smoothly on the parameters (the finite-difference Jacobian needs that):
//! * `peak`: the CMOD c* of the peak between steps (the parabola's vertex, [`ModelCurve::peak`]);
//! * `<f>pre` / `<f>post`: the CMOD where the load crosses f P* (P* the peak between steps)
//!   on the branch before / after the peak, linear in load between the two steps around it;
//! * `zero`: u = 0.
//!
//! The field at a CMOD c between steps k − 1 and k is linear in c:
//! u(c) = u_{k−1} + (c − c_{k−1}) / (c_k − c_{k−1}) (u_k − u_{k−1}).
//!
//! # Residuals
//!
//! d_i = m_i − Δu_model(x_i), its least-squares rigid motion t + ω × x removed (as `fpz
//! compare --rigid`: the camera's and the rig's motion are not the model's), then
//! r_i = (d_i − u_rigid(x_i)) / σ_i per component, σ_i the standard deviation of one measured
//! displacement component (the measurement's noise: given, or per point as `fpz dic` predicts
//! it, the `std` column). With independent noise, ½ Σ r² is then the negative
//! log-likelihood, and its minimum the maximum-likelihood fit.

use serde::Serialize;

use crate::calibrate::forward::ModelCurve;
use crate::error::{Error, Result};
use crate::mesh::Mesh;
use crate::results::compare::fit::{fit_rigid, Rigid};
use crate::results::compare::group_lines;
use crate::results::field_sampler::Sampler;
use crate::results::measured::MeasuredField;
use crate::results::states::StateSpec;

/// The noise σ of the measured displacements.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Noise {
    /// One σ for every component of every point (mm).
    Given(f64),
    /// Each point's own, from the sources' `std` column (fpz dic's prediction).
    Predicted,
}

/// The measured fields of a calibration and how they are weighed.
#[derive(Clone, Debug)]
pub struct FieldTargets {
    pub sources: Vec<MeasuredField>,
    /// The states of the increment (load fractions of the peak), as given and parsed.
    pub from: (String, StateSpec),
    pub to: (String, StateSpec),
    /// σ: the standard deviation of one measured displacement component.
    pub noise: Noise,
    /// Lines (y, mm) for the per-line residual report.
    pub lines: Vec<f64>,
}

impl FieldTargets {
    /// Check the states and the noise.
    pub fn check(&self) -> Result<()> {
        for (text, spec) in [&self.from, &self.to] {
            if matches!(spec, StateSpec::Step(_) | StateSpec::Final) {
                return Err(Error::input(format!(
                    "calibrate: state `{text}` names a step of one run; the model's steps differ \
                     from the measurement's, so fields are matched by load fraction: zero, peak, \
                     <f>pre or <f>post (e.g. 0.9pre)"
                )));
            }
        }
        match self.noise {
            Noise::Given(s) if !(s.is_finite() && s > 0.0) => {
                return Err(Error::input(format!(
                    "--noise must be a positive length (the standard deviation of one measured \
                     displacement component), got {s} mm"
                )))
            }
            Noise::Predicted => {
                if let Some(src) = self.sources.iter().find(|s| s.std.is_none()) {
                    return Err(Error::input(format!(
                        "--noise dic: source `{}` has no `std` column (fpz dic writes one); \
                         give the noise as a length, e.g. --noise 0.6um",
                        src.label
                    )));
                }
            }
            Noise::Given(_) => {}
        }
        if self.sources.is_empty() {
            return Err(Error::input("calibrate: --measured gave no field"));
        }
        Ok(())
    }

    /// How far a forward run must go for the later state to exist: the fraction of the peak
    /// below which it may stop after the peak.
    pub fn stop_load_fraction(&self) -> f64 {
        [&self.from.1, &self.to.1]
            .iter()
            .map(|s| match s {
                StateSpec::Post(f) => 0.98 * f,
                _ => 0.9,
            })
            .fold(0.9, f64::min)
    }
}

/// A measured point inside the mesh: its index in the source and the weights (node, w) of
/// the model's field there.
pub type ProbedPoint = (usize, Vec<(usize, f64)>);

/// The weights of the model's field at every measured point of every source.
#[derive(Clone, Debug)]
pub struct FieldProbe {
    /// Per source, the points inside the mesh.
    pub inside: Vec<Vec<ProbedPoint>>,
    /// Per source, the points outside the mesh (the notch, off the specimen, the other half).
    pub outside: Vec<usize>,
}

impl FieldProbe {
    /// Locate every measured point in the model's mesh (points with a finite measurement, and
    /// a finite positive σ where it is each point's own).
    pub fn new(mesh: &Mesh, targets: &FieldTargets) -> Result<FieldProbe> {
        let sampler = Sampler::new(mesh)?;
        let mut inside = Vec::new();
        let mut outside = Vec::new();
        for src in &targets.sources {
            let weighable = |i: usize| match (targets.noise, &src.std) {
                (Noise::Predicted, Some(s)) => s[i].is_finite() && s[i] > 0.0,
                _ => true,
            };
            let pts: Vec<_> = (src.xy.iter().enumerate())
                .filter(|(i, _)| src.du[*i].iter().all(|v| v.is_finite()) && weighable(*i))
                .filter_map(|(i, &p)| sampler.point_weights(p).map(|w| (i, w)))
                .collect();
            if pts.len() < 3 {
                return Err(Error::input(format!(
                    "calibrate: source `{}`: {} of its {} points lie inside the model's mesh \
                     (at least 3 are needed; check --origin, --px-size, --flip-y)",
                    src.label,
                    pts.len(),
                    src.xy.len()
                )));
            }
            outside.push(src.xy.len() - pts.len());
            inside.push(pts);
        }
        Ok(FieldProbe { inside, outside })
    }

    /// The model's displacement at every probed point (all sources, in order) for the nodal
    /// field `u_full` (2 dofs per node).
    pub fn sample(&self, u_full: &[f64]) -> Vec<[f64; 2]> {
        (self.inside.iter().flatten())
            .map(|(_, w)| {
                w.iter().fold([0.0, 0.0], |s, &(k, w)| {
                    [s[0] + w * u_full[2 * k], s[1] + w * u_full[2 * k + 1]]
                })
            })
            .collect()
    }
}

/// The CMOD of a state on the model's curve (see the module docs).
pub fn state_cmod(curve: &ModelCurve, spec: StateSpec, text: &str) -> Result<f64> {
    let p = &curve.points;
    let (c_peak, p_peak) = curve.peak();
    let k_peak = (0..p.len())
        .max_by(|&a, &b| p[a].1.total_cmp(&p[b].1))
        .unwrap_or(0);
    let crossing = |range: Vec<usize>, level: f64, rising: bool| {
        range.into_iter().find_map(|k| {
            let ((c0, l0), (c1, l1)) = (p[k - 1], p[k]);
            let crossed = if rising {
                l0 < level && l1 >= level
            } else {
                l0 > level && l1 <= level
            };
            crossed.then(|| c0 + (level - l0) / (l1 - l0) * (c1 - c0))
        })
    };
    let found = match spec {
        StateSpec::Zero => Some(0.0),
        StateSpec::Peak => Some(c_peak),
        StateSpec::Pre(f) if f >= 1.0 => Some(c_peak),
        StateSpec::Post(f) if f >= 1.0 => Some(c_peak),
        StateSpec::Pre(f) => crossing((1..=k_peak).collect(), f * p_peak, true),
        StateSpec::Post(f) => crossing((k_peak + 1..p.len()).collect(), f * p_peak, false),
        StateSpec::Step(_) | StateSpec::Final => None,
    };
    found.ok_or_else(|| {
        Error::Numerical(format!(
            "calibrate: the model's curve does not reach state `{text}` (peak {p_peak:.1} N at \
             CMOD {c_peak:.5} mm, {} steps, {})",
            p.len(),
            curve.status
        ))
    })
}

/// The field at CMOD c, linear between the recorded steps around it (CMOD increasing).
fn field_at(curve: &ModelCurve, fields: &[Vec<[f64; 2]>], c: f64) -> Vec<[f64; 2]> {
    let p = &curve.points;
    let k = p
        .iter()
        .position(|q| q.0 >= c)
        .unwrap_or(p.len() - 1)
        .max(1);
    let (c0, c1) = (p[k - 1].0, p[k].0);
    let t = if c1 > c0 { (c - c0) / (c1 - c0) } else { 1.0 };
    (fields[k - 1].iter().zip(&fields[k]))
        .map(|(a, b)| [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])])
        .collect()
}

/// The model increment Δu = u(B) − u(A) at every probed point.
pub fn model_increment(
    curve: &ModelCurve,
    fields: &[Vec<[f64; 2]>],
    targets: &FieldTargets,
) -> Result<Vec<[f64; 2]>> {
    let at = |(text, spec): &(String, StateSpec)| -> Result<Vec<[f64; 2]>> {
        Ok(field_at(curve, fields, state_cmod(curve, *spec, text)?))
    };
    let (a, b) = (at(&targets.from)?, at(&targets.to)?);
    Ok(a.iter()
        .zip(&b)
        .map(|(a, b)| [b[0] - a[0], b[1] - a[1]])
        .collect())
}

/// One source's misfit at one parameter set: the weighted residuals and what the report
/// states.
#[derive(Clone, Debug, Serialize)]
pub struct SourceMisfit {
    pub label: String,
    pub files: Vec<String>,
    pub points: usize,
    pub points_outside_mesh: usize,
    pub rigid_motion: Rigid,
    /// RMS of d − u_rigid, per component (mm).
    pub rms_dux_mm: f64,
    pub rms_duy_mm: f64,
    /// Σ r² of the source.
    pub chi_square: f64,
    pub lines: Vec<LineMisfit>,
    #[serde(skip)]
    pub residuals: Vec<f64>,
}

/// The misfit along one line.
#[derive(Clone, Debug, Serialize)]
pub struct LineMisfit {
    pub y_mm: f64,
    pub points: usize,
    pub rms_dux_mm: f64,
    pub rms_duy_mm: f64,
}

fn rms_of(v: impl Iterator<Item = f64>) -> f64 {
    let (s, n) = v.fold((0.0, 0usize), |(s, n), x| (s + x * x, n + 1));
    (s / n.max(1) as f64).sqrt()
}

/// The misfit of every source for the model increment `du` at the probed points.
pub fn misfits(
    targets: &FieldTargets,
    probe: &FieldProbe,
    du: &[[f64; 2]],
) -> Result<Vec<SourceMisfit>> {
    let mut offset = 0;
    let mut out = Vec::new();
    for (s, src) in targets.sources.iter().enumerate() {
        let pts = &probe.inside[s];
        let model = &du[offset..offset + pts.len()];
        offset += pts.len();
        let xs: Vec<[f64; 2]> = pts.iter().map(|(i, _)| src.xy[*i]).collect();
        let d: Vec<[f64; 2]> = (pts.iter().zip(model))
            .map(|((i, _), m)| [src.du[*i][0] - m[0], src.du[*i][1] - m[1]])
            .collect();
        let rigid = fit_rigid(&xs, &d)?;
        let e: Vec<[f64; 2]> = (xs.iter().zip(&d))
            .map(|(&x, d)| {
                let r = rigid.at(x);
                [d[0] - r[0], d[1] - r[1]]
            })
            .collect();
        let sigma = |i: usize| match (targets.noise, &src.std) {
            (Noise::Predicted, Some(s)) => s[i],
            (Noise::Given(s), _) => s,
            (Noise::Predicted, None) => f64::NAN,
        };
        let residuals: Vec<f64> = (pts.iter().zip(&e))
            .flat_map(|((i, _), v)| [v[0] / sigma(*i), v[1] / sigma(*i)])
            .collect();
        let keep: Vec<usize> = (0..xs.len()).collect();
        let lines = group_lines(&xs, &keep, Some(&targets.lines), None)
            .into_iter()
            .filter(|(_, idx)| !idx.is_empty())
            .map(|(y, idx)| LineMisfit {
                y_mm: y,
                points: idx.len(),
                rms_dux_mm: rms_of(idx.iter().map(|&i| e[i][0])),
                rms_duy_mm: rms_of(idx.iter().map(|&i| e[i][1])),
            })
            .collect();
        out.push(SourceMisfit {
            label: src.label.clone(),
            files: src.files.clone(),
            points: pts.len(),
            points_outside_mesh: probe.outside[s],
            rigid_motion: rigid,
            rms_dux_mm: rms_of(e.iter().map(|v| v[0])),
            rms_duy_mm: rms_of(e.iter().map(|v| v[1])),
            chi_square: residuals.iter().map(|r| r * r).sum(),
            lines,
            residuals,
        });
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn curve(points: Vec<(f64, f64)>) -> ModelCurve {
        ModelCurve {
            points,
            status: "test".into(),
        }
    }

    #[test]
    fn states_are_located_between_steps_on_the_model_curve() {
        // P(c) = 100 − (c − 2)² at c = 0.5, 1, …, 4 (and P = 0 at c = 0): the vertex of the
        // parabola through the three highest steps is c* = 2, P* = 100 exactly.
        let pts: Vec<(f64, f64)> = (0..=8)
            .map(|k| {
                let c = 0.5 * k as f64;
                (
                    c,
                    if k == 0 {
                        0.0
                    } else {
                        100.0 - (c - 2.0) * (c - 2.0)
                    },
                )
            })
            .collect();
        let c = curve(pts);
        assert!((state_cmod(&c, StateSpec::Peak, "peak").unwrap() - 2.0).abs() < 1e-12);
        // 0.99 P* = 99 is first reached at the step c = 1 (P = 99).
        let pre = state_cmod(&c, StateSpec::Pre(0.99), "0.99pre").unwrap();
        assert!((pre - 1.0).abs() < 1e-12, "{pre}");
        // After the peak the load falls to 96 only: 0.9 P* is not reached.
        assert!(state_cmod(&c, StateSpec::Post(0.9), "0.9post").is_err());
        // 0.98 P* = 98 after the peak: between c = 3.0 (99) and 3.5 (97.75), linear in load.
        let post = state_cmod(&c, StateSpec::Post(0.98), "0.98post").unwrap();
        assert!((post - (3.0 + (98.0 - 99.0) / (97.75 - 99.0) * 0.5)).abs() < 1e-12);
    }

    #[test]
    fn each_point_is_weighed_by_its_own_noise() {
        // Four points, a measured increment that is not a rigid motion, the model's zero: the
        // residuals with σ_i from the std column are those with σ = 1 divided by σ_i.
        let src = MeasuredField {
            label: "DIC".into(),
            files: vec![],
            xy: vec![[0.0, 0.0], [1.0, 0.0], [0.0, 1.0], [1.0, 1.0]],
            du: vec![[0.0, 0.0], [1e-3, 0.0], [0.0, 2e-3], [3e-3, 1e-3]],
            total_b: None,
            std: Some(vec![1e-4, 2e-4, 4e-4, 8e-4]),
            unpaired: 0,
        };
        let probe = FieldProbe {
            inside: vec![(0..4).map(|i| (i, vec![])).collect()],
            outside: vec![0],
        };
        let mut t = FieldTargets {
            sources: vec![src],
            from: ("0.9pre".into(), StateSpec::Pre(0.9)),
            to: ("peak".into(), StateSpec::Peak),
            noise: Noise::Given(1.0),
            lines: vec![0.0],
        };
        let model = vec![[0.0, 0.0]; 4];
        let unit = misfits(&t, &probe, &model).unwrap().remove(0).residuals;
        t.noise = Noise::Predicted;
        let own = misfits(&t, &probe, &model).unwrap().remove(0).residuals;
        let sigma = [1e-4, 2e-4, 4e-4, 8e-4];
        for (k, (u, o)) in unit.iter().zip(&own).enumerate() {
            assert!(
                (o - u / sigma[k / 2]).abs() <= 1e-9 * o.abs().max(1.0),
                "{k}: {o} {u}"
            );
        }
        assert!(unit.iter().any(|u| u.abs() > 1e-4), "{unit:?}");
    }

    #[test]
    fn fields_are_linear_in_cmod_between_steps() {
        let c = curve(vec![(0.0, 0.0), (1.0, 10.0), (2.0, 20.0)]);
        let f = vec![vec![[0.0, 0.0]], vec![[1.0, -2.0]], vec![[3.0, -4.0]]];
        assert_eq!(field_at(&c, &f, 1.5), vec![[2.0, -3.0]]);
        assert_eq!(field_at(&c, &f, 0.25), vec![[0.25, -0.5]]);
    }
}
