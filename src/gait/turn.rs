//! Turning: the gait file's `turn`, each leg's reach arc about the turning
//! centre with the paper's ¾ rule on it, and the planar motions of the
//! body that a turning cycle makes.
//!
//! A straight gait moves the body by one stride along its direction per
//! cycle; a turning gait rotates it by one turn angle about a turning
//! centre that is fixed in the body frame (the body centre for a turn in
//! place, a point to the side of the path for a curved walk). Every foot
//! then moves, relative to the body, along an arc about that centre instead
//! of a line: the arc through its neutral foot at the stance height is the
//! leg's **reach arc**, and the rule of docs/gaits.md#turning takes the
//! part of it the stroke may use, as [`crate::reach`] and
//! [`super::plan::stride_plan`] do for lines.

use nalgebra::{Point2, Point3, Rotation2, Vector2};

use super::GaitSpec;
use super::plan::PlanError;
use crate::kinematics::solve_body;
use crate::reach::{SCAN_STEP_MM, reachable_extent_mm};
use crate::robot::{Knee, LegId, Robot};
use crate::table::{LegReach, UsedPart};

/// Which way a gait turns, seen from above (world z up).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TurnSense {
    /// Counter-clockwise: the heading turns towards the body's left (+y).
    Left,
    /// Clockwise: towards the right (−y).
    Right,
}

impl TurnSense {
    /// `left` or `right`.
    pub fn name(self) -> &'static str {
        match self {
            TurnSense::Left => "left",
            TurnSense::Right => "right",
        }
    }

    /// +1 for left (counter-clockwise), −1 for right.
    pub fn sign(self) -> f64 {
        match self {
            TurnSense::Left => 1.0,
            TurnSense::Right => -1.0,
        }
    }
}

/// A gait's turn (docs/gait-format.md#turn).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TurnSpec {
    /// Which way.
    pub sense: TurnSense,
    /// The turning centre in the body frame (mm): the body centre, or a
    /// given point, for a turn in place; `radius_mm` to the `sense` side of
    /// the travel direction for a curved walk.
    pub centre_body_mm: Point2<f64>,
    /// For a curved walk, the radius the file gave (mm); `None` in place.
    pub radius_mm: Option<f64>,
    /// The most the body may turn per cycle (rad, positive), when the file
    /// caps it (`turn.max_deg_per_cycle`); else the reach arcs decide.
    pub max_angle_rad: Option<f64>,
}

/// A table's turn: the centre and the signed angle per cycle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CycleTurn {
    /// The turning centre in the body frame (mm).
    pub centre_body_mm: Point2<f64>,
    /// The rotation of the body per cycle (rad; positive counter-clockwise,
    /// i.e. to the left).
    pub angle_rad: f64,
}

/// Where a body stands in the ground plane: its origin (world, mm) and its
/// yaw (rad, counter-clockwise from the world x axis).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlanarPose {
    /// Body origin in the world (mm).
    pub origin_world_mm: Point3<f64>,
    /// Yaw (rad).
    pub yaw_rad: f64,
}

/// A point `p` of the world in the body frame of a body at `body` turned by
/// `yaw_rad`. Exact for yaw 0 (the difference alone).
pub fn body_from_world(body: &Point3<f64>, yaw_rad: f64, p: &Point3<f64>) -> Point3<f64> {
    let d = p - body;
    if yaw_rad == 0.0 {
        return Point3::from(d);
    }
    let v = Rotation2::new(-yaw_rad) * d.xy();
    Point3::new(v.x, v.y, d.z)
}

/// A point `p` of the body frame in the world, the body at `body` turned
/// by `yaw_rad`. Exact for yaw 0 (the sum alone).
pub fn world_from_body(body: &Point3<f64>, yaw_rad: f64, p: &Point3<f64>) -> Point3<f64> {
    if yaw_rad == 0.0 {
        return body + p.coords;
    }
    let v = Rotation2::new(yaw_rad) * p.coords.xy();
    body + nalgebra::Vector3::new(v.x, v.y, p.z)
}

