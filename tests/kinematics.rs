//! Properties of the leg kinematics, on the shipped robot and on test robots
//! with wide limits (both knee branches, both coxa candidates, α1 = ±90°,
//! non-zero d1 and θ offsets).
//!
//! New kinematics invariants go here; CLI behaviour goes in tests/cli/.

use std::path::Path;
use std::sync::LazyLock;

use approx::assert_relative_eq;
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use proptest::prelude::*;
use spider_kit::kinematics::{
    IkError, Reason, foot_leg, jacobian_leg, joint_frames_leg, solve_body, solve_leg,
};
use spider_kit::robot::{self, Knee, LegId, Robot};

fn robot_at(rel: &str) -> Robot {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(rel);
    robot::load(&path).unwrap_or_else(|e| panic!("{e}"))
}

/// The shipped robot and the two wide-limit test robots, loaded once.
static ROBOTS: LazyLock<[Robot; 3]> = LazyLock::new(|| {
    [
        robot_at("robots/spider.yaml"),
        robot_at("tests/fixtures/wide.yaml"),
        robot_at("tests/fixtures/wide-alpha-minus.yaml"),
    ]
});

fn shipped() -> Robot {
    ROBOTS[0].clone()
}

fn robots() -> &'static [Robot; 3] {
    &ROBOTS
}

/// The knee branch a set of joint angles belongs to: up when σ·θ3 ≤ 0.
fn knee_of(robot: &Robot, leg: LegId, q: &[f64; 3]) -> Knee {
    let l = robot.leg(leg);
    let sigma = l.dh[0].alpha_rad.signum();
    let theta3 = spider_kit::units::wrap_pi(q[2] + l.dh[2].theta_offset_rad);
    if sigma * theta3 <= 0.0 {
        Knee::Up
    } else {
        Knee::Down
    }
}

fn leg_strategy() -> impl Strategy<Value = LegId> {
    prop::sample::select(LegId::ALL.to_vec())
}

/// Joint angles inside the limits as fractions in [0, 1].
fn fractions() -> impl Strategy<Value = [f64; 3]> {
    [0.0..=1.0f64, 0.0..=1.0f64, 0.0..=1.0f64]
}

fn q_from_fractions(robot: &Robot, leg: LegId, f: [f64; 3]) -> [f64; 3] {
    let l = robot.leg(leg);
    [0, 1, 2].map(|j| l.limits[j].min_rad + f[j] * (l.limits[j].max_rad - l.limits[j].min_rad))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]

    /// FK(IK(p)) = p within 1e-9 mm for reachable targets over the whole
    /// workspace (targets made by FK of random angles inside the limits, so
    /// every region, both knee branches and both coxa candidates occur).
    #[test]
    fn fk_of_ik_is_identity(robot_ix in 0usize..3, leg in leg_strategy(), f in fractions()) {
        let robot = &robots()[robot_ix];
        let q = q_from_fractions(robot, leg, f);
        let l = robot.leg(leg);
        let target = foot_leg(l, &q);
        let knee = knee_of(robot, leg, &q);
        let sol = solve_leg(l, &target, knee)
            .unwrap_or_else(|e| panic!("{e} for q = {q:?}"));
        prop_assert_eq!(knee_of(robot, leg, &sol.q_rad), knee);
        let back = foot_leg(l, &sol.q_rad);
        prop_assert!((back - target).norm() < 1e-9, "FK(IK(p)) off by {} mm", (back - target).norm());
        for j in 0..3 {
            prop_assert!(l.limits[j].contains(sol.q_rad[j]));
        }
    }

    /// Arbitrary points of space: whenever IK succeeds FK gives the point
    /// back; whenever it fails for reach, the reason's numbers are true.
    #[test]
    fn ik_of_arbitrary_points_is_right_or_says_why(
        robot_ix in 0usize..3,
        leg in leg_strategy(),
        x in -300.0..300.0f64, y in -300.0..300.0f64, z in -300.0..300.0f64,
        up in any::<bool>(),
    ) {
        let robot = &robots()[robot_ix];
        let l = robot.leg(leg);
        let target = Point3::new(x, y, z);
        let knee = if up { Knee::Up } else { Knee::Down };
        match solve_leg(l, &target, knee) {
            Ok(sol) => {
                prop_assert!((foot_leg(l, &sol.q_rad) - target).norm() < 1e-9);
                prop_assert_eq!(knee_of(robot, leg, &sol.q_rad), knee);
            }
            Err(IkError::Unreachable { reason: Reason::TooFar { distance_mm, max_mm }, .. }) => {
                prop_assert!(distance_mm > max_mm);
                prop_assert_eq!(max_mm, l.l2_mm() + l.l3_mm());
            }
            Err(IkError::Unreachable { reason: Reason::TooClose { distance_mm, min_mm }, .. }) => {
                prop_assert!(distance_mm < min_mm || distance_mm == 0.0);
            }
            Err(IkError::Unreachable { reason: Reason::JointLimit { joint, value_rad, limits, .. }, .. }) => {
                prop_assert!((1..=3).contains(&joint));
                prop_assert!(!limits.contains(value_rad));
            }
            Err(e) => prop_assert!(false, "unexpected {e}"),
        }
    }

    /// IK(FK(q)) recovers q on the shipped robot (whose limits leave one
    /// solution per knee branch).
    #[test]
    fn ik_of_fk_recovers_the_angles(leg in leg_strategy(), f in fractions()) {
        let robot = shipped();
        let q = q_from_fractions(&robot, leg, f);
        let l = robot.leg(leg);
        // Away from the singularities where q is not determined by the
        // foot to 1e-9 rad: the foot on the coxa axis (q1 free) and the
        // stretched or folded knee. Regression: a foot 1e-5 mm from the
        // coxa axis recovered q1 to only 1.5e-9 rad (position still exact).
        let foot = foot_leg(l, &q);
        prop_assume!(foot.x.hypot(foot.y) > 1.0);
        let sol = solve_leg(l, &foot, Knee::Up).unwrap_or_else(|e| panic!("{e}"));
        for (j, (got, want)) in sol.q_rad.iter().zip(q).enumerate() {
            prop_assert!((got - want).abs() < 1e-9, "q{} {} vs {}", j + 1, got, want);
        }
    }

    /// Body ↔ leg frame transforms invert each other, for the shipped legs
    /// and for arbitrary mounts.
    #[test]
    fn frame_transforms_invert(
        leg in leg_strategy(),
        x in -500.0..500.0f64, y in -500.0..500.0f64, z in -500.0..500.0f64,
        mx in -200.0..200.0f64, my in -200.0..200.0f64, mz in -50.0..50.0f64, yaw in -3.2..3.2f64,
    ) {
        let robot = shipped();
        let l = robot.leg(leg);
        let p = Point3::new(x, y, z);
        let there = l.leg_from_body_point(&p);
        prop_assert!((l.body_from_leg_point(&there) - p).norm() < 1e-9);
        let iso = Isometry3::from_parts(
            Translation3::new(mx, my, mz),
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw),
        );
        prop_assert!((iso.inverse_transform_point(&iso.transform_point(&p)) - p).norm() < 1e-9);
    }

    /// The FK that checks every IK answer (written out for the paper's leg
    /// family) equals the DH matrix product of eq. (2), for any angles,
    /// inside the limits or not, on all three robots.
    #[test]
    fn planar_fk_equals_the_dh_product(
        robot_ix in 0usize..3,
        leg in leg_strategy(),
        q in prop::array::uniform3(-7.0f64..7.0),
    ) {
        let l = robots()[robot_ix].leg(leg);
        let dh = foot_leg(l, &q);
        let planar = spider_kit::kinematics::foot_leg_planar(l, &q);
        prop_assert!((dh - planar).norm() < 1e-9, "{dh} vs {planar}");
    }

    /// The analytic Jacobian equals central finite differences of FK.
    #[test]
    fn jacobian_matches_finite_differences(robot_ix in 0usize..3, leg in leg_strategy(), f in fractions()) {
        let robot = &robots()[robot_ix];
        let l = robot.leg(leg);
        let q = q_from_fractions(robot, leg, f);
        let jac = jacobian_leg(l, &q);
        let h = 1e-6;
        for j in 0..3 {
            let mut plus = q;
            let mut minus = q;
            plus[j] += h;
            minus[j] -= h;
            let column = (foot_leg(l, &plus) - foot_leg(l, &minus)) / (2.0 * h);
            for i in 0..3 {
                assert_relative_eq!(jac[(i, j)], column[i], epsilon = 1e-5);
            }
        }
    }
}

