//! Atomic file output (docs/conventions.md, "Images"): the data goes to a temporary file in
//! the destination's directory, which is renamed over the destination only once everything
//! was written and flushed. A reader therefore sees either the old file or the complete new
//! one, and a failed write leaves no partial file behind.
//!
//! The temporary file lives in the same directory because `rename` is atomic only within one
//! file system (POSIX `rename(2)`).
//!
//! A process stopped in the middle (SIGINT, SIGTERM, SIGKILL, power loss) would leave its
//! temporary file behind, so: every temporary file in flight is registered, and
//! [`remove_pending_temp_files`] (which the CLI calls from its SIGINT/SIGTERM handler) removes
//! them; and before writing, the temporary files that dead processes left next to the same
//! output (`.NAME.PID.N.tmp` whose PID no longer runs) are swept away.

use std::fs::{File, OpenOptions};
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Mutex;

use crate::error::ImageError;

/// Distinguishes temporary files of concurrent writes from one process.
static TEMP_COUNTER: AtomicU64 = AtomicU64::new(0);

/// The temporary files this process is writing now.
static PENDING: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

fn pending() -> std::sync::MutexGuard<'static, Vec<PathBuf>> {
    // A panic while holding the lock leaves the list intact; keep using it.
    PENDING
        .lock()
        .unwrap_or_else(|poisoned| poisoned.into_inner())
}

/// Removes every temporary file this process is writing now (for a signal handler that is
/// about to end the process; the writes in flight then fail or are never committed).
/// Returns how many were removed.
pub fn remove_pending_temp_files() -> usize {
    remove_pending_where(|_| true)
}

fn remove_pending_where(select: impl Fn(&Path) -> bool) -> usize {
    let mut list = pending();
    let mut removed = 0;
    list.retain(|p| {
        if !select(p) {
            return true;
        }
        removed += usize::from(std::fs::remove_file(p).is_ok());
        false
    });
    removed
}

fn forget_pending(temp: &Path) {
    pending().retain(|p| p != temp);
}

/// Writes `path` atomically: `fill` writes the content into a buffered temporary file in the
/// same directory; on success the file is flushed, synced and renamed to `path`.
///
/// If `fill` (or flushing, syncing, renaming) fails, the temporary file is removed, `path` is
/// left as it was, and the error is returned.
pub fn write_atomic<F>(path: impl AsRef<Path>, fill: F) -> Result<(), ImageError>
where
    F: FnOnce(&mut BufWriter<File>) -> Result<(), ImageError>,
{
    let path = path.as_ref();
    let (file, temp_path) = create_temp_beside(path)?;
    let result = fill_and_commit(file, &temp_path, path, fill);
    if result.is_err() {
        // The temporary file may already be gone (e.g. renamed); nothing more to undo.
        let _ = std::fs::remove_file(&temp_path);
    }
    forget_pending(&temp_path);
    result
}

fn fill_and_commit<F>(file: File, temp_path: &Path, path: &Path, fill: F) -> Result<(), ImageError>
where
    F: FnOnce(&mut BufWriter<File>) -> Result<(), ImageError>,
{
    let mut writer = BufWriter::new(file);
    fill(&mut writer)?;
    writer.flush()?;
    let file = writer.into_inner().map_err(|e| e.into_error())?;
    file.sync_all()?;
    drop(file);
    std::fs::rename(temp_path, path)?;
    Ok(())
}

/// Checks, before any work, that `path` can be written: it is not a directory, its folder
/// exists, and a temporary file can be made there (made and removed at once). A command with
/// several outputs checks them all first, so that it writes all of them or none.
pub fn check_writable(path: impl AsRef<Path>) -> Result<(), ImageError> {
    let path = path.as_ref();
    if path.is_dir() {
        return Err(ImageError::File(heliodon_fs::FsError::NotRegular {
            path: path.to_path_buf(),
            kind: "directory",
        }));
    }
    let (file, temp) = create_temp_beside(path)?;
    drop(file);
    let _ = std::fs::remove_file(&temp);
    forget_pending(&temp);
    Ok(())
}

/// Creates a new, uniquely named hidden file in the directory of `path`.
fn create_temp_beside(path: &Path) -> Result<(File, PathBuf), ImageError> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "output".to_owned());
    sweep_stale_temp_files(&dir, &name);
    loop {
        let n = TEMP_COUNTER.fetch_add(1, Ordering::Relaxed);
        let temp = dir.join(format!(".{name}.{}.{n}.tmp", std::process::id()));
        // Registered before it exists, so a signal arriving between the two still finds it.
        pending().push(temp.clone());
        match OpenOptions::new().write(true).create_new(true).open(&temp) {
            Ok(file) => return Ok((file, temp)),
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
                forget_pending(&temp);
                continue;
            }
            Err(e) => {
                forget_pending(&temp);
                return Err(e.into());
            }
        }
    }
}

