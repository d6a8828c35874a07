//! Properties of the shipped gaits, checked from the table itself (not
//! through `gait::check`), and gait-file errors.
//!
//! New gait invariants go here; `spider-gait` CLI behaviour goes in
//! tests/cli/gait.rs.

use std::path::{Path, PathBuf};

use nalgebra::{Point2, Vector3};
use spider_kit::gait::stability::stability_margin;
use spider_kit::gait::turn::world_from_body;
use spider_kit::gait::{self, GaitSpec, IssueKind, PushStyle};
use spider_kit::kinematics::foot_leg;
use spider_kit::robot::{self, LegId, Robot};
use spider_kit::table::{GaitTable, Phase};
use spider_kit::units::rad_to_deg;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn shipped_robot() -> Robot {
    robot::load(&root().join("robots/spider.yaml")).unwrap()
}

fn shipped_gaits() -> Vec<(PathBuf, GaitSpec)> {
    let mut paths: Vec<PathBuf> = std::fs::read_dir(root().join("gaits"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "yaml"))
        .collect();
    paths.sort();
    assert_eq!(
        paths.len(),
        6,
        "forward, backward, left, right, turn-left, turn-right"
    );
    paths
        .into_iter()
        .map(|p| {
            let spec = gait::load(&p).unwrap_or_else(|e| panic!("{e}"));
            (p, spec)
        })
        .collect()
}

fn tables() -> Vec<(GaitSpec, GaitTable)> {
    let robot = shipped_robot();
    shipped_gaits()
        .into_iter()
        .map(|(_, spec)| {
            let table = gait::plan(&robot, &spec).unwrap_or_else(|e| panic!("{e}"));
            (spec, table)
        })
        .collect()
}

#[test]
fn every_shipped_gait_passes_its_checks_with_a_positive_required_margin() {
    let robot = shipped_robot();
    for (spec, table) in tables() {
        assert!(spec.min_stability_margin_mm > 0.0, "{}", spec.name);
        let report = gait::check(&robot, &table);
        assert!(report.passed(), "{}: {:#?}", spec.name, report.issues);
        assert!(report.min_margin.0 >= spec.min_stability_margin_mm);
    }
}

#[test]
fn swing_order_is_the_configured_one() {
    for (spec, table) in tables() {
        let mut order: Vec<LegId> = Vec::new();
        for f in &table.frames {
            if let Some(l) = f.swing_leg {
                if order.last() != Some(&l) {
                    order.push(l);
                }
            }
        }
        assert_eq!(order, spec.swing_order.to_vec(), "{}", spec.name);
        // The paper's forward order.
        if spec.name == "forward" {
            assert_eq!(
                order,
                [
                    LegId::FrontRight,
                    LegId::BackLeft,
                    LegId::BackRight,
                    LegId::FrontLeft
                ]
            );
        }
    }
}

#[test]
fn every_joint_is_inside_its_limits_and_fk_gives_the_feet() {
    let robot = shipped_robot();
    for (spec, table) in tables() {
        for f in &table.frames {
            for leg in LegId::ALL {
                let l = robot.leg(leg);
                let command = f.joints_rad[leg.index()].unwrap_or_else(|| {
                    panic!("{} frame {}: {leg} has no angles", spec.name, f.index)
                });
                // The shipped gaits are sag-compensated: the table holds
                // commands, and the plan is the command less the offset.
                assert!(f.sag_offset_rad.is_some(), "{}", spec.name);
                let q = f.planned_rad()[leg.index()].unwrap();
                for angles in [command, q] {
                    for (j, (limits, qj)) in l.limits.iter().zip(angles).enumerate() {
                        assert!(
                            limits.contains(qj),
                            "{} frame {} {leg} q{}",
                            spec.name,
                            f.index,
                            j + 1
                        );
                    }
                }
                let fk_body = l.body_from_leg_point(&foot_leg(l, &q));
                let err = (fk_body - f.feet_body_mm[leg.index()]).norm();
                assert!(
                    err < 1e-9,
                    "{} frame {} {leg}: FK off by {err} mm",
                    spec.name,
                    f.index
                );
                // Body and world feet agree through the body pose.
                let world = gait::turn::world_from_body(
                    &f.body_world_mm,
                    f.body_yaw_rad,
                    &f.feet_body_mm[leg.index()],
                );
                assert!((world - f.feet_world_mm[leg.index()]).norm() < 1e-9);
            }
        }
    }
}

#[test]
fn stance_feet_do_not_move_in_the_world() {
    for (spec, table) in tables() {
        let n = table.frames.len();
        for k in 0..n {
            let (a, b) = (&table.frames[k], &table.frames[(k + 1) % n]);
            // The next cycle's first frame: one stride (or turn) on.
            let b = if k + 1 == n {
                table.frame_cycles_on(b, 1.0)
            } else {
                b.clone()
            };
            for i in 0..4 {
                if a.stance[i] && b.stance[i] {
                    let slip = (b.feet_world_mm[i] - a.feet_world_mm[i]).norm();
                    assert!(
                        slip < 1e-9,
                        "{} frame {} leg {}: slip {slip}",
                        spec.name,
                        b.index,
                        i + 1
                    );
                    assert!(
                        a.feet_world_mm[i].z.abs() < 1e-9,
                        "stance feet stand on the ground"
                    );
                }
            }
            // Exactly one leg is in the air during a swing, none otherwise.
            let swinging = a.stance.iter().filter(|s| !**s).count();
            assert_eq!(
                swinging,
                usize::from(a.phase.is_swing()),
                "{} frame {}",
                spec.name,
                a.index
            );
        }
    }
}

#[test]
fn strides_lie_in_the_outer_reach_fraction_and_are_equal() {
    for (spec, table) in tables().into_iter().filter(|(s, _)| s.turn.is_none()) {
        let d = Vector3::new(table.direction_body.x, table.direction_body.y, 0.0);
        for r in &table.reach {
            let t = |p: &nalgebra::Point3<f64>| (p - r.neutral_body_mm).dot(&d);
            let (seg_start, seg_end) = (t(&r.segment_start_mm), t(&r.segment_end_mm));
            let len = seg_end - seg_start;
            let f = spec.reach_fraction;
            let (back, front) = (t(&r.stroke_back_mm), t(&r.stroke_front_mm));
            assert!(
                (front - back - table.stride_mm).abs() < 1e-9,
                "{} {}",
                spec.name,
                r.leg
            );
            // Which side is outer follows the leg's place on the body: the
            // front legs for forward/backward walking use the front part,
            // the rear legs the rear part; the left legs for left/right
            // walking use the left part, the right legs the right part.
            let ahead = r.neutral_body_mm.coords.dot(&d) >= 0.0;
            let outer_is_end = r.used_part == spider_kit::table::UsedPart::Leading;
            assert_eq!(ahead, outer_is_end);
            match spec.direction.name.map(|n| n.name()) {
                Some("forward") => assert_eq!(ahead, r.leg.is_front()),
                Some("backward") => assert_eq!(ahead, !r.leg.is_front()),
                Some("left") => assert_eq!(ahead, r.leg.is_left()),
                Some("right") => assert_eq!(ahead, !r.leg.is_left()),
                other => panic!("unexpected direction {other:?}"),
            }
            let eps = 1e-9;
            if outer_is_end {
                assert!(
                    back >= seg_end - f * len - eps && front <= seg_end + eps,
                    "{} {}",
                    spec.name,
                    r.leg
                );
            } else {
                assert!(
                    back >= seg_start - eps && front <= seg_start + f * len + eps,
                    "{} {}",
                    spec.name,
                    r.leg
                );
            }
            // Front ¾ / rear ¾ in body coordinates for forward walking.
            if spec.direction.name.map(|n| n.name()) == Some("forward") {
                let x = |p: &nalgebra::Point3<f64>| p.x;
                let (lo, hi) = (x(&r.segment_start_mm), x(&r.segment_end_mm));
                let quarter = (hi - lo) * (1.0 - f);
                if r.leg.is_front() {
                    assert!(x(&r.stroke_back_mm) >= lo + quarter - eps);
                } else {
                    assert!(x(&r.stroke_front_mm) <= hi - quarter + eps);
                }
            }
        }
        // Every leg's world travel in its swing is one stride.
        for leg in LegId::ALL {
            let i = leg.index();
            let air: Vec<usize> = (0..table.frames.len())
                .filter(|&k| !table.frames[k].stance[i])
                .collect();
            let first = air[0];
            let last = *air.last().unwrap();
            assert_eq!(last - first + 1, air.len(), "one swing per cycle");
            let n = table.frames.len();
            let before = if first == 0 {
                table.frames[n - 1].feet_world_mm[i] - d * table.stride_mm
            } else {
                table.frames[first - 1].feet_world_mm[i]
            };
            let travel = table.frames[last].feet_world_mm[i] - before;
            assert!(
                (travel - d * table.stride_mm).norm() < 1e-9,
                "{} {leg}",
                spec.name
            );
        }
    }
}

