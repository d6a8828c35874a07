//! `spider-gait`: generate, check, export, plot and inspect crawl gaits. See `spider-gait --help`.

use std::process::ExitCode;

use spider_kit::cli;

fn main() -> ExitCode {
    cli::main("spider-gait", cli::gait::run)
}
