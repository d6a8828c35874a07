//! The pictures of a simulated run (`spider-run physics --out DIR`,
//! docs/physics.md#plots): the body's path from above against the planned
//! one, body height and tilt over time, each swing foot's clearance, and
//! the joint torques against the stall torque.

use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::prelude::*;

use super::chart::{
    Chart, Chart2d, DrawResult, Key, LEG_COLORS, Swatch, cartesian, equal_aspect, err, fitted_font,
    legend_below, range_of, save, tick_label,
};
use super::{PlotError, PlotOptions};
use crate::physics::PhysicsRun;

/// The simulated body, the planned path, roll and pitch, a touched swing.
const SIMULATED: RGBColor = RGBColor(31, 119, 180);
const PLANNED: RGBColor = RGBColor(120, 120, 120);
const ROLL: RGBColor = RGBColor(255, 127, 14);
const PITCH: RGBColor = RGBColor(44, 160, 44);
const TOUCHED: RGBColor = RGBColor(214, 39, 40);
/// The lines at each cycle's start (black at a quarter, on white).
const CYCLE_MARK: RGBColor = RGBColor(191, 191, 191);
/// The legend's font size, pixels.
const KEY_FONT_PX: u32 = 13;

/// The legend entry of the cycle marks, when a run has more than one cycle.
fn cycle_key(run: &PhysicsRun) -> Option<Key> {
    (run.metrics.cycles.len() > 1)
        .then(|| Key::new("start of a cycle", Swatch::Line(CYCLE_MARK, 1)))
}

/// Vertical lines at the start of each cycle after the first.
fn cycle_marks<DB: DrawingBackend>(
    chart: &mut Chart2d<'_, DB>,
    run: &PhysicsRun,
    y: (f64, f64),
) -> DrawResult {
    let n = run.metrics.cycles.len();
    chart
        .draw_series((1..n).map(|c| {
            let t = c as f64 * run.cycle_s;
            PathElement::new(vec![(t, y.0), (t, y.1)], CYCLE_MARK)
        }))
        .map_err(err)?;
    Ok(())
}

struct PathChart<'a>(&'a PhysicsRun);

impl Chart for PathChart<'_> {
    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> DrawResult {
        let run = self.0;
        let s = &run.samples;
        if s.is_empty() {
            return Err("no samples to draw".into());
        }
        let planned: Vec<(f64, f64)> = run.planned_body_mm.iter().map(|p| (p[0], p[1])).collect();
        let xs = s
            .iter()
            .map(|p| p.body_mm[0])
            .chain(planned.iter().map(|p| p.0));
        let ys = s
            .iter()
            .map(|p| p.body_mm[1])
            .chain(planned.iter().map(|p| p.1));
        let keys = [
            Key::new(
                format!("planned (frame records), {:.1} mm per cycle", run.stride_mm),
                Swatch::Line(PLANNED, 2),
            ),
            Key::new("simulated body origin", Swatch::Line(SIMULATED, 2)),
            Key::new("start of each cycle, end", Swatch::Dot(BLACK, true)),
        ];
        let area = &legend_below(area, &keys, KEY_FONT_PX)?;
        let (pw, ph) = area.dim_in_pixel();
        let (x, y) = equal_aspect(
            range_of(xs, 0.08, 40.0),
            range_of(ys, 0.08, 40.0),
            (pw.saturating_sub(80), ph.saturating_sub(100)),
        );
        let title = format!(
            "{}: body path from above, {} cycles",
            run.gait,
            run.metrics.cycles.len()
        );
        let mut chart = cartesian(area, &title, x, y, ("world x (mm)", "world y (mm)"))?;
        chart
            .draw_series(LineSeries::new(planned, PLANNED.stroke_width(2)))
            .map_err(err)?;
        chart
            .draw_series(LineSeries::new(
                s.iter().map(|p| (p.body_mm[0], p.body_mm[1])),
                SIMULATED.stroke_width(2),
            ))
            .map_err(err)?;
        // Cycle ends.
        let per_cycle = (run.cycle_s / crate::physics::SAMPLE_PERIOD_S).round() as usize;
        chart
            .draw_series(
                s.iter()
                    .step_by(per_cycle.max(1))
                    .chain(s.last())
                    .map(|p| Circle::new((p.body_mm[0], p.body_mm[1]), 4, BLACK.filled())),
            )
            .map_err(err)?;
        Ok(())
    }
}

struct BodyChart<'a>(&'a PhysicsRun);

