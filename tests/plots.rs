//! Plots: every chart for every shipped gait, decoded and inspected (PNG
//! size and content, SVG as XML with legends and axis titles, GIF frame
//! count), the data behind the charts against the table, determinism, and
//! no font library linked.
//!
//! New plot tests go here; CLI behaviour of `spider-gait plot` and
//! `spider-ik workspace` goes in tests/cli/.

use std::path::{Path, PathBuf};
use std::sync::LazyLock;

use spider_kit::gait;
use spider_kit::plot::{self, PlotFormat, PlotOptions, series};
use spider_kit::robot::{self, LegId, Robot};
use spider_kit::table::GaitTable;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

static ROBOT: LazyLock<Robot> =
    LazyLock::new(|| robot::load(&root().join("robots/spider.yaml")).unwrap());

static TABLES: LazyLock<Vec<GaitTable>> = LazyLock::new(|| {
    ["backward", "forward", "left", "right"]
        .iter()
        .map(|n| {
            let spec = gait::load(&root().join("gaits").join(format!("{n}.yaml"))).unwrap();
            gait::plan(&ROBOT, &spec).unwrap()
        })
        .collect()
});

const SIZE: (u32, u32) = (640, 420);

/// Every plot of every shipped gait, drawn once into one folder.
static PLOTS: LazyLock<(tempfile::TempDir, Vec<PathBuf>)> = LazyLock::new(|| {
    let dir = tempfile::tempdir().unwrap();
    let opts = PlotOptions {
        formats: vec![PlotFormat::Png, PlotFormat::Svg],
        size: SIZE,
        animation: true,
    };
    let mut files = Vec::new();
    for table in TABLES.iter() {
        files.extend(plot::gait_plots(&ROBOT, table, dir.path(), &opts).unwrap());
    }
    (dir, files)
});

fn decode_png(path: &Path) -> (u32, u32, Vec<u8>, png::ColorType) {
    let decoder = png::Decoder::new(std::fs::File::open(path).unwrap());
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    buf.truncate(info.buffer_size());
    (info.width, info.height, buf, info.color_type)
}

#[test]
fn every_plot_is_made_for_every_shipped_gait() {
    let (dir, files) = &*PLOTS;
    for table in TABLES.iter() {
        let g = &table.gait_name;
        let mut want: Vec<String> = Vec::new();
        for stem in [
            "leg1",
            "leg2",
            "leg3",
            "leg4",
            "joints",
            "margin",
            "feet-top",
            "swing-side",
        ] {
            for ext in ["png", "svg"] {
                want.push(format!("{g}-{stem}.{ext}"));
            }
        }
        want.push(format!("{g}.gif"));
        for name in want {
            let path = dir.path().join(&name);
            assert!(files.contains(&path), "{name} not reported");
            assert!(
                std::fs::metadata(&path).unwrap().len() > 1000,
                "{name} is tiny"
            );
        }
    }
    assert_eq!(files.len(), 4 * 17);
}

#[test]
fn pngs_have_the_requested_size_and_are_not_blank() {
    let (_, files) = &*PLOTS;
    for path in files
        .iter()
        .filter(|p| p.extension().is_some_and(|e| e == "png"))
    {
        let (w, h, pixels, color) = decode_png(path);
        assert_eq!((w, h), SIZE, "{}", path.display());
        assert_eq!(color, png::ColorType::Rgb, "{}", path.display());
        let distinct: std::collections::BTreeSet<&[u8]> = pixels.chunks_exact(3).collect();
        assert!(
            distinct.len() > 20,
            "{}: only {} colours",
            path.display(),
            distinct.len()
        );
        // Text in the title area: dark pixels in the top 32 rows.
        let title = &pixels[..(w as usize) * 32 * 3];
        let dark = title
            .chunks_exact(3)
            .filter(|p| p.iter().all(|&c| c < 100))
            .count();
        assert!(
            dark > 200,
            "{}: {dark} dark pixels in the title area",
            path.display()
        );
    }
}