#[test]
fn one_cycle_advances_the_body_by_one_stride_and_restores_the_pose() {
    for (spec, table) in tables().into_iter().filter(|(s, _)| s.turn.is_none()) {
        let d = Vector3::new(table.direction_body.x, table.direction_body.y, 0.0);
        let last = table.frames.last().unwrap();
        // The start pose is the last frame one stride back; the body starts
        // at the world origin (above the ground).
        let start_body = last.body_world_mm - d * table.stride_mm;
        assert!(start_body.xy().coords.norm() < 1e-9, "{}", spec.name);
        assert!((start_body.z + table.stance_height_mm).abs() < 1e-12);
        // After the cycle the body is one stride on and every foot is where
        // it was relative to the body: the next cycle's frame 0 follows.
        let first = &table.frames[0];
        for i in 0..4 {
            assert!(first.feet_world_mm[i].z >= 0.0);
        }
        let total: f64 = table
            .frames
            .windows(2)
            .map(|w| (w[1].body_world_mm - w[0].body_world_mm).dot(&d))
            .sum::<f64>()
            + (first.body_world_mm - start_body).dot(&d);
        assert!(
            (total - table.stride_mm).abs() < 1e-9,
            "{}: body advanced {total}",
            spec.name
        );
        // The end pose is the planned start pose relative to the body: each
        // foot at the back of its stroke, staggered by a quarter stride per
        // place in the swing order when the push is shared.
        for leg in LegId::ALL {
            let k = spec.swing_order.iter().position(|&l| l == leg).unwrap() as f64;
            let stagger = if spec.push == PushStyle::Shared {
                k * table.stride_mm / 4.0
            } else {
                0.0
            };
            let want = table.reach[leg.index()].stroke_back_mm + d * stagger;
            let got = last.feet_body_mm[leg.index()];
            assert!(
                (got - want).norm() < 1e-9,
                "{} {leg}: {got} vs {want}",
                spec.name
            );
        }
        let pushes = table
            .frames
            .iter()
            .filter(|f| f.phase == Phase::Push)
            .count();
        assert!(pushes > 0);
        // Servo-timed: each push gets at least the file's frames.
        let stretches = table
            .frames
            .iter()
            .zip(table.frames.iter().skip(1).chain(table.frames.first()))
            .filter(|(a, b)| a.phase == Phase::Push && b.phase != Phase::Push)
            .count();
        if spec.push == PushStyle::Shared {
            assert_eq!(stretches, 4, "{}", spec.name);
            assert!(pushes as u32 >= 4 * spec.frames.push, "{}", spec.name);
        }
    }
}

#[test]
fn the_papers_plain_sequence_tips_and_the_tool_says_so() {
    let robot = shipped_robot();
    let mut spec = gait::load(&root().join("gaits/forward.yaml")).unwrap();
    spec.push = PushStyle::Single;
    spec.sway = false;
    spec.reach_clearance_mm = 0.0;
    let table = gait::plan(&robot, &spec).unwrap();
    let report = gait::check(&robot, &table);
    assert!(!report.passed());
    let (m, frame) = report.min_margin;
    assert!(m < 0.0, "the plain sequence tips: margin {m}");
    // It tips when Leg1 (front right) lifts, right after the push.
    assert_eq!(table.frames[frame].swing_leg, Some(LegId::FrontRight));
    assert!(
        report
            .issues
            .iter()
            .any(|i| i.kind == gait::IssueKind::Margin)
    );

    // With sway but a single push at full 3/4 reach, sway cannot fix it and
    // the planner says why.
    spec.sway = true;
    let table = gait::plan(&robot, &spec).unwrap();
    assert!(!table.notes.is_empty());
    assert!(
        table.notes[0].contains("sway before lifting Leg1 (FR)"),
        "{}",
        table.notes[0]
    );
    assert!(
        table.notes[0].contains("takes a foot out of reach or a joint past its limit"),
        "{}",
        table.notes[0]
    );
}

#[test]
fn generation_is_deterministic() {
    let robot = shipped_robot();
    for (_, spec) in shipped_gaits() {
        let a = serde_json::to_string(&gait::plan(&robot, &spec).unwrap().document()).unwrap();
        let b = serde_json::to_string(&gait::plan(&robot, &spec).unwrap().document()).unwrap();
        assert_eq!(a, b);
    }
}

// ---- gait-file errors -------------------------------------------------

/// The first shipped forward gait (docs/examples/forward-paper-stance.yaml,
/// uniform timing and every field spelled out) with `from` replaced.
fn paper_stance_forward_with(from: &str, to: &str) -> String {
    let text =
        std::fs::read_to_string(root().join("docs/examples/forward-paper-stance.yaml")).unwrap();
    assert_eq!(text.matches(from).count(), 1, "'{from}' must occur once");
    text.replacen(from, to, 1)
}

fn gait_error(text: &str) -> String {
    gait::load_str(text, Path::new("gaits/bad.yaml"))
        .unwrap_err()
        .to_string()
}

fn line_of(text: &str, needle: &str) -> usize {
    text.lines().position(|l| l.contains(needle)).unwrap() + 1
}

#[test]
fn bad_gait_files_name_file_line_and_problem() {
    let cases: Vec<(&str, &str, &str, &str)> = vec![
        (
            "lift_height_mm: 40",
            "lift_height_mm: 40\nhop: true",
            "hop: true",
            "unknown field `hop`",
        ),
        (
            "direction: forward",
            "direction: upward",
            "direction: upward",
            "direction 'upward' is not forward, backward, left, right or a vector [x, y]",
        ),
        (
            "direction: forward",
            "direction: [0.5, 0.5]",
            "direction: [0.5, 0.5]",
            "must be a unit vector (its length is 0.707107)",
        ),
        (
            "direction: forward",
            "direction: [0, 0]",
            "direction: [0, 0]",
            "must be a finite, non-zero vector",
        ),
        (
            "swing_order: [1, 3, 4, 2]",
            "swing_order: [1, 3, 3, 2]",
            "swing_order",
            "swing_order names leg 3 twice",
        ),
        (
            "swing_order: [1, 3, 4, 2]",
            "swing_order: [1, 3, 4]",
            "swing_order",
            "swing_order must name all four legs once",
        ),
        (
            "swing_order: [1, 3, 4, 2]",
            "swing_order: [1, 3, 4, 5]",
            "swing_order",
            "swing_order holds 5",
        ),
        (
            "reach_fraction: 0.75",
            "reach_fraction: 1.5",
            "reach_fraction",
            "reach_fraction must lie in (0, 1], got 1.5",
        ),
        (
            "reach_fraction: 0.75",
            "reach_fraction: .nan",
            "reach_fraction",
            "reach_fraction must be a finite number, got NaN",
        ),
        (
            "stance_height_mm: -110",
            "stance_height_mm: 110",
            "stance_height_mm",
            "stance_height_mm is the body-frame z of the feet and must be negative",
        ),
        (
            "lift_height_mm: 40",
            "lift_height_mm: -4",
            "lift_height_mm",
            "lift_height_mm must be positive, got -4",
        ),
        (
            "{swing: 20,",
            "{swing: 2,",
            "frames:",
            "frames.swing must be at least 3 (lift, carry, place), got 2",
        ),
        (
            "push: shared",
            "push: sometimes",
            "push: sometimes",
            "unknown variant `sometimes`",
        ),
        (
            "cycle_time_ms: 10000",
            "cycle_time_ms: 0",
            "cycle_time_ms",
            "cycle_time_ms must lie within [1, 3600000] ms, got 0",
        ),
        (
            "cycle_time_ms: 10000",
            "cycle_time_ms: soon",
            "cycle_time_ms",
            "invalid floating point",
        ),
        (
            "neutral: robot",
            "neutral: {reach_mm: -3}",
            "neutral:",
            "neutral reach_mm must be a positive finite number up to 10000 mm, got -3",
        ),
        (
            "reach_clearance_mm: 30",
            "reach_clearance_mm: -1",
            "reach_clearance_mm",
            "reach_clearance_mm must be >= 0, got -1",
        ),
        (
            "direction: forward",
            "direction: forward\nturn: {towards: left}",
            "turn:",
            "a turn with a `direction` is a curved walk and needs turn.radius_mm",
        ),
        (
            "direction: forward",
            "turn: {towards: left, radius_mm: 500}",
            "turn:",
            "turn.radius_mm is the radius of a curved walk and needs a `direction`",
        ),
        (
            "direction: forward",
            "turn: {towards: left, centre_mm: [0, 0], radius_mm: 500}",
            "turn:",
            "turn gives both centre_mm (a turn in place) and radius_mm (a curved walk)",
        ),
        (
            "direction: forward",
            "direction: forward\nturn: {towards: left, radius_mm: 0}",
            "turn:",
            "turn.radius_mm must be positive, got 0",
        ),
        (
            "direction: forward",
            "turn: {towards: up}",
            "turn:",
            "unknown variant `up`",
        ),
        (
            "direction: forward",
            "turn: {towards: left, angle_deg: 30}",
            "turn:",
            "unknown field `angle_deg`",
        ),
        (
            "direction: forward",
            "turn: {towards: left, centre_mm: [.nan, 0]}",
            "turn:",
            "turn.centre_mm must be a finite number, got NaN",
        ),
    ];
    for (from, to, at, want) in cases {
        let text = paper_stance_forward_with(from, to);
        let msg = gait_error(&text);
        let line = line_of(&text, at);
        assert!(
            msg.starts_with(&format!("gaits/bad.yaml:{line}:")),
            "{to}: {msg}"
        );
        assert!(msg.contains(want), "{to}: {msg}");
    }
    let missing = paper_stance_forward_with("min_stability_margin_mm: 15\n", "");
    assert!(gait_error(&missing).contains("missing field `min_stability_margin_mm`"));
    let aimless = paper_stance_forward_with("direction: forward\n", "");
    assert!(
        gait_error(&aimless).contains(
            "missing field `direction`; give the travel direction, or `turn` to turn in place"
        ),
        "{}",
        gait_error(&aimless)
    );
    for junk in ["", "[1, 2]", "name: [", "\u{0}"] {
        assert!(gait_error(junk).starts_with("gaits/bad.yaml:"), "{junk:?}");
    }
}

#[test]
fn an_unreachable_stance_height_is_a_plan_error() {
    let robot = shipped_robot();
    let text = paper_stance_forward_with("stance_height_mm: -110", "stance_height_mm: -400");
    let spec = gait::load_str(&text, Path::new("x.yaml")).unwrap();
    let err = gait::plan(&robot, &spec).unwrap_err().to_string();
    assert!(
        err.contains("gait 'forward-paper-stance': Leg1 (FR): the line's base point"),
        "{err}"
    );
    assert!(err.contains("change stance_height_mm"), "{err}");
}

