//! `heliodon view SCENE.toml`: start the interactive heliodon's server, print its URL,
//! serve until Ctrl-C (the process's handler in main.rs stops it).

use std::net::IpAddr;
use std::path::PathBuf;

use clap::Args;
use heliodon_view::{Error, Server, ServerOptions};

use crate::report::{input_error, warn};

/// `heliodon view`
#[derive(Debug, Args)]
pub struct ViewArgs {
    /// Scene file (TOML); the page may read panoramas and save files only in its folder.
    pub scene: PathBuf,
    /// Port to listen on; 0 picks any free port.
    #[arg(long, default_value_t = 8765)]
    pub port: u16,
    /// Open the page in the default browser (xdg-open / open).
    #[arg(long)]
    pub open: bool,
    /// Listen on this address instead of 127.0.0.1 (other machines can then reach it; the
    /// token still guards it).
    #[arg(long, value_name = "ADDR")]
    pub bind: Option<IpAddr>,
    /// Samples per pixel after which a view stops refining.
    #[arg(long, default_value_t = 1024)]
    pub max_spp: u32,
}

pub fn run(args: &ViewArgs) -> anyhow::Result<()> {
    let options = ServerOptions {
        scene: args.scene.clone(),
        port: args.port,
        bind: args.bind,
        max_spp: args.max_spp,
    };
    let server = Server::bind(&options).map_err(view_error)?;
    // The first line of stdout, for people and scripts.
    println!("{}", server.url());
    if server.is_exposed() {
        warn(&format!(
            "listening on {} — reachable from other machines; anyone with the URL's token can use it and write files in the scene's folder",
            server.local_addr()
        ));
    }
    if args.open {
        let opener = if cfg!(target_os = "macos") {
            "open"
        } else {
            "xdg-open"
        };
        if let Err(e) = std::process::Command::new(opener).arg(server.url()).spawn() {
            warn(&format!("--open: {opener}: {e}"));
        }
    }
    eprintln!(
        "heliodon view: serving {}; Ctrl-C stops it",
        args.scene.display()
    );
    server.run().map_err(view_error)
}

fn view_error(e: Error) -> anyhow::Error {
    match e {
        Error::Input(m) => input_error(m),
        Error::Failed(m) => anyhow::anyhow!(m),
    }
}
