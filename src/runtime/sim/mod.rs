//! The closed-loop simulator of `spider-run sim`: a flat 2-D world of
//! rectangular obstacles, each ultrasonic sensor of the robot file as a
//! cone (its mount, yaw and beam width), and the robot body moved by each
//! frame's body motion from the binary tables (the frame records: position
//! and, for a turning gait, yaw relative to the table's start pose).
//!
//! The body turns with the turn gaits, and the sensors and the footprint
//! turn with it. The footprint is one convex polygon in the body frame:
//! the hull of the body outline and of every hip, knee and foot position
//! that any loaded frame commands (forward kinematics of the pulses
//! through the servo calibration), placed at the body's pose of each
//! frame. A frame whose footprint touches an obstacle ends the run as a
//! collision. Legs are not lifted over obstacles: an obstacle is as tall
//! as the robot.
//!
//! The controller, the monitor and the runner are those of
//! [`crate::runtime`]; only the sensors and the servo output are simulated.

pub mod world;

use std::cell::RefCell;
use std::collections::BTreeSet;

use nalgebra::{Point2, Rotation2, Vector2};

use crate::geometry::{Rect, cone_rect_distance, convex_hull, polygon_rect_distance};
use crate::kinematics::joint_frames_leg;
use crate::robot::servo::angle_from_pulse_rad;
use crate::robot::{LegId, Robot, SensorSide, Ultrasonic};
use crate::runtime::{
    Controller, Event, Flow, Gait, Policy, PwmFrame, Ranges, Reading, RunError, RunSummary,
    SensorSource, ServoOutput, TableId, TableSet,
};
pub use world::{Area, World};

/// How a simulation ended.
#[derive(Debug, Clone, PartialEq)]
pub enum Outcome {
    /// The body origin entered the goal area.
    GoalReached,
    /// The footprint touched an obstacle.
    Collision {
        /// The obstacle's name.
        obstacle: String,
    },
    /// The controller stopped: no gait of the policy could move on.
    Stopped,
    /// The world's time limit passed.
    TimeLimit,
}

impl Outcome {
    /// `goal`, `collision`, `stopped` or `time_limit`.
    pub fn name(&self) -> &'static str {
        match self {
            Outcome::GoalReached => "goal",
            Outcome::Collision { .. } => "collision",
            Outcome::Stopped => "stopped",
            Outcome::TimeLimit => "time_limit",
        }
    }
}

/// Why a simulation cannot run.
#[derive(Debug, thiserror::Error)]
pub enum SimError {
    /// The robot file has no `sensors.ultrasonic` or `sensors.ultrasonics`.
    #[error(
        "the robot file has no sensors.ultrasonic section; the simulator needs the sensors' mount and beam width (docs/robot-format.md)"
    )]
    NoUltrasonic,
    /// The tables do not fit the robot file.
    #[error("{0}")]
    Mismatch(String),
    /// The robot starts touching an obstacle.
    #[error("the robot's footprint at the start touches obstacle '{0}'; move the start")]
    StartsInObstacle(String),
    /// The controller could not start.
    #[error("{0}")]
    Controller(String),
    /// The run failed.
    #[error(transparent)]
    Run(#[from] RunError),
}

/// The body at one frame.
#[derive(Debug, Clone, PartialEq)]
pub struct PathPoint {
    /// Time the frame was sent (µs).
    pub t_us: u64,
    /// Body origin (world, mm).
    pub body_mm: Point2<f64>,
    /// The table played.
    pub table: TableId,
    /// Frame index in it.
    pub frame: usize,
    /// Body heading (rad from world +x towards +y).
    pub heading_rad: f64,
    /// What each sensor measured (cm; `None`: no echo), in the robot
    /// file's order.
    pub sensors_cm: Vec<Option<f64>>,
    /// Smallest distance from the footprint to any obstacle (mm).
    pub clearance_mm: f64,
}

/// The result of a simulation.
#[derive(Debug, Clone, PartialEq)]
pub struct SimReport {
    /// How it ended.
    pub outcome: Outcome,
    /// The runner's summary.
    pub run: RunSummary,
    /// The body at every frame.
    pub path: Vec<PathPoint>,
    /// The monitoring log.
    pub events: Vec<Event>,
    /// The footprint (body frame, mm), counter-clockwise.
    pub footprint_body_mm: Vec<Point2<f64>>,
    /// Smallest footprint clearance over the run (mm) and the obstacle.
    pub min_clearance_mm: Option<(f64, String)>,
    /// Smallest distance the sensor cone saw to any obstacle over the run
    /// (cm, unclamped by the sensor's range).
    pub min_sensor_distance_cm: Option<f64>,
    /// Gaits walked (not counting transitions).
    pub gaits_used: BTreeSet<Gait>,
    /// Length of the body origin's path (mm).
    pub distance_mm: f64,
    /// The sensors' names, in the order of [`PathPoint::sensors_cm`].
    pub sensor_names: Vec<String>,
}

