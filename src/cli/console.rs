//! What a command says on stderr: warnings, `--verbose` details and their
//! timings, spinners and progress bars (on a terminal only, never in
//! pipes), all at the level `--quiet`/`--verbose` chose.

use std::io::{self, IsTerminal, Write};
use std::sync::OnceLock;
use std::sync::atomic::{AtomicU8, Ordering};

use clap::Args;

/// How much a command says on stderr (and, for commands that write files,
/// whether it sums them up on stdout).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Level {
    /// `--quiet`: results and errors only.
    Quiet,
    /// The default: results, summaries, warnings, progress on a terminal.
    Normal,
    /// `--verbose`: also every file read and written and each step's time.
    Verbose,
}

static LEVEL: AtomicU8 = AtomicU8::new(1);
static PROGRAM: OnceLock<&'static str> = OnceLock::new();

/// `--quiet` and `--verbose`, the same in every binary (global: they may
/// come before or after the subcommand).
#[derive(Debug, Clone, Copy, Args)]
pub struct VerbosityArgs {
    /// Print results and errors only: no progress, no warnings, no summary of the files written.
    #[arg(short, long, global = true, conflicts_with = "verbose")]
    pub quiet: bool,
    /// Also print on stderr what is read and written and how long each step takes.
    #[arg(short, long, global = true)]
    pub verbose: bool,
}

impl VerbosityArgs {
    /// Sets the process-wide level.
    pub fn apply(&self) {
        set_level(match (self.quiet, self.verbose) {
            (true, _) => Level::Quiet,
            (_, true) => Level::Verbose,
            _ => Level::Normal,
        });
    }
}

/// Names the program in messages (`spider-gait: warning: …`).
pub fn set_program(program: &'static str) {
    let _ = PROGRAM.set(program);
}

/// The program's name for messages.
pub fn program() -> &'static str {
    PROGRAM.get().copied().unwrap_or("spider-kit")
}

/// Sets the level for this process.
pub fn set_level(level: Level) {
    LEVEL.store(level as u8, Ordering::Relaxed);
}

/// The current level.
pub fn level() -> Level {
    match LEVEL.load(Ordering::Relaxed) {
        0 => Level::Quiet,
        1 => Level::Normal,
        _ => Level::Verbose,
    }
}

/// One line on stderr (line breaks in `message` become spaces).
fn line(text: &str) {
    let _ = writeln!(io::stderr(), "{}", text.replace(['\n', '\r'], " "));
}

/// An error on stderr (`PROGRAM: error: …`), whatever the level.
pub fn error(message: &str) {
    line(&format!("{}: error: {message}", program()));
}

/// A warning on stderr (`PROGRAM: warning: …`), unless `--quiet`.
pub fn warn(message: &str) {
    if level() > Level::Quiet {
        line(&format!("{}: warning: {message}", program()));
    }
}

/// A note on stderr (`PROGRAM: …`), unless `--quiet`: a fact about the
/// run (such as how long it took) that would make stdout differ from run
/// to run.
pub fn note(message: &str) {
    if level() > Level::Quiet {
        line(&format!("{}: {message}", program()));
    }
}

/// A detail on stderr (`PROGRAM: …`), only with `--verbose`.
pub fn info(message: &str) {
    if level() == Level::Verbose {
        let _ = writeln!(io::stderr(), "{}: {message}", program());
    }
}

/// Runs `step`, and with `--verbose` says what it was and how long it took.
pub fn timed<T>(what: &str, step: impl FnOnce() -> T) -> T {
    let start = std::time::Instant::now();
    let out = step();
    info(&format!(
        "{what}: {:.1} ms",
        start.elapsed().as_secs_f64() * 1000.0
    ));
    out
}

/// A spinner with a message for multi-step work, drawn only when stderr is
/// a terminal.
pub fn spinner() -> indicatif::ProgressBar {
    if io::stderr().is_terminal() && level() > Level::Quiet {
        let s =
            indicatif::ProgressBar::with_draw_target(None, indicatif::ProgressDrawTarget::stderr());
        s.enable_steady_tick(std::time::Duration::from_millis(100));
        s
    } else {
        indicatif::ProgressBar::hidden()
    }
}

/// A progress bar over `len` items called `what`, drawn only when stderr
/// is a terminal; never in pipes.
pub fn count_bar(len: u64, what: &str) -> indicatif::ProgressBar {
    if io::stderr().is_terminal() && level() > Level::Quiet {
        let bar = indicatif::ProgressBar::with_draw_target(
            Some(len),
            indicatif::ProgressDrawTarget::stderr(),
        );
        bar.set_style(
            indicatif::ProgressStyle::with_template(&format!(
                "{{bar:40}} {{pos}}/{{len}} {what} eta {{eta}}"
            ))
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        bar
    } else {
        indicatif::ProgressBar::hidden()
    }
}

/// A progress bar over input bytes, drawn only when stderr is a terminal and
/// the input is large; never in pipes.
pub fn progress_bar(len: Option<u64>) -> indicatif::ProgressBar {
    const LARGE_INPUT_BYTES: u64 = 4 << 20;
    match len {
        Some(n)
            if n >= LARGE_INPUT_BYTES && io::stderr().is_terminal() && level() > Level::Quiet =>
        {
            let bar = indicatif::ProgressBar::with_draw_target(
                Some(n),
                indicatif::ProgressDrawTarget::stderr(),
            );
            bar.set_style(
                indicatif::ProgressStyle::with_template(
                    "{bar:40} {bytes}/{total_bytes} {bytes_per_sec} eta {eta}",
                )
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
            );
            bar
        }
        _ => indicatif::ProgressBar::hidden(),
    }
}
