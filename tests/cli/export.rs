//! `spider-gait export` and `spider-gait inspect`.

use crate::common::{spider_gait, stderr, stdout};

#[test]
fn export_with_defaults_writes_every_gait_and_format_and_a_manifest() {
    let dir = tempfile::tempdir().unwrap();
    let out = spider_gait()
        .arg("export")
        .arg("--out")
        .arg(dir.path())
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let text = stdout(&out);
    assert!(
        text.contains("wrote 144 files for 6 gaits and 30 transitions into"),
        "{text}"
    );
    // The plots come along unless --no-plots.
    assert!(text.contains("drew 102 plots into"), "{text}");
    assert!(dir.path().join("plots/forward-leg1.png").is_file());
    assert!(dir.path().join("plots/right.gif").is_file());
    assert!(
        text.contains("quantisation (pwm_us): joints 0.05"),
        "{text}"
    );
    const GAITS: [&str; 6] = spider_kit::spider_table::ids::KNOWN_GAITS;
    for gait in GAITS {
        for ext in ["csv", "json", "h", "bin"] {
            assert!(
                dir.path().join(format!("{gait}.{ext}")).is_file(),
                "{gait}.{ext}"
            );
        }
    }
    // A transition between every ordered pair, each passing its check.
    for a in GAITS {
        for b in GAITS {
            if a != b {
                let line = format!("  {a}-to-{b}: ");
                let at = text.find(&line).unwrap_or_else(|| panic!("{line}: {text}"));
                assert!(!text[at..].lines().next().unwrap().contains("FAILED"));
                assert!(
                    dir.path()
                        .join(format!("transitions/{a}-to-{b}.bin"))
                        .is_file()
                );
            }
        }
    }
    let manifest: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.path().join("manifest.json")).unwrap()).unwrap();
    assert_eq!(manifest["transitions"].as_array().unwrap().len(), 30);
    assert_eq!(manifest["transitions"][0]["joins"][0], "backward");
    assert_eq!(manifest["transitions"][0]["check"]["passed"], true);
    assert_eq!(manifest["tool"], "spider-kit");
    assert_eq!(manifest["robot"], "spider-sbrio");
    assert_eq!(manifest["units"], "pwm_us");
    assert_eq!(manifest["gaits"].as_array().unwrap().len(), 6);
    // The turns say how far they turn; the straight gaits carry no turn.
    let turn_of = |name: &str| {
        manifest["gaits"]
            .as_array()
            .unwrap()
            .iter()
            .find(|g| g["name"] == name)
            .unwrap()["turn_deg_per_cycle"]
            .clone()
    };
    assert!((turn_of("turn-left").as_f64().unwrap() - 30.0).abs() < 1e-9);
    assert!((turn_of("turn-right").as_f64().unwrap() + 30.0).abs() < 1e-9);
    assert!(turn_of("forward").is_null());
    assert!(
        text.contains("turn-left: 275 frames, stride 0.0 mm, turn +30.0 deg, margin 15.0 mm"),
        "{text}"
    );
    let g = &manifest["gaits"][0];
    assert_eq!(g["check"]["passed"], true);
    assert!(g["quantisation"]["max_foot_error_mm"].as_f64().unwrap() > 0.0);
    for f in g["files"].as_array().unwrap() {
        let bytes = std::fs::read(dir.path().join(f["path"].as_str().unwrap())).unwrap();
        assert_eq!(f["bytes"].as_u64().unwrap() as usize, bytes.len());
        assert_eq!(f["sha256"], spider_kit::io::sha256_hex(&bytes));
    }
    // A turning table is format version 3 and inspect says how far it turns.
    let inspect = spider_gait()
        .arg("inspect")
        .arg(dir.path().join("turn-left.bin"))
        .output()
        .unwrap();
    let said = stdout(&inspect);
    assert_eq!(inspect.status.code(), Some(0), "{said}");
    assert!(
        said.contains("valid spider-kit gait table, format version 3"),
        "{said}"
    );
    assert!(said.contains("  gait        turn-left (id 5)"), "{said}");
    assert!(
        said.contains(
            "  turn        +30.000 deg per cycle (523599 urad, counter-clockwise positive)"
        ),
        "{said}"
    );
    assert!(
        said.contains("body at the end (0.000, 0.000, 0.000) mm, yaw +30.000 deg"),
        "{said}"
    );
    // No temporary files are left behind.
    let leftovers: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".tmp"))
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");
}

