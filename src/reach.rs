//! The reachable segment of a straight foot path.
//!
//! For a leg, a point (usually its neutral foot position) and a direction in
//! the body frame, [`reach_segment`] finds the longest piece of the straight
//! line `p(t) = through + t · direction` around `t = 0` on which the IK of
//! [`crate::kinematics::solve_body`] succeeds: inside the workspace
//! annulus and inside all three joint limits, for the chosen knee branch.
//!
//! Method: the line is walked outward from `t = 0` in steps of
//! [`SCAN_STEP_MM`] until the first infeasible sample, then the boundary is
//! bisected to [`BOUNDARY_TOLERANCE_MM`]. The end points returned are
//! themselves reachable. A gap in the reachable set narrower than the scan
//! step could be stepped over; the reachable set of a straight line in this
//! leg's workspace has no such gaps unless joint limits are narrower than
//! the scan step resolves (documented in docs/kinematics.md).

use std::fmt;

use nalgebra::{Point3, Vector3};

use crate::kinematics::{IkError, solve_body};
use crate::robot::{Knee, LegId, Robot};
use crate::units::Millimetres;

/// Step of the outward scan (mm).
pub const SCAN_STEP_MM: Millimetres = 0.25;
/// Accuracy of the end points (mm).
pub const BOUNDARY_TOLERANCE_MM: Millimetres = 1e-9;

/// A named travel direction in the body frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Direction {
    /// +x.
    Forward,
    /// −x.
    Backward,
    /// +y.
    Left,
    /// −y.
    Right,
}

impl Direction {
    /// The unit vector of this direction in the body frame.
    pub fn unit_body(self) -> Vector3<f64> {
        match self {
            Direction::Forward => Vector3::new(1.0, 0.0, 0.0),
            Direction::Backward => Vector3::new(-1.0, 0.0, 0.0),
            Direction::Left => Vector3::new(0.0, 1.0, 0.0),
            Direction::Right => Vector3::new(0.0, -1.0, 0.0),
        }
    }

    /// `forward`, `backward`, `left` or `right`.
    pub fn name(self) -> &'static str {
        match self {
            Direction::Forward => "forward",
            Direction::Backward => "backward",
            Direction::Left => "left",
            Direction::Right => "right",
        }
    }
}

impl fmt::Display for Direction {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// The reachable piece of a straight foot path.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReachSegment {
    /// The leg.
    pub leg: LegId,
    /// The point the line passes through (body frame, mm); `t = 0`.
    pub through_body: Point3<f64>,
    /// Unit direction of the line (body frame).
    pub direction_body: Vector3<f64>,
    /// Signed distance (mm) from `through_body` to the start (≤ 0).
    pub t_start_mm: Millimetres,
    /// Signed distance (mm) from `through_body` to the end (≥ 0).
    pub t_end_mm: Millimetres,
}

impl ReachSegment {
    /// The point at signed distance `t` (mm) along the line.
    pub fn point_at(&self, t_mm: Millimetres) -> Point3<f64> {
        self.through_body + self.direction_body * t_mm
    }
    /// The start point (body frame): the end opposite to `direction_body`.
    pub fn start_body(&self) -> Point3<f64> {
        self.point_at(self.t_start_mm)
    }
    /// The end point (body frame), in `direction_body`.
    pub fn end_body(&self) -> Point3<f64> {
        self.point_at(self.t_end_mm)
    }
    /// Length of the segment (mm).
    pub fn length_mm(&self) -> Millimetres {
        self.t_end_mm - self.t_start_mm
    }
}

/// Why no segment could be computed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ReachError {
    /// The direction is zero, not finite, or not in the body x–y plane.
    #[error("direction ({x}, {y}, {z}) must be a finite, non-zero vector in the body x-y plane")]
    BadDirection {
        /// x component.
        x: f64,
        /// y component.
        y: f64,
        /// z component.
        z: f64,
    },
    /// The point the line should pass through is itself unreachable.
    #[error("{leg}: the line's base point ({:.3}, {:.3}, {:.3}) mm (body frame) is not reachable: {source}", point_body_mm[0], point_body_mm[1], point_body_mm[2])]
    BaseUnreachable {
        /// The leg.
        leg: LegId,
        /// The base point (body frame, mm).
        point_body_mm: [f64; 3],
        /// The IK failure at the base point.
        source: IkError,
    },
}

