//! Atomic file writing: a reader (ParaView, a plotting script, a second fpz run) never sees a
//! half-written file.
//!
//! The bytes go to a temporary file in the target's own directory (so the final `rename` stays on
//! one file system and is atomic on POSIX), named `.{file}.tmp-{pid}-{n}` (`n` a per-process
//! counter, so two threads writing the same target do not share a temporary file). The file is
//! flushed and `fsync`ed, then renamed over the target, and the directory is `fsync`ed on a
//! best-effort basis (Unix only). On any error the temporary file is removed and the error is an
//! [`Error::Io`] naming the *final* path; an existing target is then left untouched. A path
//! that names no file (`dir/..`, `/`) is an input error before anything is written.

use std::fs::{self, File, OpenOptions};
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use crate::error::{Error, Result};

/// Writes `bytes` to `path` atomically (temporary file, fsync, rename).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    write_atomic_with(path, |w| w.write_all(bytes).map_err(|e| Error::io(path, e)))
}

/// Writes `bytes` to `path` through a temporary file and a rename, without fsync: readers still
/// never see a half-written file (and a killed process leaves the old or the new file), but the
/// data may not have reached the disk if the machine itself fails. For the per-step outputs of a
/// run, which are rewritten many times; the final summary uses [`write_atomic`].
pub fn write_replace(path: &Path, bytes: &[u8]) -> Result<()> {
    write_with(path, false, |w| {
        w.write_all(bytes).map_err(|e| Error::io(path, e))
    })
}

/// Writes to `path` atomically through `fill`, which receives a buffered writer on the temporary
/// file. If `fill` returns an error, that error is returned unchanged (after the temporary file
/// has been removed); errors of the file operations themselves are `Error::Io` naming `path`.
pub fn write_atomic_with<F>(path: &Path, fill: F) -> Result<()>
where
    F: FnOnce(&mut dyn Write) -> Result<()>,
{
    write_with(path, true, fill)
}

fn write_with<F>(path: &Path, durable: bool, fill: F) -> Result<()>
where
    F: FnOnce(&mut dyn Write) -> Result<()>,
{
    if path.file_name().is_none() {
        return Err(Error::input(format!(
            "{}: not a file name to write to",
            path.display()
        )));
    }
    let tmp = temp_path(path).map_err(|e| Error::io(path, e))?;
    let file = OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(&tmp)
        .map_err(|e| Error::io(path, e))?;
    // From here on, every failure removes the temporary file.
    let guard = TempGuard(Some(tmp.clone()));
    let mut w = BufWriter::new(file);
    fill(&mut w)?;
    let file = w
        .into_inner()
        .map_err(|e| Error::io(path, e.into_error()))?;
    if durable {
        file.sync_all().map_err(|e| Error::io(path, e))?;
    }
    drop(file);
    fs::rename(&tmp, path).map_err(|e| Error::io(path, e))?;
    guard.disarm();
    if durable {
        sync_dir(path);
    }
    Ok(())
}

/// Removes the temporary file on drop unless disarmed (covers early returns and panics in `fill`).
struct TempGuard(Option<PathBuf>);

impl TempGuard {
    fn disarm(mut self) {
        self.0 = None;
    }
}

impl Drop for TempGuard {
    fn drop(&mut self) {
        if let Some(p) = self.0.take() {
            let _ = fs::remove_file(p);
        }
    }
}

/// `dir/.{file}.tmp-{pid}-{n}` beside `path`.
fn temp_path(path: &Path) -> io::Result<PathBuf> {
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let name = path
        .file_name()
        .ok_or_else(|| io::Error::new(io::ErrorKind::InvalidInput, "path does not name a file"))?;
    let n = COUNTER.fetch_add(1, Ordering::Relaxed);
    let tmp_name = format!(
        ".{}.tmp-{}-{}",
        name.to_string_lossy(),
        std::process::id(),
        n
    );
    Ok(match path.parent() {
        Some(dir) if !dir.as_os_str().is_empty() => dir.join(tmp_name),
        _ => PathBuf::from(tmp_name),
    })
}

