//! Batch IK throughput on 1,000,000 rows, CSV in and CSV out.
//!
//! Run with `cargo bench --bench batch`. The input (header `leg,x,y,z`, legs
//! cycling 1..4, reachable leg-frame targets written with 3 decimals) is
//! generated in memory once. Three benchmarks, criterion reporting rows per
//! second through `Throughput::Elements`:
//!
//! - `batch/solve_stream_sink`: [`spider_kit::kinematics::batch::solve_stream`] with
//!   default options from the in-memory CSV into `std::io::sink()`;
//! - `batch/solve_stream_vec`: the same into a pre-allocated `Vec<u8>`;
//! - `batch/binary_end_to_end`: the release binary,
//!   `spider-ik solve --input FILE --output OUT`, on the same rows written to
//!   a temporary file (process start, robot load, file I/O and the atomic
//!   rename of the output included; each run writes a new output file);
//! - `batch/binary_end_to_end_mixed`: the same with about 27 % of the rows
//!   outside the joint limits, which must cost what good rows cost (their
//!   messages are built only for the rows reported).

use std::hint::black_box;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Duration;

use criterion::{Criterion, SamplingMode, Throughput, criterion_group, criterion_main};
use spider_kit::kinematics::batch::{BatchOptions, solve_stream};
use spider_kit::kinematics::foot_leg;
use spider_kit::robot::{LegId, Robot, load};

/// Data rows in the batch.
const ROWS: usize = 1_000_000;

/// A small deterministic linear congruential generator (Knuth's MMIX
/// constants), so the bench needs no `rand` crate.
struct Lcg(u64);

impl Lcg {
    /// A uniform number in [lo, hi).
    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        lo + (hi - lo) * ((self.0 >> 11) as f64 / (1u64 << 53) as f64)
    }
}

/// The batch input: `ROWS` rows `leg,x,y,z`, each target the leg-frame FK of
/// joint angles drawn 5% inside the joint limits of that leg (so that the
/// rounding to 3 decimals cannot push a target out of the limits).
fn input_csv(robot: &Robot) -> Vec<u8> {
    input_csv_with(robot, 0.0)
}

/// As [`input_csv`], with a share `bad` of the rows made from angles of
/// which one lies 10–30° beyond its limit.
fn input_csv_with(robot: &Robot, bad: f64) -> Vec<u8> {
    let mut rng = Lcg(0x5EED_0002);
    let mut csv = Vec::with_capacity(ROWS * 32);
    csv.extend_from_slice(b"leg,x,y,z\n");
    for i in 0..ROWS {
        let id = LegId::ALL[i % 4];
        let leg = robot.leg(id);
        let mut q: [f64; 3] = std::array::from_fn(|j| {
            let l = leg.limits[j];
            let m = 0.05 * (l.max_rad - l.min_rad);
            rng.uniform(l.min_rad + m, l.max_rad - m)
        });
        if rng.uniform(0.0, 1.0) < bad {
            q[2] = leg.limits[2].max_rad + rng.uniform(10.0, 30.0).to_radians();
        }
        let p = foot_leg(leg, &q);
        writeln!(csv, "{},{:.3},{:.3},{:.3}", id.number(), p.x, p.y, p.z)
            .expect("writing to a Vec cannot fail");
    }
    csv
}

/// The release binary: cargo's `CARGO_BIN_EXE_spider-ik` (set when building
/// benchmarks), else `target/release/spider-ik` under the package.
fn binary() -> PathBuf {
    match option_env!("CARGO_BIN_EXE_spider-ik") {
        Some(p) => PathBuf::from(p),
        None => Path::new(env!("CARGO_MANIFEST_DIR")).join("target/release/spider-ik"),
    }
}

