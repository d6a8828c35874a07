//! The controller policy file (`robots/controller.yaml`,
//! docs/controller.md): when the path counts as blocked or clear, how the
//! robot gets around an obstacle, and how often temperature is reported.
//!
//! Two kinds of policy: a fixed order of avoidance steps (`avoid:`, e.g.
//! left, then right, then back), or steering from the readings (`steer:`:
//! turn or strafe toward the side whose sensors read farther, back off
//! first when both sides are close).

use std::path::Path;

use serde::Deserialize;

use super::Gait;
use crate::io::yaml::{self, FileError, Spanned, position};

/// Why a policy file could not be loaded (file, line, column, message).
pub type PolicyError = FileError;

/// One way around an obstacle.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct AvoidStep {
    /// The gait walked (never forward).
    pub gait: Gait,
    /// Most cycles walked in this step.
    pub cycles: u32,
    /// End the step early once the path ahead is clear (then walk
    /// [`Policy::after_clear_cycles`] more cycles and resume forward).
    /// When false the step always walks `cycles` cycles.
    pub until_clear: bool,
}

/// How a steering policy gets around an obstacle.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Response {
    /// Turn in place toward the freer side (turn-left / turn-right).
    Turn,
    /// Walk sideways toward the freer side (left / right).
    Strafe,
}

/// A side, for a steering policy's tie-break.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Side {
    /// The robot's left (+y).
    Left,
    /// The robot's right (−y).
    Right,
}

impl Side {
    /// The turn in place toward this side.
    pub fn turn_gait(self) -> Gait {
        match self {
            Side::Left => Gait::TurnLeft,
            Side::Right => Gait::TurnRight,
        }
    }

    /// The sideways walk toward this side.
    pub fn strafe_gait(self) -> Gait {
        match self {
            Side::Left => Gait::Left,
            Side::Right => Gait::Right,
        }
    }

    /// The sensors that look to this side.
    pub fn sensors(self) -> crate::robot::SensorSide {
        match self {
            Side::Left => crate::robot::SensorSide::Left,
            Side::Right => crate::robot::SensorSide::Right,
        }
    }
}

/// The `steer:` section: the response chosen from the readings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Steer {
    /// Turn or strafe toward the freer side.
    pub response: Response,
    /// The side taken when both sides read the same, or when no sensor
    /// looks to one side (a robot with one sensor straight ahead).
    pub prefer: Side,
    /// Most cycles of one response while the path stays blocked; then a
    /// new response is chosen from the readings.
    pub cycles: u32,
    /// Cycles the response goes on after the path is clear.
    pub after_clear_cycles: u32,
    /// When both sides read this close or closer (cm), back off first.
    pub back_off_below_cm: f64,
    /// The backing-off step (walked for its `cycles`).
    pub back_off: AvoidStep,
    /// Most responses in one episode; then the robot stops.
    pub max_responses: u32,
    /// Turning back to the course after a turn, when given.
    pub heading_return: Option<HeadingReturn>,
}

/// Turning back to the course (the heading the robot started with) once
/// an obstacle is passed: after `after_cycles` forward cycles with the
/// path clear, the robot turns one cycle at a time toward the course while
/// the sensors on that side read farther than `clear_cm` (or see nothing),
/// and walks forward again once the heading is within half a turn cycle of
/// it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HeadingReturn {
    /// Forward cycles after a response before turning back.
    pub after_cycles: u32,
    /// The side turned to must read farther than this (cm).
    pub clear_cm: f64,
}

