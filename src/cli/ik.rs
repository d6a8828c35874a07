//! `spider-ik`: leg IK, FK, reach and robot checks.

use std::fmt::Write as _;
use std::io::Write;
use std::path::PathBuf;

use clap::{Parser, Subcommand, ValueEnum};
use nalgebra::Point3;
use serde::Serialize;

use super::args::open_input;
use super::console::progress_bar;
use super::shell::ShellCommand;
use super::{
    CliError, Exit, FormatArg, KneeArg, Output, RobotArgs, UnitsArg, is_broken_pipe, parse_leg,
    parse_size, print_stdout, print_summary,
};
use crate::kinematics::batch::{
    self, BatchError, BatchFormat, BatchOptions, BatchSummary, FootFrame, fk_target, solve_target,
};
use crate::kinematics::foot_leg;
use crate::reach::{Direction, reach_along};
use crate::robot::{Knee, LegId, Robot};
use crate::units::{AngleUnit, rad_to_deg, tidy};

/// Leg inverse and forward kinematics for the spider robot.
#[derive(Debug, Parser)]
#[command(name = "spider-ik", version, about, long_about = None)]
pub struct Cli {
    #[command(flatten)]
    robot: RobotArgs,
    #[command(flatten)]
    verbosity: super::VerbosityArgs,
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Joint angles for a foot position (one target, or a CSV batch).
    #[command(
        allow_negative_numbers = true,
        after_help = "Examples:\n  spider-ik solve --leg 1 190 0 -110\n  spider-ik solve --leg FL --frame body 150 160 -110 --format json\n  spider-ik solve --input targets.csv --output angles.csv"
    )]
    Solve(SolveArgs),
    /// Foot position for joint angles (one set, or a CSV batch).
    #[command(
        allow_negative_numbers = true,
        after_help = "Examples:\n  spider-ik fk --leg 1 0 20 -30\n  spider-ik fk --input angles.csv --format json"
    )]
    Fk(FkArgs),
    /// The reachable segment of a straight foot path through the neutral foot position.
    #[command(
        allow_negative_numbers = true,
        after_help = "Example:\n  spider-ik reach --leg 1 --direction forward --height -110"
    )]
    Reach(ReachArgs),
    /// Validate a robot file and print a summary (or the resolved robot as JSON).
    #[command(
        after_help = "Examples:\n  spider-ik check-robot\n  spider-ik --robot robots/mine.yaml check-robot --format json > resolved.json"
    )]
    CheckRobot(CheckRobotArgs),
    /// A leg's reachable region in its vertical plane, with the joint limits; --plot draws it.
    #[command(after_help = "Example:\n  spider-ik workspace --leg 1 --plot out/leg1-reach.png")]
    Workspace(WorkspaceArgs),
    /// Estimate joint zero offsets (and links, mount) from measured foot positions.
    #[command(
        after_help = "Examples:\n  spider-ik calibrate --measurements docs/examples/calibration.csv\n  spider-ik calibrate --measurements jig.csv --params offsets+links --write robots/mine.yaml"
    )]
    Calibrate(super::calibrate::CalibrateArgs),
    /// Write the robot as URDF (ROS, PyBullet, MuJoCo): links, revolute joints, limits, visuals, inertias.
    #[command(
        after_help = "Examples:\n  spider-ik urdf --output out/spider.urdf\n  spider-ik --robot robots/mine.yaml urdf > mine.urdf"
    )]
    Urdf(UrdfArgs),
    #[command(flatten)]
    Shell(ShellCommand),
}

#[derive(Debug, clap::Args)]
struct UrdfArgs {
    /// Output file (default stdout); written only when complete.
    #[arg(long, value_name = "FILE")]
    output: Option<PathBuf>,
}

#[derive(Debug, clap::Args)]
struct WorkspaceArgs {
    /// Leg: 1..4 or FR, FL, BL, BR.
    #[arg(long, value_parser = parse_leg)]
    leg: LegId,
    /// Draw the reach map into FILE (.png or .svg).
    #[arg(long, value_name = "FILE")]
    plot: Option<PathBuf>,
    /// Image size in pixels, WIDTHxHEIGHT.
    #[arg(long, value_name = "WxH", default_value = "1000x800", value_parser = parse_size)]
    size: (u32, u32),
    /// Sampling step of the femur and tibia angles (degrees).
    #[arg(long, value_name = "DEG", default_value_t = 1.0)]
    step: f64,
    /// Mark this gait's stance height and the part of the leg's reach it
    /// uses on the map (a gait file or a name in gaits/).
    #[arg(long, value_name = "GAIT")]
    gait: Option<String>,
}