/// Best-effort fsync of the directory holding `path`, so the rename itself is durable.
fn sync_dir(path: &Path) {
    #[cfg(unix)]
    {
        let dir = match path.parent() {
            Some(d) if !d.as_os_str().is_empty() => d,
            _ => Path::new("."),
        };
        if let Ok(d) = File::open(dir) {
            let _ = d.sync_all();
        }
    }
    #[cfg(not(unix))]
    let _ = path;
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A fresh, empty directory under the system temp dir.
    fn scratch_dir(tag: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!(
            "fpz-atomic-{}-{}-{}",
            tag,
            std::process::id(),
            std::time::SystemTime::now()
                .duration_since(std::time::UNIX_EPOCH)
                .map(|t| t.as_nanos())
                .unwrap_or(0)
        ));
        fs::create_dir_all(&d).unwrap();
        d
    }

    fn entries(dir: &Path) -> Vec<String> {
        let mut v: Vec<String> = fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    }

    #[test]
    fn writes_new_file_and_leaves_no_temp() {
        let d = scratch_dir("new");
        let p = d.join("out.txt");
        write_atomic(&p, b"hello").unwrap();
        assert_eq!(fs::read(&p).unwrap(), b"hello");
        assert_eq!(entries(&d), vec!["out.txt".to_string()]);
        fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn replaces_existing_file() {
        let d = scratch_dir("replace");
        let p = d.join("out.txt");
        fs::write(&p, b"old contents that are longer").unwrap();
        write_atomic(&p, b"new").unwrap();
        assert_eq!(fs::read(&p).unwrap(), b"new");
        assert_eq!(entries(&d), vec!["out.txt".to_string()]);
        fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn failing_closure_removes_temp_and_keeps_old_target() {
        let d = scratch_dir("fail");
        let p = d.join("out.txt");
        fs::write(&p, b"old").unwrap();
        let r = write_atomic_with(&p, |w| {
            w.write_all(b"partial").map_err(|e| Error::io("x", e))?;
            Err(Error::input("boom"))
        });
        assert!(matches!(r, Err(Error::Input(ref m)) if m == "boom"));
        assert_eq!(fs::read(&p).unwrap(), b"old");
        assert_eq!(entries(&d), vec!["out.txt".to_string()]);
        fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn failing_closure_without_target_leaves_nothing() {
        let d = scratch_dir("fail-new");
        let p = d.join("out.txt");
        let r = write_atomic_with(&p, |_| Err(Error::input("no")));
        assert!(r.is_err());
        assert!(entries(&d).is_empty());
        fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn missing_directory_is_io_error_naming_final_path() {
        let d = scratch_dir("missing");
        let p = d.join("no_such_dir").join("out.txt");
        match write_atomic(&p, b"x") {
            Err(Error::Io { path, .. }) => assert_eq!(path, p.display().to_string()),
            other => panic!("expected Io error, got {other:?}"),
        }
        assert!(entries(&d).is_empty());
        fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn rename_onto_directory_fails_and_cleans_up() {
        let d = scratch_dir("ontodir");
        let p = d.join("target");
        fs::create_dir(&p).unwrap();
        fs::write(p.join("keep"), b"k").unwrap();
        let r = write_atomic(&p, b"x");
        assert!(matches!(r, Err(Error::Io { .. })), "{r:?}");
        assert_eq!(entries(&d), vec!["target".to_string()]);
        fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn a_path_naming_no_file_is_an_input_error_and_writes_nothing() {
        let d = scratch_dir("nofile");
        let p = d.join("..");
        let r = write_atomic(&p, b"x");
        assert!(matches!(r, Err(Error::Input(_))), "{r:?}");
        // `d/..` is the scratch root the other tests share: no temporary file may appear there.
        let root = entries(d.parent().unwrap());
        assert!(!root.iter().any(|e| e.contains(".tmp-")), "{root:?}");
        fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn temp_name_is_hidden_and_beside_target() {
        let t = temp_path(Path::new("/a/b/c.vtu")).unwrap();
        assert_eq!(t.parent(), Some(Path::new("/a/b")));
        let name = t.file_name().unwrap().to_string_lossy().into_owned();
        assert!(name.starts_with(".c.vtu.tmp-"), "{name}");
        let t = temp_path(Path::new("c.vtu")).unwrap();
        assert!(t.to_string_lossy().starts_with(".c.vtu.tmp-"));
        assert!(temp_path(Path::new("/")).is_err());
    }
}
