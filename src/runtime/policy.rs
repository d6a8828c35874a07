//! The controller policy file (`robots/controller.yaml`,
//! docs/controller.md): when the path counts as blocked or clear, which
//! gaits are tried to get around an obstacle, in what order and for how
//! long, and how often temperature is reported.

use std::path::Path;

use serde::Deserialize;

use super::Gait;
use crate::io::yaml::{self, FileError, Spanned, position};

/// Why a policy file could not be loaded (file, line, column, message).
pub type PolicyError = FileError;

/// One way around an obstacle.
#[derive(Debug, Clone, Copy, PartialEq)]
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

/// A validated controller policy.
#[derive(Debug, Clone, PartialEq)]
pub struct Policy {
    /// An obstacle at this distance or closer blocks the path (cm).
    pub threshold_cm: f64,
    /// The path is clear when the distance is above this (cm, ≥ the
    /// threshold; no echo is clear).
    pub clear_cm: f64,
    /// The avoidance steps, tried in order while the path stays blocked.
    pub avoid: Vec<AvoidStep>,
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
    /// The paper's behaviour, as shipped in `robots/controller.yaml`.
    fn default() -> Policy {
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
            after_clear_cycles: 2,
            episode_cycles: 3,
            temperature_period_ms: 500,
        }
    }
}

impl Policy {
    /// The gaits the policy can walk: forward, then the avoidance gaits.
    pub fn gaits(&self) -> Vec<Gait> {
        let mut g = vec![Gait::Forward];
        for s in &self.avoid {
            if !g.contains(&s.gait) {
                g.push(s.gait);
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
    avoid: Vec<Spanned<RawStep>>,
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
    let mut avoid = Vec::with_capacity(raw.avoid.len());
    for step in &raw.avoid {
        let s = &step.value;
        let Some(gait) = Gait::from_name(&s.gait.value) else {
            return err(
                position(&s.gait),
                format!(
                    "avoid gait must be left, right or backward, got '{}'",
                    s.gait.value
                ),
            );
        };
        if gait == Gait::Forward {
            return err(
                position(&s.gait),
                "avoid gait must be left, right or backward: forward is what is being avoided"
                    .to_string(),
            );
        }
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
        after_clear_cycles: raw.after_clear_cycles.value,
        episode_cycles: raw.episode_cycles.value,
        temperature_period_ms: period.value,
    })
}
