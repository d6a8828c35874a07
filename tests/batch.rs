//! The streaming batch as a library: order, failure accounting and strict
//! mode across many chunks and both solver threads, against one-target
//! answers. CLI behaviour of `--input` is in tests/cli/batch.rs.

use std::path::Path;

use spider_kit::kinematics::batch::{
    BatchError, BatchFormat, BatchOptions, BatchSummary, CHUNK_ROWS, FootFrame, fk_stream,
    fk_target, solve_stream, solve_target,
};
use spider_kit::kinematics::{IkError, MAX_TARGET_MM};
use spider_kit::robot::{self, Knee, LegId, Robot};
use spider_kit::units::AngleUnit;

fn shipped() -> Robot {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("robots/spider.yaml");
    robot::load(&path).unwrap_or_else(|e| panic!("{e}"))
}

/// Rows over five chunks and a part (so both solvers get several chunks):
/// mostly reachable targets, with a failed row (too far, or malformed) at
/// every 997th row from row 2.5 chunks on, so that the first failure lies
/// in the third chunk, which the second solver does not solve first.
fn input(rows: usize) -> (Vec<u8>, Vec<usize>) {
    let mut csv = b"leg,x,y,z\n".to_vec();
    let first_bad = CHUNK_ROWS * 5 / 2;
    let mut bad = Vec::new();
    for i in 0..rows {
        let leg = i % 4 + 1;
        // Small moves about a reachable point of every shipped leg.
        let x = 150.0 + (i % 41) as f64 * 0.5;
        let y = -20.0 + (i % 37) as f64;
        let z = -100.0 + (i % 13) as f64;
        let line = if i >= first_bad && (i - first_bad) % 997 == 0 {
            bad.push(i);
            if bad.len() % 2 == 0 {
                format!("{leg},x{i},0,0\n")
            } else {
                format!("{leg},{},0,0\n", 1000.0 + i as f64)
            }
        } else {
            format!("{leg},{x},{y},{z}\n")
        };
        csv.extend_from_slice(line.as_bytes());
    }
    (csv, bad)
}

fn run(
    robot: &Robot,
    csv: &[u8],
    opts: &BatchOptions,
) -> (Result<BatchSummary, BatchError>, String) {
    let mut out = Vec::new();
    let result = solve_stream(robot, csv, &mut out, opts, &mut |_| {});
    (result, String::from_utf8(out).expect("UTF-8 output"))
}

#[test]
fn rows_come_out_in_input_order_with_the_single_target_answers() {
    let robot = shipped();
    let rows = CHUNK_ROWS * 5 + 123;
    let (csv, bad) = input(rows);
    let (summary, out) = run(&robot, &csv, &BatchOptions::default());
    let summary = summary.expect("the batch runs");
    assert_eq!(summary.rows, rows as u64);
    assert_eq!(summary.failed, bad.len() as u64);
    let lines: Vec<&str> = out.lines().collect();
    assert_eq!(lines.len(), rows + 1);
    let text = String::from_utf8(csv).expect("UTF-8 input");
    let knee = robot.default_knee;
    for (i, (given, got)) in text.lines().skip(1).zip(&lines[1..]).enumerate() {
        let f: Vec<&str> = given.split(',').collect();
        let g: Vec<&str> = got.split(',').collect();
        assert_eq!(&g[..4], &f[..], "row {i}: input echoed in order");
        if bad.contains(&i) {
            assert_ne!(g[7], "ok", "row {i}");
            continue;
        }
        let p = [1, 2, 3].map(|k| f[k].parse::<f64>().expect("a number"));
        let leg: LegId = f[0].parse().expect("a leg");
        let sol = solve_target(&robot, leg, p, FootFrame::Leg, knee).expect("reachable");
        let q: Vec<f64> = g[4..7]
            .iter()
            .map(|v| v.parse().expect("an angle"))
            .collect();
        let want = sol.q_rad.map(f64::to_degrees);
        assert_eq!(q, want, "row {i}: the batch answer is the single answer");
        assert_eq!(g[7], "ok");
    }
}

