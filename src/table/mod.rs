//! The gait table: the one thing that exporters, plots and the runtime
//! consume. Nothing downstream recomputes kinematics.
//!
//! A table is one cycle of frames, played in a loop. Frame `k` is commanded
//! at `k · frame_period_ms`; the pose before frame 0 (the cycle's start
//! pose) is the last frame's pose, one stride back (or, for a turning gait,
//! turned back by the turn about the turning centre). The world frame is
//! the body frame at the start of the cycle, shifted down to the ground;
//! feet in stance stand at world z = 0. A straight gait's body never turns;
//! a turning gait's yaw is in every frame.

use nalgebra::{Point3, Vector2};
use serde::{Deserialize, Serialize};
use spider_table::FrameRecord;

use crate::gait::PushStyle;
use crate::gait::turn::{CycleTurn, rotated_about};
use crate::kinematics::JointAngles;
use crate::robot::{Knee, LegId, Robot};
use crate::units::rad_to_deg;

/// What a frame belongs to: sway, lift, carry, place or push (the phase
/// codes of the binary table's frame records).
pub use spider_table::Phase;

/// One frame of the table.
#[derive(Debug, Clone, PartialEq)]
pub struct TableFrame {
    /// 0-based position in the cycle.
    pub index: usize,
    /// Time from the start of the cycle (ms).
    pub time_ms: f64,
    /// Phase.
    pub phase: Phase,
    /// The swinging leg (lift, carry, place), else `None`.
    pub swing_leg: Option<LegId>,
    /// Feet in stance, Leg1 first.
    pub stance: [bool; 4],
    /// Body origin in the world frame (mm).
    pub body_world_mm: Point3<f64>,
    /// Body yaw in the world frame (rad, counter-clockwise from above): 0
    /// except in turning gaits.
    pub body_yaw_rad: f64,
    /// Feet in the body frame (mm), Leg1 first.
    pub feet_body_mm: [Point3<f64>; 4],
    /// Feet in the world frame (mm), Leg1 first.
    pub feet_world_mm: [Point3<f64>; 4],
    /// Joint angles q1, q2, q3 (rad) per leg from IK of `feet_body_mm`;
    /// `None` where the foot is out of reach (the gait then fails its check).
    /// With sag compensation, the commanded angles: IK plus
    /// `sag_offset_rad`.
    pub joints_rad: [Option<JointAngles>; 4],
    /// What sag compensation ([`crate::gait::sag`]) added to each planned
    /// angle (rad); `None` for a frame planned without it.
    pub sag_offset_rad: Option<[JointAngles; 4]>,
    /// Static stability margin of the CoM over the stance feet (mm).
    pub stability_margin_mm: f64,
    /// Per leg, the hip (coxa axis), femur joint, knee and foot in the body
    /// frame (mm), from FK of the planned angles, for drawings; `None` where the
    /// leg has no angles. Not part of the JSON document.
    pub skeleton_body_mm: [Option<[Point3<f64>; 4]>; 4],
}

impl TableFrame {
    /// The planned pose: the angles less any sag offset, per leg.
    pub fn planned_rad(&self) -> [Option<JointAngles>; 4] {
        TableFrame::planned(&self.joints_rad, self.sag_offset_rad.as_ref())
    }

    fn planned(
        joints_rad: &[Option<JointAngles>; 4],
        offset_rad: Option<&[JointAngles; 4]>,
    ) -> [Option<JointAngles>; 4] {
        let mut q = *joints_rad;
        if let Some(o) = offset_rad {
            for (leg, o) in q.iter_mut().zip(o) {
                if let Some(leg) = leg {
                    for (a, d) in leg.iter_mut().zip(o) {
                        *a -= d;
                    }
                }
            }
        }
        q
    }
}

/// A leg's reachable segment along the travel axis, the part the stride may
/// use, and the stroke it does use (all body frame, mm).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LegReach {
    /// The leg.
    pub leg: LegId,
    /// The neutral foot position the segment passes through.
    pub neutral_body_mm: Point3<f64>,
    /// Start of the reachable segment (the end against the travel direction).
    pub segment_start_mm: Point3<f64>,
    /// End of the reachable segment (the end along the travel direction).
    pub segment_end_mm: Point3<f64>,
    /// Start of the reach-fraction part on the leg's outer side.
    pub used_start_mm: Point3<f64>,
    /// End of that part.
    pub used_end_mm: Point3<f64>,
    /// Where the foot touches down (front of the stroke along the travel
    /// direction).
    pub stroke_front_mm: Point3<f64>,
    /// Where the foot lifts off (back of the stroke).
    pub stroke_back_mm: Point3<f64>,
    /// Which part of the segment (or arc) the stroke uses.
    pub used_part: UsedPart,
}

/// Which part of a leg's reach segment (or reach arc) the stride may use
/// (docs/gaits.md: the paper's ¾ rule, and its form for turns).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum UsedPart {
    /// The part at the segment's end (along the travel direction): the leg
    /// lies ahead of the body centre.
    Leading,
    /// The part at its start: the leg lies behind the body centre.
    Trailing,
    /// The middle of a reach arc whose leg is level with the body centre in
    /// the direction of the turn (every leg of a turn about the body
    /// centre).
    Middle,
}

impl UsedPart {
    /// `leading`, `trailing` or `middle`.
    pub fn name(self) -> &'static str {
        match self {
            UsedPart::Leading => "leading",
            UsedPart::Trailing => "trailing",
            UsedPart::Middle => "middle",
        }
    }
}

