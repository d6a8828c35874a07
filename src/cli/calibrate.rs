//! `spider-ik calibrate`: joint offsets, links and mount from measured feet.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use clap::ValueEnum;

use super::{CliError, Exit};
use crate::calibrate::{self, ParamSet};
use crate::robot::Robot;
use crate::units::tidy;

/// `--params`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ParamsArg {
    /// The three joint zero offsets per leg (servo horn misalignment).
    Offsets,
    /// Offsets and link lengths a1, a2, a3.
    #[value(name = "offsets+links")]
    OffsetsLinks,
    /// Offsets, link lengths and mount position x, y, z.
    All,
}

/// `--format` of the report.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ReportFormat {
    /// Text for people.
    Text,
    /// The report as one JSON document.
    Json,
}

/// The arguments of `spider-ik calibrate`.
#[derive(Debug, clap::Args)]
pub struct CalibrateArgs {
    /// Measurements: CSV `leg,q1,q2,q3,x,y,z` (commanded angles in degrees, measured foot in the body frame in mm).
    #[arg(long, value_name = "FILE")]
    measurements: PathBuf,
    /// Which parameters to estimate per leg.
    #[arg(long, value_enum, default_value_t = ParamsArg::Offsets)]
    params: ParamsArg,
    /// Write the corrected robot file here (identifiable legs only).
    #[arg(long, value_name = "FILE")]
    write: Option<PathBuf>,
    /// Report format.
    #[arg(long, value_enum, default_value_t = ReportFormat::Text)]
    format: ReportFormat,
}

/// Runs `calibrate`; the report goes into `out`.
pub fn run(
    robot: &Robot,
    robot_path: &Path,
    a: &CalibrateArgs,
    out: &mut String,
) -> Result<Exit, CliError> {
    let data = calibrate::read_measurements(&a.measurements)?;
    let set = match a.params {
        ParamsArg::Offsets => ParamSet::Offsets,
        ParamsArg::OffsetsLinks => ParamSet::OffsetsLinks,
        ParamsArg::All => ParamSet::All,
    };
    let report = calibrate::calibrate(robot, &data, set);
    match a.format {
        ReportFormat::Json => {
            let _ = writeln!(
                out,
                "{}",
                serde_json::to_string_pretty(&report).unwrap_or_default()
            );
        }
        ReportFormat::Text => text_report(&report, robot_path, &a.measurements, out),
    }
    if let (Some(path), false) = (&a.write, report.identifiable()) {
        // A fit that cannot be trusted is never saved, not even in part.
        super::warn(&format!(
            "nothing written to '{}': the measurements do not determine every leg's parameters (see the warnings above)",
            path.display()
        ));
    } else if let Some(path) = &a.write {
        let (fixed, changes) = calibrate::corrected_robot(robot, &report);
        let mut text = String::new();
        let _ = writeln!(
            text,
            "# Robot file corrected by spider-ik calibrate (spider-kit {}).",
            env!("CARGO_PKG_VERSION")
        );
        let _ = writeln!(
            text,
            "# From: {} with the measurements {} (parameters: {}).",
            robot_path.display(),
            a.measurements.display(),
            set.name()
        );
        let _ = writeln!(
            text,
            "# The YAML library does not keep comments or the template: every leg is written in full."
        );
        let _ = writeln!(text, "# Joint offsets are folded into the servo centres.");
        if changes.is_empty() {
            let _ = writeln!(text, "# Changes: none (no leg was identifiable).");
        } else {
            let _ = writeln!(text, "# Changes:");
            for c in &changes {
                let _ = writeln!(text, "#   {c}");
            }
        }
        for l in report.legs.iter().filter(|l| !l.identifiable) {
            let _ = writeln!(
                text,
                "#   leg {} ({}): not identifiable, kept as it was",
                l.leg, l.name
            );
        }
        let yaml = crate::io::yaml::to_string(&fixed.document())
            .map_err(|e| CliError::failure(format!("cannot write the corrected robot: {e}")))?;
        text.push_str(&yaml);
        // The file must load back as a robot (e.g. the servo ranges must
        // still cover the limits with the new centres).
        crate::robot::load_str(&text, path).map_err(|e| {
            CliError::failure(format!(
                "the corrected robot is not valid, nothing written: {e}"
            ))
        })?;
        crate::io::write_atomic(path, text.as_bytes())
            .map_err(|e| CliError::output(format!("cannot write '{}': {e}", path.display())))?;
        if a.format == ReportFormat::Text {
            let _ = writeln!(
                out,
                "wrote the corrected robot to '{}' ({} changes)",
                path.display(),
                changes.len()
            );
        }
    }
    Ok(if report.identifiable() {
        Exit::Success
    } else {
        Exit::Failure
    })
}

fn text_report(
    report: &calibrate::CalibrationReport,
    robot_path: &Path,
    measurements: &Path,
    out: &mut String,
) {
    let _ = writeln!(
        out,
        "calibration of '{}' from '{}' (parameters: {})",
        robot_path.display(),
        measurements.display(),
        report.params
    );
    for l in &report.legs {
        let _ = writeln!(
            out,
            "leg {} ({}): {} measurements at {} poses; residual RMS {:.4} -> {:.4} mm, worst {:.4} mm (line {}) -> {:.4} mm (line {}); condition number {}",
            l.leg,
            l.name,
            l.measurements,
            l.distinct_poses,
            l.before.rms_mm,
            l.after.rms_mm,
            l.before.worst_mm,
            l.before.worst_line,
            l.after.worst_mm,
            l.after.worst_line,
            if l.condition_number < 1e4 {
                format!("{:.1}", l.condition_number)
            } else if l.condition_number.is_finite() {
                format!("{:.3e}", l.condition_number)
            } else {
                "infinite".to_string()
            }
        );
        for p in &l.params {
            let se = p
                .std_error
                .map(|s| format!("+- {s:.4}"))
                .unwrap_or_else(|| "+- ?".to_string());
            let _ = writeln!(
                out,
                "  {:<12} {:>10.4} -> {:>10.4} {:<3} {se}",
                p.name,
                tidy(p.nominal, 4),
                tidy(p.estimate, 4),
                p.unit
            );
        }
        for w in &l.warnings {
            let _ = writeln!(out, "  WARNING: {w}");
        }
    }
}
