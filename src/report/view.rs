//! The data of the page's 3-D view: per gait and frame, the legs'
//! skeletons, the stance feet, the support polygon, the centre of mass and
//! the swing leg, in the gait table's world frame (x forward, y left, z
//! up, the ground at z = 0), embedded in the page as JSON for its script
//! (assets/report/view.js) to draw.
//!
//! Taken from the table alone: the skeletons are the table's
//! `skeleton_body_mm` (FK of the planned angles) placed by the frame's body
//! pose, the support polygon is [`crate::gait::stability::support_polygon`]
//! of the stance feet. Coordinates are rounded to 0.1 mm, which keeps the
//! page small and its bytes stable.

use nalgebra::{Point3, Rotation3, Vector3};
use serde::Serialize;

use crate::gait::stability::support_polygon;
use crate::robot::Robot;
use crate::table::GaitTable;
use crate::units::rad_to_deg;

/// One gait's cycle for the view.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ViewGait {
    /// Gait name.
    pub name: String,
    /// Time between frames (ms): the playing speed.
    pub period_ms: f64,
    /// Body length and width (mm).
    pub body_mm: [f64; 2],
    /// The frames of one cycle.
    pub frames: Vec<ViewFrame>,
}

/// One frame for the view.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ViewFrame {
    /// `sway`, `lift`, `carry`, `place` or `push`.
    pub phase: &'static str,
    /// The swinging leg, 1–4; 0 when all feet are down.
    pub swing: u8,
    /// Feet on the ground, Leg1 first (1 in stance, 0 in the air).
    pub stance: [u8; 4],
    /// Per leg, hip, femur joint, knee and foot (world, mm); `null` where
    /// the leg has no angles.
    pub legs: [Option<[[f64; 3]; 4]>; 4],
    /// The support polygon of the stance feet on the ground (x, y, mm),
    /// counter-clockwise.
    pub support: Vec<[f64; 2]>,
    /// The centre of mass (world, mm); its projection is (x, y, 0).
    pub com: [f64; 3],
    /// The body origin (world, mm) and its yaw (°).
    pub body: [f64; 4],
    /// The static stability margin (mm).
    pub margin: f64,
}

/// `v` rounded to 0.1.
fn r1(v: f64) -> f64 {
    let r = (v * 10.0).round() / 10.0;
    // No "-0" in the page.
    if r == 0.0 { 0.0 } else { r }
}

fn p3(p: &Point3<f64>) -> [f64; 3] {
    [r1(p.x), r1(p.y), r1(p.z)]
}

impl ViewGait {
    /// The view of `table` on `robot`.
    pub fn of(robot: &Robot, table: &GaitTable) -> ViewGait {
        let com_body = robot.body.com_body_mm;
        ViewGait {
            name: table.gait_name.clone(),
            period_ms: table.frame_period_ms,
            body_mm: [r1(robot.body.length_mm), r1(robot.body.width_mm)],
            frames: table
                .frames
                .iter()
                .map(|f| {
                    let world_from_body = |p: &Point3<f64>| -> Point3<f64> {
                        let r = Rotation3::from_axis_angle(&Vector3::z_axis(), f.body_yaw_rad);
                        f.body_world_mm + r * p.coords
                    };
                    let stance_feet: Vec<nalgebra::Point2<f64>> = (0..4)
                        .filter(|&i| f.stance[i])
                        .map(|i| f.feet_world_mm[i].xy())
                        .collect();
                    ViewFrame {
                        phase: f.phase.name(),
                        swing: f.swing_leg.map_or(0, |l| l.number()),
                        stance: f.stance.map(u8::from),
                        legs: f
                            .skeleton_body_mm
                            .map(|s| s.map(|pts| pts.map(|p| p3(&world_from_body(&p))))),
                        support: support_polygon(&stance_feet)
                            .iter()
                            .map(|p| [r1(p.x), r1(p.y)])
                            .collect(),
                        com: p3(&world_from_body(&com_body)),
                        body: [
                            r1(f.body_world_mm.x),
                            r1(f.body_world_mm.y),
                            r1(f.body_world_mm.z),
                            r1(rad_to_deg(f.body_yaw_rad)),
                        ],
                        margin: r1(f.stability_margin_mm),
                    }
                })
                .collect(),
        }
    }
}