#[test]
fn export_options_choose_gaits_formats_units_and_delimiter() {
    let dir = tempfile::tempdir().unwrap();
    let out = spider_gait()
        .args([
            "export",
            "--no-plots",
            "--gaits",
            "gaits/left.yaml",
            "--format",
            "csv,bin",
            "--units",
            "deg",
            "--delimiter",
            "tab",
        ])
        .arg("--out")
        .arg(dir.path())
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let mut names: Vec<String> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    // Tab-separated values are named .tsv.
    assert_eq!(names, ["left.bin", "left.tsv", "manifest.json"]);
    let csv = std::fs::read_to_string(dir.path().join("left.tsv")).unwrap();
    let header = csv.lines().next().unwrap();
    assert_eq!(
        header,
        "frame\ttime_ms\tphase\tleg\tL11\tL12\tL13\tL21\tL22\tL23\tL31\tL32\tL33\tL41\tL42\tL43"
    );
    let row: Vec<&str> = csv.lines().nth(1).unwrap().split('\t').collect();
    assert_eq!(row.len(), 16);
    assert!(
        row[4].contains('.') && row[4].split('.').nth(1).unwrap().len() == 2,
        "{row:?}"
    );

    let inspect = spider_gait()
        .arg("inspect")
        .arg(dir.path().join("left.bin"))
        .output()
        .unwrap();
    assert_eq!(inspect.status.code(), Some(0));
    let text = stdout(&inspect);
    assert!(text.contains("valid spider-kit gait table"), "{text}");
    assert!(text.contains("gait        left (id 3)"), "{text}");
    assert!(text.contains("units       centideg"), "{text}");
}

/// `--csv-form numeric`: no header row and phase codes, every field a
/// number (what LabVIEW's Read Delimited Spreadsheet reads into a 2-D
/// array); the same integers as the labelled form.
#[test]
fn the_numeric_csv_form_is_all_numbers() {
    let dir = tempfile::tempdir().unwrap();
    let export = |form: &str, out: &std::path::Path| {
        let o = spider_gait()
            .args([
                "export",
                "--no-plots",
                "--no-transitions",
                "--gaits",
                "forward",
            ])
            .args(["--format", "csv", "--csv-form", form, "--out"])
            .arg(out)
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
        std::fs::read_to_string(out.join("forward.csv")).unwrap()
    };
    let numeric = export("numeric", &dir.path().join("n"));
    let labels = export("labels", &dir.path().join("l"));
    assert_eq!(numeric.lines().count() + 1, labels.lines().count());
    for (n, l) in numeric.lines().zip(labels.lines().skip(1)) {
        let n: Vec<&str> = n.split(',').collect();
        let l: Vec<&str> = l.split(',').collect();
        assert!(n.iter().all(|x| x.parse::<f64>().is_ok()), "{n:?}");
        let code = ["sway", "lift", "carry", "place", "push"]
            .iter()
            .position(|p| *p == l[2])
            .unwrap()
            + 1;
        assert_eq!(n[2], code.to_string());
        assert_eq!((&n[..2], &n[3..]), (&l[..2], &l[3..]));
    }
}

