//! Nanoseconds per IK solve and per FK call for one leg of the default robot.
//!
//! Run with `cargo bench --bench ik`. Four groups, each iterating over the
//! same 1024 reachable leg-frame targets of Leg1 per iteration (criterion
//! reports the time per target through `Throughput::Elements`):
//!
//! - `ik/library`: [`spider_kit::kinematics::solve_leg`], the library API
//!   (finiteness checks, reach checks, joint-limit checks, `Result`);
//! - `ik/bare`: the same closed form written inline with plain `f64` calls
//!   (eqs. (3)–(4) with the factored discriminant, eq. (4) as one angle
//!   difference, and the corrected eq. (5) exactly as in
//!   `src/kinematics/ik.rs`, no checks, no `Result`): the floor the library
//!   is measured against;
//! - `ik/literal`: eq. (4) with its two `atan2` and eq. (5) as the tibia
//!   direction from the knee (`atan2` + `sin_cos`), for reference;
//! - `ik/textbook`: the textbook form, `q3 = −acos(...)` and the expanded
//!   `sqrt(a² + b² − c²)`, for reference only (it loses accuracy near the
//!   workspace boundary);
//! - `fk/foot_leg`: [`spider_kit::kinematics::foot_leg`] per call.
//!
//! Targets are FK of joint angles drawn inside the joint limits by a fixed
//! LCG, so every run measures the same inputs.

use std::hint::black_box;
use std::path::Path;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use nalgebra::Point3;
use spider_kit::kinematics::{foot_leg, solve_leg};
use spider_kit::robot::{Knee, Leg, LegId, load};
use spider_kit::units::wrap_pi;

/// Number of targets per iteration.
const TARGETS: usize = 1024;

/// A small deterministic linear congruential generator (Knuth's MMIX
/// constants), so the bench needs no `rand` crate.
struct Lcg(u64);

impl Lcg {
    /// A uniform number in [0, 1).
    fn next_unit(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }

    /// A uniform number in [lo, hi).
    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next_unit()
    }
}

/// The leg constants the inline baselines need, read from the loaded robot.
#[derive(Clone, Copy)]
struct LegParams {
    l1: f64,
    l2: f64,
    l3: f64,
    offset: [f64; 3],
}

impl LegParams {
    fn of(leg: &Leg) -> LegParams {
        // The baselines hard-code what holds for the default robot: d = 0,
        // alpha1 = +90 deg (a positive theta2 lifts the femur), so z = pz and
        // the knee-up branch takes the negative root.
        assert!(
            leg.dh.iter().all(|j| j.d_mm == 0.0),
            "baselines assume d = 0"
        );
        assert!(
            leg.dh[0].alpha_rad > 0.0,
            "baselines assume alpha1 = +90 deg"
        );
        LegParams {
            l1: leg.dh[0].a_mm,
            l2: leg.dh[1].a_mm,
            l3: leg.dh[2].a_mm,
            offset: leg.dh.map(|j| j.theta_offset_rad),
        }
    }
}

/// The bare closed form, knee up: the formulas of `solve_leg`/`planar` in
/// `src/kinematics/ik.rs` with plain `f64` calls, no checks, no `Result`.
#[inline]
fn bare(k: &LegParams, p: &[f64; 3]) -> [f64; 3] {
    let [px, py, pz] = *p;
    // Eq. (3).
    let th1 = py.atan2(px);
    let r = px.hypot(py) - k.l1;
    let z = pz;
    let (l2, l3) = (k.l2, k.l3);
    let dist = r.hypot(z);
    let max = l2 + l3;
    // Eq. (4) with the factored discriminant.
    let a = 2.0 * l2 * r;
    let b = 2.0 * l2 * z;
    let c = dist * dist + l2 * l2 - l3 * l3;
    let disc = ((max - dist) * (l3 - l2 + dist) * (dist + l2 - l3) * (dist + max)).max(0.0);
    let s = -disc.sqrt();
    // Eq. (4) as one angle difference, as the library evaluates it.
    let th2 = (c * b - s * a).atan2(s * b + c * a);
    // Corrected eq. (5), from the same triangle.
    let th3 = s.atan2(dist * dist - l2 * l2 - l3 * l3);
    [th1 - k.offset[0], th2 - k.offset[1], th3 - k.offset[2]]
}

/// Eq. (4) literally (two atan2) and the corrected eq. (5) as the tibia
/// direction from the knee (one more atan2 and a sin/cos): the form the
/// library used before, for reference.
#[inline]
fn literal(k: &LegParams, p: &[f64; 3]) -> [f64; 3] {
    let [px, py, pz] = *p;
    let th1 = py.atan2(px);
    let r = px.hypot(py) - k.l1;
    let z = pz;
    let (l2, l3) = (k.l2, k.l3);
    let dist = r.hypot(z);
    let max = l2 + l3;
    let a = 2.0 * l2 * r;
    let b = 2.0 * l2 * z;
    let c = dist * dist + l2 * l2 - l3 * l3;
    let disc = ((max - dist) * (l3 - l2 + dist) * (dist + l2 - l3) * (dist + max)).max(0.0);
    let th2 = c.atan2(-disc.sqrt()) - a.atan2(b);
    let (s2, c2) = th2.sin_cos();
    let th3 = (z - l2 * s2).atan2(r - l2 * c2) - th2;
    [th1 - k.offset[0], th2 - k.offset[1], th3 - k.offset[2]]
}