#[test]
fn body_frame_solve_equals_leg_frame_solve() {
    let robot = shipped();
    for leg in LegId::ALL {
        let l = robot.leg(leg);
        let p_body = l.neutral_foot_body(-110.0);
        let a = solve_body(&robot, leg, &p_body, Knee::Up).unwrap();
        let b = solve_leg(l, &l.leg_from_body_point(&p_body), Knee::Up).unwrap();
        assert_eq!(a, b);
        // The neutral foot lies straight out along the mount: q1 = 0.
        assert_relative_eq!(a.q_rad[0], 0.0, epsilon = 1e-12);
    }
}

/// A hand-computed case: Leg1 of the shipped robot, foot 130 mm out and
/// 110 mm down in the leg frame. r = 130 − 55 = 75, z = −110,
/// R = √(75² + 110²); knee up: θ2 = atan2(z, r) + acos((R² + L2² − L3²)/(2 L2 R)),
/// interior knee angle κ = acos((L2² + L3² − R²)/(2 L2 L3)), θ3 = −(π − κ),
/// q3 = θ3 + 90°.
#[test]
fn hand_computed_ik_of_the_shipped_leg() {
    let robot = shipped();
    let l = robot.leg(LegId::FrontRight);
    let (l2, l3, r, z) = (80.0f64, 125.0f64, 75.0f64, -110.0f64);
    let big_r = (r * r + z * z).sqrt();
    let theta2 = z.atan2(r) + ((big_r * big_r + l2 * l2 - l3 * l3) / (2.0 * l2 * big_r)).acos();
    let kappa = ((l2 * l2 + l3 * l3 - big_r * big_r) / (2.0 * l2 * l3)).acos();
    let q3 = -(std::f64::consts::PI - kappa) + std::f64::consts::FRAC_PI_2;
    let sol = solve_leg(l, &Point3::new(130.0, 0.0, -110.0), Knee::Up).unwrap();
    assert_relative_eq!(sol.q_rad[0], 0.0, epsilon = 1e-12);
    assert_relative_eq!(sol.q_rad[1], theta2, epsilon = 1e-12);
    assert_relative_eq!(sol.q_rad[2], q3, epsilon = 1e-12);
    // 10.769308° and −12.415527°, as `spider-ik solve --leg 1 130 0 -110` prints.
    assert_relative_eq!(sol.q_rad[1].to_degrees(), 10.769308, epsilon = 5e-7);
    assert_relative_eq!(sol.q_rad[2].to_degrees(), -12.415527, epsilon = 5e-7);
}

