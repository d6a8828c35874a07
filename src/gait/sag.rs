//! Servo sag: where a loaded servo really holds its joint, and what that
//! does to the body and to the swing foot's clearance (docs/gaits.md#sag).
//!
//! **The servo model** is the one `spider-run physics` simulates
//! (`physics::servo`): a servo commanded to `q_cmd` holds its joint at `q`
//! with the spring torque `k · (q_cmd − q)`, `k` the robot file's
//! `stiffness_nm_per_deg`.
//!
//! **The stance feet are pinned**: they neither slip nor lift (friction
//! holds them, as in the simulation), so the legs standing on the floor
//! form a statically indeterminate frame, and the feet carry horizontal
//! forces as well as vertical ones. The robot settles where its potential
//! energy (the servo springs and gravity on every mass of the URDF's mass
//! model, [`super::statics`]) is least. Linearised about the pose `q`, a
//! small body motion `u` (translation `t`, rotation `ω`, body frame) moves
//! each pinned foot by `δp = −t − ω × p` in the body frame, which its leg
//! takes up by `δq = (R J)⁻¹ δp` (`J` the leg's Jacobian, `R` its mount
//! rotation). The energy
//! `½ Σ δqᵀ K δq + W (t_z + (ω × c)_z) + Σ τ_linksᵀ δq` (`W` the weight,
//! `c` the pose's centre of mass, `τ_links` the torques holding each leg's
//! own links) is least at `H u = −g`, a 6 × 6 system (`H = Σ Aᵀ K A`). A
//! swinging leg holds only its own links: `δq = −τ_links / k`.
//!
//! The deflection `δ(q)` is that of a robot loaded in pose `q`; the pose a
//! command settles to is the fixed point `q = q_cmd + δ(q)`, found by
//! iteration from `q_cmd` (the deflection is a few degrees, so it
//! converges in a handful of steps).
//!
//! **The floor** stays where the stance feet stand: in the body frame it is
//! the plane through the settled stance feet (exact on three feet, least
//! squares on four). The body drops and tilts by as much as that plane
//! differs from the planned one (z = stance height). Gravity is taken along
//! the body's −z throughout: the tilt is a few degrees, and its effect on
//! the loads (the cosine of the tilt) is below a percent.
//!
//! The vertical foot forces of [`super::statics`] (the servo load check)
//! are not those of this model: pinned feet brace each other sideways,
//! which takes load off the femurs (as `spider-run physics` measures too;
//! docs/gaits.md#sag).
//!
//! **Swing clearance** is the settled swing foot's height above that floor,
//! along the floor's normal. The check takes its lowest value over each
//! swing's carry frames (the frames `spider-run physics` watches for a
//! dragging foot), against the gait's `min_swing_clearance_mm`.
//!
//! **Compensation** (`sag_compensation: true` in the gait file) commands
//! `q_cmd = q + τ(q) / k` at the planned pose `q`, so that the settled pose
//! is the planned one: the table's angles are then the commanded ones, and
//! FK of its settled pose, not of its angles, gives the planned feet.

use nalgebra::{Matrix3, Matrix3x6, Matrix6, Point3, Vector3, Vector6};

use super::statics::{StaticsError, centre_of_mass_body_mm, joint_torques_nm};
use crate::kinematics::{JointAngles, foot_leg, jacobian_leg};
use crate::robot::urdf::{FOOT_MASS_FRACTION, LINK_MASS_FRACTION};
use crate::robot::{LegId, Robot};

/// Iterations of the settled-pose fixed point before it is called diverged.
pub const MAX_ITERATIONS: usize = 100;

/// The fixed point has converged when no joint moves more than this (rad).
pub const CONVERGED_RAD: f64 = 1e-12;

