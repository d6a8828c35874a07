//! Closed-form inverse kinematics of one leg.
//!
//! q1 from eq. (3), q2 from eq. (4), q3 from the corrected eq. (5); see
//! `docs/kinematics.md` for the derivation and why the printed eq. (5),
//! `q3 = acos(c / (2 L2 L3))`, is wrong.
//!
//! For each target there are up to four solutions: two knee branches and,
//! for the coxa, the direct angle `atan2(py, px)` or the same turned half a
//! turn (for a foot behind the coxa axis, reached with the femur pointing
//! back). The knee branch is chosen by the caller; of the two coxa
//! candidates the direct one is used when it reaches the target inside the
//! joint limits, otherwise the turned one (whatever made the direct one
//! fail: limits or reach).

use std::f64::consts::PI;
use std::fmt;

use nalgebra::Point3;

use super::JointAngles;
use super::fk::foot_leg_planar;
use crate::robot::{JointLimits, Knee, Leg, LegId, Robot};
use crate::units::{Millimetres, Radians, rad_to_deg, wrap_pi};

/// A valid IK solution.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IkSolution {
    /// Joint angles q1, q2, q3 (rad), inside the joint limits.
    pub q_rad: JointAngles,
    /// The knee branch of this solution.
    pub knee: Knee,
    /// True when the coxa is turned half a turn from `atan2(py, px)` (the
    /// foot lies behind the coxa axis as seen from the femur).
    pub coxa_turned: bool,
}

/// Why a finite target cannot be reached.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Reason {
    /// The foot is farther from the femur joint than the stretched leg.
    TooFar {
        /// Distance from the femur joint to the foot (mm).
        distance_mm: Millimetres,
        /// L2 + L3 (mm).
        max_mm: Millimetres,
    },
    /// The foot is closer to the femur joint than the folded leg allows.
    TooClose {
        /// Distance from the femur joint to the foot (mm).
        distance_mm: Millimetres,
        /// |L2 − L3| (mm).
        min_mm: Millimetres,
    },
    /// The geometry works but a joint would leave its limits.
    JointLimit {
        /// The leg.
        leg: LegId,
        /// Joint number 1..=3 (coxa, femur, tibia).
        joint: usize,
        /// The angle the joint would need (rad).
        value_rad: Radians,
        /// The joint's limits.
        limits: JointLimits,
    },
}

impl Reason {
    /// A short machine-readable code for batch status columns:
    /// `too_far`, `too_close`, or `limit_L{i}{j}` (no allocation).
    pub fn code(&self, leg: LegId) -> &'static str {
        match self {
            Reason::TooFar { .. } => "too_far",
            Reason::TooClose { .. } => "too_close",
            Reason::JointLimit { joint, .. } => limit_code(leg, *joint),
        }
    }

    fn excess_rad(&self) -> f64 {
        match self {
            Reason::JointLimit {
                value_rad, limits, ..
            } => limits.excess_rad(*value_rad),
            _ => f64::INFINITY,
        }
    }
}

impl fmt::Display for Reason {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Reason::TooFar {
                distance_mm,
                max_mm,
            } => write!(
                f,
                "too far: the foot is {distance_mm:.3} mm from the femur joint, more than L2 + L3 = {max_mm:.3} mm"
            ),
            Reason::TooClose {
                distance_mm,
                min_mm,
            } => write!(
                f,
                "too close: the foot is {distance_mm:.3} mm from the femur joint, less than |L2 - L3| = {min_mm:.3} mm"
            ),
            Reason::JointLimit {
                leg,
                joint,
                value_rad,
                limits,
            } => write!(
                f,
                "joint {} would be at {:.3} deg, {:.3} deg beyond its limits [{:.3}, {:.3}] deg",
                leg.joint_name(*joint),
                rad_to_deg(*value_rad),
                rad_to_deg(limits.excess_rad(*value_rad)),
                rad_to_deg(limits.min_rad),
                rad_to_deg(limits.max_rad)
            ),
        }
    }
}