/// The paper's eq. (5) as printed, q3 = acos(c / (2 L2 L3)), is wrong: for
/// L2 = L3 = 1, a foot at r = 1, z = −1 it gives 0° where the knee must be
/// at ±90°. The corrected solver round-trips.
#[test]
fn printed_eq5_fails_and_the_corrected_one_round_trips() {
    use spider_kit::kinematics::ik::paper_eq5_as_printed;
    let printed = paper_eq5_as_printed(1.0, 1.0, 1.0, -1.0);
    assert_relative_eq!(printed, 0.0, epsilon = 1e-12);
    // The formula as printed, elsewhere: acos((r² + z² + L2² − L3²) / (2 L2 L3)),
    // NaN where that leaves [−1, 1].
    let c = 75.0f64.powi(2) + 110.0f64.powi(2) + 80.0f64.powi(2) - 125.0f64.powi(2);
    assert_relative_eq!(
        paper_eq5_as_printed(80.0, 125.0, 75.0, -110.0),
        (c / (2.0 * 80.0 * 125.0)).acos(),
        epsilon = 1e-15
    );
    assert!(paper_eq5_as_printed(1.0, 1.0, 2.0, 0.0).is_nan());

    let yaml = r#"
name: unit-leg
body: {length_mm: 10, width_mm: 10, mass_kg: 1, com_mm: [0, 0, 0]}
template:
  mount_symmetric: {x_mm: 0, y_mm: 0, yaw_deg: 0}
  dh:
    - {a_mm: 0, alpha_deg: 90}
    - {a_mm: 1, alpha_deg: 0}
    - {a_mm: 1, alpha_deg: 0}
  limits_deg: [[-180, 180], [-180, 180], [-180, 180]]
  max_speed_deg_s: [100, 100, 100]
  neutral_reach_mm: 1
  servo:
    - {centre_us: 1500, us_per_deg: 5, direction: 1, min_us: 500, max_us: 2500}
    - {centre_us: 1500, us_per_deg: 5, direction: 1, min_us: 500, max_us: 2500}
    - {centre_us: 1500, us_per_deg: 5, direction: 1, min_us: 500, max_us: 2500}
legs:
  - {id: 1, servo: [{channel: 0}, {channel: 1}, {channel: 2}]}
  - {id: 2, servo: [{channel: 3}, {channel: 4}, {channel: 5}]}
  - {id: 3, servo: [{channel: 6}, {channel: 7}, {channel: 8}]}
  - {id: 4, servo: [{channel: 9}, {channel: 10}, {channel: 11}]}
"#;
    let robot = robot::load_str(yaml, Path::new("unit-leg.yaml")).unwrap();
    let l = robot.leg(LegId::FrontRight);
    let target = Point3::new(1.0, 0.0, -1.0);
    // With the printed q3 = 0 the leg is stretched: the foot lands at
    // distance 2 from the femur joint, not √2.
    let q2_printed = 0.0f64;
    let stretched = foot_leg(l, &[0.0, q2_printed, printed]);
    assert!((stretched - target).norm() > 0.5);

    let up = solve_leg(l, &target, Knee::Up).unwrap();
    let down = solve_leg(l, &target, Knee::Down).unwrap();
    assert_relative_eq!(
        up.q_rad[2].abs(),
        std::f64::consts::FRAC_PI_2,
        epsilon = 1e-12
    );
    assert_relative_eq!(up.q_rad[2], -std::f64::consts::FRAC_PI_2, epsilon = 1e-12);
    assert_relative_eq!(down.q_rad[2], std::f64::consts::FRAC_PI_2, epsilon = 1e-12);
    assert!((foot_leg(l, &up.q_rad) - target).norm() < 1e-12);
    assert!((foot_leg(l, &down.q_rad) - target).norm() < 1e-12);
}

#[test]
fn unreachable_targets_say_why() {
    let robot = shipped();
    let l = robot.leg(LegId::FrontRight);
    let far = solve_leg(l, &Point3::new(400.0, 0.0, 0.0), Knee::Up).unwrap_err();
    assert!(matches!(
        far,
        IkError::Unreachable { reason: Reason::TooFar { distance_mm, max_mm }, .. }
            if (distance_mm - 345.0).abs() < 1e-9 && max_mm == 205.0
    ));
    // The femur joint is 55 mm out; a foot 10 mm from it is closer than
    // |L2 − L3| = 45 mm.
    let close = solve_leg(l, &Point3::new(65.0, 0.0, 0.0), Knee::Up).unwrap_err();
    assert!(matches!(
        close,
        IkError::Unreachable { reason: Reason::TooClose { min_mm, .. }, .. } if min_mm == 45.0
    ));
    // Straight to the side: the coxa would need 90°, its limit is 60°.
    let side = solve_leg(l, &Point3::new(0.0, 150.0, -110.0), Knee::Up).unwrap_err();
    match side {
        IkError::Unreachable {
            reason:
                Reason::JointLimit {
                    joint,
                    value_rad,
                    limits,
                    ..
                },
            ..
        } => {
            assert_eq!(joint, 1);
            assert_relative_eq!(value_rad.to_degrees(), 90.0, epsilon = 1e-9);
            assert_relative_eq!(
                limits.excess_rad(value_rad).to_degrees(),
                30.0,
                epsilon = 1e-9
            );
        }
        other => panic!("expected a coxa limit, got {other:?}"),
    }
    assert!(
        side.to_string()
            .contains("L11 would be at 90.000 deg, 30.000 deg beyond its limits"),
        "{side}"
    );
    let nan = solve_leg(l, &Point3::new(f64::NAN, 0.0, 0.0), Knee::Up).unwrap_err();
    assert!(matches!(nan, IkError::NonFinite { axis: 'x', .. }));
    let inf = solve_body(
        &robot,
        LegId::BackLeft,
        &Point3::new(0.0, f64::INFINITY, 0.0),
        Knee::Up,
    )
    .unwrap_err();
    assert!(matches!(inf, IkError::NonFinite { axis: 'y', .. }));
}

/// A foot behind the coxa axis, reachable only with the coxa turned half a
/// turn (wide-limit robot).
#[test]
fn foot_behind_the_coxa_uses_the_turned_coxa() {
    let robot = robot_at("tests/fixtures/wide.yaml");
    let l = robot.leg(LegId::FrontRight);
    // θ offsets: q1 = θ1 − 10°. The direct candidate needs θ1 = 180°.
    let target = Point3::new(-40.0, 0.0, -60.0);
    let sol = solve_leg(l, &target, Knee::Up).unwrap();
    assert!((foot_leg(l, &sol.q_rad) - target).norm() < 1e-9);
    // Direct: r = 40 − 20 = 20; its candidate is inside the wide limits, so
    // it is preferred.
    assert!(!sol.coxa_turned);

    let shipped = shipped();
    let l = shipped.leg(LegId::FrontRight);
    // Just behind the coxa axis, under it: the direct coxa angle (180°) is
    // outside ±60°, the turned one (0°) reaches with the femur pointing down
    // and back.
    let target = Point3::new(-5.0, 0.0, -120.0);
    let sol = solve_leg(l, &target, Knee::Up).unwrap();
    assert!(sol.coxa_turned);
    assert_relative_eq!(sol.q_rad[0], 0.0, epsilon = 1e-12);
    assert!((foot_leg(l, &sol.q_rad) - target).norm() < 1e-9);
}