/// Why the settled pose of a frame cannot be predicted.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum SagError {
    /// The frame does not stand (see [`StaticsError`]).
    #[error(transparent)]
    Statics(#[from] StaticsError),
    /// A stance leg is at a singular pose: it cannot take up a foot motion.
    #[error("Leg{leg}'s stance pose is singular")]
    Singular {
        /// Leg number 1..=4.
        leg: u8,
    },
    /// The servos are too soft for the load: the deflection does not settle.
    #[error(
        "the servos do not settle under the load (no fixed point after {MAX_ITERATIONS} steps)"
    )]
    Diverges,
}

/// `[v]×`: the matrix of `w ↦ v × w`.
fn cross_matrix(v: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}

/// The deflection (rad, settled minus commanded angle) of every joint of a
/// robot loaded in pose `pose_rad` with feet `stance` down (module docs).
pub fn deflection_rad(
    robot: &Robot,
    stance: &[bool; 4],
    pose_rad: &[JointAngles; 4],
) -> Result<[JointAngles; 4], SagError> {
    let stance_count = stance.iter().filter(|s| **s).count();
    if stance_count < 3 {
        return Err(StaticsError::TooFewFeet {
            stance: stance_count,
        }
        .into());
    }
    let mass = robot.body.mass_kg;
    let link = LINK_MASS_FRACTION * mass;
    let foot = FOOT_MASS_FRACTION * mass;
    let weight_n = mass * super::statics::GRAVITY_M_S2;
    let com_m = centre_of_mass_body_mm(robot, pose_rad).coords / 1000.0;
    // Per stance leg, A: body motion (t in m, ω in rad) → δq (rad).
    let mut maps: [Option<Matrix3x6<f64>>; 4] = [None; 4];
    let mut h = Matrix6::zeros();
    // ∂E/∂u at u = 0: gravity on the whole robot, and each stance leg's
    // own link torques through A.
    let mut g = Vector6::new(
        0.0,
        0.0,
        weight_n,
        weight_n * com_m.y,
        -weight_n * com_m.x,
        0.0,
    );
    let mut links_nm = [[0.0; 3]; 4];
    for id in LegId::ALL {
        let i = id.index();
        let leg = robot.leg(id);
        links_nm[i] = joint_torques_nm(leg, &pose_rad[i], 0.0, link, foot);
        if !stance[i] {
            continue;
        }
        let p_m = leg.body_from_leg_point(&foot_leg(leg, &pose_rad[i])).coords / 1000.0;
        let r = leg
            .body_from_leg()
            .rotation
            .to_rotation_matrix()
            .into_inner();
        // mm/rad → m/rad.
        let b = r * jacobian_leg(leg, &pose_rad[i]) / 1000.0;
        let b_inv = b
            .try_inverse()
            .ok_or(SagError::Singular { leg: id.number() })?;
        let mut c = Matrix3x6::zeros();
        c.fixed_view_mut::<3, 3>(0, 0)
            .copy_from(&(-Matrix3::identity()));
        c.fixed_view_mut::<3, 3>(0, 3)
            .copy_from(&cross_matrix(&p_m));
        let a = b_inv * c;
        let k = Matrix3::from_diagonal(&Vector3::from_fn(|j, _| {
            leg.dynamics[j].stiffness_nm_per_deg.to_degrees()
        }));
        h += a.transpose() * k * a;
        g += a.transpose() * Vector3::from(links_nm[i]);
        maps[i] = Some(a);
    }
    let u = h
        .lu()
        .solve(&(-g))
        .ok_or(SagError::Statics(StaticsError::Collinear))?;
    let mut d = [[0.0; 3]; 4];
    for id in LegId::ALL {
        let i = id.index();
        d[i] = match maps[i] {
            Some(a) => (a * u).into(),
            None => {
                let leg = robot.leg(id);
                [0, 1, 2]
                    .map(|j| -links_nm[i][j] / leg.dynamics[j].stiffness_nm_per_deg.to_degrees())
            }
        };
    }
    Ok(d)
}

