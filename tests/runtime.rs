//! The reference runtime: loading exported tables, the controller's
//! safe-switch rule, the monitor, the PWM stream checked frame by frame
//! against the tables as decoded by the validating loader, and the
//! simulator in the shipped worlds.
//!
//! Every test shares one export of the shipped robot and gaits (with
//! transitions) into a temporary folder, made once.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use proptest::prelude::*;
use spider_kit::export::{ExportOptions, Format, GaitSource, export};
use spider_kit::robot;
use spider_kit::runtime::io::CsvServoStream;
use spider_kit::runtime::sim::{self, Outcome};
use spider_kit::runtime::trace::{Trace, TraceError};
use spider_kit::runtime::{
    Controller, Event, Gait, Policy, RunSummary, TableError, TableSet, policy, run,
};
use spider_kit::spider_table::{self as binary, JOINTS, ValueUnit as Units};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn shipped_robot() -> robot::Robot {
    robot::load(&root().join("robots/spider.yaml")).unwrap()
}

/// The shipped robot with the one-sensor form of `sensors:` in place of
/// its two rangers: one GH-311 at the front edge looking straight ahead,
/// as the robot file had before it listed two.
fn one_sensor_robot() -> robot::Robot {
    let text = std::fs::read_to_string(root().join("robots/spider.yaml")).unwrap();
    let (start, end) = (
        text.find("sensors:\n").unwrap(),
        text.find("# Every leg takes these values").unwrap(),
    );
    let one = "sensors:\n  ultrasonic:\n    position_mm: [130, 0, 20]\n    yaw_deg: 0\n    beam_width_deg: 30\n    range_cm: [2, 400]\n\n";
    let text = format!("{}{one}{}", &text[..start], &text[end..]);
    let r = robot::load_str(&text, Path::new("one-sensor.yaml")).unwrap();
    assert_eq!(r.sensors.ultrasonic.len(), 1);
    assert_eq!(r.sensors.ultrasonic[0].name, "front");
    r
}

fn export_into(dir: &Path, units: Units) {
    let gaits: Vec<GaitSource> = Gait::ALL
        .iter()
        .map(|g| g.name())
        .map(|n| GaitSource::load(&root().join("gaits").join(format!("{n}.yaml"))).unwrap())
        .collect();
    let opts = ExportOptions {
        units,
        ..ExportOptions::new(dir, vec![Format::Binary, Format::CHeader])
    };
    export(
        &shipped_robot(),
        &robot::load_file(&root().join("robots/spider.yaml"))
            .unwrap()
            .1,
        &gaits,
        &opts,
        &mut |_| {},
    )
    .unwrap();
}

/// The shipped tables, exported once.
fn tables_dir() -> &'static Path {
    static DIR: OnceLock<tempfile::TempDir> = OnceLock::new();
    DIR.get_or_init(|| {
        let dir = tempfile::tempdir().unwrap();
        export_into(dir.path(), Units::PwmMicroseconds);
        dir
    })
    .path()
}

/// Every shipped gait and every transition between them.
fn tables() -> TableSet {
    TableSet::load(tables_dir(), &Gait::ALL).unwrap()
}

/// The tables `policy` needs, as `spider-run` loads them (the simulator's
/// footprint is the hull of every loaded frame).
fn tables_for(policy: &Policy) -> TableSet {
    TableSet::load(tables_dir(), &policy.gaits()).unwrap()
}

/// A trace sampled every `step_ms` up to `end_ms`.
fn trace_csv(end_ms: u64, step_ms: u64, row: impl Fn(u64) -> (String, u8, f64)) -> String {
    let mut s = String::from("time_ms,distance_cm,smoke,temperature_c\n");
    for t in (0..=end_ms).step_by(step_ms as usize) {
        let (d, smoke, temp) = row(t);
        s.push_str(&format!("{t},{d},{smoke},{temp}\n"));
    }
    s
}

struct Replay {
    summary: RunSummary,
    events: Vec<Event>,
    pwm: String,
}

fn replay(trace: &str, policy: Policy) -> Replay {
    replay_with(trace, policy, &[])
}

/// A replay of a trace of the robot with `sensors`.
fn replay_with(trace: &str, policy: Policy, sensors: &[robot::Ultrasonic]) -> Replay {
    let tables = tables();
    let mut trace = Trace::from_reader(trace.as_bytes(), Path::new("trace.csv"), sensors).unwrap();
    let mut controller = Controller::new(&tables, policy).unwrap();
    let mut pwm = CsvServoStream::new(Vec::new(), "pwm").unwrap();
    let mut events: Vec<Event> = Vec::new();
    let end = trace.end_us();
    let summary = run(
        &mut controller,
        &mut trace,
        &mut pwm,
        &mut events,
        &spider_kit::runtime::RunEnd {
            at_us: end,
            reason: "end of trace".to_string(),
            when_stopped: false,
        },
    )
    .unwrap();
    Replay {
        summary,
        events,
        pwm: String::from_utf8(pwm.finish().unwrap()).unwrap(),
    }
}

/// A table as the validating loader decodes it, independently of
/// `spider_kit::runtime`.
struct Decoded {
    period_us: u64,
    channels: [u8; JOINTS],
    frames: Vec<[i32; JOINTS]>,
    all_feet_down: Vec<bool>,
}

fn decoded(name: &str) -> Decoded {
    let file = if name.contains("-to-") {
        tables_dir().join("transitions").join(format!("{name}.bin"))
    } else {
        tables_dir().join(format!("{name}.bin"))
    };
    let bytes = std::fs::read(file).unwrap();
    let view = binary::decode(&bytes).unwrap();
    let n = view.header.frame_count as usize;
    Decoded {
        period_us: u64::from(view.header.frame_period_us),
        channels: view.header.channels,
        frames: (0..n).map(|k| view.frame(k).unwrap()).collect(),
        all_feet_down: (0..n)
            .map(|k| view.record(k).unwrap().all_feet_down())
            .collect(),
    }
}

/// Every shipped table, decoded once.
fn all_decoded() -> &'static BTreeMap<String, Decoded> {
    static ALL: OnceLock<BTreeMap<String, Decoded>> = OnceLock::new();
    ALL.get_or_init(|| {
        let mut m = BTreeMap::new();
        for a in Gait::ALL {
            m.insert(a.name().to_string(), decoded(a.name()));
            for b in Gait::ALL {
                if a != b {
                    let n = format!("{}-to-{}", a.name(), b.name());
                    m.insert(n.clone(), decoded(&n));
                }
            }
        }
        m
    })
}

fn time_us(text: &str) -> u64 {
    let (whole, frac) = text.split_once('.').unwrap();
    assert_eq!(frac.len(), 3, "{text}");
    whole.parse::<u64>().unwrap() * 1000 + frac.parse::<u64>().unwrap()
}

/// One frame of the stream as reconstructed: time, table name, frame.
type Played = (u64, String, usize);