#[derive(Debug, clap::Args)]
struct SolveArgs {
    /// Leg: 1..4 or FR, FL, BL, BR (required for a single target).
    #[arg(long, value_parser = parse_leg)]
    leg: Option<LegId>,
    /// Frame of the target: the leg's DH base frame or the body frame.
    #[arg(long, value_enum, default_value_t = FrameArg::Leg)]
    frame: FrameArg,
    /// Knee branch (default: the robot's `default_knee`).
    #[arg(long, value_enum)]
    knee: Option<KneeArg>,
    /// Angle unit of the output.
    #[arg(long, value_enum, default_value_t = UnitsArg::Deg)]
    units: UnitsArg,
    /// Output format (text for one target; csv or json lines for a batch).
    #[arg(long, value_enum)]
    format: Option<FormatArg>,
    /// Batch input: CSV with header `leg,x,y,z`, or `-` for stdin.
    #[arg(long, value_name = "FILE|-", conflicts_with_all = ["x", "y", "z"])]
    input: Option<PathBuf>,
    /// Output file (default stdout); written only when complete.
    #[arg(long, value_name = "FILE")]
    output: Option<PathBuf>,
    /// Batch: stop at the first malformed or unreachable row.
    #[arg(long)]
    strict: bool,
    /// Target x (mm).
    #[arg(required_unless_present = "input", allow_hyphen_values = true)]
    x: Option<f64>,
    /// Target y (mm).
    #[arg(required_unless_present = "input", allow_hyphen_values = true)]
    y: Option<f64>,
    /// Target z (mm).
    #[arg(required_unless_present = "input", allow_hyphen_values = true)]
    z: Option<f64>,
}

#[derive(Debug, clap::Args)]
struct FkArgs {
    /// Leg: 1..4 or FR, FL, BL, BR (required for a single set of angles).
    #[arg(long, value_parser = parse_leg)]
    leg: Option<LegId>,
    /// Angle unit of the input and output angles.
    #[arg(long, value_enum, default_value_t = UnitsArg::Deg)]
    units: UnitsArg,
    /// Output format (text for one set; csv or json lines for a batch).
    #[arg(long, value_enum)]
    format: Option<FormatArg>,
    /// Batch input: CSV with header `leg,q1,q2,q3`, or `-` for stdin.
    #[arg(long, value_name = "FILE|-", conflicts_with_all = ["q1", "q2", "q3"])]
    input: Option<PathBuf>,
    /// Output file (default stdout); written only when complete.
    #[arg(long, value_name = "FILE")]
    output: Option<PathBuf>,
    /// Batch: stop at the first malformed row or angle outside the limits.
    #[arg(long)]
    strict: bool,
    /// Coxa angle q1.
    #[arg(required_unless_present = "input", allow_hyphen_values = true)]
    q1: Option<f64>,
    /// Femur angle q2.
    #[arg(required_unless_present = "input", allow_hyphen_values = true)]
    q2: Option<f64>,
    /// Tibia angle q3.
    #[arg(required_unless_present = "input", allow_hyphen_values = true)]
    q3: Option<f64>,
}

#[derive(Debug, clap::Args)]
struct ReachArgs {
    /// Leg: 1..4 or FR, FL, BL, BR.
    #[arg(long, value_parser = parse_leg)]
    leg: LegId,
    /// Direction of the line in the body frame.
    #[arg(long, value_enum)]
    direction: DirectionArg,
    /// Body-frame height z of the line (mm), e.g. -110.
    #[arg(long, allow_hyphen_values = true)]
    height: f64,
    /// Knee branch (default: the robot's `default_knee`).
    #[arg(long, value_enum)]
    knee: Option<KneeArg>,
    /// Output format.
    #[arg(long, value_enum, default_value_t = FormatArg::Text)]
    format: FormatArg,
}

