//! Rendering every plot of the main job (`spider-gait export`): the six
//! shipped gaits, 8 charts each in PNG and SVG at 1000×700, and one
//! animated GIF each (640×320, one GIF frame per table frame), as the main
//! job draws them: from tables the export has already checked
//! (`plot::checked_gait_plots`; the checks are timed with the export).
//! Issue 18's target: all of it under 1 s; each GIF under 500 KB (printed).
//!
//! Run: `cargo bench --bench plots`.

use std::path::Path;

use criterion::{Criterion, criterion_group, criterion_main};
use spider_kit::plot::{PlotFormat, PlotOptions, checked_gait_plots};
use spider_kit::{gait, robot};

fn plots(c: &mut Criterion) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let robot = robot::load(&root.join("robots/spider.yaml")).expect("shipped robot");
    let tables: Vec<_> = spider_table::ids::KNOWN_GAITS
        .iter()
        .map(|n| {
            let spec = gait::load(&root.join("gaits").join(format!("{n}.yaml"))).expect("gait");
            gait::plan(&robot, &spec).expect("plan")
        })
        .collect();
    let checks: Vec<_> = tables.iter().map(|t| gait::check(&robot, t)).collect();
    let out = tempfile::tempdir().expect("temp dir");
    let mut group = c.benchmark_group("plots");
    group.sample_size(10);
    for (label, formats, animation) in [
        (
            "main job: charts png+svg and gifs (6 gaits)",
            vec![PlotFormat::Png, PlotFormat::Svg],
            true,
        ),
        (
            "charts png+svg (6 gaits x 8 charts x 2 formats)",
            vec![PlotFormat::Png, PlotFormat::Svg],
            false,
        ),
        ("animated gifs (6 gaits)", vec![], true),
    ] {
        let opts = PlotOptions {
            formats,
            size: (1000, 700),
            animation,
        };
        group.bench_function(label, |b| {
            b.iter(|| {
                for (t, report) in tables.iter().zip(&checks) {
                    checked_gait_plots(&robot, t, report, out.path(), &opts).expect("plots");
                }
            })
        });
    }
    group.finish();
    for t in &tables {
        let gif = out.path().join(format!("{}.gif", t.gait_name));
        let bytes = std::fs::metadata(&gif).map_or(0, |m| m.len());
        println!(
            "{}.gif: {} frames, {bytes} bytes{}",
            t.gait_name,
            t.frames.len(),
            if bytes < 500_000 {
                ""
            } else {
                " (over 500 KB)"
            }
        );
    }
}

criterion_group!(benches, plots);
criterion_main!(benches);
