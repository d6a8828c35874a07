//! Compact keyframe tables: what the encoder writes the player plays back
//! exactly, the interpolation rule's properties, and no input makes the
//! parser or the player panic.

#![allow(clippy::needless_range_loop)] // frames and legs index parallel arrays

use proptest::prelude::*;
use spider_table::keyframe::{Shape, WEIGHT_ONE, interpolate, weight};
use spider_table::keys::{self, Blob, KeySpan, KeyTrack, blob_len, encode_blob_into};
use spider_table::{EncodeError, EncodeHeader, ValueUnit};

/// The values a track plays, computed directly from its spans.
fn direct(first: [i32; 3], spans: &[KeySpan]) -> Vec<[i32; 3]> {
    let mut out = vec![first];
    let mut v = first;
    for s in spans {
        for t in 1..=s.gap {
            out.push(std::array::from_fn(|j| {
                interpolate(s.shape, v[j], v[j] + s.delta[j], s.bow[j], t, s.gap)
            }));
        }
        v = std::array::from_fn(|j| v[j] + s.delta[j]);
    }
    out
}

fn shape() -> impl Strategy<Value = Shape> {
    (0u8..9).prop_map(|c| Shape::from_code(c).unwrap())
}

fn span() -> impl Strategy<Value = KeySpan> {
    (
        1u8..=255,
        shape(),
        prop::array::uniform3(-80i32..=80),
        prop::array::uniform3(-40i32..=40),
    )
        .prop_map(|(gap, shape, delta, bow)| KeySpan {
            gap,
            shape,
            delta,
            bow,
        })
}

