//! What a simulated run measured (docs/physics.md#report): per cycle, per
//! swing, per joint, and the contacts that should not happen. Collected
//! step by step by [`Recorder`]; lengths in mm, angles in degrees.

use serde::Serialize;

use super::engine::State;
use crate::spider_table::{JOINTS, Phase};

/// One cycle of the gait as the simulated robot walked it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CycleMetrics {
    /// 1, 2, …
    pub cycle: u32,
    /// Body displacement along the commanded direction (mm).
    pub advance_mm: f64,
    /// Advance over the planned stride.
    pub stride_ratio: f64,
    /// Body displacement across the commanded direction (mm; to the left
    /// positive).
    pub drift_mm: f64,
    /// Change of heading over the cycle (°; counter-clockwise positive).
    pub yaw_drift_deg: f64,
    /// For a turning gait: the heading change over the planned turn.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub turn_ratio: Option<f64>,
    /// Largest |roll| (°).
    pub max_roll_deg: f64,
    /// Largest |pitch| (°).
    pub max_pitch_deg: f64,
    /// Lowest height of the base link origin above the floor (mm).
    pub min_body_height_mm: f64,
}

/// One swing of one foot: its carry phase, from lift to place.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SwingMetrics {
    /// The cycle (1, 2, …).
    pub cycle: u32,
    /// The swinging leg (1–4).
    pub leg: u8,
    /// Lowest gap between the foot sphere and the floor during the carry
    /// (mm; ≤ 0 when it touched).
    pub min_clearance_mm: f64,
    /// Gap at the middle of the carry (mm).
    pub mid_clearance_mm: f64,
    /// The engine saw the foot touch the floor during the carry.
    pub touched: bool,
}

/// One joint over the played time.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct JointMetrics {
    /// `L{i}{j}`.
    pub joint: String,
    /// Largest |table angle − joint angle| (°).
    pub max_tracking_error_deg: f64,
    /// Largest |servo setpoint − joint angle| (°): the sag under load.
    pub max_sag_deg: f64,
    /// Largest |torque| (N·m).
    pub peak_torque_nm: f64,
    /// The servo's stall torque (N·m).
    pub stall_torque_nm: f64,
    /// |torque| holding the start pose, at the end of the settling time
    /// (N·m).
    pub standing_torque_nm: f64,
    /// Share of the played time at the torque limit.
    pub saturated_fraction: f64,
}

/// A link other than a foot that touched the floor.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct OtherContact {
    /// URDF link name (`base_link`, `leg2_femur`, …).
    pub link: String,
    /// First touch (s from the start of play).
    pub first_s: f64,
    /// Time in contact (ms).
    pub duration_ms: f64,
}

/// Everything measured.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Metrics {
    /// Base height after settling in the start pose (mm).
    pub settled_height_mm: f64,
    /// The base height of the rigid start pose, feet on the floor (mm).
    pub rigid_height_mm: f64,
    /// Per cycle.
    pub cycles: Vec<CycleMetrics>,
    /// Per swing, in order.
    pub swings: Vec<SwingMetrics>,
    /// Per joint, L11 … L43.
    pub joints: Vec<JointMetrics>,
    /// Contacts of the body or a leg link other than the foot.
    pub other_contacts: Vec<OtherContact>,
}

/// One sample of the time series (every [`super::SAMPLE_PERIOD_S`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Sample {
    /// Time from the start of play (s).
    pub t_s: f64,
    /// Base origin (mm, world).
    pub body_mm: [f64; 3],
    /// Roll, pitch, yaw (°).
    pub roll_pitch_yaw_deg: [f64; 3],
    /// Gap between each foot sphere and the floor (mm), legs 1..4.
    pub clearance_mm: [f64; 4],
    /// Torque of each joint L11 … L43 (N·m).
    pub torque_nm: [f64; JOINTS],
}

