//! Exact planar geometry: convex hulls (support polygons, the simulator's
//! footprint), axis-aligned rectangles (obstacles), point and polygon
//! distances to rectangles, and the rays and cones of the ultrasonic
//! ranger.
//!
//! Everything is in one horizontal frame, in millimetres. All functions are total:
//! they never panic, whatever finite input they get (NaN-free input is
//! assumed throughout; NaN coordinates give unspecified but non-panicking
//! results).

use nalgebra::{Point2, Vector2};

/// An axis-aligned rectangle (world frame, mm), `min.x < max.x`, `min.y < max.y`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rect {
    /// The corner with the smallest coordinates.
    pub min: Point2<f64>,
    /// The corner with the largest coordinates.
    pub max: Point2<f64>,
}

impl Rect {
    /// Its four corners, counter-clockwise from `min`.
    pub fn corners(&self) -> [Point2<f64>; 4] {
        [
            self.min,
            Point2::new(self.max.x, self.min.y),
            self.max,
            Point2::new(self.min.x, self.max.y),
        ]
    }

    /// True when `p` is inside or on the boundary.
    pub fn contains(&self, p: &Point2<f64>) -> bool {
        self.min.x <= p.x && p.x <= self.max.x && self.min.y <= p.y && p.y <= self.max.y
    }

    /// The point of the rectangle nearest to `p` (`p` itself when inside).
    fn clamp(&self, p: &Point2<f64>) -> Point2<f64> {
        Point2::new(
            p.x.max(self.min.x).min(self.max.x),
            p.y.max(self.min.y).min(self.max.y),
        )
    }
}

/// z component of `(a - o) × (b - o)`: positive when `o, a, b` turn left.
fn cross(o: &Point2<f64>, a: &Point2<f64>, b: &Point2<f64>) -> f64 {
    (a - o).perp(&(b - o))
}

/// `v` rotated counter-clockwise by the angle whose sine and cosine are given.
fn rotate(v: &Vector2<f64>, sin: f64, cos: f64) -> Vector2<f64> {
    Vector2::new(cos * v.x - sin * v.y, sin * v.x + cos * v.y)
}

/// Convex hull (Andrew's monotone chain), counter-clockwise, no repeated and
/// no collinear points.
///
/// The hull starts at the lowest-x (then lowest-y) point. With fewer than 3
/// distinct points it returns the distinct points, sorted by x then y (1 or
/// 2 of them, or none for empty input); with 3 or more distinct points that
/// are all collinear it returns the 2 extreme points.
///
/// NaN-free input is assumed: a NaN coordinate does not panic but gives an
/// unspecified result. `-0.0` and `0.0` are the same coordinate.
pub fn convex_hull(points: &[Point2<f64>]) -> Vec<Point2<f64>> {
    // `+ 0.0` turns -0.0 into 0.0 so that `total_cmp` (a total order: sorting
    // never panics) agrees with `==` on the deduplication below.
    let mut pts: Vec<Point2<f64>> = points
        .iter()
        .map(|p| Point2::new(p.x + 0.0, p.y + 0.0))
        .collect();
    pts.sort_by(|a, b| a.x.total_cmp(&b.x).then(a.y.total_cmp(&b.y)));
    pts.dedup();
    if pts.len() < 3 {
        return pts;
    }

    // Lower chain left to right, then upper chain right to left; popping on
    // `cross <= 0` drops both right turns and collinear middle points.
    let mut hull: Vec<Point2<f64>> = Vec::with_capacity(2 * pts.len());
    for p in &pts {
        while hull.len() >= 2 && cross(&hull[hull.len() - 2], &hull[hull.len() - 1], p) <= 0.0 {
            hull.pop();
        }
        hull.push(*p);
    }
    let lower_len = hull.len() + 1;
    for p in pts.iter().rev().skip(1) {
        while hull.len() >= lower_len
            && cross(&hull[hull.len() - 2], &hull[hull.len() - 1], p) <= 0.0
        {
            hull.pop();
        }
        hull.push(*p);
    }
    // The last point pushed is the first point again.
    hull.pop();
    hull
}

/// Euclidean distance from `p` to the rectangle (0 inside or on it).
pub fn point_rect_distance(p: &Point2<f64>, r: &Rect) -> f64 {
    let dx = (r.min.x - p.x).max(p.x - r.max.x).max(0.0);
    let dy = (r.min.y - p.y).max(p.y - r.max.y).max(0.0);
    dx.hypot(dy)
}

