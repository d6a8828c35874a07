//! Compact keyframe tables (docs/table-format.md#compact-keyframe-tables):
//! the played motion of every shipped gait and transition stays within the
//! bound by an independent FK, the C player (`spider_keys.h`, compiled with
//! `cc` and with `avr-gcc`) and the Rust player send identical values, the
//! shipped set fits an Arduino Uno with 16 KB to spare, the manifest states
//! each compact file's payload, and a damaged `.keys.bin` is refused.

#[allow(dead_code)]
mod checker;

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

use serde_json::Value;
use spider_kit::export::board::Board;
use spider_kit::export::keyframe::DEFAULT_MAX_ERROR_MM;
use spider_kit::export::{ExportOptions, Exported, Format, GaitSource, export};
use spider_kit::robot::{self, Robot};
use spider_kit::spider_table::ids::KNOWN_GAITS;
use spider_kit::spider_table::keys;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn robot() -> Robot {
    robot::load(&root().join("robots/spider.yaml")).unwrap()
}

fn options(out: &Path, formats: Vec<Format>) -> ExportOptions {
    ExportOptions::new(out, formats)
}

fn shipped() -> Vec<GaitSource> {
    KNOWN_GAITS
        .iter()
        .map(|n| GaitSource::load(&root().join(format!("gaits/{n}.yaml"))).unwrap())
        .collect()
}

/// One export of the six shipped gaits and their 30 transitions, in the
/// compact formats and JSON (for the plan), shared by the tests.
fn exported() -> &'static (tempfile::TempDir, Exported) {
    static SET: OnceLock<(tempfile::TempDir, Exported)> = OnceLock::new();
    SET.get_or_init(|| {
        let dir = tempfile::tempdir().unwrap();
        let robot = robot();
        let source = robot::load_file(&root().join("robots/spider.yaml"))
            .unwrap()
            .1;
        let opts = options(
            dir.path(),
            vec![Format::Json, Format::KeysHeader, Format::KeysBinary],
        );
        let ex = export(&robot, &source, &shipped(), &opts, &mut |_| {}).unwrap();
        (dir, ex)
    })
}

/// Every table of the set: its name and its folder-relative path stem.
fn tables() -> Vec<(String, PathBuf)> {
    let (dir, ex) = exported();
    ex.manifest
        .gaits
        .iter()
        .map(|g| (g.name.clone(), dir.path().join(&g.name)))
        .chain(
            ex.manifest
                .transitions
                .iter()
                .map(|t| (t.name.clone(), dir.path().join("transitions").join(&t.name))),
        )
        .collect()
}

fn robot_json() -> Value {
    let out = Command::new(env!("CARGO_BIN_EXE_spider-ik"))
        .args(["check-robot", "--format", "json", "--robot"])
        .arg(root().join("robots/spider.yaml"))
        .output()
        .unwrap();
    assert!(out.status.success());
    serde_json::from_slice(&out.stdout).unwrap()
}