#[test]
fn the_first_failures_are_the_first_in_the_input() {
    let robot = shipped();
    let (csv, bad) = input(CHUNK_ROWS * 8);
    assert!(bad.len() > BatchSummary::KEPT_FAILURES);
    let (summary, _) = run(&robot, &csv, &BatchOptions::default());
    let summary = summary.expect("the batch runs");
    let lines: Vec<u64> = summary.first_failures.iter().map(|f| f.line).collect();
    // Line 1 is the header: row i is on line i + 2.
    let want: Vec<u64> = bad[..BatchSummary::KEPT_FAILURES]
        .iter()
        .map(|&i| i as u64 + 2)
        .collect();
    assert_eq!(lines, want);
    assert_eq!(summary.first_failures[0].status, "too_far");
    assert_eq!(summary.first_failures[1].status, "malformed");
    assert!(
        summary.first_failures[1].message.contains("'x"),
        "{:?}",
        summary.first_failures[1]
    );
}

#[test]
fn strict_mode_stops_at_the_first_failure_in_input_order() {
    let robot = shipped();
    let (csv, bad) = input(CHUNK_ROWS * 6);
    let opts = BatchOptions {
        strict: true,
        ..BatchOptions::default()
    };
    let (result, out) = run(&robot, &csv, &opts);
    match result {
        Err(BatchError::Row(f)) => {
            assert_eq!(f.line, bad[0] as u64 + 2);
            assert_eq!(f.status, "too_far");
        }
        other => panic!("expected the first failed row, got {other:?}"),
    }
    // Nothing after the failed row's chunk was written.
    let written = out.lines().count().saturating_sub(1);
    assert!(written <= bad[0], "{written} rows written");
}

#[test]
fn fk_batch_keeps_order_over_many_chunks() {
    let robot = shipped();
    let rows = CHUNK_ROWS * 3 + 7;
    let mut csv = b"leg,q1,q2,q3\n".to_vec();
    for i in 0..rows {
        let q = [(i % 50) as f64 - 25.0, (i % 31) as f64, -((i % 29) as f64)];
        csv.extend_from_slice(format!("{},{},{},{}\n", i % 4 + 1, q[0], q[1], q[2]).as_bytes());
    }
    let mut out = Vec::new();
    let summary = fk_stream(
        &robot,
        &csv[..],
        &mut out,
        &BatchOptions::default(),
        &mut |_| {},
    )
    .expect("the batch runs");
    assert_eq!((summary.rows, summary.failed), (rows as u64, 0));
    let text = String::from_utf8(out).expect("UTF-8");
    for (i, line) in text.lines().skip(1).enumerate() {
        let f: Vec<&str> = line.split(',').collect();
        let q1: f64 = f[1].parse().expect("q1");
        assert_eq!(q1, (i % 50) as f64 - 25.0, "row {i} in order");
        assert_eq!(f[0], (i % 4 + 1).to_string());
    }
}

/// The batch run over `csv` as text, with `opts`; FK when `fk`.
fn run_text(
    robot: &Robot,
    csv: &str,
    opts: &BatchOptions,
    fk: bool,
) -> (Result<BatchSummary, BatchError>, String) {
    if !fk {
        return run(robot, csv.as_bytes(), opts);
    }
    let mut out = Vec::new();
    let result = fk_stream(robot, csv.as_bytes(), &mut out, opts, &mut |_| {});
    (result, String::from_utf8(out).expect("UTF-8 output"))
}

/// The angles of a CSV output row (fields `range`) as numbers.
fn numbers(line: &str, range: std::ops::Range<usize>) -> Vec<f64> {
    let f: Vec<&str> = line.split(',').collect();
    f[range]
        .iter()
        .map(|v| v.parse().unwrap_or_else(|_| panic!("{v:?} in {line:?}")))
        .collect()
}

