//! What a calibration fits: a peak load, a measured load–CMOD curve, measured displacement
//! fields ([`crate::calibrate::fields`]), or any of them together.
//!
//! Alone, a peak or a curve is fitted in newtons. With fields, every residual is weighed by its
//! measurement's noise, r = (model − measured)/σ: the loads by σ_P (`load_noise_n`, default 1 %
//! of the largest target load, a load cell's class), the displacements by theirs.
//!
//! A measured curve is a CSV file with a header naming at least the columns `load_N` and
//! `cmod_mm` (fpz's own `curve.csv` qualifies; other columns are ignored). Loads are taken as
//! magnitudes |P|.

use crate::calibrate::fields::FieldTargets;
use crate::error::{Error, Result};
use std::path::Path;

/// One measured point: CMOD (mm) and load (N).
pub type CurvePoint = (f64, f64);

#[derive(Clone, Debug, Default)]
pub struct Target {
    /// Target peak load (N).
    pub peak_n: Option<f64>,
    /// Measured (CMOD, load) points and the file they came from.
    pub curve: Option<(Vec<CurvePoint>, String)>,
    /// Measured displacement fields.
    pub fields: Option<FieldTargets>,
    /// σ_P: the standard deviation of a measured load (N), with fields; None = 1 % of the
    /// largest target load.
    pub load_noise_n: Option<f64>,
}

impl Target {
    /// Check the target: at least one part, positive finite peak.
    pub fn check(&self) -> Result<()> {
        if self.peak_n.is_none() && self.curve.is_none() && self.fields.is_none() {
            return Err(Error::input(
                "calibrate: give a target: --target-peak LOAD_N, --curve measured.csv and/or \
                 --measured FIELDS",
            ));
        }
        if let Some(f) = &self.fields {
            f.check()?;
        }
        if let Some(s) = self.load_noise_n {
            if !(s.is_finite() && s > 0.0) {
                return Err(Error::input(format!(
                    "--load-noise must be a positive load in N, got {s}"
                )));
            }
        }
        if let Some(p) = self.peak_n {
            if !(p.is_finite() && p > 0.0) {
                return Err(Error::input(format!(
                    "--target-peak must be a positive load in N, got {p}"
                )));
            }
        }
        Ok(())
    }

    /// The number of load residuals (curve points and the peak).
    pub fn load_residuals(&self) -> usize {
        self.curve.as_ref().map_or(0, |c| c.0.len()) + usize::from(self.peak_n.is_some())
    }

    /// The largest target load (N), 0 without one.
    pub fn load_scale(&self) -> f64 {
        (self.curve.iter())
            .flat_map(|c| c.0.iter().map(|p| p.1))
            .chain(self.peak_n)
            .fold(0.0, f64::max)
    }

    /// The weight 1/σ_P of a load residual: 1 (newtons) without fields.
    pub fn load_weight(&self) -> f64 {
        match &self.fields {
            None => 1.0,
            Some(_) => 1.0 / self.load_noise_n.unwrap_or(0.01 * self.load_scale()),
        }
    }
}

/// Parse a measured load–CMOD curve; `origin` names it in errors.
pub fn parse_curve(text: &str, origin: &str) -> Result<Vec<CurvePoint>> {
    let mut lines = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty() && !l.trim_start().starts_with('#'));
    let (hline, header) = lines.next().ok_or_else(|| {
        Error::parse(
            origin,
            1,
            "empty file: expected a header with load_N, cmod_mm",
        )
    })?;
    let names: Vec<&str> = header.split(',').map(str::trim).collect();
    let col = |name: &str| {
        names.iter().position(|n| *n == name).ok_or_else(|| {
            Error::parse(
                origin,
                hline + 1,
                format!(
                    "missing column '{name}' (the header has: {}); a measured curve needs load_N and cmod_mm",
                    names.join(", ")
                ),
            )
        })
    };
    let (il, ic) = (col("load_N")?, col("cmod_mm")?);
    let mut points = Vec::new();
    for (k, line) in lines {
        let cells: Vec<&str> = line.split(',').map(str::trim).collect();
        let num = |i: usize, name: &str| -> Result<f64> {
            let cell = cells.get(i).copied().unwrap_or("");
            match cell.parse::<f64>() {
                Ok(v) if v.is_finite() => Ok(v),
                _ => Err(Error::parse(
                    origin,
                    k + 1,
                    format!("{name}: expected a finite number, got '{cell}'"),
                )),
            }
        };
        points.push((num(ic, "cmod_mm")?, num(il, "load_N")?.abs()));
    }
    if points.len() < 3 {
        return Err(Error::parse(
            origin,
            hline + 1,
            format!(
                "a measured curve needs at least 3 points, got {}",
                points.len()
            ),
        ));
    }
    Ok(points)
}

/// Read a measured load–CMOD curve from a CSV file.
pub fn read_curve(path: &Path) -> Result<Vec<CurvePoint>> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    parse_curve(&text, &path.display().to_string())
}