/// A planned gait cycle.
#[derive(Debug, Clone, PartialEq)]
pub struct GaitTable {
    /// Robot name.
    pub robot_name: String,
    /// Gait name.
    pub gait_name: String,
    /// Named travel direction, if any.
    pub direction_name: Option<String>,
    /// Travel direction (unit, body frame).
    pub direction_body: Vector2<f64>,
    /// Swing order.
    pub swing_order: [LegId; 4],
    /// Reach fraction used.
    pub reach_fraction: f64,
    /// Clearance kept from both segment ends before the fraction (mm).
    pub reach_clearance_mm: f64,
    /// Stride: body advance per cycle and every swing's foot travel (mm).
    pub stride_mm: f64,
    /// Body-frame z of the stance feet (mm).
    pub stance_height_mm: f64,
    /// Swing lift height (mm).
    pub lift_height_mm: f64,
    /// Push style.
    pub push: PushStyle,
    /// Whether body sway was planned.
    pub sway: bool,
    /// Knee branch of every IK solution.
    pub knee: Knee,
    /// Cycle time (ms).
    pub cycle_time_ms: f64,
    /// Time between frames (ms).
    pub frame_period_ms: f64,
    /// Required minimum stability margin (mm).
    pub required_margin_mm: f64,
    /// Largest allowed joint step between frames (°).
    pub max_joint_step_deg: f64,
    /// Smallest acceptable swing clearance under servo sag (mm; the gait's
    /// `min_swing_clearance_mm`). Not in the table document: a table read
    /// back from JSON is checked against the default.
    pub min_swing_clearance_mm: f64,
    /// Per leg, Leg1 first.
    pub reach: [LegReach; 4],
    /// The frames of one cycle.
    pub frames: Vec<TableFrame>,
    /// What the planner could not do (e.g. sway short of the margin).
    pub notes: Vec<String>,
    /// The turn per cycle of a turning gait; `None` for a straight one.
    pub turn: Option<CycleTurn>,
}

impl GaitTable {
    /// The body's turn per cycle (rad, positive to the left): 0 for a
    /// straight gait.
    pub fn turn_rad(&self) -> f64 {
        self.turn.map_or(0.0, |t| t.angle_rad)
    }

    /// Turning rate (°/s): 0 for a straight gait.
    pub fn turn_rate_deg_s(&self) -> f64 {
        rad_to_deg(self.turn_rad()) / (self.cycle_time_ms / 1000.0)
    }

    /// Where the turning centre stands in the world during the cycle's
    /// pushes (mm): in the body frame of the cycle's last frame, which
    /// ends the last push (sways move the body off it, not the pushes).
    /// `None` for a straight gait.
    pub fn turn_centre_world_mm(&self) -> Option<nalgebra::Point2<f64>> {
        let (t, last) = (self.turn?, self.frames.last()?);
        Some(t.centre_world_mm(&last.body_world_mm, last.body_yaw_rad))
    }

    /// `p` (world) moved by the cycle's motion `cycles` times (negative for
    /// back): a stride along the direction per cycle, or the turn about the
    /// turning centre ([`GaitTable::turn_centre_world_mm`]).
    pub fn point_cycles_on(&self, p: &Point3<f64>, cycles: f64) -> Point3<f64> {
        match (self.turn, self.turn_centre_world_mm()) {
            (Some(t), Some(c)) => rotated_about(p, &c, t.angle_rad * cycles),
            _ => {
                let d = self.direction_body * (self.stride_mm * cycles);
                p + nalgebra::Vector3::new(d.x, d.y, 0.0)
            }
        }
    }

    /// `f` moved by the cycle's motion `cycles` times (negative for back),
    /// as [`GaitTable::point_cycles_on`] moves a point.
    pub fn frame_cycles_on(&self, f: &TableFrame, cycles: f64) -> TableFrame {
        let mut g = f.clone();
        match (self.turn, self.turn_centre_world_mm()) {
            (None, _) | (_, None) => {
                let d = self.direction_body * (self.stride_mm * cycles);
                let offset = nalgebra::Vector3::new(d.x, d.y, 0.0);
                g.body_world_mm += offset;
                for p in &mut g.feet_world_mm {
                    *p += offset;
                }
            }
            (Some(t), Some(c)) => {
                let a = t.angle_rad * cycles;
                g.body_world_mm = rotated_about(&f.body_world_mm, &c, a);
                g.body_yaw_rad += a;
                for p in &mut g.feet_world_mm {
                    *p = rotated_about(p, &c, a);
                }
            }
        }
        g
    }

    /// The smallest stability margin and the frame where it occurs.
    pub fn min_margin(&self) -> (f64, usize) {
        self.frames
            .iter()
            .map(|f| (f.stability_margin_mm, f.index))
            .fold((f64::INFINITY, 0), |a, b| if b.0 < a.0 { b } else { a })
    }

    /// Body origin at the start pose (the pose before frame 0): the last
    /// frame's body, one stride back along the travel direction.
    pub fn start_body_world_mm(&self) -> Point3<f64> {
        if let (Some(_), Some(last)) = (self.turn, self.frames.last()) {
            return self.frame_cycles_on(last, -1.0).body_world_mm;
        }
        let last = self
            .frames
            .last()
            .map(|f| f.body_world_mm)
            .unwrap_or_else(Point3::origin);
        let d = self.direction_body * self.stride_mm;
        last - nalgebra::Vector3::new(d.x, d.y, 0.0)
    }