#[test]
fn csv_rows_echo_trimmed_fields_and_quote_what_needs_quoting() {
    let robot = shipped();
    let input = "leg,x,y,z\n \
                 1 , 150 ,0 , -100 \n\
                 FL,150,0,-100\n\
                 1,2,3\n\
                 1,2,3,4,5\n\
                 \"1,\",0,0,0\n\
                 \"a\"\"b\",0,0,0\n\
                 1,\"2,5\",0,0\n\
                 1, ,0,0\n\
                 \"x\ny\",0,0,0\n";
    let (summary, out) = run_text(&robot, input, &BatchOptions::default(), false);
    let summary = summary.expect("the batch runs");
    assert_eq!((summary.rows, summary.failed), (9, 7));
    let lines: Vec<&str> = out.split_inclusive('\n').collect();
    assert_eq!(lines[0], "leg,x,y,z,q1,q2,q3,status\n");
    let knee = robot.default_knee;
    for (line, leg, echo) in [
        (lines[1], LegId::FrontRight, "1,150,0,-100,"),
        (lines[2], LegId::FrontLeft, "2,150,0,-100,"),
    ] {
        assert!(
            line.starts_with(echo) && line.ends_with(",ok\n"),
            "{line:?}"
        );
        let want = solve_target(&robot, leg, [150.0, 0.0, -100.0], FootFrame::Leg, knee)
            .expect("reachable")
            .q_rad
            .map(f64::to_degrees);
        assert_eq!(numbers(line.trim_end(), 4..7), want, "{line:?}");
    }
    assert_eq!(
        lines[3..].concat(),
        [
            "1,2,3,,,,,malformed\n",
            "1,2,3,4,,,,malformed\n",
            "\"1,\",0,0,0,,,,malformed\n",
            "\"a\"\"b\",0,0,0,,,,malformed\n",
            "1,\"2,5\",0,0,,,,malformed\n",
            "1,,0,0,,,,malformed\n",
            "\"x\ny\",0,0,0,,,,malformed\n",
        ]
        .concat()
    );
    let failures: Vec<(u64, &str, &str)> = summary
        .first_failures
        .iter()
        .map(|f| (f.line, f.status.as_str(), f.message.as_str()))
        .collect();
    assert_eq!(
        failures,
        [
            (4, "malformed", "expected 4 fields, found 3"),
            (5, "malformed", "expected 4 fields, found 5"),
            (
                6,
                "malformed",
                "leg '1,' is not 1, 2, 3, 4, FR, FL, BL or BR"
            ),
            (
                7,
                "malformed",
                "leg 'a\"b' is not 1, 2, 3, 4, FR, FL, BL or BR"
            ),
            (8, "malformed", "x '2,5' is not a number"),
            (9, "malformed", "x '' is not a number"),
            (
                10,
                "malformed",
                "leg 'x\ny' is not 1, 2, 3, 4, FR, FL, BL or BR"
            ),
        ]
    );
}

#[test]
fn json_lines_hold_every_field_in_order_with_nulls_for_what_is_unknown() {
    let robot = shipped();
    let opts = BatchOptions {
        format: BatchFormat::JsonLines,
        ..BatchOptions::default()
    };
    let input = "leg,x,y,z\n1,150,0,-100\n1,400,0,0\n1,inf,0,0\n9,1,2,3\n";
    let (summary, out) = run_text(&robot, input, &opts, false);
    let summary = summary.expect("the batch runs");
    assert_eq!((summary.rows, summary.failed), (4, 3));
    let lines: Vec<&str> = out.lines().collect();
    assert_eq!(lines.len(), 4, "no header line: {out}");
    let q = solve_target(
        &robot,
        LegId::FrontRight,
        [150.0, 0.0, -100.0],
        FootFrame::Leg,
        robot.default_knee,
    )
    .expect("reachable")
    .q_rad
    .map(f64::to_degrees);
    let row: serde_json::Value = serde_json::from_str(lines[0]).expect("JSON");
    assert_eq!(
        [&row["q1"], &row["q2"], &row["q3"]].map(|v| v.as_f64().expect("a number")),
        q
    );
    let want = format!(
        "{{\"leg\":1,\"x\":150.0,\"y\":0.0,\"z\":-100.0,\"q1\":{},\"q2\":{},\"q3\":{},\"status\":\"ok\"}}",
        row["q1"], row["q2"], row["q3"]
    );
    assert_eq!(lines[0], want);
    assert_eq!(
        &lines[1..],
        [
            "{\"leg\":1,\"x\":400.0,\"y\":0.0,\"z\":0.0,\"q1\":null,\"q2\":null,\"q3\":null,\"status\":\"too_far\"}",
            "{\"leg\":1,\"x\":null,\"y\":0.0,\"z\":0.0,\"q1\":null,\"q2\":null,\"q3\":null,\"status\":\"non_finite\"}",
            "{\"leg\":null,\"x\":null,\"y\":null,\"z\":null,\"q1\":null,\"q2\":null,\"q3\":null,\"status\":\"malformed\"}",
        ]
    );

    // FK: eleven fields, the positions of `fk_target`.
    let input = "leg,q1,q2,q3\n2,5,10,-20\n1,nan,0,0\n";
    let (summary, out) = run_text(&robot, input, &opts, true);
    assert_eq!(summary.expect("the batch runs").failed, 1);
    let lines: Vec<&str> = out.lines().collect();
    let a = fk_target(
        &robot,
        LegId::FrontLeft,
        [5.0, 10.0, -20.0],
        AngleUnit::Degrees,
    )
    .expect("finite");
    let (l, b) = (a.foot_leg, a.foot_body);
    let num = |x: f64| serde_json::Value::from(x).to_string();
    let want = format!(
        "{{\"leg\":2,\"q1\":5.0,\"q2\":10.0,\"q3\":-20.0,\"x\":{},\"y\":{},\"z\":{},\"x_body\":{},\"y_body\":{},\"z_body\":{},\"status\":\"ok\"}}",
        num(l.x),
        num(l.y),
        num(l.z),
        num(b.x),
        num(b.y),
        num(b.z)
    );
    assert_eq!(
        lines,
        [
            want.as_str(),
            "{\"leg\":1,\"q1\":null,\"q2\":0.0,\"q3\":0.0,\"x\":null,\"y\":null,\"z\":null,\"x_body\":null,\"y_body\":null,\"z_body\":null,\"status\":\"non_finite\"}",
        ]
    );
}