/// Four tracks of random spans over the same number of frames, values
/// kept inside the PWM range.
fn tracks() -> impl Strategy<Value = (usize, [[i32; 3]; 4], [Vec<KeySpan>; 4])> {
    (
        prop::array::uniform4(prop::collection::vec(span(), 0..12)),
        prop::array::uniform4(prop::array::uniform3(1200i32..=1800)),
    )
        .prop_map(|(mut spans, first)| {
            // Cut every track to the shortest one's frame count.
            let len = |s: &Vec<KeySpan>| s.iter().map(|x| usize::from(x.gap)).sum::<usize>();
            let n = spans.iter().map(len).min().unwrap();
            for s in &mut spans {
                let mut left = n;
                let mut cut = Vec::new();
                for x in s.iter() {
                    if left == 0 {
                        break;
                    }
                    let gap = usize::from(x.gap).min(left);
                    cut.push(KeySpan {
                        gap: gap as u8,
                        ..*x
                    });
                    left -= gap;
                }
                *s = cut;
            }
            (n + 1, first, spans)
        })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(400))]

    /// Encode, parse, play: every frame of every track is what the spans
    /// say, and a second cycle repeats the first.
    #[test]
    fn encoded_tracks_play_back_exactly((n, first, spans) in tracks()) {
        let tracks: [KeyTrack<'_>; 4] = std::array::from_fn(|i| KeyTrack { first: first[i], spans: &spans[i] });
        let mut out = vec![0u8; blob_len(&tracks)];
        let len = encode_blob_into(ValueUnit::PwmMicroseconds, n, &tracks, &mut out).unwrap();
        prop_assert_eq!(len, out.len());
        let blob = Blob::parse(&out).unwrap();
        prop_assert_eq!(blob.frame_count(), n);
        prop_assert_eq!(blob.keyframes(), spans.iter().map(|s| s.len() + 1).sum::<usize>());
        let expected: [Vec<[i32; 3]>; 4] = std::array::from_fn(|i| direct(first[i], &spans[i]));
        let mut player = blob.player();
        for cycle in 0..2 {
            for f in 0..n {
                let (index, v) = player.next_frame();
                prop_assert_eq!(index, f, "cycle {}", cycle);
                for leg in 0..4 {
                    prop_assert_eq!(&v[leg * 3..leg * 3 + 3], &expected[leg][f][..]);
                }
            }
        }
        prop_assert_eq!(blob.frame(n - 1).unwrap(), {
            let mut v = [0; 12];
            for leg in 0..4 { v[leg * 3..leg * 3 + 3].copy_from_slice(&expected[leg][n - 1]); }
            v
        });
    }

    /// Per field (gaps, the three deltas, the three bows) the blob's
    /// header holds the Exp-Golomb order that makes the spans shortest,
    /// the lower on a tie, and the blob is exactly as long as its spans'
    /// codes at those orders (bits counted here the slow way).
    #[test]
    fn the_blob_uses_the_shortest_orders_and_no_byte_more((n, first, spans) in tracks()) {
        let tracks: [KeyTrack<'_>; 4] = std::array::from_fn(|i| KeyTrack { first: first[i], spans: &spans[i] });
        let fields = |s: &KeySpan| -> [u32; 7] {
            let zz = |v: i32| if v >= 0 { 2 * v as u32 } else { (-2 * v - 1) as u32 };
            [u32::from(s.gap) - 1, zz(s.delta[0]), zz(s.delta[1]), zz(s.delta[2]), zz(s.bow[0]), zz(s.bow[1]), zz(s.bow[2])]
        };
        let bits = |x: u32, k: u8| -> usize {
            // m = x + 2^k in binary (b + 1 bits), after b − k zeros.
            let m = u64::from(x) + (1u64 << k);
            let mut b = 0;
            while m >> (b + 1) != 0 { b += 1; }
            2 * b + 1 - usize::from(k)
        };
        let orders: [u8; 7] = std::array::from_fn(|f| {
            let total = |k: u8| -> usize { spans.iter().flatten().map(|s| bits(fields(s)[f], k)).sum() };
            let least = (0..=15).map(total).min().unwrap();
            (0..=15).find(|&k| total(k) == least).unwrap()
        });
        let expected_len = 18 + spans.iter().map(|track| {
            let b: usize = track.iter().map(|s| 4 + (0..7).map(|f| bits(fields(s)[f], orders[f])).sum::<usize>()).sum();
            6 + b.div_ceil(8)
        }).sum::<usize>();
        prop_assert_eq!(blob_len(&tracks), expected_len);
        let mut out = vec![0u8; expected_len + 7];
        let len = encode_blob_into(ValueUnit::PwmMicroseconds, n, &tracks, &mut out).unwrap();
        prop_assert_eq!(len, expected_len);
        prop_assert_eq!(&out[3..10], &orders[..]);
    }

    /// Whatever the bytes, parsing never panics, and a blob that parses
    /// plays without panicking.
    #[test]
    fn any_bytes_parse_or_fail_without_panic(bytes in prop::collection::vec(any::<u8>(), 0..200)) {
        if let Ok(blob) = Blob::parse(&bytes) {
            let mut p = blob.player();
            for _ in 0..blob.frame_count().min(300) + 1 {
                let _ = p.next_frame();
            }
        }
        let _ = keys::decode(&bytes);
    }

    /// A real blob with one bit flipped parses or fails without panic; if
    /// it parses, it still plays every frame within the units' range.
    #[test]
    fn a_flipped_bit_never_panics((n, first, spans) in tracks(), bit in 0usize..4096) {
        let tracks: [KeyTrack<'_>; 4] = std::array::from_fn(|i| KeyTrack { first: first[i], spans: &spans[i] });
        let mut out = vec![0u8; blob_len(&tracks)];
        encode_blob_into(ValueUnit::PwmMicroseconds, n, &tracks, &mut out).unwrap();
        let at = bit % (out.len() * 8);
        out[at / 8] ^= 0x80 >> (at % 8);
        if let Ok(blob) = Blob::parse(&out) {
            let mut p = blob.player();
            for _ in 0..blob.frame_count() {
                let (_, v) = p.next_frame();
                prop_assert!(v.iter().all(|x| (100..=3000).contains(x)));
            }
        }
    }

    /// The weight runs from 0 to 1 without going back, for every shape.
    #[test]
    fn weights_rise_from_zero_to_one(code in 0u8..9, span in 1u8..=255) {
        let shape = Shape::from_code(code).unwrap();
        prop_assert_eq!(weight(shape, 0, span), 0);
        prop_assert_eq!(weight(shape, span, span), WEIGHT_ONE);
        for t in 1..=span {
            prop_assert!(weight(shape, t, span) >= weight(shape, t - 1, span));
        }
    }
}

/// The shapes are the planner's eases: smoothstep and the trapezoids at
/// their breakpoints, to the weight's 1/65536 rounding.
#[test]
fn shapes_match_their_formulas() {
    let smooth = |u: f64| u * u * (3.0 - 2.0 * u);
    let trapezoid = |r: f64, u: f64| {
        let peak = 1.0 / (1.0 - r);
        if u < r {
            peak * u * u / (2.0 * r)
        } else if u <= 1.0 - r {
            peak * (u - 0.5 * r)
        } else {
            1.0 - peak * (1.0 - u) * (1.0 - u) / (2.0 * r)
        }
    };
    for span in [1u8, 2, 7, 10, 33, 255] {
        for t in 0..=span {
            let u = f64::from(t) / f64::from(span);
            let w = |s| f64::from(weight(s, t, span)) / f64::from(WEIGHT_ONE);
            let near = |a: f64, b: f64| (a - b).abs() <= 0.5 / 65536.0 + 1e-12;
            assert!(near(w(Shape::Linear), u));
            assert!(near(w(Shape::Accelerate), u * u));
            assert!(near(w(Shape::Decelerate), 1.0 - (1.0 - u) * (1.0 - u)));
            assert!(near(w(Shape::Smooth), smooth(u)), "{t}/{span}");
            for m in 1..=5u8 {
                assert!(
                    near(w(Shape::Trapezoid(m)), trapezoid(f64::from(m) / 10.0, u)),
                    "trapezoid {m}: {t}/{span}"
                );
            }
        }
    }
    assert_eq!(Shape::from_code(9), None);
    for code in 0..9 {
        assert_eq!(Shape::from_code(code).unwrap().code(), code);
    }
}

/// The bow bends the middle of a span: `bow` at w = ½, none at the ends.
#[test]
fn the_bow_is_the_offset_at_the_middle() {
    assert_eq!(interpolate(Shape::Linear, 1000, 1200, 30, 5, 10), 1130);
    assert_eq!(interpolate(Shape::Linear, 1000, 1200, -30, 5, 10), 1070);
    assert_eq!(interpolate(Shape::Linear, 1000, 1200, 30, 0, 10), 1000);
    assert_eq!(interpolate(Shape::Linear, 1000, 1200, 30, 10, 10), 1200);
    // A bow of 40 at a quarter of the way: 4·¼·¾ = ¾ of it.
    assert_eq!(interpolate(Shape::Linear, 0, 0, 40, 1, 4), 30);
}

/// The encoder refuses what the format cannot hold or the player would
/// send out of range.
#[test]
fn the_encoder_refuses_bad_tracks() {
    let span = KeySpan {
        gap: 3,
        shape: Shape::Linear,
        delta: [10, 0, 0],
        bow: [0; 3],
    };
    let ok = [span];
    let tracks: [KeyTrack<'_>; 4] = std::array::from_fn(|_| KeyTrack {
        first: [1500; 3],
        spans: &ok,
    });
    let mut out = vec![0u8; 256];
    assert!(encode_blob_into(ValueUnit::PwmMicroseconds, 4, &tracks, &mut out).is_ok());
    // The spans end before the last frame.
    assert!(encode_blob_into(ValueUnit::PwmMicroseconds, 5, &tracks, &mut out).is_err());
    // A bow that sends a pulse above 3000 µs.
    let wild = [KeySpan {
        bow: [4000, 0, 0],
        ..span
    }];
    let bad: [KeyTrack<'_>; 4] = std::array::from_fn(|_| KeyTrack {
        first: [1500; 3],
        spans: &wild,
    });
    assert!(encode_blob_into(ValueUnit::PwmMicroseconds, 4, &bad, &mut out).is_err());
    // Too small a buffer.
    assert!(encode_blob_into(ValueUnit::PwmMicroseconds, 4, &tracks, &mut out[..10]).is_err());
    // A bad name in the binary table.
    let h = EncodeHeader {
        gait_id: 1,
        name: "",
        units: ValueUnit::PwmMicroseconds,
        frame_period_us: 20_000,
        stride_um: 0,
        turn_urad: 0,
        channels: std::array::from_fn(|j| j as u8),
    };
    assert!(keys::encode_keys_into(&h, 4, &tracks, &mut [0u8; 512]).is_err());
    let named = EncodeHeader {
        name: "forward",
        ..h
    };
    let mut file = vec![0u8; keys::encoded_keys_len(&tracks)];
    keys::encode_keys_into(&named, 4, &tracks, &mut file).unwrap();
    let view = keys::decode(&file).unwrap();
    assert_eq!(view.header.name_str(), "forward");
    assert_eq!(view.frame(3).unwrap()[0], 1510);
    assert_eq!(view.frame(4), None);
}

