//! `spider-run physics` (docs/physics.md): the shipped forward gait walks on
//! the simulated robot, and the paper's plain sequence drags exactly the
//! swings that the static check says are unstable.

use std::path::{Path, PathBuf};

use spider_kit::export::encode;
use spider_kit::physics::{PhysicsOptions, PlayTable, simulate};
use spider_kit::runtime::LoadedTable;
use spider_kit::spider_table::{Phase, ValueUnit};
use spider_kit::{gait, robot};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The gait planned and encoded as the exporter does, then loaded as the
/// firmware does.
fn play_table(robot: &robot::Robot, file: &Path) -> (PlayTable, spider_kit::table::GaitTable) {
    let spec = gait::load(file).unwrap();
    let table = gait::plan(robot, &spec).unwrap();
    let enc = encode(robot, &table, ValueUnit::PwmMicroseconds).unwrap();
    let loaded = LoadedTable::from_bytes(&enc.binary, file, enc.gait_id).unwrap();
    (PlayTable::from_loaded(robot, &loaded).unwrap(), table)
}

fn one_cycle() -> PhysicsOptions {
    PhysicsOptions {
        cycles: 1,
        ..PhysicsOptions::default()
    }
}

#[test]
fn the_shipped_forward_gait_walks_its_stride() {
    let robot = robot::load(&root().join("robots/spider.yaml")).unwrap();
    let (t, _) = play_table(&robot, &root().join("gaits/forward.yaml"));
    assert!((t.stride_mm - 103.585).abs() < 0.01, "{}", t.stride_mm);
    assert!((t.direction_body[0] - 1.0).abs() < 1e-2 && t.direction_body[1].abs() < 1e-2);
    let run = simulate(&robot, &t, &one_cycle(), &mut |_| {}).unwrap();
    let m = &run.metrics;
    assert!(run.walks(), "{:#?}", run.misses);
    assert_eq!(m.cycles.len(), 1);
    let c = &m.cycles[0];
    assert!((0.95..=1.05).contains(&c.stride_ratio), "{c:?}");
    assert!(c.drift_mm.abs() < 0.05 * c.advance_mm, "{c:?}");
    assert!(c.max_roll_deg < 3.0 && c.max_pitch_deg < 3.0, "{c:?}");
    // Four swings in the paper's order, each clear of the floor.
    let legs: Vec<u8> = m.swings.iter().map(|s| s.leg).collect();
    assert_eq!(legs, [1, 3, 4, 2]);
    for s in &m.swings {
        assert!(!s.touched && s.min_clearance_mm > 10.0, "{s:?}");
        assert!(s.mid_clearance_mm < 45.0, "{s:?}");
    }
    assert!(m.other_contacts.is_empty(), "{:?}", m.other_contacts);
    // The servos sag under the body, but stay in their range.
    assert!(m.settled_height_mm < m.rigid_height_mm, "{m:?}");
    assert!(m.rigid_height_mm - m.settled_height_mm < 10.0, "{m:?}");
    for j in &m.joints {
        assert!(j.peak_torque_nm <= j.stall_torque_nm + 1e-12, "{j:?}");
        assert!(j.standing_torque_nm > 0.0 && j.standing_torque_nm < j.stall_torque_nm);
        assert!(j.max_tracking_error_deg < 30.0, "{j:?}");
    }
    // A sample every 10 ms of the 6.3 s cycle.
    assert_eq!(run.samples.len(), 630);
}

/// Both shipped turns in place, played from their encoded tables (format
/// version 3), turn their planned 30° per cycle within 10 % (within 1 %
/// here), stay level (tilt under 3° in the first cycle) and lift every
/// swing foot clear, at least 9 mm (docs/gaits.md#turning: 0.998 and 0.994
/// of the turn over two cycles, lowest carry clearance 10.0 mm in the
/// first).
#[test]
fn the_shipped_turns_turn_their_planned_angle() {
    let robot = robot::load(&root().join("robots/spider.yaml")).unwrap();
    for (name, sign) in [("turn-left", 1.0), ("turn-right", -1.0)] {
        let (t, table) = play_table(&robot, &root().join(format!("gaits/{name}.yaml")));
        // The header holds whole microradians.
        assert!((t.turn_deg - table.turn_rad().to_degrees()).abs() <= 0.5e-6f64.to_degrees());
        assert!((t.turn_deg - sign * 30.0).abs() < 1e-4, "{}", t.turn_deg);
        let run = simulate(&robot, &t, &one_cycle(), &mut |_| {}).unwrap();
        assert!(run.walks(), "{name}: {:#?}", run.misses);
        let c = &run.metrics.cycles[0];
        let ratio = c.turn_ratio.expect("a turning gait is judged by its turn");
        assert!((0.99..=1.01).contains(&ratio), "{name}: {c:?}");
        assert!((c.yaw_drift_deg - ratio * t.turn_deg).abs() < 1e-9);
        assert!(
            c.max_roll_deg < 3.0 && c.max_pitch_deg < 3.0,
            "{name}: {c:?}"
        );
        // Turning in place: the body stays within a few millimetres.
        assert!(c.advance_mm.hypot(c.drift_mm) < 10.0, "{name}: {c:?}");
        for s in &run.metrics.swings {
            assert!(!s.touched && s.min_clearance_mm > 9.0, "{name}: {s:?}");
        }
    }
}

