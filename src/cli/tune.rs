//! `spider-gait tune`: search a gait file's free parameters for the fastest
//! variant that passes every check, print the best candidates side by side
//! and write the chosen one as a commented gait file.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

use clap::ValueEnum;

use super::gait::load_gait;
use super::{CliError, Exit, console, write_error};
use crate::gait::tune::{self, Evaluation, Objective, Parameter, SearchSpace};
use crate::gait::{NeutralRule, Timing};
use crate::robot::Robot;
use crate::units::tidy;

/// Arguments of `spider-gait tune`.
#[derive(Debug, clap::Args)]
pub struct TuneArgs {
    /// Gait file, or the name of one in gaits/.
    gait: String,
    /// What to maximise.
    #[arg(long, value_enum, default_value_t = ObjectiveArg::Speed)]
    objective: ObjectiveArg,
    /// Where to write the chosen gait file (default: out/NAME-tuned.yaml).
    #[arg(long, value_name = "FILE")]
    out: Option<PathBuf>,
    /// How many of the best candidates to print beside the file as given.
    #[arg(long, value_name = "N", default_value_t = 4, value_parser = clap::value_parser!(u32).range(1..=20))]
    top: u32,
    /// The lowest lift height the search tries (mm; the file's own lift if
    /// that is lower).
    #[arg(long, value_name = "MM", default_value_t = tune::DEFAULT_MIN_LIFT_MM, value_parser = positive_mm)]
    min_lift_mm: f64,
    /// Parameters to keep at the file's values instead of searching
    /// (comma-separated).
    #[arg(long, value_enum, value_delimiter = ',', value_name = "PARAM")]
    fix: Vec<ParameterArg>,
    /// Also play the best N passing candidates on the simulated robot of
    /// `spider-run physics` (its defaults: 2 cycles after 1 s of standing)
    /// and choose the fastest that walks (0: choose by the checks alone).
    #[arg(long, value_name = "N", default_value_t = 0, value_parser = clap::value_parser!(u32).range(0..=50))]
    physics: u32,
    /// Threads to evaluate candidates on (default: the machine's cores; the
    /// result is the same for any number).
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..=256))]
    threads: Option<u32>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum ObjectiveArg {
    /// Body speed (stride / cycle time); ties go to the larger margin.
    Speed,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum ParameterArg {
    /// `reach_fraction`.
    #[value(name = "reach_fraction")]
    ReachFraction,
    /// `reach_clearance_mm`.
    #[value(name = "reach_clearance_mm")]
    ReachClearance,
    /// `stance_height_mm`.
    #[value(name = "stance_height_mm")]
    StanceHeight,
    /// `lift_height_mm`.
    #[value(name = "lift_height_mm")]
    LiftHeight,
    /// `neutral`.
    Neutral,
    /// `push`.
    Push,
    /// `sway`.
    Sway,
}

impl ParameterArg {
    fn parameter(self) -> Parameter {
        match self {
            ParameterArg::ReachFraction => Parameter::ReachFraction,
            ParameterArg::ReachClearance => Parameter::ReachClearance,
            ParameterArg::StanceHeight => Parameter::StanceHeight,
            ParameterArg::LiftHeight => Parameter::LiftHeight,
            ParameterArg::Neutral => Parameter::Neutral,
            ParameterArg::Push => Parameter::Push,
            ParameterArg::Sway => Parameter::Sway,
        }
    }
}

fn positive_mm(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 && v <= 10_000.0 => Ok(v),
        _ => Err(format!("expected a length in (0, 10000] mm, got '{s}'")),
    }
}

