//! Compact tables: per leg, only the frames a player needs (keyframes), the
//! frames between them interpolated linearly in the table's integer units
//! by [`spider_table::keyframe::lerp`] (docs/table-format.md#compact-tables).
//!
//! Keyframes are chosen per leg, because a foot's position depends only on
//! its own leg's three joints: a leg that stands still while another swings
//! needs no keyframe there. From each keyframe the next is the farthest
//! frame such that every frame in between, played by the interpolation
//! rule, puts the foot (FK of the decoded integers, less any sag offset)
//! within `max_error_mm` of the planned foot, and moves no joint faster
//! than its `max_speed_deg_s`; gaps are at most [`MAX_GAP`] frames (one
//! byte). The error is measured at every frame, that is at every servo
//! refresh of a player that sends one frame per frame period.

use spider_table::keyframe::{Shape, WEIGHT_ONE, interpolate, weight};
use spider_table::keys::{KeySpan, KeyTrack};
use spider_table::{JOINTS, ValueUnit};

use super::{EncodedTable, decode_angle_rad};
use crate::kinematics::foot_leg;
use crate::robot::servo::pulse_exact_us;
use crate::robot::{LegId, Robot};
use crate::units::{deg_to_rad, rad_to_deg};

/// The longest run of frames between two keyframes of a leg (it is stored
/// in one byte).
pub const MAX_GAP: usize = 255;

/// The default bound on the foot error of the interpolated playback (mm).
pub const DEFAULT_MAX_ERROR_MM: f64 = 0.5;

/// One leg's keyframes.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LegTrack {
    /// Frame indices of the keyframes, increasing; the first is 0 and the
    /// last the table's last frame.
    pub frames: Vec<usize>,
    /// The leg's three joint values at each keyframe (the table's
    /// integers).
    pub values: Vec<[i32; 3]>,
    /// How the span ending at each keyframe moves (the first keyframe's
    /// entry is [`Shape::Linear`] and unused).
    pub shapes: Vec<Shape>,
    /// The bow of the span ending at each keyframe, per joint (the first
    /// keyframe's is 0 and unused).
    pub bows: Vec<[i32; 3]>,
}

impl LegTrack {
    /// The leg's three values at `frame` (the table's units), by the
    /// interpolation rule.
    pub fn at(&self, frame: usize) -> [i32; 3] {
        // The keyframe at or before `frame`.
        let k = self
            .frames
            .partition_point(|&f| f <= frame)
            .saturating_sub(1);
        let (a, va) = (self.frames[k], self.values[k]);
        match self.frames.get(k + 1) {
            Some(&b) if frame > a => {
                let (vb, shape, bow) = (self.values[k + 1], self.shapes[k + 1], self.bows[k + 1]);
                std::array::from_fn(|j| {
                    interpolate(
                        shape,
                        va[j],
                        vb[j],
                        bow[j],
                        (frame - a) as u8,
                        (b - a) as u8,
                    )
                })
            }
            _ => va,
        }
    }
}

/// A table's keyframes, per leg.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Keyframes {
    /// Frames of the whole cycle (what a player plays).
    pub frame_count: usize,
    /// Leg1 first.
    pub tracks: [LegTrack; 4],
}

impl Keyframes {
    /// The 12 values a player sends at `frame`.
    pub fn frame(&self, frame: usize) -> [i32; JOINTS] {
        let mut v = [0; JOINTS];
        for (leg, track) in self.tracks.iter().enumerate() {
            v[leg * 3..leg * 3 + 3].copy_from_slice(&track.at(frame));
        }
        v
    }

    /// Keyframes over all four legs.
    pub fn stored(&self) -> usize {
        self.tracks.iter().map(|t| t.frames.len()).sum()
    }

    /// The spans of each track, in the form the keys blob stores.
    pub fn spans(&self) -> [Vec<KeySpan>; 4] {
        std::array::from_fn(|leg| {
            let t = &self.tracks[leg];
            (1..t.frames.len())
                .map(|k| KeySpan {
                    // Gaps are at most MAX_GAP = 255 frames.
                    gap: (t.frames[k] - t.frames[k - 1]) as u8,
                    shape: t.shapes[k],
                    delta: std::array::from_fn(|j| t.values[k][j] - t.values[k - 1][j]),
                    bow: t.bows[k],
                })
                .collect()
        })
    }

    /// Encodes the keyframes as a keys blob (the array of a `.keys.h`).
    pub fn blob(
        &self,
        units: spider_table::ValueUnit,
    ) -> Result<Vec<u8>, spider_table::EncodeError> {
        let spans = self.spans();
        let tracks: [KeyTrack<'_>; 4] = std::array::from_fn(|leg| KeyTrack {
            first: self.tracks[leg].values[0],
            spans: &spans[leg],
        });
        let mut out = vec![0; spider_table::keys::blob_len(&tracks)];
        spider_table::keys::encode_blob_into(units, self.frame_count, &tracks, &mut out)?;
        Ok(out)
    }

    /// Encodes the keyframes as a `.keys.bin` table (format version 4).
    pub fn binary(
        &self,
        header: &spider_table::EncodeHeader<'_>,
    ) -> Result<Vec<u8>, spider_table::EncodeError> {
        let spans = self.spans();
        let tracks: [KeyTrack<'_>; 4] = std::array::from_fn(|leg| KeyTrack {
            first: self.tracks[leg].values[0],
            spans: &spans[leg],
        });
        let mut out = vec![0; spider_table::keys::encoded_keys_len(&tracks)];
        spider_table::keys::encode_keys_into(header, self.frame_count, &tracks, &mut out)?;
        Ok(out)
    }
}