#[derive(Debug, clap::Args)]
struct CheckRobotArgs {
    /// `text` for a summary, `json` for the fully resolved robot.
    #[arg(long, value_enum, default_value_t = FormatArg::Text)]
    format: FormatArg,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum FrameArg {
    /// The leg's DH base frame.
    Leg,
    /// The body frame.
    Body,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum DirectionArg {
    Forward,
    Backward,
    Left,
    Right,
}

impl From<FrameArg> for FootFrame {
    fn from(f: FrameArg) -> Self {
        match f {
            FrameArg::Leg => FootFrame::Leg,
            FrameArg::Body => FootFrame::Body,
        }
    }
}

impl From<DirectionArg> for Direction {
    fn from(d: DirectionArg) -> Self {
        match d {
            DirectionArg::Forward => Direction::Forward,
            DirectionArg::Backward => Direction::Backward,
            DirectionArg::Left => Direction::Left,
            DirectionArg::Right => Direction::Right,
        }
    }
}

/// Runs `spider-ik` with parsed arguments.
pub fn run(cli: &Cli) -> Result<Exit, CliError> {
    cli.verbosity.apply();
    if let Command::Shell(c) = &cli.command {
        return super::shell::run::<Cli>(c);
    }
    let robot = cli.robot.load()?;
    let mut text = String::new();
    let exit = match &cli.command {
        Command::Solve(a) if a.input.is_some() => return solve_batch(&robot, a),
        Command::Fk(a) if a.input.is_some() => return fk_batch(&robot, a),
        Command::Solve(a) => {
            no_strict_without_input(a.strict)?;
            let exit = solve_one(&robot, a, &mut text)?;
            return print_to(a.output.as_deref(), &text).map(|_| exit);
        }
        Command::Fk(a) => {
            no_strict_without_input(a.strict)?;
            let exit = fk_one(&robot, a, &mut text)?;
            return print_to(a.output.as_deref(), &text).map(|_| exit);
        }
        Command::Reach(a) => reach(&robot, a, &mut text)?,
        Command::CheckRobot(a) => check_robot(&robot, &cli.robot.robot, a, &mut text)?,
        Command::Workspace(a) => workspace(&robot, a, &mut text)?,
        Command::Urdf(a) => return urdf(&robot, a),
        Command::Calibrate(a) => super::calibrate::run(&robot, &cli.robot.robot, a, &mut text)?,
        Command::Shell(_) => Exit::Success,
    };
    print_stdout(&text)?;
    Ok(exit)
}

/// `--strict` stops a batch at its first bad row; a single target has no
/// rows.
fn no_strict_without_input(strict: bool) -> Result<(), CliError> {
    if strict {
        return Err(CliError::usage(
            "--strict is for a batch: give --input FILE (a single target's failure already ends the command)",
        ));
    }
    Ok(())
}

/// The result of a single target: to stdout, or to `--output FILE`
/// (written only when complete).
fn print_to(output: Option<&std::path::Path>, text: &str) -> Result<(), CliError> {
    let Some(path) = output else {
        return print_stdout(text);
    };
    let mut out = Output::open(Some(path))?;
    out.write_all(text.as_bytes())
        .map_err(|e| super::write_error(&out.name(), e))?;
    out.commit()
}

/// `urdf`: to stdout, or a file written only when complete.
fn urdf(robot: &Robot, a: &UrdfArgs) -> Result<Exit, CliError> {
    let mut out = Output::open(a.output.as_deref())?;
    let urdf = crate::robot::urdf::to_urdf(robot);
    if let Err(e) = out.write_all(urdf.as_bytes()) {
        if is_broken_pipe(&e) {
            return Ok(Exit::Success);
        }
        return Err(super::write_error(&out.name(), e));
    }
    out.commit()?;
    if let Some(p) = &a.output {
        print_summary(&format!(
            "wrote {} ({} links, {} joints)\n",
            p.display(),
            1 + 4 * 4,
            4 * 4
        ))?;
    }
    Ok(Exit::Success)
}

fn need_leg(leg: Option<LegId>) -> Result<LegId, CliError> {
    leg.ok_or_else(|| {
        CliError::usage("--leg is required for a single target (1..4 or FR, FL, BL, BR)")
    })
}

fn json_line(value: &impl Serialize) -> String {
    // Serialising plain structs of numbers and strings cannot fail.
    let mut s = serde_json::to_string(value).unwrap_or_default();
    s.push('\n');
    s
}

fn fmt_f(v: f64) -> String {
    zmij::Buffer::new().format(v).to_string()
}

#[derive(Serialize)]
struct SolveJson<'a> {
    leg: u8,
    frame: &'a str,
    x: f64,
    y: f64,
    z: f64,
    knee: &'a str,
    coxa_turned: bool,
    units: &'a str,
    q1: f64,
    q2: f64,
    q3: f64,
    fk_error_mm: f64,
    status: &'a str,
}

fn solve_one(robot: &Robot, a: &SolveArgs, out: &mut String) -> Result<Exit, CliError> {
    let leg_id = need_leg(a.leg)?;
    let leg = robot.leg(leg_id);
    let (x, y, z) = (a.x.unwrap_or(0.0), a.y.unwrap_or(0.0), a.z.unwrap_or(0.0));
    let frame = FootFrame::from(a.frame);
    let knee: Knee = a.knee.map(Knee::from).unwrap_or(robot.default_knee);
    let sol = solve_target(robot, leg_id, [x, y, z], frame, knee)?;
    let target = Point3::new(x, y, z);
    let target_leg = match frame {
        FootFrame::Leg => target,
        FootFrame::Body => leg.leg_from_body_point(&target),
    };
    let fk_error_mm = (foot_leg(leg, &sol.q_rad) - target_leg).norm();
    let unit: AngleUnit = a.units.into();
    let q = sol.q_rad.map(|v| unit.from_rad(v));
    match a.format.unwrap_or(FormatArg::Text) {
        FormatArg::Text => {
            let _ = writeln!(
                out,
                "{leg_id}, knee {knee}{}: q1 = {:.6}, q2 = {:.6}, q3 = {:.6} {} (FK check {:.1e} mm)",
                if sol.coxa_turned { ", coxa turned" } else { "" },
                tidy(q[0], 6),
                tidy(q[1], 6),
                tidy(q[2], 6),
                unit.name(),
                fk_error_mm
            );
        }
        FormatArg::Csv => {
            let _ = writeln!(out, "leg,x,y,z,q1,q2,q3,status");
            let _ = writeln!(
                out,
                "{},{},{},{},{},{},{},ok",
                leg_id.number(),
                fmt_f(x),
                fmt_f(y),
                fmt_f(z),
                fmt_f(q[0]),
                fmt_f(q[1]),
                fmt_f(q[2])
            );
        }
        FormatArg::Json => out.push_str(&json_line(&SolveJson {
            leg: leg_id.number(),
            frame: match a.frame {
                FrameArg::Leg => "leg",
                FrameArg::Body => "body",
            },
            x,
            y,
            z,
            knee: knee.name(),
            coxa_turned: sol.coxa_turned,
            units: unit.name(),
            q1: q[0],
            q2: q[1],
            q3: q[2],
            fk_error_mm,
            status: "ok",
        })),
    }
    Ok(Exit::Success)
}

#[derive(Serialize)]
struct FkJson<'a> {
    leg: u8,
    units: &'a str,
    q1: f64,
    q2: f64,
    q3: f64,
    x: f64,
    y: f64,
    z: f64,
    x_body: f64,
    y_body: f64,
    z_body: f64,
    within_limits: bool,
}

