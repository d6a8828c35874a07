//! Checks of a planned gait table: reach, joint limits, FK consistency,
//! slip, stride, static and dynamic (ZMP) stability margins, joint speed,
//! joint acceleration, joint step, servo load and servo sag.
//!
//! Every issue names the frame and leg. A table with no issues is safe to
//! export as far as statics and kinematics go.

use std::fmt;

use nalgebra::{Point2, Point3, Vector3};

use super::stability::stability_margin;
use super::turn::{body_from_world, world_from_body};

use crate::kinematics::JointAngles;
use crate::kinematics::{IkError, Reason, foot_leg, solve_leg};
use crate::robot::{LegId, Robot};
use crate::table::Phase;
use crate::table::{GaitTable, TableFrame};
use crate::units::rad_to_deg;

/// Tolerance for positions that must agree exactly (mm).
pub const POSITION_TOLERANCE_MM: f64 = 1e-9;

/// How far FK of a sag-compensated frame's settled pose may be from its
/// foot (mm): the settled pose is a fixed point found to
/// [`super::sag::CONVERGED_RAD`].
pub const SETTLED_TOLERANCE_MM: f64 = 1e-6;

/// How far a table's stored margin may be from the one recomputed from its
/// feet (mm).
pub const MARGIN_TOLERANCE_MM: f64 = 1e-6;

/// What kind of problem an issue is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum IssueKind {
    /// The planner could not do what the gait asks (e.g. enough sway).
    Plan,
    /// A foot is outside the workspace.
    OutOfReach,
    /// A foot needs a joint outside its limits.
    JointLimit,
    /// FK of the frame's joint angles misses the frame's foot position.
    FkMismatch,
    /// A stance foot moves in the world frame.
    Slip,
    /// A swing does not move its foot by the stride along the travel
    /// direction.
    Stride,
    /// The static stability margin is below the required minimum.
    Margin,
    /// The zero-moment point's margin (the cart-table model, [`super::zmp`])
    /// is below the required minimum.
    Zmp,
    /// A joint moves faster than the robot's `max_speed_deg_s`.
    JointSpeed,
    /// A joint accelerates faster than the robot's `max_accel_deg_s2`.
    JointAccel,
    /// A joint jumps more than `max_joint_step_deg` between frames.
    JointStep,
    /// A servo holds more static torque ([`super::statics`]) than its
    /// allowance, the robot file's `max_load_fraction` of its stall torque.
    ServoLoad,
    /// A swing foot's clearance, with every servo sagging under its load
    /// ([`super::sag`]), is below the gait's `min_swing_clearance_mm`.
    Sag,
}

impl IssueKind {
    /// Short name for reports.
    pub fn name(self) -> &'static str {
        match self {
            IssueKind::OutOfReach => "reach",
            IssueKind::JointLimit => "limits",
            IssueKind::FkMismatch => "fk",
            IssueKind::Slip => "slip",
            IssueKind::Stride => "stride",
            IssueKind::Margin => "margin",
            IssueKind::Zmp => "zmp",
            IssueKind::JointSpeed => "speed",
            IssueKind::JointAccel => "accel",
            IssueKind::JointStep => "step",
            IssueKind::ServoLoad => "load",
            IssueKind::Sag => "sag",
            IssueKind::Plan => "plan",
        }
    }
}

/// One failed check.
#[derive(Debug, Clone, PartialEq)]
pub struct Issue {
    /// Kind.
    pub kind: IssueKind,
    /// Frame index, when it concerns one frame.
    pub frame: Option<usize>,
    /// Leg, when it concerns one leg.
    pub leg: Option<LegId>,
    /// What is wrong, with the numbers.
    pub message: String,
}

impl fmt::Display for Issue {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.kind.name())?;
        if let Some(frame) = self.frame {
            write!(f, " frame {frame}")?;
        }
        if let Some(leg) = self.leg {
            write!(f, " {leg}")?;
        }
        write!(f, ": {}", self.message)
    }
}