/// Distance from `p` to the segment [a, b] (a == b allowed): to the
/// nearest point `a + t·(b − a)`, t in [0, 1].
pub fn point_segment_distance(p: &Point2<f64>, a: &Point2<f64>, b: &Point2<f64>) -> f64 {
    let ab = b - a;
    let len2 = ab.norm_squared();
    if len2 == 0.0 {
        return (p - a).norm();
    }
    let t = ((p - a).dot(&ab) / len2).clamp(0.0, 1.0);
    (p - (a + ab * t)).norm()
}

/// Whether the projections of `polygon` and of the rectangle corners onto
/// `axis` overlap or touch.
fn projections_overlap(
    polygon: &[Point2<f64>],
    corners: &[Point2<f64>; 4],
    axis: &Vector2<f64>,
) -> bool {
    let (pmin, pmax) = projection(polygon, axis);
    let (rmin, rmax) = projection(corners, axis);
    pmin <= rmax && rmin <= pmax
}

/// `(min, max)` of `p · axis` over the points.
fn projection(points: &[Point2<f64>], axis: &Vector2<f64>) -> (f64, f64) {
    points
        .iter()
        .map(|p| p.coords.dot(axis))
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), d| {
            (lo.min(d), hi.max(d))
        })
}

/// The edges `(a, b)` of a polygon given by its vertices: the degenerate
/// edge `(p, p)` for one point, the single segment for two, the closed
/// boundary otherwise.
fn edges(polygon: &[Point2<f64>]) -> impl Iterator<Item = (&Point2<f64>, &Point2<f64>)> {
    let n = polygon.len();
    let count = if n == 2 { 1 } else { n };
    (0..count).map(move |i| (&polygon[i], &polygon[(i + 1) % n]))
}

/// Distance between a convex polygon and a rectangle.
///
/// `polygon` holds the vertices of a convex polygon in order (counter-clockwise
/// as returned by [`convex_hull`]; clockwise works as well); 1 point is a
/// point and 2 points a segment. Returns 0 when they overlap or touch,
/// decided by the separating-axis test on the two rectangle axes and the
/// polygon edge normals (touching projections count as overlap). Otherwise
/// returns the smallest distance between their boundaries, the minimum over
/// vertex–edge pairs both ways (polygon vertices to the rectangle, rectangle
/// corners to the polygon edges): for two disjoint convex sets it is always
/// attained at a vertex of one of them.
///
/// An empty polygon is infinitely far away: `f64::INFINITY`.
pub fn polygon_rect_distance(polygon: &[Point2<f64>], r: &Rect) -> f64 {
    if polygon.is_empty() {
        return f64::INFINITY;
    }
    let corners = r.corners();
    let separated = [Vector2::x(), Vector2::y()]
        .into_iter()
        .chain(edges(polygon).map(|(a, b)| {
            let e = b - a;
            Vector2::new(-e.y, e.x)
        }))
        .filter(|axis| *axis != Vector2::zeros())
        .any(|axis| !projections_overlap(polygon, &corners, &axis));
    if !separated {
        return 0.0;
    }
    let vertices_to_rect = polygon
        .iter()
        .map(|p| point_rect_distance(p, r))
        .fold(f64::INFINITY, f64::min);
    let corners_to_polygon = corners
        .iter()
        .flat_map(|c| edges(polygon).map(move |(a, b)| point_segment_distance(c, a, b)))
        .fold(f64::INFINITY, f64::min);
    vertices_to_rect.min(corners_to_polygon)
}

/// Distance along the ray `origin + t·dir` (dir unit length, t ≥ 0) to the
/// first point of the rectangle (slab method); `Some(0.0)` when the origin is
/// inside; `None` when the ray misses.
///
/// A ray that only grazes a corner or runs along a side hits it (the
/// rectangle is closed). With a non-unit `dir` the result is the parameter
/// `t`, not a distance.
pub fn ray_rect_distance(origin: &Point2<f64>, dir: &Vector2<f64>, r: &Rect) -> Option<f64> {
    let mut t_enter = 0.0_f64;
    let mut t_exit = f64::INFINITY;
    for (o, d, lo, hi) in [
        (origin.x, dir.x, r.min.x, r.max.x),
        (origin.y, dir.y, r.min.y, r.max.y),
    ] {
        if d == 0.0 {
            // Parallel to this slab: inside it forever or never.
            if o < lo || o > hi {
                return None;
            }
        } else {
            let t1 = (lo - o) / d;
            let t2 = (hi - o) / d;
            t_enter = t_enter.max(t1.min(t2));
            t_exit = t_exit.min(t1.max(t2));
        }
    }
    (t_enter <= t_exit).then_some(t_enter)
}

