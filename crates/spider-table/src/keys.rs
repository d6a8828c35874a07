//! Compact keyframe tables ("keys"): per leg, the keyframes a player needs
//! and how it moves between them ([`crate::keyframe`]), packed into a few
//! hundred bytes (docs/table-format.md#compact-keyframe-tables).
//!
//! The **keys blob** is self-contained: it is the `uint8_t` array of a
//! `NAME.keys.h` header and the payload of a `NAME.keys.bin` table (binary
//! format version 4: the 96-byte header of versions 2 and 3, the blob,
//! then the CRC-32). Layout, little-endian:
//!
//! | offset | size | field |
//! |---:|---:|---|
//! | 0 | 2 | `u16` frame count *N* (≥ 1) |
//! | 2 | 1 | `u8` units code (1 PWM µs, 2 0.01°, 3 1e-4 rad) |
//! | 3 | 1 | `u8` Exp-Golomb order of the gaps (0–15) |
//! | 4 | 6 | `u8` × 6 orders of the deltas of joints 1–3, then of the bows of joints 1–3 (0–15) |
//! | 10 | 8 | `u16` × 4 offset of the track of Leg1 … Leg4 from the start of the blob |
//! | 18 | … | the four tracks, in leg order, each starting on a byte |
//!
//! A track is the leg's three values at frame 0 (`u16` for PWM, `i16` for
//! angles), then a bit stream (most significant bit of each byte first) of
//! spans, until the spans reach frame *N* − 1; the last byte is padded with
//! 0 bits, and the next track (or the blob) ends there. A span is: the gap
//! − 1 in frames (unsigned Exp-Golomb), the [`Shape`] code in 4 bits, the
//! change of each of the three values from the span's first keyframe to
//! its last (signed), the bow of each (signed). A signed value `v` is
//! stored as the unsigned `2v` (`v ≥ 0`) or `−2v − 1` (`v < 0`).
//! Exp-Golomb of order *k* writes `x` as `m = x + 2^k` in binary, preceded
//! by as many 0 bits as `m` has bits beyond `k + 1`; `m` has at most 32
//! bits (the 0s and `k` add up to at most 31), a longer code is refused.

use core::fmt;

use crate::format::{
    BinaryError, CRC_SIZE, EncodeError, EncodeHeader, HEADER_SIZE, Header, JOINTS, MAGIC,
    MAX_NAME_BYTES, ValueUnit, crc32,
};
use crate::keyframe::{Shape, interpolate};

/// The binary format version of a compact table.
pub const KEYS_VERSION: u16 = 4;
/// Bytes of the blob's own header (before the tracks).
pub const BLOB_HEADER_SIZE: usize = 18;
/// The longest gap between two keyframes (frames).
pub const MAX_GAP: usize = 255;
/// The largest Exp-Golomb order.
pub const MAX_ORDER: u8 = 15;

/// One span of a track: from one keyframe to the next.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct KeySpan {
    /// Frames from the span's first keyframe to its last (1–255).
    pub gap: u8,
    /// How it moves in time.
    pub shape: Shape,
    /// Change of each of the leg's three values over the span.
    pub delta: [i32; 3],
    /// Bow of each value ([`crate::keyframe::interpolate`]).
    pub bow: [i32; 3],
}

/// One leg's track, to encode.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct KeyTrack<'a> {
    /// The leg's three values at frame 0.
    pub first: [i32; 3],
    /// Its spans, in order; their gaps add up to the frame count − 1.
    pub spans: &'a [KeySpan],
}

/// Why a keys blob is malformed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct KeysError {
    /// The leg (1–4) whose track is malformed, `None` for the blob header.
    pub leg: Option<u8>,
    /// What is wrong.
    pub what: &'static str,
}

impl fmt::Display for KeysError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.leg {
            Some(leg) => write!(f, "invalid keyframes: the track of Leg{leg}: {}", self.what),
            None => write!(f, "invalid keyframes: {}", self.what),
        }
    }
}

impl core::error::Error for KeysError {}

fn zigzag(v: i32) -> u32 {
    ((v << 1) ^ (v >> 31)) as u32
}

