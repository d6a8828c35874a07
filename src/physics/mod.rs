//! Does it really walk? `spider-run physics` (docs/physics.md): a table
//! played, exactly as the firmware plays it, on a rigid-body model of the
//! robot with servo-like joints, standing on a floor, and what came of it.
//!
//! - [`servo`]: the servo model (pure arithmetic);
//! - `engine`: the rigid-body world (the only user of rapier3d);
//! - [`metrics`]: what is measured, step by step;
//! - [`criteria`]: what "it walks" means, and the verdict.
//!
//! Playback is the documented player's (docs/controller.md): frame `f` of
//! cycle `c` is sent at `(c·n + f) · frame_period` and held until the next
//! one; there is no interpolation between frames. Each servo's setpoint
//! then moves towards the pulse's angle at the joint's speed limit.

mod engine;

pub mod criteria;
pub mod metrics;
pub mod servo;

use serde::Serialize;

pub use criteria::Criteria;
pub use engine::EngineError;
pub use metrics::{CycleMetrics, JointMetrics, Metrics, OtherContact, Sample, SwingMetrics};
pub use servo::ServoModel;

use crate::kinematics::fk;
use crate::robot::urdf::{FOOT_RADIUS_MM, knee_chain_inertia_kg_m2, to_urdf};
use crate::robot::{LegId, Robot, servo::angle_from_pulse_rad};
use crate::runtime::LoadedTable;
use crate::spider_table::{FrameRecord, JOINTS, Phase};
use engine::Engine;
use metrics::{At, Recorder};

/// Period of the time series kept for plots and CSV (s).
pub const SAMPLE_PERIOD_S: f64 = 0.01;

/// A table ready to play: what the firmware holds, turned back into joint
/// angles through the robot's servo calibration.
#[derive(Debug, Clone, PartialEq)]
pub struct PlayTable {
    /// The gait name.
    pub name: String,
    /// Time from one frame to the next (s).
    pub frame_period_s: f64,
    /// Per frame, the joint angles L11 … L43 the pulses command (rad).
    pub joints_rad: Vec<[f64; JOINTS]>,
    /// Per frame, phase, swing leg and planned body position.
    pub records: Vec<FrameRecord>,
    /// Planned body advance per cycle (mm).
    pub stride_mm: f64,
    /// Planned direction of travel in the body frame (unit, xy; +x for a
    /// turn in place).
    pub direction_body: [f64; 2],
    /// Planned turn per cycle (°, counter-clockwise positive; 0 for a
    /// straight gait).
    pub turn_deg: f64,
}

/// Why a table cannot be played.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PhysicsError {
    /// The table cannot be played on the robot model.
    #[error("{table}: {reason}")]
    Table {
        /// The gait name.
        table: String,
        /// What is wrong.
        reason: String,
    },
    /// The engine could not be built.
    #[error(transparent)]
    Engine(#[from] EngineError),
    /// The simulation left the finite numbers (an unstable model).
    #[error(
        "{table}: the simulation became unstable at {t_s:.3} s (non-finite state); try a smaller --time-step-ms"
    )]
    Unstable {
        /// The gait name.
        table: String,
        /// When (s from the start of play).
        t_s: f64,
    },
    /// The time step is too long for a joint's servo stiffness and
    /// damping: the explicit servo torques would oscillate or diverge.
    #[error(
        "--time-step-ms {time_step_ms} is too long for {joint}'s servo (stiffness {stiffness_nm_per_deg} N*m/deg, damping {damping_nm_s_per_deg} N*m*s/deg on {inertia_kg_m2:.2e} kg*m^2: step ratio {ratio:.3}, at most {max_ratio}); use --time-step-ms {suggested_ms:.3} or less"
    )]
    TimeStepTooLong {
        /// The joint, `L11` … `L43`.
        joint: String,
        /// The time step asked for (ms).
        time_step_ms: f64,
        /// The joint's servo stiffness (N·m/°).
        stiffness_nm_per_deg: f64,
        /// The joint's servo damping (N·m·s/°).
        damping_nm_s_per_deg: f64,
        /// The inertia bounding the step (kg·m²).
        inertia_kg_m2: f64,
        /// [`ServoModel::step_ratio`] at this step.
        ratio: f64,
        /// The largest ratio accepted.
        max_ratio: f64,
        /// The longest step within the bound (ms).
        suggested_ms: f64,
    },
}

