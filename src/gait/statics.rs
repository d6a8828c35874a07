//! Static loads of a gait frame: how the robot's weight is shared among the
//! stance feet, and the torque each servo needs to hold the frame still.
//!
//! The body is level (the planner only translates it), so gravity is −z of
//! the body frame. Masses are those of the URDF (`robot::urdf`): 3 % of the
//! robot's mass for each coxa, femur and tibia link at the middle of its
//! segment, 0.5 % for each foot, the rest in the body at the robot file's
//! `com_mm`; the centre of mass of a pose follows the legs (unlike the
//! stability margin's, which is `com_mm` itself).
//!
//! **Foot forces.** The stance feet carry the whole weight `W`. With three
//! feet the vertical forces are exact: force balance and the two moments
//! about the centre of mass are three equations in three unknowns. With
//! four feet the problem is statically indeterminate; spider-kit takes the
//! least-squares (minimum-norm) forces that balance the weight and both
//! moments, `f = Aᵀ (A Aᵀ)⁻¹ b`: the distribution a symmetric, equally
//! stiff set of legs settles to when they stand symmetrically, and a
//! documented, deterministic choice otherwise. A frame whose forces would
//! need a foot to pull on the floor is [`StaticsError::Tips`]: the centre
//! of mass is outside the support polygon (the margin check fails such a
//! frame), or with four feet the minimum-norm forces cannot carry it.
//!
//! **Joint torques.** A force `F` at point `p` loads joint `j` (axis `zⱼ`
//! through `oⱼ`, from the DH frames) by `zⱼ · ((p − oⱼ) × F)` when `p` lies
//! beyond the joint; the servo must supply the opposite. Each leg's torques
//! sum the ground force on its foot (stance legs only) and the weights of
//! its own links beyond each joint.

use nalgebra::{Matrix3, Matrix4, Point2, Point3, Vector3};

use crate::kinematics::{JointAngles, joint_frames_leg};
use crate::robot::urdf::{FOOT_MASS_FRACTION, LINK_MASS_FRACTION};
use crate::robot::{Leg, LegId, Robot};

/// Standard gravity (m/s²).
pub const GRAVITY_M_S2: f64 = 9.806_65;

/// Why static loads could not be computed for a frame.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum StaticsError {
    /// Fewer than three feet are down: no static equilibrium.
    #[error("only {stance} feet are down: at least three are needed to stand still")]
    TooFewFeet {
        /// Feet in stance.
        stance: usize,
    },
    /// The stance feet lie on one line: the moments cannot balance.
    #[error("the stance feet lie on one line")]
    Collinear,
    /// Balancing the weight would need a foot to pull on the floor (the
    /// centre of mass is outside the support polygon, or, with four feet,
    /// too far from the middle for the minimum-norm distribution).
    #[error("foot {foot} would have to pull ({force_n:.2} N): the robot tips")]
    Tips {
        /// Leg number 1..=4.
        foot: u8,
        /// The force it would need (N, negative).
        force_n: f64,
    },
}

