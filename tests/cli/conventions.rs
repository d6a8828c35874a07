//! The conventions every binary shares: an example in every subcommand's
//! help, `--version`, `NO_COLOR`, `--quiet` and `--verbose`, completions and
//! man pages.

use clap::CommandFactory;

use crate::common::{exported_tables, spider_gait, spider_ik, spider_run, stderr, stdout};

fn commands() -> Vec<clap::Command> {
    vec![
        spider_kit::cli::ik::Cli::command(),
        spider_kit::cli::gait::Cli::command(),
        spider_kit::cli::run::Cli::command(),
    ]
}

fn binary(name: &str) -> assert_cmd::Command {
    match name {
        "spider-ik" => spider_ik(),
        "spider-gait" => spider_gait(),
        _ => spider_run(),
    }
}

#[test]
fn every_command_definition_is_consistent() {
    for c in commands() {
        c.debug_assert();
    }
}

#[test]
fn every_subcommand_help_shows_an_example() {
    for c in commands() {
        let name = c.get_name().to_string();
        for sub in c.get_subcommands() {
            let out = binary(&name)
                .args([sub.get_name(), "--help"])
                .output()
                .unwrap();
            assert_eq!(out.status.code(), Some(0));
            let help = stdout(&out);
            assert!(
                help.contains("Example"),
                "{name} {} --help has no example",
                sub.get_name()
            );
            // The example runs the same binary.
            let examples = &help[help.find("Example").unwrap()..];
            assert!(examples.contains(&name), "{name} {}", sub.get_name());
        }
    }
}

#[test]
fn version_is_the_package_version() {
    for name in ["spider-ik", "spider-gait", "spider-run"] {
        let out = binary(name).arg("--version").output().unwrap();
        assert_eq!(out.status.code(), Some(0));
        assert_eq!(
            stdout(&out).trim(),
            format!("{name} {}", env!("CARGO_PKG_VERSION"))
        );
    }
}

#[test]
fn no_color_turns_colour_off_even_when_forced() {
    for name in ["spider-ik", "spider-gait", "spider-run"] {
        // Forced colour: escape codes (so that the check below can fail).
        let forced = binary(name)
            .arg("--help")
            .env("CLICOLOR_FORCE", "1")
            .env_remove("NO_COLOR")
            .output()
            .unwrap();
        assert!(
            stdout(&forced).contains('\u{1b}'),
            "{name}: no colour when forced"
        );
        let plain = binary(name)
            .arg("--help")
            .env("CLICOLOR_FORCE", "1")
            .env("NO_COLOR", "1")
            .output()
            .unwrap();
        assert!(
            !stdout(&plain).contains('\u{1b}'),
            "{name}: colour despite NO_COLOR"
        );
        // Errors too.
        let err = binary(name)
            .arg("--no-such-flag")
            .env("CLICOLOR_FORCE", "1")
            .env("NO_COLOR", "1")
            .output()
            .unwrap();
        assert_eq!(err.status.code(), Some(2));
        assert!(!stderr(&err).contains('\u{1b}'));
    }
}

