//! Gait spec → gait table: reach segments, the reach-fraction rule, the
//! common stride, key poses with body sway, and the interpolated frames.
//!
//! The plan is made in the world frame: stance feet are fixed points on the
//! ground (z = 0) and the body moves, so stance feet cannot slip by
//! construction; the checks verify it anyway. Joint angles are the IK of the
//! body-frame feet of every frame.

use nalgebra::{Point2, Point3, Vector2, Vector3};

use super::stability::{incentre, stability_margin};
use super::{GaitSpec, NeutralRule, PushStyle};
use crate::kinematics::{joint_frames_leg, solve_leg};
use crate::reach::{ReachError, reach_segment};
use crate::robot::{Knee, LegId, Robot};
use crate::table::{Frame, GaitTable, LegReach, Phase};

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

/// Largest body sway the planner tries (mm).
pub const MAX_SWAY_MM: f64 = 150.0;
/// Radial and arc step of the sway search (mm).
pub const SWAY_STEP_MM: f64 = 1.0;
/// Samples of the carry path checked for reach during the sway search.
const CARRY_SAMPLES: usize = 8;
/// Samples of the body's straight sway path checked for reach.
const SWAY_PATH_SAMPLES: usize = 4;

/// A moment of the plan: body and feet in the world frame.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Pose {
    body: Point3<f64>,
    feet: [Point3<f64>; 4],
}

/// A stretch of the plan between two poses.
struct Segment {
    phase: Phase,
    leg: Option<LegId>,
    frames: u32,
    from: Pose,
    to: Pose,
}

/// Smooth 0 → 1 with zero slope at both ends (3s² − 2s³).
fn smoothstep(s: f64) -> f64 {
    s * s * (3.0 - 2.0 * s)
}

fn lerp(a: &Point3<f64>, b: &Point3<f64>, s: f64) -> Point3<f64> {
    a + (b - a) * s
}

/// Plans one cycle of the gait on the robot.
pub fn plan(robot: &Robot, spec: &GaitSpec) -> Result<GaitTable, PlanError> {
    let knee = spec.knee.unwrap_or(robot.default_knee);
    let d = spec.direction.unit_body;
    let d3 = Vector3::new(d.x, d.y, 0.0);
    let z = spec.stance_height_mm;

    // 1. Reach segments through the neutral feet, the outer part, the stride.
    let neutral: [Point3<f64>; 4] = LegId::ALL.map(|leg| match spec.neutral {
        NeutralRule::Robot => robot.leg(leg).neutral_foot_body(z),
        NeutralRule::ReachMm(r) => {
            let l = robot.leg(leg);
            let (s, c) = l.mount.yaw_rad.sin_cos();
            Point3::new(l.mount.x_mm + r * c, l.mount.y_mm + r * s, z)
        }
        NeutralRule::FeetBody(p) => Point3::new(p[leg.index()].x, p[leg.index()].y, z),
    });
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
            outer_is_end,
        }
    });

    // 2. The start pose: feet at the back of their strokes (single push), or
    //    staggered by a quarter stride per place in the swing order (shared).
    let order_pos = |leg: LegId| spec.swing_order.iter().position(|&l| l == leg).unwrap_or(0);
    let body0 = Point3::new(0.0, 0.0, -z);
    let start_feet = LegId::ALL.map(|leg| {
        let back = reach[leg.index()].stroke_back_mm;
        let stagger = match spec.push {
            PushStyle::Single => 0.0,
            PushStyle::Shared => order_pos(leg) as f64 * stride / 4.0,
        };
        body0 + (back.coords + d3 * stagger)
    });
    let start = Pose {
        body: body0,
        feet: start_feet,
    };

    // 3. Key poses: (sway), lift, carry, place, (push) per swing.
    let mut notes = Vec::new();
    let mut plan: Vec<Segment> = Vec::new();
    let mut pose = start;
    let n_lift = (spec.frames.swing / 4).max(1);
    let n_place = n_lift;
    let n_carry = spec.frames.swing - n_lift - n_place;
    for (k, &leg) in spec.swing_order.iter().enumerate() {
        let i = leg.index();
        let landing = pose.feet[i] + d3 * stride;
        if spec.sway {
            let sway = sway_offset(robot, knee, spec, &pose, leg, &landing);
            if let Some(note) = sway.shortfall {
                notes.push(note);
            }
            if sway.offset != Vector2::zeros() {
                let mut to = pose;
                to.body += Vector3::new(sway.offset.x, sway.offset.y, 0.0);
                plan.push(Segment {
                    phase: Phase::Sway,
                    leg: None,
                    frames: spec.frames.sway,
                    from: pose,
                    to,
                });
                pose = to;
            }
        }
        let lift = Vector3::new(0.0, 0.0, spec.lift_height_mm);
        let mut up = pose;
        up.feet[i] += lift;
        let mut over = up;
        over.feet[i] = landing + lift;
        let mut down = over;
        down.feet[i] = landing;
        for (phase, frames, from, to) in [
            (Phase::Lift, n_lift, pose, up),
            (Phase::Carry, n_carry, up, over),
            (Phase::Place, n_place, over, down),
        ] {
            plan.push(Segment {
                phase,
                leg: Some(leg),
                frames,
                from,
                to,
            });
        }
        pose = down;
        let push_to = match (spec.push, k) {
            (_, 3) => Some(start.body + d3 * stride),
            (PushStyle::Shared, _) => Some(pose.body + d3 * (stride / 4.0)),
            (PushStyle::Single, _) => None,
        };
        if let Some(body) = push_to {
            let to = Pose { body, ..pose };
            plan.push(Segment {
                phase: Phase::Push,
                leg: None,
                frames: spec.frames.push,
                from: pose,
                to,
            });
            pose = to;
        }
    }

    // 4. Frames.
    let total: u32 = plan.iter().map(|s| s.frames).sum();
    let period = spec.cycle_time_ms / f64::from(total);
    let frames = interpolate(robot, knee, &plan, period);

    Ok(GaitTable {
        robot_name: robot.name.clone(),
        gait_name: spec.name.clone(),
        direction_name: spec.direction.name.map(|n| n.name().to_string()),
        direction_body: d,
        swing_order: spec.swing_order,
        reach_fraction: spec.reach_fraction,
        reach_clearance_mm: spec.reach_clearance_mm,
        stride_mm: stride,
        stance_height_mm: z,
        lift_height_mm: spec.lift_height_mm,
        push: spec.push,
        sway: spec.sway,
        knee,
        cycle_time_ms: spec.cycle_time_ms,
        frame_period_ms: period,
        required_margin_mm: spec.min_stability_margin_mm,
        max_joint_step_deg: spec.max_joint_step_deg,
        reach,
        frames,
        notes,
    })
}