/// The vertical ground force (N) on each foot (0 for a foot in the air),
/// Leg1 first, for feet at `feet_body_mm` carrying `weight_n` whose centre
/// of mass is at `com_body_mm` (x, y in the body frame).
pub fn foot_forces_n(
    feet_body_mm: &[Point3<f64>; 4],
    stance: &[bool; 4],
    com_body_mm: &Point2<f64>,
    weight_n: f64,
) -> Result<[f64; 4], StaticsError> {
    let down: Vec<usize> = (0..4).filter(|&i| stance[i]).collect();
    // Rows: force balance, moment about the CoM's y line, about its x line
    // (lever arms in metres, so that the rows are of a size).
    let column = |i: usize| {
        Vector3::new(
            1.0,
            (feet_body_mm[i].x - com_body_mm.x) / 1000.0,
            (feet_body_mm[i].y - com_body_mm.y) / 1000.0,
        )
    };
    let b = Vector3::new(weight_n, 0.0, 0.0);
    let mut forces = [0.0; 4];
    match down.len() {
        3 => {
            let a = Matrix3::from_columns(&[column(down[0]), column(down[1]), column(down[2])]);
            let f = a.lu().solve(&b).ok_or(StaticsError::Collinear)?;
            if !f.iter().all(|v| v.is_finite()) {
                return Err(StaticsError::Collinear);
            }
            for (k, &i) in down.iter().enumerate() {
                forces[i] = f[k];
            }
        }
        4 => {
            let cols: Vec<Vector3<f64>> = (0..4).map(column).collect();
            // A Aᵀ (3×3), then f = Aᵀ (A Aᵀ)⁻¹ b.
            let aat: Matrix3<f64> = cols.iter().map(|c| c * c.transpose()).sum();
            let y = aat.lu().solve(&b).ok_or(StaticsError::Collinear)?;
            for (i, c) in cols.iter().enumerate() {
                forces[i] = c.dot(&y);
            }
            if !forces.iter().all(|v| v.is_finite()) {
                return Err(StaticsError::Collinear);
            }
        }
        n => return Err(StaticsError::TooFewFeet { stance: n }),
    }
    // A force below −1e-9 of the weight is a pull, not rounding.
    if let Some(i) = (0..4).find(|&i| forces[i] < -1e-9 * weight_n) {
        return Err(StaticsError::Tips {
            foot: i as u8 + 1,
            force_n: forces[i],
        });
    }
    Ok(forces)
}

/// The torque (N·m) each servo of `leg` must supply to hold joint angles
/// `q_rad` still under `ground_force_n` (upward, body frame, on the foot)
/// and the weights of the leg's own links (each `link_mass_kg`, the foot
/// `foot_mass_kg`). Positive torque turns the joint towards positive q.
pub fn joint_torques_nm(
    leg: &Leg,
    q_rad: &JointAngles,
    ground_force_n: f64,
    link_mass_kg: f64,
    foot_mass_kg: f64,
) -> [f64; 3] {
    let frames = joint_frames_leg(leg, q_rad);
    let origins = joint_origins_leg(&frames);
    let axis = |i: usize| -> Vector3<f64> {
        if i == 0 {
            Vector3::z()
        } else {
            let t = frames[i - 1];
            Vector3::new(t[(0, 2)], t[(1, 2)], t[(2, 2)])
        }
    };
    // Body-frame vectors in the leg frame (the mount is a pure rotation
    // about z plus a translation; vectors only rotate).
    let iso = leg.body_from_leg();
    let down_leg = iso.inverse_transform_vector(&-Vector3::z());
    let up_leg = -down_leg;
    let g = GRAVITY_M_S2;
    // Loads: (point in the leg frame (mm), force (N), first joint index it
    // lies beyond, 0-based: the link of joint i lies beyond joints 0..=i).
    let [coxa, femur, tibia, foot] = link_points_leg(&origins);
    let loads = [
        (coxa, down_leg * (link_mass_kg * g), 0),
        (femur, down_leg * (link_mass_kg * g), 1),
        (tibia, down_leg * (link_mass_kg * g), 2),
        (
            foot,
            down_leg * (foot_mass_kg * g) + up_leg * ground_force_n,
            2,
        ),
    ];
    let mut tau = [0.0; 3];
    for (j, t) in tau.iter_mut().enumerate() {
        let (o, z) = (origins[j], axis(j));
        let mut moment = 0.0;
        for (p, f, last_joint) in &loads {
            if *last_joint >= j {
                // mm · N → N·m.
                moment += z.dot(&((p - o).cross(f))) / 1000.0;
            }
        }
        // The servo holds against the load.
        *t = -moment;
    }
    tau
}

/// The static load of one frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrameLoad {
    /// Vertical ground force on each foot (N), Leg1 first.
    pub foot_forces_n: [f64; 4],
    /// Servo torques (N·m) per leg and joint, Leg1 first.
    pub torques_nm: [[f64; 3]; 4],
}

