//! The checksummed binary lookup table: layout, validating loader and
//! encoder.
//!
//! Layout (little-endian; spider-kit's docs/table-format.md is the
//! reference):
//!
//! ```text
//! offset size  field
//!      0    8  magic "SPKGAIT\0"
//!      8    2  format version (2, or 3 for a turning gait; version 1 is
//!              still read)
//!     10    2  header size (96)
//!     12    4  file size in bytes (header + values + records + 4-byte CRC)
//!     16    2  gait id (1 forward, 2 backward, 3 left, 4 right, 5 turn-left,
//!              6 turn-right, 0 other; a transition from gait a to gait b
//!              is 256·a + b)
//!     18    2  joints per frame (12)
//!     20    4  frame count (≥ 1)
//!     24    1  units (1 PWM µs, 2 hundredths of a degree, 3 1e-4 rad)
//!     25    1  value type (1 uint16, 2 int16)
//!     26    2  frame record size (16 in version 2, 20 in version 3; 0 in
//!              version 1)
//!     28    4  scale: units per LSB, IEEE-754 f32 (1.0, 0.01, 0.0001)
//!     32    4  frame period (µs, ≥ 1)
//!     36    4  stride (µm)
//!     40   12  PWM channel of each joint, L11 … L43
//!     52    4  version 3: the body's turn per cycle, i32 µrad, counter-
//!              clockwise (to the left) positive; versions 1 and 2:
//!              reserved, 0
//!     56   32  gait name, UTF-8, NUL-padded (at least one NUL)
//!     88    8  reserved, 0
//!     96    …  values: frame count × 12 values of 2 bytes, frame by frame,
//!              joints in the order L11 L12 L13 L21 … L43
//!      …    …  (versions 2 and 3) frame records: frame count × 16 bytes
//!              (version 2) or × 20 bytes (version 3), see [`FrameRecord`]
//!    end−4  4  CRC-32 (IEEE 802.3, as zlib's crc32) of every byte before it
//! ```
//!
//! [`decode`] validates every field against the file length, the CRC and
//! the value ranges and never panics. [`encode_into`] writes a table into a
//! buffer the caller provides ([`encoded_len`] bytes). Neither allocates.
//!
//! ```
//! use spider_table::{EncodeHeader, FrameRecord, ValueUnit, decode, encode_into, encoded_len};
//! let frames = [[1500u16 as i32; 12]];
//! let records = [FrameRecord { stance_mask: 0b1111, phase: 5, swing_leg: 0, body_um: [0; 3], yaw_urad: 0 }];
//! let header = EncodeHeader {
//!     gait_id: 1,
//!     name: "forward",
//!     units: ValueUnit::PwmMicroseconds,
//!     frame_period_us: 50_000,
//!     stride_um: 0,
//!     turn_urad: 0,
//!     channels: core::array::from_fn(|j| j as u8),
//! };
//! let mut buf = [0u8; 140];
//! assert_eq!(encoded_len(1, true), buf.len());
//! let n = encode_into(&header, &frames, Some(&records), &mut buf).unwrap();
//! let view = decode(&buf[..n]).unwrap();
//! assert_eq!(view.header.name_str(), "forward");
//! assert_eq!(view.value(0, 11), Some(1500));
//! ```

use core::fmt;

/// The magic bytes at offset 0.
pub const MAGIC: [u8; 8] = *b"SPKGAIT\0";
/// The newest format version: [`encode_into`] writes it for a turning gait
/// (a non-zero turn per cycle at offset 52); any other table with frame
/// records is written as version 2, so that a straight gait's table is
/// byte for byte what it was before turns. Versions 1 to 3 are read.
pub const VERSION: u16 = 3;
/// The version of a table with frame records and no turn.
pub const VERSION_STRAIGHT: u16 = 2;
/// Bytes of one frame record of a straight table (version 2).
pub const FRAME_RECORD_SIZE: usize = 16;
/// Bytes of one frame record of a turning table (version 3): a version 2
/// record and the body's yaw.
pub const TURN_RECORD_SIZE: usize = 20;

/// Bytes of each frame record in a table of `version` (0: no records, or
/// an unknown version).
pub const fn record_size(version: u16) -> usize {
    match version {
        2 => FRAME_RECORD_SIZE,
        3 => TURN_RECORD_SIZE,
        _ => 0,
    }
}
/// Header size in bytes.
pub const HEADER_SIZE: usize = 96;
/// Joints per frame: three per leg, L11 … L43.
pub const JOINTS: usize = 12;
/// Length of the name field (bytes).
pub const NAME_LEN: usize = 32;
/// The longest table name: the name field less its terminating NUL.
pub const MAX_NAME_BYTES: usize = NAME_LEN - 1;
/// Bytes of the trailing CRC.
pub const CRC_SIZE: usize = 4;

