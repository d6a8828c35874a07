//! The fully resolved robot as a serialisable document.
//!
//! Field names and units are those of the robot file (docs/robot-format.md),
//! with every leg written out in full (no template), so the JSON that
//! `spider-ik check-robot --format json` prints, and the YAML that
//! `spider-ik calibrate --write` saves, load back as a robot file.
//!
//! The robot exists in three shapes, each for one job: the `Raw*` types of
//! [`super::load`] are the file as written (positions for error messages,
//! optional fields, the template); [`super::Robot`] is the validated,
//! resolved model the solvers use (radians, every leg in full, invariants
//! checked once); the documents here are that model back in the file's
//! units (degrees) for writing. A document type exists only where the model
//! differs from the file (angles in radians, the mount's transform); where
//! they agree, the model type itself is serialised ([`ServoCalibration`]).

use serde::Serialize;

use super::{Leg, Robot, ServoCalibration};
use crate::units::rad_to_deg;

/// The resolved robot, ready to serialise.
#[derive(Debug, Clone, Serialize)]
pub struct RobotDocument {
    /// Robot name.
    pub name: String,
    /// Free text.
    pub description: String,
    /// `up` or `down`.
    pub default_knee: &'static str,
    /// Body.
    pub body: BodyDocument,
    /// The four legs, Leg1 first.
    pub legs: Vec<LegDocument>,
    /// Sensors, when the robot file has them.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sensors: Option<SensorsDocument>,
}

/// The `sensors:` section, in the form the robot file uses: `ultrasonic`
/// for one ranger named `front`, `ultrasonics` for a list.
#[derive(Debug, Clone, Serialize)]
pub struct SensorsDocument {
    /// The one obstacle ranger.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub ultrasonic: Option<UltrasonicDocument>,
    /// The named obstacle rangers.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub ultrasonics: Option<Vec<UltrasonicDocument>>,
}

/// An ultrasonic ranger.
#[derive(Debug, Clone, Serialize)]
pub struct UltrasonicDocument {
    /// Name (lists only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    /// Body frame, mm.
    pub position_mm: [f64; 3],
    /// Degrees from +x towards +y.
    pub yaw_deg: f64,
    /// Full cone angle, degrees.
    pub beam_width_deg: f64,
    /// [min, max], cm.
    pub range_cm: [f64; 2],
}

/// Body fields.
#[derive(Debug, Clone, Serialize)]
pub struct BodyDocument {
    /// mm.
    pub length_mm: f64,
    /// mm.
    pub width_mm: f64,
    /// kg.
    pub mass_kg: f64,
    /// Body frame, mm.
    pub com_mm: [f64; 3],
}

/// One leg, fully resolved.
#[derive(Debug, Clone, Serialize)]
pub struct LegDocument {
    /// 1..=4.
    pub id: u8,
    /// Display name.
    pub name: String,
    /// Mount pose.
    pub mount: MountDocument,
    /// DH parameters per joint.
    pub dh: [DhDocument; 3],
    /// [min, max] per joint, degrees.
    pub limits_deg: [[f64; 2]; 3],
    /// °/s per joint.
    pub max_speed_deg_s: [f64; 3],
    /// mm.
    pub neutral_reach_mm: f64,
    /// Servo calibration per joint.
    pub servo: [ServoCalibration; 3],
    /// Stall torque per joint (N·m).
    pub stall_torque_nm: [f64; 3],
    /// Stiffness per joint (N·m/°).
    pub stiffness_nm_per_deg: [f64; 3],
    /// Damping per joint (N·m·s/°).
    pub damping_nm_s_per_deg: [f64; 3],
    /// Acceleration limit per joint (°/s²).
    pub max_accel_deg_s2: [f64; 3],
    /// Largest held load per joint, as a share of its stall torque.
    pub max_load_fraction: [f64; 3],
}

/// Mount pose.
#[derive(Debug, Clone, Serialize)]
pub struct MountDocument {
    /// mm.
    pub x_mm: f64,
    /// mm.
    pub y_mm: f64,
    /// mm.
    pub z_mm: f64,
    /// degrees.
    pub yaw_deg: f64,
}

