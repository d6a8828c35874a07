//! The feet from above: each foot's path over the cycle, each leg's reach
//! segment and the part in use, the hips, the body and its centre of mass.

use plotters::coord::Shift;
use plotters::prelude::*;

use super::chart::{Chart, DrawResult, LEG_COLORS, cartesian, equal_aspect, err, legend, range_of};
use super::series;
use crate::robot::Robot;
use crate::table::GaitTable;

/// Foot paths from above with each leg's reach segment and the part used.
pub(super) struct FeetTopChart<'a> {
    pub(super) robot: &'a Robot,
    pub(super) table: &'a GaitTable,
}

impl Chart for FeetTopChart<'_> {
    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> DrawResult {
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
            .map_err(err)?
            .label("body")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], BLACK.stroke_width(2)));
        for (k, r) in self.table.reach.iter().enumerate() {
            let color = LEG_COLORS[k];
            chart
                .draw_series(std::iter::once(PathElement::new(
                    reach_curve(self.table, &r.segment_start_mm, &r.segment_end_mm),
                    BLACK.mix(0.35).stroke_width(1),
                )))
                .map_err(err)?;
            chart
                .draw_series(std::iter::once(PathElement::new(
                    reach_curve(self.table, &r.used_start_mm, &r.used_end_mm),
                    color.mix(0.35).stroke_width(9),
                )))
                .map_err(err)?;
            chart
                .draw_series(LineSeries::new(
                    paths[k].iter().copied(),
                    color.stroke_width(2),
                ))
                .map_err(err)?
                .label(format!("{} foot path (band: part in use)", r.leg))
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 24, y)], color.stroke_width(2))
                });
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
                .map_err(err)?
                .label(format!(
                    "turning centre ({:+.1} deg per cycle)",
                    t.angle_rad.to_degrees()
                ))
                .legend(|(x, y)| Circle::new((x + 12, y), 5, BLACK.stroke_width(2)));
        }
        let com = self.robot.body.com_body_mm;
        chart
            .draw_series(std::iter::once(Cross::new(
                (com.x, com.y),
                7,
                BLACK.stroke_width(2),
            )))
            .map_err(err)?
            .label("centre of mass")
            .legend(|(x, y)| Cross::new((x + 12, y), 5, BLACK.stroke_width(2)));
        legend(&mut chart, SeriesLabelPosition::LowerMiddle, 13)?;
        Ok(())
    }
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
