//! Keyframe playback: the one interpolation rule that every player of a
//! compact table (this crate, the C header's `spider_keyframe_value`, the
//! Arduino sketch) uses, so that all of them send identical pulses.
//!
//! A compact table stores, per leg, only some frames (its *keyframes*); the
//! first and the last frame of the cycle are always keyframes. A frame
//! between keyframes `a` and `b` (frame indices `a < f < b`, `b − a ≤ 255`)
//! plays, for each of the leg's three joints, [`interpolate`] of the two
//! keyframes' values (the table's integers) with the span's [`Shape`] and
//! bow. Every step is integer arithmetic with a stated rounding, so every
//! player computes the same value.

/// How a span between two keyframes moves from one to the other, in time:
/// the shapes of the planner's eases (docs/gaits.md#servo-timing), so that
/// a whole eased segment of a gait can be one span.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Shape {
    /// Constant speed: `w = u` (`u = t / s`, the fraction of the span's
    /// time).
    Linear,
    /// From rest at constant acceleration: `w = u²`.
    Accelerate,
    /// At constant deceleration to rest: `w = 1 − (1 − u)²`.
    Decelerate,
    /// Smoothstep, from rest to rest: `w = 3u² − 2u³`.
    Smooth,
    /// The planner's trapezoid with ramps of `r = m/10` of the time at each
    /// end (`m` = 1…5; 5 is a triangle; a shape built with another `m`
    /// plays as the nearer of 1 and 5): from rest at constant
    /// acceleration for `u < r`, constant speed `1/(1 − r)` to `u = 1 − r`,
    /// then to rest.
    Trapezoid(u8),
}

impl Shape {
    /// All shapes, by code.
    pub const ALL: [Shape; 9] = [
        Shape::Linear,
        Shape::Accelerate,
        Shape::Decelerate,
        Shape::Smooth,
        Shape::Trapezoid(1),
        Shape::Trapezoid(2),
        Shape::Trapezoid(3),
        Shape::Trapezoid(4),
        Shape::Trapezoid(5),
    ];

    /// The code a compact table stores (0–8).
    pub const fn code(self) -> u8 {
        match self {
            Shape::Linear => 0,
            Shape::Accelerate => 1,
            Shape::Decelerate => 2,
            Shape::Smooth => 3,
            Shape::Trapezoid(m) => 3 + m,
        }
    }

    /// The shape of a code, `None` for an unknown one.
    pub const fn from_code(code: u8) -> Option<Shape> {
        match code {
            0 => Some(Shape::Linear),
            1 => Some(Shape::Accelerate),
            2 => Some(Shape::Decelerate),
            3 => Some(Shape::Smooth),
            4..=8 => Some(Shape::Trapezoid(code - 3)),
            _ => None,
        }
    }

    /// `(numerator, denominator)` of the fraction `w` of the way at step
    /// `t` of `span` (`0 < t < span`), both exact integers.
    const fn weight(self, t: u64, s: u64) -> (u64, u64) {
        match self {
            Shape::Linear => (t, s),
            Shape::Accelerate => (t * t, s * s),
            Shape::Decelerate => (t * (2 * s - t), s * s),
            Shape::Smooth => (t * t * (3 * s - 2 * t), s * s * s),
            Shape::Trapezoid(m) => {
                // r = m/10; the common denominator 2·m·(10 − m)·s².
                let m = if m < 1 {
                    1
                } else if m > 5 {
                    5
                } else {
                    m as u64
                };
                let d = 2 * m * (10 - m) * s * s;
                if 10 * t < m * s {
                    (100 * t * t, d)
                } else if 10 * t <= (10 - m) * s {
                    ((20 * t - m * s) * m * s, d)
                } else {
                    (d - 100 * (s - t) * (s - t), d)
                }
            }
        }
    }
}

/// The fixed-point `1.0` of a span's weight: a weight `w` is stored as
/// `w · 65536`.
pub const WEIGHT_ONE: u32 = 1 << 16;

/// The fraction of the way `shape` has gone at step `t` of `span`, as
/// `round(w · 65536)` (halves up), exactly in integers: `0` at `t = 0`,
/// [`WEIGHT_ONE`] at `t ≥ span` (and for `span = 0`).
pub const fn weight(shape: Shape, t: u8, span: u8) -> u32 {
    if t >= span {
        return WEIGHT_ONE;
    }
    let (wn, wd) = shape.weight(t as u64, span as u64);
    ((2 * wn * WEIGHT_ONE as u64 + wd) / (2 * wd)) as u32
}