/// What the interpolated playback costs in accuracy, by FK at every frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlaybackError {
    /// Largest distance (mm) between FK of the played angles (less any sag
    /// offset) and the planned foot.
    pub max_foot_error_mm: f64,
    /// Largest |played − planned| joint angle (°).
    pub max_joint_error_deg: f64,
    /// The fastest joint of the played motion (°/s).
    pub max_speed_deg_s: f64,
}

/// Why no keyframes meet the bound.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum KeyframeError {
    /// The bound is not a positive number.
    #[error("--max-error-mm must be a positive number of millimetres, not {0}")]
    Bound(f64),
    /// A frame of the full table is already farther than the bound from its
    /// planned foot (the rounding to integers alone exceeds it).
    #[error(
        "gait '{gait}' frame {frame}: {leg}'s foot is {error_mm:.3} mm from its planned position after rounding to {units} alone, more than --max-error-mm {bound_mm}; allow more, or export in finer units (--units deg)"
    )]
    Quantisation {
        /// Gait.
        gait: String,
        /// Frame.
        frame: usize,
        /// Leg.
        leg: LegId,
        /// Its foot error (mm).
        error_mm: f64,
        /// The units.
        units: &'static str,
        /// The bound (mm).
        bound_mm: f64,
    },
}

/// How one leg's played values at a frame compare with the plan.
struct FrameFit {
    foot_error_mm: f64,
    joint_error_deg: f64,
}

/// Compares the leg's values `v` at `frame` with the plan.
fn fit(robot: &Robot, enc: &EncodedTable<'_>, leg: LegId, frame: usize, v: [i32; 3]) -> FrameFit {
    let f = &enc.table.frames[frame];
    let i = leg.index();
    let q: [f64; 3] = std::array::from_fn(|j| decode_angle_rad(robot, enc.units, i * 3 + j, v[j]));
    // Encoded tables have angles for every leg (encode refuses others).
    let commanded = f.joints_rad[i].unwrap_or(q);
    let offset = f.sag_offset_rad.map_or([0.0; 3], |o| o[i]);
    let planned: [f64; 3] = std::array::from_fn(|j| q[j] - offset[j]);
    let l = robot.leg(leg);
    let intended = l.leg_from_body_point(&f.feet_body_mm[i]);
    FrameFit {
        foot_error_mm: (foot_leg(l, &planned) - intended).norm(),
        joint_error_deg: (0..3)
            .map(|j| rad_to_deg((q[j] - commanded[j]).abs()))
            .fold(0.0, f64::max),
    }
}

/// The speed (°/s) of each joint of `leg` from values `a` to `b` one frame
/// period later.
fn speeds_deg_s(
    robot: &Robot,
    enc: &EncodedTable<'_>,
    leg: LegId,
    a: [i32; 3],
    b: [i32; 3],
) -> [f64; 3] {
    let period_s = enc.table.frame_period_ms / 1000.0;
    let i = leg.index();
    std::array::from_fn(|j| {
        let qa = decode_angle_rad(robot, enc.units, i * 3 + j, a[j]);
        let qb = decode_angle_rad(robot, enc.units, i * 3 + j, b[j]);
        rad_to_deg((qb - qa).abs()) / period_s
    })
}

/// Whether the value `v` of joint `joint` (0–11) is one the table may
/// play: inside the joint's limits (less half a unit of slack, the
/// rounding the full table has too) and, in PWM units, inside its servo's
/// pulse range.
fn playable(robot: &Robot, units: ValueUnit, joint: usize, v: i32) -> bool {
    let leg = &robot.legs[joint / 3];
    let q = decode_angle_rad(robot, units, joint, v);
    let half_unit_rad = match units {
        ValueUnit::PwmMicroseconds => deg_to_rad(0.5 / leg.servo[joint % 3].us_per_deg),
        ValueUnit::CentiDegrees => deg_to_rad(0.005),
        ValueUnit::TenThousandthRadians => 0.000_05,
    };
    let limits = leg.limits[joint % 3];
    let in_limits = q >= limits.min_rad - half_unit_rad && q <= limits.max_rad + half_unit_rad;
    let servo = &leg.servo[joint % 3];
    let pulse = match units {
        ValueUnit::PwmMicroseconds => f64::from(v),
        _ => pulse_exact_us(servo, q).round(),
    };
    in_limits && pulse >= servo.min_us && pulse <= servo.max_us
}