/// What the 16-bit values of a table mean.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ValueUnit {
    /// Servo pulse width in whole microseconds (`uint16`).
    PwmMicroseconds,
    /// Joint angle in hundredths of a degree (`int16`).
    CentiDegrees,
    /// Joint angle in units of 1e-4 rad (`int16`).
    TenThousandthRadians,
}

impl ValueUnit {
    /// The code stored at offset 24.
    pub fn code(self) -> u8 {
        match self {
            ValueUnit::PwmMicroseconds => 1,
            ValueUnit::CentiDegrees => 2,
            ValueUnit::TenThousandthRadians => 3,
        }
    }

    /// The units with this code.
    pub fn from_code(code: u8) -> Option<ValueUnit> {
        match code {
            1 => Some(ValueUnit::PwmMicroseconds),
            2 => Some(ValueUnit::CentiDegrees),
            3 => Some(ValueUnit::TenThousandthRadians),
            _ => None,
        }
    }

    /// Value type code (offset 25): 1 uint16, 2 int16.
    pub fn value_type(self) -> u8 {
        match self {
            ValueUnit::PwmMicroseconds => 1,
            _ => 2,
        }
    }

    /// Units per LSB: 1 µs, 0.01°, 1e-4 rad.
    pub fn scale(self) -> f32 {
        match self {
            ValueUnit::PwmMicroseconds => 1.0,
            ValueUnit::CentiDegrees => 0.01,
            ValueUnit::TenThousandthRadians => 0.0001,
        }
    }

    /// The range of values the loader and the encoder accept (inclusive).
    pub fn valid_range(self) -> (i32, i32) {
        match self {
            // Hobby servos take roughly 500–2500 µs; allow a wide margin.
            ValueUnit::PwmMicroseconds => (100, 3000),
            ValueUnit::CentiDegrees => (-18000, 18000),
            ValueUnit::TenThousandthRadians => (-31416, 31416),
        }
    }

    /// `pwm_us`, `centideg` or `rad_1e-4`.
    pub fn name(self) -> &'static str {
        match self {
            ValueUnit::PwmMicroseconds => "pwm_us",
            ValueUnit::CentiDegrees => "centideg",
            ValueUnit::TenThousandthRadians => "rad_1e-4",
        }
    }
}

/// What a frame is doing: the phase code of a [`FrameRecord`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Phase {
    /// All feet down, the body shifts horizontally (in any direction) to
    /// move the centre of mass over the next support triangle.
    Sway,
    /// The swing foot rises straight up.
    Lift,
    /// The swing foot moves along the travel direction at lift height.
    Carry,
    /// The swing foot comes straight down.
    Place,
    /// All feet down, the body moves along the travel direction (the
    /// cycle's last push also takes back the sway accumulated so far).
    Push,
}

impl Phase {
    /// Every phase, in code order.
    pub const ALL: [Phase; 5] = [
        Phase::Sway,
        Phase::Lift,
        Phase::Carry,
        Phase::Place,
        Phase::Push,
    ];

    /// `sway`, `lift`, `carry`, `place` or `push`.
    pub fn name(self) -> &'static str {
        match self {
            Phase::Sway => "sway",
            Phase::Lift => "lift",
            Phase::Carry => "carry",
            Phase::Place => "place",
            Phase::Push => "push",
        }
    }

    /// The record's code: 1 sway, 2 lift, 3 carry, 4 place, 5 push.
    pub fn code(self) -> u8 {
        match self {
            Phase::Sway => 1,
            Phase::Lift => 2,
            Phase::Carry => 3,
            Phase::Place => 4,
            Phase::Push => 5,
        }
    }

    /// The phase with this record code.
    pub fn from_code(code: u8) -> Option<Phase> {
        Phase::ALL.into_iter().find(|p| p.code() == code)
    }

    /// True for lift, carry and place (one foot in the air).
    pub fn is_swing(self) -> bool {
        matches!(self, Phase::Lift | Phase::Carry | Phase::Place)
    }
}

/// The validated header of a binary table.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Header {
    /// Format version.
    pub version: u16,
    /// Gait id (see [`crate::ids`]).
    pub gait_id: u16,
    /// Frames in the payload.
    pub frame_count: u32,
    /// Units of the values.
    pub units: ValueUnit,
    /// Units per LSB.
    pub scale: f32,
    /// Bytes of each frame record: 16 in version 2, 20 in version 3, 0 in
    /// version 1 (no records).
    pub frame_record_size: u16,
    /// Frame period (µs).
    pub frame_period_us: u32,
    /// Stride (µm).
    pub stride_um: u32,
    /// The body's turn per cycle (µrad, counter-clockwise positive): 0
    /// except in a version 3 table.
    pub turn_urad: i32,
    /// PWM channel of each joint.
    pub channels: [u8; JOINTS],
    /// Gait name bytes (NUL-padded).
    pub name: [u8; NAME_LEN],
    /// The stored CRC-32.
    pub crc32: u32,
}

