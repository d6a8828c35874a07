//! The zero-moment point of the cart-table model: where the resultant of
//! gravity and the body's inertial force meets the ground.
//!
//! The robot is one mass at its centre of mass (the body's, as for the
//! static margin: the legs' mass is not counted separately), at height
//! `z` above the ground (world z = 0), accelerating by `a`. The moment of
//! gravity and inertia about a ground point `p` vanishes at
//!
//! ```text
//! p_xy = c_xy − z · a_xy / (g + a_z)
//! ```
//!
//! With `a = 0` the point is the centre of mass's ground projection and its
//! margin is the static margin; a body accelerating towards an edge of the
//! support polygon moves the point away from that edge. The body's
//! acceleration at a frame is the second difference of the planned body
//! positions over the frame and its two neighbours (the planned motion that
//! the frames sample, not the steps of held frames). See docs/gaits.md.

use nalgebra::{Point2, Point3, Vector3};

/// Standard gravity (mm/s²).
pub const GRAVITY_MM_S2: f64 = 9_806.65;

/// The body's acceleration at the middle of three consecutive positions,
/// `period_s` apart (mm/s²).
pub fn body_accel_mm_s2(
    before: &Point3<f64>,
    at: &Point3<f64>,
    after: &Point3<f64>,
    period_s: f64,
) -> Vector3<f64> {
    ((after - at) - (at - before)) / (period_s * period_s)
}

/// The zero-moment point on the ground (world x–y, mm) of a centre of mass
/// at `com_world_mm` accelerating by `accel_mm_s2`.
pub fn zmp_world_mm(com_world_mm: &Point3<f64>, accel_mm_s2: &Vector3<f64>) -> Point2<f64> {
    let scale = com_world_mm.z / (GRAVITY_MM_S2 + accel_mm_s2.z);
    com_world_mm.xy() - accel_mm_s2.xy() * scale
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use proptest::prelude::*;

    #[test]
    fn at_rest_the_point_is_under_the_centre_of_mass() {
        let c = Point3::new(12.0, -7.0, 110.0);
        assert_eq!(zmp_world_mm(&c, &Vector3::zeros()), Point2::new(12.0, -7.0));
    }

    #[test]
    fn accelerating_forward_moves_the_point_back_by_height_over_g() {
        // 1 g forward at 110 mm: the point lies 110 mm behind.
        let c = Point3::new(0.0, 0.0, 110.0);
        let p = zmp_world_mm(&c, &Vector3::new(GRAVITY_MM_S2, 0.0, 0.0));
        assert_relative_eq!(p.x, -110.0, epsilon = 1e-12);
        assert_relative_eq!(p.y, 0.0);
    }

    #[test]
    fn the_second_difference_of_a_parabola_is_its_acceleration() {
        // x(t) = ½·a·t², sampled 20 ms apart.
        let a = 1234.5;
        let x = |t: f64| Point3::new(0.5 * a * t * t, 0.0, 110.0);
        let acc = body_accel_mm_s2(&x(0.08), &x(0.1), &x(0.12), 0.02);
        assert_relative_eq!(acc.x, a, max_relative = 1e-9);
        assert_relative_eq!(acc.z, 0.0);
    }

    proptest! {
        /// The moment of gravity and inertia about the point vanishes.
        #[test]
        fn gravity_and_inertia_have_no_moment_about_the_point(
            cx in -200.0..200.0f64, cy in -200.0..200.0f64, cz in 10.0..500.0f64,
            ax in -20_000.0..20_000.0f64, ay in -20_000.0..20_000.0f64, az in -5_000.0..5_000.0f64,
        ) {
            let c = Point3::new(cx, cy, cz);
            let a = Vector3::new(ax, ay, az);
            let p = zmp_world_mm(&c, &a);
            // Force the ground must supply per unit mass: a + g (upwards).
            let f = a + Vector3::new(0.0, 0.0, GRAVITY_MM_S2);
            let r = c - Point3::new(p.x, p.y, 0.0);
            let m = r.cross(&f);
            prop_assert!(m.x.abs() <= 1e-6 * f.norm() * r.norm().max(1.0));
            prop_assert!(m.y.abs() <= 1e-6 * f.norm() * r.norm().max(1.0));
        }
    }
}
