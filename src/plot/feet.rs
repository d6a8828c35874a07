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
                "Gait '{}': feet from above (body frame)",
                self.table.gait_name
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
                    vec![
                        (r.segment_start_mm.x, r.segment_start_mm.y),
                        (r.segment_end_mm.x, r.segment_end_mm.y),
                    ],
                    BLACK.mix(0.35).stroke_width(1),
                )))
                .map_err(err)?;
            chart
                .draw_series(std::iter::once(PathElement::new(
                    vec![
                        (r.used_start_mm.x, r.used_start_mm.y),
                        (r.used_end_mm.x, r.used_end_mm.y),
                    ],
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
