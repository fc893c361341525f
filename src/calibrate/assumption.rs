//! Which parameters a calibration fits, and how the others are tied down.
//!
//! A peak load is one number; it cannot fix the two parameters f_t and G_F (many pairs give the
//! same peak). One of them must be tied by an assumption:
//! - `CharacteristicLength` (default for a peak-only target): keep Hillerborg's characteristic
//!   length l_ch = E G_F / f_t² at the scene's value, so G_F = G_F⁰ (f_t / f_t⁰)² and only f_t
//!   is fitted. With the penalty fixed too, the model is then scaled in load alone
//!   (dimensional analysis: P = f_t B H Φ(H/l_ch, K_n H/E, geometry)), so the peak is ∝ f_t.
//! - `Gf(v)`: G_F fixed at v, f_t fitted.
//! - `Ft(v)`: f_t fixed at v, G_F fitted.
//! - `None` (a curve target): both fitted.
//!
//! Fitted parameters are log-transformed (x = ln f_t, ln G_F): both stay positive and a step
//! in x is a relative change.
//!
//! Young's modulus E is fixed at the scene's value unless the user frees it ([`Parameters`]:
//! then x gains ln(E/E⁰) last, a factor on every material's E).

use crate::error::{Error, Result};

#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Assumption {
    None,
    CharacteristicLength,
    Gf(f64),
    Ft(f64),
}

impl Assumption {
    /// Parse `--fix`: `gf=0.052` (N/mm, or with a unit: `gf=52 N/m`), `ft=2.1` (MPa, or
    /// `ft=2.1 MPa`), or `lch` (keep the scene's characteristic length).
    pub fn parse(text: &str) -> Result<Assumption> {
        let t = text.trim();
        if t == "lch" || t == "l_ch" {
            return Ok(Assumption::CharacteristicLength);
        }
        let bad = || {
            Error::input(format!(
                "--fix: expected gf=VALUE, ft=VALUE or lch, got '{t}' (e.g. --fix gf=0.052 or --fix \"gf=52 N/m\")"
            ))
        };
        let (k, v) = t.split_once('=').ok_or_else(bad)?;
        let v = v.trim();
        let (dim, make): (_, fn(f64) -> Assumption) = match k.trim() {
            "gf" | "GF" | "G_F" => (crate::units::Dimension::EnergyPerArea, Assumption::Gf),
            "ft" | "f_t" => (crate::units::Dimension::Stress, Assumption::Ft),
            _ => return Err(bad()),
        };
        let value = crate::units::parse(v, dim).map_err(|e| Error::input(format!("--fix: {e}")))?;
        if !(value.is_finite() && value > 0.0) {
            return Err(Error::input(format!("--fix: {k} must be > 0, got {value}")));
        }
        Ok(make(value))
    }

    /// Number of fitted parameters.
    pub fn free(self) -> usize {
        if self == Assumption::None {
            2
        } else {
            1
        }
    }

    /// Start point x0 (log-parameters) from the starting (f_t⁰, G_F⁰).
    pub fn start(self, ft0: f64, gf0: f64) -> Vec<f64> {
        match self {
            Assumption::None => vec![ft0.ln(), gf0.ln()],
            Assumption::CharacteristicLength | Assumption::Gf(_) => vec![ft0.ln()],
            Assumption::Ft(_) => vec![gf0.ln()],
        }
    }

    /// (f_t, G_F) of the log-parameters x; (f_t⁰, G_F⁰) is the reference of l_ch.
    pub fn params(self, x: &[f64], ft0: f64, gf0: f64) -> (f64, f64) {
        match self {
            Assumption::None => (x[0].exp(), x[1].exp()),
            Assumption::CharacteristicLength => {
                let ft = x[0].exp();
                (ft, gf0 * (ft / ft0).powi(2))
            }
            Assumption::Gf(g) => (x[0].exp(), g),
            Assumption::Ft(f) => (f, x[0].exp()),
        }
    }

    /// What the assumption says, for the report.
    pub fn describe(self, lch_mm: f64) -> String {
        match self {
            Assumption::None => "none: f_t and G_F both fitted".into(),
            Assumption::CharacteristicLength => format!(
                "the characteristic length l_ch = E G_F / f_t² is kept at the scene's {lch_mm:.1} mm; f_t fitted, G_F follows"
            ),
            Assumption::Gf(g) => format!("G_F fixed at {:.4} N/m (--fix); f_t fitted", 1e3 * g),
            Assumption::Ft(f) => format!("f_t fixed at {f:.4} MPa (--fix); G_F fitted"),
        }
    }
}

/// The parameter vector of a fit: the (f_t, G_F) part the assumption leaves free, and
/// ln(E/E⁰) last when E is freed.
#[derive(Clone, Copy, Debug)]
pub struct Parameters {
    pub assumption: Assumption,
    pub free_young: bool,
    /// The scene's (f_t⁰, G_F⁰).
    pub start: (f64, f64),
}

impl Parameters {
    /// x0: the scene's values.
    pub fn x0(&self) -> Vec<f64> {
        let mut x = self.assumption.start(self.start.0, self.start.1);
        if self.free_young {
            x.push(0.0);
        }
        x
    }

    /// (f_t, G_F, E/E⁰) of x.
    pub fn values(&self, x: &[f64]) -> (f64, f64, f64) {
        let (ft, gf) = self.assumption.params(x, self.start.0, self.start.1);
        let e = if self.free_young {
            x[x.len() - 1].exp()
        } else {
            1.0
        };
        (ft, gf, e)
    }

    /// The names of the entries of x.
    pub fn names(&self) -> Vec<String> {
        let mut n: Vec<String> = match self.assumption {
            Assumption::None => vec!["f_t".into(), "G_F".into()],
            Assumption::CharacteristicLength | Assumption::Gf(_) => vec!["f_t".into()],
            Assumption::Ft(_) => vec!["G_F".into()],
        };
        if self.free_young {
            n.push("E".into());
        }
        n
    }
}
