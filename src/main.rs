//! The `plunge` binary: a thin wrapper around [`plunge::cli`].

use clap::Parser;

fn main() -> std::process::ExitCode {
    plunge::cli::main_with(plunge::cli::Cli::parse())
}
