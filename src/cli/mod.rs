//! The command-line layer of `spider-ik`, `spider-gait` and `spider-run`
//! (feature `cli`; not a stable API): clap argument structs, printing, and
//! exit statuses. The only module that uses clap and indicatif; the
//! binaries in `src/bin/` are one-line doors into it.
//!
//! - [`args`]: argument groups and parsers the binaries share;
//! - [`console`]: stderr (warnings, `--verbose`, progress) at the level
//!   `--quiet`/`--verbose` chose;
//! - [`output`]: stdout or an atomically written file;
//! - [`exit`]: exit statuses, derived from the library's error types;
//! - [`shell`]: `completions` and `man`, the same in every binary;
//! - [`ik`], [`gait`], [`tune`], [`run`], [`calibrate`]: the subcommands.
//!
//! Exit statuses (the same in every binary, documented in README and in
//! [`exit`]): 0 success; 1 the answer is no (unreachable target, failed
//! check, invalid table, collision, …); 2 bad usage or a bad input; 3 an
//! output could not be written or drawn.

pub mod args;
pub mod calibrate;
pub mod console;
pub mod exit;
pub mod gait;
pub mod ik;
pub mod output;
pub mod physics;
pub mod run;
pub mod shell;
pub mod tune;

use std::process::ExitCode;

pub use args::{FormatArg, KneeArg, RobotArgs, UnitsArg, parse_leg, parse_size};
pub use console::{VerbosityArgs, info, timed, warn};
pub use exit::{CliError, Exit, write_error};
pub use output::{Output, is_broken_pipe, print_stdout, print_summary};

/// Runs a binary: parses its command line as `T`, runs `run`, prints any
/// error as one line on stderr, and exits with the status.
pub fn main<T: clap::Parser>(
    program: &'static str,
    run: impl FnOnce(&T) -> Result<Exit, CliError>,
) -> ExitCode {
    let args: T = parse(program);
    clean_up_on_signals();
    match run(&args) {
        Ok(exit) => exit.into(),
        Err(e) => {
            console::error(&e.message);
            e.exit.into()
        }
    }
}

/// On Ctrl-C, SIGTERM or SIGHUP: remove the temporary files being written
/// (so an interrupted command leaves no `.spider-kit-*` behind and no
/// half-written output), then exit with 128 + the signal's number.
fn clean_up_on_signals() {
    #[cfg(unix)]
    {
        use signal_hook::consts::{SIGHUP, SIGINT, SIGTERM};
        if let Ok(mut signals) = signal_hook::iterator::Signals::new([SIGINT, SIGTERM, SIGHUP]) {
            std::thread::spawn(move || {
                if let Some(signal) = signals.forever().next() {
                    crate::io::atomic::remove_live_temps();
                    std::process::exit(128 + signal);
                }
            });
        }
    }
}

/// `T`'s command as the binary presents it (with the shared subcommands'
/// examples), for parsing, completions and man pages.
pub fn command<T: clap::CommandFactory>() -> clap::Command {
    shell::with_examples(T::command())
}

/// Parses the command line. `--help` and `--version` print as usual; any
/// usage error is printed as one line and exits with status 2. `NO_COLOR`
/// (set and not empty) turns colour off in help and errors, whatever the
/// terminal.
pub fn parse<T: clap::Parser>(program: &'static str) -> T {
    console::set_program(program);
    let mut command = command::<T>();
    if no_color() {
        command = command.color(clap::ColorChoice::Never);
    }
    let parsed = command
        .try_get_matches()
        .and_then(|mut m| T::from_arg_matches_mut(&mut m));
    match parsed {
        Ok(args) => args,
        Err(e) => {
            use clap::error::ErrorKind;
            if matches!(e.kind(), ErrorKind::DisplayHelp | ErrorKind::DisplayVersion)
                || e.kind() == ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand
            {
                e.exit();
            }
            let text = e.to_string();
            let line: Vec<&str> = text
                .lines()
                .take_while(|l| !l.starts_with("Usage:"))
                .map(str::trim)
                .filter(|l| !l.is_empty() && !l.starts_with("For more information"))
                .collect();
            let line = line.join(" ");
            let line = line.strip_prefix("error: ").unwrap_or(&line);
            console::error(&format!("{line} (see {program} --help)"));
            std::process::exit(Exit::Usage as i32);
        }
    }
}

/// True when `NO_COLOR` is set to a non-empty value (no-color.org).
pub fn no_color() -> bool {
    std::env::var_os("NO_COLOR").is_some_and(|v| !v.is_empty())
}
