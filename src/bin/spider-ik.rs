//! `spider-ik`: leg IK, FK, reach and robot checks. See `spider-ik --help`.

use std::process::ExitCode;

use spider_kit::cli;

fn main() -> ExitCode {
    cli::main("spider-ik", cli::ik::run)
}