/// The result of checking a table.
#[derive(Debug, Clone, PartialEq)]
pub struct CheckReport {
    /// All issues, in frame order within each kind.
    pub issues: Vec<Issue>,
    /// Smallest margin (mm) and its frame.
    pub min_margin: (f64, usize),
    /// Smallest zero-moment-point margin (mm) and its frame.
    pub min_zmp_margin: (f64, usize),
    /// Highest joint speed (°/s) and where: frame, leg, joint 1..=3.
    pub max_joint_speed: (f64, usize, LegId, usize),
    /// Highest joint acceleration (°/s²) and where: frame, leg, joint 1..=3.
    pub max_joint_accel: (f64, usize, LegId, usize),
    /// The most loaded servo by statics ([`super::statics`]), over the
    /// frames that stand (three or four feet down, every angle known);
    /// `None` when none does. A frame where a servo holds more than its
    /// allowance is a [`IssueKind::ServoLoad`] failure.
    pub max_servo_load: Option<ServoLoadPeak>,
    /// What the servos' sag under load does ([`super::sag`]); `None` when no
    /// frame stands with every angle known.
    pub sag: Option<SagSummary>,
}

/// The predicted effect of servo sag on a table ([`super::sag`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SagSummary {
    /// The lowest swing clearance over every carry frame, `None` without
    /// carry frames: (settled mm, planned mm, frame, leg).
    pub min_clearance: Option<(f64, f64, usize, LegId)>,
    /// The gait's `min_swing_clearance_mm`.
    pub required_clearance_mm: f64,
    /// The largest drop of the body towards the floor (mm) and its frame.
    pub max_drop: (f64, usize),
    /// The largest tilt of the body from the floor (°) and its frame.
    pub max_tilt: (f64, usize),
    /// The largest joint deflection (°): (°, frame, leg, joint 1..=3).
    pub max_deflection: (f64, usize, LegId, usize),
}

/// The largest static servo torque of a table, against its stall torque.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ServoLoadPeak {
    /// |torque| / stall torque.
    pub fraction: f64,
    /// The joint's allowance: the robot file's `max_load_fraction`.
    pub limit_fraction: f64,
    /// |torque| (N·m).
    pub torque_nm: f64,
    /// The joint's servo's stall torque (N·m).
    pub stall_torque_nm: f64,
    /// Frame index.
    pub frame: usize,
    /// The leg.
    pub leg: LegId,
    /// Joint 1..=3.
    pub joint: usize,
}

impl ServoLoadPeak {
    /// True when the joint holds no more than its allowance.
    pub fn within_limit(&self) -> bool {
        self.fraction <= self.limit_fraction
    }

    /// The share of its allowance the joint uses (above 1 when over it).
    pub fn used(&self) -> f64 {
        self.fraction / self.limit_fraction
    }
}

/// The servo of `table`'s frames that uses most of its allowance
/// (|torque| / stall torque / `max_load_fraction`; with one allowance for
/// every joint, the most loaded servo), the first such frame on a tie (see
/// [`CheckReport::max_servo_load`]).
pub fn max_servo_load(robot: &Robot, table: &GaitTable) -> Option<ServoLoadPeak> {
    most_used(
        table
            .frames
            .iter()
            .filter_map(|f| frame_servo_load(robot, f)),
    )
}

/// The load that uses most of its allowance, the first one on a tie.
fn most_used(loads: impl IntoIterator<Item = ServoLoadPeak>) -> Option<ServoLoadPeak> {
    loads.into_iter().fold(None, |peak, at| match peak {
        Some(p) if p.used() >= at.used() => Some(p),
        _ => Some(at),
    })
}

/// The servo of frame `f` that uses most of its allowance, by statics of
/// its planned pose; `None` when the frame does not stand (fewer than three
/// feet down, or an angle missing).
fn frame_servo_load(robot: &Robot, f: &TableFrame) -> Option<ServoLoadPeak> {
    let q = pose_rad(f)?;
    let load = super::statics::frame_load(robot, &f.feet_body_mm, &f.stance, &q).ok()?;
    most_used(LegId::ALL.into_iter().flat_map(|leg| {
        (0..3).map(move |j| {
            let servo = robot.leg(leg).dynamics[j];
            let torque_nm = load.torques_nm[leg.index()][j].abs();
            ServoLoadPeak {
                fraction: torque_nm / servo.stall_torque_nm,
                limit_fraction: servo.max_load_fraction,
                torque_nm,
                stall_torque_nm: servo.stall_torque_nm,
                frame: f.index,
                leg,
                joint: j + 1,
            }
        })
    }))
}