/// Feet (body frame, mm) of a pose.
pub fn feet_body_mm(robot: &Robot, joints_rad: &[JointAngles; 4]) -> [Point3<f64>; 4] {
    LegId::ALL.map(|id| {
        let leg = robot.leg(id);
        leg.body_from_leg_point(&foot_leg(leg, &joints_rad[id.index()]))
    })
}

/// The pose the servos settle to when commanded `command_rad` with feet
/// `stance` down: the fixed point `q = q_cmd + δ(q)`.
pub fn settled_rad(
    robot: &Robot,
    stance: &[bool; 4],
    command_rad: &[JointAngles; 4],
) -> Result<[JointAngles; 4], SagError> {
    let mut q = *command_rad;
    for _ in 0..MAX_ITERATIONS {
        let d = deflection_rad(robot, stance, &q)?;
        let mut next = *command_rad;
        let mut moved = 0.0f64;
        for i in 0..4 {
            for j in 0..3 {
                next[i][j] += d[i][j];
                moved = moved.max((next[i][j] - q[i][j]).abs());
            }
        }
        if !moved.is_finite() {
            return Err(SagError::Diverges);
        }
        q = next;
        if moved <= CONVERGED_RAD {
            return Ok(q);
        }
    }
    Err(SagError::Diverges)
}

/// How far a swinging foot at `height_mm` above the floor has given up its
/// share of the load, for compensation: 0 on the floor, 1 from the lift
/// height up (linear between).
pub fn swing_share(height_mm: f64, lift_height_mm: f64) -> f64 {
    if lift_height_mm > 0.0 {
        (height_mm / lift_height_mm).clamp(0.0, 1.0)
    } else {
        1.0
    }
}

/// The command that settles at `planned_rad` (module docs): `q − δ(q)`,
/// with `δ` the deflection with every foot down blended into the one with
/// `swing`'s foot in the air by its [`swing_share`]: a foot that leaves
/// the floor (lift) or comes down on it (place) gives up or takes on its
/// load gradually, so the command moves smoothly at both ends of a swing,
/// and a carrying foot (share 1) settles exactly where planned.
pub fn compensated_rad(
    robot: &Robot,
    swing: Option<(LegId, f64)>,
    planned_rad: &[JointAngles; 4],
) -> Result<[JointAngles; 4], SagError> {
    let all = [true; 4];
    let (d, weight) = match swing {
        Some((leg, share)) if share > 0.0 => {
            let mut stance = all;
            stance[leg.index()] = false;
            let up = deflection_rad(robot, &stance, planned_rad)?;
            if share < 1.0 {
                (
                    Some(deflection_rad(robot, &all, planned_rad)?),
                    Some((up, share)),
                )
            } else {
                (None, Some((up, 1.0)))
            }
        }
        _ => (Some(deflection_rad(robot, &all, planned_rad)?), None),
    };
    let mut q = *planned_rad;
    for i in 0..4 {
        for j in 0..3 {
            let down = d.map_or(0.0, |d| d[i][j]);
            let delta = match weight {
                Some((up, share)) => (1.0 - share) * down + share * up[i][j],
                None => down,
            };
            q[i][j] -= delta;
        }
    }
    Ok(q)
}

/// A plane in the body frame: the points `p` with `normal · p = offset`,
/// `normal` a unit vector with a positive z.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Floor {
    /// Unit normal, upwards (+z component).
    pub normal: Vector3<f64>,
    /// `normal · p` of the plane's points (mm).
    pub offset_mm: f64,
}

impl Floor {
    /// Height of `p` above the floor, along its normal (mm).
    pub fn height_mm(&self, p: &Point3<f64>) -> f64 {
        self.normal.dot(&p.coords) - self.offset_mm
    }

    /// The body's tilt from the floor (°).
    pub fn tilt_deg(&self) -> f64 {
        self.normal.z.clamp(-1.0, 1.0).acos().to_degrees()
    }

    /// Height of the body origin above the floor (mm).
    pub fn body_height_mm(&self) -> f64 {
        -self.offset_mm
    }
}

