//! `spider-run`: the reference controller, replaying a sensor trace or
//! walking a simulated world.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use clap::{Parser, Subcommand};

use super::shell::ShellCommand;
use super::{CliError, Exit, RobotArgs, console, parse_size, print_summary};
use crate::runtime::io::{ReplayFiles, write_sim_files};
use crate::runtime::sim::{self, Outcome};
use crate::runtime::trace::Trace;
use crate::runtime::{Policy, TableSet, policy};
use crate::units::tidy;

/// The default policy file, relative to the working directory.
pub const DEFAULT_POLICY: &str = "robots/controller.yaml";

/// The reference controller: plays exported tables with the paper's obstacle avoidance.
#[derive(Debug, Parser)]
#[command(name = "spider-run", version, about, long_about = None)]
pub struct Cli {
    #[command(flatten)]
    verbosity: super::VerbosityArgs,
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Play a recorded sensor trace: write the PWM command stream and the monitoring log.
    #[command(
        after_help = "Examples:\n  spider-gait export && spider-run replay --sensors docs/examples/trace-obstacle.csv\n  spider-run replay --tables out/ --sensors trace.csv --controller my-policy.yaml --out run1/"
    )]
    Replay(ReplayArgs),
    /// Walk a simulated 2-D world of obstacles: write the path, the events and a plot.
    #[command(
        after_help = "Examples:\n  spider-gait export && spider-run sim --world worlds/corridor.yaml\n  spider-run sim --world worlds/dead-end.yaml --out out/sim/dead-end"
    )]
    Sim(SimArgs),
    /// Play gait tables on a simulated robot with servo-like joints: does it really walk?
    #[command(
        after_help = "Exit status: 0 every gait walks by the criteria (docs/physics.md), 1 one does not, 2 bad input.\n\nExamples:\n  spider-run physics --gait forward\n  spider-gait export && spider-run physics --tables out --cycles 3 --out out/physics\n  spider-run physics --gait docs/examples/paper-plain-forward.yaml --format json"
    )]
    Physics(super::physics::PhysicsArgs),
    #[command(flatten)]
    Shell(ShellCommand),
}

#[derive(Debug, clap::Args)]
struct TableArgs {
    /// Folder of the exported tables (NAME.bin and transitions/A-to-B.bin).
    #[arg(long, value_name = "DIR", default_value = "out")]
    tables: PathBuf,
    /// Controller policy (YAML, docs/controller.md).
    #[arg(long, value_name = "FILE", default_value = DEFAULT_POLICY)]
    controller: PathBuf,
}

#[derive(Debug, clap::Args)]
struct ReplayArgs {
    #[command(flatten)]
    tables: TableArgs,
    #[command(flatten)]
    robot: RobotArgs,
    /// Sensor trace (CSV: time_ms,distance_cm,smoke,temperature_c, or one distance_NAME_cm column per sensor of the robot file).
    #[arg(long, value_name = "TRACE.csv")]
    sensors: PathBuf,
    /// Output folder: pwm.csv (time_ms,channel,pulse_us) and monitor.jsonl.
    #[arg(long, value_name = "DIR", default_value = "out/replay")]
    out: PathBuf,
}

#[derive(Debug, clap::Args)]
struct SimArgs {
    #[command(flatten)]
    tables: TableArgs,
    #[command(flatten)]
    robot: RobotArgs,
    /// World file (YAML, docs/controller.md).
    #[arg(long, value_name = "WORLD.yaml")]
    world: PathBuf,
    /// Output folder (default: out/sim/WORLD-NAME): path.csv, events.jsonl, path.png, path.svg.
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
    /// Plot size in pixels, WIDTHxHEIGHT.
    #[arg(long = "plot-size", value_name = "WxH", default_value = "1000x700", value_parser = parse_size)]
    plot_size: (u32, u32),
}

/// Runs the parsed command line; the text goes to stdout.
pub fn run(cli: &Cli) -> Result<Exit, CliError> {
    cli.verbosity.apply();
    let mut out = String::new();
    let exit = match &cli.command {
        Command::Replay(a) => replay(a, &mut out)?,
        Command::Sim(a) => simulate(a, &mut out)?,
        Command::Physics(a) => {
            // The report is the answer: printed even with --quiet.
            let exit = super::physics::run(a, &mut out)?;
            super::output::print_stdout(&out)?;
            return Ok(exit);
        }
        Command::Shell(c) => return super::shell::run::<Cli>(c),
    };
    // Both commands write files; stdout sums them up.
    print_summary(&out)?;
    Ok(exit)
}

