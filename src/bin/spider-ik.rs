//! `spider-ik`: leg IK, FK, reach and robot checks. See `spider-ik --help`.

use std::process::ExitCode;

use clap::Parser;
use spider_kit::cli::{self, ik};

fn main() -> ExitCode {
    let args = ik::Cli::parse();
    cli::finish("spider-ik", ik::run(&args))
}
