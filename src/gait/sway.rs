//! Body sway: where the body moves, with all four feet down, before a leg
//! lifts, so that the centre of mass stands far enough inside the support
//! triangle of the other three.

use nalgebra::{Point2, Point3, Vector2, Vector3};

use super::GaitSpec;
use super::plan::{Pose, lerp};
use super::stability::{incentre, polygon_margin, support_polygon};
use crate::kinematics::solve_leg;
use crate::robot::{Knee, LegId, Robot};

/// Largest body sway the planner tries (mm).
pub const MAX_SWAY_MM: f64 = 150.0;
/// Radial and arc step of the sway search (mm).
pub const SWAY_STEP_MM: f64 = 1.0;
/// Samples of the carry path checked for reach during the sway search.
const CARRY_SAMPLES: usize = 8;
/// Samples of the body's straight sway path checked for reach.
const SWAY_PATH_SAMPLES: usize = 4;

/// The sway found before a lift: the body shift, and why it falls short of
/// the required margin when it does.
pub(super) struct Sway {
    pub(super) offset: Vector2<f64>,
    pub(super) shortfall: Option<String>,
}

/// The smallest horizontal body shift (searched on rings of
/// [`SWAY_STEP_MM`] up to [`MAX_SWAY_MM`]) that puts the CoM at least the
/// required margin inside the support triangle of the three legs that stay
/// down while `swing` swings, with every foot (and the swing path) inside
/// reach and joint limits. On a ring, the candidate with the largest margin
/// wins. When none exists, the reachable shift with the largest margin is
/// used and the shortfall explained.
pub(super) fn sway_offset(
    robot: &Robot,
    knee: Knee,
    spec: &GaitSpec,
    pose: &Pose,
    swing: LegId,
    landing: &Point3<f64>,
) -> Sway {
    let search = Search::new(robot, knee, spec, pose, swing, landing);
    let zero = Vector2::zeros();
    let m0 = search.margin(&zero);
    let zero_reachable = search.reachable(&zero);
    if m0 >= search.required && zero_reachable {
        return Sway {
            offset: zero,
            shortfall: None,
        };
    }
    let mut best_reachable = zero_reachable.then_some((m0, zero));
    match search.rings(&mut best_reachable) {
        Some(v) => Sway {
            offset: v,
            shortfall: None,
        },
        None => search.shortfall(best_reachable),
    }
}

/// The rings the sway search tries, out to [`MAX_SWAY_MM`].
fn ring_count() -> usize {
    (MAX_SWAY_MM / SWAY_STEP_MM).round() as usize
}

/// The shifts on ring `ring` (radius `ring` · [`SWAY_STEP_MM`]), in angle
/// order: about one per step of arc, at least eight.
fn ring_shifts(ring: usize) -> impl Iterator<Item = Vector2<f64>> {
    let r = ring as f64 * SWAY_STEP_MM;
    let n = ((std::f64::consts::TAU * r / SWAY_STEP_MM).ceil() as usize).max(8);
    (0..n).map(move |j| {
        let a = std::f64::consts::TAU * j as f64 / n as f64;
        Vector2::new(r * a.cos(), r * a.sin())
    })
}

/// One sway search: the pose before the lift and what it must achieve.
struct Search<'a> {
    robot: &'a Robot,
    knee: Knee,
    pose: &'a Pose,
    swing: LegId,
    landing: &'a Point3<f64>,
    /// The three feet that stay down (world x, y).
    support: Vec<Point2<f64>>,
    /// Their support polygon.
    polygon: Vec<Point2<f64>>,
    /// The CoM before the sway (world x, y).
    com0: Point2<f64>,
    required: f64,
    lift: Vector3<f64>,
}

