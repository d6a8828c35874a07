//! # spider-kit
//!
//! Kinematics and crawl-gait design for the four-legged, three-joints-per-leg
//! spider robot of "Adaptive Intelligent Spider Robot" (Teymourzadeh et al.).
//!
//! The pipeline, one module per stage:
//!
//! - [`robot`]: the immutable robot model and its YAML loader;
//! - [`kinematics`]: DH transform (eq. 1), forward kinematics (eq. 2),
//!   closed-form IK (eqs. 3–5, eq. 5 corrected), analytic Jacobian;
//! - [`reach`]: the reachable segment of a straight foot path;
//! - [`batch`]: streaming IK/FK over CSV files;
//! - [`cli`]: the command-line layer (the only user of clap).
//!
//! Conventions (docs/conventions.md): millimetres and degrees at every
//! interface, radians inside; body frame x forward, y left, z up; legs
//! numbered Leg1 front right, Leg2 front left, Leg3 back left, Leg4 back
//! right; joint j of leg i is `L{i}{j}`.

pub mod batch;
pub mod calibrate;
pub mod cli;
pub mod columns;
pub mod export;
pub mod gait;
pub mod geometry;
pub mod kinematics;
pub mod plot;
pub mod reach;
pub mod robot;
pub mod runtime;
pub mod servo;
pub mod sim;
pub mod table;
pub mod units;
pub mod urdf;
pub mod yaml;

pub use kinematics::{IkError, IkSolution, JointAngles};
pub use robot::{Knee, Leg, LegId, Robot, RobotError};
