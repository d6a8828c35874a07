//! Property tests with hostile robot and gait files: the shipped files with
//! a number replaced by an extreme or a NaN-like word, a line dropped or
//! doubled. Whatever the file, loading never panics and gives one line on
//! failure; a file that loads gives only finite numbers (robot summary,
//! planned tables, margins, checks), and every IK answer is within
//! `FK_TOLERANCE_MM` of its target by the DH forward kinematics.
//!
//! The CLI side of the same classes (statuses and messages) is the corpus
//! in tests/hostile/cases.yaml, run by tests/cli/hostile.rs.

use std::path::Path;

use proptest::prelude::*;
use spider_kit::gait;
use spider_kit::kinematics::{FK_TOLERANCE_MM, foot_leg, solve_leg};
use spider_kit::robot::{self, LegId, Robot};

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn shipped(rel: &str) -> String {
    std::fs::read_to_string(root().join(rel)).unwrap()
}

/// Byte ranges of the numbers in `text` (outside comments).
fn numbers(text: &str) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    let mut offset = 0;
    for line in text.split_inclusive('\n') {
        let code = line.split('#').next().unwrap_or("");
        let b = code.as_bytes();
        let mut i = 0;
        while i < b.len() {
            let starts = (b[i].is_ascii_digit() || b[i] == b'-')
                && (i == 0 || !(b[i - 1].is_ascii_alphanumeric() || b[i - 1] == b'_'));
            if starts {
                let mut j = i + 1;
                while j < b.len() && (b[j].is_ascii_digit() || matches!(b[j], b'.' | b'e' | b'-')) {
                    j += 1;
                }
                if b[i..j].iter().any(u8::is_ascii_digit) {
                    out.push((offset + i, offset + j));
                }
                i = j;
            } else {
                i += 1;
            }
        }
        offset += line.len();
    }
    out
}

/// What replaces a number.
const EXTREMES: &[&str] = &[
    "1e308", "-1e308", "1e309", "1e17", "-1e17", "1e-320", "0", "-0", "1e5", "-1e5", "9999",
    "-9999", "10001", ".nan", ".inf", "-.inf", "NaN", "yes", "~", "\"12\"", "[]", "{}",
];

#[derive(Debug, Clone)]
enum Edit {
    /// Replace number `k` (modulo their count) by `EXTREMES[e]`.
    Number(prop::sample::Index, usize),
    /// Drop line `k`.
    Drop(prop::sample::Index),
    /// Write line `k` twice.
    Double(prop::sample::Index),
}

fn edit() -> impl Strategy<Value = Edit> {
    prop_oneof![
        6 => (any::<prop::sample::Index>(), 0..EXTREMES.len()).prop_map(|(k, e)| Edit::Number(k, e)),
        1 => any::<prop::sample::Index>().prop_map(Edit::Drop),
        1 => any::<prop::sample::Index>().prop_map(Edit::Double),
    ]
}

fn apply(text: &str, edits: &[Edit]) -> String {
    let mut t = text.to_string();
    for e in edits {
        match e {
            Edit::Number(k, e) => {
                let spans = numbers(&t);
                if spans.is_empty() {
                    continue;
                }
                let (a, b) = spans[k.index(spans.len())];
                t.replace_range(a..b, EXTREMES[*e]);
            }
            Edit::Drop(k) | Edit::Double(k) => {
                let lines: Vec<&str> = t.split_inclusive('\n').collect();
                let i = k.index(lines.len());
                let mut out = String::new();
                for (j, l) in lines.iter().enumerate() {
                    if j != i || matches!(e, Edit::Double(_)) {
                        out.push_str(l);
                    }
                    if j == i && matches!(e, Edit::Double(_)) {
                        out.push_str(l);
                    }
                }
                t = out;
            }
        }
    }
    t
}

/// A loading error is one line naming the file.
fn one_line_naming(e: &dyn std::fmt::Display, file: &str) -> Result<(), TestCaseError> {
    let msg = e.to_string();
    prop_assert!(!msg.contains('\n'), "{msg}");
    prop_assert!(msg.starts_with(file), "{msg}");
    Ok(())
}