/// The centre of mass (body frame, mm) of the URDF's mass model in a pose:
/// the body's share at the robot file's `com_mm`, each link at the middle
/// of its segment, each foot at the foot.
pub fn centre_of_mass_body_mm(robot: &Robot, joints_rad: &[JointAngles; 4]) -> Point3<f64> {
    let mass = robot.body.mass_kg;
    let link = LINK_MASS_FRACTION * mass;
    let foot = FOOT_MASS_FRACTION * mass;
    let body = mass - 4.0 * (3.0 * link + foot);
    let mut moment = robot.body.com_body_mm.coords * body;
    for id in LegId::ALL {
        let leg = robot.leg(id);
        let frames = joint_frames_leg(leg, &joints_rad[id.index()]);
        let [coxa, femur, tibia, toe] = link_points_leg(&joint_origins_leg(&frames));
        for (p, m) in [(coxa, link), (femur, link), (tibia, link), (toe, foot)] {
            moment += leg.body_from_leg_point(&p).coords * m;
        }
    }
    Point3::from(moment / mass)
}

/// The origins of a leg's joint frames 0..=3 (leg frame, mm): the leg
/// frame's origin, then the translations of `^0T_1`, `^0T_2`, `^0T_3` (the
/// last is the foot).
fn joint_origins_leg(frames: &[Matrix4<f64>; 3]) -> [Point3<f64>; 4] {
    let at = |t: &Matrix4<f64>| Point3::new(t[(0, 3)], t[(1, 3)], t[(2, 3)]);
    [
        Point3::origin(),
        at(&frames[0]),
        at(&frames[1]),
        at(&frames[2]),
    ]
}

/// Where the URDF puts a leg's masses, leg frame (mm), from the joint
/// origins: the middles of the coxa, femur and tibia segments, and the foot.
fn link_points_leg(o: &[Point3<f64>; 4]) -> [Point3<f64>; 4] {
    let mid = |a: Point3<f64>, b: Point3<f64>| Point3::from((a.coords + b.coords) / 2.0);
    [mid(o[0], o[1]), mid(o[1], o[2]), mid(o[2], o[3]), o[3]]
}

/// The static load of a frame whose feet are at `feet_body_mm` with joint
/// angles `joints_rad` and feet `stance` down: the weight balanced about
/// the centre of mass of the pose ([`centre_of_mass_body_mm`]).
pub fn frame_load(
    robot: &Robot,
    feet_body_mm: &[Point3<f64>; 4],
    stance: &[bool; 4],
    joints_rad: &[JointAngles; 4],
) -> Result<FrameLoad, StaticsError> {
    let mass = robot.body.mass_kg;
    let com = centre_of_mass_body_mm(robot, joints_rad);
    let forces = foot_forces_n(
        feet_body_mm,
        stance,
        &Point2::new(com.x, com.y),
        mass * GRAVITY_M_S2,
    )?;
    let link = LINK_MASS_FRACTION * mass;
    let foot = FOOT_MASS_FRACTION * mass;
    let mut torques = [[0.0; 3]; 4];
    for id in LegId::ALL {
        let i = id.index();
        torques[i] = joint_torques_nm(robot.leg(id), &joints_rad[i], forces[i], link, foot);
    }
    Ok(FrameLoad {
        foot_forces_n: forces,
        torques_nm: torques,
    })
}

#[cfg(test)]
mod tests {
    use approx::assert_relative_eq;
    use proptest::prelude::*;

    use super::*;
    use crate::kinematics::{foot_leg, jacobian_leg};

    use crate::test_support::shipped_robot as shipped;

    fn p(x: f64, y: f64) -> Point3<f64> {
        Point3::new(x, y, -100.0)
    }

