//! `spider-run physics`: one cycle (6.3 s) of the shipped forward gait on the
//! simulated robot (1 ms step; 2 solver substeps of 4 Gauss-Seidel
//! iterations, docs/physics.md#engine), after the 1 s of standing that
//! every run starts with. Target (issue 14): under 2 s on one core.
//!
//! Run: `cargo bench --bench physics`.

mod common;

use criterion::{Criterion, criterion_group, criterion_main};
use spider_kit::export::encode;
use spider_kit::physics::{PhysicsOptions, PlayTable, simulate};
use spider_kit::runtime::LoadedTable;
use spider_kit::spider_table::ValueUnit;

fn physics(c: &mut Criterion) {
    let (robot, _) = common::shipped_robot();
    let forward = common::shipped_gaits()
        .into_iter()
        .find(|g| g.path.ends_with("forward.yaml"))
        .expect("gaits/forward.yaml");
    let file = forward.path;
    let table = spider_kit::gait::plan(&robot, &forward.spec).expect("plan");
    let enc = encode(&robot, &table, ValueUnit::PwmMicroseconds).expect("encode");
    let loaded = LoadedTable::from_bytes(&enc.binary, &file, enc.gait_id).expect("load");
    let play = PlayTable::from_loaded(&robot, &loaded).expect("play table");
    let opts = PhysicsOptions {
        cycles: 1,
        ..PhysicsOptions::default()
    };
    let mut group = c.benchmark_group("physics");
    group.sample_size(10);
    group.bench_function("forward, one cycle after 1 s standing", |b| {
        b.iter(|| simulate(&robot, &play, &opts, &mut |_| {}).expect("simulate"))
    });
    group.finish();
}

criterion_group!(benches, physics);
criterion_main!(benches);
