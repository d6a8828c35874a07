//! Gait file (YAML) → validated [`GaitSpec`]. Format: docs/gait-format.md.
//!
//! As strict as the robot loader: unknown fields, missing fields, wrong
//! types and bad values are errors naming the file, line and column.

use std::fmt;
use std::path::Path;

use nalgebra::{Point2, Vector2};
use serde::Deserialize;
use serde::de::{self, Deserializer, SeqAccess, Visitor};

use super::turn::{TurnSense, TurnSpec};
use super::{FrameCounts, GaitSpec, NeutralRule, PushStyle, ServoTiming, Timing, TravelDirection};
use crate::io::validate::{Fields, Num};
use crate::io::yaml::{self, FileError, Spanned, position};
use crate::reach::Direction;
use crate::robot::{Knee, LegId};
use spider_table::MAX_NAME_BYTES;

/// Why a gait file could not be loaded (file, line, column, message).
pub type GaitFileError = FileError;

/// The bounds of the gait file's numbers (docs/gait-format.md#bounds), so
/// that a table's size and every time and position in it stay finite and
/// fit the exported fields.
pub mod bounds {
    use crate::io::validate::Bound;

    /// Clearances, margins and neutral reaches.
    pub const DISTANCE_MM: Bound = Bound::closed(0.0, 10_000.0, "mm");
    /// The lift of a swinging foot.
    pub const LIFT_MM: Bound = Bound::above(0.0, 10_000.0, "mm");
    /// Positions in the body frame: the stance height, neutral feet.
    pub const POSITION_MM: Bound = Bound::closed(-10_000.0, 10_000.0, "mm");
    /// One cycle: from a millisecond (frame periods of at least a
    /// microsecond stay meaningful) to an hour.
    pub const CYCLE_TIME_MS: Bound = Bound::closed(1.0, 3_600_000.0, "ms");
    /// The frame period of servo timing: from a millisecond to a minute.
    pub const FRAME_PERIOD_MS: Bound = Bound::closed(1.0, 60_000.0, "ms");
    /// The radius of a curved walk.
    pub const RADIUS_MM: Bound = Bound::above(0.0, 10_000.0, "mm");
    /// The cap on a turn per cycle.
    pub const TURN_CAP_DEG: Bound = Bound::above(0.0, 180.0, "deg");
    /// The largest joint step between frames.
    pub const JOINT_STEP_DEG: Bound = Bound::above(0.0, 360.0, "deg");
    /// Frames of one swing, push or sway: at most this many, so that a
    /// cycle has at most 4 × 3 × 1000 frames.
    pub const MAX_PHASE_FRAMES: u32 = 1000;
}

use super::DEFAULT_MIN_SWING_CLEARANCE_MM;
use bounds::*;

/// Loads and validates a gait file.
pub fn load(path: &Path) -> Result<GaitSpec, GaitFileError> {
    load_str(&yaml::read(path, "gait file")?, path)
}