#[test]
fn svgs_parse_and_name_the_joints_and_axes() {
    let (dir, _) = &*PLOTS;
    for table in TABLES.iter() {
        let g = &table.gait_name;
        let text = |stem: &str| {
            std::fs::read_to_string(dir.path().join(format!("{g}-{stem}.svg"))).unwrap()
        };
        for leg in LegId::ALL {
            let svg = text(&format!("leg{}", leg.number()));
            let doc = roxmltree::Document::parse(&svg)
                .unwrap_or_else(|e| panic!("{g} leg{}: {e}", leg.number()));
            let words: Vec<&str> = doc.descendants().filter_map(|n| n.text()).collect();
            for (j, part) in (1..=3).zip(["coxa", "femur", "tibia"]) {
                let key = format!("{} ({part})", leg.joint_name(j));
                assert!(
                    words.iter().any(|w| w.trim() == key),
                    "{g} leg{}: legend {key}",
                    leg.number()
                );
            }
            assert!(
                words.iter().any(|w| w.trim() == "joint angle (deg)"),
                "{g}: y axis title"
            );
            assert!(
                words
                    .iter()
                    .any(|w| w.trim() == "walking sequence step (frame)"),
                "{g}: x axis title"
            );
            assert!(
                words
                    .iter()
                    .any(|w| w.contains("Changes in angles of respective joint"))
            );
        }
        let grid = text("joints");
        let doc = roxmltree::Document::parse(&grid).unwrap();
        let words: Vec<&str> = doc
            .descendants()
            .filter_map(|n| n.text())
            .map(str::trim)
            .collect();
        // The paper's order (Figs. 7-10: Leg1 FR, Leg2 FL, Leg3 BL, Leg4
        // BR), each panel naming its joints, one legend for the three.
        let mut panels: Vec<&str> = words
            .iter()
            .copied()
            .filter(|w| w.starts_with("Fig. "))
            .collect();
        // An element and its text node both carry the text.
        panels.dedup();
        assert_eq!(panels.len(), 4, "{g} 2x2: {panels:?}");
        for (k, (panel, leg)) in panels.iter().zip(LegId::ALL).enumerate() {
            let n = leg.number();
            assert!(
                panel.starts_with(&format!("Fig. {}: {leg}", 7 + k)),
                "{g}: {panel}"
            );
            assert!(panel.ends_with(&format!("(L{n}1-L{n}3)")), "{g}: {panel}");
        }
        for key in ["Li1 (coxa)", "Li2 (femur)", "Li3 (tibia)"] {
            assert!(words.contains(&key), "{g} 2x2: {key}");
        }
        for stem in ["margin", "feet-top", "swing-side"] {
            roxmltree::Document::parse(&text(stem)).unwrap_or_else(|e| panic!("{g}-{stem}: {e}"));
        }
        assert!(text("margin").contains("margin (mm)"));
        assert!(text("margin").contains("near the minimum"));
        assert!(text("margin").contains("required minimum"));
    }
}

/// The GIF's frames as whole RGB images, composed as a viewer does
/// (each frame's rectangle over the last, transparent pixels kept).
fn composed_gif_frames(path: &Path) -> (u32, u32, Vec<Vec<u8>>) {
    let mut options = gif::DecodeOptions::new();
    options.set_color_output(gif::ColorOutput::Indexed);
    let mut d = options
        .read_info(std::fs::File::open(path).unwrap())
        .unwrap();
    let (w, h) = (u32::from(d.width()), u32::from(d.height()));
    let palette = d.global_palette().unwrap().to_vec();
    let mut canvas = vec![255u8; (w * h * 3) as usize];
    let mut out = Vec::new();
    while let Some(f) = d.read_next_frame().unwrap() {
        assert_eq!(f.dispose, gif::DisposalMethod::Keep);
        for y in 0..usize::from(f.height) {
            for x in 0..usize::from(f.width) {
                let i = f.buffer[y * usize::from(f.width) + x];
                if Some(i) == f.transparent {
                    continue;
                }
                let at = ((usize::from(f.top) + y) * w as usize + usize::from(f.left) + x) * 3;
                canvas[at..at + 3]
                    .copy_from_slice(&palette[usize::from(i) * 3..usize::from(i) * 3 + 3]);
            }
        }
        out.push(canvas.clone());
    }
    (w, h, out)
}

