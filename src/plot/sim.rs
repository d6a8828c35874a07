//! The picture of a simulation: the world from above with the obstacles,
//! smoke areas and goal, the body's path coloured by the table played, the
//! footprint at the start and at the end, and the gait changes marked.

use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::prelude::*;

use super::chart::{Chart, Chart2d, DrawResult, cartesian, equal_aspect, err, legend, save};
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
        draw_path(&mut chart, r)?;
        draw_gait_changes(&mut chart, r)?;
        legend(&mut chart, SeriesLabelPosition::UpperLeft, 14)?;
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
            .map_err(err)?
            .label("goal")
            .legend(|(x, y)| {
                Rectangle::new([(x, y - 5), (x + 20, y + 5)], GREEN.mix(0.3).filled())
            });
    }
    if !w.smoke.is_empty() {
        chart
            .draw_series(
                w.smoke.iter().map(|a| {
                    Rectangle::new(rect(&a.rect), RGBColor(255, 160, 60).mix(0.2).filled())
                }),
            )
            .map_err(err)?
            .label("smoke")
            .legend(|(x, y)| {
                Rectangle::new(
                    [(x, y - 5), (x + 20, y + 5)],
                    RGBColor(255, 160, 60).mix(0.4).filled(),
                )
            });
    }
    chart
        .draw_series(
            w.obstacles
                .iter()
                .map(|a| Rectangle::new(rect(&a.rect), BLACK.mix(0.45).filled())),
        )
        .map_err(err)?
        .label("obstacle")
        .legend(|(x, y)| Rectangle::new([(x, y - 5), (x + 20, y + 5)], BLACK.mix(0.45).filled()));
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
        .map_err(err)?
        .label("footprint (start, end)")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], BLACK.mix(0.5)));
    chart
        .draw_series(LineSeries::new(hull(end.0, end.1), BLACK.mix(0.8)))
        .map_err(err)?;
    Ok(())
}

/// The body path, one polyline per stretch of one table, coloured by gait
/// (transitions grey), with a legend entry per gait used.
fn draw_path<DB: DrawingBackend>(chart: &mut Chart2d<'_, DB>, r: &SimReport) -> DrawResult {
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
    for (color, points) in runs {
        chart
            .draw_series(LineSeries::new(points, color.stroke_width(3)))
            .map_err(err)?;
    }
    for g in Gait::ALL {
        if r.gaits_used.contains(&g) {
            let c = gait_color(g);
            chart
                .draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())
                .map_err(err)?
                .label(g.name())
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 24, y)], c.stroke_width(3))
                });
        }
    }
    chart
        .draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())
        .map_err(err)?
        .label("transition")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], TRANSITION.stroke_width(3)));
    Ok(())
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
        .draw_series(changes.iter().map(|&p| Circle::new(p, 5, BLACK.filled())))
        .map_err(err)?
        .label("gait change")
        .legend(|(x, y)| Circle::new((x + 12, y), 4, BLACK.filled()));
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