/// The bows (per joint) that best fit the span from keyframe `a` to `b`
/// along `shape`: least squares of the fine values against the line.
fn fit_bows(fine: &[[i32; 3]], (a, b): (usize, usize), shape: Shape) -> [i32; 3] {
    let span = (b - a) as u8;
    std::array::from_fn(|j| {
        let (mut rh, mut hh) = (0.0, 0.0);
        for f in a + 1..b {
            let t = (f - a) as u8;
            let line = interpolate(shape, fine[a][j], fine[b][j], 0, t, span);
            let w = f64::from(weight(shape, t, span)) / f64::from(WEIGHT_ONE);
            let h = 4.0 * w * (1.0 - w);
            rh += f64::from(fine[f][j] - line) * h;
            hh += h * h;
        }
        if hh > 0.0 {
            (rh / hh).round() as i32
        } else {
            0
        }
    })
}

/// The bows with which playing `leg` from keyframe `a` to keyframe `b`
/// along `shape` keeps every frame between them within the bound and every
/// joint within its speed, or `None`.
fn span_fits(
    robot: &Robot,
    enc: &EncodedTable<'_>,
    leg: LegId,
    fine: &[[i32; 3]],
    (a, b): (usize, usize),
    shape: Shape,
    bound_mm: f64,
) -> Option<[i32; 3]> {
    let (va, vb) = (fine[a], fine[b]);
    let bow = fit_bows(fine, (a, b), shape);
    let limits = robot.leg(leg).max_speed_deg_s;
    let mut prev = va;
    for f in a + 1..=b {
        let v = std::array::from_fn(|j| {
            interpolate(shape, va[j], vb[j], bow[j], (f - a) as u8, (b - a) as u8)
        });
        if f < b
            && (fit(robot, enc, leg, f, v).foot_error_mm > bound_mm
                || (0..3).any(|j| !playable(robot, enc.units, leg.index() * 3 + j, v[j])))
        {
            return None;
        }
        let speed = speeds_deg_s(robot, enc, leg, prev, v);
        if (0..3).any(|j| speed[j] > limits[j]) {
            return None;
        }
        prev = v;
    }
    Some(bow)
}

/// The leg's values (the table's integers) at every frame.
fn leg_values(enc: &EncodedTable<'_>, leg: LegId) -> Vec<[i32; 3]> {
    let i = leg.index();
    enc.values
        .iter()
        .map(|v| std::array::from_fn(|j| v[i * 3 + j]))
        .collect()
}

/// After this many ends in a row that no span from a keyframe reaches,
/// the search stops extending the span (a longer one that fits again is
/// possible but was not seen in the shipped gaits).
const MISSES_BEFORE_GIVING_UP: usize = 4;

/// The fewest keyframes from frame 0 to frame `n − 1` such that every span
/// between consecutive keyframes fits (`fits(a, b)` gives its shape and
/// bows): a shortest path over frames (dynamic programming), ties to the
/// earlier keyframe. A span of one frame always fits (it is the full
/// table's own step).
#[allow(clippy::type_complexity)]
fn fewest_keys(
    n: usize,
    mut fits: impl FnMut(usize, usize) -> Option<(Shape, [i32; 3])>,
) -> (Vec<usize>, Vec<Shape>, Vec<[i32; 3]>) {
    // keys[b]: the fewest spans to reach b, and the span that does.
    let mut best: Vec<Option<(usize, usize, Shape, [i32; 3])>> = vec![None; n.max(1)];
    best[0] = Some((0, 0, Shape::Linear, [0; 3]));
    for a in 0..n.saturating_sub(1) {
        let Some((count, ..)) = best[a] else {
            continue;
        };
        let mut misses = 0;
        let end = n.min(a + MAX_GAP + 1);
        for (b, slot) in (a + 1..end).zip(&mut best[a + 1..end]) {
            let fit = if b == a + 1 {
                Some((Shape::Linear, [0; 3]))
            } else {
                fits(a, b)
            };
            match fit {
                Some((shape, bow)) => {
                    misses = 0;
                    if slot.is_none_or(|(c, ..)| count + 1 < c) {
                        *slot = Some((count + 1, a, shape, bow));
                    }
                }
                None => {
                    misses += 1;
                    if misses >= MISSES_BEFORE_GIVING_UP {
                        break;
                    }
                }
            }
        }
    }
    let mut chain = Vec::new();
    let mut b = n.saturating_sub(1);
    while b > 0 {
        // Every frame is reached, at worst by a one-frame span.
        let (_, a, shape, bow) = best[b].unwrap_or((0, b - 1, Shape::Linear, [0; 3]));
        chain.push((b, shape, bow));
        b = a;
    }
    chain.push((0, Shape::Linear, [0; 3]));
    chain.reverse();
    (
        chain.iter().map(|c| c.0).collect(),
        chain.iter().map(|c| c.1).collect(),
        chain.iter().map(|c| c.2).collect(),
    )
}