fn unzigzag(z: u32) -> i32 {
    ((z >> 1) as i32) ^ -((z & 1) as i32)
}

/// Bits of the Exp-Golomb code of order `k` of `x`.
fn eg_bits(x: u32, k: u8) -> usize {
    let m = u64::from(x) + (1u64 << k);
    let len = 64 - m.leading_zeros() as usize;
    2 * len - 1 - usize::from(k)
}

/// The values a track stores, as unsigned codes, per field: gaps, then
/// deltas of joints 1–3, then bows of joints 1–3.
fn field_codes(span: &KeySpan) -> [u32; 7] {
    [
        u32::from(span.gap.saturating_sub(1)),
        zigzag(span.delta[0]),
        zigzag(span.delta[1]),
        zigzag(span.delta[2]),
        zigzag(span.bow[0]),
        zigzag(span.bow[1]),
        zigzag(span.bow[2]),
    ]
}

/// The Exp-Golomb orders that make the four tracks shortest: per field,
/// the order with the fewest bits over all spans (ties to the lower).
fn best_orders(tracks: &[KeyTrack<'_>; 4]) -> [u8; 7] {
    core::array::from_fn(|field| {
        let mut best = (usize::MAX, 0u8);
        for k in 0..=MAX_ORDER {
            let bits: usize = tracks
                .iter()
                .flat_map(|t| t.spans.iter())
                .map(|s| eg_bits(field_codes(s)[field], k))
                .sum();
            if bits < best.0 {
                best = (bits, k);
            }
        }
        best.1
    })
}

/// Bytes of a track with these orders.
fn track_len(track: &KeyTrack<'_>, orders: &[u8; 7]) -> usize {
    let bits: usize = track
        .spans
        .iter()
        .map(|s| {
            4 + field_codes(s)
                .iter()
                .zip(orders)
                .map(|(&x, &k)| eg_bits(x, k))
                .sum::<usize>()
        })
        .sum();
    6 + bits.div_ceil(8)
}

/// Bytes of the keys blob of these tracks.
pub fn blob_len(tracks: &[KeyTrack<'_>; 4]) -> usize {
    let orders = best_orders(tracks);
    BLOB_HEADER_SIZE + tracks.iter().map(|t| track_len(t, &orders)).sum::<usize>()
}

/// Bytes of the `.keys.bin` table of these tracks (header, blob, CRC).
pub fn encoded_keys_len(tracks: &[KeyTrack<'_>; 4]) -> usize {
    HEADER_SIZE + blob_len(tracks) + CRC_SIZE
}

struct BitWriter<'a> {
    out: &'a mut [u8],
    bit: usize,
}

impl BitWriter<'_> {
    fn put(&mut self, value: u64, bits: usize) {
        for i in (0..bits).rev() {
            if value >> i & 1 == 1 {
                self.out[self.bit / 8] |= 0x80 >> (self.bit % 8);
            }
            self.bit += 1;
        }
    }

    fn eg(&mut self, x: u32, k: u8) {
        let m = u64::from(x) + (1u64 << k);
        let len = 64 - m.leading_zeros() as usize;
        self.put(0, len - 1 - usize::from(k));
        self.put(m, len);
    }
}

fn check_value(units: ValueUnit, v: i32, frame: usize, joint: usize) -> Result<(), EncodeError> {
    let (lo, hi) = units.valid_range();
    if (lo..=hi).contains(&v) {
        Ok(())
    } else {
        Err(EncodeError::ValueRange {
            frame,
            joint,
            value: v,
            units,
        })
    }
}

/// Writes the keys blob of `tracks` into the start of `out` and returns its
/// length ([`blob_len`]). Every played value must lie in the units' range
/// and the spans of every track must end at frame `frame_count − 1`.
pub fn encode_blob_into(
    units: ValueUnit,
    frame_count: usize,
    tracks: &[KeyTrack<'_>; 4],
    out: &mut [u8],
) -> Result<usize, EncodeError> {
    if frame_count == 0 {
        return Err(EncodeError::Empty);
    }
    if frame_count > usize::from(u16::MAX) {
        return Err(EncodeError::TooLarge {
            frames: frame_count,
        });
    }
    for (leg, t) in tracks.iter().enumerate() {
        let mut frame = 0usize;
        let mut v = t.first;
        for (j, &x) in v.iter().enumerate() {
            check_value(units, x, 0, leg * 3 + j)?;
        }
        for s in t.spans {
            if s.gap == 0 || frame + usize::from(s.gap) >= frame_count {
                return Err(EncodeError::BadRecord {
                    frame,
                    field: "keyframe gap",
                });
            }
            for t in 1..=s.gap {
                for (j, &from) in v.iter().enumerate() {
                    let to = from.saturating_add(s.delta[j]);
                    let x = interpolate(s.shape, from, to, s.bow[j], t, s.gap);
                    check_value(units, x, frame + usize::from(t), leg * 3 + j)?;
                }
            }
            frame += usize::from(s.gap);
            v = core::array::from_fn(|j| v[j].saturating_add(s.delta[j]));
        }
        if frame != frame_count - 1 {
            return Err(EncodeError::BadRecord {
                frame,
                field: "keyframe track (does not end at the last frame)",
            });
        }
    }
    let orders = best_orders(tracks);
    let len = BLOB_HEADER_SIZE + tracks.iter().map(|t| track_len(t, &orders)).sum::<usize>();
    if out.len() < len {
        return Err(EncodeError::BufferTooSmall {
            needed: len,
            given: out.len(),
        });
    }
    let out = &mut out[..len];
    out.fill(0);
    out[0..2].copy_from_slice(&(frame_count as u16).to_le_bytes());
    out[2] = units.code();
    out[3..10].copy_from_slice(&orders);
    let mut at = BLOB_HEADER_SIZE;
    for (leg, t) in tracks.iter().enumerate() {
        out[10 + 2 * leg..12 + 2 * leg].copy_from_slice(&(at as u16).to_le_bytes());
        for (j, &v) in t.first.iter().enumerate() {
            // Range-checked above: it fits a u16 (PWM) or an i16 (angles).
            out[at + 2 * j..at + 2 * j + 2].copy_from_slice(&(v as u16).to_le_bytes());
        }
        let n = track_len(t, &orders);
        let mut w = BitWriter {
            out: &mut out[at + 6..at + n],
            bit: 0,
        };
        for s in t.spans {
            let codes = field_codes(s);
            w.eg(codes[0], orders[0]);
            w.put(u64::from(s.shape.code()), 4);
            for f in 1..7 {
                w.eg(codes[f], orders[f]);
            }
        }
        at += n;
    }
    if at > usize::from(u16::MAX) {
        return Err(EncodeError::TooLarge {
            frames: frame_count,
        });
    }
    Ok(len)
}

/// Writes a `.keys.bin` table (format version 4) into the start of `out`:
/// the header of `h` (no frame records), the blob, the CRC-32. Returns the
/// bytes written ([`encoded_keys_len`]).
pub fn encode_keys_into(
    h: &EncodeHeader<'_>,
    frame_count: usize,
    tracks: &[KeyTrack<'_>; 4],
    out: &mut [u8],
) -> Result<usize, EncodeError> {
    if h.name.len() > MAX_NAME_BYTES || h.name.is_empty() || h.name.contains('\0') {
        return Err(EncodeError::BadName { len: h.name.len() });
    }
    let needed = encoded_keys_len(tracks);
    if out.len() < needed {
        return Err(EncodeError::BufferTooSmall {
            needed,
            given: out.len(),
        });
    }
    let blob = encode_blob_into(
        h.units,
        frame_count,
        tracks,
        &mut out[HEADER_SIZE..needed - CRC_SIZE],
    )?;
    let len = HEADER_SIZE + blob + CRC_SIZE;
    let head = &mut out[..HEADER_SIZE];
    head.fill(0);
    head[0..8].copy_from_slice(&MAGIC);
    head[8..10].copy_from_slice(&KEYS_VERSION.to_le_bytes());
    head[10..12].copy_from_slice(&(HEADER_SIZE as u16).to_le_bytes());
    head[12..16].copy_from_slice(&(len as u32).to_le_bytes());
    head[16..18].copy_from_slice(&h.gait_id.to_le_bytes());
    head[18..20].copy_from_slice(&(JOINTS as u16).to_le_bytes());
    head[20..24].copy_from_slice(&(frame_count as u32).to_le_bytes());
    head[24] = h.units.code();
    head[25] = h.units.value_type();
    // Frame record size 0: a compact table has no records.
    head[28..32].copy_from_slice(&h.units.scale().to_le_bytes());
    head[32..36].copy_from_slice(&h.frame_period_us.to_le_bytes());
    head[36..40].copy_from_slice(&h.stride_um.to_le_bytes());
    head[40..52].copy_from_slice(&h.channels);
    head[52..56].copy_from_slice(&h.turn_urad.to_le_bytes());
    head[56..56 + h.name.len()].copy_from_slice(h.name.as_bytes());
    let crc = crc32(&out[..len - CRC_SIZE]);
    out[len - CRC_SIZE..len].copy_from_slice(&crc.to_le_bytes());
    Ok(len)
}

struct BitReader<'a> {
    bytes: &'a [u8],
    bit: usize,
}

impl BitReader<'_> {
    fn get(&mut self, bits: u32) -> Option<u32> {
        let mut v = 0u32;
        for _ in 0..bits {
            let byte = *self.bytes.get(self.bit / 8)?;
            v = v << 1 | u32::from(byte >> (7 - self.bit % 8) & 1);
            self.bit += 1;
        }
        Some(v)
    }

    fn eg(&mut self, k: u8) -> Option<u32> {
        let mut zeros = 0;
        while self.get(1)? == 0 {
            zeros += 1;
            // The 0s and k add up to at most 31, so m has at most 32 bits
            // (as in the C player).
            if zeros + u32::from(k) > 31 {
                return None;
            }
        }
        let rest = self.get(zeros + u32::from(k))?;
        let m = (1u64 << (zeros + u32::from(k))) | u64::from(rest);
        u32::try_from(m - (1u64 << k)).ok()
    }
}

/// A validated keys blob.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Blob<'a> {
    bytes: &'a [u8],
    frame_count: u16,
    units: ValueUnit,
    orders: [u8; 7],
    tracks: [usize; 4],
}

