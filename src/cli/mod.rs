//! The command-line layer: clap argument structs, their conversion into
//! validated settings, printing, and exit statuses. The only module that
//! uses clap; the binaries in `src/bin/` are one-line doors into it.
//!
//! Exit statuses (the same in every binary, documented in README):
//!
//! | status | meaning |
//! |---|---|
//! | 0 | success |
//! | 1 | a target is unreachable, some batch rows failed, FK angles are outside the limits, a gait fails its check, a table is invalid |
//! | 2 | bad usage or bad input file (robot file, CSV header, I/O) |

pub mod calibrate;
pub mod gait;
pub mod ik;
pub mod run;
pub mod shell;

use std::fs::File;
use std::io::{self, BufReader, BufWriter, IsTerminal, Read, Write};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::{Args, ValueEnum};

use crate::robot::{self, Knee, LegId, Robot, RobotError};
use crate::units::AngleUnit;

/// The default robot file, relative to the working directory.
pub const DEFAULT_ROBOT: &str = "robots/spider.yaml";

/// Exit status of a command.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Exit {
    /// 0: everything succeeded.
    Success = 0,
    /// 1: a target was unreachable or some rows failed.
    Failure = 1,
    /// 2: bad usage or a bad input file.
    Usage = 2,
}

impl From<Exit> for ExitCode {
    fn from(e: Exit) -> Self {
        ExitCode::from(e as u8)
    }
}

/// An error that ends a command: one line for stderr and an exit status.
#[derive(Debug)]
pub struct CliError {
    /// The message (one line).
    pub message: String,
    /// The status to exit with.
    pub exit: Exit,
}

impl CliError {
    /// A usage or input error (status 2).
    pub fn usage(message: impl Into<String>) -> Self {
        CliError {
            message: message.into(),
            exit: Exit::Usage,
        }
    }
    /// A failure such as an unreachable target (status 1).
    pub fn failure(message: impl Into<String>) -> Self {
        CliError {
            message: message.into(),
            exit: Exit::Failure,
        }
    }
}

impl From<RobotError> for CliError {
    fn from(e: RobotError) -> Self {
        CliError::usage(e.to_string())
    }
}

/// Prints the error (if any) as one line on stderr and turns the outcome
/// into the process exit status. A closed stdout (broken pipe, e.g. piping
/// into `head`) ends quietly with status 0.
pub fn finish(program: &str, outcome: Result<Exit, CliError>) -> ExitCode {
    match outcome {
        Ok(exit) => exit.into(),
        Err(e) => {
            let line = e.message.replace(['\n', '\r'], " ");
            let _ = writeln!(io::stderr(), "{program}: error: {line}");
            e.exit.into()
        }
    }
}

/// Parses the command line. `--help` and `--version` print as usual; any
/// usage error is printed as one line and exits with status 2. `NO_COLOR`
/// (set and not empty) turns colour off in help and errors, whatever the
/// terminal.
pub fn parse<T: clap::Parser>(program: &'static str) -> T {
    let _ = PROGRAM.set(program);
    let mut command = T::command();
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
            let _ = writeln!(
                io::stderr(),
                "{program}: error: {line} (see {program} --help)"
            );
            std::process::exit(Exit::Usage as i32);
        }
    }
}

/// True when `NO_COLOR` is set to a non-empty value (no-color.org).
pub fn no_color() -> bool {
    std::env::var_os("NO_COLOR").is_some_and(|v| !v.is_empty())
}

static PROGRAM: std::sync::OnceLock<&'static str> = std::sync::OnceLock::new();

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

static LEVEL: std::sync::atomic::AtomicU8 = std::sync::atomic::AtomicU8::new(1);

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

/// Sets the level for this process.
pub fn set_level(level: Level) {
    LEVEL.store(level as u8, std::sync::atomic::Ordering::Relaxed);
}

/// The current level.
pub fn level() -> Level {
    match LEVEL.load(std::sync::atomic::Ordering::Relaxed) {
        0 => Level::Quiet,
        1 => Level::Normal,
        _ => Level::Verbose,
    }
}

/// A warning on stderr (`PROGRAM: warning: …`), unless `--quiet`.
pub fn warn(message: &str) {
    if level() > Level::Quiet {
        let program = PROGRAM.get().copied().unwrap_or("spider-kit");
        let _ = writeln!(
            io::stderr(),
            "{program}: warning: {}",
            message.replace(['\n', '\r'], " ")
        );
    }
}

/// A detail on stderr (`PROGRAM: …`), only with `--verbose`.
pub fn info(message: &str) {
    if level() == Level::Verbose {
        let program = PROGRAM.get().copied().unwrap_or("spider-kit");
        let _ = writeln!(io::stderr(), "{program}: {message}");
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

/// Prints the summary of a command that writes files (stdout), unless
/// `--quiet`.
pub fn print_summary(text: &str) -> Result<(), CliError> {
    if level() == Level::Quiet {
        return Ok(());
    }
    print_stdout(text)
}

/// `--robot FILE`, shared by every subcommand.
#[derive(Debug, Clone, Args)]
pub struct RobotArgs {
    /// Robot description (YAML).
    #[arg(long, value_name = "FILE", default_value = DEFAULT_ROBOT, global = true)]
    pub robot: PathBuf,
}

impl RobotArgs {
    /// Loads and validates the robot file.
    pub fn load(&self) -> Result<Robot, CliError> {
        let robot = timed(
            &format!("read robot file '{}'", self.robot.display()),
            || robot::load(&self.robot),
        )?;
        Ok(robot)
    }
}

/// A leg on the command line: `1`..`4` or `FR`/`FL`/`BL`/`BR`.
pub fn parse_leg(s: &str) -> Result<LegId, String> {
    s.parse::<LegId>().map_err(|e| e.to_string())
}

/// `--knee up|down`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum KneeArg {
    /// Tibia folds down from the femur (knee above the femur-foot line when the foot is out in front).
    Up,
    /// Tibia folds up from the femur.
    Down,
}

impl From<KneeArg> for Knee {
    fn from(k: KneeArg) -> Self {
        match k {
            KneeArg::Up => Knee::Up,
            KneeArg::Down => Knee::Down,
        }
    }
}

/// `--units deg|rad`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum, Default)]
pub enum UnitsArg {
    /// Degrees.
    #[default]
    Deg,
    /// Radians.
    Rad,
}

impl From<UnitsArg> for AngleUnit {
    fn from(u: UnitsArg) -> Self {
        match u {
            UnitsArg::Deg => AngleUnit::Degrees,
            UnitsArg::Rad => AngleUnit::Radians,
        }
    }
}

/// `--format text|csv|json`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum FormatArg {
    /// Human-readable text.
    Text,
    /// CSV with a header.
    Csv,
    /// JSON (JSON lines for batches).
    Json,
}

