//! One swing from the side: the lifted foot's travel along the walking
//! direction against its height.

use plotters::coord::Shift;
use plotters::prelude::*;

use super::chart::{Chart, DrawResult, LEG_COLORS, cartesian, err, legend, range_of};
use super::series;
use crate::table::GaitTable;

/// One swing from the side: lift, carry, place.
pub(super) struct SwingSideChart<'a> {
    pub(super) table: &'a GaitTable,
}

impl Chart for SwingSideChart<'_> {
    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> DrawResult {
        let (leg, points) = series::swing_side(self.table);
        let (x, y) = (
            range_of(points.iter().map(|p| p.0), 0.08, 20.0),
            range_of(points.iter().map(|p| p.1).chain([0.0]), 0.15, 20.0),
        );
        let mut chart = cartesian(
            area,
            &format!(
                "Gait '{}': swing of {leg} seen from the side",
                self.table.gait_name
            ),
            (x.0, x.1),
            (y.0, y.1),
            (
                "foot travel along the walking direction (mm, world)",
                "foot height above the ground (mm)",
            ),
        )?;
        chart
            .draw_series(LineSeries::new(
                vec![(x.0, 0.0), (x.1, 0.0)],
                BLACK.mix(0.5),
            ))
            .map_err(err)?;
        let color = LEG_COLORS[leg.index()];
        chart
            .draw_series(LineSeries::new(
                points.iter().copied(),
                color.stroke_width(2),
            ))
            .map_err(err)?
            .label("foot path: lift, carry, place")
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 24, y)], color.stroke_width(2))
            });
        chart
            .draw_series(points.iter().map(|p| Circle::new(*p, 4, color.filled())))
            .map_err(err)?
            .label("one frame")
            .legend(move |(x, y)| Circle::new((x + 12, y), 4, color.filled()));
        legend(&mut chart, SeriesLabelPosition::UpperLeft, 15)?;
        Ok(())
    }
}