/// `--board`: a set that fits is written with its report; one that does
/// not is refused with status 1, nothing written, and a line saying what
/// would fit; an unknown board or a bad board file is a usage error.
#[test]
fn the_board_check_reports_and_refuses() {
    let dir = tempfile::tempdir().unwrap();
    let run = |args: &[&str], out: &std::path::Path| {
        spider_gait()
            .args([
                "export",
                "--no-plots",
                "--no-transitions",
                "--gaits",
                "forward",
            ])
            .args(args)
            .arg("--out")
            .arg(out)
            .output()
            .unwrap()
    };
    let fits = dir.path().join("fits");
    let o = run(&["--format", "keys-h", "--board", "uno"], &fits);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let text = stdout(&o);
    assert!(
        text.contains("board uno: keys-h tables 582 bytes of 15872 left for tables"),
        "{text}"
    );
    assert!(fits.join("forward.keys.h").is_file() && fits.join("spider_keys.h").is_file());
    let manifest: serde_json::Value =
        serde_json::from_slice(&std::fs::read(fits.join("manifest.json")).unwrap()).unwrap();
    assert_eq!(manifest["board"]["formats"][0]["bytes"], 582);
    assert_eq!(manifest["gaits"][0]["keyframes"]["bytes"], 570);
    // The six gaits' full tables do not fit an Uno; their compact ones do.
    let full = dir.path().join("full");
    let o = spider_gait()
        .args([
            "export",
            "--no-plots",
            "--no-transitions",
            "--format",
            "c,bin",
        ])
        .args(["--board", "uno", "--out"])
        .arg(&full)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1));
    let err = stderr(&o);
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(err.contains("board 'uno': the c tables need"), "{err}");
    assert!(err.contains("the compact keyframe tables need"), "{err}");
    assert!(err.contains("the bin tables need 69760 bytes"), "{err}");
    assert!(err.ends_with("nothing was written\n"), "{err}");
    assert!(!full.exists());
    let o = run(&["--board", "arduino-zero"], &full);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains(
            "unknown board 'arduino-zero' (known: uno, nano, mega2560, esp32, rp2040, sbrio"
        ),
        "{}",
        stderr(&o)
    );
    let board = crate::common::write(
        dir.path(),
        "tiny.yaml",
        "name: tiny\ndescription: a test\ntable_memory: flash\ncapacity_bytes: 1000\nsram_bytes: 100\nreserve_bytes: 2000\nformats: [keys-h]\n",
    );
    let o = run(&["--board", board.to_str().unwrap()], &full);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains(
            "tiny.yaml:6:1: reserve_bytes (2000) must be less than capacity_bytes (1000)"
        ),
        "{}",
        stderr(&o)
    );
    let o = run(&["--max-error-mm", "0"], &full);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("'0' is not a positive number of millimetres"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn frames_per_swing_overrides_the_gait_files() {
    let dir = tempfile::tempdir().unwrap();
    let out = spider_gait()
        .args([
            "export",
            "--no-plots",
            "--gaits",
            "forward",
            "--format",
            "bin",
            "--frames-per-swing",
            "60",
        ])
        .arg("--out")
        .arg(dir.path())
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    // The shipped forward gait is servo-timed: its swings get the frames
    // the servos need (315 frames in all), at least the file's 3 per swing;
    // 60 per swing is more than they need, so the override binds.
    let manifest: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.path().join("manifest.json")).unwrap()).unwrap();
    let frames = manifest["gaits"][0]["frames"].as_u64().unwrap();
    let robot = spider_kit::robot::load(&crate::common::root().join("robots/spider.yaml")).unwrap();
    let mut spec =
        spider_kit::gait::load(&crate::common::root().join("gaits/forward.yaml")).unwrap();
    let default = spider_kit::gait::plan(&robot, &spec).unwrap().frames.len() as u64;
    spec.frames.swing = 60;
    let planned = spider_kit::gait::plan(&robot, &spec).unwrap().frames.len() as u64;
    assert_eq!(frames, planned);
    assert_eq!((default, frames), (315, 348));
    let bad = spider_gait()
        .args(["export", "--frames-per-swing", "2"])
        .output()
        .unwrap();
    assert_eq!(bad.status.code(), Some(2));
}

