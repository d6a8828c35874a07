//! The layout of every chart at the sizes a report uses (a one-column
//! figure, 800×560, and a slide, 1280×720): every title, label and legend
//! entry lies inside the image, no two texts overlap, and no text covers a
//! plotted curve. Read from the SVG: each `<text>` is measured with the
//! bundled font (the metrics plotters lays it out with), each curve is a
//! `<polyline>` of more than two points.
//!
//! The simulator's world pictures (`spider-run sim`) and the physics
//! charts (`spider-run physics`) are checked the same way, on the shipped
//! worlds and the forward gait.
//!
//! The animation's layout is checked on its PNG stills the same way is not
//! possible (no text positions in a bitmap): its legend is a strip of its
//! own, outside both views, by construction (src/plot/animation.rs).

use std::path::{Path, PathBuf};

use plotters::style::{FontDesc, FontFamily, FontStyle};
use spider_kit::gait;
use spider_kit::plot::{self, PlotFormat, PlotOptions};
use spider_kit::robot::{self, LegId};

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// The sizes a report uses: a one-column paper figure and a slide.
const SIZES: [(u32, u32); 2] = [(800, 560), (1280, 720)];

/// A text's box in pixels: left, top, right, bottom.
#[derive(Debug, Clone, Copy)]
struct Box2 {
    l: f64,
    t: f64,
    r: f64,
    b: f64,
}

impl Box2 {
    fn overlaps(&self, o: &Box2) -> bool {
        self.l < o.r && o.l < self.r && self.t < o.b && o.t < self.b
    }
    fn contains(&self, (x, y): (f64, f64)) -> bool {
        x > self.l && x < self.r && y > self.t && y < self.b
    }
}

fn attr(tag: &str, name: &str) -> Option<String> {
    let key = format!(" {name}=\"");
    let at = tag.find(&key)? + key.len();
    let end = tag[at..].find('"')?;
    Some(tag[at..at + end].to_string())
}

/// Every `<text>` of an SVG as (content, box).
fn texts(svg: &str) -> Vec<(String, Box2)> {
    plot::register_fonts();
    let mut out = Vec::new();
    let mut rest = svg;
    while let Some(at) = rest.find("<text ") {
        let tag_end = at + rest[at..].find('>').unwrap();
        let tag = &rest[at..tag_end];
        let close = tag_end + rest[tag_end..].find("</text>").unwrap();
        let content = rest[tag_end + 1..close]
            .trim()
            .replace("&apos;", "'")
            .replace("&amp;", "&")
            .replace("&lt;", "<")
            .replace("&gt;", ">")
            .replace("&quot;", "\"")
            .replace("&#39;", "'");
        rest = &rest[close..];
        let num = |n: &str| attr(tag, n).and_then(|v| v.parse::<f64>().ok());
        let (x, y) = (num("x").unwrap(), num("y").unwrap());
        // plotters writes the font size divided by 1.24.
        let px = num("font-size").unwrap() * 1.24;
        let bold = attr(tag, "font-weight").as_deref() == Some("bold");
        let style = if bold {
            FontStyle::Bold
        } else {
            FontStyle::Normal
        };
        let (w, _) = FontDesc::new(FontFamily::SansSerif, px, style)
            .box_size(&content)
            .unwrap();
        let (w, h) = (f64::from(w), px * 0.95);
        let anchor = attr(tag, "text-anchor").unwrap_or_else(|| "start".into());
        let rotated = attr(tag, "transform").is_some_and(|t| t.contains("rotate"));
        let (l, r) = match anchor.as_str() {
            "middle" => (x - w / 2.0, x + w / 2.0),
            "end" => (x - w, x),
            _ => (x, x + w),
        };
        // dy 0.76em puts the top of the text at y; a rotated axis title
        // runs up the page around (x, y).
        let bx = if rotated {
            Box2 {
                l: x,
                t: y - (r - l) / 2.0,
                r: x + h,
                b: y + (r - l) / 2.0,
            }
        } else {
            Box2 {
                l,
                t: y,
                r,
                b: y + h,
            }
        };
        out.push((content, bx));
    }
    out
}

/// The vertices of every curve (a polyline of more than two points).
fn curves(svg: &str) -> Vec<Vec<(f64, f64)>> {
    svg.split("<polyline ")
        .skip(1)
        .filter_map(|s| {
            let tag = &s[..s.find('>').unwrap()];
            let pts: Vec<(f64, f64)> = attr(&format!(" {tag}"), "points")?
                .split_whitespace()
                .filter_map(|p| {
                    let (a, b) = p.split_once(',')?;
                    Some((a.parse().ok()?, b.parse().ok()?))
                })
                .collect();
            (pts.len() > 2).then_some(pts)
        })
        .collect()
}

