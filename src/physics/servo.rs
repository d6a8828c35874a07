//! The servo model of `spider-run physics` (docs/physics.md#servo-model):
//! a hobby servo is a position loop whose setpoint is the last pulse it
//! received. Its horn turns towards that setpoint at no more than its speed
//! limit, and the motor pushes with a torque proportional to the position
//! and speed errors, up to its stall torque.
//!
//! Pure arithmetic, no engine: the engine gets the setpoint, its speed, the
//! stiffness, the damping and the torque bound of each joint's motor.

use crate::robot::{Leg, ServoDynamics};

/// One joint's servo in SI units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ServoModel {
    /// The most torque the servo exerts (N·m).
    pub stall_torque_nm: f64,
    /// Torque per radian of position error (N·m/rad).
    pub stiffness_nm_per_rad: f64,
    /// Torque per rad/s of speed error (N·m·s/rad).
    pub damping_nm_s_per_rad: f64,
    /// The fastest the setpoint moves (rad/s).
    pub max_speed_rad_s: f64,
}

impl ServoModel {
    /// The model of joint `j` (0 coxa, 1 femur, 2 tibia) of `leg`, from the
    /// robot file's dynamics and speed limit.
    pub fn of_joint(leg: &Leg, j: usize) -> ServoModel {
        let d: ServoDynamics = leg.dynamics[j];
        let per_rad = 180.0 / std::f64::consts::PI;
        ServoModel {
            stall_torque_nm: d.stall_torque_nm,
            stiffness_nm_per_rad: d.stiffness_nm_per_deg * per_rad,
            damping_nm_s_per_rad: d.damping_nm_s_per_deg * per_rad,
            max_speed_rad_s: leg.max_speed_deg_s[j].to_radians(),
        }
    }

    /// How close one explicit step of `dt_s` on a joint of inertia
    /// `inertia_kg_m2` comes to the instability of the servo's spring and
    /// damper: `(k·dt²/I + 2·c·dt/I) / 4`. A spring–damper stepped
    /// semi-implicitly (the speed first, then the angle with the new speed)
    /// diverges at 1 and above (docs/physics.md#servo-model).
    pub fn step_ratio(&self, inertia_kg_m2: f64, dt_s: f64) -> f64 {
        (self.stiffness_nm_per_rad * dt_s * dt_s + 2.0 * self.damping_nm_s_per_rad * dt_s)
            / (4.0 * inertia_kg_m2)
    }

    /// The setpoint after `dt_s` of moving from `setpoint_rad` towards
    /// `command_rad` at the speed limit, and the speed it moved at (rad/s).
    pub fn advance(&self, setpoint_rad: f64, command_rad: f64, dt_s: f64) -> (f64, f64) {
        let reach = self.max_speed_rad_s * dt_s;
        let step = (command_rad - setpoint_rad).clamp(-reach, reach);
        (setpoint_rad + step, step / dt_s)
    }

    /// The torque the motor asks for (N·m), before the stall bound.
    pub fn demanded_torque_nm(
        &self,
        setpoint_rad: f64,
        setpoint_speed_rad_s: f64,
        q_rad: f64,
        qd_rad_s: f64,
    ) -> f64 {
        self.stiffness_nm_per_rad * (setpoint_rad - q_rad)
            + self.damping_nm_s_per_rad * (setpoint_speed_rad_s - qd_rad_s)
    }

    /// The torque the motor exerts (N·m): the demand, bounded by the stall
    /// torque.
    pub fn torque_nm(&self, demanded_nm: f64) -> f64 {
        demanded_nm.clamp(-self.stall_torque_nm, self.stall_torque_nm)
    }

