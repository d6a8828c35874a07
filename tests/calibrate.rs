//! Kinematic calibration: synthetic measurements from a known perturbed
//! robot, with and without noise; unidentifiable data; the corrected robot
//! file; malformed measurement files.

use std::path::{Path, PathBuf};

use nalgebra::Point3;
use spider_kit::calibrate::{
    self, CalibrationReport, Measurement, MeasurementError, ParamSet, corrected_robot,
};
use spider_kit::kinematics::foot_body;
use spider_kit::robot::servo::{angle_from_pulse_rad, pulse_exact_us};
use spider_kit::robot::{self, Leg, LegId, Robot};
use spider_kit::units::{deg_to_rad, rad_to_deg};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn shipped() -> Robot {
    robot::load(&root().join("robots/spider.yaml")).unwrap()
}

/// A small deterministic generator (xorshift64*), so that every run sees
/// the same data.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545F4914F6CDD1D) >> 11) as f64 / (1u64 << 53) as f64
    }
    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next()
    }
    /// Standard normal (Box–Muller).
    fn normal(&mut self) -> f64 {
        let u = self.next().max(1e-300);
        let v = self.next();
        (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
    }
}

/// The true robot: the shipped one with each leg's links and mount off by
/// about a millimetre. The true joint offsets are returned separately.
struct Truth {
    robot: Robot,
    offsets_deg: [[f64; 3]; 4],
}

fn truth() -> Truth {
    let nominal = shipped();
    let mut robot = nominal.clone();
    let offsets_deg = [
        [2.0, -1.5, 3.0],
        [-2.5, 1.0, -0.5],
        [1.2, 2.2, -2.8],
        [-0.7, -3.0, 1.9],
    ];
    let link_err = [
        [1.0, -0.8, 0.5],
        [-0.6, 1.0, -1.0],
        [0.4, 0.7, -0.9],
        [-1.0, -0.3, 0.8],
    ];
    let mount_err = [
        [1.0, -1.0, 0.5],
        [-0.8, 0.6, -0.4],
        [0.5, 0.9, 0.7],
        [-0.6, -0.7, -0.9],
    ];
    for leg in LegId::ALL {
        let i = leg.index();
        let l = nominal.leg(leg);
        let mut dh = l.dh;
        for j in 0..3 {
            dh[j].a_mm += link_err[i][j];
        }
        let mut mount = l.mount;
        mount.x_mm += mount_err[i][0];
        mount.y_mm += mount_err[i][1];
        mount.z_mm += mount_err[i][2];
        robot.legs[i] = Leg::new(
            leg,
            l.name.clone(),
            mount,
            dh,
            l.limits,
            l.max_speed_deg_s,
            l.neutral_reach_mm,
            l.servo,
        );
    }
    Truth { robot, offsets_deg }
}

/// `per_leg` random poses inside 80 % of the joint ranges, the feet measured
/// on the true robot (with Gaussian noise of `noise_mm` per axis).
fn measurements(t: &Truth, per_leg: usize, noise_mm: f64, seed: u64) -> Vec<Measurement> {
    let mut rng = Rng(seed);
    let mut out = Vec::new();
    for leg in LegId::ALL {
        let l = t.robot.leg(leg);
        for k in 0..per_leg {
            let q_cmd_deg: [f64; 3] = core::array::from_fn(|j| {
                let (lo, hi) = (
                    rad_to_deg(l.limits[j].min_rad),
                    rad_to_deg(l.limits[j].max_rad),
                );
                let mid = 0.5 * (lo + hi);
                rng.uniform(mid - 0.4 * (hi - lo), mid + 0.4 * (hi - lo))
            });
            let q_true: [f64; 3] =
                core::array::from_fn(|j| deg_to_rad(q_cmd_deg[j] + t.offsets_deg[leg.index()][j]));
            let p = foot_body(&t.robot, leg, &q_true);
            let noise = Point3::new(rng.normal(), rng.normal(), rng.normal()) * noise_mm;
            out.push(Measurement {
                line: (out.len() + 2) as u64,
                leg,
                q_cmd_deg,
                foot_body_mm: Point3::from(p.coords + noise.coords),
            });
            let _ = k;
        }
    }
    out
}

fn estimate(report: &CalibrationReport, leg: LegId, name: &str) -> (f64, Option<f64>) {
    let l = report.legs.iter().find(|l| l.leg == leg.number()).unwrap();
    let p = l.params.iter().find(|p| p.name == name).unwrap();
    (p.estimate, p.std_error)
}

