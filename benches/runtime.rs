//! The reference controller: the cost of one frame (`Controller::step`,
//! which must not allocate or touch files), an hour of replay in memory
//! (every frame's 12 CSV lines written), and the simulation of the corner
//! world with the default (steering) policy.
//!
//! Run: `cargo bench --bench runtime`. The tables come from a fresh export
//! of the shipped robot and gaits into a temporary folder.

mod common;

use criterion::{Criterion, criterion_group, criterion_main};
use spider_kit::export::{ExportOptions, Format, export};
use spider_kit::runtime::io::CsvServoStream;
use spider_kit::runtime::sim;
use spider_kit::runtime::trace::Trace;
use spider_kit::runtime::{Controller, Event, Policy, Reading, RunEnd, TableSet, run};

fn runtime(c: &mut Criterion) {
    let (robot, robot_file) = common::shipped_robot();
    let gaits = common::shipped_gaits();
    let dir = tempfile::tempdir().expect("temp dir");
    let opts = ExportOptions::new(dir.path(), vec![Format::Binary]);
    export(&robot, &robot_file, &gaits, &opts, &mut |_| {}).expect("export");
    let policy = Policy::steering();
    let tables = TableSet::load(dir.path(), &policy.gaits()).expect("tables");

    let mut group = c.benchmark_group("runtime");
    group.bench_function("controller step (one frame, obstacle every 60 s)", |b| {
        let mut controller = Controller::new(&tables, policy.clone()).expect("controller");
        let mut log: Vec<Event> = Vec::new();
        let mut t = 0u64;
        b.iter(|| {
            let blocked = (t / 1_000_000) % 60 < 20;
            let reading = Reading {
                ranges: spider_kit::runtime::Ranges::ahead(Some(if blocked {
                    25.0
                } else {
                    200.0
                })),
                smoke: false,
                temperature_c: 22.0,
            };
            let frame = controller.step(t, &reading, &mut log).expect("step");
            t += frame.map_or(69_444, |f| u64::from(f.period_us));
            log.clear();
        })
    });

    // One hour of trace, a sample every 100 ms, an obstacle now and then.
    let mut csv = String::from("time_ms,distance_cm,smoke,temperature_c\n");
    for k in 0..36_000u64 {
        let d = if (k / 600) % 3 == 1 { "25" } else { "150" };
        csv.push_str(&format!("{},{d},0,22.5\n", k * 100));
    }
    let trace =
        Trace::from_reader(csv.as_bytes(), std::path::Path::new("bench.csv"), &[]).expect("trace");
    group.sample_size(10);
    group.bench_function("replay one hour in memory (PWM CSV + log)", |b| {
        b.iter(|| {
            let mut trace = trace.clone();
            let mut controller = Controller::new(&tables, policy.clone()).expect("controller");
            let mut pwm = CsvServoStream::new(Vec::with_capacity(8 << 20), "pwm").expect("pwm");
            let mut log: Vec<Event> = Vec::new();
            let end = RunEnd {
                at_us: trace.end_us(),
                reason: "end of trace".to_string(),
                when_stopped: false,
            };
            run(&mut controller, &mut trace, &mut pwm, &mut log, &end).expect("run")
        })
    });
    let corner = sim::world::load(&common::root().join("worlds/corner.yaml")).expect("world");
    group.bench_function("simulate worlds/corner.yaml", |b| {
        b.iter(|| sim::simulate(&robot, &corner, &tables, policy.clone()).expect("sim"))
    });
    group.finish();
}

criterion_group! {
    name = benches;
    // Criterion's own charts need system fonts; the figures are what counts.
    config = Criterion::default().without_plots();
    targets = runtime
}
criterion_main!(benches);