/// Walks the PWM stream with the gait events and checks every line against
/// the decoded tables: one line per channel per frame, each pulse equal to
/// the table's value for that frame and channel, frames one period apart,
/// gait changes only after the last frame of a cycle with all feet down,
/// transitions played in full. Returns the frames played.
fn verify_stream(pwm: &str, events: &[Event]) -> Vec<Played> {
    let tables = all_decoded();
    let changes: BTreeMap<u64, String> = events
        .iter()
        .filter_map(|e| match e {
            Event::Gait { time_ms, via, .. } => {
                Some(((time_ms * 1000.0).round() as u64, via.clone()))
            }
            _ => None,
        })
        .collect();
    let mut lines = pwm.lines();
    assert_eq!(lines.next(), Some("time_ms,channel,pulse_us"));
    let mut groups: Vec<(u64, Vec<(u8, i32)>)> = Vec::new();
    for line in lines {
        let f: Vec<&str> = line.split(',').collect();
        assert_eq!(f.len(), 3, "{line}");
        let t = time_us(f[0]);
        let entry = (f[1].parse::<u8>().unwrap(), f[2].parse::<i32>().unwrap());
        match groups.last_mut() {
            Some((gt, v)) if *gt == t => v.push(entry),
            _ => groups.push((t, vec![entry])),
        }
    }
    let mut played: Vec<Played> = Vec::new();
    let mut used_changes = 0;
    for (t, values) in &groups {
        let (name, frame) = match played.last() {
            None => ("forward".to_string(), 0),
            Some((pt, pname, pframe)) => {
                let prev = &tables[pname];
                assert_eq!(*t, pt + prev.period_us, "frame period at {t} us");
                let at_end = pframe + 1 == prev.frames.len();
                if let Some(via) = changes.get(t) {
                    assert!(at_end, "gait change at {t} us in the middle of '{pname}'");
                    assert!(!pname.contains("-to-"), "change during a transition");
                    assert!(
                        prev.all_feet_down[*pframe],
                        "switch after a frame with a foot up"
                    );
                    assert!(
                        via.starts_with(&format!("{pname}-to-")),
                        "{via} after {pname}"
                    );
                    used_changes += 1;
                    (via.clone(), 0)
                } else if at_end {
                    match pname.split_once("-to-") {
                        Some((_, to)) => (to.to_string(), 0),
                        None => (pname.clone(), 0),
                    }
                } else {
                    (pname.clone(), pframe + 1)
                }
            }
        };
        let table = &tables[&name];
        assert_eq!(values.len(), JOINTS, "one line per channel at {t} us");
        let expected: BTreeMap<u8, i32> = (0..JOINTS)
            .map(|j| (table.channels[j], table.frames[frame][j]))
            .collect();
        let got: BTreeMap<u8, i32> = values.iter().copied().collect();
        assert_eq!(got, expected, "pulses of '{name}' frame {frame} at {t} us");
        let channels: Vec<u8> = values.iter().map(|v| v.0).collect();
        let mut sorted = channels.clone();
        sorted.sort();
        assert_eq!(channels, sorted, "channels in ascending order");
        played.push((*t, name, frame));
    }
    assert_eq!(used_changes, changes.len(), "every gait change seen");
    played
}

/// Duration of one forward cycle (µs), from the decoded table.
fn forward_cycle_us() -> u64 {
    let t = &all_decoded()["forward"];
    t.period_us * t.frames.len() as u64
}

/// When the controller stopped (ms) and why, if it did.
fn stop_of(events: &[Event]) -> Option<(f64, &str)> {
    events.iter().find_map(|e| match e {
        Event::Stop {
            time_ms, reason, ..
        } => Some((*time_ms, reason.as_str())),
        _ => None,
    })
}

fn gait_changes(events: &[Event]) -> Vec<(f64, &'static str, &'static str)> {
    events
        .iter()
        .filter_map(|e| match e {
            Event::Gait {
                time_ms, from, to, ..
            } => Some((*time_ms, *from, *to)),
            _ => None,
        })
        .collect()
}

#[test]
fn an_obstacle_at_the_threshold_switches_gait_at_a_cycle_end_within_one_cycle() {
    let trace = trace_csv(40_000, 100, |t| {
        let d = if t < 12_000 { "100" } else { "30" };
        (d.to_string(), 0, 24.0)
    });
    let r = replay(&trace, Policy::fixed_order());
    let obstacle = r
        .events
        .iter()
        .find_map(|e| match e {
            Event::Obstacle {
                time_ms,
                distance_cm,
                ..
            } => Some((*time_ms, *distance_cm)),
            _ => None,
        })
        .expect("an obstacle event");
    assert!(
        obstacle.0 >= 12_000.0 && obstacle.0 < 12_100.0,
        "{obstacle:?}"
    );
    assert_eq!(obstacle.1, 30.0);
    let changes = gait_changes(&r.events);
    assert_eq!(changes[0].1, "forward");
    assert_eq!(changes[0].2, "left");
    let switch_us = (changes[0].0 * 1000.0).round() as u64;
    assert!(switch_us >= 12_000_000);
    assert!(
        switch_us - 12_000_000 <= forward_cycle_us(),
        "switch {} us after the event",
        switch_us - 12_000_000
    );
    let played = verify_stream(&r.pwm, &r.events);
    // The frame before the switch is forward's last, with all feet down;
    // the one at the switch is the transition's first.
    let at = played.iter().position(|p| p.0 == switch_us).unwrap();
    let forward = &all_decoded()["forward"];
    assert_eq!(played[at - 1].1, "forward");
    assert_eq!(played[at - 1].2, forward.frames.len() - 1);
    assert!(forward.all_feet_down[played[at - 1].2]);
    assert_eq!(played[at].1, "forward-to-left");
    assert_eq!(played[at].2, 0);
    // The transition is played in full, then the left gait.
    let t = &all_decoded()["forward-to-left"];
    assert_eq!(played[at + t.frames.len()].1, "left");
    assert_eq!(r.summary.reason, "end of trace");
}

#[test]
fn an_obstacle_at_the_start_is_logged_after_the_start() {
    let trace = trace_csv(12_000, 100, |_| ("20".to_string(), 0, 24.0));
    let r = replay(&trace, Policy::fixed_order());
    assert!(matches!(r.events[0], Event::Start { time_ms, .. } if time_ms == 0.0));
    assert!(matches!(r.events[1], Event::Obstacle { time_ms, .. } if time_ms == 0.0));
    // The first cycle is finished before the switch.
    let changes = gait_changes(&r.events);
    assert_eq!(changes[0].0 * 1000.0, forward_cycle_us() as f64);
    verify_stream(&r.pwm, &r.events);
}

#[test]
fn an_obstacle_at_31_cm_does_not_switch() {
    let trace = trace_csv(40_000, 100, |t| {
        let d = if t < 12_000 { "100" } else { "31" };
        (d.to_string(), 0, 24.0)
    });
    let r = replay(&trace, Policy::fixed_order());
    assert!(gait_changes(&r.events).is_empty(), "{:?}", r.events);
    assert!(!r.events.iter().any(|e| matches!(e, Event::Obstacle { .. })));
    let played = verify_stream(&r.pwm, &r.events);
    assert!(played.iter().all(|p| p.1 == "forward"));
    // 40 s of frames, one every frame period.
    assert_eq!(
        played.len() as u64,
        40_000_000 / all_decoded()["forward"].period_us + 1
    );
}

#[test]
fn smoke_raises_and_clears_the_alarm_at_the_instants_of_the_trace() {
    let trace = trace_csv(10_000, 250, |t| {
        let smoke = u8::from((5_000..7_500).contains(&t));
        ("".to_string(), smoke, 24.0)
    });
    let r = replay(&trace, Policy::fixed_order());
    let smoke: Vec<(f64, bool, bool)> = r
        .events
        .iter()
        .filter_map(|e| match e {
            Event::Smoke {
                time_ms,
                alarm,
                red_led,
            } => Some((*time_ms, *alarm, *red_led)),
            _ => None,
        })
        .collect();
    assert_eq!(smoke, vec![(5_000.0, true, true), (7_500.0, false, false)]);
    verify_stream(&r.pwm, &r.events);
}

#[test]
fn temperature_is_recorded_every_500_ms_of_trace_time_without_moving_a_frame() {
    // Samples every 300 ms: the records fall between samples and between
    // frames, and carry the sample in effect.
    let trace = trace_csv(10_000, 300, |t| {
        ("200".to_string(), 0, 20.0 + t as f64 / 1000.0)
    });
    let r = replay(&trace, Policy::fixed_order());
    let temps: Vec<(f64, f64)> = r
        .events
        .iter()
        .filter_map(|e| match e {
            Event::Temperature {
                time_ms,
                temperature_c,
            } => Some((*time_ms, *temperature_c)),
            _ => None,
        })
        .collect();
    let times: Vec<f64> = temps.iter().map(|t| t.0).collect();
    let expected: Vec<f64> = (0..=9_900).step_by(500).map(f64::from).collect();
    assert_eq!(times, expected);
    for (t, c) in temps {
        let sample = (t / 300.0).floor() * 300.0;
        assert!((c - (20.0 + sample / 1000.0)).abs() < 1e-9, "{t}: {c}");
    }
    // verify_stream checks that frames stay exactly one period apart.
    verify_stream(&r.pwm, &r.events);
}