/// The static servo load (docs/gaits.md "Servo load"): the shipped forward
/// gait asks its FL femur for 76 % of the stall torque, within the 80 %
/// allowance; the first shipped one (-110 mm stance) held it at the stall
/// torque on three feet and fails the `load` check there; the paper's
/// plain sequence, on its frames that stand, needs more than the stall
/// torque.
#[test]
fn servo_load_figures_of_the_shipped_forward_gait_and_the_plain_sequence() {
    use spider_kit::gait::check::max_servo_load;
    let robot = shipped_robot();
    let forward = plan_file(&robot, "gaits/forward.yaml");
    let peak = max_servo_load(&robot, &forward).expect("frames stand");
    assert_eq!(
        (peak.frame, peak.leg, peak.joint),
        (40, LegId::FrontLeft, 2)
    );
    assert!((peak.torque_nm - 0.84).abs() < 0.005, "{peak:?}");
    assert!(peak.within_limit() && peak.fraction > 0.75, "{peak:?}");
    let first = plan_file(&robot, "docs/examples/forward-paper-stance.yaml");
    let peak = max_servo_load(&robot, &first).expect("frames stand");
    assert_eq!(
        (peak.frame, peak.leg, peak.joint),
        (25, LegId::FrontLeft, 2)
    );
    assert!((peak.torque_nm - 1.10).abs() < 0.005, "{peak:?}");
    assert!((peak.fraction - peak.torque_nm / 1.1).abs() < 1e-12);
    let report = gait::check(&robot, &first);
    let over: Vec<usize> = report
        .issues
        .iter()
        .filter(|i| i.kind == gait::IssueKind::ServoLoad)
        .map(|i| i.frame.unwrap())
        .collect();
    assert_eq!(over.len(), report.issues.len(), "{:#?}", report.issues);
    assert!(over.contains(&25), "{over:?}");
    // Every frame named holds a servo over its allowance, and no other.
    for f in &first.frames {
        let one = GaitTable {
            frames: vec![f.clone()],
            ..first.clone()
        };
        let used = max_servo_load(&robot, &one).map_or(0.0, |p| p.fraction / p.limit_fraction);
        assert_eq!(used > 1.0, over.contains(&f.index), "frame {}", f.index);
    }
    let plain = plan_file(&robot, "docs/examples/paper-plain-forward.yaml");
    let peak = max_servo_load(&robot, &plain).expect("some frames stand");
    assert_eq!(
        (peak.frame, peak.leg, peak.joint),
        (22, LegId::BackRight, 2)
    );
    assert!((peak.torque_nm - 1.23).abs() < 0.005, "{peak:?}");
}

/// docs/gaits.md#sag: the first shipped forward gait keeps 29.4 mm of its
/// 40 mm lift with the servos sagging; compensated, all of it.
#[test]
fn sag_figures_of_the_first_shipped_forward_gait_and_its_compensated_twin() {
    let robot = shipped_robot();
    let forward = plan_file(&robot, "docs/examples/forward-paper-stance.yaml");
    let report = gait::check(&robot, &forward);
    let sag = report.sag.expect("frames stand");
    let (mm, planned, frame, leg) = sag.min_clearance.expect("carry frames");
    assert_eq!((frame, leg), (22, LegId::FrontRight));
    assert!((mm - 29.4).abs() < 0.05, "{mm}");
    assert!((planned - 40.0).abs() < 1e-9, "{planned}");
    assert!((sag.max_drop.0 - 3.6).abs() < 0.05, "{:?}", sag.max_drop);
    assert!((sag.max_tilt.0 - 0.9).abs() < 0.05, "{:?}", sag.max_tilt);
    assert!(
        (sag.max_deflection.0 - 3.0).abs() < 0.05,
        "{:?}",
        sag.max_deflection
    );
    assert_eq!(sag.required_clearance_mm, 10.0);
    assert!(forward.frames.iter().all(|f| f.sag_offset_rad.is_none()));

    let compensated = compensated("docs/examples/forward-paper-stance.yaml", "");
    let table = gait::plan(&robot, &compensated).unwrap();
    let report = gait::check(&robot, &table);
    // At the -110 mm stance, only the servo load check fails.
    assert!(
        report
            .issues
            .iter()
            .all(|i| i.kind == gait::IssueKind::ServoLoad),
        "{:#?}",
        report.issues
    );
    let (mm, planned, _, _) = report.sag.unwrap().min_clearance.unwrap();
    assert!((mm - planned).abs() < 1e-6, "{mm} of {planned}");
    // The same feet, other angles: the commands less their offsets are the
    // uncompensated plan.
    for (f, g) in table.frames.iter().zip(&forward.frames) {
        assert_eq!(f.feet_body_mm, g.feet_body_mm);
        let offset = f.sag_offset_rad.expect("every frame compensated");
        for (i, planned) in f.planned_rad().iter().enumerate() {
            let (p, q) = (planned.unwrap(), g.joints_rad[i].unwrap());
            for j in 0..3 {
                assert!((p[j] - q[j]).abs() < 1e-12);
            }
        }
        assert!(offset.iter().flatten().any(|d| d.abs() > 1e-3));
    }
}

/// The gait file `rel` with `sag_compensation: true` in place of any
/// setting of its own (and `extra`).
fn compensated(rel: &str, extra: &str) -> GaitSpec {
    let text = std::fs::read_to_string(root().join(rel)).unwrap();
    let text: String = text
        .lines()
        .filter(|l| !l.starts_with("sag_compensation:"))
        .map(|l| format!("{l}\n"))
        .collect();
    let text = format!("{text}sag_compensation: true\n{extra}");
    gait::load_str(&text, Path::new("compensated.yaml")).unwrap()
}

/// The gait file `rel` with `sag_compensation: false`.
fn uncompensated(rel: &str) -> GaitSpec {
    let text = std::fs::read_to_string(root().join(rel)).unwrap();
    assert_eq!(text.matches("sag_compensation: true\n").count(), 1);
    let text = text.replace("sag_compensation: true\n", "sag_compensation: false\n");
    gait::load_str(&text, Path::new("uncompensated.yaml")).unwrap()
}

/// Servos a third as stiff sag the forward gait's swing feet below the
/// required clearance, and the check says so per swing; compensation
/// restores every millimetre, and the compensated table passes every
/// check, survives its JSON, and fails when its commands are tampered with.
#[test]
fn soft_servos_fail_the_sag_check_and_compensation_restores_the_clearance() {
    let mut robot = shipped_robot();
    for leg in &mut robot.legs {
        for d in &mut leg.dynamics {
            d.stiffness_nm_per_deg /= 3.0;
        }
    }
    let table = gait::plan(&robot, &uncompensated("gaits/forward.yaml")).unwrap();
    let report = gait::check(&robot, &table);
    let sags: Vec<_> = report
        .issues
        .iter()
        .filter(|i| i.kind == gait::IssueKind::Sag)
        .collect();
    assert!(!sags.is_empty(), "{:#?}", report.issues);
    let (mm, _, frame, leg) = report.sag.unwrap().min_clearance.unwrap();
    assert!(mm < 10.0, "{mm}");
    assert!(
        sags.iter()
            .any(|i| i.frame == Some(frame) && i.leg == Some(leg)),
        "{sags:#?}"
    );
    for i in &sags {
        assert!(table.frames[i.frame.unwrap()].phase == Phase::Carry, "{i}");
    }

    let spec = compensated("gaits/forward.yaml", "");
    let table = gait::plan(&robot, &spec).unwrap();
    let report = gait::check(&robot, &table);
    assert!(report.passed(), "{:#?}", report.issues);
    let (mm, planned, _, _) = report.sag.unwrap().min_clearance.unwrap();
    assert!((mm - planned).abs() < 1e-6, "{mm} of {planned}");

    // Read back from its JSON, the table carries its offsets and passes.
    let doc = table.document();
    let text = serde_json::to_string(&doc).unwrap();
    assert!(text.contains("sag_offset_deg"));
    let back: spider_kit::table::TableDocument = serde_json::from_str(&text).unwrap();
    let back = GaitTable::from_document(&back, &robot).unwrap();
    assert!(gait::check(&robot, &back).passed());

    // Tampering: offsets dropped (the commands are then not the plan's IK),
    // or the command and offset moved together (the plan is the same, but
    // the command no longer settles where planned).
    let mut dropped = table.clone();
    dropped.frames[30].sag_offset_rad = None;
    let kinds = |t: &GaitTable| -> Vec<(gait::IssueKind, Option<usize>)> {
        gait::check(&robot, t)
            .issues
            .iter()
            .map(|i| (i.kind, i.frame))
            .collect()
    };
    assert!(kinds(&dropped).contains(&(gait::IssueKind::FkMismatch, Some(30))));
    let mut moved = table.clone();
    let f = &mut moved.frames[0];
    f.joints_rad[1].as_mut().unwrap()[1] += 0.01;
    f.sag_offset_rad.as_mut().unwrap()[1][1] += 0.01;
    assert!(kinds(&moved).contains(&(gait::IssueKind::FkMismatch, Some(0))));
}

/// Transitions into a compensated gait are compensated, and they and the
/// gaits pass every check (servo-timed, so that the commanded path is
/// what servo timing timed).
#[test]
fn compensated_servo_timed_gaits_and_their_transitions_pass_their_checks() {
    let robot = shipped_robot();
    let specs: Vec<GaitSpec> = ["forward", "left"]
        .iter()
        .map(|n| servo_timed(n, "sag_compensation: true\n"))
        .collect();
    let tables: Vec<GaitTable> = specs
        .iter()
        .map(|s| gait::plan(&robot, s).unwrap())
        .collect();
    for (s, t) in specs.iter().zip(&tables) {
        let report = gait::check(&robot, t);
        assert!(report.passed(), "{}: {:#?}", s.name, report.issues);
        assert!(t.frames.iter().all(|f| f.sag_offset_rad.is_some()));
    }
    for (a, b) in [(0, 1), (1, 0)] {
        let t = gait::plan_transition(&robot, &tables[a], &tables[b], &specs[b]).unwrap();
        assert!(t.frames.iter().all(|f| f.sag_offset_rad.is_some()));
        let report = gait::check_transition(&robot, &tables[a], &t, &tables[b]);
        assert!(report.passed(), "{:#?}", report.issues);
    }
}