/// Feet closer than this to their target (mm) are not re-placed by a
/// transition.
pub const TRANSITION_TOLERANCE_MM: f64 = 1e-6;

/// The longest table name (the binary header holds 31 bytes).
const MAX_NAME_LEN: usize = 31;

/// Plans the transition table `FROM-to-TO`: it starts at the start pose of
/// `from` (where `from`'s cycle ends) and ends at the start pose of `to`,
/// with the body where it began. Each foot that must move is re-placed by
/// one swing (lift, straight carry, place) in `to`'s swing order, with a
/// body sway before each lift found as in [`plan`] and a last sway that
/// brings the body back. Frame counts, lift height, margin, joint step and
/// frame period come from `to` (`to_spec` is the spec `to` was planned
/// from). The result is checked with [`super::check::check_transition`].
///
/// The legs are re-placed in `to`'s swing order when that keeps the
/// margin; otherwise in the first order that does, searched depth first
/// (a prefix whose sway cannot keep the margin is not extended). When no
/// order keeps it, `to`'s swing order is planned with the best sways found
/// and the shortfalls noted, so that the check reports them.
pub fn plan_transition(
    robot: &Robot,
    from: &GaitTable,
    to: &GaitTable,
    to_spec: &GaitSpec,
) -> Result<GaitTable, PlanError> {
    let name = format!("{}-to-{}", from.gait_name, to.gait_name);
    let fail = |why: String| PlanError::Transition {
        from: from.gait_name.clone(),
        to: to.gait_name.clone(),
        why,
    };
    if name.len() > MAX_NAME_LEN {
        return Err(fail(format!(
            "the table name '{name}' is longer than {MAX_NAME_LEN} bytes; use shorter gait names (or export without transitions)"
        )));
    }
    if (from.stance_height_mm - to.stance_height_mm).abs() > 1e-9 || from.knee != to.knee {
        return Err(fail(
            "the gaits differ in stance height or knee branch; a transition only re-places feet"
                .to_string(),
        ));
    }
    let (Some(from_end), Some(to_end)) = (from.frames.last(), to.frames.last()) else {
        return Err(fail("a gait has no frames".to_string()));
    };
    let body0 = Point3::new(0.0, 0.0, -to.stance_height_mm);
    let search = TransitionSearch {
        robot,
        to,
        spec: to_spec,
        body0,
        target: to_end.feet_body_mm.map(|p| body0 + p.coords),
    };
    let start = Pose {
        body: body0,
        feet: from_end.feet_body_mm.map(|p| body0 + p.coords),
    };
    let mut segments = Vec::new();
    let mut order = Vec::new();
    let (segments, order, notes) = if search.depth_first(start, &mut segments, &mut order) {
        (segments, order, Vec::new())
    } else {
        let mut notes = Vec::new();
        let mut pose = start;
        let mut segments = Vec::new();
        for &leg in &to.swing_order {
            if let Some(note) = search.replace_leg(&mut pose, leg, &mut segments) {
                notes.push(note);
            }
        }
        search.return_body(pose, &mut segments);
        (segments, to.swing_order.to_vec(), notes)
    };
    let mut swing_order = to.swing_order;
    for (k, leg) in order.iter().enumerate() {
        swing_order[k] = *leg;
    }
    let mut t = search.table(name, &segments, notes);
    t.swing_order = swing_order;
    Ok(t)
}