    #[test]
    fn symmetric_stances_share_the_weight_equally() {
        let rect = [
            p(100.0, -80.0),
            p(100.0, 80.0),
            p(-100.0, 80.0),
            p(-100.0, -80.0),
        ];
        let f = foot_forces_n(&rect, &[true; 4], &Point2::origin(), 20.0).expect("stands");
        for v in f {
            assert_relative_eq!(v, 5.0, epsilon = 1e-12);
        }
        // Three feet with the CoM at their centroid: a third each.
        let tri = [p(90.0, 0.0), p(-30.0, 60.0), p(-60.0, -60.0), p(0.0, 0.0)];
        let c = Point2::new(0.0, 0.0);
        let f = foot_forces_n(&tri, &[true, true, true, false], &c, 30.0).expect("stands");
        assert_relative_eq!(f[0], 10.0, epsilon = 1e-12);
        assert_relative_eq!(f[1], 10.0, epsilon = 1e-12);
        assert_relative_eq!(f[2], 10.0, epsilon = 1e-12);
        assert_eq!(f[3], 0.0);
        // The CoM outside the triangle: the far foot would have to pull.
        assert!(matches!(
            foot_forces_n(
                &tri,
                &[true, true, true, false],
                &Point2::new(-80.0, 0.0),
                30.0
            ),
            Err(StaticsError::Tips { foot: 1, .. })
        ));
        // The CoM over a foot: that foot carries everything.
        let f = foot_forces_n(
            &tri,
            &[true, true, true, false],
            &Point2::new(90.0, 0.0),
            30.0,
        )
        .expect("stands");
        assert_relative_eq!(f[0], 30.0, epsilon = 1e-9);
        assert_relative_eq!(f[1], 0.0, epsilon = 1e-9);
    }

    #[test]
    fn feet_far_from_the_centre_of_mass_share_by_their_lever_arms() {
        // Feet 1.5 m and more from the CoM (the lever arms are scaled to
        // metres, and must not wrap): the force on each of three feet is
        // the weight times the CoM's barycentric coordinate for it.
        let tri = [p(0.0, 0.0), p(3000.0, 0.0), p(0.0, 2000.0), p(0.0, 0.0)];
        let c = Point2::new(1500.0, 500.0);
        let f = foot_forces_n(&tri, &[true, true, true, false], &c, 40.0).expect("stands");
        // λ2 = x / 3000 = 0.5, λ3 = y / 2000 = 0.25, λ1 = 0.25.
        assert_relative_eq!(f[0], 10.0, epsilon = 1e-9);
        assert_relative_eq!(f[1], 20.0, epsilon = 1e-9);
        assert_relative_eq!(f[2], 10.0, epsilon = 1e-9);
        // Four feet of a 3 m by 2 m rectangle, the CoM in the middle.
        let rect = [
            p(1500.0, -1000.0),
            p(1500.0, 1000.0),
            p(-1500.0, 1000.0),
            p(-1500.0, -1000.0),
        ];
        let f = foot_forces_n(&rect, &[true; 4], &Point2::new(750.0, 0.0), 40.0).expect("stands");
        // Minimum norm: 10 ± 5 N (x = 750 is a quarter of the length).
        assert_relative_eq!(f[0], 15.0, epsilon = 1e-9);
        assert_relative_eq!(f[1], 15.0, epsilon = 1e-9);
        assert_relative_eq!(f[2], 5.0, epsilon = 1e-9);
        assert_relative_eq!(f[3], 5.0, epsilon = 1e-9);
    }

    #[test]
    fn moving_the_bodys_mass_moves_the_centre_of_mass_by_the_bodys_share() {
        // The body carries what the links and feet do not: 1 − 4·(3·3 % +
        // 0.5 %) = 62 % of the mass. Moving the file's com_mm by 100 mm
        // moves the pose's centre of mass by 62 mm.
        let share = 1.0 - 4.0 * (3.0 * LINK_MASS_FRACTION + FOOT_MASS_FRACTION);
        assert_relative_eq!(share, 0.62, epsilon = 1e-12);
        let mut robot = shipped();
        let q = [[0.2, 0.3, -0.8]; 4];
        let before = centre_of_mass_body_mm(&robot, &q);
        robot.body.com_body_mm.x += 100.0;
        robot.body.com_body_mm.y -= 50.0;
        let after = centre_of_mass_body_mm(&robot, &q);
        assert_relative_eq!(after.x - before.x, 100.0 * share, epsilon = 1e-9);
        assert_relative_eq!(after.y - before.y, -50.0 * share, epsilon = 1e-9);
        assert_relative_eq!(after.z, before.z, epsilon = 1e-9);
    }