impl Header {
    /// The gait name (the bytes before the first NUL; validated UTF-8).
    pub fn name_str(&self) -> &str {
        let end = self.name.iter().position(|&b| b == 0).unwrap_or(NAME_LEN);
        core::str::from_utf8(&self.name[..end]).unwrap_or("")
    }
}

/// What a frame is doing (frame records of versions 2 and 3), so that a controller
/// can tell where it may switch gaits and a simulator how the body moves.
///
/// Layout, 16 bytes in version 2: `u8` stance mask (bit *i* set: the foot
/// of Leg *i*+1 is on the ground), `u8` phase (1 sway, 2 lift, 3 carry,
/// 4 place, 5 push; see [`Phase`]), `u8` swing leg (1–4 during lift, carry
/// and place, else 0), `u8` reserved (0), then `i32` x, y, z of the body
/// at this frame relative to the body at the table's start pose, in
/// micrometres, along the body axes of the start pose. Version 3 (a
/// turning gait) appends `i32` yaw: the body's heading at this frame
/// relative to the start pose, in µrad, counter-clockwise positive; the
/// last frame's yaw is the header's turn per cycle. A straight gait's body
/// never turns, so version 2 stores no yaw (it reads as 0).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FrameRecord {
    /// Bit *i* set: the foot of Leg *i*+1 is on the ground.
    pub stance_mask: u8,
    /// Phase code: 1 sway, 2 lift, 3 carry, 4 place, 5 push.
    pub phase: u8,
    /// The swinging leg (1–4), 0 when all feet are down.
    pub swing_leg: u8,
    /// Body position relative to the start pose (µm, the start pose's body
    /// axes).
    pub body_um: [i32; 3],
    /// Body yaw relative to the start pose (µrad, counter-clockwise
    /// positive); stored in version 3 records only, 0 in version 2.
    pub yaw_urad: i32,
}

impl FrameRecord {
    /// Every foot is on the ground.
    pub const ALL_FEET_DOWN: u8 = 0b1111;

    /// True when all four feet stand. Necessary for a switch but not
    /// enough: a gait's transitions start from its *last* frame (the only
    /// place where a controller may change tables).
    pub fn all_feet_down(&self) -> bool {
        self.stance_mask == Self::ALL_FEET_DOWN
    }

    /// The phase, when the code is valid (always, in a decoded table).
    pub fn phase(&self) -> Option<Phase> {
        Phase::from_code(self.phase)
    }

    /// `Err(what)` naming the inconsistent field, or `Ok` when the record
    /// follows the rules of docs/table-format.md (phase code 1–5; a swing
    /// phase names leg 1–4 and has every other foot down; sway and push
    /// have all feet down and no swing leg).
    pub fn check(&self) -> Result<(), &'static str> {
        let swinging = matches!(self.phase, 2..=4);
        if !(1..=5).contains(&self.phase) {
            Err("phase code")
        } else if swinging && !(1..=4).contains(&self.swing_leg) {
            Err("swing leg")
        } else if swinging && self.stance_mask != Self::ALL_FEET_DOWN & !(1 << (self.swing_leg - 1))
        {
            Err("stance mask (must be every leg but the swing leg)")
        } else if !swinging && (self.swing_leg != 0 || self.stance_mask != Self::ALL_FEET_DOWN) {
            Err("stance mask or swing leg (sway and push frames have all feet down)")
        } else {
            Ok(())
        }
    }

    /// The record's 20 bytes as version 3 stores them; a version 2 record
    /// is the first [`FRAME_RECORD_SIZE`] of them.
    pub fn to_bytes(self) -> [u8; TURN_RECORD_SIZE] {
        let mut b = [0u8; TURN_RECORD_SIZE];
        b[0] = self.stance_mask;
        b[1] = self.phase;
        b[2] = self.swing_leg;
        for (k, v) in self.body_um.iter().chain([&self.yaw_urad]).enumerate() {
            b[4 + 4 * k..8 + 4 * k].copy_from_slice(&v.to_le_bytes());
        }
        b
    }

    /// The record of `size` bytes (16, or 20 with the yaw) at the start of
    /// `b`, and its reserved byte.
    fn from_bytes(b: &[u8], size: usize) -> Option<(FrameRecord, u8)> {
        let b = b.get(..size)?;
        let i = |k: usize| -> Option<i32> {
            Some(i32::from_le_bytes(
                b.get(4 + 4 * k..8 + 4 * k)?.try_into().ok()?,
            ))
        };
        Some((
            FrameRecord {
                stance_mask: b[0],
                phase: b[1],
                swing_leg: b[2],
                body_um: [i(0)?, i(1)?, i(2)?],
                yaw_urad: if size == TURN_RECORD_SIZE { i(3)? } else { 0 },
            },
            b[3],
        ))
    }
}

