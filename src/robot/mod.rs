//! The immutable robot model: body, four legs, their DH chains, joint limits
//! and servo calibration.
//!
//! A [`Robot`] is built once by [`load`] from a YAML file (see
//! `docs/robot-format.md`) and never changes afterwards; every solver takes
//! `&Robot` or `&Leg`.
//!
//! Conventions (docs/conventions.md): lengths in millimetres, angles in
//! radians inside this type (degrees in the file). Body frame: x forward,
//! y left, z up, origin at the body centre. Leg frame: the DH base frame of
//! the leg, origin on the coxa axis, z up, x along the mount yaw.

pub mod document;
pub mod load;
pub mod servo;
pub mod urdf;

use std::fmt;
use std::str::FromStr;

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};

use crate::units::{Millimetres, Radians};

pub use load::{RobotError, RobotSource, load, load_file, load_str};

/// One of the four legs, numbered as in the paper's Figs. 7–10.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum LegId {
    /// Leg1, front right (joints L11, L12, L13).
    FrontRight,
    /// Leg2, front left (joints L21, L22, L23).
    FrontLeft,
    /// Leg3, back left (joints L31, L32, L33).
    BackLeft,
    /// Leg4, back right (joints L41, L42, L43).
    BackRight,
}

impl LegId {
    /// The leg named by `name` exactly (no surrounding space): `1`..`4`
    /// or `FR`, `FL`, `BL`, `BR` in any case. Case-insensitive without
    /// allocating or UTF-8 decoding, since batches parse one per row.
    pub fn from_ascii(name: &[u8]) -> Option<LegId> {
        let leg = match name {
            b"1" => LegId::FrontRight,
            b"2" => LegId::FrontLeft,
            b"3" => LegId::BackLeft,
            b"4" => LegId::BackRight,
            [a, b] => match [a.to_ascii_uppercase(), b.to_ascii_uppercase()] {
                [b'F', b'R'] => LegId::FrontRight,
                [b'F', b'L'] => LegId::FrontLeft,
                [b'B', b'L'] => LegId::BackLeft,
                [b'B', b'R'] => LegId::BackRight,
                _ => return None,
            },
            _ => return None,
        };
        Some(leg)
    }

    /// All legs in number order, Leg1 first.
    pub const ALL: [LegId; 4] = [
        LegId::FrontRight,
        LegId::FrontLeft,
        LegId::BackLeft,
        LegId::BackRight,
    ];

    /// The leg's number, 1..=4.
    pub fn number(self) -> u8 {
        self.index() as u8 + 1
    }

    /// Zero-based index (Leg1 → 0), for arrays of four.
    pub fn index(self) -> usize {
        match self {
            LegId::FrontRight => 0,
            LegId::FrontLeft => 1,
            LegId::BackLeft => 2,
            LegId::BackRight => 3,
        }
    }

    /// The leg with this number, if it is 1..=4.
    pub fn from_number(n: u8) -> Option<LegId> {
        match n {
            1 => Some(LegId::FrontRight),
            2 => Some(LegId::FrontLeft),
            3 => Some(LegId::BackLeft),
            4 => Some(LegId::BackRight),
            _ => None,
        }
    }

    /// The short name: `FR`, `FL`, `BL` or `BR`.
    pub fn short_name(self) -> &'static str {
        match self {
            LegId::FrontRight => "FR",
            LegId::FrontLeft => "FL",
            LegId::BackLeft => "BL",
            LegId::BackRight => "BR",
        }
    }

    /// True for the two front legs (Leg1, Leg2).
    pub fn is_front(self) -> bool {
        matches!(self, LegId::FrontRight | LegId::FrontLeft)
    }

    /// True for the two left legs (Leg2, Leg3).
    pub fn is_left(self) -> bool {
        matches!(self, LegId::FrontLeft | LegId::BackLeft)
    }

    /// The joint name `L{i}{j}` of joint `j` (1..=3) of this leg.
    pub fn joint_name(self, joint: usize) -> String {
        format!("L{}{}", self.number(), joint)
    }
}

impl fmt::Display for LegId {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "Leg{} ({})", self.number(), self.short_name())
    }
}

/// The text given for a leg was neither `1`..`4` nor `FR`/`FL`/`BL`/`BR`.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown leg '{0}': expected 1, 2, 3, 4 or FR, FL, BL, BR")]
pub struct ParseLegError(pub String);

impl FromStr for LegId {
    type Err = ParseLegError;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let t = s.trim();
        LegId::from_ascii(t.as_bytes()).ok_or_else(|| ParseLegError(t.to_string()))
    }
}

