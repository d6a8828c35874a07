//! One swing from the side: the lifted foot's travel along the walking
//! direction against its height.

use plotters::coord::Shift;
use plotters::prelude::*;

use super::chart::{
    Chart, DrawResult, Key, LEG_COLORS, Swatch, cartesian, err, legend_below, range_of,
};
use super::series;
use crate::table::GaitTable;

/// One swing from the side: lift, carry, place.
pub(super) struct SwingSideChart<'a> {
    pub(super) table: &'a GaitTable,
}

impl Chart for SwingSideChart<'_> {
    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> DrawResult {
        let (leg, points) = series::swing_side(self.table);
        let color = LEG_COLORS[leg.index()];
        let keys = [
            Key::new("foot path: lift, carry, place", Swatch::Line(color, 2)),
            Key::new("one frame", Swatch::Dot(color, true)),
            Key::new("ground", Swatch::Line(RGBColor(128, 128, 128), 1)),
        ];
        let area = &legend_below(area, &keys, 13)?;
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
        chart
            .draw_series(LineSeries::new(
                points.iter().copied(),
                color.stroke_width(2),
            ))
            .map_err(err)?;
        chart
            .draw_series(points.iter().map(|p| Circle::new(*p, 4, color.filled())))
            .map_err(err)?;
        // The axes are not to the same scale: say by how much.
        let (p0, px) = (
            chart.backend_coord(&(x.0, y.0)),
            chart.backend_coord(&(x.1, y.0)),
        );
        let py = chart.backend_coord(&(x.0, y.1));
        let mm_x = f64::from(px.0 - p0.0) / (x.1 - x.0);
        let mm_y = f64::from(p0.1 - py.1) / (y.1 - y.0);
        if mm_x > 0.0 && (mm_y / mm_x - 1.0).abs() > 0.05 {
            chart
                .draw_series(std::iter::once(
                    EmptyElement::at((x.0, y.1))
                        + Text::new(
                            format!("height drawn at {:.1}x the horizontal scale", mm_y / mm_x),
                            (8, 6),
                            ("sans-serif", 13).into_font(),
                        ),
                ))
                .map_err(err)?;
        }
        Ok(())
    }
}