#[test]
fn offsets_links_and_mount_are_recovered_from_exact_measurements() {
    let t = truth();
    let data = measurements(&t, 30, 0.0, 7);
    let nominal = shipped();
    let report = calibrate::calibrate(&nominal, &data, ParamSet::All);
    assert!(report.identifiable(), "{:#?}", report.legs[0].warnings);
    for leg in LegId::ALL {
        let i = leg.index();
        for j in 0..3 {
            let (e, _) = estimate(&report, leg, &format!("{} offset", leg.joint_name(j + 1)));
            assert!(
                (e - t.offsets_deg[i][j]).abs() < 0.05,
                "{leg} joint {j}: {e} vs {}",
                t.offsets_deg[i][j]
            );
            // Exact data: far better than the 0.05 deg asked for.
            assert!((e - t.offsets_deg[i][j]).abs() < 1e-6);
            let (a, _) = estimate(&report, leg, &format!("a{} (L{})", j + 1, j + 1));
            assert!((a - t.robot.leg(leg).dh[j].a_mm).abs() < 1e-6);
        }
        let (x, _) = estimate(&report, leg, "mount x");
        assert!((x - t.robot.leg(leg).mount.x_mm).abs() < 1e-6);
        let l = &report.legs[i];
        assert!(l.before.rms_mm > 1.0, "{}", l.before.rms_mm);
        assert!(l.after.rms_mm < 1e-6, "{}", l.after.rms_mm);
        assert!(l.condition_number.is_finite() && l.condition_number < 1e4);
    }
}

#[test]
fn offsets_alone_are_recovered_within_0_05_deg_when_the_links_are_right() {
    // Only servo horn misalignment: the true robot has the nominal links.
    let t = Truth {
        robot: shipped(),
        offsets_deg: truth().offsets_deg,
    };
    let data = measurements(&t, 12, 0.0, 11);
    let report = calibrate::calibrate(&shipped(), &data, ParamSet::Offsets);
    assert!(report.identifiable());
    for leg in LegId::ALL {
        for j in 0..3 {
            let (e, _) = estimate(&report, leg, &format!("{} offset", leg.joint_name(j + 1)));
            assert!((e - t.offsets_deg[leg.index()][j]).abs() < 0.05);
        }
    }
}

#[test]
fn with_noise_every_estimate_is_within_three_standard_errors() {
    let t = truth();
    let nominal = shipped();
    let mut worst: f64 = 0.0;
    for seed in [3, 5, 8] {
        let data = measurements(&t, 40, 0.3, seed);
        let report = calibrate::calibrate(&nominal, &data, ParamSet::All);
        assert!(report.identifiable());
        for leg in LegId::ALL {
            let i = leg.index();
            let l = t.robot.leg(leg);
            let mut expected: Vec<(String, f64)> = (0..3)
                .map(|j| {
                    (
                        format!("{} offset", leg.joint_name(j + 1)),
                        t.offsets_deg[i][j],
                    )
                })
                .collect();
            expected.extend((0..3).map(|j| (format!("a{} (L{})", j + 1, j + 1), l.dh[j].a_mm)));
            expected.push(("mount x".to_string(), l.mount.x_mm));
            expected.push(("mount y".to_string(), l.mount.y_mm));
            expected.push(("mount z".to_string(), l.mount.z_mm));
            for (name, truth) in expected {
                let (e, se) = estimate(&report, leg, &name);
                let se = se.expect("a standard error");
                assert!(se > 0.0);
                let z = (e - truth).abs() / se;
                worst = worst.max(z);
                assert!(
                    z <= 3.0,
                    "{leg} {name}: {e} vs {truth}, SE {se} ({z:.2} SE off)"
                );
            }
            // The noise is 0.3 mm per axis: the fit leaves about that.
            let rms = report.legs[i].after.rms_mm;
            assert!(rms > 0.3 && rms < 0.7, "{rms}");
        }
    }
    assert!(worst > 0.1, "the errors should not all vanish: {worst}");
}

#[test]
fn measurements_at_one_pose_are_reported_as_not_identifiable() {
    let t = truth();
    let mut data = measurements(&t, 1, 0.0, 9);
    let copies: Vec<Measurement> = data
        .iter()
        .flat_map(|m| std::iter::repeat_n(*m, 10))
        .collect();
    data = copies;
    for set in [ParamSet::Offsets, ParamSet::OffsetsLinks, ParamSet::All] {
        let report = calibrate::calibrate(&shipped(), &data, set);
        for l in &report.legs {
            assert!(!l.identifiable, "{set:?} leg {}", l.leg);
            assert!(
                l.warnings.iter().any(|w| w.starts_with("not identifiable")),
                "{:?}",
                l.warnings
            );
            assert!(l.params.iter().all(|p| p.std_error.is_none()));
        }
        // Nothing of an unidentifiable leg goes into the corrected robot.
        let (fixed, changes) = corrected_robot(&shipped(), &report);
        assert_eq!(fixed, shipped());
        assert!(changes.is_empty());
    }
    // With links, the rank itself is short: 3 equations per pose.
    let report = calibrate::calibrate(&shipped(), &data, ParamSet::OffsetsLinks);
    assert!(
        report.legs[0].warnings[0].contains("rank 3"),
        "{:?}",
        report.legs[0].warnings
    );
}

