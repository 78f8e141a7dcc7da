//! `shapematch`: the command-line program of shape-corr.
//!
//! Exit codes: 0 on success, 1 on bad input (a one-line message on stderr),
//! 2 on usage errors (clap's own message).

mod cli;
mod render;

use clap::Parser;
use std::process::ExitCode;

fn main() -> ExitCode {
    let args = cli::Cli::parse();
    match cli::run(args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(error) => {
            // One line: the chain of causes joined, no backtrace.
            let message: Vec<String> = error.chain().map(ToString::to_string).collect();
            eprintln!("shapematch: error: {}", message.join(": "));
            ExitCode::from(1)
        }
    }
}
