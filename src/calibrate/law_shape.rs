//! The cohesive law being fitted: its shape (linear, bilinear, exponential) and its two fitted
//! parameters, the tensile strength f_t (MPa) and the fracture energy G_F (N/mm). Every other
//! parameter (penalty, shear stiffness, β, μ, bilinear kink ratios) stays as the scene gives it.
//! The shapes are the laws set by f_t and G_F ([`LawSpec::KINDS`]).

use crate::cohesive::LawSpec;
use crate::error::{Error, Result};

/// The shapes `fpz calibrate --laws` accepts: every law set by f_t and G_F (the `bpm` law has
/// no (f_t, G_F) pair to fit).
pub fn shapes() -> Vec<&'static str> {
    LawSpec::KINDS
        .iter()
        .filter(|k| k.has_strength_and_energy)
        .map(|k| k.name)
        .collect()
}

/// Check a `--laws` entry.
pub fn parse_shape(name: &str) -> Result<&'static str> {
    let n = name.trim();
    let shapes = shapes();
    shapes.iter().copied().find(|s| *s == n).ok_or_else(|| {
        Error::input(format!(
            "--laws: unknown law shape '{n}'; calibrate fits: {}",
            shapes.join(", ")
        ))
    })
}

/// A law of the given shape starting from the scene's law: the scene's own law if it has that
/// shape, else the shape's defaults with the scene's f_t, G_F and penalty (if it gives one).
pub fn shape_spec(shape: &str, scene_law: &LawSpec) -> Result<LawSpec> {
    if scene_law.name() == shape {
        return Ok(scene_law.clone());
    }
    let (ft, gf) = scene_law.strength_and_energy().ok_or_else(|| {
        Error::input(format!(
            "calibrate: the scene's law is '{}', which has no (f_t, G_F) pair; \
             use a {} law in the scene",
            scene_law.name(),
            either(&shapes())
        ))
    })?;
    let mut text = format!("type = \"{shape}\"\nft = {ft:?}\ngf = {gf:?}\n");
    if let Some(k) = scene_law.penalty() {
        text.push_str(&format!("penalty = {k:?}\n"));
    }
    toml::from_str(&text).map_err(|e| Error::input(format!("calibrate: law '{shape}': {e}")))
}

/// "a, b or c".
fn either(names: &[&str]) -> String {
    match names.split_last() {
        Some((last, [])) => last.to_string(),
        Some((last, rest)) => format!("{} or {last}", rest.join(", ")),
        None => String::new(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shapes_are_the_laws_set_by_strength_and_energy() {
        assert_eq!(shapes(), ["linear", "bilinear", "exponential"]);
        let bpm: LawSpec =
            toml::from_str("type = \"bpm\"\nkn = 1e4\nft = 3\nkn_over_knp = 200").unwrap();
        assert_eq!(
            shape_spec("linear", &bpm).unwrap_err().to_string(),
            "calibrate: the scene's law is 'bpm', which has no (f_t, G_F) pair; use a linear, \
             bilinear or exponential law in the scene"
        );
        let linear: LawSpec = toml::from_str("type = \"linear\"\nft = 3\ngf = 0.06").unwrap();
        let fitted = linear.with_strength_and_energy(2.0, 0.05);
        assert_eq!(fitted.strength_and_energy(), Some((2.0, 0.05)));
        assert_eq!(bpm.with_strength_and_energy(2.0, 0.05), bpm);
    }
}