#[test]
fn the_paper_plain_sequence_drags_the_swings_with_negative_static_margin() {
    let robot = robot::load(&root().join("robots/spider.yaml")).unwrap();
    let (t, planned) = play_table(
        &robot,
        &root().join("docs/examples/paper-plain-forward.yaml"),
    );
    let run = simulate(&robot, &t, &one_cycle(), &mut |_| {}).unwrap();
    assert!(!run.walks());
    // The planned static margin of each swing's carry.
    let unstable: Vec<u8> = [1u8, 3, 4, 2]
        .into_iter()
        .filter(|&leg| {
            planned
                .frames
                .iter()
                .filter(|f| f.phase == Phase::Carry && f.swing_leg.map(|l| l.number()) == Some(leg))
                .any(|f| f.stability_margin_mm < 0.0)
        })
        .collect();
    let dragged: Vec<u8> = run
        .metrics
        .swings
        .iter()
        .filter(|s| s.touched)
        .map(|s| s.leg)
        .collect();
    assert!(!unstable.is_empty());
    assert_eq!(dragged, unstable, "{:#?}", run.metrics.swings);
    assert!(
        run.misses
            .iter()
            .any(|m| m.contains("touched the floor during its carry")),
        "{:?}",
        run.misses
    );
}

/// The Python with the `mujoco` package: `SPIDER_KIT_MUJOCO_PYTHON`, or the
/// virtual environment that scripts/test.sh makes (`.venv-mujoco`).
fn mujoco_python() -> Option<PathBuf> {
    if let Some(p) = std::env::var_os("SPIDER_KIT_MUJOCO_PYTHON") {
        return Some(PathBuf::from(p));
    }
    let venv = root().join(".venv-mujoco/bin/python");
    venv.is_file().then_some(venv)
}

/// docs/physics.md#cross-check: the first shipped forward gait
/// (docs/examples/forward-paper-stance.yaml) in MuJoCo and here agree on
/// the stride per cycle (within 5 %), the tilt (within 2°) and which swings
/// touch the floor. (On the gaits shipped since 2026-12-17 they do not:
/// MuJoCo tilts them 2–3° more, see the docs.)
#[test]
fn mujoco_agrees_on_the_forward_gait() {
    let Some(python) = mujoco_python() else {
        assert!(
            std::env::var_os("CI").is_none(),
            "CI must run the MuJoCo cross-check: scripts/test.sh makes .venv-mujoco"
        );
        eprintln!("skipped: no MuJoCo (run scripts/test.sh, or set SPIDER_KIT_MUJOCO_PYTHON)");
        return;
    };
    let robot = robot::load(&root().join("robots/spider.yaml")).unwrap();
    let file = root().join("docs/examples/forward-paper-stance.yaml");
    let (t, planned) = play_table(&robot, &file);
    let opts = PhysicsOptions {
        cycles: 2,
        ..PhysicsOptions::default()
    };
    let ours = simulate(&robot, &t, &opts, &mut |_| {}).unwrap();

    let dir = tempfile::tempdir().unwrap();
    let urdf = dir.path().join("spider.urdf");
    std::fs::write(&urdf, spider_kit::robot::urdf::to_urdf(&robot)).unwrap();
    let table = dir.path().join("forward.json");
    std::fs::write(&table, serde_json::to_string(&planned.document()).unwrap()).unwrap();
    let out = std::process::Command::new(&python)
        .arg(root().join("scripts/mujoco_physics.py"))
        .arg(&urdf)
        .arg(&table)
        .args(["--cycles", "2"])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let theirs: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let cycles = theirs["cycles"].as_array().unwrap();
    assert_eq!(cycles.len(), ours.metrics.cycles.len());
    for (m, c) in cycles.iter().zip(&ours.metrics.cycles) {
        let stride = m["stride_ratio"].as_f64().unwrap();
        assert!(
            (stride - c.stride_ratio).abs() <= 0.05 * c.stride_ratio,
            "cycle {}: MuJoCo {stride:.3}, here {:.3} strides",
            c.cycle,
            c.stride_ratio
        );
        let tilt = m["max_roll_deg"]
            .as_f64()
            .unwrap()
            .max(m["max_pitch_deg"].as_f64().unwrap());
        let here = c.max_roll_deg.max(c.max_pitch_deg);
        assert!(
            (tilt - here).abs() <= 2.0,
            "cycle {}: MuJoCo {tilt:.2}, here {here:.2} deg",
            c.cycle
        );
    }
    let verdicts = |v: &serde_json::Value| -> Vec<(u64, u64, bool)> {
        v.as_array()
            .unwrap()
            .iter()
            .map(|s| {
                (
                    s["cycle"].as_u64().unwrap(),
                    s["leg"].as_u64().unwrap(),
                    s["touched"].as_bool().unwrap(),
                )
            })
            .collect()
    };
    let ours_v: Vec<(u64, u64, bool)> = ours
        .metrics
        .swings
        .iter()
        .map(|s| (u64::from(s.cycle), u64::from(s.leg), s.touched))
        .collect();
    assert_eq!(verdicts(&theirs["swings"]), ours_v);
}

