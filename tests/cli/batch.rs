//! `spider-ik solve --input` and `spider-ik fk --input`: streaming batches.

use crate::common::{spider_ik, stderr, stdout, write};

const TARGETS: &str = "leg,x,y,z\n1,130,0,-110\nFL,150,20,-90\n3,400,0,0\n4,120,-10,-120\n";

#[test]
fn batch_csv_solves_every_row_and_marks_failures() {
    let dir = tempfile::tempdir().unwrap();
    let input = write(dir.path(), "targets.csv", TARGETS);
    let out = spider_ik()
        .args(["solve", "--input"])
        .arg(&input)
        .output()
        .unwrap();
    // One row is out of reach: exit status 1, every row still written.
    assert_eq!(out.status.code(), Some(1), "{}", stderr(&out));
    let text = stdout(&out);
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines[0], "leg,x,y,z,q1,q2,q3,status");
    assert_eq!(lines.len(), 5);
    assert!(
        lines[1].starts_with("1,130,0,-110,0.0,10.7693"),
        "{}",
        lines[1]
    );
    assert!(lines[1].ends_with(",ok"));
    assert!(
        lines[2].starts_with("2,150,20,-90,"),
        "input columns are echoed as given"
    );
    assert_eq!(lines[3], "3,400,0,0,,,,too_far");
    assert!(lines[4].ends_with(",ok"));
    let err = stderr(&out);
    assert!(
        err.contains("targets.csv:4: Leg3 (BL): target (400.000, 0.000, 0.000) mm"),
        "{err}"
    );
    assert!(err.contains("1 of 4 rows failed"), "{err}");
}

#[test]
fn batch_results_match_single_solves() {
    let dir = tempfile::tempdir().unwrap();
    let input = write(dir.path(), "t.csv", "leg,x,y,z\n2,140,-30,-100\n");
    let batch = spider_ik()
        .args(["solve", "--format", "json", "--input"])
        .arg(&input)
        .output()
        .unwrap();
    assert_eq!(batch.status.code(), Some(0));
    let single = spider_ik()
        .args([
            "solve", "--leg", "2", "--format", "json", "140", "-30", "-100",
        ])
        .output()
        .unwrap();
    let b: serde_json::Value = serde_json::from_str(stdout(&batch).trim()).unwrap();
    let s: serde_json::Value = serde_json::from_str(stdout(&single).trim()).unwrap();
    for q in ["q1", "q2", "q3"] {
        assert_eq!(b[q], s[q], "{q}");
    }
}

#[test]
fn batch_json_lines_have_the_same_fields() {
    let dir = tempfile::tempdir().unwrap();
    let input = write(dir.path(), "targets.csv", TARGETS);
    let out = spider_ik()
        .args(["solve", "--format", "json", "--input"])
        .arg(&input)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let rows: Vec<serde_json::Value> = stdout(&out)
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(rows.len(), 4);
    assert_eq!(rows[0]["leg"], 1);
    assert_eq!(rows[0]["status"], "ok");
    assert_eq!(rows[2]["status"], "too_far");
    // A malformed row still has every field (null where unknown).
    let bad = spider_ik()
        .args(["solve", "--format", "json", "--input", "-"])
        .write_stdin("leg,x,y,z\n1,abc,0,0\n")
        .output()
        .unwrap();
    let row: serde_json::Value = serde_json::from_str(stdout(&bad).trim()).unwrap();
    assert_eq!(row.as_object().unwrap().len(), 8, "{row}");
    assert!(row["x"].is_null() && row["q3"].is_null());
    assert_eq!(row["status"], "malformed");
    assert!(rows[2]["q1"].is_null());
    // Field order as in the CSV header.
    let first = stdout(&out).lines().next().unwrap().to_string();
    let order: Vec<usize> = [
        "\"leg\"",
        "\"x\"",
        "\"y\"",
        "\"z\"",
        "\"q1\"",
        "\"q2\"",
        "\"q3\"",
        "\"status\"",
    ]
    .iter()
    .map(|k| first.find(k).unwrap())
    .collect();
    assert!(order.windows(2).all(|w| w[0] < w[1]), "{first}");
}

#[test]
fn batch_reads_stdin_and_writes_radians_in_the_body_frame() {
    let out = spider_ik()
        .args(["solve", "--input", "-", "--frame", "body", "--units", "rad"])
        .write_stdin("leg,x,y,z\n1,201.92388155425118,-171.92388155425118,-110\n")
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let text = stdout(&out);
    let row: Vec<&str> = text.lines().nth(1).unwrap().split(',').collect();
    let q2: f64 = row[5].parse().unwrap();
    assert!((q2 - 10.769308f64.to_radians()).abs() < 1e-8, "{q2}");
}

