//! Forward kinematics: the chained DH transforms of eq. (2).

use nalgebra::{Matrix4, Point3};

use super::JointAngles;
use super::dh::dh_transform;
use crate::robot::{Leg, LegId, Robot};

/// The frames `^0T_1`, `^0T_2`, `^0T_3` of the leg's joints in the leg frame
/// for joint angles `q_rad` (the last one is the foot frame of eq. (2)).
pub fn joint_frames_leg(leg: &Leg, q_rad: &JointAngles) -> [Matrix4<f64>; 3] {
    let t1 = dh_transform(q_rad[0] + leg.dh[0].theta_offset_rad, &leg.dh[0]);
    let t2 = t1 * dh_transform(q_rad[1] + leg.dh[1].theta_offset_rad, &leg.dh[1]);
    let t3 = t2 * dh_transform(q_rad[2] + leg.dh[2].theta_offset_rad, &leg.dh[2]);
    [t1, t2, t3]
}

/// Foot position (mm) in the leg frame for joint angles `q_rad`:
/// the translation of `^0T_3 = ^0T_1 · ^1T_2 · ^2T_3`, eq. (2).
pub fn foot_leg(leg: &Leg, q_rad: &JointAngles) -> Point3<f64> {
    let t = joint_frames_leg(leg, q_rad)[2];
    Point3::new(t[(0, 3)], t[(1, 3)], t[(2, 3)])
}

/// Foot position (mm) in the body frame for joint angles `q_rad`.
pub fn foot_body(robot: &Robot, leg: LegId, q_rad: &JointAngles) -> Point3<f64> {
    let leg = robot.leg(leg);
    leg.body_from_leg_point(&foot_leg(leg, q_rad))
}
