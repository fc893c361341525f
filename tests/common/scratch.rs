//! The scratch directory of one test.

use std::path::{Path, PathBuf};

/// A fresh, empty directory `$CARGO_TARGET_TMPDIR/<test binary>/<name>` (whatever an earlier
/// run left there is removed first; the directory is left after the test for inspection).
/// `name` must be unique within the test binary.
pub fn scratch_dir(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join(env!("CARGO_CRATE_NAME"))
        .join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap_or_else(|e| panic!("{}: {e}", d.display()));
    d
}
