//! The library's claims about its tables, checked by an independent checker
//! (tests/checker/mod.rs, which reads only JSON): every shipped gait and
//! every transition, the documented margins, and one deliberately broken
//! table per check kind, which the library, `spider-gait check --table` and
//! the checker must all reject at the right frame.

mod checker;

use std::path::{Path, PathBuf};

use serde_json::Value;
use spider_kit::export::{ExportOptions, Exported, Format, GaitSource, export};
use spider_kit::gait::{self, IssueKind};
use spider_kit::robot::{self, Robot};
use spider_kit::spider_table::decode;
use spider_kit::table::{GaitTable, TableDocument};

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn shipped_robot() -> Robot {
    robot::load(&root().join("robots/spider.yaml")).unwrap()
}

/// The resolved robot as `spider-ik check-robot --format json` prints it.
fn robot_json(robot: &Robot) -> Value {
    serde_json::to_value(robot.document()).unwrap()
}

fn shipped_gaits() -> Vec<GaitSource> {
    ["backward", "forward", "left", "right"]
        .iter()
        .map(|n| GaitSource::load(&root().join(format!("gaits/{n}.yaml"))).unwrap())
        .collect()
}

/// The shipped export (JSON and binary, with transitions) into `dir`.
fn export_shipped(dir: &Path) -> Exported {
    let (robot, source) = robot::load_file(&root().join("robots/spider.yaml")).unwrap();
    let opts = ExportOptions::new(dir, vec![Format::Json, Format::Binary]);
    export(&robot, &source, &shipped_gaits(), &opts, &mut |_| {}).unwrap()
}

fn read_json(path: &Path) -> Value {
    serde_json::from_slice(&std::fs::read(path).unwrap()).unwrap()
}

/// Every exported table's pulse widths, recomputed from its angles through
/// the robot JSON's servo calibration, and decoded from its `.bin`.
fn check_pulses(robot: &Value, table: &Value, bin: &Path) {
    let bytes = std::fs::read(bin).unwrap();
    let view = decode(&bytes).unwrap();
    for (k, f) in table["frames"].as_array().unwrap().iter().enumerate() {
        let pulses = view.pulses_us(k).unwrap();
        for leg in 0..4 {
            for j in 0..3 {
                let s = &robot["legs"][leg]["servo"][j];
                let q = f["joints_deg"][leg][j].as_f64().unwrap();
                let want = (s["centre_us"].as_f64().unwrap()
                    + s["direction"].as_f64().unwrap() * s["us_per_deg"].as_f64().unwrap() * q)
                    .round();
                let json = f["pwm_us"][leg][j].as_f64().unwrap();
                assert_eq!(
                    json,
                    want,
                    "{} frame {k} L{}{}",
                    table["gait"],
                    leg + 1,
                    j + 1
                );
                assert_eq!(
                    f64::from(pulses[leg * 3 + j]),
                    want,
                    "{} frame {k}",
                    table["gait"]
                );
            }
        }
    }
}

