//! Single-target `spider-ik` commands: solve, fk, reach, check-robot.

use crate::common::{spider_ik, stderr, stdout, write};

#[test]
fn solve_prints_the_angles_in_degrees() {
    let out = spider_ik()
        .args(["solve", "--leg", "1", "130", "0", "-110"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let text = stdout(&out);
    // The FK residual depends on the platform's libm in its last bits:
    // check it numerically, snapshot the rest.
    let (angles, residual) = text.split_once(" (FK check ").expect("FK check printed");
    insta::assert_snapshot!(angles, @"Leg1 (FR), knee up: q1 = 0.000000, q2 = 10.769308, q3 = -12.415527 deg");
    let residual_mm: f64 = residual
        .trim_end()
        .trim_end_matches(" mm)")
        .parse()
        .unwrap();
    assert!(residual_mm < 1e-9, "{residual}");
}

#[test]
fn solve_accepts_leg_names_body_frame_radians_and_json() {
    let out = spider_ik()
        .args([
            "solve", "--leg", "fl", "--frame", "body", "--units", "rad", "--format", "json",
        ])
        .args(["201.92388155425118", "171.92388155425118", "-110"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let v: serde_json::Value = serde_json::from_str(&stdout(&out)).unwrap();
    assert_eq!(v["leg"], 2);
    assert_eq!(v["frame"], "body");
    assert_eq!(v["units"], "rad");
    assert_eq!(v["status"], "ok");
    // The neutral foot of Leg2 at z = -110: q1 = 0, q2 = 10.769308°.
    assert!(v["q1"].as_f64().unwrap().abs() < 1e-9);
    assert!((v["q2"].as_f64().unwrap() - 10.769308f64.to_radians()).abs() < 1e-8);
    assert!(v["fk_error_mm"].as_f64().unwrap() < 1e-9);
}

#[test]
fn solve_csv_has_the_batch_columns() {
    let out = spider_ik()
        .args([
            "solve", "--leg", "BR", "--format", "csv", "150", "10", "-100",
        ])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let text = stdout(&out);
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("leg,x,y,z,q1,q2,q3,status"));
    let row: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(row[0], "4");
    assert_eq!(row[7], "ok");
    assert_eq!(lines.next(), None);
}

#[test]
fn the_knee_branch_can_be_chosen() {
    // The shipped tibia limits allow the knee-up branch only.
    let out = spider_ik()
        .args(["solve", "--leg", "1", "--knee", "down", "130", "0", "-110"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    assert!(
        stderr(&out).contains("unreachable with knee down: joint L13 would be at"),
        "{}",
        stderr(&out)
    );
}

#[test]
fn fk_inverts_solve() {
    let out = spider_ik()
        .args(["fk", "--leg", "1", "0", "10.769308", "-12.415527"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    insta::assert_snapshot!(stdout(&out), @r"
    Leg1 (FR) leg frame:  x = 130.000000, y = 0.000000, z = -110.000000 mm
    Leg1 (FR) body frame: x = 201.923882, y = -171.923882, z = -110.000000 mm
    ");
}

#[test]
fn fk_warns_about_angles_outside_the_limits() {
    let out = spider_ik()
        .args(["fk", "--leg", "2", "70", "0", "0", "--format", "json"])
        .output()
        .unwrap();
    assert_eq!(
        out.status.code(),
        Some(1),
        "outside the limits is a failure, as in batches"
    );
    let v: serde_json::Value = serde_json::from_str(&stdout(&out)).unwrap();
    assert_eq!(v["within_limits"], false);
    let text = spider_ik()
        .args(["fk", "--leg", "2", "70", "0", "0"])
        .output()
        .unwrap();
    assert_eq!(text.status.code(), Some(1));
    assert!(stdout(&text).contains("Leg2 (FL) leg frame:"));
    assert!(
        stderr(&text).contains("warning: Leg2 (FL): L21 = 70.000 deg outside [-60.000, 60.000]"),
        "{}",
        stderr(&text)
    );
}

#[test]
fn usage_errors_from_the_parser_are_one_line() {
    for args in [
        vec!["solve", "--leg", "1", "--knee", "sideways", "1", "2", "3"],
        vec!["solve", "--leg", "9", "1", "2", "3"],
        vec!["frobnicate"],
        vec!["solve", "--leg", "1", "1", "2"],
    ] {
        let out = spider_ik().args(&args).output().unwrap();
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        let err = stderr(&out);
        assert_eq!(err.lines().count(), 1, "{args:?}: {err}");
        assert!(err.starts_with("spider-ik: error: "), "{err}");
        assert!(err.trim_end().ends_with("(see spider-ik --help)"), "{err}");
    }
    let knee = spider_ik()
        .args(["solve", "--leg", "1", "--knee", "sideways", "1", "2", "3"])
        .output()
        .unwrap();
    assert!(
        stderr(&knee).contains("possible values: up, down"),
        "{}",
        stderr(&knee)
    );
}

#[test]
fn reach_prints_the_segment() {
    let out = spider_ik()
        .args([
            "reach",
            "--leg",
            "1",
            "--direction",
            "forward",
            "--height",
            "-110",
        ])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    insta::assert_snapshot!(stdout(&out), @r"
    Leg1 (FR) forward at z = -110.000 mm (body frame, knee up), through (201.924, -171.924, -110.000):
      start  (85.369, -171.924, -110.000) mm
      end    (317.673, -171.924, -110.000) mm
      length 232.304 mm
    ");
    let json = spider_ik()
        .args([
            "reach",
            "--leg",
            "3",
            "--direction",
            "left",
            "--height",
            "-110",
            "--format",
            "json",
        ])
        .output()
        .unwrap();
    let v: serde_json::Value = serde_json::from_str(&stdout(&json)).unwrap();
    assert_eq!(v["direction"], "left");
    let (s, e) = (&v["start_mm"], &v["end_mm"]);
    assert!(
        s[1].as_f64().unwrap() < e[1].as_f64().unwrap(),
        "left runs along +y"
    );
    assert_eq!(s[0], e[0]);
}

#[test]
fn reach_from_an_unreachable_height_fails() {
    let out = spider_ik()
        .args([
            "reach",
            "--leg",
            "1",
            "--direction",
            "forward",
            "--height",
            "-400",
        ])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    assert!(
        stderr(&out).contains("is not reachable: Leg1 (FR)"),
        "{}",
        stderr(&out)
    );
}

#[test]
fn check_robot_summarises_the_robot() {
    let out = spider_ik().arg("check-robot").output().unwrap();
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    insta::assert_snapshot!(stdout(&out));
}

#[test]
fn check_robot_json_is_the_resolved_robot_and_loads_back() {
    let dir = tempfile::tempdir().unwrap();
    let out = spider_ik()
        .args(["check-robot", "--format", "json"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let first = stdout(&out);
    let v: serde_json::Value = serde_json::from_str(&first).unwrap();
    assert_eq!(v["legs"].as_array().unwrap().len(), 4);
    let br = &v["legs"][3];
    assert_eq!(br["id"], 4);
    assert_eq!(br["mount"]["x_mm"], -110.0);
    assert_eq!(br["mount"]["yaw_deg"], -135.0);
    assert_eq!(br["dh"][2]["theta_offset_deg"], -90.0);
    assert_eq!(br["servo"][1]["channel"], 10);
    assert_eq!(br["servo"][1]["direction"], -1);
    assert_eq!(v["body"]["mass_kg"], 2.2);
    // JSON is YAML: the resolved robot is itself a valid robot file.
    let path = write(dir.path(), "resolved.json", &first);
    let again = spider_ik()
        .arg("--robot")
        .arg(&path)
        .args(["check-robot", "--format", "json"])
        .output()
        .unwrap();
    assert_eq!(again.status.code(), Some(0), "{}", stderr(&again));
    assert_eq!(stdout(&again), first);
}

#[test]
fn non_finite_input_is_an_error_not_nan_output() {
    for bad in ["NaN", "inf", "-inf"] {
        let out = spider_ik()
            .args(["solve", "--leg", "1", "100", bad, "-100"])
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(2), "{bad}");
        assert!(stdout(&out).is_empty());
        let err = stderr(&out);
        assert!(
            err.contains("target y = ") && err.contains("is not a finite number"),
            "{err}"
        );
        assert_eq!(err.lines().count(), 1, "{err}");
    }
    let out = spider_ik()
        .args(["fk", "--leg", "1", "0", "nan", "0"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(stderr(&out).contains("q2 = NaN is not a finite number"));
}

#[test]
fn unreachable_targets_exit_1_with_the_reason() {
    let cases = [
        (
            ["400", "0", "0"],
            "too far: the foot is 345.000 mm from the femur joint, more than L2 + L3 = 205.000 mm",
        ),
        (
            ["65", "0", "0"],
            "too close: the foot is 10.000 mm from the femur joint, less than |L2 - L3| = 45.000 mm",
        ),
        (
            ["0", "150", "-110"],
            "joint L11 would be at 90.000 deg, 30.000 deg beyond its limits [-60.000, 60.000] deg",
        ),
    ];
    for (xyz, why) in cases {
        let out = spider_ik()
            .args(["solve", "--leg", "1"])
            .args(xyz)
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(1), "{xyz:?}");
        let err = stderr(&out);
        assert!(
            err.starts_with("spider-ik: error: Leg1 (FR): target"),
            "{err}"
        );
        assert!(err.contains(why), "{err}");
        assert_eq!(err.lines().count(), 1);
        assert!(stdout(&out).is_empty());
    }
}

#[test]
fn usage_errors_exit_2() {
    let bad_leg = spider_ik()
        .args(["solve", "--leg", "7", "1", "2", "3"])
        .output()
        .unwrap();
    assert_eq!(bad_leg.status.code(), Some(2));
    assert!(stderr(&bad_leg).contains("unknown leg '7': expected 1, 2, 3, 4 or FR, FL, BL, BR"));

    let no_leg = spider_ik().args(["solve", "1", "2", "3"]).output().unwrap();
    assert_eq!(no_leg.status.code(), Some(2));
    assert!(stderr(&no_leg).contains("--leg is required"));

    let missing_z = spider_ik()
        .args(["solve", "--leg", "1", "1", "2"])
        .output()
        .unwrap();
    assert_eq!(missing_z.status.code(), Some(2));

    let not_a_number = spider_ik()
        .args(["solve", "--leg", "1", "1", "two", "3"])
        .output()
        .unwrap();
    assert_eq!(not_a_number.status.code(), Some(2));
    assert!(stderr(&not_a_number).contains("'two'"));
}

#[test]
fn a_missing_robot_file_is_named() {
    let out = spider_ik()
        .args(["--robot", "robots/nope.yaml", "check-robot"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = stderr(&out);
    assert!(
        err.contains("cannot read robot file 'robots/nope.yaml'"),
        "{err}"
    );
    assert_eq!(err.lines().count(), 1);
}

#[test]
fn help_shows_examples_and_version_works() {
    let out = spider_ik().args(["solve", "--help"]).output().unwrap();
    assert_eq!(out.status.code(), Some(0));
    assert!(stdout(&out).contains("spider-ik solve --leg 1 190 0 -110"));
    let v = spider_ik().arg("--version").output().unwrap();
    assert!(stdout(&v).starts_with("spider-ik "));
}

#[test]
fn workspace_summarises_and_draws_the_reach_map() {
    let dir = tempfile::tempdir().unwrap();
    let png = dir.path().join("reach.png");
    let out = spider_ik()
        .args(["workspace", "--leg", "BR", "--step", "2", "--plot"])
        .arg(&png)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    assert!(stdout(&out).starts_with("Leg4 (BR): "), "{}", stdout(&out));
    assert!(std::fs::metadata(&png).unwrap().len() > 10_000);
    // With a gait: its stance height and the part of the reach it uses.
    let svg = dir.path().join("reach.svg");
    let out = spider_ik()
        .args([
            "workspace",
            "--leg",
            "BR",
            "--step",
            "2",
            "--gait",
            "forward",
            "--plot",
        ])
        .arg(&svg)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let text = std::fs::read_to_string(&svg).unwrap();
    assert!(
        text.contains("stance height of &apos;forward&apos; (z = -150 mm)"),
        "{text}"
    );
    assert!(text.contains("part in use (the 3/4 rule)"));
    let unknown = spider_ik()
        .args([
            "workspace",
            "--leg",
            "BR",
            "--gait",
            "no-such-gait",
            "--plot",
        ])
        .arg(dir.path().join("never.svg"))
        .output()
        .unwrap();
    assert_eq!(unknown.status.code(), Some(2), "{}", stderr(&unknown));
    assert!(
        stderr(&unknown).contains("no-such-gait"),
        "{}",
        stderr(&unknown)
    );
    assert!(
        stderr(&unknown).lines().count() == 1,
        "{}",
        stderr(&unknown)
    );
    assert!(!dir.path().join("never.svg").exists());
    let bad = spider_ik()
        .args(["workspace", "--leg", "1", "--step", "0"])
        .output()
        .unwrap();
    assert_eq!(bad.status.code(), Some(2));
    assert!(stderr(&bad).contains("--step 0 must be between 0.05 and 30 degrees"));
    let unwritable = spider_ik()
        .args([
            "workspace",
            "--leg",
            "1",
            "--plot",
            "/nonexistent/dir/x.png",
        ])
        .output()
        .unwrap();
    // An output that cannot be written: status 3, naming the file.
    assert_eq!(unwritable.status.code(), Some(3));
    assert!(
        stderr(&unwritable).contains("/nonexistent/dir/x.png"),
        "{}",
        stderr(&unwritable)
    );
}
