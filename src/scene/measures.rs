//! The two quantities of particle scenes that `units` has no dimension for: a density and a
//! speed (the loading rate). As every quantity in a scene, a bare number is in fpz's base
//! units (t/mm³ — the mass unit of N, mm and s —, mm/s) and a string carries its unit:
//! `"2650 kg/m3"` → 2.65e-9 t/mm³, `"0.5 mm/s"`, `"30 mm/min"` → 0.5 mm/s.

use crate::units::{self, Dimension};
use serde::{Deserialize, Deserializer};
use std::fmt;

/// A density or a speed in base units; the kind is the const parameter, as for
/// [`units::Quantity`].
#[derive(Clone, Copy, Debug, PartialEq, PartialOrd)]
pub struct Measure<const K: u8>(pub f64);

pub const DENSITY: u8 = 0;
pub const SPEED: u8 = 1;

/// ρ in t/mm³ (1 t = 1 N s²/mm).
pub type Density = Measure<DENSITY>;
/// mm/s.
pub type Speed = Measure<SPEED>;

/// (unit, factor to the base unit), longest names first so that a suffix test finds the
/// whole unit ("mm/s" before "m/s").
fn units_of(kind: u8) -> (&'static str, &'static [(&'static str, f64)]) {
    match kind {
        // 1 kg/m³ = 1e-3 t / 1e9 mm³; 1 g/cm³ = 1e-6 t / 1e3 mm³.
        DENSITY => (
            "t/mm^3",
            &[
                ("kg/m^3", 1e-12),
                ("g/cm^3", 1e-9),
                ("t/mm^3", 1.0),
                ("kg/m3", 1e-12),
                ("g/cm3", 1e-9),
                ("t/mm3", 1.0),
            ],
        ),
        _ => (
            "mm/s",
            &[
                ("mm/min", 1.0 / 60.0),
                ("um/s", 1e-3),
                ("µm/s", 1e-3),
                ("mm/s", 1.0),
                ("m/s", 1e3),
            ],
        ),
    }
}

/// Parse `"2650 kg/m3"` into the base unit of `kind`.
pub fn parse(text: &str, kind: u8) -> Result<f64, String> {
    let (base, table) = units_of(kind);
    let t = text.trim();
    let found = table.iter().find(|(u, _)| t.ends_with(u));
    let (number, factor) = match found {
        Some((u, f)) => (&t[..t.len() - u.len()], *f),
        None if t.ends_with(|c: char| c.is_ascii_digit() || c == '.') => (t, 1.0),
        None => {
            let names: Vec<&str> = table.iter().map(|(u, _)| *u).collect();
            return Err(format!(
                "\"{text}\": unknown unit for a {base} (accepted: {})",
                names.join(", ")
            ));
        }
    };
    let v = units::parse(number, Dimension::Dimensionless)
        .map_err(|_| format!("\"{text}\" does not start with a number"))?;
    Ok(v * factor)
}

impl<'de, const K: u8> Deserialize<'de> for Measure<K> {
    fn deserialize<De: Deserializer<'de>>(d: De) -> Result<Self, De::Error> {
        struct V<const K: u8>;
        impl<const K: u8> serde::de::Visitor<'_> for V<K> {
            type Value = Measure<K>;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                let (base, table) = units_of(K);
                let names: Vec<&str> = table.iter().map(|(u, _)| *u).collect();
                write!(
                    f,
                    "a number in {base} or a string with a unit ({})",
                    names.join(", ")
                )
            }
            fn visit_f64<E: serde::de::Error>(self, v: f64) -> Result<Self::Value, E> {
                if v.is_finite() {
                    Ok(Measure(v))
                } else {
                    Err(E::custom(format!("{v} is not a finite number")))
                }
            }
            fn visit_i64<E: serde::de::Error>(self, v: i64) -> Result<Self::Value, E> {
                Ok(Measure(v as f64))
            }
            fn visit_u64<E: serde::de::Error>(self, v: u64) -> Result<Self::Value, E> {
                Ok(Measure(v as f64))
            }
            fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<Self::Value, E> {
                parse(v, K).map(Measure).map_err(E::custom)
            }
        }
        d.deserialize_any(V::<K>)
    }
}

impl<const K: u8> serde::Serialize for Measure<K> {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_f64(self.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn densities_and_speeds_convert_to_base_units() {
        let rel = |a: f64, b: f64| ((a - b) / b).abs() < 1e-14;
        assert!(rel(parse("2650 kg/m3", DENSITY).unwrap(), 2.65e-9));
        assert!(rel(parse("2.65 g/cm^3", DENSITY).unwrap(), 2.65e-9));
        assert!(rel(parse("2.65e-9", DENSITY).unwrap(), 2.65e-9));
        assert!(rel(parse("30 mm/min", SPEED).unwrap(), 0.5));
        assert!(rel(parse("2 m/s", SPEED).unwrap(), 2000.0));
        assert!(rel(parse("5 um/s", SPEED).unwrap(), 5e-3));
        let err = parse("3 km/h", SPEED).unwrap_err();
        assert!(err.contains("unknown unit"), "{err}");
        assert!(parse("kg/m3", DENSITY).is_err());
    }
}