fn plan_file(robot: &Robot, rel: &str) -> GaitTable {
    let spec = gait::load(&root().join(rel)).unwrap_or_else(|e| panic!("{e}"));
    gait::plan(robot, &spec).unwrap_or_else(|e| panic!("{e}"))
}

/// The shipped gait file `name` without sag compensation and with servo
/// timing at 60 % of the limits in place of its own (`extra` added at the
/// end).
fn servo_timed(name: &str, extra: &str) -> GaitSpec {
    let text = std::fs::read_to_string(root().join(format!("gaits/{name}.yaml"))).unwrap();
    let text: String = text
        .lines()
        .filter(|l| {
            !["frames:", "cycle_time_ms:", "timing:", "sag_compensation:"]
                .iter()
                .any(|field| l.starts_with(field))
        })
        .map(|l| format!("{l}\n"))
        .collect();
    let text = format!("{text}timing: {{frame_period_ms: 20, limit_fraction: 0.6}}\n{extra}");
    gait::load_str(&text, Path::new("servo.yaml")).unwrap()
}

/// Each joint's steps and second differences, over the cycle and its wrap
/// (the angles repeat from cycle to cycle), against `fraction` of the
/// robot's speed and acceleration limits.
fn assert_within_servo_limits(robot: &Robot, table: &GaitTable, fraction: f64) {
    let p = table.frame_period_ms / 1000.0;
    let n = table.frames.len();
    let q = |k: usize, leg: usize, j: usize| {
        table.frames[k % n].joints_rad[leg].unwrap()[j].to_degrees()
    };
    for leg in LegId::ALL {
        let i = leg.index();
        let l = robot.leg(leg);
        for j in 0..3 {
            let v = fraction * l.max_speed_deg_s[j] * p;
            let a = fraction * l.dynamics[j].max_accel_deg_s2 * p * p;
            for k in 0..n {
                let step = q(k + 1, i, j) - q(k, i, j);
                assert!(
                    step.abs() <= v * (1.0 + 1e-9),
                    "{leg} joint {} frame {k}: {step}",
                    j + 1
                );
                let second = q(k + 2, i, j) - 2.0 * q(k + 1, i, j) + q(k, i, j);
                assert!(
                    second.abs() <= a * (1.0 + 1e-9),
                    "{leg} joint {} frame {}: {second} > {a}",
                    j + 1,
                    k + 1
                );
            }
        }
    }
}

#[test]
fn servo_timing_keeps_every_joint_within_its_share_of_the_limits() {
    let robot = shipped_robot();
    // The shipped gaits' cycle times at 60 % of the limits (45 % shipped),
    // uncompensated.
    for (name, cycle_ms) in [
        ("forward", 4980.0),
        ("backward", 3940.0),
        ("left", 4000.0),
        ("right", 5000.0),
    ] {
        let spec = servo_timed(name, "");
        let table = gait::plan(&robot, &spec).unwrap();
        let report = gait::check(&robot, &table);
        assert!(report.passed(), "{name}: {:#?}", report.issues);
        assert_eq!(table.frame_period_ms, 20.0);
        assert_eq!(table.cycle_time_ms, 20.0 * table.frames.len() as f64);
        assert_within_servo_limits(&robot, &table, 0.6);
        assert_eq!(table.cycle_time_ms, cycle_ms, "{name}");
    }
}

/// docs/gaits.md#servo-timing's figures: forward timed at 60 % of the
/// limits cycles in 6.52 s (19.8 mm/s), at 80 % in 5.18 s (24.9 mm/s).
#[test]
fn servo_timing_figures_of_the_forward_gait() {
    let robot = shipped_robot();
    let example = gait::load(&root().join("docs/examples/forward-servo-timed.yaml")).unwrap();
    let t60 = gait::plan(&robot, &example).unwrap();
    assert_eq!(t60.cycle_time_ms, 6520.0);
    assert!(
        (t60.speed_mm_s() - 19.8).abs() < 0.05,
        "{}",
        t60.speed_mm_s()
    );
    let mut faster = example.clone();
    if let gait::Timing::Servo(t) = &mut faster.timing {
        t.limit_fraction = 0.8;
    }
    let t80 = gait::plan(&robot, &faster).unwrap();
    assert_eq!(t80.cycle_time_ms, 5180.0);
    // At the -110 mm stance it fails only the servo load check.
    let issues = gait::check(&robot, &t80).issues;
    assert!(!issues.is_empty());
    assert!(
        issues.iter().all(|i| i.kind == gait::IssueKind::ServoLoad),
        "{issues:#?}"
    );
    assert_within_servo_limits(&robot, &t80, 0.8);
}

#[test]
fn a_cycle_time_with_servo_timing_is_a_floor() {
    let robot = shipped_robot();
    let fastest = gait::plan(&robot, &servo_timed("forward", "")).unwrap();
    let floored = gait::plan(&robot, &servo_timed("forward", "cycle_time_ms: 9000\n")).unwrap();
    assert!(fastest.cycle_time_ms < 9000.0);
    assert!(floored.cycle_time_ms >= 9000.0, "{}", floored.cycle_time_ms);
    // Every stretch rounded up by less than a frame: at most one frame more
    // per stretch (20 of them) than the floor.
    assert!(
        floored.cycle_time_ms < 9000.0 + 20.0 * 20.0,
        "{}",
        floored.cycle_time_ms
    );
    assert!(gait::check(&robot, &floored).passed());
    // A floor below the fastest cycle changes nothing.
    let low = gait::plan(&robot, &servo_timed("forward", "cycle_time_ms: 1000\n")).unwrap();
    assert_eq!(low, fastest);
}

#[test]
fn transitions_between_servo_timed_gaits_pass_their_checks() {
    let robot = shipped_robot();
    // Compensated, as shipped: uncompensated at 60 %, left-to-forward's
    // Leg2 would sag to 8.8 mm of its 24 mm lift (the `sag` check).
    let specs: Vec<GaitSpec> = ["forward", "left", "backward"]
        .iter()
        .map(|n| servo_timed(n, "sag_compensation: true\n"))
        .collect();
    let tables: Vec<GaitTable> = specs
        .iter()
        .map(|s| gait::plan(&robot, s).unwrap())
        .collect();
    for a in 0..3 {
        for b in 0..3 {
            if a == b {
                continue;
            }
            let t = gait::plan_transition(&robot, &tables[a], &tables[b], &specs[b]).unwrap();
            assert_eq!(t.frame_period_ms, 20.0);
            let report = gait::check_transition(&robot, &tables[a], &t, &tables[b]);
            assert!(
                report.passed(),
                "{} -> {}: {:#?}",
                specs[a].name,
                specs[b].name,
                report.issues
            );
        }
    }
}

#[test]
fn servo_timing_fields_are_checked() {
    let base =
        std::fs::read_to_string(root().join("docs/examples/forward-servo-timed.yaml")).unwrap();
    let timing = "timing: {frame_period_ms: 20, limit_fraction: 0.6}";
    assert_eq!(base.matches(timing).count(), 1);
    let line = line_of(&base, "timing:");
    for (to, want) in [
        (
            "timing: {frame_period_ms: 20, limit_fraction: 0}",
            "timing.limit_fraction must lie in (0, 1], got 0",
        ),
        (
            "timing: {frame_period_ms: 20, limit_fraction: 1.5}",
            "timing.limit_fraction must lie in (0, 1], got 1.5",
        ),
        (
            "timing: {frame_period_ms: 0.5}",
            "timing.frame_period_ms must lie within [1, 60000] ms, got 0.5",
        ),
        (
            "timing: {frame_period_ms: 20, refresh_hz: 50}",
            "unknown field `refresh_hz`",
        ),
    ] {
        let msg = gait_error(&base.replace(timing, to));
        assert!(
            msg.starts_with(&format!("gaits/bad.yaml:{line}:")),
            "{to}: {msg}"
        );
        assert!(msg.contains(want), "{to}: {msg}");
    }
    // Defaults: 20 ms and 60 % of the limits.
    let spec = gait::load_str(&base.replace(timing, "timing: {}"), Path::new("t.yaml")).unwrap();
    assert_eq!(
        spec.timing,
        gait::Timing::Servo(gait::ServoTiming {
            frame_period_ms: 20.0,
            limit_fraction: 0.6,
            min_cycle_time_ms: None,
        })
    );
    // Without timing, frames and cycle_time_ms are required, and the error
    // says what else would do.
    let no_frames = paper_stance_forward_with("frames: {swing: 20, push: 8, sway: 8}\n", "");
    let msg = gait_error(&no_frames);
    assert!(
        msg.contains("missing field `frames`; give the frames per phase, or `timing`"),
        "{msg}"
    );
    let no_cycle = paper_stance_forward_with("cycle_time_ms: 10000\n", "");
    let msg = gait_error(&no_cycle);
    assert!(msg.starts_with("gaits/bad.yaml:"), "{msg}");
    assert!(
        msg.contains("missing field `cycle_time_ms`; give the cycle time, or `timing`"),
        "{msg}"
    );
}

#[test]
fn issue_kinds_have_the_documented_names() {
    use gait::IssueKind::*;
    let names: Vec<&str> = [
        Plan, OutOfReach, JointLimit, FkMismatch, Slip, Stride, Margin, Zmp, JointSpeed,
        JointAccel, JointStep, ServoLoad, Sag,
    ]
    .iter()
    .map(|k| k.name())
    .collect();
    // docs/gaits.md's table of check kinds.
    assert_eq!(
        names,
        [
            "plan", "reach", "limits", "fk", "slip", "stride", "margin", "zmp", "speed", "accel",
            "step", "load", "sag"
        ]
    );
}

