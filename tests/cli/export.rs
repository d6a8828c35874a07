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
        text.contains("wrote 64 files for 4 gaits and 12 transitions into"),
        "{text}"
    );
    // The plots come along unless --no-plots.
    assert!(text.contains("drew 68 plots into"), "{text}");
    assert!(dir.path().join("plots/forward-leg1.png").is_file());
    assert!(dir.path().join("plots/right.gif").is_file());
    assert!(
        text.contains("quantisation (pwm_us): joints 0.05"),
        "{text}"
    );
    for gait in ["forward", "backward", "left", "right"] {
        for ext in ["csv", "json", "h", "bin"] {
            assert!(
                dir.path().join(format!("{gait}.{ext}")).is_file(),
                "{gait}.{ext}"
            );
        }
    }
    // A transition between every ordered pair, each passing its check.
    for a in ["forward", "backward", "left", "right"] {
        for b in ["forward", "backward", "left", "right"] {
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
    assert_eq!(manifest["transitions"].as_array().unwrap().len(), 12);
    assert_eq!(manifest["transitions"][0]["joins"][0], "backward");
    assert_eq!(manifest["transitions"][0]["check"]["passed"], true);
    assert_eq!(manifest["tool"], "spider-kit");
    assert_eq!(manifest["robot"], "spider-sbrio");
    assert_eq!(manifest["units"], "pwm_us");
    assert_eq!(manifest["gaits"].as_array().unwrap().len(), 4);
    let g = &manifest["gaits"][0];
    assert_eq!(g["check"]["passed"], true);
    assert!(g["quantisation"]["max_foot_error_mm"].as_f64().unwrap() > 0.0);
    for f in g["files"].as_array().unwrap() {
        let bytes = std::fs::read(dir.path().join(f["path"].as_str().unwrap())).unwrap();
        assert_eq!(f["bytes"].as_u64().unwrap() as usize, bytes.len());
        assert_eq!(f["sha256"], spider_kit::io::sha256_hex(&bytes));
    }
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
    assert_eq!(names, ["left.bin", "left.csv", "manifest.json"]);
    let csv = std::fs::read_to_string(dir.path().join("left.csv")).unwrap();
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
            "28",
        ])
        .arg("--out")
        .arg(dir.path())
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    // 4 swings of 28 frames, 4 pushes of 8, and the sways.
    let manifest: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.path().join("manifest.json")).unwrap()).unwrap();
    let frames = manifest["gaits"][0]["frames"].as_u64().unwrap();
    assert!(frames >= 4 * 28 + 4 * 8, "{frames}");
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
