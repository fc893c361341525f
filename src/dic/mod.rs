//! Digital image correlation (DIC): displacement fields from a reference and a current speckle
//! image, and synthetic speckle images with an exactly known displacement field.
//!
//! # Image convention
//!
//! Pixel `(i, j)` (column `i`, row `j`) has its centre at `(x, y) = (i, j)`: the origin is the
//! centre of the top-left pixel, x points right, y points down, lengths are in pixels (px).
//! Displacements are Lagrangian: a material point at `X` in the reference image is at
//! `x = X + u(X)` in the current image, and `u` is reported at the reference grid points.
//!
//! # Method (what runs, in order)
//!
//! 1. [`image_io`]: 8/16-bit grey PNG or TIFF → `f64` grey levels.
//! 2. [`bspline`]: both images become cubic B-spline coefficient images (the interpolant).
//! 3. [`fft_search`]: for a seed point, the integer displacement that maximises the
//!    zero-normalised cross-correlation (ZNCC) over a search window, computed with FFTs (the
//!    seed paper's eq. 1, normalised).
//! 4. [`icgn`]: inverse-compositional Gauss–Newton refinement with an affine (default) or a
//!    quadratic subset shape function ([`shape_function`]; ZNSSD criterion); or [`peak_fit`], the fast option (integer ZNCC hill climb and a
//!    3-point Gaussian peak fit per axis).
//! 5. [`propagate`]: reliability-guided propagation from one seed per block of the grid
//!    (blocks in parallel); each point starts from the best-correlated finished neighbour.
//! 6. [`quality`]: the gate that flags points with too little texture, low correlation, no
//!    convergence or a subset leaving the image.
//! 7. [`crack_line`]: the opening profile along a known line from subsets split at the line.
//! 8. [`output`]: CSV and `.vtu` point fields.
//! 9. [`accumulate`]: an incremental sequence's totals per reference material point.
//! 10. [`sequence`]: one current image or a sequence against the reference, every field written.
//!
//! Synthetic images: [`speckle`] (the continuous speckle pattern), [`synth_field`] (analytic
//! displacement fields), [`run_field`] (an fpz run's displacement field), [`render`] (the
//! camera: pixel integration at exactly back-mapped positions, noise, bit depth), [`synth_pair`]
//! (a reference and a deformed image written together); [`star`] scores a measurement of the
//! DIC Challenge 2.0 star (spatial resolution and noise).

pub mod accumulate;
pub mod bias_plot;
pub mod bspline;
#[cfg(target_arch = "x86_64")]
mod bspline_avx2;
pub mod crack_line;
pub mod fft_search;
pub mod icgn;
pub mod image_io;
pub mod output;
pub mod particle_field;
pub mod peak_fit;
pub mod propagate;
pub mod quality;
pub mod render;
pub mod run_field;
pub mod sequence;
pub mod shape_function;
pub mod speckle;
pub mod star;
mod subset_sums;
pub mod synth_field;
pub mod synth_pair;
mod warped_sums;