/// Each refusal of the encoder names what it refuses: the frame and the
/// joint (0–11, leg-major) of a value out of range, the frame a bad span
/// starts at, the frame count that does not fit.
#[test]
fn the_encoder_names_the_frame_and_joint_it_refuses() {
    const PWM: ValueUnit = ValueUnit::PwmMicroseconds;
    fn hold(gap: u8) -> KeySpan {
        KeySpan {
            gap,
            shape: Shape::Linear,
            delta: [0; 3],
            bow: [0; 3],
        }
    }
    /// Encodes 8 frames: Leg3 plays `first` and `spans`, the others hold.
    fn leg3(first: [i32; 3], spans: &[KeySpan]) -> Result<usize, EncodeError> {
        let holds = [hold(3), hold(4)];
        let fine = KeyTrack {
            first: [1500; 3],
            spans: &holds,
        };
        let t = KeyTrack { first, spans };
        encode_blob_into(PWM, 8, &[fine, fine, t, fine], &mut [0u8; 256])
    }
    assert!(leg3([1500; 3], &[hold(3), hold(4)]).is_ok());
    // Leg3's second joint starts out of range: frame 0, joint 2·3 + 1.
    assert_eq!(
        leg3([1500, 3001, 1500], &[hold(3), hold(4)]),
        Err(EncodeError::ValueRange {
            frame: 0,
            joint: 7,
            value: 3001,
            units: PWM
        })
    );
    // It leaves the range on the fourth step of its second span: frame 3 + 4.
    let rise = KeySpan {
        delta: [0, 1600, 0],
        ..hold(4)
    };
    assert_eq!(
        leg3([1500; 3], &[hold(3), rise]),
        Err(EncodeError::ValueRange {
            frame: 7,
            joint: 7,
            value: 3100,
            units: PWM
        })
    );
    // A span of no frames, and one past the last frame, named at the frame
    // they start on.
    for (spans, frame) in [
        (&[hold(3), hold(0), hold(4)][..], 3),
        (&[hold(3), hold(5)][..], 3),
        (&[hold(8)][..], 0),
    ] {
        assert_eq!(
            leg3([1500; 3], spans),
            Err(EncodeError::BadRecord {
                frame,
                field: "keyframe gap"
            }),
            "{spans:?}"
        );
    }
    // 65 535 frames fit the blob's u16 frame count; 65 536 do not.
    let mut big = vec![0u8; 4096];
    let mut most = vec![hold(255); 256];
    most.push(hold(254));
    let most = KeyTrack {
        first: [1500; 3],
        spans: &most,
    };
    assert!(encode_blob_into(PWM, 65_535, &[most; 4], &mut big).is_ok());
    let too_many = vec![hold(255); 257];
    let too_many = KeyTrack {
        first: [1500; 3],
        spans: &too_many,
    };
    assert_eq!(
        encode_blob_into(PWM, 65_536, &[too_many; 4], &mut big),
        Err(EncodeError::TooLarge { frames: 65_536 })
    );
}