    #[test]
    fn a_pull_of_rounding_size_is_not_a_tip() {
        // The CoM just outside the triangle's edge opposite foot 1, so that
        // foot 1's barycentric coordinate is −5·10⁻¹⁰: a force of −5·10⁻⁹ N
        // on a 10 N robot, inside the 10⁻⁹-of-the-weight rounding allowance
        // (−10⁻⁸ N); ten times further out it is a tip.
        let tri = [p(0.0, 0.0), p(1000.0, 0.0), p(0.0, 1000.0), p(0.0, 0.0)];
        let stance = [true, true, true, false];
        let at = |lambda1: f64| Point2::new(500.0 * (1.0 - lambda1), 500.0 * (1.0 - lambda1));
        let f = foot_forces_n(&tri, &stance, &at(-5e-10), 10.0).expect("rounding, not a pull");
        assert!(f[0] < 0.0 && f[0] > -1e-8, "{}", f[0]);
        assert!(matches!(
            foot_forces_n(&tri, &stance, &at(-5e-9), 10.0),
            Err(StaticsError::Tips { foot: 1, .. })
        ));
    }

    #[test]
    fn too_few_or_collinear_feet_cannot_stand() {
        let feet = [p(100.0, 0.0), p(0.0, 0.0), p(-100.0, 0.0), p(0.0, 90.0)];
        assert_eq!(
            foot_forces_n(&feet, &[true, true, false, false], &Point2::origin(), 1.0),
            Err(StaticsError::TooFewFeet { stance: 2 })
        );
        assert_eq!(
            foot_forces_n(&feet, &[true, true, true, false], &Point2::origin(), 1.0),
            Err(StaticsError::Collinear)
        );
    }

