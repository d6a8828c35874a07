//! # spider-kit
//!
//! Kinematics and crawl-gait design for the four-legged, three-joints-per-leg
//! spider robot of "Adaptive Intelligent Spider Robot" (Teymourzadeh et al.),
//! and any quadruped built the same way.
//!
//! The pipeline, one module per stage, each using only the ones above it:
//!
//! | stage | module | what |
//! |---|---|---|
//! | robot | [`robot`] | the immutable robot model, its YAML loader, servo calibration, URDF |
//! | kinematics | [`kinematics`] | DH transform (eq. 1), FK (eq. 2), closed-form IK (eqs. 3–5, eq. 5 corrected), Jacobian, streaming batches |
//! | reach | [`reach`] | the reachable segment of a straight foot path; a leg's workspace |
//! | gait | [`gait`] | the gait file, the planner (the ¾ rule, sway, transitions), stability, checks |
//! | table | [`table`] | the gait table: what exporters, plots and the runtime consume |
//! | export | [`export`] | CSV, JSON, C header and binary tables, one exporter per format, and the export job |
//! | plot | `plot` (feature `plot`) | charts and animations for reports |
//! | runtime | [`runtime`] | the reference controller: table set, policy, state machine, replay and simulation |
//!
//! Beside the pipeline: [`units`] (millimetres and degrees at the
//! interfaces), [`geometry`] (planar hulls and distances), [`io`] (YAML,
//! CSV, atomic writing, number validation), `calibrate` (feature
//! `calibrate`: joint offsets and links from measured feet) and `cli`
//! (feature `cli`: the command-line layer of the three binaries, not a
//! stable API).
//!
//! The binary table format, its validating loader and the playback state
//! machine live in the `no_std` crate [`spider_table`], re-exported here;
//! firmware depends on that crate alone.
//!
//! ## Features
//!
//! - `cli` (default): clap, completions, man pages and progress bars for
//!   the binaries; implies `plot` and `calibrate`;
//! - `plot` (default): plotters and gif;
//! - `calibrate` (default): faer.
//!
//! `default-features = false` leaves kinematics, gaits, tables, export and
//! the runtime, with none of those dependencies.
//!
//! Conventions (docs/conventions.md): millimetres and degrees at every
//! interface, radians inside; body frame x forward, y left, z up; legs
//! numbered Leg1 front right, Leg2 front left, Leg3 back left, Leg4 back
//! right; joint j of leg i is `L{i}{j}`.

#[cfg(test)]
pub(crate) mod test_support;

pub mod geometry;
pub mod io;
pub mod units;

pub mod robot;

pub mod kinematics;

pub mod reach;

pub mod gait;

pub mod table;

pub mod export;

#[cfg(feature = "plot")]
pub mod plot;

#[cfg(feature = "plot")]
pub mod report;

pub mod runtime;

#[cfg(feature = "calibrate")]
pub mod calibrate;

#[cfg(feature = "physics")]
pub mod physics;

pub mod physics_samples;

#[cfg(feature = "cli")]
pub mod cli;

pub use kinematics::{IkError, IkSolution, JointAngles};
pub use robot::{Knee, Leg, LegId, Robot, RobotError};
pub use spider_table;