/// One [`IssueKind::ServoLoad`] failure for each frame where a servo holds
/// more than its allowance, naming the one that uses most of it; returns
/// the table's peak ([`max_servo_load`]).
fn check_servo_loads(
    robot: &Robot,
    table: &GaitTable,
    issues: &mut Vec<Issue>,
) -> Option<ServoLoadPeak> {
    let loads: Vec<ServoLoadPeak> = table
        .frames
        .iter()
        .filter_map(|f| frame_servo_load(robot, f))
        .collect();
    for at in loads.iter().filter(|at| !at.within_limit()) {
        issues.push(Issue {
            kind: IssueKind::ServoLoad,
            frame: Some(at.frame),
            leg: Some(at.leg),
            message: format!(
                "{} holds {:.2} N·m, {:.0} % of its stall torque {:.2} N·m, above the robot file's max_load_fraction {:.2}",
                at.leg.joint_name(at.joint),
                at.torque_nm,
                at.fraction * 100.0,
                at.stall_torque_nm,
                at.limit_fraction
            ),
        });
    }
    most_used(loads)
}

/// Every leg's joint angles of frame `f` (the commanded ones), `None` when
/// one is missing.
fn angles_rad(f: &TableFrame) -> Option<[JointAngles; 4]> {
    let [a, b, c, d] = f.joints_rad;
    Some([a?, b?, c?, d?])
}

/// The planned pose of frame `f` (its angles less any sag offset), `None`
/// when an angle is missing.
fn pose_rad(f: &TableFrame) -> Option<[JointAngles; 4]> {
    let [a, b, c, d] = f.planned_rad();
    Some([a?, b?, c?, d?])
}

/// For a sag-compensated frame whose command should settle exactly at the
/// plan (no foot between floor and lift height), the feet down: every foot
/// but one carried at full lift, or all four.
fn settles_on(table: &GaitTable, f: &TableFrame) -> Option<[bool; 4]> {
    f.sag_offset_rad?;
    match f.swing_leg {
        None => Some([true; 4]),
        Some(leg) => {
            let share =
                super::sag::swing_share(f.feet_world_mm[leg.index()].z, table.lift_height_mm);
            let mut stance = [true; 4];
            if share >= 1.0 {
                stance[leg.index()] = false;
                Some(stance)
            } else if share <= 0.0 {
                Some(stance)
            } else {
                None
            }
        }
    }
}

impl CheckReport {
    /// True when no check failed.
    pub fn passed(&self) -> bool {
        self.issues.is_empty()
    }
}

/// Runs every check on `table` for `robot`.
pub fn check(robot: &Robot, table: &GaitTable) -> CheckReport {
    let n = table.frames.len();
    // Consecutive frames, including the wrap from the last frame to the
    // first frame of the next cycle (one stride or one turn on).
    let pairs: Vec<(TableFrame, &TableFrame)> = (0..n)
        .map(|k| {
            if k + 1 < n {
                (table.frames[k].clone(), &table.frames[k + 1])
            } else {
                (
                    table.frame_cycles_on(&table.frames[k], -1.0),
                    &table.frames[0],
                )
            }
        })
        .collect();
    check_with(robot, table, &pairs, true)
}

/// Runs the checks that apply to a transition table `t` from gait `from`
/// to gait `to` (planned by [`super::transition::plan_transition`]): reach,
/// limits, FK, margin for its frames; slip, joint speed and joint step
/// between its frames and across both seams (the last frame of `from` to
/// its first frame, its last frame to the first frame of `to`), comparing
/// the seams in the body frame.
pub fn check_transition(
    robot: &Robot,
    from: &GaitTable,
    t: &GaitTable,
    to: &GaitTable,
) -> CheckReport {
    let n = t.frames.len();
    let mut pairs: Vec<(TableFrame, &TableFrame)> = Vec::with_capacity(n + 1);
    if let (Some(from_end), Some(first)) = (from.frames.last(), t.frames.first()) {
        // The transition starts where `from`'s cycle ends, its body at the
        // transition's start body position.
        let start = t.start_body_world_mm();
        pairs.push((moved_onto(from_end, start, 0.0), first));
    }
    for k in 1..n {
        pairs.push((t.frames[k - 1].clone(), &t.frames[k]));
    }
    let joined: Vec<TableFrame>;
    if let (Some(end), Some(to_first)) = (t.frames.last(), to.frames.first()) {
        // `to` starts from its start pose; move `to`'s frame into the
        // transition's world so that its stance feet can be compared.
        let offset = end.body_world_mm - to.start_body_world_mm();
        joined = vec![shifted(to_first, offset)];
        pairs.push((end.clone(), &joined[0]));
    }
    check_with(robot, t, &pairs, false)
}