/// `p` rotated by `angle_rad` about the vertical axis through `centre`
/// (its z unchanged).
pub fn rotated_about(p: &Point3<f64>, centre: &Point2<f64>, angle_rad: f64) -> Point3<f64> {
    let v = Rotation2::new(angle_rad) * (p.xy() - centre);
    Point3::new(centre.x + v.x, centre.y + v.y, p.z)
}

impl CycleTurn {
    /// The turning centre in the world for a body at `pose`.
    pub fn centre_world_mm(&self, body: &Point3<f64>, yaw_rad: f64) -> Point2<f64> {
        let c = Point3::new(self.centre_body_mm.x, self.centre_body_mm.y, 0.0);
        world_from_body(body, yaw_rad, &c).xy()
    }

    /// The body pose `pose` turned by `fraction` of the cycle's angle
    /// about its own turning centre.
    pub fn advance(&self, pose: PlanarPose, fraction: f64) -> PlanarPose {
        let c = self.centre_world_mm(&pose.origin_world_mm, pose.yaw_rad);
        let a = self.angle_rad * fraction;
        PlanarPose {
            origin_world_mm: rotated_about(&pose.origin_world_mm, &c, a),
            yaw_rad: pose.yaw_rad + a,
        }
    }

    /// The arc angle (rad, positive) a point at radius `radius_mm` from the
    /// centre sweeps per cycle, times the radius: its arc length (mm).
    pub fn arc_mm(&self, radius_mm: f64) -> f64 {
        self.angle_rad.abs() * radius_mm
    }
}

/// A leg's reach arc: the arc about the turning centre (body frame) through
/// its neutral foot, at the stance height, on which the foot stays inside
/// the workspace and the joint limits.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReachArc {
    /// The leg.
    pub leg: LegId,
    /// The turning centre (body frame, mm).
    pub centre_body_mm: Point2<f64>,
    /// The neutral foot the arc passes through (body frame, mm); angle 0.
    pub through_body: Point3<f64>,
    /// Its distance from the centre (mm).
    pub radius_mm: f64,
    /// The angle (rad, ≤ 0) from the neutral foot to the clockwise end.
    pub angle_start_rad: f64,
    /// The angle (rad, ≥ 0) to the counter-clockwise end.
    pub angle_end_rad: f64,
}

impl ReachArc {
    /// The point at angle `a` (rad, counter-clockwise from the neutral
    /// foot).
    pub fn point_at(&self, a: f64) -> Point3<f64> {
        rotated_about(&self.through_body, &self.centre_body_mm, a)
    }

    /// The arc's length (mm).
    pub fn length_mm(&self) -> f64 {
        (self.angle_end_rad - self.angle_start_rad) * self.radius_mm
    }
}

/// The reach arc of `leg` about `centre_body_mm` through `through_body`,
/// scanned along its length like a reach segment ([`crate::reach`]); at
/// most half a circle each way. `None` when the point is the centre.
pub fn reach_arc(
    robot: &Robot,
    leg: LegId,
    through_body: Point3<f64>,
    centre_body_mm: Point2<f64>,
    knee: Knee,
) -> Option<ReachArc> {
    let radius_mm = (through_body.xy() - centre_body_mm).norm();
    if radius_mm.is_nan() || radius_mm <= SCAN_STEP_MM {
        return None;
    }
    let at = |s: f64| rotated_about(&through_body, &centre_body_mm, s / radius_mm);
    let ok = |s: f64| solve_body(robot, leg, &at(s), knee).is_ok();
    let half = std::f64::consts::PI * radius_mm - SCAN_STEP_MM;
    Some(ReachArc {
        leg,
        centre_body_mm,
        through_body,
        radius_mm,
        angle_start_rad: -reachable_extent_mm(|s| ok(-s), half) / radius_mm,
        angle_end_rad: reachable_extent_mm(ok, half) / radius_mm,
    })
}

