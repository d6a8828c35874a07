//! `spider-run`: the reference controller, replaying a sensor trace or
//! walking a simulated world.

use std::fmt::Write as _;
use std::io::Write as _;
use std::path::{Path, PathBuf};

use clap::{Parser, Subcommand};

use super::{CliError, Exit, Output, RobotArgs, tidy};
use crate::runtime::io::{CsvServoStream, JsonLinesLog};
use crate::runtime::trace::Trace;
use crate::runtime::{Policy, RunError, TableError, TableId, TableSet, policy};
use crate::sim::{self, Outcome, SimError, SimReport, World};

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
    /// Print a shell completion script (bash, zsh, fish, powershell, elvish).
    #[command(
        after_help = "Example:\n  spider-run completions bash > ~/.local/share/bash-completion/completions/spider-run"
    )]
    Completions(super::shell::CompletionsArgs),
    /// Print the man page, or write one per subcommand into a folder.
    #[command(
        after_help = "Examples:\n  spider-run man | man -l -\n  spider-run man --out ~/.local/share/man/man1"
    )]
    Man(super::shell::ManArgs),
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
    /// Sensor trace (CSV: time_ms,distance_cm,smoke,temperature_c).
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
    #[arg(long = "plot-size", value_name = "WxH", default_value = "1000x700", value_parser = super::gait::parse_size)]
    plot_size: (u32, u32),
}

/// Runs the parsed command line; the text goes to stdout.
pub fn run(cli: &Cli) -> Result<Exit, CliError> {
    cli.verbosity.apply();
    let mut out = String::new();
    let exit = match &cli.command {
        Command::Replay(a) => replay(a, &mut out)?,
        Command::Sim(a) => simulate(a, &mut out)?,
        Command::Completions(a) => return super::shell::completions::<Cli>(a),
        Command::Man(a) => return super::shell::man::<Cli>(a),
    };
    // Both commands write files; stdout sums them up.
    super::print_summary(&out)?;
    Ok(exit)
}

fn load_policy(path: &Path) -> Result<Policy, CliError> {
    policy::load(path).map_err(|e| CliError::usage(e.to_string()))
}

fn load_tables(dir: &Path, policy: &Policy) -> Result<TableSet, CliError> {
    let set = super::timed(&format!("loaded the tables of '{}'", dir.display()), || {
        TableSet::load(dir, &policy.gaits())
    })
    .map_err(|e| match e {
        TableError::Read { .. } => CliError::usage(e.to_string()),
        _ => CliError::failure(e.to_string()),
    })?;
    for t in set.all() {
        super::info(&format!(
            "  {} ({} frames, CRC-32 {:#010x})",
            t.path.display(),
            t.frame_count(),
            t.crc32
        ));
    }
    Ok(set)
}

fn run_error(e: RunError) -> CliError {
    match e {
        RunError::Sensor(_) => CliError::usage(e.to_string()),
        RunError::Write { .. } => CliError::usage(e.to_string()),
    }
}

fn create_dir(dir: &Path) -> Result<(), CliError> {
    std::fs::create_dir_all(dir).map_err(|e| {
        CliError::usage(format!(
            "cannot create output folder '{}': {e}",
            dir.display()
        ))
    })
}

fn replay(a: &ReplayArgs, out: &mut String) -> Result<Exit, CliError> {
    let policy = load_policy(&a.tables.controller)?;
    let tables = load_tables(&a.tables.tables, &policy)?;
    let mut trace = Trace::load(&a.sensors).map_err(|e| CliError::usage(e.to_string()))?;
    let mut controller =
        crate::runtime::Controller::new(&tables, policy).map_err(CliError::failure)?;
    create_dir(&a.out)?;
    let pwm_path = a.out.join("pwm.csv");
    let log_path = a.out.join("monitor.jsonl");
    let pwm_name = pwm_path.display().to_string();
    let log_name = log_path.display().to_string();
    let mut pwm =
        CsvServoStream::new(Output::open(Some(&pwm_path))?, &pwm_name).map_err(run_error)?;
    let mut log = JsonLinesLog::new(Output::open(Some(&log_path))?, &log_name);
    let end = trace.end_us();
    let summary = super::timed("replayed the trace", || {
        crate::runtime::run(
            &mut controller,
            &mut trace,
            &mut pwm,
            &mut log,
            &crate::runtime::RunEnd {
                at_us: end,
                reason: "end of trace".to_string(),
                when_stopped: false,
            },
        )
    })
    .map_err(run_error)?;
    // Both files appear only when the whole run has been written.
    pwm.finish().map_err(run_error)?.commit()?;
    log.finish().map_err(run_error)?.commit()?;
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
    let _ = writeln!(out, "  {pwm_name} (time_ms,channel,pulse_us)");
    let _ = writeln!(out, "  {log_name} (monitoring log, JSON lines)");
    Ok(Exit::Success)
}