/// Where the table is at one step of play.
#[derive(Debug, Clone, Copy)]
pub struct At {
    /// The cycle (1, 2, …).
    pub cycle: u32,
    /// The frame of the cycle.
    pub frame: usize,
    /// Its phase.
    pub phase: Option<Phase>,
    /// Its swinging leg (0: none).
    pub swing_leg: u8,
    /// The carry frames of this swing: (first, last) frame index.
    pub carry: Option<(usize, usize)>,
}

/// Accumulates [`Metrics`] step by step.
pub struct Recorder {
    dt_s: f64,
    stride_mm: f64,
    /// Commanded direction in the world (unit, xy).
    dir_world: [f64; 2],
    /// The planned turn per cycle (°; 0 for a straight gait).
    pub(crate) turn_deg: f64,
    foot_radius_mm: f64,
    stall_nm: [f64; JOINTS],
    cycle_start: Option<([f64; 2], f64)>,
    cycles: Vec<CycleMetrics>,
    swings: Vec<SwingMetrics>,
    open_swing: Option<(u32, u8)>,
    tracking: [f64; JOINTS],
    sag: [f64; JOINTS],
    peak: [f64; JOINTS],
    saturated_steps: [u64; JOINTS],
    played_steps: u64,
    others: Vec<OtherContact>,
    pub(crate) standing_nm: [f64; JOINTS],
    pub(crate) settled_height_mm: f64,
}

/// The joint name of index `k` (0..12).
pub fn joint_name(k: usize) -> String {
    format!("L{}{}", k / 3 + 1, k % 3 + 1)
}

impl Recorder {
    /// A recorder for a table of stride `stride_mm` walking `dir_world`.
    pub fn new(
        dt_s: f64,
        stride_mm: f64,
        dir_world: [f64; 2],
        foot_radius_mm: f64,
        stall_nm: [f64; JOINTS],
    ) -> Recorder {
        Recorder {
            dt_s,
            stride_mm,
            dir_world,
            turn_deg: 0.0,
            foot_radius_mm,
            stall_nm,
            cycle_start: None,
            cycles: Vec::new(),
            swings: Vec::new(),
            open_swing: None,
            tracking: [0.0; JOINTS],
            sag: [0.0; JOINTS],
            peak: [0.0; JOINTS],
            saturated_steps: [0; JOINTS],
            played_steps: 0,
            others: Vec::new(),
            standing_nm: [0.0; JOINTS],
            settled_height_mm: 0.0,
        }
    }

    /// The gap between foot `i`'s sphere and the floor (mm).
    pub fn clearance_mm(&self, s: &State, i: usize) -> f64 {
        s.feet_m[i][2] * 1000.0 - self.foot_radius_mm
    }

    /// Starts cycle `cycle` at state `s`.
    pub fn begin_cycle(&mut self, cycle: u32, s: &State) {
        self.end_cycle(s);
        self.cycle_start = Some(([s.base_m[0], s.base_m[1]], s.roll_pitch_yaw_rad[2]));
        self.cycles.push(CycleMetrics {
            cycle,
            advance_mm: 0.0,
            stride_ratio: 0.0,
            drift_mm: 0.0,
            yaw_drift_deg: 0.0,
            turn_ratio: None,
            max_roll_deg: 0.0,
            max_pitch_deg: 0.0,
            min_body_height_mm: f64::INFINITY,
        });
    }

    /// Closes the open cycle at state `s`.
    pub fn end_cycle(&mut self, s: &State) {
        let (Some((p0, yaw0)), Some(c)) = (self.cycle_start.take(), self.cycles.last_mut()) else {
            return;
        };
        let d = [
            (s.base_m[0] - p0[0]) * 1000.0,
            (s.base_m[1] - p0[1]) * 1000.0,
        ];
        let [ux, uy] = self.dir_world;
        c.advance_mm = d[0] * ux + d[1] * uy;
        c.drift_mm = -d[0] * uy + d[1] * ux;
        c.stride_ratio = c.advance_mm / self.stride_mm;
        let dy = s.roll_pitch_yaw_rad[2] - yaw0;
        c.yaw_drift_deg = dy.sin().atan2(dy.cos()).to_degrees();
        if self.turn_deg != 0.0 {
            c.turn_ratio = Some(c.yaw_drift_deg / self.turn_deg);
        }
    }

