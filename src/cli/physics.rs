//! `spider-run physics`: the tables played on a simulated robot with
//! servo-like joints (docs/physics.md).

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use super::gait::load_gait;
use super::{CliError, Exit, RobotArgs, console};
use crate::export::encode;
use crate::physics::{self, Criteria, PhysicsOptions, PhysicsRun, PlayTable};
use crate::robot::Robot;
use crate::runtime::LoadedTable;
use crate::spider_table::{ValueUnit, gait_id};

/// The gaits played when none is named: every gait with a fixed id, as
/// shipped.
const DEFAULT_GAITS: [&str; 6] = crate::spider_table::ids::KNOWN_GAITS;

/// Arguments of `spider-run physics`.
#[derive(Debug, clap::Args)]
pub struct PhysicsArgs {
    #[command(flatten)]
    robot: RobotArgs,
    /// Play the exported tables of this folder (NAME.bin), as the firmware
    /// would; without it the gaits are planned afresh.
    #[arg(long, value_name = "DIR")]
    tables: Option<PathBuf>,
    /// Gaits to play: names (forward, backward, left, right, turn-left,
    /// turn-right) or gait files;
    /// with --tables, names of tables in DIR (default: the six shipped gaits).
    #[arg(long = "gait", value_name = "NAME|FILE", value_delimiter = ',')]
    gaits: Vec<String>,
    /// Cycles to play after one second of standing in the first frame.
    #[arg(long, value_name = "N", default_value_t = 2, value_parser = clap::value_parser!(u32).range(1..=100))]
    cycles: u32,
    /// Friction coefficient between feet and floor.
    #[arg(long, value_name = "MU", default_value_t = 1.0, value_parser = parse_friction)]
    friction: f64,
    /// The physics time step (ms).
    #[arg(long = "time-step-ms", value_name = "MS", default_value_t = 1.0, value_parser = parse_step)]
    time_step_ms: f64,
    /// Accepted advance per cycle, as a share of the planned stride: MIN,MAX.
    #[arg(long = "stride-ratio", value_name = "MIN,MAX", default_value = "0.9,1.1", value_parser = parse_ratio_range)]
    stride_ratio: (f64, f64),
    /// Accepted heading change per cycle of a turning gait, as a share of
    /// its planned turn: MIN,MAX.
    #[arg(long = "turn-ratio", value_name = "MIN,MAX", default_value = "0.9,1.1", value_parser = parse_ratio_range)]
    turn_ratio: (f64, f64),
    /// Accepted sideways drift, as a share of the distance travelled.
    #[arg(long = "max-drift", value_name = "SHARE", default_value_t = 0.05, value_parser = parse_share)]
    max_drift: f64,
    /// Accepted roll and pitch (degrees).
    #[arg(long = "max-tilt-deg", value_name = "DEG", default_value_t = 5.0, value_parser = parse_tilt)]
    max_tilt_deg: f64,
    /// Accepted share of the time any joint spends at its torque limit.
    #[arg(long = "max-saturation", value_name = "SHARE", default_value_t = 0.01, value_parser = parse_share)]
    max_saturation: f64,
    /// Output format of the report on stdout.
    #[arg(long, value_enum, default_value = "text")]
    format: ReportFormat,
    /// Also write, per gait, the time series (GAIT-physics.csv) and the
    /// plots (GAIT-physics-{path,body,clearance,torque}.{png,svg}) into this folder.
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
    /// Plot size in pixels, WIDTHxHEIGHT.
    #[arg(long = "plot-size", value_name = "WxH", default_value = "1000x700", value_parser = super::parse_size)]
    plot_size: (u32, u32),
}

/// How the report is printed.
#[derive(Debug, Clone, Copy, clap::ValueEnum)]
enum ReportFormat {
    /// Lines for people.
    Text,
    /// One JSON document (docs/physics.md#report).
    Json,
}

fn parse_number(s: &str, what: &str, lo: f64, hi: f64) -> Result<f64, String> {
    let v: f64 = s
        .trim()
        .parse()
        .map_err(|_| format!("'{s}' is not a number ({what})"))?;
    if !(lo..=hi).contains(&v) {
        return Err(format!("{what} must be within [{lo}, {hi}], got {s}"));
    }
    Ok(v)
}

fn parse_friction(s: &str) -> Result<f64, String> {
    parse_number(s, "friction coefficient", 0.01, 10.0)
}

fn parse_step(s: &str) -> Result<f64, String> {
    parse_number(s, "time step in ms", 0.05, 5.0)
}

fn parse_share(s: &str) -> Result<f64, String> {
    parse_number(s, "share", 0.0, 1.0)
}

fn parse_tilt(s: &str) -> Result<f64, String> {
    parse_number(s, "tilt in degrees", 0.0, 90.0)
}

