//! What the page says, as data: the robot, each gait's summary and check,
//! the table sizes per export format and the board fit. Everything comes
//! from the library's own results (the resolved robot, the gait tables,
//! [`crate::gait::check`], the exporters of [`crate::export`] run in
//! memory, the board profiles of [`crate::export::board`]); nothing is
//! computed twice in another way.

use spider_table::ValueUnit;

use crate::export::board::{Board, TableMemory, bytes_on_board};
use crate::export::keys::encode_keys;
use crate::export::{Format, encode, exporter};
use crate::gait::CheckReport;
use crate::gait::check::ServoLoadPeak;
use crate::robot::{LegId, Robot};
use crate::table::GaitTable;
use crate::units::rad_to_deg;

/// The robot as resolved from its file.
#[derive(Debug, Clone, PartialEq)]
pub struct RobotSummary {
    /// Its name.
    pub name: String,
    /// Its description (free text from the file).
    pub description: String,
    /// The file it was read from, as given.
    pub file: String,
    /// Body length, width (mm) and mass (kg).
    pub body_mm_kg: (f64, f64, f64),
    /// Centre of mass in the body frame (mm).
    pub com_body_mm: [f64; 3],
    /// Per leg, Leg1 first.
    pub legs: Vec<LegSummary>,
}

/// One leg of the robot.
#[derive(Debug, Clone, PartialEq)]
pub struct LegSummary {
    /// `Leg1 (FR)` (the leg's display name).
    pub label: String,
    /// Hip mount in the body frame: x, y, z (mm) and yaw (°).
    pub mount: [f64; 4],
    /// Link lengths L1, L2, L3 (mm): coxa, femur, tibia.
    pub links_mm: [f64; 3],
    /// Joint limits (°), coxa, femur, tibia.
    pub limits_deg: [[f64; 2]; 3],
    /// Joint speed limits (°/s).
    pub max_speed_deg_s: [f64; 3],
    /// Servo stall torques (N·m).
    pub stall_torque_nm: [f64; 3],
    /// The share of stall torque a servo may hold in a checked table.
    pub max_load_fraction: [f64; 3],
    /// Accepted pulse ranges (µs).
    pub pulse_us: [[f64; 2]; 3],
}

impl RobotSummary {
    /// The summary of `robot`, read from `file`.
    pub fn of(robot: &Robot, file: &str) -> RobotSummary {
        RobotSummary {
            name: robot.name.clone(),
            description: robot.description.trim().to_string(),
            file: file.to_string(),
            body_mm_kg: (
                robot.body.length_mm,
                robot.body.width_mm,
                robot.body.mass_kg,
            ),
            com_body_mm: [
                robot.body.com_body_mm.x,
                robot.body.com_body_mm.y,
                robot.body.com_body_mm.z,
            ],
            legs: LegId::ALL
                .iter()
                .map(|&id| {
                    let l = robot.leg(id);
                    LegSummary {
                        label: id.to_string(),
                        mount: [
                            l.mount.x_mm,
                            l.mount.y_mm,
                            l.mount.z_mm,
                            rad_to_deg(l.mount.yaw_rad),
                        ],
                        links_mm: [l.l1_mm(), l.l2_mm(), l.l3_mm()],
                        limits_deg: l
                            .limits
                            .map(|j| [rad_to_deg(j.min_rad), rad_to_deg(j.max_rad)]),
                        max_speed_deg_s: l.max_speed_deg_s,
                        stall_torque_nm: l.dynamics.map(|d| d.stall_torque_nm),
                        max_load_fraction: l.dynamics.map(|d| d.max_load_fraction),
                        pulse_us: l.servo.map(|s| [s.min_us, s.max_us]),
                    }
                })
                .collect(),
        }
    }
}

/// One failed check, as the page lists it.
#[derive(Debug, Clone, PartialEq)]
pub struct FailedCheck {
    /// The check's short name (`margin`, `limits`, …).
    pub kind: &'static str,
    /// The frame, when it concerns one.
    pub frame: Option<usize>,
    /// The leg, when it concerns one.
    pub leg: Option<String>,
    /// What is wrong, with the numbers.
    pub message: String,
}

/// A gait's summary and check results.
#[derive(Debug, Clone, PartialEq)]
pub struct GaitSummary {
    /// Gait name.
    pub name: String,
    /// The gait file.
    pub source: String,
    /// Frames per cycle.
    pub frames: usize,
    /// Cycle time (ms).
    pub cycle_time_ms: f64,
    /// Frame period (ms).
    pub frame_period_ms: f64,
    /// Stride (mm).
    pub stride_mm: f64,
    /// Average speed (mm/s).
    pub speed_mm_s: f64,
    /// Turn per cycle (°, counter-clockwise positive) of a turning gait.
    pub turn_deg_per_cycle: Option<f64>,
    /// Smallest static stability margin (mm) and its frame.
    pub min_margin: (f64, usize),
    /// The required minimum (mm).
    pub required_margin_mm: f64,
    /// Smallest zero-moment-point margin (mm) and its frame.
    pub min_zmp_margin: (f64, usize),
    /// Fastest joint: °/s, frame, joint name.
    pub max_joint_speed: (f64, usize, String),
    /// The servo that uses most of its allowance, where the check computes
    /// servo loads.
    pub servo_load: Option<(ServoLoadPeak, String)>,
    /// Every failed check (empty: the gait passes).
    pub failures: Vec<FailedCheck>,
}