/// Why IK failed.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum IkError {
    /// A target coordinate is NaN or infinite.
    #[error("{leg}: target {axis} = {value} is not a finite number")]
    NonFinite {
        /// The leg.
        leg: LegId,
        /// `x`, `y` or `z`.
        axis: char,
        /// The value given.
        value: f64,
    },
    /// A target coordinate is finite but farther than any leg could be
    /// asked to reach (beyond ±[`MAX_TARGET_MM`]).
    #[error(
        "{leg}: target {axis} = {value:e} mm is out of range (at most {MAX_TARGET_MM} mm from the leg frame's origin)"
    )]
    OutOfRange {
        /// The leg.
        leg: LegId,
        /// `x`, `y` or `z`.
        axis: char,
        /// The value given.
        value: f64,
    },
    /// The closed form gave angles whose forward kinematics miss the target
    /// by more than [`FK_TOLERANCE_MM`] (it happens only when the robot's
    /// numbers defeat double precision): no answer rather than a wrong one.
    #[error("{leg}: the angles found for target ({:.3}, {:.3}, {:.3}) mm (leg frame) miss it by {residual_mm:.3e} mm by forward kinematics (more than {FK_TOLERANCE_MM:e} mm); check the robot's DH parameters", target_leg_mm[0], target_leg_mm[1], target_leg_mm[2])]
    FkMismatch {
        /// The leg.
        leg: LegId,
        /// The target in the leg frame (mm).
        target_leg_mm: [f64; 3],
        /// How far FK of the angles is from it (mm).
        residual_mm: f64,
    },
    /// The target is out of reach for the chosen knee branch.
    #[error("{leg}: target ({:.3}, {:.3}, {:.3}) mm (leg frame) unreachable with knee {knee}: {reason}", target_leg_mm[0], target_leg_mm[1], target_leg_mm[2])]
    Unreachable {
        /// The leg.
        leg: LegId,
        /// The target in the leg frame (mm).
        target_leg_mm: [f64; 3],
        /// The knee branch asked for.
        knee: Knee,
        /// Why.
        reason: Reason,
    },
}

/// The batch status of a joint outside its limits: `limit_L{i}{j}` for
/// joint `joint` (1..=3) of `leg`.
pub fn limit_code(leg: LegId, joint: usize) -> &'static str {
    const LIMITS: [[&str; 3]; 4] = [
        ["limit_L11", "limit_L12", "limit_L13"],
        ["limit_L21", "limit_L22", "limit_L23"],
        ["limit_L31", "limit_L32", "limit_L33"],
        ["limit_L41", "limit_L42", "limit_L43"],
    ];
    LIMITS[leg.index()][joint.clamp(1, 3) - 1]
}

impl IkError {
    /// The batch status code: `non_finite`, `out_of_range`, `fk_mismatch`,
    /// or the [`Reason::code`] of an unreachable target.
    pub fn code(&self) -> &'static str {
        match self {
            IkError::NonFinite { .. } => "non_finite",
            IkError::OutOfRange { .. } => "out_of_range",
            IkError::FkMismatch { .. } => "fk_mismatch",
            IkError::Unreachable { leg, reason, .. } => reason.code(*leg),
        }
    }

    /// True for a bad input (non-finite or out of range), false for a
    /// target that has no answer.
    pub fn is_bad_input(&self) -> bool {
        matches!(self, IkError::NonFinite { .. } | IkError::OutOfRange { .. })
    }
}

/// An IK answer must put the foot this close to its target by forward
/// kinematics ([`crate::kinematics::fk::foot_leg_planar`]), or it is an
/// error (mm).
pub const FK_TOLERANCE_MM: f64 = 1e-6;

/// Targets farther than this from the leg frame's origin in any axis (mm)
/// are out of range: 1 km, far beyond any leg, and far from overflow.
pub const MAX_TARGET_MM: f64 = 1e6;

/// Relative slack at the workspace boundary, so that a target computed by FK
/// of a fully stretched or folded leg is not rejected for rounding.
const BOUNDARY_RELATIVE_TOLERANCE: f64 = 1e-12;

