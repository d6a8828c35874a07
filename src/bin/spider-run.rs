//! `spider-run`: the reference controller, replaying a sensor trace or walking a simulated world. See `spider-run --help`.

use std::process::ExitCode;

use spider_kit::cli;

fn main() -> ExitCode {
    cli::main("spider-run", cli::run::run)
}