/// Which part of its reach arc a leg with neutral foot `neutral` uses,
/// turning about `centre` (body frame) to the left (`sign` > 0) or right:
/// the leading part when the foot lies ahead of the body centre in the
/// direction the body point at the foot moves (`sign · z × (n − c)`), the
/// trailing part when behind, the middle when level (within 1e-9 of the
/// lengths involved).
pub fn arc_used_part(neutral: &Point3<f64>, centre: &Point2<f64>, sign: f64) -> UsedPart {
    let rel = neutral.xy() - centre;
    let v = Vector2::new(-rel.y, rel.x) * sign;
    let ahead = neutral.xy().coords.dot(&v);
    let scale = neutral.xy().coords.norm() * v.norm();
    if ahead.abs() <= 1e-9 * scale.max(1.0) {
        UsedPart::Middle
    } else if ahead > 0.0 {
        UsedPart::Leading
    } else {
        UsedPart::Trailing
    }
}

/// The turn of a gait file: each leg's reach arc, the `reach_fraction`
/// part of it (after `reach_clearance_mm` from both ends), and the common
/// turn angle (rad, positive: the smallest of those parts' angles, which
/// every leg then sweeps, centred in its part).
///
/// Which part: as for a straight line, the end of the arc the body moves
/// towards is the outer one for a leg whose neutral foot lies ahead of the
/// body centre in the direction the body moves there (the body point at
/// the foot, turning about the centre); for a leg level with the body
/// centre in that sense (every leg of a turn about the body centre, where
/// the motion at each foot is square to the line from the centre), neither
/// end is outer and the part is the middle of the arc.
pub fn arc_plan(
    robot: &Robot,
    spec: &GaitSpec,
    turn: &TurnSpec,
    neutral: &[Point3<f64>; 4],
    knee: Knee,
) -> Result<([LegReach; 4], CycleTurn), PlanError> {
    let sign = turn.sense.sign();
    let c = turn.centre_body_mm;
    let mut arcs = Vec::with_capacity(4);
    for leg in LegId::ALL {
        let n = neutral[leg.index()];
        if let Err(source) = solve_body(robot, leg, &n, knee) {
            return Err(PlanError::Reach {
                gait: spec.name.clone(),
                source: Box::new(crate::reach::ReachError::BaseUnreachable {
                    leg,
                    point_body_mm: [n.x, n.y, n.z],
                    source,
                }),
            });
        }
        let arc = reach_arc(robot, leg, n, c, knee).ok_or_else(|| PlanError::NoTurn {
            gait: spec.name.clone(),
            leg,
            length_mm: 0.0,
        })?;
        if arc.length_mm() - 2.0 * spec.reach_clearance_mm <= 1e-6 {
            return Err(PlanError::NoTurn {
                gait: spec.name.clone(),
                leg,
                length_mm: arc.length_mm(),
            });
        }
        arcs.push(arc);
    }
    let f = spec.reach_fraction;
    // Per leg, the used part [a, b] in angle (rad, counter-clockwise
    // positive) and which end it keeps.
    let used: Vec<(f64, f64, UsedPart)> = arcs
        .iter()
        .map(|arc| {
            let r = arc.radius_mm;
            let cl = spec.reach_clearance_mm / r;
            let (lo, hi) = (arc.angle_start_rad + cl, arc.angle_end_rad - cl);
            let u = f * (hi - lo).max(0.0);
            // The counter-clockwise end (`hi`) is the leading one turning
            // left, the clockwise end turning right.
            match (arc_used_part(&arc.through_body, &c, sign), sign > 0.0) {
                (UsedPart::Middle, _) => {
                    let mid = 0.5 * (lo + hi);
                    (mid - 0.5 * u, mid + 0.5 * u, UsedPart::Middle)
                }
                (part @ UsedPart::Leading, true) | (part @ UsedPart::Trailing, false) => {
                    (hi - u, hi, part)
                }
                (part, _) => (lo, lo + u, part),
            }
        })
        .collect();
    let angle = used
        .iter()
        .map(|(a, b, _)| b - a)
        .fold(f64::INFINITY, f64::min)
        .min(turn.max_angle_rad.unwrap_or(f64::INFINITY));
    let reach: [LegReach; 4] = LegId::ALL.map(|leg| {
        let arc = &arcs[leg.index()];
        let (a, b, outer) = used[leg.index()];
        let mid = 0.5 * (a + b);
        // The foot lands ahead in the sense of the turn (it moves back
        // against it, relative to the body, while it stands).
        let (back, front) = (mid - 0.5 * angle * sign, mid + 0.5 * angle * sign);
        LegReach {
            leg,
            neutral_body_mm: arc.through_body,
            segment_start_mm: arc.point_at(arc.angle_start_rad),
            segment_end_mm: arc.point_at(arc.angle_end_rad),
            used_start_mm: arc.point_at(a),
            used_end_mm: arc.point_at(b),
            stroke_back_mm: arc.point_at(back),
            stroke_front_mm: arc.point_at(front),
            used_part: outer,
        }
    });
    Ok((
        reach,
        CycleTurn {
            centre_body_mm: c,
            angle_rad: sign * angle,
        },
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_support::{shipped_gait, shipped_robot};

    #[test]
    fn a_reach_arc_is_as_long_as_the_path_its_points_trace() {
        let robot = shipped_robot();
        let leg = LegId::FrontRight;
        // Femur level, tibia square to it (straight down): the knee is up
        // in the convention of `Knee`.
        let foot = crate::kinematics::foot_body(&robot, leg, &[0.0, 0.0, 0.0]);
        let arc = reach_arc(&robot, leg, foot, Point2::new(0.0, 0.0), Knee::Up).unwrap();
        assert!(
            arc.angle_start_rad < 0.0 && arc.angle_end_rad > 0.0,
            "{arc:?}"
        );
        // The arc's length against the chords of 10 000 of its points.
        let n = 10_000;
        let a = |k: usize| {
            arc.angle_start_rad + (arc.angle_end_rad - arc.angle_start_rad) * k as f64 / n as f64
        };
        let traced: f64 = (0..n)
            .map(|k| (arc.point_at(a(k + 1)) - arc.point_at(a(k))).norm())
            .sum();
        assert!(traced > 10.0, "{traced}");
        // No arc about the point itself, one scan step from it, or NaN.
        let c = foot.xy();
        for centre in [
            c,
            c + Vector2::new(SCAN_STEP_MM, 0.0),
            Point2::new(f64::NAN, 0.0),
        ] {
            assert_eq!(
                reach_arc(&robot, leg, foot, centre, Knee::Up),
                None,
                "{centre}"
            );
        }
        assert!(
            (arc.length_mm() - traced).abs() < 1e-6,
            "{} {traced}",
            arc.length_mm()
        );
    }

    #[test]
    fn a_reach_arc_about_a_near_centre_stops_one_step_short_of_half_a_circle() {
        let robot = shipped_robot();
        let leg = LegId::FrontRight;
        let foot = crate::kinematics::foot_body(&robot, leg, &[0.0, 0.0, 0.0]);
        // A circle 5 mm round a foot in the middle of its reach is
        // reachable all the way round, so the scan runs to its bound: the
        // last whole step within half the circle less one step, each way.
        let radius_mm = 5.0;
        let centre = foot.xy() + Vector2::new(radius_mm, 0.0);
        let arc = reach_arc(&robot, leg, foot, centre, Knee::Up).unwrap();
        assert!((0..=720).all(|k| {
            let a = f64::from(k) * std::f64::consts::PI / 360.0;
            solve_body(&robot, leg, &arc.point_at(a), Knee::Up).is_ok()
        }));
        let half_mm = std::f64::consts::PI * radius_mm - SCAN_STEP_MM;
        let scanned_mm = (half_mm / SCAN_STEP_MM).floor() * SCAN_STEP_MM;
        assert_eq!(scanned_mm, 15.25);
        assert!((arc.radius_mm - radius_mm).abs() < 1e-12, "{arc:?}");
        assert!(
            (arc.angle_end_rad * radius_mm - scanned_mm).abs() < 1e-9,
            "{arc:?}"
        );
        assert!(
            (arc.angle_start_rad * radius_mm + scanned_mm).abs() < 1e-9,
            "{arc:?}"
        );
    }

    #[test]
    fn a_foot_is_level_within_a_slack_relative_to_the_lengths_involved() {
        let foot = Point3::new(100.0, 100.0, -150.0);
        // About the body centre every foot is level: the body point at the
        // foot moves square to the line from the centre.
        for sign in [1.0, -1.0] {
            assert_eq!(
                arc_used_part(&foot, &Point2::origin(), sign),
                UsedPart::Middle
            );
        }
        // A centre 1e-8 mm off puts the foot 1e-6 mm² "ahead": inside the
        // slack, 1e-9 of |n| |v| = 2e4 mm² (but not of |n| + |v|), so still
        // level.
        let off = Point2::new(0.0, 1e-8);
        assert_eq!(arc_used_part(&foot, &off, 1.0), UsedPart::Middle);
        // Turning left about a centre 200 mm to the left, the body moves
        // forward and the body point at this front-left foot moves forward
        // and left, (100, 100): the foot lies ahead in that direction and
        // leads. Turning right about the same centre, everything moves the
        // other way and it trails.
        let left = Point2::new(0.0, 200.0);
        assert_eq!(arc_used_part(&foot, &left, 1.0), UsedPart::Leading);
        assert_eq!(arc_used_part(&foot, &left, -1.0), UsedPart::Trailing);
    }

    /// The shipped robot, the turn-left gait file, and the robot's neutral
    /// feet at the gait's stance height.
    fn turn_left() -> (Robot, GaitSpec, [Point3<f64>; 4]) {
        let robot = shipped_robot();
        let spec = shipped_gait("turn-left");
        let neutral = LegId::ALL.map(|leg| robot.leg(leg).neutral_foot_body(spec.stance_height_mm));
        (robot, spec, neutral)
    }

    #[test]
    fn a_turn_needs_every_arc_longer_than_both_clearances() {
        let (robot, mut spec, neutral) = turn_left();
        let turn = spec.turn.unwrap();
        let lengths = LegId::ALL.map(|leg| {
            reach_arc(
                &robot,
                leg,
                neutral[leg.index()],
                turn.centre_body_mm,
                Knee::Up,
            )
            .unwrap()
            .length_mm()
        });
        let shortest = lengths.iter().copied().fold(f64::INFINITY, f64::min);
        assert!(shortest > 100.0, "{lengths:?}");
        spec.reach_clearance_mm = 0.5 * shortest - 0.01;
        assert!(arc_plan(&robot, &spec, &turn, &neutral, Knee::Up).is_ok());
        spec.reach_clearance_mm = 0.5 * shortest + 0.01;
        let first = LegId::ALL
            .into_iter()
            .find(|l| lengths[l.index()] <= shortest + 0.02)
            .unwrap();
        match arc_plan(&robot, &spec, &turn, &neutral, Knee::Up) {
            Err(PlanError::NoTurn {
                gait,
                leg,
                length_mm,
            }) => {
                assert_eq!((gait.as_str(), leg), ("turn-left", first));
                assert_eq!(length_mm, lengths[first.index()]);
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn about_a_centre_to_one_side_a_leading_leg_keeps_the_end_it_turns_towards() {
        let (robot, spec, neutral) = turn_left();
        // 300 mm to the left: turning left the body moves forward, the
        // front feet lead and the back feet trail; turning right, the
        // other way round.
        let centre = Point2::new(0.0, 300.0);
        for sense in [TurnSense::Left, TurnSense::Right] {
            let turn = TurnSpec {
                sense,
                centre_body_mm: centre,
                radius_mm: None,
                max_angle_rad: None,
            };
            let (reach, cycle) = arc_plan(&robot, &spec, &turn, &neutral, Knee::Up).unwrap();
            assert_eq!(cycle.angle_rad.signum(), sense.sign());
            for leg in LegId::ALL {
                let r = &reach[leg.index()];
                let front = r.neutral_body_mm.x > 0.0;
                let leads = front == (sense == TurnSense::Left);
                assert_eq!(
                    r.used_part,
                    if leads {
                        UsedPart::Leading
                    } else {
                        UsedPart::Trailing
                    },
                    "{leg:?} {sense:?}"
                );
                let arc = reach_arc(&robot, leg, neutral[leg.index()], centre, Knee::Up).unwrap();
                let cl = spec.reach_clearance_mm / arc.radius_mm;
                // The outer end, in the sense of the turn: counter-clockwise
                // for a leg that leads a left turn or trails a right one.
                let (outer, used) = if leads == (sense == TurnSense::Left) {
                    (arc.point_at(arc.angle_end_rad - cl), r.used_end_mm)
                } else {
                    (arc.point_at(arc.angle_start_rad + cl), r.used_start_mm)
                };
                assert!(
                    (outer - used).norm() < 1e-9,
                    "{leg:?} {sense:?}: {outer} {used}"
                );
            }
        }
    }

    #[test]
    fn body_and_world_frames_are_inverse_and_exact_at_zero_yaw() {
        let body = Point3::new(12.5, -3.0, 150.0);
        let p = Point3::new(40.0, 70.0, 0.0);
        assert_eq!(body_from_world(&body, 0.0, &p), Point3::from(p - body));
        assert_eq!(world_from_body(&body, 0.0, &p), body + p.coords);
        for yaw in [0.3, -1.2, 3.0] {
            let q = world_from_body(&body, yaw, &body_from_world(&body, yaw, &p));
            assert!((q - p).norm() < 1e-12, "{yaw}: {q}");
        }
        // A quarter turn left maps the body's x axis onto the world's y.
        let q = world_from_body(
            &Point3::origin(),
            std::f64::consts::FRAC_PI_2,
            &Point3::new(1.0, 0.0, 0.0),
        );
        assert!((q - Point3::new(0.0, 1.0, 0.0)).norm() < 1e-15);
    }

    #[test]
    fn advancing_a_pose_turns_it_about_its_own_centre() {
        let turn = CycleTurn {
            centre_body_mm: Point2::new(0.0, 100.0),
            angle_rad: std::f64::consts::FRAC_PI_2,
        };
        let pose = PlanarPose {
            origin_world_mm: Point3::new(0.0, 0.0, 150.0),
            yaw_rad: 0.0,
        };
        // A quarter turn left about a centre 100 mm to the left: the body
        // ends 100 mm ahead and 100 mm left, facing +y.
        let end = turn.advance(pose, 1.0);
        assert!((end.origin_world_mm - Point3::new(100.0, 100.0, 150.0)).norm() < 1e-12);
        assert!((end.yaw_rad - std::f64::consts::FRAC_PI_2).abs() < 1e-15);
        // Two halves make the whole, and the centre does not move.
        let half = turn.advance(turn.advance(pose, 0.5), 0.5);
        assert!((half.origin_world_mm - end.origin_world_mm).norm() < 1e-12);
        let c0 = turn.centre_world_mm(&pose.origin_world_mm, pose.yaw_rad);
        let c1 = turn.centre_world_mm(&end.origin_world_mm, end.yaw_rad);
        assert!((c0 - c1).norm() < 1e-12);
    }
}
