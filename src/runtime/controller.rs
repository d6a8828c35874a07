//! The walking state machine (the paper's Fig. 4 with the policy of
//! `robots/controller.yaml`).
//!
//! States: walking forward, walking an avoidance step, stopped. Sensor
//! readings come in at every frame; decisions are taken only at the end of
//! a cycle, after a frame with all four feet down (the safe-switch rule;
//! every loaded table ends with such a frame). A change from gait A to
//! gait B plays the transition table `A-to-B` first, which re-places the
//! feet from A's cycle-end pose to B's start pose, so no frame jumps.
//!
//! - **Forward**: an obstacle reading (distance ≤ threshold) latches; at the
//!   cycle end the controller starts the next avoidance step of the current
//!   episode (the first step when there is none). When every step has been
//!   tried, it stops.
//! - **Avoiding** with `until_clear`: at each cycle end, if the path is clear
//!   (distance > `clear_cm` or no echo), the clear streak grows; after the
//!   cycle that first saw it clear and `after_clear_cycles` more, forward
//!   resumes. A blocked reading resets the streak. When the step's cycles
//!   are used up while blocked, the next step starts (or the controller
//!   stops).
//! - **Avoiding** without `until_clear`: exactly `cycles` cycles, then
//!   forward if clear, else the next step.
//! - An episode ends after `episode_cycles` forward cycles without an
//!   obstacle.
//! - A **steering** policy (`steer:`) has no list: each step is chosen from
//!   the reading at the cycle end that starts it ([`Steer::respond`]:
//!   toward the side whose sensors read farther, or back off when both are
//!   close), at most `max_responses` per episode.
//!
//! The frame stepping and the safe switch are [`spider_table::Player`]'s,
//! the same state machine a Rust firmware runs; this module adds the
//! policy (when to switch, to which gait) and the monitoring log.
//!
//! Per frame the controller only compares numbers and indexes the loaded
//! tables: no allocation (event records aside, which are not per frame).

use spider_table::{Decision, Player, Playing, Tables as _};

use super::policy::{Side, Steer};
use super::{
    AvoidStep, Event, EventSink, Gait, Leds, Policy, PwmFrame, Ranges, Reading, RunError, TableId,
    TableSet, ms,
};

/// What the controller is doing between decisions.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mode {
    /// Walking forward.
    Forward,
    /// Walking avoidance step `step` of the episode.
    Avoiding {
        /// Steps of the episode before this one (for a fixed order, the
        /// index into [`Policy::avoid`]).
        step: usize,
        /// What this step walks.
        walk: AvoidStep,
        /// Cycles of this step completed.
        cycles: u32,
        /// Consecutive cycle ends with the path clear.
        clear_streak: u32,
    },
    /// Turning back toward the course with this turn gait
    /// ([`super::policy::HeadingReturn`]).
    Returning {
        /// The turn gait.
        gait: Gait,
    },
    /// Stopped: no gait of the policy can go on.
    Stopped,
}

/// The controller: loaded tables, the player, and the policy's state.
#[derive(Debug, Clone)]
pub struct Controller<'t> {
    tables: &'t TableSet,
    player: Player,
    brain: Brain,
}

/// The policy and what it remembers between decisions.
#[derive(Debug, Clone)]
struct Brain {
    policy: Policy,
    mode: Mode,
    /// First blocked reading seen since the last decision (t, cm).
    blocked: Option<(u64, f64)>,
    /// The latest reading says the path is clear.
    clear_now: bool,
    /// The latest ranges (what a steering policy chooses from).
    ranges: Ranges,
    /// Next avoidance step of the current episode, when one is open.
    episode_next: Option<usize>,
    /// Forward cycles without an obstacle in the current episode.
    episode_clear_cycles: u32,
    /// Forward cycles since the last response or return.
    forward_cycles: u32,
    /// Heading relative to the start (µrad, counter-clockwise positive):
    /// the turn of every turning cycle played, summed.
    heading_urad: i64,
}