/// Targets exactly at full stretch (the workspace boundary) still solve and
/// round-trip: the factored discriminant keeps them accurate.
#[test]
fn boundary_targets_round_trip() {
    // θ3 = 0: fully stretched.
    round_trips_with_tibia_at(0.0, "stretched");
}

/// For θ2 all round and θ3 fixed, the FK target of a wide-limit leg is
/// solved back onto itself by both knee branches.
fn round_trips_with_tibia_at(th3: f64, what: &str) {
    let robot = robot_at("tests/fixtures/wide.yaml");
    let l = robot.leg(LegId::FrontLeft);
    for k in 0..64 {
        let th2 = -3.0 + 6.0 * f64::from(k) / 63.0;
        let q = [
            0.3,
            th2 - l.dh[1].theta_offset_rad,
            th3 - l.dh[2].theta_offset_rad,
        ];
        let target = foot_leg(l, &q);
        for knee in [Knee::Up, Knee::Down] {
            let sol = solve_leg(l, &target, knee).unwrap_or_else(|e| panic!("{e}"));
            let err = (foot_leg(l, &sol.q_rad) - target).norm();
            assert!(err < 1e-9, "{what} leg off by {err} mm at θ2 = {th2}");
        }
    }
}

/// An IK answer is always FK-verified: a leg built without the loader's
/// bounds (a θ offset of 1e17 rad, which defeats double precision in the
/// wrap to (−π, π]) gets no answer rather than a wrong one. Before the
/// check, the same leg answered with an FK miss of about 10 mm.
#[test]
fn an_answer_that_fk_does_not_confirm_is_an_error() {
    let robot = shipped();
    let l = robot.leg(LegId::FrontRight);
    let mut dh = l.dh;
    dh[1].theta_offset_rad = 1e17;
    let leg = spider_kit::robot::Leg::new(
        l.id,
        l.name.clone(),
        l.mount,
        dh,
        [spider_kit::robot::JointLimits {
            min_rad: -std::f64::consts::PI,
            max_rad: std::f64::consts::PI,
        }; 3],
        l.max_speed_deg_s,
        l.neutral_reach_mm,
        l.servo,
    );
    let target = nalgebra::Point3::new(190.0, 0.0, -110.0);
    match solve_leg(&leg, &target, Knee::Up) {
        Err(e @ IkError::FkMismatch { residual_mm, .. }) => {
            assert!(residual_mm > 1e-6, "{residual_mm}");
            assert_eq!(e.code(), "fk_mismatch");
            assert!(e.to_string().contains("by forward kinematics"), "{e}");
        }
        other => panic!("expected an FK mismatch, got {other:?}"),
    }
    // The shipped leg answers, and its answer is within the tolerance.
    let sol = solve_leg(l, &target, Knee::Up).unwrap();
    assert!((foot_leg(l, &sol.q_rad) - target).norm() <= spider_kit::kinematics::FK_TOLERANCE_MM);
}

/// Every status code names its leg and joint (`limit_L{leg}{joint}`), from
/// the code function, from a limit reason and from an IK error.
#[test]
fn status_codes_name_the_leg_and_joint() {
    use spider_kit::kinematics::ik::limit_code;
    use spider_kit::robot::JointLimits;
    let limits = JointLimits {
        min_rad: -1.0,
        max_rad: 1.0,
    };
    for leg in LegId::ALL {
        for joint in 1..=3 {
            let want = format!("limit_L{}{}", leg.number(), joint);
            assert_eq!(limit_code(leg, joint), want);
            let reason = Reason::JointLimit {
                leg,
                joint,
                value_rad: 2.0,
                limits,
            };
            assert_eq!(reason.code(leg), want);
            let e = IkError::Unreachable {
                leg,
                target_leg_mm: [0.0; 3],
                knee: Knee::Up,
                reason,
            };
            assert_eq!(e.code(), want);
            assert!(!e.is_bad_input(), "{e}");
        }
        let far = Reason::TooFar {
            distance_mm: 300.0,
            max_mm: 205.0,
        };
        let close = Reason::TooClose {
            distance_mm: 1.0,
            min_mm: 5.0,
        };
        assert_eq!(far.code(leg), "too_far");
        assert_eq!(close.code(leg), "too_close");
        let mismatch = IkError::FkMismatch {
            leg,
            target_leg_mm: [0.0; 3],
            residual_mm: 1.0,
        };
        assert_eq!(mismatch.code(), "fk_mismatch");
        assert!(!mismatch.is_bad_input());
        let nan = IkError::NonFinite {
            leg,
            axis: 'x',
            value: f64::NAN,
        };
        let huge = IkError::OutOfRange {
            leg,
            axis: 'z',
            value: 1e300,
        };
        assert_eq!((nan.code(), huge.code()), ("non_finite", "out_of_range"));
        assert!(nan.is_bad_input() && huge.is_bad_input());
    }
}