/// Solves the femur–tibia pair in the leg's vertical plane.
///
/// `r` is the horizontal distance from the femur joint to the foot along
/// the coxa direction, `z` the height of the foot above the femur joint (in
/// the sense in which θ2 lifts the femur). With `fold_negative` the solution
/// with θ3 ≤ 0 is returned, otherwise the one with θ3 ≥ 0. Returns DH
/// angles (θ2, θ3).
#[inline]
fn planar(l2: f64, l3: f64, r: f64, z: f64, fold_negative: bool) -> Result<(f64, f64), Reason> {
    let dist = r.hypot(z);
    let max = l2 + l3;
    let min = (l2 - l3).abs();
    if dist > max * (1.0 + BOUNDARY_RELATIVE_TOLERANCE) {
        return Err(Reason::TooFar {
            distance_mm: dist,
            max_mm: max,
        });
    }
    if dist < min * (1.0 - BOUNDARY_RELATIVE_TOLERANCE) || dist <= max * 1e-12 {
        return Err(Reason::TooClose {
            distance_mm: dist,
            min_mm: min,
        });
    }
    // Eq. (4): q2 = atan2(c, ±sqrt(a² + b² − c²)) − atan2(a, b) with
    // a = 2 L2 r, b = 2 L2 z, c = r² + z² + L2² − L3².
    let a = 2.0 * l2 * r;
    let b = 2.0 * l2 * z;
    let c = dist * dist + l2 * l2 - l3 * l3;
    // a² + b² − c² factored (exactly equal, without the cancellation that
    // the expanded form suffers near the workspace boundary):
    // (L2 + L3 − R)(L3 − L2 + R)(R + L2 − L3)(R + L2 + L3).
    let disc = ((max - dist) * (l3 - l2 + dist) * (dist + l2 - l3) * (dist + max)).max(0.0);
    let root = disc.sqrt();
    let s = if fold_negative { -root } else { root };
    // Eq. (4), atan2(c, s) − atan2(a, b), evaluated as one angle
    // difference: atan2(c·b − s·a, s·b + c·a). Same angle, one atan2 fewer,
    // and already in (−π, π].
    let th2 = (c * b - s * a).atan2(s * b + c * a);
    // Corrected eq. (5): cos θ3 = (R² − L2² − L3²) / (2 L2 L3) and
    // sin θ3 = s / (2 L2 L3) (s = ±sqrt(a² + b² − c²) = ±4·area of the
    // femur–tibia–foot triangle), from the same triangle as θ2, so the two
    // angles agree to rounding even at full stretch.
    let th3 = s.atan2(dist * dist - l2 * l2 - l3 * l3);
    Ok((th2, th3))
}

/// Checks q against the limits; on failure returns the worst joint.
#[inline]
fn check_limits(leg: LegId, limits: &[JointLimits; 3], q: &JointAngles) -> Result<(), Reason> {
    if limits[0].contains(q[0]) && limits[1].contains(q[1]) && limits[2].contains(q[2]) {
        return Ok(());
    }
    let worst = (0..3)
        .max_by(|&i, &j| {
            limits[i]
                .excess_rad(q[i])
                .total_cmp(&limits[j].excess_rad(q[j]))
        })
        .unwrap_or(0);
    Err(Reason::JointLimit {
        leg,
        joint: worst + 1,
        value_rad: q[worst],
        limits: limits[worst],
    })
}

/// IK of one leg for a foot position in the leg frame (mm).
///
/// Returns joint angles inside the limits for the requested knee branch
/// whose forward kinematics reach the target within [`FK_TOLERANCE_MM`],
/// or the reason none exists. Never returns NaN: non-finite input is
/// [`IkError::NonFinite`], input beyond ±[`MAX_TARGET_MM`] is
/// [`IkError::OutOfRange`].
pub fn solve_leg(leg: &Leg, foot_leg: &Point3<f64>, knee: Knee) -> Result<IkSolution, IkError> {
    let solution = solve_closed_form(leg, foot_leg, knee)?;
    let residual_mm = (foot_leg_planar(leg, &solution.q_rad) - foot_leg).norm();
    // A NaN residual is refused too.
    if residual_mm.is_nan() || residual_mm > FK_TOLERANCE_MM {
        return Err(IkError::FkMismatch {
            leg: leg.id,
            target_leg_mm: [foot_leg.x, foot_leg.y, foot_leg.z],
            residual_mm,
        });
    }
    Ok(solution)
}