#[test]
fn a_gait_that_fails_its_check_is_refused_unless_forced() {
    let dir = tempfile::tempdir().unwrap();
    let out = spider_gait()
        .args([
            "export",
            "--no-plots",
            "--gaits",
            "docs/examples/paper-plain-forward.yaml",
        ])
        .arg("--out")
        .arg(dir.path())
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let err = stderr(&out);
    assert!(
        err.contains("gait 'paper-plain-forward' (docs/examples/paper-plain-forward.yaml) fails"),
        "{err}"
    );
    assert!(err.contains("nothing was written"), "{err}");
    assert_eq!(err.lines().count(), 1);
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);

    let forced = spider_gait()
        .args([
            "export",
            "--no-plots",
            "--force",
            "--gaits",
            "docs/examples/paper-plain-forward.yaml",
        ])
        .arg("--out")
        .arg(dir.path())
        .output()
        .unwrap();
    assert_eq!(
        forced.status.code(),
        Some(1),
        "forced exports still report the failure"
    );
    assert!(stdout(&forced).contains("FAILED its check (exported with --force)"));
    assert!(dir.path().join("paper-plain-forward.bin").is_file());
}

#[test]
fn budget_fails_the_export() {
    let dir = tempfile::tempdir().unwrap();
    let out = spider_gait()
        .args(["export", "--budget", "2048"])
        .arg("--out")
        .arg(dir.path())
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    assert!(
        stderr(&out).contains("over the budget of 2048 bytes"),
        "{}",
        stderr(&out)
    );
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
}

#[test]
fn inspect_rejects_damaged_and_foreign_files() {
    let dir = tempfile::tempdir().unwrap();
    let out = spider_gait()
        .args([
            "export",
            "--no-plots",
            "--gaits",
            "right",
            "--format",
            "bin",
        ])
        .arg("--out")
        .arg(dir.path())
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let good = std::fs::read(dir.path().join("right.bin")).unwrap();

    let cases: Vec<(Vec<u8>, &str)> = vec![
        (good[..good.len() - 10].to_vec(), "truncated or extended: the header records"),
        ({ let mut b = good.clone(); b[200] ^= 1; b }, "corrupted: CRC-32 is"),
        (b"GIF89a and other things that are not a table at all, long enough to pass the size check of one hundred bytes or more.......".to_vec(), "not a spider-kit gait table (bad magic bytes)"),
        (good[..20].to_vec(), "truncated: 20 bytes"),
    ];
    for (i, (bytes, want)) in cases.into_iter().enumerate() {
        let path = dir.path().join(format!("bad{i}.bin"));
        std::fs::write(&path, bytes).unwrap();
        let out = spider_gait().arg("inspect").arg(&path).output().unwrap();
        assert_eq!(out.status.code(), Some(1), "case {i}");
        let err = stderr(&out);
        assert!(
            err.contains(&format!("{}: invalid table: {want}", path.display())),
            "{err}"
        );
        assert_eq!(err.lines().count(), 1);
    }
    let missing = spider_gait()
        .args(["inspect", "/nonexistent/x.bin"])
        .output()
        .unwrap();
    assert_eq!(missing.status.code(), Some(2));
    assert!(stderr(&missing).contains("cannot read '/nonexistent/x.bin'"));
}

#[test]
fn an_unwritable_output_folder_is_named() {
    let dir = tempfile::tempdir().unwrap();
    let blocker = dir.path().join("file");
    std::fs::write(&blocker, "not a folder").unwrap();
    let out = spider_gait()
        .arg("export")
        .arg("--out")
        .arg(blocker.join("out"))
        .output()
        .unwrap();
    // An output that cannot be written: status 3, naming the folder.
    assert_eq!(out.status.code(), Some(3));
    assert!(stderr(&out).contains("cannot write"), "{}", stderr(&out));
}