/// Runs the search; the table goes to `out`, the chosen file to `--out`.
pub fn run(robot: &Robot, a: &TuneArgs, out: &mut String) -> Result<Exit, CliError> {
    let (path, base) = load_gait(&a.gait)?;
    let objective = match a.objective {
        ObjectiveArg::Speed => Objective::Speed,
    };
    let mut space = SearchSpace::around(&base, robot, a.min_lift_mm);
    for p in &a.fix {
        space.fix(p.parameter(), &base);
    }
    let threads = a.threads.map_or_else(
        || std::thread::available_parallelism().map_or(1, |n| n.get()),
        |n| n as usize,
    );
    let bar = console::count_bar(space.len() as u64, "candidates");
    let start = Instant::now();
    let report = tune::tune(robot, &base, &space, objective, threads, &|done| {
        bar.set_position(done as u64)
    });
    bar.finish_and_clear();
    let seconds = start.elapsed().as_secs_f64();
    let _ = writeln!(
        out,
        "{}: {} candidates evaluated ({} dropped by their path, {} servo-timed), {} pass every check with every servo within its load allowance",
        path.display(),
        report.evaluated,
        report.screened_out,
        report.evaluated - report.screened_out,
        report.ranked.len()
    );
    // How long it took is on stderr: stdout stays the same from run to run.
    console::note(&format!(
        "searched {} candidates in {seconds:.1} s on {threads} threads",
        report.evaluated
    ));
    // Physics, in rank order, until one walks: each verdict by index.
    let mut verdicts: Vec<(usize, String)> = Vec::new();
    let mut walking: Option<&Evaluation> = None;
    if a.physics > 0 {
        let tried = report.ranked.iter().take(a.physics as usize);
        let bar = console::count_bar(tried.len() as u64, "physics runs");
        for (k, e) in tried.enumerate() {
            let (walks, verdict) = physics_verdict(robot, &path, e)?;
            bar.set_position(k as u64 + 1);
            verdicts.push((e.index, verdict));
            if walks {
                walking = Some(e);
                break;
            }
        }
        bar.finish_and_clear();
    }
    // Every candidate played is shown, even beyond --top.
    let shown: Vec<&Evaluation> = std::iter::once(&report.base)
        .chain(
            report
                .ranked
                .iter()
                .take((a.top as usize).max(verdicts.len())),
        )
        .collect();
    write_columns(&shown, &verdicts, out);
    if !report.failures.is_empty() {
        let counts: Vec<String> = report
            .failures
            .iter()
            .map(|(name, n)| format!("{name} {n}"))
            .collect();
        let _ = writeln!(
            out,
            "  candidates failing each check: {}",
            counts.join(", ")
        );
    }
    let best = if a.physics > 0 {
        walking
    } else {
        report.best()
    };
    let Some(best) = best else {
        // The table says why; it goes out before the error.
        super::print_stdout(out)?;
        out.clear();
        let why = if report.ranked.is_empty() {
            format!(
                "none of the {} candidates passes every check",
                report.evaluated
            )
        } else {
            format!(
                "none of the {} best candidates walks in physics",
                verdicts.len()
            )
        };
        return Err(CliError::failure(format!(
            "{}: {why}; no file written (the failures are above)",
            path.display()
        )));
    };
    let target = a
        .out
        .clone()
        .unwrap_or_else(|| Path::new("out").join(format!("{}-tuned.yaml", base.name)));
    let comment = provenance(
        robot,
        &path,
        &space,
        &report.base,
        best,
        report.evaluated,
        report.ranked.len(),
    );
    let text = crate::gait::write::to_yaml(&best.spec, &comment);
    if let Some(dir) = target.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)
            .map_err(|e| write_error(&format!("folder '{}'", dir.display()), e))?;
    }
    crate::io::write_atomic(&target, text.as_bytes())
        .map_err(|e| write_error(&format!("'{}'", target.display()), e))?;
    let _ = writeln!(
        out,
        "wrote {} (candidate #{}, the fastest)",
        target.display(),
        best.index
    );
    Ok(Exit::Success)
}

/// Plays a candidate on the simulated robot: whether it walks, and the
/// verdict for the table (`walks`, or the number of criteria missed).
fn physics_verdict(robot: &Robot, path: &Path, e: &Evaluation) -> Result<(bool, String), CliError> {
    use crate::physics::{PhysicsOptions, simulate};
    let context = format!("{}: candidate #{}", path.display(), e.index);
    let play = super::physics::planned_play_table(robot, path, &e.spec, &context)?;
    let run = simulate(robot, &play, &PhysicsOptions::default(), &mut |_| {})
        .map_err(|x| CliError::failure(format!("{context}: {x}")))?;
    Ok(if run.walks() {
        (true, "walks".to_string())
    } else {
        (false, format!("misses {}", run.misses.len()))
    })
}

