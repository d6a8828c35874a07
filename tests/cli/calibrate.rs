//! `spider-ik calibrate` and `spider-ik urdf`.

use crate::common::{root, spider_ik, stderr, stdout, write};

#[test]
fn calibrate_reports_and_writes_a_robot_file_that_loads() {
    let dir = tempfile::tempdir().unwrap();
    let fixed = dir.path().join("fixed.yaml");
    let out = spider_ik()
        .args([
            "calibrate",
            "--measurements",
            "docs/examples/calibration.csv",
            "--write",
        ])
        .arg(&fixed)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let text = stdout(&out);
    assert!(
        text.contains("leg 1 (FR): 12 measurements at 12 poses"),
        "{text}"
    );
    assert!(text.contains("L11 offset"), "{text}");
    assert!(text.contains("wrote the corrected robot"), "{text}");
    // The file loads as a robot, says what changed, and the example's
    // offsets (L11 +2.0 deg, see docs/calibration.md) are in the servo centre.
    let check = spider_ik()
        .arg("--robot")
        .arg(&fixed)
        .arg("check-robot")
        .output()
        .unwrap();
    assert_eq!(check.status.code(), Some(0), "{}", stderr(&check));
    let yaml = std::fs::read_to_string(&fixed).unwrap();
    assert!(yaml.starts_with("# Robot file corrected by spider-ik calibrate"));
    assert!(yaml.contains("#   L11: offset +1.99"), "{}", &yaml[..600]);
    // JSON report.
    let out = spider_ik()
        .args([
            "calibrate",
            "--measurements",
            "docs/examples/calibration.csv",
            "--format",
            "json",
        ])
        .output()
        .unwrap();
    let v: serde_json::Value = serde_json::from_str(&stdout(&out)).unwrap();
    assert_eq!(v["params"], "offsets");
    assert_eq!(v["legs"].as_array().unwrap().len(), 4);
    assert_eq!(v["legs"][0]["identifiable"], true);
}

#[test]
fn measurements_at_one_pose_exit_1_with_a_warning() {
    let dir = tempfile::tempdir().unwrap();
    let mut text = String::from("leg,q1,q2,q3,x,y,z\n");
    for _ in 0..6 {
        text.push_str("1,10,20,-30,200,-150,-90\n");
    }
    let f = write(dir.path(), "m.csv", &text);
    let out = spider_ik()
        .args(["calibrate", "--params", "offsets+links", "--measurements"])
        .arg(&f)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let report = stdout(&out);
    assert!(report.contains("WARNING: not identifiable"), "{report}");
    assert!(report.contains("+- ?"), "{report}");
}

#[test]
fn a_malformed_measurement_file_is_one_line_with_its_line() {
    let dir = tempfile::tempdir().unwrap();
    let f = write(
        dir.path(),
        "m.csv",
        "leg,q1,q2,q3,x,y,z\n1,0,0,0,1,2,3\n2,0,x,0,1,2,3\n",
    );
    let out = spider_ik()
        .args(["calibrate", "--measurements"])
        .arg(&f)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = stderr(&out);
    assert_eq!(err.lines().count(), 1);
    assert!(err.contains("m.csv:3: q2 'x' is not a number"), "{err}");
    let out = spider_ik()
        .args(["calibrate", "--measurements", "no/such.csv"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(stderr(&out).contains("cannot read measurements 'no/such.csv'"));
}

#[test]
fn urdf_goes_to_stdout_or_a_file() {
    let out = spider_ik().arg("urdf").output().unwrap();
    assert_eq!(out.status.code(), Some(0));
    let xml = stdout(&out);
    assert!(xml.starts_with("<?xml"));
    let doc = roxmltree::Document::parse(&xml).unwrap();
    let joints = doc
        .descendants()
        .filter(|n| n.has_tag_name("joint"))
        .count();
    assert_eq!(joints, 16);
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("spider.urdf");
    let out = spider_ik()
        .args(["urdf", "--output"])
        .arg(&path)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0));
    assert!(stdout(&out).starts_with("wrote "));
    assert_eq!(std::fs::read_to_string(&path).unwrap(), xml);
    let _ = root();
}