/// A validated table borrowed from its bytes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TableView<'a> {
    /// The header.
    pub header: Header,
    payload: &'a [u8],
    records: &'a [u8],
}

impl TableView<'_> {
    /// The raw value of `joint` (0..12) in `frame`, or `None` out of range.
    pub fn value(&self, frame: usize, joint: usize) -> Option<i32> {
        if joint >= JOINTS || frame >= self.header.frame_count as usize {
            return None;
        }
        let at = (frame * JOINTS + joint) * 2;
        let b = [*self.payload.get(at)?, *self.payload.get(at + 1)?];
        Some(match self.header.units {
            ValueUnit::PwmMicroseconds => i32::from(u16::from_le_bytes(b)),
            _ => i32::from(i16::from_le_bytes(b)),
        })
    }

    /// The record of `frame` (versions 2 and 3), or `None` out of range or
    /// in a version 1 table.
    pub fn record(&self, frame: usize) -> Option<FrameRecord> {
        let size = usize::from(self.header.frame_record_size);
        if size == 0 {
            return None;
        }
        let at = frame.checked_mul(size)?;
        FrameRecord::from_bytes(self.records.get(at..)?, size).map(|(r, _)| r)
    }

    /// True when the table has frame records (versions 2 and 3).
    pub fn has_records(&self) -> bool {
        !self.records.is_empty()
    }

    /// The twelve values of `frame`.
    pub fn frame(&self, frame: usize) -> Option<[i32; JOINTS]> {
        let mut out = [0; JOINTS];
        for (j, v) in out.iter_mut().enumerate() {
            *v = self.value(frame, j)?;
        }
        Some(out)
    }

    /// The twelve pulse widths (µs) of `frame`, for a table in
    /// [`ValueUnit::PwmMicroseconds`]; `None` for other units or out of
    /// range.
    pub fn pulses_us(&self, frame: usize) -> Option<[u16; JOINTS]> {
        if self.header.units != ValueUnit::PwmMicroseconds {
            return None;
        }
        let mut out = [0; JOINTS];
        for (j, v) in out.iter_mut().enumerate() {
            *v = u16::try_from(self.value(frame, j)?).ok()?;
        }
        Some(out)
    }
}

/// Why bytes are not a valid table.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BinaryError {
    /// Shorter than a header and a CRC.
    TooShort {
        /// Bytes given.
        len: usize,
    },
    /// The magic bytes are wrong: not a spider-kit table.
    BadMagic,
    /// A version this loader does not know.
    UnsupportedVersion {
        /// The version found.
        version: u16,
    },
    /// The header size field is wrong.
    BadHeaderSize {
        /// The size found.
        size: u16,
    },
    /// The file size field disagrees with the length.
    LengthMismatch {
        /// Length recorded in the header.
        recorded: u32,
        /// Bytes given.
        actual: usize,
    },
    /// The frame count and joints do not account for the length.
    PayloadMismatch {
        /// Frames recorded.
        frames: u32,
        /// Joints per frame recorded.
        joints: u16,
        /// Bytes given.
        actual: usize,
    },
    /// The checksum does not match: the file is corrupted.
    BadChecksum {
        /// CRC stored.
        stored: u32,
        /// CRC computed.
        computed: u32,
    },
    /// A header field holds a value it may not.
    BadField {
        /// Byte offset of the field.
        offset: usize,
        /// Field name.
        field: &'static str,
    },
    /// A frame record holds inconsistent values.
    BadRecord {
        /// Frame.
        frame: usize,
        /// What is wrong.
        field: &'static str,
    },
    /// A compact keyframe table (format version 4) given to the loader of
    /// full tables; read it with [`crate::keys::decode`].
    CompactTable,
    /// The keyframes of a compact table are malformed.
    BadKeys(crate::keys::KeysError),
    /// A payload value is outside the range its units allow.
    ValueOutOfRange {
        /// Frame.
        frame: usize,
        /// Joint 0..12.
        joint: usize,
        /// Value.
        value: i32,
    },
}