#[test]
fn quiet_and_verbose_behave_the_same_in_every_binary() {
    let dir = tempfile::tempdir().unwrap();
    let tables = exported_tables().to_str().unwrap().to_string();
    let out_dir = |n: &str| dir.path().join(n).to_str().unwrap().to_string();
    // One command per binary that writes files and one that warns.
    let writers: Vec<(&str, Vec<String>)> = vec![
        (
            "spider-ik",
            vec!["urdf".into(), "--output".into(), out_dir("r.urdf")],
        ),
        (
            "spider-gait",
            vec![
                "export".into(),
                "--format".into(),
                "bin".into(),
                "--no-plots".into(),
                "--no-transitions".into(),
                "--out".into(),
                out_dir("t"),
            ],
        ),
        (
            "spider-run",
            vec![
                "replay".into(),
                "--sensors".into(),
                "docs/examples/trace-obstacle.csv".into(),
                "--tables".into(),
                tables.clone(),
                "--out".into(),
                out_dir("r"),
            ],
        ),
    ];
    for (name, args) in &writers {
        let normal = binary(name).args(args).output().unwrap();
        assert_eq!(normal.status.code(), Some(0), "{name}: {}", stderr(&normal));
        assert!(!stdout(&normal).is_empty(), "{name}: no summary");
        // --quiet: the same files, nothing on stdout or stderr.
        for flag in ["-q", "--quiet"] {
            let quiet = binary(name).arg(flag).args(args).output().unwrap();
            assert_eq!(quiet.status.code(), Some(0));
            assert_eq!(stdout(&quiet), "", "{name} {flag}");
            assert_eq!(stderr(&quiet), "", "{name} {flag}");
        }
        // After the subcommand too (global flags).
        let mut after = args.clone();
        after.insert(1, "--quiet".into());
        let quiet = binary(name).args(&after).output().unwrap();
        assert_eq!(stdout(&quiet), "", "{name} {after:?}");
        // --verbose: the same stdout, details with times on stderr.
        let verbose = binary(name).arg("--verbose").args(args).output().unwrap();
        assert_eq!(verbose.status.code(), Some(0));
        assert_eq!(stdout(&verbose), stdout(&normal), "{name}");
        let err = stderr(&verbose);
        assert!(err.lines().count() >= 1, "{name}: nothing verbose");
        assert!(
            err.lines().all(|l| l.starts_with(&format!("{name}: "))),
            "{err}"
        );
        assert!(err.contains(" ms"), "{name}: {err}");
        // Both at once: a usage error.
        let both = binary(name).args(["-q", "-v"]).args(args).output().unwrap();
        assert_eq!(both.status.code(), Some(2), "{name}");
    }
    // A warning goes away with --quiet; the result and the status stay.
    let warns = spider_ik()
        .args(["fk", "--leg", "1", "0", "90", "0"])
        .output()
        .unwrap();
    assert_eq!(warns.status.code(), Some(1));
    assert!(stderr(&warns).contains("warning"));
    let quiet = spider_ik()
        .args(["-q", "fk", "--leg", "1", "0", "90", "0"])
        .output()
        .unwrap();
    assert_eq!(quiet.status.code(), Some(1));
    assert_eq!(stderr(&quiet), "");
    assert_eq!(stdout(&quiet), stdout(&warns));
}

#[test]
fn completions_and_man_pages_for_every_binary() {
    for c in commands() {
        let name = c.get_name().to_string();
        for shell in ["bash", "zsh", "fish", "powershell", "elvish"] {
            let out = binary(&name).args(["completions", shell]).output().unwrap();
            assert_eq!(out.status.code(), Some(0), "{name} {shell}");
            let script = stdout(&out);
            for sub in c.get_subcommands().filter(|s| s.get_name() != "help") {
                assert!(
                    script.contains(sub.get_name()),
                    "{name} {shell}: {}",
                    sub.get_name()
                );
            }
        }
        let out = binary(&name).arg("man").output().unwrap();
        assert_eq!(out.status.code(), Some(0));
        let page = stdout(&out);
        assert!(page.contains(&format!(".TH {name} 1")), "{name}");
        let dir = tempfile::tempdir().unwrap();
        let out = binary(&name)
            .args(["man", "--out"])
            .arg(dir.path())
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
        let mut files: Vec<String> = std::fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        files.sort();
        assert!(files.contains(&format!("{name}.1")));
        for sub in c.get_subcommands().filter(|s| s.get_name() != "help") {
            let file = format!("{name}-{}.1", sub.get_name());
            assert!(files.contains(&file), "{file}: {files:?}");
            let text = std::fs::read_to_string(dir.path().join(&file)).unwrap();
            assert!(
                text.contains(&format!(".TH {name}-{} 1", sub.get_name())),
                "{file}"
            );
        }
    }
}

#[test]
fn bad_shell_is_a_usage_error() {
    let out = spider_ik().args(["completions", "tcsh"]).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert_eq!(stderr(&out).lines().count(), 1);
}
