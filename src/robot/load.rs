//! Robot file (YAML) → validated [`Robot`].
//!
//! The format is documented field by field in `docs/robot-format.md`.
//! Loading is strict: unknown fields, missing fields, wrong types, non-finite
//! numbers, non-positive lengths, inverted limits, duplicate leg ids and
//! duplicate servo channels are each an error naming the file, line and
//! column and what was expected.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use nalgebra::Point3;
use serde::Deserialize;

use super::{
    Body, DhJoint, JointLimits, Knee, Leg, LegId, MAX_ULTRASONICS, Mount, Robot, Sensors,
    ServoCalibration, ServoDynamics, Ultrasonic,
};
use crate::io::validate::{Fields, Num};
use crate::io::yaml::{self, FileError, Spanned, position};
use crate::units::deg_to_rad;

/// Why a robot file could not be loaded (file, line, column, message).
pub type RobotError = FileError;

/// The bounds of the robot file's numbers (docs/robot-format.md#bounds):
/// anything a real leg-and-servo robot can have, and small enough that
/// every quantity derived from them (FK, reach, margins, inertias) stays
/// finite.
pub mod bounds {
    use crate::io::validate::Bound;

    /// Link lengths L2, L3, body length and width, neutral reach.
    pub const LENGTH_MM: Bound = Bound::above(0.0, 10_000.0, "mm");
    /// The coxa length L1 (may be 0).
    pub const COXA_MM: Bound = Bound::closed(0.0, 10_000.0, "mm");
    /// Positions in the body frame: mounts, the centre of mass, the coxa
    /// offset d1, the sensor.
    pub const POSITION_MM: Bound = Bound::closed(-10_000.0, 10_000.0, "mm");
    /// The robot's mass.
    pub const MASS_KG: Bound = Bound::above(0.0, 1_000.0, "kg");
    /// DH θ offsets.
    pub const OFFSET_DEG: Bound = Bound::closed(-360.0, 360.0, "deg");
    /// Yaw angles (mount, sensor) and joint limits.
    pub const ANGLE_DEG: Bound = Bound::closed(-180.0, 180.0, "deg");
    /// Joint speed limits.
    pub const SPEED_DEG_S: Bound = Bound::above(0.0, 36_000.0, "deg/s");
    /// Servo pulse widths.
    pub const PULSE_US: Bound = Bound::above(0.0, 100_000.0, "us");
    /// Servo gain (a pulse turned back into an angle divides by it).
    pub const US_PER_DEG: Bound = Bound::closed(0.01, 1_000.0, "us/deg");
    /// Ultrasonic ranges.
    pub const RANGE_CM: Bound = Bound::closed(0.0, 100_000.0, "cm");
    /// Servo stall torque.
    pub const TORQUE_NM: Bound = Bound::above(0.0, 1_000.0, "N*m");
    /// Servo stiffness.
    pub const STIFFNESS_NM_PER_DEG: Bound = Bound::above(0.0, 1_000.0, "N*m/deg");
    /// Servo damping.
    pub const DAMPING_NM_S_PER_DEG: Bound = Bound::closed(0.0, 100.0, "N*m*s/deg");
    /// Joint acceleration limits.
    pub const ACCEL_DEG_S2: Bound = Bound::above(0.0, 10_000_000.0, "deg/s^2");
    /// Held servo loads, as a share of the stall torque.
    pub const LOAD_FRACTION: Bound = Bound::above(0.0, 1.0, "of the stall torque");
}

use bounds::*;

/// Loads and validates a robot file.
pub fn load(path: &Path) -> Result<Robot, RobotError> {
    load_file(path).map(|(robot, _)| robot)
}

/// The file a robot was loaded from: what a manifest records.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RobotSource {
    /// The file as given.
    pub path: PathBuf,
    /// SHA-256 of the bytes the robot was loaded from, hex.
    pub sha256: String,
}

/// Loads and validates a robot file, and says which bytes it came from.
pub fn load_file(path: &Path) -> Result<(Robot, RobotSource), RobotError> {
    let text = yaml::read(path, "robot file")?;
    let robot = load_str(&text, path)?;
    let source = RobotSource {
        path: path.to_path_buf(),
        sha256: crate::io::sha256_hex(text.as_bytes()),
    };
    Ok((robot, source))
}

