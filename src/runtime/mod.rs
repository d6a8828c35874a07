//! The reference runtime: what the robot's controller does with the
//! exported tables (Figs. 3 and 4 of the paper).
//!
//! - [`tables`] loads the binary tables of `spider-gait export` through the
//!   validating loader and holds them in memory;
//! - [`policy`] reads `robots/controller.yaml`: when the path is blocked,
//!   which gaits are tried and for how long;
//! - [`controller`] is the walking state machine: forward by default, an
//!   obstacle at the threshold or closer switches gait at the next cycle end
//!   (all four feet down) through a transition table, forward again when
//!   the path is clear;
//! - [`monitor`] reports temperature and the smoke alarm independently of
//!   walking;
//! - [`run`] drives both from any clock and sensor source through the
//!   [`SensorSource`], [`ServoOutput`] and [`EventSink`] traits;
//! - [`trace`] and [`io`] are the file-backed implementations used by
//!   `spider-run replay`, and [`io`] writes the outputs of `spider-run sim`
//!   too; [`sim`] has the simulated sensor and body.
//!
//! Stepping through frames and switching gaits only at a cycle's end are
//! [`spider_table::Player`]'s: the same code a Rust firmware runs.
//!
//! Time is kept in whole microseconds (`u64`), as in the tables' frame
//! periods; files show milliseconds with three decimals.

pub mod controller;
pub mod io;
pub mod monitor;
pub mod policy;
pub mod run;
pub mod sim;
pub mod tables;
pub mod trace;

use serde::Serialize;
use spider_table::{FrameRecord, JOINTS};

use crate::robot::{MAX_ULTRASONICS, SensorSide};

pub use controller::Controller;
pub use policy::{AvoidStep, Policy};
pub use run::{RunEnd, RunSummary, run};
pub use tables::{LoadedTable, TableError, TableSet};

/// The gaits a controller plays: the paper's four walking algorithms and
/// the two turns in place.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Gait {
    /// Walk forward (the default).
    Forward,
    /// Walk backward.
    Backward,
    /// Walk to the left (sideways, body +y).
    Left,
    /// Walk to the right (sideways, body −y).
    Right,
    /// Turn in place counter-clockwise (to the left).
    TurnLeft,
    /// Turn in place clockwise (to the right).
    TurnRight,
}

impl Gait {
    /// All six, in binary-id order.
    pub const ALL: [Gait; 6] = [
        Gait::Forward,
        Gait::Backward,
        Gait::Left,
        Gait::Right,
        Gait::TurnLeft,
        Gait::TurnRight,
    ];

    /// `forward`, `backward`, `left`, `right`, `turn-left` or `turn-right`:
    /// the gait and table name.
    pub fn name(self) -> &'static str {
        match self {
            Gait::Forward => "forward",
            Gait::Backward => "backward",
            Gait::Left => "left",
            Gait::Right => "right",
            Gait::TurnLeft => "turn-left",
            Gait::TurnRight => "turn-right",
        }
    }

    /// The gait with this name.
    pub fn from_name(name: &str) -> Option<Gait> {
        Gait::ALL.into_iter().find(|g| g.name() == name)
    }

    /// The binary table's gait id: 1 forward, 2 backward, 3 left, 4 right,
    /// 5 turn-left, 6 turn-right.
    pub fn id(self) -> u16 {
        self.index() as u16 + 1
    }

    /// The gait at `index` in [`Gait::ALL`] order.
    pub fn from_index(index: usize) -> Option<Gait> {
        Gait::ALL.get(index).copied()
    }

    /// 0..6 in [`Gait::ALL`] order (the player's gait numbers).
    pub fn index(self) -> usize {
        match self {
            Gait::Forward => 0,
            Gait::Backward => 1,
            Gait::Left => 2,
            Gait::Right => 3,
            Gait::TurnLeft => 4,
            Gait::TurnRight => 5,
        }
    }
}