/// Every file of a set folder (temporaries aside), by path inside it.
fn set_files(dir: &std::path::Path) -> std::collections::BTreeMap<String, Vec<u8>> {
    fn walk(
        base: &std::path::Path,
        d: &std::path::Path,
        out: &mut std::collections::BTreeMap<String, Vec<u8>>,
    ) {
        for e in std::fs::read_dir(d).unwrap().flatten() {
            let p = e.path();
            let name = e.file_name().to_string_lossy().into_owned();
            if p.is_dir() {
                walk(base, &p, out);
            } else if !name.starts_with(".spider-kit-") {
                let rel = p.strip_prefix(base).unwrap().to_string_lossy().into_owned();
                out.insert(rel, std::fs::read(&p).unwrap());
            }
        }
    }
    let mut out = std::collections::BTreeMap::new();
    walk(dir, dir, &mut out);
    out
}

/// `.spider-kit-*` temporaries under `dir`.
fn temporaries(dir: &std::path::Path) -> usize {
    walkdir_count(dir, &|name| name.starts_with(".spider-kit-"))
}

fn walkdir_count(dir: &std::path::Path, pred: &dyn Fn(&str) -> bool) -> usize {
    let mut n = 0;
    for e in std::fs::read_dir(dir).unwrap().flatten() {
        let p = e.path();
        if p.is_dir() {
            n += walkdir_count(&p, pred);
        } else if pred(&e.file_name().to_string_lossy()) {
            n += 1;
        }
    }
    n
}

/// Puts exactly `files` into `dir`.
fn restore(dir: &std::path::Path, files: &std::collections::BTreeMap<String, Vec<u8>>) {
    let _ = std::fs::remove_dir_all(dir);
    for (rel, bytes) in files {
        let p = dir.join(rel);
        std::fs::create_dir_all(p.parent().unwrap()).unwrap();
        std::fs::write(p, bytes).unwrap();
    }
}

/// `kill -9` at random moments of an export over an existing set (in other
/// units, so every file differs): afterwards the folder holds the old set
/// byte for byte, or the new one, or a torn set that every consumer
/// refuses naming the file. The next export then succeeds and removes the
/// killed one's temporaries.
#[test]
fn an_export_killed_at_any_moment_leaves_the_old_set_the_new_one_or_a_refused_one() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let export = |units: &str, to: &std::path::Path| {
        spider_gait()
            .args([
                "export",
                "--no-plots",
                "--format",
                "bin,csv,c",
                "--units",
                units,
                "--out",
            ])
            .arg(to)
            .output()
            .unwrap()
    };
    let started = std::time::Instant::now();
    assert_eq!(
        export("pwm", &dir.path().join("new")).status.code(),
        Some(0)
    );
    let duration = started.elapsed();
    let new = set_files(&dir.path().join("new"));
    assert_eq!(export("deg", &out).status.code(), Some(0));
    let old = set_files(&out);
    assert_eq!(old.len(), new.len());
    assert!(old.iter().zip(&new).all(|(a, b)| a.0 == b.0 && a.1 != b.1));
    // Deterministic "random" moments: half anywhere in the run, half in its
    // last fifth, where the files are written.
    let mut seed: u64 = 0x5eed_1234;
    let mut outcomes = std::collections::BTreeMap::<&str, usize>::new();
    for k in 0..12 {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        let u = (seed >> 11) as f64 / (1u64 << 53) as f64;
        let at = if k % 2 == 0 { u } else { 0.8 + 0.25 * u };
        restore(&out, &old);
        let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_spider-gait"))
            .current_dir(crate::common::root())
            .args(["export", "--no-plots", "--format", "bin,csv,c", "--out"])
            .arg(&out)
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::null())
            .spawn()
            .unwrap();
        std::thread::sleep(duration.mul_f64(at));
        let _ = child.kill();
        let _ = child.wait();
        let now = set_files(&out);
        let outcome = if now == old {
            "old"
        } else if now == new {
            "new"
        } else {
            let inspect = spider_gait().arg("inspect").arg(&out).output().unwrap();
            assert_eq!(inspect.status.code(), Some(1), "{}", stdout(&inspect));
            assert!(stderr(&inspect).contains("is torn"), "{}", stderr(&inspect));
            let gaits = spider_kit::runtime::Policy::fixed_order().gaits();
            let e = spider_kit::runtime::TableSet::load(&out, &gaits).unwrap_err();
            assert!(e.to_string().contains("is torn"), "{e}");
            "torn"
        };
        *outcomes.entry(outcome).or_default() += 1;
    }
    eprintln!("kill outcomes: {outcomes:?}");
    // A torn set for certain: the new set with one table of the old one,
    // as an interruption in the middle of the renames would leave it.
    restore(&out, &new);
    std::fs::write(out.join("left.bin"), &old["left.bin"]).unwrap();
    let inspect = spider_gait().arg("inspect").arg(&out).output().unwrap();
    assert_eq!(inspect.status.code(), Some(1));
    let err = stderr(&inspect);
    assert!(
        err.contains("is torn: '") && err.contains("left.bin' does not have the SHA-256"),
        "{err}"
    );
    let single = spider_gait()
        .arg("inspect")
        .arg(out.join("forward.bin"))
        .output()
        .unwrap();
    assert_eq!(single.status.code(), Some(0), "one file alone is valid");
    // The fixed order plays left.bin (the steering policy does not).
    let replay = crate::common::spider_run()
        .args([
            "replay",
            "--controller",
            "robots/controller-fixed.yaml",
            "--sensors",
            "docs/examples/trace-obstacle.csv",
            "--tables",
        ])
        .arg(&out)
        .arg("--out")
        .arg(dir.path().join("replay"))
        .output()
        .unwrap();
    assert_eq!(replay.status.code(), Some(1));
    assert!(
        stderr(&replay).contains("left.bin' does not have the SHA-256"),
        "{}",
        stderr(&replay)
    );
    assert!(!dir.path().join("replay/pwm.csv").exists());
    let out_again = export("pwm", &out);
    assert_eq!(out_again.status.code(), Some(0), "{}", stderr(&out_again));
    assert_eq!(set_files(&out), new);
    assert_eq!(temporaries(&out), 0);
}