#[test]
fn every_gif_frame_shows_its_table_frame_and_the_gifs_stay_under_500_kb() {
    // Each GIF frame stores only what changed: composed, frame k must be
    // the still of frame k (drawn whole), up to the palette's rounding
    // (half a step of the 6-level colour cube).
    let (dir, _) = &*PLOTS;
    let table = &TABLES[1];
    let gif_path = dir.path().join(format!("{}.gif", table.gait_name));
    let (w, h, frames) = composed_gif_frames(&gif_path);
    assert_eq!(frames.len(), table.frames.len());
    assert_eq!((w, h), plot::animation_size(SIZE));
    let n = table.frames.len();
    for k in [0, 1, 99, n / 2, n - 1] {
        let still = dir.path().join(format!("still-{k}.png"));
        plot::animation_still(&ROBOT, table, k, &still, (w, h)).unwrap();
        let (sw, sh, rgb, color) = decode_png(&still);
        assert_eq!((sw, sh, color), (w, h, png::ColorType::Rgb));
        let worst = rgb
            .iter()
            .zip(&frames[k])
            .map(|(a, b)| a.abs_diff(*b))
            .max()
            .unwrap();
        assert!(
            worst <= 26,
            "frame {k}: a pixel is {worst} levels off its still"
        );
        if k > 0 {
            assert_ne!(frames[k], frames[k - 1], "frame {k} shows a change");
        }
    }
    // At the size the main job draws (1000x700 asked: 640x320).
    let big = tempfile::tempdir().unwrap();
    for table in TABLES.iter() {
        let path = big.path().join("a.gif");
        plot::gait_animation(&ROBOT, table, &path, plot::animation_size((1000, 700))).unwrap();
        let bytes = std::fs::metadata(&path).unwrap().len();
        assert!(bytes < 500_000, "{}.gif: {bytes} bytes", table.gait_name);
    }
}

#[test]
fn the_gif_of_a_failing_gait_says_so_in_red_and_a_passing_one_does_not() {
    // The paper's plain sequence tips (it fails its margin check): its
    // GIF's title strip is the red band in every frame; forward's is white.
    let spec = gait::load(&root().join("docs/examples/paper-plain-forward.yaml")).unwrap();
    let plain = gait::plan(&ROBOT, &spec).unwrap();
    assert!(!gait::check(&ROBOT, &plain).passed());
    let dir = tempfile::tempdir().unwrap();
    for (table, fails) in [(&plain, true), (&TABLES[1], false)] {
        let path = dir.path().join(format!("{}.gif", table.gait_name));
        plot::gait_animation(&ROBOT, table, &path, (640, 320)).unwrap();
        let (w, _, frames) = composed_gif_frames(&path);
        for (k, rgb) in frames.iter().enumerate().step_by(37) {
            // The title strip (the top 30 rows): red pixels, or none.
            let red = rgb[..(w * 30 * 3) as usize]
                .chunks_exact(3)
                .filter(|p| p[0] > 150 && p[1] < 60 && p[2] < 60)
                .count();
            let share = red as f64 / f64::from(w * 30);
            if fails {
                assert!(share > 0.7, "{} frame {k}: {share:.2} red", table.gait_name);
            } else {
                assert_eq!(red, 0, "{} frame {k}", table.gait_name);
            }
        }
    }
}

#[test]
fn the_gif_has_one_frame_per_table_frame() {
    let (dir, _) = &*PLOTS;
    for table in TABLES.iter() {
        let file =
            std::fs::File::open(dir.path().join(format!("{}.gif", table.gait_name))).unwrap();
        let mut options = gif::DecodeOptions::new();
        options.set_color_output(gif::ColorOutput::Indexed);
        let mut decoder = options.read_info(file).unwrap();
        let (w, h) = (u32::from(decoder.width()), u32::from(decoder.height()));
        assert_eq!((w, h), plot::animation_size(SIZE));
        let mut frames = 0;
        while decoder.read_next_frame().unwrap().is_some() {
            frames += 1;
        }
        assert_eq!(frames, table.frames.len(), "{}", table.gait_name);
    }
}