/// Whether the segment a→b passes through `bx` (sampled every pixel).
fn crosses(bx: &Box2, a: (f64, f64), b: (f64, f64)) -> bool {
    let n = ((b.0 - a.0).abs().max((b.1 - a.1).abs()).ceil() as usize).max(1);
    (0..=n).any(|k| {
        let t = k as f64 / n as f64;
        bx.contains((a.0 + (b.0 - a.0) * t, a.1 + (b.1 - a.1) * t))
    })
}

/// The layout faults of one SVG of `size`.
fn faults(svg: &str, (w, h): (u32, u32)) -> Vec<String> {
    let texts = texts(svg);
    let curves = curves(svg);
    let mut out = Vec::new();
    for (i, (text, bx)) in texts.iter().enumerate() {
        if bx.l < -0.5 || bx.t < -0.5 || bx.r > f64::from(w) + 0.5 || bx.b > f64::from(h) + 0.5 {
            out.push(format!("'{text}' {bx:?} leaves the {w}x{h} image"));
        }
        for (other, ob) in &texts[i + 1..] {
            // Shrunk by a pixel: touching is fine, covering is not.
            let shrunk = Box2 {
                l: bx.l + 1.0,
                t: bx.t + 1.0,
                r: bx.r - 1.0,
                b: bx.b - 1.0,
            };
            if shrunk.overlaps(ob) && !text.trim().is_empty() && !other.trim().is_empty() {
                out.push(format!("'{text}' {bx:?} overlaps '{other}' {ob:?}"));
            }
        }
        for c in &curves {
            if c.windows(2).any(|s| crosses(bx, s[0], s[1])) {
                out.push(format!("'{text}' {bx:?} covers a curve"));
                break;
            }
        }
    }
    out
}

/// Every chart of the gaits below, drawn as SVG at `size` into a folder.
fn draw_all(size: (u32, u32)) -> (tempfile::TempDir, Vec<PathBuf>) {
    let robot = robot::load(&root().join("robots/spider.yaml")).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let opts = PlotOptions {
        formats: vec![PlotFormat::Svg],
        size,
        animation: false,
    };
    let mut files = Vec::new();
    let mut forward = None;
    // A straight gait, a turn, a sideways one, and the paper's plain
    // sequence (which fails its checks and is marked so).
    for gait in [
        "gaits/forward.yaml",
        "gaits/turn-left.yaml",
        "gaits/left.yaml",
        "docs/examples/paper-plain-forward.yaml",
    ] {
        let spec = gait::load(&root().join(gait)).unwrap();
        let table = gait::plan(&robot, &spec).unwrap();
        files.extend(plot::gait_plots(&robot, &table, dir.path(), &opts).unwrap());
        if forward.is_none() {
            forward = Some(table);
        }
    }
    let forward = forward.unwrap();
    for leg in [LegId::FrontRight, LegId::BackLeft] {
        let map = spider_kit::reach::workspace_map(&robot, leg, 2.0);
        let path = dir.path().join(format!("reach-leg{}.svg", leg.number()));
        // tests/kinematics.rs checks where the stance lies on the map.
        let stance = spider_kit::reach::stance_on_map(&robot, leg, &forward);
        assert!(stance.is_some());
        plot::workspace_plot(&map, stance.as_ref(), &path, size).unwrap();
        files.push(path);
    }
    (dir, files)
}

/// The layout faults of every SVG among `files`, drawn at `size`, each
/// line naming the file and the size.
fn faults_of_files(files: &[PathBuf], size: (u32, u32)) -> Vec<String> {
    let mut all = Vec::new();
    for f in files
        .iter()
        .filter(|f| f.extension().is_some_and(|e| e == "svg"))
    {
        let svg = std::fs::read_to_string(f).unwrap();
        assert!(!texts(&svg).is_empty(), "{} has no text", f.display());
        for fault in faults(&svg, size) {
            all.push(format!("{} at {}x{}: {fault}", f.display(), size.0, size.1));
        }
    }
    all
}

fn assert_no_faults(all: &[String]) {
    assert!(
        all.is_empty(),
        "{} layout faults:\n{}",
        all.len(),
        all.join("\n")
    );
}

#[test]
fn every_chart_keeps_its_text_inside_and_off_the_data_at_report_sizes() {
    let mut all = Vec::new();
    for size in SIZES {
        let (_dir, files) = draw_all(size);
        assert!(files.len() >= 4 * 8 + 2, "{} charts", files.len());
        all.extend(faults_of_files(&files, size));
    }
    assert_no_faults(&all);
}

