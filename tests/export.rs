//! Exported lookup tables: round trips between formats, the C header
//! through a real C compiler, determinism, atomicity, budgets and servo
//! ranges. The binary loader against damaged input is tested in
//! crates/spider-table (on a table this file checks the exporter still
//! writes byte for byte).
//!
//! New export invariants go here; `spider-gait export`/`inspect` CLI
//! behaviour goes in tests/cli/export.rs.

use std::path::{Path, PathBuf};
use std::process::Command;

use spider_kit::export::{ExportOptions, Exported, Format, GaitSource, JobError, export};
use spider_kit::gait;
use spider_kit::robot::servo::angle_from_pulse_rad;
use spider_kit::robot::{self, Robot, RobotSource};
use spider_kit::spider_table::{ValueUnit as Units, decode};
use spider_kit::table::TableDocument;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn robot() -> Robot {
    robot::load(&root().join("robots/spider.yaml")).unwrap()
}

fn robot_source() -> RobotSource {
    robot::load_file(&root().join("robots/spider.yaml"))
        .unwrap()
        .1
}

fn shipped() -> Vec<GaitSource> {
    ["backward", "forward", "left", "right"]
        .iter()
        .map(|n| {
            let path = root().join("gaits").join(format!("{n}.yaml"));
            GaitSource {
                spec: gait::load(&path).unwrap(),
                path,
            }
        })
        .collect()
}

fn options(out: &Path, units: Units) -> ExportOptions {
    ExportOptions {
        // Transition tables have their own tests (tests/runtime.rs).
        transitions: false,
        units,
        ..ExportOptions::new(out, Format::ALL.to_vec())
    }
}

fn run(out: &Path, units: Units, gaits: &[GaitSource]) -> Result<Exported, JobError> {
    export(
        &robot(),
        &robot_source(),
        gaits,
        &options(out, units),
        &mut |_| {},
    )
}

/// The joint columns of an exported CSV, parsed back into integers in the
/// table's units (µs, 0.01°, 1e-4 rad).
fn csv_integers(path: &Path, units: Units) -> Vec<[i32; 12]> {
    let mut rdr = csv::Reader::from_path(path).unwrap();
    let scale = match units {
        Units::PwmMicroseconds => 1.0,
        Units::CentiDegrees => 100.0,
        Units::TenThousandthRadians => 10_000.0,
    };
    rdr.records()
        .map(|r| {
            let r = r.unwrap();
            std::array::from_fn(|j| {
                let v: f64 = r[4 + j].parse().unwrap();
                (v * scale).round() as i32
            })
        })
        .collect()
}

#[test]
fn binary_csv_and_json_carry_the_same_integers_for_every_shipped_gait() {
    for units in [
        Units::PwmMicroseconds,
        Units::CentiDegrees,
        Units::TenThousandthRadians,
    ] {
        let dir = tempfile::tempdir().unwrap();
        let report = run(dir.path(), units, &shipped()).unwrap().manifest;
        assert_eq!(report.gaits.len(), 4);
        for g in &report.gaits {
            let bytes = std::fs::read(dir.path().join(format!("{}.bin", g.name))).unwrap();
            let view = decode(&bytes).unwrap_or_else(|e| panic!("{}: {e}", g.name));
            assert_eq!(view.header.name_str(), g.name);
            assert_eq!(view.header.units, units);
            assert_eq!(view.header.frame_count as usize, g.frames);
            let from_bin: Vec<[i32; 12]> = (0..g.frames).map(|f| view.frame(f).unwrap()).collect();
            let from_csv = csv_integers(&dir.path().join(format!("{}.csv", g.name)), units);
            assert_eq!(from_bin, from_csv, "{} in {}", g.name, units.name());

            let doc: TableDocument = serde_json::from_slice(
                &std::fs::read(dir.path().join(format!("{}.json", g.name))).unwrap(),
            )
            .unwrap();
            assert_eq!(doc.frames.len(), g.frames);
            for (f, frame) in doc.frames.iter().enumerate() {
                let pwm = frame.pwm_us.expect("exported JSON has pwm_us");
                let flat: Vec<i32> = pwm.iter().flatten().map(|&p| i32::from(p)).collect();
                if units == Units::PwmMicroseconds {
                    assert_eq!(flat, from_bin[f].to_vec(), "{} frame {f}", g.name);
                }
                // The JSON angles are the exact ones; the integers are
                // their rounding.
                for (k, q) in frame.joints_deg.iter().flatten().flatten().enumerate() {
                    let want = match units {
                        Units::PwmMicroseconds => continue,
                        Units::CentiDegrees => (q * 100.0).round() as i32,
                        Units::TenThousandthRadians => (q.to_radians() * 10_000.0).round() as i32,
                    };
                    assert_eq!(from_bin[f][k], want);
                }
            }
        }
    }
}