    proptest! {
        /// The forces balance the weight and both moments about the CoM,
        /// with three feet and with four.
        #[test]
        fn foot_forces_balance_weight_and_moments(
            xy in proptest::array::uniform4((-150.0f64..150.0, -150.0f64..150.0)),
            c in (-20.0f64..20.0, -20.0f64..20.0),
            lifted in 0usize..5,
            w in 1.0f64..50.0,
        ) {
            let feet = xy.map(|(x, y)| p(x, y));
            let stance: [bool; 4] = std::array::from_fn(|i| i != lifted);
            let com = Point2::new(c.0, c.1);
            // Skip near-degenerate supports (ill-conditioned, not wrong).
            let down: Vec<Point2<f64>> = (0..4).filter(|&i| stance[i]).map(|i| feet[i].xy()).collect();
            let area = |a: Point2<f64>, b: Point2<f64>, c: Point2<f64>| ((b - a).perp(&(c - a)) / 2.0).abs();
            prop_assume!(area(down[0], down[1], down[2]) > 500.0);
            let f = match foot_forces_n(&feet, &stance, &com, w) {
                Ok(f) => f,
                // A pull is refused, and only when one is needed.
                Err(StaticsError::Tips { force_n, .. }) => {
                    prop_assert!(force_n < 0.0);
                    return Ok(());
                }
                Err(e) => return Err(TestCaseError::fail(format!("{e}"))),
            };
            prop_assert!(f.iter().all(|&v| v >= -1e-9 * w));
            let total: f64 = f.iter().sum();
            let mx: f64 = (0..4).map(|i| f[i] * (feet[i].x - com.x)).sum();
            let my: f64 = (0..4).map(|i| f[i] * (feet[i].y - com.y)).sum();
            prop_assert!((total - w).abs() < 1e-9 * w);
            prop_assert!(mx.abs() < 1e-7 * w && my.abs() < 1e-7 * w, "{mx} {my}");
            for i in 0..4 {
                if !stance[i] {
                    prop_assert_eq!(f[i], 0.0);
                }
            }
        }

        /// Virtual work: the torques equal −Σ F · ∂p/∂q over the loads, with
        /// ∂p/∂q by central differences of the load points (an oracle
        /// independent of the axis-and-origin formula), and the foot force
        /// part equals −Jᵀ F with the analytic Jacobian.
        #[test]
        fn joint_torques_do_the_virtual_work(
            leg_i in 0usize..4,
            fr in proptest::array::uniform3(0.05f64..0.95),
            force in 0.0f64..20.0,
        ) {
            let robot = shipped();
            let id = LegId::ALL[leg_i];
            let leg = robot.leg(id);
            let q: JointAngles = std::array::from_fn(|j| {
                let l = leg.limits[j];
                l.min_rad + fr[j] * (l.max_rad - l.min_rad)
            });
            let (m_link, m_foot) = (0.066, 0.011);
            let tau = joint_torques_nm(leg, &q, force, m_link, m_foot);
            let points = |q: &JointAngles| -> [Point3<f64>; 4] {
                let t = joint_frames_leg(leg, q);
                let o = |i: usize| if i == 0 { Point3::origin() } else {
                    Point3::new(t[i - 1][(0, 3)], t[i - 1][(1, 3)], t[i - 1][(2, 3)])
                };
                let mid = |a: Point3<f64>, b: Point3<f64>| Point3::from((a.coords + b.coords) / 2.0);
                [mid(o(0), o(1)), mid(o(1), o(2)), mid(o(2), o(3)), o(3)]
            };
            let down = leg.body_from_leg().inverse_transform_vector(&-Vector3::z());
            let g = GRAVITY_M_S2;
            let forces = [down * m_link * g, down * m_link * g, down * m_link * g, down * m_foot * g - down * force];
            let h = 1e-6;
            for j in 0..3 {
                let (mut qp, mut qm) = (q, q);
                qp[j] += h;
                qm[j] -= h;
                let (pp, pm) = (points(&qp), points(&qm));
                let work: f64 = (0..4).map(|k| forces[k].dot(&((pp[k] - pm[k]) / (2.0 * h)))).sum();
                prop_assert!((tau[j] + work / 1000.0).abs() < 1e-6, "joint {j}: {} vs {}", tau[j], -work / 1000.0);
            }
            // The ground force alone through the Jacobian's transpose.
            let only_ground = joint_torques_nm(leg, &q, force, 0.0, 0.0);
            let jt = jacobian_leg(leg, &q).transpose() * (-down * force);
            for j in 0..3 {
                prop_assert!((only_ground[j] + jt[j] / 1000.0).abs() < 1e-9);
            }
            prop_assert!((points(&q)[3] - foot_leg(leg, &q)).norm() < 1e-9);
        }
    }

    /// Every frame of the shipped forward gait: the feet carry the robot's
    /// weight, and the worst servo load is a plausible share of the stall
    /// torque (pinned in docs/gaits.md; here only bounded).
    #[test]
    fn the_shipped_forward_gait_is_carried_by_its_feet() {
        let robot = shipped();
        let table = crate::test_support::planned(&robot, "forward");
        let weight = robot.body.mass_kg * GRAVITY_M_S2;
        for f in &table.frames {
            let q = f.joints_rad.map(|q| q.expect("reachable"));
            let load = frame_load(&robot, &f.feet_body_mm, &f.stance, &q).expect("stands");
            let total: f64 = load.foot_forces_n.iter().sum();
            assert_relative_eq!(total, weight, epsilon = 1e-9);
            assert!(
                load.foot_forces_n.iter().all(|&v| v >= -1e-9),
                "frame {}",
                f.index
            );
            let share = LegId::ALL
                .iter()
                .flat_map(|&id| {
                    let leg = robot.leg(id);
                    (0..3).map(move |j| {
                        load.torques_nm[id.index()][j].abs() / leg.dynamics[j].stall_torque_nm
                    })
                })
                .fold(0.0, f64::max);
            assert!(share > 0.05 && share < 2.0, "frame {}: {share}", f.index);
        }
    }
}