    /// The binary table's record of every frame: stance, phase, swing leg,
    /// the body relative to the start pose in micrometres along the start
    /// pose's axes and, for a turning gait, its yaw relative to the start
    /// pose in µrad.
    pub fn frame_records(&self) -> Vec<FrameRecord> {
        let start = self.start_body_world_mm();
        // A straight gait's body never turns: its records are exactly the
        // world offsets (no rotation, not even by zero).
        let start_yaw_rad = match (self.turn, self.frames.last()) {
            (Some(_), Some(last)) => Some(self.frame_cycles_on(last, -1.0).body_yaw_rad),
            _ => None,
        };
        self.frames
            .iter()
            .map(|f| {
                let mut rel = (f.body_world_mm - start) * 1000.0;
                let mut yaw_urad = 0;
                if let Some(s) = start_yaw_rad {
                    rel = nalgebra::Rotation3::from_axis_angle(&nalgebra::Vector3::z_axis(), -s)
                        * rel;
                    yaw_urad = ((f.body_yaw_rad - s) * 1e6).round() as i32;
                }
                FrameRecord {
                    stance_mask: (0..4).filter(|&i| f.stance[i]).fold(0u8, |m, i| m | 1 << i),
                    phase: f.phase.code(),
                    swing_leg: f.swing_leg.map_or(0, |l| l.number()),
                    body_um: [rel.x, rel.y, rel.z].map(|v| v.round() as i32),
                    yaw_urad,
                }
            })
            .collect()
    }

    /// Average body speed (mm/s).
    pub fn speed_mm_s(&self) -> f64 {
        self.stride_mm / (self.cycle_time_ms / 1000.0)
    }

    /// The document printed by `spider-gait generate --format json`
    /// (docs/gait-format.md).
    pub fn document(&self) -> TableDocument {
        let p3 = |p: &Point3<f64>| [p.x, p.y, p.z];
        let (min_margin, min_frame) = self.min_margin();
        TableDocument {
            format: "spider-kit gait table".to_string(),
            version: 1,
            robot: self.robot_name.clone(),
            gait: self.gait_name.clone(),
            units: DocumentUnits {
                length: "mm".to_string(),
                angle: "deg".to_string(),
                time: "ms".to_string(),
            },
            direction: self.direction_name.clone(),
            direction_body: [self.direction_body.x, self.direction_body.y],
            swing_order: self.swing_order.map(|l| l.number()),
            reach_fraction: self.reach_fraction,
            reach_clearance_mm: self.reach_clearance_mm,
            stride_mm: self.stride_mm,
            stance_height_mm: self.stance_height_mm,
            lift_height_mm: self.lift_height_mm,
            push: self.push.name().to_string(),
            sway: self.sway,
            knee: self.knee.name().to_string(),
            cycle_time_ms: self.cycle_time_ms,
            frame_period_ms: self.frame_period_ms,
            frame_count: self.frames.len(),
            speed_mm_s: self.speed_mm_s(),
            turn: self.turn.map(|t| TurnDocument {
                centre_body_mm: [t.centre_body_mm.x, t.centre_body_mm.y],
                deg_per_cycle: rad_to_deg(t.angle_rad),
                deg_per_s: self.turn_rate_deg_s(),
            }),
            required_margin_mm: self.required_margin_mm,
            max_joint_step_deg: self.max_joint_step_deg,
            min_stability_margin_mm: min_margin,
            min_stability_margin_frame: min_frame,
            joint_order: LegId::ALL
                .iter()
                .flat_map(|l| (1..=3).map(move |j| l.joint_name(j)))
                .collect(),
            reach: self
                .reach
                .iter()
                .map(|r| ReachDocument {
                    leg: r.leg.number(),
                    neutral_mm: p3(&r.neutral_body_mm),
                    segment: [p3(&r.segment_start_mm), p3(&r.segment_end_mm)],
                    used: [p3(&r.used_start_mm), p3(&r.used_end_mm)],
                    stroke: [p3(&r.stroke_back_mm), p3(&r.stroke_front_mm)],
                })
                .collect(),
            notes: self.notes.clone(),
            frames: self
                .frames
                .iter()
                .map(|f| FrameDocument {
                    index: f.index,
                    time_ms: f.time_ms,
                    phase: f.phase.name().to_string(),
                    swing_leg: f.swing_leg.map(|l| l.number()),
                    stance: f.stance,
                    body_world_mm: p3(&f.body_world_mm),
                    body_yaw_deg: self.turn.map(|_| rad_to_deg(f.body_yaw_rad)),
                    feet_body_mm: f.feet_body_mm.map(|p| p3(&p)),
                    feet_world_mm: f.feet_world_mm.map(|p| p3(&p)),
                    joints_deg: f.joints_rad.map(|q| q.map(|q| q.map(rad_to_deg))),
                    sag_offset_deg: f.sag_offset_rad.map(|o| o.map(|q| q.map(rad_to_deg))),
                    stability_margin_mm: f.stability_margin_mm,
                    pwm_us: None,
                })
                .collect(),
        }
    }
}

/// Why a table document cannot be read back as a table.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{0}")]
pub struct DocumentError(pub String);