/// The controller's name for what the player plays.
fn table_id(p: Playing) -> TableId {
    let gait = |i: usize| Gait::from_index(i).unwrap_or(Gait::Forward);
    match p {
        Playing::Gait(g) => TableId::Gait(gait(g)),
        Playing::Transition { from, to } => TableId::Transition(gait(from), gait(to)),
    }
}

impl<'t> Controller<'t> {
    /// A controller that starts walking forward. `tables` must hold every
    /// gait of `policy` and the transitions between them
    /// ([`TableSet::load`] with [`Policy::gaits`]).
    pub fn new(tables: &'t TableSet, policy: Policy) -> Result<Controller<'t>, String> {
        for a in policy.gaits() {
            if tables.gait(a).is_none() {
                return Err(format!("no table for the {} gait is loaded", a.name()));
            }
            for b in policy.gaits() {
                if a != b && tables.transition(a, b).is_none() {
                    return Err(format!(
                        "no transition table {}-to-{} is loaded",
                        a.name(),
                        b.name()
                    ));
                }
            }
        }
        Ok(Controller {
            tables,
            player: Player::new(Gait::Forward.index()),
            brain: Brain {
                policy,
                mode: Mode::Forward,
                blocked: None,
                clear_now: true,
                ranges: Ranges::ahead(None),
                episode_next: None,
                episode_clear_cycles: 0,
                forward_cycles: 0,
                heading_urad: 0,
            },
        })
    }

    /// The policy.
    pub fn policy(&self) -> &Policy {
        &self.brain.policy
    }

    /// The current mode.
    pub fn mode(&self) -> Mode {
        self.brain.mode
    }

    /// The heading relative to the start (rad, counter-clockwise positive),
    /// summed from the turn per cycle of every turning cycle completed.
    pub fn heading_rad(&self) -> f64 {
        self.brain.heading_urad as f64 * 1e-6
    }

    /// The gait walked, or entered during a transition.
    pub fn gait(&self) -> Gait {
        Gait::from_index(self.player.gait()).unwrap_or(Gait::Forward)
    }

    /// The table being played.
    pub fn playing(&self) -> TableId {
        table_id(self.player.playing())
    }

    /// Takes the reading at `t_us` and returns the frame to send at `t_us`,
    /// or `None` once stopped. Gait changes, obstacles and stops go to
    /// `log`.
    pub fn step(
        &mut self,
        t_us: u64,
        reading: &Reading,
        log: &mut dyn EventSink,
    ) -> Result<Option<PwmFrame<'t>>, RunError> {
        if self.brain.mode == Mode::Stopped {
            return Ok(None);
        }
        if self.player.frame().is_none() {
            log.record(&Event::Start {
                time_ms: ms(t_us),
                gait: Gait::Forward.name(),
                leds: Leds::showing(Some(Gait::Forward)),
            })?;
        }
        self.brain.observe(t_us, reading, log)?;
        let tables = self.tables;
        // The frame just played ended its gait's cycle with all four feet
        // down: the one place where the table may change.
        let decision = match self.player.decision_due(tables)? {
            Some(g) => {
                let gait = Gait::from_index(g).unwrap_or(Gait::Forward);
                if let Some(t) = tables.gait(gait) {
                    self.brain.heading_urad += i64::from(t.turn_urad);
                }
                self.brain.decide(gait, t_us, log, tables)?
            }
            None => Decision::Continue,
        };
        let Some(step) = self.player.advance(tables, decision)? else {
            return Ok(None);
        };
        let missing = spider_table::PlayError::MissingFrame {
            playing: step.playing,
            frame: step.frame,
        };
        let t = tables.table(step.playing).ok_or(missing)?;
        Ok(Some(PwmFrame {
            table: table_id(step.playing),
            table_name: &t.name,
            frame: step.frame,
            channels: &t.channels,
            pulses_us: t.pulses_us.get(step.frame).ok_or(missing)?,
            record: step.record,
            period_us: step.period_us,
        }))
    }
}