impl Chart for BodyChart<'_> {
    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> DrawResult {
        let run = self.0;
        let s = &run.samples;
        let t_end = s.last().map_or(1.0, |p| p.t_s).max(1e-3);
        let limit = run.options.criteria.max_tilt_deg;
        let mut keys = vec![
            Key::new("body height", Swatch::Line(SIMULATED, 2)),
            Key::new("roll", Swatch::Line(ROLL, 2)),
            Key::new("pitch", Swatch::Line(PITCH, 2)),
            Key::new(
                format!("tilt criterion, ±{limit:.0} deg"),
                Swatch::Dashed(RGBColor(102, 102, 102), 1),
            ),
        ];
        keys.extend(cycle_key(run));
        let area = legend_below(area, &keys, KEY_FONT_PX)?;
        let (top, bottom) = area.split_vertically(area.dim_in_pixel().1 / 2);
        let hy = range_of(s.iter().map(|p| p.body_mm[2]), 0.1, 10.0);
        let mut chart = cartesian(
            &top,
            &format!("{}: body height above the floor", run.gait),
            (0.0, t_end),
            hy,
            ("time from the start of play (s)", "base origin height (mm)"),
        )?;
        cycle_marks(&mut chart, run, hy)?;
        chart
            .draw_series(LineSeries::new(
                s.iter().map(|p| (p.t_s, p.body_mm[2])),
                SIMULATED.stroke_width(2),
            ))
            .map_err(err)?;
        let ty = range_of(
            s.iter()
                .flat_map(|p| [p.roll_pitch_yaw_deg[0], p.roll_pitch_yaw_deg[1]])
                .chain([limit, -limit]),
            0.1,
            2.0,
        );
        let mut chart = cartesian(
            &bottom,
            &format!("{}: tilt (criterion: under {limit:.0} deg)", run.gait),
            (0.0, t_end),
            ty,
            ("time from the start of play (s)", "angle (deg)"),
        )?;
        cycle_marks(&mut chart, run, ty)?;
        for sign in [1.0, -1.0] {
            chart
                .draw_series(DashedLineSeries::new(
                    [(0.0, sign * limit), (t_end, sign * limit)],
                    8,
                    5,
                    BLACK.mix(0.6).stroke_width(1),
                ))
                .map_err(err)?;
        }
        for (k, color) in [ROLL, PITCH].into_iter().enumerate() {
            chart
                .draw_series(LineSeries::new(
                    s.iter().map(|p| (p.t_s, p.roll_pitch_yaw_deg[k])),
                    color.stroke_width(2),
                ))
                .map_err(err)?;
        }
        Ok(())
    }
}

struct ClearanceChart<'a>(&'a PhysicsRun);

impl Chart for ClearanceChart<'_> {
    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> DrawResult {
        let run = self.0;
        let w = &run.metrics.swings;
        let n = w.len().max(1) as f64;
        let hi = w
            .iter()
            .map(|s| s.mid_clearance_mm.max(s.min_clearance_mm))
            .fold(10.0, f64::max);
        let lo = w.iter().map(|s| s.min_clearance_mm).fold(0.0, f64::min);
        let y = (lo - 0.05 * (hi - lo), hi * 1.15);
        let touched = w.iter().filter(|s| s.touched).count();
        let mut keys = vec![Key::new(
            "lowest in the carry",
            Swatch::Area(SIMULATED.to_rgba()),
        )];
        if touched > 0 {
            keys.push(Key::new(
                "lowest, touched the floor",
                Swatch::Area(TOUCHED.to_rgba()),
            ));
        }
        keys.push(Key::new("at mid-carry", Swatch::Dot(BLACK, true)));
        let area = &legend_below(area, &keys, KEY_FONT_PX)?;
        let title = format!(
            "{}: swing feet, clearance during the carry ({} of {} touched)",
            run.gait,
            touched,
            w.len()
        );
        let mut chart = ChartBuilder::on(area)
            .caption(&title, fitted_font(area, &title, 22, true))
            .margin(12)
            .x_label_area_size(44)
            .y_label_area_size(60)
            .build_cartesian_2d(-0.5..n - 0.5, y.0..y.1)
            .map_err(err)?;
        let labels: Vec<String> = w
            .iter()
            .map(|s| format!("c{} Leg{}", s.cycle, s.leg))
            .collect();
        chart
            .configure_mesh()
            .disable_x_mesh()
            .x_labels(w.len().max(1))
            .x_label_formatter(&|v| {
                let i = v.round();
                if (v - i).abs() < 1e-6 && i >= 0.0 {
                    labels.get(i as usize).cloned().unwrap_or_default()
                } else {
                    String::new()
                }
            })
            .y_label_formatter(&tick_label)
            .x_desc("swing (cycle, leg)")
            .y_desc("foot sphere to floor (mm)")
            .axis_desc_style(("sans-serif", 16))
            .label_style(("sans-serif", 13))
            .light_line_style(TRANSPARENT)
            .draw()
            .map_err(err)?;
        chart
            .draw_series(w.iter().enumerate().map(|(i, s)| {
                let x = i as f64;
                let color = if s.touched { TOUCHED } else { SIMULATED };
                Rectangle::new(
                    [(x - 0.3, 0.0), (x + 0.3, s.min_clearance_mm)],
                    color.filled(),
                )
            }))
            .map_err(err)?;
        chart
            .draw_series(
                w.iter()
                    .enumerate()
                    .map(|(i, s)| Circle::new((i as f64, s.mid_clearance_mm), 5, BLACK.filled())),
            )
            .map_err(err)?;
        chart
            .draw_series(std::iter::once(PathElement::new(
                vec![(-0.5, 0.0), (n - 0.5, 0.0)],
                BLACK,
            )))
            .map_err(err)?;
        Ok(())
    }
}