impl GaitTable {
    /// The table a document describes: the inverse of [`GaitTable::document`]
    /// (a table from `spider-gait generate --format json` or an exported
    /// JSON, perhaps edited), so that it can be checked. The skeletons for
    /// drawings are recomputed from the angles by FK.
    pub fn from_document(doc: &TableDocument, robot: &Robot) -> Result<GaitTable, DocumentError> {
        let bad = |what: String| DocumentError(what);
        let leg = |n: u8| LegId::from_number(n).ok_or_else(|| bad(format!("leg {n} is not 1..4")));
        let p3 = |p: &[f64; 3]| Point3::new(p[0], p[1], p[2]);
        let swing_order = [
            leg(doc.swing_order[0])?,
            leg(doc.swing_order[1])?,
            leg(doc.swing_order[2])?,
            leg(doc.swing_order[3])?,
        ];
        let direction_body = Vector2::new(doc.direction_body[0], doc.direction_body[1]);
        if doc.reach.len() != 4 {
            return Err(bad(format!("{} reach entries, not 4", doc.reach.len())));
        }
        let mut reach = Vec::with_capacity(4);
        for r in &doc.reach {
            let neutral = p3(&r.neutral_mm);
            reach.push(LegReach {
                leg: leg(r.leg)?,
                neutral_body_mm: neutral,
                segment_start_mm: p3(&r.segment[0]),
                segment_end_mm: p3(&r.segment[1]),
                used_start_mm: p3(&r.used[0]),
                used_end_mm: p3(&r.used[1]),
                stroke_back_mm: p3(&r.stroke[0]),
                stroke_front_mm: p3(&r.stroke[1]),
                used_part: match &doc.turn {
                    None if neutral.coords.xy().dot(&direction_body) >= 0.0 => UsedPart::Leading,
                    None => UsedPart::Trailing,
                    Some(t) => crate::gait::turn::arc_used_part(
                        &neutral,
                        &nalgebra::Point2::new(t.centre_body_mm[0], t.centre_body_mm[1]),
                        t.deg_per_cycle.signum(),
                    ),
                },
            });
        }
        let reach: [LegReach; 4] = [reach[0], reach[1], reach[2], reach[3]];
        let frames = doc
            .frames
            .iter()
            .map(|f| frame_from_document(f, robot))
            .collect::<Result<Vec<_>, _>>()?;
        Ok(GaitTable {
            robot_name: doc.robot.clone(),
            gait_name: doc.gait.clone(),
            direction_name: doc.direction.clone(),
            direction_body,
            swing_order,
            reach_fraction: doc.reach_fraction,
            reach_clearance_mm: doc.reach_clearance_mm,
            stride_mm: doc.stride_mm,
            stance_height_mm: doc.stance_height_mm,
            lift_height_mm: doc.lift_height_mm,
            push: match doc.push.as_str() {
                "single" => PushStyle::Single,
                "shared" => PushStyle::Shared,
                other => return Err(bad(format!("push '{other}' is not single or shared"))),
            },
            sway: doc.sway,
            knee: match doc.knee.as_str() {
                "up" => Knee::Up,
                "down" => Knee::Down,
                other => return Err(bad(format!("knee '{other}' is not up or down"))),
            },
            cycle_time_ms: doc.cycle_time_ms,
            frame_period_ms: doc.frame_period_ms,
            required_margin_mm: doc.required_margin_mm,
            max_joint_step_deg: doc.max_joint_step_deg,
            min_swing_clearance_mm: crate::gait::DEFAULT_MIN_SWING_CLEARANCE_MM,
            reach,
            frames,
            notes: doc.notes.clone(),
            turn: doc.turn.as_ref().map(|t| CycleTurn {
                centre_body_mm: nalgebra::Point2::new(t.centre_body_mm[0], t.centre_body_mm[1]),
                angle_rad: crate::units::deg_to_rad(t.deg_per_cycle),
            }),
        })
    }
}

/// One frame of a document.
fn frame_from_document(f: &FrameDocument, robot: &Robot) -> Result<TableFrame, DocumentError> {
    let p3 = |p: &[f64; 3]| Point3::new(p[0], p[1], p[2]);
    let phase = Phase::ALL
        .into_iter()
        .find(|p| p.name() == f.phase)
        .ok_or_else(|| {
            DocumentError(format!("frame {}: phase '{}' is unknown", f.index, f.phase))
        })?;
    let swing_leg = match f.swing_leg {
        None => None,
        Some(n) => Some(LegId::from_number(n).ok_or_else(|| {
            DocumentError(format!("frame {}: swing leg {n} is not 1..4", f.index))
        })?),
    };
    let joints_rad = f
        .joints_deg
        .map(|q| q.map(|q| q.map(crate::units::deg_to_rad)));
    let sag_offset_rad = f
        .sag_offset_deg
        .map(|o| o.map(|q| q.map(crate::units::deg_to_rad)));
    let planned = TableFrame::planned(&joints_rad, sag_offset_rad.as_ref());
    let skeleton_body_mm = LegId::ALL.map(|leg| {
        let l = robot.leg(leg);
        planned[leg.index()].map(|q| {
            let [t1, t2, t3] = crate::kinematics::joint_frames_leg(l, &q);
            let at = |t: &nalgebra::Matrix4<f64>| {
                l.body_from_leg_point(&Point3::new(t[(0, 3)], t[(1, 3)], t[(2, 3)]))
            };
            [
                l.body_from_leg_point(&Point3::origin()),
                at(&t1),
                at(&t2),
                at(&t3),
            ]
        })
    });
    Ok(TableFrame {
        index: f.index,
        time_ms: f.time_ms,
        phase,
        swing_leg,
        stance: f.stance,
        body_world_mm: p3(&f.body_world_mm),
        body_yaw_rad: f.body_yaw_deg.map_or(0.0, crate::units::deg_to_rad),
        feet_body_mm: f.feet_body_mm.map(|p| p3(&p)),
        feet_world_mm: f.feet_world_mm.map(|p| p3(&p)),
        joints_rad,
        sag_offset_rad,
        stability_margin_mm: f.stability_margin_mm,
        skeleton_body_mm,
    })
}

/// The units of a table document's numbers.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DocumentUnits {
    /// `mm`.
    pub length: String,
    /// `deg`.
    pub angle: String,
    /// `ms`.
    pub time: String,
}

