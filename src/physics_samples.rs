//! The columns of `GAIT-physics.csv`, the time series `spider-run physics
//! --out` writes (docs/physics.md#files): one place for the writer
//! (`physics::samples_csv`, behind the `physics` feature) and the report's
//! reader (`report::physics`), which is built without the simulator.

/// The first seven columns, in order: time from the start of play (s),
/// the body origin (world, mm) and its roll, pitch and yaw (°).
pub const BODY_COLUMNS: [&str; 7] = [
    "t_s",
    "body_x_mm",
    "body_y_mm",
    "body_z_mm",
    "roll_deg",
    "pitch_deg",
    "yaw_deg",
];

/// Leg `i`'s (1–4) foot clearance column.
pub fn clearance_column(leg: usize) -> String {
    format!("clearance_leg{leg}_mm")
}

/// A joint's torque column (`torque_L11_nm` …).
pub fn torque_column(joint_name: &str) -> String {
    format!("torque_{joint_name}_nm")
}

/// The joint name of a torque column, if it is one.
pub fn torque_joint(column: &str) -> Option<&str> {
    column.strip_prefix("torque_")?.strip_suffix("_nm")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn torque_columns_round_trip() {
        assert_eq!(torque_column("L23"), "torque_L23_nm");
        assert_eq!(torque_joint(&torque_column("L23")), Some("L23"));
        assert_eq!(torque_joint("clearance_leg1_mm"), None);
        assert_eq!(clearance_column(4), "clearance_leg4_mm");
    }
}
