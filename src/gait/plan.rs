//! Gait spec → gait table: reach segments, the reach-fraction rule, the
//! common stride, key poses with body sway, and the interpolated frames.
//!
//! The plan is made in the world frame: stance feet are fixed points on the
//! ground (z = 0) and the body moves, so stance feet cannot slip by
//! construction; the checks verify it anyway. Joint angles are the IK of the
//! body-frame feet of every frame.
//!
//! The steps of [`plan`], each a function here: [`stride_plan`] (each
//! leg's reach segment, its outer part, the common stride), the start pose,
//! the key poses of the cycle (with the sway of [`super::sway`] before each
//! lift), and [`interpolate`] (the frames between key poses, with IK).
//! Transitions between gaits reuse the same pieces ([`super::transition`]).

use nalgebra::{Point2, Point3, Vector2, Vector3};

use super::stability::stability_margin;
use super::sway::sway_offset;
use super::turn::{
    CycleTurn, PlanarPose, arc_plan, body_from_world, rotated_about, world_from_body,
};
use super::{GaitSpec, NeutralRule, PushStyle, ServoTiming, Timing};
use crate::kinematics::{joint_frames_leg, solve_leg};
use crate::reach::{ReachError, reach_segment};
use crate::robot::{Knee, LegId, Robot};
use crate::table::{GaitTable, LegReach, Phase, TableFrame, UsedPart};

/// Why no table could be planned at all.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlanError {
    /// A leg's neutral foot position is not reachable at the stance height.
    #[error("gait '{gait}': {source}; change stance_height_mm or the neutral foot positions")]
    Reach {
        /// Gait name.
        gait: String,
        /// The reach failure.
        source: Box<ReachError>,
    },
    /// Two gaits cannot be joined by a transition.
    #[error("transition from '{from}' to '{to}': {why}")]
    Transition {
        /// The gait the transition leaves.
        from: String,
        /// The gait it enters.
        to: String,
        /// Why not.
        why: String,
    },
    /// A leg's reach arc about the turning centre is too short for a turn.
    #[error(
        "gait '{gait}': {leg} cannot move about the turning centre at this stance height (reach arc {length_mm:.3} mm, less than twice reach_clearance_mm)"
    )]
    NoTurn {
        /// Gait name.
        gait: String,
        /// The leg.
        leg: LegId,
        /// Its arc length (mm).
        length_mm: f64,
    },
    /// A leg's reachable segment along the travel direction has no length.
    #[error(
        "gait '{gait}': {leg} cannot move along the travel direction at this stance height (reachable segment {length_mm:.3} mm, less than twice reach_clearance_mm)"
    )]
    NoStride {
        /// Gait name.
        gait: String,
        /// The leg.
        leg: LegId,
        /// Its segment length (mm).
        length_mm: f64,
    },
}

/// A moment of the plan: body and feet in the world frame, and the body's
/// yaw (rad; 0 except in turning gaits).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Pose {
    pub(super) body: Point3<f64>,
    pub(super) yaw: f64,
    pub(super) feet: [Point3<f64>; 4],
}

impl Pose {
    /// The world point `p` in this pose's body frame.
    pub(super) fn in_body(&self, body: &Point3<f64>, p: &Point3<f64>) -> Point3<f64> {
        body_from_world(body, self.yaw, p)
    }

    /// The body's pose in the ground plane.
    fn planar(&self) -> PlanarPose {
        PlanarPose {
            origin_world_mm: self.body,
            yaw_rad: self.yaw,
        }
    }
}

/// The body's motion over one cycle: along the travel direction by the
/// stride, or turned about the turning centre.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum CycleMotion {
    /// One stride (mm) along the unit direction (world = body frame at the
    /// start).
    Straight {
        /// The travel direction.
        d3: Vector3<f64>,
        /// The stride (mm).
        stride: f64,
    },
    /// A turn.
    Turn(CycleTurn),
}

impl CycleMotion {
    /// Where a foot standing at `foot` (world) lands when it swings: where
    /// the cycle's motion, from the start pose `start`, takes it.
    fn landing(&self, start: &Pose, foot: &Point3<f64>) -> Point3<f64> {
        match self {
            CycleMotion::Straight { d3, stride } => foot + d3 * *stride,
            CycleMotion::Turn(t) => rotated_about(
                foot,
                &t.centre_world_mm(&start.body, start.yaw),
                t.angle_rad,
            ),
        }
    }

    /// `pose` with its body moved by a quarter of the cycle's motion.
    fn pushed_quarter(&self, pose: &Pose) -> Pose {
        match self {
            CycleMotion::Straight { d3, stride } => Pose {
                body: pose.body + d3 * (stride / 4.0),
                ..*pose
            },
            CycleMotion::Turn(t) => {
                let p = t.advance(pose.planar(), 0.25);
                Pose {
                    body: p.origin_world_mm,
                    yaw: p.yaw_rad,
                    ..*pose
                }
            }
        }
    }

    /// `pose`'s feet with its body where the whole cycle takes `start`'s.
    fn cycle_end(&self, start: &Pose, pose: &Pose) -> Pose {
        match self {
            CycleMotion::Straight { d3, stride } => Pose {
                body: start.body + d3 * *stride,
                ..*pose
            },
            CycleMotion::Turn(t) => {
                let p = t.advance(start.planar(), 1.0);
                Pose {
                    body: p.origin_world_mm,
                    yaw: p.yaw_rad,
                    ..*pose
                }
            }
        }
    }
}

/// A stretch of the plan between two poses.
#[derive(Clone)]
pub(super) struct Segment {
    pub(super) phase: Phase,
    pub(super) leg: Option<LegId>,
    pub(super) frames: u32,
    pub(super) ease: Ease,
    pub(super) from: Pose,
    pub(super) to: Pose,
}

impl Segment {
    /// The pose at the fraction `s` of the way: body, yaw and feet each
    /// interpolated linearly.
    pub(super) fn pose_at(&self, s: f64) -> Pose {
        Pose {
            body: lerp(&self.from.body, &self.to.body, s),
            yaw: self.from.yaw + (self.to.yaw - self.from.yaw) * s,
            feet: [0, 1, 2, 3].map(|n| lerp(&self.from.feet[n], &self.to.feet[n], s)),
        }
    }
}

