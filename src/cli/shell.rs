//! `completions SHELL` and `man`, the same in every binary (clap_complete,
//! clap_mangen): one definition, flattened into each binary's subcommands.

use std::path::PathBuf;

use clap::CommandFactory;

use super::exit::{CliError, Exit};
use super::output::{print_bytes, print_summary};
use crate::io::write_atomic;

/// The subcommands every binary has.
#[derive(Debug, clap::Subcommand)]
pub enum ShellCommand {
    /// Print a shell completion script (bash, zsh, fish, powershell, elvish).
    Completions(CompletionsArgs),
    /// Print the man page, or write one per subcommand into a folder.
    Man(ManArgs),
}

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

/// `command` with the examples of `completions` and `man` in the binary's
/// own name.
pub fn with_examples(command: clap::Command) -> clap::Command {
    let p = command.get_name().to_string();
    command
        .mut_subcommand("completions", |c| {
            c.after_help(format!(
                "Examples:\n  {p} completions bash > ~/.local/share/bash-completion/completions/{p}\n  {p} completions zsh > ~/.zfunc/_{p}\n  {p} completions fish > ~/.config/fish/completions/{p}.fish"
            ))
        })
        .mut_subcommand("man", |c| {
            c.after_help(format!(
                "Examples:\n  {p} man | man -l -\n  {p} man --out ~/.local/share/man/man1"
            ))
        })
}

/// Runs `completions` or `man` for the binary whose arguments are `T`.
pub fn run<T: CommandFactory>(c: &ShellCommand) -> Result<Exit, CliError> {
    match c {
        ShellCommand::Completions(a) => completions::<T>(a),
        ShellCommand::Man(a) => man::<T>(a),
    }
}

/// Prints the completion script of `T`'s command for a shell.
fn completions<T: CommandFactory>(a: &CompletionsArgs) -> Result<Exit, CliError> {
    let mut command = super::command::<T>();
    let name = command.get_name().to_string();
    let mut script = Vec::new();
    clap_complete::generate(a.shell, &mut command, name, &mut script);
    print_bytes(&script)?;
    Ok(Exit::Success)
}

/// Prints `T`'s man page, or writes it and one per subcommand into a folder.
fn man<T: CommandFactory>(a: &ManArgs) -> Result<Exit, CliError> {
    let mut command = super::command::<T>();
    command.build();
    let page = |c: &clap::Command| -> Result<Vec<u8>, CliError> {
        let mut buf = Vec::new();
        clap_mangen::Man::new(c.clone())
            .render(&mut buf)
            .map_err(|e| super::write_error("the man page", e))?;
        Ok(buf)
    };
    let Some(dir) = &a.out else {
        print_bytes(&page(&command)?)?;
        return Ok(Exit::Success);
    };
    std::fs::create_dir_all(dir)
        .map_err(|e| CliError::output(format!("cannot create '{}': {e}", dir.display())))?;
    let name = command.get_name().to_string();
    let mut pages = vec![(format!("{name}.1"), page(&command)?)];
    for sub in command.get_subcommands().filter(|s| s.get_name() != "help") {
        let full = format!("{name}-{}", sub.get_name());
        let sub = sub.clone().name(full.clone());
        pages.push((format!("{full}.1"), page(&sub)?));
    }
    for (file, bytes) in &pages {
        let path = dir.join(file);
        write_atomic(&path, bytes)
            .map_err(|e| CliError::output(format!("cannot write '{}': {e}", path.display())))?;
        super::info(&format!("wrote {}", path.display()));
    }
    print_summary(&format!(
        "wrote {} man pages into {}/ ({name}.1 and one per subcommand)\n",
        pages.len(),
        dir.display()
    ))?;
    Ok(Exit::Success)
}
