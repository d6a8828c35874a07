//! The full default export: robots/spider.yaml and every gait in gaits/,
//! planned, checked, encoded and written in every format with a manifest,
//! with the transition tables between every pair (6 gaits, 30 transitions
//! since the turns of issue 16; 4 and 12 before)
//! (issue target: under 200 ms on one core).
//!
//! Run: `cargo bench --bench export`.

mod common;

use criterion::{Criterion, criterion_group, criterion_main};
use spider_kit::export::{ExportOptions, Format, export};
use spider_kit::gait;

fn default_export(c: &mut Criterion) {
    let (robot, robot_file) = common::shipped_robot();
    let gaits = common::shipped_gaits();
    let out = tempfile::tempdir().expect("temp dir");
    let opts = ExportOptions::new(out.path(), Format::ALL.to_vec());
    let mut group = c.benchmark_group("export");
    group.sample_size(20);
    group.bench_function(
        "default export (6 gaits + 30 transitions x 4 formats + manifest)",
        |b| b.iter(|| export(&robot, &robot_file, &gaits, &opts, &mut |_| {}).expect("export")),
    );
    group.bench_function("plan + check only (6 gaits)", |b| {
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
