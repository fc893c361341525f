//! What a calibration reports while it runs, for the caller to show (the `fpz calibrate`
//! command prints each as one line on stderr).

/// One event of a calibration.
#[derive(Clone, Copy, Debug)]
pub enum Progress<'a> {
    /// A forward run of a fit finished: its parameters, the computed peak load and the RMS
    /// of the residuals against the target.
    Run {
        /// Forward runs made so far (this one included).
        run: usize,
        law: &'a str,
        ft_mpa: f64,
        gf_n_per_mm: f64,
        peak_n: f64,
        rms_n: f64,
    },
    /// The fit of one law shape converged or ran out of iterations.
    Fitted {
        law: &'a str,
        ft_mpa: f64,
        gf_n_per_mm: f64,
        rms_n: f64,
        iterations: usize,
    },
}
