//! Robot-file errors: each class ends in one line naming file, line and
//! column, with exit status 2, and never a panic.

use crate::common::{shipped_robot_with, spider_ik, stderr, write};

/// Runs `check-robot` on `text` and returns (line reported, message).
fn check(text: &str) -> (usize, String) {
    let dir = tempfile::tempdir().unwrap();
    let path = write(dir.path(), "robot.yaml", text);
    let out = spider_ik()
        .arg("--robot")
        .arg(&path)
        .arg("check-robot")
        .output()
        .unwrap();
    assert_eq!(
        out.status.code(),
        Some(2),
        "stdout: {}",
        String::from_utf8_lossy(&out.stdout)
    );
    let err = stderr(&out);
    assert_eq!(err.lines().count(), 1, "one line expected: {err}");
    let prefix = format!("spider-ik: error: {}:", path.display());
    let rest = err
        .strip_prefix(&prefix)
        .unwrap_or_else(|| panic!("error must start with the path: {err}"));
    let line: usize = rest
        .split(':')
        .next()
        .unwrap()
        .parse()
        .expect("a line number");
    (line, err.trim_end().to_string())
}

/// The 1-based line of the first line containing `needle`.
fn line_of(text: &str, needle: &str) -> usize {
    text.lines()
        .position(|l| l.contains(needle))
        .expect("needle in text")
        + 1
}

#[test]
fn unknown_fields_are_named() {
    let text = shipped_robot_with(
        "  neutral_reach_mm: 130\n",
        "  neutral_reach_mm: 130\n  colour: red\n",
    );
    let (line, msg) = check(&text);
    assert_eq!(line, line_of(&text, "colour: red"));
    assert!(
        msg.contains("unknown field `colour`, expected one of"),
        "{msg}"
    );
}

#[test]
fn missing_fields_are_named() {
    let text = shipped_robot_with("  mass_kg: 2.2\n", "");
    let (_, msg) = check(&text);
    assert!(msg.contains("missing field `mass_kg`"), "{msg}");

    let text = shipped_robot_with("  neutral_reach_mm: 130\n", "");
    let (line, msg) = check(&text);
    assert_eq!(line, line_of(&text, "- id: 1"));
    assert!(
        msg.contains(
            "leg 1 (FR): `neutral_reach_mm` is missing; give it in the leg or in `template`"
        ),
        "{msg}"
    );
}

#[test]
fn wrong_types_are_reported_where_they_are() {
    let text = shipped_robot_with("length_mm: 260", "length_mm: long");
    let (line, msg) = check(&text);
    assert_eq!(line, line_of(&text, "length_mm: long"));
    assert!(msg.contains("invalid floating point"), "{msg}");

    let text = shipped_robot_with("default_knee: up", "default_knee: sideways");
    let (line, msg) = check(&text);
    assert_eq!(line, line_of(&text, "sideways"));
    assert!(msg.contains("unknown variant `sideways`"), "{msg}");
}

#[test]
fn non_finite_and_non_positive_numbers_are_rejected() {
    let text = shipped_robot_with("mass_kg: 2.2", "mass_kg: .nan");
    let (line, msg) = check(&text);
    assert_eq!(line, line_of(&text, "mass_kg: .nan"));
    assert!(
        msg.contains("body.mass_kg must be a finite number, got NaN"),
        "{msg}"
    );

    let text = shipped_robot_with("{a_mm: 80,", "{a_mm: -80,");
    let (line, msg) = check(&text);
    assert_eq!(line, line_of(&text, "a_mm: -80"));
    assert!(
        msg.contains("leg 1 (FR) femur (joint 2) a_mm (link length L2) must be positive, got -80"),
        "{msg}"
    );

    let text = shipped_robot_with("{a_mm: 125,", "{a_mm: .inf,");
    let (_, msg) = check(&text);
    assert!(
        msg.contains("tibia (joint 3) a_mm (link length L3) must be a finite number, got inf"),
        "{msg}"
    );
}

#[test]
fn inverted_limits_are_rejected() {
    let text = shipped_robot_with("- [-60, 60]", "- [60, -60]");
    let (line, msg) = check(&text);
    assert_eq!(line, line_of(&text, "[60, -60]"));
    assert!(
        msg.contains("coxa limits_deg are inverted or empty: min 60 must be below max -60"),
        "{msg}"
    );
}

