//! The feet from above: each foot's path over the cycle, each leg's reach
//! segment and the part in use, the hips, the body and its centre of mass.

use plotters::coord::Shift;
use plotters::prelude::*;

use super::chart::{
    Chart, Chart2d, DrawResult, Key, LEG_COLORS, Swatch, cartesian, equal_aspect, err,
    legend_below, range_of,
};
use super::series;
use crate::robot::{LegId, Robot};
use crate::table::GaitTable;

/// Foot paths from above with each leg's reach segment and the part used.
pub(super) struct FeetTopChart<'a> {
    pub(super) robot: &'a Robot,
    pub(super) table: &'a GaitTable,
}

impl Chart for FeetTopChart<'_> {
    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> DrawResult {
        let area = &legend_below(area, &feet_keys(self.table), 12)?;
        let paths = series::foot_paths_top(self.table);
        let xs = paths.iter().flatten().map(|p| p.0).chain(
            self.table
                .reach
                .iter()
                .flat_map(|r| [r.segment_start_mm.x, r.segment_end_mm.x]),
        );
        let ys = paths.iter().flatten().map(|p| p.1).chain(
            self.table
                .reach
                .iter()
                .flat_map(|r| [r.segment_start_mm.y, r.segment_end_mm.y]),
        );
        let (x, y) = equal_aspect(
            range_of(xs, 0.08, 50.0),
            range_of(ys, 0.08, 50.0),
            (
                area.dim_in_pixel().0.saturating_sub(80),
                area.dim_in_pixel().1.saturating_sub(100),
            ),
        );
        let mut chart = cartesian(
            area,
            &format!(
                "Gait '{}': feet from above (body frame){}",
                self.table.gait_name,
                if self.table.turn.is_some() {
                    ", reach arcs"
                } else {
                    ""
                }
            ),
            (x.0, x.1),
            (y.0, y.1),
            ("x forward (mm)", "y left (mm)"),
        )?;
        let b = &self.robot.body;
        let (hl, hw) = (b.length_mm / 2.0, b.width_mm / 2.0);
        chart
            .draw_series(std::iter::once(PathElement::new(
                vec![(-hl, -hw), (hl, -hw), (hl, hw), (-hl, hw), (-hl, -hw)],
                BLACK.stroke_width(2),
            )))
            .map_err(err)?;
        let frames = &self.table.frames;
        for (k, r) in self.table.reach.iter().enumerate() {
            let color = LEG_COLORS[k];
            chart
                .draw_series(std::iter::once(PathElement::new(
                    reach_curve(self.table, &r.segment_start_mm, &r.segment_end_mm),
                    BLACK.mix(0.45).stroke_width(2),
                )))
                .map_err(err)?;
            chart
                .draw_series(std::iter::once(PathElement::new(
                    reach_curve(self.table, &r.used_start_mm, &r.used_end_mm),
                    color.mix(0.30).stroke_width(12),
                )))
                .map_err(err)?;
            // The path in runs of stance (solid, an arrow the way the foot
            // moves under the body) and swing (dashed), closed over the
            // cycle's wrap.
            let path = &paths[k];
            let n = path.len();
            let mut start = 0;
            while start < n {
                let stance = frames[start].stance[k];
                let mut end = start;
                while end + 1 < n && frames[end + 1].stance[k] == stance {
                    end += 1;
                }
                let run: Vec<(f64, f64)> = path[start..=end]
                    .iter()
                    .copied()
                    .chain((end + 1 < n).then(|| path[end + 1]))
                    .collect();
                if stance {
                    chart
                        .draw_series(LineSeries::new(run.iter().copied(), color.stroke_width(2)))
                        .map_err(err)?;
                    if run.len() >= 3 {
                        let mid = run.len() / 2;
                        arrow(&mut chart, run[mid - 1], run[mid + 1], color)?;
                    }
                } else {
                    chart
                        .draw_series(DashedLineSeries::new(
                            run.iter().copied(),
                            5,
                            4,
                            color.stroke_width(2),
                        ))
                        .map_err(err)?;
                    // Lift-off (up triangle) and touch-down (down triangle).
                    let lift = path[start.saturating_sub(1)];
                    let touch = path[(end + 1) % n];
                    chart
                        .draw_series([
                            EmptyElement::at(lift)
                                + Polygon::new(vec![(-5, 4), (5, 4), (0, -5)], color.filled()),
                            EmptyElement::at(touch)
                                + Polygon::new(vec![(-5, -4), (5, -4), (0, 5)], color.filled()),
                        ])
                        .map_err(err)?;
                }
                start = end + 1;
            }
            let hip = self.robot.legs[k].body_from_leg_point(&nalgebra::Point3::origin());
            chart
                .draw_series(std::iter::once(Circle::new(
                    (hip.x, hip.y),
                    4,
                    color.filled(),
                )))
                .map_err(err)?;
        }
        if let Some(t) = self.table.turn {
            let c = t.centre_body_mm;
            chart
                .draw_series(std::iter::once(Circle::new(
                    (c.x, c.y),
                    6,
                    BLACK.stroke_width(2),
                )))
                .map_err(err)?;
        }
        let com = self.robot.body.com_body_mm;
        chart
            .draw_series(std::iter::once(Cross::new(
                (com.x, com.y),
                7,
                BLACK.stroke_width(2),
            )))
            .map_err(err)?;
        Ok(())
    }
}