/// FK of one set of angles. Angles outside the joint limits still give a
/// position, with a warning on stderr and exit status 1 (as in batches).
fn fk_one(robot: &Robot, a: &FkArgs, out: &mut String) -> Result<Exit, CliError> {
    let leg_id = need_leg(a.leg)?;
    let leg = robot.leg(leg_id);
    let unit: AngleUnit = a.units.into();
    let qin = [
        a.q1.unwrap_or(0.0),
        a.q2.unwrap_or(0.0),
        a.q3.unwrap_or(0.0),
    ];
    let answer = fk_target(robot, leg_id, qin, unit)?;
    let (q_rad, p_leg, p_body) = (answer.q_rad, answer.foot_leg, answer.foot_body);
    let outside: Vec<String> = (0..3)
        .filter(|&j| answer.outside_limits[j])
        .map(|j| {
            format!(
                "{} = {:.3} deg outside [{:.3}, {:.3}]",
                leg_id.joint_name(j + 1),
                rad_to_deg(q_rad[j]),
                rad_to_deg(leg.limits[j].min_rad),
                rad_to_deg(leg.limits[j].max_rad)
            )
        })
        .collect();
    match a.format.unwrap_or(FormatArg::Text) {
        FormatArg::Text => {
            let _ = writeln!(
                out,
                "{leg_id} leg frame:  x = {:.6}, y = {:.6}, z = {:.6} mm",
                tidy(p_leg.x, 6),
                tidy(p_leg.y, 6),
                tidy(p_leg.z, 6)
            );
            let _ = writeln!(
                out,
                "{leg_id} body frame: x = {:.6}, y = {:.6}, z = {:.6} mm",
                tidy(p_body.x, 6),
                tidy(p_body.y, 6),
                tidy(p_body.z, 6)
            );
        }
        FormatArg::Csv => {
            let _ = writeln!(out, "leg,q1,q2,q3,x,y,z,x_body,y_body,z_body,status");
            let status = match answer.first_outside() {
                None => "ok".to_string(),
                Some(j) => format!("limit_{}", leg_id.joint_name(j)),
            };
            let row: Vec<String> = [
                qin[0], qin[1], qin[2], p_leg.x, p_leg.y, p_leg.z, p_body.x, p_body.y, p_body.z,
            ]
            .iter()
            .map(|v| fmt_f(*v))
            .collect();
            let _ = writeln!(out, "{},{},{status}", leg_id.number(), row.join(","));
        }
        FormatArg::Json => out.push_str(&json_line(&FkJson {
            leg: leg_id.number(),
            units: unit.name(),
            q1: qin[0],
            q2: qin[1],
            q3: qin[2],
            x: p_leg.x,
            y: p_leg.y,
            z: p_leg.z,
            x_body: p_body.x,
            y_body: p_body.y,
            z_body: p_body.z,
            within_limits: outside.is_empty(),
        })),
    }
    if outside.is_empty() {
        Ok(Exit::Success)
    } else {
        super::warn(&format!("{leg_id}: {}", outside.join("; ")));
        Ok(Exit::Failure)
    }
}