#[test]
fn binary_frame_records_match_the_gait_table() {
    let robot = robot();
    for g in shipped() {
        let table = gait::plan(&robot, &g.spec).unwrap();
        let enc = spider_kit::export::encode(&robot, &table, Units::PwmMicroseconds).unwrap();
        let bytes = spider_kit::export::exporter(Format::Binary, b',', false)
            .serialize(&enc)
            .unwrap();
        let view = decode(&bytes).unwrap();
        assert_eq!(view.header.version, 2);
        let start = table.start_body_world_mm();
        for f in &table.frames {
            let r = view.record(f.index).unwrap();
            for leg in 0..4 {
                assert_eq!(
                    r.stance_mask >> leg & 1 == 1,
                    f.stance[leg],
                    "{} {}",
                    g.spec.name,
                    f.index
                );
            }
            assert_eq!(r.phase, f.phase.code());
            assert_eq!(r.swing_leg, f.swing_leg.map_or(0, |l| l.number()));
            let rel = f.body_world_mm - start;
            for (k, v) in [rel.x, rel.y, rel.z].iter().enumerate() {
                assert!((f64::from(r.body_um[k]) / 1000.0 - v).abs() <= 0.0005 + 1e-9);
            }
        }
        // The last frame is the start pose one stride on: the body record
        // says so in micrometres.
        let last = view.record(table.frames.len() - 1).unwrap();
        let d = table.direction_body * table.stride_mm * 1000.0;
        assert!((f64::from(last.body_um[0]) - d.x).abs() <= 0.5);
        assert!((f64::from(last.body_um[1]) - d.y).abs() <= 0.5);
        assert!(last.all_feet_down());
    }
}

#[test]
fn json_export_is_the_generated_table_plus_pwm() {
    let dir = tempfile::tempdir().unwrap();
    run(dir.path(), Units::PwmMicroseconds, &shipped()[1..2]).unwrap();
    let mut exported: TableDocument =
        serde_json::from_slice(&std::fs::read(dir.path().join("forward.json")).unwrap()).unwrap();
    for f in &mut exported.frames {
        assert!(f.pwm_us.take().is_some(), "every frame has pwm_us");
    }
    let table = gait::plan(&robot(), &shipped()[1].spec).unwrap();
    assert!(
        exported == table.document(),
        "exported JSON minus pwm_us differs from the generated table"
    );
}

#[test]
fn quantisation_report_matches_an_independent_decode() {
    let dir = tempfile::tempdir().unwrap();
    let robot = robot();
    let report = run(dir.path(), Units::PwmMicroseconds, &shipped())
        .unwrap()
        .manifest;
    for g in &report.gaits {
        let bytes = std::fs::read(dir.path().join(format!("{}.bin", g.name))).unwrap();
        let view = decode(&bytes).unwrap();
        let doc: TableDocument = serde_json::from_slice(
            &std::fs::read(dir.path().join(format!("{}.json", g.name))).unwrap(),
        )
        .unwrap();
        let mut worst: f64 = 0.0;
        for (f, frame) in doc.frames.iter().enumerate() {
            for (k, q) in frame.joints_deg.iter().flatten().flatten().enumerate() {
                let servo = &robot.legs[k / 3].servo[k % 3];
                let decoded =
                    angle_from_pulse_rad(servo, f64::from(view.value(f, k).unwrap())).to_degrees();
                worst = worst.max((decoded - q).abs());
            }
        }
        approx::assert_relative_eq!(worst, g.quantisation.max_joint_error_deg, epsilon = 1e-9);
        // Half a microsecond at 10 µs per degree.
        assert!(worst <= 0.05 + 1e-9, "{worst}");
        assert!(g.quantisation.max_foot_error_mm > 0.0 && g.quantisation.max_foot_error_mm < 1.0);
    }
}