/// When both coxa candidates reach the target but miss the joint limits,
/// the report names the candidate that misses by less (the direct one on a
/// tie or when only the direct one reaches). The oracle solves each
/// candidate alone on a copy of the robot with wide limits (the turned one
/// by pinning q1 to its turned value) and measures the excess by hand.
#[test]
fn an_unreachable_target_reports_the_candidate_that_misses_least() {
    use spider_kit::robot::JointLimits;
    use spider_kit::units::wrap_pi;
    let wide = &robots()[1];
    let deg = |lo: f64, hi: f64| JointLimits {
        min_rad: lo.to_radians(),
        max_rad: hi.to_radians(),
    };
    let mut tight = wide.clone();
    for leg in &mut tight.legs {
        leg.limits = [deg(-60.0, 60.0), deg(-80.0, 85.0), deg(-80.0, 80.0)];
    }
    let excess = |limits: &[JointLimits; 3], q: &[f64; 3]| -> (f64, usize) {
        (0..3)
            .map(|j| (limits[j].excess_rad(q[j]), j + 1))
            // The worst joint; on a tie the later one, as the solver picks.
            .fold((0.0, 0), |a, b| if b.0 >= a.0 { b } else { a })
    };
    let (mut turned_reported, mut direct_reported) = (0, 0);
    for leg_id in LegId::ALL {
        for i in 0..6 {
            for k in 0..6 {
                for m in 0..6 {
                    let f = [i, k, m].map(|n| 0.04 + 0.92 * n as f64 / 5.0);
                    let q = q_from_fractions(wide, leg_id, f);
                    let leg = wide.leg(leg_id);
                    let p = foot_leg(leg, &q);
                    let knee = knee_of(wide, leg_id, &q);
                    let Ok(direct) = solve_leg(leg, &p, knee) else {
                        continue;
                    };
                    if direct.coxa_turned {
                        continue;
                    }
                    let off1 = leg.dh[0].theta_offset_rad;
                    let th1 = direct.q_rad[0] + off1;
                    let turned_th1 = if th1 > 0.0 {
                        th1 - std::f64::consts::PI
                    } else {
                        th1 + std::f64::consts::PI
                    };
                    let q1_turned = wrap_pi(turned_th1 - off1);
                    let mut pinned = wide.clone();
                    pinned.legs[leg_id.index()].limits[0] = JointLimits {
                        min_rad: q1_turned - 1e-9,
                        max_rad: q1_turned + 1e-9,
                    };
                    let Ok(turned) = solve_leg(pinned.leg(leg_id), &p, knee) else {
                        continue;
                    };
                    assert!(turned.coxa_turned);
                    let limits = &tight.leg(leg_id).limits;
                    let (ed, jd) = excess(limits, &direct.q_rad);
                    let (et, jt) = excess(limits, &turned.q_rad);
                    // Both must miss, and clearly (the limits' tolerance).
                    if ed < 1e-6 || et < 1e-6 {
                        continue;
                    }
                    let (want_joint, want_value) = if et < ed {
                        turned_reported += 1;
                        (jt, turned.q_rad[jt - 1])
                    } else {
                        direct_reported += 1;
                        (jd, direct.q_rad[jd - 1])
                    };
                    match solve_leg(tight.leg(leg_id), &p, knee) {
                        Err(IkError::Unreachable {
                            reason:
                                Reason::JointLimit {
                                    joint, value_rad, ..
                                },
                            ..
                        }) => {
                            assert_eq!(joint, want_joint, "{leg_id} q {q:?}: excess {ed} / {et}");
                            assert_relative_eq!(value_rad, want_value, epsilon = 1e-9);
                        }
                        other => panic!("{leg_id} q {q:?}: {other:?}"),
                    }
                }
            }
        }
    }
    // Both sides of the choice were exercised.
    assert!(
        turned_reported >= 5 && direct_reported >= 5,
        "{turned_reported} / {direct_reported}"
    );
}

/// Fully folded legs round trip too (the inner boundary of the workspace,
/// |L2 − L3| from the femur joint), for both knee branches.
#[test]
fn folded_targets_round_trip() {
    round_trips_with_tibia_at(std::f64::consts::PI, "folded");
}

/// The workspace boundary's slack (a relative 1e-12) is inclusive: a
/// target exactly that far beyond full stretch, or exactly that far inside
/// full fold, is answered; one a little further is not. The targets are
/// built so that the femur-joint distance is the boundary value to the bit
/// (y = 0 and z = d1, or x = a1).
#[test]
fn the_boundary_slack_is_inclusive() {
    let robot = robot_at("tests/fixtures/wide.yaml");
    let l = robot.leg(LegId::FrontLeft);
    let (a1, d1) = (l.dh[0].a_mm, l.dh[0].d_mm);
    let (l2, l3) = (l.dh[1].a_mm, l.dh[2].a_mm);
    let slack = 1e-12;
    // Stretched along x: r = x − a1 exactly.
    let far = (l2 + l3) * (1.0 + slack);
    let x = far + a1;
    assert_eq!(
        x - a1,
        far,
        "the test's target must hit the boundary exactly"
    );
    for knee in [Knee::Up, Knee::Down] {
        let at = Point3::new(x, 0.0, d1);
        assert!(solve_leg(l, &at, knee).is_ok(), "{knee:?}");
        let beyond = Point3::new(x + 1e-9, 0.0, d1);
        assert!(
            matches!(
                solve_leg(l, &beyond, knee),
                Err(IkError::Unreachable {
                    reason: Reason::TooFar { .. },
                    ..
                })
            ),
            "{knee:?}"
        );
    }
    // Folded straight down: r = 0, |z| = |z_target − d1| exactly. The
    // turned coxa (femur joint on the other side, r = −2·a1) also reaches
    // these targets, so the direct candidate's verdict shows in
    // `coxa_turned`.
    let near = (l2 - l3).abs() * (1.0 - slack);
    let z = d1 - near;
    assert_eq!(
        (z - d1).abs(),
        near,
        "the test's target must hit the boundary exactly"
    );
    for knee in [Knee::Up, Knee::Down] {
        let at = Point3::new(a1, 0.0, z);
        let sol = solve_leg(l, &at, knee).unwrap_or_else(|e| panic!("{knee:?}: {e}"));
        assert!(
            !sol.coxa_turned,
            "{knee:?}: the direct candidate reaches the boundary"
        );
        assert!((foot_leg(l, &sol.q_rad) - at).norm() < 1e-9);
        let inside = Point3::new(a1, 0.0, z + 1e-9);
        let sol = solve_leg(l, &inside, knee).unwrap_or_else(|e| panic!("{knee:?}: {e}"));
        assert!(
            sol.coxa_turned,
            "{knee:?}: too close for the direct candidate"
        );
    }
}

/// `solve_leg` itself bounds its target (±MAX_TARGET_MM, inclusive): a
/// coordinate of exactly 1 km is a (far) target, one beyond is out of
/// range, a non-finite one is not a number; the bound comes before any
/// arithmetic, for every axis.
#[test]
fn solve_leg_bounds_its_target_on_every_axis() {
    use spider_kit::kinematics::MAX_TARGET_MM;
    let robot = shipped();
    let leg = robot.leg(LegId::FrontRight);
    for axis in 0..3 {
        let with = |v: f64| {
            let mut p = [100.0, 0.0, -100.0];
            p[axis] = v;
            Point3::new(p[0], p[1], p[2])
        };
        for sign in [1.0, -1.0] {
            match solve_leg(leg, &with(sign * MAX_TARGET_MM), Knee::Up) {
                Err(IkError::Unreachable {
                    reason: Reason::TooFar { .. },
                    ..
                }) => {}
                other => panic!("axis {axis}, {sign} km: {other:?}"),
            }
            let beyond = sign * (MAX_TARGET_MM + 1.0);
            match solve_leg(leg, &with(beyond), Knee::Up) {
                Err(e @ IkError::OutOfRange { value, .. }) => {
                    assert_eq!(value, beyond);
                    assert!(e.is_bad_input());
                }
                other => panic!("axis {axis}, beyond: {other:?}"),
            }
        }
        assert!(matches!(
            solve_leg(leg, &with(f64::NAN), Knee::Up),
            Err(IkError::NonFinite { .. })
        ));
    }
}

