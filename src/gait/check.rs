//! Checks of a planned gait table: reach, joint limits, FK consistency,
//! slip, stride, stability margin, joint speed and joint step.
//!
//! Every issue names the frame and leg. A table with no issues is safe to
//! export as far as statics and kinematics go.

use std::fmt;

use nalgebra::{Point2, Point3, Vector3};

use super::stability::stability_margin;

use crate::kinematics::{IkError, Reason, foot_leg, solve_leg};
use crate::robot::{LegId, Robot};
use crate::table::{GaitTable, TableFrame};
use crate::units::rad_to_deg;

/// Tolerance for positions that must agree exactly (mm).
pub const POSITION_TOLERANCE_MM: f64 = 1e-9;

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
    /// A joint moves faster than the robot's `max_speed_deg_s`.
    JointSpeed,
    /// A joint jumps more than `max_joint_step_deg` between frames.
    JointStep,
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
            IssueKind::JointSpeed => "speed",
            IssueKind::JointStep => "step",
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
    /// Highest joint speed (°/s) and where: frame, leg, joint 1..=3.
    pub max_joint_speed: (f64, usize, LegId, usize),
    /// The most loaded servo by statics ([`super::statics`]), over the
    /// frames that stand (three or four feet down, every angle known);
    /// `None` when none does. Reported, not yet a check (issue 15).
    pub max_servo_load: Option<ServoLoadPeak>,
}

/// The largest static servo torque of a table, against its stall torque.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ServoLoadPeak {
    /// |torque| / stall torque.
    pub fraction: f64,
    /// |torque| (N·m).
    pub torque_nm: f64,
    /// Frame index.
    pub frame: usize,
    /// The leg.
    pub leg: LegId,
    /// Joint 1..=3.
    pub joint: usize,
}

/// The most loaded servo of `table`'s frames (see [`CheckReport::max_servo_load`]).
pub fn max_servo_load(robot: &Robot, table: &GaitTable) -> Option<ServoLoadPeak> {
    let mut peak: Option<ServoLoadPeak> = None;
    for f in &table.frames {
        let Some(q) = f.joints_rad.iter().copied().collect::<Option<Vec<_>>>() else {
            continue;
        };
        let q = [q[0], q[1], q[2], q[3]];
        let Ok(load) = super::statics::frame_load(robot, &f.feet_body_mm, &f.stance, &q) else {
            continue;
        };
        let (leg, joint, fraction) = load.worst_fraction(robot);
        if peak.is_none_or(|p| fraction > p.fraction) {
            peak = Some(ServoLoadPeak {
                fraction,
                torque_nm: load.torques_nm[leg.index()][joint - 1].abs(),
                frame: f.index,
                leg,
                joint,
            });
        }
    }
    peak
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
    let d = Vector3::new(table.direction_body.x, table.direction_body.y, 0.0);
    let shift = d * table.stride_mm;
    // Consecutive frames, including the wrap from the last frame to the
    // first frame of the next cycle (one stride on).
    let pairs: Vec<(TableFrame, &TableFrame)> = (0..n)
        .map(|k| {
            if k + 1 < n {
                (table.frames[k].clone(), &table.frames[k + 1])
            } else {
                (shifted(&table.frames[k], -shift), &table.frames[0])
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
        pairs.push((shifted(from_end, start - from_end.body_world_mm), first));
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
    if cycle {
        check_strides(table, &mut issues);
    }
    check_margins(robot, table, &mut issues);
    issues.sort_by_key(|i| (i.kind, i.frame, i.leg));
    CheckReport {
        issues,
        min_margin: table.min_margin(),
        max_servo_load: max_servo_load(robot, table),
        max_joint_speed,
    }
}

/// Reach, limits and FK consistency of one frame's joint angles.
fn check_joints(robot: &Robot, table: &GaitTable, f: &TableFrame, issues: &mut Vec<Issue>) {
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
        let err = (foot_leg(l, &q) - target).norm();
        if err > POSITION_TOLERANCE_MM {
            issues.push(Issue {
                kind: IssueKind::FkMismatch,
                frame: Some(f.index),
                leg: Some(leg),
                message: format!("FK of the joint angles is {err:.3e} mm off the foot"),
            });
        }
        for (j, (limits, qj)) in l.limits.iter().zip(q).enumerate() {
            if !limits.contains(qj) {
                issues.push(Issue {
                    kind: IssueKind::JointLimit,
                    frame: Some(f.index),
                    leg: Some(leg),
                    message: format!(
                        "{} = {:.3} deg outside its limits",
                        leg.joint_name(j + 1),
                        rad_to_deg(qj)
                    ),
                });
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

/// Each leg swings once per cycle, by exactly one stride along the travel
/// direction: its foot leaves from where it stood and lands where it then
/// stands.
fn check_strides(table: &GaitTable, issues: &mut Vec<Issue>) {
    let n = table.frames.len();
    let d = Vector3::new(table.direction_body.x, table.direction_body.y, 0.0);
    let shift = d * table.stride_mm;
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
            table.frames[n - 1].feet_world_mm[i] - shift
        } else {
            table.frames[first - 1].feet_world_mm[i]
        };
        let after: Point3<f64> = table.frames[last].feet_world_mm[i];
        let travel = after - before;
        let miss = (travel - shift).norm();
        if miss > POSITION_TOLERANCE_MM {
            issues.push(Issue {
                kind: IssueKind::Stride,
                frame: Some(last),
                leg: Some(leg),
                message: format!(
                    "the swing moves the foot {:.3} mm along the travel direction, the stride is {:.3} mm (off by {miss:.3e} mm)",
                    travel.dot(&d),
                    table.stride_mm
                ),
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
        let com = f.body_world_mm.xy() + robot.body.com_body_mm.coords.xy();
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
