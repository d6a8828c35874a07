//! # spider-table
//!
//! The checksummed binary gait tables of spider-kit, for the firmware that
//! plays them: `#![no_std]`, no allocation, no `unsafe`, no panics on any
//! input. The host tool `spider-kit` uses this same code to write and to
//! load its tables, so what a robot loads is exactly what spider-kit tests.
//!
//! - [`format`]: the byte layout (versions 2 and 3, and version 1 for reading),
//!   the validating loader [`decode`] that returns a borrowed
//!   [`TableView`], and the encoder [`encode_into`] that writes into a
//!   caller's buffer;
//! - [`keyframe`] and [`keys`]: compact keyframe tables (format version 4
//!   and the keys blob of the `.keys.h` headers): the interpolation rule,
//!   the encoder, the validating parser and the frame-by-frame player;
//! - [`ids`]: gait ids and table names (`forward` = 1, `A-to-B` =
//!   256·a + b);
//! - [`playable`]: what a controller needs of a table beyond a valid file
//!   (pulse widths, frame records, the right gait id, a last frame with
//!   every foot down, transitions that bring the body back);
//! - [`player`]: the playback state machine: frame stepping, gait changes
//!   only at the end of a cycle, through the transition table between the
//!   two gaits.
//!
//! The layout is documented byte by byte in spider-kit's
//! `docs/table-format.md`; the doc comments here follow it.
//!
//! A firmware keeps its tables in flash as bytes, checks them once at start
//! and then plays them:
//!
//! ```
//! use spider_table::player::StaticTables;
//! use spider_table::{Decision, Player, Tables, check_playable, decode, gait_id};
//! # use spider_table::{EncodeHeader, FrameRecord, ValueUnit, encode_into};
//! # let mut flash = [0u8; 180];
//! # let rec = FrameRecord { stance_mask: 0b1111, phase: 5, swing_leg: 0, body_um: [0; 3], yaw_urad: 0 };
//! # let header = EncodeHeader { gait_id: 1, name: "forward", units: ValueUnit::PwmMicroseconds,
//! #     frame_period_us: 50_000, stride_um: 0, turn_urad: 0, channels: core::array::from_fn(|j| j as u8) };
//! # encode_into(&header, &[[1500; 12], [1510; 12]], Some(&[rec, rec]), &mut flash).unwrap();
//! // `flash` holds the bytes of out/forward.bin, e.g. from include_bytes!.
//! let forward = decode(&flash).expect("a valid table");
//! check_playable(&forward, gait_id("forward")).expect("a playable table");
//! let tables = StaticTables::<1>::new([Some(forward)], [[None]]);
//! let mut player = Player::new(0);
//! for _ in 0..3 {
//!     let step = player.advance_with(&tables, |_gait| Decision::Continue).unwrap().unwrap();
//!     let pulses = tables.pulses_us(step.playing, step.frame).unwrap();
//!     // send `pulses` to the twelve servos, then wait `step.period_us`
//! #   assert_eq!(pulses[0], [1500, 1510][step.frame]);
//! }
//! ```
//!

#![no_std]

pub mod format;
pub mod ids;
pub mod keyframe;
pub mod keys;
pub mod playable;
pub mod player;

pub use format::{
    BinaryError, CRC_SIZE, EncodeError, EncodeHeader, FRAME_RECORD_SIZE, FrameRecord, HEADER_SIZE,
    Header, JOINTS, MAGIC, MAX_NAME_BYTES, NAME_LEN, Phase, TURN_RECORD_SIZE, TableView, VERSION,
    ValueUnit, crc32, decode, encode_into, encoded_len, encoded_len_for, record_size,
};
pub use ids::{gait_id, transition_id};
pub use playable::{PlayableError, check_playable, check_transition};
pub use player::{Decision, PlayError, Player, Playing, Step, Table, Tables};
