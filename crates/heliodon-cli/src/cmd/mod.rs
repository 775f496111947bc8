//! One module per command; each parses its arguments into library calls and reports.

mod angles;
mod color;
mod envmap;
mod images;
mod merge;
mod render;
mod sky_compare;
mod sky_eval;
mod sky_model;
mod sky_render;
mod sun;
mod sun_path;
mod sun_times;
mod time;
mod tonemapping;
pub(crate) mod view;

use crate::cli::{Cli, ColorCommand, Command, EnvmapCommand, SkyCommand, SunCommand};

/// Runs the parsed command line.
pub fn run(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Command::Color(ColorCommand::Blackbody { kelvin, json }) => color::blackbody(kelvin, json),
        Command::Color(ColorCommand::Spectrum { file, json }) => color::spectrum(&file, json),
        Command::Sun(args) => match args.command {
            Some(SunCommand::Path(path)) => sun_path::run(&path),
            Some(SunCommand::Emitter(emitter)) => sun::emitter(&emitter),
            Some(SunCommand::Times(times)) => sun_times::run(&times),
            None => sun::position(&args.position),
        },
        Command::Sky(SkyCommand::Eval(args)) => sky_eval::run(&args),
        Command::Sky(SkyCommand::Render(args)) => sky_render::run(&args),
        Command::Sky(SkyCommand::Compare(args)) => sky_compare::run(&args),
        Command::Convert(args) => images::convert(&args),
        Command::Info(args) => images::info(&args),
        Command::Tonemap(args) => images::tonemap(&args),
        Command::Render(args) => render::run(&args),
        Command::Merge(args) => merge::run(&args),
        Command::Envmap(EnvmapCommand::Convert(args)) => envmap::convert_map(&args),
        Command::Envmap(EnvmapCommand::Sun(args)) => envmap::sun(&args),
        Command::View(args) => view::run(&args),
    }
}