/// A one-frame keys table (the smallest there is) and a longer one.
fn keys_file(frames: usize) -> Vec<u8> {
    let spans = [KeySpan {
        gap: (frames - 1) as u8,
        shape: Shape::Smooth,
        delta: [40, -20, 0],
        bow: [3, 0, -2],
    }];
    let tracks: [KeyTrack<'_>; 4] = std::array::from_fn(|_| KeyTrack {
        first: [1500, 1400, 1600],
        spans: if frames > 1 { &spans } else { &[] },
    });
    let h = EncodeHeader {
        gait_id: 1,
        name: "forward",
        units: ValueUnit::PwmMicroseconds,
        frame_period_us: 20_000,
        stride_um: 100_000,
        turn_urad: 0,
        channels: std::array::from_fn(|j| j as u8),
    };
    let mut file = vec![0u8; keys::encoded_keys_len(&tracks)];
    let len = keys::encode_keys_into(&h, frames, &tracks, &mut file).unwrap();
    assert_eq!(len, file.len());
    file
}

fn reseal(b: &mut [u8]) {
    let n = b.len() - 4;
    let crc = spider_table::crc32(&b[..n]);
    b[n..].copy_from_slice(&crc.to_le_bytes());
}

/// The header of a version 4 table is checked field by field, and the
/// blob against it.
#[test]
fn the_keys_loader_names_what_is_wrong() {
    use spider_table::BinaryError;
    let one = keys_file(1);
    assert_eq!(one.len(), 96 + 18 + 4 * 6 + 4);
    let view = keys::decode(&one).unwrap();
    assert_eq!(view.header.version, 4);
    assert_eq!(view.header.frame_record_size, 0);
    assert_eq!(view.frame(0).unwrap()[..3], [1500, 1400, 1600]);
    let good = keys_file(20);
    let view = keys::decode(&good).unwrap();
    assert_eq!(view.header.frame_count, 20);
    assert_eq!(view.header.stride_um, 100_000);
    assert_eq!(view.blob.keyframes(), 8);
    assert_eq!(view.frame(19).unwrap()[..3], [1540, 1380, 1600]);
    // Too short for a header, a blob header and a CRC: 117 bytes; 118
    // bytes get as far as the length field.
    assert_eq!(
        keys::decode(&good[..117]),
        Err(BinaryError::TooShort { len: 117 })
    );
    assert!(matches!(
        keys::decode(&good[..118]),
        Err(BinaryError::LengthMismatch { actual: 118, .. })
    ));
    let edit = |at: usize, v: u8, seal: bool| {
        let mut b = good.clone();
        b[at] = v;
        if seal {
            reseal(&mut b);
        }
        keys::decode(&b).map(|v| v.header)
    };
    assert_eq!(edit(0, b'X', true), Err(BinaryError::BadMagic));
    assert_eq!(
        edit(8, 3, true),
        Err(BinaryError::UnsupportedVersion { version: 3 })
    );
    assert_eq!(
        edit(10, 95, true),
        Err(BinaryError::BadHeaderSize { size: 95 })
    );
    assert!(matches!(
        edit(12, good[12] ^ 1, true),
        Err(BinaryError::LengthMismatch { .. })
    ));
    assert!(matches!(
        edit(18, 11, true),
        Err(BinaryError::PayloadMismatch { joints: 11, .. })
    ));
    assert!(matches!(
        edit(20, 0, true),
        Err(BinaryError::PayloadMismatch { frames: 0, .. })
    ));
    assert!(matches!(
        edit(22, 1, true),
        Err(BinaryError::PayloadMismatch { .. })
    ));
    assert!(matches!(
        edit(50, 7, false),
        Err(BinaryError::BadChecksum { .. })
    ));
    assert!(matches!(
        edit(24, 2, true),
        Err(BinaryError::BadField { offset: 25, .. })
    ));
    assert!(matches!(
        edit(26, 16, true),
        Err(BinaryError::BadField { offset: 26, .. })
    ));
    assert!(matches!(edit(33, 0, true).map(|h| h.frame_period_us), Ok(p) if p != 20_000));
    // The blob's frame count or units against the header's.
    assert!(matches!(edit(96, 21, true), Err(BinaryError::BadKeys(_))));
    let mut b = good.clone();
    b[20] = 21;
    b[96] = 21;
    reseal(&mut b);
    assert!(
        matches!(keys::decode(&b), Err(BinaryError::BadKeys(_))),
        "spans end at frame 19"
    );
    let err = edit(96, 21, true).unwrap_err().to_string();
    assert!(err.starts_with("invalid keyframes"), "{err}");
    // 65535 frames is the most the blob can count: the header passes, the
    // blob (20 frames) does not match it.
    let mut b = good.clone();
    b[20..24].copy_from_slice(&65535u32.to_le_bytes());
    reseal(&mut b);
    assert!(matches!(keys::decode(&b), Err(BinaryError::BadKeys(_))));
    // The frame count must fit the blob's 16 bits.
    let mut b = good.clone();
    b[22] = 1;
    reseal(&mut b);
    assert!(matches!(
        keys::decode(&b),
        Err(BinaryError::PayloadMismatch { frames: 65556, .. })
    ));
}

