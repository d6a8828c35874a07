//! The shipped files, loaded for the library's unit tests.
//!
//! For the `#[cfg(test)]` modules inside the crate, so that each of them
//! loads the shipped robot and gaits the same way, and a load that fails
//! panics with the error's message (which names the file).

use std::path::{Path, PathBuf};

use crate::Robot;
use crate::gait::GaitSpec;
use crate::table::GaitTable;

/// `relative` under the crate's root (where `robots/`, `gaits/` and
/// `docs/examples/` live).
pub(crate) fn shipped_path(relative: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(relative)
}

/// The shipped default robot, `robots/spider.yaml`.
pub(crate) fn shipped_robot() -> Robot {
    crate::robot::load(&shipped_path("robots/spider.yaml")).unwrap_or_else(|e| panic!("{e}"))
}

/// A gait file under the crate's root, e.g. `gaits/forward.yaml` or
/// `docs/examples/forward-servo-timed.yaml`.
pub(crate) fn gait_file(relative: &str) -> GaitSpec {
    crate::gait::load(&shipped_path(relative)).unwrap_or_else(|e| panic!("{e}"))
}

/// The shipped gait `gaits/<name>.yaml`.
pub(crate) fn shipped_gait(name: &str) -> GaitSpec {
    gait_file(&format!("gaits/{name}.yaml"))
}

/// The shipped gait `gaits/<name>.yaml`, planned for `robot`.
pub(crate) fn planned(robot: &Robot, name: &str) -> GaitTable {
    crate::gait::plan(robot, &shipped_gait(name)).unwrap_or_else(|e| panic!("{e}"))
}