/// The reachable segment of the line through `through_body` along
/// `direction_body` (normalised here; must lie in the body x–y plane).
pub fn reach_segment(
    robot: &Robot,
    leg: LegId,
    through_body: Point3<f64>,
    direction_body: Vector3<f64>,
    knee: Knee,
) -> Result<ReachSegment, ReachError> {
    let bad = ReachError::BadDirection {
        x: direction_body.x,
        y: direction_body.y,
        z: direction_body.z,
    };
    let norm = direction_body.norm();
    if !norm.is_finite() || norm == 0.0 || direction_body.z.abs() > 1e-12 * norm {
        return Err(bad);
    }
    let dir = direction_body / norm;
    if let Err(source) = solve_body(robot, leg, &through_body, knee) {
        return Err(ReachError::BaseUnreachable {
            leg,
            point_body_mm: [through_body.x, through_body.y, through_body.z],
            source,
        });
    }
    let ok = |t: f64| solve_body(robot, leg, &(through_body + dir * t), knee).is_ok();
    let l = robot.leg(leg);
    // No reachable point lies farther from the base point than twice the
    // leg's full length plus the mount height difference.
    let limit = 2.0 * (l.reach_radius_mm() + l.dh[0].d_mm.abs()) + 2.0 * SCAN_STEP_MM;
    Ok(ReachSegment {
        leg,
        through_body,
        direction_body: dir,
        t_start_mm: -reachable_extent_mm(|t| ok(-t), limit),
        t_end_mm: reachable_extent_mm(ok, limit),
    })
}

/// How far (mm, ≥ 0) a path `t ↦ point` stays reachable from `t = 0` on,
/// given `ok(t)` for its points: walked in steps of [`SCAN_STEP_MM`] up to
/// `limit_mm` (returned, less the last step, when the walk gets there),
/// then the first boundary bisected to [`BOUNDARY_TOLERANCE_MM`]. `ok(0)`
/// is assumed.
pub(crate) fn reachable_extent_mm(ok: impl Fn(f64) -> bool, limit_mm: f64) -> f64 {
    let mut inside = 0.0;
    let mut k = 1.0;
    loop {
        let t = k * SCAN_STEP_MM;
        if t > limit_mm {
            return inside;
        }
        if !ok(t) {
            break;
        }
        inside = t;
        k += 1.0;
    }
    let mut outside = inside + SCAN_STEP_MM;
    while outside - inside > BOUNDARY_TOLERANCE_MM {
        let mid = 0.5 * (inside + outside);
        if mid <= inside || mid >= outside {
            break;
        }
        if ok(mid) {
            inside = mid;
        } else {
            outside = mid;
        }
    }
    inside
}

/// The reachable segment through the leg's neutral foot position at
/// body-frame height `z_body_mm` along a named direction, with the robot's
/// default knee branch unless one is given.
pub fn reach_along(
    robot: &Robot,
    leg: LegId,
    direction: Direction,
    z_body_mm: Millimetres,
    knee: Option<Knee>,
) -> Result<ReachSegment, ReachError> {
    let through = robot.leg(leg).neutral_foot_body(z_body_mm);
    reach_segment(
        robot,
        leg,
        through,
        direction.unit_body(),
        knee.unwrap_or(robot.default_knee),
    )
}

/// A leg's reachable region in its vertical plane, for the reach map.
#[derive(Debug, Clone, PartialEq)]
pub struct WorkspaceMap {
    /// The leg.
    pub leg: LegId,
    /// Foot positions (r, z) in mm: r along the coxa direction from the coxa
    /// axis, z the leg-frame height, for a grid of femur and tibia angles
    /// inside their limits.
    pub points: Vec<(f64, f64)>,
    /// The region's edges where one joint sits at a limit, labelled like
    /// `q2 = -80°`.
    pub limit_curves: Vec<(String, Vec<(f64, f64)>)>,
    /// How many tibia angles each femur angle has in `points` (the
    /// grid's row length: `points[i * q3_samples + k]`).
    pub q3_samples: usize,
    /// The femur joint (r, z).
    pub femur_joint: (f64, f64),
    /// L2 + L3 (mm).
    pub max_reach_mm: f64,
    /// |L2 − L3| (mm).
    pub min_reach_mm: f64,
}

/// Where a gait's stance lies on a leg's reach map: the stance height in
/// the leg frame, and the horizontal distances from the coxa axis that the
/// leg's reach segment and the part of it in use (the ¾ rule) cover.
#[derive(Debug, Clone, PartialEq)]
pub struct StanceOnMap {
    /// The gait's name.
    pub gait: String,
    /// The stance height as the leg-frame z (mm).
    pub z_mm: f64,
    /// Smallest and largest distance from the coxa axis over the reach
    /// segment (mm).
    pub segment_r_mm: (f64, f64),
    /// The same over the part in use (mm).
    pub used_r_mm: (f64, f64),
}