/// `f` moved rigidly in the world so that its body stands at `body` with
/// yaw `yaw_rad` (a shift alone when its yaw is that already).
fn moved_onto(f: &TableFrame, body: Point3<f64>, yaw_rad: f64) -> TableFrame {
    if f.body_yaw_rad == yaw_rad {
        return shifted(f, body - f.body_world_mm);
    }
    let mut g = f.clone();
    g.body_world_mm = body;
    g.body_yaw_rad = yaw_rad;
    for (w, b) in g.feet_world_mm.iter_mut().zip(&f.feet_body_mm) {
        *w = super::turn::world_from_body(&body, yaw_rad, b);
    }
    g
}

/// `f` with its body and feet moved by `offset` in the world.
fn shifted(f: &TableFrame, offset: Vector3<f64>) -> TableFrame {
    let mut g = f.clone();
    g.body_world_mm += offset;
    for p in &mut g.feet_world_mm {
        *p += offset;
    }
    g
}

fn check_with(
    robot: &Robot,
    table: &GaitTable,
    pairs: &[(TableFrame, &TableFrame)],
    cycle: bool,
) -> CheckReport {
    let mut issues: Vec<Issue> = table
        .notes
        .iter()
        .map(|note| Issue {
            kind: IssueKind::Plan,
            frame: None,
            leg: None,
            message: note.clone(),
        })
        .collect();
    for f in &table.frames {
        check_joints(robot, table, f, &mut issues);
    }
    let max_joint_speed = check_motion(robot, table, pairs, &mut issues);
    let max_joint_accel = check_accelerations(robot, table, pairs, cycle, &mut issues);
    if cycle {
        check_strides(table, &mut issues);
    }
    check_margins(robot, table, &mut issues);
    let min_zmp_margin = check_zmp(robot, table, pairs, cycle, &mut issues);
    let max_servo_load = check_servo_loads(robot, table, &mut issues);
    let sag = check_sag(robot, table, &mut issues);
    issues.sort_by_key(|i| (i.kind, i.frame, i.leg));
    CheckReport {
        issues,
        min_margin: table.min_margin(),
        min_zmp_margin,
        max_servo_load,
        sag,
        max_joint_speed,
        max_joint_accel,
    }
}

/// Reach, limits and FK consistency of one frame's joint angles. With sag
/// compensation: FK of the planned angles (the commanded ones less the
/// offset) gives the feet, both are within the limits, and where the
/// command should settle at the plan ([`settles_on`]), FK of the pose it
/// settles to gives the feet too.
fn check_joints(robot: &Robot, table: &GaitTable, f: &TableFrame, issues: &mut Vec<Issue>) {
    let settled = match (settles_on(table, f), angles_rad(f)) {
        (Some(stance), Some(q)) => match super::sag::settled_rad(robot, &stance, &q) {
            Ok(settled) => Some(settled),
            Err(e) => {
                issues.push(Issue {
                    kind: IssueKind::FkMismatch,
                    frame: Some(f.index),
                    leg: None,
                    message: format!("the sag-compensated angles do not settle: {e}"),
                });
                None
            }
        },
        _ => None,
    };
    let planned = f.planned_rad();
    for leg in LegId::ALL {
        let l = robot.leg(leg);
        let target = l.leg_from_body_point(&f.feet_body_mm[leg.index()]);
        let Some(q) = f.joints_rad[leg.index()] else {
            let (kind, message) = match solve_leg(l, &target, table.knee) {
                Err(
                    e @ IkError::Unreachable {
                        reason: Reason::JointLimit { .. },
                        ..
                    },
                ) => (IssueKind::JointLimit, e.to_string()),
                Err(e) => (IssueKind::OutOfReach, e.to_string()),
                Ok(_) => (
                    IssueKind::OutOfReach,
                    "no joint angles in the table for a reachable foot".to_string(),
                ),
            };
            issues.push(Issue {
                kind,
                frame: Some(f.index),
                leg: Some(leg),
                message,
            });
            continue;
        };
        let plan = planned[leg.index()].unwrap_or(q);
        let mut held = vec![(plan, POSITION_TOLERANCE_MM, "the joint angles")];
        if let Some(s) = settled {
            held[0].2 = "the planned angles (less the sag offset)";
            held.push((
                s[leg.index()],
                SETTLED_TOLERANCE_MM,
                "the pose the sag-compensated command settles to",
            ));
        }
        for (angles, tolerance, what) in held {
            let err = (foot_leg(l, &angles) - target).norm();
            if err > tolerance {
                issues.push(Issue {
                    kind: IssueKind::FkMismatch,
                    frame: Some(f.index),
                    leg: Some(leg),
                    message: format!("FK of {what} is {err:.3e} mm off the foot"),
                });
            }
        }
        let mut limited = vec![(q, "")];
        if f.sag_offset_rad.is_some() {
            limited[0].1 = " (commanded)";
            limited.push((plan, " (planned)"));
        }
        for (angles, what) in limited {
            for (j, (limits, qj)) in l.limits.iter().zip(angles).enumerate() {
                if !limits.contains(qj) {
                    issues.push(Issue {
                        kind: IssueKind::JointLimit,
                        frame: Some(f.index),
                        leg: Some(leg),
                        message: format!(
                            "{} = {:.3} deg{what} outside its limits",
                            leg.joint_name(j + 1),
                            rad_to_deg(qj)
                        ),
                    });
                }
            }
        }
    }
}