/// Smooth 0 → 1 with zero slope at both ends (3s² − 2s³).
fn smoothstep(s: f64) -> f64 {
    s * s * (3.0 - 2.0 * s)
}

/// How a segment moves from its first pose to its last: the fraction of
/// the way done at a fraction of its time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum Ease {
    /// Smoothstep: zero speed and smooth at both ends; its peak speed is
    /// 1.5 times the mean. Every uniformly timed gait uses it.
    Smoothstep,
    /// Constant acceleration for the fraction `r` (0 < r ≤ ½) of the time
    /// at each end and constant speed between: peak speed `1/(1 − r)`
    /// times the mean. Servo timing may choose it.
    Trapezoid(f64),
}

impl Ease {
    /// The candidates servo timing tries, gentlest first.
    const SERVO_CANDIDATES: [Ease; 6] = [
        Ease::Smoothstep,
        Ease::Trapezoid(0.5),
        Ease::Trapezoid(0.4),
        Ease::Trapezoid(0.3),
        Ease::Trapezoid(0.2),
        Ease::Trapezoid(0.1),
    ];

    /// The fraction of the way at the fraction `u` of the time, 0 → 1.
    pub(super) fn at(self, u: f64) -> f64 {
        match self {
            Ease::Smoothstep => smoothstep(u),
            Ease::Trapezoid(r) => {
                let peak = 1.0 / (1.0 - r);
                if u < r {
                    peak * u * u / (2.0 * r)
                } else if u <= 1.0 - r {
                    peak * (u - 0.5 * r)
                } else {
                    1.0 - peak * (1.0 - u) * (1.0 - u) / (2.0 * r)
                }
            }
        }
    }
}

pub(super) fn lerp(a: &Point3<f64>, b: &Point3<f64>, s: f64) -> Point3<f64> {
    a + (b - a) * s
}

/// The planner's note on the first sway of the cycle that falls short of
/// the required margin, found without planning the rest: a quick test of
/// whether [`plan`]'s table would carry a `plan` issue
/// ([`super::tune::screen`]). `None` when every sway reaches the margin,
/// or the gait does not sway.
pub fn first_sway_shortfall(robot: &Robot, spec: &GaitSpec) -> Result<Option<String>, PlanError> {
    let knee = spec.knee.unwrap_or(robot.default_knee);
    let (reach, _, motion) = motion_plan(robot, spec, knee)?;
    let start = start_pose(spec, &reach, &motion);
    let (_, notes) = cycle_segments(robot, knee, spec, start, &motion, true);
    Ok(notes.into_iter().next())
}

/// Plans one cycle of the gait on the robot.
pub fn plan(robot: &Robot, spec: &GaitSpec) -> Result<GaitTable, PlanError> {
    let knee = spec.knee.unwrap_or(robot.default_knee);
    let d = spec.direction.unit_body;
    let (reach, stride, motion) = motion_plan(robot, spec, knee)?;
    let start = start_pose(spec, &reach, &motion);
    let (mut segments, notes) = cycle_segments(robot, knee, spec, start, &motion, false);
    let (period, cycle_time_ms) = match spec.timing {
        Timing::Uniform { cycle_time_ms } => {
            let total: u32 = segments.iter().map(|s| s.frames).sum();
            (cycle_time_ms / f64::from(total), cycle_time_ms)
        }
        Timing::Servo(timing) => {
            servo_frames(robot, knee, spec, &timing, &mut segments);
            if let Some(floor) = timing.min_cycle_time_ms {
                stretch_to(&mut segments, floor, timing.frame_period_ms);
            }
            let total: u32 = segments.iter().map(|s| s.frames).sum();
            (
                timing.frame_period_ms,
                f64::from(total) * timing.frame_period_ms,
            )
        }
    };
    let mut frames = interpolate(robot, knee, &segments, period);
    let mut notes = notes;
    if spec.sag_compensation {
        notes.extend(compensate_frames(robot, spec, &mut frames));
    }
    Ok(GaitTable {
        robot_name: robot.name.clone(),
        gait_name: spec.name.clone(),
        direction_name: spec.direction.name.map(|n| n.name().to_string()),
        direction_body: d,
        swing_order: spec.swing_order,
        reach_fraction: spec.reach_fraction,
        reach_clearance_mm: spec.reach_clearance_mm,
        stride_mm: stride,
        stance_height_mm: spec.stance_height_mm,
        lift_height_mm: spec.lift_height_mm,
        push: spec.push,
        sway: spec.sway,
        knee,
        cycle_time_ms,
        frame_period_ms: period,
        required_margin_mm: spec.min_stability_margin_mm,
        max_joint_step_deg: spec.max_joint_step_deg,
        min_swing_clearance_mm: spec.min_swing_clearance_mm,
        turn: match motion {
            CycleMotion::Straight { .. } => None,
            CycleMotion::Turn(t) => Some(t),
        },
        reach,
        frames,
        notes,
    })
}

/// The reach of every leg, the stride (mm: the body origin's travel per
/// cycle) and the cycle's motion: [`stride_plan`] for a straight gait,
/// [`arc_plan`] for a turning one.
fn motion_plan(
    robot: &Robot,
    spec: &GaitSpec,
    knee: Knee,
) -> Result<([LegReach; 4], f64, CycleMotion), PlanError> {
    match &spec.turn {
        None => {
            let (reach, stride) = stride_plan(robot, spec, knee)?;
            let d = spec.direction.unit_body;
            let d3 = Vector3::new(d.x, d.y, 0.0);
            Ok((reach, stride, CycleMotion::Straight { d3, stride }))
        }
        Some(turn) => {
            let neutral = neutral_feet(robot, spec);
            let (reach, t) = arc_plan(robot, spec, turn, &neutral, knee)?;
            let stride = t.arc_mm(t.centre_body_mm.coords.norm());
            Ok((reach, stride, CycleMotion::Turn(t)))
        }
    }
}

