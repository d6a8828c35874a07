//! The binary format: round trips, every field's error, every corruption
//! of a real table (`fixtures/forward-small.bin`, written by `spider-gait
//! export`; spider-kit's tests check that it still writes exactly these
//! bytes).

use proptest::prelude::*;
use spider_table::{
    BinaryError, CRC_SIZE, EncodeError, EncodeHeader, FRAME_RECORD_SIZE, FrameRecord, HEADER_SIZE,
    JOINTS, MAX_NAME_BYTES, Phase, TURN_RECORD_SIZE, ValueUnit, crc32, decode, encode_into,
    encoded_len, encoded_len_for, record_size,
};

/// A real table: the shipped forward gait with 3 frames per swing, one
/// push and one sway frame, in hundredths of a degree.
const SMALL: &[u8] = include_bytes!("fixtures/forward-small.bin");

fn records(n: usize) -> Vec<FrameRecord> {
    (0..n)
        .map(|k| match k % 3 {
            0 => FrameRecord {
                stance_mask: 0b1111,
                phase: 5,
                swing_leg: 0,
                body_um: [k as i32 * 1000, -7, 0],
                yaw_urad: 0,
            },
            _ => FrameRecord {
                stance_mask: 0b1110,
                phase: 3,
                swing_leg: 1,
                body_um: [k as i32 * 1000, 0, 0],
                yaw_urad: 0,
            },
        })
        .collect()
}

fn header(units: ValueUnit) -> EncodeHeader<'static> {
    EncodeHeader {
        gait_id: 1,
        name: "forward",
        units,
        frame_period_us: 50_000,
        stride_um: 129_228,
        turn_urad: 0,
        channels: core::array::from_fn(|j| j as u8),
    }
}

fn encode(
    h: &EncodeHeader<'_>,
    frames: &[[i32; JOINTS]],
    records: Option<&[FrameRecord]>,
) -> Result<Vec<u8>, EncodeError> {
    let mut out = vec![0; encoded_len(frames.len(), records.is_some())];
    let n = encode_into(h, frames, records, &mut out)?;
    assert_eq!(n, out.len());
    Ok(out)
}

fn sample_version(units: ValueUnit, with_records: bool) -> Vec<u8> {
    let frames: Vec<[i32; JOINTS]> = (0..3)
        .map(|f| {
            core::array::from_fn(|j| {
                if units == ValueUnit::PwmMicroseconds {
                    1500 + f * 10 + j as i32
                } else {
                    -300 + f * 7 + j as i32
                }
            })
        })
        .collect();
    encode(
        &header(units),
        &frames,
        with_records.then(|| records(3)).as_deref(),
    )
    .unwrap()
}

fn sample(units: ValueUnit) -> Vec<u8> {
    sample_version(units, true)
}

/// Re-seals `b` with a fresh CRC, so that only the field check can fail.
fn reseal(b: &mut [u8]) {
    let n = b.len() - CRC_SIZE;
    let crc = crc32(&b[..n]);
    b[n..].copy_from_slice(&crc.to_le_bytes());
}

#[test]
fn round_trips_in_every_unit_and_both_versions() {
    for units in [
        ValueUnit::PwmMicroseconds,
        ValueUnit::CentiDegrees,
        ValueUnit::TenThousandthRadians,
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
        assert_eq!(view.header.stride_um, 129_228);
        assert_eq!(view.header.frame_period_us, 50_000);
        let first = view.frame(0).unwrap();
        let want = if units == ValueUnit::PwmMicroseconds {
            1511
        } else {
            -289
        };
        assert_eq!(first[11], want);
        assert_eq!(view.value(3, 0), None);
        assert_eq!(view.value(0, JOINTS), None);
        match units {
            ValueUnit::PwmMicroseconds => {
                assert_eq!(view.pulses_us(2).unwrap()[0], 1520)
            }
            _ => assert_eq!(view.pulses_us(0), None),
        }
    }
}

#[test]
fn the_fixture_is_a_valid_version_2_table() {
    let view = decode(SMALL).unwrap();
    assert_eq!(view.header.version, 2);
    assert_eq!(view.header.name_str(), "forward");
    assert_eq!(view.header.gait_id, 1);
    assert_eq!(view.header.units, ValueUnit::CentiDegrees);
    let n = view.header.frame_count as usize;
    assert_eq!(SMALL.len(), encoded_len(n, true));
    assert!(view.record(n - 1).unwrap().all_feet_down());
}