/// Decoded from the `.keys.bin` by spider-table, each played frame's
/// pulses turned into angles with the robot file's servo calibration (as
/// `check-robot` prints it), less the frame's sag offset, put every foot
/// (by the checker's own DH chain) within the bound of the JSON's planned
/// foot; and the worst error is the one the manifest reports.
#[test]
fn every_played_frame_is_within_the_bound_by_an_independent_fk() {
    let rj = robot_json();
    let fk = checker::Robot::from_json(&rj);
    let servo = |leg: usize, j: usize, pulse: i32| -> f64 {
        let s = &rj["legs"][leg]["servo"][j];
        let centre = s["centre_us"].as_f64().unwrap();
        let per = s["us_per_deg"].as_f64().unwrap();
        let dir = s["direction"].as_f64().unwrap();
        (f64::from(pulse) - centre) / (dir * per)
    };
    let (_, ex) = exported();
    let records: Vec<_> = ex
        .manifest
        .gaits
        .iter()
        .chain(&ex.manifest.transitions)
        .collect();
    for ((name, stem), record) in tables().iter().zip(records) {
        assert_eq!(name, &record.name);
        let bytes = std::fs::read(stem.with_extension("keys.bin")).unwrap();
        let view = keys::decode(&bytes).unwrap();
        let plan: Value =
            serde_json::from_slice(&std::fs::read(stem.with_extension("json")).unwrap()).unwrap();
        let frames = plan["frames"].as_array().unwrap();
        assert_eq!(view.blob.frame_count(), frames.len(), "{name}");
        let mut player = view.blob.player();
        let mut worst: f64 = 0.0;
        for (f, frame) in frames.iter().enumerate() {
            let (index, values) = player.next_frame();
            assert_eq!(index, f);
            for leg in 0..4 {
                let q: [f64; 3] = std::array::from_fn(|j| {
                    let offset = frame["sag_offset_deg"]
                        .get(leg)
                        .and_then(|o| o[j].as_f64())
                        .unwrap_or(0.0);
                    servo(leg, j, values[leg * 3 + j]) - offset
                });
                let foot = fk.foot_body(leg, q);
                let planned: [f64; 3] =
                    std::array::from_fn(|k| frame["feet_body_mm"][leg][k].as_f64().unwrap());
                let e = (0..3)
                    .map(|k| (foot[k] - planned[k]).powi(2))
                    .sum::<f64>()
                    .sqrt();
                worst = worst.max(e);
            }
        }
        let k = record.keyframes.as_ref().unwrap();
        assert!(worst <= DEFAULT_MAX_ERROR_MM + 1e-9, "{name}: {worst} mm");
        assert!(
            (worst - k.max_foot_error_mm).abs() < 1e-6,
            "{name}: independent {worst} mm, manifest {} mm",
            k.max_foot_error_mm
        );
        assert!(
            k.keyframes < 4 * frames.len() / 2,
            "{name}: {} keyframes",
            k.keyframes
        );
    }
}

/// The C player of `spider_keys.h`, compiled with `cc -std=c99 -Wall
/// -Wextra -Werror -pedantic` together with every `.keys.h`, plays each
/// table for two cycles; every value equals spider-table's.
#[test]
fn the_c_player_and_the_rust_player_send_identical_values() {
    let (dir, _) = exported();
    let work = tempfile::tempdir().unwrap();
    let mut includes = String::new();
    let mut plays = String::new();
    for (name, stem) in tables() {
        let id = spider_kit::export::c_header::c_name(&name);
        let upper = id.to_uppercase();
        includes.push_str(&format!(
            "#include \"{}\"\n",
            stem.with_extension("keys.h").display()
        ));
        plays.push_str(&format!(
            "    play(\"{name}\", spider_{id}_keys, SPIDER_{upper}_KEYS_BYTES, SPIDER_{upper}_KEYS_FRAME_COUNT);\n"
        ));
    }
    let program = format!(
        r#"#include <stdio.h>
#include <stdlib.h>
{includes}
static void play(const char *name, const uint8_t *keys, uint16_t bytes, unsigned frames) {{
    spider_keys_player p;
    unsigned k, j;
    if (spider_keys_start(&p, keys, bytes) != SPIDER_KEYS_OK || spider_keys_frame_count(&p) != frames) {{
        printf("BAD %s\n", name);
        exit(1);
    }}
    for (k = 0; k < 2u * frames; ++k) {{
        int32_t v[12];
        int32_t f = spider_keys_next(&p, v);
        printf("%s %ld", name, (long)f);
        for (j = 0; j < 12u; ++j) printf(" %ld", (long)v[j]);
        printf("\n");
    }}
}}
int main(void) {{
{plays}    return 0;
}}
"#
    );
    let src = work.path().join("play.c");
    std::fs::write(&src, program).unwrap();
    let exe = work.path().join("play");
    let cc = Command::new("cc")
        .args([
            "-std=c99",
            "-Wall",
            "-Wextra",
            "-Werror",
            "-pedantic",
            "-O1",
            "-I",
        ])
        .arg(dir.path())
        .arg("-o")
        .arg(&exe)
        .arg(&src)
        .output()
        .expect("a C compiler `cc` is needed for this test (see README: install gcc)");
    assert!(
        cc.status.success(),
        "{}",
        String::from_utf8_lossy(&cc.stderr)
    );
    let out = Command::new(&exe).output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stdout)
    );
    let text = String::from_utf8(out.stdout).unwrap();
    let mut lines = text.lines();
    let mut compared = 0;
    for (name, stem) in tables() {
        let bytes = std::fs::read(stem.with_extension("keys.bin")).unwrap();
        let view = keys::decode(&bytes).unwrap();
        let mut player = view.blob.player();
        for _ in 0..2 * view.blob.frame_count() {
            let (f, v) = player.next_frame();
            let mut expected = format!("{name} {f}");
            for x in v {
                expected.push_str(&format!(" {x}"));
            }
            assert_eq!(lines.next(), Some(expected.as_str()));
            compared += 1;
        }
    }
    assert_eq!(lines.next(), None);
    assert!(compared > 2 * 36 * 150, "{compared} frames compared");
}