/// A blob built by hand from docs/table-format.md: `frames`, PWM units,
/// `orders`, and per leg its three first values and its bit stream as a
/// string of `0`s and `1`s (spaces ignored), padded with 0 bits.
fn hand_blob(frames: u16, orders: [u8; 7], tracks: [([u16; 3], &str); 4]) -> Vec<u8> {
    let mut out = Vec::new();
    out.extend_from_slice(&frames.to_le_bytes());
    out.push(1);
    out.extend_from_slice(&orders);
    let body: Vec<Vec<u8>> = tracks
        .iter()
        .map(|(first, bits)| {
            let mut t: Vec<u8> = first.iter().flat_map(|v| v.to_le_bytes()).collect();
            let bits: Vec<bool> = bits
                .chars()
                .filter(|c| *c != ' ')
                .map(|c| c == '1')
                .collect();
            for byte in bits.chunks(8) {
                t.push(
                    byte.iter()
                        .enumerate()
                        .fold(0u8, |b, (i, &one)| b | (u8::from(one) << (7 - i))),
                );
            }
            t
        })
        .collect();
    let mut at = 18u16;
    for t in &body {
        out.extend_from_slice(&at.to_le_bytes());
        at += t.len() as u16;
    }
    for t in body {
        out.extend_from_slice(&t);
    }
    out
}