/// The neutral foot of every leg at the stance height (body frame).
fn neutral_feet(robot: &Robot, spec: &GaitSpec) -> [Point3<f64>; 4] {
    let z = spec.stance_height_mm;
    LegId::ALL.map(|leg| match spec.neutral {
        NeutralRule::Robot => robot.leg(leg).neutral_foot_body(z),
        NeutralRule::ReachMm(r) => {
            let l = robot.leg(leg);
            let (s, c) = l.mount.yaw_rad.sin_cos();
            Point3::new(l.mount.x_mm + r * c, l.mount.y_mm + r * s, z)
        }
        NeutralRule::FeetBody(p) => Point3::new(p[leg.index()].x, p[leg.index()].y, z),
    })
}

/// Each leg's reach segment through its neutral foot along the travel
/// direction, the `reach_fraction` part on the leg's outer side (after
/// `reach_clearance_mm` from both ends), and the stride: the shortest of
/// those parts, which every leg then uses, centred in its part.
pub fn stride_plan(
    robot: &Robot,
    spec: &GaitSpec,
    knee: Knee,
) -> Result<([LegReach; 4], f64), PlanError> {
    let d = spec.direction.unit_body;
    let d3 = Vector3::new(d.x, d.y, 0.0);
    let neutral = neutral_feet(robot, spec);
    let mut segments = Vec::with_capacity(4);
    for leg in LegId::ALL {
        let seg = reach_segment(robot, leg, neutral[leg.index()], d3, knee).map_err(|source| {
            PlanError::Reach {
                gait: spec.name.clone(),
                source: Box::new(source),
            }
        })?;
        if seg.length_mm() - 2.0 * spec.reach_clearance_mm <= 1e-6 {
            return Err(PlanError::NoStride {
                gait: spec.name.clone(),
                leg,
                length_mm: seg.length_mm(),
            });
        }
        segments.push(seg);
    }
    let f = spec.reach_fraction;
    let used: Vec<(f64, f64, bool)> = segments
        .iter()
        .map(|seg| {
            let outer_is_end = seg.through_body.coords.xy().dot(&d) >= 0.0;
            let c = spec.reach_clearance_mm;
            let (lo, hi) = (seg.t_start_mm + c, seg.t_end_mm - c);
            let u = f * (hi - lo).max(0.0);
            if outer_is_end {
                (hi - u, hi, true)
            } else {
                (lo, lo + u, false)
            }
        })
        .collect();
    let stride = used
        .iter()
        .map(|(a, b, _)| b - a)
        .fold(f64::INFINITY, f64::min);
    let reach: [LegReach; 4] = LegId::ALL.map(|leg| {
        let seg = &segments[leg.index()];
        let (a, b, outer_is_end) = used[leg.index()];
        let mid = 0.5 * (a + b);
        LegReach {
            leg,
            neutral_body_mm: seg.through_body,
            segment_start_mm: seg.start_body(),
            segment_end_mm: seg.end_body(),
            used_start_mm: seg.point_at(a),
            used_end_mm: seg.point_at(b),
            stroke_back_mm: seg.point_at(mid - 0.5 * stride),
            stroke_front_mm: seg.point_at(mid + 0.5 * stride),
            used_part: if outer_is_end {
                UsedPart::Leading
            } else {
                UsedPart::Trailing
            },
        }
    });
    Ok((reach, stride))
}

/// The start pose: the body over the origin at the stance height, the feet
/// at the back of their strokes (single push), or staggered by a quarter
/// stride per place in the swing order (shared push).
fn start_pose(spec: &GaitSpec, reach: &[LegReach; 4], motion: &CycleMotion) -> Pose {
    let order_pos = |leg: LegId| spec.swing_order.iter().position(|&l| l == leg).unwrap_or(0);
    let body0 = Point3::new(0.0, 0.0, -spec.stance_height_mm);
    let feet = LegId::ALL.map(|leg| {
        let back = reach[leg.index()].stroke_back_mm;
        let staggered = match spec.push {
            PushStyle::Single => 0.0,
            PushStyle::Shared => order_pos(leg) as f64,
        };
        match motion {
            CycleMotion::Straight { d3, stride } => {
                body0 + (back.coords + d3 * (staggered * stride / 4.0))
            }
            CycleMotion::Turn(t) => {
                let c = t.centre_body_mm;
                body0 + rotated_about(&back, &c, staggered * t.angle_rad / 4.0).coords
            }
        }
    });
    Pose {
        body: body0,
        yaw: 0.0,
        feet,
    }
}

/// The frames of one swing of `leg` from `pose` to `landing`: lift, carry
/// and place (`swing_frames` in all, a quarter each for lift and place).
pub(super) fn swing_segments(
    pose: Pose,
    leg: LegId,
    landing: Point3<f64>,
    lift_height_mm: f64,
    swing_frames: u32,
) -> ([Segment; 3], Pose) {
    let i = leg.index();
    let n_lift = (swing_frames / 4).max(1);
    let n_carry = swing_frames - 2 * n_lift;
    let lift = Vector3::new(0.0, 0.0, lift_height_mm);
    let mut up = pose;
    up.feet[i] += lift;
    let mut over = up;
    over.feet[i] = landing + lift;
    let mut down = over;
    down.feet[i] = landing;
    let seg = |phase, frames, from, to| Segment {
        phase,
        leg: Some(leg),
        frames,
        ease: Ease::Smoothstep,
        from,
        to,
    };
    (
        [
            seg(Phase::Lift, n_lift, pose, up),
            seg(Phase::Carry, n_carry, up, over),
            seg(Phase::Place, n_lift, over, down),
        ],
        down,
    )
}

