//! The playback state machine: which frame of which table comes next.
//!
//! A robot walks a gait by playing its table in a loop, one frame per frame
//! period. It may change gait only after a gait's **last** frame (all four
//! feet down): that is where the transition tables `A-to-B` start. A
//! change from gait A to gait B plays `A-to-B` once, which re-places the
//! feet from A's cycle-end pose into B's start pose, then B from frame 0.
//!
//! [`Player`] keeps exactly that state. Gaits are numbered by the caller
//! (`0..N`, any order); the tables come from a [`Tables`] implementation,
//! such as [`StaticTables`] over tables borrowed from flash. At the end of
//! each gait cycle the player asks for a [`Decision`]: keep walking, switch
//! to another gait, or stop. It never allocates and never panics; a missing
//! table is an error, returned before the player changes state.
//!
//! ```
//! use spider_table::{Decision, Player, Playing, Table, Tables};
//!
//! /// Two gaits of two frames each, and the transitions between them.
//! struct Toy;
//! struct Two;
//! impl Table for Two {
//!     fn frame_count(&self) -> usize { 2 }
//!     fn frame_period_us(&self) -> u32 { 20_000 }
//!     fn pulses_us(&self, frame: usize) -> Option<[u16; 12]> { (frame < 2).then_some([1500; 12]) }
//!     fn record(&self, frame: usize) -> Option<spider_table::FrameRecord> {
//!         (frame < 2).then_some(spider_table::FrameRecord {
//!             stance_mask: 0b1111, phase: 5, swing_leg: 0, body_um: [0; 3], yaw_urad: 0,
//!         })
//!     }
//! }
//! impl Tables for Toy {
//!     type Table = Two;
//!     fn gait(&self, g: usize) -> Option<&Two> { (g < 2).then_some(&Two) }
//!     fn transition(&self, a: usize, b: usize) -> Option<&Two> { (a < 2 && b < 2 && a != b).then_some(&Two) }
//! }
//!
//! let mut player = Player::new(0);
//! let mut played = Vec::new();
//! for _ in 0..7 {
//!     // At gait 0's first cycle end, switch to gait 1.
//!     let step = player.advance_with(&Toy, |g| if g == 0 { Decision::SwitchTo(1) } else { Decision::Continue });
//!     let step = step.unwrap().unwrap();
//!     played.push((step.playing, step.frame));
//! }
//! assert_eq!(played, [
//!     (Playing::Gait(0), 0), (Playing::Gait(0), 1),
//!     (Playing::Transition { from: 0, to: 1 }, 0), (Playing::Transition { from: 0, to: 1 }, 1),
//!     (Playing::Gait(1), 0), (Playing::Gait(1), 1),
//!     (Playing::Gait(1), 0),
//! ]);
//! ```

use core::fmt;

use crate::format::{FrameRecord, JOINTS, TableView};

/// One table as the player sees it.
pub trait Table {
    /// Frames in the table (at least 1).
    fn frame_count(&self) -> usize;
    /// Time from one frame to the next (µs).
    fn frame_period_us(&self) -> u32;
    /// The twelve pulse widths (µs, L11 … L43) of `frame`; `None` out of
    /// range.
    fn pulses_us(&self, frame: usize) -> Option<[u16; JOINTS]>;
    /// The frame record of `frame`; `None` out of range.
    fn record(&self, frame: usize) -> Option<FrameRecord>;
}

impl Table for TableView<'_> {
    fn frame_count(&self) -> usize {
        self.header.frame_count as usize
    }
    fn frame_period_us(&self) -> u32 {
        self.header.frame_period_us
    }
    fn pulses_us(&self, frame: usize) -> Option<[u16; JOINTS]> {
        TableView::pulses_us(self, frame)
    }
    fn record(&self, frame: usize) -> Option<FrameRecord> {
        TableView::record(self, frame)
    }
}