/// The straight-line reach (`spider_kit::reach`): what the gait planner's
/// ¾ rule and `spider-ik reach` stand on.
mod reach_segments {
    use super::*;
    use spider_kit::reach::{
        BOUNDARY_TOLERANCE_MM, Direction, ReachError, reach_along, reach_segment,
    };

    /// The shipped forward gait's stance height (body frame, mm).
    const STANCE_Z_MM: f64 = -150.0;

    const DIRECTIONS: [Direction; 4] = [
        Direction::Forward,
        Direction::Backward,
        Direction::Left,
        Direction::Right,
    ];

    fn through(robot: &Robot, leg: LegId) -> Point3<f64> {
        robot.leg(leg).neutral_foot_body(STANCE_Z_MM)
    }

    #[test]
    fn a_direction_that_is_zero_not_finite_or_not_horizontal_is_refused() {
        let robot = shipped();
        let leg = LegId::FrontRight;
        let seg = |d: Vector3<f64>| reach_segment(&robot, leg, through(&robot, leg), d, Knee::Up);
        for bad in [
            Vector3::zeros(),
            Vector3::new(f64::NAN, 0.0, 0.0),
            Vector3::new(0.0, f64::INFINITY, 0.0),
            Vector3::new(1.0, 0.0, f64::NAN),
            Vector3::new(1.0, 0.0, 1e-6),
            Vector3::new(0.0, 1.0, -0.5),
        ] {
            match seg(bad) {
                Err(ReachError::BadDirection { x, y, z }) => {
                    // The error carries the direction as given.
                    assert!(
                        [x, y, z]
                            .iter()
                            .zip(bad.iter())
                            .all(|(a, b)| a == b || (a.is_nan() && b.is_nan())),
                        "{bad:?}"
                    );
                }
                other => panic!("{bad:?}: {other:?}"),
            }
        }
        // Horizontal within 1e-12 of the direction's length (inclusive),
        // whatever its length.
        for fine in [
            Vector3::new(1.0, 0.0, 1e-12),
            Vector3::new(1000.0, 0.0, 1e-10),
            Vector3::new(0.0, -1.0, -1e-13),
        ] {
            assert!(seg(fine).is_ok(), "{fine:?}: {:?}", seg(fine));
        }
    }

    #[test]
    fn the_direction_is_normalised_and_its_length_does_not_matter() {
        let robot = shipped();
        for leg in LegId::ALL {
            let unit = reach_segment(
                &robot,
                leg,
                through(&robot, leg),
                Vector3::new(0.6, 0.8, 0.0),
                Knee::Up,
            )
            .unwrap();
            let long = reach_segment(
                &robot,
                leg,
                through(&robot, leg),
                Vector3::new(6.0, 8.0, 0.0),
                Knee::Up,
            )
            .unwrap();
            assert_relative_eq!(
                long.direction_body,
                Vector3::new(0.6, 0.8, 0.0),
                epsilon = 1e-15
            );
            assert_relative_eq!(long.t_start_mm, unit.t_start_mm, epsilon = 1e-12);
            assert_relative_eq!(long.t_end_mm, unit.t_end_mm, epsilon = 1e-12);
            assert!(long.t_start_mm < 0.0 && long.t_end_mm > 0.0, "{long:?}");
            assert_relative_eq!(
                long.length_mm(),
                long.t_end_mm - long.t_start_mm,
                epsilon = 0.0
            );
        }
    }

    #[test]
    fn every_point_of_a_segment_is_reachable_and_just_past_its_ends_is_not() {
        let robot = shipped();
        for leg in LegId::ALL {
            for dir in DIRECTIONS {
                let s = reach_along(&robot, leg, dir, STANCE_Z_MM, None).unwrap();
                assert_eq!(s.leg, leg);
                assert_relative_eq!(s.through_body, through(&robot, leg), epsilon = 0.0);
                assert_relative_eq!(s.direction_body, dir.unit_body(), epsilon = 1e-15);
                let at = |t: f64| s.through_body + s.direction_body * t;
                let ok = |t: f64| solve_body(&robot, leg, &at(t), robot.default_knee).is_ok();
                for k in 0..=100 {
                    let t = s.t_start_mm + s.length_mm() * f64::from(k) / 100.0;
                    assert!(ok(t), "{leg:?} {dir}: {t} mm inside the segment fails");
                }
                // The ends are boundaries to the bisection's tolerance.
                let past = 2.0 * BOUNDARY_TOLERANCE_MM + 1e-9;
                assert!(
                    !ok(s.t_end_mm + past),
                    "{leg:?} {dir}: past the end reaches"
                );
                assert!(
                    !ok(s.t_start_mm - past),
                    "{leg:?} {dir}: before the start reaches"
                );
            }
        }
    }

