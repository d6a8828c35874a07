//! The picture of a simulation: the world from above with the obstacles,
//! smoke areas and goal, the body's path coloured by the table played, the
//! footprint at the start and at the end, and the gait changes marked.

use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::prelude::*;

use super::chart::{
    Chart, Chart2d, DrawResult, Key, Swatch, cartesian, equal_aspect, err, legend_below, save,
};
use super::{PlotError, PlotOptions};
use crate::runtime::sim::{SimReport, World};
use crate::runtime::{Event, Gait, TableId};

/// Colour of each gait's path (transitions are grey).
fn gait_color(g: Gait) -> RGBColor {
    match g {
        Gait::Forward => RGBColor(31, 119, 180),
        Gait::Backward => RGBColor(214, 39, 40),
        Gait::Left => RGBColor(44, 160, 44),
        Gait::Right => RGBColor(255, 127, 14),
        Gait::TurnLeft => RGBColor(148, 103, 189),
        Gait::TurnRight => RGBColor(140, 86, 75),
    }
}

const TRANSITION: RGBColor = RGBColor(120, 120, 120);

struct SimChart<'a> {
    world: &'a World,
    report: &'a SimReport,
}

impl Chart for SimChart<'_> {
    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> DrawResult {
        let (w, r) = (self.world, self.report);
        let mut xs: Vec<f64> = Vec::new();
        let mut ys: Vec<f64> = Vec::new();
        let mut add = |x: f64, y: f64| {
            xs.push(x);
            ys.push(y);
        };
        for a in w.obstacles.iter().chain(&w.smoke) {
            add(a.rect.min.x, a.rect.min.y);
            add(a.rect.max.x, a.rect.max.y);
        }
        if let Some(g) = &w.goal {
            add(g.min.x, g.min.y);
            add(g.max.x, g.max.y);
        }
        for p in &r.path {
            add(p.body_mm.x, p.body_mm.y);
        }
        add(w.start_mm.x, w.start_mm.y);
        let lo_hi = |v: &[f64]| {
            let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
            let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            let pad = ((hi - lo) * 0.05).max(200.0);
            (lo - pad, hi + pad)
        };
        let area = &legend_below(area, &sim_keys(w, r), 13)?;
        let (pw, ph) = area.dim_in_pixel();
        let (x, y) = equal_aspect(
            lo_hi(&xs),
            lo_hi(&ys),
            (pw.saturating_sub(80), ph.saturating_sub(100)),
        );
        let title = format!(
            "World '{}': {} after {:.0} s, body path by gait",
            w.name,
            r.outcome.name(),
            r.run.end_us as f64 / 1e6
        );
        let mut chart = cartesian(area, &title, x, y, ("world x (mm)", "world y (mm)"))?;
        draw_areas(&mut chart, w)?;
        draw_footprints(&mut chart, w, r)?;
        let starts = draw_path(&mut chart, r)?;
        draw_gait_changes(&mut chart, r)?;
        draw_stretch_numbers(&mut chart, &starts)?;

        Ok(())
    }
}

/// Goal, smoke areas and obstacles.
fn draw_areas<DB: DrawingBackend>(chart: &mut Chart2d<'_, DB>, w: &World) -> DrawResult {
    let rect = |rc: &crate::geometry::Rect| [(rc.min.x, rc.min.y), (rc.max.x, rc.max.y)];
    if let Some(g) = &w.goal {
        chart
            .draw_series(std::iter::once(Rectangle::new(
                rect(g),
                GREEN.mix(0.15).filled(),
            )))
            .map_err(err)?;
    }
    if !w.smoke.is_empty() {
        chart
            .draw_series(
                w.smoke.iter().map(|a| {
                    Rectangle::new(rect(&a.rect), RGBColor(255, 160, 60).mix(0.2).filled())
                }),
            )
            .map_err(err)?;
    }
    chart
        .draw_series(
            w.obstacles
                .iter()
                .map(|a| Rectangle::new(rect(&a.rect), BLACK.mix(0.45).filled())),
        )
        .map_err(err)?;
    Ok(())
}

/// The footprint at the start and at the end.
fn draw_footprints<DB: DrawingBackend>(
    chart: &mut Chart2d<'_, DB>,
    w: &World,
    r: &SimReport,
) -> DrawResult {
    let hull = |at: nalgebra::Point2<f64>, heading_rad: f64| -> Vec<(f64, f64)> {
        let rot = nalgebra::Rotation2::new(heading_rad);
        let mut v: Vec<(f64, f64)> = r
            .footprint_body_mm
            .iter()
            .map(|p| {
                let q = at + rot * p.coords;
                (q.x, q.y)
            })
            .collect();
        if let Some(&first) = v.first() {
            v.push(first);
        }
        v
    };
    let end = r
        .path
        .last()
        .map_or((w.start_mm, w.heading_rad), |p| (p.body_mm, p.heading_rad));
    chart
        .draw_series(LineSeries::new(
            hull(w.start_mm, w.heading_rad),
            BLACK.mix(0.5),
        ))
        .map_err(err)?;
    chart
        .draw_series(LineSeries::new(hull(end.0, end.1), BLACK.mix(0.8)))
        .map_err(err)?;
    Ok(())
}

