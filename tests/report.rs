//! `spider-gait report` and the main job's `OUT/report.html`
//! (docs/report.md).
//!
//! Without a browser: the page fetches nothing, names every gait, carries
//! its charts as inline SVG and its 3-D view's data as JSON that parses
//! and has each table's frames; the same inputs give the same bytes; bad
//! input and an unwritable path end in one line, a documented status and
//! no file; the export's tables are the same bytes with or without the
//! report.
//!
//! In a real browser (headless Chromium, found or installed by
//! scripts/browser.sh): the page loads without console errors or uncaught
//! exceptions, its 3-D view draws, moving its slider (through the slider's
//! own input handler) and opening another `#frame=N` change the drawing,
//! and an error put into the page on purpose is seen. Screenshots are left
//! in target/report-screenshot*.png for a person to look at.
//! `SPIDER_BROWSER=skip` skips the browser tests, except under `CI=true`,
//! where a missing browser is a failure.
//!
//! New tests of the report go here.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::OnceLock;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn spider_gait(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_spider-gait"))
        .current_dir(root())
        .args(args)
        .output()
        .expect("spider-gait runs")
}

fn text(out: &Output) -> String {
    format!(
        "status {:?}\nstdout:\n{}\nstderr:\n{}",
        out.status.code(),
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    )
}

/// The shipped gaits, sorted by file name as `spider-gait report` takes
/// them.
fn shipped_gaits() -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(root().join("gaits"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "yaml"))
        .map(|p| p.file_stem().unwrap().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

/// The report of every shipped gait and their transitions, as
/// `spider-gait report` writes it by default (made once per run).
fn default_report() -> &'static (PathBuf, String) {
    static REPORT: OnceLock<(PathBuf, String)> = OnceLock::new();
    REPORT.get_or_init(|| {
        // Under target/, so that it outlives the tests that share it.
        let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("report");
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("report.html");
        let out = spider_gait(&["report", "--out", path.to_str().unwrap()]);
        assert!(out.status.success(), "{}", text(&out));
        let page = std::fs::read_to_string(&path).unwrap();
        (path, page)
    })
}

/// The 3-D view's data embedded in the page.
fn view_data(page: &str) -> serde_json::Value {
    let start_tag = "<script type=\"application/json\" id=\"view-data\">";
    let start = page.find(start_tag).expect("the page embeds its data") + start_tag.len();
    let end = start + page[start..].find("</script>").unwrap();
    serde_json::from_str(&page[start..end]).expect("the embedded data is JSON")
}

#[test]
fn the_page_fetches_nothing() {
    let (_, page) = default_report();
    let lower = page.to_lowercase();
    for never in [
        "http://",
        "https://",
        "//cdn",
        "<link",
        "<iframe",
        "<img",
        " src=",
        "@import",
        "url(",
        "fetch(",
        "xmlhttprequest",
        "import(",
        "websocket",
        "<base",
    ] {
        assert!(!lower.contains(never), "the page holds '{never}'");
    }
    // Every link is to a place on the page itself.
    for (i, _) in lower.match_indices("href=\"") {
        let target = &lower[i + 6..];
        assert!(
            target.starts_with('#'),
            "a link leaves the page: {}",
            &target[..40.min(target.len())]
        );
    }
}