    #[test]
    fn a_chord_across_the_whole_reach_is_found_to_its_far_end() {
        // The wide test robot (full joint ranges, d1 = 7 mm) reaches, at its
        // femur joint's height, an annulus about the coxa axis from 10 to
        // 170 mm (the foot also reaches over the axis). A line tangent to a
        // circle of 10.5 mm, from 1.7 mm inside the outer edge, crosses it
        // all: about 338 mm, more than the scan's bound without its slack
        // (2·(L1 + L2 + L3 − d1) = 326 mm) and twice the leg's length.
        let robot = robot_at("tests/fixtures/wide.yaml");
        let leg = LegId::FrontRight;
        let l = robot.leg(leg);
        let femur = joint_frames_leg(l, &[0.3, 0.0, 0.0])[0];
        let z = femur[(2, 3)];
        let (tangent, dir) = (Vector3::new(0.0, 10.5, 0.0), Vector3::x());
        let half = (169.5f64.powi(2) - 10.5f64.powi(2)).sqrt();
        let base_leg = Point3::new(-half, 10.5, z);
        assert!((base_leg.coords - tangent).xy().norm() > 160.0);
        let base = l.body_from_leg_point(&base_leg);
        let dir_body = l.body_from_leg() * dir;
        let s = reach_segment(&robot, leg, base, dir_body, Knee::Up).unwrap();
        let r = l.reach_radius_mm();
        assert!(
            s.t_end_mm > 2.0 * (r - l.dh[0].d_mm.abs()) + 1.0 && s.t_end_mm > r + 10.0,
            "{s:?}"
        );
        let ok = |t: f64| solve_body(&robot, leg, &(base + s.direction_body * t), Knee::Up).is_ok();
        for k in 0..=200 {
            let t = s.t_start_mm + s.length_mm() * f64::from(k) / 200.0;
            assert!(ok(t), "{t} mm inside the chord fails");
        }
        let past = 2.0 * BOUNDARY_TOLERANCE_MM + 1e-9;
        assert!(!ok(s.t_end_mm + past), "past the far end reaches: {s:?}");
        assert!(!ok(s.t_start_mm - past), "before the start reaches: {s:?}");
    }