impl fmt::Display for BinaryError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            BinaryError::TooShort { len } => write!(
                f,
                "truncated: {len} bytes, a table has at least {} (header and checksum)",
                HEADER_SIZE + CRC_SIZE
            ),
            BinaryError::BadMagic => f.write_str("not a spider-kit gait table (bad magic bytes)"),
            BinaryError::UnsupportedVersion { version } => write!(
                f,
                "format version {version} is not supported (this loader reads versions 1 to {VERSION})"
            ),
            BinaryError::BadHeaderSize { size } => {
                write!(f, "header size {size} is wrong (expected {HEADER_SIZE})")
            }
            BinaryError::LengthMismatch { recorded, actual } => write!(
                f,
                "truncated or extended: the header records {recorded} bytes, the file has {actual}"
            ),
            BinaryError::PayloadMismatch {
                frames,
                joints,
                actual,
            } => write!(
                f,
                "{frames} frames of {joints} joints do not fit a file of {actual} bytes"
            ),
            BinaryError::BadChecksum { stored, computed } => write!(
                f,
                "corrupted: CRC-32 is {computed:#010x}, the file says {stored:#010x}"
            ),
            BinaryError::BadRecord { frame, field } => {
                write!(f, "invalid {field} in the record of frame {frame}")
            }
            BinaryError::BadField { offset, field } => {
                write!(f, "invalid {field} (header offset {offset})")
            }
            BinaryError::CompactTable => f.write_str(
                "a compact keyframe table (format version 4), not a table of every frame: read it as one (spider_table::keys::decode)",
            ),
            BinaryError::BadKeys(e) => write!(f, "{e}"),
            BinaryError::ValueOutOfRange {
                frame,
                joint,
                value,
            } => write!(
                f,
                "value {value} of joint L{}{} in frame {frame} is out of range",
                joint / 3 + 1,
                joint % 3 + 1
            ),
        }
    }
}

impl core::error::Error for BinaryError {}

fn u16_at(b: &[u8], at: usize) -> u16 {
    u16::from_le_bytes([b[at], b[at + 1]])
}

fn u32_at(b: &[u8], at: usize) -> u32 {
    u32::from_le_bytes([b[at], b[at + 1], b[at + 2], b[at + 3]])
}

/// Validates `bytes` as a binary table and returns a view of it.
///
/// Checks, in order: length, magic, version, header size, file size, frame
/// count against the length, CRC-32, every header field, every value's
/// range, every frame record. Never panics, whatever the input.
pub fn decode(bytes: &[u8]) -> Result<TableView<'_>, BinaryError> {
    let len = bytes.len();
    let (version, joints, frames) = check_prelude(bytes, HEADER_SIZE + CRC_SIZE, |version| {
        if version == crate::keys::KEYS_VERSION {
            Err(BinaryError::CompactTable)
        } else if !(1..=VERSION).contains(&version) {
            Err(BinaryError::UnsupportedVersion { version })
        } else {
            Ok(())
        }
    })?;
    let record_size = record_size(version);
    let payload_len = u64::from(frames) * u64::from(joints) * 2;
    let records_len = u64::from(frames) * record_size as u64;
    if joints as usize != JOINTS
        || frames == 0
        || (HEADER_SIZE as u64 + payload_len + records_len + CRC_SIZE as u64) != len as u64
    {
        return Err(BinaryError::PayloadMismatch {
            frames,
            joints,
            actual: len,
        });
    }
    let stored = check_crc(bytes)?;
    let header = decode_fields(bytes, version, record_size, frames, stored)?;
    let view = TableView {
        header,
        payload: &bytes[HEADER_SIZE..HEADER_SIZE + payload_len as usize],
        records: &bytes[HEADER_SIZE + payload_len as usize..len - CRC_SIZE],
    };
    let mismatch = BinaryError::PayloadMismatch {
        frames,
        joints,
        actual: len,
    };
    check_values(&view).map_err(|e| e.unwrap_or(mismatch))?;
    check_records(&view).map_err(|e| e.unwrap_or(mismatch))?;
    Ok(view)
}

/// The header of a compact table (format `version` 4): length, magic,
/// version, header size, file size, joints and frame count, CRC-32, then
/// the fields as in [`decode`] with a frame record size of 0.
pub(crate) fn decode_header(bytes: &[u8], version: u16) -> Result<Header, BinaryError> {
    let len = bytes.len();
    let min_len = HEADER_SIZE + crate::keys::BLOB_HEADER_SIZE + CRC_SIZE;
    let (_, joints, frames) = check_prelude(bytes, min_len, |found| {
        if found == version {
            Ok(())
        } else {
            Err(BinaryError::UnsupportedVersion { version: found })
        }
    })?;
    if joints as usize != JOINTS || frames == 0 || frames > u32::from(u16::MAX) {
        return Err(BinaryError::PayloadMismatch {
            frames,
            joints,
            actual: len,
        });
    }
    let stored = check_crc(bytes)?;
    decode_fields(bytes, version, 0, frames, stored)
}

