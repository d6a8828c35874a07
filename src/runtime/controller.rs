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
//!
//! Per frame the controller only compares numbers and indexes the loaded
//! tables: no allocation (event records aside, which are not per frame).

use super::{
    Event, EventSink, Gait, Leds, Policy, PwmFrame, Reading, RunError, TableId, TableSet, ms,
};

/// What the controller is doing between decisions.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mode {
    /// Walking forward.
    Forward,
    /// Walking avoidance step `step` of the policy.
    Avoiding {
        /// Index into [`Policy::avoid`].
        step: usize,
        /// Cycles of this step completed.
        cycles: u32,
        /// Consecutive cycle ends with the path clear.
        clear_streak: u32,
    },
    /// Stopped: no gait of the policy can go on.
    Stopped,
}

/// The controller: policy, loaded tables and state.
#[derive(Debug, Clone)]
pub struct Controller<'t> {
    tables: &'t TableSet,
    policy: Policy,
    mode: Mode,
    /// The gait walked (or being entered, during a transition).
    gait: Gait,
    playing: TableId,
    /// Index of the frame last played; `None` before the first frame.
    frame: Option<usize>,
    /// First blocked reading seen since the last decision (t, cm).
    blocked: Option<(u64, f64)>,
    /// The latest reading says the path is clear.
    clear_now: bool,
    /// Next avoidance step of the current episode, when one is open.
    episode_next: Option<usize>,
    /// Forward cycles without an obstacle in the current episode.
    episode_clear_cycles: u32,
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
            policy,
            mode: Mode::Forward,
            gait: Gait::Forward,
            playing: TableId::Gait(Gait::Forward),
            frame: None,
            blocked: None,
            clear_now: true,
            episode_next: None,
            episode_clear_cycles: 0,
        })
    }

    /// The policy.
    pub fn policy(&self) -> &Policy {
        &self.policy
    }

    /// The current mode.
    pub fn mode(&self) -> Mode {
        self.mode
    }

    /// The gait walked, or entered during a transition.
    pub fn gait(&self) -> Gait {
        self.gait
    }

    /// The table being played.
    pub fn playing(&self) -> TableId {
        self.playing
    }

    fn table(&self, id: TableId) -> &'t super::LoadedTable {
        let t = match id {
            TableId::Gait(g) => self.tables.gait(g),
            TableId::Transition(a, b) => self.tables.transition(a, b),
        };
        // `new` checked that every table the policy can reach is loaded.
        t.unwrap_or_else(|| unreachable!("table {id:?} checked at start"))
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
        if self.mode == Mode::Stopped {
            return Ok(None);
        }
        if self.frame.is_none() {
            log.record(&Event::Start {
                time_ms: ms(t_us),
                gait: Gait::Forward.name(),
                leds: Leds::showing(Some(Gait::Forward)),
            })?;
        }
        let p = &self.policy;
        self.clear_now = reading.distance_cm.is_none_or(|d| d > p.clear_cm);
        if let Some(d) = reading.distance_cm.filter(|&d| d <= p.threshold_cm) {
            if self.blocked.is_none() && self.mode == Mode::Forward {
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
        let next = match self.frame {
            None => 0,
            Some(k) if k + 1 < self.table(self.playing).frame_count() => k + 1,
            Some(_) => {
                // The frame just played ended its table with all four feet
                // down: the one place where the table may change.
                match self.playing {
                    TableId::Transition(_, b) => self.playing = TableId::Gait(b),
                    TableId::Gait(_) => {
                        if !self.decide(t_us, log)? {
                            return Ok(None);
                        }
                    }
                }
                0
            }
        };
        self.frame = Some(next);
        let t = self.table(self.playing);
        Ok(Some(PwmFrame {
            table: self.playing,
            table_name: &t.name,
            frame: next,
            channels: &t.channels,
            pulses_us: &t.pulses_us[next],
            record: t.records[next],
            period_us: t.frame_period_us,
        }))
    }

    /// The decision at the end of a cycle of `self.gait`; false when the
    /// controller stops.
    fn decide(&mut self, t_us: u64, log: &mut dyn EventSink) -> Result<bool, RunError> {
        let blocked = self.blocked.take();
        let clear = self.clear_now && blocked.is_none();
        let p = self.policy.clone();
        match self.mode {
            Mode::Stopped => return Ok(false),
            Mode::Forward => {
                if let Some((_, d)) = blocked {
                    let step = self.episode_next.unwrap_or(0);
                    let why = format!("obstacle at {d} cm (threshold {} cm)", p.threshold_cm);
                    return self.start_step(step, why, t_us, log);
                }
                if self.episode_next.is_some() {
                    self.episode_clear_cycles += 1;
                    if self.episode_clear_cycles >= p.episode_cycles {
                        self.episode_next = None;
                    }
                }
            }
            Mode::Avoiding {
                step,
                cycles,
                clear_streak,
            } => {
                let s = p.avoid[step];
                let cycles = cycles + 1;
                let clear_streak = if clear { clear_streak + 1 } else { 0 };
                self.mode = Mode::Avoiding {
                    step,
                    cycles,
                    clear_streak,
                };
                if s.until_clear {
                    if clear_streak > p.after_clear_cycles {
                        let why = format!(
                            "path clear; walked {} more cycles of {} after it cleared",
                            p.after_clear_cycles,
                            s.gait.name()
                        );
                        self.switch(Gait::Forward, why, t_us, log)?;
                        self.mode = Mode::Forward;
                    } else if clear_streak == 0 && cycles >= s.cycles {
                        let why = format!(
                            "path still blocked after {cycles} cycles of {}",
                            s.gait.name()
                        );
                        return self.start_step(step + 1, why, t_us, log);
                    }
                } else if cycles >= s.cycles {
                    if self.clear_now {
                        let why = format!("walked {cycles} cycles of {}", s.gait.name());
                        self.switch(Gait::Forward, why, t_us, log)?;
                        self.mode = Mode::Forward;
                    } else {
                        let why = format!(
                            "path still blocked after {cycles} cycles of {}",
                            s.gait.name()
                        );
                        return self.start_step(step + 1, why, t_us, log);
                    }
                }
            }
        }
        Ok(true)
    }

    /// Starts avoidance step `step` of the episode, or stops when the
    /// policy has no such step.
    fn start_step(
        &mut self,
        step: usize,
        why: String,
        t_us: u64,
        log: &mut dyn EventSink,
    ) -> Result<bool, RunError> {
        let Some(s) = self.policy.avoid.get(step).copied() else {
            self.mode = Mode::Stopped;
            log.record(&Event::Stop {
                time_ms: ms(t_us),
                reason: format!(
                    "no gait can move: {why}, and every avoidance step of the policy has been tried"
                ),
                leds: Leds::showing(None),
            })?;
            return Ok(false);
        };
        self.episode_next = Some(step + 1);
        self.episode_clear_cycles = 0;
        self.mode = Mode::Avoiding {
            step,
            cycles: 0,
            clear_streak: 0,
        };
        if s.gait == self.gait {
            // The same gait again (e.g. two left steps in a row): no
            // transition needed, keep walking.
            return Ok(true);
        }
        self.switch(s.gait, why, t_us, log)?;
        Ok(true)
    }

    fn switch(
        &mut self,
        to: Gait,
        reason: String,
        t_us: u64,
        log: &mut dyn EventSink,
    ) -> Result<(), RunError> {
        let from = self.gait;
        if from == to {
            return Ok(());
        }
        let via = TableId::Transition(from, to);
        log.record(&Event::Gait {
            time_ms: ms(t_us),
            from: from.name(),
            to: to.name(),
            via: self.table(via).name.clone(),
            reason,
            leds: Leds::showing(Some(to)),
        })?;
        self.gait = to;
        self.playing = via;
        Ok(())
    }
}
