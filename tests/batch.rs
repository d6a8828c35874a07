//! The streaming batch as a library: order, failure accounting and strict
//! mode across many chunks and both solver threads, against one-target
//! answers. CLI behaviour of `--input` is in tests/cli/batch.rs.

use std::path::Path;

use spider_kit::kinematics::batch::{
    BatchError, BatchOptions, BatchSummary, CHUNK_ROWS, FootFrame, fk_stream, solve_stream,
    solve_target,
};
use spider_kit::robot::{self, LegId, Robot};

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
