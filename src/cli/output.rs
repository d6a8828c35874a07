//! Where results go: stdout (a closed pipe is not an error), or a file
//! written atomically beside its target.

use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};

use super::console::{Level, level};
use super::exit::{CliError, write_error};
use crate::io::{AtomicFile, Durability};

/// Where output goes: stdout, or a file written beside its target and
/// renamed into place only when the command succeeds (no half-written file;
/// not fsync'ed, unlike exported tables).
pub enum Output {
    /// Standard output.
    Stdout(io::Stdout),
    /// A temporary file next to its target.
    File(BufWriter<AtomicFile>),
}

impl Output {
    /// Opens stdout (`None` or `-`) or a temporary file beside `path`.
    pub fn open(path: Option<&Path>) -> Result<Output, CliError> {
        match path {
            None => Ok(Output::Stdout(io::stdout())),
            Some(p) if p.as_os_str() == "-" => Ok(Output::Stdout(io::stdout())),
            Some(p) => {
                let file = AtomicFile::create(p)
                    .map_err(|e| write_error(&format!("output '{}'", p.display()), e))?;
                Ok(Output::File(BufWriter::with_capacity(1 << 16, file)))
            }
        }
    }

    /// What this output is called in messages.
    pub fn name(&self) -> String {
        match self {
            Output::Stdout(_) => "stdout".to_string(),
            Output::File(w) => w.get_ref().target().display().to_string(),
        }
    }

    /// Flushes and, for a file, renames it into place.
    pub fn commit(self) -> Result<(), CliError> {
        match self {
            Output::Stdout(mut s) => s.flush().map_err(|e| write_error("stdout", e)),
            Output::File(writer) => {
                let target: PathBuf = writer.get_ref().target().to_path_buf();
                let name = target.display().to_string();
                let file = writer
                    .into_inner()
                    .map_err(|e| write_error(&name, e.into_error()))?;
                // Renamed into place only when complete, so an interrupted
                // run never leaves a partial file under the target name. Not
                // fsync'ed: batch outputs can be large and are easy to
                // remake (exported tables, which go onto robots, are).
                file.commit(Durability::Unsynced)
                    .map_err(|e| write_error(&name, e))
            }
        }
    }
}

impl Write for Output {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        match self {
            Output::Stdout(s) => s.write(buf),
            Output::File(w) => w.write(buf),
        }
    }
    fn write_all(&mut self, buf: &[u8]) -> io::Result<()> {
        match self {
            Output::Stdout(s) => s.write_all(buf),
            Output::File(w) => w.write_all(buf),
        }
    }
    fn flush(&mut self) -> io::Result<()> {
        match self {
            Output::Stdout(s) => s.flush(),
            Output::File(w) => w.flush(),
        }
    }
}

/// True when the error is a closed pipe on stdout.
pub fn is_broken_pipe(e: &io::Error) -> bool {
    e.kind() == io::ErrorKind::BrokenPipe
}

/// Writes `bytes` to stdout. A closed pipe (e.g. into `head`) is not an
/// error.
pub fn print_bytes(bytes: &[u8]) -> Result<(), CliError> {
    let mut out = io::stdout().lock();
    match out.write_all(bytes).and_then(|_| out.flush()) {
        Ok(()) => Ok(()),
        Err(e) if is_broken_pipe(&e) => Ok(()),
        Err(e) => Err(write_error("stdout", e)),
    }
}

/// Writes `text` to stdout (see [`print_bytes`]).
pub fn print_stdout(text: &str) -> Result<(), CliError> {
    print_bytes(text.as_bytes())
}

/// Prints the summary of a command that writes files (stdout), unless
/// `--quiet`.
pub fn print_summary(text: &str) -> Result<(), CliError> {
    if level() == Level::Quiet {
        return Ok(());
    }
    print_stdout(text)
}
