//! The checksummed binary lookup table: encoder and validating loader.
//!
//! Layout (little-endian; docs/table-format.md is the reference):
//!
//! ```text
//! offset size  field
//!      0    8  magic "SPKGAIT\0"
//!      8    2  format version (2; version 1 is still read)
//!     10    2  header size (96)
//!     12    4  file size in bytes (header + values + records + 4-byte CRC)
//!     16    2  gait id (1 forward, 2 backward, 3 left, 4 right, 0 other;
//!              a transition from gait a to gait b is 256·a + b)
//!     18    2  joints per frame (12)
//!     20    4  frame count (≥ 1)
//!     24    1  units (1 PWM µs, 2 hundredths of a degree, 3 1e-4 rad)
//!     25    1  value type (1 uint16, 2 int16)
//!     26    2  frame record size (16 in version 2; 0 in version 1)
//!     28    4  scale: units per LSB, IEEE-754 f32 (1.0, 0.01, 0.0001)
//!     32    4  frame period (µs, ≥ 1)
//!     36    4  stride (µm)
//!     40   12  PWM channel of each joint, L11 … L43
//!     52    4  reserved, 0
//!     56   32  gait name, UTF-8, NUL-padded (at least one NUL)
//!     88    8  reserved, 0
//!     96    …  values: frame count × 12 values of 2 bytes, frame by frame,
//!              joints in the order L11 L12 L13 L21 … L43
//!      …    …  (version 2) frame records: frame count × 16 bytes, see
//!              [`FrameRecord`]
//!    end−4  4  CRC-32 (IEEE 802.3, as zlib's crc32) of every byte before it
//! ```
//!
//! [`decode`] validates every field against the file length, the CRC and the
//! value ranges and never panics. It uses only `core` (no allocation, no
//! I/O), so the same code can run on a microcontroller.

use core::fmt;

/// The magic bytes at offset 0.
pub const MAGIC: [u8; 8] = *b"SPKGAIT\0";
/// The format version this code writes (it also reads version 1).
pub const VERSION: u16 = 2;
/// Bytes of one frame record (version 2).
pub const FRAME_RECORD_SIZE: usize = 16;
/// Header size in bytes.
pub const HEADER_SIZE: usize = 96;
/// Joints per frame.
pub const JOINTS: usize = 12;
/// Length of the name field.
pub const NAME_LEN: usize = 32;
/// Bytes of the trailing CRC.
pub const CRC_SIZE: usize = 4;

/// What the payload integers mean.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Units {
    /// Servo pulse width in whole microseconds (`uint16`).
    PwmMicroseconds,
    /// Joint angle in hundredths of a degree (`int16`).
    CentiDegrees,
    /// Joint angle in units of 1e-4 rad (`int16`).
    TenThousandthRadians,
}

impl Units {
    /// The code stored at offset 24.
    pub fn code(self) -> u8 {
        match self {
            Units::PwmMicroseconds => 1,
            Units::CentiDegrees => 2,
            Units::TenThousandthRadians => 3,
        }
    }

    /// The units with this code.
    pub fn from_code(code: u8) -> Option<Units> {
        match code {
            1 => Some(Units::PwmMicroseconds),
            2 => Some(Units::CentiDegrees),
            3 => Some(Units::TenThousandthRadians),
            _ => None,
        }
    }

    /// Value type code (offset 25): 1 uint16, 2 int16.
    pub fn value_type(self) -> u8 {
        match self {
            Units::PwmMicroseconds => 1,
            _ => 2,
        }
    }

    /// Units per LSB: 1 µs, 0.01°, 1e-4 rad.
    pub fn scale(self) -> f32 {
        match self {
            Units::PwmMicroseconds => 1.0,
            Units::CentiDegrees => 0.01,
            Units::TenThousandthRadians => 0.0001,
        }
    }

    /// The range of values the loader accepts.
    pub fn valid_range(self) -> (i32, i32) {
        match self {
            // Hobby servos take roughly 500–2500 µs; allow a wide margin.
            Units::PwmMicroseconds => (100, 3000),
            Units::CentiDegrees => (-18000, 18000),
            Units::TenThousandthRadians => (-31416, 31416),
        }
    }

    /// `pwm_us`, `centideg` or `rad_e-4`.
    pub fn name(self) -> &'static str {
        match self {
            Units::PwmMicroseconds => "pwm_us",
            Units::CentiDegrees => "centideg",
            Units::TenThousandthRadians => "rad_1e-4",
        }
    }
}