/// Validates a robot description given as text; `path` is only used in
/// error messages.
pub fn load_str(text: &str, path: &Path) -> Result<Robot, RobotError> {
    let raw: RawRobot = yaml::parse(text, path)?;
    Validator {
        f: Fields::new(path),
    }
    .robot(raw)
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawRobot {
    name: String,
    #[serde(default)]
    description: String,
    #[serde(default)]
    default_knee: Option<RawKnee>,
    body: Spanned<RawBody>,
    #[serde(default)]
    template: Option<RawTemplate>,
    legs: Spanned<Vec<Spanned<RawLeg>>>,
    #[serde(default)]
    sensors: Option<RawSensors>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSensors {
    #[serde(default)]
    ultrasonic: Option<Spanned<RawUltrasonic>>,
    #[serde(default)]
    ultrasonics: Option<Spanned<Vec<Spanned<RawUltrasonic>>>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawUltrasonic {
    #[serde(default)]
    name: Option<Spanned<String>>,
    position_mm: Spanned<[f64; 3]>,
    #[serde(default)]
    yaw_deg: Option<Num>,
    beam_width_deg: Num,
    range_cm: Spanned<[f64; 2]>,
}

#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(rename_all = "lowercase")]
enum RawKnee {
    Up,
    Down,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawBody {
    length_mm: Num,
    width_mm: Num,
    mass_kg: Num,
    com_mm: Spanned<[f64; 3]>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawMount {
    x_mm: Num,
    y_mm: Num,
    #[serde(default)]
    z_mm: Option<Num>,
    yaw_deg: Num,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawDh {
    a_mm: Num,
    alpha_deg: Num,
    #[serde(default)]
    d_mm: Option<Num>,
    #[serde(default)]
    theta_offset_deg: Option<Num>,
}

#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawServo {
    #[serde(default)]
    channel: Option<Spanned<u8>>,
    #[serde(default)]
    centre_us: Option<Num>,
    #[serde(default)]
    us_per_deg: Option<Num>,
    #[serde(default)]
    direction: Option<Spanned<i8>>,
    #[serde(default)]
    min_us: Option<Num>,
    #[serde(default)]
    max_us: Option<Num>,
}

/// Fields every leg may take from the template.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawTemplate {
    #[serde(default)]
    mount_symmetric: Option<Spanned<RawMount>>,
    #[serde(default)]
    dh: Option<Spanned<[Spanned<RawDh>; 3]>>,
    #[serde(default)]
    limits_deg: Option<Spanned<[Spanned<[f64; 2]>; 3]>>,
    #[serde(default)]
    max_speed_deg_s: Option<Spanned<[f64; 3]>>,
    #[serde(default)]
    neutral_reach_mm: Option<Num>,
    #[serde(default)]
    servo: Option<Spanned<[Spanned<RawServo>; 3]>>,
    #[serde(default)]
    stall_torque_nm: Option<Spanned<[f64; 3]>>,
    #[serde(default)]
    stiffness_nm_per_deg: Option<Spanned<[f64; 3]>>,
    #[serde(default)]
    damping_nm_s_per_deg: Option<Spanned<[f64; 3]>>,
    #[serde(default)]
    max_accel_deg_s2: Option<Spanned<[f64; 3]>>,
    #[serde(default)]
    max_load_fraction: Option<Spanned<[f64; 3]>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawLeg {
    id: Spanned<u8>,
    #[serde(default)]
    name: Option<String>,
    #[serde(default)]
    mount: Option<Spanned<RawMount>>,
    #[serde(default)]
    dh: Option<Spanned<[Spanned<RawDh>; 3]>>,
    #[serde(default)]
    limits_deg: Option<Spanned<[Spanned<[f64; 2]>; 3]>>,
    #[serde(default)]
    max_speed_deg_s: Option<Spanned<[f64; 3]>>,
    #[serde(default)]
    neutral_reach_mm: Option<Num>,
    #[serde(default)]
    servo: Option<Spanned<[Spanned<RawServo>; 3]>>,
    #[serde(default)]
    stall_torque_nm: Option<Spanned<[f64; 3]>>,
    #[serde(default)]
    stiffness_nm_per_deg: Option<Spanned<[f64; 3]>>,
    #[serde(default)]
    damping_nm_s_per_deg: Option<Spanned<[f64; 3]>>,
    #[serde(default)]
    max_accel_deg_s2: Option<Spanned<[f64; 3]>>,
    #[serde(default)]
    max_load_fraction: Option<Spanned<[f64; 3]>>,
}

const JOINT_NAMES: [&str; 3] = ["coxa", "femur", "tibia"];

struct Validator<'a> {
    f: Fields<'a>,
}

impl Validator<'_> {
    fn robot(&self, raw: RawRobot) -> Result<Robot, RobotError> {
        let body = self.body(&raw.body)?;
        let default_knee = match raw.default_knee {
            Some(RawKnee::Down) => Knee::Down,
            Some(RawKnee::Up) | None => Knee::Up,
        };
        let template = raw.template.as_ref();

        let mut slots: [Option<Leg>; 4] = [None, None, None, None];
        let mut channels: BTreeMap<u8, (String, (u64, u64))> = BTreeMap::new();
        for raw_leg in &raw.legs.value {
            let at = position(&raw_leg.value.id);
            let Some(id) = LegId::from_number(raw_leg.value.id.value) else {
                return self.f.fail(
                    at,
                    format!(
                        "leg id must be 1 (FR), 2 (FL), 3 (BL) or 4 (BR), got {}",
                        raw_leg.value.id.value
                    ),
                );
            };
            if slots[id.index()].is_some() {
                return self.f.fail(
                    at,
                    format!(
                        "duplicate leg id {}: each of 1..4 must appear once",
                        id.number()
                    ),
                );
            }
            let leg = self.leg(id, raw_leg, template)?;
            for (j, servo) in leg.servo.iter().enumerate() {
                let joint = id.joint_name(j + 1);
                if let Some((other, _)) = channels.get(&servo.channel) {
                    let at = self.servo_position(raw_leg, template, j);
                    return self.f.fail(
                        at,
                        format!(
                            "servo channel {} of {joint} is already used by {other}; channels must be unique",
                            servo.channel
                        ),
                    );
                }
                channels.insert(servo.channel, (joint, at));
            }
            slots[id.index()] = Some(leg);
        }
        let missing: Vec<String> = LegId::ALL
            .iter()
            .filter(|id| slots[id.index()].is_none())
            .map(|id| format!("{} ({})", id.number(), id.short_name()))
            .collect();
        let Ok(legs) = <[Leg; 4]>::try_from(slots.into_iter().flatten().collect::<Vec<_>>()) else {
            return self.f.fail(
                position(&raw.legs),
                format!(
                    "the robot needs exactly four legs with ids 1..4; missing leg {}",
                    missing.join(", ")
                ),
            );
        };
        let sensors = match &raw.sensors {
            Some(s) => self.sensors(s)?,
            None => Sensors::default(),
        };
        Ok(Robot {
            name: raw.name,
            description: raw.description,
            default_knee,
            body,
            legs,
            sensors,
        })
    }

    /// The `sensors:` section: one ranger (`ultrasonic:`, named `front`) or
    /// a list of named ones (`ultrasonics:`), not both.
    fn sensors(&self, raw: &RawSensors) -> Result<Sensors, RobotError> {
        match (&raw.ultrasonic, &raw.ultrasonics) {
            (Some(_), Some(list)) => self.f.fail(
                position(list),
                "sensors: give either ultrasonic (one sensor) or ultrasonics (a list), not both"
                    .to_string(),
            ),
            (Some(u), None) => Ok(Sensors {
                ultrasonic: vec![self.ultrasonic(u, "sensors.ultrasonic", None)?],
            }),
            (None, Some(list)) => {
                if list.value.is_empty() || list.value.len() > MAX_ULTRASONICS {
                    return self.f.fail(
                        position(list),
                        format!(
                            "sensors.ultrasonics lists 1 to {MAX_ULTRASONICS} sensors, got {}",
                            list.value.len()
                        ),
                    );
                }
                let mut out: Vec<Ultrasonic> = Vec::new();
                for (k, u) in list.value.iter().enumerate() {
                    let what = format!("sensors.ultrasonics[{k}]");
                    let s = self.ultrasonic(u, &what, Some(&out))?;
                    out.push(s);
                }
                Ok(Sensors { ultrasonic: out })
            }
            (None, None) => Ok(Sensors::default()),
        }
    }

    /// One ranger; `named` holds the rangers before it in a list (whose
    /// members need a unique name), `None` for the one-sensor form.
    fn ultrasonic(
        &self,
        raw: &Spanned<RawUltrasonic>,
        what: &str,
        named: Option<&[Ultrasonic]>,
    ) -> Result<Ultrasonic, RobotError> {
        let u = &raw.value;
        let name = match (&u.name, named) {
            (Some(n), Some(before)) => {
                let ok = !n.value.is_empty()
                    && n.value.len() <= 16
                    && n.value
                        .bytes()
                        .all(|b| b.is_ascii_lowercase() || b.is_ascii_digit() || b == b'_');
                if !ok {
                    return self.f.fail(
                        position(n),
                        format!(
                            "{what}.name must be 1 to 16 characters of a-z, 0-9 and _ (it names trace columns), got '{}'",
                            n.value
                        ),
                    );
                }
                if before.iter().any(|b| b.name == n.value) {
                    return self.f.fail(
                        position(n),
                        format!("{what}.name '{}' is used twice", n.value),
                    );
                }
                n.value.clone()
            }
            (None, Some(_)) => {
                return self.f.fail(
                    position(raw),
                    format!("{what} needs a name (it names the sensor's trace column)"),
                );
            }
            (Some(n), None) => {
                return self.f.fail(
                    position(n),
                    format!(
                        "{what}.name: the one-sensor form is named 'front'; list named sensors under sensors.ultrasonics"
                    ),
                );
            }
            (None, None) => "front".to_string(),
        };
        let p = self.f.each_within(
            u.position_mm.value,
            position(&u.position_mm),
            &format!("{what}.position_mm"),
            POSITION_MM,
        )?;
        let yaw = self.f.within_or(
            u.yaw_deg.as_ref(),
            &format!("{what}.yaw_deg"),
            ANGLE_DEG,
            0.0,
        )?;
        let beam = self
            .f
            .positive(&u.beam_width_deg, &format!("{what}.beam_width_deg"))?;
        if beam >= 180.0 {
            return self.f.fail(
                position(&u.beam_width_deg),
                format!(
                    "{what}.beam_width_deg is the full cone angle and must be below 180, got {beam}"
                ),
            );
        }
        let [lo, hi] = u.range_cm.value;
        if !RANGE_CM.contains(lo) || !RANGE_CM.contains(hi) || lo >= hi {
            return self.f.fail(
                position(&u.range_cm),
                format!(
                    "{what}.range_cm must be [min, max] with 0 <= min < max <= {}, got [{lo}, {hi}]",
                    RANGE_CM.max
                ),
            );
        }
        Ok(Ultrasonic {
            name,
            position_body_mm: Point3::new(p[0], p[1], p[2]),
            yaw_rad: deg_to_rad(yaw),
            beam_width_rad: deg_to_rad(beam),
            min_range_cm: lo,
            max_range_cm: hi,
        })
    }

    /// The three joints' `[min, max]` limits: finite, not inverted, within
    /// ±180°.
    fn limits(
        &self,
        raw: &Spanned<[Spanned<[f64; 2]>; 3]>,
        label: &str,
    ) -> Result<[JointLimits; 3], RobotError> {
        let mut limits = [JointLimits {
            min_rad: 0.0,
            max_rad: 0.0,
        }; 3];
        for (j, pair) in raw.value.iter().enumerate() {
            let [lo, hi] = pair.value;
            let name = format!("{label} {} limits_deg", JOINT_NAMES[j]);
            if !lo.is_finite() || !hi.is_finite() {
                return self.f.fail(
                    position(pair),
                    format!("{name} must be finite [min, max], got [{lo}, {hi}]"),
                );
            }
            if lo >= hi {
                return self.f.fail(
                    position(pair),
                    format!("{name} are inverted or empty: min {lo} must be below max {hi}"),
                );
            }
            if lo < -180.0 || hi > 180.0 {
                return self.f.fail(
                    position(pair),
                    format!("{name} must lie within [-180, 180], got [{lo}, {hi}]"),
                );
            }
            limits[j] = JointLimits {
                min_rad: deg_to_rad(lo),
                max_rad: deg_to_rad(hi),
            };
        }
        Ok(limits)
    }

    /// Every angle the limits allow must map to a pulse the servo takes,
    /// or exports would fail (or worse, a controller would clamp).
    fn servo_covers_limits(
        &self,
        servo: &[ServoCalibration; 3],
        limits: &Spanned<[Spanned<[f64; 2]>; 3]>,
        label: &str,
    ) -> Result<(), RobotError> {
        for (j, (s, pair)) in servo.iter().zip(&limits.value).enumerate() {
            // The degrees as written (exact), not converted back.
            let [lo, hi] = pair.value;
            let pulses = [lo, hi].map(|q| s.centre_us + f64::from(s.direction) * s.us_per_deg * q);
            let (p_lo, p_hi) = (pulses[0].min(pulses[1]), pulses[0].max(pulses[1]));
            if p_lo < s.min_us - 1e-9 || p_hi > s.max_us + 1e-9 {
                return self.f.fail(
                    position(pair),
                    format!(
                        "{label} {} limits_deg [{lo}, {hi}] need pulses {p_lo:.1}..{p_hi:.1} us, outside the servo range [{}, {}] us; narrow the limits or recalibrate the servo",
                        JOINT_NAMES[j], s.min_us, s.max_us
                    ),
                );
            }
        }
        Ok(())
    }

    fn servo_position(
        &self,
        leg: &Spanned<RawLeg>,
        template: Option<&RawTemplate>,
        joint: usize,
    ) -> (u64, u64) {
        let from_leg = leg
            .value
            .servo
            .as_ref()
            .and_then(|s| s.value[joint].value.channel.as_ref().map(position));
        let from_template = template
            .and_then(|t| t.servo.as_ref())
            .and_then(|s| s.value[joint].value.channel.as_ref().map(position));
        from_leg.or(from_template).unwrap_or_else(|| position(leg))
    }

    fn body(&self, raw: &Spanned<RawBody>) -> Result<Body, RobotError> {
        let b = &raw.value;
        let length_mm = self.f.within(&b.length_mm, "body.length_mm", LENGTH_MM)?;
        let width_mm = self.f.within(&b.width_mm, "body.width_mm", LENGTH_MM)?;
        let mass_kg = self.f.within(&b.mass_kg, "body.mass_kg", MASS_KG)?;
        let com = self.f.each_within(
            b.com_mm.value,
            position(&b.com_mm),
            "body.com_mm",
            POSITION_MM,
        )?;
        Ok(Body {
            length_mm,
            width_mm,
            mass_kg,
            com_body_mm: Point3::new(com[0], com[1], com[2]),
        })
    }

    fn leg(
        &self,
        id: LegId,
        raw: &Spanned<RawLeg>,
        template: Option<&RawTemplate>,
    ) -> Result<Leg, RobotError> {
        let leg_at = position(raw);
        let r = &raw.value;
        let label = format!("leg {} ({})", id.number(), id.short_name());
        let missing = |field: &str| -> Result<Leg, RobotError> {
            self.f.fail(
                leg_at,
                format!("{label}: `{field}` is missing; give it in the leg or in `template`"),
            )
        };

        // Mount: the leg's own, else mirrored from the template.
        let mount = match (&r.mount, template.and_then(|t| t.mount_symmetric.as_ref())) {
            (Some(m), _) => self.mount(m, &label, None)?,
            (None, Some(m)) => self.mount(m, &label, Some(id))?,
            (None, None) => return missing("mount"),
        };

        let Some(dh_raw) = r.dh.as_ref().or(template.and_then(|t| t.dh.as_ref())) else {
            return missing("dh");
        };
        let dh = self.dh(dh_raw, &label)?;

        let Some(lim_raw) = r
            .limits_deg
            .as_ref()
            .or(template.and_then(|t| t.limits_deg.as_ref()))
        else {
            return missing("limits_deg");
        };
        let limits = self.limits(lim_raw, &label)?;

        let Some(speed_raw) = r
            .max_speed_deg_s
            .as_ref()
            .or(template.and_then(|t| t.max_speed_deg_s.as_ref()))
        else {
            return missing("max_speed_deg_s");
        };
        let max_speed_deg_s = speed_raw.value;
        if max_speed_deg_s.iter().any(|&v| !SPEED_DEG_S.contains(v)) {
            return self.f.fail(
                position(speed_raw),
                format!(
                    "{label} max_speed_deg_s must be three numbers within {}, got {max_speed_deg_s:?}",
                    SPEED_DEG_S.describe()
                ),
            );
        }

        let Some(reach_raw) = r
            .neutral_reach_mm
            .as_ref()
            .or(template.and_then(|t| t.neutral_reach_mm.as_ref()))
        else {
            return missing("neutral_reach_mm");
        };
        let neutral_reach_mm =
            self.f
                .within(reach_raw, &format!("{label} neutral_reach_mm"), LENGTH_MM)?;

        let servo = self.servos(
            r.servo.as_ref(),
            template.and_then(|t| t.servo.as_ref()),
            &label,
            leg_at,
        )?;

        self.servo_covers_limits(&servo, lim_raw, &label)?;

        let dynamics = self.dynamics(r, template, &label)?;

        Ok(Leg::new(
            id,
            r.name
                .clone()
                .unwrap_or_else(|| id.short_name().to_string()),
            mount,
            dh,
            limits,
            max_speed_deg_s,
            neutral_reach_mm,
            servo,
        )
        .with_dynamics(dynamics))
    }

    /// The servo dynamics of a leg's three joints: the leg's own fields, else
    /// the template's, else the MG996R-class defaults.
    fn dynamics(
        &self,
        r: &RawLeg,
        template: Option<&RawTemplate>,
        label: &str,
    ) -> Result<[ServoDynamics; 3], RobotError> {
        let per_joint = |leg: &Option<Spanned<[f64; 3]>>,
                         tpl: Option<&Option<Spanned<[f64; 3]>>>,
                         name: &str,
                         default: [f64; 3],
                         bound: crate::io::validate::Bound|
         -> Result<[f64; 3], RobotError> {
            let Some(raw) = leg.as_ref().or(tpl.and_then(|t| t.as_ref())) else {
                return Ok(default);
            };
            if raw.value.iter().any(|&v| !bound.contains(v)) {
                return self.f.fail(
                    position(raw),
                    format!(
                        "{label} {name} must be three numbers within {}, got {:?}",
                        bound.describe(),
                        raw.value
                    ),
                );
            }
            Ok(raw.value)
        };
        let d = ServoDynamics::MG996R;
        let fields = [
            (
                &r.stall_torque_nm,
                template.map(|t| &t.stall_torque_nm),
                "stall_torque_nm",
                d.stall_torque_nm,
                TORQUE_NM,
            ),
            (
                &r.stiffness_nm_per_deg,
                template.map(|t| &t.stiffness_nm_per_deg),
                "stiffness_nm_per_deg",
                d.stiffness_nm_per_deg,
                STIFFNESS_NM_PER_DEG,
            ),
            (
                &r.damping_nm_s_per_deg,
                template.map(|t| &t.damping_nm_s_per_deg),
                "damping_nm_s_per_deg",
                d.damping_nm_s_per_deg,
                DAMPING_NM_S_PER_DEG,
            ),
            (
                &r.max_accel_deg_s2,
                template.map(|t| &t.max_accel_deg_s2),
                "max_accel_deg_s2",
                d.max_accel_deg_s2,
                ACCEL_DEG_S2,
            ),
            (
                &r.max_load_fraction,
                template.map(|t| &t.max_load_fraction),
                "max_load_fraction",
                d.max_load_fraction,
                LOAD_FRACTION,
            ),
        ];
        let mut values = [[0.0; 3]; 5];
        for (v, (leg_raw, tpl_raw, name, default, bound)) in values.iter_mut().zip(fields) {
            *v = per_joint(leg_raw, tpl_raw, name, [default; 3], bound)?;
        }
        let [stall, stiffness, damping, accel, load] = values;
        let dynamics = [0, 1, 2].map(|j| ServoDynamics {
            stall_torque_nm: stall[j],
            stiffness_nm_per_deg: stiffness[j],
            damping_nm_s_per_deg: damping[j],
            max_accel_deg_s2: accel[j],
            max_load_fraction: load[j],
        });

        Ok(dynamics)
    }

    /// With `mirror_for = Some(leg)`, `m` holds magnitudes for a symmetric
    /// layout: FR (+x, −y, −yaw), FL (+x, +y, +yaw), BL (−x, +y, 180 − yaw),
    /// BR (−x, −y, yaw − 180).
    fn mount(
        &self,
        m: &Spanned<RawMount>,
        label: &str,
        mirror_for: Option<LegId>,
    ) -> Result<Mount, RobotError> {
        let v = &m.value;
        let x = self
            .f
            .within(&v.x_mm, &format!("{label} mount x_mm"), POSITION_MM)?;
        let y = self
            .f
            .within(&v.y_mm, &format!("{label} mount y_mm"), POSITION_MM)?;
        let z = self.f.within_or(
            v.z_mm.as_ref(),
            &format!("{label} mount z_mm"),
            POSITION_MM,
            0.0,
        )?;
        let yaw = self
            .f
            .finite(&v.yaw_deg, &format!("{label} mount yaw_deg"))?;
        if !(-180.0..=180.0).contains(&yaw) {
            return self.f.fail(
                position(&v.yaw_deg),
                format!("{label} mount yaw_deg must lie within [-180, 180], got {yaw}"),
            );
        }
        let Some(id) = mirror_for else {
            return Ok(Mount {
                x_mm: x,
                y_mm: y,
                z_mm: z,
                yaw_rad: deg_to_rad(yaw),
            });
        };
        if x < 0.0 || y < 0.0 || !(0.0..=90.0).contains(&yaw) {
            return self.f.fail(
                position(m),
                format!(
                    "template mount_symmetric gives magnitudes for the front-left leg: x_mm and y_mm must be >= 0 and yaw_deg in [0, 90], got x {x}, y {y}, yaw {yaw}"
                ),
            );
        }
        let (sx, sy, yaw_deg) = match id {
            LegId::FrontRight => (1.0, -1.0, -yaw),
            LegId::FrontLeft => (1.0, 1.0, yaw),
            LegId::BackLeft => (-1.0, 1.0, 180.0 - yaw),
            LegId::BackRight => (-1.0, -1.0, yaw - 180.0),
        };
        Ok(Mount {
            x_mm: sx * x,
            y_mm: sy * y,
            z_mm: z,
            yaw_rad: deg_to_rad(yaw_deg),
        })
    }

    fn dh(
        &self,
        raw: &Spanned<[Spanned<RawDh>; 3]>,
        label: &str,
    ) -> Result<[DhJoint; 3], RobotError> {
        let mut out = [DhJoint {
            a_mm: 0.0,
            alpha_rad: 0.0,
            d_mm: 0.0,
            theta_offset_rad: 0.0,
        }; 3];
        for (j, jr) in raw.value.iter().enumerate() {
            let name = format!("{label} {} (joint {})", JOINT_NAMES[j], j + 1);
            let a = &jr.value;
            let a_mm = if j == 0 {
                self.f
                    .within(&a.a_mm, &format!("{name} a_mm (coxa length L1)"), COXA_MM)?
            } else {
                self.f.within(
                    &a.a_mm,
                    &format!("{name} a_mm (link length L{})", j + 1),
                    LENGTH_MM,
                )?
            };
            let alpha = self.f.finite(&a.alpha_deg, &format!("{name} alpha_deg"))?;
            let d = self
                .f
                .within_or(a.d_mm.as_ref(), &format!("{name} d_mm"), POSITION_MM, 0.0)?;
            let offset = self.f.within_or(
                a.theta_offset_deg.as_ref(),
                &format!("{name} theta_offset_deg"),
                OFFSET_DEG,
                0.0,
            )?;
            // The closed-form IK (eqs. 3–5) holds for the paper's leg
            // family: α = (±90°, 0, 0) and no lateral offsets d2, d3.
            let alpha_ok = if j == 0 {
                (alpha.abs() - 90.0).abs() < 1e-9
            } else {
                alpha.abs() < 1e-9
            };
            if !alpha_ok {
                let want = if j == 0 { "90 or -90" } else { "0" };
                return self.f.fail(
                    position(&a.alpha_deg),
                    format!(
                        "{name} alpha_deg must be {want} for the paper's coxa-femur-tibia leg (closed-form IK), got {alpha}"
                    ),
                );
            }
            if j > 0 && d.abs() > 1e-12 {
                let at = a.d_mm.as_ref().map(position).unwrap_or(position(jr));
                return self.f.fail(
                    at,
                    format!(
                        "{name} d_mm must be 0 (the closed-form IK has no lateral femur/tibia offset), got {d}"
                    ),
                );
            }
            out[j] = DhJoint {
                a_mm,
                alpha_rad: if j == 0 {
                    deg_to_rad(90.0).copysign(alpha)
                } else {
                    0.0
                },
                d_mm: d,
                theta_offset_rad: deg_to_rad(offset),
            };
        }
        Ok(out)
    }

    fn servos(
        &self,
        leg: Option<&Spanned<[Spanned<RawServo>; 3]>>,
        template: Option<&Spanned<[Spanned<RawServo>; 3]>>,
        label: &str,
        leg_at: (u64, u64),
    ) -> Result<[ServoCalibration; 3], RobotError> {
        let mut out = [ServoCalibration {
            channel: 0,
            centre_us: 0.0,
            us_per_deg: 0.0,
            direction: 1,
            min_us: 0.0,
            max_us: 0.0,
        }; 3];
        for (j, slot) in out.iter_mut().enumerate() {
            let own = leg.map(|s| &s.value[j]);
            let base = template.map(|s| &s.value[j]);
            let at = own.or(base).map(position).unwrap_or(leg_at);
            let name = format!("{label} {} servo", JOINT_NAMES[j]);
            macro_rules! pick {
                ($field:ident) => {
                    match own
                        .and_then(|s| s.value.$field.as_ref())
                        .or(base.and_then(|s| s.value.$field.as_ref()))
                    {
                        Some(v) => v,
                        None => {
                            return self.f.fail(
                                at,
                                format!(
                                    "{name}: `{}` is missing; give it in the leg's or the template's servo list",
                                    stringify!($field)
                                ),
                            );
                        }
                    }
                };
            }
            let channel = pick!(channel).value;
            let centre = pick!(centre_us);
            let centre_us = self
                .f
                .within(centre, &format!("{name} centre_us"), PULSE_US)?;
            let us_per_deg =
                self.f
                    .within(pick!(us_per_deg), &format!("{name} us_per_deg"), US_PER_DEG)?;
            let dir = pick!(direction);
            if dir.value != 1 && dir.value != -1 {
                return self.f.fail(
                    position(dir),
                    format!("{name} direction must be 1 or -1, got {}", dir.value),
                );
            }
            let min = pick!(min_us);
            let min_us = self.f.within(min, &format!("{name} min_us"), PULSE_US)?;
            let max = pick!(max_us);
            let max_us = self.f.within(max, &format!("{name} max_us"), PULSE_US)?;
            if min_us >= max_us {
                return self.f.fail(
                    position(max),
                    format!("{name} pulse range is inverted: min_us {min_us} must be below max_us {max_us}"),
                );
            }
            if centre_us < min_us || centre_us > max_us {
                return self.f.fail(
                    position(centre),
                    format!("{name} centre_us {centre_us} lies outside [min_us {min_us}, max_us {max_us}]"),
                );
            }
            *slot = ServoCalibration {
                channel,
                centre_us,
                us_per_deg,
                direction: dir.value,
                min_us,
                max_us,
            };
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn shipped() -> String {
        let path = crate::test_support::shipped_path("robots/spider.yaml");
        std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
    }

    /// The shipped robot with `extra` after the template's speed limit.
    fn with_template(extra: &str) -> String {
        let at = "  max_speed_deg_s: [300, 300, 300]\n";
        assert_eq!(shipped().matches(at).count(), 1);
        shipped().replacen(at, &format!("{at}{extra}"), 1)
    }

    #[test]
    fn servo_dynamics_default_to_an_mg996r_and_take_template_and_leg_values() {
        let p = Path::new("robot.yaml");
        let plain = load_str(&shipped(), p).unwrap();
        for leg in &plain.legs {
            assert_eq!(leg.dynamics, [ServoDynamics::MG996R; 3]);
        }
        let text = with_template(
            "  stall_torque_nm: [2, 2.5, 3]\n  stiffness_nm_per_deg: [0.2, 0.3, 0.4]\n  max_accel_deg_s2: [1000, 2000, 3000]\n  max_load_fraction: [0.5, 0.6, 1]\n",
        )
        .replacen(
            "  - id: 1\n",
            "  - id: 1\n    damping_nm_s_per_deg: [0, 0.01, 0.02]\n    stall_torque_nm: [4, 4, 4]\n",
            1,
        );
        let r = load_str(&text, p).unwrap();
        let d = r.legs[0].dynamics;
        assert_eq!(d.map(|j| j.stall_torque_nm), [4.0, 4.0, 4.0]);
        assert_eq!(d.map(|j| j.stiffness_nm_per_deg), [0.2, 0.3, 0.4]);
        assert_eq!(d.map(|j| j.damping_nm_s_per_deg), [0.0, 0.01, 0.02]);
        assert_eq!(d.map(|j| j.max_accel_deg_s2), [1000.0, 2000.0, 3000.0]);
        assert_eq!(d.map(|j| j.max_load_fraction), [0.5, 0.6, 1.0]);
        let d2 = r.legs[1].dynamics;
        assert_eq!(d2.map(|j| j.stall_torque_nm), [2.0, 2.5, 3.0]);
        assert_eq!(
            d2.map(|j| j.damping_nm_s_per_deg),
            [ServoDynamics::MG996R.damping_nm_s_per_deg; 3]
        );
        // The resolved document carries them, so calibrate --write keeps them.
        let doc = r.document();
        assert_eq!(doc.legs[0].stall_torque_nm, [4.0, 4.0, 4.0]);
        assert_eq!(doc.legs[1].stiffness_nm_per_deg, [0.2, 0.3, 0.4]);
        assert_eq!(doc.legs[1].max_accel_deg_s2, [1000.0, 2000.0, 3000.0]);
        assert_eq!(doc.legs[1].max_load_fraction, [0.5, 0.6, 1.0]);
    }

    #[test]
    fn servo_dynamics_out_of_bounds_name_the_field_the_value_and_the_bound() {
        let p = Path::new("robot.yaml");
        for (extra, needle) in [
            (
                "  stall_torque_nm: [0, 1, 1]\n",
                "stall_torque_nm must be three numbers within (0, 1000] N*m, got [0.0, 1.0, 1.0]",
            ),
            (
                "  stiffness_nm_per_deg: [1, 1, 1e9]\n",
                "stiffness_nm_per_deg must be three numbers within (0, 1000] N*m/deg",
            ),
            (
                "  damping_nm_s_per_deg: [-1, 0, 0]\n",
                "damping_nm_s_per_deg must be three numbers within [0, 100] N*m*s/deg",
            ),
            (
                "  max_accel_deg_s2: [6000, .nan, 6000]\n",
                "max_accel_deg_s2 must be three numbers within (0, 10000000] deg/s^2",
            ),
            (
                "  max_load_fraction: [0.8, 1.2, 0.8]\n",
                "max_load_fraction must be three numbers within (0, 1] of the stall torque, got [0.8, 1.2, 0.8]",
            ),
        ] {
            let e = load_str(&with_template(extra), p).unwrap_err().to_string();
            assert!(e.contains(needle), "{e}");
            assert!(e.starts_with("robot.yaml:"), "{e}");
        }
    }
}
