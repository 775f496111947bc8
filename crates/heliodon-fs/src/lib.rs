//! The bottom layer every heliodon crate reads files and sizes allocations through, so that
//! hostile input cannot hang, exhaust memory or crash a command (docs/reliability.md):
//!
//! - [`read`] and [`read_to_string`] read a file whole, but only a regular file (never a
//!   FIFO, device or directory, which may block forever or never end) and at most a given
//!   number of bytes; [`open_regular`] opens one for streaming decoders.
//! - [`memory`] holds one process-wide memory budget: a job estimates what it needs and asks
//!   [`memory::check`] before allocating, so an over-large request is a one-line error
//!   instead of an abort.
//!
//! Every error names the path or the figure and is meant to be shown as it is.

pub mod memory;

use std::fs::File;
use std::io::Read;
use std::path::{Path, PathBuf};

pub use memory::MemoryError;

/// One mebibyte, the unit limits are stated in.
pub const MIB: u64 = 1 << 20;

/// Largest text file (scene, spectrum or response CSV) read by default: 64 MiB, far more than
/// any real one (a 1 nm spectrum from 300 to 2500 nm is about 40 kB).
pub const MAX_TEXT_BYTES: u64 = 64 * MIB;

/// Why a file could not be read.
#[derive(Debug, thiserror::Error)]
pub enum FsError {
    /// Nothing at the path (or a dangling link).
    #[error("{}: no such file", .path.display())]
    NotFound {
        /// The path given.
        path: PathBuf,
    },
    /// Something other than a regular file: a directory, FIFO, socket or device.
    #[error("{}: is a {kind}, not a regular file", .path.display())]
    NotRegular {
        /// The path given.
        path: PathBuf,
        /// What it is instead ("directory", "FIFO", "character device", …).
        kind: &'static str,
    },
    /// Larger than the limit for its kind of file.
    #[error("{}: larger than the limit of {} for this kind of file", .path.display(), size_text(*.limit_bytes))]
    TooLarge {
        /// The path given.
        path: PathBuf,
        /// The limit, bytes.
        limit_bytes: u64,
    },
    /// A text file that is not UTF-8.
    #[error("{}: not UTF-8 text (byte {offset})", .path.display())]
    NotUtf8 {
        /// The path given.
        path: PathBuf,
        /// Offset of the first invalid byte.
        offset: usize,
    },
    /// The operating system refused (permissions, I/O error).
    #[error("{}: {source}", .path.display())]
    Io {
        /// The path given.
        path: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
}

impl FsError {
    /// Whether the error is the input's fault (a missing, special, too large or malformed
    /// file) rather than the system's (an I/O error on a good file): exit status 2.
    pub fn is_bad_input(&self) -> bool {
        match self {
            FsError::Io { source, .. } => source.kind() == std::io::ErrorKind::PermissionDenied,
            _ => true,
        }
    }

    /// The message without the path, for callers that name the path themselves
    /// ("shape[0].file: bunny.obj: is a FIFO, not a regular file").
    pub fn reason(&self) -> String {
        let text = self.to_string();
        let path = match self {
            FsError::NotFound { path }
            | FsError::NotRegular { path, .. }
            | FsError::TooLarge { path, .. }
            | FsError::NotUtf8 { path, .. }
            | FsError::Io { path, .. } => path,
        };
        let prefix = format!("{}: ", path.display());
        text.strip_prefix(&prefix)
            .map(str::to_owned)
            .unwrap_or(text)
    }
}

/// "9 bytes", "64 MiB", "1.5 MiB".
fn size_text(bytes: u64) -> String {
    if bytes < MIB {
        return format!("{bytes} bytes");
    }
    let m = bytes as f64 / MIB as f64;
    if m >= 10.0 || m.fract() == 0.0 {
        format!("{m:.0} MiB")
    } else {
        format!("{m:.1} MiB")
    }
}

/// What a non-regular file is, in words.
fn kind_of(file_type: std::fs::FileType) -> &'static str {
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if file_type.is_fifo() {
            return "FIFO";
        }
        if file_type.is_char_device() {
            return "character device";
        }
        if file_type.is_block_device() {
            return "block device";
        }
        if file_type.is_socket() {
            return "socket";
        }
    }
    if file_type.is_dir() {
        "directory"
    } else {
        "special file"
    }
}

