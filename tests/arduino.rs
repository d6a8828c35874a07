//! The Arduino Uno player of the compact tables
//! (examples/arduino/spider_player) against the tables it plays.
//!
//! Exports the shipped gaits and transitions as compact tables
//! (`keys-h,keys-bin`, plus `bin` for the reference controller), runs
//! `scripts/arduino.sh` (the sketch built with the Arduino AVR core, its
//! size, the simulation build run in simavr, the player core for a
//! Cortex-M4), then checks the simulation's UART output:
//!
//! - every frame line (`F table frame v0..v11`) holds exactly the 12 values
//!   that `spider_table::keys::decode` of that table's `.keys.bin` gives;
//! - every pulse that reached the emulated PCA9685 over I2C (the harness's
//!   `P` line after each frame) is `round(us · 4096 / 20000)` counts on the
//!   joint's channel, and the chip was set up for 50 Hz;
//! - the order of the frames follows the playing rules (consecutive frames,
//!   a gait left only after its last frame, through its transition played
//!   whole, the next gait from frame 0), with at least two gait changes;
//! - it is exactly the sequence that the reference controller
//!   (`spider_kit::runtime::Controller` with robots/controller-fixed.yaml)
//!   plays for the same scripted sensor readings;
//! - the start-up ramp ends in forward's start pose, the firmware's
//!   longest player step fits the time it keeps for it and, with the I2C
//!   write, the frame period on a 16 MHz Uno, and the stack stays at least
//!   256 bytes away from the static data.
//!
//! `SPIDER_ARDUINO=skip` skips it; otherwise missing tools are a failure
//! (scripts/arduino.sh installs them with apt-get).

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::process::Command;

use spider_kit::runtime::{self, Controller, Event, Gait, Ranges, Reading, TableId, TableSet};
use spider_kit::spider_table::keys;

const JOINTS: usize = 12;
/// The sketch's start-up ramp: from 1500 µs to forward's last frame in 100
/// steps (START_US, START_STEPS in spider_player.ino).
const START_US: i32 = 1500;
const START_STEPS: i32 = 100;
/// The simulation build stops after this many gait cycles (SIM_CYCLES).
const SIM_CYCLES: usize = 11;

/// One `F` or `S` line and the PCA9685 outputs printed after it.
#[derive(Debug, Clone)]
struct Sent {
    line: usize,
    /// Table id and frame (`F`), or 0 and the ramp step (`S`).
    table: u16,
    frame: usize,
    values: [i32; JOINTS],
    /// (LEDn_ON, LEDn_OFF) of the 16 channels.
    outputs: [(u16, u16); 16],
}

#[derive(Debug, Default)]
struct Run {
    ramp: Vec<Sent>,
    frames: Vec<Sent>,
    /// Longest player step, longest I2C frame write, the sketch's reserve (µs).
    timing: Option<(u64, u64, u64)>,
    /// SRAM bytes of static data, and bytes above them the stack never used.
    memory: Option<(u64, u64)>,
    /// The harness's PCA9685 summary: key=value pairs.
    pca: HashMap<String, String>,
    ended: bool,
}

fn numbers<T: std::str::FromStr>(fields: &[&str], line: usize) -> Vec<T> {
    fields
        .iter()
        .map(|f| {
            f.parse()
                .unwrap_or_else(|_| panic!("UART line {line}: '{f}' is not a number"))
        })
        .collect()
}

