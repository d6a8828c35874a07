//! The command-line integration tests: one test binary, one module per topic.
//!
//! Where new tests go: `ik.rs` for single `spider-ik` commands (solve, fk,
//! reach, check-robot), `gait.rs` for `spider-gait` generate/check/reach, `export.rs` for
//! `spider-gait export` and `inspect`, `batch.rs` for `--input` streams, `robot_file.rs`
//! for robot-file errors, `run.rs` for `spider-run` replay and sim, `calibrate.rs` for `spider-ik calibrate` and `urdf`, `conventions.rs` for what every binary shares (help examples, --quiet/--verbose, NO_COLOR, completions, man pages). Shared helpers live in `common.rs`. Every test
//! that writes files writes them into its own temporary directory, never
//! into `out/`.

mod batch;
mod calibrate;
mod common;
mod conventions;
mod export;
mod gait;
mod hostile;
mod ik;
mod robot_file;
mod run;