impl Brain {
    /// Notes the reading: whether the path is clear, and the first blocked
    /// reading since the last decision (logged while walking forward).
    fn observe(
        &mut self,
        t_us: u64,
        reading: &Reading,
        log: &mut dyn EventSink,
    ) -> Result<(), RunError> {
        let p = &self.policy;
        let nearest = reading.distance_cm();
        self.ranges = reading.ranges;
        self.clear_now = nearest.is_none_or(|d| d > p.clear_cm);
        if let Some(d) = nearest.filter(|&d| d <= p.threshold_cm) {
            let walking_on = matches!(self.mode, Mode::Forward | Mode::Returning { .. });
            if self.blocked.is_none() && walking_on {
                log.record(&Event::Obstacle {
                    time_ms: ms(t_us),
                    distance_cm: d,
                    threshold_cm: p.threshold_cm,
                })?;
            }
            if self.blocked.is_none() {
                self.blocked = Some((t_us, d));
            }
        }
        Ok(())
    }

    /// The decision at the end of a cycle of `gait`.
    fn decide(
        &mut self,
        gait: Gait,
        t_us: u64,
        log: &mut dyn EventSink,
        tables: &TableSet,
    ) -> Result<Decision, RunError> {
        let blocked = self.blocked.take();
        let clear = self.clear_now && blocked.is_none();
        let p = self.policy.clone();
        match self.mode {
            Mode::Stopped => return Ok(Decision::Stop),
            Mode::Forward | Mode::Returning { .. } => {
                if let Some((_, d)) = blocked {
                    let step = self.episode_next.unwrap_or(0);
                    let why = format!("obstacle at {d} cm (threshold {} cm)", p.threshold_cm);
                    return self.start_step(gait, step, why, t_us, log, tables);
                }
                if let Mode::Returning { gait: turn } = self.mode {
                    if self.return_turn(tables) == Some(turn) {
                        return Ok(Decision::Continue);
                    }
                    self.mode = Mode::Forward;
                    self.forward_cycles = 0;
                    let why = match self.course_side(tables) {
                        None => format!(
                            "back on course (heading {:.1} deg from the start)",
                            self.heading_deg()
                        ),
                        Some(_) => format!(
                            "stopped turning back: that side is no longer clear (heading {:.1} deg from the start)",
                            self.heading_deg()
                        ),
                    };
                    return switch(gait, Gait::Forward, why, t_us, log, tables);
                }
                if self.episode_next.is_some() {
                    self.episode_clear_cycles += 1;
                    if self.episode_clear_cycles >= p.episode_cycles {
                        self.episode_next = None;
                    }
                }
                self.forward_cycles += 1;
                let due = p
                    .steer
                    .and_then(|s| s.heading_return)
                    .is_some_and(|h| self.forward_cycles >= h.after_cycles);
                if let Some(turn) = self.return_turn(tables).filter(|_| due) {
                    self.mode = Mode::Returning { gait: turn };
                    let why = format!(
                        "turning back toward the course (heading {:.1} deg from the start)",
                        self.heading_deg()
                    );
                    return switch(gait, turn, why, t_us, log, tables);
                }
            }
            Mode::Avoiding {
                step,
                walk: s,
                cycles,
                clear_streak,
            } => {
                let cycles = cycles + 1;
                let clear_streak = if clear { clear_streak + 1 } else { 0 };
                self.mode = Mode::Avoiding {
                    step,
                    walk: s,
                    cycles,
                    clear_streak,
                };
                let after_clear = p
                    .steer
                    .map_or(p.after_clear_cycles, |st| st.after_clear_cycles);
                let done = if s.until_clear {
                    clear_streak > after_clear
                } else {
                    cycles >= s.cycles && self.clear_now
                };
                let blocked_out = if s.until_clear {
                    clear_streak == 0 && cycles >= s.cycles
                } else {
                    cycles >= s.cycles && !self.clear_now
                };
                if done {
                    let why = if s.until_clear {
                        format!(
                            "path clear; walked {after_clear} more cycles of {} after it cleared",
                            s.gait.name()
                        )
                    } else {
                        format!("walked {cycles} cycles of {}", s.gait.name())
                    };
                    self.mode = Mode::Forward;
                    return switch(gait, Gait::Forward, why, t_us, log, tables);
                }
                if blocked_out {
                    let why = format!(
                        "path still blocked after {cycles} cycles of {}",
                        s.gait.name()
                    );
                    return self.start_step(gait, step + 1, why, t_us, log, tables);
                }
            }
        }
        Ok(Decision::Continue)
    }