#[test]
fn the_page_names_every_gait_and_carries_its_charts_and_view_data() {
    let (_, page) = default_report();
    let gaits = shipped_gaits();
    assert_eq!(gaits.len(), 6);
    for g in &gaits {
        assert!(
            page.contains(&format!("<section id=\"gait-{g}\"")),
            "no section for {g}"
        );
        assert!(
            page.contains(&format!("<option value=\"{g}\">{g}</option>")),
            "{g} not in the selector"
        );
    }
    // The 2×2 joint figure and the margin chart of every gait, inline.
    assert_eq!(page.matches("<svg ").count(), 2 * gaits.len());
    assert_eq!(page.matches("</svg>").count(), 2 * gaits.len());
    for g in &gaits {
        for title in [
            "joint angles over the walking sequence",
            "static stability margin per frame",
        ] {
            assert!(
                page.contains(&format!("Gait &apos;{g}&apos;: {title}")),
                "no chart '{title}' of {g}"
            );
        }
    }
    // The canvas and its controls.
    for id in [
        "view-canvas",
        "view-play",
        "view-frame",
        "view-frame-out",
        "view-gait",
        "page-errors",
    ] {
        assert!(page.contains(&format!("id=\"{id}\"")), "no #{id}");
    }
    assert!(page.contains("type=\"range\""));
    // The robot, the boards and the 30 transitions.
    assert!(page.contains("Robot: "));
    for board in ["uno", "nano", "mega2560", "esp32", "rp2040", "sbrio"] {
        assert!(
            page.contains(&format!(">{board}</td>")),
            "board {board} missing"
        );
    }
    assert!(
        page.contains("Transitions: 30 planned"),
        "transitions missing"
    );
    assert!(page.contains("all 30 transitions"));

    // The embedded data: one entry per gait, with the table's frames.
    let (robot, _) = spider_kit::robot::load_file(&root().join("robots/spider.yaml")).unwrap();
    let data = view_data(page);
    let list = data.as_array().expect("a list of gaits");
    assert_eq!(list.len(), gaits.len());
    for (g, name) in list.iter().zip(&gaits) {
        assert_eq!(g["name"], name.as_str());
        let spec = spider_kit::gait::load(&root().join(format!("gaits/{name}.yaml"))).unwrap();
        let table = spider_kit::gait::plan(&robot, &spec).unwrap();
        let frames = g["frames"].as_array().unwrap();
        assert_eq!(frames.len(), table.frames.len(), "{name}: frame count");
        for (f, t) in frames.iter().zip(&table.frames) {
            assert_eq!(f["swing"], t.swing_leg.map_or(0, |l| l.number()));
            let legs = f["legs"].as_array().unwrap();
            assert_eq!(legs.len(), 4);
            for (i, leg) in legs.iter().enumerate() {
                let points = leg.as_array().expect("every leg has angles");
                assert_eq!(points.len(), 4, "hip, femur, knee, foot");
                // The foot is the table's foot in the world frame (0.1 mm
                // rounding), so a stance foot stands on the ground.
                let foot = points[3].as_array().unwrap();
                assert_eq!(foot.len(), 3);
                for (k, v) in foot.iter().enumerate() {
                    let v = v.as_f64().unwrap();
                    let want = t.feet_world_mm[i][k];
                    assert!(
                        (v - want).abs() <= 0.051,
                        "{name} frame {}: foot {k} {v} vs {want}",
                        t.index
                    );
                }
                assert_eq!(f["stance"][i] == 1, t.stance[i]);
            }
            let stance = t.stance.iter().filter(|s| **s).count();
            assert_eq!(
                f["support"].as_array().unwrap().len(),
                stance,
                "{name} frame {}",
                t.index
            );
        }
    }
}

#[test]
fn the_page_shows_the_checks_and_summaries_of_the_gaits() {
    let (_, page) = default_report();
    // Every shipped gait passes; the worst servo load is a fraction of stall.
    assert_eq!(
        page.matches("<span class=\"pass\">PASS</span>").count(),
        2 * 6
    );
    assert!(!page.contains("FAILS"));
    assert!(page.contains("% of stall ("), "servo load missing");
    // Physics has not been run into the temporary folder.
    assert_eq!(page.matches("Not run: no <code>").count(), 6);
}