/// On an ATmega328P the keys arrays are in flash and the player reads them
/// with `pgm_read_byte`: avr-gcc compiles the header and the player with
/// `-Wall -Wextra -Werror -pedantic`, the array's address is in program
/// space, and the program fits an Uno.
#[test]
fn the_c_player_compiles_for_avr_with_the_keys_in_flash() {
    let (dir, _) = exported();
    let work = tempfile::tempdir().unwrap();
    let program = r#"#include "forward.keys.h"
volatile int32_t sink;
int main(void) {
    spider_keys_player p;
    unsigned k, j;
    int32_t v[12];
    if (spider_keys_start(&p, spider_forward_keys, SPIDER_FORWARD_KEYS_BYTES) != SPIDER_KEYS_OK) return 1;
    for (k = 0; k < SPIDER_FORWARD_KEYS_FRAME_COUNT; ++k) {
        (void)spider_keys_next(&p, v);
        for (j = 0; j < 12u; ++j) sink = v[j];
    }
    return 0;
}
"#;
    std::fs::write(work.path().join("main.c"), program).unwrap();
    let elf = work.path().join("main.elf");
    let cc = Command::new("avr-gcc")
        .args([
            "-mmcu=atmega328p",
            "-std=c99",
            "-Os",
            "-Wall",
            "-Wextra",
            "-Werror",
            "-pedantic",
            "-I",
        ])
        .arg(dir.path())
        .arg("-o")
        .arg(&elf)
        .arg("main.c")
        .current_dir(work.path())
        .output()
        .expect("avr-gcc is needed for this test (.ci/run installs gcc-avr and avr-libc)");
    assert!(
        cc.status.success(),
        "{}",
        String::from_utf8_lossy(&cc.stderr)
    );
    let nm = Command::new("avr-nm").arg(&elf).output().unwrap();
    let address = String::from_utf8_lossy(&nm.stdout)
        .lines()
        .find(|l| l.ends_with(" spider_forward_keys"))
        .and_then(|l| u64::from_str_radix(l.split(' ').next().unwrap(), 16).ok())
        .expect("the keys array is linked");
    assert!(address < 0x80_0000, "keys at {address:#x}, not in flash");
}

/// The issue's target: all six shipped gaits and all 30 transitions, as
/// compact C tables, fit an Arduino Uno with at least 16 KB of its 32256
/// bytes of sketch flash left for the firmware; as full C tables they do
/// not, and the export says to use the compact ones.
#[test]
fn the_shipped_set_fits_an_uno_with_16_kb_to_spare() {
    let (_, ex) = exported();
    let uno = Board::find("uno").unwrap();
    let keys_h: u64 = ex
        .manifest
        .gaits
        .iter()
        .chain(&ex.manifest.transitions)
        .map(|r| r.keyframes.as_ref().unwrap().bytes as u64 + 12)
        .sum();
    assert!(
        uno.capacity_bytes - keys_h >= 16 * 1024,
        "{keys_h} bytes of tables leave {} bytes",
        uno.capacity_bytes - keys_h
    );
    let robot = robot();
    let source = robot::load_file(&root().join("robots/spider.yaml"))
        .unwrap()
        .1;
    let dir = tempfile::tempdir().unwrap();
    let mut opts = options(&dir.path().join("uno"), vec![Format::KeysHeader]);
    opts.board = Some(uno.clone());
    let fit = export(&robot, &source, &shipped(), &opts, &mut |_| {})
        .unwrap()
        .manifest
        .board
        .unwrap();
    assert_eq!(fit.formats.len(), 1);
    assert_eq!(fit.formats[0].bytes, keys_h);
    assert!(fit.formats[0].fits);
    opts.out_dir = dir.path().join("full");
    opts.formats = vec![Format::CHeader];
    let err = export(&robot, &source, &shipped(), &opts, &mut |_| {})
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("board 'uno': the c tables need")
            && err.contains(&format!(
                "the compact keyframe tables need {keys_h} bytes and fit"
            )),
        "{err}"
    );
    assert!(!opts.out_dir.exists(), "nothing is written");
}