/// The JSON gait table (docs/gait-format.md).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TableDocument {
    /// Always `spider-kit gait table`.
    pub format: String,
    /// Document version (1).
    pub version: u32,
    /// Robot name.
    pub robot: String,
    /// Gait name.
    pub gait: String,
    /// Units of every number.
    pub units: DocumentUnits,
    /// Named direction or null.
    pub direction: Option<String>,
    /// Unit travel vector in the body x–y plane.
    pub direction_body: [f64; 2],
    /// Leg numbers in swing order.
    pub swing_order: [u8; 4],
    /// Fraction of each reach segment used.
    pub reach_fraction: f64,
    /// Clearance from the segment ends (mm).
    pub reach_clearance_mm: f64,
    /// Stride (mm).
    pub stride_mm: f64,
    /// Body-frame z of the feet in stance (mm).
    pub stance_height_mm: f64,
    /// Swing lift (mm).
    pub lift_height_mm: f64,
    /// `single` or `shared`.
    pub push: String,
    /// Whether the body sways.
    pub sway: bool,
    /// `up` or `down`.
    pub knee: String,
    /// Cycle time (ms).
    pub cycle_time_ms: f64,
    /// Frame period (ms).
    pub frame_period_ms: f64,
    /// Number of frames.
    pub frame_count: usize,
    /// Body speed (mm/s).
    pub speed_mm_s: f64,
    /// The turn of a turning gait: only in its tables.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub turn: Option<TurnDocument>,
    /// Required margin (mm).
    pub required_margin_mm: f64,
    /// Largest allowed joint change between consecutive frames (°).
    pub max_joint_step_deg: f64,
    /// Smallest margin over the cycle (mm).
    pub min_stability_margin_mm: f64,
    /// Frame of the smallest margin.
    pub min_stability_margin_frame: usize,
    /// `L11` … `L43`: the order of joints in exported rows.
    pub joint_order: Vec<String>,
    /// Per leg: reach segment, used part, stroke.
    pub reach: Vec<ReachDocument>,
    /// Planner notes.
    pub notes: Vec<String>,
    /// The frames.
    pub frames: Vec<FrameDocument>,
}

/// A turning gait's turn in a table document.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TurnDocument {
    /// The turning centre in the body frame (mm).
    pub centre_body_mm: [f64; 2],
    /// The body's rotation per cycle (°, positive to the left).
    pub deg_per_cycle: f64,
    /// The turning rate (°/s).
    pub deg_per_s: f64,
}

/// A leg's reach in a table document (body frame, mm; [start, end]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ReachDocument {
    /// Leg number.
    pub leg: u8,
    /// Neutral foot.
    pub neutral_mm: [f64; 3],
    /// Reachable segment [start, end] (end along the travel direction).
    pub segment: [[f64; 3]; 2],
    /// Reach-fraction part in use [start, end].
    pub used: [[f64; 3]; 2],
    /// The stroke [lift-off, touch-down].
    pub stroke: [[f64; 3]; 2],
}

/// One frame in a table document.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FrameDocument {
    /// 0-based index.
    pub index: usize,
    /// Time (ms).
    pub time_ms: f64,
    /// `sway`, `lift`, `carry`, `place` or `push`.
    pub phase: String,
    /// Swinging leg number or null.
    pub swing_leg: Option<u8>,
    /// Stance flags, Leg1 first.
    pub stance: [bool; 4],
    /// Body origin (world, mm).
    pub body_world_mm: [f64; 3],
    /// Body yaw (world, °): only in tables of turning gaits.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub body_yaw_deg: Option<f64>,
    /// Feet (body frame, mm).
    pub feet_body_mm: [[f64; 3]; 4],
    /// Feet (world frame, mm).
    pub feet_world_mm: [[f64; 3]; 4],
    /// Joint angles (deg) per leg; null where out of reach. With sag
    /// compensation, the commanded angles: IK of the feet plus
    /// `sag_offset_deg`.
    pub joints_deg: [Option<[f64; 3]>; 4],
    /// What sag compensation added to each angle (deg): only in tables of
    /// gaits planned with `sag_compensation: true`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sag_offset_deg: Option<[[f64; 3]; 4]>,
    /// Static stability margin (mm).
    pub stability_margin_mm: f64,
    /// Servo pulses (µs) per leg and joint: only in exported JSON tables.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pwm_us: Option<[[u16; 3]; 4]>,
}

#[cfg(test)]
mod tests {
    use nalgebra::{Point2, Rotation2, Vector3};

    use super::*;
    use crate::test_support::{planned, shipped_robot};

    fn forward_and_turn() -> (Robot, GaitTable, GaitTable) {
        let robot = shipped_robot();
        let forward = planned(&robot, "forward");
        let turn = planned(&robot, "turn-left");
        assert!(forward.turn.is_none() && turn.turn.is_some());
        (robot, forward, turn)
    }

    /// The shipped turn with its centre moved off the body, 300 mm to the
    /// left: a curve, so that turning moves the body as well as the feet
    /// (geometry only; not a table the planner would make).
    fn curved(turn: &GaitTable) -> GaitTable {
        let mut t = turn.clone();
        t.turn.as_mut().unwrap().centre_body_mm = Point2::new(0.0, 300.0);
        t
    }

    fn close(a: &Point3<f64>, b: &Point3<f64>, tol: f64) -> bool {
        (a - b).norm() <= tol
    }

