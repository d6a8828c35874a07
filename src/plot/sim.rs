//! The picture of a simulation: the world from above with the obstacles,
//! smoke areas and goal, the body's path coloured by the table played, the
//! footprint at the start and at the end, and the gait changes marked; below
//! it, the gait in effect over time. Each stretch of one gait is numbered
//! in both, so paths walked over each other (a dead end walked out
//! backwards) can be followed in order.

use std::collections::HashSet;
use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::prelude::*;

use super::chart::{
    Chart, Chart2d, DrawResult, Key, Swatch, cartesian, equal_aspect, err, legend_below, save,
    tick_label,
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
        let (_, h) = area.dim_in_pixel();
        let (area, timeline) = area.split_vertically(h.saturating_sub(TIMELINE_PX));
        let stretches = stretches(r);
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
        let mut chart = cartesian(&area, &title, x, y, ("world x (mm)", "world y (mm)"))?;
        draw_areas(&mut chart, w)?;
        let outlines = draw_footprints(&mut chart, w, r)?;
        draw_path(&mut chart, &stretches)?;
        draw_gait_changes(&mut chart, r)?;
        draw_stretch_numbers(&mut chart, &stretches, &outlines)?;
        draw_timeline(&timeline, r, &stretches)?;
        Ok(())
    }
}

/// The height of the gait timeline under the map, pixels.
const TIMELINE_PX: u32 = 94;

/// The path over one table: its colour, the gait (`None`: a transition),
/// its time span (s), its points (world, mm) and its number among the
/// long stretches (100 mm or longer, of one gait) in the order walked.
struct Stretch {
    color: RGBColor,
    gait: Option<Gait>,
    t_s: (f64, f64),
    points: Vec<(f64, f64)>,
    number: Option<usize>,
}