/// Chooses the keyframes of an encoded table for a foot error of at most
/// `max_error_mm` (see the module documentation).
pub fn select(
    robot: &Robot,
    enc: &EncodedTable<'_>,
    max_error_mm: f64,
) -> Result<Keyframes, KeyframeError> {
    if !(max_error_mm.is_finite() && max_error_mm > 0.0) {
        return Err(KeyframeError::Bound(max_error_mm));
    }
    let n = enc.values.len();
    let tracks = LegId::ALL.map(|leg| {
        let fine = leg_values(enc, leg);
        for (f, v) in fine.iter().enumerate() {
            let e = fit(robot, enc, leg, f, *v).foot_error_mm;
            if e > max_error_mm {
                return Err(KeyframeError::Quantisation {
                    gait: enc.table.gait_name.clone(),
                    frame: f,
                    leg,
                    error_mm: e,
                    units: enc.units.name(),
                    bound_mm: max_error_mm,
                });
            }
        }
        let (frames, shapes, bows) = fewest_keys(n, |a, b| {
            Shape::ALL.into_iter().find_map(|s| {
                span_fits(robot, enc, leg, &fine, (a, b), s, max_error_mm).map(|w| (s, w))
            })
        });
        let values = frames.iter().map(|&f| fine[f]).collect();
        Ok(LegTrack {
            frames,
            values,
            shapes,
            bows,
        })
    });
    let [t0, t1, t2, t3] = tracks;
    Ok(Keyframes {
        frame_count: n,
        tracks: [t0?, t1?, t2?, t3?],
    })
}