/// Which of the two elbow (knee) solutions of the femur–tibia pair to use.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Knee {
    /// σ·θ3 ≤ 0 (σ = sign of α1): the tibia folds down from the femur. With
    /// the foot out in front of the femur joint the knee is then above the
    /// line from femur joint to foot: the spider posture.
    #[default]
    Up,
    /// σ·θ3 ≥ 0: the tibia folds up from the femur (knee below that line).
    Down,
}

impl Knee {
    /// `up` or `down`, as in the robot file and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Knee::Up => "up",
            Knee::Down => "down",
        }
    }
}

impl fmt::Display for Knee {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// Denavit–Hartenberg parameters of one joint, in the convention of the
/// paper's eq. (1): `T = Rz(θ) · Tz(d) · Tx(a) · Rx(α)` with `θ = q + θ_offset`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DhJoint {
    /// Link length a (mm): distance between z(i−1) and z(i) along x(i).
    pub a_mm: Millimetres,
    /// Link twist α (rad): angle from z(i−1) to z(i) about x(i).
    pub alpha_rad: Radians,
    /// Link offset d (mm) along z(i−1).
    pub d_mm: Millimetres,
    /// Constant added to the joint angle q to give the DH angle θ (rad).
    pub theta_offset_rad: Radians,
}

/// The allowed range of one joint angle q (rad), inclusive.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointLimits {
    /// Lowest allowed q (rad).
    pub min_rad: Radians,
    /// Highest allowed q (rad).
    pub max_rad: Radians,
}

impl JointLimits {
    /// Slack allowed at the limits so that angles computed back from a
    /// position exactly at a limit are not rejected for rounding: 1e-9 rad.
    pub const TOLERANCE_RAD: Radians = 1e-9;

    /// True when `q_rad` lies inside the limits (with [`Self::TOLERANCE_RAD`]).
    #[inline]
    pub fn contains(&self, q_rad: Radians) -> bool {
        q_rad >= self.min_rad - Self::TOLERANCE_RAD && q_rad <= self.max_rad + Self::TOLERANCE_RAD
    }

    /// How far `q_rad` lies outside the limits (rad); 0 when inside.
    #[inline]
    pub fn excess_rad(&self, q_rad: Radians) -> Radians {
        if q_rad < self.min_rad {
            self.min_rad - q_rad
        } else if q_rad > self.max_rad {
            q_rad - self.max_rad
        } else {
            0.0
        }
    }
}

/// How one joint's angle becomes a servo pulse width.
///
/// `pulse_us = centre_us + direction · us_per_deg · q_deg`, valid only inside
/// `[min_us, max_us]`. Serialised with the robot file's field names.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct ServoCalibration {
    /// PWM output channel of this servo (unique across the robot).
    pub channel: u8,
    /// Pulse width (µs) at q = 0.
    pub centre_us: f64,
    /// Pulse width change per degree of q (µs/°), positive.
    pub us_per_deg: f64,
    /// +1 when a positive q lengthens the pulse, −1 when it shortens it.
    pub direction: i8,
    /// Shortest pulse the servo accepts (µs).
    pub min_us: f64,
    /// Longest pulse the servo accepts (µs).
    pub max_us: f64,
}

/// How a joint's servo holds and moves its load: the position-controlled
/// motor of `spider-run physics` (docs/physics.md). The speed limit is the
/// leg's `max_speed_deg_s`.
///
/// Torque on the joint: `clamp(stiffness · (setpoint − q) + damping ·
/// (setpoint speed − q̇), ±stall torque)`.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct ServoDynamics {
    /// The most torque the servo can exert (N·m): its stall torque.
    pub stall_torque_nm: f64,
    /// Torque per degree of position error (N·m/°).
    pub stiffness_nm_per_deg: f64,
    /// Torque per °/s of speed error (N·m·s/°).
    pub damping_nm_s_per_deg: f64,
    /// The highest joint acceleration the gait may ask of the servo (°/s²):
    /// the gait checks and the servo timing of the planner use it.
    pub max_accel_deg_s2: f64,
    /// The largest share of `stall_torque_nm` a gait may ask the servo to
    /// hold still, by the static loads of `gait::statics`, in (0, 1].
    pub max_load_fraction: f64,
}

