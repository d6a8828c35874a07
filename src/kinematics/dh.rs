//! The Denavit–Hartenberg homogeneous transform, eq. (1) of the paper.

use nalgebra::Matrix4;

use crate::robot::DhJoint;
use crate::units::Radians;

/// `^{i-1}T_i` of eq. (1): `Rz(θ) · Tz(d) · Tx(a) · Rx(α)` for DH angle
/// `theta_rad` (the joint angle q plus the joint's θ offset).
pub fn dh_transform(theta_rad: Radians, joint: &DhJoint) -> Matrix4<f64> {
    let (st, ct) = theta_rad.sin_cos();
    let (sa, ca) = joint.alpha_rad.sin_cos();
    let a = joint.a_mm;
    let d = joint.d_mm;
    #[rustfmt::skip]
    let m = Matrix4::new(
        ct, -st * ca,  st * sa, a * ct,
        st,  ct * ca, -ct * sa, a * st,
        0.0,      sa,       ca,      d,
        0.0,     0.0,      0.0,    1.0,
    );
    m
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use nalgebra::{Rotation3, Translation3, Vector3};

    #[test]
    fn equals_rz_tz_tx_rx_product() {
        let joint = DhJoint {
            a_mm: 42.0,
            alpha_rad: 0.7,
            d_mm: -3.5,
            theta_offset_rad: 0.0,
        };
        let theta = -1.1;
        let expected = Rotation3::from_axis_angle(&Vector3::z_axis(), theta).to_homogeneous()
            * Translation3::new(0.0, 0.0, joint.d_mm).to_homogeneous()
            * Translation3::new(joint.a_mm, 0.0, 0.0).to_homogeneous()
            * Rotation3::from_axis_angle(&Vector3::x_axis(), joint.alpha_rad).to_homogeneous();
        assert_relative_eq!(dh_transform(theta, &joint), expected, epsilon = 1e-12);
    }
}