/// Parses the UART output of the simulation build (the line format is in
/// the header comment of spider_player.ino and uart_dump.c).
fn parse_run(text: &str) -> Result<Run, String> {
    let mut run = Run::default();
    let lines: Vec<&str> = text.lines().collect();
    let mut i = 0;
    while i < lines.len() {
        let n = i + 1;
        let line = lines[i];
        let fields: Vec<&str> = line.split_whitespace().collect();
        i += 1;
        match fields.first().copied() {
            None => {}
            Some(f) if f.starts_with('#') => {}
            Some("F") | Some("S") => {
                let ramp = fields[0] == "S";
                let want = if ramp { 2 + JOINTS } else { 3 + JOINTS };
                if fields.len() != want {
                    return Err(format!(
                        "line {n}: {} fields, expected {want}: {line}",
                        fields.len()
                    ));
                }
                let head: Vec<usize> = numbers(&fields[1..want - JOINTS], n);
                let values: Vec<i32> = numbers(&fields[want - JOINTS..], n);
                let (table, frame) = if ramp {
                    (0, head[0])
                } else {
                    (head[0] as u16, head[1])
                };
                let p = lines.get(i).copied().unwrap_or("");
                let pf: Vec<&str> = p.split_whitespace().collect();
                if pf.first() != Some(&"P") || pf.len() != 33 {
                    return Err(format!(
                        "line {}: expected the PCA9685's outputs after line {n}, got: {p}",
                        n + 1
                    ));
                }
                i += 1;
                let regs: Vec<u16> = numbers(&pf[1..], n + 1);
                let sent = Sent {
                    line: n,
                    table,
                    frame,
                    values: values.try_into().unwrap(),
                    outputs: std::array::from_fn(|c| (regs[2 * c], regs[2 * c + 1])),
                };
                if run.ended {
                    return Err(format!("line {n}: a frame after END"));
                }
                if ramp {
                    run.ramp.push(sent)
                } else {
                    run.frames.push(sent)
                }
            }
            Some("T") => {
                let t: Vec<u64> = numbers(&fields[1..], n);
                if t.len() != 3 {
                    return Err(format!("line {n}: a T line needs 3 numbers: {line}"));
                }
                run.timing = Some((t[0], t[1], t[2]));
            }
            Some("M") => {
                let m: Vec<u64> = numbers(&fields[1..], n);
                if m.len() != 2 {
                    return Err(format!("line {n}: an M line needs 2 numbers: {line}"));
                }
                run.memory = Some((m[0], m[1]));
            }
            Some("END") => run.ended = true,
            Some("PCA9685") => {
                for kv in &fields[1..] {
                    let (k, v) = kv.split_once('=').ok_or(format!("line {n}: {line}"))?;
                    run.pca.insert(k.to_string(), v.to_string());
                }
            }
            Some("ERROR") => return Err(format!("line {n}: the firmware failed: {line}")),
            Some(_) => return Err(format!("line {n}: unknown line: {line}")),
        }
    }
    Ok(run)
}

/// Gait names by binary id.
fn gait_name(id: u16) -> Option<&'static str> {
    Gait::ALL.into_iter().find(|g| g.id() == id).map(Gait::name)
}

/// The file name of a table id, relative to the export folder.
fn table_path(id: u16) -> Option<String> {
    if id > 255 {
        let (a, b) = (gait_name(id / 256)?, gait_name(id % 256)?);
        Some(format!("transitions/{a}-to-{b}"))
    } else {
        gait_name(id).map(str::to_string)
    }
}

fn table_label(id: u16) -> String {
    table_path(id).map_or(format!("table {id}"), |p| {
        p.trim_start_matches("transitions/").to_string()
    })
}

