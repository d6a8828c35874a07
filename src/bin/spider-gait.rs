//! `spider-gait`: generate, check and inspect crawl gaits. See `spider-gait --help`.

use std::process::ExitCode;

use spider_kit::cli::{self, gait};

fn main() -> ExitCode {
    let args: gait::Cli = cli::parse("spider-gait");
    cli::finish("spider-gait", gait::run(&args))
}