#[test]
fn malformed_rows_are_reported_with_their_line() {
    let dir = tempfile::tempdir().unwrap();
    let input = write(
        dir.path(),
        "bad.csv",
        "leg,x,y,z\n1,130,0,-110\n9,1,2,3\n1,abc,0,0\n1,2,3\n1,NaN,0,0\n",
    );
    let out = spider_ik()
        .args(["solve", "--input"])
        .arg(&input)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let text = stdout(&out);
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines[2], "9,1,2,3,,,,malformed");
    assert_eq!(lines[3], "1,abc,0,0,,,,malformed");
    assert_eq!(lines[4], "1,2,3,,,,,malformed");
    assert_eq!(lines[5], "1,NaN,0,0,,,,non_finite");
    let err = stderr(&out);
    assert!(
        err.contains("bad.csv:3: leg '9' is not 1, 2, 3, 4, FR, FL, BL or BR"),
        "{err}"
    );
    assert!(err.contains("bad.csv:4: x 'abc' is not a number"), "{err}");
    assert!(
        err.contains("bad.csv:5: expected 4 fields, found 3"),
        "{err}"
    );
    assert!(
        err.contains("bad.csv:6: Leg1 (FR): target x = NaN is not a finite number"),
        "{err}"
    );
    assert!(err.contains("4 of 5 rows failed"), "{err}");
}

#[test]
fn strict_mode_stops_at_the_first_failure_and_writes_no_output_file() {
    let dir = tempfile::tempdir().unwrap();
    let input = write(dir.path(), "targets.csv", TARGETS);
    let output = dir.path().join("angles.csv");
    std::fs::write(&output, "old contents\n").unwrap();
    let out = spider_ik()
        .args(["solve", "--strict", "--input"])
        .arg(&input)
        .arg("--output")
        .arg(&output)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let err = stderr(&out);
    assert!(
        err.contains(
            "targets.csv:4: Leg3 (BL): target (400.000, 0.000, 0.000) mm (leg frame) unreachable"
        ),
        "{err}"
    );
    assert_eq!(err.lines().count(), 1, "{err}");
    // The old file is untouched and no temporary file is left behind.
    assert_eq!(std::fs::read_to_string(&output).unwrap(), "old contents\n");
    let names: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(names.len(), 2, "{names:?}");

    let malformed = write(dir.path(), "m.csv", "leg,x,y,z\n1,x,0,0\n");
    let out = spider_ik()
        .args(["solve", "--strict", "--input"])
        .arg(&malformed)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(stderr(&out).contains("m.csv:2: x 'x' is not a number"));
}

#[test]
fn output_file_is_written_when_complete() {
    let dir = tempfile::tempdir().unwrap();
    let input = write(dir.path(), "t.csv", "leg,x,y,z\n1,130,0,-110\n");
    let output = dir.path().join("a.csv");
    let out = spider_ik()
        .args(["solve", "--input"])
        .arg(&input)
        .arg("--output")
        .arg(&output)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    assert!(stdout(&out).is_empty());
    let text = std::fs::read_to_string(&output).unwrap();
    assert!(text.starts_with("leg,x,y,z,q1,q2,q3,status\n1,130,0,-110,"));
}