/// The key poses of one cycle as segments: per leg in the swing order a
/// sway (when the gait sways and the support needs it), the swing, and a
/// push (after every swing when the push is shared, else after the last);
/// with the planner's notes on any sway that falls short (with
/// `stop_at_shortfall`, the segments up to the first such sway and its
/// note).
fn cycle_segments(
    robot: &Robot,
    knee: Knee,
    spec: &GaitSpec,
    start: Pose,
    motion: &CycleMotion,
    stop_at_shortfall: bool,
) -> (Vec<Segment>, Vec<String>) {
    let mut notes = Vec::new();
    let mut plan: Vec<Segment> = Vec::new();
    let mut pose = start;
    for (k, &leg) in spec.swing_order.iter().enumerate() {
        let landing = motion.landing(&start, &pose.feet[leg.index()]);
        if spec.sway {
            let sway = sway_offset(robot, knee, spec, &pose, leg, &landing);
            if let Some(note) = sway.shortfall {
                notes.push(note);
                if stop_at_shortfall {
                    return (plan, notes);
                }
            }
            if sway.offset != Vector2::zeros() {
                let mut to = pose;
                to.body += Vector3::new(sway.offset.x, sway.offset.y, 0.0);
                plan.push(Segment {
                    phase: Phase::Sway,
                    leg: None,
                    frames: spec.frames.sway,
                    ease: Ease::Smoothstep,
                    from: pose,
                    to,
                });
                pose = to;
            }
        }
        let (swing, down) =
            swing_segments(pose, leg, landing, spec.lift_height_mm, spec.frames.swing);
        plan.extend(swing);
        pose = down;
        let push_to = match (spec.push, k) {
            (_, 3) => Some(motion.cycle_end(&start, &pose)),
            (PushStyle::Shared, _) => Some(motion.pushed_quarter(&pose)),
            (PushStyle::Single, _) => None,
        };
        if let Some(to) = push_to {
            plan.push(Segment {
                phase: Phase::Push,
                leg: None,
                frames: spec.frames.push,
                ease: Ease::Smoothstep,
                from: pose,
                to,
            });
            pose = to;
        }
    }
    (plan, notes)
}

/// The most frames servo timing gives one stretch (at 20 ms, 12 s): 20
/// stretches of 600 keep a cycle within the 12 000 frames of uniform timing.
const MAX_SEGMENT_FRAMES: u32 = 600;

/// Servo timing: gives each segment the fewest frames (at least the
/// `frames` it has, the gait file's floor) at which, with the frames
/// `timing.frame_period_ms` apart and the segment eased by smoothstep or
/// by a trapezoid of speed (whichever needs fewer frames), every joint
/// keeps within `timing.limit_fraction` of its servo limits:
///
/// - speed: each step `|q[k] − q[k−1]| ≤ f · max_speed · P`, and at most
///   the gait's `max_joint_step_deg`;
/// - acceleration: each second difference inside the segment
///   `|q[k+1] − 2q[k] + q[k−1]| ≤ f · max_accel · P²`, and its first and
///   last steps at most half that, so that the second difference across a
///   seam between two segments, the difference of those two steps, stays
///   within the limit too.
///
/// The search starts at the floor, jumps by the ratio of the worst joint
/// to its limit (speeds scale as 1/n, accelerations as 1/n²) until the
/// segment fits, then steps back while one frame fewer still fits. Feet
/// out of reach are skipped here (the checks report them).
pub(super) fn servo_frames(
    robot: &Robot,
    knee: Knee,
    spec: &GaitSpec,
    timing: &ServoTiming,
    segments: &mut [Segment],
) {
    for seg in segments.iter_mut() {
        let floor = seg.frames.clamp(1, MAX_SEGMENT_FRAMES);
        let mut best: Option<(u32, Ease)> = None;
        for ease in Ease::SERVO_CANDIDATES {
            let candidate = Segment {
                ease,
                ..seg.clone()
            };
            let n = fewest_frames(robot, knee, spec, timing, &candidate, floor);
            if best.is_none_or(|(m, _)| n < m) {
                best = Some((n, ease));
            }
        }
        if let Some((n, ease)) = best {
            seg.frames = n;
            seg.ease = ease;
        }
    }
}

/// The fewest frames, at least `floor`, at which `seg` fits the limits of
/// [`servo_frames`] (or [`MAX_SEGMENT_FRAMES`] when none does).
fn fewest_frames(
    robot: &Robot,
    knee: Knee,
    spec: &GaitSpec,
    timing: &ServoTiming,
    seg: &Segment,
    floor: u32,
) -> u32 {
    let fits = |n: u32| worst_ratio(robot, knee, spec, timing, seg, n);
    let mut n = floor;
    let mut ratio = fits(n);
    while ratio > 1.0 && n < MAX_SEGMENT_FRAMES {
        let jump = (f64::from(n) * ratio)
            .ceil()
            .min(f64::from(MAX_SEGMENT_FRAMES)) as u32;
        n = jump.max(n + 1);
        ratio = fits(n);
    }
    while n > floor && fits(n - 1) <= 1.0 {
        n -= 1;
    }
    n
}

/// How far the segment played in `n` frames goes past the servo limits of
/// [`servo_frames`]: the worst joint's speed, step or end step over its
/// limit, or the square root of its acceleration over its limit (so that
/// `n · ratio` frames would fit); at most 1 when it fits.
fn worst_ratio(
    robot: &Robot,
    knee: Knee,
    spec: &GaitSpec,
    timing: &ServoTiming,
    seg: &Segment,
    n: u32,
) -> f64 {
    let p_s = timing.frame_period_ms / 1000.0;
    let f = timing.limit_fraction;
    let q: Vec<[Option<[f64; 3]>; 4]> = (0..=n)
        .map(|k| {
            let s = seg.ease.at(f64::from(k) / f64::from(n));
            let at = seg.pose_at(s);
            let feet = at.feet;
            let q = LegId::ALL.map(|leg| {
                let l = robot.leg(leg);
                let p = l.leg_from_body_point(&at.in_body(&at.body, &feet[leg.index()]));
                solve_leg(l, &p, knee).ok().map(|sol| sol.q_rad)
            });
            let q = match (spec.sag_compensation, q) {
                (true, [Some(a), Some(b), Some(c), Some(d)]) => {
                    let swing = seg.leg.map(|leg| {
                        let h = feet[leg.index()].z;
                        (leg, super::sag::swing_share(h, spec.lift_height_mm))
                    });
                    super::sag::compensated_rad(robot, swing, &[a, b, c, d])
                        .map(|c| c.map(Some))
                        .unwrap_or(q)
                }
                _ => q,
            };
            q.map(|q| q.map(|q| q.map(f64::to_degrees)))
        })
        .collect();
    let mut ratio: f64 = 0.0;
    let last = n as usize;
    for leg in LegId::ALL {
        let i = leg.index();
        let l = robot.leg(leg);
        for j in 0..3 {
            let v_max = f * l.max_speed_deg_s[j] * p_s;
            let a_max = f * l.dynamics[j].max_accel_deg_s2 * p_s * p_s;
            let step_max = spec.max_joint_step_deg;
            let angle = |k: usize| q[k][i].map(|a| a[j]);
            for k in 1..=last {
                let (Some(a), Some(b)) = (angle(k - 1), angle(k)) else {
                    continue;
                };
                let step = (b - a).abs();
                ratio = ratio.max(step / v_max).max(step / step_max);
                if k == 1 || k == last {
                    ratio = ratio.max((step / (0.5 * a_max)).sqrt());
                }
                if k < last {
                    if let Some(c) = angle(k + 1) {
                        ratio = ratio.max(((c - 2.0 * b + a).abs() / a_max).sqrt());
                    }
                }
            }
        }
    }
    ratio
}

