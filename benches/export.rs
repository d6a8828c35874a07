//! The full default export: robots/spider.yaml and every gait in gaits/,
//! planned, checked, encoded and written in every format with a manifest,
//! with the 12 transition tables between them
//! (issue target: under 200 ms on one core).
//!
//! Run: `cargo bench --bench export`.

use std::path::Path;

use criterion::{Criterion, criterion_group, criterion_main};
use spider_kit::export::job::GaitSource;
use spider_kit::export::{ExportOptions, Format, export};
use spider_kit::table::binary::Units;
use spider_kit::{gait, robot};

fn default_export(c: &mut Criterion) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let robot_file = root.join("robots/spider.yaml");
    let robot = robot::load(&robot_file).expect("shipped robot");
    let gaits: Vec<GaitSource> = ["backward", "forward", "left", "right"]
        .iter()
        .map(|n| {
            let path = root.join("gaits").join(format!("{n}.yaml"));
            GaitSource {
                spec: gait::load(&path).expect("shipped gait"),
                path,
            }
        })
        .collect();
    let out = tempfile::tempdir().expect("temp dir");
    let opts = ExportOptions {
        transitions: true,
        out_dir: out.path().to_path_buf(),
        formats: Format::ALL.to_vec(),
        units: Units::PwmMicroseconds,
        delimiter: b',',
        frames_per_swing: None,
        force: false,
        budget_bytes: None,
    };
    let mut group = c.benchmark_group("export");
    group.sample_size(20);
    group.bench_function(
        "default export (4 gaits + 12 transitions x 4 formats + manifest)",
        |b| b.iter(|| export(&robot, &robot_file, &gaits, &opts, &mut |_| {}).expect("export")),
    );
    group.bench_function("plan + check only (4 gaits)", |b| {
        b.iter(|| {
            for g in &gaits {
                let t = gait::plan(&robot, &g.spec).expect("plan");
                assert!(gait::check(&robot, &t).passed());
            }
        })
    });
    group.finish();
}

criterion_group!(benches, default_export);
criterion_main!(benches);
