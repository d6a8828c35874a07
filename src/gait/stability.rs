//! Static stability: the support polygon of the stance feet and the margin of
//! the centre-of-mass projection.
//!
//! All points are horizontal (x, y) positions in one frame (the world frame
//! in gait tables), in millimetres.

use nalgebra::Point2;

use crate::geometry::point_segment_distance;

/// The support polygon: the convex hull of the stance feet, counter-clockwise.
///
/// With fewer than three distinct feet the "polygon" is the point or segment
/// they span.
pub fn support_polygon(feet: &[Point2<f64>]) -> Vec<Point2<f64>> {
    crate::geometry::convex_hull(feet)
}

/// The static stability margin (mm) of `com` over the support polygon of
/// `feet`: the distance from the CoM projection to the nearest polygon edge,
/// positive inside the polygon, negative outside (then minus the distance to
/// the polygon). With fewer than three feet there is no area to stand on and
/// the margin is minus the distance to the point or segment (at best 0).
pub fn stability_margin(feet: &[Point2<f64>], com: &Point2<f64>) -> f64 {
    polygon_margin(&support_polygon(feet), com)
}

/// [`stability_margin`] over a support polygon already built by
/// [`support_polygon`] (for many CoM positions over the same feet).
pub fn polygon_margin(poly: &[Point2<f64>], com: &Point2<f64>) -> f64 {
    match poly.len() {
        0 => f64::NEG_INFINITY,
        1 => -(com - poly[0]).norm(),
        2 => -point_segment_distance(com, &poly[0], &poly[1]),
        n => {
            let mut nearest = f64::INFINITY;
            let mut inside = true;
            for i in 0..n {
                let (a, b) = (&poly[i], &poly[(i + 1) % n]);
                let edge = b - a;
                // Counter-clockwise: inside is to the left of every edge.
                let side = edge.x * (com.y - a.y) - edge.y * (com.x - a.x);
                if side < 0.0 {
                    inside = false;
                }
                nearest = nearest.min(point_segment_distance(com, a, b));
            }
            if inside { nearest } else { -nearest }
        }
    }
}

/// The point of the triangle (or convex polygon) farthest from its edges
/// and that distance: for a triangle, the incentre and the inradius.
pub fn incentre(triangle: &[Point2<f64>; 3]) -> (Point2<f64>, f64) {
    let [a, b, c] = triangle;
    let la = (b - c).norm();
    let lb = (c - a).norm();
    let lc = (a - b).norm();
    let perimeter = la + lb + lc;
    if perimeter == 0.0 {
        return (*a, 0.0);
    }
    let centre = Point2::from((a.coords * la + b.coords * lb + c.coords * lc) / perimeter);
    let s = perimeter / 2.0;
    let area2 = (s * (s - la) * (s - lb) * (s - lc)).max(0.0);
    (centre, area2.sqrt() / s)
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn p(x: f64, y: f64) -> Point2<f64> {
        Point2::new(x, y)
    }

    #[test]
    fn square_stance_with_the_com_at_the_centre() {
        let feet = [
            p(100.0, 100.0),
            p(-100.0, 100.0),
            p(-100.0, -100.0),
            p(100.0, -100.0),
        ];
        assert_relative_eq!(
            stability_margin(&feet, &p(0.0, 0.0)),
            100.0,
            epsilon = 1e-12
        );
        assert_relative_eq!(
            stability_margin(&feet, &p(30.0, -10.0)),
            70.0,
            epsilon = 1e-12
        );
    }

    /// Square 200 × 200 mm, one foot lifted: the support triangle's
    /// hypotenuse passes through the centre, so a CoM at the centre has zero
    /// margin, one 10 mm towards the remaining corner has +10/√2 · … by hand:
    /// the distance from (x, y) to the line x + y = 0 is |x + y| / √2.
    #[test]
    fn square_stance_with_one_foot_lifted() {
        let three = [p(-100.0, 100.0), p(-100.0, -100.0), p(100.0, -100.0)];
        assert_relative_eq!(stability_margin(&three, &p(0.0, 0.0)), 0.0, epsilon = 1e-12);
        let inside = p(-10.0, -10.0);
        assert_relative_eq!(
            stability_margin(&three, &inside),
            20.0 / 2f64.sqrt(),
            epsilon = 1e-12
        );
        let outside = p(10.0, 10.0);
        assert_relative_eq!(
            stability_margin(&three, &outside),
            -20.0 / 2f64.sqrt(),
            epsilon = 1e-12
        );
    }

    #[test]
    fn com_outside_beyond_a_corner_is_minus_the_distance_to_the_corner() {
        let three = [p(0.0, 0.0), p(100.0, 0.0), p(0.0, 100.0)];
        assert_relative_eq!(
            stability_margin(&three, &p(-30.0, -40.0)),
            -50.0,
            epsilon = 1e-12
        );
    }

    #[test]
    fn order_of_feet_does_not_matter() {
        let a = [p(0.0, 0.0), p(100.0, 0.0), p(100.0, 80.0), p(0.0, 80.0)];
        let b = [a[2], a[0], a[3], a[1]];
        let com = p(20.0, 30.0);
        assert_relative_eq!(
            stability_margin(&a, &com),
            stability_margin(&b, &com),
            epsilon = 1e-12
        );
        assert_relative_eq!(stability_margin(&a, &com), 20.0, epsilon = 1e-12);
    }

    #[test]
    fn degenerate_supports_give_non_positive_margins() {
        assert_eq!(stability_margin(&[], &p(0.0, 0.0)), f64::NEG_INFINITY);
        assert_relative_eq!(stability_margin(&[p(3.0, 4.0)], &p(0.0, 0.0)), -5.0);
        let seg = [p(-10.0, 0.0), p(10.0, 0.0)];
        assert_relative_eq!(stability_margin(&seg, &p(0.0, 7.0)), -7.0);
        assert_relative_eq!(stability_margin(&seg, &p(0.0, 0.0)), 0.0);
    }

    #[test]
    fn incentre_of_a_triangle_away_from_the_origin() {
        // The right triangle below moved by (2, 1) and its vertices turned
        // round: every vertex weighs by the length of the side facing it.
        let (c, r) = incentre(&[p(2.0, 4.0), p(2.0, 1.0), p(6.0, 1.0)]);
        assert_relative_eq!(r, 1.0, epsilon = 1e-12);
        assert_relative_eq!(c, p(3.0, 2.0), epsilon = 1e-12);
    }

    #[test]
    fn incentre_of_a_right_triangle() {
        // Legs 3 and 4, hypotenuse 5: inradius (3 + 4 − 5) / 2 = 1 at (1, 1).
        let (c, r) = incentre(&[p(0.0, 0.0), p(4.0, 0.0), p(0.0, 3.0)]);
        assert_relative_eq!(r, 1.0, epsilon = 1e-12);
        assert_relative_eq!(c, p(1.0, 1.0), epsilon = 1e-12);
        assert_relative_eq!(
            stability_margin(&[p(0.0, 0.0), p(4.0, 0.0), p(0.0, 3.0)], &c),
            1.0,
            epsilon = 1e-12
        );
    }
}