#[test]
fn names_what_is_wrong() {
    let good = sample(ValueUnit::CentiDegrees);
    assert_eq!(decode(&good[..50]), Err(BinaryError::TooShort { len: 50 }));
    let mut b = good.clone();
    b[0] = b'X';
    assert_eq!(decode(&b), Err(BinaryError::BadMagic));
    let mut b = good.clone();
    b[8] = 5;
    assert_eq!(
        decode(&b),
        Err(BinaryError::UnsupportedVersion { version: 5 })
    );
    // Version 4 is a compact table, for spider_table::keys::decode.
    b[8] = 4;
    assert_eq!(decode(&b), Err(BinaryError::CompactTable));
    let mut b = good.clone();
    b[10] = 95;
    assert_eq!(decode(&b), Err(BinaryError::BadHeaderSize { size: 95 }));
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

/// A turning gait's table is version 3: its turn per cycle at offset 52
/// and 20-byte frame records that end with the body's yaw. The same
/// table without a turn is version 2, 16-byte records, no yaw. Version 2
/// with anything at offset 52 is rejected; a turn needs frame records; a
/// straight table cannot carry a yaw.
#[test]
fn a_turn_makes_version_3_and_only_version_3_carries_one() {
    let frames: Vec<[i32; JOINTS]> = (0..3).map(|f| [1500 + f; JOINTS]).collect();
    let turning = EncodeHeader {
        turn_urad: -646_975,
        ..header(ValueUnit::PwmMicroseconds)
    };
    let turned: Vec<FrameRecord> = records(3)
        .into_iter()
        .enumerate()
        .map(|(k, r)| FrameRecord {
            yaw_urad: -215_658 * (k as i32 + 1) - 1,
            ..r
        })
        .collect();
    assert_eq!(
        encoded_len(3, true) + 3 * 4,
        encoded_len_for(&turning, 3, true)
    );
    assert_eq!(TURN_RECORD_SIZE, FRAME_RECORD_SIZE + 4);
    assert_eq!(
        [0, 1, 2, 3, 4].map(record_size),
        [0, 0, FRAME_RECORD_SIZE, TURN_RECORD_SIZE, 0]
    );
    let mut v3 = vec![0; encoded_len_for(&turning, 3, true)];
    assert_eq!(
        encode_into(&turning, &frames, Some(&turned), &mut v3),
        Ok(v3.len())
    );
    let view = decode(&v3).unwrap();
    assert_eq!(view.header.version, 3);
    assert_eq!(view.header.turn_urad, -646_975);
    assert_eq!(usize::from(view.header.frame_record_size), TURN_RECORD_SIZE);
    assert_eq!(&v3[52..56], &(-646_975i32).to_le_bytes());
    for (k, r) in turned.iter().enumerate() {
        assert_eq!(view.record(k), Some(*r));
        let at = HEADER_SIZE + 3 * 24 + k * TURN_RECORD_SIZE;
        assert_eq!(&v3[at + 16..at + 20], &r.yaw_urad.to_le_bytes());
    }
    assert_eq!(view.record(3), None);
    let v2 = encode(
        &header(ValueUnit::PwmMicroseconds),
        &frames,
        Some(&records(3)),
    )
    .unwrap();
    let v2_view = decode(&v2).unwrap();
    assert_eq!(v2_view.header.version, 2);
    assert_eq!(v2_view.header.turn_urad, 0);
    assert_eq!(
        usize::from(v2_view.header.frame_record_size),
        FRAME_RECORD_SIZE
    );
    assert_eq!(v2_view.record(1), Some(records(3)[1]));
    // The version 3 table is the version 2 one with the turn, the longer
    // records and its own length and CRC.
    assert_eq!(v2[96..96 + 72], v3[96..96 + 72]);
    for k in 0..3 {
        let (a, b) = (96 + 72 + 16 * k, 96 + 72 + 20 * k);
        assert_eq!(v2[a..a + 16], v3[b..b + 16]);
    }
    // Read as version 2, the 20-byte records do not add up to the length.
    let mut b = v3.clone();
    b[8] = 2;
    reseal(&mut b);
    assert!(matches!(
        decode(&b),
        Err(BinaryError::PayloadMismatch { frames: 3, .. })
    ));
    // Version 2 with a turn: the loader names the reserved field.
    let mut b = v2.clone();
    b[52] = 1;
    reseal(&mut b);
    assert!(matches!(
        decode(&b),
        Err(BinaryError::BadField {
            offset: 52,
            field: "reserved field"
        })
    ));
    // A version 3 table claiming 16-byte records is refused.
    let mut b = v3.clone();
    b[26] = 16;
    reseal(&mut b);
    assert!(matches!(
        decode(&b),
        Err(BinaryError::BadField {
            offset: 26,
            field: "frame record size"
        })
    ));
    // Version 4 (a compact table) is not read as a table of every frame.
    let mut b = v3.clone();
    b[8] = 4;
    reseal(&mut b);
    assert!(matches!(decode(&b), Err(BinaryError::CompactTable)));
    let mut out = vec![0; encoded_len(3, false)];
    assert_eq!(
        encode_into(&turning, &frames, None, &mut out),
        Err(EncodeError::TurnWithoutRecords)
    );
    let mut out = vec![0; encoded_len(3, true)];
    assert_eq!(
        encode_into(
            &header(ValueUnit::PwmMicroseconds),
            &frames,
            Some(&turned),
            &mut out
        ),
        Err(EncodeError::BadRecord {
            frame: 0,
            field: "yaw (a table without a turn per cycle stores none)"
        })
    );
    // A buffer sized for a straight table is too small for a turning one.
    assert_eq!(
        encode_into(&turning, &frames, Some(&turned), &mut out),
        Err(EncodeError::BufferTooSmall {
            needed: encoded_len_for(&turning, 3, true),
            given: encoded_len(3, true)
        })
    );
}

#[test]
fn every_header_field_is_validated() {
    let good = sample(ValueUnit::PwmMicroseconds);
    // (offset, new byte, the field the loader names)
    for (at, value, field) in [
        (24, 9, "units"),
        (25, 2, "value type"),
        (26, 0, "frame record size"),
        (28, 1, "scale"),
        (41, 0, "channel map (duplicate channel)"),
        (53, 1, "reserved field"),
        (56, 0, "gait name"),
        (60, 0xff, "gait name"),
        (90, 1, "reserved field"),
    ] {
        let mut b = good.clone();
        b[at] = value;
        reseal(&mut b);
        match decode(&b) {
            Err(BinaryError::BadField { field: f, .. }) => assert_eq!(f, field, "offset {at}"),
            other => panic!("offset {at}: expected a field error, got {other:?}"),
        }
    }
    let mut b = good.clone();
    b[32..36].copy_from_slice(&0u32.to_le_bytes());
    reseal(&mut b);
    assert_eq!(
        decode(&b),
        Err(BinaryError::BadField {
            offset: 32,
            field: "frame period"
        })
    );
    // A name without any NUL.
    let mut b = good.clone();
    b[56..88].fill(b'a');
    reseal(&mut b);
    assert!(matches!(
        decode(&b),
        Err(BinaryError::BadField { offset: 56, .. })
    ));
    // A value out of range (and the range is inclusive).
    let mut b = good.clone();
    b[HEADER_SIZE..HEADER_SIZE + 2].copy_from_slice(&3001u16.to_le_bytes());
    reseal(&mut b);
    assert_eq!(
        decode(&b),
        Err(BinaryError::ValueOutOfRange {
            frame: 0,
            joint: 0,
            value: 3001
        })
    );
    b[HEADER_SIZE..HEADER_SIZE + 2].copy_from_slice(&3000u16.to_le_bytes());
    reseal(&mut b);
    assert!(decode(&b).is_ok());
    // Pulse widths are unsigned: 40000 is read as 40000, not as -25536.
    b[HEADER_SIZE..HEADER_SIZE + 2].copy_from_slice(&40000u16.to_le_bytes());
    reseal(&mut b);
    assert_eq!(
        decode(&b),
        Err(BinaryError::ValueOutOfRange {
            frame: 0,
            joint: 0,
            value: 40000
        })
    );
    // Angles are signed: 0xFFFF is -1 hundredth of a degree.
    let mut b = sample(ValueUnit::CentiDegrees);
    b[HEADER_SIZE..HEADER_SIZE + 2].copy_from_slice(&(-1i16).to_le_bytes());
    reseal(&mut b);
    assert_eq!(decode(&b).unwrap().value(0, 0), Some(-1));
}

#[test]
fn rejects_inconsistent_records() {
    let good = sample(ValueUnit::PwmMicroseconds);
    let rec = |frame: usize| HEADER_SIZE + 3 * 24 + frame * FRAME_RECORD_SIZE;
    // A push frame with a foot up; a carry frame naming no swing leg; a
    // phase code out of range; a reserved byte set.
    for (at, value, frame, field) in [
        (rec(0), 0b0111, 0, "stance mask or swing leg"),
        (rec(1) + 2, 0, 1, "swing leg"),
        (rec(1) + 1, 9, 1, "phase code"),
        (rec(1), 0b1111, 1, "stance mask (must be"),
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
    // A version 2 table claiming version 1: its records do not fit.
    let mut b = good.clone();
    b[8] = 1;
    reseal(&mut b);
    assert!(matches!(
        decode(&b),
        Err(BinaryError::PayloadMismatch { .. })
    ));
}

#[test]
fn the_encoder_refuses_what_the_loader_would() {
    let frames = [[1500; JOINTS]];
    let ok = FrameRecord {
        stance_mask: 0b1111,
        phase: 5,
        swing_leg: 0,
        body_um: [0; 3],
        yaw_urad: 0,
    };
    let bad = FrameRecord {
        stance_mask: 0b1111,
        phase: 2,
        swing_leg: 3,
        body_um: [0; 3],
        yaw_urad: 0,
    };
    let h = header(ValueUnit::PwmMicroseconds);
    assert!(matches!(
        encode(&h, &frames, Some(&[bad])),
        Err(EncodeError::BadRecord { frame: 0, .. })
    ));
    assert_eq!(
        encode(&h, &frames, Some(&[ok, ok])),
        Err(EncodeError::RecordCount {
            records: 2,
            frames: 1
        })
    );
    assert_eq!(encode(&h, &[], None), Err(EncodeError::Empty));
    let long = "x".repeat(MAX_NAME_BYTES + 1);
    for name in ["", "a\0b", long.as_str()] {
        let h = EncodeHeader { name, ..h };
        assert!(matches!(
            encode(&h, &frames, None),
            Err(EncodeError::BadName { .. })
        ));
    }
    let h31 = EncodeHeader {
        name: &long[..MAX_NAME_BYTES],
        ..h
    };
    assert!(decode(&encode(&h31, &frames, None).unwrap()).is_ok());
    assert!(matches!(
        encode(&h, &[[99; JOINTS]], None),
        Err(EncodeError::ValueRange { value: 99, .. })
    ));
    let mut small = [0u8; 10];
    assert_eq!(
        encode_into(&h, &frames, None, &mut small),
        Err(EncodeError::BufferTooSmall {
            needed: encoded_len(1, false),
            given: 10
        })
    );
}

#[test]
fn the_loader_rejects_every_single_byte_corruption_and_every_truncation() {
    let table = SMALL;
    assert!(decode(table).is_ok());
    assert!(
        table.len() < 1200,
        "keep the exhaustive test small: {} bytes",
        table.len()
    );
    let mut damaged = table.to_vec();
    for at in 0..table.len() {
        for delta in 1..=255u8 {
            damaged[at] = table[at].wrapping_add(delta);
            assert!(decode(&damaged).is_err(), "byte {at} + {delta} accepted");
        }
        damaged[at] = table[at];
    }
    for len in 0..table.len() {
        assert!(
            decode(&table[..len]).is_err(),
            "truncated to {len} accepted"
        );
    }
    let mut longer = table.to_vec();
    longer.push(0);
    assert!(matches!(
        decode(&longer),
        Err(BinaryError::LengthMismatch { .. })
    ));
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(3000))]

    #[test]
    fn the_loader_never_panics_on_arbitrary_bytes(bytes in prop::collection::vec(any::<u8>(), 0..400)) {
        // Whatever the bytes, an answer (Ok or Err) and no panic.
        let accepted = decode(&bytes).is_ok();
        prop_assert!(!accepted || bytes.starts_with(b"SPKGAIT\0"));
    }

    #[test]
    fn a_single_changed_byte_is_always_refused(
        edits in prop::collection::vec((any::<prop::sample::Index>(), any::<u8>()), 1..8),
        cut in any::<prop::sample::Index>(),
        truncate in any::<bool>(),
    ) {
        let mut bytes = SMALL.to_vec();
        for (at, v) in &edits {
            let i = at.index(bytes.len());
            bytes[i] = *v;
        }
        if truncate {
            bytes.truncate(cut.index(bytes.len()));
        }
        let changed = bytes != SMALL;
        let result = decode(&bytes);
        if changed && (edits.len() == 1 || truncate) {
            prop_assert!(result.is_err());
        }
        if !changed {
            prop_assert!(result.is_ok());
        }
    }

    #[test]
    fn the_loader_never_panics_on_valid_headers_with_bad_bodies(
        frames in 1u32..5, units in 0u8..5, body in prop::collection::vec(any::<u8>(), 0..200),
    ) {
        // A header that passes the cheap checks, then arbitrary bytes, with
        // a correct CRC so the field validation runs.
        let mut b = SMALL[..96].to_vec();
        b[20..24].copy_from_slice(&frames.to_le_bytes());
        b[24] = units;
        b.extend_from_slice(&body);
        let len = (b.len() + 4) as u32;
        b[12..16].copy_from_slice(&len.to_le_bytes());
        let crc = crc32(&b);
        b.extend_from_slice(&crc.to_le_bytes());
        if let Ok(view) = decode(&b) {
            // Accepted only when the body is exactly frames × (24 + 16).
            prop_assert_eq!(body.len(), frames as usize * 40);
            prop_assert_eq!(view.header.frame_count, frames);
        }
    }
}