/// The least-squares plane `z = a + b x + c y` through the stance feet
/// (exact on three), or `None` with fewer than three or collinear feet.
pub fn floor_through(feet_body_mm: &[Point3<f64>; 4], stance: &[bool; 4]) -> Option<Floor> {
    let mut ata = Matrix3::zeros();
    let mut atz = Vector3::zeros();
    let mut count = 0;
    for (p, _) in feet_body_mm.iter().zip(stance).filter(|(_, s)| **s) {
        let row = Vector3::new(1.0, p.x, p.y);
        ata += row * row.transpose();
        atz += row * p.z;
        count += 1;
    }
    if count < 3 {
        return None;
    }
    let [a, b, c] = ata.lu().solve(&atz)?.into();
    // z − b x − c y = a, normalised.
    let n = Vector3::new(-b, -c, 1.0);
    let len = n.norm();
    if !len.is_finite() {
        return None;
    }
    Some(Floor {
        normal: n / len,
        offset_mm: a / len,
    })
}

/// What sag does to one frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrameSag {
    /// The settled pose (rad).
    pub settled_rad: [JointAngles; 4],
    /// Settled minus commanded angle, per joint (rad).
    pub deflection_rad: [JointAngles; 4],
    /// The floor under the settled stance feet, body frame.
    pub floor: Floor,
    /// The settled feet, body frame (mm).
    pub feet_body_mm: [Point3<f64>; 4],
}

impl FrameSag {
    /// Height (mm) of `leg`'s settled foot above the floor.
    pub fn clearance_mm(&self, leg: LegId) -> f64 {
        self.floor.height_mm(&self.feet_body_mm[leg.index()])
    }
}

/// The settled pose, floor and feet of a frame commanded `command_rad`.
pub fn frame_sag(
    robot: &Robot,
    stance: &[bool; 4],
    command_rad: &[JointAngles; 4],
) -> Result<FrameSag, SagError> {
    let settled = settled_rad(robot, stance, command_rad)?;
    let feet = feet_body_mm(robot, &settled);
    let floor = floor_through(&feet, stance).ok_or(StaticsError::Collinear)?;
    let mut d = [[0.0; 3]; 4];
    for i in 0..4 {
        for j in 0..3 {
            d[i][j] = settled[i][j] - command_rad[i][j];
        }
    }
    Ok(FrameSag {
        settled_rad: settled,
        deflection_rad: d,
        floor,
        feet_body_mm: feet,
    })
}

#[cfg(test)]
mod tests {
    use approx::assert_relative_eq;

    use super::*;
    use crate::kinematics::{IkSolution, solve_leg};
    use crate::robot::urdf::{FOOT_MASS_FRACTION, LINK_MASS_FRACTION};

    #[test]
    fn a_swing_share_is_a_clamped_fraction_of_the_lift_and_whole_without_a_lift() {
        assert_eq!(swing_share(0.0, 30.0), 0.0);
        assert_eq!(swing_share(15.0, 30.0), 0.5);
        assert_eq!(swing_share(45.0, 30.0), 1.0);
        assert_eq!(swing_share(-1.0, 30.0), 0.0);
        // No lift: the foot is whole in the air at once, on the floor too
        // (not 0/0).
        assert_eq!(swing_share(0.0, 0.0), 1.0);
        assert_eq!(swing_share(5.0, 0.0), 1.0);
    }

    #[test]
    fn a_foot_with_no_share_in_the_air_is_compensated_as_standing() {
        let robot = shipped();
        let q = pose(&robot, &standing(&robot, -110.0));
        let standing_q = compensated_rad(&robot, None, &q).expect("stands");
        for leg in LegId::ALL {
            let at_lift = compensated_rad(&robot, Some((leg, 0.0)), &q).expect("stands");
            assert_eq!(at_lift, standing_q, "{leg}");
        }
    }

    use crate::test_support::shipped_robot as shipped;