#[test]
fn every_shipped_table_passes_the_independent_checker_and_agrees_with_the_library() {
    let dir = tempfile::tempdir().unwrap();
    let exported = export_shipped(dir.path());
    let robot = shipped_robot();
    let rj = robot_json(&robot);
    let independent = checker::Robot::from_json(&rj);
    let manifest = read_json(&dir.path().join("manifest.json"));
    // Gaits: the library's own check, for its figures.
    for (g, table) in manifest["gaits"]
        .as_array()
        .unwrap()
        .iter()
        .zip(&exported.gaits)
    {
        let name = g["name"].as_str().unwrap();
        let json = read_json(&dir.path().join(format!("{name}.json")));
        let found = checker::check(&independent, &json, checker::Kind::Cycle);
        assert!(found.problems.is_empty(), "{name}: {:#?}", found.problems);
        assert!(found.margin_disagreement <= 1e-6, "{name}");
        assert!(found.max_fk_miss_mm <= 1e-6, "{name}");
        let report = gait::check(&robot, table);
        assert!(
            (found.min_margin.0 - report.min_margin.0).abs() <= 1e-6,
            "{name}"
        );
        assert_eq!(found.min_margin.1, report.min_margin.1, "{name}");
        let stated = g["min_stability_margin_mm"].as_f64().unwrap();
        assert!((found.min_margin.0 - stated).abs() <= 1e-6, "{name}");
        assert!(
            (found.max_speed_deg_s - report.max_joint_speed.0).abs() <= 1e-6,
            "{name}: {} vs {}",
            found.max_speed_deg_s,
            report.max_joint_speed.0
        );
        assert!(
            (found.max_accel_deg_s2 - report.max_joint_accel.0).abs() <= 1e-6,
            "{name}: {} vs {}",
            found.max_accel_deg_s2,
            report.max_joint_accel.0
        );
        assert!(
            (found.min_zmp_margin.0 - report.min_zmp_margin.0).abs() <= 1e-6,
            "{name}: {:?} vs {:?}",
            found.min_zmp_margin,
            report.min_zmp_margin
        );
        assert_eq!(found.min_zmp_margin.1, report.min_zmp_margin.1, "{name}");
        check_pulses(&rj, &json, &dir.path().join(format!("{name}.bin")));
    }
    // Transitions: 12, each checked as a table played once.
    let transitions = manifest["transitions"].as_array().unwrap();
    assert_eq!(transitions.len(), 12);
    for t in transitions {
        let name = t["name"].as_str().unwrap();
        let json = read_json(&dir.path().join(format!("transitions/{name}.json")));
        let found = checker::check(&independent, &json, checker::Kind::Transition);
        assert!(found.problems.is_empty(), "{name}: {:#?}", found.problems);
        let stated = t["min_stability_margin_mm"].as_f64().unwrap();
        assert!((found.min_margin.0 - stated).abs() <= 1e-6, "{name}");
        // The last frame has every foot down and the body back at the start.
        let last = json["frames"].as_array().unwrap().last().unwrap().clone();
        assert!(last["stance"].as_array().unwrap().iter().all(|s| s == true));
        check_pulses(
            &rj,
            &json,
            &dir.path().join(format!("transitions/{name}.bin")),
        );
    }
}

#[test]
fn the_documented_margins_are_what_the_tables_hold() {
    let robot = shipped_robot();
    let independent = checker::Robot::from_json(&robot_json(&robot));
    let plan = |file: &str| {
        let spec = gait::load(&root().join(file)).unwrap();
        serde_json::to_value(gait::plan(&robot, &spec).unwrap().document()).unwrap()
    };
    // README and docs/gaits.md: forward keeps 15.3 mm, at frame 74 (the
    // lift of Leg3); the first shipped forward gait kept 15.1 mm at frame
    // 44 (the lift of Leg3 too).
    for (file, mm, frame) in [
        ("gaits/forward.yaml", 15.3, 74),
        ("docs/examples/forward-paper-stance.yaml", 15.1, 44),
    ] {
        let table = plan(file);
        let found = checker::check(&independent, &table, checker::Kind::Cycle);
        assert!(
            (found.min_margin.0 - mm).abs() < 0.05,
            "{file}: {:?}",
            found.min_margin
        );
        assert_eq!(found.min_margin.1, frame, "{file}");
        assert_eq!(table["frames"][frame]["phase"], "lift", "{file}");
        assert_eq!(table["frames"][frame]["swing_leg"], 3, "{file}");
    }
    // The paper's plain sequence tips by 56.9 mm when Leg1 lifts.
    let plain = plan("docs/examples/paper-plain-forward.yaml");
    let found = checker::check(&independent, &plain, checker::Kind::Cycle);
    assert!(
        (found.min_margin.0 + 56.9).abs() < 0.05,
        "{:?}",
        found.min_margin
    );
    let k = found.min_margin.1;
    assert_eq!(plain["frames"][k]["swing_leg"], 1);
    assert!(
        found
            .problems
            .iter()
            .any(|p| p.starts_with(&format!("margin frame {k}:")))
    );
}

/// The forward table, one frame of it broken by `break_it`, written to a
/// file; what the library, the CLI and the checker say of it.
struct Broken {
    issues: Vec<(IssueKind, Option<usize>)>,
    cli_stdout: String,
    cli_status: Option<i32>,
    checker: Vec<String>,
}

