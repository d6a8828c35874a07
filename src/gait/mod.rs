//! Crawl gaits: the gait description, the planner that turns it into a
//! [`GaitTable`](crate::table::GaitTable), static stability, and the checks.
//!
//! The gait follows section IV of the paper: one leg swings at a time in a
//! configured order (the paper's forward order is Leg1 → Leg3 → Leg4 →
//! Leg2), then all four feet push the body along the travel direction; each
//! leg strides inside the `reach_fraction` part of its reachable segment on
//! the side away from the body centre (the paper's "front ¾" for the front
//! legs and "rear ¾" for the rear legs). Body sway before each lift keeps
//! the centre of mass inside the support triangle. See docs/gaits.md.
//!
//! - [`load`]: the gait file → [`GaitSpec`];
//! - [`plan`]: spec → table (reach segments, stride, key poses, frames);
//! - [`sway`]: the body shift before each lift;
//! - [`transition`]: tables from one gait's cycle end to another's start;
//! - [`stability`]: support polygon and margin;
//! - [`zmp`]: the zero-moment point of the cart-table model;
//! - [`statics`]: foot forces and servo torques of a standing frame;
//! - [`sag`]: where loaded servos settle, and the swing clearance left;
//! - [`check`]: every check of a planned table;
//! - [`tune`]: the fastest variant of a gait file that passes them;
//! - [`write`]: a spec back as a gait file.

pub mod check;
pub mod load;
pub mod plan;
pub mod sag;
pub mod stability;
pub mod statics;
pub mod sway;
pub mod transition;
pub mod tune;
pub mod turn;
pub mod write;
pub mod zmp;

use nalgebra::{Point2, Vector2};

use crate::reach::Direction;
use crate::robot::{Knee, LegId};
use crate::units::Millimetres;

pub use check::{CheckReport, Issue, IssueKind, check, check_transition};
pub use load::{GaitFileError, load, load_str};
pub use plan::{PlanError, plan};
pub use transition::{PlannedTransition, plan_transition, plan_transitions_between};

/// The gait file's `min_swing_clearance_mm` when it gives none: the swing
/// foot, every servo sagging under its load ([`sag`]), must stay this far
/// above the floor over its carry (mm).
pub const DEFAULT_MIN_SWING_CLEARANCE_MM: f64 = 10.0;

/// The travel direction of a gait in the body x–y plane.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TravelDirection {
    /// The name, when the file gave one.
    pub name: Option<Direction>,
    /// Unit vector in the body x–y plane.
    pub unit_body: Vector2<f64>,
}

/// Where the feet stand in the neutral stance, through which each leg's
/// reach segment is taken.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum NeutralRule {
    /// Each leg's `neutral_reach_mm` from the robot file, along its mount yaw.
    Robot,
    /// The same distance (mm) from the coxa axis along the mount yaw for
    /// every leg.
    ReachMm(Millimetres),
    /// Explicit body-frame (x, y) positions, Leg1 first.
    FeetBody([Point2<f64>; 4]),
}

/// When the body is pushed along the travel direction.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PushStyle {
    /// One push of a whole stride after all four swings (the paper).
    Single,
    /// A quarter stride after each swing.
    Shared,
}

impl PushStyle {
    /// `single` or `shared`.
    pub fn name(self) -> &'static str {
        match self {
            PushStyle::Single => "single",
            PushStyle::Shared => "shared",
        }
    }
}

/// Frame counts of the phases.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FrameCounts {
    /// Frames of one swing (split into lift, carry and place; at least 3).
    pub swing: u32,
    /// Frames of one body push.
    pub push: u32,
    /// Frames of one body sway.
    pub sway: u32,
}

/// How the frames of a cycle are timed (docs/gait-format.md#timing).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Timing {
    /// Every frame gets the same share of `cycle_time_ms`; each phase has
    /// the frames of [`GaitSpec::frames`].
    Uniform {
        /// Time of one whole cycle (ms).
        cycle_time_ms: f64,
    },
    /// Timing from the servo limits (see [`ServoTiming`]).
    Servo(ServoTiming),
}

/// A fixed frame period, and for each stretch of the plan (a lift, carry,
/// place, push or sway) the fewest frames, at least those of
/// [`GaitSpec::frames`], at which every joint's speed and acceleration stay
/// within `limit_fraction` of its servo's `max_speed_deg_s` and
/// `max_accel_deg_s2`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ServoTiming {
    /// The time of every frame (ms): the rate the firmware plays at.
    pub frame_period_ms: f64,
    /// The share of each servo limit the timing may use, in (0, 1].
    pub limit_fraction: f64,
    /// The shortest cycle allowed (ms): a floor, when the file gives
    /// `cycle_time_ms`.
    pub min_cycle_time_ms: Option<f64>,
}

impl ServoTiming {
    /// The frame period when the gait file gives none: a 50 Hz servo
    /// refresh.
    pub const DEFAULT_FRAME_PERIOD_MS: f64 = 20.0;
    /// The share of the servo limits used when the gait file gives none.
    pub const DEFAULT_LIMIT_FRACTION: f64 = 0.6;
}

/// A validated gait description (see docs/gait-format.md).
#[derive(Debug, Clone, PartialEq)]
pub struct GaitSpec {
    /// Gait name.
    pub name: String,
    /// Free text.
    pub description: String,
    /// Travel direction; zero (no name) for a turn in place.
    pub direction: TravelDirection,
    /// The turn, for a turning gait (in place, or curved with a
    /// direction); `None` for a straight one.
    pub turn: Option<turn::TurnSpec>,
    /// The legs in the order they swing.
    pub swing_order: [LegId; 4],
    /// Fraction (0, 1] of each leg's reachable segment used for its stride.
    pub reach_fraction: f64,
    /// Distance (mm) kept from both ends of each reachable segment before
    /// the reach fraction is taken: room for body sway and for servo error
    /// at full stretch or at a joint limit.
    pub reach_clearance_mm: Millimetres,
    /// Body-frame z of the feet in stance (mm, negative: below the body).
    pub stance_height_mm: Millimetres,
    /// How high a swinging foot is lifted (mm).
    pub lift_height_mm: Millimetres,
    /// Neutral foot positions.
    pub neutral: NeutralRule,
    /// Frames per phase.
    pub frames: FrameCounts,
    /// Push style.
    pub push: PushStyle,
    /// Whether the body sways before each lift to keep the CoM inside the
    /// support triangle.
    pub sway: bool,
    /// How the frames are timed.
    pub timing: Timing,
    /// Smallest acceptable static stability margin (mm).
    pub min_stability_margin_mm: Millimetres,
    /// Largest acceptable joint change between consecutive frames (°).
    pub max_joint_step_deg: f64,
    /// Smallest acceptable swing-foot clearance over a carry with every
    /// servo sagging under its load (mm; [`sag`]).
    pub min_swing_clearance_mm: Millimetres,
    /// Command each frame's angles compensated for servo sag under the
    /// predicted load ([`sag::compensated_rad`]), so that the servos settle
    /// where planned.
    pub sag_compensation: bool,
    /// Knee branch (the robot's default when `None`).
    pub knee: Option<Knee>,
}