/// One row per figure, one column per candidate.
fn write_columns(shown: &[&Evaluation], verdicts: &[(usize, String)], out: &mut String) {
    let mut rows: Vec<(&str, Vec<String>)> = Vec::new();
    let cell = |e: &Evaluation, f: &dyn Fn(&tune::Scores) -> String| match &e.outcome {
        Ok(s) => f(s),
        Err(_) => "-".to_string(),
    };
    let header: Vec<String> = shown
        .iter()
        .map(|e| {
            if e.index == usize::MAX {
                "as given".to_string()
            } else {
                format!("#{}", e.index)
            }
        })
        .collect();
    rows.push(("candidate", header));
    type Figure<'a> = (&'a str, Box<dyn Fn(&tune::Scores) -> String>);
    let turning = shown
        .iter()
        .any(|e| e.outcome.as_ref().is_ok_and(|s| s.turn_deg_s > 0.0));
    let mut figures: Vec<Figure> = vec![
        ("speed mm/s", Box::new(|s| format!("{:.1}", s.speed_mm_s))),
        ("cycle ms", Box::new(|s| format!("{:.0}", s.cycle_time_ms))),
        ("stride mm", Box::new(|s| format!("{:.1}", s.stride_mm))),
        ("frames", Box::new(|s| s.frames.to_string())),
        (
            "static margin mm",
            Box::new(|s| format!("{:.1}", tidy(s.min_margin_mm, 1))),
        ),
        (
            "ZMP margin mm",
            Box::new(|s| format!("{:.1}", tidy(s.min_zmp_margin_mm, 1))),
        ),
        (
            "servo load",
            Box::new(|s| match s.load {
                Some(l) => format!("{:.0}% {}", l.fraction * 100.0, l.leg.joint_name(l.joint)),
                None => "-".to_string(),
            }),
        ),
        (
            "checks",
            Box::new(|s| {
                if s.failed.is_empty() {
                    "pass".to_string()
                } else {
                    let names: Vec<&str> = s.failed.iter().map(|k| k.name()).collect();
                    format!("fail {}", names.join(","))
                }
            }),
        ),
    ];
    if turning {
        // A turning gait is ranked by its turning rate.
        figures.insert(
            1,
            ("turn deg/s", Box::new(|s| format!("{:.2}", s.turn_deg_s))),
        );
    }
    for (name, f) in &figures {
        rows.push((name, shown.iter().map(|e| cell(e, f.as_ref())).collect()));
    }
    type Param<'a> = (&'a str, Box<dyn Fn(&Evaluation) -> String>);
    let params: Vec<Param> = vec![
        (
            "reach_fraction",
            Box::new(|e| tidy(e.spec.reach_fraction, 3).to_string()),
        ),
        (
            "reach_clearance_mm",
            Box::new(|e| tidy(e.spec.reach_clearance_mm, 1).to_string()),
        ),
        (
            "stance_height_mm",
            Box::new(|e| tidy(e.spec.stance_height_mm, 1).to_string()),
        ),
        (
            "lift_height_mm",
            Box::new(|e| tidy(e.spec.lift_height_mm, 1).to_string()),
        ),
        ("neutral", Box::new(|e| neutral_name(e.spec.neutral))),
        ("push", Box::new(|e| e.spec.push.name().to_string())),
        ("sway", Box::new(|e| e.spec.sway.to_string())),
        (
            "timing",
            Box::new(|e| match e.spec.timing {
                Timing::Uniform { .. } => "uniform".to_string(),
                Timing::Servo(t) => format!("servo {}", tidy(t.limit_fraction, 2)),
            }),
        ),
    ];
    if !verdicts.is_empty() {
        let verdict = |e: &Evaluation| {
            verdicts
                .iter()
                .find(|(i, _)| *i == e.index)
                .map_or_else(|| "-".to_string(), |(_, v)| v.clone())
        };
        rows.push(("physics", shown.iter().map(|e| verdict(e)).collect()));
    }
    for (name, f) in &params {
        rows.push((name, shown.iter().map(|e| f(e)).collect()));
    }
    let label_w = rows.iter().map(|(n, _)| n.len()).max().unwrap_or(0);
    let col_w: Vec<usize> = (0..shown.len())
        .map(|c| {
            rows.iter()
                .map(|(_, v)| v[c].chars().count())
                .max()
                .unwrap_or(0)
        })
        .collect();
    for (name, values) in &rows {
        let mut line = format!("  {name:<label_w$}");
        for (v, w) in values.iter().zip(&col_w) {
            let _ = write!(line, "  {v:>w$}");
        }
        let _ = writeln!(out, "{}", line.trim_end());
    }
    for e in shown {
        if let Err(why) = &e.outcome {
            let _ = writeln!(out, "  as given: cannot plan: {why}");
        }
    }
}