/// `n / d` rounded to the nearest integer, halves away from zero (`d > 0`).
const fn div_round(n: i64, d: i64) -> i64 {
    let q = (n.unsigned_abs() + (d as u64) / 2) / d as u64;
    if n < 0 { -(q as i64) } else { q as i64 }
}

/// The value at step `t` of `span` from `from` to `to` along `shape`, with
/// the span's `bow`: with `w = weight(shape, t, span)` (65536 = 1),
///
/// ```text
/// v = from + round((to − from) · w / 65536) + round(bow · 4·w·(65536 − w) / 2³²)
/// ```
///
/// each division rounding halves away from zero, in 64-bit integers. The
/// bow is how far the middle of the span (`w = ½`) lies off the straight
/// line between its ends: joint angles along a straight foot path are
/// curves. `v = from` at `t = 0` and `to` at `t = span`.
pub const fn interpolate(shape: Shape, from: i32, to: i32, bow: i32, t: u8, span: u8) -> i32 {
    let w = weight(shape, t, span) as i64;
    let one = WEIGHT_ONE as i64;
    let line = div_round((to as i64 - from as i64) * w, one);
    let hump = 4 * w * (one - w);
    // Saturating: no overflow (and no panic) whatever a corrupt table holds.
    let arc = div_round((bow as i64).saturating_mul(hump), one * one);
    (from as i64 + line + arc) as i32
}

/// [`interpolate`] along a straight line ([`Shape::Linear`], no bow).
pub const fn lerp(from: i32, to: i32, t: u8, span: u8) -> i32 {
    interpolate(Shape::Linear, from, to, 0, t, span)
}

#[cfg(test)]
mod tests {
    use super::{Shape, WEIGHT_ONE, lerp, weight};

    #[test]
    fn a_trapezoid_outside_one_to_five_plays_as_the_nearer_end() {
        for span in 1..=40u8 {
            for t in 0..=span {
                let w = |m| weight(Shape::Trapezoid(m), t, span);
                assert_eq!(w(0), w(1), "{t}/{span}");
                for m in [6, 9, 255] {
                    assert_eq!(w(m), w(5), "m = {m}, {t}/{span}");
                }
            }
        }
        // The triangle: half way at half the time.
        assert_eq!(weight(Shape::Trapezoid(9), 5, 10), WEIGHT_ONE / 2);
    }

    #[test]
    fn lerp_hits_both_ends_and_rounds_halves_away_from_zero() {
        assert_eq!(lerp(1000, 2000, 0, 7), 1000);
        assert_eq!(lerp(1000, 2000, 7, 7), 2000);
        assert_eq!(lerp(0, 1, 1, 2), 1);
        assert_eq!(lerp(0, -1, 1, 2), -1);
        assert_eq!(lerp(0, 3, 1, 2), 2);
        assert_eq!(lerp(0, -3, 1, 2), -2);
        assert_eq!(lerp(10, 13, 1, 3), 11);
        assert_eq!(lerp(5, 5, 3, 9), 5);
        // A span of no steps is already at its end.
        assert_eq!(lerp(7, 9, 0, 0), 9);
        assert_eq!(lerp(100, 3000, 255, 255), 3000);
        assert_eq!(lerp(-18000, 18000, 254, 255), 17859);
        assert_eq!(lerp(-18000, 18000, 1, 2), 0);
    }

    #[test]
    fn lerp_is_the_nearest_integer_to_the_exact_line() {
        for from in [-40, -3, 0, 2, 1500] {
            for to in [-41, -1, 0, 5, 1499, 1777] {
                for span in 1..12u8 {
                    for t in 0..=span {
                        let exact =
                            f64::from(from) + f64::from(to - from) * f64::from(t) / f64::from(span);
                        let got = lerp(from, to, t, span);
                        // The weight's own rounding: at most 1/131072 of the way.
                        let slack = f64::from((to - from).abs()) / 131_072.0;
                        assert!(
                            (f64::from(got) - exact).abs() <= 0.5 + slack,
                            "{from} {to} {t}/{span}: {got} vs {exact}"
                        );
                    }
                }
            }
        }
    }
}