fn load_tables(dir: &Path, policy: &Policy) -> Result<TableSet, CliError> {
    let set = console::timed(&format!("loaded the tables of '{}'", dir.display()), || {
        TableSet::load(dir, &policy.gaits())
    })?;
    for t in set.all() {
        console::info(&format!(
            "  {} ({} frames, CRC-32 {:#010x})",
            t.path.display(),
            t.frame_count(),
            t.crc32
        ));
    }
    Ok(set)
}

fn create_dir(dir: &Path) -> Result<(), CliError> {
    std::fs::create_dir_all(dir).map_err(|e| {
        CliError::output(format!(
            "cannot create output folder '{}': {e}",
            dir.display()
        ))
    })
}

fn replay(a: &ReplayArgs, out: &mut String) -> Result<Exit, CliError> {
    // Inputs first (the trace is checked whole, its times against the
    // longest replay), then the tables.
    let policy = policy::load(&a.tables.controller)?;
    let robot = a.robot.load()?;
    let mut trace = Trace::load(&a.sensors, &robot.sensors.ultrasonic)?;
    let tables = load_tables(&a.tables.tables, &policy)?;
    let mut controller =
        crate::runtime::Controller::new(&tables, policy).map_err(CliError::failure)?;
    create_dir(&a.out)?;
    let mut files = ReplayFiles::create(&a.out)?;
    let end = trace.end_us();
    let summary = console::timed("replayed the trace", || {
        crate::runtime::run(
            &mut controller,
            &mut trace,
            &mut files.pwm,
            &mut files.log,
            &crate::runtime::RunEnd {
                at_us: end,
                reason: "end of trace".to_string(),
                when_stopped: false,
            },
        )
    })?;
    // Both files appear only when the whole run has been written.
    let [pwm, log] = files.commit()?;
    let _ = writeln!(
        out,
        "replayed {} ms of '{}': {} frames; {}{}",
        tidy(summary.end_us as f64 / 1000.0, 3),
        a.sensors.display(),
        summary.frames,
        summary.reason,
        if summary.stopped {
            " (the robot stopped walking before: no gait could move on)"
        } else {
            ""
        }
    );
    let _ = writeln!(out, "  {} (time_ms,channel,pulse_us)", pwm.display());
    let _ = writeln!(out, "  {} (monitoring log, JSON lines)", log.display());
    Ok(Exit::Success)
}

fn simulate(a: &SimArgs, out: &mut String) -> Result<Exit, CliError> {
    let robot = a.robot.load()?;
    let world = sim::world::load(&a.world)?;
    let policy = policy::load(&a.tables.controller)?;
    let tables = load_tables(&a.tables.tables, &policy)?;
    let spinner = console::spinner();
    spinner.set_message(format!("simulating {}", world.name));
    let report = console::timed(&format!("simulated '{}'", world.name), || {
        sim::simulate(&robot, &world, &tables, policy)
    });
    spinner.finish_and_clear();
    let report = report?;
    let dir = a
        .out
        .clone()
        .unwrap_or_else(|| Path::new("out/sim").join(&world.name));
    create_dir(&dir)?;
    let mut files: Vec<PathBuf> = write_sim_files(&dir, &report, &tables)?.into();
    files.extend(crate::plot::sim_plots(&world, &report, &dir, a.plot_size)?);
    let _ = writeln!(
        out,
        "{}: {} after {:.1} s ({}), {} frames, body moved {:.0} mm",
        world.name,
        report.outcome.name(),
        report.run.end_us as f64 / 1e6,
        report.run.reason,
        report.run.frames,
        report.distance_mm
    );
    let gaits: Vec<&str> = report.gaits_used.iter().map(|g| g.name()).collect();
    let _ = writeln!(out, "  gaits used: {}", gaits.join(", "));
    if let Some(d) = report.min_sensor_distance_cm {
        let _ = writeln!(out, "  closest obstacle seen by the sensor: {:.1} cm", d);
    }
    if let Some((d, name)) = &report.min_clearance_mm {
        let _ = writeln!(out, "  smallest footprint clearance: {:.1} mm ({name})", d);
    }
    for f in files {
        let _ = writeln!(out, "  {}", f.display());
    }
    Ok(match report.outcome {
        Outcome::GoalReached => Exit::Success,
        _ if world.goal.is_none() && !matches!(report.outcome, Outcome::Collision { .. }) => {
            Exit::Success
        }
        _ => Exit::Failure,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn verify_cli() {
        crate::cli::command::<Cli>().debug_assert();
    }
}