#[test]
fn exports_are_byte_identical() {
    let (a, b) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    run(a.path(), Units::PwmMicroseconds, &shipped()).unwrap();
    run(b.path(), Units::PwmMicroseconds, &shipped()).unwrap();
    let mut names: Vec<PathBuf> = std::fs::read_dir(a.path())
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    names.sort();
    assert_eq!(names.len(), 17, "16 tables and the manifest");
    for p in names {
        let name = p.file_name().unwrap();
        assert_eq!(
            std::fs::read(&p).unwrap(),
            std::fs::read(b.path().join(name)).unwrap(),
            "{name:?}"
        );
    }
}

#[test]
fn a_failing_export_leaves_older_tables_intact() {
    let dir = tempfile::tempdir().unwrap();
    run(dir.path(), Units::PwmMicroseconds, &shipped()).unwrap();
    let before: Vec<(PathBuf, Vec<u8>)> = {
        let mut v: Vec<_> = std::fs::read_dir(dir.path())
            .unwrap()
            .map(|e| {
                let p = e.unwrap().path();
                let b = std::fs::read(&p).unwrap();
                (p, b)
            })
            .collect();
        v.sort();
        v
    };
    // The paper's plain sequence under the name "forward": it fails its
    // check, so nothing may be written.
    let text = std::fs::read_to_string(root().join("docs/examples/paper-plain-forward.yaml"))
        .unwrap()
        .replace("name: paper-plain-forward", "name: forward");
    let spec = gait::load_str(&text, Path::new("plain.yaml")).unwrap();
    let err = run(
        dir.path(),
        Units::PwmMicroseconds,
        &[GaitSource {
            path: PathBuf::from("plain.yaml"),
            spec,
        }],
    )
    .unwrap_err();
    assert!(matches!(err, JobError::CheckFailed { .. }), "{err}");
    assert!(err.to_string().contains("nothing was written"), "{err}");
    let mut after: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| {
            let p = e.unwrap().path();
            let b = std::fs::read(&p).unwrap();
            (p, b)
        })
        .collect();
    after.sort();
    assert_eq!(before, after, "no file changed, none added");
}

#[test]
fn force_exports_a_failing_gait_and_records_why() {
    let dir = tempfile::tempdir().unwrap();
    let path = root().join("docs/examples/paper-plain-forward.yaml");
    let gaits = [GaitSource {
        spec: gait::load(&path).unwrap(),
        path,
    }];
    let mut opts = options(dir.path(), Units::PwmMicroseconds);
    opts.force = true;
    let report = export(&robot(), &robot_source(), &gaits, &opts, &mut |_| {}).unwrap();
    assert!(!report.manifest.gaits[0].check.passed);
    let manifest: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.path().join("manifest.json")).unwrap()).unwrap();
    let failures = manifest["gaits"][0]["check"]["failures"]
        .as_array()
        .unwrap();
    assert!(
        failures
            .iter()
            .any(|f| f.as_str().unwrap().starts_with("margin frame 0")),
        "{failures:?}"
    );
}

#[test]
fn the_budget_fails_the_export_before_anything_is_written() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let mut opts = options(&out, Units::PwmMicroseconds);
    opts.budget_bytes = Some(3000);
    let err = export(&robot(), &robot_source(), &shipped(), &opts, &mut |_| {}).unwrap_err();
    assert!(
        err.to_string().contains(
            "gait 'backward': the c payload is 5856 bytes, over the budget of 3000 bytes"
        ),
        "{err}"
    );
    assert!(!out.exists());
}

#[test]
fn a_pulse_outside_the_servo_range_is_an_error_not_a_clamp() {
    // The loader rejects such a robot (limits the servo cannot reach), so
    // narrow the servo range of L21 after loading: the exporter is the
    // last line of defence.
    let mut robot = robot();
    robot.legs[1].servo[0].min_us = 1400.0;
    robot.legs[1].servo[0].max_us = 1600.0;
    let dir = tempfile::tempdir().unwrap();
    let err = export(
        &robot,
        &RobotSource {
            path: PathBuf::from("narrow.yaml"),
            sha256: String::new(),
        },
        &shipped()[1..2],
        &options(dir.path(), Units::PwmMicroseconds),
        &mut |_| {},
    )
    .unwrap_err()
    .to_string();
    assert!(err.starts_with("gait 'forward' frame "), "{err}");
    assert!(
        err.contains(": L21 at ")
            && err.contains("outside its servo's range [1400, 1600] us (channel 3)"),
        "{err}"
    );
}

