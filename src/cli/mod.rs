//! Subcommands of `shapematch`, one file each.

use clap::{Parser, Subcommand};

mod render;

/// Non-rigid shape correspondence by tensor-based optimisation.
#[derive(Debug, Parser)]
#[command(name = "shapematch", version, about)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Render a source/target pair coloured by a p2p_12 map to a PNG picture.
    Render(render::RenderArgs),
}

/// Runs one parsed command line.
pub fn run(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Command::Render(args) => render::run(&args),
    }
}