    #[test]
    fn an_unreachable_base_point_is_named() {
        let robot = shipped();
        let far = Point3::new(900.0, 0.0, STANCE_Z_MM);
        match reach_segment(&robot, LegId::FrontLeft, far, Vector3::x(), Knee::Up) {
            Err(ReachError::BaseUnreachable {
                leg, point_body_mm, ..
            }) => {
                assert_eq!(leg, LegId::FrontLeft);
                assert_eq!(point_body_mm, [900.0, 0.0, STANCE_Z_MM]);
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn the_forward_stance_on_each_legs_reach_map() {
        use spider_kit::reach::stance_on_map;
        let robot = shipped();
        let root = Path::new(env!("CARGO_MANIFEST_DIR"));
        let spec = spider_kit::gait::load(&root.join("gaits/forward.yaml")).unwrap();
        let forward = spider_kit::gait::plan(&robot, &spec).unwrap();
        for leg in LegId::ALL {
            let s = stance_on_map(&robot, leg, &forward).unwrap();
            assert_eq!(s.gait, "forward");
            // The part in use lies inside the reach segment, and is the
            // table's own record of it, at the stance height (leg frame).
            assert!(
                s.segment_r_mm.0 <= s.used_r_mm.0 && s.used_r_mm.1 <= s.segment_r_mm.1,
                "{s:?}"
            );
            let l = robot.leg(leg);
            let r = forward.reach.iter().find(|r| r.leg == leg).unwrap();
            let from_axis = |p: &Point3<f64>| {
                let q = l.leg_from_body_point(p);
                q.x.hypot(q.y)
            };
            let ends = [&r.used_start_mm, &r.used_end_mm].map(from_axis);
            let (lo, hi) = (ends[0].min(ends[1]), ends[0].max(ends[1]));
            // A straight segment: its ends bound the distances, its
            // nearest point to the axis may lie inside.
            assert!(
                s.used_r_mm.0 <= lo + 1e-9 && (s.used_r_mm.1 - hi).abs() < 1e-9,
                "{s:?}"
            );
            assert!(s.used_r_mm.1 - s.used_r_mm.0 > 10.0, "{s:?}");
            let seg = [&r.segment_start_mm, &r.segment_end_mm].map(from_axis);
            assert!(
                (s.segment_r_mm.1 - seg[0].max(seg[1])).abs() < 1e-9,
                "{s:?}"
            );
            let hip_z = l.body_from_leg_point(&Point3::origin()).z;
            assert!(
                (s.z_mm - (forward.stance_height_mm - hip_z)).abs() < 1e-9,
                "{s:?}"
            );
        }
        // A table without a leg's reach record has no stance on its map.
        let mut bare = forward.clone();
        for r in &mut bare.reach {
            if r.leg == LegId::BackLeft {
                r.leg = LegId::FrontLeft;
            }
        }
        assert!(stance_on_map(&robot, LegId::BackLeft, &bare).is_none());
        assert!(stance_on_map(&robot, LegId::FrontLeft, &bare).is_some());
    }

    #[test]
    fn the_reach_map_samples_every_femur_and_tibia_angle_in_the_legs_plane() {
        use spider_kit::reach::workspace_map;
        for robot in [shipped(), robot_at("tests/fixtures/wide.yaml")] {
            for leg in [LegId::FrontRight, LegId::BackLeft] {
                let l = robot.leg(leg);
                let step_deg = 7.0;
                let map = workspace_map(&robot, leg, step_deg);
                assert_eq!(map.leg, leg);
                // Evenly spaced angles from limit to limit, no step longer
                // than asked for.
                let grid = |j: usize| -> Vec<f64> {
                    let (lo, hi) = (l.limits[j].min_rad, l.limits[j].max_rad);
                    let n = ((hi - lo) / step_deg.to_radians()).ceil() as usize;
                    assert!((hi - lo) / n as f64 <= step_deg.to_radians() + 1e-15);
                    (0..=n)
                        .map(|k| lo + (hi - lo) * k as f64 / n as f64)
                        .collect()
                };
                let (q2s, q3s) = (grid(1), grid(2));
                assert_eq!(map.q3_samples, q3s.len());
                assert_eq!(map.points.len(), q2s.len() * q3s.len());
                // Each point is the foot in the leg's vertical plane: its
                // distance from the coxa axis and its height, the same at
                // any coxa angle.
                for (i, &q2) in q2s.iter().enumerate() {
                    for (k, &q3) in q3s.iter().enumerate() {
                        let (r, z) = map.points[i * map.q3_samples + k];
                        let p = foot_leg(l, &[0.7, q2, q3]);
                        assert_relative_eq!(r.abs(), p.x.hypot(p.y), epsilon = 1e-9);
                        assert_relative_eq!(z, p.z, epsilon = 1e-9);
                    }
                }
                // The edges are the grid's rows and columns at the limits.
                let names: Vec<&str> = map.limit_curves.iter().map(|c| c.0.as_str()).collect();
                let deg = |r: f64| format!("{:.0}°", r.to_degrees());
                assert_eq!(
                    names,
                    [
                        format!("q2 = {}", deg(l.limits[1].min_rad)),
                        format!("q2 = {}", deg(l.limits[1].max_rad)),
                        format!("q3 = {}", deg(l.limits[2].min_rad)),
                        format!("q3 = {}", deg(l.limits[2].max_rad)),
                    ]
                );
                let n3 = map.q3_samples;
                let row = |i: usize| map.points[i * n3..(i + 1) * n3].to_vec();
                let column = |k: usize| -> Vec<(f64, f64)> {
                    (0..q2s.len()).map(|i| map.points[i * n3 + k]).collect()
                };
                let same = |a: &[(f64, f64)], b: &[(f64, f64)]| {
                    a.len() == b.len()
                        && a.iter()
                            .zip(b)
                            .all(|(p, q)| (p.0 - q.0).abs() < 1e-9 && (p.1 - q.1).abs() < 1e-9)
                };
                assert!(same(&map.limit_curves[0].1, &row(0)));
                assert!(same(&map.limit_curves[1].1, &row(q2s.len() - 1)));
                assert!(same(&map.limit_curves[2].1, &column(0)));
                assert!(same(&map.limit_curves[3].1, &column(n3 - 1)));
                assert_eq!(map.femur_joint, (l.l1_mm(), l.dh[0].d_mm));
                assert_eq!(map.max_reach_mm, l.l2_mm() + l.l3_mm());
                assert_eq!(map.min_reach_mm, (l.l2_mm() - l.l3_mm()).abs());
            }
        }
    }

    #[test]
    fn directions_print_their_names() {
        let names: Vec<String> = DIRECTIONS.iter().map(|d| d.to_string()).collect();
        assert_eq!(names, ["forward", "backward", "left", "right"]);
        for d in DIRECTIONS {
            assert_eq!(d.to_string(), d.name());
        }
    }
}

/// When both coxa candidates miss only their joint limits and by exactly
/// as much, the direct one (the natural posture) is reported.
#[test]
fn an_exact_tie_between_the_coxa_candidates_reports_the_direct_one() {
    use spider_kit::robot::JointLimits;
    let mut robot = robots()[1].clone();
    let leg_id = LegId::FrontRight;
    // A target on the leg frame's y axis: the direct coxa angle is +90°,
    // the turned one −90° (no θ1 offset), each 30° beyond ±60°.
    robot.legs[leg_id.index()].dh[0].theta_offset_rad = 0.0;
    let wide = robot.leg(leg_id).clone();
    let p = Point3::new(0.0, 20.0, -120.0);
    let knee = Knee::Up;
    let direct = solve_leg(&wide, &p, knee).expect("reachable with wide limits");
    assert!(!direct.coxa_turned);
    assert_eq!(direct.q_rad[0], std::f64::consts::FRAC_PI_2);
    let mut pinned = wide.clone();
    pinned.limits[0] = JointLimits {
        min_rad: -std::f64::consts::FRAC_PI_2 - 1e-9,
        max_rad: -std::f64::consts::FRAC_PI_2 + 1e-9,
    };
    let turned = solve_leg(&pinned, &p, knee).expect("the turned candidate reaches");
    assert!(turned.coxa_turned);
    assert_eq!(turned.q_rad[0], -std::f64::consts::FRAC_PI_2);
    let mut tight = wide.clone();
    tight.limits[0] = JointLimits {
        min_rad: (-60.0f64).to_radians(),
        max_rad: 60.0f64.to_radians(),
    };
    let ex = |q: f64| tight.limits[0].excess_rad(q);
    assert_eq!(ex(direct.q_rad[0]), ex(turned.q_rad[0]), "an exact tie");
    match solve_leg(&tight, &p, knee) {
        Err(IkError::Unreachable {
            reason: Reason::JointLimit {
                joint, value_rad, ..
            },
            ..
        }) => assert_eq!((joint, value_rad), (1, std::f64::consts::FRAC_PI_2)),
        other => panic!("{other:?}"),
    }
}

/// `solve_body` bounds its target in the body frame, before the change to
/// the leg frame: the error names the body-frame axis and value as given.
#[test]
fn solve_body_bounds_its_target_before_the_frame_change() {
    use spider_kit::kinematics::MAX_TARGET_MM;
    let robot = shipped();
    for leg in LegId::ALL {
        for axis in 0..3 {
            for v in [1.5 * MAX_TARGET_MM, -1.5 * MAX_TARGET_MM, 1e308, -1e308] {
                let mut p = [100.0, 50.0, -100.0];
                p[axis] = v;
                match solve_body(&robot, leg, &Point3::from(p), Knee::Up) {
                    Err(IkError::OutOfRange { axis: a, value, .. }) => {
                        assert_eq!((a, value), (['x', 'y', 'z'][axis], v), "{leg}")
                    }
                    other => panic!("{leg} {p:?}: {other:?}"),
                }
            }
            // At the bound itself the body-frame check passes; the target is
            // too far, or out of range only in the leg frame (another value).
            for v in [MAX_TARGET_MM, -MAX_TARGET_MM] {
                let mut p = [100.0, 50.0, -100.0];
                p[axis] = v;
                match solve_body(&robot, leg, &Point3::from(p), Knee::Up) {
                    Err(IkError::Unreachable {
                        reason: Reason::TooFar { .. },
                        ..
                    }) => {}
                    Err(IkError::OutOfRange { value, .. }) => assert_ne!(value, v, "{leg} {p:?}"),
                    other => panic!("{leg} {p:?}: {other:?}"),
                }
            }
            let mut p = [100.0, 50.0, -100.0];
            p[axis] = f64::NEG_INFINITY;
            match solve_body(&robot, leg, &Point3::from(p), Knee::Up) {
                Err(IkError::NonFinite { axis: a, .. }) => assert_eq!(a, ['x', 'y', 'z'][axis]),
                other => panic!("{leg} {p:?}: {other:?}"),
            }
        }
    }
}