#[test]
fn the_same_inputs_give_the_same_page() {
    let dir = tempfile::tempdir().unwrap();
    let pages: Vec<Vec<u8>> = ["a.html", "b.html"]
        .iter()
        .map(|name| {
            let path = dir.path().join(name);
            let out = spider_gait(&[
                "report",
                "forward",
                "turn-left",
                "--out",
                path.to_str().unwrap(),
            ]);
            assert!(out.status.success(), "{}", text(&out));
            std::fs::read(&path).unwrap()
        })
        .collect();
    assert!(pages[0] == pages[1], "two runs gave different pages");
    // And a report of two gaits covers exactly them and their 2 transitions.
    let page = String::from_utf8(pages[0].clone()).unwrap();
    assert_eq!(view_data(&page).as_array().unwrap().len(), 2);
    assert!(page.contains("Transitions: 2 planned"));
}

#[test]
fn a_gait_that_fails_its_check_is_shown_failing_with_its_frames_and_status_1() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("plain.html");
    let out = spider_gait(&[
        "report",
        "docs/examples/paper-plain-forward.yaml",
        "--out",
        path.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(1), "{}", text(&out));
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.contains("FAILS"), "{stdout}");
    let page = std::fs::read_to_string(&path).unwrap();
    assert!(page.contains("<span class=\"fail\">FAILS"));
    // Each failure names its check and frame.
    assert!(
        page.contains("<tr><td>margin</td><td>"),
        "no margin failure listed"
    );
}

fn assert_one_line_error(out: &Output, status: i32, needle: &str) {
    assert_eq!(out.status.code(), Some(status), "{}", text(out));
    let stderr = String::from_utf8_lossy(&out.stderr);
    let lines: Vec<&str> = stderr.lines().filter(|l| !l.trim().is_empty()).collect();
    assert_eq!(lines.len(), 1, "not one line: {stderr}");
    assert!(lines[0].contains(needle), "{stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
}

#[test]
fn a_bad_gait_name_is_one_line_status_2_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("report.html");
    let out = spider_gait(&["report", "no-such-gait", "--out", path.to_str().unwrap()]);
    assert_one_line_error(
        &out,
        2,
        "gait 'no-such-gait' is neither a file nor the name of one",
    );
    assert_eq!(
        std::fs::read_dir(dir.path()).unwrap().count(),
        0,
        "something was written"
    );
}

#[test]
fn an_unwritable_path_is_one_line_status_3_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    // A folder that does not exist, and a "folder" that is a file.
    std::fs::write(dir.path().join("file"), b"x").unwrap();
    for path in [
        dir.path().join("missing/report.html"),
        dir.path().join("file/report.html"),
    ] {
        let out = spider_gait(&[
            "report",
            "forward",
            "--no-transitions",
            "--out",
            path.to_str().unwrap(),
        ]);
        assert_one_line_error(&out, 3, "cannot write the report");
        let left: Vec<_> = std::fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(
            left,
            vec![std::ffi::OsString::from("file")],
            "something was written"
        );
        assert_eq!(std::fs::read(dir.path().join("file")).unwrap(), b"x");
    }
}