/// One span of one frame that holds every value, at orders 0: gap − 1 = 0
/// (`1`), shape 0 (`0000`), six zero codes (`1` each).
const HOLD_BITS: &str = "1 0000 111111";

fn keys_err(leg: Option<u8>, what: &'static str) -> Result<(), keys::KeysError> {
    Err(keys::KeysError { leg, what })
}

fn parsed(bytes: &[u8]) -> Result<(), keys::KeysError> {
    Blob::parse(bytes).map(|_| ())
}

/// The parser refuses each malformed blob naming the leg and the fault,
/// and accepts the limits the format allows (orders up to 15, codes of up
/// to 32 bits after their zeros, tracks of 6 bytes).
#[test]
fn the_blob_parser_names_the_leg_and_the_fault() {
    let first = [1500, 1400, 1600];
    let two = hand_blob(2, [0; 7], [(first, HOLD_BITS); 4]);
    // The encoder writes the same bytes as the hand-built blob.
    let hold = KeySpan {
        gap: 1,
        shape: Shape::Linear,
        delta: [0; 3],
        bow: [0; 3],
    };
    let holds = [hold];
    let tracks = [KeyTrack {
        first: first.map(i32::from),
        spans: &holds,
    }; 4];
    let mut out = vec![0u8; blob_len(&tracks)];
    encode_blob_into(ValueUnit::PwmMicroseconds, 2, &tracks, &mut out).unwrap();
    assert_eq!(out, two);
    assert_eq!(parsed(&two), Ok(()));

    // The blob's header and offsets.
    let one = hand_blob(1, [0; 7], [(first, ""); 4]);
    assert_eq!(one.len(), 18 + 4 * 6);
    assert_eq!(parsed(&one), Ok(()));
    assert_eq!(
        parsed(&one[..17]),
        keys_err(None, "shorter than its 18-byte header")
    );
    assert_eq!(parsed(&one[..18]), keys_err(None, "track offsets"));
    assert_eq!(parsed(&one[..41]), keys_err(None, "track offsets"));
    for (offset, value) in [(10, 19u8), (12, 23), (14, 29), (16, 35)] {
        let mut b = one.clone();
        b[offset] = value;
        assert_eq!(
            parsed(&b),
            keys_err(None, "track offsets"),
            "byte {offset} = {value}"
        );
    }
    // A one-frame blob reads no span, so any order up to 15 is valid.
    for field in 0..7 {
        let mut b = one.clone();
        b[3 + field] = 15;
        assert_eq!(parsed(&b), Ok(()), "field {field}");
        b[3 + field] = 16;
        assert_eq!(
            parsed(&b),
            keys_err(None, "Exp-Golomb order above 15"),
            "field {field}"
        );
    }

    // A fault in Leg3's track alone is named as Leg3's.
    let leg3 = |frames, orders, bits: &str| {
        parsed(&hand_blob(
            frames,
            orders,
            [
                (first, HOLD_BITS),
                (first, HOLD_BITS),
                (first, bits),
                (first, HOLD_BITS),
            ],
        ))
    };
    assert_eq!(leg3(2, [0; 7], HOLD_BITS), Ok(()));
    assert_eq!(
        leg3(2, [0; 7], "1 0000 111111 0001"),
        keys_err(Some(3), "padding bits are not 0")
    );
    assert_eq!(
        leg3(2, [0; 7], "1 0000 11111"),
        keys_err(Some(3), "a span runs past the end of the track")
    );
    assert_eq!(
        leg3(2, [0; 7], "1 1111 111111"),
        keys_err(Some(3), "an unknown shape code")
    );
    assert_eq!(
        leg3(2, [0; 7], "1 0000 111111 00000000"),
        keys_err(
            Some(3),
            "track length (it does not end where the next begins)"
        )
    );
    // A gap of 2 frames (gap − 1 = 1: `010`) in a 2-frame cycle.
    assert_eq!(
        leg3(2, [0; 7], "010 0000 111111"),
        keys_err(Some(3), "spans run past the last frame")
    );
    // Codes of 32 bits (31 zeros and order 0, or 30 zeros and order 1)
    // are read, and this one is a gap far above 255; one zero more is
    // refused as a code, however many zeros follow (no shift overflows).
    let long = |zeros: usize, rest: usize| format!("{} 1 {}", "0".repeat(zeros), "0".repeat(rest));
    let other_fields = "0000 111111";
    assert_eq!(
        leg3(2, [0; 7], &format!("{} {other_fields}", long(31, 31))),
        keys_err(Some(3), "a gap above 255 frames")
    );
    let mut k1 = [0; 7];
    k1[0] = 1;
    let hold_k1 = "10 0000 111111";
    let blob_k1 = |bits: &str| {
        parsed(&hand_blob(
            2,
            k1,
            [
                (first, hold_k1),
                (first, hold_k1),
                (first, bits),
                (first, hold_k1),
            ],
        ))
    };
    assert_eq!(blob_k1(hold_k1), Ok(()));
    assert_eq!(
        blob_k1(&format!("{} {other_fields}", long(30, 31))),
        keys_err(Some(3), "a gap above 255 frames")
    );
    assert_eq!(
        blob_k1(&format!("{} {other_fields}", long(31, 32))),
        keys_err(Some(3), "a span runs past the end of the track")
    );
    for zeros in [32, 40, 64, 70] {
        assert_eq!(
            leg3(2, [0; 7], &format!("{} {other_fields}", long(zeros, zeros))),
            keys_err(Some(3), "a span runs past the end of the track"),
            "{zeros} zeros"
        );
    }

    // A real blob whose frame count is cut by one: its spans end past it.
    let twenty = keys_file(20);
    let mut blob = twenty[96..twenty.len() - 4].to_vec();
    assert_eq!(parsed(&blob), Ok(()));
    blob[0] = 19;
    assert_eq!(
        parsed(&blob),
        keys_err(Some(1), "spans run past the last frame")
    );
}