#[test]
fn fk_rows_report_limits_and_non_finite_angles_with_their_messages() {
    let robot = shipped();
    // Just outside leg 4's knee limit, in radians.
    let q3_rad = robot.leg(LegId::BackRight).limits[2].max_rad + 0.01;
    let input = format!("leg,q1,q2,q3\n2,0.1,0.2,-0.3\n4,0,0,{q3_rad}\n1,0,NaN,0\n");
    let opts = BatchOptions {
        unit: AngleUnit::Radians,
        ..BatchOptions::default()
    };
    let (summary, out) = run_text(&robot, &input, &opts, true);
    let summary = summary.expect("the batch runs");
    assert_eq!((summary.rows, summary.failed), (3, 2));
    let lines: Vec<&str> = out.lines().collect();
    assert_eq!(lines[0], "leg,q1,q2,q3,x,y,z,x_body,y_body,z_body,status");
    for (line, leg, q, status) in [
        (lines[1], LegId::FrontLeft, [0.1, 0.2, -0.3], "ok"),
        (lines[2], LegId::BackRight, [0.0, 0.0, q3_rad], "limit_L43"),
    ] {
        let a = fk_target(&robot, leg, q, AngleUnit::Radians).expect("finite");
        let (l, b) = (a.foot_leg, a.foot_body);
        assert_eq!(
            numbers(line, 4..10),
            [l.x, l.y, l.z, b.x, b.y, b.z],
            "{line}"
        );
        assert!(line.ends_with(&format!(",{status}")), "{line}");
    }
    assert_eq!(lines[3], "1,0,NaN,0,,,,,,,non_finite");
    let failures: Vec<(u64, &str, String)> = summary
        .first_failures
        .iter()
        .map(|f| (f.line, f.status.as_str(), f.message.clone()))
        .collect();
    assert_eq!(
        failures,
        [
            (
                3,
                "limit_L43",
                format!("Leg4 (BR): q3 = {q3_rad} rad is outside the joint limits")
            ),
            (
                4,
                "non_finite",
                "Leg1 (FR): q2 = NaN is not a finite number".to_string()
            ),
        ]
    );
}

#[test]
fn fk_target_flags_each_joint_outside_its_limits() {
    let robot = shipped();
    let leg = robot.leg(LegId::FrontRight);
    for j in 0..3 {
        let mut q = [0.0; 3];
        q[j] = leg.limits[j].min_rad - 0.01;
        let a = fk_target(&robot, LegId::FrontRight, q, AngleUnit::Radians).expect("finite");
        let mut want = [false; 3];
        want[j] = true;
        assert_eq!(a.outside_limits, want, "q{}", j + 1);
        assert_eq!(a.first_outside(), Some(j + 1));
        assert_eq!(a.q_rad, q);
        assert_eq!(a.foot_body, leg.body_from_leg_point(&a.foot_leg));
    }
    let a = fk_target(
        &robot,
        LegId::FrontRight,
        [10.0, 20.0, -30.0],
        AngleUnit::Degrees,
    )
    .expect("finite");
    assert_eq!(a.first_outside(), None);
    assert_eq!(a.q_rad, [10.0, 20.0, -30.0].map(f64::to_radians));
    for j in 0..3 {
        let mut q = [0.0; 3];
        q[j] = f64::INFINITY;
        let e = fk_target(&robot, LegId::BackLeft, q, AngleUnit::Degrees).expect_err("inf");
        assert_eq!((e.leg, e.joint), (LegId::BackLeft, j + 1));
    }
}