#[test]
fn physics_results_in_the_folder_are_summarised_and_a_broken_file_is_named() {
    let dir = tempfile::tempdir().unwrap();
    let physics = dir.path().join("physics");
    std::fs::create_dir(&physics).unwrap();
    // A time series in the columns of `spider-run physics --out`: forward's
    // cycle is 6.30 s; the body steps 100 mm forward half-way, rolls 2°.
    let mut csv = String::from(
        "t_s,body_x_mm,body_y_mm,body_z_mm,roll_deg,pitch_deg,yaw_deg,clearance_leg1_mm,torque_L11_nm,torque_L23_nm\n",
    );
    for k in 0..630 {
        let t = f64::from(k) * 0.01;
        let x = if t < 3.0 { 0.0 } else { 100.0 };
        let roll = if k == 300 { -2.0 } else { 0.5 };
        csv.push_str(&format!(
            "{t:.3},{x:.3},0.000,158.000,{roll:.3},0.250,0.100,0.000,0.1000,-0.9000\n"
        ));
    }
    std::fs::write(physics.join("forward-physics.csv"), csv).unwrap();
    std::fs::write(
        physics.join("left-physics.csv"),
        "t_s,body_x_mm\n0.0,zero\n",
    )
    .unwrap();
    let path = dir.path().join("report.html");
    let out = spider_gait(&[
        "report",
        "forward",
        "left",
        "--no-transitions",
        "--out",
        path.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", text(&out));
    let page = std::fs::read_to_string(&path).unwrap();
    assert!(
        page.contains("physics/forward-physics.csv</code>"),
        "forward's physics missing"
    );
    assert!(
        page.contains("630 samples over 6.30 s, 1 whole cycles; the body advanced 100.0 mm per cycle along the gait's direction (0.965 of the planned stride of 103.6 mm)"),
        "forward's physics summary"
    );
    assert!(page.contains("largest roll 2.00 °, pitch 0.25 °; lowest body 158.0 mm; largest joint torque 0.90 N·m (L23)"));
    assert!(
        page.contains(
            "physics/left-physics.csv cannot be read</span>: no column &#39;body_y_mm&#39;"
        ),
        "left's broken file"
    );
    assert_eq!(page.matches("Not run: no <code>").count(), 0);
}

/// Every file under `dir` but the plots and the report, with its bytes.
fn tables(dir: &Path) -> Vec<(PathBuf, Vec<u8>)> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            let rel = p.strip_prefix(dir).unwrap().to_path_buf();
            if rel.starts_with("plots") || rel == Path::new("report.html") {
                continue;
            }
            if p.is_dir() {
                stack.push(p);
            } else {
                out.push((rel, std::fs::read(&p).unwrap()));
            }
        }
    }
    out.sort();
    out
}

#[test]
fn the_main_job_writes_the_report_and_not_a_byte_of_its_tables_changes() {
    let dir = tempfile::tempdir().unwrap();
    let run = |name: &str, extra: &[&str]| -> PathBuf {
        let out_dir = dir.path().join(name);
        let mut args = vec![
            "export",
            "--gaits",
            "gaits/forward.yaml",
            "gaits/left.yaml",
            "--plot-size",
            "400x300",
            "--out",
            out_dir.to_str().unwrap(),
        ];
        args.extend_from_slice(extra);
        let out = spider_gait(&args);
        assert!(out.status.success(), "{}", text(&out));
        out_dir
    };
    let with = run("with", &[]);
    let without = run("without", &["--no-report"]);
    let plain = run("plain", &["--no-plots"]);
    let page =
        std::fs::read_to_string(with.join("report.html")).expect("export writes report.html");
    assert!(
        !without.join("report.html").exists(),
        "--no-report wrote a report"
    );
    assert!(
        !plain.join("report.html").exists(),
        "--no-plots wrote a report"
    );
    let tables_with = tables(&with);
    assert!(
        tables_with
            .iter()
            .any(|(p, _)| p == Path::new("manifest.json"))
    );
    assert_eq!(tables_with, tables(&without), "the report changed a table");
    assert_eq!(tables_with, tables(&plain), "the report changed a table");
    // The export's report covers its gaits and its 2 transitions.
    assert_eq!(view_data(&page).as_array().unwrap().len(), 2);
    assert!(page.contains("Transitions: 2 planned"));
}

// ---------------------------------------------------------------- browser

/// The Chromium binary of scripts/browser.sh (installed there where
/// missing), or `None` when the browser tests are skipped.
fn chromium() -> Option<PathBuf> {
    static BROWSER: OnceLock<Option<PathBuf>> = OnceLock::new();
    BROWSER
        .get_or_init(|| {
            let ci = std::env::var("CI").is_ok_and(|v| v == "true");
            if std::env::var("SPIDER_BROWSER").as_deref() == Ok("skip") {
                assert!(!ci, "SPIDER_BROWSER=skip under CI=true: the report must be tested in a browser in CI");
                eprintln!("SPIDER_BROWSER=skip: the report is not tested in a browser");
                return None;
            }
            let out = Command::new("bash")
                .arg(root().join("scripts/browser.sh"))
                .output()
                .expect("bash runs");
            assert!(
                out.status.success(),
                "scripts/browser.sh found no Chromium and could not install one (SPIDER_BROWSER=skip skips these tests outside CI):\n{}",
                text(&out)
            );
            let path = String::from_utf8_lossy(&out.stdout).trim().to_string();
            Some(PathBuf::from(path))
        })
        .clone()
}

