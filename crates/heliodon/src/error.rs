//! The facade's one error type: bad input (the caller's to fix) or a failure while working.

use std::fmt;
use std::path::Path;

/// What went wrong.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// Bad input: a value out of range, a malformed time, an invalid scene. The message is
    /// one line naming the key or flag and the problem (the CLI exits with status 2).
    #[error("{0}")]
    Input(String),
    /// A failure while working: a file that could not be written, an encoder error.
    #[error("{0}")]
    Failed(String),
}

/// The facade's result.
pub type Result<T> = std::result::Result<T, Error>;

/// An [`Error::Input`] from anything printable.
pub(crate) fn input(message: impl fmt::Display) -> Error {
    Error::Input(message.to_string())
}

/// An [`Error::Failed`] naming the file.
pub(crate) fn failed(path: &Path, message: impl fmt::Display) -> Error {
    Error::Failed(format!("{}: {message}", path.display()))
}