    /// True when a demand is at or beyond the stall torque: the servo is
    /// saturated.
    pub fn saturated(&self, demanded_nm: f64) -> bool {
        demanded_nm.abs() >= self.stall_torque_nm
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn servo() -> ServoModel {
        ServoModel {
            stall_torque_nm: 1.1,
            stiffness_nm_per_rad: 10.0,
            damping_nm_s_per_rad: 0.1,
            max_speed_rad_s: 300f64.to_radians(),
        }
    }

    /// The largest |angle| over `steps` of a free spring–damper of inertia
    /// `i` stepped as the engine steps it: the torque from the state at the
    /// start of the step, the speed first, then the angle with the new speed.
    fn free_oscillation(s: &ServoModel, i: f64, dt: f64, steps: usize) -> f64 {
        let (mut q, mut qd, mut worst) = (1.0f64, 1.0f64, 0.0f64);
        for _ in 0..steps {
            let torque = -s.stiffness_nm_per_rad * q - s.damping_nm_s_per_rad * qd;
            qd += torque / i * dt;
            q += qd * dt;
            worst = worst.max(q.abs());
        }
        worst
    }

    #[test]
    fn the_step_ratio_is_one_where_the_explicit_servo_starts_to_diverge() {
        let i = 5e-4;
        for (k, c) in [(10.0, 0.1), (100.0, 0.97), (1000.0, 0.0), (0.0, 1.0)] {
            let s = ServoModel {
                stiffness_nm_per_rad: k,
                damping_nm_s_per_rad: c,
                ..servo()
            };
            // The step at which the ratio is exactly 1 (positive root).
            let dt1 = if k > 0.0 {
                (-c + (c * c + 4.0 * k * i).sqrt()) / k
            } else {
                2.0 * i / c
            };
            assert!((s.step_ratio(i, dt1) - 1.0).abs() < 1e-12, "k {k} c {c}");
            let stable = free_oscillation(&s, i, 0.98 * dt1, 20_000);
            let unstable = free_oscillation(&s, i, 1.02 * dt1, 20_000);
            // Bounded (an undamped one swings up to 1/sqrt(1 − ratio) of its
            // start, 5 at this step), against growing without bound.
            assert!(stable < 10.0, "k {k} c {c}: {stable}");
            assert!(unstable > 1e3, "k {k} c {c}: {unstable}");
        }
    }

    #[test]
    fn the_setpoint_moves_at_the_speed_limit_and_stops_on_the_command() {
        let s = servo();
        let (sp, v) = s.advance(0.0, 1.0, 0.001);
        assert!((sp - 300f64.to_radians() * 0.001).abs() < 1e-15);
        assert!((v - 300f64.to_radians()).abs() < 1e-9);
        let (sp, v) = s.advance(0.0, -1.0, 0.001);
        assert!((sp + 300f64.to_radians() * 0.001).abs() < 1e-15);
        assert!((v + 300f64.to_radians()).abs() < 1e-9);
        // Within one step of the command: lands on it.
        let (sp, v) = s.advance(0.999_9, 1.0, 0.001);
        assert_eq!(sp, 1.0);
        assert!((v - 0.1).abs() < 1e-9);
        // 60 deg at 300 deg/s: 0.2 s.
        let mut sp = 0.0;
        let mut steps = 0;
        while sp < 60f64.to_radians() {
            sp = s.advance(sp, 60f64.to_radians(), 0.001).0;
            steps += 1;
        }
        assert_eq!(steps, 200);
    }

    #[test]
    fn torque_is_stiffness_and_damping_bounded_by_stall() {
        let s = servo();
        assert!((s.demanded_torque_nm(0.05, 0.0, 0.0, 0.0) - 0.5).abs() < 1e-12);
        assert!((s.demanded_torque_nm(0.0, 1.0, 0.0, 0.0) - 0.1).abs() < 1e-12);
        assert!((s.demanded_torque_nm(0.0, 0.0, 0.0, 1.0) + 0.1).abs() < 1e-12);
        assert!((s.demanded_torque_nm(0.0, 0.0, 0.05, 0.0) + 0.5).abs() < 1e-12);
        assert_eq!(s.torque_nm(0.5), 0.5);
        assert_eq!(s.torque_nm(2.0), 1.1);
        assert_eq!(s.torque_nm(-2.0), -1.1);
        assert!(!s.saturated(1.0999));
        assert!(s.saturated(1.1));
        assert!(s.saturated(-1.2));
    }

    #[test]
    fn the_robot_file_units_convert_to_si() {
        let robot = crate::test_support::shipped_robot();
        let m = ServoModel::of_joint(&robot.legs[0], 1);
        assert_eq!(m.stall_torque_nm, 1.1);
        assert!((m.stiffness_nm_per_rad - 0.1745 * 180.0 / std::f64::consts::PI).abs() < 1e-12);
        assert!((m.damping_nm_s_per_rad - 0.0017 * 180.0 / std::f64::consts::PI).abs() < 1e-12);
        assert!((m.max_speed_rad_s - 300f64.to_radians()).abs() < 1e-12);
    }
}