    /// The planned pose is the commanded one less the sag offset, leg by
    /// leg and joint by joint; legs without angles stay without.
    #[test]
    fn the_planned_pose_takes_the_sag_offset_off_each_angle() {
        let joints = [Some([1.0, 2.0, 3.0]), None, Some([-1.0, 0.5, 0.0]), None];
        let offset = [[0.1, 0.2, 0.3], [9.0; 3], [0.25, -0.5, 1.0], [9.0; 3]];
        let q = TableFrame::planned(&joints, Some(&offset));
        let [Some(a), None, Some(b), None] = q else {
            panic!("{q:?}");
        };
        for (x, y) in a.iter().zip([0.9, 1.8, 2.7]) {
            assert!((x - y).abs() < 1e-15, "{a:?}");
        }
        assert_eq!(b, [-1.25, 1.0, -1.0]);
        assert_eq!(TableFrame::planned(&joints, None), joints);

        let (_, forward, _) = forward_and_turn();
        let f = &forward.frames[10];
        let (q, o) = (f.planned_rad(), f.sag_offset_rad.unwrap());
        for leg in 0..4 {
            let (q, c) = (q[leg].unwrap(), f.joints_rad[leg].unwrap());
            for j in 0..3 {
                assert!((q[j] + o[leg][j] - c[j]).abs() < 1e-15);
            }
            assert!(o[leg].iter().any(|d| d.abs() > 1e-4), "{o:?}");
        }
    }

    #[test]
    fn used_parts_are_named() {
        let names = [UsedPart::Leading, UsedPart::Trailing, UsedPart::Middle].map(UsedPart::name);
        assert_eq!(names, ["leading", "trailing", "middle"]);
    }

    /// The turn and the speeds, from the table's own figures: a straight
    /// gait turns by nothing; the shipped turn by its 30° a cycle.
    #[test]
    fn turn_and_speeds_follow_from_the_cycle() {
        let (_, forward, turn) = forward_and_turn();
        assert_eq!(forward.turn_rad(), 0.0);
        assert_eq!(forward.turn_rate_deg_s(), 0.0);
        let seconds = turn.cycle_time_ms / 1000.0;
        assert!((turn.turn_rad() - 30f64.to_radians()).abs() < 1e-12);
        assert!((turn.turn_rate_deg_s() - 30.0 / seconds).abs() < 1e-9);
        let seconds = forward.cycle_time_ms / 1000.0;
        assert!(forward.stride_mm > 10.0 && seconds > 0.1);
        assert!((forward.speed_mm_s() - forward.stride_mm / seconds).abs() < 1e-12);
    }

    /// The turning centre in the world: the body-frame centre placed by the
    /// last frame's body and yaw; none for a straight gait.
    #[test]
    fn the_turning_centre_stands_where_the_last_frame_puts_it() {
        let (_, forward, turn) = forward_and_turn();
        assert_eq!(forward.turn_centre_world_mm(), None);
        let last = turn.frames.last().unwrap();
        let c = turn.turn.unwrap().centre_body_mm;
        let expected = last.body_world_mm.xy() + Rotation2::new(last.body_yaw_rad) * c.coords;
        let got = turn.turn_centre_world_mm().unwrap();
        assert!((got - expected).norm() < 1e-12, "{got} {expected}");
        assert!(last.body_yaw_rad.abs() > 0.1);
        let mut empty = turn.clone();
        empty.frames.clear();
        assert_eq!(empty.turn_centre_world_mm(), None);
    }

    /// Moving a point by whole and part cycles: a stride along the
    /// direction per cycle, or the turn about the centre.
    #[test]
    fn points_move_by_the_stride_or_the_turn_per_cycle() {
        let (_, forward, turn) = forward_and_turn();
        let p = Point3::new(30.0, -40.0, 5.0);
        let d = forward.direction_body * forward.stride_mm;
        for cycles in [1.0, -1.0, 2.5] {
            let q = forward.point_cycles_on(&p, cycles);
            let expected = p + Vector3::new(d.x, d.y, 0.0) * cycles;
            assert!(close(&q, &expected, 1e-12), "{q} {expected}");
        }
        let c: Point2<f64> = turn.turn_centre_world_mm().unwrap();
        let a = turn.turn_rad();
        for cycles in [1.0, -1.0, 2.5] {
            let q = turn.point_cycles_on(&p, cycles);
            let v = Rotation2::new(a * cycles) * (p.xy() - c);
            assert!(
                close(&q, &Point3::new(c.x + v.x, c.y + v.y, 5.0), 1e-9),
                "{q}"
            );
        }
    }

    /// A frame moved by cycles keeps its body-frame feet and angles; its
    /// body and world feet move as points do, its yaw by the turn. And one
    /// cycle back from the last frame is the start pose: a foot in stance
    /// at both ends of the cycle stands where it stood (no slip across the
    /// loop).
    #[test]
    fn frames_move_by_cycles_and_the_loop_closes() {
        let (_, forward, turn) = forward_and_turn();
        let curve = curved(&turn);
        for table in [&forward, &turn, &curve] {
            let last = table.frames.last().unwrap();
            for cycles in [1.0, -1.0, 0.5] {
                let g = table.frame_cycles_on(last, cycles);
                let moved = table.point_cycles_on(&last.body_world_mm, cycles);
                assert!(close(&g.body_world_mm, &moved, 1e-9));
                for (p, q) in g.feet_world_mm.iter().zip(&last.feet_world_mm) {
                    assert!(close(p, &table.point_cycles_on(q, cycles), 1e-9));
                }
                let yaw = last.body_yaw_rad + table.turn_rad() * cycles;
                assert!((g.body_yaw_rad - yaw).abs() < 1e-15);
                assert_eq!(g.feet_body_mm, last.feet_body_mm);
                assert_eq!(g.joints_rad, last.joints_rad);
                // The straight gait moves its body; the turn in place its feet.
                assert!(
                    (g.body_world_mm - last.body_world_mm).norm() > 1.0 || table.turn.is_some()
                );
                assert!((g.feet_world_mm[0] - last.feet_world_mm[0]).norm() > 1.0);
            }
            if std::ptr::eq(table, &curve) {
                // The curve's centre is not where the turn's feet close the loop.
                continue;
            }
            let before = table.frame_cycles_on(last, -1.0);
            let first = &table.frames[0];
            let mut shared = 0;
            for leg in 0..4 {
                if first.stance[leg] && last.stance[leg] {
                    shared += 1;
                    let (p, q) = (&before.feet_world_mm[leg], &first.feet_world_mm[leg]);
                    assert!(close(p, q, 1e-9), "{} leg {leg}: {p} {q}", table.gait_name);
                }
            }
            assert!(shared >= 3, "{}", table.gait_name);
        }
    }