fn neutral_name(n: NeutralRule) -> String {
    match n {
        NeutralRule::Robot => "robot".to_string(),
        NeutralRule::ReachMm(r) => format!("reach {}", tidy(r, 1)),
        NeutralRule::FeetBody(_) => "feet".to_string(),
    }
}

/// The comment at the top of the written file: how it was found, with the
/// figures of the file as given and of the chosen candidate.
fn provenance(
    robot: &Robot,
    path: &Path,
    space: &SearchSpace,
    base: &Evaluation,
    best: &Evaluation,
    evaluated: usize,
    passing: usize,
) -> String {
    let mut c = String::new();
    let _ = writeln!(
        c,
        "Found by `spider-gait tune {}` for robot '{}' (objective: speed):",
        path.display(),
        robot.name
    );
    let _ = writeln!(
        c,
        "candidate #{} of {evaluated}, the fastest of the {passing} that pass every check",
        best.index
    );
    let _ = writeln!(
        c,
        "with every servo within its load allowance (docs/gaits.md#tuning-spider-gait-tune)."
    );
    if let Some(s) = best.passing() {
        let _ = writeln!(c, "Tuned: {}", figures(s));
    }
    match &base.outcome {
        Ok(s) => {
            let _ = writeln!(c, "As given: {}", figures(s));
        }
        Err(why) => {
            let _ = writeln!(c, "As given: cannot plan ({why})");
        }
    }
    let list = |v: &[f64]| {
        v.iter()
            .map(|x| tidy(*x, 3).to_string())
            .collect::<Vec<_>>()
            .join(", ")
    };
    let _ = writeln!(
        c,
        "Searched: reach_fraction {}; reach_clearance_mm {}; stance_height_mm {};",
        list(&space.reach_fraction),
        list(&space.reach_clearance_mm),
        list(&space.stance_height_mm)
    );
    let neutrals: Vec<String> = space.neutral.iter().map(|n| neutral_name(*n)).collect();
    let pushes: Vec<&str> = space.push.iter().map(|p| p.name()).collect();
    let sways: Vec<String> = space.sway.iter().map(|s| s.to_string()).collect();
    let _ = writeln!(
        c,
        "lift_height_mm {}; neutral {}; push {}; sway {};",
        list(&space.lift_height_mm),
        neutrals.join(", "),
        pushes.join(", "),
        sways.join(", ")
    );
    let _ = writeln!(c, "each candidate servo-timed (the timing below).");
    c
}

fn figures(s: &tune::Scores) -> String {
    let load = s.load.map_or_else(
        || "no standing frame".to_string(),
        |l| {
            format!(
                "{:.0} % of stall ({}, allowed {:.0} %)",
                l.fraction * 100.0,
                l.leg.joint_name(l.joint),
                l.limit_fraction * 100.0
            )
        },
    );
    format!(
        "{:.1} mm/s{}, cycle {:.0} ms, stride {:.1} mm, margins {:.1} mm static / {:.1} mm ZMP, servo load {load}",
        s.speed_mm_s,
        if s.turn_deg_s > 0.0 {
            format!(" (turning {:.2} deg/s)", s.turn_deg_s)
        } else {
            String::new()
        },
        s.cycle_time_ms,
        s.stride_mm,
        tidy(s.min_margin_mm, 1),
        tidy(s.min_zmp_margin_mm, 1)
    )
}