impl ServoDynamics {
    /// An MG996R-class standard servo at 6 V (docs/robot-format.md): stall
    /// torque 11 kg·cm = 1.08 N·m (datasheet), rounded to 1.1 N·m; full
    /// torque at about 6.3° of error (0.1745 N·m/°, 10 N·m/rad; an estimate,
    /// datasheets do not give it); damping 0.0017 N·m·s/° (about
    /// 0.1 N·m·s/rad, near critical for the tibia's inertia); acceleration
    /// 6000 °/s² (an estimate: 300 °/s reached in 50 ms; datasheets do not
    /// give it); a held load of at most 80 % of the stall torque (a
    /// design margin: a servo holding its stall torque has no torque left
    /// to correct an error, and heats).
    pub const MG996R: ServoDynamics = ServoDynamics {
        stall_torque_nm: 1.1,
        stiffness_nm_per_deg: 0.1745,
        damping_nm_s_per_deg: 0.0017,
        max_accel_deg_s2: 6000.0,
        max_load_fraction: 0.8,
    };
}

/// Where a leg is mounted on the body: the pose of its leg frame in the body
/// frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mount {
    /// Body-frame x of the coxa axis (mm).
    pub x_mm: Millimetres,
    /// Body-frame y of the coxa axis (mm).
    pub y_mm: Millimetres,
    /// Body-frame z of the leg frame origin (mm).
    pub z_mm: Millimetres,
    /// Rotation of the leg frame about body z (rad); 0 points the leg forward.
    pub yaw_rad: Radians,
}

impl Mount {
    /// The transform that takes leg-frame coordinates to body-frame
    /// coordinates: `p_body = body_from_leg · p_leg`.
    pub fn body_from_leg(&self) -> Isometry3<f64> {
        Isometry3::from_parts(
            Translation3::new(self.x_mm, self.y_mm, self.z_mm),
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), self.yaw_rad),
        )
    }
}

/// One leg: mount, three DH joints (coxa, femur, tibia), limits, servos.
#[derive(Debug, Clone, PartialEq)]
pub struct Leg {
    /// Which leg this is.
    pub id: LegId,
    /// Display name (defaults to `FR`, `FL`, `BL`, `BR`).
    pub name: String,
    /// Pose of the leg frame in the body frame.
    pub mount: Mount,
    /// DH parameters of coxa, femur and tibia joints (eq. (1) of the paper).
    pub dh: [DhJoint; 3],
    /// Limits of q1, q2, q3.
    pub limits: [JointLimits; 3],
    /// Highest allowed joint speed per joint (°/s), used by gait checks.
    pub max_speed_deg_s: [f64; 3],
    /// Horizontal distance (mm) from the coxa axis to the neutral foot
    /// position, along the mount yaw.
    pub neutral_reach_mm: Millimetres,
    /// Servo calibration of each joint.
    pub servo: [ServoCalibration; 3],
    /// Servo torque, stiffness and damping of each joint.
    pub dynamics: [ServoDynamics; 3],
    body_from_leg: Isometry3<f64>,
}

impl Leg {
    /// Builds a leg; the loader checks the values first (see [`load`]).
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        id: LegId,
        name: String,
        mount: Mount,
        dh: [DhJoint; 3],
        limits: [JointLimits; 3],
        max_speed_deg_s: [f64; 3],
        neutral_reach_mm: Millimetres,
        servo: [ServoCalibration; 3],
    ) -> Leg {
        Leg {
            id,
            name,
            mount,
            dh,
            limits,
            max_speed_deg_s,
            neutral_reach_mm,
            servo,
            dynamics: [ServoDynamics::MG996R; 3],
            body_from_leg: mount.body_from_leg(),
        }
    }

    /// The leg with these servo dynamics (the default of [`Leg::new`] is
    /// [`ServoDynamics::MG996R`] for every joint).
    pub fn with_dynamics(mut self, dynamics: [ServoDynamics; 3]) -> Leg {
        self.dynamics = dynamics;
        self
    }

    /// Coxa length L1 = a1 (mm).
    pub fn l1_mm(&self) -> Millimetres {
        self.dh[0].a_mm
    }
    /// Femur length L2 = a2 (mm).
    pub fn l2_mm(&self) -> Millimetres {
        self.dh[1].a_mm
    }
    /// Tibia length L3 = a3 (mm).
    pub fn l3_mm(&self) -> Millimetres {
        self.dh[2].a_mm
    }

    /// Largest horizontal distance of the foot from the coxa axis:
    /// L1 + L2 + L3 (mm).
    pub fn reach_radius_mm(&self) -> Millimetres {
        self.l1_mm() + self.l2_mm() + self.l3_mm()
    }

    /// Transform from leg frame to body frame (`p_body = body_from_leg · p_leg`).
    pub fn body_from_leg(&self) -> &Isometry3<f64> {
        &self.body_from_leg
    }

    /// A body-frame point expressed in this leg's frame.
    pub fn leg_from_body_point(&self, p_body: &Point3<f64>) -> Point3<f64> {
        self.body_from_leg.inverse_transform_point(p_body)
    }

    /// A leg-frame point expressed in the body frame.
    pub fn body_from_leg_point(&self, p_leg: &Point3<f64>) -> Point3<f64> {
        self.body_from_leg.transform_point(p_leg)
    }

    /// The neutral foot position in the body frame at body-frame height
    /// `z_body_mm`: `neutral_reach_mm` out from the coxa axis along the mount
    /// yaw.
    pub fn neutral_foot_body(&self, z_body_mm: Millimetres) -> Point3<f64> {
        let (s, c) = self.mount.yaw_rad.sin_cos();
        Point3::new(
            self.mount.x_mm + self.neutral_reach_mm * c,
            self.mount.y_mm + self.neutral_reach_mm * s,
            z_body_mm,
        )
    }
}