/// What is being played: a gait's cycle, or the transition between two.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Playing {
    /// The cycle of this gait.
    Gait(usize),
    /// The transition table from one gait to another.
    Transition {
        /// The gait left.
        from: usize,
        /// The gait entered.
        to: usize,
    },
}

/// The tables of a robot: every gait it walks and the transitions between
/// them.
pub trait Tables {
    /// The table type.
    type Table: Table;
    /// The table of gait `gait`, if there is one.
    fn gait(&self, gait: usize) -> Option<&Self::Table>;
    /// The transition table from gait `from` to gait `to`, if there is one.
    fn transition(&self, from: usize, to: usize) -> Option<&Self::Table>;

    /// The table of `playing`.
    fn table(&self, playing: Playing) -> Option<&Self::Table> {
        match playing {
            Playing::Gait(g) => self.gait(g),
            Playing::Transition { from, to } => self.transition(from, to),
        }
    }

    /// The pulse widths of `frame` of `playing`.
    fn pulses_us(&self, playing: Playing, frame: usize) -> Option<[u16; JOINTS]> {
        self.table(playing)?.pulses_us(frame)
    }
}

/// Up to `N` gaits and their transitions, borrowed from bytes that were
/// checked with [`crate::decode`] and [`crate::check_playable`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StaticTables<'a, const N: usize> {
    gaits: [Option<TableView<'a>>; N],
    transitions: [[Option<TableView<'a>>; N]; N],
}

impl<'a, const N: usize> StaticTables<'a, N> {
    /// The gaits (index = gait number) and the transitions
    /// (`transitions[from][to]`; the diagonal is never used).
    pub fn new(
        gaits: [Option<TableView<'a>>; N],
        transitions: [[Option<TableView<'a>>; N]; N],
    ) -> Self {
        StaticTables { gaits, transitions }
    }
}

impl<'a, const N: usize> Tables for StaticTables<'a, N> {
    type Table = TableView<'a>;
    fn gait(&self, gait: usize) -> Option<&TableView<'a>> {
        self.gaits.get(gait)?.as_ref()
    }
    fn transition(&self, from: usize, to: usize) -> Option<&TableView<'a>> {
        self.transitions.get(from)?.get(to)?.as_ref()
    }
}

/// What to do at the end of a gait's cycle.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Decision {
    /// Play the same gait again.
    Continue,
    /// Change to this gait (through the transition table); the same gait
    /// again is [`Decision::Continue`].
    SwitchTo(usize),
    /// Stop: no frame follows.
    Stop,
}

/// One frame to send.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Step {
    /// The table it comes from.
    pub playing: Playing,
    /// Its index in that table.
    pub frame: usize,
    /// Time until the next frame is due (µs).
    pub period_us: u32,
    /// Stance, phase and body motion of the frame.
    pub record: FrameRecord,
}

/// A table the player needs is not there (nothing was changed).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PlayError {
    /// No table for this gait or transition.
    MissingTable(Playing),
    /// The table has no such frame (or no record for it).
    MissingFrame {
        /// The table.
        playing: Playing,
        /// The frame.
        frame: usize,
    },
}

impl fmt::Display for PlayError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            PlayError::MissingTable(Playing::Gait(g)) => write!(f, "no table for gait {g}"),
            PlayError::MissingTable(Playing::Transition { from, to }) => {
                write!(f, "no transition table from gait {from} to gait {to}")
            }
            PlayError::MissingFrame { playing, frame } => {
                write!(f, "the table of {playing:?} has no frame {frame}")
            }
        }
    }
}

impl core::error::Error for PlayError {}

/// The playback state: the gait walked, the table and frame last played.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Player {
    gait: usize,
    playing: Playing,
    frame: Option<usize>,
    stopped: bool,
}

impl Player {
    /// A player that starts with frame 0 of gait `gait`.
    pub fn new(gait: usize) -> Player {
        Player {
            gait,
            playing: Playing::Gait(gait),
            frame: None,
            stopped: false,
        }
    }