impl Steer {
    /// The response to `ranges`: back off when the sensors of both sides
    /// read [`Steer::back_off_below_cm`] or closer, else turn (or strafe)
    /// toward the side whose nearest echo is farther (no echo is
    /// farthest); on a tie, or without sensors looking to the sides, the
    /// side toward the course (`course`, when the heading is off it) or
    /// else the preferred side.
    pub fn respond(&self, ranges: &super::Ranges, course: Option<Side>) -> AvoidStep {
        use crate::robot::SensorSide;
        let far = |d: Option<f64>| d.unwrap_or(f64::INFINITY);
        let left = far(ranges.nearest_on_cm(SensorSide::Left));
        let right = far(ranges.nearest_on_cm(SensorSide::Right));
        if left <= self.back_off_below_cm && right <= self.back_off_below_cm {
            return self.back_off;
        }
        let side = if left > right {
            Side::Left
        } else if right > left {
            Side::Right
        } else {
            course.unwrap_or(self.prefer)
        };
        let gait = match self.response {
            Response::Turn => side.turn_gait(),
            Response::Strafe => side.strafe_gait(),
        };
        AvoidStep {
            gait,
            cycles: self.cycles,
            until_clear: true,
        }
    }

    /// The gaits it can walk besides forward.
    pub fn gaits(&self) -> [Gait; 3] {
        match self.response {
            Response::Turn => [Gait::TurnLeft, Gait::TurnRight, self.back_off.gait],
            Response::Strafe => [Gait::Left, Gait::Right, self.back_off.gait],
        }
    }
}

/// A validated controller policy.
#[derive(Debug, Clone, PartialEq)]
pub struct Policy {
    /// An obstacle at this distance or closer blocks the path (cm).
    pub threshold_cm: f64,
    /// The path is clear when the distance is above this (cm, ≥ the
    /// threshold; no echo is clear).
    pub clear_cm: f64,
    /// The avoidance steps, tried in order while the path stays blocked
    /// (empty for a steering policy).
    pub avoid: Vec<AvoidStep>,
    /// Steering from the readings, in place of the fixed order.
    pub steer: Option<Steer>,
    /// Cycles an avoidance gait keeps walking after the path cleared, so
    /// that the whole body, not just the sensor, passes the obstacle.
    pub after_clear_cycles: u32,
    /// Forward cycles without an obstacle after which an avoidance episode
    /// is over (the next obstacle starts again at the first step).
    pub episode_cycles: u32,
    /// Period of the temperature records (ms).
    pub temperature_period_ms: u32,
}

impl Default for Policy {
    /// The steering policy shipped in `robots/controller.yaml`
    /// ([`Policy::steering`]).
    fn default() -> Policy {
        Policy::steering()
    }
}

impl Policy {
    /// Steering toward the freer side by turning in place, as shipped in
    /// `robots/controller.yaml`.
    pub fn steering() -> Policy {
        Policy {
            avoid: Vec::new(),
            steer: Some(Steer {
                response: Response::Turn,
                prefer: Side::Left,
                cycles: 6,
                after_clear_cycles: 0,
                back_off_below_cm: 25.0,
                back_off: AvoidStep {
                    gait: Gait::Backward,
                    cycles: 2,
                    until_clear: false,
                },
                max_responses: 8,
                heading_return: Some(HeadingReturn {
                    after_cycles: 4,
                    clear_cm: 100.0,
                }),
            }),
            ..Policy::fixed_order()
        }
    }

    /// The fixed order left → right → back, as shipped in
    /// `robots/controller-fixed.yaml` (the paper gives no order; this was
    /// spider-kit's first policy).
    pub fn fixed_order() -> Policy {
        Policy {
            threshold_cm: 30.0,
            clear_cm: 30.0,
            avoid: vec![
                AvoidStep {
                    gait: Gait::Left,
                    cycles: 5,
                    until_clear: true,
                },
                AvoidStep {
                    gait: Gait::Right,
                    cycles: 8,
                    until_clear: true,
                },
                AvoidStep {
                    gait: Gait::Backward,
                    cycles: 3,
                    until_clear: false,
                },
            ],
            steer: None,
            after_clear_cycles: 2,
            episode_cycles: 3,
            temperature_period_ms: 500,
        }
    }

    /// The gaits the policy can walk: forward, then the avoidance gaits.
    pub fn gaits(&self) -> Vec<Gait> {
        let mut g = vec![Gait::Forward];
        let steered = self.steer.iter().flat_map(Steer::gaits);
        for s in self.avoid.iter().map(|s| s.gait).chain(steered) {
            if !g.contains(&s) {
                g.push(s);
            }
        }
        g
    }
}

