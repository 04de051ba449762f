//! Atomic file writes (SPEC §5 "output files are written atomically"): the content goes to a
//! temporary file in the destination's directory, is flushed and fsynced, and is then renamed
//! over the destination. A reader — or a run killed at any instant — sees either the old file
//! or the complete new one, never a torn one. On any error (or a panic in the writer) the
//! temporary file is removed and the destination is left as it was.

use std::fs::{File, OpenOptions};
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use super::OutputError;

/// Distinguishes temporary files of concurrent writers within one process.
static COUNTER: AtomicU64 = AtomicU64::new(0);

/// Removes the temporary file on drop unless the write was committed (covers errors and panics).
struct TempGuard {
    path: PathBuf,
    committed: bool,
}

impl Drop for TempGuard {
    fn drop(&mut self) {
        if !self.committed {
            let _ = std::fs::remove_file(&self.path);
        }
    }
}

/// The temporary sibling of `path`: `.NAME.tmp-PID-N`, hidden, in the same directory (so the
/// rename never crosses a file system).
fn temp_path(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let n = COUNTER.fetch_add(1, Ordering::Relaxed);
    path.with_file_name(format!(".{name}.tmp-{}-{n}", std::process::id()))
}

/// Writes `path` atomically with the bytes that `write` produces into a buffered writer.
///
/// The parent directory must exist. Errors name `path`.
pub fn write_atomic<F>(path: &Path, write: F) -> Result<(), OutputError>
where
    F: FnOnce(&mut BufWriter<File>) -> io::Result<()>,
{
    if path.file_name().is_none() {
        return Err(OutputError::invalid(
            "atomic write",
            "path",
            path.display(),
            "a path that names a file",
        ));
    }
    let tmp = temp_path(path);
    let file = OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(&tmp)
        .map_err(OutputError::io(path))?;
    let mut guard = TempGuard {
        path: tmp,
        committed: false,
    };
    let mut w = BufWriter::with_capacity(1 << 16, file);
    let result = write(&mut w)
        .and_then(|()| w.flush())
        .and_then(|()| w.get_ref().sync_all());
    result.map_err(OutputError::io(path))?;
    drop(w);
    std::fs::rename(&guard.path, path).map_err(OutputError::io(path))?;
    guard.committed = true;
    sync_parent(path);
    Ok(())
}

/// Writes `bytes` to `path` atomically (see [`write_atomic`]).
pub fn write_atomic_bytes(path: &Path, bytes: &[u8]) -> Result<(), OutputError> {
    write_atomic(path, |w| w.write_all(bytes))
}

/// Makes the rename durable (fsync of the directory entry). Best effort: some platforms and
/// file systems do not allow opening a directory; the rename itself is already atomic.
fn sync_parent(path: &Path) {
    #[cfg(unix)]
    {
        let parent = match path.parent() {
            Some(p) if !p.as_os_str().is_empty() => p,
            _ => Path::new("."),
        };
        if let Ok(dir) = File::open(parent) {
            let _ = dir.sync_all();
        }
    }
    #[cfg(not(unix))]
    let _ = path;
}