struct TorqueChart<'a>(&'a PhysicsRun);

impl Chart for TorqueChart<'_> {
    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> DrawResult {
        let run = self.0;
        let s = &run.samples;
        let t_end = s.last().map_or(1.0, |p| p.t_s).max(1e-3);
        let stall = run
            .metrics
            .joints
            .iter()
            .map(|j| j.stall_torque_nm)
            .fold(0.0, f64::max);
        let mut keys: Vec<Key> = LEG_COLORS
            .iter()
            .enumerate()
            .map(|(leg, &c)| Key::new(format!("Leg{}", leg + 1), Swatch::Line(c, 2)))
            .collect();
        keys.push(Key::new(
            format!("stall torque, ±{stall:.2} N*m"),
            Swatch::Dashed(RGBColor(77, 77, 77), 1),
        ));
        keys.extend(cycle_key(run));
        let area = legend_below(area, &keys, KEY_FONT_PX)?;
        let (title_area, body) = area.split_vertically(40);
        let title = format!(
            "{}: joint torques against the stall torque (dashed)",
            run.gait
        );
        title_area
            .margin(10, 0, 0, 0)
            .titled(&title, fitted_font(&title_area, &title, 22, true))
            .map_err(err)?;
        let panels = body.split_evenly((3, 1));
        for (j, panel) in panels.iter().enumerate() {
            let name = [
                "coxa: L11 L21 L31 L41",
                "femur: L12 L22 L32 L42",
                "tibia: L13 L23 L33 L43",
            ][j];
            let y = (-stall * 1.15, stall * 1.15);
            let mut chart = ChartBuilder::on(panel)
                .caption(name, ("sans-serif", 16))
                .margin(8)
                .x_label_area_size(if j == 2 { 40 } else { 20 })
                .y_label_area_size(60)
                .build_cartesian_2d(0.0..t_end, y.0..y.1)
                .map_err(err)?;
            let mut mesh = chart.configure_mesh();
            mesh.y_desc("N*m")
                .axis_desc_style(("sans-serif", 14))
                .label_style(("sans-serif", 12))
                .x_label_formatter(&tick_label)
                .y_label_formatter(&tick_label)
                .light_line_style(TRANSPARENT);
            if j == 2 {
                mesh.x_desc("time from the start of play (s)");
            }
            mesh.draw().map_err(err)?;
            cycle_marks(&mut chart, run, y)?;
            for sign in [1.0, -1.0] {
                chart
                    .draw_series(DashedLineSeries::new(
                        [(0.0, sign * stall), (t_end, sign * stall)],
                        8,
                        5,
                        BLACK.mix(0.7).stroke_width(1),
                    ))
                    .map_err(err)?;
            }
            for (leg, &color) in LEG_COLORS.iter().enumerate() {
                let k = 3 * leg + j;
                chart
                    .draw_series(LineSeries::new(
                        s.iter().map(|p| (p.t_s, p.torque_nm[k])),
                        color.stroke_width(1),
                    ))
                    .map_err(err)?;
            }
        }
        Ok(())
    }
}

/// Writes the four charts of `run` into `dir` as PNG and SVG
/// (`GAIT-physics-path`, `-body`, `-clearance`, `-torque`); returns the
/// files.
pub fn physics_plots(
    run: &PhysicsRun,
    dir: &Path,
    size: (u32, u32),
) -> Result<Vec<PathBuf>, PlotError> {
    let opts = PlotOptions::charts(size);
    let stem = |what: &str| dir.join(format!("{}-physics-{what}", run.gait));
    let mut files = save(&PathChart(run), &stem("path"), &opts)?;
    files.extend(save(&BodyChart(run), &stem("body"), &opts)?);
    files.extend(save(&ClearanceChart(run), &stem("clearance"), &opts)?);
    files.extend(save(&TorqueChart(run), &stem("torque"), &opts)?);
    Ok(files)
}