/// Validates a gait description given as text; `path` names it in errors.
pub fn load_str(text: &str, path: &Path) -> Result<GaitSpec, GaitFileError> {
    let raw: Spanned<RawGait> = yaml::parse(text, path)?;
    let at = position(&raw);
    validate(raw.value, at, path)
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawGait {
    name: Spanned<String>,
    #[serde(default)]
    description: String,
    #[serde(default)]
    direction: Option<Spanned<RawDirection>>,
    #[serde(default)]
    turn: Option<Spanned<RawTurn>>,
    #[serde(default)]
    swing_order: Option<Spanned<Vec<u8>>>,
    #[serde(default)]
    reach_fraction: Option<Num>,
    #[serde(default)]
    reach_clearance_mm: Option<Num>,
    stance_height_mm: Num,
    lift_height_mm: Num,
    #[serde(default)]
    neutral: Option<Spanned<RawNeutral>>,
    #[serde(default)]
    frames: Option<Spanned<RawFrames>>,
    #[serde(default)]
    push: Option<RawPush>,
    #[serde(default)]
    sway: Option<bool>,
    #[serde(default)]
    cycle_time_ms: Option<Num>,
    #[serde(default)]
    timing: Option<Spanned<RawTiming>>,
    min_stability_margin_mm: Num,
    #[serde(default)]
    max_joint_step_deg: Option<Num>,
    #[serde(default)]
    min_swing_clearance_mm: Option<Num>,
    #[serde(default)]
    sag_compensation: Option<bool>,
    #[serde(default)]
    knee: Option<RawKnee>,
}

#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(rename_all = "lowercase")]
enum RawKnee {
    Up,
    Down,
}

#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(rename_all = "lowercase")]
enum RawSense {
    Left,
    Right,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawTurn {
    towards: RawSense,
    #[serde(default)]
    centre_mm: Option<[Num; 2]>,
    #[serde(default)]
    radius_mm: Option<Num>,
    #[serde(default)]
    max_deg_per_cycle: Option<Num>,
}

#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(rename_all = "lowercase")]
enum RawPush {
    Single,
    Shared,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawTiming {
    #[serde(default)]
    frame_period_ms: Option<Num>,
    #[serde(default)]
    limit_fraction: Option<Num>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawFrames {
    swing: Spanned<u32>,
    push: Spanned<u32>,
    #[serde(default)]
    sway: Option<Spanned<u32>>,
}

#[derive(Debug, Deserialize)]
#[serde(rename_all = "snake_case")]
enum RawNeutral {
    Robot,
    ReachMm(f64),
    FeetBodyMm([[f64; 2]; 4]),
}

/// `forward` | `backward` | `left` | `right` | `[x, y]`.
#[derive(Debug, Clone)]
enum RawDirection {
    Named(String),
    Vector([f64; 2]),
}

impl<'de> Deserialize<'de> for RawDirection {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = RawDirection;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str(
                    "forward, backward, left, right, or a vector [x, y] in the body x-y plane",
                )
            }
            fn visit_str<E: de::Error>(self, v: &str) -> Result<Self::Value, E> {
                Ok(RawDirection::Named(v.to_string()))
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Self::Value, A::Error> {
                let x: f64 = seq
                    .next_element()?
                    .ok_or_else(|| de::Error::invalid_length(0, &self))?;
                let y: f64 = seq
                    .next_element()?
                    .ok_or_else(|| de::Error::invalid_length(1, &self))?;
                if seq.next_element::<f64>()?.is_some() {
                    return Err(de::Error::invalid_length(3, &self));
                }
                Ok(RawDirection::Vector([x, y]))
            }
        }
        d.deserialize_any(V)
    }
}

/// Gait names become file names, C identifiers and the binary table's
/// name field.
fn valid_name(name: &str) -> bool {
    !name.is_empty()
        && name.len() <= MAX_NAME_BYTES
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_')
}

fn validate(raw: RawGait, at: (u64, u64), path: &Path) -> Result<GaitSpec, GaitFileError> {
    let f = Fields::new(path);
    if !valid_name(&raw.name.value) {
        return f.fail(
            position(&raw.name),
            format!(
                "name '{}' must be 1 to {MAX_NAME_BYTES} ASCII letters, digits, '-' or '_' (it names the exported files)",
                raw.name.value
            ),
        );
    }
    let (direction, turn) = motion(&f, raw.direction.as_ref(), raw.turn.as_ref(), at)?;
    let swing_order = match &raw.swing_order {
        None => DEFAULT_SWING_ORDER,
        Some(order) => swing_order(&f, order)?,
    };
    let reach_fraction = fraction_or(&f, raw.reach_fraction.as_ref(), "reach_fraction", 0.75)?;
    let reach_clearance_mm = f.within_or(
        raw.reach_clearance_mm.as_ref(),
        "reach_clearance_mm",
        DISTANCE_MM,
        0.0,
    )?;
    let stance_height_mm = f.within(&raw.stance_height_mm, "stance_height_mm", POSITION_MM)?;
    if stance_height_mm >= 0.0 {
        return f.fail(
            position(&raw.stance_height_mm),
            format!(
                "stance_height_mm is the body-frame z of the feet and must be negative (feet below the body), got {stance_height_mm}"
            ),
        );
    }
    let lift_height_mm = f.within(&raw.lift_height_mm, "lift_height_mm", LIFT_MM)?;
    let neutral = match &raw.neutral {
        None => NeutralRule::Robot,
        Some(n) => neutral(&f, n)?,
    };
    let cycle_time_ms = raw
        .cycle_time_ms
        .as_ref()
        .map(|c| f.within(c, "cycle_time_ms", CYCLE_TIME_MS))
        .transpose()?;
    let (frames, timing) = match (&raw.timing, &raw.frames, cycle_time_ms) {
        (None, Some(frames), Some(cycle_time_ms)) => (
            frame_counts(&f, &frames.value)?,
            Timing::Uniform { cycle_time_ms },
        ),
        (None, None, _) => {
            return f.fail(
                at,
                "missing field `frames`; give the frames per phase, or `timing` to time them from the servo limits".to_string(),
            );
        }
        (None, Some(_), None) => {
            return f.fail(
                at,
                "missing field `cycle_time_ms`; give the cycle time, or `timing` to time the frames from the servo limits".to_string(),
            );
        }
        (Some(t), frames, min_cycle_time_ms) => {
            let frames = match frames {
                Some(frames) => frame_counts(&f, &frames.value)?,
                None => FrameCounts {
                    swing: 3,
                    push: 1,
                    sway: 1,
                },
            };
            let frame_period_ms = f.within_or(
                t.value.frame_period_ms.as_ref(),
                "timing.frame_period_ms",
                FRAME_PERIOD_MS,
                ServoTiming::DEFAULT_FRAME_PERIOD_MS,
            )?;
            let limit_fraction = fraction_or(
                &f,
                t.value.limit_fraction.as_ref(),
                "timing.limit_fraction",
                ServoTiming::DEFAULT_LIMIT_FRACTION,
            )?;
            (
                frames,
                Timing::Servo(ServoTiming {
                    frame_period_ms,
                    limit_fraction,
                    min_cycle_time_ms,
                }),
            )
        }
    };
    let min_stability_margin_mm =
        f.finite(&raw.min_stability_margin_mm, "min_stability_margin_mm")?;
    if min_stability_margin_mm < 0.0 {
        return f.fail(
            position(&raw.min_stability_margin_mm),
            format!(
                "min_stability_margin_mm must be >= 0 (a negative margin means the robot tips), got {min_stability_margin_mm}"
            ),
        );
    }
    f.within(
        &raw.min_stability_margin_mm,
        "min_stability_margin_mm",
        DISTANCE_MM,
    )?;
    let max_joint_step_deg = f.within_or(
        raw.max_joint_step_deg.as_ref(),
        "max_joint_step_deg",
        JOINT_STEP_DEG,
        15.0,
    )?;
    let min_swing_clearance_mm = f.within_or(
        raw.min_swing_clearance_mm.as_ref(),
        "min_swing_clearance_mm",
        DISTANCE_MM,
        DEFAULT_MIN_SWING_CLEARANCE_MM,
    )?;
    Ok(GaitSpec {
        name: raw.name.value,
        description: raw.description,
        direction,
        turn,
        swing_order,
        reach_fraction,
        reach_clearance_mm,
        stance_height_mm,
        lift_height_mm,
        neutral,
        frames,
        push: match raw.push {
            None | Some(RawPush::Single) => PushStyle::Single,
            Some(RawPush::Shared) => PushStyle::Shared,
        },
        sway: raw.sway.unwrap_or(true),
        timing,
        min_stability_margin_mm,
        max_joint_step_deg,
        min_swing_clearance_mm,
        sag_compensation: raw.sag_compensation.unwrap_or(false),
        knee: raw.knee.map(|k| match k {
            RawKnee::Up => Knee::Up,
            RawKnee::Down => Knee::Down,
        }),
    })
}

/// A fraction in (0, 1], or `default` when the file gives none.
fn fraction_or(
    f: &Fields<'_>,
    v: Option<&Num>,
    what: &str,
    default: f64,
) -> Result<f64, GaitFileError> {
    let Some(v) = v else {
        return Ok(default);
    };
    let x = f.finite(v, what)?;
    if !(x > 0.0 && x <= 1.0) {
        return f.fail(position(v), format!("{what} must lie in (0, 1], got {x}"));
    }
    Ok(x)
}

/// The paper's forward order, Leg1 → Leg3 → Leg4 → Leg2.
const DEFAULT_SWING_ORDER: [LegId; 4] = [
    LegId::FrontRight,
    LegId::BackLeft,
    LegId::BackRight,
    LegId::FrontLeft,
];

/// `direction` and `turn` together: a straight gait (a direction), a turn
/// in place (a turn without a direction or radius), or a curved walk (a
/// direction and a turn with `radius_mm`).
fn motion(
    f: &Fields<'_>,
    direction_raw: Option<&Spanned<RawDirection>>,
    turn_raw: Option<&Spanned<RawTurn>>,
    at: (u64, u64),
) -> Result<(TravelDirection, Option<TurnSpec>), GaitFileError> {
    let direction = direction_raw.map(|d| direction(f, d)).transpose()?;
    let Some(turn_raw) = turn_raw else {
        return match direction {
            Some(d) => Ok((d, None)),
            None => f.fail(
                at,
                "missing field `direction`; give the travel direction, or `turn` to turn in place"
                    .to_string(),
            ),
        };
    };
    let t = &turn_raw.value;
    let sense = match t.towards {
        RawSense::Left => TurnSense::Left,
        RawSense::Right => TurnSense::Right,
    };
    let centre = match &t.centre_mm {
        None => None,
        Some([x, y]) => Some(Point2::new(
            f.within(x, "turn.centre_mm", POSITION_MM)?,
            f.within(y, "turn.centre_mm", POSITION_MM)?,
        )),
    };
    let radius = t
        .radius_mm
        .as_ref()
        .map(|r| f.within(r, "turn.radius_mm", RADIUS_MM))
        .transpose()?;
    let max_angle_rad = t
        .max_deg_per_cycle
        .as_ref()
        .map(|m| f.within(m, "turn.max_deg_per_cycle", TURN_CAP_DEG))
        .transpose()?
        .map(crate::units::deg_to_rad);
    match (direction, centre, radius) {
        (_, Some(_), Some(_)) => f.fail(
            position(turn_raw),
            "turn gives both centre_mm (a turn in place) and radius_mm (a curved walk); give one"
                .to_string(),
        ),
        (None, _, Some(_)) => f.fail(
            position(turn_raw),
            "turn.radius_mm is the radius of a curved walk and needs a `direction`; omit it to turn in place".to_string(),
        ),
        (Some(_), _, None) => f.fail(
            position(turn_raw),
            "a turn with a `direction` is a curved walk and needs turn.radius_mm; omit `direction` to turn in place".to_string(),
        ),
        (None, centre, None) => Ok((
            TravelDirection {
                name: None,
                unit_body: Vector2::zeros(),
            },
            Some(TurnSpec {
                sense,
                centre_body_mm: centre.unwrap_or_else(Point2::origin),
                radius_mm: None,
                max_angle_rad,
            }),
        )),
        (Some(d), None, Some(r)) => {
            // The centre lies `r` to the turning side of the path.
            let left = Vector2::new(-d.unit_body.y, d.unit_body.x);
            Ok((
                d,
                Some(TurnSpec {
                    sense,
                    // (+ 0 turns a −0 into 0, for the printed centre.)
                    centre_body_mm: Point2::from(left * (r * sense.sign())).map(|v| v + 0.0),
                    radius_mm: Some(r),
                    max_angle_rad,
                }),
            ))
        }
    }
}

/// `direction`: a name, or a unit vector in the body x–y plane.
fn direction(
    f: &Fields<'_>,
    raw: &Spanned<RawDirection>,
) -> Result<TravelDirection, GaitFileError> {
    match &raw.value {
        RawDirection::Named(name) => {
            let named = match name.as_str() {
                "forward" => Direction::Forward,
                "backward" => Direction::Backward,
                "left" => Direction::Left,
                "right" => Direction::Right,
                other => {
                    return f.fail(
                        position(raw),
                        format!(
                            "direction '{other}' is not forward, backward, left, right or a vector [x, y]"
                        ),
                    );
                }
            };
            let u = named.unit_body();
            Ok(TravelDirection {
                name: Some(named),
                unit_body: Vector2::new(u.x, u.y),
            })
        }
        RawDirection::Vector([x, y]) => {
            let v = Vector2::new(*x, *y);
            let n = v.norm();
            if !n.is_finite() || n < 1e-9 {
                return f.fail(
                    position(raw),
                    format!("direction [{x}, {y}] must be a finite, non-zero vector"),
                );
            }
            if (n - 1.0).abs() > 1e-6 {
                return f.fail(
                    position(raw),
                    format!(
                        "direction [{x}, {y}] must be a unit vector (its length is {n:.6}); e.g. [{:.6}, {:.6}]",
                        x / n,
                        y / n
                    ),
                );
            }
            Ok(TravelDirection {
                name: None,
                unit_body: v / n,
            })
        }
    }
}

/// `swing_order`: all four legs, once each.
fn swing_order(f: &Fields<'_>, order: &Spanned<Vec<u8>>) -> Result<[LegId; 4], GaitFileError> {
    let at = position(order);
    let mut seen = [false; 4];
    let mut legs = Vec::with_capacity(4);
    for &n in &order.value {
        let Some(leg) = LegId::from_number(n) else {
            return f.fail(
                at,
                format!("swing_order holds {n}; legs are 1 (FR), 2 (FL), 3 (BL), 4 (BR)"),
            );
        };
        if seen[leg.index()] {
            return f.fail(
                at,
                format!("swing_order names leg {n} twice; each leg must swing once per cycle"),
            );
        }
        seen[leg.index()] = true;
        legs.push(leg);
    }
    <[LegId; 4]>::try_from(legs).or_else(|v| {
        f.fail(
            at,
            format!(
                "swing_order must name all four legs once, e.g. [1, 3, 4, 2]; it has {}",
                v.len()
            ),
        )
    })
}

/// `neutral`: the robot's, one reach for every leg, or four feet.
fn neutral(f: &Fields<'_>, n: &Spanned<RawNeutral>) -> Result<NeutralRule, GaitFileError> {
    match &n.value {
        RawNeutral::Robot => Ok(NeutralRule::Robot),
        RawNeutral::ReachMm(r) => {
            if !(r.is_finite() && *r > 0.0 && *r <= DISTANCE_MM.max) {
                return f.fail(
                    position(n),
                    format!(
                        "neutral reach_mm must be a positive finite number up to {} mm, got {r}",
                        DISTANCE_MM.max
                    ),
                );
            }
            Ok(NeutralRule::ReachMm(*r))
        }
        RawNeutral::FeetBodyMm(feet) => {
            if feet.iter().flatten().any(|&v| !POSITION_MM.contains(v)) {
                return f.fail(
                    position(n),
                    format!(
                        "neutral feet_body_mm must hold four [x, y] pairs, each within {}",
                        POSITION_MM.describe()
                    ),
                );
            }
            Ok(NeutralRule::FeetBody(feet.map(|[x, y]| Point2::new(x, y))))
        }
    }
}

/// `frames`: at least 3 per swing (lift, carry, place), 1 per push and sway.
fn frame_counts(f: &Fields<'_>, raw: &RawFrames) -> Result<FrameCounts, GaitFileError> {
    if raw.swing.value < 3 {
        return f.fail(
            position(&raw.swing),
            format!(
                "frames.swing must be at least 3 (lift, carry, place), got {}",
                raw.swing.value
            ),
        );
    }
    let counts = [(&raw.swing, "frames.swing"), (&raw.push, "frames.push")];
    for (count, what) in counts
        .into_iter()
        .chain(raw.sway.as_ref().map(|s| (s, "frames.sway")))
    {
        if count.value > MAX_PHASE_FRAMES {
            return f.fail(
                position(count),
                format!(
                    "{what} must be at most {MAX_PHASE_FRAMES} (a cycle of at most {} frames), got {}",
                    12 * MAX_PHASE_FRAMES,
                    count.value
                ),
            );
        }
    }
    if raw.push.value < 1 {
        return f.fail(
            position(&raw.push),
            "frames.push must be at least 1".to_string(),
        );
    }
    let sway = match &raw.sway {
        None => raw.push.value,
        Some(s) if s.value >= 1 => s.value,
        Some(s) => {
            return f.fail(position(s), "frames.sway must be at least 1".to_string());
        }
    };
    Ok(FrameCounts {
        swing: raw.swing.value,
        push: raw.push.value,
        sway,
    })
}