impl<'a> Search<'a> {
    /// The search for a sway before `swing` lifts from `pose` to land at
    /// `landing`.
    fn new(
        robot: &'a Robot,
        knee: Knee,
        spec: &GaitSpec,
        pose: &'a Pose,
        swing: LegId,
        landing: &'a Point3<f64>,
    ) -> Search<'a> {
        let support: Vec<Point2<f64>> = (0..4)
            .filter(|&n| n != swing.index())
            .map(|n| pose.feet[n].xy())
            .collect();
        Search {
            robot,
            knee,
            pose,
            swing,
            landing,
            polygon: support_polygon(&support),
            support,
            com0: super::turn::world_from_body(&pose.body, pose.yaw, &robot.body.com_body_mm).xy(),
            required: spec.min_stability_margin_mm,
            lift: Vector3::new(0.0, 0.0, spec.lift_height_mm),
        }
    }

    /// The margin with the body shifted by `v`.
    fn margin(&self, v: &Vector2<f64>) -> f64 {
        polygon_margin(&self.polygon, &Point2::from(self.com0 + v))
    }

    /// True when every foot stays inside reach and limits on the way to
    /// the shift `v`, and the swing foot on its way to the landing.
    fn reachable(&self, v: &Vector2<f64>) -> bool {
        let (robot, knee, pose) = (self.robot, self.knee, self.pose);
        let i = self.swing.index();
        let body = pose.body + Vector3::new(v.x, v.y, 0.0);
        let ok = |leg: LegId, world: &Point3<f64>| {
            let l = robot.leg(leg);
            let p_body = pose.in_body(&body, world);
            solve_leg(l, &l.leg_from_body_point(&p_body), knee).is_ok()
        };
        // The way there (the sway frames; the last sample is the swayed
        // pose itself), then the landing and the carry path. The swayed
        // pose is tried first: it is the likeliest to fail.
        (1..=SWAY_PATH_SAMPLES).rev().all(|k| {
            let s = k as f64 / SWAY_PATH_SAMPLES as f64;
            let on_the_way = pose.body + Vector3::new(v.x, v.y, 0.0) * s;
            LegId::ALL.iter().all(|&leg| {
                let l = robot.leg(leg);
                let p_body = pose.in_body(&on_the_way, &pose.feet[leg.index()]);
                solve_leg(l, &l.leg_from_body_point(&p_body), knee).is_ok()
            })
        }) && ok(self.swing, self.landing)
            && (0..=CARRY_SAMPLES).all(|k| {
                let s = k as f64 / CARRY_SAMPLES as f64;
                ok(
                    self.swing,
                    &(lerp(&pose.feet[i], self.landing, s) + self.lift),
                )
            })
    }

    /// The first ring holding a reachable shift with the required margin
    /// gives the answer (its best candidate); `best_reachable` tracks the
    /// best reachable shift seen, for the shortfall.
    fn rings(&self, best_reachable: &mut Option<(f64, Vector2<f64>)>) -> Option<Vector2<f64>> {
        let mut ring_points: Vec<(f64, Vector2<f64>)> = Vec::new();
        for ring in 1..=ring_count() {
            ring_points.clear();
            ring_points.extend(ring_shifts(ring).map(|v| (self.margin(&v), v)));
            // Largest margin first, ring order among equals (a stable
            // sort): the first reachable point is then both the ring's best
            // reachable shift and, when it keeps the margin, its answer, so
            // reach (the costly test) is tried only until it holds once.
            ring_points.sort_by(|a, b| b.0.total_cmp(&a.0));
            let best_before = best_reachable.map(|(m, _)| m);
            for &(m, v) in &ring_points {
                let better_than_best = best_before.is_none_or(|bm| m > bm);
                if m < self.required && !better_than_best {
                    // Every later point has a margin at most this one's.
                    break;
                }
                if !self.reachable(&v) {
                    continue;
                }
                if better_than_best {
                    *best_reachable = Some((m, v));
                }
                if m >= self.required {
                    return Some(v);
                }
                break;
            }
        }
        None
    }

    /// No shift keeps the margin: the best reachable one, and why.
    fn shortfall(&self, best_reachable: Option<(f64, Vector2<f64>)>) -> Sway {
        let (swing, required) = (self.swing, self.required);
        let stance: Vec<String> = LegId::ALL
            .iter()
            .filter(|&&l| l != swing)
            .map(|l| l.number().to_string())
            .collect();
        let triangle = [self.support[0], self.support[1], self.support[2]];
        let (_, inradius) = incentre(&triangle);
        let why = if inradius < required {
            format!(
                "the support triangle of legs {} has an inradius of {inradius:.1} mm, less than the required {required:.1} mm, so no body position can reach it",
                stance.join(", ")
            )
        } else {
            format!(
                "every body shift up to {MAX_SWAY_MM:.0} mm that moves the CoM far enough takes a foot out of reach or a joint past its limit"
            )
        };
        match best_reachable {
            Some((m, v)) => Sway {
                offset: v,
                shortfall: Some(format!(
                    "sway before lifting {swing}: best margin {m:.1} mm < required {required:.1} mm: {why}"
                )),
            },
            None => Sway {
                offset: Vector2::zeros(),
                shortfall: Some(format!(
                    "sway before lifting {swing}: no reachable body position found: {why}"
                )),
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_support::{planned, shipped_gait, shipped_robot};

    /// The shipped robot and forward gait, with `required` as the margin,
    /// standing in the gait's first frame.
    fn standing(required: f64) -> (Robot, GaitSpec, Pose, Knee) {
        let robot = shipped_robot();
        let spec = shipped_gait("forward");
        let table = planned(&robot, "forward");
        let body = Point3::new(0.0, 0.0, -table.stance_height_mm);
        let pose = Pose {
            body,
            yaw: 0.0,
            feet: table.frames[0].feet_body_mm.map(|p| body + p.coords),
        };
        let spec = GaitSpec {
            min_stability_margin_mm: required,
            ..spec
        };
        (robot, spec, pose, table.knee)
    }

    /// Every shift of the search's rings, in its order (ring by ring, on a
    /// ring the largest margin first): the first reachable one with the
    /// largest margin of all, found without the search's pruning.
    fn best_reachable_by_brute_force(search: &Search<'_>) -> Option<(f64, Vector2<f64>)> {
        let zero = Vector2::zeros();
        let mut best = search
            .reachable(&zero)
            .then(|| (search.margin(&zero), zero));
        for ring in 1..=ring_count() {
            let mut points: Vec<(f64, Vector2<f64>)> =
                ring_shifts(ring).map(|v| (search.margin(&v), v)).collect();
            points.sort_by(|a, b| b.0.total_cmp(&a.0));
            for (m, v) in points {
                // Only a strictly larger margin can replace the best; the
                // (costly) reach test is skipped for the others.
                if best.is_some_and(|(bm, _)| m <= bm) {
                    break;
                }
                if search.reachable(&v) {
                    best = Some((m, v));
                    break;
                }
            }
        }
        best
    }

    #[test]
    fn a_sway_that_falls_short_reports_the_best_reachable_shift_of_all() {
        // 120 mm is more than any shift can give Leg1's swing on the
        // shipped robot (84 mm at best): the search falls short and must
        // report the best it could reach, as an unpruned search over the
        // same rings finds.
        let (robot, spec, pose, knee) = standing(120.0);
        let swing = LegId::ALL[0];
        let landing = pose.feet[0] + Vector3::new(40.0, 0.0, 0.0);
        let search = Search::new(&robot, knee, &spec, &pose, swing, &landing);
        let brute = best_reachable_by_brute_force(&search).expect("some shift is reachable");
        assert!(brute.0 < 120.0, "brute force found {brute:?}");
        let sway = sway_offset(&robot, knee, &spec, &pose, swing, &landing);
        assert_eq!(sway.offset, brute.1, "offset");
        let shortfall = sway.shortfall.expect("a shortfall");
        // The triangle of the three feet that stay down is too small for
        // 120 mm whatever the body does, and the message says so.
        let (_, inradius) = incentre(&[pose.feet[1].xy(), pose.feet[2].xy(), pose.feet[3].xy()]);
        assert!(inradius < 120.0);
        assert_eq!(
            shortfall,
            format!(
                "sway before lifting {swing}: best margin {:.1} mm < required 120.0 mm: the support triangle of legs 2, 3, 4 has an inradius of {inradius:.1} mm, less than the required 120.0 mm, so no body position can reach it",
                brute.0
            )
        );
    }

    #[test]
    fn a_sway_that_keeps_the_margin_is_the_smallest_ring_that_does() {
        let (robot, spec, pose, knee) = standing(15.0);
        let swing = LegId::ALL[0];
        let landing = pose.feet[0] + Vector3::new(40.0, 0.0, 0.0);
        let sway = sway_offset(&robot, knee, &spec, &pose, swing, &landing);
        assert!(sway.shortfall.is_none(), "{:?}", sway.shortfall);
        let search = Search::new(&robot, knee, &spec, &pose, swing, &landing);
        let r = sway.offset.norm();
        assert!(search.margin(&sway.offset) >= 15.0 && search.reachable(&sway.offset));
        // No shift on a smaller ring keeps the margin and is reachable.
        let rings_before = (r / SWAY_STEP_MM).round() as usize;
        for ring in 0..rings_before {
            for v in ring_shifts(ring) {
                assert!(
                    search.margin(&v) < 15.0 || !search.reachable(&v),
                    "ring {ring} has {v:?}"
                );
            }
        }
    }
}