/// Every single-byte change of a real `.keys.bin` and every truncation is
/// refused (the CRC, then the structure), never played.
#[test]
fn a_damaged_keys_table_is_refused() {
    let (name, stem) = &tables()[0];
    let bytes = std::fs::read(stem.with_extension("keys.bin")).unwrap();
    keys::decode(&bytes).unwrap();
    for at in 0..bytes.len() {
        let mut b = bytes.clone();
        b[at] ^= 0x5a;
        assert!(keys::decode(&b).is_err(), "{name}: byte {at} changed");
    }
    for len in 0..bytes.len() {
        assert!(keys::decode(&bytes[..len]).is_err(), "{name}: {len} bytes");
    }
    let err = spider_kit::spider_table::decode(&bytes)
        .unwrap_err()
        .to_string();
    assert!(err.contains("compact keyframe table"), "{err}");
}

/// Each `.keys.h` states the CRC-32 its `.keys.bin` ends with, so a
/// firmware can check that the two came from one export.
#[test]
fn each_keys_header_states_the_crc_of_its_binary() {
    for (name, stem) in tables() {
        let bytes = std::fs::read(stem.with_extension("keys.bin")).unwrap();
        let stored = u32::from_le_bytes(bytes[bytes.len() - 4..].try_into().unwrap());
        let header = std::fs::read_to_string(stem.with_extension("keys.h")).unwrap();
        let line = format!("_KEYS_CRC32 {stored:#010x}u");
        assert!(header.contains(&line), "{name}: no '{line}' in its .keys.h");
    }
}

/// The manifest's payload of both compact files is the keys blob a
/// controller holds: the bytes of the `.keys.h` array, the blob inside the
/// `.keys.bin`, and the keyframe record's `bytes`.
#[test]
fn the_manifest_states_the_keys_blob_as_each_compact_file_s_payload() {
    let (_, ex) = exported();
    let records = ex.manifest.gaits.iter().chain(&ex.manifest.transitions);
    let mut n = 0;
    for ((name, stem), g) in tables().into_iter().zip(records) {
        assert_eq!(name, g.name);
        let bin = std::fs::read(stem.with_extension("keys.bin")).unwrap();
        let blob = keys::decode(&bin).unwrap().blob.bytes().len();
        let header = std::fs::read_to_string(stem.with_extension("keys.h")).unwrap();
        let declared = format!(
            "spider_{}_keys[{blob}] SPIDER_TABLE_STORAGE",
            g.name.replace('-', "_")
        );
        assert!(header.contains(&declared), "{}: no '{declared}'", g.name);
        assert_eq!(g.keyframes.as_ref().unwrap().bytes, blob, "{}", g.name);
        for format in ["keys-h", "keys-bin"] {
            let file = g.files.iter().find(|f| f.format == format).unwrap();
            assert_eq!(file.payload_bytes, blob, "{}: {format}", g.name);
        }
        n += 1;
    }
    assert_eq!(n, 36);
}

/// docs/controller.md shows the firmware loop as an excerpt of the tested
/// Arduino player, so the two cannot drift apart.
#[test]
fn the_controller_doc_quotes_the_tested_arduino_player() {
    let doc = std::fs::read_to_string(root().join("docs/controller.md")).unwrap();
    let at = doc
        .find("### The same loop in firmware (Arduino Uno)")
        .expect("the section");
    let start = doc[at..].find("```c\n").unwrap() + at + 5;
    let end = doc[start..].find("\n```").unwrap() + start;
    let excerpt = &doc[start..end];
    assert!(excerpt.lines().count() > 20, "{excerpt}");
    let source =
        std::fs::read_to_string(root().join("examples/arduino/spider_player/spider_player.c"))
            .unwrap();
    assert!(
        source.contains(excerpt),
        "docs/controller.md quotes code that is not in spider_player.c"
    );
}
