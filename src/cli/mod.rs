//! Subcommands of `shapematch`, one file each.

use clap::{Parser, Subcommand};

mod bench;
mod demo;
mod features;
mod match_cmd;
mod output;
mod profile;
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
    /// Run the Surface Correspondence Benchmark and compare with published methods.
    Bench(bench::BenchArgs),
    /// Match two generated poses of a figure and report the accuracy.
    Demo(demo::DemoArgs),
    /// Compute one mesh's eigenvalues, heat kernel signature and feature points.
    Features(features::FeaturesArgs),
    /// Match two meshes: sparse correspondences between feature points.
    Match(match_cmd::MatchArgs),
    /// Seconds per pipeline stage and peak memory on generated shapes of several sizes.
    Profile(profile::ProfileArgs),
    /// Render a source/target pair coloured by a p2p_12 map to a PNG picture.
    Render(render::RenderArgs),
}

/// Runs one parsed command line.
pub fn run(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Command::Bench(args) => bench::run(&args),
        Command::Demo(args) => demo::run(&args),
        Command::Features(args) => features::run(&args),
        Command::Match(args) => match_cmd::run(&args),
        Command::Profile(args) => profile::run(&args),
        Command::Render(args) => render::run(&args),
    }
}