#[test]
fn the_dead_end_policy_steps_left_right_back_and_stops() {
    // A trace that stays blocked: left, right, backward (fixed cycles,
    // then forward because the reading is then clear), blocked again: stop.
    let cycle = forward_cycle_us() / 1000;
    let trace = trace_csv(400_000, 100, |t| {
        // Blocked except while backing away (the backward step's two cycles
        // after left 3 + right 6 cycles and the transitions).
        let d = if t < 5_000 { "200" } else { "20" };
        (d.to_string(), 0, 24.0)
    });
    let r = replay(&trace, Policy::fixed_order());
    let changes = gait_changes(&r.events);
    let path: Vec<(&str, &str)> = changes.iter().map(|c| (c.1, c.2)).collect();
    assert_eq!(
        path,
        vec![
            ("forward", "left"),
            ("left", "right"),
            ("right", "backward")
        ]
    );
    // Blocked after backing off: no step left, the controller stops.
    assert!(r.summary.stopped, "{:?}", r.summary);
    let (_, stop) = stop_of(&r.events).unwrap();
    assert!(stop.starts_with("no gait can move"), "{stop}");
    let played = verify_stream(&r.pwm, &r.events);
    // Walking stopped; monitoring did not.
    let last_frame_ms = played.last().unwrap().0 as f64 / 1000.0;
    let last_temperature = r
        .events
        .iter()
        .filter_map(|e| match e {
            Event::Temperature { time_ms, .. } => Some(*time_ms),
            _ => None,
        })
        .next_back()
        .unwrap();
    assert!(last_frame_ms < 400_000.0 - 10.0 * cycle as f64);
    assert_eq!(last_temperature, 400_000.0);
}

#[test]
fn blocked_again_after_every_avoidance_step_stops_and_nothing_plays_after_the_stop() {
    // The trace proptest found in CI (stop 29): blocked, clear, blocked
    // briefly, clear, blocked for good. The second block skips the steps
    // already taken (left, right) and backs off; the third stops the robot
    // within one forward cycle, and no frame plays after the stop.
    let segments: [(u64, &str); 6] = [
        (3, ""),
        (28, "5"),
        (28, "400"),
        (3, "5"),
        (28, "400"),
        (16, "5"),
    ];
    let mut csv = String::from("time_ms,distance_cm,smoke,temperature_c\n");
    let mut t = 0;
    for (secs, d) in segments {
        for _ in 0..secs * 4 {
            csv.push_str(&format!("{t},{d},0,21.5\n"));
            t += 250;
        }
    }
    let r = replay(&csv, Policy::fixed_order());
    let changes = gait_changes(&r.events);
    let path: Vec<(&str, &str)> = changes.iter().map(|c| (c.1, c.2)).collect();
    assert_eq!(
        path,
        vec![
            ("forward", "left"),
            ("left", "right"),
            ("right", "forward"),
            ("forward", "backward"),
            ("backward", "forward"),
        ]
    );
    let (stop_ms, _) = stop_of(&r.events).expect("the robot stops");
    // Blocked for good from 90 s, while the transition back to forward
    // plays: the stop comes at the end of the first forward cycle after it.
    let cycle_ms = forward_cycle_us() as f64 / 1000.0;
    let back_to_forward = changes.last().unwrap().0;
    assert!(stop_ms > 90_000.0 && stop_ms - back_to_forward <= 2.0 * cycle_ms);
    let played = verify_stream(&r.pwm, &r.events);
    assert!(
        played.iter().all(|p| (p.0 as f64) / 1000.0 < stop_ms),
        "a frame played after the stop at {stop_ms} ms"
    );
}

/// Sensor readings around the policy's 30 cm threshold (and no echo).
const DISTANCES: [&str; 9] = ["", "5", "25", "29.9", "30", "30.1", "31", "100", "400"];

/// The shipped policy's rule: blocked at 30 cm or closer.
fn blocked(d: &str) -> bool {
    d.parse::<f64>().is_ok_and(|d| d <= 30.0)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    /// Whatever the trace, every pulse equals the tables' value, frames are
    /// one period apart and every switch happens at a cycle end with all
    /// feet down, within one cycle of a blocked reading.
    #[test]
    fn any_trace_plays_the_tables_exactly(
        segments in proptest::collection::vec((1u64..30, 0usize..DISTANCES.len(), any::<bool>()), 1..8)
    ) {
        let mut rows = vec![];
        let mut t = 0;
        for (secs, kind, smoke) in &segments {
            for _ in 0..(secs * 4) {
                rows.push((t, DISTANCES[*kind], u8::from(*smoke)));
                t += 250;
            }
        }
        let mut csv = String::from("time_ms,distance_cm,smoke,temperature_c\n");
        for (t, d, s) in &rows {
            csv.push_str(&format!("{t},{d},{s},21.5\n"));
        }
        let r = replay(&csv, Policy::fixed_order());
        let played = verify_stream(&r.pwm, &r.events);
        let cycle = forward_cycle_us();
        let end = rows.last().map_or(0, |r| r.0 * 1000);
        let leaves_forward: Vec<u64> = r
            .events
            .iter()
            .filter_map(|e| match e {
                Event::Gait { time_ms, from: "forward", .. }
                | Event::Stop { time_ms, .. } => Some((time_ms * 1000.0).round() as u64),
                _ => None,
            })
            .collect();
        let stopped_us = stop_of(&r.events).map(|(t, _)| (t * 1000.0).round() as u64);
        // A blocked reading while the forward gait plays is followed by a
        // switch (or a stop) within one cycle. After a stop nothing plays:
        // the last frame played is not the gait in effect.
        for (rt, d, _) in &rows {
            let t_b = rt * 1000;
            if !blocked(d) || t_b + cycle > end || stopped_us.is_some_and(|s| s <= t_b) {
                continue;
            }
            let Some(now) = played.iter().rev().find(|p| p.0 <= t_b) else { continue };
            if now.1 != "forward" {
                continue;
            }
            prop_assert!(
                leaves_forward.iter().any(|&t| t >= t_b && t <= t_b + cycle),
                "blocked at {} us while walking forward, no switch within a cycle", t_b
            );
        }
        // And no switch away from forward without a blocked reading in the
        // cycle (and transition) before it.
        for &t_s in &leaves_forward {
            let reason = rows.iter().any(|(rt, d, _)| {
                blocked(d) && rt * 1000 <= t_s && rt * 1000 + 2 * cycle >= t_s
            });
            prop_assert!(reason, "left forward at {} us without a blocked reading", t_s);
        }
    }
}

#[test]
fn the_stream_check_catches_a_wrong_pulse_and_a_shifted_frame() {
    let trace = trace_csv(30_000, 100, |t| {
        let d = if t < 5_000 { "100" } else { "30" };
        (d.to_string(), 0, 24.0)
    });
    let r = replay(&trace, Policy::fixed_order());
    verify_stream(&r.pwm, &r.events);
    let lines: Vec<&str> = r.pwm.lines().collect();
    // One pulse off by one microsecond, deep in the run.
    let k = lines.len() - 100;
    let f: Vec<&str> = lines[k].split(',').collect();
    let bumped = format!("{},{},{}", f[0], f[1], f[2].parse::<i32>().unwrap() + 1);
    let mut wrong = lines.clone();
    wrong[k] = &bumped;
    let wrong = wrong.join("\n") + "\n";
    let caught = std::panic::catch_unwind(|| verify_stream(&wrong, &r.events));
    assert!(caught.is_err(), "a wrong pulse went unnoticed");
    // The gait change moved one frame later.
    let mut late = r.events.clone();
    for e in &mut late {
        if let Event::Gait { time_ms, .. } = e {
            *time_ms += 69.444;
        }
    }
    let caught = std::panic::catch_unwind(|| verify_stream(&r.pwm, &late));
    assert!(caught.is_err(), "a shifted switch went unnoticed");
}

