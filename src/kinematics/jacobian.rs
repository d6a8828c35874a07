//! The analytic leg Jacobian ∂p/∂q of the foot position in the leg frame.

use nalgebra::Matrix3;

use super::JointAngles;
use crate::robot::Leg;

/// The 3×3 Jacobian of the foot position (leg frame, mm) with respect to the
/// joint angles (rad): column j is ∂p/∂q_j in mm/rad.
///
/// For the paper's leg (α = (±90°, 0, 0), d2 = d3 = 0), with θi = qi + offset
/// and ρ = L1 + L2 cos θ2 + L3 cos(θ2 + θ3) the horizontal reach, σ = sin α1:
///
/// ```text
/// p = (ρ cos θ1, ρ sin θ1, d1 + σ (L2 sin θ2 + L3 sin(θ2 + θ3)))
/// ∂p/∂q1 = (−ρ sin θ1, ρ cos θ1, 0)
/// ∂p/∂q2 = (−cos θ1 · h2, −sin θ1 · h2, σ v2),  h2 = L2 sin θ2 + L3 sin θ23, v2 = L2 cos θ2 + L3 cos θ23
/// ∂p/∂q3 = (−cos θ1 · h3, −sin θ1 · h3, σ v3),  h3 = L3 sin θ23,            v3 = L3 cos θ23
/// ```
pub fn jacobian_leg(leg: &Leg, q_rad: &JointAngles) -> Matrix3<f64> {
    let [j1, j2, j3] = &leg.dh;
    let lift = if j1.alpha_rad > 0.0 { 1.0 } else { -1.0 };
    let t1 = q_rad[0] + j1.theta_offset_rad;
    let t2 = q_rad[1] + j2.theta_offset_rad;
    let t23 = t2 + q_rad[2] + j3.theta_offset_rad;
    let (s1, c1) = t1.sin_cos();
    let (s2, c2) = t2.sin_cos();
    let (s23, c23) = t23.sin_cos();
    let (l1, l2, l3) = (j1.a_mm, j2.a_mm, j3.a_mm);
    let rho = l1 + l2 * c2 + l3 * c23;
    let h2 = l2 * s2 + l3 * s23;
    let v2 = l2 * c2 + l3 * c23;
    let h3 = l3 * s23;
    let v3 = l3 * c23;
    #[rustfmt::skip]
    let j = Matrix3::new(
        -rho * s1, -c1 * h2, -c1 * h3,
         rho * c1, -s1 * h2, -s1 * h3,
              0.0, lift * v2, lift * v3,
    );
    j
}