#[test]
fn the_simulator_pictures_keep_their_text_inside_and_off_the_data_at_report_sizes() {
    use spider_kit::export::{ExportOptions, Format, GaitSource, export};
    use spider_kit::runtime::{Gait, TableSet, policy, sim};

    let robot_file = root().join("robots/spider.yaml");
    let robot = robot::load(&robot_file).unwrap();
    let tables = tempfile::tempdir().unwrap();
    let gaits: Vec<GaitSource> = Gait::ALL
        .iter()
        .map(|g| {
            GaitSource::load(&root().join("gaits").join(format!("{}.yaml", g.name()))).unwrap()
        })
        .collect();
    let opts = ExportOptions::new(tables.path(), vec![Format::Binary]);
    let source = robot::load_file(&robot_file).unwrap().1;
    export(&robot, &source, &gaits, &opts, &mut |_| {}).unwrap();
    // What `spider-run sim` plays: the shipped policy and its tables.
    let policy = policy::load(&root().join("robots/controller.yaml")).unwrap();
    let set = TableSet::load(tables.path(), &policy.gaits()).unwrap();
    let mut all = Vec::new();
    for name in ["corridor", "dead-end", "corner"] {
        let world = sim::world::load(&root().join("worlds").join(format!("{name}.yaml"))).unwrap();
        let report = sim::simulate(&robot, &world, &set, policy.clone()).unwrap();
        for size in SIZES {
            let dir = tempfile::tempdir().unwrap();
            let files = plot::sim_plots(&world, &report, dir.path(), size).unwrap();
            assert_eq!(files.len(), 2, "{files:?}");
            all.extend(faults_of_files(&files, size));
        }
    }
    assert_no_faults(&all);
}

#[cfg(feature = "physics")]
#[test]
fn the_physics_charts_keep_their_text_inside_and_off_the_data_at_report_sizes() {
    use spider_kit::export::encode;
    use spider_kit::physics::{PhysicsOptions, PlayTable, simulate};
    use spider_kit::runtime::LoadedTable;
    use spider_kit::spider_table::ValueUnit;

    let robot = robot::load(&root().join("robots/spider.yaml")).unwrap();
    let file = root().join("gaits/forward.yaml");
    let table = gait::plan(&robot, &gait::load(&file).unwrap()).unwrap();
    let enc = encode(&robot, &table, ValueUnit::PwmMicroseconds).unwrap();
    let loaded = LoadedTable::from_bytes(&enc.binary, &file, enc.gait_id).unwrap();
    let play = PlayTable::from_loaded(&robot, &loaded).unwrap();
    // Two cycles: the cycle marks and their legend entry are drawn.
    let options = PhysicsOptions {
        cycles: 2,
        ..PhysicsOptions::default()
    };
    let run = simulate(&robot, &play, &options, &mut |_| {}).unwrap();
    let mut all = Vec::new();
    for size in SIZES {
        let dir = tempfile::tempdir().unwrap();
        let files = plot::physics::physics_plots(&run, dir.path(), size).unwrap();
        assert_eq!(files.len(), 8, "{files:?}");
        let svg = std::fs::read_to_string(dir.path().join("forward-physics-body.svg")).unwrap();
        assert!(
            svg.contains("start of a cycle"),
            "no cycle mark in the legend"
        );
        all.extend(faults_of_files(&files, size));
    }
    assert_no_faults(&all);
}

#[test]
fn the_layout_check_finds_text_off_the_image_on_a_curve_or_on_another_text() {
    // The check itself, on hand-made SVG: each fault is found.
    let text = |x: u32, y: u32, s: &str| {
        format!(
            "<text x=\"{x}\" y=\"{y}\" dy=\"0.76em\" text-anchor=\"start\" font-family=\"sans-serif\" font-size=\"12\">{s}</text>"
        )
    };
    let size = (200, 100);
    let clean = text(10, 10, "inside");
    assert!(
        faults(&clean, size).is_empty(),
        "{:?}",
        faults(&clean, size)
    );
    let off = text(180, 10, "far too long to fit");
    assert!(faults(&off, size)[0].contains("leaves"));
    let two = format!("{}{}", text(10, 10, "first"), text(14, 12, "second"));
    assert!(faults(&two, size)[0].contains("overlaps"));
    let on_curve = format!(
        "{}<polyline fill=\"none\" points=\"0,15 50,15 100,15 \"/>",
        text(10, 10, "label")
    );
    assert!(faults(&on_curve, size)[0].contains("covers a curve"));
}

#[test]
fn a_chart_of_a_failing_gait_says_so_and_a_passing_one_does_not() {
    let (dir, _) = draw_all(SIZES[0]);
    for (stem, fails) in [("paper-plain-forward", true), ("forward", false)] {
        for chart in ["leg1", "joints", "margin", "feet-top", "swing-side"] {
            let svg =
                std::fs::read_to_string(dir.path().join(format!("{stem}-{chart}.svg"))).unwrap();
            assert_eq!(
                svg.contains("THIS GAIT FAILS ITS CHECKS"),
                fails,
                "{stem}-{chart}"
            );
        }
    }
}
