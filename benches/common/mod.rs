//! What the benchmarks share: the shipped robot and gaits, loaded from the
//! repository.

use std::path::Path;

use spider_kit::export::GaitSource;
use spider_kit::robot::{self, Robot, RobotSource};

/// The repository root.
pub fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// robots/spider.yaml and where it came from.
pub fn shipped_robot() -> (Robot, RobotSource) {
    robot::load_file(&root().join("robots/spider.yaml")).expect("shipped robot")
}

/// The six shipped gaits, in gait id order.
pub fn shipped_gaits() -> Vec<GaitSource> {
    spider_kit::spider_table::ids::KNOWN_GAITS
        .iter()
        .map(|n| {
            GaitSource::load(&root().join("gaits").join(format!("{n}.yaml"))).expect("shipped gait")
        })
        .collect()
}