#[test]
fn the_shipped_policy_files_are_the_steering_and_the_fixed_order_policy() {
    let p = policy::load(&root().join("robots/controller.yaml")).unwrap();
    assert_eq!(p, Policy::default());
    assert_eq!(p, Policy::steering());
    assert_eq!(p.threshold_cm, 30.0);
    assert!(p.avoid.is_empty());
    assert_eq!(
        p.gaits(),
        vec![
            Gait::Forward,
            Gait::TurnLeft,
            Gait::TurnRight,
            Gait::Backward
        ]
    );
    let f = policy::load(&root().join("robots/controller-fixed.yaml")).unwrap();
    assert_eq!(f, Policy::fixed_order());
    assert_eq!(f.steer, None);
    assert_eq!(
        f.gaits(),
        vec![Gait::Forward, Gait::Left, Gait::Right, Gait::Backward]
    );
}

#[test]
fn bad_steering_policies_name_the_line() {
    let good = std::fs::read_to_string(root().join("robots/controller.yaml")).unwrap();
    let fixed = std::fs::read_to_string(root().join("robots/controller-fixed.yaml")).unwrap();
    let avoid = &fixed[fixed.find("avoid:").unwrap()..fixed.find("# Cycles an avoidance").unwrap()];
    let cases = [
        (
            good.replace("response: turn", "response: spin"),
            "steer.response must be turn or strafe, got 'spin'",
        ),
        (
            good.replace("prefer: left", "prefer: up"),
            "steer.prefer must be left or right, got 'up'",
        ),
        (
            good.replace("cycles: 6", "cycles: 0"),
            "steer.cycles must be at least 1",
        ),
        (
            good.replace("below_cm: 25", "below_cm: -1"),
            "steer.back_off.below_cm must be a distance of 0 cm or more",
        ),
        (
            good.replace("gait: backward, cycles: 2", "gait: forward, cycles: 2"),
            "steer.back_off.gait must be one of backward, left, right, turn-left, turn-right, got 'forward'",
        ),
        (
            good.replace("clear_cm: 100", "clear_cm: 0"),
            "steer.heading_return.clear_cm must be a positive distance",
        ),
        (
            good.replace("max_responses: 8", "max_responses: 8\n  speed: 1"),
            "unknown field",
        ),
        (
            good.replace("steer:\n", &format!("{avoid}steer:\n")),
            "give either avoid (a fixed order of steps) or steer (respond to the readings), not both",
        ),
    ];
    assert_policy_errors_name_their_line(&good, &cases);
    let neither = format!(
        "{}{}",
        &good[..good.find("steer:\n").unwrap()],
        &good[good.find("# Cycles a fixed-order").unwrap()..]
    );
    let e = policy::load_str(&neither, Path::new("p.yaml"))
        .unwrap_err()
        .to_string();
    assert!(
        e.starts_with("p.yaml:1:") && e.contains("the policy needs avoid"),
        "{e}"
    );
}

#[test]
fn bad_policy_files_name_the_line() {
    let good = std::fs::read_to_string(root().join("robots/controller-fixed.yaml")).unwrap();
    let cases = [
        (
            good.replace("threshold_cm: 30", "threshold_cm: -3"),
            "obstacle.threshold_cm must be a positive number",
        ),
        (
            good.replace("clear_cm: 30", "clear_cm: 20"),
            "obstacle.clear_cm must be a number at least threshold_cm",
        ),
        (
            good.replace("{gait: left,", "{gait: forward,"),
            "avoid gait must not be forward",
        ),
        (
            good.replace("{gait: left,", "{gait: sideways,"),
            "got 'sideways'",
        ),
        (
            good.replace("episode_cycles: 3", "episode_cycles: 3\nspeed: 2"),
            "unknown field",
        ),
        (
            good.replace("cycles: 3,", "cycles: 0,"),
            "avoid cycles must be at least 1",
        ),
    ];
    assert_policy_errors_name_their_line(&good, &cases);
}

/// Each edited policy file (`good` with one edit) is refused with an error
/// naming `p.yaml`, a line after the first, and the expected words.
fn assert_policy_errors_name_their_line(good: &str, cases: &[(String, &str)]) {
    for (text, expected) in cases {
        assert_ne!(text, good, "{expected}: the edit did not apply");
        let e = policy::load_str(text, Path::new("p.yaml"))
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("p.yaml:"), "{e}");
        assert!(e.contains(expected), "{e}");
        let line: u64 = e.split(':').nth(1).unwrap().parse().unwrap();
        assert!(line > 1, "{e}");
    }
}

#[test]
fn bad_traces_are_errors_with_their_line() {
    let head = "time_ms,distance_cm,smoke,temperature_c\n";
    let cases = [
        (
            format!("{head}0,100,0,20\n500,100,0,20\n400,100,0,20\n"),
            "trace.csv:4: time goes backwards: 400 ms after 500 ms",
        ),
        (
            format!("{head}0,NaN,0,20\n"),
            "trace.csv:2: distance_cm must be finite",
        ),
        (
            format!("{head}0,abc,0,20\n"),
            "trace.csv:2: distance_cm 'abc' is not a number",
        ),
        (
            format!("{head}0,-4,0,20\n"),
            "trace.csv:2: distance_cm must be >= 0",
        ),
        (
            format!("{head}0,10,2,20\n"),
            "trace.csv:2: smoke must be 0 or 1",
        ),
        (format!("{head}0,10,0\n"), "trace.csv:2: malformed CSV"),
        (head.to_string(), "trace.csv:1: the trace has no samples"),
        (
            "time_ms,distance_cm,smoke\n0,1,0\n".to_string(),
            "trace.csv:1: the header has no column 'temperature_c'",
        ),
        (
            "time_ms,distance_cm,smoke,temperature_c,speed\n0,1,0,2,3\n".to_string(),
            "trace.csv:1: unknown column 'speed'",
        ),
    ];
    for (text, expected) in cases {
        let e = Trace::from_reader(text.as_bytes(), Path::new("trace.csv"), &[]).unwrap_err();
        assert!(matches!(e, TraceError::Line { .. }));
        assert!(e.to_string().starts_with(expected), "{e}");
    }
    // Empty distance, none and inf mean no echo; equal times are allowed.
    let ok = format!("{head}0,,0,20\n0,none,1,20\n10,inf,0,20\n");
    let t = Trace::from_reader(ok.as_bytes(), Path::new("trace.csv"), &[]).unwrap();
    assert_eq!(t.readings.len(), 3);
    assert!(t.readings.iter().all(|r| r.distance_cm().is_none()));
}

/// A copy of the shipped tables to break.
fn copy_of_tables() -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    std::fs::create_dir(dir.path().join("transitions")).unwrap();
    for entry in walk(tables_dir()) {
        let rel = entry.strip_prefix(tables_dir()).unwrap();
        std::fs::copy(&entry, dir.path().join(rel)).unwrap();
    }
    dir
}

fn walk(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            out.extend(walk(&p));
        } else if p.extension().is_some_and(|x| x == "bin") {
            out.push(p);
        }
    }
    out
}