/// Measures the interpolated playback of `keys` against the plan, at every
/// frame.
pub fn playback_error(robot: &Robot, enc: &EncodedTable<'_>, keys: &Keyframes) -> PlaybackError {
    let mut out = PlaybackError {
        max_foot_error_mm: 0.0,
        max_joint_error_deg: 0.0,
        max_speed_deg_s: 0.0,
    };
    let n = keys.frame_count;
    for leg in LegId::ALL {
        let track = &keys.tracks[leg.index()];
        for f in 0..n {
            let v = track.at(f);
            let e = fit(robot, enc, leg, f, v);
            out.max_foot_error_mm = out.max_foot_error_mm.max(e.foot_error_mm);
            out.max_joint_error_deg = out.max_joint_error_deg.max(e.joint_error_deg);
            // The step into frame f (the step from the last frame to
            // frame 0 is the full table's own: both are keyframes).
            let Some(prev) = f.checked_sub(1).map(|p| track.at(p)) else {
                continue;
            };
            for s in speeds_deg_s(robot, enc, leg, prev, v) {
                out.max_speed_deg_s = out.max_speed_deg_s.max(s);
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use spider_table::keyframe::lerp;

    use super::*;
    use crate::export::encode;
    use crate::test_support::{planned, shipped_robot as robot};

    /// Frames 0, 4 and 6: a linear span with a bow on the third joint, then
    /// an accelerating one.
    fn three_keys() -> LegTrack {
        LegTrack {
            frames: vec![0, 4, 6],
            values: vec![[0, 100, -40], [400, 100, 0], [400, -100, 0]],
            shapes: vec![Shape::Linear, Shape::Linear, Shape::Accelerate],
            bows: vec![[0; 3], [0, 0, 8], [0, 0, 0]],
        }
    }

    #[test]
    fn a_track_plays_its_keyframes_and_the_rule_between_them() {
        let t = three_keys();
        // Linear, w = t/4; the bow adds 8 · 4w(1 − w): 6 at w = ¼, 8 at ½.
        assert_eq!(t.at(0), [0, 100, -40]);
        assert_eq!(t.at(1), [100, 100, -24]);
        assert_eq!(t.at(2), [200, 100, -12]);
        assert_eq!(t.at(3), [300, 100, -4]);
        assert_eq!(t.at(4), [400, 100, 0]);
        // Accelerating over two frames: w = ¼ at the first.
        assert_eq!(t.at(5), [400, 50, 0]);
        assert_eq!(t.at(6), [400, -100, 0]);
        // Past the last keyframe the track holds it.
        assert_eq!(t.at(9), [400, -100, 0]);
    }

    /// Four different tracks over 7 frames.
    fn four_tracks() -> Keyframes {
        let hold = |v: [i32; 3]| LegTrack {
            frames: vec![0, 6],
            values: vec![v, [v[0] + 60, v[1], v[2] - 6]],
            shapes: vec![Shape::Linear; 2],
            bows: vec![[0; 3], [0, 12, 0]],
        };
        Keyframes {
            frame_count: 7,
            tracks: [
                three_keys(),
                hold([1000, 2000, 3000]),
                hold([-7, 8, 9]),
                hold([5, 6, 7]),
            ],
        }
    }

    #[test]
    fn a_frame_puts_each_leg_s_values_at_its_joints() {
        let k = four_tracks();
        assert_eq!(
            k.frame(3),
            [300, 100, -4, 1030, 2012, 2997, 23, 20, 6, 35, 18, 4]
        );
        assert_eq!(k.stored(), 9);
    }

    #[test]
    fn spans_store_each_keyframe_as_its_gap_and_change() {
        let k = four_tracks();
        let spans = k.spans();
        assert_eq!(
            spans[0],
            vec![
                KeySpan {
                    gap: 4,
                    shape: Shape::Linear,
                    delta: [400, 0, 40],
                    bow: [0, 0, 8],
                },
                KeySpan {
                    gap: 2,
                    shape: Shape::Accelerate,
                    delta: [0, -200, 0],
                    bow: [0; 3],
                },
            ]
        );
        assert_eq!(
            spans[2],
            vec![KeySpan {
                gap: 6,
                shape: Shape::Linear,
                delta: [60, 0, -6],
                bow: [0, 12, 0],
            }]
        );
    }

    #[test]
    fn the_blob_and_the_binary_play_what_the_keyframes_play() {
        let k = four_tracks();
        let bytes = k.blob(ValueUnit::CentiDegrees).unwrap();
        let blob = spider_table::keys::Blob::parse(&bytes).unwrap();
        assert_eq!(blob.frame_count(), 7);
        assert_eq!(blob.keyframes(), 9);
        let header = spider_table::EncodeHeader {
            gait_id: 3,
            name: "test",
            units: ValueUnit::CentiDegrees,
            frame_period_us: 20_000,
            stride_um: 0,
            turn_urad: 0,
            channels: std::array::from_fn(|j| j as u8),
        };
        let bin = k.binary(&header).unwrap();
        let view = spider_table::keys::decode(&bin).unwrap();
        for f in 0..7 {
            assert_eq!(blob.frame(f), Some(k.frame(f)), "blob, frame {f}");
            assert_eq!(view.frame(f), Some(k.frame(f)), "binary, frame {f}");
        }
    }

    #[test]
    fn bows_are_fitted_to_the_curve_between_two_keyframes() {
        // Two frames of something else, then eight of a bowed smoothstep,
        // a flat bowed span and a straight line, then more of something else.
        let mut fine = vec![[999, -999, 999]; 2];
        fine.extend((0..=8).map(|t| {
            [
                interpolate(Shape::Smooth, 0, 800, 37, t, 8),
                interpolate(Shape::Smooth, 100, 100, -25, t, 8),
                lerp(5, -3, t, 8),
            ]
        }));
        fine.extend([[-999, 999, -999]; 2]);
        assert_eq!(fit_bows(&fine, (2, 10), Shape::Smooth), [37, -25, 0]);
        // A one-frame span has nothing between its ends to fit.
        assert_eq!(fit_bows(&fine, (2, 3), Shape::Smooth), [0; 3]);
    }

    /// `fewest_keys` over `n` frames where a span of `d` frames fits when
    /// `fits(d)`; a fitting span's shape is smooth and its bow records it.
    fn chain(n: usize, fits: impl Fn(usize) -> bool) -> (Vec<usize>, Vec<Shape>, Vec<[i32; 3]>) {
        fewest_keys(n, |a, b| {
            assert!(b > a + 1, "a one-frame span needs no asking");
            fits(b - a).then_some((Shape::Smooth, [a as i32, b as i32, 0]))
        })
    }

    #[test]
    fn the_fewest_keyframes_take_the_longest_spans_that_fit() {
        let (frames, shapes, bows) = chain(10, |d| d <= 3);
        assert_eq!(frames, [0, 3, 6, 9]);
        assert_eq!(
            shapes,
            [Shape::Linear, Shape::Smooth, Shape::Smooth, Shape::Smooth]
        );
        assert_eq!(bows, [[0; 3], [0, 3, 0], [3, 6, 0], [6, 9, 0]]);
        // One frame, two frames.
        assert_eq!(chain(1, |_| true).0, [0]);
        assert_eq!(chain(2, |_| true).0, [0, 1]);
        // Gaps are at most MAX_GAP: 599 frames take three spans, the last
        // from the earliest keyframe two spans reach (599 − 255).
        assert_eq!(chain(600, |_| true).0, [0, 89, 344, 599]);
    }

    #[test]
    fn of_equally_few_keyframes_the_earlier_is_kept() {
        // 0 → 1 → 4 and 0 → 2 → 4 both take two spans.
        let (frames, ..) = fewest_keys(5, |a, b| {
            matches!((a, b), (0, 2) | (1, 4) | (2, 4)).then_some((Shape::Linear, [0; 3]))
        });
        assert_eq!(frames, [0, 1, 4]);
    }

    #[test]
    fn the_search_gives_up_a_keyframe_after_four_ends_in_a_row_that_do_not_fit() {
        // Spans of 2–5 frames miss four times: 6 is not tried.
        assert_eq!(chain(7, |d| d == 6).0, [0, 1, 2, 3, 4, 5, 6]);
        // Three misses, then a fit.
        assert_eq!(chain(6, |d| d == 5).0, [0, 5]);
        // A fit in between starts the count again.
        assert_eq!(chain(8, |d| d == 3 || d == 7).0, [0, 7]);
    }

    /// An independent measure of a played leg: FK in the body frame of the
    /// decoded angles less any sag offset, against the planned foot (mm).
    fn foot_error_mm(
        robot: &Robot,
        enc: &EncodedTable<'_>,
        leg: LegId,
        f: usize,
        v: [i32; 3],
    ) -> f64 {
        let frame = &enc.table.frames[f];
        let i = leg.index();
        let q: [f64; 3] = std::array::from_fn(|j| {
            let offset = frame.sag_offset_rad.map_or(0.0, |o| o[i][j]);
            decode_angle_rad(robot, enc.units, i * 3 + j, v[j]) - offset
        });
        (crate::kinematics::foot_body(robot, leg, &q) - frame.feet_body_mm[i]).norm()
    }

    #[test]
    fn a_fit_measures_the_foot_less_its_sag_offset_and_the_joint_against_its_command() {
        let robot = robot();
        let table = planned(&robot, "forward");
        assert!(
            table
                .frames
                .iter()
                .any(|f| f.sag_offset_rad.is_some_and(|o| o[2][1] != 0.0)),
            "forward is sag-compensated"
        );
        let enc = encode(&robot, &table, ValueUnit::CentiDegrees).unwrap();
        for leg in LegId::ALL {
            let fine = leg_values(&enc, leg);
            for (f, v) in fine.iter().enumerate() {
                let e = fit(&robot, &enc, leg, f, *v);
                approx::assert_abs_diff_eq!(
                    e.foot_error_mm,
                    foot_error_mm(&robot, &enc, leg, f, *v),
                    epsilon = 1e-9
                );
                // Rounding to 0.01° moves a foot by hundredths of a mm.
                assert!(
                    e.foot_error_mm < 0.05,
                    "{leg} frame {f}: {}",
                    e.foot_error_mm
                );
                assert!(e.joint_error_deg <= 0.005 + 1e-9, "{leg} frame {f}");
                // One degree more on the knee.
                let bent = [v[0], v[1], v[2] + 100];
                let e = fit(&robot, &enc, leg, f, bent);
                assert!(
                    (0.99..1.01).contains(&e.joint_error_deg),
                    "{}",
                    e.joint_error_deg
                );
                approx::assert_abs_diff_eq!(
                    e.foot_error_mm,
                    foot_error_mm(&robot, &enc, leg, f, bent),
                    epsilon = 1e-9
                );
                assert!(e.foot_error_mm > 1.0);
            }
        }
    }

    /// The shipped robot with leg 3's servos of three different
    /// calibrations, its joint 2 limited to ±0.5 rad.
    fn odd_leg3() -> Robot {
        let mut robot = robot();
        let leg = &mut robot.legs[2];
        for (j, us_per_deg) in [10.0, 5.0, 20.0].into_iter().enumerate() {
            leg.servo[j].centre_us = 1500.0;
            leg.servo[j].us_per_deg = us_per_deg;
            leg.servo[j].direction = 1;
            leg.servo[j].min_us = 500.0;
            leg.servo[j].max_us = 2500.0;
        }
        leg.limits[1] = crate::robot::JointLimits {
            min_rad: -0.5,
            max_rad: 0.5,
        };
        robot
    }

    #[test]
    fn speeds_are_each_joint_s_change_over_one_frame_period() {
        let table = planned(&robot(), "forward");
        assert_eq!(table.frame_period_ms, 20.0);
        let enc = encode(&robot(), &table, ValueUnit::PwmMicroseconds).unwrap();
        // 100 µs at 10 µs/°, 100 µs at 5 µs/°, nothing: 10° and 20° in 20 ms.
        let s = speeds_deg_s(
            &odd_leg3(),
            &enc,
            LegId::ALL[2],
            [1500; 3],
            [1600, 1400, 1500],
        );
        approx::assert_abs_diff_eq!(s[0], 500.0, epsilon = 1e-9);
        approx::assert_abs_diff_eq!(s[1], 1000.0, epsilon = 1e-9);
        approx::assert_abs_diff_eq!(s[2], 0.0, epsilon = 1e-9);
    }

    #[test]
    fn a_value_is_playable_inside_its_limits_and_its_servo_s_pulses() {
        let mut robot = odd_leg3();
        // Joint 7 (leg 3's second) is limited to ±0.5 rad = ±28.648°, with
        // half a unit of slack; joint 6 (leg 3's first) only by its servo,
        // 1000–2000 µs = ±50°.
        robot.legs[2].limits[0] = crate::robot::JointLimits {
            min_rad: -3.0,
            max_rad: 3.0,
        };
        robot.legs[2].servo[0].min_us = 1000.0;
        robot.legs[2].servo[0].max_us = 2000.0;
        let cases = [
            // Half a unit is 0.1° = 0.5 µs at 5 µs/°: 1643.74 µs at most.
            (ValueUnit::PwmMicroseconds, 7, [1357, 1643], [1356, 1644]),
            (ValueUnit::PwmMicroseconds, 6, [1000, 2000], [999, 2001]),
            (ValueUnit::CentiDegrees, 7, [-2865, 2865], [-2866, 2866]),
            // 50.04° is 2000.4 µs, a 2000 µs pulse; 50.05° is 2001.
            (ValueUnit::CentiDegrees, 6, [-5005, 5004], [-5006, 5005]),
            (
                ValueUnit::TenThousandthRadians,
                7,
                [-5000, 5000],
                [-5001, 5001],
            ),
        ];
        for (units, joint, inside, outside) in cases {
            for v in inside {
                assert!(
                    playable(&robot, units, joint, v),
                    "{units:?} joint {joint}: {v}"
                );
            }
            for v in outside {
                assert!(
                    !playable(&robot, units, joint, v),
                    "{units:?} joint {joint}: {v}"
                );
            }
        }
    }

    /// Every frame of every leg played by `keys`: the keyframes are the
    /// table's own at their frames, every foot within `bound_mm` and every
    /// joint within its speed by the test's own measure, which
    /// [`playback_error`] agrees with. Returns the keyframes per leg.
    fn check_played(
        robot: &Robot,
        enc: &EncodedTable<'_>,
        keys: &Keyframes,
        bound_mm: f64,
    ) -> [usize; 4] {
        let n = enc.values.len();
        assert_eq!(keys.frame_count, n);
        let period_s = enc.table.frame_period_ms / 1000.0;
        let (mut worst_mm, mut fastest_deg_s) = (0.0_f64, 0.0_f64);
        for leg in LegId::ALL {
            let (i, track) = (leg.index(), &keys.tracks[leg.index()]);
            assert_eq!(track.frames.first(), Some(&0));
            assert_eq!(track.frames.last(), Some(&(n - 1)));
            for (k, &f) in track.frames.iter().enumerate() {
                assert_eq!(
                    track.values[k],
                    leg_values(enc, leg)[f],
                    "{leg} keyframe {f}"
                );
            }
            for f in 0..n {
                let v = track.at(f);
                assert_eq!(keys.frame(f)[i * 3..i * 3 + 3], v);
                let e = foot_error_mm(robot, enc, leg, f, v);
                assert!(e <= bound_mm, "{leg} frame {f}: {e} mm");
                worst_mm = worst_mm.max(e);
                if f == 0 {
                    continue;
                }
                let before = track.at(f - 1);
                for j in 0..3 {
                    let dq = decode_angle_rad(robot, enc.units, i * 3 + j, v[j])
                        - decode_angle_rad(robot, enc.units, i * 3 + j, before[j]);
                    let speed = rad_to_deg(dq.abs()) / period_s;
                    assert!(
                        speed <= robot.leg(leg).max_speed_deg_s[j] + 1e-9,
                        "{leg} joint {j} into frame {f}: {speed} °/s"
                    );
                    fastest_deg_s = fastest_deg_s.max(speed);
                }
            }
        }
        let measured = playback_error(robot, enc, keys);
        approx::assert_abs_diff_eq!(measured.max_foot_error_mm, worst_mm, epsilon = 1e-9);
        approx::assert_abs_diff_eq!(measured.max_speed_deg_s, fastest_deg_s, epsilon = 1e-9);
        keys.tracks.each_ref().map(|t| t.frames.len())
    }

    #[test]
    fn keyframes_play_every_frame_within_the_bound_and_the_speeds() {
        let robot = robot();
        let table = planned(&robot, "forward");
        let enc = encode(&robot, &table, ValueUnit::PwmMicroseconds).unwrap();
        let keys = select(&robot, &enc, DEFAULT_MAX_ERROR_MM).unwrap();
        let counts = check_played(&robot, &enc, &keys, DEFAULT_MAX_ERROR_MM);
        // The shipped forward's keyframes (a change to the selection shows
        // here first); the table has 315 frames, its keys 90.
        assert_eq!(table.frames.len(), 315);
        assert_eq!(counts, [21, 25, 21, 23]);
        // A looser bound needs no more keyframes, a tighter one no fewer.
        let loose = check_played(&robot, &enc, &select(&robot, &enc, 2.0).unwrap(), 2.0);
        let tight = check_played(&robot, &enc, &select(&robot, &enc, 0.3).unwrap(), 0.3);
        for leg in 0..4 {
            assert!(loose[leg] <= counts[leg] && counts[leg] <= tight[leg]);
        }
        assert!(loose.iter().sum::<usize>() < tight.iter().sum::<usize>());
    }

    #[test]
    fn keyframes_keep_every_joint_within_a_speed_limit_that_binds() {
        let mut robot = robot();
        let table = planned(&robot, "forward");
        let enc = encode(&robot, &table, ValueUnit::PwmMicroseconds).unwrap();
        let free = select(&robot, &enc, DEFAULT_MAX_ERROR_MM).unwrap();
        // Each joint's limit lowered to the fastest step of the full table.
        let period_s = table.frame_period_ms / 1000.0;
        for leg in LegId::ALL {
            let fine = leg_values(&enc, leg);
            let i = leg.index();
            robot.legs[i].max_speed_deg_s = std::array::from_fn(|j| {
                fine.windows(2)
                    .map(|w| {
                        let dq = decode_angle_rad(&robot, enc.units, i * 3 + j, w[1][j])
                            - decode_angle_rad(&robot, enc.units, i * 3 + j, w[0][j]);
                        rad_to_deg(dq.abs()) / period_s
                    })
                    .fold(0.0, f64::max)
            });
        }
        let bound = select(&robot, &enc, DEFAULT_MAX_ERROR_MM).unwrap();
        let counts = check_played(&robot, &enc, &bound, DEFAULT_MAX_ERROR_MM);
        // The free selection stores 90 keyframes; a limit the full table
        // just meets costs 9 more, and a limit it meets exactly is still met
        // (a span as fast as the limit fits).
        assert_eq!(free.stored(), 90);
        assert_eq!(counts, [24, 27, 24, 24]);
    }

    #[test]
    fn every_frame_a_keyframe_plays_the_full_table() {
        let robot = robot();
        let table = planned(&robot, "forward");
        let enc = encode(&robot, &table, ValueUnit::CentiDegrees).unwrap();
        let n = enc.values.len();
        let keys = Keyframes {
            frame_count: n,
            tracks: LegId::ALL.map(|leg| LegTrack {
                frames: (0..n).collect(),
                values: leg_values(&enc, leg),
                shapes: vec![Shape::Linear; n],
                bows: vec![[0; 3]; n],
            }),
        };
        for f in 0..n {
            assert_eq!(keys.frame(f), enc.values[f]);
        }
        let played = playback_error(&robot, &enc, &keys);
        let rounded = crate::export::quantisation(&robot, &enc);
        approx::assert_abs_diff_eq!(
            played.max_foot_error_mm,
            rounded.max_foot_error_mm,
            epsilon = 1e-12
        );
        approx::assert_abs_diff_eq!(
            played.max_joint_error_deg,
            rounded.max_joint_error_deg,
            epsilon = 1e-12
        );
        assert!(played.max_joint_error_deg > 0.0 && played.max_joint_error_deg <= 0.005 + 1e-9);
        check_played(&robot, &enc, &keys, 0.05);
    }

    #[test]
    fn a_bound_that_is_no_positive_number_is_refused() {
        let robot = robot();
        let table = planned(&robot, "forward");
        let enc = encode(&robot, &table, ValueUnit::CentiDegrees).unwrap();
        for bound in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            match select(&robot, &enc, bound) {
                Err(KeyframeError::Bound(b)) => assert!(b.to_bits() == bound.to_bits()),
                other => panic!("{bound}: {other:?}"),
            }
        }
    }

    #[test]
    fn a_bound_equal_to_the_worst_rounding_is_met() {
        let robot = robot();
        let table = planned(&robot, "forward");
        let enc = encode(&robot, &table, ValueUnit::PwmMicroseconds).unwrap();
        // The table's own worst frame, as `fit` measures it: a bound of
        // exactly that is met (an error is refused only beyond the bound).
        let mut worst_mm = 0.0_f64;
        for leg in LegId::ALL {
            for (f, v) in leg_values(&enc, leg).into_iter().enumerate() {
                worst_mm = worst_mm.max(fit(&robot, &enc, leg, f, v).foot_error_mm);
            }
        }
        approx::assert_abs_diff_eq!(worst_mm, 0.267_338_5, epsilon = 1e-7);
        let keys = select(&robot, &enc, worst_mm).unwrap_or_else(|e| panic!("{worst_mm}: {e}"));
        let counts = check_played(&robot, &enc, &keys, worst_mm);
        // A span that plays a frame exactly as far off as the bound fits
        // too: refusing it (`>=`) costs the front-left leg 2 more keyframes.
        assert_eq!(counts, [39, 42, 38, 38]);
    }

    #[test]
    fn a_bound_finer_than_the_rounding_names_the_first_frame_beyond_it() {
        let robot = robot();
        let table = planned(&robot, "forward");
        let enc = encode(&robot, &table, ValueUnit::PwmMicroseconds).unwrap();
        let bound = 0.02;
        let Err(KeyframeError::Quantisation {
            gait,
            frame,
            leg,
            error_mm,
            units,
            bound_mm,
        }) = select(&robot, &enc, bound)
        else {
            panic!("a 0.02 mm bound is finer than 1 µs");
        };
        assert_eq!(
            (gait.as_str(), units, bound_mm),
            ("forward", "pwm_us", bound)
        );
        let fine = leg_values(&enc, leg);
        approx::assert_abs_diff_eq!(
            error_mm,
            foot_error_mm(&robot, &enc, leg, frame, fine[frame]),
            epsilon = 1e-9
        );
        assert!(error_mm > bound);
        // No leg before it, and no frame of it before, is beyond the bound.
        for earlier in LegId::ALL.into_iter().take(leg.index()) {
            for (f, v) in leg_values(&enc, earlier).into_iter().enumerate() {
                assert!(foot_error_mm(&robot, &enc, earlier, f, v) <= bound);
            }
        }
        for (f, v) in fine.into_iter().enumerate().take(frame) {
            assert!(foot_error_mm(&robot, &enc, leg, f, v) <= bound);
        }
    }
}