const WINDOW: (u32, u32) = (1280, 900);

/// Runs headless Chromium on `page` (a file) with `hash` and `extra`
/// arguments; returns stdout and stderr.
fn run_chromium(browser: &Path, page: &Path, hash: &str, extra: &[String]) -> (String, String) {
    let profile = tempfile::tempdir().unwrap();
    let url = format!("file://{}{hash}", page.display());
    let out = Command::new(browser)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--no-first-run",
            "--disable-extensions",
            "--hide-scrollbars",
            "--force-device-scale-factor=1",
            "--enable-logging=stderr",
            "--v=0",
            &format!("--window-size={},{}", WINDOW.0, WINDOW.1),
            &format!("--user-data-dir={}", profile.path().display()),
        ])
        .args(extra)
        .arg(&url)
        .output()
        .expect("chromium runs");
    let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(out.status.success(), "chromium failed on {url}:\n{stderr}");
    (stdout, stderr)
}

/// What the page reported about itself: its recorded errors (`#page-errors`
/// with its `data-count`) and the result of its self-test.
fn page_state(dom: &str) -> (usize, String, Option<String>) {
    let tag = dom
        .find("<pre id=\"page-errors\" data-count=\"")
        .expect("the DOM has #page-errors");
    let rest = &dom[tag..];
    let count_at = rest.find("data-count=\"").unwrap() + 12;
    let count: usize = rest[count_at..rest[count_at..].find('"').unwrap() + count_at]
        .parse()
        .unwrap();
    let body = &rest[rest.find('>').unwrap() + 1..rest.find("</pre>").unwrap()];
    let selftest = dom
        .find("<pre id=\"page-selftest\" data-result=")
        .map(|at| {
            let r = &dom[at..];
            r[..r.find("</pre>").unwrap()].to_string()
        });
    (count, body.to_string(), selftest)
}

/// Console messages in Chromium's log.
fn console_lines(stderr: &str) -> Vec<&str> {
    stderr.lines().filter(|l| l.contains(":CONSOLE")).collect()
}

#[test]
fn the_report_loads_in_chromium_without_errors_and_its_slider_moves_the_view() {
    let Some(browser) = chromium() else { return };
    let (path, _) = default_report();
    let started = std::time::Instant::now();
    let (dom, log) = run_chromium(
        &browser,
        path,
        "#frame=0&selftest=1",
        &["--dump-dom".to_string()],
    );
    let (errors, listed, selftest) = page_state(&dom);
    assert_eq!(errors, 0, "the page recorded errors: {listed}");
    assert!(
        console_lines(&log).is_empty(),
        "console messages: {:?}",
        console_lines(&log)
    );
    let selftest = selftest.expect("the self-test ran");
    eprintln!("{selftest}");
    assert!(
        selftest.contains("data-result=\"pass\""),
        "the page's self-test failed: {selftest}"
    );
    assert!(
        selftest.contains("ok moving the slider from 0 to"),
        "{selftest}"
    );
    eprintln!(
        "chromium --dump-dom: {:.1} s",
        started.elapsed().as_secs_f64()
    );
}

#[test]
fn an_error_put_into_the_page_is_seen() {
    let Some(browser) = chromium() else { return };
    let (_, page) = default_report();
    let dir = tempfile::tempdir().unwrap();
    let broken = dir.path().join("broken.html");
    let page = page.replacen(
        "</body>",
        "<script>console.error('logged by the test'); null.injectedByTheTest();</script></body>",
        1,
    );
    std::fs::write(&broken, page).unwrap();
    let (dom, log) = run_chromium(&browser, &broken, "#frame=0", &["--dump-dom".to_string()]);
    let (errors, listed, _) = page_state(&dom);
    assert_eq!(errors, 2, "{listed}");
    assert!(
        listed.contains("console.error: logged by the test"),
        "{listed}"
    );
    assert!(
        listed.contains("uncaught: ") && listed.contains("injectedByTheTest"),
        "{listed}"
    );
    assert!(console_lines(&log).len() >= 2, "chromium's log: {log}");
}