/// What the transition planner needs at every node of its search.
struct TransitionSearch<'a> {
    robot: &'a Robot,
    to: &'a GaitTable,
    spec: &'a GaitSpec,
    body0: Point3<f64>,
    target: [Point3<f64>; 4],
}

impl TransitionSearch<'_> {
    /// Extends `segments` (ending at `pose`) by re-placing the legs not yet
    /// in `order`, depth first; true when a complete plan keeps the margin
    /// (then `segments` and `order` hold it).
    fn depth_first(&self, pose: Pose, segments: &mut Vec<Segment>, order: &mut Vec<LegId>) -> bool {
        let remaining: Vec<LegId> = self
            .to
            .swing_order
            .iter()
            .copied()
            .filter(|l| !order.contains(l))
            .collect();
        if remaining.is_empty() {
            let at = segments.len();
            self.return_body(pose, segments);
            let t = self.table(String::new(), segments, Vec::new());
            if t.min_margin().0 >= self.spec.min_stability_margin_mm {
                return true;
            }
            segments.truncate(at);
            return false;
        }
        for leg in remaining {
            let at = segments.len();
            let mut next = pose;
            if self.feasible(&pose, leg) && self.replace_leg(&mut next, leg, segments).is_none() {
                order.push(leg);
                if self.depth_first(next, segments, order) {
                    return true;
                }
                order.pop();
            }
            segments.truncate(at);
        }
        false
    }

    /// False when no body position can keep the margin while `leg` swings
    /// (the support triangle's inscribed circle is smaller than the margin).
    fn feasible(&self, pose: &Pose, leg: LegId) -> bool {
        if (self.target[leg.index()] - pose.feet[leg.index()]).norm() <= TRANSITION_TOLERANCE_MM {
            return true;
        }
        let others: Vec<Point2<f64>> = (0..4)
            .filter(|&n| n != leg.index())
            .map(|n| pose.feet[n].xy())
            .collect();
        let (_, inradius) = incentre(&[others[0], others[1], others[2]]);
        inradius >= self.spec.min_stability_margin_mm
    }

    /// Sways and swings `leg` to its target (nothing when it is there);
    /// returns the sway's shortfall, if any.
    fn replace_leg(
        &self,
        pose: &mut Pose,
        leg: LegId,
        segments: &mut Vec<Segment>,
    ) -> Option<String> {
        let i = leg.index();
        let landing = self.target[i];
        if (landing - pose.feet[i]).norm() <= TRANSITION_TOLERANCE_MM {
            return None;
        }
        let sway = sway_offset(self.robot, self.to.knee, self.spec, pose, leg, &landing);
        if sway.offset != Vector2::zeros() {
            let mut moved = *pose;
            moved.body += Vector3::new(sway.offset.x, sway.offset.y, 0.0);
            segments.push(Segment {
                phase: Phase::Sway,
                leg: None,
                frames: self.spec.frames.sway,
                from: *pose,
                to: moved,
            });
            *pose = moved;
        }
        let n_lift = (self.spec.frames.swing / 4).max(1);
        let n_carry = self.spec.frames.swing - 2 * n_lift;
        let lift = Vector3::new(0.0, 0.0, self.spec.lift_height_mm);
        let mut up = *pose;
        up.feet[i] += lift;
        let mut over = up;
        over.feet[i] = landing + lift;
        let mut down = over;
        down.feet[i] = landing;
        for (phase, frames, a, b) in [
            (Phase::Lift, n_lift, *pose, up),
            (Phase::Carry, n_carry, up, over),
            (Phase::Place, n_lift, over, down),
        ] {
            segments.push(Segment {
                phase,
                leg: Some(leg),
                frames,
                from: a,
                to: b,
            });
        }
        *pose = down;
        sway.shortfall
    }

    /// The last sway, back to the start body position (or, when nothing
    /// moved at all, a still sway so that the table is not empty).
    fn return_body(&self, pose: Pose, segments: &mut Vec<Segment>) {
        if (pose.body - self.body0).norm() > TRANSITION_TOLERANCE_MM || segments.is_empty() {
            segments.push(Segment {
                phase: Phase::Sway,
                leg: None,
                frames: self.spec.frames.sway.max(1),
                from: pose,
                to: Pose {
                    body: self.body0,
                    ..pose
                },
            });
        }
    }

    fn table(&self, name: String, segments: &[Segment], notes: Vec<String>) -> GaitTable {
        let (robot, to, knee) = (self.robot, self.to, self.to.knee);
        let period = to.frame_period_ms;
        let frames = interpolate(robot, knee, segments, period);
        GaitTable {
            robot_name: robot.name.clone(),
            gait_name: name,
            direction_name: None,
            direction_body: Vector2::zeros(),
            swing_order: to.swing_order,
            reach_fraction: to.reach_fraction,
            reach_clearance_mm: to.reach_clearance_mm,
            stride_mm: 0.0,
            stance_height_mm: to.stance_height_mm,
            lift_height_mm: self.spec.lift_height_mm,
            push: to.push,
            sway: true,
            knee,
            cycle_time_ms: frames.len() as f64 * period,
            frame_period_ms: period,
            required_margin_mm: to.required_margin_mm,
            max_joint_step_deg: to.max_joint_step_deg,
            reach: to.reach,
            frames,
            notes,
        }
    }
}