#[test]
fn the_corrected_robot_file_puts_the_real_feet_where_they_are_commanded() {
    let t = truth();
    let data = measurements(&t, 25, 0.0, 21);
    let nominal = shipped();
    let report = calibrate::calibrate(&nominal, &data, ParamSet::All);
    let (fixed, changes) = corrected_robot(&nominal, &report);
    assert!(changes.iter().any(|c| c.contains("servo centre_us")));
    // Through the YAML file and back.
    let text = calibrate_yaml(&fixed);
    let loaded = robot::load_str(&text, Path::new("fixed.yaml")).unwrap();
    for m in &data {
        let leg = m.leg;
        // The pulses the old calibration sent ...
        let pulses: [f64; 3] = core::array::from_fn(|j| {
            pulse_exact_us(&nominal.leg(leg).servo[j], deg_to_rad(m.q_cmd_deg[j]))
        });
        // ... are, under the corrected file, the angles the joints really took.
        let q: [f64; 3] =
            core::array::from_fn(|j| angle_from_pulse_rad(&loaded.leg(leg).servo[j], pulses[j]));
        let p = foot_body(&loaded, leg, &q);
        assert!(
            (p - m.foot_body_mm).norm() < 1e-6,
            "line {}: {}",
            m.line,
            (p - m.foot_body_mm).norm()
        );
    }
}

fn calibrate_yaml(robot: &Robot) -> String {
    spider_kit::io::yaml::to_string(&robot.document()).unwrap()
}

#[test]
fn malformed_measurement_files_are_errors_with_their_line() {
    let head = "leg,q1,q2,q3,x,y,z\n";
    let cases = [
        (
            format!("{head}1,0,0,0,1,2,3\n5,0,0,0,1,2,3\n"),
            "m.csv:3: unknown leg '5'",
        ),
        (
            format!("{head}FR,0,abc,0,1,2,3\n"),
            "m.csv:2: q2 'abc' is not a number",
        ),
        (
            format!("{head}FR,0,0,0,NaN,2,3\n"),
            "m.csv:2: x must be finite",
        ),
        (format!("{head}FR,0,0,0,1,2\n"), "m.csv:2: malformed CSV"),
        (head.to_string(), "m.csv:1: the file has no measurements"),
        (
            "leg,q1,q2,q3,x,y\n1,0,0,0,1,2\n".to_string(),
            "m.csv:1: the header has no column 'z'",
        ),
        (
            "leg,q1,q2,q3,x,y,z,w\n".to_string(),
            "m.csv:1: unknown column 'w'",
        ),
    ];
    for (text, expected) in cases {
        let e = calibrate::parse_measurements(text.as_bytes(), Path::new("m.csv")).unwrap_err();
        assert!(matches!(e, MeasurementError::Line { .. }));
        assert!(e.to_string().starts_with(expected), "{e}");
    }
    let ok = calibrate::parse_measurements(
        format!("{head}FL, 1.5, -2, 3, 10, 20, -30\n4,0,0,0,0,0,0\n").as_bytes(),
        Path::new("m.csv"),
    )
    .unwrap();
    assert_eq!(ok[0].leg, LegId::FrontLeft);
    assert_eq!(ok[0].q_cmd_deg, [1.5, -2.0, 3.0]);
    assert_eq!(ok[1].line, 3);
}

/// Poses all within a hair of full stretch (θ3 = 0, where the femur and
/// tibia offsets move the foot the same way): the Jacobian keeps full rank
/// but its condition number is far above 1e6, so the fit is not trusted
/// (the condition-number branch, apart from rank deficiency).
#[test]
fn an_ill_conditioned_fit_is_not_trusted_though_full_rank() {
    let robot = shipped();
    let stretch_q3 = 90.0 - 1e-6; // the tibia's θ offset is −90°
    let data: Vec<Measurement> = [(0.0, 10.0), (12.0, 25.0), (-15.0, 40.0), (20.0, -20.0)]
        .iter()
        .enumerate()
        .map(|(k, &(q1, q2))| {
            let q = [q1, q2, stretch_q3];
            Measurement {
                line: k as u64 + 2,
                leg: LegId::FrontRight,
                q_cmd_deg: q,
                foot_body_mm: foot_body(&robot, LegId::FrontRight, &q.map(deg_to_rad)),
            }
        })
        .collect();
    let report = calibrate::calibrate(&robot, &data, ParamSet::Offsets);
    let leg = &report.legs[0];
    assert!(!leg.identifiable);
    assert!(leg.condition_number > calibrate::MAX_CONDITION && leg.condition_number.is_finite());
    assert_eq!(leg.distinct_poses, 4);
    let warning = leg.warnings.join(" ");
    assert!(warning.contains("rank 3, condition number"), "{warning}");
    assert!(
        warning.contains("not identifiable from these measurements"),
        "{warning}"
    );
    assert!(leg.params.iter().all(|p| p.std_error.is_none()));
}