/// The checks every version's header starts with, in this order: at least
/// `min_len` bytes, the magic, the version (`version_ok`), the header size,
/// the recorded file length. Returns the version, joints and frames fields.
fn check_prelude(
    bytes: &[u8],
    min_len: usize,
    version_ok: impl Fn(u16) -> Result<(), BinaryError>,
) -> Result<(u16, u16, u32), BinaryError> {
    let len = bytes.len();
    if len < min_len {
        return Err(BinaryError::TooShort { len });
    }
    if bytes[..8] != MAGIC {
        return Err(BinaryError::BadMagic);
    }
    let version = u16_at(bytes, 8);
    version_ok(version)?;
    let header_size = u16_at(bytes, 10);
    if usize::from(header_size) != HEADER_SIZE {
        return Err(BinaryError::BadHeaderSize { size: header_size });
    }
    let recorded = u32_at(bytes, 12);
    if usize::try_from(recorded).ok() != Some(len) {
        return Err(BinaryError::LengthMismatch {
            recorded,
            actual: len,
        });
    }
    Ok((version, u16_at(bytes, 18), u32_at(bytes, 20)))
}

/// The CRC-32 in the last four bytes, checked against the rest; returns it.
fn check_crc(bytes: &[u8]) -> Result<u32, BinaryError> {
    let len = bytes.len();
    let stored = u32_at(bytes, len - CRC_SIZE);
    let computed = crc32(&bytes[..len - CRC_SIZE]);
    if stored != computed {
        return Err(BinaryError::BadChecksum { stored, computed });
    }
    Ok(stored)
}

/// The header fields after the length and CRC checks.
fn decode_fields(
    bytes: &[u8],
    version: u16,
    record_size: usize,
    frames: u32,
    crc32: u32,
) -> Result<Header, BinaryError> {
    let bad = |offset: usize, field: &'static str| Err(BinaryError::BadField { offset, field });
    let Some(units) = ValueUnit::from_code(bytes[24]) else {
        return bad(24, "units");
    };
    if bytes[25] != units.value_type() {
        return bad(25, "value type");
    }
    let frame_record_size = u16_at(bytes, 26);
    if usize::from(frame_record_size) != record_size {
        return bad(26, "frame record size");
    }
    let scale = f32::from_le_bytes([bytes[28], bytes[29], bytes[30], bytes[31]]);
    if scale.to_bits() != units.scale().to_bits() {
        return bad(28, "scale");
    }
    let frame_period_us = u32_at(bytes, 32);
    if frame_period_us == 0 {
        return bad(32, "frame period");
    }
    let mut channels = [0u8; JOINTS];
    channels.copy_from_slice(&bytes[40..52]);
    for (i, c) in channels.iter().enumerate() {
        if channels[..i].contains(c) {
            return bad(40 + i, "channel map (duplicate channel)");
        }
    }
    let turn_urad = i32::from_le_bytes([bytes[52], bytes[53], bytes[54], bytes[55]]);
    // Version 4 (compact) carries the turn of the table it compacts.
    if version < 3 && turn_urad != 0 {
        return bad(52, "reserved field");
    }
    let mut name = [0u8; NAME_LEN];
    name.copy_from_slice(&bytes[56..56 + NAME_LEN]);
    let Some(end) = name.iter().position(|&b| b == 0) else {
        return bad(56, "gait name (no terminating NUL)");
    };
    if end == 0
        || core::str::from_utf8(&name[..end]).is_err()
        || name[end..].iter().any(|&b| b != 0)
    {
        return bad(56, "gait name");
    }
    if bytes[88..96].iter().any(|&b| b != 0) {
        return bad(88, "reserved field");
    }
    Ok(Header {
        version,
        gait_id: u16_at(bytes, 16),
        frame_count: frames,
        units,
        scale,
        frame_record_size,
        frame_period_us,
        stride_um: u32_at(bytes, 36),
        turn_urad,
        channels,
        name,
        crc32,
    })
}

/// Every value inside its units' range; `Err(None)` when a value cannot be
/// read at all.
fn check_values(view: &TableView<'_>) -> Result<(), Option<BinaryError>> {
    let (lo, hi) = view.header.units.valid_range();
    for frame in 0..view.header.frame_count as usize {
        for joint in 0..JOINTS {
            match view.value(frame, joint) {
                Some(v) if (lo..=hi).contains(&v) => {}
                Some(value) => {
                    return Err(Some(BinaryError::ValueOutOfRange {
                        frame,
                        joint,
                        value,
                    }));
                }
                None => return Err(None),
            }
        }
    }
    Ok(())
}