/// Stretches the segments' frame counts in proportion so that the cycle
/// lasts at least `floor_ms` (`period_ms` per frame).
fn stretch_to(segments: &mut [Segment], floor_ms: f64, period_ms: f64) {
    let total: u32 = segments.iter().map(|s| s.frames).sum();
    let time = f64::from(total) * period_ms;
    if time >= floor_ms {
        return;
    }
    let scale = floor_ms / time;
    for seg in segments {
        seg.frames = ((f64::from(seg.frames) * scale).ceil() as u32).min(MAX_SEGMENT_FRAMES);
    }
}

/// The frames of a plan: each segment's poses eased by its [`Ease`], one frame
/// every `period_ms`, with the IK of every foot.
pub(super) fn interpolate(
    robot: &Robot,
    knee: Knee,
    segments: &[Segment],
    period_ms: f64,
) -> Vec<TableFrame> {
    let total: u32 = segments.iter().map(|s| s.frames).sum();
    let mut frames = Vec::with_capacity(total as usize);
    for seg in segments {
        for j in 1..=seg.frames {
            let s = seg.ease.at(f64::from(j) / f64::from(seg.frames));
            let Pose {
                body,
                yaw,
                feet: feet_world,
            } = seg.pose_at(s);
            let stance = LegId::ALL.map(|l| Some(l) != seg.leg);
            frames.push(make_frame(
                robot,
                knee,
                frames.len(),
                frames.len() as f64 * period_ms,
                seg.phase,
                seg.leg,
                stance,
                body,
                yaw,
                feet_world,
            ));
        }
    }
    frames
}

/// Sag compensation ([`super::sag::compensated_rad`]) of every frame: its
/// angles become the commands that settle at the planned pose, the swing
/// foot's share of the load by its height over `spec.lift_height_mm`.
/// Returns a note for each frame that cannot be compensated (left as
/// planned, so that the check fails it).
pub(super) fn compensate_frames(
    robot: &Robot,
    spec: &GaitSpec,
    frames: &mut [TableFrame],
) -> Vec<String> {
    let mut notes = Vec::new();
    for f in frames.iter_mut() {
        let [Some(a), Some(b), Some(c), Some(d)] = f.joints_rad else {
            continue;
        };
        let planned = [a, b, c, d];
        let swing = f.swing_leg.map(|leg| {
            let h = f.feet_world_mm[leg.index()].z;
            (leg, super::sag::swing_share(h, spec.lift_height_mm))
        });
        match super::sag::compensated_rad(robot, swing, &planned) {
            Ok(command) => {
                let mut offset = [[0.0; 3]; 4];
                for i in 0..4 {
                    for j in 0..3 {
                        offset[i][j] = command[i][j] - planned[i][j];
                    }
                }
                f.joints_rad = command.map(Some);
                f.sag_offset_rad = Some(offset);
            }
            Err(e) => notes.push(format!(
                "frame {}: no sag compensation ({e}); its angles are the planned ones",
                f.index
            )),
        }
    }
    notes
}