#[test]
fn the_charts_plot_the_tables_data() {
    for table in TABLES.iter() {
        for leg in LegId::ALL {
            let s = series::joint_angles_deg(table, leg);
            for (j, points) in s.iter().enumerate() {
                assert_eq!(points.len(), table.frames.len());
                for (f, (x, y)) in table.frames.iter().zip(points) {
                    assert_eq!(*x, f.index as f64);
                    assert_eq!(*y, f.joints_rad[leg.index()].unwrap()[j].to_degrees());
                }
            }
        }
        let m = series::margin_mm(table);
        assert!(
            m.iter()
                .zip(&table.frames)
                .all(|((x, y), f)| *x == f.index as f64 && *y == f.stability_margin_mm)
        );
        let paths = series::foot_paths_top(table);
        for leg in LegId::ALL {
            for (p, f) in paths[leg.index()].iter().zip(&table.frames) {
                let q = f.feet_body_mm[leg.index()];
                assert_eq!(*p, (q.x, q.y));
            }
        }
        // The phase marks cover every frame once, in order, and each swing
        // span names the leg that swings there.
        let spans = series::phase_spans(table);
        let mut next = 0;
        for s in &spans {
            assert_eq!(s.first, next);
            for f in &table.frames[s.first..=s.last] {
                assert_eq!(f.swing_leg, s.leg);
            }
            next = s.last + 1;
        }
        assert_eq!(next, table.frames.len());
        let swings: Vec<LegId> = spans.iter().filter_map(|s| s.leg).collect();
        assert_eq!(swings, table.swing_order.to_vec());
        // The side view starts on the ground and ends one stride on.
        let (leg, side) = series::swing_side(table);
        assert_eq!(leg, table.swing_order[0]);
        let (first, last) = (side[0], *side.last().unwrap());
        assert!(first.1.abs() < 1e-9 && last.1.abs() < 1e-9);
        assert!((last.0 - table.stride_mm).abs() < 1e-9);
        let top = side.iter().map(|p| p.1).fold(0.0, f64::max);
        assert!((top - table.lift_height_mm).abs() < 1e-9);
    }
}

#[test]
fn svg_output_is_deterministic() {
    let (a, b) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    let opts = PlotOptions {
        formats: vec![PlotFormat::Svg],
        size: SIZE,
        animation: false,
    };
    let fa = plot::gait_plots(&ROBOT, &TABLES[1], a.path(), &opts).unwrap();
    let fb = plot::gait_plots(&ROBOT, &TABLES[1], b.path(), &opts).unwrap();
    assert_eq!(fa.len(), 8);
    for (x, y) in fa.iter().zip(&fb) {
        assert_eq!(
            std::fs::read(x).unwrap(),
            std::fs::read(y).unwrap(),
            "{}",
            x.display()
        );
    }
}

#[test]
fn the_reach_map_shows_the_region_and_the_limits() {
    let map = spider_kit::reach::workspace_map(&ROBOT, LegId::FrontRight, 2.0);
    assert_eq!(map.limit_curves.len(), 4);
    assert!(map.limit_curves[0].0.starts_with("q2 = -80"));
    // Every sample is inside the annulus around the femur joint.
    let (fx, fz) = map.femur_joint;
    for &(r, z) in &map.points {
        let d = (r - fx).hypot(z - fz);
        assert!(d <= map.max_reach_mm + 1e-9 && d >= map.min_reach_mm - 1e-9);
    }
    let dir = tempfile::tempdir().unwrap();
    let png = dir.path().join("reach.png");
    plot::workspace_plot(&map, None, &png, SIZE).unwrap();
    assert_eq!(decode_png(&png).0, SIZE.0);
    let svg = dir.path().join("reach.svg");
    plot::workspace_plot(&map, None, &svg, SIZE).unwrap();
    let text = std::fs::read_to_string(&svg).unwrap();
    roxmltree::Document::parse(&text).unwrap();
    assert!(text.contains("limit q3 = 80"));
}

/// Text must render without system fonts: the binaries link no font
/// library (fontconfig, freetype).
#[test]
fn no_font_library_is_linked() {
    let exe = env!("CARGO_BIN_EXE_spider-gait");
    let out = std::process::Command::new("ldd").arg(exe).output();
    let Ok(out) = out else {
        panic!("ldd is needed for this test (it ships with glibc)");
    };
    let text = String::from_utf8_lossy(&out.stdout).to_lowercase();
    assert!(text.contains("libc"), "unexpected ldd output: {text}");
    for lib in ["fontconfig", "freetype", "expat"] {
        assert!(!text.contains(lib), "{lib} is linked: {text}");
    }
}
