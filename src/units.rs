//! Units at the interfaces.
//!
//! Every interface of spider-kit (command line, YAML files, exported tables)
//! uses **millimetres** and **degrees**. Inside the library angles are held in
//! radians. The aliases below say which one a value is in; the helpers are the
//! only places that convert.

/// A length in millimetres.
pub type Millimetres = f64;
/// An angle in degrees (interfaces: CLI, YAML, exports).
pub type Degrees = f64;
/// An angle in radians (inside the library).
pub type Radians = f64;

/// Degrees to radians.
#[inline]
pub fn deg_to_rad(deg: Degrees) -> Radians {
    deg.to_radians()
}

/// Radians to degrees.
#[inline]
pub fn rad_to_deg(rad: Radians) -> Degrees {
    rad.to_degrees()
}

/// Wraps an angle into (-π, π].
///
/// Exact for inputs already in range (returns them unchanged), so angles that
/// need no wrapping keep every bit.
#[inline]
pub fn wrap_pi(angle: Radians) -> Radians {
    use std::f64::consts::{PI, TAU};
    if angle > PI || angle <= -PI {
        let w = angle - TAU * ((angle + PI) / TAU).floor();
        if w <= -PI { w + TAU } else { w }
    } else {
        angle
    }
}

/// `v` rounded to `decimals` places, with a rounded-away negative zero made
/// positive, so text output never shows `-0.000000`.
pub fn tidy(v: f64, decimals: i32) -> f64 {
    let scale = 10f64.powi(decimals);
    let r = (v * scale).round() / scale;
    if r == 0.0 { 0.0 } else { r }
}

/// The angle unit chosen for output.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum AngleUnit {
    /// Degrees (the default at every interface).
    #[default]
    Degrees,
    /// Radians.
    Radians,
}

impl AngleUnit {
    /// Converts an angle held in radians into this unit.
    #[inline]
    pub fn from_rad(self, rad: Radians) -> f64 {
        match self {
            AngleUnit::Degrees => rad_to_deg(rad),
            AngleUnit::Radians => rad,
        }
    }

    /// Converts an angle given in this unit into radians.
    #[inline]
    pub fn to_rad(self, value: f64) -> Radians {
        match self {
            AngleUnit::Degrees => deg_to_rad(value),
            AngleUnit::Radians => value,
        }
    }

    /// The short name used in headers and metadata: `deg` or `rad`.
    pub fn name(self) -> &'static str {
        match self {
            AngleUnit::Degrees => "deg",
            AngleUnit::Radians => "rad",
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn wrap_keeps_in_range_values_and_wraps_others() {
        assert_eq!(wrap_pi(1.0), 1.0);
        assert_eq!(wrap_pi(PI), PI);
        approx::assert_relative_eq!(wrap_pi(-PI), PI, epsilon = 1e-15);
        approx::assert_relative_eq!(wrap_pi(3.0 * PI / 2.0), -PI / 2.0, epsilon = 1e-15);
        approx::assert_relative_eq!(wrap_pi(-3.0 * PI / 2.0), PI / 2.0, epsilon = 1e-15);
        approx::assert_relative_eq!(wrap_pi(7.0 * PI), PI, epsilon = 1e-12);
    }
}