/// Slip of stance feet, joint speed and joint step between consecutive
/// frames; returns the highest joint speed (°/s) and where.
fn check_motion(
    robot: &Robot,
    table: &GaitTable,
    pairs: &[(TableFrame, &TableFrame)],
    issues: &mut Vec<Issue>,
) -> (f64, usize, LegId, usize) {
    let period_s = table.frame_period_ms / 1000.0;
    let mut max_speed = (0.0, 0, LegId::FrontRight, 1);
    for (fa, fb) in pairs {
        for leg in LegId::ALL {
            let i = leg.index();
            if fa.stance[i] && fb.stance[i] {
                let slip = (fb.feet_world_mm[i] - fa.feet_world_mm[i]).norm();
                if slip > POSITION_TOLERANCE_MM {
                    issues.push(Issue {
                        kind: IssueKind::Slip,
                        frame: Some(fb.index),
                        leg: Some(leg),
                        message: format!(
                            "stance foot moves {slip:.3e} mm in the world since frame {}",
                            fa.index
                        ),
                    });
                }
            }
            let (Some(qa), Some(qb)) = (fa.joints_rad[i], fb.joints_rad[i]) else {
                continue;
            };
            for j in 0..3 {
                let step = rad_to_deg((qb[j] - qa[j]).abs());
                let speed = step / period_s;
                if speed > max_speed.0 {
                    max_speed = (speed, fb.index, leg, j + 1);
                }
                let limit = robot.leg(leg).max_speed_deg_s[j];
                if speed > limit {
                    issues.push(Issue {
                        kind: IssueKind::JointSpeed,
                        frame: Some(fb.index),
                        leg: Some(leg),
                        message: format!(
                            "{} moves at {speed:.1} deg/s, above its limit of {limit:.1} deg/s",
                            leg.joint_name(j + 1)
                        ),
                    });
                }
                if step > table.max_joint_step_deg {
                    issues.push(Issue {
                        kind: IssueKind::JointStep,
                        frame: Some(fb.index),
                        leg: Some(leg),
                        message: format!(
                            "{} jumps {step:.2} deg from frame {}, more than the gait's max_joint_step_deg {:.2}",
                            leg.joint_name(j + 1),
                            fa.index,
                            table.max_joint_step_deg
                        ),
                    });
                }
            }
        }
    }
    max_speed
}

/// Consecutive pairs of `pairs`, `(pairs[k], pairs[k + 1])`: the frame
/// between them is `pairs[k].1` (= `pairs[k + 1].0`, perhaps moved in the
/// world by a stride), and second differences are taken as the difference of
/// the two pairs' steps, each within its pair, so that a pair's own shift
/// (the cycle's wrap, a transition's seams) cancels. A cycle wraps (the last
/// pair is followed by the first); a transition's first and last frames,
/// joined to the gaits on either side by its seam pairs, are inside too.
fn step_pairs<'a>(
    pairs: &'a [(TableFrame, &'a TableFrame)],
    cycle: bool,
) -> impl Iterator<
    Item = (
        &'a (TableFrame, &'a TableFrame),
        &'a (TableFrame, &'a TableFrame),
    ),
