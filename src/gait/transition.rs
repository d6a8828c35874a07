//! Transition tables: from one gait's cycle-end pose to another gait's
//! start pose, each foot re-placed by one swing, with sway.

use nalgebra::{Point2, Point3, Vector2, Vector3};

use super::plan::{
    Ease, PlanError, Pose, Segment, compensate_frames, interpolate, servo_frames, swing_segments,
};
use super::stability::incentre;
use super::sway::sway_offset;
use super::{GaitSpec, Timing};
use crate::robot::{LegId, Robot};
use crate::table::{GaitTable, Phase};
use spider_table::MAX_NAME_BYTES;

/// Feet closer than this to their target (mm) are not re-placed by a
/// transition.
pub const TRANSITION_TOLERANCE_MM: f64 = 1e-6;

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
/// margin and every servo within its load allowance (`max_load_fraction`);
/// otherwise in the first order that does, searched depth first (a prefix
/// whose sway cannot keep the margin is not extended), else in the first
/// that keeps the margin alone. When no order keeps the margin, `to`'s
/// swing order is planned with the best sways found and the
/// shortfalls noted, so that the check reports them.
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
    if name.len() > MAX_NAME_BYTES {
        return Err(fail(format!(
            "the table name '{name}' is longer than {MAX_NAME_BYTES} bytes; use shorter gait names (or export without transitions)"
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
        yaw: 0.0,
        feet: from_end.feet_body_mm.map(|p| body0 + p.coords),
    };
    let mut segments = Vec::new();
    let mut order = Vec::new();
    // Keeping the load allowance too, else the margin alone (the check
    // then reports the servos over their allowance).
    let found = [true, false].into_iter().any(|keep_load| {
        segments.clear();
        order.clear();
        search.depth_first(start, keep_load, &mut segments, &mut order)
    });
    let (segments, order, notes) = if found {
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

/// A transition between two gaits of a set, planned and checked.
#[derive(Debug, Clone)]
pub struct PlannedTransition {
    /// Indices of the gait it leaves and the gait it joins, in the set.
    pub from: usize,
    /// See `from`.
    pub to: usize,
    /// The table, `FROM-to-TO`.
    pub table: GaitTable,
    /// Its [`super::check::check_transition`] report.
    pub report: super::CheckReport,
}

/// The transition from every gait of `gaits` (each table with the spec it
/// was planned from) to every other, in order (from the first gait to the
/// second, the third …, then from the second), planned and checked: what
/// an export writes and a report shows. `progress` hears `A-to-B:
/// planning` before each.
pub fn plan_transitions_between(
    robot: &Robot,
    gaits: &[(&GaitTable, &GaitSpec)],
    progress: &mut dyn FnMut(&str),
) -> Result<Vec<PlannedTransition>, PlanError> {
    let mut out = Vec::new();
    for (i, (from, _)) in gaits.iter().enumerate() {
        for (j, (to, to_spec)) in gaits.iter().enumerate() {
            if from.gait_name == to.gait_name {
                continue;
            }
            progress(&format!("{}-to-{}: planning", from.gait_name, to.gait_name));
            let table = plan_transition(robot, from, to, to_spec)?;
            let report = super::check::check_transition(robot, from, &table, to);
            out.push(PlannedTransition {
                from: i,
                to: j,
                table,
                report,
            });
        }
    }
    Ok(out)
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
    /// and, with `keep_load`, every servo within its load allowance (then
    /// `segments` and `order` hold it).
    fn depth_first(
        &self,
        pose: Pose,
        keep_load: bool,
        segments: &mut Vec<Segment>,
        order: &mut Vec<LegId>,
    ) -> bool {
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
            let load_kept = !keep_load
                || super::check::max_servo_load(self.robot, &t)
                    .is_none_or(|peak| peak.within_limit());
            if t.min_margin().0 >= self.spec.min_stability_margin_mm && load_kept {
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
                if self.depth_first(next, keep_load, segments, order) {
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
                ease: Ease::Smoothstep,
                from: *pose,
                to: moved,
            });
            *pose = moved;
        }
        let (swing, down) = swing_segments(
            *pose,
            leg,
            landing,
            self.spec.lift_height_mm,
            self.spec.frames.swing,
        );
        segments.extend(swing);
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
                ease: Ease::Smoothstep,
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
        let mut frames = match self.spec.timing {
            Timing::Uniform { .. } => interpolate(robot, knee, segments, period),
            Timing::Servo(timing) => {
                let mut timed = segments.to_vec();
                servo_frames(robot, knee, self.spec, &timing, &mut timed);
                interpolate(robot, knee, &timed, period)
            }
        };
        let mut notes = notes;
        if self.spec.sag_compensation {
            notes.extend(compensate_frames(robot, self.spec, &mut frames));
        }
        GaitTable {
            robot_name: robot.name.clone(),
            gait_name: name,
            direction_name: None,
            direction_body: Vector2::zeros(),
            turn: None,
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
            min_swing_clearance_mm: to.min_swing_clearance_mm,
            reach: to.reach,
            frames,
            notes,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn shipped() -> (Robot, GaitSpec) {
        let robot = crate::test_support::shipped_robot();
        let spec = crate::test_support::shipped_gait("forward");
        (robot, spec)
    }

    #[test]
    fn a_leg_at_its_target_is_always_feasible_and_a_leg_to_move_needs_a_wide_triangle() {
        let (robot, spec) = shipped();
        let to = crate::gait::plan(&robot, &spec).expect("plan");
        let body0 = Point3::new(0.0, 0.0, -to.stance_height_mm);
        let target = to.frames[to.frames.len() - 1]
            .feet_body_mm
            .map(|p| body0 + p.coords);
        let search = TransitionSearch {
            robot: &robot,
            to: &to,
            spec: &spec,
            body0,
            target,
        };
        // Leg1 stands on its target; the three others nearly in a line,
        // so the circle inscribed in them is far below the margin.
        let z = target[0].z;
        let mut pose = Pose {
            body: body0,
            yaw: 0.0,
            feet: [
                target[0],
                Point3::new(0.0, 150.0, z),
                Point3::new(0.0, 0.0, z),
                Point3::new(1.0, -150.0, z),
            ],
        };
        let others = [pose.feet[1].xy(), pose.feet[2].xy(), pose.feet[3].xy()];
        assert!(incentre(&others).1 < spec.min_stability_margin_mm);
        assert!(
            search.feasible(&pose, LegId::ALL[0]),
            "a leg already at its target has nothing to swing"
        );
        // Within the tolerance of its target: still at it.
        pose.feet[0].x += 0.5 * TRANSITION_TOLERANCE_MM;
        assert!(search.feasible(&pose, LegId::ALL[0]));
        // Away from it, the same narrow triangle refuses the swing ...
        pose.feet[0].x += 10.0;
        assert!(!search.feasible(&pose, LegId::ALL[0]));
        // ... and a wide one (the target stance's other three) allows it.
        pose.feet[1..].copy_from_slice(&target[1..]);
        let others = [pose.feet[1].xy(), pose.feet[2].xy(), pose.feet[3].xy()];
        assert!(incentre(&others).1 >= spec.min_stability_margin_mm);
        assert!(search.feasible(&pose, LegId::ALL[0]));
    }
}
