//! `spider-run replay` and `spider-run sim`: files written, exit statuses,
//! one-line errors and no half-written output.

use std::path::Path;
use std::process::Output;

use crate::common::{exported_tables, root, spider_run, stderr, stdout, write};

/// `spider-run SUBCOMMAND FLAG INPUT --tables TABLES --out OUT`.
fn run_with(sub: &str, flag: &str, input: &Path, tables: &Path, out: &Path) -> Output {
    spider_run()
        .args([sub, flag])
        .arg(input)
        .arg("--tables")
        .arg(tables)
        .arg("--out")
        .arg(out)
        .output()
        .unwrap()
}

/// `spider-run replay` of `trace` into `out`.
fn replay(trace: &Path, tables: &Path, out: &Path) -> Output {
    run_with("replay", "--sensors", trace, tables, out)
}

/// `spider-run sim` in `world` into `out`.
fn sim(world: &Path, out: &Path) -> Output {
    run_with("sim", "--world", world, exported_tables(), out)
}

/// `spider-run sim` in `world` into `out` with the fixed-order policy.
fn sim_fixed_order(world: &Path, out: &Path) -> Output {
    spider_run()
        .args([
            "sim",
            "--controller",
            "robots/controller-fixed.yaml",
            "--world",
        ])
        .arg(world)
        .arg("--tables")
        .arg(exported_tables())
        .arg("--out")
        .arg(out)
        .output()
        .unwrap()
}

const TRACE: &str = "docs/examples/trace-obstacle.csv";

#[test]
fn replay_writes_the_pwm_stream_and_the_monitoring_log() {
    let dir = tempfile::tempdir().unwrap();
    let out = replay(Path::new(TRACE), exported_tables(), dir.path());
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let text = stdout(&out);
    assert!(
        text.starts_with("replayed 60000 ms of 'docs/examples/trace-obstacle.csv'"),
        "{text}"
    );
    let pwm = std::fs::read_to_string(dir.path().join("pwm.csv")).unwrap();
    assert!(
        pwm.starts_with("time_ms,channel,pulse_us\n0.000,0,"),
        "{}",
        &pwm[..80]
    );
    let log = std::fs::read_to_string(dir.path().join("monitor.jsonl")).unwrap();
    let events: Vec<serde_json::Value> = log
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(events[0]["event"], "start");
    assert_eq!(events[0]["leds"]["forward"], true);
    // The default policy steers; the trace's one sensor looks ahead, so
    // it turns to the preferred side, left.
    let gait = events.iter().find(|e| e["event"] == "gait").unwrap();
    assert_eq!(gait["from"], "forward");
    assert_eq!(gait["to"], "turn-left");
    assert_eq!(gait["via"], "forward-to-turn-left");
    assert_eq!(gait["leds"]["left"], true);
    assert!(
        events
            .iter()
            .any(|e| e["event"] == "smoke" && e["alarm"] == true)
    );
    assert_eq!(events.last().unwrap()["event"], "end");
    // Two runs give the same bytes.
    let again = tempfile::tempdir().unwrap();
    let twice = replay(Path::new(TRACE), exported_tables(), again.path());
    assert_eq!(twice.status.code(), Some(0));
    assert_eq!(
        pwm,
        std::fs::read_to_string(again.path().join("pwm.csv")).unwrap()
    );
    assert_eq!(
        log,
        std::fs::read_to_string(again.path().join("monitor.jsonl")).unwrap()
    );
}

#[test]
fn a_bad_trace_is_one_line_with_its_line_number_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let trace = write(
        dir.path(),
        "t.csv",
        "time_ms,distance_cm,smoke,temperature_c\n0,50,0,20\n100,50,0,20\n50,50,0,20\n",
    );
    let out_dir = dir.path().join("run");
    let out = replay(&trace, exported_tables(), &out_dir);
    assert_eq!(out.status.code(), Some(2));
    let err = stderr(&out);
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(
        err.contains("t.csv:4: time goes backwards: 50 ms after 100 ms"),
        "{err}"
    );
    assert!(!out_dir.exists());
}

#[test]
fn missing_or_corrupted_tables_stop_the_controller_at_start() {
    let dir = tempfile::tempdir().unwrap();
    let out = replay(Path::new(TRACE), dir.path(), &dir.path().join("r"));
    assert_eq!(out.status.code(), Some(2));
    let err = stderr(&out);
    assert!(err.contains("cannot read table"), "{err}");
    assert!(err.contains("forward.bin"), "{err}");
    assert!(err.contains("spider-gait export"), "{err}");
    // A corrupted table: status 1, the file and the reason.
    std::fs::create_dir(dir.path().join("transitions")).unwrap();
    for entry in spider_kit::spider_table::ids::KNOWN_GAITS {
        std::fs::copy(
            exported_tables().join(format!("{entry}.bin")),
            dir.path().join(format!("{entry}.bin")),
        )
        .unwrap();
    }
    for e in std::fs::read_dir(exported_tables().join("transitions")).unwrap() {
        let p = e.unwrap().path();
        std::fs::copy(
            &p,
            dir.path().join("transitions").join(p.file_name().unwrap()),
        )
        .unwrap();
    }
    let file = dir.path().join("backward.bin");
    let mut bytes = std::fs::read(&file).unwrap();
    bytes[100] ^= 1;
    std::fs::write(&file, bytes).unwrap();
    let out = replay(Path::new(TRACE), dir.path(), &dir.path().join("run"));
    assert_eq!(out.status.code(), Some(1));
    let err = stderr(&out);
    assert!(err.contains("backward.bin' is invalid: corrupted"), "{err}");
    assert!(!dir.path().join("run").exists());
}