/// Checks that `seq` (table id, frame) follows the playing rules of
/// docs/table-format.md, given each table's frame count: starts at frame 0
/// of forward; within a table the frames are consecutive; a gait table
/// ends only after its last frame, then either loops (frame 0 again) or
/// plays the transition from it to another gait, from frame 0 to its last
/// frame, and then that gait from frame 0. Returns the gait changes.
fn check_sequence(seq: &[(u16, usize)], frames: &HashMap<u16, usize>) -> Result<usize, String> {
    let count = |id: u16| {
        frames
            .get(&id)
            .copied()
            .ok_or(format!("no frame count for {}", table_label(id)))
    };
    let Some(&first) = seq.first() else {
        return Err("no frame was sent".into());
    };
    if first != (1, 0) {
        return Err(format!(
            "the first frame is frame {} of {}, not frame 0 of forward",
            first.1,
            table_label(first.0)
        ));
    }
    let mut switches = 0;
    for (k, w) in seq.windows(2).enumerate() {
        let ((a, fa), (b, fb)) = (w[0], w[1]);
        let n = count(a)?;
        let at = format!(
            "frame {} of the run ({} frame {fa} -> {} frame {fb})",
            k + 1,
            table_label(a),
            table_label(b)
        );
        if fa >= n {
            return Err(format!("{at}: {} has {n} frames", table_label(a)));
        }
        if fa + 1 < n {
            if (b, fb) != (a, fa + 1) {
                return Err(format!(
                    "{at}: left before its last frame, or skipped a frame"
                ));
            }
            continue;
        }
        // `a` has played its last frame.
        if fb != 0 {
            return Err(format!("{at}: the next table must start at frame 0"));
        }
        if a > 255 {
            if b != a % 256 {
                return Err(format!(
                    "{at}: a transition must be followed by its target gait"
                ));
            }
        } else if b != a {
            if b / 256 != a || b % 256 == a || b % 256 == 0 || b < 256 {
                return Err(format!(
                    "{at}: a gait may only be followed by itself or a transition from it"
                ));
            }
            switches += 1;
        }
    }
    Ok(switches)
}

/// The simulation build's sensor script (sim_distance_cm in
/// spider_player.ino): an obstacle at 20 cm while frames 100..199 of the 3rd
/// and the 7th gait cycle are sent.
fn sim_distance_cm(cycles: usize, last: Option<(u16, usize)>) -> Option<f64> {
    match last {
        Some((table, frame))
            if table <= 255 && (cycles == 2 || cycles == 6) && (100..200).contains(&frame) =>
        {
            Some(20.0)
        }
        _ => None,
    }
}

/// The (table id, frame) sequence the reference controller plays for the
/// sensor script, `len` frames long.
fn reference_sequence(dir: &Path, len: usize) -> Vec<(u16, usize)> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let policy = runtime::policy::load(&root.join("robots/controller-fixed.yaml"))
        .expect("the fixed-order policy");
    let tables = TableSet::load(dir, &policy.gaits()).expect("the exported .bin tables");
    let mut controller = Controller::new(&tables, policy).expect("a controller");
    let mut log: Vec<Event> = Vec::new();
    let (mut t_us, mut cycles, mut last) = (0u64, 0usize, None);
    let mut seq = Vec::with_capacity(len);
    while seq.len() < len {
        let reading = Reading {
            ranges: Ranges::ahead(sim_distance_cm(cycles, last)),
            smoke: false,
            temperature_c: 20.0,
        };
        let Some(f) = controller
            .step(t_us, &reading, &mut log)
            .expect("a controller step")
        else {
            panic!(
                "the reference controller stopped after {} frames",
                seq.len()
            );
        };
        let id = match f.table {
            TableId::Gait(g) => g.id(),
            TableId::Transition(a, b) => 256 * a.id() + b.id(),
        };
        seq.push((id, f.frame));
        last = Some((id, f.frame));
        if id <= 255 && Some(f.frame + 1) == tables.gait(gait_of(id)).map(|t| t.frame_count()) {
            cycles += 1;
        }
        t_us += u64::from(f.period_us);
    }
    seq
}

fn gait_of(id: u16) -> Gait {
    Gait::ALL
        .into_iter()
        .find(|g| g.id() == id)
        .expect("a gait id")
}

/// round(us · 4096 / 20000), halves up: pulse_ticks in spider_player.ino.
fn pulse_ticks(us: i32) -> u16 {
    ((us as u32 * 4096 + 10_000) / 20_000).min(4095) as u16
}