/// The largest [`ServoModel::step_ratio`] a simulation accepts: an eighth of
/// the ratio at which the explicit servo diverges (docs/physics.md#servo-model).
pub const MAX_STEP_RATIO: f64 = 0.125;

/// Refuses a time step too long for any joint's servo: every joint is
/// bounded by its leg's knee chain, the smallest inertia a servo drives
/// ([`knee_chain_inertia_kg_m2`]).
pub fn check_time_step(robot: &Robot, dt_s: f64) -> Result<(), PhysicsError> {
    for leg in &robot.legs {
        let inertia = knee_chain_inertia_kg_m2(robot, leg);
        // The knee first: the inertia is its own.
        for j in [2, 1, 0] {
            let servo = ServoModel::of_joint(leg, j);
            let ratio = servo.step_ratio(inertia, dt_s);
            if ratio > MAX_STEP_RATIO {
                // The positive root of k·dt² + 2c·dt = 4·I·MAX_STEP_RATIO.
                let (k, c) = (servo.stiffness_nm_per_rad, servo.damping_nm_s_per_rad);
                let rhs = 4.0 * inertia * MAX_STEP_RATIO;
                let dt_max = if k > 0.0 {
                    (-c + (c * c + k * rhs).sqrt()) / k
                } else {
                    rhs / (2.0 * c)
                };
                let d = leg.dynamics[j];
                return Err(PhysicsError::TimeStepTooLong {
                    joint: format!("L{}{}", leg.id.number(), j + 1),
                    time_step_ms: dt_s * 1000.0,
                    stiffness_nm_per_deg: d.stiffness_nm_per_deg,
                    damping_nm_s_per_deg: d.damping_nm_s_per_deg,
                    inertia_kg_m2: inertia,
                    ratio,
                    max_ratio: MAX_STEP_RATIO,
                    suggested_ms: (dt_max * 1000.0 * 1000.0).floor() / 1000.0,
                });
            }
        }
    }
    Ok(())
}

impl PlayTable {
    /// The angles a loaded (validated) table's pulses command on `robot`.
    pub fn from_loaded(robot: &Robot, t: &LoadedTable) -> Result<PlayTable, PhysicsError> {
        let fail = |reason: String| PhysicsError::Table {
            table: t.name.clone(),
            reason,
        };
        if t.pulses_us.is_empty() || t.records.len() != t.pulses_us.len() {
            return Err(fail("the table has no frames with records to play".into()));
        }
        let joints_rad = t
            .pulses_us
            .iter()
            .map(|p| {
                std::array::from_fn(|k| {
                    let servo = &robot.legs[k / 3].servo[k % 3];
                    angle_from_pulse_rad(servo, f64::from(p[k]))
                })
            })
            .collect();
        let first = t.records[0].body_um;
        let last = t.records[t.records.len() - 1].body_um;
        let (dx, dy) = (
            f64::from(last[0]) - f64::from(first[0]),
            f64::from(last[1]) - f64::from(first[1]),
        );
        let norm = dx.hypot(dy);
        let turns = t.turn_urad != 0;
        if !turns && (norm <= 0.0 || t.stride_um == 0) {
            return Err(fail(
                "the table does not move the body (stride 0, no turn): nothing to walk".into(),
            ));
        }
        let direction_body = if norm > 0.0 && t.stride_um != 0 {
            [dx / norm, dy / norm]
        } else {
            [1.0, 0.0]
        };
        Ok(PlayTable {
            name: t.name.clone(),
            frame_period_s: f64::from(t.frame_period_us) * 1e-6,
            joints_rad,
            records: t.records.clone(),
            stride_mm: f64::from(t.stride_um) / 1000.0,
            direction_body,
            turn_deg: (f64::from(t.turn_urad) * 1e-6).to_degrees(),
        })
    }

    /// Time of one cycle (s).
    pub fn cycle_s(&self) -> f64 {
        self.frame_period_s * self.joints_rad.len() as f64
    }

    /// The cycle (from 1) and the frame played `t_s` after the start: each
    /// frame is held for one frame period, as the firmware holds it.
    pub fn frame_at(&self, t_s: f64) -> (u32, usize) {
        let n = self.joints_rad.len();
        let global = (t_s / self.frame_period_s + 1e-9).floor() as usize;
        ((global / n) as u32 + 1, global % n)
    }
}

