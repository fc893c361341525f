//! What `fpz profile` and `fpz compare` share: the default states of a finished run and
//! `lo,hi` ranges.

use fpz::error::{Error, Result};
use fpz::results::profiles::parse_values;
use std::path::Path;

/// `lo,hi` with lo < hi; `what` names the option in the error.
pub fn range(text: &str, what: &str) -> Result<(f64, f64)> {
    let v = parse_values(text, ' ')?;
    match v[..] {
        [a, b] if a < b => Ok((a, b)),
        _ => Err(Error::input(format!(
            "{what} `{text}`: expected lo,hi with lo < hi"
        ))),
    }
}

/// The default states: 0.9pre → peak for a path-following run, zero → final for a linear one.
pub fn default_states(run_dir: &Path) -> (&'static str, &'static str) {
    if run_dir.join("curve.csv").exists() {
        ("0.9pre", "peak")
    } else {
        ("zero", "final")
    }
}
