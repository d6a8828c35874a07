//! World files (`worlds/*.yaml`, docs/controller.md): a flat floor with
//! rectangular obstacles, the robot's start pose, an optional goal area,
//! a time limit, the air temperature and optional smoke areas.

use std::path::Path;

use nalgebra::Point2;
use serde::Deserialize;

use crate::geometry::Rect;
use crate::io::validate::{Bound, Fields, Num};
use crate::io::yaml::{self, FileError, Spanned, position};
use crate::units::deg_to_rad;

/// Why a world file could not be loaded (file, line, column, message).
pub type WorldError = FileError;

/// Positions in a world: within 10 km of its origin.
pub const WORLD_POSITION_MM: Bound = Bound::closed(-1e7, 1e7, "mm");
/// The start heading.
pub const HEADING_DEG: Bound = Bound::closed(-360.0, 360.0, "deg");
/// The air temperature.
pub const TEMPERATURE_C: Bound = Bound::closed(-273.15, 1000.0, "degC");

/// A named rectangle of the world (mm, world frame).
#[derive(Debug, Clone, PartialEq)]
pub struct Area {
    /// Name for reports.
    pub name: String,
    /// The rectangle.
    pub rect: Rect,
}

/// A validated world.
#[derive(Debug, Clone, PartialEq)]
pub struct World {
    /// World name.
    pub name: String,
    /// Free text.
    pub description: String,
    /// Where the body origin starts (mm).
    pub start_mm: Point2<f64>,
    /// Heading of the body +x axis (rad from world +x towards +y); the
    /// gaits never turn the body, so it stays.
    pub heading_rad: f64,
    /// The run succeeds when the body origin enters this area.
    pub goal: Option<Rect>,
    /// The run ends after this much simulated time (ms).
    pub time_limit_ms: f64,
    /// Air temperature reported by the LM35 (°C).
    pub temperature_c: f64,
    /// Obstacles.
    pub obstacles: Vec<Area>,
    /// Areas where the smoke sensor fires (body origin inside).
    pub smoke: Vec<Area>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawWorld {
    name: String,
    #[serde(default)]
    description: String,
    start: RawStart,
    #[serde(default)]
    goal: Option<Spanned<RawRect>>,
    time_limit_s: Num,
    #[serde(default)]
    temperature_c: Option<Num>,
    #[serde(default)]
    obstacles: Vec<Spanned<RawArea>>,
    #[serde(default)]
    smoke: Vec<Spanned<RawArea>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawStart {
    x_mm: Num,
    y_mm: Num,
    #[serde(default)]
    heading_deg: Option<Num>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawRect {
    min_mm: [f64; 2],
    max_mm: [f64; 2],
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawArea {
    #[serde(default)]
    name: Option<String>,
    min_mm: [f64; 2],
    max_mm: [f64; 2],
}

/// Loads and validates a world file.
pub fn load(path: &Path) -> Result<World, WorldError> {
    load_str(&yaml::read(path, "world file")?, path)
}

/// Validates a world given as text; `path` is only used in messages.
pub fn load_str(text: &str, path: &Path) -> Result<World, WorldError> {
    let raw: RawWorld = yaml::parse(text, path)?;
    let f = Fields::new(path);
    let invalid = |at: (u64, u64), msg: String| f.error(at, msg);
    let rect = |min: [f64; 2], max: [f64; 2], at: (u64, u64), what: &str| {
        if min
            .iter()
            .chain(&max)
            .any(|&v| !WORLD_POSITION_MM.contains(v))
            || min[0] >= max[0]
            || min[1] >= max[1]
        {
            Err(invalid(
                at,
                format!(
                    "{what}: min_mm must be below max_mm in x and y (numbers within {}), got min {min:?}, max {max:?}",
                    WORLD_POSITION_MM.describe()
                ),
            ))
        } else {
            Ok(Rect {
                min: Point2::new(min[0], min[1]),
                max: Point2::new(max[0], max[1]),
            })
        }
    };
    let areas = |list: &[Spanned<RawArea>], what: &str| -> Result<Vec<Area>, WorldError> {
        list.iter()
            .enumerate()
            .map(|(k, a)| {
                let name = a
                    .value
                    .name
                    .clone()
                    .unwrap_or_else(|| format!("{what} {}", k + 1));
                Ok(Area {
                    rect: rect(a.value.min_mm, a.value.max_mm, position(a), &name)?,
                    name,
                })
            })
            .collect()
    };
    let start_mm = Point2::new(
        f.within(&raw.start.x_mm, "start.x_mm", WORLD_POSITION_MM)?,
        f.within(&raw.start.y_mm, "start.y_mm", WORLD_POSITION_MM)?,
    );
    let heading_deg = f.within_or(
        raw.start.heading_deg.as_ref(),
        "start.heading_deg",
        HEADING_DEG,
        0.0,
    )?;
    let time_limit_s = f.finite(&raw.time_limit_s, "time_limit_s")?;
    if time_limit_s <= 0.0 || time_limit_s > 86_400.0 {
        return Err(invalid(
            position(&raw.time_limit_s),
            format!("time_limit_s must be above 0 and at most 86400 (one day), got {time_limit_s}"),
        ));
    }
    let goal = match &raw.goal {
        Some(g) => Some(rect(g.value.min_mm, g.value.max_mm, position(g), "goal")?),
        None => None,
    };
    let temperature_c = f.within_or(
        raw.temperature_c.as_ref(),
        "temperature_c",
        TEMPERATURE_C,
        20.0,
    )?;
    Ok(World {
        name: raw.name,
        description: raw.description,
        start_mm,
        heading_rad: deg_to_rad(heading_deg),
        goal,
        time_limit_ms: time_limit_s * 1000.0,
        temperature_c,
        obstacles: areas(&raw.obstacles, "obstacle")?,
        smoke: areas(&raw.smoke, "smoke area")?,
    })
}
