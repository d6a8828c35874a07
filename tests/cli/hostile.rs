//! The hostile-input corpus (tests/hostile/cases.yaml): every class of bad
//! input, with its exit status and message, and the rules every case obeys.

use std::collections::BTreeMap;
use std::path::Path;

use serde::Deserialize;

use crate::common::root;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Case {
    name: String,
    #[serde(default)]
    robot: Vec<[String; 2]>,
    #[serde(default)]
    gait: Vec<[String; 2]>,
    #[serde(default)]
    files: BTreeMap<String, String>,
    run: Vec<String>,
    exit: i32,
    #[serde(default)]
    stderr: Vec<String>,
    #[serde(default)]
    absent: Vec<String>,
}

/// `text` with every edit applied; each `from` must occur exactly once, so
/// that a case cannot silently stop testing what it says.
fn edited(text: String, edits: &[[String; 2]], what: &str, case: &str) -> String {
    edits.iter().fold(text, |t, [from, to]| {
        assert_eq!(
            t.matches(from.as_str()).count(),
            1,
            "{case}: '{from}' must occur once in the shipped {what}"
        );
        t.replacen(from.as_str(), to, 1)
    })
}

/// Every number-like word that is not finite.
fn non_finite_words(text: &str) -> Vec<&str> {
    text.split(|c: char| !(c.is_ascii_alphanumeric() || c == '.' || c == '-'))
        .filter(|w| {
            let w = w.trim_start_matches('-').to_ascii_lowercase();
            w == "inf" || w == "infinity" || w == "nan"
        })
        .collect()
}

/// `.spider-kit-*` temporary files left anywhere under `dir`.
fn temporaries(dir: &Path) -> Vec<String> {
    let mut out = Vec::new();
    for e in std::fs::read_dir(dir).into_iter().flatten().flatten() {
        let p = e.path();
        if p.is_dir() {
            out.extend(temporaries(&p));
        } else if e.file_name().to_string_lossy().starts_with(".spider-kit-") {
            out.push(p.display().to_string());
        }
    }
    out
}

fn run_case(case: &Case) {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let robot = d.join("robot.yaml");
    let gait = d.join("gait.yaml");
    if !case.robot.is_empty() {
        let text = std::fs::read_to_string(root().join("robots/spider.yaml")).unwrap();
        std::fs::write(&robot, edited(text, &case.robot, "robot", &case.name)).unwrap();
    }
    if !case.gait.is_empty() {
        let text = std::fs::read_to_string(root().join("gaits/forward.yaml")).unwrap();
        std::fs::write(&gait, edited(text, &case.gait, "gait", &case.name)).unwrap();
    }
    for (name, text) in &case.files {
        let p = d.join(name);
        std::fs::create_dir_all(p.parent().unwrap()).unwrap();
        std::fs::write(p, text).unwrap();
    }
    let subst = |a: &str| {
        a.replace("{dir}", &d.display().to_string())
            .replace("{robot}", &robot.display().to_string())
            .replace("{gait}", &gait.display().to_string())
    };
    let (program, args) = case.run.split_first().expect("a command");
    let binary = match program.as_str() {
        "spider-ik" => env!("CARGO_BIN_EXE_spider-ik"),
        "spider-gait" => env!("CARGO_BIN_EXE_spider-gait"),
        "spider-run" => env!("CARGO_BIN_EXE_spider-run"),
        other => panic!("{}: unknown program {other}", case.name),
    };
    let out = std::process::Command::new(binary)
        .current_dir(root())
        .args(args.iter().map(|a| subst(a)))
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    let name = &case.name;
    assert_eq!(
        out.status.code(),
        Some(case.exit),
        "{name}: exit status\nstdout: {stdout}\nstderr: {stderr}"
    );
    assert!(!stderr.contains("panicked"), "{name}: {stderr}");
    for want in &case.stderr {
        assert!(
            stderr.contains(&subst(want)),
            "{name}: stderr lacks '{want}'\nstderr: {stderr}"
        );
    }
    if case.exit == 0 {
        assert!(
            non_finite_words(&stdout).is_empty() && non_finite_words(&stderr).is_empty(),
            "{name}: a non-finite number with exit 0\n{stdout}\n{stderr}"
        );
    } else {
        // One line: the error (a batch also lists its failed rows, one per
        // line, and a count).
        let lines = stderr.lines().count();
        assert!(
            lines == 1 || stderr.contains("rows failed"),
            "{name}: {lines} lines on stderr\n{stderr}"
        );
    }
    for f in &case.absent {
        assert!(!d.join(f).exists(), "{name}: {f} was written");
    }
    let left = temporaries(d);
    assert!(left.is_empty(), "{name}: temporary files left: {left:?}");
}

#[test]
fn every_hostile_input_ends_in_its_documented_status_and_message() {
    let text = std::fs::read_to_string(root().join("tests/hostile/cases.yaml")).unwrap();
    let cases: Vec<Case> = serde_saphyr::from_str(&text).unwrap();
    assert!(cases.len() >= 40, "{} cases", cases.len());
    for case in &cases {
        run_case(case);
    }
}

/// The special-file cases that need more than one command: /dev/null stays
/// a device, and a FIFO is written through, not replaced by a file.
#[cfg(unix)]
#[test]
fn special_files_are_written_in_place_never_replaced() {
    use std::os::unix::fs::FileTypeExt;
    let dir = tempfile::tempdir().unwrap();
    let fifo = dir.path().join("fifo");
    let made = std::process::Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .unwrap();
    assert!(made.success());
    let reader = {
        let fifo = fifo.clone();
        std::thread::spawn(move || std::fs::read_to_string(fifo).unwrap())
    };
    let out = crate::common::spider_ik()
        .args(["urdf", "--output"])
        .arg(&fifo)
        .output()
        .unwrap();
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        crate::common::stderr(&out)
    );
    let urdf = reader.join().unwrap();
    assert!(
        urdf.starts_with("<?xml") && urdf.contains("</robot>"),
        "{urdf}"
    );
    assert!(std::fs::metadata(&fifo).unwrap().file_type().is_fifo());
    assert!(
        std::fs::metadata("/dev/null")
            .unwrap()
            .file_type()
            .is_char_device()
    );
    // The single target written by --output above.
    let one = dir.path().join("one.csv");
    let out = crate::common::spider_ik()
        .args([
            "solve", "--leg", "1", "--format", "csv", "190", "0", "-110", "--output",
        ])
        .arg(&one)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0));
    assert!(out.stdout.is_empty());
    let text = std::fs::read_to_string(&one).unwrap();
    assert!(
        text.starts_with("leg,x,y,z,q1,q2,q3,status\n1,190.0,0.0,-110.0,"),
        "{text}"
    );
}