#[test]
fn the_transitions_of_a_set_are_every_ordered_pair_planned_and_checked() {
    let robot = shipped_robot();
    let specs: Vec<GaitSpec> = ["forward", "left", "turn-right"]
        .iter()
        .map(|n| gait::load(&root().join(format!("gaits/{n}.yaml"))).unwrap())
        .collect();
    let tables: Vec<GaitTable> = specs
        .iter()
        .map(|s| gait::plan(&robot, s).unwrap())
        .collect();
    let set: Vec<(&GaitTable, &GaitSpec)> = tables.iter().zip(&specs).collect();
    let mut heard = Vec::new();
    let all =
        gait::plan_transitions_between(&robot, &set, &mut |m| heard.push(m.to_string())).unwrap();
    let pairs: Vec<(usize, usize)> = all.iter().map(|t| (t.from, t.to)).collect();
    assert_eq!(pairs, [(0, 1), (0, 2), (1, 0), (1, 2), (2, 0), (2, 1)]);
    for t in &all {
        let (from, to) = (&tables[t.from], &tables[t.to]);
        let name = format!("{}-to-{}", from.gait_name, to.gait_name);
        assert_eq!(t.table.gait_name, name);
        // The same table and report as planning and checking it alone.
        let alone = gait::plan_transition(&robot, from, to, &specs[t.to]).unwrap();
        assert_eq!(t.table, alone);
        let report = gait::check_transition(&robot, from, &alone, to);
        assert_eq!(t.report.passed(), report.passed());
        assert_eq!(t.report.issues, report.issues);
        assert!(t.report.passed(), "{name}: {:?}", t.report.issues);
    }
    let expected: Vec<String> = all
        .iter()
        .map(|t| format!("{}: planning", t.table.gait_name))
        .collect();
    assert_eq!(heard, expected);
    // A set of one gait has no transition.
    assert!(
        gait::plan_transitions_between(&robot, &set[..1], &mut |_| {})
            .unwrap()
            .is_empty()
    );
}

#[test]
fn transitions_join_only_gaits_of_one_stance_and_names_that_fit() {
    let robot = shipped_robot();
    let forward = gait::load(&root().join("gaits/forward.yaml")).unwrap();
    let left = gait::load(&root().join("gaits/left.yaml")).unwrap();
    let plan = |s: &GaitSpec| gait::plan(&robot, s).unwrap();
    let (f, l) = (plan(&forward), plan(&left));
    let t = gait::plan_transition(&robot, &f, &l, &left).unwrap();
    // A transition's cycle time is its frames at the period of the gait it enters.
    assert_eq!(t.frame_period_ms, l.frame_period_ms);
    assert_eq!(t.cycle_time_ms, t.frames.len() as f64 * l.frame_period_ms);
    // Another stance height, or another knee branch, is refused.
    let mut lower = left.clone();
    lower.stance_height_mm = -105.0;
    let e = gait::plan_transition(&robot, &f, &plan(&lower), &lower).unwrap_err();
    assert!(
        e.to_string()
            .contains("differ in stance height or knee branch"),
        "{e}"
    );
    let mut down = left.clone();
    down.knee = Some(spider_kit::robot::Knee::Down);
    if let Ok(t_down) = gait::plan(&robot, &down) {
        let e = gait::plan_transition(&robot, &f, &t_down, &down).unwrap_err();
        assert!(
            e.to_string()
                .contains("differ in stance height or knee branch"),
            "{e}"
        );
    }
    // "A-to-B" must fit the tables' 31-byte name: 13 + 4 + 14 bytes do, one more does not.
    let named = |s: &GaitSpec, n: &str| {
        let mut s = s.clone();
        s.name = n.to_string();
        (plan(&s), s)
    };
    let (a, _) = named(&forward, "aaaaaaaaaaaaa");
    let (b, bs) = named(&left, "bbbbbbbbbbbbbb");
    let t = gait::plan_transition(&robot, &a, &b, &bs).unwrap();
    assert_eq!(t.gait_name.len(), 31);
    let (b, bs) = named(&left, "bbbbbbbbbbbbbbb");
    let e = gait::plan_transition(&robot, &a, &b, &bs).unwrap_err();
    assert!(e.to_string().contains("longer than 31 bytes"), "{e}");
}

/// A small grid around the first shipped forward gait (the full one is run by
/// `spider-gait tune` and its bench): three stance heights, two lifts,
/// both push styles, sway on and off.
fn small_space(robot: &Robot, base: &GaitSpec) -> gait::tune::SearchSpace {
    use gait::tune::{Parameter, SearchSpace};
    let mut space = SearchSpace::around(base, robot, 20.0);
    space.fix(Parameter::ReachFraction, base);
    space.fix(Parameter::ReachClearance, base);
    space.fix(Parameter::Neutral, base);
    space.stance_height_mm = vec![-170.0, -150.0, -110.0];
    space.lift_height_mm = vec![24.0, 40.0];
    space
}

/// `tune` ranks exactly the candidates that pass: each candidate of a small
/// grid is planned in full (servo timing, no screen) and checked, and it
/// passes (every check, every servo within its load allowance) exactly when
/// the search ranks it. So the screen drops no candidate that would pass.
/// The ranking is by speed, and the same on one thread and on three.
#[test]
fn tune_ranks_exactly_the_candidates_that_pass_fastest_first_on_any_thread_count() {
    use gait::tune::{Objective, evaluate, tune};
    let robot = shipped_robot();
    let base = gait::load(&root().join("docs/examples/forward-paper-stance.yaml")).unwrap();
    let space = small_space(&robot, &base);
    assert_eq!(space.len(), 24);
    let one = tune(&robot, &base, &space, Objective::Speed, 1, &|_| {});
    let three = tune(&robot, &base, &space, Objective::Speed, 3, &|_| {});
    assert_eq!(one, three);
    assert_eq!(one.evaluated, 24);
    let ranked: Vec<usize> = one.ranked.iter().map(|e| e.index).collect();
    let mut passing = Vec::new();
    for i in 0..space.len() {
        let spec = space.candidate(&base, i);
        let full = evaluate(&robot, &spec, i);
        let passes = full.passing().is_some();
        // Recomputed here, not read from the evaluation: the checks and
        // the load peak of the planned table.
        if let Ok(table) = gait::plan(&robot, &spec) {
            let report = gait::check(&robot, &table);
            let load = gait::check::max_servo_load(&robot, &table).unwrap();
            assert_eq!(passes, report.passed() && load.fraction <= 0.8, "#{i}");
        } else {
            assert!(!passes);
        }
        if passes {
            passing.push(i);
        }
    }
    let mut sorted = ranked.clone();
    sorted.sort();
    assert_eq!(sorted, passing, "ranked {ranked:?}");
    assert!(passing.len() >= 2, "{passing:?}");
    let speeds: Vec<f64> = one
        .ranked
        .iter()
        .map(|e| e.passing().unwrap().speed_mm_s)
        .collect();
    assert!(speeds.windows(2).all(|w| w[0] >= w[1]), "{speeds:?}");
    // The first shipped stance (-110 mm) holds a femur at the stall torque:
    // no candidate at it passes, and the file as given is over its
    // allowance.
    assert!(one.ranked.iter().all(|e| e.spec.stance_height_mm != -110.0));
    let base_load = one.base.outcome.as_ref().unwrap().load.unwrap();
    assert!(!base_load.within_limit(), "{base_load:?}");
}

/// The best of the small grid, pinned (runs of 2026-12-16): stance
/// -150 mm, lift 24 mm, shared push, sway; 20.7 mm/s (1.6 × the shipped
/// 12.9), the FL femur at 78 % of its stall torque.
#[test]
fn tune_figures_of_the_small_grid_around_the_forward_gait() {
    use gait::tune::{Objective, tune};
    let robot = shipped_robot();
    let base = gait::load(&root().join("docs/examples/forward-paper-stance.yaml")).unwrap();
    let report = tune(
        &robot,
        &base,
        &small_space(&robot, &base),
        Objective::Speed,
        2,
        &|_| {},
    );
    let best = report.best().expect("a candidate passes");
    let s = best.passing().unwrap();
    assert_eq!(
        (
            best.spec.stance_height_mm,
            best.spec.lift_height_mm,
            best.spec.push,
            best.spec.sway
        ),
        (-150.0, 24.0, PushStyle::Shared, true)
    );
    assert!((s.speed_mm_s - 20.7).abs() < 0.05, "{s:?}");
    assert!((s.cycle_time_ms - 4900.0).abs() < 1e-6, "{s:?}");
    let load = s.load.unwrap();
    assert_eq!((load.leg, load.joint), (LegId::FrontLeft, 2));
    assert!((load.fraction - 0.78).abs() < 0.005, "{load:?}");
}

/// Why the shipped gaits stop short of 40 mm/s (issue 15): even with every
/// servo allowed its full rated speed and acceleration (`limit_fraction`
/// 1.0, no safety factor, and before any physics), the fastest candidate
/// of the whole search around the shipped forward gait that passes every
/// check is 26.8 mm/s (the file as given, 29.1 mm/s, fails the ZMP
/// margin in its pushes). Run of 2026-12-17; docs/gaits.md#why-not-40-mms.
#[test]
fn no_forward_crawl_passes_its_checks_at_40_mm_s_even_at_the_full_servo_limits() {
    use gait::tune::{Objective, SearchSpace, tune};
    let robot = shipped_robot();
    let mut base = gait::load(&root().join("gaits/forward.yaml")).unwrap();
    match &mut base.timing {
        gait::Timing::Servo(t) => t.limit_fraction = 1.0,
        other => panic!("the shipped forward gait is servo-timed, got {other:?}"),
    }
    let space = SearchSpace::around(&base, &robot, 20.0);
    let report = tune(&robot, &base, &space, Objective::Speed, 2, &|_| {});
    assert_eq!(report.evaluated, 360);
    let given = report.base.outcome.as_ref().unwrap();
    assert!((given.speed_mm_s - 29.1).abs() < 0.05, "{given:?}");
    assert_eq!(given.failed, vec![gait::check::IssueKind::Zmp], "{given:?}");
    let best = report
        .best()
        .expect("a candidate passes")
        .passing()
        .unwrap();
    assert!((best.speed_mm_s - 26.8).abs() < 0.05, "{best:?}");
    assert!(best.speed_mm_s < 40.0);
}

