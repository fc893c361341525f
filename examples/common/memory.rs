//! The process's memory, from /proc/self/status (Linux), for the examples that measure it.

/// A line of /proc/self/status, e.g. "VmRSS" or "VmHWM" (kB; NaN where there is none).
pub fn status_kb(key: &str) -> f64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            let line = s.lines().find(|l| l.starts_with(key))?;
            line.split_whitespace().nth(1)?.parse().ok()
        })
        .unwrap_or(f64::NAN)
}

/// Reset the high-water mark VmHWM to the current resident size (writing 5 to
/// /proc/self/clear_refs), so that it measures what comes after.
pub fn reset_peak() {
    let _ = std::fs::write("/proc/self/clear_refs", "5");
}

/// Print the resident size `held` (kB, before) and the peak since [`reset_peak`].
pub fn print_peak(held: f64, what: &str) {
    println!(
        "memory: {:.2} GB resident before, {:.2} GB peak while {what}",
        held / 1e6,
        status_kb("VmHWM") / 1e6
    );
}