/// The textbook form, knee up: `θ3 = −acos((r² + z² − L2² − L3²) / (2 L2 L3))`
/// and eq. (4) with the expanded `sqrt(a² + b² − c²)`.
#[inline]
fn textbook(k: &LegParams, p: &[f64; 3]) -> [f64; 3] {
    let [px, py, pz] = *p;
    let th1 = py.atan2(px);
    let r = px.hypot(py) - k.l1;
    let z = pz;
    let (l2, l3) = (k.l2, k.l3);
    let d2 = r * r + z * z;
    let th3 = -((d2 - l2 * l2 - l3 * l3) / (2.0 * l2 * l3)).acos();
    let a = 2.0 * l2 * r;
    let b = 2.0 * l2 * z;
    let c = d2 + l2 * l2 - l3 * l3;
    let th2 = c.atan2(-(a * a + b * b - c * c).sqrt()) - a.atan2(b);
    [th1 - k.offset[0], th2 - k.offset[1], th3 - k.offset[2]]
}

/// Largest difference between two angle triples, after wrapping into (−π, π].
fn angle_error(x: &[f64; 3], y: &[f64; 3]) -> f64 {
    (0..3)
        .map(|i| wrap_pi(x[i] - y[i]).abs())
        .fold(0.0, f64::max)
}

/// Joint angles and their foot positions: `TARGETS` reachable leg-frame
/// targets of `leg`, all solved by the library on the direct coxa branch
/// (the one the baselines compute), with the baselines checked against it.
fn fixture(leg: &Leg, k: &LegParams) -> (Vec<[f64; 3]>, Vec<Point3<f64>>) {
    let mut rng = Lcg(0x5EED_0001);
    let mut angles = Vec::with_capacity(TARGETS);
    let mut targets = Vec::with_capacity(TARGETS);
    let mut draws = 0;
    while targets.len() < TARGETS {
        draws += 1;
        assert!(draws < 100 * TARGETS, "cannot find {TARGETS} targets");
        // Stay 2% inside each limit so no target sits on a limit.
        let q: [f64; 3] = std::array::from_fn(|j| {
            let l = leg.limits[j];
            let m = 0.02 * (l.max_rad - l.min_rad);
            rng.uniform(l.min_rad + m, l.max_rad - m)
        });
        let p = foot_leg(leg, &q);
        let Ok(sol) = solve_leg(leg, &p, Knee::Up) else {
            continue;
        };
        if sol.coxa_turned {
            continue;
        }
        let xyz = [p.x, p.y, p.z];
        assert!(angle_error(&sol.q_rad, &q) < 1e-9, "library IK(FK(q)) != q");
        assert!(
            angle_error(&bare(k, &xyz), &sol.q_rad) < 1e-12,
            "bare baseline differs"
        );
        assert!(
            angle_error(&literal(k, &xyz), &sol.q_rad) < 1e-12,
            "literal baseline differs"
        );
        assert!(
            angle_error(&textbook(k, &xyz), &sol.q_rad) < 1e-6,
            "textbook baseline differs"
        );
        angles.push(q);
        targets.push(p);
    }
    (angles, targets)
}

fn benches(c: &mut Criterion) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("robots/spider.yaml");
    let robot = load(&path).unwrap_or_else(|e| panic!("{e}"));
    let leg = robot.leg(LegId::FrontRight);
    let params = LegParams::of(leg);
    let (angles, targets) = fixture(leg, &params);
    let xyz: Vec<[f64; 3]> = targets.iter().map(|p| [p.x, p.y, p.z]).collect();

    let mut g = c.benchmark_group("ik");
    g.throughput(Throughput::Elements(TARGETS as u64));
    g.bench_function("library", |b| {
        b.iter(|| {
            for p in black_box(&targets) {
                black_box(solve_leg(black_box(leg), black_box(p), Knee::Up).ok());
            }
        })
    });
    g.bench_function("bare", |b| {
        b.iter(|| {
            for p in black_box(&xyz) {
                black_box(bare(black_box(&params), black_box(p)));
            }
        })
    });
    g.bench_function("literal", |b| {
        b.iter(|| {
            for p in black_box(&xyz) {
                black_box(literal(black_box(&params), black_box(p)));
            }
        })
    });
    g.bench_function("textbook", |b| {
        b.iter(|| {
            for p in black_box(&xyz) {
                black_box(textbook(black_box(&params), black_box(p)));
            }
        })
    });
    g.finish();

    let mut g = c.benchmark_group("fk");
    g.throughput(Throughput::Elements(TARGETS as u64));
    g.bench_function("foot_leg", |b| {
        b.iter(|| {
            for q in black_box(&angles) {
                black_box(foot_leg(black_box(leg), black_box(q)));
            }
        })
    });
    g.finish();
}

criterion_group!(ik, benches);
criterion_main!(ik);