fn parse_ratio_range(s: &str) -> Result<(f64, f64), String> {
    let (a, b) = s
        .split_once(',')
        .ok_or_else(|| format!("'{s}' is not MIN,MAX"))?;
    let lo = parse_number(a, "ratio", 0.0, 10.0)?;
    let hi = parse_number(b, "ratio", 0.0, 10.0)?;
    if lo > hi {
        return Err(format!("ratio MIN {lo} is above MAX {hi}"));
    }
    Ok((lo, hi))
}

impl PhysicsArgs {
    fn options(&self) -> PhysicsOptions {
        PhysicsOptions {
            time_step_s: self.time_step_ms / 1000.0,
            friction: self.friction,
            cycles: self.cycles,
            settle_s: 1.0,
            criteria: Criteria {
                min_stride_ratio: self.stride_ratio.0,
                max_stride_ratio: self.stride_ratio.1,
                min_turn_ratio: self.turn_ratio.0,
                max_turn_ratio: self.turn_ratio.1,
                max_drift_ratio: self.max_drift,
                max_tilt_deg: self.max_tilt_deg,
                max_saturated_fraction: self.max_saturation,
            },
        }
    }
}

/// The tables to play, loaded and validated like the firmware's.
fn tables(robot: &Robot, a: &PhysicsArgs) -> Result<Vec<PlayTable>, CliError> {
    let names: Vec<String> = if a.gaits.is_empty() {
        DEFAULT_GAITS.iter().map(|s| s.to_string()).collect()
    } else {
        a.gaits.clone()
    };
    let mut out = Vec::new();
    for name in &names {
        let loaded = match &a.tables {
            Some(dir) => {
                if name.contains(['/', '\\']) {
                    return Err(CliError::usage(format!(
                        "with --tables, --gait takes table names (forward, left, ...), not the path '{name}'"
                    )));
                }
                let path = dir.join(format!("{name}.bin"));
                LoadedTable::load(&path, gait_id(name))?
            }
            None => {
                let (path, spec) = load_gait(name)?;
                let context = path.display().to_string();
                out.push(planned_play_table(robot, &path, &spec, &context)?);
                continue;
            }
        };
        out.push(PlayTable::from_loaded(robot, &loaded)?);
    }
    Ok(out)
}

/// Gait `spec` (read from `path`) planned afresh and made ready to play
/// exactly as the firmware plays it: planned, encoded as its binary table
/// in pulses, read back and turned into angles through the calibration. A
/// plan or encoding error is a failure whose message starts with
/// `context`.
pub(super) fn planned_play_table(
    robot: &Robot,
    path: &Path,
    spec: &crate::gait::GaitSpec,
    context: &str,
) -> Result<PlayTable, CliError> {
    let table =
        crate::gait::plan(robot, spec).map_err(|e| CliError::failure(format!("{context}: {e}")))?;
    let enc = encode(robot, &table, ValueUnit::PwmMicroseconds)
        .map_err(|e| CliError::failure(format!("{context}: {e}")))?;
    let loaded = LoadedTable::from_bytes(&enc.binary, path, enc.gait_id)?;
    Ok(PlayTable::from_loaded(robot, &loaded)?)
}

/// Runs `spider-run physics`; the report goes to `out`.
pub fn run(a: &PhysicsArgs, out: &mut String) -> Result<Exit, CliError> {
    let robot = a.robot.load()?;
    let opts = a.options();
    physics::check_time_step(&robot, opts.time_step_s)?;
    let tables = tables(&robot, a)?;
    if let Some(dir) = &a.out {
        std::fs::create_dir_all(dir).map_err(|e| {
            CliError::output(format!(
                "cannot create output folder '{}': {e}",
                dir.display()
            ))
        })?;
    }
    let mut runs = Vec::new();
    for t in &tables {
        let bar = console::spinner();
        bar.set_message(format!("simulating {}", t.name));
        let run = console::timed(&format!("simulated '{}'", t.name), || {
            physics::simulate(&robot, t, &opts, &mut |done| {
                bar.set_message(format!("simulating {} ({:.0} %)", t.name, 100.0 * done));
            })
        });
        bar.finish_and_clear();
        runs.push(run?);
    }
    let mut files = Vec::new();
    if let Some(dir) = &a.out {
        for r in &runs {
            files.push(write_csv(dir, r)?);
            files.extend(crate::plot::physics::physics_plots(r, dir, a.plot_size)?);
        }
    }
    match a.format {
        ReportFormat::Text => {
            for r in &runs {
                text_report(r, out);
            }
            for f in &files {
                let _ = writeln!(out, "  {}", f.display());
            }
        }
        ReportFormat::Json => {
            #[derive(serde::Serialize)]
            struct Report<'a> {
                robot: &'a str,
                gaits: &'a [PhysicsRun],
                files: Vec<String>,
            }
            let doc = Report {
                robot: &robot.name,
                gaits: &runs,
                files: files.iter().map(|f| f.display().to_string()).collect(),
            };
            let text = serde_json::to_string_pretty(&doc)
                .map_err(|e| CliError::output(format!("cannot write the JSON report: {e}")))?;
            out.push_str(&text);
            out.push('\n');
        }
    }
    Ok(if runs.iter().all(PhysicsRun::walks) {
        Exit::Success
    } else {
        Exit::Failure
    })
}