type Num = Spanned<f64>;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawPolicy {
    obstacle: RawObstacle,
    #[serde(default)]
    avoid: Option<Spanned<Vec<Spanned<RawStep>>>>,
    #[serde(default)]
    steer: Option<Spanned<RawSteer>>,
    after_clear_cycles: Spanned<u32>,
    episode_cycles: Spanned<u32>,
    monitor: RawMonitor,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawObstacle {
    threshold_cm: Num,
    #[serde(default)]
    clear_cm: Option<Num>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawStep {
    gait: Spanned<String>,
    cycles: Spanned<u32>,
    #[serde(default)]
    until_clear: Option<bool>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSteer {
    response: Spanned<String>,
    #[serde(default)]
    prefer: Option<Spanned<String>>,
    cycles: Spanned<u32>,
    #[serde(default)]
    after_clear_cycles: Option<Spanned<u32>>,
    back_off: Spanned<RawBackOff>,
    max_responses: Spanned<u32>,
    #[serde(default)]
    heading_return: Option<Spanned<RawHeadingReturn>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawHeadingReturn {
    after_cycles: Spanned<u32>,
    clear_cm: Num,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawBackOff {
    below_cm: Num,
    gait: Spanned<String>,
    cycles: Spanned<u32>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawMonitor {
    temperature_period_ms: Spanned<u32>,
}

/// Loads and validates a policy file.
pub fn load(path: &Path) -> Result<Policy, PolicyError> {
    load_str(&yaml::read(path, "controller policy")?, path)
}

/// Validates a policy given as text; `path` is only used in messages.
pub fn load_str(text: &str, path: &Path) -> Result<Policy, PolicyError> {
    let raw: RawPolicy = yaml::parse(text, path)?;
    let err = |at: (u64, u64), msg: String| Err(FileError::invalid(path, at, msg));
    let t = &raw.obstacle.threshold_cm;
    if !t.value.is_finite() || t.value <= 0.0 {
        return err(
            position(t),
            format!(
                "obstacle.threshold_cm must be a positive number, got {}",
                t.value
            ),
        );
    }
    let clear_cm = match &raw.obstacle.clear_cm {
        None => t.value,
        Some(c) if c.value.is_finite() && c.value >= t.value => c.value,
        Some(c) => {
            return err(
                position(c),
                format!(
                    "obstacle.clear_cm must be a number at least threshold_cm ({}), got {}",
                    t.value, c.value
                ),
            );
        }
    };
    let (avoid, steer) = match (&raw.avoid, &raw.steer) {
        (Some(_), Some(st)) => {
            return err(
                position(st),
                "give either avoid (a fixed order of steps) or steer (respond to the readings), not both"
                    .to_string(),
            );
        }
        (None, None) => {
            return err(
                (1, 1),
                "the policy needs avoid (a fixed order of steps) or steer (respond to the readings)"
                    .to_string(),
            );
        }
        (Some(list), None) => (avoid_steps(&list.value, path)?, None),
        (None, Some(st)) => (
            Vec::new(),
            Some(steer(st, raw.after_clear_cycles.value, path)?),
        ),
    };
    let period = &raw.monitor.temperature_period_ms;
    if period.value == 0 {
        return err(
            position(period),
            "monitor.temperature_period_ms must be at least 1".to_string(),
        );
    }
    Ok(Policy {
        threshold_cm: t.value,
        clear_cm,
        avoid,
        steer,
        after_clear_cycles: raw.after_clear_cycles.value,
        episode_cycles: raw.episode_cycles.value,
        temperature_period_ms: period.value,
    })
}

/// The gait named at `at`, which must be one of `allowed`.
fn named_gait(
    name: &Spanned<String>,
    allowed: &[Gait],
    what: &str,
    path: &Path,
) -> Result<Gait, PolicyError> {
    let list: Vec<&str> = allowed.iter().map(|g| g.name()).collect();
    match Gait::from_name(&name.value) {
        Some(g) if allowed.contains(&g) => Ok(g),
        _ => Err(FileError::invalid(
            path,
            position(name),
            format!(
                "{what} must be one of {}, got '{}'",
                list.join(", "),
                name.value
            ),
        )),
    }
}

/// The steps of a fixed-order policy.
fn avoid_steps(raw: &[Spanned<RawStep>], path: &Path) -> Result<Vec<AvoidStep>, PolicyError> {
    let err = |at: (u64, u64), msg: String| Err(FileError::invalid(path, at, msg));
    let mut avoid = Vec::with_capacity(raw.len());
    for step in raw {
        let s = &step.value;
        if s.gait.value == Gait::Forward.name() {
            return err(
                position(&s.gait),
                "avoid gait must not be forward: forward is what is being avoided".to_string(),
            );
        }
        let gait = named_gait(&s.gait, &Gait::ALL[1..], "avoid gait", path)?;
        if s.cycles.value == 0 {
            return err(
                position(&s.cycles),
                "avoid cycles must be at least 1".to_string(),
            );
        }
        avoid.push(AvoidStep {
            gait,
            cycles: s.cycles.value,
            until_clear: s.until_clear.unwrap_or(true),
        });
    }
    Ok(avoid)
}

/// The `steer:` section; `after_clear_cycles` is the policy's default.
fn steer(
    raw: &Spanned<RawSteer>,
    after_clear_cycles: u32,
    path: &Path,
) -> Result<Steer, PolicyError> {
    let err = |at: (u64, u64), msg: String| Err(FileError::invalid(path, at, msg));
    let s = &raw.value;
    let response = match s.response.value.as_str() {
        "turn" => Response::Turn,
        "strafe" => Response::Strafe,
        other => {
            return err(
                position(&s.response),
                format!("steer.response must be turn or strafe, got '{other}'"),
            );
        }
    };
    let prefer = match s.prefer.as_ref().map(|p| (p.value.as_str(), position(p))) {
        None | Some(("left", _)) => Side::Left,
        Some(("right", _)) => Side::Right,
        Some((other, at)) => {
            return err(
                at,
                format!("steer.prefer must be left or right, got '{other}'"),
            );
        }
    };
    for (v, what) in [
        (&s.cycles, "steer.cycles"),
        (&s.back_off.value.cycles, "steer.back_off.cycles"),
        (&s.max_responses, "steer.max_responses"),
    ] {
        if v.value == 0 {
            return err(position(v), format!("{what} must be at least 1"));
        }
    }
    let b = &s.back_off.value;
    if !b.below_cm.value.is_finite() || b.below_cm.value < 0.0 {
        return err(
            position(&b.below_cm),
            format!(
                "steer.back_off.below_cm must be a distance of 0 cm or more, got {}",
                b.below_cm.value
            ),
        );
    }
    let heading_return = match &s.heading_return {
        None => None,
        Some(h) => {
            let c = &h.value.clear_cm;
            if !c.value.is_finite() || c.value <= 0.0 {
                return err(
                    position(c),
                    format!(
                        "steer.heading_return.clear_cm must be a positive distance, got {}",
                        c.value
                    ),
                );
            }
            Some(HeadingReturn {
                after_cycles: h.value.after_cycles.value,
                clear_cm: c.value,
            })
        }
    };
    let gait = named_gait(
        &b.gait,
        &[
            Gait::Backward,
            Gait::Left,
            Gait::Right,
            Gait::TurnLeft,
            Gait::TurnRight,
        ],
        "steer.back_off.gait",
        path,
    )?;
    Ok(Steer {
        response,
        prefer,
        cycles: s.cycles.value,
        after_clear_cycles: s
            .after_clear_cycles
            .as_ref()
            .map_or(after_clear_cycles, |c| c.value),
        back_off_below_cm: b.below_cm.value,
        back_off: AvoidStep {
            gait,
            cycles: b.cycles.value,
            until_clear: false,
        },
        max_responses: s.max_responses.value,
        heading_return,
    })
}