/// The body path, one polyline per stretch of one table, coloured by gait
/// (transitions grey); returns where the long stretches start.
#[allow(clippy::type_complexity)]
fn draw_path<DB: DrawingBackend>(
    chart: &mut Chart2d<'_, DB>,
    r: &SimReport,
) -> Result<Vec<((f64, f64), RGBColor)>, String> {
    let mut runs: Vec<(RGBColor, Vec<(f64, f64)>)> = Vec::new();
    let mut last: Option<TableId> = None;
    for p in &r.path {
        let color = match p.table {
            TableId::Gait(g) => gait_color(g),
            TableId::Transition(..) => TRANSITION,
        };
        let point = (p.body_mm.x, p.body_mm.y);
        if last != Some(p.table) {
            let start = runs.last().and_then(|(_, v)| v.last().copied());
            runs.push((color, start.into_iter().collect()));
            last = Some(p.table);
        }
        if let Some((_, v)) = runs.last_mut() {
            v.push(point);
        }
    }
    for (color, points) in &runs {
        chart
            .draw_series(LineSeries::new(
                points.iter().copied(),
                color.stroke_width(3),
            ))
            .map_err(err)?;
    }
    // Where each stretch of one gait (not a transition) at least 100 mm
    // long starts, with its colour.
    Ok(runs
        .iter()
        .filter(|(color, points)| {
            *color != TRANSITION
                && points
                    .windows(2)
                    .map(|w| (w[1].0 - w[0].0).hypot(w[1].1 - w[0].1))
                    .sum::<f64>()
                    >= 100.0
        })
        .filter_map(|(color, points)| points.first().map(|&p| (p, *color)))
        .collect())
}

/// Each long stretch numbered at its start, in the order walked, so paths
/// that run over each other (a dead end walked out backwards) can be
/// followed.
fn draw_stretch_numbers<DB: DrawingBackend>(
    chart: &mut Chart2d<'_, DB>,
    starts: &[((f64, f64), RGBColor)],
) -> DrawResult {
    for (k, &(at, color)) in starts.iter().enumerate() {
        let label = (k + 1).to_string();
        chart
            .draw_series(std::iter::once(
                EmptyElement::at(at)
                    + Circle::new((0, 0), 8, WHITE.filled())
                    + Circle::new((0, 0), 8, color.stroke_width(2))
                    + Text::new(
                        label.clone(),
                        (-3 * label.len() as i32, -6),
                        ("sans-serif", 11).into_font(),
                    ),
            ))
            .map_err(err)?;
    }
    Ok(())
}

/// The legend of a simulation's picture.
fn sim_keys(w: &World, r: &SimReport) -> Vec<Key> {
    let mut keys = Vec::new();
    if w.goal.is_some() {
        keys.push(Key::new("goal", Swatch::Area(GREEN.mix(0.3))));
    }
    if !w.smoke.is_empty() {
        keys.push(Key::new(
            "smoke",
            Swatch::Area(RGBColor(255, 160, 60).mix(0.4)),
        ));
    }
    keys.push(Key::new("obstacle", Swatch::Area(BLACK.mix(0.45))));
    keys.push(Key::new(
        "footprint (start, end)",
        Swatch::Line(RGBColor(128, 128, 128), 1),
    ));
    for g in Gait::ALL {
        if r.gaits_used.contains(&g) {
            keys.push(Key::new(g.name(), Swatch::Line(gait_color(g), 3)));
        }
    }
    keys.push(Key::new("transition", Swatch::Line(TRANSITION, 3)));
    keys.push(Key::new("gait change", Swatch::Dot(BLACK, true)));
    keys.push(Key::new(
        "n: the n-th stretch of one gait, 100 mm or longer, starts",
        Swatch::Dot(BLACK, false),
    ));
    keys
}

/// A dot where each gait change began.
fn draw_gait_changes<DB: DrawingBackend>(chart: &mut Chart2d<'_, DB>, r: &SimReport) -> DrawResult {
    let changes: Vec<(f64, f64)> = r
        .events
        .iter()
        .filter_map(|e| match e {
            Event::Gait { time_ms, .. } => {
                let t = (time_ms * 1000.0).round() as u64;
                r.path
                    .iter()
                    .rev()
                    .find(|p| p.t_us <= t)
                    .map(|p| (p.body_mm.x, p.body_mm.y))
            }
            _ => None,
        })
        .collect();
    chart
        .draw_series(changes.iter().map(|&p| Circle::new(p, 3, BLACK.filled())))
        .map_err(err)?;
    Ok(())
}

/// Draws `DIR/path.png` and `DIR/path.svg` for a simulation.
pub fn sim_plots(
    world: &World,
    report: &SimReport,
    dir: &Path,
    size: (u32, u32),
) -> Result<Vec<PathBuf>, PlotError> {
    let opts = PlotOptions::charts(size);
    save(&SimChart { world, report }, &dir.join("path"), &opts)
}