#[test]
fn a_table_that_fails_validation_stops_the_controller_at_start() {
    let gaits = Policy::fixed_order().gaits();
    // Corrupted.
    let dir = copy_of_tables();
    let file = dir.path().join("left.bin");
    let mut bytes = std::fs::read(&file).unwrap();
    bytes[200] ^= 0x40;
    std::fs::write(&file, &bytes).unwrap();
    let e = TableSet::load(dir.path(), &gaits).unwrap_err();
    assert!(matches!(e, TableError::Invalid { .. }));
    let msg = e.to_string();
    assert!(
        msg.contains("left.bin' is invalid: corrupted: CRC-32"),
        "{msg}"
    );
    // Truncated.
    std::fs::write(&file, &bytes[..bytes.len() - 7]).unwrap();
    let msg = TableSet::load(dir.path(), &gaits).unwrap_err().to_string();
    assert!(msg.contains("truncated"), "{msg}");
    // A missing transition.
    let dir = copy_of_tables();
    std::fs::remove_file(dir.path().join("transitions/right-to-backward.bin")).unwrap();
    let e = TableSet::load(dir.path(), &gaits).unwrap_err();
    assert!(matches!(e, TableError::Read { .. }));
    assert!(e.to_string().contains("right-to-backward.bin"), "{e}");
    // A version 1 table (no stance flags), and angle units.
    let dir = copy_of_tables();
    let file = dir.path().join("forward.bin");
    let bytes = std::fs::read(&file).unwrap();
    let view = binary::decode(&bytes).unwrap();
    let values: Vec<[i32; JOINTS]> = (0..view.header.frame_count as usize)
        .map(|k| view.frame(k).unwrap())
        .collect();
    let records: Vec<_> = (0..values.len()).map(|k| view.record(k).unwrap()).collect();
    let header = |units| binary::EncodeHeader {
        gait_id: 1,
        name: "forward",
        units,
        frame_period_us: view.header.frame_period_us,
        stride_um: view.header.stride_um,
        turn_urad: 0,
        channels: view.header.channels,
    };
    let encode = |units, values: &[[i32; JOINTS]], records: Option<&[binary::FrameRecord]>| {
        let mut out = vec![0; binary::encoded_len(values.len(), records.is_some())];
        binary::encode_into(&header(units), values, records, &mut out).unwrap();
        out
    };
    let v1 = encode(Units::PwmMicroseconds, &values, None);
    std::fs::write(&file, v1).unwrap();
    let msg = TableSet::load(dir.path(), &gaits).unwrap_err().to_string();
    assert!(
        msg.contains("format version 1 has no stance flags"),
        "{msg}"
    );
    let zeros = vec![[0; JOINTS]; values.len()];
    let deg = encode(Units::CentiDegrees, &zeros, Some(&records));
    std::fs::write(&file, deg).unwrap();
    let msg = TableSet::load(dir.path(), &gaits).unwrap_err().to_string();
    assert!(msg.contains("export with --units pwm"), "{msg}");
    // A table under the wrong name.
    let dir = copy_of_tables();
    std::fs::copy(dir.path().join("left.bin"), dir.path().join("right.bin")).unwrap();
    let msg = TableSet::load(dir.path(), &gaits).unwrap_err().to_string();
    assert!(
        msg.contains("right.bin' cannot be played: its header says gait id 3 ('left')"),
        "{msg}"
    );
}

#[test]
fn every_loaded_table_ends_with_all_feet_down_and_transitions_join_their_gaits() {
    let set = tables();
    for t in set.all() {
        assert!(t.records.last().unwrap().all_feet_down(), "{}", t.name);
    }
    for a in Gait::ALL {
        for b in Gait::ALL {
            if a == b {
                continue;
            }
            let t = set.transition(a, b).unwrap();
            assert_eq!(t.name, format!("{}-to-{}", a.name(), b.name()));
            // It leaves from where a's cycle ends and arrives where b's
            // begins: the first transition frame is one small step from a's
            // last frame, and b's first frame one small step from its last.
            let step = |p: &[u16; JOINTS], q: &[u16; JOINTS]| {
                p.iter()
                    .zip(q)
                    .map(|(x, y)| (i32::from(*x) - i32::from(*y)).abs())
                    .max()
                    .unwrap()
            };
            let ga = set.gait(a).unwrap();
            let gb = set.gait(b).unwrap();
            let limit = 40; // µs: 4 degrees at 10 µs per degree
            assert!(step(ga.pulses_us.last().unwrap(), &t.pulses_us[0]) <= limit);
            assert!(step(t.pulses_us.last().unwrap(), &gb.pulses_us[0]) <= limit);
            // The transition's last pose is b's start pose: b's last frame.
            assert!(step(t.pulses_us.last().unwrap(), gb.pulses_us.last().unwrap()) <= 1);
        }
    }
}

fn world(name: &str) -> sim::World {
    sim::world::load(&root().join("worlds").join(format!("{name}.yaml"))).unwrap()
}

#[test]
fn in_the_corridor_the_robot_reaches_the_goal_without_touching_an_obstacle() {
    let set = tables_for(&Policy::fixed_order());
    let w = world("corridor");
    // The fixed order with one sensor: what the shipped robot and policy
    // did before the robot had two sensors and steered.
    let r = sim::simulate(&one_sensor_robot(), &w, &set, Policy::fixed_order()).unwrap();
    assert_eq!(r.outcome, Outcome::GoalReached, "{:?}", r.run);
    assert!(r.path.iter().all(|p| p.clearance_mm > 0.0));
    // README and docs/controller.md: the goal after 220.5 s, 11024 frames,
    // 7959 mm walked, the box seen at 22.4 cm and passed at 72.6 mm.
    let (clearance, name) = r.min_clearance_mm.clone().unwrap();
    assert!((clearance - 72.6).abs() < 0.05, "{clearance}");
    assert_eq!(name, "box");
    assert_eq!(
        (r.run.end_us as f64 / 1e5).round(),
        2205.0,
        "{} us",
        r.run.end_us
    );
    assert_eq!(r.run.frames, 11024);
    assert!((r.distance_mm - 7959.0).abs() < 0.5, "{}", r.distance_mm);
    assert!((r.min_sensor_distance_cm.unwrap() - 22.4).abs() < 0.05);
    // It had to go around the box, to the left only.
    let used: Vec<Gait> = r.gaits_used.iter().copied().collect();
    assert_eq!(used, [Gait::Forward, Gait::Left]);
    let goal = w.goal.unwrap();
    assert!(goal.contains(&r.path.last().unwrap().body_mm));
}

#[test]
fn in_the_dead_end_the_robot_backs_away_and_keeps_its_distance() {
    let set = tables_for(&Policy::fixed_order());
    let w = world("dead-end");
    let r = sim::simulate(&one_sensor_robot(), &w, &set, Policy::fixed_order()).unwrap();
    assert!(r.gaits_used.contains(&Gait::Backward), "{:?}", r.gaits_used);
    assert!(r.path.iter().all(|p| p.clearance_mm > 0.0));
    let stride_cm = f64::from(set.gait(Gait::Forward).unwrap().stride_um) / 10_000.0;
    let closest = r.min_sensor_distance_cm.unwrap();
    assert!(
        closest >= Policy::fixed_order().threshold_cm - stride_cm,
        "closest {closest} cm, stride {stride_cm} cm"
    );
    assert_eq!(r.outcome, Outcome::Stopped);
    // docs/controller.md: stopped after 157.2 s, 7860 frames, the sensor's
    // closest 23.5 cm, the footprint's 88.6 mm from the end wall.
    assert_eq!(
        (r.run.end_us as f64 / 1e5).round(),
        1572.0,
        "{} us",
        r.run.end_us
    );
    assert_eq!(r.run.frames, 7860);
    assert!((closest - 23.5).abs() < 0.05, "{closest}");
    let (clearance, name) = r.min_clearance_mm.clone().unwrap();
    assert!((clearance - 88.6).abs() < 0.05, "{clearance}");
    assert_eq!(name, "end wall");
}