fn batch_format(f: Option<FormatArg>) -> Result<BatchFormat, CliError> {
    match f {
        None | Some(FormatArg::Csv) => Ok(BatchFormat::Csv),
        Some(FormatArg::Json) => Ok(BatchFormat::JsonLines),
        Some(FormatArg::Text) => Err(CliError::usage(
            "--format text is for a single target; a batch writes csv or json (JSON lines)",
        )),
    }
}

type StreamFn = fn(
    &Robot,
    Box<dyn std::io::Read + Send>,
    &mut Output,
    &BatchOptions,
    &mut dyn FnMut(u64),
) -> Result<BatchSummary, BatchError>;

fn run_batch(
    robot: &Robot,
    input: &std::path::Path,
    output: Option<&std::path::Path>,
    opts: BatchOptions,
    stream: StreamFn,
) -> Result<Exit, CliError> {
    let name = if input.as_os_str() == "-" {
        "<stdin>".to_string()
    } else {
        input.display().to_string()
    };
    let (reader, len) = open_input(input)?;
    let mut out = Output::open(output)?;
    let out_name = out.name();
    let bar = progress_bar(len);
    let result = stream(robot, reader, &mut out, &opts, &mut |b| bar.set_position(b));
    bar.finish_and_clear();
    let summary = match result {
        Ok(s) => s,
        Err(BatchError::Write(e) | BatchError::Io(e)) if is_broken_pipe(&e) => {
            return Ok(Exit::Success);
        }
        Err(BatchError::Write(e)) => return Err(super::write_error(&out_name, e)),
        Err(BatchError::Row(f)) => {
            let exit = if matches!(
                f.status.as_str(),
                "malformed" | "non_finite" | "out_of_range"
            ) {
                Exit::Usage
            } else {
                Exit::Failure
            };
            return Err(CliError {
                message: format!("{name}:{}: {}", f.line, f.message),
                exit,
            });
        }
        Err(e) => return Err(CliError::usage(format!("{name}: {e}"))),
    };
    out.commit()?;
    if summary.failed == 0 {
        return Ok(Exit::Success);
    }
    let mut err = std::io::stderr().lock();
    for f in &summary.first_failures {
        let _ = writeln!(err, "{name}:{}: {} ({})", f.line, f.message, f.status);
    }
    let _ = writeln!(
        err,
        "{} of {} rows failed (marked in the status column)",
        summary.failed, summary.rows
    );
    Ok(Exit::Failure)
}