/// What an ideal ultrasonic ranger at `apex` looking along the unit vector
/// `heading` with a cone of half-angle `half_angle_rad` (0 < half_angle < π/2)
/// reports for one rectangle: the distance from the apex to the nearest point
/// of the rectangle that lies inside the (infinite, closed) cone, or None
/// when no point of the rectangle is inside the cone.
///
/// Exact method. The apex inside (or on) the rectangle gives `Some(0.0)`.
/// Otherwise: a cone of half-angle below 90° is convex, so rect ∩ cone is a
/// convex compact set, and the distance to the apex is a convex function on
/// it.
/// - If the point of the rectangle nearest to the apex lies inside the cone,
///   that distance is the answer (it is the minimum over the whole
///   rectangle).
/// - Otherwise the minimiser over rect ∩ cone lies on the boundary of the
///   cone: were it interior to the cone it would be a local, hence (by
///   convexity) global, minimiser over the rectangle, i.e. the nearest point,
///   which is outside the cone. The cone boundary is its two edge rays (the
///   apex is not in the rectangle), and along a ray the nearest point of the
///   rectangle is its first hit, so the answer is the smaller of
///   [`ray_rect_distance`] along the two edge rays (None if both miss, which
///   then means rect ∩ cone is empty).
///
/// A `heading` that is not unit length is normalised; a zero heading, or a
/// half-angle outside (0, π/2), gives None.
pub fn cone_rect_distance(
    apex: &Point2<f64>,
    heading: &Vector2<f64>,
    half_angle_rad: f64,
    r: &Rect,
) -> Option<f64> {
    if !(half_angle_rad > 0.0 && half_angle_rad < std::f64::consts::FRAC_PI_2) {
        return None;
    }
    let heading = heading.try_normalize(0.0)?;
    if r.contains(apex) {
        return Some(0.0);
    }
    let (sin, cos) = half_angle_rad.sin_cos();
    let to_nearest = r.clamp(apex) - apex;
    let nearest = to_nearest.norm();
    if to_nearest.dot(&heading) >= nearest * cos {
        return Some(nearest);
    }
    let left = ray_rect_distance(apex, &rotate(&heading, sin, cos), r);
    let right = ray_rect_distance(apex, &rotate(&heading, -sin, cos), r);
    match (left, right) {
        (Some(a), Some(b)) => Some(a.min(b)),
        (a, b) => a.or(b),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use proptest::prelude::*;

    const EPS: f64 = 1e-12;

    fn p(x: f64, y: f64) -> Point2<f64> {
        Point2::new(x, y)
    }

    fn rect(x0: f64, y0: f64, x1: f64, y1: f64) -> Rect {
        Rect {
            min: p(x0, y0),
            max: p(x1, y1),
        }
    }

    fn unit() -> Rect {
        rect(0.0, 0.0, 1.0, 1.0)
    }

    fn some(x: Option<f64>) -> f64 {
        x.expect("expected Some")
    }

    // ---- Rect ----

    #[test]
    fn corners_are_ccw_from_min() {
        let r = rect(1.0, 2.0, 4.0, 6.0);
        assert_eq!(
            r.corners(),
            [p(1.0, 2.0), p(4.0, 2.0), p(4.0, 6.0), p(1.0, 6.0)]
        );
    }

    #[test]
    fn contains_is_closed() {
        let r = unit();
        assert!(r.contains(&p(0.5, 0.5)));
        assert!(r.contains(&p(0.0, 0.0)));
        assert!(r.contains(&p(1.0, 0.3)));
        assert!(r.contains(&p(1.0, 1.0)));
        assert!(!r.contains(&p(1.0 + 1e-12, 0.5)));
        assert!(!r.contains(&p(0.5, -1e-12)));
    }

    // ---- convex_hull ----

    #[test]
    fn hull_of_few_points() {
        assert!(convex_hull(&[]).is_empty());
        assert_eq!(convex_hull(&[p(1.0, 2.0)]), vec![p(1.0, 2.0)]);
        assert_eq!(convex_hull(&[p(1.0, 2.0); 5]), vec![p(1.0, 2.0)]);
        assert_eq!(
            convex_hull(&[p(3.0, 0.0), p(1.0, 2.0), p(3.0, 0.0)]),
            vec![p(1.0, 2.0), p(3.0, 0.0)]
        );
        // -0.0 and 0.0 are one point.
        assert_eq!(convex_hull(&[p(-0.0, 0.0), p(0.0, -0.0)]).len(), 1);
    }

    #[test]
    fn hull_of_collinear_points_is_its_two_ends() {
        let pts = [
            p(2.0, 2.0),
            p(0.0, 0.0),
            p(1.0, 1.0),
            p(3.0, 3.0),
            p(1.0, 1.0),
        ];
        assert_eq!(convex_hull(&pts), vec![p(0.0, 0.0), p(3.0, 3.0)]);
    }

    #[test]
    fn hull_of_square_drops_interior_collinear_and_repeated_points() {
        let pts = [
            p(1.0, 1.0),
            p(0.5, 0.5),
            p(0.0, 1.0),
            p(0.5, 0.0),
            p(0.0, 0.0),
            p(1.0, 0.5),
            p(1.0, 0.0),
            p(0.0, 0.5),
            p(1.0, 1.0),
            p(0.5, 1.0),
        ];
        assert_eq!(
            convex_hull(&pts),
            vec![p(0.0, 0.0), p(1.0, 0.0), p(1.0, 1.0), p(0.0, 1.0)]
        );
    }

    #[test]
    fn hull_takes_minus_zero_for_zero() {
        // Sorted by the bits, -0.0 would come before 0.0 and put (-0, 1)
        // ahead of (0, 0): the chain would start there and lose the corner
        // (0, 0), leaving [(-0, 1), (1, 0)].
        let pts = [
            p(-0.0, 1.0),
            p(0.0, 0.0),
            p(0.0, 1.0),
            p(1.0, 0.0),
            p(1.0, -0.0),
        ];
        let hull = convex_hull(&pts);
        assert_eq!(hull, vec![p(0.0, 0.0), p(1.0, 0.0), p(0.0, 1.0)]);
        assert!(
            hull.iter()
                .all(|q| q.x.is_sign_positive() && q.y.is_sign_positive())
        );
        assert_eq!(
            convex_hull(&[p(-0.0, -0.0), p(0.0, 0.0)]),
            vec![p(0.0, 0.0)]
        );
    }

    #[test]
    fn hull_of_clockwise_triangle_is_counter_clockwise() {
        let pts = [p(0.0, 0.0), p(0.0, 2.0), p(3.0, 0.0)];
        assert_eq!(
            convex_hull(&pts),
            vec![p(0.0, 0.0), p(3.0, 0.0), p(0.0, 2.0)]
        );
    }

    // ---- point distances ----

    #[test]
    fn point_rect_distance_cases() {
        let r = unit();
        assert_eq!(point_rect_distance(&p(0.5, 0.5), &r), 0.0);
        assert_eq!(point_rect_distance(&p(1.0, 0.2), &r), 0.0);
        assert_relative_eq!(point_rect_distance(&p(3.0, 0.5), &r), 2.0, epsilon = EPS);
        assert_relative_eq!(point_rect_distance(&p(0.5, -0.25), &r), 0.25, epsilon = EPS);
        // Corner region: 3-4-5 triangle to the corner (1, 1).
        assert_relative_eq!(point_rect_distance(&p(4.0, 5.0), &r), 5.0, epsilon = EPS);
        assert_relative_eq!(point_rect_distance(&p(-3.0, -4.0), &r), 5.0, epsilon = EPS);
    }

    #[test]
    fn point_segment_distance_cases() {
        let (a, b) = (p(0.0, 0.0), p(4.0, 0.0));
        assert_relative_eq!(
            point_segment_distance(&p(2.0, 3.0), &a, &b),
            3.0,
            epsilon = EPS
        );
        assert_relative_eq!(
            point_segment_distance(&p(2.0, 0.0), &a, &b),
            0.0,
            epsilon = EPS
        );
        assert_relative_eq!(
            point_segment_distance(&p(7.0, 4.0), &a, &b),
            5.0,
            epsilon = EPS
        );
        assert_relative_eq!(
            point_segment_distance(&p(-3.0, -4.0), &a, &b),
            5.0,
            epsilon = EPS
        );
        // Degenerate segment.
        assert_relative_eq!(
            point_segment_distance(&p(3.0, 4.0), &a, &a),
            5.0,
            epsilon = EPS
        );
        // Oblique segment: (0,0)-(2,2), point (2,0) at distance √2.
        assert_relative_eq!(
            point_segment_distance(&p(2.0, 0.0), &a, &p(2.0, 2.0)),
            2.0_f64.sqrt(),
            epsilon = EPS
        );
    }

    // ---- polygon_rect_distance ----

    fn square() -> Vec<Point2<f64>> {
        convex_hull(&[p(0.0, 0.0), p(1.0, 0.0), p(1.0, 1.0), p(0.0, 1.0)])
    }

    #[test]
    fn polygon_overlapping_is_zero() {
        assert_eq!(
            polygon_rect_distance(&square(), &rect(0.5, 0.5, 2.0, 2.0)),
            0.0
        );
        // Rectangle inside the polygon, polygon inside the rectangle.
        assert_eq!(
            polygon_rect_distance(&square(), &rect(0.2, 0.2, 0.4, 0.4)),
            0.0
        );
        assert_eq!(
            polygon_rect_distance(&square(), &rect(-1.0, -1.0, 2.0, 2.0)),
            0.0
        );
        // A cross: no vertex of either inside the other.
        let bar = [p(-1.0, -5.0), p(1.0, -5.0), p(1.0, 5.0), p(-1.0, 5.0)];
        assert_eq!(
            polygon_rect_distance(&bar, &rect(-10.0, -1.0, 10.0, 1.0)),
            0.0
        );
    }

    #[test]
    fn polygon_touching_is_zero() {
        assert_eq!(
            polygon_rect_distance(&square(), &rect(1.0, 0.0, 2.0, 1.0)),
            0.0
        );
        assert_eq!(
            polygon_rect_distance(&square(), &rect(1.0, 1.0, 2.0, 2.0)),
            0.0
        );
        // Rectangle corner touching the hypotenuse of a triangle.
        let tri = [p(0.0, 0.0), p(2.0, 0.0), p(0.0, 2.0)];
        assert_eq!(polygon_rect_distance(&tri, &rect(1.0, 1.0, 3.0, 3.0)), 0.0);
    }

    #[test]
    fn polygon_separated_by_a_gap() {
        assert_relative_eq!(
            polygon_rect_distance(&square(), &rect(6.0, 0.0, 7.0, 1.0)),
            5.0,
            epsilon = EPS
        );
        assert_relative_eq!(
            polygon_rect_distance(&square(), &rect(0.25, -9.0, 0.75, -5.0)),
            5.0,
            epsilon = EPS
        );
        // Corner to corner: 3-4-5.
        assert_relative_eq!(
            polygon_rect_distance(&square(), &rect(4.0, 5.0, 6.0, 6.0)),
            5.0,
            epsilon = EPS
        );
        // Rect corner (1, 1) to the hypotenuse x + y = 1 of a triangle: 1/√2,
        // found only from the rectangle's side (corner to polygon edge).
        let tri = [p(0.0, 0.0), p(1.0, 0.0), p(0.0, 1.0)];
        assert_relative_eq!(
            polygon_rect_distance(&tri, &rect(1.0, 1.0, 2.0, 2.0)),
            0.5_f64.sqrt(),
            epsilon = EPS
        );
    }

    #[test]
    fn polygon_point_segment_and_empty() {
        let r = unit();
        assert_eq!(polygon_rect_distance(&[p(0.5, 0.5)], &r), 0.0);
        assert_relative_eq!(
            polygon_rect_distance(&[p(4.0, 5.0)], &r),
            5.0,
            epsilon = EPS
        );
        // Segment crossing the square with both ends outside.
        assert_eq!(polygon_rect_distance(&[p(-1.0, 0.5), p(2.0, 0.5)], &r), 0.0);
        // Segment x + y = 3 from (3, 0) to (0, 3): distance from (1, 1) is 1/√2.
        assert_relative_eq!(
            polygon_rect_distance(&[p(3.0, 0.0), p(0.0, 3.0)], &r),
            0.5_f64.sqrt(),
            epsilon = EPS
        );
        // Segment above the square, parallel: gap 2.
        assert_relative_eq!(
            polygon_rect_distance(&[p(-5.0, 3.0), p(5.0, 3.0)], &r),
            2.0,
            epsilon = EPS
        );
        assert_eq!(polygon_rect_distance(&[], &r), f64::INFINITY);
    }

    // ---- ray_rect_distance ----

    #[test]
    fn ray_hits_a_face() {
        let r = unit();
        let d = some(ray_rect_distance(&p(-2.0, 0.5), &Vector2::x(), &r));
        assert_relative_eq!(d, 2.0, epsilon = EPS);
        let d = some(ray_rect_distance(&p(0.5, 4.0), &-Vector2::y(), &r));
        assert_relative_eq!(d, 3.0, epsilon = EPS);
        // Oblique: from (-1, 0) at 45° it meets only the top-left corner
        // (0, 1), at √2.
        let dir = Vector2::new(1.0, 1.0).normalize();
        let d = some(ray_rect_distance(&p(-1.0, 0.0), &dir, &r));
        assert_relative_eq!(d, 2.0_f64.sqrt(), epsilon = EPS);
        // From (-1, -0.5) at 45°: enters the left face at (0, 0.5).
        let d = some(ray_rect_distance(&p(-1.0, -0.5), &dir, &r));
        assert_relative_eq!(d, 2.0_f64.sqrt(), epsilon = EPS);
    }

    #[test]
    fn ray_grazes_a_corner_and_a_side() {
        let r = unit();
        // (-1, 1) towards (1, -1): touches only the corner (0, 0).
        let dir = Vector2::new(1.0, -1.0).normalize();
        let d = some(ray_rect_distance(&p(-1.0, 1.0), &dir, &r));
        assert_relative_eq!(d, 2.0_f64.sqrt(), epsilon = EPS);
        // Along the top side.
        let d = some(ray_rect_distance(&p(-3.0, 1.0), &Vector2::x(), &r));
        assert_relative_eq!(d, 3.0, epsilon = EPS);
    }

    #[test]
    fn a_ray_parallel_to_a_side_hits_only_inside_that_side_s_slab() {
        let r = unit();
        let up = Vector2::y();
        // Along x: below, on the bottom side, on the top side, above.
        for (y, hit) in [
            (-0.5, None),
            (0.0, Some(3.0)),
            (1.0, Some(3.0)),
            (1.5, None),
        ] {
            assert_eq!(
                ray_rect_distance(&p(-3.0, y), &Vector2::x(), &r),
                hit,
                "y {y}"
            );
        }
        // Along y: left of it, on the left side, on the right side, right of it.
        for (x, hit) in [
            (-0.5, None),
            (0.0, Some(2.0)),
            (1.0, Some(2.0)),
            (1.5, None),
        ] {
            assert_eq!(ray_rect_distance(&p(x, -2.0), &up, &r), hit, "x {x}");
        }
    }

    #[test]
    fn ray_misses_or_starts_inside() {
        let r = unit();
        assert_eq!(ray_rect_distance(&p(-1.0, 2.0), &Vector2::x(), &r), None);
        assert_eq!(ray_rect_distance(&p(-1.0, 0.5), &-Vector2::x(), &r), None);
        let dir = Vector2::new(1.0, 1.0).normalize();
        assert_eq!(ray_rect_distance(&p(-1.0, 0.1 + 1.0), &dir, &r), None);
        assert_eq!(ray_rect_distance(&p(0.5, 0.5), &dir, &r), Some(0.0));
        assert_eq!(
            ray_rect_distance(&p(1.0, 0.5), &Vector2::x(), &r),
            Some(0.0)
        );
    }

    // ---- cone_rect_distance ----

    #[test]
    fn cone_sees_a_wall_straight_ahead() {
        let wall = rect(300.0, -1000.0, 400.0, 1000.0);
        let d = some(cone_rect_distance(
            &p(0.0, 0.0),
            &Vector2::x(),
            15f64.to_radians(),
            &wall,
        ));
        assert_relative_eq!(d, 300.0, epsilon = EPS);
    }

    #[test]
    fn cone_misses_a_box_off_to_the_side_or_behind() {
        let apex = p(0.0, 0.0);
        let half = 15f64.to_radians();
        let side = rect(100.0, 500.0, 200.0, 600.0);
        assert_eq!(cone_rect_distance(&apex, &Vector2::x(), half, &side), None);
        let behind = rect(-400.0, -50.0, -300.0, 50.0);
        assert_eq!(
            cone_rect_distance(&apex, &Vector2::x(), half, &behind),
            None
        );
    }

    #[test]
    fn cone_sees_a_box_through_its_edge_ray() {
        // Nearest point (100, 80) is at atan(0.8) ≈ 38.7° > 30°: outside.
        // The 30° edge ray (cos 30°, sin 30°) reaches y = 80 at t = 80 / sin 30°
        // = 160, at x = 138.6, on the bottom face.
        let b = rect(100.0, 80.0, 200.0, 300.0);
        let d = some(cone_rect_distance(
            &p(0.0, 0.0),
            &Vector2::x(),
            30f64.to_radians(),
            &b,
        ));
        assert_relative_eq!(d, 160.0, epsilon = 1e-9);
        // Mirrored below the axis: the other edge ray.
        let b = rect(100.0, -300.0, 200.0, -80.0);
        let d = some(cone_rect_distance(
            &p(0.0, 0.0),
            &Vector2::x(),
            30f64.to_radians(),
            &b,
        ));
        assert_relative_eq!(d, 160.0, epsilon = 1e-9);
    }

    #[test]
    fn cone_sees_the_nearest_corner_off_axis() {
        // Nearest point (100, 10) at 5.7°, inside a 30° cone.
        let b = rect(100.0, 10.0, 200.0, 50.0);
        let d = some(cone_rect_distance(
            &p(0.0, 0.0),
            &Vector2::x(),
            30f64.to_radians(),
            &b,
        ));
        assert_relative_eq!(d, 10100.0_f64.sqrt(), epsilon = EPS);
        // A heading that is not unit length is normalised.
        let d = some(cone_rect_distance(
            &p(0.0, 0.0),
            &Vector2::new(7.0, 0.0),
            30f64.to_radians(),
            &b,
        ));
        assert_relative_eq!(d, 10100.0_f64.sqrt(), epsilon = EPS);
    }

    #[test]
    fn cone_apex_inside_and_invalid_input() {
        let r = unit();
        let half = 0.3;
        assert_eq!(
            cone_rect_distance(&p(0.5, 0.5), &Vector2::x(), half, &r),
            Some(0.0)
        );
        assert_eq!(
            cone_rect_distance(&p(1.0, 0.5), &-Vector2::x(), half, &r),
            Some(0.0)
        );
        let apex = p(-5.0, 0.5);
        assert_eq!(cone_rect_distance(&apex, &Vector2::zeros(), half, &r), None);
        assert_eq!(cone_rect_distance(&apex, &Vector2::x(), 0.0, &r), None);
        assert_eq!(cone_rect_distance(&apex, &Vector2::x(), 2.0, &r), None);
        assert_eq!(cone_rect_distance(&apex, &Vector2::x(), f64::NAN, &r), None);
        // The half-angle's open upper end: a half-plane is no cone.
        let right = std::f64::consts::FRAC_PI_2;
        assert_eq!(cone_rect_distance(&apex, &Vector2::x(), right, &r), None);
        assert_eq!(
            cone_rect_distance(&apex, &Vector2::x(), right - 1e-9, &r),
            Some(5.0)
        );
    }

    // ---- properties ----

    fn coord() -> impl Strategy<Value = f64> {
        -1000.0..1000.0_f64
    }

    /// Random points, or points on a coarse grid (exact arithmetic, many
    /// repeats and collinear triples).
    fn any_point() -> impl Strategy<Value = Point2<f64>> {
        prop_oneof![
            (coord(), coord()).prop_map(|(x, y)| p(x, y)),
            (-5i32..=5, -5i32..=5).prop_map(|(x, y)| p(f64::from(x) * 100.0, f64::from(y) * 100.0)),
        ]
    }

    /// A rectangle within ±1000 with both sides at least 10 mm.
    fn any_rect() -> impl Strategy<Value = Rect> {
        (coord(), coord(), coord(), coord()).prop_filter_map("sides >= 10", |(a, b, c, d)| {
            let r = rect(a.min(b), c.min(d), a.max(b), c.max(d));
            (r.max.x - r.min.x >= 10.0 && r.max.y - r.min.y >= 10.0).then_some(r)
        })
    }

    /// The vertices of a small polygon (1 to 8 points within ±200 of a centre
    /// within ±800), before taking the hull.
    fn cluster() -> impl Strategy<Value = Vec<Point2<f64>>> {
        (-800.0..800.0_f64, -800.0..800.0_f64).prop_flat_map(|(cx, cy)| {
            prop::collection::vec(
                (-200.0..200.0_f64, -200.0..200.0_f64).prop_map(move |(x, y)| p(cx + x, cy + y)),
                1..9,
            )
        })
    }

    /// Closed point-in-convex-polygon test (counter-clockwise, ≥ 3 vertices),
    /// with a tolerance on the signed distance to each edge line.
    fn in_convex_polygon(q: &Point2<f64>, polygon: &[Point2<f64>], tol: f64) -> bool {
        polygon.len() >= 3 && edges(polygon).all(|(a, b)| cross(a, b, q) >= -tol * (b - a).norm())
    }

    fn rotated(v: &Vector2<f64>, angle: f64) -> Vector2<f64> {
        let (s, c) = angle.sin_cos();
        rotate(v, s, c)
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(500))]

        #[test]
        fn hull_is_ccw_convex_and_contains_all_points(
            points in prop::collection::vec(any_point(), 0..24),
        ) {
            let hull = convex_hull(&points);
            let n = hull.len();
            prop_assert_eq!(n == 0, points.is_empty());
            for i in 0..n {
                for j in i + 1..n {
                    prop_assert_ne!(hull[i], hull[j], "repeated hull point");
                }
            }
            // Every hull point is an input point.
            for h in &hull {
                prop_assert!(points.contains(h));
            }
            match n {
                0 => {}
                1 => prop_assert!(points.iter().all(|q| *q == hull[0])),
                2 => {
                    // All points lie on the segment between the two.
                    for q in &points {
                        prop_assert!(point_segment_distance(q, &hull[0], &hull[1]) <= 1e-9);
                    }
                }
                _ => {
                    // Strictly left turns everywhere: counter-clockwise, convex,
                    // no collinear points (tolerance for rounding only).
                    for i in 0..n {
                        let turn = cross(&hull[i], &hull[(i + 1) % n], &hull[(i + 2) % n]);
                        prop_assert!(turn > 0.0, "turn {} at {}", turn, i);
                    }
                    // Tolerance 1e-9 relative to the ±1000 mm coordinate scale.
                    for q in &points {
                        prop_assert!(in_convex_polygon(q, &hull, 1e-9 * 1000.0), "{:?} outside", q);
                    }
                }
            }
        }

        #[test]
        fn polygon_rect_distance_matches_brute_force(points in cluster(), r in any_rect()) {
            let polygon = convex_hull(&points);
            let d = polygon_rect_distance(&polygon, &r);
            let corners = r.corners();

            // Contact oracle: samples of the polygon in the rect (vertices,
            // 1000 points along each edge, and the point of each edge nearest
            // to each rect corner, which lies in the rect whenever the edge
            // cuts a corner off), or a rect corner in the polygon.
            let mut samples = polygon.clone();
            for (a, b) in edges(&polygon).filter(|(a, b)| a != b) {
                let ab = b - a;
                samples.extend((1..1000).map(|k| a + ab * (f64::from(k) / 1000.0)));
                for c in &corners {
                    let t = ((c - a).dot(&ab) / ab.norm_squared()).clamp(0.0, 1.0);
                    samples.push(a + ab * t);
                }
            }
            let contact = samples.iter().any(|q| r.contains(q))
                || corners.iter().any(|c| in_convex_polygon(c, &polygon, 0.0));

            let rect_edges = [0, 1, 2, 3].map(|i| (corners[i], corners[(i + 1) % 4]));
            let vertex_to_rect_edges = polygon
                .iter()
                .flat_map(|q| rect_edges.iter().map(move |(a, b)| point_segment_distance(q, a, b)));
            let corner_to_polygon_edges = corners.iter().flat_map(|c| {
                let polygon = &polygon;
                (0..polygon.len()).map(move |i| {
                    point_segment_distance(c, &polygon[i], &polygon[(i + 1) % polygon.len()])
                })
            });
            let brute = vertex_to_rect_edges
                .chain(corner_to_polygon_edges)
                .fold(f64::INFINITY, f64::min);

            prop_assert_eq!(d == 0.0, contact, "d = {}, brute = {}", d, brute);
            if !contact {
                prop_assert!((d - brute).abs() <= 1e-9 * (1.0 + brute), "d = {}, brute = {}", d, brute);
            }
        }

        #[test]
        fn ray_hit_lies_on_the_rect(
            origin in (coord(), coord()).prop_map(|(x, y)| p(x, y)),
            angle in 0.0..std::f64::consts::TAU,
            r in any_rect(),
        ) {
            let dir = rotated(&Vector2::x(), angle);
            if let Some(t) = ray_rect_distance(&origin, &dir, &r) {
                prop_assert!(t >= 0.0);
                prop_assert!(point_rect_distance(&(origin + dir * t), &r) <= 1e-9);
                prop_assert_eq!(t == 0.0, r.contains(&origin));
            }
        }

        #[test]
        fn cone_rect_distance_matches_a_dense_fan_of_rays(
            apex in (coord(), coord()).prop_map(|(x, y)| p(x, y)),
            heading_angle in 0.0..std::f64::consts::TAU,
            half in 0.05..1.5_f64,
            r in any_rect(),
        ) {
            let heading = rotated(&Vector2::x(), heading_angle);
            let cone = cone_rect_distance(&apex, &heading, half, &r);
            const RAYS: i32 = 2001;
            let fan = (0..RAYS)
                .filter_map(|k| {
                    let phi = -half + 2.0 * half * f64::from(k) / f64::from(RAYS - 1);
                    ray_rect_distance(&apex, &rotated(&heading, phi), &r)
                })
                .fold(None, |best: Option<f64>, t| Some(best.map_or(t, |b| b.min(t))));
            match (cone, fan) {
                (None, None) | (Some(_), None) => {}
                (None, Some(f)) => prop_assert!(false, "cone None but the fan hits at {}", f),
                (Some(d), Some(f)) => {
                    prop_assert!(d >= point_rect_distance(&apex, &r) - 1e-9);
                    prop_assert!(d <= f + 1e-9 * (1.0 + f), "cone {} > fan {}", d, f);
                    prop_assert!(f - d <= 0.01 * d + 1e-6, "cone {} << fan {}", d, f);
                }
            }
        }
    }
}