/// The screen's quick sway test says what the full plan says: the first
/// sway note of the table, for sways that hold and sways that fall short.
#[test]
fn the_first_sway_shortfall_is_the_plans_first_note() {
    let robot = shipped_robot();
    let base = gait::load(&root().join("docs/examples/forward-paper-stance.yaml")).unwrap();
    let mut short = 0;
    for (h, reach) in [
        (-110.0, 130.0),
        (-170.0, 150.0),
        (-90.0, 100.0),
        (-130.0, 150.0),
    ] {
        for rf in [0.5, 0.75] {
            let mut spec = base.clone();
            spec.stance_height_mm = h;
            spec.reach_fraction = rf;
            spec.neutral = gait::NeutralRule::ReachMm(reach);
            let quick = gait::plan::first_sway_shortfall(&robot, &spec).unwrap();
            let table = gait::plan(&robot, &spec).unwrap();
            assert_eq!(quick.as_ref(), table.notes.first(), "{h} {reach} {rf}");
            short += usize::from(quick.is_some());
        }
    }
    assert!((1..8).contains(&short), "{short} of 8 fall short");
}

/// The angle (rad, counter-clockwise) from `a` to `b` about `c`.
fn angle_about(
    c: &nalgebra::Point2<f64>,
    a: &nalgebra::Point3<f64>,
    b: &nalgebra::Point3<f64>,
) -> f64 {
    let (u, v) = (a.xy() - c, b.xy() - c);
    (u.x * v.y - u.y * v.x).atan2(u.dot(&v))
}

/// The shipped turns in place (runs of 2026-12-17, docs/gaits.md#turning):
/// about the body centre, 30° per cycle (left positive; the gait files cap
/// the 37.1° the arcs allow), every leg in the middle ¾ of its 272.0 mm
/// reach arc after 30 mm at both ends, its stroke sweeping the turn in the
/// middle of that used part; one cycle leaves the body where it was,
/// turned by the turn, with every foot back where it was in the body.
#[test]
fn turns_in_place_sweep_the_middle_of_their_reach_arcs() {
    use spider_kit::table::UsedPart;
    let all = tables();
    let turns: Vec<_> = all.iter().filter(|(s, _)| s.turn.is_some()).collect();
    assert_eq!(turns.len(), 2);
    for (spec, table) in turns {
        let t = table.turn.expect("a turn");
        let sign = if spec.name == "turn-left" { 1.0 } else { -1.0 };
        assert_eq!(t.centre_body_mm, nalgebra::Point2::origin());
        assert!(
            (t.angle_rad.to_degrees() - sign * 30.0).abs() < 1e-12,
            "{t:?}"
        );
        assert_eq!(table.stride_mm, 0.0);
        assert!((table.turn_rate_deg_s() - sign * 30.0 / 5.5).abs() < 1e-9);
        let c = t.centre_body_mm;
        for r in &table.reach {
            assert_eq!(r.used_part, UsedPart::Middle, "{} {}", spec.name, r.leg);
            let radius = (r.neutral_body_mm.xy() - c).norm();
            let s0 = angle_about(&c, &r.neutral_body_mm, &r.segment_start_mm);
            let s1 = angle_about(&c, &r.neutral_body_mm, &r.segment_end_mm);
            let u0 = angle_about(&c, &r.neutral_body_mm, &r.used_start_mm);
            let u1 = angle_about(&c, &r.neutral_body_mm, &r.used_end_mm);
            assert!(((s1 - s0) * radius - 272.0).abs() < 0.05, "{}", r.leg);
            let usable = (s1 - s0) * radius - 2.0 * 30.0;
            assert!(((u1 - u0) * radius - 0.75 * usable).abs() < 1e-6);
            assert!((0.5 * (u0 + u1) - 0.5 * (s0 + s1)).abs() < 1e-9, "middle");
            // Lift-off behind, touch-down ahead in the sense of the turn.
            let k0 = angle_about(&c, &r.neutral_body_mm, &r.stroke_back_mm);
            let k1 = angle_about(&c, &r.neutral_body_mm, &r.stroke_front_mm);
            assert!(((k1 - k0) - t.angle_rad).abs() < 1e-9, "{}", r.leg);
            // The capped stroke sits in the middle of the used part, inside it.
            assert!(
                (0.5 * (k0 + k1) - 0.5 * (u0 + u1)).abs() < 1e-9,
                "{}",
                r.leg
            );
            assert!(t.angle_rad.abs() < (u1 - u0) - 1e-3, "{}", r.leg);
        }
        let last = table.frames.last().unwrap();
        assert!(last.body_world_mm.xy().coords.norm() < 1e-9);
        assert!((last.body_yaw_rad - t.angle_rad).abs() < 1e-12);
        // The last frame is the start pose turned: the feet in the body are
        // at the back of their strokes, turned by a quarter of the turn per
        // place in the swing order (the shared push).
        for leg in LegId::ALL {
            let k = spec.swing_order.iter().position(|&l| l == leg).unwrap() as f64;
            let want = gait::turn::rotated_about(
                &table.reach[leg.index()].stroke_back_mm,
                &c,
                k * t.angle_rad / 4.0,
            );
            let got = last.feet_body_mm[leg.index()];
            assert!(
                (got - want).norm() < 1e-9,
                "{} {leg}: {got} vs {want}",
                spec.name
            );
        }
    }
}

/// turn-right swings in the mirror image of turn-left's order, so it is
/// turn-left seen in the mirror across the body's x axis: frame by frame,
/// Leg1's feet are Leg2's with y negated (and Leg3's Leg4's), the yaw is
/// negated, the margins are equal.
#[test]
fn turn_right_is_turn_left_in_a_mirror() {
    let all = tables();
    let table = |name: &str| &all.iter().find(|(s, _)| s.name == name).unwrap().1;
    let (left, right) = (table("turn-left"), table("turn-right"));
    assert_eq!(left.frames.len(), right.frames.len());
    let mirror = [1, 0, 3, 2];
    for (a, b) in left.frames.iter().zip(&right.frames) {
        assert!((a.body_yaw_rad + b.body_yaw_rad).abs() < 1e-12);
        assert!((a.stability_margin_mm - b.stability_margin_mm).abs() < 1e-9);
        for (i, &m) in mirror.iter().enumerate() {
            let (p, q) = (a.feet_body_mm[i], b.feet_body_mm[m]);
            assert!(
                (p.x - q.x).abs() < 1e-9 && (p.y + q.y).abs() < 1e-9 && (p.z - q.z).abs() < 1e-9,
                "frame {} leg {}",
                a.index,
                i + 1
            );
        }
    }
}

/// A curved walk: the shipped forward gait with a 600 mm turning radius to
/// the left plans and passes every check (docs/gaits.md#turning): stride
/// 93.7 mm, 8.95° per cycle; the front legs lead and the rear legs trail on
/// their arcs; the cycle turns the body about the centre 600 mm to its
/// left.
#[test]
fn a_curved_walk_passes_its_checks_and_turns_about_its_centre() {
    use spider_kit::table::UsedPart;
    let robot = shipped_robot();
    let text = std::fs::read_to_string(root().join("gaits/forward.yaml"))
        .unwrap()
        .replace(
            "direction: forward",
            "direction: forward\nturn: {towards: left, radius_mm: 600}",
        );
    let spec = gait::load_str(&text, Path::new("curve.yaml")).unwrap();
    let table = gait::plan(&robot, &spec).unwrap();
    let report = gait::check(&robot, &table);
    assert!(report.passed(), "{:#?}", report.issues);
    let t = table.turn.unwrap();
    assert_eq!(t.centre_body_mm, nalgebra::Point2::new(0.0, 600.0));
    assert!((table.stride_mm - 93.7).abs() < 0.05, "{}", table.stride_mm);
    assert!((t.angle_rad.to_degrees() - 8.95).abs() < 0.005);
    assert!((table.stride_mm - 600.0 * t.angle_rad).abs() < 1e-9);
    for r in &table.reach {
        let want = if r.leg.is_front() {
            UsedPart::Leading
        } else {
            UsedPart::Trailing
        };
        assert_eq!(r.used_part, want, "{}", r.leg);
    }
    let last = table.frames.last().unwrap();
    let start = nalgebra::Point3::new(0.0, 0.0, -spec.stance_height_mm);
    let want = gait::turn::rotated_about(&start, &nalgebra::Point2::new(0.0, 600.0), t.angle_rad);
    assert!((last.body_world_mm - want).norm() < 1e-9);
    assert!((last.body_yaw_rad - t.angle_rad).abs() < 1e-12);
}

/// A turning table whose swing lands short of the turn, or whose stance
/// foot slips, fails its check; so does one whose stored yaw disagrees
/// with its feet.
#[test]
fn a_broken_turn_fails_its_check() {
    let robot = shipped_robot();
    let spec = gait::load(&root().join("gaits/turn-left.yaml")).unwrap();
    let table = gait::plan(&robot, &spec).unwrap();
    assert!(gait::check(&robot, &table).passed());
    let kinds = |t: &GaitTable| -> Vec<gait::IssueKind> {
        let mut k: Vec<_> = gait::check(&robot, t)
            .issues
            .iter()
            .map(|i| i.kind)
            .collect();
        k.dedup();
        k
    };
    // A turn per cycle 1° larger than the feet make: every swing misses
    // it, and the wrap's stance feet slip.
    let mut wrong = table.clone();
    wrong.turn.as_mut().unwrap().angle_rad += 1f64.to_radians();
    let k = kinds(&wrong);
    assert!(k.contains(&gait::IssueKind::Stride), "{k:?}");
    assert!(k.contains(&gait::IssueKind::Slip), "{k:?}");
    // A frame's yaw turned by 2° in the middle of a stance: its world feet
    // no longer follow from the body, so the stance feet slip there.
    let mut turned = table.clone();
    let f = &mut turned.frames[100];
    let yaw = f.body_yaw_rad + 2f64.to_radians();
    f.body_yaw_rad = yaw;
    for (w, b) in f.feet_world_mm.iter_mut().zip(&f.feet_body_mm) {
        *w = gait::turn::world_from_body(&f.body_world_mm, yaw, b);
    }
    assert!(kinds(&turned).contains(&gait::IssueKind::Slip));
}

