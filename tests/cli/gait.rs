//! `spider-gait`: generate, check, reach.

use crate::common::{root, spider_gait, stderr, stdout, write};

#[test]
fn check_passes_every_shipped_gait() {
    let out = spider_gait().arg("check").output().unwrap();
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}{}",
        stdout(&out),
        stderr(&out)
    );
    let text = stdout(&out);
    for name in [
        "backward",
        "forward",
        "left",
        "right",
        "turn-left",
        "turn-right",
    ] {
        assert!(
            text.contains(&format!("gaits/{name}.yaml: gait '{name}': stride ")),
            "{text}"
        );
    }
    assert_eq!(text.matches("  PASS").count(), 6, "{text}");
    assert!(
        text.contains("gaits/turn-left.yaml: gait 'turn-left': stride 0.0 mm, cycle 5500 ms, speed 0.0 mm/s, turn 30.0 deg/cycle left (5.5 deg/s), 275 frames"),
        "{text}"
    );
    assert!(text.contains("min stability margin "));
    assert!(text.contains("speed "));
    assert_eq!(
        text.matches("  servo sag (static estimate): swing clearance at least ")
            .count(),
        6,
        "{text}"
    );
}

/// A low lift: the sag check fails the forward gait with a line per swing
/// naming frame, leg and clearance; `sag_compensation: true` passes.
#[test]
fn check_fails_a_sagging_swing_and_passes_it_compensated() {
    let dir = tempfile::tempdir().unwrap();
    let gait = std::fs::read_to_string("gaits/forward.yaml").unwrap();
    assert_eq!(gait.matches("lift_height_mm: 24\n").count(), 1);
    assert_eq!(gait.matches("sag_compensation: true\n").count(), 1);
    let low = gait.replace("lift_height_mm: 24\n", "lift_height_mm: 12\n");
    let plain = dir.path().join("lifted.yaml");
    // A 12 mm lift, half the shipped one, without compensation: the
    // shipped servos' sag (about 7 mm at the swing foot) leaves less than
    // the required 10 mm.
    std::fs::write(
        &plain,
        low.replace("sag_compensation: true\n", "sag_compensation: false\n"),
    )
    .unwrap();
    let out = spider_gait().arg("check").arg(&plain).output().unwrap();
    assert_eq!(out.status.code(), Some(1), "{}", stdout(&out));
    let text = stdout(&out);
    assert!(
        text.contains("FAIL sag frame ")
            && text.contains(
                "with every servo sagging under its load the swing foot clears the floor by "
            )
            && text.contains("(planned 12.0 mm), below the gait's min_swing_clearance_mm 10.0"),
        "{text}"
    );
    let compensated = dir.path().join("compensated.yaml");
    std::fs::write(&compensated, &low).unwrap();
    let out = spider_gait()
        .arg("check")
        .arg(&compensated)
        .output()
        .unwrap();
    let text = stdout(&out);
    assert_eq!(out.status.code(), Some(0), "{text}");
    assert!(
        text.contains("servo sag (static estimate): swing clearance at least 12.0 mm (planned 12.0, required 10.0)"),
        "{text}"
    );
}