#[test]
fn a_wrong_header_or_missing_input_is_a_usage_error() {
    let dir = tempfile::tempdir().unwrap();
    let input = write(dir.path(), "h.csv", "leg,x,y\n1,2,3\n");
    let out = spider_ik()
        .args(["solve", "--input"])
        .arg(&input)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(
        stderr(&out).contains("h.csv: line 1: header must be 'leg,x,y,z', found 'leg,x,y'"),
        "{}",
        stderr(&out)
    );

    let out = spider_ik()
        .args(["solve", "--input", "/nonexistent/t.csv"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(stderr(&out).contains("cannot open input '/nonexistent/t.csv'"));

    let out = spider_ik()
        .args(["solve", "--input", "-", "--format", "text"])
        .write_stdin("leg,x,y,z\n")
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
}

#[test]
fn fk_batch_gives_leg_and_body_positions() {
    let dir = tempfile::tempdir().unwrap();
    let input = write(
        dir.path(),
        "q.csv",
        "leg,q1,q2,q3\n1,0,10.769308,-12.415527\n2,70,0,0\n",
    );
    let out = spider_ik()
        .args(["fk", "--input"])
        .arg(&input)
        .output()
        .unwrap();
    assert_eq!(
        out.status.code(),
        Some(1),
        "the second row is outside the coxa limits"
    );
    let text = stdout(&out);
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines[0], "leg,q1,q2,q3,x,y,z,x_body,y_body,z_body,status");
    let row: Vec<f64> = lines[1]
        .split(',')
        .take(10)
        .map(|v| v.parse().unwrap())
        .collect();
    assert!(
        (row[4] - 130.0).abs() < 1e-4 && (row[6] + 110.0).abs() < 1e-4,
        "{row:?}"
    );
    assert!((row[7] - 201.923882).abs() < 1e-4, "{row:?}");
    assert!(lines[2].ends_with(",limit_L21"), "{}", lines[2]);
    assert!(stderr(&out).contains("q.csv:3: Leg2 (FL): q1 = 70 deg is outside the joint limits"));
}

#[test]
fn ik_then_fk_round_trips_through_files() {
    let dir = tempfile::tempdir().unwrap();
    let mut targets = String::from("leg,x,y,z\n");
    for i in 0..200 {
        let t = f64::from(i) / 200.0;
        targets.push_str(&format!(
            "{},{},{},{}\n",
            i % 4 + 1,
            110.0 + 60.0 * t,
            -40.0 + 80.0 * t,
            -130.0 + 50.0 * t
        ));
    }
    let input = write(dir.path(), "t.csv", &targets);
    let angles = dir.path().join("q.csv");
    let out = spider_ik()
        .args(["solve", "--input"])
        .arg(&input)
        .arg("--output")
        .arg(&angles)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    // Keep leg,q1,q2,q3 and feed FK.
    let q_text: String = std::iter::once("leg,q1,q2,q3".to_string())
        .chain(
            std::fs::read_to_string(&angles)
                .unwrap()
                .lines()
                .skip(1)
                .map(|l| {
                    let f: Vec<&str> = l.split(',').collect();
                    format!("{},{},{},{}", f[0], f[4], f[5], f[6])
                }),
        )
        .collect::<Vec<_>>()
        .join("\n");
    let q_in = write(dir.path(), "qin.csv", &q_text);
    let fk = spider_ik()
        .args(["fk", "--input"])
        .arg(&q_in)
        .output()
        .unwrap();
    assert_eq!(fk.status.code(), Some(0), "{}", stderr(&fk));
    for (want, got) in targets.lines().skip(1).zip(stdout(&fk).lines().skip(1)) {
        let w: Vec<f64> = want
            .split(',')
            .skip(1)
            .map(|v| v.parse().unwrap())
            .collect();
        let g: Vec<f64> = got
            .split(',')
            .skip(4)
            .take(3)
            .map(|v| v.parse().unwrap())
            .collect();
        for k in 0..3 {
            assert!((w[k] - g[k]).abs() < 1e-9, "{want} vs {got}");
        }
    }
}

/// A full disk under stdout is named as stdout (not as the input), with the
/// status of an output that cannot be written.
#[cfg(target_os = "linux")]
#[test]
fn a_full_stdout_is_an_output_error_naming_stdout() {
    let dir = tempfile::tempdir().unwrap();
    let rows: String = (0..20_000).map(|_| "1,130,0,-110\n").collect();
    let input = write(dir.path(), "targets.csv", &format!("leg,x,y,z\n{rows}"));
    let full = std::fs::OpenOptions::new()
        .write(true)
        .open("/dev/full")
        .unwrap();
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_spider-ik"))
        .current_dir(crate::common::root())
        .args(["solve", "--input"])
        .arg(&input)
        .stdout(full)
        .stderr(std::process::Stdio::piped())
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(3), "{}", stderr(&out));
    let err = stderr(&out);
    assert!(
        err.contains("cannot write stdout: No space left on device"),
        "{err}"
    );
    assert!(!err.contains("targets.csv"), "{err}");
    assert_eq!(err.lines().count(), 1, "{err}");
}

/// SIGINT or SIGTERM in the middle of a large batch into a file: the
/// command exits with 128 + the signal and leaves neither the output nor
/// its temporary file.
#[cfg(target_os = "linux")]
#[test]
fn an_interrupted_batch_leaves_no_temporary_file() {
    let dir = tempfile::tempdir().unwrap();
    let rows: String = (0..400_000).map(|_| "1,130,0,-110\n").collect();
    let input = write(dir.path(), "big.csv", &format!("leg,x,y,z\n{rows}"));
    let mut interrupted = 0;
    for (signal, status) in [("INT", 130), ("TERM", 143)] {
        let out = dir.path().join(format!("angles-{signal}.csv"));
        let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_spider-ik"))
            .current_dir(crate::common::root())
            .args(["solve", "--input"])
            .arg(&input)
            .arg("--output")
            .arg(&out)
            .spawn()
            .unwrap();
        // Wait until the temporary output exists: the batch is running.
        let started = std::time::Instant::now();
        while std::fs::read_dir(dir.path())
            .unwrap()
            .flatten()
            .all(|e| !e.file_name().to_string_lossy().starts_with(".spider-kit-"))
        {
            assert!(started.elapsed().as_secs() < 20, "the batch never started");
            std::thread::sleep(std::time::Duration::from_millis(5));
        }
        let killed = std::process::Command::new("kill")
            .arg(format!("-{signal}"))
            .arg(child.id().to_string())
            .status()
            .unwrap();
        assert!(killed.success());
        let code = child.wait().unwrap().code();
        if code == Some(0) {
            // Finished before the signal landed: the output is complete.
            assert!(out.exists());
            continue;
        }
        assert_eq!(code, Some(status), "SIG{signal}");
        interrupted += 1;
        assert!(!out.exists());
        let left: Vec<_> = std::fs::read_dir(dir.path())
            .unwrap()
            .flatten()
            .map(|e| e.file_name().to_string_lossy().into_owned())
            .filter(|n| n.starts_with(".spider-kit-"))
            .collect();
        assert!(left.is_empty(), "SIG{signal}: {left:?}");
    }
    // 400 000 rows take far longer than a signal to land.
    assert!(interrupted > 0, "every batch finished before its signal");
}