fn write_csv(dir: &Path, r: &PhysicsRun) -> Result<PathBuf, CliError> {
    let path = dir.join(format!("{}-physics.csv", r.gait));
    let bytes = physics::samples_csv(r)
        .map_err(|e| CliError::output(format!("cannot write '{}': {e}", path.display())))?;
    crate::io::atomic::write_atomic(&path, &bytes)
        .map_err(|e| CliError::output(format!("cannot write '{}': {e}", path.display())))?;
    Ok(path)
}

/// The report of one run, in lines.
fn text_report(r: &PhysicsRun, out: &mut String) {
    let m = &r.metrics;
    let verdict = if r.walks() {
        "walks".to_string()
    } else {
        format!("does not walk ({} criteria missed)", r.misses.len())
    };
    let _ = writeln!(
        out,
        "{}: {verdict}; {} cycles of {:.2} s, planned stride {:.1} mm{}",
        r.gait,
        m.cycles.len(),
        r.cycle_s,
        r.stride_mm,
        if r.turn_deg != 0.0 {
            format!(", planned turn {:+.1} deg", r.turn_deg)
        } else {
            String::new()
        }
    );
    let _ = writeln!(
        out,
        "  standing: body at {:.1} mm, {:.1} mm below the rigid pose ({:.1} mm)",
        m.settled_height_mm,
        m.rigid_height_mm - m.settled_height_mm,
        m.rigid_height_mm
    );
    for c in &m.cycles {
        let motion = match c.turn_ratio {
            // A turning gait: its turn first, then where the body went.
            Some(turn) => format!(
                "turn {:+.2} deg ({:.3} of the planned turn), moved {:.1} mm forward and {:+.1} mm left",
                c.yaw_drift_deg, turn, c.advance_mm, c.drift_mm
            ),
            None => format!(
                "advance {:.1} mm ({:.3} stride), drift {:+.1} mm, yaw {:+.2} deg",
                c.advance_mm, c.stride_ratio, c.drift_mm, c.yaw_drift_deg
            ),
        };
        let _ = writeln!(
            out,
            "  cycle {}: {motion}, roll {:.2} deg, pitch {:.2} deg, lowest body {:.1} mm",
            c.cycle, c.max_roll_deg, c.max_pitch_deg, c.min_body_height_mm
        );
    }
    contact_lines(m, out);
    joint_lines(m, out);
    for miss in &r.misses {
        let _ = writeln!(out, "  MISSED {miss}");
    }
}

/// The swing feet's clearances and any other contact with the floor.
fn contact_lines(m: &physics::Metrics, out: &mut String) {
    let swings: Vec<String> = m
        .swings
        .iter()
        .map(|s| {
            format!(
                "Leg{} {:.1}{}",
                s.leg,
                s.min_clearance_mm,
                if s.touched { " TOUCHED" } else { "" }
            )
        })
        .collect();
    let touched = m.swings.iter().filter(|s| s.touched).count();
    let _ = writeln!(
        out,
        "  swing feet, lowest clearance in the carry (mm): {}; {touched} of {} swings touched the floor",
        swings.join(", "),
        m.swings.len()
    );
    if m.other_contacts.is_empty() {
        let _ = writeln!(
            out,
            "  no contact of the body or a leg link other than the feet"
        );
    }
}

/// The joints' tracking, standing torque and time at the torque limit.
fn joint_lines(m: &physics::Metrics, out: &mut String) {
    let mut by_torque: Vec<&physics::JointMetrics> = m.joints.iter().collect();
    by_torque.sort_by(|a, b| b.saturated_fraction.total_cmp(&a.saturated_fraction));
    let worst_track = m.joints.iter().max_by(|a, b| {
        a.max_tracking_error_deg
            .total_cmp(&b.max_tracking_error_deg)
    });
    if let Some(w) = worst_track {
        let _ = writeln!(
            out,
            "  largest tracking error: {} {:.1} deg (sag under load {:.1} deg)",
            w.joint, w.max_tracking_error_deg, w.max_sag_deg
        );
    }
    let standing = m
        .joints
        .iter()
        .max_by(|a, b| a.standing_torque_nm.total_cmp(&b.standing_torque_nm));
    if let Some(s) = standing {
        let _ = writeln!(
            out,
            "  standing torque: {} {:.2} N*m ({:.0} % of stall)",
            s.joint,
            s.standing_torque_nm,
            100.0 * s.standing_torque_nm / s.stall_torque_nm
        );
    }
    let sat: Vec<String> = by_torque
        .iter()
        .take(4)
        .map(|j| {
            format!(
                "{} {:.2} % (peak {:.2} N*m)",
                j.joint,
                100.0 * j.saturated_fraction,
                j.peak_torque_nm
            )
        })
        .collect();
    let _ = writeln!(
        out,
        "  time at the torque limit, worst joints: {}",
        sat.join(", ")
    );
}