/// How to simulate.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PhysicsOptions {
    /// The engine's time step (s).
    pub time_step_s: f64,
    /// Friction coefficient of feet and floor.
    pub friction: f64,
    /// Cycles to play.
    pub cycles: u32,
    /// Time the robot stands in the first frame's pose before play (s).
    pub settle_s: f64,
    /// What "it walks" means.
    pub criteria: Criteria,
}

impl Default for PhysicsOptions {
    fn default() -> PhysicsOptions {
        PhysicsOptions {
            time_step_s: 0.001,
            friction: 1.0,
            cycles: 2,
            settle_s: 1.0,
            criteria: Criteria::default(),
        }
    }
}

/// A simulated run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PhysicsRun {
    /// The gait.
    pub gait: String,
    /// Planned stride (mm).
    pub stride_mm: f64,
    /// Planned turn per cycle (°; 0 for a straight gait).
    #[serde(skip_serializing_if = "is_zero")]
    pub turn_deg: f64,
    /// Time of one cycle (s).
    pub cycle_s: f64,
    /// The options used.
    pub options: PhysicsOptions,
    /// What was measured.
    pub metrics: Metrics,
    /// The criteria missed, in words; empty when the gait walks.
    pub misses: Vec<String>,
    /// The time series (every [`SAMPLE_PERIOD_S`]), for plots and CSV.
    #[serde(skip)]
    pub samples: Vec<Sample>,
    /// The planned body path in the world, one point per frame played
    /// (mm, xy): the frame records' body positions, one stride on per
    /// cycle, from where the body stood when play began.
    #[serde(skip)]
    pub planned_body_mm: Vec<[f64; 2]>,
}

impl PhysicsRun {
    /// True when every criterion is met.
    pub fn walks(&self) -> bool {
        self.misses.is_empty()
    }
}

/// The carry frames `(first, last)` of the swing that frame `f` belongs
/// to, if `f` is a carry frame.
fn carry_span(records: &[FrameRecord], f: usize) -> Option<(usize, usize)> {
    let is_carry = |k: usize| {
        records[k].phase() == Some(Phase::Carry) && records[k].swing_leg == records[f].swing_leg
    };
    if !is_carry(f) {
        return None;
    }
    let mut first = f;
    while first > 0 && is_carry(first - 1) {
        first -= 1;
    }
    let mut last = f;
    while last + 1 < records.len() && is_carry(last + 1) {
        last += 1;
    }
    Some((first, last))
}

