//! Subcommands of `shapematch`, one file each.

use clap::{Parser, Subcommand};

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
pub enum Command {}

/// Runs one parsed command line.
pub fn run(cli: Cli) -> anyhow::Result<()> {
    match cli.command {}
}