/// `tune` of a turning gait ranks by turning rate (its speed is 0): on a
/// small grid around turn-left the passing candidates come fastest-turning
/// first.
#[test]
fn tune_ranks_a_turning_gait_by_its_turning_rate() {
    use gait::tune::{Objective, Parameter, SearchSpace, tune};
    let robot = shipped_robot();
    let base = gait::load(&root().join("gaits/turn-left.yaml")).unwrap();
    let mut space = SearchSpace::around(&base, &robot, 20.0);
    for p in [
        Parameter::ReachFraction,
        Parameter::Neutral,
        Parameter::Push,
        Parameter::Sway,
    ] {
        space.fix(p, &base);
    }
    space.stance_height_mm = vec![-150.0, -130.0];
    space.lift_height_mm = vec![24.0];
    let report = tune(&robot, &base, &space, Objective::Speed, 2, &|_| {});
    let rates: Vec<f64> = report
        .ranked
        .iter()
        .map(|e| e.passing().unwrap().turn_deg_s)
        .collect();
    assert!(rates.len() >= 2, "{rates:?}");
    assert!(rates.iter().all(|&r| r > 0.0), "{rates:?}");
    assert!(rates.windows(2).all(|w| w[0] >= w[1]), "{rates:?}");
    let given = report.base.outcome.as_ref().unwrap();
    // turn-left as shipped: 30 deg per 5.5 s cycle.
    assert!((given.turn_deg_s - 30.0 / 5.5).abs() < 1e-9, "{given:?}");
    assert_eq!(given.speed_mm_s, 0.0);
}

// Every limit of the checks is inclusive: a value exactly at its limit
// passes, and the next value above it (one unit in the last place) fails
// at the frame that reaches it. Each test sets the limit to the table's own
// peak, recomputed here in the checker's order (pairs of frames k, k + 1,
// the last with the first; legs 1–4; joints 1–3; the first peak wins).

/// The forward gait's table and the robot it was planned for; it passes.
fn limit_table() -> (Robot, GaitTable) {
    let robot = shipped_robot();
    let table = plan_file(&robot, "gaits/forward.yaml");
    assert!(gait::check(&robot, &table).passed());
    (robot, table)
}

/// The frames of `kind` that `gait::check` flags, with their legs.
fn flagged(robot: &Robot, table: &GaitTable, kind: IssueKind) -> Flags {
    gait::check(robot, table)
        .issues
        .iter()
        .filter(|i| i.kind == kind)
        .map(|i| (i.frame, i.leg))
        .collect()
}

/// The frames (and legs) a check flags.
type Flags = Vec<(Option<usize>, Option<LegId>)>;

/// `flags_with(limit)` sets a limit and returns what its check flags: with
/// the limit `at` the table's own peak it must flag nothing; returned is
/// what it flags with the limit `past` it, for the caller to check.
fn flags_past_the_limit(at: f64, past: f64, mut flags_with: impl FnMut(f64) -> Flags) -> Flags {
    let found = flags_with(at);
    assert!(found.is_empty(), "with the limit at {at}: {found:?}");
    flags_with(past)
}

/// The joint angles of leg `i` in frame `k` of `table`, wrapping.
fn q_of(table: &GaitTable, k: usize, i: usize) -> [f64; 3] {
    let n = table.frames.len();
    table.frames[k % n].joints_rad[i].expect("every angle is known")
}

/// The largest of `value(k, i, j)` for every frame k (the second frame of
/// its pair), leg index i and joint index j, in the checker's order, the
/// first one on a tie: (value, frame, leg, joint number).
fn peak(
    table: &GaitTable,
    value: impl Fn(usize, usize, usize) -> f64,
) -> (f64, usize, LegId, usize) {
    let n = table.frames.len();
    let mut best = (0.0, 0, LegId::FrontRight, 1);
    for k in 0..n {
        for leg in LegId::ALL {
            for j in 0..3 {
                let v = value(k, leg.index(), j);
                if v > best.0 {
                    best = (v, (k + 1) % n, leg, j + 1);
                }
            }
        }
    }
    best
}

/// A tie with the peak `want` of a joint series (speed or acceleration):
/// the same joint of the next leg copies the peak's joint in every frame, so
/// it reaches the same peak to the bit; returned with the peak the check
/// must report, the first one in its order (legs 1–4).
fn tied_peak(
    table: &GaitTable,
    want: (f64, usize, LegId, usize),
) -> (GaitTable, (f64, usize, LegId, usize)) {
    let later = LegId::ALL[(want.2.index() + 1) % 4];
    let mut tied = table.clone();
    for f in &mut tied.frames {
        let q = f.joints_rad[want.2.index()].unwrap()[want.3 - 1];
        f.joints_rad[later.index()].as_mut().unwrap()[want.3 - 1] = q;
    }
    let first = if later.index() > want.2.index() {
        want
    } else {
        (want.0, want.1, later, want.3)
    };
    (tied, first)
}

#[test]
fn a_joint_exactly_at_its_speed_limit_passes() {
    let (mut robot, table) = limit_table();
    let period_s = table.frame_period_ms / 1000.0;
    let want = peak(&table, |k, i, j| {
        rad_to_deg((q_of(&table, k + 1, i)[j] - q_of(&table, k, i)[j]).abs()) / period_s
    });
    assert_eq!(gait::check(&robot, &table).max_joint_speed, want);
    assert!(want.0 > 100.0, "{want:?}");
    let (tied, first) = tied_peak(&table, want);
    assert_eq!(gait::check(&robot, &tied).max_joint_speed, first);
    let past = flags_past_the_limit(want.0, want.0.next_down(), |limit| {
        for leg in &mut robot.legs {
            leg.max_speed_deg_s = [limit; 3];
        }
        flagged(&robot, &table, IssueKind::JointSpeed)
    });
    assert!(past.contains(&(Some(want.1), Some(want.2))), "{past:?}");
}

#[test]
fn a_joint_exactly_at_its_acceleration_limit_passes() {
    let (mut robot, table) = limit_table();
    let period_s = table.frame_period_ms / 1000.0;
    let want = peak(&table, |k, i, j| {
        let (a, b, c) = (
            q_of(&table, k, i),
            q_of(&table, k + 1, i),
            q_of(&table, k + 2, i),
        );
        rad_to_deg(((c[j] - b[j]) - (b[j] - a[j])).abs()) / (period_s * period_s)
    });
    assert_eq!(gait::check(&robot, &table).max_joint_accel, want);
    let (tied, first) = tied_peak(&table, want);
    assert_eq!(gait::check(&robot, &tied).max_joint_accel, first);
    let past = flags_past_the_limit(want.0, want.0.next_down(), |limit| {
        for leg in &mut robot.legs {
            for d in &mut leg.dynamics {
                d.max_accel_deg_s2 = limit;
            }
        }
        flagged(&robot, &table, IssueKind::JointAccel)
    });
    assert!(past.contains(&(Some(want.1), Some(want.2))), "{past:?}");
}

#[test]
fn a_joint_step_exactly_at_the_gaits_maximum_passes() {
    let (robot, mut table) = limit_table();
    let want = peak(&table, |k, i, j| {
        rad_to_deg((q_of(&table, k + 1, i)[j] - q_of(&table, k, i)[j]).abs())
    });
    assert!(want.0 < table.max_joint_step_deg, "{want:?}");
    let past = flags_past_the_limit(want.0, want.0.next_down(), |limit| {
        table.max_joint_step_deg = limit;
        flagged(&robot, &table, IssueKind::JointStep)
    });
    assert!(past.contains(&(Some(want.1), Some(want.2))), "{past:?}");
}

#[test]
fn a_margin_exactly_at_the_required_one_passes() {
    let (robot, mut table) = limit_table();
    // The margins as the check recomputes them: the stance feet's polygon
    // and the centre of mass in the world.
    let (margin, frame) = table
        .frames
        .iter()
        .map(|f| {
            let support: Vec<Point2<f64>> = (0..4)
                .filter(|&i| f.stance[i])
                .map(|i| f.feet_world_mm[i].xy())
                .collect();
            let com = world_from_body(&f.body_world_mm, f.body_yaw_rad, &robot.body.com_body_mm);
            (stability_margin(&support, &com.xy()), f.index)
        })
        .fold((f64::INFINITY, 0), |m, x| if x.0 < m.0 { x } else { m });
    // README: "min stability margin 15.3 mm at frame 74".
    assert!(
        (margin - 15.3).abs() < 0.05 && frame == 74,
        "{margin} at {frame}"
    );
    let past = flags_past_the_limit(margin, margin.next_up(), |required| {
        table.required_margin_mm = required;
        flagged(&robot, &table, IssueKind::Margin)
    });
    assert_eq!(past.first().map(|f| f.0), Some(Some(frame)), "{past:?}");
    // The zero-moment point's margin, against the same required margin.
    let (zmp, zmp_frame) = gait::check(&robot, &table).min_zmp_margin;
    let past = flags_past_the_limit(zmp, zmp.next_up(), |required| {
        table.required_margin_mm = required;
        flagged(&robot, &table, IssueKind::Zmp)
    });
    assert_eq!(past.first().map(|f| f.0), Some(Some(zmp_frame)), "{past:?}");
}

/// Each swing of `table`: a run of consecutive carry frames of one leg,
/// with its frames.
fn swing_runs(table: &GaitTable) -> Vec<(LegId, Vec<usize>)> {
    let mut swings: Vec<(LegId, Vec<usize>)> = Vec::new();
    for f in &table.frames {
        let (Phase::Carry, Some(l)) = (f.phase, f.swing_leg) else {
            continue;
        };
        match swings.last_mut() {
            Some((last, frames)) if *last == l && frames.last() == Some(&(f.index - 1)) => {
                frames.push(f.index)
            }
            _ => swings.push((l, vec![f.index])),
        }
    }
    swings
}

