//! What "it walks" means (docs/physics.md#criteria): the thresholds a
//! simulated run must meet, and the verdict that names each miss.

use serde::Serialize;

use super::metrics::Metrics;

/// The thresholds. Defaults: the and docs/physics.md's.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Criteria {
    /// Advance per cycle along the commanded direction, as a share of the
    /// planned stride: lowest accepted.
    pub min_stride_ratio: f64,
    /// Highest accepted.
    pub max_stride_ratio: f64,
    /// Heading change per cycle of a turning gait, as a share of the
    /// planned turn: lowest accepted.
    pub min_turn_ratio: f64,
    /// Highest accepted.
    pub max_turn_ratio: f64,
    /// Sideways drift as a share of the distance travelled, highest
    /// accepted.
    pub max_drift_ratio: f64,
    /// Roll or pitch (°), highest accepted.
    pub max_tilt_deg: f64,
    /// Share of the played time any joint may spend at its torque limit.
    pub max_saturated_fraction: f64,
}

impl Default for Criteria {
    fn default() -> Criteria {
        Criteria {
            min_stride_ratio: 0.9,
            max_stride_ratio: 1.1,
            min_turn_ratio: 0.9,
            max_turn_ratio: 1.1,
            max_drift_ratio: 0.05,
            max_tilt_deg: 5.0,
            max_saturated_fraction: 0.01,
        }
    }
}

/// One criterion a run missed, in words.
pub type Miss = String;

/// Every criterion `m` misses, in a fixed order: stride, drift, tilt,
/// swings, other contacts, torque. Empty: the gait walks.
pub fn misses(c: &Criteria, m: &Metrics) -> Vec<Miss> {
    let mut out = Vec::new();
    for cy in &m.cycles {
        if let Some(turn) = cy.turn_ratio {
            // A turning gait is judged by its turn: its advance along the
            // first heading says nothing (none at all turning in place).
            if !(c.min_turn_ratio..=c.max_turn_ratio).contains(&turn) {
                out.push(format!(
                    "cycle {}: turned {:.1} deg, {:.3} of the planned turn (accepted {:.2} to {:.2})",
                    cy.cycle, cy.yaw_drift_deg, turn, c.min_turn_ratio, c.max_turn_ratio
                ));
            }
        } else if !(c.min_stride_ratio..=c.max_stride_ratio).contains(&cy.stride_ratio) {
            out.push(format!(
                "cycle {}: advanced {:.1} mm, {:.3} of the planned stride (accepted {:.2} to {:.2})",
                cy.cycle, cy.advance_mm, cy.stride_ratio, c.min_stride_ratio, c.max_stride_ratio
            ));
        }
        let travelled = cy.advance_mm.hypot(cy.drift_mm);
        if cy.turn_ratio.is_none() && cy.drift_mm.abs() > c.max_drift_ratio * travelled {
            out.push(format!(
                "cycle {}: drifted {:.1} mm sideways, {:.1} % of the {:.1} mm travelled (accepted {:.1} %)",
                cy.cycle,
                cy.drift_mm,
                100.0 * cy.drift_mm.abs() / travelled.max(f64::MIN_POSITIVE),
                travelled,
                100.0 * c.max_drift_ratio
            ));
        }
        let tilt = cy.max_roll_deg.max(cy.max_pitch_deg);
        if tilt >= c.max_tilt_deg {
            out.push(format!(
                "cycle {}: tilted {:.2} deg (roll {:.2}, pitch {:.2}; accepted under {:.1})",
                cy.cycle, tilt, cy.max_roll_deg, cy.max_pitch_deg, c.max_tilt_deg
            ));
        }
    }
    for s in m.swings.iter().filter(|s| s.touched) {
        out.push(format!(
            "cycle {}: the swing foot of Leg{} touched the floor during its carry (lowest {:.1} mm)",
            s.cycle, s.leg, s.min_clearance_mm
        ));
    }
    for o in &m.other_contacts {
        out.push(format!(
            "{} touched the floor ({:.0} ms in all, first at {:.3} s)",
            o.link, o.duration_ms, o.first_s
        ));
    }
    for j in &m.joints {
        if j.saturated_fraction > c.max_saturated_fraction {
            out.push(format!(
                "{} at its torque limit ({:.2} N*m) {:.1} % of the time (accepted {:.1} %)",
                j.joint,
                j.stall_torque_nm,
                100.0 * j.saturated_fraction,
                100.0 * c.max_saturated_fraction
            ));
        }
    }
    out
}