/// The footprint polygon (body frame, mm): the hull of the body outline and
/// of every hip, knee and foot position of every frame of every table.
pub fn footprint_body_mm(robot: &Robot, tables: &TableSet) -> Vec<Point2<f64>> {
    let (hl, hw) = (robot.body.length_mm / 2.0, robot.body.width_mm / 2.0);
    let mut points = vec![
        Point2::new(hl, hw),
        Point2::new(-hl, hw),
        Point2::new(-hl, -hw),
        Point2::new(hl, -hw),
    ];
    for t in tables.all() {
        for pulses in &t.pulses_us {
            for leg in LegId::ALL {
                let l = robot.leg(leg);
                let q: [f64; 3] = core::array::from_fn(|j| {
                    angle_from_pulse_rad(&l.servo[j], f64::from(pulses[leg.index() * 3 + j]))
                });
                for m in joint_frames_leg(l, &q) {
                    let p = l.body_from_leg_point(&nalgebra::Point3::new(
                        m[(0, 3)],
                        m[(1, 3)],
                        m[(2, 3)],
                    ));
                    points.push(p.xy());
                }
            }
        }
    }
    convex_hull(&points)
}

/// The simulated world and body, shared by the sensor and the servo side.
struct State<'a> {
    world: &'a World,
    sensors: Vec<Ultrasonic>,
    footprint: Vec<Point2<f64>>,
    heading_rad: f64,
    rotation: Rotation2<f64>,
    body_mm: Point2<f64>,
    table_origin_mm: Point2<f64>,
    table_origin_heading_rad: f64,
    last_sensor_cm: Vec<Option<f64>>,
    path: Vec<PathPoint>,
    min_clearance: Option<(f64, String)>,
    min_sensor_cm: Option<f64>,
    gaits_used: BTreeSet<Gait>,
    distance_mm: f64,
    outcome: Option<Outcome>,
}

impl State<'_> {
    /// Distance the cone of sensor `s` sees to the nearest obstacle (mm).
    fn cone_distance_mm(&self, s: &Ultrasonic) -> Option<f64> {
        let apex = self.body_mm + self.rotation * s.position_body_mm.coords.xy();
        let heading = self.rotation * Vector2::new(s.yaw_rad.cos(), s.yaw_rad.sin());
        self.world
            .obstacles
            .iter()
            .filter_map(|o| cone_rect_distance(&apex, &heading, s.beam_width_rad / 2.0, &o.rect))
            .min_by(f64::total_cmp)
    }

    fn footprint_world(&self) -> Vec<Point2<f64>> {
        self.footprint
            .iter()
            .map(|p| self.body_mm + self.rotation * p.coords)
            .collect()
    }

    /// Smallest distance from the footprint to an obstacle, and which.
    fn clearance(&self) -> Option<(f64, String)> {
        let hull = self.footprint_world();
        self.world
            .obstacles
            .iter()
            .map(|o| (polygon_rect_distance(&hull, &o.rect), o.name.clone()))
            .min_by(|a, b| a.0.total_cmp(&b.0))
    }
}

struct SimSensors<'s, 'a>(&'s RefCell<State<'a>>);

impl SensorSource for SimSensors<'_, '_> {
    fn read(&mut self, _t_us: u64) -> Result<Reading, RunError> {
        let mut s = self.0.borrow_mut();
        let mut readings: Vec<(SensorSide, Option<f64>)> = Vec::with_capacity(s.sensors.len());
        for u in &s.sensors {
            let true_cm = s.cone_distance_mm(u).map(|d| d / 10.0);
            // What an HC-SR04-class ranger reports: nothing beyond its
            // range, its minimum when closer than that, in steps of 1 mm.
            let reported = true_cm
                .filter(|&d| d <= u.max_range_cm)
                .map(|d| (d.max(u.min_range_cm) * 10.0).round() / 10.0);
            readings.push((u.side(), reported));
        }
        let nearest_true = s
            .sensors
            .iter()
            .filter_map(|u| s.cone_distance_mm(u))
            .min_by(f64::total_cmp)
            .map(|d| d / 10.0);
        if let Some(d) = nearest_true {
            s.min_sensor_cm = Some(s.min_sensor_cm.map_or(d, |m: f64| m.min(d)));
        }
        s.last_sensor_cm = readings.iter().map(|r| r.1).collect();
        let inside = |r: &Rect| r.contains(&s.body_mm);
        Ok(Reading {
            ranges: Ranges::new(&readings),
            smoke: s.world.smoke.iter().any(|a| inside(&a.rect)),
            temperature_c: s.world.temperature_c,
        })
    }
}

struct SimBody<'s, 'a>(&'s RefCell<State<'a>>);