impl GaitSummary {
    /// The summary of `table` (from `source`) and its check `report`.
    pub fn of(table: &GaitTable, source: &str, report: &CheckReport) -> GaitSummary {
        let (speed, sf, sleg, sj) = report.max_joint_speed;
        GaitSummary {
            name: table.gait_name.clone(),
            source: source.to_string(),
            frames: table.frames.len(),
            cycle_time_ms: table.cycle_time_ms,
            frame_period_ms: table.frame_period_ms,
            stride_mm: table.stride_mm,
            speed_mm_s: table.speed_mm_s(),
            turn_deg_per_cycle: table.turn.map(|t| rad_to_deg(t.angle_rad)),
            min_margin: report.min_margin,
            required_margin_mm: table.required_margin_mm,
            min_zmp_margin: report.min_zmp_margin,
            max_joint_speed: (speed, sf, sleg.joint_name(sj)),
            servo_load: report
                .max_servo_load
                .map(|p| (p, p.leg.joint_name(p.joint))),
            failures: report
                .issues
                .iter()
                .map(|i| FailedCheck {
                    kind: i.kind.name(),
                    frame: i.frame,
                    leg: i.leg.map(|l| l.to_string()),
                    message: i.message.clone(),
                })
                .collect(),
        }
    }

    /// True when every check passed.
    pub fn passed(&self) -> bool {
        self.failures.is_empty()
    }
}

/// How the tables are encoded for their sizes (those of
/// `spider-gait export`'s options).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Encoding {
    /// Units of the CSV, C header and binary values.
    pub units: ValueUnit,
    /// CSV delimiter.
    pub delimiter: u8,
    /// The CSV's numeric form.
    pub csv_numeric: bool,
    /// The compact tables' foot-error bound (mm).
    pub max_error_mm: f64,
}

impl Default for Encoding {
    /// `spider-gait export`'s defaults: pulse widths, comma-separated CSV
    /// with labels, 0.5 mm.
    fn default() -> Self {
        Encoding {
            units: ValueUnit::PwmMicroseconds,
            delimiter: b',',
            csv_numeric: false,
            max_error_mm: crate::export::keyframe::DEFAULT_MAX_ERROR_MM,
        }
    }
}

/// One table's bytes in one format.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FormatSize {
    /// The format.
    pub format: Format,
    /// The file's bytes.
    pub file_bytes: usize,
    /// The table data a controller holds (bytes).
    pub payload_bytes: usize,
}

/// One table's sizes in every format, or why it cannot be encoded.
#[derive(Debug, Clone, PartialEq)]
pub struct TableSizes {
    /// Table name.
    pub name: String,
    /// True for a transition table.
    pub transition: bool,
    /// The sizes, in [`Format::EVERY`] order (without the compact formats
    /// when no keyframes meet the bound).
    pub sizes: Vec<FormatSize>,
    /// Why the table (or its compact form) cannot be encoded.
    pub note: Option<String>,
}

impl TableSizes {
    /// The sizes of `table` in every format, encoded in memory by the
    /// exporters (nothing is written).
    pub fn of(robot: &Robot, table: &GaitTable, transition: bool, e: &Encoding) -> TableSizes {
        let mut out = TableSizes {
            name: table.gait_name.clone(),
            transition,
            sizes: Vec::new(),
            note: None,
        };
        let mut enc = match encode(robot, table, e.units) {
            Ok(enc) => enc,
            Err(err) => {
                out.note = Some(err.to_string());
                return out;
            }
        };
        match encode_keys(robot, &enc, e.max_error_mm) {
            Ok(k) => enc.keys = Some(k),
            Err(err) => out.note = Some(err.to_string()),
        }
        for format in Format::EVERY {
            if format.is_keys() && enc.keys.is_none() {
                continue;
            }
            let ex = exporter(format, e.delimiter, e.csv_numeric);
            match ex.serialize(&enc) {
                Ok(bytes) => out.sizes.push(FormatSize {
                    format,
                    file_bytes: bytes.len(),
                    payload_bytes: ex.payload_bytes(&enc),
                }),
                Err(err) => out.note = Some(err.to_string()),
            }
        }
        out
    }

    /// The bytes in `format`, if encoded.
    pub fn size(&self, format: Format) -> Option<&FormatSize> {
        self.sizes.iter().find(|s| s.format == format)
    }
}

/// One format's fit on one board.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FormatFit {
    /// The format.
    pub format: Format,
    /// The bytes every table of the report needs on the board in it
    /// ([`bytes_on_board`]); `None` when some table has no such encoding.
    pub bytes: Option<u64>,
}

/// A board profile and whether the report's tables fit it.
#[derive(Debug, Clone, PartialEq)]
pub struct BoardSummary {
    /// The profile.
    pub board: Board,
    /// Per format the board reads, in [`Format::EVERY`] order.
    pub formats: Vec<FormatFit>,
}

impl BoardSummary {
    /// The fit of `tables` on every shipped board profile.
    pub fn shipped(tables: &[TableSizes]) -> Vec<BoardSummary> {
        Board::profiles()
            .into_iter()
            .map(|board| {
                let formats = Format::EVERY
                    .iter()
                    .filter(|&&f| board.reads(f))
                    .map(|&format| FormatFit {
                        format,
                        bytes: tables
                            .iter()
                            .map(|t| {
                                t.size(format)
                                    .map(|s| bytes_on_board(format, s.file_bytes, s.payload_bytes))
                            })
                            .sum(),
                    })
                    .collect();
                BoardSummary { board, formats }
            })
            .collect()
    }

    /// `flash` or `RAM`.
    pub fn memory(&self) -> &'static str {
        match self.board.table_memory {
            TableMemory::Flash => "flash",
            TableMemory::Ram => "RAM",
        }
    }
}