/// The validated header of a binary table.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Header {
    /// Format version.
    pub version: u16,
    /// Gait id.
    pub gait_id: u16,
    /// Frames in the payload.
    pub frame_count: u32,
    /// Units of the values.
    pub units: Units,
    /// Units per LSB.
    pub scale: f32,
    /// Bytes of each frame record: 16 in version 2, 0 in version 1 (no
    /// records).
    pub frame_record_size: u16,
    /// Frame period (µs).
    pub frame_period_us: u32,
    /// Stride (µm).
    pub stride_um: u32,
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

/// What a frame is doing (version 2 frame records), so that a controller
/// can tell where it may switch gaits and a simulator how the body moves.
///
/// Layout, 16 bytes: `u8` stance mask (bit *i* set: the foot of Leg *i*+1
/// is on the ground), `u8` phase (1 sway, 2 lift, 3 carry, 4 place,
/// 5 push), `u8` swing leg (1–4 during lift, carry and place, else 0), `u8`
/// reserved (0), then `i32` x, y, z of the body at this frame relative to
/// the body at the table's start pose, in micrometres, along the body axes
/// (the body never turns).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FrameRecord {
    /// Bit *i* set: the foot of Leg *i*+1 is on the ground.
    pub stance_mask: u8,
    /// Phase code: 1 sway, 2 lift, 3 carry, 4 place, 5 push.
    pub phase: u8,
    /// The swinging leg (1–4), 0 when all feet are down.
    pub swing_leg: u8,
    /// Body position relative to the start pose (µm, body axes).
    pub body_um: [i32; 3],
}

impl FrameRecord {
    /// Every foot is on the ground.
    pub const ALL_FEET_DOWN: u8 = 0b1111;

    /// True when all four feet stand. Necessary for a switch but not
    /// enough: a gait's transitions start from its *last* frame (the only
    /// place where spider-kit's controller changes tables).
    pub fn all_feet_down(&self) -> bool {
        self.stance_mask == Self::ALL_FEET_DOWN
    }