/// The frames of a plan: each segment's poses eased by smoothstep, one frame
/// every `period_ms`, with the IK of every foot.
fn interpolate(robot: &Robot, knee: Knee, segments: &[Segment], period_ms: f64) -> Vec<Frame> {
    let total: u32 = segments.iter().map(|s| s.frames).sum();
    let mut frames = Vec::with_capacity(total as usize);
    for seg in segments {
        for j in 1..=seg.frames {
            let s = smoothstep(f64::from(j) / f64::from(seg.frames));
            let body = lerp(&seg.from.body, &seg.to.body, s);
            let feet_world = [0, 1, 2, 3].map(|n| lerp(&seg.from.feet[n], &seg.to.feet[n], s));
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
                feet_world,
            ));
        }
    }
    frames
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
    feet_world: [Point3<f64>; 4],
) -> Frame {
    let feet_body = feet_world.map(|p| Point3::from(p - body));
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
    let com = body.xy() + robot.body.com_body_mm.coords.xy();
    Frame {
        index,
        time_ms,
        phase,
        swing_leg,
        stance,
        body_world_mm: body,
        feet_body_mm: feet_body,
        feet_world_mm: feet_world,
        joints_rad: joints,
        stability_margin_mm: stability_margin(&support, &com),
        skeleton_body_mm: skeleton,
    }
}

struct Sway {
    offset: Vector2<f64>,
    shortfall: Option<String>,
}