    /// The gait walked, or the gait being entered during a transition.
    pub fn gait(&self) -> usize {
        self.gait
    }

    /// The table of the frame last played (or about to be, before the
    /// first frame).
    pub fn playing(&self) -> Playing {
        self.playing
    }

    /// The frame last played; `None` before the first.
    pub fn frame(&self) -> Option<usize> {
        self.frame
    }

    /// True once a [`Decision::Stop`] was taken.
    pub fn is_stopped(&self) -> bool {
        self.stopped
    }

    /// The gait whose cycle the frame last played ended, when the next
    /// [`Player::advance`] takes a decision; `None` otherwise (inside a
    /// table, at the end of a transition, before the first frame, stopped).
    pub fn decision_due<T: Tables + ?Sized>(&self, tables: &T) -> Result<Option<usize>, PlayError> {
        let (Some(k), Playing::Gait(g), false) = (self.frame, self.playing, self.stopped) else {
            return Ok(None);
        };
        let table = tables
            .table(self.playing)
            .ok_or(PlayError::MissingTable(self.playing))?;
        Ok((k + 1 >= table.frame_count()).then_some(g))
    }

    /// The next frame, or `None` once stopped. `decision` is used only
    /// when [`Player::decision_due`] says one is due; otherwise it is
    /// ignored. A switch to a gait or through a transition that `tables`
    /// lacks is an error, and leaves the player as it was.
    pub fn advance<T: Tables + ?Sized>(
        &mut self,
        tables: &T,
        decision: Decision,
    ) -> Result<Option<Step>, PlayError> {
        if self.stopped {
            return Ok(None);
        }
        let (playing, gait, next) = match self.frame {
            None => (self.playing, self.gait, 0),
            Some(k) => {
                let table = tables
                    .table(self.playing)
                    .ok_or(PlayError::MissingTable(self.playing))?;
                if k + 1 < table.frame_count() {
                    (self.playing, self.gait, k + 1)
                } else {
                    match self.playing {
                        Playing::Transition { to, .. } => (Playing::Gait(to), to, 0),
                        Playing::Gait(g) => match decision {
                            Decision::Stop => {
                                self.stopped = true;
                                return Ok(None);
                            }
                            Decision::SwitchTo(to) if to != g => {
                                (Playing::Transition { from: g, to }, to, 0)
                            }
                            Decision::Continue | Decision::SwitchTo(_) => (self.playing, g, 0),
                        },
                    }
                }
            }
        };
        let step = Self::step(tables, playing, next)?;
        // A switch also needs the gait it leads to.
        if let Playing::Transition { to, .. } = playing {
            tables
                .gait(to)
                .ok_or(PlayError::MissingTable(Playing::Gait(to)))?;
        }
        self.playing = playing;
        self.gait = gait;
        self.frame = Some(next);
        Ok(Some(step))
    }

    /// [`Player::advance`] with the decision taken by `decide` (called with
    /// the gait whose cycle ended, only when a decision is due).
    pub fn advance_with<T: Tables + ?Sized>(
        &mut self,
        tables: &T,
        decide: impl FnOnce(usize) -> Decision,
    ) -> Result<Option<Step>, PlayError> {
        let decision = match self.decision_due(tables)? {
            Some(g) => decide(g),
            None => Decision::Continue,
        };
        self.advance(tables, decision)
    }

    fn step<T: Tables + ?Sized>(
        tables: &T,
        playing: Playing,
        frame: usize,
    ) -> Result<Step, PlayError> {
        let table = tables
            .table(playing)
            .ok_or(PlayError::MissingTable(playing))?;
        let record = table
            .record(frame)
            .ok_or(PlayError::MissingFrame { playing, frame })?;
        Ok(Step {
            playing,
            frame,
            period_us: table.frame_period_us(),
            record,
        })
    }
}
