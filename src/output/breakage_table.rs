//! `breakage.csv` of a bonded particle model run: one row per bond that broke, appended
//! through the run's one table writer (`run::tables::Table`) with this header and rows.
//!
//! Columns: the step, the two disks (indices of the particle `.vtu` points), the contact point
//! x, y when it broke (mm), the mode (`tensile`: the normal bond softened to zero; `shear`:
//! |F_s| reached s_b), and the load (N) and CMOD (mm, empty if not measured) of that step.

use std::fmt::Write as _;

use crate::bpm::contact::Failure;
use crate::bpm::crack_state::BrokenBond;

/// The header of `breakage.csv`.
pub const BREAKAGE_HEADER: &str = "step,particle_i,particle_j,x_mm,y_mm,mode,load_N,cmod_mm\n";

/// The name of a failure mode in `breakage.csv`.
pub fn mode_name(mode: Failure) -> &'static str {
    match mode {
        Failure::Tensile => "tensile",
        Failure::Shear => "shear",
    }
}

/// Appends the row of `bond`, broken at `step` under `load_n` (N) and `cmod_mm`, to `out`.
pub fn breakage_row(
    step: usize,
    bond: &BrokenBond,
    load_n: f64,
    cmod_mm: Option<f64>,
    out: &mut String,
) {
    let _ = writeln!(
        out,
        "{},{},{},{:.9e},{:.9e},{},{:.9e},{}",
        step,
        bond.particles[0],
        bond.particles[1],
        bond.point[0],
        bond.point[1],
        mode_name(bond.mode),
        load_n,
        cmod_mm.map_or(String::new(), |v| format!("{v:.9e}"))
    );
}