/// Every frame record consistent, its reserved byte 0; `Err(None)` when a
/// record cannot be read at all.
fn check_records(view: &TableView<'_>) -> Result<(), Option<BinaryError>> {
    if !view.has_records() {
        return Ok(());
    }
    let size = usize::from(view.header.frame_record_size);
    for frame in 0..view.header.frame_count as usize {
        let (record, reserved) = view
            .records
            .get(frame * size..)
            .and_then(|b| FrameRecord::from_bytes(b, size))
            .ok_or(None)?;
        if reserved != 0 {
            return Err(Some(BinaryError::BadRecord {
                frame,
                field: "reserved byte",
            }));
        }
        record
            .check()
            .map_err(|field| Some(BinaryError::BadRecord { frame, field }))?;
    }
    Ok(())
}

/// CRC-32 (IEEE 802.3, as zlib's `crc32`) of `bytes`.
pub fn crc32(bytes: &[u8]) -> u32 {
    let mut h = crc32fast::Hasher::new();
    h.update(bytes);
    h.finalize()
}

/// What [`encode_into`] needs besides the values.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EncodeHeader<'a> {
    /// Gait id.
    pub gait_id: u16,
    /// Gait name (1 to [`MAX_NAME_BYTES`] bytes of UTF-8, no NUL).
    pub name: &'a str,
    /// Units.
    pub units: ValueUnit,
    /// Frame period (µs).
    pub frame_period_us: u32,
    /// Stride (µm).
    pub stride_um: u32,
    /// The body's turn per cycle (µrad, counter-clockwise positive); 0 for
    /// a straight gait. Non-zero needs frame records (version 3).
    pub turn_urad: i32,
    /// Channel of each joint.
    pub channels: [u8; JOINTS],
}

/// Why a table cannot be encoded.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EncodeError {
    /// The name is empty, holds a NUL, or does not fit the 32-byte field
    /// (at most [`MAX_NAME_BYTES`] bytes and a NUL).
    BadName {
        /// Its length in bytes.
        len: usize,
    },
    /// A value does not fit its 16-bit type or the accepted range.
    ValueRange {
        /// Frame.
        frame: usize,
        /// Joint 0..12.
        joint: usize,
        /// Value.
        value: i32,
        /// Units.
        units: ValueUnit,
    },
    /// No frames.
    Empty,
    /// A turn per cycle without frame records (version 1 has no turn).
    TurnWithoutRecords,
    /// More frames than a file can hold (its size is a `u32`).
    TooLarge {
        /// Frames given.
        frames: usize,
    },
    /// Not one record per frame.
    RecordCount {
        /// Records given.
        records: usize,
        /// Frames given.
        frames: usize,
    },
    /// A record is inconsistent.
    BadRecord {
        /// Frame.
        frame: usize,
        /// What is wrong.
        field: &'static str,
    },
    /// The output buffer is shorter than [`encoded_len_for`].
    BufferTooSmall {
        /// Bytes needed.
        needed: usize,
        /// Bytes given.
        given: usize,
    },
}

impl fmt::Display for EncodeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            EncodeError::BadName { len } => write!(
                f,
                "the table name ({len} bytes) must be 1 to {MAX_NAME_BYTES} bytes of UTF-8 without NUL"
            ),
            EncodeError::ValueRange {
                frame,
                joint,
                value,
                units,
            } => write!(
                f,
                "value {value} of joint {joint} in frame {frame} is outside the range of {} values",
                units.name()
            ),
            EncodeError::Empty => f.write_str("a table needs at least one frame"),
            EncodeError::TurnWithoutRecords => {
                f.write_str("a turning table needs frame records (format version 3)")
            }
            EncodeError::TooLarge { frames } => {
                write!(f, "{frames} frames do not fit a table file")
            }
            EncodeError::RecordCount { records, frames } => {
                write!(f, "{records} frame records for {frames} frames")
            }
            EncodeError::BadRecord { frame, field } => {
                write!(f, "invalid {field} in the record of frame {frame}")
            }
            EncodeError::BufferTooSmall { needed, given } => write!(
                f,
                "the output buffer holds {given} bytes, the table needs {needed}"
            ),
        }
    }
}

impl core::error::Error for EncodeError {}

/// Bytes of a straight table of `frames` frames: version 2 with records,
/// or version 1 without. A turning table needs [`encoded_len_for`].
pub fn encoded_len(frames: usize, with_records: bool) -> usize {
    let record = if with_records { FRAME_RECORD_SIZE } else { 0 };
    HEADER_SIZE + frames * (JOINTS * 2 + record) + CRC_SIZE
}

/// Bytes [`encode_into`] writes for `h` and `frames` frames, with or
/// without records: a turning table's (version 3) records are 20 bytes.
pub fn encoded_len_for(h: &EncodeHeader<'_>, frames: usize, with_records: bool) -> usize {
    let record = match (with_records, h.turn_urad != 0) {
        (false, _) => 0,
        (true, false) => FRAME_RECORD_SIZE,
        (true, true) => TURN_RECORD_SIZE,
    };
    HEADER_SIZE + frames * (JOINTS * 2 + record) + CRC_SIZE
}