/// The closed form of [`solve_leg`], before its FK check.
fn solve_closed_form(leg: &Leg, foot_leg: &Point3<f64>, knee: Knee) -> Result<IkSolution, IkError> {
    for (axis, value) in ['x', 'y', 'z'].into_iter().zip(foot_leg.iter()) {
        if !value.is_finite() {
            return Err(IkError::NonFinite {
                leg: leg.id,
                axis,
                value: *value,
            });
        }
        if value.abs() > MAX_TARGET_MM {
            return Err(IkError::OutOfRange {
                leg: leg.id,
                axis,
                value: *value,
            });
        }
    }
    let [j1, j2, j3] = &leg.dh;
    let (px, py, pz) = (foot_leg.x, foot_leg.y, foot_leg.z);
    // α1 = ±90°: the sign tells whether a positive θ2 lifts the femur.
    let lift = if j1.alpha_rad > 0.0 { 1.0 } else { -1.0 };
    let z = lift * (pz - j1.d_mm);
    let rho = px.hypot(py);
    // Eq. (3).
    let th1 = py.atan2(px);
    // θ3 ≤ 0 in the planar frame is the knee-up branch when θ2 lifts.
    let fold_negative = (knee == Knee::Up) == (lift > 0.0);

    let candidate = |th1: f64, r: f64| -> Result<JointAngles, Reason> {
        let (th2, th3) = planar(j2.a_mm, j3.a_mm, r, z, fold_negative)?;
        let q = [
            wrap_pi(th1 - j1.theta_offset_rad),
            wrap_pi(th2 - j2.theta_offset_rad),
            wrap_pi(th3 - j3.theta_offset_rad),
        ];
        check_limits(leg.id, &leg.limits, &q)?;
        Ok(q)
    };

    let direct = match candidate(th1, rho - j1.a_mm) {
        Ok(q) => {
            return Ok(IkSolution {
                q_rad: q,
                knee,
                coxa_turned: false,
            });
        }
        Err(reason) => reason,
    };
    let turned_th1 = if th1 > 0.0 { th1 - PI } else { th1 + PI };
    let turned = match candidate(turned_th1, -rho - j1.a_mm) {
        Ok(q) => {
            return Ok(IkSolution {
                q_rad: q,
                knee,
                coxa_turned: true,
            });
        }
        Err(reason) => reason,
    };
    // Report the direct candidate's reason (the natural posture), unless
    // both candidates only miss joint limits and the turned one by less.
    let reason = if turned.excess_rad() < direct.excess_rad() && direct.excess_rad().is_finite() {
        turned
    } else {
        direct
    };
    Err(IkError::Unreachable {
        leg: leg.id,
        target_leg_mm: [px, py, pz],
        knee,
        reason,
    })
}

/// IK for a foot position given in the body frame (mm).
pub fn solve_body(
    robot: &Robot,
    leg: LegId,
    foot_body: &Point3<f64>,
    knee: Knee,
) -> Result<IkSolution, IkError> {
    let leg = robot.leg(leg);
    for (axis, value) in ['x', 'y', 'z'].into_iter().zip(foot_body.iter()) {
        if !value.is_finite() {
            return Err(IkError::NonFinite {
                leg: leg.id,
                axis,
                value: *value,
            });
        }
        // Before the frame change, which could overflow.
        if value.abs() > MAX_TARGET_MM {
            return Err(IkError::OutOfRange {
                leg: leg.id,
                axis,
                value: *value,
            });
        }
    }
    solve_leg(leg, &leg.leg_from_body_point(foot_body), knee)
}

/// The printed eq. (5) of the paper, `q3 = acos(c / (2 L2 L3))`, kept only so
/// that a test can show it is wrong. Returns NaN where the acos argument
/// leaves [−1, 1]. Do not use.
#[doc(hidden)]
pub fn paper_eq5_as_printed(l2: f64, l3: f64, r: f64, z: f64) -> f64 {
    let c = r * r + z * z + l2 * l2 - l3 * l3;
    (c / (2.0 * l2 * l3)).acos()
}