/// Every number a robot summary shows is finite, and IK answers near each
/// leg's neutral foot are FK-verified.
fn robot_is_sane(robot: &Robot) -> Result<(), TestCaseError> {
    let doc = serde_json::to_value(robot.document()).unwrap();
    fn all_finite(v: &serde_json::Value) -> bool {
        match v {
            serde_json::Value::Number(n) => n.as_f64().is_some_and(f64::is_finite),
            serde_json::Value::Null => false,
            serde_json::Value::Array(a) => a.iter().all(all_finite),
            serde_json::Value::Object(o) => o.values().all(all_finite),
            _ => true,
        }
    }
    prop_assert!(all_finite(&doc), "{doc}");
    for id in LegId::ALL {
        let leg = robot.leg(id);
        for dz in [-110.0, -60.0] {
            let target = leg.leg_from_body_point(&leg.neutral_foot_body(dz));
            if let Ok(sol) = solve_leg(leg, &target, robot.default_knee) {
                let miss = (foot_leg(leg, &sol.q_rad) - target).norm();
                prop_assert!(miss <= FK_TOLERANCE_MM, "{id}: FK misses by {miss} mm");
            }
        }
    }
    Ok(())
}

/// A gait that plans gives a table of finite numbers, and its check report
/// is finite too.
fn gait_is_sane(robot: &Robot, spec: &gait::GaitSpec) -> Result<(), TestCaseError> {
    let Ok(table) = gait::plan(robot, spec) else {
        return Ok(());
    };
    prop_assert!(table.frames.len() <= 12_000);
    prop_assert!(table.stride_mm.is_finite() && table.frame_period_ms.is_finite());
    for f in &table.frames {
        prop_assert!(f.stability_margin_mm.is_finite(), "frame {}", f.index);
        prop_assert!(f.time_ms.is_finite());
        for p in f.feet_body_mm.iter().chain(&f.feet_world_mm) {
            prop_assert!(p.iter().all(|v| v.is_finite()), "frame {}", f.index);
        }
        // A sag-compensated frame's angles are commands: its plan (the
        // command less the offset) lands on the foot.
        for (leg, q) in LegId::ALL.iter().zip(f.planned_rad()) {
            let Some(q) = q else { continue };
            let l = robot.leg(*leg);
            let miss =
                (foot_leg(l, &q) - l.leg_from_body_point(&f.feet_body_mm[leg.index()])).norm();
            prop_assert!(
                miss <= FK_TOLERANCE_MM,
                "frame {} {leg}: {miss} mm",
                f.index
            );
        }
    }
    let report = gait::check(robot, &table);
    prop_assert!(report.min_margin.0.is_finite());
    prop_assert!(report.max_joint_speed.0.is_finite());
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(96))]

    #[test]
    fn a_hostile_robot_file_is_refused_in_one_line_or_gives_only_finite_answers(
        edits in prop::collection::vec(edit(), 1..4)
    ) {
        let text = apply(&shipped("robots/spider.yaml"), &edits);
        match robot::load_str(&text, Path::new("robots/bad.yaml")) {
            Err(e) => one_line_naming(&e, "robots/bad.yaml")?,
            Ok(robot) => {
                robot_is_sane(&robot)?;
                let spec = gait::load(&root().join("gaits/forward.yaml")).unwrap();
                gait_is_sane(&robot, &spec)?;
            }
        }
    }

    #[test]
    fn a_hostile_gait_file_is_refused_in_one_line_or_plans_only_finite_tables(
        edits in prop::collection::vec(edit(), 1..4),
        which in 0usize..4,
    ) {
        let name = ["forward", "backward", "left", "right"][which];
        let text = apply(&shipped(&format!("gaits/{name}.yaml")), &edits);
        let robot = robot::load(&root().join("robots/spider.yaml")).unwrap();
        match gait::load_str(&text, Path::new("gaits/bad.yaml")) {
            Err(e) => one_line_naming(&e, "gaits/bad.yaml")?,
            Ok(spec) => gait_is_sane(&robot, &spec)?,
        }
    }
}

#[test]
fn the_number_finder_finds_the_numbers() {
    let t = "a: 12\nb: [-3.5, 1e-3] # 99\nc_2: x\n";
    let found: Vec<&str> = numbers(t).into_iter().map(|(a, b)| &t[a..b]).collect();
    assert_eq!(found, ["12", "-3.5", "1e-3"]);
}
