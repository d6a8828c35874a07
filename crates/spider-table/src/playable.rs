//! What a controller needs of a table beyond a valid file.
//!
//! [`crate::decode`] accepts every table spider-kit can write. A controller
//! that plays pulse widths and switches gaits needs more: pulse widths (not
//! angles), the per-frame records of format version 2 (to know where all
//! four feet are down), the gait id its file name promises, and a last
//! frame with every foot down, since that is where the next table starts.
//! A transition table must also bring the body back to where it started,
//! so that playing it does not move the robot.

use core::fmt;

use crate::format::{FrameRecord, NAME_LEN, TableView, ValueUnit};

/// Why a valid table cannot be played by a controller.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PlayableError {
    /// A version 1 table: no frame records.
    NoRecords {
        /// The format version.
        version: u16,
    },
    /// The values are angles, not pulse widths.
    NotPulses {
        /// The table's units.
        units: ValueUnit,
    },
    /// The header's gait id is not the one expected.
    WrongGaitId {
        /// The id in the header.
        found: u16,
        /// The id expected.
        expected: u16,
        /// The name in the header (NUL-padded).
        name: [u8; NAME_LEN],
    },
    /// The last frame has a foot in the air, so no table can follow it.
    LastFrameNotSafe,
    /// A transition table that does not end with the body where it began.
    TransitionMovesBody {
        /// The body's horizontal position at the last frame (µm).
        body_um: [i32; 2],
    },
}

impl fmt::Display for PlayableError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            PlayableError::NoRecords { version } => write!(
                f,
                "format version {version} has no stance flags or body motion; export it again with this version of spider-gait"
            ),
            PlayableError::NotPulses { units } => write!(
                f,
                "its values are {}, the controller plays pulse widths; export with --units pwm (the default)",
                units.name()
            ),
            PlayableError::WrongGaitId {
                found,
                expected,
                name,
            } => {
                let end = name.iter().position(|&b| b == 0).unwrap_or(NAME_LEN);
                let name = core::str::from_utf8(&name[..end]).unwrap_or("");
                write!(
                    f,
                    "its header says gait id {found} ('{name}'), this file name needs id {expected}"
                )
            }
            PlayableError::LastFrameNotSafe => f.write_str(
                "its last frame does not have all four feet down, so no gait could follow it",
            ),
            PlayableError::TransitionMovesBody { .. } => {
                f.write_str("a transition must end with the body where it started")
            }
        }
    }
}

impl core::error::Error for PlayableError {}

/// Checks that `view` is a table a controller can play as gait id
/// `expected_id`: format version 2 (frame records), pulse widths, the
/// expected gait id, and a last frame with all four feet down.
pub fn check_playable(view: &TableView<'_>, expected_id: u16) -> Result<(), PlayableError> {
    let h = &view.header;
    if !view.has_records() {
        return Err(PlayableError::NoRecords { version: h.version });
    }
    if h.units != ValueUnit::PwmMicroseconds {
        return Err(PlayableError::NotPulses { units: h.units });
    }
    if h.gait_id != expected_id {
        return Err(PlayableError::WrongGaitId {
            found: h.gait_id,
            expected: expected_id,
            name: h.name,
        });
    }
    let last = (h.frame_count as usize).checked_sub(1);
    if !last
        .and_then(|k| view.record(k))
        .is_some_and(|r| r.all_feet_down())
    {
        return Err(PlayableError::LastFrameNotSafe);
    }
    Ok(())
}

/// [`check_playable`], and the last frame brings the body back to where
/// the table began (x and y within 0 µm): what a transition table must do.
pub fn check_transition(view: &TableView<'_>, expected_id: u16) -> Result<(), PlayableError> {
    check_playable(view, expected_id)?;
    let last: Option<FrameRecord> = (view.header.frame_count as usize)
        .checked_sub(1)
        .and_then(|k| view.record(k));
    match last {
        Some(r) if r.body_um[..2] != [0, 0] => Err(PlayableError::TransitionMovesBody {
            body_um: [r.body_um[0], r.body_um[1]],
        }),
        _ => Ok(()),
    }
}