fn broken(break_it: impl FnOnce(&mut Value, &checker::Robot, usize)) -> Broken {
    let robot = shipped_robot();
    let independent = checker::Robot::from_json(&robot_json(&robot));
    let spec = broken_spec();
    let mut doc = serde_json::to_value(gait::plan(&robot, &spec).unwrap().document()).unwrap();
    // A carry frame of Leg1: Leg1 in the air, the other three down.
    let k = doc["frames"]
        .as_array()
        .unwrap()
        .iter()
        .position(|f| f["phase"] == "carry" && f["swing_leg"] == 1)
        .unwrap();
    break_it(&mut doc, &independent, k);
    let dir = tempfile::tempdir().unwrap();
    let file: PathBuf = dir.path().join("broken.json");
    std::fs::write(&file, serde_json::to_vec_pretty(&doc).unwrap()).unwrap();
    let parsed: TableDocument = serde_json::from_value(doc.clone()).unwrap();
    let table = GaitTable::from_document(&parsed, &robot).unwrap();
    let report = gait::check(&robot, &table);
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_spider-gait"))
        .current_dir(root())
        .args(["check", "--table"])
        .arg(&file)
        .output()
        .unwrap();
    Broken {
        issues: report.issues.iter().map(|i| (i.kind, i.frame)).collect(),
        cli_stdout: String::from_utf8_lossy(&out.stdout).into_owned(),
        cli_status: out.status.code(),
        checker: checker::check(&independent, &doc, checker::Kind::Cycle).problems,
    }
}

/// The library flags `kind` at `frame` (any frame for `None`), the CLI
/// prints it and exits 1, and the checker reports a problem starting with
/// `checker_says`.
fn assert_rejected(b: &Broken, kind: IssueKind, frame: Option<usize>, checker_says: &str) {
    assert!(
        b.issues
            .iter()
            .any(|(k, f)| *k == kind && (frame.is_none() || *f == frame)),
        "{kind:?} at {frame:?} not among {:?}",
        b.issues
    );
    assert_eq!(b.cli_status, Some(1), "{}", b.cli_stdout);
    let line = match frame {
        Some(f) => format!("FAIL {} frame {f}", kind.name()),
        None => format!("FAIL {}", kind.name()),
    };
    // The CLI lists the first 12 failures; its last line counts them per
    // kind.
    let counted = b.cli_stdout.lines().any(|l| {
        let k = kind.name();
        l.trim_start().starts_with("FAILED:")
            && (l.contains(&format!("({k} ")) || l.contains(&format!(", {k} ")))
    });
    assert!(
        b.cli_stdout.contains(&line) || (frame.is_none() && counted),
        "{line} not in\n{}",
        b.cli_stdout
    );
    if !checker_says.is_empty() {
        assert!(
            b.checker.iter().any(|p| p.starts_with(checker_says)),
            "checker: {:#?}",
            b.checker
        );
    }
}

fn set3(v: &mut Value, p: [f64; 3]) {
    *v = serde_json::json!(p);
}

fn get3(v: &Value) -> [f64; 3] {
    [0, 1, 2].map(|i| v[i].as_f64().unwrap())
}

#[test]
fn the_unbroken_table_passes_everywhere() {
    let b = broken(|_, _, _| {});
    assert!(b.issues.is_empty(), "{:?}", b.issues);
    assert_eq!(b.cli_status, Some(0), "{}", b.cli_stdout);
    assert!(b.cli_stdout.contains("PASS"));
    assert!(b.checker.is_empty(), "{:?}", b.checker);
}

#[test]
fn a_foot_out_of_reach_is_rejected() {
    let b = broken(|doc, _, k| {
        let f = &mut doc["frames"][k];
        let body = get3(&f["body_world_mm"]);
        let foot = [400.0, -300.0, -60.0];
        set3(&mut f["feet_body_mm"][0], foot);
        set3(
            &mut f["feet_world_mm"][0],
            [body[0] + foot[0], body[1] + foot[1], body[2] + foot[2]],
        );
        f["joints_deg"][0] = Value::Null;
    });
    assert_rejected(&b, IssueKind::OutOfReach, Some(b_frame()), "reach frame");
}