    /// One played step: `s` after the step, `at` where the table is, the
    /// table's command, the servo setpoints, the torques exerted and
    /// which servos are at their limit.
    #[allow(clippy::too_many_arguments)]
    pub fn step(
        &mut self,
        t_s: f64,
        s: &State,
        at: &At,
        command_rad: &[f64; JOINTS],
        setpoint_rad: &[f64; JOINTS],
        torque_nm: &[f64; JOINTS],
        saturated: &[bool; JOINTS],
        others: &[&str],
    ) {
        self.played_steps += 1;
        if let Some(c) = self.cycles.last_mut() {
            let [roll, pitch, _] = s.roll_pitch_yaw_rad;
            c.max_roll_deg = c.max_roll_deg.max(roll.to_degrees().abs());
            c.max_pitch_deg = c.max_pitch_deg.max(pitch.to_degrees().abs());
            c.min_body_height_mm = c.min_body_height_mm.min(s.base_m[2] * 1000.0);
        }
        for k in 0..JOINTS {
            let e = (command_rad[k] - s.q_rad[k]).to_degrees().abs();
            self.tracking[k] = self.tracking[k].max(e);
            let g = (setpoint_rad[k] - s.q_rad[k]).to_degrees().abs();
            self.sag[k] = self.sag[k].max(g);
            self.peak[k] = self.peak[k].max(torque_nm[k].abs());
            if saturated[k] {
                self.saturated_steps[k] += 1;
            }
        }
        // Swings: the carry frames of each swing leg.
        let carrying = matches!(at.phase, Some(Phase::Carry)) && at.swing_leg > 0;
        let key = (at.cycle, at.swing_leg);
        if carrying {
            let i = usize::from(at.swing_leg - 1);
            let gap = self.clearance_mm(s, i);
            if self.open_swing != Some(key) {
                self.open_swing = Some(key);
                self.swings.push(SwingMetrics {
                    cycle: at.cycle,
                    leg: at.swing_leg,
                    min_clearance_mm: gap,
                    mid_clearance_mm: gap,
                    touched: false,
                });
            }
            if let Some(w) = self.swings.last_mut() {
                w.min_clearance_mm = w.min_clearance_mm.min(gap);
                w.touched |= s.foot_contact[i];
                if let Some((first, last)) = at.carry
                    && at.frame == (first + last) / 2
                {
                    w.mid_clearance_mm = gap;
                }
            }
        } else {
            self.open_swing = None;
        }
        for link in others {
            match self.others.iter_mut().find(|o| o.link == *link) {
                Some(o) => o.duration_ms += self.dt_s * 1000.0,
                None => self.others.push(OtherContact {
                    link: (*link).to_string(),
                    first_s: t_s,
                    duration_ms: self.dt_s * 1000.0,
                }),
            }
        }
    }

    /// The metrics, the run over at state `s`.
    pub fn finish(mut self, s: &State, rigid_height_mm: f64) -> Metrics {
        self.end_cycle(s);
        let played = self.played_steps.max(1) as f64;
        Metrics {
            settled_height_mm: self.settled_height_mm,
            rigid_height_mm,
            cycles: self.cycles,
            swings: self.swings,
            joints: (0..JOINTS)
                .map(|k| JointMetrics {
                    joint: joint_name(k),
                    max_tracking_error_deg: self.tracking[k],
                    max_sag_deg: self.sag[k],
                    peak_torque_nm: self.peak[k],
                    stall_torque_nm: self.stall_nm[k],
                    standing_torque_nm: self.standing_nm[k],
                    saturated_fraction: self.saturated_steps[k] as f64 / played,
                })
                .collect(),
            other_contacts: self.others,
        }
    }
}