/// The keys of the feet chart.
fn feet_keys(table: &GaitTable) -> Vec<Key> {
    let mut keys: Vec<Key> = LegId::ALL
        .iter()
        .map(|&l| Key::new(format!("{l} foot"), Swatch::Line(LEG_COLORS[l.index()], 2)))
        .collect();
    let grey = BLACK.mix(0.7).to_rgba();
    let grey = RGBColor(grey.0, grey.1, grey.2);
    keys.extend([
        Key::new("stance (arrow: foot under the body)", Swatch::Line(grey, 2)),
        Key::new("swing", Swatch::Dashed(grey, 2)),
        Key::new("lift-off / touch-down", Swatch::Triangles(grey)),
        Key::new("reach segment", Swatch::Line(RGBColor(140, 140, 140), 2)),
        Key::new("part in use", Swatch::Area(BLACK.mix(0.25))),
        Key::new("hip", Swatch::Dot(grey, true)),
        Key::new("centre of mass", Swatch::Cross(RGBColor(0, 0, 0))),
    ]);
    if let Some(t) = table.turn {
        keys.push(Key::new(
            format!(
                "turning centre ({:+.1} deg per cycle)",
                t.angle_rad.to_degrees()
            ),
            Swatch::Dot(RGBColor(0, 0, 0), false),
        ));
    }
    keys
}

/// An arrow head at the middle of `a`→`b` pointing from `a` to `b`.
fn arrow<DB: DrawingBackend>(
    chart: &mut Chart2d<'_, DB>,
    a: (f64, f64),
    b: (f64, f64),
    color: RGBColor,
) -> DrawResult {
    let (pa, pb) = (chart.backend_coord(&a), chart.backend_coord(&b));
    let (dx, dy) = (f64::from(pb.0 - pa.0), f64::from(pb.1 - pa.1));
    let len = dx.hypot(dy);
    if len < 1e-9 {
        return Ok(());
    }
    let (ux, uy) = (dx / len, dy / len);
    let at = |along: f64, side: f64| {
        (
            (along * ux - side * uy).round() as i32,
            (along * uy + side * ux).round() as i32,
        )
    };
    let mid = ((a.0 + b.0) / 2.0, (a.1 + b.1) / 2.0);
    chart
        .draw_series(std::iter::once(
            EmptyElement::at(mid)
                + Polygon::new(
                    vec![at(7.0, 0.0), at(-5.0, 5.0), at(-5.0, -5.0)],
                    color.filled(),
                ),
        ))
        .map_err(err)?;
    Ok(())
}

/// The reach segment (or part) from `a` to `b` as drawn: the straight line,
/// or for a turning gait the arc about its turning centre, counter-clockwise
/// from `a` (the clockwise end) to `b`.
fn reach_curve(
    table: &GaitTable,
    a: &nalgebra::Point3<f64>,
    b: &nalgebra::Point3<f64>,
) -> Vec<(f64, f64)> {
    let Some(t) = table.turn else {
        return vec![(a.x, a.y), (b.x, b.y)];
    };
    let c = t.centre_body_mm;
    let (u, v) = (a.xy() - c, b.xy() - c);
    let (r, start) = (u.norm(), u.y.atan2(u.x));
    let sweep = (v.y.atan2(v.x) - start).rem_euclid(std::f64::consts::TAU);
    const STEPS: usize = 64;
    (0..=STEPS)
        .map(|k| {
            let phi = start + sweep * k as f64 / STEPS as f64;
            (c.x + r * phi.cos(), c.y + r * phi.sin())
        })
        .collect()
}