/// A small real table for the exhaustive corruption tests.
/// The shipped forward gait (sag-compensated) with 3 frames per swing, one
/// push and one sway frame, uniformly timed over its old 10 s cycle: 20
/// frames.
fn small_spec() -> spider_kit::gait::GaitSpec {
    let mut spec = shipped()[1].spec.clone();
    assert_eq!(spec.name, "forward");
    spec.timing = spider_kit::gait::Timing::Uniform {
        cycle_time_ms: 10_000.0,
    };
    spec.frames.swing = 3;
    spec.frames.push = 1;
    spec.frames.sway = 1;
    spec.max_joint_step_deg = 180.0;
    spec
}

fn small_table() -> Vec<u8> {
    let dir = tempfile::tempdir().unwrap();
    let spec = small_spec();
    let gaits = [GaitSource {
        path: PathBuf::from("small.yaml"),
        spec,
    }];
    let mut opts = options(dir.path(), Units::CentiDegrees);
    opts.formats = vec![Format::Binary];
    opts.force = true;
    export(&robot(), &robot_source(), &gaits, &opts, &mut |_| {}).unwrap();
    std::fs::read(dir.path().join("forward.bin")).unwrap()
}

/// crates/spider-table tests its loader against every corruption of this
/// table (`tests/fixtures/forward-small.bin` there): it must stay what the
/// exporter writes.
#[test]
fn the_spider_table_fixture_is_what_the_exporter_writes() {
    let fixture = root().join("crates/spider-table/tests/fixtures/forward-small.bin");
    // SPIDER_KIT_WRITE_FIXTURE=1 rewrites it (docs/testing.md), after a
    // deliberate change of the shipped forward gait.
    if std::env::var_os("SPIDER_KIT_WRITE_FIXTURE").is_some() {
        std::fs::write(&fixture, small_table()).unwrap();
    }
    assert_eq!(small_table(), std::fs::read(fixture).unwrap());
    assert!(decode(&small_table()).is_ok());
}

/// Compiles each exported C header with `cc -std=c99 -Wall -Wextra -Werror`
/// into a program that prints the table back, and compares it with the CSV.
#[test]
fn c_headers_compile_cleanly_and_print_back_the_csv() {
    for units in [Units::PwmMicroseconds, Units::CentiDegrees] {
        let dir = tempfile::tempdir().unwrap();
        let report = run(dir.path(), units, &shipped()).unwrap().manifest;
        for g in &report.gaits {
            let id = spider_kit::export::c_header::c_name(&g.name);
            let upper = id.to_uppercase();
            let program = format!(
                r#"#include <stdio.h>
#include "{name}.h"
int main(void) {{
    unsigned f, j;
    if (SPIDER_{upper}_JOINTS_PER_FRAME != 12u) return 2;
    for (f = 0; f < SPIDER_{upper}_FRAME_COUNT; ++f) {{
        for (j = 0; j < SPIDER_{upper}_JOINTS_PER_FRAME; ++j) {{
            printf(j ? ",%ld" : "%ld", (long)spider_{id}_table[f][j]);
        }}
        printf("\n");
    }}
    printf("%s %u %s\n", spider_{id}_joint_names[0], (unsigned)spider_{id}_channels[11], SPIDER_{upper}_UNITS);
    return 0;
}}
"#,
                name = g.name
            );
            let src = dir.path().join(format!("print_{id}.c"));
            std::fs::write(&src, program).unwrap();
            let exe = dir.path().join(format!("print_{id}"));
            let cc = Command::new("cc")
                .args(["-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", "-o"])
                .arg(&exe)
                .arg(&src)
                .current_dir(dir.path())
                .output()
                .expect("a C compiler `cc` is needed for this test (see README: install gcc)");
            assert!(
                cc.status.success(),
                "{}: {}",
                g.name,
                String::from_utf8_lossy(&cc.stderr)
            );
            let out = Command::new(&exe).output().unwrap();
            assert!(out.status.success());
            let text = String::from_utf8(out.stdout).unwrap();
            let mut lines: Vec<&str> = text.lines().collect();
            let trailer = lines.pop().unwrap();
            assert_eq!(trailer, format!("L11 11 {}", units.name()));
            let from_c: Vec<Vec<i32>> = lines
                .iter()
                .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
                .collect();
            let from_csv: Vec<Vec<i32>> =
                csv_integers(&dir.path().join(format!("{}.csv", g.name)), units)
                    .into_iter()
                    .map(|r| r.to_vec())
                    .collect();
            assert_eq!(from_c, from_csv, "{} in {}", g.name, units.name());
        }
    }
}