> {
    let n = pairs.len();
    let count = if cycle { n } else { n.saturating_sub(1) };
    (0..count).map(move |k| (&pairs[k], &pairs[(k + 1) % n]))
}

/// Joint acceleration: the second difference of each joint's angle over
/// three consecutive frames, divided by the frame period squared, against
/// the servo's `max_accel_deg_s2`; returns the highest (°/s²) and where.
fn check_accelerations(
    robot: &Robot,
    table: &GaitTable,
    pairs: &[(TableFrame, &TableFrame)],
    cycle: bool,
    issues: &mut Vec<Issue>,
) -> (f64, usize, LegId, usize) {
    let period_s = table.frame_period_ms / 1000.0;
    let mut max_accel = (0.0, 0, LegId::FrontRight, 1);
    for ((fa, fb), (gb, gc)) in step_pairs(pairs, cycle) {
        for leg in LegId::ALL {
            let i = leg.index();
            let (Some(qa), Some(qb), Some(qb2), Some(qc)) = (
                fa.joints_rad[i],
                fb.joints_rad[i],
                gb.joints_rad[i],
                gc.joints_rad[i],
            ) else {
                continue;
            };
            for j in 0..3 {
                let second = (qc[j] - qb2[j]) - (qb[j] - qa[j]);
                let accel = rad_to_deg(second.abs()) / (period_s * period_s);
                if accel > max_accel.0 {
                    max_accel = (accel, fb.index, leg, j + 1);
                }
                let limit = robot.leg(leg).dynamics[j].max_accel_deg_s2;
                if accel > limit {
                    issues.push(Issue {
                        kind: IssueKind::JointAccel,
                        frame: Some(fb.index),
                        leg: Some(leg),
                        message: format!(
                            "{} accelerates at {accel:.0} deg/s^2, above its limit of {limit:.0} deg/s^2",
                            leg.joint_name(j + 1)
                        ),
                    });
                }
            }
        }
    }
    max_accel
}

/// Servo sag ([`super::sag`]) in every frame that stands with every angle
/// known: the body's drop and tilt, and each swing's lowest clearance over
/// its carry frames against the gait's `min_swing_clearance_mm` (one issue
/// per swing that falls short, at its lowest frame).
fn check_sag(robot: &Robot, table: &GaitTable, issues: &mut Vec<Issue>) -> Option<SagSummary> {
    let mut summary: Option<SagSummary> = None;
    // The current swing's lowest settled clearance: (mm, planned, frame, leg).
    let mut swing: Option<(f64, f64, usize, LegId)> = None;
    let close = |swing: &mut Option<(f64, f64, usize, LegId)>, issues: &mut Vec<Issue>| {
        if let Some((mm, planned, frame, leg)) = swing.take()
            && mm < table.min_swing_clearance_mm
        {
            issues.push(Issue {
                kind: IssueKind::Sag,
                frame: Some(frame),
                leg: Some(leg),
                message: format!(
                    "with every servo sagging under its load the swing foot clears the floor by {mm:.1} mm (planned {planned:.1} mm), below the gait's min_swing_clearance_mm {:.1}",
                    table.min_swing_clearance_mm
                ),
            });
        }
    };
    for f in &table.frames {
        let carrying = match (f.phase, f.swing_leg) {
            (Phase::Carry, Some(leg)) => Some(leg),
            _ => None,
        };
        if swing.is_some_and(|s| Some(s.3) != carrying) {
            close(&mut swing, issues);
        }
        let Some(q) = angles_rad(f) else { continue };
        let Ok(sag) = super::sag::frame_sag(robot, &f.stance, &q) else {
            continue;
        };
        let s = summary.get_or_insert(SagSummary {
            min_clearance: None,
            required_clearance_mm: table.min_swing_clearance_mm,
            max_drop: (f64::NEG_INFINITY, f.index),
            max_tilt: (f64::NEG_INFINITY, f.index),
            max_deflection: (f64::NEG_INFINITY, f.index, LegId::FrontRight, 1),
        });
        let drop = -table.stance_height_mm - sag.floor.body_height_mm();
        if drop > s.max_drop.0 {
            s.max_drop = (drop, f.index);
        }
        if sag.floor.tilt_deg() > s.max_tilt.0 {
            s.max_tilt = (sag.floor.tilt_deg(), f.index);
        }
        for leg in LegId::ALL {
            for j in 0..3 {
                let d = rad_to_deg(sag.deflection_rad[leg.index()][j].abs());
                if d > s.max_deflection.0 {
                    s.max_deflection = (d, f.index, leg, j + 1);
                }
            }
        }
        if let Some(leg) = carrying {
            let mm = sag.clearance_mm(leg);
            let planned = f.feet_body_mm[leg.index()].z - table.stance_height_mm;
            if swing.is_none_or(|w| mm < w.0) {
                swing = Some((mm, planned, f.index, leg));
            }
            if s.min_clearance.is_none_or(|w| mm < w.0) {
                s.min_clearance = Some((mm, planned, f.index, leg));
            }
        }
    }
    close(&mut swing, issues);
    summary
}