    /// The smallest margin and its frame; the first of equal ones.
    #[test]
    fn the_smallest_margin_is_found_at_its_first_frame() {
        let (_, mut forward, _) = forward_and_turn();
        let (m, k) = forward.min_margin();
        let mut best = (f64::INFINITY, usize::MAX);
        for f in &forward.frames {
            if f.stability_margin_mm < best.0 {
                best = (f.stability_margin_mm, f.index);
            }
        }
        assert_eq!((m, k), best);
        assert!(k > 0 && m > 0.0);
        let n = forward.frames.len();
        for (f, v) in forward.frames.iter_mut().zip([5.0, 3.0, 7.0, 3.0]) {
            f.stability_margin_mm = v;
        }
        forward.frames.truncate(4);
        assert_eq!(forward.min_margin(), (3.0, 1));
        assert!(n > 4);
        forward.frames.clear();
        assert_eq!(forward.min_margin(), (f64::INFINITY, 0));
    }

    /// The start pose's body: the last frame's, one cycle back; for a
    /// table without frames, one stride behind the world origin.
    #[test]
    fn the_start_body_is_the_last_frame_s_one_cycle_back() {
        let (_, mut forward, turn) = forward_and_turn();
        let curve = curved(&turn);
        for table in [&forward, &turn, &curve] {
            let last = table.frames.last().unwrap();
            let back = table.frame_cycles_on(last, -1.0).body_world_mm;
            assert!(close(&table.start_body_world_mm(), &back, 1e-12));
        }
        // Off the centre, the turn back moves the body (by 2·300·sin 15°).
        let last = curve.frames.last().unwrap().body_world_mm;
        let moved = (curve.start_body_world_mm() - last).norm();
        assert!(
            (moved - 600.0 * 15f64.to_radians().sin()).abs() < 1e-9,
            "{moved}"
        );
        // The world frame is the start pose's body frame on the ground.
        let start = forward.start_body_world_mm();
        assert!(start.x.abs() < 1e-9 && start.y.abs() < 1e-9, "{start}");
        forward.frames.clear();
        let d = forward.direction_body * forward.stride_mm;
        let expected = Point3::new(-d.x, -d.y, 0.0);
        assert!(close(&forward.start_body_world_mm(), &expected, 1e-12));
    }

    /// Each frame's record: its stance as a mask (Leg1 in bit 0), its phase
    /// code and swing leg, its body from the start pose in µm along the
    /// start pose's axes, and for a turn its yaw from the start's in µrad.
    #[test]
    fn frame_records_state_each_frame_from_the_start_pose() {
        let (_, forward, turn) = forward_and_turn();
        for table in [&forward, &turn] {
            let start = table.frame_cycles_on(table.frames.last().unwrap(), -1.0);
            let records = table.frame_records();
            assert_eq!(records.len(), table.frames.len());
            let mut masks = std::collections::BTreeSet::new();
            for (f, r) in table.frames.iter().zip(&records) {
                let mask: u8 = (0..4).map(|i| u8::from(f.stance[i]) << i).sum();
                assert_eq!(r.stance_mask, mask);
                masks.insert(mask);
                assert_eq!(r.phase, f.phase.code());
                assert_eq!(r.swing_leg, f.swing_leg.map_or(0, LegId::number));
                let d = f.body_world_mm - start.body_world_mm;
                let v = Rotation2::new(-start.body_yaw_rad) * d.xy();
                let um = [v.x, v.y, d.z].map(|x| (x * 1000.0).round() as i32);
                for (a, b) in r.body_um.iter().zip(um) {
                    assert!((a - b).abs() <= 1, "{} frame {}", table.gait_name, f.index);
                }
                let yaw = ((f.body_yaw_rad - start.body_yaw_rad) * 1e6).round() as i32;
                assert!((r.yaw_urad - yaw).abs() <= 1);
            }
            // All four feet down, and each of the four three-legged stances.
            assert_eq!(masks.into_iter().collect::<Vec<_>>(), [7, 11, 13, 14, 15]);
            assert!(records.iter().any(|r| r.body_um[0].abs() > 10_000));
        }
        // Records are relative to the start pose: a table moved as a whole,
        // by part of a cycle (so that its start pose turns too), has the
        // same ones.
        for table in [&forward, &turn, &curved(&turn)] {
            let mut moved = table.clone();
            for f in &mut moved.frames {
                *f = table.frame_cycles_on(f, 0.5);
            }
            let start = moved.frame_cycles_on(moved.frames.last().unwrap(), -1.0);
            assert!(table.turn.is_none() || start.body_yaw_rad.abs() > 0.2);
            for (a, b) in moved.frame_records().iter().zip(table.frame_records()) {
                assert_eq!(
                    (a.stance_mask, a.phase, a.swing_leg),
                    (b.stance_mask, b.phase, b.swing_leg)
                );
                assert!((a.yaw_urad - b.yaw_urad).abs() <= 1);
                for (x, y) in a.body_um.iter().zip(b.body_um) {
                    assert!((x - y).abs() <= 1, "{} {a:?} {b:?}", table.gait_name);
                }
            }
        }
        assert!(forward.frame_records().iter().all(|r| r.yaw_urad == 0));
        assert!(turn.frame_records().iter().any(|r| r.yaw_urad > 100_000));
    }

