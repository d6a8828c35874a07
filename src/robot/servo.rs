//! Joint angle → servo pulse width, through each joint's calibration in the
//! robot file. A pulse outside the servo's range is an error, never a clamp.

use crate::robot::{LegId, ServoCalibration};
use crate::units::{Degrees, Radians, rad_to_deg};

/// A pulse width the servo does not accept.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error(
    "{joint} at {angle_deg:.3} deg needs a {pulse_us:.1} us pulse, outside its servo's range [{min_us}, {max_us}] us (channel {channel})"
)]
pub struct PulseOutOfRange {
    /// Joint name `L{i}{j}`.
    pub joint: String,
    /// PWM channel.
    pub channel: u8,
    /// The joint angle (°).
    pub angle_deg: Degrees,
    /// The pulse it would need (µs).
    pub pulse_us: f64,
    /// Shortest accepted pulse (µs).
    pub min_us: f64,
    /// Longest accepted pulse (µs).
    pub max_us: f64,
}

/// The exact (unrounded) pulse width (µs) for joint angle `q_rad`:
/// `centre_us + direction · us_per_deg · q_deg`.
pub fn pulse_exact_us(servo: &ServoCalibration, q_rad: Radians) -> f64 {
    servo.centre_us + f64::from(servo.direction) * servo.us_per_deg * rad_to_deg(q_rad)
}

/// The pulse width (whole µs, rounded to nearest) for joint `joint` (1..=3)
/// of `leg` at angle `q_rad`, or why the servo cannot take it.
pub fn pulse_us(
    servo: &ServoCalibration,
    leg: LegId,
    joint: usize,
    q_rad: Radians,
) -> Result<u16, PulseOutOfRange> {
    let exact = pulse_exact_us(servo, q_rad);
    let rounded = exact.round();
    let accepted = rounded >= servo.min_us && rounded <= servo.max_us;
    if !(accepted && (0.0..=65535.0).contains(&rounded)) {
        return Err(PulseOutOfRange {
            joint: leg.joint_name(joint),
            channel: servo.channel,
            angle_deg: rad_to_deg(q_rad),
            pulse_us: exact,
            min_us: servo.min_us,
            max_us: servo.max_us,
        });
    }
    Ok(rounded as u16)
}

/// The joint angle (rad) a pulse width commands: the inverse of
/// [`pulse_exact_us`].
pub fn angle_from_pulse_rad(servo: &ServoCalibration, pulse_us: f64) -> Radians {
    ((pulse_us - servo.centre_us) / (f64::from(servo.direction) * servo.us_per_deg)).to_radians()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn servo(direction: i8) -> ServoCalibration {
        ServoCalibration {
            channel: 3,
            centre_us: 1500.0,
            us_per_deg: 10.0,
            direction,
            min_us: 600.0,
            max_us: 2400.0,
        }
    }

    #[test]
    fn maps_through_the_calibration_both_directions() {
        assert_eq!(pulse_us(&servo(1), LegId::FrontLeft, 1, 0.0), Ok(1500));
        assert_eq!(
            pulse_us(&servo(1), LegId::FrontLeft, 1, 45f64.to_radians()),
            Ok(1950)
        );
        assert_eq!(
            pulse_us(&servo(-1), LegId::FrontLeft, 1, 45f64.to_radians()),
            Ok(1050)
        );
        assert_eq!(
            pulse_us(&servo(1), LegId::FrontLeft, 1, 12.34f64.to_radians()),
            Ok(1623)
        );
        let back = angle_from_pulse_rad(&servo(-1), 1050.0).to_degrees();
        assert!((back - 45.0).abs() < 1e-12);
    }

    #[test]
    fn out_of_range_is_an_error_naming_the_joint() {
        let e = pulse_us(&servo(1), LegId::BackRight, 2, 95f64.to_radians()).unwrap_err();
        assert_eq!(e.joint, "L42");
        assert!((e.pulse_us - 2450.0).abs() < 1e-9);
        assert_eq!(
            e.to_string(),
            "L42 at 95.000 deg needs a 2450.0 us pulse, outside its servo's range [600, 2400] us (channel 3)"
        );
        assert!(pulse_us(&servo(1), LegId::BackRight, 2, f64::NAN).is_err());
    }
}