/// The zero-moment point of every frame ([`super::zmp`]) and its margin in
/// the frame's support polygon, against the required margin; returns the
/// smallest margin and its frame.
fn check_zmp(
    robot: &Robot,
    table: &GaitTable,
    pairs: &[(TableFrame, &TableFrame)],
    cycle: bool,
    issues: &mut Vec<Issue>,
) -> (f64, usize) {
    let period_s = table.frame_period_ms / 1000.0;
    let mut accel_of = vec![Vector3::zeros(); table.frames.len()];
    let com_body = &robot.body.com_body_mm;
    let com_of = |f: &TableFrame| world_from_body(&f.body_world_mm, f.body_yaw_rad, com_body);
    for ((fa, fb), (gb, gc)) in step_pairs(pairs, cycle) {
        if let Some(slot) = accel_of.get_mut(fb.index) {
            // The second frame of the later pair, moved into the earlier
            // pair's world.
            *slot = if table.turn.is_none() {
                // The body's acceleration is the CoM's: it does not turn.
                let fc = fb.body_world_mm + (gc.body_world_mm - gb.body_world_mm);
                super::zmp::body_accel_mm_s2(&fa.body_world_mm, &fb.body_world_mm, &fc, period_s)
            } else {
                let gc_in_gb = body_from_world(&gb.body_world_mm, gb.body_yaw_rad, &com_of(gc));
                let fc = world_from_body(&fb.body_world_mm, fb.body_yaw_rad, &gc_in_gb);
                super::zmp::body_accel_mm_s2(&com_of(fa), &com_of(fb), &fc, period_s)
            };
        }
    }
    let mut min = (f64::INFINITY, 0);
    for f in &table.frames {
        // The feet on the ground: the stance feet, and a swing foot from
        // the frame it touches down (the last frame of its place), which
        // bears load while the body starts its next move.
        let support: Vec<Point2<f64>> = (0..4)
            .filter(|&i| f.stance[i] || f.feet_world_mm[i].z.abs() <= POSITION_TOLERANCE_MM)
            .map(|i| f.feet_world_mm[i].xy())
            .collect();
        let com = com_of(f);
        let zmp = super::zmp::zmp_world_mm(&com, &accel_of[f.index]);
        let margin = stability_margin(&support, &zmp);
        if margin < min.0 {
            min = (margin, f.index);
        }
        if margin < table.required_margin_mm {
            issues.push(Issue {
                kind: IssueKind::Zmp,
                frame: Some(f.index),
                leg: f.swing_leg,
                message: format!(
                    "zero-moment point margin {:.1} mm in {}{} is below the required {:.1} mm (body acceleration {:.0} mm/s^2)",
                    margin,
                    f.phase.name(),
                    f.swing_leg.map(|l| format!(" of {l}")).unwrap_or_default(),
                    table.required_margin_mm,
                    accel_of[f.index].xy().norm()
                ),
            });
        }
    }
    min
}

