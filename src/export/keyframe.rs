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