    /// Why these values are inconsistent, or `None` when they are valid.
    fn defect(&self) -> Option<&'static str> {
        let swinging = matches!(self.phase, 2..=4);
        if !(1..=5).contains(&self.phase) {
            Some("phase code")
        } else if swinging && !(1..=4).contains(&self.swing_leg) {
            Some("swing leg")
        } else if swinging && self.stance_mask != Self::ALL_FEET_DOWN & !(1 << (self.swing_leg - 1))
        {
            Some("stance mask (must be every leg but the swing leg)")
        } else if !swinging && (self.swing_leg != 0 || self.stance_mask != Self::ALL_FEET_DOWN) {
            Some("stance mask or swing leg (sway and push frames have all feet down)")
        } else {
            None
        }
    }

    fn to_bytes(self) -> [u8; FRAME_RECORD_SIZE] {
        let mut b = [0u8; FRAME_RECORD_SIZE];
        b[0] = self.stance_mask;
        b[1] = self.phase;
        b[2] = self.swing_leg;
        for (k, v) in self.body_um.iter().enumerate() {
            b[4 + 4 * k..8 + 4 * k].copy_from_slice(&v.to_le_bytes());
        }
        b
    }

    fn from_bytes(b: &[u8]) -> Option<(FrameRecord, u8)> {
        let b: &[u8; FRAME_RECORD_SIZE] = b.get(..FRAME_RECORD_SIZE)?.try_into().ok()?;
        let i =
            |k: usize| i32::from_le_bytes([b[4 + 4 * k], b[5 + 4 * k], b[6 + 4 * k], b[7 + 4 * k]]);
        Some((
            FrameRecord {
                stance_mask: b[0],
                phase: b[1],
                swing_leg: b[2],
                body_um: [i(0), i(1), i(2)],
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
            Units::PwmMicroseconds => i32::from(u16::from_le_bytes(b)),
            _ => i32::from(i16::from_le_bytes(b)),
        })
    }

    /// The record of `frame` (version 2), or `None` out of range or in a
    /// version 1 table.
    pub fn record(&self, frame: usize) -> Option<FrameRecord> {
        let at = frame.checked_mul(FRAME_RECORD_SIZE)?;
        FrameRecord::from_bytes(self.records.get(at..)?).map(|(r, _)| r)
    }

    /// True when the table has frame records (version 2).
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
                "format version {version} is not supported (this loader reads versions 1 and {VERSION})"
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
/// range. Never panics, whatever the input.
pub fn decode(bytes: &[u8]) -> Result<TableView<'_>, BinaryError> {
    let len = bytes.len();
    if len < HEADER_SIZE + CRC_SIZE {
        return Err(BinaryError::TooShort { len });
    }
    if bytes[..8] != MAGIC {
        return Err(BinaryError::BadMagic);
    }
    let version = u16_at(bytes, 8);
    if version != 1 && version != VERSION {
        return Err(BinaryError::UnsupportedVersion { version });
    }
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
    let joints = u16_at(bytes, 18);
    let frames = u32_at(bytes, 20);
    let record_size = if version == 1 { 0 } else { FRAME_RECORD_SIZE };
    let payload_len = (frames as u64) * u64::from(joints) * 2;
    let records_len = (frames as u64) * record_size as u64;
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
    let stored = u32_at(bytes, len - CRC_SIZE);
    let computed = crc32(&bytes[..len - CRC_SIZE]);
    if stored != computed {
        return Err(BinaryError::BadChecksum { stored, computed });
    }
    let bad = |offset: usize, field: &'static str| Err(BinaryError::BadField { offset, field });
    let Some(units) = Units::from_code(bytes[24]) else {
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
    let stride_um = u32_at(bytes, 36);
    let mut channels = [0u8; JOINTS];
    channels.copy_from_slice(&bytes[40..52]);
    for (i, c) in channels.iter().enumerate() {
        if channels[..i].contains(c) {
            return bad(40 + i, "channel map (duplicate channel)");
        }
    }
    if bytes[52..56].iter().any(|&b| b != 0) {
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
    let view = TableView {
        header: Header {
            version,
            gait_id: u16_at(bytes, 16),
            frame_count: frames,
            units,
            scale,
            frame_record_size,
            frame_period_us,
            stride_um,
            channels,
            name,
            crc32: stored,
        },
        payload: &bytes[HEADER_SIZE..HEADER_SIZE + payload_len as usize],
        records: &bytes[HEADER_SIZE + payload_len as usize..len - CRC_SIZE],
    };
    let (lo, hi) = units.valid_range();
    for frame in 0..frames as usize {
        for joint in 0..JOINTS {
            match view.value(frame, joint) {
                Some(v) if (lo..=hi).contains(&v) => {}
                Some(value) => {
                    return Err(BinaryError::ValueOutOfRange {
                        frame,
                        joint,
                        value,
                    });
                }
                None => {
                    return Err(BinaryError::PayloadMismatch {
                        frames,
                        joints,
                        actual: len,
                    });
                }
            }
        }
    }
    for frame in 0..if view.has_records() {
        frames as usize
    } else {
        0
    } {
        let Some((record, reserved)) = view
            .records
            .get(frame * FRAME_RECORD_SIZE..)
            .and_then(FrameRecord::from_bytes)
        else {
            return Err(BinaryError::PayloadMismatch {
                frames,
                joints,
                actual: len,
            });
        };
        if reserved != 0 {
            return Err(BinaryError::BadRecord {
                frame,
                field: "reserved byte",
            });
        }
        if let Some(field) = record.defect() {
            return Err(BinaryError::BadRecord { frame, field });
        }
    }
    Ok(view)
}

/// CRC-32 (IEEE) of `bytes`.
pub fn crc32(bytes: &[u8]) -> u32 {
    let mut h = crc32fast::Hasher::new();
    h.update(bytes);
    h.finalize()
}

/// What [`encode`] needs besides the values.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EncodeHeader<'a> {
    /// Gait id.
    pub gait_id: u16,
    /// Gait name (at most 31 bytes of UTF-8).
    pub name: &'a str,
    /// Units.
    pub units: Units,
    /// Frame period (µs).
    pub frame_period_us: u32,
    /// Stride (µm).
    pub stride_um: u32,
    /// Channel of each joint.
    pub channels: [u8; JOINTS],
}

/// Why a table cannot be encoded.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum EncodeError {
    /// The name is empty or does not fit the 32-byte field (31 bytes and a
    /// NUL).
    #[error("gait name '{0}' must be 1 to 31 bytes without NUL")]
    BadName(String),
    /// A value does not fit its 16-bit type or the accepted range.
    #[error(
        "value {value} of joint {joint} in frame {frame} is outside the range of {units} values"
    )]
    ValueRange {
        /// Frame.
        frame: usize,
        /// Joint 0..12.
        joint: usize,
        /// Value.
        value: i32,
        /// Units name.
        units: &'static str,
    },
    /// No frames.
    #[error("a table needs at least one frame")]
    Empty,
    /// Not one record per frame.
    #[error("{records} frame records for {frames} frames")]
    RecordCount {
        /// Records given.
        records: usize,
        /// Frames given.
        frames: usize,
    },
    /// A record is inconsistent.
    #[error("invalid {field} in the record of frame {frame}")]
    BadRecord {
        /// Frame.
        frame: usize,
        /// What is wrong.
        field: &'static str,
    },
}

