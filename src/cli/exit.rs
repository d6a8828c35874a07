//! Exit statuses, and the one place where each library error gets one.
//!
//! | status | meaning |
//! |---|---|
//! | 0 | success |
//! | 1 | the answer is no: a target is unreachable, some batch rows failed, FK angles are outside the limits, a gait or transition fails its check, a table is invalid or cannot be played, a calibration cannot be trusted, a simulation collided, stopped or missed its goal |
//! | 2 | bad usage, or an input that is wrong or cannot be read: robot, gait, policy or world file, sensor trace, measurements, batch CSV |
//! | 3 | an output could not be written or drawn: a full disk, a missing permission, a file where a folder should be, a closed stdout other than a pipe |
//!
//! Library errors become a [`CliError`] through the `From` impls below, so
//! a call site writes `?` and the status follows from what went wrong.

use std::process::ExitCode;

use crate::export::{ExportError, JobError};
use crate::gait::PlanError;
use crate::io::{CsvFileError, FileError};
use crate::kinematics::IkError;
use crate::kinematics::batch::FkNonFinite;
use crate::physics::PhysicsError;
use crate::plot::PlotError;
use crate::runtime::sim::SimError;
use crate::runtime::{RunError, TableError};

/// Exit status of a command.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Exit {
    /// 0: everything succeeded.
    Success = 0,
    /// 1: the answer is no (a check failed, a target is unreachable, …).
    Failure = 1,
    /// 2: bad usage or a bad input.
    Usage = 2,
    /// 3: an output could not be written or drawn.
    Output = 3,
}

impl From<Exit> for ExitCode {
    fn from(e: Exit) -> Self {
        ExitCode::from(e as u8)
    }
}

/// An error that ends a command: one line for stderr and an exit status.
#[derive(Debug)]
pub struct CliError {
    /// The message (one line).
    pub message: String,
    /// The status to exit with.
    pub exit: Exit,
}

impl CliError {
    /// A usage or input error (status 2).
    pub fn usage(message: impl Into<String>) -> Self {
        CliError {
            message: message.into(),
            exit: Exit::Usage,
        }
    }

    /// A failure such as an unreachable target (status 1).
    pub fn failure(message: impl Into<String>) -> Self {
        CliError {
            message: message.into(),
            exit: Exit::Failure,
        }
    }

    /// An output that could not be written (status 3).
    pub fn output(message: impl Into<String>) -> Self {
        CliError {
            message: message.into(),
            exit: Exit::Output,
        }
    }
}

/// An error writing `what` (status 3).
pub fn write_error(what: &str, e: std::io::Error) -> CliError {
    CliError::output(format!("cannot write {what}: {e}"))
}

impl From<FileError> for CliError {
    fn from(e: FileError) -> Self {
        CliError::usage(e.to_string())
    }
}

impl From<CsvFileError> for CliError {
    fn from(e: CsvFileError) -> Self {
        CliError::usage(e.to_string())
    }
}

impl From<IkError> for CliError {
    fn from(e: IkError) -> Self {
        if e.is_bad_input() {
            CliError::usage(e.to_string())
        } else {
            CliError::failure(e.to_string())
        }
    }
}

impl From<FkNonFinite> for CliError {
    fn from(e: FkNonFinite) -> Self {
        CliError::usage(e.to_string())
    }
}

impl From<PlanError> for CliError {
    fn from(e: PlanError) -> Self {
        CliError::failure(e.to_string())
    }
}

impl From<ExportError> for CliError {
    fn from(e: ExportError) -> Self {
        CliError::failure(e.to_string())
    }
}

impl From<JobError> for CliError {
    fn from(e: JobError) -> Self {
        match e {
            JobError::CheckFailed { .. }
            | JobError::Plan(_)
            | JobError::Budget { .. }
            | JobError::BoardFit(_)
            | JobError::Export(_) => CliError::failure(e.to_string()),
            JobError::DuplicateName(_) => CliError::usage(e.to_string()),
            JobError::Write { .. } => CliError::output(e.to_string()),
        }
    }
}

impl From<crate::export::SetError> for CliError {
    fn from(e: crate::export::SetError) -> Self {
        match e {
            crate::export::SetError::Read { .. } => CliError::usage(e.to_string()),
            _ => CliError::failure(e.to_string()),
        }
    }
}

impl From<PlotError> for CliError {
    fn from(e: PlotError) -> Self {
        CliError::output(e.to_string())
    }
}

impl From<TableError> for CliError {
    fn from(e: TableError) -> Self {
        match e {
            TableError::Read { .. } => CliError::usage(e.to_string()),
            TableError::Invalid { .. }
            | TableError::Unplayable { .. }
            | TableError::ChannelMap { .. }
            | TableError::Set(_) => CliError::failure(e.to_string()),
        }
    }
}

impl From<RunError> for CliError {
    fn from(e: RunError) -> Self {
        match e {
            RunError::Sensor(_) => CliError::usage(e.to_string()),
            RunError::Play(_) => CliError::failure(e.to_string()),
            RunError::Write { .. } => CliError::output(e.to_string()),
        }
    }
}

impl From<PhysicsError> for CliError {
    fn from(e: PhysicsError) -> Self {
        match e {
            PhysicsError::TimeStepTooLong { .. } => CliError::usage(e.to_string()),
            PhysicsError::Table { .. }
            | PhysicsError::Engine(_)
            | PhysicsError::Unstable { .. } => CliError::failure(e.to_string()),
        }
    }
}

impl From<SimError> for CliError {
    fn from(e: SimError) -> Self {
        match e {
            SimError::Run(e) => e.into(),
            SimError::Mismatch(_) | SimError::Controller(_) => CliError::failure(e.to_string()),
            SimError::NoUltrasonic | SimError::StartsInObstacle(_) => {
                CliError::usage(e.to_string())
            }
        }
    }
}