#[test]
fn the_default_time_step_suits_the_shipped_servos_and_a_longer_one_is_refused() {
    use spider_kit::physics::{PhysicsError, check_time_step};
    let robot = robot::load(&root().join("robots/spider.yaml")).unwrap();
    let dt = PhysicsOptions::default().time_step_s;
    assert_eq!(dt, 0.001);
    check_time_step(&robot, dt).unwrap();
    // The shipped servo's bound: k dt² + 2 c dt = 4 I / 8 gives 1.25 ms.
    match check_time_step(&robot, 0.0013) {
        Err(PhysicsError::TimeStepTooLong {
            joint,
            ratio,
            suggested_ms,
            ..
        }) => {
            assert_eq!(joint, "L13");
            assert!(ratio > 0.125 && ratio < 0.14, "{ratio}");
            check_time_step(&robot, suggested_ms / 1000.0).unwrap();
            assert!(check_time_step(&robot, (suggested_ms + 0.002) / 1000.0).is_err());
        }
        other => panic!("{other:?}"),
    }
}

/// docs/gaits.md#servo-timing: the forward gait timed from the servo limits
/// at 60 % (docs/examples/forward-servo-timed.yaml) walks, 1.5 times as
/// fast as the shipped gait; at 80 % of the limits it tilts past 5° and a
/// swing foot drags.
#[test]
fn the_servo_timed_example_walks_at_sixty_percent_of_the_limits_and_not_at_eighty() {
    let robot = robot::load(&root().join("robots/spider.yaml")).unwrap();
    let file = root().join("docs/examples/forward-servo-timed.yaml");
    let (t, table) = play_table(&robot, &file);
    assert!(
        (table.cycle_time_ms - 6520.0).abs() < 1e-9,
        "{}",
        table.cycle_time_ms
    );
    let two = PhysicsOptions {
        cycles: 2,
        ..PhysicsOptions::default()
    };
    let run = simulate(&robot, &t, &two, &mut |_| {}).unwrap();
    assert!(run.walks(), "{:#?}", run.misses);
    for c in &run.metrics.cycles {
        assert!((0.9..=1.1).contains(&c.stride_ratio), "{c:?}");
    }
    let text = std::fs::read_to_string(&file)
        .unwrap()
        .replace("limit_fraction: 0.6", "limit_fraction: 0.8");
    let dir = tempfile::tempdir().unwrap();
    let faster = dir.path().join("faster.yaml");
    std::fs::write(&faster, text).unwrap();
    let (t, table) = play_table(&robot, &faster);
    assert!(
        (table.cycle_time_ms - 5180.0).abs() < 1e-9,
        "{}",
        table.cycle_time_ms
    );
    let run = simulate(&robot, &t, &two, &mut |_| {}).unwrap();
    assert!(!run.walks());
    assert!(
        run.metrics.swings.iter().any(|s| s.touched),
        "{:#?}",
        run.metrics.swings
    );
    assert!(
        run.metrics.cycles.iter().any(|c| c.max_roll_deg > 5.0),
        "{:#?}",
        run.metrics.cycles
    );
}

/// docs/gaits.md#sag: `sag_compensation: true` wins back about 10 mm of
/// every swing's carry clearance on the simulated robot (the model predicts
/// 10.6 mm), and the compensated gait still walks.
#[test]
fn sag_compensation_wins_back_carry_clearance_in_the_simulation() {
    let robot = robot::load(&root().join("robots/spider.yaml")).unwrap();
    // The first shipped forward gait (uncompensated, 40 mm lift).
    let file = root().join("docs/examples/forward-paper-stance.yaml");
    let dir = tempfile::tempdir().unwrap();
    let compensated = dir.path().join("forward-comp.yaml");
    let text = std::fs::read_to_string(&file)
        .unwrap()
        .replace("name: forward-paper-stance", "name: forward-comp");
    std::fs::write(&compensated, text + "sag_compensation: true\n").unwrap();
    let two = PhysicsOptions {
        cycles: 2,
        ..PhysicsOptions::default()
    };
    let runs: Vec<_> = [&file, &compensated]
        .iter()
        .map(|f| {
            let (t, _) = play_table(&robot, f);
            simulate(&robot, &t, &two, &mut |_| {}).unwrap()
        })
        .collect();
    assert!(runs[1].walks(), "{:#?}", runs[1].misses);
    let (plain, comp) = (&runs[0].metrics.swings, &runs[1].metrics.swings);
    assert_eq!(plain.len(), 8);
    assert_eq!(comp.len(), 8);
    for (p, c) in plain.iter().zip(comp) {
        assert_eq!((p.cycle, p.leg), (c.cycle, c.leg));
        let won = c.min_clearance_mm - p.min_clearance_mm;
        assert!((7.0..=13.0).contains(&won), "{p:?} -> {c:?}: {won:.1} mm");
    }
}