/// Where one leg is in its track while playing.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct TrackState {
    /// The leg (0–3).
    leg: usize,
    /// Bit position of the next span in the track's bit stream.
    bit: usize,
    /// Frame of the current span's first keyframe.
    from_frame: usize,
    /// The current span (gap 0: the track has reached the last frame).
    span: KeySpan,
    /// The values at `from_frame`.
    from: [i32; 3],
}

const HOLD: KeySpan = KeySpan {
    gap: 0,
    shape: Shape::Linear,
    delta: [0; 3],
    bow: [0; 3],
};

impl<'a> Blob<'a> {
    /// Validates a keys blob: its header, every track's spans (they end
    /// exactly at frame *N* − 1 and exactly at the next track), shape
    /// codes, and every played value in the units' range. Never panics.
    pub fn parse(bytes: &'a [u8]) -> Result<Blob<'a>, KeysError> {
        let head = |what| KeysError { leg: None, what };
        if bytes.len() < BLOB_HEADER_SIZE {
            return Err(head("shorter than its 18-byte header"));
        }
        let frame_count = u16::from_le_bytes([bytes[0], bytes[1]]);
        if frame_count == 0 {
            return Err(head("frame count 0"));
        }
        let units = ValueUnit::from_code(bytes[2]).ok_or(head("unknown units code"))?;
        let mut orders = [0u8; 7];
        orders.copy_from_slice(&bytes[3..10]);
        if orders.iter().any(|&k| k > MAX_ORDER) {
            return Err(head("Exp-Golomb order above 15"));
        }
        let tracks: [usize; 4] = core::array::from_fn(|i| {
            usize::from(u16::from_le_bytes([bytes[10 + 2 * i], bytes[11 + 2 * i]]))
        });
        if tracks[0] != BLOB_HEADER_SIZE
            || tracks.windows(2).any(|w| w[1] < w[0] + 6)
            || tracks[3] + 6 > bytes.len()
        {
            return Err(head("track offsets"));
        }
        let blob = Blob {
            bytes,
            frame_count,
            units,
            orders,
            tracks,
        };
        let (lo, hi) = units.valid_range();
        for leg in 0..4 {
            let bad = |what| KeysError {
                leg: Some(leg as u8 + 1),
                what,
            };
            let mut state = blob.start(leg).map_err(bad)?;
            for frame in 0..usize::from(frame_count) {
                let v = blob.step(&mut state, frame).map_err(bad)?;
                if v.iter().any(|x| !(lo..=hi).contains(x)) {
                    return Err(bad("a played value is out of range"));
                }
            }
            let bits = blob.track_bits(leg);
            if state.bit.div_ceil(8) != bits.len() {
                return Err(bad("track length (it does not end where the next begins)"));
            }
            let used = state.bit % 8;
            if used != 0 && bits[bits.len() - 1] & (0xff >> used) != 0 {
                return Err(bad("padding bits are not 0"));
            }
        }
        Ok(blob)
    }

    /// Frames of the cycle.
    pub fn frame_count(&self) -> usize {
        usize::from(self.frame_count)
    }

    /// Units of the values.
    pub fn units(&self) -> ValueUnit {
        self.units
    }

    /// The blob's bytes.
    pub fn bytes(&self) -> &'a [u8] {
        self.bytes
    }