    fn pose(robot: &Robot, feet: &[Point3<f64>; 4]) -> [JointAngles; 4] {
        LegId::ALL.map(|id| {
            let leg = robot.leg(id);
            let target = leg.leg_from_body_point(&feet[id.index()]);
            let IkSolution { q_rad, .. } =
                solve_leg(leg, &target, robot.default_knee).unwrap_or_else(|e| panic!("{e}"));
            q_rad
        })
    }

    fn standing(robot: &Robot, z: f64) -> [Point3<f64>; 4] {
        LegId::ALL.map(|id| robot.leg(id).neutral_foot_body(z))
    }

    /// The foot forces the servo springs and link weights put on the floor
    /// at the settled pose balance the weight and its moment exactly: the
    /// linear model's equations are those of equilibrium there.
    fn assert_balanced(robot: &Robot, stance: &[bool; 4], settled: &[JointAngles; 4]) {
        let d = deflection_rad(robot, stance, settled).expect("stands");
        let mass = robot.body.mass_kg;
        let weight = mass * super::super::statics::GRAVITY_M_S2;
        let (link, foot) = (LINK_MASS_FRACTION * mass, FOOT_MASS_FRACTION * mass);
        let c = centre_of_mass_body_mm(robot, settled).coords / 1000.0;
        let mut force = Vector3::zeros();
        let mut moment = Vector3::zeros();
        for id in LegId::ALL {
            let i = id.index();
            let leg = robot.leg(id);
            let k = |j: usize| leg.dynamics[j].stiffness_nm_per_deg.to_degrees();
            let links = joint_torques_nm(leg, &settled[i], 0.0, link, foot);
            let servo = [0, 1, 2].map(|j| -k(j) * d[i][j]);
            if !stance[i] {
                for j in 0..3 {
                    assert_relative_eq!(servo[j], links[j], epsilon = 1e-12);
                }
                continue;
            }
            let r = leg
                .body_from_leg()
                .rotation
                .to_rotation_matrix()
                .into_inner();
            let b = r * jacobian_leg(leg, &settled[i]) / 1000.0;
            let f = b.transpose().try_inverse().expect("regular")
                * (Vector3::from(links) - Vector3::from(servo));
            let p = leg.body_from_leg_point(&foot_leg(leg, &settled[i])).coords / 1000.0;
            force += f;
            moment += p.cross(&f);
        }
        assert_relative_eq!(force, Vector3::new(0.0, 0.0, weight), epsilon = 1e-9);
        assert_relative_eq!(
            moment,
            c.cross(&Vector3::new(0.0, 0.0, weight)),
            epsilon = 1e-9
        );
    }

    #[test]
    fn the_settled_pose_is_in_equilibrium_on_three_and_four_feet() {
        let robot = shipped();
        let q = pose(&robot, &standing(&robot, -110.0));
        let settled = settled_rad(&robot, &[true; 4], &q).expect("settles");
        assert_balanced(&robot, &[true; 4], &settled);
        let (stance, feet) = swinging_leg2(&robot);
        let settled = settled_rad(&robot, &stance, &pose(&robot, &feet)).expect("settles");
        assert_balanced(&robot, &stance, &settled);
    }

    /// The body swayed 30 mm away from Leg2, which is 30 mm in the air.
    fn swinging_leg2(robot: &Robot) -> ([bool; 4], [Point3<f64>; 4]) {
        let mut feet = standing(robot, -110.0);
        let away = Vector3::new(feet[1].x, feet[1].y, 0.0).normalize() * 30.0;
        for p in &mut feet {
            *p += away;
        }
        feet[1].z += 30.0;
        ([true, false, true, true], feet)
    }

    #[test]
    fn weight_lowers_the_body_and_a_level_stance_stays_level() {
        let robot = shipped();
        let feet = standing(&robot, -110.0);
        let q = pose(&robot, &feet);
        let s = frame_sag(&robot, &[true; 4], &q).expect("settles");
        // The body sinks towards the floor: the floor comes up in the body
        // frame by a few millimetres, and the symmetric stance stays level.
        assert!(s.floor.body_height_mm() < 110.0 - 1.0, "{:?}", s.floor);
        assert!(s.floor.body_height_mm() > 110.0 - 40.0, "{:?}", s.floor);
        assert!(s.floor.tilt_deg() < 0.5, "{:?}", s.floor);
    }