/// On AVR (the Arduino Uno's ATmega328P) the headers put the tables in
/// flash: compiled with avr-gcc, the table's address is in the program
/// space (below 0x800000, where avr-gcc maps the data space), and read
/// back with `pgm_read_word`. Without `PROGMEM` the same table would land
/// in the 2 KB of SRAM. `.ci/run` installs gcc-avr and avr-libc.
#[test]
fn c_headers_put_the_tables_in_flash_on_avr() {
    let dir = tempfile::tempdir().unwrap();
    run(dir.path(), Units::PwmMicroseconds, &shipped()[1..2]).unwrap();
    let program = r#"#include <avr/pgmspace.h>
#include "forward.h"
volatile uint16_t sink;
int main(void) {
    unsigned f, j;
    for (f = 0; f < SPIDER_FORWARD_FRAME_COUNT; ++f)
        for (j = 0; j < SPIDER_FORWARD_JOINTS_PER_FRAME; ++j)
            sink = pgm_read_word(&spider_forward_table[f][j]);
    return 0;
}
"#;
    std::fs::write(dir.path().join("main.c"), program).unwrap();
    let address = |extra: &[&str]| -> Option<u64> {
        let elf = dir.path().join("main.elf");
        let cc = Command::new("avr-gcc")
            .args([
                "-mmcu=atmega328p",
                "-std=c99",
                "-Os",
                "-Wall",
                "-Wextra",
                "-Werror",
                "-pedantic",
            ])
            .args(extra)
            .arg("-o")
            .arg(&elf)
            .arg("main.c")
            .current_dir(dir.path())
            .output()
            .expect("avr-gcc is needed for this test (.ci/run installs gcc-avr and avr-libc)");
        assert!(
            cc.status.success(),
            "{}",
            String::from_utf8_lossy(&cc.stderr)
        );
        let nm = Command::new("avr-nm").arg(&elf).output().unwrap();
        String::from_utf8_lossy(&nm.stdout)
            .lines()
            .find(|l| l.ends_with(" spider_forward_table"))
            .and_then(|l| u64::from_str_radix(l.split(' ').next().unwrap(), 16).ok())
    };
    let flash = address(&[]).expect("the table is linked");
    assert!(flash < 0x80_0000, "PROGMEM table at {flash:#x}");
    // The control: with the storage macro emptied, the table is data.
    // (`--noinhibit-exec` links it although 3.4 KB overflow the SRAM.)
    let sram = address(&["-DSPIDER_TABLE_STORAGE=", "-Wl,--noinhibit-exec"]).expect("linked");
    assert!(sram >= 0x80_0000, "a plain const table at {sram:#x}");
}

/// Snapshots of what users parse: the CSV, the C header and the compact
/// keyframe header of a small table (integers only, but for the keys
/// header's errors, printed to 3 decimals).
#[test]
fn exporter_outputs_are_stable() {
    let dir = tempfile::tempdir().unwrap();
    let mut spec = small_spec();
    spec.name = "tiny".to_string();
    let gaits = [GaitSource {
        path: PathBuf::from("tiny.yaml"),
        spec,
    }];
    let mut opts = options(dir.path(), Units::PwmMicroseconds);
    opts.formats = vec![Format::Csv, Format::CHeader, Format::KeysHeader];
    // Not forced: the snapshot holds a table that passes every check.
    let exported = export(&robot(), &robot_source(), &gaits, &opts, &mut |_| {}).unwrap();
    assert!(exported.manifest.gaits[0].check.passed);
    let csv = std::fs::read_to_string(dir.path().join("tiny.csv")).unwrap();
    insta::assert_snapshot!("tiny_csv", csv);
    let header = std::fs::read_to_string(dir.path().join("tiny.h")).unwrap();
    // The version line changes with every release; the rest must not.
    let header = header.replacen(env!("CARGO_PKG_VERSION"), "VERSION", 1);
    insta::assert_snapshot!("tiny_c_header", header);
    let keys = std::fs::read_to_string(dir.path().join("tiny.keys.h")).unwrap();
    let keys = keys.replacen(env!("CARGO_PKG_VERSION"), "VERSION", 1);
    insta::assert_snapshot!("tiny_keys_header", keys);
}