/// The stance of `table` on the reach map of `leg` (`None` when the table
/// has no reach record for that leg).
pub fn stance_on_map(
    robot: &Robot,
    leg: LegId,
    table: &crate::table::GaitTable,
) -> Option<StanceOnMap> {
    let l = robot.leg(leg);
    let r = table.reach.iter().find(|r| r.leg == leg)?;
    // Distances from the coxa axis along each straight part, sampled (a
    // turning gait's arcs are close to their chords at these sizes).
    let span = |a: &nalgebra::Point3<f64>, b: &nalgebra::Point3<f64>| {
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for k in 0..=64 {
            let p = a + (b - a) * (f64::from(k) / 64.0);
            let q = l.leg_from_body_point(&p);
            let d = q.x.hypot(q.y);
            lo = lo.min(d);
            hi = hi.max(d);
        }
        (lo, hi)
    };
    let z_mm = l
        .leg_from_body_point(&nalgebra::Point3::new(
            r.used_start_mm.x,
            r.used_start_mm.y,
            table.stance_height_mm,
        ))
        .z;
    Some(StanceOnMap {
        gait: table.gait_name.clone(),
        z_mm,
        segment_r_mm: span(&r.segment_start_mm, &r.segment_end_mm),
        used_r_mm: span(&r.used_start_mm, &r.used_end_mm),
    })
}

/// Samples the reachable region of `leg` in its vertical plane: femur and
/// tibia angles over their limits in steps of `step_deg`, coxa along its
/// plane (θ1 = 0).
pub fn workspace_map(robot: &Robot, leg: LegId, step_deg: f64) -> WorkspaceMap {
    use crate::kinematics::foot_leg;
    let l = robot.leg(leg);
    let q1 = -l.dh[0].theta_offset_rad;
    let step = step_deg.max(0.05).to_radians();
    let span = |j: usize| {
        let (lo, hi) = (l.limits[j].min_rad, l.limits[j].max_rad);
        let n = ((hi - lo) / step).ceil().max(1.0) as usize;
        (0..=n).map(move |k| lo + (hi - lo) * k as f64 / n as f64)
    };
    let at = |q2: f64, q3: f64| {
        let p = foot_leg(l, &[q1, q2, q3]);
        (p.x, p.z)
    };
    let mut points = Vec::new();
    for q2 in span(1) {
        for q3 in span(2) {
            points.push(at(q2, q3));
        }
    }
    let deg = |r: f64| format!("{:.0}°", r.to_degrees());
    let (l2, l3) = (l.limits[1], l.limits[2]);
    let limit_curves = vec![
        (
            format!("q2 = {}", deg(l2.min_rad)),
            span(2).map(|q3| at(l2.min_rad, q3)).collect(),
        ),
        (
            format!("q2 = {}", deg(l2.max_rad)),
            span(2).map(|q3| at(l2.max_rad, q3)).collect(),
        ),
        (
            format!("q3 = {}", deg(l3.min_rad)),
            span(1).map(|q2| at(q2, l3.min_rad)).collect(),
        ),
        (
            format!("q3 = {}", deg(l3.max_rad)),
            span(1).map(|q2| at(q2, l3.max_rad)).collect(),
        ),
    ];
    WorkspaceMap {
        q3_samples: span(2).count(),
        leg,
        points,
        limit_curves,
        femur_joint: (l.l1_mm(), l.dh[0].d_mm),
        max_reach_mm: l.l2_mm() + l.l3_mm(),
        min_reach_mm: (l.l2_mm() - l.l3_mm()).abs(),
    }
}

#[cfg(test)]
mod tests {
    use std::cell::Cell;

    use super::*;

    #[test]
    fn the_first_boundary_is_bisected_to_the_tolerance_and_no_further() {
        let boundary = 1.234_567;
        let calls = Cell::new(0);
        let ok = |t: f64| {
            calls.set(calls.get() + 1);
            t <= boundary
        };
        let t = reachable_extent_mm(ok, 10.0);
        assert!(
            t <= boundary && boundary - t <= BOUNDARY_TOLERANCE_MM,
            "{t}"
        );
        // Five scan steps (0.25 … 1.25 mm), then one halving per call from
        // 0.25 mm down to the tolerance: 0.25 / 2^28 < 1e-9 ≤ 0.25 / 2^27.
        let halvings = (SCAN_STEP_MM / BOUNDARY_TOLERANCE_MM).log2().ceil() as usize;
        assert_eq!(halvings, 28);
        assert_eq!(calls.get(), 5 + halvings);
    }

    #[test]
    fn a_path_reachable_up_to_the_limit_stops_at_the_last_step_inside_it() {
        // The limit on the scan grid is itself a step inside; the next one
        // is past it.
        assert_eq!(reachable_extent_mm(|_| true, 1.0), 1.0);
        assert_eq!(reachable_extent_mm(|_| true, 1.1), 1.0);
        assert_eq!(reachable_extent_mm(|_| true, 0.1), 0.0);
        // A boundary in the first step is still bisected.
        let t = reachable_extent_mm(|t| t <= 0.1, 1.0);
        assert!((0.1 - t).abs() <= BOUNDARY_TOLERANCE_MM, "{t}");
    }
}