/// The `.keys.bin` encoder: names up to 31 bytes, any buffer at least as
/// long as the table (the rest untouched), and a blob of at most 65 535
/// bytes (its track offsets are 16-bit).
#[test]
fn the_keys_encoder_takes_what_fits_and_refuses_the_rest() {
    let h = |name| EncodeHeader {
        gait_id: 1,
        name,
        units: ValueUnit::PwmMicroseconds,
        frame_period_us: 20_000,
        stride_um: 0,
        turn_urad: 0,
        channels: std::array::from_fn(|j| j as u8),
    };
    let hold = [KeySpan {
        gap: 1,
        shape: Shape::Linear,
        delta: [0; 3],
        bow: [0; 3],
    }];
    let tracks = [KeyTrack {
        first: [1500; 3],
        spans: &hold,
    }; 4];
    let len = keys::encoded_keys_len(&tracks);
    let longest = "n".repeat(31);
    let mut big = vec![0xAAu8; len + 10];
    assert_eq!(
        keys::encode_keys_into(&h(&longest), 2, &tracks, &mut big),
        Ok(len)
    );
    assert!(big[len..].iter().all(|&b| b == 0xAA));
    assert_eq!(
        keys::decode(&big[..len]).unwrap().header.name_str(),
        longest
    );
    let too_long = "n".repeat(32);
    assert_eq!(
        keys::encode_keys_into(&h(&too_long), 2, &tracks, &mut big),
        Err(EncodeError::BadName { len: 32 })
    );
    assert_eq!(
        keys::encode_keys_into(&h("walk"), 2, &tracks, &mut big[..len - 1]),
        Err(EncodeError::BufferTooSmall {
            needed: len,
            given: len - 1
        })
    );

    // Spans of one frame that swing each value by ±1000 µs: 44 bits each
    // (gap 1, shape 4, deltas 12 each at order 11, bows 1 each at order
    // 0), so 2976 spans a leg make a blob of 18 + 4 · (6 + 16 368) = 65 514
    // bytes. Grow it to exactly 65 535 bytes, then one more, a bow at a
    // time (each adds 2 bits to one track, so at most a byte).
    let frames = 2_977;
    let mut spans: Vec<Vec<KeySpan>> = (0..4)
        .map(|_| {
            (0..frames - 1)
                .map(|i| KeySpan {
                    gap: 1,
                    shape: Shape::Linear,
                    delta: if i % 2 == 0 {
                        [1000, -1000, 1000]
                    } else {
                        [-1000, 1000, -1000]
                    },
                    bow: [0; 3],
                })
                .collect()
        })
        .collect();
    fn tracks_of(spans: &[Vec<KeySpan>]) -> [KeyTrack<'_>; 4] {
        std::array::from_fn(|leg| KeyTrack {
            first: [1500, 2000, 1500],
            spans: &spans[leg],
        })
    }
    assert_eq!(blob_len(&tracks_of(&spans)), 65_514);
    let mut bowed = 0;
    while blob_len(&tracks_of(&spans)) < 65_535 {
        spans[bowed % 4][bowed / 4].bow[0] = 1;
        bowed += 1;
    }
    assert_eq!(blob_len(&tracks_of(&spans)), 65_535);
    let mut out = vec![0u8; 70_000];
    let n = encode_blob_into(
        ValueUnit::PwmMicroseconds,
        frames,
        &tracks_of(&spans),
        &mut out,
    );
    assert_eq!(n, Ok(65_535));
    assert_eq!(parsed(&out[..65_535]), Ok(()));
    while blob_len(&tracks_of(&spans)) == 65_535 {
        spans[bowed % 4][bowed / 4].bow[0] = 1;
        bowed += 1;
    }
    assert_eq!(
        encode_blob_into(
            ValueUnit::PwmMicroseconds,
            frames,
            &tracks_of(&spans),
            &mut out
        ),
        Err(EncodeError::TooLarge { frames })
    );
}