impl ServoOutput for SimBody<'_, '_> {
    fn send(&mut self, t_us: u64, frame: &PwmFrame<'_>) -> Result<Flow, RunError> {
        let mut s = self.0.borrow_mut();
        if frame.frame == 0 {
            s.table_origin_mm = s.body_mm;
            s.table_origin_heading_rad = s.heading_rad;
        }
        // The record is relative to the table's start pose, along its axes.
        let rel = Vector2::new(
            f64::from(frame.record.body_um[0]),
            f64::from(frame.record.body_um[1]),
        ) / 1000.0;
        let before = s.body_mm;
        s.body_mm = s.table_origin_mm + Rotation2::new(s.table_origin_heading_rad) * rel;
        s.heading_rad = s.table_origin_heading_rad + f64::from(frame.record.yaw_urad) * 1e-6;
        s.rotation = Rotation2::new(s.heading_rad);
        s.distance_mm += (s.body_mm - before).norm();
        if let TableId::Gait(g) = frame.table {
            s.gaits_used.insert(g);
        }
        let clearance = s.clearance();
        let clearance_mm = clearance.as_ref().map_or(f64::INFINITY, |c| c.0);
        if let Some((d, name)) = &clearance {
            if s.min_clearance.as_ref().is_none_or(|m| *d < m.0) {
                s.min_clearance = Some((*d, name.clone()));
            }
        }
        let point = PathPoint {
            t_us,
            body_mm: s.body_mm,
            table: frame.table,
            frame: frame.frame,
            heading_rad: s.heading_rad,
            sensors_cm: s.last_sensor_cm.clone(),
            clearance_mm,
        };
        s.path.push(point);
        if let Some((d, name)) = clearance {
            if d <= 0.0 {
                s.outcome = Some(Outcome::Collision {
                    obstacle: name.clone(),
                });
                return Ok(Flow::Stop(format!("collision with obstacle '{name}'")));
            }
        }
        if s.world.goal.is_some_and(|g| g.contains(&s.body_mm)) {
            s.outcome = Some(Outcome::GoalReached);
            return Ok(Flow::Stop("goal reached".to_string()));
        }
        Ok(Flow::Continue)
    }
}

/// Runs the controller with `policy` on `tables` in `world` until the goal,
/// a collision, a stop or the time limit.
pub fn simulate(
    robot: &Robot,
    world: &World,
    tables: &TableSet,
    policy: Policy,
) -> Result<SimReport, SimError> {
    if robot.sensors.ultrasonic.is_empty() {
        return Err(SimError::NoUltrasonic);
    }
    let robot_channels: [u8; 12] = core::array::from_fn(|k| robot.legs[k / 3].servo[k % 3].channel);
    if tables.channels != robot_channels {
        return Err(SimError::Mismatch(format!(
            "the tables' channel map {:?} is not the robot file's {:?}; simulate with the robot file the tables were exported from",
            tables.channels, robot_channels
        )));
    }
    let footprint = footprint_body_mm(robot, tables);
    let state = RefCell::new(State {
        world,
        sensors: robot.sensors.ultrasonic.clone(),
        footprint: footprint.clone(),
        heading_rad: world.heading_rad,
        rotation: Rotation2::new(world.heading_rad),
        body_mm: world.start_mm,
        table_origin_mm: world.start_mm,
        table_origin_heading_rad: world.heading_rad,
        last_sensor_cm: vec![None; robot.sensors.ultrasonic.len()],
        path: Vec::new(),
        min_clearance: None,
        min_sensor_cm: None,
        gaits_used: BTreeSet::new(),
        distance_mm: 0.0,
        outcome: None,
    });
    if let Some((d, name)) = state.borrow().clearance() {
        if d <= 0.0 {
            return Err(SimError::StartsInObstacle(name));
        }
    }
    let mut controller = Controller::new(tables, policy).map_err(SimError::Controller)?;
    let mut events: Vec<Event> = Vec::new();
    let end_us = (world.time_limit_ms * 1000.0).round() as u64;
    let run = crate::runtime::run(
        &mut controller,
        &mut SimSensors(&state),
        &mut SimBody(&state),
        &mut events,
        &crate::runtime::RunEnd {
            at_us: end_us,
            reason: "time limit".to_string(),
            when_stopped: true,
        },
    )?;
    let s = state.into_inner();
    let outcome = match s.outcome {
        Some(o) => o,
        None if run.stopped => Outcome::Stopped,
        None => Outcome::TimeLimit,
    };
    Ok(SimReport {
        outcome,
        run,
        path: s.path,
        events,
        footprint_body_mm: footprint,
        min_clearance_mm: s.min_clearance,
        min_sensor_distance_cm: s.min_sensor_cm,
        gaits_used: s.gaits_used,
        distance_mm: s.distance_mm,
        sensor_names: s.sensors.iter().map(|u| u.name.clone()).collect(),
    })
}