/// Plays `table` on `robot` for `opts.cycles` cycles after `opts.settle_s`
/// of standing in its first frame; `progress` gets the share done (0..1).
pub fn simulate(
    robot: &Robot,
    table: &PlayTable,
    opts: &PhysicsOptions,
    progress: &mut dyn FnMut(f64),
) -> Result<PhysicsRun, PhysicsError> {
    check_time_step(robot, opts.time_step_s)?;
    let n = table.joints_rad.len();
    let dt = opts.time_step_s;
    let servos: [ServoModel; JOINTS] =
        std::array::from_fn(|k| ServoModel::of_joint(&robot.legs[k / 3], k % 3));
    let (mut engine, rigid_height_mm) = start_engine(robot, table, opts)?;

    let s0 = engine.state();
    let yaw0 = s0.roll_pitch_yaw_rad[2];
    let dir_world = rotate_z(table.direction_body, yaw0);
    let stall = servos.map(|s| s.stall_torque_nm);
    let mut rec = Recorder::new(dt, table.stride_mm, dir_world, FOOT_RADIUS_MM, stall);
    rec.turn_deg = table.turn_deg;

    let settle_steps = (opts.settle_s / dt).round() as u64;
    let play_steps = (f64::from(opts.cycles) * table.cycle_s() / dt).round() as u64;
    let total = settle_steps + play_steps;
    let sample_every = ((SAMPLE_PERIOD_S / dt).round() as u64).max(1);
    let mut setpoint = table.joints_rad[0];
    let mut state = s0;
    let mut samples = Vec::new();
    let mut last_cycle = 0;
    let carry: Vec<Option<(usize, usize)>> =
        (0..n).map(|f| carry_span(&table.records, f)).collect();
    let mut torque = [0.0; JOINTS];
    let mut play_start = [0.0; 2];
    // The robot is set down on frictionless feet for the first half of the
    // settling time, so that it settles on vertical foot forces alone
    // (docs/physics.md#settling), then friction holds the feet.
    let slide_steps = settle_steps / 2;
    if slide_steps > 0 {
        engine.set_friction(0.0);
    }
    for step in 0..total {
        if step == slide_steps && slide_steps > 0 {
            engine.set_friction(opts.friction);
        }
        let playing = step >= settle_steps;
        let t_play = (step.saturating_sub(settle_steps)) as f64 * dt;
        let (cycle, frame) = table.frame_at(t_play);
        let command = table.joints_rad[frame];
        let saturated = drive_servos(&servos, &mut setpoint, &command, &state, dt, &mut torque);
        if step == settle_steps {
            rec.standing_nm = torque.map(f64::abs);
            rec.settled_height_mm = state.base_m[2] * 1000.0;
            play_start = [state.base_m[0] * 1000.0, state.base_m[1] * 1000.0];
        }
        if playing && cycle != last_cycle {
            rec.begin_cycle(cycle, &state);
            last_cycle = cycle;
        }
        engine.apply_joint_torques(&torque);
        engine.step();
        state = engine.state();
        if !is_finite(&state) {
            return Err(PhysicsError::Unstable {
                table: table.name.clone(),
                t_s: t_play,
            });
        }
        if playing {
            let r = table.records[frame];
            let at = At {
                cycle,
                frame,
                phase: r.phase(),
                swing_leg: r.swing_leg,
                carry: carry[frame],
            };
            let others = engine.other_contacts();
            rec.step(
                t_play, &state, &at, &command, &setpoint, &torque, &saturated, &others,
            );
            let k = step - settle_steps;
            if k % sample_every == 0 {
                samples.push(Sample {
                    t_s: t_play,
                    body_mm: state.base_m.map(|v| v * 1000.0),
                    roll_pitch_yaw_deg: state.roll_pitch_yaw_rad.map(f64::to_degrees),
                    clearance_mm: std::array::from_fn(|i| rec.clearance_mm(&state, i)),
                    torque_nm: torque,
                });
            }
        }
        if step % 1000 == 0 {
            progress(step as f64 / total as f64);
        }
    }
    progress(1.0);
    let planned_body_mm = planned_path(table, opts.cycles, play_start, yaw0);
    let metrics = rec.finish(&state, rigid_height_mm);
    let misses = criteria::misses(&opts.criteria, &metrics);
    Ok(PhysicsRun {
        gait: table.name.clone(),
        stride_mm: table.stride_mm,
        turn_deg: table.turn_deg,
        cycle_s: table.cycle_s(),
        options: *opts,
        metrics,
        misses,
        samples,
        planned_body_mm,
    })
}

/// The engine with the robot in the table's first frame, its lowest foot
/// sphere 1 mm above the floor, and the height at which that foot would
/// rest on a rigid floor (mm).
fn start_engine(
    robot: &Robot,
    table: &PlayTable,
    opts: &PhysicsOptions,
) -> Result<(Engine, f64), PhysicsError> {
    let q0 = table.joints_rad[0];
    let lowest_mm = LegId::ALL
        .iter()
        .map(|&leg| {
            let i = leg.index();
            fk::foot_body(robot, leg, &[q0[3 * i], q0[3 * i + 1], q0[3 * i + 2]]).z
        })
        .fold(f64::INFINITY, f64::min);
    let rigid_height_mm = FOOT_RADIUS_MM - lowest_mm;
    let engine = Engine::new(
        &to_urdf(robot),
        &q0,
        [0.0, 0.0, (rigid_height_mm + 1.0) / 1000.0],
        opts.friction,
        opts.time_step_s,
    )?;
    Ok((engine, rigid_height_mm))
}

fn is_zero(v: &f64) -> bool {
    *v == 0.0
}

/// `v` turned by `yaw_rad` about z.
fn rotate_z([x, y]: [f64; 2], yaw_rad: f64) -> [f64; 2] {
    let (s, c) = yaw_rad.sin_cos();
    [x * c - y * s, x * s + y * c]
}