/// A full disk during an export leaves the old set byte for byte, and no
/// temporary file. With mount rights (CI runs as root) on a real 2 MB
/// tmpfs, as a user would meet it; otherwise a per-file size limit makes
/// the writes fail the same way.
#[cfg(target_os = "linux")]
#[test]
fn a_full_disk_during_an_export_leaves_the_old_set_intact() {
    let dir = tempfile::tempdir().unwrap();
    let mount = dir.path().join("disk");
    std::fs::create_dir(&mount).unwrap();
    let mounted = std::process::Command::new("mount")
        .args(["-t", "tmpfs", "-o", "size=2m", "tmpfs"])
        .arg(&mount)
        .stderr(std::process::Stdio::null())
        .status()
        .is_ok_and(|s| s.success());
    let out = mount.join("out");
    let old = spider_gait()
        .args(["export", "--no-plots", "--format", "bin", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(old.status.code(), Some(0), "{}", stderr(&old));
    let before = set_files(&out);
    // Every format: about 4 MB, twice the disk (or over the size limit).
    let mut cmd = if mounted {
        let mut c = std::process::Command::new(env!("CARGO_BIN_EXE_spider-gait"));
        c.args(["export", "--no-plots", "--out"]).arg(&out);
        c
    } else {
        let mut c = std::process::Command::new("sh");
        c.arg("-c").arg(format!(
            "trap '' XFSZ; ulimit -f 200; exec '{}' export --no-plots --out '{}'",
            env!("CARGO_BIN_EXE_spider-gait"),
            out.display()
        ));
        c
    };
    let full = cmd.current_dir(crate::common::root()).output().unwrap();
    let after = set_files(&out);
    let left = temporaries(&out);
    if mounted {
        let _ = std::process::Command::new("umount").arg(&mount).status();
    }
    assert_eq!(full.status.code(), Some(3), "{}", stderr(&full));
    let err = stderr(&full);
    assert!(err.contains("cannot write '"), "{err}");
    assert!(
        err.contains("No space left on device") || err.contains("File too large"),
        "{err}"
    );
    assert!(after == before, "the old set changed");
    assert_eq!(left, 0, "temporary files left");
}