fn check_outputs(s: &Sent, channels: &[u8; JOINTS]) -> Result<(), String> {
    let what = |c: usize| format!("UART line {}: channel {c}", s.line);
    for c in 0..16 {
        let (on, off) = s.outputs[c];
        match channels.iter().position(|&ch| usize::from(ch) == c) {
            Some(j) => {
                let want = pulse_ticks(s.values[j]);
                if on != 0 || off != want {
                    return Err(format!(
                        "{}: ON {on}, OFF {off}; the joint's {} us need ON 0, OFF {want}",
                        what(c),
                        s.values[j]
                    ));
                }
            }
            // Never written: full off, as at power-on.
            None if (on, off) != (0, 4096) => {
                return Err(format!(
                    "{}: no joint uses it, yet ON {on} OFF {off}",
                    what(c)
                ));
            }
            None => {}
        }
    }
    Ok(())
}

fn run_checks(dir: &Path, text: &str) {
    let run = parse_run(text).unwrap_or_else(|e| panic!("simulation output: {e}"));
    assert!(run.ended, "the simulation did not print END");

    // Every table the run played, decoded by the reference decoder.
    let mut decoded: HashMap<u16, Vec<[i32; JOINTS]>> = HashMap::new();
    let mut channels: Option<[u8; JOINTS]> = None;
    let mut ids: Vec<u16> = run.frames.iter().map(|s| s.table).collect();
    ids.push(1);
    ids.sort_unstable();
    ids.dedup();
    for &id in &ids {
        let rel =
            table_path(id).unwrap_or_else(|| panic!("the run played an unknown table id {id}"));
        let path: PathBuf = dir.join(format!("{rel}.keys.bin"));
        let bytes = std::fs::read(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let view = keys::decode(&bytes).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        assert_eq!(view.header.gait_id, id, "{}: gait id", path.display());
        let map = *channels.get_or_insert(view.header.channels);
        assert_eq!(
            view.header.channels,
            map,
            "{}: the channel map differs from forward's",
            path.display()
        );
        let n = view.header.frame_count as usize;
        let frames = (0..n)
            .map(|f| view.frame(f).expect("a frame of the table"))
            .collect();
        decoded.insert(id, frames);
    }
    let channels = channels.unwrap();

    // The start-up ramp: from the servo centres to forward's last frame.
    let target = *decoded[&1].last().unwrap();
    assert_eq!(run.ramp.len(), START_STEPS as usize + 1, "start-up steps");
    for (k, s) in run.ramp.iter().enumerate() {
        assert_eq!(s.frame, k, "UART line {}: ramp step", s.line);
        let want: [i32; JOINTS] =
            std::array::from_fn(|j| START_US + (target[j] - START_US) * k as i32 / START_STEPS);
        assert_eq!(s.values, want, "UART line {}: ramp step {k}", s.line);
        check_outputs(s, &channels).unwrap_or_else(|e| panic!("{e}"));
    }

    // Every frame: the decoder's values, and the same pulses over I2C.
    for s in &run.frames {
        let table = &decoded[&s.table];
        let want = table.get(s.frame).unwrap_or_else(|| {
            panic!(
                "UART line {}: {} has no frame {}",
                s.line,
                table_label(s.table),
                s.frame
            )
        });
        assert_eq!(
            &s.values,
            want,
            "UART line {}: frame {} of {}: the firmware sent these pulses, the decoder gives those",
            s.line,
            s.frame,
            table_label(s.table)
        );
        check_outputs(s, &channels).unwrap_or_else(|e| panic!("{e}"));
    }

    // The order of the frames.
    let seq: Vec<(u16, usize)> = run.frames.iter().map(|s| (s.table, s.frame)).collect();
    let counts: HashMap<u16, usize> = decoded.iter().map(|(&id, f)| (id, f.len())).collect();
    let switches =
        check_sequence(&seq, &counts).unwrap_or_else(|e| panic!("illegal frame order: {e}"));
    assert!(
        switches >= 2,
        "the run changed gait {switches} times; it must exercise at least 2 changes"
    );
    let cycles = seq
        .iter()
        .filter(|&&(id, f)| id <= 255 && f + 1 == counts[&id])
        .count();
    assert_eq!(cycles, SIM_CYCLES, "gait cycles played");

    // The same sequence as the reference controller's for the same readings.
    let reference = reference_sequence(dir, seq.len());
    if let Some(k) = (0..seq.len()).find(|&k| seq[k] != reference[k]) {
        panic!(
            "frame {k} of the run: the firmware played {} frame {}, the reference controller {} frame {}",
            table_label(seq[k].0),
            seq[k].1,
            table_label(reference[k].0),
            reference[k].1
        );
    }

    // The Uno keeps up: the longest player step fits the time the sketch
    // keeps for it, and a step plus the I2C write fit a frame period.
    let (step_us, i2c_us, reserve_us) = run.timing.expect("the T line");
    assert!(
        step_us <= reserve_us,
        "the longest player step took {step_us} us, more than the sketch's STEP_RESERVE_US {reserve_us}"
    );
    let period = decoded
        .keys()
        .map(|&id| table_period_us(dir, id))
        .min()
        .unwrap();
    assert!(
        step_us + i2c_us < u64::from(period),
        "a frame takes {step_us} + {i2c_us} us on the Uno, more than the frame period {period} us"
    );

    // The stack never came close to the static data.
    let (_, never_used) = run.memory.expect("the M line");
    assert!(
        never_used >= 256,
        "the stack came within {never_used} bytes of the static data (at least 256 must stay free)"
    );

    // The PCA9685 was set up for 50 Hz and answered every write.
    assert_eq!(
        run.pca.get("prescale").map(String::as_str),
        Some("121"),
        "PCA9685 PRE_SCALE"
    );
    assert_eq!(
        run.pca.get("nacks").map(String::as_str),
        Some("0"),
        "I2C writes to another address"
    );
    let mode1 = u8::from_str_radix(run.pca["mode1"].trim_start_matches("0x"), 16).unwrap();
    assert!(
        mode1 & 0x10 == 0 && mode1 & 0x20 != 0,
        "PCA9685 MODE1 0x{mode1:02x}: awake, auto-increment"
    );
}

fn table_period_us(dir: &Path, id: u16) -> u32 {
    let path = dir.join(format!("{}.keys.bin", table_path(id).unwrap()));
    let bytes = std::fs::read(&path).unwrap();
    keys::decode(&bytes).unwrap().header.frame_period_us
}

#[test]
fn the_arduino_player_sends_the_tables_pulses_in_a_legal_order() {
    if std::env::var("SPIDER_ARDUINO").as_deref() == Ok("skip") {
        eprintln!("SPIDER_ARDUINO=skip: the Arduino player is not tested");
        return;
    }
    let exe = env!("CARGO_BIN_EXE_spider-gait");
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("tables");
    let out = Command::new(exe)
        .current_dir(root)
        .args([
            "export",
            "--format",
            "keys-h,keys-bin,bin",
            "--no-plots",
            "--quiet",
            "--out",
        ])
        .arg(&dir)
        .output()
        .expect("spider-gait runs");
    assert!(
        out.status.success(),
        "spider-gait export failed: {}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );

    let uart = tmp.path().join("uart.txt");
    let work = Path::new(env!("CARGO_TARGET_TMPDIR")).join("arduino");
    let out = Command::new("bash")
        .arg(root.join("scripts/arduino.sh"))
        .arg(&dir)
        .arg(&uart)
        .env("SPIDER_ARDUINO_WORK", &work)
        .output()
        .expect("bash runs");
    let log = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    eprintln!("{log}");
    assert!(out.status.success(), "scripts/arduino.sh failed:\n{log}");

    let text = std::fs::read_to_string(&uart).unwrap();
    run_checks(&dir, &text);
}

// The checks themselves, on made-up runs.

fn counts() -> HashMap<u16, usize> {
    HashMap::from([(1, 3), (3, 2), (259, 2), (769, 1)])
}

fn seq_of(parts: &[(u16, std::ops::Range<usize>)]) -> Vec<(u16, usize)> {
    parts
        .iter()
        .flat_map(|(id, r)| r.clone().map(move |f| (*id, f)))
        .collect()
}

#[test]
fn a_legal_sequence_counts_its_gait_changes() {
    let s = seq_of(&[
        (1, 0..3),
        (1, 0..3),
        (259, 0..2),
        (3, 0..2),
        (3, 0..2),
        (769, 0..1),
        (1, 0..2),
    ]);
    assert_eq!(check_sequence(&s, &counts()), Ok(2));
    assert_eq!(
        check_sequence(&seq_of(&[(1, 0..3), (1, 0..3)]), &counts()),
        Ok(0)
    );
}

#[test]
fn illegal_sequences_are_refused() {
    let bad = [
        // starts elsewhere than forward's frame 0
        seq_of(&[(1, 1..3)]),
        seq_of(&[(3, 0..2)]),
        // skips a frame
        seq_of(&[(1, 0..1), (1, 2..3)]),
        // leaves forward before its last frame
        seq_of(&[(1, 0..2), (259, 0..2), (3, 0..2)]),
        // jumps to another gait without its transition
        seq_of(&[(1, 0..3), (3, 0..2)]),
        // a transition that does not start from the gait played
        seq_of(&[(1, 0..3), (769, 0..1)]),
        // leaves a transition before its last frame
        seq_of(&[(1, 0..3), (259, 0..1), (3, 0..2)]),
        // a transition followed by another gait than its target
        seq_of(&[(1, 0..3), (259, 0..2), (1, 0..3)]),
        // the next table not from frame 0
        seq_of(&[(1, 0..3), (259, 1..2)]),
        // a frame past the end
        seq_of(&[(1, 0..4)]),
    ];
    for s in bad {
        assert!(check_sequence(&s, &counts()).is_err(), "accepted {s:?}");
    }
}

#[test]
fn the_uart_output_parses() {
    let p = |v: u16| {
        format!(
            "P {}",
            (0..16)
                .map(|c| if c < 12 {
                    format!("0 {v}")
                } else {
                    "0 4096".into()
                })
                .collect::<Vec<_>>()
                .join(" ")
        )
    };
    let text = format!(
        "# comment\nS 0 1500 1500 1500 1500 1500 1500 1500 1500 1500 1500 1500 1500\n{}\nF 1 0 1 2 3 4 5 6 7 8 9 10 11 12\n{}\nT 10 20 30\nM 700 600\nEND\nPCA9685 mode1=0xa0 prescale=121 nacks=0\n",
        p(307),
        p(5)
    );
    let run = parse_run(&text).unwrap();
    assert_eq!(run.ramp.len(), 1);
    assert_eq!(run.frames.len(), 1);
    assert_eq!(run.frames[0].values[11], 12);
    assert_eq!(run.ramp[0].outputs[0], (0, 307));
    assert_eq!(run.ramp[0].outputs[15], (0, 4096));
    assert_eq!(run.timing, Some((10, 20, 30)));
    assert_eq!(run.memory, Some((700, 600)));
    assert!(run.ended);
    assert_eq!(run.pca["prescale"], "121");
    assert_eq!(pulse_ticks(1500), 307);
    assert_eq!(pulse_ticks(1000), 205);
    assert!(check_outputs(&run.ramp[0], &std::array::from_fn(|j| j as u8)).is_ok());
    assert!(check_outputs(&run.frames[0], &std::array::from_fn(|j| j as u8)).is_err());
    // A frame line without its outputs, and an error line, are refused.
    assert!(parse_run("F 1 0 1 2 3 4 5 6 7 8 9 10 11 12\nEND\n").is_err());
    assert!(parse_run("ERROR the player failed (code -2, table id 1)\n").is_err());
}