/// The gait every negative case breaks: the shipped forward gait without
/// sag compensation, so that a frame's angles are its feet's IK and a test
/// can move a foot by setting both.
fn broken_spec() -> gait::GaitSpec {
    let mut spec = gait::load(&root().join("gaits/forward.yaml")).unwrap();
    assert!(spec.sag_compensation);
    spec.sag_compensation = false;
    spec
}

/// The frame every negative case breaks (Leg1's first carry frame of
/// [`broken_spec`]).
fn b_frame() -> usize {
    let robot = shipped_robot();
    let spec = broken_spec();
    let t = gait::plan(&robot, &spec).unwrap();
    t.frames
        .iter()
        .position(|f| f.phase.name() == "carry" && f.swing_leg.map(|l| l.number()) == Some(1))
        .unwrap()
}

#[test]
fn a_joint_past_its_limit_is_rejected() {
    let b = broken(|doc, robot, k| {
        let f = &mut doc["frames"][k];
        let mut q = get3(&f["joints_deg"][0]);
        q[1] = 95.0; // the femur's limit is 85
        let foot = robot.foot_body(0, q);
        let body = get3(&f["body_world_mm"]);
        set3(&mut f["joints_deg"][0], q);
        set3(&mut f["feet_body_mm"][0], foot);
        set3(
            &mut f["feet_world_mm"][0],
            [body[0] + foot[0], body[1] + foot[1], body[2] + foot[2]],
        );
    });
    assert_rejected(&b, IssueKind::JointLimit, Some(b_frame()), "limits frame");
}

#[test]
fn angles_that_miss_their_foot_are_rejected() {
    let b = broken(|doc, _, k| {
        let q = &mut doc["frames"][k]["joints_deg"][1][0];
        *q = serde_json::json!(q.as_f64().unwrap() + 0.01);
    });
    assert_rejected(&b, IssueKind::FkMismatch, Some(b_frame()), "fk frame");
}

#[test]
fn a_stance_foot_that_slips_is_rejected() {
    let b = broken(|doc, _, k| {
        let p = &mut doc["frames"][k]["feet_world_mm"][1][0];
        *p = serde_json::json!(p.as_f64().unwrap() + 1.0);
    });
    assert_rejected(&b, IssueKind::Slip, Some(b_frame()), "slip frame");
}

#[test]
fn a_swing_short_of_the_stride_is_rejected() {
    let b = broken(|doc, _, _| {
        let s = doc["stride_mm"].as_f64().unwrap();
        doc["stride_mm"] = serde_json::json!(s + 1.0);
    });
    assert_rejected(&b, IssueKind::Stride, None, "stride leg");
}

#[test]
fn a_stored_margin_that_the_feet_do_not_give_is_rejected() {
    let b = broken(|doc, _, k| {
        let m = &mut doc["frames"][k]["stability_margin_mm"];
        *m = serde_json::json!(m.as_f64().unwrap() + 5.0);
    });
    assert_rejected(&b, IssueKind::Margin, Some(b_frame()), "margin frame");
}

#[test]
fn a_margin_below_the_required_one_is_rejected() {
    let b = broken(|doc, _, _| doc["required_margin_mm"] = serde_json::json!(40.0));
    assert_rejected(&b, IssueKind::Margin, None, "margin frame");
}

#[test]
fn a_joint_faster_than_its_servo_is_rejected() {
    let b = broken(|doc, _, _| {
        let p = doc["frame_period_ms"].as_f64().unwrap();
        doc["frame_period_ms"] = serde_json::json!(p / 5.0);
    });
    assert_rejected(&b, IssueKind::JointSpeed, None, "speed frame");
}

#[test]
fn a_joint_accelerating_faster_than_its_servo_is_rejected() {
    // 1.8 times the pace: the fastest joint moves at 1.8 × 135 = 243 deg/s,
    // under its 300 deg/s, but accelerates at 3.24 × 2622 = 8495 deg/s^2,
    // above its 6000. (The body's accelerations grow as much, so the
    // zero-moment point leaves the support too.)
    let b = broken(|doc, _, _| {
        let p = doc["frame_period_ms"].as_f64().unwrap();
        doc["frame_period_ms"] = serde_json::json!(p / 1.8);
    });
    assert_rejected(&b, IssueKind::JointAccel, None, "accel frame");
    assert!(
        b.issues
            .iter()
            .all(|(k, _)| matches!(k, IssueKind::JointAccel | IssueKind::Zmp)),
        "{:?}",
        b.issues
    );
    assert!(!b.checker.iter().any(|p| p.starts_with("speed frame")));
}

