//! The data behind every chart, taken from the gait table only (no
//! kinematics is recomputed here). The drawing code plots exactly these
//! series, and tests compare them with the table.

use nalgebra::Vector3;

use crate::robot::LegId;
use crate::table::{GaitTable, Phase};
use crate::units::rad_to_deg;

/// Joint angles (°) of `leg` against the walking-sequence step (the frame
/// index): one series per joint, `L{i}1`, `L{i}2`, `L{i}3`. Frames without
/// angles are left out.
pub fn joint_angles_deg(table: &GaitTable, leg: LegId) -> [Vec<(f64, f64)>; 3] {
    let mut out: [Vec<(f64, f64)>; 3] = Default::default();
    for f in &table.frames {
        if let Some(q) = f.joints_rad[leg.index()] {
            for (series, qj) in out.iter_mut().zip(q) {
                series.push((f.index as f64, rad_to_deg(qj)));
            }
        }
    }
    out
}

/// A run of consecutive frames in one phase: the phase marks along the x
/// axis of the joint charts.
#[derive(Debug, Clone, PartialEq)]
pub struct PhaseSpan {
    /// First frame.
    pub first: usize,
    /// Last frame.
    pub last: usize,
    /// `push`, `sway` or `swing` (lift, carry and place together).
    pub kind: &'static str,
    /// The swinging leg, for swings.
    pub leg: Option<LegId>,
}

/// The phases of the cycle as spans of frames (a swing's lift, carry and
/// place form one span).
pub fn phase_spans(table: &GaitTable) -> Vec<PhaseSpan> {
    let mut spans: Vec<PhaseSpan> = Vec::new();
    for f in &table.frames {
        let kind = match f.phase {
            Phase::Sway => "sway",
            Phase::Push => "push",
            Phase::Lift | Phase::Carry | Phase::Place => "swing",
        };
        match spans.last_mut() {
            Some(s) if s.kind == kind && s.leg == f.swing_leg && s.last + 1 == f.index => {
                s.last = f.index;
            }
            _ => spans.push(PhaseSpan {
                first: f.index,
                last: f.index,
                kind,
                leg: f.swing_leg,
            }),
        }
    }
    spans
}

/// The stability margin (mm) per frame.
pub fn margin_mm(table: &GaitTable) -> Vec<(f64, f64)> {
    table
        .frames
        .iter()
        .map(|f| (f.index as f64, f.stability_margin_mm))
        .collect()
}

/// Each foot's path over the cycle seen from above, body frame (x, y) mm.
pub fn foot_paths_top(table: &GaitTable) -> [Vec<(f64, f64)>; 4] {
    LegId::ALL.map(|leg| {
        table
            .frames
            .iter()
            .map(|f| {
                let p = f.feet_body_mm[leg.index()];
                (p.x, p.y)
            })
            .collect()
    })
}

/// One swing seen from the side: for the first leg of the swing order, the
/// foot's travel along the travel direction since lift-off (world frame,
/// mm) against its height above the ground (mm), from the frame before the
/// lift to the touch-down.
pub fn swing_side(table: &GaitTable) -> (LegId, Vec<(f64, f64)>) {
    let leg = table.swing_order[0];
    let i = leg.index();
    let d = Vector3::new(table.direction_body.x, table.direction_body.y, 0.0);
    let frames: Vec<usize> = (0..table.frames.len())
        .filter(|&k| !table.frames[k].stance[i])
        .collect();
    let Some(&first) = frames.first() else {
        return (leg, Vec::new());
    };
    let n = table.frames.len();
    let before = if first == 0 {
        table.point_cycles_on(&table.frames[n - 1].feet_world_mm[i], -1.0)
    } else {
        table.frames[first - 1].feet_world_mm[i]
    };
    // A turning gait's swing goes along the chord from lift-off to
    // touch-down.
    let d = match table.turn {
        None => d,
        Some(_) => {
            let last = frames.last().map_or(first, |&k| k);
            let chord = table.frames[last].feet_world_mm[i] - before;
            Vector3::new(chord.x, chord.y, 0.0)
                .try_normalize(1e-12)
                .unwrap_or(d)
        }
    };
    let mut out = vec![(0.0, before.z)];
    for k in frames {
        let p = table.frames[k].feet_world_mm[i];
        out.push(((p - before).dot(&d), p.z));
    }
    (leg, out)
}