fn solve_batch(robot: &Robot, a: &SolveArgs) -> Result<Exit, CliError> {
    let opts = BatchOptions {
        frame: a.frame.into(),
        knee: a.knee.map(Knee::from),
        unit: a.units.into(),
        format: batch_format(a.format)?,
        strict: a.strict,
    };
    let input = a.input.as_deref().unwrap_or(std::path::Path::new("-"));
    run_batch(
        robot,
        input,
        a.output.as_deref(),
        opts,
        |r, i, o, opts, p| batch::solve_stream(r, i, o, opts, p),
    )
}

fn fk_batch(robot: &Robot, a: &FkArgs) -> Result<Exit, CliError> {
    let opts = BatchOptions {
        frame: FootFrame::Leg,
        knee: None,
        unit: a.units.into(),
        format: batch_format(a.format)?,
        strict: a.strict,
    };
    let input = a.input.as_deref().unwrap_or(std::path::Path::new("-"));
    run_batch(
        robot,
        input,
        a.output.as_deref(),
        opts,
        |r, i, o, opts, p| batch::fk_stream(r, i, o, opts, p),
    )
}

#[derive(Serialize)]
struct ReachJson<'a> {
    leg: u8,
    direction: &'a str,
    height_mm: f64,
    knee: &'a str,
    through_mm: [f64; 3],
    start_mm: [f64; 3],
    end_mm: [f64; 3],
    length_mm: f64,
}

fn reach(robot: &Robot, a: &ReachArgs, out: &mut String) -> Result<Exit, CliError> {
    if !a.height.is_finite() {
        return Err(CliError::usage(format!(
            "--height {} is not a finite number",
            a.height
        )));
    }
    if a.height.abs() > crate::kinematics::MAX_TARGET_MM {
        return Err(CliError::usage(format!(
            "--height {:e} mm is out of range (at most {} mm either way)",
            a.height,
            crate::kinematics::MAX_TARGET_MM
        )));
    }
    let knee = a.knee.map(Knee::from).unwrap_or(robot.default_knee);
    let dir: Direction = a.direction.into();
    let seg = reach_along(robot, a.leg, dir, a.height, Some(knee))
        .map_err(|e| CliError::failure(e.to_string()))?;
    let p3 = |p: Point3<f64>| [p.x, p.y, p.z];
    match a.format {
        FormatArg::Text => {
            let t3 = |p: Point3<f64>| [tidy(p.x, 3), tidy(p.y, 3), tidy(p.z, 3)];
            let (t, s, e) = (
                t3(seg.through_body),
                t3(seg.start_body()),
                t3(seg.end_body()),
            );
            let _ = writeln!(
                out,
                "{} {dir} at z = {:.3} mm (body frame, knee {knee}), through ({:.3}, {:.3}, {:.3}):",
                a.leg, a.height, t[0], t[1], t[2]
            );
            let _ = writeln!(out, "  start  ({:.3}, {:.3}, {:.3}) mm", s[0], s[1], s[2]);
            let _ = writeln!(out, "  end    ({:.3}, {:.3}, {:.3}) mm", e[0], e[1], e[2]);
            let _ = writeln!(out, "  length {:.3} mm", seg.length_mm());
        }
        FormatArg::Csv => {
            let _ = writeln!(
                out,
                "leg,direction,height,start_x,start_y,start_z,end_x,end_y,end_z,length"
            );
            let (s, e) = (seg.start_body(), seg.end_body());
            let _ = writeln!(
                out,
                "{},{dir},{},{},{},{},{},{},{},{}",
                a.leg.number(),
                fmt_f(a.height),
                fmt_f(s.x),
                fmt_f(s.y),
                fmt_f(s.z),
                fmt_f(e.x),
                fmt_f(e.y),
                fmt_f(e.z),
                fmt_f(seg.length_mm())
            );
        }
        FormatArg::Json => out.push_str(&json_line(&ReachJson {
            leg: a.leg.number(),
            direction: dir.name(),
            height_mm: a.height,
            knee: knee.name(),
            through_mm: p3(seg.through_body),
            start_mm: p3(seg.start_body()),
            end_mm: p3(seg.end_body()),
            length_mm: seg.length_mm(),
        })),
    }
    Ok(Exit::Success)
}