    /// The heading relative to the start (°).
    fn heading_deg(&self) -> f64 {
        crate::units::rad_to_deg(self.heading_urad as f64 * 1e-6)
    }

    /// The side toward the course, when the policy turns back to it and
    /// the heading is more than half a turn cycle off it (in either sense,
    /// the turn gait of that side being loaded).
    fn course_side(&self, tables: &TableSet) -> Option<Side> {
        self.policy.steer?.heading_return?;
        let error = -self.heading_urad;
        let turn = |g: Gait| tables.gait(g).map_or(0, |t| i64::from(t.turn_urad));
        if error > 0 && tables.gait(Gait::TurnLeft).is_some() && 2 * error > turn(Gait::TurnLeft) {
            Some(Side::Left)
        } else if error < 0
            && tables.gait(Gait::TurnRight).is_some()
            && 2 * error < turn(Gait::TurnRight)
        {
            Some(Side::Right)
        } else {
            None
        }
    }

    /// The turn gait that brings the heading back toward the course, when
    /// it is off ([`Brain::course_side`]) and the sensors on that side read
    /// farther than the policy's `heading_return.clear_cm`.
    fn return_turn(&self, tables: &TableSet) -> Option<Gait> {
        let h = self.policy.steer?.heading_return?;
        let side = self.course_side(tables)?;
        self.ranges
            .nearest_on_cm(side.sensors())
            .is_none_or(|d| d > h.clear_cm)
            .then_some(side.turn_gait())
    }

    /// Starts avoidance step `step` of the episode, or stops when the
    /// policy has no such step.
    fn start_step(
        &mut self,
        gait: Gait,
        step: usize,
        why: String,
        t_us: u64,
        log: &mut dyn EventSink,
        tables: &TableSet,
    ) -> Result<Decision, RunError> {
        let next = match self.policy.steer {
            None => self.policy.avoid.get(step).copied(),
            Some(st) => (step < st.max_responses as usize)
                .then(|| st.respond(&self.ranges, self.course_side(tables))),
        };
        let Some(s) = next else {
            self.mode = Mode::Stopped;
            log.record(&Event::Stop {
                time_ms: ms(t_us),
                reason: match self.policy.steer {
                    None => format!(
                        "no gait can move: {why}, and every avoidance step of the policy has been tried"
                    ),
                    Some(Steer { max_responses, .. }) => format!(
                        "no gait can move: {why}, after {max_responses} responses in this episode (steer.max_responses)"
                    ),
                },
                leds: Leds::showing(None),
            })?;
            return Ok(Decision::Stop);
        };
        self.episode_next = Some(step + 1);
        self.episode_clear_cycles = 0;
        self.forward_cycles = 0;
        self.mode = Mode::Avoiding {
            step,
            walk: s,
            cycles: 0,
            clear_streak: 0,
        };
        // The same gait again (e.g. two left steps in a row) needs no
        // transition: keep walking.
        switch(gait, s.gait, why, t_us, log, tables)
    }
}

/// A change from gait `from` to `to` (nothing when they are the same),
/// logged with the transition table it plays.
fn switch(
    from: Gait,
    to: Gait,
    reason: String,
    t_us: u64,
    log: &mut dyn EventSink,
    tables: &TableSet,
) -> Result<Decision, RunError> {
    if from == to {
        return Ok(Decision::Continue);
    }
    let via = tables
        .transition(from, to)
        .map(|t| t.name.clone())
        .unwrap_or_else(|| format!("{}-to-{}", from.name(), to.name()));
    log.record(&Event::Gait {
        time_ms: ms(t_us),
        from: from.name(),
        to: to.name(),
        via,
        reason,
        leds: Leds::showing(Some(to)),
    })?;
    Ok(Decision::SwitchTo(to.index()))
}