/// The sag check's clearance limit is inclusive, and a swing that falls
/// short is one issue, at its lowest frame, however many of its frames do.
#[test]
fn a_swing_exactly_at_the_required_clearance_passes_and_each_short_swing_is_one_issue() {
    let (robot, mut table) = limit_table();
    let sag = gait::check(&robot, &table).sag.expect("the gait stands");
    let (mm, _, frame, leg) = sag.min_clearance.expect("the gait swings");
    let past = flags_past_the_limit(mm, mm.next_up(), |required| {
        table.min_swing_clearance_mm = required;
        flagged(&robot, &table, IssueKind::Sag)
    });
    assert!(past.contains(&(Some(frame), Some(leg))), "{past:?}");
    // With a clearance no swing reaches, each swing is flagged once, at one
    // of its own frames.
    let swings = swing_runs(&table);
    assert_eq!(swings.len(), 4, "one swing per leg");
    table.min_swing_clearance_mm = 1000.0;
    let flags = flagged(&robot, &table, IssueKind::Sag);
    assert_eq!(flags.len(), swings.len(), "{flags:?}");
    for ((l, frames), (f, fl)) in swings.iter().zip(&flags) {
        assert_eq!(*fl, Some(*l), "{flags:?}");
        assert!(frames.contains(&f.unwrap()), "{f:?} in {frames:?}");
    }
}

/// Every frame the same pose (a carry frame of the forward gait): every
/// peak of the sag summary ties across all frames, and each is reported at
/// its first frame (and, for the deflection, the first leg and joint that
/// reach it); each swing's issue at the first of its frames.
#[test]
fn the_sag_summary_reports_each_peak_at_its_first_frame() {
    let (robot, table) = limit_table();
    let c = table
        .frames
        .iter()
        .position(|f| f.phase == Phase::Carry)
        .unwrap();
    let (stance, q) = (table.frames[c].stance, table.frames[c].joints_rad);
    let mut same = table.clone();
    for f in &mut same.frames {
        f.stance = stance;
        f.joints_rad = q;
    }
    let q = q.map(Option::unwrap);
    let sag = gait::sag::frame_sag(&robot, &stance, &q).unwrap();
    let mut deflection = (f64::NEG_INFINITY, 0, LegId::FrontRight, 1);
    for leg in LegId::ALL {
        for j in 0..3 {
            let d = rad_to_deg(sag.deflection_rad[leg.index()][j].abs());
            if d > deflection.0 {
                deflection = (d, 0, leg, j + 1);
            }
        }
    }
    same.min_swing_clearance_mm = 1000.0;
    let report = gait::check(&robot, &same);
    let summary = report.sag.expect("every frame stands");
    let drop = -same.stance_height_mm - sag.floor.body_height_mm();
    assert_eq!(summary.max_drop, (drop, 0));
    assert_eq!(summary.max_tilt, (sag.floor.tilt_deg(), 0));
    assert_eq!(summary.max_deflection, deflection);
    assert!(deflection.0 > 0.0, "{deflection:?}");
    // The lowest clearance: each carry frame measures its own swing leg's
    // foot (in this pose, only Leg1's is in the air); the first frame of
    // the lowest wins.
    let lowest = same
        .frames
        .iter()
        .filter(|f| f.phase == Phase::Carry)
        .map(|f| (sag.clearance_mm(f.swing_leg.unwrap()), f.index))
        .fold((f64::INFINITY, 0), |m, x| if x.0 < m.0 { x } else { m });
    assert_eq!(summary.min_clearance.map(|m| (m.0, m.2)), Some(lowest));
    let swing_starts: Vec<Option<usize>> = swing_runs(&same)
        .iter()
        .map(|(_, frames)| Some(frames[0]))
        .collect();
    let flagged: Vec<Option<usize>> = report
        .issues
        .iter()
        .filter(|i| i.kind == IssueKind::Sag)
        .map(|i| i.frame)
        .collect();
    assert_eq!(flagged, swing_starts);
}

#[test]
fn a_servo_load_exactly_at_its_allowance_passes() {
    let (mut robot, table) = limit_table();
    let peak = gait::check(&robot, &table)
        .max_servo_load
        .expect("the gait stands");
    let past = flags_past_the_limit(peak.fraction, peak.fraction.next_down(), |fraction| {
        for leg in &mut robot.legs {
            for d in &mut leg.dynamics {
                d.max_load_fraction = fraction;
            }
        }
        flagged(&robot, &table, IssueKind::ServoLoad)
    });
    assert!(
        past.contains(&(Some(peak.frame), Some(peak.leg))),
        "{past:?}"
    );
}

#[test]
fn a_stance_foot_that_moves_exactly_the_tolerance_does_not_slip() {
    let (robot, mut table) = limit_table();
    // Leg4 (index 3) in a frame where it stands before and after.
    let n = table.frames.len();
    let k = (1..n - 1)
        .find(|&k| (k - 1..=k + 1).all(|m| table.frames[m].stance[3]))
        .unwrap();
    let foot = |t: &GaitTable, m: usize| t.frames[m].feet_world_mm[3];
    assert_eq!(
        foot(&table, k - 1),
        foot(&table, k),
        "a stance foot stays put to the bit"
    );
    assert_eq!(foot(&table, k + 1), foot(&table, k));
    assert_eq!(foot(&table, k).z, 0.0);
    let tol = gait::check::POSITION_TOLERANCE_MM;
    let past = flags_past_the_limit(tol, tol.next_up(), |z| {
        table.frames[k].feet_world_mm[3].z = z;
        flagged(&robot, &table, IssueKind::Slip)
    });
    let leg4 = Some(LegId::BackRight);
    assert_eq!(past, vec![(Some(k), leg4), (Some(k + 1), leg4)]);
}

/// `table`'s cycle started at frame `start`: the frames before it move on
/// one cycle to the end, and every frame is renumbered.
fn cycle_started_at(table: &GaitTable, start: usize) -> GaitTable {
    let mut rotated = table.clone();
    rotated.frames = table.frames[start..]
        .iter()
        .cloned()
        .chain(
            table.frames[..start]
                .iter()
                .map(|f| table.frame_cycles_on(f, 1.0)),
        )
        .collect();
    for (k, f) in rotated.frames.iter_mut().enumerate() {
        f.index = k;
    }
    rotated
}

/// A cycle may start with a swing: the foot then stands, before it, where
/// the cycle's last frame leaves it one cycle back. The forward gait started
/// at Leg3's first swing frame flags no stride; its landing moved on by half
/// a millimetre is flagged, and the message says by how much. So is
/// turn-left's Leg3 landing turned half a degree further (as planned: a
/// turning cycle's centre is placed by its last frame, so its frames cannot
/// be rotated).
#[test]
fn a_cycle_that_starts_with_a_swing_lands_each_foot_one_cycle_on() {
    let robot = shipped_robot();
    for (rel, rotate) in [
        ("gaits/forward.yaml", true),
        ("gaits/turn-left.yaml", false),
    ] {
        let table = plan_file(&robot, rel);
        let first = (0..table.frames.len())
            .find(|&k| !table.frames[k].stance[2])
            .unwrap();
        let mut rotated = if rotate {
            let rotated = cycle_started_at(&table, first);
            assert_eq!(rotated.frames[0].swing_leg, Some(LegId::BackLeft));
            rotated
        } else {
            table
        };
        let first = if rotate { 0 } else { first };
        assert!(
            flagged(&robot, &rotated, IssueKind::Stride).is_empty(),
            "{rel}: {:#?}",
            gait::check(&robot, &rotated).issues
        );
        let last = (first..rotated.frames.len())
            .take_while(|&k| !rotated.frames[k].stance[2])
            .last()
            .unwrap();
        let foot = rotated.frames[last].feet_world_mm[2];
        let expected = match (rotated.turn, rotated.turn_centre_world_mm()) {
            (Some(t), Some(c)) => {
                // Half a degree further about the turning centre.
                let (s, co) = 0.5f64.to_radians().sin_cos();
                let v = foot.xy() - c;
                let moved = c + nalgebra::Vector2::new(co * v.x - s * v.y, s * v.x + co * v.y);
                rotated.frames[last].feet_world_mm[2] =
                    nalgebra::Point3::new(moved.x, moved.y, foot.z);
                format!(
                    "the swing turns the foot {:.3} deg about the turning centre, the turn is {:.3} deg",
                    rad_to_deg(t.angle_rad) + 0.5,
                    rad_to_deg(t.angle_rad)
                )
            }
            _ => {
                let d = Vector3::new(rotated.direction_body.x, rotated.direction_body.y, 0.0);
                rotated.frames[last].feet_world_mm[2] += d * 0.5;
                format!(
                    "the swing moves the foot {:.3} mm along the travel direction, the stride is {:.3} mm",
                    rotated.stride_mm + 0.5,
                    rotated.stride_mm
                )
            }
        };
        let report = gait::check(&robot, &rotated);
        let strides: Vec<_> = report
            .issues
            .iter()
            .filter(|i| i.kind == IssueKind::Stride)
            .collect();
        assert_eq!(strides.len(), 1, "{rel}: {strides:#?}");
        assert_eq!(strides[0].frame, Some(last));
        assert!(
            strides[0].message.starts_with(&expected),
            "{rel}: {} is not {expected}",
            strides[0].message
        );
    }
}

#[test]
fn a_landing_exactly_the_tolerance_off_the_stride_passes() {
    let (robot, mut table) = limit_table();
    // Leg3 (index 2): where it stands before its swing, and its last swing
    // frame, moved to one stride on plus z.
    let swing: Vec<usize> = (0..table.frames.len())
        .filter(|&k| !table.frames[k].stance[2])
        .collect();
    let (first, last) = (swing[0], *swing.last().unwrap());
    assert!(first > 0);
    let before = table.frames[first - 1].feet_world_mm[2];
    assert_eq!(before.z, 0.0);
    let tol = gait::check::POSITION_TOLERANCE_MM;
    let past = flags_past_the_limit(tol, tol.next_up(), |z| {
        let mut landing = table.point_cycles_on(&before, 1.0);
        landing.z = z;
        table.frames[last].feet_world_mm[2] = landing;
        flagged(&robot, &table, IssueKind::Stride)
    });
    assert_eq!(past, vec![(Some(last), Some(LegId::BackLeft))]);
}
