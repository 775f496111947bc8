//! Reporting: JSON and text output, input errors, progress bars.

use std::fmt;

use indicatif::{ProgressBar, ProgressStyle};

/// An error caused by the user's input (exit status 2), as opposed to a failure while working.
#[derive(Debug)]
pub struct InputError(pub String);

impl fmt::Display for InputError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for InputError {}

/// Wraps any library error caused by user input as an [`InputError`].
pub fn input_error(err: impl fmt::Display) -> anyhow::Error {
    anyhow::Error::new(InputError(err.to_string()))
}

/// Prints a JSON value on stdout, pretty-printed. A closed pipe (`| head`) is not an error.
pub fn print_json(value: &serde_json::Value) -> anyhow::Result<()> {
    use std::io::Write;
    let text = serde_json::to_string_pretty(value)?;
    match writeln!(std::io::stdout().lock(), "{text}") {
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(()),
        other => Ok(other?),
    }
}

/// A progress bar on stderr with an ETA; hidden when stderr is not a terminal.
pub fn progress_bar(len: u64, what: &str) -> ProgressBar {
    let bar = ProgressBar::new(len);
    bar.set_style(
        ProgressStyle::with_template("{msg:>12} [{bar:40}] {pos}/{len} ({eta} left)")
            .expect("static progress template is valid")
            .progress_chars("=> "),
    );
    bar.set_message(what.to_string());
    bar
}

/// A library error as the CLI's: bad input exits with status 2, anything else with 1.
pub fn facade(err: heliodon::Error) -> anyhow::Error {
    match err {
        heliodon::Error::Input(message) => input_error(message),
        heliodon::Error::Failed(message) => anyhow::anyhow!(message),
    }
}

/// A warning on stderr, one line.
pub fn warn(message: &str) {
    eprintln!("heliodon: warning: {message}");
}