#[allow(clippy::too_many_arguments)]
fn make_frame(
    robot: &Robot,
    knee: Knee,
    index: usize,
    time_ms: f64,
    phase: Phase,
    swing_leg: Option<LegId>,
    stance: [bool; 4],
    body: Point3<f64>,
    yaw: f64,
    feet_world: [Point3<f64>; 4],
) -> TableFrame {
    let feet_body = feet_world.map(|p| body_from_world(&body, yaw, &p));
    let joints = LegId::ALL.map(|leg| {
        let l = robot.leg(leg);
        solve_leg(l, &l.leg_from_body_point(&feet_body[leg.index()]), knee)
            .ok()
            .map(|s| s.q_rad)
    });
    let skeleton = LegId::ALL.map(|leg| {
        let l = robot.leg(leg);
        joints[leg.index()].map(|q| {
            let [t1, t2, t3] = joint_frames_leg(l, &q);
            let at = |t: &nalgebra::Matrix4<f64>| {
                l.body_from_leg_point(&Point3::new(t[(0, 3)], t[(1, 3)], t[(2, 3)]))
            };
            [
                l.body_from_leg_point(&Point3::origin()),
                at(&t1),
                at(&t2),
                at(&t3),
            ]
        })
    });
    let support: Vec<Point2<f64>> = (0..4)
        .filter(|&n| stance[n])
        .map(|n| feet_world[n].xy())
        .collect();
    let com = world_from_body(&body, yaw, &robot.body.com_body_mm).xy();
    TableFrame {
        index,
        time_ms,
        phase,
        swing_leg,
        stance,
        body_world_mm: body,
        body_yaw_rad: yaw,
        feet_body_mm: feet_body,
        feet_world_mm: feet_world,
        joints_rad: joints,
        sag_offset_rad: None,
        stability_margin_mm: stability_margin(&support, &com),
        skeleton_body_mm: skeleton,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn example() -> (Robot, GaitSpec, ServoTiming) {
        let robot = crate::test_support::shipped_robot();
        let spec = crate::test_support::gait_file("docs/examples/forward-servo-timed.yaml");
        let Timing::Servo(timing) = spec.timing else {
            panic!("the example is servo-timed");
        };
        (robot, spec, timing)
    }

    /// The servo-timed example's segments as the gait file frames them,
    /// before servo timing.
    fn example_segments() -> (Robot, GaitSpec, ServoTiming, Vec<Segment>) {
        let (robot, spec, timing) = example();
        let knee = robot.default_knee;
        let (reach, _, motion) = motion_plan(&robot, &spec, knee).unwrap();
        let start = start_pose(&spec, &reach, &motion);
        let (segments, _) = cycle_segments(&robot, knee, &spec, start, &motion, false);
        (robot, spec, timing, segments)
    }

    #[test]
    fn the_trapezoid_runs_from_zero_to_one_continuously_at_its_peak_speed() {
        for r in [0.1, 0.25, 0.5] {
            let e = Ease::Trapezoid(r);
            assert_eq!(e.at(0.0), 0.0);
            assert!((e.at(1.0) - 1.0).abs() < 1e-15);
            assert!((e.at(0.5) - 0.5).abs() < 1e-15);
            let peak = 1.0 / (1.0 - r);
            let h = 1e-7;
            for u in [r, 1.0 - r] {
                // Continuous, and at the peak speed where the ramps meet the coast.
                assert!((e.at(u - 1e-12) - e.at(u + 1e-12)).abs() < 1e-10);
                let slope = (e.at(u + h) - e.at(u - h)) / (2.0 * h);
                assert!((slope - peak).abs() < 1e-6, "{r} {u} {slope}");
            }
            // Monotone.
            let mut last = 0.0;
            for k in 1..=1000 {
                let s = e.at(f64::from(k) / 1000.0);
                assert!(s >= last);
                last = s;
            }
        }
    }

    /// Each segment fits its limits, and with one frame fewer no ease fits.
    #[test]
    fn servo_timing_gives_each_segment_its_fewest_frames() {
        let (robot, spec, timing, mut segments) = example_segments();
        let knee = robot.default_knee;
        servo_frames(&robot, knee, &spec, &timing, &mut segments);
        assert_eq!(segments.len(), 20);
        for (k, seg) in segments.iter().enumerate() {
            let n = seg.frames;
            assert!(
                worst_ratio(&robot, knee, &spec, &timing, seg, n) <= 1.0,
                "segment {k}"
            );
            if n > 1 {
                for ease in Ease::SERVO_CANDIDATES {
                    let other = Segment {
                        ease,
                        ..seg.clone()
                    };
                    let r = worst_ratio(&robot, knee, &spec, &timing, &other, n - 1);
                    assert!(
                        r > 1.0,
                        "segment {k} fits in {} frames with {ease:?}",
                        n - 1
                    );
                }
            }
        }
    }

    /// A turning cycle moves the body about the turning centre, not about
    /// its own origin: a quarter of the angle for a push, the whole angle
    /// by the cycle's end (from the start pose, whatever the feet).
    #[test]
    fn a_turn_pushes_a_quarter_of_its_angle_and_ends_the_cycle_at_its_whole() {
        let t = CycleTurn {
            centre_body_mm: Point2::new(200.0, 50.0),
            angle_rad: 0.4,
        };
        let motion = CycleMotion::Turn(t);
        let feet = [0.0, 1.0, 2.0, 3.0].map(|k| Point3::new(10.0 * k, -5.0 * k, 0.0));
        let start = Pose {
            body: Point3::new(10.0, 20.0, 120.0),
            yaw: 0.3,
            feet,
        };
        let centre = t.centre_world_mm(&start.body, start.yaw);
        let quarter = motion.pushed_quarter(&start);
        let expected = rotated_about(&start.body, &centre, 0.1);
        assert!((quarter.body - expected).norm() < 1e-12, "{quarter:?}");
        assert!((quarter.body - start.body).norm() > 10.0);
        assert!((quarter.yaw - 0.4).abs() < 1e-15);
        assert_eq!(quarter.feet, feet);

        let later = Pose {
            body: Point3::new(-40.0, 7.0, 120.0),
            yaw: -0.2,
            feet: [Point3::new(1.0, 2.0, 0.0); 4],
        };
        let end = motion.cycle_end(&start, &later);
        let expected = rotated_about(&start.body, &centre, 0.4);
        assert!((end.body - expected).norm() < 1e-12, "{end:?}");
        assert!((end.yaw - 0.7).abs() < 1e-15);
        assert_eq!(end.feet, later.feet);
    }

    /// A segment's pose interpolates the yaw with the body and the feet.
    #[test]
    fn a_segment_interpolates_its_yaw() {
        let pose = |x: f64, yaw: f64| Pose {
            body: Point3::new(x, 0.0, 100.0),
            yaw,
            feet: [Point3::new(x, 1.0, 0.0); 4],
        };
        let seg = Segment {
            phase: Phase::Push,
            leg: None,
            frames: 4,
            ease: Ease::Smoothstep,
            from: pose(8.0, 0.1),
            to: pose(16.0, 0.5),
        };
        let mid = seg.pose_at(0.25);
        assert!((mid.yaw - 0.2).abs() < 1e-15, "{}", mid.yaw);
        assert!((mid.body.x - 10.0).abs() < 1e-12);
        assert!((mid.feet[3].x - 10.0).abs() < 1e-12);
    }

    /// Uniform timing spreads the file's cycle time over the frames; servo
    /// timing keeps the file's frame period and the cycle is the frames'
    /// count times it. Frame k starts at k periods.
    #[test]
    fn the_cycle_is_the_frame_count_times_the_period() {
        let robot = crate::test_support::shipped_robot();
        let spec = crate::test_support::gait_file("docs/examples/forward-paper-stance.yaml");
        let Timing::Uniform { cycle_time_ms } = spec.timing else {
            panic!("the paper-stance example is uniformly timed");
        };
        let uniform = plan(&robot, &spec).unwrap();
        let n = uniform.frames.len() as f64;
        assert_eq!(uniform.cycle_time_ms, cycle_time_ms);
        assert!((uniform.frame_period_ms - cycle_time_ms / n).abs() < 1e-12);

        let (robot, spec, timing) = example();
        let servo = plan(&robot, &spec).unwrap();
        let n = servo.frames.len() as f64;
        assert_eq!(servo.frame_period_ms, timing.frame_period_ms);
        assert!((servo.cycle_time_ms - n * timing.frame_period_ms).abs() < 1e-9);
        for table in [&uniform, &servo] {
            for f in &table.frames {
                let t = f.index as f64 * table.frame_period_ms;
                assert!((f.time_ms - t).abs() < 1e-9, "frame {}", f.index);
            }
        }
    }

    /// A clearance that leaves no length between the two ends of the
    /// shortest reach segment is refused, naming the leg and its length;
    /// one that leaves a hundredth of a millimetre is not.
    #[test]
    fn a_clearance_over_half_the_shortest_segment_is_refused() {
        let robot = crate::test_support::shipped_robot();
        let mut spec = crate::test_support::shipped_gait("forward");
        let knee = robot.default_knee;
        let d = spec.direction.unit_body;
        let d3 = Vector3::new(d.x, d.y, 0.0);
        let neutral = neutral_feet(&robot, &spec);
        let lengths = LegId::ALL.map(|leg| {
            reach_segment(&robot, leg, neutral[leg.index()], d3, knee)
                .unwrap()
                .length_mm()
        });
        let shortest = lengths.iter().copied().fold(f64::INFINITY, f64::min);
        assert!(shortest > 100.0, "{lengths:?}");

        spec.reach_clearance_mm = 0.5 * shortest - 0.005;
        let (_, stride) = stride_plan(&robot, &spec, knee).unwrap();
        assert!(stride > 0.0 && stride < 0.01, "{stride}");

        spec.reach_clearance_mm = 0.5 * shortest + 0.005;
        match stride_plan(&robot, &spec, knee) {
            Err(PlanError::NoStride {
                gait,
                leg,
                length_mm,
            }) => {
                assert_eq!(gait, spec.name);
                assert_eq!(length_mm, lengths[leg.index()]);
                assert!(length_mm < shortest + 0.01);
            }
            other => panic!("{:?}", other.map(|(_, s)| s)),
        }
    }

    /// Every leg's stroke is one stride along the travel direction, from
    /// lift-off to touch-down, centred in the part of its segment it may
    /// use; the shortest part is the stride.
    #[test]
    fn the_strokes_are_the_stride_centred_in_each_used_part() {
        let robot = crate::test_support::shipped_robot();
        let spec = crate::test_support::shipped_gait("forward");
        let (reach, stride) = stride_plan(&robot, &spec, robot.default_knee).unwrap();
        let d = spec.direction.unit_body;
        let d3 = Vector3::new(d.x, d.y, 0.0);
        let mut parts = Vec::new();
        for r in &reach {
            let along = r.stroke_front_mm - r.stroke_back_mm;
            assert!((along - d3 * stride).norm() < 1e-9, "{:?}: {along}", r.leg);
            let centre = |a: &Point3<f64>, b: &Point3<f64>| (a.coords + b.coords) / 2.0;
            let (used, stroke) = (
                centre(&r.used_start_mm, &r.used_end_mm),
                centre(&r.stroke_back_mm, &r.stroke_front_mm),
            );
            assert!((used - stroke).norm() < 1e-9, "{:?}", r.leg);
            parts.push((r.used_end_mm - r.used_start_mm).norm());
        }
        let shortest = parts.iter().copied().fold(f64::INFINITY, f64::min);
        assert!(
            (shortest - stride).abs() < 1e-9 && stride > 10.0,
            "{parts:?} {stride}"
        );
    }

    /// The start pose: the body at the stance height over the origin, each
    /// foot at the back of its stroke; with a shared push, the k-th leg of
    /// the swing order a quarter of the cycle's motion further on per
    /// place (along the stride, or turned about the centre).
    #[test]
    fn start_feet_stand_at_the_back_of_their_strokes_staggered_by_the_swing_order() {
        let robot = crate::test_support::shipped_robot();
        let knee = robot.default_knee;
        for name in ["forward", "turn-left"] {
            for push in [PushStyle::Shared, PushStyle::Single] {
                let mut spec = crate::test_support::shipped_gait(name);
                spec.push = push;
                let (reach, _, motion) = motion_plan(&robot, &spec, knee).unwrap();
                let start = start_pose(&spec, &reach, &motion);
                let body0 = Point3::new(0.0, 0.0, -spec.stance_height_mm);
                assert_eq!((start.body, start.yaw), (body0, 0.0));
                for (k, leg) in spec.swing_order.into_iter().enumerate() {
                    let back = reach[leg.index()].stroke_back_mm;
                    let foot = Point3::from(start.feet[leg.index()] - body0);
                    let places = match push {
                        PushStyle::Shared => k as f64,
                        PushStyle::Single => 0.0,
                    };
                    match motion {
                        CycleMotion::Straight { d3, stride } => {
                            let moved = back + d3 * (stride * places / 4.0);
                            assert!((foot - moved).norm() < 1e-9, "{name} {leg:?}");
                        }
                        CycleMotion::Turn(t) => {
                            let c = t.centre_body_mm;
                            let (u, v) = (back.xy() - c, foot.xy() - c);
                            let turned = (u.x * v.y - u.y * v.x).atan2(u.dot(&v));
                            let expected = t.angle_rad * places / 4.0;
                            assert!((turned - expected).abs() < 1e-12, "{name} {leg:?}");
                            assert!((u.norm() - v.norm()).abs() < 1e-9);
                            assert!((foot.z - back.z).abs() < 1e-12);
                        }
                    }
                }
            }
        }
    }

    /// A swing: lift straight up by the lift height, carry over the landing
    /// at that height, place; a quarter of its frames (at least one) each
    /// for lift and place, the rest for the carry; the other feet and the
    /// body still.
    #[test]
    fn a_swing_lifts_carries_and_places_in_its_frames() {
        let feet = [0.0, 1.0, 2.0, 3.0].map(|k| Point3::new(10.0 * k, 5.0, 0.0));
        let pose = Pose {
            body: Point3::new(1.0, 2.0, 100.0),
            yaw: 0.0,
            feet,
        };
        let leg = LegId::ALL[2];
        let landing = Point3::new(60.0, 8.0, 0.0);
        for (swing, counts) in [(28, [7, 14, 7]), (13, [3, 7, 3]), (3, [1, 1, 1])] {
            let (segs, end) = swing_segments(pose, leg, landing, 24.0, swing);
            assert_eq!(segs.each_ref().map(|s| s.frames), counts);
            assert_eq!(
                segs.each_ref().map(|s| s.phase),
                [Phase::Lift, Phase::Carry, Phase::Place]
            );
            assert!(segs.iter().all(|s| s.leg == Some(leg)));
            let up = Point3::new(20.0, 5.0, 24.0);
            let over = Point3::new(60.0, 8.0, 24.0);
            let ends = [up, over, landing];
            for (s, to) in segs.iter().zip(ends) {
                assert_eq!(s.to.feet[2], to);
                assert_eq!(s.to.body, pose.body);
                for other in [0, 1, 3] {
                    assert_eq!(s.to.feet[other], feet[other]);
                }
            }
            assert_eq!(
                (segs[0].from, segs[1].from, segs[2].from),
                (pose, segs[0].to, segs[1].to)
            );
            assert_eq!(end, segs[2].to);
        }
    }

    /// The search for the fewest frames finds what counting up from the
    /// floor finds: the first count that fits, whether its jumps land on
    /// it or past it (then it steps back); never below the floor; the cap
    /// when nothing fits.
    #[test]
    fn the_fewest_frames_are_the_first_count_from_the_floor_that_fits() {
        let (robot, spec, timing, segments) = example_segments();
        let knee = robot.default_knee;
        let (mut cases, mut overshot, mut above_floor) = (0, 0, 0);
        for limit_fraction in [0.2, 0.3, 0.45, 0.6, 0.75, 0.9] {
            let timing = ServoTiming {
                limit_fraction,
                ..timing
            };
            for seg in &segments {
                for ease in Ease::SERVO_CANDIDATES {
                    let seg = Segment {
                        ease,
                        ..seg.clone()
                    };
                    let fits = |n| worst_ratio(&robot, knee, &spec, &timing, &seg, n) <= 1.0;
                    for floor in [1, 2, 5] {
                        let first = (floor..=MAX_SEGMENT_FRAMES).find(|&n| fits(n)).unwrap();
                        let found = fewest_frames(&robot, knee, &spec, &timing, &seg, floor);
                        assert_eq!(found, first, "{limit_fraction} {ease:?} floor {floor}");
                        cases += 1;
                        // Where the jumps alone would stop.
                        let mut n = floor;
                        loop {
                            let r = worst_ratio(&robot, knee, &spec, &timing, &seg, n);
                            if r <= 1.0 || n >= MAX_SEGMENT_FRAMES {
                                break;
                            }
                            n = ((f64::from(n) * r).ceil() as u32)
                                .min(MAX_SEGMENT_FRAMES)
                                .max(n + 1);
                        }
                        overshot += usize::from(n > first);
                        above_floor += usize::from(first > floor);
                    }
                }
            }
        }
        assert_eq!(cases, 2160);
        assert!(
            overshot > 10 && above_floor > 100,
            "{overshot} {above_floor}"
        );

        // A floor above the fewest is kept; a segment that cannot fit gets the cap.
        let seg = &segments[1];
        let fewest = fewest_frames(&robot, knee, &spec, &timing, seg, 1);
        let floor = fewest + 7;
        assert_eq!(
            fewest_frames(&robot, knee, &spec, &timing, seg, floor),
            floor
        );
        let hopeless = ServoTiming {
            limit_fraction: 1e-9,
            ..timing
        };
        let capped = fewest_frames(&robot, knee, &spec, &hopeless, seg, 1);
        assert_eq!(capped, MAX_SEGMENT_FRAMES);
    }

    /// The servo-timed example cycles in docs/gaits.md's 6.52 s (326
    /// frames of 20 ms), and every joint, measured from the table's angles
    /// rather than by `worst_ratio`, keeps within 60 % of its servo's
    /// speed and acceleration over the cycle and its wrap.
    #[test]
    fn the_servo_timed_example_keeps_within_its_limits_in_6_52_s() {
        let (robot, spec, timing) = example();
        let table = plan(&robot, &spec).unwrap();
        assert_eq!(table.frames.len(), 326);
        assert!((table.cycle_time_ms - 6520.0).abs() < 1e-9);
        let p_s = timing.frame_period_ms / 1000.0;
        let f = timing.limit_fraction;
        let n = table.frames.len();
        let (mut fastest, mut hardest): (f64, f64) = (0.0, 0.0);
        for leg in LegId::ALL {
            let l = robot.leg(leg);
            for j in 0..3 {
                let q =
                    |k: usize| table.frames[k % n].joints_rad[leg.index()].unwrap()[j].to_degrees();
                let v_max = f * l.max_speed_deg_s[j] * p_s;
                let a_max = f * l.dynamics[j].max_accel_deg_s2 * p_s * p_s;
                for k in n..2 * n {
                    let step = (q(k + 1) - q(k)).abs();
                    let second = (q(k + 1) - 2.0 * q(k) + q(k - 1)).abs();
                    assert!(
                        step <= v_max * (1.0 + 1e-9),
                        "{leg:?} q{} frame {}",
                        j + 1,
                        k - n
                    );
                    assert!(
                        second <= a_max * (1.0 + 1e-9),
                        "{leg:?} q{} frame {}",
                        j + 1,
                        k - n
                    );
                    fastest = fastest.max(step / v_max);
                    hardest = hardest.max(second / a_max);
                }
            }
        }
        // The limits bind: some joint comes close to one of them.
        assert!(fastest.max(hardest) > 0.9, "{fastest} {hardest}");
    }

    /// A cycle shorter than the floor is stretched in proportion, each
    /// segment's frames rounded up (and capped); one that lasts the floor
    /// or longer is left alone.
    #[test]
    fn a_cycle_below_the_floor_is_stretched_in_proportion() {
        let pose = Pose {
            body: Point3::origin(),
            yaw: 0.0,
            feet: [Point3::origin(); 4],
        };
        let segments = |counts: [u32; 3]| {
            counts.map(|frames| Segment {
                phase: Phase::Push,
                leg: None,
                frames,
                ease: Ease::Smoothstep,
                from: pose,
                to: pose,
            })
        };
        let stretched = |floor_ms: f64| {
            let mut s = segments([3, 5, 2]);
            stretch_to(&mut s, floor_ms, 20.0);
            s.map(|s| s.frames)
        };
        // 10 frames of 20 ms: 200 ms.
        assert_eq!(stretched(150.0), [3, 5, 2]);
        assert_eq!(stretched(200.0), [3, 5, 2]);
        assert_eq!(stretched(300.0), [5, 8, 3]);
        assert_eq!(stretched(201.0), [4, 6, 3]);
        assert_eq!(stretched(1e6), [MAX_SEGMENT_FRAMES; 3]);
    }
}