#[test]
fn sim_in_the_corridor_reaches_the_goal_and_draws_the_path() {
    let dir = tempfile::tempdir().unwrap();
    let out = sim(Path::new("worlds/corridor.yaml"), dir.path());
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let text = stdout(&out);
    assert!(text.starts_with("corridor: goal after 355.9 s"), "{text}");
    assert!(
        text.contains("gaits used: forward, backward, turn-left, turn-right"),
        "{text}"
    );
    for f in ["path.csv", "events.jsonl", "path.png", "path.svg"] {
        assert!(dir.path().join(f).is_file(), "{f}");
    }
    let path = std::fs::read_to_string(dir.path().join("path.csv")).unwrap();
    assert!(path.starts_with(
        "time_ms,x_mm,y_mm,heading_deg,table,frame,sensor_left_cm,sensor_right_cm,clearance_mm\n0.000,"
    ));
    assert!(path.contains(",forward-to-turn-left,0,"));
    assert!(path.contains(",90.000,turn-left-to-forward,"));
    let svg = std::fs::read_to_string(dir.path().join("path.svg")).unwrap();
    assert!(svg.contains("corridor") && svg.contains("goal after"));
}

#[test]
fn sim_in_the_dead_end_backs_away_and_stops() {
    let dir = tempfile::tempdir().unwrap();
    // The fixed order; the steering policy wanders until the time limit.
    let out = sim_fixed_order(Path::new("worlds/dead-end.yaml"), dir.path());
    // No goal in this world: stopping is the expected end.
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let text = stdout(&out);
    assert!(text.starts_with("dead-end: stopped after"), "{text}");
    assert!(text.contains("backward"), "{text}");
    let events = std::fs::read_to_string(dir.path().join("events.jsonl")).unwrap();
    assert!(events.contains("\"to\":\"backward\""));
    assert!(events.contains("\"event\":\"stop\""));
}