/// Writes a binary table (see the layout above) into the start of `out`:
/// version 2 (3 with a turn) with one record per frame, or version 1 when
/// `records` is `None`. Returns the bytes written ([`encoded_len_for`]).
pub fn encode_into(
    h: &EncodeHeader<'_>,
    frames: &[[i32; JOINTS]],
    records: Option<&[FrameRecord]>,
    out: &mut [u8],
) -> Result<usize, EncodeError> {
    if frames.is_empty() {
        return Err(EncodeError::Empty);
    }
    if h.name.len() > MAX_NAME_BYTES || h.name.is_empty() || h.name.contains('\0') {
        return Err(EncodeError::BadName { len: h.name.len() });
    }
    if let Some(records) = records {
        if records.len() != frames.len() {
            return Err(EncodeError::RecordCount {
                records: records.len(),
                frames: frames.len(),
            });
        }
        if let Some((frame, field)) = records
            .iter()
            .enumerate()
            .find_map(|(k, r)| r.check().err().map(|d| (k, d)))
        {
            return Err(EncodeError::BadRecord { frame, field });
        }
        if h.turn_urad == 0 {
            if let Some(frame) = records.iter().position(|r| r.yaw_urad != 0) {
                return Err(EncodeError::BadRecord {
                    frame,
                    field: "yaw (a table without a turn per cycle stores none)",
                });
            }
        }
    }
    let (version, record_size) = match records {
        Some(_) if h.turn_urad != 0 => (VERSION, TURN_RECORD_SIZE),
        Some(_) => (VERSION_STRAIGHT, FRAME_RECORD_SIZE),
        None if h.turn_urad != 0 => return Err(EncodeError::TurnWithoutRecords),
        None => (1, 0),
    };
    let len = encoded_len_for(h, frames.len(), records.is_some());
    let (Ok(len32), Ok(count32)) = (u32::try_from(len), u32::try_from(frames.len())) else {
        return Err(EncodeError::TooLarge {
            frames: frames.len(),
        });
    };
    if out.len() < len {
        return Err(EncodeError::BufferTooSmall {
            needed: len,
            given: out.len(),
        });
    }
    let out = &mut out[..len];
    out.fill(0);
    let mut w = Writer { out, at: 0 };
    w.put(&MAGIC);
    w.put(&version.to_le_bytes());
    w.put(&(HEADER_SIZE as u16).to_le_bytes());
    w.put(&len32.to_le_bytes());
    w.put(&h.gait_id.to_le_bytes());
    w.put(&(JOINTS as u16).to_le_bytes());
    w.put(&count32.to_le_bytes());
    w.put(&[h.units.code(), h.units.value_type()]);
    w.put(&(record_size as u16).to_le_bytes());
    w.put(&h.units.scale().to_le_bytes());
    w.put(&h.frame_period_us.to_le_bytes());
    w.put(&h.stride_um.to_le_bytes());
    w.put(&h.channels);
    w.put(&h.turn_urad.to_le_bytes());
    let mut name = [0u8; NAME_LEN];
    name[..h.name.len()].copy_from_slice(h.name.as_bytes());
    w.put(&name);
    w.put(&[0; 8]);
    debug_assert_eq!(w.at, HEADER_SIZE);
    let (lo, hi) = h.units.valid_range();
    for (frame, values) in frames.iter().enumerate() {
        for (joint, &value) in values.iter().enumerate() {
            if !(lo..=hi).contains(&value) {
                return Err(EncodeError::ValueRange {
                    frame,
                    joint,
                    value,
                    units: h.units,
                });
            }
            // In range, so the value fits its 16-bit type, and the low 16
            // bits are that type's bytes: a u16 pulse width or an i16 angle
            // in two's complement alike.
            w.put(&(value as u16).to_le_bytes());
        }
    }
    for r in records.unwrap_or_default() {
        w.put(&r.to_bytes()[..record_size]);
    }
    debug_assert_eq!(w.at, len - CRC_SIZE);
    let crc = crc32(&w.out[..len - CRC_SIZE]);
    w.put(&crc.to_le_bytes());
    Ok(len)
}

/// Appends to a buffer sized by [`encoded_len`].
struct Writer<'a> {
    out: &'a mut [u8],
    at: usize,
}

impl Writer<'_> {
    fn put(&mut self, bytes: &[u8]) {
        // The buffer was sized by `encoded_len` for exactly these writes.
        if let Some(dst) = self.out.get_mut(self.at..self.at + bytes.len()) {
            dst.copy_from_slice(bytes);
        }
        self.at += bytes.len();
    }
}