/// Checks that `path` (following links) is a regular file, without opening it: opening a
/// FIFO blocks until a writer comes, so the check must come first.
pub fn check_regular(path: &Path) -> Result<std::fs::Metadata, FsError> {
    let metadata = std::fs::metadata(path).map_err(|source| match source.kind() {
        std::io::ErrorKind::NotFound => FsError::NotFound {
            path: path.to_path_buf(),
        },
        _ => FsError::Io {
            path: path.to_path_buf(),
            source,
        },
    })?;
    if !metadata.is_file() {
        return Err(FsError::NotRegular {
            path: path.to_path_buf(),
            kind: kind_of(metadata.file_type()),
        });
    }
    Ok(metadata)
}

/// Opens a regular file for reading; anything else is refused before it is opened.
pub fn open_regular(path: impl AsRef<Path>) -> Result<File, FsError> {
    let path = path.as_ref();
    check_regular(path)?;
    let io = |source| FsError::Io {
        path: path.to_path_buf(),
        source,
    };
    let file = File::open(path).map_err(io)?;
    // The path may have been swapped between the check and the open.
    let metadata = file.metadata().map_err(io)?;
    if !metadata.is_file() {
        return Err(FsError::NotRegular {
            path: path.to_path_buf(),
            kind: kind_of(metadata.file_type()),
        });
    }
    Ok(file)
}

/// Reads a regular file whole, refusing it when it holds more than `limit_bytes`.
pub fn read(path: impl AsRef<Path>, limit_bytes: u64) -> Result<Vec<u8>, FsError> {
    let path = path.as_ref();
    let file = open_regular(path)?;
    let too_large = || FsError::TooLarge {
        path: path.to_path_buf(),
        limit_bytes,
    };
    let declared = file.metadata().map(|m| m.len()).unwrap_or(0);
    if declared > limit_bytes {
        return Err(too_large());
    }
    // The file may grow while it is read: never take more than the limit plus one byte.
    let mut bytes = Vec::with_capacity(declared as usize);
    file.take(limit_bytes.saturating_add(1))
        .read_to_end(&mut bytes)
        .map_err(|source| FsError::Io {
            path: path.to_path_buf(),
            source,
        })?;
    if bytes.len() as u64 > limit_bytes {
        return Err(too_large());
    }
    Ok(bytes)
}

/// Reads a regular UTF-8 text file of at most `limit_bytes` (use [`MAX_TEXT_BYTES`] for scene
/// and table files).
pub fn read_to_string(path: impl AsRef<Path>, limit_bytes: u64) -> Result<String, FsError> {
    let path = path.as_ref();
    String::from_utf8(read(path, limit_bytes)?).map_err(|e| FsError::NotUtf8 {
        path: path.to_path_buf(),
        offset: e.utf8_error().valid_up_to(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_a_small_file_and_refuses_a_large_one() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("a.txt");
        std::fs::write(&path, "0123456789").unwrap();
        assert_eq!(read_to_string(&path, 10).unwrap(), "0123456789");
        let err = read(&path, 9).unwrap_err();
        assert!(
            matches!(err, FsError::TooLarge { limit_bytes: 9, .. }),
            "{err}"
        );
        assert!(err.to_string().contains("a.txt"), "{err}");
        assert_eq!(
            err.reason(),
            "larger than the limit of 9 bytes for this kind of file"
        );
    }

    #[test]
    fn refuses_directories_devices_and_missing_files() {
        let dir = tempfile::tempdir().unwrap();
        let err = read(dir.path(), MIB).unwrap_err();
        assert!(
            matches!(
                err,
                FsError::NotRegular {
                    kind: "directory",
                    ..
                }
            ),
            "{err}"
        );
        let err = read(dir.path().join("none"), MIB).unwrap_err();
        assert!(matches!(err, FsError::NotFound { .. }), "{err}");
        #[cfg(unix)]
        {
            // /dev/zero never ends; it must be refused before the first byte is read.
            let err = read("/dev/zero", MIB).unwrap_err();
            assert!(
                matches!(
                    err,
                    FsError::NotRegular {
                        kind: "character device",
                        ..
                    }
                ),
                "{err}"
            );
        }
        assert!(err.is_bad_input());
    }

    #[test]
    fn non_utf8_text_names_the_offset() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("b.csv");
        std::fs::write(&path, b"ab\xffc").unwrap();
        let err = read_to_string(&path, MIB).unwrap_err();
        assert!(matches!(err, FsError::NotUtf8 { offset: 2, .. }), "{err}");
    }
}