#[test]
fn bad_world_files_name_the_line() {
    let good = std::fs::read_to_string(root().join("worlds/corridor.yaml")).unwrap();
    let cases = [
        (
            good.replace("time_limit_s: 900", "time_limit_s: -1"),
            "time_limit_s must be above 0",
        ),
        (
            good.replace("min_mm: [1300, -450]", "min_mm: [1700, -450]"),
            "box: min_mm must be below max_mm",
        ),
        (
            good.replace("name: corridor", "name: corridor\nwind: 3"),
            "unknown field",
        ),
        (
            good.replace("x_mm: 0,", "x_mm: .nan,"),
            "start.x_mm must be a finite number",
        ),
    ];
    for (text, expected) in cases {
        let e = sim::world::load_str(&text, Path::new("w.yaml"))
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("w.yaml:"), "{e}");
        assert!(e.contains(expected), "{e}");
    }
}

/// Duration of a table of the shipped set (µs).
fn table_us(t: &spider_kit::runtime::LoadedTable) -> u64 {
    u64::from(t.frame_period_us) * t.frame_count() as u64
}

/// The times (µs) of the gait changes and the stop, with their gaits.
fn changes(events: &[Event]) -> Vec<(u64, &'static str)> {
    events
        .iter()
        .filter_map(|e| match e {
            Event::Gait { time_ms, to, .. } => Some(((time_ms * 1000.0).round() as u64, *to)),
            Event::Stop { time_ms, .. } => Some(((time_ms * 1000.0).round() as u64, "stop")),
            _ => None,
        })
        .collect()
}

/// Always blocked: the policy's steps walk exactly their cycles (left 5,
/// right 8, backward 3), each after its transition, then the controller
/// stops.
#[test]
fn each_avoidance_step_walks_exactly_its_cycles() {
    let set = tables();
    let p = Policy::fixed_order();
    assert_eq!(
        p.avoid
            .iter()
            .map(|s| (s.gait, s.cycles))
            .collect::<Vec<_>>(),
        [(Gait::Left, 5), (Gait::Right, 8), (Gait::Backward, 3)]
    );
    let cycle = |g: Gait| table_us(set.gait(g).unwrap());
    let via = |a: Gait, b: Gait| table_us(set.transition(a, b).unwrap());
    let end_ms = 400_000;
    let trace = format!("time_ms,distance_cm,smoke,temperature_c\n0,10,0,20\n{end_ms},10,0,20\n");
    let r = replay(&trace, p);
    let c = changes(&r.events);
    let t1 = cycle(Gait::Forward);
    let t2 = t1 + via(Gait::Forward, Gait::Left) + 5 * cycle(Gait::Left);
    let t3 = t2 + via(Gait::Left, Gait::Right) + 8 * cycle(Gait::Right);
    let t4 = t3 + via(Gait::Right, Gait::Backward) + 3 * cycle(Gait::Backward);
    assert_eq!(
        c,
        [(t1, "left"), (t2, "right"), (t3, "backward"), (t4, "stop")],
        "{:#?}",
        r.events
    );
    assert!(r.summary.stopped);
}

/// Clear from the start of the second left cycle: the cycle that saw the
/// obstacle does not count, then the clear one and `after_clear_cycles` (2)
/// more, and forward resumes after four left cycles.
#[test]
fn an_avoidance_step_ends_after_clear_and_after_clear_cycles_more() {
    let set = tables();
    let p = Policy::fixed_order();
    assert_eq!(p.after_clear_cycles, 2);
    let left = table_us(set.gait(Gait::Left).unwrap());
    let t1 = table_us(set.gait(Gait::Forward).unwrap());
    let enter = table_us(set.transition(Gait::Forward, Gait::Left).unwrap());
    let clear_at = t1 + enter + left;
    let trace = format!(
        "time_ms,distance_cm,smoke,temperature_c\n0,10,0,20\n{}.{:03},,0,20\n{},,0,20\n",
        clear_at / 1000,
        clear_at % 1000,
        (clear_at + 10 * left) / 1000
    );
    let r = replay(&trace, p);
    let c = changes(&r.events);
    assert_eq!(c[0], (t1, "left"));
    assert_eq!(c[1], (t1 + enter + 4 * left, "forward"), "{:#?}", r.events);
    let reason = r
        .events
        .iter()
        .find_map(|e| match e {
            Event::Gait {
                to: "forward",
                reason,
                ..
            } => Some(reason.clone()),
            _ => None,
        })
        .unwrap();
    assert_eq!(
        reason,
        "path clear; walked 2 more cycles of left after it cleared"
    );
}

#[test]
fn the_leds_light_exactly_the_running_gait() {
    use spider_kit::runtime::Leds;
    let gaits = [Gait::Forward, Gait::Backward, Gait::Left, Gait::Right];
    for g in gaits {
        let l = Leds::showing(Some(g));
        let lit = [l.forward, l.backward, l.left, l.right];
        let want = gaits.map(|h| h == g);
        assert_eq!(lit, want, "{g:?}");
    }
    let dark = Leds::showing(None);
    assert_eq!(
        [dark.forward, dark.backward, dark.left, dark.right],
        [false; 4]
    );
}

#[test]
fn the_controller_keeps_the_policy_it_was_given() {
    let tables = tables();
    let policy = Policy {
        threshold_cm: 41.5,
        clear_cm: 47.0,
        after_clear_cycles: 2,
        episode_cycles: 5,
        temperature_period_ms: 1234,
        ..Policy::fixed_order()
    };
    let controller = Controller::new(&tables, policy.clone()).unwrap();
    assert_eq!(controller.policy(), &policy);
}

#[test]
fn a_policy_file_is_read_field_by_field() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("policy.yaml");
    std::fs::write(
        &path,
        "obstacle:\n  threshold_cm: 25\n  clear_cm: 35.5\navoid:\n  - {gait: right, cycles: 4, until_clear: false}\n  - {gait: backward, cycles: 1, until_clear: true}\nafter_clear_cycles: 5\nepisode_cycles: 7\nmonitor:\n  temperature_period_ms: 250\n",
    )
    .unwrap();
    let p = policy::load(&path).unwrap();
    assert_eq!(
        (
            p.threshold_cm,
            p.clear_cm,
            p.after_clear_cycles,
            p.episode_cycles,
            p.temperature_period_ms
        ),
        (25.0, 35.5, 5, 7, 250)
    );
    let steps: Vec<(Gait, u32, bool)> = p
        .avoid
        .iter()
        .map(|s| (s.gait, s.cycles, s.until_clear))
        .collect();
    assert_eq!(steps, [(Gait::Right, 4, false), (Gait::Backward, 1, true)]);
    assert_eq!(p.gaits(), vec![Gait::Forward, Gait::Right, Gait::Backward]);
}

/// The times and targets of the controller's gait changes in a replay of
/// `trace` under `policy`.
fn changes_of(trace: &str, policy: Policy) -> Vec<(f64, &'static str, &'static str)> {
    gait_changes(&replay(trace, policy).events)
}

#[test]
fn a_reading_exactly_at_the_clear_distance_is_not_clear() {
    // Blocked for 2 s, then a reading that stays at (or just beyond) the
    // clear distance: at it the avoidance step goes on, beyond it the robot
    // turns back to forward.
    let policy = Policy {
        clear_cm: 40.0,
        ..Policy::fixed_order()
    };
    let trace = |d: &str| {
        trace_csv(150_000, 100, |t| {
            let v = if t < 2_000 { "25" } else { d };
            (v.to_string(), 0, 24.0)
        })
    };
    let at = changes_of(&trace("40"), policy.clone());
    let beyond = changes_of(&trace("40.5"), policy);
    assert_eq!(at[0].2, "left", "{at:?}");
    assert_eq!(beyond[0].2, "left", "{beyond:?}");
    assert!(at.iter().all(|c| c.2 != "forward"), "{at:?}");
    assert!(beyond.iter().any(|c| c.2 == "forward"), "{beyond:?}");
}

