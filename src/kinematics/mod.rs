//! Leg kinematics: the DH transform of eq. (1), forward kinematics of eq. (2),
//! closed-form inverse kinematics (eqs. (3)–(4) and a corrected eq. (5)) and
//! the analytic Jacobian. The derivation is in `docs/kinematics.md`.
//!
//! Joint angles `q` are the angles the user and the servos see; the DH angle
//! of joint i is `θi = qi + θ_offset,i`. All angles here are radians, all
//! lengths millimetres.
//!
//! [`batch`] answers single targets and streaming CSV batches the same way
//! (`spider-ik solve` and `fk`).

pub mod batch;
pub mod dh;
pub mod fk;
pub mod ik;
pub mod jacobian;

pub use fk::{foot_body, foot_leg, foot_leg_planar, joint_frames_leg};
pub use ik::{FK_TOLERANCE_MM, IkError, IkSolution, MAX_TARGET_MM, Reason, solve_body, solve_leg};
pub use jacobian::jacobian_leg;

/// The three joint angles q1 (coxa), q2 (femur), q3 (tibia) in radians.
pub type JointAngles = [f64; 3];