/// The code tables of docs/table-format.md, exactly: a loader written in C
/// from that page relies on every one of these numbers and names.
#[test]
fn the_documented_codes_and_names() {
    let units = [
        (ValueUnit::PwmMicroseconds, 1, "pwm_us"),
        (ValueUnit::CentiDegrees, 2, "centideg"),
        (ValueUnit::TenThousandthRadians, 3, "rad_1e-4"),
    ];
    for (unit, code, name) in units {
        assert_eq!((unit.code(), unit.name()), (code, name));
        assert_eq!(ValueUnit::from_code(code), Some(unit));
    }
    let phases = [
        (Phase::Sway, 1, "sway", false),
        (Phase::Lift, 2, "lift", true),
        (Phase::Carry, 3, "carry", true),
        (Phase::Place, 4, "place", true),
        (Phase::Push, 5, "push", false),
    ];
    for (phase, code, name, swing) in phases {
        assert_eq!(
            (phase.code(), phase.name(), phase.is_swing()),
            (code, name, swing)
        );
    }
    for code in 0..=255u8 {
        let expected = phases.iter().find(|p| p.1 == code).map(|p| p.0);
        assert_eq!(Phase::from_code(code), expected, "phase code {code}");
    }
    // Every record of a decoded table has a phase, and the fixture has
    // all five.
    let view = decode(SMALL).unwrap();
    let seen: Vec<Phase> = (0..view.header.frame_count as usize)
        .map(|f| view.record(f).unwrap().phase().expect("decoded phase"))
        .collect();
    for phase in Phase::ALL {
        assert!(seen.contains(&phase), "{phase:?} missing from the fixture");
    }
}

