//! Rendering every plot of the default export: the four shipped gaits, 16
//! charts each in PNG and SVG at 1000×700, and one animated GIF each.
//!
//! Run: `cargo bench --bench plots`.

use std::path::Path;

use criterion::{Criterion, criterion_group, criterion_main};
use spider_kit::plot::{PlotFormat, PlotOptions, gait_plots};
use spider_kit::{gait, robot};

fn plots(c: &mut Criterion) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let robot = robot::load(&root.join("robots/spider.yaml")).expect("shipped robot");
    let tables: Vec<_> = ["backward", "forward", "left", "right"]
        .iter()
        .map(|n| {
            let spec = gait::load(&root.join("gaits").join(format!("{n}.yaml"))).expect("gait");
            gait::plan(&robot, &spec).expect("plan")
        })
        .collect();
    let out = tempfile::tempdir().expect("temp dir");
    let mut group = c.benchmark_group("plots");
    group.sample_size(10);
    for (label, formats, animation) in [
        (
            "charts png+svg (4 gaits x 8 charts x 2 formats)",
            vec![PlotFormat::Png, PlotFormat::Svg],
            false,
        ),
        ("animated gif (4 gaits)", vec![], true),
    ] {
        let opts = PlotOptions {
            formats,
            size: (1000, 700),
            animation,
        };
        group.bench_function(label, |b| {
            b.iter(|| {
                for t in &tables {
                    gait_plots(&robot, t, out.path(), &opts).expect("plots");
                }
            })
        });
    }
    group.finish();
}

criterion_group!(benches, plots);
criterion_main!(benches);
