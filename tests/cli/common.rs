//! Helpers shared by the CLI tests.

use std::path::{Path, PathBuf};

use assert_cmd::Command;

/// The repository root (commands run there so `robots/spider.yaml` is found).
pub fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// `spider-ik`, run from the repository root.
pub fn spider_ik() -> Command {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_spider-ik"));
    cmd.current_dir(root());
    cmd
}

/// A file under tests/fixtures.
#[allow(dead_code)]
pub fn fixture(name: &str) -> PathBuf {
    root().join("tests/fixtures").join(name)
}

/// Writes `text` into `dir/name` and returns the path.
pub fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).expect("write test file");
    p
}

/// stdout of a finished command as text.
pub fn stdout(out: &std::process::Output) -> String {
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// stderr of a finished command as text.
pub fn stderr(out: &std::process::Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// The shipped robot file with one line replaced (for error tests). Panics
/// if `from` does not occur exactly once, so a test cannot silently stop
/// testing what it says.
pub fn shipped_robot_with(from: &str, to: &str) -> String {
    let text = std::fs::read_to_string(root().join("robots/spider.yaml")).expect("shipped robot");
    assert_eq!(
        text.matches(from).count(),
        1,
        "'{from}' must occur once in robots/spider.yaml"
    );
    text.replacen(from, to, 1)
}

/// `spider-gait`, run from the repository root.
pub fn spider_gait() -> Command {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_spider-gait"));
    cmd.current_dir(root());
    cmd
}

/// `spider-run`, run from the repository root.
#[allow(dead_code)]
pub fn spider_run() -> Command {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_spider-run"));
    cmd.current_dir(root());
    cmd
}

/// The shipped tables (gaits and transitions, binary only), exported once
/// per test run into a temporary folder by `spider-gait export`.
#[allow(dead_code)]
pub fn exported_tables() -> &'static Path {
    static DIR: std::sync::OnceLock<tempfile::TempDir> = std::sync::OnceLock::new();
    DIR.get_or_init(|| {
        let dir = tempfile::tempdir().expect("temp dir");
        let out = spider_gait()
            .args(["export", "--format", "bin", "--no-plots", "--out"])
            .arg(dir.path())
            .output()
            .expect("run spider-gait export");
        assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
        dir
    })
    .path()
}