fn simulate(a: &SimArgs, out: &mut String) -> Result<Exit, CliError> {
    let robot = a.robot.load()?;
    let world = sim::world::load(&a.world).map_err(|e| CliError::usage(e.to_string()))?;
    let policy = load_policy(&a.tables.controller)?;
    let tables = load_tables(&a.tables.tables, &policy)?;
    let spinner = super::spinner();
    spinner.set_message(format!("simulating {}", world.name));
    let report = super::timed(&format!("simulated '{}'", world.name), || {
        sim::simulate(&robot, &world, &tables, policy)
    });
    spinner.finish_and_clear();
    let report = report.map_err(|e| match e {
        SimError::Run(e) => run_error(e),
        SimError::Mismatch(_) | SimError::Controller(_) => CliError::failure(e.to_string()),
        _ => CliError::usage(e.to_string()),
    })?;
    let dir = a
        .out
        .clone()
        .unwrap_or_else(|| Path::new("out/sim").join(&world.name));
    create_dir(&dir)?;
    let files = write_sim_outputs(&dir, &world, &tables, &report, a.plot_size)?;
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

fn table_name(tables: &TableSet, id: TableId) -> &str {
    let t = match id {
        TableId::Gait(g) => tables.gait(g),
        TableId::Transition(a, b) => tables.transition(a, b),
    };
    t.map_or("?", |t| t.name.as_str())
}

fn write_sim_outputs(
    dir: &Path,
    world: &World,
    tables: &TableSet,
    report: &SimReport,
    size: (u32, u32),
) -> Result<Vec<PathBuf>, CliError> {
    let write_err = |p: &Path, e: std::io::Error| super::write_error(&p.display().to_string(), e);
    let path_csv = dir.join("path.csv");
    let mut f = Output::open(Some(&path_csv))?;
    let mut text = String::from("time_ms,x_mm,y_mm,table,frame,sensor_cm,clearance_mm\n");
    for p in &report.path {
        let _ = writeln!(
            text,
            "{}.{:03},{:.3},{:.3},{},{},{},{:.3}",
            p.t_us / 1000,
            p.t_us % 1000,
            tidy(p.body_mm.x, 3),
            tidy(p.body_mm.y, 3),
            table_name(tables, p.table),
            p.frame,
            p.sensor_cm.map(|d| format!("{d:.2}")).unwrap_or_default(),
            if p.clearance_mm.is_finite() {
                p.clearance_mm
            } else {
                -1.0
            }
        );
    }
    f.write_all(text.as_bytes())
        .map_err(|e| write_err(&path_csv, e))?;
    let events_path = dir.join("events.jsonl");
    let mut log = Output::open(Some(&events_path))?;
    let mut lines = String::new();
    for e in &report.events {
        lines.push_str(&serde_json::to_string(e).unwrap_or_default());
        lines.push('\n');
    }
    log.write_all(lines.as_bytes())
        .map_err(|e| write_err(&events_path, e))?;
    let plots = crate::plot::sim_plots(world, report, tables, dir, size)
        .map_err(|e| CliError::usage(e.to_string()))?;
    f.commit()?;
    log.commit()?;
    let mut files = vec![path_csv, events_path];
    files.extend(plots);
    Ok(files)
}