    /// Keyframes over the four tracks (each track's first frame and the
    /// last frame of every span).
    pub fn keyframes(&self) -> usize {
        (0..4)
            .map(|leg| {
                let Ok(mut state) = self.start(leg) else {
                    return 0;
                };
                let mut count = 1;
                while state.span.gap != 0 {
                    count += 1;
                    state.from_frame += usize::from(state.span.gap);
                    state.span = HOLD;
                    if state.from_frame + 1 < self.frame_count()
                        && self.next_span(&mut state).is_err()
                    {
                        break;
                    }
                }
                count
            })
            .sum()
    }

    /// A player at frame 0.
    pub fn player(&self) -> KeysPlayer<'a> {
        KeysPlayer {
            blob: *self,
            frame: 0,
            // A parsed blob's tracks start.
            states: core::array::from_fn(|leg| {
                self.start(leg).unwrap_or(TrackState {
                    leg,
                    bit: 0,
                    from_frame: 0,
                    span: HOLD,
                    from: [0; 3],
                })
            }),
        }
    }

    /// The 12 values (L11 … L43) played at `frame`, `None` past the last
    /// frame. Plays the tracks from frame 0 (a firmware plays frames in
    /// order with [`KeysPlayer`] instead).
    pub fn frame(&self, frame: usize) -> Option<[i32; JOINTS]> {
        if frame >= self.frame_count() {
            return None;
        }
        let mut p = self.player();
        for _ in 0..frame {
            p.next_frame();
        }
        Some(p.next_frame().1)
    }

    fn track_bits(&self, leg: usize) -> &'a [u8] {
        let start = self.tracks[leg] + 6;
        let end = if leg < 3 {
            self.tracks[leg + 1]
        } else {
            self.bytes.len()
        };
        self.bytes.get(start..end).unwrap_or(&[])
    }

    fn start(&self, leg: usize) -> Result<TrackState, &'static str> {
        let at = self.tracks[leg];
        let raw = |j: usize| {
            let b = self.bytes.get(at + 2 * j..at + 2 * j + 2);
            b.map_or(0, |b| u16::from_le_bytes([b[0], b[1]]))
        };
        let mut state = TrackState {
            leg,
            bit: 0,
            from_frame: 0,
            span: HOLD,
            from: core::array::from_fn(|j| match self.units {
                ValueUnit::PwmMicroseconds => i32::from(raw(j)),
                _ => i32::from(raw(j) as i16),
            }),
        };
        if self.frame_count > 1 {
            self.next_span(&mut state)?;
        }
        Ok(state)
    }

    /// Reads the span that starts at `state.from_frame`.
    fn next_span(&self, state: &mut TrackState) -> Result<(), &'static str> {
        let mut r = BitReader {
            bytes: self.track_bits(state.leg),
            bit: state.bit,
        };
        let o = self.orders;
        let short = "a span runs past the end of the track";
        let gap = r.eg(o[0]).ok_or(short)?;
        let shape = r.get(4).ok_or(short)?;
        let mut f = [0u32; 6];
        for (i, x) in f.iter_mut().enumerate() {
            *x = r.eg(o[i + 1]).ok_or(short)?;
        }
        if gap >= MAX_GAP as u32 {
            return Err("a gap above 255 frames");
        }
        if state.from_frame + gap as usize + 1 >= self.frame_count() {
            return Err("spans run past the last frame");
        }
        state.bit = r.bit;
        state.span = KeySpan {
            gap: gap as u8 + 1,
            shape: Shape::from_code(shape as u8).ok_or("an unknown shape code")?,
            delta: [unzigzag(f[0]), unzigzag(f[1]), unzigzag(f[2])],
            bow: [unzigzag(f[3]), unzigzag(f[4]), unzigzag(f[5])],
        };
        Ok(())
    }

    /// The leg's values at `frame`, the frame after the last one `state`
    /// played (0 from a fresh state), moving on to the next span at a
    /// keyframe.
    fn step(&self, state: &mut TrackState, frame: usize) -> Result<[i32; 3], &'static str> {
        let s = state.span;
        if s.gap != 0 && frame == state.from_frame + usize::from(s.gap) {
            state.from = core::array::from_fn(|j| state.from[j].saturating_add(s.delta[j]));
            state.from_frame = frame;
            state.span = HOLD;
            if frame + 1 < self.frame_count() {
                self.next_span(state)?;
            }
        }
        let s = state.span;
        let t = frame.saturating_sub(state.from_frame).min(255) as u8;
        Ok(core::array::from_fn(|j| {
            let to = state.from[j].saturating_add(s.delta[j]);
            interpolate(s.shape, state.from[j], to, s.bow[j], t, s.gap)
        }))
    }
}