#[test]
fn solve_target_refuses_non_finite_and_out_of_range_coordinates_naming_the_axis() {
    let robot = shipped();
    let knee = robot.default_knee;
    let solve = |p| solve_target(&robot, LegId::FrontRight, p, FootFrame::Body, knee);
    for (i, axis) in ['x', 'y', 'z'].into_iter().enumerate() {
        let mut p = [0.0; 3];
        p[i] = f64::NAN;
        match solve(p) {
            Err(IkError::NonFinite { axis: a, leg, .. }) => {
                assert_eq!((a, leg), (axis, LegId::FrontRight))
            }
            other => panic!("{p:?}: {other:?}"),
        }
        for value in [MAX_TARGET_MM * 1.5, -MAX_TARGET_MM * 1.5] {
            let mut p = [0.0; 3];
            p[i] = value;
            match solve(p) {
                Err(IkError::OutOfRange {
                    axis: a, value: v, ..
                }) => {
                    assert_eq!((a, v), (axis, value))
                }
                other => panic!("{p:?}: {other:?}"),
            }
        }
        // At the bound itself: only unreachable.
        let mut p = [0.0; 3];
        p[i] = -MAX_TARGET_MM;
        assert_eq!(solve(p).expect_err("too far").code(), "too_far", "{p:?}");
    }
}

#[test]
fn options_choose_the_frame_the_knee_and_the_unit() {
    let robot = shipped();
    let leg = LegId::BackLeft;
    // A body-frame point that the leg reaches.
    let p = fk_target(&robot, leg, [10.0, 20.0, -50.0], AngleUnit::Degrees)
        .expect("finite")
        .foot_body;
    let p = [p.x, p.y, p.z];
    let other_knee = match robot.default_knee {
        Knee::Up => Knee::Down,
        Knee::Down => Knee::Up,
    };
    let body =
        solve_target(&robot, leg, p, FootFrame::Body, robot.default_knee).expect("reachable");
    assert_ne!(
        format!(
            "{:?}",
            solve_target(&robot, leg, p, FootFrame::Leg, robot.default_knee)
        ),
        format!("{:?}", Ok::<_, IkError>(body)),
        "the frames must give different answers for this test"
    );
    let input = format!("leg,x,y,z\n3,{},{},{}\n", p[0], p[1], p[2]);
    let opts = BatchOptions {
        frame: FootFrame::Body,
        unit: AngleUnit::Radians,
        ..BatchOptions::default()
    };
    let (_, out) = run_text(&robot, &input, &opts, false);
    let line = out.lines().nth(1).expect("a row");
    assert_eq!(numbers(line, 4..7), body.q_rad, "{line}");

    let knee_opts = BatchOptions {
        knee: Some(other_knee),
        ..opts
    };
    let (_, out) = run_text(&robot, &input, &knee_opts, false);
    let line = out.lines().nth(1).expect("a row");
    match solve_target(&robot, leg, p, FootFrame::Body, other_knee) {
        Ok(sol) => {
            assert_eq!(numbers(line, 4..7), sol.q_rad, "{line}");
            assert_ne!(sol.q_rad, body.q_rad);
        }
        Err(e) => assert!(line.ends_with(&format!(",,,,{}", e.code())), "{line}"),
    }
}