/// The body path cut where the table played changes; each stretch starts
/// where the one before ended.
fn stretches(r: &SimReport) -> Vec<Stretch> {
    let mut out: Vec<Stretch> = Vec::new();
    let mut last: Option<TableId> = None;
    for p in &r.path {
        let t = p.t_us as f64 / 1e6;
        let point = (p.body_mm.x, p.body_mm.y);
        if last != Some(p.table) {
            let start = out.last().and_then(|s| s.points.last().copied());
            if let Some(prev) = out.last_mut() {
                prev.t_s.1 = t;
            }
            let gait = match p.table {
                TableId::Gait(g) => Some(g),
                TableId::Transition(..) => None,
            };
            out.push(Stretch {
                color: gait.map_or(TRANSITION, gait_color),
                gait,
                t_s: (t, t),
                points: start.into_iter().collect(),
                number: None,
            });
            last = Some(p.table);
        }
        if let Some(s) = out.last_mut() {
            s.points.push(point);
            s.t_s.1 = t;
        }
    }
    if let Some(s) = out.last_mut() {
        s.t_s.1 = s.t_s.1.max(r.run.end_us as f64 / 1e6);
    }
    let mut n = 0;
    for s in &mut out {
        let length: f64 = s
            .points
            .windows(2)
            .map(|w| (w[1].0 - w[0].0).hypot(w[1].1 - w[0].1))
            .sum();
        if s.gait.is_some() && length >= 100.0 {
            n += 1;
            s.number = Some(n);
        }
    }
    out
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

/// The footprint at the start and at the end; returns the two outlines.
fn draw_footprints<DB: DrawingBackend>(
    chart: &mut Chart2d<'_, DB>,
    w: &World,
    r: &SimReport,
) -> Result<[Vec<(f64, f64)>; 2], String> {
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
    let outlines = [hull(w.start_mm, w.heading_rad), hull(end.0, end.1)];
    for (outline, shade) in outlines.iter().zip([0.5, 0.8]) {
        chart
            .draw_series(LineSeries::new(outline.iter().copied(), BLACK.mix(shade)))
            .map_err(err)?;
    }
    Ok(outlines)
}

/// The body path, one polyline per stretch of one table, coloured by gait
/// (transitions grey).
fn draw_path<DB: DrawingBackend>(chart: &mut Chart2d<'_, DB>, stretches: &[Stretch]) -> DrawResult {
    for s in stretches {
        chart
            .draw_series(LineSeries::new(
                s.points.iter().copied(),
                s.color.stroke_width(3),
            ))
            .map_err(err)?;
    }
    Ok(())
}

/// Pixels of the grid that [`Occupied`] marks.
const CELL_PX: i32 = 3;

/// The cells of the plotting area that something drawn covers (the path,
/// a placed label), for placing labels clear of both.
#[derive(Default)]
struct Occupied(HashSet<(i32, i32)>);

impl Occupied {
    fn mark_segment(&mut self, a: (i32, i32), b: (i32, i32)) {
        let n = (b.0 - a.0).abs().max((b.1 - a.1).abs()).max(1);
        for k in 0..=n {
            let x = a.0 + (b.0 - a.0) * k / n;
            let y = a.1 + (b.1 - a.1) * k / n;
            self.0
                .insert((x.div_euclid(CELL_PX), y.div_euclid(CELL_PX)));
        }
    }
    fn mark_box(&mut self, (l, t, r, b): (i32, i32, i32, i32)) {
        for cx in l.div_euclid(CELL_PX)..=r.div_euclid(CELL_PX) {
            for cy in t.div_euclid(CELL_PX)..=b.div_euclid(CELL_PX) {
                self.0.insert((cx, cy));
            }
        }
    }
    fn is_free(&self, (l, t, r, b): (i32, i32, i32, i32)) -> bool {
        (l.div_euclid(CELL_PX)..=r.div_euclid(CELL_PX)).all(|cx| {
            (t.div_euclid(CELL_PX)..=b.div_euclid(CELL_PX)).all(|cy| !self.0.contains(&(cx, cy)))
        })
    }
}

/// The size of the stretch numbers, pixels.
const NUMBER_PX: f64 = 11.0;

/// Where a number `width_px` wide in [`NUMBER_PX`] type starts (its
/// text box's top left) so that its digits' ink is centred on the point:
/// plotters puts the baseline half the size below the box's top, and
/// Liberation Sans's digits are 0.64 of the size high, so the ink's middle
/// lies 0.18 of the size below the top.
fn centred_number(width_px: i32) -> (i32, i32) {
    (-width_px / 2, -(0.18 * NUMBER_PX).round() as i32)
}

/// The radius of a stretch number's ring, pixels.
const LABEL_R_PX: i32 = 8;

/// Each long stretch numbered beside its start, in the order walked: the
/// ring goes to the first place around the start (nearest first) that no
/// path, footprint outline, other ring or edge of the plot covers, with a
/// thin line to the start; a stretch whose start has no free place nearby
/// keeps its number on the timeline only.
fn draw_stretch_numbers<DB: DrawingBackend>(
    chart: &mut Chart2d<'_, DB>,
    stretches: &[Stretch],
    outlines: &[Vec<(f64, f64)>],
) -> DrawResult {
    let mut occupied = Occupied::default();
    for line in stretches.iter().map(|s| &s.points).chain(outlines) {
        for w in line.windows(2) {
            occupied.mark_segment(chart.backend_coord(&w[0]), chart.backend_coord(&w[1]));
        }
    }
    let (xr, yr) = chart.plotting_area().get_pixel_range();
    let pad = LABEL_R_PX + 2;
    let inside = |(l, t, r, b): (i32, i32, i32, i32)| {
        l >= xr.start && r < xr.end && t >= yr.start && b < yr.end
    };
    for s in stretches {
        let (Some(number), Some(&start)) = (s.number, s.points.first()) else {
            continue;
        };
        let at = chart.backend_coord(&start);
        let place = [16, 26, 38].into_iter().find_map(|radius| {
            (0..12).find_map(|k| {
                let a = std::f64::consts::PI * (0.5 - f64::from(k) / 6.0);
                let d = (
                    (f64::from(radius) * a.cos()).round() as i32,
                    -(f64::from(radius) * a.sin()).round() as i32,
                );
                let c = (at.0 + d.0, at.1 + d.1);
                let bx = (c.0 - pad, c.1 - pad, c.0 + pad, c.1 + pad);
                (inside(bx) && occupied.is_free(bx)).then_some((d, bx))
            })
        });
        let Some((d, bx)) = place else { continue };
        occupied.mark_box(bx);
        occupied.mark_segment(at, (at.0 + d.0, at.1 + d.1));
        let label = number.to_string();
        let font = ("sans-serif", NUMBER_PX).into_font();
        let width = font
            .box_size(&label)
            .map_or(6 * label.len() as u32, |w| w.0) as i32;
        let (ox, oy) = centred_number(width);
        chart
            .draw_series(std::iter::once(
                EmptyElement::at(start)
                    + PathElement::new(vec![(0, 0), d], s.color.stroke_width(1))
                    + Circle::new(d, LABEL_R_PX as u32, WHITE.filled())
                    + Circle::new(d, LABEL_R_PX as u32, s.color.stroke_width(2))
                    + Text::new(label, (d.0 + ox, d.1 + oy), font),
            ))
            .map_err(err)?;
    }
    Ok(())
}

/// The gait in effect over time: one band per stretch in its colour, each
/// long stretch's number on its band where it fits.
fn draw_timeline<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    r: &SimReport,
    stretches: &[Stretch],
) -> DrawResult {
    let end_s = (r.run.end_us as f64 / 1e6).max(1e-3);
    let mut chart = ChartBuilder::on(area)
        .caption(
            "gait over time (n: the map's stretch n)",
            ("sans-serif", 14),
        )
        .margin_left(12)
        .margin_right(12)
        .margin_bottom(8)
        .x_label_area_size(36)
        .y_label_area_size(60)
        .build_cartesian_2d(0.0..end_s, 0.0..1.0)
        .map_err(err)?;
    chart
        .configure_mesh()
        .disable_y_axis()
        .disable_mesh()
        .x_desc("time (s)")
        .axis_desc_style(("sans-serif", 13))
        .label_style(("sans-serif", 12))
        .x_label_formatter(&tick_label)
        .draw()
        .map_err(err)?;
    chart
        .draw_series(
            stretches
                .iter()
                .map(|s| Rectangle::new([(s.t_s.0, 0.1), (s.t_s.1, 0.9)], s.color.filled())),
        )
        .map_err(err)?;
    let font = ("sans-serif", NUMBER_PX).into_font().color(&WHITE);
    for s in stretches {
        let Some(number) = s.number else { continue };
        let label = number.to_string();
        let (l, _) = chart.backend_coord(&(s.t_s.0, 0.5));
        let (rt, _) = chart.backend_coord(&(s.t_s.1, 0.5));
        let width = area
            .estimate_text_size(&label, &font)
            .map_or(7 * label.len() as u32, |w| w.0) as i32;
        if rt - l < width + 4 {
            continue;
        }
        chart
            .draw_series(std::iter::once(
                EmptyElement::at((0.5 * (s.t_s.0 + s.t_s.1), 0.5))
                    + Text::new(label, centred_number(width), font.clone()),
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
        "n: where the n-th stretch of one gait, 100 mm or longer, starts",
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