#[test]
fn an_episode_ends_after_its_clear_forward_cycles() {
    let policy = Policy::fixed_order();
    let cycle_ms = forward_cycle_us() as f64 / 1000.0;
    // One obstacle: the robot sidesteps left, then walks forward again.
    let one = trace_csv(300_000, 100, |t| {
        (if t < 2_000 { "25" } else { "200" }.to_string(), 0, 24.0)
    });
    let back = changes_of(&one, policy.clone())
        .iter()
        .find(|c| c.2 == "forward")
        .map(|c| c.0)
        .expect("back to forward");
    // A second obstacle `after_ms` after the return to forward: the step
    // that follows says whether the episode was still open.
    let second = |after_ms: f64| {
        let from = (back + after_ms) as u64 / 100 * 100;
        let trace = trace_csv(from + 60_000, 100, |t| {
            let blocked = t < 2_000 || (from..from + 2_000).contains(&t);
            (if blocked { "25" } else { "200" }.to_string(), 0, 24.0)
        });
        let c = changes_of(&trace, policy.clone());
        let i = c
            .iter()
            .position(|c| c.2 == "forward")
            .expect("back to forward");
        c.get(i + 1).map(|c| c.2).unwrap_or("none")
    };
    let within = f64::from(policy.episode_cycles - 1) * cycle_ms;
    let after = f64::from(policy.episode_cycles + 1) * cycle_ms;
    assert_eq!(second(0.5 * cycle_ms), "right");
    assert_eq!(second(within), "right");
    assert_eq!(second(after), "left");
}

#[test]
fn a_transition_table_that_does_not_bring_the_body_back_is_refused() {
    let path = tables_dir().join("transitions/forward-to-left.bin");
    let bytes = std::fs::read(&path).unwrap();
    let id = binary::transition_id(1, 3);
    assert_eq!(binary::decode(&bytes).unwrap().header.gait_id, id);
    // As exported it loads; its last frame is 1 mm off its start, it does not.
    assert!(spider_kit::runtime::LoadedTable::from_bytes(&bytes, &path, id).is_ok());
    let out = reencoded(&bytes, |_, records| {
        if let Some(last) = records.last_mut() {
            last.body_um[0] += 1000;
        }
    });
    let e = spider_kit::runtime::LoadedTable::from_bytes(&out, &path, id).unwrap_err();
    assert!(
        e.to_string()
            .contains("a transition must end with the body where it started"),
        "{e}"
    );
}

#[test]
fn a_loaded_table_plays_its_own_pulses_through_the_player_interface() {
    use spider_kit::spider_table::Table as _;
    let set = tables();
    for t in set.all() {
        assert_eq!(t.frame_count(), t.pulses_us.len());
        assert_eq!(t.frame_period_us(), t.frame_period_us);
        for k in [0, t.pulses_us.len() / 2, t.pulses_us.len() - 1] {
            assert_eq!(
                spider_kit::spider_table::Table::pulses_us(t, k),
                Some(t.pulses_us[k])
            );
            assert_eq!(t.record(k), Some(t.records[k]));
        }
        assert_eq!(
            spider_kit::spider_table::Table::pulses_us(t, t.pulses_us.len()),
            None
        );
    }
}

#[test]
fn a_table_set_with_two_channel_maps_is_refused() {
    let gaits = Policy::fixed_order().gaits();
    let dir = copy_of_tables();
    let file = dir.path().join("left.bin");
    let bytes = std::fs::read(&file).unwrap();
    let out = reencoded(&bytes, |channels, _| channels.swap(0, 1));
    std::fs::write(&file, out).unwrap();
    let e = TableSet::load(dir.path(), &gaits).unwrap_err();
    assert!(matches!(e, TableError::ChannelMap { .. }), "{e}");
    assert!(e.to_string().contains("left.bin"), "{e}");
}

/// A binary table decoded and encoded again, its channel map and frame
/// records changed by `edit` first (a valid file with a new CRC).
fn reencoded(
    bytes: &[u8],
    edit: impl FnOnce(&mut [u8; JOINTS], &mut Vec<binary::FrameRecord>),
) -> Vec<u8> {
    let view = binary::decode(bytes).unwrap();
    let h = view.header;
    let n = h.frame_count as usize;
    let values: Vec<[i32; JOINTS]> = (0..n).map(|k| view.frame(k).unwrap()).collect();
    let mut records: Vec<_> = (0..n).map(|k| view.record(k).unwrap()).collect();
    let mut channels = h.channels;
    edit(&mut channels, &mut records);
    let header = binary::EncodeHeader {
        gait_id: h.gait_id,
        name: h.name_str(),
        units: h.units,
        frame_period_us: h.frame_period_us,
        stride_um: h.stride_um,
        turn_urad: 0,
        channels,
    };
    let mut out = vec![0; binary::encoded_len(n, true)];
    binary::encode_into(&header, &values, Some(&records), &mut out).unwrap();
    out
}

/// The steering policy's choice from two rangers angled apart: toward the
/// side that reads farther (no echo is farthest), backing off when both
/// are close, and on a tie toward the course or else the preferred side; a
/// robot with one sensor straight ahead always takes the preferred side.
#[test]
fn the_steering_policy_turns_toward_the_freer_side() {
    use spider_kit::robot::SensorSide::{Ahead, Left, Right};
    use spider_kit::runtime::Ranges;
    use spider_kit::runtime::policy::Side;
    let st = Policy::steering().steer.unwrap();
    let two = |l: Option<f64>, r: Option<f64>| Ranges::new(&[(Left, l), (Right, r)]);
    let gait = |r: Ranges, course: Option<Side>| st.respond(&r, course).gait;
    assert_eq!(gait(two(Some(29.0), Some(80.0)), None), Gait::TurnRight);
    assert_eq!(gait(two(Some(80.0), Some(29.0)), None), Gait::TurnLeft);
    assert_eq!(gait(two(None, Some(29.0)), None), Gait::TurnLeft);
    assert_eq!(gait(two(Some(29.0), None), None), Gait::TurnRight);
    // A tie: toward the course when off it, else the preferred side (left).
    assert_eq!(gait(two(Some(28.0), Some(28.0)), None), Gait::TurnLeft);
    assert_eq!(
        gait(two(Some(28.0), Some(28.0)), Some(Side::Right)),
        Gait::TurnRight
    );
    // A clear preference beats the course.
    assert_eq!(
        gait(two(Some(28.0), Some(90.0)), Some(Side::Left)),
        Gait::TurnRight
    );
    // Both sides at 25 cm or closer: back off, for exactly its cycles.
    let back = st.respond(&two(Some(25.0), Some(12.0)), None);
    assert_eq!(
        (back.gait, back.cycles, back.until_clear),
        (Gait::Backward, 2, false)
    );
    assert_eq!(gait(two(Some(25.1), Some(12.0)), None), Gait::TurnLeft);
    // One sensor straight ahead counts for both sides: never a preference.
    assert_eq!(gait(Ranges::ahead(Some(29.0)), None), Gait::TurnLeft);
    assert_eq!(gait(Ranges::ahead(Some(20.0)), None), Gait::Backward);
    // An ahead sensor among side ones counts on both sides.
    let three = Ranges::new(&[(Left, Some(90.0)), (Ahead, Some(29.0)), (Right, None)]);
    assert_eq!(three.nearest_on_cm(Left), Some(29.0));
    assert_eq!(three.nearest_on_cm(Right), Some(29.0));
    assert_eq!(three.nearest_cm(), Some(29.0));
    // Strafing instead of turning.
    let strafe = spider_kit::runtime::policy::Steer {
        response: spider_kit::runtime::policy::Response::Strafe,
        ..st
    };
    assert_eq!(
        strafe.respond(&two(Some(29.0), None), None).gait,
        Gait::Right
    );
    assert_eq!(strafe.gaits(), [Gait::Left, Gait::Right, Gait::Backward]);
}