/// Body offsets use all four bytes of each little-endian i32, signs
/// included: a reader that mixed up the byte positions would only show it
/// on large or negative values.
#[test]
fn frame_records_round_trip_full_width_values() {
    let frames = [[0i32; JOINTS]; 2];
    let records = [
        FrameRecord {
            stance_mask: 0b1111,
            phase: Phase::Push.code(),
            swing_leg: 0,
            body_um: [-123_456_789, 987_654_321, -1],
            yaw_urad: 0,
        },
        FrameRecord {
            stance_mask: 0b1011,
            phase: Phase::Carry.code(),
            swing_leg: 3,
            body_um: [i32::MIN, i32::MAX, 0x0102_0304],
            yaw_urad: 0,
        },
    ];
    let b = encode(
        &header(ValueUnit::CentiDegrees),
        &frames,
        Some(&records[..]),
    )
    .unwrap();
    let view = decode(&b).unwrap();
    for (f, r) in records.iter().enumerate() {
        assert_eq!(view.record(f), Some(*r), "frame {f}");
        assert_eq!(
            &b[HEADER_SIZE + 2 * 24 + f * 16..][..16],
            &r.to_bytes()[..FRAME_RECORD_SIZE]
        );
    }
    assert_eq!(view.record(2), None);
    // A turning table's yaw uses all four bytes too.
    let turning = EncodeHeader {
        turn_urad: i32::MIN,
        ..header(ValueUnit::CentiDegrees)
    };
    let turned = [
        FrameRecord {
            yaw_urad: i32::MAX,
            ..records[0]
        },
        FrameRecord {
            yaw_urad: i32::MIN,
            ..records[1]
        },
    ];
    let mut b = vec![0; encoded_len_for(&turning, 2, true)];
    encode_into(&turning, &frames, Some(&turned), &mut b).unwrap();
    let view = decode(&b).unwrap();
    for (f, r) in turned.iter().enumerate() {
        assert_eq!(view.record(f), Some(*r), "frame {f}");
        assert_eq!(&b[HEADER_SIZE + 2 * 24 + f * 20..][..20], &r.to_bytes());
    }
}