/// Each leg swings once per cycle, by exactly one stride along the travel
/// direction (or one turn about the turning centre): its foot leaves from
/// where it stood and lands where it then stands.
fn check_strides(table: &GaitTable, issues: &mut Vec<Issue>) {
    let n = table.frames.len();
    let d = Vector3::new(table.direction_body.x, table.direction_body.y, 0.0);
    for leg in LegId::ALL {
        let i = leg.index();
        let swing: Vec<usize> = (0..n).filter(|&k| !table.frames[k].stance[i]).collect();
        let (Some(&first), Some(&last)) = (swing.first(), swing.last()) else {
            issues.push(Issue {
                kind: IssueKind::Stride,
                frame: None,
                leg: Some(leg),
                message: "the leg never swings".to_string(),
            });
            continue;
        };
        if last - first + 1 != swing.len() {
            issues.push(Issue {
                kind: IssueKind::Stride,
                frame: Some(first),
                leg: Some(leg),
                message: "the leg swings more than once per cycle".to_string(),
            });
            continue;
        }
        let before = if first == 0 {
            table.point_cycles_on(&table.frames[n - 1].feet_world_mm[i], -1.0)
        } else {
            table.frames[first - 1].feet_world_mm[i]
        };
        let after: Point3<f64> = table.frames[last].feet_world_mm[i];
        let travel = after - before;
        let miss = (after - table.point_cycles_on(&before, 1.0)).norm();
        if miss > POSITION_TOLERANCE_MM {
            let message = match (table.turn, table.turn_centre_world_mm()) {
                (Some(t), Some(c)) => {
                    let (a, b) = (before.xy() - c, after.xy() - c);
                    // The signed angle from a to b, in (-180, 180] deg.
                    let turned = a.perp(&b).atan2(a.dot(&b));
                    format!(
                        "the swing turns the foot {:.3} deg about the turning centre, the turn is {:.3} deg (off by {miss:.3e} mm)",
                        rad_to_deg(turned),
                        rad_to_deg(t.angle_rad)
                    )
                }
                _ => format!(
                    "the swing moves the foot {:.3} mm along the travel direction, the stride is {:.3} mm (off by {miss:.3e} mm)",
                    travel.dot(&d),
                    table.stride_mm
                ),
            };
            issues.push(Issue {
                kind: IssueKind::Stride,
                frame: Some(last),
                leg: Some(leg),
                message,
            });
        }
    }
}

/// The static stability margin of every frame, recomputed from its stance
/// feet and the centre of mass (the table's stored margin must agree),
/// against the required one.
fn check_margins(robot: &Robot, table: &GaitTable, issues: &mut Vec<Issue>) {
    for f in &table.frames {
        let support: Vec<Point2<f64>> = (0..4)
            .filter(|&i| f.stance[i])
            .map(|i| f.feet_world_mm[i].xy())
            .collect();
        let com = world_from_body(&f.body_world_mm, f.body_yaw_rad, &robot.body.com_body_mm).xy();
        let margin = stability_margin(&support, &com);
        if (margin - f.stability_margin_mm).abs() > MARGIN_TOLERANCE_MM
            || !f.stability_margin_mm.is_finite()
        {
            issues.push(Issue {
                kind: IssueKind::Margin,
                frame: Some(f.index),
                leg: f.swing_leg,
                message: format!(
                    "the table's stability margin {:.3} mm differs from the {margin:.3} mm of its stance feet and centre of mass",
                    f.stability_margin_mm
                ),
            });
        }
        if margin < table.required_margin_mm {
            issues.push(Issue {
                kind: IssueKind::Margin,
                frame: Some(f.index),
                leg: f.swing_leg,
                message: format!(
                    "stability margin {:.1} mm in {}{} is below the required {:.1} mm",
                    margin,
                    f.phase.name(),
                    f.swing_leg.map(|l| format!(" of {l}")).unwrap_or_default(),
                    table.required_margin_mm
                ),
            });
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn load(fraction: f64, limit_fraction: f64, frame: usize) -> ServoLoadPeak {
        ServoLoadPeak {
            fraction,
            limit_fraction,
            torque_nm: fraction,
            stall_torque_nm: 1.0,
            frame,
            leg: LegId::FrontRight,
            joint: 2,
        }
    }

    #[test]
    fn the_peak_load_is_the_one_nearest_its_own_allowance() {
        // A holds 40 % of its stall torque against an allowance of 50 %
        // (uses 0.8 of it); B holds more torque, 50 %, but may hold all of
        // it (uses 0.5). The peak is A, though B's fraction is larger.
        let a = load(0.4, 0.5, 7);
        let b = load(0.5, 1.0, 9);
        assert_eq!(a.used(), 0.8);
        assert_eq!(b.used(), 0.5);
        assert_eq!(most_used([b, a]), Some(a));
        assert_eq!(most_used([a, b]), Some(a));
        // On a tie the first one stays.
        let c = load(0.4, 0.5, 11);
        assert_eq!(most_used([a, c]).map(|p| p.frame), Some(7));
        assert_eq!(most_used(std::iter::empty()), None);
    }
}
