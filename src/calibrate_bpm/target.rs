//! The target macro-properties of a calibration, `--target e=7.0GPa,nu=0.25,ucs=31.6MPa,
//! sigma_t=3.8MPa,peak=1498N`: the property keys, their units (`crate::units`), the checks that
//! need no run. The lab sample's properties are [`Property`]; the beam's peak is not a lab
//! property and has its own field (its block is `beam_peak`).

use crate::error::{Error, Result};
use crate::units::{parse, Dimension};
use serde::Serialize;

/// A macro-property a lab test of the packed sample measures.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Property {
    /// Young's modulus E in uniaxial stress (MPa, plane, per unit thickness).
    E,
    /// Poisson's ratio ν in uniaxial stress.
    Nu,
    /// The direct tensile strength σ_t (peak grip stress of direct tension, MPa).
    SigmaT,
    /// The uniaxial compressive strength (peak |grip stress| of uniaxial compression, MPa).
    Ucs,
}

impl Property {
    pub const ALL: [Property; 4] = [Property::E, Property::Nu, Property::SigmaT, Property::Ucs];

    /// The key in `--target` and in `calibration.json`.
    pub fn key(self) -> &'static str {
        match self {
            Property::E => "e",
            Property::Nu => "nu",
            Property::SigmaT => "sigma_t",
            Property::Ucs => "ucs",
        }
    }

    /// Its unit in fpz's base units ("" for ν).
    pub fn unit(self) -> &'static str {
        match self {
            Property::Nu => "",
            _ => "MPa",
        }
    }

    pub fn index(self) -> usize {
        self as usize
    }

    fn dimension(self) -> Dimension {
        match self {
            Property::Nu => Dimension::Dimensionless,
            _ => Dimension::Stress,
        }
    }
}

/// The targets given, by property (`None`: not a target).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Targets {
    pub values: [Option<f64>; 4],
    /// The three-point-bending peak of the scene's beam (N).
    pub peak_n: Option<f64>,
}

impl Targets {
    /// Parse `key=value,key=value` (values with units as in scene files: "7.0GPa", "3.8 MPa",
    /// "0.25"). An unknown or repeated key, a value that does not parse, a value out of its
    /// range (E, σ_t, UCS > 0; 0 < ν < 1, the range of an isotropic plane material with a
    /// positive ν, which the fit's logarithm of ν needs) is an input error naming the key.
    /// Whether a packing can reach a target is known only after its lab runs (`fit`).
    pub fn parse(text: &str) -> Result<Targets> {
        let bad = |msg: String| Error::input(format!("--target: {msg}"));
        let mut t = Targets::default();
        for item in text.split(',').map(str::trim).filter(|s| !s.is_empty()) {
            let (key, value) = item
                .split_once('=')
                .ok_or_else(|| bad(format!("'{item}' is not KEY=VALUE")))?;
            let key = key.trim();
            if key == "peak" {
                if t.peak_n.is_some() {
                    return Err(bad("peak is given twice".into()));
                }
                let v = parse(value, Dimension::Force).map_err(|e| bad(format!("peak: {e}")))?;
                if v.is_nan() || v <= 0.0 {
                    return Err(bad(format!("peak = {v} is out of range (> 0)")));
                }
                t.peak_n = Some(v);
                continue;
            }
            let p = Property::ALL
                .into_iter()
                .find(|p| p.key() == key)
                .ok_or_else(|| {
                    bad(format!(
                        "unknown target '{key}' (known: e, nu, sigma_t, ucs, peak)"
                    ))
                })?;
            if t.values[p.index()].is_some() {
                return Err(bad(format!("{key} is given twice")));
            }
            let v = parse(value, p.dimension()).map_err(|e| bad(format!("{key}: {e}")))?;
            let ok = match p {
                Property::Nu => v > 0.0 && v < 1.0,
                _ => v > 0.0,
            };
            if !ok {
                let range = if p == Property::Nu {
                    "0 < nu < 1"
                } else {
                    "> 0"
                };
                return Err(bad(format!("{key} = {v} is out of range ({range})")));
            }
            t.values[p.index()] = Some(v);
        }
        if t.values.iter().all(Option::is_none) && t.peak_n.is_none() {
            return Err(bad(
                "no target given (keys: e, nu, sigma_t, ucs, peak)".into()
            ));
        }
        Ok(t)
    }

    pub fn get(&self, p: Property) -> Option<f64> {
        self.values[p.index()]
    }

    /// Whether any strength (σ_t, UCS) is a target.
    pub fn has_strength(&self) -> bool {
        self.get(Property::SigmaT).is_some() || self.get(Property::Ucs).is_some()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_seed_targets_parse_into_base_units() {
        let t = Targets::parse("e=7.0GPa,nu=0.25,ucs=31.6MPa, sigma_t = 3.8 MPa").unwrap();
        assert_eq!(t.values, [Some(7000.0), Some(0.25), Some(3.8), Some(31.6)]);
        let t = Targets::parse("sigma_t=3800 kPa").unwrap();
        assert!((t.get(Property::SigmaT).unwrap() - 3.8).abs() < 1e-12);
        assert!(t.has_strength() && t.get(Property::E).is_none());
        let t = Targets::parse("peak=1.498 kN").unwrap();
        assert!((t.peak_n.unwrap() - 1498.0).abs() < 1e-9 && !t.has_strength());
    }

    #[test]
    fn errors_name_the_key() {
        for (text, needle) in [
            ("", "no target given"),
            ("e", "'e' is not KEY=VALUE"),
            ("ucs=31.6 N", "ucs: \"31.6 N\": unknown unit"),
            ("nu=0", "nu = 0 is out of range"),
            ("peak=-3 N", "peak = -3 is out of range"),
            ("peak=3 MPa", "peak: \"3 MPa\": unknown unit"),
        ] {
            let e = Targets::parse(text).unwrap_err().to_string();
            assert!(e.contains(needle), "{text}: {e}");
        }
    }
}