/// Body properties that matter for kinematics and static stability.
#[derive(Debug, Clone, PartialEq)]
pub struct Body {
    /// Body length along x (mm), for pictures and reports.
    pub length_mm: Millimetres,
    /// Body width along y (mm), for pictures and reports.
    pub width_mm: Millimetres,
    /// Total mass of the robot (kg).
    pub mass_kg: f64,
    /// Centre of mass in the body frame (mm).
    pub com_body_mm: Point3<f64>,
}

/// An ultrasonic ranger that looks for obstacles (the paper's GH-311).
#[derive(Debug, Clone, PartialEq)]
pub struct Ultrasonic {
    /// Its name (`front` for the one-sensor form of the robot file): trace
    /// and path columns are `distance_NAME_cm` / `sensor_NAME_cm`.
    pub name: String,
    /// Where the transducer sits, body frame (mm).
    pub position_body_mm: Point3<f64>,
    /// Where it looks in the body x–y plane: 0 along +x (forward), positive
    /// towards +y (rad).
    pub yaw_rad: Radians,
    /// Full angle of its beam (rad), in (0, 180°).
    pub beam_width_rad: Radians,
    /// Nearest distance it reports (cm).
    pub min_range_cm: f64,
    /// Farthest distance it reports (cm); beyond it, no echo.
    pub max_range_cm: f64,
}

impl Ultrasonic {
    /// Which side of straight ahead the sensor looks to: a yaw within
    /// [`AHEAD_YAW_RAD`] of 0 looks ahead (and counts for both sides).
    pub fn side(&self) -> SensorSide {
        if self.yaw_rad.abs() <= AHEAD_YAW_RAD {
            SensorSide::Ahead
        } else if self.yaw_rad > 0.0 {
            SensorSide::Left
        } else {
            SensorSide::Right
        }
    }
}

/// A sensor whose yaw is within this of 0 (1°) looks straight ahead.
pub const AHEAD_YAW_RAD: f64 = std::f64::consts::PI / 180.0;

/// Where a ranger looks, for a controller that compares the two sides.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SensorSide {
    /// Left of straight ahead (yaw above 1°).
    Left,
    /// Straight ahead (yaw within ±1°): counts for both sides.
    Ahead,
    /// Right of straight ahead (yaw below −1°).
    Right,
}

/// Most ultrasonic rangers a robot file may list.
pub const MAX_ULTRASONICS: usize = 4;

/// The robot's sensors, for the runtime and the simulator.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Sensors {
    /// The obstacle rangers (none, one, or up to [`MAX_ULTRASONICS`]), in
    /// the robot file's order.
    pub ultrasonic: Vec<Ultrasonic>,
}

/// A validated robot: four legs, body, defaults.
#[derive(Debug, Clone, PartialEq)]
pub struct Robot {
    /// Robot name from the file.
    pub name: String,
    /// Free text from the file.
    pub description: String,
    /// Knee branch used when a command does not choose one.
    pub default_knee: Knee,
    /// Body geometry and mass.
    pub body: Body,
    /// The four legs, indexed by [`LegId::index`].
    pub legs: [Leg; 4],
    /// Sensors (optional `sensors:` section).
    pub sensors: Sensors,
}

impl Robot {
    /// The leg with this id.
    pub fn leg(&self, id: LegId) -> &Leg {
        &self.legs[id.index()]
    }
}