/// The error names the right failure at each boundary, not just any.
#[test]
fn boundary_lengths_and_counts_get_their_own_error() {
    let good = sample(ValueUnit::CentiDegrees);
    for len in 0..HEADER_SIZE + CRC_SIZE {
        assert_eq!(
            decode(&good[..len]),
            Err(BinaryError::TooShort { len }),
            "length {len}"
        );
    }
    // A header and CRC with no frames at all: long enough to read, but
    // the frame count (0) is refused.
    let mut b = good[..HEADER_SIZE + CRC_SIZE].to_vec();
    b[12..16].copy_from_slice(&((HEADER_SIZE + CRC_SIZE) as u32).to_le_bytes());
    b[20..24].copy_from_slice(&0u32.to_le_bytes());
    reseal(&mut b);
    assert_eq!(
        decode(&b),
        Err(BinaryError::PayloadMismatch {
            frames: 0,
            joints: JOINTS as u16,
            actual: HEADER_SIZE + CRC_SIZE
        })
    );
    // A frame count that does not match the length, alone.
    for frames in [2u32, 4, 1000] {
        let mut b = good.clone();
        b[20..24].copy_from_slice(&frames.to_le_bytes());
        reseal(&mut b);
        assert_eq!(
            decode(&b),
            Err(BinaryError::PayloadMismatch {
                frames,
                joints: JOINTS as u16,
                actual: good.len()
            }),
            "{frames} frames"
        );
    }
    // A duplicate channel is reported at the offset of the second one.
    for i in 1..JOINTS {
        let mut b = good.clone();
        b[40 + i] = b[40];
        reseal(&mut b);
        assert_eq!(
            decode(&b),
            Err(BinaryError::BadField {
                offset: 40 + i,
                field: "channel map (duplicate channel)"
            }),
            "channel {i}"
        );
    }
}

#[test]
fn encode_errors_say_what_is_wrong() {
    let cases = [
        (
            EncodeError::BadName { len: 40 },
            format!(
                "the table name (40 bytes) must be 1 to {MAX_NAME_BYTES} bytes of UTF-8 without NUL"
            ),
        ),
        (
            EncodeError::ValueRange {
                frame: 3,
                joint: 7,
                value: 4000,
                units: ValueUnit::PwmMicroseconds,
            },
            "value 4000 of joint 7 in frame 3 is outside the range of pwm_us values".into(),
        ),
        (
            EncodeError::Empty,
            "a table needs at least one frame".into(),
        ),
        (
            EncodeError::RecordCount {
                records: 2,
                frames: 3,
            },
            "2 frame records for 3 frames".into(),
        ),
        (
            EncodeError::BadRecord {
                frame: 1,
                field: "swing leg",
            },
            "invalid swing leg in the record of frame 1".into(),
        ),
        (
            EncodeError::BufferTooSmall {
                needed: 200,
                given: 10,
            },
            "the output buffer holds 10 bytes, the table needs 200".into(),
        ),
    ];
    for (error, message) in cases {
        assert_eq!(error.to_string(), message);
    }
}
