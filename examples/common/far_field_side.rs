//! One side's far field condensed (`fpz::bpm::far_field`) and its field recovered once, for
//! the examples that measure the condensation; prints the sizes and the times.

use fpz::bpm::far_field::FarField;
use std::time::Instant;

/// [`measure`] the left side, then the right: `side(left)` gives its `piece` and `layer`.
pub fn measure_sides(
    k: faer::sparse::SparseColMatRef<'_, usize, f64>,
    threads: usize,
    side: impl Fn(bool) -> (Vec<Option<usize>>, Vec<usize>),
) -> Result<(), Box<dyn std::error::Error>> {
    for left in [true, false] {
        let (piece, layer) = side(left);
        measure(
            k,
            &piece,
            &layer,
            threads,
            if left { "left" } else { "right" },
        )?;
    }
    Ok(())
}

/// Condense the side (`piece`, `layer` as `FarField::condense` takes them), recover its field
/// for a layer displacement of 1e-4 and no forces, and print one line.
fn measure(
    k: faer::sparse::SparseColMatRef<'_, usize, f64>,
    piece: &[Option<usize>],
    layer: &[usize],
    threads: usize,
    side: &str,
) -> Result<(), Box<dyn std::error::Error>> {
    let start = Instant::now();
    let ff = FarField::condense(k, piece, layer, threads)?;
    let condense = start.elapsed().as_secs_f64();
    let start = Instant::now();
    let u = ff.recover(k, &vec![1e-4; ff.layer.len()], &vec![0.0; k.ncols()])?;
    let recover = start.elapsed().as_secs_f64();
    println!(
        "{side} side: {} far-field unknowns in {} pieces, layer {}, largest frontier {}; \
         condense {condense:.2} s, recover {recover:.2} s (|u| max {:.2e})",
        ff.equations.len(),
        piece.iter().flatten().max().map_or(0, |p| p + 1),
        ff.layer.len(),
        ff.largest_frontier,
        u.iter().fold(0.0f64, |m, v| m.max(v.abs()))
    );
    Ok(())
}
