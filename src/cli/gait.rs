//! `spider-gait`: generate, check and inspect crawl gaits.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use clap::{Parser, Subcommand, ValueEnum};

use spider_table::ValueUnit;

use super::shell::ShellCommand;
use super::{CliError, Exit, RobotArgs, console, parse_size, print_stdout, print_summary};
use crate::export::{ExportOptions, Format, GaitSource};
use crate::gait::{self, CheckReport, GaitSpec};
use crate::robot::{LegId, Robot, RobotSource};
use crate::table::GaitTable;
use crate::units::{rad_to_deg, tidy};

/// The folder of shipped gaits, relative to the working directory.
pub const GAITS_DIR: &str = "gaits";

/// Crawl-gait design for the spider robot.
#[derive(Debug, Parser)]
#[command(name = "spider-gait", version, about, long_about = None)]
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
    /// Print a gait's table: every frame's phase, feet, joints and margin.
    #[command(
        after_help = "Examples:\n  spider-gait generate forward\n  spider-gait generate gaits/left.yaml --format json > left.json"
    )]
    Generate(GenerateArgs),
    /// Run every check on gaits (default: all in gaits/); non-zero exit on any failure.
    #[command(
        after_help = "Examples:\n  spider-gait check\n  spider-gait check forward --no-sway   # what sway buys\n  spider-gait check docs/examples/paper-plain-forward.yaml   # the paper's plain sequence\n  spider-gait check --table edited.json   # a table, perhaps edited by hand"
    )]
    Check(CheckArgs),
    /// Print each leg's reachable segment along the travel direction and the part in use.
    #[command(after_help = "Example:\n  spider-gait reach forward")]
    Reach(ReachArgs),
    /// Write lookup tables (CSV, JSON, C header, binary) and a manifest for the controller.
    #[command(
        after_help = "Examples:\n  spider-gait export                      # robots/spider.yaml, every gait in gaits/, into out/\n  spider-gait export --units deg --format csv,c --delimiter tab\n  spider-gait export --gaits gaits/forward.yaml --budget 4096"
    )]
    Export(ExportArgs),
    /// Draw the charts of gaits (default: all in gaits/): joint angles (Figs. 7-10), margin, feet, swing, GIF.
    #[command(
        after_help = "Examples:\n  spider-gait plot                          # every gait into out/plots/\n  spider-gait plot forward --format svg --size 1200x800 --out report/"
    )]
    Plot(PlotArgs),
    /// Print a binary table's header and validate it, or check a whole exported set against its manifest (non-zero exit if invalid).
    #[command(
        after_help = "Examples:\n  spider-gait inspect out/forward.bin\n  spider-gait inspect out/            # every file against manifest.json"
    )]
    Inspect(InspectArgs),
    /// Search a gait file's free parameters for the fastest variant that passes every check, and write it.
    #[command(
        after_help = "Examples:\n  spider-gait tune forward                       # writes out/forward-tuned.yaml\n  spider-gait tune gaits/left.yaml --out my-left.yaml --top 6"
    )]
    Tune(super::tune::TuneArgs),
    /// Write one self-contained HTML page about gaits (default: all in gaits/): robot, checks, charts, a 3-D view, table sizes, board fit.
    #[command(
        after_help = "Examples:\n  spider-gait report                        # every gait in gaits/ into out/report.html\n  spider-gait report forward left --out /tmp/two.html\n  spider-gait report docs/examples/paper-plain-forward.yaml --no-transitions   # a gait that fails, and why"
    )]
    Report(ReportArgs),
    #[command(flatten)]
    Shell(ShellCommand),
}

#[derive(Debug, clap::Args)]
struct ReportArgs {
    /// Gait files or names (default: every *.yaml in gaits/).
    gaits: Vec<String>,
    /// The page to write (its folder must exist).
    #[arg(long, value_name = "FILE", default_value = "out/report.html")]
    out: PathBuf,
    /// Do not plan the transitions between the gaits (their sizes and
    /// board fit are then left out).
    #[arg(long)]
    no_transitions: bool,
}

#[derive(Debug, clap::Args)]
struct ExportArgs {
    /// Gait folders, files or names (default: gaits/).
    #[arg(long, value_name = "DIR|FILE", num_args = 1..)]
    gaits: Vec<String>,
    /// Output folder.
    #[arg(long, value_name = "DIR", default_value = "out")]
    out: PathBuf,
    /// Formats to write (comma-separated).
    #[arg(long, value_enum, value_delimiter = ',', default_values_t = [ExportFormat::Csv, ExportFormat::Json, ExportFormat::C, ExportFormat::Bin])]
    format: Vec<ExportFormat>,
    /// Units of the CSV, C header and binary values (JSON always has degrees and pwm_us).
    #[arg(long, value_enum, default_value_t = ExportUnits::Pwm)]
    units: ExportUnits,
    /// CSV delimiter (tab writes NAME.tsv).
    #[arg(long, value_enum, default_value_t = Delimiter::Comma)]
    delimiter: Delimiter,
    /// CSV form: labels (a header row, phase names) or numeric (no header
    /// row, phase codes 1-5: a 2-D numeric array for LabVIEW's Read
    /// Delimited Spreadsheet).
    #[arg(long, value_enum, default_value_t = CsvForm::Labels)]
    csv_form: CsvForm,
    /// Frames per swing for every gait (overrides the gait files; 3 to 1000).
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(3..=1000))]
    frames_per_swing: Option<u32>,
    /// Export gaits that fail their check, recording the failures in the manifest.
    #[arg(long)]
    force: bool,
    /// Fail when a gait's binary or C payload exceeds this many bytes.
    #[arg(long, value_name = "BYTES")]
    budget: Option<u64>,
    /// Largest foot error (mm) of the compact keyframe tables (keys-h,
    /// keys-bin), by FK of every played frame against the plan.
    #[arg(long, value_name = "MM", default_value_t = crate::export::keyframe::DEFAULT_MAX_ERROR_MM, value_parser = parse_max_error)]
    max_error_mm: f64,
    /// Check that the tables fit this board: uno, nano, mega2560, esp32,
    /// rp2040, sbrio, or a board file (docs/boards.md); fail, writing
    /// nothing, if they do not.
    #[arg(long, value_name = "BOARD|FILE", value_parser = parse_board)]
    board: Option<crate::export::board::Board>,
    /// Do not draw the plots into OUT/plots/ (nor write OUT/report.html).
    #[arg(long)]
    no_plots: bool,
    /// Do not write the report page OUT/report.html (docs/report.md).
    #[arg(long)]
    no_report: bool,
    /// Do not write the transition tables (OUT/transitions/A-to-B.*) that a
    /// controller plays to switch from gait A to gait B.
    #[arg(long)]
    no_transitions: bool,
    /// Plot size in pixels, WIDTHxHEIGHT.
    #[arg(long = "plot-size", value_name = "WxH", default_value = "1000x700", value_parser = parse_size)]
    plot_size: (u32, u32),
}

