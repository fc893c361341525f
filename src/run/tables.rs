//! The per-step tables `curve.csv` (rows: [`super::curve`]) and `crack_state.csv` (rows:
//! here), written through one appending CSV writer.

use crate::atomic_file;
use crate::error::{Error, Result};
use crate::post::crack_state::CrackState;
use crate::solver::path::StepRecord;
use std::fmt::Write;
use std::path::{Path, PathBuf};

/// The header of `crack_state.csv`: the crack state of every converged step (lengths along the
/// interface curve, mm).
pub const CRACK_STATE_HEADER: &str = "step,load_N,cmod_mm,traction_free_length_mm,process_zone_length_mm,crack_tip_mm,real_crack_tip_mm,crack_tip_y_mm,ctod_mm\n";

/// One `crack_state.csv` row; `load_scale` turns λ into newtons.
pub fn crack_state_row(r: &StepRecord, load_scale: f64, cs: &CrackState, out: &mut String) {
    let _ = writeln!(
        out,
        "{},{:.9e},{},{:.6e},{:.6e},{:.6e},{:.6e},{:.6e},{:.6e}",
        r.step,
        r.lambda * load_scale,
        r.cmod.map_or(String::new(), |v| format!("{v:.9e}")),
        cs.traction_free_length_mm,
        cs.process_zone_length_mm,
        cs.crack_tip_mm,
        cs.real_crack_tip_mm,
        cs.crack_tip_xy[1],
        cs.ctod_mm
    );
}

/// A CSV file growing by rows. The first write of a run replaces the file whole (header and,
/// on resume, the rows so far); later writes append the new rows in one write, so a stopped
/// or killed run keeps every row it wrote, whole.
pub struct Table {
    path: PathBuf,
    text: String,
    /// Bytes of `text` in the file; None before the first write of this run.
    written: Option<usize>,
}

impl Table {
    /// The table at `path` holding `text` (a header, or the rows of a resumed run).
    pub fn new(path: PathBuf, text: String) -> Self {
        Table {
            path,
            text,
            written: None,
        }
    }

    pub fn text(&self) -> &str {
        &self.text
    }

    /// Where the next rows go.
    pub fn rows(&mut self) -> &mut String {
        &mut self.text
    }

    /// Bring the file up to date with the text.
    pub fn write(&mut self) -> Result<()> {
        match self.written {
            None => atomic_file::write_replace(&self.path, self.text.as_bytes())?,
            Some(old) => append(&self.path, &self.text.as_bytes()[old..])?,
        }
        self.written = Some(self.text.len());
        Ok(())
    }
}

/// Append `bytes` to an existing file (one write: a killed run leaves whole rows).
fn append(path: &Path, bytes: &[u8]) -> Result<()> {
    use std::io::Write;
    let mut f = std::fs::OpenOptions::new()
        .append(true)
        .open(path)
        .map_err(|e| Error::io(path, e))?;
    f.write_all(bytes).map_err(|e| Error::io(path, e))
}