#[test]
fn headers_are_checked_and_an_input_without_rows_gives_only_a_header() {
    let robot = shipped();
    let opts = BatchOptions::default();
    let (summary, out) = run_text(&robot, " LEG , X ,y,Z\n", &opts, false);
    assert_eq!(summary.expect("a good header"), BatchSummary::default());
    assert_eq!(out, "leg,x,y,z,q1,q2,q3,status\n");
    let (summary, out) = run_text(&robot, "leg,q1,q2,q3\n", &opts, true);
    assert_eq!(summary.expect("a good header").rows, 0);
    assert_eq!(out, "leg,q1,q2,q3,x,y,z,x_body,y_body,z_body,status\n");
    let json = BatchOptions {
        format: BatchFormat::JsonLines,
        ..opts
    };
    let (summary, out) = run_text(&robot, "leg,x,y,z\n", &json, false);
    assert_eq!(summary.expect("a good header").rows, 0);
    assert_eq!(out, "");

    for (csv, fk, expected, found) in [
        (
            "leg,q1,q2,q3\n1,0,0,0\n",
            false,
            "leg,x,y,z",
            "leg,q1,q2,q3",
        ),
        ("leg,x,y,z\n1,0,0,0\n", true, "leg,q1,q2,q3", "leg,x,y,z"),
        ("leg,x,y\n", false, "leg,x,y,z", "leg,x,y"),
    ] {
        let (result, out) = run_text(&robot, csv, &opts, fk);
        match result {
            Err(BatchError::Header {
                expected: e,
                found: f,
            }) => assert_eq!((e, f.as_str()), (expected, found)),
            other => panic!("{csv:?}: {other:?}"),
        }
        assert_eq!(out, "", "nothing written for {csv:?}");
    }
    // An empty input has an empty header.
    match run_text(&robot, "", &opts, false) {
        (Err(BatchError::Header { found, .. }), out) => {
            assert_eq!((found, out), (String::new(), String::new()))
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn progress_reports_each_chunk_up_to_the_whole_input() {
    let robot = shipped();
    // Two whole chunks and one row: three chunks, the last of one row.
    let (csv, _) = input(CHUNK_ROWS * 2 + 1);
    let mut seen = Vec::new();
    let mut out = Vec::new();
    solve_stream(
        &robot,
        &csv[..],
        &mut out,
        &BatchOptions::default(),
        &mut |b| seen.push(b),
    )
    .expect("the batch runs");
    // The byte after each chunk's last row (line 1 is the header).
    let line_ends: Vec<u64> = csv
        .iter()
        .enumerate()
        .filter(|&(_, &b)| b == b'\n')
        .map(|(i, _)| i as u64 + 1)
        .collect();
    let want = [
        line_ends[CHUNK_ROWS],
        line_ends[2 * CHUNK_ROWS],
        csv.len() as u64,
    ];
    assert_eq!(seen, want);
}

/// A writer that fails after `ok_writes` writes, or only when flushed.
struct Failing {
    ok_writes: usize,
    fail_flush: bool,
}

impl std::io::Write for Failing {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        if self.ok_writes == 0 {
            return Err(std::io::Error::other("disk full"));
        }
        self.ok_writes -= 1;
        Ok(buf.len())
    }
    fn flush(&mut self) -> std::io::Result<()> {
        if self.fail_flush {
            return Err(std::io::Error::other("flush failed"));
        }
        Ok(())
    }
}

/// A reader that gives `data` and then fails.
struct FailingReader<'a> {
    data: &'a [u8],
}

impl std::io::Read for FailingReader<'_> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        if self.data.is_empty() {
            return Err(std::io::Error::other("device gone"));
        }
        let n = buf.len().min(self.data.len());
        buf[..n].copy_from_slice(&self.data[..n]);
        self.data = &self.data[n..];
        Ok(n)
    }
}

#[test]
fn read_and_write_failures_end_the_batch_with_their_error() {
    let robot = shipped();
    let csv = b"leg,x,y,z\n1,150,0,-100\n";
    let opts = BatchOptions::default();
    for (ok_writes, fail_flush, want) in [
        (0, false, "disk full"),
        (1, false, "disk full"),
        (2, true, "flush failed"),
    ] {
        let w = Failing {
            ok_writes,
            fail_flush,
        };
        match solve_stream(&robot, &csv[..], w, &opts, &mut |_| {}) {
            Err(BatchError::Write(e)) => assert_eq!(e.to_string(), want),
            other => panic!("{ok_writes} {fail_flush}: {other:?}"),
        }
    }
    let mut out = Vec::new();
    let r = FailingReader { data: csv };
    match solve_stream(&robot, r, &mut out, &opts, &mut |_| {}) {
        Err(BatchError::Io(e)) => assert_eq!(e.to_string(), "device gone"),
        other => panic!("{other:?}"),
    }
    let r = FailingReader { data: b"" };
    match fk_stream(&robot, r, &mut out, &opts, &mut |_| {}) {
        Err(BatchError::Io(e)) => assert_eq!(e.to_string(), "device gone"),
        other => panic!("{other:?}"),
    }
}

#[test]
fn strict_mode_stops_at_a_malformed_row_with_its_message() {
    let robot = shipped();
    let opts = BatchOptions {
        strict: true,
        ..BatchOptions::default()
    };
    let (result, _) = run_text(&robot, "leg,x,y,z\n1,150,0,-100\n1,abc,0,0\n", &opts, false);
    match result {
        Err(BatchError::Row(f)) => assert_eq!(
            (f.line, f.status.as_str(), f.message.as_str()),
            (3, "malformed", "x 'abc' is not a number")
        ),
        other => panic!("{other:?}"),
    }
    let (result, _) = run_text(&robot, "leg,x,y,z\n1,150,0,-100\n", &opts, false);
    assert_eq!(result.expect("no failure").rows, 1);
}