/// Plays a compact table frame by frame, in a loop, with no allocation:
/// what a firmware runs every frame period.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct KeysPlayer<'a> {
    blob: Blob<'a>,
    frame: usize,
    states: [TrackState; 4],
}

impl KeysPlayer<'_> {
    /// The next frame's index and its 12 values; after the last frame the
    /// table starts again at frame 0.
    pub fn next_frame(&mut self) -> (usize, [i32; JOINTS]) {
        if self.frame >= self.blob.frame_count() {
            *self = self.blob.player();
        }
        let frame = self.frame;
        let mut values = [0; JOINTS];
        for (leg, state) in self.states.iter_mut().enumerate() {
            // A parsed blob plays without error; a hold keeps the values.
            let v = self.blob.step(state, frame).unwrap_or(state.from);
            values[leg * 3..leg * 3 + 3].copy_from_slice(&v);
        }
        self.frame += 1;
        (frame, values)
    }
}

/// A validated compact table file (`.keys.bin`, format version 4).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KeysView<'a> {
    /// The header (frame record size 0).
    pub header: Header,
    /// The keys blob.
    pub blob: Blob<'a>,
}

impl KeysView<'_> {
    /// The 12 values played at `frame`.
    pub fn frame(&self, frame: usize) -> Option<[i32; JOINTS]> {
        self.blob.frame(frame)
    }
}

/// Validates `bytes` as a compact table (format version 4): the header
/// checks of [`crate::decode`] (magic, sizes, CRC-32, fields), then the
/// blob ([`Blob::parse`]), whose frame count and units must match the
/// header's. Never panics.
pub fn decode(bytes: &[u8]) -> Result<KeysView<'_>, BinaryError> {
    let header = crate::format::decode_header(bytes, KEYS_VERSION)?;
    let blob_bytes = &bytes[HEADER_SIZE..bytes.len() - CRC_SIZE];
    let blob = Blob::parse(blob_bytes).map_err(BinaryError::BadKeys)?;
    if blob.frame_count() != header.frame_count as usize || blob.units() != header.units {
        return Err(BinaryError::BadKeys(KeysError {
            leg: None,
            what: "its frame count or units differ from the header's",
        }));
    }
    Ok(KeysView { header, blob })
}