#[test]
fn a_body_that_jerks_its_zero_moment_point_out_of_the_support_is_rejected() {
    // While Leg1 (FR) is carried, the body of one frame is put 0.5 mm
    // towards FR, across the edge FL-BR of the support triangle, and its
    // joints solved again for the feet that stand where they stood: every
    // frame still holds its feet, limits and a static margin of at least
    // 15 mm, but the body jumps out and back within two frame periods, and
    // its acceleration throws the zero-moment point
    // 0.5 + 110 * 2 * 0.5 / (9807 * 0.0694^2) = 2.8 mm towards the edge,
    // below the required margin.
    let robot = shipped_robot();
    let k = b_frame();
    let b = broken(|doc, _, _| {
        let f = &mut doc["frames"][k];
        let mut body = get3(&f["body_world_mm"]);
        let s = 0.5 / 2f64.sqrt();
        body[0] += s;
        body[1] -= s;
        set3(&mut f["body_world_mm"], body);
        let mut support = Vec::new();
        for leg in robot::LegId::ALL {
            let i = leg.index();
            let w = get3(&f["feet_world_mm"][i]);
            let foot = [w[0] - body[0], w[1] - body[1], w[2] - body[2]];
            set3(&mut f["feet_body_mm"][i], foot);
            let l = robot.leg(leg);
            let p = l.leg_from_body_point(&nalgebra::Point3::from(foot));
            let q = spider_kit::kinematics::solve_leg(l, &p, robot.default_knee).unwrap();
            set3(&mut f["joints_deg"][i], q.q_rad.map(f64::to_degrees));
            if f["stance"][i] == true {
                support.push(nalgebra::Point2::new(w[0], w[1]));
            }
        }
        let com = nalgebra::Point2::new(
            body[0] + robot.body.com_body_mm.x,
            body[1] + robot.body.com_body_mm.y,
        );
        let m = spider_kit::gait::stability::stability_margin(&support, &com);
        assert!(m >= 15.0, "static margin {m}");
        f["stability_margin_mm"] = serde_json::json!(m);
    });
    assert_rejected(&b, IssueKind::Zmp, Some(k), &format!("zmp frame {k}:"));
    assert!(
        b.issues
            .iter()
            .all(|(kind, _)| matches!(kind, IssueKind::Zmp | IssueKind::JointAccel)),
        "{:?}",
        b.issues
    );
}

#[test]
fn a_joint_step_above_the_gaits_maximum_is_rejected() {
    let b = broken(|doc, _, _| doc["max_joint_step_deg"] = serde_json::json!(0.5));
    assert_rejected(&b, IssueKind::JointStep, None, "step frame");
}

#[test]
fn a_planner_note_is_a_failure() {
    let b = broken(|doc, _, _| {
        doc["notes"] =
            serde_json::json!(["sway before lifting Leg1: best margin 3.0 mm < required 15.0 mm"]);
    });
    assert_rejected(&b, IssueKind::Plan, None, "");
}

/// A transition with a stance foot moved is refused by the transition
/// check; the planned one passes.
#[test]
fn a_broken_transition_fails_its_check() {
    let robot = shipped_robot();
    let load = |n: &str| gait::load(&root().join(format!("gaits/{n}.yaml"))).unwrap();
    let (fs, ls) = (load("forward"), load("left"));
    let from = gait::plan(&robot, &fs).unwrap();
    let to = gait::plan(&robot, &ls).unwrap();
    let mut t = gait::plan_transition(&robot, &from, &to, &ls).unwrap();
    assert!(gait::check_transition(&robot, &from, &t, &to).passed());
    let k = t.frames.len() / 2;
    let stance = (0..4).find(|&i| t.frames[k].stance[i]).unwrap();
    t.frames[k].feet_world_mm[stance].x += 1.0;
    let report = gait::check_transition(&robot, &from, &t, &to);
    assert!(
        report
            .issues
            .iter()
            .any(|i| i.kind == IssueKind::Slip && i.frame == Some(k)),
        "{:?}",
        report.issues
    );
}