    /// A table read back from its document is the table, but for what the
    /// document does not carry (the swing clearance: the default) and the
    /// rounding of degrees; the skeletons are recomputed from the angles.
    #[test]
    fn a_document_reads_back_as_its_table() {
        let (robot, forward, turn) = forward_and_turn();
        for table in [&forward, &turn] {
            let doc = table.document();
            assert_eq!(doc.frame_count, table.frames.len());
            assert_eq!(doc.min_stability_margin_mm, table.min_margin().0);
            assert_eq!(doc.speed_mm_s, table.speed_mm_s());
            assert_eq!(doc.joint_order.len(), 12);
            assert_eq!(doc.joint_order[3], LegId::ALL[1].joint_name(1));
            let back = GaitTable::from_document(&doc, &robot).unwrap();
            assert_eq!(back.reach, table.reach);
            assert_eq!(back.swing_order, table.swing_order);
            assert_eq!((back.push, back.knee), (table.push, table.knee));
            assert_eq!(back.notes, table.notes);
            assert_eq!(
                back.min_swing_clearance_mm,
                crate::gait::DEFAULT_MIN_SWING_CLEARANCE_MM
            );
            match (back.turn, table.turn) {
                (None, None) => {}
                (Some(a), Some(b)) => {
                    assert_eq!(a.centre_body_mm, b.centre_body_mm);
                    assert!((a.angle_rad - b.angle_rad).abs() < 1e-15);
                }
                other => panic!("{other:?}"),
            }
            assert_eq!(back.frames.len(), table.frames.len());
            for (a, b) in back.frames.iter().zip(&table.frames) {
                assert_eq!(
                    (a.index, a.time_ms, a.phase, a.swing_leg, a.stance),
                    (b.index, b.time_ms, b.phase, b.swing_leg, b.stance)
                );
                assert_eq!(a.body_world_mm, b.body_world_mm);
                assert!((a.body_yaw_rad - b.body_yaw_rad).abs() < 1e-15);
                assert_eq!(a.feet_body_mm, b.feet_body_mm);
                assert_eq!(a.stability_margin_mm, b.stability_margin_mm);
                for leg in 0..4 {
                    let (p, q) = (a.joints_rad[leg].unwrap(), b.joints_rad[leg].unwrap());
                    assert!(p.iter().zip(q).all(|(x, y)| (x - y).abs() < 1e-14));
                    assert_eq!(a.sag_offset_rad.is_some(), b.sag_offset_rad.is_some());
                    let (s, t) = (
                        a.skeleton_body_mm[leg].unwrap(),
                        b.skeleton_body_mm[leg].unwrap(),
                    );
                    for (x, y) in s.iter().zip(&t) {
                        assert!(
                            close(x, y, 1e-9),
                            "{} frame {} leg {leg}",
                            table.gait_name,
                            a.index
                        );
                    }
                }
            }
        }
    }

    /// A document's used parts, which it does not state, follow from the
    /// neutral feet: ahead of the body centre along the travel direction
    /// leading, behind trailing; for a turn about the body centre, middle.
    #[test]
    fn a_document_s_used_parts_follow_from_its_neutral_feet() {
        let (robot, forward, turn) = forward_and_turn();
        let parts = |t: &GaitTable| t.reach.map(|r| r.used_part);
        let back = GaitTable::from_document(&forward.document(), &robot).unwrap();
        let (lead, trail) = (UsedPart::Leading, UsedPart::Trailing);
        assert_eq!(parts(&back), [lead, lead, trail, trail]);
        let back = GaitTable::from_document(&turn.document(), &robot).unwrap();
        assert_eq!(parts(&back), [UsedPart::Middle; 4]);
        let mut doc = forward.document();
        doc.direction_body = [-1.0, 0.0];
        let back = GaitTable::from_document(&doc, &robot).unwrap();
        assert_eq!(parts(&back), [trail, trail, lead, lead]);
    }

    /// What a document cannot say: each refused with what is wrong.
    #[test]
    fn a_bad_document_is_refused_naming_the_value() {
        let (robot, forward, _) = forward_and_turn();
        let refused = |edit: &dyn Fn(&mut TableDocument)| {
            let mut doc = forward.document();
            edit(&mut doc);
            GaitTable::from_document(&doc, &robot).unwrap_err().0
        };
        assert_eq!(refused(&|d| d.swing_order[2] = 5), "leg 5 is not 1..4");
        assert_eq!(refused(&|d| d.reach[1].leg = 0), "leg 0 is not 1..4");
        assert_eq!(refused(&|d| d.reach.truncate(3)), "3 reach entries, not 4");
        assert_eq!(
            refused(&|d| d.push = "both".into()),
            "push 'both' is not single or shared"
        );
        assert_eq!(
            refused(&|d| d.knee = "side".into()),
            "knee 'side' is not up or down"
        );
        assert_eq!(
            refused(&|d| d.frames[7].phase = "hop".into()),
            "frame 7: phase 'hop' is unknown"
        );
        assert_eq!(
            refused(&|d| d.frames[9].swing_leg = Some(6)),
            "frame 9: swing leg 6 is not 1..4"
        );
        let mut doc = forward.document();
        doc.push = "shared".into();
        doc.knee = "down".into();
        let back = GaitTable::from_document(&doc, &robot).unwrap();
        assert_eq!((back.push, back.knee), (PushStyle::Shared, Knee::Down));
    }
}