fn workspace(robot: &Robot, a: &WorkspaceArgs, out: &mut String) -> Result<Exit, CliError> {
    if !(a.step.is_finite() && (0.05..=30.0).contains(&a.step)) {
        return Err(CliError::usage(format!(
            "--step {} must be between 0.05 and 30 degrees",
            a.step
        )));
    }
    let map = crate::reach::workspace_map(robot, a.leg, a.step);
    let (mut r_lo, mut r_hi, mut z_lo, mut z_hi) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for &(r, z) in &map.points {
        r_lo = r_lo.min(r);
        r_hi = r_hi.max(r);
        z_lo = z_lo.min(z);
        z_hi = z_hi.max(z);
    }
    let _ = writeln!(
        out,
        "{}: {} samples every {} deg inside the femur and tibia limits; r {:.1} .. {:.1} mm, z {:.1} .. {:.1} mm (leg frame)",
        a.leg,
        map.points.len(),
        a.step,
        tidy(r_lo, 1),
        tidy(r_hi, 1),
        tidy(z_lo, 1),
        tidy(z_hi, 1)
    );
    if let Some(path) = &a.plot {
        let stance = match &a.gait {
            Some(g) => {
                let (_, spec) = super::gait::load_gait(g)?;
                let table = crate::gait::plan(robot, &spec)?;
                crate::reach::stance_on_map(robot, a.leg, &table)
            }
            None => None,
        };
        crate::plot::workspace_plot(&map, stance.as_ref(), path, a.size)?;
        let _ = writeln!(out, "wrote {}", path.display());
    }
    Ok(Exit::Success)
}

fn check_robot(
    robot: &Robot,
    path: &std::path::Path,
    a: &CheckRobotArgs,
    out: &mut String,
) -> Result<Exit, CliError> {
    match a.format {
        FormatArg::Json => {
            let mut s = serde_json::to_string_pretty(&robot.document()).unwrap_or_default();
            s.push('\n');
            out.push_str(&s);
        }
        FormatArg::Csv => {
            return Err(CliError::usage("check-robot prints text or json, not csv"));
        }
        FormatArg::Text => {
            let c = robot.body.com_body_mm;
            let _ = writeln!(
                out,
                "{}: robot '{}' is valid: 4 legs, mass {:.3} kg, CoM ({:.1}, {:.1}, {:.1}) mm, default knee {}",
                path.display(),
                robot.name,
                robot.body.mass_kg,
                tidy(c.x, 1),
                tidy(c.y, 1),
                tidy(c.z, 1),
                robot.default_knee
            );
            let _ = writeln!(
                out,
                "leg        mount x, y, z (mm)   yaw   L1/L2/L3 (mm)         reach   q1 limits    q2 limits    q3 limits    channels"
            );
            for leg in &robot.legs {
                let m = &leg.mount;
                let lim = |j: usize| {
                    format!(
                        "[{:.0}, {:.0}]",
                        rad_to_deg(leg.limits[j].min_rad),
                        rad_to_deg(leg.limits[j].max_rad)
                    )
                };
                let _ = writeln!(
                    out,
                    "{:<10} {:>6.1} {:>6.1} {:>5.1}  {:>6.1}  {:>5.1} {:>5.1} {:>5.1}  {:>7.1}  {:<12} {:<12} {:<12} {},{},{}",
                    format!("{} {}", leg.id.number(), leg.name),
                    tidy(m.x_mm, 1),
                    tidy(m.y_mm, 1),
                    tidy(m.z_mm, 1),
                    tidy(rad_to_deg(m.yaw_rad), 1),
                    leg.l1_mm(),
                    leg.l2_mm(),
                    leg.l3_mm(),
                    leg.reach_radius_mm(),
                    lim(0),
                    lim(1),
                    lim(2),
                    leg.servo[0].channel,
                    leg.servo[1].channel,
                    leg.servo[2].channel
                );
            }
        }
    }
    Ok(Exit::Success)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn verify_cli() {
        crate::cli::command::<Cli>().debug_assert();
    }
}
