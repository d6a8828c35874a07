//! `spider-run`: the reference controller, replaying a sensor trace or walking a simulated world. See `spider-run --help`.

use std::process::ExitCode;

use spider_kit::cli::{self, run};

fn main() -> ExitCode {
    let args: run::Cli = cli::parse("spider-run");
    cli::finish("spider-run", run::run(&args))
}
