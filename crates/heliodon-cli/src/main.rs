//! `heliodon`: the command-line face of the heliodon libraries. It parses, calls the
//! libraries, and reports; every computation lives in a library crate.

mod cli;
mod cmd;
mod report;

use std::process::ExitCode;

use clap::Parser;

fn main() -> ExitCode {
    let args = cli::Cli::parse();
    // SIGINT / SIGTERM: remove the temporary files of writes in flight, then stop as a shell
    // expects of an interrupted command (128 + SIGINT).
    if let Err(err) = ctrlc::set_handler(|| {
        heliodon_image::write_atomic::remove_pending_temp_files();
        std::process::exit(130);
    }) {
        eprintln!("heliodon: warning: no signal handler ({err}); an interrupted write may leave a temporary file");
    }
    heliodon_sky::atmosphere::set_cache_dir(cache_dir());
    let result = set_memory_budget(args.max_memory_mib).and_then(|()| cmd::run(args));
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(err) => {
            eprintln!("heliodon: {err:#}");
            if is_bad_input(&err) {
                // Bad input (out-of-range values, malformed times, special or over-large
                // files, jobs over the memory budget): the same exit status as clap's own
                // usage errors.
                ExitCode::from(2)
            } else {
                ExitCode::from(1)
            }
        }
    }
}

/// Whether an error is the input's fault (exit 2), wherever in the chain the cause sits.
fn is_bad_input(err: &anyhow::Error) -> bool {
    use heliodon_image::ImageError;
    err.chain().any(|cause| {
        cause.is::<report::InputError>()
            || cause.is::<heliodon_fs::MemoryError>()
            || cause
                .downcast_ref::<heliodon_fs::FsError>()
                .is_some_and(|e| e.is_bad_input())
            || cause.downcast_ref::<ImageError>().is_some_and(|e| match e {
                ImageError::File(f) => f.is_bad_input(),
                ImageError::ExtensionMismatch { .. } | ImageError::UnknownFormat { .. } => true,
                _ => false,
            })
    })
}

/// Sets the process-wide memory budget from `--max-memory-mib`, else
/// `$HELIODON_MAX_MEMORY_MIB`, else the default (docs/reliability.md).
fn set_memory_budget(flag: Option<u64>) -> anyhow::Result<()> {
    use heliodon_fs::memory::{set_budget_mib, BUDGET_ENV};
    let (mib, source) = match (flag, std::env::var(BUDGET_ENV)) {
        (Some(mib), _) => (mib, "--max-memory-mib".to_string()),
        (None, Ok(text)) => (
            text.trim().parse::<u64>().map_err(|_| {
                report::input_error(format!(
                    "{BUDGET_ENV}={text:?} is not a whole number of MiB"
                ))
            })?,
            BUDGET_ENV.to_string(),
        ),
        (None, Err(_)) => return Ok(()),
    };
    if mib == 0 || mib > (1 << 40) {
        return Err(report::input_error(format!(
            "{source} {mib} is outside [1, 2⁴⁰] MiB"
        )));
    }
    set_budget_mib(mib);
    Ok(())
}

/// Where precomputed tables (the atmosphere's) are kept between runs:
/// `$HELIODON_CACHE_DIR` (empty: no disk cache), else `$XDG_CACHE_HOME/heliodon`, else
/// `$HOME/.cache/heliodon`.
fn cache_dir() -> Option<std::path::PathBuf> {
    use std::path::PathBuf;
    match std::env::var_os("HELIODON_CACHE_DIR") {
        Some(dir) if dir.is_empty() => None,
        Some(dir) => Some(PathBuf::from(dir)),
        None => std::env::var_os("XDG_CACHE_HOME")
            .filter(|d| !d.is_empty())
            .map(PathBuf::from)
            .or_else(|| std::env::var_os("HOME").map(|h| PathBuf::from(h).join(".cache")))
            .map(|d| d.join("heliodon")),
    }
}
