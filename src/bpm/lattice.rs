//! The regular hexagonal (triangular-lattice) packing of equal disks: the packing whose
//! elastic constants have a closed form (see `docs/BPM.md`), used to check the kernel.
//!
//! Rows along x, spacing d√3/2 in y (d = 2r); odd rows shifted by d/2. Centre of row k,
//! column c: (c d + (k mod 2) d/2, k d√3/2). Each interior disk touches 6 others; the area per
//! disk is A = (√3/2) d².

/// Centres of `columns` × `rows` touching disks of radius `radius` (mm), row by row.
pub fn hexagonal(columns: usize, rows: usize, radius: f64) -> Vec<[f64; 2]> {
    let d = 2.0 * radius;
    let dy = d * 3f64.sqrt() / 2.0;
    (0..rows)
        .flat_map(|k| {
            let shift = if k % 2 == 1 { 0.5 * d } else { 0.0 };
            (0..columns).map(move |c| [c as f64 * d + shift, k as f64 * dy])
        })
        .collect()
}

/// The area per disk of the packing, (√3/2) d² (mm²).
pub fn cell_area(radius: f64) -> f64 {
    let d = 2.0 * radius;
    0.5 * 3f64.sqrt() * d * d
}