fn benches(c: &mut Criterion) {
    let manifest = Path::new(env!("CARGO_MANIFEST_DIR"));
    let robot = load(&manifest.join("robots/spider.yaml")).unwrap_or_else(|e| panic!("{e}"));
    let input = input_csv(&robot);
    let opts = BatchOptions::default();

    // One run outside the timing: every row must solve, and the output size
    // sizes the pre-allocated buffer.
    let mut out = Vec::new();
    let summary =
        solve_stream(&robot, &input[..], &mut out, &opts, &mut |_| {}).expect("batch runs");
    assert_eq!(summary.rows, ROWS as u64);
    assert_eq!(
        summary.failed, 0,
        "unreachable rows: {:?}",
        summary.first_failures
    );
    println!(
        "batch input: {} rows, {:.1} MB in, {:.1} MB out",
        ROWS,
        input.len() as f64 / 1e6,
        out.len() as f64 / 1e6
    );
    let capacity = out.len();

    let mut g = c.benchmark_group("batch");
    g.throughput(Throughput::Elements(ROWS as u64))
        .sampling_mode(SamplingMode::Flat)
        .sample_size(10)
        .warm_up_time(Duration::from_secs(2))
        .measurement_time(Duration::from_secs(12));

    g.bench_function("solve_stream_sink", |b| {
        b.iter(|| {
            solve_stream(
                &robot,
                black_box(&input[..]),
                std::io::sink(),
                &opts,
                &mut |_| {},
            )
            .expect("batch runs")
        })
    });

    let mut out = Vec::with_capacity(capacity);
    g.bench_function("solve_stream_vec", |b| {
        b.iter(|| {
            out.clear();
            let s = solve_stream(&robot, black_box(&input[..]), &mut out, &opts, &mut |_| {})
                .expect("batch runs");
            black_box(out.len());
            s
        })
    });

    let bin = binary();
    if bin.exists() {
        let dir = tempfile::tempdir().expect("temporary directory");
        let in_path = dir.path().join("targets.csv");
        let out_path = dir.path().join("angles.csv");
        std::fs::write(&in_path, &input).expect("write the input file");
        g.bench_function("binary_end_to_end", |b| {
            // Each run writes a new output file: replacing an 85 MB file
            // from the run before would add freeing its blocks to the
            // measurement, which is not the tool's work.
            b.iter_batched(
                || {
                    let _ = std::fs::remove_file(&out_path);
                },
                |()| {
                    let status = Command::new(&bin)
                        .current_dir(manifest)
                        .arg("solve")
                        .arg("--input")
                        .arg(&in_path)
                        .arg("--output")
                        .arg(&out_path)
                        .status()
                        .expect("run spider-ik");
                    assert!(status.success(), "spider-ik failed: {status}");
                },
                criterion::BatchSize::PerIteration,
            )
        });
        let written = std::fs::metadata(&out_path).map(|m| m.len()).unwrap_or(0);
        assert_eq!(written, capacity as u64, "binary output differs in size");

        let mixed = input_csv_with(&robot, 0.5);
        let summary = solve_stream(&robot, &mixed[..], std::io::sink(), &opts, &mut |_| {})
            .expect("batch runs");
        let share = summary.failed as f64 / summary.rows as f64;
        println!("mixed input: {:.1} % of the rows fail", 100.0 * share);
        assert!((0.2..0.35).contains(&share), "{share}");
        let mixed_path = dir.path().join("mixed.csv");
        std::fs::write(&mixed_path, &mixed).expect("write the mixed input");
        g.bench_function("binary_end_to_end_mixed", |b| {
            b.iter_batched(
                || {
                    let _ = std::fs::remove_file(&out_path);
                },
                |()| {
                    let status = Command::new(&bin)
                        .current_dir(manifest)
                        .arg("--quiet")
                        .arg("solve")
                        .arg("--input")
                        .arg(&mixed_path)
                        .arg("--output")
                        .arg(&out_path)
                        .status()
                        .expect("run spider-ik");
                    assert_eq!(status.code(), Some(1), "failed rows give status 1");
                },
                criterion::BatchSize::PerIteration,
            )
        });
    } else {
        println!(
            "skipping batch/binary_end_to_end: {} does not exist (run `cargo build --release`)",
            bin.display()
        );
    }
    g.finish();
}

criterion_group!(batch, benches);
criterion_main!(batch);
