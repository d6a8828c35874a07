//! Argument groups and value parsers shared by the binaries.

use std::fs::File;
use std::io::{self, BufReader, Read};
use std::path::{Path, PathBuf};

use clap::{Args, ValueEnum};

use super::console::timed;
use super::exit::CliError;
use crate::robot::{self, Knee, LegId, Robot, RobotSource};
use crate::units::AngleUnit;

/// The default robot file, relative to the working directory.
pub const DEFAULT_ROBOT: &str = "robots/spider.yaml";

/// `--robot FILE`, shared by every subcommand.
#[derive(Debug, Clone, Args)]
pub struct RobotArgs {
    /// Robot description (YAML).
    #[arg(long, value_name = "FILE", default_value = DEFAULT_ROBOT, global = true)]
    pub robot: PathBuf,
}

impl RobotArgs {
    /// Loads and validates the robot file.
    pub fn load(&self) -> Result<Robot, CliError> {
        Ok(self.load_with_source()?.0)
    }

    /// Loads and validates the robot file, with the digest of its bytes.
    pub fn load_with_source(&self) -> Result<(Robot, RobotSource), CliError> {
        let loaded = timed(
            &format!("read robot file '{}'", self.robot.display()),
            || robot::load_file(&self.robot),
        )?;
        Ok(loaded)
    }
}

/// A leg on the command line: `1`..`4` or `FR`/`FL`/`BL`/`BR`.
pub fn parse_leg(s: &str) -> Result<LegId, String> {
    s.parse::<LegId>().map_err(|e| e.to_string())
}

/// `WIDTHxHEIGHT`, each 200..=8000 pixels.
pub fn parse_size(s: &str) -> Result<(u32, u32), String> {
    let bad =
        || format!("size '{s}' must be WIDTHxHEIGHT in pixels, each 200 to 8000, e.g. 1000x700");
    let (w, h) = s.split_once(['x', 'X']).ok_or_else(bad)?;
    let w: u32 = w.trim().parse().map_err(|_| bad())?;
    let h: u32 = h.trim().parse().map_err(|_| bad())?;
    if !(200..=8000).contains(&w) || !(200..=8000).contains(&h) {
        return Err(bad());
    }
    Ok((w, h))
}

/// `--knee up|down`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum KneeArg {
    /// Tibia folds down from the femur (knee above the femur-foot line when the foot is out in front).
    Up,
    /// Tibia folds up from the femur.
    Down,
}

impl From<KneeArg> for Knee {
    fn from(k: KneeArg) -> Self {
        match k {
            KneeArg::Up => Knee::Up,
            KneeArg::Down => Knee::Down,
        }
    }
}

/// `--units deg|rad`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum, Default)]
pub enum UnitsArg {
    /// Degrees.
    #[default]
    Deg,
    /// Radians.
    Rad,
}

impl From<UnitsArg> for AngleUnit {
    fn from(u: UnitsArg) -> Self {
        match u {
            UnitsArg::Deg => AngleUnit::Degrees,
            UnitsArg::Rad => AngleUnit::Radians,
        }
    }
}

/// `--format text|csv|json`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum FormatArg {
    /// Human-readable text.
    Text,
    /// CSV with a header.
    Csv,
    /// JSON (JSON lines for batches).
    Json,
}

/// Opens `--input`: a file, or `-` for stdin. Returns the reader and the
/// file's length (for progress), if known.
pub fn open_input(path: &Path) -> Result<(Box<dyn Read + Send>, Option<u64>), CliError> {
    if path.as_os_str() == "-" {
        return Ok((Box::new(io::stdin()), None));
    }
    let file = File::open(path)
        .map_err(|e| CliError::usage(format!("cannot open input '{}': {e}", path.display())))?;
    let len = file.metadata().ok().map(|m| m.len());
    Ok((Box::new(BufReader::with_capacity(1 << 16, file)), len))
}
