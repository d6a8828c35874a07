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

/// Foot position (mm) in the leg frame for joint angles `q_rad`: the
/// product of [`foot_leg`] written out for the paper's leg family (α =
/// ±90°, 0, 0 and d2 = d3 = 0, which the robot loader enforces), three
/// `sin_cos` instead of six and two 4×4 products. With θi = qi + θ_offset,i
/// the femur and tibia put the foot at
/// `(X, Y) = (a2 cos θ2 + a3 cos(θ2 + θ3), a2 sin θ2 + a3 sin(θ2 + θ3))` in
/// the coxa's frame, which `Rz(θ1) · Tz(d1) · Tx(a1) · Rx(α1)` carries into
/// the leg frame. This is the FK that checks every IK answer.
pub fn foot_leg_planar(leg: &Leg, q_rad: &JointAngles) -> Point3<f64> {
    let [j1, j2, j3] = &leg.dh;
    let th1 = q_rad[0] + j1.theta_offset_rad;
    let th2 = q_rad[1] + j2.theta_offset_rad;
    let th23 = th2 + q_rad[2] + j3.theta_offset_rad;
    let (s1, c1) = th1.sin_cos();
    let (s2, c2) = th2.sin_cos();
    let (s23, c23) = th23.sin_cos();
    let (sa, ca) = twist_sin_cos(j1.alpha_rad);
    let x = j1.a_mm + j2.a_mm * c2 + j3.a_mm * c23;
    let y = j2.a_mm * s2 + j3.a_mm * s23;
    Point3::new(c1 * x - s1 * ca * y, s1 * x + c1 * ca * y, j1.d_mm + sa * y)
}

/// `cos(π/2)` as `f64::sin_cos` gives it (a test checks the bits).
const COS_FRAC_PI_2: f64 = 6.123_233_995_736_766e-17;

/// `alpha_rad.sin_cos()`, without the call for the ±90° coxa twist that
/// the robot loader snaps every leg to (same bits; batches run it once per
/// row).
#[inline]
fn twist_sin_cos(alpha_rad: f64) -> (f64, f64) {
    if alpha_rad == std::f64::consts::FRAC_PI_2 {
        (1.0, COS_FRAC_PI_2)
    } else if alpha_rad == -std::f64::consts::FRAC_PI_2 {
        (-1.0, COS_FRAC_PI_2)
    } else {
        alpha_rad.sin_cos()
    }
}

/// Foot position (mm) in the body frame for joint angles `q_rad`.
pub fn foot_body(robot: &Robot, leg: LegId, q_rad: &JointAngles) -> Point3<f64> {
    let leg = robot.leg(leg);
    leg.body_from_leg_point(&foot_leg(leg, q_rad))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The shortcut gives exactly what the call gives, for the twist the
    /// loader produces and for any other.
    #[test]
    fn twist_sin_cos_has_the_bits_of_sin_cos() {
        let loaded = crate::units::deg_to_rad(90.0);
        for alpha in [loaded, -loaded, 0.0, 0.3, -2.0, std::f64::consts::PI] {
            let (s, c) = twist_sin_cos(alpha);
            let (s0, c0) = alpha.sin_cos();
            assert_eq!(
                (s.to_bits(), c.to_bits()),
                (s0.to_bits(), c0.to_bits()),
                "{alpha}"
            );
        }
        assert_eq!(loaded, std::f64::consts::FRAC_PI_2);
    }
}