#[test]
fn duplicate_leg_ids_and_servo_channels_are_rejected() {
    let text = shipped_robot_with("  - id: 3\n", "  - id: 2\n");
    let (line, msg) = check(&text);
    assert_eq!(line, line_of(&text, "name: BL") - 1);
    assert!(
        msg.contains("duplicate leg id 2: each of 1..4 must appear once"),
        "{msg}"
    );

    let text = shipped_robot_with("{channel: 6}", "{channel: 4}");
    let (line, msg) = check(&text);
    assert_eq!(line, line_of(&text, "[{channel: 4}, {channel: 7}"));
    assert!(
        msg.contains("servo channel 4 of L31 is already used by L22"),
        "{msg}"
    );
}

#[test]
fn a_missing_leg_and_a_bad_leg_id_are_rejected() {
    let text = shipped_robot_with(
        "  - id: 4\n    name: BR\n    servo: [{channel: 9}, {channel: 10, direction: -1}, {channel: 11, direction: -1}]\n",
        "",
    );
    let (_, msg) = check(&text);
    assert!(
        msg.contains("the robot needs exactly four legs with ids 1..4; missing leg 4 (BR)"),
        "{msg}"
    );

    let text = shipped_robot_with("  - id: 4\n", "  - id: 5\n");
    let (line, msg) = check(&text);
    assert_eq!(line, line_of(&text, "id: 5"));
    assert!(
        msg.contains("leg id must be 1 (FR), 2 (FL), 3 (BL) or 4 (BR), got 5"),
        "{msg}"
    );
}

#[test]
fn legs_outside_the_closed_form_family_are_rejected() {
    let text = shipped_robot_with("alpha_deg: 90,", "alpha_deg: 45,");
    let (_, msg) = check(&text);
    assert!(
        msg.contains("coxa (joint 1) alpha_deg must be 90 or -90"),
        "{msg}"
    );
}

#[test]
fn bad_servo_calibration_is_rejected() {
    let text = shipped_robot_with("{channel: 1, direction: -1}", "{channel: 1, direction: 2}");
    let (line, msg) = check(&text);
    assert_eq!(line, line_of(&text, "direction: 2"));
    assert!(
        msg.contains("leg 1 (FR) femur servo direction must be 1 or -1, got 2"),
        "{msg}"
    );
}

#[test]
fn malformed_yaml_and_empty_files_are_errors_not_panics() {
    for text in [
        "",
        "legs: [\n",
        "name: [1, 2\n",
        "- just\n- a list\n",
        "name: x\nname: y\n",
        "\t\u{0}\u{ff}",
    ] {
        let (_, msg) = check(text);
        assert!(msg.starts_with("spider-ik: error: "), "{msg}");
    }
}

#[test]
fn joint_limits_the_servo_cannot_reach_are_rejected() {
    let text = shipped_robot_with("{channel: 3}", "{channel: 3, min_us: 1400, max_us: 1600}");
    let (line, msg) = check(&text);
    assert_eq!(line, line_of(&text, "- [-60, 60]"));
    assert!(
        msg.contains("leg 2 (FL) coxa limits_deg [-60, 60] need pulses 900.0..2100.0 us, outside the servo range [1400, 1600] us"),
        "{msg}"
    );
}

#[test]
fn mount_yaw_outside_a_half_turn_is_rejected() {
    let text = shipped_robot_with(
        "  - id: 2\n    name: FL\n",
        "  - id: 2\n    name: FL\n    mount: {x_mm: 110, y_mm: 80, yaw_deg: 400}\n",
    );
    let (line, msg) = check(&text);
    assert_eq!(line, line_of(&text, "yaw_deg: 400"));
    assert!(
        msg.contains("leg 2 (FL) mount yaw_deg must lie within [-180, 180], got 400"),
        "{msg}"
    );
}

#[test]
fn duplicate_keys_are_reported_without_backend_jargon() {
    let text = shipped_robot_with("  mass_kg: 2.2\n", "  mass_kg: 2.2\n  mass_kg: 2.3\n");
    let (line, msg) = check(&text);
    assert_eq!(line, line_of(&text, "mass_kg: 2.3"));
    assert!(msg.ends_with("duplicate mapping key: mass_kg"), "{msg}");
}