/// Removes `.NAME.PID.N.tmp` files in `dir` left by processes that no longer run. Only where
/// `/proc` tells which processes run (Linux); elsewhere nothing is removed. Failures are
/// ignored: the sweep is housekeeping, never a reason to refuse a write.
fn sweep_stale_temp_files(dir: &Path, name: &str) {
    let proc_root = Path::new("/proc");
    if !proc_root.join("self").exists() {
        return;
    }
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    let prefix = format!(".{name}.");
    let own = std::process::id();
    for entry in entries.flatten() {
        let file_name = entry.file_name();
        let Some(rest) = file_name
            .to_str()
            .and_then(|n| n.strip_prefix(&prefix))
            .and_then(|n| n.strip_suffix(".tmp"))
        else {
            continue;
        };
        let Some((pid, counter)) = rest.split_once('.') else {
            continue;
        };
        let (Ok(pid), true) = (
            pid.parse::<u32>(),
            !counter.is_empty() && counter.bytes().all(|b| b.is_ascii_digit()),
        ) else {
            continue;
        };
        if pid != own && !proc_root.join(pid.to_string()).exists() {
            let _ = std::fs::remove_file(entry.path());
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dir_entries(dir: &Path) -> Vec<String> {
        let mut names: Vec<String> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        names.sort();
        names
    }

    #[test]
    fn writes_content_and_leaves_no_temporary() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("a.txt");
        write_atomic(&path, |w| Ok(w.write_all(b"hello")?)).unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), b"hello");
        assert_eq!(dir_entries(dir.path()), vec!["a.txt".to_owned()]);
    }

    #[test]
    fn failure_leaves_old_file_and_no_partial_file() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("b.txt");
        std::fs::write(&path, b"old").unwrap();
        let err = write_atomic(&path, |w| {
            w.write_all(b"partial new content")?;
            Err(ImageError::Encoding {
                format: "test",
                reason: "deliberate failure".into(),
            })
        })
        .unwrap_err();
        assert!(matches!(err, ImageError::Encoding { .. }));
        assert_eq!(std::fs::read(&path).unwrap(), b"old");
        assert_eq!(dir_entries(dir.path()), vec!["b.txt".to_owned()]);
    }

    #[test]
    fn failure_on_new_path_creates_nothing() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("c.txt");
        let result = write_atomic(&path, |_| {
            Err(ImageError::Encoding {
                format: "test",
                reason: "deliberate failure".into(),
            })
        });
        assert!(result.is_err());
        assert!(dir_entries(dir.path()).is_empty());
    }

    #[test]
    fn stale_temporaries_of_dead_processes_are_swept() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("e.exr");
        // PID 4194304 is above Linux's pid_max limit (2²²), so it never runs.
        let dead = dir.path().join(".e.exr.4194304.0.tmp");
        let own = dir
            .path()
            .join(format!(".e.exr.{}.999.tmp", std::process::id()));
        let other = dir.path().join(".f.exr.4194304.0.tmp");
        for p in [&dead, &own, &other] {
            std::fs::write(p, b"stale").unwrap();
        }
        write_atomic(&path, |w| Ok(w.write_all(b"new")?)).unwrap();
        if Path::new("/proc/self").exists() {
            assert!(!dead.exists(), "the dead process's temporary is swept");
        }
        assert!(
            own.exists() && other.exists(),
            "{:?}",
            dir_entries(dir.path())
        );
    }

    #[test]
    fn pending_temporaries_are_removed_on_request() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("g.txt");
        let result = write_atomic(&path, |w| {
            w.write_all(b"half")?;
            w.flush()?;
            // A signal handler running now removes the file being written.
            // (Only this test's files: other tests write in parallel.)
            assert_eq!(remove_pending_where(|p| p.starts_with(dir.path())), 1);
            Ok(())
        });
        assert!(result.is_err(), "the rename of a removed temporary fails");
        assert!(dir_entries(dir.path()).is_empty());
    }

    #[test]
    fn writability_is_checked_without_leaving_anything() {
        let dir = tempfile::tempdir().unwrap();
        check_writable(dir.path().join("h.exr")).unwrap();
        assert!(dir_entries(dir.path()).is_empty());
        assert!(check_writable(dir.path()).is_err());
        assert!(check_writable(dir.path().join("no/such/h.exr")).is_err());
    }

    #[test]
    fn missing_directory_is_an_error() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("no/such/dir/d.txt");
        assert!(matches!(
            write_atomic(&path, |_| Ok(())),
            Err(ImageError::Io(_))
        ));
    }
}
