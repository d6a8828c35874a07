//! `spider-gait tune forward`: the whole default search around the shipped
//! forward gait (360 candidates) on every core. Target (issue 15): under
//! 30 s on this 2-core machine.
//!
//! Run: `cargo bench --bench tune` (10 samples: about three minutes).

mod common;

use criterion::{Criterion, criterion_group, criterion_main};
use spider_kit::gait::tune::{DEFAULT_MIN_LIFT_MM, Objective, SearchSpace, tune};

fn tune_forward(c: &mut Criterion) {
    let (robot, _) = common::shipped_robot();
    let forward = common::shipped_gaits()
        .into_iter()
        .find(|g| g.path.ends_with("forward.yaml"))
        .expect("gaits/forward.yaml");
    let space = SearchSpace::around(&forward.spec, &robot, DEFAULT_MIN_LIFT_MM);
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    let mut group = c.benchmark_group("tune");
    group.sample_size(10);
    group.bench_function(
        format!("forward, {} candidates, {threads} threads", space.len()),
        |b| {
            b.iter(|| {
                let report = tune(
                    &robot,
                    &forward.spec,
                    &space,
                    Objective::Speed,
                    threads,
                    &|_| {},
                );
                assert!(report.best().is_some());
                report
            })
        },
    );
    group.finish();
}

criterion_group!(benches, tune_forward);
criterion_main!(benches);
