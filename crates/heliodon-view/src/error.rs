//! The viewer's error: bad input (a request, a control value, a scene) or a failure.

/// What went wrong.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// Bad input, one line naming the problem (the CLI exits with status 2).
    #[error("{0}")]
    Input(String),
    /// A failure while working: a socket that could not be bound, a file not written.
    #[error("{0}")]
    Failed(String),
}

impl From<heliodon::Error> for Error {
    fn from(e: heliodon::Error) -> Self {
        match e {
            heliodon::Error::Input(m) => Error::Input(m),
            heliodon::Error::Failed(m) => Error::Failed(m),
        }
    }
}

/// The viewer's result.
pub type Result<T> = std::result::Result<T, Error>;

/// An [`Error::Input`] from anything printable.
pub(crate) fn bad(message: impl std::fmt::Display) -> Error {
    Error::Input(message.to_string())
}
