//! Gait file (YAML) → validated [`GaitSpec`]. Format: docs/gait-format.md.
//!
//! As strict as the robot loader: unknown fields, missing fields, wrong
//! types and bad values are errors naming the file, line and column.

use std::fmt;
use std::path::Path;

use nalgebra::{Point2, Vector2};
use serde::Deserialize;
use serde::de::{self, Deserializer, SeqAccess, Visitor};

use super::{FrameCounts, GaitSpec, NeutralRule, PushStyle, TravelDirection};
use crate::reach::Direction;
use crate::robot::{Knee, LegId};
use crate::yaml::{self, FileError, Spanned, position};

/// Why a gait file could not be loaded (file, line, column, message).
pub type GaitFileError = FileError;

/// Loads and validates a gait file.
pub fn load(path: &Path) -> Result<GaitSpec, GaitFileError> {
    load_str(&yaml::read(path, "gait file")?, path)
}

/// Validates a gait description given as text; `path` names it in errors.
pub fn load_str(text: &str, path: &Path) -> Result<GaitSpec, GaitFileError> {
    let raw: RawGait = yaml::parse(text, path)?;
    validate(raw, path)
}

type Num = Spanned<f64>;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawGait {
    name: Spanned<String>,
    #[serde(default)]
    description: String,
    direction: Spanned<RawDirection>,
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
    frames: Spanned<RawFrames>,
    #[serde(default)]
    push: Option<RawPush>,
    #[serde(default)]
    sway: Option<bool>,
    cycle_time_ms: Num,
    min_stability_margin_mm: Num,
    #[serde(default)]
    max_joint_step_deg: Option<Num>,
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
enum RawPush {
    Single,
    Shared,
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

/// Gait names become file names and C identifiers.
fn valid_name(name: &str) -> bool {
    !name.is_empty()
        && name.len() <= 31
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_')
}

fn validate(raw: RawGait, path: &Path) -> Result<GaitSpec, GaitFileError> {
    let err = |at: (u64, u64), message: String| FileError::invalid(path, at, message);
    let finite = |v: &Num, what: &str| -> Result<f64, GaitFileError> {
        if v.value.is_finite() {
            Ok(v.value)
        } else {
            Err(err(
                position(v),
                format!("{what} must be a finite number, got {}", v.value),
            ))
        }
    };
    let positive = |v: &Num, what: &str| -> Result<f64, GaitFileError> {
        let x = finite(v, what)?;
        if x > 0.0 {
            Ok(x)
        } else {
            Err(err(
                position(v),
                format!("{what} must be positive, got {x}"),
            ))
        }
    };

    if !valid_name(&raw.name.value) {
        return Err(err(
            position(&raw.name),
            format!(
                "name '{}' must be 1 to 31 ASCII letters, digits, '-' or '_' (it names the exported files)",
                raw.name.value
            ),
        ));
    }
    let direction = match &raw.direction.value {
        RawDirection::Named(name) => {
            let named = match name.as_str() {
                "forward" => Direction::Forward,
                "backward" => Direction::Backward,
                "left" => Direction::Left,
                "right" => Direction::Right,
                other => {
                    return Err(err(
                        position(&raw.direction),
                        format!(
                            "direction '{other}' is not forward, backward, left, right or a vector [x, y]"
                        ),
                    ));
                }
            };
            let u = named.unit_body();
            TravelDirection {
                name: Some(named),
                unit_body: Vector2::new(u.x, u.y),
            }
        }
        RawDirection::Vector([x, y]) => {
            let v = Vector2::new(*x, *y);
            let n = v.norm();
            if !n.is_finite() || n < 1e-9 {
                return Err(err(
                    position(&raw.direction),
                    format!("direction [{x}, {y}] must be a finite, non-zero vector"),
                ));
            }
            if (n - 1.0).abs() > 1e-6 {
                return Err(err(
                    position(&raw.direction),
                    format!(
                        "direction [{x}, {y}] must be a unit vector (its length is {n:.6}); e.g. [{:.6}, {:.6}]",
                        x / n,
                        y / n
                    ),
                ));
            }
            TravelDirection {
                name: None,
                unit_body: v / n,
            }
        }
    };

    let swing_order = match &raw.swing_order {
        None => [
            LegId::FrontRight,
            LegId::BackLeft,
            LegId::BackRight,
            LegId::FrontLeft,
        ],
        Some(order) => {
            let mut seen = [false; 4];
            let mut legs = Vec::with_capacity(4);
            for &n in &order.value {
                let Some(leg) = LegId::from_number(n) else {
                    return Err(err(
                        position(order),
                        format!("swing_order holds {n}; legs are 1 (FR), 2 (FL), 3 (BL), 4 (BR)"),
                    ));
                };
                if seen[leg.index()] {
                    return Err(err(
                        position(order),
                        format!(
                            "swing_order names leg {n} twice; each leg must swing once per cycle"
                        ),
                    ));
                }
                seen[leg.index()] = true;
                legs.push(leg);
            }
            match <[LegId; 4]>::try_from(legs) {
                Ok(a) => a,
                Err(v) => {
                    return Err(err(
                        position(order),
                        format!(
                            "swing_order must name all four legs once, e.g. [1, 3, 4, 2]; it has {}",
                            v.len()
                        ),
                    ));
                }
            }
        }
    };

    let reach_fraction = match &raw.reach_fraction {
        None => 0.75,
        Some(f) => {
            let v = finite(f, "reach_fraction")?;
            if !(v > 0.0 && v <= 1.0) {
                return Err(err(
                    position(f),
                    format!("reach_fraction must lie in (0, 1], got {v}"),
                ));
            }
            v
        }
    };

    let reach_clearance_mm = match &raw.reach_clearance_mm {
        None => 0.0,
        Some(c) => {
            let v = finite(c, "reach_clearance_mm")?;
            if v < 0.0 {
                return Err(err(
                    position(c),
                    format!("reach_clearance_mm must be >= 0, got {v}"),
                ));
            }
            v
        }
    };
    let stance_height_mm = finite(&raw.stance_height_mm, "stance_height_mm")?;
    if stance_height_mm >= 0.0 {
        return Err(err(
            position(&raw.stance_height_mm),
            format!(
                "stance_height_mm is the body-frame z of the feet and must be negative (feet below the body), got {stance_height_mm}"
            ),
        ));
    }
    let lift_height_mm = positive(&raw.lift_height_mm, "lift_height_mm")?;

    let neutral = match &raw.neutral {
        None => NeutralRule::Robot,
        Some(n) => match &n.value {
            RawNeutral::Robot => NeutralRule::Robot,
            RawNeutral::ReachMm(r) => {
                if !(r.is_finite() && *r > 0.0) {
                    return Err(err(
                        position(n),
                        format!("neutral reach_mm must be a positive finite number, got {r}"),
                    ));
                }
                NeutralRule::ReachMm(*r)
            }
            RawNeutral::FeetBodyMm(feet) => {
                if feet.iter().flatten().any(|v| !v.is_finite()) {
                    return Err(err(
                        position(n),
                        "neutral feet_body_mm must hold four finite [x, y] pairs".to_string(),
                    ));
                }
                NeutralRule::FeetBody(feet.map(|[x, y]| Point2::new(x, y)))
            }
        },
    };

    let f = &raw.frames.value;
    if f.swing.value < 3 {
        return Err(err(
            position(&f.swing),
            format!(
                "frames.swing must be at least 3 (lift, carry, place), got {}",
                f.swing.value
            ),
        ));
    }
    if f.push.value < 1 {
        return Err(err(
            position(&f.push),
            "frames.push must be at least 1".to_string(),
        ));
    }
    let sway_frames = match &f.sway {
        None => f.push.value,
        Some(s) if s.value >= 1 => s.value,
        Some(s) => {
            return Err(err(
                position(s),
                "frames.sway must be at least 1".to_string(),
            ));
        }
    };

    let cycle_time_ms = positive(&raw.cycle_time_ms, "cycle_time_ms")?;
    let min_stability_margin_mm = finite(&raw.min_stability_margin_mm, "min_stability_margin_mm")?;
    if min_stability_margin_mm < 0.0 {
        return Err(err(
            position(&raw.min_stability_margin_mm),
            format!(
                "min_stability_margin_mm must be >= 0 (a negative margin means the robot tips), got {min_stability_margin_mm}"
            ),
        ));
    }
    let max_joint_step_deg = match &raw.max_joint_step_deg {
        None => 15.0,
        Some(v) => positive(v, "max_joint_step_deg")?,
    };

    Ok(GaitSpec {
        name: raw.name.value,
        description: raw.description,
        direction,
        swing_order,
        reach_fraction,
        reach_clearance_mm,
        stance_height_mm,
        lift_height_mm,
        neutral,
        frames: FrameCounts {
            swing: f.swing.value,
            push: f.push.value,
            sway: sway_frames,
        },
        push: match raw.push {
            None | Some(RawPush::Single) => PushStyle::Single,
            Some(RawPush::Shared) => PushStyle::Shared,
        },
        sway: raw.sway.unwrap_or(true),
        cycle_time_ms,
        min_stability_margin_mm,
        max_joint_step_deg,
        knee: raw.knee.map(|k| match k {
            RawKnee::Up => Knee::Up,
            RawKnee::Down => Knee::Down,
        }),
    })
}