#[test]
fn sim_input_errors_are_one_line() {
    let dir = tempfile::tempdir().unwrap();
    let world = write(
        dir.path(),
        "w.yaml",
        "name: w\nstart: {x_mm: 0, y_mm: 0}\ntime_limit_s: 10\nobstacles:\n  - {min_mm: [1, 1], max_mm: [0, 2]}\n",
    );
    let out = sim(&world, &dir.path().join("o"));
    assert_eq!(out.status.code(), Some(2));
    let err = stderr(&out);
    assert_eq!(err.lines().count(), 1);
    assert!(err.contains("w.yaml:5:"), "{err}");
    assert!(
        err.contains("obstacle 1: min_mm must be below max_mm"),
        "{err}"
    );
    // A robot file without the ultrasonic sensor.
    let robot = std::fs::read_to_string(root().join("robots/spider.yaml")).unwrap();
    let start = robot.find("sensors:").unwrap();
    let end = robot.find("# Every leg takes").unwrap();
    let no_sensor = write(
        dir.path(),
        "r.yaml",
        &format!("{}{}", &robot[..start], &robot[end..]),
    );
    let out = spider_run()
        .args(["sim", "--world", "worlds/corridor.yaml", "--robot"])
        .arg(&no_sensor)
        .arg("--tables")
        .arg(exported_tables())
        .arg("--out")
        .arg(dir.path().join("o"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(
        stderr(&out).contains("no sensors.ultrasonic section"),
        "{}",
        stderr(&out)
    );
    // Starting inside an obstacle.
    let world = write(
        dir.path(),
        "w2.yaml",
        "name: w\nstart: {x_mm: 0, y_mm: 0}\ntime_limit_s: 10\nobstacles:\n  - {name: pillar, min_mm: [-10, -10], max_mm: [10, 10]}\n",
    );
    let out = spider_run()
        .args(["sim", "--world"])
        .arg(&world)
        .arg("--tables")
        .arg(exported_tables())
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(
        stderr(&out).contains("touches obstacle 'pillar'"),
        "{}",
        stderr(&out)
    );
}

#[test]
fn physics_plays_the_exported_table_and_reports_json_and_the_time_series() {
    let dir = tempfile::tempdir().unwrap();
    let out = spider_run()
        .args([
            "physics", "--gait", "forward", "--cycles", "1", "--format", "json",
        ])
        .arg("--tables")
        .arg(exported_tables())
        .arg("--out")
        .arg(dir.path())
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let doc: serde_json::Value = serde_json::from_str(&stdout(&out)).unwrap();
    let g = &doc["gaits"][0];
    assert_eq!(g["gait"], "forward");
    assert_eq!(g["misses"].as_array().map(Vec::len), Some(0));
    let ratio = g["metrics"]["cycles"][0]["stride_ratio"].as_f64().unwrap();
    assert!((0.9..=1.1).contains(&ratio), "{ratio}");
    assert_eq!(g["metrics"]["joints"].as_array().map(Vec::len), Some(12));
    let csv = std::fs::read_to_string(dir.path().join("forward-physics.csv")).unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    // A sample every 10 ms over the 6.3 s cycle.
    assert_eq!(lines.len(), 1 + 630);
    assert!(lines[0].starts_with("t_s,body_x_mm,body_y_mm,body_z_mm,roll_deg"));
    assert_eq!(lines[0].split(',').count(), 7 + 4 + 12);
    for what in ["path", "body", "clearance", "torque"] {
        let png = std::fs::read(dir.path().join(format!("forward-physics-{what}.png"))).unwrap();
        assert_eq!(&png[1..4], b"PNG", "{what}");
        let size = |at: usize| u32::from_be_bytes(png[at..at + 4].try_into().unwrap());
        assert_eq!((size(16), size(20)), (1000, 700), "{what}");
        let svg = std::fs::read_to_string(dir.path().join(format!("forward-physics-{what}.svg")))
            .unwrap();
        assert!(svg.contains("forward"), "{what}");
    }
    let listed = doc["files"].as_array().map(Vec::len);
    assert_eq!(listed, Some(1 + 8));
}

#[test]
fn physics_refuses_a_time_step_too_long_for_stiff_servos() {
    // Ten times the shipped servo's stiffness and damping: at 1 ms the
    // explicit servo torques would ring (docs/physics.md#servo-model).
    let dir = tempfile::tempdir().unwrap();
    let robot = std::fs::read_to_string("robots/spider.yaml").unwrap().replace(
        "template:\n",
        "template:\n  stall_torque_nm: [11, 11, 11]\n  stiffness_nm_per_deg: [1.745, 1.745, 1.745]\n  damping_nm_s_per_deg: [0.017, 0.017, 0.017]\n",
    );
    let path = dir.path().join("stiff.yaml");
    std::fs::write(&path, robot).unwrap();
    let out = spider_run()
        .args(["physics", "--gait", "forward", "--robot"])
        .arg(&path)
        .arg("--out")
        .arg(dir.path().join("o"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    let err = stderr(&out);
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(
        err.contains("--time-step-ms 1 is too long for L13's servo")
            && err.contains("use --time-step-ms 0.132 or less"),
        "{err}"
    );
    assert!(!dir.path().join("o").exists(), "wrote output");
}

#[test]
fn physics_rejects_bad_input_with_one_line_and_status_2() {
    let dir = tempfile::tempdir().unwrap();
    let cases: [(&[&str], &str); 5] = [
        (&["--gait", "no-such-gait"], "no-such-gait"),
        (&["--friction", "0"], "friction"),
        (&["--time-step-ms", "50"], "time step"),
        (&["--stride-ratio", "1.2,0.9"], "above MAX"),
        (
            &["--tables", "/no/such/dir", "--gait", "forward"],
            "/no/such/dir",
        ),
    ];
    for (args, needle) in cases {
        let out = spider_run()
            .arg("physics")
            .args(args)
            .arg("--out")
            .arg(dir.path().join("o"))
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(2), "{args:?}: {}", stderr(&out));
        let err = stderr(&out);
        assert!(err.contains(needle), "{args:?}: {err}");
        assert!(!dir.path().join("o").exists(), "{args:?} wrote output");
    }
}

#[test]
fn physics_says_no_with_status_1_when_a_gait_does_not_walk() {
    let out = spider_run()
        .args([
            "physics",
            "--gait",
            "docs/examples/paper-plain-forward.yaml",
            "--cycles",
            "1",
        ])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1), "{}", stderr(&out));
    let text = stdout(&out);
    assert!(
        text.contains("paper-plain-forward: does not walk"),
        "{text}"
    );
    assert!(
        text.contains("touched the floor during its carry"),
        "{text}"
    );
}

/// The corner world: the default (steering) policy reaches the goal round
/// the corner (exit 0); the fixed order runs into a wall (exit 1).
#[test]
fn sim_in_the_corner_steers_round_it_and_the_fixed_order_does_not() {
    let dir = tempfile::tempdir().unwrap();
    let out = sim(Path::new("worlds/corner.yaml"), dir.path());
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let text = stdout(&out);
    assert!(text.starts_with("corner: goal after 239.6 s"), "{text}");
    assert!(
        text.contains("gaits used: forward, backward, turn-left"),
        "{text}"
    );
    let fixed = tempfile::tempdir().unwrap();
    let out = sim_fixed_order(Path::new("worlds/corner.yaml"), fixed.path());
    assert_eq!(out.status.code(), Some(1), "{}", stderr(&out));
    assert!(
        stdout(&out).starts_with("corner: collision after 143.1 s"),
        "{}",
        stdout(&out)
    );
}