/// A trace with one distance column per sensor of the robot file; the
/// one-sensor trace stays valid with the two-sensor robot; a column the
/// robot has no sensor for is an error naming the columns it needs.
#[test]
fn traces_have_one_distance_column_per_sensor() {
    let robot = shipped_robot();
    let sensors = &robot.sensors.ultrasonic;
    assert_eq!(
        sensors.iter().map(|s| s.name.as_str()).collect::<Vec<_>>(),
        ["left", "right"]
    );
    let text = "time_ms,distance_left_cm,distance_right_cm,smoke,temperature_c\n0,,45.5,0,20\n100,29,inf,1,21\n";
    let t = Trace::from_reader(text.as_bytes(), Path::new("t.csv"), sensors).unwrap();
    assert_eq!(t.readings[0].ranges.distances_cm(), [None, Some(45.5)]);
    assert_eq!(t.readings[1].ranges.distances_cm(), [Some(29.0), None]);
    assert_eq!(t.readings[1].distance_cm(), Some(29.0));
    assert!(t.readings[1].smoke);
    let one = "time_ms,distance_cm,smoke,temperature_c\n0,31,0,20\n";
    let t = Trace::from_reader(one.as_bytes(), Path::new("t.csv"), sensors).unwrap();
    assert_eq!(t.readings[0].ranges.distances_cm(), [Some(31.0)]);
    let cases = [
        (
            "time_ms,distance_left_cm,smoke,temperature_c\n0,1,0,20\n",
            "t.csv:1: the header has no column 'distance_right_cm'; a trace of the robot's 2 sensors (or a one-sensor trace with distance_cm) needs the columns time_ms,distance_left_cm,distance_right_cm,smoke,temperature_c",
        ),
        (
            "time_ms,distance_left_cm,distance_right_cm,smoke,temperature_c\n0,1,-2,0,20\n",
            "t.csv:2: distance_right_cm must be >= 0, got -2",
        ),
    ];
    for (text, expected) in cases {
        let e = Trace::from_reader(text.as_bytes(), Path::new("t.csv"), sensors)
            .unwrap_err()
            .to_string();
        assert_eq!(e, expected);
    }
}

/// The L-shaped corridor (worlds/corner.yaml) needs a turn: the steering
/// policy turns left into the second leg (three cycles of 30 deg) and
/// reaches the goal; the fixed order strafes along the end wall, never
/// sees the way clear and runs into the south wall. docs/controller.md
/// reports these figures.
#[test]
fn the_corner_needs_a_turn_and_the_steering_policy_takes_it() {
    let set = tables_for(&Policy::steering());
    let w = world("corner");
    let r = sim::simulate(&shipped_robot(), &w, &set, Policy::steering()).unwrap();
    assert_eq!(r.outcome, Outcome::GoalReached, "{:?}", r.run);
    assert!(r.path.iter().all(|p| p.clearance_mm > 0.0));
    assert_eq!(
        (r.run.end_us as f64 / 1e5).round(),
        2396.0,
        "{} us",
        r.run.end_us
    );
    assert_eq!(r.run.frames, 11979);
    let (clearance, name) = r.min_clearance_mm.clone().unwrap();
    assert!((clearance - 74.6).abs() < 0.05, "{clearance}");
    assert_eq!(name, "east wall");
    let last = r.path.last().unwrap();
    assert!(
        (last.heading_rad.to_degrees() - 90.0).abs() < 1e-3,
        "{}",
        last.heading_rad
    );
    assert!(w.goal.unwrap().contains(&last.body_mm));
    let used: Vec<Gait> = r.gaits_used.iter().copied().collect();
    assert_eq!(used, [Gait::Forward, Gait::Backward, Gait::TurnLeft]);
    // The heading moves only while a turn table plays, and every turning
    // cycle turns the body by the table's turn per cycle.
    let turn = f64::from(set.gait(Gait::TurnLeft).unwrap().turn_urad) * 1e-6;
    assert!((turn.to_degrees() - 30.0).abs() < 1e-4, "{turn}");
    for p in r.path.windows(2) {
        if p[1].heading_rad != p[0].heading_rad {
            assert!(
                matches!(
                    p[1].table,
                    spider_kit::runtime::TableId::Gait(Gait::TurnLeft)
                ),
                "{:?}",
                p[1].table
            );
        }
    }
    let fixed_set = tables_for(&Policy::fixed_order());
    let fixed = sim::simulate(&shipped_robot(), &w, &fixed_set, Policy::fixed_order()).unwrap();
    assert_eq!(
        fixed.outcome,
        Outcome::Collision {
            obstacle: "south wall".to_string()
        }
    );
    assert!(fixed.path.iter().all(|p| p.heading_rad == 0.0));
}

/// The steering policy in the two older worlds (docs/controller.md): round
/// the box and back on course to the corridor's goal; in the dead end it
/// turns, backs off and wanders until the time limit without touching a
/// wall.
#[test]
fn the_steering_policy_in_the_corridor_and_the_dead_end() {
    let set = tables_for(&Policy::steering());
    let r = sim::simulate(
        &shipped_robot(),
        &world("corridor"),
        &set,
        Policy::steering(),
    )
    .unwrap();
    assert_eq!(r.outcome, Outcome::GoalReached, "{:?}", r.run);
    assert_eq!(
        (r.run.end_us as f64 / 1e5).round(),
        3559.0,
        "{} us",
        r.run.end_us
    );
    let (clearance, _) = r.min_clearance_mm.clone().unwrap();
    assert!((clearance - 44.0).abs() < 0.05, "{clearance}");
    assert!(r.path.last().unwrap().heading_rad.abs() < 1e-9);
    let r = sim::simulate(
        &shipped_robot(),
        &world("dead-end"),
        &set,
        Policy::steering(),
    )
    .unwrap();
    assert_eq!(r.outcome, Outcome::TimeLimit);
    assert!(r.path.iter().all(|p| p.clearance_mm > 0.0));
    let (clearance, _) = r.min_clearance_mm.clone().unwrap();
    assert!((clearance - 32.0).abs() < 0.05, "{clearance}");
}

/// Replayed with the shipped robot's two sensors, the steering policy turns
/// away from the side that sees the obstacle: an obstacle at 28 cm on the
/// left only turns it right, on the right only left; both sides at 20 cm
/// back it off first. The fixed order side-steps left in every case.
#[test]
fn a_two_sensor_trace_steers_away_from_the_side_that_sees_the_obstacle() {
    let robot = shipped_robot();
    let sensors = &robot.sensors.ultrasonic;
    let trace = |left: &str, right: &str| {
        let mut s =
            String::from("time_ms,distance_left_cm,distance_right_cm,smoke,temperature_c\n");
        for t in (0..=30_000).step_by(100) {
            let (l, r) = if (1_000..8_000).contains(&t) {
                (left, right)
            } else {
                ("", "")
            };
            s.push_str(&format!("{t},{l},{r},0,20\n"));
        }
        s
    };
    let first_change = |t: &str, p: Policy| {
        let r = replay_with(t, p, sensors);
        gait_changes(&r.events).first().map(|c| c.2)
    };
    assert_eq!(
        first_change(&trace("28", "150"), Policy::steering()),
        Some("turn-right")
    );
    assert_eq!(
        first_change(&trace("150", "28"), Policy::steering()),
        Some("turn-left")
    );
    assert_eq!(
        first_change(&trace("", "28"), Policy::steering()),
        Some("turn-left")
    );
    assert_eq!(
        first_change(&trace("20", "20"), Policy::steering()),
        Some("backward")
    );
    assert_eq!(
        first_change(&trace("28", "150"), Policy::fixed_order()),
        Some("left")
    );
    assert_eq!(
        first_change(&trace("150", "28"), Policy::fixed_order()),
        Some("left")
    );
}