/// The bounding box of the pixels of the view's background colour: the
/// canvas.
fn canvas_box(rgb: &[u8], width: usize) -> (usize, usize, usize, usize) {
    let (mut x0, mut y0, mut x1, mut y1) = (usize::MAX, usize::MAX, 0, 0);
    for (i, px) in rgb.chunks_exact(3).enumerate() {
        if px == [0xee, 0xf3, 0xf8] {
            let (x, y) = (i % width, i / width);
            x0 = x0.min(x);
            y0 = y0.min(y);
            x1 = x1.max(x);
            y1 = y1.max(y);
        }
    }
    (x0, y0, x1, y1)
}

fn screenshot(browser: &Path, page: &Path, hash: &str, file: &Path) -> (Vec<u8>, usize, usize) {
    let (_, log) = run_chromium(
        browser,
        page,
        hash,
        &[format!("--screenshot={}", file.display())],
    );
    assert!(
        console_lines(&log).is_empty(),
        "console messages: {:?}",
        console_lines(&log)
    );
    let decoder = png::Decoder::new(std::fs::File::open(file).unwrap());
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    let (w, h) = (info.width as usize, info.height as usize);
    let channels = match info.color_type {
        png::ColorType::Rgb => 3,
        png::ColorType::Rgba => 4,
        other => panic!("unexpected PNG colour type {other:?}"),
    };
    let rgb: Vec<u8> = buf[..w * h * channels]
        .chunks_exact(channels)
        .flat_map(|p| [p[0], p[1], p[2]])
        .collect();
    (rgb, w, h)
}

#[test]
fn screenshots_of_two_frames_show_a_drawn_view_that_differs() {
    let Some(browser) = chromium() else { return };
    let (path, _) = default_report();
    let target = root().join("target");
    let shots = [
        ("#frame=0", target.join("report-screenshot-0.png")),
        ("#frame=100", target.join("report-screenshot.png")),
    ];
    let started = std::time::Instant::now();
    let images: Vec<(Vec<u8>, usize, usize)> = shots
        .iter()
        .map(|(hash, file)| screenshot(&browser, path, hash, file))
        .collect();
    eprintln!(
        "two screenshots in {:.1} s: {}",
        started.elapsed().as_secs_f64(),
        shots
            .iter()
            .map(|s| s.1.display().to_string())
            .collect::<Vec<_>>()
            .join(", ")
    );
    let (a, w, h) = &images[0];
    assert_eq!(
        (*w, *h),
        (WINDOW.0 as usize, WINDOW.1 as usize),
        "window size"
    );
    let (x0, y0, x1, y1) = canvas_box(a, *w);
    assert!(
        x1 > x0 + 600 && y1 > y0 + 300,
        "no canvas of the view in the screenshot: ({x0}, {y0})-({x1}, {y1})"
    );
    let b = &images[1].0;
    let (mut drawn, mut differ, mut total) = (0usize, 0usize, 0usize);
    for y in y0..=y1 {
        for x in x0..=x1 {
            let i = 3 * (y * w + x);
            total += 1;
            if a[i..i + 3] != [0xee, 0xf3, 0xf8] {
                drawn += 1;
            }
            if a[i..i + 3] != b[i..i + 3] {
                differ += 1;
            }
        }
    }
    assert!(
        drawn * 10 > total,
        "the view is blank: {drawn} of {total} pixels drawn"
    );
    assert!(
        differ * 200 > total,
        "frames 0 and 100 look the same: {differ} of {total} pixels differ"
    );
}