#[derive(Debug, clap::Args)]
struct PlotArgs {
    /// Gait files or names (default: every *.yaml in gaits/).
    gaits: Vec<String>,
    /// Output folder.
    #[arg(long, value_name = "DIR", default_value = "out/plots")]
    out: PathBuf,
    #[command(flatten)]
    style: PlotStyleArgs,
}

/// Options shared by `plot` and `export`.
#[derive(Debug, clap::Args)]
struct PlotStyleArgs {
    /// Image formats (comma-separated).
    #[arg(long = "plot-format", visible_alias = "format", value_enum, value_delimiter = ',', default_values_t = [PlotFormatArg::Png, PlotFormatArg::Svg])]
    formats: Vec<PlotFormatArg>,
    /// Image size in pixels, WIDTHxHEIGHT.
    #[arg(long, value_name = "WxH", default_value = "1000x700", value_parser = parse_size)]
    size: (u32, u32),
    /// Leave out the animated GIF.
    #[arg(long)]
    no_animation: bool,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum PlotFormatArg {
    /// PNG bitmap.
    Png,
    /// SVG vector graphics.
    Svg,
}

impl PlotStyleArgs {
    fn options(&self) -> crate::plot::PlotOptions {
        crate::plot::PlotOptions {
            formats: self
                .formats
                .iter()
                .map(|f| match f {
                    PlotFormatArg::Png => crate::plot::PlotFormat::Png,
                    PlotFormatArg::Svg => crate::plot::PlotFormat::Svg,
                })
                .collect(),
            size: self.size,
            animation: !self.no_animation,
        }
    }
}

#[derive(Debug, clap::Args)]
struct InspectArgs {
    /// A binary table written by `spider-gait export`, or the folder of an exported set.
    file: PathBuf,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum ExportFormat {
    /// CSV rows `frame,time_ms,phase,leg,L11..L43`.
    Csv,
    /// The JSON gait table with `pwm_us`.
    Json,
    /// C99 header.
    C,
    /// Checksummed binary.
    Bin,
    /// Compact keyframe table as a C header, with the player spider_keys.h.
    #[value(name = "keys-h")]
    KeysH,
    /// Compact keyframe table as a binary table (format version 4).
    #[value(name = "keys-bin")]
    KeysBin,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum CsvForm {
    /// A header row, phases by name.
    Labels,
    /// No header row, phases by code (1 sway, 2 lift, 3 carry, 4 place, 5 push).
    Numeric,
}

/// `--max-error-mm`: a positive number of millimetres.
fn parse_max_error(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 => Ok(v),
        _ => Err(format!(
            "'{s}' is not a positive number of millimetres (e.g. 0.5)"
        )),
    }
}

/// `--board`: a shipped profile or a board file.
fn parse_board(s: &str) -> Result<crate::export::board::Board, String> {
    crate::export::board::Board::find(s).map_err(|e| e.to_string())
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum ExportUnits {
    /// Servo pulse widths (µs, uint16).
    Pwm,
    /// Hundredths of a degree (int16).
    Deg,
    /// 1e-4 rad (int16).
    Rad,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum Delimiter {
    /// `,`
    Comma,
    /// Tab.
    Tab,
}

#[derive(Debug, clap::Args)]
struct PlanArgs {
    /// Plan without body sway (everything else as in the gait file), to see what sway buys.
    #[arg(long)]
    no_sway: bool,
}

#[derive(Debug, clap::Args)]
struct GenerateArgs {
    /// Gait file, or the name of one in gaits/ (forward, backward, left, right).
    gait: String,
    /// Output format.
    #[arg(long, value_enum, default_value_t = TableFormat::Table)]
    format: TableFormat,
    #[command(flatten)]
    plan: PlanArgs,
}

#[derive(Debug, clap::Args)]
struct CheckArgs {
    /// Gait files or names (default: every *.yaml in gaits/).
    gaits: Vec<String>,
    /// Check a gait table instead (JSON of `generate --format json` or an
    /// exported NAME.json, perhaps edited), as one cycle.
    #[arg(long, value_name = "TABLE.json", conflicts_with_all = ["gaits", "no_sway"])]
    table: Option<PathBuf>,
    #[command(flatten)]
    plan: PlanArgs,
}

#[derive(Debug, clap::Args)]
struct ReachArgs {
    /// Gait file or name.
    gait: String,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum TableFormat {
    /// Aligned text for reading.
    Table,
    /// `frame,time_ms,phase,leg,L11,…,L43` in degrees.
    Csv,
    /// The gait table document (docs/gait-format.md).
    Json,
}

/// Runs `spider-gait` with parsed arguments.
pub fn run(cli: &Cli) -> Result<Exit, CliError> {
    cli.verbosity.apply();
    // `inspect` reads a table only; everything else needs the robot.
    let robot = match &cli.command {
        Command::Shell(c) => return super::shell::run::<Cli>(c),
        Command::Inspect(a) => return inspect(&a.file),
        Command::Export(a) => {
            // A command that writes files: stdout only sums them up.
            let (robot, source) = cli.robot.load_with_source()?;
            let mut out = String::new();
            let exit = export(&robot, &source, a, &mut out)?;
            print_summary(&out)?;
            return Ok(exit);
        }
        _ => cli.robot.load()?,
    };
    let mut out = String::new();
    let exit = match &cli.command {
        Command::Generate(a) => {
            generate(&robot, a, &mut out)?;
            Exit::Success
        }
        Command::Check(a) => check(&robot, a, &mut out)?,
        Command::Tune(a) => super::tune::run(&robot, a, &mut out)?,
        Command::Report(a) => {
            let exit = report(&robot, &cli.robot.robot, a, &mut out)?;
            print_summary(&out)?;
            return Ok(exit);
        }
        Command::Plot(a) => {
            let exit = plot(&robot, a, &mut out)?;
            print_summary(&out)?;
            return Ok(exit);
        }
        Command::Reach(a) => {
            let (_, spec) = load_gait(&a.gait)?;
            let table = plan(&robot, &spec, &PlanArgs { no_sway: true })?;
            write_reach(&robot, &table, &mut out);
            Exit::Success
        }
        Command::Shell(_) | Command::Inspect(_) | Command::Export(_) => Exit::Success,
    };
    print_stdout(&out)?;
    Ok(exit)
}

/// `generate`: the table as text, CSV (the exported CSV in hundredths of a
/// degree, byte for byte) or JSON.
fn generate(robot: &Robot, a: &GenerateArgs, out: &mut String) -> Result<(), CliError> {
    let (_, spec) = load_gait(&a.gait)?;
    let table = plan(robot, &spec, &a.plan)?;
    match a.format {
        TableFormat::Table => write_table_text(&table, out),
        TableFormat::Csv => {
            let enc = crate::export::encode(robot, &table, ValueUnit::CentiDegrees)?;
            let bytes = crate::export::exporter(Format::Csv, b',', false).serialize(&enc)?;
            out.push_str(&String::from_utf8_lossy(&bytes));
        }
        TableFormat::Json => {
            let json = serde_json::to_string_pretty(&table.document())
                .map_err(|e| CliError::failure(format!("cannot encode JSON: {e}")))?;
            out.push_str(&json);
            out.push('\n');
        }
    }
    Ok(())
}

/// `check`: every gait is reported; a bad one does not hide the others.
fn check(robot: &Robot, a: &CheckArgs, out: &mut String) -> Result<Exit, CliError> {
    if let Some(path) = &a.table {
        return check_table(robot, path, out);
    }
    let names = if a.gaits.is_empty() {
        shipped_gaits()?
    } else {
        a.gaits.clone()
    };
    let mut exit = Exit::Success;
    for name in &names {
        let (path, spec) = match load_gait(name) {
            Ok(loaded) => loaded,
            Err(e) => {
                console::error(&e.message);
                let _ = writeln!(out, "{name}: cannot load (see the error above)\n  FAILED");
                exit = Exit::Usage;
                continue;
            }
        };
        match plan(robot, &spec, &a.plan) {
            Ok(table) => {
                let report = gait::check(robot, &table);
                if !report.passed() && exit == Exit::Success {
                    exit = Exit::Failure;
                }
                write_check(&path, &table, &report, out);
            }
            Err(e) => {
                console::error(&e.message);
                let _ = writeln!(
                    out,
                    "{}: cannot plan (see the error above)\n  FAILED",
                    path.display()
                );
                if exit == Exit::Success {
                    exit = Exit::Failure;
                }
            }
        }
    }
    Ok(exit)
}

/// `check --table FILE`: a table read back from its JSON, checked as a
/// cycle.
fn check_table(robot: &Robot, path: &Path, out: &mut String) -> Result<Exit, CliError> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| CliError::usage(format!("cannot read table '{}': {e}", path.display())))?;
    let doc: crate::table::TableDocument = serde_json::from_str(&text).map_err(|e| {
        CliError::usage(format!(
            "{}:{}:{}: not a spider-kit gait table: {e}",
            path.display(),
            e.line(),
            e.column()
        ))
    })?;
    let table = GaitTable::from_document(&doc, robot)
        .map_err(|e| CliError::usage(format!("{}: {e}", path.display())))?;
    let report = gait::check(robot, &table);
    write_check(path, &table, &report, out);
    Ok(if report.passed() {
        Exit::Success
    } else {
        Exit::Failure
    })
}

/// The gaits named by `--gaits` (folders, files or names; default gaits/).
fn gait_sources(args: &[String]) -> Result<Vec<GaitSource>, CliError> {
    let args = if args.is_empty() {
        vec![GAITS_DIR.to_string()]
    } else {
        args.to_vec()
    };
    let mut files: Vec<String> = Vec::new();
    for arg in &args {
        if Path::new(arg).is_dir() {
            files.extend(gait_files_in(Path::new(arg))?);
        } else {
            files.push(arg.clone());
        }
    }
    files
        .iter()
        .map(|f| load_gait(f).map(|(path, spec)| GaitSource { path, spec }))
        .collect()
}

impl ExportArgs {
    fn options(&self) -> ExportOptions {
        ExportOptions {
            transitions: !self.no_transitions,
            out_dir: self.out.clone(),
            formats: self
                .format
                .iter()
                .map(|f| match f {
                    ExportFormat::Csv => Format::Csv,
                    ExportFormat::Json => Format::Json,
                    ExportFormat::C => Format::CHeader,
                    ExportFormat::Bin => Format::Binary,
                    ExportFormat::KeysH => Format::KeysHeader,
                    ExportFormat::KeysBin => Format::KeysBinary,
                })
                .collect(),
            units: match self.units {
                ExportUnits::Pwm => ValueUnit::PwmMicroseconds,
                ExportUnits::Deg => ValueUnit::CentiDegrees,
                ExportUnits::Rad => ValueUnit::TenThousandthRadians,
            },
            delimiter: match self.delimiter {
                Delimiter::Comma => b',',
                Delimiter::Tab => b'\t',
            },
            csv_numeric: self.csv_form == CsvForm::Numeric,
            frames_per_swing: self.frames_per_swing,
            force: self.force,
            budget_bytes: self.budget,
            max_error_mm: self.max_error_mm,
            board: self.board.clone(),
        }
    }
}

fn export(
    robot: &Robot,
    robot_file: &RobotSource,
    a: &ExportArgs,
    out: &mut String,
) -> Result<Exit, CliError> {
    let gaits = gait_sources(&a.gaits)?;
    let spinner = console::spinner();
    let result = crate::export::export(robot, robot_file, &gaits, &a.options(), &mut |msg| {
        console::info(msg);
        spinner.set_message(msg.to_string())
    });
    spinner.finish_and_clear();
    let exported = result?;
    let failed = write_export_summary(&exported.manifest, &a.out, out);
    if !a.no_plots {
        let dir = a.out.join("plots");
        let opts = crate::plot::PlotOptions {
            size: a.plot_size,
            ..crate::plot::PlotOptions::default()
        };
        let mut count = 0;
        for (table, report) in exported.gaits.iter().zip(&exported.checks) {
            count += crate::plot::checked_gait_plots(robot, table, report, &dir, &opts)?.len();
        }
        let _ = writeln!(
            out,
            "drew {count} plots into {}/ (--no-plots to skip)",
            dir.display()
        );
        if !a.no_report {
            export_report(robot, robot_file, a, &exported, out)?;
        }
    }
    Ok(if failed { Exit::Failure } else { Exit::Success })
}

/// The report file of the main job.
pub const REPORT_FILE: &str = "report.html";

/// `export`'s OUT/report.html: the exported gaits and transitions, sized
/// in the export's own encoding.
fn export_report(
    robot: &Robot,
    robot_file: &RobotSource,
    a: &ExportArgs,
    exported: &crate::export::Exported,
    out: &mut String,
) -> Result<(), CliError> {
    let path = a.out.join(REPORT_FILE);
    console::info(&format!("writing {}", path.display()));
    let checks = &exported.checks;
    let m = &exported.manifest;
    let opts = a.options();
    let input = crate::report::ReportInput {
        robot,
        robot_file: &robot_file.path.display().to_string(),
        gaits: exported
            .gaits
            .iter()
            .zip(checks)
            .zip(&m.gaits)
            .map(|((table, check), record)| crate::report::GaitInput {
                source: &record.source,
                table,
                check,
            })
            .collect(),
        transitions: exported
            .transitions
            .iter()
            .zip(&m.transitions)
            .map(|(table, record)| crate::report::TransitionInput {
                table,
                passed: record.check.passed,
            })
            .collect(),
        encoding: crate::report::Encoding {
            units: opts.units,
            delimiter: opts.delimiter,
            csv_numeric: opts.csv_numeric,
            max_error_mm: opts.max_error_mm,
        },
        physics_dirs: vec![a.out.clone(), a.out.join("physics")],
    };
    let report = crate::report::build(&input).map_err(report_error)?;
    crate::report::write(&path, &report).map_err(report_error)?;
    let _ = writeln!(
        out,
        "wrote the report {} (--no-report to skip)",
        path.display()
    );
    Ok(())
}

/// The exit status of a report error: a chart or a file that cannot be
/// made is an output error (3).
fn report_error(e: crate::report::ReportError) -> CliError {
    CliError::output(e.to_string())
}

/// `report`: plan and check the gaits (and the transitions between them),
/// then write the page. A gait that fails its check is shown failing, and
/// the status is 1, as `check` gives.
fn report(
    robot: &Robot,
    robot_file: &Path,
    a: &ReportArgs,
    out: &mut String,
) -> Result<Exit, CliError> {
    let names = if a.gaits.is_empty() {
        shipped_gaits()?
    } else {
        a.gaits.clone()
    };
    let spinner = console::spinner();
    let mut planned: Vec<(String, GaitSpec, GaitTable, CheckReport)> = Vec::new();
    for name in &names {
        let (path, spec) = load_gait(name)?;
        if planned.iter().any(|p| p.1.name == spec.name) {
            return Err(CliError::usage(format!(
                "two gaits are named '{}'; gait names must be unique in one report",
                spec.name
            )));
        }
        spinner.set_message(format!("{}: planning", spec.name));
        let table = plan(robot, &spec, &PlanArgs { no_sway: false })?;
        let check = gait::check(robot, &table);
        planned.push((path.display().to_string(), spec, table, check));
    }
    let transitions = if a.no_transitions {
        Vec::new()
    } else {
        let set: Vec<(&GaitTable, &GaitSpec)> = planned.iter().map(|p| (&p.2, &p.1)).collect();
        gait::plan_transitions_between(robot, &set, &mut |m| spinner.set_message(m.to_string()))?
    };
    spinner.set_message("writing the report".to_string());
    let dir = match a.out.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let input = crate::report::ReportInput {
        robot,
        robot_file: &robot_file.display().to_string(),
        gaits: planned
            .iter()
            .map(|(source, _, table, check)| crate::report::GaitInput {
                source,
                table,
                check,
            })
            .collect(),
        transitions: transitions
            .iter()
            .map(|t| crate::report::TransitionInput {
                table: &t.table,
                passed: t.report.passed(),
            })
            .collect(),
        encoding: crate::report::Encoding::default(),
        physics_dirs: vec![dir.clone(), dir.join("physics")],
    };
    let built = crate::report::build(&input);
    spinner.finish_and_clear();
    let report = built.map_err(report_error)?;
    crate::report::write(&a.out, &report).map_err(report_error)?;
    let failing: Vec<&str> = report
        .gaits
        .iter()
        .filter(|g| !g.summary.passed())
        .map(|g| g.summary.name.as_str())
        .collect();
    let _ = writeln!(
        out,
        "wrote the report {}: {} gait{}{}, {} table{} sized",
        a.out.display(),
        report.gaits.len(),
        if report.gaits.len() == 1 { "" } else { "s" },
        match report.transitions.0 {
            0 => String::new(),
            n => format!(" and {n} transitions"),
        },
        report.sizes.len(),
        if report.sizes.len() == 1 { "" } else { "s" }
    );
    for g in report.gaits.iter().filter(|g| !g.summary.passed()) {
        let _ = writeln!(
            out,
            "  {}: FAILS {} checks (listed in the report)",
            g.summary.name,
            g.summary.failures.len()
        );
    }
    Ok(if failing.is_empty() {
        Exit::Success
    } else {
        Exit::Failure
    })
}

/// One table's compact form: keyframes, bytes, played error.
fn keys_summary(k: &crate::export::job::KeysRecord, frames: usize) -> String {
    format!(
        "keyframes: {} of {} leg-frames, {} bytes, played foot error {:.3} mm (bound {} mm), joints {:.3} deg",
        k.keyframes,
        4 * frames,
        k.bytes,
        k.max_foot_error_mm,
        k.max_error_mm,
        k.max_joint_error_deg
    )
}

/// The fit of the set on `--board`.
fn write_board_fit(fit: &crate::export::board::BoardFit, out: &mut String) {
    let memory = match fit.table_memory {
        crate::export::board::TableMemory::Flash => "flash",
        crate::export::board::TableMemory::Ram => "RAM",
    };
    for f in &fit.formats {
        let _ = writeln!(
            out,
            "board {}: {} tables {} bytes of {} left for tables ({} bytes of {memory} less {} kept for the firmware): fit, {} bytes to spare",
            fit.board,
            f.format,
            f.bytes,
            fit.table_bytes,
            fit.capacity_bytes,
            fit.reserve_bytes,
            fit.table_bytes - f.bytes
        );
    }
    if fit.formats.is_empty() {
        let _ = writeln!(
            out,
            "board {}: none of the exported formats is one it reads",
            fit.board
        );
    }
}

/// The summary of an export: per gait and transition, then the totals.
/// Returns true when a table failed its check (exported with --force).
fn write_export_summary(m: &crate::export::Manifest, dir: &Path, out: &mut String) -> bool {
    let forced = |passed: bool| {
        if passed {
            ""
        } else {
            ", FAILED its check (exported with --force)"
        }
    };
    let mut failed = false;
    for g in &m.gaits {
        let bin = g
            .files
            .iter()
            .find(|f| f.format == "bin")
            .map(|f| f.payload_bytes);
        let _ = writeln!(
            out,
            "{}: {} frames, stride {:.1} mm{}, margin {:.1} mm{}; quantisation ({}): joints {:.4} deg, feet {:.4} mm{}",
            g.name,
            g.frames,
            g.stride_mm,
            g.turn_deg_per_cycle
                .map(|t| format!(", turn {t:+.1} deg"))
                .unwrap_or_default(),
            tidy(g.min_stability_margin_mm, 1),
            forced(g.check.passed),
            g.quantisation.units,
            g.quantisation.max_joint_error_deg,
            g.quantisation.max_foot_error_mm,
            bin.map(|b| format!("; table payload {b} bytes"))
                .unwrap_or_default()
        );
        failed |= !g.check.passed;
        if let Some(k) = &g.keyframes {
            let _ = writeln!(out, "  {}", keys_summary(k, g.frames));
        }
        for f in &g.files {
            let _ = writeln!(
                out,
                "  {}/{} ({} bytes, payload {} bytes)",
                dir.display(),
                f.path,
                f.bytes,
                f.payload_bytes
            );
        }
    }
    if !m.transitions.is_empty() {
        let _ = writeln!(
            out,
            "transitions ({}/{}A-to-B.*, {} files):",
            dir.display(),
            crate::export::job::TRANSITIONS_DIR,
            m.transitions.iter().map(|g| g.files.len()).sum::<usize>()
        );
    }
    for g in &m.transitions {
        let _ = writeln!(
            out,
            "  {}: {} frames ({:.1} s), margin {:.1} mm{}{}",
            g.name,
            g.frames,
            g.cycle_time_ms / 1000.0,
            tidy(g.min_stability_margin_mm, 1),
            forced(g.check.passed),
            g.keyframes
                .as_ref()
                .map(|k| format!("; {}", keys_summary(k, g.frames)))
                .unwrap_or_default()
        );
        failed |= !g.check.passed;
    }
    let totals: Vec<String> = m
        .total_bytes
        .iter()
        .map(|(k, v)| format!("{k} {v}"))
        .collect();
    let _ = writeln!(
        out,
        "wrote {} files for {} gaits{} into {}/ (bytes per format: {}), manifest {}/{}",
        m.gaits
            .iter()
            .chain(&m.transitions)
            .map(|g| g.files.len())
            .sum::<usize>(),
        m.gaits.len(),
        match m.transitions.len() {
            0 => String::new(),
            n => format!(" and {n} transitions"),
        },
        dir.display(),
        totals.join(", "),
        dir.display(),
        crate::export::job::MANIFEST
    );
    for f in &m.support_files {
        let _ = writeln!(
            out,
            "  and {}/{} ({} bytes), the C player of the compact tables",
            dir.display(),
            f.path,
            f.bytes
        );
    }
    if let Some(fit) = &m.board {
        write_board_fit(fit, out);
    }
    failed
}

fn plot(robot: &Robot, a: &PlotArgs, out: &mut String) -> Result<Exit, CliError> {
    let names = if a.gaits.is_empty() {
        shipped_gaits()?
    } else {
        a.gaits.clone()
    };
    let opts = a.style.options();
    let spinner = console::spinner();
    let mut count = 0;
    for name in &names {
        let (_, spec) = load_gait(name)?;
        let table = plan(robot, &spec, &PlanArgs { no_sway: false })?;
        console::info(&format!("drawing {}", spec.name));
        spinner.set_message(format!("drawing {}", spec.name));
        let files = crate::plot::gait_plots(robot, &table, &a.out, &opts)?;
        count += files.len();
        let _ = writeln!(out, "{}: {} files", spec.name, files.len());
    }
    spinner.finish_and_clear();
    let _ = writeln!(out, "wrote {count} plots into {}/", a.out.display());
    Ok(Exit::Success)
}

/// `inspect DIR`: every file of the set against the manifest, and every
/// binary table through the validating loader.
fn inspect_set(dir: &Path) -> Result<Exit, CliError> {
    let Some(manifest) = crate::export::SetManifest::read(dir)? else {
        return Err(CliError::usage(format!(
            "'{}' has no {}: inspect one table file, or a folder that spider-gait export wrote",
            dir.display(),
            crate::export::job::MANIFEST
        )));
    };
    let files = manifest.check_all()?;
    let mut tables = 0;
    for rel in manifest.files().filter(|f| f.ends_with(".bin")) {
        let path = dir.join(rel);
        let bytes = std::fs::read(&path)
            .map_err(|e| CliError::usage(format!("cannot read '{}': {e}", path.display())))?;
        let valid = if rel.ends_with(".keys.bin") {
            spider_table::keys::decode(&bytes).map(|_| ())
        } else {
            spider_table::decode(&bytes).map(|_| ())
        };
        valid.map_err(|e| CliError::failure(format!("{}: invalid table: {e}", path.display())))?;
        tables += 1;
    }
    print_stdout(&format!(
        "{}: a complete table set: {files} files, each with the SHA-256 its manifest records; {tables} binary tables valid\n",
        dir.display()
    ))?;
    Ok(Exit::Success)
}

/// `inspect` of a compact keyframe table (`.keys.bin`, format version 4).
/// The lines `inspect` prints for every kind of table: what the file is,
/// the gait, the frames (with `frames_note` after them), the units
/// (with `units_note`), and the period.
fn write_table_head(
    out: &mut String,
    path: &Path,
    kind: &str,
    h: &spider_table::Header,
    (frames_note, units_note): (&str, &str),
) {
    let _ = writeln!(
        out,
        "{}: valid spider-kit {kind}, format version {}",
        path.display(),
        h.version
    );
    let _ = writeln!(out, "  gait        {} (id {})", h.name_str(), h.gait_id);
    let _ = writeln!(
        out,
        "  frames      {} x {} joints{frames_note}",
        h.frame_count,
        spider_table::JOINTS
    );
    let _ = writeln!(out, "  units       {}{units_note}", h.units.name());
    let _ = writeln!(
        out,
        "  period      {} us ({:.3} s per cycle)",
        h.frame_period_us,
        f64::from(h.frame_period_us) * f64::from(h.frame_count) / 1e6
    );
}

/// `inspect`'s channel line.
fn write_channels(out: &mut String, h: &spider_table::Header) {
    let _ = writeln!(
        out,
        "  channels    {}",
        h.channels
            .iter()
            .map(|c| c.to_string())
            .collect::<Vec<_>>()
            .join(" ")
    );
}

/// `inspect`'s last line: the first frame's values.
fn write_first_frame(out: &mut String, first: Option<[i32; spider_table::JOINTS]>) {
    if let Some(first) = first {
        let _ = writeln!(
            out,
            "  frame 0     {}",
            first
                .iter()
                .map(|v| v.to_string())
                .collect::<Vec<_>>()
                .join(" ")
        );
    }
}

fn inspect_keys(path: &Path, bytes: &[u8]) -> Result<Exit, CliError> {
    let view = spider_table::keys::decode(bytes)
        .map_err(|e| CliError::failure(format!("{}: invalid table: {e}", path.display())))?;
    let h = &view.header;
    let mut out = String::new();
    let keyframes = format!(", {} keyframes over the four legs", view.blob.keyframes());
    write_table_head(
        &mut out,
        path,
        "compact keyframe table",
        h,
        (&keyframes, ""),
    );
    write_channels(&mut out, h);
    let _ = writeln!(
        out,
        "  size        {} bytes (keys {} bytes), CRC-32 {:#010x} ok",
        bytes.len(),
        view.blob.bytes().len(),
        h.crc32
    );
    write_first_frame(&mut out, view.frame(0));
    print_stdout(&out)?;
    Ok(Exit::Success)
}

fn inspect(path: &Path) -> Result<Exit, CliError> {
    if path.is_dir() {
        return inspect_set(path);
    }
    let mut text = String::new();
    let out = &mut text;
    let bytes = std::fs::read(path)
        .map_err(|e| CliError::usage(format!("cannot read '{}': {e}", path.display())))?;
    if bytes.len() >= 10 && bytes[8..10] == spider_table::keys::KEYS_VERSION.to_le_bytes() {
        return inspect_keys(path, &bytes);
    }
    let view = spider_table::decode(&bytes)
        .map_err(|e| CliError::failure(format!("{}: invalid table: {e}", path.display())))?;
    let h = &view.header;
    let scale = format!(" (scale {} per LSB)", h.scale);
    write_table_head(out, path, "gait table", h, ("", &scale));
    let _ = writeln!(
        out,
        "  stride      {:.3} mm",
        f64::from(h.stride_um) / 1000.0
    );
    if h.turn_urad != 0 {
        let _ = writeln!(
            out,
            "  turn        {:+.3} deg per cycle ({} urad, counter-clockwise positive)",
            (f64::from(h.turn_urad) * 1e-6).to_degrees(),
            h.turn_urad
        );
    }
    write_channels(out, h);
    let _ = writeln!(
        out,
        "  size        {} bytes, CRC-32 {:#010x} ok",
        bytes.len(),
        h.crc32
    );
    if view.has_records() {
        let safe = (0..h.frame_count as usize)
            .filter(|&k| view.record(k).is_some_and(|r| r.all_feet_down()))
            .count();
        let last = view.record(h.frame_count as usize - 1);
        let _ = writeln!(
            out,
            "  records     stance, phase and body motion per frame; {safe} frames with all feet down; body at the end {}",
            last.map(|r| {
                let yaw = if h.version >= 3 {
                    format!(
                        ", yaw {:+.3} deg",
                        crate::units::rad_to_deg(f64::from(r.yaw_urad) * 1e-6)
                    )
                } else {
                    String::new()
                };
                format!(
                    "({:.3}, {:.3}, {:.3}) mm{yaw}",
                    f64::from(r.body_um[0]) / 1000.0,
                    f64::from(r.body_um[1]) / 1000.0,
                    f64::from(r.body_um[2]) / 1000.0
                )
            })
            .unwrap_or_default()
        );
    } else {
        let _ = writeln!(
            out,
            "  records     none (format version 1: no stance flags or body motion)"
        );
    }
    write_first_frame(out, view.frame(0));
    print_stdout(&text)?;
    Ok(Exit::Success)
}

/// Every `*.yaml` in a folder, sorted.
fn gait_files_in(dir: &Path) -> Result<Vec<String>, CliError> {
    let entries = std::fs::read_dir(dir).map_err(|e| {
        CliError::usage(format!("cannot list gait folder '{}': {e}", dir.display()))
    })?;
    let mut names: Vec<String> = entries
        .filter_map(|e| e.ok())
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|x| x == "yaml" || x == "yml"))
        .map(|p| p.display().to_string())
        .collect();
    names.sort();
    if names.is_empty() {
        return Err(CliError::usage(format!(
            "no gait files (*.yaml) in '{}'",
            dir.display()
        )));
    }
    Ok(names)
}

/// Every `*.yaml` in gaits/, sorted by name.
pub fn shipped_gaits() -> Result<Vec<String>, CliError> {
    gait_files_in(Path::new(GAITS_DIR))
}

/// Resolves a gait argument: a file, or a name in gaits/.
pub fn resolve_gait(arg: &str) -> Result<PathBuf, CliError> {
    let direct = PathBuf::from(arg);
    if direct.is_file() {
        return Ok(direct);
    }
    let named = Path::new(GAITS_DIR).join(format!("{arg}.yaml"));
    if !arg.contains(['/', '\\']) && named.is_file() {
        return Ok(named);
    }
    Err(CliError::usage(format!(
        "gait '{arg}' is neither a file nor the name of one in {GAITS_DIR}/ (e.g. forward, backward, left, right)"
    )))
}

/// Loads a gait given as a file or a name.
pub fn load_gait(arg: &str) -> Result<(PathBuf, GaitSpec), CliError> {
    let path = resolve_gait(arg)?;
    let spec = gait::load(&path)?;
    Ok((path, spec))
}

fn plan(robot: &Robot, spec: &GaitSpec, args: &PlanArgs) -> Result<GaitTable, CliError> {
    let mut spec = spec.clone();
    if args.no_sway {
        spec.sway = false;
    }
    Ok(gait::plan(robot, &spec)?)
}

fn phase_leg(table: &GaitTable, frame: usize) -> String {
    let f = &table.frames[frame];
    match f.swing_leg {
        Some(l) => format!("{} of {l}", f.phase.name()),
        None => f.phase.name().to_string(),
    }
}

/// `, turn 30.0 deg/cycle left (5.5 deg/s)` for a turning table, else
/// nothing.
fn turn_note(table: &GaitTable) -> String {
    match table.turn {
        None => String::new(),
        Some(t) => format!(
            ", turn {:.1} deg/cycle {} ({:.1} deg/s)",
            rad_to_deg(t.angle_rad.abs()),
            if t.angle_rad >= 0.0 { "left" } else { "right" },
            table.turn_rate_deg_s().abs()
        ),
    }
}

fn write_check(path: &Path, table: &GaitTable, report: &CheckReport, out: &mut String) {
    let (m, mf) = report.min_margin;
    let (speed, sf, sleg, sj) = report.max_joint_speed;
    let _ = writeln!(
        out,
        "{}: gait '{}': stride {:.1} mm, cycle {:.0} ms, speed {:.1} mm/s{}, {} frames",
        path.display(),
        table.gait_name,
        table.stride_mm,
        table.cycle_time_ms,
        table.speed_mm_s(),
        turn_note(table),
        table.frames.len()
    );
    let _ = writeln!(
        out,
        "  min stability margin {:.1} mm at frame {mf} ({}), required {:.1} mm; fastest joint {} at {:.0} deg/s (frame {sf})",
        tidy(m, 1),
        phase_leg(table, mf),
        table.required_margin_mm,
        sleg.joint_name(sj),
        speed
    );
    let (zmp, zf) = report.min_zmp_margin;
    let (accel, af, aleg, aj) = report.max_joint_accel;
    let _ = writeln!(
        out,
        "  min zero-moment-point margin {:.1} mm at frame {zf} ({}); fastest joint acceleration {} at {:.0} deg/s^2 (frame {af})",
        tidy(zmp, 1),
        phase_leg(table, zf),
        aleg.joint_name(aj),
        accel
    );
    if let Some(load) = report.max_servo_load {
        let _ = writeln!(
            out,
            "  servo load (static estimate): at most {:.0} % of stall torque (allowed {:.0} %), {} {:.2} N·m at frame {} ({})",
            load.fraction * 100.0,
            load.limit_fraction * 100.0,
            load.leg.joint_name(load.joint),
            load.torque_nm,
            load.frame,
            phase_leg(table, load.frame)
        );
    }
    if let Some(sag) = report.sag {
        let (d, frame, leg, joint) = sag.max_deflection;
        let clearance = match sag.min_clearance {
            Some((mm, planned, f, swing)) => format!(
                "swing clearance at least {mm:.1} mm (planned {planned:.1}, required {:.1}), {swing} at frame {f}",
                sag.required_clearance_mm
            ),
            None => "no carry frames".to_string(),
        };
        let _ = writeln!(
            out,
            "  servo sag (static estimate): {clearance}; body up to {:.1} mm lower and {:.1} deg tilted; {} deflects up to {d:.1} deg at frame {frame}",
            sag.max_drop.0,
            sag.max_tilt.0,
            leg.joint_name(joint),
        );
    }
    const SHOWN: usize = 12;
    for issue in report.issues.iter().take(SHOWN) {
        let _ = writeln!(out, "  FAIL {issue}");
    }
    if report.issues.len() > SHOWN {
        let _ = writeln!(
            out,
            "  ... and {} more failures",
            report.issues.len() - SHOWN
        );
    }
    let _ = writeln!(
        out,
        "  {}",
        if report.passed() {
            "PASS".to_string()
        } else {
            // Per kind in check order, so that no kind hides behind the
            // lines shown.
            let mut kinds: Vec<(&str, usize)> = Vec::new();
            for i in &report.issues {
                match kinds.last_mut() {
                    Some((name, n)) if *name == i.kind.name() => *n += 1,
                    _ => kinds.push((i.kind.name(), 1)),
                }
            }
            let kinds: Vec<String> = kinds.iter().map(|(k, n)| format!("{k} {n}")).collect();
            format!(
                "FAILED: {} failed checks ({})",
                report.issues.len(),
                kinds.join(", ")
            )
        }
    );
}

fn write_reach(robot: &Robot, table: &GaitTable, out: &mut String) {
    let _ = writeln!(
        out,
        "gait '{}' on '{}': direction ({:.3}, {:.3}), stance height {:.1} mm, reach fraction {}, clearance {:.1} mm, stride {:.3} mm{}",
        table.gait_name,
        robot.name,
        table.direction_body.x,
        table.direction_body.y,
        table.stance_height_mm,
        table.reach_fraction,
        table.reach_clearance_mm,
        table.stride_mm,
        match table.turn {
            None => String::new(),
            Some(t) => format!(
                ", turn {:.3} deg per cycle about ({:.1}, {:.1}) (reach arcs)",
                rad_to_deg(t.angle_rad),
                t.centre_body_mm.x,
                t.centre_body_mm.y
            ),
        }
    );
    let p = |v: &nalgebra::Point3<f64>| format!("({:.1}, {:.1})", tidy(v.x, 1), tidy(v.y, 1));
    let clearance = if table.reach_clearance_mm > 0.0 {
        format!(
            " of what lies {:.1} mm inside its ends",
            table.reach_clearance_mm
        )
    } else {
        String::new()
    };
    for r in &table.reach {
        // Along the line, or along the arc about the turning centre.
        let length = |a: &nalgebra::Point3<f64>, b: &nalgebra::Point3<f64>| match table.turn {
            None => (b - a).norm(),
            Some(t) => {
                let (u, v) = (a.xy() - t.centre_body_mm, b.xy() - t.centre_body_mm);
                let angle = (u.x * v.y - u.y * v.x).atan2(u.dot(&v)).abs();
                angle * u.norm()
            }
        };
        let seg_len = length(&r.segment_start_mm, &r.segment_end_mm);
        let used_len = length(&r.used_start_mm, &r.used_end_mm);
        let _ = writeln!(
            out,
            "{}: segment {} -> {} ({:.1} mm); uses the {} {:.0}%{}: {} -> {} ({:.1} mm); stroke {} -> {}",
            r.leg,
            p(&r.segment_start_mm),
            p(&r.segment_end_mm),
            seg_len,
            r.used_part.name(),
            table.reach_fraction * 100.0,
            clearance,
            p(&r.used_start_mm),
            p(&r.used_end_mm),
            used_len,
            p(&r.stroke_back_mm),
            p(&r.stroke_front_mm)
        );
    }
}

fn joint_cells(q: Option<[f64; 3]>) -> [String; 3] {
    match q {
        Some(q) => q.map(|v| format!("{:.3}", tidy(rad_to_deg(v), 3))),
        None => [(); 3].map(|_| "n/a".to_string()),
    }
}

fn write_table_text(table: &GaitTable, out: &mut String) {
    let _ = writeln!(
        out,
        "gait '{}' on '{}': {} frames, period {:.3} ms, stride {:.3} mm{}, angles in degrees",
        table.gait_name,
        table.robot_name,
        table.frames.len(),
        table.frame_period_ms,
        table.stride_mm,
        turn_note(table)
    );
    let mut header = format!(
        "{:>5} {:>9} {:<6} {:>3} {:>8} {:>8} {:>8}",
        "frame", "time_ms", "phase", "leg", "body_x", "body_y", "margin"
    );
    for leg in LegId::ALL {
        for j in 1..=3 {
            let _ = write!(header, " {:>8}", leg.joint_name(j));
        }
    }
    let _ = writeln!(out, "{header}");
    for f in &table.frames {
        let _ = write!(
            out,
            "{:>5} {:>9.1} {:<6} {:>3} {:>8.2} {:>8.2} {:>8.2}",
            f.index,
            f.time_ms,
            f.phase.name(),
            f.swing_leg
                .map(|l| l.number().to_string())
                .unwrap_or_else(|| "-".into()),
            tidy(f.body_world_mm.x, 2),
            tidy(f.body_world_mm.y, 2),
            tidy(f.stability_margin_mm, 2)
        );
        for q in f.joints_rad {
            for c in joint_cells(q) {
                let _ = write!(out, " {c:>8}");
            }
        }
        out.push('\n');
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn verify_cli() {
        crate::cli::command::<Cli>().debug_assert();
    }

    #[test]
    fn export_options_new_has_the_command_lines_defaults() {
        use clap::Parser as _;
        let cli = Cli::try_parse_from(["spider-gait", "export"]).unwrap();
        let Command::Export(args) = cli.command else {
            panic!("not an export: {:?}", cli.command);
        };
        let defaults = vec![Format::Csv, Format::Json, Format::CHeader, Format::Binary];
        assert_eq!(args.options(), ExportOptions::new("out", defaults));
    }
}