/// Advances every servo's setpoint towards `command` by one step, writes
/// the torques each applies to `torque` and returns which are saturated.
fn drive_servos(
    servos: &[ServoModel; JOINTS],
    setpoint: &mut [f64; JOINTS],
    command: &[f64; JOINTS],
    state: &engine::State,
    dt: f64,
    torque: &mut [f64; JOINTS],
) -> [bool; JOINTS] {
    let mut saturated = [false; JOINTS];
    for k in 0..JOINTS {
        let (sp, v) = servos[k].advance(setpoint[k], command[k], dt);
        setpoint[k] = sp;
        let demanded = servos[k].demanded_torque_nm(sp, v, state.q_rad[k], state.qd_rad_s[k]);
        torque[k] = servos[k].torque_nm(demanded);
        saturated[k] = servos[k].saturated(demanded);
    }
    saturated
}

/// Whether every number of `state` is finite.
fn is_finite(state: &engine::State) -> bool {
    state.base_m.iter().all(|v| v.is_finite())
        && state.q_rad.iter().all(|v| v.is_finite())
        && state.roll_pitch_yaw_rad.iter().all(|v| v.is_finite())
}

/// The planned body path of `cycles` cycles in the world frame, starting at
/// `start_mm` with heading `yaw_rad`.
fn planned_path(table: &PlayTable, cycles: u32, start_mm: [f64; 2], yaw_rad: f64) -> Vec<[f64; 2]> {
    let b0 = table.records[0].body_um;
    let (c, s) = (yaw_rad.cos(), yaw_rad.sin());
    let [dx, dy] = table.direction_body;
    let mut out = Vec::new();
    if table.turn_deg != 0.0 {
        // The cycle turns the start pose about a centre fixed in the body;
        // the last record is where it takes the start (the records are
        // relative to it, in its axes): last = (I − R(θ)) · centre.
        let theta = table.turn_deg.to_radians();
        let last = table.records[table.records.len() - 1].body_um;
        let (lx, ly) = (f64::from(last[0]) / 1000.0, f64::from(last[1]) / 1000.0);
        let (ct, st) = (1.0 - theta.cos(), -theta.sin());
        // Solve [[ct, -st], [st, ct]] · centre = last.
        let det = ct * ct + st * st;
        let centre = [(ct * lx + st * ly) / det, (-st * lx + ct * ly) / det];
        for cycle in 0..cycles {
            let (ck, sk) = (
                (theta * f64::from(cycle)).cos(),
                (theta * f64::from(cycle)).sin(),
            );
            for r in &table.records {
                let px = f64::from(r.body_um[0]) / 1000.0 - centre[0];
                let py = f64::from(r.body_um[1]) / 1000.0 - centre[1];
                let bx = centre[0] + ck * px - sk * py - f64::from(b0[0]) / 1000.0;
                let by = centre[1] + sk * px + ck * py - f64::from(b0[1]) / 1000.0;
                out.push([start_mm[0] + c * bx - s * by, start_mm[1] + s * bx + c * by]);
            }
        }
        return out;
    }
    for cycle in 0..cycles {
        let shift = f64::from(cycle) * table.stride_mm;
        for r in &table.records {
            let bx = f64::from(r.body_um[0] - b0[0]) / 1000.0 + shift * dx;
            let by = f64::from(r.body_um[1] - b0[1]) / 1000.0 + shift * dy;
            out.push([start_mm[0] + c * bx - s * by, start_mm[1] + s * bx + c * by]);
        }
    }
    out
}

/// The time series as CSV (docs/physics.md#files): `t_s`, body x, y, z
/// (mm), roll, pitch, yaw (°), the four feet's clearance (mm) and the twelve
/// joints' torque (N·m).
pub fn samples_csv(run: &PhysicsRun) -> Result<Vec<u8>, csv::Error> {
    let mut w = csv::Writer::from_writer(Vec::new());
    use crate::physics_samples::{BODY_COLUMNS, clearance_column, torque_column};
    let mut header: Vec<String> = BODY_COLUMNS.map(String::from).to_vec();
    header.extend((1..=4).map(clearance_column));
    header.extend((0..JOINTS).map(|k| torque_column(&metrics::joint_name(k))));
    w.write_record(&header)?;
    for s in &run.samples {
        let mut row = vec![format!("{:.3}", s.t_s)];
        row.extend(s.body_mm.iter().map(|v| format!("{v:.3}")));
        row.extend(s.roll_pitch_yaw_deg.iter().map(|v| format!("{v:.3}")));
        row.extend(s.clearance_mm.iter().map(|v| format!("{v:.3}")));
        row.extend(s.torque_nm.iter().map(|v| format!("{v:.4}")));
        w.write_record(&row)?;
    }
    w.into_inner().map_err(|e| e.into_error().into())
}