/// Opens `--input`: a file, or `-` for stdin. Returns the reader and the
/// file's length (for progress), if known.
pub fn open_input(path: &Path) -> Result<(Box<dyn Read + Send>, Option<u64>), CliError> {
    if path.as_os_str() == "-" {
        return Ok((Box::new(io::stdin()), None));
    }
    let file = File::open(path)
        .map_err(|e| CliError::usage(format!("cannot open input '{}': {e}", path.display())))?;
    let len = file.metadata().ok().map(|m| m.len());
    Ok((Box::new(BufReader::with_capacity(1 << 16, file)), len))
}

/// Where output goes: stdout, or a file written beside its target and
/// renamed into place only when the command succeeds (no half-written file;
/// not fsync'ed, unlike exported tables).
pub enum Output {
    /// Standard output.
    Stdout(io::Stdout),
    /// A temporary file next to `target`.
    File {
        /// Buffered temporary file.
        writer: BufWriter<tempfile::NamedTempFile>,
        /// Final path.
        target: PathBuf,
    },
}

impl Output {
    /// Opens stdout (`None` or `-`) or a temporary file beside `path`.
    pub fn open(path: Option<&Path>) -> Result<Output, CliError> {
        match path {
            None => Ok(Output::Stdout(io::stdout())),
            Some(p) if p.as_os_str() == "-" => Ok(Output::Stdout(io::stdout())),
            Some(p) => {
                let dir = match p.parent() {
                    Some(d) if !d.as_os_str().is_empty() => d,
                    _ => Path::new("."),
                };
                let tmp = tempfile::Builder::new()
                    .prefix(".spider-kit-")
                    .suffix(".tmp")
                    .tempfile_in(dir)
                    .map_err(|e| {
                        CliError::usage(format!("cannot write output '{}': {e}", p.display()))
                    })?;
                Ok(Output::File {
                    writer: BufWriter::with_capacity(1 << 16, tmp),
                    target: p.to_path_buf(),
                })
            }
        }
    }

    /// Flushes and, for a file, renames it into place.
    pub fn commit(self) -> Result<(), CliError> {
        match self {
            Output::Stdout(mut s) => s.flush().map_err(|e| write_error("stdout", e)),
            Output::File { writer, target } => {
                let name = target.display().to_string();
                let tmp = writer
                    .into_inner()
                    .map_err(|e| write_error(&name, e.into_error()))?;
                crate::export::write::readable_by_all(tmp.as_file())
                    .map_err(|e| write_error(&name, e))?;
                // Renamed into place only when complete, so an interrupted
                // run never leaves a partial file under the target name. Not
                // fsync'ed: batch outputs can be large and are easy to
                // remake (exported tables, which go onto robots, are).
                tmp.persist(&target)
                    .map_err(|e| write_error(&name, e.error))?;
                Ok(())
            }
        }
    }
}

impl Write for Output {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        match self {
            Output::Stdout(s) => s.write(buf),
            Output::File { writer, .. } => writer.write(buf),
        }
    }
    fn write_all(&mut self, buf: &[u8]) -> io::Result<()> {
        match self {
            Output::Stdout(s) => s.write_all(buf),
            Output::File { writer, .. } => writer.write_all(buf),
        }
    }
    fn flush(&mut self) -> io::Result<()> {
        match self {
            Output::Stdout(s) => s.flush(),
            Output::File { writer, .. } => writer.flush(),
        }
    }
}

/// `v` rounded to `decimals` places, with a rounded-away negative zero made
/// positive, so text output never shows `-0.000000`.
pub fn tidy(v: f64, decimals: i32) -> f64 {
    let scale = 10f64.powi(decimals);
    let r = (v * scale).round() / scale;
    if r == 0.0 { 0.0 } else { r }
}

/// Writes `text` to stdout. A closed pipe (e.g. into `head`) is not an
/// error.
pub fn print_stdout(text: &str) -> Result<(), CliError> {
    let mut out = io::stdout().lock();
    match out.write_all(text.as_bytes()).and_then(|_| out.flush()) {
        Ok(()) => Ok(()),
        Err(e) if is_broken_pipe(&e) => Ok(()),
        Err(e) => Err(write_error("stdout", e)),
    }
}

/// An error writing `what`.
pub fn write_error(what: &str, e: io::Error) -> CliError {
    CliError::usage(format!("cannot write {what}: {e}"))
}

/// True when the error is a closed pipe on stdout.
pub fn is_broken_pipe(e: &io::Error) -> bool {
    e.kind() == io::ErrorKind::BrokenPipe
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