#[test]
fn check_without_sway_shows_the_papers_sequence_failing_with_numbers() {
    let out = spider_gait()
        .args(["check", "forward", "--no-sway"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let text = stdout(&out);
    assert!(text.contains("FAIL margin frame "), "{text}");
    assert!(text.contains("is below the required 15.0 mm"), "{text}");
    assert!(text.contains("FAILED: "), "{text}");
}

#[test]
fn generate_prints_a_table_csv_and_json() {
    let table = spider_gait()
        .args(["generate", "forward"])
        .output()
        .unwrap();
    assert_eq!(table.status.code(), Some(0), "{}", stderr(&table));
    let text = stdout(&table);
    let header = text.lines().nth(1).unwrap();
    assert!(
        header.contains("frame") && header.contains("L11") && header.contains("L43"),
        "{header}"
    );

    let csv = spider_gait()
        .args(["generate", "forward", "--format", "csv"])
        .output()
        .unwrap();
    let text = stdout(&csv);
    let mut lines = text.lines();
    assert_eq!(
        lines.next(),
        Some("frame,time_ms,phase,leg,L11,L12,L13,L21,L22,L23,L31,L32,L33,L41,L42,L43")
    );
    let first: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(first.len(), 16);
    assert_eq!(first[0], "0");
    // One CSV writer: `generate --format csv` is the exported CSV in
    // hundredths of a degree, byte for byte (time with three decimals, leg
    // 0 when no leg swings).
    assert_eq!(first[1], "0.000");
    assert_eq!(first[3], "0");
    let dir = tempfile::tempdir().unwrap();
    let export = spider_gait()
        .args(["export", "--gaits", "gaits/forward.yaml", "--units", "deg"])
        .args(["--format", "csv", "--no-plots", "--no-transitions", "--out"])
        .arg(dir.path())
        .output()
        .unwrap();
    assert_eq!(export.status.code(), Some(0), "{}", stderr(&export));
    assert_eq!(
        csv.stdout,
        std::fs::read(dir.path().join("forward.csv")).unwrap()
    );

    let json = spider_gait()
        .args(["generate", "gaits/left.yaml", "--format", "json"])
        .output()
        .unwrap();
    assert_eq!(json.status.code(), Some(0));
    let v: serde_json::Value = serde_json::from_str(&stdout(&json)).unwrap();
    assert_eq!(v["gait"], "left");
    assert_eq!(v["robot"], "spider-sbrio");
    assert_eq!(v["units"]["angle"], "deg");
    assert_eq!(v["swing_order"], serde_json::json!([2, 4, 1, 3]));
    let frames = v["frames"].as_array().unwrap();
    assert_eq!(frames.len(), v["frame_count"].as_u64().unwrap() as usize);
    let f = &frames[0];
    for key in [
        "index",
        "time_ms",
        "phase",
        "swing_leg",
        "stance",
        "body_world_mm",
        "feet_body_mm",
        "feet_world_mm",
        "joints_deg",
        "stability_margin_mm",
    ] {
        assert!(f.get(key).is_some(), "frame field {key}");
    }
    assert_eq!(f["joints_deg"].as_array().unwrap().len(), 4);
    assert_eq!(v["reach"].as_array().unwrap().len(), 4);
    assert!(v["reach"][0]["segment"].is_array() && v["reach"][0]["used"].is_array());
    // The JSON reads back into the documented type.
    let doc: spider_kit::table::TableDocument = serde_json::from_str(&stdout(&json)).unwrap();
    assert_eq!(doc.frames.len(), frames.len());
}

#[test]
fn generate_is_deterministic() {
    let a = spider_gait()
        .args(["generate", "right", "--format", "json"])
        .output()
        .unwrap();
    let b = spider_gait()
        .args(["generate", "right", "--format", "json"])
        .output()
        .unwrap();
    assert_eq!(a.stdout, b.stdout);
}

#[test]
fn reach_prints_each_legs_segment_and_part() {
    let out = spider_gait().args(["reach", "forward"]).output().unwrap();
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let text = stdout(&out);
    assert_eq!(text.lines().count(), 5, "{text}");
    assert!(text.contains("Leg1 (FR): segment (89.1, -158.1) -> (287.2, -158.1) (198.1 mm); uses the leading 75% of what lies 30.0 mm inside its ends"), "{text}");
    assert!(text.contains("Leg3 (BL): segment (-287.2, 158.1) -> (-89.1, 158.1) (198.1 mm); uses the trailing 75% of what lies 30.0 mm inside its ends"), "{text}");
}

#[test]
fn unknown_gaits_and_bad_gait_files_are_usage_errors() {
    let out = spider_gait()
        .args(["generate", "sideways"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(
        stderr(&out).contains("gait 'sideways' is neither a file nor the name of one in gaits/")
    );

    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(crate::common::root().join("gaits/forward.yaml"))
        .unwrap()
        .replace("lift_height_mm: 24", "lift_height_mm: 24\nlift_speed: 3");
    let path = write(dir.path(), "g.yaml", &text);
    let out = spider_gait().arg("check").arg(&path).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = stderr(&out);
    assert!(
        err.contains(&format!("{}:", path.display())) && err.contains("unknown field `lift_speed`"),
        "{err}"
    );
    assert_eq!(err.lines().count(), 1);

    let text = std::fs::read_to_string(crate::common::root().join("gaits/forward.yaml"))
        .unwrap()
        .replace("stance_height_mm: -150", "stance_height_mm: -400");
    let path = write(dir.path(), "deep.yaml", &text);
    let out = spider_gait().arg("check").arg(&path).output().unwrap();
    assert_eq!(out.status.code(), Some(1));
    assert!(
        stderr(&out).contains("is not reachable"),
        "{}",
        stderr(&out)
    );
}

#[test]
fn plot_draws_the_charts_of_a_gait() {
    let dir = tempfile::tempdir().unwrap();
    let out = spider_gait()
        .args([
            "plot",
            "left",
            "--format",
            "svg",
            "--size",
            "640x400",
            "--no-animation",
            "--out",
        ])
        .arg(dir.path())
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    assert!(stdout(&out).contains("left: 8 files"), "{}", stdout(&out));
    assert!(dir.path().join("left-leg2.svg").is_file());
    assert!(!dir.path().join("left.gif").exists());

    let bad = spider_gait()
        .args(["plot", "--size", "10x10"])
        .output()
        .unwrap();
    assert_eq!(bad.status.code(), Some(2));
    assert!(
        stderr(&bad).contains("size '10x10' must be WIDTHxHEIGHT in pixels, each 200 to 8000"),
        "{}",
        stderr(&bad)
    );
    assert_eq!(stderr(&bad).lines().count(), 1);
}

/// A gait with a foot out of reach has no angles to write as CSV: the error
/// names the frame and the leg (the text table shows `n/a` instead).
#[test]
fn generate_csv_of_a_gait_with_a_foot_out_of_reach_names_frame_and_leg() {
    let dir = tempfile::tempdir().unwrap();
    let forward =
        std::fs::read_to_string(crate::common::root().join("gaits/forward.yaml")).unwrap();
    assert_eq!(forward.matches("lift_height_mm: 24").count(), 1);
    let high = write(
        dir.path(),
        "high.yaml",
        &forward.replace("lift_height_mm: 24", "lift_height_mm: 300"),
    );
    let csv = spider_gait()
        .args(["generate", "--format", "csv"])
        .arg(&high)
        .output()
        .unwrap();
    assert_eq!(csv.status.code(), Some(1), "{}", stderr(&csv));
    assert!(csv.stdout.is_empty());
    let err = stderr(&csv);
    assert!(
        err.contains("gait 'forward' frame ")
            && err.contains("has no joint angles (foot out of reach)"),
        "{err}"
    );
    let table = spider_gait().arg("generate").arg(&high).output().unwrap();
    assert_eq!(table.status.code(), Some(0), "{}", stderr(&table));
    assert!(stdout(&table).contains("n/a"));
}

/// The first shipped forward gait (-110 mm stance, uniform timing): the
/// base of the tune tests, around which the grid holds failing and
/// passing candidates.
const PAPER_STANCE: &str = "docs/examples/forward-paper-stance.yaml";

/// `spider-gait tune GAIT --fix FIXED EXTRA... --out TARGET`.
fn tune(
    gait: impl AsRef<std::ffi::OsStr>,
    fixed: &str,
    extra: &[&str],
    target: &std::path::Path,
) -> std::process::Output {
    spider_gait()
        .arg("tune")
        .arg(gait)
        .args(["--fix", fixed])
        .args(extra)
        .arg("--out")
        .arg(target)
        .output()
        .unwrap()
}

/// `spider-gait tune` on a narrowed grid (`--fix`, so that it runs in
/// seconds in a debug build): the table on stdout, the chosen gait file
/// written, commented with how it was found, and passing `check`; the same
/// bytes on a second run and on one thread.
#[test]
fn tune_writes_the_fastest_passing_gait_file_deterministically() {
    let dir = tempfile::tempdir().unwrap();
    let fixed = "reach_fraction,reach_clearance_mm,neutral,sway";
    let run = |file: &str, threads: &str| {
        let target = dir.path().join(file);
        let out = tune(PAPER_STANCE, fixed, &["--threads", threads], &target);
        assert_eq!(
            out.status.code(),
            Some(0),
            "{}{}",
            stdout(&out),
            stderr(&out)
        );
        (stdout(&out), std::fs::read_to_string(&target).unwrap())
    };
    let (text, file) = run("a/b/forward-tuned.yaml", "2");
    assert!(
        text.starts_with("docs/examples/forward-paper-stance.yaml: 30 candidates evaluated ("),
        "{text}"
    );
    for row in [
        "speed mm/s",
        "ZMP margin mm",
        "servo load",
        "stance_height_mm",
        "checks",
    ] {
        assert!(text.contains(&format!("  {row} ")), "{row}: {text}");
    }
    assert!(text.contains("as given"), "{text}");
    assert!(
        text.contains("\n  candidates failing each check: plan 18, load 9\n"),
        "{text}"
    );
    assert!(text.contains("(candidate #7, the fastest)"), "{text}");
    assert!(
        file.starts_with(
            "# Found by `spider-gait tune docs/examples/forward-paper-stance.yaml` for robot 'spider-sbrio'"
        ),
        "{file}"
    );
    assert!(file.contains("# candidate #7 of 30,"), "{file}");
    assert!(file.contains("\nstance_height_mm: -150\n"), "{file}");
    assert!(
        file.contains("\ntiming: {frame_period_ms: 20, limit_fraction: 0.6}\n"),
        "{file}"
    );
    let (text2, file2) = run("again.yaml", "1");
    let table = |t: &str| {
        t.lines()
            .filter(|l| !l.starts_with("wrote "))
            .collect::<Vec<_>>()
            .join("\n")
    };
    assert_eq!(table(&text2), table(&text));
    assert_eq!(file2, file);
    // The written file is a gait file like any other, and it passes.
    let written = dir.path().join("a/b/forward-tuned.yaml");
    let out = spider_gait().arg("check").arg(&written).output().unwrap();
    assert_eq!(out.status.code(), Some(0), "{}", stdout(&out));
    assert!(stdout(&out).contains("speed 20.7 mm/s"), "{}", stdout(&out));
}

/// When nothing passes, `tune` says so in one line, exits 1 and writes
/// nothing; an output that cannot be written is exit 3; a bad `--fix` is
/// a usage error.
#[test]
fn tune_without_a_passing_candidate_or_a_writable_output_fails_cleanly() {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(root().join("gaits/forward.yaml"))
        .unwrap()
        .replace("min_stability_margin_mm: 15", "min_stability_margin_mm: 90");
    let gait = write(dir.path(), "wide.yaml", &text);
    let target = dir.path().join("wide-tuned.yaml");
    let out = tune(
        &gait,
        "reach_fraction,reach_clearance_mm,neutral,push,lift_height_mm",
        &[],
        &target,
    );
    assert_eq!(out.status.code(), Some(1), "{}", stderr(&out));
    let err = stderr(&out);
    let errors: Vec<&str> = err.lines().filter(|l| l.contains("error:")).collect();
    assert_eq!(errors.len(), 1, "{err}");
    assert!(
        errors[0]
            .contains("wide.yaml: none of the 10 candidates passes every check; no file written"),
        "{err}"
    );
    assert!(!target.exists());

    let blocker = write(dir.path(), "file", "");
    let out = tune(
        "forward",
        "reach_fraction,reach_clearance_mm,neutral,sway,push,lift_height_mm",
        &[],
        &blocker.join("x.yaml"),
    );
    assert_eq!(out.status.code(), Some(3), "{}", stderr(&out));
    assert!(stderr(&out).contains("cannot write"), "{}", stderr(&out));

    let out = spider_gait()
        .args(["tune", "forward", "--fix", "stride"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
}

/// `tune --physics 1` plays the best candidate on the simulated robot and
/// refuses it when it does not walk: around forward with only the stance
/// height free, the best (−150 mm, the file's 40 mm lift) passes every
/// check but tilts past 5° and drags its swing feet (docs/gaits.md, "They
/// do not walk yet").
#[test]
fn tune_with_physics_refuses_a_candidate_that_does_not_walk() {
    let dir = tempfile::tempdir().unwrap();
    let target = dir.path().join("t.yaml");
    let out = tune(
        PAPER_STANCE,
        "reach_fraction,reach_clearance_mm,lift_height_mm,neutral,push,sway",
        &["--physics", "1"],
        &target,
    );
    assert_eq!(
        out.status.code(),
        Some(1),
        "{}{}",
        stdout(&out),
        stderr(&out)
    );
    let text = stdout(&out);
    assert!(text.contains("\n  physics "), "{text}");
    assert!(text.contains(" misses "), "{text}");
    assert!(
        stderr(&out).contains("none of the 1 best candidates walks in physics; no file written"),
        "{}",
        stderr(&out)
    );
    assert!(!target.exists());
}