/// Writes a binary table (see the layout above): version 2 with one record
/// per frame, or version 1 when `records` is `None`.
pub fn encode(
    h: &EncodeHeader<'_>,
    frames: &[[i32; JOINTS]],
    records: Option<&[FrameRecord]>,
) -> Result<Vec<u8>, EncodeError> {
    if frames.is_empty() {
        return Err(EncodeError::Empty);
    }
    if h.name.len() >= NAME_LEN || h.name.is_empty() || h.name.contains('\0') {
        return Err(EncodeError::BadName(h.name.to_string()));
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
            .find_map(|(k, r)| r.defect().map(|d| (k, d)))
        {
            return Err(EncodeError::BadRecord { frame, field });
        }
    }
    let (version, record_size) = match records {
        Some(_) => (VERSION, FRAME_RECORD_SIZE),
        None => (1, 0),
    };
    let len = HEADER_SIZE + frames.len() * (JOINTS * 2 + record_size) + CRC_SIZE;
    let mut b = Vec::with_capacity(len);
    b.extend_from_slice(&MAGIC);
    b.extend_from_slice(&version.to_le_bytes());
    b.extend_from_slice(&(HEADER_SIZE as u16).to_le_bytes());
    b.extend_from_slice(&(len as u32).to_le_bytes());
    b.extend_from_slice(&h.gait_id.to_le_bytes());
    b.extend_from_slice(&(JOINTS as u16).to_le_bytes());
    b.extend_from_slice(&(frames.len() as u32).to_le_bytes());
    b.push(h.units.code());
    b.push(h.units.value_type());
    b.extend_from_slice(&(record_size as u16).to_le_bytes());
    b.extend_from_slice(&h.units.scale().to_le_bytes());
    b.extend_from_slice(&h.frame_period_us.to_le_bytes());
    b.extend_from_slice(&h.stride_um.to_le_bytes());
    b.extend_from_slice(&h.channels);
    b.extend_from_slice(&[0; 4]);
    let mut name = [0u8; NAME_LEN];
    name[..h.name.len()].copy_from_slice(h.name.as_bytes());
    b.extend_from_slice(&name);
    b.extend_from_slice(&[0; 8]);
    debug_assert_eq!(b.len(), HEADER_SIZE);
    let (lo, hi) = h.units.valid_range();
    for (frame, values) in frames.iter().enumerate() {
        for (joint, &value) in values.iter().enumerate() {
            if !(lo..=hi).contains(&value) {
                return Err(EncodeError::ValueRange {
                    frame,
                    joint,
                    value,
                    units: h.units.name(),
                });
            }
            let bytes = match h.units {
                Units::PwmMicroseconds => (value as u16).to_le_bytes(),
                _ => (value as i16).to_le_bytes(),
            };
            b.extend_from_slice(&bytes);
        }
    }
    for r in records.unwrap_or_default() {
        b.extend_from_slice(&r.to_bytes());
    }
    debug_assert_eq!(b.len(), len - CRC_SIZE);
    let crc = crc32(&b);
    b.extend_from_slice(&crc.to_le_bytes());
    Ok(b)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn records(n: usize) -> Vec<FrameRecord> {
        (0..n)
            .map(|k| match k % 3 {
                0 => FrameRecord {
                    stance_mask: 0b1111,
                    phase: 5,
                    swing_leg: 0,
                    body_um: [k as i32 * 1000, -7, 0],
                },
                _ => FrameRecord {
                    stance_mask: 0b1110,
                    phase: 3,
                    swing_leg: 1,
                    body_um: [k as i32 * 1000, 0, 0],
                },
            })
            .collect()
    }

    fn sample(units: Units) -> Vec<u8> {
        sample_version(units, true)
    }

    fn sample_version(units: Units, with_records: bool) -> Vec<u8> {
        let frames: Vec<[i32; JOINTS]> = (0..3)
            .map(|f| {
                core::array::from_fn(|j| {
                    if units == Units::PwmMicroseconds {
                        1500 + f * 10 + j as i32
                    } else {
                        -300 + f * 7 + j as i32
                    }
                })
            })
            .collect();
        encode(
            &EncodeHeader {
                gait_id: 1,
                name: "forward",
                units,
                frame_period_us: 50_000,
                stride_um: 129_228,
                channels: core::array::from_fn(|j| j as u8),
            },
            &frames,
            with_records.then(|| records(3)).as_deref(),
        )
        .unwrap()
    }

    #[test]
    fn round_trips() {
        for units in [
            Units::PwmMicroseconds,
            Units::CentiDegrees,
            Units::TenThousandthRadians,
        ] {
            let bytes = sample(units);
            assert_eq!(bytes.len(), HEADER_SIZE + 3 * 24 + 3 * 16 + 4);
            let view = decode(&bytes).unwrap();
            assert_eq!(view.header.version, 2);
            assert_eq!(view.record(1), Some(records(3)[1]));
            assert_eq!(view.record(3), None);
            let old = sample_version(units, false);
            assert_eq!(old.len(), HEADER_SIZE + 3 * 24 + 4);
            let v1 = decode(&old).unwrap();
            assert_eq!(v1.header.version, 1);
            assert!(!v1.has_records());
            assert_eq!(v1.record(0), None);
            assert_eq!(v1.frame(2), view.frame(2));
            assert_eq!(view.header.name_str(), "forward");
            assert_eq!(view.header.frame_count, 3);
            assert_eq!(view.header.units, units);
            let first = view.frame(0).unwrap();
            assert_eq!(
                first[11],
                if units == Units::PwmMicroseconds {
                    1511
                } else {
                    -289
                }
            );
            assert_eq!(view.value(3, 0), None);
        }
    }

    #[test]
    fn names_what_is_wrong() {
        let good = sample(Units::CentiDegrees);
        assert_eq!(decode(&good[..50]), Err(BinaryError::TooShort { len: 50 }));
        let mut b = good.clone();
        b[0] = b'X';
        assert_eq!(decode(&b), Err(BinaryError::BadMagic));
        let mut b = good.clone();
        b[8] = 3;
        assert_eq!(
            decode(&b),
            Err(BinaryError::UnsupportedVersion { version: 3 })
        );
        assert!(matches!(
            decode(&good[..good.len() - 1]),
            Err(BinaryError::LengthMismatch { .. })
        ));
        let mut b = good.clone();
        b[HEADER_SIZE + 5] ^= 0x10;
        assert!(matches!(decode(&b), Err(BinaryError::BadChecksum { .. })));
        assert!(decode(&good).is_ok());
        assert!(
            BinaryError::BadChecksum {
                stored: 1,
                computed: 2
            }
            .to_string()
            .starts_with("corrupted: CRC-32 is 0x00000002")
        );
    }

    /// Re-seals `b` with a fresh CRC, so that only the field check can fail.
    fn reseal(b: &mut [u8]) {
        let n = b.len() - CRC_SIZE;
        let crc = crc32(&b[..n]);
        b[n..].copy_from_slice(&crc.to_le_bytes());
    }

    #[test]
    fn rejects_inconsistent_records() {
        let good = sample(Units::PwmMicroseconds);
        let rec = |frame: usize| HEADER_SIZE + 3 * 24 + frame * FRAME_RECORD_SIZE;
        // A push frame with a foot up; a carry frame naming no swing leg; a
        // phase code out of range; a reserved byte set; a version 2 header
        // claiming version 1.
        for (at, value, frame, field) in [
            (rec(0), 0b0111, 0, "stance mask or swing leg"),
            (rec(1) + 2, 0, 1, "swing leg"),
            (rec(1) + 1, 9, 1, "phase code"),
            (rec(2) + 3, 1, 2, "reserved byte"),
        ] {
            let mut b = good.clone();
            b[at] = value;
            reseal(&mut b);
            match decode(&b) {
                Err(BinaryError::BadRecord {
                    frame: f,
                    field: why,
                }) => {
                    assert_eq!(f, frame);
                    assert!(why.starts_with(field), "{why}");
                }
                other => panic!("expected a record error, got {other:?}"),
            }
        }
        let mut b = good.clone();
        b[8] = 1;
        reseal(&mut b);
        assert!(matches!(
            decode(&b),
            Err(BinaryError::PayloadMismatch { .. })
        ));
        let bad = FrameRecord {
            stance_mask: 0b1111,
            phase: 2,
            swing_leg: 3,
            body_um: [0; 3],
        };
        assert!(matches!(
            encode(
                &EncodeHeader {
                    gait_id: 1,
                    name: "x",
                    units: Units::PwmMicroseconds,
                    frame_period_us: 1,
                    stride_um: 0,
                    channels: core::array::from_fn(|j| j as u8),
                },
                &[[1500; JOINTS]],
                Some(&[bad]),
            ),
            Err(EncodeError::BadRecord { frame: 0, .. })
        ));
    }
}
