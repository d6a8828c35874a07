//! `spider-gait`: generate, check and inspect crawl gaits. See `spider-gait --help`.

use std::process::ExitCode;

use clap::Parser;
use spider_kit::cli::{self, gait};

fn main() -> ExitCode {
    let args = gait::Cli::parse();
    cli::finish("spider-gait", gait::run(&args))
}