/// What the controller plays: a gait, or the transition between two.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TableId {
    /// A gait's cycle.
    Gait(Gait),
    /// The transition from the first gait to the second.
    Transition(Gait, Gait),
}

/// What the ultrasonic rangers measure at one instant: one distance per
/// sensor (cm; `None`: no echo, nothing in range), in the robot file's
/// order, each with the side it looks to. Fixed size: a reading never
/// allocates.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ranges {
    cm: [Option<f64>; MAX_ULTRASONICS],
    sides: [SensorSide; MAX_ULTRASONICS],
    len: usize,
}

impl Ranges {
    /// One sensor looking straight ahead (the one-sensor trace and robot).
    pub fn ahead(distance_cm: Option<f64>) -> Ranges {
        Ranges::new(&[(SensorSide::Ahead, distance_cm)])
    }

    /// The sensors' sides and distances, in order; at most
    /// [`MAX_ULTRASONICS`] (more are ignored).
    pub fn new(readings: &[(SensorSide, Option<f64>)]) -> Ranges {
        let mut r = Ranges {
            cm: [None; MAX_ULTRASONICS],
            sides: [SensorSide::Ahead; MAX_ULTRASONICS],
            len: readings.len().min(MAX_ULTRASONICS),
        };
        for (k, &(side, d)) in readings.iter().take(MAX_ULTRASONICS).enumerate() {
            r.sides[k] = side;
            r.cm[k] = d;
        }
        r
    }

    /// The distances, in sensor order.
    pub fn distances_cm(&self) -> &[Option<f64>] {
        &self.cm[..self.len]
    }

    /// The nearest echo of any sensor (cm): what the 30 cm rule compares.
    pub fn nearest_cm(&self) -> Option<f64> {
        self.distances_cm()
            .iter()
            .flatten()
            .copied()
            .min_by(f64::total_cmp)
    }

    /// The nearest echo of the sensors that look to `side` or straight
    /// ahead (cm); `None` when they see nothing (or there are none).
    pub fn nearest_on_cm(&self, side: SensorSide) -> Option<f64> {
        (0..self.len)
            .filter(|&k| self.sides[k] == side || self.sides[k] == SensorSide::Ahead)
            .filter_map(|k| self.cm[k])
            .min_by(f64::total_cmp)
    }
}

/// One sample of the sensors.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Reading {
    /// What the ultrasonic rangers measure.
    pub ranges: Ranges,
    /// Smoke detected (the GH-312's digital output).
    pub smoke: bool,
    /// Temperature (°C, LM35).
    pub temperature_c: f64,
}

/// The paper's green direction LEDs: which walking algorithm runs. A turn
/// lights the LED of its side, as the strafe to that side does (the log
/// names the gait).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct Leds {
    /// Forward LED.
    pub forward: bool,
    /// Backward LED.
    pub backward: bool,
    /// Left LED.
    pub left: bool,
    /// Right LED.
    pub right: bool,
}

impl Reading {
    /// The nearest echo of any sensor (cm; `None`: no echo).
    pub fn distance_cm(&self) -> Option<f64> {
        self.ranges.nearest_cm()
    }
}

impl Leds {
    /// The LED of `g` lit, the others dark; all dark for `None` (stopped).
    pub fn showing(g: Option<Gait>) -> Leds {
        Leds {
            forward: g == Some(Gait::Forward),
            backward: g == Some(Gait::Backward),
            left: matches!(g, Some(Gait::Left | Gait::TurnLeft)),
            right: matches!(g, Some(Gait::Right | Gait::TurnRight)),
        }
    }
}