    #[test]
    fn compensation_settles_at_the_planned_pose() {
        let robot = shipped();
        let (stance, feet) = swinging_leg2(&robot);
        let planned = pose(&robot, &feet);
        let command =
            compensated_rad(&robot, Some((LegId::ALL[1], 1.0)), &planned).expect("stands");
        let settled = settled_rad(&robot, &stance, &command).expect("settles");
        for i in 0..4 {
            for j in 0..3 {
                assert_relative_eq!(settled[i][j], planned[i][j], epsilon = 1e-10);
            }
        }
        // Uncompensated, the swing foot comes down towards the floor.
        let s = frame_sag(&robot, &stance, &planned).expect("settles");
        let planned_floor = floor_through(&feet, &stance).expect("plane");
        assert_relative_eq!(planned_floor.height_mm(&feet[1]), 30.0, epsilon = 1e-9);
        assert!(
            s.clearance_mm(LegId::ALL[1]) < 30.0 - 1.0,
            "{}",
            s.clearance_mm(LegId::ALL[1])
        );
        let c = frame_sag(&robot, &stance, &command).expect("settles");
        assert_relative_eq!(c.clearance_mm(LegId::ALL[1]), 30.0, epsilon = 1e-6);
    }

    #[test]
    fn compensation_blends_the_load_over_lift_and_place() {
        let robot = shipped();
        let (_, feet) = swinging_leg2(&robot);
        let planned = pose(&robot, &feet);
        let leg2 = LegId::ALL[1];
        let down = compensated_rad(&robot, None, &planned).expect("stands");
        assert_eq!(
            compensated_rad(&robot, Some((leg2, 0.0)), &planned).expect("stands"),
            down
        );
        let up = compensated_rad(&robot, Some((leg2, 1.0)), &planned).expect("stands");
        let half = compensated_rad(&robot, Some((leg2, 0.5)), &planned).expect("stands");
        for i in 0..4 {
            for j in 0..3 {
                assert_relative_eq!(half[i][j], (down[i][j] + up[i][j]) / 2.0, epsilon = 1e-12);
            }
        }
        // All feet down, the command settles at the plan too.
        let settled = settled_rad(&robot, &[true; 4], &down).expect("settles");
        for i in 0..4 {
            for j in 0..3 {
                assert_relative_eq!(settled[i][j], planned[i][j], epsilon = 1e-10);
            }
        }
        assert_eq!(swing_share(-1.0, 40.0), 0.0);
        assert_eq!(swing_share(10.0, 40.0), 0.25);
        assert_eq!(swing_share(41.0, 40.0), 1.0);
    }

    #[test]
    fn the_floor_fits_three_feet_exactly_and_refuses_two() {
        let feet = [
            Point3::new(100.0, -80.0, -100.0),
            Point3::new(100.0, 80.0, -90.0),
            Point3::new(-100.0, 80.0, -100.0),
            Point3::new(0.0, 0.0, 0.0),
        ];
        let f = floor_through(&feet, &[true, true, true, false]).expect("plane");
        for p in &feet[..3] {
            assert_relative_eq!(f.height_mm(p), 0.0, epsilon = 1e-9);
        }
        assert!(f.normal.z > 0.0);
        assert!(floor_through(&feet, &[true, true, false, false]).is_none());
    }

    #[test]
    fn soft_servos_under_a_heavy_body_do_not_settle() {
        let mut robot = shipped();
        robot.body.mass_kg *= 400.0;
        let feet = standing(&robot, -110.0);
        let q = pose(&robot, &feet);
        assert!(settled_rad(&robot, &[true; 4], &q).is_err());
    }
}