/// The smallest horizontal body shift (searched on rings of
/// [`SWAY_STEP_MM`] up to [`MAX_SWAY_MM`]) that puts the CoM at least the
/// required margin inside the support triangle of the three legs that stay
/// down while `swing` swings, with every foot (and the swing path) inside
/// reach and joint limits. On a ring, the candidate with the largest margin
/// wins. When none exists, the reachable shift with the largest margin is
/// used and the shortfall explained.
fn sway_offset(
    robot: &Robot,
    knee: Knee,
    spec: &GaitSpec,
    pose: &Pose,
    swing: LegId,
    landing: &Point3<f64>,
) -> Sway {
    let i = swing.index();
    let support: Vec<Point2<f64>> = (0..4)
        .filter(|&n| n != i)
        .map(|n| pose.feet[n].xy())
        .collect();
    let com0 = pose.body.xy() + robot.body.com_body_mm.coords.xy();
    let required = spec.min_stability_margin_mm;
    let lift = Vector3::new(0.0, 0.0, spec.lift_height_mm);
    let reachable = |v: &Vector2<f64>| -> bool {
        let body = pose.body + Vector3::new(v.x, v.y, 0.0);
        let ok = |leg: LegId, world: &Point3<f64>| {
            let l = robot.leg(leg);
            let p_body = Point3::from(world - body);
            solve_leg(l, &l.leg_from_body_point(&p_body), knee).is_ok()
        };
        // The way there (the sway frames; the last sample is the swayed
        // pose itself), then the landing and the carry path. The swayed
        // pose is tried first: it is the likeliest to fail.
        (1..=SWAY_PATH_SAMPLES).rev().all(|k| {
            let s = k as f64 / SWAY_PATH_SAMPLES as f64;
            let on_the_way = pose.body + Vector3::new(v.x, v.y, 0.0) * s;
            LegId::ALL.iter().all(|&leg| {
                let l = robot.leg(leg);
                let p_body = Point3::from(pose.feet[leg.index()] - on_the_way);
                solve_leg(l, &l.leg_from_body_point(&p_body), knee).is_ok()
            })
        }) && ok(swing, landing)
            && (0..=CARRY_SAMPLES).all(|k| {
                let s = k as f64 / CARRY_SAMPLES as f64;
                ok(swing, &(lerp(&pose.feet[i], landing, s) + lift))
            })
    };
    let margin = |v: &Vector2<f64>| stability_margin(&support, &Point2::from(com0 + v));

    let zero = Vector2::zeros();
    let m0 = margin(&zero);
    if m0 >= required && reachable(&zero) {
        return Sway {
            offset: zero,
            shortfall: None,
        };
    }
    let mut best_reachable: Option<(f64, Vector2<f64>)> = reachable(&zero).then_some((m0, zero));
    let rings = (MAX_SWAY_MM / SWAY_STEP_MM).round() as usize;
    for ring in 1..=rings {
        let r = ring as f64 * SWAY_STEP_MM;
        let n = ((std::f64::consts::TAU * r / SWAY_STEP_MM).ceil() as usize).max(8);
        let mut found: Option<(f64, Vector2<f64>)> = None;
        for j in 0..n {
            let a = std::f64::consts::TAU * j as f64 / n as f64;
            let v = Vector2::new(r * a.cos(), r * a.sin());
            let m = margin(&v);
            let better_than_best = best_reachable.is_none_or(|(bm, _)| m > bm);
            if m < required && !better_than_best {
                continue;
            }
            if !reachable(&v) {
                continue;
            }
            if better_than_best {
                best_reachable = Some((m, v));
            }
            if m >= required && found.is_none_or(|(fm, _)| m > fm) {
                found = Some((m, v));
            }
        }
        if let Some((_, v)) = found {
            return Sway {
                offset: v,
                shortfall: None,
            };
        }
    }
    let stance: Vec<String> = LegId::ALL
        .iter()
        .filter(|&&l| l != swing)
        .map(|l| l.number().to_string())
        .collect();
    let triangle = [support[0], support[1], support[2]];
    let (_, inradius) = incentre(&triangle);
    let why = if inradius < required {
        format!(
            "the support triangle of legs {} has an inradius of {inradius:.1} mm, less than the required {required:.1} mm, so no body position can reach it",
            stance.join(", ")
        )
    } else {
        format!(
            "every body shift up to {MAX_SWAY_MM:.0} mm that moves the CoM far enough takes a foot out of reach or a joint past its limit"
        )
    };
    match best_reachable {
        Some((m, v)) => Sway {
            offset: v,
            shortfall: Some(format!(
                "sway before lifting {swing}: best margin {m:.1} mm < required {required:.1} mm: {why}"
            )),
        },
        None => Sway {
            offset: zero,
            shortfall: Some(format!(
                "sway before lifting {swing}: no reachable body position found: {why}"
            )),
        },
    }
}
