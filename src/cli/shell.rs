//! `completions SHELL` and `man`, the same in every binary (clap_complete,
//! clap_mangen).

use std::io::Write as _;
use std::path::PathBuf;

use clap::CommandFactory;

use super::{CliError, Exit, is_broken_pipe, write_error};

/// `completions SHELL`.
#[derive(Debug, clap::Args)]
pub struct CompletionsArgs {
    /// The shell to complete for.
    #[arg(value_enum)]
    shell: clap_complete::Shell,
}

/// `man`.
#[derive(Debug, clap::Args)]
pub struct ManArgs {
    /// Write PROGRAM.1 and a PROGRAM-SUBCOMMAND.1 page per subcommand into DIR
    /// (instead of printing PROGRAM.1).
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
}

fn to_stdout(bytes: &[u8]) -> Result<Exit, CliError> {
    let mut out = std::io::stdout().lock();
    match out.write_all(bytes).and_then(|_| out.flush()) {
        Ok(()) => Ok(Exit::Success),
        Err(e) if is_broken_pipe(&e) => Ok(Exit::Success),
        Err(e) => Err(write_error("stdout", e)),
    }
}

/// Prints the completion script of `T`'s command for a shell.
pub fn completions<T: CommandFactory>(a: &CompletionsArgs) -> Result<Exit, CliError> {
    let mut command = T::command();
    let name = command.get_name().to_string();
    let mut script = Vec::new();
    clap_complete::generate(a.shell, &mut command, name, &mut script);
    to_stdout(&script)
}

/// Prints `T`'s man page, or writes it and one per subcommand into a folder.
pub fn man<T: CommandFactory>(a: &ManArgs) -> Result<Exit, CliError> {
    let mut command = T::command();
    command.build();
    let page = |c: &clap::Command| -> Result<Vec<u8>, CliError> {
        let mut buf = Vec::new();
        clap_mangen::Man::new(c.clone())
            .render(&mut buf)
            .map_err(|e| write_error("the man page", e))?;
        Ok(buf)
    };
    let Some(dir) = &a.out else {
        return to_stdout(&page(&command)?);
    };
    std::fs::create_dir_all(dir)
        .map_err(|e| CliError::usage(format!("cannot create '{}': {e}", dir.display())))?;
    let name = command.get_name().to_string();
    let mut pages = vec![(format!("{name}.1"), page(&command)?)];
    for sub in command.get_subcommands().filter(|s| s.get_name() != "help") {
        let full = format!("{name}-{}", sub.get_name());
        let sub = sub.clone().name(full.clone());
        pages.push((format!("{full}.1"), page(&sub)?));
    }
    for (file, bytes) in &pages {
        let path = dir.join(file);
        crate::export::write::write_atomic(&path, bytes)
            .map_err(|e| CliError::usage(format!("cannot write '{}': {e}", path.display())))?;
        super::info(&format!("wrote {}", path.display()));
    }
    super::print_summary(&format!(
        "wrote {} man pages into {}/ ({name}.1 and one per subcommand)\n",
        pages.len(),
        dir.display()
    ))?;
    Ok(Exit::Success)
}