/// DH parameters of one joint.
#[derive(Debug, Clone, Serialize)]
pub struct DhDocument {
    /// mm.
    pub a_mm: f64,
    /// degrees.
    pub alpha_deg: f64,
    /// mm.
    pub d_mm: f64,
    /// degrees.
    pub theta_offset_deg: f64,
}

/// Rounds a value converted from radians back to degrees so that the
/// degrees written in the file come back exactly (1e-9 ° resolution).
fn deg(rad: f64) -> f64 {
    let d = rad_to_deg(rad);
    let r = (d * 1e9).round() / 1e9;
    if r == 0.0 { 0.0 } else { r }
}

fn leg_document(leg: &Leg) -> LegDocument {
    LegDocument {
        id: leg.id.number(),
        name: leg.name.clone(),
        mount: MountDocument {
            x_mm: leg.mount.x_mm,
            y_mm: leg.mount.y_mm,
            z_mm: leg.mount.z_mm,
            yaw_deg: deg(leg.mount.yaw_rad),
        },
        dh: leg.dh.map(|j| DhDocument {
            a_mm: j.a_mm,
            alpha_deg: deg(j.alpha_rad),
            d_mm: j.d_mm,
            theta_offset_deg: deg(j.theta_offset_rad),
        }),
        limits_deg: leg.limits.map(|l| [deg(l.min_rad), deg(l.max_rad)]),
        max_speed_deg_s: leg.max_speed_deg_s,
        neutral_reach_mm: leg.neutral_reach_mm,
        servo: leg.servo,
        stall_torque_nm: leg.dynamics.map(|d| d.stall_torque_nm),
        stiffness_nm_per_deg: leg.dynamics.map(|d| d.stiffness_nm_per_deg),
        damping_nm_s_per_deg: leg.dynamics.map(|d| d.damping_nm_s_per_deg),
        max_accel_deg_s2: leg.dynamics.map(|d| d.max_accel_deg_s2),
        max_load_fraction: leg.dynamics.map(|d| d.max_load_fraction),
    }
}

impl Robot {
    /// The resolved robot in the robot-file layout (every leg in full).
    pub fn document(&self) -> RobotDocument {
        RobotDocument {
            name: self.name.clone(),
            description: self.description.clone(),
            default_knee: self.default_knee.name(),
            body: BodyDocument {
                length_mm: self.body.length_mm,
                width_mm: self.body.width_mm,
                mass_kg: self.body.mass_kg,
                com_mm: [
                    self.body.com_body_mm.x,
                    self.body.com_body_mm.y,
                    self.body.com_body_mm.z,
                ],
            },
            legs: self.legs.iter().map(leg_document).collect(),
            sensors: sensors_document(&self.sensors.ultrasonic),
        }
    }
}

/// The `sensors:` section of the document, `None` without rangers.
fn sensors_document(rangers: &[super::Ultrasonic]) -> Option<SensorsDocument> {
    let one = |u: &super::Ultrasonic, named: bool| UltrasonicDocument {
        name: named.then(|| u.name.clone()),
        position_mm: [
            u.position_body_mm.x,
            u.position_body_mm.y,
            u.position_body_mm.z,
        ],
        // Degrees as written (the radians round-trip to 1e-9°).
        yaw_deg: (rad_to_deg(u.yaw_rad) * 1e9).round() / 1e9,
        beam_width_deg: (rad_to_deg(u.beam_width_rad) * 1e9).round() / 1e9,
        range_cm: [u.min_range_cm, u.max_range_cm],
    };
    match rangers {
        [] => None,
        [u] if u.name == "front" => Some(SensorsDocument {
            ultrasonic: Some(one(u, false)),
            ultrasonics: None,
        }),
        list => Some(SensorsDocument {
            ultrasonic: None,
            ultrasonics: Some(list.iter().map(|u| one(u, true)).collect()),
        }),
    }
}