/// A record of the monitoring log (JSON lines, docs/controller.md).
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "event", rename_all = "snake_case")]
pub enum Event {
    /// The controller starts walking.
    Start {
        /// ms.
        time_ms: f64,
        /// The first gait.
        gait: &'static str,
        /// Direction LEDs.
        leds: Leds,
    },
    /// The path is blocked: a switch is due at the next cycle end.
    Obstacle {
        /// ms.
        time_ms: f64,
        /// The reading (cm).
        distance_cm: f64,
        /// The policy's threshold (cm).
        threshold_cm: f64,
    },
    /// A gait change begins (the transition table starts playing).
    Gait {
        /// ms.
        time_ms: f64,
        /// The gait left.
        from: &'static str,
        /// The gait entered.
        to: &'static str,
        /// The transition table played in between.
        via: String,
        /// Why.
        reason: String,
        /// Direction LEDs from now on.
        leds: Leds,
    },
    /// The smoke alarm (the paper's red LED) goes on or off.
    Smoke {
        /// ms.
        time_ms: f64,
        /// Alarm on.
        alarm: bool,
        /// The red LED.
        red_led: bool,
    },
    /// A temperature record.
    Temperature {
        /// ms.
        time_ms: f64,
        /// °C.
        temperature_c: f64,
    },
    /// The controller stops walking: no gait of the policy can move on.
    Stop {
        /// ms.
        time_ms: f64,
        /// Why.
        reason: String,
        /// Direction LEDs (all dark).
        leds: Leds,
    },
    /// The run ends (end of trace, goal, time limit, …).
    End {
        /// ms.
        time_ms: f64,
        /// Why.
        reason: String,
    },
}

/// Microseconds as milliseconds.
pub fn ms(t_us: u64) -> f64 {
    t_us as f64 / 1000.0
}

/// One frame as sent to the servos.
#[derive(Debug, Clone, Copy)]
pub struct PwmFrame<'a> {
    /// The table played.
    pub table: TableId,
    /// Its name.
    pub table_name: &'a str,
    /// Frame index in that table.
    pub frame: usize,
    /// Channel of each joint (L11 … L43).
    pub channels: &'a [u8; JOINTS],
    /// Pulse width of each joint (µs).
    pub pulses_us: &'a [u16; JOINTS],
    /// Stance, phase and body motion of the frame.
    pub record: FrameRecord,
    /// Time until the next frame (µs).
    pub period_us: u32,
}

/// Why a run stopped with an error.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// A sensor source failed (e.g. a malformed trace line).
    #[error("{0}")]
    Sensor(String),
    /// A table the player needs is missing (the set was not checked with
    /// [`Controller::new`]).
    #[error("{0}")]
    Play(#[from] spider_table::PlayError),
    /// An output could not be written.
    #[error("cannot write {what}: {source}")]
    Write {
        /// What was being written.
        what: String,
        /// The I/O error.
        source: std::io::Error,
    },
}

/// Where sensor readings come from (a trace file, a simulator, hardware).
pub trait SensorSource {
    /// The reading in effect at time `t_us` (µs). Called with
    /// non-decreasing times.
    fn read(&mut self, t_us: u64) -> Result<Reading, RunError>;

    /// The next time after `t_us` at which the reading changes, when the
    /// source knows it (a trace does; the runner then also samples there,
    /// so smoke is reported at the instant it changes).
    fn next_change_after(&self, _t_us: u64) -> Option<u64> {
        None
    }
}

/// Whether a run goes on after a frame.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Flow {
    /// Keep going.
    Continue,
    /// End the run, for this reason.
    Stop(String),
}

/// Where frames go (a PWM board, a CSV stream, a simulated body).
pub trait ServoOutput {
    /// Sends one frame at time `t_us`.
    fn send(&mut self, t_us: u64, frame: &PwmFrame<'_>) -> Result<Flow, RunError>;
}

/// Where the monitoring log goes.
pub trait EventSink {
    /// Records one event.
    fn record(&mut self, event: &Event) -> Result<(), RunError>;
}

impl EventSink for Vec<Event> {
    fn record(&mut self, event: &Event) -> Result<(), RunError> {
        self.push(event.clone());
        Ok(())
    }
}
