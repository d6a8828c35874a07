//! `spider-ik`: leg IK, FK, reach and robot checks. See `spider-ik --help`.

use std::process::ExitCode;

use spider_kit::cli::{self, ik};

fn main() -> ExitCode {
    let args: ik::Cli = cli::parse("spider-ik");
    cli::finish("spider-ik", ik::run(&args))
}
